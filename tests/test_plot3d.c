/* test_plot3d.c - the Plot3D reader: the real files in shared/data (as
   described by shared/data/README.md), round trips through p3d_write.h in
   every variant, truncations, byte flips, absurd headers, and the derived
   functions against hand-computed values.

       cc -std=c99 -I. tests/test_plot3d.c -o test_plot3d -lm && ./test_plot3d

   Run from the repository root (the data is looked for in ../shared/data,
   or in $DVR_DATA). */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "test.h"
#include "p3d_write.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- helpers ------------------------------------------------------------ */

static double value_at(const void *a, dvr_type t, size_t i) { return dvr__read_real(a, t, i); }

static void range_of(const void *a, dvr_type t, size_t n, double *lo, double *hi)
{
    size_t i;
    *lo = HUGE_VAL;
    *hi = -HUGE_VAL;
    for (i = 0; i < n; i++) {
        double v = value_at(a, t, i);
        if (v < *lo) *lo = v;
        if (v > *hi) *hi = v;
    }
}

/* Half a unit of the last digit printed in s ("14.3622" -> 0.00005), plus
   a hair for the binary representation. */
static double printed_tolerance(const char *s)
{
    const char *dot = strchr(s, '.');
    double tol = 0.5;
    if (dot)
        for (dot++; *dot >= '0' && *dot <= '9'; dot++) tol /= 10;
    return tol * 1.0001;
}

/* Checks the range of array a against README's printed values lo and hi. */
#define CHECK_RANGE(a, t, n, lo, hi)                                               \
    do {                                                                           \
        double lo_, hi_;                                                           \
        range_of((a), (t), (n), &lo_, &hi_);                                       \
        CHECK_NEAR(lo_, atof(lo), printed_tolerance(lo));                          \
        CHECK_NEAR(hi_, atof(hi), printed_tolerance(hi));                          \
    } while (0)

/* Largest |a[i] - b[i]|. */
static double max_diff(const void *a, dvr_type ta, const void *b, dvr_type tb, size_t n)
{
    double m = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        double d = fabs(value_at(a, ta, i) - value_at(b, tb, i));
        if (!(d <= m)) m = d;   /* NaN propagates */
    }
    return m;
}

static int same_bits(const void *a, const void *b, dvr_type t, size_t n)
{
    return memcmp(a, b, n * (t == DVR_TYPE_FLOAT64 ? 8 : 4)) == 0;
}

static void plain_free(void *p, void *user)
{
    (void)user;
    free(p);
}

static const char *data_dir;      /* NULL: the real files are absent */
static char path_buf[1024];

static const char *data_path(const char *name)
{
    snprintf(path_buf, sizeof path_buf, "%s/%s", data_dir, name);
    return path_buf;
}

static dvr_plot3d *read_data(const char *name, dvr_plot3d_kind kind)
{
    dvr_plot3d *p = NULL;
    dvr_error err;
    dvr_result r = dvr_plot3d_read(data_path(name), kind, NULL, &p, &err);
    CHECK_MSG(r == DVR_OK, "%s: %s", name, err.message);
    return r == DVR_OK ? p : NULL;
}

static void check_format(const dvr_plot3d *p, int encoding, int big_endian, int multi,
                         int precision, int iblank, int overflow, size_t zeros)
{
    CHECK(p->format.encoding == encoding);
    CHECK(p->format.big_endian == big_endian);
    CHECK(p->format.multi_grid == multi);
    CHECK(p->format.precision == precision);
    CHECK(p->format.has_iblank == iblank);
    CHECK(p->format.overflow == overflow);
    CHECK(p->format.trailing_zero_bytes == zeros);
}

static void check_dims(const dvr_plot3d_block *b, int ni, int nj, int nk)
{
    CHECK(b->ni == ni && b->nj == nj && b->nk == nk);
    CHECK(b->point_count == (size_t)ni * nj * nk);
}

/* ---- the real files (shared/data/README.md) ------------------------------ */

static void test_bluntfin(void)
{
    dvr_plot3d *g = read_data("bluntfin/bluntfinxyz.bin", DVR_PLOT3D_XYZ);
    dvr_plot3d *q = read_data("bluntfin/bluntfinq.bin", DVR_PLOT3D_Q);
    dvr_error err;
    if (g) {
        const dvr_plot3d_block *b = &g->blocks[0];
        size_t n = b->point_count;
        CHECK(g->block_count == 1);
        check_format(g, DVR_P3D_C_BINARY, 1, 0, 4, 0, 0, 0);
        check_dims(b, 40, 32, 32);
        CHECK(b->type == DVR_TYPE_FLOAT32 && b->iblank == NULL);
        CHECK_RANGE(b->x, b->type, n, "-7.81575", "14.3622");
        CHECK_RANGE(b->y, b->type, n, "0", "8.32756");
        CHECK_RANGE(b->z, b->type, n, "0", "5.72425");
    }
    if (q) {
        const dvr_plot3d_block *b = &q->blocks[0];
        size_t n = b->point_count;
        const char *lo[5] = { "0.1926", "-2.1835", "-0.32525", "-3.7339", "0.76896" };
        const char *hi[5] = { "4.9775", "5.7903", "3.5454", "1.5029", "25.161" };
        int k;
        check_format(q, DVR_P3D_C_BINARY, 1, 0, 4, 0, 0, 484);   /* the 484 zero bytes */
        check_dims(b, 40, 32, 32);
        CHECK(b->nq == 5 && b->nqc == 0 && b->gamma == 0);
        CHECK(b->fsmach == (double)2.95f && b->alpha == 0 && b->re == 2.1e6 &&
              b->time == (double)1.3911f);
        for (k = 0; k < 5; k++)
            CHECK_RANGE((const char *)b->q + (size_t)k * n * 4, b->type, n, lo[k], hi[k]);
    }
    if (g && q) CHECK(dvr_plot3d_match(g, q, &err) == DVR_OK);
    dvr_plot3d_free(g);
    dvr_plot3d_free(q);
}

static void test_combustor(void)
{
    dvr_plot3d *g = read_data("combustor/combxyz.bin", DVR_PLOT3D_XYZ);
    dvr_plot3d *q = read_data("combustor/combq.bin", DVR_PLOT3D_Q);
    if (g) {
        const dvr_plot3d_block *b = &g->blocks[0];
        size_t n = b->point_count;
        check_format(g, DVR_P3D_C_BINARY, 1, 0, 4, 0, 0, 0);
        check_dims(b, 57, 33, 25);
        CHECK_RANGE(b->x, b->type, n, "0", "16.51");
        CHECK_RANGE(b->y, b->type, n, "-5.66214", "5.66214");
        CHECK_RANGE(b->z, b->type, n, "23.3312", "36.195");
    }
    if (q) {
        const dvr_plot3d_block *b = &q->blocks[0];
        size_t n = b->point_count;
        const char *lo[4] = { "0.197813", "-368.5", "-392.3", "-287.3" };
        const char *hi[4] = { "0.710419", "368.4", "380.3", "297.9" };
        double e_lo, e_hi;
        int k;
        check_format(q, DVR_P3D_C_BINARY, 1, 0, 4, 0, 0, 0);
        check_dims(b, 57, 33, 25);
        CHECK(b->fsmach == 0 && b->alpha == 0 && b->re == 0 && b->time == 0);
        for (k = 0; k < 4; k++)
            CHECK_RANGE((const char *)b->q + (size_t)k * n * 4, b->type, n, lo[k], hi[k]);
        range_of((const char *)b->q + 4 * n * 4, b->type, n, &e_lo, &e_hi);
        CHECK(e_lo == 0 && e_hi == 0);                 /* q5 identically 0 */
    }
    dvr_plot3d_free(g);
    dvr_plot3d_free(q);
}

static void test_oxygen_post(void)
{
    dvr_plot3d *g = read_data("oxygen_post/postxyz.bin", DVR_PLOT3D_XYZ);
    dvr_plot3d *q = read_data("oxygen_post/postq.bin", DVR_PLOT3D_Q);
    if (g) {
        const dvr_plot3d_block *b = &g->blocks[0];
        size_t n = b->point_count, i, ones = 0, minus = 0, other = 0, off_plane = 0, seam = 0;
        check_format(g, DVR_P3D_C_BINARY, 1, 0, 4, 1, 0, 0);
        check_dims(b, 38, 76, 38);
        CHECK_RANGE(b->x, b->type, n, "-14.9868", "15");
        CHECK_RANGE(b->y, b->type, n, "-14.9967", "14.9967");
        CHECK_RANGE(b->z, b->type, n, "0", "4.82053");
        CHECK(b->iblank != NULL);
        if (b->iblank) {
            for (i = 0; i < n; i++) {
                int j = (int)(i / 38 % 76);
                int v = b->iblank[i];
                if (v == 1) ones++;
                else if (v == -1) minus++;
                else other++;
                if (v == -1 && j != 0 && j != 74 && j != 75) off_plane++;
            }
            CHECK(ones == 105412);
            CHECK(minus == 4332);
            CHECK(other == 0);                  /* no 0s */
            CHECK(off_plane == 0);              /* the -1s lie on j = 0, 74, 75 */
        }
        /* i radial: r = 0.5 at i = 0, 15 at i = 37; j = 0 and j = 75 coincide */
        for (i = 0; i < n; i += 38) {
            double x0 = value_at(b->x, b->type, i), y0 = value_at(b->y, b->type, i);
            double x1 = value_at(b->x, b->type, i + 37), y1 = value_at(b->y, b->type, i + 37);
            if (fabs(sqrt(x0 * x0 + y0 * y0) - 0.5) > 1e-4 ||
                fabs(sqrt(x1 * x1 + y1 * y1) - 15.0) > 1e-3)
                seam++;
        }
        CHECK(seam == 0);
        seam = 0;
        for (i = 0; i < n; i++) {
            size_t ii = i % 38, j = i / 38 % 76, k = i / (38 * 76);
            size_t i75 = ii + 38 * (75 + 76 * k);
            if (j == 0 && (value_at(b->x, b->type, i) != value_at(b->x, b->type, i75) ||
                           value_at(b->y, b->type, i) != value_at(b->y, b->type, i75) ||
                           value_at(b->z, b->type, i) != value_at(b->z, b->type, i75)))
                seam++;
        }
        CHECK(seam == 0);
    }
    if (q) {
        const dvr_plot3d_block *b = &q->blocks[0];
        size_t n = b->point_count;
        const char *lo[4] = { "-0.2150", "-0.6756", "-0.4243", "-0.5415" };
        const char *hi[4] = { "1.3618", "0.6854", "0.3054", "4.3958" };
        double r_lo, r_hi;
        int k;
        check_format(q, DVR_P3D_C_BINARY, 1, 0, 4, 0, 0, 0);
        check_dims(b, 38, 76, 38);
        CHECK(b->fsmach == 1 && b->alpha == 1 && b->re == 1000 && b->time == 46);
        range_of(b->q, b->type, n, &r_lo, &r_hi);
        CHECK(r_lo == 1.0 && r_hi == 1.0);             /* density 1 everywhere */
        for (k = 0; k < 4; k++)
            CHECK_RANGE((const char *)b->q + (size_t)(k + 1) * n * 4, b->type, n, lo[k], hi[k]);
    }
    dvr_plot3d_free(g);
    dvr_plot3d_free(q);
}

/* The multi-block blunt fin in five encodings, compared with each other. */
static void test_multiblock(void)
{
    const char *dir = "plot3d_multiblock_bluntfin/";
    char name[128];
    dvr_plot3d *xf, *xc, *xa, *qf, *qc, *qo, *qa, *ff, *p = NULL;
    dvr_error err;
    int b, k;
#define MB(file, kind) (snprintf(name, sizeof name, "%s%s", dir, file), read_data(name, kind))
    xf = MB("multi-bin.xyz", DVR_PLOT3D_XYZ);
    xc = MB("multi-bin-C.xyz", DVR_PLOT3D_XYZ);
    xa = MB("multi-ascii.xyz", DVR_PLOT3D_XYZ);
    qf = MB("multi-bin.q", DVR_PLOT3D_Q);
    qc = MB("multi-bin-C.q", DVR_PLOT3D_Q);
    qo = MB("multi-bin-oflow.q", DVR_PLOT3D_Q);
    qa = MB("multi-ascii.q", DVR_PLOT3D_Q);
    ff = MB("multi-bin.f", DVR_PLOT3D_FUNCTION);
#undef MB
    if (xf) check_format(xf, DVR_P3D_FORTRAN4, 0, 1, 8, 0, 0, 0);
    if (xc) check_format(xc, DVR_P3D_C_BINARY, 0, 1, 8, 0, 0, 0);
    if (xa) check_format(xa, DVR_P3D_ASCII, 0, 1, 8, 0, 0, 0);
    if (qf) check_format(qf, DVR_P3D_FORTRAN4, 0, 1, 8, 0, 0, 0);
    if (qc) check_format(qc, DVR_P3D_C_BINARY, 0, 1, 8, 0, 0, 0);
    if (qo) check_format(qo, DVR_P3D_FORTRAN4, 0, 1, 8, 0, 1, 0);
    if (qa) check_format(qa, DVR_P3D_ASCII, 0, 1, 8, 0, 0, 0);
    if (ff) check_format(ff, DVR_P3D_FORTRAN4, 0, 1, 8, 0, 0, 0);
    if (xf && xc && xa && qf && qc && qo && qa && ff) {
        dvr_plot3d *all[8];
        all[0] = xf; all[1] = xc; all[2] = xa; all[3] = qf;
        all[4] = qc; all[5] = qo; all[6] = qa; all[7] = ff;
        for (k = 0; k < 8; k++) {
            CHECK(all[k]->block_count == 2);
            for (b = 0; b < all[k]->block_count; b++) check_dims(&all[k]->blocks[b], 8, 12, 12);
            if (k > 0) CHECK(dvr_plot3d_match(xf, all[k], &err) == DVR_OK);
        }
        for (b = 0; b < 2; b++) {
            const dvr_plot3d_block *F = &xf->blocks[b], *C = &xc->blocks[b], *A = &xa->blocks[b];
            const dvr_plot3d_block *QF = &qf->blocks[b], *QC = &qc->blocks[b];
            const dvr_plot3d_block *QO = &qo->blocks[b], *QA = &qa->blocks[b];
            const dvr_plot3d_block *FF = &ff->blocks[b];
            size_t n = F->point_count;
            double lo, hi;
            /* grids: Fortran = C exactly, ASCII to its 6 printed decimals */
            CHECK(F->type == DVR_TYPE_FLOAT64 && C->type == DVR_TYPE_FLOAT64);
            CHECK(same_bits(F->x, C->x, F->type, n) && same_bits(F->y, C->y, F->type, n) &&
                  same_bits(F->z, C->z, F->type, n));
            CHECK(max_diff(F->x, F->type, A->x, A->type, n) <= 5.01e-7);
            CHECK(max_diff(F->y, F->type, A->y, A->type, n) <= 5.01e-7);
            CHECK(max_diff(F->z, F->type, A->z, A->type, n) <= 5.01e-7);
            CHECK(F->iblank == NULL && C->iblank == NULL && A->iblank == NULL);
            if (b == 0) CHECK_RANGE(F->x, F->type, n, "-7.8157", "0.4439");
            else CHECK_RANGE(F->x, F->type, n, "-1.0023", "14.3622");
            CHECK_RANGE(F->z, F->type, n, "0", "5.7243");
            /* README: "both cover y [0, ~8.3]"; in fact grid 0 has y in [0, 8.1890]
               and grid 1 in [0.4968, 8.3276] */
            range_of(F->y, F->type, n, &lo, &hi);
            if (b == 0) CHECK(lo == 0 && fabs(hi - 8.3) < 0.15);
            else CHECK(fabs(lo - 0.4968) < 1e-4 && fabs(hi - 8.3) < 0.05);
            /* solutions: Fortran = C = OVERFLOW exactly, ASCII to 6 decimals */
            CHECK(same_bits(QF->q, QC->q, QF->type, 5 * n));
            CHECK(same_bits(QF->q, QO->q, QF->type, 5 * n));
            CHECK(max_diff(QF->q, QF->type, QA->q, QA->type, 5 * n) <= 5.01e-7);
            CHECK(QO->nq == 5 && QO->nqc == 0 && QO->gamma == 0);   /* GAMINF is 0 */
            for (k = 0; k < 3; k++) {
                const dvr_plot3d_block *Q = k == 0 ? QF : k == 1 ? QC : QO;
                CHECK(Q->fsmach == 2.950000047683716 && Q->alpha == 0.0 && Q->re == 2100000.0 &&
                      Q->time == 1.3911000490188599);
            }
            CHECK(QA->fsmach == 2.95 && QA->alpha == 0 && QA->re == 2.1e6 && QA->time == 1.3911);
            if (b == 0) {
                CHECK_RANGE(QF->q, QF->type, n, "0.2904", "4.8283");
                CHECK_RANGE((const double *)QF->q + n, QF->type, n, "-2.0956", "5.0795");
                CHECK_RANGE((const double *)QF->q + 4 * n, QF->type, n, "1.1071", "24.0777");
            } else {
                CHECK_RANGE(QF->q, QF->type, n, "0.1990", "3.1799");
                CHECK_RANGE((const double *)QF->q + n, QF->type, n, "-0.0215", "5.6949");
                CHECK_RANGE((const double *)QF->q + 4 * n, QF->type, n, "0.7886", "17.232");
            }
            /* the function file: f1 = q1, f2 = q5 */
            CHECK(FF->nvar == 2);
            CHECK(same_bits(FF->f, QF->q, FF->type, n));
            CHECK(same_bits((const double *)FF->f + n, (const double *)QF->q + 4 * n, FF->type, n));
        }
    }
    /* the 2D files are recognised and refused */
    snprintf(name, sizeof name, "%smulti-bin-2D.xyz", dir);
    CHECK(dvr_plot3d_read(data_path(name), DVR_PLOT3D_XYZ, NULL, &p, &err) ==
          DVR_ERROR_UNSUPPORTED);
    CHECK(p == NULL && strstr(err.message, "2D") != NULL);
    snprintf(name, sizeof name, "%smulti-bin-2D.q", dir);
    CHECK(dvr_plot3d_read(data_path(name), DVR_PLOT3D_Q, NULL, &p, &err) ==
          DVR_ERROR_UNSUPPORTED);
    CHECK(p == NULL && strstr(err.message, "2D") != NULL);
    /* the JSON meta-file is no Plot3D file */
    snprintf(name, sizeof name, "%smulti.p3d", dir);
    CHECK(dvr_plot3d_read(data_path(name), DVR_PLOT3D_XYZ, NULL, &p, &err) == DVR_ERROR_FORMAT);
    CHECK(p == NULL && err.message[0] != '\0');
    /* a grid read as a Q file, and blocks that do not match */
    if (xf && qf) {
        snprintf(name, sizeof name, "%smulti-bin.xyz", dir);
        CHECK(dvr_plot3d_read(data_path(name), DVR_PLOT3D_Q, NULL, &p, &err) == DVR_ERROR_FORMAT);
        xf->blocks[1].nk = 11;
        CHECK(dvr_plot3d_match(xf, qf, &err) == DVR_ERROR_FORMAT && strstr(err.message, "block 2"));
        xf->blocks[1].nk = 12;
    }
    dvr_plot3d_free(xf);
    dvr_plot3d_free(xc);
    dvr_plot3d_free(xa);
    dvr_plot3d_free(qf);
    dvr_plot3d_free(qc);
    dvr_plot3d_free(qo);
    dvr_plot3d_free(qa);
    dvr_plot3d_free(ff);
}

/* The checks on the real files (the SKIP count when they are absent). */
#define N_REAL_FILE_CHECKS 296

static void test_real_files(void)
{
    FILE *fp;
    char probe[1024];
    int t0 = test_checks();
    data_dir = test_data_dir();
    snprintf(probe, sizeof probe, "%s/bluntfin/bluntfinxyz.bin", data_dir);
    fp = fopen(probe, "rb");
    if (!fp) {
        snprintf(probe, sizeof probe, "the real Plot3D files are not in %s (run from the "
                 "repository root, or set DVR_DATA)", data_dir);
        SKIP(N_REAL_FILE_CHECKS, probe);
        data_dir = NULL;
        return;
    }
    fclose(fp);
    test_bluntfin();
    test_combustor();
    test_oxygen_post();
    test_multiblock();
    CHECKS_RAN(t0, N_REAL_FILE_CHECKS, "the real files");
}

/* ---- synthetic data, written by p3d_write.h ------------------------------ */

/* The checks of reading a synthetic file through the file system. */
#define N_FILE_CHECKS 8

/* Two blocks, 3x4x5 and 2x3x2, with values of all magnitudes, some runs of
   equal values (for r*value), IBLANK values 1, 0, -2, 2. */
typedef struct synth {
    p3dw_block b[2];
    double coords[2][3][60];
    int iblank[2][60];
    double q[2][6 * 60];
    double f[2][3 * 60];
} synth;

static synth S;
static uint32_t rng_state = 12345u;

static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

static double rng_value(void)
{
    static const double scale[7] = { 1e-3, 1e-2, 0.1, 1, 10, 100, 1e4 };
    return ((double)(rng() % 1000003) / 1000003.0 - 0.4) * scale[rng() % 7];
}

static void synth_init(void)
{
    int b, i, k;
    memset(&S, 0, sizeof S);
    for (b = 0; b < 2; b++) {
        p3dw_block *w = &S.b[b];
        int n = b == 0 ? 60 : 12;
        w->ni = b == 0 ? 3 : 2;
        w->nj = b == 0 ? 4 : 3;
        w->nk = b == 0 ? 5 : 2;
        for (k = 0; k < 3; k++)
            for (i = 0; i < n; i++) S.coords[b][k][i] = rng_value();
        for (i = 0; i < 10; i++) S.coords[b][2][i] = 1.5;          /* a run */
        for (i = 0; i < n; i++) S.iblank[b][i] = i % 7 == 3 ? 0 : i % 11 == 5 ? -2 : i == 7 ? 2 : 1;
        for (i = 0; i < 6 * n; i++) S.q[b][i] = rng_value();
        for (i = 0; i < n; i++) S.q[b][i] = 0.5 + fabs(S.q[b][i]);    /* rho > 0 */
        for (i = 0; i < n; i++) S.q[b][5 * n + i] = 1.2 + 0.1 * (i % 3);  /* q6: gamma */
        for (i = 0; i < 3 * n; i++) S.f[b][i] = i < 8 ? 0.0 : rng_value();
        w->x = S.coords[b][0];
        w->y = S.coords[b][1];
        w->z = S.coords[b][2];
        w->iblank = S.iblank[b];
        w->fsmach = 0.75 + b;
        w->alpha = -2.5;
        w->re = 1.25e6;
        w->time = 3.0 + b;
        w->gaminf = 1.4;
        w->q = S.q[b];
        w->nvar = 3;
        w->f = S.f[b];
    }
}

/* Values equal to what was written: bit for bit in double; as floats for
   single precision (ASCII single precision: 9 digits, which round-trip a
   float exactly). */
static size_t mismatches(const void *got, dvr_type t, const double *src, size_t n, int prec)
{
    size_t i, bad = 0;
    for (i = 0; i < n; i++) {
        double v = value_at(got, t, i);
        if (prec == 4 ? (float)v != (float)src[i] : v != src[i]) bad++;
    }
    return bad;
}

static size_t block_points(const p3dw_block *w) { return (size_t)w->ni * w->nj * w->nk; }

/* Writes the synthetic blocks with layout l as a file of this kind. */
static int synth_write(p3dw_buf *buf, const p3dw_layout *l, dvr_plot3d_kind kind)
{
    int nb = l->multi_grid ? 2 : 1, b;
    for (b = 0; b < 2; b++) {
        S.b[b].nq = l->overflow ? 6 : 5;
        S.b[b].nqc = l->overflow ? 1 : 0;
    }
    if (kind == DVR_PLOT3D_XYZ) return p3dw_xyz(buf, l, S.b, nb);
    if (kind == DVR_PLOT3D_Q) return p3dw_q(buf, l, S.b, nb);
    return p3dw_function(buf, l, S.b, nb);
}

/* Checks p against the synthetic data written with l. */
static void check_synth(const dvr_plot3d *p, const p3dw_layout *l, dvr_plot3d_kind kind,
                        const char *label)
{
    int nb = l->multi_grid ? 2 : 1, b;
    int prec = l->precision == 8 ? 8 : 4;
    size_t bad = 0;
    CHECK_MSG(p->kind == kind && p->block_count == nb, "%s", label);
    CHECK_MSG(p->format.encoding == l->encoding && p->format.multi_grid == l->multi_grid &&
              p->format.big_endian == (l->encoding == P3DW_ASCII ? 0 : l->big_endian) &&
              p->format.precision == (l->encoding == P3DW_ASCII ? 8 : prec) &&
              p->format.has_iblank == (kind == DVR_PLOT3D_XYZ && l->iblank) &&
              p->format.overflow == (kind == DVR_PLOT3D_Q && l->overflow) &&
              p->format.trailing_zero_bytes == 0,
              "%s: detected encoding %d be %d multi %d precision %d iblank %d overflow %d", label,
              p->format.encoding, p->format.big_endian, p->format.multi_grid,
              p->format.precision, p->format.has_iblank, p->format.overflow);
    if (p->block_count != nb) return;
    for (b = 0; b < nb; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        const p3dw_block *w = &S.b[b];
        size_t n = block_points(w), i;
        CHECK_MSG(k->ni == w->ni && k->nj == w->nj && k->nk == w->nk && k->point_count == n,
                  "%s: block %d dims", label, b);
        if (k->point_count != n) continue;
        if (kind == DVR_PLOT3D_XYZ) {
            bad += mismatches(k->x, k->type, w->x, n, prec);
            bad += mismatches(k->y, k->type, w->y, n, prec);
            bad += mismatches(k->z, k->type, w->z, n, prec);
            if (l->iblank) {
                CHECK_MSG(k->iblank != NULL, "%s", label);
                for (i = 0; k->iblank && i < n; i++) bad += k->iblank[i] != w->iblank[i];
            } else {
                CHECK_MSG(k->iblank == NULL, "%s", label);
            }
        } else if (kind == DVR_PLOT3D_Q) {
            double fs[4];
            fs[0] = w->fsmach; fs[1] = w->alpha; fs[2] = w->re; fs[3] = w->time;
            CHECK_MSG(k->nq == w->nq && k->nqc == w->nqc, "%s: nq %d nqc %d", label, k->nq,
                      k->nqc);
            CHECK_MSG(k->gamma == (l->overflow ? (prec == 4 ? (double)1.4f : 1.4) : 0.0),
                      "%s: gamma %g", label, k->gamma);
            bad += mismatches(&k->fsmach, DVR_TYPE_FLOAT64, fs, 1, prec);
            bad += mismatches(&k->alpha, DVR_TYPE_FLOAT64, fs + 1, 1, prec);
            bad += mismatches(&k->re, DVR_TYPE_FLOAT64, fs + 2, 1, prec);
            bad += mismatches(&k->time, DVR_TYPE_FLOAT64, fs + 3, 1, prec);
            if (k->nq == w->nq) bad += mismatches(k->q, k->type, w->q, n * (size_t)w->nq, prec);
        } else {
            CHECK_MSG(k->nvar == 3, "%s", label);
            if (k->nvar == 3) bad += mismatches(k->f, k->type, w->f, 3 * n, prec);
        }
    }
    CHECK_MSG(bad == 0, "%s: %zu values differ", label, bad);
}

static void describe_layout(const p3dw_layout *l, dvr_plot3d_kind kind, char *s, size_t n)
{
    snprintf(s, n, "%s enc %d be %d multi %d prec %d iblank %d overflow %d sub %zu "
             "ascii r%d d%d c%d", kind == DVR_PLOT3D_XYZ ? "XYZ" : kind == DVR_PLOT3D_Q ? "Q" : "F",
             l->encoding, l->big_endian, l->multi_grid, l->precision, l->iblank, l->overflow,
             l->max_subrecord, l->ascii_repeats, l->ascii_d, l->ascii_commas);
}

/* Whether x lies in p's file mapping. */
static int in_mapping(const dvr_plot3d *p, const void *x)
{
    const char *m = (const char *)p->mapping, *a = (const char *)x;
    return m && a >= m && a < m + p->mapping_size;
}

static size_t mapped_files, mapped_arrays;     /* what mapped_read saw */

/* The file as dvr_plot3d_read reads it from disk: mapped, with arrays in the mapping where the
   file is binary in this machine's byte order and aligned (with the default allocator); the same
   values as parsed from memory either way; an array written to leaves the file as it was (copy on
   write); a file in the other byte order keeps no mapping. */
static void mapped_read(const void *data, size_t size, const p3dw_layout *l, dvr_plot3d_kind kind,
                        const char *label)
{
    char path[] = "/tmp/dvr_p3d_XXXXXX";
    int fd = mkstemp(path);
    FILE *fp = fd >= 0 ? fdopen(fd, "wb") : NULL;
    dvr_plot3d *p = NULL;
    dvr_error err;
    const uint16_t one = 1;
    int native = l->encoding != P3DW_ASCII && l->big_endian == !*(const unsigned char *)&one;
    if (!fp || fwrite(data, 1, size, fp) != size) {
        CHECK_MSG(0, "%s: cannot write %s", label, path);
        if (fp) fclose(fp);
        remove(path);
        return;
    }
    fclose(fp);
    dvr_result r = dvr_plot3d_read(path, kind, NULL, &p, &err);
    CHECK_MSG(r == DVR_OK, "%s, from a file: %s", label, err.message);
    if (r == DVR_OK) {
        check_synth(p, l, kind, label);
        size_t in = 0;
        for (int b = 0; b < p->block_count; b++) {
            const dvr_plot3d_block *k = &p->blocks[b];
            in += in_mapping(p, k->x) + in_mapping(p, k->y) + in_mapping(p, k->z) + in_mapping(p, k->iblank)
                  + in_mapping(p, k->q) + in_mapping(p, k->f);
        }
        CHECK_MSG(native || (!p->mapping && !in), "%s: not in this byte order, yet %zu arrays mapped", label, in);
        mapped_files += p->mapping != NULL;
        mapped_arrays += in;
        void *arr = kind == DVR_PLOT3D_XYZ ? p->blocks[0].x : kind == DVR_PLOT3D_Q ? p->blocks[0].q : p->blocks[0].f;
        if (in_mapping(p, arr)) {                    /* copy on write: the file stays */
            dvr_plot3d *again = NULL;
            if (p->blocks[0].type == DVR_TYPE_FLOAT32) ((float *)arr)[0] += 1;
            else ((double *)arr)[0] += 1;
            CHECK(dvr_plot3d_read(path, kind, NULL, &again, &err) == DVR_OK);
            if (again) check_synth(again, l, kind, label);
            dvr_plot3d_free(again);
        }
    }
    dvr_plot3d_free(p);
    remove(path);
}

/* One file: written, read back with detection, and again with every
   property forced; then from a file. */
static void roundtrip(const p3dw_layout *l, dvr_plot3d_kind kind)
{
    p3dw_buf buf = { NULL, 0, 0, 0 };
    dvr_plot3d *p = NULL;
    dvr_plot3d_options o;
    dvr_error err;
    dvr_result r;
    char label[200];
    void *copy;
    describe_layout(l, kind, label, sizeof label);
    if (!synth_write(&buf, l, kind)) {
        CHECK_MSG(0, "%s: writer failed", label);
        p3dw_free(&buf);
        return;
    }
    copy = malloc(buf.size);                 /* exactly the file: ASan sees over-reads */
    memcpy(copy, buf.data, buf.size);
    r = dvr_plot3d_parse(copy, buf.size, kind, NULL, &p, &err);
    CHECK_MSG(r == DVR_OK, "%s: %s", label, err.message);
    if (r == DVR_OK) check_synth(p, l, kind, label);
    dvr_plot3d_free(p);

    memset(&o, 0, sizeof o);
    o.encoding = l->encoding;
    o.byte_order = l->encoding == P3DW_ASCII ? 0 : l->big_endian ? DVR_P3D_BIG_ENDIAN
                                                                 : DVR_P3D_LITTLE_ENDIAN;
    o.multi_grid = l->multi_grid ? DVR_P3D_YES : DVR_P3D_NO;
    o.dimensions = 3;
    o.precision = l->encoding == P3DW_ASCII ? 8 : l->precision;
    o.iblank = l->iblank ? DVR_P3D_YES : DVR_P3D_NO;
    o.overflow = l->overflow ? DVR_P3D_YES : DVR_P3D_NO;
    r = dvr_plot3d_parse(copy, buf.size, kind, &o, &p, &err);
    CHECK_MSG(r == DVR_OK, "%s, forced: %s", label, err.message);
    if (r == DVR_OK) check_synth(p, l, kind, label);
    dvr_plot3d_free(p);
    mapped_read(copy, buf.size, l, kind, label);
    free(copy);
    p3dw_free(&buf);
}

static void test_roundtrips(void)
{
    int enc, be, multi, prec, sub, kind, flavour;
    mapped_files = mapped_arrays = 0;
    for (enc = P3DW_C_BINARY; enc <= P3DW_ASCII; enc++)
        for (be = 0; be <= (enc == P3DW_ASCII ? 0 : 1); be++)
            for (multi = 0; multi <= 1; multi++)
                for (prec = 4; prec <= 8; prec += 4)
                    for (sub = 0; sub <= (enc == P3DW_FORTRAN4 || enc == P3DW_FORTRAN8); sub++)
                        for (flavour = 0; flavour < (enc == P3DW_ASCII ? 4 : 1); flavour++)
                            for (kind = 0; kind < 5; kind++) {
                                /* kind: XYZ, XYZ+IBLANK, Q, Q OVERFLOW, function */
                                p3dw_layout l;
                                int fortran = enc == P3DW_FORTRAN4 || enc == P3DW_FORTRAN8;
                                if (kind == 3 && !fortran) continue;
                                memset(&l, 0, sizeof l);
                                l.encoding = enc;
                                l.big_endian = be;
                                l.multi_grid = multi;
                                l.precision = prec;
                                l.iblank = kind == 1;
                                l.overflow = kind == 3;
                                l.max_subrecord = sub ? 13 : 0;   /* values straddle subrecords */
                                l.ascii_repeats = flavour >= 1;
                                l.ascii_d = flavour >= 2;
                                l.ascii_commas = flavour == 3;
                                l.ascii_per_line = flavour == 3 ? 3 : 0;
                                roundtrip(&l, kind <= 1 ? DVR_PLOT3D_XYZ
                                              : kind <= 3 ? DVR_PLOT3D_Q : DVR_PLOT3D_FUNCTION);
                            }
#if defined(__unix__) && !defined(DVR_IO_NO_MMAP)
    /* the C-binary and Fortran files in this byte order, float or double, XYZ, Q and functions: many
       arrays land aligned in one subrecord */
    CHECK_MSG(mapped_files > 20 && mapped_arrays > 100, "mapped reads: %zu files kept a mapping, %zu arrays in them",
              mapped_files, mapped_arrays);
    printf("mapped reads: %zu files kept their mapping, %zu arrays in it\n", mapped_files, mapped_arrays);
#endif
}

/* Zero padding, exact fits preferred, ambiguity, options. */
static void test_detection_rules(void)
{
    p3dw_layout l;
    p3dw_buf buf = { NULL, 0, 0, 0 };
    dvr_plot3d *p = NULL;
    dvr_plot3d_options o;
    dvr_error err;
    dvr_result r;
    static const unsigned char zeros[100] = { 0 };
    int enc, i;

    /* zero padding after C-binary and Fortran files: accepted and counted */
    for (enc = P3DW_C_BINARY; enc <= P3DW_FORTRAN8; enc++) {
        memset(&l, 0, sizeof l);
        l.encoding = enc;
        l.big_endian = 1;
        l.multi_grid = enc != P3DW_C_BINARY;
        l.precision = 4;
        buf.size = 0;
        p3dw_q(&buf, &l, S.b, l.multi_grid ? 2 : 1);
        p3dw_put(&buf, zeros, sizeof zeros);
        r = dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_Q, NULL, &p, &err);
        CHECK_MSG(r == DVR_OK, "padded, encoding %d: %s", enc, err.message);
        if (r == DVR_OK) {
            CHECK(p->format.trailing_zero_bytes == 100);
            CHECK(mismatches(p->blocks[0].q, p->blocks[0].type, S.b[0].q, 5 * 60, 4) == 0);
        }
        dvr_plot3d_free(p);
    }
    /* 2D files in every encoding: recognised, refused */
    for (enc = P3DW_C_BINARY; enc <= P3DW_ASCII; enc++) {
        for (i = 0; i < 3; i++) {
            dvr_plot3d_kind kind = (dvr_plot3d_kind)i;
            p3dw_buf b2 = { NULL, 0, 0, 0 };
            memset(&l, 0, sizeof l);
            l.encoding = enc;
            l.multi_grid = 1;
            l.nd = 2;
            l.precision = 8;
            l.big_endian = enc == P3DW_FORTRAN8;
            S.b[0].nq = S.b[1].nq = 4;
            if (kind == DVR_PLOT3D_XYZ) p3dw_xyz(&b2, &l, S.b, 2);
            else if (kind == DVR_PLOT3D_Q) p3dw_q(&b2, &l, S.b, 2);
            else p3dw_function(&b2, &l, S.b, 2);
            r = dvr_plot3d_parse(b2.data, b2.size, kind, NULL, &p, &err);
            CHECK_MSG(r == DVR_ERROR_UNSUPPORTED && p == NULL && strstr(err.message, "2D"),
                      "2D, encoding %d, kind %d: %s", enc, i, err.message);
            p3dw_free(&b2);
        }
    }

    /* padding that is not zero is an error that says so */
    buf.data[buf.size - 1] = 7;
    r = dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_Q, NULL, &p, &err);
    CHECK(r == DVR_ERROR_FORMAT && p == NULL && strstr(err.message, "not zero padding"));

    /* an IBLANK of all zeros: the exact fit (IBLANK) beats the padded one */
    {
        int zero_iblank[60] = { 0 };
        p3dw_block w = S.b[0];
        w.iblank = zero_iblank;
        memset(&l, 0, sizeof l);
        l.encoding = P3DW_C_BINARY;
        l.precision = 8;
        l.iblank = 1;
        buf.size = 0;
        p3dw_xyz(&buf, &l, &w, 1);
        r = dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, NULL, &p, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (r == DVR_OK)
            CHECK(p->format.has_iblank == 1 && p->format.trailing_zero_bytes == 0 &&
                  p->blocks[0].iblank && p->blocks[0].iblank[59] == 0);
        dvr_plot3d_free(p);
    }

    /* ambiguity: int32 LE 1 1 1 1 then three floats is a single grid with
       IBLANK, a one-block multi-grid without, and a 2D double grid */
    {
        unsigned char amb[28];
        float xyz[3] = { 0.5f, 1.5f, 2.5f };
        for (i = 0; i < 4; i++) {
            amb[4 * i] = 1;
            amb[4 * i + 1] = amb[4 * i + 2] = amb[4 * i + 3] = 0;
        }
        for (i = 0; i < 3; i++) {
            uint32_t u;
            memcpy(&u, &xyz[i], 4);
            amb[16 + 4 * i] = (unsigned char)u;
            amb[17 + 4 * i] = (unsigned char)(u >> 8);
            amb[18 + 4 * i] = (unsigned char)(u >> 16);
            amb[19 + 4 * i] = (unsigned char)(u >> 24);
        }
        r = dvr_plot3d_parse(amb, sizeof amb, DVR_PLOT3D_XYZ, NULL, &p, &err);
        CHECK(r == DVR_ERROR_FORMAT && p == NULL && strstr(err.message, "layouts fit") &&
              strstr(err.message, "(1)") && strstr(err.message, "(2)"));
        memset(&o, 0, sizeof o);
        o.multi_grid = DVR_P3D_YES;
        o.dimensions = 3;
        r = dvr_plot3d_parse(amb, sizeof amb, DVR_PLOT3D_XYZ, &o, &p, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (r == DVR_OK)
            CHECK(p->format.multi_grid && !p->format.has_iblank &&
                  ((float *)p->blocks[0].z)[0] == 2.5f);
        dvr_plot3d_free(p);
        o.multi_grid = DVR_P3D_NO;
        r = dvr_plot3d_parse(amb, sizeof amb, DVR_PLOT3D_XYZ, &o, &p, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (r == DVR_OK)
            CHECK(!p->format.multi_grid && p->format.has_iblank && p->blocks[0].iblank &&
                  p->blocks[0].iblank[0] == 1075838976 /* the bits of 2.5f */);
        dvr_plot3d_free(p);
    }
    /* the same ambiguity in ASCII */
    {
        const char *t = "1 1 1 1\n5.5 6.5 7\n";
        r = dvr_plot3d_parse(t, strlen(t), DVR_PLOT3D_XYZ, NULL, &p, &err);
        CHECK(r == DVR_ERROR_FORMAT && strstr(err.message, "multi_grid"));
        memset(&o, 0, sizeof o);
        o.multi_grid = DVR_P3D_NO;
        r = dvr_plot3d_parse(t, strlen(t), DVR_PLOT3D_XYZ, &o, &p, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (r == DVR_OK)
            CHECK(p->format.has_iblank && p->blocks[0].iblank[0] == 7 &&
                  ((double *)p->blocks[0].x)[0] == 1.0 && ((double *)p->blocks[0].z)[0] == 6.5);
        dvr_plot3d_free(p);
        /* IBLANK must be an integer */
        r = dvr_plot3d_parse("1 1 1 1\n5.5 6.5 7.5\n", 20, DVR_PLOT3D_XYZ, &o, &p, &err);
        CHECK(r == DVR_ERROR_FORMAT);
        o.iblank = DVR_P3D_YES;
        r = dvr_plot3d_parse("1 1 1 1\n5.5 6.5 7.5\n", 20, DVR_PLOT3D_XYZ, &o, &p, &err);
        CHECK(r == DVR_ERROR_FORMAT && strstr(err.message, "integer"));
        o.iblank = 0;
        /* precision 4 makes float arrays */
        o.precision = 4;
        r = dvr_plot3d_parse(t, strlen(t), DVR_PLOT3D_XYZ, &o, &p, &err);
        CHECK(r == DVR_OK && p->blocks[0].type == DVR_TYPE_FLOAT32 && p->format.precision == 4);
        dvr_plot3d_free(p);
    }
    /* ASCII syntax: commas, repeats, D exponents, Fortran's 1.0-100 */
    {
        const char *t = "1,1, 2\n 1.0D+00, 2*2.5d0 ,3.0-1,\n 1E1 -2.5e-1\n";
        r = dvr_plot3d_parse(t, strlen(t), DVR_PLOT3D_XYZ, NULL, &p, &err);
        CHECK_MSG(r == DVR_OK, "%s", err.message);
        if (r == DVR_OK) {
            const double *x = (const double *)p->blocks[0].x, *y = (const double *)p->blocks[0].y;
            const double *z = (const double *)p->blocks[0].z;
            CHECK(p->blocks[0].ni == 1 && p->blocks[0].nj == 1 && p->blocks[0].nk == 2);
            CHECK(x[0] == 1.0 && x[1] == 2.5 && y[0] == 2.5 && y[1] == 0.3 && z[0] == 10.0 &&
                  z[1] == -0.25);
        }
        dvr_plot3d_free(p);
    }
    /* options that contradict the file, or are out of range */
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_C_BINARY;
    l.big_endian = 1;
    l.precision = 4;
    buf.size = 0;
    p3dw_xyz(&buf, &l, S.b, 1);
    memset(&o, 0, sizeof o);
    o.byte_order = DVR_P3D_LITTLE_ENDIAN;
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, &o, &p, &err) == DVR_ERROR_FORMAT);
    CHECK(p == NULL && strstr(err.message, "little-endian"));
    o.byte_order = 0;
    o.encoding = DVR_P3D_ASCII;
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, &o, &p, &err) == DVR_ERROR_FORMAT);
    o.encoding = DVR_P3D_C_BINARY;
    o.overflow = DVR_P3D_YES;
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_Q, &o, &p, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    o.overflow = 0;
    o.precision = 5;
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, &o, &p, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    o.precision = 0;
    o.allocator.user = NULL;
    o.allocator.free = plain_free;
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, &o, &p, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, NULL, NULL, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_parse(buf.data, buf.size, (dvr_plot3d_kind)7, NULL, &p, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_parse(buf.data, 0, DVR_PLOT3D_XYZ, NULL, &p, &err) == DVR_ERROR_FORMAT);
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, NULL, &p, NULL) == DVR_OK);
    dvr_plot3d_free(p);
    dvr_plot3d_free(NULL);
    /* through a file: p3dw_save, then dvr_plot3d_read */
    {
        char tmp[512];
        const char *dir = getenv("TMPDIR");
        snprintf(tmp, sizeof tmp, "%s/dvr_test_plot3d_%lu.xyz", dir && *dir ? dir : "/tmp",
                 (unsigned long)time(NULL));
        if (p3dw_save(&buf, tmp)) {
            int t0 = test_checks();
            r = dvr_plot3d_read(tmp, DVR_PLOT3D_XYZ, NULL, &p, &err);
            CHECK_MSG(r == DVR_OK, "%s", err.message);
            if (r == DVR_OK) check_synth(p, &l, DVR_PLOT3D_XYZ, "file");
            dvr_plot3d_free(p);
            r = dvr_plot3d_read(tmp, DVR_PLOT3D_Q, NULL, &p, &err);
            CHECK(r == DVR_ERROR_FORMAT && strncmp(err.message, tmp, strlen(tmp)) == 0);
            remove(tmp);
            CHECKS_RAN(t0, N_FILE_CHECKS, "reading through a file");
        } else {
            SKIP(N_FILE_CHECKS, "cannot write a temporary file");
        }
    }
    CHECK(dvr_plot3d_read("/nonexistent/dir/grid.xyz", DVR_PLOT3D_XYZ, NULL, &p, &err) ==
          DVR_ERROR_IO);
    CHECK(p == NULL && strstr(err.message, "/nonexistent/dir/grid.xyz"));
    p3dw_free(&buf);
}

/* ---- robustness ------------------------------------------------------------ */

/* Parses a private copy of exactly n bytes (so that ASan sees any read past
   the end); returns the result, checking the error contract. */
static dvr_result parse_copy(const void *data, size_t n, dvr_plot3d_kind kind,
                             const dvr_plot3d_options *o, dvr_plot3d_format *format)
{
    void *copy = malloc(n ? n : 1);
    dvr_plot3d *p = (dvr_plot3d *)&p;     /* must be reset to NULL on failure */
    dvr_error err;
    dvr_result r;
    memcpy(copy, data, n);
    err.message[0] = '\0';
    r = dvr_plot3d_parse(copy, n, kind, o, &p, &err);
    if (r == DVR_OK) {
        CHECK(p != NULL && p->block_count >= 1);
        if (format) *format = p->format;
        dvr_plot3d_free(p);
    } else {
        CHECK(p == NULL);
        CHECK(err.code == r && err.message[0] != '\0');
    }
    free(copy);
    return r;
}

typedef struct sample {
    p3dw_layout l;
    dvr_plot3d_kind kind;
} sample;

static int make_samples(sample *s)
{
    int n = 0;
    memset(s, 0, 6 * sizeof *s);
    s[n].l.encoding = P3DW_FORTRAN4; s[n].l.multi_grid = 1; s[n].l.precision = 8;
    s[n].l.iblank = 1; s[n].l.max_subrecord = 13; s[n++].kind = DVR_PLOT3D_XYZ;
    s[n].l.encoding = P3DW_C_BINARY; s[n].l.big_endian = 1; s[n].l.precision = 4;
    s[n++].kind = DVR_PLOT3D_Q;
    s[n].l.encoding = P3DW_FORTRAN8; s[n].l.big_endian = 1; s[n].l.multi_grid = 1;
    s[n].l.precision = 4; s[n++].kind = DVR_PLOT3D_FUNCTION;
    s[n].l.encoding = P3DW_FORTRAN4; s[n].l.big_endian = 1; s[n].l.multi_grid = 1;
    s[n].l.precision = 8; s[n].l.overflow = 1; s[n++].kind = DVR_PLOT3D_Q;
    s[n].l.encoding = P3DW_C_BINARY; s[n].l.multi_grid = 1; s[n].l.precision = 8;
    s[n++].kind = DVR_PLOT3D_XYZ;
    s[n].l.encoding = P3DW_ASCII; s[n].l.multi_grid = 1; s[n].l.ascii_repeats = 1;
    s[n].l.ascii_d = 1; s[n++].kind = DVR_PLOT3D_Q;
    return n;
}

/* Every prefix of a small file is an error. (ASCII: every prefix that cuts
   before the last number; cutting inside the last number leaves a shorter
   number, which no reader can tell.) */
static void test_truncations(void)
{
    sample s[6];
    int ns = make_samples(s), k;
    size_t other_total = 0;
    for (k = 0; k < ns; k++) {
        p3dw_buf buf = { NULL, 0, 0, 0 };
        dvr_plot3d_format full;
        size_t len, last = 0, bad = 0, other = 0;
        synth_write(&buf, &s[k].l, s[k].kind);
        if (s[k].l.encoding == P3DW_ASCII) {
            last = buf.size;
            while (last > 0 && isspace(buf.data[last - 1])) last--;
            while (last > 0 && !isspace(buf.data[last - 1])) last--;
        } else {
            last = buf.size - 1;
        }
        CHECK(parse_copy(buf.data, buf.size, s[k].kind, NULL, &full) == DVR_OK);
        for (len = 0; len <= last && len < buf.size; len++) {
            dvr_plot3d_format got;
            if (parse_copy(buf.data, len, s[k].kind, NULL, &got) != DVR_OK) continue;
            other++;
            /* a prefix may be a valid file of some other layout (a Fortran
               file's first ints are small, plausible C-binary dimensions),
               but never of the full file's layout */
            if (got.encoding == full.encoding && got.big_endian == full.big_endian &&
                got.multi_grid == full.multi_grid && got.precision == full.precision &&
                got.has_iblank == full.has_iblank && got.overflow == full.overflow)
                bad++;
        }
        CHECK_MSG(bad == 0, "sample %d: %zu of %zu prefixes parsed as the full file's layout",
                  k, bad, last + 1);
        other_total += other;
        p3dw_free(&buf);
    }
    fprintf(stderr, "note: %zu truncated samples were valid files of another layout\n",
            other_total);
}

/* Fortran record markers: a record's trailing marker must repeat its
   leading one. Each record of Fortran files (4- and 8-byte markers, both
   byte orders, XYZ and Q) gets its trailing marker changed in turn; every
   such file must be refused (no other layout explains it, and the Fortran
   one must not take it). */
static void test_record_markers(void)
{
    static const int enc[2] = { P3DW_FORTRAN4, P3DW_FORTRAN8 };
    int e, big, kind, records = 0, refused = 0;
    for (e = 0; e < 2; e++)
        for (big = 0; big <= 1; big++)
            for (kind = 0; kind < 2; kind++) {
                p3dw_layout l;
                p3dw_buf buf = { NULL, 0, 0, 0 };
                size_t m = enc[e] == P3DW_FORTRAN4 ? 4 : 8, pos = 0;
                memset(&l, 0, sizeof l);
                l.encoding = enc[e];
                l.big_endian = big;
                l.multi_grid = 1;
                l.precision = 4;
                synth_write(&buf, &l, kind ? DVR_PLOT3D_Q : DVR_PLOT3D_XYZ);
                CHECK(parse_copy(buf.data, buf.size, kind ? DVR_PLOT3D_Q : DVR_PLOT3D_XYZ, NULL, NULL) == DVR_OK);
                while (pos + 2 * m <= buf.size) {      /* walk the records by their markers */
                    uint64_t len = 0;
                    size_t i, trail;
                    unsigned char *copy;
                    dvr_plot3d *p = NULL;
                    dvr_error err;
                    for (i = 0; i < m; i++) len = len << 8 | buf.data[pos + (big ? i : m - 1 - i)];
                    trail = pos + m + (size_t)len;
                    if (len > buf.size || trail + m > buf.size) break;
                    copy = (unsigned char *)malloc(buf.size);
                    memcpy(copy, buf.data, buf.size);
                    copy[trail + (big ? m - 1 : 0)] ^= 4;         /* the length off by 4 */
                    records++;
                    if (dvr_plot3d_parse(copy, buf.size, kind ? DVR_PLOT3D_Q : DVR_PLOT3D_XYZ, NULL, &p, &err)
                        == DVR_ERROR_FORMAT)
                        refused++;
                    dvr_plot3d_free(p);
                    free(copy);
                    pos = trail + m;
                }
                p3dw_free(&buf);
            }
    CHECK_MSG(records >= 8 * 4, "only %d records found in the Fortran files", records);
    CHECK_MSG(refused == records, "%d of %d files with a wrong trailing marker were read", records - refused, records);
}

/* Random byte flips (fixed seed): errors or valid files, never a crash. */
static void test_flips(void)
{
    sample s[6];
    int ns = make_samples(s), k, it;
    rng_state = 2024u;
    for (k = 0; k < ns; k++) {
        p3dw_buf buf = { NULL, 0, 0, 0 };
        unsigned char *m;
        synth_write(&buf, &s[k].l, s[k].kind);
        m = (unsigned char *)malloc(buf.size);
        for (it = 0; it < 600; it++) {
            int flips = 1 + (int)(rng() % 3), j;
            memcpy(m, buf.data, buf.size);
            for (j = 0; j < flips; j++) {
                size_t at = rng() % buf.size;
                if (it % 4 == 0) at = rng() % (buf.size < 64 ? buf.size : 64);  /* the header */
                m[at] ^= (unsigned char)(1 + rng() % 255);
            }
            parse_copy(m, buf.size, s[k].kind, NULL, NULL);
            if (it % 50 == 0) parse_copy(m, buf.size, (dvr_plot3d_kind)(it / 50 % 3), NULL, NULL);
        }
        free(m);
        p3dw_free(&buf);
    }
    /* random short files: bytes that look like small ints, and random text */
    for (it = 0; it < 600; it++) {
        unsigned char g[200];
        size_t n = rng() % sizeof g, j;
        static const char text[] = "0123456789+-.eEdD*, \n";
        for (j = 0; j < n; j++)
            g[j] = it % 2 ? (unsigned char)text[rng() % (sizeof text - 1)]
                          : (unsigned char)(rng() % 4 == 0 ? rng() % 256 : rng() % 3);
        parse_copy(g, n, (dvr_plot3d_kind)(it % 3), NULL, NULL);
    }
}

static void put32(unsigned char *p, int64_t v, int big)
{
    uint32_t u = (uint32_t)v;
    int i;
    for (i = 0; i < 4; i++) p[big ? i : 3 - i] = (unsigned char)(u >> (24 - 8 * i));
}

static void put64(unsigned char *p, int64_t v, int big)
{
    uint64_t u = (uint64_t)v;
    int i;
    for (i = 0; i < 8; i++) p[big ? i : 7 - i] = (unsigned char)(u >> (56 - 8 * i));
}

/* Headers from a hostile world: each is an error with a message. */
static void test_absurd_headers(void)
{
    static const int64_t dims[][4] = {
        { -1, 5, 5, 0 }, { 0, 5, 5, 0 }, { 5, -2147483647 - 1, 5, 0 },
        { 2147483647, 2147483647, 2147483647, 0 },   /* points overflow 64 bits */
        { 65536, 65536, 65536, 0 },                  /* 2^48 points in 400 bytes */
        { 1, 1, 2147483647, 0 },
    };
    static const int64_t counts[] = { 2147483647, -5, 0, 1000000, 65536 };
    unsigned char f[400];
    size_t k;
    int big, i;
    dvr_result r;
    for (big = 0; big <= 1; big++) {
        /* C binary single grid */
        for (k = 0; k < sizeof dims / sizeof dims[0]; k++) {
            memset(f, 0x41, sizeof f);
            for (i = 0; i < 3; i++) put32(f + 4 * i, dims[k][i], big);
            for (i = 0; i < 3; i++) CHECK(parse_copy(f, sizeof f, (dvr_plot3d_kind)i, NULL, NULL) != DVR_OK);
        }
        /* multi-grid block counts */
        for (k = 0; k < sizeof counts / sizeof counts[0]; k++) {
            memset(f, 0x41, sizeof f);
            put32(f, counts[k], big);
            for (i = 1; i < 4; i++) put32(f + 4 * i, 1, big);
            for (i = 0; i < 3; i++) CHECK(parse_copy(f, sizeof f, (dvr_plot3d_kind)i, NULL, NULL) != DVR_OK);
            /* Fortran: [count] [dims...] with a dims record that claims the lot */
            put32(f, 4, big);
            put32(f + 4, counts[k], big);
            put32(f + 8, 4, big);
            put32(f + 12, counts[k] * 12, big);
            for (i = 0; i < 3; i++) CHECK(parse_copy(f, sizeof f, (dvr_plot3d_kind)i, NULL, NULL) != DVR_OK);
        }
        /* Fortran markers: huge, negative, INT_MIN, mismatched */
        {
            static const int64_t markers[] = { 2147483647, -1, -2147483647 - 1, 12 };
            for (k = 0; k < sizeof markers / sizeof markers[0]; k++) {
                memset(f, 0x41, sizeof f);
                put32(f, markers[k], big);
                put32(f + 4, 2, big);
                put32(f + 8, 3, big);
                put32(f + 12, 2, big);
                put32(f + 16, 13, big);      /* trailing marker differs from 12 */
                for (i = 0; i < 3; i++)
                    CHECK(parse_copy(f, sizeof f, (dvr_plot3d_kind)i, NULL, NULL) != DVR_OK);
            }
            memset(f, 0x41, sizeof f);
            put64(f, INT64_MIN, big);
            CHECK(parse_copy(f, sizeof f, DVR_PLOT3D_XYZ, NULL, NULL) != DVR_OK);
            put64(f, (int64_t)1 << 62, big);
            CHECK(parse_copy(f, sizeof f, DVR_PLOT3D_XYZ, NULL, NULL) != DVR_OK);
            put64(f, -((int64_t)1 << 62), big);
            CHECK(parse_copy(f, sizeof f, DVR_PLOT3D_XYZ, NULL, NULL) != DVR_OK);
        }
        /* OVERFLOW: nq < 5, nqc < 0 or > nq, a header record too short */
        {
            static const int64_t nqs[][2] = { { -1, 0 }, { 4, 0 }, { 5, -1 }, { 5, 6 },
                                              { 2147483647, 0 }, { 5, 0 } };
            for (k = 0; k < sizeof nqs / sizeof nqs[0]; k++) {
                memset(f, 0x41, sizeof f);
                put32(f, 20, big);                   /* [2 2 2 nq nqc] */
                for (i = 0; i < 3; i++) put32(f + 4 + 4 * i, 2, big);
                put32(f + 16, nqs[k][0], big);
                put32(f + 20, nqs[k][1], big);
                put32(f + 24, 20, big);
                put32(f + 28, 20, big);              /* a 20-byte OVERFLOW header */
                put32(f + 52, 20, big);
                put32(f + 56, 5 * 8 * 4, big);
                put32(f + 60 + 160, 5 * 8 * 4, big);
                r = parse_copy(f, 224, DVR_PLOT3D_Q, NULL, NULL);
                CHECK(r != DVR_OK);
            }
        }
        /* function files: nvar 0, negative, huge */
        {
            static const int64_t nvars[] = { 0, -3, 2147483647 };
            for (k = 0; k < sizeof nvars / sizeof nvars[0]; k++) {
                memset(f, 0x41, sizeof f);
                put32(f, 2, big);
                put32(f + 4, 2, big);
                put32(f + 8, 2, big);
                put32(f + 12, nvars[k], big);
                CHECK(parse_copy(f, sizeof f, DVR_PLOT3D_FUNCTION, NULL, NULL) != DVR_OK);
            }
        }
    }
    /* ASCII */
    {
        static const char *const texts[] = {
            "3 4 -5\n1 2 3\n", "0 1 1 1 2 3\n", "2*\n", "1,,2 3\n", "1 1 1 1e99999 2 3\n",
            "1 1 1 1.5.5 2 3\n", "1 1 1 1 2 3 4*\n", "*5 1 1 1 2 3\n", "1 1 1 0*1.5\n",
            "2147483648 1 1 2\n", "1.5 1 1 1 2 3\n", "1 1 1 . 2 3\n", "1 1 1 -e5 2 3\n",
            "1 1 1 1d 2 3\n", "1 1 1 +-1 2 3\n", "\n\n\n", ",", "1 1 1 1e5e5 2 3\n",
            "99999999999999999999999*1.0\n", "2147483647 2147483647 2147483647\n1 2 3\n",
            "1 1 1 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20\n",
        };
        for (k = 0; k < sizeof texts / sizeof texts[0]; k++)
            for (i = 0; i < 3; i++)
                CHECK(parse_copy(texts[k], strlen(texts[k]), (dvr_plot3d_kind)i, NULL, NULL) != DVR_OK);
        /* a repeat count past the cap: DVR_ERROR_LIMIT */
        CHECK(parse_copy("1 1 1\n99999999*1.0\n", 19, DVR_PLOT3D_XYZ, NULL, NULL) == DVR_ERROR_LIMIT);
        /* a long run within the cap is fine */
        CHECK(parse_copy("2 3 4\n72*0.5\n", 13, DVR_PLOT3D_XYZ, NULL, NULL) == DVR_OK);
    }
}

/* Allocation failures at every point: OUT_OF_MEMORY and nothing leaked. */
typedef struct counting {
    int allocs, frees, fail_at;
} counting;

static void *count_alloc(size_t n, void *user)
{
    counting *c = (counting *)user;
    if (c->fail_at >= 0 && c->allocs >= c->fail_at) return NULL;
    c->allocs++;
    return malloc(n);
}

static void count_free(void *p, void *user)
{
    ((counting *)user)->frees++;
    free(p);
}

static void test_allocator(void)
{
    p3dw_layout l;
    p3dw_buf buf = { NULL, 0, 0, 0 };
    dvr_plot3d_options o;
    dvr_plot3d *p;
    dvr_error err;
    counting c;
    int k, oom = 0;
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_FORTRAN4;
    l.multi_grid = 1;
    l.precision = 8;
    l.iblank = 1;
    p3dw_xyz(&buf, &l, S.b, 2);
    memset(&o, 0, sizeof o);
    o.allocator.alloc = count_alloc;
    o.allocator.free = count_free;
    o.allocator.user = &c;
    for (k = -1; k < 20; k++) {
        dvr_result r;
        c.allocs = c.frees = 0;
        c.fail_at = k;
        r = dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, &o, &p, &err);
        if (k < 0) CHECK(r == DVR_OK && c.allocs == 1 + 1 + 2 * 4);   /* p, blocks, 4 arrays each */
        if (r == DVR_ERROR_OUT_OF_MEMORY) oom++;
        else CHECK(r == DVR_OK);
        if (r == DVR_OK) dvr_plot3d_free(p);
        CHECK(c.allocs == c.frees);
    }
    CHECK(oom == 10);
    p3dw_free(&buf);
}

/* ---- derived functions ----------------------------------------------------- */

static void test_derived(void)
{
    /* four points: rho, rho*u, rho*v, rho*w, e0 */
    static const double q[5][4] = {
        { 2.0, 0.0, 1.0, 1.0 },     /* rho (0: taken as 1) */
        { 2.0, 1.0, 3.0, 0.0 },
        { 4.0, 0.0, 0.0, 0.0 },
        { 6.0, 0.0, 0.0, 0.0 },
        { 20.0, 3.0, 1.0, 2.5 },    /* e0 */
    };
    double qflat[20], out[4], q6[24];
    float out32[4];
    p3dw_block w;
    p3dw_layout l;
    p3dw_buf buf = { NULL, 0, 0, 0 };
    dvr_plot3d *p = NULL, *x = NULL;
    dvr_error err;
    dvr_plot3d_function fn;
    int i, k;
    for (k = 0; k < 5; k++)
        for (i = 0; i < 4; i++) qflat[k * 4 + i] = q[k][i];
    memset(&w, 0, sizeof w);
    w.ni = 4;
    w.nj = w.nk = 1;
    w.fsmach = 0.5;
    w.nq = 5;
    w.q = qflat;
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_C_BINARY;
    l.precision = 8;
    p3dw_q(&buf, &l, &w, 1);
    if (dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_Q, NULL, &p, &err) != DVR_OK) {
        CHECK_MSG(0, "%s", err.message);
        p3dw_free(&buf);
        return;
    }
#define DERIVE(f, g) CHECK(dvr_plot3d_derive(p, 0, (f), (g), DVR_TYPE_FLOAT64, out, &err) == DVR_OK)
    /* point 0: rho 2, u = (1, 2, 3), V2 = 14, e0 = 20, g = 1.4:
       p = 0.4*(20 - 0.5*2*14) = 2.4 */
    DERIVE(DVR_P3D_DENSITY, 0);
    CHECK(out[0] == 2.0 && out[1] == 0.0);           /* density as read, 0 kept */
    DERIVE(DVR_P3D_PRESSURE, 0);
    CHECK_NEAR(out[0], 2.4, 1e-12);
    CHECK_NEAR(out[1], 1.0, 1e-12);                  /* rho 0 -> 1: 0.4*(3 - 0.5) */
    CHECK_NEAR(out[2], -1.4, 1e-12);                 /* 0.4*(1 - 0.5*9): negative */
    CHECK_NEAR(out[3], 1.0, 1e-12);                  /* 0.4*2.5 */
    DERIVE(DVR_P3D_TEMPERATURE, 0);
    CHECK_NEAR(out[0], 1.2, 1e-12);                  /* 2.4/2 */
    CHECK_NEAR(out[2], -1.4, 1e-12);
    DERIVE(DVR_P3D_SOUND_SPEED, 0);
    CHECK_NEAR(out[0], sqrt(1.68), 1e-12);           /* sqrt(1.4*2.4/2) */
    CHECK_NEAR(out[1], sqrt(1.4), 1e-12);
    CHECK(out[2] > 0 && out[2] < 1e-14);             /* p clamped to 1e-30: sqrt(1.4e-30) */
    DERIVE(DVR_P3D_MACH, 0);
    CHECK_NEAR(out[0], sqrt(14.0) / sqrt(1.68), 1e-12);  /* 2.886751 */
    CHECK_NEAR(out[1], 1.0 / sqrt(1.4), 1e-12);
    CHECK(isfinite(out[2]) && out[2] > 1e14);
    CHECK(out[3] == 0.0);
    DERIVE(DVR_P3D_VELOCITY_MAGNITUDE, 0);
    CHECK_NEAR(out[0], sqrt(14.0), 1e-12);
    CHECK_NEAR(out[2], 3.0, 1e-12);
    DERIVE(DVR_P3D_ENTROPY, 0);
    /* cv ln((p/p_inf)/rho^g) = 2.5 ln(2.4*1.4/2^1.4) */
    CHECK_NEAR(out[0], 2.5 * log(3.36 / pow(2.0, 1.4)), 1e-12);
    CHECK_NEAR(out[0], 0.6038373029779729, 1e-12);
    CHECK_NEAR(out[3], 2.5 * log(1.4), 1e-12);       /* p = 1, rho = 1 */
    CHECK(isfinite(out[2]));
    DERIVE(DVR_P3D_STAGNATION_ENERGY, 0);
    CHECK(out[0] == 20.0 && out[3] == 2.5);
    DERIVE(DVR_P3D_ENTHALPY, 0);
    CHECK_NEAR(out[0], 4.2, 1e-12);                  /* 1.4*(20/2 - 7) */
    CHECK_NEAR(out[1], 3.5, 1e-12);                  /* 1.4*(3 - 0.5) */
    DERIVE(DVR_P3D_KINETIC_ENERGY, 0);
    CHECK_NEAR(out[0], 7.0, 1e-12);
    CHECK_NEAR(out[2], 4.5, 1e-12);
    DERIVE(DVR_P3D_PRESSURE_COEFFICIENT, 0);
    CHECK_NEAR(out[0], (2.4 - 1 / 1.4) / 0.125, 1e-12);   /* 13.4857 */
    /* gamma 1.3: p = 0.3*6 = 1.8, h = 1.3*3 = 3.9, cp = (1.8 - 1/1.3)/0.125 */
    DERIVE(DVR_P3D_PRESSURE, 1.3);
    CHECK_NEAR(out[0], 1.8, 1e-12);
    DERIVE(DVR_P3D_ENTHALPY, 1.3);
    CHECK_NEAR(out[0], 3.9, 1e-12);
    DERIVE(DVR_P3D_PRESSURE_COEFFICIENT, 1.3);
    CHECK_NEAR(out[0], (1.8 - 1 / 1.3) / 0.125, 1e-12);
#undef DERIVE
    /* float output */
    CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT32, out32, &err) == DVR_OK);
    CHECK(out32[0] == (float)(0.4 * 6.0) && out32[2] == (float)(0.4 * (1 - 4.5)));
    /* errors */
    CHECK(dvr_plot3d_derive(p, 1, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT64, out, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_derive(p, -1, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT64, out, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_FUNCTION_COUNT, 0, DVR_TYPE_FLOAT64, out, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_PRESSURE, 0.5, DVR_TYPE_FLOAT64, out, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT64, NULL, &err) ==
          DVR_ERROR_INVALID_ARGUMENT);
    p->blocks[0].fsmach = 0;
    CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_PRESSURE_COEFFICIENT, 0, DVR_TYPE_FLOAT64, out, &err) ==
          DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "fsmach"));
    dvr_plot3d_free(p);
    p = NULL;

    /* OVERFLOW: q6 is gamma per point (when > 1), GAMINF is gamma_inf */
    for (k = 0; k < 5; k++)
        for (i = 0; i < 4; i++) q6[k * 4 + i] = q[k][i];
    q6[20] = 1.2; q6[21] = 0.0; q6[22] = 1.2; q6[23] = 1.2;   /* 0: not a gamma */
    w.nq = 6;
    w.q = q6;
    w.gaminf = 1.4;
    l.encoding = P3DW_FORTRAN4;
    l.overflow = 1;
    buf.size = 0;
    p3dw_q(&buf, &l, &w, 1);
    if (dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_Q, NULL, &p, &err) == DVR_OK) {
        CHECK(p->format.overflow && p->blocks[0].nq == 6 && p->blocks[0].gamma == 1.4);
        CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT64, out, &err) == DVR_OK);
        CHECK_NEAR(out[0], 0.2 * 6.0, 1e-12);        /* g = q6 = 1.2 */
        CHECK_NEAR(out[1], 1.0, 1e-12);              /* q6 = 0: gamma_inf 1.4 */
        CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_ENTROPY, 0, DVR_TYPE_FLOAT64, out, &err) == DVR_OK);
        CHECK_NEAR(out[0], 5.0 * log(1.2 * 1.4 / pow(2.0, 1.2)), 1e-12);  /* p_inf = 1/1.4 */
        CHECK(dvr_plot3d_derive(p, 0, DVR_P3D_PRESSURE, 1.4, DVR_TYPE_FLOAT64, out, &err) ==
              DVR_OK);
        CHECK_NEAR(out[0], 2.4, 1e-12);              /* an explicit gamma overrides q6 */
    } else {
        CHECK_MSG(0, "%s", err.message);
    }
    dvr_plot3d_free(p);

    /* derive needs a Q file */
    l.overflow = 0;
    buf.size = 0;
    p3dw_xyz(&buf, &l, S.b, 1);
    if (dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, NULL, &x, &err) == DVR_OK)
        CHECK(dvr_plot3d_derive(x, 0, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT64, out, &err) ==
              DVR_ERROR_INVALID_ARGUMENT);
    dvr_plot3d_free(x);
    p3dw_free(&buf);

    /* names */
    for (i = 0; i < DVR_P3D_FUNCTION_COUNT; i++) {
        const char *name = dvr_plot3d_function_name((dvr_plot3d_function)i);
        CHECK(name != NULL);
        CHECK(name && dvr_plot3d_function_from_name(name, &fn, &err) == DVR_OK && (int)fn == i);
    }
    CHECK(dvr_plot3d_function_name(DVR_P3D_FUNCTION_COUNT) == NULL);
    CHECK(strcmp(dvr_plot3d_function_name(DVR_P3D_MACH), "mach") == 0);
    CHECK(dvr_plot3d_function_from_name("MachNumber", &fn, &err) == DVR_OK && fn == DVR_P3D_MACH);
    CHECK(dvr_plot3d_function_from_name("CP", &fn, &err) == DVR_OK &&
          fn == DVR_P3D_PRESSURE_COEFFICIENT);
    CHECK(dvr_plot3d_function_from_name("vorticity", &fn, &err) == DVR_ERROR_INVALID_ARGUMENT &&
          strstr(err.message, "density"));
    CHECK(dvr_plot3d_function_from_name(NULL, &fn, &err) == DVR_ERROR_INVALID_ARGUMENT);
}

/* ---- blocks as dvr grids ------------------------------------------------------- */
/* dvr_plot3d_grid: the fields of a curvilinear grid pointing into the
   block, the scalar given, and a scene that takes it; each refusal. */
static void test_block_grid(void)
{
    p3dw_layout l;
    p3dw_buf buf = { NULL, 0, 0, 0 };
    p3dw_block thin;
    dvr_plot3d *xyz = NULL, *q = NULL, *flat = NULL;
    dvr_grid g;
    dvr_error err;
    double *s;
    int b;
    memset(&l, 0, sizeof l);
    l.encoding = P3DW_FORTRAN4;
    l.multi_grid = 1;
    l.precision = 8;
    l.iblank = 1;
    p3dw_xyz(&buf, &l, S.b, 2);
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK);
    p3dw_free(&buf);
    l.iblank = 0;
    p3dw_q(&buf, &l, S.b, 2);
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK);
    p3dw_free(&buf);
    if (!xyz || !q) {
        dvr_plot3d_free(xyz);
        dvr_plot3d_free(q);
        return;
    }
    s = (double *)malloc(60 * sizeof *s);
    for (b = 0; b < 2; b++) {
        const dvr_plot3d_block *k = &xyz->blocks[b];
        dvr_scene *scene = NULL;
        dvr_scene_desc sd;
        CHECK(dvr_plot3d_derive(q, b, DVR_P3D_PRESSURE, 0, DVR_TYPE_FLOAT64, s, &err) == DVR_OK);
        CHECK_MSG(dvr_plot3d_grid(xyz, b, s, DVR_TYPE_FLOAT64, &g, &err) == DVR_OK, "%s",
                  err.message);
        CHECK(g.kind == DVR_GRID_CURVILINEAR && g.type == DVR_TYPE_FLOAT64 && g.ni == k->ni
              && g.nj == k->nj && g.nk == k->nk && g.x == k->x && g.y == k->y && g.z == k->z
              && g.iblank == k->iblank && g.iblank != NULL && g.scalar == s);
        CHECK(g.point_count == 0 && g.cells == NULL && g.triangles == NULL);
        memset(&sd, 0, sizeof sd);
        sd.grids = &g;
        sd.grid_count = 1;
        CHECK_MSG(dvr_scene_create(&sd, &scene, &err) == DVR_OK, "%s", err.message);
        if (scene) dvr_scene_destroy(scene);
    }
    /* refusals: each leaves *out zero */
    CHECK(dvr_plot3d_grid(xyz, 0, s, DVR_TYPE_FLOAT32, &g, &err) == DVR_ERROR_INVALID_ARGUMENT
          && strstr(err.message, "float32") && strstr(err.message, "float64") && g.x == NULL);
    CHECK(dvr_plot3d_grid(xyz, 2, s, DVR_TYPE_FLOAT64, &g, &err) == DVR_ERROR_INVALID_ARGUMENT
          && strstr(err.message, "block 2 does not exist"));
    CHECK(dvr_plot3d_grid(xyz, -1, s, DVR_TYPE_FLOAT64, &g, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_grid(q, 0, s, DVR_TYPE_FLOAT64, &g, &err) == DVR_ERROR_INVALID_ARGUMENT
          && strstr(err.message, "solution (Q)"));
    CHECK(dvr_plot3d_grid(xyz, 0, NULL, DVR_TYPE_FLOAT64, &g, &err) == DVR_ERROR_INVALID_ARGUMENT
          && strstr(err.message, "scalar"));
    CHECK(dvr_plot3d_grid(NULL, 0, s, DVR_TYPE_FLOAT64, &g, &err) == DVR_ERROR_INVALID_ARGUMENT);
    CHECK(dvr_plot3d_grid(xyz, 0, s, DVR_TYPE_FLOAT64, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    /* a block one point thick is no volume */
    thin = S.b[0];
    thin.nk = 1;
    p3dw_xyz(&buf, &l, &thin, 1);
    CHECK(dvr_plot3d_parse(buf.data, buf.size, DVR_PLOT3D_XYZ, NULL, &flat, &err) == DVR_OK);
    p3dw_free(&buf);
    if (flat) {
        CHECK(dvr_plot3d_grid(flat, 0, flat->blocks[0].x, flat->blocks[0].type, &g, &err)
              == DVR_ERROR_UNSUPPORTED && strstr(err.message, "block 1 is 3 x 4 x 1")
              && g.kind == 0);
        dvr_plot3d_free(flat);
    }
    free(s);
    dvr_plot3d_free(q);
    dvr_plot3d_free(xyz);
}

int main(void)
{
    synth_init();
    test_real_files();
    test_roundtrips();
    test_detection_rules();
    test_truncations();
    test_record_markers();
    test_flips();
    test_absurd_headers();
    test_allocator();
    test_derived();
    test_block_grid();
    return test_summary();
}
