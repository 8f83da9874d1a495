/* dvr_bench - the benchmark behind `make bench`.

   Renders each data set at 500 x 500, rotation (-90, -10, 0) (paper §7),
   at scales 1 and 5 (the rows of paper Figure 6), several times, and
   reports medians: seconds per stage (transform, y-buckets, scanlines) and
   in total, fragments (polygon-pixel pairs), fragments per second, and the
   peak bytes the renderer allocated. Writes tools/bench/results.md and
   tools/bench/results.csv; data sets missing from ../shared/data are
   skipped with a note.

   usage: dvr_bench [--runs N] [--data DIR] [--out DIR] */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "demo_scene.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    dvr_plot3d *xyz, *q;
    float *scalar;
    demo_scene demo;
    dvr_grid grid;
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

static void load_plot3d(dataset *d, const char *dir, const char *xyz, const char *q,
                        dvr_plot3d_function fn)
{
    char px[1024], pq[1024];
    dvr_error err;
    const dvr_plot3d_block *b;
    snprintf(px, sizeof px, "%s/%s", dir, xyz);
    snprintf(pq, sizeof pq, "%s/%s", dir, q);
    d->ok = 0;
    if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &d->xyz, &err) != DVR_OK
        || dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &d->q, &err) != DVR_OK) {
        fprintf(stderr, "dvr_bench: skipping %s: %s\n", d->name, err.message);
        return;
    }
    b = &d->xyz->blocks[0];
    d->scalar = (float *)malloc((size_t)b->ni * b->nj * b->nk * sizeof(float));
    if (!d->scalar || dvr_plot3d_derive(d->q, 0, fn, 0, DVR_TYPE_FLOAT32, d->scalar, &err) != DVR_OK) {
        fprintf(stderr, "dvr_bench: skipping %s: %s\n", d->name, d->scalar ? err.message : "out of memory");
        return;
    }
    memset(&d->grid, 0, sizeof d->grid);
    d->grid.kind = DVR_GRID_CURVILINEAR;
    d->grid.type = b->type;
    d->grid.ni = b->ni; d->grid.nj = b->nj; d->grid.nk = b->nk;
    d->grid.x = b->x; d->grid.y = b->y; d->grid.z = b->z;
    d->grid.iblank = b->iblank;
    if (b->type != DVR_TYPE_FLOAT32) {
        fprintf(stderr, "dvr_bench: skipping %s: expected a single-precision file\n", d->name);
        return;
    }
    d->grid.scalar = d->scalar;
    d->ok = 1;
}

/* Reads a whole file; NULL if it cannot. */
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

/* Replaces what stands between the README's bench markers with the table
   just written, so the README's numbers are always this command's. */
static int splice_readme(const char *readme, const char *table)
{
    static const char *begin = "<!-- bench:begin -->", *end = "<!-- bench:end -->";
    long n, m;
    char *r = slurp(readme, &n), *t = slurp(table, &m), *b, *e;
    FILE *f;
    int ok = 0;
    if (r && t && (b = strstr(r, begin)) && (e = strstr(b, end))) {
        char *body = strstr(t, "Machine:");       /* the table, without the title */
        f = fopen(readme, "wb");
        if (f) {
            fwrite(r, 1, (size_t)(b - r) + strlen(begin), f);
            fprintf(f, "\n%s\n", body ? body : t);
            fputs(e, f);
            ok = fclose(f) == 0;
        }
    }
    free(r);
    free(t);
    return ok;
}

int main(int argc, char **argv)
{
    const char *dir = "../shared/data", *out = "tools/bench";
    int runs = 7, i, s, r;
    static const double scales[2] = { 1.0, 5.0 };
    dataset sets[4];
    FILE *md, *csv;
    char path[1024], cpu[256] = "unknown";
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc) runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--data") && i + 1 < argc) dir = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else {
            fprintf(stderr, "usage: dvr_bench [--runs N] [--data DIR] [--out DIR]\n");
            return 2;
        }
    }
    if (runs < 1) runs = 1;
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
    memset(sets, 0, sizeof sets);
    sets[0].name = "blunt fin (density)";
    load_plot3d(&sets[0], dir, "bluntfin/bluntfinxyz.bin", "bluntfin/bluntfinq.bin", DVR_P3D_DENSITY);
    sets[1].name = "combustor (density)";
    load_plot3d(&sets[1], dir, "combustor/combxyz.bin", "combustor/combq.bin", DVR_P3D_DENSITY);
    sets[2].name = "oxygen post (speed)";
    load_plot3d(&sets[2], dir, "oxygen_post/postxyz.bin", "oxygen_post/postq.bin", DVR_P3D_VELOCITY_MAGNITUDE);
    sets[3].name = "demo duct (built in)";
    sets[3].ok = demo_scene_build(&sets[3].demo);
    if (sets[3].ok) sets[3].grid = demo_scene_grid(&sets[3].demo);

    snprintf(path, sizeof path, "%s/results.md", out);
    md = fopen(path, "w");
    snprintf(path, sizeof path, "%s/results.csv", out);
    csv = fopen(path, "w");
    if (!md || !csv) {
        fprintf(stderr, "dvr_bench: cannot write %s/results.{md,csv}\n", out);
        return 1;
    }
    fprintf(md, "# dvr benchmark\n\nWritten by `make bench` (tools/dvr_bench.c); do not edit by hand.\n\n");
    fprintf(md, "Machine: %s; single thread. 500 x 500 pixels, rotation (-90, -10, 0), built-in "
                "transfer function, medians of %d runs.\n\n", cpu, runs);
    fprintf(md, "| data set | vertices | scale | transform s | y-buckets s | scanlines s | total s "
                "| polygons in y-buckets | fragments | Mfragments/s | peak bytes |\n");
    fprintf(md, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    fprintf(csv, "dataset,vertices,scale,threads,transform_s,ybuckets_s,scanlines_s,total_s,"
                 "polygons_total,polygons_in_ybuckets,fragments,fragments_per_s,peak_bytes\n");
    printf("%-26s %5s %9s %9s %9s %9s %10s %9s %11s\n", "data set", "scale", "transf s", "ybuck s",
           "scan s", "total s", "fragments", "Mfrag/s", "peak bytes");
    for (i = 0; i < 4; i++) {
        dvr_scene *scene;
        dvr_error err;
        dvr_scene_desc sd;
        dvr_scene_info info;
        dvr_tf_point tfd[DVR_TF_DEFAULT_POINT_COUNT], tfdemo[DEMO_SCENE_TF_POINT_COUNT];
        if (!sets[i].ok) {
            fprintf(md, "| %s | - | - | skipped: not found under %s | | | | | | | |\n", sets[i].name, dir);
            continue;
        }
        memset(&sd, 0, sizeof sd);
        sd.grids = &sets[i].grid;
        sd.grid_count = 1;
        if (dvr_scene_create(&sd, &scene, &err) != DVR_OK) {
            fprintf(stderr, "dvr_bench: %s: %s\n", sets[i].name, err.message);
            return 1;
        }
        dvr_scene_get_info(scene, &info);
        dvr_tf_default(scene, tfd);
        demo_scene_tf(tfdemo);
        for (s = 0; s < 2; s++) {
            double t[4][64];
            dvr_render_stats st;
            dvr_render_desc rd;
            dvr_image im;
            float *rgba = (float *)malloc(500 * 500 * 4 * sizeof(float));
            memset(&rd, 0, sizeof rd);
            rd.view.rotate[0] = -90;
            rd.view.rotate[1] = -10;
            rd.view.scale = scales[s];
            rd.tf.points = i == 3 ? tfdemo : tfd;
            rd.tf.point_count = i == 3 ? DEMO_SCENE_TF_POINT_COUNT : DVR_TF_DEFAULT_POINT_COUNT;
            im.width = 500; im.height = 500; im.rgba = rgba;
            dvr_render(scene, &rd, &im, &st, &err);          /* warm-up */
            for (r = 0; r < runs && r < 64; r++) {
                if (dvr_render(scene, &rd, &im, &st, &err) != DVR_OK) {
                    fprintf(stderr, "dvr_bench: %s: %s\n", sets[i].name, err.message);
                    return 1;
                }
                t[0][r] = st.seconds_transform;
                t[1][r] = st.seconds_ybuckets;
                t[2][r] = st.seconds_scanlines;
                t[3][r] = st.seconds_total;
            }
            {
                int n = r;
                double tr = median(t[0], n), yb = median(t[1], n), sc = median(t[2], n), to = median(t[3], n);
                double fps = st.fragments / to / 1e6;
                printf("%-26s %5.2f %9.4f %9.4f %9.4f %9.4f %10llu %9.1f %11zu\n", sets[i].name,
                       scales[s], tr, yb, sc, to, (unsigned long long)st.fragments, fps, st.peak_bytes);
                fprintf(md, "| %s | %llu | %.2f | %.4f | %.4f | %.4f | %.4f | %llu | %llu | %.1f | %zu |\n",
                        sets[i].name, (unsigned long long)info.vertex_count, scales[s], tr, yb, sc, to,
                        (unsigned long long)st.polygons_in_ybuckets, (unsigned long long)st.fragments,
                        fps, st.peak_bytes);
                fprintf(csv, "\"%s\",%llu,%.2f,1,%.6f,%.6f,%.6f,%.6f,%llu,%llu,%llu,%.0f,%zu\n",
                        sets[i].name, (unsigned long long)info.vertex_count, scales[s], tr, yb, sc, to,
                        (unsigned long long)st.polygons_total, (unsigned long long)st.polygons_in_ybuckets,
                        (unsigned long long)st.fragments, st.fragments / to, st.peak_bytes);
            }
            free(rgba);
        }
        dvr_scene_destroy(scene);
    }
    fprintf(md, "\nFor comparison, paper Figure 6 (one 150 MHz SGI Onyx processor): blunt fin 19.4 s "
                "at scale 1 and 51.4 s at scale 5.\n");
    fclose(md);
    fclose(csv);
    printf("wrote %s/results.md and %s/results.csv\n", out, out);
    snprintf(path, sizeof path, "%s/results.md", out);
    if (splice_readme("README.md", path)) printf("updated the benchmark table in README.md\n");
    for (i = 0; i < 3; i++) {
        dvr_plot3d_free(sets[i].xyz);
        dvr_plot3d_free(sets[i].q);
        free(sets[i].scalar);
    }
    if (sets[3].ok) demo_scene_free(&sets[3].demo);
    return 0;
}
