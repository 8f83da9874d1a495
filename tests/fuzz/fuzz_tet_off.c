/* fuzz_tet_off.c - the tet OFF reader (tools/dvr_io.h).
   FUZZ_COVERAGE: tools/dvr_io.h tet_off */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_mesh(data, size, DVR_IO_FORMAT_TET_OFF, NULL);
    return 0;
}
