#define DVR_STATIC
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "dvr.h"
const char *g(void);
int main(void){return dvr_result_string(DVR_ERROR_IO) == g() ? 1 : 0;}
