/* fuzz_off.c - the OFF surface reader and the surface dispatcher (VTK
   POLYDATA or OFF by the first bytes) of tools/dvr_io.h.
   FUZZ_COVERAGE: tools/dvr_io.h ^dvr_io__?(off|surface) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_mesh(data, size, DVR_IO_FORMAT_OFF, NULL);
    fuzz_mesh(data, size, DVR_IO_FORMAT_SURFACE, NULL);
    return 0;
}
