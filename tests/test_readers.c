/* test_readers.c - the mesh file readers of tools/dvr_io.h: the real files
   of ../shared/data (skipped when absent), files written here in every
   variant read back value for value, and bad input of every kind (each
   truncation length, random byte flips, wrong counts, indices out of
   range, unsupported cell types): an error with a message, never a crash.

   cc -std=c99 -D_POSIX_C_SOURCE=200809L -I. tests/test_readers.c -lm -lpthread */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include "../tools/dvr_io.h"

#include <stdarg.h>
#include <stdint.h>
#include <string.h>
#include <unistd.h>

/* ---- a growing byte buffer and VTK value writers --------------------------------- */
typedef struct tbuf {
    unsigned char *p;
    size_t n, cap;
} tbuf;

static void tb_put(tbuf *b, const void *d, size_t n)
{
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n + 1) cap *= 2;
        b->p = (unsigned char *)realloc(b->p, cap);
        if (!b->p) {
            fprintf(stderr, "out of memory\n");
            exit(2);
        }
        b->cap = cap;
    }
    memcpy(b->p + b->n, d, n);
    b->n += n;
    b->p[b->n] = 0;
}

static void tb_printf(tbuf *b, const char *fmt, ...)
{
    char line[4096];
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    tb_put(b, line, (size_t)n);
}

static void tb_be(tbuf *b, uint64_t u, int bytes)
{
    unsigned char c[8];
    int k;
    for (k = 0; k < bytes; k++) c[k] = (unsigned char)(u >> (8 * (bytes - 1 - k)));
    tb_put(b, c, (size_t)bytes);
}

/* The first `s` in b (binary data included), or NULL. */
static unsigned char *tb_find(const tbuf *b, const char *s)
{
    size_t n = strlen(s), i;
    for (i = 0; i + n <= b->n; i++)
        if (!memcmp(b->p + i, s, n)) return b->p + i;
    return NULL;
}

static void tb_free(tbuf *b)
{
    free(b->p);
    memset(b, 0, sizeof *b);
}

/* n values of a VTK type, as text (ends with a newline) or big-endian binary
   (followed by a newline, as VTK writes it). */
static void tb_vals(tbuf *b, int binary, const char *type, const double *v, size_t n)
{
    size_t i;
    int is_float = !strcmp(type, "float") || !strcmp(type, "vtktypefloat32");
    int is_double = !strcmp(type, "double") || !strcmp(type, "vtktypefloat64");
    int bytes = 4;
    if (!strcmp(type, "unsigned_char") || !strcmp(type, "char") || !strcmp(type, "vtktypeint8")
        || !strcmp(type, "vtktypeuint8"))
        bytes = 1;
    else if (!strcmp(type, "short") || !strcmp(type, "unsigned_short")
             || !strcmp(type, "vtktypeint16") || !strcmp(type, "vtktypeuint16"))
        bytes = 2;
    else if (is_double || !strcmp(type, "long") || !strcmp(type, "unsigned_long")
             || !strcmp(type, "vtktypeint64") || !strcmp(type, "vtktypeuint64"))
        bytes = 8;
    if (!strcmp(type, "bit")) {
        if (binary) {
            unsigned char byte = 0;
            for (i = 0; i < n; i++) {
                if (v[i] != 0) byte |= (unsigned char)(0x80 >> (i % 8));
                if (i % 8 == 7 || i + 1 == n) {
                    tb_put(b, &byte, 1);
                    byte = 0;
                }
            }
            tb_put(b, "\n", 1);
        } else {
            for (i = 0; i < n; i++) tb_printf(b, "%d%s", v[i] != 0, i % 9 == 8 || i + 1 == n ? "\n" : " ");
        }
        return;
    }
    for (i = 0; i < n; i++) {
        if (!binary) {
            if (is_float) tb_printf(b, "%.9g", v[i]);
            else if (is_double) tb_printf(b, "%.17g", v[i]);
            else tb_printf(b, "%lld", (long long)v[i]);
            tb_printf(b, "%s", i % 6 == 5 || i + 1 == n ? "\n" : " ");
        } else if (is_float) {
            float f = (float)v[i];
            uint32_t u;
            memcpy(&u, &f, 4);
            tb_be(b, u, 4);
        } else if (is_double) {
            uint64_t u;
            memcpy(&u, &v[i], 8);
            tb_be(b, u, 8);
        } else {
            long long s = (long long)v[i];
            uint64_t u;
            memcpy(&u, &s, 8);   /* two's complement, truncated by tb_be */
            tb_be(b, u, bytes);
        }
    }
    if (binary) tb_put(b, "\n", 1);
}

/* ---- files on disk ------------------------------------------------------------------- */
static char test_tmp[256];

static const char *tmp_path(const char *name)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", test_tmp, name);
    return path;
}

static void write_file(const char *path, const void *d, size_t n)
{
    FILE *fp = fopen(path, "wb");
    if (!fp || fwrite(d, 1, n, fp) != n || fclose(fp) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        exit(2);
    }
}

static int file_exists(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return 0;
    fclose(fp);
    return 1;
}

/* ---- grid helpers ------------------------------------------------------------------- */
static double rd(const dvr_grid *g, const void *a, size_t i)
{
    return g->type == DVR_TYPE_FLOAT64 ? ((const double *)a)[i] : (double)((const float *)a)[i];
}

static long long ri(const dvr_grid *g, const void *a, size_t i)
{
    return g->index_type == DVR_INDEX_INT64 ? (long long)((const int64_t *)a)[i]
                                            : (long long)((const int32_t *)a)[i];
}

/* Builds a scene of the mesh (and renders it small); returns 1 if both work. */
static int scene_ok(const dvr_io_mesh *m, dvr_scene_info *info_out, int render)
{
    dvr_scene *s;
    dvr_error e;
    dvr_scene_desc sd;
    int ok = 1;
    memset(&sd, 0, sizeof sd);
    sd.grids = &m->grid;
    sd.grid_count = 1;
    if (dvr_scene_create(&sd, &s, &e) != DVR_OK) {
        fprintf(stderr, "scene: %s\n", e.message);
        return 0;
    }
    if (info_out) dvr_scene_get_info(s, info_out);
    if (render) {
        dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
        float *rgba = (float *)calloc(24 * 24 * 4, sizeof(float));
        dvr_image im;
        dvr_render_desc rd0;
        double alpha = 0;
        int i;
        memset(&rd0, 0, sizeof rd0);
        dvr_tf_default(s, tf);
        rd0.tf.points = tf;
        rd0.tf.point_count = DVR_TF_DEFAULT_POINT_COUNT;
        rd0.view.rotate[0] = -60;
        im.width = im.height = 24;
        im.rgba = rgba;
        if (!rgba || dvr_render(s, &rd0, &im, NULL, &e) != DVR_OK) {
            fprintf(stderr, "render: %s\n", rgba ? e.message : "out of memory");
            ok = 0;
        } else {
            for (i = 0; i < 24 * 24; i++) alpha += rgba[4 * i + 3];
            if (!(alpha > 0)) {
                fprintf(stderr, "render: an empty image\n");
                ok = 0;
            }
        }
        free(rgba);
    }
    dvr_scene_destroy(s);
    return ok;
}

static void scalar_range(const dvr_io_mesh *m, size_t n, double *lo, double *hi)
{
    size_t i;
    *lo = INFINITY;
    *hi = -INFINITY;
    for (i = 0; i < n; i++) {
        double v = rd(&m->grid, m->grid.scalar, i);
        if (v < *lo) *lo = v;
        if (v > *hi) *hi = v;
    }
}

/* ---- the real files ------------------------------------------------------------------ */
/* The checks of each real file (the SKIP counts when it is absent). */
#define N_POST 20
#define N_BULLET 14
#define N_IRONPROT 7
#define N_RECTGRID2 11

static void test_real_files(void)
{
    char path[512];
    dvr_io_mesh m;
    dvr_error e;
    dvr_scene_info info;
    double lo, hi;
    size_t i;

    snprintf(path, sizeof path, "%s/post_tetra_vtk/post.vtk", test_data_dir());
    if (!file_exists(path)) {
        SKIP(N_POST, "no post_tetra_vtk/post.vtk (set DVR_DATA): post.vtk not read");
    } else if (dvr_io_vtk_read(path, NULL, &m, &e) != DVR_OK) {
        CHECK_MSG(0, "post.vtk: %s", e.message);
    } else {
        int all_tets = 1, t0 = test_checks();
        CHECK(m.grid.kind == DVR_GRID_UNSTRUCTURED);
        CHECK(m.grid.point_count == 2288);
        CHECK(m.grid.cell_count == 8750);
        CHECK(m.grid.type == DVR_TYPE_FLOAT32);
        CHECK(!m.grid.scalar_on_cells);
        CHECK(!strcmp(m.scalar_name, "Pressure"));
        CHECK(m.cell_type_counts[0] == 8750);
        for (i = 0; i < 8750; i++) all_tets &= m.grid.cell_types[i] == DVR_CELL_TETRA;
        CHECK(all_tets);
        scalar_range(&m, 2288, &lo, &hi);
        CHECK_NEAR(lo, 0.35537, 1e-4);
        CHECK_NEAR(hi, 1.64124, 1e-4);
        CHECK(scene_ok(&m, &info, 1));
        CHECK_NEAR(info.bounds[0], -2.8399, 1e-3);
        CHECK_NEAR(info.bounds[3], 2.8625, 1e-3);
        CHECK_NEAR(info.bounds[5], 1.1255, 1e-3);
        CHECK(info.invalid_cell_count == 0);
        dvr_io_mesh_free(&m);
        /* by name, and a name that is not there */
        CHECK(dvr_io_vtk_read(path, "Pressure", &m, &e) == DVR_OK);
        dvr_io_mesh_free(&m);
        CHECK(dvr_io_vtk_read(path, "Density", &m, &e) == DVR_ERROR_INVALID_ARGUMENT);
        CHECK_MSG(strstr(e.message, "Density") && strstr(e.message, "Pressure"), "%s", e.message);
        CHECK(m.grid.kind == 0 && m.x == NULL);
        CHECKS_RAN(t0, N_POST, "post.vtk");
    }

    snprintf(path, sizeof path, "%s/bullet_ugrid/bullet-inviscid.ugrid", test_data_dir());
    if (!file_exists(path)) {
        SKIP(N_BULLET, "no bullet_ugrid/bullet-inviscid.ugrid: the bullet not read");
    } else if (dvr_io_ugrid_read(path, DVR_IO_UGRID_DISTANCE, &m, &e) != DVR_OK) {
        CHECK_MSG(0, "bullet: %s", e.message);
    } else {
        int t0 = test_checks();
        CHECK(m.grid.kind == DVR_GRID_UNSTRUCTURED);
        CHECK(m.grid.point_count == 14504);
        CHECK(m.grid.cell_count == 76096);
        CHECK(m.cell_type_counts[0] == 76096);
        CHECK(m.grid.type == DVR_TYPE_FLOAT64);
        scalar_range(&m, 14504, &lo, &hi);
        CHECK(lo >= 0 && hi > 100 && hi < 200);   /* the cube [-100, 100]^3 */
        CHECK(scene_ok(&m, &info, 1));
        CHECK_NEAR(info.bounds[0], -100, 1e-6);
        CHECK_NEAR(info.bounds[4], 100, 1e-6);
        CHECK(info.invalid_cell_count == 0);
        dvr_io_mesh_free(&m);
        CHECK(dvr_io_ugrid_read(path, DVR_IO_UGRID_Z, &m, &e) == DVR_OK);
        if (m.grid.scalar) {
            scalar_range(&m, 14504, &lo, &hi);
            CHECK_NEAR(lo, -100, 1e-6);
            CHECK_NEAR(hi, 100, 1e-6);
        } else CHECK_MSG(0, "bullet with the z scalar: no scalar");
        dvr_io_mesh_free(&m);
        CHECKS_RAN(t0, N_BULLET, "the bullet");
    }

    snprintf(path, sizeof path, "%s/ironprot/ironProt.vtk", test_data_dir());
    if (!file_exists(path)) {
        SKIP(N_IRONPROT, "no ironprot/ironProt.vtk: ironprot not read");
    } else if (dvr_io_vtk_read(path, NULL, &m, &e) != DVR_OK) {
        CHECK_MSG(0, "ironprot: %s", e.message);
    } else {
        int t0 = test_checks();
        CHECK(m.grid.kind == DVR_GRID_RECTILINEAR);
        CHECK(m.grid.ni == 68 && m.grid.nj == 68 && m.grid.nk == 68);
        CHECK(m.grid.type == DVR_TYPE_FLOAT32);
        scalar_range(&m, (size_t)68 * 68 * 68, &lo, &hi);
        CHECK(lo == 0 && hi == 255);
        CHECK(rd(&m.grid, m.grid.x, 0) == 0 && rd(&m.grid, m.grid.x, 67) == 67);
        CHECK(scene_ok(&m, &info, 1));
        dvr_io_mesh_free(&m);
        CHECKS_RAN(t0, N_IRONPROT, "ironprot");
    }

    snprintf(path, sizeof path, "%s/rectgrid2/RectGrid2.vtk", test_data_dir());
    if (!file_exists(path)) {
        SKIP(N_RECTGRID2, "no rectgrid2/RectGrid2.vtk: RectGrid2 not read");
    } else if (dvr_io_vtk_read(path, NULL, &m, &e) != DVR_OK) {
        CHECK_MSG(0, "RectGrid2: %s", e.message);
    } else {
        double smin = INFINITY, smax = 0;
        int t0 = test_checks();
        CHECK(m.grid.kind == DVR_GRID_RECTILINEAR);
        CHECK(m.grid.ni == 47 && m.grid.nj == 33 && m.grid.nk == 11);
        for (i = 1; i < 11; i++) {
            double step = rd(&m.grid, m.grid.z, i) - rd(&m.grid, m.grid.z, i - 1);
            if (step < smin) smin = step;
            if (step > smax) smax = step;
        }
        CHECK_NEAR(smin, 0.05, 1e-5);             /* non-uniform z */
        CHECK_NEAR(smax, 0.1, 1e-5);
        CHECK_NEAR(rd(&m.grid, m.grid.x, 0), -1.22396, 1e-5);
        CHECK_NEAR(rd(&m.grid, m.grid.y, 32), 1.25, 1e-6);
        scalar_range(&m, 17061, &lo, &hi);
        CHECK_NEAR(lo, 0, 1e-6);
        CHECK_NEAR(hi, 10.3964, 1e-4);
        CHECK(scene_ok(&m, &info, 1));
        dvr_io_mesh_free(&m);
        CHECK(dvr_io_vtk_read(path, "vectors", &m, &e) == DVR_OK && m.scalar_components == 3);
        dvr_io_mesh_free(&m);
        CHECKS_RAN(t0, N_RECTGRID2, "RectGrid2");
    }
}

/* ---- the test mesh: one cell of each kind, sharing faces ----------------------------- */
/* a hexahedron (z 0..1), two wedges above it (z 1..2), a pyramid on top
   (apex 12) and a tetrahedron against a side of the pyramid (13) */
static const double mesh_pts[14][3] = {
    { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 },
    { 0, 0, 1 }, { 1, 0, 1 }, { 1, 1, 1 }, { 0, 1, 1 },
    { 0, 0, 2 }, { 1, 0, 2 }, { 1, 1, 2 }, { 0, 1, 2 },
    { 0.5, 0.5, 3 }, { 0.5, -0.5, 2.5 }
};
static const int mesh_types[5] = { 12, 13, 13, 14, 10 };
static const int mesh_np[5] = { 8, 6, 6, 5, 4 };
static const int mesh_conn[29] = { 0, 1, 2, 3, 4, 5, 6, 7,  4, 5, 6, 8, 9, 10,
                                   4, 6, 7, 8, 10, 11,  8, 9, 10, 11, 12,  8, 9, 12, 13 };

static double temp_value(size_t i, const char *stype)
{
    if (!strcmp(stype, "bit")) return (double)(i % 2);
    return (double)((i * 7) % 13);
}

typedef struct vtk_opts {
    int binary, v5;
    const char *ptype, *stype;
    int cells_only;              /* only CELL_DATA (the default scalar is then a cell one) */
    int trunc;                   /* the needed scalar last (every prefix is then invalid) */
} vtk_opts;

static void gen_header(tbuf *b, const char *version, int binary, const char *ds)
{
    tb_printf(b, "# vtk DataFile Version %s\nwritten by test_readers\n%s\nDATASET %s\n", version,
              binary ? "BINARY" : "ASCII", ds);
}

/* CELLS (both layouts) from per-cell counts and ids. */
static void gen_cells(tbuf *b, const vtk_opts *o, const char *kw, size_t ncell, const int *np,
                      const int *conn)
{
    size_t i, nconn = 0;
    double v[256];
    for (i = 0; i < ncell; i++) nconn += (size_t)np[i];
    if (o->v5) {
        size_t off = 0;
        tb_printf(b, "%s %zu %zu\nOFFSETS vtktypeint64\n", kw, ncell + 1, nconn);
        v[0] = 0;
        for (i = 0; i < ncell; i++) {
            off += (size_t)np[i];
            v[i + 1] = (double)off;
        }
        tb_vals(b, o->binary, "vtktypeint64", v, ncell + 1);
        tb_printf(b, "CONNECTIVITY vtktypeint64\n");
        for (i = 0; i < nconn; i++) v[i] = conn[i];
        tb_vals(b, o->binary, "vtktypeint64", v, nconn);
    } else {
        size_t k = 0, c = 0, j;
        tb_printf(b, "%s %zu %zu\n", kw, ncell, nconn + ncell);
        for (i = 0; i < ncell; i++) {
            v[k++] = np[i];
            for (j = 0; j < (size_t)np[i]; j++) v[k++] = conn[c++];
            if (!o->binary) {    /* one cell a line, as VTK writes them */
                for (j = 0; j < k; j++) tb_printf(b, "%s%d", j ? " " : "", (int)v[j]);
                tb_printf(b, "\n");
                k = 0;
            }
        }
        if (o->binary) tb_vals(b, 1, "int", v, k);
    }
}

static void gen_vtk_ugrid(tbuf *b, const vtk_opts *o)
{
    double v[256];
    size_t i, k;
    gen_header(b, o->v5 ? "5.1" : "2.0", o->binary, "UNSTRUCTURED_GRID");
    tb_printf(b, "FIELD FieldData 2\nProperties 1 4 float\n");
    v[0] = 1; v[1] = 1; v[2] = 1000; v[3] = 46;
    tb_vals(b, o->binary, "float", v, 4);
    tb_printf(b, "NULL_ARRAY\n");
    tb_printf(b, "POINTS 14 %s\n", o->ptype);
    for (i = 0; i < 14; i++)
        for (k = 0; k < 3; k++) v[3 * i + k] = mesh_pts[i][k];
    tb_vals(b, o->binary, o->ptype, v, 42);
    if (o->v5) tb_printf(b, "METADATA\nINFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\n"
                         "DATA 2 0 3.04138 \n\n");
    gen_cells(b, o, "CELLS", 5, mesh_np, mesh_conn);
    tb_printf(b, "CELL_TYPES 5\n");
    for (i = 0; i < 5; i++) v[i] = mesh_types[i];
    tb_vals(b, o->binary, "int", v, 5);
    if (!o->trunc) {
        tb_printf(b, "CELL_DATA 5\nFIELD FieldData 1\ncellvec 3 5 double\n");
        for (i = 0; i < 15; i++) v[i] = (double)(i % 3) + (double)(i / 3);
        tb_vals(b, o->binary, "double", v, 15);
        tb_printf(b, "SCALARS cellval short 1\nLOOKUP_TABLE default\n");
        for (i = 0; i < 5; i++) v[i] = 10 + (double)i;
        tb_vals(b, o->binary, "short", v, 5);
    }
    if (o->cells_only) return;
    tb_printf(b, "POINT_DATA 14\nVECTORS vel %s\n", o->ptype);
    for (i = 0; i < 42; i++) v[i] = (i % 3 == 0) ? 3.0 : (i % 3 == 1) ? 4.0 : 0.0;
    tb_vals(b, o->binary, o->ptype, v, 42);
    tb_printf(b, "TENSORS ten float\n");
    for (i = 0; i < 126; i++) v[i] = (double)(i % 9);
    tb_vals(b, o->binary, "float", v, 126);
    if (!o->trunc) {
        tb_printf(b, "NORMALS nrm float\n");
        for (i = 0; i < 42; i++) v[i] = (i % 3 == 2) ? 1 : 0;
        tb_vals(b, o->binary, "float", v, 42);
        tb_printf(b, "TEXTURE_COORDINATES tc 2 double\n");
        for (i = 0; i < 28; i++) v[i] = 0.25 * (double)(i % 4);
        tb_vals(b, o->binary, "double", v, 28);
        tb_printf(b, "COLOR_SCALARS cs 3\n");
        if (o->binary) {
            for (i = 0; i < 42; i++) v[i] = (double)(i * 5 % 256);
            tb_vals(b, 1, "unsigned_char", v, 42);
        } else {
            for (i = 0; i < 42; i++) v[i] = 0.5;
            tb_vals(b, 0, "float", v, 42);
        }
        tb_printf(b, "LOOKUP_TABLE mytable 2\n");
        for (i = 0; i < 8; i++) v[i] = o->binary ? 200 : 0.75;
        tb_vals(b, o->binary, o->binary ? "unsigned_char" : "float", v, 8);
    }
    tb_printf(b, "SCALARS temp %s%s\nLOOKUP_TABLE default\n", o->stype, o->v5 ? " 1" : "");
    for (i = 0; i < 14; i++) v[i] = temp_value(i, o->stype);
    tb_vals(b, o->binary, o->stype, v, 14);
    if (o->trunc) return;
    tb_printf(b, "GLOBAL_IDS ids int\n");
    for (i = 0; i < 14; i++) v[i] = (double)i;
    tb_vals(b, o->binary, "int", v, 14);
    tb_printf(b, "FIELD FieldData 3\nPressure 1 14 double\n");
    for (i = 0; i < 14; i++) v[i] = 0.1 * (double)i + 0.25;
    tb_vals(b, o->binary, "double", v, 14);
    if (o->v5) tb_printf(b, "METADATA\nCOMPONENT_NAMES\np\n\n");
    tb_printf(b, "pair 2 14 float\n");
    for (i = 0; i < 28; i++) v[i] = (i % 2) ? 12 : 5;
    tb_vals(b, o->binary, "float", v, 28);
    tb_printf(b, "other%%20name 1 14 float\n");
    for (i = 0; i < 14; i++) v[i] = -(double)i;
    tb_vals(b, o->binary, "float", v, 14);
}

/* STRUCTURED_POINTS 3 x 4 x 5: point scalars of stype, or cell scalars */
static double sp_value(size_t i) { return (double)((i * 7) % 13); }

static void gen_vtk_points(tbuf *b, int binary, const char *version, const char *stype,
                           int cells)
{
    double v[64];
    size_t i;
    int old = !strcmp(version, "1.0");
    gen_header(b, version, binary, "STRUCTURED_POINTS");
    tb_printf(b, "\nDIMENSIONS 3 4 5\n\n%s 0.5 0.25 2\nORIGIN 1 2 3\n\n",
              old ? "ASPECT_RATIO" : "SPACING");
    if (cells) {
        tb_printf(b, "CELL_DATA 24\nSCALARS c %s\nLOOKUP_TABLE default\n", stype);
        for (i = 0; i < 24; i++) v[i] = strcmp(stype, "bit") ? (double)i : (double)(i % 2);
        tb_vals(b, binary, stype, v, 24);
    } else {
        tb_printf(b, "POINT_DATA 60\nSCALARS s %s\nLOOKUP_TABLE default\n", stype);
        for (i = 0; i < 60; i++) v[i] = strcmp(stype, "bit") ? sp_value(i) : (double)(i % 2);
        tb_vals(b, binary, stype, v, 60);
    }
}

static double sg_coord(size_t i, size_t j, size_t k, int a)
{
    return a == 0 ? (double)i + 0.125 * (double)j : a == 1 ? (double)j + 0.0625 * (double)k
                                                           : 1.5 * (double)k + 0.25 * (double)i;
}

static void gen_vtk_sgrid(tbuf *b, int binary, int v5, const char *ptype)
{
    double v[256];
    size_t i, j, k, n = 0;
    gen_header(b, v5 ? "5.1" : "3.0", binary, "STRUCTURED_GRID");
    tb_printf(b, "DIMENSIONS 3 4 5\nPOINTS 60 %s\n", ptype);
    for (k = 0; k < 5; k++)
        for (j = 0; j < 4; j++)
            for (i = 0; i < 3; i++, n++) {
                v[3 * n] = sg_coord(i, j, k, 0);
                v[3 * n + 1] = sg_coord(i, j, k, 1);
                v[3 * n + 2] = sg_coord(i, j, k, 2);
            }
    tb_vals(b, binary, ptype, v, 180);
    tb_printf(b, "POINT_DATA 60\nSCALARS s double 1\nLOOKUP_TABLE default\n");
    for (i = 0; i < 60; i++) v[i] = 0.5 * (double)i;
    tb_vals(b, binary, "double", v, 60);
}

static const double rg_axes[3][5] = { { 0, 1, 3 }, { -1, 0, 0.5, 2 }, { 0, 1, 2, 4, 8 } };

static void gen_vtk_rgrid(tbuf *b, int binary, int v5)
{
    static const char *const types[3] = { "float", "double", "int" };
    static const int n[3] = { 3, 4, 5 };
    double v[64], w[180];
    size_t i;
    int a;
    gen_header(b, v5 ? "5.1" : "2.0", binary, "RECTILINEAR_GRID");
    tb_printf(b, "DIMENSIONS 3 4 5\n");
    for (a = 0; a < 3; a++) {
        tb_printf(b, "%c_COORDINATES %d %s\n", 'X' + a, n[a], types[a]);
        tb_vals(b, binary, types[a], rg_axes[a], (size_t)n[a]);
    }
    tb_printf(b, "POINT_DATA 60\nSCALARS s float\nLOOKUP_TABLE default\n");
    for (i = 0; i < 60; i++) v[i] = 0.25 * (double)i;
    tb_vals(b, binary, "float", v, 60);
    tb_printf(b, "VECTORS v float\n");
    for (i = 0; i < 180; i++) w[i] = 1;
    tb_vals(b, binary, "float", w, 180);
}

/* POLYDATA: VERTICES, LINES, a strip of 5 points, then 6 quads of a cube and
   a triangle (POLYGONS last: every shorter prefix lacks them) */
static void gen_vtk_poly(tbuf *b, int binary, int v5, int with_data, int strips)
{
    static const int vnp[1] = { 1 }, vconn[1] = { 0 };
    static const int lnp[1] = { 2 }, lconn[2] = { 0, 1 };
    static const int snp[1] = { 5 }, sconn[5] = { 0, 1, 3, 2, 8 };
    static const int pnp[7] = { 4, 4, 4, 4, 4, 4, 3 };
    static const int pconn[27] = { 0, 3, 2, 1,  4, 5, 6, 7,  0, 1, 5, 4,  1, 2, 6, 5,
                                   2, 3, 7, 6,  3, 0, 4, 7,  8, 9, 0 };
    vtk_opts o;
    double v[64];
    size_t i, k;
    memset(&o, 0, sizeof o);
    o.binary = binary;
    o.v5 = v5;
    gen_header(b, v5 ? "5.1" : "4.2", binary, "POLYDATA");
    tb_printf(b, "POINTS 10 float\n");
    for (i = 0; i < 8; i++)
        for (k = 0; k < 3; k++) v[3 * i + k] = mesh_pts[i][k];
    v[24] = 2; v[25] = 0; v[26] = 0;
    v[27] = 2; v[28] = 1; v[29] = 0.5;
    tb_vals(b, binary, "float", v, 30);
    gen_cells(b, &o, "VERTICES", 1, vnp, vconn);
    gen_cells(b, &o, "LINES", 1, lnp, lconn);
    if (strips) gen_cells(b, &o, "TRIANGLE_STRIPS", 1, snp, sconn);
    gen_cells(b, &o, "POLYGONS", 7, pnp, pconn);
    if (with_data) {
        tb_printf(b, "CELL_DATA 10\nSCALARS c float\nLOOKUP_TABLE default\n");
        for (i = 0; i < 10; i++) v[i] = (double)i;
        tb_vals(b, binary, "float", v, 10);
        tb_printf(b, "POINT_DATA 10\nNORMALS n float\n");
        for (i = 0; i < 30; i++) v[i] = 1;
        tb_vals(b, binary, "float", v, 30);
    }
}

/* tet OFF: a cube of 6 tetrahedra around its diagonal 0-7, s = x + 2y + 4z */
static const int cube_tets[6][4] = { { 0, 1, 3, 7 }, { 0, 3, 2, 7 }, { 0, 2, 6, 7 },
                                     { 0, 6, 4, 7 }, { 0, 4, 5, 7 }, { 0, 5, 1, 7 } };

static void gen_tet_off(tbuf *b)
{
    int i;
    tb_printf(b, "# a cube cut into 6 tetrahedra\n8 6\n");
    for (i = 0; i < 8; i++)
        tb_printf(b, "%d %d %d %g\n", i & 1, i >> 1 & 1, i >> 2, (i & 1) + 2.0 * (i >> 1 & 1)
                  + 4.0 * (i >> 2) + 0.5);
    for (i = 0; i < 6; i++)
        tb_printf(b, "%d %d %d %d%s\n", cube_tets[i][0], cube_tets[i][1], cube_tets[i][2],
                  cube_tets[i][3], i == 2 ? "  # a comment" : "");
}

/* OFF: the cube's 6 quads (one with a colour) and a pentagon */
static void gen_off(tbuf *b)
{
    int i;
    tb_printf(b, "OFF\n# the unit cube and a pentagon\n10 7 0\n\n");
    for (i = 0; i < 8; i++) tb_printf(b, "%d %d %d\n", i & 1, i >> 1 & 1, i >> 2);
    tb_printf(b, "2 0 0\n2 1 0.5\n");
    tb_printf(b, "4 0 2 3 1\n4 4 5 7 6 0.5 0.5 0.5 1\n4 0 1 5 4\n4 1 3 7 5\n4 3 2 6 7\n"
              "4 2 0 4 6\n5 1 8 9 3 2\n");
}

/* UGRID: the test mesh, 1-based, in UGRID's own vertex orders (pyramid: base
   1-2-5-4, apex 3; prism: triangles 1-2-3 and 4-5-6, 4 above 1), with
   boundary faces, surface ids and trailing data */
static void gen_ugrid(tbuf *b, int trailing)
{
    int i;
    tb_printf(b, "14 2 1 1 1 2 1\n");
    for (i = 0; i < 14; i++)
        tb_printf(b, "%.17g %.17g %.17g\n", mesh_pts[i][0], mesh_pts[i][1], mesh_pts[i][2]);
    tb_printf(b, "1 2 3\n1 3 4\n1 2 6 5\n");          /* boundary faces */
    tb_printf(b, "1\n1\n2\n");                         /* their surface ids */
    tb_printf(b, "9 10 13 14\n");                      /* tet */
    tb_printf(b, "9 10 13 12 11\n");                   /* pyramid: base 9-10-11-12, apex 13 */
    tb_printf(b, "5 6 7 9 10 11\n5 7 8 9 11 12\n");    /* prisms */
    tb_printf(b, "1 2 3 4 5 6 7 8\n");                 /* hex */
    if (trailing) tb_printf(b, "0 0 0 1 2 3 4\n0 0\n");
}

/* ---- round trips ------------------------------------------------------------------- */
static const char *const scalar_types[] = {
    "unsigned_char", "char", "short", "unsigned_short", "int", "unsigned_int", "long",
    "unsigned_long", "vtktypeint64", "vtktypeuint64", "float", "double", "bit", "vtkidtype",
    "vtktypeint8", "vtktypeuint8", "vtktypeint16", "vtktypeuint16", "vtktypeint32",
    "vtktypeuint32", "vtktypefloat32", "vtktypefloat64"
};
#define N_SCALAR_TYPES (sizeof scalar_types / sizeof scalar_types[0])

static int is_double_type(const char *t)
{
    return !strcmp(t, "double") || !strcmp(t, "vtktypefloat64");
}

static void check_mesh_geometry(const dvr_io_mesh *m, const char *what)
{
    size_t i, k, ok = 1;
    const dvr_grid *g = &m->grid;
    CHECK_MSG(g->kind == DVR_GRID_UNSTRUCTURED && g->point_count == 14 && g->cell_count == 5,
              "%s: kind %d, %zu points, %zu cells", what, (int)g->kind, g->point_count,
              g->cell_count);
    if (g->point_count != 14 || g->cell_count != 5) return;
    for (i = 0; i < 14; i++)
        ok &= rd(g, g->x, i) == mesh_pts[i][0] && rd(g, g->y, i) == mesh_pts[i][1]
              && rd(g, g->z, i) == mesh_pts[i][2];
    CHECK_MSG(ok, "%s: coordinates differ", what);
    ok = 1;
    for (i = 0; i < 5; i++) ok &= g->cell_types[i] == mesh_types[i];
    for (k = 0; k < 29; k++) ok &= ri(g, g->cells, k) == mesh_conn[k];
    CHECK_MSG(ok, "%s: cells differ", what);
}

static void test_vtk_ugrid_variants(void)
{
    size_t t;
    int binary, v5, pd;
    static const char *const ptypes[2] = { "float", "double" };
    for (binary = 0; binary < 2; binary++)
        for (v5 = 0; v5 < 2; v5++)
            for (pd = 0; pd < 2; pd++)
                for (t = 0; t < N_SCALAR_TYPES; t++) {
                    tbuf b = { 0, 0, 0 };
                    vtk_opts o;
                    dvr_io_mesh m;
                    dvr_error e;
                    char what[160], path[600];
                    size_t i;
                    int ok = 1, want_dbl;
                    memset(&o, 0, sizeof o);
                    o.binary = binary;
                    o.v5 = v5;
                    o.ptype = ptypes[pd];
                    o.stype = scalar_types[t];
                    gen_vtk_ugrid(&b, &o);
                    snprintf(what, sizeof what, "UNSTRUCTURED_GRID %s v%s points %s scalars %s",
                             binary ? "BINARY" : "ASCII", v5 ? "5.1" : "2.0", o.ptype, o.stype);
                    snprintf(path, sizeof path, "%s", tmp_path("ugrid.vtk"));
                    write_file(path, b.p, b.n);
                    if (dvr_io_vtk_read(path, NULL, &m, &e) != DVR_OK) {
                        CHECK_MSG(0, "%s: %s", what, e.message);
                        tb_free(&b);
                        continue;
                    }
                    check_mesh_geometry(&m, what);
                    want_dbl = pd == 1 || is_double_type(o.stype);
                    CHECK_MSG(m.grid.type == (want_dbl ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32),
                              "%s: type %d", what, (int)m.grid.type);
                    CHECK_MSG(!strcmp(m.scalar_name, "temp") && !m.grid.scalar_on_cells,
                              "%s: scalar '%s'", what, m.scalar_name);
                    for (i = 0; i < 14; i++)
                        ok &= rd(&m.grid, m.grid.scalar, i) == temp_value(i, o.stype);
                    CHECK_MSG(ok, "%s: scalar values differ", what);
                    if (t == 0 || t == 11) CHECK_MSG(scene_ok(&m, NULL, t == 0), "%s", what);
                    dvr_io_mesh_free(&m);
                    if (t != 0 && t != 11) {
                        tb_free(&b);
                        continue;
                    }
                    /* by name: a FIELD array, a cell scalar, magnitudes, an escaped name */
                    if (dvr_io_vtk_parse(b.p, b.n, what, "Pressure", &m, &e) == DVR_OK) {
                        ok = m.grid.type == DVR_TYPE_FLOAT64;
                        for (i = 0; i < 14; i++)
                            ok &= rd(&m.grid, m.grid.scalar, i) == 0.1 * (double)i + 0.25;
                        CHECK_MSG(ok, "%s: Pressure", what);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: Pressure: %s", what, e.message);
                    if (dvr_io_vtk_parse(b.p, b.n, what, "cellval", &m, &e) == DVR_OK) {
                        ok = m.grid.scalar_on_cells == 1 && m.scalar_from_cells;
                        for (i = 0; i < 5; i++) ok &= rd(&m.grid, m.grid.scalar, i) == 10 + (double)i;
                        CHECK_MSG(ok, "%s: cellval", what);
                        CHECK_MSG(scene_ok(&m, NULL, 0), "%s: cellval scene", what);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: cellval: %s", what, e.message);
                    if (dvr_io_vtk_parse(b.p, b.n, what, "vel", &m, &e) == DVR_OK) {
                        CHECK_MSG(rd(&m.grid, m.grid.scalar, 3) == 5 && m.scalar_components == 3,
                                  "%s: |vel|", what);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: vel: %s", what, e.message);
                    if (dvr_io_vtk_parse(b.p, b.n, what, "pair", &m, &e) == DVR_OK) {
                        CHECK_MSG(rd(&m.grid, m.grid.scalar, 7) == 13, "%s: |pair|", what);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: pair: %s", what, e.message);
                    if (dvr_io_vtk_parse(b.p, b.n, what, "cellvec", &m, &e) == DVR_OK) {
                        CHECK_MSG(m.grid.scalar_on_cells
                                  && fabs(rd(&m.grid, m.grid.scalar, 1) - sqrt(1 + 4 + 9)) < 1e-6,
                                  "%s: |cellvec|", what);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: cellvec: %s", what, e.message);
                    if (dvr_io_vtk_parse(b.p, b.n, what, "other name", &m, &e) == DVR_OK) {
                        CHECK_MSG(rd(&m.grid, m.grid.scalar, 5) == -5, "%s: other name", what);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: 'other name': %s", what, e.message);
                    CHECK(dvr_io_vtk_parse(b.p, b.n, what, "ids", &m, &e) == DVR_OK);
                    dvr_io_mesh_free(&m);
                    tb_free(&b);
                    /* cell data only: the default scalar is the first cell one */
                    o.cells_only = 1;
                    gen_vtk_ugrid(&b, &o);
                    if (dvr_io_vtk_parse(b.p, b.n, what, NULL, &m, &e) == DVR_OK) {
                        CHECK_MSG(!strcmp(m.scalar_name, "cellval") && m.grid.scalar_on_cells,
                                  "%s: cell default '%s'", what, m.scalar_name);
                        dvr_io_mesh_free(&m);
                    } else CHECK_MSG(0, "%s: cells only: %s", what, e.message);
                    tb_free(&b);
                }
}

static void test_vtk_structured_variants(void)
{
    static const char *const versions[4] = { "1.0", "2.0", "3.0", "5.1" };
    int binary, ver, cells;
    size_t t, i, j, k;
    for (binary = 0; binary < 2; binary++)
        for (ver = 0; ver < 4; ver++)
            for (cells = 0; cells < 2; cells++)
                for (t = 0; t < N_SCALAR_TYPES; t++) {
                    tbuf b = { 0, 0, 0 };
                    dvr_io_mesh m;
                    dvr_error e;
                    char what[160];
                    int ok = 1;
                    const char *st = scalar_types[t];
                    gen_vtk_points(&b, binary, versions[ver], st, cells);
                    snprintf(what, sizeof what, "STRUCTURED_POINTS %s %s %s %s",
                             binary ? "BINARY" : "ASCII", versions[ver], cells ? "cell" : "point",
                             st);
                    write_file(tmp_path("points.vtk"), b.p, b.n);
                    if (dvr_io_vtk_read(tmp_path("points.vtk"), NULL, &m, &e) != DVR_OK) {
                        CHECK_MSG(0, "%s: %s", what, e.message);
                        tb_free(&b);
                        continue;
                    }
                    CHECK_MSG(m.grid.kind == DVR_GRID_RECTILINEAR && m.grid.ni == 3
                              && m.grid.nj == 4 && m.grid.nk == 5, "%s", what);
                    CHECK_MSG(m.grid.type == (is_double_type(st) ? DVR_TYPE_FLOAT64
                                              : DVR_TYPE_FLOAT32), "%s: type", what);
                    for (i = 0; i < 3; i++) ok &= rd(&m.grid, m.grid.x, i) == 1 + 0.5 * (double)i;
                    for (i = 0; i < 4; i++) ok &= rd(&m.grid, m.grid.y, i) == 2 + 0.25 * (double)i;
                    for (i = 0; i < 5; i++) ok &= rd(&m.grid, m.grid.z, i) == 3 + 2 * (double)i;
                    CHECK_MSG(ok, "%s: axes", what);
                    ok = 1;
                    if (!cells) {
                        for (i = 0; i < 60; i++)
                            ok &= rd(&m.grid, m.grid.scalar, i)
                                  == (strcmp(st, "bit") ? sp_value(i) : (double)(i % 2));
                    } else if (strcmp(st, "bit")) {
                        /* corner point 0: cell 0 alone; point (1,1,1): the mean of 8 cells */
                        double mean = 0;
                        for (k = 0; k < 2; k++)
                            for (j = 0; j < 2; j++)
                                for (i = 0; i < 2; i++) mean += (double)(i + 2 * (j + 3 * k)) / 8;
                        ok &= rd(&m.grid, m.grid.scalar, 0) == 0;
                        ok &= fabs(rd(&m.grid, m.grid.scalar, 1 + 3 * (1 + 4 * 1)) - mean) < 1e-6;
                        ok &= rd(&m.grid, m.grid.scalar, 59) == 23;
                        ok &= m.scalar_from_cells && !m.grid.scalar_on_cells;
                    }
                    CHECK_MSG(ok, "%s: scalar values", what);
                    if (t == 0) CHECK_MSG(scene_ok(&m, NULL, 1), "%s: scene", what);
                    dvr_io_mesh_free(&m);
                    tb_free(&b);
                }
    for (binary = 0; binary < 2; binary++)
        for (ver = 0; ver < 2; ver++)
            for (t = 0; t < 2; t++) {
                tbuf b = { 0, 0, 0 };
                dvr_io_mesh m;
                dvr_error e;
                char what[160];
                int ok = 1;
                size_t n = 0;
                gen_vtk_sgrid(&b, binary, ver, t ? "double" : "float");
                snprintf(what, sizeof what, "STRUCTURED_GRID %s %s %s", binary ? "BINARY" : "ASCII",
                         ver ? "5.1" : "3.0", t ? "double" : "float");
                if (dvr_io_vtk_parse(b.p, b.n, what, NULL, &m, &e) != DVR_OK) {
                    CHECK_MSG(0, "%s: %s", what, e.message);
                    tb_free(&b);
                    continue;
                }
                CHECK_MSG(m.grid.kind == DVR_GRID_CURVILINEAR && m.grid.ni == 3 && m.grid.nj == 4
                          && m.grid.nk == 5 && m.grid.type == DVR_TYPE_FLOAT64, "%s", what);
                for (k = 0; k < 5; k++)
                    for (j = 0; j < 4; j++)
                        for (i = 0; i < 3; i++, n++)
                            ok &= rd(&m.grid, m.grid.x, n) == sg_coord(i, j, k, 0)
                                  && rd(&m.grid, m.grid.y, n) == sg_coord(i, j, k, 1)
                                  && rd(&m.grid, m.grid.z, n) == sg_coord(i, j, k, 2)
                                  && rd(&m.grid, m.grid.scalar, n) == 0.5 * (double)n;
                CHECK_MSG(ok, "%s: values", what);
                CHECK_MSG(scene_ok(&m, NULL, 1), "%s: scene", what);
                dvr_io_mesh_free(&m);
                tb_free(&b);
                gen_vtk_rgrid(&b, binary, ver);
                snprintf(what, sizeof what, "RECTILINEAR_GRID %s %s", binary ? "BINARY" : "ASCII",
                         ver ? "5.1" : "2.0");
                if (dvr_io_vtk_parse(b.p, b.n, what, NULL, &m, &e) != DVR_OK) {
                    CHECK_MSG(0, "%s: %s", what, e.message);
                    tb_free(&b);
                    continue;
                }
                ok = m.grid.kind == DVR_GRID_RECTILINEAR && m.grid.type == DVR_TYPE_FLOAT64;
                for (i = 0; i < 3; i++) ok &= rd(&m.grid, m.grid.x, i) == rg_axes[0][i];
                for (i = 0; i < 4; i++) ok &= rd(&m.grid, m.grid.y, i) == rg_axes[1][i];
                for (i = 0; i < 5; i++) ok &= rd(&m.grid, m.grid.z, i) == rg_axes[2][i];
                for (i = 0; i < 60; i++) ok &= rd(&m.grid, m.grid.scalar, i) == 0.25 * (double)i;
                CHECK_MSG(ok, "%s: values", what);
                CHECK_MSG(scene_ok(&m, NULL, 0), "%s: scene", what);
                dvr_io_mesh_free(&m);
                tb_free(&b);
            }
}

static void test_vtk_polydata_variants(void)
{
    int binary, v5, data;
    for (binary = 0; binary < 2; binary++)
        for (v5 = 0; v5 < 2; v5++)
            for (data = 0; data < 2; data++) {
                tbuf b = { 0, 0, 0 };
                dvr_io_mesh m;
                dvr_error e;
                char what[160];
                gen_vtk_poly(&b, binary, v5, data, 1);
                snprintf(what, sizeof what, "POLYDATA %s %s%s", binary ? "BINARY" : "ASCII",
                         v5 ? "5.1" : "4.2", data ? " with data" : "");
                write_file(tmp_path("poly.vtk"), b.p, b.n);
                if (dvr_io_surface_read(tmp_path("poly.vtk"), &m, &e) != DVR_OK) {
                    CHECK_MSG(0, "%s: %s", what, e.message);
                    tb_free(&b);
                    continue;
                }
                CHECK_MSG(m.grid.kind == DVR_GRID_SURFACE && m.grid.point_count == 10
                          && m.grid.triangle_count == 3 + 12 + 1, "%s: %zu triangles", what,
                          m.grid.triangle_count);
                if (m.grid.triangle_count == 16) {
                    const dvr_grid *g = &m.grid;
                    /* POLYGONS first: the fan of 0 3 2 1; then the strip 0 1 3 2 8:
                       (0 1 3) (3 1 2) (3 2 8) */
                    CHECK_MSG(ri(g, g->triangles, 0) == 0 && ri(g, g->triangles, 1) == 3
                              && ri(g, g->triangles, 2) == 2 && ri(g, g->triangles, 3) == 0
                              && ri(g, g->triangles, 4) == 2 && ri(g, g->triangles, 5) == 1,
                              "%s: fan", what);
                    CHECK_MSG(ri(g, g->triangles, 39) == 0 && ri(g, g->triangles, 40) == 1
                              && ri(g, g->triangles, 41) == 3 && ri(g, g->triangles, 42) == 3
                              && ri(g, g->triangles, 43) == 1 && ri(g, g->triangles, 44) == 2
                              && ri(g, g->triangles, 47) == 8, "%s: strip", what);
                }
                CHECK(m.grid.color[0] == 0.8f && m.grid.color[3] == 1.0f);
                CHECK_MSG(scene_ok(&m, NULL, 1), "%s: scene", what);
                dvr_io_mesh_free(&m);
                /* --vtk takes a POLYDATA as a surface too */
                CHECK(dvr_io_vtk_parse(b.p, b.n, what, NULL, &m, &e) == DVR_OK
                      && m.grid.kind == DVR_GRID_SURFACE);
                dvr_io_mesh_free(&m);
                tb_free(&b);
            }
}

static void test_text_formats(void)
{
    tbuf b = { 0, 0, 0 };
    dvr_io_mesh m;
    dvr_error e;
    size_t i;
    int ok = 1, k, pass;

    gen_tet_off(&b);
    write_file(tmp_path("cube.off"), b.p, b.n);
    if (dvr_io_tet_off_read(tmp_path("cube.off"), &m, &e) == DVR_OK) {
        const dvr_grid *g = &m.grid;
        CHECK(g->kind == DVR_GRID_UNSTRUCTURED && g->point_count == 8 && g->cell_count == 6
              && g->type == DVR_TYPE_FLOAT64 && !g->scalar_on_cells);
        for (i = 0; i < 8; i++)
            ok &= rd(g, g->x, i) == (double)(i & 1) && rd(g, g->z, i) == (double)(i >> 2)
                  && rd(g, g->scalar, i) == (double)(i & 1) + 2.0 * (double)(i >> 1 & 1)
                                            + 4.0 * (double)(i >> 2) + 0.5;
        for (i = 0; i < 24; i++) ok &= ri(g, g->cells, i) == cube_tets[i / 4][i % 4];
        for (i = 0; i < 6; i++) ok &= g->cell_types[i] == DVR_CELL_TETRA;
        CHECK_MSG(ok, "tet OFF values");
        CHECK(scene_ok(&m, NULL, 1));
        dvr_io_mesh_free(&m);
    } else CHECK_MSG(0, "tet OFF: %s", e.message);
    tb_free(&b);

    gen_off(&b);
    write_file(tmp_path("surface.off"), b.p, b.n);
    for (pass = 0; pass < 2; pass++) {
        dvr_result r = pass ? dvr_io_surface_read(tmp_path("surface.off"), &m, &e)
                            : dvr_io_off_read(tmp_path("surface.off"), &m, &e);
        if (r == DVR_OK) {
            const dvr_grid *g = &m.grid;
            CHECK(g->kind == DVR_GRID_SURFACE && g->point_count == 10 && g->triangle_count == 15);
            CHECK(ri(g, g->triangles, 0) == 0 && ri(g, g->triangles, 1) == 2
                  && ri(g, g->triangles, 2) == 3 && ri(g, g->triangles, 3) == 0
                  && ri(g, g->triangles, 4) == 3 && ri(g, g->triangles, 5) == 1);
            CHECK(ri(g, g->triangles, 12 * 3) == 1 && ri(g, g->triangles, 12 * 3 + 2) == 9
                  && ri(g, g->triangles, 14 * 3 + 2) == 2);   /* the pentagon's fan */
            CHECK(rd(g, g->z, 9) == 0.5);
            CHECK(scene_ok(&m, NULL, 1));
            dvr_io_mesh_free(&m);
        } else CHECK_MSG(0, "OFF: %s", e.message);
    }
    tb_free(&b);

    gen_ugrid(&b, 1);
    write_file(tmp_path("mesh.ugrid"), b.p, b.n);
    for (k = 0; k < 4; k++) {
        static const dvr_io_ugrid_scalar which[4] = { DVR_IO_UGRID_DISTANCE, DVR_IO_UGRID_X,
                                                      DVR_IO_UGRID_Y, DVR_IO_UGRID_Z };
        if (dvr_io_ugrid_read(tmp_path("mesh.ugrid"), which[k], &m, &e) != DVR_OK) {
            CHECK_MSG(0, "UGRID: %s", e.message);
            continue;
        }
        {
            const dvr_grid *g = &m.grid;
            double cx = 0, cy = 0, cz = 0;
            size_t c, off = 0;
            ok = g->kind == DVR_GRID_UNSTRUCTURED && g->point_count == 14 && g->cell_count == 5;
            CHECK_MSG(ok, "UGRID: kind %d, %zu points, %zu cells", (int)g->kind, g->point_count,
                      g->cell_count);
            if (!ok) {
                dvr_io_mesh_free(&m);
                continue;
            }
            for (i = 0; i < 14; i++) {
                cx += mesh_pts[i][0] / 14;
                cy += mesh_pts[i][1] / 14;
                cz += mesh_pts[i][2] / 14;
            }
            for (i = 0; i < 14; i++) {
                double want = k == 1 ? mesh_pts[i][0] : k == 2 ? mesh_pts[i][1] : k == 3
                              ? mesh_pts[i][2] : sqrt(pow(mesh_pts[i][0] - cx, 2)
                                                      + pow(mesh_pts[i][1] - cy, 2)
                                                      + pow(mesh_pts[i][2] - cz, 2));
                ok &= fabs(rd(g, g->scalar, i) - want) < 1e-12;
            }
            CHECK_MSG(ok, "UGRID scalar %d", k);
            /* cells in file order: tet, pyramid, prism, prism, hex; the vertex
               orders checked against the geometry, not against a table */
            CHECK(g->cell_types[0] == DVR_CELL_TETRA && g->cell_types[1] == DVR_CELL_PYRAMID
                  && g->cell_types[2] == DVR_CELL_WEDGE && g->cell_types[3] == DVR_CELL_WEDGE
                  && g->cell_types[4] == DVR_CELL_HEXAHEDRON);
            for (c = 0; c < 5; c++) {
                int np = g->cell_types[c] == DVR_CELL_TETRA ? 4 : g->cell_types[c] == DVR_CELL_PYRAMID
                         ? 5 : g->cell_types[c] == DVR_CELL_WEDGE ? 6 : 8;
                long long p[8];
                int j;
                for (j = 0; j < np; j++) p[j] = ri(g, g->cells, off + (size_t)j);
                off += (size_t)np;
                if (g->cell_types[c] == DVR_CELL_PYRAMID) {
                    /* VTK: base 0-1-2-3 in cyclic order (no diagonal between
                       neighbours), apex 4 */
                    int cyc = 1;
                    for (j = 0; j < 4; j++) {
                        const double *a = mesh_pts[p[j]], *bb = mesh_pts[p[(j + 1) % 4]];
                        double d2 = pow(a[0] - bb[0], 2) + pow(a[1] - bb[1], 2);
                        cyc &= fabs(d2 - 1) < 1e-12 && a[2] == 2 && bb[2] == 2;
                    }
                    CHECK_MSG(cyc && p[4] == 12, "UGRID pyramid -> VTK: %lld %lld %lld %lld %lld",
                              p[0], p[1], p[2], p[3], p[4]);
                }
                if (g->cell_types[c] == DVR_CELL_WEDGE) {
                    /* VTK: 3 above 0, 4 above 1, 5 above 2 */
                    int above = 1;
                    for (j = 0; j < 3; j++)
                        above &= mesh_pts[p[j + 3]][0] == mesh_pts[p[j]][0]
                                 && mesh_pts[p[j + 3]][1] == mesh_pts[p[j]][1]
                                 && mesh_pts[p[j + 3]][2] > mesh_pts[p[j]][2];
                    CHECK_MSG(above, "UGRID prism -> VTK: %lld %lld %lld %lld %lld %lld", p[0],
                              p[1], p[2], p[3], p[4], p[5]);
                }
                if (g->cell_types[c] == DVR_CELL_HEXAHEDRON)
                    for (j = 0; j < 8; j++) CHECK(p[j] == j);
            }
            CHECK(scene_ok(&m, NULL, k == 0));
        }
        dvr_io_mesh_free(&m);
    }
    CHECK(!dvr_io_ugrid_scalar_from_name("w", (dvr_io_ugrid_scalar *)&k));
    tb_free(&b);
}

/* ---- bad input --------------------------------------------------------------------- */
enum { P_VTK, P_TET_OFF, P_OFF, P_UGRID, P_SURFACE };

static dvr_result parse_any(int kind, const void *d, size_t n, const char *name,
                            const char *array, dvr_io_mesh *m, dvr_error *e)
{
    switch (kind) {
    case P_VTK: return dvr_io_vtk_parse(d, n, name, array, m, e);
    case P_TET_OFF: return dvr_io_tet_off_parse(d, n, name, m, e);
    case P_OFF: return dvr_io_off_parse(d, n, name, m, e);
    case P_UGRID: return dvr_io_ugrid_parse(d, n, name, DVR_IO_UGRID_DISTANCE, m, e);
    default: return dvr_io_surface_parse(d, n, name, m, e);
    }
}

/* A failure must come with a message naming the data and the mesh must be
   empty; a success must give a mesh dvr accepts or refuses, never a crash. */
static int check_outcome(dvr_result r, const dvr_io_mesh *m, const dvr_error *e,
                         const char *name)
{
    if (r != DVR_OK) {
        if (!e->message[0] || !strstr(e->message, name) || e->code != r || m->x || m->grid.kind) {
            fprintf(stderr, "bad failure %d: '%s'\n", (int)r, e->message);
            return 0;
        }
        return 1;
    }
    {
        dvr_scene *s;
        dvr_error se;
        dvr_scene_desc sd;
        memset(&sd, 0, sizeof sd);
        sd.grids = &m->grid;
        sd.grid_count = 1;
        if (dvr_scene_create(&sd, &s, &se) == DVR_OK) dvr_scene_destroy(s);
        else if (!se.message[0]) return 0;
    }
    return 1;
}

/* The start of the last token before end (binary: the byte before end). */
static size_t last_token_start(const tbuf *b, size_t end, int binary)
{
    size_t i = end;
    if (binary) return end - 1;
    while (i > 0 && (b->p[i - 1] == ' ' || b->p[i - 1] == '\n' || b->p[i - 1] == '\t')) i--;
    while (i > 0 && !(b->p[i - 1] == ' ' || b->p[i - 1] == '\n' || b->p[i - 1] == '\t')) i--;
    return i;
}

/* Every prefix shorter than must_fail fails with a message; the longer ones
   may succeed (a shortened last number is still a number). */
static void truncations(int kind, const tbuf *b, size_t must_fail, const char *what)
{
    size_t len, bad = 0, unexpected_ok = 0;
    for (len = 0; len < b->n; len++) {
        dvr_io_mesh m;
        dvr_error e;
        dvr_result r;
        unsigned char *copy = (unsigned char *)malloc(len ? len : 1);  /* exact size, for ASan */
        memcpy(copy, b->p, len);
        memset(&e, 0, sizeof e);
        r = parse_any(kind, copy, len, what, NULL, &m, &e);
        if (!check_outcome(r, &m, &e, what)) bad++;
        if (r == DVR_OK && len < must_fail) {
            if (unexpected_ok++ < 3)
                fprintf(stderr, "%s: the prefix of %zu bytes (of %zu) was accepted\n", what, len,
                        b->n);
        }
        dvr_io_mesh_free(&m);
        free(copy);
    }
    CHECK_MSG(bad == 0, "%s: %zu truncations misbehaved", what, bad);
    CHECK_MSG(unexpected_ok == 0, "%s: %zu truncations accepted", what, unexpected_ok);
}

static uint32_t rng_state = 12345u;
static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

static void flips(int kind, const tbuf *b, int rounds, const char *array, const char *what)
{
    int i, bad = 0, ok = 0;
    unsigned char *copy = (unsigned char *)malloc(b->n);
    for (i = 0; i < rounds; i++) {
        dvr_io_mesh m;
        dvr_error e;
        dvr_result r;
        int f, nf = 1 + (int)(rng() % 4);
        memcpy(copy, b->p, b->n);
        for (f = 0; f < nf; f++) {
            size_t at = rng() % b->n;
            uint32_t how = rng() % 4;
            if (how == 0) copy[at] = (unsigned char)rng();
            else if (how == 1) copy[at] ^= (unsigned char)(1u << (rng() % 8));
            else if (how == 2) copy[at] = (unsigned char)("0123456789-.e \n#"[rng() % 16]);
            else copy[at] = (unsigned char)('0' + rng() % 10);
        }
        memset(&e, 0, sizeof e);
        r = parse_any(kind, copy, b->n, what, array, &m, &e);
        if (!check_outcome(r, &m, &e, what)) bad++;
        ok += r == DVR_OK;
        dvr_io_mesh_free(&m);
    }
    free(copy);
    CHECK_MSG(bad == 0, "%s: %d of %d flipped files misbehaved", what, bad, rounds);
    (void)ok;
}

static void test_truncations_and_flips(void)
{
    int binary, v5;
    for (binary = 0; binary < 2; binary++)
        for (v5 = 0; v5 < 2; v5++) {
            tbuf b = { 0, 0, 0 };
            vtk_opts o;
            char what[96];
            memset(&o, 0, sizeof o);
            o.binary = binary;
            o.v5 = v5;
            o.ptype = "float";
            o.stype = binary ? "short" : "double";
            o.trunc = 1;
            gen_vtk_ugrid(&b, &o);
            snprintf(what, sizeof what, "trunc-ugrid-%s-%s.vtk", binary ? "bin" : "ascii",
                     v5 ? "5.1" : "2.0");
            truncations(P_VTK, &b, last_token_start(&b, b.n, binary), what);
            tb_free(&b);
            o.trunc = 0;
            gen_vtk_ugrid(&b, &o);
            snprintf(what, sizeof what, "flip-ugrid-%s-%s.vtk", binary ? "bin" : "ascii",
                     v5 ? "5.1" : "2.0");
            flips(P_VTK, &b, 1500, NULL, what);
            flips(P_VTK, &b, 300, "cellval", what);
            tb_free(&b);
            gen_vtk_poly(&b, binary, v5, 0, 0);   /* POLYGONS the only surface */
            snprintf(what, sizeof what, "poly-%s-%s.vtk", binary ? "bin" : "ascii", v5 ? "5.1" : "4.2");
            truncations(P_SURFACE, &b, last_token_start(&b, b.n, binary), what);
            flips(P_SURFACE, &b, 800, NULL, what);
            tb_free(&b);
            gen_vtk_points(&b, binary, v5 ? "5.1" : "1.0", "unsigned_char", 0);
            snprintf(what, sizeof what, "points-%s-%s.vtk", binary ? "bin" : "ascii", v5 ? "5.1" : "1.0");
            truncations(P_VTK, &b, last_token_start(&b, b.n, binary), what);
            flips(P_VTK, &b, 800, NULL, what);
            tb_free(&b);
            gen_vtk_sgrid(&b, binary, v5, "float");
            snprintf(what, sizeof what, "sgrid-%s.vtk", binary ? "bin" : "ascii");
            truncations(P_VTK, &b, last_token_start(&b, b.n, binary), what);
            flips(P_VTK, &b, 500, NULL, what);
            tb_free(&b);
            gen_vtk_rgrid(&b, binary, v5);
            snprintf(what, sizeof what, "rgrid-%s.vtk", binary ? "bin" : "ascii");
            flips(P_VTK, &b, 500, NULL, what);
            tb_free(&b);
        }
    {
        tbuf b = { 0, 0, 0 };
        size_t end;
        gen_tet_off(&b);
        truncations(P_TET_OFF, &b, last_token_start(&b, b.n, 0), "cube.off");
        flips(P_TET_OFF, &b, 1500, NULL, "cube.off");
        tb_free(&b);
        gen_off(&b);
        truncations(P_OFF, &b, last_token_start(&b, b.n, 0), "surface.off");
        flips(P_OFF, &b, 1500, NULL, "surface.off");
        flips(P_SURFACE, &b, 300, NULL, "surface.off");
        tb_free(&b);
        gen_ugrid(&b, 0);
        end = b.n;
        tb_free(&b);
        gen_ugrid(&b, 1);
        truncations(P_UGRID, &b, last_token_start(&b, end, 0), "mesh.ugrid");
        flips(P_UGRID, &b, 1500, NULL, "mesh.ugrid");
        tb_free(&b);
    }
}

/* parse text (a C string) and expect a failure with code and the words. */
static void expect_fail(int kind, const char *text, const char *array, dvr_result code,
                        const char *w1, const char *w2, const char *label)
{
    dvr_io_mesh m;
    dvr_error e;
    dvr_result r;
    memset(&e, 0, sizeof e);
    r = parse_any(kind, text, strlen(text), "bad.file", array, &m, &e);
    CHECK_MSG(r == code, "%s: result %d, expected %d (%s)", label, (int)r, (int)code, e.message);
    CHECK_MSG(r == DVR_OK || (strstr(e.message, "bad.file") && (!w1 || strstr(e.message, w1))
                              && (!w2 || strstr(e.message, w2))),
              "%s: message '%s' lacks '%s' / '%s'", label, e.message, w1 ? w1 : "",
              w2 ? w2 : "");
    if (r == DVR_OK) dvr_io_mesh_free(&m);
}

/* b's text with the first `from` replaced by `to` (a C string, static). */
static const char *replaced(const tbuf *b, const char *from, const char *to)
{
    static char out[65536];
    const char *at = strstr((const char *)b->p, from);
    size_t pre;
    if (!at || b->n + strlen(to) >= sizeof out) return "";
    pre = (size_t)(at - (const char *)b->p);
    memcpy(out, b->p, pre);
    strcpy(out + pre, to);
    strcat(out + pre, at + strlen(from));
    return out;
}

static void test_bad_input(void)
{
    tbuf b = { 0, 0, 0 }, bb = { 0, 0, 0 };
    vtk_opts o;
    dvr_io_mesh m;
    dvr_error e;
    memset(&o, 0, sizeof o);
    o.ptype = "float";
    o.stype = "float";
    gen_vtk_ugrid(&b, &o);      /* ASCII 2.0 */

    /* the file as written works */
    expect_fail(P_VTK, (const char *)b.p, NULL, DVR_OK, NULL, NULL, "good VTK");
    /* wrong counts */
    expect_fail(P_VTK, replaced(&b, "POINTS 14", "POINTS 15"), NULL, DVR_ERROR_FORMAT,
                "line", "POINTS", "POINTS count too large");
    expect_fail(P_VTK, replaced(&b, "POINTS 14", "POINTS 13"), NULL, DVR_ERROR_FORMAT,
                "line", NULL, "POINTS count too small");
    expect_fail(P_VTK, replaced(&b, "CELL_TYPES 5", "CELL_TYPES 4"), NULL, DVR_ERROR_FORMAT,
                "CELL_TYPES 4", "5 cells", "CELL_TYPES count");
    expect_fail(P_VTK, replaced(&b, "CELLS 5 34", "CELLS 5 33"), NULL, DVR_ERROR_FORMAT,
                "line", NULL, "CELLS size");
    expect_fail(P_VTK, replaced(&b, "POINT_DATA 14", "POINT_DATA 13"), NULL, DVR_ERROR_FORMAT,
                "POINT_DATA 13", "14 points", "POINT_DATA count");
    expect_fail(P_VTK, replaced(&b, "CELL_DATA 5", "CELL_DATA 6"), NULL, DVR_ERROR_FORMAT,
                "CELL_DATA 6", "5 cells", "CELL_DATA count");
    expect_fail(P_VTK, replaced(&b, "cellvec 3 5", "cellvec 3 9"), "cellvec", DVR_ERROR_FORMAT,
                "cellvec", "9 tuples", "FIELD tuples");
    /* absurd counts: refused before allocating */
    expect_fail(P_VTK, replaced(&b, "POINTS 14", "POINTS 999999999999"), NULL, DVR_ERROR_FORMAT,
                "cannot fit", NULL, "absurd POINTS");
    expect_fail(P_VTK, replaced(&b, "CELLS 5 34", "CELLS 5 4000000000000"), NULL,
                DVR_ERROR_FORMAT, "cannot fit", NULL, "absurd CELLS");
    expect_fail(P_VTK, replaced(&b, "FieldData 2", "FieldData 9000000000000000"), NULL,
                DVR_ERROR_FORMAT, NULL, NULL, "absurd FIELD");
    /* indices out of range, unsupported cell types */
    expect_fail(P_VTK, replaced(&b, "4 8 9 12 13", "4 8 9 12 14"), NULL, DVR_ERROR_FORMAT,
                "cell 4", "index 14", "index out of range");
    expect_fail(P_VTK, replaced(&b, "4 8 9 12 13", "4 8 9 12 -1"), NULL, DVR_ERROR_FORMAT,
                "cell 4", "index -1", "negative index");
    expect_fail(P_VTK, replaced(&b, "CELL_TYPES 5\n12", "CELL_TYPES 5\n5"), NULL,
                DVR_ERROR_UNSUPPORTED, "cell 0", "type 5 (triangle)", "a triangle");
    expect_fail(P_VTK, replaced(&b, "14 10\n", "14 42\n"), NULL, DVR_ERROR_UNSUPPORTED,
                "cell 4", "type 42 (polyhedron)", "a polyhedron");
    expect_fail(P_VTK, replaced(&b, "12 13 13 14 10", "12 13 13 14 12"), NULL, DVR_ERROR_FORMAT,
                "cell 4", "hexahedron", "wrong point count for the type");
    /* keywords, header, types */
    expect_fail(P_VTK, replaced(&b, "SCALARS temp", "SCALERS temp"), NULL, DVR_ERROR_FORMAT,
                "'SCALERS'", "line", "unknown keyword");
    expect_fail(P_VTK, replaced(&b, "CELL_TYPES", "CELL_TYPOS"), NULL, DVR_ERROR_FORMAT,
                "'CELL_TYPOS'", "UNSTRUCTURED_GRID", "unknown geometry keyword");
    expect_fail(P_VTK, replaced(&b, "Version 2.0", "Version 6.0"), NULL, DVR_ERROR_UNSUPPORTED,
                "6.0", "line 1", "version 6");
    expect_fail(P_VTK, replaced(&b, "# vtk", "# vtx"), NULL, DVR_ERROR_FORMAT, "line 1", NULL,
                "magic");
    expect_fail(P_VTK, replaced(&b, "ASCII", "TEXT"), NULL, DVR_ERROR_FORMAT, "ASCII or BINARY",
                "'TEXT'", "encoding");
    expect_fail(P_VTK, replaced(&b, "UNSTRUCTURED_GRID", "HYPERGRID"), NULL,
                DVR_ERROR_UNSUPPORTED, "'HYPERGRID'", NULL, "dataset type");
    expect_fail(P_VTK, replaced(&b, "POINTS 14 float", "POINTS 14 quad"), NULL, DVR_ERROR_FORMAT,
                "'quad'", "data type", "unknown data type");
    expect_fail(P_VTK, replaced(&b, "Pressure 1 14 double", "Pressure 1 14 string"), NULL,
                DVR_ERROR_UNSUPPORTED, "string", NULL, "string array");
    expect_fail(P_VTK, replaced(&b, "LOOKUP_TABLE default\n0", "0"), NULL, DVR_ERROR_FORMAT,
                "LOOKUP_TABLE", NULL, "SCALARS without LOOKUP_TABLE");
    expect_fail(P_VTK, replaced(&b, "POINTS 14 float\n0", "POINTS 14 float\nx"), NULL, DVR_ERROR_FORMAT,
                "'x'", "line", "a word among the points");
    expect_fail(P_VTK, (const char *)b.p, "nosuch", DVR_ERROR_INVALID_ARGUMENT, "'nosuch'",
                "'temp' (point)", "no array of the name");
    /* NaN coordinates are read (dvr skips the cells) */
    {
        const char *t = replaced(&b, "0.5 -0.5 2.5", "nan -0.5 2.5");
        if (dvr_io_vtk_parse(t, strlen(t), "nan.vtk", NULL, &m, &e) == DVR_OK) {
            dvr_scene_info info;
            CHECK(isnan(rd(&m.grid, m.grid.x, 13)));
            CHECK(scene_ok(&m, &info, 0) && info.invalid_cell_count == 1);
            dvr_io_mesh_free(&m);
        } else CHECK_MSG(0, "nan: %s", e.message);
    }
    /* a surface must be POLYDATA or OFF */
    expect_fail(P_SURFACE, (const char *)b.p, NULL, DVR_ERROR_FORMAT, "UNSTRUCTURED_GRID",
                "POLYDATA", "volume as a surface");
    tb_free(&b);

    /* binary: byte offsets; truncated data */
    o.binary = 1;
    gen_vtk_ugrid(&b, &o);
    {
        size_t cut = (size_t)(tb_find(&b, "CELLS") - b.p) - 10;
        dvr_result r = dvr_io_vtk_parse(b.p, cut, "cut.vtk", NULL, &m, &e);
        CHECK_MSG(r == DVR_ERROR_FORMAT && strstr(e.message, "byte offset")
                  && strstr(e.message, "POINTS") && strstr(e.message, "cut.vtk"), "%s", e.message);
    }
    tb_free(&b);
    /* binary: an absurd count in a v5 OFFSETS */
    o.v5 = 1;
    gen_vtk_ugrid(&b, &o);
    tb_put(&bb, b.p, b.n);
    {
        unsigned char *at = tb_find(&bb, "CELLS 6 29");
        dvr_result r;
        memcpy(at, "CELLS 9 29", 10);
        r = dvr_io_vtk_parse(bb.p, bb.n, "v5.vtk", NULL, &m, &e);
        CHECK_MSG(r == DVR_ERROR_FORMAT, "v5 OFFSETS count: %s", e.message);
    }
    tb_free(&bb);
    tb_free(&b);

    /* tet OFF */
    gen_tet_off(&b);
    expect_fail(P_TET_OFF, replaced(&b, "8 6\n", "8 7\n"), NULL, DVR_ERROR_FORMAT, "tetrahedron 7 of 7",
                "end of file", "tet OFF: a tetrahedron too many");
    expect_fail(P_TET_OFF, replaced(&b, "8 6\n", "8 5\n"), NULL, DVR_ERROR_FORMAT, "end of the file",
                "line", "tet OFF: a tetrahedron too few");
    expect_fail(P_TET_OFF, replaced(&b, "8 6\n", "9 6\n"), NULL, DVR_ERROR_FORMAT, NULL, "line",
                "tet OFF: a vertex too many");
    expect_fail(P_TET_OFF, replaced(&b, "0 1 3 7", "0 1 3 8"), NULL, DVR_ERROR_FORMAT, "0 .. 7",
                "found '8'", "tet OFF: index out of range");
    expect_fail(P_TET_OFF, replaced(&b, "8 6\n", "800000000000 6\n"), NULL, DVR_ERROR_FORMAT,
                "cannot fit", NULL, "tet OFF: absurd count");
    expect_fail(P_TET_OFF, "OFF\n4 1 0\n", NULL, DVR_ERROR_FORMAT, "surface", NULL,
                "tet OFF: a surface OFF");
    expect_fail(P_TET_OFF, "", NULL, DVR_ERROR_FORMAT, "vertex count", "end of file",
                "tet OFF: empty");
    tb_free(&b);

    /* OFF surface */
    gen_off(&b);
    expect_fail(P_OFF, replaced(&b, "10 7 0", "10 8 0"), NULL, DVR_ERROR_FORMAT, "face 8",
                "end of file", "OFF: a face too many");
    expect_fail(P_OFF, replaced(&b, "10 7 0", "10 6 0"), NULL, DVR_ERROR_FORMAT, "end of the file",
                NULL, "OFF: a face too few");
    expect_fail(P_OFF, replaced(&b, "4 0 2 3 1", "2 0 2 3 1"), NULL, DVR_ERROR_FORMAT,
                "face 1", "at least 3", "OFF: a 2-gon");
    expect_fail(P_OFF, replaced(&b, "4 0 2 3 1", "4 0 2 3 10"), NULL, DVR_ERROR_FORMAT,
                "0 .. 9", "'10'", "OFF: index out of range");
    expect_fail(P_OFF, replaced(&b, "OFF", "COFF"), NULL, DVR_ERROR_UNSUPPORTED, "COFF", NULL,
                "OFF: COFF");
    expect_fail(P_OFF, replaced(&b, "OFF", "PLY"), NULL, DVR_ERROR_FORMAT, "'OFF'", "'PLY'",
                "OFF: not OFF");
    expect_fail(P_OFF, replaced(&b, "10 7 0", "10 7000000000 0"), NULL, DVR_ERROR_FORMAT,
                "cannot fit", NULL, "OFF: absurd count");
    tb_free(&b);

    /* UGRID */
    gen_ugrid(&b, 1);
    expect_fail(P_UGRID, replaced(&b, "9 10 13 14", "9 10 13 0"), NULL, DVR_ERROR_FORMAT,
                "1 .. 14", "found '0'", "UGRID: a 0 index (1-based)");
    expect_fail(P_UGRID, replaced(&b, "9 10 13 14", "9 10 13 15"), NULL, DVR_ERROR_FORMAT,
                "tetrahedron 1", "'15'", "UGRID: index out of range");
    expect_fail(P_UGRID, replaced(&b, "1 2 6 5", "1 2 6 99"), NULL, DVR_ERROR_FORMAT,
                "boundary quad", "'99'", "UGRID: boundary index");
    expect_fail(P_UGRID, replaced(&b, "14 2 1 1 1 2 1", "14 2 1 1 1 2 9"), NULL,
                DVR_ERROR_FORMAT, NULL, NULL, "UGRID: hexes too many");
    expect_fail(P_UGRID, replaced(&b, "14 2 1 1 1 2 1", "14 2 1 1 1 2 900000000000"), NULL,
                DVR_ERROR_FORMAT, "more than the", "can hold", "UGRID: absurd count");
    expect_fail(P_UGRID, replaced(&b, "14 2 1 1 1 2 1", "14 2 1 0 0 0 0"), NULL, DVR_ERROR_FORMAT,
                "no volume cells", NULL, "UGRID: surface only");
    expect_fail(P_UGRID, "14 0 0 0 0 0 0\n", NULL, DVR_ERROR_FORMAT, NULL, NULL,
                "UGRID: no cells");
    expect_fail(P_UGRID, "\x00\x00\x00\x0e\x00\x00", NULL, DVR_ERROR_FORMAT, NULL, NULL,
                "UGRID: binary (as a C string: empty)");
    {
        static const unsigned char bin[28] = { 0, 0, 0, 14, 0, 0, 0, 2 };
        dvr_result r = dvr_io_ugrid_parse(bin, sizeof bin, "bin.ugrid", DVR_IO_UGRID_X, &m, &e);
        CHECK_MSG(r == DVR_ERROR_UNSUPPORTED && strstr(e.message, "ASCII"), "%s", e.message);
    }
    tb_free(&b);

    /* files that are not there */
    CHECK(dvr_io_vtk_read(tmp_path("no_such.vtk"), NULL, &m, &e) == DVR_ERROR_IO
          && strstr(e.message, "no_such.vtk"));
    CHECK(dvr_io_ugrid_read(tmp_path("no_such.ugrid"), DVR_IO_UGRID_X, &m, &e) == DVR_ERROR_IO);
    CHECK(dvr_io_tet_off_read(tmp_path("no_such.off"), &m, &e) == DVR_ERROR_IO);
    CHECK(dvr_io_surface_read(tmp_path("no_such.off"), &m, &e) == DVR_ERROR_IO);
    CHECK(dvr_io_vtk_parse("", 0, "empty.vtk", NULL, &m, &e) == DVR_ERROR_FORMAT
          && strstr(e.message, "empty.vtk") && strstr(e.message, "line 1"));
}

/* ---- the caller's allocator ---------------------------------------------------------- */
/* Every array of a mesh and every scratch allocation come from the caller's
   allocator and go back to it; failing its n-th call, for every n, gives
   DVR_ERROR_OUT_OF_MEMORY, an empty mesh and nothing leaked. */
typedef struct counting {
    long allocs, frees, fail_at;     /* fail_at < 0: never fail */
} counting;

static void *count_alloc(size_t n, void *user)
{
    counting *c = (counting *)user;
    if (c->fail_at >= 0 && c->allocs >= c->fail_at) return NULL;
    c->allocs++;
    return malloc(n);
}

static void count_free(void *p, void *user)
{
    ((counting *)user)->frees++;
    free(p);
}

static void allocator_rounds(dvr_io_format format, const tbuf *b, const char *array,
                             const char *what)
{
    dvr_io_options o;
    dvr_io_mesh m;
    dvr_error e;
    counting c;
    long total, k, oom = 0, leaks = 0, other = 0;
    memset(&o, 0, sizeof o);
    o.allocator.alloc = count_alloc;
    o.allocator.free = count_free;
    o.allocator.user = &c;
    o.array = array;
    memset(&c, 0, sizeof c);
    c.fail_at = -1;
    CHECK_MSG(dvr_io_parse(b->p, b->n, what, format, &o, &m, &e) == DVR_OK, "%s: %s", what,
              e.message);
    CHECK_MSG(c.allocs >= 4 && c.frees < c.allocs, "%s: %ld allocations, %ld freed before the "
              "mesh is", what, c.allocs, c.frees);
    CHECK(m.allocator.alloc == count_alloc && m.allocator.user == &c);
    total = c.allocs;
    dvr_io_mesh_free(&m);
    CHECK_MSG(c.frees == c.allocs, "%s: %ld allocations, %ld frees", what, c.allocs, c.frees);
    for (k = 0; k < total; k++) {
        dvr_result r;
        c.allocs = c.frees = 0;
        c.fail_at = k;
        r = dvr_io_parse(b->p, b->n, what, format, &o, &m, &e);
        if (r == DVR_ERROR_OUT_OF_MEMORY && m.x == NULL && m.grid.kind == 0) oom++;
        else other++;
        if (r == DVR_OK) dvr_io_mesh_free(&m);
        if (c.allocs != c.frees) leaks++;
    }
    CHECK_MSG(oom == total && other == 0, "%s: %ld of %ld failed allocations gave "
              "DVR_ERROR_OUT_OF_MEMORY and an empty mesh", what, oom, total);
    CHECK_MSG(leaks == 0, "%s: %ld of %ld failed allocations leaked", what, leaks, total);
}

static void test_allocator(void)
{
    tbuf b = { NULL, 0, 0 };
    vtk_opts vo;
    dvr_io_options o;
    dvr_io_mesh m;
    dvr_error e;
    counting c;
    int binary;
    for (binary = 0; binary < 2; binary++) {
        memset(&vo, 0, sizeof vo);
        vo.binary = binary;
        vo.ptype = "double";
        vo.stype = "float";
        gen_vtk_ugrid(&b, &vo);
        allocator_rounds(DVR_IO_FORMAT_VTK, &b, NULL, binary ? "ugrid (binary).vtk" : "ugrid.vtk");
        tb_free(&b);
        gen_vtk_points(&b, binary, "3.0", "float", 1);   /* cell data made point data */
        allocator_rounds(DVR_IO_FORMAT_VTK, &b, NULL, "points.vtk");
        tb_free(&b);
        gen_vtk_poly(&b, binary, 1, 0, 1);
        allocator_rounds(DVR_IO_FORMAT_SURFACE, &b, NULL, "poly.vtk");
        tb_free(&b);
    }
    gen_vtk_rgrid(&b, 0, 0);
    allocator_rounds(DVR_IO_FORMAT_VTK, &b, NULL, "rgrid.vtk");
    tb_free(&b);
    gen_tet_off(&b);
    allocator_rounds(DVR_IO_FORMAT_TET_OFF, &b, NULL, "cube.off");
    tb_free(&b);
    gen_off(&b);
    allocator_rounds(DVR_IO_FORMAT_OFF, &b, NULL, "surface.off");
    tb_free(&b);
    gen_ugrid(&b, 1);
    allocator_rounds(DVR_IO_FORMAT_UGRID, &b, NULL, "mesh.ugrid");
    /* dvr_io_read: the file's bytes come from the allocator too */
    write_file(tmp_path("alloc.ugrid"), b.p, b.n);
    memset(&o, 0, sizeof o);
    o.allocator.alloc = count_alloc;
    o.allocator.free = count_free;
    o.allocator.user = &c;
    memset(&c, 0, sizeof c);
    c.fail_at = -1;
    CHECK(dvr_io_read(tmp_path("alloc.ugrid"), DVR_IO_FORMAT_UGRID, &o, &m, &e) == DVR_OK);
    CHECK(c.frees == 1 && c.allocs == 1 + 6);   /* the file; x, y, z, scalar, cells, types */
    dvr_io_mesh_free(&m);
    CHECK(c.frees == c.allocs);
    c.allocs = c.frees = 0;
    c.fail_at = 0;
    CHECK(dvr_io_read(tmp_path("alloc.ugrid"), DVR_IO_FORMAT_UGRID, &o, &m, &e)
          == DVR_ERROR_OUT_OF_MEMORY && strstr(e.message, "alloc.ugrid"));
    remove(tmp_path("alloc.ugrid"));
    /* half an allocator, an unknown format */
    o.allocator.free = NULL;
    CHECK(dvr_io_parse(b.p, b.n, "mesh.ugrid", DVR_IO_FORMAT_UGRID, &o, &m, &e)
          == DVR_ERROR_INVALID_ARGUMENT && strstr(e.message, "alloc and free"));
    CHECK(dvr_io_parse(b.p, b.n, "mesh.ugrid", DVR_IO_FORMAT_NONE, NULL, &m, &e)
          == DVR_ERROR_INVALID_ARGUMENT && m.x == NULL);
    CHECK(dvr_io_parse(b.p, b.n, "mesh.ugrid", DVR_IO_FORMAT_UGRID, NULL, &m, &e) == DVR_OK
          && m.grid.cell_count == 5);
    dvr_io_mesh_free(&m);
    tb_free(&b);
}

int main(void)
{
    snprintf(test_tmp, sizeof test_tmp, "%s/dvr_readers.XXXXXX",
             getenv("TMPDIR") && *getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(test_tmp)) {
        fprintf(stderr, "cannot make a temporary directory\n");
        return 2;
    }
    test_real_files();
    test_vtk_ugrid_variants();
    test_vtk_structured_variants();
    test_vtk_polydata_variants();
    test_text_formats();
    test_bad_input();
    test_truncations_and_flips();
    test_allocator();
    {
        static const char *const names[] = { "ugrid.vtk", "points.vtk", "poly.vtk", "cube.off",
                                             "surface.off", "mesh.ugrid" };
        size_t i;
        for (i = 0; i < sizeof names / sizeof names[0]; i++) remove(tmp_path(names[i]));
        rmdir(test_tmp);
    }
    return test_summary();
}
