/* Tetrahedral, mixed-cell and polyhedral grids, several grids in one scene,
   and surfaces: closed forms and cross-checks between grid kinds. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include <string.h>

/* ---- sight lines (the view contract, independently) -------------------- */
typedef struct { double o[3], d[3]; } ray;

static ray pixel_ray(const dvr_view *v, const double vbb[6], int W, int H, int px, int py)
{
    double c[3], d = 0, s = v->scale ? v->scale : 1, R[9], T[9], pv[3], dv[3], xs, ys;
    double rx = v->rotate[0] * 3.14159265358979323846 / 180, ry = v->rotate[1] * 3.14159265358979323846 / 180,
           rz = v->rotate[2] * 3.14159265358979323846 / 180;
    double Rx[9] = { 1, 0, 0, 0, cos(rx), -sin(rx), 0, sin(rx), cos(rx) };
    double Ry[9] = { cos(ry), 0, sin(ry), 0, 1, 0, -sin(ry), 0, cos(ry) };
    double Rz[9] = { cos(rz), -sin(rz), 0, sin(rz), cos(rz), 0, 0, 0, 1 };
    ray r;
    int i, j, k;
    for (i = 0; i < 3; i++) {
        c[i] = 0.5 * (vbb[i] + vbb[i + 3]);
        d += (vbb[i + 3] - vbb[i]) * (vbb[i + 3] - vbb[i]);
    }
    d = sqrt(d);
    for (i = 0; i < 9; i++) T[i] = R[i] = 0;
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) for (k = 0; k < 3; k++) T[3 * i + j] += Ry[3 * i + k] * Rx[3 * k + j];
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++) for (k = 0; k < 3; k++) R[3 * i + j] += Rz[3 * i + k] * T[3 * k + j];
    xs = px + 0.5 - W / 2.0;
    ys = py + 0.5 - H / 2.0;
    if (v->projection == DVR_PROJECTION_ORTHOGRAPHIC) {
        double m = s * H / d;
        pv[0] = xs / m - v->translate[0]; pv[1] = ys / m - v->translate[1]; pv[2] = 10 * d;
        dv[0] = 0; dv[1] = 0; dv[2] = -1;
    } else {
        double eo = v->eye_distance ? v->eye_distance : 2 * d, es = eo * s * H / d;
        pv[0] = -v->translate[0]; pv[1] = -v->translate[1]; pv[2] = eo - v->translate[2];
        dv[0] = xs / es; dv[1] = ys / es; dv[2] = -1;
    }
    for (i = 0; i < 3; i++) {
        r.o[i] = c[i]; r.d[i] = 0;
        for (k = 0; k < 3; k++) { r.o[i] += R[3 * k + i] * pv[k]; r.d[i] += R[3 * k + i] * dv[k]; }
    }
    {
        double n = sqrt(r.d[0] * r.d[0] + r.d[1] * r.d[1] + r.d[2] * r.d[2]);
        for (i = 0; i < 3; i++) r.d[i] /= n;
    }
    return r;
}

/* The ray clipped by the half-spaces n.x <= h (a convex polytope). */
static int clip_planes(const ray *r, const double (*n)[3], const double *h, int count, double *t0, double *t1)
{
    double lo = -1e300, hi = 1e300;
    int i;
    for (i = 0; i < count; i++) {
        double dn = n[i][0] * r->d[0] + n[i][1] * r->d[1] + n[i][2] * r->d[2];
        double on = n[i][0] * r->o[0] + n[i][1] * r->o[1] + n[i][2] * r->o[2];
        if (fabs(dn) < 1e-300) {
            if (on > h[i]) return 0;
        } else {
            double t = (h[i] - on) / dn;
            if (dn > 0) { if (t < hi) hi = t; }
            else if (t > lo) lo = t;
        }
    }
    *t0 = lo; *t1 = hi;
    return hi > lo;
}

static double box_chord(const ray *r, const double b[6])
{
    static const double n[6][3] = { { -1, 0, 0 }, { 0, -1, 0 }, { 0, 0, -1 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
    double h[6], t0, t1;
    h[0] = -b[0]; h[1] = -b[1]; h[2] = -b[2]; h[3] = b[3]; h[4] = b[4]; h[5] = b[5];
    return clip_planes(r, n, h, 6, &t0, &t1) ? t1 - t0 : 0;
}

/* ---- scenes and renders ----------------------------------------------- */
static dvr_scene *scene_of(const dvr_grid *g, size_t n)
{
    dvr_scene *s = NULL;
    dvr_scene_desc d;
    dvr_error err;
    memset(&d, 0, sizeof d);
    d.grids = g;
    d.grid_count = n;
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) fprintf(stderr, "scene: %s\n", err.message);
    return s;
}

static float *render(const dvr_scene *s, const dvr_view *v, const dvr_tf_point *tf, size_t ntf, int W, int H,
                     dvr_render_stats *st)
{
    float *img = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;    /* the closed forms below are the paper's rule */
    rd.transparency_epsilon = -1;
    im.width = W; im.height = H; im.rgba = img;
    if (!s || dvr_render(s, &rd, &im, st, &err) != DVR_OK) {
        if (s) fprintf(stderr, "render: %s\n", err.message);
        free(img);
        return NULL;
    }
    return img;
}

static double max_diff(const float *a, const float *b, size_t n)
{
    double w = 0;
    size_t i;
    for (i = 0; i < n; i++)
        if (fabs(a[i] - b[i]) > w) w = fabs(a[i] - b[i]);
    return w;
}

static const dvr_tf_point tf_const[1] = { { 1.0, 0.3, 0.7, 0.9, 1.7 } };
static const double rot[][3] = { { 0, 0, 0 }, { 30, 20, 0 }, { -65, 10, 35 }, { 90, 45, 12 }, { 13, -71, 5 } };
#define NROT ((int)(sizeof rot / sizeof rot[0]))

/* ---- 1. one tetrahedron ----------------------------------------------- */
static void test_single_tet(void)
{
    double x[4] = { 0.1, 1.2, 0.3, 0.4 }, y[4] = { 0.0, 0.2, 1.1, 0.3 }, z[4] = { 0.0, 0.1, 0.2, 1.3 };
    double s[4] = { 0.0, 1.0, 2.0, 3.0 }, one[4] = { 1, 1, 1, 1 };
    int cells[4] = { 0, 1, 2, 3 }, r, ortho, lin;
    /* a TF linear in the scalar over [0, 3] for both colour and tau */
    static const dvr_tf_point tf_lin[2] = { { 0, 1.0, 0.2, 0.0, 0.5 }, { 3, 0.0, 0.6, 1.0, 4.0 } };
    double n[4][3], h[4], M[4][4];
    int f, k;
    /* the 4 face planes, outward, and the barycentric inverse */
    for (f = 0; f < 4; f++) {
        int a = (f + 1) % 4, b = (f + 2) % 4, c = (f + 3) % 4;   /* the face without point f */
        double e1[3] = { x[b] - x[a], y[b] - y[a], z[b] - z[a] }, e2[3] = { x[c] - x[a], y[c] - y[a], z[c] - z[a] };
        double nn[3] = { e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0] };
        double side = nn[0] * (x[f] - x[a]) + nn[1] * (y[f] - y[a]) + nn[2] * (z[f] - z[a]);
        if (side > 0) { nn[0] = -nn[0]; nn[1] = -nn[1]; nn[2] = -nn[2]; }
        for (k = 0; k < 3; k++) n[f][k] = nn[k];
        h[f] = nn[0] * x[a] + nn[1] * y[a] + nn[2] * z[a];
    }
    (void)M;
    for (lin = 0; lin < 2; lin++)
        for (ortho = 0; ortho < 2; ortho++)
            for (r = 0; r < NROT; r++) {
                dvr_grid g;
                dvr_scene *sc;
                dvr_scene_info in;
                dvr_view v;
                float *img;
                int W = 40, H = 40, px, py, bad = 0, lit = 0;
                memset(&g, 0, sizeof g);
                g.kind = DVR_GRID_UNSTRUCTURED; g.type = DVR_TYPE_FLOAT64;
                g.point_count = 4; g.x = x; g.y = y; g.z = z; g.scalar = lin ? s : one;
                g.cell_count = 1; g.cells = cells;
                sc = scene_of(&g, 1);
                CHECK(sc != NULL);
                if (!sc) continue;
                dvr_scene_get_info(sc, &in);
                memset(&v, 0, sizeof v);
                memcpy(v.rotate, rot[r], sizeof v.rotate);
                v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
                v.scale = 1.2;
                img = render(sc, &v, lin ? tf_lin : tf_const, lin ? 2 : 1, W, H, NULL);
                CHECK(img != NULL);
                for (py = 0; img && py < H; py++)
                    for (px = 0; px < W; px++) {
                        ray ry = pixel_ray(&v, in.bounds, W, H, px, py);
                        double t0, t1, want_a, want_r, L = 0, gz = 0;
                        int hit = clip_planes(&ry, (const double(*)[3])n, h, 4, &t0, &t1), q;
                        /* skip centres within ~1e-4 pixel of the silhouette */
                        for (q = 0; q < 3; q++) {
                            ray rn = ry;
                            double u0, u1;
                            rn.o[q] += 2e-5;
                            if (clip_planes(&rn, (const double(*)[3])n, h, 4, &u0, &u1) != hit) gz = 1;
                            rn.o[q] -= 4e-5;
                            if (clip_planes(&rn, (const double(*)[3])n, h, 4, &u0, &u1) != hit) gz = 1;
                        }
                        if (gz) continue;
                        if (hit) L = t1 - t0;
                        if (!lin) {
                            want_a = -expm1(-tf_const[0].tau * L);
                            want_r = tf_const[0].r * want_a;
                        } else {
                            /* the scalar is linear: s = 3 * (barycentric of point 3) + ... ;
                               evaluate it at the entry and exit points by solving
                               the barycentric system */
                            double sv[2] = { 0, 0 }, mean, tau, red;
                            int e;
                            for (e = 0; e < 2 && hit; e++) {
                                double t = e ? t1 : t0, P[3], A[3][3], bvec[3], det, lam[3];
                                int i2;
                                for (i2 = 0; i2 < 3; i2++) P[i2] = ry.o[i2] + t * ry.d[i2];
                                /* P - p0 = sum_k lam_k (p_k - p0), k = 1..3 */
                                for (i2 = 0; i2 < 3; i2++) {
                                    A[0][i2] = (i2 == 0 ? x[i2 + 1] - x[0] : i2 == 1 ? x[2] - x[0] : x[3] - x[0]);
                                }
                                A[0][0] = x[1] - x[0]; A[0][1] = x[2] - x[0]; A[0][2] = x[3] - x[0];
                                A[1][0] = y[1] - y[0]; A[1][1] = y[2] - y[0]; A[1][2] = y[3] - y[0];
                                A[2][0] = z[1] - z[0]; A[2][1] = z[2] - z[0]; A[2][2] = z[3] - z[0];
                                bvec[0] = P[0] - x[0]; bvec[1] = P[1] - y[0]; bvec[2] = P[2] - z[0];
                                det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0])
                                    + A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
                                for (i2 = 0; i2 < 3; i2++) {   /* Cramer */
                                    double B[3][3];
                                    int rr, cc;
                                    for (rr = 0; rr < 3; rr++) for (cc = 0; cc < 3; cc++) B[rr][cc] = cc == i2 ? bvec[rr] : A[rr][cc];
                                    lam[i2] = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0])
                                               + B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0])) / det;
                                }
                                sv[e] = s[0] + lam[0] * (s[1] - s[0]) + lam[1] * (s[2] - s[0]) + lam[2] * (s[3] - s[0]);
                            }
                            mean = 0.5 * (sv[0] + sv[1]);
                            if (mean < 0) mean = 0;
                            if (mean > 3) mean = 3;
                            tau = 0.5 + (4.0 - 0.5) * mean / 3;
                            red = 1.0 - mean / 3;
                            want_a = -expm1(-tau * L);
                            want_r = red * want_a;
                        }
                        if (want_a > 0) lit++;
                        if (fabs(img[4 * (py * W + px) + 3] - want_a) > 1e-5 * (want_a > 1e-2 ? want_a : 1e-2)
                            || fabs(img[4 * (py * W + px)] - want_r) > 1e-5 * (want_a > 1e-2 ? 1 : 1e-2))
                            bad++;
                    }
                CHECK_MSG(bad == 0, "tet %s %s rot %d: %d pixels off", lin ? "linear" : "constant",
                          ortho ? "ortho" : "persp", r, bad);
                CHECK(lit > 50);
                free(img);
                dvr_scene_destroy(sc);
            }
}

/* ---- 2. the unit cube as many kinds of mesh ---------------------------- */
typedef struct {
    double *x, *y, *z, *s;
    int *cells;
    unsigned char *types;
    size_t np, nc, ncap;
    dvr_grid g;
} mesh;

static size_t lattice(int n, int i, int j, int k) { return (size_t)i + (size_t)(n + 1) * ((size_t)j + (size_t)(n + 1) * (size_t)k); }

static void mesh_points(mesh *m, int n)
{
    int i, j, k;
    m->np = (size_t)(n + 1) * (n + 1) * (n + 1);
    m->x = (double *)malloc(m->np * sizeof(double) * 2);   /* room for extra points */
    m->y = (double *)malloc(m->np * sizeof(double) * 2);
    m->z = (double *)malloc(m->np * sizeof(double) * 2);
    m->s = (double *)malloc(m->np * sizeof(double) * 2);
    for (k = 0; k <= n; k++)
        for (j = 0; j <= n; j++)
            for (i = 0; i <= n; i++) {
                size_t v = lattice(n, i, j, k);
                m->x[v] = (double)i / n; m->y[v] = (double)j / n; m->z[v] = (double)k / n;
                m->s[v] = 1;
            }
    m->ncap = (size_t)n * n * n * 12 + 16;
    m->cells = (int *)malloc(m->ncap * 8 * sizeof(int));
    m->types = (unsigned char *)malloc(m->ncap);
    m->nc = 0;
}

static size_t mesh_cell_points;
static void mesh_add(mesh *m, int type, const size_t *p, int np)
{
    int k;
    for (k = 0; k < np; k++) m->cells[mesh_cell_points++] = (int)p[k];
    m->types[m->nc++] = (unsigned char)type;
}

static void mesh_finish(mesh *m)
{
    memset(&m->g, 0, sizeof m->g);
    m->g.kind = DVR_GRID_UNSTRUCTURED;
    m->g.type = DVR_TYPE_FLOAT64;
    m->g.point_count = m->np;
    m->g.x = m->x; m->g.y = m->y; m->g.z = m->z; m->g.scalar = m->s;
    m->g.cell_count = m->nc;
    m->g.cells = m->cells;
    m->g.cell_types = m->types;
}

static void mesh_free(mesh *m)
{
    free(m->x); free(m->y); free(m->z); free(m->s); free(m->cells); free(m->types);
}

/* n^3 hexes, each as a hexahedron (mode 0), as 6 tetrahedra around its
   main diagonal (mode 1: conforming, since every cube uses the same
   diagonal), or (mode 2, n = 3) a mixed mesh: slab x in [0,1/3] hexes,
   [1/3,2/3] each cube as 2 wedges, [2/3,1] each cube as 6 pyramids around
   an added centre point. All conforming. */
static void make_cube_mesh(mesh *m, int n, int mode)
{
    int i, j, k;
    mesh_points(m, n);
    mesh_cell_points = 0;
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++) {
                size_t c[8];
                int sub = mode == 2 ? (i * 3) / n : mode;
                c[0] = lattice(n, i, j, k); c[1] = lattice(n, i + 1, j, k);
                c[2] = lattice(n, i + 1, j + 1, k); c[3] = lattice(n, i, j + 1, k);
                c[4] = lattice(n, i, j, k + 1); c[5] = lattice(n, i + 1, j, k + 1);
                c[6] = lattice(n, i + 1, j + 1, k + 1); c[7] = lattice(n, i, j + 1, k + 1);
                if (sub == 0) mesh_add(m, DVR_CELL_HEXAHEDRON, c, 8);
                else if (sub == 1 && mode == 1) {
                    /* Kuhn: paths 0 -> 6 through the cube */
                    static const int path[6][2] = { { 1, 2 }, { 1, 5 }, { 3, 2 }, { 3, 7 }, { 4, 5 }, { 4, 7 } };
                    int t;
                    for (t = 0; t < 6; t++) {
                        size_t q[4];
                        q[0] = c[0]; q[1] = c[path[t][0]]; q[2] = c[path[t][1]]; q[3] = c[6];
                        mesh_add(m, DVR_CELL_TETRA, q, 4);
                    }
                } else if (sub == 1) {
                    /* two wedges split along the plane through edges 0-4 and 2-6 */
                    size_t w1[6], w2[6];
                    w1[0] = c[0]; w1[1] = c[1]; w1[2] = c[2]; w1[3] = c[4]; w1[4] = c[5]; w1[5] = c[6];
                    w2[0] = c[0]; w2[1] = c[2]; w2[2] = c[3]; w2[3] = c[4]; w2[4] = c[6]; w2[5] = c[7];
                    mesh_add(m, DVR_CELL_WEDGE, w1, 6);
                    mesh_add(m, DVR_CELL_WEDGE, w2, 6);
                } else {
                    static const int faces[6][4] = { { 0, 3, 2, 1 }, { 4, 5, 6, 7 }, { 0, 1, 5, 4 },
                                                     { 1, 2, 6, 5 }, { 2, 3, 7, 6 }, { 3, 0, 4, 7 } };
                    size_t centre = m->np++, q[5];
                    int f2, t;
                    m->x[centre] = (i + 0.5) / n; m->y[centre] = (j + 0.5) / n; m->z[centre] = (k + 0.5) / n;
                    m->s[centre] = 1;
                    for (f2 = 0; f2 < 6; f2++) {
                        /* base counter-clockwise seen from the apex (inside): reverse */
                        for (t = 0; t < 4; t++) q[t] = c[faces[f2][3 - t]];
                        q[4] = centre;
                        mesh_add(m, DVR_CELL_PYRAMID, q, 5);
                    }
                }
            }
    mesh_finish(m);
}

static void test_cube_kinds(void)
{
    mesh hex1, tets1, tets, mixed, hexes;
    dvr_scene *s[5];
    const char *name[5] = { "1 hexahedron", "6 tetrahedra", "16^3 hexes as tetrahedra", "mixed hex/wedge/pyramid", "5^3 hexahedra" };
    double box[6] = { 0, 0, 0, 1, 1, 1 };
    int r, ortho, q;
    make_cube_mesh(&hex1, 1, 0);
    make_cube_mesh(&tets1, 1, 1);
    make_cube_mesh(&tets, 16, 1);
    make_cube_mesh(&mixed, 3, 2);
    make_cube_mesh(&hexes, 5, 0);
    s[0] = scene_of(&hex1.g, 1); s[1] = scene_of(&tets1.g, 1); s[2] = scene_of(&tets.g, 1);
    s[3] = scene_of(&mixed.g, 1); s[4] = scene_of(&hexes.g, 1);
    for (q = 0; q < 5; q++) CHECK_MSG(s[q] != NULL, "%s: no scene", name[q]);
    {   /* the shared faces were found: boundary = the cube's 6 faces */
        dvr_scene_info in;
        dvr_scene_get_info(s[2], &in);
        /* 16^3 * 6 tets, 4 faces each; boundary triangles 6 * 16 * 16 * 2 */
        CHECK_MSG(in.polygon_count == (16u * 16 * 16 * 6 * 4 + 6 * 16 * 16 * 2) / 2,
                  "unique triangles %llu", (unsigned long long)in.polygon_count);
    }
    for (ortho = 0; ortho < 2; ortho++)
        for (r = 0; r < NROT; r++) {
            dvr_view v;
            float *img[5];
            int W = 48, H = 48, px, py, bad = 0;
            memset(&v, 0, sizeof v);
            memcpy(v.rotate, rot[r], sizeof v.rotate);
            v.projection = ortho ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
            v.scale = 1.3;
            for (q = 0; q < 5; q++) img[q] = render(s[q], &v, tf_const, 1, W, H, NULL);
            for (q = 1; q < 5; q++) {
                CHECK(img[0] && img[q]);
                if (img[0] && img[q]) {
                    double d = max_diff(img[0], img[q], (size_t)W * H * 4);
                    CHECK_MSG(d <= 1e-5, "%s vs 1 hexahedron, %s rot %d: %.3g", name[q], ortho ? "ortho" : "persp", r, d);
                }
            }
            for (py = 0; img[0] && py < H; py++)
                for (px = 0; px < W; px++) {
                    ray ry = pixel_ray(&v, box, W, H, px, py);
                    double L = box_chord(&ry, box), want = -expm1(-tf_const[0].tau * L);
                    ray rn = ry;
                    int e, graze = 0;
                    for (e = 0; e < 3; e++) {
                        rn = ry; rn.o[e] += 1e-4;
                        if ((box_chord(&rn, box) > 0) != (L > 0)) graze = 1;
                        rn.o[e] -= 2e-4;
                        if ((box_chord(&rn, box) > 0) != (L > 0)) graze = 1;
                    }
                    if (graze) continue;
                    if (fabs(img[0][4 * (py * W + px) + 3] - want) > 1e-5 * (want > 1e-2 ? want : 1e-2)) bad++;
                }
            CHECK_MSG(bad == 0, "hexahedron chords %s rot %d: %d pixels off", ortho ? "ortho" : "persp", r, bad);
            for (q = 0; q < 5; q++) free(img[q]);
        }
    for (q = 0; q < 5; q++) dvr_scene_destroy(s[q]);
    mesh_free(&hex1); mesh_free(&tets1); mesh_free(&tets); mesh_free(&mixed); mesh_free(&hexes);
}

/* Inverted cells (points in the opposite order) and a curvilinear cube
   render like the positive unstructured ones. */
static void test_orientation(void)
{
    mesh a, b;
    size_t c;
    dvr_scene *sa, *sb, *sc;
    double gx[8], gy[8], gz[8], gs[8];
    dvr_grid cg;
    dvr_view v;
    float *ia, *ib, *ic;
    int k;
    make_cube_mesh(&a, 4, 1);
    make_cube_mesh(&b, 4, 1);
    for (c = 0; c < b.nc; c += 2) {          /* swap two points of every other tet */
        int t = b.cells[4 * c];
        b.cells[4 * c] = b.cells[4 * c + 1];
        b.cells[4 * c + 1] = t;
    }
    for (k = 0; k < 8; k++) {
        gx[k] = k & 1; gy[k] = (k >> 1) & 1; gz[k] = (k >> 2) & 1; gs[k] = 1;
    }
    memset(&cg, 0, sizeof cg);
    cg.kind = DVR_GRID_CURVILINEAR; cg.type = DVR_TYPE_FLOAT64;
    cg.ni = cg.nj = cg.nk = 2; cg.x = gx; cg.y = gy; cg.z = gz; cg.scalar = gs;
    sa = scene_of(&a.g, 1); sb = scene_of(&b.g, 1); sc = scene_of(&cg, 1);
    memset(&v, 0, sizeof v);
    v.rotate[0] = 25; v.rotate[1] = 40;
    ia = render(sa, &v, tf_const, 1, 40, 40, NULL);
    ib = render(sb, &v, tf_const, 1, 40, 40, NULL);
    ic = render(sc, &v, tf_const, 1, 40, 40, NULL);
    CHECK(ia && ib && ic);
    if (ia && ib && ic) {
        CHECK_NEAR(max_diff(ia, ib, 40 * 40 * 4), 0, 1e-6);
        CHECK_NEAR(max_diff(ia, ic, 40 * 40 * 4), 0, 1e-5);
    }
    free(ia); free(ib); free(ic);
    dvr_scene_destroy(sa); dvr_scene_destroy(sb); dvr_scene_destroy(sc);
    mesh_free(&a); mesh_free(&b);
}

/* ---- 3. polyhedral cells (OpenFOAM's layout) ------------------------- */
/* The unit cube as one big cell x in [0, 0.5] and 2 x 2 small cells (0.5 x
   0.5 x 0.5) over x in [0.5, 1]: the big cell's face x = 0.5 is four faces,
   one per small cell (a hanging-node polyhedron with 9 faces). */
static void test_polyhedral(void)
{
    double px[27], py[27], pz[27], ps[27], cs[5];
    int offs[64], fp[256], own[64], nb[64];
    int nf = 0, nfp = 0, ni = 0, i, j, k;
    dvr_grid g;
    dvr_scene *s, *s1;
    mesh hex1;
    /* points: x in {0, 0.5, 1}, y, z in {0, 0.5, 1} */
    for (k = 0; k < 3; k++) for (j = 0; j < 3; j++) for (i = 0; i < 3; i++) {
        int v = i + 3 * (j + 3 * k);
        px[v] = 0.5 * i; py[v] = 0.5 * j; pz[v] = 0.5 * k; ps[v] = 1;
    }
#define P(i, j, k) ((i) + 3 * ((j) + 3 * (k)))
#define FACE4(a, b, c, d, o, n)                                                     \
    do {                                                                            \
        offs[nf] = nfp; fp[nfp++] = (a); fp[nfp++] = (b); fp[nfp++] = (c); fp[nfp++] = (d); \
        own[nf] = (o); nb[nf] = (n); nf++;                                          \
    } while (0)
    /* cells: 0 = big, 1 + j + 2k = small cell (j, k) */
    /* interior faces first: big/small at x = 0.5, then small/small */
    for (k = 0; k < 2; k++) for (j = 0; j < 2; j++)
        FACE4(P(1, j, k), P(1, j + 1, k), P(1, j + 1, k + 1), P(1, j, k + 1), 0, 1 + j + 2 * k);
    for (k = 0; k < 2; k++)       /* between small (0,k) and (1,k): y = 0.5 */
        FACE4(P(1, 1, k), P(2, 1, k), P(2, 1, k + 1), P(1, 1, k + 1), 1 + 2 * k, 2 + 2 * k);
    for (j = 0; j < 2; j++)       /* between small (j,0) and (j,1): z = 0.5 */
        FACE4(P(1, j, 1), P(2, j, 1), P(2, j + 1, 1), P(1, j + 1, 1), 1 + j, 3 + j);
    ni = nf;
    /* boundary: big cell */
    FACE4(P(0, 0, 0), P(0, 2, 0), P(0, 2, 2), P(0, 0, 2), 0, -1);
    /* big cell's y = 0, y = 1, z = 0, z = 1 faces are quads spanning x in [0, 0.5] and the full other axis:
       as polygons with the mid-edge points (6 points each): hanging nodes on the boundary too */
    offs[nf] = nfp; fp[nfp++] = P(0, 0, 0); fp[nfp++] = P(1, 0, 0); fp[nfp++] = P(1, 0, 1); fp[nfp++] = P(1, 0, 2); fp[nfp++] = P(0, 0, 2); own[nf] = 0; nb[nf] = -1; nf++;
    offs[nf] = nfp; fp[nfp++] = P(0, 2, 0); fp[nfp++] = P(1, 2, 0); fp[nfp++] = P(1, 2, 1); fp[nfp++] = P(1, 2, 2); fp[nfp++] = P(0, 2, 2); own[nf] = 0; nb[nf] = -1; nf++;
    offs[nf] = nfp; fp[nfp++] = P(0, 0, 0); fp[nfp++] = P(1, 0, 0); fp[nfp++] = P(1, 1, 0); fp[nfp++] = P(1, 2, 0); fp[nfp++] = P(0, 2, 0); own[nf] = 0; nb[nf] = -1; nf++;
    offs[nf] = nfp; fp[nfp++] = P(0, 0, 2); fp[nfp++] = P(1, 0, 2); fp[nfp++] = P(1, 1, 2); fp[nfp++] = P(1, 2, 2); fp[nfp++] = P(0, 2, 2); own[nf] = 0; nb[nf] = -1; nf++;
    /* small cells' outer faces */
    for (k = 0; k < 2; k++) for (j = 0; j < 2; j++) {
        int c = 1 + j + 2 * k;
        FACE4(P(2, j, k), P(2, j + 1, k), P(2, j + 1, k + 1), P(2, j, k + 1), c, -1);        /* x = 1 */
        if (j == 0) FACE4(P(1, 0, k), P(2, 0, k), P(2, 0, k + 1), P(1, 0, k + 1), c, -1);  /* y = 0 */
        if (j == 1) FACE4(P(1, 2, k), P(2, 2, k), P(2, 2, k + 1), P(1, 2, k + 1), c, -1);  /* y = 1 */
        if (k == 0) FACE4(P(1, j, 0), P(2, j, 0), P(2, j + 1, 0), P(1, j + 1, 0), c, -1);  /* z = 0 */
        if (k == 1) FACE4(P(1, j, 2), P(2, j, 2), P(2, j + 1, 2), P(1, j + 1, 2), c, -1);  /* z = 1 */
    }
    offs[nf] = nfp;
#undef FACE4
#undef P
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_POLYHEDRAL; g.type = DVR_TYPE_FLOAT64;
    g.point_count = 27; g.x = px; g.y = py; g.z = pz; g.scalar = ps;
    g.cell_count = 5; g.face_count = (size_t)nf; g.internal_face_count = (size_t)ni;
    g.face_offsets = offs; g.face_points = fp; g.owner = own; g.neighbour = nb;
    s = scene_of(&g, 1);
    make_cube_mesh(&hex1, 1, 0);
    s1 = scene_of(&hex1.g, 1);
    CHECK(s && s1);
    for (k = 0; k < NROT; k++) {
        dvr_view v;
        float *a, *b;
        memset(&v, 0, sizeof v);
        memcpy(v.rotate, rot[k], sizeof v.rotate);
        v.scale = 1.2;
        a = render(s, &v, tf_const, 1, 40, 40, NULL);
        b = render(s1, &v, tf_const, 1, 40, 40, NULL);
        CHECK(a && b);
        if (a && b) CHECK_MSG(max_diff(a, b, 40 * 40 * 4) <= 1e-5, "polyhedral vs hexahedron rot %d: %.3g", k, max_diff(a, b, 40 * 40 * 4));
        free(a); free(b);
    }
    dvr_scene_destroy(s);
    /* cell-centred scalars: constant per cell -> every point the same */
    for (k = 0; k < 5; k++) cs[k] = 2.5;
    g.scalar = cs;
    g.scalar_on_cells = 1;
    s = scene_of(&g, 1);
    CHECK(s != NULL);
    if (s) {
        dvr_scene_info in;
        dvr_scene_get_info(s, &in);
        CHECK_NEAR(in.scalar_range[0], 2.5, 1e-12);
        CHECK_NEAR(in.scalar_range[1], 2.5, 1e-12);
    }
    dvr_scene_destroy(s);
    /* bad input */
    {
        dvr_error err;
        dvr_scene *bs = NULL;
        dvr_scene_desc d;
        memset(&d, 0, sizeof d);
        d.grids = &g; d.grid_count = 1;
        own[3] = 9;
        CHECK(dvr_scene_create(&d, &bs, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "owner"));
        own[3] = 0;
        fp[2] = 99;
        CHECK(dvr_scene_create(&d, &bs, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "point index"));
        fp[2] = 0;
        g.internal_face_count = (size_t)nf + 1;
        CHECK(dvr_scene_create(&d, &bs, &err) == DVR_ERROR_INVALID_ARGUMENT);
    }
    dvr_scene_destroy(s1);
    mesh_free(&hex1);
}

/* ---- 4. several grids -------------------------------------------------- */
/* The world direction of every orthographic sight line, from the view's
   definition: down -z after R = Rz Ry Rx, so R^T (0, 0, -1) = -(row 3 of
   R) = (sin ry, -cos ry sin rx, -cos ry cos rx). */
static void view_direction(const dvr_view *v, double dir[3])
{
    double rx = v->rotate[0] * 3.14159265358979323846 / 180, ry = v->rotate[1] * 3.14159265358979323846 / 180;
    dir[0] = sin(ry);
    dir[1] = -cos(ry) * sin(rx);
    dir[2] = -cos(ry) * cos(rx);
}

static void test_multigrid(void)
{
    /* the five common views (orthographic), then views along the x axis
       that look through the gap between the disjoint cubes, in both
       projections */
    static const double gap_rot[4][3] = { { 0, 90, 0 }, { 20, 80, 0 }, { -15, -100, 30 }, { 40, 70, 10 } };
    enum { NVIEW = NROT + 8 };
    mesh a, b, far;
    dvr_grid two[2], gap[2];
    dvr_scene *s1, *s2, *sg;
    dvr_view v;
    int r, k, total_gapped = 0, must_views = 0;
    make_cube_mesh(&a, 4, 1);
    make_cube_mesh(&b, 3, 0);
    make_cube_mesh(&far, 2, 0);
    for (k = 0; k < (int)far.np; k++) far.x[k] += 2.0;     /* [2, 3] x [0,1]^2 */
    two[0] = a.g; two[1] = b.g;                   /* the same cube twice, meshed differently */
    gap[0] = a.g; gap[1] = far.g;
    s1 = scene_of(&a.g, 1);
    s2 = scene_of(two, 2);
    sg = scene_of(gap, 2);
    CHECK(s1 && s2 && sg);
    for (r = 0; r < NVIEW; r++) {
        float *i1, *i2, *ig;
        dvr_scene_info in;
        int W = 60, H = 40, px, py, bad = 0, gapped = 0, bad_gap = 0, must, cannot;
        double c1[6] = { 0, 0, 0, 1, 1, 1 }, c2[6] = { 2, 0, 0, 3, 1, 1 }, dir[3], ratio;
        double worst_gap = 0, worst_gap_want = 0, worst_gap_got = 0;
        memset(&v, 0, sizeof v);
        memcpy(v.rotate, r < NROT ? rot[r] : gap_rot[(r - NROT) % 4], sizeof v.rotate);
        v.projection = r < NROT + 4 ? DVR_PROJECTION_ORTHOGRAPHIC : DVR_PROJECTION_PERSPECTIVE;
        i1 = render(s1, &v, tf_const, 1, W, H, NULL);
        i2 = render(s2, &v, tf_const, 1, W, H, NULL);
        CHECK(i1 && i2);
        if (i1 && i2) CHECK_MSG(max_diff(i1, i2, (size_t)W * H * 4) <= 1e-5, "two copies of a cube, view %d: %.3g", r, max_diff(i1, i2, (size_t)W * H * 4));
        /* two disjoint cubes: chords add, the gap adds nothing */
        ig = render(sg, &v, tf_const, 1, W, H, NULL);
        CHECK(ig != NULL);
        dvr_scene_get_info(sg, &in);
        for (py = 0; ig && py < H; py++)
            for (px = 0; px < W; px++) {
                ray ry = pixel_ray(&v, in.bounds, W, H, px, py);
                double L1 = box_chord(&ry, c1), L2 = box_chord(&ry, c2), want = -expm1(-tf_const[0].tau * (L1 + L2));
                double got = ig[4 * (py * W + px) + 3], e;
                int graze = 0, q;
                for (q = 0; q < 3; q++) {
                    ray rn = ry;
                    rn.o[q] += 1e-4;
                    if ((box_chord(&rn, c1) > 0) != (L1 > 0) || (box_chord(&rn, c2) > 0) != (L2 > 0)) graze = 1;
                    rn.o[q] -= 2e-4;
                    if ((box_chord(&rn, c1) > 0) != (L1 > 0) || (box_chord(&rn, c2) > 0) != (L2 > 0)) graze = 1;
                }
                if (graze) continue;
                e = fabs(got - want);
                if (e > 1e-5 * (want > 1e-2 ? want : 1e-2)) bad++;
                if (L1 > 0 && L2 > 0) {           /* cube, gap, cube along this sight line */
                    gapped++;
                    if (e > 1e-5 * want) bad_gap++;
                    if (e > worst_gap) { worst_gap = e; worst_gap_want = want; worst_gap_got = got; }
                }
            }
        CHECK_MSG(bad == 0, "two disjoint cubes view %d: %d pixels off", r, bad);
        CHECK_MSG(bad_gap == 0, "two disjoint cubes view %d: %d of the %d pixels whose sight line crosses the gap "
                  "are off (the gap adds nothing): alpha %.7f, expected %.7f", r, bad_gap, gapped, worst_gap_got,
                  worst_gap_want);
        /* Which views must look through the gap: a line along dir through
           both unit cubes (offset 2 in x) exists iff |dir_y|, |dir_z| <=
           |dir_x| (box 2 - box 1 = [1, 3] x [-1, 1]^2 must hold a multiple
           of dir). Orthographic: beyond that no pixel can (asserted, so the
           geometry above is checked too). Both projections: the central
           sight line runs through the Vbb's centre, the middle of the gap;
           with |dir_y|, |dir_z| <= 0.75 |dir_x| it meets the facing faces
           at least 0.125 (1.5 pixels) inside both, so pixels around it
           must see cube, gap, cube. */
        view_direction(&v, dir);
        ratio = (fabs(dir[1]) > fabs(dir[2]) ? fabs(dir[1]) : fabs(dir[2])) / fabs(dir[0]);
        must = ratio <= 0.75;
        cannot = v.projection == DVR_PROJECTION_ORTHOGRAPHIC && ratio > 1 + 1e-9;   /* (90, 45, 12): 1 exactly, neither */
        if (must) {
            CHECK_MSG(gapped >= 20, "two disjoint cubes view %d (rot %g,%g,%g, %s): %d pixels see both cubes, "
                      "expected >= 20 (the central sight line runs through both)", r, v.rotate[0], v.rotate[1],
                      v.rotate[2], v.projection ? "ortho" : "persp", gapped);
            must_views++;
        }
        if (cannot)
            CHECK_MSG(gapped == 0, "two disjoint cubes view %d (rot %g,%g,%g): %d pixels see both cubes, but no "
                      "sight line of this direction can", r, v.rotate[0], v.rotate[1], v.rotate[2], gapped);
        total_gapped += gapped;
        free(i1); free(i2); free(ig);
    }
    /* measured: 9 views, 974 pixels */
    CHECK_MSG(must_views >= 9 && total_gapped >= 800, "two disjoint cubes: %d views must see the gap, %d pixels "
              "did (expected >= 9 views, >= 800 pixels)", must_views, total_gapped);
    printf("two disjoint cubes: %d of %d views look through the gap, %d pixels cross cube, gap, cube\n", must_views,
           NVIEW, total_gapped);
    dvr_scene_destroy(s1); dvr_scene_destroy(s2); dvr_scene_destroy(sg);
    mesh_free(&a); mesh_free(&b); mesh_free(&far);
}

/* ---- 5. a surface inside a volume ------------------------------------ */
static void test_surface(void)
{
    mesh cube;
    double sx[4] = { 0.2, 0.8, 0.8, 0.2 }, sy[4] = { 0.2, 0.2, 0.8, 0.8 }, sz[4] = { 0.35, 0.35, 0.35, 0.35 };
    int tris[6] = { 0, 1, 2, 0, 2, 3 };
    dvr_grid g[2];
    dvr_scene *s;
    dvr_view v;
    float *img;
    int W = 40, H = 40, px, py, bad = 0, on = 0, a;
    make_cube_mesh(&cube, 3, 0);
    g[0] = cube.g;
    memset(&g[1], 0, sizeof g[1]);
    g[1].kind = DVR_GRID_SURFACE; g[1].type = DVR_TYPE_FLOAT64;
    g[1].point_count = 4; g[1].x = sx; g[1].y = sy; g[1].z = sz;
    g[1].triangle_count = 2; g[1].triangles = tris;
    g[1].color[0] = 0.9f; g[1].color[1] = 0.5f; g[1].color[2] = 0.1f; g[1].color[3] = 1.0f;
    s = scene_of(g, 2);
    CHECK(s != NULL);
    for (a = 0; a < 2; a++) {
        dvr_scene_info in;
        memset(&v, 0, sizeof v);
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        v.rotate[0] = a ? 20 : 0;                /* tilted: the headlight dims it */
        img = render(s, &v, tf_const, 1, W, H, NULL);
        CHECK(img != NULL);
        dvr_scene_get_info(s, &in);
        for (py = 0; img && py < H; py++)
            for (px = 0; px < W; px++) {
                ray ry = pixel_ray(&v, in.bounds, W, H, px, py);
                double c1[6] = { 0, 0, 0, 1, 1, 1 }, L = box_chord(&ry, c1), t, P[3], want[4];
                double shade = 0.2 + 0.8 * fabs(ry.d[2]);   /* the square's normal is z */
                int e;
                if (fabs(ry.d[2]) < 1e-12) continue;
                t = (0.35 - ry.o[2]) / ry.d[2];
                for (e = 0; e < 3; e++) P[e] = ry.o[e] + t * ry.d[e];
                if (fabs(P[0] - 0.2) < 1e-3 || fabs(P[0] - 0.8) < 1e-3 || fabs(P[1] - 0.2) < 1e-3
                    || fabs(P[1] - 0.8) < 1e-3 || fabs(P[0] - P[1]) < 1e-3)
                    continue;                           /* edges of the square */
                if (P[0] > 0.2 && P[0] < 0.8 && P[1] > 0.2 && P[1] < 0.8) {
                    /* the volume in front: from the entry (z = 1 side) to the square */
                    double t0, t1, Lf, af;
                    static const double nn[6][3] = { { -1, 0, 0 }, { 0, -1, 0 }, { 0, 0, -1 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
                    double hh[6] = { 0, 0, 0, 1, 1, 1 };
                    clip_planes(&ry, nn, hh, 6, &t0, &t1);
                    Lf = t - t0;
                    af = -expm1(-tf_const[0].tau * Lf);
                    want[0] = tf_const[0].r * af + (1 - af) * shade * 0.9;
                    want[1] = tf_const[0].g * af + (1 - af) * shade * 0.5;
                    want[3] = 1.0;
                    on++;
                } else {
                    double al = -expm1(-tf_const[0].tau * L);
                    want[0] = tf_const[0].r * al;
                    want[1] = tf_const[0].g * al;
                    want[3] = al;
                }
                if (fabs(img[4 * (py * W + px)] - want[0]) > 2e-5 || fabs(img[4 * (py * W + px) + 1] - want[1]) > 2e-5
                    || fabs(img[4 * (py * W + px) + 3] - want[3]) > 2e-5)
                    bad++;
            }
        CHECK_MSG(bad == 0, "surface in a cube (view %d): %d pixels off", a, bad);
        CHECK(on > 100);
        free(img);
    }
    dvr_scene_destroy(s);
    mesh_free(&cube);
}

/* ---- 6. bad input ---------------------------------------------------- */
static void test_bad_unstructured(void)
{
    mesh m;
    dvr_scene *s = NULL;
    dvr_scene_desc d;
    dvr_error err;
    int saved;
    make_cube_mesh(&m, 2, 1);
    memset(&d, 0, sizeof d);
    d.grids = &m.g;
    d.grid_count = 1;
    saved = m.cells[5];
    m.cells[5] = (int)m.np;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "index"));
    m.cells[5] = -1;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    m.cells[5] = saved;
    m.types[3] = 42;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "type 42"));
    m.types[3] = DVR_CELL_TETRA;
    /* non-manifold: a tet repeated three times */
    {
        size_t nc = m.nc;
        memcpy(m.cells + 4 * nc, m.cells, 4 * sizeof(int));
        memcpy(m.cells + 4 * nc + 4, m.cells, 4 * sizeof(int));
        m.types[nc] = m.types[nc + 1] = DVR_CELL_TETRA;
        m.g.cell_count = nc + 2;
        CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "non-manifold"));
        m.g.cell_count = nc;
    }
    /* NaN coordinates: those cells are skipped and counted */
    m.x[13] = NAN;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_OK);
    if (s) {
        dvr_scene_info in;
        dvr_view v;
        float *img;
        dvr_scene_get_info(s, &in);
        CHECK(in.invalid_cell_count > 0);
        memset(&v, 0, sizeof v);
        img = render(s, &v, tf_const, 1, 16, 16, NULL);
        CHECK(img != NULL);
        free(img);
        dvr_scene_destroy(s);
    }
    m.g.cells = NULL;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    m.g.cells = m.cells;
    m.g.index_type = (dvr_index_type)5;
    CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT);
    m.g.index_type = DVR_INDEX_INT32;
    {   /* a surface with a bad colour and an index out of range */
        dvr_grid sg;
        int tri[3] = { 0, 1, 7 };
        memset(&sg, 0, sizeof sg);
        sg.kind = DVR_GRID_SURFACE; sg.type = DVR_TYPE_FLOAT64;
        sg.point_count = 3; sg.x = m.x; sg.y = m.y; sg.z = m.z;
        sg.triangle_count = 1; sg.triangles = tri;
        sg.color[3] = 2;
        d.grids = &sg;
        CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "colour"));
        sg.color[3] = 1;
        CHECK(dvr_scene_create(&d, &s, &err) == DVR_ERROR_INVALID_ARGUMENT && strstr(err.message, "index 7"));
    }
    mesh_free(&m);
}

int main(void)
{
    test_single_tet();
    test_cube_kinds();
    test_orientation();
    test_polyhedral();
    test_multigrid();
    test_surface();
    test_bad_unstructured();
    return test_summary();
}
