/* make_overset.c - writes a synthetic overset CFD data set (a fuselage with
   wing and fin, nine overlapping grids with IBLANK holes, an analytic
   Mach 0.8 flow) as multi-grid Plot3D XYZ + Q files. The generator itself
   is tools/make_overset.h.

   cc -std=c99 -O2 -Wall -Wextra -Wpedantic -D_POSIX_C_SOURCE=200809L -I. \
      tools/make_overset.c -o build/make_overset -lm

   make_overset [--points N | --preset shuttle] [--out PREFIX] [--fringe] [--info]
   Writes PREFIX.xyz and PREFIX.q (default PREFIX: overset). */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "tools/make_overset.h"

#include <errno.h>
#include <time.h>

static void usage(FILE *fp)
{
    fputs("usage: make_overset [--points N | --preset shuttle] [--out PREFIX] [--fringe] [--info]\n"
          "  --points N        about N points in all (default 100000); every grid\n"
          "                    dimension scales with the cube root\n"
          "  --preset shuttle  the 9-grid space-shuttle-like layout, 941,621 points\n"
          "  --out PREFIX      writes PREFIX.xyz and PREFIX.q (default: overset)\n"
          "  --fringe          IBLANK -1 at the points next to holes (default: 0/1 only)\n"
          "  --info            per grid: name, dims, points, holes, min/max cell edge\n"
          "Files: Fortran unformatted, 4-byte markers, little-endian, float, multi-grid,\n"
          "3D, XYZ with IBLANK; Q with fsmach 0.8, alpha 4, re 1e7, time 0.\n", fp);
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    mo_config cfg;
    mo_stats stats[MO_GRID_COUNT];
    const char *prefix = "overset";
    double points = 100000, t0;
    int a, info = 0, fringe = 0, shuttle = 0;
    char *xyz, *q, err[512];
    size_t len;

    for (a = 1; a < argc; a++) {
        const char *s = argv[a];
        if (!strcmp(s, "--help") || !strcmp(s, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(s, "--info")) {
            info = 1;
        } else if (!strcmp(s, "--fringe")) {
            fringe = 1;
        } else if (!strcmp(s, "--points") || !strcmp(s, "--out") || !strcmp(s, "--preset")) {
            const char *v;
            if (a + 1 >= argc) {
                fprintf(stderr, "make_overset: %s needs a value\n", s);
                return 2;
            }
            v = argv[++a];
            if (!strcmp(s, "--out")) {
                if (!*v) {
                    fprintf(stderr, "make_overset: --out needs a prefix\n");
                    return 2;
                }
                prefix = v;
            } else if (!strcmp(s, "--preset")) {
                if (strcmp(v, "shuttle")) {
                    fprintf(stderr, "make_overset: unknown preset '%s' (there is: shuttle)\n", v);
                    return 2;
                }
                shuttle = 1;
            } else {
                char *end;
                errno = 0;
                points = strtod(v, &end);
                if (end == v || *end || errno || !(points >= 1000) || !(points <= 2e9)) {
                    fprintf(stderr, "make_overset: --points: expected a count from 1000 to 2e9, got '%s'\n", v);
                    return 2;
                }
            }
        } else {
            fprintf(stderr, "make_overset: unknown argument '%s'\n", s);
            usage(stderr);
            return 2;
        }
    }

    if (shuttle) mo_config_shuttle(&cfg);
    else mo_config_scaled(&cfg, points);
    cfg.fringe = fringe;

    len = strlen(prefix) + 5;
    xyz = (char *)malloc(len);
    q = (char *)malloc(len);
    if (!xyz || !q) {
        fprintf(stderr, "make_overset: out of memory\n");
        return 1;
    }
    snprintf(xyz, len, "%s.xyz", prefix);
    snprintf(q, len, "%s.q", prefix);

    t0 = now();
    if (!mo_write(&cfg, xyz, q, stats, err, sizeof err)) {
        fprintf(stderr, "make_overset: %s\n", err);
        free(xyz);
        free(q);
        return 1;
    }
    if (info) mo_print_info(stdout, &cfg, stats);
    {
        size_t n = mo_config_points(&cfg), holes = 0;
        double lo = HUGE_VAL, hi = 0;
        int g;
        for (g = 0; g < MO_GRID_COUNT; g++) {
            holes += stats[g].holes;
            if (stats[g].min_edge < lo) lo = stats[g].min_edge;
            if (stats[g].max_edge > hi) hi = stats[g].max_edge;
        }
        printf("wrote %s and %s: %d grids, %lu points (%lu holes), cell edges %.3g..%.3g "
               "(ratio %.3g), %.2f s\n", xyz, q, MO_GRID_COUNT, (unsigned long)n,
               (unsigned long)holes, lo, hi, hi / lo, now() - t0);
    }
    free(xyz);
    free(q);
    return 0;
}
