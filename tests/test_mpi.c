/* Sort-last over MPI (tools/dvr_mpi.h), run by tests/test_mpi.sh on 1 to 8 ranks: the composited
   image equals one node's render of all the grids to 1e-5 per channel (exact rule, no early
   termination), for grids that overlap in space and are held by different ranks, with IBLANK,
   perspective and orthographic, zoomed, with a restrict box, with ranks that hold nothing and
   ranks whose data is out of view; the two overlapping blunt-fin blocks from ../shared/data. The
   naive sort-last (each rank renders its own grids, composited by rank) differs there. Errors on
   one rank reach every rank. Prints the summary of all ranks on rank 0. */
#define DVR_IMPLEMENTATION
#define DVR_MPI_TEST_HOOKS                       /* DVR_MPI_TEST_FAIL: a rank's stage fails */
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "../tools/dvr_mpi.h"
#include "test.h"
#include <string.h>

enum { W = 64, H = 56 };
static int rank, size;

typedef struct { dvr_grid g[3]; float *f[4]; double *d[4]; int *ib; } world;

/* Three grids that overlap: a warped curvilinear block (float), a second one shifted into it
   (double, with an IBLANK hole), and a rectilinear block across both. */
static void world_make(world *w)
{
    memset(w, 0, sizeof *w);
    const int n0 = 13, n1 = 11;
    size_t v0 = (size_t)n0 * n0 * n0, v1 = (size_t)n1 * n1 * n1;
    for (int a = 0; a < 4; a++) {
        w->f[a] = (float *)malloc(v0 * sizeof(float));
        w->d[a] = (double *)malloc(v1 * sizeof(double));
    }
    w->ib = (int *)malloc(v1 * sizeof(int));
    for (size_t v = 0; v < v0; v++) {
        double u = (double)(v % n0) / (n0 - 1), s = (double)(v / n0 % n0) / (n0 - 1), t = (double)(v / (n0 * n0)) / (n0 - 1);
        w->f[0][v] = (float)(u + 0.06 * sin(4 * s));
        w->f[1][v] = (float)(s + 0.05 * cos(3 * t));
        w->f[2][v] = (float)t;
        w->f[3][v] = (float)(sin(3 * u) * cos(2 * s) + t);
    }
    for (size_t v = 0; v < v1; v++) {
        double u = (double)(v % n1) / (n1 - 1), s = (double)(v / n1 % n1) / (n1 - 1), t = (double)(v / (n1 * n1)) / (n1 - 1);
        w->d[0][v] = 0.45 + 0.8 * u;
        w->d[1][v] = 0.3 + 0.8 * s + 0.04 * sin(5 * u);
        w->d[2][v] = 0.2 + 0.9 * t;
        w->d[3][v] = 1.5 - u * s + 0.5 * t;
        w->ib[v] = !(v % n1 > 3 && v % n1 < 6 && v / n1 % n1 > 4 && v / n1 % n1 < 8);
    }
    w->g[0] = (dvr_grid){ .kind = DVR_GRID_CURVILINEAR, .type = DVR_TYPE_FLOAT32, .ni = n0, .nj = n0, .nk = n0,
                          .x = w->f[0], .y = w->f[1], .z = w->f[2], .scalar = w->f[3] };
    w->g[1] = (dvr_grid){ .kind = DVR_GRID_CURVILINEAR, .type = DVR_TYPE_FLOAT64, .ni = n1, .nj = n1, .nk = n1,
                          .x = w->d[0], .y = w->d[1], .z = w->d[2], .scalar = w->d[3], .iblank = w->ib };
    static double rx[9], ry[8], rz[7], rs[9 * 8 * 7];
    for (int i = 0; i < 9; i++) rx[i] = -0.2 + 0.17 * i + 0.004 * i * i;
    for (int j = 0; j < 8; j++) ry[j] = 0.35 + 0.1 * j;
    for (int k = 0; k < 7; k++) rz[k] = 0.1 + 0.15 * k;
    for (int v = 0; v < 9 * 8 * 7; v++) rs[v] = 0.5 + 0.4 * sin(rx[v % 9] * 4 + ry[v / 9 % 8] * 2) + rz[v / 72];
    w->g[2] = (dvr_grid){ .kind = DVR_GRID_RECTILINEAR, .type = DVR_TYPE_FLOAT64, .ni = 9, .nj = 8, .nk = 7,
                          .x = rx, .y = ry, .z = rz, .scalar = rs };
}

static void world_free(world *w)
{
    for (int a = 0; a < 4; a++) { free(w->f[a]); free(w->d[a]); }
    free(w->ib);
}

static const dvr_tf_point tf[4] = { { 0.0, 0.1, 0.3, 1.0, 1.5 }, { 0.7, 0.2, 1.0, 0.4, 3.0 },
                                    { 1.2, 1.0, 0.8, 0.1, 5.0 }, { 2.0, 1.0, 0.2, 0.1, 8.0 } };

static dvr_render_desc desc_for(int view)
{
    dvr_render_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.tf.points = tf;
    rd.tf.point_count = 4;
    rd.segment_rule = DVR_SEGMENT_RULE_EXACT;
    rd.transparency_epsilon = -1;
    rd.view.rotate[0] = 30; rd.view.rotate[1] = -40; rd.view.rotate[2] = 10;
    if (view == 1) rd.view.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    if (view == 2) { rd.view.scale = 2.5; rd.view.translate[0] = 0.2; rd.view.translate[1] = -0.1; }
    if (view == 3) {
        rd.view.has_restrict_box = 1;
        double b[6] = { 0.2, 0.25, 0.15, 1.1, 0.95, 0.9 };
        memcpy(rd.view.restrict_box, b, sizeof b);
    }
    if (view == 4) { rd.view.scale = 4; rd.view.translate[0] = 0.5; rd.view.rotate[1] = 70; }   /* part out of view */
    if (view == 5) {    /* looking down -z with the eye moved to low x: at a split across x, the side of the
                           eye (low x) is in front, though the view direction has no x component */
        rd.view.rotate[0] = rd.view.rotate[1] = rd.view.rotate[2] = 0;
        rd.view.translate[0] = 0.6; rd.view.translate[1] = 0.3;
    }
    return rd;
}

static double maxdiff(const float *a, const float *b, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++) m = fmax(m, fabs((double)a[i] - (double)b[i]));
    return m;
}

/* The grids this rank holds: grid g on rank g % size (with 2 or more ranks, the overlapping grids 0
   and 1 are held apart; the last rank of 3 or more holds... whatever g % size gives, often none). */
static size_t mine(const dvr_grid *all, size_t n, dvr_grid *out)
{
    size_t m = 0;
    for (size_t g = 0; g < n; g++)
        if ((int)(g % (size_t)size) == rank) out[m++] = all[g];
    return m;
}

/* Every grid's scalars, in place: v -> 0.8 v + 0.1 (a time step). */
static void step_scalars(const dvr_grid *all, size_t n)
{
    for (size_t g = 0; g < n; g++) {
        size_t nv = all[g].kind == DVR_GRID_SURFACE ? 0
                  : all[g].kind != DVR_GRID_UNSTRUCTURED && all[g].kind != DVR_GRID_POLYHEDRAL
                  ? (size_t)all[g].ni * all[g].nj * all[g].nk
                  : all[g].scalar_on_cells ? all[g].cell_count : all[g].point_count;
        for (size_t v = 0; v < nv; v++)
            if (all[g].type == DVR_TYPE_FLOAT64) ((double *)(uintptr_t)all[g].scalar)[v] = 0.8 * ((const double *)all[g].scalar)[v] + 0.1;
            else ((float *)(uintptr_t)all[g].scalar)[v] = 0.8f * ((const float *)all[g].scalar)[v] + 0.1f;
    }
}

/* One node's image of all the grids (on rank 0), against the distributed one; then a scalar time
   step (dvr_mpi_update_scalars: no topology travels) against a new one-node scene. */
static void compare_views(const char *what, const dvr_grid *all, size_t n, int views, int update);
static void compare(const char *what, const dvr_grid *all, size_t n, int views)
{
    compare_views(what, all, n, views, 1);
}

static void compare_views(const char *what, const dvr_grid *all, size_t n, int views, int update)
{
    dvr_grid my[16];
    size_t m = mine(all, n, my);
    dvr_mpi_scene *ms = NULL;
    dvr_error err;
    dvr_result r = dvr_mpi_scene_create(MPI_COMM_WORLD, my, m, NULL, &ms, &err);
    CHECK_MSG(r == DVR_OK, "%s: %s", what, err.message);
    dvr_scene *one = NULL;
    if (rank == 0) {
        dvr_scene_desc sd;
        memset(&sd, 0, sizeof sd);
        sd.grids = all;
        sd.grid_count = n;
        CHECK(dvr_scene_create(&sd, &one, &err) == DVR_OK);
    }
    float *a = (float *)calloc(W * H * 4, sizeof(float)), *b = (float *)calloc(W * H * 4, sizeof(float));
    for (int v = 0; ms && v < views; v++) {
        dvr_render_desc rd = desc_for(v);
        dvr_image im = { W, H, a };
        dvr_mpi_stats st;
        r = dvr_mpi_render(ms, &rd, rank == 0 ? &im : NULL, 0, &st, &err);
        CHECK_MSG(r == DVR_OK, "%s, view %d: %s", what, v, err.message);
        if (rank != 0) continue;
        dvr_image ib = { W, H, b };
        CHECK(dvr_render(one, &rd, &ib, NULL, &err) == DVR_OK);
        double d = maxdiff(a, b, W * H * 4), sum = 0;
        if (getenv("DVR_MPI_DEBUG"))
            for (size_t i = 0; i < W * H * 4; i++)
                if (fabs(a[i] - b[i]) > 1e-5)
                    fprintf(stderr, "view %d pixel (%zu, %zu) channel %zu: %.7g vs %.7g\n", v, i / 4 % W, i / 4 / W, i % 4, a[i], b[i]);
        for (size_t i = 0; i < W * H * 4; i++) sum += b[i];
        CHECK_MSG(d <= 1e-5 && sum > 1, "%s, view %d, %d ranks: largest difference %.3g (image sum %.3g)", what,
                  v, size, d, sum);
    }
    if (ms) {                                /* the bytes of the binary swap, and direct send */
        dvr_render_desc rd = desc_for(0);
        dvr_mpi_stats st;
        rd.view.scale = 0.5;                 /* the image's non-empty pixels in a smaller rectangle */
        r = dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, &st, &err);
        unsigned long long most = 0, sent = st.composite_bytes_sent, area = 0;
        MPI_Allreduce(&sent, &most, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
        if (rank == 0) {                     /* the bounding rectangle of the image's non-empty pixels */
            int x0 = W, y0 = H, x1 = -1, y1 = -1;
            for (int p = 0; p < W * H; p++)
                if (a[4 * p] != 0 || a[4 * p + 1] != 0 || a[4 * p + 2] != 0 || a[4 * p + 3] != 0) {
                    x0 = p % W < x0 ? p % W : x0, x1 = p % W > x1 ? p % W : x1;
                    y0 = p / W < y0 ? p / W : y0, y1 = p / W > y1 ? p / W : y1;
                }
            area = x1 >= x0 ? (unsigned long long)(x1 - x0 + 1) * (unsigned long long)(y1 - y0 + 1) : 0;
        }
        MPI_Bcast(&area, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
        /* a pixel of a rank's part is empty where the image is (premultiplied, "over" of non-negative
           parts), so each message lies in that rectangle; each rank sends each row once at most (its
           own, then its last rows to the root), plus a 16-byte rectangle per message (one per other
           rank at most) */
        unsigned long long bound = area * 16 + 16ull * (unsigned long long)size;
        CHECK_MSG(r == DVR_OK && most <= bound && area < (unsigned long long)W * H / 2,
                  "%s: binary swap: a rank sent %llu bytes, over %llu (a %llu-pixel rectangle of %d)", what, most,
                  bound, area, W * H);
        dvr_mpi_set_compositing(ms, DVR_MPI_DIRECT_SEND);
        r = dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, &st, &err);
        CHECK_MSG(r == DVR_OK, "%s: direct send: %s", what, err.message);
        if (rank == 0) {
            CHECK(dvr_render(one, &rd, &(dvr_image){ W, H, b }, NULL, &err) == DVR_OK);
            double d = maxdiff(a, b, W * H * 4);
            CHECK_MSG(d <= 1e-5, "%s: direct send, %d ranks: largest difference %.3g", what, size, d);
        }
        dvr_mpi_set_compositing(ms, DVR_MPI_BINARY_SWAP);
    }
    if (ms) {                                /* early termination: each rank stops its own pixels */
        dvr_render_desc rd = desc_for(0);
        rd.transparency_epsilon = 1.0 / 64;
        r = dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, NULL, &err);
        CHECK_MSG(r == DVR_OK, "%s: with early termination: %s", what, err.message);
        if (rank == 0) {
            rd.transparency_epsilon = -1;
            CHECK(dvr_render(one, &rd, &(dvr_image){ W, H, b }, NULL, &err) == DVR_OK);
            double d = maxdiff(a, b, W * H * 4), bound = size / 64.0 + 1e-5;
            CHECK_MSG(d <= bound, "%s: early termination on %d ranks: %.3g over its bound %.3g (ranks x epsilon)",
                      what, size, d, bound);
        }
    }
    if (ms && update) {
        dvr_mpi_stats st0, st;
        dvr_mpi_render(ms, &(dvr_render_desc){ .tf = { tf, 4 } }, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, &st0, &err);
        step_scalars(all, n);
        r = dvr_mpi_update_scalars(ms, NULL, &st, &err);
        CHECK_MSG(r == DVR_OK, "%s: update: %s", what, err.message);
        size_t block_bytes = st0.bytes_sent;
        CHECK_MSG(st.bytes_sent < block_bytes || block_bytes == 0, "%s: a scalar step sent %zu bytes, the blocks %zu",
                  what, st.bytes_sent, block_bytes);
        if (rank == 0) printf("%s, %d ranks: rank 0 sent %zu bytes of blocks, %zu of scalars for a time step\n", what,
                              size, block_bytes, st.bytes_sent);
        dvr_render_desc rd = desc_for(0);
        r = dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, &st, &err);
        CHECK_MSG(r == DVR_OK, "%s: render after the update: %s", what, err.message);
        if (rank == 0) {
            dvr_scene *fresh = NULL;
            dvr_scene_desc sd;
            memset(&sd, 0, sizeof sd);
            sd.grids = all;
            sd.grid_count = n;
            CHECK(dvr_scene_create(&sd, &fresh, &err) == DVR_OK);
            CHECK(fresh && dvr_render(fresh, &rd, &(dvr_image){ W, H, b }, NULL, &err) == DVR_OK);
            double d = maxdiff(a, b, W * H * 4);
            CHECK_MSG(d <= 1e-5, "%s: after a scalar step, %d ranks: largest difference %.3g", what, size, d);
            dvr_scene_destroy(fresh);
        }
    }
    free(a);
    free(b);
    dvr_scene_destroy(one);
    dvr_mpi_scene_destroy(ms);
}

/* The naive sort-last: each rank renders its own grids (framed alike), composited in rank order.
   Where overlapping grids are held by different ranks, it counts the overlap twice. */
static void test_naive_differs(const world *w)
{
    if (size < 2) return;
    dvr_grid my[3];
    size_t m = mine(w->g, 2, my);                      /* the two overlapping curvilinear grids */
    dvr_render_desc rd = desc_for(0);
    dvr_error err;
    dvr_scene_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.grids = w->g;
    sd.grid_count = 2;
    dvr_scene *all = NULL;
    CHECK(dvr_scene_create(&sd, &all, &err) == DVR_OK);
    dvr_scene_info in;
    dvr_scene_get_info(all, &in);
    rd.view.has_view_box = 1;
    memcpy(rd.view.view_box, in.bounds, sizeof in.bounds);
    float *a = (float *)calloc(W * H * 4, sizeof(float)), *acc = (float *)calloc(W * H * 4, sizeof(float));
    float *every = rank == 0 ? (float *)calloc((size_t)size * W * H * 4, sizeof(float)) : NULL;
    if (m) {
        sd.grids = my;
        sd.grid_count = m;
        dvr_scene *s = NULL;
        CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
        dvr_image im = { W, H, a };
        CHECK(s && dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
        dvr_scene_destroy(s);
    }
    MPI_Gather(a, W * H * 4, MPI_FLOAT, every, W * H * 4, MPI_FLOAT, 0, MPI_COMM_WORLD);
    if (rank == 0) {
        for (int q = 0; q < size; q++)
            for (size_t p = 0; p < W * H; p++) {
                float *d = acc + 4 * p, t = 1 - d[3];
                for (int k = 0; k < 4; k++) d[k] += t * every[(size_t)q * W * H * 4 + 4 * p + k];
            }
        rd.view.has_view_box = 0;
        dvr_image ib = { W, H, a };
        CHECK(dvr_render(all, &rd, &ib, NULL, &err) == DVR_OK);
        double d = maxdiff(acc, a, W * H * 4);
        CHECK_MSG(d > 1e-2, "the naive sort-last should count the overlap twice, yet differs by only %.3g", d);
        printf("naive sort-last on %d ranks: largest difference %.3f (dvr_mpi: below 1e-5)\n", size, d);
    }
    free(a);
    free(acc);
    free(every);
    dvr_scene_destroy(all);
}

/* An error on one rank is every rank's error, naming that rank. */
static void test_errors(const world *w)
{
    dvr_grid bad = w->g[0];
    dvr_mpi_scene *ms = NULL;
    dvr_error err;
    if (rank == size - 1) bad.ni = 1;
    dvr_result r = dvr_mpi_scene_create(MPI_COMM_WORLD, &bad, 1, NULL, &ms, &err);
    char want[32];
    snprintf(want, sizeof want, "rank %d, grids: grid 0", size - 1);
    CHECK_MSG(r == DVR_ERROR_INVALID_ARGUMENT && !ms && strstr(err.message, want), "%d: %s", (int)r, err.message);
    /* ranks that disagree on the view: refused on every rank, not a hang */
    dvr_mpi_scene *ok = NULL;
    CHECK(dvr_mpi_scene_create(MPI_COMM_WORLD, w->g, rank == 0 ? 1 : 0, NULL, &ok, &err) == DVR_OK);
    dvr_render_desc rd = desc_for(0);
    if (rank == size - 1) rd.view.rotate[1] += 1;
    float *img = rank == 0 ? (float *)calloc(W * H * 4, sizeof(float)) : NULL;
    r = dvr_mpi_render(ok, &rd, rank == 0 ? &(dvr_image){ W, H, img } : NULL, 0, NULL, &err);
    CHECK_MSG(size == 1 ? r == DVR_OK : r == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "different"),
              "%d: %s", (int)r, err.message);
    free(img);
    dvr_mpi_scene_destroy(ok);
    dvr_grid poly;                               /* a polyhedral grid without its arrays */
    memset(&poly, 0, sizeof poly);
    poly.kind = DVR_GRID_POLYHEDRAL;
    r = dvr_mpi_scene_create(MPI_COMM_WORLD, &poly, rank == 0 ? 1 : 0, NULL, &ms, &err);
    CHECK_MSG(r == DVR_ERROR_INVALID_ARGUMENT && !ms && strstr(err.message, "rank 0, grids: "), "%d: %s", (int)r,
              err.message);
}

/* Whether every rank holds the same error message (a hash of it, compared over the ranks). */
static int same_everywhere(const char *msg)
{
    unsigned long long h = 1469598103934665603ull, lo, hi;
    for (const char *c = msg; *c; c++) h = (h ^ (unsigned char)*c) * 1099511628211ull;
    MPI_Allreduce(&h, &lo, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&h, &hi, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
    return lo == hi;
}

static int alloc_fail;                           /* the allocator below fails while set */
static void *test_alloc(size_t n, void *user) { (void)user; return alloc_fail ? NULL : malloc(n); }
static void test_free(void *p, void *user) { (void)user; free(p); }

/* One rank fails at each stage (its allocations there made to fail by DVR_MPI_TEST_FAIL; at the
   scene and the render also through a failing dvr_allocator): every rank returns the same error,
   naming that rank and the stage, none waits for ever (tests/test_mpi.sh runs it under timeout),
   and after a failed render or update the scene still renders. */
static void test_fail_stages(const world *w)
{
    static const char *stage[] = { "decompose", "migrate", "scene", "render", "composite", "composite", "update",
                                   "scene", "render" };
    dvr_grid my[3];
    size_t m = mine(w->g, 3, my);
    for (int s = 0; s < 9; s++) {
        int bad = s % 2 ? 0 : size - 1, later = s >= 3 && s != 7, by_alloc = s >= 7;
        char env[64], want[64];
        snprintf(env, sizeof env, "%s %d", stage[s], bad);
        snprintf(want, sizeof want, "rank %d, %s: ", bad, stage[s]);
        dvr_scene_desc sd;
        memset(&sd, 0, sizeof sd);
        sd.allocator.alloc = test_alloc;
        sd.allocator.free = test_free;
        if (!later && !by_alloc) setenv("DVR_MPI_TEST_FAIL", env, 1);
        alloc_fail = s == 7 && rank == bad;
        dvr_mpi_scene *ms = NULL;
        dvr_error err;
        memset(&err, 0, sizeof err);
        dvr_result r = dvr_mpi_scene_create(MPI_COMM_WORLD, my, m, &sd, &ms, &err);
        alloc_fail = 0;
        if (!later) {
            unsetenv("DVR_MPI_TEST_FAIL");
            CHECK_MSG(r == DVR_ERROR_OUT_OF_MEMORY && !ms && strstr(err.message, want) && same_everywhere(err.message),
                      "%s on rank %d: %d: %s", stage[s], bad, (int)r, err.message);
            continue;
        }
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (!ms) continue;
        if (s == 5) dvr_mpi_set_compositing(ms, DVR_MPI_DIRECT_SEND);
        float *img = rank == 0 ? (float *)calloc(W * H * 4, sizeof(float)) : NULL;
        dvr_render_desc rd = desc_for(0);
        dvr_image im = { W, H, img };
        if (by_alloc) alloc_fail = rank == bad;
        else setenv("DVR_MPI_TEST_FAIL", env, 1);
        r = s == 6 ? dvr_mpi_update_scalars(ms, NULL, NULL, &err)
                   : dvr_mpi_render(ms, &rd, rank == 0 ? &im : NULL, 0, NULL, &err);
        alloc_fail = 0;
        unsetenv("DVR_MPI_TEST_FAIL");
        CHECK_MSG(r == DVR_ERROR_OUT_OF_MEMORY && strstr(err.message, want) && same_everywhere(err.message),
                  "%s on rank %d: %d: %s", stage[s], bad, (int)r, err.message);
        r = dvr_mpi_render(ms, &rd, rank == 0 ? &im : NULL, 0, NULL, &err);
        CHECK_MSG(r == DVR_OK, "a render after a failed %s: %s", stage[s], err.message);
        free(img);
        dvr_mpi_scene_destroy(ms);
    }
}

/* The points of all the grids inside the closed box b (rank 0's count of the world, by itself). */
static size_t points_in(const dvr_grid *all, size_t n, const double b[6])
{
    size_t c = 0;
    for (size_t g = 0; g < n; g++) {
        const dvr_grid *G = &all[g];
        for (int k = 0; k < G->nk; k++)
            for (int j = 0; j < G->nj; j++)
                for (int i = 0; i < G->ni; i++) {
                    size_t v = (size_t)i + (size_t)G->ni * ((size_t)j + (size_t)G->nj * (size_t)k);
                    double p[3];
                    if (G->kind == DVR_GRID_RECTILINEAR) {
                        p[0] = ((const double *)G->x)[i], p[1] = ((const double *)G->y)[j], p[2] = ((const double *)G->z)[k];
                    } else
                        for (int a = 0; a < 3; a++) {
                            const void *x = a == 0 ? G->x : a == 1 ? G->y : G->z;
                            p[a] = G->type == DVR_TYPE_FLOAT64 ? ((const double *)x)[v] : ((const float *)x)[v];
                        }
                    c += p[0] >= b[0] && p[0] <= b[3] && p[1] >= b[1] && p[1] <= b[4] && p[2] >= b[2] && p[2] <= b[5];
                }
    }
    return c;
}

/* The distributed image of view `view` against one node's (one) on rank 0: the largest difference. */
static double against_one(dvr_mpi_scene *ms, dvr_scene *one, int view, float *a, float *b, dvr_mpi_stats *st,
                          dvr_result *r)
{
    dvr_render_desc rd = desc_for(view);
    dvr_error err;
    *r = dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, st, &err);
    double d = 0;
    if (rank == 0 && *r == DVR_OK && dvr_render(one, &rd, &(dvr_image){ W, H, b }, NULL, &err) == DVR_OK)
        d = maxdiff(a, b, W * H * 4);
    MPI_Bcast(&d, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return d;
}

/* Rebalancing: by given costs (rank 0 eight times dearer than the others: its box must lose most
   of its points), then by the measured times when over a threshold; every image still one node's,
   and a scalar step after it still exact. A failed rebalancing leaves the scene as it was. */
static void test_rebalance(void)
{
    world w;
    world_make(&w);                              /* its own: the scalar step below changes it */
    dvr_grid my[3];
    size_t m = mine(w.g, 3, my);
    dvr_mpi_scene *ms = NULL;
    dvr_error err;
    dvr_result r = dvr_mpi_scene_create(MPI_COMM_WORLD, my, m, NULL, &ms, &err);
    CHECK_MSG(r == DVR_OK, "%s", err.message);
    dvr_scene *one = NULL;
    dvr_scene_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.grids = w.g;
    sd.grid_count = 3;
    CHECK(dvr_scene_create(&sd, &one, &err) == DVR_OK);
    float *a = (float *)calloc(W * H * 4, sizeof(float)), *b = (float *)calloc(W * H * 4, sizeof(float));
    double *cost = (double *)malloc((size_t)size * sizeof(double));
    for (int q = 0; q < size; q++) cost[q] = q == 0 ? 8 : 1;
    dvr_mpi_stats st, st2;
    memset(&st, 0, sizeof st);
    double d = ms ? against_one(ms, one, 0, a, b, &st, &r) : 1;
    size_t before = points_in(w.g, 3, st.box);
    unsigned long long hold[2] = { before, 0 };
    if (ms) r = dvr_mpi_rebalance(ms, cost, &st, &err);
    CHECK_MSG(r == DVR_OK && st.rebalances == 1, "rebalance by given costs: %s", err.message);
    hold[1] = points_in(w.g, 3, st.box);
    MPI_Bcast(hold, 2, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
    /* equal costs would leave it (8 + size - 1) / size of its 8, a fraction of its points; the floor and the
       samples' steps move that a little */
    double ideal = (8.0 + size - 1) / (8.0 * size);
    if (size > 1)
        CHECK_MSG(hold[1] < (ideal + 0.15) * hold[0], "rank 0, eight times as dear, keeps %llu of its %llu points "
                  "(ideally %.2f of them)", hold[1], hold[0], ideal);
    else CHECK_MSG(hold[1] == hold[0], "one rank: its box holds every point (%llu, %llu)", hold[1], hold[0]);
    for (int v = 0; ms && v < 6; v++) {
        d = against_one(ms, one, v, a, b, &st, &r);
        CHECK_MSG(r == DVR_OK && d <= 1e-5, "after rebalancing, view %d, %d ranks: %d, largest difference %.3g", v,
                  size, (int)r, d);
    }
    /* on its own: a zoomed view, then the next render rebalances when the last was over 1.0 (for ranks
       that share nothing, that is all but certain); then off */
    if (ms) dvr_mpi_set_rebalance(ms, 1.0);
    d = ms ? against_one(ms, one, 4, a, b, &st, &r) : 1;
    int due = r == DVR_OK && st.seconds_render_max > st.seconds_render_mean;
    d = ms ? against_one(ms, one, 4, a, b, &st2, &r) : 1;
    CHECK_MSG(r == DVR_OK && d <= 1e-5 && st2.rebalances == st.rebalances + (uint64_t)due && (size == 1 || due),
              "threshold 1.0: %d, %.3g, rebalances %llu then %llu (max %.4g, mean %.4g)", (int)r, d,
              (unsigned long long)st.rebalances, (unsigned long long)st2.rebalances, st.seconds_render_max,
              st.seconds_render_mean);
    if (ms) dvr_mpi_set_rebalance(ms, 0);
    d = ms ? against_one(ms, one, 4, a, b, &st, &r) : 1;
    CHECK_MSG(r == DVR_OK && st.rebalances == st2.rebalances, "threshold 0: rebalanced (%llu, %llu)",
              (unsigned long long)st.rebalances, (unsigned long long)st2.rebalances);
    /* failures: bad costs, costs that differ between ranks, a rank failing to migrate; the scene renders
       as before each */
    uint64_t n0 = st.rebalances;
    cost[0] = rank == size - 1 ? NAN : 8;
    r = ms ? dvr_mpi_rebalance(ms, cost, NULL, &err) : DVR_OK;
    CHECK_MSG(r == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "rebalance: ") && same_everywhere(err.message),
              "a NaN cost: %d: %s", (int)r, err.message);
    cost[0] = rank == size - 1 ? 7 : 8;
    r = ms ? dvr_mpi_rebalance(ms, cost, NULL, &err) : DVR_OK;
    CHECK_MSG(size == 1 ? r == DVR_OK : r == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "different costs"),
              "costs that differ: %d: %s", (int)r, err.message);
    if (size == 1) n0++;
    cost[0] = 8;
    char env[32];
    snprintf(env, sizeof env, "migrate %d", size - 1);
    setenv("DVR_MPI_TEST_FAIL", env, 1);
    r = ms ? dvr_mpi_rebalance(ms, cost, NULL, &err) : DVR_OK;
    unsetenv("DVR_MPI_TEST_FAIL");
    char want[32];
    snprintf(want, sizeof want, "rank %d, migrate: ", size - 1);
    CHECK_MSG(r == DVR_ERROR_OUT_OF_MEMORY && strstr(err.message, want) && same_everywhere(err.message),
              "a rank failing to migrate: %d: %s", (int)r, err.message);
    d = ms ? against_one(ms, one, 2, a, b, &st, &r) : 1;
    CHECK_MSG(r == DVR_OK && d <= 1e-5 && st.rebalances == n0, "after failed rebalancings: %d, %.3g, %llu rebalances",
              (int)r, d, (unsigned long long)st.rebalances);
    /* a scalar step after rebalancing: the new decomposition's sub-blocks travel */
    step_scalars(w.g, 3);
    r = ms ? dvr_mpi_update_scalars(ms, NULL, NULL, &err) : DVR_OK;
    CHECK_MSG(r == DVR_OK, "update after rebalancing: %s", err.message);
    dvr_scene_destroy(one);
    one = NULL;
    CHECK(dvr_scene_create(&sd, &one, &err) == DVR_OK);
    d = ms ? against_one(ms, one, 0, a, b, &st, &r) : 1;
    CHECK_MSG(r == DVR_OK && d <= 1e-5, "a scalar step after rebalancing, %d ranks: %.3g", size, d);
    free(cost);
    free(a);
    free(b);
    dvr_scene_destroy(one);
    dvr_mpi_scene_destroy(ms);
    world_free(&w);
}

/* The reach of the migration: a coarse grid (cells 0.5 long) and a one-cell grid inside one of its
   cells, at x 0.55 to 0.7. On 2 ranks the boxes split at x = 0.85 (the samples' median), so the
   small grid lies outside the box beyond it, yet a sight line crossing that face there has its
   nearest polygon before the face on the small grid: that rank needs the small grid, though none
   of its cells touches the box, because a cell of the coarse grid that does reaches it. */
static void test_reach(void)
{
    static double cx[5] = { 0, 0.5, 1, 1.5, 2 }, cy[3] = { 0, 0.5, 1 }, cs[45];
    static double fx[2] = { 0.55, 0.7 }, fy[2] = { 0.3, 0.7 }, fs[8];
    for (int v = 0; v < 45; v++) cs[v] = 0.2 + 0.3 * cx[v % 5] + 0.1 * cy[v / 5 % 3];
    for (int v = 0; v < 8; v++) fs[v] = 1.6;
    dvr_grid g[2] = {
        { .kind = DVR_GRID_RECTILINEAR, .type = DVR_TYPE_FLOAT64, .ni = 5, .nj = 3, .nk = 3, .x = cx, .y = cy,
          .z = cy, .scalar = cs },
        { .kind = DVR_GRID_RECTILINEAR, .type = DVR_TYPE_FLOAT64, .ni = 2, .nj = 2, .nk = 2, .x = fx, .y = fy,
          .z = fy, .scalar = fs } };
    dvr_grid my[2];
    size_t m = mine(g, 2, my);
    dvr_mpi_scene *ms = NULL;
    dvr_error err;
    dvr_mpi_stats st;
    CHECK_MSG(dvr_mpi_scene_create(MPI_COMM_WORLD, my, m, NULL, &ms, &err) == DVR_OK, "%s", err.message);
    dvr_scene *one = NULL;
    dvr_scene_desc sd;
    memset(&sd, 0, sizeof sd);
    sd.grids = g;
    sd.grid_count = 2;
    CHECK(dvr_scene_create(&sd, &one, &err) == DVR_OK);   /* on every rank: any may be the root */
    float *a = (float *)calloc(W * H * 4, sizeof(float)), *b = (float *)calloc(W * H * 4, sizeof(float));
    static const int sizes[2][3] = { { W, H, 1 }, { 5, 3, 0 } };   /* width, height, root: the last rank? */
    for (int v = 0; ms && v < 2; v++) {         /* another root; an image of fewer rows than ranks */
        int w = sizes[v][0], h = sizes[v][1], root = sizes[v][2] ? size - 1 : 0;
        dvr_render_desc rd = desc_for(0);
        rd.view.rotate[1] = 80;
        dvr_result r = dvr_mpi_render(ms, &rd, rank == root ? &(dvr_image){ w, h, a } : NULL, root, &st, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (rank != root) continue;
        CHECK(dvr_render(one, &rd, &(dvr_image){ w, h, b }, NULL, &err) == DVR_OK);
        double d = maxdiff(a, b, (size_t)w * h * 4);
        CHECK_MSG(d <= 1e-5, "%d x %d on root %d, %d ranks: largest difference %.3g", w, h, root, size, d);
    }
    static const double rot[4][2] = { { 10, 80 }, { -10, -80 }, { 0, 90 }, { 20, 60 } };
    for (int v = 0; ms && v < 4; v++) {
        dvr_render_desc rd = desc_for(0);
        rd.view.rotate[0] = rot[v][0], rd.view.rotate[1] = rot[v][1], rd.view.rotate[2] = 0;
        dvr_result r = dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, &st, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (rank != 0) continue;
        CHECK(dvr_render(one, &rd, &(dvr_image){ W, H, b }, NULL, &err) == DVR_OK);
        double d = maxdiff(a, b, W * H * 4);
        CHECK_MSG(d <= 1e-5, "a grid beyond the box, view %d, %d ranks: largest difference %.3g", v, size, d);
    }
    free(a);
    free(b);
    dvr_scene_destroy(one);
    dvr_mpi_scene_destroy(ms);
}

/* Grid 0 of the world as an unstructured mesh of hexahedra, with the other two grids. */
static void test_unstructured(const world *w)
{
    const int n = w->g[0].ni, m = n - 1;
    size_t nc = (size_t)m * m * m;
    int *cells = (int *)malloc(nc * 8 * sizeof(int));
    unsigned char *types = (unsigned char *)malloc(nc);
    for (size_t c = 0; c < nc; c++) {
        int i = (int)(c % m), j = (int)(c / m % m), k = (int)(c / ((size_t)m * m));
        int b = i + n * (j + n * k), sj = n, sk = n * n;
        int h[8] = { b, b + 1, b + 1 + sj, b + sj, b + sk, b + 1 + sk, b + 1 + sj + sk, b + sj + sk };
        memcpy(cells + 8 * c, h, sizeof h);
        types[c] = DVR_CELL_HEXAHEDRON;
    }
    dvr_grid g[3] = { w->g[0], w->g[1], w->g[2] };
    memset(&g[0], 0, sizeof g[0]);
    g[0].kind = DVR_GRID_UNSTRUCTURED;
    g[0].type = DVR_TYPE_FLOAT32;
    g[0].point_count = (size_t)n * n * n;
    g[0].x = w->f[0], g[0].y = w->f[1], g[0].z = w->f[2], g[0].scalar = w->f[3];
    g[0].cell_count = nc;
    g[0].cells = cells;
    g[0].cell_types = types;
    compare_views("hexahedra with two structured grids", g, 3, 4, 1);
    float *per_cell = (float *)malloc(nc * sizeof(float));   /* the same cells, a value per cell */
    for (size_t c = 0; c < nc; c++) per_cell[c] = (float)(0.3 + 1.2 * (double)(c % m) / m + 0.2 * sin((double)c));
    g[0].scalar = per_cell;
    g[0].scalar_on_cells = 1;
    compare_views("hexahedra with cell scalars", g, 3, 2, 1);
    /* a time step in a new array (dvr_mpi_update_scalars' scalars[g]) */
    float *next = (float *)malloc(nc * sizeof(float));
    for (size_t c = 0; c < nc; c++) next[c] = (float)(1.8 - 1.1 * (double)(c / m % m) / m);
    dvr_grid my[3];
    size_t mn = mine(g, 3, my);
    const void *sc[3] = { NULL, NULL, NULL };
    for (size_t k = 0; k < mn; k++)
        if (my[k].kind == DVR_GRID_UNSTRUCTURED) sc[k] = next;
    dvr_mpi_scene *ms = NULL;
    dvr_error err;
    CHECK_MSG(dvr_mpi_scene_create(MPI_COMM_WORLD, my, mn, NULL, &ms, &err) == DVR_OK, "%s", err.message);
    CHECK_MSG(ms && dvr_mpi_update_scalars(ms, sc, NULL, &err) == DVR_OK, "%s", err.message);
    float *a = (float *)calloc(W * H * 4, sizeof(float)), *b = (float *)calloc(W * H * 4, sizeof(float));
    dvr_render_desc rd = desc_for(0);
    CHECK_MSG(ms && dvr_mpi_render(ms, &rd, rank == 0 ? &(dvr_image){ W, H, a } : NULL, 0, NULL, &err) == DVR_OK,
              "%s", err.message);
    if (rank == 0) {
        g[0].scalar = next;
        dvr_scene_desc sd;
        memset(&sd, 0, sizeof sd);
        sd.grids = g;
        sd.grid_count = 3;
        dvr_scene *one = NULL;
        CHECK(dvr_scene_create(&sd, &one, &err) == DVR_OK);
        CHECK(one && dvr_render(one, &rd, &(dvr_image){ W, H, b }, NULL, &err) == DVR_OK);
        double d = maxdiff(a, b, W * H * 4);
        CHECK_MSG(d <= 1e-5, "cell scalars in a new array, %d ranks: largest difference %.3g", size, d);
        dvr_scene_destroy(one);
    }
    dvr_mpi_scene_destroy(ms);
    free(a);
    free(b);
    free(next);
    free(per_cell);
    free(cells);
    free(types);
}

/* Grid 0 of the world as a polyhedral grid (its hexahedra as faces, owners and neighbours: the
   interior faces first), with the other two grids; then with a value per cell. */
static void test_polyhedral(const world *w)
{
    const int n = w->g[0].ni, m = n - 1;
    size_t nc = (size_t)m * m * m, nf = 3 * (size_t)n * m * m, at = 0, in = 0;
    int *off = (int *)malloc((nf + 1) * sizeof(int)), *fp = (int *)malloc(4 * nf * sizeof(int));
    int *own = (int *)malloc(nf * sizeof(int)), *nb = (int *)malloc(nf * sizeof(int));
    for (int pass = 0; pass < 2; pass++)         /* interior faces, then the boundary's */
        for (int a = 0; a < 3; a++)
            for (int k = 0; k < (a == 2 ? n : m); k++)
                for (int j = 0; j < (a == 1 ? n : m); j++)
                    for (int i = 0; i < (a == 0 ? n : m); i++) {
                        int c[3] = { i, j, k }, s = c[a], inner = s > 0 && s < m;
                        if (inner != (pass == 0)) continue;
                        int lo[3] = { i, j, k }, hi[3] = { i, j, k };
                        lo[a] = s - 1;           /* the cells on either side, along axis a */
                        int cl = s > 0 ? lo[0] + m * (lo[1] + m * lo[2]) : -1;
                        int ch = s < m ? hi[0] + m * (hi[1] + m * hi[2]) : -1;
                        int u = (a + 1) % 3, v = (a + 2) % 3, q[4][3];
                        for (int r = 0; r < 4; r++) {
                            q[r][0] = i, q[r][1] = j, q[r][2] = k;
                            q[r][u] += r == 1 || r == 2;
                            q[r][v] += r >= 2;
                        }
                        off[at] = (int)(4 * at);
                        for (int r = 0; r < 4; r++) fp[4 * at + (size_t)r] = q[r][0] + n * (q[r][1] + n * q[r][2]);
                        own[at] = cl >= 0 ? cl : ch;
                        nb[at] = cl >= 0 && ch >= 0 ? ch : -1;
                        in += pass == 0;
                        at++;
                    }
    off[at] = (int)(4 * at);
    dvr_grid g[3] = { w->g[0], w->g[1], w->g[2] };
    memset(&g[0], 0, sizeof g[0]);
    g[0].kind = DVR_GRID_POLYHEDRAL;
    g[0].type = DVR_TYPE_FLOAT32;
    g[0].point_count = (size_t)n * n * n;
    g[0].x = w->f[0], g[0].y = w->f[1], g[0].z = w->f[2], g[0].scalar = w->f[3];
    g[0].cell_count = nc;
    g[0].face_count = at;
    g[0].internal_face_count = in;
    g[0].face_offsets = off, g[0].face_points = fp, g[0].owner = own, g[0].neighbour = nb;
    compare_views("polyhedra with two structured grids", g, 3, 3, 1);
    float *per_cell = (float *)malloc(nc * sizeof(float));
    for (size_t c = 0; c < nc; c++) per_cell[c] = (float)(1.5 - 1.1 * (double)(c / m % m) / m + 0.1 * cos((double)c));
    g[0].scalar = per_cell;
    g[0].scalar_on_cells = 1;
    compare_views("polyhedra with cell scalars", g, 3, 2, 1);
    free(per_cell);
    free(off);
    free(fp);
    free(own);
    free(nb);
}

/* The three grids of the world with two surfaces: a tilted sheet across them, half transparent,
   and a small opaque square inside them (it ends the sight lines). */
static void test_surfaces(const world *w)
{
    enum { S = 9 };
    static float sp[3][S * S + 4];
    static int tri[3 * (2 * (S - 1) * (S - 1) + 2)];
    int nt = 0;
    for (int v = 0; v < S * S; v++) {
        double u = (double)(v % S) / (S - 1), s = (double)(v / S) / (S - 1);
        sp[0][v] = (float)(-0.1 + 1.3 * u), sp[1][v] = (float)(0.0 + 1.2 * s);
        sp[2][v] = (float)(0.35 + 0.3 * u + 0.1 * sin(3 * s));
    }
    for (int j = 0; j + 1 < S; j++)
        for (int i = 0; i + 1 < S; i++) {
            int a = i + S * j;
            int t6[6] = { a, a + 1, a + 1 + S, a, a + 1 + S, a + S };
            memcpy(tri + 3 * nt, t6, sizeof t6);
            nt += 2;
        }
    const float sq[4][3] = { { 0.5f, 0.45f, 0.75f }, { 0.8f, 0.45f, 0.75f }, { 0.8f, 0.7f, 0.8f }, { 0.5f, 0.7f, 0.8f } };
    for (int v = 0; v < 4; v++)
        for (int a = 0; a < 3; a++) sp[a][S * S + v] = sq[v][a];
    int t2[6] = { S * S, S * S + 1, S * S + 2, S * S, S * S + 2, S * S + 3 };
    memcpy(tri + 3 * nt, t2, sizeof t2);
    dvr_grid g[5] = { w->g[0], w->g[1], w->g[2] };
    memset(&g[3], 0, 2 * sizeof g[3]);
    g[3].kind = g[4].kind = DVR_GRID_SURFACE;
    g[3].type = g[4].type = DVR_TYPE_FLOAT32;
    g[3].point_count = g[4].point_count = S * S + 4;
    g[3].x = g[4].x = sp[0], g[3].y = g[4].y = sp[1], g[3].z = g[4].z = sp[2];
    g[3].triangle_count = (size_t)nt, g[3].triangles = tri;
    g[4].triangle_count = 2, g[4].triangles = tri + 3 * nt;
    const float c3[4] = { 0.9f, 0.85f, 0.2f, 0.5f }, c4[4] = { 0.2f, 0.9f, 0.9f, 1.0f };
    memcpy(g[3].color, c3, sizeof c3);
    memcpy(g[4].color, c4, sizeof c4);
    compare_views("two surfaces among the three grids", g, 5, 3, 1);
}

static void test_bluntfin_blocks(void)
{
    const char *dir = test_data_dir();
    char px[1024], pq[1024];
    snprintf(px, sizeof px, "%s/plot3d_multiblock_bluntfin/multi-bin.xyz", dir);
    snprintf(pq, sizeof pq, "%s/plot3d_multiblock_bluntfin/multi-bin.q", dir);
    dvr_plot3d *xyz = NULL, *q = NULL;
    dvr_error err;
    FILE *f = fopen(px, "rb");
    if (!f) {                                    /* the checks below: 2 reads, compare()'s */
        SKIP(rank == 0 ? 26 : 12, "no ../shared/data/plot3d_multiblock_bluntfin (set DVR_DATA)");
        return;
    }
    fclose(f);
    CHECK(dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK);
    CHECK(dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK);
    dvr_grid g[2];
    float *rho[2] = { 0, 0 };
    for (size_t b = 0; xyz && q && b < 2 && b < (size_t)xyz->block_count; b++) {
        size_t n = (size_t)xyz->blocks[b].ni * xyz->blocks[b].nj * xyz->blocks[b].nk;
        rho[b] = (float *)malloc(n * sizeof(double));
        if (dvr_plot3d_derive(q, b, DVR_P3D_DENSITY, 0, xyz->blocks[b].type, rho[b], &err) != DVR_OK
            || dvr_plot3d_grid(xyz, b, rho[b], xyz->blocks[b].type, &g[b], &err) != DVR_OK)
            fprintf(stderr, "%s\n", err.message);
    }
    compare("blunt-fin blocks", g, 2, 3);
    free(rho[0]);
    free(rho[1]);
    dvr_plot3d_free(xyz);
    dvr_plot3d_free(q);
}

/* post.vtk, 8,750 tetrahedra, all on rank 0 at first (the migration spreads them). */
static void test_post_vtk(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/post_tetra_vtk/post.vtk", test_data_dir());
    FILE *f = fopen(path, "rb");
    if (!f) {                                    /* 1 read, then compare_views(3 views)'s */
        SKIP(rank == 0 ? 25 : 11, "no ../shared/data/post_tetra_vtk (set DVR_DATA)");
        return;
    }
    fclose(f);
    dvr_io_mesh mesh;
    dvr_error err;
    dvr_result r = dvr_io_vtk_read(path, NULL, &mesh, &err);
    CHECK_MSG(r == DVR_OK, "%s", err.message);
    if (r != DVR_OK) return;
    compare_views("post.vtk", &mesh.grid, 1, 3, 1);
    dvr_io_mesh_free(&mesh);
}

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    world w;
    world_make(&w);
    compare("three overlapping grids", w.g, 3, 6);
    compare("one grid", w.g + 1, 1, 2);
    test_naive_differs(&w);
    test_errors(&w);
    test_fail_stages(&w);
    test_rebalance();
    test_reach();
    test_unstructured(&w);
    test_polyhedral(&w);
    test_surfaces(&w);
    test_bluntfin_blocks();
    test_post_vtk();
    world_free(&w);
    (void)test_summary;                          /* the counts of every rank are summed instead */
    int mine_counts[3] = { test_passed, test_failed, test_skipped }, sums[3];
    MPI_Reduce(mine_counts, sums, 3, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
    if (rank == 0) printf("%d passed, %d failed, %d skipped (%d ranks)\n", sums[0], sums[1], sums[2], size);
    MPI_Finalize();
    return rank == 0 ? sums[1] != 0 : 0;
}
