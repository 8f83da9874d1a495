/* The soak: renders of random small scenes (curvilinear, rectilinear, tetrahedra, hexahedra,
   surfaces, one to three grids each; views, projections, rules, previews, restrict boxes, image
   sizes, 1 or 2 render threads, hierarchy on demand or at creation, all from a seeded PRNG) by 4
   application threads, each with its own scenes and also rendering one shared scene whose
   hierarchy is built on demand by whichever render needs it first. A progress callback cancels
   renders at random fractions. Checked: a cancelled render returns DVR_ERROR_CANCELLED and
   leaves its thread's allocator with the blocks it had before; every render repeated with the
   same scene and description (after a cancelled one too) is bit-identical to the first; nothing
   is live in any allocator at the end (and LeakSanitizer, in the ASan build, agrees); resident
   memory at the last render within RSS_SLACK_KB of the resident memory after warm-up (a tenth
   of the renders; half, in runs under 2000), both taken while all the threads run (not checked under ASan, whose shadow
   memory and quarantine make RSS meaningless).

   usage: soak [renders]   (default 10000; make test runs 300) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tests/test.h"
#include "tests/alloc_count.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define SOAK_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SOAK_ASAN 1
#endif
#endif
#ifndef SOAK_ASAN
#define SOAK_ASAN 0
#endif

#define THREADS 4
#define MAX_SIDE 40
#define RSS_SLACK_KB 8192      /* 8 MiB: the allocator's arenas settling; a leak of 1 KB a render
                                  over 10,000 renders would pass it, but not the live count */

typedef struct rng { uint64_t s; } rng;

static uint64_t rng_next(rng *r)     /* xorshift64* (Vigna 2016) */
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * 2685821657736338717ULL;
}

static double rng_unit(rng *r) { return (double)(rng_next(r) >> 11) / 9007199254740992.0; }
static int rng_int(rng *r, int lo, int hi) { return lo + (int)(rng_next(r) % (uint64_t)(hi - lo + 1)); }

static long rss_kb(void)
{
    long pages = 0, resident = 0;
    FILE *fp = fopen("/proc/self/statm", "r");
    if (!fp) return -1;
    if (fscanf(fp, "%ld %ld", &pages, &resident) != 2) resident = -1;
    fclose(fp);
    return resident < 0 ? -1 : resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/* ---- random scenes ------------------------------------------------------------------- */
typedef struct grid_data {
    dvr_grid g;
    double *x, *y, *z, *s;
    int *iblank;
    int64_t *cells;
    unsigned char *types;
    int32_t *tri;
} grid_data;

typedef struct scene_data {
    grid_data grids[3];
    dvr_grid g[3];
    int count;
} scene_data;

static void grid_data_free(grid_data *d)
{
    free(d->x); free(d->y); free(d->z); free(d->s); free(d->iblank); free(d->cells); free(d->types);
    free(d->tri);
    memset(d, 0, sizeof *d);
}

/* A jittered lattice of ni x nj x nk points at offset o, and a smooth scalar. */
static void lattice(rng *r, grid_data *d, int ni, int nj, int nk, const double o[3])
{
    size_t n = (size_t)ni * nj * nk, v = 0;
    double a = rng_unit(r) * 2 - 1, b = rng_unit(r) * 2 - 1;
    d->x = (double *)malloc(n * sizeof(double));
    d->y = (double *)malloc(n * sizeof(double));
    d->z = (double *)malloc(n * sizeof(double));
    d->s = (double *)malloc(n * sizeof(double));
    for (int k = 0; k < nk; k++)
        for (int j = 0; j < nj; j++)
            for (int i = 0; i < ni; i++, v++) {
                d->x[v] = o[0] + i / (ni - 1.0) + 0.15 / ni * (rng_unit(r) - 0.5);
                d->y[v] = o[1] + j / (nj - 1.0) + 0.15 / nj * (rng_unit(r) - 0.5);
                d->z[v] = o[2] + k / (nk - 1.0) + 0.15 / nk * (rng_unit(r) - 0.5);
                d->s[v] = a * d->x[v] + b * d->y[v] * d->y[v] + d->z[v] + 0.2 * rng_unit(r);
            }
}

static int64_t lat(int i, int j, int k, int ni, int nj) { return i + (int64_t)ni * (j + (int64_t)nj * k); }

static void random_grid(rng *r, grid_data *d, int kind, const double o[3])
{
    int ni = rng_int(r, 2, 5), nj = rng_int(r, 2, 5), nk = rng_int(r, 2, 4);
    dvr_grid *g = &d->g;
    memset(g, 0, sizeof *g);
    g->type = DVR_TYPE_FLOAT64;
    if (kind == 4) {                               /* a surface: two triangles across the volume */
        static const double sx[4] = { 0, 1, 1, 0 }, sy[4] = { 0, 0, 1, 1 };
        d->x = (double *)malloc(4 * sizeof(double));
        d->y = (double *)malloc(4 * sizeof(double));
        d->z = (double *)malloc(4 * sizeof(double));
        d->tri = (int32_t *)malloc(6 * sizeof(int32_t));
        for (int v = 0; v < 4; v++) {
            d->x[v] = o[0] + sx[v] * 1.2 - 0.1;
            d->y[v] = o[1] + sy[v] * 1.2 - 0.1;
            d->z[v] = o[2] + 0.3 + 0.4 * rng_unit(r);
        }
        d->tri[0] = 0; d->tri[1] = 1; d->tri[2] = 2; d->tri[3] = 0; d->tri[4] = 2; d->tri[5] = 3;
        g->kind = DVR_GRID_SURFACE;
        g->point_count = 4; g->x = d->x; g->y = d->y; g->z = d->z;
        g->triangle_count = 2; g->triangles = d->tri; g->index_type = DVR_INDEX_INT32;
        for (int c = 0; c < 4; c++) g->color[c] = (float)(0.2 + 0.8 * rng_unit(r));
        return;
    }
    lattice(r, d, ni, nj, nk, o);
    g->x = d->x; g->y = d->y; g->z = d->z; g->scalar = d->s;
    if (kind == 0 || kind == 1) {
        g->kind = kind == 0 ? DVR_GRID_CURVILINEAR : DVR_GRID_RECTILINEAR;
        g->ni = ni; g->nj = nj; g->nk = nk;
        if (kind == 1) {                           /* axes: the first row of each direction */
            for (int i = 0; i < ni; i++) d->x[i] = o[0] + i / (ni - 1.0);
            for (int j = 0; j < nj; j++) d->y[j] = o[1] + j / (nj - 1.0) + 0.01 * j * j;
            for (int k = 0; k < nk; k++) d->z[k] = o[2] + k / (nk - 1.0);
        }
        if (rng_int(r, 0, 2) == 0) {
            size_t n = (size_t)ni * nj * nk;
            d->iblank = (int *)malloc(n * sizeof(int));
            for (size_t v = 0; v < n; v++) d->iblank[v] = rng_int(r, 0, 9) != 0;
            g->iblank = d->iblank;
        }
        return;
    }
    /* unstructured: each lattice cell a hexahedron (kind 3) or six tetrahedra around its diagonal
       (kind 2: Kuhn's split, conforming across cells) */
    size_t cellsn = (size_t)(ni - 1) * (nj - 1) * (nk - 1), at = 0;
    int per = kind == 3 ? 8 : 24;
    d->cells = (int64_t *)malloc(cellsn * (size_t)per * sizeof(int64_t));
    if (kind == 3) d->types = (unsigned char *)malloc(cellsn);
    for (int k = 0; k + 1 < nk; k++)
        for (int j = 0; j + 1 < nj; j++)
            for (int i = 0; i + 1 < ni; i++) {
                if (kind == 3) {
                    static const int hx[8][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 },
                                                  { 0, 0, 1 }, { 1, 0, 1 }, { 1, 1, 1 }, { 0, 1, 1 } };
                    d->types[at / 8] = DVR_CELL_HEXAHEDRON;
                    for (int c = 0; c < 8; c++)
                        d->cells[at++] = lat(i + hx[c][0], j + hx[c][1], k + hx[c][2], ni, nj);
                    continue;
                }
                static const int perm[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 },
                                                { 1, 2, 0 }, { 2, 0, 1 }, { 2, 1, 0 } };
                for (int p = 0; p < 6; p++) {
                    int q[3] = { i, j, k };
                    d->cells[at++] = lat(q[0], q[1], q[2], ni, nj);
                    for (int s = 0; s < 3; s++) {
                        q[perm[p][s]]++;
                        d->cells[at++] = lat(q[0], q[1], q[2], ni, nj);
                    }
                }
            }
    g->kind = DVR_GRID_UNSTRUCTURED;
    g->point_count = (size_t)ni * nj * nk;
    g->cell_count = kind == 3 ? cellsn : 6 * cellsn;
    g->cells = d->cells; g->cell_types = d->types; g->index_type = DVR_INDEX_INT64;
}

static void random_scene(rng *r, scene_data *sd)
{
    memset(sd, 0, sizeof *sd);
    sd->count = rng_int(r, 1, 3);
    for (int i = 0; i < sd->count; i++) {
        double o[3] = { 0.6 * i, 0.3 * i * rng_unit(r), 0.2 * i };
        int kind = rng_int(r, 0, i ? 4 : 3);       /* the first grid a volume */
        random_grid(r, &sd->grids[i], kind, o);
        sd->g[i] = sd->grids[i].g;
    }
}

static void scene_data_free(scene_data *sd)
{
    for (int i = 0; i < sd->count; i++) grid_data_free(&sd->grids[i]);
}

static dvr_tf_point soak_tf[3] = { { -1, 0.1, 0.2, 1, 0.3 }, { 0.8, 1, 0.9, 0.2, 2 }, { 3, 1, 0.2, 0.1, 4 } };

static void random_desc(rng *r, const dvr_scene *s, dvr_render_desc *rd, int *w, int *h)
{
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    memset(rd, 0, sizeof *rd);
    for (int a = 0; a < 3; a++) rd->view.rotate[a] = 360 * rng_unit(r) - 180;
    rd->view.scale = 0.7 + 0.6 * rng_unit(r);
    rd->view.projection = rng_int(r, 0, 3) == 0 ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
    rd->tf.points = soak_tf;
    rd->tf.point_count = 3;
    rd->segment_rule = (dvr_segment_rule)rng_int(r, 0, 3);
    rd->thread_count = rng_int(r, 1, 2);
    int p = rng_int(r, 0, 5);
    rd->preview = p == 0 ? DVR_PREVIEW_MIXED : p == 1 ? DVR_PREVIEW_MODELS : DVR_PREVIEW_OFF;
    rd->preview_error = 0.05 + 0.5 * rng_unit(r);
    rd->preview_box_pixels = rng_int(r, 0, 1) ? 0 : rng_int(r, 4, 16);
    if (rng_int(r, 0, 3) == 0) {                   /* a box around the centre: it meets the scene */
        rd->view.has_restrict_box = 1;
        for (int a = 0; a < 3; a++) {
            double c = 0.5 * (in.bounds[a] + in.bounds[3 + a]), half = 0.5 * (in.bounds[3 + a] - in.bounds[a]);
            double f = 0.3 + 0.6 * rng_unit(r);
            rd->view.restrict_box[a] = c - f * half - 1e-3;
            rd->view.restrict_box[3 + a] = c + f * half + 1e-3;
        }
    }
    *w = rng_int(r, 6, MAX_SIDE);
    *h = rng_int(r, 6, MAX_SIDE);
}

/* ---- the threads --------------------------------------------------------------------- */
typedef struct cancel_at { double at; } cancel_at;

static int cancel_cb(double done, void *user) { return done >= ((cancel_at *)user)->at; }

#define SHARED_DESCS 6
static struct {
    pthread_mutex_t lock;
    dvr_scene *scene;
    dvr_render_desc rd[SHARED_DESCS];
    int w[SHARED_DESCS], h[SHARED_DESCS];
    float *ref[SHARED_DESCS];
    ac_counter alloc;
    long renders_done, renders_target, warm_at;
    long rss_warm, rss_last;
} G;

typedef struct worker {
    int index;
    long renders;                 /* to do */
    long done, cancelled, shared, scenes, differ, leaks, errors;
    ac_counter alloc;
    char first_error[600];
} worker;

static void note_error(worker *w, const char *what, const dvr_error *e)
{
    if (!w->errors++) snprintf(w->first_error, sizeof w->first_error, "%s: %s", what, e->message);
}

static void count_render(void)
{
    pthread_mutex_lock(&G.lock);
    ++G.renders_done;
    if (G.renders_done == G.warm_at) G.rss_warm = rss_kb();
    if (G.renders_done == G.renders_target) G.rss_last = rss_kb();     /* the threads all still alive */
    pthread_mutex_unlock(&G.lock);
}

static void shared_render(worker *w, rng *r, float *img)
{
    int k = rng_int(r, 0, SHARED_DESCS - 1);
    dvr_image im = { G.w[k], G.h[k], img };
    dvr_error e;
    if (dvr_render(G.scene, &G.rd[k], &im, NULL, &e) != DVR_OK) { note_error(w, "shared render", &e); return; }
    w->shared++;
    w->done++;
    count_render();
    size_t bytes = (size_t)G.w[k] * G.h[k] * 4 * sizeof(float);
    pthread_mutex_lock(&G.lock);
    if (!G.ref[k]) {
        G.ref[k] = (float *)malloc(bytes);
        memcpy(G.ref[k], img, bytes);
    } else if (memcmp(G.ref[k], img, bytes) != 0) w->differ++;
    pthread_mutex_unlock(&G.lock);
}

static void *worker_main(void *arg)
{
    worker *w = (worker *)arg;
    rng r = { 0x9e3779b97f4a7c15ULL * (uint64_t)(w->index + 1) };
    static float buffers[THREADS][2][MAX_SIDE * MAX_SIDE * 4];
    float *ref = buffers[w->index][0], *img = buffers[w->index][1];
    while (w->done < w->renders) {
        scene_data sd;
        dvr_scene_desc d;
        dvr_scene *s = NULL;
        dvr_error e;
        random_scene(&r, &sd);
        memset(&d, 0, sizeof d);
        d.grids = sd.g;
        d.grid_count = (size_t)sd.count;
        d.allocator = ac_allocator(&w->alloc);
        d.kdtree_leaf_size = rng_int(&r, 0, 1) ? 0 : rng_int(&r, 2, 16);
        d.hierarchy = rng_int(&r, 0, 3) == 0 ? DVR_HIERARCHY_AT_CREATE : DVR_HIERARCHY_ON_DEMAND;
        if (dvr_scene_create(&d, &s, &e) != DVR_OK) {
            note_error(w, "scene", &e);
            scene_data_free(&sd);
            continue;
        }
        w->scenes++;
        int descs = rng_int(&r, 1, 3);
        for (int k = 0; k < descs && w->done < w->renders; k++) {
            dvr_render_desc rd;
            int W, H;
            random_desc(&r, s, &rd, &W, &H);
            dvr_image im = { W, H, ref };
            size_t bytes = (size_t)W * H * 4 * sizeof(float);
            if (dvr_render(s, &rd, &im, NULL, &e) != DVR_OK) { note_error(w, "render", &e); continue; }
            w->done++;
            count_render();
            int repeats = rng_int(&r, 1, 3);
            for (int t = 0; t < repeats && w->done < w->renders; t++) {
                cancel_at c = { rng_int(&r, 0, 7) ? rng_unit(&r) : 0 };    /* 0: at the first call */
                dvr_render_desc cd = rd;
                long live = w->alloc.live;
                int cancel = rng_int(&r, 0, 1);
                dvr_image im2 = { W, H, img };
                dvr_result res;
                if (cancel) {
                    cd.progress = cancel_cb;
                    cd.progress_user = &c;
                }
                res = dvr_render(s, &cd, &im2, NULL, &e);
                w->done++;
                count_render();
                if (res == DVR_ERROR_CANCELLED) {
                    w->cancelled++;
                    if (!cancel) note_error(w, "cancelled without asking", &e);
                } else if (res != DVR_OK) note_error(w, "repeat", &e);
                else if (memcmp(img, ref, bytes) != 0) w->differ++;
                if (w->alloc.live != live) w->leaks++;
            }
            if (rng_int(&r, 0, 5) == 0 && w->done < w->renders) shared_render(w, &r, img);
        }
        dvr_scene_destroy(s);
        scene_data_free(&sd);
    }
    return NULL;
}

int main(int argc, char **argv)
{
    long renders = argc > 1 ? atol(argv[1]) : 10000;
    worker w[THREADS];
    pthread_t th[THREADS];
    rng r = { 12345 };
    scene_data shared;
    dvr_scene_desc d;
    dvr_error e;
    long done = 0, cancelled = 0, shared_n = 0, scenes = 0, differ = 0, leaks = 0, errors = 0, rss_end;
    if (renders < THREADS) renders = THREADS;
    pthread_mutex_init(&G.lock, NULL);
    ac_init(&G.alloc);
    G.warm_at = renders < 2000 ? renders / 2 : renders / 10;     /* short runs: half of them to warm up */
    G.renders_target = renders;
    /* the shared scene: two grids, its hierarchy left to the first render that needs it */
    memset(&shared, 0, sizeof shared);
    {
        double o0[3] = { 0, 0, 0 }, o1[3] = { 0.5, 0.2, 0.1 };
        random_grid(&r, &shared.grids[0], 0, o0);
        random_grid(&r, &shared.grids[1], 2, o1);
        shared.count = 2;
        shared.g[0] = shared.grids[0].g;
        shared.g[1] = shared.grids[1].g;
    }
    memset(&d, 0, sizeof d);
    d.grids = shared.g;
    d.grid_count = 2;
    d.allocator = ac_allocator(&G.alloc);
    d.kdtree_leaf_size = 4;
    if (dvr_scene_create(&d, &G.scene, &e) != DVR_OK) {
        CHECK_MSG(0, "the shared scene: %s", e.message);
        return test_summary();
    }
    for (int k = 0; k < SHARED_DESCS; k++) {
        random_desc(&r, G.scene, &G.rd[k], &G.w[k], &G.h[k]);
        if (k < 2) {                               /* previews: the models too, on demand */
            G.rd[k].preview = DVR_PREVIEW_MIXED;
            G.rd[k].preview_error = 0.2;
        }
    }
    for (int t = 0; t < THREADS; t++) {
        memset(&w[t], 0, sizeof w[t]);
        w[t].index = t;
        w[t].renders = renders / THREADS + (t < renders % THREADS);
        ac_init(&w[t].alloc);
        pthread_create(&th[t], NULL, worker_main, &w[t]);
    }
    for (int t = 0; t < THREADS; t++) {
        pthread_join(th[t], NULL);
        done += w[t].done; cancelled += w[t].cancelled; shared_n += w[t].shared; scenes += w[t].scenes;
        differ += w[t].differ; leaks += w[t].leaks; errors += w[t].errors;
        if (w[t].errors) fprintf(stderr, "thread %d: %ld errors, the first: %s\n", t, w[t].errors, w[t].first_error);
        CHECK_MSG(w[t].alloc.live == 0, "thread %d: %ld blocks live at the end", t, w[t].alloc.live);
        ac_destroy(&w[t].alloc);
    }
    rss_end = rss_kb();
    dvr_scene_destroy(G.scene);
    CHECK_MSG(G.alloc.live == 0, "the shared scene: %ld blocks live after destroy", G.alloc.live);
    scene_data_free(&shared);
    for (int k = 0; k < SHARED_DESCS; k++) free(G.ref[k]);
    printf("soak: %ld renders (%ld cancelled, %ld of the shared scene) of %ld scenes on %d threads\n", done,
           cancelled, shared_n, scenes, THREADS);
    printf("soak: resident memory after warm-up (%ld renders) %ld KiB, at the last render %ld KiB, after the "
           "threads end %ld KiB%s\n", G.warm_at, G.rss_warm, G.rss_last, rss_end,
           SOAK_ASAN ? " (ASan: not checked)" : "");
    CHECK_MSG(done == renders, "%ld of %ld renders done", done, renders);
    CHECK_MSG(errors == 0, "%ld renders or scenes failed", errors);
    CHECK_MSG(differ == 0, "%ld repeated renders differ from the first", differ);
    CHECK_MSG(leaks == 0, "%ld repeated or cancelled renders left blocks behind", leaks);
    CHECK_MSG(cancelled > renders / 20, "only %ld renders cancelled", cancelled);
    CHECK_MSG(shared_n > 0, "no render of the shared scene");
    if (!SOAK_ASAN)
        CHECK_MSG(G.rss_warm > 0 && G.rss_last > 0 && G.rss_last <= G.rss_warm + RSS_SLACK_KB,
                  "resident memory grew from %ld KiB to %ld KiB (slack %d KiB)", G.rss_warm, G.rss_last,
                  RSS_SLACK_KB);
    ac_destroy(&G.alloc);
    pthread_mutex_destroy(&G.lock);
    return test_summary();
}
