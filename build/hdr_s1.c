#define DVR_STATIC
#define DVR_IMPLEMENTATION
#include "dvr.h"
const char *g(void){return dvr_result_string(DVR_ERROR_IO);}
