/* 03_overset.c - two intersecting grids in one scene, as overset CFD grids
   are: a coarse Cartesian background box and a finer curvilinear O-grid
   shell around a sphere, cut into the box. Both sample one analytic field
   (a flow past the sphere: the potential-flow speed). Where the grids
   overlap, every stretch of a sight line is counted once; the inside of
   the sphere is a hole of the background grid (IBLANK 0), so nothing is
   drawn there.

       cc -std=c99 -O2 -I. examples/03_overset.c -o build/03_overset -lm -lpthread
       build/03_overset [out.png]                  (default 03_overset.png) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define NB 24                      /* background: NB^3 points on [-2, 2]^3 */
#define NR 12                      /* shell: radial points, r from 1 to 1.6 */
#define NT 24                      /* shell: polar points */
#define NP 48                      /* shell: azimuthal points (the seam repeats) */

/* Speed of potential flow past a unit sphere, free stream 1 along x. */
static double speed(double x, double y, double z)
{
    double r2 = x * x + y * y + z * z, r5 = r2 * r2 * sqrt(r2);
    double u = 1 + (r5 > 0 ? (0.5 / r5) * (r2 - 3 * x * x) : 0);   /* u = dphi/dx, ... */
    double v = r5 > 0 ? -1.5 * x * y / r5 : 0, w = r5 > 0 ? -1.5 * x * z / r5 : 0;
    return sqrt(u * u + v * v + w * w);
}

int main(int argc, char **argv)
{
    const char *out_path = argc > 1 ? argv[1] : "03_overset.png";
    static float bx[NB], by[NB], bz[NB];                   /* background axes (rectilinear) */
    static float bs[NB * NB * NB];                         /* background scalar */
    static int biblank[NB * NB * NB];                      /* 0 inside the sphere */
    static float sx[NR * NT * NP], sy[NR * NT * NP], sz[NR * NT * NP], ss[NR * NT * NP];
    dvr_scene *scene = NULL;
    dvr_error err;
    int status = 1;

    /* 1. The background box: a rectilinear grid, blanked inside the body. */
    for (int i = 0; i < NB; i++) bx[i] = by[i] = bz[i] = -2.0f + 4.0f * i / (NB - 1);
    for (int k = 0; k < NB; k++)
        for (int j = 0; j < NB; j++)
            for (int i = 0; i < NB; i++) {
                int v = i + NB * (j + NB * k);
                double r = sqrt(bx[i] * bx[i] + by[j] * by[j] + bz[k] * bz[k]);
                bs[v] = (float)speed(bx[i], by[j], bz[k]);
                biblank[v] = r > 1.0;                      /* a hole where the body is */
            }

    /* 2. The shell: a curvilinear grid fitted to the sphere. */
    for (int k = 0; k < NP; k++)
        for (int j = 0; j < NT; j++)
            for (int i = 0; i < NR; i++) {
                int v = i + NR * (j + NT * k);
                double r = 1.0 + 0.6 * i / (NR - 1);
                double th = 3.14159265358979 * (0.02 + 0.96 * j / (NT - 1));   /* keep off the poles */
                double ph = 2 * 3.14159265358979 * (k % (NP - 1)) / (NP - 1);
                sx[v] = (float)(r * cos(th));
                sy[v] = (float)(r * sin(th) * cos(ph));
                sz[v] = (float)(r * sin(th) * sin(ph));
                ss[v] = (float)speed(sx[v], sy[v], sz[v]);
            }

    /* 3. Two grids, one scene. */
    dvr_grid grids[2] = {
        { .kind = DVR_GRID_RECTILINEAR, .type = DVR_TYPE_FLOAT32, .ni = NB, .nj = NB, .nk = NB,
          .x = bx, .y = by, .z = bz, .scalar = bs, .iblank = biblank },
        { .kind = DVR_GRID_CURVILINEAR, .type = DVR_TYPE_FLOAT32, .ni = NR, .nj = NT, .nk = NP,
          .x = sx, .y = sy, .z = sz, .scalar = ss } };
    if (dvr_scene_create(&(dvr_scene_desc){ .grids = grids, .grid_count = 2 }, &scene, &err) != DVR_OK) {
        fprintf(stderr, "03_overset: %s\n", err.message);
        return 1;
    }

    /* 4. A transfer function on the speed: slow (blue, faint) to fast (red). */
    const dvr_tf_point tf[4] = { { 0.0, 0.1, 0.2, 1.0, 0.6 }, { 0.8, 0.1, 0.6, 0.9, 0.05 },
                                 { 1.2, 1.0, 0.8, 0.1, 0.3 }, { 1.5, 1.0, 0.1, 0.0, 2.5 } };

    /* 5. Render, two threads, and write the PNG. */
    dvr_image image = { 500, 500, malloc(500 * 500 * 4 * sizeof(float)) };
    unsigned char *rgba8 = malloc(500 * 500 * 4);
    if (!image.rgba || !rgba8) {
        fprintf(stderr, "03_overset: out of memory\n");
        goto done;
    }
    dvr_render_desc rd = { .view = { .rotate = { -60, 25, 0 }, .scale = 1.2 },
                           .tf = { tf, 4 }, .thread_count = 2 };
    if (dvr_render(scene, &rd, &image, NULL, &err) != DVR_OK) {
        fprintf(stderr, "03_overset: %s\n", err.message);
        goto done;
    }
    dvr_image_to_rgba8(&image, (const float[3]){ 0, 0, 0 }, rgba8);
    if (!stbi_write_png(out_path, 500, 500, 4, rgba8, 500 * 4)) {
        fprintf(stderr, "03_overset: cannot write %s\n", out_path);
        goto done;
    }
    printf("wrote %s\n", out_path);
    status = 0;
done:
    free(rgba8);
    free(image.rgba);
    dvr_scene_destroy(scene);
    return status;
}
