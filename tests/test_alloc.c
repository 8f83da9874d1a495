/* Every allocation failing, one at a time. For each entry point (scene
   creation of every grid kind, the hierarchy builds, renders full and
   preview with every segment rule on 1 and 3 threads, the in-situ updates,
   every reader), a call with a counting allocator (tests/alloc_count.h)
   first counts its allocations N; then for n = 1 .. N the n-th allocation
   fails: the call must return DVR_ERROR_OUT_OF_MEMORY with a message, the
   allocator's own count of live blocks must be back where it was (nothing
   leaked), and the same call with a working allocator must then succeed
   with the same result as the call that never failed (images bit for
   bit, reader arrays byte for byte). Prints, per entry point, the calls
   reached and failed and the distinct caller chains they came from. */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "tests/test.h"
#include "tests/p3d_write.h"
#define AC_SITES
#include "tests/alloc_count.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static ac_counter C;
static long total_calls, total_failed;

/* ---- the sweep ------------------------------------------------------------------------ */
/* One entry point: run() makes the call with the counting allocator (and keeps what it made),
   keep() compares the result with the reference (the first, never-failed run) or stores it when
   `first`, undo() frees what a successful run made. */
typedef struct job {
    const char *what;
    dvr_result (*run)(struct job *j, dvr_error *e);
    int (*keep)(struct job *j, int first);
    void (*undo)(struct job *j);
    void *ctx;
    int optional;                 /* a failure in an optional part (a render's culling tree) may give
                                     DVR_OK with the reference result */
    long optional_ok;             /* how often it did */
} job;

static void sweep(job *j)
{
    dvr_error e;
    long base, n, N, wrong = 0, leaked = 0, unrecovered = 0, nomsg = 0, sites_failed = 0;
    uint64_t failed[AC_MAX_SITES];
    int reached;
    base = C.live;
    ac_reset(&C, 0);
    if (j->run(j, &e) != DVR_OK) {
        CHECK_MSG(0, "%s: the call fails with a working allocator: %s", j->what, e.message);
        return;
    }
    N = C.calls;
    reached = C.site_count;
    j->keep(j, 1);
    j->undo(j);
    CHECK_MSG(C.live == base, "%s: %ld blocks live after the successful call and its undo",
              j->what, C.live - base);
    for (n = 1; n <= N; n++) {
        dvr_result r;
        int i;
        ac_reset(&C, n);
        memset(&e, 0, sizeof e);
        r = j->run(j, &e);
        if (C.refused == 1) {
            for (i = 0; i < sites_failed && failed[i] != C.failed_site; i++) {}
            if (i == sites_failed && i < AC_MAX_SITES) failed[sites_failed++] = C.failed_site;
        }
        if (r == DVR_OK && j->optional && j->keep(j, 0)) {
            j->undo(j);
            j->optional_ok++;
        } else if (r == DVR_OK) {
            j->undo(j);
            wrong++;
            if (wrong <= 3) fprintf(stderr, "%s: allocation %ld of %ld failed, yet the call succeeded\n",
                                    j->what, n, N);
        } else if (r != DVR_ERROR_OUT_OF_MEMORY || e.code != r) {
            wrong++;
            if (wrong <= 3) fprintf(stderr, "%s: allocation %ld of %ld failed: %s (%s)\n", j->what, n, N,
                                    dvr_result_string(r), e.message);
        } else if (!e.message[0]) nomsg++;
        if (C.live != base) {
            leaked++;
            if (leaked <= 3) fprintf(stderr, "%s: allocation %ld of %ld failed: %ld blocks leaked\n",
                                     j->what, n, N, C.live - base);
        }
        ac_reset(&C, 0);
        if (j->run(j, &e) != DVR_OK || !j->keep(j, 0) || e.code != DVR_OK || e.message[0]) {
            unrecovered++;
            if (unrecovered <= 3) fprintf(stderr, "%s: after allocation %ld failed, the next call %s\n",
                                          j->what, n, e.code ? e.message : "gives another result");
        }
        j->undo(j);
    }
    CHECK_MSG(N > 0, "%s: no allocation", j->what);
    CHECK_MSG(wrong == 0, "%s: %ld of %ld failed allocations did not give DVR_ERROR_OUT_OF_MEMORY",
              j->what, wrong, N);
    CHECK_MSG(nomsg == 0, "%s: %ld errors without a message", j->what, nomsg);
    CHECK_MSG(leaked == 0, "%s: %ld of %ld failed allocations leaked", j->what, leaked, N);
    CHECK_MSG(unrecovered == 0, "%s: %ld of %ld calls after a failure did not succeed alike",
              j->what, unrecovered, N);
    CHECK_MSG(C.live == base && C.frees_of_unknown == 0, "%s: %ld blocks live, %ld foreign frees",
              j->what, C.live - base, C.frees_of_unknown);
    printf("%-44s %4ld calls reached and failed, %3d caller chains reached, %3ld failed", j->what, N,
           reached, sites_failed);
    if (j->optional_ok) printf(" (%ld in the optional tree: rendered without it)", j->optional_ok);
    printf("\n");
    total_calls += N;
    total_failed += N - wrong - j->optional_ok;
}

/* ---- grids ---------------------------------------------------------------------------- */
enum { NI = 5, NJ = 4, NK = 3 };
static double cx[NI * NJ * NK], cy[NI * NJ * NK], cz[NI * NJ * NK], cs[NI * NJ * NK], cs2[NI * NJ * NK];
static int cib[NI * NJ * NK];
static double cz2[NI * NJ * NK], ucs2[4] = { 4, NAN, 2, 1 };
static double ax[NI], ay[NJ], az[NK];
/* two cubes stacked: points i + 2j + 4k (i, j in 0..1, k in 0..2), and an apex above */
static double ux[13], uy[13], uz[13], us[13], us2[13], ux2[13];
static const int32_t ucells[8 + 6 + 6 + 5] = { 0, 1, 3, 2, 4, 5, 7, 6,  4, 5, 7, 8, 9, 11,
                                               4, 7, 6, 8, 11, 10,  8, 9, 11, 10, 12 };
static const unsigned char utypes[4] = { DVR_CELL_HEXAHEDRON, DVR_CELL_WEDGE, DVR_CELL_WEDGE,
                                         DVR_CELL_PYRAMID };
static double ucs[4] = { 1, 2, 3, 4 };
/* two tetrahedra sharing the face 1-2-3 */
static const double tx[5] = { 0, 1, 0, 0, 1 }, ty[5] = { 0, 0, 1, 0, 1 }, tz[5] = { 0, 0, 0, 1, 1 };
static const double ts[5] = { 0, 1, 2, 3, 4 };
static const int64_t tcells[8] = { 0, 1, 2, 3, 1, 2, 3, 4 };
/* the same two cubes as polyhedra: the internal face first */
static const int32_t pfaces[11 * 4] = { 4, 5, 7, 6,
                                        0, 1, 3, 2,  0, 2, 6, 4,  1, 3, 7, 5,  0, 1, 5, 4,  2, 3, 7, 6,
                                        8, 9, 11, 10,  4, 6, 10, 8,  5, 7, 11, 9,  4, 5, 9, 8,  6, 7, 11, 10 };
static int32_t poffsets[12];
static const int32_t powner[11] = { 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1 }, pneighbour[1] = { 1 };
static const float sx[4] = { -0.2f, 1.2f, 1.2f, -0.2f }, sy[4] = { -0.2f, -0.2f, 1.2f, 1.2f };
static const float sz[4] = { 0.5f, 0.6f, 0.7f, 0.6f };
static const int32_t stri[6] = { 0, 1, 2, 0, 2, 3 };
/* a window: the curvilinear grid's inner 3 x 3 x 2 vertices */

static void grids_init(void)
{
    int i, j, k;
    for (k = 0; k < NK; k++)
        for (j = 0; j < NJ; j++)
            for (i = 0; i < NI; i++) {
                int v = i + NI * (j + NJ * k);
                cx[v] = i / (NI - 1.0) + 0.05 * j;
                cy[v] = j / (NJ - 1.0) + 0.03 * k * i;
                cz[v] = k / (NK - 1.0);
                cs[v] = cx[v] * cx[v] + cy[v] + 0.5 * cz[v];
                cs2[v] = v == 17 ? NAN : 1 + cx[v] - cz[v];
                cib[v] = v != 26;
                cz2[v] = cz[v] * (1 + 0.1 * cx[v]);
            }
    for (i = 0; i < NI; i++) ax[i] = i * i / 8.0;
    for (j = 0; j < NJ; j++) ay[j] = j / 3.0;
    for (k = 0; k < NK; k++) az[k] = k * 0.4;
    for (i = 0; i < 12; i++) {
        ux[i] = 1.5 + (i & 1); uy[i] = (i >> 1) & 1; uz[i] = i >> 2;
        us[i] = ux[i] + 2 * uz[i];
        us2[i] = 3 - uy[i] * uz[i];
        ux2[i] = ux[i] + 0.1 * uz[i];
    }
    ux[12] = 2; uy[12] = 0.5; uz[12] = 2.6; us[12] = 7; us2[12] = 1; ux2[12] = 2.2;
    us2[5] = NAN;                 /* the update changes the drawn cells */
    for (i = 0; i < 12; i++) poffsets[i] = 4 * i;
}

static dvr_grid g_curvi(void)
{
    dvr_grid g;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = NI; g.nj = NJ; g.nk = NK;
    g.x = cx; g.y = cy; g.z = cz; g.scalar = cs; g.iblank = cib;
    return g;
}

static dvr_grid g_window(void)
{
    dvr_grid g = g_curvi();
    g.iblank = NULL;
    g.ni = 3; g.nj = 3; g.nk = 2;
    g.array_dims[0] = NI; g.array_dims[1] = NJ; g.array_dims[2] = NK;
    g.array_first[0] = 1; g.array_first[1] = 1; g.array_first[2] = 1;
    return g;
}

static dvr_grid g_recti(void)
{
    dvr_grid g = g_curvi();
    g.kind = DVR_GRID_RECTILINEAR;
    g.x = ax; g.y = ay; g.z = az;
    return g;
}

static dvr_grid g_mixed(int on_cells)
{
    dvr_grid g;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_UNSTRUCTURED; g.type = DVR_TYPE_FLOAT64;
    g.point_count = 13; g.x = ux; g.y = uy; g.z = uz; g.scalar = on_cells ? ucs : us;
    g.scalar_on_cells = on_cells;
    g.cell_count = 4; g.cells = ucells; g.cell_types = utypes; g.index_type = DVR_INDEX_INT32;
    return g;
}

static dvr_grid g_tets(void)
{
    dvr_grid g;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_UNSTRUCTURED; g.type = DVR_TYPE_FLOAT64;
    g.point_count = 5; g.x = tx; g.y = ty; g.z = tz; g.scalar = ts;
    g.cell_count = 2; g.cells = tcells; g.index_type = DVR_INDEX_INT64;
    return g;
}

static dvr_grid g_poly(int on_cells)
{
    dvr_grid g;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_POLYHEDRAL; g.type = DVR_TYPE_FLOAT64;
    g.point_count = 12; g.x = ux; g.y = uy; g.z = uz; g.scalar = on_cells ? ucs : us;
    g.scalar_on_cells = on_cells;
    g.cell_count = 2; g.face_count = 11; g.internal_face_count = 1;
    g.face_offsets = poffsets; g.face_points = pfaces; g.owner = powner; g.neighbour = pneighbour;
    g.index_type = DVR_INDEX_INT32;
    return g;
}

static dvr_grid g_surface(void)
{
    dvr_grid g;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_SURFACE; g.type = DVR_TYPE_FLOAT32;
    g.point_count = 4; g.x = sx; g.y = sy; g.z = sz;
    g.triangle_count = 2; g.triangles = stri; g.index_type = DVR_INDEX_INT32;
    g.color[0] = 0.9f; g.color[1] = 0.5f; g.color[2] = 0.2f; g.color[3] = 0.6f;
    return g;
}

static dvr_scene_desc scene_desc(const dvr_grid *g, size_t n, dvr_hierarchy h, int threads)
{
    dvr_scene_desc d;
    memset(&d, 0, sizeof d);
    d.grids = g;
    d.grid_count = n;
    d.allocator = ac_allocator(&C);
    d.kdtree_leaf_size = 4;
    d.hierarchy = h;
    d.thread_count = threads;
    return d;
}

/* ---- scene creation ------------------------------------------------------------------- */
typedef struct scene_job {
    dvr_scene_desc d;
    dvr_scene *s;
    dvr_scene_info ref;
} scene_job;

static dvr_result create_run(job *j, dvr_error *e)
{
    scene_job *sj = (scene_job *)j->ctx;
    sj->s = NULL;
    dvr_result r = dvr_scene_create(&sj->d, &sj->s, e);
    if (r != DVR_OK && sj->s) return DVR_ERROR_INVALID_ARGUMENT;   /* *scene written on failure */
    return r;
}

static int create_keep(job *j, int first)
{
    scene_job *sj = (scene_job *)j->ctx;
    dvr_scene_info in;
    dvr_scene_get_info(sj->s, &in);
    if (first) sj->ref = in;
    in.seconds_kdtree = sj->ref.seconds_kdtree;
    in.seconds_models = sj->ref.seconds_models;
    return memcmp(&in, &sj->ref, sizeof in) == 0;
}

static void create_undo(job *j)
{
    scene_job *sj = (scene_job *)j->ctx;
    dvr_scene_destroy(sj->s);
    sj->s = NULL;
}

static void create_sweep(const char *what, const dvr_grid *g, size_t n, dvr_hierarchy h, int threads)
{
    scene_job sj;
    job j = { what, create_run, create_keep, create_undo, &sj, 0, 0 };
    memset(&sj, 0, sizeof sj);
    sj.d = scene_desc(g, n, h, threads);
    sweep(&j);
}

static void test_scene_create(void)
{
    dvr_grid g[4];
    g[0] = g_curvi();
    create_sweep("create: curvilinear, IBLANK", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_window();
    create_sweep("create: curvilinear window", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_recti();
    create_sweep("create: rectilinear, IBLANK", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_mixed(0);
    create_sweep("create: unstructured hex/wedge/pyramid", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_mixed(1);
    create_sweep("create: unstructured, cell scalars", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_tets();
    create_sweep("create: unstructured tetrahedra", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_poly(0);
    create_sweep("create: polyhedral", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_poly(1);
    create_sweep("create: polyhedral, cell scalars", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_surface();
    create_sweep("create: surface", g, 1, DVR_HIERARCHY_ON_DEMAND, 1);
    g[0] = g_curvi(); g[1] = g_mixed(0); g[2] = g_tets(); g[3] = g_surface();
    create_sweep("create: four grids", g, 4, DVR_HIERARCHY_ON_DEMAND, 1);
    create_sweep("create: four grids, hierarchy at create", g, 4, DVR_HIERARCHY_AT_CREATE, 1);
    create_sweep("create: four grids, hierarchy, 3 threads", g, 4, DVR_HIERARCHY_AT_CREATE, 3);
}

/* ---- renders -------------------------------------------------------------------------- */
enum { W = 28, H = 24 };
static const dvr_tf_point tf[3] = { { 0, 0.2, 0.3, 1, 0.5 }, { 2, 1, 0.8, 0.1, 3 }, { 5, 1, 0.1, 0.1, 1 } };

typedef struct render_job {
    dvr_scene *s;                 /* the scene rendered (made by the job when `fresh`) */
    dvr_scene_desc d;             /* fresh: a new on-demand scene for every call */
    int fresh;
    dvr_render_desc rd;
    float img[W * H * 4], ref[W * H * 4];
} render_job;

static void render_undo(job *j);

static dvr_result render_run(job *j, dvr_error *e)
{
    render_job *rj = (render_job *)j->ctx;
    dvr_image im = { W, H, rj->img };
    dvr_result r;
    if (rj->fresh) {
        ac_hold(&C, 1);                   /* the scene itself is made with memory */
        r = dvr_scene_create(&rj->d, &rj->s, e);
        ac_hold(&C, 0);
        if (r != DVR_OK) return DVR_ERROR_INVALID_ARGUMENT;
    }
    r = dvr_render(rj->s, &rj->rd, &im, NULL, e);
    if (r != DVR_OK) render_undo(j);
    return r;
}

static int render_keep(job *j, int first)
{
    render_job *rj = (render_job *)j->ctx;
    if (first) memcpy(rj->ref, rj->img, sizeof rj->ref);
    return memcmp(rj->img, rj->ref, sizeof rj->ref) == 0;
}

static void render_undo(job *j)
{
    render_job *rj = (render_job *)j->ctx;
    if (!rj->fresh) return;
    dvr_scene_destroy(rj->s);
    rj->s = NULL;
}

/* A fresh scene whose failed render was its hierarchy's first build: the next render with memory
   builds it and gives the image. (render_run makes a new scene each time; this checks the same
   scene.) */
static void lazy_recovery(const dvr_grid *g, size_t n, const dvr_render_desc *rd, const float *ref,
                          int optional_ok)
{
    dvr_scene_desc d = scene_desc(g, n, DVR_HIERARCHY_ON_DEMAND, 1);
    dvr_scene *s;
    dvr_error e;
    static float img[W * H * 4];
    dvr_image im = { W, H, img };
    long k, bad = 0, N;
    ac_hold(&C, 1);
    if (dvr_scene_create(&d, &s, &e) != DVR_OK) { CHECK(0); return; }
    ac_hold(&C, 0);
    ac_reset(&C, 0);
    CHECK(dvr_render(s, rd, &im, NULL, &e) == DVR_OK);
    dvr_scene_destroy(s);
    N = C.calls;
    for (k = 1; k <= N; k++) {
        dvr_scene_info in;
        ac_hold(&C, 1);
        if (dvr_scene_create(&d, &s, &e) != DVR_OK) { bad++; continue; }
        ac_hold(&C, 0);
        ac_reset(&C, k);
        if (dvr_render(s, rd, &im, NULL, &e) == DVR_OK && (!optional_ok || memcmp(img, ref, sizeof img) != 0))
            bad++;
        ac_reset(&C, 0);
        if (dvr_render(s, rd, &im, NULL, &e) != DVR_OK || memcmp(img, ref, sizeof img) != 0) bad++;
        dvr_scene_get_info(s, &in);
        if (in.kdtree_nodes == 0) bad++;
        if (dvr_render(s, rd, &im, NULL, &e) != DVR_OK || memcmp(img, ref, sizeof img) != 0) bad++;
        dvr_scene_destroy(s);
    }
    CHECK_MSG(bad == 0, "a render whose hierarchy build failed: %ld of %ld later renders on the same "
              "scene went wrong", bad, N);
}

static void render_sweep(const char *what, dvr_scene *s, const dvr_grid *g, size_t n,
                         const dvr_render_desc *rd, int optional)
{
    render_job *rj = (render_job *)calloc(1, sizeof *rj);
    job j = { what, render_run, render_keep, render_undo, rj, optional, 0 };
    rj->rd = *rd;
    rj->s = s;
    if (!s) {
        rj->fresh = 1;
        rj->d = scene_desc(g, n, DVR_HIERARCHY_ON_DEMAND, 1);
    }
    sweep(&j);
    if (!s) lazy_recovery(g, n, rd, rj->ref, j.optional);
    free(rj);
}

static void test_renders(void)
{
    dvr_grid g[4];
    dvr_scene_desc d;
    dvr_scene *s = NULL;
    dvr_error e;
    dvr_render_desc rd;
    char what[96];
    int rule, threads;
    static const char *rules[] = { "exact", "average", "exact", "table" };
    g[0] = g_curvi(); g[1] = g_mixed(0); g[2] = g_tets(); g[3] = g_surface();
    d = scene_desc(g, 4, DVR_HIERARCHY_AT_CREATE, 1);
    ac_reset(&C, 0);
    CHECK(dvr_scene_create(&d, &s, &e) == DVR_OK);
    if (!s) return;
    memset(&rd, 0, sizeof rd);
    rd.view.rotate[0] = 25; rd.view.rotate[1] = -35;
    rd.tf.points = tf; rd.tf.point_count = 3;
    for (threads = 1; threads <= 3; threads += 2)
        for (rule = 1; rule <= 3; rule++) {
            rd.thread_count = threads;
            rd.segment_rule = (dvr_segment_rule)rule;
            rd.preview = DVR_PREVIEW_OFF;
            snprintf(what, sizeof what, "render: full, %s, %d thread%s", rules[rule], threads,
                     threads > 1 ? "s" : "");
            render_sweep(what, s, g, 4, &rd, 0);
            rd.preview = DVR_PREVIEW_MIXED;
            rd.preview_error = 0.2;
            rd.preview_box_pixels = 6;
            snprintf(what, sizeof what, "render: mixed preview, %s, %d thread%s", rules[rule], threads,
                     threads > 1 ? "s" : "");
            render_sweep(what, s, g, 4, &rd, 0);
        }
    rd.segment_rule = DVR_SEGMENT_RULE_DEFAULT;
    rd.preview = DVR_PREVIEW_MODELS;
    rd.preview_error = 0.5;
    rd.thread_count = 1;
    render_sweep("render: models preview", s, g, 4, &rd, 0);
    rd.preview = DVR_PREVIEW_OFF;
    rd.view.has_restrict_box = 1;
    rd.view.restrict_box[0] = rd.view.restrict_box[1] = rd.view.restrict_box[2] = 0.2;
    rd.view.restrict_box[3] = 2.5; rd.view.restrict_box[4] = 0.9; rd.view.restrict_box[5] = 1.5;
    render_sweep("render: restrict box (culled)", s, g, 4, &rd, 0);
    dvr_scene_destroy(s);
    /* on demand: the render builds the tree (restrict box) or the tree and the models (preview) */
    render_sweep("render: restrict box, builds the tree", NULL, g, 4, &rd, 1);
    rd.view.has_restrict_box = 0;
    rd.preview = DVR_PREVIEW_MIXED;
    rd.preview_error = 0.2;
    render_sweep("render: preview, builds tree and models", NULL, g, 4, &rd, 0);
    rd.thread_count = 3;
    render_sweep("render: preview, builds them, 3 threads", NULL, g, 4, &rd, 0);
}

/* ---- dvr_scene_build_hierarchy -------------------------------------------------------- */
typedef struct build_job {
    dvr_scene_desc d;
    dvr_scene *s;
    dvr_scene_info ref;
} build_job;

static dvr_result build_run(job *j, dvr_error *e)
{
    build_job *bj = (build_job *)j->ctx;
    dvr_result r;
    ac_hold(&C, 1);
    r = dvr_scene_create(&bj->d, &bj->s, e);
    ac_hold(&C, 0);
    if (r != DVR_OK) return DVR_ERROR_INVALID_ARGUMENT;
    r = dvr_scene_build_hierarchy(bj->s, e);
    if (r != DVR_OK) {                   /* the scene is usable: a second try with memory builds */
        dvr_error e2;
        dvr_scene_info in;
        int same;
        ac_hold(&C, 1);
        dvr_scene_get_info(bj->s, &in);
        same = !(in.models_bytes != 0 && in.kdtree_nodes == 0) && dvr_scene_build_hierarchy(bj->s, &e2) == DVR_OK;
        dvr_scene_get_info(bj->s, &in);
        in.seconds_kdtree = bj->ref.seconds_kdtree;
        in.seconds_models = bj->ref.seconds_models;
        same = same && memcmp(&in, &bj->ref, sizeof in) == 0;
        dvr_scene_destroy(bj->s);
        bj->s = NULL;
        ac_hold(&C, 0);
        if (!same) return DVR_ERROR_INVALID_ARGUMENT;
    }
    return r;
}

static int build_keep(job *j, int first)
{
    build_job *bj = (build_job *)j->ctx;
    dvr_scene_info in;
    dvr_scene_get_info(bj->s, &in);
    if (first) bj->ref = in;
    in.seconds_kdtree = bj->ref.seconds_kdtree;
    in.seconds_models = bj->ref.seconds_models;
    return in.kdtree_nodes > 0 && in.models_bytes > 0 && memcmp(&in, &bj->ref, sizeof in) == 0;
}

static void build_undo(job *j)
{
    build_job *bj = (build_job *)j->ctx;
    dvr_scene_destroy(bj->s);
    bj->s = NULL;
}

static void test_build(void)
{
    dvr_grid g[4];
    build_job bj;
    job j = { "dvr_scene_build_hierarchy", build_run, build_keep, build_undo, &bj, 0, 0 };
    g[0] = g_curvi(); g[1] = g_mixed(0); g[2] = g_tets(); g[3] = g_surface();
    memset(&bj, 0, sizeof bj);
    bj.d = scene_desc(g, 4, DVR_HIERARCHY_ON_DEMAND, 1);
    sweep(&j);
    bj.d.thread_count = 3;
    j.what = "dvr_scene_build_hierarchy, 3 threads";
    sweep(&j);
}

/* ---- the in-situ updates -------------------------------------------------------------- */
/* Each call: a scene with its hierarchy built (with memory), then the update; on failure the
   scene must render as before the update, and the update retried with memory must give the
   image of a scene created anew from the new arrays. */
typedef struct update_job {
    dvr_grid g[3], gnew[3];
    size_t grid;
    int points;                   /* update_points, else update_scalars */
    const void *a, *b, *c;
    dvr_scene *s;
    dvr_render_desc rd;
    float before[W * H * 4], after[W * H * 4], img[W * H * 4];
} update_job;

static dvr_result update_call(update_job *uj, dvr_error *e)
{
    return uj->points ? dvr_scene_update_points(uj->s, uj->grid, uj->a, uj->b, uj->c, e)
                      : dvr_scene_update_scalars(uj->s, uj->grid, uj->a, e);
}

static dvr_result update_run(job *j, dvr_error *e)
{
    update_job *uj = (update_job *)j->ctx;
    dvr_scene_desc d = scene_desc(uj->g, 3, DVR_HIERARCHY_AT_CREATE, 1);
    dvr_image im = { W, H, uj->img };
    dvr_result r;
    ac_hold(&C, 1);
    r = dvr_scene_create(&d, &uj->s, e);
    ac_hold(&C, 0);
    if (r != DVR_OK) return DVR_ERROR_INVALID_ARGUMENT;
    r = update_call(uj, e);
    ac_hold(&C, 1);
    if (r != DVR_OK) {
        dvr_error e2;
        int same = dvr_render(uj->s, &uj->rd, &im, NULL, &e2) == DVR_OK
                   && memcmp(uj->img, uj->before, sizeof uj->img) == 0;
        dvr_scene_destroy(uj->s);
        uj->s = NULL;
        ac_hold(&C, 0);
        return same ? r : DVR_ERROR_INVALID_ARGUMENT;     /* else the failed update changed the scene */
    }
    r = dvr_render(uj->s, &uj->rd, &im, NULL, e);
    ac_hold(&C, 0);
    return r;
}

static int update_keep(job *j, int first)
{
    update_job *uj = (update_job *)j->ctx;
    (void)first;
    return memcmp(uj->img, uj->after, sizeof uj->img) == 0;
}

static void update_undo(job *j)
{
    update_job *uj = (update_job *)j->ctx;
    dvr_scene_destroy(uj->s);
    uj->s = NULL;
}

static void render_of(const dvr_grid *g, size_t n, const dvr_render_desc *rd, float *out)
{
    dvr_scene_desc d = scene_desc(g, n, DVR_HIERARCHY_ON_DEMAND, 1);
    dvr_scene *s;
    dvr_error e;
    dvr_image im = { W, H, out };
    CHECK_MSG(dvr_scene_create(&d, &s, &e) == DVR_OK, "%s", e.message);
    CHECK_MSG(dvr_render(s, rd, &im, NULL, &e) == DVR_OK, "%s", e.message);
    dvr_scene_destroy(s);
}

static void update_sweep(const char *what, update_job *uj)
{
    job j = { what, update_run, update_keep, update_undo, uj, 0, 0 };
    ac_reset(&C, 0);
    render_of(uj->g, 3, &uj->rd, uj->before);
    render_of(uj->gnew, 3, &uj->rd, uj->after);
    CHECK_MSG(memcmp(uj->before, uj->after, sizeof uj->after) != 0, "%s: the update changes nothing", what);
    sweep(&j);
}

static void test_updates(void)
{
    update_job *uj = (update_job *)calloc(1, sizeof *uj);
    uj->g[0] = g_curvi(); uj->g[1] = g_mixed(0); uj->g[2] = g_poly(1);
    memcpy(uj->gnew, uj->g, sizeof uj->g);
    uj->rd.view.rotate[0] = 30; uj->rd.view.rotate[1] = 20;
    uj->rd.tf.points = tf; uj->rd.tf.point_count = 3;
    uj->rd.preview = DVR_PREVIEW_MIXED;
    uj->rd.preview_error = 0.1;
    /* scalars with a NaN: the drawn cells change */
    uj->grid = 0; uj->points = 0; uj->a = cs2;
    uj->gnew[0].scalar = cs2;
    update_sweep("dvr_scene_update_scalars: curvilinear", uj);
    uj->gnew[0].scalar = cs;
    uj->grid = 1; uj->a = us2;
    uj->gnew[1].scalar = us2;
    update_sweep("dvr_scene_update_scalars: unstructured", uj);
    uj->gnew[1].scalar = us;
    uj->grid = 1; uj->points = 1; uj->a = ux2; uj->b = NULL; uj->c = NULL;
    uj->gnew[1].x = ux2;
    update_sweep("dvr_scene_update_points: unstructured", uj);
    uj->gnew[1].x = ux;
    uj->grid = 2; uj->points = 1; uj->a = ux2;
    uj->gnew[2].x = ux2;
    update_sweep("dvr_scene_update_points: polyhedral", uj);
    uj->gnew[2].x = ux;
    uj->grid = 2; uj->points = 0; uj->a = ucs2;
    uj->gnew[2].scalar = ucs2;
    update_sweep("dvr_scene_update_scalars: polyhedral cells", uj);
    uj->gnew[2].scalar = ucs;
    uj->grid = 0; uj->points = 1; uj->a = NULL; uj->b = NULL; uj->c = cz2;
    uj->gnew[0].z = cz2;
    update_sweep("dvr_scene_update_points: curvilinear", uj);
    free(uj);
}

/* ---- the readers ---------------------------------------------------------------------- */
static const char vtk_ugrid[] =
    "# vtk DataFile Version 3.0\nmesh\nASCII\nDATASET UNSTRUCTURED_GRID\n"
    "POINTS 5 float\n0 0 0 1 0 0 0 1 0 0 0 1 1 1 1\n"
    "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\nCELL_TYPES 2\n10\n10\n"
    "POINT_DATA 5\nSCALARS s float 1\nLOOKUP_TABLE default\n0 1 2 3 4\n"
    "VECTORS v float\n1 0 0 0 1 0 0 0 1 1 1 1 0 0 0\n"
    "CELL_DATA 2\nSCALARS c double\nLOOKUP_TABLE default\n5 6\n";
static const char vtk_ugrid5[] =
    "# vtk DataFile Version 5.1\nmesh\nASCII\nDATASET UNSTRUCTURED_GRID\n"
    "POINTS 5 double\n0 0 0 1 0 0 0 1 0 0 0 1 1 1 1\n"
    "CELLS 3 8\nOFFSETS vtktypeint64\n0 4 8\nCONNECTIVITY vtktypeint64\n0 1 2 3 1 2 3 4\n"
    "CELL_TYPES 2\n10\n10\nCELL_DATA 2\nFIELD f 1\nc 1 2 float\n5 6\n";
static const char vtk_sgrid[] =
    "# vtk DataFile Version 3.0\ns\nASCII\nDATASET STRUCTURED_GRID\nDIMENSIONS 2 2 2\n"
    "POINTS 8 float\n0 0 0 1 0 0 0 1 0 1 1 0 0 0 1 1 0 1 0 1 1 1 1 1\n"
    "POINT_DATA 8\nSCALARS s float\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n";
static const char vtk_rgrid[] =
    "# vtk DataFile Version 3.0\nr\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 3 2 2\n"
    "X_COORDINATES 3 float\n0 1 3\nY_COORDINATES 2 float\n0 1\nZ_COORDINATES 2 double\n0 2\n"
    "CELL_DATA 2\nSCALARS c float\nLOOKUP_TABLE default\n1 2\n";
static const char vtk_spoints[] =
    "# vtk DataFile Version 2.0\np\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 3\n"
    "ORIGIN 0 0 0\nSPACING 1 1 0.5\nPOINT_DATA 12\nSCALARS s int\nLOOKUP_TABLE default\n"
    "0 1 2 3 4 5 6 7 8 9 10 11\n";
static const char vtk_poly[] =
    "# vtk DataFile Version 3.0\nsurf\nASCII\nDATASET POLYDATA\nPOINTS 5 float\n"
    "0 0 0 1 0 0 1 1 0 0 1 0 0.5 0.5 1\nPOLYGONS 2 9\n4 0 1 2 3\n3 0 1 4\n"
    "TRIANGLE_STRIPS 1 5\n4 0 1 3 2\n";
static const char tet_off[] =
    "# two tetrahedra\n5 2\n0 0 0 0\n1 0 0 1\n0 1 0 2\n0 0 1 3\n1 1 1 4\n0 1 2 3\n1 2 3 4\n";
static const char off_surf[] = "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n4 0 1 2 3\n3 0 1 4 0.5 0.5 0.5\n";
static const char ugrid[] =
    "5 2 0 2 0 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n1 2 4\n2 3 4\n1\n2\n1 2 3 4\n2 3 4 5\n";

/* big-endian VTK BINARY structured points: 2 x 2 x 2 floats */
static size_t vtk_binary(unsigned char *out)
{
    static const char head[] = "# vtk DataFile Version 3.0\nb\nBINARY\nDATASET STRUCTURED_POINTS\n"
                               "DIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s float 1\nLOOKUP_TABLE default\n";
    size_t n = sizeof head - 1;
    memcpy(out, head, n);
    for (int i = 0; i < 8; i++) {
        float f = (float)i * 0.5f;
        uint32_t u;
        memcpy(&u, &f, 4);
        for (int b = 3; b >= 0; b--) out[n++] = (unsigned char)(u >> (8 * b));
    }
    out[n++] = '\n';
    return n;
}

typedef struct mesh_job {
    const void *data;
    size_t size;
    dvr_io_format format;
    const char *path;             /* dvr_io_read of this file instead */
    dvr_io_mesh m, ref;
    size_t bytes[4];
    void *refx, *refs;
} mesh_job;

static dvr_result mesh_run(job *j, dvr_error *e)
{
    mesh_job *mj = (mesh_job *)j->ctx;
    dvr_io_options o;
    dvr_result r;
    memset(&o, 0, sizeof o);
    o.allocator = ac_allocator(&C);
    r = mj->path ? dvr_io_read(mj->path, mj->format, &o, &mj->m, e)
                 : dvr_io_parse(mj->data, mj->size, j->what, mj->format, &o, &mj->m, e);
    if (r != DVR_OK && (mj->m.x || mj->m.grid.kind)) return DVR_ERROR_INVALID_ARGUMENT;  /* not empty */
    return r;
}

static size_t mesh_points(const dvr_io_mesh *m)
{
    const dvr_grid *g = &m->grid;
    if (g->kind == DVR_GRID_CURVILINEAR || g->kind == DVR_GRID_RECTILINEAR)
        return (size_t)g->ni * (size_t)g->nj * (size_t)g->nk;
    return g->point_count;
}

static int mesh_keep(job *j, int first)
{
    mesh_job *mj = (mesh_job *)j->ctx;
    size_t real = mj->m.grid.type == DVR_TYPE_FLOAT64 ? 8 : 4;
    size_t nx = (mj->m.grid.kind == DVR_GRID_RECTILINEAR ? (size_t)mj->m.grid.ni : mesh_points(&mj->m)) * real;
    size_t n = (mj->m.grid.scalar_on_cells ? mj->m.grid.cell_count : mesh_points(&mj->m)) * real;
    if (first) {
        mj->ref = mj->m;
        mj->refx = malloc(nx);
        mj->refs = malloc(n);
        memcpy(mj->refx, mj->m.x, nx);
        if (mj->m.scalar) memcpy(mj->refs, mj->m.scalar, n);
    }
    return mesh_points(&mj->m) == mesh_points(&mj->ref) && mj->m.grid.kind == mj->ref.grid.kind
           && mj->m.grid.cell_count == mj->ref.grid.cell_count && memcmp(mj->m.x, mj->refx, nx) == 0
           && (!mj->m.scalar || memcmp(mj->m.scalar, mj->refs, n) == 0)
           && strcmp(mj->m.summary, mj->ref.summary) == 0;
}

static void mesh_undo(job *j)
{
    dvr_io_mesh_free(&((mesh_job *)j->ctx)->m);
}

static void mesh_sweep(const char *what, const void *data, size_t size, dvr_io_format format,
                       const char *path)
{
    mesh_job mj;
    job j = { what, mesh_run, mesh_keep, mesh_undo, &mj, 0, 0 };
    memset(&mj, 0, sizeof mj);
    mj.data = data; mj.size = size; mj.format = format; mj.path = path;
    sweep(&j);
    free(mj.refx);
    free(mj.refs);
}

typedef struct p3d_job {
    const void *data;
    size_t size;
    const char *path;
    dvr_plot3d_kind kind;
    dvr_plot3d *p;
    unsigned char *ref;           /* every block's arrays, one after another */
    size_t ref_size;
} p3d_job;

static dvr_result p3d_run(job *j, dvr_error *e)
{
    p3d_job *pj = (p3d_job *)j->ctx;
    dvr_plot3d_options o;
    dvr_result r;
    memset(&o, 0, sizeof o);
    o.allocator = ac_allocator(&C);
    pj->p = (dvr_plot3d *)&o;     /* must become NULL on failure */
    r = pj->path ? dvr_plot3d_read(pj->path, pj->kind, &o, &pj->p, e)
                 : dvr_plot3d_parse(pj->data, pj->size, pj->kind, &o, &pj->p, e);
    if (r != DVR_OK && pj->p) return DVR_ERROR_INVALID_ARGUMENT;
    return r;
}

/* The arrays of the file, in one buffer (the caller frees it). */
static unsigned char *p3d_flat(const dvr_plot3d *p, size_t *size)
{
    size_t n = 0, at = 0;
    unsigned char *out;
    int b;
    for (b = 0; b < p->block_count; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        size_t vals = p->kind == DVR_PLOT3D_XYZ ? 3 : p->kind == DVR_PLOT3D_Q ? (size_t)k->nq : (size_t)k->nvar;
        n += k->point_count * vals * (k->type ? 8 : 4) + (k->iblank ? k->point_count * sizeof(int) : 0);
    }
    out = (unsigned char *)malloc(n + 1);
    for (b = 0; b < p->block_count; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        size_t s = k->point_count * (k->type ? 8 : 4);
        if (p->kind == DVR_PLOT3D_XYZ) {
            memcpy(out + at, k->x, s); at += s;
            memcpy(out + at, k->y, s); at += s;
            memcpy(out + at, k->z, s); at += s;
            if (k->iblank) { memcpy(out + at, k->iblank, k->point_count * sizeof(int)); at += k->point_count * sizeof(int); }
        } else if (p->kind == DVR_PLOT3D_Q) {
            memcpy(out + at, k->q, s * (size_t)k->nq); at += s * (size_t)k->nq;
        } else {
            memcpy(out + at, k->f, s * (size_t)k->nvar); at += s * (size_t)k->nvar;
        }
    }
    *size = n;
    return out;
}

static int p3d_keep(job *j, int first)
{
    p3d_job *pj = (p3d_job *)j->ctx;
    size_t n;
    unsigned char *flat = p3d_flat(pj->p, &n);
    int same;
    if (first) {
        pj->ref = flat;
        pj->ref_size = n;
        return 1;
    }
    same = n == pj->ref_size && memcmp(flat, pj->ref, n) == 0;
    free(flat);
    return same;
}

static void p3d_undo(job *j)
{
    p3d_job *pj = (p3d_job *)j->ctx;
    dvr_plot3d_free(pj->p);
    pj->p = NULL;
}

static void p3d_sweep(const char *what, const p3dw_buf *buf, const char *path, dvr_plot3d_kind kind)
{
    p3d_job pj;
    job j = { what, p3d_run, p3d_keep, p3d_undo, &pj, 0, 0 };
    memset(&pj, 0, sizeof pj);
    pj.data = buf ? buf->data : NULL;
    pj.size = buf ? buf->size : 0;
    pj.path = path;
    pj.kind = kind;
    sweep(&j);
    free(pj.ref);
}

static int write_tmp(char *path, size_t cap, const void *data, size_t n)
{
    int fd;
    FILE *fp;
    snprintf(path, cap, "/tmp/dvr_test_alloc_XXXXXX");
    fd = mkstemp(path);
    if (fd < 0) return 0;
    fp = fdopen(fd, "wb");
    if (!fp) { close(fd); return 0; }
    if (fwrite(data, 1, n, fp) != n) { fclose(fp); return 0; }
    return fclose(fp) == 0;
}

static void test_readers(void)
{
    unsigned char bin[512];
    size_t nbin = vtk_binary(bin);
    char path[64];
    p3dw_block blk[2];
    p3dw_layout l;
    p3dw_buf buf = { NULL, 0, 0, 0 };
    double q[5 * NI * NJ * NK];
    int i, tmp_ok;
    mesh_sweep("vtk: unstructured, point data", vtk_ugrid, sizeof vtk_ugrid - 1, DVR_IO_FORMAT_VTK, NULL);
    mesh_sweep("vtk 5.1: unstructured, cell data", vtk_ugrid5, sizeof vtk_ugrid5 - 1, DVR_IO_FORMAT_VTK, NULL);
    mesh_sweep("vtk: structured grid", vtk_sgrid, sizeof vtk_sgrid - 1, DVR_IO_FORMAT_VTK, NULL);
    mesh_sweep("vtk: rectilinear, cell data", vtk_rgrid, sizeof vtk_rgrid - 1, DVR_IO_FORMAT_VTK, NULL);
    mesh_sweep("vtk: structured points", vtk_spoints, sizeof vtk_spoints - 1, DVR_IO_FORMAT_VTK, NULL);
    mesh_sweep("vtk: binary structured points", bin, nbin, DVR_IO_FORMAT_VTK, NULL);
    mesh_sweep("vtk: polydata (surface)", vtk_poly, sizeof vtk_poly - 1, DVR_IO_FORMAT_SURFACE, NULL);
    mesh_sweep("tet OFF", tet_off, sizeof tet_off - 1, DVR_IO_FORMAT_TET_OFF, NULL);
    mesh_sweep("OFF (surface)", off_surf, sizeof off_surf - 1, DVR_IO_FORMAT_SURFACE, NULL);
    mesh_sweep("UGRID", ugrid, sizeof ugrid - 1, DVR_IO_FORMAT_UGRID, NULL);
    tmp_ok = write_tmp(path, sizeof path, ugrid, sizeof ugrid - 1);
    CHECK(tmp_ok);
    if (tmp_ok) {
        mesh_sweep("dvr_io_read: UGRID file", NULL, 0, DVR_IO_FORMAT_UGRID, path);
        remove(path);
    }
    /* Plot3D */
    for (i = 0; i < 5 * NI * NJ * NK; i++) q[i] = 1 + 0.01 * i;
    memset(blk, 0, sizeof blk);
    for (i = 0; i < 2; i++) {
        blk[i].ni = NI; blk[i].nj = NJ; blk[i].nk = NK - i;
        blk[i].x = cx; blk[i].y = cy; blk[i].z = cz; blk[i].iblank = cib;
        blk[i].fsmach = 0.5; blk[i].alpha = 1; blk[i].re = 1e6; blk[i].gaminf = 1.4;
        blk[i].nq = 5; blk[i].q = q;
        blk[i].nvar = 2; blk[i].f = q;
    }
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_FORTRAN4; l.multi_grid = 1; l.precision = 8; l.iblank = 1;
    p3dw_xyz(&buf, &l, blk, 2);
    p3d_sweep("plot3d: XYZ, Fortran, 2 blocks, IBLANK", &buf, NULL, DVR_PLOT3D_XYZ);
    tmp_ok = write_tmp(path, sizeof path, buf.data, buf.size);
    CHECK(tmp_ok);
    if (tmp_ok) {
        p3d_sweep("dvr_plot3d_read: XYZ file", NULL, path, DVR_PLOT3D_XYZ);
        remove(path);
    }
    p3dw_free(&buf);
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_C_BINARY; l.precision = 4;
    p3dw_xyz(&buf, &l, blk, 1);
    p3d_sweep("plot3d: XYZ, C binary, float", &buf, NULL, DVR_PLOT3D_XYZ);
    p3dw_free(&buf);
    p3dw_q(&buf, &l, blk, 1);
    p3d_sweep("plot3d: Q, C binary", &buf, NULL, DVR_PLOT3D_Q);
    p3dw_free(&buf);
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_FORTRAN4; l.multi_grid = 1; l.precision = 8; l.overflow = 1;
    blk[0].nqc = blk[1].nqc = 0;
    p3dw_q(&buf, &l, blk, 2);
    p3d_sweep("plot3d: Q, OVERFLOW, 2 blocks", &buf, NULL, DVR_PLOT3D_Q);
    p3dw_free(&buf);
    l.overflow = 0;
    p3dw_function(&buf, &l, blk, 2);
    p3d_sweep("plot3d: function, 2 blocks", &buf, NULL, DVR_PLOT3D_FUNCTION);
    p3dw_free(&buf);
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_ASCII; l.multi_grid = 1; l.precision = 17; l.iblank = 1; l.ascii_repeats = 1;
    p3dw_xyz(&buf, &l, blk, 2);
    p3d_sweep("plot3d: XYZ, ASCII, IBLANK", &buf, NULL, DVR_PLOT3D_XYZ);
    p3dw_free(&buf);
}

int main(void)
{
    ac_init(&C);
    C.owner = pthread_self();
    C.has_owner = 1;
    grids_init();
    test_scene_create();
    test_build();
    test_renders();
    test_updates();
    test_readers();
    printf("%ld allocation calls failed one at a time, %ld gave DVR_ERROR_OUT_OF_MEMORY; %ld blocks live at "
           "the end\n", total_calls, total_failed, C.live);
    CHECK(C.live == 0);
    /* the header's promise: workers never allocate (renders and hierarchy builds on 3 threads) */
    CHECK_MSG(C.other_thread_calls == 0, "%ld allocations on worker threads", C.other_thread_calls);
    ac_destroy(&C);
    return test_summary();
}
