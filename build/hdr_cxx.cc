#include "dvr.h"
int f(void){ dvr_error e; dvr_scene *s = 0; return (int)dvr_scene_create(0, &s, &e); }
