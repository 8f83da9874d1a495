/* 04_tetra.c - a tetrahedral mesh from a file, rendered to PNG: the VTK
   legacy reader of tools/dvr_io.h gives a DVR_GRID_UNSTRUCTURED grid, and
   the scene finds its unique faces once.

       cc -std=c99 -O2 -I. examples/04_tetra.c -o build/04_tetra -lm -lpthread
       build/04_tetra [mesh.vtk [out.png]]
       (default ../shared/data/post_tetra_vtk/post.vtk, 04_tetra.png) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    const char *in_path = argc > 1 ? argv[1] : "../shared/data/post_tetra_vtk/post.vtk";
    const char *out_path = argc > 2 ? argv[2] : "04_tetra.png";
    dvr_io_mesh mesh;                           /* owns the file's arrays */
    dvr_scene *scene = NULL;
    dvr_scene_info info;
    dvr_error err;
    int status = 1;

    /* 1. Read the mesh; its first point scalar is the field. */
    if (dvr_io_vtk_read(in_path, NULL, &mesh, &err) != DVR_OK) {
        fprintf(stderr, "04_tetra: %s\n", err.message);
        return 1;
    }

    /* 2. The scene: unique faces, boundary faces wound outward, the k-d tree. */
    if (dvr_scene_create(&(dvr_scene_desc){ .grids = &mesh.grid, .grid_count = 1 }, &scene,
                         &err) != DVR_OK) {
        fprintf(stderr, "04_tetra: %s\n", err.message);
        dvr_io_mesh_free(&mesh);
        return 1;
    }
    dvr_scene_get_info(scene, &info);
    printf("%s: %llu points, %llu cells, %llu unique triangles\n", in_path,
           (unsigned long long)info.vertex_count, (unsigned long long)info.cell_count,
           (unsigned long long)info.polygon_count);

    /* 3. The built-in transfer function, 500 x 500, two threads. */
    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
    dvr_tf_default(scene, tf);
    dvr_image image = { 500, 500, malloc(500 * 500 * 4 * sizeof(float)) };
    unsigned char *rgba8 = malloc(500 * 500 * 4);
    if (!image.rgba || !rgba8) {
        fprintf(stderr, "04_tetra: out of memory\n");
        goto done;
    }
    dvr_render_desc rd = { .view = { .rotate = { -60, 20, 0 } },
                           .tf = { tf, DVR_TF_DEFAULT_POINT_COUNT }, .thread_count = 2 };
    if (dvr_render(scene, &rd, &image, NULL, &err) != DVR_OK) {
        fprintf(stderr, "04_tetra: %s\n", err.message);
        goto done;
    }

    /* 4. To PNG. */
    dvr_image_to_rgba8(&image, (const float[3]){ 0, 0, 0 }, rgba8);
    if (!stbi_write_png(out_path, 500, 500, 4, rgba8, 500 * 4)) {
        fprintf(stderr, "04_tetra: cannot write %s\n", out_path);
        goto done;
    }
    printf("wrote %s\n", out_path);
    status = 0;
done:
    free(rgba8);
    free(image.rgba);
    dvr_scene_destroy(scene);
    dvr_io_mesh_free(&mesh);
    return status;
}
