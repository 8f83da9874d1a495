/* In situ: scenes updated in place render, bit for bit, as scenes created anew from the same
   arrays (every grid kind, several and overlapping grids, moving grids, IBLANK, cell-centred
   scalars, non-finite values, full renders and previews); a failed update (bad input, or every
   allocation failing in turn) leaves the scene as it was; grids given as windows of larger arrays
   render as compact copies; the colour maps meet their published definitions; the PNG writer
   writes what dvr_image_to_rgba8 gives. Run under ThreadSanitizer too: render, update, render. */
#define DVR_IMPLEMENTATION
#define DVR_PNG
#include "../dvr.h"
#include "test.h"
#include <string.h>
#include <unistd.h>
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include "stb_image.h"

enum { W = 48, H = 40, CASES = 5, MAXG = 3 };

/* A scene's worth of arrays: up to three grids, each with positions, scalars and topology. */
typedef struct {
    dvr_grid g[MAXG];
    size_t ng;
    double *x[MAXG], *y[MAXG], *z[MAXG], *s[MAXG];
    int *iblank, *cells, *offs, *fpts, *own, *nbr;
    unsigned char *types;
    int tris[6];
    size_t np[MAXG];    /* points (structured: all vertices; rectilinear: the axes hold their own) */
} world;

static double *dalloc(size_t n) { double *p = (double *)calloc(n, sizeof(double)); if (!p) abort(); return p; }
static int *ialloc(size_t n) { int *p = (int *)calloc(n, sizeof(int)); if (!p) abort(); return p; }

/* The field at time t, and the points' motion at time t (a shear and a drift). */
static double field(double x, double y, double z, double t) { return sin(3 * x + t) * cos(2 * y - t) + z * z + 0.3 * t; }
static void move(double t, double *x, double *y, double *z)
{
    *x += 0.08 * t * *z;
    *y += 0.05 * t;
    *z += 0.03 * t * sin(*x);
}

/* An n^3 lattice (n points a side) over [o, o + 1]^3, warped at time t. */
static void lattice(int n, double o, double t, size_t v, double *x, double *y, double *z)
{
    size_t i = v % (size_t)n, j = v / (size_t)n % (size_t)n, k = v / ((size_t)n * (size_t)n);
    *x = o + (double)i / (n - 1) + 0.04 * sin(2.0 * (double)j);
    *y = o + (double)j / (n - 1);
    *z = o + (double)k / (n - 1) + 0.03 * cos(3.0 * (double)i);
    move(t, x, y, z);
}

/* Case c's points at time tp and scalars at time ts (into the existing arrays). */
static void world_fill(world *w, int c, double tp, double ts)
{
    for (size_t gi = 0; gi < w->ng; gi++) {
        dvr_grid *g = &w->g[gi];
        if (g->kind == DVR_GRID_RECTILINEAR) {
            for (int i = 0; i < g->ni; i++) w->x[gi][i] = 0.3 * i + 0.02 * i * i + 0.1 * tp;
            for (int j = 0; j < g->nj; j++) w->y[gi][j] = 0.25 * j - 0.05 * tp;
            for (int k = 0; k < g->nk; k++) w->z[gi][k] = 0.2 * k * (1 + 0.1 * tp);
            for (size_t v = 0; v < w->np[gi]; v++)
                w->s[gi][v] = field(w->x[gi][v % (size_t)g->ni], w->y[gi][v / (size_t)g->ni % (size_t)g->nj],
                                    w->z[gi][v / ((size_t)g->ni * (size_t)g->nj)], ts);
            continue;
        }
        if (g->kind == DVR_GRID_SURFACE) {
            double q[4][3] = { { -0.2, 0.4, 0.5 }, { 1.4, 0.4, 0.5 }, { 1.4, 0.7, 1.2 }, { -0.2, 0.7, 1.2 } };
            for (int v = 0; v < 4; v++) {
                w->x[gi][v] = q[v][0]; w->y[gi][v] = q[v][1]; w->z[gi][v] = q[v][2];
                move(tp, &w->x[gi][v], &w->y[gi][v], &w->z[gi][v]);
            }
            continue;
        }
        int n = g->kind == DVR_GRID_CURVILINEAR ? g->ni : (c == 4 ? 4 : 5);
        double o = gi == 0 ? 0.0 : 0.45;           /* the second grid overlaps the first */
        for (size_t v = 0; v < w->np[gi]; v++) {
            lattice(n, o, gi == 0 ? tp : 0.5 * tp, v, &w->x[gi][v], &w->y[gi][v], &w->z[gi][v]);
            if (!g->scalar_on_cells) w->s[gi][v] = field(w->x[gi][v], w->y[gi][v], w->z[gi][v], ts);
        }
        if (g->scalar_on_cells)
            for (size_t e = 0; e < g->cell_count; e++) w->s[gi][e] = cos(0.7 * (double)e + ts);
    }
}

/* The hexahedra of an n^3 lattice as cells, with point or cell scalars. */
static void hex_cells(world *w, size_t gi, int n, int on_cells)
{
    size_t m = (size_t)(n - 1), nc = m * m * m, at = 0;
    w->cells = ialloc(nc * 8);
    w->types = (unsigned char *)calloc(nc, 1);
    for (size_t c = 0; c < nc; c++) {
        size_t i = c % m, j = c / m % m, k = c / (m * m);
        size_t b = i + (size_t)n * (j + (size_t)n * k), sj = (size_t)n, sk = (size_t)n * (size_t)n;
        size_t h[8] = { b, b + 1, b + 1 + sj, b + sj, b + sk, b + 1 + sk, b + 1 + sj + sk, b + sj + sk };
        w->types[c] = DVR_CELL_HEXAHEDRON;
        for (int q = 0; q < 8; q++) w->cells[at++] = (int)h[q];
    }
    dvr_grid *g = &w->g[gi];
    g->kind = DVR_GRID_UNSTRUCTURED;
    g->point_count = w->np[gi] = (size_t)n * (size_t)n * (size_t)n;
    g->cell_count = nc;
    g->cells = w->cells;
    g->cell_types = w->types;
    g->scalar_on_cells = on_cells;
}

static void poly_faces(world *w, size_t gi, int n)
{
    int m = n - 1, nf = 0, np = 0;
    size_t faces = (size_t)3 * n * m * m;
    w->offs = ialloc(faces + 1); w->fpts = ialloc(4 * faces); w->own = ialloc(faces); w->nbr = ialloc(faces);
    for (int pass = 0; pass < 2; pass++)            /* interior faces first */
        for (int a = 0; a < 3; a++)
            for (int l = 0; l < n; l++)
                for (int u = 0; u < m; u++)
                    for (int v = 0; v < m; v++) {
                        int interior = l > 0 && l < m;
                        if (interior != (pass == 0)) continue;
                        int ijk[3];
                        ijk[a] = l; ijk[(a + 1) % 3] = u; ijk[(a + 2) % 3] = v;
                        int below[3] = { ijk[0], ijk[1], ijk[2] };
                        below[a] = l - 1;
                        int *cell = l == 0 ? ijk : below;
                        w->own[nf] = cell[0] + m * (cell[1] + m * cell[2]);
                        w->nbr[nf] = interior ? ijk[0] + m * (ijk[1] + m * ijk[2]) : -1;
                        w->offs[nf] = np;
                        static const int du[4] = { 0, 1, 1, 0 }, dv[4] = { 0, 0, 1, 1 };
                        for (int q = 0; q < 4; q++) {
                            int p[3] = { ijk[0], ijk[1], ijk[2] };
                            p[(a + 1) % 3] += du[q]; p[(a + 2) % 3] += dv[q];
                            w->fpts[np++] = p[0] + n * (p[1] + n * p[2]);
                        }
                        nf++;
                    }
    w->offs[nf] = np;
    dvr_grid *g = &w->g[gi];
    g->kind = DVR_GRID_POLYHEDRAL;
    g->point_count = w->np[gi] = (size_t)n * n * n;
    g->cell_count = (size_t)m * m * m;
    g->face_count = (size_t)nf;
    g->internal_face_count = (size_t)3 * (n - 2) * m * m;
    g->face_offsets = w->offs; g->face_points = w->fpts; g->owner = w->own; g->neighbour = w->nbr;
}

/* Case c: 0 two overlapping curvilinear grids, the first with an IBLANK hole; 1 a rectilinear grid
   and a surface; 2 hexahedra with point scalars, overlapping a curvilinear grid; 3 hexahedra with
   cell scalars; 4 polyhedral cells. */
static void world_make(world *w, int c)
{
    memset(w, 0, sizeof *w);
    w->ng = c == 0 || c == 1 || c == 2 ? 2 : 1;
    for (size_t gi = 0; gi < w->ng; gi++) {
        dvr_grid *g = &w->g[gi];
        g->type = DVR_TYPE_FLOAT64;
        int curvi = c == 0 || (c == 2 && gi == 1);
        if (curvi) {
            g->kind = DVR_GRID_CURVILINEAR;
            g->ni = g->nj = g->nk = 6 + (int)gi;
            w->np[gi] = (size_t)g->ni * g->nj * g->nk;
        } else if (c == 1 && gi == 0) {
            g->kind = DVR_GRID_RECTILINEAR;
            g->ni = 7; g->nj = 6; g->nk = 5;
            w->np[gi] = (size_t)7 * 6 * 5;
        } else if (c == 1) {
            g->kind = DVR_GRID_SURFACE;
            w->np[gi] = g->point_count = 4;
            int t[6] = { 0, 1, 2, 0, 2, 3 };
            memcpy(w->tris, t, sizeof t);
            g->triangles = w->tris; g->triangle_count = 2;
            g->color[0] = 0.9f; g->color[1] = 0.8f; g->color[2] = 0.2f; g->color[3] = 0.5f;
        } else if (c == 4) {
            poly_faces(w, gi, 4);
        } else {
            hex_cells(w, gi, 5, c == 3);
        }
        size_t nx = g->kind == DVR_GRID_RECTILINEAR ? 8 : w->np[gi];
        w->x[gi] = dalloc(nx); w->y[gi] = dalloc(nx); w->z[gi] = dalloc(nx);
        w->s[gi] = dalloc(g->scalar_on_cells ? g->cell_count : w->np[gi]);
        g->x = w->x[gi]; g->y = w->y[gi]; g->z = w->z[gi];
        if (g->kind != DVR_GRID_SURFACE) g->scalar = w->s[gi];
    }
    if (c == 0) {                                  /* a hole through the middle of the first grid */
        w->iblank = ialloc(w->np[0]);
        for (size_t v = 0; v < w->np[0]; v++) w->iblank[v] = !(v % 6 == 2 && v / 36 == 3);
        w->g[0].iblank = w->iblank;
    }
    world_fill(w, c, 0, 0);
}

static void world_free(world *w)
{
    for (size_t gi = 0; gi < w->ng; gi++) { free(w->x[gi]); free(w->y[gi]); free(w->z[gi]); free(w->s[gi]); }
    free(w->iblank); free(w->cells); free(w->types); free(w->offs); free(w->fpts); free(w->own); free(w->nbr);
}

static const dvr_tf_point tf[3] = { { -1, 0.1, 0.3, 1.0, 0.8 }, { 0.5, 0.2, 1.0, 0.3, 2.5 }, { 2, 1.0, 0.3, 0.1, 5.0 } };

/* Renders full (preview 0) or a preview; the image is returned (caller frees); NULL on error. */
static float *render(const dvr_scene *s, int preview, int threads)
{
    float *img = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_render_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.view.rotate[0] = 25; rd.view.rotate[1] = -35; rd.view.rotate[2] = 10;
    rd.tf.points = tf; rd.tf.point_count = 3;
    rd.thread_count = threads;
    if (preview) { rd.preview = DVR_PREVIEW_MIXED; rd.preview_error = 0.2; }
    dvr_image im = { W, H, img };
    dvr_error err;
    if (dvr_render(s, &rd, &im, NULL, &err) != DVR_OK) {
        fprintf(stderr, "render: %s\n", err.message);
        free(img);
        return NULL;
    }
    return img;
}

static dvr_scene *create(const world *w, dvr_hierarchy h, const dvr_allocator *al)
{
    dvr_scene_desc d;
    memset(&d, 0, sizeof d);
    d.grids = w->g; d.grid_count = w->ng; d.hierarchy = h;
    if (al) d.allocator = *al;
    dvr_scene *s = NULL;
    dvr_error err;
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) fprintf(stderr, "create: %s\n", err.message);
    return s;
}

/* What a scene reports of itself, timings left out. */
static int info_same(const dvr_scene *a, const dvr_scene *b)
{
    dvr_scene_info p, q;
    dvr_scene_get_info(a, &p);
    dvr_scene_get_info(b, &q);
    p.seconds_kdtree = q.seconds_kdtree = p.seconds_models = q.seconds_models = 0;
    return memcmp(&p, &q, sizeof p) == 0;
}

/* Scene s, updated, against a scene created anew from w: info, full render and preview. */
static void check_same(const dvr_scene *s, const world *w, dvr_hierarchy h, const char *what)
{
    dvr_scene *f = create(w, h, NULL);
    CHECK_MSG(f != NULL, "%s: a new scene", what);
    if (!f) return;
    for (int preview = 0; preview < 2; preview++) {
        float *a = render(s, preview, 1 + 2 * preview), *b = render(f, preview, 2);
        CHECK_MSG(a && b && memcmp(a, b, (size_t)W * H * 4 * sizeof(float)) == 0,
                  "%s: the updated scene's %s differs from a new scene's", what, preview ? "preview" : "image");
        free(a); free(b);
    }
    CHECK_MSG(info_same(s, f), "%s: dvr_scene_get_info differs from a new scene's", what);
    dvr_scene_destroy(f);
}

static dvr_result upd_s(dvr_scene *s, const world *w, int fresh_pointer)
{
    dvr_error err;
    for (size_t gi = 0; gi < w->ng; gi++) {
        if (w->g[gi].kind == DVR_GRID_SURFACE) continue;
        dvr_result r = dvr_scene_update_scalars(s, gi, fresh_pointer ? w->g[gi].scalar : NULL, &err);
        if (r != DVR_OK) { fprintf(stderr, "update_scalars: %s\n", err.message); return r; }
    }
    return DVR_OK;
}

static dvr_result upd_p(dvr_scene *s, const world *w)
{
    dvr_error err;
    for (size_t gi = 0; gi < w->ng; gi++) {
        dvr_result r = dvr_scene_update_points(s, gi, NULL, NULL, NULL, &err);
        if (r != DVR_OK) { fprintf(stderr, "update_points: %s\n", err.message); return r; }
    }
    return DVR_OK;
}

/* Every case, both hierarchy policies: new scalars (in place, then in a new array), new points,
   non-finite scalars and back, each against a new scene. */
static void test_updates_equal_new_scenes(void)
{
    for (int c = 0; c < CASES; c++)
        for (int h = 0; h < 2; h++) {
            world w;
            char what[64];
            world_make(&w, c);
            dvr_scene *s = create(&w, (dvr_hierarchy)h, NULL);
            CHECK(s != NULL);
            if (!s) { world_free(&w); continue; }
            free(render(s, 1, 2));                      /* the tree and models built, then stale */
            world_fill(&w, c, 0, 1.0);
            snprintf(what, sizeof what, "case %d, hierarchy %d, scalars in place", c, h);
            CHECK(upd_s(s, &w, 0) == DVR_OK);
            check_same(s, &w, (dvr_hierarchy)h, what);

            double *old = w.s[0];                       /* a new array for grid 0 */
            size_t n = w.g[0].scalar_on_cells ? w.g[0].cell_count : w.np[0];
            w.s[0] = dalloc(n);
            memcpy(w.s[0], old, n * sizeof(double));
            for (size_t v = 0; v < n; v++) w.s[0][v] *= 1.5;
            if (w.g[0].kind != DVR_GRID_SURFACE) w.g[0].scalar = w.s[0];
            snprintf(what, sizeof what, "case %d, hierarchy %d, a new scalar array", c, h);
            CHECK(upd_s(s, &w, 1) == DVR_OK);
            free(old);
            check_same(s, &w, (dvr_hierarchy)h, what);

            world_fill(&w, c, 1.0, 1.0);
            snprintf(what, sizeof what, "case %d, hierarchy %d, points moved", c, h);
            CHECK(upd_p(s, &w) == DVR_OK);
            check_same(s, &w, (dvr_hierarchy)h, what);

            if (w.g[0].kind != DVR_GRID_RECTILINEAR) {  /* a point pushed through its neighbours: folded cells */
                w.x[0][n / 3] += 0.7; w.y[0][n / 3] -= 0.4;
                snprintf(what, sizeof what, "case %d, hierarchy %d, folded cells", c, h);
                CHECK(upd_p(s, &w) == DVR_OK);
                check_same(s, &w, (dvr_hierarchy)h, what);
            }

            w.s[0][1] = NAN; w.s[0][n / 2] = INFINITY;  /* cells become invalid */
            snprintf(what, sizeof what, "case %d, hierarchy %d, non-finite scalars", c, h);
            CHECK(upd_s(s, &w, 0) == DVR_OK);
            check_same(s, &w, (dvr_hierarchy)h, what);
            dvr_scene_info in;
            dvr_scene_get_info(s, &in);
            CHECK_MSG(in.invalid_cell_count > 0, "%s: %llu invalid cells", what, (unsigned long long)in.invalid_cell_count);

            world_fill(&w, c, 1.0, 2.0);
            snprintf(what, sizeof what, "case %d, hierarchy %d, finite again", c, h);
            CHECK(upd_s(s, &w, 0) == DVR_OK);
            check_same(s, &w, (dvr_hierarchy)h, what);
            dvr_scene_get_info(s, &in);
            CHECK(in.invalid_cell_count == 0);
            dvr_scene_destroy(s);
            world_free(&w);
        }
}

/* An allocator that fails the n-th allocation and every one after it. */
typedef struct { long left; } budget;
static void *b_alloc(size_t n, void *u) { budget *b = (budget *)u; return b->left-- > 0 ? malloc(n) : NULL; }
static void b_free(void *p, void *u) { (void)u; free(p); }

/* Bad input and failed allocations: the error, and the scene exactly as it was. */
static void test_failed_updates(void)
{
    world w;
    dvr_error err;
    world_make(&w, 1);                                 /* a rectilinear grid and a surface */
    dvr_scene *s = create(&w, DVR_HIERARCHY_ON_DEMAND, NULL);
    CHECK(s != NULL);
    if (!s) { world_free(&w); return; }
    float *before = render(s, 1, 2);
    CHECK(dvr_scene_update_scalars(s, 2, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK_MSG(strstr(err.message, "grid 2") != NULL, "%s", err.message);
    CHECK(dvr_scene_update_scalars(s, 1, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK_MSG(strstr(err.message, "surface") != NULL, "%s", err.message);
    CHECK(dvr_scene_update_scalars(NULL, 0, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_scene_update_points(s, 5, NULL, NULL, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    double bad_x[8] = { 0, 1, 2, 2, 3, 4, 5, 6 };      /* not strictly monotonic */
    CHECK(dvr_scene_update_points(s, 0, bad_x, NULL, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK_MSG(strstr(err.message, "monotonic") != NULL, "%s", err.message);
    float *after = render(s, 1, 2);
    CHECK_MSG(before && after && memcmp(before, after, (size_t)W * H * 4 * sizeof(float)) == 0,
              "a refused update changed the image");
    free(before); free(after);
    dvr_scene_destroy(s);
    world_free(&w);

    for (int c = 0; c < CASES; c++) {                  /* allocation failures, one by one */
        world_make(&w, c);
        budget b = { 1L << 40 };
        dvr_allocator al = { b_alloc, b_free, &b };
        s = create(&w, DVR_HIERARCHY_AT_CREATE, &al);
        CHECK(s != NULL);
        if (!s) { world_free(&w); continue; }
        float *ref = render(s, 1, 1);
        double *ns = dalloc(w.np[0] + w.g[0].cell_count), *keep = w.s[0];
        memcpy(ns, keep, (w.g[0].scalar_on_cells ? w.g[0].cell_count : w.np[0]) * sizeof(double));
        ns[0] = NAN;                                   /* a change of the cells that are drawn */
        int failures = 0, done = 0;
        for (long n = 0; n < 400 && !done; n++) {
            b.left = n;
            dvr_result r = dvr_scene_update_scalars(s, 0, ns, &err);
            if (r == DVR_OK) { done = 1; break; }
            failures++;
            CHECK_MSG(r == DVR_ERROR_OUT_OF_MEMORY, "case %d, %ld allocations: %s", c, n, err.message);
            b.left = 1L << 40;
            float *img = render(s, 1, 1);
            if (failures < 3 || n % 7 == 0)
                CHECK_MSG(img && ref && memcmp(img, ref, (size_t)W * H * 4 * sizeof(float)) == 0,
                          "case %d: a failed update (%ld allocations) changed the image", c, n);
            free(img);
        }
        b.left = 1L << 40;
        CHECK_MSG(done && failures > 0, "case %d: %d failures, done %d", c, failures, done);
        w.s[0] = ns;
        if (w.g[0].kind != DVR_GRID_SURFACE) w.g[0].scalar = ns;
        check_same(s, &w, DVR_HIERARCHY_AT_CREATE, "after failed allocations");
        free(keep);
        free(ref);
        dvr_scene_destroy(s);
        world_free(&w);
    }
}

/* A structured grid inside a larger array (ghost layers holding NaN and holes) renders as its
   compact copy; bad windows are refused. */
static void test_windows(void)
{
    enum { N = 6, G = 2, D = N + 2 * G };
    world w;
    world_make(&w, 0);
    double *bx = dalloc(D * D * D), *by = dalloc(D * D * D), *bz = dalloc(D * D * D), *bs = dalloc(D * D * D);
    int *bi = ialloc(D * D * D);
    for (size_t v = 0; v < (size_t)D * D * D; v++) { bx[v] = by[v] = bz[v] = bs[v] = NAN; bi[v] = 0; }
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                size_t a = (size_t)i + N * ((size_t)j + N * (size_t)k);
                size_t b = (size_t)(i + G) + D * ((size_t)(j + 1) + D * (size_t)(k + 3));
                bx[b] = w.x[0][a]; by[b] = w.y[0][a]; bz[b] = w.z[0][a]; bs[b] = w.s[0][a]; bi[b] = w.iblank[a];
            }
    world v = w;
    v.g[0].x = bx; v.g[0].y = by; v.g[0].z = bz; v.g[0].scalar = bs; v.g[0].iblank = bi;
    v.g[0].array_dims[0] = v.g[0].array_dims[1] = v.g[0].array_dims[2] = D;
    v.g[0].array_first[0] = G; v.g[0].array_first[1] = 1; v.g[0].array_first[2] = 3;
    dvr_scene *a = create(&w, DVR_HIERARCHY_ON_DEMAND, NULL), *b = create(&v, DVR_HIERARCHY_ON_DEMAND, NULL);
    CHECK(a && b);
    for (int preview = 0; a && b && preview < 2; preview++) {
        float *p = render(a, preview, 2), *q = render(b, preview, 2);
        CHECK_MSG(p && q && memcmp(p, q, (size_t)W * H * 4 * sizeof(float)) == 0, "a window renders differently (%d)", preview);
        free(p); free(q);
    }
    if (a && b) CHECK(info_same(a, b));
    /* an update of the window's scalars */
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                size_t p = (size_t)i + N * ((size_t)j + N * (size_t)k);
                w.s[0][p] = 2 - w.s[0][p];
                bs[(size_t)(i + G) + D * ((size_t)(j + 1) + D * (size_t)(k + 3))] = w.s[0][p];
            }
    dvr_error err;
    CHECK(b && dvr_scene_update_scalars(b, 0, NULL, &err) == DVR_OK);
    if (b) check_same(b, &w, DVR_HIERARCHY_ON_DEMAND, "an updated window");
    for (int k = 0; k < N; k++)                        /* and its points moved */
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                size_t p = (size_t)i + N * ((size_t)j + N * (size_t)k);
                w.x[0][p] += 0.1 * sin(w.y[0][p]);
                w.z[0][p] -= 0.05 * w.x[0][p];
                bx[(size_t)(i + G) + D * ((size_t)(j + 1) + D * (size_t)(k + 3))] = w.x[0][p];
                bz[(size_t)(i + G) + D * ((size_t)(j + 1) + D * (size_t)(k + 3))] = w.z[0][p];
            }
    CHECK(b && dvr_scene_update_points(b, 0, NULL, NULL, NULL, &err) == DVR_OK);
    if (b) check_same(b, &w, DVR_HIERARCHY_ON_DEMAND, "a window's points moved");
    dvr_scene_destroy(a); dvr_scene_destroy(b);

    /* a rectilinear window: the axes are windows of longer axis arrays */
    world r;
    world_make(&r, 1);
    double *ax = dalloc(10), *ay = dalloc(9), *az = dalloc(8), *as = dalloc(10 * 9 * 8);
    const double *axis[3] = { r.x[0], r.y[0], r.z[0] };
    double *wide[3] = { ax, ay, az };
    for (int a = 0; a < 3; a++) {                      /* 2 ghost values below, 1 above */
        int n = 7 - a;
        for (int i = 0; i < n; i++) wide[a][i + 2] = axis[a][i];
        wide[a][0] = axis[a][0] - 2; wide[a][1] = axis[a][0] - 1; wide[a][n + 2] = axis[a][n - 1] + 1;
    }
    for (size_t i = 0; i < 10 * 9 * 8; i++) as[i] = NAN;
    for (int k = 0; k < 5; k++)
        for (int j = 0; j < 6; j++)
            for (int i = 0; i < 7; i++)
                as[(size_t)(i + 2) + 10 * ((size_t)(j + 2) + 9 * (size_t)(k + 2))] = r.s[0][i + 7 * (j + 6 * k)];
    world rv = r;
    rv.g[0].x = ax; rv.g[0].y = ay; rv.g[0].z = az; rv.g[0].scalar = as;
    rv.g[0].array_dims[0] = 10; rv.g[0].array_dims[1] = 9; rv.g[0].array_dims[2] = 8;
    rv.g[0].array_first[0] = rv.g[0].array_first[1] = rv.g[0].array_first[2] = 2;
    a = create(&r, DVR_HIERARCHY_ON_DEMAND, NULL);
    b = create(&rv, DVR_HIERARCHY_ON_DEMAND, NULL);
    CHECK(a && b);
    if (a && b) {
        float *p = render(a, 0, 1), *q = render(b, 0, 1);
        CHECK_MSG(p && q && memcmp(p, q, (size_t)W * H * 4 * sizeof(float)) == 0, "a rectilinear window renders differently");
        free(p); free(q);
        CHECK(info_same(a, b));
    }
    dvr_scene_destroy(a); dvr_scene_destroy(b);

    /* refused windows */
    dvr_scene_desc d;
    memset(&d, 0, sizeof d);
    d.grids = v.g; d.grid_count = 1;
    dvr_scene *s = NULL;
    v.g[0].array_first[0] = D - N + 1;                 /* past the end */
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && !s);
    CHECK_MSG(strstr(err.message, "array_dims") != NULL, "%s", err.message);
    v.g[0].array_first[0] = -1;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && !s);
    v.g[0].array_first[0] = G;
    v.g[0].array_dims[2] = 0;                          /* given in part */
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && !s);
    v.g[0].array_dims[2] = D;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK);
    dvr_scene_destroy(s);
    free(bx); free(by); free(bz); free(bs); free(bi); free(ax); free(ay); free(az); free(as);
    world_free(&w);
    world_free(&r);
}

/* The colour at value v of a transfer function (piecewise linear in the points). */
static void tf_color(const dvr_tf_point *p, size_t n, double v, double rgb[3])
{
    size_t i = 0;
    while (i + 2 < n && v > p[i + 1].value) i++;
    double t = (v - p[i].value) / (p[i + 1].value - p[i].value);
    rgb[0] = p[i].r + t * (p[i + 1].r - p[i].r);
    rgb[1] = p[i].g + t * (p[i + 1].g - p[i].g);
    rgb[2] = p[i].b + t * (p[i + 1].b - p[i].b);
}

/* Entries of the published tables (viridis: van der Walt and Smith's 256 entries, entries 0, 64,
   128, 192, 255; cool to warm: Moreland 2009, his table's ends and middle), against the maps over
   [10, 20]: within half an 8-bit step plus the 4-digit rounding of the knots. */
static void test_colormaps(void)
{
    static const struct { const char *name; double t, rgb[3]; } pub[] = {
        { "viridis", 0.0, { 0.267004, 0.004874, 0.329415 } },
        { "viridis", 64 / 255.0, { 0.229739, 0.322361, 0.545706 } },
        { "viridis", 128 / 255.0, { 0.127568, 0.566949, 0.550556 } },
        { "viridis", 192 / 255.0, { 0.369214, 0.788888, 0.382914 } },
        { "viridis", 1.0, { 0.993248, 0.906157, 0.143936 } },
        { "cool-to-warm", 0.0, { 0.2298057, 0.298717966, 0.753683153 } },
        { "cool-to-warm", 0.5, { 0.865395197, 0.86541021, 0.865395561 } },
        { "cool-to-warm", 1.0, { 0.705673158, 0.01555616, 0.150232812 } } };
    dvr_tf_point p[DVR_TF_COLORMAP_MAX_POINTS];
    size_t n = 0;
    dvr_error err;
    for (size_t k = 0; k < sizeof pub / sizeof pub[0]; k++) {
        CHECK(dvr_tf_colormap(pub[k].name, 10, 20, 0.5, 4, p, &n, &err) == DVR_OK);
        double rgb[3];
        tf_color(p, n, 10 + 10 * pub[k].t, rgb);
        for (int c = 0; c < 3; c++) CHECK_NEAR(rgb[c], pub[k].rgb[c], 0.5 / 255 + 1e-4);
    }
    static const char *names[] = { "viridis", "magma", "inferno", "plasma", "cividis", "cool-to-warm" };
    for (int m = 0; m < 6; m++) {
        CHECK_MSG(dvr_tf_colormap(names[m], -1, 3, 0.5, 4, p, &n, &err) == DVR_OK, "%s", names[m]);
        CHECK(n >= 2 && n <= DVR_TF_COLORMAP_MAX_POINTS);
        int ok = p[0].value == -1 && p[n - 1].value == 3 && p[0].tau == 0.5 && p[n - 1].tau == 4;
        for (size_t i = 1; i < n; i++) ok = ok && p[i].value > p[i - 1].value && p[i].tau >= p[i - 1].tau;
        for (size_t i = 0; i < n; i++)
            ok = ok && p[i].r >= 0 && p[i].r <= 1 && p[i].g >= 0 && p[i].g <= 1 && p[i].b >= 0 && p[i].b <= 1;
        CHECK_MSG(ok, "%s: values over [lo, hi], increasing, tau ramped, colours in [0, 1]", names[m]);
    }
    CHECK(dvr_tf_colormap("jet", 0, 1, 0, 1, p, &n, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK_MSG(strstr(err.message, "jet") && strstr(err.message, "viridis"), "%s", err.message);
    CHECK(dvr_tf_colormap("viridis", 1, 1, 0, 1, p, &n, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_tf_colormap("viridis", 0, NAN, 0, 1, p, &n, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_tf_colormap("viridis", 0, 1, -1, 1, p, &n, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_tf_colormap(NULL, 0, 1, 0, 1, p, &n, &err) == DVR_ERROR_INVALID_ARGUMENT);
}

/* The PNG writer: the file decodes to dvr_image_to_rgba8's bytes. */
static void test_png(void)
{
    world w;
    world_make(&w, 0);
    dvr_scene *s = create(&w, DVR_HIERARCHY_ON_DEMAND, NULL);
    float *img = s ? render(s, 0, 1) : NULL;
    CHECK(img != NULL);
    char path[] = "/tmp/dvr_test_png_XXXXXX";
    int fd = mkstemp(path);
    if (img && fd >= 0) {
        dvr_image im = { W, H, img };
        const float bg[3] = { 0.2f, 0.3f, 0.4f };
        dvr_error err;
        CHECK(dvr_image_write_png(&im, bg, path, &err) == DVR_OK);
        unsigned char *want = (unsigned char *)malloc((size_t)W * H * 4);
        dvr_image_to_rgba8(&im, bg, want);
        int x, y, c;
        unsigned char *got = stbi_load(path, &x, &y, &c, 4);
        CHECK(got && x == W && y == H && memcmp(got, want, (size_t)W * H * 4) == 0);
        stbi_image_free(got);
        free(want);
        CHECK(dvr_image_write_png(&im, bg, "/nonexistent-dir/x.png", &err) == DVR_ERROR_IO);
        CHECK_MSG(strstr(err.message, "/nonexistent-dir/x.png") != NULL, "%s", err.message);
        CHECK(dvr_image_write_png(NULL, bg, path, &err) == DVR_ERROR_INVALID_ARGUMENT);
        remove(path);
    }
    if (fd >= 0) close(fd);
    free(img);
    dvr_scene_destroy(s);
    world_free(&w);
}

int main(void)
{
    test_updates_equal_new_scenes();
    test_failed_updates();
    test_windows();
    test_colormaps();
    test_png();
    return test_summary();
}
