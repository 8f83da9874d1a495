/* tests/fuzz/fuzz_mesh.h - the checks the mesh-reader harnesses share: what
   tools/dvr_io.h promises of a mesh it returns, checked independently of
   the reader (every index in range, the counts consistent), and that a
   failure leaves the mesh all zero with a message. */
#ifndef DVR_FUZZ_MESH_H
#define DVR_FUZZ_MESH_H
#include "fuzz.h"

static int64_t fuzz_index(const void *a, dvr_index_type t, size_t i)
{
    return t == DVR_INDEX_INT64 ? ((const int64_t *)a)[i] : ((const int32_t *)a)[i];
}

static void fuzz_check_mesh(dvr_result r, const dvr_io_mesh *m, const dvr_error *err)
{
    const dvr_grid *g = &m->grid;
    FUZZ_ASSERT_MESSAGE(r, *err);
    if (r != DVR_OK) {
        static const dvr_io_mesh zero;
        FUZZ_ASSERT(!memcmp(m, &zero, sizeof zero));
        return;
    }
    FUZZ_ASSERT(g->type == DVR_TYPE_FLOAT32 || g->type == DVR_TYPE_FLOAT64);
    FUZZ_ASSERT(m->summary[0] != '\0');
    switch (g->kind) {
    case DVR_GRID_CURVILINEAR:
        FUZZ_ASSERT(g->ni >= 2 && g->nj >= 2 && g->nk >= 2);
        FUZZ_ASSERT(g->point_count == 0   /* optional for the structured kinds */
                    || g->point_count == (size_t)g->ni * (size_t)g->nj * (size_t)g->nk);
        FUZZ_ASSERT(g->x && g->y && g->z && g->scalar);
        break;
    case DVR_GRID_RECTILINEAR:
        FUZZ_ASSERT(g->ni >= 2 && g->nj >= 2 && g->nk >= 2);
        FUZZ_ASSERT(g->x && g->y && g->z && g->scalar);
        break;
    case DVR_GRID_UNSTRUCTURED: {
        size_t at = 0, counts[4] = { 0, 0, 0, 0 };
        FUZZ_ASSERT(g->cells && g->scalar && g->cell_count >= 1);
        for (size_t c = 0; c < g->cell_count; c++) {
            int t = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA;
            size_t n = t == DVR_CELL_TETRA ? 4 : t == DVR_CELL_HEXAHEDRON ? 8
                     : t == DVR_CELL_WEDGE ? 6 : t == DVR_CELL_PYRAMID ? 5 : 0;
            FUZZ_ASSERT(n != 0);
            counts[t == DVR_CELL_TETRA ? 0 : t == DVR_CELL_HEXAHEDRON ? 1 : t == DVR_CELL_WEDGE ? 2 : 3]++;
            for (size_t k = 0; k < n; k++) {
                int64_t v = fuzz_index(g->cells, g->index_type, at + k);
                FUZZ_ASSERT(v >= 0 && (uint64_t)v < g->point_count);
            }
            at += n;
        }
        if (g->cell_types)
            for (int t = 0; t < 4; t++) FUZZ_ASSERT(counts[t] == m->cell_type_counts[t]);
        break;
    }
    case DVR_GRID_SURFACE:
        FUZZ_ASSERT(g->triangles || g->triangle_count == 0);
        for (size_t i = 0; i < 3 * g->triangle_count; i++) {
            int64_t v = fuzz_index(g->triangles, g->index_type, i);
            FUZZ_ASSERT(v >= 0 && (uint64_t)v < g->point_count);
        }
        break;
    default:
        FUZZ_ASSERT(!"a kind the readers never make");
    }
}

/* Parses, checks, frees (twice: the second is documented as harmless). */
static void fuzz_mesh(const uint8_t *data, size_t size, dvr_io_format format,
                      const dvr_io_options *options)
{
    dvr_io_mesh m;
    dvr_error err;
    dvr_result r = dvr_io_parse(data, size, "fuzz", format, options, &m, &err);
    fuzz_check_mesh(r, &m, &err);
    dvr_io_mesh_free(&m);
    dvr_io_mesh_free(&m);
}
#endif
