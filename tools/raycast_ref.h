/* raycast_ref.h - the independent reference renderer for dvr's tests.

   A brute-force ray caster in double precision. It shares nothing with the
   scanline renderer in dvr.h but the public input structs (dvr_grid,
   dvr_view, dvr_tf_point): it includes dvr.h without DVR_IMPLEMENTATION and
   calls none of its functions. Tests compare dvr_render() against it.

       #include "tools/raycast_ref.h"
       double *rgba = malloc((size_t)w * h * 4 * sizeof *rgba);
       char msg[256];
       if (ref_render(grids, n, &view, tf, tf_count, w, h, rgba, msg, sizeof msg))
           puts(msg);

   WHAT IT COMPUTES (the contract both renderers follow)
       cells        structured grids (curvilinear, rectilinear), float32 or
                    float64, optional IBLANK. A cell is a hole if any of its
                    8 vertices has iblank 0 or a non-finite coordinate or
                    scalar.
       faces        a face perpendicular to axis a with lowest corner b spans
                    the other two axes u < v; corners v00 = b, v10 = b+e_u,
                    v11 = b+e_u+e_v, v01 = b+e_v; triangles (v00,v10,v11) and
                    (v00,v11,v01). Present if a non-hole cell lies on either
                    side, a boundary face if on exactly one side.
       view         paper §6: Vbb = bounds of the finite vertices clipped to
                    the restrict box; c its centre, d its diagonal;
                    R = Rz Ry Rx (degrees, right-handed) applied to p - c;
                    e_s = e_o s h / d; perspective x_s = e_s (x_v + x_t) /
                    (e_o - z_t - z_v); orthographic x_s = (s h / d)(x_v + x_t).
                    The pixel (px, py), py = 0 at the bottom, is the ray
                    through screen (px + 0.5 - W/2, py + 0.5 - H/2).
       ray          every triangle the ray's line crosses is a hit, with its
                    world distance t along the ray, its grid, its barycentric
                    scalar and, on a boundary face, whether the ray enters
                    the face's cell there (decided from the geometry: the
                    side of the triangle's plane the cell lies on). Hits are
                    sorted by t. A counter per grid: +1 on entering, -1 on
                    leaving. The restrict box's entry and exit are hits too
                    (their value interpolated linearly in t between the
                    nearest grid hits, or the one neighbour's value). The
                    segment between consecutive hits a, b counts when it is
                    inside the restrict box (if any) and some grid counter
                    is > 0 after a: value (v_a + v_b)/2, length t_b - t_a,
                    TF looked up at the value, alpha = -expm1(-tau L), colour
                    rgb*alpha, composited front to back with no early stop.
       output       rgba, rows bottom to top, premultiplied: (C, 1 - T).

   HOW (choices the contract leaves open)
       - Hit test: each vertex is moved into the ray's frame (origin on the
         ray, z along it); a triangle is hit when the ray's point lies in its
         2D projection. Edge functions are evaluated with the edge's two
         vertices in a canonical order (lower vertex index first), so the
         two triangles that share an edge get exactly opposite values; a
         point exactly on an edge or vertex is decided as if it were moved an
         infinitesimal step along +x (then +y) of the ray frame. So a ray
         through a shared edge or vertex hits exactly one of the triangles on
         either side, and a ray crossing a closed boundary surface always
         enters and leaves it the same number of times.
       - Enter or leave: the triangle's normal n = (v1-v0) x (v2-v0); the
         cell's side is the sign of n . (p - v0) for p the centroid of the
         cell's opposite face (falling back to farther vertex layers along the
         same axis if that is 0, as in a collapsed cell); the ray enters when
         sign(n . direction), taken from the same 2D test, equals it. A face
         whose side cannot be decided counts as interior.
       - The whole line of the ray is intersected (also behind the eye in
         perspective), so grid counters are right even when the eye is inside
         a grid. Nothing drawable is behind the eye: the Vbb is in front of
         it by the z_t limit.
       - Ties in t: leaving hits first, then the restrict box's exit, its
         entry, interior hits, entering hits; then by grid and triangle.
       - Alpha is accumulated as A += T*alpha (equal to 1 - T, but exact for
         small alpha).
       - Acceleration: triangles binned per pixel by the padded bounding box
         of their projected vertices (conservative; a triangle that straddles
         the eye's plane is tested by every pixel).

   Errors: returns nonzero and writes a message for bad arguments, an empty
   scene or Vbb, a z_t beyond its limit, or an allocation failure.
*/
#ifndef RAYCAST_REF_H
#define RAYCAST_REF_H

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../dvr.h"

#define REF_PI 3.14159265358979323846

#if defined(__GNUC__) || defined(__clang__)
#define REF_FN static __attribute__((unused))
#else
#define REF_FN static
#endif

typedef struct ref_grid_data {   /* one grid, in double */
    int ni, nj, nk;
    size_t nv;
    double *p;                   /* 3*nv world coordinates */
    double *s;                   /* nv scalars */
    unsigned char *pfin;         /* nv: 1 if all three coordinates are finite */
    unsigned char *cell_ok;      /* (ni-1)(nj-1)(nk-1): 1 = drawn */
    double *scr;                 /* 3*nv: screen x, y and w (w: depth from
                                    the eye's plane, perspective only) */
} ref_grid_data;

typedef struct ref_tri {
    size_t v[3];                 /* vertex indices in the grid */
    uint32_t grid;
    signed char side;            /* boundary: +1 / -1 the cell's side of
                                    n = (v1-v0) x (v2-v0); 0 interior */
} ref_tri;

typedef struct ref_hit {
    double t, value;
    size_t tri;                  /* tie break */
    uint32_t grid;
    int kind;                    /* REF_HIT_* */
} ref_hit;

enum {                           /* also the tie order at equal t */
    REF_HIT_LEAVE = 0,
    REF_HIT_BOX_EXIT = 1,
    REF_HIT_BOX_ENTRY = 2,
    REF_HIT_INTERIOR = 3,
    REF_HIT_ENTER = 4
};

typedef struct ref_ray {
    double o[3], d[3];           /* origin, unit direction (world) */
    double u1[3], u2[3];         /* u1 x u2 = d */
} ref_ray;

REF_FN int ref_fail(char *errbuf, size_t errlen, const char *fmt, ...)
{
    if (errbuf && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(errbuf, errlen, fmt, ap);
        va_end(ap);
    }
    return 1;
}

REF_FN int ref_isfinite(double x) { return x - x == 0.0; }

REF_FN double ref_read(const void *a, dvr_type type, size_t i)
{
    return type == DVR_TYPE_FLOAT32 ? (double)((const float *)a)[i] : ((const double *)a)[i];
}

REF_FN void ref_grid_free(ref_grid_data *g)
{
    free(g->p);
    free(g->s);
    free(g->pfin);
    free(g->cell_ok);
    free(g->scr);
    memset(g, 0, sizeof *g);
}

/* Converts a grid to doubles and marks its drawn cells. */
REF_FN int ref_grid_load(const dvr_grid *in, ref_grid_data *g, char *errbuf, size_t errlen,
                         size_t index)
{
    size_t ni, nj, nk, nv, ncell, v, ci, cj, ck;
    memset(g, 0, sizeof *g);
    if (in->kind != DVR_GRID_CURVILINEAR && in->kind != DVR_GRID_RECTILINEAR)
        return ref_fail(errbuf, errlen, "grid %zu: kind %d is not curvilinear or rectilinear",
                        index, (int)in->kind);
    if (in->type != DVR_TYPE_FLOAT32 && in->type != DVR_TYPE_FLOAT64)
        return ref_fail(errbuf, errlen, "grid %zu: type %d is not float32 or float64", index,
                        (int)in->type);
    if (in->ni < 2 || in->nj < 2 || in->nk < 2)
        return ref_fail(errbuf, errlen, "grid %zu: ni, nj, nk = %d, %d, %d; each must be >= 2",
                        index, in->ni, in->nj, in->nk);
    if (!in->x || !in->y || !in->z || !in->scalar)
        return ref_fail(errbuf, errlen, "grid %zu: x, y, z and scalar must not be NULL", index);
    ni = (size_t)in->ni;
    nj = (size_t)in->nj;
    nk = (size_t)in->nk;
    if (nj > SIZE_MAX / ni || nk > SIZE_MAX / (ni * nj) || ni * nj * nk > SIZE_MAX / 32)
        return ref_fail(errbuf, errlen, "grid %zu: %zu x %zu x %zu vertices is too many", index,
                        ni, nj, nk);
    nv = ni * nj * nk;
    ncell = (ni - 1) * (nj - 1) * (nk - 1);
    g->ni = in->ni;
    g->nj = in->nj;
    g->nk = in->nk;
    g->nv = nv;
    g->p = (double *)malloc(nv * 3 * sizeof *g->p);
    g->s = (double *)malloc(nv * sizeof *g->s);
    g->pfin = (unsigned char *)malloc(nv);
    g->cell_ok = (unsigned char *)malloc(ncell);
    g->scr = (double *)malloc(nv * 3 * sizeof *g->scr);
    if (!g->p || !g->s || !g->pfin || !g->cell_ok || !g->scr) {
        ref_grid_free(g);
        return ref_fail(errbuf, errlen, "grid %zu: out of memory", index);
    }
    for (v = 0; v < nv; v++) {
        size_t i = v % ni, j = (v / ni) % nj, k = v / (ni * nj);
        double *p = g->p + 3 * v;
        if (in->kind == DVR_GRID_CURVILINEAR) {
            p[0] = ref_read(in->x, in->type, v);
            p[1] = ref_read(in->y, in->type, v);
            p[2] = ref_read(in->z, in->type, v);
        } else {
            p[0] = ref_read(in->x, in->type, i);
            p[1] = ref_read(in->y, in->type, j);
            p[2] = ref_read(in->z, in->type, k);
        }
        g->s[v] = ref_read(in->scalar, in->type, v);
        g->pfin[v] = (unsigned char)(ref_isfinite(p[0]) && ref_isfinite(p[1]) && ref_isfinite(p[2]));
    }
    for (ck = 0; ck + 1 < nk; ck++)
        for (cj = 0; cj + 1 < nj; cj++)
            for (ci = 0; ci + 1 < ni; ci++) {
                int ok = 1, c;
                for (c = 0; c < 8 && ok; c++) {
                    size_t w = (ci + (size_t)(c & 1)) +
                               ni * ((cj + (size_t)((c >> 1) & 1)) + nj * (ck + (size_t)(c >> 2)));
                    if (!g->pfin[w] || !ref_isfinite(g->s[w]) || (in->iblank && in->iblank[w] == 0))
                        ok = 0;
                }
                g->cell_ok[ci + (ni - 1) * (cj + (nj - 1) * ck)] = (unsigned char)ok;
            }
    return 0;
}

REF_FN void ref_sub(const double *a, const double *b, double *out)
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

REF_FN void ref_cross(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

REF_FN double ref_dot(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The side (+1, -1, 0 undecided) of the plane of triangle (a, b, c) on which
   the cell lies. The cell is on the `dir` side (-1 or +1) of the face with
   lowest corner (i0, j0, k0) perpendicular to axis `ax`; the reference point
   is the centroid of the vertex layer `m` steps away along the axis, m = 1
   (the cell's opposite face) first, farther layers if that is in the plane. */
REF_FN int ref_cell_side(const ref_grid_data *g, const int base[3], int ax, int au, int av,
                         int dir, const double *a, const double *b, const double *c)
{
    double e1[3], e2[3], n[3];
    int n_ax = ax == 0 ? g->ni : ax == 1 ? g->nj : g->nk;
    int m;
    ref_sub(b, a, e1);
    ref_sub(c, a, e2);
    ref_cross(e1, e2, n);
    for (m = 1;; m++) {
        int layer = base[ax] + dir * m, q, idx[3];
        double cen[3] = { 0, 0, 0 }, r[3], s;
        if (layer < 0 || layer >= n_ax) return 0;
        for (q = 0; q < 4; q++) {
            size_t w;
            idx[ax] = layer;
            idx[au] = base[au] + (q & 1);
            idx[av] = base[av] + (q >> 1);
            w = (size_t)idx[0] + (size_t)g->ni * ((size_t)idx[1] + (size_t)g->nj * (size_t)idx[2]);
            if (!g->pfin[w]) return 0;
            cen[0] += 0.25 * g->p[3 * w];
            cen[1] += 0.25 * g->p[3 * w + 1];
            cen[2] += 0.25 * g->p[3 * w + 2];
        }
        ref_sub(cen, a, r);
        s = ref_dot(n, r);
        if (s > 0) return 1;
        if (s < 0) return -1;
    }
}

/* Writes the present triangles of grid gi to out (NULL: only counts them);
   returns how many. */
REF_FN size_t ref_build_tris(const ref_grid_data *g, uint32_t gi, ref_tri *out)
{
    size_t count = 0;
    int n[3], ax;
    n[0] = g->ni;
    n[1] = g->nj;
    n[2] = g->nk;
    for (ax = 0; ax < 3; ax++) {
        int au = ax == 0 ? 1 : 0, av = ax == 2 ? 1 : 2;
        int b[3];
        for (b[2] = 0; b[2] < n[2]; b[2]++)
            for (b[1] = 0; b[1] < n[1]; b[1]++)
                for (b[0] = 0; b[0] < n[0]; b[0]++) {
                    int okm = 0, okp = 0, h;
                    size_t corner[4];
                    if (b[au] > n[au] - 2 || b[av] > n[av] - 2) continue;
                    /* the cell on the -ax side has lowest corner b - e_ax, the one
                       on the +ax side has lowest corner b */
                    if (b[ax] >= 1) {
                        int cb[3];
                        cb[0] = b[0]; cb[1] = b[1]; cb[2] = b[2];
                        cb[ax] -= 1;
                        okm = g->cell_ok[(size_t)cb[0] + (size_t)(n[0] - 1) *
                                         ((size_t)cb[1] + (size_t)(n[1] - 1) * (size_t)cb[2])];
                    }
                    if (b[ax] <= n[ax] - 2)
                        okp = g->cell_ok[(size_t)b[0] + (size_t)(n[0] - 1) *
                                         ((size_t)b[1] + (size_t)(n[1] - 1) * (size_t)b[2])];
                    if (!okm && !okp) continue;
                    if (!out) {
                        count += 2;
                        continue;
                    }
                    for (h = 0; h < 4; h++) {    /* v00, v10, v11, v01 */
                        int c[3];
                        c[0] = b[0]; c[1] = b[1]; c[2] = b[2];
                        if (h == 1 || h == 2) c[au] += 1;
                        if (h == 2 || h == 3) c[av] += 1;
                        corner[h] = (size_t)c[0] + (size_t)n[0] * ((size_t)c[1] + (size_t)n[1] * (size_t)c[2]);
                    }
                    for (h = 0; h < 2; h++) {
                        ref_tri *t = &out[count++];
                        t->grid = gi;
                        t->v[0] = corner[0];
                        t->v[1] = h == 0 ? corner[1] : corner[2];
                        t->v[2] = h == 0 ? corner[2] : corner[3];
                        t->side = 0;
                        if (okm != okp)
                            t->side = (signed char)ref_cell_side(g, b, ax, au, av, okm ? -1 : 1,
                                                                 g->p + 3 * t->v[0],
                                                                 g->p + 3 * t->v[1],
                                                                 g->p + 3 * t->v[2]);
                    }
                }
    }
    return count;
}

/* Edge function of the ray's point (the origin of the ray frame) against the
   edge p -> q, with p, q in canonical order (the caller negates for the other
   direction). Returns its sign with ties broken by moving the point an
   infinitesimal step along +x, then +y; *e gets the value. */
REF_FN int ref_edge(const double *p, const double *q, double *e)
{
    double v = p[0] * q[1] - p[1] * q[0], ex, ey;
    *e = v;
    if (v > 0) return 1;
    if (v < 0) return -1;
    ex = q[0] - p[0];
    ey = q[1] - p[1];
    /* E(X) = cross(q - p, X - p); moving X by (1, eps) adds -ey + eps*ex */
    if (ey != 0) return ey > 0 ? -1 : 1;
    if (ex != 0) return ex > 0 ? 1 : -1;
    return 0;
}

REF_FN void ref_to_ray(const ref_ray *r, const double *p, double *out)
{
    double q[3];
    ref_sub(p, r->o, q);
    out[0] = ref_dot(q, r->u1);
    out[1] = ref_dot(q, r->u2);
    out[2] = ref_dot(q, r->d);
}

/* Intersects the ray with a triangle. Returns 0 for a miss, else the sign of
   n . d (n = (v1-v0) x (v2-v0)) and sets *t and *value. */
REF_FN int ref_hit_tri(const ref_ray *r, const ref_grid_data *g, const ref_tri *tri, double *t,
                       double *value)
{
    double q[3][3], e[3], sum;
    int s[3], k;
    for (k = 0; k < 3; k++) ref_to_ray(r, g->p + 3 * tri->v[k], q[k]);
    for (k = 0; k < 3; k++) {          /* edge k: vertex k -> vertex k+1 */
        int a = k, b = (k + 1) % 3;
        if (tri->v[a] < tri->v[b]) {
            s[k] = ref_edge(q[a], q[b], &e[k]);
        } else {
            s[k] = -ref_edge(q[b], q[a], &e[k]);
            e[k] = -e[k];
        }
        if (s[k] == 0 || s[k] != s[0]) return 0;
    }
    /* barycentric weight of vertex k is the edge function of the opposite edge */
    sum = e[0] + e[1] + e[2];
    if (sum != 0) {
        double w0 = e[1] / sum, w1 = e[2] / sum, w2 = e[0] / sum;
        *t = w0 * q[0][2] + w1 * q[1][2] + w2 * q[2][2];
        *value = w0 * g->s[tri->v[0]] + w1 * g->s[tri->v[1]] + w2 * g->s[tri->v[2]];
    } else {
        *t = (q[0][2] + q[1][2] + q[2][2]) / 3;
        *value = (g->s[tri->v[0]] + g->s[tri->v[1]] + g->s[tri->v[2]]) / 3;
    }
    return s[0];
}

REF_FN int ref_hit_cmp(const void *pa, const void *pb)
{
    const ref_hit *a = (const ref_hit *)pa, *b = (const ref_hit *)pb;
    if (a->t != b->t) return a->t < b->t ? -1 : 1;
    if (a->kind != b->kind) return a->kind < b->kind ? -1 : 1;
    if (a->grid != b->grid) return a->grid < b->grid ? -1 : 1;
    if (a->tri != b->tri) return a->tri < b->tri ? -1 : 1;
    return 0;
}

/* Piecewise linear, clamped; at a repeated value the later point wins. */
REF_FN void ref_tf_eval(const dvr_tf_point *tf, size_t n, double x, double out[4])
{
    size_t i, lo, hi;
    const dvr_tf_point *a, *b;
    double f;
    if (x < tf[0].value || n == 1) {
        a = &tf[0];
        out[0] = a->r; out[1] = a->g; out[2] = a->b; out[3] = a->tau;
        return;
    }
    if (x >= tf[n - 1].value) {
        a = &tf[n - 1];
        out[0] = a->r; out[1] = a->g; out[2] = a->b; out[3] = a->tau;
        return;
    }
    /* the last i with tf[i].value <= x; then tf[i+1].value > x */
    lo = 0;
    hi = n - 1;                        /* tf[lo].value <= x < tf[hi].value */
    while (hi - lo > 1) {
        i = lo + (hi - lo) / 2;
        if (tf[i].value <= x) lo = i; else hi = i;
    }
    a = &tf[lo];
    b = &tf[lo + 1];
    f = (x - a->value) / (b->value - a->value);
    out[0] = a->r + (b->r - a->r) * f;
    out[1] = a->g + (b->g - a->g) * f;
    out[2] = a->b + (b->b - a->b) * f;
    out[3] = a->tau + (b->tau - a->tau) * f;
}

/* Slab test; returns 1 and the entry/exit distances if the line meets the box. */
REF_FN int ref_box_clip(const ref_ray *r, const double box[6], double *t0, double *t1)
{
    double lo = -HUGE_VAL, hi = HUGE_VAL;
    int a;
    for (a = 0; a < 3; a++) {
        if (r->d[a] == 0) {
            if (r->o[a] < box[a] || r->o[a] > box[a + 3]) return 0;
        } else {
            double ta = (box[a] - r->o[a]) / r->d[a], tb = (box[a + 3] - r->o[a]) / r->d[a];
            if (ta > tb) { double x = ta; ta = tb; tb = x; }
            if (ta > lo) lo = ta;
            if (tb < hi) hi = tb;
        }
    }
    if (lo > hi) return 0;
    *t0 = lo;
    *t1 = hi;
    return 1;
}

typedef struct ref_ctx {
    size_t grid_count;
    ref_grid_data *g;
    ref_tri *tris;
    size_t tri_count;
    size_t *bin_start;           /* W*H+1 */
    uint32_t *bin_tri;           /* or size_t for huge counts */
    size_t *bin_tri_big;
    size_t *global;              /* triangles every pixel tests */
    size_t global_count;
    int *counter;                /* per grid */
    ref_hit *hits;
    size_t hit_cap;
} ref_ctx;

REF_FN void ref_ctx_free(ref_ctx *c)
{
    size_t i;
    if (c->g)
        for (i = 0; i < c->grid_count; i++) ref_grid_free(&c->g[i]);
    free(c->g);
    free(c->tris);
    free(c->bin_start);
    free(c->bin_tri);
    free(c->bin_tri_big);
    free(c->global);
    free(c->counter);
    free(c->hits);
}

/* The pixel range a triangle's padded screen bounding box covers; returns 0
   if none, 2 if the triangle straddles the eye's plane (test it everywhere),
   1 otherwise. */
REF_FN int ref_tri_pixels(const ref_ctx *c, const ref_tri *t, int perspective, double wmin,
                          int width, int height, int *x0, int *x1, int *y0, int *y1)
{
    const double *s[3];
    double xmin, xmax, ymin, ymax, pad, fx0, fx1, fy0, fy1;
    int k, npos = 0, nneg = 0;
    for (k = 0; k < 3; k++) {
        s[k] = c->g[t->grid].scr + 3 * t->v[k];
        if (s[k][2] > wmin) npos++;
        else if (s[k][2] < -wmin) nneg++;
    }
    if (perspective && npos != 3 && nneg != 3) return 2;
    xmin = xmax = s[0][0];
    ymin = ymax = s[0][1];
    for (k = 1; k < 3; k++) {
        if (s[k][0] < xmin) xmin = s[k][0];
        if (s[k][0] > xmax) xmax = s[k][0];
        if (s[k][1] < ymin) ymin = s[k][1];
        if (s[k][1] > ymax) ymax = s[k][1];
    }
    if (!ref_isfinite(xmin) || !ref_isfinite(xmax) || !ref_isfinite(ymin) || !ref_isfinite(ymax))
        return 2;
    pad = 1e-3 + 1e-9 * (fabs(xmin) + fabs(xmax) + fabs(ymin) + fabs(ymax));
    /* pixel px has its centre at px + 0.5 - W/2 */
    fx0 = ceil(xmin - pad + 0.5 * width - 0.5);
    fx1 = floor(xmax + pad + 0.5 * width - 0.5);
    fy0 = ceil(ymin - pad + 0.5 * height - 0.5);
    fy1 = floor(ymax + pad + 0.5 * height - 0.5);
    if (fx0 < 0) fx0 = 0;
    if (fy0 < 0) fy0 = 0;
    if (fx1 > width - 1) fx1 = width - 1;
    if (fy1 > height - 1) fy1 = height - 1;
    if (fx0 > fx1 || fy0 > fy1) return 0;
    *x0 = (int)fx0;
    *x1 = (int)fx1;
    *y0 = (int)fy0;
    *y1 = (int)fy1;
    return 1;
}

REF_FN int ref_push_hit(ref_ctx *c, size_t *n, double t, double value, uint32_t grid, size_t tri,
                        int kind)
{
    if (*n == c->hit_cap) {
        size_t cap = c->hit_cap ? 2 * c->hit_cap : 256;
        ref_hit *h = (ref_hit *)realloc(c->hits, cap * sizeof *h);
        if (!h) return 1;
        c->hits = h;
        c->hit_cap = cap;
    }
    c->hits[*n].t = t;
    c->hits[*n].value = value;
    c->hits[*n].grid = grid;
    c->hits[*n].tri = tri;
    c->hits[*n].kind = kind;
    (*n)++;
    return 0;
}

REF_FN int ref_render(const dvr_grid *grids, size_t grid_count, const dvr_view *view,
                      const dvr_tf_point *tf, size_t tf_count, int width, int height,
                      double *rgba, char *errbuf, size_t errlen)
{
    ref_ctx c;
    double bounds[6], vbb[6], ctr[3], d, R[3][3], s, e_o = 0, e_s = 0, k_o = 0, wmin;
    double xt, yt, zt;
    int perspective, has_box, rc = 1, px, py;
    size_t gi, i, v, npix, pairs;
    int use_big;

    memset(&c, 0, sizeof c);
    if (errbuf && errlen) errbuf[0] = '\0';
    if (!grids || grid_count == 0)
        return ref_fail(errbuf, errlen, "grids: expected at least one grid, got %s",
                        grids ? "grid_count 0" : "NULL");
    if (grid_count > 65535)
        return ref_fail(errbuf, errlen, "grid_count %zu: at most 65535", grid_count);
    if (!view) return ref_fail(errbuf, errlen, "view: NULL");
    if (!tf || tf_count == 0) return ref_fail(errbuf, errlen, "tf: expected at least one point");
    for (i = 0; i < tf_count; i++) {
        const dvr_tf_point *p = &tf[i];
        if (!ref_isfinite(p->value) || !ref_isfinite(p->r) || !ref_isfinite(p->g) ||
            !ref_isfinite(p->b) || !ref_isfinite(p->tau) || p->tau < 0)
            return ref_fail(errbuf, errlen, "tf[%zu]: expected finite values and tau >= 0", i);
        if (i > 0 && p->value < tf[i - 1].value)
            return ref_fail(errbuf, errlen, "tf[%zu]: value %g is below the previous %g", i,
                            p->value, tf[i - 1].value);
    }
    if (width < 1 || height < 1 || width > 32768 || height > 32768)
        return ref_fail(errbuf, errlen, "image %d x %d: each side must be 1 .. 32768", width, height);
    if (!rgba) return ref_fail(errbuf, errlen, "rgba: NULL");
    perspective = view->projection != DVR_PROJECTION_ORTHOGRAPHIC;
    if (view->projection != DVR_PROJECTION_PERSPECTIVE && view->projection != DVR_PROJECTION_ORTHOGRAPHIC)
        return ref_fail(errbuf, errlen, "projection %d: unknown", (int)view->projection);
    for (i = 0; i < 3; i++)
        if (!ref_isfinite(view->rotate[i]) || !ref_isfinite(view->translate[i]))
            return ref_fail(errbuf, errlen, "view: rotate and translate must be finite");
    if (!ref_isfinite(view->scale) || !ref_isfinite(view->eye_distance))
        return ref_fail(errbuf, errlen, "view: scale and eye_distance must be finite");
    if (perspective && view->eye_distance < 0)
        return ref_fail(errbuf, errlen, "eye_distance %g: must be >= 0", view->eye_distance);
    has_box = view->has_restrict_box != 0;
    if (has_box)
        for (i = 0; i < 3; i++)
            if (!ref_isfinite(view->restrict_box[i]) || !ref_isfinite(view->restrict_box[i + 3]) ||
                view->restrict_box[i] > view->restrict_box[i + 3])
                return ref_fail(errbuf, errlen, "restrict_box: expected finite min <= max on axis %zu", i);

    c.grid_count = grid_count;
    c.g = (ref_grid_data *)calloc(grid_count, sizeof *c.g);
    c.counter = (int *)calloc(grid_count, sizeof *c.counter);
    if (!c.g || !c.counter) {
        ref_fail(errbuf, errlen, "out of memory");
        goto done;
    }
    for (gi = 0; gi < grid_count; gi++)
        if (ref_grid_load(&grids[gi], &c.g[gi], errbuf, errlen, gi)) goto done;

    /* scene bounds over finite vertices */
    for (i = 0; i < 3; i++) {
        bounds[i] = HUGE_VAL;
        bounds[i + 3] = -HUGE_VAL;
    }
    for (gi = 0; gi < grid_count; gi++)
        for (v = 0; v < c.g[gi].nv; v++) {
            const double *p = c.g[gi].p + 3 * v;
            if (!c.g[gi].pfin[v]) continue;
            for (i = 0; i < 3; i++) {
                if (p[i] < bounds[i]) bounds[i] = p[i];
                if (p[i] > bounds[i + 3]) bounds[i + 3] = p[i];
            }
        }
    if (bounds[0] > bounds[3]) {
        ref_fail(errbuf, errlen, "scene: no vertex has finite coordinates");
        goto done;
    }
    memcpy(vbb, bounds, sizeof vbb);
    if (has_box) {
        for (i = 0; i < 3; i++) {
            if (view->restrict_box[i] > vbb[i]) vbb[i] = view->restrict_box[i];
            if (view->restrict_box[i + 3] < vbb[i + 3]) vbb[i + 3] = view->restrict_box[i + 3];
        }
        if (vbb[0] > vbb[3] || vbb[1] > vbb[4] || vbb[2] > vbb[5]) {
            ref_fail(errbuf, errlen, "restrict_box does not meet the scene bounds");
            goto done;
        }
    }
    for (i = 0; i < 3; i++) ctr[i] = 0.5 * (vbb[i] + vbb[i + 3]);
    d = sqrt((vbb[3] - vbb[0]) * (vbb[3] - vbb[0]) + (vbb[4] - vbb[1]) * (vbb[4] - vbb[1]) +
             (vbb[5] - vbb[2]) * (vbb[5] - vbb[2]));
    if (!(d > 0) || !ref_isfinite(d)) {
        ref_fail(errbuf, errlen, "Vbb diagonal %g: must be positive and finite", d);
        goto done;
    }

    /* R = Rz * Ry * Rx */
    {
        double ax = view->rotate[0] * (REF_PI / 180), ay = view->rotate[1] * (REF_PI / 180),
               az = view->rotate[2] * (REF_PI / 180);
        double cx = cos(ax), sx = sin(ax), cy = cos(ay), sy = sin(ay), cz = cos(az), sz = sin(az);
        double Rx[3][3] = { { 1, 0, 0 }, { 0, cx, -sx }, { 0, sx, cx } };
        double Ry[3][3] = { { cy, 0, sy }, { 0, 1, 0 }, { -sy, 0, cy } };
        double Rz[3][3] = { { cz, -sz, 0 }, { sz, cz, 0 }, { 0, 0, 1 } };
        double Ryx[3][3];
        int a, b, m;
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) {
                Ryx[a][b] = 0;
                for (m = 0; m < 3; m++) Ryx[a][b] += Ry[a][m] * Rx[m][b];
            }
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) {
                R[a][b] = 0;
                for (m = 0; m < 3; m++) R[a][b] += Rz[a][m] * Ryx[m][b];
            }
    }
    s = view->scale == 0 ? 1 : view->scale;
    xt = view->translate[0];
    yt = view->translate[1];
    zt = view->translate[2];
    if (perspective) {
        e_o = view->eye_distance == 0 ? 2 * d : view->eye_distance;
        if (!(zt + 0.5 * d + 0.05 * e_o <= e_o)) {
            ref_fail(errbuf, errlen,
                     "translate[2] %g: must be <= eye_distance - d/2 - 0.05*eye_distance = %g",
                     zt, e_o - 0.5 * d - 0.05 * e_o);
            goto done;
        }
        e_s = e_o * s * height / d;
    } else {
        k_o = s * height / d;
    }
    wmin = perspective ? 1e-12 * (e_o + d) : 0;

    /* screen coordinates of every vertex (for binning only) */
    for (gi = 0; gi < grid_count; gi++) {
        ref_grid_data *g = &c.g[gi];
        for (v = 0; v < g->nv; v++) {
            const double *p = g->p + 3 * v;
            double q[3], vv[3], *o = g->scr + 3 * v;
            ref_sub(p, ctr, q);
            for (i = 0; i < 3; i++) vv[i] = R[i][0] * q[0] + R[i][1] * q[1] + R[i][2] * q[2];
            if (perspective) {
                double w = e_o - zt - vv[2];
                o[0] = e_s * (vv[0] + xt) / w;
                o[1] = e_s * (vv[1] + yt) / w;
                o[2] = w;
            } else {
                o[0] = k_o * (vv[0] + xt);
                o[1] = k_o * (vv[1] + yt);
                o[2] = 1;
            }
        }
    }

    /* triangles */
    for (gi = 0; gi < grid_count; gi++) c.tri_count += ref_build_tris(&c.g[gi], (uint32_t)gi, NULL);
    c.tris = (ref_tri *)malloc((c.tri_count ? c.tri_count : 1) * sizeof *c.tris);
    if (!c.tris) {
        ref_fail(errbuf, errlen, "out of memory (%zu triangles)", c.tri_count);
        goto done;
    }
    {
        size_t n = 0;
        for (gi = 0; gi < grid_count; gi++) n += ref_build_tris(&c.g[gi], (uint32_t)gi, c.tris + n);
    }

    /* bins: a count pass, then a fill pass */
    npix = (size_t)width * (size_t)height;
    c.bin_start = (size_t *)calloc(npix + 1, sizeof *c.bin_start);
    if (!c.bin_start) {
        ref_fail(errbuf, errlen, "out of memory");
        goto done;
    }
    pairs = 0;
    for (i = 0; i < c.tri_count; i++) {
        int x0, x1, y0, y1, r = ref_tri_pixels(&c, &c.tris[i], perspective, wmin, width, height,
                                               &x0, &x1, &y0, &y1);
        if (r == 2) c.global_count++;
        if (r != 1) continue;
        for (py = y0; py <= y1; py++)
            for (px = x0; px <= x1; px++) c.bin_start[(size_t)py * width + px + 1]++;
        pairs += (size_t)(x1 - x0 + 1) * (size_t)(y1 - y0 + 1);
    }
    for (i = 0; i < npix; i++) c.bin_start[i + 1] += c.bin_start[i];
    use_big = c.tri_count > 0xffffffffu;
    if (use_big) c.bin_tri_big = (size_t *)malloc((pairs ? pairs : 1) * sizeof *c.bin_tri_big);
    else c.bin_tri = (uint32_t *)malloc((pairs ? pairs : 1) * sizeof *c.bin_tri);
    c.global = (size_t *)malloc((c.global_count ? c.global_count : 1) * sizeof *c.global);
    if ((use_big ? (void *)c.bin_tri_big : (void *)c.bin_tri) == NULL || !c.global) {
        ref_fail(errbuf, errlen, "out of memory (%zu bin entries)", pairs);
        goto done;
    }
    {
        size_t *fill = (size_t *)malloc(npix * sizeof *fill), ng = 0;
        if (!fill) {
            ref_fail(errbuf, errlen, "out of memory");
            goto done;
        }
        memcpy(fill, c.bin_start, npix * sizeof *fill);
        for (i = 0; i < c.tri_count; i++) {
            int x0, x1, y0, y1, r = ref_tri_pixels(&c, &c.tris[i], perspective, wmin, width,
                                                   height, &x0, &x1, &y0, &y1);
            if (r == 2) c.global[ng++] = i;
            if (r != 1) continue;
            for (py = y0; py <= y1; py++)
                for (px = x0; px <= x1; px++) {
                    size_t slot = fill[(size_t)py * width + px]++;
                    if (use_big) c.bin_tri_big[slot] = i;
                    else c.bin_tri[slot] = (uint32_t)i;
                }
        }
        free(fill);
    }

    /* the rays */
    for (py = 0; py < height; py++)
        for (px = 0; px < width; px++) {
            size_t pix = (size_t)py * width + px, nh = 0, b, nb;
            double xs = px + 0.5 - 0.5 * width, ys = py + 0.5 - 0.5 * height;
            double ov[3], dv[3], len, C[3] = { 0, 0, 0 }, T = 1, A = 0, bt0 = 0, bt1 = 0;
            double *out = rgba + 4 * pix;
            ref_ray ray;
            int active = 0, inbox, box_hit = 0, a;
            if (perspective) {
                ov[0] = -xt;
                ov[1] = -yt;
                ov[2] = e_o - zt;
                dv[0] = xs / e_s;
                dv[1] = ys / e_s;
                dv[2] = -1;
            } else {
                ov[0] = xs / k_o - xt;
                ov[1] = ys / k_o - yt;
                ov[2] = 0;
                dv[0] = 0;
                dv[1] = 0;
                dv[2] = -1;
            }
            len = sqrt(ref_dot(dv, dv));
            for (a = 0; a < 3; a++) dv[a] /= len;
            /* world = c + R^T v */
            for (a = 0; a < 3; a++) {
                ray.o[a] = ctr[a] + R[0][a] * ov[0] + R[1][a] * ov[1] + R[2][a] * ov[2];
                ray.d[a] = R[0][a] * dv[0] + R[1][a] * dv[1] + R[2][a] * dv[2];
            }
            {   /* ray frame: u1 x u2 = d */
                double helper[3] = { 0, 0, 0 }, l;
                helper[fabs(ray.d[0]) < 0.6 ? 0 : 1] = 1;
                ref_cross(helper, ray.d, ray.u1);
                l = sqrt(ref_dot(ray.u1, ray.u1));
                for (a = 0; a < 3; a++) ray.u1[a] /= l;
                ref_cross(ray.d, ray.u1, ray.u2);
            }
            nb = c.bin_start[pix + 1] - c.bin_start[pix];
            for (b = 0; b < nb + c.global_count; b++) {
                size_t ti = b < nb ? (use_big ? c.bin_tri_big[c.bin_start[pix] + b]
                                              : c.bin_tri[c.bin_start[pix] + b])
                                   : c.global[b - nb];
                const ref_tri *tri = &c.tris[ti];
                double t, val;
                int sg = ref_hit_tri(&ray, &c.g[tri->grid], tri, &t, &val), kind;
                if (!sg) continue;
                kind = tri->side == 0 ? REF_HIT_INTERIOR
                                      : (sg == tri->side ? REF_HIT_ENTER : REF_HIT_LEAVE);
                if (ref_push_hit(&c, &nh, t, val, tri->grid, ti, kind)) goto oom;
            }
            if (has_box) {
                /* a ray that only touches the box has nothing to accumulate */
                box_hit = ref_box_clip(&ray, view->restrict_box, &bt0, &bt1) && bt1 > bt0;
                if (box_hit) {
                    if (ref_push_hit(&c, &nh, bt0, 0, UINT32_MAX, 0, REF_HIT_BOX_ENTRY)) goto oom;
                    if (ref_push_hit(&c, &nh, bt1, 0, UINT32_MAX, 1, REF_HIT_BOX_EXIT)) goto oom;
                }
            }
            if (nh) qsort(c.hits, nh, sizeof *c.hits, ref_hit_cmp);
            /* box hit values: interpolated between the nearest grid hits */
            for (b = 0; b < nh; b++) {
                ref_hit *h = &c.hits[b];
                const ref_hit *lo = NULL, *hi = NULL;
                size_t m;
                if (h->kind != REF_HIT_BOX_ENTRY && h->kind != REF_HIT_BOX_EXIT) continue;
                for (m = b; m-- > 0;)
                    if (c.hits[m].grid != UINT32_MAX) { lo = &c.hits[m]; break; }
                for (m = b + 1; m < nh; m++)
                    if (c.hits[m].grid != UINT32_MAX) { hi = &c.hits[m]; break; }
                if (lo && hi) {
                    h->value = hi->t > lo->t
                        ? lo->value + (hi->value - lo->value) * ((h->t - lo->t) / (hi->t - lo->t))
                        : lo->value;
                } else if (lo) {
                    h->value = lo->value;
                } else if (hi) {
                    h->value = hi->value;
                }
            }
            inbox = !has_box;
            for (b = 0; b < nh; b++) {
                const ref_hit *h = &c.hits[b];
                if (h->kind == REF_HIT_BOX_ENTRY) inbox = 1;
                else if (h->kind == REF_HIT_BOX_EXIT) inbox = 0;
                else if (h->kind == REF_HIT_ENTER || h->kind == REF_HIT_LEAVE) {
                    int before = c.counter[h->grid];
                    int after = before + (h->kind == REF_HIT_ENTER ? 1 : -1);
                    c.counter[h->grid] = after;
                    if (before <= 0 && after > 0) active++;
                    if (before > 0 && after <= 0) active--;
                }
                if (b + 1 < nh && inbox && active > 0) {
                    const ref_hit *n2 = &c.hits[b + 1];
                    double L = n2->t - h->t, col[4], alpha;
                    if (L > 0) {
                        ref_tf_eval(tf, tf_count, 0.5 * (h->value + n2->value), col);
                        alpha = -expm1(-col[3] * L);
                        C[0] += T * col[0] * alpha;
                        C[1] += T * col[1] * alpha;
                        C[2] += T * col[2] * alpha;
                        A += T * alpha;
                        T *= 1 - alpha;
                    }
                }
            }
            for (b = 0; b < nh; b++)
                if (c.hits[b].grid != UINT32_MAX) c.counter[c.hits[b].grid] = 0;
            out[0] = C[0];
            out[1] = C[1];
            out[2] = C[2];
            out[3] = A;
        }
    rc = 0;
    goto done;
oom:
    ref_fail(errbuf, errlen, "out of memory (hits)");
done:
    ref_ctx_free(&c);
    return rc;
}

#endif /* RAYCAST_REF_H */
