/* wip_integrate.h - exact segment integration for dvr, to be pasted into
   dvr.h as a section. Needs dvr_tf_point: include dvr.h first (without
   DVR_IMPLEMENTATION is enough), then this file. Tests:
   tests/test_integrate.c.

   THE MODEL (anchors.md §1-§2). Emission-absorption, particle form. Along a
   segment of world length L, s in [0, L] from the front, the scalar is
   linear from sf to sb, tau(s) and the colour C(s) come from the transfer
   function (piecewise linear in the scalar, constant beyond the end points,
   a repeated value a step whose later point holds at and above it), and

       I = integral_0^L C(s) tau(s) exp(-integral_0^s tau) ds,
       T = exp(-integral_0^L tau),   output (I premultiplied, alpha = 1 - T).

   FUNCTIONS (all static; out_rgba: premultiplied r, g, b, then alpha)
     void   dvr__int_segment_average(tf, n, sf, sb, L, out_rgba)
              the paper's rule: TF at (sf+sb)/2, alpha = 1 - exp(-tau L)
     void   dvr__int_segment_exact(tf, n, sf, sb, L, out_rgba)
              split at every control point strictly between sf and sb (a
              step: different values left and right of the split), each
              piece in closed form (dvr__int_piece), composited front to back
     void   dvr__int_segment_table(table, tn, tf, n, sf, sb, L, out_rgba)
              the same with Psi from a TF-independent table (partial
              pre-integration, Moreland & Angel 2004), bilinear lookup
     double dvr__int_segment_reference(tf, n, sf, sb, L, out_rgba)
              the definition by adaptive Gauss-Kronrod quadrature in long
              double, TF evaluated pointwise, tolerance 1e-12; returns its
              error estimate. For tests: ~15 us to 0.3 ms per segment
     double dvr__int_piece(tau_f, c_f[3], tau_b, c_b[3], l, out_rgba)
              one piece with linear tau and colour; returns zeta = 1 - alpha
     double dvr__int_psi(a, b)
     void   dvr__int_psi_table_build(table, tn)     tn*tn doubles, caller's
     double dvr__int_psi_table(table, tn, a, b)
     double dvr__int_erfcx(x), dvr__int_dawson(x)
   tf: n >= 0 points, values non-decreasing (dvr__tf_check's rules). An
   empty segment (L <= 0, L or an end NaN, n == 0) gives 0, 0, 0, 0; sf ==
   sb gives the homogeneous segment at the TF's value there. Output is
   finite with alpha in [0, 1] and colour >= 0 for any such input.

   ONE PIECE (anchors.md §2 item 2). Optical depths a = tau_f l, b = tau_b l
   at its ends, zeta = exp(-(a+b)/2), alpha = 1 - zeta,
       Psi(a,b) = integral_0^1 exp(-a t - (b-a) t^2/2) dt,
       c = C_b (Psi - zeta) + C_f (1 - Psi).
   1 - Psi and Psi - zeta are computed each without cancellation where it
   matters (thin pieces keep c/alpha = C to 1e-15, not 1e-16/alpha).

   PSI, by branch (dvr__int_psi_eval), m = max(a, b), d = b - a:
     m <= 0.08     a Taylor series in a and b to order 9, no exp at all
                   (truncation <= 1.5e-16 relative to 1 - Psi)
     m <= 1        8-point Gauss-Legendre on the smooth integrand (measured
                   1.3e-16; 8 points are good to 1e-16 only up to m = 1:
                   4.8e-11 at 4, 3.6e-8 at 8)
     |d| <= 1e-3   about the homogeneous case: Psi = sum_k (-d/2)^k/k!
                   M_2k(a), M_k = integral t^k exp(-a t) dt, M_0 =
                   -expm1(-a)/a (a > 0.999 here, so the upward recurrence
                   for M_k is stable enough), to k = 4
     d > 0         Psi = sqrt(pi)/s (erfcx(a/s) - zeta erfcx(b/s)), s = sqrt(2d)
     d < 0         Psi = 2/s (D(a/s) - zeta D(b/s)), s = sqrt(-2d), D Dawson
   zeta enters the closed forms directly: exp(x_a^2 - x_b^2) from the
   scaled arguments cancels catastrophically (anchors.md §3). In the
   closed-form branches a + b > 1, so the two terms cancel by at most ~2.5x.
   An infinite a or b gives Psi = 0.

   ERFCX, DAWSON. For 0 <= x < 10: Taylor series about the nearest x0 =
   k/8 (|x - x0| <= 1/16, 13 terms) from the function's value at x0 (a
   table of 81 values from 40-digit mpmath, rounded) and the recurrences of
   erfcx' = 2x erfcx - 2/sqrt(pi) and D' = 1 - 2x D. For x >= 10: the
   asymptotic series, 14 terms (the next < 1e-17). x < 0 by symmetry.

   MEASURED ACCURACY (max relative error; mpmath at 40-60 digits, and the
   long double references in the tests)
     erfcx 5.7e-16, Dawson 5.6e-16     15,000 points in [0, 1e8]
     Psi 8.9e-16                        14,000 (a, b): 0, 1e-8 .. 1e8 grid,
                                        a == b, b = a +- 1e-7 .. 1e-3, random
     1 - Psi 2.7e-15, Psi - zeta 3.3e-15
     exact rule vs reference            3e-15 absolute per channel, 60,000
                                        random segments (steps, peaks down
                                        to 1e-7 wide, tau 1e-8 .. 1e8, L
                                        1e-6 .. 1e3)
     Psi table, bilinear, max abs       max(a,b) <= 10       all of [0, 1e8]
                 n = 128                8.9e-5               2.8e-2
                 n = 256                2.2e-5               2.0e-2
                 n = 512                5.6e-6               1.4e-2
       (floor lookup as in VTK, n = 512: 4.7e-3 for max(a,b) <= 10). Beyond
       ~10 the error decays only as n^-1/2: for small a, Psi ~ sqrt(pi/2b)
       = sqrt(pi (1-g)/(2g)) in g = b/(1+b), a square root at g -> 1 that
       bilinear cells cannot follow. Indexing b by sqrt(b)/(1+sqrt(b))
       instead measured 3.2e-4 over [0, 1e8] and 4.2e-6 for <= 10 at 512.

   COST (ns per segment, this machine, gcc -O2, random segments through a
   6-point TF; a few control points crossed):
                                       average   exact   table(512)
     thin   (|sb-sf| ~ 0.03, depth ~0.01)   16       52       44
     medium (|sb-sf| ~ 0.03, depth ~0.3)    23       85       53
     thick  (|sb-sf| ~ 0.03, depth ~10)     27       93       49
     wide   (2.6 pieces, depth ~1)          28      190       97

   Per-segment functions allocate nothing, keep no state, and compute in
   double (the reference in long double). */
#ifndef DVR_WIP_INTEGRATE_H
#define DVR_WIP_INTEGRATE_H

#include <float.h>
#include <math.h>
#include <stddef.h>

#define DVR__INT_SERIES_MAX 0.08     /* Taylor series for max(a, b) <= this */
#define DVR__INT_GL_N 8              /* Gauss-Legendre points ... */
#define DVR__INT_GL_MAX 1.0          /* ... for max(a, b) <= this */
#define DVR__INT_HOMOGENEOUS_D 1e-3  /* series about d = 0 for |b - a| <= this */
#define DVR__INT_REF_TOL 1e-12       /* the reference's tolerance, absolute */

/* ---- tables ---------------------------------------------------------- */

/* erfcx(k/8) and D(k/8), k = 0..80, from 40-digit mpmath values. */
static const double dvr__int_erfcx_tab[81] = {
    1.00000000000000000e+00, 8.73221845082150838e-01, 7.70346547730996756e-01, 6.85857233101292874e-01,
    6.15690344192925898e-01, 5.56813880873362477e-01, 5.06937650293144859e-01, 4.64311583202669020e-01,
    4.27583576155806999e-01, 3.95698079552995907e-01, 3.67822916452361093e-01, 3.43295889862125392e-01,
    3.21585416454317485e-01, 3.02261209363485939e-01, 2.84972234737436381e-01, 2.69429985164670427e-01,
    2.55395676310505748e-01, 2.42670364612654538e-01, 2.31087258730391876e-01, 2.20505692204906678e-01,
    2.10806364061143586e-01, 2.01887554546017006e-01, 1.93662096279068691e-01, 1.86054934684471096e-01,
    1.79001151181389956e-01, 1.72444352102173598e-01, 1.66335348426821877e-01, 1.60631068126544402e-01,
    1.55293655608894299e-01, 1.50289722474269360e-01, 1.45589721275038553e-01, 1.41167419763051805e-01,
    1.36999457625061383e-01, 1.33064971241208252e-01, 1.29345274785987924e-01, 1.25823588194988067e-01,
    1.22484804273841424e-01, 1.19315288627133323e-01, 1.16302707210247311e-01, 1.13435877214740494e-01,
    1.10704637733068628e-01, 1.08099737246547464e-01, 1.05612735468891800e-01, 1.03235917478156927e-01,
    1.00962218399499093e-01, 9.87851571734075368e-02, 9.66987781697139226e-02, 9.46975995953630301e-02,
    9.27765678005383482e-02, 9.09310167188368546e-02, 8.91566317872743846e-02, 8.74494177846224935e-02,
    8.58056701048946074e-02, 8.42219490491401823e-02, 8.26950567750530663e-02, 8.12220165918880049e-02,
    7.98000543291529363e-02, 7.84265815426160168e-02, 7.70991803512598994e-02, 7.58155897246976795e-02,
    7.45736930628766864e-02, 7.33715069291729916e-02, 7.22071708146697633e-02, 7.10789378258943755e-02,
    6.99851662008809244e-02, 6.89243115693934094e-02, 6.78949198827205613e-02, 6.68956209468268143e-02,
    6.59251224999803515e-02, 6.49822047824194782e-02, 6.40657155512801418e-02, 6.31745654989950695e-02,
    6.23077240377746810e-02, 6.14642154166680638e-02, 6.06431151411436567e-02, 5.98435466681798561e-02,
    5.90646783525638902e-02, 5.83057206225054553e-02, 5.75659233648154675e-02, 5.68445735018120388e-02,
    5.61409927438225875e-02,
};
static const double dvr__int_dawson_tab[81] = {
    0.00000000000000000e+00, 1.23706018482839727e-01, 2.39839163562898222e-01, 3.41744255190610080e-01,
    4.24436383502022285e-01, 4.85062464208081412e-01, 5.23012767744518214e-01, 5.39698982896528956e-01,
    5.38079506912768402e-01, 5.22050495018007710e-01, 4.95827073964326126e-01, 4.63416940153956403e-01,
    4.28249071085398614e-01, 3.92976615397290674e-01, 3.59436420671742918e-01, 3.28724703146286990e-01,
    3.01340388923791946e-01, 2.77351855894004684e-01, 2.56554262844849168e-01, 2.38598345334465001e-01,
    2.23083722167435494e-01, 2.09618404432927785e-01, 1.97850947174154523e-01, 1.87483202035948288e-01,
    1.78271030610558295e-01, 1.70018710091576680e-01, 1.62570914560687008e-01, 1.55804555130853783e-01,
    1.49621593080756482e-01, 1.43943200223658668e-01, 1.38705239593591212e-01, 1.33854865705937853e-01,
    1.29348001236005122e-01, 1.25147468075508667e-01, 1.21221594294323651e-01, 1.17543163437397846e-01,
    1.14088610226824982e-01, 1.10837395206785441e-01, 1.07771511180244500e-01, 1.04875088322257559e-01,
    1.02134074424276841e-01, 9.95359732494679461e-02, 9.70696284732018855e-02, 9.47250438275885204e-02,
    9.24932323107547638e-02, 9.03660889502699294e-02, 8.83362828144753087e-02, 8.63971648702118178e-02,
    8.45426889745438531e-02, 8.27673438192902955e-02, 8.10660940610117287e-02, 7.94343291945253105e-02,
    7.78678189860698700e-02, 7.63626744884289832e-02, 7.49153138262156071e-02, 7.35224320738558368e-02,
    7.21809746582362938e-02, 7.08881138076120076e-02, 6.96412276421706916e-02, 6.84378815627093851e-02,
    6.72758116446306176e-02, 6.61529097868317068e-02, 6.50672104005724228e-02, 6.40168784532880591e-02,
    6.30001987075533842e-02, 6.20155660167933873e-02, 6.10614765575278814e-02, 6.01365198934565651e-02,
    5.92393717799721414e-02, 5.83687876290880578e-02, 5.75235965645783665e-02, 5.67026960055945148e-02,
    5.59050467243504615e-02, 5.51296683298227175e-02, 5.43756351349383646e-02, 5.36420723695401891e-02,
    5.29281527056256473e-02, 5.22330930650388922e-02, 5.15561516830262898e-02, 5.08966254039053753e-02,
    5.02538471875985313e-02,
};

/* 8-point Gauss-Legendre on [0, 1], from 40-digit mpmath nodes and weights. */
static const double dvr__int_gl_t[8] = {
    1.98550717512318842e-02, 1.01666761293186636e-01, 2.37233795041835505e-01, 4.08282678752175110e-01,
    5.91717321247824946e-01, 7.62766204958164495e-01, 8.98333238706813364e-01, 9.80144928248768088e-01,
};
static const double dvr__int_gl_w[8] = {
    5.06142681451881293e-02, 1.11190517226687241e-01, 1.56853322938943635e-01, 1.81341891689180995e-01,
    1.81341891689180995e-01, 1.56853322938943635e-01, 1.11190517226687241e-01, 5.06142681451881293e-02,
};

/* Thin pieces: 1 - Psi = sum_{1 <= i+j <= 9} c_ij a^i b^j + O(max(a,b)^10),
   from E(t) = a (t - t^2/2) + b t^2/2 and 1 - Psi = -sum_k (-1)^k/k!
   integral E^k: c_ij = (-1)^(k+1)/(i! j!) integral_0^1 (t - t^2/2)^i
   (t^2/2)^j dt, k = i + j (exact rationals, rounded). Every term of one
   order has the same sign (both basis functions are >= 0), so nothing
   cancels inside an order. By powers of b, each by increasing powers of a;
   the first row starts at a^1. */
static const double dvr__int_ser[54] = {
    3.33333333333333315e-01, -6.66666666666666657e-02, 9.52380952380952467e-03, -1.05820105820105827e-03,
    9.62000962000961955e-05, -7.40000740000739972e-06, 4.93333826667159988e-07, -2.90196368627741191e-08,
    1.52734930856705882e-09,  /* b^0 */
    1.66666666666666657e-01, -7.49999999999999972e-02, 1.72619047619047630e-02, -2.68683862433862419e-03,
    3.16783910533910537e-04, -3.00986629111629125e-05, 2.39657140698807356e-06, -1.64295531368141665e-07,
    9.89120417473584402e-09,  /* b^1 */
    -2.50000000000000014e-02, 1.19047619047619041e-02, -2.85218253968253952e-03, 4.57702020202020222e-04,
    -5.52904849779849777e-05, 5.35922410922410922e-06, -4.33952855253406713e-07, 3.01813228618407913e-08,  /* b^2 */
    2.97619047619047603e-03, -1.44675925925925918e-03, 3.52483164983164994e-04, -5.73645104895104878e-05,
    7.01338591963592005e-06, -6.86935932225454279e-07, 5.61378245161462428e-08,  /* b^3 */
    -2.89351851851851836e-04, 1.42045454545454539e-04, -3.49043317793317810e-05, 5.72344322344322344e-06,
    -7.04470991120807336e-07, 6.94198625478456484e-08,  /* b^4 */
    2.36742424242424242e-05, -1.16853632478632487e-05, 2.88556929181929182e-06, -4.75287771358543412e-07,
    5.87419345784122601e-08,  /* b^5 */
    -1.66933760683760684e-06, 8.26719576719576754e-07, -2.04780262799564277e-07, 3.38267693164010229e-08,  /* b^6 */
    1.03339947089947094e-07, -5.12900472689075661e-08, 1.27308629348425523e-08,  /* b^7 */
    -5.69889414098972883e-09, 2.83278363733407577e-09,  /* b^8 */
    2.83278363733407588e-10,  /* b^9 */
};

/* ---- erfcx and Dawson ------------------------------------------------- */

static const double dvr__int_inv_k[14] = {
    0, 1.0, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5, 1.0 / 6, 1.0 / 7,
    1.0 / 8, 1.0 / 9, 1.0 / 10, 1.0 / 11, 1.0 / 12, 1.0 / 13
};

/* erfcx(x) = exp(x^2) erfc(x). */
static double dvr__int_erfcx(double x)
{
    if (x < 0) {                                 /* 2 exp(x^2) - erfcx(-x) */
        double y = -x;
        return y > 26.7 ? HUGE_VAL : 2 * exp(y * y) - dvr__int_erfcx(y);
    }
    if (x < 10) {                                /* Taylor about x0 = k/8 */
        int k = (int)(x * 8 + 0.5), j;
        double x0 = k * 0.125, h = x - x0, p = h;
        double cm = dvr__int_erfcx_tab[k];
        double c = 2 * x0 * cm - 1.12837916709551257390;    /* 2/sqrt(pi) */
        double s = cm + c * h;
        for (j = 1; j < 13; j++) {               /* (j+1) c_{j+1} = 2 x0 c_j + 2 c_{j-1} */
            double cn = (2 * x0 * c + 2 * cm) * dvr__int_inv_k[j + 1];
            cm = c;
            c = cn;
            p *= h;
            s += c * p;
        }
        return s;
    }
    if (x > 1e150) return 0.56418958354775628695 / x;      /* 1/sqrt(pi) */
    {   /* asymptotic: (1/(x sqrt(pi))) sum (-1)^k (2k-1)!! / (2x^2)^k */
        double u = 0.5 / (x * x), s = 1;
        int k;
        for (k = 13; k >= 1; k--) s = 1 - (2 * k - 1) * u * s;
        return s * 0.56418958354775628695 / x;
    }
}

/* Dawson's integral D(x) = exp(-x^2) integral_0^x exp(t^2) dt. */
static double dvr__int_dawson(double x)
{
    if (x < 0) return -dvr__int_dawson(-x);
    if (x < 10) {
        int k = (int)(x * 8 + 0.5), j;
        double x0 = k * 0.125, h = x - x0, p = h;
        double cm = dvr__int_dawson_tab[k];
        double c = 1 - 2 * x0 * cm;
        double s = cm + c * h;
        for (j = 1; j < 13; j++) {               /* (j+1) c_{j+1} = -2 x0 c_j - 2 c_{j-1} */
            double cn = -(2 * x0 * c + 2 * cm) * dvr__int_inv_k[j + 1];
            cm = c;
            c = cn;
            p *= h;
            s += c * p;
        }
        return s;
    }
    if (x > 1e150) return 0.5 / x;
    {   /* asymptotic: (1/(2x)) sum (2k-1)!! / (2x^2)^k */
        double u = 0.5 / (x * x), s = 1;
        int k;
        for (k = 13; k >= 1; k--) s = 1 + (2 * k - 1) * u * s;
        return s * 0.5 / x;
    }
}

/* ---- Psi -------------------------------------------------------------- */

/* Everything one piece needs, each computed without cancellation where
   possible: psi, 1 - psi, psi - zeta, zeta = exp(-(a+b)/2), 1 - zeta. */
typedef struct dvr__int_psiv {
    double psi, omp, pmz, zeta, alpha;
} dvr__int_psiv;

static void dvr__int_zeta(double h, dvr__int_psiv *r)
{
    if (h <= DVR__INT_SERIES_MAX) {              /* -expm1(-h) to h^10: 3e-19 relative */
        r->alpha = h * (1 - h * (1.0 / 2 - h * (1.0 / 6 - h * (1.0 / 24 - h * (1.0 / 120 - h * (1.0 / 720
                   - h * (1.0 / 5040 - h * (1.0 / 40320 - h * (1.0 / 362880 - h * (1.0 / 3628800))))))))));
        r->zeta = 1 - r->alpha;
    } else if (h < 0.69314718055994530942) {     /* ln 2: alpha < 1/2 */
        r->alpha = -expm1(-h);
        r->zeta = 1 - r->alpha;
    } else {
        r->zeta = exp(-h);
        r->alpha = 1 - r->zeta;
    }
}

/* a, b >= 0 (+inf allowed). */
static void dvr__int_psi_eval(double a, double b, dvr__int_psiv *r)
{
    double m = a > b ? a : b, d = b - a;
    int i;
    dvr__int_zeta(0.5 * a + 0.5 * b, r);
    if (!(m <= DBL_MAX)) {                       /* an infinite end: Psi -> 0 */
        r->psi = 0;
        r->omp = 1;
        r->pmz = 0;
        return;
    }
    if (m <= DVR__INT_SERIES_MAX) {              /* thin: the Taylor series, no exp at all */
        const double *c = dvr__int_ser;          /* sum_j b^j Q_j(a), Horner */
        double q0 = a * (c[0] + a * (c[1] + a * (c[2] + a * (c[3] + a * (c[4] + a * (c[5] + a * (c[6]
                    + a * (c[7] + a * c[8]))))))));
        double q1 = c[9] + a * (c[10] + a * (c[11] + a * (c[12] + a * (c[13] + a * (c[14] + a * (c[15]
                    + a * (c[16] + a * c[17])))))));
        double q2 = c[18] + a * (c[19] + a * (c[20] + a * (c[21] + a * (c[22] + a * (c[23]
                    + a * (c[24] + a * c[25]))))));
        double q3 = c[26] + a * (c[27] + a * (c[28] + a * (c[29] + a * (c[30] + a * (c[31] + a * c[32])))));
        double q4 = c[33] + a * (c[34] + a * (c[35] + a * (c[36] + a * (c[37] + a * c[38]))));
        double q5 = c[39] + a * (c[40] + a * (c[41] + a * (c[42] + a * c[43])));
        double q6 = c[44] + a * (c[45] + a * (c[46] + a * c[47]));
        double q7 = c[48] + a * (c[49] + a * c[50]);
        double q8 = c[51] + a * c[52];
        double omp = q0 + b * (q1 + b * (q2 + b * (q3 + b * (q4 + b * (q5 + b * (q6 + b * (q7 + b * (q8
                     + b * c[53]))))))));
        r->omp = omp;
        r->psi = 1 - omp;
        r->pmz = r->alpha - omp;
    } else if (m <= DVR__INT_GL_MAX) {           /* Gauss-Legendre, 1 - Psi by expm1 */
        double omp = 0;
        for (i = 0; i < DVR__INT_GL_N; i++) {
            double t = dvr__int_gl_t[i];
            omp -= dvr__int_gl_w[i] * expm1(-t * (a + 0.5 * d * t));
        }
        r->omp = omp;
        r->psi = 1 - omp;
        r->pmz = r->alpha - omp;                 /* cancels by at most 3x */
    } else {
        double psi;
        if (fabs(d) <= DVR__INT_HOMOGENEOUS_D) {
            /* Psi = sum_k q^k/k! M_2k(a), q = -d/2; a >= GL_MAX - 1e-3 */
            double ea = exp(-a), ia = 1 / a, M[9], q = -0.5 * d;
            int k;
            M[0] = -expm1(-a) * ia;
            for (k = 1; k <= 8; k++) M[k] = (k * M[k - 1] - ea) * ia;
            psi = M[0] + q * (M[2] + q * 0.5 * (M[4] + q * (1.0 / 3) * (M[6] + q * 0.25 * M[8])));
        } else if (d > 0) {
            double s = 1.41421356237309504880 * sqrt(d);
            psi = 1.77245385090551602730 / s * (dvr__int_erfcx(a / s) - r->zeta * dvr__int_erfcx(b / s));
        } else {
            double s = 1.41421356237309504880 * sqrt(-d);
            psi = 2 / s * (dvr__int_dawson(a / s) - r->zeta * dvr__int_dawson(b / s));
        }
        if (psi > 1) psi = 1;
        if (psi < r->zeta) psi = r->zeta;        /* zeta <= Psi <= 1 always */
        r->psi = psi;
        r->omp = 1 - psi;
        r->pmz = psi - r->zeta;
    }
    if (r->pmz < 0) r->pmz = 0;
    if (r->omp < 0) r->omp = 0;
}

/* Psi(a, b) = integral_0^1 exp(-a t - (b-a) t^2/2) dt, a, b >= 0. */
static double dvr__int_psi(double a, double b)
{
    dvr__int_psiv r;
    dvr__int_psi_eval(a, b, &r);
    return r.psi;
}

/* ---- one piece -------------------------------------------------------- */

/* A piece of length l >= 0 with linear tau and colour: front (tau_f, c_f),
   back (tau_b, c_b). out_rgba: premultiplied colour c = c_b (Psi - zeta) +
   c_f (1 - Psi) and alpha = 1 - zeta. Returns zeta, the piece's
   transparency (exact even when alpha rounds to 1). */
static double dvr__int_piece_psiv(const dvr__int_psiv *r, const double c_f[3], const double c_b[3],
                                  double out_rgba[4])
{
    int k;
    for (k = 0; k < 3; k++) out_rgba[k] = c_b[k] * r->pmz + c_f[k] * r->omp;
    out_rgba[3] = r->alpha;
    return r->zeta;
}

static double dvr__int_piece(double tau_f, const double c_f[3], double tau_b, const double c_b[3],
                             double l, double out_rgba[4])
{
    dvr__int_psiv r;
    double a = tau_f > 0 && l > 0 ? tau_f * l : 0, b = tau_b > 0 && l > 0 ? tau_b * l : 0;
    dvr__int_psi_eval(a, b, &r);
    return dvr__int_piece_psiv(&r, c_f, c_b, out_rgba);
}

/* ---- the Psi table (partial pre-integration) ------------------------- */

/* table[i*n + j] = Psi(x(i), x(j)), x(i) = g/(1-g), g = i/(n-1): the last
   row and column are x = infinity, Psi = 0. n >= 2; n*n doubles. */
static void dvr__int_psi_table_build(double *table, int n)
{
    int i, j;
    for (i = 0; i < n; i++) {
        double gi = (double)i / (n - 1), a = i == n - 1 ? HUGE_VAL : gi / (1 - gi);
        for (j = 0; j < n; j++) {
            double gj = (double)j / (n - 1), b = j == n - 1 ? HUGE_VAL : gj / (1 - gj);
            table[(size_t)i * (size_t)n + (size_t)j] = dvr__int_psi(a, b);
        }
    }
}

static double dvr__int_psi_table(const double *table, int n, double a, double b)
{
    double ga = a > 0 ? (a <= DBL_MAX ? a / (1 + a) : 1) : 0;
    double gb = b > 0 ? (b <= DBL_MAX ? b / (1 + b) : 1) : 0;
    double fa = ga * (n - 1), fb = gb * (n - 1), ta, tb;
    int ia = (int)fa, ib = (int)fb;
    const double *r0, *r1;
    if (ia > n - 2) ia = n - 2;
    if (ib > n - 2) ib = n - 2;
    ta = fa - ia;
    tb = fb - ib;
    r0 = table + (size_t)ia * (size_t)n + (size_t)ib;
    r1 = r0 + n;
    return (1 - ta) * ((1 - tb) * r0[0] + tb * r0[1]) + ta * ((1 - tb) * r1[0] + tb * r1[1]);
}

/* The same piece with Psi from the table (zeta, alpha exact). */
static double dvr__int_piece_table(const double *table, int tn, double tau_f, const double c_f[3],
                                   double tau_b, const double c_b[3], double l, double out_rgba[4])
{
    dvr__int_psiv r;
    double a = tau_f > 0 && l > 0 ? tau_f * l : 0, b = tau_b > 0 && l > 0 ? tau_b * l : 0;
    double psi = dvr__int_psi_table(table, tn, a, b);
    dvr__int_zeta(0.5 * a + 0.5 * b, &r);
    if (psi > 1) psi = 1;
    if (psi < r.zeta) psi = r.zeta;
    r.psi = psi;
    r.omp = 1 - psi;
    r.pmz = psi - r.zeta;
    return dvr__int_piece_psiv(&r, c_f, c_b, out_rgba);
}

/* ---- the transfer function, one-sided -------------------------------- */

/* First index whose value is > v (side > 0) or >= v (side <= 0); n if none.
   Branch-free halving (the compare picks the half by a conditional move):
   a branchy binary search over a 6-point TF costs ~13 ns in mispredictions
   on random segments. */
static size_t dvr__int_tf_search(const dvr_tf_point *p, size_t n, double v, int side)
{
    const dvr_tf_point *base = p;
    if (n == 0) return 0;
    if (side > 0) {
        while (n > 1) {
            size_t half = n / 2;
            base = base[half].value <= v ? base + half : base;
            n -= half;
        }
        return (size_t)(base - p) + (base->value <= v);
    }
    while (n > 1) {
        size_t half = n / 2;
        base = base[half].value < v ? base + half : base;
        n -= half;
    }
    return (size_t)(base - p) + (base->value < v);
}

static void dvr__int_tf_copy(const dvr_tf_point *p, double out[4])
{
    out[0] = p->r;
    out[1] = p->g;
    out[2] = p->b;
    out[3] = p->tau;
}

/* rgb, tau at v from its bracket: i = dvr__int_tf_search(p, n, v, side),
   so p[i-1].value <= v < p[i].value (side > 0) or p[i-1].value < v <=
   p[i].value (side <= 0). Constant beyond the end points. */
static void dvr__int_tf_at(const dvr_tf_point *p, size_t n, size_t i, double v, double out[4])
{
    double t;
    if (i == 0 || i == n) {
        dvr__int_tf_copy(&p[i == 0 ? 0 : n - 1], out);
        return;
    }
    t = (v - p[i - 1].value) / (p[i].value - p[i - 1].value);
    out[0] = (1 - t) * p[i - 1].r + t * p[i].r;
    out[1] = (1 - t) * p[i - 1].g + t * p[i].g;
    out[2] = (1 - t) * p[i - 1].b + t * p[i].b;
    out[3] = (1 - t) * p[i - 1].tau + t * p[i].tau;
}

/* rgb, tau at v, the limit from above (side > 0: what the renderer's
   lookup returns, the later point holding at a repeated value) or from
   below (side < 0). */
static void dvr__int_tf_side(const dvr_tf_point *p, size_t n, double v, int side, double out[4])
{
    dvr__int_tf_at(p, n, dvr__int_tf_search(p, n, v, side), v, out);
}

/* ---- segments --------------------------------------------------------- */

typedef struct dvr__int_acc {
    double c[3], T, A;                 /* colour so far, transparency, opacity (A =
                                          1 - T, summed so it keeps its relative
                                          accuracy when thin) */
    const double *table;               /* NULL: exact Psi */
    int tn;
} dvr__int_acc;

static void dvr__int_acc_piece(dvr__int_acc *acc, const double f[4], const double b[4], double l)
{
    double rgba[4], zeta;
    if (!(l > 0)) return;
    zeta = acc->table ? dvr__int_piece_table(acc->table, acc->tn, f[3], f, b[3], b, l, rgba)
                      : dvr__int_piece(f[3], f, b[3], b, l, rgba);
    acc->c[0] += acc->T * rgba[0];
    acc->c[1] += acc->T * rgba[1];
    acc->c[2] += acc->T * rgba[2];
    acc->A += acc->T * rgba[3];
    acc->T *= zeta;
}

/* Walks the pieces front to back. sf, sb: scalar at the front and back; L:
   world length. A segment with L <= 0, NaN ends or no points is empty.
   Piece lengths come from differences of adjacent scalar values, not of
   positions u in [0, 1]: 1 - u loses the relative accuracy of a short last
   piece (a 1e-5 piece at 1e8 extinction gave 4e-13 errors that way). */
static void dvr__int_segment_walk(const dvr_tf_point *p, size_t n, double sf, double sb, double L,
                                  const double *table, int tn, double out_rgba[4])
{
    dvr__int_acc acc;
    double front[4], back[4], v0 = sf, ds;
    out_rgba[0] = out_rgba[1] = out_rgba[2] = out_rgba[3] = 0;
    if (n == 0 || !p || !(L > 0) || sf != sf || sb != sb) return;
    if (L > DBL_MAX) L = DBL_MAX;
    acc.c[0] = acc.c[1] = acc.c[2] = 0;
    acc.T = 1;
    acc.A = 0;
    acc.table = table;
    acc.tn = tn;
    if (sf == sb) {
        dvr__int_tf_side(p, n, sf, 1, front);
        dvr__int_acc_piece(&acc, front, front, L);
    } else if (sf < sb) {                        /* ascending: split points in order */
        size_t i = dvr__int_tf_search(p, n, sf, 1);      /* first value > sf */
        ds = sb - sf;
        dvr__int_tf_at(p, n, i, sf, front);
        while (i < n && p[i].value < sb) {
            size_t j = i;
            double v = p[i].value;
            while (j + 1 < n && p[j + 1].value == v) j++;
            dvr__int_tf_copy(&p[i], back);       /* the limit from below */
            dvr__int_acc_piece(&acc, front, back, (v - v0) / ds * L);
            dvr__int_tf_copy(&p[j], front);      /* the limit from above */
            v0 = v;
            i = j + 1;
        }
        dvr__int_tf_side(p, n, sb, -1, back);
        dvr__int_acc_piece(&acc, front, back, v0 == sf ? L : (sb - v0) / ds * L);
    } else {                                     /* descending */
        size_t i = dvr__int_tf_search(p, n, sf, -1);     /* first value >= sf */
        ds = sf - sb;
        dvr__int_tf_at(p, n, i, sf, front);
        while (i > 0 && p[i - 1].value > sb) {
            size_t j = i - 1, k = i - 1;         /* k: last, j: first with this value */
            double v = p[k].value;
            while (j > 0 && p[j - 1].value == v) j--;
            dvr__int_tf_copy(&p[k], back);       /* the limit from above */
            dvr__int_acc_piece(&acc, front, back, (v0 - v) / ds * L);
            dvr__int_tf_copy(&p[j], front);      /* the limit from below */
            v0 = v;
            i = j;
        }
        dvr__int_tf_side(p, n, sb, 1, back);
        dvr__int_acc_piece(&acc, front, back, v0 == sf ? L : (v0 - sb) / ds * L);
    }
    out_rgba[0] = acc.c[0];
    out_rgba[1] = acc.c[1];
    out_rgba[2] = acc.c[2];
    out_rgba[3] = acc.A < 1 ? acc.A : 1;
}

/* The exact emission-absorption integral of a segment through the
   piecewise-linear transfer function tf[0..n-1]: premultiplied rgb, alpha. */
static void dvr__int_segment_exact(const dvr_tf_point *tf, size_t n, double sf, double sb, double L,
                                   double out_rgba[4])
{
    dvr__int_segment_walk(tf, n, sf, sb, L, NULL, 0, out_rgba);
}

/* The same with Psi from a table built by dvr__int_psi_table_build(table, tn). */
static void dvr__int_segment_table(const double *table, int tn, const dvr_tf_point *tf, size_t n,
                                   double sf, double sb, double L, double out_rgba[4])
{
    dvr__int_segment_walk(tf, n, sf, sb, L, table, tn, out_rgba);
}

/* The paper's rule (§3.4): the TF at the mean value, constant over L. */
static void dvr__int_segment_average(const dvr_tf_point *tf, size_t n, double sf, double sb, double L,
                                     double out_rgba[4])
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

/* ---- the reference: adaptive quadrature on the definition ------------ */

/* Gauss-Kronrod 7-15 (QUADPACK qk15), long double. */
static const long double dvr__int_gk_x[8] = {
    0.991455371120812639206854697526329L, 0.949107912342758524526189684047851L,
    0.864864423359769072789712788640926L, 0.741531185599394439863864773280788L,
    0.586087235467691130294144845693013L, 0.405845151377397166906606412076961L,
    0.207784955007898467600689403773245L, 0.0L
};
static const long double dvr__int_gk_wk[8] = {
    0.022935322010529224963732008058970L, 0.063092092629978553290700663189204L,
    0.104790010322250183839876322541518L, 0.140653259715525918745189590510238L,
    0.169004726639267902826583426598550L, 0.190350578064785409913256402421014L,
    0.204432940075298892414161999234649L, 0.209482141084727828012999174891714L
};
static const long double dvr__int_gk_wg[4] = {   /* Gauss 7 on gk_x[1], [3], [5], [7] */
    0.129484966168869693270611432679082L, 0.279705391489276667901467771423780L,
    0.381830050505118944950369775488975L, 0.417959183673469387755102040816327L
};

typedef struct dvr__int_ref {
    const dvr_tf_point *p;
    size_t n;
    long double k;                     /* d scalar / d s = (sb - sf) / L */
    long double L, tol, cmax;          /* cmax: max(1, largest colour channel) */
    long double I[3], E, T, err;       /* emission so far, optical depth, exp(-E) */
    long double vb;                    /* the current base: scalar at offset 0 */
    long rules;                        /* rules evaluated; capped */
    int done;
} dvr__int_ref;

/* Positions are offsets y from a base point whose scalar vb is exact (a
   control point's value, sf or sb), v = vb + k y, and the TF is
   interpolated from the offset when the base is an end of the bracket.
   Absolute positions would not do: at s ~ 200 a long double's ulp is 1e-17,
   and next to a control point where tau rises from 0 at 1e9 per unit that
   rounding is a large relative error in tau; the adaptive rule can never
   meet its tolerance there and splits without end. */
static void dvr__int_ref_tf(const dvr__int_ref *R, long double y, long double out[4])
{
    const dvr_tf_point *p = R->p, *lo, *hi;
    long double off = R->k * y, v = R->vb + off, t;
    size_t a = 0, b = R->n, i;
    int up = off >= 0;                           /* off == 0 only when sf == sb: the lookup */
    while (a < b) {                              /* first value > v (up), >= v (down) */
        size_t mid = a + (b - a) / 2;
        if (up ? p[mid].value <= v : p[mid].value < v) a = mid + 1;
        else b = mid;
    }
    i = a;
    if (i == 0 || i == R->n) {                   /* constant beyond the ends */
        lo = &p[i == 0 ? 0 : R->n - 1];
        out[0] = lo->r;
        out[1] = lo->g;
        out[2] = lo->b;
        out[3] = lo->tau;
        return;
    }
    lo = &p[i - 1];
    hi = &p[i];
    if (!up && hi->value == R->vb) {             /* measured down from hi */
        t = -off / ((long double)hi->value - lo->value);
        out[0] = (1 - t) * hi->r + t * lo->r;
        out[1] = (1 - t) * hi->g + t * lo->g;
        out[2] = (1 - t) * hi->b + t * lo->b;
        out[3] = (1 - t) * hi->tau + t * lo->tau;
        return;
    }
    if (up && lo->value == R->vb) t = off / ((long double)hi->value - lo->value);
    else t = (v - lo->value) / ((long double)hi->value - lo->value);
    out[0] = (1 - t) * lo->r + t * hi->r;
    out[1] = (1 - t) * lo->g + t * hi->g;
    out[2] = (1 - t) * lo->b + t * hi->b;
    out[3] = (1 - t) * lo->tau + t * hi->tau;
}

/* integral_{y0}^{y0+x} tau dy, Gauss 7. */
static long double dvr__int_ref_depth(const dvr__int_ref *R, long double y0, long double x)
{
    long double h = 0.5L * x, sum, v[4];
    int j;
    dvr__int_ref_tf(R, y0 + h, v);
    sum = dvr__int_gk_wg[3] * v[3];
    for (j = 0; j < 3; j++) {
        long double z = dvr__int_gk_x[2 * j + 1], w = dvr__int_gk_wg[j];
        dvr__int_ref_tf(R, y0 + h * (1 - z), v);
        sum += w * v[3];
        dvr__int_ref_tf(R, y0 + h * (1 + z), v);
        sum += w * v[3];
    }
    return sum * h;
}

/* On [y0, y0 + len], the transparency at y0 taken as 1: optical depth
   (Kronrod, Gauss) in r[0], r[1]; emission (Kronrod) in r[2..4], (Gauss)
   in r[5..7]. */
static void dvr__int_ref_rule(const dvr__int_ref *R, long double y0, long double len, long double r[8])
{
    long double h = 0.5L * len;
    int i, k, side;
    for (k = 0; k < 8; k++) r[k] = 0;
    for (i = 0; i < 8; i++) {
        for (side = -1; side <= 1; side += 2) {
            long double x = h * (1 + side * dvr__int_gk_x[i]), v[4], g;
            long double wk = dvr__int_gk_wk[i], wg = (i & 1) ? dvr__int_gk_wg[i >> 1] : 0;
            if (i == 7 && side > 0) break;       /* the centre once */
            dvr__int_ref_tf(R, y0 + x, v);
            g = v[3] * expl(-dvr__int_ref_depth(R, y0, x));
            r[0] += wk * v[3];
            r[1] += wg * v[3];
            for (k = 0; k < 3; k++) {
                r[2 + k] += wk * v[k] * g;
                r[5 + k] += wg * v[k] * g;
            }
        }
    }
    for (k = 0; k < 8; k++) r[k] *= h;
}

#define DVR__INT_REF_DEPTH 100
#define DVR__INT_REF_RULES 400000L

/* Integrates offsets [y0, y1] about the base vb adaptively, front to back.
   An interval is accepted when its optical depth is <= 1 (so the
   exponential is resolved) and |Kronrod - Gauss| of the emission, plus that
   of the depth times what can lie behind, weighted by the transparency in
   front, is within its share of the tolerance: tol/4 (len/L + T min(depth,
   1)); both shares sum to at most ~tol over the segment. */
static void dvr__int_ref_span(dvr__int_ref *R, long double vb, long double y0, long double y1)
{
    long double stack_b[DVR__INT_REF_DEPTH + 1];
    int stack_d[DVR__INT_REF_DEPTH + 1], top = 0, depth = 0;
    long double a = y0, b = y1;
    R->vb = vb;
    for (;;) {
        long double r[8], e = 0, h = b - a, mid = 0.5L * (a + b), budget, dk;
        int k;
        if (R->done) return;
        if (R->T * R->cmax < R->tol * 1e-6L) {   /* nothing behind can show */
            R->err += R->T * R->cmax;
            R->done = 1;
            return;
        }
        dvr__int_ref_rule(R, a, h, r);
        R->rules++;
        dk = r[0];
        for (k = 0; k < 3; k++)
            if (fabsl(r[2 + k] - r[5 + k]) > e) e = fabsl(r[2 + k] - r[5 + k]);
        e = R->T * (e + fabsl(r[0] - r[1]) * R->cmax);
        budget = 0.25L * R->tol * (h / R->L + R->T * (dk < 1 ? dk : 1));
        if (depth < DVR__INT_REF_DEPTH && R->rules < DVR__INT_REF_RULES && mid > a && mid < b
            && (dk > 1 || e > budget)) {
            stack_b[top] = b;
            stack_d[top++] = depth + 1;
            b = mid;
            depth++;
            continue;
        }
        for (k = 0; k < 3; k++) R->I[k] += R->T * r[2 + k];
        R->E += dk;
        R->T = expl(-R->E);
        R->err += e;
        if (top == 0) return;
        a = b;
        b = stack_b[--top];
        depth = stack_d[top];
    }
}

/* The segment integral by adaptive Gauss-Kronrod quadrature (7-15) in long
   double on the definition, with the TF evaluated pointwise; breakpoints
   at the control points (as QUADPACK's qagp takes them) so that no feature
   falls between nodes, each span integrated in two halves measured from its
   nearer end. The inner integrals of tau are Gauss 7 from the interval's
   start to each node. Tolerance DVR__INT_REF_TOL (1e-12, absolute per
   channel). Returns its error estimate (the |Kronrod - Gauss| terms of the
   accepted intervals plus what was cut off behind an opaque front). */
static double dvr__int_segment_reference(const dvr_tf_point *tf, size_t n, double sf, double sb,
                                         double L, double out_rgba[4])
{
    dvr__int_ref R;
    long double v0 = sf, ds = (long double)sb - sf;
    size_t i;
    out_rgba[0] = out_rgba[1] = out_rgba[2] = out_rgba[3] = 0;
    if (n == 0 || !tf || !(L > 0) || !(L <= DBL_MAX) || sf != sf || sb != sb) return 0;
    R.p = tf;
    R.n = n;
    R.L = L;
    R.k = ds / L;
    R.tol = DVR__INT_REF_TOL;
    R.I[0] = R.I[1] = R.I[2] = 0;
    R.E = 0;
    R.T = 1;
    R.err = 0;
    R.cmax = 1;
    R.rules = 0;
    R.done = 0;
    for (i = 0; i < n; i++) {
        if (tf[i].r > R.cmax) R.cmax = tf[i].r;
        if (tf[i].g > R.cmax) R.cmax = tf[i].g;
        if (tf[i].b > R.cmax) R.cmax = tf[i].b;
    }
    for (i = 0; i <= n; i++) {                   /* spans between breakpoints, front to back */
        long double x, len;
        if (i < n) {
            x = tf[sf < sb ? i : n - 1 - i].value;
            if (sf == sb || !(x > (sf < sb ? sf : sb) && x < (sf < sb ? sb : sf)) || x == v0) continue;
        } else {
            x = sb;
        }
        /* the length from the scalar difference (exact), not from positions
           (a 1e-6 span at s ~ 4 would lose 13 digits of its length) */
        len = sf == sb ? (long double)L : (long double)L * ((x - v0) / ds);
        if (len > 0) {
            long double half = 0.5L * len;
            dvr__int_ref_span(&R, v0, 0, half);
            dvr__int_ref_span(&R, x, -(len - half), 0);
        }
        v0 = x;
    }
    out_rgba[0] = (double)R.I[0];
    out_rgba[1] = (double)R.I[1];
    out_rgba[2] = (double)R.I[2];
    out_rgba[3] = (double)-expm1l(-R.E);
    return (double)R.err;
}

#endif /* DVR_WIP_INTEGRATE_H */
