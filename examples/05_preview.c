/* 05_preview.c - a quick preview first, then the full image (paper §5.3).

   The scene's k-d tree carries, per node, a trilinear model of the data in
   its region and the model's error. A preview draws every node whose error
   is small enough as one box with its model instead of its polygons, and
   the rest in full detail, through the same renderer. Here: a grid whose
   field is smooth almost everywhere and sharp in one corner, rendered as a
   mixed preview at a few acceptable errors, then in full; for each, the
   time, how many nodes were drawn by their model, and the difference from
   the full image.

       cc -std=c99 -O2 -I. examples/05_preview.c -o build/05_preview -lm -lpthread
       build/05_preview [out.png]           (writes out.png and out-preview.png;
                                              default 05_preview.png) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>      /* Debian: libstb-dev */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 48                           /* vertices per direction */
#define W 400                          /* image size */

static int write_png(const char *path, const dvr_image *image, unsigned char *rgba8)
{
    dvr_image_to_rgba8(image, (const float[3]){ 0, 0, 0 }, rgba8);
    if (!stbi_write_png(path, image->width, image->height, 4, rgba8, image->width * 4)) {
        fprintf(stderr, "05_preview: cannot write %s\n", path);
        return 0;
    }
    printf("wrote %s\n", path);
    return 1;
}

int main(int argc, char **argv)
{
    const char *out_path = argc > 1 ? argv[1] : "05_preview.png";
    static float x[N * N * N], y[N * N * N], z[N * N * N], s[N * N * N];
    static const double errors[] = { 0.2, 0.05, 0.01 };   /* fractions of the scalar range */
    char preview_path[512];
    dvr_scene *scene = NULL;
    dvr_error err;
    int status = 1;

    /* 1. A gently bent unit cube; a smooth field, plus a sharp ripple where
          x, y and z are all above 0.6. */
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                int v = i + N * (j + N * k);
                double u = (double)i / (N - 1), w = (double)j / (N - 1), t = (double)k / (N - 1);
                x[v] = (float)(u + 0.1 * sin(3 * w));
                y[v] = (float)w;
                z[v] = (float)(t + 0.1 * u * w);
                s[v] = (float)(u + 0.5 * w * t);
                if (u > 0.6 && w > 0.6 && t > 0.6) s[v] += (float)(0.3 * sin(40 * u) * sin(40 * w));
            }
    dvr_grid grid = { .kind = DVR_GRID_CURVILINEAR, .type = DVR_TYPE_FLOAT32,
                      .ni = N, .nj = N, .nk = N, .x = x, .y = y, .z = z, .scalar = s };

    /* 2. The scene builds the tree and its nodal models once. */
    if (dvr_scene_create(&(dvr_scene_desc){ .grids = &grid, .grid_count = 1 }, &scene, &err) != DVR_OK) {
        fprintf(stderr, "05_preview: %s\n", err.message);
        return 1;
    }
    if (dvr_scene_build_hierarchy(scene, &err) != DVR_OK) {    /* else the first preview builds them */
        fprintf(stderr, "05_preview: %s\n", err.message);
        return 1;
    }
    dvr_scene_info info;
    dvr_scene_get_info(scene, &info);
    printf("%llu tree nodes; models built in %.3f s\n", (unsigned long long)info.kdtree_nodes,
           info.seconds_models);

    dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
    dvr_tf_default(scene, tf);
    float *full = malloc(W * W * 4 * sizeof(float)), *preview = malloc(W * W * 4 * sizeof(float));
    unsigned char *rgba8 = malloc(W * W * 4);
    if (!full || !preview || !rgba8) {
        fprintf(stderr, "05_preview: out of memory\n");
        goto done;
    }

    /* 3. The full render, for comparison. */
    dvr_render_desc rd = { .view = { .rotate = { 30, -35, 0 } }, .tf = { tf, DVR_TF_DEFAULT_POINT_COUNT } };
    dvr_image full_image = { W, W, full }, preview_image = { W, W, preview };
    dvr_render_stats st;
    if (dvr_render(scene, &rd, &full_image, &st, &err) != DVR_OK) {
        fprintf(stderr, "05_preview: %s\n", err.message);
        goto done;
    }
    printf("full render:            %.4f s, %llu polygons considered\n", st.seconds_total,
           (unsigned long long)st.polygons_total);

    /* 4. Mixed previews: at acceptable error 0 this would be the full render;
          the larger the error, the more of the scene is drawn by models. */
    for (size_t e = 0; e < sizeof errors / sizeof errors[0]; e++) {
        rd.preview = DVR_PREVIEW_MIXED;
        rd.preview_error = errors[e];
        if (dvr_render(scene, &rd, &preview_image, &st, &err) != DVR_OK) {
            fprintf(stderr, "05_preview: %s\n", err.message);
            goto done;
        }
        double se = 0;
        for (size_t i = 0; i < (size_t)W * W * 4; i++) se += (preview[i] - full[i]) * (preview[i] - full[i]);
        printf("preview at error %-5g: %.4f s, %llu polygons, %llu nodes by their model, RMSE %.2e\n",
               errors[e], st.seconds_total, (unsigned long long)st.polygons_total,
               (unsigned long long)st.nodes_modelled, sqrt(se / (W * W * 4.0)));
    }

    /* 5. The preview at 0.05 (the ripple in detail, the rest by models) and
          the full image, as PNG. */
    rd.preview_error = errors[1];
    if (dvr_render(scene, &rd, &preview_image, NULL, &err) != DVR_OK) {
        fprintf(stderr, "05_preview: %s\n", err.message);
        goto done;
    }
    {
        const char *dot = strrchr(out_path, '.');
        int stem = dot ? (int)(dot - out_path) : (int)strlen(out_path);
        snprintf(preview_path, sizeof preview_path, "%.*s-preview%s", stem, out_path, dot ? dot : "");
    }
    if (write_png(preview_path, &preview_image, rgba8) && write_png(out_path, &full_image, rgba8)) status = 0;
done:
    free(full);
    free(preview);
    free(rgba8);
    dvr_scene_destroy(scene);
    return status;
}
