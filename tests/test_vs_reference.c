/* The scanline renderer against the independent brute-force ray caster
   (tools/raycast_ref.h: double precision, per-pixel ray-triangle
   intersection of the same triangles, hits sorted, the same segment rule)
   on real data: the NASA blunt fin, the oxygen post (an O-grid with
   IBLANK), the multi-block Plot3D set, post.vtk, the bullet and a surface,
   perspective and orthographic, with and without a restrict box; the
   view's translation (x, y, z) and several eye distances; the blunt fin as
   two overlapping blocks (the reference must see segments inside both);
   the oxygen post with IBLANK holes that change the image.

   Agreement (compare_grids): every pixel to TIGHT (1e-5) per channel,
   except pixels the reference flags as fragile (ref_render_stats:
   REF_FRAGILE_EDGE, the ray passes within 1e-3 pixel of a silhouette or
   open edge, where the renderers may decide coverage differently;
   REF_FRAGILE_TIE, two hits of different triangles with different values
   within 1e-6 of the Vbb diagonal in t, coincident faces whose order is a
   tie). Of the flagged pixels at most FRAGILE_MAX per image may differ by
   more than TIGHT, each by at most FRAGILE_BOUND, and at most 1/16 of an
   image may be flagged at all. Measured: every unflagged pixel of every
   comparison agrees to 4.1e-8; the only flagged pixels beyond TIGHT are
   post.vtk in perspective, 107 pixels up to 3.6e-3, where the view crosses
   a non-conforming seam (coincident faces split along different
   diagonals). The margins: TIGHT is 240 times the worst unflagged
   difference, FRAGILE_BOUND 2.8 times the worst flagged one, FRAGILE_MAX
   1.5 times the most flagged pixels beyond TIGHT. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include "../tools/raycast_ref.h"
#include "../tools/dvr_io.h"
#include <string.h>

typedef struct {
    dvr_plot3d *xyz, *q;
    float *scalar;
    dvr_grid grid;
} dataset;

/* The transfer function these comparisons were measured with (the margins above): a blue - cyan -
   green - yellow - red ramp over the scene's scalar range whose tau rises to an optical depth of 8
   over half the scene's diagonal. Kept here, apart from dvr_tf_default, so that the bounds stay
   tied to the function they were measured with. */
#define RAMP_COUNT 6
static void ramp_tf(const dvr_scene *s, dvr_tf_point tf[RAMP_COUNT])
{
    static const double rgb[RAMP_COUNT][3] = {
        { 0.10, 0.20, 0.90 }, { 0.00, 0.75, 1.00 }, { 0.20, 0.90, 0.30 },
        { 1.00, 0.90, 0.10 }, { 1.00, 0.50, 0.00 }, { 0.95, 0.10, 0.05 } };
    static const double tau[RAMP_COUNT] = { 0.02, 0.25, 0.5, 0.75, 0.9, 1.0 };
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    double lo = in.scalar_range[0], hi = in.scalar_range[1], d = 0;
    for (int a = 0; a < 3; a++) d += (in.bounds[a + 3] - in.bounds[a]) * (in.bounds[a + 3] - in.bounds[a]);
    d = sqrt(d);
    if (!(hi > lo)) hi = lo + 1;
    for (int i = 0; i < RAMP_COUNT; i++)
        tf[i] = (dvr_tf_point){ lo + (hi - lo) * i / (RAMP_COUNT - 1), rgb[i][0], rgb[i][1], rgb[i][2],
                                16.0 / d * tau[i] };
}

static int load(dataset *d, const char *xyz, const char *q, dvr_plot3d_function fn)
{
    char px[512], pq[512];
    dvr_error err;
    size_t n;
    memset(d, 0, sizeof *d);
    snprintf(px, sizeof px, "%s/%s", test_data_dir(), xyz);
    snprintf(pq, sizeof pq, "%s/%s", test_data_dir(), q);
    if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &d->xyz, &err) != DVR_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 0;
    }
    if (dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &d->q, &err) != DVR_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 0;
    }
    {
        const dvr_plot3d_block *b = &d->xyz->blocks[0];
        n = (size_t)b->ni * b->nj * b->nk;
        d->scalar = (float *)malloc(n * sizeof(float));
        if (dvr_plot3d_derive(d->q, 0, fn, 0, DVR_TYPE_FLOAT32, d->scalar, &err) != DVR_OK
            || dvr_plot3d_grid(d->xyz, 0, d->scalar, DVR_TYPE_FLOAT32, &d->grid, &err) != DVR_OK) {
            fprintf(stderr, "%s\n", err.message);
            return 0;
        }
    }
    return 1;
}

static void unload(dataset *d)
{
    dvr_plot3d_free(d->xyz);
    dvr_plot3d_free(d->q);
    free(d->scalar);
}

/* The Vbb diagonal of curvilinear float grids without a restrict box,
   from their coordinates (the view's translate limit and eye distances are
   given in it). */
static double vbb_diagonal(const dvr_grid *g, size_t ng)
{
    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL }, d2 = 0;
    size_t k, v;
    int a;
    for (k = 0; k < ng; k++) {
        const float *c[3];
        c[0] = (const float *)g[k].x; c[1] = (const float *)g[k].y; c[2] = (const float *)g[k].z;
        for (v = 0; v < (size_t)g[k].ni * g[k].nj * g[k].nk; v++)
            for (a = 0; a < 3; a++) {
                if (c[a][v] < lo[a]) lo[a] = c[a][v];
                if (c[a][v] > hi[a]) hi[a] = c[a][v];
            }
    }
    for (a = 0; a < 3; a++) d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
    return sqrt(d2);
}

/* Copies of parts of a curvilinear float grid. */
typedef struct { float *x, *y, *z, *s; dvr_grid g; } block;

static void block_alloc(block *b, const dvr_grid *src, int ni, int nj, int nk)
{
    size_t n = (size_t)ni * nj * nk;
    b->x = (float *)malloc(n * sizeof(float)); b->y = (float *)malloc(n * sizeof(float));
    b->z = (float *)malloc(n * sizeof(float)); b->s = (float *)malloc(n * sizeof(float));
    b->g = *src;
    b->g.ni = ni; b->g.nj = nj; b->g.nk = nk;
    b->g.x = b->x; b->g.y = b->y; b->g.z = b->z; b->g.scalar = b->s;
    b->g.iblank = NULL;
}

/* The vertices i0 .. i1 (all j and k): the same points and values. */
static void sub_block(block *b, const dvr_grid *src, int i0, int i1)
{
    int i, j, k, ni = i1 - i0 + 1;
    block_alloc(b, src, ni, src->nj, src->nk);
    for (k = 0; k < src->nk; k++)
        for (j = 0; j < src->nj; j++)
            for (i = 0; i < ni; i++) {
                size_t d = (size_t)i + (size_t)ni * ((size_t)j + (size_t)src->nj * k);
                size_t s = (size_t)(i + i0) + (size_t)src->ni * ((size_t)j + (size_t)src->nj * k);
                b->x[d] = ((const float *)src->x)[s]; b->y[d] = ((const float *)src->y)[s];
                b->z[d] = ((const float *)src->z)[s]; b->s[d] = ((const float *)src->scalar)[s];
            }
}

/* A coarse grid over the cells i0 .. i1 - 1: one vertex per 2 x 2 x 2
   block of cells, at the mean of the block's first cell's 8 corners (its
   centre), with their mean value. So no face of it coincides with a face
   of the source, and its boundary lies half a fine cell inside. */
static void coarse_block(block *b, const dvr_grid *src, int i0, int i1)
{
    int ni = (i1 - i0) / 2 + 1, nj = (src->nj - 1) / 2 + 1, nk = (src->nk - 1) / 2 + 1, i, j, k, c;
    block_alloc(b, src, ni, nj, nk);
    for (k = 0; k < nk; k++)
        for (j = 0; j < nj; j++)
            for (i = 0; i < ni; i++) {
                size_t d = (size_t)i + (size_t)ni * ((size_t)j + (size_t)nj * k);
                int fi = i0 + 2 * i, fj = 2 * j, fk = 2 * k;
                double m[4] = { 0, 0, 0, 0 };
                if (fi > src->ni - 2) fi = src->ni - 2;
                if (fj > src->nj - 2) fj = src->nj - 2;
                if (fk > src->nk - 2) fk = src->nk - 2;
                for (c = 0; c < 8; c++) {
                    size_t s = (size_t)(fi + (c & 1)) +
                               (size_t)src->ni * ((size_t)(fj + ((c >> 1) & 1)) + (size_t)src->nj * (fk + (c >> 2)));
                    m[0] += ((const float *)src->x)[s]; m[1] += ((const float *)src->y)[s];
                    m[2] += ((const float *)src->z)[s]; m[3] += ((const float *)src->scalar)[s];
                }
                b->x[d] = (float)(m[0] / 8); b->y[d] = (float)(m[1] / 8);
                b->z[d] = (float)(m[2] / 8); b->s[d] = (float)(m[3] / 8);
            }
}

static void block_free(block *b) { free(b->x); free(b->y); free(b->z); free(b->s); }

/* Pixels whose largest channel difference between two images exceeds thr. */
static int pixels_changed(const double *p, const double *q, int n, double thr)
{
    int i, c, count = 0;
    for (i = 0; i < n; i++) {
        double m = 0;
        for (c = 0; c < 4; c++)
            if (fabs(p[4 * i + c] - q[4 * i + c]) > m) m = fabs(p[4 * i + c] - q[4 * i + c]);
        count += m > thr;
    }
    return count;
}

static int pixels_changed_f(const float *p, const float *q, int n, double thr)
{
    int i, c, count = 0;
    for (i = 0; i < n; i++) {
        double m = 0;
        for (c = 0; c < 4; c++)
            if (fabs((double)p[4 * i + c] - q[4 * i + c]) > m) m = fabs((double)p[4 * i + c] - q[4 * i + c]);
        count += m > thr;
    }
    return count;
}

/* What a comparison saw, for checks of its own (images owned by the caller). */
typedef struct {
    ref_stats st;
    float *img;                  /* dvr's image */
    double *ref;                 /* the reference's */
    int lit;
} cmp_result;

#define TIGHT 1e-5               /* per channel, every pixel not flagged */
#define FRAGILE_MAX 160          /* flagged pixels beyond TIGHT, per image */
#define FRAGILE_BOUND 1e-2       /* per channel, a flagged pixel */

static void compare_grids(const char *name, const dvr_grid *g, size_t ng, const dvr_view *v,
                          const dvr_tf_point *tf, size_t ntf, int W, int H, cmp_result *res);

/* The exact rule against the reference's converged rule (adaptive
   quadrature of each segment's integral): RMSE below 1e-4, the target. */
static void compare_exact(const char *name, const dvr_grid *g, const dvr_view *v, const dvr_tf_point *tf,
                          size_t ntf, int W, int H)
{
    dvr_scene *s = NULL;
    dvr_error err;
    dvr_scene_desc sd;
    dvr_render_desc rd;
    dvr_image im;
    float *a = (float *)calloc((size_t)W * H * 4, sizeof(float));
    double *r = (double *)calloc((size_t)W * H * 4, sizeof(double)), worst = 0, sq = 0;
    char msg[256];
    int i;
    memset(&sd, 0, sizeof sd);
    sd.grids = g;
    sd.grid_count = 1;
    CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.transparency_epsilon = -1;
    rd.segment_rule = DVR_SEGMENT_RULE_EXACT;
    im.width = W; im.height = H; im.rgba = a;
    CHECK(s && dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
    CHECK_MSG(ref_render_rule(g, 1, v, tf, ntf, W, H, REF_RULE_CONVERGED, r, msg, sizeof msg) == 0, "%s", msg);
    for (i = 0; i < W * H * 4; i++) {
        double d = fabs(a[i] - r[i]);
        if (d > worst) worst = d;
        sq += d * d;
    }
    CHECK_MSG(sqrt(sq / (W * H * 4)) < 1e-4, "%s: exact rule RMSE %.3g from the converged reference", name,
              sqrt(sq / (W * H * 4)));
    printf("%s, exact rule: RMSE %.2g, worst %.2g from the converged reference\n", name, sqrt(sq / (W * H * 4)), worst);
    dvr_scene_destroy(s);
    free(a);
    free(r);
}

static void compare(const char *name, const dvr_grid *g, const dvr_view *v, const dvr_tf_point *tf,
                    size_t ntf, int W, int H)
{
    compare_grids(name, g, 1, v, tf, ntf, W, H, NULL);
}

/* dvr's paper rule against the reference's, with the rule of the top
   comment: TIGHT everywhere but the reference's fragile pixels, and those
   bounded in number and size. res (may be NULL) gets the reference's
   statistics and both images. */
static void compare_grids(const char *name, const dvr_grid *g, size_t ng, const dvr_view *v,
                          const dvr_tf_point *tf, size_t ntf, int W, int H, cmp_result *res)
{
    dvr_scene *s = NULL;
    dvr_error err;
    dvr_scene_desc sd;
    dvr_render_desc rd;
    dvr_image im;
    float *a = (float *)calloc((size_t)W * H * 4, sizeof(float));
    double *r = (double *)calloc((size_t)W * H * 4, sizeof(double));
    unsigned char *fr = (unsigned char *)calloc((size_t)W * H, 1);
    ref_stats st;
    char msg[256];
    int i, lit = 0, beyond = 0, beyond_flagged = 0, worst_px = 0;
    double worst = 0, worst_unflagged = 0, worst_flagged = 0;
    memset(&sd, 0, sizeof sd);
    memset(&st, 0, sizeof st);
    sd.grids = g;
    sd.grid_count = ng;
    CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.transparency_epsilon = -1;          /* the reference never stops early */
    rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;   /* against the reference's average rule */
    im.width = W; im.height = H; im.rgba = a;
    CHECK(s && dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
    CHECK_MSG(ref_render_stats(g, ng, v, tf, ntf, W, H, REF_RULE_AVERAGE, r, &st, fr, msg, sizeof msg) == 0,
              "%s", msg);
    for (i = 0; i < W * H; i++) {
        int c;
        double pd = 0;
        for (c = 0; c < 4; c++) {
            double d = fabs(a[4 * i + c] - r[4 * i + c]);
            if (d > pd) pd = d;
        }
        if (pd > worst) worst = pd;
        if (fr[i]) {
            if (pd > worst_flagged) worst_flagged = pd;
            if (pd > TIGHT) beyond_flagged++;
        } else if (pd > worst_unflagged) {
            worst_unflagged = pd;
            worst_px = i;
        }
        if (pd > TIGHT) beyond++;
        if (r[4 * i + 3] > 0.01) lit++;
    }
    CHECK_MSG(beyond == beyond_flagged,
              "%s: %d pixels the reference does not flag as fragile differ by more than %g; expected none "
              "(worst %.3g at pixel (%d, %d): dvr rgba %.7g %.7g %.7g %.7g, reference %.7g %.7g %.7g %.7g)",
              name, beyond - beyond_flagged, TIGHT, worst_unflagged, worst_px % W, worst_px / W,
              a[4 * worst_px], a[4 * worst_px + 1], a[4 * worst_px + 2], a[4 * worst_px + 3],
              r[4 * worst_px], r[4 * worst_px + 1], r[4 * worst_px + 2], r[4 * worst_px + 3]);
    CHECK_MSG(beyond_flagged <= FRAGILE_MAX, "%s: %d flagged pixels differ by more than %g; expected at most %d",
              name, beyond_flagged, TIGHT, FRAGILE_MAX);
    CHECK_MSG(worst_flagged <= FRAGILE_BOUND, "%s: a flagged pixel differs by %.3g; expected at most %g", name,
              worst_flagged, FRAGILE_BOUND);
    /* a flag that covered much of the image would exempt it */
    CHECK_MSG(st.fragile <= W * H / 16, "%s: the reference flags %ld of %d pixels as fragile; expected at most "
              "1/16 of them", name, st.fragile, W * H);
    CHECK_MSG(lit > W * H / 20, "%s: only %d pixels lit: the comparison would mean little", name, lit);
    printf("%s: %dx%d, %d lit, %ld flagged (%ld edge, %ld tie), %d beyond %g (%d of them flagged), "
           "worst %.2g (unflagged %.2g)\n", name, W, H, lit, st.fragile, st.fragile_edge, st.fragile_tie,
           beyond, TIGHT, beyond_flagged, worst, worst_unflagged);
    if (res) {
        res->st = st;
        res->img = a;
        res->ref = r;
        res->lit = lit;
    } else {
        free(a);
        free(r);
    }
    dvr_scene_destroy(s);
    free(fr);
}

/* The reference's fragility flags where they are known: the unit cube (one
   cell) seen along z, orthographic, scaled so that its outline runs
   through pixel centres (k_o = 5 pixels per unit: the square spans screen
   -2.5 .. 2.5 of an 8 x 8 image). REF_FRAGILE_EDGE must mark exactly the
   20 pixels whose centres lie on the outline (there the side faces are
   edge-on and the front and back faces meet them), not the 4 further
   centres on the front face's diagonal (two triangles facing the same
   way); moved 5e-4 pixel off them, still those 20; 2.5e-3 pixel off,
   none. Two coincident copies with different values must be REF_FRAGILE_TIE
   at every pixel the cube covers (a centre on the outline belongs to the
   side +x, then +y, of it: 5 x 5 pixels) and nowhere else, with every
   segment inside both; with equal values, no tie. And the flags must not
   change the image. */
static void check_flags_on_a_cube(void)
{
    static double x[8], y[8], z[8], s0[8], s1[8];
    static const dvr_tf_point tf[2] = { { 0, 0.2, 0.4, 1.0, 0.5 }, { 2, 1.0, 0.6, 0.2, 2.0 } };
    double rgba[8 * 8 * 4], plain[8 * 8 * 4];
    unsigned char fr[64];
    dvr_grid g[2];
    dvr_view v;
    ref_stats st;
    char msg[256];
    int k, px, py, wrong_edge = 0, wrong_tie = 0, on_outline = 0;
    for (k = 0; k < 8; k++) {
        x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1;
        s0[k] = x[k] + y[k];
        s1[k] = 1 + z[k];
    }
    memset(g, 0, sizeof g);
    g[0].kind = DVR_GRID_CURVILINEAR; g[0].type = DVR_TYPE_FLOAT64;
    g[0].ni = g[0].nj = g[0].nk = 2; g[0].x = x; g[0].y = y; g[0].z = z; g[0].scalar = s0;
    g[1] = g[0];
    g[1].scalar = s1;
    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    v.scale = 5 * sqrt(3.0) / 8;                   /* k_o = s H / d = 5 */
    CHECK_MSG(ref_render_stats(g, 1, &v, tf, 2, 8, 8, REF_RULE_AVERAGE, rgba, &st, fr, msg, sizeof msg) == 0, "%s", msg);
    for (py = 0; py < 8; py++)
        for (px = 0; px < 8; px++) {
            double cx = px + 0.5 - 4, cy = py + 0.5 - 4;
            int outline = (fabs(cx) == 2.5 && fabs(cy) <= 2.5) || (fabs(cy) == 2.5 && fabs(cx) <= 2.5);
            on_outline += outline;
            wrong_edge += outline != ((fr[py * 8 + px] & REF_FRAGILE_EDGE) != 0);
            wrong_tie += (fr[py * 8 + px] & REF_FRAGILE_TIE) != 0;
        }
    CHECK_MSG(on_outline == 20 && wrong_edge == 0 && wrong_tie == 0 && st.fragile_edge == 20 && st.fragile_tie == 0,
              "one cube: %d pixels flagged as edge against the 20 on the outline, %d wrong, %d tie flags; expected none "
              "wrong and no tie", (int)st.fragile_edge, wrong_edge, wrong_tie);
    CHECK(ref_render(g, 1, &v, tf, 2, 8, 8, plain, msg, sizeof msg) == 0);
    CHECK_MSG(memcmp(plain, rgba, sizeof plain) == 0, "one cube: the image with flags differs from ref_render's");
    /* the distance in pixels: the outline moved 5e-4 pixel off the 20
       centres is still within REF_FRAGILE_EDGE_PIXELS, 2.5e-3 is not */
    v.scale = 5 * (1 + 2e-4) * sqrt(3.0) / 8;
    CHECK_MSG(ref_render_stats(g, 1, &v, tf, 2, 8, 8, REF_RULE_AVERAGE, rgba, &st, fr, msg, sizeof msg) == 0, "%s", msg);
    CHECK_MSG(st.fragile_edge == 20, "one cube, outline 5e-4 pixel off the centres: %ld pixels flagged as edge; "
              "expected 20", st.fragile_edge);
    v.scale = 5 * (1 + 1e-3) * sqrt(3.0) / 8;
    CHECK_MSG(ref_render_stats(g, 1, &v, tf, 2, 8, 8, REF_RULE_AVERAGE, rgba, &st, fr, msg, sizeof msg) == 0, "%s", msg);
    CHECK_MSG(st.fragile_edge == 0, "one cube, outline 2.5e-3 pixel off the centres: %ld pixels flagged as edge; "
              "expected none", st.fragile_edge);
    v.scale = 5 * sqrt(3.0) / 8;
    CHECK_MSG(ref_render_stats(g, 2, &v, tf, 2, 8, 8, REF_RULE_AVERAGE, rgba, &st, fr, msg, sizeof msg) == 0, "%s", msg);
    wrong_tie = 0;
    for (py = 0; py < 8; py++)
        for (px = 0; px < 8; px++) {
            double cx = px + 0.5 - 4, cy = py + 0.5 - 4;
            /* a centre on an edge goes with the side +x, then +y, of it */
            int inside = cx >= -2.5 && cx < 2.5 && cy >= -2.5 && cy < 2.5;
            wrong_tie += inside != ((fr[py * 8 + px] & REF_FRAGILE_TIE) != 0);
        }
    CHECK_MSG(wrong_tie == 0 && st.fragile_tie == 25, "two coincident cubes with different values: %ld pixels flagged "
              "as a tie, %d wrong; expected the 25 the cube covers", st.fragile_tie, wrong_tie);
    /* the two copies overlap everywhere: every segment is inside both */
    CHECK_MSG(st.overlap_segments == st.segments && st.segments >= 25 && st.overlap_pixels == 25,
              "two coincident cubes: %ld of %ld segments inside both, in %ld pixels; expected all, in the 25",
              st.overlap_segments, st.segments, st.overlap_pixels);
    g[1].scalar = s0;
    CHECK_MSG(ref_render_stats(g, 2, &v, tf, 2, 8, 8, REF_RULE_AVERAGE, rgba, &st, fr, msg, sizeof msg) == 0, "%s", msg);
    CHECK_MSG(st.fragile_tie == 0, "two identical cubes: %ld pixels flagged as a tie; expected none", st.fragile_tie);
}

/* The overlap comparisons must have met overlaps: at least a tenth of the
   reference's segments and a quarter of the lit pixels inside both grids. */
static void check_overlap(const char *name, cmp_result *res)
{
    CHECK_MSG(res->st.overlap_segments >= res->st.segments / 10,
              "%s: the reference composited %ld of %ld segments inside two grids; expected at least a tenth",
              name, res->st.overlap_segments, res->st.segments);
    CHECK_MSG(res->st.overlap_pixels >= res->lit / 4,
              "%s: %ld pixels have a segment inside two grids; expected at least a quarter of the %d lit",
              name, res->st.overlap_pixels, res->lit);
    printf("%s: the reference composited %ld of %ld segments inside two grids, in %ld pixels\n", name,
           res->st.overlap_segments, res->st.segments, res->st.overlap_pixels);
    free(res->img);
    free(res->ref);
}

/* Every check of this suite: it needs ../shared/data (the SKIP count
   without it). */
#define N_CHECKS 229

int main(void)
{
    char probe[512];
    FILE *f;
    dataset fin, post;
    int t0 = test_checks();
    snprintf(probe, sizeof probe, "%s/bluntfin/bluntfinxyz.bin", test_data_dir());
    f = fopen(probe, "rb");
    if (!f) {
        SKIP(N_CHECKS, "../shared/data is absent (set DVR_DATA): no comparison with the reference on real data");
        return test_summary();
    }
    fclose(f);
    check_flags_on_a_cube();

    if (load(&fin, "bluntfin/bluntfinxyz.bin", "bluntfin/bluntfinq.bin", DVR_P3D_DENSITY)) {
        dvr_scene *s;
        dvr_scene_desc sd;
        dvr_tf_point tf[RAMP_COUNT];
        dvr_view v;
        dvr_error err;
        memset(&sd, 0, sizeof sd);
        sd.grids = &fin.grid;
        sd.grid_count = 1;
        CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
        ramp_tf(s, tf);
        dvr_scene_destroy(s);
        memset(&v, 0, sizeof v);
        v.rotate[0] = -90; v.rotate[1] = -10;
        compare("blunt fin, perspective (-90,-10,0)", &fin.grid, &v, tf, RAMP_COUNT, 96, 96);
        compare_exact("blunt fin, perspective (-90,-10,0)", &fin.grid, &v, tf, RAMP_COUNT, 64, 64);
        {   /* a sharp transfer function: a 1% peak in density */
            static const dvr_tf_point peak[5] = { { 0.19, 0.1, 0.2, 0.9, 0.0 }, { 1.45, 0.1, 0.2, 0.9, 0.0 },
                                                  { 1.50, 1.0, 0.8, 0.1, 8.0 }, { 1.55, 0.1, 0.2, 0.9, 0.0 },
                                                  { 4.98, 0.1, 0.2, 0.9, 0.0 } };
            compare_exact("blunt fin, a 1% density peak", &fin.grid, &v, peak, 5, 64, 64);
        }
        v.rotate[0] = 30; v.rotate[1] = 50; v.scale = 1.6;
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        compare("blunt fin, orthographic (30,50,0) scale 1.6", &fin.grid, &v, tf, RAMP_COUNT, 80, 80);
        v.projection = DVR_PROJECTION_PERSPECTIVE;
        v.has_restrict_box = 1;
        v.restrict_box[0] = -3; v.restrict_box[1] = 0.5; v.restrict_box[2] = -1;
        v.restrict_box[3] = 6; v.restrict_box[4] = 5; v.restrict_box[5] = 4;
        compare("blunt fin, restrict box", &fin.grid, &v, tf, RAMP_COUNT, 80, 80);
        {   /* The view's translation and the eye distance. translate is in
               world units after the rotation; in perspective a z translation
               moves the Vbb towards the eye, which changes the projection
               (the eye is e_o - z_t from the Vbb's centre) but not the factor
               e_o of eq. (3)'s depth-to-length conversion; the eye distance
               changes both. translate[2] may be at most e_o - d/2 - 0.05 e_o
               (dvr_view). Both renderers take e_o = 2 d by default. */
            double d = vbb_diagonal(&fin.grid, 1);
            memset(&v, 0, sizeof v);
            v.rotate[0] = -70; v.rotate[1] = 15;
            v.translate[0] = 0.1 * d; v.translate[1] = -0.06 * d; v.translate[2] = 0.3 * d;
            compare("blunt fin, perspective, translate (0.1, -0.06, 0.3) d", &fin.grid, &v, tf,
                    RAMP_COUNT, 64, 64);
            memset(v.translate, 0, sizeof v.translate);
            v.eye_distance = 1.2 * d;
            compare("blunt fin, perspective, eye distance 1.2 d", &fin.grid, &v, tf, RAMP_COUNT, 64, 64);
            v.eye_distance = 3 * d;
            compare("blunt fin, perspective, eye distance 3 d", &fin.grid, &v, tf, RAMP_COUNT, 64, 64);
            /* far eye, the Vbb brought to 6 d from it: A = e_o - z_t differs
               from e_o by a quarter */
            v.eye_distance = 8 * d;
            v.translate[0] = -0.05 * d; v.translate[1] = 0.08 * d; v.translate[2] = 2 * d;
            compare("blunt fin, perspective, eye distance 8 d, translate (-0.05, 0.08, 2) d", &fin.grid, &v, tf,
                    RAMP_COUNT, 64, 64);
            /* orthographic: x, y shift the image; z and the eye distance do nothing */
            memset(&v, 0, sizeof v);
            v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            v.rotate[0] = 30; v.rotate[1] = 50; v.scale = 1.3;
            v.translate[0] = 0.12 * d; v.translate[1] = -0.08 * d; v.translate[2] = 0.5 * d;
            v.eye_distance = 5 * d;
            compare("blunt fin, orthographic, translate (0.12, -0.08, 0.5) d", &fin.grid, &v, tf,
                    RAMP_COUNT, 64, 64);
        }
        {   /* Overlapping grids: the blunt fin as two blocks whose i ranges
               overlap by 10 cells (identical points there; i runs around the
               fin's nose, so the overlap is a curved shell in front of it,
               through the bow shock), and as the first block with a coarse
               grid over the second's cells, whose faces coincide with none
               of the fine block's. The views look through the shell. The
               reference must have composited many segments inside both
               grids, or the comparison says nothing about overlaps. */
            block a, b, c;
            dvr_grid two[2];
            cmp_result res;
            sub_block(&a, &fin.grid, 0, 26);
            sub_block(&b, &fin.grid, 16, fin.grid.ni - 1);
            coarse_block(&c, &fin.grid, 16, fin.grid.ni - 1);
            memset(&v, 0, sizeof v);
            v.rotate[0] = -30; v.rotate[1] = 70; v.scale = 1.3;
            two[0] = a.g; two[1] = b.g;
            compare_grids("blunt fin as two blocks overlapping by 10 cells, perspective (-30,70,0)", two, 2, &v, tf,
                          RAMP_COUNT, 80, 80, &res);
            check_overlap("blunt fin as two blocks overlapping by 10 cells", &res);
            two[1] = c.g;
            v.rotate[0] = -20; v.rotate[1] = 110;
            compare_grids("blunt fin, a fine block and a coarse grid overlapping, perspective (-20,110,0)", two, 2, &v,
                          tf, RAMP_COUNT, 80, 80, &res);
            check_overlap("blunt fin, a fine block and a coarse grid overlapping", &res);
            block_free(&a); block_free(&b); block_free(&c);
        }
    } else CHECK(!"blunt fin did not load");
    unload(&fin);

    if (load(&post, "oxygen_post/postxyz.bin", "oxygen_post/postq.bin", DVR_P3D_VELOCITY_MAGNITUDE)) {
        /* a TF over the velocity magnitude; the post's hole (r < 0.5) and
           the space outside r = 15 must stay empty */
        static const dvr_tf_point tf[4] = { { 0.0, 0.1, 0.2, 0.9, 0.00 }, { 0.4, 0.1, 0.8, 0.6, 0.05 },
                                            { 0.9, 1.0, 0.8, 0.1, 0.15 }, { 1.4, 1.0, 0.1, 0.1, 0.40 } };
        dvr_view v;
        cmp_result whole, holed;
        double d = vbb_diagonal(&post.grid, 1);
        memset(&v, 0, sizeof v);
        v.rotate[0] = -60; v.rotate[1] = 20;
        compare("oxygen post, perspective (-60,20,0)", &post.grid, &v, tf, 4, 80, 80);
        compare_exact("oxygen post, perspective (-60,20,0)", &post.grid, &v, tf, 4, 64, 64);
        {   /* IBLANK holes. The file's IBLANK has no zeros (1, and -1 on the
               seam planes), so a block of vertices away from the wall and
               the seam is blanked here: every cell with one of them as a
               corner is a hole, with its own closed boundary inside the
               grid. The reference reads the same array (its own rule: a
               cell is a hole if any corner has iblank 0). The hole holds
               fluid of speed 0.7 .. 0.9, which the TF makes visible, and the
               view looks into it from 40 degrees off the post's axis, so the
               image must change: at
               least HOLE_PIXELS pixels by more than HOLE_CHANGE in the
               reference (measured: 828), and in dvr. Without the hole
               the same view is compared too. */
            enum { HOLE_PIXELS = 500 };
            const double HOLE_CHANGE = 0.05;
            dvr_grid g = post.grid;
            size_t n = (size_t)g.ni * g.nj * g.nk, p;
            int *ib = (int *)malloc(n * sizeof(int)), i, j, k, blanked = 0, changed_ref, changed_dvr;
            for (p = 0; p < n; p++) ib[p] = post.grid.iblank ? post.grid.iblank[p] : 1;
            for (k = 10; k <= 32; k++)              /* z 0.08 .. 4.5 of 0 .. 4.8 */
                for (j = 26; j <= 46; j++)          /* 120 .. 220 degrees round the post */
                    for (i = 24; i <= 32; i++) {    /* r 1.3 .. 5 (the post: 0.5, the grid: 15) */
                        ib[(size_t)i + (size_t)g.ni * ((size_t)j + (size_t)g.nj * k)] = 0;
                        blanked++;
                    }
            g.iblank = ib;
            v.rotate[0] = -40; v.rotate[1] = 0; v.scale = 2.5;
            compare_grids("oxygen post, perspective (-40,0,0) scale 2.5", &post.grid, 1, &v, tf, 4, 80, 80, &whole);
            compare_grids("oxygen post with an IBLANK hole, perspective (-40,0,0) scale 2.5", &g, 1, &v, tf, 4, 80, 80,
                          &holed);
            changed_ref = pixels_changed(holed.ref, whole.ref, 80 * 80, HOLE_CHANGE);
            changed_dvr = pixels_changed_f(holed.img, whole.img, 80 * 80, HOLE_CHANGE);
            CHECK_MSG(changed_ref >= HOLE_PIXELS, "oxygen post: the IBLANK hole changes %d pixels of the reference's "
                      "image by more than %g; expected at least %d", changed_ref, HOLE_CHANGE, (int)HOLE_PIXELS);
            CHECK_MSG(changed_dvr >= HOLE_PIXELS, "oxygen post: the IBLANK hole changes %d pixels of dvr's image by "
                      "more than %g; expected at least %d (the reference: %d)", changed_dvr, HOLE_CHANGE,
                      (int)HOLE_PIXELS, changed_ref);
            printf("oxygen post: %d vertices blanked; the hole changes %d pixels of the reference's image and %d of "
                   "dvr's by more than %g\n", blanked, changed_ref, changed_dvr, HOLE_CHANGE);
            free(holed.img); free(holed.ref);
            free(whole.img); free(whole.ref);
            free(ib);
        }
        v.rotate[0] = 0; v.rotate[1] = 0; v.scale = 2.5;
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        compare("oxygen post, along the axis, scale 2.5", &post.grid, &v, tf, 4, 72, 72);
        /* the translation and the eye distance on a second data set */
        memset(&v, 0, sizeof v);
        v.rotate[0] = -60; v.rotate[1] = 20;
        v.eye_distance = 3 * d;
        v.translate[0] = -0.08 * d; v.translate[1] = 0.05 * d; v.translate[2] = 0.4 * d;
        compare("oxygen post, perspective, eye distance 3 d, translate (-0.08, 0.05, 0.4) d", &post.grid, &v, tf, 4,
                64, 64);
        memset(&v, 0, sizeof v);
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        v.rotate[0] = -40; v.rotate[1] = 10; v.scale = 1.5;
        v.translate[0] = 0.1 * d; v.translate[1] = 0.07 * d;
        compare("oxygen post, orthographic, translate (0.1, 0.07, 0) d", &post.grid, &v, tf, 4, 64, 64);
    } else CHECK(!"oxygen post did not load");
    unload(&post);

    {   /* the two blunt-fin blocks of the multi-grid Plot3D set (double) in
           one scene. Their x ranges overlap, but as volumes they only abut:
           block 0's last i-plane is block 1's first (i runs round the fin's
           nose), so no segment is inside both (the reference reports how
           many are) and what this tests is the seam between two grids. The
           overlaps are tested on the blunt fin split above. */
        char px[512], pq[512];
        dvr_plot3d *xyz = NULL, *q = NULL;
        dvr_error err;
        snprintf(px, sizeof px, "%s/plot3d_multiblock_bluntfin/multi-bin.xyz", test_data_dir());
        snprintf(pq, sizeof pq, "%s/plot3d_multiblock_bluntfin/multi-bin.q", test_data_dir());
        if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK
            && dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK && xyz->block_count == 2) {
            dvr_grid g[2];
            cmp_result res;
            double *rho[2];
            dvr_tf_point tf[RAMP_COUNT];
            dvr_scene *s;
            dvr_scene_desc sd;
            dvr_view v;
            int b;
            for (b = 0; b < 2; b++) {
                const dvr_plot3d_block *k = &xyz->blocks[b];
                rho[b] = (double *)malloc(k->point_count * sizeof(double));
                CHECK(dvr_plot3d_derive(q, b, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT64, rho[b], &err) == DVR_OK
                      && dvr_plot3d_grid(xyz, b, rho[b], DVR_TYPE_FLOAT64, &g[b], &err) == DVR_OK);
            }
            memset(&sd, 0, sizeof sd);
            sd.grids = g; sd.grid_count = 2;
            CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
            ramp_tf(s, tf);
            dvr_scene_destroy(s);
            memset(&v, 0, sizeof v);
            v.rotate[0] = -90; v.rotate[1] = -10;
            compare_grids("two-block blunt fin, perspective (-90,-10,0)", g, 2, &v, tf, RAMP_COUNT, 96, 96,
                          &res);
            printf("two-block blunt fin, perspective: %ld of %ld segments inside both blocks\n", res.st.overlap_segments,
                   res.st.segments);
            free(res.img); free(res.ref);
            v.rotate[0] = 35; v.rotate[1] = 60; v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            compare_grids("two-block blunt fin, orthographic (35,60,0)", g, 2, &v, tf, RAMP_COUNT, 80, 80, NULL);
            free(rho[0]); free(rho[1]);
        } else CHECK_MSG(0, "the multi-block Plot3D set: expected 2 blocks and their Q read, got %d blocks (%s)",
                         xyz ? xyz->block_count : 0, err.message);
        dvr_plot3d_free(xyz);
        dvr_plot3d_free(q);
    }
    {   /* the tetrahedral post (VTK legacy), and the bullet: a body inside a box
           (AFLR3; non-convex with an internal boundary, so sight lines through
           the body must get only the segments outside it) */
        char path[512];
        dvr_io_mesh m;
        dvr_error err;
        snprintf(path, sizeof path, "%s/post_tetra_vtk/post.vtk", test_data_dir());
        if (dvr_io_vtk_read(path, NULL, &m, &err) == DVR_OK) {
            dvr_tf_point tf[RAMP_COUNT];
            dvr_scene *s;
            dvr_scene_desc sd;
            dvr_view v;
            memset(&sd, 0, sizeof sd);
            sd.grids = &m.grid; sd.grid_count = 1;
            CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
            ramp_tf(s, tf);
            dvr_scene_destroy(s);
            memset(&v, 0, sizeof v);
            v.rotate[0] = -60; v.rotate[1] = 20;
            /* post.vtk has a non-conforming seam (coincident faces split along
               different diagonals): at equal depth either order is right, and
               the two renderers may differ there by up to ~1e-3 */
            compare("post.vtk, perspective (-60,20,0)", &m.grid, &v, tf, RAMP_COUNT, 96, 96);
            v.rotate[0] = 0; v.rotate[1] = 0; v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            compare("post.vtk, orthographic along z", &m.grid, &v, tf, RAMP_COUNT, 96, 96);
            dvr_io_mesh_free(&m);
        } else CHECK_MSG(0, "post.vtk could not be read: %s", err.message);
        snprintf(path, sizeof path, "%s/bullet_ugrid/bullet-inviscid.ugrid", test_data_dir());
        if (dvr_io_ugrid_read(path, DVR_IO_UGRID_DISTANCE, &m, &err) == DVR_OK) {
            /* distance from the centroid; the body is near the middle of the
               [-100, 100]^3 box: zoom in on it, orthographic (a perspective eye
               would sit inside the grid), with a transfer function for the near field */
            static const dvr_tf_point tf[3] = { { 0, 1.0, 0.3, 0.1, 0.8 }, { 5, 0.2, 0.8, 0.3, 0.2 }, { 200, 0.1, 0.2, 1.0, 0.0 } };
            dvr_view v;
            memset(&v, 0, sizeof v);
            v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            v.has_restrict_box = 1;
            v.restrict_box[0] = -1; v.restrict_box[1] = -2; v.restrict_box[2] = -2;
            v.restrict_box[3] = 6;  v.restrict_box[4] = 2;  v.restrict_box[5] = 2;
            v.rotate[0] = 90;
            compare("bullet, orthographic, zoomed on the body", &m.grid, &v, tf, 3, 80, 80);
            v.rotate[0] = 30; v.rotate[1] = 40;
            compare("bullet, orthographic (30,40,0)", &m.grid, &v, tf, 3, 80, 80);
            memset(&v, 0, sizeof v);
            compare("bullet, whole box, perspective", &m.grid, &v, tf, 3, 64, 64);
            dvr_io_mesh_free(&m);
        } else CHECK_MSG(0, "the bullet mesh could not be read: %s", err.message);
    }
    {   /* a lit surface among a volume, in perspective: the headlight follows
           each pixel's sight line in both renderers */
        static double x[8], y[8], z[8], sc[8];
        static double sx[4] = { 0.1, 0.9, 0.9, 0.1 }, sy[4] = { 0.15, 0.1, 0.85, 0.9 }, sz[4] = { 0.3, 0.45, 0.6, 0.4 };
        static int tri[6] = { 0, 1, 2, 0, 2, 3 };
        static const dvr_tf_point tf[2] = { { 0, 0.2, 0.4, 1.0, 0.8 }, { 1, 1.0, 0.6, 0.2, 2.0 } };
        dvr_grid g[2];
        dvr_view v;
        int k;
        for (k = 0; k < 8; k++) { x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1; sc[k] = 0.5 * x[k] + 0.5 * z[k]; }
        memset(g, 0, sizeof g);
        g[0].kind = DVR_GRID_CURVILINEAR; g[0].type = DVR_TYPE_FLOAT64;
        g[0].ni = g[0].nj = g[0].nk = 2; g[0].x = x; g[0].y = y; g[0].z = z; g[0].scalar = sc;
        g[1].kind = DVR_GRID_SURFACE; g[1].type = DVR_TYPE_FLOAT64;
        g[1].point_count = 4; g[1].x = sx; g[1].y = sy; g[1].z = sz;
        g[1].triangle_count = 2; g[1].triangles = tri;
        g[1].color[0] = 0.9f; g[1].color[1] = 0.7f; g[1].color[2] = 0.2f; g[1].color[3] = 0.6f;
        memset(&v, 0, sizeof v);
        v.rotate[0] = 35; v.rotate[1] = -25; v.scale = 1.4;
        compare_grids("a half-transparent surface in a cube, perspective", g, 2, &v, tf, 2, 64, 64, NULL);
    }
    CHECKS_RAN(t0, N_CHECKS, "the comparison with the reference");
    return test_summary();
}
