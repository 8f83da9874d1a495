/* Previews from the k-d tree's nodal models (paper §5.3): the models
   against fields they must reproduce exactly, the node errors against
   their definition, and preview images against the full render wherever
   the two must agree: acceptable error 0, linear fields, transfer
   functions that do not depend on the scalar (so any crack or double
   counting at a box border shows), restrict boxes, surfaces, IBLANK
   holes, threads. Then the error cases. Public API only, except where a
   test needs what the API does not say: the preview's own path at error 0
   (no_culling 2) and which nodes a render drew by their model (read from
   the render's frame; the test includes the implementation). */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "test.h"
#include <string.h>

/* ---- grids built in code ------------------------------------------------ */
typedef struct {
    double *x, *y, *z, *s;     /* count values each (rectilinear: the axes) */
    int *iblank;
    int *cells;                /* tetrahedra, 4 point indices each */
    size_t count;
    dvr_grid g;
} grid_buf;

static void grid_alloc(grid_buf *b, size_t count)
{
    memset(b, 0, sizeof *b);
    b->count = count;
    b->x = (double *)calloc(count, sizeof(double));
    b->y = (double *)calloc(count, sizeof(double));
    b->z = (double *)calloc(count, sizeof(double));
    b->s = (double *)calloc(count, sizeof(double));
    b->g.type = DVR_TYPE_FLOAT64;
    b->g.x = b->x; b->g.y = b->y; b->g.z = b->z; b->g.scalar = b->s;
}

static void grid_free(grid_buf *b)
{
    free(b->x); free(b->y); free(b->z); free(b->s); free(b->iblank); free(b->cells);
}

typedef double (*field_fn)(const double p[3]);

/* the scalar at every vertex (curvilinear and unstructured grids) */
static void set_field(grid_buf *b, field_fn f)
{
    size_t v;
    for (v = 0; v < b->count; v++) {
        double p[3];
        p[0] = b->x[v]; p[1] = b->y[v]; p[2] = b->z[v];
        b->s[v] = f(p);
    }
}

static double f_linear(const double p[3]) { return 1 + 2 * p[0] - p[1] + 0.5 * p[2]; }
static double f_wavy(const double p[3]) { return sin(4 * p[0]) * cos(3 * p[1]) + 0.5 * p[2]; }
static double f_smooth(const double p[3]) { return sin(3 * p[0]) * cos(2 * p[1]) + p[2] * p[2]; }

/* The unit cube as an n^3 curvilinear lattice whose interior vertices are
   moved by up to +-warp/2 of a cell (so no cell is a box, but the boundary
   stays on the cube's faces and the data fill the scene's bounds). */
static void make_box_grid(grid_buf *b, int n, double warp, unsigned seed)
{
    int i, j, k, a;
    grid_alloc(b, (size_t)n * n * n);
    b->g.kind = DVR_GRID_CURVILINEAR;
    b->g.ni = b->g.nj = b->g.nk = n;
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t v = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                int ijk[3], inner = i > 0 && i < n - 1 && j > 0 && j < n - 1 && k > 0 && k < n - 1;
                double p[3], h = 1.0 / (n - 1);
                ijk[0] = i; ijk[1] = j; ijk[2] = k;
                for (a = 0; a < 3; a++) {
                    p[a] = h * ijk[a];
                    if (inner) {
                        seed = seed * 1103515245u + 12345u;
                        p[a] += warp * h * (((seed >> 8) & 0xffff) / 65535.0 - 0.5);
                    }
                }
                b->x[v] = p[0]; b->y[v] = p[1]; b->z[v] = p[2];
            }
}

/* A smooth bend of the unit cube (Jacobian determinant > 0.9 everywhere):
   no cell is a box, the boundary is curved, and many node corners lie
   outside the data. */
static void bend(double u, double v, double w, double p[3])
{
    p[0] = u + 0.15 * sin(2.5 * v) + 0.1 * w * w;
    p[1] = v + 0.1 * sin(3 * w);
    p[2] = w + 0.08 * sin(2 * u + 1);
}

static void make_bent_grid(grid_buf *b, int n)
{
    int i, j, k;
    grid_alloc(b, (size_t)n * n * n);
    b->g.kind = DVR_GRID_CURVILINEAR;
    b->g.ni = b->g.nj = b->g.nk = n;
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t v = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
                double p[3];
                bend((double)i / (n - 1), (double)j / (n - 1), (double)k / (n - 1), p);
                b->x[v] = p[0]; b->y[v] = p[1]; b->z[v] = p[2];
            }
}

/* Whether p is in the bent grid: the bend inverted by fixed-point
   iteration (a contraction here). 1 clearly inside, 0 clearly outside,
   -1 within 0.01 of the boundary in (u, v, w) (the cells are only a
   piecewise-trilinear copy of the smooth map there). */
static int bent_inside(const grid_buf *b, const double p[3])
{
    double u = p[0], v = p[1], w = p[2], q[3], m = 0.01;
    int it;
    (void)b;
    for (it = 0; it < 200; it++) {
        w = p[2] - 0.08 * sin(2 * u + 1);
        v = p[1] - 0.1 * sin(3 * w);
        u = p[0] - 0.15 * sin(2.5 * v) - 0.1 * w * w;
    }
    bend(u, v, w, q);
    if (fabs(q[0] - p[0]) + fabs(q[1] - p[1]) + fabs(q[2] - p[2]) > 1e-9) return -1;
    if (u > m && u < 1 - m && v > m && v < 1 - m && w > m && w < 1 - m) return 1;
    if (u < -m || u > 1 + m || v < -m || v > 1 + m || w < -m || w > 1 + m) return 0;
    return -1;
}

/* The unit cube as n^3 hexahedra each cut into 6 tetrahedra (VTK type
   10), interior points jittered, then every point moved by
   x += 0.15 sin(2y) z, y += 0.1 x^2: the tetrahedra stay tetrahedra, the
   boundary is no longer a box. */
static void make_tets(grid_buf *b, int n)
{
    static const int path[6][2] = { { 1, 2 }, { 1, 5 }, { 3, 2 }, { 3, 7 }, { 4, 5 }, { 4, 7 } };
    unsigned seed = 99;
    int i, j, k, t, c = 0;
    grid_alloc(b, (size_t)(n + 1) * (n + 1) * (n + 1));
    b->g.kind = DVR_GRID_UNSTRUCTURED;
    b->g.point_count = b->count;
    b->cells = (int *)malloc(sizeof(int) * 24 * (size_t)n * n * n);
    for (k = 0; k <= n; k++)
        for (j = 0; j <= n; j++)
            for (i = 0; i <= n; i++) {
                size_t v = (size_t)i + (size_t)(n + 1) * ((size_t)j + (size_t)(n + 1) * k);
                int inner = i > 0 && i < n && j > 0 && j < n && k > 0 && k < n, a;
                double p[3], ijk[3];
                ijk[0] = i; ijk[1] = j; ijk[2] = k;
                for (a = 0; a < 3; a++) {
                    double r = 0;
                    if (inner) {
                        seed = seed * 1103515245u + 12345u;
                        r = 0.3 * (((seed >> 8) & 0xffff) / 65535.0 - 0.5);
                    }
                    p[a] = (ijk[a] + r) / n;
                }
                b->x[v] = p[0] + 0.15 * sin(2 * p[1]) * p[2];
                b->y[v] = p[1] + 0.1 * p[0] * p[0];
                b->z[v] = p[2];
            }
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                int q[8], a;
                for (a = 0; a < 8; a++) {
                    int di = (a == 1 || a == 2 || a == 5 || a == 6), dj = (a == 2 || a == 3 || a == 6 || a == 7), dk = a >= 4;
                    q[a] = (i + di) + (n + 1) * ((j + dj) + (n + 1) * (k + dk));
                }
                for (t = 0; t < 6; t++) {
                    b->cells[c++] = q[0]; b->cells[c++] = q[path[t][0]];
                    b->cells[c++] = q[path[t][1]]; b->cells[c++] = q[6];
                }
            }
    b->g.cell_count = (size_t)6 * n * n * n;
    b->g.cells = b->cells;
}

static double det3(const double a[3], const double b[3], const double c[3])
{
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* Whether p is in the tetrahedral mesh, by brute force over its cells:
   1 inside some cell by a margin, 0 outside all by a margin, -1 else. */
static int tets_inside(const grid_buf *b, const double p[3])
{
    size_t t;
    int near = 0;
    for (t = 0; t < b->g.cell_count; t++) {
        const int *c = b->cells + 4 * t;
        double P[4][3], e[3][3], q[3], d, l[4], lo = 1e300;
        int a, m;
        for (m = 0; m < 4; m++) {
            P[m][0] = b->x[c[m]]; P[m][1] = b->y[c[m]]; P[m][2] = b->z[c[m]];
        }
        for (a = 0; a < 3; a++) {           /* quick reject by the cell's box */
            double mn = P[0][a], mx = P[0][a];
            for (m = 1; m < 4; m++) {
                if (P[m][a] < mn) mn = P[m][a];
                if (P[m][a] > mx) mx = P[m][a];
            }
            if (p[a] < mn - 1e-6 || p[a] > mx + 1e-6) break;
        }
        if (a < 3) continue;
        for (m = 0; m < 3; m++)
            for (a = 0; a < 3; a++) e[m][a] = P[m + 1][a] - P[0][a];
        for (a = 0; a < 3; a++) q[a] = p[a] - P[0][a];
        d = det3(e[0], e[1], e[2]);
        l[1] = det3(q, e[1], e[2]) / d;
        l[2] = det3(e[0], q, e[2]) / d;
        l[3] = det3(e[0], e[1], q) / d;
        l[0] = 1 - l[1] - l[2] - l[3];
        for (m = 0; m < 4; m++) if (l[m] < lo) lo = l[m];
        if (lo > 1e-6) return 1;
        if (lo > -1e-6) near = 1;
    }
    return near ? -1 : 0;
}

static dvr_scene *scene_make(const dvr_grid *g, size_t count, int leaf, int no_models)
{
    dvr_scene *s = NULL;
    dvr_scene_desc d;
    dvr_error err;
    memset(&d, 0, sizeof d);
    d.grids = g;
    d.grid_count = count;
    d.kdtree_leaf_size = leaf;
    d.no_models = no_models;
    d.hierarchy = DVR_HIERARCHY_AT_CREATE;   /* the tests read the tree and models right away */
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) {
        fprintf(stderr, "scene: %s\n", err.message);
        return NULL;
    }
    return s;
}

/* ---- the nodes ---------------------------------------------------------- */
typedef struct { dvr_node_info *v; size_t n, cap; } node_list;

static int collect_node(const dvr_node_info *nd, void *user)
{
    node_list *l = (node_list *)user;
    if (l->n == l->cap) {
        l->cap = l->cap ? 2 * l->cap : 256;
        l->v = (dvr_node_info *)realloc(l->v, l->cap * sizeof *l->v);
    }
    l->v[l->n++] = *nd;
    return 0;
}

static node_list nodes_of(const dvr_scene *s)
{
    node_list l;
    memset(&l, 0, sizeof l);
    dvr_scene_visit_nodes(s, collect_node, &l);
    return l;
}

static void corner_point(const dvr_node_info *nd, int c, double p[3])
{
    p[0] = nd->region[(c & 1) ? 3 : 0];
    p[1] = nd->region[(c & 2) ? 4 : 1];
    p[2] = nd->region[(c & 4) ? 5 : 2];
}

/* The node's trilinear model at p (in double, from its float corners). */
static double model_at(const dvr_node_info *nd, const double p[3])
{
    double t[3], v = 0;
    int a, c;
    for (a = 0; a < 3; a++) {
        double e = nd->region[a + 3] - nd->region[a];
        t[a] = e > 0 ? (p[a] - nd->region[a]) / e : 0;
    }
    for (c = 0; c < 8; c++) {
        double w = 1;
        for (a = 0; a < 3; a++) w *= (c >> a & 1) ? t[a] : 1 - t[a];
        v += w * nd->corner[c];
    }
    return v;
}

/* The mixed preview's choice, simulated from the node list: top-down, a
   node whose error is below thr is drawn by its model and its subtree is
   not visited. Marks those nodes; returns how many. */
static size_t simulate_mixed(const node_list *L, double thr, unsigned char *modelled)
{
    size_t i, count = 0;
    int skip_below = -1;       /* >= 0: inside a modelled node of that depth */
    for (i = 0; i < L->n; i++) {
        const dvr_node_info *nd = &L->v[i];
        if (modelled) modelled[i] = 0;
        if (skip_below >= 0 && nd->depth > skip_below) continue;
        skip_below = -1;
        if (nd->error < thr) {
            if (modelled) modelled[i] = 1;
            count++;
            skip_below = nd->depth;
        }
    }
    return count;
}

/* The shape of the tree from the prefix order and depths alone: the root
   is the scene's bounds, a node's parent is the last node seen one level
   up, a child's region is the lower or upper half of its parent's along
   axis depth % 3, the lower child comes right after its parent, leaves
   have no children, and polygons add up. */
static void check_tree_shape(const node_list *L, const dvr_scene_info *in, const char *name)
{
    size_t stack[128], i;
    int *kids = (int *)calloc(L->n + 1, sizeof(int)), *lower = (int *)calloc(L->n + 1, sizeof(int));
    uint64_t *kid_polys = (uint64_t *)calloc(L->n + 1, sizeof(uint64_t));
    int bad_root = 0, bad_depth = 0, bad_half = 0, bad_order = 0, bad_leaf = 0, bad_poly = 0, bad_index = 0, a;
    double ext = 0;
    for (a = 0; a < 3; a++) ext += in->bounds[a + 3] - in->bounds[a];
    if (L->n == 0) { free(kids); free(lower); free(kid_polys); return; }
    for (a = 0; a < 6; a++)
        if (fabs(L->v[0].region[a] - in->bounds[a]) > 1e-12 * ext) bad_root++;
    if (L->v[0].depth != 0) bad_root++;
    if (L->v[0].polygons != in->kdtree_polygons) bad_poly++;
    for (i = 0; i < L->n; i++) {
        const dvr_node_info *nd = &L->v[i];
        if (nd->index != i) bad_index++;
        if (nd->depth < 0 || nd->depth >= 128 || (i > 0 && (nd->depth < 1 || nd->depth > L->v[i - 1].depth + 1))) {
            bad_depth++;
            continue;
        }
        stack[nd->depth] = i;
        if (nd->depth > 0) {
            size_t pi = stack[nd->depth - 1];
            const dvr_node_info *pa = &L->v[pi];
            int axis = pa->depth % 3, is_lower = 1, is_upper = 1;
            double mid = 0.5 * (pa->region[axis] + pa->region[axis + 3]), tol = 1e-12 * ext;
            for (a = 0; a < 3; a++) {
                if (a == axis) continue;
                if (fabs(nd->region[a] - pa->region[a]) > tol || fabs(nd->region[a + 3] - pa->region[a + 3]) > tol)
                    is_lower = is_upper = 0;
            }
            if (fabs(nd->region[axis] - pa->region[axis]) > tol || fabs(nd->region[axis + 3] - mid) > tol) is_lower = 0;
            if (fabs(nd->region[axis] - mid) > tol || fabs(nd->region[axis + 3] - pa->region[axis + 3]) > tol) is_upper = 0;
            if (!is_lower && !is_upper) bad_half++;
            if (is_lower && (pi + 1 != i || lower[pi])) bad_order++;     /* the lower child first, once */
            if (is_lower) lower[pi] = 1;
            kids[pi]++;
            kid_polys[pi] += nd->polygons;
        }
    }
    for (i = 0; i < L->n; i++) {
        if (kids[i] > 2 || (kids[i] == 0) != (L->v[i].is_leaf != 0)) bad_leaf++;
        if (kid_polys[i] > L->v[i].polygons) bad_poly++;
    }
    CHECK_MSG(bad_root == 0, "%s: node 0 is not the scene's bounds at depth 0 (root region %g %g %g - %g %g %g)", name,
              L->v[0].region[0], L->v[0].region[1], L->v[0].region[2], L->v[0].region[3], L->v[0].region[4], L->v[0].region[5]);
    CHECK_MSG(bad_index == 0 && bad_depth == 0, "%s: %d indices out of prefix order, %d bad depths", name, bad_index, bad_depth);
    CHECK_MSG(bad_half == 0 && bad_order == 0, "%s: %d children not a half of their parent along depth %% 3, %d out of order",
              name, bad_half, bad_order);
    CHECK_MSG(bad_leaf == 0, "%s: %d nodes whose is_leaf disagrees with their children (or > 2 children)", name, bad_leaf);
    CHECK_MSG(bad_poly == 0, "%s: %d nodes whose children hold more polygons than they do (root %llu, tree %llu)", name,
              bad_poly, (unsigned long long)L->v[0].polygons, (unsigned long long)in->kdtree_polygons);
    free(kids); free(lower); free(kid_polys);
}

/* ---- rendering ---------------------------------------------------------- */
static dvr_view view_make(double rx, double ry, double rz, int ortho, double scale)
{
    dvr_view v;
    memset(&v, 0, sizeof v);
    v.rotate[0] = rx; v.rotate[1] = ry; v.rotate[2] = rz;
    v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
    v.scale = scale;
    return v;
}

static dvr_render_desc desc_make(const dvr_view *v, const dvr_tf_point *tf, size_t ntf, dvr_preview mode, double error)
{
    dvr_render_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.transparency_epsilon = -1;      /* no early termination: exact comparisons */
    rd.preview = mode;
    rd.preview_error = error;
    return rd;
}

/* The image, or NULL (with the message) when the render fails. */
static float *render(const dvr_scene *s, const dvr_render_desc *rd, int W, int H, dvr_render_stats *st)
{
    float *rgba = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_image im;
    dvr_error err;
    dvr_result r;
    im.width = W; im.height = H; im.rgba = rgba;
    if (st) memset(st, 0, sizeof *st);
    r = dvr_render(s, rd, &im, st, &err);
    if (r != DVR_OK) {
        fprintf(stderr, "render (preview %d, error %g): %s\n", (int)rd->preview, rd->preview_error, err.message);
        free(rgba);
        return NULL;
    }
    return rgba;
}

static double max_diff(const float *a, const float *b, size_t n)
{
    double m = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        double d = fabs((double)a[i] - b[i]);
        if (!(d <= m)) m = d;            /* NaN wins */
    }
    return m;
}

static double rmse(const float *a, const float *b, size_t n)
{
    double e = 0;
    size_t i;
    for (i = 0; i < n; i++) e += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return sqrt(e / (double)n);
}

/* Image b equals the reference a to tol in every channel. */
static void expect_same(const float *a, const float *b, int W, int H, double tol, const char *what)
{
    size_t i, n = (size_t)W * H * 4, worst_i = 0, over = 0;
    double worst = 0;
    CHECK_MSG(a && b, "%s: a render failed", what);
    if (!a || !b) return;
    for (i = 0; i < n; i++) {
        double d = fabs((double)a[i] - b[i]);
        if (!(d <= tol)) over++;
        if (!(d <= worst)) { worst = d; worst_i = i; }
    }
    CHECK_MSG(worst <= tol, "%s: max |diff| %.3g at pixel (%d, %d) channel %d (%.6f vs %.6f); %zu values over %.0e", what,
              worst, (int)(worst_i / 4 % (size_t)W), (int)(worst_i / 4 / (size_t)W), (int)(worst_i % 4), a[worst_i],
              b[worst_i], over, tol);
}

/* =========================================================================
   1. Nodal models of a linear field are exact
   ========================================================================= */
static void check_linear_models(const dvr_scene *s, const grid_buf *b, int (*inside)(const grid_buf *, const double *),
                                const char *name)
{
    dvr_scene_info in;
    node_list L;
    size_t i, no_model = 0, bad_err = 0, n_in = 0, n_out = 0, n_unsure = 0, bad_in = 0, bad_out = 0, leaves = 0;
    double range, worst_err = 0, worst_in = 0, worst_out = 0, max_err = 0;
    int c;
    dvr_scene_get_info(s, &in);
    range = in.scalar_range[1] - in.scalar_range[0];
    L = nodes_of(s);
    CHECK_MSG(L.n > 50 && L.n == in.kdtree_nodes, "%s: visited %zu nodes, the scene has %llu", name, L.n,
              (unsigned long long)in.kdtree_nodes);
    CHECK_MSG(in.models_bytes > 0, "%s: models_bytes %zu", name, in.models_bytes);
    for (i = 0; i < L.n; i++) {
        const dvr_node_info *nd = &L.v[i];
        leaves += nd->is_leaf != 0;
        if (!nd->has_model) no_model++;
        if (!(nd->error <= 1e-5 * range)) bad_err++;
        if (!(nd->error <= worst_err)) worst_err = nd->error;
        if (nd->error > max_err) max_err = nd->error;
        for (c = 0; c < 8; c++) {
            double p[3], d;
            int where;
            corner_point(nd, c, p);
            d = fabs(nd->corner[c] - f_linear(p));
            where = inside(b, p);
            if (where == 1) {
                n_in++;
                if (!(d <= 1e-4 * range)) bad_in++;
                if (!(d <= worst_in)) worst_in = d;
            } else {
                if (where == 0) n_out++;
                else n_unsure++;
                if (!(d <= 1e-4 * range)) bad_out++;
                if (!(d <= worst_out)) worst_out = d;
            }
        }
    }
    printf("linear %s: %zu nodes (%zu leaves), range %.3g; worst node error %.3g, worst corner inside %.3g, "
           "outside or at the boundary %.3g; corners %zu inside, %zu outside, %zu near the boundary\n",
           name, L.n, leaves, range, worst_err, worst_in, worst_out, n_in, n_out, n_unsure);
    CHECK_MSG(no_model == 0, "%s: %zu nodes without a model", name, no_model);
    CHECK_MSG(bad_err == 0, "%s: %zu nodes with error > 1e-5 * range (worst %.3g, range %.3g)", name, bad_err, worst_err, range);
    CHECK_MSG(bad_in == 0, "%s: %zu corners inside the data off the linear field by > 1e-4 * range (worst %.3g)", name,
              bad_in, worst_in);
    CHECK_MSG(bad_out == 0, "%s: %zu corners outside the data (or at its boundary) off the linear field by > 1e-4 * range "
              "(worst %.3g)", name, bad_out, worst_out);
    CHECK_MSG(n_in > 100 && n_out > 10, "%s: the test needs corners both inside (%zu) and outside (%zu) the data", name, n_in,
              n_out);
    CHECK_MSG(in.model_error_max <= 1e-5 * range && fabs(in.model_error_max - max_err) <= 1e-6 * range,
              "%s: model_error_max %.3g, largest node error %.3g", name, in.model_error_max, max_err);
    check_tree_shape(&L, &in, name);
    free(L.v);
}

static void test_linear_field(void)
{
    grid_buf cg, tg;
    dvr_scene *sc, *st;
    make_bent_grid(&cg, 20);
    set_field(&cg, f_linear);
    make_tets(&tg, 7);
    set_field(&tg, f_linear);
    sc = scene_make(&cg.g, 1, 16, 0);
    st = scene_make(&tg.g, 1, 8, 0);
    CHECK(sc && st);
    if (sc) check_linear_models(sc, &cg, bent_inside, "bent curvilinear 20^3");
    if (st) check_linear_models(st, &tg, tets_inside, "tetrahedra 7^3 x 6");
    dvr_scene_destroy(sc); dvr_scene_destroy(st);
    grid_free(&cg); grid_free(&tg);
}

/* 1b. The node error is what it says: the largest |model - data| over
   the data vertices in the node's (closed) region, here for a nonlinear
   field on the bent grid, with the model evaluated from the reported
   corners. */
static void test_error_definition(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_scene_info in;
    node_list L;
    size_t i, v, bad = 0, empty = 0;
    double range, worst = 0, max_err = 0;
    make_bent_grid(&b, 12);
    set_field(&b, f_wavy);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    if (!s) { grid_free(&b); return; }
    dvr_scene_get_info(s, &in);
    range = in.scalar_range[1] - in.scalar_range[0];
    L = nodes_of(s);
    for (i = 0; i < L.n; i++) {
        const dvr_node_info *nd = &L.v[i];
        double e = 0, d;
        size_t count = 0;
        for (v = 0; v < b.count; v++) {
            double p[3];
            p[0] = b.x[v]; p[1] = b.y[v]; p[2] = b.z[v];
            if (p[0] < nd->region[0] || p[0] > nd->region[3] || p[1] < nd->region[1] || p[1] > nd->region[4]
                || p[2] < nd->region[2] || p[2] > nd->region[5])
                continue;
            count++;
            d = fabs(model_at(nd, p) - b.s[v]);
            if (d > e) e = d;
        }
        empty += count == 0;
        d = fabs(e - nd->error);
        if (!(d <= 1e-5 * range)) bad++;
        if (!(d <= worst)) worst = d;
        if (nd->error > max_err) max_err = nd->error;
    }
    printf("error definition: %zu nodes (%zu hold no vertex), range %.3g, max error %.3g, worst |mine - reported| %.3g\n",
           L.n, empty, range, max_err, worst);
    CHECK_MSG(L.n > 50, "only %zu nodes", L.n);
    CHECK_MSG(bad == 0, "%zu of %zu node errors differ from max |model - data| over their vertices by > 1e-5 * range "
              "(worst %.3g)", bad, L.n, worst);
    CHECK_MSG(max_err > 0.01 * range, "a nonlinear field should give some node a visible error (max %.3g)", max_err);
    CHECK_NEAR(in.model_error_max, max_err, 1e-6 * range);
    free(L.v);
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* 1c. Corner values inside the data are the data interpolated at the
   corner. On a rectilinear grid with uneven spacing the cell holding a
   corner is found by bisection; the interpolant is the one >>impl-models
   documents: each hexahedron cut into 6 tetrahedra around its main
   diagonal (the Kuhn split, consistent with the (0,0)-(1,1) face
   diagonals), linear in each. */
static size_t axis_cell(const double *a, int n, double x, double *t)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int m = (lo + hi) / 2;
        if (a[m] <= x) lo = m;
        else hi = m;
    }
    *t = (x - a[lo]) / (a[lo + 1] - a[lo]);
    if (*t < 0) *t = 0;
    if (*t > 1) *t = 1;
    return (size_t)lo;
}

static void test_rectilinear_corners(void)
{
    enum { NI = 10, NJ = 9, NK = 8 };
    double ax[NI], ay[NJ], az[NK], *s = (double *)malloc(sizeof(double) * NI * NJ * NK), range, worst = 0, worst_tri = 0;
    dvr_grid g;
    dvr_scene *sc;
    dvr_scene_info in;
    node_list L;
    int i, j, k, c;
    size_t n, bad = 0, checked = 0;
    for (i = 0; i < NI; i++) ax[i] = pow((double)i / (NI - 1), 1.3);
    for (j = 0; j < NJ; j++) ay[j] = (double)j / (NJ - 1) + 0.02 * sin(3.0 * j);
    for (k = 0; k < NK; k++) az[k] = sqrt((double)k / (NK - 1)) * 0.8;
    for (k = 0; k < NK; k++)
        for (j = 0; j < NJ; j++)
            for (i = 0; i < NI; i++)
                s[i + NI * (j + NJ * k)] = sin(3 * ax[i]) + cos(2 * ay[j]) * az[k] + 2 * ax[i] * ay[j] * az[k];
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_RECTILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = NI; g.nj = NJ; g.nk = NK; g.x = ax; g.y = ay; g.z = az; g.scalar = s;
    sc = scene_make(&g, 1, 8, 0);
    CHECK(sc != NULL);
    if (!sc) { free(s); return; }
    dvr_scene_get_info(sc, &in);
    range = in.scalar_range[1] - in.scalar_range[0];
    L = nodes_of(sc);
    for (n = 0; n < L.n; n++)
        for (c = 0; c < 8; c++) {
            double p[3], t[3], v[8], kuhn, tri = 0, l[4];
            size_t ci[3];
            int ord[3] = { 0, 1, 2 }, a, m, cur;
            corner_point(&L.v[n], c, p);
            ci[0] = axis_cell(ax, NI, p[0], &t[0]);
            ci[1] = axis_cell(ay, NJ, p[1], &t[1]);
            ci[2] = axis_cell(az, NK, p[2], &t[2]);
            for (m = 0; m < 8; m++)    /* cell corner m: bit 0 = i+1, bit 1 = j+1, bit 2 = k+1 */
                v[m] = s[(ci[0] + (m & 1)) + NI * ((ci[1] + (m >> 1 & 1)) + (size_t)NJ * (ci[2] + (m >> 2 & 1)))];
            for (m = 0; m < 8; m++) {
                double w = 1;
                for (a = 0; a < 3; a++) w *= (m >> a & 1) ? t[a] : 1 - t[a];
                tri += w * v[m];
            }
            /* Kuhn: sort the local coordinates descending, walk 000 -> 111 */
            for (a = 0; a < 3; a++)
                for (m = a + 1; m < 3; m++)
                    if (t[ord[m]] > t[ord[a]]) { int x = ord[a]; ord[a] = ord[m]; ord[m] = x; }
            l[0] = 1 - t[ord[0]]; l[1] = t[ord[0]] - t[ord[1]]; l[2] = t[ord[1]] - t[ord[2]]; l[3] = t[ord[2]];
            cur = 0;
            kuhn = l[0] * v[0];
            for (a = 0; a < 3; a++) {
                cur |= 1 << ord[a];
                kuhn += l[a + 1] * v[cur];
            }
            checked++;
            if (!(fabs(L.v[n].corner[c] - kuhn) <= 1e-5 * range)) bad++;
            if (!(fabs(L.v[n].corner[c] - kuhn) <= worst)) worst = fabs(L.v[n].corner[c] - kuhn);
            if (fabs(L.v[n].corner[c] - tri) > worst_tri) worst_tri = fabs(L.v[n].corner[c] - tri);
        }
    printf("rectilinear corners: %zu nodes, %zu corners, range %.3g: worst |corner - tetrahedral interpolant| %.3g "
           "(against trilinear: %.3g)\n", L.n, checked, range, worst, worst_tri);
    CHECK_MSG(L.n > 20, "only %zu nodes", L.n);
    CHECK_MSG(bad == 0, "%zu of %zu corners differ from the data's tetrahedral interpolant by > 1e-5 * range (worst %.3g)",
              bad, checked, worst);
    free(L.v);
    dvr_scene_destroy(sc);
    free(s);
}

/* =========================================================================
   2. Mixed preview at acceptable error 0 is the full render
   ========================================================================= */
/* At acceptable error 0 no measure is below the error (the test is
   "below"), so no node is modelled and the mixed preview must be the full
   render, bit for bit. A render knows that and takes a shortcut: it
   renders the full render instead (>>impl-ybuckets), so comparing that
   with the full render shows only that the shortcut is wired up. It is
   kept (no_culling 0, what the command line and every caller get), with
   model_lookups 0 showing that the shortcut was taken. The identity itself
   is checked on the preview's own path, which no_culling 2 keeps at error
   0 (see dvr_render_desc): the preview's traversal of the tree (each
   node's own polygons, culled node by node), the region lookup along every
   sight line after each box face, and the preview's per-pixel code (the
   values of restrict-box faces and surfaces come from its branch of the
   interpolation). model_lookups > 0 shows that path was taken. The scenes
   give each part something to do: a warped grid in perspective and
   orthographic views, zoomed so that the traversal culls, with restrict
   boxes; an IBLANK hole; an opaque and a half-transparent surface; two
   overlapping grids of two kinds; both measures; one and three threads. */
static const dvr_tf_point tf_ramp[3] = { { -1.0, 0.1, 0.2, 1.0, 0.8 }, { 0.3, 0.2, 1.0, 0.3, 2.5 }, { 1.5, 1.0, 0.3, 0.1, 5.0 } };

/* How many floats of a and b differ in their bits. */
static size_t floats_differing(const float *a, const float *b, size_t n)
{
    size_t i, d = 0;
    for (i = 0; i < n; i++) d += memcmp(a + i, b + i, sizeof(float)) != 0;
    return d;
}

typedef struct { int renders, identical; uint64_t lookups_min; } zero_tally;

/* The full render of view v against the mixed preview at error 0, by the
   shortcut and on the preview's path with either measure. */
static void error_zero_case(const dvr_scene *s, const dvr_view *v, int threads, const char *what, zero_tally *t)
{
    int W = 56, H = 48, path;
    size_t n = (size_t)W * H * 4;
    dvr_render_desc rd = desc_make(v, tf_ramp, 3, DVR_PREVIEW_OFF, 0);
    dvr_render_stats st;
    float *full, *img;
    char line[400];
    size_t pos;
    rd.thread_count = threads;
    full = render(s, &rd, W, H, NULL);
    CHECK_MSG(full != NULL, "%s: the full render failed", what);
    if (!full) return;
    pos = (size_t)snprintf(line, sizeof line, "error 0, %s:", what);
    for (path = 0; path < 3; path++) {
        /* 0: the shortcut; 1, 2: the preview's path, scalar and optical measure */
        const char *name = path == 0 ? "shortcut" : path == 1 ? "preview path, scalar" : "preview path, optical";
        size_t nd;
        rd.preview = DVR_PREVIEW_MIXED;
        rd.preview_error = 0;
        rd.no_culling = path ? 2 : 0;
        rd.preview_measure = path == 2 ? DVR_PREVIEW_OPTICAL : DVR_PREVIEW_SCALAR;
        img = render(s, &rd, W, H, &st);
        CHECK_MSG(img != NULL, "%s, %s: the render failed", what, name);
        if (!img) continue;
        nd = floats_differing(full, img, n);
        t->renders++;
        t->identical += nd == 0;
        CHECK_MSG(nd == 0, "%s, %s: the mixed preview at error 0 differs from the full render in %zu of %zu values "
                  "(max |diff| %.3g); expected bit-identical", what, name, nd, n, max_diff(full, img, n));
        /* the old bound, kept: it follows from the identity */
        CHECK_MSG(max_diff(full, img, n) <= 1e-6, "%s, %s: mixed preview at error 0 differs from the full render by %.3g",
                  what, name, max_diff(full, img, n));
        CHECK_MSG(st.nodes_modelled == 0 && st.model_boxes == 0, "%s, %s: expected nodes_modelled 0, model_boxes 0 at "
                  "error 0, found %llu, %llu", what, name, (unsigned long long)st.nodes_modelled,
                  (unsigned long long)st.model_boxes);
        if (path == 0)
            CHECK_MSG(st.model_lookups == 0, "%s, shortcut: expected the full render's path (0 model lookups), found "
                      "%llu lookups", what, (unsigned long long)st.model_lookups);
        else {
            CHECK_MSG(st.model_lookups > 0, "%s, %s: expected the preview's path (model lookups > 0), found 0 lookups",
                      what, name);
            if (t->lookups_min == 0 || st.model_lookups < t->lookups_min) t->lookups_min = st.model_lookups;
        }
        pos += (size_t)snprintf(line + pos, sizeof line - pos, " %s %s (%llu lookups)%s", name,
                                nd ? "DIFFERS" : "bit-identical", (unsigned long long)st.model_lookups,
                                path < 2 ? ";" : "");
        if (pos >= sizeof line) pos = sizeof line - 1;
        free(img);
    }
    printf("%s\n", line);
    free(full);
}

static void test_error_zero(void)
{
    static const double box[6] = { 0.1, 0.15, 0.2, 0.63, 0.93, 0.97 };   /* on no node's border */
    grid_buf b, hole, surf_vol, g1, g2;
    double sx[8] = { 0.2, 0.8, 0.8, 0.2, 0.1, 0.9, 0.9, 0.1 }, sy[8] = { 0.2, 0.2, 0.8, 0.8, 0.1, 0.1, 0.9, 0.9 };
    double sz[8] = { 0.35, 0.37, 0.33, 0.35, 0.7, 0.72, 0.69, 0.71 };
    int tri_opaque[6] = { 0, 1, 2, 0, 2, 3 }, tri_half[6] = { 4, 5, 6, 4, 6, 7 };
    dvr_grid gs[3], two[2];
    dvr_scene *s, *sh, *ss, *s2;
    dvr_view views[5];
    zero_tally t;
    int i, j, k, n = 9;
    char what[160];
    memset(&t, 0, sizeof t);
    views[0] = view_make(30, 20, 0, 0, 1.2);
    views[1] = view_make(-40, 25, 10, 1, 1.2);
    views[2] = view_make(30, 20, 0, 0, 3.0);          /* zoomed: the traversal culls */
    views[2].translate[0] = 0.12; views[2].translate[1] = -0.07;
    views[3] = view_make(-50, 35, 15, 0, 1.2);
    views[4] = view_make(0, 0, 0, 1, 1.2);
    for (k = 3; k < 5; k++) {
        views[k].has_restrict_box = 1;
        memcpy(views[k].restrict_box, box, sizeof box);
    }

    /* a warped grid */
    make_box_grid(&b, 13, 0.5, 11);
    set_field(&b, f_wavy);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    for (k = 0; s && k < 5; k++) {
        snprintf(what, sizeof what, "warped 13^3, view %d (%s%s)", k, views[k].projection ? "orthographic" : "perspective",
                 views[k].has_restrict_box ? ", restrict box" : k == 2 ? ", zoomed" : "");
        error_zero_case(s, &views[k], 1, what, &t);
    }
    if (s) error_zero_case(s, &views[3], 3, "warped 13^3, view 3, 3 threads", &t);

    /* an IBLANK hole (27 cells) */
    make_box_grid(&hole, n, 0.4, 71);
    set_field(&hole, f_wavy);
    hole.iblank = (int *)malloc(sizeof(int) * n * n * n);
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)
                hole.iblank[i + n * (j + n * k)] = !(i >= 3 && i <= 4 && j >= 3 && j <= 4 && k >= 3 && k <= 4);
    hole.g.iblank = hole.iblank;
    sh = scene_make(&hole.g, 1, 16, 0);
    CHECK(sh != NULL);
    for (k = 0; sh && k < 5; k += 2) {
        snprintf(what, sizeof what, "IBLANK hole, view %d", k);
        error_zero_case(sh, &views[k == 2 ? 4 : k], 1, what, &t);
    }

    /* an opaque and a half-transparent surface in a volume */
    make_box_grid(&surf_vol, 13, 0.5, 61);
    set_field(&surf_vol, f_wavy);
    gs[0] = surf_vol.g;
    for (k = 1; k < 3; k++) {
        memset(&gs[k], 0, sizeof gs[k]);
        gs[k].kind = DVR_GRID_SURFACE; gs[k].type = DVR_TYPE_FLOAT64;
        gs[k].point_count = 8; gs[k].x = sx; gs[k].y = sy; gs[k].z = sz;
        gs[k].triangle_count = 2; gs[k].triangles = k == 1 ? tri_opaque : tri_half;
        gs[k].color[0] = 0.9f; gs[k].color[1] = 0.5f; gs[k].color[2] = 0.1f; gs[k].color[3] = k == 1 ? 1.0f : 0.5f;
    }
    ss = scene_make(gs, 3, 16, 0);
    CHECK(ss != NULL);
    for (k = 0; ss && k < 5; k++) {
        if (k == 2) continue;
        snprintf(what, sizeof what, "two surfaces, view %d", k);
        error_zero_case(ss, &views[k], 1, what, &t);
    }

    /* two overlapping grids: a curvilinear one and tetrahedra */
    make_box_grid(&g1, 11, 0.5, 13);
    set_field(&g1, f_wavy);
    make_tets(&g2, 5);
    set_field(&g2, f_smooth);
    two[0] = g1.g;
    two[1] = g2.g;
    s2 = scene_make(two, 2, 16, 0);
    CHECK(s2 != NULL);
    for (k = 0; s2 && k < 5; k++) {
        snprintf(what, sizeof what, "two grids, view %d", k);
        error_zero_case(s2, &views[k], k == 1 ? 3 : 1, what, &t);
    }
    printf("error 0: %d of %d mixed previews bit-identical to the full render; fewest lookups on the preview's path %llu\n",
           t.identical, t.renders, (unsigned long long)t.lookups_min);
    CHECK_MSG(t.renders == 3 * 18, "error 0: %d renders compared, expected %d", t.renders, 3 * 18);
    dvr_scene_destroy(s); dvr_scene_destroy(sh); dvr_scene_destroy(ss); dvr_scene_destroy(s2);
    grid_free(&b); grid_free(&hole); grid_free(&surf_vol); grid_free(&g1); grid_free(&g2);
}

/* =========================================================================
   3. The preview converges as the acceptable error falls
   ========================================================================= */
/* RMSE over premultiplied RGBA against the full render for a falling
   series of acceptable errors: non-increasing (slack 1e-6), 0 at error 0.
   The part drawn in detail can only grow as the error falls (a node under
   the smaller error is under the larger one too, so the modelled regions
   shrink), which the polygons must show: polygons_total less the 12
   triangles of each model box (>>impl-preview: box faces are polygons like
   any other, and polygons_total counts them). nodes_modelled is printed
   (it need not fall: one big node gives way to many small ones) and must
   not exceed what the node list allows. */
static void preview_series(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t ntf, int W, int H,
                           const char *name)
{
    static const double errs[8] = { 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0 };
    dvr_render_desc rd = desc_make(v, tf, ntf, DVR_PREVIEW_OFF, 0);
    dvr_render_stats st, fst;
    dvr_scene_info in;
    node_list L;
    double r[8], range;
    uint64_t polys[8], modelled[8];
    int have[8] = { 0 };
    float *full;
    int k, ok = 1;
    char line[512];
    size_t pos = 0;
    dvr_scene_get_info(s, &in);
    range = in.scalar_range[1] - in.scalar_range[0];
    L = nodes_of(s);
    full = render(s, &rd, W, H, &fst);
    CHECK(full != NULL);
    if (!full) { free(L.v); return; }
    CHECK_MSG(fst.nodes_modelled == 0, "%s: the full render reports %llu modelled nodes", name,
              (unsigned long long)fst.nodes_modelled);
    printf("%s: %zu nodes, model_error_max %.3g of range %.3g; full render %llu polygons\n", name, L.n, in.model_error_max,
           range, (unsigned long long)fst.polygons_total);
    for (k = 0; k < 8; k++) {
        float *img;
        size_t sim = simulate_mixed(&L, errs[k] * range, NULL);
        rd.preview = DVR_PREVIEW_MIXED;
        rd.preview_error = errs[k];
        img = render(s, &rd, W, H, &st);
        CHECK(img != NULL);
        if (!img) { ok = 0; continue; }
        have[k] = 1;
        r[k] = rmse(full, img, (size_t)W * H * 4);
        polys[k] = st.polygons_total - 12 * st.model_boxes;    /* drawn in detail */
        modelled[k] = st.nodes_modelled;
        printf("  %s error %-6g rmse %.3e  nodes_modelled %4llu (tree allows %4zu)  model_boxes %5llu  "
               "model_lookups %7llu  polygons %7llu (in detail %7llu)\n", name, errs[k], r[k],
               (unsigned long long)st.nodes_modelled, sim, (unsigned long long)st.model_boxes,
               (unsigned long long)st.model_lookups, (unsigned long long)st.polygons_total,
               (unsigned long long)polys[k]);
        CHECK_MSG(st.nodes_modelled <= sim, "%s error %g: %llu nodes modelled, but only %zu are below the error with no "
                  "modelled ancestor", name, errs[k], (unsigned long long)st.nodes_modelled, sim);
        if (k > 0 && have[k - 1]) {
            CHECK_MSG(r[k] <= r[k - 1] + 1e-6, "%s: rmse rose from %.3e (error %g) to %.3e (error %g)", name, r[k - 1],
                      errs[k - 1], r[k], errs[k]);
            CHECK_MSG(polys[k] >= polys[k - 1], "%s: polygons drawn fell from %llu (error %g) to %llu (error %g)", name,
                      (unsigned long long)polys[k - 1], errs[k - 1], (unsigned long long)polys[k], errs[k]);
        }
        free(img);
    }
    if (ok) {
        CHECK_MSG(r[7] <= 1e-6 && modelled[7] == 0, "%s: error 0 gives rmse %.3g, %llu nodes modelled", name, r[7],
                  (unsigned long long)modelled[7]);
        CHECK_MSG(polys[7] == fst.polygons_total, "%s: error 0 draws %llu polygons, the full render %llu", name,
                  (unsigned long long)polys[7], (unsigned long long)fst.polygons_total);
        CHECK_MSG(modelled[0] > 0, "%s: nothing modelled at error 0.5", name);
        CHECK_MSG(r[0] > 1e-4, "%s: the coarsest preview should differ visibly from the full render (rmse %.3g)", name, r[0]);
        for (k = 0; k < 8; k++) pos += (size_t)snprintf(line + pos, sizeof line - pos, " %.3e", r[k]);
        printf("%s RMSE series (errors 0.5 ... 0):%s\n", name, line);
    }
    free(full);
    free(L.v);
}

/* The checks of the blunt-fin series (the SKIP count without the data). */
#define N_BLUNTFIN_SERIES_CHECKS 41

static void test_monotone(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_view v = view_make(30, -25, 0, 0, 0.8);
    char px[512], pq[512];
    FILE *f;
    make_box_grid(&b, 17, 0.5, 5);
    set_field(&b, f_smooth);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    if (s) preview_series(s, &v, tf_ramp, 3, 64, 64, "smooth 17^3");
    dvr_scene_destroy(s);
    grid_free(&b);

    snprintf(px, sizeof px, "%s/bluntfin/bluntfinxyz.bin", test_data_dir());
    snprintf(pq, sizeof pq, "%s/bluntfin/bluntfinq.bin", test_data_dir());
    f = fopen(px, "rb");
    if (!f) {
        SKIP(N_BLUNTFIN_SERIES_CHECKS, "../shared/data/bluntfin is absent (set DVR_DATA): no blunt-fin preview series");
        return;
    }
    fclose(f);
    {
        int t0 = test_checks();
        dvr_plot3d *xyz = NULL, *q = NULL;
        dvr_error err;
        float *rho;
        dvr_grid g;
        dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
        CHECK_MSG(dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK, "%s", err.message);
        CHECK_MSG(dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK, "%s", err.message);
        if (!xyz || !q) { dvr_plot3d_free(xyz); dvr_plot3d_free(q); return; }
        rho = (float *)malloc(xyz->blocks[0].point_count * sizeof(float));
        CHECK(dvr_plot3d_derive(q, 0, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT32, rho, &err) == DVR_OK);
        /* the file's floats, and rho */
        if (dvr_plot3d_grid(xyz, 0, rho, DVR_TYPE_FLOAT32, &g, &err) == DVR_OK) {
            s = scene_make(&g, 1, 0, 0);
            CHECK(s != NULL);
            if (s) {
                dvr_view vb = view_make(-90, -10, 0, 0, 0.8);
                dvr_tf_default(s, tf);
                preview_series(s, &vb, tf, DVR_TF_DEFAULT_POINT_COUNT, 64, 64, "blunt fin");
            }
            dvr_scene_destroy(s);
        } else {
            CHECK_MSG(0, "blunt fin as a float32 grid (its coordinates are float32, the data set's README): %s",
                      err.message);
        }
        free(rho);
        dvr_plot3d_free(xyz); dvr_plot3d_free(q);
        CHECKS_RAN(t0, N_BLUNTFIN_SERIES_CHECKS, "the blunt-fin preview series");
    }
}

/* =========================================================================
   4. No seams: where the image cannot depend on the model's values
   ========================================================================= */
/* With a transfer function of one point (constant colour and extinction),
   a pixel is colour * (1 - exp(-tau * chord)) whatever the scalar, so
   every preview, mixed or pure, coarse or fine, with boxes split or not,
   must equal the full render: a crack or a double count at a border
   between boxes, or between a box and detailed cells, changes the
   opacity. The field is nonlinear (range > 0, so the acceptable error
   means something; a truly constant field has range 0 and nothing is
   below 0 * range). */
static const dvr_tf_point tf_const[1] = { { 0.5, 0.2, 0.6, 1.0, 1.3 } };

typedef struct { dvr_preview mode; double error; int box_pixels; const char *name; } preview_case;
static const preview_case seam_cases[5] = {
    { DVR_PREVIEW_MIXED, 2.0, 0, "mixed, error 2 (everything modelled)" },
    { DVR_PREVIEW_MIXED, 0.05, 0, "mixed, error 0.05" },
    { DVR_PREVIEW_MIXED, 0.05, 6, "mixed, error 0.05, 6-pixel boxes" },
    { DVR_PREVIEW_MODELS, 0.0, 0, "models, error 0" },
    { DVR_PREVIEW_MODELS, 2.0, 5, "models, error 2, 5-pixel boxes" },
};

/* Every case of seam_cases against the full render on scene s, in the
   given views. */
static void seams(const dvr_scene *s, const dvr_tf_point *tf, size_t ntf, const dvr_view *views, int nv, double tol,
                  const char *name)
{
    int vi, c, W = 48, H = 48;
    for (vi = 0; vi < nv; vi++) {
        dvr_render_desc rd = desc_make(&views[vi], tf, ntf, DVR_PREVIEW_OFF, 0);
        float *full = render(s, &rd, W, H, NULL);
        CHECK(full != NULL);
        for (c = 0; full && c < 5; c++) {
            dvr_render_stats st;
            float *img;
            char what[256];
            rd.preview = seam_cases[c].mode;
            rd.preview_error = seam_cases[c].error;
            rd.preview_box_pixels = seam_cases[c].box_pixels;
            img = render(s, &rd, W, H, &st);
            snprintf(what, sizeof what, "%s, view %d, %s (%llu nodes, %llu boxes)", name, vi, seam_cases[c].name,
                     (unsigned long long)st.nodes_modelled, (unsigned long long)st.model_boxes);
            expect_same(full, img, W, H, tol, what);
            if (img) {
                /* every modelled node draws at least one box, except one
                   that the restrict box leaves out */
                CHECK_MSG(st.nodes_modelled > 0 && st.model_boxes > 0
                          && (views[vi].has_restrict_box || st.model_boxes >= st.nodes_modelled),
                          "%s: a preview should model something", what);
                if (seam_cases[c].box_pixels && seam_cases[c].error > 1)
                    CHECK_MSG(st.model_boxes > st.nodes_modelled, "%s: small boxes should split the nodes", what);
            }
            free(img);
        }
        free(full);
    }
}

static void test_constant_tf(void)
{
    grid_buf a, bent;
    dvr_scene *sa, *sb;
    dvr_view views[3];
    views[0] = view_make(0, 0, 0, 1, 1.2);
    views[1] = view_make(-50, 35, 15, 1, 1.2);
    views[2] = view_make(30, 20, 0, 0, 1.2);
    make_box_grid(&a, 13, 0.5, 21);
    set_field(&a, f_wavy);
    make_bent_grid(&bent, 12);
    set_field(&bent, f_wavy);
    sa = scene_make(&a.g, 1, 16, 0);
    sb = scene_make(&bent.g, 1, 16, 0);
    CHECK(sa && sb);
    if (sa) {
        /* the closed form, seen along z: every pixel centre inside the unit
           square has a chord of exactly 1 */
        dvr_render_desc rd = desc_make(&views[0], tf_const, 1, DVR_PREVIEW_MODELS, 0.0);
        float *img = render(sa, &rd, 48, 48, NULL);
        double ppu = 1.2 * 48 / sqrt(3.0), want = -expm1(-tf_const[0].tau), worst = 0;
        int px, py, inside = 0;
        CHECK(img != NULL);
        for (py = 0; img && py < 48; py++)
            for (px = 0; px < 48; px++) {
                double x = 0.5 + (px + 0.5 - 24) / ppu, y = 0.5 + (py + 0.5 - 24) / ppu, d;
                const float *p = img + 4 * (py * 48 + px);
                if (x < 1e-3 || x > 1 - 1e-3 || y < 1e-3 || y > 1 - 1e-3) continue;
                inside++;
                d = fabs(p[3] - want);
                d = fmax(d, fabs(p[0] - tf_const[0].r * want));
                d = fmax(d, fabs(p[2] - tf_const[0].b * want));
                if (!(d <= worst)) worst = d;
            }
        CHECK_MSG(inside > 500 && worst <= 1e-5, "pure preview along z vs colour * (1 - exp(-tau)): worst %.3g over %d pixels",
                  worst, inside);
        free(img);
        seams(sa, tf_const, 1, views, 3, 1e-5, "constant TF, warped cube");
    }
    if (sb) seams(sb, tf_const, 1, views, 3, 1e-5, "constant TF, bent grid (curved boundary)");
    dvr_scene_destroy(sa); dvr_scene_destroy(sb);
    grid_free(&a); grid_free(&bent);
}

/* 4b. A linear field with a varying transfer function: the models are
   exact, a segment's end values come from the model and the exact segment
   rule integrates them exactly however the sight line is cut, so every
   preview equals the full render up to the float corners. On the warped
   cube, and on the unwarped 12^3 lattice, whose cell faces lie on the
   tree's split planes x, y, z = 1/2, 1/4 (so box faces coincide with grid
   polygons). */
static void test_linear_images(void)
{
    grid_buf a, u;
    dvr_scene *s, *su;
    dvr_view views[3];
    static const dvr_tf_point tf[3] = { { 0.0, 0.1, 0.2, 1.0, 0.5 }, { 1.2, 0.2, 1.0, 0.3, 2.0 }, { 3.5, 1.0, 0.3, 0.1, 3.0 } };
    views[0] = view_make(0, 0, 0, 1, 1.2);
    views[1] = view_make(-50, 35, 15, 1, 1.2);
    views[2] = view_make(30, 20, 0, 0, 1.2);
    make_box_grid(&a, 13, 0.5, 31);
    set_field(&a, f_linear);
    make_box_grid(&u, 13, 0.0, 31);
    set_field(&u, f_linear);
    s = scene_make(&a.g, 1, 16, 0);
    su = scene_make(&u.g, 1, 16, 0);
    CHECK(s && su);
    if (s) seams(s, tf, 3, views, 3, 1e-5, "linear field, ramp TF, warped cube");
    if (su) seams(su, tf, 3, views, 3, 1e-5, "linear field, ramp TF, unwarped 12^3 lattice");
    dvr_scene_destroy(s); dvr_scene_destroy(su);
    grid_free(&a); grid_free(&u);
}

/* =========================================================================
   5. Half modelled, half in detail
   ========================================================================= */
/* The unit cube as a rectilinear 17 x 9 x 9 grid (x = 0.5 is the lattice
   plane i = 8 and the root's split). s = x for x <= 0.5; beyond, a
   checkerboard A on the even k-planes is added ((i + j) even): exact for
   every model left of 0.5, wrong by about A for every node right of it
   that holds a vertex that is not one of its corners. Seen along z
   (orthographic, 48 pixels per unit, column 32 exactly on x = 0.5): at
   acceptable error 0.01 the left half is a model box and the right half is
   drawn in detail; both must equal the full render, and the border column
   must be no seam (equal to the full render, its alpha between its
   neighbours'). Pixels over a right-half node that the node list says is
   below the error would be left out of the strict check (there are none).
   The pure preview must match on the left half and differ on the right.
   Then six oblique views, whose sight lines cross the border plane: the
   whole mixed image must be the full render. */
static void test_half_and_half(void)
{
    enum { NI = 17, NJ = 9, NK = 9 };
    static const dvr_tf_point tf[2] = { { 0.0, 0.1, 0.3, 1.0, 0.5 }, { 1.3, 1.0, 0.5, 0.1, 3.0 } };
    const double A = 0.3, err_rel = 0.01;
    double ax[NI], ay[NJ], az[NK], *s = (double *)malloc(sizeof(double) * NI * NJ * NK), range, thr;
    dvr_grid g;
    dvr_scene *sc;
    dvr_scene_info in;
    dvr_view v;
    dvr_render_desc rd;
    dvr_render_stats st, stm;
    node_list L;
    unsigned char *mod;
    float *full, *mixed, *mixed8, *models;
    int i, j, k, W = 64, H = 64, px, py, pass;
    size_t n, left_bad = 0, right_model = 0;
    for (i = 0; i < NI; i++) ax[i] = i / 16.0;
    for (j = 0; j < NJ; j++) ay[j] = j / 8.0;
    for (k = 0; k < NK; k++) az[k] = k / 8.0;
    for (k = 0; k < NK; k++)
        for (j = 0; j < NJ; j++)
            for (i = 0; i < NI; i++)
                s[i + NI * (j + NJ * k)] = ax[i] + (i > 8 && (i + j) % 2 == 0 && k % 2 == 0 ? A : 0);
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_RECTILINEAR; g.type = DVR_TYPE_FLOAT64;
    g.ni = NI; g.nj = NJ; g.nk = NK; g.x = ax; g.y = ay; g.z = az; g.scalar = s;
    sc = scene_make(&g, 1, 32, 0);
    CHECK(sc != NULL);
    if (!sc) { free(s); return; }
    dvr_scene_get_info(sc, &in);
    range = in.scalar_range[1] - in.scalar_range[0];
    thr = err_rel * range;
    L = nodes_of(sc);
    mod = (unsigned char *)calloc(L.n + 1, 1);
    simulate_mixed(&L, thr, mod);
    /* the premise: models left of 0.5 are exact; which nodes right of it
       would be modelled (their pixels are left out of the strict check) */
    for (n = 0; n < L.n; n++) {
        if (L.v[n].region[3] <= 0.5 && !(L.v[n].error <= 1e-5 * range)) left_bad++;
        if (mod[n] && L.v[n].region[3] > 0.5) right_model++;
    }
    CHECK_MSG(left_bad == 0, "%zu nodes in x <= 0.5 (where s = x) have error > 1e-5 * range", left_bad);
    printf("half and half: %zu nodes, range %.3g, threshold %.3g; %zu nodes right of 0.5 are below it\n", L.n, range, thr,
           right_model);

    /* 48 pixels per unit; half a pixel's shift puts column 32 on x = 0.5 */
    memset(&v, 0, sizeof v);
    v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    v.scale = 48.0 * sqrt(3.0) / H;
    v.translate[0] = 0.5 / 48;
    rd = desc_make(&v, tf, 2, DVR_PREVIEW_OFF, 0);
    full = render(sc, &rd, W, H, NULL);
    rd.preview = DVR_PREVIEW_MIXED;
    rd.preview_error = err_rel;
    mixed = render(sc, &rd, W, H, &st);
    rd.preview_box_pixels = 8;
    mixed8 = render(sc, &rd, W, H, NULL);
    rd.preview_box_pixels = 0;
    rd.preview = DVR_PREVIEW_MODELS;
    models = render(sc, &rd, W, H, &stm);
    CHECK(full && mixed && mixed8 && models);
    if (full && mixed && mixed8 && models) {
        printf("half and half: mixed models %llu nodes in %llu boxes; models mode %llu nodes in %llu boxes\n",
               (unsigned long long)st.nodes_modelled, (unsigned long long)st.model_boxes,
               (unsigned long long)stm.nodes_modelled, (unsigned long long)stm.model_boxes);
        CHECK_MSG(st.nodes_modelled > 0, "mixed at error %g models nothing", err_rel);
        for (pass = 0; pass < 3; pass++) {
            const float *img = pass == 0 ? mixed : pass == 1 ? mixed8 : models;
            const char *name = pass == 0 ? "mixed" : pass == 1 ? "mixed, 8-pixel boxes" : "models";
            double wl = 0, wr = 0, wb = 0, er = 0;
            int nl = 0, nr = 0, nb = 0, skipped = 0, order_bad = 0;
            for (py = 0; py < H; py++)
                for (px = 0; px < W; px++) {
                    double x = 0.5 + (px - 32) / 48.0, y = 0.5 + (py + 0.5 - 32) / 48.0, d = 0;
                    const float *a = full + 4 * (py * W + px), *b = img + 4 * (py * W + px);
                    int c, covered = 0;
                    for (c = 0; c < 4; c++) d = fmax(d, fabs((double)a[c] - b[c]));
                    if (d != d) d = HUGE_VAL;
                    if (px == 32) {                 /* the border column */
                        const float *l = img + 4 * (py * W + 31), *r = img + 4 * (py * W + 33);
                        double lo = fmin(l[3], r[3]), hi = fmax(l[3], r[3]);
                        nb++;
                        if (d > wb) wb = d;
                        if (!(b[3] >= lo - 1e-6 && b[3] <= hi + 1e-6)) order_bad++;
                        continue;
                    }
                    if (x < 0.5) {
                        nl++;
                        if (d > wl) wl = d;
                        continue;
                    }
                    if (pass == 2) {                /* models everywhere: only reported */
                        er = fmax(er, d);
                        nr++;
                        continue;
                    }
                    for (n = 0; n < L.n && !covered; n++)
                        if (mod[n] && L.v[n].region[3] > 0.5 && x >= L.v[n].region[0] && x <= L.v[n].region[3]
                            && y >= L.v[n].region[1] && y <= L.v[n].region[4])
                            covered = 1;
                    if (covered) { skipped++; continue; }
                    nr++;
                    if (d > wr) wr = d;
                }
            printf("half and half, %s: max |diff| vs full: left half %.3g (%d px), border column %.3g (%d px), "
                   "right half %.3g (%d px, %d left out)%s\n", name, wl, nl, wb, nb, pass == 2 ? er : wr, nr, skipped,
                   pass == 2 ? " [models mode: right half only reported]" : "");
            CHECK_MSG(wl <= 1e-5, "%s: the linear half (modelled exactly) differs from the full render by %.3g", name, wl);
            CHECK_MSG(wb <= 1e-5, "%s: the border column x = 0.5 differs from the full render by %.3g", name, wb);
            CHECK_MSG(order_bad == 0, "%s: %d border pixels outside the alpha range of their neighbours (a seam)", name,
                      order_bad);
            if (pass < 2) {
                CHECK_MSG(wr <= 1e-5, "%s: the nonlinear half (drawn in detail) differs from the full render by %.3g",
                          name, wr);
                CHECK_MSG(nr > 600, "%s: only %d pixels of the nonlinear half checked", name, nr);
            }
        }
        /* the models mode must differ in the nonlinear half, or the test
           shows nothing */
        CHECK_MSG(stm.nodes_modelled > st.nodes_modelled && max_diff(full, models, (size_t)W * H * 4) > 1e-3,
                  "the models mode should model the nonlinear half too (and it should show)");
    }
    {   /* Seen from anywhere, the mixed preview is the full render: what is
           modelled is modelled exactly, the rest is drawn in detail, and the
           sight lines now cross the border plane x = 0.5, where the left
           box's face meets the polygons of the lattice plane i = 8. */
        static const double rot[3][3] = { { 30, 20, 0 }, { -50, 35, 15 }, { 10, -70, 0 } };
        int r, ortho;
        for (ortho = 0; ortho < 2; ortho++)
            for (r = 0; r < 3; r++) {
                dvr_view vo = view_make(rot[r][0], rot[r][1], rot[r][2], ortho, 1.2);
                dvr_render_desc ro = desc_make(&vo, tf, 2, DVR_PREVIEW_OFF, 0);
                dvr_render_stats so;
                float *f0 = render(sc, &ro, 48, 48, NULL), *f1;
                char what[160];
                ro.preview = DVR_PREVIEW_MIXED;
                ro.preview_error = err_rel;
                f1 = render(sc, &ro, 48, 48, &so);
                snprintf(what, sizeof what, "half and half, mixed %g, %s view (%g, %g, %g), %llu nodes modelled", err_rel,
                         ortho ? "orthographic" : "perspective", rot[r][0], rot[r][1], rot[r][2],
                         (unsigned long long)so.nodes_modelled);
                expect_same(f0, f1, 48, 48, 1e-5, what);
                if (f1) CHECK(so.nodes_modelled > 0);
                free(f0); free(f1);
            }
    }
    free(full); free(mixed); free(mixed8); free(models);
    free(mod); free(L.v);
    dvr_scene_destroy(sc);
    free(s);
}

/* =========================================================================
   6. Threads
   ========================================================================= */
static void test_threads(void)
{
    grid_buf b;
    dvr_scene *s;
    int m, W = 64, H = 48;
    make_box_grid(&b, 15, 0.5, 41);
    set_field(&b, f_wavy);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    for (m = 0; s && m < 2; m++) {
        dvr_view v = view_make(35, -20, 5, 0, 1.1);
        dvr_render_desc rd = desc_make(&v, tf_ramp, 3, m ? DVR_PREVIEW_MODELS : DVR_PREVIEW_MIXED, 0.05);
        dvr_render_stats s1, s3;
        float *a, *c;
        rd.thread_count = 1;
        a = render(s, &rd, W, H, &s1);
        rd.thread_count = 3;
        c = render(s, &rd, W, H, &s3);
        CHECK(a && c);
        if (a && c) {
            CHECK_MSG(memcmp(a, c, (size_t)W * H * 4 * sizeof(float)) == 0,
                      "%s preview: 1 and 3 threads differ (max %.3g)", m ? "models" : "mixed",
                      max_diff(a, c, (size_t)W * H * 4));
            CHECK(s1.nodes_modelled > 0 && s1.nodes_modelled == s3.nodes_modelled);
            printf("threads, %s: %d and %d workers, %llu nodes modelled, identical: %s\n", m ? "models" : "mixed",
                   s1.threads, s3.threads, (unsigned long long)s1.nodes_modelled,
                   memcmp(a, c, (size_t)W * H * 4 * sizeof(float)) ? "no" : "yes");
        }
        free(a); free(c);
    }
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* The models do not depend on how many workers build them: every node's region, corners, error and
   data range are the same bits for 1, 2, 3 and 7 workers, on a warped grid with holes in its
   IBLANK, a bent grid that leaves corners outside the data (the least-squares fits), tetrahedra,
   and the three together (overlapping). */
static void test_build_threads(void)
{
    grid_buf a, b, c;
    dvr_grid all[3];
    make_box_grid(&a, 14, 0.5, 7);
    set_field(&a, f_wavy);
    make_bent_grid(&b, 12);
    set_field(&b, f_smooth);
    make_tets(&c, 6);
    all[0] = a.g; all[1] = b.g; all[2] = c.g;
    static const char *names[4] = { "warped grid", "bent grid", "tetrahedra", "all three" };
    for (int k = 0; k < 4; k++) {
        node_list ref;
        memset(&ref, 0, sizeof ref);
        for (int t = 0; t < 4; t++) {
            static const int threads[4] = { 1, 2, 3, 7 };
            dvr_scene_desc d;
            dvr_scene *s = NULL;
            dvr_error err;
            memset(&d, 0, sizeof d);
            d.grids = k < 3 ? &all[k] : all;
            d.grid_count = k < 3 ? 1 : 3;
            d.kdtree_leaf_size = 8;
            d.hierarchy = DVR_HIERARCHY_AT_CREATE;
            d.thread_count = threads[t];
            CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK);
            if (!s) continue;
            node_list l = nodes_of(s);
            if (t == 0) {
                ref = l;
                CHECK_MSG(ref.n > 20, "%s: only %zu nodes", names[k], ref.n);
            } else {
                size_t differ = 0;
                for (size_t i = 0; i < l.n && i < ref.n; i++)
                    if (memcmp(l.v[i].region, ref.v[i].region, sizeof ref.v[i].region)
                        || memcmp(l.v[i].corner, ref.v[i].corner, sizeof ref.v[i].corner)
                        || memcmp(&l.v[i].error, &ref.v[i].error, sizeof(double))
                        || memcmp(&l.v[i].data_min, &ref.v[i].data_min, sizeof(double))
                        || memcmp(&l.v[i].data_max, &ref.v[i].data_max, sizeof(double)))
                        differ++;
                CHECK_MSG(l.n == ref.n && differ == 0, "%s: %d workers give %zu nodes (1 worker %zu), %zu differ",
                          names[k], threads[t], l.n, ref.n, differ);
                free(l.v);
            }
            dvr_scene_destroy(s);
        }
        free(ref.v);
    }
    dvr_scene_desc d;
    dvr_scene *s = NULL;
    dvr_error err;
    memset(&d, 0, sizeof d);
    d.grids = all; d.grid_count = 1; d.thread_count = -1;
    CHECK_MSG(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && !s, "thread_count -1 is refused");
    grid_free(&a); grid_free(&b); grid_free(&c);
}

/* =========================================================================
   7. Restrict box
   ========================================================================= */
static void test_restrict_box(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_view views[3];
    int i;
    make_box_grid(&b, 13, 0.5, 51);
    set_field(&b, f_wavy);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    views[0] = view_make(0, 0, 0, 1, 1.0);
    views[1] = view_make(-50, 35, 15, 1, 1.0);
    views[2] = view_make(30, 20, 0, 0, 1.0);
    for (i = 0; i < 3; i++) {
        /* half the scene, its faces on no node's border */
        views[i].has_restrict_box = 1;
        views[i].restrict_box[0] = 0.1; views[i].restrict_box[1] = 0.15; views[i].restrict_box[2] = 0.2;
        views[i].restrict_box[3] = 0.63; views[i].restrict_box[4] = 0.93; views[i].restrict_box[5] = 0.97;
    }
    if (s) seams(s, tf_const, 1, views, 3, 1e-5, "restrict box, constant TF");
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* =========================================================================
   8. A surface inside a modelled region
   ========================================================================= */
static void test_surface(void)
{
    grid_buf b;
    double sx[4] = { 0.2, 0.8, 0.8, 0.2 }, sy[4] = { 0.2, 0.2, 0.8, 0.8 }, sz[4] = { 0.35, 0.37, 0.33, 0.35 };
    int tris[6] = { 0, 1, 2, 0, 2, 3 };
    dvr_grid g[2];
    dvr_scene *s;
    dvr_view views[3];
    make_box_grid(&b, 13, 0.5, 61);
    set_field(&b, f_wavy);
    g[0] = b.g;
    memset(&g[1], 0, sizeof g[1]);
    g[1].kind = DVR_GRID_SURFACE; g[1].type = DVR_TYPE_FLOAT64;
    g[1].point_count = 4; g[1].x = sx; g[1].y = sy; g[1].z = sz;
    g[1].triangle_count = 2; g[1].triangles = tris;
    g[1].color[0] = 0.9f; g[1].color[1] = 0.5f; g[1].color[2] = 0.1f; g[1].color[3] = 1.0f;
    s = scene_make(g, 2, 16, 0);
    CHECK(s != NULL);
    views[0] = view_make(0, 0, 0, 1, 1.2);
    views[1] = view_make(20, 0, 0, 1, 1.2);
    views[2] = view_make(30, 20, 0, 0, 1.2);
    if (s) {
        /* the surface is there in a preview that models everything */
        dvr_render_desc rd = desc_make(&views[0], tf_const, 1, DVR_PREVIEW_MIXED, 2.0);
        float *img = render(s, &rd, 48, 48, NULL);
        int i, opaque = 0;
        for (i = 0; img && i < 48 * 48; i++) opaque += img[4 * i + 3] > 0.999f;
        CHECK_MSG(opaque > 200, "the opaque surface covers %d pixels of the preview", opaque);
        free(img);
        seams(s, tf_const, 1, views, 3, 1e-5, "opaque surface, constant TF");
    }
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* =========================================================================
   9. An IBLANK hole stays empty
   ========================================================================= */
static void test_iblank_hole(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_scene_info in;
    dvr_view views[3];
    int n = 9, i, j, k;
    make_box_grid(&b, n, 0.4, 71);
    set_field(&b, f_wavy);
    b.iblank = (int *)malloc(sizeof(int) * n * n * n);
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)      /* vertices 3..4 blanked: 27 cells */
                b.iblank[i + n * (j + n * k)] = !(i >= 3 && i <= 4 && j >= 3 && j <= 4 && k >= 3 && k <= 4);
    b.g.iblank = b.iblank;
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    if (!s) { grid_free(&b); return; }
    dvr_scene_get_info(s, &in);
    CHECK(in.hole_cell_count == 27);
    views[0] = view_make(0, 0, 0, 1, 1.2);
    views[1] = view_make(30, 20, 0, 0, 1.2);
    views[2] = view_make(-50, 35, 15, 1, 1.2);
    {
        /* the hole shows in the full render: the centre pixel along z has
           less than a full chord */
        dvr_render_desc rd = desc_make(&views[0], tf_const, 1, DVR_PREVIEW_MIXED, 2.0);
        float *img = render(s, &rd, 48, 48, NULL);
        double full_chord = -expm1(-tf_const[0].tau);
        CHECK(img != NULL);
        if (img) CHECK_MSG(img[4 * (24 * 48 + 24) + 3] < full_chord - 0.05, "the hole is not empty in the preview: alpha %.4f",
                           img[4 * (24 * 48 + 24) + 3]);
        free(img);
    }
    seams(s, tf_const, 1, views, 3, 1e-5, "IBLANK hole, constant TF");
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* =========================================================================
   10. Cancelling a preview
   ========================================================================= */
typedef struct { int calls, cancel_at; double last; } progress_log;

static int on_progress(double fraction, void *user)
{
    progress_log *p = (progress_log *)user;
    p->calls++;
    p->last = fraction;
    return p->calls >= p->cancel_at;
}

static void test_cancel(void)
{
    grid_buf b;
    dvr_scene *s;
    dvr_view v = view_make(30, 20, 0, 0, 1.0);
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    float *px = (float *)calloc(64 * 64 * 4, sizeof(float)), *ref;
    progress_log log;
    dvr_result r;
    make_box_grid(&b, 11, 0.5, 81);
    set_field(&b, f_wavy);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    if (!s) { free(px); grid_free(&b); return; }
    rd = desc_make(&v, tf_ramp, 3, DVR_PREVIEW_MIXED, 0.05);
    ref = render(s, &rd, 64, 64, NULL);
    rd.progress = on_progress;
    rd.progress_user = &log;
    im.width = 64; im.height = 64; im.rgba = px;
    /* cancelled at the first report */
    memset(&log, 0, sizeof log);
    log.cancel_at = 1;
    memset(&err, 0, sizeof err);
    r = dvr_render(s, &rd, &im, NULL, &err);
    CHECK_MSG(r == DVR_ERROR_CANCELLED && err.code == DVR_ERROR_CANCELLED && err.message[0],
              "cancelled preview returned %d (%s), %d progress calls", (int)r, err.message, log.calls);
    /* a callback that never cancels changes nothing */
    memset(&log, 0, sizeof log);
    log.cancel_at = 1 << 30;
    rd.preview = DVR_PREVIEW_MODELS;
    r = dvr_render(s, &rd, &im, NULL, &err);
    CHECK(r == DVR_OK && log.calls > 0 && log.last == 1.0);
    rd.preview = DVR_PREVIEW_MIXED;
    r = dvr_render(s, &rd, &im, NULL, &err);
    CHECK(r == DVR_OK && ref && memcmp(ref, px, 64 * 64 * 4 * sizeof(float)) == 0);
    free(ref); free(px);
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* =========================================================================
   11. Errors: refused with a message, never a crash
   ========================================================================= */
typedef struct { int calls, stop_after; int has_model; } visit_count;

static int count_nodes(const dvr_node_info *nd, void *user)
{
    visit_count *c = (visit_count *)user;
    c->calls++;
    c->has_model += nd->has_model != 0;
    return c->stop_after && c->calls >= c->stop_after;
}

static void expect_refused(const dvr_scene *s, dvr_preview mode, double error, const char *what)
{
    dvr_view v = view_make(20, 10, 0, 0, 1.0);
    dvr_render_desc rd = desc_make(&v, tf_const, 1, mode, error);
    dvr_image im;
    dvr_error err;
    dvr_result r;
    float px[16 * 16 * 4];
    im.width = 16; im.height = 16; im.rgba = px;
    memset(&err, 0, sizeof err);
    r = dvr_render(s, &rd, &im, NULL, &err);
    CHECK_MSG(r != DVR_OK && err.code == r && err.message[0], "%s: returned %d, message \"%s\"", what, (int)r, err.message);
    if (r != DVR_OK) printf("refused (%s): %s: %s\n", what, dvr_result_string(r), err.message);
    CHECK(dvr_render(s, &rd, &im, NULL, NULL) != DVR_OK);      /* no error struct: no crash */
}

static void test_errors(void)
{
    grid_buf b;
    dvr_scene *plain, *nomodels, *notree;
    dvr_scene_info in;
    visit_count vc;
    dvr_view v = view_make(20, 10, 0, 0, 1.0);
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    float px[16 * 16 * 4];
    make_box_grid(&b, 7, 0.4, 91);
    set_field(&b, f_wavy);
    plain = scene_make(&b.g, 1, 8, 0);
    nomodels = scene_make(&b.g, 1, 8, 1);
    notree = scene_make(&b.g, 1, -1, 0);
    CHECK(plain && nomodels && notree);
    if (!plain || !nomodels || !notree) goto done;
    im.width = 16; im.height = 16; im.rgba = px;

    /* no models: none reported, previews refused, the full render works */
    dvr_scene_get_info(nomodels, &in);
    CHECK(in.models_bytes == 0 && in.kdtree_nodes > 0);
    memset(&vc, 0, sizeof vc);
    dvr_scene_visit_nodes(nomodels, count_nodes, &vc);
    CHECK_MSG(vc.calls == (int)in.kdtree_nodes && vc.has_model == 0, "no_models: %d nodes visited, %d with a model",
              vc.calls, vc.has_model);
    expect_refused(nomodels, DVR_PREVIEW_MIXED, 0.1, "no_models, mixed 0.1");
    expect_refused(nomodels, DVR_PREVIEW_MODELS, 0.1, "no_models, models 0.1");
    expect_refused(nomodels, DVR_PREVIEW_MIXED, 0.0, "no_models, mixed 0");
    rd = desc_make(&v, tf_const, 1, DVR_PREVIEW_OFF, 0);
    CHECK(dvr_render(nomodels, &rd, &im, NULL, &err) == DVR_OK);

    /* no tree: no nodes, previews refused */
    dvr_scene_get_info(notree, &in);
    CHECK(in.kdtree_nodes == 0 && in.models_bytes == 0);
    memset(&vc, 0, sizeof vc);
    dvr_scene_visit_nodes(notree, count_nodes, &vc);
    CHECK(vc.calls == 0);
    expect_refused(notree, DVR_PREVIEW_MIXED, 0.1, "no tree, mixed");
    expect_refused(notree, DVR_PREVIEW_MODELS, 0.1, "no tree, models");
    CHECK(dvr_render(notree, &rd, &im, NULL, &err) == DVR_OK);

    /* bad acceptable errors and modes */
    expect_refused(plain, DVR_PREVIEW_MIXED, -0.1, "negative error");
    expect_refused(plain, DVR_PREVIEW_MODELS, -1e-300, "tiny negative error");
    expect_refused(plain, DVR_PREVIEW_MIXED, NAN, "NaN error");
    expect_refused(plain, DVR_PREVIEW_MODELS, NAN, "NaN error, models");
    expect_refused(plain, (dvr_preview)7, 0.1, "preview mode 7");
    expect_refused(plain, (dvr_preview)-1, 0.1, "preview mode -1");
    {   /* a negative box size: either refused with a message or drawn, never a crash */
        dvr_result r;
        rd = desc_make(&v, tf_const, 1, DVR_PREVIEW_MIXED, 0.5);
        rd.preview_box_pixels = -3;
        memset(&err, 0, sizeof err);
        r = dvr_render(plain, &rd, &im, NULL, &err);
        CHECK(r == DVR_OK || err.message[0]);
        printf("preview_box_pixels -3: %s%s%s\n", dvr_result_string(r), r ? ": " : "", r ? err.message : "");
    }
    /* and the plain scene does render previews; the visitor stops when asked */
    rd = desc_make(&v, tf_const, 1, DVR_PREVIEW_MIXED, 0.1);
    CHECK(dvr_render(plain, &rd, &im, NULL, &err) == DVR_OK);
    memset(&vc, 0, sizeof vc);
    vc.stop_after = 1;
    dvr_scene_visit_nodes(plain, count_nodes, &vc);
    CHECK(vc.calls == 1 && vc.has_model == 1);
done:
    dvr_scene_destroy(plain); dvr_scene_destroy(nomodels); dvr_scene_destroy(notree);
    grid_free(&b);
}


/* =========================================================================
   12. The optical measure (DVR_PREVIEW_OPTICAL)
   ========================================================================= */
/* Which nodes a preview draws by their model is compared node by node with
   the test's own top-down walk of the documented definitions: the optical
   measure below, and the scalar one (a node's error below the acceptable
   error times the scalar range). A count alone would let a render model
   the wrong nodes, as long as it modelled as many. */
/* The measure as documented, recomputed from the node's public fields: the
   error times the steepest slope of the transfer function (extinction, and
   colour times the largest extinction) over [lowest - error, highest +
   error] of the node's data and corners, times the region's diagonal;
   infinite for a step inside; 0 when the interval is clear. */
static double optical_measure(const dvr_node_info *nd, const dvr_tf_point *tf, size_t n)
{
    double lo = nd->data_min, hi = nd->data_max, e = nd->error, s_tau = 0, s_col = 0, tau_max = 0, d = 0;
    size_t i;
    int k;
    for (k = 0; k < 8; k++) {
        if (nd->corner[k] < lo) lo = nd->corner[k];
        if (nd->corner[k] > hi) hi = nd->corner[k];
    }
    lo -= e;
    hi += e;
    for (i = 0; i < n; i++) {                     /* extinction over the interval */
        double v = tf[i].value < lo ? lo : tf[i].value > hi ? hi : tf[i].value;
        double t;
        size_t j = 0;
        while (j + 1 < n && tf[j + 1].value < v) j++;
        if (v <= tf[0].value) t = tf[0].tau;
        else if (v >= tf[n - 1].value) t = tf[n - 1].tau;
        else t = tf[j].tau + (tf[j + 1].tau - tf[j].tau) * (v - tf[j].value) / (tf[j + 1].value - tf[j].value);
        if (t > tau_max) tau_max = t;
    }
    for (i = 0; i + 1 < n; i++) {
        double dv = tf[i + 1].value - tf[i].value, dt, dc;
        if (tf[i + 1].value < lo || tf[i].value > hi) continue;
        dt = fabs(tf[i + 1].tau - tf[i].tau);
        dc = fmax(fabs(tf[i + 1].r - tf[i].r), fmax(fabs(tf[i + 1].g - tf[i].g), fabs(tf[i + 1].b - tf[i].b)));
        if (dt == 0 && dc == 0) continue;
        if (!(dv > 0)) return HUGE_VAL;
        s_tau = fmax(s_tau, dt / dv);
        s_col = fmax(s_col, dc / dv);
    }
    if (s_tau == 0 && tau_max == 0) return 0;
    for (k = 0; k < 3; k++) d += (nd->region[k + 3] - nd->region[k]) * (nd->region[k + 3] - nd->region[k]);
    return e * (s_tau + s_col * tau_max) * sqrt(d);
}

/* Top-down, as simulate_mixed, with the optical measure. Marks the nodes
   drawn by their model (if `modelled`); returns how many. */
static size_t simulate_optical(const node_list *L, const dvr_tf_point *tf, size_t n, double below,
                               unsigned char *modelled)
{
    size_t i, count = 0;
    int skip_below = -1;
    for (i = 0; i < L->n; i++) {
        const dvr_node_info *nd = &L->v[i];
        if (modelled) modelled[i] = 0;
        if (skip_below >= 0 && nd->depth > skip_below) continue;
        skip_below = -1;
        if (optical_measure(nd, tf, n) < below) {
            if (modelled) modelled[i] = 1;
            count++;
            skip_below = nd->depth;
        }
    }
    return count;
}

/* The nodes a render drew by their model, node by node. There is no public
   way to ask, but the test includes the implementation: it runs the
   render's own steps on a frame (dvr__frame_init and dvr__scan, which is
   all dvr_render does once it has checked its arguments) and copies the
   frame's per-node marks (1: drawn by its model in this render) before
   the frame is freed. Returns the image as render() does, and the marks
   in `marks` (node_count bytes, in prefix order like the node list). */
static float *render_marks(const dvr_scene *s, const dvr_render_desc *rd, int W, int H, dvr_render_stats *st,
                           unsigned char *marks)
{
    float *rgba = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr__frame f;
    dvr_image im;
    dvr_error err;
    dvr_result r;
    im.width = W; im.height = H; im.rgba = rgba;
    memset(marks, 0, s->node_count);
    dvr_render_desc rr;
    memset(&f, 0, sizeof f);
    r = dvr_render_desc_resolve(s, rd, &rr, &err);
    if (r == DVR_OK) r = dvr__frame_init(&f, s, &rr, &im, &err);
    if (r == DVR_OK) r = dvr__scan(&f, &err);
    if (r == DVR_OK && f.modelled) memcpy(marks, f.modelled, s->node_count);
    if (st) *st = f.stats;
    dvr__frame_free(&f);
#ifndef DVR_NO_THREADS
    if (f.threads > 1) pthread_mutex_destroy(&f.lock);
#endif
    if (r != DVR_OK) {
        fprintf(stderr, "render (marks, preview %d, error %g): %s\n", (int)rd->preview, rd->preview_error, err.message);
        free(rgba);
        return NULL;
    }
    return rgba;
}

/* The render's marks against the definition's, node by node; `measure`
   gives each node's measure for the message. Returns the nodes that differ. */
static size_t compare_marks(const node_list *L, const unsigned char *want, const unsigned char *got,
                            double (*measure)(const dvr_node_info *, const void *), const void *ctx, double below,
                            const char *what)
{
    size_t i, extra = 0, missing = 0, first = (size_t)-1;
    for (i = 0; i < L->n; i++) {
        if (got[i] && !want[i]) extra++;
        if (want[i] && !got[i]) missing++;
        if (got[i] != want[i] && first == (size_t)-1) first = i;
    }
    CHECK_MSG(first == (size_t)-1, "%s: the render drew %zu nodes by their model that the definition does not "
              "select, and %zu that it selects in detail; first: node %zu (depth %d, measure %.6g, acceptable %.6g): "
              "expected %s, found %s",
              what, extra, missing, first, L->v[first].depth, measure(&L->v[first], ctx), below,
              want[first] ? "modelled" : "not modelled", got[first] ? "modelled" : "not modelled");
    return extra + missing;
}

typedef struct { const dvr_tf_point *tf; size_t n; } tf_ctx;
static double measure_optical(const dvr_node_info *nd, const void *ctx)
{
    const tf_ctx *c = (const tf_ctx *)ctx;
    return optical_measure(nd, c->tf, c->n);
}
static double measure_scalar(const dvr_node_info *nd, const void *ctx)
{
    (void)ctx;
    return nd->error;
}

/* A preview rendered with the marks: the marks against `want` with the
   tree's culling (no_culling 0; the view holds the whole scene, so nothing
   is culled) and without it (no_culling 1, where the traversal tests only
   the measure), and the render of the marks is the public render's, image
   and count. Returns the image of the no_culling 0 render; *differ counts
   the nodes that differ in either. */
static float *preview_marks(const dvr_scene *s, const dvr_render_desc *rd0, int W, int H, const node_list *L,
                            const unsigned char *want, double (*measure)(const dvr_node_info *, const void *),
                            const void *ctx, double below, const char *what, dvr_render_stats *st, size_t *differ)
{
    unsigned char *got = (unsigned char *)calloc(L->n + 1, 1);
    dvr_render_desc rd = *rd0;
    dvr_render_stats pst;
    float *img, *pub, *img1;
    char name[200];
    size_t n = (size_t)W * H * 4;
    *differ = 0;
    rd.no_culling = 0;
    img = render_marks(s, &rd, W, H, st, got);
    pub = render(s, &rd, W, H, &pst);
    CHECK(img && pub);
    if (img && pub)
        CHECK_MSG(memcmp(img, pub, n * sizeof(float)) == 0 && st->nodes_modelled == pst.nodes_modelled,
                  "%s: the render read for its marks is not dvr_render's (%zu values differ; %llu vs %llu nodes "
                  "modelled)", what, floats_differing(img, pub, n), (unsigned long long)st->nodes_modelled,
                  (unsigned long long)pst.nodes_modelled);
    snprintf(name, sizeof name, "%s, no_culling 0", what);
    if (img) *differ += compare_marks(L, want, got, measure, ctx, below, name);
    rd.no_culling = 1;
    img1 = render_marks(s, &rd, W, H, NULL, got);
    CHECK(img1 != NULL);
    snprintf(name, sizeof name, "%s, no_culling 1", what);
    if (img1) *differ += compare_marks(L, want, got, measure, ctx, below, name);
    free(pub);
    free(img1);
    free(got);
    return img;
}

static void test_optical(void)
{
    static const double errs[] = { 3, 1, 0.3, 0.1, 0.03, 0.01, 0 }, errs_scalar[] = { 0.3, 0.1, 0.03, 0.01, 0.003 };
    /* a step at 0.6 inside the values: nodes whose values straddle it are never modelled */
    static const dvr_tf_point tf_step[3] = { { -1.0, 0.1, 0.2, 1.0, 0.5 }, { 0.6, 0.1, 0.2, 1.0, 0.5 },
                                             { 0.6, 1.0, 0.4, 0.1, 3.0 } };
    grid_buf b;
    dvr_scene *s;
    dvr_view v = view_make(30, -25, 0, 0, 0.8);
    dvr_render_stats st;
    dvr_scene_info in;
    node_list L;
    unsigned char *mine;
    float *full;
    double prev = HUGE_VAL;
    int W = 64, H = 64;
    size_t k, n = (size_t)W * H * 4;
    make_box_grid(&b, 17, 0.5, 5);
    set_field(&b, f_smooth);
    s = scene_make(&b.g, 1, 8, 0);          /* leaves of 8 faces: small enough for error 0.003 to model some */
    CHECK(s != NULL);
    if (!s) {
        grid_free(&b);
        return;
    }
    dvr_scene_get_info(s, &in);
    L = nodes_of(s);
    mine = (unsigned char *)calloc(L.n + 1, 1);
    {
        dvr_render_desc rd = desc_make(&v, tf_ramp, 3, DVR_PREVIEW_OFF, 0);
        full = render(s, &rd, W, H, NULL);
    }
    CHECK(full != NULL);
    /* the image error falls as the acceptable error falls; the nodes
       modelled are, node for node, those the documented measure selects */
    for (k = 0; full && k < sizeof errs / sizeof errs[0]; k++) {
        dvr_render_desc rd = desc_make(&v, tf_ramp, 3, DVR_PREVIEW_MIXED, errs[k]);
        float *img;
        double r;
        size_t want = simulate_optical(&L, tf_ramp, 3, errs[k], mine), differ;
        char what[80];
        tf_ctx ctx;
        ctx.tf = tf_ramp; ctx.n = 3;
        snprintf(what, sizeof what, "optical, error %g", errs[k]);
        rd.preview_measure = DVR_PREVIEW_OPTICAL;
        img = preview_marks(s, &rd, W, H, &L, mine, measure_optical, &ctx, errs[k], what, &st, &differ);
        CHECK(img != NULL);
        if (!img) continue;
        r = rmse(full, img, n);
        printf("  optical measure, error %-5g rmse %.3e  nodes_modelled %4llu (the measure selects %4zu; nodes that "
               "differ %zu)\n", errs[k], r, (unsigned long long)st.nodes_modelled, want, differ);
        CHECK_MSG(r <= prev + 1e-6, "optical: RMSE rose from %.3e to %.3e as the error fell to %g", prev, r, errs[k]);
        CHECK_MSG(st.nodes_modelled == want, "optical, error %g: %llu nodes modelled, the measure selects %zu",
                  errs[k], (unsigned long long)st.nodes_modelled, want);
        if (errs[k] == 0) CHECK_MSG(max_diff(full, img, n) == 0, "optical at error 0 is not the full render");
        prev = r;
        free(img);
    }
    CHECK(prev == 0);
    /* a step inside the values: the nodes that straddle it stay in detail
       at any acceptable error, the others are modelled */
    {
        dvr_render_desc rd = desc_make(&v, tf_step, 3, DVR_PREVIEW_MIXED, 1e6);
        float *img;
        size_t want = simulate_optical(&L, tf_step, 3, 1e6, mine), differ;
        tf_ctx ctx;
        ctx.tf = tf_step; ctx.n = 3;
        rd.preview_measure = DVR_PREVIEW_OPTICAL;
        img = preview_marks(s, &rd, W, H, &L, mine, measure_optical, &ctx, 1e6, "optical, step", &st, &differ);
        CHECK(img != NULL);
        CHECK_MSG(st.nodes_modelled == want && want > 1, "optical, step: %llu nodes modelled, the measure selects %zu",
                  (unsigned long long)st.nodes_modelled, want);
        if (img) {
            for (k = 0; k < n; k++)
                if (!(img[k] >= 0 && img[k] <= 1)) break;
            CHECK_MSG(k == n, "optical, step: a value outside [0, 1] at %zu", k);
        }
        free(img);
    }
    /* clear over every value the scene holds: the root is drawn by its model */
    {
        dvr_tf_point clear[2];
        dvr_render_desc rd;
        float *img;
        clear[0].value = in.scalar_range[0] - 1;
        clear[1].value = in.scalar_range[1] + 1;
        clear[0].r = clear[1].r = 1; clear[0].g = clear[1].g = 0.5; clear[0].b = clear[1].b = 0.2;
        clear[0].tau = clear[1].tau = 0;
        rd = desc_make(&v, clear, 2, DVR_PREVIEW_MIXED, 1e-12);
        rd.preview_measure = DVR_PREVIEW_OPTICAL;
        {
            size_t differ;
            tf_ctx ctx;
            ctx.tf = clear; ctx.n = 2;
            simulate_optical(&L, clear, 2, 1e-12, mine);
            img = preview_marks(s, &rd, W, H, &L, mine, measure_optical, &ctx, 1e-12, "optical, clear", &st, &differ);
        }
        CHECK(img != NULL);
        CHECK_MSG(st.nodes_modelled == 1 && st.model_boxes >= 1, "optical, clear: %llu nodes modelled, expected the root",
                  (unsigned long long)st.nodes_modelled);
        if (img) {                                 /* zero extinction: nothing is drawn */
            for (k = 0; k < n; k++)
                if (img[k] != 0) break;
            CHECK_MSG(k == n, "optical, clear: value %g at %zu, expected an empty image", k < n ? img[k] : 0.0, k);
        }
        free(img);
    }
    /* the scalar measure, node for node: a node is drawn by its model when
       its error is below the acceptable error times the scalar range, and
       then its subtree is not visited */
    for (k = 0; k < sizeof errs_scalar / sizeof errs_scalar[0]; k++) {
        dvr_render_desc rd = desc_make(&v, tf_ramp, 3, DVR_PREVIEW_MIXED, errs_scalar[k]);
        double thr = errs_scalar[k] * (in.scalar_range[1] - in.scalar_range[0]);
        size_t want = simulate_mixed(&L, thr, mine), differ;
        char what[80];
        float *img;
        snprintf(what, sizeof what, "scalar, error %g", errs_scalar[k]);
        img = preview_marks(s, &rd, W, H, &L, mine, measure_scalar, NULL, thr, what, &st, &differ);
        CHECK(img != NULL);
        printf("  scalar measure, error %-5g nodes_modelled %4llu (the measure selects %4zu; nodes that differ %zu)\n",
               errs_scalar[k], (unsigned long long)st.nodes_modelled, want, differ);
        CHECK_MSG(st.nodes_modelled == want && want > 0, "scalar, error %g: %llu nodes modelled, the measure selects %zu",
                  errs_scalar[k], (unsigned long long)st.nodes_modelled, want);
        free(img);
    }
    /* an unknown measure is refused */
    {
        dvr_render_desc rd = desc_make(&v, tf_ramp, 3, DVR_PREVIEW_MIXED, 0.1);
        dvr_image im;
        dvr_error err;
        float px[4 * 4 * 4];
        rd.preview_measure = (dvr_preview_measure)5;
        im.width = im.height = 4;
        im.rgba = px;
        err.message[0] = 0;
        CHECK(dvr_render(s, &rd, &im, NULL, &err) == DVR_ERROR_INVALID_ARGUMENT && err.message[0]);
    }
    free(full);
    free(mine);
    free(L.v);
    dvr_scene_destroy(s);
    grid_free(&b);
}


/* =========================================================================
   13. No value seams between model boxes
   ========================================================================= */
/* Where a small model box meets a larger one (a T-junction), the smaller
   node's corners on the larger one's face are taken from the larger model,
   so the field is continuous across every box border. Seen down z,
   orthographic, through a low-opacity ramp, the image is then as smooth as
   the full render's: the largest step between neighbouring pixels inside
   the cube's footprint stays at the full render's (with each node's own
   corners it is three times larger at these errors). */
static double interior_jump(const float *a, int W, int x0, int x1)
{
    double m = 0;
    int x, y;
    for (y = x0; y < x1; y++)
        for (x = x0; x < x1; x++) {
            double d1 = fabs((double)a[4 * (y * W + x) + 3] - a[4 * (y * W + x + 1) + 3]);
            double d2 = fabs((double)a[4 * (y * W + x) + 3] - a[4 * ((y + 1) * W + x) + 3]);
            if (d1 > m) m = d1;
            if (d2 > m) m = d2;
        }
    return m;
}

static void test_continuity(void)
{
    static const dvr_tf_point tf_low[2] = { { -2, 1, 1, 1, 0 }, { 3, 1, 1, 1, 1.0 } };
    static const double errs[] = { 0.1, 0.05, 0.02 };
    grid_buf b;
    dvr_scene *s;
    dvr_view v = view_make(0, 0, 0, 1, 1.0);
    float *full;
    double jf;
    int W = 128, mode;
    size_t k;
    make_box_grid(&b, 17, 0.0, 1);
    set_field(&b, f_smooth);
    s = scene_make(&b.g, 1, 16, 0);
    CHECK(s != NULL);
    if (!s) {
        grid_free(&b);
        return;
    }
    {
        dvr_render_desc rd = desc_make(&v, tf_low, 2, DVR_PREVIEW_OFF, 0);
        full = render(s, &rd, W, W, NULL);
    }
    CHECK(full != NULL);
    /* the cube spans 128 / sqrt(3) = 74 pixels around the centre: stay inside */
    jf = full ? interior_jump(full, W, 35, 92) : 0;
    for (mode = 0; full && mode < 2; mode++)
        for (k = 0; k < sizeof errs / sizeof errs[0]; k++) {
            dvr_render_desc rd = desc_make(&v, tf_low, 2, mode ? DVR_PREVIEW_MODELS : DVR_PREVIEW_MIXED, errs[k]);
            dvr_render_stats st;
            float *img = render(s, &rd, W, W, &st);
            double j;
            CHECK(img != NULL);
            if (!img) continue;
            j = interior_jump(img, W, 35, 92);
            printf("  continuity, %s %-4g: %3llu nodes modelled, largest neighbour step %.4f (full render %.4f)\n",
                   mode ? "models" : "mixed", errs[k], (unsigned long long)st.nodes_modelled, j, jf);
            CHECK(st.nodes_modelled > 1);
            CHECK_MSG(j <= 1.25 * jf + 1e-4, "%s %g: a step of %.4f between neighbouring pixels, the full render's "
                      "largest is %.4f: a seam between model boxes", mode ? "models" : "mixed", errs[k], j, jf);
            free(img);
        }
    free(full);
    dvr_scene_destroy(s);
    grid_free(&b);
}

/* 1d. The search among the region ends that decides which cells are located
   (dvr__model_end_at) finds the first end at or above a value, against a
   linear scan, whatever its bins say: exact, too far on, or too far back. */
static void test_end_search(void)
{
    dvr_scene sc;
    dvr__mbuild m;
    double x[64];
    uint32_t bin[DVR__MODEL_END_BINS + 1];
    size_t bad = 0, tried = 0, k = 0, i, b;
    unsigned lcg = 7;
    int mode;
    memset(&sc, 0, sizeof sc);
    memset(&m, 0, sizeof m);
    sc.info.bounds[0] = -1.3; sc.info.bounds[3] = 2.9;
    for (i = 0; i < 64; i++) {                   /* splits of the bounds, some repeated as the tree's are not */
        double t = (double)((i * 37) % 61) / 61;
        x[k++] = i == 0 ? -1.3 : i == 63 ? 2.9 : -1.3 + 4.2 * t * t;
    }
    for (i = 1; i < k; i++)                       /* sorted, each once */
        for (b = i; b > 0 && x[b] < x[b - 1]; b--) { double z = x[b]; x[b] = x[b - 1]; x[b - 1] = z; }
    for (i = b = 1; i < k; i++) if (x[i] != x[b - 1]) x[b++] = x[i];
    k = b;
    m.scene = &sc;
    m.ends[0] = x;
    m.end_count[0] = k;
    m.end_bin[0] = bin;
    for (mode = 0; mode < 3; mode++) {
        for (b = 0; b <= DVR__MODEL_END_BINS; b++) {
            double at = -1.3 + 4.2 * (double)b / DVR__MODEL_END_BINS;
            for (i = 0; i < k && x[i] < at; i++) {}
            bin[b] = (uint32_t)(mode == 0 ? i : mode == 1 ? (i + 3 < k ? i + 3 : k) : (i > 5 ? i - 5 : 0));
        }
        for (i = 0; i < 4000; i++) {             /* at each end, just below and above it, then anywhere */
            double q;
            if (i < 3 * k) q = i % 3 == 0 ? x[i / 3] : nextafter(x[i / 3], i % 3 == 1 ? -HUGE_VAL : HUGE_VAL);
            else {
                lcg = lcg * 1103515245u + 12345u;
                q = -1.5 + 4.6 * (double)((lcg >> 8) & 0xffffff) / 16777216.0;
            }
            size_t want = 0, got;
            while (want < k && x[want] < q) want++;
            got = dvr__model_end_at(&m, 0, q);
            bad += got != want;
            tried++;
        }
    }
    printf("end search: %zu ends, %zu queries with exact, late and early bins, %zu wrong\n", k, tried, bad);
    CHECK_MSG(bad == 0, "the search among the region ends gave %zu wrong answers of %zu", bad, tried);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);      /* the report lines in order with the failures */
    test_end_search();
    test_linear_field();
    test_error_definition();
    test_rectilinear_corners();
    test_error_zero();
    test_monotone();
    test_constant_tf();
    test_linear_images();
    test_half_and_half();
    test_threads();
    test_build_threads();
    test_restrict_box();
    test_surface();
    test_iblank_hole();
    test_cancel();
    test_errors();
    test_optical();
    test_continuity();
    return test_summary();
}
