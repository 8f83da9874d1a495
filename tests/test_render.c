/* Closed-form tests of the scanline renderer: every expected value here is
   computed from geometry (chord lengths, the segment rule summed by hand),
   never from the renderer. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include <string.h>

/* ---- the view contract, evaluated independently in long double ---------- */
typedef struct { long double o[3], d[3]; } ray;

/* The world-space sight line of pixel (px, py) for a view over Vbb `vbb`
   (paper §6: rotate X, Y, Z; eye at (0, 0, e_o) after rotation; eq. (1)). */
static ray pixel_ray(const dvr_view *v, const double vbb[6], int W, int H, int px, int py)
{
    long double c[3], d = 0, R[9], xs, ys, s = v->scale ? v->scale : 1;
    long double rx = v->rotate[0] * 3.14159265358979323846L / 180, ry = v->rotate[1] * 3.14159265358979323846L / 180,
                rz = v->rotate[2] * 3.14159265358979323846L / 180;
    long double Rx[9] = { 1, 0, 0, 0, cosl(rx), -sinl(rx), 0, sinl(rx), cosl(rx) };
    long double Ry[9] = { cosl(ry), 0, sinl(ry), 0, 1, 0, -sinl(ry), 0, cosl(ry) };
    long double Rz[9] = { cosl(rz), -sinl(rz), 0, sinl(rz), cosl(rz), 0, 0, 0, 1 };
    long double T[9], pv[3], dv[3];
    ray r;
    int i, j, k;
    for (i = 0; i < 3; i++) {
        c[i] = 0.5L * ((long double)vbb[i] + vbb[i + 3]);
        d += ((long double)vbb[i + 3] - vbb[i]) * ((long double)vbb[i + 3] - vbb[i]);
    }
    d = sqrtl(d);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            T[3 * i + j] = 0;
            for (k = 0; k < 3; k++) T[3 * i + j] += Ry[3 * i + k] * Rx[3 * k + j];
        }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            R[3 * i + j] = 0;
            for (k = 0; k < 3; k++) R[3 * i + j] += Rz[3 * i + k] * T[3 * k + j];
        }
    xs = px + 0.5L - W / 2.0L;
    ys = py + 0.5L - H / 2.0L;
    if (v->projection == DVR_PROJECTION_ORTHOGRAPHIC) {
        long double m = s * H / d;
        pv[0] = xs / m - v->translate[0];
        pv[1] = ys / m - v->translate[1];
        pv[2] = 10 * d;
        dv[0] = 0; dv[1] = 0; dv[2] = -1;
    } else {
        long double eo = v->eye_distance ? v->eye_distance : 2 * d;
        long double es = eo * s * H / d;
        pv[0] = -v->translate[0];
        pv[1] = -v->translate[1];
        pv[2] = eo - v->translate[2];
        dv[0] = xs / es; dv[1] = ys / es; dv[2] = -1;
    }
    for (i = 0; i < 3; i++) {            /* world = c + R^T v */
        r.o[i] = c[i];
        r.d[i] = 0;
        for (k = 0; k < 3; k++) {
            r.o[i] += R[3 * k + i] * pv[k];
            r.d[i] += R[3 * k + i] * dv[k];
        }
    }
    {
        long double n = sqrtl(r.d[0] * r.d[0] + r.d[1] * r.d[1] + r.d[2] * r.d[2]);
        for (i = 0; i < 3; i++) r.d[i] /= n;
    }
    return r;
}

/* Parameter interval of the ray inside an axis-aligned box (slab method). */
static int box_interval(const ray *r, const double b[6], long double *t0, long double *t1)
{
    long double lo = -1e30L, hi = 1e30L;
    int i;
    for (i = 0; i < 3; i++) {
        if (fabsl(r->d[i]) < 1e-30L) {
            if (r->o[i] < b[i] || r->o[i] > b[i + 3]) return 0;
        } else {
            long double a = (b[i] - r->o[i]) / r->d[i], c = (b[i + 3] - r->o[i]) / r->d[i];
            if (a > c) { long double t = a; a = c; c = t; }
            if (a > lo) lo = a;
            if (c < hi) hi = c;
        }
    }
    *t0 = lo;
    *t1 = hi;
    return hi > lo;
}

static long double box_chord(const ray *r, const double b[6])
{
    long double t0, t1;
    return box_interval(r, b, &t0, &t1) ? t1 - t0 : 0;
}

/* Distance from the ray to the nearest edge of the box's silhouette is hard
   to get in closed form; instead a pixel is "near an edge" when nudging its
   ray by 1e-3 pixel changes whether it hits the box at all. */
static int ray_grazes(const dvr_view *v, const double vbb[6], int W, int H, int px, int py,
                      const double box[6])
{
    /* compare chords at the four diagonal nudges */
    ray r = pixel_ray(v, vbb, W, H, px, py);
    long double base = box_chord(&r, box);
    int hit = base > 0, k;
    (void)hit;
    for (k = 0; k < 3; k++) {
        long double l;
        ray q = r;
        /* perpendicular-ish nudge in world units */
        q.o[k] += 1e-4L * (vbb[3] - vbb[0] + vbb[4] - vbb[1] + vbb[5] - vbb[2]);
        l = box_chord(&q, box);
        if ((l > 0) != (base > 0)) return 1;
        q.o[k] -= 2e-4L * (vbb[3] - vbb[0] + vbb[4] - vbb[1] + vbb[5] - vbb[2]);
        l = box_chord(&q, box);
        if ((l > 0) != (base > 0)) return 1;
    }
    return 0;
}

/* ---- grids built in code ----------------------------------------------- */
typedef struct {
    int ni, nj, nk;
    double *x, *y, *z, *s;
    int *iblank;
    dvr_grid g;
} grid_buf;

static void grid_alloc(grid_buf *b, int ni, int nj, int nk)
{
    size_t n = (size_t)ni * nj * nk;
    b->ni = ni; b->nj = nj; b->nk = nk;
    b->x = (double *)calloc(n, sizeof(double));
    b->y = (double *)calloc(n, sizeof(double));
    b->z = (double *)calloc(n, sizeof(double));
    b->s = (double *)calloc(n, sizeof(double));
    b->iblank = NULL;
    memset(&b->g, 0, sizeof b->g);
    b->g.kind = DVR_GRID_CURVILINEAR;
    b->g.type = DVR_TYPE_FLOAT64;
    b->g.ni = ni; b->g.nj = nj; b->g.nk = nk;
    b->g.x = b->x; b->g.y = b->y; b->g.z = b->z; b->g.scalar = b->s;
}

static void grid_free(grid_buf *b)
{
    free(b->x); free(b->y); free(b->z); free(b->s); free(b->iblank);
}

/* Box [lo, hi]^3 as an n^3 lattice, scalar 1; `warp` moves interior
   vertices by up to warp*spacing (boundary unchanged). */
static void make_cube(grid_buf *b, int n, double lo, double hi, double warp, unsigned seed)
{
    int i, j, k;
    grid_alloc(b, n, n, n);
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t v = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                double h = (hi - lo) / (n - 1);
                double p[3];
                int ijk[3], a;
                ijk[0] = i; ijk[1] = j; ijk[2] = k;
                for (a = 0; a < 3; a++) {
                    p[a] = lo + h * ijk[a];
                    if (warp > 0 && ijk[0] > 0 && ijk[0] < n - 1 && ijk[1] > 0 && ijk[1] < n - 1
                        && ijk[2] > 0 && ijk[2] < n - 1) {
                        seed = seed * 1103515245u + 12345u;
                        p[a] += warp * h * (((seed >> 8) & 0xffff) / 65535.0 - 0.5);
                    }
                }
                b->x[v] = p[0]; b->y[v] = p[1]; b->z[v] = p[2];
                b->s[v] = 1.0;
            }
}

static dvr_scene *scene_of(const dvr_grid *g, size_t count)
{
    dvr_scene *s = NULL;
    dvr_error err;
    dvr_scene_desc d;
    memset(&d, 0, sizeof d);
    d.grids = g;
    d.grid_count = count;
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) fprintf(stderr, "scene: %s\n", err.message);
    return s;
}

static float *render(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t ntf,
                     int W, int H, dvr_render_stats *st)
{
    float *rgba = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_image im;
    dvr_render_desc rd;
    dvr_error err;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;    /* the closed forms below are the paper's rule */
    rd.transparency_epsilon = -1;
    im.width = W; im.height = H; im.rgba = rgba;
    if (dvr_render(s, &rd, &im, st, &err) != DVR_OK) {
        fprintf(stderr, "render: %s\n", err.message);
        free(rgba);
        return NULL;
    }
    return rgba;
}

static const dvr_tf_point tf_const[1] = { { 1.0, 0.2, 0.6, 1.0, 1.3 } };

/* ---- 1. one hexahedral cell against analytic chord lengths -------------- */
static void test_cube_chords(void)
{
    static const double rot[][3] = { { 0, 0, 0 }, { 30, 20, 0 }, { -65, 10, 35 }, { 90, 45, 12 } };
    grid_buf b;
    dvr_scene *s;
    int r, ortho, W = 48, H = 40;
    double box[6] = { -0.5, -0.5, -0.5, 0.5, 0.5, 0.5 };
    make_cube(&b, 2, -0.5, 0.5, 0, 1);
    s = scene_of(&b.g, 1);
    CHECK(s != NULL);
    for (ortho = 0; ortho < 2; ortho++)
        for (r = 0; r < (int)(sizeof rot / sizeof rot[0]); r++) {
            dvr_view v;
            float *img;
            int px, py, bad = 0, checked = 0;
            double worst = 0;
            memset(&v, 0, sizeof v);
            memcpy(v.rotate, rot[r], sizeof v.rotate);
            v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
            v.scale = 1.4;
            v.translate[0] = 0.03;
            img = render(s, &v, tf_const, 1, W, H, NULL);
            CHECK(img != NULL);
            if (!img) continue;
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    ray ry = pixel_ray(&v, box, W, H, px, py);
                    long double L = box_chord(&ry, box);
                    double want = -expm1(-(double)(tf_const[0].tau * L));
                    const float *p = img + 4 * ((size_t)py * W + px);
                    double err;
                    if (ray_grazes(&v, box, W, H, px, py, box)) continue;
                    checked++;
                    err = fabs(p[3] - want) / (want > 1e-2 ? want : 1e-2);
                    if (err > worst) worst = err;
                    if (err > 1e-5) bad++;
                    /* premultiplied colour */
                    if (fabs(p[0] - tf_const[0].r * want) > 1e-6 || fabs(p[2] - tf_const[0].b * want) > 1e-6) bad++;
                }
            CHECK_MSG(bad == 0, "%s rotation (%g,%g,%g): %d of %d pixels off, worst relative %.3g",
                      ortho ? "ortho" : "persp", rot[r][0], rot[r][1], rot[r][2], bad, checked, worst);
            CHECK(checked > W * H / 4);
            free(img);
        }
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* ---- 2. no cracks, no double hits ------------------------------------- */
static void test_no_cracks(void)
{
    static const double rot[][3] = { { 0, 0, 0 }, { 30, 20, 0 }, { -65, 10, 35 }, { 45, 45, 0 } };
    grid_buf one, many, warped;
    dvr_scene *s1, *s2, *s3;
    int r, W = 64, H = 64;
    make_cube(&one, 2, 0, 1, 0, 1);
    make_cube(&many, 17, 0, 1, 0, 1);
    make_cube(&warped, 17, 0, 1, 0.6, 7);
    s1 = scene_of(&one.g, 1);
    s2 = scene_of(&many.g, 1);
    s3 = scene_of(&warped.g, 1);
    CHECK(s1 && s2 && s3);
    for (r = 0; r < (int)(sizeof rot / sizeof rot[0]) + 1; r++) {
        dvr_view v;
        float *a, *b, *c;
        dvr_render_stats st;
        size_t i, n = (size_t)W * H * 4;
        double worst = 0, worst3 = 0;
        memset(&v, 0, sizeof v);
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        if (r < (int)(sizeof rot / sizeof rot[0])) {
            memcpy(v.rotate, rot[r], sizeof v.rotate);
        } else {
            /* the lattice lines of the 16^3 grid exactly on pixel centres:
               16 pixels per unit, shifted half a pixel */
            v.scale = 16.0 * sqrt(3.0) / H;
            v.translate[0] = v.translate[1] = 0.5 / 16;
        }
        a = render(s1, &v, tf_const, 1, W, H, NULL);
        b = render(s2, &v, tf_const, 1, W, H, &st);
        c = render(s3, &v, tf_const, 1, W, H, NULL);
        CHECK(a && b && c);
        if (!a || !b || !c) continue;
        for (i = 0; i < n; i++) {
            if (fabs(a[i] - b[i]) > worst) worst = fabs(a[i] - b[i]);
            if (fabs(a[i] - c[i]) > worst3) worst3 = fabs(a[i] - c[i]);
        }
        CHECK_MSG(worst <= 1e-5, "view %d: 1 cell vs 16^3 differ by %.3g", r, worst);
        CHECK_MSG(worst3 <= 1e-5, "view %d: 1 cell vs warped 16^3 differ by %.3g", r, worst3);
        if (r == (int)(sizeof rot / sizeof rot[0])) {
            /* looking along z, every covered pixel crosses exactly the 17
               k-faces; the square [0,1]^2 covers 16 x 16 pixel centres
               with the half-open fill rule */
            CHECK_MSG(st.fragments == 16u * 16u * 17u, "fragments %llu, expected %u",
                      (unsigned long long)st.fragments, 16u * 16u * 17u);
        }
        free(a); free(b); free(c);
    }
    dvr_scene_destroy(s1); dvr_scene_destroy(s2); dvr_scene_destroy(s3);
    grid_free(&one); grid_free(&many); grid_free(&warped);
}

/* A thin slab whose interior vertices are warped in x and y, seen along z:
   every pixel centre in the square is covered by exactly one top and one
   bottom triangle, including centres on edges and vertices (the lattice
   and the warped vertices sit on pixel centres). */
static void test_fill_rule_slab(void)
{
    int n = 9, i, j, k, W = 48, H = 48;
    grid_buf b;
    dvr_scene *s;
    dvr_view v;
    dvr_render_stats st;
    float *img;
    unsigned seed = 3;
    grid_alloc(&b, n, n, 2);
    for (k = 0; k < 2; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t idx = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                int di = 0, dj = 0;
                if (i > 0 && i < n - 1 && j > 0 && j < n - 1) {   /* same for both layers */
                    unsigned h = seed * 2654435761u ^ (unsigned)(i * 73856093) ^ (unsigned)(j * 19349663);
                    h *= 2246822519u;
                    di = (int)((h >> 10) % 3) - 1;
                    dj = (int)((h >> 20) % 3) - 1;
                }
                /* 4 pixels per lattice step, moved by whole pixels (at
                   most 1, so no cell folds over) */
                b.x[idx] = (4.0 * i + di) / 32.0;
                b.y[idx] = (4.0 * j + dj) / 32.0;
                b.z[idx] = k ? 1e-3 : 0;
                b.s[idx] = 1;
            }
    s = scene_of(&b.g, 1);
    CHECK(s != NULL);
    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    /* Vbb diagonal d = sqrt(1 + 1 + 1e-6); 32 pixels per unit */
    v.scale = 32.0 * sqrt(2.0 + 1e-6) / H;
    v.translate[0] = v.translate[1] = 0.5 / 32;
    img = render(s, &v, tf_const, 1, W, H, &st);
    CHECK(img != NULL);
    if (img) {
        int px, py, bad = 0;
        double want = -expm1(-tf_const[0].tau * 1e-3);
        for (py = 0; py < H; py++)
            for (px = 0; px < W; px++) {
                /* world x of the pixel centre */
                int inside = px >= 8 && px < 40 && py >= 8 && py < 40;
                double a = img[4 * (py * W + px) + 3];
                if (fabs(a - (inside ? want : 0)) > 1e-6 * want) bad++;
            }
        CHECK_MSG(bad == 0, "%d pixels of the slab wrong", bad);
        CHECK_MSG(st.fragments == 2u * 32u * 32u, "fragments %llu, expected %u",
                  (unsigned long long)st.fragments, 2u * 32u * 32u);
        free(img);
    }
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* ---- 3. non-convex: an O-grid annulus and an IBLANK hole --------------- */
/* Length of the ray inside the prism {polygon ring} x [0, h]: the xy path is
   clipped against the ring by sorting its crossings with the polygon edges
   and testing each piece's midpoint. With ix == NULL, inside the outer
   polygon's prism (no inner polygon). */
static int point_in_poly(const double *px, const double *py, int n, long double x, long double y)
{
    int i, j, in = 0;
    for (i = 0, j = n - 1; i < n; j = i++)
        if (((py[i] > y) != (py[j] > y)) && (x < (px[j] - px[i]) * (y - py[i]) / (py[j] - py[i]) + px[i]))
            in = !in;
    return in;
}

static long double ring_chord(const ray *r, const double *ox, const double *oy, const double *ix,
                              const double *iy, int n, double h)
{
    long double t0 = -1e30L, t1 = 1e30L, ts[256], L = 0;
    int nt = 0, i, j, pass;
    /* z slab */
    if (fabsl(r->d[2]) > 1e-30L) {
        long double a = (0 - r->o[2]) / r->d[2], b = (h - r->o[2]) / r->d[2];
        if (a > b) { long double t = a; a = b; b = t; }
        t0 = a; t1 = b;
    } else if (r->o[2] < 0 || r->o[2] > h) return 0;
    ts[nt++] = t0;
    ts[nt++] = t1;
    for (pass = 0; pass < (ix ? 2 : 1); pass++) {
        const double *px = pass ? ix : ox, *py = pass ? iy : oy;
        for (i = 0; i < n; i++) {
            int k = (i + 1) % n;
            long double ex = px[k] - px[i], ey = py[k] - py[i];
            long double den = r->d[0] * ey - r->d[1] * ex;
            long double t, u;
            if (fabsl(den) < 1e-30L) continue;
            t = ((px[i] - r->o[0]) * ey - (py[i] - r->o[1]) * ex) / den;
            u = ((px[i] - r->o[0]) * r->d[1] - (py[i] - r->o[1]) * r->d[0]) / den;
            if (u >= 0 && u <= 1 && t > t0 && t < t1 && nt < 256) ts[nt++] = t;
        }
    }
    for (i = 1; i < nt; i++)
        for (j = i; j > 0 && ts[j] < ts[j - 1]; j--) {
            long double t = ts[j]; ts[j] = ts[j - 1]; ts[j - 1] = t;
        }
    for (i = 0; i + 1 < nt; i++) {
        long double a = ts[i] < t0 ? t0 : ts[i], b = ts[i + 1] > t1 ? t1 : ts[i + 1], m;
        if (b <= a) continue;
        m = 0.5L * (a + b);
        if (point_in_poly(ox, oy, n, r->o[0] + m * r->d[0], r->o[1] + m * r->d[1])
            && !(ix && point_in_poly(ix, iy, n, r->o[0] + m * r->d[0], r->o[1] + m * r->d[1])))
            L += b - a;
    }
    return L;
}

static void test_annulus(void)
{
    enum { NJ = 33, NI = 5, NK = 3 };      /* radial, around (with a seam), axial */
    double ox[NJ - 1], oy[NJ - 1], ix[NJ - 1], iy[NJ - 1], h = 0.8;
    static const double rot[][3] = { { 0, 0, 0 }, { 90, 0, 0 }, { 70, 20, 10 }, { 20, 30, 0 } };
    grid_buf b;
    dvr_scene *s;
    int i, j, k, r, ortho;
    grid_alloc(&b, NI, NJ, NK);
    for (k = 0; k < NK; k++)
        for (j = 0; j < NJ; j++)
            for (i = 0; i < NI; i++) {
                size_t v = (size_t)i + NI * ((size_t)j + NJ * (size_t)k);
                double rad = 0.5 + 1.0 * i / (NI - 1), th = 2 * 3.14159265358979323846 * (j % (NJ - 1)) / (NJ - 1);
                b.x[v] = rad * cos(th);
                b.y[v] = rad * sin(th);
                b.z[v] = h * k / (NK - 1);
                b.s[v] = 1;
            }
    for (j = 0; j < NJ - 1; j++) {
        double th = 2 * 3.14159265358979323846 * j / (NJ - 1);
        ox[j] = 1.5 * cos(th); oy[j] = 1.5 * sin(th);
        ix[j] = 0.5 * cos(th); iy[j] = 0.5 * sin(th);
    }
    s = scene_of(&b.g, 1);
    CHECK(s != NULL);
    for (ortho = 0; ortho < 2; ortho++)
        for (r = 0; r < (int)(sizeof rot / sizeof rot[0]); r++) {
            dvr_view v;
            dvr_scene_info in;
            float *img;
            int px, py, bad = 0, checked = 0, ring = 0, hole = 0, W = 56, H = 56;
            double worst = 0;
            memset(&v, 0, sizeof v);
            memcpy(v.rotate, rot[r], sizeof v.rotate);
            v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
            v.scale = 1.7;
            dvr_scene_get_info(s, &in);
            img = render(s, &v, tf_const, 1, W, H, NULL);
            CHECK(img != NULL);
            if (!img) continue;
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    ray ry = pixel_ray(&v, in.bounds, W, H, px, py);
                    long double L = ring_chord(&ry, ox, oy, ix, iy, NJ - 1, h), Ln;
                    double want = -expm1(-(double)(tf_const[0].tau * L)), err;
                    int q, graze = 0;
                    /* skip centres within ~1e-3 pixel of a silhouette (the
                       chord jumps there) */
                    for (q = 0; q < 4 && !graze; q++) {
                        ray rn = ry;
                        rn.o[q & 1] += (q & 2 ? -1 : 1) * 1e-4L;
                        Ln = ring_chord(&rn, ox, oy, ix, iy, NJ - 1, h);
                        if (fabsl(Ln - L) > 1e-3L) graze = 1;
                    }
                    if (graze) continue;
                    checked++;
                    if (L > 0.01L) ring++;                      /* a chord through the ring */
                    if (ring_chord(&ry, ix, iy, NULL, NULL, NJ - 1, h) > 0.01L) hole++;   /* through the hole */
                    err = fabs(img[4 * (py * W + px) + 3] - want) / (want > 1e-2 ? want : 1e-2);
                    if (err > worst) worst = err;
                    if (err > 1e-5) bad++;
                }
            CHECK_MSG(bad == 0, "annulus %s rot (%g,%g,%g): %d of %d pixels off, worst %.3g",
                      ortho ? "ortho" : "persp", rot[r][0], rot[r][1], rot[r][2], bad, checked, worst);
            /* ... and that says something: most pixels were checked, and
               among them are sight lines through the ring and sight lines
               through the hole (clear, or ring - hole - ring) */
            CHECK_MSG(checked >= W * H / 2 && ring >= W * H / 8 && hole >= W * H / 32,
                      "annulus %s rot (%g,%g,%g): %d pixels checked, %d through the ring, %d through the hole "
                      "(expected >= %d, %d, %d; measured >= 3044, 1008, 332)", ortho ? "ortho" : "persp", rot[r][0],
                      rot[r][1], rot[r][2], checked, ring, hole, W * H / 2, W * H / 8, W * H / 32);
            free(img);
        }
    dvr_scene_destroy(s);
    grid_free(&b);
}

static void test_iblank_hole(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_scene_info in;
    int n = 9, r, ortho;
    double cube[6] = { 0, 0, 0, 1, 1, 1 }, hole[6] = { 3 / 8.0, 3 / 8.0, 3 / 8.0, 5 / 8.0, 5 / 8.0, 5 / 8.0 };
    static const double rot[][3] = { { 0, 0, 0 }, { 30, 20, 0 }, { -50, 35, 15 } };
    make_cube(&b, n, 0, 1, 0, 1);
    b.iblank = (int *)malloc(sizeof(int) * n * n * n);
    for (r = 0; r < n * n * n; r++) b.iblank[r] = 1;
    b.iblank[4 + n * (4 + n * 4)] = 0;     /* the 8 cells around the centre vertex */
    b.g.iblank = b.iblank;
    s = scene_of(&b.g, 1);
    CHECK(s != NULL);
    dvr_scene_get_info(s, &in);
    CHECK(in.hole_cell_count == 8);
    for (ortho = 0; ortho < 2; ortho++)
        for (r = 0; r < 3; r++) {
            dvr_view v;
            float *img;
            int px, py, bad = 0, W = 48, H = 48, hits = 0;
            memset(&v, 0, sizeof v);
            memcpy(v.rotate, rot[r], sizeof v.rotate);
            v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
            v.scale = 1.3;
            img = render(s, &v, tf_const, 1, W, H, NULL);
            CHECK(img != NULL);
            if (!img) continue;
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    ray ry = pixel_ray(&v, cube, W, H, px, py);
                    long double L = box_chord(&ry, cube) - box_chord(&ry, hole);
                    double want = -expm1(-(double)(tf_const[0].tau * L));
                    double a = img[4 * (py * W + px) + 3];
                    if (ray_grazes(&v, cube, W, H, px, py, cube) || ray_grazes(&v, cube, W, H, px, py, hole))
                        continue;
                    if (box_chord(&ry, hole) > 0) hits++;
                    if (fabs(a - want) > 1e-5 * (want > 1e-2 ? want : 1e-2)) bad++;
                }
            CHECK_MSG(bad == 0, "iblank %s rot %d: %d pixels off", ortho ? "ortho" : "persp", r, bad);
            CHECK(hits > 20);
            free(img);
        }
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* ---- 4. the segment rule on a linear field through a slab ------------- */
static void test_linear_slab(void)
{
    /* s = z on [0,1]^3 with n layers; seen along z (orthographic), every
       pixel's sight line is cut into n segments of length 1/n whose mean
       values are (m + 0.5)/n; the TF's colour and tau are linear in s. */
    static const dvr_tf_point tf[2] = { { 0.0, 1.0, 0.0, 0.0, 0.2 }, { 1.0, 0.0, 0.5, 1.0, 3.0 } };
    int layers[3] = { 1, 4, 7 }, t;
    for (t = 0; t < 3; t++) {
        int n = layers[t] + 1, i, j, k, m, W = 20, H = 20;
        grid_buf b;
        dvr_scene *s;
        dvr_view v;
        float *img;
        double T = 1, C[3] = { 0, 0, 0 };
        grid_alloc(&b, 3, 3, n);
        for (k = 0; k < n; k++)
            for (j = 0; j < 3; j++)
                for (i = 0; i < 3; i++) {
                    size_t idx = (size_t)i + 3 * ((size_t)j + 3 * (size_t)k);
                    b.x[idx] = i / 2.0;
                    b.y[idx] = j / 2.0;
                    b.z[idx] = (double)k / (n - 1);
                    b.s[idx] = b.z[idx];
                }
        for (m = 0; m < n - 1; m++) {      /* front (z = 1) to back */
            double val = 1 - (m + 0.5) / (n - 1), tau = 0.2 + 2.8 * val, alpha = -expm1(-tau / (n - 1));
            C[0] += T * (1 - val) * alpha;
            C[1] += T * 0.5 * val * alpha;
            C[2] += T * val * alpha;
            T *= 1 - alpha;
        }
        s = scene_of(&b.g, 1);
        memset(&v, 0, sizeof v);
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        img = render(s, &v, tf, 2, W, H, NULL);
        CHECK(img != NULL);
        if (img) {
            const float *p = img + 4 * (10 * W + 10);
            CHECK_NEAR(p[0], C[0], 2e-6);
            CHECK_NEAR(p[1], C[1], 2e-6);
            CHECK_NEAR(p[2], C[2], 2e-6);
            CHECK_NEAR(p[3], 1 - T, 2e-6);
            free(img);
        }
        dvr_scene_destroy(s);
        grid_free(&b);
    }
}

/* The exact rule integrates the segment itself, so cutting a sight line
   into more segments must not change it: a linear field through a slab of
   1, 4 and 7 layers, a transfer function with a narrow peak, gives the
   same pixel (to 1e-9) with the exact rule, and different ones with the
   average rule (which misses the peak on the 1-layer slab). */
static void test_exact_rule_layers(void)
{
    static const dvr_tf_point tf[5] = { { 0.0, 0.1, 0.1, 0.9, 0.2 }, { 0.45, 0.1, 0.1, 0.9, 0.2 },
                                        { 0.5, 1.0, 0.8, 0.1, 30.0 }, { 0.55, 0.1, 0.1, 0.9, 0.2 },
                                        { 1.0, 0.1, 0.1, 0.9, 0.2 } };
    int layers[3] = { 1, 4, 7 }, t, rule;
    float px[2][3][4];
    for (rule = 0; rule < 2; rule++)
        for (t = 0; t < 3; t++) {
            int n = layers[t] + 1, i, j, k;
            grid_buf b;
            dvr_scene *s;
            dvr_render_desc rd;
            dvr_image im;
            dvr_error err;
            float img[20 * 20 * 4];
            grid_alloc(&b, 3, 3, n);
            for (k = 0; k < n; k++)
                for (j = 0; j < 3; j++)
                    for (i = 0; i < 3; i++) {
                        size_t idx = (size_t)i + 3 * ((size_t)j + 3 * (size_t)k);
                        b.x[idx] = i / 2.0; b.y[idx] = j / 2.0;
                        b.z[idx] = (double)k / (n - 1);
                        b.s[idx] = 0.1 + 0.8 * b.z[idx];     /* layer values never hit 0.5 for 1 layer */
                    }
            s = scene_of(&b.g, 1);
            memset(&rd, 0, sizeof rd);
            rd.view.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            rd.tf.points = tf; rd.tf.point_count = 5;
            rd.segment_rule = rule ? DVR_SEGMENT_RULE_EXACT : DVR_SEGMENT_RULE_AVERAGE;
            rd.transparency_epsilon = -1;
            im.width = im.height = 20; im.rgba = img;
            CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
            memcpy(px[rule][t], img + 4 * (10 * 20 + 10), sizeof px[rule][t]);
            dvr_scene_destroy(s);
            grid_free(&b);
        }
    for (t = 1; t < 3; t++) {
        int c;
        for (c = 0; c < 4; c++) CHECK_NEAR(px[1][t][c], px[1][0][c], 1e-6);
    }
    /* with 4 layers the layer means are 0.2, 0.4, 0.6, 0.8: the average
       rule misses the peak at 0.5 altogether, the exact rule does not */
    CHECK_MSG(px[1][1][3] - px[0][1][3] > 0.3, "exact %.3f vs average %.3f", px[1][1][3], px[0][1][3]);
}

/* ---- 5. rectilinear and curvilinear descriptions agree ---------------- */
static void test_rectilinear(void)
{
    double ax[5] = { 0, 0.1, 0.35, 0.7, 1.0 }, ay[4] = { -1, -0.2, 0.3, 1.1 }, az[3] = { 2, 2.5, 4 };
    double sc[60], cx[60], cy[60], cz[60];
    dvr_grid gr, gc;
    dvr_scene *sr, *scv;
    dvr_view v;
    static const dvr_tf_point tf[3] = { { 0, 0, 0, 1, 0.1 }, { 1, 0, 1, 0, 1.0 }, { 2.5, 1, 0, 0, 2.0 } };
    int i, j, k;
    for (k = 0; k < 3; k++)
        for (j = 0; j < 4; j++)
            for (i = 0; i < 5; i++) {
                int idx = i + 5 * (j + 4 * k);
                cx[idx] = ax[i]; cy[idx] = ay[j]; cz[idx] = az[k];
                sc[idx] = sin(3 * ax[i]) + ay[j] * ay[j] + 0.3 * az[k];
            }
    memset(&gr, 0, sizeof gr);
    gr.kind = DVR_GRID_RECTILINEAR; gr.type = DVR_TYPE_FLOAT64;
    gr.ni = 5; gr.nj = 4; gr.nk = 3; gr.x = ax; gr.y = ay; gr.z = az; gr.scalar = sc;
    gc = gr;
    gc.kind = DVR_GRID_CURVILINEAR; gc.x = cx; gc.y = cy; gc.z = cz;
    sr = scene_of(&gr, 1);
    scv = scene_of(&gc, 1);
    CHECK(sr && scv);
    memset(&v, 0, sizeof v);
    v.rotate[0] = 25; v.rotate[1] = -40;
    {
        float *a = render(sr, &v, tf, 3, 40, 30, NULL), *b = render(scv, &v, tf, 3, 40, 30, NULL);
        size_t n;
        int same = 1, lit = 0;
        CHECK(a && b);
        for (n = 0; a && b && n < 40 * 30 * 4; n++) {
            if (a[n] != b[n]) same = 0;
            if (n % 4 == 3 && a[n] > 0.01) lit++;
        }
        CHECK(same);
        CHECK(lit > 100);
        free(a); free(b);
    }
    dvr_scene_destroy(sr);
    dvr_scene_destroy(scv);
}

/* ---- the default transfer function ------------------------------------- */
/* tau (k = 4) or a colour (k = 1..3) of a transfer function at v: linear between points. */
static double tf_eval(const dvr_tf_point *p, int n, double v, int k)
{
    int i = 0;
    while (i + 1 < n && p[i + 1].value < v) i++;
    const double *a = &p[i].value, *b = &p[i + 1 < n ? i + 1 : i].value;
    double t = v <= a[0] || !(b[0] > a[0]) ? 0 : v >= b[0] ? 1 : (v - a[0]) / (b[0] - a[0]);
    return a[k] + t * (b[k] - a[k]);
}

/* A cube [0, 2h*20]^3 on a uniform rectilinear lattice (every vertex the same volume): a free
   stream of 1 with a bump up to 3 and a layer down to 0. */
static double tf_field(double x, double y, double z, double L)
{
    double r = sqrt((x - L / 2) * (x - L / 2) + (y - L / 2) * (y - L / 2) + (z - L / 2) * (z - L / 2));
    if (r < 0.25 * L) return 1 + 2 * (0.25 * L - r) / (0.25 * L);
    if (x < 0.2 * L) return 1 - (0.2 * L - x) / (0.2 * L);
    return 1;
}

static void test_tf_default(void)
{
    enum { N = 21, P = DVR_TF_DEFAULT_POINT_COUNT };
    double ax[N], ax2[N], *sc = (double *)malloc(N * N * N * sizeof(double));
    dvr_tf_point tf[P], tf2[P];
    for (int i = 0; i < N; i++) ax[i] = 0.1 * i, ax2[i] = 0.2 * i;
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) sc[i + N * (j + N * k)] = tf_field(ax[i], ax[j], ax[k], 2.0);
    dvr_grid g;
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_RECTILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = g.nj = g.nk = N; g.x = g.y = g.z = ax; g.scalar = sc;
    dvr_scene *s = scene_of(&g, 1);
    CHECK(s != NULL);
    if (!s) { free(sc); return; }
    dvr_tf_default(s, tf);
    /* The rule, computed here from its statement: equal weights, 256 bins over [0, 3]. */
    double lo = 0, hi = 3, bw = (hi - lo) / 256, hist[256] = { 0 }, total = 0;
    for (int v = 0; v < N * N * N; v++) {
        int b = (int)((sc[v] - lo) / bw);
        hist[b > 255 ? 255 : b] += 1, total += 1;
    }
    int m = 0, b0, b1;
    for (int b = 1; b < 256; b++) if (hist[b] > hist[m]) m = b;
    for (b0 = m; b0 > 0 && 2 * hist[b0 - 1] >= hist[m]; b0--) {}
    for (b1 = m; b1 < 255 && 2 * hist[b1 + 1] >= hist[m]; b1++) {}
    double c0 = lo + b0 * bw, c1 = lo + (b1 + 1) * bw, mean = 0;
    CHECK_MSG(m == (int)(1.0 / bw), "the dominant bin is %d; expected the free stream's, %d", m, (int)(1.0 / bw));
    for (int b = 0; b < 256; b++) {
        double v = lo + (b + 0.5) * bw;
        mean += hist[b] * (v < c0 ? sqrt((c0 - v) / (c0 - lo)) : v > c1 ? sqrt((v - c1) / (hi - c1)) : 0);
    }
    mean /= total;
    double top = 1.75 / (mean * 0.5 * sqrt(3.0 * 2 * 2));
    int ordered = 1, finite = 1;
    for (int i = 0; i < P; i++) {
        ordered &= i == 0 || tf[i].value >= tf[i - 1].value;
        finite &= isfinite(tf[i].tau) && tf[i].tau >= 0 && tf[i].r >= 0 && tf[i].r <= 1;
    }
    CHECK(ordered && finite);
    CHECK_MSG(tf[0].value == lo && tf[P - 1].value == hi, "the points span [%g, %g]; expected [0, 3]",
              tf[0].value, tf[P - 1].value);
    CHECK_MSG(tf_eval(tf, P, 1.0, 4) == 0, "tau at the free stream is %g; expected 0", tf_eval(tf, P, 1.0, 4));
    CHECK_MSG(fabs(tf[0].tau - top) <= 1e-12 * top && fabs(tf[P - 1].tau - top) <= 1e-12 * top,
              "tau at the ends is %.17g and %.17g; expected %.17g", tf[0].tau, tf[P - 1].tau, top);
    CHECK_MSG(fabs(tf_eval(tf, P, 2.0, 4) - top * sqrt((2.0 - c1) / (hi - c1))) <= 0.02 * top,
              "tau at 2 is %g; expected about %g", tf_eval(tf, P, 2.0, 4), top * sqrt((2.0 - c1) / (hi - c1)));
    for (double v = lo; v < c0; v += 0.01) CHECK(tf_eval(tf, P, v, 4) >= tf_eval(tf, P, v + 0.01, 4) - 1e-12);
    /* viridis by value: its first colour at the bottom, its last at the top */
    CHECK(fabs(tf[0].r - 0.2670) < 1e-9 && fabs(tf[0].b - 0.3294) < 1e-9);
    CHECK(fabs(tf[P - 1].r - 0.9932) < 1e-9 && fabs(tf[P - 1].g - 0.9062) < 1e-9);
    /* The opacity follows the scene's size: twice as large, half the tau, the same values. */
    g.x = g.y = g.z = ax2;
    dvr_scene *s2 = scene_of(&g, 1);
    CHECK(s2 != NULL);
    if (s2) {
        dvr_tf_default(s2, tf2);
        int half = 1;
        for (int i = 0; i < P; i++) half &= tf2[i].value == tf[i].value && fabs(2 * tf2[i].tau - tf[i].tau) <= 1e-12 * top;
        CHECK_MSG(half, "a scene twice as large has tau %g at the top; expected %g", tf2[P - 1].tau, tf[P - 1].tau / 2);
        dvr_scene_destroy(s2);
    }
    /* Weighted by volume: a thin layer of many vertices (value 0, x < 0.01) beside a large space of
       few (value 1). By count the layer would dominate; by volume the space does, and stays clear. */
    {
        double bx[16], *s3 = (double *)malloc(16 * 4 * 4 * sizeof(double)), by[4] = { 0, 1, 2, 3 };
        for (int i = 0; i < 16; i++) bx[i] = i < 11 ? 0.001 * i : 0.01 + (i - 10) * 0.2;
        for (int v = 0; v < 16 * 16; v++) s3[v] = bx[v % 16] <= 0.01 ? 0.0 : bx[v % 16] < 0.3 ? 0.5 : 1.0;
        dvr_grid g3;
        memset(&g3, 0, sizeof g3);
        g3.kind = DVR_GRID_RECTILINEAR; g3.type = DVR_TYPE_FLOAT64;
        g3.ni = 16; g3.nj = g3.nk = 4; g3.x = bx; g3.y = g3.z = by; g3.scalar = s3;
        dvr_scene *s3s = scene_of(&g3, 1);
        CHECK(s3s != NULL);
        if (s3s) {
            dvr_tf_default(s3s, tf2);
            CHECK_MSG(tf_eval(tf2, P, 1.0, 4) == 0 && tf_eval(tf2, P, 0.0, 4) > 0,
                      "tau is %g at the space's value and %g at the layer's; expected 0 and > 0",
                      tf_eval(tf2, P, 1.0, 4), tf_eval(tf2, P, 0.0, 4));
            dvr_scene_destroy(s3s);
        }
        /* the same lattice as hexahedra of an unstructured grid: each cell's volume shared by its points */
        double *px = (double *)malloc(3 * 256 * sizeof(double)), *py = px + 256, *pz = px + 512;
        int *cells = (int *)malloc(15 * 3 * 3 * 8 * sizeof(int)), nc = 0;
        unsigned char types[15 * 3 * 3];
        for (int v = 0; v < 256; v++) px[v] = bx[v % 16], py[v] = by[v / 16 % 4], pz[v] = by[v / 64];
        for (int k = 0; k < 3; k++)
            for (int j = 0; j < 3; j++)
                for (int i = 0; i < 15; i++, nc++) {
                    int b = i + 16 * (j + 4 * k), q[8] = { b, b + 1, b + 17, b + 16, b + 64, b + 65, b + 81, b + 80 };
                    memcpy(cells + 8 * nc, q, sizeof q);
                    types[nc] = DVR_CELL_HEXAHEDRON;
                }
        dvr_grid gu;
        memset(&gu, 0, sizeof gu);
        gu.kind = DVR_GRID_UNSTRUCTURED; gu.type = DVR_TYPE_FLOAT64; gu.index_type = DVR_INDEX_INT32;
        gu.point_count = 256; gu.x = px; gu.y = py; gu.z = pz; gu.scalar = s3;
        gu.cell_count = (size_t)nc; gu.cells = cells; gu.cell_types = types;
        dvr_scene *su = scene_of(&gu, 1);
        CHECK(su != NULL);
        if (su) {
            dvr_tf_default(su, tf2);
            CHECK_MSG(tf_eval(tf2, P, 1.0, 4) == 0 && tf_eval(tf2, P, 0.0, 4) > 0,
                      "hexahedra: tau is %g at the space's value and %g at the layer's; expected 0 and > 0",
                      tf_eval(tf2, P, 1.0, 4), tf_eval(tf2, P, 0.0, 4));
            dvr_scene_destroy(su);
        }
        free(px);
        free(cells);
        free(s3);
    }
    /* No scene: a finite ramp over [0, 1]. */
    dvr_tf_default(NULL, tf2);
    ordered = 1;
    for (int i = 0; i < P; i++) ordered &= (i == 0 || tf2[i].value >= tf2[i - 1].value) && isfinite(tf2[i].tau);
    CHECK(ordered && tf2[0].value == 0 && tf2[P - 1].value == 1 && tf2[P - 1].tau > tf2[0].tau);
    dvr_scene_destroy(s);
    free(sc);
}

/* ---- 6. restrict box, early termination ------------------------------- */
static void test_restrict_box(void)
{
    grid_buf b;
    dvr_scene *s;
    double cube[6] = { 0, 0, 0, 1, 1, 1 }, rb[6] = { 0.2, -1, 0.1, 0.7, 0.6, 2 };
    double vbb[6] = { 0.2, 0, 0.1, 0.7, 0.6, 1 };
    static const double rot[][3] = { { 0, 0, 0 }, { 30, 20, 0 }, { -50, 35, 15 } };
    int r, ortho;
    make_cube(&b, 5, 0, 1, 0.3, 11);
    s = scene_of(&b.g, 1);
    for (ortho = 0; ortho < 2; ortho++)
        for (r = 0; r < 3; r++) {
            dvr_view v;
            float *img;
            int px, py, bad = 0, W = 40, H = 40, lit = 0;
            memset(&v, 0, sizeof v);
            memcpy(v.rotate, rot[r], sizeof v.rotate);
            v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
            v.has_restrict_box = 1;
            memcpy(v.restrict_box, rb, sizeof rb);
            img = render(s, &v, tf_const, 1, W, H, NULL);
            CHECK(img != NULL);
            if (!img) continue;
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    ray ry = pixel_ray(&v, vbb, W, H, px, py);
                    long double L = box_chord(&ry, vbb);
                    double want = -expm1(-(double)(tf_const[0].tau * L));
                    double a = img[4 * (py * W + px) + 3];
                    if (ray_grazes(&v, vbb, W, H, px, py, vbb)) continue;
                    if (want > 0) lit++;
                    if (fabs(a - want) > 1e-5 * (want > 1e-2 ? want : 1e-2)) {
                        if (bad++ < 5 && getenv("DVR_TEST_VERBOSE"))
                            fprintf(stderr, "  pixel %d %d: alpha %.7f want %.7f (L %.6Lf)\n", px, py, a, want, L);
                    }
                }
            CHECK_MSG(bad == 0, "restrict box %s rot %d: %d pixels off", ortho ? "ortho" : "persp", r, bad);
            CHECK(lit > 100);
            free(img);
        }
    (void)cube;
    dvr_scene_destroy(s);
    grid_free(&b);
}

static void test_early_termination(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_view v;
    static const dvr_tf_point tf[2] = { { 0, 1, 1, 1, 2.0 }, { 1, 1, 0.2, 0.1, 9.0 } };
    dvr_render_desc rd;
    dvr_image im;
    dvr_render_stats st;
    dvr_error err;
    float *a, *c;
    size_t i, n = 64 * 64 * 4;
    double worst = 0;
    int k;
    make_cube(&b, 12, 0, 1, 0.4, 5);
    for (k = 0; k < 12 * 12 * 12; k++) b.s[k] = b.x[k] * b.y[k] + b.z[k] * 0.5;
    s = scene_of(&b.g, 1);
    memset(&v, 0, sizeof v);
    v.rotate[0] = 20; v.rotate[1] = 30;
    a = render(s, &v, tf, 2, 64, 64, NULL);      /* never stops */
    c = (float *)calloc(n, sizeof(float));
    memset(&rd, 0, sizeof rd);
    rd.view = v;
    rd.tf.points = tf;
    rd.tf.point_count = 2;
    rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;             /* as render() */
    im.width = 64; im.height = 64; im.rgba = c;
    CHECK(dvr_render(s, &rd, &im, &st, &err) == DVR_OK);   /* default epsilon */
    CHECK(st.pixels_terminated > 100);
    for (i = 0; a && i < n; i++)
        if (fabs(a[i] - c[i]) > worst) worst = fabs(a[i] - c[i]);
    CHECK_MSG(worst <= 1.0 / 1024, "early termination changed a channel by %.3g", worst);
    CHECK(worst > 0);
    free(a); free(c);
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* ---- 7. the view: eqs. (2)-(4) against long double -------------------- */
/* The view from its public definition alone (the dvr_view comment, the
   README, paper §6), in long double: Vbb = the scene's bounds clipped to
   the restrict box, c its centre, d its diagonal; R = Rz Ry Rx from the
   degrees; e_o = eye_distance or 2 d; e_s = e_o s H / d (eq. 1). */
typedef struct {
    long double c[3], d, R[9], eo, es, t[3];
    int W, H;
} view_ld;

static void view_of(const dvr_view *v, const double bounds[6], int W, int H, view_ld *o)
{
    long double rx = v->rotate[0] * 3.14159265358979323846L / 180, ry = v->rotate[1] * 3.14159265358979323846L / 180,
                rz = v->rotate[2] * 3.14159265358979323846L / 180;
    long double Rx[9] = { 1, 0, 0, 0, cosl(rx), -sinl(rx), 0, sinl(rx), cosl(rx) };
    long double Ry[9] = { cosl(ry), 0, sinl(ry), 0, 1, 0, -sinl(ry), 0, cosl(ry) };
    long double Rz[9] = { cosl(rz), -sinl(rz), 0, sinl(rz), cosl(rz), 0, 0, 0, 1 };
    long double T[9], vbb[6], s = v->scale ? v->scale : 1;
    int i, j, k;
    for (i = 0; i < 6; i++) vbb[i] = bounds[i];
    if (v->has_restrict_box)
        for (i = 0; i < 3; i++) {
            if (v->restrict_box[i] > vbb[i]) vbb[i] = v->restrict_box[i];
            if (v->restrict_box[i + 3] < vbb[i + 3]) vbb[i + 3] = v->restrict_box[i + 3];
        }
    o->d = 0;
    for (i = 0; i < 3; i++) {
        o->c[i] = 0.5L * (vbb[i] + vbb[i + 3]);
        o->d += (vbb[i + 3] - vbb[i]) * (vbb[i + 3] - vbb[i]);
        o->t[i] = v->translate[i];
    }
    o->d = sqrtl(o->d);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            T[3 * i + j] = 0;
            for (k = 0; k < 3; k++) T[3 * i + j] += Ry[3 * i + k] * Rx[3 * k + j];
        }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            o->R[3 * i + j] = 0;
            for (k = 0; k < 3; k++) o->R[3 * i + j] += Rz[3 * i + k] * T[3 * k + j];
        }
    o->eo = v->eye_distance > 0 ? v->eye_distance : 2 * o->d;
    o->es = o->eo * s * H / o->d;                                  /* eq. (1) */
    o->W = W;
    o->H = H;
}

/* Eq. (2), perspective: x_s = W/2 + e_s (x_v + x_t) / (e_o - z_t - z_v),
   y likewise, z_s = e_s z_v e_o / ((e_o - z_t) (e_o - z_t - z_v)). */
static void project_ld(const view_ld *o, const double p[3], long double out[3])
{
    long double a[3], v[3], w;
    int i, k;
    for (i = 0; i < 3; i++) a[i] = (long double)p[i] - o->c[i];
    for (i = 0; i < 3; i++) {
        v[i] = 0;
        for (k = 0; k < 3; k++) v[i] += o->R[3 * i + k] * a[k];
    }
    w = o->eo - o->t[2] - v[2];
    out[0] = o->W / 2.0L + o->es * (v[0] + o->t[0]) / w;
    out[1] = o->H / 2.0L + o->es * (v[1] + o->t[1]) / w;
    out[2] = o->es * v[2] * o->eo / ((o->eo - o->t[2]) * w);
}

/* The eye in world coordinates: view (-x_t, -y_t, e_o - z_t), where every
   point's (x_v + x_t) / (e_o - z_t - z_v) is 0, back through R^T. */
static void eye_ld(const view_ld *o, long double eye[3])
{
    long double e[3];
    int i, k;
    e[0] = -o->t[0];
    e[1] = -o->t[1];
    e[2] = o->eo - o->t[2];
    for (i = 0; i < 3; i++) {
        eye[i] = o->c[i];
        for (k = 0; k < 3; k++) eye[i] += o->R[3 * k + i] * e[k];
    }
}

static void test_view_precision(void)
{
    /* A large volume far from the origin, seen in perspective with a
       translation on every axis and an eye distance of its own. First, two
       points 1e-4 apart on one sight line at the far side: the segment
       length from screen depths (eq. 3, 4, in floats as stored) against the
       exact world distance. */
    dvr__frame f;
    dvr_render_desc rd, rr;
    dvr_scene sc;
    view_ld V;
    long double eye[3];
    int t, bad = 0, pass;
    double worst = 0;
    memset(&f, 0, sizeof f);
    memset(&rd, 0, sizeof rd);
    memset(&sc, 0, sizeof sc);
    sc.info.bounds[0] = 1000; sc.info.bounds[1] = -3000; sc.info.bounds[2] = 5000;
    sc.info.bounds[3] = 1100; sc.info.bounds[4] = -2900; sc.info.bounds[5] = 5100;
    f.scene = &sc;
    f.desc = &rd;
    f.W = 500; f.H = 500;
    rd.view.rotate[0] = 17; rd.view.rotate[1] = -33; rd.view.rotate[2] = 8;
    rd.view.scale = 2;
    /* d = 173.2: translate z 150 + d/2 + 0.05 * 400 = 256.6 <= 400 */
    rd.view.translate[0] = 7.5; rd.view.translate[1] = -12.25; rd.view.translate[2] = 150;
    rd.view.eye_distance = 400;
    rd.tf.points = tf_const;
    rd.tf.point_count = 1;
    CHECK(dvr_render_desc_resolve(&sc, &rd, &rr, NULL) == DVR_OK);
    f.desc = &rr;
    dvr__view_setup(&f);
    view_of(&rd.view, sc.info.bounds, f.W, f.H, &V);
    eye_ld(&V, eye);
    for (t = 0; t < 200; t++) {
        /* a point near the far side, and one 1e-4 further along its sight line */
        double u = (t % 10) / 10.0, w = (t / 10 % 10) / 10.0;
        double p[3], q[3], dir[3], nrm;
        double sp[3], sq[3];
        long double L, Ldvr, xs, ys, secant, pl[3];
        int i;
        p[0] = 1000 + 100 * u; p[1] = -3000 + 100 * w; p[2] = 5000 + 10 * (t % 7);
        for (i = 0; i < 3; i++) dir[i] = (double)(p[i] - eye[i]);
        nrm = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        for (i = 0; i < 3; i++) q[i] = p[i] + 1e-4 * dir[i] / nrm;
        CHECK(dvr__view_project(&f, p, sp));
        CHECK(dvr__view_project(&f, q, sq));
        L = 0;
        for (i = 0; i < 3; i++) L += ((long double)q[i] - p[i]) * ((long double)q[i] - p[i]);
        L = sqrtl(L);
        /* 1/cos of the sight line from the definition: screen offset over e_s */
        project_ld(&V, p, pl);
        xs = pl[0] - 0.5L * V.W;
        ys = pl[1] - 0.5L * V.H;
        secant = sqrtl(1 + (xs * xs + ys * ys) / (V.es * V.es));
        Ldvr = dvr__segment_length(&f, sp[2], sq[2], (double)secant);
        if (fabsl(Ldvr - L) / L > worst) worst = (double)(fabsl(Ldvr - L) / L);
        if (fabsl(Ldvr - L) > 1e-7L * L) bad++;
    }
    CHECK_MSG(bad == 0, "eqs. (3)-(4): %d of 200 segment lengths off the world distance by more than 1e-7 "
              "relative; worst %.3g", bad, worst);

    /* Eq. (2) in double against the definition in long double, all over
       the volume; then again with a restrict box that clips the Vbb (a
       new centre and diagonal). */
    for (pass = 0; pass < 2; pass++) {
        long double worst_xy = 0, worst_z = 0, first_want[3] = { 0, 0, 0 };
        double first_p[3] = { 0, 0, 0 }, first_got[3] = { 0, 0, 0 };
        int bad2 = 0, behind = 0;
        if (pass == 1) {
            rd.view.has_restrict_box = 1;
            rd.view.restrict_box[0] = 1020; rd.view.restrict_box[1] = -3100; rd.view.restrict_box[2] = 4990;
            rd.view.restrict_box[3] = 1090; rd.view.restrict_box[4] = -2950; rd.view.restrict_box[5] = 5200;
            CHECK(dvr_render_desc_resolve(&sc, &rd, &rr, NULL) == DVR_OK);
            dvr__view_setup(&f);
            view_of(&rd.view, sc.info.bounds, f.W, f.H, &V);
        }
        for (t = 0; t < 1000; t++) {
            double p[3], sp[3];
            long double want[3];
            p[0] = 1000 + 100 * ((t * 37) % 101) / 100.0;
            p[1] = -3000 + 100 * ((t * 53) % 103) / 102.0;
            p[2] = 5000 + 100 * ((t * 71) % 107) / 106.0;
            project_ld(&V, p, want);
            if (!dvr__view_project(&f, p, sp)) {          /* every point is in front of the eye */
                behind++;
                continue;
            }
            if (fabsl(sp[0] - want[0]) > worst_xy) worst_xy = fabsl(sp[0] - want[0]);
            if (fabsl(sp[1] - want[1]) > worst_xy) worst_xy = fabsl(sp[1] - want[1]);
            if (fabsl(sp[2] - want[2]) > worst_z) worst_z = fabsl(sp[2] - want[2]);
            if (fabsl(sp[0] - want[0]) > 1e-9L || fabsl(sp[1] - want[1]) > 1e-9L || fabsl(sp[2] - want[2]) > 1e-9L) {
                if (bad2++ == 0) {
                    memcpy(first_p, p, sizeof p);
                    memcpy(first_got, sp, sizeof sp);
                    memcpy(first_want, want, sizeof want);
                }
            }
        }
        CHECK_MSG(behind == 0, "eq. (2)%s: %d of 1000 points in front of the eye not projected",
                  pass ? " with a restrict box" : "", behind);
        CHECK_MSG(bad2 == 0, "eq. (2)%s: %d of 1000 projected points off the definition by more than 1e-9 (worst "
                  "x, y %.3Lg, z %.3Lg pixels); the first, (%.17g, %.17g, %.17g), went to (%.12g, %.12g, %.12g), "
                  "expected (%.12Lg, %.12Lg, %.12Lg)", pass ? " with a restrict box" : "", bad2, worst_xy, worst_z,
                  first_p[0], first_p[1], first_p[2], first_got[0], first_got[1], first_got[2], first_want[0],
                  first_want[1], first_want[2]);
        printf("view%s: eq. (2) against its definition, worst %.2Lg pixels in x, y, %.2Lg in z; eqs. (3)-(4) "
               "worst relative length error %.2g\n", pass ? " with a restrict box" : "", worst_xy, worst_z, worst);
    }
}

/* ---- 8. bad input: errors with messages, never a crash ---------------- */
static void test_free(void *p, void *user)
{
    (void)user;
    free(p);
}

static void test_bad_input(void)
{
    grid_buf b;
    dvr_scene *s = NULL;
    dvr_scene_desc d;
    dvr_error err;
    dvr_grid g;
    dvr_render_desc rd;
    dvr_image im;
    float px[16];
    dvr_tf_point bad_tf[2] = { { 1, 0, 0, 0, 1 }, { 0, 0, 0, 0, 1 } };
    make_cube(&b, 3, 0, 1, 0, 1);
    memset(&d, 0, sizeof d);
    CHECK(dvr_scene_create(NULL, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && err.message[0]);
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && err.message[0]);
    CHECK(dvr_scene_create(&d, NULL, NULL) == DVR_ERROR_INVALID_ARGUMENT);
    g = b.g; g.ni = 1; d.grids = &g; d.grid_count = 1;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "1 x 3 x 3"));
    g = b.g; g.scalar = NULL;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    g = b.g; g.kind = (dvr_grid_kind)99;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    g = b.g; g.type = (dvr_type)7;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    g = b.g; g.ni = g.nj = g.nk = 2000000;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_LIMIT && err.message[0]);
    g = b.g; g.ni = -5;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    {
        double ax[3] = { 0, 1, 1 };
        g = b.g; g.kind = DVR_GRID_RECTILINEAR; g.x = ax; g.y = ax; g.z = ax;
        CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "monotonic"));
    }
    d.allocator.alloc = NULL;
    d.allocator.free = test_free;
    g = b.g;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    d.allocator.free = NULL;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK && s);

    memset(&rd, 0, sizeof rd);
    rd.tf.points = tf_const; rd.tf.point_count = 1;
    im.width = 2; im.height = 2; im.rgba = px;
    CHECK(dvr_render(NULL, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_render(s, NULL, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_render(s, &rd, NULL, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    im.width = 0;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "0 x 2"));
    im.width = 2;
    rd.tf.point_count = 0;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    rd.tf.points = bad_tf; rd.tf.point_count = 2;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "decrease"));
    rd.tf.points = tf_const; rd.tf.point_count = 1;
    rd.view.scale = -1;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    rd.view.scale = NAN;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    rd.view.scale = 1;
    rd.view.translate[2] = 100;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "eye"));
    rd.view.translate[2] = 0;
    rd.view.has_restrict_box = 1;
    rd.view.restrict_box[0] = 5; rd.view.restrict_box[3] = 6;
    rd.view.restrict_box[1] = 0; rd.view.restrict_box[4] = 1;
    rd.view.restrict_box[2] = 0; rd.view.restrict_box[5] = 1;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "does not meet"));
    /* a small restrict box near the far side puts the eye inside the grid:
       its boundary is partly behind the eye, which is refused with a message */
    rd.view.restrict_box[0] = 0.0; rd.view.restrict_box[3] = 0.05;
    rd.view.restrict_box[1] = 0.0; rd.view.restrict_box[4] = 0.05;
    rd.view.restrict_box[2] = 0.0; rd.view.restrict_box[5] = 0.05;
    rd.view.eye_distance = 0.5;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_UNSUPPORTED && strstr(err.message, "behind the eye"));
    rd.view.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
    rd.view.projection = DVR_PROJECTION_PERSPECTIVE;
    rd.view.eye_distance = 0;
    rd.view.has_restrict_box = 0;
    rd.segment_rule = (dvr_segment_rule)42;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    rd.segment_rule = DVR_SEGMENT_RULE_DEFAULT;
    CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
    dvr_scene_destroy(s);
    dvr_scene_destroy(NULL);

    /* NaN coordinates: those cells are skipped and counted */
    b.x[13] = NAN;               /* the centre vertex of the 3^3 cube */
    d.allocator.free = NULL;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK);
    if (s) {
        dvr_scene_info in;
        dvr_scene_get_info(s, &in);
        CHECK(in.invalid_cell_count == 8);
        CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
        dvr_scene_destroy(s);
    }
    grid_free(&b);
}

static void test_tf_parse(void)
{
    dvr_tf_point p[4];
    size_t n;
    dvr_error err;
    const char *ok = "# value r g b tau\n0 0 0 1 0.5\n\n 1.5, 1 0 0 2  # red\n";
    CHECK(dvr_tf_parse(ok, strlen(ok), p, 4, &n, &err) == DVR_OK && n == 2);
    CHECK(p[1].value == 1.5 && p[1].r == 1 && p[1].tau == 2);
    CHECK(dvr_tf_parse(ok, strlen(ok), NULL, 0, &n, &err) == DVR_OK && n == 2);
    CHECK(dvr_tf_parse("0 1 1 1\n", 8, p, 4, &n, &err) == DVR_ERROR_FORMAT && strstr(err.message, "line 1"));
    CHECK(dvr_tf_parse("1 1 1 1 1\n0 1 1 1 1\n", 20, p, 4, &n, &err) == DVR_ERROR_FORMAT && strstr(err.message, "line 2"));
    CHECK(dvr_tf_parse("0 1 x 1 1\n", 10, p, 4, &n, &err) == DVR_ERROR_FORMAT);
    CHECK(dvr_tf_parse("0 1 1 1 -1\n", 11, p, 4, &n, &err) == DVR_ERROR_FORMAT);
    CHECK(dvr_tf_parse("# nothing\n", 10, p, 4, &n, &err) == DVR_ERROR_FORMAT);
    CHECK(dvr_tf_parse("0 1 1 1 1 1\n", 12, p, 4, &n, &err) == DVR_ERROR_FORMAT);
}

/* The TF lookup against direct evaluation, steps included. */
static void test_tf_lookup(void)
{
    static const dvr_tf_point tf[5] = { { 0, 0, 0, 0, 0 }, { 1, 1, 0, 0, 1 }, { 1, 0, 1, 0, 5 },
                                        { 1.25, 0, 0, 1, 2 }, { 3, 1, 1, 1, 0 } };
    dvr__frame f;
    dvr_render_desc rd;
    int k, bad = 0;
    memset(&f, 0, sizeof f);
    memset(&rd, 0, sizeof rd);
    rd.tf.points = tf;
    rd.tf.point_count = 5;
    f.desc = &rd;
    f.user_alloc = NULL;
    CHECK(dvr__tf_prepare(&f, NULL) == DVR_OK);
    for (k = -100; k <= 400; k++) {
        double v = k / 100.0, out[4], want;
        dvr__tf_lookup(&f.tf, v, out);
        if (v <= 0) want = 0;
        else if (v < 1) want = v;
        else if (v < 1.25) want = 5 + (v - 1) / 0.25 * (2 - 5);
        else if (v < 3) want = 2 + (v - 1.25) / 1.75 * (0 - 2);
        else want = 0;
        if (fabs(out[3] - want) > 1e-12) bad++;
    }
    CHECK_MSG(bad == 0, "%d TF lookups wrong", bad);
    dvr__frame_release(&f, f.tf.bin_first);
}

/* Bands of scanlines (the unit threads will share out) give the same image,
   bit for bit, however the rows are split. */
static void test_bands(void)
{
    grid_buf b;
    dvr_scene *s;
    static const dvr_tf_point tf[2] = { { 0, 0.2, 0.3, 1, 0.5 }, { 2, 1, 0.5, 0.1, 3.0 } };
    int W = 50, H = 37, n, k;
    float *ref = NULL;
    make_cube(&b, 9, -1, 1, 0.5, 9);
    for (k = 0; k < 9 * 9 * 9; k++) b.s[k] = b.x[k] * b.x[k] + b.y[k] + 0.5 * b.z[k] + 1;
    s = scene_of(&b.g, 1);
    for (n = 1; n <= 7; n += 3) {
        dvr__frame f;
        dvr_render_desc rd;
        dvr_image im;
        dvr_error err;
        float *img = (float *)calloc((size_t)W * H * 4, sizeof(float));
        memset(&rd, 0, sizeof rd);
        rd.view.rotate[0] = 35; rd.view.rotate[1] = -20;
        rd.tf.points = tf; rd.tf.point_count = 2;
        im.width = W; im.height = H; im.rgba = img;
        CHECK(dvr_render_desc_resolve(s, &rd, &rd, &err) == DVR_OK);
        CHECK(dvr__frame_init(&f, s, &rd, &im, &err) == DVR_OK);
        f.band_count = n;
        CHECK(dvr__scan(&f, &err) == DVR_OK);
        dvr__frame_free(&f);
        if (!ref) ref = img;
        else {
            CHECK_MSG(memcmp(ref, img, (size_t)W * H * 4 * sizeof(float)) == 0, "%d bands differ", n);
            free(img);
        }
    }
    free(ref);
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* A counting allocator that fails the n-th call: every out-of-memory path
   of scene creation and rendering returns DVR_ERROR_OUT_OF_MEMORY with a
   message, and nothing leaks (ASan checks the leaks). */
typedef struct { long calls, fail_at, live; } failing_alloc;

static void *fa_alloc(size_t n, void *user)
{
    failing_alloc *a = (failing_alloc *)user;
    if (++a->calls == a->fail_at) return NULL;
    a->live++;
    return malloc(n);
}

static void fa_free(void *p, void *user)
{
    failing_alloc *a = (failing_alloc *)user;
    if (p) a->live--;
    free(p);
}

static void test_out_of_memory(void)
{
    grid_buf b;
    long n;
    int k, oom_seen = 0, ok_seen = 0, bad = 0;
    make_cube(&b, 5, 0, 1, 0.2, 4);
    b.iblank = (int *)malloc(sizeof(int) * 125);
    for (k = 0; k < 125; k++) b.iblank[k] = k != 62;
    b.g.iblank = b.iblank;
    for (n = 1; n < 200 && !ok_seen; n++) {
        failing_alloc fa = { 0, 0, 0 };
        dvr_scene_desc d;
        dvr_scene *s = NULL;
        dvr_error err;
        dvr_render_desc rd;
        dvr_image im;
        float px[24 * 24 * 4];
        dvr_result r;
        fa.fail_at = n;
        memset(&d, 0, sizeof d);
        d.grids = &b.g;
        d.grid_count = 1;
        d.allocator.alloc = fa_alloc;
        d.allocator.free = fa_free;
        d.allocator.user = &fa;
        r = dvr_scene_create(&d, &s, &err);
        if (r == DVR_OK) {
            memset(&rd, 0, sizeof rd);
            rd.tf.points = tf_const;
            rd.tf.point_count = 1;
            rd.view.has_restrict_box = 1;
            rd.view.restrict_box[0] = rd.view.restrict_box[1] = rd.view.restrict_box[2] = 0.1;
            rd.view.restrict_box[3] = rd.view.restrict_box[4] = rd.view.restrict_box[5] = 0.8;
            im.width = 24; im.height = 24; im.rgba = px;
            r = dvr_render(s, &rd, &im, NULL, &err);
            dvr_scene_destroy(s);
        }
        if (r == DVR_OK) ok_seen = 1;
        else if (r == DVR_ERROR_OUT_OF_MEMORY && err.message[0]) oom_seen++;
        else bad++;
        if (fa.live != 0) bad++;
    }
    CHECK_MSG(bad == 0, "%d allocation-failure runs ended wrongly or leaked", bad);
    CHECK(ok_seen);
    CHECK(oom_seen > 5);
    grid_free(&b);
}

int main(void)
{
    test_out_of_memory();
    test_bands();
    test_cube_chords();
    test_no_cracks();
    test_fill_rule_slab();
    test_annulus();
    test_iblank_hole();
    test_linear_slab();
    test_exact_rule_layers();
    test_rectilinear();
    test_restrict_box();
    test_early_termination();
    test_view_precision();
    test_bad_input();
    test_tf_parse();
    test_tf_lookup();
    test_tf_default();
    return test_summary();
}
