/* dvr_accuracy - how accurate dvr's segment rules and transforms are, and
   what they cost: the measurements and charts behind `make chart`.

   1. Segment rules (accuracy.svg). Each scene is rendered by dvr with
      every segment rule (average, exact, table) and compared with the
      converged reference: tools/raycast_ref.h's ref_render_rule(...,
      REF_RULE_CONVERGED, ...), a double-precision ray caster that
      integrates every segment's emission-absorption integral by adaptive
      quadrature (~1e-13 per segment), at the same resolution and view.
      Error: RMSE and maximum over the premultiplied RGBA channels of all
      pixels; time: the median of dvr_render_stats.seconds_total over
      several single-thread renders. Early ray termination is off
      (transparency_epsilon < 0) so that it adds no error of its own.
      Scenes: the blunt fin (density) with dvr's default TF, the blunt fin
      with a sharp TF (zero but for a peak 1% of the range wide, between
      the values of most cells), and an analytic shell (built here, needs
      no data: a coarse warped grid, scalar = distance from the centre,
      the same kind of peak). A rule dvr does not implement yet
      (DVR_ERROR_UNSUPPORTED) is skipped with a note.
   2. Transforms (transform.svg). A boundary-layer block (geometric
      stretching off a wall, cell sizes from the wall spacing to ~1/10 of
      the block; the TF makes the 10 wall spacings next to the wall nearly
      opaque whatever the spacing, so the thinnest cells carry the image),
      rendered in perspective with DVR_TRANSFORM_STANDARD and
      DVR_TRANSFORM_STABLE_FLOAT (both in float) against
      DVR_TRANSFORM_STABLE (set up in double): moved away from the origin
      (offset 1 .. 1e5 block sizes, wall spacing 1e-3), and with the wall
      spacing going from 1e-2 to 1e-6 of the block (offsets 1 and 1000).
      The double set-up is itself checked against ref_render.
   3. Previews (on accuracy.svg with the rules). At section 1's largest
      size, in its loop so that the same converged reference serves, each
      scene is rendered with the exact rule (dvr's default) as a preview
      (dvr_render_desc.preview, preview_error = e, preview_box_pixels 0 =
      128): DVR_PREVIEW_MIXED (every node whose model error is below e
      times the scalar range drawn by its trilinear model, the rest in
      full detail) at e = 0.3, 0.1, 0.03, 0.01, 0.003, and
      DVR_PREVIEW_MODELS (the paper's: the leaves by their models too) at
      e = 0.1 and 0.01. Time and error as for the rules, and the nodes
      drawn by a model and the boxes drawn for them (nodes_modelled,
      model_boxes). Mixed at e = 0 is the full render, i.e. the exact
      rule's point, so the sweep shows what each step of e buys against
      it. A scene dvr refuses to preview is noted and the rules still
      written.

   Writes accuracy.csv (table "accuracy", "preview" with rule = the mode
   and parameter = e, and "transform"), accuracy.md, accuracy.svg and
   transform.svg into the output directory (default tools/bench).

   usage: dvr_accuracy [--quick] [--runs N] [--data DIR] [--out DIR] [--images DIR]
     --quick       smaller images (48, 96 pixels a side; 64 for the
                   transforms), 3 runs, 5 wall spacings: checks that it works
     --runs N      renders per timing (default 7; the median is kept)
     --data DIR    the data sets (default ../shared/data); the blunt fin
                   is skipped with a note when absent
     --out DIR     where the CSV, Markdown and SVG go (default tools/bench)
     --images DIR  also write the images behind the numbers as PPM

   cc -std=c99 -O2 -Wall -Wextra -Wpedantic -D_POSIX_C_SOURCE=200809L -I. -Itools \
      tools/dvr_accuracy.c -o build/dvr_accuracy -lm -lpthread */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "dvr_io.h"
#include "raycast_ref.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_RES 4
#define NRULES 3

static const char *rule_name[NRULES] = { "average", "exact", "table" };
static const dvr_segment_rule rule_enum[NRULES] = { DVR_SEGMENT_RULE_AVERAGE, DVR_SEGMENT_RULE_EXACT,
                                                    DVR_SEGMENT_RULE_TABLE };

/* The preview sweep (item 3): mode and acceptable error of each point, the
   mixed previews from coarse to fine, then the paper's (models only). */
#define NPREVIEW 10
static const dvr_preview preview_mode[NPREVIEW] = { DVR_PREVIEW_MIXED, DVR_PREVIEW_MIXED, DVR_PREVIEW_MIXED,
                                                    DVR_PREVIEW_MIXED, DVR_PREVIEW_MIXED, DVR_PREVIEW_MODELS,
                                                    DVR_PREVIEW_MODELS, DVR_PREVIEW_MIXED, DVR_PREVIEW_MIXED,
                                                    DVR_PREVIEW_MIXED };
static const dvr_preview_measure preview_measure[NPREVIEW] = {
    DVR_PREVIEW_SCALAR, DVR_PREVIEW_SCALAR, DVR_PREVIEW_SCALAR, DVR_PREVIEW_SCALAR, DVR_PREVIEW_SCALAR,
    DVR_PREVIEW_SCALAR, DVR_PREVIEW_SCALAR, DVR_PREVIEW_OPTICAL, DVR_PREVIEW_OPTICAL, DVR_PREVIEW_OPTICAL
};
static const double preview_err[NPREVIEW] = { 0.3, 0.1, 0.03, 0.01, 0.003, 0.1, 0.01, 0.1, 0.01, 0.001 };

/* The series a sweep point belongs to: 0 mixed, 1 models (both with the
   scalar measure), 2 mixed with the optical measure. */
static int preview_kind(int k)
{
    return preview_measure[k] == DVR_PREVIEW_OPTICAL ? 2 : preview_mode[k] == DVR_PREVIEW_MODELS ? 1 : 0;
}

static const char *preview_name_k(int k)
{
    static const char *names[3] = { "mixed", "models", "mixed-optical" };
    return names[preview_kind(k)];
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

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

static void *xcalloc(size_t n, size_t size)
{
    void *p = calloc(n ? n : 1, size);
    if (!p) {
        fprintf(stderr, "dvr_accuracy: out of memory\n");
        exit(2);
    }
    return p;
}

/* RMSE and maximum of |a - b| over n values */
static void image_error(const float *a, const double *b, size_t n, double *rmse, double *maxe)
{
    size_t i;
    double q = 0, m = 0;
    for (i = 0; i < n; i++) {
        double d = fabs((double)a[i] - b[i]);
        if (!(d <= m)) m = d != d ? HUGE_VAL : d;
        q += d * d;
    }
    *rmse = sqrt(q / (double)n);
    *maxe = m;
}

static void image_error_f(const float *a, const float *b, size_t n, double *rmse, double *maxe)
{
    size_t i;
    double q = 0, m = 0;
    for (i = 0; i < n; i++) {
        double d = fabs((double)a[i] - (double)b[i]);
        if (!(d <= m)) m = d != d ? HUGE_VAL : d;
        q += d * d;
    }
    *rmse = sqrt(q / (double)n);
    *maxe = m;
}

/* The render the measurements use: one thread and no early termination
   (so that neither adds error or noise of its own), no preview. */
static void render_desc_init(dvr_render_desc *rd, const dvr_view *view, const dvr_tf_point *tf, size_t ntf,
                             dvr_segment_rule rule)
{
    memset(rd, 0, sizeof *rd);
    rd->view = *view;
    rd->tf.points = tf;
    rd->tf.point_count = ntf;
    rd->segment_rule = rule;
    rd->transparency_epsilon = -1;
    rd->thread_count = 1;
}

/* Renders `runs` times as rd says; the median seconds_total, and (st, may
   be NULL) the last render's stats, the same in every run but the times. */
static dvr_result render_runs(const dvr_scene *sc, const dvr_render_desc *rd, int W, int H, int runs, float *img,
                              double *seconds, dvr_render_stats *st_out, char *msg, size_t msglen)
{
    dvr_image im;
    dvr_render_stats st;
    dvr_error err;
    double t[64];
    int r;
    im.width = W;
    im.height = H;
    im.rgba = img;
    if (runs > 64) runs = 64;
    if (runs < 1) runs = 1;
    for (r = 0; r < runs; r++) {
        dvr_result rc = dvr_render(sc, rd, &im, &st, &err);
        if (rc != DVR_OK) {
            snprintf(msg, msglen, "%.200s", err.message);
            return rc;
        }
        t[r] = st.seconds_total;
    }
    *seconds = median(t, runs);
    if (st_out) *st_out = st;
    return DVR_OK;
}

/* The full render with one segment rule, as above. */
static dvr_result render(const dvr_scene *sc, const dvr_view *view, const dvr_tf_point *tf, size_t ntf,
                         dvr_segment_rule rule, int W, int H, int runs, float *img, double *seconds,
                         char *msg, size_t msglen)
{
    dvr_render_desc rd;
    render_desc_init(&rd, view, tf, ntf, rule);
    return render_runs(sc, &rd, W, H, runs, img, seconds, NULL, msg, msglen);
}

/* --images DIR: the images behind the numbers, as PPM over white */
static const char *images_dir;

static void write_ppm(const char *name, const float *f, const double *d, int W, int H)
{
    char path[1200];
    FILE *o;
    int x, y, c;
    if (!images_dir) return;
    snprintf(path, sizeof path, "%s/%s.ppm", images_dir, name);
    o = fopen(path, "wb");
    if (!o) {
        fprintf(stderr, "dvr_accuracy: cannot write %s\n", path);
        return;
    }
    fprintf(o, "P6\n%d %d\n255\n", W, H);
    for (y = H - 1; y >= 0; y--)
        for (x = 0; x < W; x++) {
            size_t p = 4 * ((size_t)y * W + x);
            double a = f ? f[p + 3] : d[p + 3];
            for (c = 0; c < 3; c++) {
                double v = (f ? f[p + c] : d[p + c]) + (1 - a);
                int b = (int)(v * 255 + 0.5);
                fputc(b < 0 ? 0 : b > 255 ? 255 : b, o);
            }
        }
    fclose(o);
}

/* ---- scenes --------------------------------------------------------------- */

typedef struct scene {
    const char *key;             /* short name for the CSV */
    const char *title;           /* for the chart */
    dvr_grid grid;
    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT > 8 ? DVR_TF_DEFAULT_POINT_COUNT : 8];
    size_t ntf;
    dvr_view view;
    int ok;
    char note[256];
    void *mem[4];                /* owned arrays */
} scene;

static void scene_free(scene *s)
{
    int i;
    for (i = 0; i < 4; i++) free(s->mem[i]);
    memset(s->mem, 0, sizeof s->mem);
}

static dvr_plot3d *bf_xyz, *bf_q;

/* The blunt fin's density as a grid (shared by the two blunt fin scenes). */
static int load_bluntfin(const char *dir, dvr_grid *g, void **scalar, double range[2], char *note,
                         size_t notelen)
{
    char p1[1024], p2[1024];
    dvr_error err;
    const dvr_plot3d_block *k;
    size_t real, i;
    snprintf(p1, sizeof p1, "%s/bluntfin/bluntfinxyz.bin", dir);
    snprintf(p2, sizeof p2, "%s/bluntfin/bluntfinq.bin", dir);
    if (!bf_xyz && (dvr_plot3d_read(p1, DVR_PLOT3D_XYZ, NULL, &bf_xyz, &err) != DVR_OK ||
                    dvr_plot3d_read(p2, DVR_PLOT3D_Q, NULL, &bf_q, &err) != DVR_OK)) {
        snprintf(note, notelen, "blunt fin skipped: %.200s", err.message);
        return 0;
    }
    k = &bf_xyz->blocks[0];
    real = k->type == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float);
    *scalar = xcalloc(k->point_count, real);
    if (dvr_plot3d_derive(bf_q, 0, DVR_P3D_DENSITY, 0, k->type, *scalar, &err) != DVR_OK
        || dvr_plot3d_grid(bf_xyz, 0, *scalar, k->type, g, &err) != DVR_OK) {
        snprintf(note, notelen, "blunt fin skipped: %.200s", err.message);
        return 0;
    }
    range[0] = HUGE_VAL;
    range[1] = -HUGE_VAL;
    for (i = 0; i < k->point_count; i++) {
        double v = k->type == DVR_TYPE_FLOAT64 ? ((const double *)*scalar)[i]
                                               : (double)((const float *)*scalar)[i];
        if (v < range[0]) range[0] = v;
        if (v > range[1]) range[1] = v;
    }
    return 1;
}

/* A TF that is zero except a triangular peak of extinction tau at value
   `at`, `width` wide at its base, constant colour. */
static size_t peak_tf(dvr_tf_point *tf, double lo, double hi, double at, double width, double tau,
                      const double rgb[3])
{
    double v[5];
    int i;
    v[0] = lo;
    v[1] = at - 0.5 * width;
    v[2] = at;
    v[3] = at + 0.5 * width;
    v[4] = hi;
    for (i = 0; i < 5; i++) {
        tf[i].value = v[i];
        tf[i].r = rgb[0];
        tf[i].g = rgb[1];
        tf[i].b = rgb[2];
        tf[i].tau = i == 2 ? tau : 0;
    }
    return 5;
}

static void scene_bluntfin(scene *s, const char *dir, int peak)
{
    static const double orange[3] = { 1.0, 0.55, 0.1 };
    double range[2];
    memset(s, 0, sizeof *s);
    s->key = peak ? "bluntfin-peak" : "bluntfin";
    s->title = peak ? "blunt fin, sharp TF (peak 1% wide)" : "blunt fin, default TF";
    if (!load_bluntfin(dir, &s->grid, &s->mem[0], range, s->note, sizeof s->note)) return;
    s->view.rotate[0] = -90;
    s->view.rotate[1] = -10;
    s->view.scale = 1.0;
    if (peak) {
        /* density 1.5: the bow shock and the fin's shock layer, crossed by
           most cells in one step (the range is 0.19 .. 4.98) */
        s->ntf = peak_tf(s->tf, range[0], range[1], 1.5, 0.01 * (range[1] - range[0]), 8.0, orange);
    } else {
        dvr_scene *sc;
        dvr_scene_desc d;
        dvr_error err;
        memset(&d, 0, sizeof d);
        d.grids = &s->grid;
        d.grid_count = 1;
        if (dvr_scene_create(&d, &sc, &err) != DVR_OK) {
            snprintf(s->note, sizeof s->note, "blunt fin skipped: %.200s", err.message);
            return;
        }
        dvr_tf_default(sc, s->tf);
        s->ntf = DVR_TF_DEFAULT_POINT_COUNT;
        dvr_scene_destroy(sc);
    }
    s->ok = 1;
}

/* A coarse 13^3 curvilinear grid over [-1, 1]^3, warped by a smooth
   displacement, scalar = distance from the centre; the TF a peak at
   r = 0.62, 1% of the range wide: a thin spherical shell inside cells a
   hundred times thicker. */
static void scene_shell(scene *s)
{
    enum { N = 13 };
    static const double teal[3] = { 0.1, 0.6, 0.9 };
    double *x, *y, *z, *v, vmax = 0;
    int i, j, k;
    memset(s, 0, sizeof *s);
    s->key = "shell-peak";
    s->title = "analytic shell, sharp TF (peak 1% wide)";
    x = (double *)xcalloc(N * N * N, sizeof *x);
    y = (double *)xcalloc(N * N * N, sizeof *y);
    z = (double *)xcalloc(N * N * N, sizeof *z);
    v = (double *)xcalloc(N * N * N, sizeof *v);
    s->mem[0] = x;
    s->mem[1] = y;
    s->mem[2] = z;
    s->mem[3] = v;
    for (k = 0; k < N; k++)
        for (j = 0; j < N; j++)
            for (i = 0; i < N; i++) {
                size_t p = (size_t)i + N * ((size_t)j + N * (size_t)k);
                double a = -1 + 2.0 * i / (N - 1), b = -1 + 2.0 * j / (N - 1), c = -1 + 2.0 * k / (N - 1);
                x[p] = a + 0.04 * sin(3.1 * b + 1.3 * c);
                y[p] = b + 0.04 * sin(2.7 * c + 0.7 * a);
                z[p] = c + 0.04 * sin(2.3 * a + 1.9 * b);
                v[p] = sqrt(x[p] * x[p] + y[p] * y[p] + z[p] * z[p]);
                if (v[p] > vmax) vmax = v[p];
            }
    s->grid.kind = DVR_GRID_CURVILINEAR;
    s->grid.type = DVR_TYPE_FLOAT64;
    s->grid.ni = s->grid.nj = s->grid.nk = N;
    s->grid.x = x;
    s->grid.y = y;
    s->grid.z = z;
    s->grid.scalar = v;
    s->ntf = peak_tf(s->tf, 0, vmax, 0.62, 0.01 * vmax, 60.0, teal);
    s->view.rotate[0] = 25;
    s->view.rotate[1] = -35;
    s->view.rotate[2] = 5;
    s->view.scale = 1.5;
    s->ok = 1;
}

/* ---- results -------------------------------------------------------------- */

typedef struct acc_point {
    int have;
    double seconds, rmse, maxe;
} acc_point;

typedef struct acc_result {
    int res[MAX_RES];
    int nres;
    acc_point rule[MAX_RES][NRULES];
    acc_point ref_avg[MAX_RES];  /* ref_render (average rule) vs converged */
    double ref_seconds[MAX_RES]; /* the converged reference */
    double dvr_vs_ref_avg[MAX_RES];  /* max |dvr average - ref average| */
    char unsupported[NRULES][160];
    /* previews, at the largest size (res[nres - 1]), exact rule */
    acc_point preview[NPREVIEW];
    uint64_t preview_nodes[NPREVIEW];    /* dvr_render_stats.nodes_modelled */
    uint64_t preview_boxes[NPREVIEW];    /*                  .model_boxes */
    uint64_t tree_nodes;                 /* the scene's k-d tree */
    double model_error_max;              /* the largest node error / scalar range */
    char preview_note[200];              /* why the previews were not measured */
} acc_result;

/* Item 3: the preview sweep of one scene at W x H, timed like the rules
   and compared with the same converged reference (ref). The rule is the
   exact one, dvr's default, so a preview's error is the models' alone and
   its point sits next to the exact rule's. img: scratch, W x H. */
static void preview_sweep(const scene *s, const dvr_scene *sc, acc_result *A, int W, int H, int runs,
                          const double *ref, float *img)
{
    size_t n = (size_t)W * H * 4;
    dvr_scene_info info;
    double range;
    int k;
    dvr_scene_build_hierarchy(sc, NULL);     /* built before the timing (else the first preview builds it) */
    dvr_scene_get_info(sc, &info);
    range = info.scalar_range[1] - info.scalar_range[0];
    A->tree_nodes = info.kdtree_nodes;
    A->model_error_max = range > 0 ? info.model_error_max / range : info.model_error_max;
    for (k = 0; k < NPREVIEW; k++) {
        dvr_render_desc rd;
        dvr_render_stats st;
        acc_point *P = &A->preview[k];
        char msg[256];
        dvr_result rc;
        render_desc_init(&rd, &s->view, s->tf, s->ntf, DVR_SEGMENT_RULE_EXACT);
        rd.preview = preview_mode[k];
        rd.preview_error = preview_err[k];
        rd.preview_measure = preview_measure[k];
        rc = render_runs(sc, &rd, W, H, runs, img, &P->seconds, &st, msg, sizeof msg);
        if (rc != DVR_OK) {
            /* not fatal: the rules' numbers still stand */
            snprintf(A->preview_note, sizeof A->preview_note, "previews not measured: %.160s", msg);
            printf("%-14s %4dx%-4d preview: %s\n", s->key, W, H, A->preview_note);
            for (k = 0; k < NPREVIEW; k++) A->preview[k].have = 0;
            return;
        }
        image_error(img, ref, n, &P->rmse, &P->maxe);
        P->have = 1;
        A->preview_nodes[k] = st.nodes_modelled;
        A->preview_boxes[k] = st.model_boxes;
        {
            char name[64];
            snprintf(name, sizeof name, "%s-preview-%s-%g", s->key, preview_name_k(k), preview_err[k]);
            write_ppm(name, img, NULL, W, H);
        }
        printf("%-14s %4dx%-4d preview %-6s e %-5g: %.4f s  RMSE %.3g  max %.3g  (%llu of %llu nodes by "
               "their model, %llu boxes)\n", s->key, W, H, preview_name_k(k), preview_err[k],
               P->seconds, P->rmse, P->maxe, (unsigned long long)st.nodes_modelled,
               (unsigned long long)A->tree_nodes, (unsigned long long)st.model_boxes);
    }
}

#define TR_OFFSETS 6
#define TR_SPACINGS 9
typedef struct tr_point {
    double seconds, rmse, maxe;
} tr_point;

typedef struct tr_result {
    int res;
    double offsets[TR_OFFSETS];
    tr_point off_std[TR_OFFSETS], off_sf[TR_OFFSETS], off_ref[TR_OFFSETS];
    double spacings[TR_SPACINGS];
    double sp_offsets[2];
    tr_point sp_std[2][TR_SPACINGS], sp_sf[2][TR_SPACINGS], sp_ref[2][TR_SPACINGS];
    int nsp;
} tr_result;

/* ---- SVG charts ----------------------------------------------------------- */

typedef struct series {
    const char *label;
    const char *color;
    int marker;                  /* 0 circle, 1 square, 2 triangle, 3 diamond */
    int hollow;
    int dashed;
    int label_above;             /* point labels above the markers (for a series that
                                    runs across, whose neighbours sit left and right) */
    int n;
    double x[16], y[16];
    char ptlabel[16][32];
} series;

typedef struct panel {
    char title[128];
    const char *xlabel, *ylabel;
    series s[8];
    int ns;
    char empty_note[160];        /* shown when the panel has no points */
} panel;

static void svg_escape(FILE *f, const char *t)
{
    for (; *t; t++) {
        if (*t == '&') fputs("&amp;", f);
        else if (*t == '<') fputs("&lt;", f);
        else if (*t == '>') fputs("&gt;", f);
        else fputc(*t, f);
    }
}

static void svg_text(FILE *f, double x, double y, const char *anchor, double size, const char *color,
                     const char *weight, const char *t)
{
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"%s\" font-size=\"%.1f\" fill=\"%s\"%s%s%s>",
            x, y, anchor, size, color, weight ? " font-weight=\"" : "", weight ? weight : "",
            weight ? "\"" : "");
    svg_escape(f, t);
    fputs("</text>\n", f);
}

/* "10" with the exponent raised, as two plain <text>s (no tspan shifts,
   which some renderers ignore). anchor: 'm' centred on x, 'e' ending at x. */
static void svg_pow10(FILE *f, double x, double y, char anchor, int e)
{
    char ex[16];
    double wbase = 13.5, wexp;
    if (e == 0 || e == 1) {
        svg_text(f, x, y, anchor == 'm' ? "middle" : "end", 11, "#222", NULL, e ? "10" : "1");
        return;
    }
    snprintf(ex, sizeof ex, "%d", e);
    wexp = 5.2 * (double)strlen(ex);
    if (anchor == 'm') x -= 0.5 * (wbase + wexp);
    else x -= wbase + wexp;
    svg_text(f, x, y, "start", 11, "#222", NULL, "10");
    svg_text(f, x + wbase, y - 5, "start", 8.5, "#222", NULL, ex);
}

static void svg_marker(FILE *f, double x, double y, int marker, const char *color, int hollow)
{
    const char *fill = hollow ? "white" : color;
    switch (marker) {
    case 1:
        fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"8\" height=\"8\" fill=\"%s\" stroke=\"%s\" "
                   "stroke-width=\"1.5\"/>\n", x - 4, y - 4, fill, color);
        break;
    case 2:
        fprintf(f, "<path d=\"M%.1f,%.1f L%.1f,%.1f L%.1f,%.1f Z\" fill=\"%s\" stroke=\"%s\" "
                   "stroke-width=\"1.5\"/>\n", x, y - 5.5, x + 5, y + 4, x - 5, y + 4, fill, color);
        break;
    case 3:
        fprintf(f, "<path d=\"M%.1f,%.1f L%.1f,%.1f L%.1f,%.1f L%.1f,%.1f Z\" fill=\"%s\" "
                   "stroke=\"%s\" stroke-width=\"1.5\"/>\n", x, y - 5.5, x + 5.5, y, x, y + 5.5, x - 5.5, y,
                fill, color);
        break;
    default:
        fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4.2\" fill=\"%s\" stroke=\"%s\" "
                   "stroke-width=\"1.5\"/>\n", x, y, fill, color);
    }
}

/* A log axis over [vmin, vmax] (data, > 0): padded, then either whole
   decades (fine = 0, when the data span 3 decades or more) or 1-2-5 steps
   (fine = 1). lo, hi: log10 of the ends. */
static void log_range(double vmin, double vmax, double *lo, double *hi, int *fine)
{
    static const double m[3] = { 1, 2, 5 };
    double a = vmin / 1.25, b = vmax * 1.25;
    int k, i;
    if (!(vmin > 0) || !(vmax >= vmin)) {
        *lo = -3;
        *hi = 0;
        *fine = 0;
        return;
    }
    if (b / a >= 1000) {         /* ends on half decades, labels on decades */
        *lo = 0.5 * floor(2 * log10(vmin / 3.5));
        *hi = 0.5 * ceil(2 * log10(vmax * 1.8));
        *fine = 0;
        return;
    }
    *fine = 1;
    *lo = floor(log10(a));
    for (k = (int)floor(log10(a)); k >= (int)floor(log10(a)) - 1; k--)
        for (i = 2; i >= 0; i--)
            if (m[i] * pow(10.0, k) <= a) {
                *lo = log10(m[i] * pow(10.0, k));
                goto found_lo;
            }
found_lo:
    *hi = ceil(log10(b));
    for (k = (int)floor(log10(b)); k <= (int)floor(log10(b)) + 1; k++)
        for (i = 0; i < 3; i++)
            if (m[i] * pow(10.0, k) >= b) {
                *hi = log10(m[i] * pow(10.0, k));
                goto found_hi;
            }
found_hi:
    if (*hi - *lo < 0.5) *hi = *lo + 0.5;
}

/* Ticks and labels of one log axis; horizontal: along the bottom edge y0
   from x0 to x1; else along the left edge x0 from y0 (bottom) to y1. */
static void svg_log_axis(FILE *f, int horizontal, double lo, double hi, int fine, double x0, double x1,
                         double y0, double y1)
{
    int e, m;
    double span = hi - lo;
    int step = !fine && span > 8 ? 2 : 1;
    for (e = (int)floor(lo) - 1; e <= (int)ceil(hi); e++)
        for (m = 1; m < 10; m++) {
            double v = e + log10((double)m), P;
            int major = m == 1 || (fine && (m == 2 || m == 5));
            if (v < lo - 1e-9 || v > hi + 1e-9) continue;
            if (!major && !fine && span > 7) continue;
            P = horizontal ? x0 + (v - lo) / span * (x1 - x0) : y0 - (v - lo) / span * (y0 - y1);
            if (horizontal) {
                if (major && v > lo + 1e-9 && v < hi - 1e-9)
                    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#e6e6e6\" "
                               "stroke-width=\"1\"/>\n", P, y0, P, y1);
                fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#444\" "
                           "stroke-width=\"%s\"/>\n", P, y0, P, y0 - (major ? 6 : 3), major ? "1" : "0.8");
            } else {
                if (major && v > lo + 1e-9 && v < hi - 1e-9)
                    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#e6e6e6\" "
                               "stroke-width=\"1\"/>\n", x0, P, x1, P);
                fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#444\" "
                           "stroke-width=\"%s\"/>\n", x0, P, x0 + (major ? 6 : 3), P, major ? "1" : "0.8");
            }
            if (!major) continue;
            if (fine) {
                char t[32];
                snprintf(t, sizeof t, "%g", (double)m * pow(10.0, e));
                if (horizontal) svg_text(f, P, y0 + 16, "middle", 11, "#222", NULL, t);
                else svg_text(f, x0 - 5, P + 4, "end", 11, "#222", NULL, t);
            } else if ((e - (int)lo) % step == 0) {
                if (horizontal) svg_pow10(f, P, y0 + 17, 'm', e);
                else svg_pow10(f, x0 - 5, P + 4, 'e', e);
            }
        }
}

/* A log-log panel at (px, py), w x h including its margins. Values <= 0 are
   drawn at the bottom / left edge (and said so by the caller). Point
   labels go right of the marker for even series (left where the panel
   ends), left for odd ones, or above it (label_above). */
static void svg_panel(FILE *f, const panel *p, double px, double py, double w, double h)
{
    const double ml = 62, mr = 16, mt = 26, mb = 44;
    double x0 = px + ml, x1 = px + w - mr, y0 = py + h - mb, y1 = py + mt;
    double vx0 = HUGE_VAL, vx1 = -HUGE_VAL, vy0 = HUGE_VAL, vy1 = -HUGE_VAL, lx0, lx1, ly0, ly1;
    int i, k, any = 0, fx, fy;
    for (i = 0; i < p->ns; i++)
        for (k = 0; k < p->s[i].n; k++) {
            double a = p->s[i].x[k], b = p->s[i].y[k];
            if (a > 0) { if (a < vx0) vx0 = a; if (a > vx1) vx1 = a; }
            if (b > 0) { if (b < vy0) vy0 = b; if (b > vy1) vy1 = b; }
            any = 1;
        }
    log_range(vx0, vx1, &lx0, &lx1, &fx);
    log_range(vy0, vy1, &ly0, &ly1, &fy);
#define SX(v) (x0 + ((v) - lx0) / (lx1 - lx0) * (x1 - x0))
#define SY(v) (y0 - ((v) - ly0) / (ly1 - ly0) * (y0 - y1))
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"white\" stroke=\"none\"/>\n",
            x0, y1, x1 - x0, y0 - y1);
    svg_log_axis(f, 1, lx0, lx1, fx, x0, x1, y0, y1);
    svg_log_axis(f, 0, ly0, ly1, fy, x0, x1, y0, y1);
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"#444\" "
               "stroke-width=\"1\"/>\n", x0, y1, x1 - x0, y0 - y1);
    svg_text(f, 0.5 * (x0 + x1), py + 16, "middle", 12.5, "#111", "bold", p->title);
    svg_text(f, 0.5 * (x0 + x1), y0 + 36, "middle", 11.5, "#222", NULL, p->xlabel);
    fprintf(f, "<text x=\"0\" y=\"0\" text-anchor=\"middle\" font-size=\"11.5\" fill=\"#222\" "
               "transform=\"translate(%.1f,%.1f) rotate(-90)\">", px + 14, 0.5 * (y0 + y1));
    svg_escape(f, p->ylabel);
    fputs("</text>\n", f);
    if (!any && p->empty_note[0])
        svg_text(f, 0.5 * (x0 + x1), 0.5 * (y0 + y1), "middle", 11, "#777", NULL, p->empty_note);
    for (i = 0; i < p->ns; i++) {
        const series *s = &p->s[i];
        if (s->n > 1) {
            fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.8\"%s points=\"", s->color,
                    s->dashed ? " stroke-dasharray=\"6,4\"" : "");
            for (k = 0; k < s->n; k++) {
                double a = s->x[k] > 0 ? log10(s->x[k]) : lx0, b = s->y[k] > 0 ? log10(s->y[k]) : ly0;
                fprintf(f, "%.1f,%.1f ", SX(a), SY(b));
            }
            fputs("\"/>\n", f);
        }
        for (k = 0; k < s->n; k++) {
            double a = s->x[k] > 0 ? log10(s->x[k]) : lx0, b = s->y[k] > 0 ? log10(s->y[k]) : ly0;
            svg_marker(f, SX(a), SY(b), s->marker, s->color, s->hollow);
            if (s->ptlabel[k][0]) {
                /* a label right of its marker that would leave the panel goes left */
                int right = i % 2 == 0 && SX(a) + 8 + 5.8 * (double)strlen(s->ptlabel[k]) <= px + w;
                if (s->label_above) svg_text(f, SX(a), SY(b) - 9, "middle", 10, s->color, NULL, s->ptlabel[k]);
                else if (right) svg_text(f, SX(a) + 8, SY(b) + 4, "start", 10, s->color, NULL, s->ptlabel[k]);
                else svg_text(f, SX(a) - 8, SY(b) + 4, "end", 10, s->color, NULL, s->ptlabel[k]);
            }
        }
    }
#undef SX
#undef SY
}

/* The legend of panel p's series, in rows at most maxw wide, centred on
   cx, from y down; returns the height used. */
static double svg_legend(FILE *f, const panel *p, double cx, double y, double maxw)
{
    int i = 0, rows = 0;
    while (i < p->ns) {
        int j = i, k;
        double total = 0, x;
        while (j < p->ns) {
            double wj = 40 + 6.3 * (double)strlen(p->s[j].label) + 18;
            if (j > i && total + wj > maxw) break;
            total += wj;
            j++;
        }
        x = cx - 0.5 * total;
        for (k = i; k < j; k++) {
            const series *s = &p->s[k];
            fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                       "stroke-width=\"1.8\"%s/>\n", x, y, x + 30, y, s->color,
                    s->dashed ? " stroke-dasharray=\"6,4\"" : "");
            svg_marker(f, x + 15, y, s->marker, s->color, s->hollow);
            svg_text(f, x + 36, y + 4, "start", 11.5, "#222", NULL, s->label);
            x += 40 + 6.3 * (double)strlen(s->label) + 18;
        }
        i = j;
        y += 18;
        rows++;
    }
    return 18.0 * rows;
}

/* Caption lines: split at '\n' */
static double svg_caption(FILE *f, double x, double y, const char *text)
{
    char line[400];
    const char *t = text;
    while (*t) {
        size_t n = strcspn(t, "\n");
        if (n >= sizeof line) n = sizeof line - 1;
        memcpy(line, t, n);
        line[n] = 0;
        svg_text(f, x, y, "start", 11, "#333", NULL, line);
        y += 15;
        t += n;
        if (*t == '\n') t++;
    }
    return y;
}

static int count_lines(const char *t)
{
    int n = 1;
    for (; *t; t++) n += *t == '\n';
    return n;
}

/* legend: one legend for the whole figure, under the panels; NULL: each
   panel's own series under it. */
static int svg_figure(const char *path, const char *title, const char *command, const char *caption,
                      const panel *p, int np, int cols, double pw, double ph, const panel *legend)
{
    FILE *f = fopen(path, "w");
    int rows = (np + cols - 1) / cols, i;
    double W = cols * pw + 20, top = 40, lh = 0, H;
    if (!f) {
        fprintf(stderr, "dvr_accuracy: cannot write %s\n", path);
        return 1;
    }
    /* legend height first (drawn into a scratch file to measure) */
    {
        FILE *null = fopen("/dev/null", "w");
        if (null) {
            if (legend) lh = svg_legend(null, legend, 0.5 * W, 0, W - 40);
            else
                for (i = 0; i < np; i++) {
                    double h = svg_legend(null, &p[i], 0, 0, pw - 20);
                    if (h > lh) lh = h;
                }
            fclose(null);
        } else {
            lh = 36;
        }
    }
    H = top + rows * ph + 8 + lh + 10 + 15.0 * count_lines(caption) + 8;
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
               "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
               "viewBox=\"0 0 %.0f %.0f\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n",
            W, H, W, H);
    fputs("<title>", f);
    svg_escape(f, title);
    fputs("</title>\n<desc>made by: ", f);
    svg_escape(f, command);
    fputs("\n", f);
    svg_escape(f, caption);
    fputs("</desc>\n", f);
    fprintf(f, "<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"white\"/>\n", W, H);
    svg_text(f, 0.5 * W, 24, "middle", 15, "#111", "bold", title);
    for (i = 0; i < np; i++)
        svg_panel(f, &p[i], 10 + (i % cols) * pw, top + (i / cols) * ph, pw, ph);
    if (legend) svg_legend(f, legend, 0.5 * W, top + rows * ph + 14, W - 40);
    else
        for (i = 0; i < np; i++)
            svg_legend(f, &p[i], 10 + (i % cols + 0.5) * pw + 23, top + rows * ph + 14, pw - 20);
    svg_caption(f, 16, top + rows * ph + 8 + lh + 16, caption);
    fputs("</svg>\n", f);
    fclose(f);
    return 0;
}

/* ---- the boundary-layer block --------------------------------------------- */

enum { BL_NI = 9, BL_NJ = 9, BL_NK = 48 };
static double bl_x[BL_NI * BL_NJ * BL_NK], bl_y[BL_NI * BL_NJ * BL_NK], bl_z[BL_NI * BL_NJ * BL_NK],
    bl_s[BL_NI * BL_NJ * BL_NK];

/* The unit block at (offset, offset, offset): k layers geometric from a
   wall spacing `h` (of the block) so that they fill it exactly; scalar =
   the distance from the wall. */
static void bl_build(double h, double offset, dvr_grid *g)
{
    double zk[BL_NK], lo = 1.0, hi = 2.0, r = 1.0;
    int i, j, k, it;
    /* ratio r: h (r^(NK-1) - 1) / (r - 1) = 1 */
    for (it = 0; it < 200; it++) {
        double sum = 0, hh = h;
        r = 0.5 * (lo + hi);
        for (k = 1; k < BL_NK; k++) { sum += hh; hh *= r; }
        if (sum > 1) hi = r; else lo = r;
    }
    zk[0] = 0;
    {
        double hh = h;
        for (k = 1; k < BL_NK; k++) { zk[k] = zk[k - 1] + hh; hh *= r; }
        for (k = 1; k < BL_NK; k++) zk[k] /= zk[BL_NK - 1];
    }
    for (k = 0; k < BL_NK; k++)
        for (j = 0; j < BL_NJ; j++)
            for (i = 0; i < BL_NI; i++) {
                size_t p = (size_t)i + BL_NI * ((size_t)j + BL_NJ * (size_t)k);
                bl_x[p] = offset + (double)i / (BL_NI - 1);
                bl_y[p] = offset + (double)j / (BL_NJ - 1);
                bl_z[p] = offset + zk[k];
                bl_s[p] = zk[k];
            }
    memset(g, 0, sizeof *g);
    g->kind = DVR_GRID_CURVILINEAR;
    g->type = DVR_TYPE_FLOAT64;
    g->ni = BL_NI;
    g->nj = BL_NJ;
    g->nk = BL_NK;
    g->x = bl_x;
    g->y = bl_y;
    g->z = bl_z;
    g->scalar = bl_s;
}

/* One configuration: the three transforms and the reference. */
static int bl_measure(double h, double offset, int res, tr_point *std, tr_point *sf, tr_point *ref)
{
    /* The wall layer (10 wall spacings thick, then a ramp over 10 more)
       has optical depth 1.5 across, whatever h: its thin cells carry the image,
       so their lengths matter; thin farther out, so the wall is seen
       through the block. */
    dvr_tf_point tf[4] = { { 0, 1, 0.2, 0.1, 0 }, { 0, 1, 0.6, 0.1, 0 }, { 0, 0.2, 1, 0.2, 1.5 },
                           { 1, 0.1, 0.2, 1, 0.5 } };
    dvr_grid g;
    dvr_scene *sc;
    dvr_scene_desc d;
    dvr_error err;
    dvr_view v;
    size_t n = (size_t)res * res * 4;
    float *a = (float *)xcalloc(n, sizeof(float)), *b = (float *)xcalloc(n, sizeof(float)),
          *c = (float *)xcalloc(n, sizeof(float));
    double *r = (double *)xcalloc(n, sizeof(double)), t0;
    char msg[256];
    int rc = 1;
    tf[0].tau = tf[1].tau = 0.1 / h;
    tf[1].value = 10 * h;
    tf[2].value = 20 * h;
    bl_build(h, offset, &g);
    memset(&d, 0, sizeof d);
    d.grids = &g;
    d.grid_count = 1;
    if (dvr_scene_create(&d, &sc, &err) != DVR_OK) {
        fprintf(stderr, "dvr_accuracy: boundary layer: %s\n", err.message);
        goto done;
    }
    memset(&v, 0, sizeof v);
    v.rotate[0] = 35;
    v.rotate[1] = 25;
    if (render(sc, &v, tf, 4, DVR_SEGMENT_RULE_AVERAGE, res, res, 1, a, &t0, msg, sizeof msg) != DVR_OK)
        goto fail;
    ref->seconds = t0;
    v.transform = DVR_TRANSFORM_STABLE_FLOAT;
    if (render(sc, &v, tf, 4, DVR_SEGMENT_RULE_AVERAGE, res, res, 1, b, &sf->seconds, msg, sizeof msg) != DVR_OK)
        goto fail;
    v.transform = DVR_TRANSFORM_STANDARD;
    if (render(sc, &v, tf, 4, DVR_SEGMENT_RULE_AVERAGE, res, res, 1, c, &std->seconds, msg, sizeof msg) != DVR_OK)
        goto fail;
    if (images_dir && (offset == 1e5 || (offset == 1000 && h == 1e-5))) {
        char name[64];
        snprintf(name, sizeof name, "transform-h%g-o%g-stable", h, offset);
        write_ppm(name, a, NULL, res, res);
        snprintf(name, sizeof name, "transform-h%g-o%g-stable_float", h, offset);
        write_ppm(name, b, NULL, res, res);
        snprintf(name, sizeof name, "transform-h%g-o%g-standard", h, offset);
        write_ppm(name, c, NULL, res, res);
    }
    image_error_f(b, a, n, &sf->rmse, &sf->maxe);
    image_error_f(c, a, n, &std->rmse, &std->maxe);
    v.transform = DVR_TRANSFORM_STABLE;
    if (ref_render(&g, 1, &v, tf, 4, res, res, r, msg, sizeof msg)) {
        fprintf(stderr, "dvr_accuracy: reference: %s\n", msg);
        dvr_scene_destroy(sc);
        goto done;
    }
    image_error(a, r, n, &ref->rmse, &ref->maxe);
    rc = 0;
    dvr_scene_destroy(sc);
    goto done;
fail:
    fprintf(stderr, "dvr_accuracy: boundary layer render: %s\n", msg);
    dvr_scene_destroy(sc);
done:
    free(a);
    free(b);
    free(c);
    free(r);
    return rc;
}

/* ---- main ------------------------------------------------------------------- */

static void fmt_g(char *buf, size_t n, double v)
{
    if (v != v) snprintf(buf, n, "n/a");
    else snprintf(buf, n, "%.3g", v);
}

int main(int argc, char **argv)
{
    const char *data = "../shared/data", *out = "tools/bench";
    int quick = 0, runs = 0, i, r, q, si;
    scene scenes[3];
    acc_result acc[3];
    tr_result tr;
    char command[1024], path[1200], cpu[160] = "unknown CPU";
    double t_start = now(), t_acc, t_tr, t_pv = 0;
    FILE *csv, *md;
    int any_unsupported[NRULES] = { 0, 0, 0 };

    command[0] = 0;
    for (i = 0; i < argc; i++) {
        const char *a = i == 0 ? "build/dvr_accuracy" : argv[i];
        if (strlen(command) + strlen(a) + 2 < sizeof command) {
            if (i) strcat(command, " ");
            strcat(command, a);
        }
    }
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc) runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--images") && i + 1 < argc) images_dir = argv[++i];
        else {
            fprintf(stderr, "usage: dvr_accuracy [--quick] [--runs N] [--data DIR] [--out DIR] [--images DIR]\n");
            return 2;
        }
    }
    if (runs <= 0) runs = quick ? 3 : 7;
    {
        FILE *f = fopen("/proc/cpuinfo", "r");
        char line[512];
        if (f) {
            while (fgets(line, sizeof line, f))
                if (!strncmp(line, "model name", 10)) {
                    const char *c = strchr(line, ':');
                    if (c) {
                        snprintf(cpu, sizeof cpu, "%s", c + 2);
                        cpu[strcspn(cpu, "\n")] = 0;
                    }
                    break;
                }
            fclose(f);
        }
    }

    /* 1. segment rules (and 3. the previews, in the same loop) */
    scene_bluntfin(&scenes[0], data, 0);
    scene_bluntfin(&scenes[1], data, 1);
    scene_shell(&scenes[2]);
    memset(acc, 0, sizeof acc);
    for (si = 0; si < 3; si++) {
        scene *s = &scenes[si];
        acc_result *A = &acc[si];
        dvr_scene *sc;
        dvr_scene_desc d;
        dvr_error err;
        static const int full[3] = { 100, 200, 400 }, fast[2] = { 48, 96 };
        A->nres = quick ? 2 : 3;
        for (r = 0; r < A->nres; r++) A->res[r] = quick ? fast[r] : full[r];
        if (!s->ok) {
            printf("%s\n", s->note);
            continue;
        }
        memset(&d, 0, sizeof d);
        d.grids = &s->grid;
        d.grid_count = 1;
        if (dvr_scene_create(&d, &sc, &err) != DVR_OK) {
            snprintf(s->note, sizeof s->note, "%s skipped: %.200s", s->key, err.message);
            printf("%s\n", s->note);
            s->ok = 0;
            continue;
        }
        for (r = 0; r < A->nres; r++) {
            int W = A->res[r], H = A->res[r];
            size_t n = (size_t)W * H * 4;
            double *ref = (double *)xcalloc(n, sizeof(double)), *refa = (double *)xcalloc(n, sizeof(double));
            float *img = (float *)xcalloc(n, sizeof(float));
            double t0;
            char msg[256];
            t0 = now();
            if (ref_render_rule(&s->grid, 1, &s->view, s->tf, s->ntf, W, H, REF_RULE_CONVERGED, ref, msg,
                                sizeof msg)) {
                fprintf(stderr, "dvr_accuracy: %s: reference: %s\n", s->key, msg);
                return 1;
            }
            A->ref_seconds[r] = now() - t0;
            if (r == A->nres - 1) {
                char name[64];
                snprintf(name, sizeof name, "%s-reference", s->key);
                write_ppm(name, NULL, ref, W, H);
            }
            t0 = now();
            if (ref_render_rule(&s->grid, 1, &s->view, s->tf, s->ntf, W, H, REF_RULE_AVERAGE, refa, msg,
                                sizeof msg)) {
                fprintf(stderr, "dvr_accuracy: %s: reference: %s\n", s->key, msg);
                return 1;
            }
            A->ref_avg[r].seconds = now() - t0;
            A->ref_avg[r].have = 1;
            {
                size_t m;
                double qq = 0, mm = 0;
                for (m = 0; m < n; m++) {
                    double dd = fabs(refa[m] - ref[m]);
                    if (dd > mm) mm = dd;
                    qq += dd * dd;
                }
                A->ref_avg[r].rmse = sqrt(qq / (double)n);
                A->ref_avg[r].maxe = mm;
            }
            printf("%-14s %4dx%-4d reference: converged %.2f s, average %.2f s (average vs converged: "
                   "RMSE %.3g, max %.3g)\n", s->key, W, H, A->ref_seconds[r], A->ref_avg[r].seconds,
                   A->ref_avg[r].rmse, A->ref_avg[r].maxe);
            for (q = 0; q < NRULES; q++) {
                acc_point *P = &A->rule[r][q];
                dvr_result rc = render(sc, &s->view, s->tf, s->ntf, rule_enum[q], W, H, runs, img,
                                       &P->seconds, msg, sizeof msg);
                if (rc == DVR_ERROR_UNSUPPORTED) {
                    snprintf(A->unsupported[q], sizeof A->unsupported[q], "%.150s", msg);
                    any_unsupported[q] = 1;
                    if (r == 0)
                        printf("%-14s           %-7s: skipped, dvr_render returned DVR_ERROR_UNSUPPORTED (%s)\n",
                               s->key, rule_name[q], msg);
                    continue;
                }
                if (rc != DVR_OK) {
                    fprintf(stderr, "dvr_accuracy: %s %s: %s\n", s->key, rule_name[q], msg);
                    return 1;
                }
                image_error(img, ref, n, &P->rmse, &P->maxe);
                P->have = 1;
                if (r == A->nres - 1) {
                    char name[64];
                    snprintf(name, sizeof name, "%s-%s", s->key, rule_name[q]);
                    write_ppm(name, img, NULL, W, H);
                }
                if (q == 0) {
                    double dummy;
                    image_error(img, refa, n, &dummy, &A->dvr_vs_ref_avg[r]);
                }
                printf("%-14s %4dx%-4d %-7s: %.4f s  RMSE %.3g  max %.3g\n", s->key, W, H, rule_name[q],
                       P->seconds, P->rmse, P->maxe);
            }
            /* 3. previews: here, at the largest size only, while its
               converged reference (the expensive part) is at hand */
            if (r == A->nres - 1) {
                t0 = now();
                preview_sweep(s, sc, A, W, H, runs, ref, img);
                t_pv += now() - t0;
            }
            free(ref);
            free(refa);
            free(img);
        }
        dvr_scene_destroy(sc);
    }
    t_acc = now() - t_start;

    /* 2. transforms */
    memset(&tr, 0, sizeof tr);
    tr.res = quick ? 64 : 128;
    for (i = 0; i < TR_OFFSETS; i++) {
        tr.offsets[i] = pow(10.0, i);
        if (bl_measure(1e-3, tr.offsets[i], tr.res, &tr.off_std[i], &tr.off_sf[i], &tr.off_ref[i])) return 1;
        printf("boundary layer, wall 1e-3, offset %-6g: standard max %.3g (RMSE %.3g), stable in float max "
               "%.3g (RMSE %.3g); stable (double) vs reference max %.3g\n", tr.offsets[i], tr.off_std[i].maxe,
               tr.off_std[i].rmse, tr.off_sf[i].maxe, tr.off_sf[i].rmse, tr.off_ref[i].maxe);
    }
    tr.nsp = quick ? 5 : TR_SPACINGS;
    tr.sp_offsets[0] = 1;
    tr.sp_offsets[1] = 1000;
    for (q = 0; q < 2; q++)
        for (i = 0; i < tr.nsp; i++) {
            tr.spacings[i] = quick ? pow(10.0, -2 - i) : pow(10.0, -2 - 0.5 * i);
            if (bl_measure(tr.spacings[i], tr.sp_offsets[q], tr.res, &tr.sp_std[q][i], &tr.sp_sf[q][i],
                           &tr.sp_ref[q][i]))
                return 1;
            printf("boundary layer, offset %-4g wall %-8.2g: standard max %.3g (RMSE %.3g), stable in float "
                   "max %.3g (RMSE %.3g); stable (double) vs reference max %.3g\n", tr.sp_offsets[q],
                   tr.spacings[i], tr.sp_std[q][i].maxe, tr.sp_std[q][i].rmse, tr.sp_sf[q][i].maxe,
                   tr.sp_sf[q][i].rmse, tr.sp_ref[q][i].maxe);
        }
    t_tr = now() - t_start - t_acc;

    /* ---- CSV ---- */
    snprintf(path, sizeof path, "%s/accuracy.csv", out);
    csv = fopen(path, "w");
    if (!csv) {
        fprintf(stderr, "dvr_accuracy: cannot write %s\n", path);
        return 1;
    }
    /* nodes_modelled, model_boxes: the preview rows' only (empty elsewhere) */
    fprintf(csv, "table,dataset,resolution,rule,parameter,seconds,rmse,max,nodes_modelled,model_boxes\n");
    for (si = 0; si < 3; si++) {
        if (!scenes[si].ok) continue;
        for (r = 0; r < acc[si].nres; r++) {
            int R = acc[si].res[r];
            fprintf(csv, "accuracy,%s,%dx%d,reference-converged,1,%.6g,0,0,,\n", scenes[si].key, R, R,
                    acc[si].ref_seconds[r]);
            fprintf(csv, "accuracy,%s,%dx%d,reference-average,1,%.6g,%.6g,%.6g,,\n", scenes[si].key, R, R,
                    acc[si].ref_avg[r].seconds, acc[si].ref_avg[r].rmse, acc[si].ref_avg[r].maxe);
            for (q = 0; q < NRULES; q++)
                if (acc[si].rule[r][q].have)
                    fprintf(csv, "accuracy,%s,%dx%d,%s,%d,%.6g,%.6g,%.6g,,\n", scenes[si].key, R, R,
                            rule_name[q], runs, acc[si].rule[r][q].seconds, acc[si].rule[r][q].rmse,
                            acc[si].rule[r][q].maxe);
        }
        /* the previews: rule = the mode, parameter = the acceptable error */
        for (q = 0; q < NPREVIEW; q++)
            if (acc[si].preview[q].have) {
                int R = acc[si].res[acc[si].nres - 1];
                fprintf(csv, "preview,%s,%dx%d,%s,%g,%.6g,%.6g,%.6g,%llu,%llu\n", scenes[si].key, R, R,
                        preview_name_k(q), preview_err[q], acc[si].preview[q].seconds,
                        acc[si].preview[q].rmse, acc[si].preview[q].maxe,
                        (unsigned long long)acc[si].preview_nodes[q], (unsigned long long)acc[si].preview_boxes[q]);
            }
    }
    for (i = 0; i < TR_OFFSETS; i++) {
        fprintf(csv, "transform,bl-offset-wall1e-3,%dx%d,standard,%g,%.6g,%.6g,%.6g,,\n", tr.res, tr.res,
                tr.offsets[i], tr.off_std[i].seconds, tr.off_std[i].rmse, tr.off_std[i].maxe);
        fprintf(csv, "transform,bl-offset-wall1e-3,%dx%d,stable_float,%g,%.6g,%.6g,%.6g,,\n", tr.res, tr.res,
                tr.offsets[i], tr.off_sf[i].seconds, tr.off_sf[i].rmse, tr.off_sf[i].maxe);
        fprintf(csv, "transform,bl-offset-wall1e-3,%dx%d,stable-vs-reference,%g,%.6g,%.6g,%.6g,,\n", tr.res,
                tr.res, tr.offsets[i], tr.off_ref[i].seconds, tr.off_ref[i].rmse, tr.off_ref[i].maxe);
    }
    for (q = 0; q < 2; q++)
        for (i = 0; i < tr.nsp; i++) {
            fprintf(csv, "transform,bl-spacing-offset%g,%dx%d,standard,%g,%.6g,%.6g,%.6g,,\n", tr.sp_offsets[q],
                    tr.res, tr.res, tr.spacings[i], tr.sp_std[q][i].seconds, tr.sp_std[q][i].rmse,
                    tr.sp_std[q][i].maxe);
            fprintf(csv, "transform,bl-spacing-offset%g,%dx%d,stable_float,%g,%.6g,%.6g,%.6g,,\n",
                    tr.sp_offsets[q], tr.res, tr.res, tr.spacings[i], tr.sp_sf[q][i].seconds,
                    tr.sp_sf[q][i].rmse, tr.sp_sf[q][i].maxe);
            fprintf(csv, "transform,bl-spacing-offset%g,%dx%d,stable-vs-reference,%g,%.6g,%.6g,%.6g,,\n",
                    tr.sp_offsets[q], tr.res, tr.res, tr.spacings[i], tr.sp_ref[q][i].seconds,
                    tr.sp_ref[q][i].rmse, tr.sp_ref[q][i].maxe);
        }
    fclose(csv);

    /* ---- Markdown ---- */
    snprintf(path, sizeof path, "%s/accuracy.md", out);
    md = fopen(path, "w");
    if (!md) {
        fprintf(stderr, "dvr_accuracy: cannot write %s\n", path);
        return 1;
    }
    fprintf(md, "# dvr accuracy\n\nMade by `%s` (%s, %.0f s). Machine: %s.\n\n", command,
            quick ? "quick run" : "full run", now() - t_start, cpu);
    fprintf(md, "## Segment rules\n\nError of dvr's image against the converged reference "
                "(`ref_render_rule(..., REF_RULE_CONVERGED, ...)` in tools/raycast_ref.h: every segment's "
                "emission-absorption integral by adaptive quadrature in long double) at the same size and view: "
                "RMSE and maximum over the premultiplied RGBA channels. Seconds: median `seconds_total` of %d "
                "single-thread renders, early ray termination off. `ref avg` is the reference's own average "
                "rule against its converged rule (the rule's error, without dvr); `dvr-ref` is the largest "
                "difference between dvr's average image and the reference's (the renderer's error, without "
                "the rule).\n\n", runs);
    for (q = 1; q < NRULES; q++)
        if (any_unsupported[q])
            fprintf(md, "- **%s rule: not measured** — dvr_render returned DVR_ERROR_UNSUPPORTED; rerun "
                        "`make chart` once it exists.\n", rule_name[q]);
    fprintf(md, "\nPer scene, at the largest size:\n\n| scene | exact/average time | table/average time | "
                "average RMSE | exact RMSE | table RMSE |\n|---|---:|---:|---:|---:|---:|\n");
    for (si = 0; si < 3; si++) {
        char c[5][32];
        const acc_point *P;
        if (!scenes[si].ok) {
            fprintf(md, "| %s | %s | | | | |\n", scenes[si].key, scenes[si].note);
            continue;
        }
        P = acc[si].rule[acc[si].nres - 1];
        for (q = 0; q < 5; q++) snprintf(c[q], 32, "—");
        if (P[0].have && P[1].have) snprintf(c[0], 32, "%.2f", P[1].seconds / P[0].seconds);
        if (P[0].have && P[2].have) snprintf(c[1], 32, "%.2f", P[2].seconds / P[0].seconds);
        for (q = 0; q < NRULES; q++)
            if (P[q].have) fmt_g(c[2 + q], 32, P[q].rmse);
        fprintf(md, "| %s (%dx%d) | %s | %s | %s | %s | %s |\n", scenes[si].key, acc[si].res[acc[si].nres - 1],
                acc[si].res[acc[si].nres - 1], c[0], c[1], c[2], c[3], c[4]);
    }
    fprintf(md, "\nAll points:\n");
    fprintf(md, "\n| scene | size | ref s | average s | average RMSE | average max | exact s | exact RMSE | "
                "exact max | table s | table RMSE | table max | exact/average time | ref avg RMSE | dvr-ref |\n"
                "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (si = 0; si < 3; si++) {
        if (!scenes[si].ok) {
            fprintf(md, "| %s | — | %s | | | | | | | | | | | | |\n", scenes[si].key, scenes[si].note);
            continue;
        }
        for (r = 0; r < acc[si].nres; r++) {
            char b[NRULES][3][32], ratio[32], ra[32], dr[32];
            for (q = 0; q < NRULES; q++) {
                const acc_point *P = &acc[si].rule[r][q];
                if (P->have) {
                    snprintf(b[q][0], 32, "%.4f", P->seconds);
                    fmt_g(b[q][1], 32, P->rmse);
                    fmt_g(b[q][2], 32, P->maxe);
                } else {
                    snprintf(b[q][0], 32, "—");
                    snprintf(b[q][1], 32, "—");
                    snprintf(b[q][2], 32, "—");
                }
            }
            if (acc[si].rule[r][0].have && acc[si].rule[r][1].have)
                snprintf(ratio, sizeof ratio, "%.2f", acc[si].rule[r][1].seconds / acc[si].rule[r][0].seconds);
            else
                snprintf(ratio, sizeof ratio, "—");
            fmt_g(ra, sizeof ra, acc[si].ref_avg[r].rmse);
            fmt_g(dr, sizeof dr, acc[si].dvr_vs_ref_avg[r]);
            fprintf(md, "| %s | %dx%d | %.2f | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n",
                    scenes[si].key, acc[si].res[r], acc[si].res[r], acc[si].ref_seconds[r], b[0][0], b[0][1],
                    b[0][2], b[1][0], b[1][1], b[1][2], b[2][0], b[2][1], b[2][2], ratio, ra, dr);
        }
    }
    fprintf(md, "\nThe average rule (paper §3.4) fails where its RMSE exceeds one 8-bit step (1/255 = 0.0039):\n\n");
    for (si = 0; si < 3; si++) {
        double worst_rmse = 0, worst_max = 0;
        if (!scenes[si].ok) continue;
        for (r = 0; r < acc[si].nres; r++)
            if (acc[si].rule[r][0].have) {
                if (acc[si].rule[r][0].rmse > worst_rmse) worst_rmse = acc[si].rule[r][0].rmse;
                if (acc[si].rule[r][0].maxe > worst_max) worst_max = acc[si].rule[r][0].maxe;
            }
        fprintf(md, "- %s (%s): %s — RMSE up to %.3g (%.1f 8-bit steps), max %.3g.\n", scenes[si].key,
                scenes[si].title, worst_rmse > 1.0 / 255 ? "**fails**" : "passes", worst_rmse,
                worst_rmse * 255, worst_max);
    }
    fprintf(md, "\n## Previews\n\nThe exact rule (dvr's default) at the largest size, drawn as a preview "
                "(`dvr_render_desc.preview`, `preview_error` = e, `preview_box_pixels` 0 = 128), against the "
                "same converged reference and timed the same way. `mixed`: every node whose model error is "
                "below e times the scalar range is drawn by its trilinear model, the rest in full detail (at "
                "e = 0 this is the full render, the `exact` columns); `models`: the paper's preview, the "
                "leaves by their models too; `mixed-optical`: mixed, with `preview_measure` = "
                "DVR_PREVIEW_OPTICAL, so that e bounds the change of optical depth and colour a node's model "
                "can make along a sight line (its error times the transfer function's steepest slope over its "
                "values times its diagonal). Nodes modelled: `nodes_modelled` (the topmost nodes within e; "
                "their subtrees are not visited); boxes: `model_boxes`, the boxes drawn for them after "
                "splitting those wider than 128 pixels.\n\n");
    fprintf(md, "| scene | mode | acceptable error | nodes modelled | boxes | seconds | RMSE | max | "
                "time / exact | exact s | exact RMSE |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (si = 0; si < 3; si++) {
        const acc_point *X;
        char xs[32], xr[32];
        int R = acc[si].res[acc[si].nres - 1];
        if (!scenes[si].ok || acc[si].preview_note[0]) {
            fprintf(md, "| %s | %s | | | | | | | | | |\n", scenes[si].key,
                    scenes[si].ok ? acc[si].preview_note : scenes[si].note);
            continue;
        }
        X = &acc[si].rule[acc[si].nres - 1][1];
        snprintf(xs, sizeof xs, "—");
        snprintf(xr, sizeof xr, "—");
        if (X->have) {
            snprintf(xs, sizeof xs, "%.4f", X->seconds);
            fmt_g(xr, sizeof xr, X->rmse);
        }
        for (q = 0; q < NPREVIEW; q++) {
            const acc_point *P = &acc[si].preview[q];
            char e1[32], e2[32], ratio[32];
            if (!P->have) continue;
            fmt_g(e1, sizeof e1, P->rmse);
            fmt_g(e2, sizeof e2, P->maxe);
            if (X->have) snprintf(ratio, sizeof ratio, "%.2f", P->seconds / X->seconds);
            else snprintf(ratio, sizeof ratio, "—");
            fprintf(md, "| %s (%dx%d) | %s | %g | %llu | %llu | %.4f | %s | %s | %s | %s | %s |\n",
                    scenes[si].key, R, R, preview_name_k(q), preview_err[q],
                    (unsigned long long)acc[si].preview_nodes[q], (unsigned long long)acc[si].preview_boxes[q],
                    P->seconds, e1, e2, ratio, xs, xr);
        }
    }
    /* Per scene: the tree, and where the mixed previews' error stays
       within one 8-bit step; a mixed RMSE that does not fall as e falls is
       flagged, since a smaller e should only ever draw more in full detail. */
    fprintf(md, "\n");
    for (si = 0; si < 3; si++) {
        double prev = HUGE_VAL, first = -1, ok_from = -1;   /* ok_from: e from which down all pass */
        char rising[160] = "";
        if (!scenes[si].ok || acc[si].preview_note[0]) continue;
        for (q = 0; q < NPREVIEW; q++) {          /* the mixed points run from coarse to fine */
            const acc_point *P = &acc[si].preview[q];
            if (preview_kind(q) != 0 || !P->have) continue;
            if (first < 0) first = preview_err[q];
            if (P->rmse > 1.0 / 255) ok_from = -1;
            else if (ok_from < 0) ok_from = preview_err[q];
            if (P->rmse > prev * 1.05 && strlen(rising) < sizeof rising - 40) {
                size_t l = strlen(rising);
                snprintf(rising + l, sizeof rising - l, "%se = %g", l ? ", " : "", preview_err[q]);
            }
            prev = P->rmse;
        }
        fprintf(md, "- %s: k-d tree of %llu nodes, largest model error %.3g times the scalar range. Mixed "
                    "previews: RMSE within one 8-bit step (1/255) ", scenes[si].key,
                (unsigned long long)acc[si].tree_nodes, acc[si].model_error_max);
        if (ok_from < 0) fprintf(md, "at no e measured");
        else if (ok_from == first) fprintf(md, "at every e measured");
        else fprintf(md, "from e = %g down", ok_from);
        if (rising[0]) fprintf(md, "; **the RMSE rises as e falls**, at %s", rising);
        fprintf(md, ".\n");
    }
    fprintf(md, "\n## Transforms\n\nA boundary-layer block (%d x %d x %d points, unit size, wall spacing h of the "
                "block, geometric stretching filling it; the 10 wall spacings next to the wall nearly opaque), "
                "perspective, rotation (35, 25, 0), %d x %d, average rule. "
                "Error (max / RMSE over RGBA) of DVR_TRANSFORM_STANDARD and DVR_TRANSFORM_STABLE_FLOAT (both "
                "float) against DVR_TRANSFORM_STABLE (set up in double); last column: DVR_TRANSFORM_STABLE "
                "against ref_render (double).\n\n", BL_NI, BL_NJ, BL_NK, tr.res, tr.res);
    fprintf(md, "| offset (block sizes) | wall spacing | standard max | standard RMSE | stable-float max | "
                "stable-float RMSE | stable vs reference max |\n|---:|---:|---:|---:|---:|---:|---:|\n");
    for (i = 0; i < TR_OFFSETS; i++)
        fprintf(md, "| %g | 1e-3 | %.3g | %.3g | %.3g | %.3g | %.3g |\n", tr.offsets[i], tr.off_std[i].maxe,
                tr.off_std[i].rmse, tr.off_sf[i].maxe, tr.off_sf[i].rmse, tr.off_ref[i].maxe);
    for (q = 0; q < 2; q++)
        for (i = 0; i < tr.nsp; i++)
            fprintf(md, "| %g | %.2g | %.3g | %.3g | %.3g | %.3g | %.3g |\n", tr.sp_offsets[q], tr.spacings[i],
                    tr.sp_std[q][i].maxe, tr.sp_std[q][i].rmse, tr.sp_sf[q][i].maxe, tr.sp_sf[q][i].rmse,
                    tr.sp_ref[q][i].maxe);
    fclose(md);

    /* ---- accuracy.svg ---- */
    {
        static const char *colors[NRULES] = { "#0072B2", "#D55E00", "#009E73" };
        static const char *preview_color = "#CC79A7";
        panel P[6];
        panel legend;
        char caption[2400], pending[200] = "", pv_missing[600] = "";
        int np = 0, row;
        memset(P, 0, sizeof P);
        memset(&legend, 0, sizeof legend);
        for (q = 0; q < NRULES; q++) {
            series *L = &legend.s[legend.ns++];
            L->label = q == 0 ? "average (paper)" : q == 1 ? "exact" : "table (partial pre-integration)";
            L->color = colors[q];
            L->marker = q;
        }
        for (q = 0; q < 3; q++) {                 /* the previews: the paper's hollow, optical grey */
            series *L = &legend.s[legend.ns++];
            L->label = q == 0 ? "preview (mixed), acceptable error e" : q == 1 ? "preview (models), acceptable error e"
                     : "preview (mixed, optical measure), e";
            L->color = q == 2 ? "#555555" : preview_color;
            L->marker = 3;
            L->hollow = L->dashed = q == 1;
        }
        for (q = 1; q < NRULES; q++)
            if (any_unsupported[q]) {
                size_t l = strlen(pending);
                snprintf(pending + l, sizeof pending - l, "%s%s", l ? " and " : "", rule_name[q]);
            }
        for (row = 0; row < 2; row++)
            for (si = 0; si < 3; si++) {
                panel *p = &P[np++];
                snprintf(p->title, sizeof p->title, "%s", scenes[si].title);
                p->xlabel = row == 0 ? "RMSE vs converged reference" : "max error vs converged reference";
                p->ylabel = "seconds per render";
                if (!scenes[si].ok) {
                    snprintf(p->empty_note, sizeof p->empty_note, "skipped: data not found");
                    continue;
                }
                for (q = 0; q < NRULES; q++) {
                    series *s = &p->s[p->ns];
                    s->label = rule_name[q];
                    s->color = colors[q];
                    s->marker = q;
                    for (r = 0; r < acc[si].nres; r++)
                        if (acc[si].rule[r][q].have) {
                            s->x[s->n] = row == 0 ? acc[si].rule[r][q].rmse : acc[si].rule[r][q].maxe;
                            s->y[s->n] = acc[si].rule[r][q].seconds;
                            snprintf(s->ptlabel[s->n], sizeof s->ptlabel[0], "%d", acc[si].res[r]);
                            s->n++;
                        }
                    if (s->n) p->ns++;
                }
                /* the previews, largest size only (all sizes would stack three
                   sweeps on each other): one series per mode, in the order of
                   preview_mode, labelled with e */
                for (q = 0; q < 3; q++) {
                    series *s = &p->s[p->ns];
                    int k, lab = -1, lab_k = 0, group = 0;  /* the last labelled point, its e, how many share it */
                    s->label = q == 0 ? "preview (mixed)" : q == 1 ? "preview (models)" : "preview (optical)";
                    s->color = q == 2 ? "#555555" : preview_color;
                    s->marker = 3;
                    s->hollow = s->dashed = q == 1;
                    s->label_above = q == 0;
                    for (k = 0; k < NPREVIEW; k++)
                        if (preview_kind(k) == q && acc[si].preview[k].have) {
                            double x = row == 0 ? acc[si].preview[k].rmse : acc[si].preview[k].maxe,
                                   y = acc[si].preview[k].seconds;
                            s->x[s->n] = x;
                            s->y[s->n] = y;
                            s->ptlabel[s->n][0] = 0;
                            /* on the last labelled point (e small enough that
                               the same nodes, or none, are modelled): one label
                               for them, "0.01, 0.003" or "0.03 .. 0.003" */
                            if (lab >= 0 && x > 0 && s->x[lab] > 0 && fabs(log10(x / s->x[lab])) < 0.05
                                && fabs(log10(y / s->y[lab])) < 0.05) {
                                group++;
                                snprintf(s->ptlabel[lab], sizeof s->ptlabel[0], "%g%s%g", preview_err[lab_k],
                                         group == 2 ? ", " : " .. ", preview_err[k]);
                            } else {
                                snprintf(s->ptlabel[s->n], sizeof s->ptlabel[0], "%g", preview_err[k]);
                                lab = s->n;
                                lab_k = k;
                                group = 1;
                            }
                            s->n++;
                        }
                    if (s->n) p->ns++;
                }
            }
        for (si = 0; si < 3; si++)
            if (scenes[si].ok && acc[si].preview_note[0]) {
                size_t l = strlen(pv_missing);
                snprintf(pv_missing + l, sizeof pv_missing - l, "\n%s: %.150s", scenes[si].key,
                         acc[si].preview_note);
            }
        snprintf(caption, sizeof caption,
                 "Each point: one scene at one image size (label: pixels a side; a line joins the sizes of one rule). "
                 "Time: median seconds_total of %d single-thread renders, early ray termination off.\n"
                 "Error: dvr's image against the converged reference at the same size and view (tools/raycast_ref.h, "
                 "rule 1: every segment integrated by adaptive quadrature), over premultiplied RGBA;\n"
                 "top row RMSE, bottom row maximum. dvr's images are float: a maximum near 3e-8 is their rounding.\n"
                 "Previews (diamonds; label: the acceptable error e, a fraction of the scalar range): the exact rule "
                 "at the largest size only, %d pixels a side, 128-pixel model boxes. Mixed:\n"
                 "nodes whose model is within e drawn by it, the rest in full detail (at e = 0 the full render: the "
                 "exact rule's %d point); models: the paper's, the leaves by their models too.%s"
                 "%s%s%s\nMachine: %s. Numbers: accuracy.csv, accuracy.md.",
                 runs, acc[0].res[acc[0].nres - 1], acc[0].res[acc[0].nres - 1], pv_missing,
                 pending[0] ? "\nNot measured yet: the " : "", pending,
                 pending[0] ? " rule (dvr_render returns DVR_ERROR_UNSUPPORTED); rerun make chart when it exists." : "",
                 cpu);
        snprintf(path, sizeof path, "%s/accuracy.svg", out);
        if (svg_figure(path, "dvr segment rules and previews: time against image error", command, caption, P, 6,
                       3, 360, 300, &legend))
            return 1;
    }

    /* ---- transform.svg ---- */
    {
        panel P[2];
        char caption[1200];
        series *s;
        int k;
        memset(P, 0, sizeof P);
        snprintf(P[0].title, sizeof P[0].title, "moved away from the origin (wall spacing 1e-3)");
        P[0].xlabel = "distance from the origin, in block sizes";
        P[0].ylabel = "error vs DVR_TRANSFORM_STABLE (double)";
        snprintf(P[1].title, sizeof P[1].title, "growing cell-size range (offsets 1 and 1000)");
        P[1].xlabel = "block size / wall spacing";
        P[1].ylabel = "max error vs DVR_TRANSFORM_STABLE (double)";
        /* left: max and RMSE of both float transforms, and the double set-up vs the reference */
        for (k = 0; k < 5; k++) {
            static const char *lab[5] = { "standard, max", "stable in float, max", "standard, RMSE",
                                          "stable in float, RMSE", "stable (double) vs reference, max" };
            static const char *col[5] = { "#D55E00", "#0072B2", "#D55E00", "#0072B2", "#777777" };
            s = &P[0].s[P[0].ns++];
            s->label = lab[k];
            s->color = col[k];
            s->marker = k == 4 ? 3 : k % 2 ? 0 : 1;
            s->dashed = s->hollow = k == 2 || k == 3;
            for (i = 0; i < TR_OFFSETS; i++) {
                const tr_point *t = k == 4 ? &tr.off_ref[i] : k % 2 ? &tr.off_sf[i] : &tr.off_std[i];
                s->x[s->n] = tr.offsets[i];
                s->y[s->n] = k < 2 || k == 4 ? t->maxe : t->rmse;
                s->n++;
            }
        }
        /* right: max error against the cell-size range, both offsets */
        for (k = 0; k < 5; k++) {
            static const char *lab[5] = { "standard, offset 1000", "stable in float, offset 1000",
                                          "standard, offset 1", "stable in float, offset 1",
                                          "stable (double) vs reference" };
            static const char *col[5] = { "#D55E00", "#0072B2", "#D55E00", "#0072B2", "#777777" };
            int o = k < 2 ? 1 : 0, which = k == 4 ? 2 : k % 2;   /* 0 standard, 1 stable float, 2 ref */
            s = &P[1].s[P[1].ns++];
            s->label = lab[k];
            s->color = col[k];
            s->marker = which == 0 ? 1 : which == 1 ? 0 : 3;
            s->dashed = s->hollow = k == 2 || k == 3;
            for (i = 0; i < tr.nsp; i++) {
                const tr_point *t = which == 0 ? &tr.sp_std[o][i] : which == 1 ? &tr.sp_sf[o][i]
                                                                                : &tr.sp_ref[1][i];
                s->x[s->n] = 1 / tr.spacings[i];
                s->y[s->n] = t->maxe;
                s->n++;
            }
        }
        snprintf(caption, sizeof caption,
                 "A unit boundary-layer block (%d x %d x %d points, geometric stretching off the wall, whose 10-cell "
                 "layer is nearly opaque), perspective, %d x %d pixels, average rule,\n"
                 "float coordinates in the two float transforms; error over premultiplied RGBA against the "
                 "same render set up in double. Grey: that double set-up against the double-precision\n"
                 "reference ray caster (the floor: float image rounding). The stable transform in float is the "
                 "same at every offset, so its two lines on the right coincide.",
                 BL_NI, BL_NJ, BL_NK, tr.res, tr.res);
        snprintf(path, sizeof path, "%s/transform.svg", out);
        if (svg_figure(path, "dvr transforms: the standard and the stable transform, in float", command,
                       caption, P, 2, 2, 520, 360, NULL))
            return 1;
    }

    for (si = 0; si < 3; si++) scene_free(&scenes[si]);
    if (bf_xyz) dvr_plot3d_free(bf_xyz);
    if (bf_q) dvr_plot3d_free(bf_q);
    printf("wrote %s/accuracy.csv, accuracy.md, accuracy.svg, transform.svg (segment rules and previews "
           "%.1f s, of which previews %.1f s; transforms %.1f s; total %.1f s)\n", out, t_acc, t_pv, t_tr,
           now() - t_start);
    return 0;
}
