/* Stability where other methods fail (cell sizes over 10^4, far from the
   origin; degenerate and inverted cells; NaN; extreme extinctions). */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include "../tools/raycast_ref.h"
#include <string.h>

static float *render(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t n, int W, int H)
{
    float *img = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = n;
    rd.transparency_epsilon = -1;
    im.width = W; im.height = H; im.rgba = img;
    if (dvr_render(s, &rd, &im, NULL, &err) != DVR_OK) {
        fprintf(stderr, "render: %s\n", err.message);
        free(img);
        return NULL;
    }
    return img;
}

static void diff(const float *a, const float *b, size_t n, double *maxd, double *rmse)
{
    size_t i;
    double m = 0, q = 0;
    for (i = 0; i < n; i++) {
        double d = fabs((double)a[i] - b[i]);
        if (d > m) m = d;
        q += d * d;
    }
    *maxd = m;
    *rmse = sqrt(q / n);
}

static int sane(const float *img, size_t npix)
{
    size_t i;
    for (i = 0; i < npix; i++) {
        int c;
        for (c = 0; c < 4; c++)
            if (!isfinite(img[4 * i + c]) || img[4 * i + c] < 0) return 0;
        if (img[4 * i + 3] > 1) return 0;
    }
    return 1;
}

/* A boundary-layer block: 40 layers growing by 1.25 from a wall spacing of
   1e-4 of the block (cell sizes over a range of 1e4), placed `offset` away
   from the origin, the scalar rising through the layers, a transfer
   function that is opaque near the wall. */
static void test_boundary_layer(void)
{
    enum { NI = 9, NJ = 9, NK = 40 };
    static double x[NI * NJ * NK], y[NI * NJ * NK], z[NI * NJ * NK], s[NI * NJ * NK];
    static const dvr_tf_point tf[3] = { { 0, 1, 0.2, 0.1, 400 }, { 0.02, 0.2, 1, 0.2, 20 }, { 1, 0.1, 0.2, 1, 2 } };
    static const double offsets[3] = { 0, 1e2, 1e4 };
    double zk[NK], h = 1e-4;
    int i, j, k, o;
    zk[0] = 0;
    for (k = 1; k < NK; k++) { zk[k] = zk[k - 1] + h; h *= 1.25; }
    for (o = 0; o < 3; o++) {
        dvr_grid g;
        dvr_scene *sc;
        dvr_scene_desc d;
        dvr_error err;
        dvr_view v;
        float *ref, *stable, *standard;
        double ms, es, mt, et;
        for (k = 0; k < NK; k++) for (j = 0; j < NJ; j++) for (i = 0; i < NI; i++) {
            size_t p = (size_t)i + NI * ((size_t)j + NJ * (size_t)k);
            x[p] = offsets[o] + (double)i / (NI - 1);
            y[p] = offsets[o] + (double)j / (NJ - 1);
            z[p] = offsets[o] + zk[k] / zk[NK - 1];
            s[p] = zk[k] / zk[NK - 1];
        }
        memset(&g, 0, sizeof g);
        g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
        g.ni = NI; g.nj = NJ; g.nk = NK; g.x = x; g.y = y; g.z = z; g.scalar = s;
        memset(&d, 0, sizeof d);
        d.grids = &g; d.grid_count = 1;
        CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
        memset(&v, 0, sizeof v);
        v.rotate[0] = 60; v.rotate[1] = 20;
        ref = render(sc, &v, tf, 3, 64, 64);                     /* stable, set up in double */
        v.transform = DVR_TRANSFORM_STABLE_FLOAT;
        stable = render(sc, &v, tf, 3, 64, 64);
        v.transform = DVR_TRANSFORM_STANDARD;
        standard = render(sc, &v, tf, 3, 64, 64);
        CHECK(ref && stable && standard);
        if (ref && stable && standard) {
            CHECK(sane(stable, 64 * 64) && sane(standard, 64 * 64));
            diff(stable, ref, 64 * 64 * 4, &ms, &es);
            diff(standard, ref, 64 * 64 * 4, &mt, &et);
            printf("boundary layer %g from the origin: error of the stable transform in float %.2g "
                   "(RMSE %.2g), of the standard one %.2g (RMSE %.2g)\n", offsets[o], ms, es, mt, et);
            /* the paper's transform in float is as good anywhere: below 1e-4 */
            CHECK_MSG(ms < 1e-4, "stable transform in float, offset %g: error %.3g", offsets[o], ms);
            /* far from the origin the standard one fails (asserted, so the
               comparison keeps its meaning): 1e-3 and more */
            if (offsets[o] >= 1e4) CHECK_MSG(mt > 1e-3 && mt > 30 * ms, "the standard transform did not fail: %.3g", mt);
        }
        free(ref); free(stable); free(standard);
        dvr_scene_destroy(sc);
    }
}

/* Degenerate cells: an O-grid whose inner radius is 0 (the cells at the
   axis have a collapsed edge and their inner face is a line), a fin-like
   leading edge where two j-planes meet (collapsed faces), and a folded
   (inverted) cell. Finite output, alpha in [0, 1], agreement with the
   reference. */
static void test_degenerate(void)
{
    enum { NI = 6, NJ = 17, NK = 4 };
    static double x[NI * NJ * NK], y[NI * NJ * NK], z[NI * NJ * NK], s[NI * NJ * NK];
    static const dvr_tf_point tf[2] = { { 0, 0.2, 0.4, 1, 0.5 }, { 2, 1, 0.5, 0.1, 2.5 } };
    int i, j, k, r;
    for (k = 0; k < NK; k++) for (j = 0; j < NJ; j++) for (i = 0; i < NI; i++) {
        size_t p = (size_t)i + NI * ((size_t)j + NJ * (size_t)k);
        double rad = (double)i / (NI - 1), th = 2 * 3.14159265358979 * (j % (NJ - 1)) / (NJ - 1);
        x[p] = rad * cos(th);
        y[p] = rad * sin(th);
        if (j == 5 || j == 6) {      /* two j-planes pinched together: zero-volume cells */
            x[p] = rad * cos(2 * 3.14159265358979 * 5 / (NJ - 1));
            y[p] = rad * sin(2 * 3.14159265358979 * 5 / (NJ - 1));
        }
        z[p] = 0.6 * k / (NK - 1);
        s[p] = rad + z[p];
    }
    for (r = 0; r < 6; r++) {
        dvr_grid g;
        dvr_scene *sc;
        dvr_scene_desc d;
        dvr_error err;
        dvr_view v;
        double *refimg = (double *)calloc(56 * 56 * 4, sizeof(double));
        float *img;
        char msg[256];
        if (r == 2)                  /* from here on: every cell inverted (mirrored in x) */
            for (k = 0; k < NI * NJ * NK; k++) x[k] = -x[k];
        if (r == 4)                  /* and one cell folded: a vertex pushed through its neighbour */
            x[3 + NI * (9 + NJ * 1)] *= -0.2;
        memset(&g, 0, sizeof g);
        g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
        g.ni = NI; g.nj = NJ; g.nk = NK; g.x = x; g.y = y; g.z = z; g.scalar = s;
        memset(&d, 0, sizeof d);
        d.grids = &g; d.grid_count = 1;
        CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
        memset(&v, 0, sizeof v);
        v.rotate[0] = 25.0 * r + 5; v.rotate[1] = 15.0 * r - 20;
        v.projection = r % 2 ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
        img = render(sc, &v, tf, 2, 56, 56);
        CHECK(img && sane(img, 56 * 56));
        CHECK_MSG(ref_render(&g, 1, &v, tf, 2, 56, 56, refimg, msg, sizeof msg) == 0, "%s", msg);
        if (img && r < 4) {
            int p, off = 0;
            for (p = 0; p < 56 * 56 * 4; p++)
                if (fabs(img[p] - refimg[p]) > 2e-3) off++;
            CHECK_MSG(off == 0, "degenerate O-grid view %d: %d channels off the reference", r, off);
        }
        /* A folded cell has no inside: the two renderers may decide its
           overlap differently, so only finiteness is asserted for it. */
        free(img);
        free(refimg);
        dvr_scene_destroy(sc);
    }
}

/* Extreme transfer functions: extinction 1e-8 and 1e8 per unit, a step. */
static void test_extreme_tf(void)
{
    static double x[8], y[8], z[8], s[8];
    static const dvr_tf_point tiny[1] = { { 0, 1, 1, 1, 1e-8 } };
    static const dvr_tf_point huge[1] = { { 0, 1, 0.5, 0.2, 1e8 } };
    static const dvr_tf_point step[4] = { { 0, 0, 0, 1, 0 }, { 0.5, 0, 0, 1, 0 }, { 0.5, 1, 0, 0, 50 }, { 1, 1, 0, 0, 50 } };
    dvr_grid g;
    dvr_scene *sc;
    dvr_scene_desc d;
    dvr_error err;
    dvr_view v;
    float *img;
    int k;
    for (k = 0; k < 8; k++) { x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1; s[k] = x[k]; }
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = g.nj = g.nk = 2; g.x = x; g.y = y; g.z = z; g.scalar = s;
    memset(&d, 0, sizeof d);
    d.grids = &g; d.grid_count = 1;
    CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    img = render(sc, &v, tiny, 1, 20, 20);
    CHECK(img && sane(img, 400));
    if (img) CHECK_NEAR(img[4 * (10 * 20 + 10) + 3], 1e-8, 1e-12);   /* 1 - exp(-1e-8), not 0 */
    free(img);
    img = render(sc, &v, huge, 1, 20, 20);
    CHECK(img && sane(img, 400));
    if (img) CHECK_NEAR(img[4 * (10 * 20 + 10) + 3], 1.0, 1e-7);
    free(img);
    img = render(sc, &v, step, 4, 20, 20);
    CHECK(img && sane(img, 400));
    free(img);
    dvr_scene_destroy(sc);
}

int main(void)
{
    test_boundary_layer();
    test_degenerate();
    test_extreme_tf();
    return test_summary();
}
