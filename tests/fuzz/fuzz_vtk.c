/* fuzz_vtk.c - the VTK legacy reader (tools/dvr_io.h), ASCII and BINARY,
   every dataset. The input's last byte chooses the array to read: the
   first one (NULL) or one called "s" (the seeds' name), so both paths of
   the array lookup run.
   FUZZ_COVERAGE: tools/dvr_io.h ^dvr_io__?vtk */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dvr_io_options o;
    memset(&o, 0, sizeof o);
    if (size && (data[size - 1] & 1)) o.array = "s";
    fuzz_mesh(data, size, DVR_IO_FORMAT_VTK, &o);
    return 0;
}
