/* dvr.h - v0.1.0 - direct volume rendering of irregular grids, in software.
   MIT or public domain, your choice (see the end of this file).

   QUICK START
       #define DVR_IMPLEMENTATION     // in exactly one .c file
       #include "dvr.h"

       dvr_grid g = { .kind = DVR_GRID_CURVILINEAR, .type = DVR_TYPE_FLOAT32,
                      .ni = ni, .nj = nj, .nk = nk, .x = x, .y = y, .z = z,
                      .scalar = density };
       dvr_scene *scene; dvr_error err;
       if (dvr_scene_create(&(dvr_scene_desc){ .grids = &g, .grid_count = 1 },
                            &scene, &err) != DVR_OK) { puts(err.message); return 1; }
       dvr_tf_point tf[DVR_TF_DEFAULT_POINT_COUNT];
       dvr_tf_default(scene, tf);
       float *rgba = malloc(500 * 500 * 4 * sizeof(float));
       dvr_image image = { 500, 500, rgba };
       dvr_render_desc rd = { .view = { .rotate = { -90, -10, 0 } },
                              .tf = { tf, DVR_TF_DEFAULT_POINT_COUNT } };
       dvr_render(scene, &rd, &image, NULL, &err);
       dvr_scene_destroy(scene);

       cc -std=c99 -O2 app.c -lm -lpthread

   CONTENTS   (search for the marker)
       >>doc-concepts  >>doc-algorithm  >>doc-errors
       >>api-errors >>api-memory >>api-grids >>api-scene >>api-view >>api-tf
       >>api-image >>api-render >>api-plot3d
       >>impl-config >>impl-util >>impl-scene >>impl-scan >>impl-polygons
       >>impl-view >>impl-ybuckets >>impl-yactives >>impl-xactives >>impl-pixel
       >>impl-tf >>impl-plot3d >>impl-api >>license

   DVR DOES NOT
       open windows, use a GPU, keep global state, print, exit or abort, copy
       your arrays, or create threads.

   BUILD SWITCHES   (#define before including; "impl" = in the DVR_IMPLEMENTATION file)
       DVR_STATIC        impl: all functions static (a private copy per file)
       DVR_NO_STDIO      impl: no file functions (the memory parsers remain)
       DVR_MALLOC(n), DVR_FREE(p)
                         impl: what a zero dvr_allocator uses; both or neither

   CONCEPTS   >>doc-concepts   (in the order the algorithm meets them)
       grid         cells with a scalar at every vertex. Curvilinear: an
                    ni x nj x nk lattice of points, i fastest (Plot3D's
                    order); rectilinear: the same lattice from three axis
                    arrays. Optional IBLANK: a cell with any vertex 0 is a
                    hole. A cell with a non-finite coordinate or scalar is a
                    hole too (counted in the statistics).
       scene        the grids, checked, with their bounds and scalar range.
                    Immutable once built.
       polygon      a triangle: half of a cell face. Each quadrilateral face
                    is split along the diagonal from its (0,0) to its (1,1)
                    corner in the face's own index directions, so the two
                    cells that share a face share its triangles, and a
                    shared face is one polygon.
       polygon ID   a 64-bit integer: the grid index in the top 16 bits,
                    then, for structured grids, (vertex*3 + direction)*2 +
                    half, where vertex = i + ni*(j + nj*k) is the face's
                    lowest corner and direction 0, 1, 2 is the axis the face
                    is perpendicular to. Nothing per polygon is stored.
       boundary     a face with a cell on one side only (the grid's surface,
                    or a hole's). When a sight line crosses it, it enters or
                    leaves the grid; which one is decided from the geometry
                    of the cell behind the face, in screen space, so
                    left-handed grids need no flag.
       view         rotation, scale, translation, eye distance, projection,
                    restrict box: everything that maps world to screen.
       restrict box an axis-aligned box in world coordinates; only the part
                    of the volume inside it is drawn. Its 6 faces (12
                    triangles) are polygons too: on a sight line, the first
                    starts the accumulation and the second stops it.
       Vbb          the visibility bounding box: the scene's bounds clipped
                    to the restrict box. Its centre goes to screen-z 0.
       transfer function   control points (value, r, g, b, tau): colour and
                    extinction per world unit, linear between points,
                    constant beyond the end points.
       y-bucket     per scanline, the polygons whose lowest covered pixel
                    centre lies on it.
       y-actives    the polygons that cover a pixel centre on the current
                    scanline.
       x-bucket     per pixel of the scanline, the y-actives whose span on
                    this scanline starts there.
       x-actives    the polygons covering the current pixel, in screen-z
                    order, front first.
       segment      the stretch of a sight line between two adjacent
                    x-actives; its colour and opacity come from the transfer
                    function and its world length.
       image        float RGBA, premultiplied, rows bottom to top.

   ALGORITHM   >>doc-algorithm   (paper Figure 1; each step names its marker)
       1. world -> screen for every vertex, eqs. (1)-(2)      >>impl-view
       2. y-buckets by a two-pass counting sort              >>impl-ybuckets
       3. for each scanline, bottom to top:
          a. y-actives: drop the finished, set up the new    >>impl-yactives
          b. x-buckets from the spans of the y-actives       >>impl-xactives
          c. for each pixel, left to right: x-actives updated and kept in
             screen-z order; segments composited front to back, lengths
             from eqs. (3)-(4)                               >>impl-pixel

   PIXELS AND THE FILL RULE
       Pixel (x, y) has its centre at (x + 0.5, y + 0.5) in screen pixels,
       y up. A triangle covers a centre when the centre lies in its closed
       interior, except that a centre on an edge or vertex belongs only to
       the triangle that contains the points just to its right (and, on a
       horizontal edge, just above). So a centre on an edge shared by two
       triangles is counted once.

   ERRORS   >>doc-errors
       Every function that can fail returns a dvr_result and fills the
       caller's dvr_error (which may be NULL) with the code and a message
       that names what was expected and what was found.

   REFERENCES
       J. Wilhelms, A. Van Gelder, P. Tarantino, J. Gibbs: Hierarchical and
       Parallelizable Direct Volume Rendering for Irregular and Multiple
       Grids. IEEE Visualization 1996. (Cited below as "paper".)
       N. Max: Optical models for direct volume rendering. IEEE TVCG 1995.
*/
#ifndef DVR_H
#define DVR_H

#define DVR_VERSION_MAJOR 0
#define DVR_VERSION_MINOR 1
#define DVR_VERSION_PATCH 0

#include <stddef.h>
#include <stdint.h>

#ifdef DVR_STATIC
#define DVR_API static
#else
#define DVR_API extern
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- >>api-errors ------------------------------------------------------ */
typedef enum dvr_result {
    DVR_OK = 0,
    DVR_ERROR_INVALID_ARGUMENT,  /* a NULL, a size or a value out of range */
    DVR_ERROR_OUT_OF_MEMORY,     /* the allocator returned NULL */
    DVR_ERROR_IO,                /* a file could not be opened or read */
    DVR_ERROR_FORMAT,            /* a file's contents are not what they must be */
    DVR_ERROR_UNSUPPORTED,       /* valid input this version does not handle */
    DVR_ERROR_LIMIT,             /* a size beyond what the library can address */
    DVR_ERROR_CANCELLED          /* a progress callback asked to stop */
} dvr_result;

typedef struct dvr_error {
    dvr_result code;
    char message[512];
} dvr_error;

DVR_API const char *dvr_result_string(dvr_result r);

/* ---- >>api-memory ------------------------------------------------------ */
/* Zero: DVR_MALLOC / DVR_FREE (malloc, free). Set both or neither. The
   scene keeps a copy, so dvr_scene_destroy needs no allocator. */
typedef struct dvr_allocator {
    void *(*alloc)(size_t size, void *user);
    void (*free)(void *ptr, void *user);
    void *user;
} dvr_allocator;

/* ---- >>api-grids ------------------------------------------------------- */
typedef enum dvr_type {
    DVR_TYPE_FLOAT32 = 0,
    DVR_TYPE_FLOAT64
} dvr_type;

typedef enum dvr_grid_kind {
    DVR_GRID_CURVILINEAR = 1,  /* x, y, z, scalar: ni*nj*nk values each, i fastest */
    DVR_GRID_RECTILINEAR       /* x: ni, y: nj, z: nk axis values (increasing);
                                  scalar: ni*nj*nk, i fastest */
} dvr_grid_kind;

/* A grid points at the caller's arrays; nothing is copied, so the arrays
   must outlive every scene made from them. */
typedef struct dvr_grid {
    dvr_grid_kind kind;
    dvr_type type;               /* of x, y, z and scalar */
    int ni, nj, nk;              /* vertices per direction, each >= 2 */
    const void *x, *y, *z;
    const void *scalar;          /* one value per vertex */
    const int *iblank;           /* optional, ni*nj*nk; NULL: no holes. A cell
                                    with any vertex 0 is a hole. */
} dvr_grid;

/* ---- >>api-scene ------------------------------------------------------- */
typedef struct dvr_scene_desc {
    const dvr_grid *grids;       /* copied (the structs, not the arrays) */
    size_t grid_count;           /* 1 .. 65535 */
    dvr_allocator allocator;     /* zero: malloc/free */
} dvr_scene_desc;

typedef struct dvr_scene dvr_scene;    /* opaque, immutable once created */

typedef struct dvr_scene_info {
    double bounds[6];            /* xmin, ymin, zmin, xmax, ymax, zmax (finite points) */
    double scalar_range[2];      /* over finite values of cells that are drawn */
    uint64_t vertex_count;
    uint64_t cell_count;
    uint64_t hole_cell_count;    /* IBLANK holes */
    uint64_t invalid_cell_count; /* cells skipped for a NaN or Inf */
    uint64_t polygon_count;      /* triangles the renderer considers */
    size_t bytes;                /* what the scene allocated */
} dvr_scene_info;

DVR_API dvr_result dvr_scene_create(const dvr_scene_desc *desc, dvr_scene **out_scene,
                                    dvr_error *err);
DVR_API void dvr_scene_destroy(dvr_scene *scene);
DVR_API void dvr_scene_get_info(const dvr_scene *scene, dvr_scene_info *out_info);

/* ---- >>api-view -------------------------------------------------------- */
typedef enum dvr_projection {
    DVR_PROJECTION_PERSPECTIVE = 0,   /* paper §6, eqs. (1)-(4) */
    DVR_PROJECTION_ORTHOGRAPHIC
} dvr_projection;

/* World to screen (paper §6). The Vbb's centre is moved to the origin,
   rotated about X, then Y, then Z (degrees, right-handed), the eye placed
   at (0, 0, eye_distance) looking down -z, the translation applied, and
   the result scaled so that at scale 1 the Vbb's diagonal spans the image
   height on the plane through the Vbb's centre. Every field's zero is its
   default. */
typedef struct dvr_view {
    double rotate[3];            /* degrees about X, Y, Z, applied in that order */
    double scale;                /* 0: 1 */
    double translate[3];         /* world units, after rotation; translate[2]
                                    must satisfy translate[2] + d/2 +
                                    0.05*eye_distance <= eye_distance (d: Vbb
                                    diagonal), which keeps the Vbb in front
                                    of the eye */
    double eye_distance;         /* e_o, world units from the eye to the Vbb's
                                    centre; 0: 2*d. Ignored by orthographic. */
    dvr_projection projection;
    int has_restrict_box;
    double restrict_box[6];      /* xmin, ymin, zmin, xmax, ymax, zmax (world) */
} dvr_view;

/* ---- >>api-tf ---------------------------------------------------------- */
/* Transfer function: piecewise linear in the scalar, constant outside the
   first and last control points. r, g, b in [0, 1] are the colour emitted
   per unit of opacity (the particle model: a segment of length L with
   constant tau has alpha = 1 - exp(-tau*L) and premultiplied colour
   rgb*alpha); tau >= 0 is the extinction per world unit. */
typedef struct dvr_tf_point {
    double value, r, g, b, tau;
} dvr_tf_point;

typedef struct dvr_transfer_function {
    const dvr_tf_point *points;  /* values non-decreasing; a repeated value
                                    makes a step */
    size_t point_count;          /* >= 1 */
} dvr_transfer_function;

#define DVR_TF_DEFAULT_POINT_COUNT 6

/* The built-in transfer function over the scene's scalar range: a blue -
   cyan - green - yellow - red ramp whose extinction grows with the value,
   scaled so that a sight line through the middle of the scene has an
   optical depth of about 2 at the top of the range. */
DVR_API void dvr_tf_default(const dvr_scene *scene, dvr_tf_point out[DVR_TF_DEFAULT_POINT_COUNT]);

/* Parses the text format: '#' starts a comment to the end of the line;
   every other non-blank line is one control point "value r g b tau".
   Writes at most `capacity` points and sets *out_count to how many the
   text holds (call with capacity 0 to count). Errors name the line. */
DVR_API dvr_result dvr_tf_parse(const char *text, size_t length, dvr_tf_point *points,
                                size_t capacity, size_t *out_count, dvr_error *err);

/* ---- >>api-image ------------------------------------------------------- */
typedef struct dvr_image {
    int width, height;           /* 1 .. 32768 each */
    float *rgba;                 /* caller's, width*height*4 floats, rows bottom
                                    to top, premultiplied alpha */
} dvr_image;

/* 8-bit RGBA, rows top to bottom (as image files want), the image composited
   over an opaque background colour (0..1 each); alpha 255. */
DVR_API void dvr_image_to_rgba8(const dvr_image *image, const float background[3],
                                unsigned char *out);

/* ---- >>api-render ------------------------------------------------------ */
typedef enum dvr_segment_rule {
    DVR_SEGMENT_RULE_DEFAULT = 0,  /* = DVR_SEGMENT_RULE_AVERAGE for now */
    DVR_SEGMENT_RULE_AVERAGE       /* paper §3.4: the transfer function at the
                                      mean of the two end values */
} dvr_segment_rule;

typedef struct dvr_render_desc {
    dvr_view view;
    dvr_transfer_function tf;
    dvr_segment_rule segment_rule;
    double transparency_epsilon;   /* a pixel stops when its remaining
                                      transparency falls below this; 0:
                                      1/1024 (the error it allows is below
                                      a quarter of an 8-bit step); < 0: never */
    /* Optional: called from the calling thread with the fraction done (0..1)
       every few scanlines and once at the end; a nonzero return stops the
       render with DVR_ERROR_CANCELLED (the image then holds what was done). */
    int (*progress)(double fraction_done, void *user);
    void *progress_user;
} dvr_render_desc;

typedef struct dvr_render_stats {
    int width, height;
    uint64_t polygons_total;       /* triangles considered */
    uint64_t polygons_in_ybuckets; /* of those, covering a pixel centre in view */
    uint64_t polygons_behind_eye;  /* dropped: a vertex at or behind the near plane */
    uint64_t fragments;            /* polygon-pixel pairs entered into x-actives */
    uint64_t segments;             /* segments composited */
    uint64_t pixels_terminated;    /* pixels stopped by transparency_epsilon */
    double seconds_transform, seconds_ybuckets, seconds_scanlines, seconds_total;
    size_t peak_bytes;             /* the most the render had allocated at once */
} dvr_render_stats;

/* Renders the scene into image (overwriting it). stats may be NULL. */
DVR_API dvr_result dvr_render(const dvr_scene *scene, const dvr_render_desc *desc,
                              dvr_image *image, dvr_render_stats *stats, dvr_error *err);

/* ---- >>api-plot3d ------------------------------------------------------ */
#include "tools/wip_plot3d_api.h"

#ifdef __cplusplus
}
#endif
#endif /* DVR_H */

/* ======================================================================== */
/*                              IMPLEMENTATION                              */
/* ======================================================================== */
#if defined(DVR_IMPLEMENTATION) && !defined(DVR__IMPLEMENTED)
#define DVR__IMPLEMENTED

/* ---- >>impl-config ----------------------------------------------------- */
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#if defined(DVR_MALLOC) != defined(DVR_FREE)
#error "dvr.h: define both DVR_MALLOC and DVR_FREE, or neither"
#endif
#ifndef DVR_MALLOC
#define DVR_MALLOC(n) malloc(n)
#define DVR_FREE(p) free(p)
#endif

#ifdef DVR_STATIC
#define DVR_DEF static
#else
#define DVR_DEF
#endif

/* ---- >>impl-util ------------------------------------------------------- */
/* Fills err (if any) and returns code. The message is formatted once, here,
   so every error path is one line. */
static dvr_result dvr__fail(dvr_error *err, dvr_result code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        err->code = code;
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return code;
}

static dvr_result dvr__ok(dvr_error *err)
{
    if (err) {
        err->code = DVR_OK;
        err->message[0] = '\0';
    }
    return DVR_OK;
}

static void *dvr__alloc(const dvr_allocator *a, size_t n)
{
    if (n == 0) n = 1;
    return a && a->alloc ? a->alloc(n, a->user) : DVR_MALLOC(n);
}

static void dvr__free(const dvr_allocator *a, void *p)
{
    if (!p) return;
    if (a && a->free) a->free(p, a->user);
    else DVR_FREE(p);
}

/* a*b without overflow; 0 on overflow. */
static int dvr__mul_size(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a) return 0;
    *out = a * b;
    return 1;
}

/* Allocates count*size bytes, checking the product. */
static void *dvr__alloc_array(const dvr_allocator *a, size_t count, size_t size)
{
    size_t n;
    if (!dvr__mul_size(count, size, &n)) return NULL;
    return dvr__alloc(a, n);
}

static double dvr__read_real(const void *array, dvr_type type, size_t index)
{
    return type == DVR_TYPE_FLOAT64 ? ((const double *)array)[index]
                                    : (double)((const float *)array)[index];
}

static double dvr__seconds(void)
{
#if defined(CLOCK_MONOTONIC) && defined(_POSIX_C_SOURCE) && _POSIX_C_SOURCE >= 199309L
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#else
    return (double)clock() / CLOCKS_PER_SEC;
#endif
}

/* ---- >>impl-plot3d ----------------------------------------------------- */
#include "tools/wip_plot3d.h"

#endif /* DVR_IMPLEMENTATION */
