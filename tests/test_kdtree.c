/* The k-d tree (paper §5.1-5.2): the layout of Tid, the possibly-visible
   list against a brute-force selection, and culling never changes the
   image. */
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
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) fprintf(stderr, "scene: %s\n", err.message);
    return s;
}

/* ---- 1. the layout ---------------------------------------------------- */

typedef struct { const dvr_scene *s; int bad_region, bad_smallest, bad_order; size_t visited; } walk;

/* Walks node v over Tid[begin_expected .. end), checking that the node's
   own polygons lie in its region and in neither child's region. */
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
        dvr__polygon p;
        int c, a;
        dvr__polygon_box(w->s, w->s->tid[i], b);
        /* the exact box (the stored one is rounded outwards) inside the region */
        dvr__polygon_decode(w->s, w->s->tid[i], &p);
        for (c = 0; c < 3; c++) {
            double q[3];
            dvr__grid_point(&w->s->grids[p.grid].g, p.v[c], q);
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
        }
        w->visited++;
    }
    if (nd->has_left) walk_node(w, v + 1, left_end, rl, depth + 1, own_end);
    if (right) walk_node(w, right, end, rr, depth + 1, left_end);
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static void test_layout(const dvr_scene *s, const char *name)
{
    walk w;
    uint64_t *all, *ids;
    (void)ids;
    size_t n = 0, i, dup = 0, missing = 0;
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    CHECK_MSG(s->node_count > 10, "%s: only %zu nodes", name, s->node_count);
    memset(&w, 0, sizeof w);
    w.s = s;
    walk_node(&w, 0, s->tid_count, in.bounds, 0, 0);
    CHECK_MSG(w.bad_region == 0 && w.bad_smallest == 0 && w.bad_order == 0,
              "%s: %d outside their node, %d not at the smallest node, %d order faults", name,
              w.bad_region, w.bad_smallest, w.bad_order);
    CHECK(w.visited == s->tid_count);
    /* every polygon once: Tid + the boundary list = all polygons */
    all = (uint64_t *)malloc(sizeof(uint64_t) * (s->tid_count + s->always_count));
    memcpy(all, s->tid, s->tid_count * sizeof(uint64_t));
    memcpy(all + s->tid_count, s->always, s->always_count * sizeof(uint64_t));
    n = s->tid_count + s->always_count;
    qsort(all, n, sizeof *all, cmp_u64);
    for (i = 1; i < n; i++) dup += all[i] == all[i - 1];
    CHECK_MSG(dup == 0 && n == in.polygon_count, "%s: %zu duplicates, %zu in the tree and list, %llu polygons",
              name, dup, n, (unsigned long long)in.polygon_count);
    /* and every entry decodes to a polygon of a grid of the scene */
    ids = NULL;
    for (i = 0; i < n; i++) {
        dvr__polygon p;
        dvr__polygon_decode(s, all[i], &p);
        if ((size_t)p.grid >= s->grid_count) missing++;
    }
    CHECK(missing == 0);
    free(all);
}

/* ---- 2. the possibly-visible list ------------------------------------- */
static void test_visible(const dvr_scene *s, const char *name)
{
    int trial, bad_safe = 0, bad_brute = 0;
    dvr_scene_info in;
    dvr_scene_get_info(s, &in);
    for (trial = 0; trial < 40; trial++) {
        dvr_render_desc rd;
        dvr_image im;
        dvr__frame f;
        dvr_error err;
        dvr__range *ranges = NULL;
        size_t nr, r, i, k;
        float px[4];
        unsigned char *sel;
        int a;
        memset(&rd, 0, sizeof rd);
        rd.view.rotate[0] = 360 * frand(); rd.view.rotate[1] = 360 * frand();
        rd.view.scale = trial % 3 == 0 ? 1 : 1 + 20 * frand();
        rd.view.translate[0] = 0.3 * (frand() - 0.5); rd.view.translate[1] = 0.3 * (frand() - 0.5);
        if (trial % 2) {
            rd.view.has_restrict_box = 1;
            for (a = 0; a < 3; a++) {
                double lo = in.bounds[a], hi = in.bounds[a + 3], u = frand(), v = frand();
                if (u > v) { double t = u; u = v; v = t; }
                rd.view.restrict_box[a] = lo + (hi - lo) * u * 0.9;
                rd.view.restrict_box[a + 3] = lo + (hi - lo) * (0.1 + 0.9 * v);
            }
        }
        rd.tf.points = NULL;
        im.width = 64; im.height = 48; im.rgba = px;
        CHECK(dvr__frame_init(&f, s, &rd, &im, &err) == DVR_OK);
        if (dvr__view_setup(&f, &err) != DVR_OK) { dvr__frame_free(&f); continue; }
        nr = dvr__kdtree_visible(&f, &ranges);
        CHECK(nr != (size_t)-1);
        sel = (unsigned char *)calloc(s->tid_count + 1, 1);
        for (r = 0; r < nr; r++)
            if (ranges[r].ids >= s->tid && ranges[r].ids < s->tid + s->tid_count)
                for (i = 0; i < ranges[r].count; i++) sel[ranges[r].ids - s->tid + (ptrdiff_t)i]++;
        /* safety: a polygon whose box meets the grown Vbb and whose
           projection meets the image is in the list (exactly once) */
        for (i = 0; i < s->tid_count; i++) {
            float b[6];
            double lo[2] = { 1e300, 1e300 }, hi[2] = { -1e300, -1e300 }, grown[6];
            int meets = 1, c2, behind = 0;
            dvr__polygon_box(s, s->tid[i], b);
            for (a = 0; a < 3; a++) {
                grown[a] = f.has_box ? f.vbb[a] - s->max_cell : -1e300;
                grown[a + 3] = f.has_box ? f.vbb[a + 3] + s->max_cell : 1e300;
                if (b[a + 3] < grown[a] || b[a] > grown[a + 3]) meets = 0;
            }
            {   /* the polygon itself on screen */
                dvr__polygon p;
                dvr__polygon_decode(s, s->tid[i], &p);
                for (c2 = 0; c2 < 3; c2++) {
                    double w[3], q[3];
                    dvr__grid_point(&s->grids[p.grid].g, p.v[c2], w);
                    if (!dvr__view_project(&f, w, q)) behind = 1;
                    if (q[0] < lo[0]) lo[0] = q[0];
                    if (q[0] > hi[0]) hi[0] = q[0];
                    if (q[1] < lo[1]) lo[1] = q[1];
                    if (q[1] > hi[1]) hi[1] = q[1];
                }
            }
            if (!behind && (hi[0] < 0 || lo[0] > f.W || hi[1] < 0 || lo[1] > f.H)) meets = 0;
            if (sel[i] > 1) bad_safe++;
            if (meets && sel[i] != 1) bad_safe++;
        }
        /* brute force over the nodes: a node's own polygons are listed iff no
           ancestor-or-self region is culled before a node taken whole */
        {
            size_t *stack_v = (size_t *)malloc(sizeof(size_t) * 200), nn = s->node_count;
            unsigned char *want = (unsigned char *)calloc(s->tid_count + 1, 1);
            (void)stack_v;
            /* recursive definition evaluated with an explicit walk */
            {
                struct fr { size_t v, end; double r[6]; int depth, whole; } st[256];
                int sp = 0;
                dvr__cull c;
                memset(&c, 0, sizeof c);
                c.f = &f;
                for (a = 0; a < 3; a++) {
                    c.near_box[a] = f.has_box ? f.vbb[a] - s->max_cell : -HUGE_VAL;
                    c.near_box[a + 3] = f.has_box ? f.vbb[a + 3] + s->max_cell : HUGE_VAL;
                }
                st[0].v = 0; st[0].end = s->tid_count; memcpy(st[0].r, in.bounds, sizeof st[0].r);
                st[0].depth = 0; st[0].whole = 0; sp = 1;
                while (sp > 0) {
                    struct fr fr = st[--sp];
                    const dvr__node *nd = &s->nodes[fr.v];
                    size_t right = nd->right, left_end = right ? s->nodes[right].begin : fr.end;
                    size_t own_end = nd->has_left ? s->nodes[fr.v + 1].begin : left_end;
                    int axis = fr.depth % 3, where;
                    double mid = 0.5 * (fr.r[axis] + fr.r[axis + 3]);
                    where = dvr__cull_test(&c, fr.r);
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
                        st[sp] = fr; st[sp].v = fr.v + 1; st[sp].end = left_end; st[sp].r[axis + 3] = mid;
                        st[sp].depth = fr.depth + 1; sp++;
                    }
                }
            }
            for (k = 0; k < s->tid_count; k++) if (want[k] != sel[k]) bad_brute++;
            (void)nn;
            free(want);
            free(stack_v);
        }
        free(sel);
        dvr__frame_release(&f, ranges);
        dvr__frame_free(&f);
    }
    CHECK_MSG(bad_safe == 0, "%s: %d visible polygons missing from the list (or listed twice)", name, bad_safe);
    CHECK_MSG(bad_brute == 0, "%s: the list differs from the brute-force selection at %d polygons", name, bad_brute);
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
        test_visible(sa, "curvilinear");
        test_visible(sb, "tetrahedra");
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
    dvr_scene_destroy(sa); dvr_scene_destroy(sb); dvr_scene_destroy(sc);
    mesh_free(&a); mesh_free(&b);
    return test_summary();
}
