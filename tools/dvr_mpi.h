/* dvr_mpi.h - sort-last rendering of dvr scenes over MPI, exact for overlapping grids.

   A companion of dvr.h that uses only its public API and <mpi.h>. Include it after dvr.h; in the
   file that defines DVR_IMPLEMENTATION it brings its own implementation too (DVR_STATIC makes its
   functions static as well).

       dvr_mpi_scene *ms;
       dvr_mpi_scene_create(MPI_COMM_WORLD, my_grids, my_grid_count, NULL, &ms, &err);  // collective
       dvr_mpi_render(ms, &render_desc, &image, 0, &stats, &err);   // collective; image on rank 0
       dvr_mpi_scene_destroy(ms);

   HOW (space is decomposed, not grids)
       1. The global bounds (every rank's finite points), and a sample of every rank's points.
       2. A k-d tree over the samples gives each rank one box, splitting the ranks in two halves
          at the weighted quantile of the samples on the longest axis, down to one rank a box;
          every rank computes the same tree from the same samples. Neighbouring boxes share
          their split plane: the same double.
       3. Every cell goes to every rank whose closed box, grown to the bounds of the cells (of
          every grid) that touch it, its bounding box touches, never clipped: a structured block
          travels as the index sub-block of those cells, with its IBLANK, so it stays structured.
          (The growth brings the polygons nearest to a box face along a sight line, of every grid:
          the value at the face is interpolated between them, as on one node; dvr_mpi__widen.)
          All material of a box, of every grid, is then on one rank, so
          grids that overlap in space are resolved there as on one node (the segments between
          adjacent polygons partition each sight line).
       4. Each rank renders its own scene with the restrict box set to its box and the view
          framed on the global Vbb (dvr_view.view_box), so every stretch of every sight line
          is drawn by exactly one rank and the screens line up.
       5. Compositing, premultiplied, "over", by binary swap along the k-d tree (the default):
          bottom up, at each split the ranks of its two children pair up and exchange parts of the
          rows they hold; the child on the eye's side of the split plane is in front (orthographic:
          the side the view direction comes from). Any rank count: a split of k and m ranks (k !=
          m when the count is no power of two) cuts every rank's rows into the part it keeps and
          the parts the other side keeps (a sweep down the rows, dvr_mpi__merge_rows), so a rank
          sends each row of its own render once at most, then its last rows to the root: one image
          at most in all. Every message is the bounding rectangle of the non-empty pixels in the
          rows it covers. dvr_mpi_set_compositing(ms, DVR_MPI_DIRECT_SEND) composites by direct
          send instead: the image is cut into one band of rows per rank; each rank sends every band
          the part of its rectangle of non-empty pixels that falls there, composites its own band
          front to back in the tree's order for the view, and the bands are gathered to the root.
       The decomposition and the migrated blocks are kept in the dvr_mpi_scene: a new view
       moves nothing but pixels.
       6. Rebalancing, on request (dvr_mpi_rebalance) or when a render's slowest rank took more
          than a threshold times the mean (dvr_mpi_set_rebalance): steps 2 and 3 again, the
          samples weighted by the cost each rank measured in its box (the processor time of its
          last render), spread evenly over the samples there that it drew (inside the last
          render's restrict box, if it had one), with a floor
          (DVR_MPI__COST_FLOOR), so the new boxes split the measured cost where the old ones
          split points. A zoomed view, in which a few boxes hold all that is seen, is the case
          it is for.

   EXACTNESS
       With the exact segment rule and no early termination, the result equals one node's render
       of all the grids up to rounding (a segment cut at a box face is integrated in two
       pieces): tests/test_mpi.c checks 1e-5 per channel. Early termination inside one box cannot
       know what lies in front of it, so a zero transparency_epsilon means "never stop early"
       here (as a negative one does); a positive one is used on each rank as given, and can then
       stop a pixel early by at most that much per rank.

   GRID ORDER
       Each rank's scene holds the blocks it received in the order of the ranks that sent them,
       and of those ranks' grids: as if the ranks' grids were concatenated, rank 0's first. Where
       polygons of different grids coincide (overset grids sharing a surface), that order decides
       which grid's value a segment takes, as on one node; to reproduce one node's render of
       grids g0, g1, ..., give each rank a contiguous run of them, in rank order.

   ERRORS
       Collective: a failure on any rank (a bad grid, an allocation, a rank's own dvr_scene_create
       or dvr_render) is returned by every rank as the same dvr_error, the code and "rank R,
       stage: what" with the stage one of grids, decompose, migrate, scene, render, composite,
       update, rebalance (costs that differ between ranks; a rebalancing's own steps report as
       decompose, migrate and scene), options (render descriptions, compositing methods or
       rebalancing thresholds that differ between ranks);
       every rank learns of it at the end of that stage, so none waits for another. Compiled
       with DVR_MPI_TEST_HOOKS (tests only), DVR_MPI_TEST_FAIL="stage rank" in the environment
       makes that rank's allocations at that stage fail.

   GRIDS MADE OF POINTS
       Unstructured and polyhedral cells travel with their points, numbered in their order (so a
       quadrilateral face is split, and a polygonal face fanned, as on one node); a polyhedral
       sub-mesh lists the faces between two of its cells first, then the others, each owned by its
       cell that travels. Per-cell scalars travel as the point values one node derives from them
       (the means of dvr.h), since a sub-mesh lacks cells around its points; a cell whose value is
       not finite, which one node leaves out, stays home (and a time step keeps the cells chosen
       at creation). A surface's triangles go where cells would (no grid's value is taken there),
       with its colour; it has no scalars to update.

   LIMITS OF THIS VERSION
       No preview (DVR_ERROR_UNSUPPORTED); the distributed image needs 4 x width x height floats
       under 2^31. */
#ifndef DVR_MPI_H
#define DVR_MPI_H

#include <mpi.h>

#ifndef DVR_H
#error "include dvr.h before tools/dvr_mpi.h"
#endif

#ifdef DVR_STATIC
#define DVR_MPI_API static
#else
#define DVR_MPI_API extern
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef struct dvr_mpi_scene dvr_mpi_scene;

typedef enum dvr_mpi_compositing {
    DVR_MPI_BINARY_SWAP = 0,       /* pairs along the k-d tree, any rank count: the default */
    DVR_MPI_DIRECT_SEND = 1        /* one band of rows per rank, from every rank */
} dvr_mpi_compositing;

typedef struct dvr_mpi_stats {
    double box[6];                 /* this rank's box */
    uint64_t cells_sent, cells_kept;   /* migration: cells sent to other ranks, kept here */
    size_t bytes_sent, bytes_received; /* migration */
    size_t composite_bytes_sent;   /* compositing: what this rank sent (its messages and its part of
                                      the gather to the root) */
    double seconds_decompose, seconds_migrate, seconds_scene; /* at creation */
    double seconds_render, seconds_composite;                  /* the last dvr_mpi_render */
    double seconds_render_max, seconds_render_mean;            /* over the ranks (on every rank):
                                                                  the processor time of each rank's
                                                                  own dvr_render, so ranks sharing
                                                                  cores still show the balance */
    double seconds_rebalance;      /* the last rebalancing (dvr_mpi_rebalance), all of it */
    uint64_t rebalances;           /* how many times this scene was rebalanced */
} dvr_mpi_stats;

/* Collective. Each rank passes the grids it holds (any number, 0 too; they may overlap other
   ranks' grids); the arrays are read here and not kept. desc (may be NULL) gives the options of the
   ranks' scenes (allocator, tree, threads); its grids are ignored. */
DVR_MPI_API dvr_result dvr_mpi_scene_create(MPI_Comm comm, const dvr_grid *grids, size_t grid_count,
                                            const dvr_scene_desc *desc, dvr_mpi_scene **out,
                                            dvr_error *err);

/* The same with Fortran's communicator (MPI_Fint; tools/dvr_mpi.f90 binds it). */
DVR_MPI_API dvr_result dvr_mpi_scene_create_f(MPI_Fint comm, const dvr_grid *grids, size_t grid_count,
                                              const dvr_scene_desc *desc, dvr_mpi_scene **out, dvr_error *err);

/* Collective: renders and composites; the image (width x height as desc asks, premultiplied) is
   written on rank `root` only (the others may pass NULL, or an image of the same size, which is
   then used as working memory: it is left holding this rank's own render by direct send, and
   partly composited rows by binary swap). stats may be NULL. */
DVR_MPI_API dvr_result dvr_mpi_render(dvr_mpi_scene *scene, const dvr_render_desc *desc, dvr_image *image,
                                      int root, dvr_mpi_stats *stats, dvr_error *err);

/* Collective, a scalar-only time step: each rank's grids take new scalars (scalars[g] for its grid
   g, same layout; NULL, or a NULL entry: the same array as at creation, new contents). Only the
   scalars of the sub-blocks travel (stats->bytes_sent: this step's), each rank's scene is updated
   in place (dvr_scene_update_scalars), and renders after it equal those of a new dvr_mpi_scene.
   Every kind of grid (a surface's entry is ignored). */
DVR_MPI_API dvr_result dvr_mpi_update_scalars(dvr_mpi_scene *scene, const void *const *scalars,
                                              dvr_mpi_stats *stats, dvr_error *err);

/* Collective: decomposes space again, weighted by each rank's cost in its present box, migrates
   again and builds the ranks' scenes again (the cost of a new dvr_mpi_scene, without the checks of
   the grids). cost: P doubles, the same on every rank (seconds, say, of rank q's share in cost[q]);
   NULL: the processor time of each rank's render in the last dvr_mpi_render. The grids passed at
   creation are read again, so their arrays (with the scalars of the last dvr_mpi_update_scalars)
   must still be valid. On failure the scene is as it was and renders as before. stats may be
   NULL. */
DVR_MPI_API dvr_result dvr_mpi_rebalance(dvr_mpi_scene *scene, const double *cost, dvr_mpi_stats *stats,
                                         dvr_error *err);

/* Rebalance on its own: when, in a dvr_mpi_render, the slowest rank's render took more than
   `threshold` times the mean over the ranks (processor time), the next dvr_mpi_render first calls
   dvr_mpi_rebalance(scene, NULL, ...) (the arrays must then stay valid, as there). 0 (the
   default) or less: never. Not collective, but every rank must set the same (checked at render). */
DVR_MPI_API void dvr_mpi_set_rebalance(dvr_mpi_scene *scene, double threshold);

/* How dvr_mpi_render composites: DVR_MPI_BINARY_SWAP (the default) or DVR_MPI_DIRECT_SEND. Not
   collective, but every rank must choose the same before a render (checked there). */
DVR_MPI_API void dvr_mpi_set_compositing(dvr_mpi_scene *scene, dvr_mpi_compositing how);

DVR_MPI_API void dvr_mpi_scene_destroy(dvr_mpi_scene *scene);

#ifdef __cplusplus
}
#endif
#endif /* DVR_MPI_H */

#if defined(DVR_IMPLEMENTATION) && !defined(DVR_MPI_IMPLEMENTED)
#define DVR_MPI_IMPLEMENTED
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef DVR_STATIC
#define DVR_MPI_DEF static
#else
#define DVR_MPI_DEF
#endif

#define DVR_MPI__SAMPLES 4096    /* points per rank for the decomposition */

typedef struct dvr_mpi__node {   /* the k-d tree of boxes: leaves are ranks */
    int axis, left, right, rank; /* rank >= 0: a leaf; else children left, right */
    double split;
} dvr_mpi__node;

struct dvr_mpi_scene {
    MPI_Comm comm;
    int rank, size;
    double bounds[6];            /* global */
    double *wide;                /* per local grid g and tree node: at a leaf, the box W(g, rank) that
                                    g's cells are sent for (dvr_mpi__widen); above, their bounds */
    dvr_mpi__node *nodes;        /* 2 size - 1 */
    double *boxes;               /* 6 per rank */
    dvr_scene *scene;            /* this rank's (NULL: no cell touches its box) */
    dvr_grid *grids;
    size_t grid_count;
    unsigned char *storage;      /* the received blocks, which the grids point into */
    dvr_grid *local;             /* the grids this rank passed (for scalar updates) */
    size_t local_count;
    int *range;                  /* per local grid and rank: the cells sent (dvr_mpi__ranges) */
    unsigned char **mask;        /* per local unstructured grid: per rank and cell, 1 if sent */
    dvr_mpi_compositing compositing;
    dvr_mpi_stats stats;
    dvr_scene_desc desc;         /* the ranks' scenes' options (grids unset) */
    double *cost;                /* per rank: processor time of its last render (dvr_mpi_render) */
    double rebalance_at;         /* dvr_mpi_set_rebalance; 0: never */
    double drawn[6];             /* the last render's restrict box, if has_drawn */
    int has_drawn;
};

static double dvr_mpi__now(void) { return MPI_Wtime(); }

static double dvr_mpi__cpu(void)         /* this process's processor time, seconds */
{
    return (double)clock() / CLOCKS_PER_SEC;
}

static double dvr_mpi__real(const void *a, dvr_type t, size_t i)
{
    return t == DVR_TYPE_FLOAT64 ? ((const double *)a)[i] : (double)((const float *)a)[i];
}

/* Every rank's result and message: the first failing rank's error, on all (collective), as "rank
   R, stage: what" (what without its "mpi: "); an error agreed before keeps its message. */
static dvr_result dvr_mpi__agree(MPI_Comm comm, dvr_result r, const char *stage, dvr_error *err)
{
    int rank, mine = r == DVR_OK ? INT32_MAX : 0, first;
    MPI_Comm_rank(comm, &rank);
    if (r != DVR_OK) mine = rank;
    MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm);
    if (first == INT32_MAX) return DVR_OK;
    dvr_error e;
    memset(&e, 0, sizeof e);
    if (rank == first) {
        if (err) e = *err;
        e.code = r;
        if (strncmp(e.message, "rank ", 5) != 0) {
            const char *what = strncmp(e.message, "mpi: ", 5) == 0 ? e.message + 5 : e.message;
            char m[sizeof e.message];
            snprintf(m, sizeof m, "rank %d, %s: %.400s", first, stage, what);
            memcpy(e.message, m, sizeof m);
        }
    }
    MPI_Bcast(&e, (int)sizeof e, MPI_BYTE, first, comm);
    if (err) *err = e;
    return e.code;
}

#ifdef DVR_MPI_TEST_HOOKS
/* Tests only: DVR_MPI_TEST_FAIL="stage rank" in the environment (e.g. "migrate 2") makes that
   rank's allocations at that stage fail, as if out of memory. */
static int dvr_mpi__inject(int rank, const char *stage)
{
    const char *e = getenv("DVR_MPI_TEST_FAIL");
    char s[32];
    int q;
    return e && sscanf(e, "%31s %d", s, &q) == 2 && q == rank && strcmp(s, stage) == 0;
}
#else
#define dvr_mpi__inject(rank, stage) 0
#endif

static dvr_result dvr_mpi__fail(dvr_error *err, dvr_result code, const char *what)
{
    if (err) {
        err->code = code;
        snprintf(err->message, sizeof err->message, "%s", what);
    }
    return code;
}

static uint64_t dvr_mpi__mix(uint64_t h, const void *p, size_t n)   /* FNV-1a */
{
    for (size_t i = 0; i < n; i++) h = (h ^ ((const unsigned char *)p)[i]) * UINT64_C(1099511628211);
    return h;
}

/* Vertex (i, j, k) of a structured grid, through its window. */
static size_t dvr_mpi__at(const dvr_grid *g, size_t i, size_t j, size_t k)
{
    if (!g->array_dims[0]) return i + (size_t)g->ni * (j + (size_t)g->nj * k);
    return (size_t)g->array_first[0] + i + (size_t)g->array_dims[0]
           * ((size_t)g->array_first[1] + j + (size_t)g->array_dims[1] * ((size_t)g->array_first[2] + k));
}

static void dvr_mpi__point(const dvr_grid *g, size_t i, size_t j, size_t k, double p[3])
{
    if (g->kind == DVR_GRID_RECTILINEAR) {
        p[0] = dvr_mpi__real(g->x, g->type, (size_t)g->array_first[0] + i);
        p[1] = dvr_mpi__real(g->y, g->type, (size_t)g->array_first[1] + j);
        p[2] = dvr_mpi__real(g->z, g->type, (size_t)g->array_first[2] + k);
        return;
    }
    size_t m = dvr_mpi__at(g, i, j, k);
    p[0] = dvr_mpi__real(g->x, g->type, m);
    p[1] = dvr_mpi__real(g->y, g->type, m);
    p[2] = dvr_mpi__real(g->z, g->type, m);
}

static int64_t dvr_mpi__index(const void *a, dvr_index_type t, size_t i)
{
    return t == DVR_INDEX_INT64 ? ((const int64_t *)a)[i] : (int64_t)((const int32_t *)a)[i];
}

/* Whether grid g is made of points (unstructured, polyhedral, surface), not of a lattice. */
static int dvr_mpi__pointed(const dvr_grid *g)
{
    return g->kind == DVR_GRID_UNSTRUCTURED || g->kind == DVR_GRID_POLYHEDRAL || g->kind == DVR_GRID_SURFACE;
}

static size_t dvr_mpi__vertices(const dvr_grid *g)
{
    return dvr_mpi__pointed(g) ? g->point_count : (size_t)g->ni * g->nj * g->nk;
}

/* Vertex v of any grid (structured: v = i + ni*(j + nj*k)). */
static void dvr_mpi__vertex(const dvr_grid *g, size_t v, double p[3])
{
    if (!dvr_mpi__pointed(g)) {
        size_t ni = (size_t)g->ni, nj = (size_t)g->nj;
        dvr_mpi__point(g, v % ni, v / ni % nj, v / (ni * nj), p);
        return;
    }
    p[0] = dvr_mpi__real(g->x, g->type, v);
    p[1] = dvr_mpi__real(g->y, g->type, v);
    p[2] = dvr_mpi__real(g->z, g->type, v);
}

/* The points of an unstructured grid's cell c, whose first index is at *at (advanced). */
static int dvr_mpi__cell(const dvr_grid *g, size_t c, size_t *at, size_t pts[8])
{
    int t = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA;
    int n = t == DVR_CELL_HEXAHEDRON ? 8 : t == DVR_CELL_WEDGE ? 6 : t == DVR_CELL_PYRAMID ? 5 : 4;
    for (int k = 0; k < n; k++) pts[k] = (size_t)dvr_mpi__index(g->cells, g->index_type, (*at)++);
    return n;
}

/* ---- 1, 2: bounds, samples, the tree of boxes ---------------------------- */

typedef struct { double p[3], w, axis; } dvr_mpi__sample;   /* axis: the one sorted on */

static int dvr_mpi__cmp(const void *a, const void *b)
{
    const dvr_mpi__sample *s = (const dvr_mpi__sample *)a, *t = (const dvr_mpi__sample *)b;
    double x = s->p[(int)s->axis], y = t->p[(int)s->axis];
    if (x != y) return x < y ? -1 : 1;
    for (int k = 0; k < 3; k++)                        /* a total order: the same on every rank */
        if (s->p[k] != t->p[k]) return s->p[k] < t->p[k] ? -1 : 1;
    return s->w < t->w ? -1 : s->w > t->w;
}

/* Ranks r0 .. r1-1 share region r and samples s[0 .. n-1]: node `at`, then its subtree. */
static int dvr_mpi__split(dvr_mpi_scene *ms, int *at, int r0, int r1, const double r[6], dvr_mpi__sample *s,
                          size_t n)
{
    int me = (*at)++;
    dvr_mpi__node *nd = &ms->nodes[me];
    if (r1 - r0 == 1) {
        nd->rank = r0;
        memcpy(ms->boxes + 6 * r0, r, 6 * sizeof(double));
        return me;
    }
    int a = 0;
    for (int k = 1; k < 3; k++)
        if (r[k + 3] - r[k] > r[a + 3] - r[a]) a = k;
    int nl = (r1 - r0) / 2;
    double total = 0, acc = 0, split = 0.5 * (r[a] + r[a + 3]);
    size_t cut = 0;
    for (size_t i = 0; i < n; i++) s[i].axis = a;
    qsort(s, n, sizeof *s, dvr_mpi__cmp);
    for (size_t i = 0; i < n; i++) total += s[i].w;
    for (; cut < n && acc + s[cut].w <= total * nl / (r1 - r0); cut++) acc += s[cut].w;
    if (n && cut > 0 && cut < n) split = 0.5 * (s[cut - 1].p[a] + s[cut].p[a]);
    if (!(split > r[a] && split < r[a + 3])) split = 0.5 * (r[a] + r[a + 3]);
    size_t nleft = 0;
    while (nleft < n && s[nleft].p[a] < split) nleft++;
    double lo[6], hi[6];
    memcpy(lo, r, sizeof lo);
    memcpy(hi, r, sizeof hi);
    lo[a + 3] = hi[a] = split;
    nd->rank = -1;
    nd->axis = a;
    nd->split = split;
    nd->left = dvr_mpi__split(ms, at, r0, r0 + nl, lo, s, nleft);
    nd->right = dvr_mpi__split(ms, at, r0 + nl, r1, hi, s + nleft, n - nleft);
    return me;
}

/* The rank whose box holds point p (a point on a split plane goes to the side above it, as the
   samples do in dvr_mpi__split). */
static int dvr_mpi__leaf(const dvr_mpi_scene *ms, const double p[3])
{
    int v = 0;
    while (ms->nodes[v].rank < 0) v = p[ms->nodes[v].axis] < ms->nodes[v].split ? ms->nodes[v].left : ms->nodes[v].right;
    return ms->nodes[v].rank;
}

/* Rebalancing (dvr_mpi_rebalance): rank q's cost spread evenly over the samples in its old box
   that the last render drew (inside its restrict box, if it had one; all of them if none is), so
   the new splits cut the measured cost in halves. Every sample keeps this share of the mean cost
   per point: a region that cost nothing in the last view (out of it, say) must not grow without
   bound for the next one. */
#define DVR_MPI__COST_FLOOR 0.1

static void dvr_mpi__cost_weights(const dvr_mpi_scene *old, const double *cost, dvr_mpi__sample *s, size_t n,
                                  int *box, double *w)
{
    int P = old->size;
    double c = 0, t = 0, *all = w + 2 * P, *drawn = w + 3 * P;   /* w: 4 P doubles, zeros */
    const double *rb = old->drawn;
    for (size_t i = 0; i < n; i++) {
        const double *p = s[i].p;
        int q = box[i] = dvr_mpi__leaf(old, p);
        w[q] += s[i].w;
        if (!old->has_drawn || (p[0] >= rb[0] && p[1] >= rb[1] && p[2] >= rb[2] && p[0] <= rb[3] && p[1] <= rb[4]
                                && p[2] <= rb[5])) {
            w[P + q] += s[i].w;
            box[i] += P;                         /* drawn */
        }
    }
    MPI_Allreduce(w, all, 2 * P, MPI_DOUBLE, MPI_SUM, old->comm);
    for (int q = 0; q < P; q++) c += cost[q] > 0 ? cost[q] : 0, t += all[q];
    if (!(c > 0) || !(t > 0)) return;
    for (size_t i = 0; i < n; i++) {
        int q = box[i] % P, in = box[i] >= P || !(drawn[q] > 0);   /* none drawn: spread over them all */
        double k = cost[q] > 0 && in ? cost[q] / (drawn[q] > 0 ? drawn[q] : all[q]) : 0;
        s[i].w *= (1 - DVR_MPI__COST_FLOOR) * k / (c / t) + DVR_MPI__COST_FLOOR;
    }
}

/* The global bounds and the tree of boxes (the same on every rank); weighted by the cost per rank
   in the boxes of `old` when rebalancing (cost: P doubles), by points at creation (old NULL). */
static dvr_result dvr_mpi__decompose(dvr_mpi_scene *ms, const dvr_grid *grids, size_t n, const dvr_mpi_scene *old,
                                     const double *cost, dvr_error *err)
{
    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
    size_t total = 0;
    for (size_t g = 0; g < n; g++) total += dvr_mpi__vertices(&grids[g]);
    size_t step = total / DVR_MPI__SAMPLES + 1, count = 0, v = 0;
    dvr_mpi__sample *mine = (dvr_mpi__sample *)malloc((total / step + n + 1) * sizeof *mine);
    dvr_result r = mine && !dvr_mpi__inject(ms->rank, "decompose") ? DVR_OK
                 : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    for (size_t g = 0; r == DVR_OK && g < n; g++) {
        for (size_t u = 0, nv = dvr_mpi__vertices(&grids[g]); u < nv; u++, v++) {
            double p[3];
            dvr_mpi__vertex(&grids[g], u, p);
            if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) continue;
            for (int a = 0; a < 3; a++) {
                if (p[a] < lo[a]) lo[a] = p[a];
                if (p[a] > hi[a]) hi[a] = p[a];
            }
            if (v % step) continue;
            memcpy(mine[count].p, p, sizeof p);
            mine[count].axis = 0;
            mine[count++].w = (double)step;
        }
    }
    int *box = NULL;
    double *w = NULL;
    if (r == DVR_OK && old && cost) {
        box = (int *)malloc((count + 1) * sizeof(int));
        w = (double *)calloc(4 * (size_t)ms->size, sizeof(double));
        if (!box || !w) r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    }
    r = dvr_mpi__agree(ms->comm, r, "decompose", err);
    if (r == DVR_OK && old && cost) dvr_mpi__cost_weights(old, cost, mine, count, box, w);
    free(box);
    free(w);
    if (r != DVR_OK) {
        free(mine);
        return r;
    }
    MPI_Allreduce(lo, ms->bounds, 3, MPI_DOUBLE, MPI_MIN, ms->comm);
    MPI_Allreduce(hi, ms->bounds + 3, 3, MPI_DOUBLE, MPI_MAX, ms->comm);
    const int F = (int)(sizeof(dvr_mpi__sample) / sizeof(double));
    int c = (int)count * F, *counts = (int *)malloc((size_t)ms->size * sizeof(int));
    int *offs = (int *)malloc((size_t)ms->size * sizeof(int));
    ms->nodes = (dvr_mpi__node *)calloc((size_t)(2 * ms->size - 1), sizeof(dvr_mpi__node));
    ms->boxes = (double *)calloc((size_t)ms->size * 6, sizeof(double));
    int ok = counts && offs && ms->nodes && ms->boxes;
    r = dvr_mpi__agree(ms->comm, ok ? DVR_OK : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory"),
                       "decompose", err);
    long long all = 0;
    dvr_mpi__sample *s = NULL;
    if (r == DVR_OK) {
        MPI_Allgather(&c, 1, MPI_INT, counts, 1, MPI_INT, ms->comm);
        for (int q = 0; q < ms->size; q++) offs[q] = (int)all, all += counts[q];
        s = (dvr_mpi__sample *)malloc((size_t)(all / F + 1) * sizeof *s);
        r = dvr_mpi__agree(ms->comm, s ? DVR_OK : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory"),
                           "decompose", err);
    }
    if (r == DVR_OK) {
        MPI_Allgatherv(mine, c, MPI_DOUBLE, s, counts, offs, MPI_DOUBLE, ms->comm);
        if (!(ms->bounds[0] <= ms->bounds[3]))
            r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: no rank has a vertex with finite coordinates");
        int at = 0;
        if (r == DVR_OK) dvr_mpi__split(ms, &at, 0, ms->size, ms->bounds, s, (size_t)(all / F));
    }
    free(mine);
    free(s);
    free(counts);
    free(offs);
    return r;
}

/* ---- 3: migration --------------------------------------------------------- */

/* The square of the diagonal of box b (6 doubles). */
static double dvr_mpi__diag2(const double *b)
{
    double d = 0;
    for (int a = 0; a < 3; a++) d += (b[a + 3] - b[a]) * (b[a + 3] - b[a]);
    return d;
}

/* The closed box b meets the closed box [lo, hi]. */
static int dvr_mpi__meets(const double *b, const double lo[3], const double hi[3])
{
    for (int a = 0; a < 3; a++)
        if (hi[a] < b[a] || lo[a] > b[a + 3]) return 0;
    return 1;
}

/* Widens range[rank] (6 ints: i0 j0 k0 i1 j1 k1 of cells) by cell (i, j, k) for every rank whose
   box W(g, rank) (in wn, per node: dvr_mpi_scene.wide) the cell's bounding box [lo, hi] touches. */
static void dvr_mpi__touch(const dvr_mpi_scene *ms, int v, const double *wn, const double lo[3], const double hi[3],
                           int i, int j, int k, int *range)
{
    const dvr_mpi__node *nd = &ms->nodes[v];
    if (!dvr_mpi__meets(wn + 6 * v, lo, hi)) return;
    if (nd->rank >= 0) {
        int *r = range + 6 * nd->rank, c[3] = { i, j, k };
        for (int a = 0; a < 3; a++) {
            if (c[a] < r[a]) r[a] = c[a];
            if (c[a] > r[a + 3]) r[a + 3] = c[a];
        }
        return;
    }
    dvr_mpi__touch(ms, nd->left, wn, lo, hi, i, j, k, range);
    dvr_mpi__touch(ms, nd->right, wn, lo, hi, i, j, k, range);
}

/* A sub-block as it travels: this header, then x, y, z (rectilinear: the axes), the scalar, and the
   IBLANK if any, each padded to 8 bytes. A sub-mesh: its points' x, y, z, the scalar, then its
   cells (unstructured: indices and types; polyhedral: face offsets, face points, owners,
   neighbours; surface: triangles and the colour), indices as int32. */
typedef struct { int kind, type, ni, nj, nk, has_iblank, n4, n5; } dvr_mpi__head;

static size_t dvr_mpi__pad(size_t n) { return (n + 7) & ~(size_t)7; }

static size_t dvr_mpi__block_bytes(const dvr_mpi__head *h)
{
    size_t e = h->type == DVR_TYPE_FLOAT64 ? 8 : 4;
    if (h->kind == DVR_GRID_UNSTRUCTURED)    /* ni points, nj cells, nk indices; has_iblank: cell scalars */
        return dvr_mpi__pad(sizeof *h) + dvr_mpi__pad(3 * (size_t)h->ni * e)
               + dvr_mpi__pad((size_t)(h->has_iblank ? h->nj : h->ni) * e) + dvr_mpi__pad((size_t)h->nk * 4)
               + dvr_mpi__pad((size_t)h->nj);
    if (h->kind == DVR_GRID_POLYHEDRAL)      /* ni points, nj cells, nk faces, n4 internal, n5 face points */
        return dvr_mpi__pad(sizeof *h) + dvr_mpi__pad(3 * (size_t)h->ni * e) + dvr_mpi__pad((size_t)h->ni * e)
               + dvr_mpi__pad(((size_t)h->nk + 1) * 4)
               + dvr_mpi__pad((size_t)h->n5 * 4) + dvr_mpi__pad((size_t)h->nk * 4) + dvr_mpi__pad((size_t)h->n4 * 4);
    if (h->kind == DVR_GRID_SURFACE)         /* ni points, nj triangles */
        return dvr_mpi__pad(sizeof *h) + dvr_mpi__pad(3 * (size_t)h->ni * e) + dvr_mpi__pad(3 * (size_t)h->nj * 4)
               + dvr_mpi__pad(4 * sizeof(float));
    size_t nv = (size_t)h->ni * h->nj * h->nk;
    size_t axes = h->kind == DVR_GRID_RECTILINEAR ? (size_t)(h->ni + h->nj + h->nk) : 3 * nv;
    return dvr_mpi__pad(sizeof *h) + dvr_mpi__pad(axes * e) + dvr_mpi__pad(nv * e)
           + (h->has_iblank ? dvr_mpi__pad(nv * sizeof(int)) : 0);
}

/* Writes the sub-block of cells r (i0 j0 k0 i1 j1 k1) of grid g at out; returns its size. */
static size_t dvr_mpi__pack(const dvr_grid *g, const int *r, unsigned char *out)
{
    dvr_mpi__head h = { g->kind, g->type, r[3] - r[0] + 2, r[4] - r[1] + 2, r[5] - r[2] + 2, g->iblank != NULL, 0, 0 };
    size_t e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, nv = (size_t)h.ni * h.nj * h.nk, at = 0;
    memcpy(out, &h, sizeof h);
    at += dvr_mpi__pad(sizeof h);
    unsigned char *p = out + at;
    if (g->kind == DVR_GRID_RECTILINEAR) {
        const void *ax[3] = { g->x, g->y, g->z };
        int n[3] = { h.ni, h.nj, h.nk };
        for (int a = 0; a < 3; a++)
            for (int i = 0; i < n[a]; i++, p += e)
                memcpy(p, (const unsigned char *)ax[a] + e * ((size_t)g->array_first[a] + (size_t)(r[a] + i)), e);
        at += dvr_mpi__pad((size_t)(h.ni + h.nj + h.nk) * e);
    } else {
        const void *ax[3] = { g->x, g->y, g->z };
        for (int a = 0; a < 3; a++)
            for (int k = 0; k < h.nk; k++)
                for (int j = 0; j < h.nj; j++)
                    for (int i = 0; i < h.ni; i++, p += e)
                        memcpy(p, (const unsigned char *)ax[a]
                                  + e * dvr_mpi__at(g, (size_t)(r[0] + i), (size_t)(r[1] + j), (size_t)(r[2] + k)), e);
        at += dvr_mpi__pad(3 * nv * e);
    }
    p = out + at;
    for (int k = 0; k < h.nk; k++)
        for (int j = 0; j < h.nj; j++)
            for (int i = 0; i < h.ni; i++, p += e)
                memcpy(p, (const unsigned char *)g->scalar
                          + e * dvr_mpi__at(g, (size_t)(r[0] + i), (size_t)(r[1] + j), (size_t)(r[2] + k)), e);
    at += dvr_mpi__pad(nv * e);
    if (g->iblank) {
        int *q = (int *)(out + at);
        for (int k = 0; k < h.nk; k++)
            for (int j = 0; j < h.nj; j++)
                for (int i = 0; i < h.ni; i++)
                    *q++ = g->iblank[dvr_mpi__at(g, (size_t)(r[0] + i), (size_t)(r[1] + j), (size_t)(r[2] + k))];
        at += dvr_mpi__pad(nv * sizeof(int));
    }
    return at;
}

/* The grid a received sub-block describes (pointing into it). */
static void dvr_mpi__unpack(const unsigned char *in, dvr_grid *g)
{
    dvr_mpi__head h;
    memcpy(&h, in, sizeof h);
    size_t e = h.type == DVR_TYPE_FLOAT64 ? 8 : 4, nv = (size_t)h.ni * h.nj * h.nk, at = dvr_mpi__pad(sizeof h);
    memset(g, 0, sizeof *g);
    if (h.kind == DVR_GRID_UNSTRUCTURED) {
        size_t np = (size_t)h.ni, nc = (size_t)h.nj;
        g->kind = DVR_GRID_UNSTRUCTURED;
        g->type = (dvr_type)h.type;
        g->point_count = np;
        g->cell_count = nc;
        g->scalar_on_cells = h.has_iblank;
        g->x = in + at, g->y = in + at + e * np, g->z = in + at + 2 * e * np;
        at += dvr_mpi__pad(3 * np * e);
        g->scalar = in + at;
        at += dvr_mpi__pad((h.has_iblank ? nc : np) * e);
        g->cells = in + at;
        g->index_type = DVR_INDEX_INT32;
        at += dvr_mpi__pad((size_t)h.nk * 4);
        g->cell_types = in + at;
        return;
    }
    if (h.kind == DVR_GRID_POLYHEDRAL || h.kind == DVR_GRID_SURFACE) {
        size_t np = (size_t)h.ni;
        g->kind = (dvr_grid_kind)h.kind;
        g->type = (dvr_type)h.type;
        g->point_count = np;
        g->index_type = DVR_INDEX_INT32;
        g->x = in + at, g->y = in + at + e * np, g->z = in + at + 2 * e * np;
        at += dvr_mpi__pad(3 * np * e);
        if (h.kind == DVR_GRID_SURFACE) {
            g->triangle_count = (size_t)h.nj;
            g->triangles = in + at;
            at += dvr_mpi__pad(3 * (size_t)h.nj * 4);
            memcpy(g->color, in + at, sizeof g->color);
            return;
        }
        g->scalar = in + at;
        at += dvr_mpi__pad(np * e);
        g->cell_count = (size_t)h.nj;
        g->face_count = (size_t)h.nk;
        g->internal_face_count = (size_t)h.n4;
        g->face_offsets = in + at;
        at += dvr_mpi__pad(((size_t)h.nk + 1) * 4);
        g->face_points = in + at;
        at += dvr_mpi__pad((size_t)h.n5 * 4);
        g->owner = in + at;
        at += dvr_mpi__pad((size_t)h.nk * 4);
        g->neighbour = in + at;
        return;
    }
    g->kind = (dvr_grid_kind)h.kind;
    g->type = (dvr_type)h.type;
    g->ni = h.ni, g->nj = h.nj, g->nk = h.nk;
    size_t axes = h.kind == DVR_GRID_RECTILINEAR ? 0 : nv;
    g->x = in + at;
    g->y = in + at + e * (axes ? nv : (size_t)h.ni);
    g->z = in + at + e * (axes ? 2 * nv : (size_t)(h.ni + h.nj));
    at += dvr_mpi__pad((axes ? 3 * nv : (size_t)(h.ni + h.nj + h.nk)) * e);
    g->scalar = in + at;
    at += dvr_mpi__pad(nv * e);
    if (h.has_iblank) g->iblank = (const int *)(const void *)(in + at);
}

/* The bounding box of cell (i, j, k); 0 if a corner is not finite. */
static int dvr_mpi__cell_box(const dvr_grid *G, int i, int j, int k, double lo[3], double hi[3])
{
    int finite = 1;
    for (int c = 0; c < 8; c++) {
        double p[3];
        dvr_mpi__point(G, (size_t)(i + (c & 1)), (size_t)(j + (c >> 1 & 1)), (size_t)(k + (c >> 2)), p);
        for (int a = 0; a < 3; a++) {
            finite &= isfinite(p[a]) != 0;
            if (c == 0 || p[a] < lo[a]) lo[a] = p[a];
            if (c == 0 || p[a] > hi[a]) hi[a] = p[a];
        }
    }
    return finite;
}

/* The bounding box of an unstructured cell (its first index at *at, advanced); 0 if not finite. */
static int dvr_mpi__ucell_box(const dvr_grid *g, size_t c, size_t *at, double lo[3], double hi[3])
{
    size_t pts[8];
    int n = dvr_mpi__cell(g, c, at, pts), finite = 1;
    for (int k = 0; k < n; k++) {
        double p[3];
        if (pts[k] >= g->point_count) return 0;
        dvr_mpi__vertex(g, pts[k], p);
        for (int a = 0; a < 3; a++) {
            finite &= isfinite(p[a]) != 0;
            if (k == 0 || p[a] < lo[a]) lo[a] = p[a];
            if (k == 0 || p[a] > hi[a]) hi[a] = p[a];
        }
    }
    return finite;
}

static double *dvr_mpi__poly_boxes(const dvr_grid *g);
static int dvr_mpi__elem_box(const dvr_grid *g, size_t c, size_t *at, const double *pb, double lo[3], double hi[3]);

/* Raises reach[rank] to d for every leaf box that the closed box [lo, hi] touches. */
static void dvr_mpi__reach_leaves(const dvr_mpi_scene *ms, int v, const double lo[3], const double hi[3], double eps,
                                  double *reach)
{
    const dvr_mpi__node *nd = &ms->nodes[v];
    if (nd->rank >= 0) {
        const double *b = ms->boxes + 6 * nd->rank;
        double *u = reach + 6 * nd->rank;
        for (int a = 0; a < 3; a++)
            if (hi[a] < b[a] - eps || lo[a] > b[a + 3] + eps) return;
        for (int a = 0; a < 3; a++) {
            if (lo[a] < u[a]) u[a] = lo[a];
            if (hi[a] > u[a + 3]) u[a + 3] = hi[a];
        }
        return;
    }
    if (lo[nd->axis] <= nd->split + eps) dvr_mpi__reach_leaves(ms, nd->left, lo, hi, eps, reach);
    if (hi[nd->axis] >= nd->split - eps) dvr_mpi__reach_leaves(ms, nd->right, lo, hi, eps, reach);
}

/* The bounds of W(g, leaf) over the subtree of node v, for one grid: w (6 doubles a rank) to wn. */
static void dvr_mpi__wide_nodes(const dvr_mpi_scene *ms, int v, const double *w, double *wn)
{
    const dvr_mpi__node *nd = &ms->nodes[v];
    double *o = wn + 6 * v;
    if (nd->rank >= 0) {
        memcpy(o, w + 6 * nd->rank, 6 * sizeof(double));
        return;
    }
    dvr_mpi__wide_nodes(ms, nd->left, w, wn);
    dvr_mpi__wide_nodes(ms, nd->right, w, wn);
    const double *l = wn + 6 * nd->left, *r = wn + 6 * nd->right;
    for (int a = 0; a < 3; a++) {
        o[a] = l[a] < r[a] ? l[a] : r[a];
        o[a + 3] = l[a + 3] > r[a + 3] ? l[a + 3] : r[a + 3];
    }
}

/* Which cells each rank needs: W(g, R), the bounding box of R's box and of every cell (of every
   grid, holes too) that touches it, the same for every grid g. Where a sight line crosses a face
   of R at P, the value there is interpolated between the nearest polygons before and after P, of
   every grid, as on one node. The nearest one before P lies between P and the entry face of the
   cell C (of some grid) that holds P, so inside C's box, and likewise after: a cell of any grid
   that has such a polygon meets the box of a cell that touches R. (A polygon of a grid whose cell
   lies inside C but outside R, a fine grid within one coarse cell, is one: tests/test_mpi.c
   test_reach.) The boxes touch within DVR_MPI__ROUNDING of the global diagonal, and W grows by
   as much: the renderer places P in float, and a cell that touches R only within that rounding
   (once, on the shuttle-sized set at 1024 x 1024) must come too. */
#define DVR_MPI__ROUNDING 1e-5
static dvr_result dvr_mpi__widen(dvr_mpi_scene *ms, const dvr_grid *grids, size_t n, dvr_error *err)
{
    int P = ms->size, N = 2 * P - 1;
    double *mine = (double *)malloc((size_t)P * 6 * sizeof(double)), *reach = (double *)malloc((size_t)P * 6 * sizeof(double));
    double eps = DVR_MPI__ROUNDING * sqrt(dvr_mpi__diag2(ms->bounds));
    double *w = (double *)malloc((size_t)P * 6 * sizeof(double)), lo[3], hi[3];
    ms->wide = (double *)malloc((n * (size_t)N + 1) * 6 * sizeof(double));
    dvr_result r = mine && reach && w && ms->wide ? DVR_OK
                 : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    r = dvr_mpi__agree(ms->comm, r, "migrate", err);
    for (int q = 0; r == DVR_OK && q < P; q++)           /* empty unions */
        for (int a = 0; a < 3; a++) mine[6 * q + a] = HUGE_VAL, mine[6 * q + a + 3] = -HUGE_VAL;
    if (r == DVR_OK) {
        for (size_t g = 0; r == DVR_OK && g < n; g++) {   /* the cells (a surface has none) */
            const dvr_grid *G = &grids[g];
            if (G->kind == DVR_GRID_SURFACE) continue;
            int pointed = dvr_mpi__pointed(G);
            size_t cells = pointed ? G->cell_count : (size_t)(G->ni - 1) * (size_t)(G->nj - 1) * (size_t)(G->nk - 1);
            size_t at = 0, ci = (size_t)(G->ni - 1), cj = (size_t)(G->nj - 1);
            double *pb = G->kind == DVR_GRID_POLYHEDRAL ? dvr_mpi__poly_boxes(G) : NULL;
            if (G->kind == DVR_GRID_POLYHEDRAL && !pb)
                r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
            for (size_t c = 0; r == DVR_OK && c < cells; c++) {
                int ok = pointed ? dvr_mpi__elem_box(G, c, &at, pb, lo, hi)
                       : dvr_mpi__cell_box(G, (int)(c % ci), (int)(c / ci % cj), (int)(c / (ci * cj)), lo, hi);
                if (ok) dvr_mpi__reach_leaves(ms, 0, lo, hi, eps, mine);
            }
            free(pb);
        }
        r = dvr_mpi__agree(ms->comm, r, "migrate", err);
    }
    if (r == DVR_OK) {
        for (int q = 0; q < P; q++)                       /* maxima of the negated minima */
            for (int a = 0; a < 3; a++) mine[6 * q + a] = -mine[6 * q + a];
        MPI_Allreduce(mine, reach, 6 * P, MPI_DOUBLE, MPI_MAX, ms->comm);
        for (int q = 0; q < P; q++)
            for (int a = 0; a < 3; a++) {
                double lo_u = -reach[6 * q + a], hi_u = reach[6 * q + a + 3], *b = ms->boxes + 6 * q;
                w[6 * q + a] = (lo_u < b[a] ? lo_u : b[a]) - eps;
                w[6 * q + a + 3] = (hi_u > b[a + 3] ? hi_u : b[a + 3]) + eps;
            }
        for (size_t g = 0; g < n; g++) dvr_mpi__wide_nodes(ms, 0, w, ms->wide + 6 * (size_t)N * g);
    }
    free(mine);
    free(reach);
    free(w);
    return r;
}

/* Cell ranges of every local grid for every rank (6 ints each; i0 > i1: none). */
static int *dvr_mpi__ranges(const dvr_mpi_scene *ms, const dvr_grid *grids, size_t n)
{
    int P = ms->size, *range = (int *)malloc(n * (size_t)P * 6 * sizeof(int) + 1);
    for (size_t g = 0; range && g < n; g++) {
        const dvr_grid *G = &grids[g];
        int *rg = range + 6 * (size_t)P * g;
        for (int q = 0; q < P; q++) {
            int *r = rg + 6 * q;
            r[0] = r[1] = r[2] = INT32_MAX;
            r[3] = r[4] = r[5] = -1;
        }
        for (int k = 0; k + 1 < G->nk; k++)
            for (int j = 0; j + 1 < G->nj; j++)
                for (int i = 0; i + 1 < G->ni; i++) {
                    double lo[3], hi[3];
                    if (dvr_mpi__cell_box(G, i, j, k, lo, hi))
                        dvr_mpi__touch(ms, 0, ms->wide + 6 * (size_t)(2 * P - 1) * g, lo, hi, i, j, k, rg);
                }
    }
    return range;
}

/* Ranks whose box W(g, rank) (wn, per node) the box [lo, hi] touches: mask[rank * stride] = 1. */
static void dvr_mpi__touch_mask(const dvr_mpi_scene *ms, int v, const double *wn, const double lo[3],
                                const double hi[3], unsigned char *mask, size_t stride)
{
    const dvr_mpi__node *nd = &ms->nodes[v];
    if (!dvr_mpi__meets(wn + 6 * v, lo, hi)) return;
    if (nd->rank >= 0) {
        mask[(size_t)nd->rank * stride] = 1;
        return;
    }
    dvr_mpi__touch_mask(ms, nd->left, wn, lo, hi, mask, stride);
    dvr_mpi__touch_mask(ms, nd->right, wn, lo, hi, mask, stride);
}

/* The elements of a grid made of points: its cells, or a surface's triangles. */
static size_t dvr_mpi__elems(const dvr_grid *g)
{
    return g->kind == DVR_GRID_SURFACE ? g->triangle_count : g->cell_count;
}

static size_t dvr_mpi__ix(const dvr_grid *g, const void *a, size_t i)
{
    return (size_t)dvr_mpi__index(a, g->index_type, i);
}

/* A polyhedral grid's cell bounding boxes from their faces' points (6 doubles a cell, lo then hi;
   NaN where a point is not finite, so that the cell meets nothing): a new array, NULL if out of
   memory. */
static double *dvr_mpi__poly_boxes(const dvr_grid *g)
{
    double *b = (double *)malloc((g->cell_count + 1) * 6 * sizeof(double));
    for (size_t c = 0; b && c < g->cell_count; c++)
        for (int a = 0; a < 3; a++) b[6 * c + (size_t)a] = HUGE_VAL, b[6 * c + 3 + (size_t)a] = -HUGE_VAL;
    for (size_t f = 0; b && f < g->face_count; f++) {
        size_t cell[2] = { dvr_mpi__ix(g, g->owner, f), f < g->internal_face_count ? dvr_mpi__ix(g, g->neighbour, f)
                                                                                   : (size_t)-1 };
        for (size_t k = dvr_mpi__ix(g, g->face_offsets, f); k < dvr_mpi__ix(g, g->face_offsets, f + 1); k++) {
            double p[3];
            dvr_mpi__vertex(g, dvr_mpi__ix(g, g->face_points, k), p);
            for (int s = 0; s < 2 && cell[s] != (size_t)-1; s++)
                for (int a = 0; a < 3; a++) {
                    double *lo = b + 6 * cell[s] + a, *hi = lo + 3;
                    if (!isfinite(p[a])) *lo = *hi = NAN;
                    if (p[a] < *lo) *lo = p[a];
                    if (p[a] > *hi) *hi = p[a];
                }
        }
    }
    return b;
}

/* The bounding box of element c of a grid made of points (unstructured: its first index at *at,
   advanced; polyhedral: from pb, dvr_mpi__poly_boxes); 0 if it is not drawn on one node (a point
   not finite, a cell's own value not finite). */
static int dvr_mpi__elem_box(const dvr_grid *g, size_t c, size_t *at, const double *pb, double lo[3], double hi[3])
{
    int ok = 1;
    if (g->kind == DVR_GRID_UNSTRUCTURED) ok = dvr_mpi__ucell_box(g, c, at, lo, hi);
    else if (g->kind == DVR_GRID_POLYHEDRAL) {
        memcpy(lo, pb + 6 * c, 3 * sizeof(double));
        memcpy(hi, pb + 6 * c + 3, 3 * sizeof(double));
        for (int a = 0; a < 3; a++) ok &= lo[a] <= hi[a];
    } else
        for (int k = 0; k < 3; k++) {
            double p[3];
            dvr_mpi__vertex(g, dvr_mpi__ix(g, g->triangles, 3 * c + (size_t)k), p);
            for (int a = 0; a < 3; a++) {
                ok &= isfinite(p[a]) != 0;
                if (k == 0 || p[a] < lo[a]) lo[a] = p[a];
                if (k == 0 || p[a] > hi[a]) hi[a] = p[a];
            }
        }
    if (ok && g->kind != DVR_GRID_SURFACE && g->scalar_on_cells && !isfinite(dvr_mpi__real(g->scalar, g->type, c)))
        ok = 0;
    return ok;
}

/* Per rank and element of a grid made of points, whether it goes there (P x elements bytes). */
static unsigned char *dvr_mpi__mask(const dvr_mpi_scene *ms, const dvr_grid *g, const double *wn)
{
    size_t nc = dvr_mpi__elems(g), at = 0;
    unsigned char *m = (unsigned char *)calloc((size_t)ms->size * nc + 1, 1);
    double *pb = g->kind == DVR_GRID_POLYHEDRAL ? dvr_mpi__poly_boxes(g) : NULL;
    if (g->kind == DVR_GRID_POLYHEDRAL && !pb) {
        free(m);
        return NULL;
    }
    for (size_t c = 0; m && c < nc; c++) {
        double lo[3], hi[3];
        if (dvr_mpi__elem_box(g, c, &at, pb, lo, hi)) dvr_mpi__touch_mask(ms, 0, wn, lo, hi, m + c, nc);
    }
    free(pb);
    return m;
}

/* The points of grid g's elements marked in m: used[v] = 1 (point_count bytes). */
static void dvr_mpi__used(const dvr_grid *g, const unsigned char *m, unsigned char *used)
{
    size_t at = 0, pts[8];
    memset(used, 0, g->point_count);
    if (g->kind == DVR_GRID_UNSTRUCTURED)
        for (size_t c = 0; c < g->cell_count; c++) {
            int k = dvr_mpi__cell(g, c, &at, pts);
            while (m[c] && k-- > 0) used[pts[k]] = 1;
        }
    else if (g->kind == DVR_GRID_SURFACE)
        for (size_t c = 0; c < g->triangle_count; c++)
            for (int k = 0; m[c] && k < 3; k++) used[dvr_mpi__ix(g, g->triangles, 3 * c + (size_t)k)] = 1;
    else
        for (size_t f = 0; f < g->face_count; f++) {
            if (!m[dvr_mpi__ix(g, g->owner, f)] && !(f < g->internal_face_count && m[dvr_mpi__ix(g, g->neighbour, f)]))
                continue;
            for (size_t k = dvr_mpi__ix(g, g->face_offsets, f); k < dvr_mpi__ix(g, g->face_offsets, f + 1); k++)
                used[dvr_mpi__ix(g, g->face_points, k)] = 1;
        }
}

/* The cells of polyhedral grid g marked in m as a block (points numbered in their order; faces
   between two cells that travel first, in their order, then the others, each owned by its cell
   that travels; the first point of each face kept, so it is fanned as on one node): its header
   (map: point_count ints, cmap: cell_count ints, used: point_count bytes, scratch), and, if out,
   the block. */
static dvr_mpi__head dvr_mpi__polypack(const dvr_grid *g, const unsigned char *m, int *map, int *cmap,
                                       unsigned char *used, unsigned char *out)
{
    dvr_mpi__head h = { DVR_GRID_POLYHEDRAL, g->type, 0, 0, 0, 0, 0, 0 };
    size_t e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4;
    dvr_mpi__used(g, m, used);
    for (size_t v = 0; v < g->point_count; v++) map[v] = used[v] ? h.ni++ : -1;
    for (size_t c = 0; c < g->cell_count; c++) cmap[c] = m[c] ? h.nj++ : -1;
    for (int pass = 0; pass < 2; pass++)         /* the faces between two of them, then the others */
        for (size_t f = 0; f < g->face_count; f++) {
            int o = cmap[dvr_mpi__ix(g, g->owner, f)];
            int nb = f < g->internal_face_count ? cmap[dvr_mpi__ix(g, g->neighbour, f)] : -1;
            if ((o >= 0 && nb >= 0) != (pass == 0) || (o < 0 && nb < 0)) continue;
            h.nk++;
            h.n4 += pass == 0;
            h.n5 += (int)(dvr_mpi__ix(g, g->face_offsets, f + 1) - dvr_mpi__ix(g, g->face_offsets, f));
        }
    if (!out) return h;
    memcpy(out, &h, sizeof h);
    unsigned char *xyz = out + dvr_mpi__pad(sizeof h), *sc = xyz + dvr_mpi__pad(3 * (size_t)h.ni * e);
    int32_t *off = (int32_t *)(void *)(sc + dvr_mpi__pad((size_t)h.ni * e));
    int32_t *fp = (int32_t *)(void *)((unsigned char *)off + dvr_mpi__pad(((size_t)h.nk + 1) * 4));
    int32_t *own = (int32_t *)(void *)((unsigned char *)fp + dvr_mpi__pad((size_t)h.n5 * 4));
    int32_t *nbr = (int32_t *)(void *)((unsigned char *)own + dvr_mpi__pad((size_t)h.nk * 4));
    const void *ax[3] = { g->x, g->y, g->z };
    for (size_t v = 0; v < g->point_count; v++) {
        if (map[v] < 0) continue;
        for (int a = 0; a < 3; a++)
            memcpy(xyz + e * ((size_t)a * (size_t)h.ni + (size_t)map[v]), (const unsigned char *)ax[a] + e * v, e);
        memcpy(sc + e * (size_t)map[v], (const unsigned char *)g->scalar + e * v, e);
    }
    int nf = 0, np = 0;
    off[0] = 0;
    for (int pass = 0; pass < 2; pass++)
        for (size_t f = 0; f < g->face_count; f++) {
            int o = cmap[dvr_mpi__ix(g, g->owner, f)];
            int nb = f < g->internal_face_count ? cmap[dvr_mpi__ix(g, g->neighbour, f)] : -1;
            if ((o >= 0 && nb >= 0) != (pass == 0) || (o < 0 && nb < 0)) continue;
            for (size_t k = dvr_mpi__ix(g, g->face_offsets, f); k < dvr_mpi__ix(g, g->face_offsets, f + 1); k++)
                fp[np++] = map[dvr_mpi__ix(g, g->face_points, k)];
            own[nf] = o >= 0 ? o : nb;
            if (pass == 0) nbr[nf] = nb;
            off[++nf] = np;
        }
    return h;
}

/* The triangles of surface g marked in m as a block (points numbered in their order): its header
   (used: point_count bytes, map: point_count ints, scratch), and, if out, the block. */
static dvr_mpi__head dvr_mpi__surfpack(const dvr_grid *g, const unsigned char *m, int *map, unsigned char *used,
                                       unsigned char *out)
{
    dvr_mpi__head h = { DVR_GRID_SURFACE, g->type, 0, 0, 0, 0, 0, 0 };
    size_t e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4;
    dvr_mpi__used(g, m, used);
    for (size_t v = 0; v < g->point_count; v++) map[v] = used[v] ? h.ni++ : -1;
    for (size_t c = 0; c < g->triangle_count; c++) h.nj += m[c] != 0;
    if (!out) return h;
    memcpy(out, &h, sizeof h);
    unsigned char *xyz = out + dvr_mpi__pad(sizeof h);
    int32_t *tri = (int32_t *)(void *)(xyz + dvr_mpi__pad(3 * (size_t)h.ni * e));
    const void *ax[3] = { g->x, g->y, g->z };
    for (size_t v = 0; v < g->point_count; v++)
        for (int a = 0; map[v] >= 0 && a < 3; a++)
            memcpy(xyz + e * ((size_t)a * (size_t)h.ni + (size_t)map[v]), (const unsigned char *)ax[a] + e * v, e);
    for (size_t c = 0; c < g->triangle_count; c++)
        for (int k = 0; m[c] && k < 3; k++) *tri++ = map[dvr_mpi__ix(g, g->triangles, 3 * c + (size_t)k)];
    unsigned char *colour = (unsigned char *)tri + (dvr_mpi__pad(3 * (size_t)h.nj * 4) - 3 * (size_t)h.nj * 4);
    memcpy(colour, g->color, sizeof g->color);
    return h;
}

/* Per-cell scalars as the points carry them on one node (dvr.h: the mean of the finite values of
   the cells that use a point, polyhedral: of the cells on either side of each face around it, once
   per face; NaN where there are none), in g's type: a new array, NULL if out of
   memory. A sub-mesh does not hold every cell around its points, so its blocks carry these. */
static void *dvr_mpi__point_means(const dvr_grid *g, const void *scalar)
{
    size_t np = g->point_count, e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, at = 0, pts[8];
    double *sum = (double *)calloc(2 * np + 1, sizeof(double)), *cnt = sum + np;
    void *out = malloc(np * e + 1);
    for (size_t c = 0; g->kind == DVR_GRID_UNSTRUCTURED && sum && out && c < g->cell_count; c++) {
        int n = dvr_mpi__cell(g, c, &at, pts);
        double s = dvr_mpi__real(scalar, g->type, c);
        for (int k = 0; isfinite(s) && k < n; k++) sum[pts[k]] += s, cnt[pts[k]] += 1;
    }
    for (size_t f = 0; g->kind == DVR_GRID_POLYHEDRAL && sum && out && f < g->face_count; f++) {
        size_t cell[2] = { dvr_mpi__ix(g, g->owner, f), f < g->internal_face_count ? dvr_mpi__ix(g, g->neighbour, f)
                                                                                   : (size_t)-1 };
        for (int side = 0; side < 2 && cell[side] != (size_t)-1; side++) {   /* once per face and side */
            double s = dvr_mpi__real(scalar, g->type, cell[side]);
            size_t k0 = dvr_mpi__ix(g, g->face_offsets, f), k1 = dvr_mpi__ix(g, g->face_offsets, f + 1);
            for (size_t k = k0; isfinite(s) && k < k1; k++)
                sum[dvr_mpi__ix(g, g->face_points, k)] += s, cnt[dvr_mpi__ix(g, g->face_points, k)] += 1;
        }
    }
    for (size_t v = 0; sum && out && v < np; v++) {
        double m = cnt[v] > 0 ? sum[v] / cnt[v] : NAN;
        if (e == 8) ((double *)out)[v] = m;
        else ((float *)out)[v] = (float)m;
    }
    if (!sum) free(out);
    free(sum);
    return sum ? out : NULL;
}

/* The cells of unstructured grid g marked in m (cell_count bytes) as a block: its header (map:
   point_count ints, scratch), and, if out, the block itself. */
static dvr_mpi__head dvr_mpi__upack(const dvr_grid *g, const unsigned char *m, int *map, unsigned char *out)
{
    dvr_mpi__head h = { DVR_GRID_UNSTRUCTURED, g->type, 0, 0, 0, g->scalar_on_cells != 0, 0, 0 };
    size_t e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, at = 0, pts[8];
    for (size_t v = 0; v < g->point_count; v++) map[v] = -1;
    for (size_t c = 0; c < g->cell_count; c++) {
        int n = dvr_mpi__cell(g, c, &at, pts);
        if (!m[c]) continue;
        h.nj++;
        h.nk += n;
        for (int k = 0; k < n; k++) map[pts[k]] = 0;
    }
    for (size_t v = 0; v < g->point_count; v++)  /* numbered in their order: a quadrilateral face is */
        if (map[v] == 0) map[v] = ++h.ni;        /* split through its smallest index, as on one node */
    for (size_t v = 0; v < g->point_count; v++) map[v] -= map[v] > 0;
    if (!out) return h;
    memcpy(out, &h, sizeof h);
    unsigned char *xyz = out + dvr_mpi__pad(sizeof h), *sc = xyz + dvr_mpi__pad(3 * (size_t)h.ni * e);
    int32_t *cells = (int32_t *)(void *)(sc + dvr_mpi__pad((size_t)(h.has_iblank ? h.nj : h.ni) * e));
    unsigned char *types = (unsigned char *)cells + dvr_mpi__pad((size_t)h.nk * 4);
    const void *ax[3] = { g->x, g->y, g->z };
    for (size_t v = 0; v < g->point_count; v++) {
        if (map[v] < 0) continue;
        for (int a = 0; a < 3; a++)
            memcpy(xyz + e * ((size_t)a * (size_t)h.ni + (size_t)map[v]), (const unsigned char *)ax[a] + e * v, e);
        if (!h.has_iblank) memcpy(sc + e * (size_t)map[v], (const unsigned char *)g->scalar + e * v, e);
    }
    at = 0;
    for (size_t c = 0, oc = 0; c < g->cell_count; c++) {
        int n = dvr_mpi__cell(g, c, &at, pts);
        if (!m[c]) continue;
        for (int k = 0; k < n; k++) *cells++ = map[pts[k]];
        types[oc] = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA;
        if (h.has_iblank) memcpy(sc + e * oc, (const unsigned char *)g->scalar + e * c, e);
        oc++;
    }
    return h;
}

/* The elements of a grid made of points marked in m as a block (dvr_mpi__upack, _polypack,
   _surfpack; map: point_count ints, cmap: cell_count ints, used: point_count bytes). */
static dvr_mpi__head dvr_mpi__ppack(const dvr_grid *g, const unsigned char *m, int *map, int *cmap,
                                    unsigned char *used, unsigned char *out)
{
    if (g->kind == DVR_GRID_POLYHEDRAL) return dvr_mpi__polypack(g, m, map, cmap, used, out);
    if (g->kind == DVR_GRID_SURFACE) return dvr_mpi__surfpack(g, m, map, used, out);
    return dvr_mpi__upack(g, m, map, out);
}

/* Every local grid's sub-blocks to the ranks whose boxes they touch; the received ones become this
   rank's grids. */
static dvr_result dvr_mpi__migrate(dvr_mpi_scene *ms, const dvr_grid *grids, size_t n, dvr_error *err)
{
    int P = ms->size;
    int *range = dvr_mpi__ranges(ms, grids, n), *scount = (int *)calloc((size_t)P, sizeof(int));
    int *rcount = (int *)calloc((size_t)P, sizeof(int)), *soff = (int *)calloc((size_t)P, sizeof(int));
    int *roff = (int *)calloc((size_t)P, sizeof(int));
    size_t *bytes = (size_t *)calloc((size_t)P, sizeof(size_t));
    unsigned char *send = NULL;
    ms->range = range;
    ms->local = (dvr_grid *)malloc((n + 1) * sizeof(dvr_grid));
    if (ms->local && n) memcpy(ms->local, grids, n * sizeof(dvr_grid));
    ms->local_count = n;
    ms->mask = (unsigned char **)calloc(n + 1, sizeof *ms->mask);
    size_t most = 0, cells = 0;                  /* the most points of a grid made of points, cells of a */
    for (size_t g = 0; g < n; g++) {             /* polyhedral grid */
        if (dvr_mpi__pointed(&grids[g]) && grids[g].point_count > most) most = grids[g].point_count;
        if (grids[g].kind == DVR_GRID_POLYHEDRAL && grids[g].cell_count > cells) cells = grids[g].cell_count;
    }
    int *map = (int *)malloc((most + cells + 1) * sizeof(int));
    unsigned char *used = (unsigned char *)malloc(most + 1);
    dvr_grid *travel = (dvr_grid *)malloc((n + 1) * sizeof(dvr_grid));  /* as they travel: cell scalars */
    if (travel && n) memcpy(travel, grids, n * sizeof(dvr_grid));           /* as point means */
    int ok = range && scount && rcount && soff && roff && bytes && ms->local && ms->mask && map && used && travel
             && !dvr_mpi__inject(ms->rank, "migrate");
    for (size_t g = 0; ok && g < n; g++)
        if (dvr_mpi__pointed(&grids[g]) && grids[g].kind != DVR_GRID_SURFACE && grids[g].scalar_on_cells) {
            travel[g].scalar_on_cells = 0;
            ok = (travel[g].scalar = dvr_mpi__point_means(&grids[g], grids[g].scalar)) != NULL;
        }
    for (size_t g = 0; ok && g < n; g++)
        if (dvr_mpi__pointed(&grids[g]))
            ok = (ms->mask[g] = dvr_mpi__mask(ms, &grids[g], ms->wide + 6 * (size_t)(2 * P - 1) * g)) != NULL;
    dvr_result r = ok ? DVR_OK : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    for (size_t g = 0; r == DVR_OK && g < n; g++)
        for (int q = 0; q < P; q++) {
            const int *c = range + 6 * ((size_t)P * g + (size_t)q);
            if (ms->mask[g]) {
                dvr_mpi__head h = dvr_mpi__ppack(&travel[g], ms->mask[g] + (size_t)q * dvr_mpi__elems(&grids[g]), map,
                                                 map + most, used, NULL);
                if (h.nj) bytes[q] += dvr_mpi__block_bytes(&h);
                if (q == ms->rank) ms->stats.cells_kept += (uint64_t)h.nj;
                else ms->stats.cells_sent += (uint64_t)h.nj;
                continue;
            }
            if (c[0] > c[3]) continue;
            dvr_mpi__head h = { grids[g].kind, grids[g].type, c[3] - c[0] + 2, c[4] - c[1] + 2, c[5] - c[2] + 2,
                                grids[g].iblank != NULL, 0, 0 };
            bytes[q] += dvr_mpi__block_bytes(&h);
            uint64_t cells = (uint64_t)(c[3] - c[0] + 1) * (uint64_t)(c[4] - c[1] + 1) * (uint64_t)(c[5] - c[2] + 1);
            if (q == ms->rank) ms->stats.cells_kept += cells;
            else ms->stats.cells_sent += cells;
        }
    size_t total = 0;
    for (int q = 0; r == DVR_OK && q < P; q++) {
        if (bytes[q] > (size_t)INT32_MAX || total > (size_t)INT32_MAX - bytes[q])
            r = dvr_mpi__fail(err, DVR_ERROR_LIMIT, "mpi: more than 2 GiB of blocks for one exchange");
        else soff[q] = (int)total, scount[q] = (int)bytes[q], total += bytes[q];
    }
    if (r == DVR_OK && !(send = (unsigned char *)malloc(total + 1)))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    for (int q = 0; r == DVR_OK && q < P; q++) {
        size_t at = (size_t)soff[q];
        for (size_t g = 0; g < n; g++) {
            const int *c = range + 6 * ((size_t)P * g + (size_t)q);
            if (ms->mask[g]) {
                const unsigned char *m = ms->mask[g] + (size_t)q * dvr_mpi__elems(&grids[g]);
                dvr_mpi__head h = dvr_mpi__ppack(&travel[g], m, map, map + most, used, NULL);
                if (!h.nj) continue;
                dvr_mpi__ppack(&travel[g], m, map, map + most, used, send + at);
                at += dvr_mpi__block_bytes(&h);
            } else if (c[0] <= c[3]) at += dvr_mpi__pack(&grids[g], c, send + at);
        }
    }
    r = dvr_mpi__agree(ms->comm, r, "migrate", err);
    if (r == DVR_OK) {
        MPI_Alltoall(scount, 1, MPI_INT, rcount, 1, MPI_INT, ms->comm);
        long long in = 0;
        for (int q = 0; q < P; q++) roff[q] = (int)in, in += rcount[q];
        if (in > INT32_MAX) r = dvr_mpi__fail(err, DVR_ERROR_LIMIT, "mpi: more than 2 GiB of blocks to receive");
        else if (!(ms->storage = (unsigned char *)malloc((size_t)in + 8)))
            r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
        r = dvr_mpi__agree(ms->comm, r, "migrate", err);
        if (r == DVR_OK) {
            MPI_Alltoallv(send, scount, soff, MPI_BYTE, ms->storage, rcount, roff, MPI_BYTE, ms->comm);
            ms->stats.bytes_sent = total - (size_t)scount[ms->rank];
            ms->stats.bytes_received = (size_t)(in - rcount[ms->rank]);
            size_t count = 0;
            for (size_t at = 0; at < (size_t)in; count++) {
                dvr_mpi__head h;
                memcpy(&h, ms->storage + at, sizeof h);
                at += dvr_mpi__block_bytes(&h);
            }
            ms->grids = (dvr_grid *)calloc(count + 1, sizeof(dvr_grid));
            if (!ms->grids) r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
            for (size_t at = 0; ms->grids && at < (size_t)in; ms->grid_count++) {
                dvr_mpi__unpack(ms->storage + at, &ms->grids[ms->grid_count]);
                dvr_mpi__head h;
                memcpy(&h, ms->storage + at, sizeof h);
                at += dvr_mpi__block_bytes(&h);
            }
        }
    }
    free(scount);
    free(rcount);
    free(soff);
    free(roff);
    free(bytes);
    free(send);
    free(map);
    free(used);
    for (size_t g = 0; travel && g < n; g++)
        if (travel[g].scalar != grids[g].scalar) free((void *)(uintptr_t)travel[g].scalar);
    free(travel);
    return r;
}

DVR_MPI_DEF void dvr_mpi_scene_destroy(dvr_mpi_scene *ms)
{
    if (!ms) return;
    dvr_scene_destroy(ms->scene);
    free(ms->nodes);
    free(ms->boxes);
    free(ms->wide);
    free(ms->grids);
    free(ms->storage);
    for (size_t g = 0; ms->mask && g < ms->local_count; g++) free(ms->mask[g]);
    free(ms->mask);
    free(ms->local);
    free(ms->range);
    free(ms->cost);
    free(ms);
}

static dvr_result dvr_mpi__build(dvr_mpi_scene *ms, const dvr_grid *grids, size_t n, const dvr_mpi_scene *old,
                                 const double *cost, dvr_error *err);

DVR_MPI_DEF dvr_result dvr_mpi_scene_create(MPI_Comm comm, const dvr_grid *grids, size_t grid_count,
                                            const dvr_scene_desc *desc, dvr_mpi_scene **out, dvr_error *err)
{
    dvr_result r = DVR_OK;
    if (!out) r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: out is NULL");
    else *out = NULL;
    if (r == DVR_OK && grid_count && !grids) r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: grids is NULL");
    if (r == DVR_OK && grid_count) {         /* each grid checked as dvr_scene_create checks it */
        dvr_scene_desc d;
        memset(&d, 0, sizeof d);
        d.grids = grids;
        d.grid_count = grid_count;
        d.kdtree_leaf_size = -1;
        dvr_scene *probe = NULL;
        r = dvr_scene_create(&d, &probe, err);
        dvr_scene_destroy(probe);
    }
    dvr_mpi_scene *ms = r == DVR_OK ? (dvr_mpi_scene *)calloc(1, sizeof *ms) : NULL;
    if (r == DVR_OK && !ms) r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    r = dvr_mpi__agree(comm, r, "grids", err);
    if (r != DVR_OK) {
        free(ms);
        return r;
    }
    ms->comm = comm;
    MPI_Comm_rank(comm, &ms->rank);
    MPI_Comm_size(comm, &ms->size);
    if (desc) ms->desc = *desc;
    ms->desc.grids = NULL;
    ms->desc.grid_count = 0;
    r = dvr_mpi__build(ms, grids, grid_count, NULL, NULL, err);
    if (r != DVR_OK) {
        dvr_mpi_scene_destroy(ms);
        return r;
    }
    *out = ms;
    return DVR_OK;
}

/* Steps 1 to 3 and the ranks' scenes, into ms (comm, rank, size and desc set): weighted by points,
   or (rebalancing) by the cost per rank in the boxes of old. */
static dvr_result dvr_mpi__build(dvr_mpi_scene *ms, const dvr_grid *grids, size_t n, const dvr_mpi_scene *old,
                                 const double *cost, dvr_error *err)
{
    double t0 = dvr_mpi__now();
    dvr_result r = dvr_mpi__decompose(ms, grids, n, old, cost, err);
    double t1 = dvr_mpi__now();
    if (r == DVR_OK) r = dvr_mpi__widen(ms, grids, n, err);
    if (r == DVR_OK) r = dvr_mpi__migrate(ms, grids, n, err);
    double t2 = dvr_mpi__now();
    if (r == DVR_OK && !(ms->cost = (double *)calloc((size_t)ms->size, sizeof(double))))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    if (r == DVR_OK && dvr_mpi__inject(ms->rank, "scene"))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    if (r == DVR_OK && ms->grid_count) {
        dvr_scene_desc d = ms->desc;
        d.grids = ms->grids;
        d.grid_count = ms->grid_count;
        d.no_models = 1;                     /* no previews here; the tree is used by every render */
        d.hierarchy = DVR_HIERARCHY_AT_CREATE;
        r = dvr_scene_create(&d, &ms->scene, err);
    }
    r = dvr_mpi__agree(ms->comm, r, "scene", err);
    if (r != DVR_OK) return r;
    memcpy(ms->stats.box, ms->boxes + 6 * ms->rank, sizeof ms->stats.box);
    ms->stats.seconds_decompose = t1 - t0;
    ms->stats.seconds_migrate = t2 - t1;
    ms->stats.seconds_scene = dvr_mpi__now() - t2;
    return DVR_OK;
}

DVR_MPI_DEF dvr_result dvr_mpi_rebalance(dvr_mpi_scene *ms, const double *cost, dvr_mpi_stats *stats, dvr_error *err)
{
    if (!ms) return dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: scene is NULL");
    double t0 = dvr_mpi__now();
    dvr_mpi_scene *fresh = (dvr_mpi_scene *)calloc(1, sizeof *fresh);
    dvr_result r = fresh && !dvr_mpi__inject(ms->rank, "rebalance") ? DVR_OK
                 : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    for (int q = 0; r == DVR_OK && cost && q < ms->size; q++)
        if (!(cost[q] >= 0) || !isfinite(cost[q]))
            r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: a rank's cost is negative or not finite");
    unsigned long long h = cost ? dvr_mpi__mix(UINT64_C(14695981039346656037), cost, (size_t)ms->size * sizeof *cost)
                         : 0, lo = 0, hi = 0;
    MPI_Allreduce(&h, &lo, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, ms->comm);
    MPI_Allreduce(&h, &hi, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, ms->comm);
    if (r == DVR_OK && lo != hi)
        r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: the ranks were given different costs (or NULL on some)");
    r = dvr_mpi__agree(ms->comm, r, "rebalance", err);
    if (r == DVR_OK) {
        fresh->comm = ms->comm;
        fresh->rank = ms->rank;
        fresh->size = ms->size;
        fresh->desc = ms->desc;
        fresh->compositing = ms->compositing;
        fresh->rebalance_at = ms->rebalance_at;   /* its cost: zeros until it renders */
        fresh->has_drawn = ms->has_drawn;
        memcpy(fresh->drawn, ms->drawn, sizeof fresh->drawn);
        fresh->stats.rebalances = ms->stats.rebalances + 1;
        r = dvr_mpi__build(fresh, ms->local, ms->local_count, ms, cost ? cost : ms->cost, err);
    }
    if (r == DVR_OK) {                       /* the new state in place; the old one freed */
        dvr_mpi_scene old = *ms;
        *ms = *fresh;
        *fresh = old;
        ms->stats.seconds_rebalance = dvr_mpi__now() - t0;
    }
    dvr_mpi_scene_destroy(fresh);
    if (stats) *stats = ms->stats;
    return r;
}

DVR_MPI_DEF void dvr_mpi_set_rebalance(dvr_mpi_scene *ms, double threshold)
{
    if (ms) ms->rebalance_at = threshold > 0 && isfinite(threshold) ? threshold : 0;
}

/* The scalars of sub-block c of grid g, packed at out; returns their bytes. */
static size_t dvr_mpi__pack_scalars(const dvr_grid *g, const void *scalar, const int *c, unsigned char *out)
{
    size_t e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, at = 0;
    for (int k = c[2]; k <= c[5] + 1; k++)
        for (int j = c[1]; j <= c[4] + 1; j++)
            for (int i = c[0]; i <= c[3] + 1; i++, at += e)
                memcpy(out + at, (const unsigned char *)scalar + e * dvr_mpi__at(g, (size_t)i, (size_t)j, (size_t)k), e);
    return at;
}

/* The point scalars of grid g's elements marked in m, as their block holds them (in the order of
   the points' indices, as dvr_mpi__ppack numbers them), at out unless NULL; returns their bytes
   (none for a surface). used: point_count bytes of scratch. */
static size_t dvr_mpi__upack_scalars(const dvr_grid *g, const void *scalar, const unsigned char *m,
                                     unsigned char *used, unsigned char *out)
{
    size_t e = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, n = 0;
    const unsigned char *s = (const unsigned char *)scalar;
    if (g->kind == DVR_GRID_SURFACE) return 0;
    dvr_mpi__used(g, m, used);
    for (size_t v = 0; v < g->point_count; v++)
        if (used[v]) {
            if (out) memcpy(out + e * n, s + e * v, e);
            n++;
        }
    return n * e;
}

DVR_MPI_DEF dvr_result dvr_mpi_update_scalars(dvr_mpi_scene *ms, const void *const *scalars, dvr_mpi_stats *stats,
                                              dvr_error *err)
{
    if (!ms) return dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: scene is NULL");
    int P = ms->size;
    int *scount = (int *)calloc((size_t)P, sizeof(int)), *rcount = (int *)calloc((size_t)P, sizeof(int));
    int *soff = (int *)calloc((size_t)P, sizeof(int)), *roff = (int *)calloc((size_t)P, sizeof(int));
    size_t total = 0, in = 0, most = 0;
    for (size_t g = 0; g < ms->local_count; g++)
        if (dvr_mpi__pointed(&ms->local[g]) && ms->local[g].point_count > most) most = ms->local[g].point_count;
    unsigned char *used = (unsigned char *)malloc(most + 1);
    void **means = (void **)calloc(ms->local_count + 1, sizeof(void *));
    dvr_result r = scount && rcount && soff && roff && used && means && !dvr_mpi__inject(ms->rank, "update") ? DVR_OK
                 : dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    for (int q = 0; r == DVR_OK && q < P; q++) {          /* the bytes per rank, as migrated */
        size_t b = 0;
        for (size_t g = 0; g < ms->local_count; g++) {
            const int *c = ms->range + 6 * ((size_t)P * g + (size_t)q);
            dvr_grid G = ms->local[g];
            G.scalar_on_cells = 0;               /* cell scalars travel as point means */
            if (ms->mask[g])
                b += dvr_mpi__upack_scalars(&G, G.scalar, ms->mask[g] + (size_t)q * dvr_mpi__elems(&G), used, NULL);
            else if (c[0] <= c[3])
                b += (size_t)(c[3] - c[0] + 2) * (size_t)(c[4] - c[1] + 2) * (size_t)(c[5] - c[2] + 2)
                     * (ms->local[g].type == DVR_TYPE_FLOAT64 ? 8 : 4);
        }
        if (b > (size_t)INT32_MAX - total) r = dvr_mpi__fail(err, DVR_ERROR_LIMIT, "mpi: over 2 GiB of scalars");
        else soff[q] = (int)total, scount[q] = (int)b, total += b;
    }
    unsigned char *send = r == DVR_OK ? (unsigned char *)malloc(total + 1) : NULL, *recv = NULL;
    if (r == DVR_OK && !send) r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    for (int q = 0; r == DVR_OK && q < P; q++) {
        size_t at = (size_t)soff[q];
        for (size_t g = 0; g < ms->local_count; g++) {
            const int *c = ms->range + 6 * ((size_t)P * g + (size_t)q);
            const void *sc = scalars && scalars[g] ? scalars[g] : ms->local[g].scalar;
            dvr_grid G = ms->local[g];
            if (ms->mask[g] && G.kind != DVR_GRID_SURFACE && G.scalar_on_cells) {   /* as they travelled: */
                if (q == 0 && !(means[g] = dvr_mpi__point_means(&G, sc))) {
                    r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
                    break;
                }
                G.scalar_on_cells = 0;           /* point means */
                sc = means[g];
            }
            if (ms->mask[g])
                at += dvr_mpi__upack_scalars(&G, sc, ms->mask[g] + (size_t)q * dvr_mpi__elems(&G), used, send + at);
            else if (c[0] <= c[3]) at += dvr_mpi__pack_scalars(&ms->local[g], sc, c, send + at);
        }
    }
    r = dvr_mpi__agree(ms->comm, r, "update", err);
    if (r == DVR_OK) {
        MPI_Alltoall(scount, 1, MPI_INT, rcount, 1, MPI_INT, ms->comm);
        for (int q = 0; q < P; q++) roff[q] = (int)in, in += (size_t)rcount[q];
        if (!(recv = (unsigned char *)malloc(in + 1))) r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
        r = dvr_mpi__agree(ms->comm, r, "update", err);
    }
    if (r == DVR_OK) {
        MPI_Alltoallv(send, scount, soff, MPI_BYTE, recv, rcount, roff, MPI_BYTE, ms->comm);
        size_t at = 0;                           /* the blocks arrive in the order they first did */
        for (size_t i = 0; i < ms->grid_count; i++) {
            const dvr_grid *g = &ms->grids[i];
            size_t b = (!dvr_mpi__pointed(g) ? (size_t)g->ni * g->nj * g->nk : g->kind == DVR_GRID_SURFACE ? 0
                        : g->point_count) * (g->type == DVR_TYPE_FLOAT64 ? 8 : 4);
            if (b) memcpy((void *)(uintptr_t)g->scalar, recv + at, b);
            at += b;
            if (r == DVR_OK && g->kind != DVR_GRID_SURFACE) r = dvr_scene_update_scalars(ms->scene, i, NULL, err);
        }
        ms->stats.bytes_sent = total - (size_t)scount[ms->rank];
        ms->stats.bytes_received = in - (size_t)rcount[ms->rank];
        r = dvr_mpi__agree(ms->comm, r, "update", err);
    }
    for (size_t g = 0; r == DVR_OK && scalars && g < ms->local_count; g++)
        if (scalars[g]) ms->local[g].scalar = scalars[g];
    free(scount);
    free(rcount);
    free(soff);
    free(roff);
    free(send);
    free(recv);
    free(used);
    for (size_t g = 0; means && g < ms->local_count; g++) free(means[g]);
    free(means);
    if (stats) *stats = ms->stats;
    return r;
}

DVR_MPI_DEF dvr_result dvr_mpi_scene_create_f(MPI_Fint comm, const dvr_grid *grids, size_t grid_count,
                                              const dvr_scene_desc *desc, dvr_mpi_scene **out, dvr_error *err)
{
    return dvr_mpi_scene_create(MPI_Comm_f2c(comm), grids, grid_count, desc, out, err);
}

/* ---- 4, 5: render, composite -------------------------------------------- */

/* The ranks front to back for the view: at a split, the child on the eye's side first. */
static void dvr_mpi__order(const dvr_mpi_scene *ms, int v, const double eye[3], const double dir[3], int ortho,
                           int *order, int *n)
{
    const dvr_mpi__node *nd = &ms->nodes[v];
    if (nd->rank >= 0) {
        order[(*n)++] = nd->rank;
        return;
    }
    int left_first = ortho ? dir[nd->axis] > 0 : eye[nd->axis] < nd->split;
    dvr_mpi__order(ms, left_first ? nd->left : nd->right, eye, dir, ortho, order, n);
    dvr_mpi__order(ms, left_first ? nd->right : nd->left, eye, dir, ortho, order, n);
}

/* The eye (perspective) and the viewing direction in world coordinates, as dvr.h places them: the
   view box's centre moved to the origin, rotated about X, then Y, then Z, the eye at (0, 0,
   eye_distance) after the translation, looking down -z. */
static void dvr_mpi__eye(const dvr_view *v, const double box[6], double eye[3], double dir[3])
{
    const double deg = 3.14159265358979323846 / 180.0;
    double cx = cos(v->rotate[0] * deg), sx = sin(v->rotate[0] * deg), cy = cos(v->rotate[1] * deg);
    double sy = sin(v->rotate[1] * deg), cz = cos(v->rotate[2] * deg), sz = sin(v->rotate[2] * deg);
    double R[9] = { cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx, sz * cy, sz * sy * sx + cz * cx,
                    sz * sy * cx - cz * sx, -sy, cy * sx, cy * cx };
    double d = 0, c[3];
    for (int i = 0; i < 3; i++) {
        c[i] = 0.5 * (box[i] + box[i + 3]);
        d += (box[i + 3] - box[i]) * (box[i + 3] - box[i]);
    }
    double eo = v->eye_distance > 0 ? v->eye_distance : 2.0 * sqrt(d), A = eo - v->translate[2];
    for (int i = 0; i < 3; i++) {
        eye[i] = c[i] - R[i] * v->translate[0] - R[3 + i] * v->translate[1] + R[6 + i] * A;
        dir[i] = -R[6 + i];
    }
}

/* This rank's render description: the view framed on the global Vbb (vbb, out), its box as the
   restrict box, no early termination unless asked. Returns 1 if the box holds nothing to draw. */
static int dvr_mpi__part_desc(const dvr_mpi_scene *ms, const dvr_render_desc *desc, dvr_render_desc *out,
                              double vbb[6])
{
    dvr_render_desc rd = *desc;
    const double *box = ms->boxes + 6 * ms->rank;
    memcpy(vbb, ms->bounds, 6 * sizeof(double));
    int empty = ms->scene == NULL;
    for (int a = 0; a < 3; a++) {
        if (desc->view.has_restrict_box) {
            if (desc->view.restrict_box[a] > vbb[a]) vbb[a] = desc->view.restrict_box[a];
            if (desc->view.restrict_box[a + 3] < vbb[a + 3]) vbb[a + 3] = desc->view.restrict_box[a + 3];
        }
    }
    rd.view.has_view_box = 1;
    memcpy(rd.view.view_box, vbb, 6 * sizeof(double));
    rd.view.has_restrict_box = 1;
    for (int a = 0; a < 3; a++) {
        rd.view.restrict_box[a] = box[a] > vbb[a] ? box[a] : vbb[a];
        rd.view.restrict_box[a + 3] = box[a + 3] < vbb[a + 3] ? box[a + 3] : vbb[a + 3];
        if (!(rd.view.restrict_box[a] < rd.view.restrict_box[a + 3])) empty = 1;
    }
    if (!empty) {                            /* the restrict box must meet this rank's scene */
        dvr_scene_info in;
        dvr_scene_get_info(ms->scene, &in);
        for (int a = 0; a < 3; a++)
            if (!((rd.view.restrict_box[a] > in.bounds[a] ? rd.view.restrict_box[a] : in.bounds[a])
                  < (rd.view.restrict_box[a + 3] < in.bounds[a + 3] ? rd.view.restrict_box[a + 3] : in.bounds[a + 3])))
                empty = 1;
    }
    if (rd.transparency_epsilon == 0) rd.transparency_epsilon = -1;
    *out = rd;
    return empty;
}

/* Step 5, direct send: the image is cut into one band of rows per rank; every rank sends each band
   the part of its rectangle of non-empty pixels that falls in it, composites its own band from all
   the ranks' parts front to back in the tree's order for the view, and the bands are gathered to
   the root. A rank sends at most its rectangle and its band: under two image sizes in all. */
static int dvr_mpi__band(int q, int P, int H) { return (int)((long long)H * q / P); }   /* first row */

static dvr_result dvr_mpi__composite(dvr_mpi_scene *ms, const float *mine, const int wh[2], int root,
                                     const dvr_render_desc *desc, const double vbb[6], dvr_image *image,
                                     dvr_result r, dvr_error *err)
{
    int P = ms->size, W = wh[0], H = wh[1], me = ms->rank;
    int rect[4] = { W, H, -1, -1 };              /* x0, y0, x1, y1 (inclusive) */
    for (size_t p = 0; r == DVR_OK && p < (size_t)W * (size_t)H; p++) {
        const float *c = mine + 4 * p;
        if (c[0] == 0 && c[1] == 0 && c[2] == 0 && c[3] == 0) continue;
        int x = (int)(p % (size_t)W), y = (int)(p / (size_t)W);
        if (x < rect[0]) rect[0] = x;
        if (y < rect[1]) rect[1] = y;
        if (x > rect[2]) rect[2] = x;
        if (y > rect[3]) rect[3] = y;
    }
    if (r == DVR_OK && 4LL * W * H > INT32_MAX)
        r = dvr_mpi__fail(err, DVR_ERROR_LIMIT, "mpi: an image of over 2^31 floats is not composited in this version");
    int *rects = (int *)malloc((size_t)P * 4 * sizeof(int)), *order = (int *)malloc((size_t)P * sizeof(int));
    int *sc = (int *)calloc((size_t)P, sizeof(int)), *so = (int *)calloc((size_t)P, sizeof(int));
    int *rc = (int *)calloc((size_t)P, sizeof(int)), *ro = (int *)calloc((size_t)P, sizeof(int));
    if (r == DVR_OK && (!rects || !order || !sc || !so || !rc || !ro || dvr_mpi__inject(me, "composite")))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    r = dvr_mpi__agree(ms->comm, r, "composite", err);
    float *send = NULL, *recv = NULL, *band = NULL, *all = NULL;
    if (r == DVR_OK) {
        MPI_Allgather(rect, 4, MPI_INT, rects, 4, MPI_INT, ms->comm);
        long long st = 0, rt = 0;                /* floats: each rectangle's rows in each band */
        for (int q = 0; q < P; q++) {
            int y0 = dvr_mpi__band(q, P, H), y1 = dvr_mpi__band(q + 1, P, H) - 1;
            int a = rect[1] > y0 ? rect[1] : y0, b = rect[3] < y1 ? rect[3] : y1;
            so[q] = (int)st, sc[q] = b >= a ? 4 * (rect[2] - rect[0] + 1) * (b - a + 1) : 0, st += sc[q];
            const int *t = rects + 4 * q;
            int my0 = dvr_mpi__band(me, P, H), my1 = dvr_mpi__band(me + 1, P, H) - 1;
            a = t[1] > my0 ? t[1] : my0, b = t[3] < my1 ? t[3] : my1;
            ro[q] = (int)rt, rc[q] = b >= a ? 4 * (t[2] - t[0] + 1) * (b - a + 1) : 0, rt += rc[q];
        }
        int bh = dvr_mpi__band(me + 1, P, H) - dvr_mpi__band(me, P, H);
        send = (float *)malloc((size_t)st * sizeof(float) + 16);
        recv = (float *)malloc((size_t)rt * sizeof(float) + 16);
        band = (float *)calloc((size_t)4 * (size_t)W * (size_t)bh + 4, sizeof(float));
        if (st > INT32_MAX || rt > INT32_MAX || !send || !recv || !band)
            r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory for the compositing");
        for (int q = 0; r == DVR_OK && q < P; q++)   /* my rectangle, cut at the bands */
            for (int y = rect[1], at = so[q]; sc[q] && y <= rect[3]; y++)
                if (y >= dvr_mpi__band(q, P, H) && y < dvr_mpi__band(q + 1, P, H)) {
                    memcpy(send + at, mine + 4 * ((size_t)y * (size_t)W + (size_t)rect[0]),
                           4 * (size_t)(rect[2] - rect[0] + 1) * sizeof(float));
                    at += 4 * (rect[2] - rect[0] + 1);
                }
        r = dvr_mpi__agree(ms->comm, r, "composite", err);
        if (r == DVR_OK) {
            MPI_Alltoallv(send, sc, so, MPI_FLOAT, recv, rc, ro, MPI_FLOAT, ms->comm);
            ms->stats.composite_bytes_sent = (size_t)(st - sc[me]) * sizeof(float);
            double eye[3], dir[3];
            int n = 0, y0 = dvr_mpi__band(me, P, H);
            dvr_mpi__eye(&desc->view, vbb, eye, dir);
            dvr_mpi__order(ms, 0, eye, dir, desc->view.projection == DVR_PROJECTION_ORTHOGRAPHIC, order, &n);
            for (int o = 0; o < n; o++) {        /* front to back: C += T c, T *= 1 - a */
                int q = order[o];
                const int *t = rects + 4 * q;
                int a = t[1] > y0 ? t[1] : y0, w = t[2] - t[0] + 1;
                for (int k = 0; k < rc[q] / 4; k++) {
                    int y = a + k / w, x = t[0] + k % w;
                    const float *c = recv + ro[q] + 4 * k;
                    float *d = band + 4 * ((size_t)(y - y0) * (size_t)W + (size_t)x), tr = 1 - d[3];
                    for (int m = 0; m < 4; m++) d[m] += tr * c[m];
                }
            }
            for (int q = 0; q < P; q++) {        /* the bands to the root */
                rc[q] = 4 * W * (dvr_mpi__band(q + 1, P, H) - dvr_mpi__band(q, P, H));
                ro[q] = 4 * W * dvr_mpi__band(q, P, H);
            }
            all = me == root ? image->rgba : NULL;
            MPI_Gatherv(band, 4 * W * bh, MPI_FLOAT, all, rc, ro, MPI_FLOAT, root, ms->comm);
            if (me != root) ms->stats.composite_bytes_sent += (size_t)(4 * W * bh) * sizeof(float);
        }
    }
    free(send);
    free(recv);
    free(band);
    free(rects);
    free(order);
    free(sc);
    free(so);
    free(rc);
    free(ro);
    return r;
}

/* Step 5, binary swap along the k-d tree (the default). Every rank holds rows of the image: at a
   leaf all of them, its own render. At each node, bottom up, the ranks of its two children pair
   up: each child's composite is spread over its ranks as disjoint runs of rows that together
   cover the image, and dvr_mpi__merge_rows cuts every rank's run into the part it keeps, so that
   the kept parts of the node's ranks again cover the image once. A rank sends the rest of its run
   to the ranks of the other child that keep it, and composites what it receives from them over or
   under its own rows (the child on the eye's side of the split plane in front). A node of k and m
   ranks (k != m when the rank count is no power of two) is handled by the same cut, so any rank
   count works. Since a rank's run only shrinks, it sends at most its own rows once in all, and its
   last run to the root: one image size at most, less the empty pixels (each message carries only
   the bounding rectangle of the non-empty pixels in the rows it covers). */

/* a: the runs of rows [a[2i], a[2i+1]) of the k ranks of one child (disjoint, covering [0, H),
   some empty); b: the m runs of the other. Writes the run each rank keeps (inside its own) to oa,
   ob, so that the kept runs cover [0, H) once. A sweep down the rows: at each row, of the two
   ranks whose runs hold it, one that has kept nothing yet takes the rows from there, about H /
   (k + m) of them, to the end of its run at most, and further (to the end of either run) when the
   other rank has already kept its part, so that the next row again has a rank free to take it. */
static void dvr_mpi__merge_rows(const int *a, int k, const int *b, int m, int H, int *oa, int *ob)
{
    int t = (H + k + m - 1) / (k + m), pos = 0, ua = -1, ub = -1;   /* ua, ub: the last rank used */
    for (int i = 0; i < k; i++) oa[2 * i] = oa[2 * i + 1] = a[2 * i];
    for (int j = 0; j < m; j++) ob[2 * j] = ob[2 * j + 1] = b[2 * j];
    while (pos < H) {
        int i = 0, j = 0;
        while (i < k && !(a[2 * i] <= pos && pos < a[2 * i + 1])) i++;
        while (j < m && !(b[2 * j] <= pos && pos < b[2 * j + 1])) j++;
        if (i == k || j == m) return;            /* not a cover: cannot happen */
        int fa = i != ua, fb = j != ub, ea = a[2 * i + 1], eb = b[2 * j + 1];
        int take_a = fa && (!fb || ea <= eb);
        int own = take_a ? ea : eb, other = take_a ? eb : ea, e = pos + t < own ? pos + t : own;
        if (e < own && !(take_a ? fb : fa)) e = own < other ? own : other;
        int *o = take_a ? oa + 2 * i : ob + 2 * j;
        o[0] = pos, o[1] = e;
        if (take_a) ua = i;
        else ub = j;
        pos = e;
    }
}

/* The runs of rows each rank of node v holds once v is composited: pool + off[v], two ints per
   rank, the ranks of v being first[v] .. first[v] + count[v] - 1 (left child's, then right's). */
static void dvr_mpi__runs(const dvr_mpi_scene *ms, int v, int H, int *first, int *count, int *off, int *pool,
                          int *used)
{
    const dvr_mpi__node *nd = &ms->nodes[v];
    off[v] = *used;
    if (nd->rank >= 0) {
        first[v] = nd->rank, count[v] = 1;
        pool[*used] = 0, pool[*used + 1] = H;
        *used += 2;
        return;
    }
    dvr_mpi__runs(ms, nd->left, H, first, count, off, pool, used);
    dvr_mpi__runs(ms, nd->right, H, first, count, off, pool, used);
    first[v] = first[nd->left], count[v] = count[nd->left] + count[nd->right], off[v] = *used;
    *used += 2 * count[v];
    dvr_mpi__merge_rows(pool + off[nd->left], count[nd->left], pool + off[nd->right], count[nd->right], H,
                        pool + off[v], pool + off[v] + 2 * count[nd->left]);
}

#define DVR_MPI__TAG 17408                   /* the compositing's messages */

/* The bounding rectangle (x0 y0 x1 y1, inclusive) of the non-empty pixels of img in rows [y0, y1)
   within the rectangle b; x0 > x1 if none. */
static void dvr_mpi__bound(const float *img, int W, const int b[4], int y0, int y1, int out[4])
{
    out[0] = W, out[1] = y1, out[2] = -1, out[3] = -1;
    int ya = b[1] > y0 ? b[1] : y0, yb = b[3] < y1 - 1 ? b[3] : y1 - 1;
    for (int y = ya; y <= yb; y++)
        for (int x = b[0]; x <= b[2]; x++) {
            const float *c = img + 4 * ((size_t)y * (size_t)W + (size_t)x);
            if (c[0] == 0 && c[1] == 0 && c[2] == 0 && c[3] == 0) continue;
            if (x < out[0]) out[0] = x;
            if (y < out[1]) out[1] = y;
            if (x > out[2]) out[2] = x;
            if (y > out[3]) out[3] = y;
        }
}

/* A message: the rectangle (four floats, exact below 2^24), then its pixels, row by row. */
static int dvr_mpi__pack_rect(const float *img, int W, const int r[4], float *out)
{
    out[0] = (float)r[0], out[1] = (float)r[1], out[2] = (float)r[2], out[3] = (float)r[3];
    int n = 4, w = r[2] - r[0] + 1;
    for (int y = r[1]; w > 0 && y <= r[3]; y++, n += 4 * w)
        memcpy(out + n, img + 4 * ((size_t)y * (size_t)W + (size_t)r[0]), 4 * (size_t)w * sizeof(float));
    return w > 0 && r[3] >= r[1] ? n : 4;
}

/* Receives a message from rank src into buf and composites it into img: over it (front = 1: the
   message is in front) or under it; widens the bounding rectangle b by it. */
static void dvr_mpi__take_rect(MPI_Comm comm, int src, float *buf, int cap, float *img, int W, int front, int b[4])
{
    MPI_Recv(buf, cap, MPI_FLOAT, src, DVR_MPI__TAG, comm, MPI_STATUS_IGNORE);
    int r[4] = { (int)buf[0], (int)buf[1], (int)buf[2], (int)buf[3] }, w = r[2] - r[0] + 1;
    if (w <= 0 || r[3] < r[1]) return;
    const float *c = buf + 4;
    for (int y = r[1]; y <= r[3]; y++)
        for (int x = r[0]; x <= r[2]; x++, c += 4) {
            float *d = img + 4 * ((size_t)y * (size_t)W + (size_t)x);
            if (front) {
                float t = 1 - c[3];
                for (int m = 0; m < 4; m++) d[m] = c[m] + t * d[m];
            } else {
                float t = 1 - d[3];
                for (int m = 0; m < 4; m++) d[m] += t * c[m];
            }
        }
    for (int a = 0; a < 2; a++) {
        if (r[a] < b[a]) b[a] = r[a];
        if (r[a + 2] > b[a + 2]) b[a + 2] = r[a + 2];
    }
}

static dvr_result dvr_mpi__swap(dvr_mpi_scene *ms, float *mine, const int wh[2], int root, const dvr_render_desc *desc,
                                const double vbb[6], dvr_result r, dvr_error *err)
{
    int P = ms->size, W = wh[0], H = wh[1], me = ms->rank, depth = 0, nodes = 2 * P - 1;
    while ((1 << depth) < P) depth++;
    if (r == DVR_OK && 4LL * W * H + 4 > INT32_MAX)
        r = dvr_mpi__fail(err, DVR_ERROR_LIMIT, "mpi: an image of over 2^31 floats is not composited in this version");
    int *first = (int *)malloc((size_t)nodes * 3 * sizeof(int));
    int *pool = (int *)malloc((size_t)P * 2 * (size_t)(depth + 2) * sizeof(int));
    int *path = (int *)malloc((size_t)(depth + 2) * sizeof(int));
    MPI_Request *req = (MPI_Request *)malloc((size_t)P * sizeof(MPI_Request));
    float *sbuf = NULL, *rbuf = NULL;
    long long scap = 4, rcap = 4;
    int len = 0, used = 0, *count = first ? first + nodes : NULL, *off = first ? first + 2 * nodes : NULL;
    if (r == DVR_OK && (!(first && pool && path && req) || dvr_mpi__inject(me, "composite")))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory for the compositing");
    if (r == DVR_OK) {
        dvr_mpi__runs(ms, 0, H, first, count, off, pool, &used);
        for (int v = 0; ms->nodes[v].rank < 0;) {   /* my leaf's ancestors, root first */
            const dvr_mpi__node *nd = &ms->nodes[v];
            path[len++] = v;
            v = me < first[nd->right] ? nd->left : nd->right;
        }
        for (int l = 0; l < len; l++) {          /* the largest messages on my way up */
            const dvr_mpi__node *nd = &ms->nodes[path[l]];
            int c = me < first[nd->right] ? nd->left : nd->right, other = c == nd->left ? nd->right : nd->left;
            const int *old = pool + off[c] + 2 * (me - first[c]);
            const int *now = pool + off[path[l]] + 2 * (me - first[path[l]]);
            long long s = 4LL * W * (old[1] - old[0]) + 4LL * count[other], t = 4LL * W * (now[1] - now[0]) + 4;
            if (s > scap) scap = s;
            if (t > rcap) rcap = t;
        }
        const int *fin = pool + off[0];          /* the gather: my last run; at the root, the others' */
        for (int q = 0; q < P; q++)
            if (q == me || me == root) {
                long long s = 4LL * W * (fin[2 * q + 1] - fin[2 * q]) + 4;
                if (q == me && s > scap) scap = s;
                if (me == root && s > rcap) rcap = s;
            }
        sbuf = (float *)malloc((size_t)scap * sizeof(float));
        rbuf = (float *)malloc((size_t)rcap * sizeof(float));
        if (!sbuf || !rbuf) r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory for the compositing");
    }
    r = dvr_mpi__agree(ms->comm, r, "composite", err);
    if (r == DVR_OK) {
        double eye[3], dir[3];
        int ortho = desc->view.projection == DVR_PROJECTION_ORTHOGRAPHIC, full[4] = { 0, 0, W - 1, H - 1 }, b[4];
        size_t sent = 0;
        dvr_mpi__eye(&desc->view, vbb, eye, dir);
        dvr_mpi__bound(mine, W, full, 0, H, b);
        for (int l = len - 1; l >= 0; l--) {     /* bottom up */
            int v = path[l];
            const dvr_mpi__node *nd = &ms->nodes[v];
            int c = me < first[nd->right] ? nd->left : nd->right, other = c == nd->left ? nd->right : nd->left;
            int left_first = ortho ? dir[nd->axis] > 0 : eye[nd->axis] < nd->split;
            int in_front = (c == nd->left) == left_first;
            const int *old = pool + off[c] + 2 * (me - first[c]), *now = pool + off[v] + 2 * (me - first[v]);
            const int *theirs = pool + off[other], *kept = pool + off[v] + 2 * (first[other] - first[v]);
            int at = 0, n = 0;
            for (int j = 0; j < count[other]; j++) {   /* my rows that rank first[other] + j keeps */
                int y0 = old[0] > kept[2 * j] ? old[0] : kept[2 * j];
                int y1 = old[1] < kept[2 * j + 1] ? old[1] : kept[2 * j + 1], rc[4];
                if (y0 >= y1) continue;
                dvr_mpi__bound(mine, W, b, y0, y1, rc);
                int k = dvr_mpi__pack_rect(mine, W, rc, sbuf + at);
                MPI_Isend(sbuf + at, k, MPI_FLOAT, first[other] + j, DVR_MPI__TAG, ms->comm, &req[n++]);
                sent += (size_t)k * sizeof(float);
                at += k;
            }
            if (b[1] < now[0]) b[1] = now[0];    /* what I hold is now my kept rows only */
            if (b[3] > now[1] - 1) b[3] = now[1] - 1;
            for (int j = 0; j < count[other]; j++) {   /* their rows that I keep */
                int y0 = now[0] > theirs[2 * j] ? now[0] : theirs[2 * j];
                int y1 = now[1] < theirs[2 * j + 1] ? now[1] : theirs[2 * j + 1];
                if (y0 < y1) dvr_mpi__take_rect(ms->comm, first[other] + j, rbuf, (int)rcap, mine, W, !in_front, b);
            }
            MPI_Waitall(n, req, MPI_STATUSES_IGNORE);
        }
        const int *fin = pool + off[0];
        if (me != root) {
            if (fin[2 * me] < fin[2 * me + 1]) {     /* my last rows, if any, to the root */
                int rc[4];
                dvr_mpi__bound(mine, W, b, fin[2 * me], fin[2 * me + 1], rc);
                int k = dvr_mpi__pack_rect(mine, W, rc, sbuf);
                MPI_Send(sbuf, k, MPI_FLOAT, root, DVR_MPI__TAG, ms->comm);
                sent += (size_t)k * sizeof(float);
            }
        } else {
            for (int y = 0; y < H; y++)          /* the rows the others hold, then theirs */
                if (y < fin[2 * me] || y >= fin[2 * me + 1])
                    memset(mine + 4 * (size_t)y * (size_t)W, 0, 4 * (size_t)W * sizeof(float));
            for (int q = 0; q < P; q++)
                if (q != me && fin[2 * q] < fin[2 * q + 1])
                    dvr_mpi__take_rect(ms->comm, q, rbuf, (int)rcap, mine, W, 0, b);
        }
        ms->stats.composite_bytes_sent = sent;
    }
    free(first);
    free(pool);
    free(path);
    free(req);
    free(sbuf);
    free(rbuf);
    return r;
}


/* What every rank must agree on: the view, the transfer function, the rule, epsilon, the root
   (field by field: no padding bytes). */
static uint64_t dvr_mpi__desc_hash(const dvr_render_desc *d, int root)
{
    const dvr_view *v = &d->view;
    uint64_t h = dvr_mpi__mix(UINT64_C(14695981039346656037), &root, sizeof root);
    h = dvr_mpi__mix(h, v->rotate, sizeof v->rotate);
    h = dvr_mpi__mix(h, &v->scale, sizeof v->scale);
    h = dvr_mpi__mix(h, v->translate, sizeof v->translate);
    h = dvr_mpi__mix(h, &v->eye_distance, sizeof v->eye_distance);
    int e[4] = { (int)v->projection, (int)v->transform, v->has_restrict_box, (int)d->segment_rule };
    h = dvr_mpi__mix(h, e, sizeof e);
    if (v->has_restrict_box) h = dvr_mpi__mix(h, v->restrict_box, sizeof v->restrict_box);
    h = dvr_mpi__mix(h, &d->transparency_epsilon, sizeof d->transparency_epsilon);
    h = dvr_mpi__mix(h, &d->tf.point_count, sizeof d->tf.point_count);
    for (size_t i = 0; d->tf.points && i < d->tf.point_count; i++) {
        const dvr_tf_point *t = &d->tf.points[i];
        double f[5] = { t->value, t->r, t->g, t->b, t->tau };
        h = dvr_mpi__mix(h, f, sizeof f);
    }
    return h;
}

DVR_MPI_DEF void dvr_mpi_set_compositing(dvr_mpi_scene *ms, dvr_mpi_compositing how)
{
    if (ms) ms->compositing = how == DVR_MPI_DIRECT_SEND ? DVR_MPI_DIRECT_SEND : DVR_MPI_BINARY_SWAP;
}

DVR_MPI_DEF dvr_result dvr_mpi_render(dvr_mpi_scene *ms, const dvr_render_desc *desc, dvr_image *image, int root,
                                      dvr_mpi_stats *stats, dvr_error *err)
{
    if (!ms) return dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: scene is NULL");
    dvr_result r = DVR_OK;
    if (!desc) r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: desc is NULL");
    else if (root < 0 || root >= ms->size) r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: root out of range");
    else if (desc->preview != DVR_PREVIEW_OFF)
        r = dvr_mpi__fail(err, DVR_ERROR_UNSUPPORTED, "mpi: previews are not distributed in this version");
    else if (ms->rank == root && (!image || !image->rgba || image->width < 1 || image->height < 1))
        r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: the root needs an image");
    int wh[2] = { image ? image->width : 0, image ? image->height : 0 };
    unsigned long long h = desc ? (unsigned long long)dvr_mpi__desc_hash(desc, root) : 0, lo = 0, hi = 0;
    h = dvr_mpi__mix(h, &ms->compositing, sizeof ms->compositing);
    h = dvr_mpi__mix(h, &ms->rebalance_at, sizeof ms->rebalance_at);
    MPI_Allreduce(&h, &lo, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, ms->comm);
    MPI_Allreduce(&h, &hi, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, ms->comm);
    if (r == DVR_OK && lo != hi)
        r = dvr_mpi__fail(err, DVR_ERROR_INVALID_ARGUMENT, "mpi: the ranks were given different render "
                          "descriptions (view, transfer function, segment rule, epsilon or root), "
                          "compositing methods or rebalancing thresholds");
    r = dvr_mpi__agree(ms->comm, r, "options", err);
    if (r == DVR_OK && ms->rebalance_at > 0) {   /* the last render's times, the same on every rank */
        double sum = 0, most = 0;
        for (int q = 0; q < ms->size; q++) sum += ms->cost[q], most = ms->cost[q] > most ? ms->cost[q] : most;
        if (most > ms->rebalance_at * (sum / ms->size) && (r = dvr_mpi_rebalance(ms, NULL, NULL, err)) != DVR_OK)
            memset(ms->cost, 0, (size_t)ms->size * sizeof *ms->cost);   /* tried once for those times */
    }
    if (r != DVR_OK) return r;
    MPI_Bcast(wh, 2, MPI_INT, root, ms->comm);
    size_t np = (size_t)wh[0] * (size_t)wh[1];
    double t0 = dvr_mpi__now();

    /* 4: this rank's part, the view framed on the global Vbb */
    dvr_render_desc rd;
    double vbb[6];
    int empty = dvr_mpi__part_desc(ms, desc, &rd, vbb);
    double cpu = 0;
    float *mine = ms->rank == root ? image->rgba : (image && image->rgba && image->width == wh[0]
                                                    && image->height == wh[1] ? image->rgba : NULL);
    int own = mine == NULL;
    if (own && !(mine = (float *)malloc(np * 4 * sizeof(float) + 16)))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    if (r == DVR_OK && dvr_mpi__inject(ms->rank, "render"))
        r = dvr_mpi__fail(err, DVR_ERROR_OUT_OF_MEMORY, "mpi: out of memory");
    if (r == DVR_OK) {
        dvr_image im = { wh[0], wh[1], mine };
        if (empty) memset(mine, 0, np * 4 * sizeof(float));
        else {
            double c0 = dvr_mpi__cpu();
            r = dvr_render(ms->scene, &rd, &im, NULL, err);
            cpu = dvr_mpi__cpu() - c0;
        }
    }
    r = dvr_mpi__agree(ms->comm, r, "render", err);
    double t1 = dvr_mpi__now(), sum_t = 0, max_t = 0;
    if (r != DVR_OK) cpu = 0;                /* no times to rebalance by */
    else if ((ms->has_drawn = desc->view.has_restrict_box) != 0)   /* where they were spent */
        memcpy(ms->drawn, desc->view.restrict_box, sizeof ms->drawn);
    MPI_Allgather(&cpu, 1, MPI_DOUBLE, ms->cost, 1, MPI_DOUBLE, ms->comm);
    for (int q = 0; q < ms->size; q++) sum_t += ms->cost[q], max_t = ms->cost[q] > max_t ? ms->cost[q] : max_t;
    ms->stats.seconds_render_max = max_t;
    ms->stats.seconds_render_mean = sum_t / ms->size;

    /* 5 */
    if (ms->compositing == DVR_MPI_DIRECT_SEND) r = dvr_mpi__composite(ms, mine, wh, root, desc, vbb, image, r, err);
    else r = dvr_mpi__swap(ms, mine, wh, root, desc, vbb, r, err);
    if (own) free(mine);
    ms->stats.seconds_render = t1 - t0;
    ms->stats.seconds_composite = dvr_mpi__now() - t1;
    if (stats) *stats = ms->stats;
    return r;
}

#endif /* DVR_IMPLEMENTATION */
