/* Stability where other methods fail (cell sizes over 10^4, far from the
   origin; degenerate and inverted cells; NaN; extreme extinctions). */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include "../tools/raycast_ref.h"
#include <string.h>

static float *render_rule(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t n, int W, int H,
                          dvr_segment_rule rule)
{
    float *img = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = n;
    rd.segment_rule = rule;
    rd.transparency_epsilon = -1;
    im.width = W; im.height = H; im.rgba = img;
    if (!img || dvr_render(s, &rd, &im, NULL, &err) != DVR_OK) {
        fprintf(stderr, "render: %s\n", img ? err.message : "out of memory");
        free(img);
        return NULL;
    }
    return img;
}

static float *render(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t n, int W, int H)
{
    return render_rule(s, v, tf, n, W, H, DVR_SEGMENT_RULE_AVERAGE);   /* the reference's average rule */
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

/* Largest |a - b| over n channels, a float image against a double one. */
static double diff_ref(const float *a, const double *b, size_t n)
{
    size_t i;
    double m = 0;
    for (i = 0; i < n; i++)
        if (fabs((double)a[i] - b[i]) > m) m = fabs((double)a[i] - b[i]);
    return m;
}

/* dvr's double set-up against the reference: both are exact to far below a
   float's resolution here, so what is left is the rounding of dvr's float
   image, at most half an ulp of a channel in [0.5, 1): 2^-25 = 2.98e-8
   (measured: 2.98e-8 at every offset). The bound allows half as much again.
   It is that tight on purpose: a relative depth error of 1e-7 in the
   double path shows as 7e-8. */
#define T_DOUBLE_VS_REF 4.5e-8

/* A boundary-layer block: 40 layers growing by 1.25 from a wall spacing of
   1e-4 of the block (cell sizes over a range of 1e4), placed `offset` away
   from the origin, the scalar rising through the layers, a transfer
   function that is opaque near the wall. Three renders (the stable
   transform set up in double, the stable one in float, the standard one)
   against the reference ray caster (double, the same average rule, no
   early termination), and the float ones against dvr's double one. */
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
        double *rc = (double *)calloc(64 * 64 * 4, sizeof(double));
        char msg[256];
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
        CHECK_MSG(rc && ref_render(&g, 1, &v, tf, 3, 64, 64, rc, msg, sizeof msg) == 0, "reference: %s",
                  rc ? msg : "out of memory");
        if (ref && stable && standard && rc) {
            double rd_ = diff_ref(ref, rc, 64 * 64 * 4), rs = diff_ref(stable, rc, 64 * 64 * 4),
                   rt = diff_ref(standard, rc, 64 * 64 * 4);
            printf("boundary layer %g from the origin: against the reference: double set-up %.3g, stable in "
                   "float %.2g, standard %.2g\n", offsets[o], rd_, rs, rt);
            /* the double path itself, wherever the block is */
            CHECK_MSG(rd_ <= T_DOUBLE_VS_REF, "double set-up, offset %g: %.3g from the reference, expected <= %.3g "
                      "(the float image's rounding)", offsets[o], rd_, T_DOUBLE_VS_REF);
            /* the stable transform in float is within 1e-4 of the truth too,
               and the standard one is not, far from the origin */
            CHECK_MSG(rs < 1e-4, "stable transform in float, offset %g: %.3g from the reference, expected < 1e-4",
                      offsets[o], rs);
            if (offsets[o] >= 1e4)
                CHECK_MSG(rt > 1e-3 && rt > 30 * rs, "the standard transform did not fail against the reference: "
                          "%.3g (stable in float %.3g), expected > 1e-3 and > 30 times the stable one", rt, rs);
            CHECK(sane(stable, 64 * 64) && sane(standard, 64 * 64));
            diff(stable, ref, 64 * 64 * 4, &ms, &es);
            diff(standard, ref, 64 * 64 * 4, &mt, &et);
            printf("boundary layer %g from the origin: error of the stable transform in float %.2g "
                   "(RMSE %.2g), of the standard one %.2g (RMSE %.2g)\n", offsets[o], ms, es, mt, et);
            /* the paper's transform in float is as good anywhere: below 1e-4 */
            CHECK_MSG(ms < 1e-4, "stable transform in float, offset %g: error %.3g, expected < 1e-4", offsets[o], ms);
            /* far from the origin the standard one fails (asserted, so the
               comparison keeps its meaning): 1e-3 and more */
            if (offsets[o] >= 1e4)
                CHECK_MSG(mt > 1e-3 && mt > 30 * ms, "the standard transform did not fail: %.3g (stable in float "
                          "%.3g), expected > 1e-3 and > 30 times the stable one", mt, ms);
        }
        {   /* Depth order itself: the wall layers' points along the block's
               centre line, through the renderer's own per-vertex transform
               (the floats the scanlines compare) and its double one,
               against the order in space. An inversion or a tie between
               layers 1e-4 apart is a wrong depth order. The true order:
               z_s grows towards the eye, the points step along world +z,
               and the view's z axis has world-z component R33 = cos(ry)
               cos(rx) (R = Rz Ry Rx), so every step of z_s has R33's sign
               (here cos 20 cos 60 > 0). */
            dvr__frame f;
            dvr_render_desc rd;
            dvr_image im;
            float px[4];
            int t, inv[2] = { 0, 0 }, inv_d = 0;
            double r33 = cos(v.rotate[1] * 3.14159265358979323846 / 180) * cos(v.rotate[0] * 3.14159265358979323846 / 180);
            memset(&rd, 0, sizeof rd);
            rd.view = v;
            im.width = im.height = 64;
            im.rgba = px;
            for (t = 0; t < 2; t++) {
                double prev_d = 0;
                float prev_f = 0;
                rd.view.transform = t ? DVR_TRANSFORM_STANDARD : DVR_TRANSFORM_STABLE_FLOAT;
                memset(&f, 0, sizeof f);
                f.scene = sc;
                f.desc = &rd;
                f.image = &im;
                f.W = f.H = 64;
                rd.tf.points = tf;
                rd.tf.point_count = 3;
                CHECK(dvr_render_desc_resolve(sc, &rd, &rd, &err) == DVR_OK);
                dvr__view_setup(&f);
                for (k = 0; k < NK; k++) {
                    double p[3], q[3];
                    float qf[3];
                    p[0] = offsets[o] + 0.5;
                    p[1] = offsets[o] + 0.5;
                    p[2] = offsets[o] + zk[k] / zk[NK - 1];
                    dvr__view_project(&f, p, q);
                    dvr__view_project_f(&f, p, qf);
                    /* both hold 1/depth-like screen z: compare the direction of
                       each step with the true one */
                    if (k > 0 && !(((double)qf[2] - prev_f) * r33 > 0)) inv[t]++;
                    if (t == 0 && k > 0 && !((q[2] - prev_d) * r33 > 0)) inv_d++;
                    prev_d = q[2];
                    prev_f = qf[2];
                }
            }
            printf("boundary layer %g from the origin: depth-order inversions or ties between the %d wall "
                   "layers: double %d, stable in float %d, standard %d\n", offsets[o], NK, inv_d, inv[0], inv[1]);
            CHECK_MSG(inv_d == 0, "double transform, offset %g: %d depth-order inversions, expected 0", offsets[o],
                      inv_d);
            CHECK_MSG(inv[0] == 0, "stable transform in float, offset %g: %d depth-order inversions", offsets[o], inv[0]);
            if (offsets[o] >= 1e4)
                CHECK_MSG(inv[1] > 0, "the standard transform kept the depth order at offset %g (the comparison "
                          "lost its meaning)", offsets[o]);
        }
        free(ref); free(stable); free(standard); free(rc);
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

/* Extreme transfer functions: extinction 1e-8 and 1e8 per unit, a step.
   The unit cube, one cell, seen orthographically down -z: every sight line
   through its square has a chord of exactly 1 (and none falls on an edge:
   the pixel centres sit 0.27 pixel from them). */
static void test_extreme_tf(void)
{
    static double x[8], y[8], z[8], s[8], sz[8], zt[8];
    static const dvr_tf_point tiny[1] = { { 0, 1, 1, 1, 1e-8 } };
    static const dvr_tf_point huge[1] = { { 0, 1, 0.5, 0.2, 1e8 } };
    /* 1e8 per unit with a colour that changes with the value */
    static const dvr_tf_point huge_ramp[2] = { { 0, 0, 0, 1, 1e8 }, { 1, 1, 0.5, 0, 1e8 } };
    static const dvr_tf_point step[4] = { { 0, 0, 0, 1, 0 }, { 0.5, 0, 0, 1, 0 }, { 0.5, 1, 0, 0, 50 }, { 1, 1, 0, 0, 50 } };
    dvr_grid g, gz, gt;
    dvr_scene *sc, *scz, *sct;
    dvr_scene_desc d;
    dvr_error err;
    dvr_view v;
    float *img;
    double *rimg = (double *)calloc(40 * 40 * 4, sizeof(double));
    char msg[256];
    int k, p;
    for (k = 0; k < 8; k++) {
        x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1; s[k] = x[k];
        sz[k] = z[k];                     /* the scalar along the sight line */
        zt[k] = 1e-8 * z[k];              /* a slab 1e-8 thick */
    }
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = g.nj = g.nk = 2; g.x = x; g.y = y; g.z = z; g.scalar = s;
    gz = g;
    gz.scalar = sz;
    gt = g;
    gt.z = zt;
    memset(&d, 0, sizeof d);
    d.grids = &g; d.grid_count = 1;
    CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
    d.grids = &gz;
    CHECK(dvr_scene_create(&d, &scz, &err) == DVR_OK);
    d.grids = &gt;
    CHECK(dvr_scene_create(&d, &sct, &err) == DVR_OK);
    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    img = render(sc, &v, tiny, 1, 20, 20);
    CHECK(img && sane(img, 400));
    if (img) CHECK_NEAR(img[4 * (10 * 20 + 10) + 3], 1e-8, 1e-12);   /* 1 - exp(-1e-8), not 0 */
    /* ... and at every pixel, as the reference has it (1e-8 or 0), to 1e-6 relative */
    CHECK_MSG(rimg && ref_render(&g, 1, &v, tiny, 1, 20, 20, rimg, msg, sizeof msg) == 0, "reference: %s", msg);
    if (img && rimg) {
        int off = 0, lit = 0;
        for (p = 0; p < 400 * 4; p++) {
            if (fabs(img[p] - rimg[p]) > 1e-6 * 1e-8) off++;
            if (p % 4 == 3 && rimg[p] > 0) lit++;
        }
        CHECK_MSG(off == 0 && lit >= 100, "tau 1e-8: %d channels off the reference by more than 1e-14, %d pixels "
                  "covered (expected 0 and >= 100)", off, lit);
    }
    free(img);
    img = render(sc, &v, huge, 1, 20, 20);
    CHECK(img && sane(img, 400));
    if (img) CHECK_NEAR(img[4 * (10 * 20 + 10) + 3], 1.0, 1e-7);
    free(img);

    /* 1e8 per unit, the scalar s = z: 1 where a sight line enters the cube
       (z = 1), 0 where it leaves. Every covered pixel is opaque within 1e-7
       of its entry (and its one segment runs from 1 to 0), so the exact
       rule gives the TF's colour at the entry value (z = 1: (1, 0.5, 0)),
       and the paper's rule its colour at the mean of the segment's end
       values (0.5: (0.5, 0.25, 0.5)), also in the reference. A wrong value
       at either end, or the wrong end, changes the colour. */
    {
        static const double want[2][3] = { { 0.5, 0.25, 0.5 }, { 1, 0.5, 0 } };
        int rule;
        CHECK_MSG(rimg && ref_render(&gz, 1, &v, huge_ramp, 2, 20, 20, rimg, msg, sizeof msg) == 0, "reference: %s",
                  msg);
        for (rule = 0; rule < 2; rule++) {
            double worst = 0, worst_ref = 0;
            int lit = 0, c;
            img = render_rule(scz, &v, huge_ramp, 2, 20, 20, rule ? DVR_SEGMENT_RULE_EXACT : DVR_SEGMENT_RULE_AVERAGE);
            CHECK(img && sane(img, 400));
            for (p = 0; img && rimg && p < 400; p++) {
                if (rule == 0)
                    for (c = 0; c < 4; c++)
                        if (fabs(img[4 * p + c] - rimg[4 * p + c]) > worst_ref) worst_ref = fabs(img[4 * p + c] - rimg[4 * p + c]);
                if (img[4 * p + 3] == 0) continue;
                lit++;
                if (fabs(img[4 * p + 3] - 1) > worst) worst = fabs(img[4 * p + 3] - 1);
                for (c = 0; c < 3; c++)
                    if (fabs(img[4 * p + c] - want[rule][c]) > worst) worst = fabs(img[4 * p + c] - want[rule][c]);
            }
            CHECK_MSG(img && lit >= 100 && worst < 1e-6, "tau 1e8, %s rule: %d pixels covered (expected >= 100), "
                      "colour and alpha %.3g from (%g, %g, %g, 1) (expected < 1e-6)", rule ? "exact" : "average", lit,
                      worst, want[rule][0], want[rule][1], want[rule][2]);
            if (rule == 0)
                CHECK_MSG(worst_ref < 1e-6, "tau 1e8, average rule: %.3g from the reference (expected < 1e-6)",
                          worst_ref);
            printf("tau 1e8, %s rule: %d opaque pixels in the TF's colour at the %s value to %.2g\n",
                   rule ? "exact" : "average", lit, rule ? "entry" : "mean", worst);
            free(img);
        }
    }

    /* 1e8 per unit through a slab 1e-8 thick, in perspective with the eye
       close (eye distance 1, the slab's diagonal 1.41): the optical depth
       is the secant of each sight line, alpha = 1 - exp(-sec), from 1 on
       the axis to 1.2 at the corners. A length off by a part in 1e5, or
       without its secant, is visible. The closed form is the view's
       definition: eye at the Vbb's centre + (0, 0, e_o), the ray through
       screen (xs, ys) along (xs / e_s, ys / e_s, -1), e_s = e_o H / d. */
    {
        enum { W = 40, H = 40 };
        double c[3] = { 0.5, 0.5, 0.5e-8 }, dd = sqrt(2 + 1e-16), eo = 1, es = eo * H / dd, worst = 0, smax = 1;
        double rgb[3] = { huge[0].r, huge[0].g, huge[0].b };
        int px, py, checked = 0, off = 0;
        memset(&v, 0, sizeof v);
        v.eye_distance = eo;
        img = render(sct, &v, huge, 1, W, H);
        CHECK(img && sane(img, W * H));
        for (py = 0; img && py < H; py++)
            for (px = 0; px < W; px++) {
                double xs = px + 0.5 - W / 2.0, ys = py + 0.5 - H / 2.0, sec = sqrt(1 + (xs * xs + ys * ys) / (es * es));
                double want = -expm1(-1e8 * 1e-8 * sec), e;
                int plane, inside = 1, ch;
                for (plane = 0; plane < 2; plane++) {      /* where the ray meets z = 0 and z = 1e-8 */
                    double t = c[2] + eo - 1e-8 * plane, hx = c[0] + xs / es * t, hy = c[1] + ys / es * t;
                    if (!(hx > 1e-3 && hx < 1 - 1e-3 && hy > 1e-3 && hy < 1 - 1e-3)) inside = 0;
                }
                if (!inside) continue;
                checked++;
                if (sec > smax) smax = sec;
                e = fabs(img[4 * (py * W + px) + 3] - want);
                for (ch = 0; ch < 3; ch++)               /* premultiplied: rgb alpha */
                    if (fabs(img[4 * (py * W + px) + ch] - rgb[ch] * want) > e)
                        e = fabs(img[4 * (py * W + px) + ch] - rgb[ch] * want);
                if (e > worst) worst = e;
                if (e > 1e-6) off++;
            }
        CHECK_MSG(off == 0, "slab 1e-8 thick at tau 1e8: %d of %d pixels off 1 - exp(-sec) by more than 1e-6, worst "
                  "%.3g", off, checked, worst);
        CHECK_MSG(checked >= 200 && smax > 1.15, "slab 1e-8 thick: %d pixels checked, largest secant %.4g (expected "
                  ">= 200 and > 1.15)", checked, smax);
        printf("slab 1e-8 thick at tau 1e8: %d pixels, secants 1 .. %.3f, worst %.2g from 1 - exp(-sec)\n", checked,
               smax, worst);
        free(img);
    }

    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    img = render(sc, &v, step, 4, 20, 20);
    CHECK(img && sane(img, 400));
    /* the step: s = x is constant along each sight line, so a pixel is
       clear (x < 0.5) or red with alpha 1 - exp(-50); both sides appear */
    CHECK_MSG(rimg && ref_render(&g, 1, &v, step, 4, 20, 20, rimg, msg, sizeof msg) == 0, "reference: %s", msg);
    if (img && rimg) {
        int off = 0, red = 0, clear = 0;
        for (p = 0; p < 400; p++) {
            int c;
            for (c = 0; c < 4; c++)
                if (fabs(img[4 * p + c] - rimg[4 * p + c]) > 1e-6) off++;
            if (fabs(img[4 * p + 3] - -expm1(-50.0)) < 1e-6 && fabs(img[4 * p] - img[4 * p + 3]) < 1e-6
                && img[4 * p + 1] == 0 && img[4 * p + 2] == 0)
                red++;
            else if (img[4 * p + 3] == 0 && p % 20 >= 5 && p % 20 <= 14 && p / 20 >= 5 && p / 20 <= 14)
                clear++;                           /* inside the cube's square, yet clear */
        }
        CHECK_MSG(off == 0 && red >= 40 && clear >= 40, "step: %d channels off the reference by > 1e-6, %d red "
                  "pixels, %d clear ones inside the cube (expected 0, >= 40, >= 40)", off, red, clear);
    }
    free(img);
    free(rimg);
    dvr_scene_destroy(sc);
    dvr_scene_destroy(scz);
    dvr_scene_destroy(sct);
}

/* The exact rule against the converged reference, on a warped grid with a
   linear-ish field, for extinctions of 1e-8 and 1e8 per unit, a step, and a
   narrow peak: within 1e-4 per channel. */
static void test_extreme_exact(void)
{
    enum { N = 5 };
    static double x[N * N * N], y[N * N * N], z[N * N * N], s[N * N * N];
    static const dvr_tf_point tiny[2] = { { 0, 1, 1, 1, 1e-8 }, { 2, 0.2, 0.5, 1, 3e-8 } };
    static const dvr_tf_point huge[2] = { { 0, 1, 0.5, 0.2, 1e8 }, { 2, 1, 0.5, 0.2, 5e7 } };
    static const dvr_tf_point step[4] = { { 0, 0, 0, 1, 0.2 }, { 0.9, 0, 0, 1, 0.2 }, { 0.9, 1, 0, 0, 20 }, { 2, 1, 0.3, 0, 20 } };
    static const dvr_tf_point peak[5] = { { 0, 0.1, 0.1, 0.9, 0.1 }, { 0.99, 0.1, 0.1, 0.9, 0.1 }, { 1.0, 1, 0.9, 0.1, 60 },
                                          { 1.01, 0.1, 0.1, 0.9, 0.1 }, { 2, 0.1, 0.1, 0.9, 0.1 } };
    const dvr_tf_point *tfs[4] = { tiny, huge, step, peak };
    const size_t ntf[4] = { 2, 2, 4, 5 };
    const char *names[4] = { "tau 1e-8", "tau 1e8", "a step", "a 1% peak" };
    int i, j, k, t;
    for (k = 0; k < N; k++) for (j = 0; j < N; j++) for (i = 0; i < N; i++) {
        size_t p = (size_t)i + N * ((size_t)j + N * (size_t)k);
        double u = (double)i / (N - 1), v = (double)j / (N - 1), w = (double)k / (N - 1);
        x[p] = u + 0.08 * sin(3 * v) * (i > 0 && i < N - 1);
        y[p] = v;
        z[p] = w + 0.05 * u * v;
        s[p] = 0.3 + u + 0.6 * w;
    }
    for (t = 0; t < 4; t++) {
        dvr_grid g;
        dvr_scene *sc;
        dvr_scene_desc d;
        dvr_render_desc rd;
        dvr_image im;
        dvr_error err;
        float img[48 * 48 * 4];
        double *ref = (double *)calloc(48 * 48 * 4, sizeof(double)), worst = 0;
        char msg[256];
        int p;
        memset(&g, 0, sizeof g);
        g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
        g.ni = g.nj = g.nk = N; g.x = x; g.y = y; g.z = z; g.scalar = s;
        memset(&d, 0, sizeof d);
        d.grids = &g; d.grid_count = 1;
        CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
        memset(&rd, 0, sizeof rd);
        rd.view.rotate[0] = 30; rd.view.rotate[1] = 25;
        rd.tf.points = tfs[t]; rd.tf.point_count = ntf[t];
        rd.segment_rule = DVR_SEGMENT_RULE_EXACT;
        rd.transparency_epsilon = -1;
        im.width = im.height = 48; im.rgba = img;
        CHECK(dvr_render(sc, &rd, &im, NULL, &err) == DVR_OK);
        CHECK(sane(img, 48 * 48));
        if (t == 1) {
            /* 1e8 per unit: every covered pixel is opaque within the first
               1e-7 of its sight line, in the TF's one colour (the quadrature
               reference would need ~1e8 intervals here) */
            for (p = 0; p < 48 * 48; p++) {
                double a = img[4 * p + 3], want[3] = { 1, 0.5, 0.2 };
                int c;
                if (a == 0) continue;
                if (fabs(a - 1) > worst) worst = fabs(a - 1);
                for (c = 0; c < 3; c++)
                    if (fabs(img[4 * p + c] - want[c]) > worst) worst = fabs(img[4 * p + c] - want[c]);
            }
        } else {
            CHECK_MSG(ref_render_rule(&g, 1, &rd.view, tfs[t], ntf[t], 48, 48, REF_RULE_CONVERGED, ref, msg,
                                      sizeof msg) == 0, "%s", msg);
            for (p = 0; p < 48 * 48 * 4; p++)
                if (fabs(img[p] - ref[p]) > worst) worst = fabs(img[p] - ref[p]);
        }
        CHECK_MSG(worst < 1e-4, "exact rule, %s: %.3g from the converged reference", names[t], worst);
        printf("exact rule, %s: largest difference from the %s %.2g\n", names[t],
               t == 1 ? "closed form" : "converged reference", worst);
        free(ref);
        dvr_scene_destroy(sc);
    }
}

/* Near-coincident faces: two overset copies of a grid, one moved by 1e-7,
   and a grid with a duplicated lattice plane (zero-thickness cells). */
static void test_near_coincident(void)
{
    enum { N = 6 };
    static double x[N * N * N], y[N * N * N], z[N * N * N], s[N * N * N], x2[N * N * N];
    static const dvr_tf_point tf[2] = { { 0, 0.2, 0.4, 1, 0.8 }, { 2, 1, 0.5, 0.1, 3 } };
    int i, j, k, r;
    for (k = 0; k < N; k++) for (j = 0; j < N; j++) for (i = 0; i < N; i++) {
        size_t p = (size_t)i + N * ((size_t)j + N * (size_t)k);
        int kk = k <= 2 ? k : k - 1;         /* planes k = 2 and 3 coincide */
        x[p] = (double)i / (N - 1);
        y[p] = (double)j / (N - 1);
        z[p] = (double)kk / (N - 2);
        s[p] = x[p] + y[p] * z[p];
        x2[p] = x[p] + 1e-7;
    }
    for (r = 0; r < 3; r++) {
        dvr_grid g[2];
        dvr_scene *sc;
        dvr_scene_desc d;
        dvr_view v;
        dvr_error err;
        double *ref = (double *)calloc(50 * 50 * 4, sizeof(double));
        float *img;
        char msg[256];
        int p, off = 0;
        memset(g, 0, sizeof g);
        g[0].kind = DVR_GRID_CURVILINEAR; g[0].type = DVR_TYPE_FLOAT64;
        g[0].ni = g[0].nj = g[0].nk = N; g[0].x = x; g[0].y = y; g[0].z = z; g[0].scalar = s;
        g[1] = g[0];
        g[1].x = x2;
        memset(&d, 0, sizeof d);
        d.grids = g; d.grid_count = 2;
        CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
        memset(&v, 0, sizeof v);
        v.rotate[0] = 20.0 + 30 * r; v.rotate[1] = -35.0 + 20 * r;
        img = render(sc, &v, tf, 2, 50, 50);
        CHECK(img && sane(img, 50 * 50));
        CHECK_MSG(ref_render(g, 2, &v, tf, 2, 50, 50, ref, msg, sizeof msg) == 0, "%s", msg);
        for (p = 0; img && p < 50 * 50 * 4; p++)
            if (fabs(img[p] - ref[p]) > 2e-3) off++;
        CHECK_MSG(off == 0, "faces 1e-7 apart, view %d: %d channels off the reference", r, off);
        free(img);
        free(ref);
        dvr_scene_destroy(sc);
    }
}

/* Screen coordinates beyond int's range: the unit cube at scale 3e9 in a 16 x 16 image (so its
   corners project some 1.4e10 pixels from the centre), orthographic down -z. Every sight line
   crosses the whole cube, a chord of exactly 1, so with one control point of extinction tau every
   pixel has alpha 1 - exp(-tau) and colour rgb times that. Found by tests/fuzz/fuzz_scene.c: the
   y-actives' last row was converted to int unclamped (undefined; INT_MIN on x86, so the polygons
   ended before they began and the image stayed empty). The same with the perspective eye so near
   the cube's face that its corners project beyond int's range too. */
static void test_extreme_zoom(void)
{
    static double x[8], y[8], z[8], s[8];
    static const dvr_tf_point tf[1] = { { 0, 1, 0.5, 0.25, 0.75 } };
    dvr_grid g;
    dvr_scene *sc;
    dvr_scene_desc d;
    dvr_error err;
    dvr_view v;
    double a = 1 - exp(-0.75);
    for (int k = 0; k < 8; k++) {
        x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1; s[k] = 0;
    }
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = g.nj = g.nk = 2; g.x = x; g.y = y; g.z = z; g.scalar = s;
    memset(&d, 0, sizeof d);
    d.grids = &g; d.grid_count = 1;
    CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
    for (int r = 0; r < 2; r++) {
        memset(&v, 0, sizeof v);
        if (r == 0) {
            v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            v.scale = 3e9;
        } else {
            v.scale = 1e9;            /* perspective: a chord of 1 only near the axis, which is all
                                         the image sees at this zoom */
        }
        float *img = render(sc, &v, tf, 1, 16, 16);
        CHECK(img && sane(img, 256));
        int off = 0;
        for (int p = 0; img && p < 256; p++)
            if (fabs(img[4 * p + 3] - a) > 1e-4 || fabs(img[4 * p] - a) > 1e-4
                || fabs(img[4 * p + 1] - 0.5 * a) > 1e-4 || fabs(img[4 * p + 2] - 0.25 * a) > 1e-4)
                off++;
        CHECK_MSG(img && off == 0, "extreme zoom (%s): %d of 256 pixels are not 1 - exp(-tau)",
                  r ? "perspective" : "orthographic", off);
        free(img);
    }
    dvr_scene_destroy(sc);
}

/* Transfer functions whose span is denormal (0 .. 1e-310) or overflows (-1e308 .. 1e308): the
   lookup's bins once came out as 1024 / span = inf, and (v - v0) * inf = NaN was converted to int
   (undefined; caught with -fsanitize=float-cast-overflow). Both points have the same colour and
   extinction, so whatever the interpolation the unit cube (scalar 0, orthographic down -z, chords
   of exactly 1) has alpha 1 - exp(-tau) at every pixel, in every segment rule. */
static void test_extreme_tf_span(void)
{
    static double x[8], y[8], z[8], s[8];
    static const double spans[2][2] = { { 0, 1e-310 }, { -1e308, 1e308 } };
    dvr_grid g;
    dvr_scene *sc;
    dvr_scene_desc d;
    dvr_error err;
    dvr_view v;
    double a = 1 - exp(-0.5);
    for (int k = 0; k < 8; k++) {
        x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1; s[k] = 0;
    }
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_CURVILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = g.nj = g.nk = 2; g.x = x; g.y = y; g.z = z; g.scalar = s;
    memset(&d, 0, sizeof d);
    d.grids = &g; d.grid_count = 1;
    CHECK(dvr_scene_create(&d, &sc, &err) == DVR_OK);
    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    for (int sp = 0; sp < 2; sp++)
        for (int rule = DVR_SEGMENT_RULE_AVERAGE; rule <= DVR_SEGMENT_RULE_TABLE; rule++) {
            dvr_tf_point tf[2] = { { spans[sp][0], 1, 0.5, 0.25, 0.5 }, { spans[sp][1], 1, 0.5, 0.25, 0.5 } };
            float *img = render_rule(sc, &v, tf, 2, 12, 12, (dvr_segment_rule)rule);
            int lit = 0, off = 0;
            for (int p = 0; img && p < 144; p++) {
                if (img[4 * p + 3] == 0) continue;      /* outside the cube's square */
                lit++;
                if (fabs(img[4 * p + 3] - a) > 1e-6 || fabs(img[4 * p] - a) > 1e-6) off++;
            }
            CHECK_MSG(img && lit >= 36 && off == 0, "transfer function over %g .. %g, rule %d: %d of "
                      "%d lit pixels are not 1 - exp(-tau)", spans[sp][0], spans[sp][1], rule, off, lit);
            free(img);
        }
    dvr_scene_destroy(sc);
}

int main(void)
{
    test_extreme_exact();
    test_near_coincident();
    test_boundary_layer();
    test_degenerate();
    test_extreme_tf();
    test_extreme_zoom();
    test_extreme_tf_span();
    return test_summary();
}
