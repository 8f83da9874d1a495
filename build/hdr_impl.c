#define DVR_IMPLEMENTATION
#include "dvr.h"
int main(void){return dvr_result_string(DVR_OK)[0] != 111;}
