/* fuzz_scene.c - scenes made of bytes: dvr_scene_create and dvr_render.

   The input is read as a recipe (past its end every byte reads 0):
     byte    grids: 1 + b % 3
     per grid: its kind (curvilinear, rectilinear, unstructured,
       polyhedral, surface), float or double, 32- or 64-bit indices,
       sizes (1 .. 4 vertices a way, so some grids are too thin), every
       coordinate and scalar a lattice value moved by up to a cell and a
       quarter (inverted, degenerate, folded cells, duplicate points), or a
       special value (NaN, infinities, the float and double limits,
       denormals, 3e10, ...), or 8 raw bytes, or a copy of the point before
       (duplicate points); an optional IBLANK; cells and
       triangles whose indices are mostly in range, sometimes -1, one past
       the end or huge; cell-centred scalars; grids at one place overlap
     the scene's k-d tree leaf size, models and when the hierarchy is built
     the view: rotations, scale, translation, eye distance, projection,
       transform, a restrict box and a view box (each maybe absurd)
     the transfer function: 1 .. 6 points (value, r, g, b, tau)
     the segment rule, culling, transparency epsilon, the preview (mode,
       error, box pixels, measure) and the image size (1 .. 16 a side)
   then creates the scene and renders the image. A failure must carry a
   message; a success must give finite pixels with alpha in [0, 1].
   FUZZ_COVERAGE: dvr.h . */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "fuzz.h"

#include <float.h>
#include <math.h>

#define FZ_MAX_GRIDS 3

/* A cursor over the input; past the end every read gives zeros. */
typedef struct fz_bytes {
    const uint8_t *p;
    size_t n;
} fz_bytes;

static unsigned fz_u8(fz_bytes *b)
{
    if (!b->n) return 0;
    b->n--;
    return *b->p++;
}

static unsigned fz_below(fz_bytes *b, unsigned n) { return fz_u8(b) % n; }

static double fz_raw(fz_bytes *b)
{
    uint64_t u = 0;
    double d;
    for (int k = 0; k < 8; k++) u |= (uint64_t)fz_u8(b) << (8 * k);
    memcpy(&d, &u, sizeof d);
    return d;
}

static const double fz_special[] = {
    0.0, -0.0, 1.0, -1.0, NAN, INFINITY, -INFINITY, FLT_MAX, -FLT_MAX, DBL_MAX, -DBL_MAX,
    FLT_MIN, DBL_MIN, 1e-310, 1e-40, 3e10, -3e10, 1e15, -1e15, 1e30, 1e38, 1e300, -1e300,
    1e-8, 0.5, 2.0, 1e5
};
#define FZ_SPECIALS (sizeof fz_special / sizeof fz_special[0])

/* A value near `base`: mostly base plus up to 1.25 either way, else a special or raw double
   (byte 249 is a special too, -1; for a point's x it also makes the point a duplicate). */
static double fz_value(fz_bytes *b, double base)
{
    unsigned c = fz_u8(b);
    if (c < 192) return base + ((double)c - 96) / 76.8;
    if (c < 250) return fz_special[(c - 192) % FZ_SPECIALS];
    return fz_raw(b);
}

/* A positive-ish parameter: its default (0), a special, or a byte's worth of scale. */
static double fz_param(fz_bytes *b, double unit)
{
    unsigned c = fz_u8(b);
    if (c < 64) return 0;
    if (c < 160) return unit * (double)(c - 63) / 16;
    if (c < 250) return fz_special[(c - 160) % FZ_SPECIALS];
    return fz_raw(b);
}

/* Stores v as the grid's type (a double beyond float's range becomes an infinity: the
   conversion itself would be undefined). */
static void fz_store(void *a, dvr_type t, size_t i, double v)
{
    if (t == DVR_TYPE_FLOAT64) {
        ((double *)a)[i] = v;
        return;
    }
    if (v > FLT_MAX) v = INFINITY;
    if (v < -FLT_MAX) v = -INFINITY;
    ((float *)a)[i] = (float)v;
}

static double fz_real(const void *a, dvr_type t, size_t i)
{
    return t == DVR_TYPE_FLOAT64 ? ((const double *)a)[i] : (double)((const float *)a)[i];
}

static void fz_store_index(void *a, dvr_index_type t, size_t i, int64_t v)
{
    if (t == DVR_INDEX_INT64) ((int64_t *)a)[i] = v;
    else ((int32_t *)a)[i] = (int32_t)(v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : v);
}

/* An index below n, mostly; sometimes -1, n or huge. */
static int64_t fz_index(fz_bytes *b, size_t n)
{
    unsigned c = fz_u8(b);
    if (c < 248) return (int64_t)(c % n);
    switch (c) {
    case 248: return -1;
    case 249: return (int64_t)n;
    case 250: return INT32_MAX;
    case 251: return INT64_MAX;
    case 252: return INT64_MIN;
    default: return (int64_t)((c - 253) % n);
    }
}

/* Every array of one grid, freed together. */
typedef struct fz_grid {
    void *x, *y, *z, *scalar, *cells, *faces, *points, *owner, *neighbour, *tris;
    unsigned char *types;
    int *iblank;
} fz_grid;

static void fz_grid_free(fz_grid *a)
{
    free(a->x); free(a->y); free(a->z); free(a->scalar); free(a->cells); free(a->faces);
    free(a->points); free(a->owner); free(a->neighbour); free(a->tris); free(a->types);
    free(a->iblank);
}

static void *fz_alloc(size_t n, size_t size)
{
    void *p = calloc(n ? n : 1, size);
    FUZZ_ASSERT(p);
    return p;
}

/* n points near a small lattice (offset: where the grid sits, so grids overlap or not). */
static void fz_points(fz_bytes *b, fz_grid *a, dvr_type t, size_t n, double offset)
{
    size_t es = t == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float);
    a->x = fz_alloc(n, es);
    a->y = fz_alloc(n, es);
    a->z = fz_alloc(n, es);
    for (size_t i = 0; i < n; i++) {
        int duplicate = i > 0 && b->n && b->p[0] == 249;   /* x's byte 249: point i - 1 again */
        fz_store(a->x, t, i, fz_value(b, offset + (double)(i & 1)));
        fz_store(a->y, t, i, fz_value(b, (double)(i >> 1 & 1)));
        fz_store(a->z, t, i, fz_value(b, (double)(i >> 2 & 1)));
        if (duplicate) {
            fz_store(a->x, t, i, fz_real(a->x, t, i - 1));
            fz_store(a->y, t, i, fz_real(a->y, t, i - 1));
            fz_store(a->z, t, i, fz_real(a->z, t, i - 1));
        }
    }
}

static void fz_scalars(fz_bytes *b, fz_grid *a, dvr_type t, size_t n)
{
    a->scalar = fz_alloc(n, t == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float));
    for (size_t i = 0; i < n; i++) fz_store(a->scalar, t, i, fz_value(b, (double)(i % 5) / 4));
}

static void fz_make_grid(fz_bytes *b, dvr_grid *g, fz_grid *a)
{
    static const dvr_grid_kind kinds[5] = { DVR_GRID_CURVILINEAR, DVR_GRID_RECTILINEAR,
                                            DVR_GRID_UNSTRUCTURED, DVR_GRID_POLYHEDRAL,
                                            DVR_GRID_SURFACE };
    unsigned c = fz_u8(b);
    double offset = (double)fz_below(b, 3) * 0.5;
    memset(g, 0, sizeof *g);
    g->kind = kinds[c % 5];
    g->type = (c >> 3 & 1) ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32;
    g->index_type = (c >> 4 & 1) ? DVR_INDEX_INT64 : DVR_INDEX_INT32;
    size_t is = g->index_type == DVR_INDEX_INT64 ? sizeof(int64_t) : sizeof(int32_t);
    if (c >= 250) g->kind = (dvr_grid_kind)(c == 250 ? 0 : 9);      /* an unknown kind */
    if (g->kind == DVR_GRID_CURVILINEAR || g->kind == DVR_GRID_RECTILINEAR) {
        g->ni = 1 + (int)fz_below(b, 4);
        g->nj = 1 + (int)fz_below(b, 4);
        g->nk = 1 + (int)fz_below(b, 4);
        size_t n = (size_t)g->ni * (size_t)g->nj * (size_t)g->nk;
        if (g->kind == DVR_GRID_CURVILINEAR) {
            fz_points(b, a, g->type, n, offset);
            /* the lattice itself under the moves: point (i, j, k) near (i, j, k) / 2 */
            for (size_t v = 0; v < n; v++) {
                size_t i = v % (size_t)g->ni, j = v / (size_t)g->ni % (size_t)g->nj,
                       k = v / ((size_t)g->ni * (size_t)g->nj);
                if (fz_u8(b) < 128) {
                    fz_store(a->x, g->type, v, offset + 0.5 * (double)i);
                    fz_store(a->y, g->type, v, 0.5 * (double)j);
                    fz_store(a->z, g->type, v, 0.5 * (double)k);
                }
            }
        } else {
            size_t es = g->type == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float);
            a->x = fz_alloc((size_t)g->ni, es);
            a->y = fz_alloc((size_t)g->nj, es);
            a->z = fz_alloc((size_t)g->nk, es);
            /* axes: mostly increasing, sometimes not */
            for (int i = 0; i < g->ni; i++) fz_store(a->x, g->type, (size_t)i, fz_value(b, offset + i));
            for (int j = 0; j < g->nj; j++) fz_store(a->y, g->type, (size_t)j, fz_value(b, j));
            for (int k = 0; k < g->nk; k++) fz_store(a->z, g->type, (size_t)k, fz_value(b, k));
        }
        fz_scalars(b, a, g->type, n);
        if (fz_u8(b) & 1) {
            a->iblank = (int *)fz_alloc(n, sizeof(int));
            for (size_t v = 0; v < n; v++) {
                unsigned k = fz_u8(b);
                a->iblank[v] = k < 200 ? 1 : (int)k - 230;   /* holes, fringes, walls */
            }
            g->iblank = a->iblank;
        }
        if (fz_u8(b) == 255) {         /* a window of a larger array: the same arrays, said so */
            g->array_dims[0] = g->ni;
            g->array_dims[1] = g->nj;
            g->array_dims[2] = g->nk;
            g->array_first[fz_below(b, 3)] = (int)fz_below(b, 2);
        }
    } else if (g->kind == DVR_GRID_UNSTRUCTURED) {
        static const unsigned char types[5] = { DVR_CELL_TETRA, DVR_CELL_HEXAHEDRON, DVR_CELL_WEDGE,
                                                DVR_CELL_PYRAMID, 11 };
        size_t n = 1 + fz_below(b, 16), cells = 1 + fz_below(b, 8), at = 0;
        g->point_count = n;
        fz_points(b, a, g->type, n, offset);
        g->cell_count = cells;
        a->types = (unsigned char *)fz_alloc(cells, 1);
        a->cells = fz_alloc(8 * cells, is);
        int all_tets = fz_u8(b) & 1;
        for (size_t c2 = 0; c2 < cells; c2++) {
            unsigned k = fz_u8(b);
            a->types[c2] = all_tets ? DVR_CELL_TETRA : types[k % 4 + (k == 255)];
            int np = a->types[c2] == DVR_CELL_TETRA ? 4 : a->types[c2] == DVR_CELL_HEXAHEDRON ? 8
                   : a->types[c2] == DVR_CELL_WEDGE ? 6 : a->types[c2] == DVR_CELL_PYRAMID ? 5 : 4;
            for (int p = 0; p < np; p++) fz_store_index(a->cells, g->index_type, at++, fz_index(b, n));
        }
        g->cells = a->cells;
        g->cell_types = all_tets ? NULL : a->types;
        g->scalar_on_cells = fz_u8(b) & 1;
        fz_scalars(b, a, g->type, g->scalar_on_cells ? cells : n);
    } else if (g->kind == DVR_GRID_POLYHEDRAL) {
        size_t n = 1 + fz_below(b, 16), faces = 1 + fz_below(b, 12), cells = 1 + fz_below(b, 4);
        size_t interior = fz_below(b, (unsigned)faces + 1), at = 0;
        g->point_count = n;
        fz_points(b, a, g->type, n, offset);
        g->cell_count = cells;
        g->face_count = faces;
        g->internal_face_count = interior;
        a->faces = fz_alloc(faces + 1, is);
        a->points = fz_alloc(5 * faces, is);
        a->owner = fz_alloc(faces, is);
        a->neighbour = fz_alloc(faces, is);
        fz_store_index(a->faces, g->index_type, 0, 0);
        for (size_t f = 0; f < faces; f++) {
            unsigned np = 3 + fz_below(b, 3);
            for (unsigned p = 0; p < np; p++) fz_store_index(a->points, g->index_type, at++, fz_index(b, n));
            fz_store_index(a->faces, g->index_type, f + 1,
                           fz_u8(b) == 255 ? (int64_t)at - 2 : (int64_t)at);   /* or too short */
            fz_store_index(a->owner, g->index_type, f, fz_index(b, cells));
            fz_store_index(a->neighbour, g->index_type, f, fz_index(b, cells));
        }
        g->face_offsets = a->faces;
        g->face_points = a->points;
        g->owner = a->owner;
        g->neighbour = a->neighbour;
        g->scalar_on_cells = fz_u8(b) & 1;
        fz_scalars(b, a, g->type, g->scalar_on_cells ? cells : n);
    } else if (g->kind == DVR_GRID_SURFACE) {
        size_t n = 1 + fz_below(b, 12), tris = fz_below(b, 9);
        g->point_count = n;
        fz_points(b, a, g->type, n, offset);
        g->triangle_count = tris;
        a->tris = fz_alloc(3 * tris, is);
        for (size_t i = 0; i < 3 * tris; i++) fz_store_index(a->tris, g->index_type, i, fz_index(b, n));
        g->triangles = a->tris;
        for (int k = 0; k < 4; k++) {
            unsigned v = fz_u8(b);
            g->color[k] = v == 255 ? 2.0f : (float)v / 254.0f;   /* one out of range, sometimes */
        }
    } else {                           /* an unknown kind: some arrays, so only the kind is wrong */
        g->ni = g->nj = g->nk = 2;
        fz_points(b, a, g->type, 8, offset);
        fz_scalars(b, a, g->type, 8);
    }
    g->x = a->x;
    g->y = a->y;
    g->z = a->z;
    g->scalar = a->scalar;
}

static void fz_view(fz_bytes *b, dvr_view *v)
{
    static const double angles[8] = { 0, 90, 45, -30, 180, 1e6, 1e300, 33.3 };
    memset(v, 0, sizeof *v);
    for (int k = 0; k < 3; k++) {
        unsigned c = fz_u8(b);
        v->rotate[k] = c < 200 ? (double)c * 1.8 : c < 250 ? angles[c % 8] : fz_raw(b);
    }
    v->scale = fz_param(b, 1);
    for (int k = 0; k < 3; k++) {
        unsigned c = fz_u8(b);
        v->translate[k] = c < 128 ? 0 : c < 250 ? ((double)c - 189) / 40 : fz_special[c % FZ_SPECIALS];
    }
    v->eye_distance = fz_param(b, 1);
    unsigned c = fz_u8(b);
    v->projection = (dvr_projection)(c & 1);
    v->transform = (dvr_transform)(c >> 1 & 3);
    v->has_restrict_box = c >> 3 & 1;
    v->has_view_box = c >> 4 & 1;
    if (v->has_restrict_box)
        for (int k = 0; k < 3; k++) {
            v->restrict_box[k] = fz_value(b, 0.2);
            v->restrict_box[k + 3] = fz_value(b, 0.8);
        }
    if (v->has_view_box)
        for (int k = 0; k < 3; k++) {
            v->view_box[k] = fz_value(b, 0);
            v->view_box[k + 3] = fz_value(b, 1);
        }
}

static size_t fz_tf(fz_bytes *b, dvr_tf_point *p)
{
    size_t n = 1 + fz_below(b, 6);
    double value = -0.25;
    for (size_t i = 0; i < n; i++) {
        unsigned c = fz_u8(b);
        value += c < 250 ? (double)c / 400 : -1;             /* mostly non-decreasing */
        if (c == 254) value = fz_special[fz_u8(b) % FZ_SPECIALS];   /* or extreme */
        p[i].value = c == 255 ? NAN : value;
        p[i].r = fz_u8(b) / 255.0;
        p[i].g = fz_u8(b) / 255.0;
        p[i].b = fz_u8(b) / 255.0;
        c = fz_u8(b);
        p[i].tau = c < 200 ? (double)c / 10 : fz_special[c % FZ_SPECIALS];
    }
    return n;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_bytes b = { data, size };
    dvr_grid grids[FZ_MAX_GRIDS];
    fz_grid arrays[FZ_MAX_GRIDS];
    dvr_scene_desc sd;
    dvr_scene *scene = NULL;
    dvr_render_desc rd;
    dvr_tf_point tf[6];
    dvr_error err;
    size_t count = 1 + fz_below(&b, FZ_MAX_GRIDS);
    memset(arrays, 0, sizeof arrays);
    for (size_t i = 0; i < count; i++) fz_make_grid(&b, &grids[i], &arrays[i]);

    static const int leaves[5] = { 0, 1, 2, 5, -1 };
    unsigned c = fz_u8(&b);
    memset(&sd, 0, sizeof sd);
    sd.grids = grids;
    sd.grid_count = count;
    sd.kdtree_leaf_size = leaves[c % 5];
    sd.no_models = c >> 3 & 1;
    sd.hierarchy = (dvr_hierarchy)(c >> 4 & 3);
    sd.thread_count = 1;
    dvr_result r = dvr_scene_create(&sd, &scene, &err);
    FUZZ_ASSERT_MESSAGE(r, err);

    memset(&rd, 0, sizeof rd);
    fz_view(&b, &rd.view);
    rd.tf.points = tf;
    rd.tf.point_count = fz_tf(&b, tf);
    c = fz_u8(&b);
    rd.segment_rule = (dvr_segment_rule)(c & 3);
    /* the table rule builds the same 256 x 256 table on every render, whatever the input: a
       sixteenth of the inputs is enough for it, and the others run several times faster */
    if (rd.segment_rule == DVR_SEGMENT_RULE_TABLE && (c >> 5 & 3) != 3) rd.segment_rule = DVR_SEGMENT_RULE_EXACT;
    rd.no_culling = (int)(c >> 2 & 3) % 3;
    rd.transparency_epsilon = (c >> 4 & 1) ? -1 : 0;
    rd.thread_count = 1;
    c = fz_u8(&b);
    rd.preview = (dvr_preview)(c % 3);
    rd.preview_measure = (dvr_preview_measure)(c >> 2 & 1);
    rd.preview_error = (c >> 3 & 1) ? fz_param(&b, 0.05) : 0;
    rd.preview_box_pixels = (int)fz_below(&b, 8);
    c = fz_u8(&b);
    int W = 1 + (int)(c & 15), H = 1 + (int)(c >> 4);
    if (r == DVR_OK) {
        dvr_image im;
        im.width = W;
        im.height = H;
        im.rgba = (float *)fz_alloc((size_t)W * (size_t)H * 4, sizeof(float));
        r = dvr_render(scene, &rd, &im, NULL, &err);
        FUZZ_ASSERT_MESSAGE(r, err);
        if (r == DVR_OK)
            for (size_t i = 0; i < (size_t)W * (size_t)H; i++) {
                const float *px = im.rgba + 4 * i;
                FUZZ_ASSERT(isfinite(px[0]) && isfinite(px[1]) && isfinite(px[2]) && isfinite(px[3]));
                FUZZ_ASSERT(px[3] >= 0 && px[3] <= 1);
            }
        free(im.rgba);
        dvr_scene_destroy(scene);
    } else {
        FUZZ_ASSERT(scene == NULL);
    }
    for (size_t i = 0; i < count; i++) fz_grid_free(&arrays[i]);
    return 0;
}
