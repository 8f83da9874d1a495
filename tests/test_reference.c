/* test_reference.c - the reference ray caster (tools/raycast_ref.h) against
   closed forms. Nothing here calls dvr.h's renderer: the reference is what
   the renderer's tests compare against, so it is checked on its own.

   Every expected value is computed here, independently of the reference:
   pixel rays from the view rules (paper §6, written again), chord lengths
   from slab and convex-prism clipping, and the average rule evaluated by
   hand along the ray.

       gcc -std=c99 -O2 -Wall -Wextra -Wpedantic tests/test_reference.c -lm */
#include "../tools/raycast_ref.h"
#include "test.h"

#include <stdint.h>
#include <string.h>

#define T_PI 3.14159265358979323846
#define T_REL 1e-9       /* relative error allowed on alpha and colour */
#define T_ABS 1e-15      /* absolute error allowed where the closed form is 0 */

/* ---- grids ---------------------------------------------------------------- */

typedef struct tgrid {
    dvr_grid g;
    double *x, *y, *z, *s;
    float *xf, *yf, *zf, *sf;
    int *iblank;
} tgrid;

static void *t_alloc(size_t n)
{
    void *p = calloc(n ? n : 1, 1);
    if (!p) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    return p;
}

static void tgrid_free(tgrid *t)
{
    free(t->x); free(t->y); free(t->z); free(t->s);
    free(t->xf); free(t->yf); free(t->zf); free(t->sf);
    free(t->iblank);
    memset(t, 0, sizeof *t);
}

/* A curvilinear grid on the tensor product of three axis arrays; scalar
   s(x, y, z). */
static tgrid t_box_grid(int ni, int nj, int nk, const double *ax, const double *ay,
                        const double *az, double (*scalar)(const double *p))
{
    tgrid t;
    size_t n = (size_t)ni * nj * nk, v;
    memset(&t, 0, sizeof t);
    t.x = (double *)t_alloc(n * sizeof(double));
    t.y = (double *)t_alloc(n * sizeof(double));
    t.z = (double *)t_alloc(n * sizeof(double));
    t.s = (double *)t_alloc(n * sizeof(double));
    for (v = 0; v < n; v++) {
        double p[3];
        p[0] = ax[v % ni];
        p[1] = ay[(v / ni) % nj];
        p[2] = az[v / ((size_t)ni * nj)];
        t.x[v] = p[0];
        t.y[v] = p[1];
        t.z[v] = p[2];
        t.s[v] = scalar ? scalar(p) : 1.0;
    }
    t.g.kind = DVR_GRID_CURVILINEAR;
    t.g.type = DVR_TYPE_FLOAT64;
    t.g.ni = ni;
    t.g.nj = nj;
    t.g.nk = nk;
    t.g.x = t.x;
    t.g.y = t.y;
    t.g.z = t.z;
    t.g.scalar = t.s;
    return t;
}

/* The same grid as float32 (the caller keeps coordinates float-exact). */
static void t_to_float(tgrid *t)
{
    size_t n = (size_t)t->g.ni * t->g.nj * t->g.nk, v;
    t->xf = (float *)t_alloc(n * sizeof(float));
    t->yf = (float *)t_alloc(n * sizeof(float));
    t->zf = (float *)t_alloc(n * sizeof(float));
    t->sf = (float *)t_alloc(n * sizeof(float));
    for (v = 0; v < n; v++) {
        t->xf[v] = (float)t->x[v];
        t->yf[v] = (float)t->y[v];
        t->zf[v] = (float)t->z[v];
        t->sf[v] = (float)t->s[v];
    }
    t->g.type = DVR_TYPE_FLOAT32;
    t->g.x = t->xf;
    t->g.y = t->yf;
    t->g.z = t->zf;
    t->g.scalar = t->sf;
}

static void t_axis(double *a, int n, double lo, double hi)
{
    int i;
    for (i = 0; i < n; i++) a[i] = i == n - 1 ? hi : lo + (hi - lo) * i / (n - 1);
}

/* ---- the view, written again from the contract ---------------------------- */

/* Right-handed rotation of v about one axis by deg degrees. */
static void t_rotate_axis(double v[3], int axis, double deg)
{
    double a = deg * T_PI / 180, c = cos(a), s = sin(a), p, q;
    int i = (axis + 1) % 3, j = (axis + 2) % 3;   /* x: (y, z), y: (z, x), z: (x, y) */
    p = v[i];
    q = v[j];
    v[i] = c * p - s * q;
    v[j] = s * p + c * q;
}

/* R^T v for R = Rz Ry Rx: undo Rz, then Ry, then Rx. */
static void t_view_to_world(const dvr_view *view, double v[3])
{
    t_rotate_axis(v, 2, -view->rotate[2]);
    t_rotate_axis(v, 1, -view->rotate[1]);
    t_rotate_axis(v, 0, -view->rotate[0]);
}

/* The world ray of pixel (px, py): origin o (the eye in perspective) and a
   unit direction. vbb: the visibility bounding box. */
static void t_pixel_ray(const dvr_view *view, const double vbb[6], int W, int H, int px, int py,
                        double o[3], double dir[3])
{
    double c[3], d, s = view->scale != 0 ? view->scale : 1, xs = px + 0.5 - W / 2.0,
           ys = py + 0.5 - H / 2.0, len;
    int a;
    for (a = 0; a < 3; a++) c[a] = (vbb[a] + vbb[a + 3]) / 2;
    d = sqrt((vbb[3] - vbb[0]) * (vbb[3] - vbb[0]) + (vbb[4] - vbb[1]) * (vbb[4] - vbb[1]) +
             (vbb[5] - vbb[2]) * (vbb[5] - vbb[2]));
    if (view->projection == DVR_PROJECTION_ORTHOGRAPHIC) {
        double pix = s * H / d;   /* pixels per world unit */
        o[0] = xs / pix - view->translate[0];
        o[1] = ys / pix - view->translate[1];
        o[2] = 0;
        dir[0] = 0;
        dir[1] = 0;
        dir[2] = -1;
    } else {
        double e_o = view->eye_distance != 0 ? view->eye_distance : 2 * d;
        double e_s = e_o * s * H / d;
        o[0] = -view->translate[0];
        o[1] = -view->translate[1];
        o[2] = e_o - view->translate[2];
        dir[0] = xs / e_s;
        dir[1] = ys / e_s;
        dir[2] = -1;
    }
    t_view_to_world(view, o);
    t_view_to_world(view, dir);
    len = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (a = 0; a < 3; a++) {
        o[a] += c[a];
        dir[a] /= len;
    }
}

/* ---- closed forms ---------------------------------------------------------- */

/* The parameter interval of the line o + t dir inside an axis-aligned box
   (slab method); 0 if it misses. */
static int t_slab(const double box[6], const double o[3], const double dir[3], double *t0,
                  double *t1)
{
    double lo = -1e300, hi = 1e300;
    int a;
    for (a = 0; a < 3; a++) {
        if (fabs(dir[a]) < 1e-300) {
            if (o[a] < box[a] || o[a] > box[a + 3]) return 0;
            continue;
        }
        {
            double p = (box[a] - o[a]) / dir[a], q = (box[a + 3] - o[a]) / dir[a];
            if (p > q) { double x = p; p = q; q = x; }
            if (p > lo) lo = p;
            if (q < hi) hi = q;
        }
    }
    if (hi < lo) return 0;
    *t0 = lo;
    *t1 = hi;
    return 1;
}

static double t_box_chord(const double box[6], const double o[3], const double dir[3])
{
    double t0, t1;
    return t_slab(box, o, dir, &t0, &t1) ? t1 - t0 : 0;
}

/* The chord of the line through the prism {(x, y) in a convex polygon (n
   vertices, counter-clockwise), z0 <= z <= z1} (Cyrus-Beck). */
static double t_prism_chord(const double *px, const double *py, int n, double z0, double z1,
                            const double o[3], const double dir[3])
{
    double lo = -1e300, hi = 1e300;
    int j;
    for (j = 0; j < n; j++) {
        int k = (j + 1) % n;
        double ex = px[k] - px[j], ey = py[k] - py[j];
        /* inside: ex*(y - py) - ey*(x - px) >= 0 */
        double f0 = ex * (o[1] - py[j]) - ey * (o[0] - px[j]);
        double f1 = ex * dir[1] - ey * dir[0];
        if (f1 == 0) {
            if (f0 < 0) return 0;
        } else if (f1 > 0) {
            if (-f0 / f1 > lo) lo = -f0 / f1;
        } else {
            if (-f0 / f1 < hi) hi = -f0 / f1;
        }
    }
    if (dir[2] == 0) {
        if (o[2] < z0 || o[2] > z1) return 0;
    } else {
        double p = (z0 - o[2]) / dir[2], q = (z1 - o[2]) / dir[2];
        if (p > q) { double x = p; p = q; q = x; }
        if (p > lo) lo = p;
        if (q < hi) hi = q;
    }
    return hi > lo ? hi - lo : 0;
}

/* ---- comparing images ------------------------------------------------------ */

typedef struct tstats {
    double worst;        /* the largest error relative to the tolerance */
    int worst_px, worst_py, worst_c;
    double worst_got, worst_want;
    int hit, miss;       /* pixels with expected alpha > 0 and == 0 */
} tstats;

static void t_stats_init(tstats *st)
{
    memset(st, 0, sizeof *st);
    st->worst_px = -1;
}

static void t_stats_add(tstats *st, int px, int py, int c, double got, double want)
{
    double tol = T_REL * fabs(want) + T_ABS, e = fabs(got - want) / tol;
    if (!(e <= st->worst)) {   /* also catches NaN */
        st->worst = e != e ? 1e300 : e;
        st->worst_px = px;
        st->worst_py = py;
        st->worst_c = c;
        st->worst_got = got;
        st->worst_want = want;
    }
}

static void t_stats_check(const tstats *st, const char *name, int need_hit, int need_miss)
{
    CHECK_MSG(st->worst <= 1, "%s: pixel (%d, %d) channel %d: got %.17g, expected %.17g", name,
              st->worst_px, st->worst_py, st->worst_c, st->worst_got, st->worst_want);
    if (need_hit) CHECK_MSG(st->hit > 0, "%s: no pixel sees the volume", name);
    if (need_miss) CHECK_MSG(st->miss > 0, "%s: every pixel sees the volume", name);
}

/* Constant tau and colour: pixel alpha = 1 - exp(-tau L), colour = col*alpha. */
static void t_add_pixel_constant(tstats *st, const double *rgba, int W, int px, int py, double L,
                                 double tau, const double col[3])
{
    const double *p = rgba + 4 * ((size_t)py * W + px);
    double alpha = L > 0 ? -expm1(-tau * L) : 0;
    int c;
    for (c = 0; c < 3; c++) t_stats_add(st, px, py, c, p[c], col[c] * alpha);
    t_stats_add(st, px, py, 3, p[3], alpha);
    if (alpha > 0) st->hit++;
    else st->miss++;
}

typedef double (*t_chord_fn)(const void *ctx, const double o[3], const double dir[3]);

/* Renders with the reference and compares every pixel with the chord rule. */
static void t_check_chords(const char *name, const dvr_grid *grids, size_t n, const dvr_view *view,
                           const double vbb[6], int W, int H, t_chord_fn chord, const void *ctx)
{
    static const double col[3] = { 0.25, 0.5, 0.75 };
    const double tau = 1.7;
    dvr_tf_point tf[1];
    double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    char msg[256];
    int rc, px, py;
    tstats st;
    tf[0].value = 1;
    tf[0].r = col[0];
    tf[0].g = col[1];
    tf[0].b = col[2];
    tf[0].tau = tau;
    rc = ref_render(grids, n, view, tf, 1, W, H, rgba, msg, sizeof msg);
    CHECK_MSG(rc == 0, "%s: ref_render failed: %s", name, msg);
    if (rc == 0) {
        t_stats_init(&st);
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                double o[3], dir[3];
                t_pixel_ray(view, vbb, W, H, px, py, o, dir);
                t_add_pixel_constant(&st, rgba, W, px, py, chord(ctx, o, dir), tau, col);
            }
        t_stats_check(&st, name, 1, 1);
    }
    free(rgba);
}

static double t_chord_box(const void *ctx, const double o[3], const double dir[3])
{
    return t_box_chord((const double *)ctx, o, dir);
}

/* ---- views ----------------------------------------------------------------- */

static dvr_view t_view(double rx, double ry, double rz, int ortho)
{
    dvr_view v;
    memset(&v, 0, sizeof v);
    v.rotate[0] = rx;
    v.rotate[1] = ry;
    v.rotate[2] = rz;
    v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
    return v;
}

static const double t_rotations[][3] = {
    { 0, 0, 0 }, { 30, 40, 50 }, { -90, -10, 0 }, { 17, -123, 211 }, { 45, 45, 0 },
    { 0, 35.26438968275465, 45 }, { 90, 0, 0 }, { 12.5, 170, -33 },
};
#define T_NROT (sizeof t_rotations / sizeof t_rotations[0])

/* The views every chord test runs: each rotation orthographic and
   perspective, plus perspective views with scale, translation and a near
   eye. */
static int t_views(dvr_view *out, int cap)
{
    int n = 0;
    size_t r;
    for (r = 0; r < T_NROT && n + 2 <= cap; r++) {
        out[n++] = t_view(t_rotations[r][0], t_rotations[r][1], t_rotations[r][2], 1);
        out[n++] = t_view(t_rotations[r][0], t_rotations[r][1], t_rotations[r][2], 0);
    }
    if (n + 3 <= cap) {
        dvr_view v = t_view(20, -30, 10, 0);
        v.scale = 1.6;
        v.translate[0] = 0.11;
        v.translate[1] = -0.07;
        v.translate[2] = 0.2;
        out[n++] = v;
        v = t_view(-40, 25, 70, 0);
        v.eye_distance = 0.0;      /* default 2d */
        v.translate[2] = -1.0;     /* eye farther away */
        out[n++] = v;
        v = t_view(5, 60, -15, 1);
        v.scale = 0.7;
        v.translate[0] = 0.2;
        v.translate[1] = 0.1;
        out[n++] = v;
    }
    return n;
}

static const char *t_view_name(char *buf, size_t n, const char *what, const dvr_view *v)
{
    snprintf(buf, n, "%s %s rot (%g, %g, %g) scale %g tr (%g, %g, %g)", what,
             v->projection == DVR_PROJECTION_ORTHOGRAPHIC ? "ortho" : "persp", v->rotate[0],
             v->rotate[1], v->rotate[2], v->scale, v->translate[0], v->translate[1],
             v->translate[2]);
    return buf;
}

/* ---- the tests ------------------------------------------------------------- */

/* One hex cell (the unit cube), then the same cube as 8^3 cells, in
   float64 and float32: alpha = 1 - exp(-tau * chord). */
static void test_cube(void)
{
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 };
    dvr_view views[32];
    int nv = t_views(views, 32), i, cells, flt;
    for (cells = 1; cells <= 8; cells *= 8)
        for (flt = 0; flt < 2; flt++) {
            double ax[9];
            tgrid g;
            t_axis(ax, cells + 1, 0, 1);
            g = t_box_grid(cells + 1, cells + 1, cells + 1, ax, ax, ax, NULL);
            if (flt) t_to_float(&g);
            for (i = 0; i < nv; i++) {
                char name[200], what[64];
                snprintf(what, sizeof what, "cube %d^3 cells %s", cells, flt ? "float32" : "float64");
                t_check_chords(t_view_name(name, sizeof name, what, &views[i]), &g.g, 1, &views[i],
                               unit, 41, 30, t_chord_box, unit);
            }
            tgrid_free(&g);
        }
}

/* The 1-cell and 8^3-cell cubes give the same image (to rounding). */
static void test_cube_subdivided_same(void)
{
    double a2[2] = { 0, 1 }, a9[9];
    tgrid g1, g8;
    dvr_tf_point tf[1] = { { 1, 0.9, 0.3, 0.1, 2.5 } };
    dvr_view views[32];
    int nv = t_views(views, 32), i, W = 37, H = 29;
    double *im1 = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    double *im8 = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    t_axis(a9, 9, 0, 1);
    g1 = t_box_grid(2, 2, 2, a2, a2, a2, NULL);
    g8 = t_box_grid(9, 9, 9, a9, a9, a9, NULL);
    for (i = 0; i < nv; i++) {
        char msg[256];
        double worst = 0;
        size_t k;
        int r1 = ref_render(&g1.g, 1, &views[i], tf, 1, W, H, im1, msg, sizeof msg);
        int r8 = ref_render(&g8.g, 1, &views[i], tf, 1, W, H, im8, msg, sizeof msg);
        CHECK(r1 == 0 && r8 == 0);
        for (k = 0; k < (size_t)W * H * 4; k++) {
            double e = fabs(im1[k] - im8[k]) / (T_REL * fabs(im1[k]) + T_ABS);
            if (!(e <= worst)) worst = e != e ? 1e300 : e;
        }
        CHECK_MSG(worst <= 1, "1 cell vs 8^3 cells, view %d: error %g x tolerance", i, worst);
    }
    tgrid_free(&g1);
    tgrid_free(&g8);
    free(im1);
    free(im8);
}

/* Pixel rays exactly through lattice vertices, edges and face diagonals:
   2^3 cells seen along z with odd image sides put the centre pixel's ray
   on the line x = y = 0.5 (through the boundary vertices where 8 boundary
   triangles meet), and the pixels with px = py on the diagonals of the
   z faces. Each crossing must count once. Also a left-handed lattice
   (i running towards -x), whose enter/leave must come from the geometry. */
static void test_edges_and_handedness(void)
{
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 };
    double a3[3] = { 0, 0.5, 1 }, rev[5] = { 1, 0.75, 0.5, 0.25, 0 }, a5[5];
    tgrid g = t_box_grid(3, 3, 3, a3, a3, a3, NULL), lh;
    int proj, i, nv;
    dvr_view views[32];
    t_axis(a5, 5, 0, 1);
    for (proj = 0; proj < 2; proj++) {
        char name[200];
        dvr_view v = t_view(0, 0, 0, proj == 0);
        dvr_tf_point tf[1] = { { 1, 1, 1, 1, 1.3 } };
        double rgba[31 * 31 * 4];
        t_check_chords(t_view_name(name, sizeof name, "rays on edges", &v), &g.g, 1, &v, unit, 31,
                       31, t_chord_box, unit);
        CHECK(ref_render(&g.g, 1, &v, tf, 1, 31, 31, rgba, NULL, 0) == 0);
        CHECK_NEAR(rgba[4 * (15 * 31 + 15) + 3], -expm1(-1.3), 1e-14);
    }
    lh = t_box_grid(5, 3, 5, rev, a3, a5, NULL);
    nv = t_views(views, 32);
    for (i = 0; i < nv; i++) {
        char name[200];
        t_check_chords(t_view_name(name, sizeof name, "left-handed", &views[i]), &lh.g, 1, &views[i],
                       unit, 31, 31, t_chord_box, unit);
    }
    tgrid_free(&g);
    tgrid_free(&lh);
}

/* O-grid annulus: i radial (r 0.5 .. 1.5, 4 cells), j around (32 cells, the
   points at j = 0 and j = 32 coincide), k axial (z 0 .. 1, 2 cells). The
   volume is the prism over the outer 32-gon minus the prism over the inner
   32-gon. */
#define ANN_NI 5
#define ANN_NJ 33
#define ANN_NK 3
typedef struct tannulus {
    double ox[ANN_NJ - 1], oy[ANN_NJ - 1], ix[ANN_NJ - 1], iy[ANN_NJ - 1];
    double z0, z1;
} tannulus;

static double t_chord_annulus(const void *ctx, const double o[3], const double dir[3])
{
    const tannulus *a = (const tannulus *)ctx;
    return t_prism_chord(a->ox, a->oy, ANN_NJ - 1, a->z0, a->z1, o, dir) -
           t_prism_chord(a->ix, a->iy, ANN_NJ - 1, a->z0, a->z1, o, dir);
}

/* Inside the polygon ring, by edge tests (for a view along z). */
static int t_in_convex(const double *px, const double *py, int n, double x, double y)
{
    int j;
    for (j = 0; j < n; j++) {
        int k = (j + 1) % n;
        if ((px[k] - px[j]) * (y - py[j]) - (py[k] - py[j]) * (x - px[j]) < 0) return 0;
    }
    return 1;
}

static void test_annulus(void)
{
    size_t n = (size_t)ANN_NI * ANN_NJ * ANN_NK, v;
    double *x = (double *)t_alloc(n * sizeof(double)), *y = (double *)t_alloc(n * sizeof(double));
    double *z = (double *)t_alloc(n * sizeof(double)), *s = (double *)t_alloc(n * sizeof(double));
    tannulus ann;
    dvr_grid g;
    dvr_view views[32];
    double vbb[6], xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    int i, j, k, nv;
    for (k = 0; k < ANN_NK; k++)
        for (j = 0; j < ANN_NJ; j++)
            for (i = 0; i < ANN_NI; i++) {
                int jj = j == ANN_NJ - 1 ? 0 : j;            /* the seam: same points */
                double th = 2 * T_PI * jj / (ANN_NJ - 1), r = 0.5 + 1.0 * i / (ANN_NI - 1);
                v = (size_t)i + ANN_NI * ((size_t)j + ANN_NJ * (size_t)k);
                x[v] = r * cos(th);
                y[v] = r * sin(th);
                z[v] = (double)k / (ANN_NK - 1);
                s[v] = 1;
            }
    for (j = 0; j < ANN_NJ - 1; j++) {
        size_t vo = ANN_NI - 1 + ANN_NI * (size_t)j, vi = ANN_NI * (size_t)j;
        ann.ox[j] = x[vo];
        ann.oy[j] = y[vo];
        ann.ix[j] = x[vi];
        ann.iy[j] = y[vi];
        if (x[vo] < xmin) xmin = x[vo];
        if (x[vo] > xmax) xmax = x[vo];
        if (y[vo] < ymin) ymin = y[vo];
        if (y[vo] > ymax) ymax = y[vo];
    }
    ann.z0 = 0;
    ann.z1 = 1;
    vbb[0] = xmin; vbb[1] = ymin; vbb[2] = 0;
    vbb[3] = xmax; vbb[4] = ymax; vbb[5] = 1;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_CURVILINEAR;
    g.type = DVR_TYPE_FLOAT64;
    g.ni = ANN_NI;
    g.nj = ANN_NJ;
    g.nk = ANN_NK;
    g.x = x;
    g.y = y;
    g.z = z;
    g.scalar = s;

    /* along z, orthographic: L = height inside the ring, 0 in the hole */
    {
        static const double col[3] = { 0.25, 0.5, 0.75 };
        dvr_tf_point tf[1] = { { 1, 0.25, 0.5, 0.75, 1.7 } };
        dvr_view view = t_view(0, 0, 0, 1);
        int W = 64, H = 64, px, py, in_hole = 0, in_ring = 0;
        double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
        char msg[256];
        tstats st;
        CHECK(ref_render(&g, 1, &view, tf, 1, W, H, rgba, msg, sizeof msg) == 0);
        t_stats_init(&st);
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                double o[3], dir[3], L;
                int inside;
                t_pixel_ray(&view, vbb, W, H, px, py, o, dir);
                inside = t_in_convex(ann.ox, ann.oy, ANN_NJ - 1, o[0], o[1]) &&
                         !t_in_convex(ann.ix, ann.iy, ANN_NJ - 1, o[0], o[1]);
                L = inside ? 1.0 : 0.0;
                if (!inside && t_in_convex(ann.ix, ann.iy, ANN_NJ - 1, o[0], o[1])) in_hole++;
                if (inside) in_ring++;
                t_add_pixel_constant(&st, rgba, W, px, py, L, 1.7, col);
            }
        t_stats_check(&st, "annulus along z", 1, 1);
        CHECK(in_hole > 20 && in_ring > 200);
        free(rgba);
    }
    /* any view: the difference of the two prism chords */
    nv = t_views(views, 32);
    for (i = 0; i < nv; i++) {
        char name[200];
        t_check_chords(t_view_name(name, sizeof name, "annulus", &views[i]), &g, 1, &views[i], vbb,
                       48, 40, t_chord_annulus, &ann);
    }
    free(x);
    free(y);
    free(z);
    free(s);
}

/* A 6^3-vertex grid on the unit cube with iblank 0 at the vertices with i,
   j, k in {2, 3}: cells 1..3 in every direction are holes, the box
   [0.2, 0.8]^3. L = chord(cube) - chord(hole). Curvilinear and rectilinear. */
typedef struct thole {
    double outer[6], hole[6];
} thole;

static double t_chord_hole(const void *ctx, const double o[3], const double dir[3])
{
    const thole *h = (const thole *)ctx;
    return t_box_chord(h->outer, o, dir) - t_box_chord(h->hole, o, dir);
}

static void test_iblank_hole(void)
{
    static const thole h = { { 0, 0, 0, 1, 1, 1 }, { 0.2, 0.2, 0.2, 0.8, 0.8, 0.8 } };
    double ax[6];
    int *ib = (int *)t_alloc(216 * sizeof(int));
    int i, j, k, nv, rect;
    dvr_view views[32];
    tgrid g;
    t_axis(ax, 6, 0, 1);
    for (k = 0; k < 6; k++)
        for (j = 0; j < 6; j++)
            for (i = 0; i < 6; i++)
                ib[i + 6 * (j + 6 * k)] = (i == 2 || i == 3) && (j == 2 || j == 3) && (k == 2 || k == 3) ? 0 : 1;
    /* iblank values other than 0 (Plot3D's -1, 2) are not holes */
    ib[0] = -1;
    ib[5] = 2;
    g = t_box_grid(6, 6, 6, ax, ax, ax, NULL);
    g.g.iblank = ib;
    for (rect = 0; rect < 2; rect++) {
        dvr_grid gr = g.g;
        if (rect) {
            gr.kind = DVR_GRID_RECTILINEAR;
            gr.x = ax;
            gr.y = ax;
            gr.z = ax;
        }
        /* along each axis, orthographic */
        {
            static const double rots[3][3] = { { 0, 0, 0 }, { 90, 0, 0 }, { 0, 90, 0 } };
            int r;
            for (r = 0; r < 3; r++) {
                char name[200];
                dvr_view v = t_view(rots[r][0], rots[r][1], rots[r][2], 1);
                t_check_chords(t_view_name(name, sizeof name, rect ? "hole rectilinear" : "hole", &v),
                               &gr, 1, &v, h.outer, 50, 50, t_chord_hole, &h);
            }
        }
        nv = t_views(views, 32);
        for (i = 0; i < nv; i++) {
            char name[200];
            t_check_chords(t_view_name(name, sizeof name, rect ? "hole rectilinear" : "hole", &views[i]),
                           &gr, 1, &views[i], h.outer, 40, 40, t_chord_hole, &h);
        }
    }
    /* the hole along z really is 0.6 long: the centre pixel has L = 0.4 */
    {
        dvr_tf_point tf[1] = { { 1, 1, 1, 1, 1.0 } };
        dvr_view v = t_view(0, 0, 0, 1);
        double rgba[4 * 4 * 4];
        char msg[256];
        CHECK(ref_render(&g.g, 1, &v, tf, 1, 4, 4, rgba, msg, sizeof msg) == 0);
        /* pixel (1, 1) sits at x = y = 0.5 - 0.5/(4/sqrt(3)) = 0.283 */
        CHECK_NEAR(rgba[4 * (1 * 4 + 1) + 3], -expm1(-0.4), 1e-14);
        CHECK_NEAR(rgba[4 * (0 * 4 + 0) + 3], 0.0, 0.0); /* x = -0.149: outside */
    }
    tgrid_free(&g);
    free(ib);
}

/* A NaN coordinate or scalar makes the cells around that vertex holes.
   (The hole's faces are kept off the Vbb's centre planes: a pixel ray that
   runs inside a hole's face has no unambiguous closed form.) */
static void test_nonfinite_holes(void)
{
    static const thole h = { { 0, 0, 0, 1, 1, 1 }, { 0, 0, 0, 0.375, 0.375, 0.375 } };
    double ax[3] = { 0, 0.375, 1 };
    dvr_view views[32];
    int nv = t_views(views, 32), i, which;
    for (which = 0; which < 2; which++) {
        tgrid g = t_box_grid(3, 3, 3, ax, ax, ax, NULL);
        if (which == 0) g.x[0] = NAN;   /* only cell (0, 0, 0) has vertex 0 */
        else g.s[0] = NAN;
        for (i = 0; i < nv; i++) {
            char name[200];
            t_check_chords(t_view_name(name, sizeof name, which ? "NaN scalar" : "NaN coordinate",
                                       &views[i]),
                           &g.g, 1, &views[i], h.outer, 34, 36, t_chord_hole, &h);
        }
        tgrid_free(&g);
    }
}

/* A restrict box cutting the cube: L = chord(box ∩ cube); the Vbb is that
   intersection. Also a box inside the cube, and one holding all of it. */
static void test_restrict_box(void)
{
    static const double boxes[3][6] = {
        { 0.3, -0.5, 0.2, 1.7, 0.6, 0.9 },
        { 0.25, 0.3, 0.35, 0.75, 0.7, 0.65 },
        { -1, -2, -3, 4, 5, 6 },
    };
    double ax[4] = { 0, 0.3, 0.55, 1 };
    tgrid g = t_box_grid(4, 4, 4, ax, ax, ax, NULL);
    dvr_view views[32];
    int nv = t_views(views, 32), i, b;
    for (b = 0; b < 3; b++) {
        double cut[6];
        int a;
        for (a = 0; a < 3; a++) {
            cut[a] = boxes[b][a] > 0 ? boxes[b][a] : 0;
            cut[a + 3] = boxes[b][a + 3] < 1 ? boxes[b][a + 3] : 1;
        }
        for (i = 0; i < nv; i++) {
            char name[200], what[64];
            dvr_view v = views[i];
            v.has_restrict_box = 1;
            memcpy(v.restrict_box, boxes[b], sizeof v.restrict_box);
            snprintf(what, sizeof what, "restrict box %d", b);
            t_check_chords(t_view_name(name, sizeof name, what, &v), &g.g, 1, &v, cut, 40, 34,
                           t_chord_box, cut);
        }
    }
    tgrid_free(&g);
}

static double t_chord_two(const void *ctx, const double o[3], const double dir[3])
{
    const thole *h = (const thole *)ctx;   /* two boxes */
    return t_box_chord(h->outer, o, dir) + t_box_chord(h->hole, o, dir);
}

/* Two grids: disjoint (the chords add) and overlapping (the union counts
   once). */
static void test_two_grids(void)
{
    double a01[3] = { 0, 0.5, 1 }, ashift[2] = { 1.5, 2.5 }, aover[4] = { 0.5, 0.8, 1.1, 1.5 };
    tgrid g[3];
    dvr_grid pair[2];
    dvr_view views[32];
    int nv = t_views(views, 32), i;
    static const thole two = { { 0, 0, 0, 1, 1, 1 }, { 1.5, 0, 0, 2.5, 1, 1 } };
    static const double all_disjoint[6] = { 0, 0, 0, 2.5, 1, 1 };
    static const double uni[6] = { 0, 0, 0, 1.5, 1, 1 };
    g[0] = t_box_grid(3, 3, 3, a01, a01, a01, NULL);
    g[1] = t_box_grid(2, 3, 3, ashift, a01, a01, NULL);
    g[2] = t_box_grid(4, 3, 3, aover, a01, a01, NULL);
    for (i = 0; i < nv; i++) {
        char name[200];
        pair[0] = g[0].g;
        pair[1] = g[1].g;
        t_check_chords(t_view_name(name, sizeof name, "two disjoint grids", &views[i]), pair, 2,
                       &views[i], all_disjoint, 44, 30, t_chord_two, &two);
        pair[1] = g[2].g;
        t_check_chords(t_view_name(name, sizeof name, "two overlapping grids", &views[i]), pair, 2,
                       &views[i], uni, 44, 30, t_chord_box, uni);
    }
    for (i = 0; i < 3; i++) tgrid_free(&g[i]);
}

/* ---- the average rule along one ray ----------------------------------------- */

static double t_lin_scalar(const double *p) { return 2 + 3 * p[0]; }

/* A slab grid x in {0, .1, .35, .6, 1}, y, z in [0, 1] with scalar 2 + 3x
   and a TF linear in the value (tau and colour). Along every pixel ray: the
   hits are the chord's ends and the x planes between; each value is 2 + 3x
   there (the scalar is linear, so interpolation on any face is exact);
   every segment is composited by hand with the TF at the mean value. */
static void tf_linear(double v, double out[4])
{
    double f = (v - 2) / 3;      /* 0 .. 1 over the scalar range */
    out[0] = 0.1 + 0.8 * f;
    out[1] = 0.9 - 0.6 * f;
    out[2] = 0.5;
    out[3] = 0.4 + 2.6 * f;
}

static void test_linear_slab(void)
{
    static const double ax[5] = { 0, 0.1, 0.35, 0.6, 1 }, a01[2] = { 0, 1 };
    static const double cube[6] = { 0, 0, 0, 1, 1, 1 };
    tgrid g = t_box_grid(5, 2, 2, ax, a01, a01, t_lin_scalar);
    dvr_tf_point tf[2];
    dvr_view views[40];
    int nv = t_views(views, 38), i, W = 36, H = 31;
    double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    double e0[4], e1[4];
    tf_linear(2, e0);
    tf_linear(5, e1);
    tf[0].value = 2; tf[0].r = e0[0]; tf[0].g = e0[1]; tf[0].b = e0[2]; tf[0].tau = e0[3];
    tf[1].value = 5; tf[1].r = e1[0]; tf[1].g = e1[1]; tf[1].b = e1[2]; tf[1].tau = e1[3];
    /* and exactly along x, both ways */
    views[nv++] = t_view(0, 90, 0, 1);
    views[nv++] = t_view(0, -90, 0, 0);
    for (i = 0; i < nv; i++) {
        char msg[256], name[200];
        int px, py, rc = ref_render(&g.g, 1, &views[i], tf, 2, W, H, rgba, msg, sizeof msg);
        tstats st;
        CHECK_MSG(rc == 0, "linear slab: %s", msg);
        if (rc) continue;
        t_stats_init(&st);
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                double o[3], dir[3], t0, t1, ts[8], C[3] = { 0, 0, 0 }, T = 1;
                const double *p = rgba + 4 * ((size_t)py * W + px);
                int n = 0, m, c;
                t_pixel_ray(&views[i], cube, W, H, px, py, o, dir);
                if (t_slab(cube, o, dir, &t0, &t1) && t1 > t0) {
                    ts[n++] = t0;
                    for (m = 1; m < 4; m++) {        /* interior x planes */
                        double t;
                        if (dir[0] == 0) continue;
                        t = (ax[m] - o[0]) / dir[0];
                        if (t > t0 && t < t1) ts[n++] = t;
                    }
                    ts[n++] = t1;
                    /* sort (insertion) */
                    for (m = 1; m < n; m++) {
                        double x = ts[m];
                        int q = m;
                        while (q > 0 && ts[q - 1] > x) { ts[q] = ts[q - 1]; q--; }
                        ts[q] = x;
                    }
                    for (m = 0; m + 1 < n; m++) {
                        double va = 2 + 3 * (o[0] + ts[m] * dir[0]);
                        double vb = 2 + 3 * (o[0] + ts[m + 1] * dir[0]);
                        double tfv[4], L = ts[m + 1] - ts[m], alpha;
                        tf_linear(0.5 * (va + vb), tfv);
                        alpha = -expm1(-tfv[3] * L);
                        for (c = 0; c < 3; c++) C[c] += T * tfv[c] * alpha;
                        T *= 1 - alpha;
                    }
                }
                for (c = 0; c < 3; c++) t_stats_add(&st, px, py, c, p[c], C[c]);
                /* 1 - T loses digits for thin segments; compare with a margin */
                t_stats_add(&st, px, py, 3, p[3], 1 - T);
                if (T < 1) st.hit++;
                else st.miss++;
            }
        t_stats_check(&st, t_view_name(name, sizeof name, "linear slab", &views[i]), 1, 1);
    }
    /* exactly along x: the segments are known numbers */
    {
        dvr_view v = t_view(0, 90, 0, 1);
        double want_C[3] = { 0, 0, 0 }, T = 1;
        int m, c;
        CHECK(ref_render(&g.g, 1, &v, tf, 2, 2, 2, rgba, NULL, 0) == 0);
        for (m = 0; m < 4; m++) {
            double tfv[4], L = ax[m + 1] - ax[m], alpha;
            tf_linear(2 + 1.5 * (ax[m] + ax[m + 1]), tfv);
            alpha = -expm1(-tfv[3] * L);
            for (c = 0; c < 3; c++) want_C[c] += T * tfv[c] * alpha;
            T *= 1 - alpha;
        }
        for (c = 0; c < 3; c++) CHECK_NEAR(rgba[c], want_C[c], 1e-12);
        CHECK_NEAR(rgba[3], 1 - T, 1e-12);
    }
    free(rgba);
    tgrid_free(&g);
}

/* A restrict box across the linear slab: the box's hits take the value
   interpolated between the grid hits on either side, so for a ray along x
   they carry 2 + 3x at the box's planes. */
static void test_restrict_box_values(void)
{
    static const double a01[2] = { 0, 1 };
    tgrid g = t_box_grid(2, 2, 2, a01, a01, a01, t_lin_scalar);
    dvr_tf_point tf[2];
    double e0[4], e1[4], rgba[4 * 4 * 4], want[4];
    dvr_view v = t_view(0, 90, 0, 1);
    int c;
    tf_linear(2, e0);
    tf_linear(5, e1);
    tf[0].value = 2; tf[0].r = e0[0]; tf[0].g = e0[1]; tf[0].b = e0[2]; tf[0].tau = e0[3];
    tf[1].value = 5; tf[1].r = e1[0]; tf[1].g = e1[1]; tf[1].b = e1[2]; tf[1].tau = e1[3];
    v.has_restrict_box = 1;
    v.restrict_box[0] = 0.3; v.restrict_box[1] = -1; v.restrict_box[2] = -1;
    v.restrict_box[3] = 0.7; v.restrict_box[4] = 2;  v.restrict_box[5] = 2;
    CHECK(ref_render(&g.g, 1, &v, tf, 2, 4, 4, rgba, NULL, 0) == 0);
    /* one segment, value (2.9 + 4.1)/2 = 3.5, length 0.4 */
    tf_linear(3.5, want);
    for (c = 0; c < 3; c++) CHECK_NEAR(rgba[4 * 5 + c], want[c] * -expm1(-want[3] * 0.4), 1e-13);
    CHECK_NEAR(rgba[4 * 5 + 3], -expm1(-want[3] * 0.4), 1e-13);
    tgrid_free(&g);
}

/* The TF lookup: linear between points, clamped outside, a repeated value
   is a step that takes the later point. A one-cell cube of constant scalar
   seen along z, orthographic: every pixel has L = 1. */
static void test_tf_lookup(void)
{
    static const dvr_tf_point tf[5] = {
        { 1.0, 0.1, 0.2, 0.3, 0.5 },
        { 2.0, 0.5, 0.6, 0.7, 1.5 },
        { 2.0, 0.9, 0.1, 0.2, 3.0 },
        { 4.0, 0.3, 0.3, 0.3, 1.0 },
        { 4.0, 0.0, 1.0, 0.0, 0.25 },
    };
    static const struct { double value, r, g, b, tau; } cases[] = {
        { 0.5, 0.1, 0.2, 0.3, 0.5 },          /* below: the first point */
        { 1.0, 0.1, 0.2, 0.3, 0.5 },
        { 1.5, 0.3, 0.4, 0.5, 1.0 },          /* halfway 1 .. 2 */
        { 2.0, 0.9, 0.1, 0.2, 3.0 },          /* at the step: the later point */
        { 3.0, 0.6, 0.2, 0.25, 2.0 },         /* halfway 2 .. 4 from the later point */
        { 4.0, 0.0, 1.0, 0.0, 0.25 },         /* at the last step: the last point */
        { 9.0, 0.0, 1.0, 0.0, 0.25 },         /* above */
    };
    static const double a01[2] = { 0, 1 };
    size_t i;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        tgrid g = t_box_grid(2, 2, 2, a01, a01, a01, NULL);
        dvr_view v = t_view(0, 0, 0, 1);
        double rgba[4 * 4 * 4], alpha = -expm1(-cases[i].tau);
        int k;
        for (k = 0; k < 8; k++) g.s[k] = cases[i].value;
        CHECK(ref_render(&g.g, 1, &v, tf, 5, 4, 4, rgba, NULL, 0) == 0);
        CHECK_NEAR(rgba[4 * 5 + 0], cases[i].r * alpha, 1e-14);
        CHECK_NEAR(rgba[4 * 5 + 1], cases[i].g * alpha, 1e-14);
        CHECK_NEAR(rgba[4 * 5 + 2], cases[i].b * alpha, 1e-14);
        CHECK_NEAR(rgba[4 * 5 + 3], alpha, 1e-14);
        tgrid_free(&g);
    }
}

/* Bad input: nonzero and a message. */
static void test_errors(void)
{
    static const double a01[2] = { 0, 1 };
    tgrid g = t_box_grid(2, 2, 2, a01, a01, a01, NULL);
    dvr_tf_point tf[2] = { { 1, 1, 1, 1, 1 }, { 0, 1, 1, 1, 1 } };
    dvr_view v = t_view(0, 0, 0, 0);
    double rgba[4];
    char msg[256];
    dvr_grid bad;
    double d = sqrt(3.0);

    /* z_t at its limit is fine, beyond it is not */
    v.eye_distance = 10;
    v.translate[2] = 10 - d / 2 - 0.5 - 1e-9;
    CHECK(ref_render(&g.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) == 0);
    v.translate[2] = 10 - d / 2 - 0.5 + 1e-9;
    msg[0] = 0;
    CHECK(ref_render(&g.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    /* but orthographic has no limit */
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    CHECK(ref_render(&g.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) == 0);
    v = t_view(0, 0, 0, 0);
    v.has_restrict_box = 1;
    v.restrict_box[0] = 2; v.restrict_box[1] = 0; v.restrict_box[2] = 0;
    v.restrict_box[3] = 3; v.restrict_box[4] = 1; v.restrict_box[5] = 1;
    msg[0] = 0;
    CHECK(ref_render(&g.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    v = t_view(0, 0, 0, 0);
    msg[0] = 0;
    CHECK(ref_render(&g.g, 1, &v, tf, 2, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    bad = g.g;
    bad.nk = 1;
    msg[0] = 0;
    CHECK(ref_render(&bad, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    msg[0] = 0;
    CHECK(ref_render(&g.g, 0, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    msg[0] = 0;
    CHECK(ref_render(&g.g, 1, &v, tf, 1, 0, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    CHECK(ref_render(&g.g, 1, &v, tf, 1, 1, 1, rgba, NULL, 0) == 0);
    tgrid_free(&g);
}


/* ---- real grids: the blunt fin and the LOX post ------------------------------ */

/* Reads a Plot3D C-binary big-endian float32 single-grid XYZ file (the two
   files this test uses), with IBLANK when the size says so. Returns 0 if it
   cannot (the test then skips). */
static int t_load_p3d(const char *path, tgrid *out)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf;
    long size;
    size_t n, v, c;
    int dims[3], a;
    memset(out, 0, sizeof *out);
    if (!f) return 0;
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 12 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return 0;
    }
    buf = (unsigned char *)t_alloc((size_t)size);
    if (fread(buf, 1, (size_t)size, f) != (size_t)size) {
        fclose(f);
        free(buf);
        return 0;
    }
    fclose(f);
    for (a = 0; a < 3; a++)
        dims[a] = (int)((uint32_t)buf[4 * a] << 24 | (uint32_t)buf[4 * a + 1] << 16 |
                        (uint32_t)buf[4 * a + 2] << 8 | buf[4 * a + 3]);
    n = (size_t)dims[0] * dims[1] * dims[2];
    if ((size_t)size != 12 + 12 * n && (size_t)size != 12 + 16 * n) {
        free(buf);
        return 0;
    }
    out->x = (double *)t_alloc(n * sizeof(double));
    out->y = (double *)t_alloc(n * sizeof(double));
    out->z = (double *)t_alloc(n * sizeof(double));
    out->s = (double *)t_alloc(n * sizeof(double));
    if ((size_t)size == 12 + 16 * n) out->iblank = (int *)t_alloc(n * sizeof(int));
    for (c = 0; c < (out->iblank ? 4u : 3u); c++)
        for (v = 0; v < n; v++) {
            const unsigned char *b = buf + 12 + 4 * (c * n + v);
            uint32_t u = (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3];
            float fl;
            if (c == 3) {
                out->iblank[v] = (int)(int32_t)u;
                continue;
            }
            memcpy(&fl, &u, sizeof fl);
            (c == 0 ? out->x : c == 1 ? out->y : out->z)[v] = fl;
        }
    for (v = 0; v < n; v++) out->s[v] = 1;
    free(buf);
    out->g.kind = DVR_GRID_CURVILINEAR;
    out->g.type = DVR_TYPE_FLOAT64;
    out->g.ni = dims[0];
    out->g.nj = dims[1];
    out->g.nk = dims[2];
    out->g.x = out->x;
    out->g.y = out->y;
    out->g.z = out->z;
    out->g.scalar = out->s;
    out->g.iblank = out->iblank;
    return 1;
}

/* Moller-Trumbore; the line parameter of the hit, or 0 and no hit. */
static int t_mt(const double *o, const double *d, const double *a, const double *b,
                const double *c, double *t)
{
    double e1[3], e2[3], p[3], q[3], s[3], det, u, v;
    int k;
    for (k = 0; k < 3; k++) {
        e1[k] = b[k] - a[k];
        e2[k] = c[k] - a[k];
        s[k] = o[k] - a[k];
    }
    p[0] = d[1] * e2[2] - d[2] * e2[1];
    p[1] = d[2] * e2[0] - d[0] * e2[2];
    p[2] = d[0] * e2[1] - d[1] * e2[0];
    det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
    if (det == 0) return 0;
    u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) / det;
    if (u < 0 || u > 1) return 0;
    q[0] = s[1] * e1[2] - s[2] * e1[1];
    q[1] = s[2] * e1[0] - s[0] * e1[2];
    q[2] = s[0] * e1[1] - s[1] * e1[0];
    v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
    if (v < 0 || u + v > 1) return 0;
    *t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
    return 1;
}

/* Padded bounding boxes of a grid's cells (6 doubles each, i fastest). */
static double *t_cell_boxes(const tgrid *g)
{
    int ni = g->g.ni, nj = g->g.nj, nk = g->g.nk, i, j, k;
    double *boxes = (double *)t_alloc((size_t)(ni - 1) * (nj - 1) * (nk - 1) * 6 * sizeof(double));
    double *b = boxes;
    for (k = 0; k + 1 < nk; k++)
        for (j = 0; j + 1 < nj; j++)
            for (i = 0; i + 1 < ni; i++, b += 6) {
                int c, a;
                for (c = 0; c < 8; c++) {
                    size_t v = (size_t)(i + (c & 1)) +
                               (size_t)ni * ((size_t)(j + ((c >> 1) & 1)) + (size_t)nj * (size_t)(k + (c >> 2)));
                    double p[3];
                    p[0] = g->x[v];
                    p[1] = g->y[v];
                    p[2] = g->z[v];
                    for (a = 0; a < 3; a++) {
                        if (c == 0 || p[a] < b[a]) b[a] = p[a];
                        if (c == 0 || p[a] > b[a + 3]) b[a + 3] = p[a];
                    }
                }
                for (a = 0; a < 3; a++) {
                    b[a] -= 1e-9 * (1 + fabs(b[a]));
                    b[a + 3] += 1e-9 * (1 + fabs(b[a + 3]));
                }
            }
    return boxes;
}

/* The length of the ray inside the grid's drawn cells, cell by cell: each
   cell is the closed surface of its 12 face triangles, and its chord comes
   from the parity of the sorted hits. No boundary, counter or orientation
   logic. Returns -1 if a cell's hit count is odd (a ray through an edge). */
static double t_brute_length(const tgrid *g, const double *boxes, const double *o, const double *d,
                             int perspective)
{
    int ni = g->g.ni, nj = g->g.nj, nk = g->g.nk, i, j, k;
    const double *box = boxes;
    double total = 0;
    for (k = 0; k + 1 < nk; k++)
        for (j = 0; j + 1 < nj; j++)
            for (i = 0; i + 1 < ni; i++, box += 6) {
                double p[8][3], t0, t1, ts[12];
                int c, a, nh = 0, f, blank = 0;
                if (!t_slab(box, o, d, &t0, &t1)) continue;
                for (c = 0; c < 8; c++) {
                    size_t v = (size_t)(i + (c & 1)) +
                               (size_t)ni * ((size_t)(j + ((c >> 1) & 1)) + (size_t)nj * (size_t)(k + (c >> 2)));
                    p[c][0] = g->x[v];
                    p[c][1] = g->y[v];
                    p[c][2] = g->z[v];
                    if (g->iblank && g->iblank[v] == 0) blank = 1;
                }
                if (blank) continue;
                /* the 6 faces by corner bits: axis ax fixed at 0 or 1 */
                for (f = 0; f < 6; f++) {
                    int ax = f / 2, side = f % 2, au = ax == 0 ? 1 : 0, av = ax == 2 ? 1 : 2, h;
                    int cc[4];
                    for (h = 0; h < 4; h++) {  /* v00, v10, v11, v01 */
                        int bits = side << ax;
                        if (h == 1 || h == 2) bits |= 1 << au;
                        if (h == 2 || h == 3) bits |= 1 << av;
                        cc[h] = bits;
                    }
                    for (h = 0; h < 2; h++) {
                        double t;
                        if (t_mt(o, d, p[cc[0]], p[cc[1 + h]], p[cc[2 + h]], &t) &&
                            (!perspective || t > 0))
                            ts[nh++] = t;
                    }
                }
                if (nh % 2) return -1;
                for (a = 1; a < nh; a++) {
                    double x = ts[a];
                    int q = a;
                    while (q > 0 && ts[q - 1] > x) { ts[q] = ts[q - 1]; q--; }
                    ts[q] = x;
                }
                for (a = 0; a + 1 < nh; a += 2) total += ts[a + 1] - ts[a];
            }
    return total;
}

/* The reference on the real grids (IBLANK, O-grid seam, curved cells):
   with a constant TF the pixel alpha gives the length inside the grid,
   L = -log(1 - alpha)/tau, compared at a sample of pixels with the
   cell-by-cell brute force. Also prints the reference's time. */
static void test_data_grids(void)
{
    static const char *files[2] = { "bluntfin/bluntfinxyz.bin", "oxygen_post/postxyz.bin" };
    int fi;
    for (fi = 0; fi < 2; fi++) {
        char path[1024];
        tgrid g;
        double bounds[6], d, *boxes;
        size_t v, n;
        int vi;
        snprintf(path, sizeof path, "%s/%s", test_data_dir(), files[fi]);
        if (!t_load_p3d(path, &g)) {
            SKIP("data file missing (set DVR_DATA)");
            continue;
        }
        n = (size_t)g.g.ni * g.g.nj * g.g.nk;
        boxes = t_cell_boxes(&g);
        for (v = 0; v < 3; v++) {
            bounds[v] = 1e300;
            bounds[v + 3] = -1e300;
        }
        for (v = 0; v < n; v++) {
            double p[3];
            int a;
            p[0] = g.x[v];
            p[1] = g.y[v];
            p[2] = g.z[v];
            for (a = 0; a < 3; a++) {
                if (p[a] < bounds[a]) bounds[a] = p[a];
                if (p[a] > bounds[a + 3]) bounds[a + 3] = p[a];
            }
        }
        d = sqrt((bounds[3] - bounds[0]) * (bounds[3] - bounds[0]) +
                 (bounds[4] - bounds[1]) * (bounds[4] - bounds[1]) +
                 (bounds[5] - bounds[2]) * (bounds[5] - bounds[2]));
        for (vi = 0; vi < 3; vi++) {
            dvr_view view = vi == 0 ? t_view(0, 0, 0, 1) : vi == 1 ? t_view(-90, -10, 0, 0)
                                                                    : t_view(30, 40, 50, 0);
            int W = 64, H = 64, px, py, checked = 0, odd = 0, inside = 0;
            double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double)), tau = 1 / d;
            double worst = 0;
            dvr_tf_point tf[1];
            char msg[256], name[200];
            int rc;
            tf[0].value = 0; tf[0].r = 1; tf[0].g = 1; tf[0].b = 1; tf[0].tau = tau;
            rc = ref_render(&g.g, 1, &view, tf, 1, W, H, rgba, msg, sizeof msg);
            CHECK_MSG(rc == 0, "%s: %s", files[fi], msg);
            t_view_name(name, sizeof name, files[fi], &view);
            for (py = 0; rc == 0 && py < H; py += 3)
                for (px = (py / 3) % 4; px < W; px += 4) {
                    double o[3], dir[3], want, got, e;
                    const double *p = rgba + 4 * ((size_t)py * W + px);
                    t_pixel_ray(&view, bounds, W, H, px, py, o, dir);
                    want = t_brute_length(&g, boxes, o, dir,
                                          view.projection != DVR_PROJECTION_ORTHOGRAPHIC);
                    if (want < 0) {
                        odd++;
                        continue;
                    }
                    got = -log1p(-p[3]) / tau;
                    e = fabs(got - want) / (1e-9 * want + 1e-12 * d);
                    if (!(e <= worst)) {
                        worst = e != e ? 1e300 : e;
                        if (worst > 1)
                            fprintf(stderr, "%s: pixel (%d, %d): L %.15g, brute force %.15g\n",
                                    name, px, py, got, want);
                    }
                    checked++;
                    if (want > 0) inside++;
                }
            CHECK_MSG(worst <= 1, "%s: error %g x tolerance", name, worst);
            CHECK_MSG(checked > 200 && inside >= 20 && odd < 3, "%s: %d pixels checked, %d inside, %d odd",
                      name, checked, inside, odd);
            free(rgba);
        }
        free(boxes);
        tgrid_free(&g);
    }
}

int main(void)
{
    test_cube();
    test_cube_subdivided_same();
    test_edges_and_handedness();
    test_annulus();
    test_iblank_hole();
    test_nonfinite_holes();
    test_restrict_box();
    test_two_grids();
    test_linear_slab();
    test_restrict_box_values();
    test_tf_lookup();
    test_errors();
    test_data_grids();
    return test_summary();
}
