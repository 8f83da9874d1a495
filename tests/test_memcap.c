/* Memory the input can justify. Small inputs whose headers claim huge
   sizes (10^9 points, 1000^3 lattices, 10^9 blocks, a face of 10^9
   points, 10^12 polyhedral cells) go to every reader and to
   dvr_scene_create: each must fail with a clear error (not
   DVR_ERROR_OUT_OF_MEMORY, which would mean it tried), having allocated
   no more than a small multiple of its input's size. A counting
   allocator refuses any request over 64 MiB and records the peak.

   With --malloc the readers use the default allocator (malloc) instead:
   tests/test_memcap.sh runs that under `ulimit -v`, where a reader that
   reached for gigabytes would get DVR_ERROR_OUT_OF_MEMORY (or worse) from
   the system instead of from the cap. */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "tests/test.h"
#include "tests/alloc_count.h"

#include <stdio.h>
#include <string.h>

static ac_counter C;
static int use_malloc;

/* The most a reader may allocate for `size` bytes of input: the file's bytes once more, and 64
   doubles per byte (the Plot3D ASCII cap for r*value repeats), and a few KB of fixed scratch. */
static size_t justified(size_t size) { return 16384 + 2 * size + 64 * 8 * size; }

static void check_result(const char *what, dvr_result r, const dvr_error *e, size_t size)
{
    CHECK_MSG(r != DVR_OK && r != DVR_ERROR_OUT_OF_MEMORY, "%s: %s (%s)", what, dvr_result_string(r),
              e->message);
    CHECK_MSG(r == DVR_OK || (e->code == r && e->message[0]), "%s: no message", what);
    if (!use_malloc)
        CHECK_MSG(C.peak_bytes - C.live_bytes <= justified(size) || C.peak_bytes <= justified(size),
                  "%s: %zu bytes of input, %zu allocated at the peak (largest request %zu)", what, size,
                  C.peak_bytes, C.largest_request);
    CHECK_MSG(C.live == 0, "%s: %ld blocks leaked", what, C.live);
    printf("%-40s %4zu bytes: %-12s largest request %9zu: %s\n", what, size, dvr_result_string(r),
           use_malloc ? 0 : C.largest_request, e->message);
}

static void mesh(const char *what, dvr_io_format format, const char *text)
{
    dvr_io_options o;
    dvr_io_mesh m;
    dvr_error e;
    dvr_result r;
    size_t n = strlen(text);
    memset(&o, 0, sizeof o);
    if (!use_malloc) o.allocator = ac_allocator(&C);
    ac_reset(&C, 0);
    r = dvr_io_parse(text, n, what, format, &o, &m, &e);
    check_result(what, r, &e, n);
    if (r == DVR_OK) dvr_io_mesh_free(&m);
}

/* text with "\\B(n)" markers? no: binary cases are built by hand */
static void mesh_bytes(const char *what, dvr_io_format format, const unsigned char *data, size_t n)
{
    dvr_io_options o;
    dvr_io_mesh m;
    dvr_error e;
    dvr_result r;
    memset(&o, 0, sizeof o);
    if (!use_malloc) o.allocator = ac_allocator(&C);
    ac_reset(&C, 0);
    r = dvr_io_parse(data, n, what, format, &o, &m, &e);
    check_result(what, r, &e, n);
    if (r == DVR_OK) dvr_io_mesh_free(&m);
}

/* encoding, multi_grid and overflow forced (0: detected), 3D: the layout the header means */
static void p3d(const char *what, dvr_plot3d_kind kind, const void *data, size_t n, int encoding,
                int multi, int overflow)
{
    dvr_plot3d_options o;
    dvr_plot3d *p = NULL;
    dvr_error e;
    dvr_result r;
    memset(&o, 0, sizeof o);
    o.encoding = encoding;
    o.multi_grid = multi;
    o.overflow = overflow;
    o.dimensions = 3;
    if (!use_malloc) o.allocator = ac_allocator(&C);
    ac_reset(&C, 0);
    r = dvr_plot3d_parse(data, n, kind, &o, &p, &e);
    check_result(what, r, &e, n);
    if (r == DVR_OK) dvr_plot3d_free(p);
}

static size_t put32(unsigned char *b, size_t at, uint32_t v, int big)
{
    for (int i = 0; i < 4; i++) b[at + (size_t)i] = (unsigned char)(v >> (big ? 24 - 8 * i : 8 * i));
    return at + 4;
}

static void test_vtk(void)
{
    static const char head[] = "# vtk DataFile Version 3.0\nclaims\nASCII\n";
    static const char *cases[][2] = {
        { "vtk: POINTS 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 1000000000 float\n0 0 0 1 1 1\n" },
        { "vtk: POINTS 10^18", "DATASET UNSTRUCTURED_GRID\nPOINTS 1000000000000000000 double\n0 0 0\n" },
        { "vtk: CELLS 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                             "CELLS 1000000000 5000000000\n4 0 1 2 3\n" },
        { "vtk: CELL_TYPES 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                  "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1000000000\n10\n" },
        { "vtk 5.1: OFFSETS 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                   "CELLS 1000000000 1000000000\nOFFSETS vtktypeint64\n0 4\n" },
        { "vtk: POINT_DATA 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                  "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 1000000000\n"
                                  "SCALARS s float\nLOOKUP_TABLE default\n1 2 3 4\n" },
        { "vtk: FIELD array of 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                      "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 4\nFIELD f 1\n"
                                      "a 1 1000000000 float\n1 2 3 4\n" },
        { "vtk: FIELD 10^9 components", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                        "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 4\nFIELD f 1\n"
                                        "a 1000000000 4 float\n1 2 3 4\n" },
        { "vtk: LOOKUP_TABLE 10^9", "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                    "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 4\n"
                                    "LOOKUP_TABLE t 1000000000\n0 0 0 0\n" },
        { "vtk: structured 1000^3", "DATASET STRUCTURED_GRID\nDIMENSIONS 1000 1000 1000\n"
                                    "POINTS 1000000000 float\n0 0 0\n" },
        { "vtk: structured points 1000^3", "DATASET STRUCTURED_POINTS\nDIMENSIONS 1000 1000 1000\n"
                                           "POINT_DATA 1000000000\nSCALARS s float\nLOOKUP_TABLE default\n1 2\n" },
        { "vtk: structured points, no data", "DATASET STRUCTURED_POINTS\nDIMENSIONS 100000 100000 100000\n" },
        { "vtk: rectilinear 1000^3", "DATASET RECTILINEAR_GRID\nDIMENSIONS 1000 1000 1000\n"
                                     "X_COORDINATES 1000 float\n0 1\n" },
        { "vtk: rectilinear, axes only", "DATASET RECTILINEAR_GRID\nDIMENSIONS 2000 2000 2000\n"
                                         "X_COORDINATES 2 float\n0 1\nY_COORDINATES 2 float\n0 1\n"
                                         "Z_COORDINATES 2 float\n0 1\n" },
        { "vtk: POLYGONS 10^9", "DATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                                "POLYGONS 1000000000 4000000000\n3 0 1 2\n" },
        { "vtk: a polygon of 10^9 points", "DATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                                           "POLYGONS 1 4\n1000000000 0 1 2\n" },
        { "vtk: TRIANGLE_STRIPS 10^9", "DATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                                       "TRIANGLE_STRIPS 1000000000 4000000000\n3 0 1 2\n" },
    };
    char text[1024];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(text, sizeof text, "%s%s", head, cases[i][1]);
        mesh(cases[i][0], strstr(cases[i][1], "POLYDATA") ? DVR_IO_FORMAT_SURFACE : DVR_IO_FORMAT_VTK, text);
    }
    {   /* BINARY: the counts say 10^9, 12 bytes follow */
        unsigned char b[256];
        static const char h[] = "# vtk DataFile Version 3.0\nb\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
                                "POINTS 1000000000 float\n";
        size_t n = sizeof h - 1, k;
        memcpy(b, h, n);
        for (k = 0; k < 3; k++) n = put32(b, n, 0x3f800000u, 1);
        b[n++] = '\n';
        mesh_bytes("vtk binary: POINTS 10^9", DVR_IO_FORMAT_VTK, b, n);
    }
}

static void test_text_formats(void)
{
    mesh("tet OFF: 10^9 points", DVR_IO_FORMAT_TET_OFF, "1000000000 1\n0 0 0 0\n1 0 0 1\n");
    mesh("tet OFF: 10^9 tetrahedra", DVR_IO_FORMAT_TET_OFF,
         "4 1000000000\n0 0 0 0\n1 0 0 1\n0 1 0 2\n0 0 1 3\n0 1 2 3\n");
    mesh("OFF: 10^9 vertices", DVR_IO_FORMAT_OFF, "OFF\n1000000000 1 0\n0 0 0\n");
    mesh("OFF: 10^9 faces", DVR_IO_FORMAT_OFF, "OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    mesh("OFF: a face of 10^9 points", DVR_IO_FORMAT_OFF, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1000000000 0 1 2\n");
    mesh("UGRID: 10^9 nodes", DVR_IO_FORMAT_UGRID, "1000000000 0 0 1 0 0 0\n0 0 0\n");
    mesh("UGRID: 10^9 tetrahedra", DVR_IO_FORMAT_UGRID,
         "4 0 0 1000000000 0 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 2 3 4\n");
    mesh("UGRID: 10^9 of each", DVR_IO_FORMAT_UGRID,
         "4 1000000000 1000000000 1000000000 1000000000 1000000000 1000000000\n0 0 0\n");
    mesh("UGRID: 10^9 hexahedra", DVR_IO_FORMAT_UGRID,
         "8 0 0 0 0 0 1000000000\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n1 2 3 4 5 6 7 8\n");
}

static void test_plot3d(void)
{
    unsigned char b[256];
    size_t n;
    int k;
    /* C binary: 1000 x 1000 x 1000 and 100 bytes */
    n = 0;
    for (k = 0; k < 3; k++) n = put32(b, n, 1000, 0);
    memset(b + n, 0, 100); n += 100;
    p3d("plot3d: C binary 1000^3", DVR_PLOT3D_XYZ, b, n, DVR_P3D_C_BINARY, DVR_P3D_NO, 0);
    /* C binary multi-grid: 10^9 blocks */
    n = put32(b, 0, 1000000000, 0);
    for (k = 0; k < 6; k++) n = put32(b, n, 2, 0);
    p3d("plot3d: 10^9 blocks", DVR_PLOT3D_XYZ, b, n, DVR_P3D_C_BINARY, DVR_P3D_YES, 0);
    /* Fortran: [12][1000 1000 1000][12] then a record that claims 12 GB */
    n = put32(b, 0, 12, 0);
    for (k = 0; k < 3; k++) n = put32(b, n, 1000, 0);
    n = put32(b, n, 12, 0);
    n = put32(b, n, 0xfffffff0u, 0);
    memset(b + n, 0, 40); n += 40;
    p3d("plot3d: Fortran 1000^3", DVR_PLOT3D_XYZ, b, n, DVR_P3D_FORTRAN4, DVR_P3D_NO, 0);
    /* function file: 2 x 2 x 2 with 10^9 variables */
    n = 0;
    for (k = 0; k < 3; k++) n = put32(b, n, 2, 0);
    n = put32(b, n, 1000000000, 0);
    memset(b + n, 0, 64); n += 64;
    p3d("plot3d: function, 10^9 variables", DVR_PLOT3D_FUNCTION, b, n, DVR_P3D_C_BINARY, DVR_P3D_NO, 0);
    /* OVERFLOW Q: nq 10^9 */
    n = put32(b, 0, 20, 0);
    for (k = 0; k < 3; k++) n = put32(b, n, 2, 0);
    n = put32(b, n, 1000000000, 0);
    n = put32(b, n, 0, 0);
    n = put32(b, n, 20, 0);
    memset(b + n, 0, 64); n += 64;
    p3d("plot3d: OVERFLOW Q, nq 10^9", DVR_PLOT3D_Q, b, n, DVR_P3D_FORTRAN4, DVR_P3D_NO, DVR_P3D_YES);
    {
        static const char *ascii[][2] = {
            { "plot3d ASCII: 1000^3", "1000 1000 1000\n1 2 3 4 5 6\n" },
            { "plot3d ASCII: 10^9 blocks", "1000000000\n2 2 2\n1 2 3\n" },
            { "plot3d ASCII: a repeat of 10^9", "2 3 4\n1000000000*0.5\n" },
        };
        for (k = 0; k < 3; k++)
            p3d(ascii[k][0], DVR_PLOT3D_XYZ, ascii[k][1], strlen(ascii[k][1]), DVR_P3D_ASCII, k == 1 ? DVR_P3D_YES : 0, 0);
    }
}

/* Polyhedral cells are named only by the owner and neighbour arrays: cell_count is not backed by
   an array of that length (unless the scalars are on the cells), so a scene must not believe it
   beyond what the faces can close. */
static void test_scene(void)
{
    static const double x[4] = { 0, 1, 0, 0 }, y[4] = { 0, 0, 1, 0 }, z[4] = { 0, 0, 0, 1 };
    static const double s[4] = { 0, 1, 2, 3 };
    static const int32_t off[5] = { 0, 3, 6, 9, 12 }, pts[12] = { 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3 };
    static const int32_t owner[4] = { 0, 0, 0, 0 };
    dvr_grid g;
    dvr_scene_desc d;
    dvr_scene *sc = NULL;
    dvr_error e;
    dvr_result r;
    static const size_t counts[] = { (size_t)1000000000, (size_t)1000000000000ULL, 5 };
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_POLYHEDRAL; g.type = DVR_TYPE_FLOAT64;
    g.point_count = 4; g.x = x; g.y = y; g.z = z; g.scalar = s;
    g.face_count = 4; g.face_offsets = off; g.face_points = pts; g.owner = owner;
    g.index_type = DVR_INDEX_INT32;
    memset(&d, 0, sizeof d);
    d.grids = &g; d.grid_count = 1;
    if (!use_malloc) d.allocator = ac_allocator(&C);
    for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) {
        char what[64];
        g.cell_count = counts[i];
        snprintf(what, sizeof what, "scene: polyhedral, %zu cells", counts[i]);
        ac_reset(&C, 0);
        r = dvr_scene_create(&d, &sc, &e);
        CHECK_MSG(r != DVR_OK && strstr(e.message, "cell_count"), "%s: %s (%s)", what,
                  dvr_result_string(r), e.message);
        CHECK(sc == NULL);
        check_result(what, r, &e, 4 * 3 * 8 + sizeof off + sizeof pts + sizeof owner);
    }
    /* the same faces as one tetrahedron are fine, and so is a cell count the faces could give a
       face each (cells without faces draw nothing) */
    g.cell_count = 4;
    ac_reset(&C, 0);
    r = dvr_scene_create(&d, &sc, &e);
    CHECK_MSG(r == DVR_OK, "four cells: %s", e.message);
    dvr_scene_destroy(sc);
    g.cell_count = 1;
    ac_reset(&C, 0);
    r = dvr_scene_create(&d, &sc, &e);
    CHECK_MSG(r == DVR_OK, "one tetrahedron: %s", e.message);
    dvr_scene_destroy(sc);
}

int main(int argc, char **argv)
{
    use_malloc = argc > 1 && strcmp(argv[1], "--malloc") == 0;
    ac_init(&C);
    C.max_bytes = (size_t)64 << 20;
    test_vtk();
    test_text_formats();
    test_plot3d();
    test_scene();
    ac_destroy(&C);
    return test_summary();
}
