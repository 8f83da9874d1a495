/* 01_cube.c - the smallest complete dvr program: a grid built in memory,
   rendered, written as PNG.

   The grid is the unit cube as a 16 x 16 x 16 curvilinear lattice; the
   scalar is a Gaussian blob in the middle plus a gentle ramp along x.

       cc -std=c99 -O2 -I. examples/01_cube.c -o build/01_cube -lm -lpthread
       build/01_cube [out.png]                       (default 01_cube.png) */
#define DVR_IMPLEMENTATION            /* this file holds dvr's implementation */
#include "dvr.h"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>      /* Debian: libstb-dev */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define N 16                           /* vertices per direction */

int main(int argc, char **argv)
{
    const char *out_path = argc > 1 ? argv[1] : "01_cube.png";
    static float x[N * N * N], y[N * N * N], z[N * N * N];  /* vertex positions */
    static float density[N * N * N];                        /* one scalar per vertex */
    dvr_scene *scene = NULL;                                /* built from the grid */
    dvr_error err;                                          /* code and message on failure */
    int status = 1;                                         /* exit status, until it worked */

    /* 1. Fill the lattice, i fastest: points of [0,1]^3 and the field. */
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                int v = i + N * (j + N * k);
                x[v] = (float)i / (N - 1);
                y[v] = (float)j / (N - 1);
                z[v] = (float)k / (N - 1);
                double r2 = (x[v] - 0.5) * (x[v] - 0.5) + (y[v] - 0.5) * (y[v] - 0.5)
                          + (z[v] - 0.5) * (z[v] - 0.5);
                density[v] = (float)(exp(-r2 / 0.04) + 0.3 * x[v]);
            }

    /* 2. Describe the grid: it points at our arrays, nothing is copied. */
    dvr_grid grid = { .kind = DVR_GRID_CURVILINEAR, .type = DVR_TYPE_FLOAT32,
                      .ni = N, .nj = N, .nk = N, .x = x, .y = y, .z = z,
                      .scalar = density };

    /* 3. Build the scene: checks the grid, finds its bounds and range. */
    if (dvr_scene_create(&(dvr_scene_desc){ .grids = &grid, .grid_count = 1 }, &scene,
                         &err) != DVR_OK) {
        fprintf(stderr, "01_cube: %s\n", err.message);
        return 1;
    }

    /* 4. The built-in transfer function over the scene's scalar range. */
    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
    dvr_tf_default(scene, tf);

    /* 5. An image in our memory: float RGBA, premultiplied, bottom row first. */
    dvr_image image = { 400, 400, malloc(400 * 400 * 4 * sizeof(float)) };
    unsigned char *rgba8 = malloc(400 * 400 * 4);
    if (!image.rgba || !rgba8) {
        fprintf(stderr, "01_cube: out of memory\n");
        goto done;
    }

    /* 6. Render, looking at the cube from a corner. */
    dvr_render_desc rd = { .view = { .rotate = { 30, -35, 0 } },
                           .tf = { tf, DVR_TF_DEFAULT_POINT_COUNT } };
    if (dvr_render(scene, &rd, &image, NULL, &err) != DVR_OK) {
        fprintf(stderr, "01_cube: %s\n", err.message);
        goto done;
    }

    /* 7. Over a black background, to 8 bits top row first, and to PNG. */
    dvr_image_to_rgba8(&image, (const float[3]){ 0, 0, 0 }, rgba8);
    if (!stbi_write_png(out_path, 400, 400, 4, rgba8, 400 * 4)) {
        fprintf(stderr, "01_cube: cannot write %s\n", out_path);
        goto done;
    }
    printf("wrote %s\n", out_path);
    status = 0;

done:
    /* 8. Clean up in reverse order. */
    free(rgba8);
    free(image.rgba);
    dvr_scene_destroy(scene);
    return status;
}
