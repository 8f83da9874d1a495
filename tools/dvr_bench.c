/* dvr_bench - the benchmark behind `make bench`.

   The tables of the paper's §7 on whatever machine it runs on, medians of
   several runs, 500 x 500 pixels, rotation (-90, -10, 0):
   - Figure 5: the shuttle-sized overset set (9 grids, about 941,000
     points, made by tools/make_overset.h since the paper's shuttle is not
     public) at scales 1.00, 2.07, 3.00, 5.16: polygons in y-buckets
     (millions) and seconds for 1 .. N threads (N = online CPUs), with the
     ideal line and the speed-ups of the scanline stage and of the whole.
   - Figure 6: each data set at scales 1 and 5, one thread and all, with
     seconds per stage (transform, y-buckets, scanlines), fragments
     (polygon-pixel pairs) per second per thread, and memory as in paper
     §7.1 (grid, transformed vertices, frame buffer, y-buckets, the
     view-dependent scanline buffers, peak).
   Writes tools/bench/results.md and tools/bench/results.csv and replaces
   the table between the README's bench markers. Data sets missing from
   ../shared/data are skipped with a note.

   usage: dvr_bench [--runs N] [--data DIR] [--out DIR] [--quick] */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "demo_scene.h"
#include "make_overset.h"
#include "dvr_io.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    const char *name;
    dvr_plot3d *xyz, *q;
    float *scalar[16];
    int16_t *raw;               /* headsq */
    float *raw_scalar, *axes[3];
    dvr_grid grids[16];
    dvr_io_mesh mesh;
    int has_mesh;
    size_t grid_count;
    size_t grid_bytes;          /* the caller's arrays */
    int ok;
} dataset;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Every block of a Plot3D pair as grids, with a derived scalar. */
static void load_plot3d(dataset *d, const char *xyz, const char *q, dvr_plot3d_function fn)
{
    dvr_error err;
    int b;
    d->ok = 0;
    if (dvr_plot3d_read(xyz, DVR_PLOT3D_XYZ, NULL, &d->xyz, &err) != DVR_OK
        || dvr_plot3d_read(q, DVR_PLOT3D_Q, NULL, &d->q, &err) != DVR_OK) {
        fprintf(stderr, "dvr_bench: skipping %s: %s\n", d->name, err.message);
        return;
    }
    if (d->xyz->block_count > 16) return;
    for (b = 0; b < d->xyz->block_count; b++) {
        const dvr_plot3d_block *k = &d->xyz->blocks[b];
        dvr_grid *g = &d->grids[b];
        size_t real = k->type == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float);
        d->scalar[b] = (float *)malloc(k->point_count * real);
        if (!d->scalar[b] || dvr_plot3d_derive(d->q, b, fn, 0, k->type, d->scalar[b], &err) != DVR_OK
            || dvr_plot3d_grid(d->xyz, b, d->scalar[b], k->type, g, &err) != DVR_OK) {
            fprintf(stderr, "dvr_bench: skipping %s: block %d unusable\n", d->name, b);
            return;
        }
        d->grid_bytes += k->point_count * (4 * real + (k->iblank ? sizeof(int) : 0));
    }
    d->grid_count = (size_t)d->xyz->block_count;
    d->ok = 1;
}

/* The CT head: 93 raw little-endian int16 slices of 64 x 64, spacing
   3.2, 3.2, 1.5 (data/README.md), as a rectilinear grid. */
static void load_headsq(dataset *d, const char *dir)
{
    int k, i;
    size_t n = 64 * 64 * 93;
    d->raw_scalar = (float *)malloc(n * sizeof(float));
    for (i = 0; i < 3; i++) d->axes[i] = (float *)malloc(93 * sizeof(float));
    d->ok = 0;
    if (!d->raw_scalar) return;
    for (k = 0; k < 93; k++) {
        char p[1024];
        unsigned char buf[8192];
        FILE *f;
        snprintf(p, sizeof p, "%s/headsq/quarter.%d", dir, k + 1);
        f = fopen(p, "rb");
        if (!f || fread(buf, 1, sizeof buf, f) != sizeof buf) {
            if (f) fclose(f);
            fprintf(stderr, "dvr_bench: skipping %s: cannot read %s\n", d->name, p);
            return;
        }
        fclose(f);
        for (i = 0; i < 64 * 64; i++)
            d->raw_scalar[(size_t)k * 4096 + (size_t)i] = (float)(int16_t)(buf[2 * i] | buf[2 * i + 1] << 8);
    }
    for (i = 0; i < 93; i++) {
        d->axes[0][i] = 3.2f * (float)i;
        d->axes[1][i] = 3.2f * (float)i;
        d->axes[2][i] = 1.5f * (float)i;
    }
    memset(&d->grids[0], 0, sizeof d->grids[0]);
    d->grids[0].kind = DVR_GRID_RECTILINEAR;
    d->grids[0].type = DVR_TYPE_FLOAT32;
    d->grids[0].ni = 64; d->grids[0].nj = 64; d->grids[0].nk = 93;
    d->grids[0].x = d->axes[0]; d->grids[0].y = d->axes[1]; d->grids[0].z = d->axes[2];
    d->grids[0].scalar = d->raw_scalar;
    d->grid_count = 1;
    d->grid_bytes = n * sizeof(float) + (64 + 64 + 93) * sizeof(float);
    d->ok = 1;
}

/* For the shuttle-sized set: density deviations from the free stream
   (1.0, clear), so every grid is crossed, as in the paper's images. */
static const dvr_tf_point shuttle_tf[5] = { { 0.70, 0.1, 0.2, 1.0, 40 }, { 0.97, 0.0, 0.7, 1.0, 4 },
                                            { 1.00, 0.5, 0.5, 0.5, 0 }, { 1.03, 1.0, 0.8, 0.1, 4 },
                                            { 1.34, 1.0, 0.1, 0.0, 40 } };

/* A mesh file through tools/dvr_io.h. */
static void load_mesh(dataset *d, const char *path, int ugrid)
{
    dvr_error err;
    dvr_result r = ugrid ? dvr_io_ugrid_read(path, DVR_IO_UGRID_DISTANCE, &d->mesh, &err)
                         : dvr_io_vtk_read(path, NULL, &d->mesh, &err);
    d->ok = 0;
    if (r != DVR_OK) {
        fprintf(stderr, "dvr_bench: skipping %s: %s\n", d->name, err.message);
        return;
    }
    d->has_mesh = 1;
    d->grids[0] = d->mesh.grid;
    d->grid_count = 1;
    {
        const dvr_grid *g = &d->mesh.grid;
        size_t real = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, idx = g->index_type == DVR_INDEX_INT64 ? 8 : 4;
        if (g->kind == DVR_GRID_RECTILINEAR)
            d->grid_bytes = (size_t)g->ni * g->nj * g->nk * real + (size_t)(g->ni + g->nj + g->nk) * real;
        else if (g->kind == DVR_GRID_CURVILINEAR)
            d->grid_bytes = (size_t)g->ni * g->nj * g->nk * 4 * real;
        else
            d->grid_bytes = g->point_count * 4 * real + g->cell_count * (8 * idx + 1);
    }
    d->ok = 1;
}

typedef struct {
    double transform, ybuckets, scanlines, total;
    dvr_render_stats st;
} timing;

/* Median times of `runs` renders (after one warm-up). */
static int measure_culling(const dvr_scene *scene, const dvr_tf_point *tf, size_t ntf, double scale, int threads,
                           int runs, int no_culling, timing *out);

static int measure(const dvr_scene *scene, const dvr_tf_point *tf, size_t ntf, double scale, int threads,
                   int runs, timing *out)
{
    return measure_culling(scene, tf, ntf, scale, threads, runs, 0, out);
}

/* Median seconds of `runs` renders of rd (after a warm-up), the last
   image left in rgba. */
static int time_desc(const dvr_scene *scene, dvr_render_desc *rd, int runs, float *rgba, timing *out)
{
    double t[4][64];
    dvr_image im;
    dvr_error err;
    int r;
    im.width = 500; im.height = 500; im.rgba = rgba;
    if (dvr_render(scene, rd, &im, &out->st, &err) != DVR_OK) {
        fprintf(stderr, "dvr_bench: %s\n", err.message);
        return 0;
    }
    for (r = 0; r < runs && r < 64; r++) {
        dvr_render(scene, rd, &im, &out->st, &err);
        t[0][r] = out->st.seconds_transform;
        t[1][r] = out->st.seconds_ybuckets;
        t[2][r] = out->st.seconds_scanlines;
        t[3][r] = out->st.seconds_total;
    }
    out->transform = median(t[0], r);
    out->ybuckets = median(t[1], r);
    out->scanlines = median(t[2], r);
    out->total = median(t[3], r);
    return 1;
}

static int measure_culling(const dvr_scene *scene, const dvr_tf_point *tf, size_t ntf, double scale, int threads,
                           int runs, int no_culling, timing *out)
{
    dvr_render_desc rd;
    float *rgba = (float *)malloc(500 * 500 * 4 * sizeof(float));
    int ok;
    if (!rgba) return 0;
    memset(&rd, 0, sizeof rd);
    rd.view.rotate[0] = -90;
    rd.view.rotate[1] = -10;
    rd.view.scale = scale;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.thread_count = threads;
    rd.no_culling = no_culling;
    rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;    /* the paper's rule, as in its tables */
    ok = time_desc(scene, &rd, runs, rgba, out);
    free(rgba);
    return ok;
}

/* ---- in situ: updates against renders and scene creation ---- */
static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct { double render, create, scalars, points, models, scalars_models; } insitu_row;

/* On one scene (its grids' scalars alternate between their own arrays and copies scaled by 1.001,
   so each update has new values to take): medians of `runs` of a full 500 x 500 render (exact rule,
   ncpu threads), a scene creation, dvr_scene_update_scalars and dvr_scene_update_points over every
   grid, the models' build, and the scalar update of a scene that has its models. */
static int insitu_measure(const dvr_grid *grids, size_t n, int ncpu, int runs, insitu_row *out)
{
    dvr_grid g[16];
    float *alt[16] = { 0 };
    double t[6][16];
    dvr_scene_desc sd;
    dvr_scene *s = NULL, *m = NULL;
    dvr_error err;
    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
    float *rgba = (float *)malloc(500 * 500 * 4 * sizeof(float));
    int ok = rgba != NULL && n <= 16 && runs <= 16;
    memcpy(g, grids, n * sizeof *g);
    for (size_t i = 0; ok && i < n; i++) {
        size_t nv = (size_t)g[i].ni * g[i].nj * g[i].nk;
        ok = g[i].type == DVR_TYPE_FLOAT32 && (alt[i] = (float *)malloc(nv * sizeof(float))) != NULL;
        for (size_t v = 0; ok && v < nv; v++) alt[i][v] = 1.001f * ((const float *)g[i].scalar)[v];
    }
    memset(&sd, 0, sizeof sd);
    sd.grids = g;
    sd.grid_count = n;
    sd.thread_count = ncpu;
    ok = ok && dvr_scene_create(&sd, &s, &err) == DVR_OK && dvr_scene_create(&sd, &m, &err) == DVR_OK
         && dvr_scene_build_hierarchy(m, &err) == DVR_OK;
    if (ok) dvr_tf_default(s, tf);
    dvr_render_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.view.rotate[0] = -90;
    rd.view.rotate[1] = -10;
    rd.tf.points = tf;
    rd.tf.point_count = DVR_TF_DEFAULT_POINT_COUNT;
    rd.thread_count = ncpu;
    dvr_image im = { 500, 500, rgba };
    for (int r = 0; ok && r < runs; r++) {
        double t0 = now_s();
        ok = dvr_render(s, &rd, &im, NULL, &err) == DVR_OK;
        double t1 = now_s();
        dvr_scene *c = NULL;
        ok = ok && dvr_scene_create(&sd, &c, &err) == DVR_OK;
        double t2 = now_s();
        dvr_scene_destroy(c);
        double t3 = now_s();
        for (size_t i = 0; ok && i < n; i++)
            ok = dvr_scene_update_scalars(s, i, r % 2 ? grids[i].scalar : alt[i], &err) == DVR_OK;
        double t4 = now_s();
        for (size_t i = 0; ok && i < n; i++) ok = dvr_scene_update_points(s, i, NULL, NULL, NULL, &err) == DVR_OK;
        double t5 = now_s();
        for (size_t i = 0; ok && i < n; i++)
            ok = dvr_scene_update_scalars(m, i, r % 2 ? grids[i].scalar : alt[i], &err) == DVR_OK;
        double t6 = now_s();
        dvr_scene_info info;
        dvr_scene_get_info(m, &info);
        t[0][r] = t1 - t0, t[1][r] = t2 - t1, t[2][r] = t4 - t3, t[3][r] = t5 - t4;
        t[4][r] = info.seconds_models, t[5][r] = t6 - t5;
    }
    if (!ok) fprintf(stderr, "dvr_bench: in situ: %s\n", err.message);
    if (ok) {
        out->render = median(t[0], runs), out->create = median(t[1], runs), out->scalars = median(t[2], runs);
        out->points = median(t[3], runs), out->models = median(t[4], runs);
        out->scalars_models = median(t[5], runs);
    }
    dvr_scene_destroy(s);
    dvr_scene_destroy(m);
    for (size_t i = 0; i < n; i++) free(alt[i]);
    free(rgba);
    return ok;
}

/* Two overlapping warped blocks of 70 x 70 x 66 points (646,800 in all), float32. */
static int two_blocks(float **arrays, dvr_grid g[2])
{
    const int ni = 70, nj = 70, nk = 66;
    size_t nv = (size_t)ni * nj * nk;
    for (int b = 0; b < 2; b++) {
        float *a = (float *)malloc(4 * nv * sizeof(float));
        if (!a) return 0;
        arrays[b] = a;
        for (size_t v = 0; v < nv; v++) {
            double u = (double)(v % ni) / (ni - 1), w = (double)(v / ni % nj) / (nj - 1);
            double z = (double)(v / ((size_t)ni * nj)) / (nk - 1);
            a[v] = (float)(u + 0.6 * b + 0.05 * sin(6 * w));
            a[nv + v] = (float)(w + 0.04 * cos(5 * u));
            a[2 * nv + v] = (float)(z + 0.3 * b);
            a[3 * nv + v] = (float)(sin(7 * u) * cos(5 * w) + z);
        }
        memset(&g[b], 0, sizeof g[b]);
        g[b].kind = DVR_GRID_CURVILINEAR;
        g[b].ni = ni, g[b].nj = nj, g[b].nk = nk;
        g[b].x = a, g[b].y = a + nv, g[b].z = a + 2 * nv, g[b].scalar = a + 3 * nv;
    }
    return 1;
}

/* The in-situ example's frames: its median solver step, update and render (from its printout). */
static int insitu_frames(const char *exe, int move, double out[3])
{
    char cmd[1400], line[512];
    double v[3][64];
    int n = 0;
    snprintf(cmd, sizeof cmd, "%s %s--steps 200 --every 20 --frames build/bench_insitu_", exe, move ? "--move " : "");
    FILE *p = popen(cmd, "r");
    while (p && fgets(line, sizeof line, p) && n < 64)
        if (sscanf(strstr(line, "solver") ? strstr(line, "solver") : "", "solver %lf s per step, update %lf s, "
                   "render %lf", &v[0][n], &v[1][n], &v[2][n]) == 3) n++;
    if (!p || pclose(p) != 0 || n == 0) return 0;
    for (int k = 0; k < 3; k++) out[k] = median(v[k], n);
    return 1;
}

static void insitu_section(const dataset *shuttle, const char *exe, int ncpu, int runs, FILE *md, FILE *sum)
{
    insitu_row rows[2];
    int have[2] = { 0, 0 };
    float *arrays[2] = { 0, 0 };
    dvr_grid two[2];
    const char *names[2] = { "two blocks (646,800 points)", "shuttle-sized set (9 grids)" };
    if (two_blocks(arrays, two)) have[0] = insitu_measure(two, 2, ncpu, runs, &rows[0]);
    if (shuttle->ok) have[1] = insitu_measure(shuttle->grids, shuttle->grid_count, ncpu, runs, &rows[1]);
    free(arrays[0]);
    free(arrays[1]);
    const char *head = "| scene | render | scene creation | update_scalars (x render) | update_points (x render) "
                       "| models build | update_scalars with models (built again by the next preview) |\n|---|---:|---:|---:|---:|---:|---:|\n";
    fprintf(md, "## In situ: updates\n\nSeconds, medians of %d, %d threads; a 500 x 500 render (exact rule); "
                "the updates over every grid of the scene.\n\n%s", runs, ncpu, head);
    fprintf(sum, "In situ (%d threads, seconds; updates over every grid, against one 500 x 500 render):\n\n%s",
            ncpu, head);
    for (int k = 0; k < 2; k++) {
        if (!have[k]) continue;
        const insitu_row *r = &rows[k];
        for (int f = 0; f < 2; f++)
            fprintf(f ? sum : md, "| %s | %.4f | %.4f | %.4f (%.3f) | %.4f (%.3f) | %.4f | %.4f |\n", names[k],
                    r->render, r->create, r->scalars, r->scalars / r->render, r->points, r->points / r->render,
                    r->models, r->scalars_models);
    }
    double fr[2][3];
    int fok[2] = { insitu_frames(exe, 0, fr[0]), insitu_frames(exe, 1, fr[1]) };
    for (int f = 0; f < 2; f++) {
        FILE *o = f ? sum : md;
        fprintf(o, "\nThe in-situ example (examples/06_insitu.c, 400 x 400, 2 threads), per frame, seconds:\n\n"
                   "| frames | solver step | updates | render |\n|---|---:|---:|---:|\n");
        for (int k = 0; k < 2; k++)
            if (fok[k]) fprintf(o, "| %s | %.4f | %.4f | %.4f |\n", k ? "moving O-grid" : "fixed grids", fr[k][0],
                                fr[k][1], fr[k][2]);
        fprintf(o, "\n");
    }
}

/* ---- beyond one node: build/dvr_mpi measured here, then a model ---- */
typedef struct { double render, mean, max, composite; unsigned long long migrated, composited; int ok; } mpi_row;

/* build/dvr_mpi on `ranks` ranks with the options `extra`: its first render's line into out[0],
   its last one's (after --rebalance N) into out[1]. */
static int mpi_run(const char *exe, int ranks, const char *xyz, const char *q, const char *extra, mpi_row out[2])
{
    char cmd[3000], line[1024];
    snprintf(cmd, sizeof cmd, "mpirun %s --oversubscribe -n %d %s --xyz %s --q %s --tf build/bench_mpi.tf "
             "--rotate -90,-10,0 --threads 1 %s --rgba build/bench_mpi.rgba 2>&1", getuid() == 0 ? "--allow-run-as-root" : "",
             ranks, exe, xyz, q, extra);
    FILE *p = popen(cmd, "r");
    int n = 0;
    out[0].ok = out[1].ok = 0;
    while (p && fgets(line, sizeof line, p)) {
        const char *m = strstr(line, "render "), *g = strstr(line, "bytes from rank 0, ");
        mpi_row *o = &out[n ? 1 : 0];
        if (strstr(line, "dvr_mpi:") && m && sscanf(m, "render %lf s, per rank %lf s mean, %lf s max", &o->render,
                                                    &o->mean, &o->max) == 3) {
            const char *c = strstr(line, "compositing ");
            o->ok = c && sscanf(c, "compositing %lf s (%llu bytes", &o->composite, &o->composited) == 2
                    && g && sscanf(g, "bytes from rank 0, %llu at most", &o->migrated) == 1;
            if (n++ == 0) out[1] = out[0];
        }
    }
    return p && pclose(p) == 0 && out[0].ok && out[1].ok;
}

/* Measured on 1, 2, 4, 8 ranks (the shuttle-sized set, 500 x 500, exact rule): the render (wall: on
   this machine the ranks share its cores), each rank's own render (processor time: the balance),
   the compositing. Then the model: a 10^9-cell set at 2048 x 2048 on P ranks, from the measured
   cost per fragment, a stated network and the binary-swap volume. */
static void mpi_section(const dataset *shuttle, const char *exe, const timing *one, FILE *md, FILE *sum)
{
    if (!shuttle->ok || access(exe, X_OK) != 0 || system("command -v mpirun >/dev/null 2>&1") != 0) {
        fprintf(md, "## Beyond one node (MPI)\n\nSkipped: no build/dvr_mpi or no mpirun.\n\n");
        return;
    }
    FILE *tf = fopen("build/bench_mpi.tf", "w");
    for (int i = 0; tf && i < 5; i++)
        fprintf(tf, "%.17g %.17g %.17g %.17g %.17g\n", shuttle_tf[i].value, shuttle_tf[i].r, shuttle_tf[i].g,
                shuttle_tf[i].b, shuttle_tf[i].tau);
    if (tf) fclose(tf);
    static const int ranks[4] = { 1, 2, 4, 8 };
    mpi_row rows[4][2];
    for (int f = 0; f < 2; f++) {
        FILE *o = f ? sum : md;
        fprintf(o, "%sbuild/dvr_mpi on this machine (the shuttle-sized set, 500 x 500, exact rule, one thread a rank; "
                   "the ranks share the cores, so the wall time does not fall; each rank's own render is processor "
                   "time; bytes: the most any rank sent, migrating and compositing by binary swap; efficiency: one rank's "
                   "render over P times the slowest rank's, what a machine with a core per rank would give):\n\n"
                   "| ranks | render (wall) | per rank, mean | per rank, max | max / mean | efficiency | compositing "
                   "| migrated, MB | composited, MB |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n", f ? "" : "## Beyond one node (MPI)\n\n");
    }
    for (int k = 0; k < 4; k++) {
        if (!mpi_run(exe, ranks[k], "build/bench_shuttle.xyz", "build/bench_shuttle.q", "", rows[k])) continue;
        const mpi_row *w = &rows[k][0];
        double eff = rows[0][0].ok && w->max > 0 ? rows[0][0].max / (ranks[k] * w->max) : 0;
        for (int f = 0; f < 2; f++)
            fprintf(f ? sum : md, "| %d | %.3f | %.3f | %.3f | %.2f | %.2f | %.4f | %.1f | %.2f |\n", ranks[k], w->render,
                    w->mean, w->max, w->max / w->mean, eff, w->composite, w->migrated / 1e6, w->composited / 1e6);
    }
    /* balance on 8 ranks, views the decomposition by points did not foresee, before and after rebalancing */
    static const char *const bview[3][2] = { { "--scale 4", "scale 4" },
                                              { "--scale 16 --translate 0.3,0.2,0", "scale 16, off centre" },
                                              { "--restrict 1,-6,-6,8,6,6", "restrict box x >= 1 (the wake side)" } };
    for (int f = 0; f < 2; f++)
        fprintf(f ? sum : md, "\nBalance on 8 ranks (per-rank processor time of the render, seconds), as decomposed by "
                "points, then after `--rebalance 2` (dvr_mpi_rebalance twice, by the measured times):\n\n| view | max / mean "
                "| slowest rank | max / mean, rebalanced | slowest rank, rebalanced | migrated, MB, rebalanced |\n"
                "|---|---:|---:|---:|---:|---:|\n");
    for (int k = 0; k < 3; k++) {
        mpi_row b[2];
        char extra[200];
        snprintf(extra, sizeof extra, "%s --rebalance 2", bview[k][0]);
        if (!mpi_run(exe, 8, "build/bench_shuttle.xyz", "build/bench_shuttle.q", extra, b)) continue;
        for (int f = 0; f < 2; f++)
            fprintf(f ? sum : md, "| %s | %.2f | %.3f | %.2f | %.3f | %.1f |\n", bview[k][1], b[0].max / b[0].mean, b[0].max,
                    b[1].max / b[1].mean, b[1].max, b[1].migrated / 1e6);
    }
    /* the model */
    double cf = one->st.fragments ? one->scanlines / (double)one->st.fragments : 0;   /* s per fragment */
    double cells = 1e9, px = 2048.0 * 2048.0, depth = cbrt(cells), frags = 0.5 * px * depth;
    double alpha = 2e-6, beta = 10e9, image = px * 16;
    for (int f = 0; f < 2; f++) {
        FILE *o = f ? sum : md;
        fprintf(o, "\nModel, 10^9 cells at 2048 x 2048: about %.2g fragments (a sight line crosses cells^(1/3) cells, "
                   "half the pixels covered), %.3g s per fragment (measured above, one thread), perfect balance and "
                   "no cell drawn twice (the efficiency measured above shows what that leaves out); "
                   "binary swap moves %.0f MiB per rank in all, over a network of %.0f us latency and %.0f GB/s "
                   "(stated, not measured). IceT's radix-k composites 64 Mpixel in about 0.08 s on 32K processes "
                   "(Kendall et al. 2010).\n\n| ranks | render | compositing | total | parallel efficiency |\n"
                   "|---:|---:|---:|---:|---:|\n", frags, cf, image / (1 << 20), alpha * 1e6, beta / 1e9);
        for (int P = 1; P <= 4096; P *= 4) {
            double tr = frags * cf / P, tc = P > 1 ? log2(P) * alpha + image * (1 - 1.0 / P) / beta : 0;
            fprintf(o, "| %d | %.3g | %.3g | %.3g | %.2f |\n", P, tr, tc, tr + tc, (frags * cf) / (P * (tr + tc)));
        }
        fprintf(o, "\n");
    }
}

/* ---- previews (paper §5.3): time and image error against the acceptable error ---- */
typedef struct {
    double error;                /* acceptable error (per the measure) */
    dvr_preview mode;
    dvr_preview_measure measure;
    double seconds[2];           /* median total, 1 thread and ncpu */
    double scanlines, ybuckets;  /* ncpu, medians */
    double rmse, maxerr;         /* against the full render, premultiplied RGBA */
    uint64_t nodes, boxes, polygons, fragments;
} preview_row;

/* The preview sweep on one scene: the full render, then the mixed
   preview at each acceptable error and the paper's (models only) at two.
   Default (exact) segment rule, 500 x 500, rotation (-90, -10, 0). Rows
   go to results.md and results.csv; returns the number of rows, or -1. */
static int preview_sweep(const char *name, const dvr_scene *scene, const dvr_tf_point *tf, size_t ntf, int ncpu,
                         int runs, FILE *md, FILE *csv, preview_row *rows, timing *full1, timing *fullN)
{
    static const double errs[] = { 1, 0.3, 0.1, 0.03, 0.01, 0.003, 0 };
    static const double model_errs[] = { 0.1, 0.01 };
    static const double optical_errs[] = { 1, 0.3, 0.1, 0.03, 0.01 };
    const int nerr = (int)(sizeof errs / sizeof errs[0]), nmodel = 2, nopt = 5;
    float *ref = (float *)malloc(500 * 500 * 4 * sizeof(float)), *img = (float *)malloc(500 * 500 * 4 * sizeof(float));
    dvr_render_desc rd;
    int i, n = 0, t;
    if (!ref || !img) return -1;
    memset(&rd, 0, sizeof rd);
    rd.view.rotate[0] = -90;
    rd.view.rotate[1] = -10;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.thread_count = 1;
    if (!time_desc(scene, &rd, runs, ref, full1)) return -1;
    rd.thread_count = ncpu;
    if (!time_desc(scene, &rd, runs, ref, fullN)) return -1;
    for (i = 0; i < nerr + nmodel + nopt; i++) {
        preview_row *w = &rows[n++];
        timing tm;
        size_t k;
        double se = 0;
        memset(w, 0, sizeof *w);
        w->mode = i < nerr || i >= nerr + nmodel ? DVR_PREVIEW_MIXED : DVR_PREVIEW_MODELS;
        w->measure = i < nerr + nmodel ? DVR_PREVIEW_SCALAR : DVR_PREVIEW_OPTICAL;
        w->error = i < nerr ? errs[i] : i < nerr + nmodel ? model_errs[i - nerr] : optical_errs[i - nerr - nmodel];
        rd.preview = w->mode;
        rd.preview_error = w->error;
        rd.preview_measure = w->measure;
        for (t = 0; t < 2; t++) {
            rd.thread_count = t ? ncpu : 1;
            if (!time_desc(scene, &rd, runs, img, &tm)) return -1;
            w->seconds[t] = tm.total;
        }
        w->scanlines = tm.scanlines;
        w->ybuckets = tm.ybuckets;
        w->nodes = tm.st.nodes_modelled;
        w->boxes = tm.st.model_boxes;
        w->polygons = tm.st.polygons_total;
        w->fragments = tm.st.fragments;
        for (k = 0; k < 500 * 500 * 4; k++) {
            double d = (double)img[k] - ref[k];
            se += d * d;
            if (fabs(d) > w->maxerr) w->maxerr = fabs(d);
        }
        w->rmse = sqrt(se / (500.0 * 500 * 4));
    }
    fprintf(md, "### %s\n\nFull render: %.4f s on 1 thread, %.4f s on %d (%llu polygons considered, %llu "
                "fragments).\n\n| preview | acceptable error | nodes modelled | model boxes | polygons considered | "
                "fragments | 1 thread s | %d threads s | y-buckets s | scanlines s | speed-up (%d) | RMSE | max error |\n"
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
            name, full1->total, fullN->total, ncpu, (unsigned long long)fullN->st.polygons_total,
            (unsigned long long)fullN->st.fragments, ncpu, ncpu);
    for (i = 0; i < n; i++) {
        const preview_row *w = &rows[i];
        fprintf(md, "| %s | %g | %llu | %llu | %llu | %llu | %.4f | %.4f | %.4f | %.4f | %.2f | %.2e | %.2e |\n",
                w->measure == DVR_PREVIEW_OPTICAL ? "mixed, optical" : w->mode == DVR_PREVIEW_MIXED ? "mixed" : "models",
                w->error, (unsigned long long)w->nodes,
                (unsigned long long)w->boxes, (unsigned long long)w->polygons, (unsigned long long)w->fragments,
                w->seconds[0], w->seconds[1], w->ybuckets, w->scanlines, fullN->total / w->seconds[1], w->rmse,
                w->maxerr);
        fprintf(csv, "preview,%s,%s,%g,%llu,%llu,%.6f,%.6f,%.6f,%.6f,%.6g,%.6g\n", name,
                w->measure == DVR_PREVIEW_OPTICAL ? "mixed-optical" : w->mode == DVR_PREVIEW_MIXED ? "mixed" : "models",
                w->error, (unsigned long long)w->nodes,
                (unsigned long long)w->boxes, w->seconds[0], w->seconds[1], fullN->total, full1->total, w->rmse,
                w->maxerr);
    }
    fprintf(md, "\n");
    /* the on-the-fly split of large model boxes (paper §5.3, last
       paragraph): what it changes, at one acceptable error */
    {
        static const int px[3] = { 16, 512, 4096 };
        double se[3], tt[3];
        int j;
        rd.preview = DVR_PREVIEW_MIXED;
        rd.preview_measure = DVR_PREVIEW_SCALAR;
        rd.preview_error = 0.1;
        rd.thread_count = ncpu;
        for (j = 0; j < 3; j++) {
            timing tm;
            size_t k;
            double e2 = 0;
            rd.preview_box_pixels = px[j];
            if (!time_desc(scene, &rd, runs, img, &tm)) return -1;
            for (k = 0; k < 500 * 500 * 4; k++) e2 += ((double)img[k] - ref[k]) * ((double)img[k] - ref[k]);
            se[j] = sqrt(e2 / (500.0 * 500 * 4));
            tt[j] = tm.total;
        }
        fprintf(md, "Model boxes split above 16, 512 (the default) and 4096 pixels, mixed preview at 0.1: %.4f, %.4f, "
                    "%.4f s on %d threads; RMSE against the full render %.2e, %.2e, %.2e.\n\n", tt[0], tt[1], tt[2],
                ncpu, se[0], se[1], se[2]);
        rd.preview_box_pixels = 0;
    }
    free(ref);
    free(img);
    return n;
}

static char *slurp(const char *path, long *len)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (*len = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
        buf = (char *)malloc((size_t)*len + 1);
        if (buf && fread(buf, 1, (size_t)*len, f) != (size_t)*len) {
            free(buf);
            buf = NULL;
        }
        if (buf) buf[*len] = 0;
    }
    fclose(f);
    return buf;
}

/* Replaces what stands between the README's bench markers with the
   summary just written, so the README's numbers are this command's. */
static int splice_readme(const char *readme, const char *summary)
{
    static const char *begin = "<!-- bench:begin -->", *end = "<!-- bench:end -->";
    long n, m;
    char *r = slurp(readme, &n), *t = slurp(summary, &m), *b, *e;
    FILE *f;
    int ok = 0;
    if (r && t && (b = strstr(r, begin)) && (e = strstr(b, end))) {
        f = fopen(readme, "wb");
        if (f) {
            fwrite(r, 1, (size_t)(b - r) + strlen(begin), f);
            fprintf(f, "\n%s\n", t);
            fputs(e, f);
            ok = fclose(f) == 0;
        }
    }
    free(r);
    free(t);
    return ok;
}

/* ---- the whole job ---------------------------------------------------------
   The command-line renderer run as a user runs it, from reading the files to writing the PNG: its
   --stats "job" and "memory" parts, medians of `runs` processes, and the wall time around each. */
#define JOB_KEYS 10
static const char *job_keys[JOB_KEYS] = { "read", "derive", "scene", "kdtree", "models", "preview_render",
                                          "preview_written_at", "render", "write", "total" };

typedef struct { double v[JOB_KEYS], wall, rss; } job_row;

static double job_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The number after "key": in text, or -1. */
static double job_number(const char *text, const char *key)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\": ", key);
    const char *p = strstr(text, pat);
    return p ? strtod(p + strlen(pat), NULL) : -1;
}

static int job_run(const char *cli, const char *args, int threads, int runs, job_row *out)
{
    double v[JOB_KEYS][16], wall[16], rss[16];
    char cmd[4096];
    if (runs > 16) runs = 16;
    snprintf(cmd, sizeof cmd, "'%s' %s --threads %d --out build/bench_job.png --stats build/bench_job.json --quiet",
             cli, args, threads);
    for (int r = 0; r < runs; r++) {
        double t0 = job_seconds();
        if (system(cmd) != 0) {
            fprintf(stderr, "dvr_bench: failed: %s\n", cmd);
            return 0;
        }
        wall[r] = job_seconds() - t0;
        long len;
        char *text = slurp("build/bench_job.json", &len);
        if (!text) return 0;
        const char *job = strstr(text, "\"job\":");
        for (int k = 0; k < JOB_KEYS; k++) v[k][r] = job ? job_number(job, job_keys[k]) : -1;
        rss[r] = job_number(text, "peak_rss");
        free(text);
    }
    for (int k = 0; k < JOB_KEYS; k++) out->v[k] = median(v[k], runs);
    out->wall = median(wall, runs);
    out->rss = median(rss, runs);
    return 1;
}

static void job_section(const char *cli, const char *dir, int quick, int runs, int ncpu, FILE *md, FILE *csv,
                        FILE *sum)
{
    char fin[1200], big[600], tfpath[] = "build/bench_shuttle.tf";
    FILE *tf = fopen(tfpath, "w");
    for (size_t i = 0; tf && i < 5; i++)
        fprintf(tf, "%g %g %g %g %g\n", shuttle_tf[i].value, shuttle_tf[i].r, shuttle_tf[i].g, shuttle_tf[i].b,
                shuttle_tf[i].tau);
    if (tf) fclose(tf);
    snprintf(fin, sizeof fin, "--xyz '%s/bluntfin/bluntfinxyz.bin' --q '%s/bluntfin/bluntfinq.bin'", dir, dir);
    const char *names[3] = { "blunt fin", "shuttle-sized overset", "10 million points" };
    const char *args[3] = { fin, "--xyz build/bench_shuttle.xyz --q build/bench_shuttle.q --tf build/bench_shuttle.tf",
                            "--xyz build/bench_10m.xyz --q build/bench_10m.q --tf build/bench_shuttle.tf" };
    const char *files[3][2] = { { NULL, NULL }, { "build/bench_shuttle.xyz", "build/bench_shuttle.q" },
                                { "build/bench_10m.xyz", "build/bench_10m.q" } };
    char fp1[1100], fp2[1100];
    snprintf(fp1, sizeof fp1, "%s/bluntfin/bluntfinxyz.bin", dir);
    snprintf(fp2, sizeof fp2, "%s/bluntfin/bluntfinq.bin", dir);
    files[0][0] = fp1;
    files[0][1] = fp2;
    snprintf(big, sizeof big, "build/bench_10m.xyz");
    if (!quick) {
        mo_config c;
        mo_stats st[MO_GRID_COUNT];
        char e[512];
        mo_config_shuttle(&c);
        mo_config_scaled(&c, 10000000);
        fprintf(stderr, "dvr_bench: writing the 10-million-point set to build/bench_10m.xyz, .q\n");
        if (!mo_write(&c, "build/bench_10m.xyz", "build/bench_10m.q", st, e, sizeof e))
            fprintf(stderr, "dvr_bench: skipping the 10-million-point set: %s\n", e);
    }
    fprintf(md, "## The whole job: the command-line renderer, stage by stage\n\n"
                "`build/dvr` run as a user runs it (500 x 500, rotation (-90, -10, 0), the default exact rule; the "
                "shuttle-sized sets with the transfer function of Figure 5), medians of %d processes: seconds of "
                "each stage from its `--stats` (`job`), the wall time of the whole process, and its peak resident "
                "size against the size of its files. `preview` runs `--preview 0.3 --refine`: the k-d tree and the "
                "models are built for it, and `preview at` is when its file was written.\n\n"
                "| set | mode | threads | read | derive | scene | k-d tree | models | preview | preview at | render | "
                "write | in process | wall | wall / render | peak MiB | files MiB |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n", runs);
    fprintf(sum, "The whole job, `build/dvr` from files to PNG, 500 x 500, its default (exact) segment rule "
                 "(wall seconds; render alone; peak resident MiB against the files):\n\n| set | threads | full render: wall | render | peak / files | "
                 "preview 0.3 --refine: preview written | full written | peak / files |\n|---|---|---|---|---|---|---|---|\n");
    for (int d = 0; d < 3; d++) {
        struct stat sa, sb;
        if (stat(files[d][0], &sa) != 0 || stat(files[d][1], &sb) != 0) {
            fprintf(md, "| %s | skipped: no %s |||||||||||||||\n", names[d], files[d][0]);
            continue;
        }
        double mb = (double)(sa.st_size + sb.st_size) / 1048576.0;
        int maxt = ncpu < 2 ? 1 : 2;
        for (int t = 1; t <= maxt; t++) {
            job_row full, prev;
            char pa[1400];
            snprintf(pa, sizeof pa, "%s --rotate -90,-10,0 --size 500x500", args[d]);
            if (!job_run(cli, pa, t, runs, &full)) continue;
            snprintf(pa, sizeof pa, "%s --rotate -90,-10,0 --size 500x500 --preview 0.3 --refine", args[d]);
            if (!job_run(cli, pa, t, runs, &prev)) continue;
            for (int m = 0; m < 2; m++) {
                const job_row *r = m ? &prev : &full;
                fprintf(md, "| %s | %s | %d |", names[d], m ? "preview" : "full", t);
                for (int k = 0; k < JOB_KEYS; k++) fprintf(md, " %.3f |", r->v[k]);
                fprintf(md, " %.3f | %.2f | %.1f | %.1f |\n", r->wall, r->v[7] > 0 ? r->wall / r->v[7] : 0,
                        r->rss / 1048576.0, mb);
                fprintf(csv, "job,\"%s\",%s,%d", names[d], m ? "preview" : "full", t);
                for (int k = 0; k < JOB_KEYS; k++) fprintf(csv, ",%.6f", r->v[k]);
                fprintf(csv, ",%.6f,%.0f,%.0f\n", r->wall, r->rss, mb * 1048576.0);
            }
            fprintf(sum, "| %s | %d | %.3f | %.3f | %.0f / %.0f | %.3f | %.3f | %.0f / %.0f |\n", names[d], t, full.wall,
                    full.v[7], full.rss / 1048576.0, mb, prev.v[6], prev.wall, prev.rss / 1048576.0, mb);
        }
    }
    fprintf(md, "\n");
    fprintf(sum, "\n");
    remove("build/bench_10m.xyz");                    /* 360 MB: not kept */
    remove("build/bench_10m.q");
    (void)big;
}

static const char *mib(size_t b, char *buf)
{
    sprintf(buf, "%.2f", b / 1048576.0);
    return buf;
}

int main(int argc, char **argv)
{
    const char *dir = "../shared/data", *out = "tools/bench";
    int runs = 5, quick = 0, preview_only = 0, job_only = 0, insitu_only = 0, ncpu = (int)sysconf(_SC_NPROCESSORS_ONLN), i, s, t;
    static const double fig5_scales[4] = { 1.00, 2.07, 3.00, 5.16 };
    static const double fig6_scales[2] = { 1.0, 5.0 };
    dataset sets[10];
    const int nsets = 10;
    FILE *md, *csv, *sum;
    char path[1024], cpu[256] = "unknown", p1[1024], p2[1024], b1[32], b2[32], b3[32], b4[32], b5[32], b6[32];
    demo_scene demo;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc) runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--data") && i + 1 < argc) dir = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--preview-only")) preview_only = 1;
        else if (!strcmp(argv[i], "--job-only")) job_only = 1;
        else if (!strcmp(argv[i], "--insitu-only")) insitu_only = 1;
        else {
            fprintf(stderr, "usage: dvr_bench [--runs N] [--data DIR] [--out DIR] [--quick] [--preview-only] "
                            "[--job-only] [--insitu-only]\n");
            return 2;
        }
    }
    if (runs < 1) runs = 1;
    if (ncpu < 1) ncpu = 1;
    if (ncpu > 64) ncpu = 64;
    {
        FILE *f = fopen("/proc/cpuinfo", "r");
        char line[512];
        while (f && fgets(line, sizeof line, f))
            if (!strncmp(line, "model name", 10)) {
                char *c = strchr(line, ':');
                if (c) {
                    snprintf(cpu, sizeof cpu, "%s", c + 2);
                    cpu[strcspn(cpu, "\n")] = 0;
                }
                break;
            }
        if (f) fclose(f);
    }

    /* the data sets */
    memset(sets, 0, sizeof sets);
    sets[0].name = "blunt fin";
    snprintf(p1, sizeof p1, "%s/bluntfin/bluntfinxyz.bin", dir);
    snprintf(p2, sizeof p2, "%s/bluntfin/bluntfinq.bin", dir);
    load_plot3d(&sets[0], p1, p2, DVR_P3D_DENSITY);
    sets[1].name = "combustor";
    snprintf(p1, sizeof p1, "%s/combustor/combxyz.bin", dir);
    snprintf(p2, sizeof p2, "%s/combustor/combq.bin", dir);
    load_plot3d(&sets[1], p1, p2, DVR_P3D_DENSITY);
    sets[2].name = "oxygen post (speed)";
    snprintf(p1, sizeof p1, "%s/oxygen_post/postxyz.bin", dir);
    snprintf(p2, sizeof p2, "%s/oxygen_post/postq.bin", dir);
    load_plot3d(&sets[2], p1, p2, DVR_P3D_VELOCITY_MAGNITUDE);
    sets[3].name = "CT head (rectilinear)";
    load_headsq(&sets[3], dir);
    sets[4].name = "demo duct (built in)";
    if (demo_scene_build(&demo)) {
        sets[4].grids[0] = demo_scene_grid(&demo);
        sets[4].grid_count = 1;
        sets[4].grid_bytes = (size_t)demo.ni * demo.nj * demo.nk * 4 * sizeof(float);
        sets[4].ok = 1;
    }
    sets[6].name = "post.vtk (tetrahedra)";
    snprintf(p1, sizeof p1, "%s/post_tetra_vtk/post.vtk", dir);
    load_mesh(&sets[6], p1, 0);
    sets[7].name = "bullet (tetrahedra)";
    snprintf(p1, sizeof p1, "%s/bullet_ugrid/bullet-inviscid.ugrid", dir);
    load_mesh(&sets[7], p1, 1);
    sets[8].name = "iron protein (rectilinear)";
    snprintf(p1, sizeof p1, "%s/ironprot/ironProt.vtk", dir);
    load_mesh(&sets[8], p1, 0);
    sets[9].name = "two-block Plot3D";
    snprintf(p1, sizeof p1, "%s/plot3d_multiblock_bluntfin/multi-bin.xyz", dir);
    snprintf(p2, sizeof p2, "%s/plot3d_multiblock_bluntfin/multi-bin.q", dir);
    load_plot3d(&sets[9], p1, p2, DVR_P3D_DENSITY);
    sets[5].name = "shuttle-sized overset";
    {
        mo_config c;
        mo_stats st[MO_GRID_COUNT];
        char e[512];
        snprintf(p1, sizeof p1, "build/bench_shuttle.xyz");
        snprintf(p2, sizeof p2, "build/bench_shuttle.q");
        mo_config_shuttle(&c);
        if (quick) mo_config_scaled(&c, 120000);
        fprintf(stderr, "dvr_bench: writing the shuttle-sized set to %s, %s\n", p1, p2);
        if (mo_write(&c, p1, p2, st, e, sizeof e)) load_plot3d(&sets[5], p1, p2, DVR_P3D_DENSITY);
        else fprintf(stderr, "dvr_bench: skipping the shuttle-sized set: %s\n", e);
    }

    snprintf(path, sizeof path, "%s/results.md", out);
    md = fopen(path, "w");
    snprintf(path, sizeof path, "%s/results.csv", out);
    csv = fopen(path, "w");
    snprintf(path, sizeof path, "%s/summary.md", out);
    sum = fopen(path, "w");
    if (!md || !csv || !sum) {
        fprintf(stderr, "dvr_bench: cannot write %s/results.{md,csv} and summary.md\n", out);
        return 1;
    }
    fprintf(md, "# dvr benchmark\n\nWritten by `make bench` (tools/dvr_bench.c); do not edit by hand.\n\n");
    fprintf(md, "Machine: %s, %d online CPUs. 500 x 500 pixels, rotation (-90, -10, 0), built-in transfer "
                "function (the demo duct: its own; the shuttle-sized set: clear at the free-stream density), the paper's (average) segment rule, medians of %d runs.\n\n", cpu, ncpu, runs);
    fprintf(csv, "table,dataset,vertices,scale,threads,transform_s,ybuckets_s,scanlines_s,total_s,polygons_total,"
                 "polygons_in_ybuckets,fragments,fragments_per_s_per_thread,grid_bytes,vertex_bytes,frame_bytes,"
                 "ybucket_bytes,scanline_bytes,peak_bytes\n");
    fprintf(sum, "Machine: %s, %d online CPUs; 500 x 500, rotation (-90, -10, 0), the paper's (average) segment "
                 "rule, medians of %d runs. "
                 "Full tables: `tools/bench/results.md`.\n\n", cpu, ncpu, runs);

    /* ---- in situ: updates, and the in-situ example's frames ---- */
    if (!preview_only && !job_only) {
        char exe[1100];
        const char *slash = strrchr(argv[0], '/');
        snprintf(exe, sizeof exe, "%.*s06_insitu", slash ? (int)(slash - argv[0] + 1) : 0, argv[0]);
        insitu_section(&sets[5], exe, ncpu, runs, md, sum);
    }
    if (insitu_only) {
        fclose(md);
        fclose(csv);
        fclose(sum);
        fprintf(stderr, "dvr_bench: --insitu-only: the README is left alone\n");
        return 0;
    }

    /* ---- the whole job, through the command-line renderer beside this program ---- */
    if (!preview_only && !insitu_only) {
        char cli[1100];
        const char *slash = strrchr(argv[0], '/');
        snprintf(cli, sizeof cli, "%.*sdvr", slash ? (int)(slash - argv[0] + 1) : 0, argv[0]);
        if (access(cli, X_OK) == 0) job_section(cli, dir, quick, runs > 3 ? 3 : runs, ncpu, md, csv, sum);
        else fprintf(md, "## The whole job\n\nSkipped: no command-line renderer at %s (make build/dvr).\n\n", cli);
    }
    if (job_only) {
        fclose(md);
        fclose(csv);
        fclose(sum);
        fprintf(stderr, "dvr_bench: --job-only: the README is left alone\n");
        return 0;
    }

    /* ---- Figure 5 ---- */
    if (sets[5].ok && !preview_only) {
        dvr_scene *scene;
        dvr_scene_desc sd;
        dvr_scene_info info;
        dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
        dvr_error err;
        timing tm[4][64];
        memset(&sd, 0, sizeof sd);
        sd.grids = sets[5].grids;
        sd.grid_count = sets[5].grid_count;
        sd.hierarchy = DVR_HIERARCHY_AT_CREATE;   /* renders timed without the build */
        sd.thread_count = ncpu;
        if (dvr_scene_create(&sd, &scene, &err) != DVR_OK) {
            fprintf(stderr, "dvr_bench: %s\n", err.message);
            return 1;
        }
        dvr_scene_get_info(scene, &info);
        (void)tf;
        fprintf(md, "## Paper Figure 5: the shuttle-sized set\n\n%zu grids, %llu points, %llu polygons. "
                    "Seconds per render (the paper: SGI Onyx, 150 MHz, 54 s on 1 and 17 s on 4 "
                    "processors at scale 1).\n\n| scale | 1.00 | 2.07 | 3.00 | 5.16 |\n|---|---:|---:|---:|---:|\n",
                sets[5].grid_count, (unsigned long long)info.vertex_count, (unsigned long long)info.polygon_count);
        for (t = 1; t <= ncpu; t++)
            for (s = 0; s < 4; s++)
                if (!measure(scene, shuttle_tf, 5, fig5_scales[s], t, runs > 3 ? 3 : runs, &tm[s][t]))
                    return 1;
        fprintf(md, "| polygons in y-buckets (millions) |");
        for (s = 0; s < 4; s++) fprintf(md, " %.3f |", tm[s][1].st.polygons_in_ybuckets / 1e6);
        fprintf(md, "\n");
        for (t = 1; t <= ncpu; t++) {
            fprintf(md, "| %d thread%s |", t, t > 1 ? "s" : "");
            for (s = 0; s < 4; s++) fprintf(md, " %.3f |", tm[s][t].total);
            fprintf(md, "\n");
            if (t > 1) {
                fprintf(md, "| %d (ideal) |", t);
                for (s = 0; s < 4; s++) fprintf(md, " %.3f |", tm[s][1].total / t);
                fprintf(md, "\n");
            }
        }
        fprintf(md, "\nSpeed-ups on %d threads (scanline stage / whole render):", ncpu);
        for (s = 0; s < 4; s++)
            fprintf(md, " scale %.2f: %.2f / %.2f;", fig5_scales[s], tm[s][1].scanlines / tm[s][ncpu].scanlines,
                    tm[s][1].total / tm[s][ncpu].total);
        fprintf(md, "\n\nPer stage, seconds (transform / y-buckets / scanlines):\n\n| scale | threads | transform | "
                    "y-buckets | scanlines | total |\n|---:|---:|---:|---:|---:|---:|\n");
        for (s = 0; s < 4; s++)
            for (t = 1; t <= ncpu; t++)
                fprintf(md, "| %.2f | %d | %.4f | %.4f | %.4f | %.4f |\n", fig5_scales[s], t, tm[s][t].transform,
                        tm[s][t].ybuckets, tm[s][t].scanlines, tm[s][t].total);
        fprintf(md, "\n");
        fprintf(sum, "Paper Figure 5, the shuttle-sized overset set (9 grids, %llu points): seconds per render\n\n"
                     "| threads | scale 1.00 | 2.07 | 3.00 | 5.16 |\n|---:|---:|---:|---:|---:|\n",
                (unsigned long long)info.vertex_count);
        for (t = 1; t <= ncpu; t++) {
            fprintf(sum, "| %d |", t);
            for (s = 0; s < 4; s++) fprintf(sum, " %.3f |", tm[s][t].total);
            fprintf(sum, "\n");
        }
        fprintf(sum, "\nSpeed-up on %d threads, scanline stage / whole render:", ncpu);
        for (s = 0; s < 4; s++)
            fprintf(sum, " %.2f / %.2f%s", tm[s][1].scanlines / tm[s][ncpu].scanlines,
                    tm[s][1].total / tm[s][ncpu].total, s < 3 ? "," : ".");
        fprintf(sum, " The paper: 54, 113, 138, 174 s on one 150 MHz processor, 17, 34, 42, 53 s on four.\n\n");
        /* ---- beyond one node: the cost per fragment of the exact rule, one thread, then dvr_mpi ---- */
        {
            dvr_render_desc rd;
            timing ex;
            float *img = (float *)malloc(500 * 500 * 4 * sizeof(float));
            memset(&rd, 0, sizeof rd);
            rd.view.rotate[0] = -90;
            rd.view.rotate[1] = -10;
            rd.tf.points = shuttle_tf;
            rd.tf.point_count = 5;
            rd.thread_count = 1;
            char exe[1100];
            const char *slash = strrchr(argv[0], '/');
            snprintf(exe, sizeof exe, "%.*sdvr_mpi", slash ? (int)(slash - argv[0] + 1) : 0, argv[0]);
            if (img && time_desc(scene, &rd, 3, img, &ex)) mpi_section(&sets[5], exe, &ex, md, sum);
            free(img);
        }
        /* ---- Figure 7: the hierarchy's speed-up when zoomed in ---- */
        {
            static const double fig7_scales[5] = { 1, 4, 16, 64, 256 };
            timing with[5], without[5];
            int z;
            fprintf(md, "## Paper Figure 7: the k-d tree's culling, shuttle-sized set, 1 thread\n\n"
                        "%llu tree nodes, %.1f bytes per polygon (Tid, nodes, boundary list). Speed-up = time "
                        "without culling / time with it (the paper: 0.95, 0.98, 1.15, 1.37, 1.96).\n\n"
                        "| scale | 1 | 4 | 16 | 64 | 256 |\n|---|---:|---:|---:|---:|---:|\n",
                    (unsigned long long)info.kdtree_nodes, (double)info.kdtree_bytes / (double)info.polygon_count);
            for (z = 0; z < 5; z++) {
                /* with and without, one run each in turn, so that a drift of the
                   machine's speed falls on both alike; the medians */
                double tw[16], to[16];
                int k, nr = runs > 3 ? runs : 3;
                if (nr > 16) nr = 16;
                for (k = 0; k < nr; k++) {
                    if (!measure_culling(scene, shuttle_tf, 5, fig7_scales[z], 1, 1, 0, &with[z])
                        || !measure_culling(scene, shuttle_tf, 5, fig7_scales[z], 1, 1, 1, &without[z]))
                        return 1;
                    tw[k] = with[z].total;
                    to[k] = without[z].total;
                }
                with[z].total = median(tw, nr);
                without[z].total = median(to, nr);
            }
            fprintf(md, "| without the tree, s |");
            for (z = 0; z < 5; z++) fprintf(md, " %.4f |", without[z].total);
            fprintf(md, "\n| with the tree, s |");
            for (z = 0; z < 5; z++) fprintf(md, " %.4f |", with[z].total);
            fprintf(md, "\n| polygons considered (with) |");
            for (z = 0; z < 5; z++) fprintf(md, " %llu |", (unsigned long long)with[z].st.polygons_total);
            fprintf(md, "\n| speed-up |");
            for (z = 0; z < 5; z++) fprintf(md, " %.2f |", without[z].total / with[z].total);
            fprintf(md, "\n\n");
            fprintf(sum, "Paper Figure 7, the k-d tree's culling on the shuttle-sized set (1 thread): speed-up at "
                         "scales 1, 4, 16, 64, 256:");
            for (z = 0; z < 5; z++) fprintf(sum, " %.2f%s", without[z].total / with[z].total, z < 4 ? "," : "");
            fprintf(sum, " (the paper: 0.95, 0.98, 1.15, 1.37, 1.96).\n\n");
        }
        dvr_scene_destroy(scene);
    }

    /* ---- previews (paper §5.3) ---- */
    {
        static const int which[2] = { 5, 0 };   /* the shuttle-sized set, the blunt fin */
        int w;
        fprintf(md, "## Previews (paper §5.3): time and image error against the acceptable error\n\n"
                    "Mixed: nodes whose model error is below the acceptable error (a fraction of the scalar "
                    "range) are drawn by their trilinear model, the rest in full detail; models: the paper's "
                    "preview, the leaves drawn by their models too; mixed, optical: the acceptable error bounds what a "
                    "node's model can change of the optical depth and colour along a sight line through it (its error "
                    "times the transfer function's steepest slope over its values times its diagonal). Default (exact) segment rule; RMSE and max "
                    "error over premultiplied RGBA against the full render; speed-up = full render / preview on "
                    "%d threads. Scene build: tree and models times below.\n\n", ncpu);
        for (w = 0; w < 2; w++) {
            const dataset *d = &sets[which[w]];
            dvr_scene *scene;
            dvr_scene_desc sd;
            dvr_scene_info info;
            dvr_error err;
            dvr_tf_point tfd[DVR_TF_DEFAULT_POINT_COUNT];
            preview_row rows[16];
            timing f1, fN;
            int n, k, best = -1;
            if (!d->ok) continue;
            memset(&sd, 0, sizeof sd);
            sd.grids = d->grids;
            sd.grid_count = d->grid_count;
            sd.hierarchy = DVR_HIERARCHY_AT_CREATE;
            sd.thread_count = ncpu;
            if (dvr_scene_create(&sd, &scene, &err) != DVR_OK) {
                fprintf(stderr, "dvr_bench: %s\n", err.message);
                return 1;
            }
            dvr_scene_get_info(scene, &info);
            dvr_tf_default(scene, tfd);
            fprintf(md, "Scene build, %s: k-d tree %.3f s, nodal models %.3f s (%llu nodes, %.2f MiB of models).\n\n",
                    d->name, info.seconds_kdtree, info.seconds_models, (unsigned long long)info.kdtree_nodes,
                    info.models_bytes / 1048576.0);
            n = preview_sweep(d->name, scene, which[w] == 5 ? shuttle_tf : tfd, which[w] == 5 ? 5 : DVR_TF_DEFAULT_POINT_COUNT,
                              ncpu, runs > 3 ? 3 : runs, md, csv, rows, &f1, &fN);
            if (n < 0) return 1;
            /* the summary: the most accurate mixed preview under 50 ms on ncpu threads */
            for (k = 0; k < n; k++)
                if (rows[k].mode == DVR_PREVIEW_MIXED && rows[k].seconds[1] < 0.05 && rows[k].error > 0
                    && (best < 0 || rows[k].rmse < rows[best].rmse))
                    best = k;
            fprintf(sum, "Previews, %s (%d threads; full render %.3f s). Mixed, scalar measure: acceptable "
                         "error / seconds / RMSE:", d->name, ncpu, fN.total);
            for (k = 0; k < n; k++)
                if (rows[k].mode == DVR_PREVIEW_MIXED && rows[k].measure == DVR_PREVIEW_SCALAR)
                    fprintf(sum, " %g / %.3f / %.1e%s", rows[k].error, rows[k].seconds[1], rows[k].rmse,
                            rows[k].error > 0 ? ";" : ".");
            fprintf(sum, " Optical measure:");
            for (k = 0; k < n; k++)
                if (rows[k].measure == DVR_PREVIEW_OPTICAL)
                    fprintf(sum, " %g / %.3f / %.1e%s", rows[k].error, rows[k].seconds[1], rows[k].rmse,
                            k + 1 < n ? ";" : ".");
            if (best >= 0)
                fprintf(sum, " The most accurate under 50 ms: %s measure, acceptable error %g, %.3f s, RMSE %.1e, "
                             "%.1fx faster than the full render.",
                        rows[best].measure == DVR_PREVIEW_OPTICAL ? "optical" : "scalar", rows[best].error,
                        rows[best].seconds[1], rows[best].rmse, fN.total / rows[best].seconds[1]);
            else fprintf(sum, " No mixed preview ran under 50 ms.");
            fprintf(sum, "\n\n");
            dvr_scene_destroy(scene);
        }
    }
    if (preview_only) {
        fclose(md);
        fclose(csv);
        fclose(sum);
        fprintf(stderr, "dvr_bench: --preview-only: the README is left alone\n");
        return 0;
    }

    /* ---- Figure 6 ---- */
    fprintf(md, "## Paper Figure 6: data sets at scales 1 and 5\n\n"
                "| data set | vertices | scale | threads | transform s | y-buckets s | scanlines s | total s | "
                "polygons in y-buckets | fragments | Mfragments/s/thread | grid MiB | vertices MiB | frame MiB | "
                "y-buckets MiB | scanline MiB | peak MiB | budget MiB |\n"
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    fprintf(sum, "Paper Figure 6 rows: seconds per render (the paper, one 150 MHz processor: blunt fin 19.4 s "
                 "at scale 1, 51.4 s at scale 5; shuttle 60.9 s and 202.1 s)\n\n"
                 "| data set | vertices | scale | 1 thread | %d threads | peak MiB (1 thread) |\n"
                 "|---|---:|---:|---:|---:|---:|\n", ncpu);
    printf("%-24s %5s %3s %9s %9s %9s %9s %10s %8s %9s\n", "data set", "scale", "thr", "transf s", "ybuck s",
           "scan s", "total s", "fragments", "Mfr/s/t", "peak MiB");
    for (i = 0; i < nsets; i++) {
        dvr_scene *scene;
        dvr_error err;
        dvr_scene_desc sd;
        dvr_scene_info info;
        dvr_tf_point tfd[DVR_TF_DEFAULT_POINT_COUNT], tfdemo[DEMO_SCENE_TF_POINT_COUNT];
        if (!sets[i].ok) {
            fprintf(md, "| %s | skipped: not found under %s |||||||||||||||\n", sets[i].name, dir);
            continue;
        }
        memset(&sd, 0, sizeof sd);
        sd.grids = sets[i].grids;
        sd.grid_count = sets[i].grid_count;
        sd.hierarchy = DVR_HIERARCHY_AT_CREATE;
        sd.thread_count = ncpu;
        if (dvr_scene_create(&sd, &scene, &err) != DVR_OK) {
            fprintf(stderr, "dvr_bench: %s: %s\n", sets[i].name, err.message);
            return 1;
        }
        dvr_scene_get_info(scene, &info);
        dvr_tf_default(scene, tfd);
        demo_scene_tf(tfdemo);
        for (s = 0; s < 2; s++) {
            timing tm[2];
            int k;
            for (k = 0; k < 2; k++) {
                int threads = k ? ncpu : 1;
                timing *m = &tm[k];
                double fps;
                if (!measure(scene, i == 4 ? tfdemo : i == 5 ? shuttle_tf : tfd,
                             i == 4 ? DEMO_SCENE_TF_POINT_COUNT : i == 5 ? 5 : DVR_TF_DEFAULT_POINT_COUNT,
                             fig6_scales[s], threads, i == 5 ? (runs > 3 ? 3 : runs) : runs, m))
                    return 1;
                fps = m->st.fragments / m->total / threads / 1e6;
                printf("%-24s %5.2f %3d %9.4f %9.4f %9.4f %9.4f %10llu %8.1f %9s\n", sets[i].name, fig6_scales[s],
                       threads, m->transform, m->ybuckets, m->scanlines, m->total,
                       (unsigned long long)m->st.fragments, fps, mib(m->st.peak_bytes, b1));
                fprintf(md, "| %s | %llu | %.0f | %d | %.4f | %.4f | %.4f | %.4f | %llu | %llu | %.1f | %s | %s | %s | %s | %s | %s | %.2f |\n",
                        sets[i].name, (unsigned long long)info.vertex_count, fig6_scales[s], threads, m->transform,
                        m->ybuckets, m->scanlines, m->total, (unsigned long long)m->st.polygons_in_ybuckets,
                        (unsigned long long)m->st.fragments, fps, mib(sets[i].grid_bytes, b1),
                        mib(m->st.bytes_vertices, b2), mib(500 * 500 * 16, b3), mib(m->st.bytes_ybuckets, b4),
                        mib(m->st.bytes_scanlines, b5), mib(m->st.peak_bytes, b6),
                        16.0 * (double)(info.vertex_count + m->st.polygons_in_ybuckets) / 1048576.0);
                fprintf(csv, "figure6,\"%s\",%llu,%.2f,%d,%.6f,%.6f,%.6f,%.6f,%llu,%llu,%llu,%.0f,%zu,%zu,%d,%zu,%zu,%zu\n",
                        sets[i].name, (unsigned long long)info.vertex_count, fig6_scales[s], threads, m->transform,
                        m->ybuckets, m->scanlines, m->total, (unsigned long long)m->st.polygons_total,
                        (unsigned long long)m->st.polygons_in_ybuckets, (unsigned long long)m->st.fragments,
                        m->st.fragments / m->total / threads, sets[i].grid_bytes, m->st.bytes_vertices,
                        500 * 500 * 16, m->st.bytes_ybuckets, m->st.bytes_scanlines, m->st.peak_bytes);
            }
            fprintf(sum, "| %s | %llu | %.0f | %.4f | %.4f | %s |\n", sets[i].name, (unsigned long long)info.vertex_count,
                    fig6_scales[s], tm[0].total, tm[1].total, mib(tm[0].st.peak_bytes, b1));
        }
        dvr_scene_destroy(scene);
    }
    fprintf(md, "\nMemory: grid = the caller's arrays (coordinates, scalar, IBLANK); the renderer's own = "
                "transformed vertices + y-buckets + scanline buffers (one set per thread) + small tables; the "
                "frame buffer is the caller's. Budget = 16 bytes per grid vertex + 16 per polygon in a y-bucket. The paper (§7.1), shuttle: grid 33.9 MB, transformed vertices "
                "11.3 MB, frame buffer 5.0 MB, y-buckets 11.0 MB.\n");
    fclose(md);
    fclose(csv);
    fclose(sum);
    printf("wrote %s/results.md, results.csv and summary.md\n", out);
    snprintf(path, sizeof path, "%s/summary.md", out);
    /* the README carries the full run's tables only */
    if (quick || strcmp(out, "tools/bench") != 0)
        printf("README.md left alone (%s)\n", quick ? "--quick" : "--out is not tools/bench");
    else if (splice_readme("README.md", path)) printf("updated the benchmark tables in README.md\n");
    for (i = 0; i < nsets; i++) {
        size_t b;
        dvr_plot3d_free(sets[i].xyz);
        dvr_plot3d_free(sets[i].q);
        for (b = 0; b < 16; b++) free(sets[i].scalar[b]);
        if (sets[i].has_mesh) dvr_io_mesh_free(&sets[i].mesh);
        free(sets[i].raw_scalar);
        for (b = 0; b < 3; b++) free(sets[i].axes[b]);
    }
    if (sets[4].ok) demo_scene_free(&demo);
    return 0;
}
