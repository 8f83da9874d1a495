/* 09_mpi_insitu: the time loop of 06_insitu with its grids spread over MPI ranks.

       mpirun -n N build/09_mpi_insitu [--steps S] [--every K] [--frames PREFIX]

   Every rank runs the small solver of examples/insitu_flow.h (it is global, as the toy it is),
   but holds only its share of the overset pair: the background grid on even ranks' turns, the
   O-grid on odd ones (grid g on rank g % N), so the two overlapping grids live on different
   ranks. tools/dvr_mpi.h decomposes space, migrates the blocks once, and every K steps takes the
   new values through dvr_mpi_update_scalars (only the scalars travel) and renders; rank 0 writes
   PREFIX0000.png and on, and prints per frame the solver's step, the update (with its bytes) and
   the distributed render. The cylinder's wall is not drawn: dvr_mpi.h distributes structured grids. */
#define DVR_IMPLEMENTATION
#define DVR_PNG
#include "dvr.h"
#include "tools/dvr_mpi.h"
#include "insitu_flow.h"
#include <string.h>

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    int rank, size, steps = 120, every = 20, rc = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    const char *prefix = "insitu_mpi";
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--steps") && a + 1 < argc) steps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--every") && a + 1 < argc) every = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--frames") && a + 1 < argc) prefix = argv[++a];
        else steps = 0;
    }
    ogrid o[2];
    if (steps < 1 || every < 1 || !flow_setup(0, o)) {
        if (rank == 0) fprintf(stderr, "usage: 09_mpi_insitu [--steps S] [--every K] [--frames PREFIX]\n");
        MPI_Finalize();
        return 2;
    }
    dvr_grid g[3], mine[2];
    flow_grids(&o[0], g);
    size_t n = 0;
    for (size_t k = 0; k < 2; k++)
        if ((int)(k % (size_t)size) == rank) mine[n++] = g[k];
    dvr_mpi_scene *ms = NULL;
    dvr_error err;
    dvr_tf_point tf[DVR_TF_COLORMAP_MAX_POINTS];
    size_t tf_count = 0;
    dvr_image image = { 400, 400, rank == 0 ? malloc(400 * 400 * 4 * sizeof(float)) : NULL };
    if (dvr_mpi_scene_create(MPI_COMM_WORLD, mine, n, NULL, &ms, &err)
        || dvr_tf_colormap("viridis", 0.02, 0.45, 0.0, 8.0, tf, &tf_count, &err)
        || (rank == 0 && !image.rgba)) {
        if (rank == 0) fprintf(stderr, "09_mpi_insitu: %s\n", image.rgba ? err.message : "out of memory");
        rc = 1;
    }
    dvr_render_desc rd = { .view = { .rotate = { -35, 0, 0 }, .scale = 1.3 }, .tf = { tf, tf_count } };
    double dt = 0.02, t_step = 0;
    for (int s = 1; !rc && s <= steps; s++) {
        double t0 = now();
        step(dt, 0.0, &o[0]);
        t_step += now() - t0;
        if (s % every) continue;
        const void *scalars[2];                  /* this rank's grids, in the order it passed them */
        for (size_t k = 0, m = 0; k < 2; k++)
            if ((int)(k % (size_t)size) == rank) scalars[m++] = k ? (const void *)os[0] : (const void *)bs[0];
        dvr_mpi_stats st;
        double t1 = now();
        rc = dvr_mpi_update_scalars(ms, scalars, &st, &err) != DVR_OK;
        double t2 = now();
        rc = rc || dvr_mpi_render(ms, &rd, rank == 0 ? &image : NULL, 0, &st, &err) != DVR_OK;
        double t3 = now();
        char path[4096];
        snprintf(path, sizeof path, "%s%04d.png", prefix, s / every - 1);
        if (!rc && rank == 0) rc = dvr_image_write_png(&image, (const float[3]){ 1, 1, 1 }, path, &err) != DVR_OK;
        if (rc && rank == 0) fprintf(stderr, "09_mpi_insitu: %s\n", err.message);
        if (!rc && rank == 0)
            printf("frame %d (step %d, %d ranks): solver %.4f s per step, update %.4f s (%zu bytes sent by rank 0), "
                   "render %.4f s -> %s\n", s / every - 1, s, size, t_step / every, t2 - t1, st.bytes_sent, t3 - t2, path);
        t_step = 0;
        MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
    }
    dvr_mpi_scene_destroy(ms);
    flow_free(o);
    free(image.rgba);
    MPI_Finalize();
    return rc;
}
