/* Threads: the image is bit for bit the same for every thread count; a
   scene is rendered by several threads at once (run under ThreadSanitizer
   by `make test`); the progress callback runs on the calling thread and
   can cancel. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "test.h"

/* The checks of the blunt-fin part, which needs ../shared/data. */
#define N_BLUNTFIN_CHECKS 80
#include <pthread.h>
#include <string.h>

typedef struct { double *x, *y, *z, *s; int n; dvr_grid g; } cube;

static void make_cube(cube *c, int n)
{
    int i, j, k;
    size_t N = (size_t)n * n * n;
    c->n = n;
    c->x = (double *)malloc(N * sizeof(double)); c->y = (double *)malloc(N * sizeof(double));
    c->z = (double *)malloc(N * sizeof(double)); c->s = (double *)malloc(N * sizeof(double));
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t v = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                double u = (double)i / (n - 1), w = (double)j / (n - 1), t = (double)k / (n - 1);
                c->x[v] = u + 0.1 * sin(3 * w) * t;
                c->y[v] = w + 0.05 * cos(4 * u);
                c->z[v] = t;
                c->s[v] = sin(5 * u) * cos(3 * w) + t * t;
            }
    memset(&c->g, 0, sizeof c->g);
    c->g.kind = DVR_GRID_CURVILINEAR; c->g.type = DVR_TYPE_FLOAT64;
    c->g.ni = c->g.nj = c->g.nk = n;
    c->g.x = c->x; c->g.y = c->y; c->g.z = c->z; c->g.scalar = c->s;
}

static void cube_free(cube *c) { free(c->x); free(c->y); free(c->z); free(c->s); }

static const dvr_tf_point tf[3] = { { -1, 0.1, 0.2, 1.0, 0.5 }, { 0.5, 0.2, 1.0, 0.3, 2.0 }, { 2, 1.0, 0.3, 0.1, 6.0 } };

static dvr_result render(const dvr_scene *s, const dvr_view *v, int threads, int W, int H, float *img,
                         dvr_render_stats *st)
{
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    dvr_result r;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = 3;
    rd.thread_count = threads;
    im.width = W; im.height = H; im.rgba = img;
    r = dvr_render(s, &rd, &im, st, &err);
    if (r != DVR_OK) fprintf(stderr, "render: %s\n", err.message);
    return r;
}

static void test_thread_counts(const dvr_scene *s, const char *name)
{
    static const double rot[3][3] = { { 0, 0, 0 }, { 30, -40, 10 }, { -90, -10, 0 } };
    int r, t, box;
    for (box = 0; box < 2; box++)
        for (r = 0; r < 3; r++) {
            dvr_view v;
            float *ref = (float *)calloc(80 * 64 * 4, sizeof(float)), *img = (float *)calloc(80 * 64 * 4, sizeof(float));
            dvr_render_stats s1, sn;
            memset(&v, 0, sizeof v);
            memcpy(v.rotate, rot[r], sizeof v.rotate);
            v.scale = 1.3;
            if (box) {
                dvr_scene_info in;
                int a;
                dvr_scene_get_info(s, &in);
                v.has_restrict_box = 1;
                for (a = 0; a < 3; a++) {
                    v.restrict_box[a] = in.bounds[a] + 0.2 * (in.bounds[a + 3] - in.bounds[a]);
                    v.restrict_box[a + 3] = in.bounds[a] + 0.85 * (in.bounds[a + 3] - in.bounds[a]);
                }
            }
            CHECK(render(s, &v, 1, 80, 64, ref, &s1) == DVR_OK);
            for (t = 2; t <= 5; t++) {
                CHECK(render(s, &v, t, 80, 64, img, &sn) == DVR_OK);
                CHECK_MSG(memcmp(ref, img, 80 * 64 * 4 * sizeof(float)) == 0,
                          "%s, view %d%s: %d threads give another image", name, r, box ? " (box)" : "", t);
                CHECK(sn.fragments == s1.fragments && sn.segments == s1.segments
                      && sn.polygons_in_ybuckets == s1.polygons_in_ybuckets);
            }
            free(ref);
            free(img);
        }
}

/* several application threads render one scene at once */
typedef struct {
    const dvr_scene *s;
    dvr_view v;
    int threads;
    float *img;
    dvr_result r;
} job;

static void *job_main(void *arg)
{
    job *j = (job *)arg;
    j->r = render(j->s, &j->v, j->threads, 64, 64, j->img, NULL);
    return NULL;
}

static void test_concurrent(const dvr_scene *s)
{
    enum { N = 4 };
    job jobs[N];
    pthread_t th[N];
    float *want[N];
    int i;
    for (i = 0; i < N; i++) {
        memset(&jobs[i], 0, sizeof jobs[i]);
        jobs[i].s = s;
        jobs[i].v.rotate[0] = 20.0 * i;
        jobs[i].v.rotate[1] = -15.0 * i;
        jobs[i].v.projection = i % 2 ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
        jobs[i].threads = 1 + i % 3;
        jobs[i].img = (float *)calloc(64 * 64 * 4, sizeof(float));
        want[i] = (float *)calloc(64 * 64 * 4, sizeof(float));
        CHECK(render(s, &jobs[i].v, 1, 64, 64, want[i], NULL) == DVR_OK);
    }
    for (i = 0; i < N; i++) CHECK(pthread_create(&th[i], NULL, job_main, &jobs[i]) == 0);
    for (i = 0; i < N; i++) pthread_join(th[i], NULL);
    for (i = 0; i < N; i++) {
        CHECK(jobs[i].r == DVR_OK);
        CHECK_MSG(memcmp(jobs[i].img, want[i], 64 * 64 * 4 * sizeof(float)) == 0,
                  "concurrent render %d differs from the same render alone", i);
        free(jobs[i].img);
        free(want[i]);
    }
}

/* A scene built on demand, rendered by several threads at once, each render needing the tree (a zoom,
   a restrict box) or the models too (a preview): the tree and the models are built once, under the
   scene's lock, and every image is the one the same render gives on a scene built at creation. */
typedef struct {
    const dvr_scene *s;
    dvr_render_desc rd;
    float *img;
    dvr_result r;
} demand_job;

static void *demand_main(void *arg)
{
    demand_job *j = (demand_job *)arg;
    dvr_image im = { 64, 64, j->img };
    dvr_error err;
    j->r = dvr_render(j->s, &j->rd, &im, NULL, &err);
    if (j->r != DVR_OK) fprintf(stderr, "render: %s\n", err.message);
    return NULL;
}

static void test_on_demand_concurrent(const dvr_grid *g)
{
    enum { N = 6 };
    dvr_scene *eager = NULL, *lazy = NULL;
    dvr_scene_desc d;
    dvr_error err;
    dvr_scene_info ie, il;
    demand_job jobs[N];
    pthread_t th[N];
    float *want[N];
    int i;
    memset(&d, 0, sizeof d);
    d.grids = g;
    d.grid_count = 1;
    d.kdtree_leaf_size = 16;
    d.hierarchy = DVR_HIERARCHY_AT_CREATE;
    CHECK(dvr_scene_create(&d, &eager, &err) == DVR_OK);
    d.hierarchy = DVR_HIERARCHY_ON_DEMAND;
    CHECK(dvr_scene_create(&d, &lazy, &err) == DVR_OK);
    if (!eager || !lazy) return;
    dvr_scene_get_info(eager, &ie);
    dvr_scene_get_info(lazy, &il);
    CHECK_MSG(ie.kdtree_nodes > 10 && il.kdtree_nodes == 0 && il.models_bytes == 0,
              "at creation: %llu nodes built eagerly, %llu on demand (expected none yet)",
              (unsigned long long)ie.kdtree_nodes, (unsigned long long)il.kdtree_nodes);
    for (i = 0; i < N; i++) {
        dvr_render_desc *rd = &jobs[i].rd;
        memset(&jobs[i], 0, sizeof jobs[i]);
        jobs[i].s = lazy;
        rd->tf.points = tf;
        rd->tf.point_count = 3;
        rd->view.rotate[0] = 15.0 * i;
        rd->view.rotate[1] = -20.0;
        rd->thread_count = 1 + i % 2;
        if (i % 3 == 0) rd->view.scale = 3;                       /* zoomed in: culls */
        if (i % 3 == 1) {                                          /* a restrict box */
            rd->view.has_restrict_box = 1;
            for (int a = 0; a < 3; a++) {
                rd->view.restrict_box[a] = ie.bounds[a] + 0.25 * (ie.bounds[a + 3] - ie.bounds[a]);
                rd->view.restrict_box[a + 3] = ie.bounds[a] + 0.8 * (ie.bounds[a + 3] - ie.bounds[a]);
            }
        }
        if (i % 3 == 2) {                                          /* a preview: the models too */
            rd->preview = DVR_PREVIEW_MIXED;
            rd->preview_error = 0.05;
        }
        jobs[i].img = (float *)calloc(64 * 64 * 4, sizeof(float));
        want[i] = (float *)calloc(64 * 64 * 4, sizeof(float));
        dvr_image im = { 64, 64, want[i] };
        CHECK(dvr_render(eager, rd, &im, NULL, &err) == DVR_OK);
    }
    for (i = 0; i < N; i++) CHECK(pthread_create(&th[i], NULL, demand_main, &jobs[i]) == 0);
    for (i = 0; i < N; i++) pthread_join(th[i], NULL);
    for (i = 0; i < N; i++) {
        CHECK(jobs[i].r == DVR_OK);
        CHECK_MSG(memcmp(jobs[i].img, want[i], 64 * 64 * 4 * sizeof(float)) == 0,
                  "on demand, concurrent render %d differs from the same render of a scene built at creation", i);
        free(jobs[i].img);
        free(want[i]);
    }
    dvr_scene_get_info(lazy, &il);
    CHECK_MSG(il.kdtree_nodes == ie.kdtree_nodes && il.kdtree_polygons == ie.kdtree_polygons
              && il.models_bytes == ie.models_bytes && il.bytes == ie.bytes,
              "built on demand: %llu nodes, %zu model bytes, %zu bytes; at creation %llu, %zu, %zu",
              (unsigned long long)il.kdtree_nodes, il.models_bytes, il.bytes, (unsigned long long)ie.kdtree_nodes,
              ie.models_bytes, ie.bytes);
    dvr_scene_destroy(eager);
    dvr_scene_destroy(lazy);
}

/* progress: on the calling thread, non-decreasing, ends at 1; cancel */
typedef struct { pthread_t caller; int calls, wrong_thread, decreasing; double last; int cancel_at; } progress_log;

static int on_progress(double done, void *user)
{
    progress_log *p = (progress_log *)user;
    if (!pthread_equal(pthread_self(), p->caller)) p->wrong_thread++;
    if (done < p->last) p->decreasing++;
    p->last = done;
    p->calls++;
    return p->cancel_at && p->calls >= p->cancel_at;
}

static void test_progress(const dvr_scene *s)
{
    int threads;
    for (threads = 1; threads <= 3; threads += 2) {
        progress_log log;
        dvr_render_desc rd;
        dvr_image im;
        dvr_error err;
        float *img = (float *)calloc(50 * 50 * 4, sizeof(float));
        memset(&log, 0, sizeof log);
        log.caller = pthread_self();
        memset(&rd, 0, sizeof rd);
        rd.tf.points = tf;
        rd.tf.point_count = 3;
        rd.thread_count = threads;
        rd.progress = on_progress;
        rd.progress_user = &log;
        im.width = im.height = 50; im.rgba = img;
        CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
        CHECK(log.calls > 1 && log.wrong_thread == 0 && log.decreasing == 0);
        CHECK_NEAR(log.last, 1.0, 0);
        memset(&log, 0, sizeof log);
        log.caller = pthread_self();
        /* the first call comes before the scanlines, on the calling thread,
           whatever the thread count; with one thread every row calls too */
        log.cancel_at = threads == 1 ? 5 : 1;
        CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_CANCELLED && strstr(err.message, "cancel"));
        CHECK(log.calls == log.cancel_at);
        free(img);
    }
}

/* A scene's creation on several threads: the same info (bounds, scalar range, hole and invalid
   cells, polygons) and the same images as on one, for a grid of 70^3 points (shares of 65536
   points or more) with IBLANK holes, a NaN scalar and an infinite point, against counts made here. */
static void test_creation_threads(void)
{
    cube c;
    make_cube(&c, 70);
    size_t n = (size_t)70 * 70 * 70, holes = 0, expect_invalid = 0;
    int *ib = (int *)malloc(n * sizeof(int));
    for (size_t v = 0; v < n; v++) ib[v] = (v * 2654435761u) % 97 != 0;
    c.s[12345] = NAN;
    c.x[200000] = HUGE_VAL;
    c.g.iblank = ib;
    for (size_t k = 0; k + 1 < 70; k++)      /* the cells, counted by their corners */
        for (size_t j = 0; j + 1 < 70; j++)
            for (size_t i = 0; i + 1 < 70; i++) {
                int hole = 0, bad = 0;
                for (int q = 0; q < 8; q++) {
                    size_t v = (i + (q & 1)) + 70 * ((j + (q >> 1 & 1)) + 70 * (k + (q >> 2)));
                    if (!ib[v]) hole = 1;
                    else if (v == 12345 || v == 200000) bad = 1;
                }
                holes += hole;
                expect_invalid += !hole && bad;
            }
    dvr_scene_info in[2];
    float *img[2] = { (float *)malloc(64 * 48 * 4 * sizeof(float)), (float *)malloc(64 * 48 * 4 * sizeof(float)) };
    for (int k = 0; k < 2; k++) {
        dvr_scene_desc d;
        dvr_scene *s = NULL;
        dvr_error err;
        memset(&d, 0, sizeof d);
        d.grids = &c.g;
        d.grid_count = 1;
        d.thread_count = k ? 3 : 1;
        CHECK_MSG(dvr_scene_create(&d, &s, &err) == DVR_OK, "%s", err.message);
        dvr_scene_get_info(s, &in[k]);
        dvr_view v;
        memset(&v, 0, sizeof v);
        v.rotate[0] = 20;
        v.rotate[1] = 30;
        CHECK(s && render(s, &v, 2, 64, 48, img[k], NULL) == DVR_OK);
        dvr_scene_destroy(s);
    }
    CHECK_MSG(in[0].hole_cell_count == holes && in[0].invalid_cell_count == expect_invalid,
              "one thread: %zu holes, %zu invalid cells; counted %zu, %zu", (size_t)in[0].hole_cell_count,
              (size_t)in[0].invalid_cell_count, holes, expect_invalid);
    CHECK_MSG(memcmp(in[0].bounds, in[1].bounds, sizeof in[0].bounds) == 0
              && memcmp(in[0].scalar_range, in[1].scalar_range, sizeof in[0].scalar_range) == 0
              && in[0].hole_cell_count == in[1].hole_cell_count && in[0].invalid_cell_count == in[1].invalid_cell_count
              && in[0].polygon_count == in[1].polygon_count && in[0].vertex_count == in[1].vertex_count,
              "the scene made on 3 threads differs from one made on 1");
    CHECK_MSG(memcmp(img[0], img[1], 64 * 48 * 4 * sizeof(float)) == 0, "images of scenes made on 1 and 3 threads differ");
    free(img[0]);
    free(img[1]);
    free(ib);
    cube_free(&c);
}

int main(void)
{
    cube c;
    test_creation_threads();
    dvr_scene *s;
    dvr_scene_desc d;
    dvr_error err;
    make_cube(&c, 14);
    memset(&d, 0, sizeof d);
    d.grids = &c.g;
    d.grid_count = 1;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK);
    test_thread_counts(s, "warped cube");
    test_concurrent(s);
    test_on_demand_concurrent(&c.g);
    test_progress(s);
    dvr_scene_destroy(s);
    cube_free(&c);
    {   /* real data if present */
        char px[512], pq[512];
        dvr_plot3d *xyz = NULL, *q = NULL;
        snprintf(px, sizeof px, "%s/bluntfin/bluntfinxyz.bin", test_data_dir());
        snprintf(pq, sizeof pq, "%s/bluntfin/bluntfinq.bin", test_data_dir());
        if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK
            && dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK) {
            int t0 = test_checks();
            dvr_grid g;
            float *rho = (float *)malloc(xyz->blocks[0].point_count * sizeof(float));
            if (dvr_plot3d_derive(q, 0, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT32, rho, &err) != DVR_OK
                || dvr_plot3d_grid(xyz, 0, rho, DVR_TYPE_FLOAT32, &g, &err) != DVR_OK)
                fprintf(stderr, "the blunt fin as a float32 grid: %s\n", err.message);   /* then no scene */
            d.grids = &g;
            CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK);
            test_thread_counts(s, "blunt fin");
            dvr_scene_destroy(s);
            free(rho);
            CHECKS_RAN(t0, N_BLUNTFIN_CHECKS, "the blunt-fin thread-count test");
        } else SKIP(N_BLUNTFIN_CHECKS, "../shared/data is absent: thread-count test on the blunt fin skipped");
        dvr_plot3d_free(xyz);
        dvr_plot3d_free(q);
    }
    return test_summary();
}
