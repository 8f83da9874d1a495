/* test_integrate.c - exact segment integration (dvr.h, >>impl-integrate).

   What is checked, and against what:
     erfcx, Dawson      long double references computed here by other
                        methods (expl*erfcl; the positive power series and
                        the asymptotic series), x in [0, 1e8]
     Psi, 1 - Psi, Psi - zeta
                        long double adaptive Gauss-Kronrod on the defining
                        integral over a grid of (a, b) in {0} u [1e-8, 1e8],
                        a == b, a = 0, b = 0, b = a +- 1e-7 .. 1e-3 and
                        random pairs
     the table          bilinear lookup against dvr__int_psi, n = 128, 256,
                        512, and against VTK's floor lookup
     segments           exact and table rules against the independent
                        adaptive reference (tools/raycast_ref.h's
                        ref_segment_converged: Gauss-Kronrod 7-15 in long
                        double, tolerance 1e-13, sharing nothing with
                        dvr.h's rules) on random TFs (steps, narrow peaks,
                        extinctions 1e-8 .. 1e8 per unit), random sf, sb,
                        L; the reference checked on the same segments
                        against its own closed-form alpha; closed forms for
                        constant TFs and steps; splitting a segment in two
                        composites to the same result; finite output,
                        alpha in [0, 1], colour >= 0 on hostile inputs; the
                        average rule's large error on a narrow peak

   The bounds asserted are the measured maxima (against mpmath, 40 digits,
   during development) with a margin; they are listed with T_* below.

       gcc -std=c99 -O2 -Wall -Wextra -Wpedantic -D_POSIX_C_SOURCE=200809L \
           tests/test_integrate.c -lm */
#include "test.h"
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/raycast_ref.h"   /* the oracle: ref_segment_converged */

#include <float.h>
#include <string.h>

/* The paper's rule (its 3.4), to show what it misses: the transfer function
   at the mean value, constant over the segment. (The renderer's own average
   rule is compared with the reference's in test_vs_reference.) */
static void avg_rule(const dvr_tf_point *tf, size_t n, double sf, double sb, double L, double out_rgba[4])
{
    double v[4], alpha;
    out_rgba[0] = out_rgba[1] = out_rgba[2] = out_rgba[3] = 0;
    if (n == 0 || !tf || !(L > 0) || sf != sf || sb != sb) return;
    dvr__int_tf_side(tf, n, 0.5 * sf + 0.5 * sb, 1, v);
    alpha = v[3] > 0 ? -expm1(-v[3] * L) : 0;
    out_rgba[0] = v[0] * alpha;
    out_rgba[1] = v[1] * alpha;
    out_rgba[2] = v[2] * alpha;
    out_rgba[3] = alpha;
}

/* Measured maxima (mpmath) and the bounds asserted here. */
#define T_ERFCX_REL 2e-15   /* measured 5.7e-16 on 15,000 points in [0, 1e8] */
#define T_DAWSON_REL 2e-15  /* measured 5.6e-16 */
#define T_PSI_REL 3e-15     /* measured 8.9e-16 on 14,000 points */
#define T_PARTS_REL 1e-14   /* 1 - Psi, Psi - zeta: measured 3.3e-15 */
#define T_SEG_ABS 1e-9      /* exact rule vs reference, per channel (the
                               contract; measured 3e-15 on 60,000 segments) */
#define T_SEG_TIGHT 1e-12   /* ... and what it actually achieves, with margin
                               (the oracle's own tolerance is 1e-13: the sum
                               of its |K15 - G7| estimates, REF_SEG_TOL) */

static int have_long_double(void)
{
    return LDBL_MANT_DIG >= 64;
}

/* ---- random numbers (xorshift64) ------------------------------------------- */

static unsigned long long t_rng = 88172645463325252ULL;

static double urand(void)
{
    t_rng ^= t_rng << 13;
    t_rng ^= t_rng >> 7;
    t_rng ^= t_rng << 17;
    return (double)(t_rng >> 11) * (1.0 / 9007199254740992.0);
}

static double lrand(double lo, double hi) /* 10^uniform(lo, hi) */
{
    return pow(10, lo + (hi - lo) * urand());
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* ---- long double references for erfcx and Dawson -------------------------- */

static long double ref_erfcx(double x)
{
    long double X = x;
    if (x < 25) return expl(X * X) * erfcl(X);
    {   /* asymptotic, terms fall below 1e-22 well before they turn */
        long double u = 0.5L / (X * X), s = 0, t = 1;
        int k = 0;
        while (fabsl(t) > 1e-24L) {
            s += t;
            k++;
            t *= -(2 * k - 1) * u;
        }
        return s / (X * 1.772453850905516027298167483341145L);
    }
}

static long double ref_dawson(double x)
{
    long double X = x;
    if (x <= 8) {   /* exp(-x^2) sum x^(2k+1) / (k! (2k+1)): positive terms */
        long double x2 = X * X, term = X, s = 0;
        int k = 0;
        while (term > 1e-24L * s || k < 3) {
            s += term / (2 * k + 1);
            k++;
            term *= x2 / k;
        }
        return expl(-x2) * s;
    }
    {   /* asymptotic (1/(2x)) sum (2k-1)!!/(2x^2)^k, to its smallest term */
        long double u = 0.5L / (X * X), s = 0, t = 1, prev = 2;
        int k = 0;
        while (t > 1e-24L && t < prev) {
            s += t;
            prev = t;
            k++;
            t *= (2 * k - 1) * u;
        }
        return s / (2 * X);
    }
}

/* The checks that need a long double wider than double (the SKIP counts
   where it is not). */
#define N_ERFCX_CHECKS 11
#define N_PSI_CHECKS 8997

static void test_erfcx_dawson(void)
{
    double worst_e = 0, worst_d = 0, we_x = 0, wd_x = 0;
    int i, t0 = test_checks();
    if (!have_long_double()) {
        SKIP(N_ERFCX_CHECKS, "long double is not wider than double: no reference for erfcx, Dawson");
        return;
    }
    for (i = 0; i < 12000; i++) {
        double x = i < 6000 ? i * (12.0 / 6000) : lrand(-9, 8);
        double e = fabs((double)((dvr__int_erfcx(x) - ref_erfcx(x)) / ref_erfcx(x)));
        double d = x == 0 ? fabs(dvr__int_dawson(x))
                          : fabs((double)((dvr__int_dawson(x) - ref_dawson(x)) / ref_dawson(x)));
        if (e > worst_e) { worst_e = e; we_x = x; }
        if (d > worst_d) { worst_d = d; wd_x = x; }
    }
    CHECK_MSG(worst_e <= T_ERFCX_REL, "erfcx max rel error %.3g at x = %.17g", worst_e, we_x);
    CHECK_MSG(worst_d <= T_DAWSON_REL, "Dawson max rel error %.3g at x = %.17g", worst_d, wd_x);
    printf("erfcx: max rel error %.2e; Dawson: %.2e (12000 points in [0, 1e8])\n", worst_e, worst_d);
    /* special values and symmetries */
    CHECK(dvr__int_erfcx(0) == 1);
    CHECK(dvr__int_dawson(0) == 0);
    CHECK(dvr__int_dawson(-1.5) == -dvr__int_dawson(1.5));
    CHECK_NEAR(dvr__int_erfcx(-1.5), 2 * exp(2.25) - dvr__int_erfcx(1.5), 1e-14);
    CHECK(dvr__int_erfcx(HUGE_VAL) == 0);
    CHECK(dvr__int_dawson(HUGE_VAL) == 0);
    CHECK_NEAR(dvr__int_erfcx(1e300) * 1e300, 0.56418958354775628695, 1e-15);
    CHECK_NEAR(dvr__int_dawson(1e300) * 1e300, 0.5, 1e-15);
    CHECKS_RAN(t0, N_ERFCX_CHECKS, "erfcx and Dawson against long double");
}

/* ---- Psi against long double quadrature ------------------------------------ */

typedef struct psi_q {
    long double a, d;   /* exponent a t + d t^2 / 2 */
    int what;           /* 0: Psi, 1: 1 - Psi, 2: Psi - zeta */
} psi_q;

static long double psi_f(const psi_q *q, long double t)
{
    long double e = t * (q->a + 0.5L * q->d * t);
    if (q->what == 0) return expl(-e);
    if (q->what == 1) return -expm1l(-e);
    {   /* exp(-E(t)) - exp(-E(1)) = exp(-E(t)) (1 - exp(-(E(1) - E(t)))) */
        long double rest = (1 - t) * (q->a + 0.5L * q->d * (1 + t));
        return expl(-e) * -expm1l(-rest);
    }
}

static const long double q_x[8] = {
    0.991455371120812639206854697526329L, 0.949107912342758524526189684047851L,
    0.864864423359769072789712788640926L, 0.741531185599394439863864773280788L,
    0.586087235467691130294144845693013L, 0.405845151377397166906606412076961L,
    0.207784955007898467600689403773245L, 0.0L
};
static const long double q_wk[8] = {
    0.022935322010529224963732008058970L, 0.063092092629978553290700663189204L,
    0.104790010322250183839876322541518L, 0.140653259715525918745189590510238L,
    0.169004726639267902826583426598550L, 0.190350578064785409913256402421014L,
    0.204432940075298892414161999234649L, 0.209482141084727828012999174891714L
};

static long double gk15(const psi_q *q, long double lo, long double hi)
{
    long double c = 0.5L * (lo + hi), h = 0.5L * (hi - lo), k = 0;
    int i;
    for (i = 0; i < 7; i++) k += q_wk[i] * (psi_f(q, c - h * q_x[i]) + psi_f(q, c + h * q_x[i]));
    return (k + q_wk[7] * psi_f(q, c)) * h;
}

/* integral_0^1 by Kronrod 15 on a geometric grid [0, 1/m], [1/m, 2/m], ...
   (m = max(a, b, 1)), each cell cut in 16: across any piece that matters
   the exponent changes by less than ~3, where Kronrod 15 is good to 1e-20
   relative (and no spike at t = 0 can fall between nodes). Not adaptive, so
   it cannot be fooled into splitting without end by rounding. */
static long double psi_quad(double a, double b, int what)
{
    psi_q q;
    long double m = a > b ? a : b, lo = 0, hi, sum = 0;
    int j;
    q.a = a;
    q.d = (long double)b - a;
    q.what = what;
    if (m < 1) m = 1;
    hi = 1 / m;
    while (lo < 1) {
        if (hi > 1) hi = 1;
        for (j = 0; j < 16; j++) sum += gk15(&q, lo + (hi - lo) * j / 16, lo + (hi - lo) * (j + 1) / 16);
        lo = hi;
        hi *= 2;
    }
    return sum;
}

static void test_psi(void)
{
    static const double ds[5] = { 1e-7, 1e-6, 1e-5, 1e-4, 1e-3 };
    double vals[40], worst[3] = { 0, 0, 0 }, wa[3] = { 0 }, wb[3] = { 0 };
    int nv = 0, i, j, k, count = 0, t0 = test_checks();
    if (!have_long_double()) {
        SKIP(N_PSI_CHECKS, "long double is not wider than double: no reference quadrature for Psi");
        return;
    }
    vals[nv++] = 0;
    for (i = -16; i <= 16; i++) vals[nv++] = pow(10, i / 2.0);   /* 1e-8 .. 1e8 */
    for (i = 0; i < nv * nv + nv * 10 + 3000; i++) {
        double a, b;
        dvr__int_psiv r;
        long double ref[3];
        double got[3];
        if (i < nv * nv) {
            a = vals[i / nv];
            b = vals[i % nv];
        } else if (i < nv * nv + nv * 10) {              /* near-homogeneous */
            int m = i - nv * nv;
            a = vals[m / 10];
            b = a + (m % 2 ? -1 : 1) * ds[(m % 10) / 2];
            if (b < 0) continue;
        } else {                                          /* random, and the branch edges */
            int m = i % 3;
            a = m == 0 ? lrand(-8, 8) : m == 1 ? 3 * urand() : lrand(-3, 1);
            b = m == 0 ? lrand(-8, 8) : m == 1 ? 3 * urand() : a * (1 + 2e-3 * (urand() - 0.5));
        }
        dvr__int_psi_eval(a, b, &r);
        got[0] = r.psi;
        got[1] = r.omp;
        got[2] = r.pmz;
        for (k = 0; k < 3; k++) {
            double e;
            ref[k] = psi_quad(a, b, k);
            if (ref[k] == 0) {
                e = fabs(got[k]);   /* a = b = 0: 1 - Psi = Psi - zeta = 0 */
            } else {
                e = fabs((double)((got[k] - ref[k]) / ref[k]));
            }
            if (e > worst[k]) {
                worst[k] = e;
                wa[k] = a;
                wb[k] = b;
            }
        }
        CHECK_MSG(r.psi == dvr__int_psi(a, b), "dvr__int_psi and dvr__int_psi_eval differ at %g %g", a, b);
        CHECK_MSG(r.psi >= r.zeta && r.psi <= 1, "zeta <= Psi <= 1 fails at %g %g", a, b);
        count++;
    }
    CHECK_MSG(worst[0] <= T_PSI_REL, "Psi max rel error %.3g at a = %.17g, b = %.17g", worst[0], wa[0], wb[0]);
    CHECK_MSG(worst[1] <= T_PARTS_REL, "1 - Psi max rel error %.3g at a = %.17g, b = %.17g", worst[1], wa[1], wb[1]);
    CHECK_MSG(worst[2] <= T_PARTS_REL, "Psi - zeta max rel error %.3g at a = %.17g, b = %.17g", worst[2], wa[2], wb[2]);
    printf("Psi: max rel error %.2e; 1 - Psi %.2e; Psi - zeta %.2e (%d pairs, 1e-8 .. 1e8)\n", worst[0], worst[1],
           worst[2], count);

    /* closed forms */
    CHECK(dvr__int_psi(0, 0) == 1);
    for (j = 0; j < nv; j++) {
        double a = vals[j];
        if (a == 0) continue;
        CHECK_NEAR(dvr__int_psi(a, a) / (-expm1(-a) / a), 1, 2e-15);
        /* a = 0: integral exp(-b t^2/2) = sqrt(pi/(2b)) erf(sqrt(b/2)) */
        CHECK_NEAR(dvr__int_psi(0, a) / (sqrt(3.14159265358979323846 / (2 * a)) * erf(sqrt(a / 2))), 1, 3e-15);
    }
    CHECK(dvr__int_psi(HUGE_VAL, 1) == 0);
    CHECK(dvr__int_psi(1, HUGE_VAL) == 0);
    CHECK(dvr__int_psi(1e300, 1e300) >= 0 && dvr__int_psi(1e300, 1e300) < 1e-299);
    CHECK(dvr__int_psi(5e-324, 0) == 1);
    CHECKS_RAN(t0, N_PSI_CHECKS, "Psi against long-double quadrature");
}

/* ---- the table ------------------------------------------------------------- */

static void test_table(void)
{
    static const int sizes[3] = { 128, 256, 512 };
    /* measured maxima: max(a,b) <= 10: 8.9e-5, 2.2e-5, 5.6e-6 (O(h^2));
       all a, b in [0, 1e8]: 2.8e-2, 2.0e-2, 1.4e-2 (O(h^1/2): Psi(a, b) ~
       sqrt(pi/(2b)) = sqrt(pi (1-g)/(2g)) for small a, a square root at
       g_b -> 1 that no bilinear cell resolves) */
    static const double bound_small[3] = { 1.5e-4, 4e-5, 1e-5 }, bound_all[3] = { 4e-2, 3e-2, 2e-2 };
    int si;
    for (si = 0; si < 3; si++) {
        int n = sizes[si], i;
        double *tab = (double *)malloc(sizeof(double) * (size_t)n * (size_t)n);
        double worst_small = 0, worst_all = 0, worst_floor = 0, worst_node = 0;
        CHECK_MSG(tab != NULL, "out of memory for a %d x %d Psi table", n, n);
        if (!tab) continue;
        dvr__int_psi_table_build(tab, n);
        for (i = 0; i < 200000; i++) {
            int small = i % 2;
            double a = small ? 10 * urand() : (urand() < 0.1 ? 0 : lrand(-8, 8));
            double b = small ? 10 * urand() : (urand() < 0.1 ? 0 : lrand(-8, 8));
            double p = dvr__int_psi(a, b), e = fabs(dvr__int_psi_table(tab, n, a, b) - p);
            if (small) {
                int ia = (int)(a / (1 + a) * (n - 1)), ib = (int)(b / (1 + b) * (n - 1));
                double ef = fabs(tab[ia * n + ib] - p);    /* VTK: the entry below */
                if (e > worst_small) worst_small = e;
                if (ef > worst_floor) worst_floor = ef;
            }
            if (e > worst_all) worst_all = e;
        }
        for (i = 0; i < n - 1; i += 7) {                   /* at the nodes: the entry */
            int j = (i * 5 + 3) % (n - 1);
            double gi = (double)i / (n - 1), gj = (double)j / (n - 1);
            double a = gi / (1 - gi), b = gj / (1 - gj);
            double e = fabs(dvr__int_psi_table(tab, n, a, b) - dvr__int_psi(a, b));
            if (e > worst_node) worst_node = e;
        }
        CHECK_MSG(worst_small <= bound_small[si], "table n=%d, max(a,b) <= 10: error %.3g > %.3g", n,
                  worst_small, bound_small[si]);
        CHECK_MSG(worst_all <= bound_all[si], "table n=%d: error %.3g > %.3g", n, worst_all, bound_all[si]);
        CHECK_MSG(worst_small * 50 < worst_floor, "table n=%d: bilinear %.3g is not far better than floor %.3g", n,
                  worst_small, worst_floor);
        CHECK_MSG(worst_node <= 1e-15, "table n=%d: %.3g at the nodes", n, worst_node);
        CHECK(dvr__int_psi_table(tab, n, 0, 0) == 1);
        CHECK(dvr__int_psi_table(tab, n, HUGE_VAL, 3) == 0);
        printf("table n=%d: max abs error %.2e for max(a,b) <= 10 (floor lookup: %.2e), %.2e over [0, 1e8]\n", n,
               worst_small, worst_floor, worst_all);
        free(tab);
    }
}

/* ---- segments -------------------------------------------------------------- */

/* The oracle for every segment below: tools/raycast_ref.h's converged
   segment, ref_segment_converged: adaptive Gauss-Kronrod 7-15 in long
   double on the definition, tolerance 1e-13 absolute per channel
   (REF_SEG_TOL, the sum of its |K15 - G7| estimates). It shares no code
   with dvr.h's rules (a library checked against a routine of its own can
   share its mistakes).

   Its limits, measured: its tolerance is absolute, while its integrand
   L C tau exp(-E), with the TF looked up at x = sf + (sb - sf) u, carries
   long-double rounding that grows with L tau and with |x| / w for a TF
   interval of width w (x is rounded at its own magnitude, the lookup
   divides by w). Where that noise exceeds 1e-13 no bisection meets the
   tolerance: it bisects towards depth 60 (2^60 intervals) and does not
   finish. On a ramp over [0, 1], L tau = 1e6 converges in ~500
   evaluations and 1e7 does not finish; inside a 5.4e-5-wide TF interval
   at x = 0.53, L tau = 4.7e3 converges and 9.5e3 takes 7e7 evaluations.
   The random segments below reach L tau = 1e11 and peaks 1e-7 wide. So
   the segment is given to it the way its own definition composes:
     - cut at the TF's control points strictly between sf and sb (as it
       cuts too); on each piece tau and colour are linear in the position,
       from the TF's limit at the piece's front (in the direction of the
       walk: at a step, the side the segment goes into) to its limit at the
       back;
     - each piece in stretches of at most ORACLE_DEPTH optical depth (its
       length times the larger tau of its two ends: tau is linear), halving
       in the piece's own parameter (exact);
     - each stretch given to ref_segment_converged as a two-point TF over
       [0, 1] with sf = 0, sb = 1, so its lookup parameter is u itself and
       carries no rounding;
     - composited front to back in long double (C += T C_j, A += T alpha_j,
       T *= T_j), stopping behind an optical depth of ~92 (T < 1e-40).
   The end values of a stretch are rounded to double once (1e-16 relative,
   below the double rounding of any rule under test). The direct call, with
   the whole TF, is cross-checked against this on the typical segments,
   where it is well conditioned (test_segments_random). */
#define ORACLE_DEPTH 1e5

static int oracle_calls;                         /* ref_segment_converged calls, the most for one segment */

/* The TF's limit at x from above (side > 0) or below (side < 0), long
   double; constant outside the control points. */
static void tf_limit(const dvr_tf_point *p, size_t n, double x, int side, long double out[4])
{
    size_t i;
    const dvr_tf_point *a, *b;
    long double f;
    if (side > 0 ? x < p[0].value : x <= p[0].value) a = b = &p[0];
    else if (side > 0 ? x >= p[n - 1].value : x > p[n - 1].value) a = b = &p[n - 1];
    else {
        if (side > 0) {                          /* the last point <= x, the next one > x */
            for (i = n - 1; p[i].value > x; i--) continue;
        } else {                                 /* the first point >= x, the one before < x */
            for (i = 0; p[i].value < x; i++) continue;
            i--;
        }
        a = &p[i];
        b = &p[i + 1];
    }
    f = a == b ? 0 : ((long double)x - a->value) / ((long double)b->value - a->value);
    out[0] = a->r + ((long double)b->r - a->r) * f;
    out[1] = a->g + ((long double)b->g - a->g) * f;
    out[2] = a->b + ((long double)b->b - a->b) * f;
    out[3] = a->tau + ((long double)b->tau - a->tau) * f;
}

typedef struct oracle_acc {
    long double C[3], A, T;
    int calls;
} oracle_acc;

/* A piece of length len whose colour and tau go linearly from front to back. */
static void oracle_piece(oracle_acc *acc, const long double front[4], const long double back[4], long double len)
{
    long double f0 = 0;
    while (f0 < 1 && acc->T > 1e-40L) {
        long double f1 = 1, v0[4], v1[4];
        dvr_tf_point two[2];
        double c[4], Tj;
        int k;
        for (;;) {
            for (k = 0; k < 4; k++) {
                v0[k] = front[k] + (back[k] - front[k]) * f0;
                v1[k] = front[k] + (back[k] - front[k]) * f1;
            }
            if (len * (f1 - f0) * (v0[3] > v1[3] ? v0[3] : v1[3]) <= ORACLE_DEPTH || f1 - f0 < 1e-15L) break;
            f1 = f0 + 0.5L * (f1 - f0);
        }
        two[0].value = 0;
        two[1].value = 1;
        two[0].r = (double)v0[0]; two[0].g = (double)v0[1]; two[0].b = (double)v0[2]; two[0].tau = (double)v0[3];
        two[1].r = (double)v1[0]; two[1].g = (double)v1[1]; two[1].b = (double)v1[2]; two[1].tau = (double)v1[3];
        ref_segment_converged(two, 2, 0, 1, (double)(len * (f1 - f0)), c, &Tj);
        for (k = 0; k < 3; k++) acc->C[k] += acc->T * c[k];
        acc->A += acc->T * c[3];                 /* = 1 - T, without its cancellation for small alpha */
        acc->T *= Tj;
        acc->calls++;
        f0 = f1;
    }
}

static void oracle(const dvr_tf_point *p, size_t n, double sf, double sb, double L, double out[4])
{
    oracle_acc acc;
    long double front[4], back[4];
    memset(&acc, 0, sizeof acc);
    acc.T = 1;
    out[0] = out[1] = out[2] = out[3] = 0;
    if (n == 0 || !(L > 0) || !(L <= DBL_MAX) || sf != sf || sb != sb) return;
    if (sf == sb) {                              /* homogeneous: the TF at sf (at a step, the later point) */
        tf_limit(p, n, sf, 1, front);
        oracle_piece(&acc, front, front, L);
    } else {
        int dir = sb > sf ? 1 : -1;
        long double ds = (long double)sb - sf;
        double x = sf;                           /* the front of the current piece */
        size_t i;
        for (i = 0; i <= n; i++) {
            /* the next control value strictly between x and sb in the walk's
               direction (a repeated value once), or sb */
            size_t j = dir > 0 ? i : n - i;
            double v = i == n ? sb : p[dir > 0 ? j : j - 1].value;
            if (i < n && !(dir > 0 ? v > x && v < sb : v < x && v > sb)) continue;
            tf_limit(p, n, x, dir, front);
            tf_limit(p, n, v, -dir, back);
            oracle_piece(&acc, front, back, L * (((long double)v - x) / ds));
            x = v;
        }
    }
    if (acc.calls > oracle_calls) oracle_calls = acc.calls;
    out[0] = (double)acc.C[0];
    out[1] = (double)acc.C[1];
    out[2] = (double)acc.C[2];
    /* the sum of T alpha_j is accurate where alpha is small, 1 - T where
       it is near 1 (the sum can round past 1 there) */
    out[3] = (double)(acc.T > 0.5L ? acc.A : 1 - acc.T);
}

/* A random TF: 1..11 points in [0, 1], some steps (repeated values), tau
   zero or 10^uniform(tlo, thi); half of them get a narrow peak (width
   10^uniform(wlo, -1.5)) with tau 10^uniform(tlo, thi) and a zero floor. */
static size_t random_tf(dvr_tf_point *p, double tlo, double thi, double wlo)
{
    size_t n = 1 + (size_t)(urand() * 11), i;
    double v[16];
    for (i = 0; i < n; i++) v[i] = urand();
    qsort(v, n, sizeof v[0], cmp_double);
    for (i = 0; i < n; i++) {
        p[i].value = i > 0 && urand() < 0.2 ? p[i - 1].value : v[i];
        p[i].r = urand();
        p[i].g = urand();
        p[i].b = urand();
        p[i].tau = urand() < 0.15 ? 0 : lrand(tlo, thi);
    }
    if (urand() < 0.5) {
        double x = urand(), w = lrand(wlo, -1.5);
        size_t k = 0, m;
        while (k < n && p[k].value < x - w) k++;
        m = k;
        while (m < n && p[m].value <= x + w) m++;
        memmove(&p[k + 3], &p[m], (n - m) * sizeof *p);
        n = n - (m - k) + 3;
        p[k].value = x - w;                      /* floor, peak, floor */
        p[k].r = p[k].g = p[k].b = p[k].tau = 0;
        p[k + 2] = p[k];
        p[k + 2].value = x + w;
        p[k + 1].value = x;
        p[k + 1].r = 1;
        p[k + 1].g = 0.5;
        p[k + 1].b = 0;
        p[k + 1].tau = lrand(tlo, thi);
    }
    return n;
}

static int valid_rgba(const double c[4])
{
    int k;
    for (k = 0; k < 4; k++)
        if (!isfinite(c[k]) || c[k] < 0) return 0;
    return c[3] <= 1;
}

static double max_diff(const double x[4], const double y[4])
{
    double m = 0;
    int k;
    for (k = 0; k < 4; k++)
        if (fabs(x[k] - y[k]) > m) m = fabs(x[k] - y[k]);
    return m;
}

/* Is the direct call ref_segment_converged(p, n, sf, sb, L) well
   conditioned, so that it finishes (see oracle)? L tau_max (1 + 1/w) <=
   1e4 for the narrowest TF interval w it looks up in: 200 times below the
   ramp measured to converge (2e6), 9000 times below the narrow interval
   (8.7e7). */
static int direct_call_safe(const dvr_tf_point *p, size_t n, double sf, double sb, double L)
{
    double lo = sf < sb ? sf : sb, hi = sf < sb ? sb : sf, tmax = 0, wmin = 1;
    size_t i;
    for (i = 0; i < n; i++) {
        if (p[i].tau > tmax) tmax = p[i].tau;
        /* an interval [p[i], p[i+1]] the segment's values reach */
        if (i + 1 < n && p[i + 1].value > p[i].value && p[i + 1].value > lo && p[i].value < hi
            && p[i + 1].value - p[i].value < wmin)
            wmin = p[i + 1].value - p[i].value;
    }
    return L * tmax * (1 + 1 / wmin) <= 1e4;
}

static void test_segments_random(void)
{
    static const int n_table = 512;
    double *tab = (double *)malloc(sizeof(double) * n_table * n_table);
    double worst = 0, worst_est = 0, worst_tab = 0, worst_tab_typ = 0, worst_direct = 0;
    int it, dist, cases = 0, direct = 0;
    CHECK_MSG(tab != NULL, "out of memory for the Psi table");
    if (!tab) return;
    dvr__int_psi_table_build(tab, n_table);
    for (dist = 0; dist < 3; dist++) {
        for (it = 0; it < 1500; it++) {
            dvr_tf_point p[20], white[20];
            size_t n, k;
            double sf, sb, L, ex[4], rf[4], tb[4], av[4], wh[4], est, e, tlo, thi;
            /* 0: extinctions 1e-8 .. 1e8, L 1e-3 .. 10; 1: L 1e-6 .. 1e3 and
               peaks down to 1e-7 wide; 2: typical (tau 1e-2 .. 10, L .. 1) */
            tlo = dist == 2 ? -2 : -8;
            thi = dist == 2 ? 1 : 8;
            n = random_tf(p, tlo, thi, dist == 1 ? -7 : -4);
            sf = urand() * 1.4 - 0.2;
            sb = urand() < 0.1 ? sf : urand() * 1.4 - 0.2;
            L = dist == 0 ? lrand(-3, 1) : dist == 1 ? lrand(-6, 3) : lrand(-3, 0);
            if (urand() < 0.1) sf = p[(size_t)(urand() * n)].value;   /* on a point (maybe a step) */
            if (urand() < 0.1) sb = p[(size_t)(urand() * n)].value;
            dvr__int_segment_exact(p, n, sf, sb, L, ex);
            oracle(p, n, sf, sb, L, rf);
            /* The oracle's convergence on this very segment: with every
               colour 1 its quadrature of L tau exp(-E) must equal its
               alpha = 1 - exp(-E(1)), which it takes in closed form (E is
               quadratic on each piece), not by quadrature. Same tau, same
               cuts, same adaptive subdivision: a quadrature that had not
               converged here would show. */
            for (k = 0; k < n; k++) {
                white[k] = p[k];
                white[k].r = white[k].g = white[k].b = 1;
            }
            oracle(white, n, sf, sb, L, wh);
            est = fabs(wh[0] - wh[3]);
            /* The decomposition against the oracle's own walk (the whole
               TF in one call), where that call is well conditioned. */
            if (direct_call_safe(p, n, sf, sb, L)) {
                double dc[4];
                ref_segment_converged(p, n, sf, sb, L, dc, NULL);
                if (max_diff(dc, rf) > worst_direct) worst_direct = max_diff(dc, rf);
                direct++;
            }
            dvr__int_segment_table(tab, n_table, p, n, sf, sb, L, tb);
            avg_rule(p, n, sf, sb, L, av);
            e = max_diff(ex, rf);
            CHECK_MSG(e < T_SEG_ABS, "exact vs reference %.3g (expected < %g): sf %.17g sb %.17g L %.17g", e,
                      T_SEG_ABS, sf, sb, L);
            CHECK_MSG(valid_rgba(ex) && valid_rgba(rf) && valid_rgba(tb) && valid_rgba(av),
                      "invalid rgba: sf %.17g sb %.17g L %.17g: exact %d reference %d (%g %g %g %g) table %d average %d",
                      sf, sb, L, valid_rgba(ex), valid_rgba(rf), rf[0], rf[1], rf[2], rf[3], valid_rgba(tb),
                      valid_rgba(av));
            if (e > worst) worst = e;
            if (est > worst_est) worst_est = est;
            if (max_diff(tb, rf) > worst_tab) worst_tab = max_diff(tb, rf);
            if (dist == 2 && max_diff(tb, rf) > worst_tab_typ) worst_tab_typ = max_diff(tb, rf);
            cases++;
        }
    }
    CHECK_MSG(worst < T_SEG_TIGHT, "exact vs reference: worst %.3g, expected < %g", worst, T_SEG_TIGHT);
    /* both are the oracle converged to 1e-13: they agree to 1e-12 */
    CHECK_MSG(worst_direct < 1e-12, "reference cut by this test vs one direct call: %.3g, expected < 1e-12",
              worst_direct);
    CHECK_MSG(direct >= 1000, "only %d of %d segments compared with a direct call (expected >= 1000)", direct,
              cases);
    CHECK_MSG(worst_est < 1e-12, "reference: white-TF colour differs from its closed-form alpha by up to %.3g "
              "(expected < 1e-12: the reference has not converged)", worst_est);
    /* measured: 1.4e-2 over all (large optical depths; see test_table), 1.1e-6 typical */
    CHECK_MSG(worst_tab < 3e-2, "table rule (512) vs reference: worst %.3g", worst_tab);
    CHECK_MSG(worst_tab_typ < 1e-5, "table rule (512) vs reference, typical: worst %.3g", worst_tab_typ);
    printf("segments: exact vs reference max abs %.2e (%d random segments; reference white-TF colour vs "
           "its alpha <= %.2e; vs a direct call %.2e on %d; up to %d calls a segment); "
           "table (512) max abs %.2e, typical %.2e\n", worst, cases, worst_est, worst_direct, direct,
           oracle_calls, worst_tab, worst_tab_typ);
    free(tab);
}

/* Splitting a segment at an interior point and compositing the two halves
   must give the whole (the exact rule is exact, so this holds to rounding). */
static void test_segments_split(void)
{
    double worst = 0;
    int it;
    for (it = 0; it < 3000; it++) {
        dvr_tf_point p[20];
        size_t n = random_tf(p, -3, 3, -4);
        double sf = urand() * 1.4 - 0.2, sb = urand() * 1.4 - 0.2, L = lrand(-2, 1), u = urand();
        double sm = sf + u * (sb - sf), w[4], f[4], b[4], c[4];
        int k;
        dvr__int_segment_exact(p, n, sf, sb, L, w);
        dvr__int_segment_exact(p, n, sf, sm, u * L, f);
        dvr__int_segment_exact(p, n, sm, sb, (1 - u) * L, b);
        for (k = 0; k < 3; k++) c[k] = f[k] + (1 - f[3]) * b[k];
        c[3] = 1 - (1 - f[3]) * (1 - b[3]);
        if (max_diff(w, c) > worst) worst = max_diff(w, c);
    }
    /* the split point moves by rounding: sm and u L are not exact */
    CHECK_MSG(worst < 1e-10, "split and composite differ by %.3g", worst);
}

static void test_segments_closed_forms(void)
{
    dvr_tf_point c1[1] = { { 0.5, 0.2, 0.4, 0.6, 1.5 } };
    dvr_tf_point st[2] = { { 0.5, 1, 0, 0, 1 }, { 0.5, 0, 1, 0, 2 } };  /* a step at 0.5 */
    dvr_tf_point ramp[2] = { { 0, 1, 1, 1, 0 }, { 1, 1, 1, 1, 4 } };    /* tau = 4 v */
    double o[4], r[4], e;
    int k;
    /* constant TF: rgb alpha and alpha = 1 - exp(-tau L), every rule */
    dvr__int_segment_exact(c1, 1, 0.1, 0.9, 0.7, o);
    e = -expm1(-1.5 * 0.7);
    CHECK_NEAR(o[3], e, 3e-16);
    CHECK_NEAR(o[0], 0.2 * e, 3e-16);
    CHECK_NEAR(o[2], 0.6 * e, 3e-16);
    avg_rule(c1, 1, 0.1, 0.9, 0.7, r);
    CHECK(max_diff(o, r) < 3e-16);
    /* the oracle, both ways, on the same closed form */
    ref_segment_converged(c1, 1, 0.1, 0.9, 0.7, r, NULL);
    CHECK_MSG(fabs(r[3] - e) < 3e-16 && fabs(r[1] - 0.4 * e) < 1e-15,
              "reference on a constant TF: alpha %.17g g %.17g, expected %.17g %.17g", r[3], r[1], e, 0.4 * e);
    oracle(c1, 1, 0.1, 0.9, 0.7, r);
    CHECK_MSG(fabs(r[3] - e) < 3e-16 && fabs(r[1] - 0.4 * e) < 1e-15,
              "reference in stretches on a constant TF: alpha %.17g g %.17g, expected %.17g %.17g", r[3], r[1], e,
              0.4 * e);
    /* opaque at once (tau L = 1e9): the colour is the TF's. The direct
       call does not finish here (see oracle); in stretches it does */
    {
        dvr_tf_point h1[1] = { { 0.5, 0.2, 0.4, 0.6, 1e8 } };
        oracle(h1, 1, 0.1, 0.9, 10, r);
        CHECK_MSG(fabs(r[3] - 1) < 1e-15 && fabs(r[0] - 0.2) < 1e-15 && fabs(r[2] - 0.6) < 1e-15,
                  "reference in stretches, tau L = 1e9: %.17g %.17g %.17g %.17g, expected 0.2 0.4 0.6 1", r[0],
                  r[1], r[2], r[3]);
    }
    /* thin: relative accuracy kept */
    dvr__int_segment_exact(c1, 1, 0.1, 0.9, 1e-12, o);
    CHECK_NEAR(o[3] / 1.5e-12, 1, 1e-12);
    CHECK_NEAR(o[1] / o[3], 0.4, 1e-15);
    /* the step: ascending from it, the later point; descending from it, the
       earlier; crossing it, the two halves composited */
    dvr__int_segment_exact(st, 2, 0.5, 0.8, 1, o);
    CHECK_NEAR(o[1], -expm1(-2.0), 3e-16);
    CHECK(o[0] == 0);
    dvr__int_segment_exact(st, 2, 0.5, 0.2, 1, o);
    CHECK_NEAR(o[0], -expm1(-1.0), 3e-16);
    CHECK(o[1] == 0);
    dvr__int_segment_exact(st, 2, 0.2, 0.8, 1, o);
    CHECK_NEAR(o[0], -expm1(-0.5), 3e-16);
    CHECK_NEAR(o[1], exp(-0.5) * -expm1(-1.0), 3e-16);
    CHECK_NEAR(o[3], -expm1(-1.5), 3e-16);
    dvr__int_segment_exact(st, 2, 0.8, 0.2, 1, o);
    CHECK_NEAR(o[1], -expm1(-1.0), 3e-16);
    CHECK_NEAR(o[0], exp(-1.0) * -expm1(-0.5), 3e-16);
    dvr__int_segment_exact(st, 2, 0.5, 0.5, 1, o);                 /* sf == sb: the lookup */
    CHECK_NEAR(o[1], -expm1(-2.0), 3e-16);
    ref_segment_converged(st, 2, 0.5, 0.2, 1, r, NULL);
    dvr__int_segment_exact(st, 2, 0.5, 0.2, 1, o);
    CHECK_MSG(max_diff(o, r) < 1e-15, "descending from a step: exact (%.17g %.17g %.17g %.17g), reference (%.17g "
              "%.17g %.17g %.17g)", o[0], o[1], o[2], o[3], r[0], r[1], r[2], r[3]);
    /* linear tau = 4v from v = 0 to 1 over L = 1, white: alpha = 1 - exp(-2) */
    dvr__int_segment_exact(ramp, 2, 0, 1, 1, o);
    CHECK_NEAR(o[3], -expm1(-2.0), 3e-16);
    for (k = 0; k < 3; k++) CHECK_NEAR(o[k], o[3], 3e-16);        /* white: c = alpha */
    /* one piece: dvr__int_piece with constant values */
    {
        double cf[3] = { 0.3, 0.6, 0.9 }, rgba[4], z = dvr__int_piece(2, cf, 2, cf, 0.25, rgba);
        CHECK_NEAR(z, exp(-0.5), 3e-16);
        CHECK_NEAR(rgba[3], -expm1(-0.5), 3e-16);
        CHECK_NEAR(rgba[2], 0.9 * -expm1(-0.5), 3e-16);
    }
    /* a TF whose points all share one value: a step from the first to the last */
    {
        dvr_tf_point all[3] = { { 0.5, 1, 0, 0, 1 }, { 0.5, 0, 0, 1, 7 }, { 0.5, 0, 1, 0, 2 } };
        dvr__int_segment_exact(all, 3, 0.2, 0.8, 1, o);
        dvr__int_segment_exact(st, 2, 0.2, 0.8, 1, r);
        CHECK(max_diff(o, r) < 3e-16);
        ref_segment_converged(all, 3, 0.2, 0.8, 1, r, NULL);
        CHECK_MSG(max_diff(o, r) < 1e-15, "three points at one value: exact (%.17g %.17g %.17g %.17g), reference "
                  "(%.17g %.17g %.17g %.17g)", o[0], o[1], o[2], o[3], r[0], r[1], r[2], r[3]);
    }
}

static void test_segments_degenerate(void)
{
    dvr_tf_point p[3] = { { 0, 0.1, 0.2, 0.3, 1e8 }, { 0.5, 1, 1, 1, 0 }, { 1, 0.5, 0, 1, 3 } };
    double o[4], r[4], t[4], tab[4 * 4];
    double hostile[][3] = {
        { 0.2, 0.7, 0 }, { 0.2, 0.7, -1 }, { 0.3, 0.3, 0 }, { 0.3, 0.3, 1 },
        { NAN, 0.5, 1 }, { 0.5, NAN, 1 }, { 0.2, 0.7, NAN }, { 0.2, 0.7, HUGE_VAL },
        { 0.2, 0.7, DBL_MAX }, { -1e300, 1e300, 1 }, { 0, 1e-300, 1 }, { 0.2, 0.7, 1e-300 },
        { 0.5, 0.5, DBL_MAX }, { 1e-320, 0, 1e300 },
    };
    size_t i;
    dvr__int_psi_table_build(tab, 4);
    for (i = 0; i < sizeof hostile / sizeof hostile[0]; i++) {
        double sf = hostile[i][0], sb = hostile[i][1], L = hostile[i][2];
        dvr__int_segment_exact(p, 3, sf, sb, L, o);
        avg_rule(p, 3, sf, sb, L, r);
        dvr__int_segment_table(tab, 4, p, 3, sf, sb, L, t);
        CHECK_MSG(valid_rgba(o) && valid_rgba(r) && valid_rgba(t), "case %zu: exact %g %g %g %g", i, o[0], o[1],
                  o[2], o[3]);
        if (!(L > 0) || sf != sf || sb != sb) {
            CHECK_MSG(o[0] == 0 && o[1] == 0 && o[2] == 0 && o[3] == 0, "case %zu: not empty", i);
            CHECK(r[3] == 0 && t[3] == 0);
        }
    }
    dvr__int_segment_exact(p, 0, 0.2, 0.7, 1, o);                  /* no points */
    CHECK(o[3] == 0);
    ref_segment_converged(p, 3, 0.2, 0.7, 0, o, NULL);
    CHECK(o[3] == 0);
}

/* The paper's average rule misses a narrow peak between sf and sb; the
   exact rule does not. If this stops failing for the average rule, the
   comparison has lost its meaning. */
static void test_average_misses_peak(void)
{
    dvr_tf_point peak[3] = { { 0.29, 0, 0, 0, 0 }, { 0.3, 1, 0.5, 0, 100 }, { 0.31, 0, 0, 0, 0 } };
    double av[4], ex[4], rf[4];
    avg_rule(peak, 3, 0, 1, 1, av);
    dvr__int_segment_exact(peak, 3, 0, 1, 1, ex);
    ref_segment_converged(peak, 3, 0, 1, 1, rf, NULL);
    /* optical depth of the peak: 100 * 0.01 = 1 */
    CHECK_NEAR(ex[3], -expm1(-1.0), 1e-15);
    CHECK_MSG(max_diff(ex, rf) < 1e-12, "narrow peak: exact %.3g from the reference, expected < 1e-12",
              max_diff(ex, rf));
    CHECK_MSG(max_diff(av, rf) > 0.5, "average rule error only %.3g on a narrow peak", max_diff(av, rf));
    CHECK(av[3] == 0);
    /* on a linear TF the average rule gets alpha right (tau is linear, so
       its mean is exact) but not the colour: emission near the front is
       seen through less material (measured 1.95e-3 here) */
    {
        dvr_tf_point lin[2] = { { 0, 0, 0, 1, 0.5 }, { 1, 1, 0, 0, 1.5 } };
        avg_rule(lin, 2, 0.4, 0.6, 0.5, av);
        dvr__int_segment_exact(lin, 2, 0.4, 0.6, 0.5, ex);
        CHECK_NEAR(av[3], ex[3], 1e-15);
        CHECK(fabs(av[0] - ex[0]) > 1e-3 && fabs(av[0] - ex[0]) < 3e-3);
        CHECK(ex[2] > av[2]);                                      /* the front is blue */
    }
}

int main(void)
{
    test_erfcx_dawson();
    test_psi();
    test_table();
    test_segments_closed_forms();
    test_segments_degenerate();
    test_segments_split();
    test_segments_random();
    test_average_misses_peak();
    return test_summary();
}
