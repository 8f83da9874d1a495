/* 06_insitu: a simulation that renders itself every few steps.

       build/06_insitu [--move] [--steps N] [--every K] [--frames PREFIX] [--size N]

   A small explicit solver (examples/insitu_flow.h) on an overset pair: a Cartesian background
   grid with an IBLANK hole and a curvilinear O-grid around a cylinder. Dye is carried by the
   potential flow past the cylinder, by semi-Lagrangian steps (each point takes the value at its
   departure point, from the O-grid near the body and from the background elsewhere). Every K steps the scene takes the new
   values through dvr_scene_update_scalars and renders a frame, PREFIX0000.png and on; the colours
   come from one fixed colour map, so every frame shares them. The cylinder's wall is an opaque
   surface made of the O-grid's innermost points. With --move the cylinder heaves up and down, and
   the O-grid and the wall follow it through dvr_scene_update_points. Prints per frame the solver's
   time per step and the update and render times. */
#define DVR_IMPLEMENTATION
#define DVR_PNG
#include "dvr.h"
#include "insitu_flow.h"
#include <string.h>

int main(int argc, char **argv)
{
    int move = 0, steps = 240, every = 20, size = 400;
    const char *prefix = "insitu";
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--move")) move = 1;
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc) steps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--every") && a + 1 < argc) every = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--frames") && a + 1 < argc) prefix = argv[++a];
        else if (!strcmp(argv[a], "--size") && a + 1 < argc) size = atoi(argv[++a]);
        else { fprintf(stderr, "usage: %s [--move] [--steps N] [--every K] [--frames PREFIX] "
                               "[--size N]\n", argv[0]); return 2; }
    }
    if (steps < 1 || every < 1 || size < 16 || size > 4096) { fprintf(stderr, "bad option\n"); return 2; }
    ogrid o[2];
    if (!flow_setup(move, o)) { fprintf(stderr, "out of memory\n"); return 1; }
    dvr_grid g[3];
    flow_grids(&o[0], g);
    dvr_scene *scene;
    dvr_error err;
    dvr_tf_point tf[DVR_TF_COLORMAP_MAX_POINTS];   /* one colour map over a fixed range */
    size_t tf_count;
    if (dvr_scene_create(&(dvr_scene_desc){ .grids = g, .grid_count = 3 }, &scene, &err)
        || dvr_tf_colormap("viridis", 0.02, 0.45, 0.0, 8.0, tf, &tf_count, &err)) {
        fprintf(stderr, "%s\n", err.message); return 1;
    }
    dvr_image image = { size, size, malloc((size_t)size * size * 4 * sizeof(float)) };
    if (!image.rgba) { fprintf(stderr, "out of memory\n"); return 1; }
    dvr_render_desc rd = { .view = { .rotate = { -35, 0, 0 }, .scale = 1.3 },
                           .tf = { tf, tf_count }, .thread_count = 2 };
    double dt = 0.02, t_step = 0;
    int cur = 0;
    for (int s = 1; s <= steps; s++) {
        double t0 = now(), cy0 = o[cur].cy;
        if (move) {
            cur = !cur;
            o_place(&o[cur], AMPLITUDE * sin(2 * PI * s * dt / 2.0));
        }
        step(dt, cy0, &o[cur]);
        t_step += now() - t0;
        if (s % every) continue;
        double t1 = now();
        int rc = dvr_scene_update_scalars(scene, 0, bs[0], &err) || dvr_scene_update_scalars(scene, 1, os[0], &err);
        for (size_t m = 1; move && !rc && m < 3; m++)
            rc = dvr_scene_update_points(scene, m, o[cur].x, o[cur].y, o[cur].z, &err);
        double t2 = now();
        if (!rc) rc = dvr_render(scene, &rd, &image, NULL, &err);
        double t3 = now();
        char path[4096];
        snprintf(path, sizeof path, "%s%04d.png", prefix, s / every - 1);
        if (!rc) rc = dvr_image_write_png(&image, (const float[3]){ 1, 1, 1 }, path, &err);
        if (rc) { fprintf(stderr, "%s\n", err.message); return 1; }
        printf("frame %d (step %d): solver %.4f s per step, update %.4f s, render %.4f s -> %s\n",
               s / every - 1, s, t_step / every, t2 - t1, t3 - t2, path);
        t_step = 0;
    }
    dvr_scene_destroy(scene);
    flow_free(o);
    free(image.rgba);
    return 0;
}
