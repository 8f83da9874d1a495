/* The scanline renderer against the independent brute-force ray caster
   (tools/raycast_ref.h: double precision, per-pixel ray-triangle
   intersection of the same triangles, hits sorted, the same segment rule)
   on real data: the NASA blunt fin and the oxygen post (an O-grid with
   IBLANK), perspective and orthographic, with and without a restrict box.
   Agreement: 2e-3 per channel at every pixel whose centre is not within
   a hair of a polygon edge of the silhouette (where the two renderers may
   legitimately decide coverage differently); the count of such pixels is
   bounded too. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include "../tools/raycast_ref.h"
#include "../tools/dvr_io.h"
#include <string.h>

typedef struct {
    dvr_plot3d *xyz, *q;
    float *scalar;
    dvr_grid grid;
} dataset;

static int load(dataset *d, const char *xyz, const char *q, dvr_plot3d_function fn)
{
    char px[512], pq[512];
    dvr_error err;
    size_t n;
    memset(d, 0, sizeof *d);
    snprintf(px, sizeof px, "%s/%s", test_data_dir(), xyz);
    snprintf(pq, sizeof pq, "%s/%s", test_data_dir(), q);
    if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &d->xyz, &err) != DVR_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 0;
    }
    if (dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &d->q, &err) != DVR_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 0;
    }
    {
        const dvr_plot3d_block *b = &d->xyz->blocks[0];
        n = (size_t)b->ni * b->nj * b->nk;
        d->scalar = (float *)malloc(n * sizeof(float));
        if (dvr_plot3d_derive(d->q, 0, fn, 0, DVR_TYPE_FLOAT32, d->scalar, &err) != DVR_OK) {
            fprintf(stderr, "%s\n", err.message);
            return 0;
        }
        memset(&d->grid, 0, sizeof d->grid);
        d->grid.kind = DVR_GRID_CURVILINEAR;
        d->grid.type = b->type;
        d->grid.ni = b->ni; d->grid.nj = b->nj; d->grid.nk = b->nk;
        d->grid.x = b->x; d->grid.y = b->y; d->grid.z = b->z;
        d->grid.iblank = b->iblank;
        if (b->type != DVR_TYPE_FLOAT32) return 0;
        d->grid.scalar = d->scalar;
    }
    return 1;
}

static void unload(dataset *d)
{
    dvr_plot3d_free(d->xyz);
    dvr_plot3d_free(d->q);
    free(d->scalar);
}

static void compare_grids(const char *name, const dvr_grid *g, size_t ng, const dvr_view *v,
                          const dvr_tf_point *tf, size_t ntf, int W, int H);

/* The exact rule against the reference's converged rule (adaptive
   quadrature of each segment's integral): RMSE below 1e-4, the target. */
static void compare_exact(const char *name, const dvr_grid *g, const dvr_view *v, const dvr_tf_point *tf,
                          size_t ntf, int W, int H)
{
    dvr_scene *s = NULL;
    dvr_error err;
    dvr_scene_desc sd;
    dvr_render_desc rd;
    dvr_image im;
    float *a = (float *)calloc((size_t)W * H * 4, sizeof(float));
    double *r = (double *)calloc((size_t)W * H * 4, sizeof(double)), worst = 0, sq = 0;
    char msg[256];
    int i;
    memset(&sd, 0, sizeof sd);
    sd.grids = g;
    sd.grid_count = 1;
    CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.transparency_epsilon = -1;
    rd.segment_rule = DVR_SEGMENT_RULE_EXACT;
    im.width = W; im.height = H; im.rgba = a;
    CHECK(s && dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
    CHECK_MSG(ref_render_rule(g, 1, v, tf, ntf, W, H, REF_RULE_CONVERGED, r, msg, sizeof msg) == 0, "%s", msg);
    for (i = 0; i < W * H * 4; i++) {
        double d = fabs(a[i] - r[i]);
        if (d > worst) worst = d;
        sq += d * d;
    }
    CHECK_MSG(sqrt(sq / (W * H * 4)) < 1e-4, "%s: exact rule RMSE %.3g from the converged reference", name,
              sqrt(sq / (W * H * 4)));
    printf("%s, exact rule: RMSE %.2g, worst %.2g from the converged reference\n", name, sqrt(sq / (W * H * 4)), worst);
    dvr_scene_destroy(s);
    free(a);
    free(r);
}

static void compare(const char *name, const dvr_grid *g, const dvr_view *v, const dvr_tf_point *tf,
                    size_t ntf, int W, int H)
{
    compare_grids(name, g, 1, v, tf, ntf, W, H);
}

static void compare_grids(const char *name, const dvr_grid *g, size_t ng, const dvr_view *v,
                          const dvr_tf_point *tf, size_t ntf, int W, int H)
{
    dvr_scene *s = NULL;
    dvr_error err;
    dvr_scene_desc sd;
    dvr_render_desc rd;
    dvr_image im;
    float *a = (float *)calloc((size_t)W * H * 4, sizeof(float));
    double *r = (double *)calloc((size_t)W * H * 4, sizeof(double));
    char msg[256];
    int i, off = 0, lit = 0;
    double worst = 0;
    memset(&sd, 0, sizeof sd);
    sd.grids = g;
    sd.grid_count = ng;
    CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
    memset(&rd, 0, sizeof rd);
    rd.view = *v;
    rd.tf.points = tf;
    rd.tf.point_count = ntf;
    rd.transparency_epsilon = -1;          /* the reference never stops early */
    rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;   /* against the reference's average rule */
    im.width = W; im.height = H; im.rgba = a;
    CHECK(s && dvr_render(s, &rd, &im, NULL, &err) == DVR_OK);
    CHECK_MSG(ref_render(g, ng, v, tf, ntf, W, H, r, msg, sizeof msg) == 0, "%s", msg);
    for (i = 0; i < W * H; i++) {
        int c, bad = 0;
        for (c = 0; c < 4; c++) {
            double d = fabs(a[4 * i + c] - r[4 * i + c]);
            if (d > worst) worst = d;
            if (d > 2e-3) bad = 1;
        }
        if (r[4 * i + 3] > 0.01) lit++;
        off += bad;
    }
    /* A pixel may differ only where a sight line grazes a silhouette edge;
       allow at most 0.2% of the pixels. */
    CHECK_MSG(off <= W * H / 500, "%s: %d of %d pixels differ by more than 2e-3 (worst %.3g)",
              name, off, W * H, worst);
    CHECK_MSG(lit > W * H / 20, "%s: only %d pixels lit: the comparison would mean little", name, lit);
    printf("%s: %dx%d, %d lit, %d pixels beyond 2e-3, worst channel difference %.2g\n", name, W, H,
           lit, off, worst);
    dvr_scene_destroy(s);
    free(a);
    free(r);
}

int main(void)
{
    char probe[512];
    FILE *f;
    dataset fin, post;
    snprintf(probe, sizeof probe, "%s/bluntfin/bluntfinxyz.bin", test_data_dir());
    f = fopen(probe, "rb");
    if (!f) {
        SKIP("../shared/data is absent (set DVR_DATA): no comparison with the reference on real data");
        return test_summary();
    }
    fclose(f);

    if (load(&fin, "bluntfin/bluntfinxyz.bin", "bluntfin/bluntfinq.bin", DVR_P3D_DENSITY)) {
        dvr_scene *s;
        dvr_scene_desc sd;
        dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
        dvr_view v;
        dvr_error err;
        memset(&sd, 0, sizeof sd);
        sd.grids = &fin.grid;
        sd.grid_count = 1;
        CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
        dvr_tf_default(s, tf);
        dvr_scene_destroy(s);
        memset(&v, 0, sizeof v);
        v.rotate[0] = -90; v.rotate[1] = -10;
        compare("blunt fin, perspective (-90,-10,0)", &fin.grid, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
        compare_exact("blunt fin, perspective (-90,-10,0)", &fin.grid, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 64, 64);
        {   /* a sharp transfer function: a 1% peak in density */
            static const dvr_tf_point peak[5] = { { 0.19, 0.1, 0.2, 0.9, 0.0 }, { 1.45, 0.1, 0.2, 0.9, 0.0 },
                                                  { 1.50, 1.0, 0.8, 0.1, 8.0 }, { 1.55, 0.1, 0.2, 0.9, 0.0 },
                                                  { 4.98, 0.1, 0.2, 0.9, 0.0 } };
            compare_exact("blunt fin, a 1% density peak", &fin.grid, &v, peak, 5, 64, 64);
        }
        v.rotate[0] = 30; v.rotate[1] = 50; v.scale = 1.6;
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        compare("blunt fin, orthographic (30,50,0) scale 1.6", &fin.grid, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 80, 80);
        v.projection = DVR_PROJECTION_PERSPECTIVE;
        v.has_restrict_box = 1;
        v.restrict_box[0] = -3; v.restrict_box[1] = 0.5; v.restrict_box[2] = -1;
        v.restrict_box[3] = 6; v.restrict_box[4] = 5; v.restrict_box[5] = 4;
        compare("blunt fin, restrict box", &fin.grid, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 80, 80);
    } else CHECK(!"blunt fin did not load");
    unload(&fin);

    if (load(&post, "oxygen_post/postxyz.bin", "oxygen_post/postq.bin", DVR_P3D_VELOCITY_MAGNITUDE)) {
        /* a TF over the velocity magnitude; the post's hole (r < 0.5) and
           the space outside r = 15 must stay empty */
        static const dvr_tf_point tf[4] = { { 0.0, 0.1, 0.2, 0.9, 0.00 }, { 0.4, 0.1, 0.8, 0.6, 0.05 },
                                            { 0.9, 1.0, 0.8, 0.1, 0.15 }, { 1.4, 1.0, 0.1, 0.1, 0.40 } };
        dvr_view v;
        memset(&v, 0, sizeof v);
        v.rotate[0] = -60; v.rotate[1] = 20;
        compare("oxygen post, perspective (-60,20,0)", &post.grid, &v, tf, 4, 80, 80);
        compare_exact("oxygen post, perspective (-60,20,0)", &post.grid, &v, tf, 4, 64, 64);
        v.rotate[0] = 0; v.rotate[1] = 0; v.scale = 2.5;
        v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
        compare("oxygen post, along the axis, scale 2.5", &post.grid, &v, tf, 4, 72, 72);
    } else CHECK(!"oxygen post did not load");
    unload(&post);

    {   /* the two overlapping blunt-fin blocks (multi-grid Plot3D, double) in one scene */
        char px[512], pq[512];
        dvr_plot3d *xyz = NULL, *q = NULL;
        dvr_error err;
        snprintf(px, sizeof px, "%s/plot3d_multiblock_bluntfin/multi-bin.xyz", test_data_dir());
        snprintf(pq, sizeof pq, "%s/plot3d_multiblock_bluntfin/multi-bin.q", test_data_dir());
        if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK
            && dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK && xyz->block_count == 2) {
            dvr_grid g[2];
            double *rho[2];
            dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
            dvr_scene *s;
            dvr_scene_desc sd;
            dvr_view v;
            int b;
            for (b = 0; b < 2; b++) {
                const dvr_plot3d_block *k = &xyz->blocks[b];
                rho[b] = (double *)malloc(k->point_count * sizeof(double));
                CHECK(dvr_plot3d_derive(q, b, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT64, rho[b], &err) == DVR_OK);
                memset(&g[b], 0, sizeof g[b]);
                g[b].kind = DVR_GRID_CURVILINEAR; g[b].type = k->type;
                g[b].ni = k->ni; g[b].nj = k->nj; g[b].nk = k->nk;
                g[b].x = k->x; g[b].y = k->y; g[b].z = k->z; g[b].scalar = rho[b];
            }
            memset(&sd, 0, sizeof sd);
            sd.grids = g; sd.grid_count = 2;
            CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
            dvr_tf_default(s, tf);
            dvr_scene_destroy(s);
            memset(&v, 0, sizeof v);
            v.rotate[0] = -90; v.rotate[1] = -10;
            compare_grids("two-block blunt fin, perspective (-90,-10,0)", g, 2, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
            v.rotate[0] = 35; v.rotate[1] = 60; v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            compare_grids("two-block blunt fin, orthographic (35,60,0)", g, 2, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 80, 80);
            free(rho[0]); free(rho[1]);
        } else SKIP("the multi-block Plot3D set could not be read: two-grid comparison skipped");
        dvr_plot3d_free(xyz);
        dvr_plot3d_free(q);
    }
    {   /* the tetrahedral post (VTK legacy), and the bullet: a body inside a box
           (AFLR3; non-convex with an internal boundary, so sight lines through
           the body must get only the segments outside it) */
        char path[512];
        dvr_io_mesh m;
        dvr_error err;
        snprintf(path, sizeof path, "%s/post_tetra_vtk/post.vtk", test_data_dir());
        if (dvr_io_vtk_read(path, NULL, &m, &err) == DVR_OK) {
            dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
            dvr_scene *s;
            dvr_scene_desc sd;
            dvr_view v;
            memset(&sd, 0, sizeof sd);
            sd.grids = &m.grid; sd.grid_count = 1;
            CHECK(dvr_scene_create(&sd, &s, &err) == DVR_OK);
            dvr_tf_default(s, tf);
            dvr_scene_destroy(s);
            memset(&v, 0, sizeof v);
            v.rotate[0] = -60; v.rotate[1] = 20;
            /* post.vtk has a non-conforming seam (coincident faces split along
               different diagonals): at equal depth either order is right, and
               the two renderers may differ there by up to ~1e-3 */
            compare("post.vtk, perspective (-60,20,0)", &m.grid, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
            v.rotate[0] = 0; v.rotate[1] = 0; v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            compare("post.vtk, orthographic along z", &m.grid, &v, tf, DVR_TF_DEFAULT_POINT_COUNT, 96, 96);
            dvr_io_mesh_free(&m);
        } else SKIP("post.vtk could not be read: comparison skipped");
        snprintf(path, sizeof path, "%s/bullet_ugrid/bullet-inviscid.ugrid", test_data_dir());
        if (dvr_io_ugrid_read(path, DVR_IO_UGRID_DISTANCE, &m, &err) == DVR_OK) {
            /* distance from the centroid; the body is near the middle of the
               [-100, 100]^3 box: zoom in on it, orthographic (a perspective eye
               would sit inside the grid), with a transfer function for the near field */
            static const dvr_tf_point tf[3] = { { 0, 1.0, 0.3, 0.1, 0.8 }, { 5, 0.2, 0.8, 0.3, 0.2 }, { 200, 0.1, 0.2, 1.0, 0.0 } };
            dvr_view v;
            memset(&v, 0, sizeof v);
            v.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            v.has_restrict_box = 1;
            v.restrict_box[0] = -1; v.restrict_box[1] = -2; v.restrict_box[2] = -2;
            v.restrict_box[3] = 6;  v.restrict_box[4] = 2;  v.restrict_box[5] = 2;
            v.rotate[0] = 90;
            compare("bullet, orthographic, zoomed on the body", &m.grid, &v, tf, 3, 80, 80);
            v.rotate[0] = 30; v.rotate[1] = 40;
            compare("bullet, orthographic (30,40,0)", &m.grid, &v, tf, 3, 80, 80);
            memset(&v, 0, sizeof v);
            compare("bullet, whole box, perspective", &m.grid, &v, tf, 3, 64, 64);
            dvr_io_mesh_free(&m);
        } else SKIP("the bullet mesh could not be read: comparison skipped");
    }
    {   /* a lit surface among a volume, in perspective: the headlight follows
           each pixel's sight line in both renderers */
        static double x[8], y[8], z[8], sc[8];
        static double sx[4] = { 0.1, 0.9, 0.9, 0.1 }, sy[4] = { 0.15, 0.1, 0.85, 0.9 }, sz[4] = { 0.3, 0.45, 0.6, 0.4 };
        static int tri[6] = { 0, 1, 2, 0, 2, 3 };
        static const dvr_tf_point tf[2] = { { 0, 0.2, 0.4, 1.0, 0.8 }, { 1, 1.0, 0.6, 0.2, 2.0 } };
        dvr_grid g[2];
        dvr_view v;
        int k;
        for (k = 0; k < 8; k++) { x[k] = k & 1; y[k] = (k >> 1) & 1; z[k] = (k >> 2) & 1; sc[k] = 0.5 * x[k] + 0.5 * z[k]; }
        memset(g, 0, sizeof g);
        g[0].kind = DVR_GRID_CURVILINEAR; g[0].type = DVR_TYPE_FLOAT64;
        g[0].ni = g[0].nj = g[0].nk = 2; g[0].x = x; g[0].y = y; g[0].z = z; g[0].scalar = sc;
        g[1].kind = DVR_GRID_SURFACE; g[1].type = DVR_TYPE_FLOAT64;
        g[1].point_count = 4; g[1].x = sx; g[1].y = sy; g[1].z = sz;
        g[1].triangle_count = 2; g[1].triangles = tri;
        g[1].color[0] = 0.9f; g[1].color[1] = 0.7f; g[1].color[2] = 0.2f; g[1].color[3] = 0.6f;
        memset(&v, 0, sizeof v);
        v.rotate[0] = 35; v.rotate[1] = -25; v.scale = 1.4;
        compare_grids("a half-transparent surface in a cube, perspective", g, 2, &v, tf, 2, 64, 64);
    }
    return test_summary();
}
