/* fuzz_ugrid.c - the AFLR3 UGRID reader (tools/dvr_io.h). The last byte
   chooses the synthesised scalar (distance, x, y or z); it does not change
   how the file is read.
   FUZZ_COVERAGE: tools/dvr_io.h ugrid */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dvr_io_options o;
    memset(&o, 0, sizeof o);
    o.ugrid_scalar = (dvr_io_ugrid_scalar)(size ? data[size - 1] & 3 : 0);
    fuzz_mesh(data, size, DVR_IO_FORMAT_UGRID, &o);
    return 0;
}
