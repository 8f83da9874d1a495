/* The k-d tree (paper §5.1-5.2): the layout of Tid, the possibly-visible
   list against a brute-force selection by the test's own view and culling
   rule (and no visible polygon missing from it), and culling never changes
   the image. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include <string.h>

static unsigned rng = 12345;
static double frand(void)
{
    rng = rng * 1103515245u + 12345u;
    return ((rng >> 8) & 0xffffff) / 16777216.0;
}

/* a warped n^3 curvilinear grid with a hole, and a random tetra soup's
   worth of a mesh: the cube as n^3 hexes each cut into 6 tetrahedra, with
   its interior points jittered */
typedef struct { double *x, *y, *z, *s; int *ib; int *cells; dvr_grid g; } mesh;

static void make_structured(mesh *m, int n)
{
    int i, j, k;
    size_t N = (size_t)n * n * n;
    m->x = malloc(N * 8); m->y = malloc(N * 8); m->z = malloc(N * 8); m->s = malloc(N * 8);
    m->ib = malloc(N * sizeof(int)); m->cells = NULL;
    for (k = 0; k < n; k++) for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
        size_t v = (size_t)i + (size_t)n * ((size_t)j + (size_t)n * k);
        double u = (double)i / (n - 1), w = (double)j / (n - 1), t = (double)k / (n - 1);
        m->x[v] = 3 * u + 0.3 * sin(4 * w); m->y[v] = 2 * w + 0.2 * t * t; m->z[v] = t + 0.1 * u * w;
        m->s[v] = sin(3 * u) + w * t;
        m->ib[v] = !(i == n / 2 && j == n / 3 && k == n / 2);
    }
    memset(&m->g, 0, sizeof m->g);
    m->g.kind = DVR_GRID_CURVILINEAR; m->g.type = DVR_TYPE_FLOAT64;
    m->g.ni = m->g.nj = m->g.nk = n;
    m->g.x = m->x; m->g.y = m->y; m->g.z = m->z; m->g.scalar = m->s; m->g.iblank = m->ib;
}

static void make_tets(mesh *m, int n)
{
    static const int path[6][2] = { { 1, 2 }, { 1, 5 }, { 3, 2 }, { 3, 7 }, { 4, 5 }, { 4, 7 } };
    int i, j, k, t, c = 0;
    size_t N = (size_t)(n + 1) * (n + 1) * (n + 1);
    m->x = malloc(N * 8); m->y = malloc(N * 8); m->z = malloc(N * 8); m->s = malloc(N * 8);
    m->ib = NULL;
    m->cells = malloc(sizeof(int) * 24 * (size_t)n * n * n);
    for (k = 0; k <= n; k++) for (j = 0; j <= n; j++) for (i = 0; i <= n; i++) {
        size_t v = (size_t)i + (size_t)(n + 1) * ((size_t)j + (size_t)(n + 1) * k);
        int inner = i > 0 && i < n && j > 0 && j < n && k > 0 && k < n;
        m->x[v] = (i + (inner ? 0.3 * (frand() - 0.5) : 0)) / n;
        m->y[v] = (j + (inner ? 0.3 * (frand() - 0.5) : 0)) / n;
        m->z[v] = (k + (inner ? 0.3 * (frand() - 0.5) : 0)) / n;
        m->s[v] = m->x[v] + m->y[v] * m->z[v];
    }
    for (k = 0; k < n; k++) for (j = 0; j < n; j++) for (i = 0; i < n; i++) {
        int q[8], a;
        for (a = 0; a < 8; a++) {
            int di = (a == 1 || a == 2 || a == 5 || a == 6), dj = (a == 2 || a == 3 || a == 6 || a == 7), dk = a >= 4;
            q[a] = (i + di) + (n + 1) * ((j + dj) + (n + 1) * (k + dk));
        }
        for (t = 0; t < 6; t++) {
            m->cells[c++] = q[0]; m->cells[c++] = q[path[t][0]]; m->cells[c++] = q[path[t][1]]; m->cells[c++] = q[6];
        }
    }
    memset(&m->g, 0, sizeof m->g);
    m->g.kind = DVR_GRID_UNSTRUCTURED; m->g.type = DVR_TYPE_FLOAT64;
    m->g.point_count = N; m->g.x = m->x; m->g.y = m->y; m->g.z = m->z; m->g.scalar = m->s;
    m->g.cell_count = (size_t)6 * n * n * n; m->g.cells = m->cells;
}

static void mesh_free(mesh *m) { free(m->x); free(m->y); free(m->z); free(m->s); free(m->ib); free(m->cells); }

static dvr_scene *scene_of(const dvr_grid *g, size_t n, int leaf)
{
    dvr_scene *s = NULL;
    dvr_scene_desc d;
    dvr_error err;
    memset(&d, 0, sizeof d);
    d.grids = g; d.grid_count = n; d.kdtree_leaf_size = leaf;
    d.hierarchy = DVR_HIERARCHY_AT_CREATE;   /* the layout tests read the tree right away */
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) fprintf(stderr, "scene: %s\n", err.message);
    return s;
}

/* ---- 1. the layout ---------------------------------------------------- */

/* A tree entry's grid, its number there and its vertices, from the
   documented numbering: grid g's faces come after those of the grids before
   it, a structured grid having 3 numbers a vertex (face (base, axis a) is
   3 base + a), another grid one a triangle. Returns the vertex count (4 for
   a structured face, 3 for a triangle), 0 for a number past every grid. */
static int entry_vertices(const dvr_scene *s, uint32_t e, int *grid, size_t *local, size_t pv[4])
{
    size_t first = 0, g;
    for (g = 0; g < s->grid_count; g++) {
        const dvr__grid *G = &s->grids[g];
        size_t span = dvr__is_structured(&G->g) ? 3 * G->vertex_count
                    : G->g.kind == DVR_GRID_SURFACE ? G->g.triangle_count : G->tri_count;
        if (e < first + span) {
            int k;
            *grid = (int)g;
            *local = e - first;
            if (dvr__is_structured(&G->g)) {
                dvr__face_quad(&G->g, *local / 3, (int)(*local % 3), pv);
                return 4;
            }
            for (k = 0; k < 3; k++) pv[k] = dvr__tri_vertex(G, *local, k);
            return 3;
        }
        first += span;
    }
    return 0;
}

typedef struct { const dvr_scene *s; int bad_region, bad_smallest, bad_order, bad_leaf; size_t visited; } walk;

/* Walks node v over Tid[begin_expected .. end), checking that the node's
   own polygons (cell faces: a structured grid's quad is one, its two
   triangles together) lie in its region and in neither child's region. */
static void walk_node(walk *w, size_t v, size_t end, const double r[6], int depth, size_t expect_begin)
{
    const dvr__node *nd = &w->s->nodes[v];
    size_t right = nd->right, left_end = right ? w->s->nodes[right].begin : end;
    size_t own_end = nd->has_left ? w->s->nodes[v + 1].begin : left_end, i;
    int axis = depth % 3;
    double mid = 0.5 * (r[axis] + r[axis + 3]), rl[6], rr[6];
    if (nd->begin != expect_begin || own_end < nd->begin || left_end < own_end || end < left_end) w->bad_order++;
    memcpy(rl, r, sizeof rl); memcpy(rr, r, sizeof rr);
    rl[axis + 3] = mid; rr[axis] = mid;
    for (i = nd->begin; i < own_end; i++) {
        float b[6];
        double e[6];
        size_t pv[4], local;
        int c, a, grid, nv;
        nv = entry_vertices(w->s, w->s->tid[i], &grid, &local, pv);
        dvr__points_box(&w->s->grids[grid].g, pv, nv, b);
        /* the exact box (the stored one is rounded outwards) inside the region */
        for (c = 0; c < nv; c++) {
            double q[3];
            dvr__grid_point(&w->s->grids[grid].g, pv[c], q);
            for (a = 0; a < 3; a++) {
                if (!c || q[a] < e[a]) e[a] = q[a];
                if (!c || q[a] > e[a + 3]) e[a + 3] = q[a];
            }
        }
        if (!(e[0] >= r[0] && e[1] >= r[1] && e[2] >= r[2] && e[3] <= r[3] && e[4] <= r[4] && e[5] <= r[5]))
            w->bad_region++;
        if (nd->has_left || right) {
            /* stored here only if it fits in neither child */
            if ((double)b[axis + 3] < mid || (double)b[axis] > mid) w->bad_smallest++;
        } else if (end - nd->begin >= (size_t)w->s->leaf && depth < 48) {
            /* a leaf this full only when none of its polygons fits in a child */
            if ((double)b[axis + 3] < mid || (double)b[axis] > mid) w->bad_leaf++;
        }
        w->visited++;
    }
    if ((nd->has_left || right) && end - nd->begin < (size_t)w->s->leaf) w->bad_leaf++;   /* split too small */
    if (nd->has_left) walk_node(w, v + 1, left_end, rl, depth + 1, own_end);
    if (right) walk_node(w, right, end, rr, depth + 1, left_end);
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* ---- 1b. the keys ----------------------------------------------------- */

/* A polygon's key (its node's place in prefix order) from the split tables, against the definition:
   the descent from the root comparing the box with each split. Every polygon of the scene, then
   random boxes, boxes whose ends are split values themselves, and points. */
static void test_keys(const dvr_scene *s, const char *name)
{
    dvr__kd_build b;
    memset(&b, 0, sizeof b);
    b.scene = (dvr_scene *)s;
    for (int a = 0; a < 3; a++) b.split[a] = (double *)malloc((DVR__KD_SPLITS + 1) * sizeof(double));
    b.tables = dvr__kd_tables(&b);
    CHECK_MSG(b.tables, "%s: the split tables are not strictly increasing", name);
    size_t bad = 0, n = 0;
    size_t bad_placed = 0;
    b.workers = 1;
    b.vplace = (uint16_t *)malloc(6 * sizeof(uint16_t) * (s->vertex_count ? s->vertex_count : 1));
    dvr__kd_place_task(&b, 0);
    for (size_t i = 0; i < s->tid_count; i++, n++) {
        float box[6];
        size_t pv[4], local;
        int grid, nv;
        nv = entry_vertices(s, s->tid[i], &grid, &local, pv);
        dvr__points_box(&s->grids[grid].g, pv, nv, box);
        uint64_t want = dvr__kd_key_descend(s->info.bounds, box);
        if (dvr__kd_key(&b, box) != want) bad++;          /* and from the corners' places, as the build makes it: */
        if (dvr__kd_key_of(&b, &s->grids[grid], pv, nv) != want) bad_placed++;
    }
    free(b.vplace);
    b.vplace = NULL;
    CHECK_MSG(bad_placed == 0, "%s: %zu of %zu keys from the vertices' places differ from the descent", name,
              bad_placed, s->tid_count);
    const double *r = s->info.bounds;
    for (int i = 0; i < 200000; i++, n++) {
        float box[6];
        for (int a = 0; a < 3; a++) {
            double u = frand(), v = frand(), w = r[a + 3] - r[a];
            if (i % 4 == 1) u = v;                                   /* a point */
            if (i % 4 == 2) v = u + 1e-3 * frand();                  /* a small box */
            double lo = r[a] + w * (u < v ? u : v), hi = r[a] + w * (u < v ? v : u);
            if (i % 4 == 3) {                                        /* ends on split values */
                long j = 1 + (long)(frand() * (DVR__KD_SPLITS - 2)), k = j + (long)(frand() * 4);
                lo = b.split[a][j];
                hi = b.split[a][k < DVR__KD_SPLITS ? k : j];
            }
            box[a] = (float)lo;
            box[a + 3] = (float)hi;
            if (box[a + 3] < box[a]) box[a + 3] = box[a];
        }
        if (dvr__kd_key(&b, box) != dvr__kd_key_descend(s->info.bounds, box)) bad++;
    }
    CHECK_MSG(bad == 0, "%s: %zu of %zu keys from the tables differ from the descent", name, bad, n);
    for (int a = 0; a < 3; a++) free(b.split[a]);
}

/* min_nodes: a tree this small would test little (a flat scene stops at the split across it) */
static void test_layout_min(const dvr_scene *s, const char *name, size_t min_nodes);

static void test_layout(const dvr_scene *s, const char *name)
{
    test_layout_min(s, name, 11);
}

static void test_layout_min(const dvr_scene *s, const char *name, size_t min_nodes)
{
    walk w;
    uint32_t *all, *ids;
    (void)ids;
    size_t n = 0, i, dup = 0, missing = 0;
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    CHECK_MSG(s->node_count >= min_nodes, "%s: only %zu nodes", name, s->node_count);
    memset(&w, 0, sizeof w);
    w.s = s;
    walk_node(&w, 0, s->tid_count, in.bounds, 0, 0);
    CHECK_MSG(w.bad_leaf == 0, "%s: %d nodes break the leaf rule (a node is a leaf when its subtree holds "
              "fewer than %d polygons, and otherwise split)", name, w.bad_leaf, s->leaf);
    CHECK_MSG(w.bad_region == 0 && w.bad_smallest == 0 && w.bad_order == 0,
              "%s: %d outside their node, %d not at the smallest node, %d order faults", name,
              w.bad_region, w.bad_smallest, w.bad_order);
    CHECK(w.visited == s->tid_count);
    /* every polygon once: Tid + the boundary list = all polygons, a face
       entry being two triangles, each face by its first triangle's ID */
    all = (uint32_t *)malloc(sizeof(uint32_t) * (s->tid_count + s->always_count));
    memcpy(all, s->tid, s->tid_count * sizeof(uint32_t));
    memcpy(all + s->tid_count, s->always, s->always_count * sizeof(uint32_t));
    n = s->tid_count + s->always_count;
    qsort(all, n, sizeof *all, cmp_u32);
    for (i = 1; i < n; i++) dup += all[i] == all[i - 1];
    ids = NULL;
    size_t triangles = 0, beyond = 0;
    for (i = 0; i < n; i++) {
        size_t pv[4], local;
        int grid, nv = entry_vertices(s, all[i], &grid, &local, pv);
        if (!nv) {                                          /* past every grid's numbers */
            beyond++;
            continue;
        }
        triangles += nv == 4 ? 2 : 1;
    }
    CHECK_MSG(dup == 0 && triangles == in.polygon_count && beyond == 0,
              "%s: %zu duplicates, %zu triangles in the tree and list (%zu entries, %zu beyond their grid's "
              "faces), %llu polygons", name, dup, triangles, n, beyond, (unsigned long long)in.polygon_count);
    /* and every entry decodes to a polygon of a grid of the scene */
    CHECK(missing == 0);
    free(all);
}

/* ---- 2. the possibly-visible list ------------------------------------- */
/* The list is checked with the test's own view, polygon boxes and culling
   rule, none of them the library's.

   The view, from its public definition (dvr_view, and the README's "How an
   image is made", 1): the Vbb is the scene's bounds clipped to the
   restrict box, with centre c and diagonal d; a point p has view
   coordinates R (p - c) with R = Rz Ry Rx (degrees, right-handed, about X
   first); eq. (1) e_s = e_o s H / d, e_o = 2 d by default; eq. (2)
   x_s = W/2 + e_s (x_v + x_t) / (e_o - z_t - z_v), y_s likewise with H/2;
   orthographic x_s = W/2 + (s H / d)(x_v + x_t). The denominator is the
   point's depth w in front of the eye. */
typedef struct { double c[3], R[9], vbb[6], d, eo, es, m, t[3]; int ortho, W, H; } my_view;

static void mat_mul(const double A[9], const double B[9], double C[9])
{
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            C[3 * i + j] = 0;
            for (k = 0; k < 3; k++) C[3 * i + j] += A[3 * i + k] * B[3 * k + j];
        }
}

static void my_view_setup(my_view *v, const dvr_view *dv, const double bounds[6], int W, int H)
{
    const double deg = 3.14159265358979323846 / 180;
    double s = dv->scale == 0 ? 1 : dv->scale, ax = dv->rotate[0] * deg, ay = dv->rotate[1] * deg, az = dv->rotate[2] * deg;
    double Rx[9] = { 1, 0, 0, 0, 0, 0, 0, 0, 0 }, Ry[9] = { 0, 0, 0, 0, 1, 0, 0, 0, 0 };
    double Rz[9] = { 0, 0, 0, 0, 0, 0, 0, 0, 1 }, T[9];
    int k;
    Rx[4] = cos(ax); Rx[5] = -sin(ax); Rx[7] = sin(ax); Rx[8] = cos(ax);
    Ry[0] = cos(ay); Ry[2] = sin(ay); Ry[6] = -sin(ay); Ry[8] = cos(ay);
    Rz[0] = cos(az); Rz[1] = -sin(az); Rz[3] = sin(az); Rz[4] = cos(az);
    mat_mul(Ry, Rx, T);
    mat_mul(Rz, T, v->R);
    v->d = 0;
    for (k = 0; k < 3; k++) {
        v->vbb[k] = bounds[k];
        v->vbb[k + 3] = bounds[k + 3];
        if (dv->has_restrict_box) {
            if (dv->restrict_box[k] > v->vbb[k]) v->vbb[k] = dv->restrict_box[k];
            if (dv->restrict_box[k + 3] < v->vbb[k + 3]) v->vbb[k + 3] = dv->restrict_box[k + 3];
        }
        v->c[k] = 0.5 * (v->vbb[k] + v->vbb[k + 3]);
        v->d += (v->vbb[k + 3] - v->vbb[k]) * (v->vbb[k + 3] - v->vbb[k]);
        v->t[k] = dv->translate[k];
    }
    v->d = sqrt(v->d);
    v->eo = dv->eye_distance > 0 ? dv->eye_distance : 2 * v->d;
    v->es = v->eo * s * H / v->d;
    v->m = s * H / v->d;
    v->ortho = dv->projection == DVR_PROJECTION_ORTHOGRAPHIC;
    v->W = W;
    v->H = H;
}

/* Point p on screen: q in pixels from the image's lower left corner.
   Returns the depth in front of the eye (q is meaningful only when it is
   positive; orthographic views return HUGE_VAL). */
static double my_project(const my_view *v, const double p[3], double q[2])
{
    double a[3], x[3], w;
    int i;
    for (i = 0; i < 3; i++) a[i] = p[i] - v->c[i];
    for (i = 0; i < 3; i++) x[i] = v->R[3 * i] * a[0] + v->R[3 * i + 1] * a[1] + v->R[3 * i + 2] * a[2];
    if (v->ortho) {
        q[0] = 0.5 * v->W + v->m * (x[0] + v->t[0]);
        q[1] = 0.5 * v->H + v->m * (x[1] + v->t[1]);
        return HUGE_VAL;
    }
    w = v->eo - v->t[2] - x[2];
    q[0] = 0.5 * v->W + v->es * (x[0] + v->t[0]) / w;
    q[1] = 0.5 * v->H + v->es * (x[1] + v->t[1]) / w;
    return w;
}

/* The longest cell diagonal, from the grid's arrays: a curvilinear grid's
   drawn cells (no vertex IBLANK 0), each by its 8 corners' box; for an
   unstructured grid dvr.h documents an upper bound, 4 times the longest
   face triangle's box diagonal ("twice the longest face, each face at most
   twice its longest triangle"), which is what it grows the Vbb by. *true_diag
   gets the tetrahedra's own longest box diagonal, which the bound must not
   undercut. */
static double my_max_cell(const mesh *m, double *true_diag)
{
    double best = 0, tri = 0;
    size_t c;
    int a;
    *true_diag = 0;
    if (!m->cells) {
        int n = m->g.ni, i, j, k, q;
        for (k = 0; k + 1 < n; k++)
            for (j = 0; j + 1 < n; j++)
                for (i = 0; i + 1 < n; i++) {
                    double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL }, d = 0;
                    int blank = 0;
                    for (q = 0; q < 8; q++) {
                        size_t v = (size_t)(i + (q & 1))
                                 + (size_t)n * ((size_t)(j + (q >> 1 & 1)) + (size_t)n * (size_t)(k + (q >> 2)));
                        double p[3];
                        p[0] = m->x[v]; p[1] = m->y[v]; p[2] = m->z[v];
                        if (m->ib && m->ib[v] == 0) blank = 1;
                        for (a = 0; a < 3; a++) {
                            if (p[a] < lo[a]) lo[a] = p[a];
                            if (p[a] > hi[a]) hi[a] = p[a];
                        }
                    }
                    if (blank) continue;
                    for (a = 0; a < 3; a++) d += (hi[a] - lo[a]) * (hi[a] - lo[a]);
                    if (d > best) best = d;
                }
        *true_diag = sqrt(best);
        return sqrt(best);
    }
    for (c = 0; c < m->g.cell_count; c++) {
        const int *t = m->cells + 4 * c;
        double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL }, d = 0;
        int f, q;
        for (f = 0; f < 4; f++) {          /* face f: the cell without its vertex f */
            double flo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, fhi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL }, fd = 0;
            for (q = 0; q < 4; q++) {
                double p[3];
                if (q == f) continue;
                p[0] = m->x[t[q]]; p[1] = m->y[t[q]]; p[2] = m->z[t[q]];
                for (a = 0; a < 3; a++) {
                    if (p[a] < flo[a]) flo[a] = p[a];
                    if (p[a] > fhi[a]) fhi[a] = p[a];
                }
            }
            for (a = 0; a < 3; a++) fd += (fhi[a] - flo[a]) * (fhi[a] - flo[a]);
            if (fd > tri) tri = fd;
        }
        for (q = 0; q < 4; q++)
            for (a = 0; a < 3; a++) {
                double p = a == 0 ? m->x[t[q]] : a == 1 ? m->y[t[q]] : m->z[t[q]];
                if (p < lo[a]) lo[a] = p;
                if (p > hi[a]) hi[a] = p;
            }
        for (a = 0; a < 3; a++) d += (hi[a] - lo[a]) * (hi[a] - lo[a]);
        if (d > best) best = d;
    }
    *true_diag = sqrt(best);
    return 4 * sqrt(tri);
}

/* The culling rule, as documented (>>impl-kdtree and README 2): a region
   is dropped (0) when it is farther from the Vbb than the longest cell
   diagonal (outside the Vbb grown by it on every side), or when its image
   on screen holds no pixel centre of the image (this covers "outside the
   view"); it is taken whole (2) when it lies wholly inside the grown Vbb
   and its image wholly inside the image; otherwise it is looked into (1).
   A region with a corner at or behind the eye has no image of its corners
   to test: it is looked into.

   The library approximates the rule conservatively, and rounds; the
   tolerances, as a slack: `box` widens (> 0) or narrows (< 0) the grown
   Vbb, `px` the pixel tests; `near`: a corner nearer than this to the eye
   counts as behind it (the library's near plane is 0.01 e_o); `bbox`: test
   the pixel centres against the bounding rectangle of the image rather than
   the image itself (the convex hull of the corners' images), as the library
   does; `lattice`: also count the centres of the pixel lattice beyond the
   image as long as the rectangle meets the image (a reading the library
   no longer needs: it counts the image's own centres in the rectangle,
   widened by 1e-6 (1 + |x|) pixels, its one coverage test). */
typedef struct { double box, px, near; int bbox, lattice; } slack;

/* Whether point (x, y) is inside the convex polygon h (n vertices, counter
   clockwise), widened by e. */
static int in_hull(const double (*h)[2], int n, double x, double y, double e)
{
    int i;
    for (i = 0; i < n; i++) {
        const double *a = h[i], *b = h[(i + 1) % n];
        double ex = b[0] - a[0], ey = b[1] - a[1], len = sqrt(ex * ex + ey * ey);
        if (len > 0 && (ex * (y - a[1]) - ey * (x - a[0])) / len < -e) return 0;
    }
    return 1;
}

static int cmp_pt(const void *pa, const void *pb)
{
    const double *a = (const double *)pa, *b = (const double *)pb;
    return a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : a[1] < b[1] ? -1 : a[1] > b[1];
}

static double cross3(const double *o, const double *a, const double *b)
{
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

/* The convex hull of n <= 8 points (monotone chain), counter clockwise. */
static int hull_of(double (*p)[2], int n, double (*h)[2])
{
    int i, k = 0, lower;
    qsort(p, (size_t)n, sizeof p[0], cmp_pt);
    for (i = 0; i < n; i++) {
        while (k >= 2 && cross3(h[k - 2], h[k - 1], p[i]) <= 0) k--;
        h[k][0] = p[i][0]; h[k][1] = p[i][1]; k++;
    }
    lower = k + 1;
    for (i = n - 2; i >= 0; i--) {
        while (k >= lower && cross3(h[k - 2], h[k - 1], p[i]) <= 0) k--;
        h[k][0] = p[i][0]; h[k][1] = p[i][1]; k++;
    }
    return k - 1;
}

/* The smallest pixel index i with i + 0.5 >= x. */
static double first_centre(double x) { return ceil(x - 0.5); }

/* Why the exact rule dropped a region, for the coverage counts. */
enum { WHY_NONE, WHY_FAR, WHY_OFF, WHY_NO_CENTRE };

static int my_region_test(const my_view *v, const double grown[6], const double r[6], const slack *sl, int *why)
{
    double P[8][2], h[18][2], lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL }, e = sl->px;
    int k, in_box = 1, nh, found = 0;
    *why = WHY_NONE;
    for (k = 0; k < 3; k++) {
        if (r[k + 3] < grown[k] - sl->box || r[k] > grown[k + 3] + sl->box) {
            *why = WHY_FAR;
            return 0;
        }
        if (r[k] < grown[k] - sl->box || r[k + 3] > grown[k + 3] + sl->box) in_box = 0;
    }
    for (k = 0; k < 8; k++) {
        double p[3];
        p[0] = r[(k & 1) ? 3 : 0];
        p[1] = r[(k & 2) ? 4 : 1];
        p[2] = r[(k & 4) ? 5 : 2];
        if (!(my_project(v, p, P[k]) > sl->near)) return 1;
        if (P[k][0] < lo[0]) lo[0] = P[k][0];
        if (P[k][0] > hi[0]) hi[0] = P[k][0];
        if (P[k][1] < lo[1]) lo[1] = P[k][1];
        if (P[k][1] > hi[1]) hi[1] = P[k][1];
    }
    if (hi[0] < -e || lo[0] > v->W + e || hi[1] < -e || lo[1] > v->H + e) {
        *why = WHY_OFF;
        return 0;
    }
    if (sl->lattice) {          /* any lattice centre in the rectangle */
        found = first_centre(lo[0] - e) + 0.5 <= hi[0] + e && first_centre(lo[1] - e) + 0.5 <= hi[1] + e;
    } else {                    /* a centre of the image in the rectangle, or in the hull */
        double x0 = fmax(first_centre(lo[0] - e), 0), y0 = fmax(first_centre(lo[1] - e), 0), x, y;
        nh = sl->bbox ? 0 : hull_of(P, 8, h);
        for (y = y0; !found && y + 0.5 <= hi[1] + e && y < v->H; y++)
            for (x = x0; !found && x + 0.5 <= hi[0] + e && x < v->W; x++)
                found = sl->bbox || in_hull((const double (*)[2])h, nh, x + 0.5, y + 0.5, e);
    }
    if (!found) {
        *why = WHY_NO_CENTRE;
        return 0;
    }
    return in_box && lo[0] >= -e && hi[0] <= v->W + e && lo[1] >= -e && hi[1] <= v->H + e ? 2 : 1;
}

/* One rule for the walk: the exact rule, or the most (loose) or least
   (strict) any tolerance allows: the maximum or minimum of the test over
   the two near planes. Widening a slack can only raise the test (0 < 1 <
   2), and a higher test anywhere can only add polygons to the list. */
typedef struct { const my_view *v; double grown[6]; slack sl; int both_nears, use_max; long why[4]; } my_rule;

static int rule_test(my_rule *ru, const double r[6])
{
    int why, g = my_region_test(ru->v, ru->grown, r, &ru->sl, &why);
    if (ru->both_nears) {
        slack s2 = ru->sl;
        int w2, g2;
        s2.near = 0.01 * ru->v->eo;
        g2 = my_region_test(ru->v, ru->grown, r, &s2, &w2);
        g = ru->use_max ? (g2 > g ? g2 : g) : (g2 < g ? g2 : g);
    }
    ru->why[why]++;
    return g;
}

/* The list the tree's traversal must give under a rule (§5.2): walking
   from the root, a region tested 0 drops its subtree; a region tested 2,
   a leaf, or a subtree of fewer polygons than the cut-off is listed whole;
   otherwise the node's own polygons are listed and its children walked. */
static void walk_rule(const dvr_scene *s, const double bounds[6], my_rule *ru, unsigned char *want)
{
    struct fr { size_t v, end; double r[6]; int depth; } st[256];
    int sp = 1;
    size_t k;
    memset(want, 0, s->tid_count + 1);
    st[0].v = 0; st[0].end = s->tid_count; memcpy(st[0].r, bounds, sizeof st[0].r); st[0].depth = 0;
    while (sp > 0) {
        struct fr fr = st[--sp];
        const dvr__node *nd = &s->nodes[fr.v];
        size_t right = nd->right, left_end = right ? s->nodes[right].begin : fr.end;
        size_t own_end = nd->has_left ? s->nodes[fr.v + 1].begin : left_end;
        int axis = fr.depth % 3, where = rule_test(ru, fr.r);
        double mid = 0.5 * (fr.r[axis] + fr.r[axis + 3]);
        if (where == 0) continue;
        if (where == 2 || (!nd->has_left && !right) || fr.end - nd->begin < DVR__KD_CUTOFF) {
            for (k = nd->begin; k < fr.end; k++) want[k] = 1;
            continue;
        }
        for (k = nd->begin; k < own_end; k++) want[k] = 1;
        if (right && sp < 255) {
            st[sp] = fr; st[sp].v = right; st[sp].r[axis] = mid; st[sp].depth = fr.depth + 1; sp++;
        }
        if (nd->has_left && sp < 255) {
            st[sp] = fr; st[sp].v = fr.v + 1; st[sp].end = left_end; st[sp].r[axis + 3] = mid; st[sp].depth = fr.depth + 1;
            sp++;
        }
    }
}

/* Regions the exact rule dropped, by why, over all the views. */
typedef struct { long far, off, centre; } coverage;

/* The list for random views and restrict boxes (perspective and
   orthographic, from the scene at 21x zoom down to a few pixels across,
   placed up to past the image's edges) against the rule, and no visible
   polygon missing. meshes[g] holds grid g's arrays. */
static void test_visible(const dvr_scene *s, const mesh *const *meshes, int nmesh, const char *name, coverage *cov)
{
    int trial, g, a, trials = 0;
    long bad_safe = 0, bad_brute = 0, tolerated = 0, bad_order = 0, legit = 0, listed = 0, required = 0;
    long off_rect = 0, by_rect = 0;
    double mc = 0, true_diag = 0, extent = 0, tb, tol_px = 1e-6 * (1 + 64) + 1e-9, tol_strict = 1e-9;
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    for (g = 0; g < nmesh; g++) {
        double td, m = my_max_cell(meshes[g], &td);
        if (m > mc) mc = m;
        if (td > true_diag) true_diag = td;
    }
    for (a = 0; a < 3; a++) extent = fmax(extent, in.bounds[a + 3] - in.bounds[a]);
    /* found late: by the first render that culls with a restrict box (here, as one would) */
    CHECK_MSG(!s->max_cell_known, "%s: the longest cell diagonal is found before a render needs it", name);
    CHECK(dvr__hierarchy_max_cell(s, 2) == 1 && s->max_cell_known && dvr__hierarchy_max_cell(s, 2) == 0);
    /* the library's own number, from float boxes: equal to rounding */
    CHECK_MSG(fabs(mc - s->max_cell) <= 1e-6 * mc && s->max_cell >= true_diag,
              "%s: the longest cell diagonal (the bound for unstructured grids) is %.9g, the scene uses %.9g "
              "(the cells' own longest is %.9g)", name, mc, s->max_cell, true_diag);
    tb = 1e-6 * mc + 1e-12 * extent;
    for (trial = 0; trial < 64; trial++) {
        dvr_render_desc rd, rr;
        static const dvr_tf_point one_point = { 0, 1, 1, 1, 1 };
        dvr_image im;
        dvr__frame f;
        dvr_error err;
        dvr__range *ranges = NULL;
        size_t nr, r, i;
        float px[4];
        unsigned char *sel, *want, *loose, *strict, *rect, *rect_in;
        my_view mv;
        my_rule ru;
        int W = 64, H = 48, small = trial % 4 >= 2;
        memset(&rd, 0, sizeof rd);
        rd.view.rotate[0] = 360 * frand(); rd.view.rotate[1] = 360 * frand();
        rd.view.rotate[2] = trial % 3 ? 0 : 360 * frand();
        rd.view.projection = trial % 5 == 3 ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
        if (trial % 2) {
            rd.view.has_restrict_box = 1;
            for (a = 0; a < 3; a++) {
                double lo = in.bounds[a], hi = in.bounds[a + 3], u = frand(), v = frand();
                if (u > v) { double t = u; u = v; v = t; }
                rd.view.restrict_box[a] = lo + (hi - lo) * u * 0.9;
                rd.view.restrict_box[a + 3] = lo + (hi - lo) * (0.1 + 0.9 * v);
            }
        }
        if (!small) {           /* the scene as large as the image, or zoomed in up to 21x */
            rd.view.scale = trial % 8 < 2 ? 1 : 1 + 20 * frand();
            rd.view.translate[0] = 0.3 * (frand() - 0.5); rd.view.translate[1] = 0.3 * (frand() - 0.5);
        } else {                /* a few pixels across, anywhere up to past the image's edges: regions under a pixel */
            rd.view.scale = 0.03 + 0.3 * frand();
            my_view_setup(&mv, &rd.view, in.bounds, W, H);
            rd.view.translate[0] = 1.1 * (frand() - 0.5) * W / mv.m;
            rd.view.translate[1] = 1.1 * (frand() - 0.5) * H / mv.m;
        }
        rd.tf.points = &one_point;
        rd.tf.point_count = 1;
        im.width = W; im.height = H; im.rgba = px;
        if (dvr_render_desc_resolve(s, &rd, &rr, &err) != DVR_OK) continue;   /* a view the library refuses */
        CHECK(dvr__frame_init(&f, s, &rr, &im, &err) == DVR_OK);
        dvr__view_setup(&f);
        trials++;
        my_view_setup(&mv, &rd.view, in.bounds, W, H);
        nr = dvr__kdtree_visible(&f, &ranges);
        CHECK(nr != (size_t)-1);
        sel = (unsigned char *)calloc(s->tid_count + 1, 1);
        want = (unsigned char *)calloc(s->tid_count + 1, 1);
        loose = (unsigned char *)calloc(s->tid_count + 1, 1);
        strict = (unsigned char *)calloc(s->tid_count + 1, 1);
        rect = (unsigned char *)calloc(s->tid_count + 1, 1);
        rect_in = (unsigned char *)calloc(s->tid_count + 1, 1);
        for (r = 0; r < nr; r++)
            if (ranges[r].ids >= s->tid && ranges[r].ids < s->tid + s->tid_count)
                for (i = 0; i < ranges[r].count; i++) sel[ranges[r].ids - s->tid + (ptrdiff_t)i]++;
        /* safety, exact: a polygon whose box (from the grid's arrays) meets
           the Vbb grown by the longest cell diagonal, and which has a
           vertex at or behind the eye or whose image's bounding rectangle
           holds a pixel centre of the image, is in the list, exactly once.
           (A polygon that covers no pixel centre draws nothing, and the
           rule may drop it with its region: the small views do, so merely
           meeting the image cannot be the requirement.) */
        for (i = 0; i < s->tid_count; i++) {
            const mesh *m;
            double lo[3] = { HUGE_VAL, HUGE_VAL, HUGE_VAL }, hi[3] = { -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
            double slo[2] = { HUGE_VAL, HUGE_VAL }, shi[2] = { -HUGE_VAL, -HUGE_VAL };
            size_t pv[4], local;
            int c, meets = 1, behind = 0, centre, grid;
            int nv = entry_vertices(s, s->tid[i], &grid, &local, pv);   /* which vertices: the number's meaning */
            m = meshes[grid];
            for (c = 0; c < nv; c++) {
                double q[3], sc[2];
                q[0] = m->x[pv[c]]; q[1] = m->y[pv[c]]; q[2] = m->z[pv[c]];
                for (a = 0; a < 3; a++) {
                    if (q[a] < lo[a]) lo[a] = q[a];
                    if (q[a] > hi[a]) hi[a] = q[a];
                }
                if (!(my_project(&mv, q, sc) > 0)) behind = 1;
                if (sc[0] < slo[0]) slo[0] = sc[0];
                if (sc[0] > shi[0]) shi[0] = sc[0];
                if (sc[1] < slo[1]) slo[1] = sc[1];
                if (sc[1] > shi[1]) shi[1] = sc[1];
            }
            for (a = 0; a < 3; a++)
                if (hi[a] < mv.vbb[a] - mc || lo[a] > mv.vbb[a + 3] + mc) meets = 0;
            centre = fmax(first_centre(slo[0]), 0) + 0.5 <= shi[0] && first_centre(slo[0]) < W
                  && fmax(first_centre(slo[1]), 0) + 0.5 <= shi[1] && first_centre(slo[1]) < H;
            if (sel[i] > 1) bad_order++;
            if (meets && (behind || centre)) {
                required++;
                if (sel[i] != 1) bad_safe++;
            } else if (meets && !(shi[0] < 0 || slo[0] > W || shi[1] < 0 || slo[1] > H) && !sel[i])
                legit++;        /* meets the image but covers no pixel centre, so draws nothing: may be dropped */
            listed += sel[i] != 0;
        }
        /* the list against the rule: between what the strictest and the
           loosest reading of the tolerances give, and counted where it
           differs from the exact rule */
        memset(&ru, 0, sizeof ru);
        ru.v = &mv;
        for (a = 0; a < 3; a++) {
            ru.grown[a] = mv.vbb[a] - mc;
            ru.grown[a + 3] = mv.vbb[a + 3] + mc;
        }
        walk_rule(s, in.bounds, &ru, want);                  /* exact: no slack */
        cov->far += ru.why[WHY_FAR]; cov->off += ru.why[WHY_OFF]; cov->centre += ru.why[WHY_NO_CENTRE];
        ru.sl.bbox = 1;                                      /* the rectangle, the image's own centres */
        walk_rule(s, in.bounds, &ru, rect_in);
        ru.sl.lattice = 1;                                   /* and the lattice: the library's reading */
        walk_rule(s, in.bounds, &ru, rect);
        /* the library's widening, 1e-6 (1 + |x|) pixels, at most this inside a 64-pixel image */
        ru.sl.box = tb; ru.sl.px = tol_px; ru.sl.bbox = 1; ru.sl.lattice = 0; ru.both_nears = 1; ru.use_max = 1;
        walk_rule(s, in.bounds, &ru, loose);
        ru.sl.box = -tb; ru.sl.px = -tol_strict; ru.sl.bbox = 0; ru.sl.lattice = 0; ru.use_max = 0;
        walk_rule(s, in.bounds, &ru, strict);
        for (i = 0; i < s->tid_count; i++) {
            int got = sel[i] != 0;
            if (got < strict[i] || got > loose[i]) bad_brute++;
            else if (got != want[i]) {
                tolerated++;
                if (got == rect_in[i]) by_rect++;
                if (got != rect[i]) off_rect++;
            }
            if (strict[i] > want[i] || want[i] > loose[i]) bad_order++;   /* the test's own consistency */
        }
        free(sel); free(want); free(loose); free(strict); free(rect); free(rect_in);
        dvr__frame_release(&f, ranges);
        dvr__frame_free(&f);
    }
    printf("%s: %d views; %ld polygons listed, %ld required (all listed: %s); %ld listed polygons differ from the exact "
           "rule within the tolerances (%ld of them explained by the bounding rectangle, the others by the image's edges; "
           "%ld explained by neither, so by rounding: grown Vbb +-%.3g, pixels +%.3g/-%.3g, or the near plane), %ld beyond "
           "them; %ld polygons meeting the image but covering no pixel centre are left out\n", name, trials, listed,
           required, bad_safe ? "NO" : "yes", tolerated, by_rect, off_rect, tb, tol_px, tol_strict, bad_brute, legit);
    CHECK_MSG(trials >= 60, "%s: only %d of 64 views could be set up", name, trials);
    CHECK_MSG(bad_safe == 0, "%s: %ld visible polygons missing from the list (or listed twice), expected none", name, bad_safe);
    CHECK_MSG(bad_order == 0, "%s: %ld polygons listed twice (or the test's tolerances out of order), expected none", name,
              bad_order);
    CHECK_MSG(bad_brute == 0, "%s: the list differs from the rule's selection beyond the tolerances at %ld polygons "
              "(%ld within them), expected none", name, bad_brute, tolerated);
}

/* ---- 3. culling never changes the image -------------------------------- */
static void test_same_image(const dvr_scene *s, const char *name)
{
    static const dvr_tf_point tf[3] = { { -1, 0.1, 0.2, 1.0, 0.8 }, { 0.8, 0.2, 1.0, 0.3, 2.5 }, { 3, 1.0, 0.3, 0.1, 6.0 } };
    static const double scales[4] = { 1, 4, 16, 64 };
    int k, box, bad = 0, culled = 0;
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    for (box = 0; box < 2; box++)
        for (k = 0; k < 4; k++) {
            dvr_render_desc rd;
            dvr_image im;
            dvr_error err;
            dvr_render_stats a, b;
            float *i1 = (float *)calloc(60 * 50 * 4, sizeof(float)), *i2 = (float *)calloc(60 * 50 * 4, sizeof(float));
            int c;
            memset(&rd, 0, sizeof rd);
            rd.view.rotate[0] = 25 + 10 * k; rd.view.rotate[1] = -30;
            rd.view.scale = scales[k];
            rd.view.translate[0] = 0.05 * k;
            if (box) {
                rd.view.has_restrict_box = 1;
                for (c = 0; c < 3; c++) {
                    rd.view.restrict_box[c] = in.bounds[c] + 0.3 * (in.bounds[c + 3] - in.bounds[c]);
                    rd.view.restrict_box[c + 3] = in.bounds[c] + 0.7 * (in.bounds[c + 3] - in.bounds[c]);
                }
            }
            rd.tf.points = tf; rd.tf.point_count = 3;
            im.width = 60; im.height = 50;
            im.rgba = i1;
            rd.no_culling = 2;               /* the tree's list, however little it culls */
            CHECK(dvr_render(s, &rd, &im, &a, &err) == DVR_OK);
            rd.no_culling = 1;
            im.rgba = i2;
            CHECK(dvr_render(s, &rd, &im, &b, &err) == DVR_OK);
            if (memcmp(i1, i2, 60 * 50 * 4 * sizeof(float))) bad++;
            if (a.polygons_total < b.polygons_total) culled++;
            free(i1); free(i2);
        }
    CHECK_MSG(bad == 0, "%s: culling changed %d of 8 images", name, bad);
    CHECK_MSG(culled >= 3, "%s: the tree culled in only %d of 8 views", name, culled);
}

/* ---- 5. built on demand ----------------------------------------------- */

/* A scene built on demand builds no tree for a render that shows the whole scene (nothing to cull
   but sub-pixel subtrees), builds it for one zoomed in or with a restrict box, and the models for a
   preview, and never changes an image: each is compared with the same render of a scene built at
   creation. */
static int render_same(const dvr_scene *lazy, const dvr_scene *eager, const dvr_render_desc *rd)
{
    float *i1 = (float *)calloc(60 * 50 * 4, sizeof(float)), *i2 = (float *)calloc(60 * 50 * 4, sizeof(float));
    dvr_image im = { 60, 50, i1 };
    dvr_error err;
    int ok = dvr_render(lazy, rd, &im, NULL, &err) == DVR_OK;
    im.rgba = i2;
    ok = ok && dvr_render(eager, rd, &im, NULL, &err) == DVR_OK;
    ok = ok && memcmp(i1, i2, 60 * 50 * 4 * sizeof(float)) == 0;
    free(i1); free(i2);
    return ok;
}

static void test_on_demand(const dvr_grid *g)
{
    static const dvr_tf_point tf[3] = { { -1, 0.1, 0.2, 1.0, 0.8 }, { 0.8, 0.2, 1.0, 0.3, 2.5 }, { 3, 1.0, 0.3, 0.1, 6.0 } };
    dvr_scene_desc d;
    dvr_scene *lazy = NULL, *eager = NULL;
    dvr_scene_info in, ie;
    dvr_error err;
    memset(&d, 0, sizeof d);
    d.grids = g; d.grid_count = 1; d.kdtree_leaf_size = 16;
    d.hierarchy = (dvr_hierarchy)7;
    CHECK_MSG(dvr_scene_create(&d, &lazy, &err) == DVR_ERROR_INVALID_ARGUMENT && !lazy
              && strstr(err.message, "hierarchy"), "an unknown hierarchy is refused: %s", err.message);
    d.hierarchy = DVR_HIERARCHY_AT_CREATE;
    CHECK(dvr_scene_create(&d, &eager, &err) == DVR_OK);
    d.hierarchy = DVR_HIERARCHY_ON_DEMAND;
    CHECK(dvr_scene_create(&d, &lazy, &err) == DVR_OK);
    if (!lazy || !eager) return;
    dvr_scene_get_info(eager, &ie);
    dvr_render_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.tf.points = tf; rd.tf.point_count = 3;
    rd.view.rotate[0] = 30; rd.view.rotate[1] = -20;
    CHECK_MSG(render_same(lazy, eager, &rd), "on demand: the whole scene in view gives another image");
    dvr_scene_get_info(lazy, &in);
    CHECK_MSG(in.kdtree_nodes == 0 && in.bytes < ie.bytes, "on demand: a view of the whole scene built %llu nodes",
              (unsigned long long)in.kdtree_nodes);
    rd.view.scale = 4;                               /* zoomed in: the tree culls */
    CHECK_MSG(render_same(lazy, eager, &rd), "on demand: the zoomed view gives another image");
    dvr_scene_get_info(lazy, &in);
    CHECK_MSG(in.kdtree_nodes == ie.kdtree_nodes && in.kdtree_bytes == ie.kdtree_bytes && in.models_bytes == 0,
              "on demand, zoomed in: %llu nodes, %zu model bytes; expected %llu nodes and no models yet",
              (unsigned long long)in.kdtree_nodes, in.models_bytes, (unsigned long long)ie.kdtree_nodes);
    rd.view.scale = 1;
    rd.preview = DVR_PREVIEW_MIXED;
    rd.preview_error = 0.05;
    CHECK_MSG(render_same(lazy, eager, &rd), "on demand: a preview gives another image");
    dvr_scene_get_info(lazy, &in);
    CHECK_MSG(in.models_bytes == ie.models_bytes && in.models_bytes > 0 && in.bytes == ie.bytes
              && in.model_error_max == ie.model_error_max, "on demand, a preview: %zu model bytes (expected %zu)",
              in.models_bytes, ie.models_bytes);
    CHECK(dvr_scene_build_hierarchy(lazy, &err) == DVR_OK);          /* built: nothing more */
    dvr_scene_get_info(lazy, &in);
    CHECK(in.bytes == ie.bytes && in.kdtree_nodes == ie.kdtree_nodes);
    CHECK(dvr_scene_build_hierarchy(NULL, &err) == DVR_ERROR_INVALID_ARGUMENT);
    dvr_scene_destroy(lazy);
    lazy = NULL;
    CHECK(dvr_scene_create(&d, &lazy, &err) == DVR_OK);              /* a restrict box builds it too */
    memset(&rd.preview, 0, sizeof rd.preview);
    rd.preview_error = 0;
    rd.view.has_restrict_box = 1;
    for (int a = 0; a < 3; a++) {
        rd.view.restrict_box[a] = ie.bounds[a] + 0.3 * (ie.bounds[a + 3] - ie.bounds[a]);
        rd.view.restrict_box[a + 3] = ie.bounds[a] + 0.7 * (ie.bounds[a + 3] - ie.bounds[a]);
    }
    CHECK_MSG(lazy && render_same(lazy, eager, &rd), "on demand: the restrict box gives another image");
    dvr_scene_get_info(lazy, &in);
    CHECK_MSG(in.kdtree_nodes == ie.kdtree_nodes && in.models_bytes == 0, "on demand, a restrict box: %llu nodes",
              (unsigned long long)in.kdtree_nodes);
    dvr_scene_destroy(lazy);
    d.kdtree_leaf_size = -1;                                         /* no tree: never built */
    CHECK(dvr_scene_create(&d, &lazy, &err) == DVR_OK);
    rd.view.has_restrict_box = 0;
    rd.view.scale = 4;
    CHECK_MSG(lazy && render_same(lazy, eager, &rd), "no tree: the zoomed view gives another image");
    CHECK(dvr_scene_build_hierarchy(lazy, &err) == DVR_OK);
    dvr_scene_get_info(lazy, &in);
    CHECK(in.kdtree_nodes == 0);
    dvr_scene_destroy(lazy);
    dvr_scene_destroy(eager);
}

int main(void)
{
    mesh a, b;
    dvr_scene *sa, *sb, *sc;
    dvr_grid both[2];
    make_structured(&a, 20);
    make_tets(&b, 10);
    sa = scene_of(&a.g, 1, 16);
    sb = scene_of(&b.g, 1, 16);
    both[0] = a.g; both[1] = b.g;
    sc = scene_of(both, 2, 0);
    CHECK(sa && sb && sc);
    if (sa && sb && sc) {
        test_layout(sa, "curvilinear");
        test_layout(sb, "tetrahedra");
        test_layout(sc, "both");
        test_keys(sa, "curvilinear");
        test_keys(sb, "tetrahedra");
        test_keys(sc, "both");
        {   /* a rectilinear grid over [0, 1]^3: its faces lie on the splits themselves */
            float ax[17], sc17[17 * 17 * 17];
            for (int i = 0; i < 17; i++) ax[i] = (float)i / 16;
            for (int i = 0; i < 17 * 17 * 17; i++) sc17[i] = (float)(i % 7);
            dvr_grid rg;
            memset(&rg, 0, sizeof rg);
            rg.kind = DVR_GRID_RECTILINEAR; rg.type = DVR_TYPE_FLOAT32;
            rg.ni = rg.nj = rg.nk = 17;
            rg.x = ax; rg.y = ax; rg.z = ax; rg.scalar = sc17;
            dvr_scene *sr = scene_of(&rg, 1, 4);
            CHECK(sr != NULL);
            if (sr) {
                test_keys(sr, "rectilinear on the splits");
                test_layout(sr, "rectilinear on the splits");
            }
            dvr_scene_destroy(sr);
        }
        const mesh *ma[1], *mb[1], *mab[2];
        ma[0] = &a; mb[0] = &b; mab[0] = &a; mab[1] = &b;
        coverage cov;
        memset(&cov, 0, sizeof cov);
        test_visible(sa, ma, 1, "curvilinear", &cov);
        test_visible(sb, mb, 1, "tetrahedra", &cov);
        test_visible(sc, mab, 2, "both", &cov);
        /* the views must exercise every part of the rule, or a wrong part goes unseen */
        printf("the exact rule dropped %ld regions as far from the Vbb, %ld as off the image, %ld as holding no pixel "
               "centre of it\n", cov.far, cov.off, cov.centre);
        CHECK_MSG(cov.far > 0 && cov.off > 0 && cov.centre > 0, "the views drop %ld regions far from the Vbb, %ld off "
                  "the image, %ld holding no pixel centre; expected each > 0", cov.far, cov.off, cov.centre);
        test_same_image(sa, "curvilinear");
        test_same_image(sb, "tetrahedra");
        test_same_image(sc, "both");
    }
    {   /* no tree when asked */
        dvr_scene *sn = scene_of(&a.g, 1, -1);
        dvr_scene_info in;
        dvr_scene_get_info(sn, &in);
        CHECK(sn && in.kdtree_nodes == 0);
        dvr_scene_destroy(sn);
    }
    test_on_demand(&a.g);
    {   /* a flat grid (every z the same): no split tables, every key by the descent */
        mesh f;
        make_structured(&f, 12);
        for (size_t v = 0; v < (size_t)12 * 12 * 12; v++) f.z[v] = 0.5;
        dvr_scene *sf = scene_of(&f.g, 1, 16);
        CHECK(sf != NULL);
        if (sf) {
            dvr__kd_build kb;
            memset(&kb, 0, sizeof kb);
            kb.scene = sf;
            for (int ax = 0; ax < 3; ax++) kb.split[ax] = (double *)malloc((DVR__KD_SPLITS + 1) * sizeof(double));
            CHECK_MSG(!dvr__kd_tables(&kb), "a scene of zero extent in z has split tables");
            for (int ax = 0; ax < 3; ax++) free(kb.split[ax]);
            test_layout_min(sf, "flat", 3);
        }
        dvr_scene_destroy(sf);
        mesh_free(&f);
    }
    dvr_scene_destroy(sa); dvr_scene_destroy(sb); dvr_scene_destroy(sc);
    mesh_free(&a); mesh_free(&b);
    return test_summary();
}
