/* make_overset.h - the core of tools/make_overset.c: a synthetic overset
   ("chimera") CFD data set, written as multi-grid Plot3D.

   WHAT IT MAKES
       A fuselage-like body of revolution, length 1, axis along x (nose tip
       at x = 0, flat base at x = 1, radius 0.06): a Rankine half-body
       fore-body (blunt nose, tending to a cylinder), then a boat-tail to
       radius 0.039. A low-mounted wing with 3 degrees of dihedral: NACA
       2410-like section, leading edge swept 47 degrees, straight trailing
       edge at x = 0.9, root chord 0.45 (at the centre line), tip chord
       0.10, span 0.70. A swept vertical fin: NACA 0009-like, chord 0.30 at
       the axis to 0.10 at the tip z = 0.25. Nine grids:

         0 fuselage       O-grid: i around (seam at the bottom, the first
                          and last i coincide), j along the body from the
                          nose (where R = 0.3 Rmax) to the base, k off the
                          wall
         1 nose-cap       a square surface patch over the nose tip (no
                          polar singularity), k off the wall
         2 wing           O-grid around the section: i around (trailing
                          edge first, lower surface first), j span from tip
                          to tip through the fuselage, k off the wall
         3 fin            O-grid like the wing, j from inside the fuselage
                          up to the fin tip
         4 fairing-right  wing-body junction patches of the fuselage
         5 fairing-left   surface (80 degrees by x 0.47..0.95), finer
         6 bg-near        Cartesian box around the whole configuration
         7 bg-mid         coarser Cartesian box
         8 bg-far         sinh-stretched Cartesian box, -6..8 x -6..6 x -6..6

       Body-fitted grids: geometric wall-normal stretching, first cell
       height 2e-5 (fuselage, cap, fairings) and 1e-4 chord (wing, fin: 1e-5
       at the wing tip); the section O-grids are algebraic and orthogonal
       at the wall. Every cell of every grid has the same orientation (the
       nose cap and fin are left-handed, the others right-handed). Grids
       overlap; the wing and fin cut into the fuselage, fairing and
       background grids, and the fuselage into the wing and fin grids.

       IBLANK: 0 at every point that lies inside a solid (fuselage, wing or
       fin, tested analytically), 1 elsewhere; with fringe = 1, the field
       points next to a hole (6-neighbourhood) get -1.

       Flow, evaluated at every point: free stream Mach 0.8 at 4 degrees
       angle of attack (u_inf = 0.8 (cos a, 0, sin a)), plus
         - the body: the point source of the Rankine fore-body (so the
           nose has a true stagnation point), line sources U d(A -
           A_rankine)/dx for the boat-tail and a virtual wake closure
           (dead water to x = 1.3), and the 2D cross-flow doublet of each
           section for the angle of attack;
         - wing and fin thickness: thin-airfoil source lines (2 U dt/ds,
           6 chordwise per span panel);
         - wing lift: a lifting line at quarter chord with an elliptic
           circulation (12 panels, CL 0.5 at the root), whose trailing
           legs roll up into one tip vortex per side (core radius 0.03),
           whose core has the pressure defect of radial equilibrium (a
           low-pressure, low-density core, its minimum on the axis);
         - boundary layers and wakes: the velocity is scaled by
           tanh(3 d / delta), d the distance to the wall (first-order, from
           the analytic shapes), delta = 0.37 x^0.8 Re^-0.2 from the
           leading edge (Re = 1e7 per body length), decaying behind the
           base and the trailing edges.
       Outside the boundary layers the state is isentropic with the
       PLOT3D.md 6 conventions (rho_inf = 1, c_inf = 1, gamma 1.4):
       c^2 = 1 + (gamma-1)/2 (|u_inf|^2 - |u|^2), rho = c^(2/(gamma-1)),
       p = rho^gamma / gamma. In a boundary layer the pressure is the
       inviscid one and the stagnation enthalpy is kept (Crocco, adiabatic
       wall): c^2 from the actual speed, rho = gamma p / c^2, so the density
       drops and the entropy rises towards the wall, where the velocity is
       0. Inside a solid (holes) and in the dead water the inviscid state is
       taken on the surface above the point, so every value is bounded and
       smooth. Q = rho, rho u, rho v, rho w, e0 = p/(gamma-1) + rho |u|^2/2.
       (The speed would be capped where c^2 fell below 0.3; it does not.)
       Field points of the shuttle preset: density 0.69..1.34, Mach 0..1.05.

   FILES
       Fortran unformatted sequential, 4-byte record markers, little-
       endian, single precision, multi-grid, 3D; XYZ with IBLANK:
         [9] [ni nj nk x 9] then per grid [x.. y.. z.. iblank..]
       Q: [9] [dims] then per grid [fsmach alpha re time] [q1.. .. q5..]
       (fsmach 0.8, alpha 4 degrees, re 1e7, time 0). Records over
       2,147,483,639 bytes are split into gfortran subrecords. The grids
       are generated and written one at a time, so memory is that of the
       largest grid (68 bytes per point), whatever the total.

   API (all static inline)
       mo_config_shuttle(&c)        the 9-grid preset, 941,621 points
       mo_config_scaled(&c, n)      the same layout scaled to about n points
       mo_config_points(&c)         the total point count of a configuration
       mo_grid_build(&c, g, &grid)  one grid: coordinates, IBLANK, Q
       mo_grid_free(&grid)
       mo_grid_stats(&grid, &s)     holes, cell-edge range, density range...
       mo_write(&c, xyz, q, stats, err, errsize)   both files, stats per grid
                                    (c.on_grid, if set, sees every grid)
       mo_print_info(fp, &c, stats)
       mo_inside_solid(x, y, z), mo_flow_init / mo_flow_state: the shapes
                                    and the flow, for any point
   Everything is deterministic. */
#ifndef MAKE_OVERSET_H
#define MAKE_OVERSET_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MO_DEF static inline

#define MO_GRID_COUNT 9
#define MO_PI 3.14159265358979323846
#define MO_GAMMA 1.4
#define MO_MACH 0.8
#define MO_ALPHA_DEG 4.0
#define MO_RE 1.0e7
#define MO_TIME 0.0

enum {
    MO_FUSELAGE = 0, MO_NOSE_CAP, MO_WING, MO_FIN, MO_FAIRING_RIGHT, MO_FAIRING_LEFT,
    MO_BG_NEAR, MO_BG_MID, MO_BG_FAR
};

typedef struct mo_dims {
    int ni, nj, nk;
} mo_dims;

typedef struct mo_grid {
    int ni, nj, nk;
    size_t n;                   /* ni*nj*nk */
    double *x, *y, *z;          /* n each, i fastest */
    int *iblank;                /* n */
    double *q;                  /* 5 arrays of n: rho, rho u, rho v, rho w, e0 */
} mo_grid;

typedef struct mo_config {
    mo_dims dims[MO_GRID_COUNT];
    int fringe;                 /* 1: IBLANK -1 next to holes */
    size_t max_subrecord;       /* 0: 2147483639 (gfortran); smaller for tests */
    /* optional: mo_write calls it with each grid before writing it */
    void (*on_grid)(void *user, int which, const mo_grid *grid);
    void *user;
} mo_config;

typedef struct mo_stats {
    size_t points, holes, fringe;
    double min_edge, max_edge;  /* shortest and longest cell edge (point to
                                   index neighbour) */
    double rho_min, rho_max, mach_max;   /* over the field points (IBLANK != 0) */
    double bounds[6];           /* xmin ymin zmin xmax ymax zmax */
} mo_stats;

MO_DEF const char *mo_grid_name(int g)
{
    static const char *names[MO_GRID_COUNT] = {
        "fuselage", "nose-cap", "wing", "fin", "fairing-right", "fairing-left",
        "bg-near", "bg-mid", "bg-far" };
    return g >= 0 && g < MO_GRID_COUNT ? names[g] : "?";
}

/* ---- the configurations ------------------------------------------------ */

/* The space-shuttle-like layout: 9 grids, 941,621 points in all. */
MO_DEF void mo_config_shuttle(mo_config *c)
{
    static const mo_dims d[MO_GRID_COUNT] = {
        { 81, 101, 37 },        /* fuselage      302,697 */
        { 31, 31, 37 },         /* nose cap       35,557 */
        { 121, 61, 33 },        /* wing          243,573 */
        { 97, 33, 33 },         /* fin           105,633 */
        { 45, 49, 25 },         /* fairings       55,125 */
        { 45, 49, 25 },         /*                55,125 */
        { 67, 45, 31 },         /* bg-near        93,465 */
        { 43, 29, 29 },         /* bg-mid         36,163 */
        { 27, 23, 23 }          /* bg-far         14,283 */
    };
    memset(c, 0, sizeof *c);
    memcpy(c->dims, d, sizeof d);
    c->on_grid = NULL;
    c->user = NULL;
}

MO_DEF size_t mo_config_points(const mo_config *c)
{
    size_t n = 0;
    int g;
    for (g = 0; g < MO_GRID_COUNT; g++)
        n += (size_t)c->dims[g].ni * (size_t)c->dims[g].nj * (size_t)c->dims[g].nk;
    return n;
}

/* The shuttle layout with every dimension scaled by the cube root of
   points / 941,621 (at least 5 points a direction, 13 around an O-grid). */
MO_DEF void mo_config_scaled(mo_config *c, double points)
{
    mo_config s;
    double f;
    int g;
    mo_config_shuttle(&s);
    if (!(points > 0)) points = 1;
    f = cbrt(points / (double)mo_config_points(&s));
    *c = s;
    for (g = 0; g < MO_GRID_COUNT; g++) {
        const mo_dims *a = &s.dims[g];
        mo_dims *b = &c->dims[g];
        int mi = (g == MO_FUSELAGE || g == MO_WING || g == MO_FIN) ? 13 : 5;
        double ni = (a->ni - 1) * f + 1, nj = (a->nj - 1) * f + 1, nk = (a->nk - 1) * f + 1;
        b->ni = ni < mi ? mi : ni > 1e6 ? 1000000 : (int)floor(ni + 0.5);
        b->nj = nj < 5 ? 5 : nj > 1e6 ? 1000000 : (int)floor(nj + 0.5);
        b->nk = nk < 5 ? 5 : nk > 1e6 ? 1000000 : (int)floor(nk + 0.5);
        /* O-grids: an odd count puts a point on the leading edge */
        if ((g == MO_WING || g == MO_FIN) && b->ni % 2 == 0) b->ni++;
    }
}

/* ---- the geometry ------------------------------------------------------- */

#define MO_RMAX 0.06            /* body radius */
#define MO_XBT 0.78             /* boat-tail start */
#define MO_RBASE 0.039          /* base radius */
#define MO_XCLOSE 1.3           /* end of the virtual wake closure (flow only) */

/* wing */
#define MO_W_XLE0 0.45          /* leading edge at the centre line */
#define MO_W_CROOT 0.45
#define MO_W_CTIP 0.10
#define MO_W_HALFSPAN 0.35
#define MO_W_XTE 0.90           /* straight, unswept trailing edge */
#define MO_W_DIHEDRAL 0.0524    /* tan(3 deg) */
#define MO_W_Z0 (-0.45 * MO_RMAX)
#define MO_W_SMOOTH 0.03        /* the centre-line kink is rounded over this |y| */
#define MO_W_T 0.10
#define MO_W_CAMBER 0.02
#define MO_W_CAMBER_POS 0.4
#define MO_W_OUTER 0.5          /* O-grid extent, chords */
#define MO_W_D1 1.0e-4          /* first cell height, chords */

/* fin */
#define MO_F_XLE0 0.62
#define MO_F_CROOT 0.30
#define MO_F_CTIP 0.10
#define MO_F_Z0 0.02            /* fin grid starts inside the fuselage */
#define MO_F_ZTIP 0.25
#define MO_F_SWEEP 1.0
#define MO_F_T 0.09
#define MO_F_OUTER 0.5

/* body-fitted patches */
#define MO_B_D1 2.0e-5
#define MO_B_OUTER 0.10         /* fuselage and cap grid extent off the wall */
#define MO_FAIR_OUTER 0.05
#define MO_FAIR_X0 0.47
#define MO_FAIR_X1 0.95
#define MO_FAIR_THETA (-25.0 * MO_PI / 180)   /* right wing-body junction */
#define MO_FAIR_HALF (40.0 * MO_PI / 180)
#define MO_CAP_HALF (0.5 * MO_RMAX)          /* half side of the cap patch */
#define MO_FUS_RSTART (0.3 * MO_RMAX)        /* fuselage grid starts where R is this */

/* The fore-body is a Rankine half-body: the dividing stream surface of a
   point source of strength pi U Rmax^2 at x = Rmax/2 in a uniform stream,
   so its nose is blunt (tip at x = 0) and it tends to the radius Rmax. With
   X = x - Rmax/2 and rho the distance from the source, the surface is
   rho (rho - X) = Rmax^2 / 2, i.e. rho = (X + sqrt(X^2 + 2 Rmax^2)) / 2 and
   r^2 = rho^2 - X^2 (closed form both ways). Returns r^2, and d(r^2)/dx. */
#define MO_XSRC (0.5 * MO_RMAX)
MO_DEF double mo_rankine_r2(double x, double *dr2)
{
    double X = x - MO_XSRC, S = sqrt(X * X + 2 * MO_RMAX * MO_RMAX), rho = 0.5 * (X + S);
    double r2 = rho * rho - X * X, drho = 0.5 * (1 + X / S);
    if (r2 < 0 || X < -0.5 * MO_RMAX) {
        if (dr2) *dr2 = 0;
        return 0;
    }
    if (dr2) *dr2 = 2 * rho * drho - 2 * X;
    return r2;
}

/* The inverse: the x of the fore-body surface at radius r (< Rmax). */
MO_DEF double mo_rankine_x(double r)
{
    double th = 2 * acos(r / MO_RMAX);
    return MO_XSRC + MO_RMAX * cos(th) / (2 * sin(0.5 * th));
}

/* Outward (unnormalised) gradient of H = X^2 + r^2 - X rho - Rmax^2/2,
   which is 0 on the fore-body, < 0 inside: non-degenerate at the tip. */
MO_DEF double mo_rankine_h(double x, double y, double z, double g[3])
{
    double X = x - MO_XSRC, r2 = y * y + z * z, rho = sqrt(X * X + r2);
    if (g) {
        double q = rho > 0 ? 2 - X / rho : 1;
        g[0] = 2 * X - rho - (rho > 0 ? X * X / rho : 0);
        g[1] = y * q;
        g[2] = z * q;
    }
    return X * X + r2 - X * rho - 0.5 * MO_RMAX * MO_RMAX;
}

/* Body radius and dR/dx, x in [0, 1] (0 outside): Rankine fore-body up to
   the boat-tail, then R_rankine - (Rmax - Rbase) s^2 to the flat base. */
MO_DEF double mo_body_r(double x, double *dr)
{
    double r = 0, d = 0;
    if (x >= 0 && x <= 1) {
        double dr2, r2 = mo_rankine_r2(x, &dr2);
        r = sqrt(r2);
        d = r > 0 ? dr2 / (2 * r) : HUGE_VAL;
        if (x > MO_XBT) {
            double s = (x - MO_XBT) / (1 - MO_XBT);
            r -= (MO_RMAX - MO_RBASE) * s * s;
            d -= 2 * (MO_RMAX - MO_RBASE) * s / (1 - MO_XBT);
        }
    }
    if (dr) *dr = d;
    return r;
}

/* Cross-section area of the body, continued behind the base by a virtual
   wake closure (the "dead-water" region, closing at MO_XCLOSE); dA/dx. */
MO_DEF double mo_area(double x, double *da)
{
    double a = 0, d = 0;
    if (x >= 0 && x <= MO_XBT) {
        double dr2, r2 = mo_rankine_r2(x, &dr2);
        a = MO_PI * r2;
        d = MO_PI * dr2;
    } else if (x > MO_XBT && x <= 1) {
        double dr, r = mo_body_r(x, &dr);
        a = MO_PI * r * r;
        d = 2 * MO_PI * r * dr;
    } else if (x > 1 && x < MO_XCLOSE) {
        double t = (x - 1) / (MO_XCLOSE - 1), rb = mo_body_r(1, NULL);
        a = MO_PI * rb * rb * (1 - t * t);
        d = -MO_PI * rb * rb * 2 * t / (MO_XCLOSE - 1);
    }
    if (da) *da = d;
    return a;
}

/* Radius of the closure (flow only), x in (1, MO_XCLOSE). */
MO_DEF double mo_closure_r(double x)
{
    return sqrt(mo_area(x, NULL) / MO_PI);
}

/* NACA 4-digit thickness (half, unit chord, closed trailing edge). */
MO_DEF double mo_naca_t(double s, double t)
{
    if (s <= 0 || s >= 1) return 0;
    return 5 * t * (0.2969 * sqrt(s) - 0.1260 * s - 0.3516 * s * s + 0.2843 * s * s * s
                    - 0.1036 * s * s * s * s);
}

/* NACA camber line (m at p). */
MO_DEF double mo_naca_c(double s, double m, double p)
{
    if (m == 0) return 0;
    if (s < p) return m / (p * p) * (2 * p * s - s * s);
    return m / ((1 - p) * (1 - p)) * ((1 - 2 * p) + 2 * p * s - s * s);
}

/* Wing planform at span station y: leading edge x, chord, reference z. */
MO_DEF void mo_wing_station(double y, double *xle, double *c, double *zw)
{
    double ay = sqrt(y * y + MO_W_SMOOTH * MO_W_SMOOTH) - MO_W_SMOOTH;
    double at = sqrt(MO_W_HALFSPAN * MO_W_HALFSPAN + MO_W_SMOOTH * MO_W_SMOOTH) - MO_W_SMOOTH;
    double k = (MO_W_CROOT - MO_W_CTIP) / at;     /* tan(LE sweep): 47 degrees */
    *xle = MO_W_XLE0 + k * ay;
    *c = MO_W_CROOT - k * ay;
    *zw = MO_W_Z0 + MO_W_DIHEDRAL * ay;
}

MO_DEF void mo_fin_station(double z, double *xle, double *c)
{
    double t = z / MO_F_ZTIP;
    *xle = MO_F_XLE0 + MO_F_SWEEP * z;
    *c = MO_F_CROOT - (MO_F_CROOT - MO_F_CTIP) * t;
}

/* Inside tests, with a margin so the points of a body-fitted wall (which
   lie on the surface up to rounding) are not inside. */
#define MO_INSIDE_TOL 1e-9

MO_DEF int mo_inside_fuselage(double x, double y, double z)
{
    if (x <= 0 || x >= 1) return 0;
    return sqrt(y * y + z * z) < mo_body_r(x, NULL) - MO_INSIDE_TOL;
}

MO_DEF int mo_inside_wing(double x, double y, double z)
{
    double xle, c, zw, s;
    if (fabs(y) > MO_W_HALFSPAN) return 0;
    mo_wing_station(y, &xle, &c, &zw);
    s = (x - xle) / c;
    if (s <= 0 || s >= 1) return 0;
    return fabs(z - zw - c * mo_naca_c(s, MO_W_CAMBER, MO_W_CAMBER_POS))
           < c * mo_naca_t(s, MO_W_T) - MO_INSIDE_TOL;
}

MO_DEF int mo_inside_fin(double x, double y, double z)
{
    double xle, c, s;
    if (z < 0 || z > MO_F_ZTIP) return 0;
    mo_fin_station(z, &xle, &c);
    s = (x - xle) / c;
    if (s <= 0 || s >= 1) return 0;
    return fabs(y) < c * mo_naca_t(s, MO_F_T) - MO_INSIDE_TOL;
}

MO_DEF int mo_inside_solid(double x, double y, double z)
{
    return mo_inside_fuselage(x, y, z) || mo_inside_wing(x, y, z) || mo_inside_fin(x, y, z);
}

/* ---- 1D distributions --------------------------------------------------- */

/* n distances from 0 to total, the first step d1, growing geometrically
   (uniform if d1 is too large for that). */
MO_DEF void mo_geometric(int n, double d1, double total, double *out)
{
    int k, m = n - 1;
    double r = 1, lo = 1, hi, step, acc;
    if (m < 1) {
        out[0] = 0;
        return;
    }
    if (d1 * m < total) {
        hi = total / d1 + 1;
        for (k = 0; k < 200; k++) {       /* d1 (r^m - 1)/(r - 1) = total */
            double mid = 0.5 * (lo + hi), sum = d1 * (pow(mid, m) - 1) / (mid - 1);
            if (sum > total) hi = mid;
            else lo = mid;
        }
        r = 0.5 * (lo + hi);
    }
    step = r > 1 ? d1 : total / m;
    acc = 0;
    for (k = 0; k <= m; k++) {
        out[k] = acc;
        acc += step;
        step *= r;
    }
    for (k = 0; k <= m; k++) out[k] *= total / out[m];   /* exact end */
}

/* t in [0, 1] -> [0, 1], clustered at both ends (beta > 0; 0: uniform). */
MO_DEF double mo_cluster2(double t, double beta)
{
    if (beta <= 0) return t;
    return 0.5 * (1 + tanh(beta * (2 * t - 1)) / tanh(beta));
}

/* ---- the flow model ---------------------------------------------------- */

#define MO_MAX_SRC 128
#define MO_MAX_VOR 128

typedef struct mo_src {        /* line source from a along unit e, length len
                                  (len 0: a point source) */
    double a[3], e[3], len, k, eps2;   /* k = sigma / (4 pi) (point: Q / (4 pi)) */
} mo_src;

typedef struct mo_vor {        /* vortex segment a -> b, or a -> infinity along b */
    double a[3], b[3], k, rc2;         /* k = Gamma / (4 pi) */
    int semi;
} mo_vor;

/* A piece of a tip-vortex core path, for the core's pressure defect:
   radial equilibrium dp/dr = rho v^2/r gives, for the regularised vortex
   v = Gamma/(2 pi) r/(r^2 + rc^2), p_inf - p = rho (Gamma/2pi)^2 / (2 (r^2 +
   rc^2)), of which Bernoulli with the swirl accounts for the part
   rho v^2/2; the rest, rho (Gamma/2pi)^2 rc^2 / (2 (r^2 + rc^2)^2), is
   added as an equivalent kinetic energy (so the core is low-pressure, cold
   and light, with its minimum on the axis). */
typedef struct mo_core {
    double a[3], b[3];          /* segment, or a -> infinity along b */
    double g0, g1;              /* (Gamma / 2 pi)^2 at a and at b */
    double rc2;
    int semi;
} mo_core;

#define MO_MAX_CORE 8

typedef struct mo_flow {
    double uinf[3], q2inf, wcross, re_m02;  /* re_m02 = Re^-0.2 */
    int ns, nv, ncore;
    mo_src src[MO_MAX_SRC];
    mo_vor vor[MO_MAX_VOR];
    mo_core core[MO_MAX_CORE];
} mo_flow;

MO_DEF void mo_add_src(mo_flow *f, const double a[3], const double b[3], double sigma, double eps)
{
    mo_src *s;
    double d[3], len;
    int i;
    if (f->ns >= MO_MAX_SRC || sigma == 0) return;
    for (i = 0; i < 3; i++) d[i] = b[i] - a[i];
    len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    s = &f->src[f->ns++];
    for (i = 0; i < 3; i++) {
        s->a[i] = a[i];
        s->e[i] = len > 0 ? d[i] / len : 0;
    }
    s->len = len;
    s->k = sigma / (4 * MO_PI);
    s->eps2 = eps * eps;
}

MO_DEF void mo_add_vor(mo_flow *f, const double a[3], const double b[3], double gamma, double rc,
                       int semi)
{
    mo_vor *v;
    int i;
    if (f->nv >= MO_MAX_VOR || gamma == 0) return;
    v = &f->vor[f->nv++];
    for (i = 0; i < 3; i++) {
        v->a[i] = a[i];
        v->b[i] = b[i];
    }
    if (semi) {                 /* b is the direction: normalise */
        double l = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        for (i = 0; i < 3; i++) v->b[i] = b[i] / l;
    }
    v->k = gamma / (4 * MO_PI);
    v->rc2 = rc * rc;
    v->semi = semi;
}

MO_DEF void mo_lifting_line_point(double y, double p[3])
{
    double xle, c, zw;
    mo_wing_station(y, &xle, &c, &zw);
    p[0] = xle + 0.25 * c;
    p[1] = y;
    p[2] = zw;
}

/* Thin-airfoil thickness sources of one span panel between the span
   stations s0 and s1 (wing: y; fin = 1: z, thickness in y): the source
   density 2 U dt/ds along the chord, lumped into nc spanwise line sources
   (cosine spaced, on the camber line). */
MO_DEF void mo_thickness_panel(mo_flow *f, int fin, double s0, double s1, double t, int nc)
{
    double xle0, c0, o0 = 0, xle1, c1, o1 = 0, xlem, cm, om = 0;
    int m;
    if (fin) {
        mo_fin_station(s0, &xle0, &c0);
        mo_fin_station(s1, &xle1, &c1);
        mo_fin_station(0.5 * (s0 + s1), &xlem, &cm);
    } else {
        mo_wing_station(s0, &xle0, &c0, &o0);
        mo_wing_station(s1, &xle1, &c1, &o1);
        mo_wing_station(0.5 * (s0 + s1), &xlem, &cm, &om);
    }
    (void)om;
    for (m = 0; m < nc; m++) {
        double ca = 0.5 * (1 - cos(MO_PI * m / nc)), cb = 0.5 * (1 - cos(MO_PI * (m + 1) / nc));
        double sm = 0.5 * (ca + cb), a[3], b[3];
        double sigma = 2 * MO_MACH * cm * (mo_naca_t(cb, t) - mo_naca_t(ca, t));
        double cam = fin ? 0 : mo_naca_c(sm, MO_W_CAMBER, MO_W_CAMBER_POS);
        a[0] = xle0 + sm * c0;
        b[0] = xle1 + sm * c1;
        if (fin) {
            a[1] = 0; a[2] = s0;
            b[1] = 0; b[2] = s1;
        } else {
            a[1] = s0; a[2] = o0 + cam * c0;
            b[1] = s1; b[2] = o1 + cam * c1;
        }
        mo_add_src(f, a, b, sigma, 0.6 * (cb - ca) * cm);
    }
}

MO_DEF void mo_flow_init(mo_flow *f)
{
    const double alpha = MO_ALPHA_DEG * MO_PI / 180;
    const int naft = 16, nwing = 12, nthick = 8, nfin = 4, nchord = 5, nroll = 2;
    const double cl0 = 0.5, rc_tip = 0.03, xroll = 0.5;
    double gam[64], e[3], p[3], q[3];
    int m, n, j;
    memset(f, 0, sizeof *f);
    f->uinf[0] = MO_MACH * cos(alpha);
    f->uinf[2] = MO_MACH * sin(alpha);
    f->q2inf = MO_MACH * MO_MACH;
    f->wcross = f->uinf[2];
    f->re_m02 = pow(MO_RE, -0.2);
    e[0] = cos(alpha);
    e[1] = 0;
    e[2] = sin(alpha);

    /* the body: the Rankine source of the fore-body, then line sources
       U d(A - A_rankine)/dx for the boat-tail and the wake closure */
    p[0] = MO_XSRC; p[1] = p[2] = 0;
    mo_add_src(f, p, p, f->uinf[0] * MO_PI * MO_RMAX * MO_RMAX, 0.01);
    for (m = 0; m < naft; m++) {
        double x0 = m < naft / 2 ? MO_XBT + (1 - MO_XBT) * m / (naft / 2)
                                 : 1 + (MO_XCLOSE - 1) * (m - naft / 2) / (naft / 2);
        double x1 = m + 1 < naft / 2 ? MO_XBT + (1 - MO_XBT) * (m + 1) / (naft / 2)
                                     : 1 + (MO_XCLOSE - 1) * (m + 1 - naft / 2) / (naft / 2);
        double d0 = mo_area(x0, NULL) - MO_PI * mo_rankine_r2(x0, NULL);
        double d1 = mo_area(x1, NULL) - MO_PI * mo_rankine_r2(x1, NULL);
        double rmid = sqrt(mo_area(0.5 * (x0 + x1), NULL) / MO_PI);
        double a[3] = { 0, 0, 0 }, b[3] = { 0, 0, 0 };
        a[0] = x0;
        b[0] = x1;
        mo_add_src(f, a, b, f->uinf[0] * (d1 - d0) / (x1 - x0), 0.3 * rmid + 0.005);
    }

    /* wing and fin thickness */
    for (n = 0; n < nthick; n++)
        mo_thickness_panel(f, 0, -MO_W_HALFSPAN * cos(MO_PI * n / nthick),
                           -MO_W_HALFSPAN * cos(MO_PI * (n + 1) / nthick), MO_W_T, nchord);
    for (n = 0; n < nfin; n++)
        mo_thickness_panel(f, 1, MO_F_ZTIP * n / nfin, MO_F_ZTIP * (n + 1) / nfin, MO_F_T, nchord);

    /* the wing lift: a lifting line at quarter chord, cosine-spaced
       panels, elliptic circulation (Gamma = CL U c / 2 at the root) */
    for (n = 0; n < nwing; n++) {
        double y0 = -MO_W_HALFSPAN * cos(MO_PI * n / nwing);
        double y1 = -MO_W_HALFSPAN * cos(MO_PI * (n + 1) / nwing);
        double ym = 0.5 * (y0 + y1), xlem, cm, zm, a[3], b[3];
        mo_wing_station(ym, &xlem, &cm, &zm);
        gam[n] = 0.5 * cl0 * MO_MACH * MO_W_CROOT
                 * sqrt(1 - (ym / MO_W_HALFSPAN) * (ym / MO_W_HALFSPAN));
        mo_lifting_line_point(y0, a);
        mo_lifting_line_point(y1, b);
        mo_add_vor(f, a, b, gam[n], 0.15 * cm, 0);
    }
    /* trailing legs: station n sheds gam[n-1] - gam[n]; it runs from the
       lifting line to the trailing edge, then rolls up over xroll into the
       tip vortex of its side at y = +-(pi/4) b/2, which all legs of that
       side share from there on: one semi-infinite vortex per side along the
       free stream carries their sum */
    {
        double gside[2] = { 0, 0 }, xend = MO_W_XTE + xroll;
        double zend = MO_W_Z0 + MO_W_DIHEDRAL * 0.8 * MO_W_HALFSPAN + xroll * e[2] / e[0];
        for (n = 0; n <= nwing; n++) {
            double y = -MO_W_HALFSPAN * cos(MO_PI * n / nwing);
            double g = (n > 0 ? gam[n - 1] : 0) - (n < nwing ? gam[n] : 0);
            double xle, c, zw, yr = (y >= 0 ? 1 : -1) * MO_PI / 4 * MO_W_HALFSPAN;
            if (fabs(g) < 1e-12) continue;
            mo_wing_station(y, &xle, &c, &zw);
            mo_lifting_line_point(y, p);
            q[0] = xle + c;
            q[1] = y;
            q[2] = zw;
            mo_add_vor(f, p, q, g, rc_tip, 0);
            for (j = 0; j < nroll; j++) {
                double t1 = (double)(j + 1) / nroll, w = t1 * t1 * (3 - 2 * t1), r[3];
                memcpy(p, q, sizeof p);
                r[0] = xle + c + (xend - xle - c) * t1;
                r[1] = y + (yr - y) * w;
                r[2] = zw + (zend - zw) * t1;
                mo_add_vor(f, p, r, g, rc_tip, 0);
                memcpy(q, r, sizeof q);
            }
            gside[y >= 0] += g;
        }
        for (j = 0; j < 2; j++) {
            double sg = j ? 1 : -1, xle, c, zw, gg = gside[j] / (2 * MO_PI);
            int r;
            p[0] = xend;
            p[1] = sg * MO_PI / 4 * MO_W_HALFSPAN;
            p[2] = zend;
            mo_add_vor(f, p, e, gside[j], rc_tip, 1);
            /* the core: along the tip leg's path from the tip trailing
               edge (half the strength there) to the rolled-up vortex */
            mo_wing_station(sg * MO_W_HALFSPAN, &xle, &c, &zw);
            for (r = 0; r <= nroll && f->ncore < MO_MAX_CORE; r++) {
                mo_core *k = &f->core[f->ncore++];
                double ta = (double)r / nroll, tb = (double)(r + 1) / nroll;
                double wa = ta * ta * (3 - 2 * ta), wb = tb * tb * (3 - 2 * tb);
                double sa = 0.5 + 0.5 * ta, sb = 0.5 + 0.5 * tb;
                k->rc2 = rc_tip * rc_tip;
                k->a[0] = xle + c + (xend - xle - c) * ta;
                k->a[1] = sg * MO_W_HALFSPAN + (p[1] - sg * MO_W_HALFSPAN) * wa;
                k->a[2] = zw + (zend - zw) * ta;
                k->g0 = gg * gg * sa * sa;
                if (r == nroll) {           /* the rolled-up vortex */
                    memcpy(k->b, e, sizeof e);
                    k->g1 = k->g0;
                    k->semi = 1;
                } else {
                    k->b[0] = xle + c + (xend - xle - c) * tb;
                    k->b[1] = sg * MO_W_HALFSPAN + (p[1] - sg * MO_W_HALFSPAN) * wb;
                    k->b[2] = zw + (zend - zw) * tb;
                    k->g1 = gg * gg * sb * sb;
                    k->semi = 0;
                }
            }
        }
    }
}

/* Inviscid velocity at P. */
MO_DEF void mo_flow_velocity(const mo_flow *f, const double P[3], double u[3])
{
    int m;
    double ux = f->uinf[0], uy = f->uinf[1], uz = f->uinf[2];
    for (m = 0; m < f->ns; m++) {
        const mo_src *s = &f->src[m];
        double dx = P[0] - s->a[0], dy = P[1] - s->a[1], dz = P[2] - s->a[2];
        if (s->len > 0) {
            double t = dx * s->e[0] + dy * s->e[1] + dz * s->e[2];
            double hx = dx - t * s->e[0], hy = dy - t * s->e[1], hz = dz - t * s->e[2];
            double h2 = hx * hx + hy * hy + hz * hz + s->eps2, tb = t - s->len;
            double ra = sqrt(t * t + h2), rb = sqrt(tb * tb + h2);
            double ax = s->k * (1 / rb - 1 / ra), pr = s->k * (t / ra - tb / rb) / h2;
            ux += ax * s->e[0] + pr * hx;
            uy += ax * s->e[1] + pr * hy;
            uz += ax * s->e[2] + pr * hz;
        } else {
            double d2 = dx * dx + dy * dy + dz * dz + s->eps2, k = s->k / (d2 * sqrt(d2));
            ux += k * dx;
            uy += k * dy;
            uz += k * dz;
        }
    }
    for (m = 0; m < f->nv; m++) {
        const mo_vor *v = &f->vor[m];
        double r1x = P[0] - v->a[0], r1y = P[1] - v->a[1], r1z = P[2] - v->a[2];
        double l1 = sqrt(r1x * r1x + r1y * r1y + r1z * r1z) + 1e-300;
        if (v->semi) {
            const double *e = v->b;
            double cx = e[1] * r1z - e[2] * r1y, cy = e[2] * r1x - e[0] * r1z,
                   cz = e[0] * r1y - e[1] * r1x;
            double c2 = cx * cx + cy * cy + cz * cz + v->rc2;
            double k = v->k * (1 + (e[0] * r1x + e[1] * r1y + e[2] * r1z) / l1) / c2;
            ux += k * cx;
            uy += k * cy;
            uz += k * cz;
        } else {
            double r2x = P[0] - v->b[0], r2y = P[1] - v->b[1], r2z = P[2] - v->b[2];
            double r0x = v->b[0] - v->a[0], r0y = v->b[1] - v->a[1], r0z = v->b[2] - v->a[2];
            double l2 = sqrt(r2x * r2x + r2y * r2y + r2z * r2z) + 1e-300;
            double cx = r1y * r2z - r1z * r2y, cy = r1z * r2x - r1x * r2z,
                   cz = r1x * r2y - r1y * r2x;
            double c2 = cx * cx + cy * cy + cz * cz
                        + v->rc2 * (r0x * r0x + r0y * r0y + r0z * r0z);
            double k = v->k * (r0x * (r1x / l1 - r2x / l2) + r0y * (r1y / l1 - r2y / l2)
                               + r0z * (r1z / l1 - r2z / l2)) / c2;
            ux += k * cx;
            uy += k * cy;
            uz += k * cz;
        }
    }
    /* angle of attack: the 2D cross-flow doublet of each body section,
       faded in over the nose (slender-body theory does not hold at a
       blunt tip, whose stagnation point stays on the axis) */
    if (P[0] > 0 && P[0] < MO_XCLOSE) {
        double da, a = mo_area(P[0], &da), r2 = a / MO_PI, dr2 = da / MO_PI;
        double re2 = P[1] * P[1] + P[2] * P[2] + 0.01 * r2 + 1e-8, w = f->wcross;
        double t = P[0] / 0.15;
        if (t < 1) w *= t * t * (3 - 2 * t);
        ux += w * dr2 * P[2] / re2;
        uy += -2 * w * r2 * P[1] * P[2] / (re2 * re2);
        uz += w * r2 * (re2 - 2 * P[2] * P[2]) / (re2 * re2);
    }
    u[0] = ux;
    u[1] = uy;
    u[2] = uz;
}

/* The tip-vortex cores' pressure defect as an equivalent q^2 (the largest
   over the pieces of each side's path, summed over the sides). */
MO_DEF double mo_core_q2(const mo_flow *f, const double P[3])
{
    double side[2] = { 0, 0 };
    int m;
    for (m = 0; m < f->ncore; m++) {
        const mo_core *k = &f->core[m];
        double d[3], t, h2, g, term;
        int i;
        for (i = 0; i < 3; i++) d[i] = P[i] - k->a[i];
        if (k->semi) {
            t = d[0] * k->b[0] + d[1] * k->b[1] + d[2] * k->b[2];
            if (t < 0) t = 0;
            h2 = 0;
            for (i = 0; i < 3; i++) h2 += (d[i] - t * k->b[i]) * (d[i] - t * k->b[i]);
            g = k->g0;
        } else {
            double e[3], l2 = 0, u;
            for (i = 0; i < 3; i++) {
                e[i] = k->b[i] - k->a[i];
                l2 += e[i] * e[i];
            }
            u = (d[0] * e[0] + d[1] * e[1] + d[2] * e[2]) / l2;
            if (u < 0) u = 0;
            if (u > 1) u = 1;
            h2 = 0;
            for (i = 0; i < 3; i++) h2 += (d[i] - u * e[i]) * (d[i] - u * e[i]);
            g = k->g0 + (k->g1 - k->g0) * u;
        }
        term = g * k->rc2 / ((h2 + k->rc2) * (h2 + k->rc2));
        if (term > side[k->a[1] > 0]) side[k->a[1] > 0] = term;
    }
    return side[0] + side[1];
}

/* Boundary-layer thickness at a distance x from a leading edge. */
MO_DEF double mo_delta(const mo_flow *f, double x)
{
    return 0.37 * pow(x > 0 ? x + 0.02 : 0.02, 0.8) * f->re_m02;
}

/* 1 - amp (1 - tanh(3 d / delta)): the velocity factor of one layer. */
MO_DEF double mo_layer(double d, double delta, double amp)
{
    if (d < 0) d = 0;
    if (d >= 4 * delta) return 1;
    return 1 - amp * (1 - tanh(3 * d / delta));
}

/* Velocity factor in [0, 1]: 0 at (and inside) a wall, 1 outside every
   boundary layer and wake. Distances are first-order estimates from the
   analytic shapes. */
MO_DEF double mo_bl_factor(const mo_flow *f, const double P[3])
{
    double x = P[0], y = P[1], z = P[2], r = sqrt(y * y + z * z), fac = 1;
    /* fuselage and its wake */
    {
        double d, amp = 1;
        if (x <= MO_XBT) {      /* Rankine fore-body: H / |grad H| */
            double g[3], h = mo_rankine_h(x, y, z, g);
            double gl = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            d = gl > 0 ? h / gl : r;
        } else if (x <= 1) {
            double dr, rb = mo_body_r(x, &dr);
            d = (r - rb) / sqrt(1 + dr * dr);
        } else {
            d = r - mo_closure_r(x);
            amp = exp(-(x - 1) / 0.4);
        }
        fac *= mo_layer(d, mo_delta(f, x), amp);
    }
    /* wing and its wake */
    {
        double xle, c, zw, s, d, amp = 1, dy = fabs(y) - MO_W_HALFSPAN, run;
        mo_wing_station(dy > 0 ? (y > 0 ? MO_W_HALFSPAN : -MO_W_HALFSPAN) : y, &xle, &c, &zw);
        s = (x - xle) / c;
        if (s < 0) {
            d = sqrt((x - xle) * (x - xle) + (z - zw) * (z - zw));
            run = 0;
        } else if (s <= 1) {
            d = fabs(z - zw - c * mo_naca_c(s, MO_W_CAMBER, MO_W_CAMBER_POS))
                - c * mo_naca_t(s, MO_W_T);
            run = s * c;
        } else {
            d = fabs(z - zw - c * mo_naca_c(1, MO_W_CAMBER, MO_W_CAMBER_POS));
            amp = exp(-(x - xle - c) / 0.25);
            run = x - xle;
        }
        if (d < 0) d = 0;
        if (dy > 0) d = sqrt(d * d + dy * dy);
        fac *= mo_layer(d, mo_delta(f, run), amp);
    }
    /* fin and its wake */
    {
        double xle, c, s, d, amp = 1, run;
        mo_fin_station(z > MO_F_ZTIP ? MO_F_ZTIP : z < 0 ? 0 : z, &xle, &c);
        s = (x - xle) / c;
        if (s < 0) {
            d = sqrt((x - xle) * (x - xle) + y * y);
            run = 0;
        } else if (s <= 1) {
            d = fabs(y) - c * mo_naca_t(s, MO_F_T);
            run = s * c;
        } else {
            d = fabs(y);
            amp = exp(-(x - xle - c) / 0.25);
            run = x - xle;
        }
        if (d < 0) d = 0;
        if (z > MO_F_ZTIP) d = sqrt(d * d + (z - MO_F_ZTIP) * (z - MO_F_ZTIP));
        if (z < 0) d = sqrt(d * d + z * z);
        fac *= mo_layer(d, mo_delta(f, run), amp);
    }
    return fac;
}

/* Where a point lies inside a solid or the dead-water closure, the
   inviscid state is taken on the surface above it (radially for the body,
   normal to the chord plane for the wing and fin), as across a boundary
   layer: so holes carry smooth, bounded values too. */
MO_DEF void mo_surface_above(const double P[3], double S[3])
{
    double x = P[0], y = P[1], z = P[2], r = sqrt(y * y + z * z), rs = -1;
    S[0] = x;
    S[1] = y;
    S[2] = z;
    if (x > 0 && x < 1 && r < mo_body_r(x, NULL)) rs = mo_body_r(x, NULL);
    else if (x >= 1 && x < MO_XCLOSE && r < mo_closure_r(x)) rs = mo_closure_r(x);
    if (rs >= 0) {
        if (r > 0) {
            S[1] = y * rs / r;
            S[2] = z * rs / r;
        } else {
            S[1] = rs;
            S[2] = 0;
        }
        return;
    }
    if (mo_inside_wing(x, y, z)) {
        double xle, c, zw, s, cam, t;
        mo_wing_station(y, &xle, &c, &zw);
        s = (x - xle) / c;
        cam = zw + c * mo_naca_c(s, MO_W_CAMBER, MO_W_CAMBER_POS);
        t = c * mo_naca_t(s, MO_W_T);
        S[2] = z >= cam ? cam + t : cam - t;
    } else if (mo_inside_fin(x, y, z)) {
        double xle, c, t;
        mo_fin_station(z, &xle, &c);
        t = c * mo_naca_t((x - xle) / c, MO_F_T);
        S[1] = y >= 0 ? t : -t;
    }
}

/* The conserved variables at P: q[0..4] = rho, rho u, rho v, rho w, e0.
   Returns the local Mach number. */
MO_DEF double mo_flow_state(const mo_flow *f, const double P[3], double q[5])
{
    const double g = MO_GAMMA, gm1 = MO_GAMMA - 1, c2min = 0.3;
    double S[3], u[3], q2, core, c2i, rhoi, p, fac, c2, rho;
    mo_surface_above(P, S);
    mo_flow_velocity(f, S, u);
    q2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    core = mo_core_q2(f, P);
    c2i = 1 + 0.5 * gm1 * (f->q2inf - q2 - core);
    if (c2i < c2min) {          /* cap the speed */
        double q2max = f->q2inf + (1 - c2min) / (0.5 * gm1), s;
        if (core > q2max) core = q2max;
        s = sqrt((q2max - core) / q2);
        u[0] *= s;
        u[1] *= s;
        u[2] *= s;
        q2 = q2max - core;
        c2i = c2min;
    }
    rhoi = pow(c2i, 1 / gm1);
    p = pow(rhoi, g) / g;
    fac = mo_bl_factor(f, P);
    u[0] *= fac;
    u[1] *= fac;
    u[2] *= fac;
    q2 *= fac * fac;
    c2 = 1 + 0.5 * gm1 * (f->q2inf - q2 - core);
    rho = fac < 1 ? g * p / c2 : rhoi;
    q[0] = rho;
    q[1] = rho * u[0];
    q[2] = rho * u[1];
    q[3] = rho * u[2];
    q[4] = p / gm1 + 0.5 * rho * q2;
    return sqrt(q2 / c2);
}

/* ---- the grids ----------------------------------------------------------- */

MO_DEF void mo_grid_free(mo_grid *g)
{
    free(g->x);
    free(g->y);
    free(g->z);
    free(g->iblank);
    free(g->q);
    memset(g, 0, sizeof *g);
}

#define MO_AT(g, i, j, k) ((size_t)(i) + (size_t)(g)->ni * ((size_t)(j) + (size_t)(g)->nj * (size_t)(k)))

MO_DEF void mo_set(mo_grid *g, size_t v, double x, double y, double z)
{
    g->x[v] = x;
    g->y[v] = y;
    g->z[v] = z;
}

/* Surface of revolution point at (x, theta) and its outward normal. */
MO_DEF void mo_body_point(double x, double th, double s[3], double n[3])
{
    double dr, r = mo_body_r(x, &dr), l = sqrt(1 + dr * dr);
    s[0] = x;
    s[1] = r * cos(th);
    s[2] = r * sin(th);
    n[0] = -dr / l;
    n[1] = cos(th) / l;
    n[2] = sin(th) / l;
}

/* x positions along the meridian from x0 to x1, equally spaced in arc
   length after the clustering t -> mo_cluster2(t, beta). */
MO_DEF int mo_meridian(double x0, double x1, int n, double beta, double *out)
{
    const int m = 4096;
    double *xs = (double *)malloc(sizeof(double) * (m + 1)), *ss = (double *)malloc(sizeof(double) * (m + 1));
    int i, j = 0;
    if (!xs || !ss) {
        free(xs);
        free(ss);
        return 0;
    }
    for (i = 0; i <= m; i++) {
        xs[i] = x0 + (x1 - x0) * i / m;
        if (i == 0) ss[i] = 0;
        else {
            double ra = mo_body_r(xs[i - 1], NULL), rb = mo_body_r(xs[i], NULL);
            ss[i] = ss[i - 1] + sqrt((xs[i] - xs[i - 1]) * (xs[i] - xs[i - 1]) + (rb - ra) * (rb - ra));
        }
    }
    for (i = 0; i < n; i++) {
        double target = ss[m] * mo_cluster2(n > 1 ? (double)i / (n - 1) : 0, beta);
        while (j < m - 1 && ss[j + 1] < target) j++;
        out[i] = xs[j] + (xs[j + 1] - xs[j]) * (target - ss[j]) / (ss[j + 1] - ss[j]);
    }
    out[0] = x0;
    out[n - 1] = x1;
    free(xs);
    free(ss);
    return 1;
}

/* Body-of-revolution patch: theta from th0 to th1 (i), x from the meridian
   distribution (j), normal extrusion to `outer` (k). */
MO_DEF int mo_build_revolution(mo_grid *g, double th0, double th1, double x0, double x1,
                               double beta, double outer)
{
    double *xs = (double *)malloc(sizeof(double) * g->nj), *d = (double *)malloc(sizeof(double) * g->nk);
    int i, j, k;
    if (!xs || !d || !mo_meridian(x0, x1, g->nj, beta, xs)) {
        free(xs);
        free(d);
        return 0;
    }
    mo_geometric(g->nk, MO_B_D1, outer, d);
    for (k = 0; k < g->nk; k++)
        for (j = 0; j < g->nj; j++)
            for (i = 0; i < g->ni; i++) {
                double th = th0 + (th1 - th0) * i / (g->ni - 1), s[3], n[3];
                mo_body_point(xs[j], th, s, n);
                mo_set(g, MO_AT(g, i, j, k), s[0] + d[k] * n[0], s[1] + d[k] * n[1],
                       s[2] + d[k] * n[2]);
            }
    free(xs);
    free(d);
    return 1;
}

/* Nose cap: a square patch (its projection on the y-z plane, half side
   Rmax/2) over the nose, extruded along the surface normal. */
MO_DEF int mo_build_cap(mo_grid *g)
{
    double *d = (double *)malloc(sizeof(double) * g->nk);
    int i, j, k;
    if (!d) return 0;
    mo_geometric(g->nk, MO_B_D1, MO_B_OUTER, d);
    for (k = 0; k < g->nk; k++)
        for (j = 0; j < g->nj; j++)
            for (i = 0; i < g->ni; i++) {
                double u = -1 + 2.0 * i / (g->ni - 1), v = -1 + 2.0 * j / (g->nj - 1);
                double y = MO_CAP_HALF * u, z = MO_CAP_HALF * v, x = mo_rankine_x(sqrt(y * y + z * z));
                double n[3], l;
                mo_rankine_h(x, y, z, n);
                l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                mo_set(g, MO_AT(g, i, j, k), x + d[k] * n[0] / l, y + d[k] * n[1] / l,
                       z + d[k] * n[2] / l);
            }
    free(d);
    return 1;
}

/* 2D O-grid around a unit-chord section (ni around, nk off the wall):
   X, Z arrays of ni*nk, i fastest. i = 0 and ni-1 are the trailing edge,
   the lower surface (Z < 0) first. Wall-orthogonal algebraic grid: P(s) =
   A + s (B - A) + s (1 - s)^2 (D n - (B - A)), A on the wall, B on an
   ellipse `outer` chords away, n the wall normal. */
MO_DEF int mo_section_grid(int ni, int nk, double t, double m, double p, double outer, double d1,
                           double *X, double *Z)
{
    double *ax = (double *)malloc(sizeof(double) * ni), *az = (double *)malloc(sizeof(double) * ni);
    double *s = (double *)malloc(sizeof(double) * nk);
    int i, k;
    if (!ax || !az || !s) {
        free(ax);
        free(az);
        free(s);
        return 0;
    }
    for (i = 0; i < ni; i++) {
        double ph = 2 * MO_PI * i / (ni - 1), x = 0.5 * (1 + cos(ph));
        double th = mo_naca_t(x, t);
        ax[i] = x;
        az[i] = mo_naca_c(x, m, p) + (i <= (ni - 1) / 2 ? -th : th);
    }
    ax[0] = ax[ni - 1] = 1;
    az[0] = az[ni - 1] = mo_naca_c(1, m, p);
    mo_geometric(nk, d1, outer, s);
    for (i = 0; i < ni; i++) {
        int im = i > 0 ? i - 1 : ni - 2, ip = i < ni - 1 ? i + 1 : 1;
        double tx = ax[ip] - ax[im], tz = az[ip] - az[im], l = sqrt(tx * tx + tz * tz);
        double nx = -tz / l, nz = tx / l, ph = 2 * MO_PI * i / (ni - 1);
        double bx = 0.5 + (0.5 + outer) * cos(ph), bz = -outer * sin(ph);
        for (k = 0; k < nk; k++) {
            double sk = s[k] / outer, h = sk * (1 - sk) * (1 - sk);
            X[i + (size_t)ni * k] = ax[i] + sk * (bx - ax[i]) + h * (outer * nx - (bx - ax[i]));
            Z[i + (size_t)ni * k] = az[i] + sk * (bz - az[i]) + h * (outer * nz - (bz - az[i]));
        }
    }
    free(ax);
    free(az);
    free(s);
    return 1;
}

MO_DEF int mo_build_wing(mo_grid *g, int fin)
{
    size_t n2 = (size_t)g->ni * g->nk;
    double *X = (double *)malloc(sizeof(double) * n2), *Z = (double *)malloc(sizeof(double) * n2);
    int i, j, k;
    if (!X || !Z) {
        free(X);
        free(Z);
        return 0;
    }
    if (!mo_section_grid(g->ni, g->nk, fin ? MO_F_T : MO_W_T, fin ? 0 : MO_W_CAMBER,
                         MO_W_CAMBER_POS, fin ? MO_F_OUTER : MO_W_OUTER, MO_W_D1, X, Z)) {
        free(X);
        free(Z);
        return 0;
    }
    for (j = 0; j < g->nj; j++) {
        double t = mo_cluster2((double)j / (g->nj - 1), 1.2), xle, c, zw = 0, span;
        if (fin) {
            span = MO_F_Z0 + (MO_F_ZTIP - MO_F_Z0) * t;
            mo_fin_station(span, &xle, &c);
        } else {
            span = -MO_W_HALFSPAN + 2 * MO_W_HALFSPAN * t;
            mo_wing_station(span, &xle, &c, &zw);
        }
        for (k = 0; k < g->nk; k++)
            for (i = 0; i < g->ni; i++) {
                size_t v2 = i + (size_t)g->ni * k;
                double px = xle + c * X[v2], pn = c * Z[v2];
                if (fin) mo_set(g, MO_AT(g, i, j, k), px, pn, span);
                else mo_set(g, MO_AT(g, i, j, k), px, span, zw + pn);
            }
    }
    free(X);
    free(Z);
    return 1;
}

/* Cartesian box; stretch > 0: sinh-stretched away from the centre. */
MO_DEF void mo_build_box(mo_grid *g, const double lo[3], const double hi[3], double stretch)
{
    int i, j, k;
    for (k = 0; k < g->nk; k++)
        for (j = 0; j < g->nj; j++)
            for (i = 0; i < g->ni; i++) {
                int idx[3], nn[3], a;
                double p[3];
                idx[0] = i; idx[1] = j; idx[2] = k;
                nn[0] = g->ni; nn[1] = g->nj; nn[2] = g->nk;
                for (a = 0; a < 3; a++) {
                    double t = -1 + 2.0 * idx[a] / (nn[a] - 1);
                    double f = stretch > 0 ? sinh(stretch * t) / sinh(stretch) : t;
                    p[a] = 0.5 * (lo[a] + hi[a]) + 0.5 * (hi[a] - lo[a]) * f;
                }
                mo_set(g, MO_AT(g, i, j, k), p[0], p[1], p[2]);
            }
}

/* Cell-edge extremes of a grid. */
MO_DEF void mo_edges(const mo_grid *g, double *emin, double *emax)
{
    double lo = HUGE_VAL, hi = 0;
    int i, j, k, a;
    for (k = 0; k < g->nk; k++)
        for (j = 0; j < g->nj; j++)
            for (i = 0; i < g->ni; i++) {
                size_t v = MO_AT(g, i, j, k);
                for (a = 0; a < 3; a++) {
                    size_t w;
                    double dx, dy, dz, e;
                    if (a == 0 && i + 1 >= g->ni) continue;
                    if (a == 1 && j + 1 >= g->nj) continue;
                    if (a == 2 && k + 1 >= g->nk) continue;
                    w = a == 0 ? v + 1 : a == 1 ? v + (size_t)g->ni : v + (size_t)g->ni * g->nj;
                    dx = g->x[w] - g->x[v];
                    dy = g->y[w] - g->y[v];
                    dz = g->z[w] - g->z[v];
                    e = sqrt(dx * dx + dy * dy + dz * dz);
                    if (e < lo) lo = e;
                    if (e > hi) hi = e;
                }
            }
    *emin = lo;
    *emax = hi;
}

/* Builds grid `which` of configuration c: coordinates, IBLANK, Q. Returns
   1, or 0 if memory ran out (g is then empty). */
MO_DEF int mo_grid_build(const mo_config *c, int which, mo_grid *g)
{
    static const double near_lo[3] = { -0.15, -0.50, -0.34 }, near_hi[3] = { 1.35, 0.50, 0.36 };
    static const double mid_lo[3] = { -0.8, -1.0, -0.9 }, mid_hi[3] = { 2.4, 1.0, 0.9 };
    static const double far_lo[3] = { -6.0, -6.0, -6.0 }, far_hi[3] = { 8.0, 6.0, 6.0 };
    mo_flow *flow;
    size_t v;
    int ok = 1;
    memset(g, 0, sizeof *g);
    if (which < 0 || which >= MO_GRID_COUNT) return 0;
    g->ni = c->dims[which].ni;
    g->nj = c->dims[which].nj;
    g->nk = c->dims[which].nk;
    if (g->ni < 2 || g->nj < 2 || g->nk < 2) return 0;
    g->n = (size_t)g->ni * g->nj * g->nk;
    g->x = (double *)malloc(sizeof(double) * g->n);
    g->y = (double *)malloc(sizeof(double) * g->n);
    g->z = (double *)malloc(sizeof(double) * g->n);
    g->iblank = (int *)malloc(sizeof(int) * g->n);
    g->q = (double *)malloc(sizeof(double) * g->n * 5);
    flow = (mo_flow *)malloc(sizeof *flow);
    if (!g->x || !g->y || !g->z || !g->iblank || !g->q || !flow) {
        free(flow);
        mo_grid_free(g);
        return 0;
    }
    switch (which) {
    case MO_FUSELAGE: {
        /* the O-grid starts on the nose where R = 0.3 Rmax (the cap covers
           the tip) and ends at the base; the seam is at the bottom */
        ok = mo_build_revolution(g, -MO_PI / 2, 1.5 * MO_PI, mo_rankine_x(MO_FUS_RSTART), 1.0,
                                 1.5, MO_B_OUTER);
        break;
    }
    case MO_NOSE_CAP: ok = mo_build_cap(g); break;
    case MO_WING: ok = mo_build_wing(g, 0); break;
    case MO_FIN: ok = mo_build_wing(g, 1); break;
    case MO_FAIRING_RIGHT:
        ok = mo_build_revolution(g, MO_FAIR_THETA - MO_FAIR_HALF, MO_FAIR_THETA + MO_FAIR_HALF,
                                 MO_FAIR_X0, MO_FAIR_X1, 0.8, MO_FAIR_OUTER);
        break;
    case MO_FAIRING_LEFT:
        ok = mo_build_revolution(g, MO_PI - MO_FAIR_THETA - MO_FAIR_HALF,
                                 MO_PI - MO_FAIR_THETA + MO_FAIR_HALF, MO_FAIR_X0, MO_FAIR_X1, 0.8,
                                 MO_FAIR_OUTER);
        break;
    case MO_BG_NEAR: mo_build_box(g, near_lo, near_hi, 0); break;
    case MO_BG_MID: mo_build_box(g, mid_lo, mid_hi, 0); break;
    default: mo_build_box(g, far_lo, far_hi, 3.0); break;
    }
    if (!ok) {
        free(flow);
        mo_grid_free(g);
        return 0;
    }
    /* IBLANK: holes inside the solids, then optionally a fringe layer */
    for (v = 0; v < g->n; v++) g->iblank[v] = mo_inside_solid(g->x[v], g->y[v], g->z[v]) ? 0 : 1;
    if (c->fringe) {
        int i, j, k;
        for (k = 0; k < g->nk; k++)
            for (j = 0; j < g->nj; j++)
                for (i = 0; i < g->ni; i++) {
                    size_t w = MO_AT(g, i, j, k);
                    int hole = 0;
                    if (g->iblank[w] != 1) continue;
                    if (i > 0 && g->iblank[w - 1] == 0) hole = 1;
                    if (i + 1 < g->ni && g->iblank[w + 1] == 0) hole = 1;
                    if (j > 0 && g->iblank[w - g->ni] == 0) hole = 1;
                    if (j + 1 < g->nj && g->iblank[w + g->ni] == 0) hole = 1;
                    if (k > 0 && g->iblank[w - (size_t)g->ni * g->nj] == 0) hole = 1;
                    if (k + 1 < g->nk && g->iblank[w + (size_t)g->ni * g->nj] == 0) hole = 1;
                    if (hole) g->iblank[w] = 2;   /* marked; becomes -1 below */
                }
        for (v = 0; v < g->n; v++)
            if (g->iblank[v] == 2) g->iblank[v] = -1;
    }
    /* the flow */
    mo_flow_init(flow);
    for (v = 0; v < g->n; v++) {
        double P[3], q[5];
        int a;
        P[0] = g->x[v];
        P[1] = g->y[v];
        P[2] = g->z[v];
        mo_flow_state(flow, P, q);
        for (a = 0; a < 5; a++) g->q[(size_t)a * g->n + v] = q[a];
    }
    free(flow);
    return 1;
}

MO_DEF void mo_grid_stats(const mo_grid *g, mo_stats *s)
{
    size_t v;
    memset(s, 0, sizeof *s);
    s->points = g->n;
    s->rho_min = HUGE_VAL;
    s->rho_max = -HUGE_VAL;
    s->bounds[0] = s->bounds[1] = s->bounds[2] = HUGE_VAL;
    s->bounds[3] = s->bounds[4] = s->bounds[5] = -HUGE_VAL;
    for (v = 0; v < g->n; v++) {
        double rho = g->q[v], u = g->q[g->n + v] / rho, w = g->q[2 * g->n + v] / rho,
               t = g->q[3 * g->n + v] / rho, q2 = u * u + w * w + t * t;
        double p = (MO_GAMMA - 1) * (g->q[4 * g->n + v] - 0.5 * rho * q2);
        double mach = sqrt(q2 * rho / (MO_GAMMA * p));
        if (g->iblank[v] == 0) s->holes++;
        if (g->iblank[v] < 0) s->fringe++;
        if (g->iblank[v] != 0) {
            if (rho < s->rho_min) s->rho_min = rho;
            if (rho > s->rho_max) s->rho_max = rho;
            if (mach > s->mach_max) s->mach_max = mach;
        }
        if (g->x[v] < s->bounds[0]) s->bounds[0] = g->x[v];
        if (g->y[v] < s->bounds[1]) s->bounds[1] = g->y[v];
        if (g->z[v] < s->bounds[2]) s->bounds[2] = g->z[v];
        if (g->x[v] > s->bounds[3]) s->bounds[3] = g->x[v];
        if (g->y[v] > s->bounds[4]) s->bounds[4] = g->y[v];
        if (g->z[v] > s->bounds[5]) s->bounds[5] = g->z[v];
    }
    mo_edges(g, &s->min_edge, &s->max_edge);
}

/* ---- the writer: Fortran unformatted, 4-byte markers, little-endian ---- */

typedef struct mo_out {
    FILE *fp;
    size_t max_sub;             /* longest subrecord payload */
    uint64_t total, left;       /* current record: all bytes, bytes not yet written */
    uint64_t chunk, chunk_left; /* current subrecord */
    int first, failed;
    size_t used;
    unsigned char buf[1 << 16];
} mo_out;

MO_DEF void mo_raw(mo_out *o, const unsigned char *p, size_t n)
{
    while (n) {
        size_t take = sizeof o->buf - o->used < n ? sizeof o->buf - o->used : n;
        memcpy(o->buf + o->used, p, take);
        o->used += take;
        p += take;
        n -= take;
        if (o->used == sizeof o->buf) {
            if (fwrite(o->buf, 1, o->used, o->fp) != o->used) o->failed = 1;
            o->used = 0;
        }
    }
}

MO_DEF void mo_marker(mo_out *o, int64_t v)
{
    uint32_t u = (uint32_t)(int32_t)v;
    unsigned char b[4];
    b[0] = (unsigned char)u;
    b[1] = (unsigned char)(u >> 8);
    b[2] = (unsigned char)(u >> 16);
    b[3] = (unsigned char)(u >> 24);
    mo_raw(o, b, 4);
}

MO_DEF void mo_sub_begin(mo_out *o)
{
    o->chunk = o->left < o->max_sub ? o->left : o->max_sub;
    o->chunk_left = o->chunk;
    mo_marker(o, o->chunk < o->left ? -(int64_t)o->chunk : (int64_t)o->chunk);
}

MO_DEF void mo_sub_end(mo_out *o)
{
    mo_marker(o, o->first ? (int64_t)o->chunk : -(int64_t)o->chunk);
    o->first = 0;
}

MO_DEF void mo_rec_begin(mo_out *o, uint64_t bytes)
{
    o->total = o->left = bytes;
    o->first = 1;
    mo_sub_begin(o);
    if (bytes == 0) mo_sub_end(o);
}

MO_DEF void mo_rec_bytes(mo_out *o, const unsigned char *p, size_t n)
{
    while (n) {
        size_t take = o->chunk_left < n ? (size_t)o->chunk_left : n;
        if (take > o->left) take = (size_t)o->left;
        if (take == 0) {        /* more data than the record announced */
            o->failed = 1;
            return;
        }
        mo_raw(o, p, take);
        p += take;
        n -= take;
        o->chunk_left -= take;
        o->left -= take;
        if (o->chunk_left == 0) {
            mo_sub_end(o);
            if (o->left) mo_sub_begin(o);
        }
    }
}

MO_DEF void mo_rec_i32(mo_out *o, int32_t v)
{
    uint32_t u = (uint32_t)v;
    unsigned char b[4];
    b[0] = (unsigned char)u;
    b[1] = (unsigned char)(u >> 8);
    b[2] = (unsigned char)(u >> 16);
    b[3] = (unsigned char)(u >> 24);
    mo_rec_bytes(o, b, 4);
}

MO_DEF void mo_rec_f32(mo_out *o, double v)
{
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    mo_rec_i32(o, (int32_t)u);
}

MO_DEF void mo_rec_end(mo_out *o)
{
    if (o->left) o->failed = 1;    /* fewer bytes than announced */
}

MO_DEF int mo_out_open(mo_out *o, const char *path, size_t max_sub)
{
    memset(o, 0, sizeof *o);
    o->max_sub = max_sub ? max_sub : 2147483639u;
    o->fp = fopen(path, "wb");
    return o->fp != NULL;
}

MO_DEF int mo_out_close(mo_out *o)
{
    int ok = !o->failed;
    if (o->used && fwrite(o->buf, 1, o->used, o->fp) != o->used) ok = 0;
    if (fclose(o->fp) != 0) ok = 0;
    o->fp = NULL;
    return ok;
}

MO_DEF void mo_header(mo_out *o, const mo_config *c)
{
    int g;
    mo_rec_begin(o, 4);
    mo_rec_i32(o, MO_GRID_COUNT);
    mo_rec_end(o);
    mo_rec_begin(o, 12 * MO_GRID_COUNT);
    for (g = 0; g < MO_GRID_COUNT; g++) {
        mo_rec_i32(o, c->dims[g].ni);
        mo_rec_i32(o, c->dims[g].nj);
        mo_rec_i32(o, c->dims[g].nk);
    }
    mo_rec_end(o);
}

/* Writes the XYZ and Q files. stats (may be NULL) gets MO_GRID_COUNT
   entries. Returns 1, or 0 with a message in err. */
MO_DEF int mo_write(const mo_config *c, const char *xyz_path, const char *q_path, mo_stats *stats,
                    char *err, size_t errsize)
{
    mo_out *ox = (mo_out *)malloc(sizeof *ox), *oq = (mo_out *)malloc(sizeof *oq);
    int g, ok = 1;
    if (err && errsize) err[0] = 0;
    if (!ox || !oq) {
        if (err) snprintf(err, errsize, "out of memory");
        free(ox);
        free(oq);
        return 0;
    }
    if (!mo_out_open(ox, xyz_path, c->max_subrecord)) {
        if (err) snprintf(err, errsize, "%.400s: cannot open for writing", xyz_path);
        free(ox);
        free(oq);
        return 0;
    }
    if (!mo_out_open(oq, q_path, c->max_subrecord)) {
        if (err) snprintf(err, errsize, "%.400s: cannot open for writing", q_path);
        mo_out_close(ox);
        free(ox);
        free(oq);
        return 0;
    }
    mo_header(ox, c);
    mo_header(oq, c);
    for (g = 0; g < MO_GRID_COUNT && ok; g++) {
        mo_grid gr;
        size_t v, a;
        if (!mo_grid_build(c, g, &gr)) {
            if (err) snprintf(err, errsize, "grid %d (%s): out of memory or bad dimensions", g + 1,
                              mo_grid_name(g));
            ok = 0;
            break;
        }
        if (stats) mo_grid_stats(&gr, &stats[g]);
        if (c->on_grid) c->on_grid(c->user, g, &gr);
        mo_rec_begin(ox, (uint64_t)gr.n * 16);
        for (v = 0; v < gr.n; v++) mo_rec_f32(ox, gr.x[v]);
        for (v = 0; v < gr.n; v++) mo_rec_f32(ox, gr.y[v]);
        for (v = 0; v < gr.n; v++) mo_rec_f32(ox, gr.z[v]);
        for (v = 0; v < gr.n; v++) mo_rec_i32(ox, gr.iblank[v]);
        mo_rec_end(ox);
        mo_rec_begin(oq, 16);
        mo_rec_f32(oq, MO_MACH);
        mo_rec_f32(oq, MO_ALPHA_DEG);
        mo_rec_f32(oq, MO_RE);
        mo_rec_f32(oq, MO_TIME);
        mo_rec_end(oq);
        mo_rec_begin(oq, (uint64_t)gr.n * 20);
        for (a = 0; a < 5 * gr.n; a++) mo_rec_f32(oq, gr.q[a]);
        mo_rec_end(oq);
        mo_grid_free(&gr);
    }
    if (!mo_out_close(ox) && ok) {
        if (err) snprintf(err, errsize, "%.400s: write failed", xyz_path);
        ok = 0;
    }
    if (!mo_out_close(oq) && ok) {
        if (err) snprintf(err, errsize, "%.400s: write failed", q_path);
        ok = 0;
    }
    free(ox);
    free(oq);
    return ok;
}

MO_DEF void mo_print_info(FILE *fp, const mo_config *c, const mo_stats *s)
{
    double lo = HUGE_VAL, hi = 0;
    size_t n = 0, holes = 0;
    int g;
    fprintf(fp, "%-3s %-14s %15s %10s %10s %7s %9s %9s  %s\n", "#", "grid", "dims", "points",
            "holes", "holes%", "min edge", "max edge", "field points: density, max Mach");
    for (g = 0; g < MO_GRID_COUNT; g++) {
        char dims[48];
        snprintf(dims, sizeof dims, "%dx%dx%d", c->dims[g].ni, c->dims[g].nj, c->dims[g].nk);
        fprintf(fp, "%-3d %-14s %15s %10lu %10lu %6.2f%% %9.3g %9.3g  %.3f..%.3f, %.2f\n", g + 1,
                mo_grid_name(g), dims, (unsigned long)s[g].points, (unsigned long)s[g].holes,
                100.0 * (double)s[g].holes / (double)s[g].points, s[g].min_edge, s[g].max_edge,
                s[g].rho_min, s[g].rho_max, s[g].mach_max);
        n += s[g].points;
        holes += s[g].holes;
        if (s[g].min_edge < lo) lo = s[g].min_edge;
        if (s[g].max_edge > hi) hi = s[g].max_edge;
    }
    fprintf(fp, "    %-14s %15s %10lu %10lu %6.2f%% %9.3g %9.3g  edge ratio %.3g\n", "all", "",
            (unsigned long)n, (unsigned long)holes, 100.0 * (double)holes / (double)n, lo, hi,
            hi / lo);
}

#endif /* MAKE_OVERSET_H */
