/* Several intersecting grids: overlaps are never counted twice (paper §3,
   overset CFD grids). */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "test.h"

/* The checks of the blunt-fin part, which needs ../shared/data. */
#define N_BLUNTFIN_CHECKS 13
#include <string.h>

static dvr_scene *scene_of(const dvr_grid *g, size_t n)
{
    dvr_scene *s = NULL;
    dvr_scene_desc d;
    dvr_error err;
    memset(&d, 0, sizeof d);
    d.grids = g;
    d.grid_count = n;
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) fprintf(stderr, "scene: %s\n", err.message);
    return s;
}

static float *render(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t ntf, int W, int H)
{
    float *img = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.transparency_epsilon = -1;
    im.width = W; im.height = H; im.rgba = img;
    if (!s || dvr_render(s, &rd, &im, NULL, &err) != DVR_OK) {
        if (s) fprintf(stderr, "render: %s\n", err.message);
        free(img);
        return NULL;
    }
    return img;
}

static void diff(const float *a, const float *b, size_t n, double *maxd, double *rmse)
{
    size_t i;
    double m = 0, s = 0;
    for (i = 0; i < n; i++) {
        double d = fabs(a[i] - b[i]);
        if (d > m) m = d;
        s += d * d;
    }
    *maxd = m;
    *rmse = sqrt(s / n);
}

/* a structured sub-block (index ranges [i0, i1] etc.) of a float grid,
   pointing into copies */
typedef struct { float *x, *y, *z, *s; dvr_grid g; } block;

static void sub_block(block *b, const dvr_grid *src, int i0, int i1)
{
    int ni = i1 - i0 + 1, nj = src->nj, nk = src->nk, i, j, k;
    size_t n = (size_t)ni * nj * nk;
    b->x = (float *)malloc(n * sizeof(float)); b->y = (float *)malloc(n * sizeof(float));
    b->z = (float *)malloc(n * sizeof(float)); b->s = (float *)malloc(n * sizeof(float));
    for (k = 0; k < nk; k++)
        for (j = 0; j < nj; j++)
            for (i = 0; i < ni; i++) {
                size_t d = (size_t)i + (size_t)ni * ((size_t)j + (size_t)nj * k);
                size_t s = (size_t)(i + i0) + (size_t)src->ni * ((size_t)j + (size_t)nj * k);
                b->x[d] = ((const float *)src->x)[s]; b->y[d] = ((const float *)src->y)[s];
                b->z[d] = ((const float *)src->z)[s]; b->s[d] = ((const float *)src->scalar)[s];
            }
    b->g = *src;
    b->g.ni = ni;
    b->g.x = b->x; b->g.y = b->y; b->g.z = b->z; b->g.scalar = b->s;
}

static void block_free(block *b) { free(b->x); free(b->y); free(b->z); free(b->s); }

static void test_bluntfin_blocks(void)
{
    char px[512], pq[512];
    dvr_plot3d *xyz = NULL, *q = NULL;
    dvr_error err;
    FILE *f;
    float *rho;
    dvr_grid whole;
    block a, b;
    dvr_grid two[2], copies[2];
    dvr_scene *s1, *s2, *sc;
    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
    int r;
    static const double rot[3][3] = { { -90, -10, 0 }, { 30, 50, 0 }, { -20, 120, 10 } };
    snprintf(px, sizeof px, "%s/bluntfin/bluntfinxyz.bin", test_data_dir());
    snprintf(pq, sizeof pq, "%s/bluntfin/bluntfinq.bin", test_data_dir());
    f = fopen(px, "rb");
    if (!f) {
        SKIP(N_BLUNTFIN_CHECKS, "../shared/data is absent (set DVR_DATA): no blunt-fin overlap test");
        return;
    }
    fclose(f);
    CHECK(dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK);
    CHECK(dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK);
    if (!xyz || !q) return;
    rho = (float *)malloc(xyz->blocks[0].point_count * sizeof(float));
    if (dvr_plot3d_derive(q, 0, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT32, rho, &err) != DVR_OK
        || dvr_plot3d_grid(xyz, 0, rho, DVR_TYPE_FLOAT32, &whole, &err) != DVR_OK)
        fprintf(stderr, "the blunt fin as a float32 grid: %s\n", err.message);   /* then no scene */
    /* two blocks whose i ranges overlap by 6 cells, identical points there */
    sub_block(&a, &whole, 0, 24);
    sub_block(&b, &whole, 18, whole.ni - 1);
    two[0] = a.g; two[1] = b.g;
    copies[0] = whole; copies[1] = whole;
    s1 = scene_of(&whole, 1);
    s2 = scene_of(two, 2);
    sc = scene_of(copies, 2);
    CHECK(s1 && s2 && sc);
    dvr_tf_default(s1, tf);
    for (r = 0; r < 3; r++) {
        dvr_view v;
        float *i1, *i2, *ic;
        double m, e;
        memset(&v, 0, sizeof v);
        memcpy(v.rotate, rot[r], sizeof v.rotate);
        v.scale = 1.2;
        i1 = render(s1, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
        i2 = render(s2, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
        ic = render(sc, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
        CHECK(i1 && i2 && ic);
        if (i1 && i2 && ic) {
            diff(i1, i2, 96 * 96 * 4, &m, &e);
            CHECK_MSG(m <= 1e-5, "blunt fin as 2 overlapping blocks, view %d: max difference %.3g", r, m);
            diff(i1, ic, 96 * 96 * 4, &m, &e);
            CHECK_MSG(m <= 1e-5, "blunt fin twice, view %d: max difference %.3g", r, m);
        }
        free(i1); free(i2); free(ic);
    }
    dvr_scene_destroy(s1); dvr_scene_destroy(s2); dvr_scene_destroy(sc);
    block_free(&a); block_free(&b);
    free(rho);
    dvr_plot3d_free(xyz);
    dvr_plot3d_free(q);
}

/* ---- a refined patch inside a coarse grid ------------------------------ */
static double field(double x, double y, double z)
{
    return 1.0 + 0.8 * sin(3.0 * x) * cos(2.0 * y) + 0.5 * z * z;
}

typedef struct { double *x, *y, *z, *s; dvr_grid g; } dblock;

static void cube_block(dblock *b, int n, double lo, double hi, double warp, int constant)
{
    int i, j, k;
    size_t N = (size_t)n * n * n;
    b->x = (double *)malloc(N * sizeof(double)); b->y = (double *)malloc(N * sizeof(double));
    b->z = (double *)malloc(N * sizeof(double)); b->s = (double *)malloc(N * sizeof(double));
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t v = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                double u = (double)i / (n - 1), w = (double)j / (n - 1), t = (double)k / (n - 1);
                /* a gently curved (curvilinear) patch */
                b->x[v] = lo + (hi - lo) * (u + warp * sin(3.14159 * w) * u * (1 - u));
                b->y[v] = lo + (hi - lo) * w;
                b->z[v] = lo + (hi - lo) * t;
                b->s[v] = constant ? 1.0 : field(b->x[v], b->y[v], b->z[v]);
            }
    memset(&b->g, 0, sizeof b->g);
    b->g.kind = DVR_GRID_CURVILINEAR; b->g.type = DVR_TYPE_FLOAT64;
    b->g.ni = b->g.nj = b->g.nk = n;
    b->g.x = b->x; b->g.y = b->y; b->g.z = b->z; b->g.scalar = b->s;
}

static void dblock_free(dblock *b) { free(b->x); free(b->y); free(b->z); free(b->s); }

static void test_refined_patch(void)
{
    static const dvr_tf_point tf[3] = { { 0.2, 0.1, 0.3, 1.0, 0.5 }, { 1.2, 0.2, 1.0, 0.3, 2.0 }, { 2.4, 1.0, 0.3, 0.1, 4.0 } };
    static const dvr_tf_point tf1[1] = { { 1, 0.5, 0.5, 0.5, 2.0 } };
    int constant, r;
    for (constant = 1; constant >= 0; constant--) {
        dblock coarse, patch, fine;
        dvr_grid both[2];
        dvr_scene *sc, *sb, *sf;
        cube_block(&coarse, 9, 0, 1, 0, constant);
        cube_block(&patch, 17, 0.3, 0.65, 0.15, constant);
        cube_block(&fine, 33, 0, 1, 0, constant);
        both[0] = coarse.g; both[1] = patch.g;
        sc = scene_of(&coarse.g, 1);
        sb = scene_of(both, 2);
        sf = scene_of(&fine.g, 1);
        for (r = 0; r < 3; r++) {
            dvr_view v;
            float *ic, *ib, *iff;
            double m_bc, e_bc, m_fc, e_fc, m_fb, e_fb;
            memset(&v, 0, sizeof v);
            v.rotate[0] = 20.0 * r; v.rotate[1] = 35.0 - 10 * r;
            ic = render(sc, &v, constant ? tf1 : tf, constant ? 1 : 3, 64, 64);
            ib = render(sb, &v, constant ? tf1 : tf, constant ? 1 : 3, 64, 64);
            iff = render(sf, &v, constant ? tf1 : tf, constant ? 1 : 3, 64, 64);
            CHECK(ic && ib && iff);
            if (!ic || !ib || !iff) continue;
            diff(ib, ic, 64 * 64 * 4, &m_bc, &e_bc);
            diff(iff, ic, 64 * 64 * 4, &m_fc, &e_fc);
            diff(iff, ib, 64 * 64 * 4, &m_fb, &e_fb);
            if (constant) {
                /* no double counting: the patch adds polygons, not material */
                CHECK_MSG(m_bc <= 1e-5, "constant field: coarse + patch differs from coarse by %.3g", m_bc);
            } else {
                /* Both grids sample the same field; inside the patch the
                   segments are shorter and the values come from both grids,
                   so the image moves towards the finer sampling and by no
                   more than refining everywhere moves it: the RMSE to the
                   coarse image is at most that of the fine image, and the
                   RMSE to the fine image does not grow. */
                CHECK_MSG(e_bc <= e_fc, "view %d: coarse+patch moved the image by %.3g RMSE, "
                          "more than full refinement (%.3g)", r, e_bc, e_fc);
                CHECK_MSG(e_fb <= e_fc * 1.0001, "view %d: coarse+patch is farther from fine (%.3g) "
                          "than coarse is (%.3g)", r, e_fb, e_fc);
                CHECK(e_bc > 0);
                printf("refined patch, view %d: RMSE coarse+patch vs coarse %.2e, fine vs coarse %.2e, "
                       "fine vs coarse+patch %.2e\n", r, e_bc, e_fc, e_fb);
                CHECK_MSG(m_bc < 0.05, "view %d: max change %.3g", r, m_bc);
            }
            free(ic); free(ib); free(iff);
        }
        dvr_scene_destroy(sc); dvr_scene_destroy(sb); dvr_scene_destroy(sf);
        dblock_free(&coarse); dblock_free(&patch); dblock_free(&fine);
    }
}

int main(void)
{
    int t0 = test_checks();
    test_bluntfin_blocks();
    if (test_skipped == 0) CHECKS_RAN(t0, N_BLUNTFIN_CHECKS, "the blunt-fin overlap test");
    test_refined_patch();
    return test_summary();
}
