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

   ref_render_rule(grids, n, &view, tf, tf_count, w, h, rule, rgba, msg, len)
   is the same with a choice of segment rule: REF_RULE_AVERAGE (0, what
   ref_render does) or REF_RULE_CONVERGED (1: each segment's
   emission-absorption integral for the scalar linear along it and the
   piecewise-linear TF, by adaptive quadrature in long double to ~1e-13,
   see ref_segment_converged). Rule 1 is the accuracy yardstick for
   dvr's exact and table rules (tools/dvr_accuracy.c).

   ref_render_stats(grids, n, &view, tf, tf_count, w, h, rule, rgba, &stats,
   fragile, msg, len) is ref_render_rule that also reports what it saw;
   stats and fragile may each be NULL (both NULL: ref_render_rule exactly).
   stats (ref_stats, all outputs, zeroed first) counts the segments it
   composited (length > 0, inside some grid and the restrict box), those
   composited while the ray was inside two or more grids at once (their
   counters > 0: an overlap of overset grids; grids that only abut give
   none) and the pixels with at least one of those. fragile, if not NULL,
   is w*h bytes (rows bottom to top) that get each pixel's flags, the
   pixels where a second renderer may legitimately differ (and their
   counts go to stats):
       REF_FRAGILE_EDGE  the ray passes within REF_FRAGILE_EDGE_PIXELS
                         (1e-3) pixels of a coverage edge: an edge of the
                         boundary faces that the ray would cross one way on
                         one face and the other way on the other (a
                         silhouette), an edge with no partner among the
                         decided boundary faces (an open edge), an edge of a
                         triangle seen edge-on, or any edge of a surface
                         triangle. The distance is measured in the ray's
                         frame, perpendicular to it, to the nearest point of
                         the edge, and converted to pixels with the pixel's
                         footprint there: t / e_s at distance t from the eye
                         (perspective), 1 / k_o (orthographic). Where
                         boundary faces that face the same way meet, no flag:
                         on either side the ray enters (or leaves) once, at a
                         continuous t and value.
       REF_FRAGILE_TIE   two hits with values of their own (volume faces),
                         of different triangles, within REF_FRAGILE_TIE_RELATIVE
                         (1e-6) times the Vbb diagonal of each other in t,
                         whose values differ by more than REF_FRAGILE_TIE_VALUE
                         (1e-6) relatively: coincident faces whose order is a
                         tie that float depths may break either way, which
                         changes the end values of the segments around them.
   The thresholds sit two orders of magnitude above what dvr's float screen
   coordinates (~1e-5 pixel, ~1e-7 of d in depth) can move an edge or a
   depth; each can be overridden by defining it before the include. With
   flags the triangles are binned with a pad of 4 * REF_FRAGILE_EDGE_PIXELS
   more (the screen distance of a near edge can exceed its footprint
   distance off the axis), which changes which triangles are tested, not
   the hits, so the image is the same.

   WHAT IT COMPUTES (the contract both renderers follow)
       cells        structured grids (curvilinear, rectilinear), float32 or
                    float64, optional IBLANK. A cell is a hole if any of its
                    8 vertices has iblank 0 or a non-finite coordinate or
                    scalar.
                    UNSTRUCTURED: tetrahedra (VTK 10), hexahedra (12),
                    wedges (13), pyramids (14) in VTK's vertex order,
                    cell_types NULL = all tetrahedra, int32 or int64
                    indices. POLYHEDRAL: OpenFOAM's faces with owner and
                    (for the first internal_face_count) neighbour. A cell
                    is not drawn if one of its points has a non-finite
                    coordinate or point scalar, or (scalar_on_cells) its
                    own value is not finite.
       cell data    scalar_on_cells: UNSTRUCTURED, each point gets the mean
                    of the finite values of the cells that use it (a cell
                    counts once however often it lists the point);
                    POLYHEDRAL, the mean over the faces around the point of
                    the owner's and the neighbour's finite values, once per
                    face side. A point with no finite value is NaN.
       faces        a face perpendicular to axis a with lowest corner b spans
                    the other two axes u < v; corners v00 = b, v10 = b+e_u,
                    v11 = b+e_u+e_v, v01 = b+e_v; triangles (v00,v10,v11) and
                    (v00,v11,v01). Present if a non-hole cell lies on either
                    side, a boundary face if on exactly one side.
                    UNSTRUCTURED: each drawn cell's faces (tetra (0,1,3)
                    (1,2,3) (2,0,3) (0,2,1); hex (0,3,2,1) (4,5,6,7)
                    (0,1,5,4) (1,2,6,5) (2,3,7,6) (3,0,4,7); wedge (0,1,2)
                    (3,5,4) (0,3,4,1) (1,4,5,2) (2,5,3,0); pyramid (0,3,2,1)
                    (0,1,4) (1,2,4) (2,3,4) (3,0,4)), a point repeated next
                    to itself counted once (faces left with < 3 distinct
                    points, or a point repeated apart, are dropped). Faces
                    with the same point set: exactly two, of two cells = one
                    interior face; any other count = each a boundary face of
                    its cell. A quadrilateral m, a, b, c (m its smallest
                    point index, cyclic order) is (m,a,b) and (m,b,c).
                    POLYHEDRAL: a face is interior if both its cells are
                    drawn, a boundary face of the one drawn cell otherwise;
                    fan triangles (p0, pk, pk+1) from its first point.
       surfaces     SURFACE: triangles with one colour (r, g, b, alpha);
                    a triangle with a non-finite point is dropped. A hit on
                    one changes no counter and has no value of its own
                    (like a restrict-box hit, see ray); when the ray
                    crosses it (at a t inside the closed restrict box, if
                    any), right after the segment that ends there:
                    shade = 0.2 + 0.8 |cos| (the angle between the
                    triangle's world normal and the ray), C += T alpha
                    shade rgb, T *= 1 - alpha. In front of the volume,
                    behind it or with no volume at all.
       view         paper §6: Vbb = bounds of the finite vertices (of every
                    grid, surfaces too, used by a cell or not) clipped to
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
                    sorted by t. A counter per volume grid: +1 on entering,
                    -1 on leaving. The restrict box's entry and exit are
                    hits too; they and surface hits take the value
                    interpolated linearly in t between the nearest volume
                    hits before and after (or the one there is). The
                    segment between consecutive hits a, b counts when it is
                    inside the restrict box (if any) and some grid counter
                    is > 0 after a: value (v_a + v_b)/2, length t_b - t_a,
                    TF looked up at the value, alpha = -expm1(-tau L), colour
                    rgb*alpha, composited front to back with no early stop.
                    (Rule 1, converged: the segment's colour and alpha are
                    the integral itself, the scalar linear from v_a to v_b
                    along the segment; see ref_segment_converged.)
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
         whose side cannot be decided counts as interior. Unstructured: p is
         the centroid of the cell's points not on the face (if that is in
         the plane, of all its points). Polyhedral: p is the cell's centroid
         taken as the mean of its faces' centroids (right for convex cells;
         a strongly non-convex cell can be judged wrong).
       - The whole line of the ray is intersected (also behind the eye in
         perspective), so grid counters are right even when the eye is inside
         a grid. Nothing drawable is behind the eye: the Vbb is in front of
         it by the z_t limit.
       - Ties in t: leaving hits first, then the restrict box's exit, its
         entry, interior hits, surface hits, entering hits; then by grid and
         triangle. (Ties are exact equality: coincident but different faces,
         as at a mesh seam whose two sides split a quadrilateral along
         different diagonals, can give t 1 ulp apart in either order.)
       - Alpha is accumulated as A += T*alpha (equal to 1 - T, but exact for
         small alpha).
       - Acceleration: triangles binned per pixel by the padded bounding box
         of their projected vertices (conservative; a triangle that straddles
         the eye's plane is tested by every pixel).

   Errors: returns nonzero and writes a message for bad arguments (also an
   unknown cell type, an index out of range, a polyhedral face of < 3
   points or with owner = neighbour, a surface colour outside [0, 1]), an
   empty scene or Vbb, a z_t beyond its limit, or an allocation failure.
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
    dvr_grid_kind kind;
    int ni, nj, nk;              /* structured */
    size_t nv;                   /* vertices (structured) or points */
    double *p;                   /* 3*nv world coordinates */
    double *s;                   /* nv scalars (NULL for a surface) */
    unsigned char *pfin;         /* nv: 1 if all three coordinates are finite */
    unsigned char *cell_ok;      /* structured: (ni-1)(nj-1)(nk-1); unstructured,
                                    polyhedral: cell_count; 1 = drawn */
    double *scr;                 /* 3*nv: screen x, y and w (w: depth from
                                    the eye's plane, perspective only) */
    int surface;                 /* 1: a SURFACE grid (no counter, no scalar) */
    double color[4];             /* surface: r, g, b, alpha */
    size_t cell_count;           /* unstructured, polyhedral */
    size_t *cell_start;          /* unstructured: cell_count+1 offsets into cell_pts */
    size_t *cell_pts;            /* unstructured: point indices, cell after cell */
    unsigned char *cell_type;    /* unstructured: DVR_CELL_* per cell */
} ref_grid_data;

typedef struct ref_tri {
    size_t v[3];                 /* vertex indices in the grid */
    uint32_t grid;
    signed char side;            /* boundary: +1 / -1 the cell's side of
                                    n = (v1-v0) x (v2-v0); 0 interior (and
                                    every surface triangle) */
} ref_tri;

typedef struct ref_hit {
    double t, value;
    size_t tri;                  /* tie break; the triangle for a surface hit */
    size_t prev;                 /* hits without a value: the last one before
                                    with a value (SIZE_MAX: none) */
    uint32_t grid;
    int kind;                    /* REF_HIT_* */
} ref_hit;

enum {                           /* also the tie order at equal t */
    REF_HIT_LEAVE = 0,
    REF_HIT_BOX_EXIT = 1,
    REF_HIT_BOX_ENTRY = 2,
    REF_HIT_INTERIOR = 3,
    REF_HIT_SURFACE = 4,
    REF_HIT_ENTER = 5
};

enum {                           /* ref_render_rule's segment rules */
    REF_RULE_AVERAGE = 0,        /* the TF at the mean of the end values (the paper) */
    REF_RULE_CONVERGED = 1       /* the segment's integral by adaptive quadrature */
};

/* Hits with a scalar of their own (the others are interpolated). */
#define REF_HIT_HAS_VALUE(k) ((k) == REF_HIT_LEAVE || (k) == REF_HIT_INTERIOR || (k) == REF_HIT_ENTER)

typedef struct ref_ray {
    double o[3], d[3];           /* origin, unit direction (world) */
    double u1[3], u2[3];         /* u1 x u2 = d */
} ref_ray;

/* ref_render_stats: what the reference saw in one render (all outputs). */
typedef struct ref_stats {
    long segments;               /* segments composited (length > 0, inside a grid
                                    and the restrict box), all pixels */
    long overlap_segments;       /* ... of them inside two or more grids at once */
    long overlap_pixels;         /* pixels with at least one overlap segment */
    long fragile_edge;           /* pixels flagged REF_FRAGILE_EDGE */
    long fragile_tie;            /* pixels flagged REF_FRAGILE_TIE */
    long fragile;                /* pixels with any flag (0 when no flags were asked) */
} ref_stats;

/* Per-pixel fragility flags (bits), see ref_render_stats. */
enum {
    REF_FRAGILE_EDGE = 1,        /* the ray passes near a coverage edge */
    REF_FRAGILE_TIE = 2          /* two hits with different values at (almost) one t */
};

/* The distances that make a pixel fragile (see ref_render_stats). The
   defaults are two orders of magnitude above what float screen coordinates
   (dvr's per-vertex array: ~1e-5 pixel) can move an edge or a depth. */
#ifndef REF_FRAGILE_EDGE_PIXELS
#define REF_FRAGILE_EDGE_PIXELS 1e-3     /* pixels, from the ray to the edge */
#endif
#ifndef REF_FRAGILE_TIE_RELATIVE
#define REF_FRAGILE_TIE_RELATIVE 1e-6    /* times the Vbb diagonal, in t */
#endif
#ifndef REF_FRAGILE_TIE_VALUE
#define REF_FRAGILE_TIE_VALUE 1e-6       /* relative difference of the two values */
#endif

/* One edge of a boundary or surface triangle that passes near a ray. */
typedef struct ref_edge_rec {
    size_t a, b;                 /* its vertex indices, a < b */
    uint32_t grid;
    int kind;                    /* REF_HIT_ENTER / REF_HIT_LEAVE as the ray would
                                    cross the triangle; -1: a surface or a
                                    triangle seen edge-on */
} ref_edge_rec;

typedef struct ref_ctx {
    size_t grid_count;
    ref_grid_data *g;
    ref_tri *tris;
    size_t tri_count, tri_cap;
    size_t *bin_start;           /* W*H+1 */
    uint32_t *bin_tri;           /* or size_t for huge counts */
    size_t *bin_tri_big;
    size_t *global;              /* triangles every pixel tests */
    size_t global_count;
    int *counter;                /* per grid */
    ref_hit *hits;
    size_t hit_cap;
    ref_edge_rec *erec;          /* ref_render_stats with flags: per ray */
    size_t erec_cap;
} ref_ctx;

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
    free(g->cell_start);
    free(g->cell_pts);
    free(g->cell_type);
    memset(g, 0, sizeof *g);
}

/* Structured grids: converts to doubles and marks the drawn cells. */
REF_FN int ref_grid_load_structured(const dvr_grid *in, ref_grid_data *g, char *errbuf,
                                    size_t errlen, size_t index)
{
    size_t ni, nj, nk, nv, ncell, v, ci, cj, ck;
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
    g->kind = in->kind;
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

/* ---- unstructured, polyhedral and surface grids ------------------------ */

REF_FN int ref_push_tri(ref_ctx *c, uint32_t gi, size_t a, size_t b, size_t d, int side)
{
    ref_tri *t;
    if (c->tri_count == c->tri_cap) {
        size_t cap = c->tri_cap ? 2 * c->tri_cap : 1024;
        ref_tri *n = (ref_tri *)realloc(c->tris, cap * sizeof *n);
        if (!n) return 1;
        c->tris = n;
        c->tri_cap = cap;
    }
    t = &c->tris[c->tri_count++];
    t->v[0] = a;
    t->v[1] = b;
    t->v[2] = d;
    t->grid = gi;
    t->side = (signed char)side;
    return 0;
}

REF_FN int64_t ref_index_raw(const void *a, dvr_index_type type, size_t i)
{
    return type == DVR_INDEX_INT32 ? (int64_t)((const int32_t *)a)[i] : ((const int64_t *)a)[i];
}

/* Reads entry i of an index array into *out; nonzero (and a message) if it
   is not in [0, limit). */
REF_FN int ref_index(const void *a, dvr_index_type type, size_t i, size_t limit, size_t *out,
                     const char *what, size_t index, char *errbuf, size_t errlen)
{
    int64_t v = ref_index_raw(a, type, i);
    if (v < 0 || (uint64_t)v >= (uint64_t)limit)
        return ref_fail(errbuf, errlen, "grid %zu: %s[%zu] = %lld: expected 0 .. %zu", index, what,
                        i, (long long)v, limit ? limit - 1 : 0);
    *out = (size_t)v;
    return 0;
}

/* Points of an UNSTRUCTURED, POLYHEDRAL or SURFACE grid to doubles; with
   want_s also the point scalars. */
REF_FN int ref_load_points(const dvr_grid *in, ref_grid_data *g, int want_s, char *errbuf,
                           size_t errlen, size_t index)
{
    size_t n = in->point_count, v;
    if (in->index_type != DVR_INDEX_INT32 && in->index_type != DVR_INDEX_INT64)
        return ref_fail(errbuf, errlen, "grid %zu: index_type %d is not int32 or int64", index,
                        (int)in->index_type);
    if (n == 0) return ref_fail(errbuf, errlen, "grid %zu: point_count 0", index);
    if (n > SIZE_MAX / 64) return ref_fail(errbuf, errlen, "grid %zu: %zu points is too many", index, n);
    if (!in->x || !in->y || !in->z)
        return ref_fail(errbuf, errlen, "grid %zu: x, y and z must not be NULL", index);
    g->kind = in->kind;
    g->nv = n;
    g->p = (double *)malloc(n * 3 * sizeof *g->p);
    g->pfin = (unsigned char *)malloc(n);
    g->scr = (double *)malloc(n * 3 * sizeof *g->scr);
    g->s = (double *)malloc(n * sizeof *g->s);
    if (!g->p || !g->pfin || !g->scr || !g->s)
        return ref_fail(errbuf, errlen, "grid %zu: out of memory", index);
    for (v = 0; v < n; v++) {
        double *p = g->p + 3 * v;
        p[0] = ref_read(in->x, in->type, v);
        p[1] = ref_read(in->y, in->type, v);
        p[2] = ref_read(in->z, in->type, v);
        g->pfin[v] = (unsigned char)(ref_isfinite(p[0]) && ref_isfinite(p[1]) && ref_isfinite(p[2]));
        g->s[v] = want_s ? ref_read(in->scalar, in->type, v) : 0;
    }
    return 0;
}

/* The side (+1, -1, 0 undecided) of the plane of triangle (a, b, c) on which
   the point r lies. */
REF_FN int ref_plane_side(const double *a, const double *b, const double *c, const double *r)
{
    double e1[3], e2[3], n[3], q[3], s;
    ref_sub(b, a, e1);
    ref_sub(c, a, e2);
    ref_cross(e1, e2, n);
    ref_sub(r, a, q);
    s = ref_dot(n, q);
    return s > 0 ? 1 : s < 0 ? -1 : 0;
}

/* VTK cell types: points per cell and the faces (4 entries each, -1 pads a
   triangle). */
REF_FN int ref_cell_npts(int type)
{
    return type == DVR_CELL_TETRA ? 4 : type == DVR_CELL_HEXAHEDRON ? 8
         : type == DVR_CELL_WEDGE ? 6 : type == DVR_CELL_PYRAMID ? 5 : 0;
}

REF_FN const signed char *ref_cell_faces(int type, int *nfaces)
{
    static const signed char tet[16] = { 0, 1, 3, -1, 1, 2, 3, -1, 2, 0, 3, -1, 0, 2, 1, -1 };
    static const signed char hex[24] = { 0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4,
                                         1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7 };
    static const signed char wedge[20] = { 0, 1, 2, -1, 3, 5, 4, -1, 0, 3, 4, 1,
                                           1, 4, 5, 2, 2, 5, 3, 0 };
    static const signed char pyr[20] = { 0, 3, 2, 1, 0, 1, 4, -1, 1, 2, 4, -1,
                                         2, 3, 4, -1, 3, 0, 4, -1 };
    switch (type) {
    case DVR_CELL_TETRA: *nfaces = 4; return tet;
    case DVR_CELL_HEXAHEDRON: *nfaces = 6; return hex;
    case DVR_CELL_WEDGE: *nfaces = 5; return wedge;
    case DVR_CELL_PYRAMID: *nfaces = 5; return pyr;
    default: *nfaces = 0; return NULL;
    }
}

/* Face f of an unstructured cell as distinct points in cyclic order (a point
   repeated next to itself, as in a collapsed cell, counts once). Returns 3
   or 4, or 0 for a face without area (fewer than 3 distinct points, or a
   point repeated apart). */
REF_FN int ref_ucell_face(const ref_grid_data *g, size_t cell, int f, size_t out[4])
{
    int nf, k, m = 0, a, b;
    const signed char *tab = ref_cell_faces(g->cell_type[cell], &nf) + 4 * f;
    const size_t *cp = g->cell_pts + g->cell_start[cell];
    for (k = 0; k < 4 && tab[k] >= 0; k++) {
        size_t w = cp[tab[k]];
        if (m == 0 || out[m - 1] != w) out[m++] = w;
    }
    while (m > 1 && out[m - 1] == out[0]) m--;
    for (a = 0; a < m; a++)
        for (b = a + 1; b < m; b++)
            if (out[a] == out[b]) return 0;
    return m >= 3 ? m : 0;
}

/* The side of the triangle tri's plane on which unstructured cell `cell`
   lies: judged from the centroid of the cell's points that are not on the
   face fp (n points), then from the centroid of all its points. */
REF_FN int ref_ucell_side(const ref_grid_data *g, size_t cell, const size_t *fp, int n,
                          const size_t tri[3])
{
    size_t k, k0 = g->cell_start[cell], k1 = g->cell_start[cell + 1], noff = 0, nall = 0;
    double off[3] = { 0, 0, 0 }, all[3] = { 0, 0, 0 };
    const double *a = g->p + 3 * tri[0], *b = g->p + 3 * tri[1], *c = g->p + 3 * tri[2];
    int side = 0, q, on;
    for (k = k0; k < k1; k++) {
        size_t w = g->cell_pts[k];
        const double *p = g->p + 3 * w;
        for (on = 0, q = 0; q < n; q++)
            if (fp[q] == w) on = 1;
        for (q = 0; q < 3; q++) {
            all[q] += p[q];
            if (!on) off[q] += p[q];
        }
        nall++;
        if (!on) noff++;
    }
    if (noff) {
        for (q = 0; q < 3; q++) off[q] /= (double)noff;
        side = ref_plane_side(a, b, c, off);
    }
    if (!side && nall) {
        for (q = 0; q < 3; q++) all[q] /= (double)nall;
        side = ref_plane_side(a, b, c, all);
    }
    return side;
}

typedef struct ref_face_rec {
    size_t key[4];               /* the sorted distinct points, SIZE_MAX pads */
    size_t cell;
    int face;
} ref_face_rec;

REF_FN int ref_face_rec_cmp(const void *pa, const void *pb)
{
    const ref_face_rec *a = (const ref_face_rec *)pa, *b = (const ref_face_rec *)pb;
    int k;
    for (k = 0; k < 4; k++)
        if (a->key[k] != b->key[k]) return a->key[k] < b->key[k] ? -1 : 1;
    if (a->cell != b->cell) return a->cell < b->cell ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

/* The triangles of an unstructured face (n = 3 or 4 points in cyclic
   order; a quadrilateral m, a, b, c from its smallest point m gives (m, a,
   b) and (m, b, c)); boundary of `cell` if cell != SIZE_MAX, else interior. */
REF_FN int ref_emit_uface(ref_ctx *c, uint32_t gi, const size_t *fp, int n, size_t cell)
{
    const ref_grid_data *g = &c->g[gi];
    size_t tri[2][3];
    int nt, h;
    if (n == 3) {
        nt = 1;
        tri[0][0] = fp[0]; tri[0][1] = fp[1]; tri[0][2] = fp[2];
    } else {
        int r = 0, k;
        for (k = 1; k < 4; k++)
            if (fp[k] < fp[r]) r = k;
        nt = 2;
        tri[0][0] = fp[r]; tri[0][1] = fp[(r + 1) % 4]; tri[0][2] = fp[(r + 2) % 4];
        tri[1][0] = fp[r]; tri[1][1] = fp[(r + 2) % 4]; tri[1][2] = fp[(r + 3) % 4];
    }
    for (h = 0; h < nt; h++) {
        int side = cell == SIZE_MAX ? 0 : ref_ucell_side(g, cell, fp, n, tri[h]);
        if (ref_push_tri(c, gi, tri[h][0], tri[h][1], tri[h][2], side)) return 1;
    }
    return 0;
}

REF_FN int ref_load_unstructured(ref_ctx *c, const dvr_grid *in, uint32_t gi, char *errbuf,
                                 size_t errlen)
{
    ref_grid_data *g = &c->g[gi];
    size_t nc = in->cell_count, i, j, k, total = 0, nrec = 0, *cnt = NULL;
    ref_face_rec *rec = NULL;
    int soc = in->scalar_on_cells != 0, rc = 1;
    if (!in->scalar) return ref_fail(errbuf, errlen, "grid %zu: scalar must not be NULL", (size_t)gi);
    if (nc && !in->cells) return ref_fail(errbuf, errlen, "grid %zu: cells must not be NULL", (size_t)gi);
    if (nc > SIZE_MAX / 64) return ref_fail(errbuf, errlen, "grid %zu: %zu cells is too many", (size_t)gi, nc);
    if (ref_load_points(in, g, !soc, errbuf, errlen, gi)) return 1;
    g->cell_count = nc;
    g->cell_start = (size_t *)malloc((nc + 1) * sizeof *g->cell_start);
    g->cell_type = (unsigned char *)malloc(nc ? nc : 1);
    g->cell_ok = (unsigned char *)malloc(nc ? nc : 1);
    if (!g->cell_start || !g->cell_type || !g->cell_ok)
        return ref_fail(errbuf, errlen, "grid %zu: out of memory", (size_t)gi);
    for (i = 0; i < nc; i++) {
        int type = in->cell_types ? in->cell_types[i] : DVR_CELL_TETRA, np = ref_cell_npts(type);
        if (!np)
            return ref_fail(errbuf, errlen, "grid %zu: cell_types[%zu] = %d: expected 10, 12, 13 or 14",
                            (size_t)gi, i, type);
        g->cell_type[i] = (unsigned char)type;
        g->cell_start[i] = total;
        total += (size_t)np;
    }
    g->cell_start[nc] = total;
    g->cell_pts = (size_t *)malloc((total ? total : 1) * sizeof *g->cell_pts);
    if (!g->cell_pts) return ref_fail(errbuf, errlen, "grid %zu: out of memory", (size_t)gi);
    for (k = 0; k < total; k++)
        if (ref_index(in->cells, in->index_type, k, g->nv, &g->cell_pts[k], "cells", gi, errbuf, errlen))
            return 1;
    if (soc) {   /* each point: the mean of the (finite) cells that use it */
        cnt = (size_t *)calloc(g->nv, sizeof *cnt);
        if (!cnt) return ref_fail(errbuf, errlen, "grid %zu: out of memory", (size_t)gi);
        for (k = 0; k < g->nv; k++) g->s[k] = 0;
        for (i = 0; i < nc; i++) {
            double val = ref_read(in->scalar, in->type, i);
            if (!ref_isfinite(val)) continue;
            for (k = g->cell_start[i]; k < g->cell_start[i + 1]; k++) {
                size_t w = g->cell_pts[k], q, dup = 0;
                for (q = g->cell_start[i]; q < k; q++)
                    if (g->cell_pts[q] == w) dup = 1;
                if (dup) continue;
                g->s[w] += val;
                cnt[w]++;
            }
        }
        for (k = 0; k < g->nv; k++) g->s[k] = cnt[k] ? g->s[k] / (double)cnt[k] : NAN;
        free(cnt);
    }
    for (i = 0; i < nc; i++) {
        int ok = !soc || ref_isfinite(ref_read(in->scalar, in->type, i)), nf;
        for (k = g->cell_start[i]; k < g->cell_start[i + 1] && ok; k++)
            if (!g->pfin[g->cell_pts[k]] || !ref_isfinite(g->s[g->cell_pts[k]])) ok = 0;
        g->cell_ok[i] = (unsigned char)ok;
        if (ok) {
            ref_cell_faces(g->cell_type[i], &nf);
            nrec += (size_t)nf;
        }
    }
    rec = (ref_face_rec *)malloc((nrec ? nrec : 1) * sizeof *rec);
    if (!rec) return ref_fail(errbuf, errlen, "grid %zu: out of memory (%zu faces)", (size_t)gi, nrec);
    nrec = 0;
    for (i = 0; i < nc; i++) {
        int nf, f;
        if (!g->cell_ok[i]) continue;
        ref_cell_faces(g->cell_type[i], &nf);
        for (f = 0; f < nf; f++) {
            size_t fp[4];
            int n = ref_ucell_face(g, i, f, fp), a, b;
            ref_face_rec *r = &rec[nrec];
            if (!n) continue;
            for (a = 0; a < 4; a++) r->key[a] = a < n ? fp[a] : SIZE_MAX;
            for (a = 1; a < n; a++)   /* insertion sort */
                for (b = a; b > 0 && r->key[b - 1] > r->key[b]; b--) {
                    size_t x = r->key[b];
                    r->key[b] = r->key[b - 1];
                    r->key[b - 1] = x;
                }
            r->cell = i;
            r->face = f;
            nrec++;
        }
    }
    if (nrec) qsort(rec, nrec, sizeof *rec, ref_face_rec_cmp);
    for (i = 0; i < nrec; i = j) {
        size_t fp[4];
        int n;
        for (j = i + 1; j < nrec && memcmp(rec[j].key, rec[i].key, sizeof rec[i].key) == 0; j++) {}
        if (j - i == 2 && rec[i].cell != rec[i + 1].cell) {   /* one interior face */
            n = ref_ucell_face(g, rec[i].cell, rec[i].face, fp);
            if (ref_emit_uface(c, gi, fp, n, SIZE_MAX)) goto oom;
        } else {                                              /* boundary faces */
            for (k = i; k < j; k++) {
                n = ref_ucell_face(g, rec[k].cell, rec[k].face, fp);
                if (ref_emit_uface(c, gi, fp, n, rec[k].cell)) goto oom;
            }
        }
    }
    rc = 0;
    goto done;
oom:
    ref_fail(errbuf, errlen, "grid %zu: out of memory (triangles)", (size_t)gi);
done:
    free(rec);
    return rc;
}

REF_FN int ref_load_polyhedral(ref_ctx *c, const dvr_grid *in, uint32_t gi, char *errbuf,
                               size_t errlen)
{
    ref_grid_data *g = &c->g[gi];
    size_t nf = in->face_count, nc = in->cell_count, nif = in->internal_face_count, f, k, q;
    size_t *off = NULL, *fpts = NULL, *own = NULL, *nei = NULL, *cnt = NULL, *ncen = NULL, npts;
    double *cen = NULL;
    int soc = in->scalar_on_cells != 0, rc = 1;
    if (!in->scalar) return ref_fail(errbuf, errlen, "grid %zu: scalar must not be NULL", (size_t)gi);
    if (nf && (!in->face_offsets || !in->face_points || !in->owner))
        return ref_fail(errbuf, errlen, "grid %zu: face_offsets, face_points and owner must not be NULL",
                        (size_t)gi);
    if (nif > nf)
        return ref_fail(errbuf, errlen, "grid %zu: internal_face_count %zu > face_count %zu",
                        (size_t)gi, nif, nf);
    if (nif && !in->neighbour)
        return ref_fail(errbuf, errlen, "grid %zu: neighbour must not be NULL", (size_t)gi);
    if (nf > SIZE_MAX / 64 || nc > SIZE_MAX / 64)
        return ref_fail(errbuf, errlen, "grid %zu: too many faces or cells", (size_t)gi);
    if (ref_load_points(in, g, !soc, errbuf, errlen, gi)) return 1;
    g->cell_count = nc;
    off = (size_t *)malloc((nf + 1) * sizeof *off);
    own = (size_t *)malloc((nf ? nf : 1) * sizeof *own);
    nei = (size_t *)malloc((nif ? nif : 1) * sizeof *nei);
    g->cell_ok = (unsigned char *)malloc(nc ? nc : 1);
    cen = (double *)calloc(3 * (nc ? nc : 1), sizeof *cen);
    ncen = (size_t *)calloc(nc ? nc : 1, sizeof *ncen);
    if (!off || !own || !nei || !g->cell_ok || !cen || !ncen) goto oom;
    for (f = 0; f <= nf && nf; f++) {
        int64_t v = ref_index_raw(in->face_offsets, in->index_type, f);
        if (v < 0 || (f > 0 && (uint64_t)v < (uint64_t)off[f - 1] + 3)) {
            ref_fail(errbuf, errlen, "grid %zu: face_offsets[%zu] = %lld: expected >= %s", (size_t)gi,
                     f, (long long)v, f ? "face_offsets[f-1] + 3 (a face has >= 3 points)" : "0");
            goto done;
        }
        off[f] = (size_t)v;
    }
    if (!nf) off[0] = 0;
    npts = off[nf] - off[0];
    fpts = (size_t *)malloc((npts ? npts : 1) * sizeof *fpts);
    if (!fpts) goto oom;
    for (k = 0; k < npts; k++)
        if (ref_index(in->face_points, in->index_type, off[0] + k, g->nv, &fpts[k], "face_points",
                      gi, errbuf, errlen))
            goto done;
    for (f = 0; f < nf; f++) {
        if (ref_index(in->owner, in->index_type, f, nc, &own[f], "owner", gi, errbuf, errlen)) goto done;
        if (f < nif) {
            if (ref_index(in->neighbour, in->index_type, f, nc, &nei[f], "neighbour", gi, errbuf, errlen))
                goto done;
            if (nei[f] == own[f]) {
                ref_fail(errbuf, errlen, "grid %zu: face %zu: owner and neighbour are both %zu",
                         (size_t)gi, f, own[f]);
                goto done;
            }
        }
    }
#define REF_FACE_PTS(f) (fpts + (off[f] - off[0]))
#define REF_FACE_N(f) (off[(f) + 1] - off[f])
    if (soc) {   /* each point: the mean over its faces of owner and neighbour */
        cnt = (size_t *)calloc(g->nv, sizeof *cnt);
        if (!cnt) goto oom;
        for (k = 0; k < g->nv; k++) g->s[k] = 0;
        for (f = 0; f < nf; f++) {
            double vo = ref_read(in->scalar, in->type, own[f]);
            double vn = f < nif ? ref_read(in->scalar, in->type, nei[f]) : 0;
            int fo = ref_isfinite(vo), fn = f < nif && ref_isfinite(vn);
            for (k = 0; k < REF_FACE_N(f); k++) {
                size_t w = REF_FACE_PTS(f)[k];
                if (fo) { g->s[w] += vo; cnt[w]++; }
                if (fn) { g->s[w] += vn; cnt[w]++; }
            }
        }
        for (k = 0; k < g->nv; k++) g->s[k] = cnt[k] ? g->s[k] / (double)cnt[k] : NAN;
    }
    for (k = 0; k < nc; k++)
        g->cell_ok[k] = (unsigned char)(!soc || ref_isfinite(ref_read(in->scalar, in->type, k)));
    for (f = 0; f < nf; f++) {
        int bad = 0;
        double fc[3] = { 0, 0, 0 };
        for (k = 0; k < REF_FACE_N(f); k++) {
            size_t w = REF_FACE_PTS(f)[k];
            if (!g->pfin[w] || !ref_isfinite(g->s[w])) bad = 1;
            for (q = 0; q < 3; q++) fc[q] += g->p[3 * w + q];
        }
        if (bad) {
            g->cell_ok[own[f]] = 0;
            if (f < nif) g->cell_ok[nei[f]] = 0;
            continue;
        }
        for (q = 0; q < 3; q++) {   /* cell centroid: the mean of its face centroids */
            fc[q] /= (double)REF_FACE_N(f);
            cen[3 * own[f] + q] += fc[q];
            if (f < nif) cen[3 * nei[f] + q] += fc[q];
        }
        ncen[own[f]]++;
        if (f < nif) ncen[nei[f]]++;
    }
    for (k = 0; k < nc; k++)
        for (q = 0; q < 3 && ncen[k]; q++) cen[3 * k + q] /= (double)ncen[k];
    for (f = 0; f < nf; f++) {
        int oka = g->cell_ok[own[f]], okb = f < nif && g->cell_ok[nei[f]];
        const size_t *fp = REF_FACE_PTS(f);
        size_t cell = oka && okb ? SIZE_MAX : oka ? own[f] : f < nif ? nei[f] : SIZE_MAX;
        if (!oka && !okb) continue;
        for (k = 1; k + 1 < REF_FACE_N(f); k++) {   /* fan from the first point */
            int side = cell == SIZE_MAX ? 0
                : ref_plane_side(g->p + 3 * fp[0], g->p + 3 * fp[k], g->p + 3 * fp[k + 1], cen + 3 * cell);
            if (ref_push_tri(c, gi, fp[0], fp[k], fp[k + 1], side)) goto oom;
        }
    }
#undef REF_FACE_PTS
#undef REF_FACE_N
    rc = 0;
    goto done;
oom:
    ref_fail(errbuf, errlen, "grid %zu: out of memory", (size_t)gi);
done:
    free(off);
    free(fpts);
    free(own);
    free(nei);
    free(cnt);
    free(cen);
    free(ncen);
    return rc;
}

REF_FN int ref_load_surface(ref_ctx *c, const dvr_grid *in, uint32_t gi, char *errbuf, size_t errlen)
{
    ref_grid_data *g = &c->g[gi];
    size_t t, nt = in->triangle_count;
    int k;
    if (nt && !in->triangles)
        return ref_fail(errbuf, errlen, "grid %zu: triangles must not be NULL", (size_t)gi);
    for (k = 0; k < 4; k++)
        if (!(in->color[k] >= 0 && in->color[k] <= 1))
            return ref_fail(errbuf, errlen, "grid %zu: color[%d] = %g: expected 0 .. 1", (size_t)gi, k,
                            (double)in->color[k]);
    if (nt > SIZE_MAX / 64) return ref_fail(errbuf, errlen, "grid %zu: too many triangles", (size_t)gi);
    if (ref_load_points(in, g, 0, errbuf, errlen, gi)) return 1;
    g->surface = 1;
    for (k = 0; k < 4; k++) g->color[k] = in->color[k];
    for (t = 0; t < nt; t++) {
        size_t v[3];
        for (k = 0; k < 3; k++)
            if (ref_index(in->triangles, in->index_type, 3 * t + (size_t)k, g->nv, &v[k], "triangles", gi,
                          errbuf, errlen))
                return 1;
        if (!g->pfin[v[0]] || !g->pfin[v[1]] || !g->pfin[v[2]]) continue;
        if (ref_push_tri(c, gi, v[0], v[1], v[2], 0))
            return ref_fail(errbuf, errlen, "grid %zu: out of memory (triangles)", (size_t)gi);
    }
    return 0;
}

/* Loads grid gi and appends its triangles. */
REF_FN int ref_grid_load(ref_ctx *c, const dvr_grid *in, uint32_t gi, char *errbuf, size_t errlen)
{
    ref_grid_data *g = &c->g[gi];
    memset(g, 0, sizeof *g);
    if (in->type != DVR_TYPE_FLOAT32 && in->type != DVR_TYPE_FLOAT64)
        return ref_fail(errbuf, errlen, "grid %zu: type %d is not float32 or float64", (size_t)gi,
                        (int)in->type);
    switch (in->kind) {
    case DVR_GRID_CURVILINEAR:
    case DVR_GRID_RECTILINEAR: {
        size_t n;
        if (ref_grid_load_structured(in, g, errbuf, errlen, gi)) return 1;
        n = ref_build_tris(g, gi, NULL);
        if (n > c->tri_cap - c->tri_count) {
            ref_tri *t = (ref_tri *)realloc(c->tris, (c->tri_count + n + 1) * sizeof *t);
            if (!t) return ref_fail(errbuf, errlen, "out of memory (%zu triangles)", n);
            c->tris = t;
            c->tri_cap = c->tri_count + n + 1;
        }
        c->tri_count += ref_build_tris(g, gi, c->tris + c->tri_count);
        return 0;
    }
    case DVR_GRID_UNSTRUCTURED: return ref_load_unstructured(c, in, gi, errbuf, errlen);
    case DVR_GRID_POLYHEDRAL: return ref_load_polyhedral(c, in, gi, errbuf, errlen);
    case DVR_GRID_SURFACE: return ref_load_surface(c, in, gi, errbuf, errlen);
    default:
        return ref_fail(errbuf, errlen, "grid %zu: kind %d is unknown", (size_t)gi, (int)in->kind);
    }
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

/* ---- the converged segment rule (rule 1 of ref_render_rule) ------------
   One segment: the scalar x(u) = sf + (sb - sf) u, u in [0, 1], world
   length L, the TF evaluated pointwise at x(u) (ref_tf_eval_l, the same
   lookup in long double). By definition

       E(u) = L * integral_0^u tau(x(v)) dv
       I_c  = L * integral_0^1 C_c(x(u)) tau(x(u)) exp(-E(u)) du
       T    = exp(-E(1)),  alpha = -expm1(-E(1))

   The segment is cut at the u of every TF control point strictly between
   sf and sb, so on each piece tau and C are linear in u (a step, a
   repeated control value, is a cut too: nothing is evaluated on a cut).
   On a piece, tau is taken at its two Gauss-Legendre points, which fixes
   the linear function and so E exactly (E is quadratic on the piece);
   I_c is integrated by adaptive Gauss-Kronrod 7-15 in long double,
   bisecting until |K15 - G7| <= REF_SEG_TOL * (length in u) on every
   subinterval (so the total error estimate is below REF_SEG_TOL,
   1e-13; bisection stops at depth 60, far below what any integrand here
   needs), bisecting first wherever E grows by more than 8 across an
   interval and skipping what lies behind an optical depth of 64. Shares
   nothing with dvr.h's segment rules. */
#define REF_SEG_TOL 1e-13L
#define REF_SEG_MAX_DEPTH 60

REF_FN void ref_tf_eval_l(const dvr_tf_point *tf, size_t n, long double x, long double out[4])
{
    size_t i, lo, hi;
    const dvr_tf_point *a, *b;
    long double f;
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
    lo = 0;
    hi = n - 1;                        /* tf[lo].value <= x < tf[hi].value */
    while (hi - lo > 1) {
        i = lo + (hi - lo) / 2;
        if (tf[i].value <= x) lo = i; else hi = i;
    }
    a = &tf[lo];
    b = &tf[lo + 1];
    f = (x - (long double)a->value) / ((long double)b->value - (long double)a->value);
    out[0] = a->r + ((long double)b->r - a->r) * f;
    out[1] = a->g + ((long double)b->g - a->g) * f;
    out[2] = a->b + ((long double)b->b - a->b) * f;
    out[3] = a->tau + ((long double)b->tau - a->tau) * f;
}

/* Gauss-Kronrod 7-15 on [-1, 1]: Kronrod nodes (the odd ones, from 1, are
   the Gauss points), their weights, the Gauss weights of xgk[1, 3, 5, 7]. */
static const long double ref_xgk[8] = {
    0.991455371120812639206854697526329L, 0.949107912342758524526189684047851L,
    0.864864423359769072789712788640926L, 0.741531185599394439863864773280788L,
    0.586087235467691130294144845693013L, 0.405845151377397166906606412076961L,
    0.207784955007898467600689403773245L, 0.000000000000000000000000000000000L
};
static const long double ref_wgk[8] = {
    0.022935322010529224963732008058970L, 0.063092092629978553290700663189204L,
    0.104790010322250183839876322541518L, 0.140653259715525918745189590510238L,
    0.169004726639267902826583426598550L, 0.190350578064785409913256402421014L,
    0.204432940075298892414161999234649L, 0.209482141084727828012999174891714L
};
static const long double ref_wg[4] = {
    0.129484966168869693270611432679082L, 0.279705391489276667901467771423780L,
    0.381830050505118944950369775488975L, 0.417959183673469387755102040816327L
};

typedef struct ref_seg {
    const dvr_tf_point *tf;
    size_t n;
    long double sf, ds, L;       /* x(u) = sf + ds u */
    long double ua, Ea, t0, t1;  /* the piece: tau = t0 + t1 (u - ua), E(ua) = Ea */
    long evals;                  /* integrand evaluations (for the tests) */
} ref_seg;

/* E at u on the current piece */
REF_FN long double ref_seg_E(const ref_seg *s, long double u)
{
    long double w = u - s->ua;
    return s->Ea + s->L * w * (s->t0 + 0.5L * s->t1 * w);
}

/* L C_c tau exp(-E) at u, three channels */
REF_FN void ref_seg_f(ref_seg *s, long double u, long double out[3])
{
    long double v[4], k;
    ref_tf_eval_l(s->tf, s->n, s->sf + s->ds * u, v);
    k = s->L * v[3] * expl(-ref_seg_E(s, u));
    out[0] = k * v[0];
    out[1] = k * v[1];
    out[2] = k * v[2];
    s->evals++;
}

REF_FN void ref_seg_adapt(ref_seg *s, long double a, long double b, int depth, long double acc[3])
{
    long double c = 0.5L * (a + b), h = 0.5L * (b - a), k[3], g[3], f[3], err = 0;
    long double Ea = ref_seg_E(s, a), Eb = ref_seg_E(s, b);
    int j, m;
    /* behind an optical depth of 64 nothing is left to see (e^-64 ~ 1.6e-28
       times a colour <= the TF's largest): skip. An interval over which E
       grows by more than 8 is bisected before any error test, so the
       nodes cannot all fall where exp(-E) has already vanished (as they
       would for tau L = 1e8, where everything happens in the first 1e-8). */
    if (Ea > 64) return;
    if (Eb - Ea > 8 && depth < REF_SEG_MAX_DEPTH) {
        ref_seg_adapt(s, a, c, depth + 1, acc);
        ref_seg_adapt(s, c, b, depth + 1, acc);
        return;
    }
    ref_seg_f(s, c, f);
    for (m = 0; m < 3; m++) {
        k[m] = ref_wgk[7] * f[m];
        g[m] = ref_wg[3] * f[m];
    }
    for (j = 0; j < 7; j++) {
        long double f1[3], f2[3];
        ref_seg_f(s, c - h * ref_xgk[j], f1);
        ref_seg_f(s, c + h * ref_xgk[j], f2);
        for (m = 0; m < 3; m++) {
            k[m] += ref_wgk[j] * (f1[m] + f2[m]);
            if (j % 2 == 1) g[m] += ref_wg[j / 2] * (f1[m] + f2[m]);
        }
    }
    for (m = 0; m < 3; m++) {
        long double e = fabsl(k[m] - g[m]) * h;
        if (e > err) err = e;
    }
    if (err <= REF_SEG_TOL * (b - a) || depth >= REF_SEG_MAX_DEPTH) {
        for (m = 0; m < 3; m++) acc[m] += k[m] * h;
        return;
    }
    ref_seg_adapt(s, a, c, depth + 1, acc);
    ref_seg_adapt(s, c, b, depth + 1, acc);
}

/* One piece [ua, ub] of the segment: sets up tau's line, integrates, and
   moves E on to E(ub). */
REF_FN void ref_seg_piece(ref_seg *s, long double ua, long double ub, long double acc[3])
{
    static const long double g2 = 0.577350269189625764509148780501957L;  /* 1/sqrt(3) */
    long double m = 0.5L * (ua + ub), h = 0.5L * (ub - ua), u1 = m - h * g2, u2 = m + h * g2;
    long double v1[4], v2[4];
    if (!(ub > ua)) return;
    ref_tf_eval_l(s->tf, s->n, s->sf + s->ds * u1, v1);
    ref_tf_eval_l(s->tf, s->n, s->sf + s->ds * u2, v2);
    s->ua = ua;
    s->t1 = u2 > u1 ? (v2[3] - v1[3]) / (u2 - u1) : 0;
    s->t0 = v1[3] - s->t1 * (u1 - ua);
    if (v1[3] != 0 || v2[3] != 0) ref_seg_adapt(s, ua, ub, 0, acc);
    s->Ea += s->L * (ub - ua) * 0.5L * (v1[3] + v2[3]);   /* 2-point Gauss: exact for a line */
}

/* The converged segment: out = premultiplied r, g, b and alpha; *T (if not
   NULL) the transparency exp(-E), exact also where alpha is tiny. Returns
   the number of integrand evaluations. */
REF_FN long ref_segment_converged(const dvr_tf_point *tf, size_t n, double sf, double sb,
                                  double L, double out[4], double *T)
{
    ref_seg s;
    long double acc[3] = { 0, 0, 0 }, u = 0;
    size_t j;
    memset(&s, 0, sizeof s);
    s.tf = tf;
    s.n = n;
    s.sf = sf;
    s.ds = (long double)sb - (long double)sf;
    s.L = L > 0 ? L : 0;
    if (s.L > 0) {
        if (sb > sf) {
            for (j = 0; j < n; j++)
                if (tf[j].value > sf && tf[j].value < sb) {
                    long double uj = ((long double)tf[j].value - s.sf) / s.ds;
                    ref_seg_piece(&s, u, uj, acc);
                    if (uj > u) u = uj;
                }
        } else if (sb < sf) {
            for (j = n; j-- > 0;)
                if (tf[j].value < sf && tf[j].value > sb) {
                    long double uj = ((long double)tf[j].value - s.sf) / s.ds;
                    ref_seg_piece(&s, u, uj, acc);
                    if (uj > u) u = uj;
                }
        }
        ref_seg_piece(&s, u, 1, acc);
    }
    out[0] = (double)acc[0];
    out[1] = (double)acc[1];
    out[2] = (double)acc[2];
    out[3] = (double)-expm1l(-s.Ea);
    if (T) *T = (double)expl(-s.Ea);
    return s.evals;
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
    free(c->erec);
}

/* The pixel range a triangle's padded screen bounding box covers, the pad
   widened by extra_pad pixels; returns 0 if none, 2 if the triangle
   straddles the eye's plane (test it everywhere), 1 otherwise. */
REF_FN int ref_tri_pixels_pad(const ref_ctx *c, const ref_tri *t, int perspective, double wmin,
                              int width, int height, double extra_pad, int *x0, int *x1, int *y0,
                              int *y1)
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
    pad = 1e-3 + extra_pad + 1e-9 * (fabs(xmin) + fabs(xmax) + fabs(ymin) + fabs(ymax));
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

/* The same with the usual pad (1e-3 pixel plus rounding). */
REF_FN int ref_tri_pixels(const ref_ctx *c, const ref_tri *t, int perspective, double wmin,
                          int width, int height, int *x0, int *x1, int *y0, int *y1)
{
    return ref_tri_pixels_pad(c, t, perspective, wmin, width, height, 0, x0, x1, y0, y1);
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

REF_FN int ref_edge_rec_cmp(const void *pa, const void *pb)
{
    const ref_edge_rec *a = (const ref_edge_rec *)pa, *b = (const ref_edge_rec *)pb;
    if (a->grid != b->grid) return a->grid < b->grid ? -1 : 1;
    if (a->a != b->a) return a->a < b->a ? -1 : 1;
    if (a->b != b->b) return a->b < b->b ? -1 : 1;
    return a->kind < b->kind ? -1 : a->kind > b->kind;
}

/* REF_FRAGILE_EDGE, step 1: the edges of triangle tri (a boundary face or a
   surface triangle) that pass within lim pixels of the ray are appended to
   c->erec. The distance is taken in the ray's frame (perpendicular to the
   ray, to the nearest point of the edge) and converted to pixels with the
   pixel's footprint there: t/e_s at distance t from the eye (perspective),
   1/k_o (orthographic). Returns nonzero when out of memory. */
REF_FN int ref_near_edges(ref_ctx *c, const ref_ray *ray, const ref_tri *tri, int perspective,
                          double e_s, double k_o, double lim, size_t *ne)
{
    const ref_grid_data *g = &c->g[tri->grid];
    double q[3][3], area;
    int k, kind;
    for (k = 0; k < 3; k++) ref_to_ray(ray, g->p + 3 * tri->v[k], q[k]);
    /* how the ray would cross it: the sign of n . d is that of the 2D area */
    area = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
    if (g->surface || area == 0) kind = -1;
    else kind = ((area > 0 ? 1 : -1) == tri->side) ? REF_HIT_ENTER : REF_HIT_LEAVE;
    for (k = 0; k < 3; k++) {
        const double *p = q[k], *r = q[(k + 1) % 3];
        double ex = r[0] - p[0], ey = r[1] - p[1], len2 = ex * ex + ey * ey, u = 0, cx, cy, t, px;
        if (len2 > 0) u = -(p[0] * ex + p[1] * ey) / len2;
        if (u < 0) u = 0;
        if (u > 1) u = 1;
        cx = p[0] + u * ex;
        cy = p[1] + u * ey;
        t = p[2] + u * (r[2] - p[2]);
        if (perspective) {
            if (!(t > 0)) continue;             /* behind the eye: nothing drawn there */
            px = sqrt(cx * cx + cy * cy) * e_s / t;
        } else {
            px = sqrt(cx * cx + cy * cy) * k_o;
        }
        if (!(px <= lim)) continue;
        if (*ne == c->erec_cap) {
            size_t cap = c->erec_cap ? 2 * c->erec_cap : 64;
            ref_edge_rec *n = (ref_edge_rec *)realloc(c->erec, cap * sizeof *n);
            if (!n) return 1;
            c->erec = n;
            c->erec_cap = cap;
        }
        c->erec[*ne].grid = tri->grid;
        c->erec[*ne].a = tri->v[k] < tri->v[(k + 1) % 3] ? tri->v[k] : tri->v[(k + 1) % 3];
        c->erec[*ne].b = tri->v[k] < tri->v[(k + 1) % 3] ? tri->v[(k + 1) % 3] : tri->v[k];
        c->erec[*ne].kind = kind;
        (*ne)++;
    }
    return 0;
}

/* REF_FRAGILE_EDGE, step 2: is one of the recorded edges a coverage edge?
   An edge of a closed boundary surface between two triangles the ray would
   cross the same way (both entering or both leaving) is not: on either
   side of it the ray enters (or leaves) once, at a continuous t and value.
   It is when the kinds differ (a silhouette: on one side the ray crosses
   both, on the other neither), when the edge has no partner (an open edge,
   or a partner that is not a decided boundary face), when a triangle is
   seen edge-on, and for every surface edge (the flat shading changes
   there). */
REF_FN int ref_edges_fragile(ref_edge_rec *e, size_t n)
{
    size_t i, j, k;
    if (n) qsort(e, n, sizeof *e, ref_edge_rec_cmp);
    for (i = 0; i < n; i = j) {
        for (j = i + 1; j < n && e[j].grid == e[i].grid && e[j].a == e[i].a && e[j].b == e[i].b; j++) {}
        if (j - i == 1) return 1;
        for (k = i; k < j; k++)
            if (e[k].kind == -1 || e[k].kind != e[i].kind) return 1;
    }
    return 0;
}

REF_FN int ref_render_stats(const dvr_grid *grids, size_t grid_count, const dvr_view *view,
                            const dvr_tf_point *tf, size_t tf_count, int width, int height,
                            int rule, double *rgba, ref_stats *stats, unsigned char *fragile,
                            char *errbuf, size_t errlen)
{
    ref_ctx c;
    ref_stats st;
    double edge_pad = fragile ? 4 * REF_FRAGILE_EDGE_PIXELS : 0, tie_t = 0;
    double bounds[6], vbb[6], ctr[3], d, R[3][3], s, e_o = 0, e_s = 0, k_o = 0, wmin;
    double xt, yt, zt;
    int perspective, has_box, rc = 1, px, py;
    size_t gi, i, v, npix, pairs;
    int use_big;

    memset(&c, 0, sizeof c);
    memset(&st, 0, sizeof st);
    if (stats) memset(stats, 0, sizeof *stats);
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
    if (rule != REF_RULE_AVERAGE && rule != REF_RULE_CONVERGED)
        return ref_fail(errbuf, errlen, "rule %d: expected 0 (average) or 1 (converged)", rule);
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
        if (ref_grid_load(&c, &grids[gi], (uint32_t)gi, errbuf, errlen)) goto done;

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
    tie_t = REF_FRAGILE_TIE_RELATIVE * d;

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

    /* bins: a count pass, then a fill pass */
    npix = (size_t)width * (size_t)height;
    c.bin_start = (size_t *)calloc(npix + 1, sizeof *c.bin_start);
    if (!c.bin_start) {
        ref_fail(errbuf, errlen, "out of memory");
        goto done;
    }
    pairs = 0;
    for (i = 0; i < c.tri_count; i++) {
        int x0, x1, y0, y1, r = ref_tri_pixels_pad(&c, &c.tris[i], perspective, wmin, width, height,
                                                   edge_pad, &x0, &x1, &y0, &y1);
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
            int x0, x1, y0, y1, r = ref_tri_pixels_pad(&c, &c.tris[i], perspective, wmin, width,
                                                       height, edge_pad, &x0, &x1, &y0, &y1);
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
            int active = 0, inbox, box_hit = 0, a, overlap = 0;
            size_t ne = 0;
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
                if (fragile && (tri->side != 0 || c.g[tri->grid].surface) &&
                    ref_near_edges(&c, &ray, tri, perspective, e_s, k_o, REF_FRAGILE_EDGE_PIXELS, &ne))
                    goto oom;
                if (!sg) continue;
                kind = c.g[tri->grid].surface ? REF_HIT_SURFACE
                     : tri->side == 0 ? REF_HIT_INTERIOR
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
            if (fragile) {
                /* REF_FRAGILE_TIE: two hits with values of their own, of
                   different triangles (a triangle is hit once), within tie_t
                   of each other in t and with different values: coincident
                   faces whose order is a tie that float depths may break
                   either way, which changes the end values of the segments
                   on either side. */
                unsigned char fl = (unsigned char)(ref_edges_fragile(c.erec, ne) ? REF_FRAGILE_EDGE : 0);
                size_t b2;
                for (b = 0; b < nh && !(fl & REF_FRAGILE_TIE); b++) {
                    if (!REF_HIT_HAS_VALUE(c.hits[b].kind)) continue;
                    for (b2 = b + 1; b2 < nh && c.hits[b2].t - c.hits[b].t <= tie_t; b2++) {
                        double va = c.hits[b].value, vb = c.hits[b2].value;
                        if (REF_HIT_HAS_VALUE(c.hits[b2].kind) &&
                            fabs(va - vb) > REF_FRAGILE_TIE_VALUE * (fabs(va) + fabs(vb))) {
                            fl |= REF_FRAGILE_TIE;
                            break;
                        }
                    }
                }
                fragile[pix] = fl;
                if (fl & REF_FRAGILE_EDGE) st.fragile_edge++;
                if (fl & REF_FRAGILE_TIE) st.fragile_tie++;
                if (fl) st.fragile++;
            }
            /* box and surface hits: their value interpolated in t between the
               nearest hits with a value (volume hits) before and after: a
               forward pass finds the one before, a backward pass the one
               after. */
            {
                size_t last = SIZE_MAX;
                for (b = 0; b < nh; b++) {
                    if (REF_HIT_HAS_VALUE(c.hits[b].kind)) last = b;
                    else c.hits[b].prev = last;
                }
            }
            {
                const ref_hit *hi = NULL;
                for (b = nh; b-- > 0;) {
                    ref_hit *h = &c.hits[b];
                    const ref_hit *lo;
                    if (REF_HIT_HAS_VALUE(h->kind)) {
                        hi = h;
                        continue;
                    }
                    lo = h->prev != SIZE_MAX ? &c.hits[h->prev] : NULL;
                    if (lo && hi) {
                        h->value = hi->t > lo->t
                            ? lo->value + (hi->value - lo->value) * ((h->t - lo->t) / (hi->t - lo->t))
                            : lo->value;
                    } else if (lo) {
                        h->value = lo->value;
                    } else if (hi) {
                        h->value = hi->value;
                    } else {
                        h->value = 0;
                    }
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
                } else if (h->kind == REF_HIT_SURFACE &&
                           (!has_box || (box_hit && h->t >= bt0 && h->t <= bt1))) {
                    /* after the segment that ends here: the lit surface */
                    const ref_tri *tri = &c.tris[h->tri];
                    const ref_grid_data *g = &c.g[tri->grid];
                    double e1[3], e2[3], n[3], nn, cosang = 0, shade, alpha = g->color[3];
                    ref_sub(g->p + 3 * tri->v[1], g->p + 3 * tri->v[0], e1);
                    ref_sub(g->p + 3 * tri->v[2], g->p + 3 * tri->v[0], e2);
                    ref_cross(e1, e2, n);
                    nn = sqrt(ref_dot(n, n));
                    if (nn > 0) cosang = fabs(ref_dot(n, ray.d)) / nn;
                    if (cosang > 1) cosang = 1;
                    shade = 0.2 + 0.8 * cosang;
                    C[0] += T * alpha * shade * g->color[0];
                    C[1] += T * alpha * shade * g->color[1];
                    C[2] += T * alpha * shade * g->color[2];
                    A += T * alpha;
                    T *= 1 - alpha;
                }
                if (b + 1 < nh && inbox && active > 0) {
                    const ref_hit *n2 = &c.hits[b + 1];
                    double L = n2->t - h->t, col[4], alpha;
                    if (L > 0) {
                        st.segments++;
                        if (active >= 2) {
                            st.overlap_segments++;
                            overlap = 1;
                        }
                    }
                    if (L > 0 && rule == REF_RULE_CONVERGED) {
                        double seg[4], Tseg;
                        ref_segment_converged(tf, tf_count, h->value, n2->value, L, seg, &Tseg);
                        C[0] += T * seg[0];
                        C[1] += T * seg[1];
                        C[2] += T * seg[2];
                        A += T * seg[3];
                        T *= Tseg;
                    } else if (L > 0) {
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
            st.overlap_pixels += overlap;
        }
    rc = 0;
    if (stats) *stats = st;
    goto done;
oom:
    ref_fail(errbuf, errlen, "out of memory (hits)");
done:
    ref_ctx_free(&c);
    return rc;
}

/* ref_render_stats without the statistics and the flags. */
REF_FN int ref_render_rule(const dvr_grid *grids, size_t grid_count, const dvr_view *view,
                           const dvr_tf_point *tf, size_t tf_count, int width, int height,
                           int rule, double *rgba, char *errbuf, size_t errlen)
{
    return ref_render_stats(grids, grid_count, view, tf, tf_count, width, height, rule, rgba, NULL,
                            NULL, errbuf, errlen);
}

/* The paper's average rule (the contract above). */
REF_FN int ref_render(const dvr_grid *grids, size_t grid_count, const dvr_view *view,
                      const dvr_tf_point *tf, size_t tf_count, int width, int height,
                      double *rgba, char *errbuf, size_t errlen)
{
    return ref_render_rule(grids, grid_count, view, tf, tf_count, width, height,
                           REF_RULE_AVERAGE, rgba, errbuf, errlen);
}

#endif /* RAYCAST_REF_H */
