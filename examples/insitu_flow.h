/* insitu_flow.h - the small solver of examples 06 and 09: dye carried by the potential flow past a
   cylinder, by semi-Lagrangian steps (each point takes the value at its departure point, from the
   O-grid near the body and from the background elsewhere), on an overset pair: a Cartesian
   background grid with an IBLANK hole and a curvilinear O-grid around the cylinder, whose wall
   (the O-grid's innermost points) is an opaque surface. flow_setup makes the grids' arrays and the
   first field; flow_step advances it; flow_grids describes the three grids for dvr. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

enum { BI = 73, BJ = 65, BK = 9, OI = 73, OJ = 25, OK = BK };
static const double X0 = -4, X1 = 5, Y0 = -4, Y1 = 4, Z0 = -1, Z1 = 1;   /* the background */
static const double R0 = 1, R1 = 2.5;    /* the cylinder, and the O-grid's outer radius */
static const double AMPLITUDE = 0.5, PI = 3.14159265358979323846;   /* of the heave, with --move */

typedef struct { double cy; float *x, *y, *z; } ogrid;   /* the O-grid at one instant */

static float bx[BI], by[BJ], bz[BK];    /* background: axis arrays */
static int hole[BI * BJ * BK], wall[6 * (OI - 1) * (OK - 1)];
static float *bs[2], *os[2];            /* scalars, this step and the next */

static double now(void)
{
    struct timespec t;
    return clock_gettime(CLOCK_MONOTONIC, &t) ? 0 : (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void o_place(ogrid *o, double cy)   /* the O-grid's points around (0, cy) */
{
    o->cy = cy;
    for (int k = 0; k < OK; k++)
        for (int j = 0; j < OJ; j++)
            for (int i = 0; i < OI; i++) {
                double t = 2 * PI * i / (OI - 1), r = R0 + (R1 - R0) * j / (OJ - 1);
                size_t v = (size_t)i + OI * ((size_t)j + OJ * (size_t)k);
                o->x[v] = (float)(r * cos(t));
                o->y[v] = (float)(cy + r * sin(t));
                o->z[v] = bz[k];
            }
}

static float dye0(double x, double y, double z)   /* five blobs upstream, thinner at the ends */
{
    double s = 0;
    for (int b = 0; b < 5; b++) s += exp(-((x + 2.8) * (x + 2.8) + (y + 1.6 - 0.8 * b) * (y + 1.6 - 0.8 * b)) / 0.08);
    return (float)(s * exp(-z * z / 0.6));
}

static void flow(double cy, double x, double y, double *u, double *v)  /* potential flow, U = 1 */
{
    double Y = y - cy, r2 = x * x + Y * Y, k = r2 < R0 * R0 ? 0 : R0 * R0 / (r2 * r2);
    *u = r2 < R0 * R0 ? 0 : 1 - k * (x * x - Y * Y);
    *v = -2 * k * x * Y;
}

static double lerp2(const float *s, int ni, int nj, int k, double fi, double fj)
{
    int i = fi < ni - 2 ? (int)fi : ni - 2, j = fj < nj - 2 ? (int)fj : nj - 2;
    double a = fi - i, b = fj - j;
    const float *p = s + (size_t)i + (size_t)ni * ((size_t)j + (size_t)nj * (size_t)k);
    return (1 - b) * ((1 - a) * p[0] + a * p[1]) + b * ((1 - a) * p[ni] + a * p[ni + 1]);
}

/* The old field at (x, y) in plane k: from the O-grid near the body, else the background. */
static double donor(double cy, int k, double x, double y)
{
    double Y = y - cy, r = sqrt(x * x + Y * Y), t = atan2(Y, x);
    if (r < R0) return 0;
    if (r < R1 - 0.2) {
        if (t < 0) t += 2 * PI;
        return lerp2(os[0], OI, OJ, k, t / (2 * PI) * (OI - 1), (r - R0) / (R1 - R0) * (OJ - 1));
    }
    double fi = (x - X0) / (X1 - X0) * (BI - 1), fj = (y - Y0) / (Y1 - Y0) * (BJ - 1);
    if (fi < 0 || fj < 0 || fi > BI - 1 || fj > BJ - 1) return 0;
    return lerp2(bs[0], BI, BJ, k, fi, fj);
}

/* One semi-Lagrangian step of length dt; the cylinder moves from cy0 to o->cy. */
static void step(double dt, double cy0, const ogrid *o)
{
    for (int k = 0; k < BK; k++)
        for (int j = 0; j < BJ; j++)
            for (int i = 0; i < BI; i++) {
                double u, v;
                flow(o->cy, bx[i], by[j], &u, &v);
                bs[1][i + BI * (j + BJ * k)] = (float)donor(cy0, k, bx[i] - u * dt, by[j] - v * dt);
            }
    for (size_t p = 0; p < (size_t)OI * OJ * OK; p++) {
        double u, v;
        flow(o->cy, o->x[p], o->y[p], &u, &v);
        os[1][p] = (float)donor(cy0, (int)(p / (OI * OJ)), o->x[p] - u * dt, o->y[p] - v * dt);
    }
    float *t = bs[0], *u = os[0];
    bs[0] = bs[1], bs[1] = t, os[0] = os[1], os[1] = u;
}

static int nw;                            /* the wall's indices in use */

/* The arrays and the first field (with `move`, the hole covers the heave); 0: out of memory. */
static int flow_setup(int move, ogrid o[2])
{
    for (int k = 0; k + 1 < OK; k++)
        for (int i = 0; i + 1 < OI; i++) {
            int v = i + OI * OJ * k, q[6] = { v, v + 1, v + 1 + OI * OJ, v, v + 1 + OI * OJ, v + OI * OJ };
            for (int c = 0; c < 6; c++) wall[nw++] = q[c];
        }
    for (int i = 0; i < BI; i++) bx[i] = (float)(X0 + (X1 - X0) * i / (BI - 1));
    for (int j = 0; j < BJ; j++) by[j] = (float)(Y0 + (Y1 - Y0) * j / (BJ - 1));
    for (int k = 0; k < BK; k++) bz[k] = (float)(Z0 + (Z1 - Z0) * k / (BK - 1));
    size_t nb = (size_t)BI * BJ * BK, no = (size_t)OI * OJ * OK;
    for (int b = 0; b < 2; b++) {
        bs[b] = calloc(nb, sizeof(float));
        os[b] = calloc(no, sizeof(float));
        o[b].x = malloc(no * sizeof(float)); o[b].y = malloc(no * sizeof(float));
        o[b].z = malloc(no * sizeof(float));
        if (!bs[b] || !os[b] || !o[b].x || !o[b].y || !o[b].z) return 0;
    }
    /* The hole: background points within R0 + 0.1 of any place the cylinder's axis visits. */
    for (size_t p = 0; p < nb; p++) {
        double x = bx[p % BI], y = by[p / BI % BJ], d = fabs(y) - (move ? AMPLITUDE : 0);
        hole[p] = sqrt(x * x + (d > 0 ? d * d : 0)) > R0 + 0.1;
        bs[0][p] = dye0(x, y, bz[p / (BI * BJ)]);
    }
    o_place(&o[0], 0.0);
    for (size_t p = 0; p < no; p++) os[0][p] = dye0(o[0].x[p], o[0].y[p], o[0].z[p]);
    return 1;
}

/* The background, the O-grid (at o) and its wall, as dvr grids. */
static void flow_grids(const ogrid *o, dvr_grid g[3])
{
    size_t no = (size_t)OI * OJ * OK;
    g[0] = (dvr_grid){ .kind = DVR_GRID_RECTILINEAR, .ni = BI, .nj = BJ, .nk = BK, .x = bx, .y = by, .z = bz,
                       .scalar = bs[0], .iblank = hole };
    g[1] = (dvr_grid){ .kind = DVR_GRID_CURVILINEAR, .ni = OI, .nj = OJ, .nk = OK, .x = o->x, .y = o->y,
                       .z = o->z, .scalar = os[0] };
    g[2] = (dvr_grid){ .kind = DVR_GRID_SURFACE, .point_count = no, .x = o->x, .y = o->y, .z = o->z,
                       .triangle_count = (size_t)nw / 3, .triangles = wall, .color = { 0.6f, 0.6f, 0.65f, 1 } };
}

static void flow_free(ogrid o[2])
{
    for (int b = 0; b < 2; b++) { free(bs[b]); free(os[b]); free(o[b].x); free(o[b].y); free(o[b].z); }
}
