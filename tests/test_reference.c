/* test_reference.c - the reference ray caster (tools/raycast_ref.h) against
   closed forms. Nothing here calls dvr.h's renderer: the reference is what
   the renderer's tests compare against, so it is checked on its own.

   Every expected value is computed here, independently of the reference:
   pixel rays from the view rules (paper §6, written again), chord lengths
   from slab, convex-prism and tetrahedron (4 half-spaces) clipping or from
   the parity of ray-triangle hits, and the average rule evaluated by hand
   along the ray: per tetrahedron of a mesh, its chord with its linear
   interpolant at the ends; surfaces lit and composited by hand. Structured,
   unstructured (tets, hexes, wedges, pyramids), polyhedral (a hanging-node
   cube) and surface grids, alone and mixed; the LOX post tets (post.vtk)
   and the bullet mesh (AFLR3) from $DVR_DATA when present. The converged
   rule (ref_render_rule, rule 1) against closed forms: constant and linear
   TFs (erfcx), a step, an extreme extinction, and a narrow TF peak the
   average rule misses.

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
#define N_DATA_GRID_CHECKS 10      /* per file (the SKIP count when it is absent) */

static void test_data_grids(void)
{
    static const char *files[2] = { "bluntfin/bluntfinxyz.bin", "oxygen_post/postxyz.bin" };
    int fi;
    for (fi = 0; fi < 2; fi++) {
        char path[1024];
        tgrid g;
        double bounds[6], d, *boxes;
        size_t v, n;
        int vi, t0 = test_checks();
        snprintf(path, sizeof path, "%s/%s", test_data_dir(), files[fi]);
        if (!t_load_p3d(path, &g)) {
            SKIP(N_DATA_GRID_CHECKS, "data file missing (set DVR_DATA)");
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
        CHECKS_RAN(t0, N_DATA_GRID_CHECKS, files[fi]);
    }
}

/* ---- unstructured, polyhedral and surface grids ------------------------------ */

/* A growable unstructured mesh: points with a value, cells with a type and
   a value (which one is the scalar depends on scalar_on_cells). */
typedef struct tmesh {
    dvr_grid g;
    double *x, *y, *z, *s, *cs;
    int64_t *cells;
    unsigned char *types;
    size_t np, nidx, nc, cap_p, cap_i, cap_c;
} tmesh;

static void *t_grow(void *p, size_t *cap, size_t need, size_t elem)
{
    if (need > *cap) {
        size_t c = *cap ? *cap : 16;
        while (c < need) c *= 2;
        p = realloc(p, c * elem);
        if (!p) {
            fprintf(stderr, "out of memory\n");
            exit(2);
        }
        *cap = c;
    }
    return p;
}

static size_t tm_point(tmesh *m, double x, double y, double z, double s)
{
    size_t c = m->cap_p;
    m->x = (double *)t_grow(m->x, &c, m->np + 1, sizeof(double));
    c = m->cap_p;
    m->y = (double *)t_grow(m->y, &c, m->np + 1, sizeof(double));
    c = m->cap_p;
    m->z = (double *)t_grow(m->z, &c, m->np + 1, sizeof(double));
    c = m->cap_p;
    m->s = (double *)t_grow(m->s, &c, m->np + 1, sizeof(double));
    m->cap_p = c;
    m->x[m->np] = x;
    m->y[m->np] = y;
    m->z[m->np] = z;
    m->s[m->np] = s;
    return m->np++;
}

static void tm_cell(tmesh *m, int type, const size_t *pts, double cell_value)
{
    int n = type == 10 ? 4 : type == 12 ? 8 : type == 13 ? 6 : 5, k;
    size_t c = m->cap_c;
    m->types = (unsigned char *)t_grow(m->types, &c, m->nc + 1, 1);
    c = m->cap_c;
    m->cs = (double *)t_grow(m->cs, &c, m->nc + 1, sizeof(double));
    m->cap_c = c;
    m->cells = (int64_t *)t_grow(m->cells, &m->cap_i, m->nidx + (size_t)n, sizeof(int64_t));
    m->types[m->nc] = (unsigned char)type;
    m->cs[m->nc++] = cell_value;
    for (k = 0; k < n; k++) m->cells[m->nidx++] = (int64_t)pts[k];
}

/* The dvr_grid of the mesh (points in double, int64 indices). */
static dvr_grid *tm_grid(tmesh *m, int scalar_on_cells)
{
    memset(&m->g, 0, sizeof m->g);
    m->g.kind = DVR_GRID_UNSTRUCTURED;
    m->g.type = DVR_TYPE_FLOAT64;
    m->g.x = m->x;
    m->g.y = m->y;
    m->g.z = m->z;
    m->g.scalar = scalar_on_cells ? m->cs : m->s;
    m->g.scalar_on_cells = scalar_on_cells;
    m->g.point_count = m->np;
    m->g.index_type = DVR_INDEX_INT64;
    m->g.cell_count = m->nc;
    m->g.cells = m->cells;
    m->g.cell_types = m->types;
    return &m->g;
}

static void tm_free(tmesh *m)
{
    free(m->x); free(m->y); free(m->z); free(m->s); free(m->cs);
    free(m->cells); free(m->types);
    memset(m, 0, sizeof *m);
}

/* Renumbers the points by a fixed pseudo-random permutation (so that rules
   tied to point indices, such as the quadrilateral split, meet arbitrary
   numberings). */
static void tm_shuffle(tmesh *m, uint32_t seed)
{
    size_t n = m->np, i, *perm = (size_t *)t_alloc(n * sizeof(size_t));
    double *buf = (double *)t_alloc(n * sizeof(double));
    double **arr[4];
    int a;
    arr[0] = &m->x; arr[1] = &m->y; arr[2] = &m->z; arr[3] = &m->s;
    for (i = 0; i < n; i++) perm[i] = i;
    for (i = n; i > 1; i--) {   /* Fisher-Yates with an LCG */
        size_t j, t;
        seed = seed * 1664525u + 1013904223u;
        j = (size_t)(seed >> 8) % i;
        t = perm[i - 1];
        perm[i - 1] = perm[j];
        perm[j] = t;
    }
    for (a = 0; a < 4; a++) {   /* old point i becomes perm[i] */
        for (i = 0; i < n; i++) buf[perm[i]] = (*arr[a])[i];
        memcpy(*arr[a], buf, n * sizeof(double));
    }
    for (i = 0; i < m->nidx; i++) m->cells[i] = (int64_t)perm[m->cells[i]];
    free(perm);
    free(buf);
}

/* The point of the mesh at exactly (x, y, z). */
static size_t tm_find(const tmesh *m, double x, double y, double z)
{
    size_t i;
    for (i = 0; i < m->np; i++)
        if (m->x[i] == x && m->y[i] == y && m->z[i] == z) return i;
    fprintf(stderr, "tm_find: no point (%g, %g, %g)\n", x, y, z);
    exit(2);
}

/* Hexahedron corners in VTK order from lattice bits: x + 2y + 4z. */
static const int t_hex_bits[8] = { 0, 1, 3, 2, 4, 5, 7, 6 };
/* The 6 tetrahedra of a cube along its main diagonal (bits 0 -> 7), one per
   order of the axes; the same split in every cube is conforming. */
static void t_kuhn_tets(size_t out[6][4], const size_t corner[8])
{
    static const int order[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 },
                                     { 1, 2, 0 }, { 2, 0, 1 }, { 2, 1, 0 } };
    int q;
    for (q = 0; q < 6; q++) {
        int bits = 0, k;
        out[q][0] = corner[0];
        for (k = 0; k < 3; k++) {
            bits |= 1 << order[q][k];
            out[q][k + 1] = corner[bits];
        }
    }
}

/* The unit cube as n^3 cells: hexahedra (tets 0) or each split into 6
   tetrahedra (tets 1). Point values s(p) (NULL: 1), cell values 1. */
static void t_cube_mesh(tmesh *m, int n, int tets, double (*scalar)(const double *p))
{
    size_t *id = (size_t *)t_alloc((size_t)(n + 1) * (n + 1) * (n + 1) * sizeof(size_t));
    int i, j, k;
    memset(m, 0, sizeof *m);
    for (k = 0; k <= n; k++)
        for (j = 0; j <= n; j++)
            for (i = 0; i <= n; i++) {
                double p[3];
                p[0] = i == n ? 1.0 : (double)i / n;
                p[1] = j == n ? 1.0 : (double)j / n;
                p[2] = k == n ? 1.0 : (double)k / n;
                id[i + (n + 1) * (j + (n + 1) * k)] =
                    tm_point(m, p[0], p[1], p[2], scalar ? scalar(p) : 1.0);
            }
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t corner[8], hex[8], tt[6][4];
                int b, q;
                for (b = 0; b < 8; b++)
                    corner[b] = id[(i + (b & 1)) + (n + 1) * ((j + (b >> 1 & 1)) + (n + 1) * (k + (b >> 2)))];
                if (!tets) {
                    for (b = 0; b < 8; b++) hex[b] = corner[t_hex_bits[b]];
                    tm_cell(m, 12, hex, 1);
                } else {
                    t_kuhn_tets(tt, corner);
                    for (q = 0; q < 6; q++) tm_cell(m, 10, tt[q], 1);
                }
            }
    free(id);
}

/* The unit cube as 2^3 sub-cubes of side 0.5: hexahedra, pairs of wedges
   (split by the vertical plane through their (0,0)-(1,1) diagonal; stacked
   in z so their triangles match) and 6 pyramids on a centre point; every
   shared face is a whole face of both cells. */
static void t_mixed_mesh(tmesh *m)
{
    /* sub-cube (i, j, k) at index i + 2j + 4k: 0 hex, 1 wedges, 2 pyramids */
    static const int kind[8] = { 0, 1, 2, 0, 2, 1, 0, 2 };
    static const int hex_faces[6][4] = { { 0, 3, 2, 1 }, { 4, 5, 6, 7 }, { 0, 1, 5, 4 },
                                         { 1, 2, 6, 5 }, { 2, 3, 7, 6 }, { 3, 0, 4, 7 } };
    size_t id[27];
    int i, j, k, sc;
    memset(m, 0, sizeof *m);
    for (k = 0; k < 3; k++)
        for (j = 0; j < 3; j++)
            for (i = 0; i < 3; i++) id[i + 3 * (j + 3 * k)] = tm_point(m, 0.5 * i, 0.5 * j, 0.5 * k, 1);
    for (sc = 0; sc < 8; sc++) {
        int si = sc & 1, sj = sc >> 1 & 1, sk = sc >> 2, b, f;
        size_t corner[8], hex[8], cell[8];
        for (b = 0; b < 8; b++)
            corner[b] = id[(si + (b & 1)) + 3 * ((sj + (b >> 1 & 1)) + 3 * (sk + (b >> 2)))];
        for (b = 0; b < 8; b++) hex[b] = corner[t_hex_bits[b]];
        if (kind[sc] == 0) {
            tm_cell(m, 12, hex, 1);
        } else if (kind[sc] == 1) {
            /* bits: 0 = (0,0), 1 = (1,0), 3 = (1,1), 2 = (0,1); +4 on top */
            cell[0] = corner[0]; cell[1] = corner[1]; cell[2] = corner[3];
            cell[3] = corner[4]; cell[4] = corner[5]; cell[5] = corner[7];
            tm_cell(m, 13, cell, 1);
            cell[0] = corner[0]; cell[1] = corner[3]; cell[2] = corner[2];
            cell[3] = corner[4]; cell[4] = corner[7]; cell[5] = corner[6];
            tm_cell(m, 13, cell, 1);
        } else {
            size_t apex = tm_point(m, 0.5 * si + 0.25, 0.5 * sj + 0.25, 0.5 * sk + 0.25, 1);
            for (f = 0; f < 6; f++) {
                for (b = 0; b < 4; b++) cell[b] = hex[hex_faces[f][b]];
                cell[4] = apex;
                tm_cell(m, 14, cell, 1);
            }
        }
    }
}

/* ---- tetrahedra in closed form ------------------------------------------------ */

typedef struct ttet {
    double p[4][3];
    double s[4];
} ttet;

/* The parameter interval of the line o + t dir inside the tetrahedron: the
   4 half-spaces, each bounded by a face and holding the opposite vertex. */
static int t_tet_clip(const ttet *T, const double o[3], const double dir[3], double *t0, double *t1)
{
    double lo = -1e300, hi = 1e300;
    int f;
    for (f = 0; f < 4; f++) {
        const double *a = T->p[(f + 1) % 4], *b = T->p[(f + 2) % 4], *c = T->p[(f + 3) % 4],
                     *opp = T->p[f];
        double e1[3], e2[3], n[3], side, h0, h1;
        int q;
        for (q = 0; q < 3; q++) {
            e1[q] = b[q] - a[q];
            e2[q] = c[q] - a[q];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        side = n[0] * (opp[0] - a[0]) + n[1] * (opp[1] - a[1]) + n[2] * (opp[2] - a[2]);
        if (side < 0) {
            n[0] = -n[0]; n[1] = -n[1]; n[2] = -n[2];
        }
        /* inside: h0 + t h1 >= 0 */
        h0 = n[0] * (o[0] - a[0]) + n[1] * (o[1] - a[1]) + n[2] * (o[2] - a[2]);
        h1 = n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2];
        if (h1 == 0) {
            if (h0 < 0) return 0;
        } else if (h1 > 0) {
            if (-h0 / h1 > lo) lo = -h0 / h1;
        } else {
            if (-h0 / h1 < hi) hi = -h0 / h1;
        }
    }
    if (!(hi > lo)) return 0;
    *t0 = lo;
    *t1 = hi;
    return 1;
}

static double t_det3(const double *a, const double *b, const double *c)
{
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
           a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* The linear interpolant of the vertex values at x (barycentric weights by
   Cramer's rule). */
static double t_tet_value(const ttet *T, const double x[3])
{
    double e[3][3], r[3], d, w[4];
    int q;
    for (q = 0; q < 3; q++) {
        e[0][q] = T->p[1][q] - T->p[0][q];
        e[1][q] = T->p[2][q] - T->p[0][q];
        e[2][q] = T->p[3][q] - T->p[0][q];
        r[q] = x[q] - T->p[0][q];
    }
    d = t_det3(e[0], e[1], e[2]);
    w[1] = t_det3(r, e[1], e[2]) / d;
    w[2] = t_det3(e[0], r, e[2]) / d;
    w[3] = t_det3(e[0], e[1], r) / d;
    w[0] = 1 - w[1] - w[2] - w[3];
    return w[0] * T->s[0] + w[1] * T->s[1] + w[2] * T->s[2] + w[3] * T->s[3];
}

static double t_tet_chord(const ttet *T, const double o[3], const double dir[3])
{
    double t0, t1;
    return t_tet_clip(T, o, dir, &t0, &t1) ? t1 - t0 : 0;
}

/* The tetrahedra of a mesh of tets (point values) as closed-form tets. */
static ttet *t_mesh_tets(const tmesh *m)
{
    ttet *T = (ttet *)t_alloc(m->nc * sizeof(ttet));
    size_t c;
    for (c = 0; c < m->nc; c++) {
        int v;
        for (v = 0; v < 4; v++) {
            size_t w = (size_t)m->cells[4 * c + (size_t)v];
            T[c].p[v][0] = m->x[w];
            T[c].p[v][1] = m->y[w];
            T[c].p[v][2] = m->z[w];
            T[c].s[v] = m->s[w];
        }
    }
    return T;
}

/* A two-point TF (linear between, constant outside), evaluated here. */
static void t_tf2(const dvr_tf_point tf[2], double v, double out[4])
{
    double f = (v - tf[0].value) / (tf[1].value - tf[0].value);
    if (f < 0) f = 0;
    if (f > 1) f = 1;
    out[0] = tf[0].r + (tf[1].r - tf[0].r) * f;
    out[1] = tf[0].g + (tf[1].g - tf[0].g) * f;
    out[2] = tf[0].b + (tf[1].b - tf[0].b) * f;
    out[3] = tf[0].tau + (tf[1].tau - tf[0].tau) * f;
}

typedef struct tchord {
    double t0, t1, v0, v1;
} tchord;

static int t_chord_cmp(const void *pa, const void *pb)
{
    const tchord *a = (const tchord *)pa, *b = (const tchord *)pb;
    return a->t0 < b->t0 ? -1 : a->t0 > b->t0;
}

/* The pixel of a tet mesh in closed form: each tet's chord is one segment
   (its ends are consecutive face hits), its end values the tet's linear
   interpolant there; composited front to back. Where the ray leaves one tet
   and enters another through coincident but different faces (a crack, as
   at a seam with duplicated points whose two sides split a quadrilateral
   along different diagonals), the two hits are at the same distance up to
   rounding and either may come first: bit c of `mask` takes the other
   order at the c-th such crack, so the segment before ends with the value
   of the face behind, the one after starts with the value in front.
   t_tets_collect finds the chords (boxes: padded tet bounds, 6 each, to
   skip tets quickly, or NULL) and returns the number of cracks. */
static tchord *t_ch;
static size_t t_ch_cap, t_ch_n;

static int t_tets_collect(const ttet *T, size_t n, const double *boxes, const double o[3],
                          const double dir[3])
{
    size_t i;
    int cracks = 0;
    t_ch_n = 0;
    for (i = 0; i < n; i++) {
        double t0, t1, x[3];
        int q;
        if (boxes && !t_slab(boxes + 6 * i, o, dir, &t0, &t1)) continue;
        if (!t_tet_clip(&T[i], o, dir, &t0, &t1)) continue;
        t_ch = (tchord *)t_grow(t_ch, &t_ch_cap, t_ch_n + 1, sizeof *t_ch);
        t_ch[t_ch_n].t0 = t0;
        t_ch[t_ch_n].t1 = t1;
        for (q = 0; q < 3; q++) x[q] = o[q] + t0 * dir[q];
        t_ch[t_ch_n].v0 = t_tet_value(&T[i], x);
        for (q = 0; q < 3; q++) x[q] = o[q] + t1 * dir[q];
        t_ch[t_ch_n].v1 = t_tet_value(&T[i], x);
        t_ch_n++;
    }
    if (t_ch_n) qsort(t_ch, t_ch_n, sizeof *t_ch, t_chord_cmp);
    for (i = 0; i + 1 < t_ch_n; i++)
        if (fabs(t_ch[i].t1 - t_ch[i + 1].t0) <= 1e-12 * (1 + fabs(t_ch[i].t1)) &&
            fabs(t_ch[i].v1 - t_ch[i + 1].v0) > 1e-12 * (1 + fabs(t_ch[i].v1)))
            cracks++;
    return cracks;
}

static void t_tets_composite(const dvr_tf_point tf[2], unsigned mask, double out[4])
{
    size_t i;
    double C[3] = { 0, 0, 0 }, Tr = 1;
    int crack = 0;
    for (i = 0; i < t_ch_n; i++) {
        double col[4], alpha, v0 = t_ch[i].v0, v1 = t_ch[i].v1;
        int c;
        if (i > 0 && fabs(t_ch[i - 1].t1 - t_ch[i].t0) <= 1e-12 * (1 + fabs(t_ch[i].t0)) &&
            fabs(t_ch[i - 1].v1 - t_ch[i].v0) > 1e-12 * (1 + fabs(t_ch[i - 1].v1))) {
            if (mask >> crack & 1) v0 = t_ch[i - 1].v1;
            crack++;
        }
        if (i + 1 < t_ch_n && fabs(t_ch[i].t1 - t_ch[i + 1].t0) <= 1e-12 * (1 + fabs(t_ch[i].t1)) &&
            fabs(t_ch[i].v1 - t_ch[i + 1].v0) > 1e-12 * (1 + fabs(t_ch[i].v1)) && (mask >> crack & 1))
            v1 = t_ch[i + 1].v0;
        t_tf2(tf, 0.5 * (v0 + v1), col);
        alpha = -expm1(-col[3] * (t_ch[i].t1 - t_ch[i].t0));
        for (c = 0; c < 3; c++) C[c] += Tr * col[c] * alpha;
        Tr *= 1 - alpha;
    }
    out[0] = C[0];
    out[1] = C[1];
    out[2] = C[2];
    out[3] = 1 - Tr;
}

static double *t_tet_boxes(const ttet *T, size_t n)
{
    double *b = (double *)t_alloc(n * 6 * sizeof(double));
    size_t i;
    for (i = 0; i < n; i++) {
        int a, v;
        for (a = 0; a < 3; a++) {
            double lo = T[i].p[0][a], hi = lo;
            for (v = 1; v < 4; v++) {
                if (T[i].p[v][a] < lo) lo = T[i].p[v][a];
                if (T[i].p[v][a] > hi) hi = T[i].p[v][a];
            }
            b[6 * i + a] = lo - 1e-9 * (1 + fabs(lo));
            b[6 * i + a + 3] = hi + 1e-9 * (1 + fabs(hi));
        }
    }
    return b;
}

static void t_bounds(const double *x, const double *y, const double *z, size_t n, double b[6])
{
    size_t i;
    for (i = 0; i < 3; i++) {
        b[i] = 1e300;
        b[i + 3] = -1e300;
    }
    for (i = 0; i < n; i++) {
        double p[3];
        int a;
        p[0] = x[i];
        p[1] = y[i];
        p[2] = z[i];
        for (a = 0; a < 3; a++) {
            if (!(p[a] - p[a] == 0)) continue;
            if (p[a] < b[a]) b[a] = p[a];
            if (p[a] > b[a + 3]) b[a + 3] = p[a];
        }
    }
}

/* Renders grids with the reference and compares the pixels (every `step`-th
   pixel of every row `step` apart) with the closed form (at cracks: the
   best of both orders). Returns the pixels checked that see the volume;
   *crack_pixels (if not NULL) gets those that cross a crack. */
static int t_check_tets(const char *name, const dvr_grid *grids, size_t ng, const ttet *T,
                        size_t nt, const dvr_view *view, const double vbb[6], int W, int H,
                        const dvr_tf_point tf[2], int step, double rel, int *crack_pixels)
{
    double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    double *boxes = nt > 64 ? t_tet_boxes(T, nt) : NULL;
    char msg[256];
    int rc = ref_render(grids, ng, view, tf, 2, W, H, rgba, msg, sizeof msg), px, py, seen = 0;
    double worst = 0;
    int wpx = -1, wpy = -1, wc = 0, ncrack = 0;
    double wgot = 0, wwant = 0;
    CHECK_MSG(rc == 0, "%s: ref_render failed: %s", name, msg);
    for (py = 0; rc == 0 && py < H; py += step)
        for (px = (py / step) % step; px < W; px += step) {
            double o[3], dir[3], want[4], best = 1e300, bwant[4] = { 0, 0, 0, 0 };
            const double *p = rgba + 4 * ((size_t)py * W + px);
            int c, cracks;
            unsigned mask;
            t_pixel_ray(view, vbb, W, H, px, py, o, dir);
            cracks = t_tets_collect(T, nt, boxes, o, dir);
            if (cracks > 10) cracks = 10;
            if (cracks) ncrack++;
            for (mask = 0; mask < 1u << cracks; mask++) {
                double e = 0;
                t_tets_composite(tf, mask, want);
                for (c = 0; c < 4; c++) {
                    double ec = fabs(p[c] - want[c]) / (rel * fabs(want[c]) + 1e-12);
                    if (!(ec <= e)) e = ec != ec ? 1e300 : ec;
                }
                if (e < best) {
                    best = e;
                    memcpy(bwant, want, sizeof bwant);
                }
            }
            if (!(best <= worst)) {
                worst = best;
                wpx = px; wpy = py;
                for (wc = 0; wc < 3 && fabs(p[wc] - bwant[wc]) <= rel * fabs(bwant[wc]) + 1e-12; wc++) {}
                wgot = p[wc];
                wwant = bwant[wc];
            }
            if (bwant[3] > 0) seen++;
        }
    CHECK_MSG(worst <= 1, "%s: pixel (%d, %d) channel %d: got %.17g, expected %.17g", name, wpx,
              wpy, wc, wgot, wwant);
    if (crack_pixels) *crack_pixels = ncrack;
    free(rgba);
    free(boxes);
    return seen;
}

/* The same mesh as float32 points and int32 indices (values float-exact). */
typedef struct tmesh32 {
    dvr_grid g;
    float *x, *y, *z, *s;
    int32_t *cells;
} tmesh32;

static dvr_grid *tm_grid32(const tmesh *m, tmesh32 *out, int scalar_on_cells)
{
    size_t i, ns = scalar_on_cells ? m->nc : m->np;
    out->x = (float *)t_alloc(m->np * sizeof(float));
    out->y = (float *)t_alloc(m->np * sizeof(float));
    out->z = (float *)t_alloc(m->np * sizeof(float));
    out->s = (float *)t_alloc(ns * sizeof(float));
    out->cells = (int32_t *)t_alloc(m->nidx * sizeof(int32_t));
    for (i = 0; i < m->np; i++) {
        out->x[i] = (float)m->x[i];
        out->y[i] = (float)m->y[i];
        out->z[i] = (float)m->z[i];
    }
    for (i = 0; i < ns; i++) out->s[i] = (float)(scalar_on_cells ? m->cs[i] : m->s[i]);
    for (i = 0; i < m->nidx; i++) out->cells[i] = (int32_t)m->cells[i];
    memset(&out->g, 0, sizeof out->g);
    out->g.kind = DVR_GRID_UNSTRUCTURED;
    out->g.type = DVR_TYPE_FLOAT32;
    out->g.x = out->x;
    out->g.y = out->y;
    out->g.z = out->z;
    out->g.scalar = out->s;
    out->g.scalar_on_cells = scalar_on_cells;
    out->g.point_count = m->np;
    out->g.index_type = DVR_INDEX_INT32;
    out->g.cell_count = m->nc;
    out->g.cells = out->cells;
    out->g.cell_types = m->types;
    return &out->g;
}

static void tm32_free(tmesh32 *m)
{
    free(m->x); free(m->y); free(m->z); free(m->s); free(m->cells);
    memset(m, 0, sizeof *m);
}

static double t_chord_tet(const void *ctx, const double o[3], const double dir[3])
{
    return t_tet_chord((const ttet *)ctx, o, dir);
}

static double t_chord_tets2(const void *ctx, const double o[3], const double dir[3])
{
    const ttet *T = (const ttet *)ctx;
    return t_tet_chord(&T[0], o, dir) + t_tet_chord(&T[1], o, dir);
}

static const ttet t_tet_a = { { { 0, 0, 0 }, { 1, 0, 0 }, { 0.2, 1, 0 }, { 0.3, 0.4, 0.9 } },
                              { 1, 1, 1, 1 } };

static void t_tet_mesh(tmesh *m, const ttet *T, int swap)
{
    size_t v[4];
    int k;
    memset(m, 0, sizeof *m);
    for (k = 0; k < 4; k++) v[k] = tm_point(m, T->p[k][0], T->p[k][1], T->p[k][2], T->s[k]);
    if (swap) {   /* negatively oriented */
        size_t x = v[1];
        v[1] = v[2];
        v[2] = x;
    }
    tm_cell(m, 10, v, 1);
}

static void t_tet_bounds(const ttet *T, double b[6])
{
    double x[4], y[4], z[4];
    int k;
    for (k = 0; k < 4; k++) {
        x[k] = T->p[k][0];
        y[k] = T->p[k][1];
        z[k] = T->p[k][2];
    }
    t_bounds(x, y, z, 4, b);
}

static void t_tf_linear2(dvr_tf_point tf[2])
{
    double e0[4], e1[4];
    tf_linear(2, e0);
    tf_linear(5, e1);
    tf[0].value = 2; tf[0].r = e0[0]; tf[0].g = e0[1]; tf[0].b = e0[2]; tf[0].tau = e0[3];
    tf[1].value = 5; tf[1].r = e1[0]; tf[1].g = e1[1]; tf[1].b = e1[2]; tf[1].tau = e1[3];
}

/* One tetrahedron, both orientations: constant scalar (alpha from the chord
   of the 4 half-spaces) and linear scalar (one segment, the TF at the mean
   of the entry and exit values); the inverted tet gives the same image. */
static void test_tetra(void)
{
    dvr_view views[32];
    int nv = t_views(views, 32), i, W = 41, H = 30;
    double vbb[6], *im[2];
    ttet lin = t_tet_a;
    dvr_tf_point tf[2];
    int k, sw;
    t_tet_bounds(&t_tet_a, vbb);
    t_tf_linear2(tf);
    for (k = 0; k < 4; k++)
        lin.s[k] = 2 + 1.5 * lin.p[k][0] + 0.8 * lin.p[k][1] + 0.6 * lin.p[k][2];
    im[0] = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    im[1] = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    for (i = 0; i < nv; i++) {
        char name[200];
        double worst = 0;
        size_t q;
        for (sw = 0; sw < 2; sw++) {
            tmesh m;
            t_tet_mesh(&m, &t_tet_a, sw);
            t_check_chords(t_view_name(name, sizeof name, sw ? "tetra inverted" : "tetra", &views[i]),
                           tm_grid(&m, 0), 1, &views[i], vbb, W, H, t_chord_tet, &t_tet_a);
            tm_free(&m);
            t_tet_mesh(&m, &lin, sw);
            t_check_tets(t_view_name(name, sizeof name, sw ? "tetra linear inverted" : "tetra linear",
                                     &views[i]),
                         tm_grid(&m, 0), 1, &lin, 1, &views[i], vbb, W, H, tf, 1, T_REL, NULL);
            CHECK(ref_render(tm_grid(&m, 0), 1, &views[i], tf, 2, W, H, im[sw], NULL, 0) == 0);
            tm_free(&m);
        }
        for (q = 0; q < (size_t)W * H * 4; q++) {
            double e = fabs(im[0][q] - im[1][q]) / (T_REL * fabs(im[0][q]) + T_ABS);
            if (!(e <= worst)) worst = e != e ? 1e300 : e;
        }
        CHECK_MSG(worst <= 1, "tetra vs inverted, view %d: error %g x tolerance", i, worst);
    }
    free(im[0]);
    free(im[1]);
}

/* The unit cube as 1 hex, 6 tets, 5^3 hexes split into 6 tets each, and a
   mix of hexes, wedges and pyramids (also float32 / int32): the slab
   chord. Point numbers shuffled. */
static void test_cube_meshes(void)
{
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 };
    static const char *names[5] = { "1 hex", "6 tets", "5^3 x 6 tets", "mixed hex/wedge/pyramid",
                                    "mixed float32 int32" };
    dvr_view views[32];
    int nv = t_views(views, 32), i, which;
    for (which = 0; which < 5; which++) {
        tmesh m;
        tmesh32 m32;
        dvr_grid *g;
        memset(&m32, 0, sizeof m32);
        if (which == 0) t_cube_mesh(&m, 1, 0, NULL);
        else if (which == 1) t_cube_mesh(&m, 1, 1, NULL);
        else if (which == 2) t_cube_mesh(&m, 5, 1, NULL);
        else t_mixed_mesh(&m);
        tm_shuffle(&m, 12345u + (uint32_t)which);
        g = which == 4 ? tm_grid32(&m, &m32, 0) : tm_grid(&m, 0);
        for (i = 0; i < nv; i++) {
            char name[200];
            t_check_chords(t_view_name(name, sizeof name, names[which], &views[i]), g, 1, &views[i],
                           unit, 41, 30, t_chord_box, unit);
        }
        tm_free(&m);
        tm32_free(&m32);
    }
}

/* A hexahedron with non-planar faces (corner 6 lifted, corner 5 moved):
   the volume depends on how each quadrilateral is split, along the
   diagonal through its smallest point number. Expected: the chord of the
   polyhedron of those 12 triangles, from the parity of the ray's hits
   (Moller-Trumbore); rays through a triangle edge (odd count) are skipped.
   Several numberings, so the diagonals change. */
static void test_hex_twisted(void)
{
    static const int faces[6][4] = { { 0, 3, 2, 1 }, { 4, 5, 6, 7 }, { 0, 1, 5, 4 },
                                     { 1, 2, 6, 5 }, { 2, 3, 7, 6 }, { 3, 0, 4, 7 } };
    dvr_view views[32];
    int nv = t_views(views, 32), i, seed, W = 40, H = 34;
    dvr_tf_point tf[1] = { { 1, 0.25, 0.5, 0.75, 1.7 } };
    double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    for (seed = 1; seed <= 4; seed++) {
        tmesh m;
        double tri[12][3][3], vbb[6];
        size_t ids[8];
        int f, nt = 0, k;
        t_cube_mesh(&m, 1, 0, NULL);
        tm_shuffle(&m, (uint32_t)seed * 2654435761u);
        m.z[tm_find(&m, 1, 1, 1)] = 1.35;
        ids[5] = tm_find(&m, 1, 0, 1);
        m.x[ids[5]] = 1.1;
        m.y[ids[5]] = -0.15;
        m.z[ids[5]] = 0.85;
        for (k = 0; k < 8; k++) ids[k] = (size_t)m.cells[k];
        for (f = 0; f < 6; f++) {
            int r = 0, h, c;
            for (k = 1; k < 4; k++)
                if (ids[faces[f][k]] < ids[faces[f][r]]) r = k;
            for (h = 0; h < 2; h++) {
                int corner[3];
                corner[0] = faces[f][r];
                corner[1] = faces[f][(r + 1 + h) % 4];
                corner[2] = faces[f][(r + 2 + h) % 4];
                for (k = 0; k < 3; k++) {
                    size_t w = ids[corner[k]];
                    double pc[3];
                    pc[0] = m.x[w]; pc[1] = m.y[w]; pc[2] = m.z[w];
                    for (c = 0; c < 3; c++) tri[nt][k][c] = pc[c];
                }
                nt++;
            }
        }
        t_bounds(m.x, m.y, m.z, m.np, vbb);
        for (i = 0; i < nv; i++) {
            char name[200], msg[256], what[40];
            int px, py, rc, skipped = 0;
            tstats st;
            static const double col[3] = { 0.25, 0.5, 0.75 };
            rc = ref_render(tm_grid(&m, 0), 1, &views[i], tf, 1, W, H, rgba, msg, sizeof msg);
            CHECK_MSG(rc == 0, "twisted hex: %s", msg);
            if (rc) continue;
            t_stats_init(&st);
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    double o[3], dir[3], ts[12], L = 0;
                    int nh = 0, a, q;
                    t_pixel_ray(&views[i], vbb, W, H, px, py, o, dir);
                    for (k = 0; k < nt; k++) {
                        double t;
                        if (t_mt(o, dir, tri[k][0], tri[k][1], tri[k][2], &t)) ts[nh++] = t;
                    }
                    if (nh % 2) {
                        skipped++;
                        continue;
                    }
                    for (a = 1; a < nh; a++)
                        for (q = a; q > 0 && ts[q - 1] > ts[q]; q--) {
                            double x = ts[q];
                            ts[q] = ts[q - 1];
                            ts[q - 1] = x;
                        }
                    for (a = 0; a + 1 < nh; a += 2) L += ts[a + 1] - ts[a];
                    t_add_pixel_constant(&st, rgba, W, px, py, L, 1.7, col);
                }
            snprintf(what, sizeof what, "twisted hex numbering %d", seed);
            t_stats_check(&st, t_view_name(name, sizeof name, what, &views[i]), 1, 1);
            CHECK_MSG(skipped < 3, "%s: %d pixels skipped", name, skipped);
        }
        tm_free(&m);
    }
    free(rgba);
}

/* A NaN point coordinate, a NaN point scalar, NaN cell scalars: the cells
   using that point (or those cells) are not drawn. 5^3 x 6 tets with point
   (0,0,0) bad: the cube [0, 0.2]^3 is a hole. */
static void test_tet_holes(void)
{
    static const thole h = { { 0, 0, 0, 1, 1, 1 }, { 0, 0, 0, 0.2, 0.2, 0.2 } };
    dvr_view views[32];
    int nv = t_views(views, 32), i, which;
    for (which = 0; which < 3; which++) {
        tmesh m;
        size_t corner;
        int q;
        t_cube_mesh(&m, 5, 1, NULL);
        tm_shuffle(&m, 777u);
        corner = tm_find(&m, 0, 0, 0);
        if (which == 0) m.x[corner] = NAN;
        else if (which == 1) m.s[corner] = NAN;
        else
            for (q = 0; q < 6; q++) m.cs[q] = NAN;   /* the 6 tets of cube (0,0,0) */
        for (i = 0; i < nv; i++) {
            char name[200];
            t_check_chords(t_view_name(name, sizeof name,
                                       which == 0 ? "tets NaN coordinate"
                                       : which == 1 ? "tets NaN scalar" : "tets NaN cell scalar",
                                       &views[i]),
                           tm_grid(&m, which == 2), 1, &views[i], h.outer, 34, 36, t_chord_hole, &h);
        }
        tm_free(&m);
    }
}

/* Two tets sharing a face, cell values 2 and 4: the shared face's points
   get 3, the apexes 2 and 4; the image is that of the point values. */
static void test_tet_cell_values(void)
{
    static const double P[5][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0.3, 0.3, 0.8 },
                                    { 0.2, 0.4, -0.7 } };
    static const double ps[5] = { 3, 3, 3, 2, 4 };
    tmesh m;
    ttet T[2];
    size_t id[5], c0[4], c1[4];
    dvr_tf_point tf[2];
    dvr_view views[32];
    double vbb[6];
    int nv = t_views(views, 32), i, k, v;
    memset(&m, 0, sizeof m);
    for (k = 0; k < 5; k++) id[k] = tm_point(&m, P[k][0], P[k][1], P[k][2], 0);
    c0[0] = id[0]; c0[1] = id[1]; c0[2] = id[2]; c0[3] = id[3];
    c1[0] = id[0]; c1[1] = id[2]; c1[2] = id[1]; c1[3] = id[4];
    tm_cell(&m, 10, c0, 2);
    tm_cell(&m, 10, c1, 4);
    for (v = 0; v < 4; v++) {
        int a = v < 3 ? v : 3, b = v < 3 ? v : 4;
        memcpy(T[0].p[v], P[a], sizeof P[a]);
        T[0].s[v] = ps[a];
        memcpy(T[1].p[v], P[b], sizeof P[b]);
        T[1].s[v] = ps[b];
    }
    t_bounds(m.x, m.y, m.z, m.np, vbb);
    t_tf_linear2(tf);
    for (i = 0; i < nv; i++) {
        char name[200];
        t_check_tets(t_view_name(name, sizeof name, "tet cell values", &views[i]), tm_grid(&m, 1), 1,
                     T, 2, &views[i], vbb, 40, 34, tf, 1, T_REL, NULL);
    }
    tm_free(&m);
}

/* ---- polyhedral: the unit cube as one cell x in [0, 0.5] and four cells
   x in [0.5, 1] (y, z halves); the big cell's x = 0.5 side is four faces,
   each shared with one small cell, and its four side faces carry the
   hanging points (pentagons, listed from the hanging point). */
typedef struct tpoly {
    dvr_grid g;
    double x[32], y[32], z[32], ps[32], cs[8];
    int64_t off[40], fp[160], own[40], nei[40];
    int32_t off32[40], fp32[160], own32[40], nei32[40];
    size_t np, nf, nfp, nif;
    int id[3][3][3];
} tpoly;

static void tp_face(tpoly *p, const int *pts, int n, int owner, int neighbour, int reverse)
{
    int k;
    if (neighbour >= 0) p->nif++;
    p->off[p->nf] = (int64_t)p->nfp;
    for (k = 0; k < n; k++)   /* reversed: the same first point, the other way round */
        p->fp[p->nfp++] = pts[reverse && k ? n - k : k];
    p->own[p->nf] = owner;
    p->nei[p->nf] = neighbour;
    p->nf++;
    p->off[p->nf] = (int64_t)p->nfp;
}

#define TP(xi, j, k) (p->id[xi][j][k])
static void t_poly_cube_split(tpoly *p, double dx, int int32, const double split[3])
{
    int xi, j, k, jj, kk, f;
    memset(p, 0, sizeof *p);
    for (xi = 0; xi < 3; xi++)
        for (k = 0; k < 3; k++)
            for (j = 0; j < 3; j++) {
                if (xi == 0 && (j == 1 || k == 1)) continue;
                p->x[p->np] = dx + (xi == 1 ? split[0] : 0.5 * xi);
                p->y[p->np] = j == 1 ? split[1] : 0.5 * j;
                p->z[p->np] = k == 1 ? split[2] : 0.5 * k;
                p->ps[p->np] = 1;
                p->id[xi][j][k] = (int)p->np++;
            }
    for (f = 0; f < 5; f++) p->cs[f] = 1;
    /* interior faces first */
    for (kk = 0; kk < 2; kk++)
        for (jj = 0; jj < 2; jj++) {
            int q[4];
            q[0] = TP(1, jj, kk); q[1] = TP(1, jj + 1, kk); q[2] = TP(1, jj + 1, kk + 1); q[3] = TP(1, jj, kk + 1);
            tp_face(p, q, 4, 0, 1 + jj + 2 * kk, (jj + kk) & 1);
        }
    for (kk = 0; kk < 2; kk++) {   /* y = 0.5 between small (0, kk) and (1, kk) */
        int q[4];
        q[0] = TP(1, 1, kk); q[1] = TP(2, 1, kk); q[2] = TP(2, 1, kk + 1); q[3] = TP(1, 1, kk + 1);
        tp_face(p, q, 4, 1 + 2 * kk, 2 + 2 * kk, kk);
    }
    for (jj = 0; jj < 2; jj++) {   /* z = 0.5 between small (jj, 0) and (jj, 1) */
        int q[4];
        q[0] = TP(1, jj, 1); q[1] = TP(2, jj, 1); q[2] = TP(2, jj + 1, 1); q[3] = TP(1, jj + 1, 1);
        tp_face(p, q, 4, 3 + jj, 1 + jj, jj);   /* owner the upper cell: order is no rule */
    }
    /* boundary faces */
    {
        int q[5];
        q[0] = TP(0, 0, 0); q[1] = TP(0, 2, 0); q[2] = TP(0, 2, 2); q[3] = TP(0, 0, 2);
        tp_face(p, q, 4, 0, -1, 0);
        q[0] = TP(1, 0, 1); q[1] = TP(1, 0, 2); q[2] = TP(0, 0, 2); q[3] = TP(0, 0, 0); q[4] = TP(1, 0, 0);
        tp_face(p, q, 5, 0, -1, 0);
        q[0] = TP(1, 2, 1); q[1] = TP(1, 2, 0); q[2] = TP(0, 2, 0); q[3] = TP(0, 2, 2); q[4] = TP(1, 2, 2);
        tp_face(p, q, 5, 0, -1, 1);
        q[0] = TP(1, 1, 0); q[1] = TP(1, 0, 0); q[2] = TP(0, 0, 0); q[3] = TP(0, 2, 0); q[4] = TP(1, 2, 0);
        tp_face(p, q, 5, 0, -1, 0);
        q[0] = TP(1, 1, 2); q[1] = TP(1, 2, 2); q[2] = TP(0, 2, 2); q[3] = TP(0, 0, 2); q[4] = TP(1, 0, 2);
        tp_face(p, q, 5, 0, -1, 1);
    }
    for (kk = 0; kk < 2; kk++)
        for (jj = 0; jj < 2; jj++) {
            int q[4], c = 1 + jj + 2 * kk, jy = 2 * jj, kz = 2 * kk;
            q[0] = TP(2, jj, kk); q[1] = TP(2, jj + 1, kk); q[2] = TP(2, jj + 1, kk + 1); q[3] = TP(2, jj, kk + 1);
            tp_face(p, q, 4, c, -1, jj);
            q[0] = TP(1, jy, kk); q[1] = TP(2, jy, kk); q[2] = TP(2, jy, kk + 1); q[3] = TP(1, jy, kk + 1);
            tp_face(p, q, 4, c, -1, kk);
            q[0] = TP(1, jj, kz); q[1] = TP(2, jj, kz); q[2] = TP(2, jj + 1, kz); q[3] = TP(1, jj + 1, kz);
            tp_face(p, q, 4, c, -1, (jj + kk + 1) & 1);
        }
    memset(&p->g, 0, sizeof p->g);
    p->g.kind = DVR_GRID_POLYHEDRAL;
    p->g.type = DVR_TYPE_FLOAT64;
    p->g.x = p->x;
    p->g.y = p->y;
    p->g.z = p->z;
    p->g.scalar = p->ps;
    p->g.point_count = p->np;
    p->g.cell_count = 5;
    p->g.face_count = p->nf;
    p->g.internal_face_count = p->nif;
    if (int32) {
        size_t i;
        for (i = 0; i <= p->nf; i++) p->off32[i] = (int32_t)p->off[i];
        for (i = 0; i < p->nfp; i++) p->fp32[i] = (int32_t)p->fp[i];
        for (i = 0; i < p->nf; i++) {
            p->own32[i] = (int32_t)p->own[i];
            p->nei32[i] = (int32_t)p->nei[i];
        }
        p->g.index_type = DVR_INDEX_INT32;
        p->g.face_offsets = p->off32;
        p->g.face_points = p->fp32;
        p->g.owner = p->own32;
        p->g.neighbour = p->nei32;
    } else {
        p->g.index_type = DVR_INDEX_INT64;
        p->g.face_offsets = p->off;
        p->g.face_points = p->fp;
        p->g.owner = p->own;
        p->g.neighbour = p->nei;
    }
}
#undef TP

static void t_poly_cube(tpoly *p, double dx, int int32)
{
    static const double half[3] = { 0.5, 0.5, 0.5 };
    t_poly_cube_split(p, dx, int32, half);
}

/* The hanging-node cube: the slab chord (point values int64; cell values
   int32). A NaN cell value leaves its cell out: with the splits moved to
   x = 0.45, y = 0.4, z = 0.6 the box [0.45, 1] x [0, 0.4] x [0, 0.6] is a
   hole (its faces with the big cell and the other small cells become
   boundary faces; kept off the Vbb's centre planes, where a pixel ray can
   lie in a hole's face). */
static void test_poly_hanging(void)
{
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 };
    static const thole h = { { 0, 0, 0, 1, 1, 1 }, { 0.45, 0, 0, 1, 0.4, 0.6 } };
    static const double off_centre[3] = { 0.45, 0.4, 0.6 };
    dvr_view views[32];
    int nv = t_views(views, 32), i, which;
    tpoly *p = (tpoly *)t_alloc(sizeof *p);
    for (which = 0; which < 3; which++) {
        if (which < 2) t_poly_cube(p, 0, which == 1);
        else t_poly_cube_split(p, 0, 0, off_centre);
        if (which >= 1) {
            p->g.scalar_on_cells = 1;
            p->g.scalar = p->cs;
        }
        if (which == 2) p->cs[1] = NAN;
        for (i = 0; i < nv; i++) {
            char name[200];
            if (which < 2)
                t_check_chords(t_view_name(name, sizeof name, which ? "polyhedral cell data int32"
                                                                    : "polyhedral", &views[i]),
                               &p->g, 1, &views[i], unit, 40, 34, t_chord_box, unit);
            else
                t_check_chords(t_view_name(name, sizeof name, "polyhedral NaN cell", &views[i]), &p->g, 1,
                               &views[i], unit, 34, 36, t_chord_hole, &h);
        }
    }
    free(p);
}

/* The value at (y, z) of a face in a plane x = const: barycentric in the
   face's fan triangle (from its first point) that holds the point. */
static double t_fan_value_yz(const tpoly *p, size_t f, const double *pv, double y, double z)
{
    size_t a = (size_t)p->off[f], n = (size_t)(p->off[f + 1] - p->off[f]), k;
    for (k = 1; k + 1 < n; k++) {
        size_t i0 = (size_t)p->fp[a], i1 = (size_t)p->fp[a + k], i2 = (size_t)p->fp[a + k + 1];
        double y0 = p->y[i0], z0 = p->z[i0], y1 = p->y[i1], z1 = p->z[i1], y2 = p->y[i2], z2 = p->z[i2];
        double det = (y1 - y0) * (z2 - z0) - (y2 - y0) * (z1 - z0), w1, w2;
        if (det == 0) continue;
        w1 = ((y - y0) * (z2 - z0) - (y2 - y0) * (z - z0)) / det;
        w2 = ((y1 - y0) * (z - z0) - (y - y0) * (z1 - z0)) / det;
        if (w1 >= -1e-12 && w2 >= -1e-12 && w1 + w2 <= 1 + 1e-12)
            return (1 - w1 - w2) * pv[i0] + w1 * pv[i1] + w2 * pv[i2];
    }
    return NAN;
}

/* Cell values (big 2, small 3, 3.5, 4, 4.5): every point gets the mean over
   its faces of owner and neighbour values (once per face side). Seen along
   x (orthographic, both ways) each pixel crosses x = 0, 0.5, 1 in faces
   found here by position; the two segments are composited by hand. */
static void test_poly_cell_values(void)
{
    tpoly *p = (tpoly *)t_alloc(sizeof *p);
    double pv[32], cnt[32], *rgba;
    dvr_tf_point tf[2];
    int W = 20, H = 22, dirn;
    size_t f, k;
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 };
    t_poly_cube(p, 0, 0);
    p->cs[0] = 2; p->cs[1] = 3; p->cs[2] = 3.5; p->cs[3] = 4; p->cs[4] = 4.5;
    p->g.scalar = p->cs;
    p->g.scalar_on_cells = 1;
    memset(pv, 0, sizeof pv);
    memset(cnt, 0, sizeof cnt);
    for (f = 0; f < p->nf; f++)
        for (k = (size_t)p->off[f]; k < (size_t)p->off[f + 1]; k++) {
            size_t w = (size_t)p->fp[k];
            pv[w] += p->cs[p->own[f]];
            cnt[w] += 1;
            if (f < p->nif) {
                pv[w] += p->cs[p->nei[f]];
                cnt[w] += 1;
            }
        }
    for (k = 0; k < p->np; k++) pv[k] /= cnt[k];
    t_tf_linear2(tf);
    rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    for (dirn = 0; dirn < 2; dirn++) {
        dvr_view v = t_view(0, dirn ? -90 : 90, 0, 1);
        int px, py, c;
        tstats st;
        CHECK(ref_render(&p->g, 1, &v, tf, 2, W, H, rgba, NULL, 0) == 0);
        t_stats_init(&st);
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                double o[3], dir[3], vals[3], ts[3], C[3] = { 0, 0, 0 }, T = 1;
                const double *q = rgba + 4 * ((size_t)py * W + px);
                int m, inside;
                t_pixel_ray(&v, unit, W, H, px, py, o, dir);
                inside = o[1] > 0 && o[1] < 1 && o[2] > 0 && o[2] < 1;
                for (m = 0; m < 3 && inside; m++) {   /* the planes x = 0, 0.5, 1 */
                    double x = 0.5 * m, y, z, best = NAN;
                    ts[m] = (x - o[0]) / dir[0];
                    y = o[1] + ts[m] * dir[1];
                    z = o[2] + ts[m] * dir[2];
                    for (f = 0; f < p->nf; f++) {   /* the face in that plane holding (y, z) */
                        size_t a = (size_t)p->off[f], n = (size_t)(p->off[f + 1] - p->off[f]), e, on = 1;
                        for (e = 0; e < n; e++)
                            if (p->x[p->fp[a + e]] != x) on = 0;
                        if (on && best != best) best = t_fan_value_yz(p, f, pv, y, z);
                    }
                    vals[m] = best;
                }
                for (m = 0; m < 2 && inside; m++) {
                    int a = dir[0] > 0 ? m : 2 - m, b = dir[0] > 0 ? m + 1 : 1 - m;
                    double col[4], alpha;
                    tf_linear(0.5 * (vals[a] + vals[b]), col);
                    alpha = -expm1(-col[3] * fabs(ts[b] - ts[a]));
                    for (c = 0; c < 3; c++) C[c] += T * col[c] * alpha;
                    T *= 1 - alpha;
                }
                for (c = 0; c < 3; c++) t_stats_add(&st, px, py, c, q[c], C[c]);
                t_stats_add(&st, px, py, 3, q[3], 1 - T);
                if (T < 1) st.hit++;
                else st.miss++;
            }
        t_stats_check(&st, dirn ? "polyhedral cell values along -x" : "polyhedral cell values along x",
                      1, 0);
    }
    free(rgba);
    free(p);
}

/* Two tet grids apart: the chords add. Then one call with every volume
   kind (a structured cube, 6 tets, the polyhedral cube, side by side) and a
   fully transparent surface across all of them (which splits segments but
   adds nothing). */
static double t_chord_three(const void *ctx, const double o[3], const double dir[3])
{
    const double *b = (const double *)ctx;   /* three boxes */
    return t_box_chord(b, o, dir) + t_box_chord(b + 6, o, dir) + t_box_chord(b + 12, o, dir);
}

static void test_grid_mixes(void)
{
    static const double boxes[18] = { 0, 0, 0, 1, 1, 1, 1.5, 0, 0, 2.5, 1, 1, 3, 0, 0, 4, 1, 1 };
    static const double all[6] = { 0, 0, 0, 4, 1, 1 };
    ttet T[2];
    tmesh m[2], cube6;
    dvr_grid gg[4];
    dvr_view views[32];
    double vbb[6], b2[6];
    int nv = t_views(views, 32), i, k;
    double a3[3] = { 0, 0.5, 1 };
    tgrid sg = t_box_grid(3, 3, 3, a3, a3, a3, NULL);
    tpoly *p = (tpoly *)t_alloc(sizeof *p);
    double sx[3] = { 0.1, 3.9, 2 }, sy[3] = { 0.1, 0.2, 0.9 }, sz[3] = { 0.2, 0.5, 0.8 };
    int64_t stri[3] = { 0, 1, 2 };
    T[0] = t_tet_a;
    T[1] = t_tet_a;
    for (k = 0; k < 4; k++) {
        T[1].p[k][0] += 1.3;
        T[1].p[k][1] += 0.2;
        T[1].p[k][2] -= 0.1;
    }
    t_tet_mesh(&m[0], &T[0], 0);
    t_tet_mesh(&m[1], &T[1], 1);
    t_tet_bounds(&T[0], vbb);
    t_tet_bounds(&T[1], b2);
    for (k = 0; k < 3; k++) {
        if (b2[k] < vbb[k]) vbb[k] = b2[k];
        if (b2[k + 3] > vbb[k + 3]) vbb[k + 3] = b2[k + 3];
    }
    t_cube_mesh(&cube6, 1, 1, NULL);
    for (k = 0; k < (int)cube6.np; k++) cube6.x[k] += 1.5;
    t_poly_cube(p, 3, 0);
    for (i = 0; i < nv; i++) {
        char name[200];
        gg[0] = *tm_grid(&m[0], 0);
        gg[1] = *tm_grid(&m[1], 0);
        t_check_chords(t_view_name(name, sizeof name, "two tet grids", &views[i]), gg, 2, &views[i],
                       vbb, 44, 30, t_chord_tets2, T);
        gg[0] = sg.g;
        gg[1] = *tm_grid(&cube6, 0);
        gg[2] = p->g;
        memset(&gg[3], 0, sizeof gg[3]);
        gg[3].kind = DVR_GRID_SURFACE;
        gg[3].type = DVR_TYPE_FLOAT64;
        gg[3].x = sx;
        gg[3].y = sy;
        gg[3].z = sz;
        gg[3].point_count = 3;
        gg[3].index_type = DVR_INDEX_INT64;
        gg[3].triangle_count = 1;
        gg[3].triangles = stri;
        gg[3].color[0] = 1;
        gg[3].color[1] = 1;
        gg[3].color[2] = 1;
        gg[3].color[3] = 0;
        t_check_chords(t_view_name(name, sizeof name, "structured + tets + polyhedral + surface",
                                   &views[i]),
                       gg, 4, &views[i], all, 60, 26, t_chord_three, boxes);
    }
    tm_free(&m[0]);
    tm_free(&m[1]);
    tm_free(&cube6);
    tgrid_free(&sg);
    free(p);
}

/* ---- surfaces ------------------------------------------------------------------ */

/* A planar quad (2 triangles) inside the unit cube. Per pixel, in closed
   form: the cube's chord [t0, t1] (clipped by the restrict box [b0, b1] if
   any), the quad's hit ts (Moller-Trumbore); the segment in front, the lit
   surface (shade 0.2 + 0.8 |cos|, from the world normal and the ray), the
   segment behind. The scalar is linear along the ray, so the surface's
   interpolated value is the scalar there. */
typedef struct tsurf {
    double x[4], y[4], z[4];
    int64_t tri[6];
    dvr_grid g;
} tsurf;

static void t_surface_quad(tsurf *s, const float color[4])
{
    static const double qx[4] = { 0.2, 0.8, 0.75, 0.25 }, qy[4] = { 0.2, 0.25, 0.8, 0.7 };
    int k;
    for (k = 0; k < 4; k++) {
        s->x[k] = qx[k];
        s->y[k] = qy[k];
        s->z[k] = 0.3 + 0.2 * qx[k] + 0.3 * qy[k];
    }
    s->tri[0] = 0; s->tri[1] = 1; s->tri[2] = 2;
    s->tri[3] = 0; s->tri[4] = 2; s->tri[5] = 3;
    memset(&s->g, 0, sizeof s->g);
    s->g.kind = DVR_GRID_SURFACE;
    s->g.type = DVR_TYPE_FLOAT64;
    s->g.x = s->x;
    s->g.y = s->y;
    s->g.z = s->z;
    s->g.point_count = 4;
    s->g.index_type = DVR_INDEX_INT64;
    s->g.triangle_count = 2;
    s->g.triangles = s->tri;
    memcpy(s->g.color, color, sizeof s->g.color);
}

typedef struct tsurf_case {
    const char *name;
    float color[4];
    int linear, volume, box;
} tsurf_case;

static void test_surface(void)
{
    static const tsurf_case cases[] = {
        { "opaque surface in cube", { 0.75f, 0.5f, 0.25f, 1.0f }, 0, 1, 0 },
        { "half-transparent surface in linear cube", { 0.25f, 1.0f, 0.5f, 0.5f }, 1, 1, 0 },
        { "surface in cube, restrict box", { 0.5f, 0.5f, 1.0f, 0.75f }, 1, 1, 1 },
        { "surface alone", { 1.0f, 0.25f, 0.5f, 0.625f }, 0, 0, 0 },
    };
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 };
    static const double rbox[6] = { -1, -1, -1, 0.5, 2, 2 };
    dvr_view views[32];
    int nv = t_views(views, 32), i, W = 40, H = 36;
    size_t ci;
    double a01[2] = { 0, 1 }, *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    dvr_tf_point tf[2];
    t_tf_linear2(tf);
    for (ci = 0; ci < sizeof cases / sizeof cases[0]; ci++) {
        const tsurf_case *sc = &cases[ci];
        tgrid cube = t_box_grid(2, 2, 2, a01, a01, a01, sc->linear ? t_lin_scalar : NULL);
        tsurf s;
        dvr_grid gg[2];
        double vbb[6], n[3], e1[3], e2[3], nn;
        int k;
        if (!sc->linear)
            for (k = 0; k < 8; k++) cube.s[k] = 3.5;
        t_surface_quad(&s, sc->color);
        e1[0] = s.x[1] - s.x[0]; e1[1] = s.y[1] - s.y[0]; e1[2] = s.z[1] - s.z[0];
        e2[0] = s.x[2] - s.x[0]; e2[1] = s.y[2] - s.y[0]; e2[2] = s.z[2] - s.z[0];
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        gg[0] = s.g;
        gg[1] = cube.g;
        if (sc->volume) {
            memcpy(vbb, unit, sizeof vbb);
            if (sc->box) vbb[3] = 0.5;
        } else {
            t_bounds(s.x, s.y, s.z, 4, vbb);
        }
        for (i = 0; i < nv; i++) {
            dvr_view v = views[i];
            char name[200], msg[256];
            int px, py, rc, surf_seen = 0;
            tstats st;
            if (sc->box) {
                v.has_restrict_box = 1;
                memcpy(v.restrict_box, rbox, sizeof rbox);
            }
            rc = ref_render(gg, sc->volume ? 2 : 1, &v, tf, 2, W, H, rgba, msg, sizeof msg);
            CHECK_MSG(rc == 0, "%s: %s", sc->name, msg);
            if (rc) continue;
            t_stats_init(&st);
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    double o[3], dir[3], t0 = 0, t1 = 0, b0 = -1e300, b1 = 1e300, ts = 0, C[3] = { 0, 0, 0 };
                    double T = 1, P[3][3];
                    const double *q = rgba + 4 * ((size_t)py * W + px);
                    int in_vol, hit = 0, h, c;
                    t_pixel_ray(&v, vbb, W, H, px, py, o, dir);
                    in_vol = sc->volume && t_slab(unit, o, dir, &t0, &t1) && t1 > t0;
                    if (sc->box && !t_slab(rbox, o, dir, &b0, &b1)) b0 = 1e300, b1 = -1e300;
                    for (h = 0; h < 2 && !hit; h++) {
                        for (k = 0; k < 3; k++) {
                            int w = (int)s.tri[3 * h + k];
                            P[k][0] = s.x[w];
                            P[k][1] = s.y[w];
                            P[k][2] = s.z[w];
                        }
                        hit = t_mt(o, dir, P[0], P[1], P[2], &ts);
                    }
                    if (hit && sc->box && !(ts >= b0 && ts <= b1)) hit = 0;
                    /* front segment, surface, back segment */
                    for (h = 0; h < 2; h++) {
                        double lo = t0 > b0 ? t0 : b0, hi = t1 < b1 ? t1 : b1;
                        if (hit) {
                            if (h == 0 && ts < hi) hi = ts;
                            if (h == 1 && ts > lo) lo = ts;
                        } else if (h == 1) {
                            break;
                        }
                        if (in_vol && hi > lo) {
                            double va = sc->linear ? 2 + 3 * (o[0] + lo * dir[0]) : 3.5;
                            double vb = sc->linear ? 2 + 3 * (o[0] + hi * dir[0]) : 3.5;
                            double col[4], alpha;
                            tf_linear(0.5 * (va + vb), col);
                            alpha = -expm1(-col[3] * (hi - lo));
                            for (c = 0; c < 3; c++) C[c] += T * col[c] * alpha;
                            T *= 1 - alpha;
                        }
                        if (h == 0 && hit) {
                            double cosang = fabs(n[0] * dir[0] + n[1] * dir[1] + n[2] * dir[2]) / nn;
                            double shade = 0.2 + 0.8 * cosang, a = sc->color[3];
                            for (c = 0; c < 3; c++) C[c] += T * a * shade * sc->color[c];
                            T *= 1 - a;
                            surf_seen++;
                        }
                    }
                    for (c = 0; c < 3; c++) t_stats_add(&st, px, py, c, q[c], C[c]);
                    t_stats_add(&st, px, py, 3, q[3], 1 - T);
                    if (T < 1) st.hit++;
                    else st.miss++;
                }
            t_stats_check(&st, t_view_name(name, sizeof name, sc->name, &v), 1, 1);
            CHECK_MSG(surf_seen > 10, "%s: the surface covers %d pixels", name, surf_seen);
        }
        tgrid_free(&cube);
    }
    free(rgba);
}

/* Bad input of the new kinds: nonzero and a message. */
static void test_errors_unstructured(void)
{
    tmesh m;
    tpoly *p = (tpoly *)t_alloc(sizeof *p);
    tsurf s;
    static const float col[4] = { 1, 1, 1, 1 }, badcol[4] = { 1, 1.5f, 1, 1 };
    dvr_tf_point tf[1] = { { 1, 1, 1, 1, 1 } };
    dvr_view v = t_view(0, 0, 0, 1);
    double rgba[4];
    char msg[256];
    dvr_grid g;
    t_tet_mesh(&m, &t_tet_a, 0);
    CHECK(ref_render(tm_grid(&m, 0), 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) == 0);
    m.cells[2] = 4;                               /* no point 4 */
    msg[0] = 0;
    CHECK(ref_render(tm_grid(&m, 0), 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    m.cells[2] = -1;
    msg[0] = 0;
    CHECK(ref_render(tm_grid(&m, 0), 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    m.cells[2] = 2;
    m.types[0] = 11;                              /* VTK voxel: not supported */
    msg[0] = 0;
    CHECK(ref_render(tm_grid(&m, 0), 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    m.types[0] = 10;
    g = *tm_grid(&m, 0);
    g.type = (dvr_type)7;
    msg[0] = 0;
    CHECK(ref_render(&g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    g = *tm_grid(&m, 0);
    g.cell_types = NULL;                          /* NULL: all tetrahedra */
    CHECK(ref_render(&g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) == 0);
    g.index_type = (dvr_index_type)3;
    msg[0] = 0;
    CHECK(ref_render(&g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    tm_free(&m);
    t_poly_cube(p, 0, 0);
    CHECK(ref_render(&p->g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) == 0);
    p->own[3] = 5;                                /* no cell 5 */
    msg[0] = 0;
    CHECK(ref_render(&p->g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    p->own[3] = 0;
    p->nei[0] = 0;                                /* owner = neighbour */
    msg[0] = 0;
    CHECK(ref_render(&p->g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    p->nei[0] = 1;
    p->off[1] = p->off[0] + 2;                    /* a face of 2 points */
    msg[0] = 0;
    CHECK(ref_render(&p->g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    free(p);
    t_surface_quad(&s, col);
    CHECK(ref_render(&s.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) == 0);
    t_surface_quad(&s, badcol);
    msg[0] = 0;
    CHECK(ref_render(&s.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
    t_surface_quad(&s, col);
    s.tri[4] = 9;
    msg[0] = 0;
    CHECK(ref_render(&s.g, 1, &v, tf, 1, 1, 1, rgba, msg, sizeof msg) != 0 && msg[0]);
}

/* ---- real meshes: the LOX post tets (VTK) and the bullet (AFLR3) ----------------- */

static unsigned char *t_read_file(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf;
    long n;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    buf = (unsigned char *)t_alloc((size_t)n + 1);
    if (fread(buf, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        free(buf);
        return NULL;
    }
    fclose(f);
    buf[n] = 0;
    *size = (size_t)n;
    return buf;
}

static uint32_t t_be32(const unsigned char *b)
{
    return (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3];
}

/* Just enough of legacy VTK: a BINARY UNSTRUCTURED_GRID of tetrahedra with
   float points and the first 1-component float array of POINT_DATA (FIELD
   or SCALARS) as the point values. Returns 0 if it cannot. */
static int t_load_vtk_tets(const char *path, tmesh *m)
{
    size_t size, pos = 0, np = 0, nc = 0, csize = 0, i;
    unsigned char *buf = t_read_file(path, &size);
    const unsigned char *pts = NULL, *cells = NULL, *types = NULL, *vals = NULL;
    int in_pd = 0, lines = 0;
    memset(m, 0, sizeof *m);
    if (!buf) return 0;
    while (pos < size) {
        char line[256], word[64], type[64];
        size_t len = 0, a = 0, b = 0;
        int ncomp = 0;
        while (pos < size && buf[pos] != '\n') {
            if (len + 1 < sizeof line) line[len++] = (char)buf[pos];
            pos++;
        }
        pos++;
        line[len] = 0;
        if (++lines == 3 && strncmp(line, "BINARY", 6) != 0) break;
        if (sscanf(line, "%63s", word) != 1) continue;
        if (strcmp(word, "POINTS") == 0 && sscanf(line, "%*s %zu %63s", &a, type) == 2 &&
            strcmp(type, "float") == 0) {
            np = a;
            pts = buf + pos;
            pos += 12 * a;
        } else if (strcmp(word, "CELLS") == 0 && sscanf(line, "%*s %zu %zu", &a, &b) == 2) {
            nc = a;
            csize = b;
            cells = buf + pos;
            pos += 4 * b;
        } else if (strcmp(word, "CELL_TYPES") == 0 && sscanf(line, "%*s %zu", &a) == 1) {
            types = buf + pos;
            pos += 4 * a;
        } else if (strcmp(word, "POINT_DATA") == 0) {
            in_pd = 1;
        } else if (strcmp(word, "CELL_DATA") == 0) {
            in_pd = 0;
        } else if (strcmp(word, "FIELD") == 0) {
            continue;
        } else if (strcmp(word, "SCALARS") == 0 || strcmp(word, "LOOKUP_TABLE") == 0) {
            if (strcmp(word, "SCALARS") == 0) continue;
            if (in_pd && !vals) vals = buf + pos;
            pos += 4 * np;
        } else if (sscanf(line, "%*s %d %zu %63s", &ncomp, &a, type) == 3) {   /* a FIELD array */
            size_t w = strcmp(type, "double") == 0 ? 8 : 4;
            if (in_pd && !vals && ncomp == 1 && a == np && w == 4) vals = buf + pos;
            pos += w * (size_t)ncomp * a;
        }
    }
    if (!pts || !cells || !types || !vals || pos > size + 1 || csize != 5 * nc) {
        free(buf);
        return 0;
    }
    for (i = 0; i < np; i++) {
        float f[4];
        uint32_t u[4];
        int k;
        for (k = 0; k < 3; k++) u[k] = t_be32(pts + 12 * i + 4 * (size_t)k);
        u[3] = t_be32(vals + 4 * i);
        memcpy(f, u, sizeof f);
        tm_point(m, f[0], f[1], f[2], f[3]);
    }
    for (i = 0; i < nc; i++) {
        size_t v[4];
        int k;
        if (t_be32(cells + 20 * i) != 4 || t_be32(types + 4 * i) != 10) {
            tm_free(m);
            free(buf);
            return 0;
        }
        for (k = 0; k < 4; k++) v[k] = t_be32(cells + 20 * i + 4 + 4 * (size_t)k);
        tm_cell(m, 10, v, 1);
    }
    free(buf);
    return 1;
}

/* AFLR3 .ugrid, ASCII, tetrahedra only (1-based); the point value s(p). */
static int t_load_ugrid_tets(const char *path, tmesh *m, double (*scalar)(const double *p))
{
    size_t size, i, h[7];
    unsigned char *buf = t_read_file(path, &size);
    char *s, *e;
    int k;
    memset(m, 0, sizeof *m);
    if (!buf) return 0;
    s = (char *)buf;
    for (k = 0; k < 7; k++) {
        h[k] = (size_t)strtoul(s, &e, 10);
        if (e == s) {
            free(buf);
            return 0;
        }
        s = e;
    }
    if (h[2] || h[4] || h[5] || h[6]) {   /* only triangles and tets here */
        free(buf);
        return 0;
    }
    for (i = 0; i < h[0]; i++) {
        double p[3];
        for (k = 0; k < 3; k++) {
            p[k] = strtod(s, &e);
            s = e;
        }
        tm_point(m, p[0], p[1], p[2], scalar(p));
    }
    for (i = 0; i < 4 * h[1]; i++) {   /* boundary triangles and their ids */
        strtol(s, &e, 10);
        s = e;
    }
    for (i = 0; i < h[3]; i++) {
        size_t v[4];
        for (k = 0; k < 4; k++) {
            v[k] = (size_t)strtoul(s, &e, 10) - 1;
            if (e == s || v[k] >= h[0]) {
                tm_free(m);
                free(buf);
                return 0;
            }
            s = e;
        }
        tm_cell(m, 10, v, 1);
    }
    free(buf);
    return 1;
}

static double t_bullet_scalar(const double *p)
{
    return sqrt((p[0] - 4) * (p[0] - 4) + p[1] * p[1] + p[2] * p[2]);
}

/* A view that puts world point c at the screen centre. */
static dvr_view t_view_at(double rx, double ry, double rz, int ortho, double scale,
                          const double c[3], const double vbb[6])
{
    dvr_view v = t_view(rx, ry, rz, ortho);
    double q[3];
    int a;
    for (a = 0; a < 3; a++) q[a] = c[a] - 0.5 * (vbb[a] + vbb[a + 3]);
    t_rotate_axis(q, 0, rx);
    t_rotate_axis(q, 1, ry);
    t_rotate_axis(q, 2, rz);
    v.scale = scale;
    v.translate[0] = -q[0];
    v.translate[1] = -q[1];
    return v;
}

/* The reference on the real meshes against the closed form per tet (each
   tet's chord, its linear interpolant at the ends), at a sample of pixels:
   post.vtk with its pressure at 96 x 96, the bullet (a body inside a box:
   non-convex, an internal boundary) with a distance field at 64 x 64. */
#define N_POST_CHECKS 11           /* the SKIP counts when the files are absent */
#define N_BULLET_CHECKS 11

static void test_data_meshes(void)
{
    char path[1024];
    tmesh m;
    double vbb[6];
    int vi, t0 = test_checks();
    snprintf(path, sizeof path, "%s/%s", test_data_dir(), "post_tetra_vtk/post.vtk");
    if (!t_load_vtk_tets(path, &m)) {
        SKIP(N_POST_CHECKS, "post.vtk missing or unreadable (set DVR_DATA)");
    } else {
        dvr_tf_point tf[2] = { { 0.4, 0.1, 0.3, 0.9, 0.3 }, { 1.6, 0.9, 0.4, 0.1, 2.0 } };
        ttet *T = t_mesh_tets(&m);
        CHECK(m.np == 2288 && m.nc == 8750);
        t_bounds(m.x, m.y, m.z, m.np, vbb);
        for (vi = 0; vi < 3; vi++) {
            dvr_view view = vi == 0 ? t_view(0, 0, 0, 1) : vi == 1 ? t_view(-90, -10, 0, 0)
                                                                    : t_view(30, 40, 50, 0);
            char name[200];
            int cracks, seen = t_check_tets(t_view_name(name, sizeof name, "post.vtk", &view),
                                            tm_grid(&m, 0), 1, T, m.nc, &view, vbb, 96, 96, tf, 4,
                                            1e-9, &cracks);
            CHECK_MSG(seen > 60 && cracks < seen, "%s: %d sampled pixels see the volume, %d cross the seam",
                      name, seen, cracks);
        }
        free(T);
        tm_free(&m);
        CHECKS_RAN(t0, N_POST_CHECKS, "post.vtk");
    }
    t0 = test_checks();
    snprintf(path, sizeof path, "%s/%s", test_data_dir(), "bullet_ugrid/bullet-inviscid.ugrid");
    if (!t_load_ugrid_tets(path, &m, t_bullet_scalar)) {
        SKIP(N_BULLET_CHECKS, "bullet-inviscid.ugrid missing or unreadable (set DVR_DATA)");
    } else {
        dvr_tf_point tf[2] = { { 0, 1.0, 0.8, 0.2, 0.8 }, { 6, 0.1, 0.2, 0.9, 0.002 } };
        static const double body[3] = { 4, 0, 0 };
        ttet *T = t_mesh_tets(&m);
        CHECK(m.np == 14504 && m.nc == 76096);
        t_bounds(m.x, m.y, m.z, m.np, vbb);
        for (vi = 0; vi < 3; vi++) {
            dvr_view view = vi == 0 ? t_view(30, 40, 50, 0)
                          : vi == 1 ? t_view_at(0, 0, 0, 1, 25, body, vbb)
                                    : t_view_at(-60, 25, 10, 0, 20, body, vbb);
            char name[200];
            int seen = t_check_tets(t_view_name(name, sizeof name, "bullet", &view), tm_grid(&m, 0), 1, T,
                                    m.nc, &view, vbb, 64, 64, tf, 6, 1e-9, NULL);
            CHECK_MSG(seen > 40, "%s: %d sampled pixels see the volume", name, seen);
        }
        free(T);
        tm_free(&m);
        CHECKS_RAN(t0, N_BULLET_CHECKS, "the bullet");
    }
    free(t_ch);
    t_ch = NULL;
    t_ch_cap = 0;
}

/* ---- the converged rule (ref_render_rule, REF_RULE_CONVERGED) ------------- */

/* erfcx(x) = exp(x^2) erfc(x), fine in double for the moderate x used here */
static double t_erfcx(double x) { return exp(x * x) * erfc(x); }

/* Segment level, against closed forms: a constant TF gives
   1 - exp(-tau L); a tau linear in the value gives the transparency
   exp(-(tau_f + tau_b) L / 2) and (colour linear too) the colour of the
   Williams-Max / Moreland-Angel form with Psi from erfcx; a step is a cut. */
static void test_converged_segment(void)
{
    static const double cases[][3] = {   /* sf, sb, L */
        { 0.2, 0.9, 0.7 }, { 0.9, 0.2, 0.7 }, { 0.5, 0.5, 1.3 }, { 0, 1, 1e-9 },
        { 0.1, 0.6, 3.0 }, { 1, 0, 0.05 }, { -0.5, 1.5, 0.4 }, { 0.3, 0.31, 25 },
    };
    size_t k;
    int c;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const double sf = cases[k][0], sb = cases[k][1], L = cases[k][2];
        double out[4], T, want;
        /* constant TF (one point, and two equal points) */
        dvr_tf_point one[1] = { { 0.5, 0.3, 0.6, 0.9, 2.5 } };
        dvr_tf_point two[2] = { { 0.0, 0.3, 0.6, 0.9, 2.5 }, { 1.0, 0.3, 0.6, 0.9, 2.5 } };
        ref_segment_converged(one, 1, sf, sb, L, out, &T);
        want = -expm1(-2.5 * L);
        CHECK_NEAR(out[3], want, 1e-12 * want + 1e-300);
        CHECK_NEAR(T, exp(-2.5 * L), 1e-15);
        for (c = 0; c < 3; c++) CHECK_NEAR(out[c], (&one[0].r)[c] * want, 1e-12 * want);
        ref_segment_converged(two, 2, sf, sb, L, out, &T);
        CHECK_NEAR(out[3], want, 1e-12 * want);
        for (c = 0; c < 3; c++) CHECK_NEAR(out[c], (&two[0].r)[c] * want, 1e-12 * want);
    }
    /* linear tau and colour in the value over [0, 1] (clamped outside) */
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        static const dvr_tf_point lin[2] = { { 0, 0.1, 0.9, 0.5, 0.5 }, { 1, 0.8, 0.2, 0.5, 3.5 } };
        const double sf = cases[k][0], sb = cases[k][1], L = cases[k][2];
        double cf = sf < 0 ? 0 : sf > 1 ? 1 : sf, cb = sb < 0 ? 0 : sb > 1 ? 1 : sb;
        double out[4], T, tf_, tb_, a, b, d, zeta, psi, om, want_c[3];
        long evals;
        if (cf != sf || cb != sb) continue;          /* the closed form needs one linear piece */
        evals = ref_segment_converged(lin, 2, sf, sb, L, out, &T);
        tf_ = 0.5 + 3 * sf;
        tb_ = 0.5 + 3 * sb;
        CHECK_NEAR(T, exp(-(tf_ + tb_) * L / 2), 1e-14 * exp(-(tf_ + tb_) * L / 2));
        CHECK_NEAR(out[3], -expm1(-(tf_ + tb_) * L / 2), 1e-12 * out[3]);
        a = tf_ * L;
        b = tb_ * L;
        d = b - a;
        zeta = exp(-(a + b) / 2);
        if (d > 1e-3 && a / sqrt(2 * d) <= 5) {
            psi = sqrt(T_PI / (2 * d)) * (t_erfcx(a / sqrt(2 * d)) - zeta * t_erfcx(b / sqrt(2 * d)));
            om = 1 - psi;
        } else {
            /* d < 0 (Dawson's integral), a small d (the erfcx terms
               cancel) or a large erfcx argument: 1 - psi = integral_0^1
               -expm1(-a t - d t^2/2) dt (no cancellation for thin
               segments) by composite Simpson, 200000 panels (error below
               1e-15 for these sizes) */
            int m, np = 200000;
            double sum = 0, hh = 1.0 / np;
            for (m = 0; m <= np; m++) {
                double t = m * hh, w = m == 0 || m == np ? 1 : m % 2 ? 4 : 2;
                sum += w * -expm1(-a * t - d * t * t / 2);
            }
            om = sum * hh / 3;
            psi = 1 - om;
        }
        for (c = 0; c < 3; c++) {
            double Cf = (&lin[0].r)[c] + ((&lin[1].r)[c] - (&lin[0].r)[c]) * sf;
            double Cb = (&lin[0].r)[c] + ((&lin[1].r)[c] - (&lin[0].r)[c]) * sb;
            want_c[c] = Cb * (-expm1(-(a + b) / 2) - om) + Cf * om;   /* psi - zeta, 1 - psi */
            CHECK_MSG(fabs(out[c] - want_c[c]) <= 1e-12 * fabs(want_c[c]) + 1e-16,
                      "linear TF sf %g sb %g L %g channel %d: %.17g, closed form %.17g", sf, sb, L,
                      c, out[c], want_c[c]);
        }
        CHECK(evals > 0 && evals < 2000);
    }
    /* a step at 0.5 (the repeated value): tau 1 below, 4 above;
       T = exp(-(1 * 0.5 + 4 * 0.5) L) for sf 0 .. sb 1 */
    {
        static const dvr_tf_point step[4] = { { 0, 1, 0, 0, 1 }, { 0.5, 1, 0, 0, 1 },
                                              { 0.5, 0, 0, 1, 4 }, { 1, 0, 0, 1, 4 } };
        double out[4], T, L = 0.8, T1 = exp(-0.5 * L), T2 = exp(-2.0 * L);
        ref_segment_converged(step, 4, 0, 1, L, out, &T);
        CHECK_NEAR(T, T1 * T2, 1e-15);
        CHECK_NEAR(out[0], 1 - T1, 1e-13);            /* red in front */
        CHECK_NEAR(out[1], 0, 1e-300);
        CHECK_NEAR(out[2], T1 * (1 - exp(-2.0 * L)), 1e-13);   /* blue behind it */
        ref_segment_converged(step, 4, 1, 0, L, out, &T);     /* and seen from the other side */
        CHECK_NEAR(T, T1 * T2, 1e-15);
        CHECK_NEAR(out[2], 1 - T2, 1e-13);
        CHECK_NEAR(out[0], T2 * (1 - T1), 1e-13);
    }
    /* an extreme extinction: tau L = 1e8, opaque, colour = rgb */
    {
        static const dvr_tf_point huge[2] = { { 0, 0.2, 0.4, 0.6, 1e8 }, { 1, 0.2, 0.4, 0.6, 1e8 } };
        double out[4], T;
        ref_segment_converged(huge, 2, 0, 1, 1, out, &T);
        CHECK_NEAR(out[3], 1, 1e-15);
        CHECK_NEAR(out[0], 0.2, 1e-12);
        CHECK_NEAR(out[2], 0.6, 1e-12);
        CHECK(T == 0);
    }
}

/* Whole images: for a constant TF the converged rule gives 1 - exp(-tau L)
   per pixel (L the chord) to 1e-12; on the linear slab its alpha is
   1 - exp(-integral of tau) along the ray (exact for the linear scalar);
   a narrow TF peak between the two vertex values of one cell is missed by
   the average rule and seen by the converged one. */
static void test_converged_images(void)
{
    static const double unit[6] = { 0, 0, 0, 1, 1, 1 }, a01[2] = { 0, 1 };
    static const double col[3] = { 0.25, 0.5, 0.75 };
    dvr_view views[32];
    int nv = t_views(views, 32), i, W = 29, H = 23, px, py, c;
    double *rgba = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
    char msg[256];
    {   /* constant TF on the 4^3 cube */
        double ax[5];
        dvr_tf_point tf[1] = { { 1, 0.25, 0.5, 0.75, 1.7 } };
        tgrid g;
        t_axis(ax, 5, 0, 1);
        g = t_box_grid(5, 5, 5, ax, ax, ax, t_lin_scalar);
        for (i = 0; i < nv; i++) {
            char name[200];
            int rc = ref_render_rule(&g.g, 1, &views[i], tf, 1, W, H, REF_RULE_CONVERGED, rgba, msg,
                                     sizeof msg);
            double worst = 0;
            int hit = 0;
            CHECK_MSG(rc == 0, "converged cube: %s", msg);
            if (rc) continue;
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    double o[3], dir[3], L, alpha;
                    const double *p = rgba + 4 * ((size_t)py * W + px);
                    t_pixel_ray(&views[i], unit, W, H, px, py, o, dir);
                    L = t_box_chord(unit, o, dir);
                    alpha = L > 0 ? -expm1(-1.7 * L) : 0;
                    if (alpha > 0) hit++;
                    if (fabs(p[3] - alpha) > worst) worst = fabs(p[3] - alpha);
                    for (c = 0; c < 3; c++)
                        if (fabs(p[c] - col[c] * alpha) > worst) worst = fabs(p[c] - col[c] * alpha);
                }
            CHECK_MSG(worst <= 1e-12 && hit > 0, "%s: converged rule off 1 - exp(-tau L) by %.3g",
                      t_view_name(name, sizeof name, "constant TF, 4^3 cube", &views[i]), worst);
        }
        tgrid_free(&g);
    }
    {   /* the linear slab's scalar 2 + 3x, tau linear in the value: along x
           the optical depth is integral_0^1 tau(2 + 3x) dx in closed form */
        static const double ax[5] = { 0, 0.1, 0.35, 0.6, 1 };
        static const dvr_tf_point tf[2] = { { 2, 0.1, 0.9, 0.5, 0.4 }, { 5, 0.9, 0.3, 0.5, 3.0 } };
        tgrid g = t_box_grid(5, 2, 2, ax, a01, a01, t_lin_scalar);
        dvr_view v = t_view(0, 90, 0, 1);
        double depth = 0.4 + 0.5 * 2.6;   /* mean of tau over the ray */
        CHECK(ref_render_rule(&g.g, 1, &v, tf, 2, 2, 2, REF_RULE_CONVERGED, rgba, NULL, 0) == 0);
        CHECK_NEAR(rgba[3], -expm1(-depth), 1e-12);
        CHECK_NEAR(rgba[2], 0.5 * -expm1(-depth), 1e-12);   /* blue is constant */
        tgrid_free(&g);
    }
    {   /* one cell, scalar = x, TF zero but for a peak 0.29 .. 0.31 (tau
           up to 200): along x the average rule looks up 0.5 and sees
           nothing; the optical depth is 200 * 0.02 / 2 = 2 */
        static const dvr_tf_point tf[5] = { { 0, 1, 0.5, 0.2, 0 }, { 0.29, 1, 0.5, 0.2, 0 },
                                            { 0.30, 1, 0.5, 0.2, 200 }, { 0.31, 1, 0.5, 0.2, 0 },
                                            { 1, 1, 0.5, 0.2, 0 } };
        tgrid g = t_box_grid(2, 2, 2, a01, a01, a01, NULL);
        size_t k;
        double *avg = (double *)t_alloc((size_t)W * H * 4 * sizeof(double));
        int seen = 0, missed = 0, inside = 0;
        dvr_view v = t_view(0, 90, 0, 1);
        for (k = 0; k < 8; k++) g.s[k] = g.x[k];
        CHECK(ref_render_rule(&g.g, 1, &v, tf, 5, W, H, REF_RULE_CONVERGED, rgba, msg, sizeof msg) == 0);
        CHECK(ref_render_rule(&g.g, 1, &v, tf, 5, W, H, REF_RULE_AVERAGE, avg, msg, sizeof msg) == 0);
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                double o[3], dir[3], L;
                const double *p = rgba + 4 * ((size_t)py * W + px), *q = avg + 4 * ((size_t)py * W + px);
                t_pixel_ray(&v, unit, W, H, px, py, o, dir);
                L = t_box_chord(unit, o, dir);
                if (!(L > 0)) continue;
                inside++;
                if (fabs(p[3] - -expm1(-2.0)) <= 1e-12 && fabs(p[0] - -expm1(-2.0)) <= 1e-12 &&
                    fabs(p[2] - 0.2 * -expm1(-2.0)) <= 1e-12)
                    seen++;
                if (q[3] == 0 && q[0] == 0) missed++;
            }
        CHECK_MSG(inside > 0 && seen == inside, "narrow peak: the converged rule saw %d of %d pixels",
                  seen, inside);
        CHECK_MSG(inside > 0 && missed == inside, "narrow peak: the average rule saw %d of %d pixels",
                  inside - missed, inside);
        /* oblique, orthographic: the rays that enter at x = 0 and leave at
           x = 1 (or back) cross the whole peak: optical depth 2 L; the
           average rule still sees nothing on them */
        v = t_view(6, 75, 10, 1);
        CHECK(ref_render_rule(&g.g, 1, &v, tf, 5, W, H, REF_RULE_CONVERGED, rgba, msg, sizeof msg) == 0);
        CHECK(ref_render_rule(&g.g, 1, &v, tf, 5, W, H, REF_RULE_AVERAGE, avg, msg, sizeof msg) == 0);
        inside = seen = missed = 0;
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                double o[3], dir[3], t0, t1, x0, x1, want;
                const double *p = rgba + 4 * ((size_t)py * W + px), *q = avg + 4 * ((size_t)py * W + px);
                t_pixel_ray(&v, unit, W, H, px, py, o, dir);
                if (!t_slab(unit, o, dir, &t0, &t1) || !(t1 > t0)) continue;
                x0 = o[0] + t0 * dir[0];
                x1 = o[0] + t1 * dir[0];
                if (!(fabs(fabs(x1 - x0) - 1) < 1e-12)) continue;
                inside++;
                want = -expm1(-2.0 * (t1 - t0));
                if (fabs(p[3] - want) <= 1e-12 && fabs(p[1] - 0.5 * want) <= 1e-12) seen++;
                if (q[3] == 0) missed++;
            }
        CHECK_MSG(inside > 10 && seen == inside && missed == inside,
                  "narrow peak, oblique: %d rays cross it, converged right on %d, average blind on %d",
                  inside, seen, missed);
        free(avg);
        tgrid_free(&g);
    }
    {   /* rule 2 is refused */
        tgrid g = t_box_grid(2, 2, 2, a01, a01, a01, NULL);
        dvr_tf_point tf[1] = { { 1, 1, 1, 1, 1 } };
        dvr_view v = t_view(0, 0, 0, 1);
        msg[0] = 0;
        CHECK(ref_render_rule(&g.g, 1, &v, tf, 1, 4, 4, 2, rgba, msg, sizeof msg) != 0);
        CHECK(strstr(msg, "rule 2") != NULL);
        tgrid_free(&g);
    }
    free(rgba);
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
    test_tetra();
    test_cube_meshes();
    test_hex_twisted();
    test_tet_holes();
    test_tet_cell_values();
    test_poly_hanging();
    test_poly_cell_values();
    test_grid_mixes();
    test_surface();
    test_errors_unstructured();
    test_data_meshes();
    test_converged_segment();
    test_converged_images();
    return test_summary();
}
