/* demo_scene.h - the built-in demo scene of the dvr tools: no data file needed.

   A curvilinear grid shaped as a twisted duct: a slightly barrel-shaped
   rectangular cross-section swept along three quarters of a helix, turning
   half a revolution about the centre line on the way, seen obliquely. The
   scalar is analytic: two Gaussian blobs that sit in the duct, one on its
   axis and one against a wall, plus a gentle wave running along the duct.

       demo_scene d;
       if (!demo_scene_build(&d)) ... out of memory ...
       dvr_grid g = demo_scene_grid(&d);     // points into d's arrays
       dvr_tf_point tf[DEMO_SCENE_TF_POINT_COUNT];
       demo_scene_tf(tf);                    // a transfer function made for it
       ... create a scene from g, render, destroy the scene ...
       demo_scene_free(&d);

   Everything here is static: include it in the one file that uses it.
   Needs dvr.h (the declarations only) and libm. */
#ifndef DVR_DEMO_SCENE_H
#define DVR_DEMO_SCENE_H

#include <math.h>
#include <stdlib.h>

#include "dvr.h"

#define DEMO_SCENE_NI 20    /* across the duct, the wide way */
#define DEMO_SCENE_NJ 12    /* across the duct, the narrow way */
#define DEMO_SCENE_NK 160   /* along the duct */

typedef struct demo_scene {
    int ni, nj, nk;
    float *x, *y, *z;       /* ni*nj*nk each, i fastest (Plot3D order) */
    float *scalar;          /* ni*nj*nk, in about [0, 1] */
} demo_scene;

/* The field at duct coordinates s (0..1 along), u, v (-1..1 across). */
static double demo_scene_field(double s, double u, double v)
{
    const double pi = 3.14159265358979323846;
    double axis_blob = exp(-((s - 0.22) * (s - 0.22) / 0.0035 + (u * u + v * v) / 0.18));
    double wall_blob = exp(-((s - 0.68) * (s - 0.68) / 0.0025
                             + ((u - 0.55) * (u - 0.55) + (v + 0.35) * (v + 0.35)) / 0.08));
    double wave = 0.5 + 0.5 * sin(2.0 * pi * 4.0 * s + 2.5 * u);
    return 0.9 * axis_blob + 0.75 * wall_blob + 0.22 * (0.25 + 0.75 * wave) * (1.0 - 0.35 * u * u);
}

/* Allocates and fills the grid. Returns 1, or 0 (and a zeroed d) when out
   of memory. */
static int demo_scene_build(demo_scene *d)
{
    const double pi = 3.14159265358979323846;
    const double radius = 3.0;          /* of the helix */
    const double rise = 2.2;            /* of the helix over the whole sweep */
    const double half_width = 0.95, half_height = 0.42;   /* cross-section */
    const double tilt = -15.0 * pi / 180.0;  /* about x: the helix axis leans to the eye */
    const double turn = 20.0 * pi / 180.0;   /* then about z */
    size_t n = (size_t)DEMO_SCENE_NI * DEMO_SCENE_NJ * DEMO_SCENE_NK;

    d->ni = DEMO_SCENE_NI;
    d->nj = DEMO_SCENE_NJ;
    d->nk = DEMO_SCENE_NK;
    d->x = (float *)malloc(n * sizeof(float));
    d->y = (float *)malloc(n * sizeof(float));
    d->z = (float *)malloc(n * sizeof(float));
    d->scalar = (float *)malloc(n * sizeof(float));
    if (!d->x || !d->y || !d->z || !d->scalar) {
        free(d->x); free(d->y); free(d->z); free(d->scalar);
        d->x = d->y = d->z = d->scalar = NULL;
        d->ni = d->nj = d->nk = 0;
        return 0;
    }

    for (int k = 0; k < d->nk; k++) {
        /* the centre line: a helix about z, from -135 to +135 degrees */
        double s = (double)k / (d->nk - 1);
        double phi = (-0.75 + 1.5 * s) * pi;
        double c[3] = { radius * cos(phi), radius * sin(phi), rise * (s - 0.5) };
        /* the frame: tangent t, n pointing to the helix axis, b = t x n */
        double t[3] = { -radius * sin(phi) * 1.5 * pi, radius * cos(phi) * 1.5 * pi, rise };
        double tl = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        double nrm[3] = { -cos(phi), -sin(phi), 0.0 };   /* already normal to t */
        double b[3];
        for (int a = 0; a < 3; a++) t[a] /= tl;
        b[0] = t[1] * nrm[2] - t[2] * nrm[1];
        b[1] = t[2] * nrm[0] - t[0] * nrm[2];
        b[2] = t[0] * nrm[1] - t[1] * nrm[0];
        /* the twist: half a turn of the cross-section along the sweep */
        double psi = pi * s;
        double cp = cos(psi), sp = sin(psi);
        for (int j = 0; j < d->nj; j++) {
            double v = -1.0 + 2.0 * j / (d->nj - 1);
            for (int i = 0; i < d->ni; i++) {
                double u = -1.0 + 2.0 * i / (d->ni - 1);
                /* a rectangle with slightly bulging walls */
                double cu = half_width * u * (1.0 + 0.12 * (1.0 - v * v));
                double cv = half_height * v * (1.0 + 0.20 * (1.0 - u * u));
                double p = cu * cp - cv * sp, q = cu * sp + cv * cp;
                double w[3];
                for (int a = 0; a < 3; a++) w[a] = c[a] + p * nrm[a] + q * b[a];
                /* lean the whole duct so the default view sees the helix obliquely */
                size_t at = (size_t)i + (size_t)d->ni * ((size_t)j + (size_t)d->nj * (size_t)k);
                double ty = w[1] * cos(tilt) - w[2] * sin(tilt);
                double tz = w[1] * sin(tilt) + w[2] * cos(tilt);
                d->x[at] = (float)(w[0] * cos(turn) - ty * sin(turn));
                d->y[at] = (float)(w[0] * sin(turn) + ty * cos(turn));
                d->z[at] = (float)tz;
                d->scalar[at] = (float)demo_scene_field(s, u, v);
            }
        }
    }
    return 1;
}

#define DEMO_SCENE_TF_POINT_COUNT 6

/* A transfer function made for this field and this duct (about one world
   unit across): the wave as a translucent blue-cyan, the blobs opaque
   yellow to red. dvr_tf_default, made for any scene, scales its
   extinction to the bounds' diagonal, which leaves a thin duct faint. */
static void demo_scene_tf(dvr_tf_point out[DEMO_SCENE_TF_POINT_COUNT])
{
    static const dvr_tf_point points[DEMO_SCENE_TF_POINT_COUNT] = {
        /* value  r     g     b     tau (per world unit) */
        { 0.00, 0.05, 0.10, 0.40, 0.0 },
        { 0.05, 0.10, 0.30, 0.90, 0.5 },
        { 0.22, 0.20, 0.70, 1.00, 1.0 },
        { 0.35, 0.30, 0.95, 0.40, 2.0 },
        { 0.55, 1.00, 0.85, 0.10, 4.0 },
        { 0.90, 1.00, 0.20, 0.05, 8.0 }
    };
    for (int i = 0; i < DEMO_SCENE_TF_POINT_COUNT; i++) out[i] = points[i];
}

/* The grid over d's arrays (valid until demo_scene_free). */
static dvr_grid demo_scene_grid(const demo_scene *d)
{
    dvr_grid g;
    g.kind = DVR_GRID_CURVILINEAR;
    g.type = DVR_TYPE_FLOAT32;
    g.ni = d->ni;
    g.nj = d->nj;
    g.nk = d->nk;
    g.x = d->x;
    g.y = d->y;
    g.z = d->z;
    g.scalar = d->scalar;
    g.iblank = NULL;
    return g;
}

static void demo_scene_free(demo_scene *d)
{
    free(d->scalar);
    free(d->z);
    free(d->y);
    free(d->x);
    d->x = d->y = d->z = d->scalar = NULL;
}

#endif /* DVR_DEMO_SCENE_H */
