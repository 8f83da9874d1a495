/* 02_plot3d.c - render a Plot3D grid + solution pair: the density, one
   scene grid per block, 500 x 500, seen from rotation (-90, -10, 0).

       cc -std=c99 -O2 -I. examples/02_plot3d.c -o build/02_plot3d -lm -lpthread
       build/02_plot3d [grid.xyz solution.q [out.png]]
   From the repository root the defaults are the NASA blunt fin in
   ../shared/data/bluntfin and 02_plot3d.png. */
#define DVR_IMPLEMENTATION            /* this file holds dvr's implementation */
#include "dvr.h"
#include "tools/dvr_io.h"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>      /* Debian: libstb-dev */

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    const char *xyz_path = argc > 2 ? argv[1] : "../shared/data/bluntfin/bluntfinxyz.bin";
    const char *q_path = argc > 2 ? argv[2] : "../shared/data/bluntfin/bluntfinq.bin";
    const char *out_path = argc > 3 ? argv[3] : "02_plot3d.png";
    dvr_plot3d *xyz = NULL, *q = NULL;   /* the files, as read */
    dvr_grid *grids = NULL;              /* one per block */
    void **density = NULL;               /* one derived array per block */
    dvr_scene *scene = NULL;
    float *rgba = NULL;                  /* the float image */
    unsigned char *rgba8 = NULL;         /* the same in 8 bits, for the PNG */
    dvr_error err;                       /* code and message on failure */
    int blocks = 0, status = 1;

    /* 1. Read both files (every format detail is detected) and check that
          the solution has the grid's blocks. */
    if (dvr_plot3d_read(xyz_path, DVR_PLOT3D_XYZ, NULL, &xyz, &err) != DVR_OK ||
        dvr_plot3d_read(q_path, DVR_PLOT3D_Q, NULL, &q, &err) != DVR_OK ||
        dvr_plot3d_match(xyz, q, &err) != DVR_OK) goto fail;
    blocks = xyz->block_count;

    /* 2. A grid per block: the density derived from Q in the coordinates'
          real type (one type per grid), then the block's coordinates and
          IBLANK with it as a dvr_grid. */
    grids = calloc((size_t)blocks, sizeof *grids);
    density = calloc((size_t)blocks, sizeof *density);
    if (!grids || !density) goto oom;
    for (int b = 0; b < blocks; b++) {
        const dvr_plot3d_block *g = &xyz->blocks[b];
        size_t bytes = g->point_count * (g->type == DVR_TYPE_FLOAT64 ? 8 : 4);
        if (!(density[b] = malloc(bytes))) goto oom;
        if (dvr_plot3d_derive(q, b, DVR_P3D_DENSITY, 0, g->type, density[b], &err) != DVR_OK ||
            dvr_plot3d_grid(xyz, b, density[b], g->type, &grids[b], &err) != DVR_OK)
            goto fail;
    }

    /* 3. The scene, and the default transfer function over its range. */
    if (dvr_scene_create(&(dvr_scene_desc){ .grids = grids, .grid_count = (size_t)blocks },
                         &scene, &err) != DVR_OK) goto fail;
    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
    dvr_tf_default(scene, tf);

    /* 4. Render 500 x 500, looking along the fin. */
    if (!(rgba = malloc(500 * 500 * 4 * sizeof(float))) || !(rgba8 = malloc(500 * 500 * 4)))
        goto oom;
    dvr_image image = { 500, 500, rgba };
    dvr_render_desc rd = { .view = { .rotate = { -90, -10, 0 } },
                           .tf = { tf, DVR_TF_DEFAULT_POINT_COUNT } };
    if (dvr_render(scene, &rd, &image, NULL, &err) != DVR_OK) goto fail;

    /* 5. Over black, top row first, to PNG. */
    dvr_image_to_rgba8(&image, (const float[3]){ 0, 0, 0 }, rgba8);
    if (!stbi_write_png(out_path, 500, 500, 4, rgba8, 500 * 4)) {
        fprintf(stderr, "02_plot3d: cannot write %s\n", out_path);
        goto done;
    }
    printf("wrote %s\n", out_path);
    status = 0;
    goto done;

oom:
    fprintf(stderr, "02_plot3d: out of memory\n");
    goto done;
fail:
    fprintf(stderr, "02_plot3d: %s\n", err.message);
done:
    /* 6. Clean up in reverse order. */
    free(rgba8);
    free(rgba);
    if (scene) dvr_scene_destroy(scene);
    for (int b = 0; density && b < blocks; b++) free(density[b]);
    free(density);
    free(grids);
    dvr_plot3d_free(q);
    dvr_plot3d_free(xyz);
    return status;
}
