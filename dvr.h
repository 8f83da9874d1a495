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
#include <errno.h>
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

/* ---- >>impl-scene ------------------------------------------------------ */
/* The internal data model, on one screen.

   A scene is the caller's grid structs plus what is cheap to derive once
   and needed by every render: bounds, scalar range, and, only for grids
   that have holes, one bit per cell saying "do not draw this cell". No
   polygon is stored: a structured grid's polygons are enumerated from the
   lattice, and a polygon ID is decoded back into its vertices.

   A render owns a dvr__frame: the view's constants, the screen position of
   every vertex (3 floats), the y-buckets, and the scanline state. */

#define DVR__GRID_SHIFT 48
#define DVR__LOCAL_MASK ((UINT64_C(1) << DVR__GRID_SHIFT) - 1)

typedef struct dvr__grid {
    dvr_grid g;
    size_t vertex_offset;        /* first vertex in the frame's screen array */
    size_t vertex_count;
    size_t cell_count;
    unsigned char *bad_cell;     /* 1 bit per cell (hole or invalid); NULL: none */
} dvr__grid;

struct dvr_scene {
    dvr_allocator allocator;
    size_t grid_count;
    dvr__grid *grids;
    size_t vertex_count;         /* all grids */
    dvr_scene_info info;
};

/* Vertex (i,j,k) of a structured grid: world position and scalar. */
static void dvr__grid_point(const dvr_grid *g, size_t v, double p[3])
{
    if (g->kind == DVR_GRID_RECTILINEAR) {
        size_t ni = (size_t)g->ni, nj = (size_t)g->nj;
        p[0] = dvr__read_real(g->x, g->type, v % ni);
        p[1] = dvr__read_real(g->y, g->type, (v / ni) % nj);
        p[2] = dvr__read_real(g->z, g->type, v / (ni * nj));
    } else {
        p[0] = dvr__read_real(g->x, g->type, v);
        p[1] = dvr__read_real(g->y, g->type, v);
        p[2] = dvr__read_real(g->z, g->type, v);
    }
}

static double dvr__grid_scalar(const dvr_grid *g, size_t v)
{
    return dvr__read_real(g->scalar, g->type, v);
}

static int dvr__cell_is_bad(const dvr__grid *G, size_t c)
{
    return G->bad_cell && (G->bad_cell[c >> 3] >> (c & 7) & 1);
}

/* ---- >>impl-scan ------------------------------------------------------- */
/* Procedure scan (paper Figure 1). The stages are declared here, in the
   order they run, and defined below in the same order. */

typedef struct dvr__tf dvr__tf;
typedef struct dvr__frame dvr__frame;

static dvr_result dvr__view_setup(dvr__frame *f, dvr_error *err);       /* §6 */
static void dvr__view_transform(dvr__frame *f);                         /* 1 */
static dvr_result dvr__ybuckets_build(dvr__frame *f, dvr_error *err);   /* 2 */
static dvr_result dvr__scanlines(dvr__frame *f, dvr_error *err);        /* 3, 4 */

/* The render's state. Everything a render allocates hangs off this struct
   and is freed by dvr__frame_free; the counters feed dvr_render_stats. */

typedef struct dvr__tfpoint { double value, r, g, b, tau; } dvr__tfpoint;

struct dvr__tf {                 /* the transfer function, ready for lookups */
    const dvr_tf_point *p;
    size_t n;
    double v0, inv_bin;          /* bins over [p[0].value, p[n-1].value] */
    int bins;
    int *bin_first;              /* per bin: the last point at or below its start */
};

/* A y-active polygon: everything the scanlines need, set up once when the
   polygon enters the y-actives (>>impl-yactives). */
typedef struct dvr__active {
    uint64_t id;                 /* polygon ID: ties in screen-z are broken by it */
    double x0, y0;               /* vertex 0, screen pixels */
    double z0, zx, zy;           /* screen-z plane: z0 + zx*(X-x0) + zy*(Y-y0) */
    double q0, qx, qy;           /* the same for q (see >>impl-yactives) */
    double zlo, zhi, slo, shi;   /* ranges of z and of the scalar at the vertices */
    double ex[3], ey[3], es[3];  /* edges: lower end (x, y) and dx/dy; 0 is the
                                    long edge, 1 the lower short one, 2 the upper */
    double ymid;                 /* where edge 1 hands over to edge 2 */
    int ylast;                   /* last scanline it covers */
    int grid;                    /* grid index; grid_count means the restrict box */
    int kind;                    /* DVR__FACE_* */
    int xfirst, xlast;           /* this scanline's pixel span */
    double zrow, qrow;           /* the planes at X = 0 on this scanline */
} dvr__active;

enum { DVR__FACE_INTERIOR = 0, DVR__FACE_ENTER, DVR__FACE_LEAVE };

/* An x-active: one polygon at the current pixel. */
typedef struct dvr__xactive {
    double z;                    /* screen-z at the pixel centre */
    double q;
    uint64_t id;
    int a;                       /* index into the y-actives */
} dvr__xactive;

struct dvr__frame {
    const dvr_scene *scene;
    const dvr_render_desc *desc;
    dvr_image *image;
    int W, H;
    dvr_render_stats stats;
    dvr_allocator alloc;         /* counts bytes for stats.peak_bytes */
    size_t bytes_now;
    const dvr_allocator *user_alloc;

    /* view (>>impl-view) */
    int ortho;
    double R[9];                 /* rotation, row major */
    double c[3];                 /* Vbb centre */
    double vbb[6];               /* Vbb */
    double d;                    /* Vbb diagonal */
    double eo, es;               /* eye to Vbb centre (world), eye to screen (pixels) */
    double t[3];                 /* user translation */
    double A;                    /* eo - zt: eye to the projection plane */
    double K;                    /* es*eo/A: z_s + K is proportional to 1/depth */
    double near_w;               /* vertices nearer than this are dropped */
    double pixels_per_unit;      /* orthographic: s*h_s/d */
    int has_box;
    float box_screen[8][3];      /* the restrict box's corners on screen */
    double box_rect[4];          /* their screen rectangle: xmin, ymin, xmax, ymax */

    float *screen;               /* 3 per vertex: x, y in pixels, z_s */
    int band_count;              /* scanline bands (>>impl-yactives) */
    int boundary_behind_eye;     /* a boundary polygon crossed the near plane */
    dvr__tf tf;
    double eps;                  /* transparency_epsilon */

    /* y-buckets (>>impl-ybuckets) */
    size_t *ybucket_start;       /* H + 1 */
    uint64_t *ybucket_ids;

};

/* The state of one band of scanlines (>>impl-yactives, >>impl-xactives,
   >>impl-pixel). A band reads the frame and writes only itself and its
   rows of the image, so bands can run side by side. */
typedef struct dvr__band {
    dvr__frame *f;
    dvr__active *ya;
    size_t ya_count, ya_cap;
    int *xbucket_start;          /* W + 1 */
    int *xbucket_items;          /* indices into ya, by first pixel */
    size_t xbucket_cap;
    dvr__xactive *xa;
    size_t xa_count, xa_cap;
    int *inside;                 /* per grid: boundary crossings, enter - leave */
    uint64_t fragments, segments, pixels_terminated;
} dvr__band;

static void *dvr__frame_alloc(dvr__frame *f, size_t count, size_t size)
{
    size_t n;
    if (!dvr__mul_size(count, size, &n) || n > SIZE_MAX - 16) return NULL;
    {
        unsigned char *p = (unsigned char *)dvr__alloc(f->user_alloc, n + 16);
        if (!p) return NULL;
        memcpy(p, &n, sizeof n);
        f->bytes_now += n;
        if (f->bytes_now > f->stats.peak_bytes) f->stats.peak_bytes = f->bytes_now;
        return p + 16;
    }
}

static void dvr__frame_release(dvr__frame *f, void *ptr)
{
    if (ptr) {
        unsigned char *p = (unsigned char *)ptr - 16;
        size_t n;
        memcpy(&n, p, sizeof n);
        f->bytes_now -= n;
        dvr__free(f->user_alloc, p);
    }
}

/* Grows an array to hold at least `need` items (doubling). */
static int dvr__frame_grow(dvr__frame *f, void **array, size_t *cap, size_t need, size_t size)
{
    size_t n = *cap ? *cap : 64;
    void *p;
    if (need <= *cap) return 1;
    while (n < need) {
        if (n > SIZE_MAX / 2) return 0;
        n *= 2;
    }
    p = dvr__frame_alloc(f, n, size);
    if (!p) return 0;
    if (*cap) memcpy(p, *array, *cap * size);
    dvr__frame_release(f, *array);
    *array = p;
    *cap = n;
    return 1;
}

static void dvr__frame_free(dvr__frame *f)
{
    dvr__frame_release(f, f->screen);
    dvr__frame_release(f, f->tf.bin_first);
    dvr__frame_release(f, f->ybucket_start);
    dvr__frame_release(f, f->ybucket_ids);
}

static void dvr__band_free(dvr__band *b)
{
    dvr__frame_release(b->f, b->ya);
    dvr__frame_release(b->f, b->xbucket_start);
    dvr__frame_release(b->f, b->xbucket_items);
    dvr__frame_release(b->f, b->xa);
    dvr__frame_release(b->f, b->inside);
}

static dvr_result dvr__tf_prepare(dvr__frame *f, dvr_error *err);

/* The driver: paper Figure 1, one call per step. */
static dvr_result dvr__scan(dvr__frame *f, dvr_error *err)
{
    dvr_result r;
    double t0 = dvr__seconds(), t1, t2, t3;
    if ((r = dvr__view_setup(f, err)) != DVR_OK) return r;
    if ((r = dvr__tf_prepare(f, err)) != DVR_OK) return r;
    dvr__view_transform(f);                                  /* 1: world to screen */
    t1 = dvr__seconds();
    if ((r = dvr__ybuckets_build(f, err)) != DVR_OK) return r; /* 2: y-buckets */
    t2 = dvr__seconds();
    r = dvr__scanlines(f, err);                              /* 3, 4: scanlines */
    t3 = dvr__seconds();
    f->stats.seconds_transform = t1 - t0;
    f->stats.seconds_ybuckets = t2 - t1;
    f->stats.seconds_scanlines = t3 - t2;
    f->stats.seconds_total = t3 - t0;
    return r;
}

/* ---- >>impl-polygons --------------------------------------------------- */
/* Paper §3.1. Structured grids: a face perpendicular to axis a whose lowest
   corner is lattice vertex `base` spans the other two axes u < v. Its
   corners are v00 = base, v10 = base + e_u, v11 = base + e_u + e_v,
   v01 = base + e_v, and its two triangles (half 0 and 1) are
   (v00, v10, v11) and (v00, v11, v01). The face lies between the cell
   below it in a (whose a-index is base_a - 1) and the cell above it (a-index
   base_a); it is drawn if either is a drawable cell, and it is a boundary
   face if exactly one is.

   The restrict box is "grid" number grid_count with local IDs 0..11. */

typedef struct dvr__polygon {
    size_t v[3];                 /* vertex indices within the grid */
    int grid;
    int boundary;                /* 0 interior; else its cell lies on the side of
                                    the opposite face: */
    size_t opposite[4];          /* that face's corners, for the inside test */
} dvr__polygon;

static const int dvr__axis_u[3] = { 1, 0, 0 };
static const int dvr__axis_v[3] = { 2, 2, 1 };

/* Cell index of the cell whose lowest corner is lattice (i[0], i[1], i[2]),
   or (size_t)-1 if there is none or it is not drawable. */
static size_t dvr__cell_at(const dvr__grid *G, const long ijk[3])
{
    const dvr_grid *g = &G->g;
    size_t c;
    if (ijk[0] < 0 || ijk[1] < 0 || ijk[2] < 0 || ijk[0] >= g->ni - 1 || ijk[1] >= g->nj - 1
        || ijk[2] >= g->nk - 1)
        return (size_t)-1;
    c = (size_t)ijk[0] + (size_t)(g->ni - 1) * ((size_t)ijk[1] + (size_t)(g->nj - 1) * (size_t)ijk[2]);
    return dvr__cell_is_bad(G, c) ? (size_t)-1 : c;
}

/* Which sides of face (axis a, lowest corner ijk) have a drawable cell:
   bit 0 the lower side, bit 1 the upper. */
static int dvr__face_sides(const dvr__grid *G, int a, const long ijk[3])
{
    long lo[3];
    int sides = 0;
    lo[0] = ijk[0]; lo[1] = ijk[1]; lo[2] = ijk[2];
    if (dvr__cell_at(G, ijk) != (size_t)-1) sides |= 2;
    lo[a] -= 1;
    if (dvr__cell_at(G, lo) != (size_t)-1) sides |= 1;
    return sides;
}

static uint64_t dvr__polygon_id(int grid, size_t base, int a, int half)
{
    return ((uint64_t)grid << DVR__GRID_SHIFT) | ((((uint64_t)base * 3 + (uint64_t)a) << 1) | (uint64_t)half);
}

/* The three vertices of a triangle of a structured grid's face. */
static void dvr__face_triangle(const dvr_grid *g, size_t base, int a, int half, size_t v[3])
{
    size_t stride[3];
    size_t su, sv;
    stride[0] = 1;
    stride[1] = (size_t)g->ni;
    stride[2] = (size_t)g->ni * (size_t)g->nj;
    su = stride[dvr__axis_u[a]];
    sv = stride[dvr__axis_v[a]];
    v[0] = base;
    v[1] = half ? base + su + sv : base + su;
    v[2] = half ? base + sv : base + su + sv;
}

/* The restrict box: corner c has bit 0 = x max, bit 1 = y max, bit 2 = z max.
   Faces as corner quadruples, each split (q0,q1,q2), (q0,q2,q3). */
static const int dvr__box_quads[6][4] = {
    { 0, 2, 6, 4 }, { 1, 3, 7, 5 },   /* x min, x max */
    { 0, 1, 5, 4 }, { 2, 3, 7, 6 },   /* y min, y max */
    { 0, 1, 3, 2 }, { 4, 5, 7, 6 }    /* z min, z max */
};

/* Decodes a polygon ID (a structured grid's or the restrict box's). */
static void dvr__polygon_decode(const dvr_scene *scene, uint64_t id, dvr__polygon *p)
{
    uint64_t local = id & DVR__LOCAL_MASK;
    p->grid = (int)(id >> DVR__GRID_SHIFT);
    if ((size_t)p->grid == scene->grid_count) {          /* restrict box */
        const int *q = dvr__box_quads[local >> 1];
        int half = (int)(local & 1);
        p->v[0] = (size_t)q[0];
        p->v[1] = (size_t)q[half ? 2 : 1];
        p->v[2] = (size_t)q[half ? 3 : 2];
        p->boundary = 1;
        return;
    } else {
        const dvr__grid *G = &scene->grids[p->grid];
        const dvr_grid *g = &G->g;
        int half = (int)(local & 1);
        int a = (int)((local >> 1) % 3);
        size_t base = (size_t)((local >> 1) / 3);
        long ijk[3];
        int sides;
        ijk[0] = (long)(base % (size_t)g->ni);
        ijk[1] = (long)((base / (size_t)g->ni) % (size_t)g->nj);
        ijk[2] = (long)(base / ((size_t)g->ni * (size_t)g->nj));
        dvr__face_triangle(g, base, a, half, p->v);
        sides = dvr__face_sides(G, a, ijk);
        p->boundary = sides != 3;
        if (p->boundary) {
            size_t stride[3], ob;
            stride[0] = 1;
            stride[1] = (size_t)g->ni;
            stride[2] = (size_t)g->ni * (size_t)g->nj;
            ob = sides == 2 ? base + stride[a] : base - stride[a];
            p->opposite[0] = ob;
            p->opposite[1] = ob + stride[dvr__axis_u[a]];
            p->opposite[2] = ob + stride[dvr__axis_u[a]] + stride[dvr__axis_v[a]];
            p->opposite[3] = ob + stride[dvr__axis_v[a]];
        }
    }
}

/* ---- >>impl-view ------------------------------------------------------- */
/* Paper §6, the numerically stable perspective. With (x_v, y_v, z_v) the
   point after centring the Vbb at the origin and rotating, (x_t, y_t, z_t)
   the user translation, e_o the eye distance, d the Vbb diagonal, h_s the
   image height and s the scale:

       e_s = e_o * s * h_s / d                                       (1)
       x_s = e_s (x_v + x_t) / (e_o - z_t - z_v)                     (2)
       y_s = e_s (y_v + y_t) / (e_o - z_t - z_v)
       z_s = e_s z_v e_o / ((e_o - z_t)(e_o - z_t - z_v))

   so the Vbb's centre has z_s = 0, where floats are densest, and z_s grows
   towards the eye. With A = e_o - z_t and w = A - z_v (the depth of the
   point in front of the eye), z_s = K z_v / w with K = e_s e_o / A, and
   z_s + K = K A / w: z_s + K is proportional to 1/w. That gives the two
   facts the scanlines use:
   - on a planar triangle 1/w, hence z_s, is linear in screen x and y, and
     so is (scalar / w), hence q = scalar * (z_s + K): the scalar at a pixel
     is q / (z_s + K), interpolated perspective-correctly;
   - eq. (3): z_v2 - z_v1 = e_o e_s (z_s2 - z_s1) / ((K + z_s2)(K + z_s1)).
   Eq. (4) divides by cos(theta) of the sight line; for the ray through
   screen point (x_s, y_s) (measured from the image centre) it is
   1/cos(theta) = sqrt(1 + (x_s^2 + y_s^2) / e_s^2), the same value as the
   paper's form in world coordinates, computed once per pixel.
   Orthographic: x_s = m (x_v + x_t), z_s = m z_v, m = s h_s / d, and
   lengths are dz_s / m. */

static dvr_result dvr__view_setup(dvr__frame *f, dvr_error *err)
{
    const dvr_view *v = &f->desc->view;
    const dvr_scene_info *in = &f->scene->info;
    double s = v->scale == 0 ? 1.0 : v->scale;
    double rx, ry, rz, cx, sx, cy, sy, cz, sz;
    int i;
    for (i = 0; i < 3; i++) {
        if (!isfinite(v->rotate[i]) || !isfinite(v->translate[i]))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "view: rotate and translate must be finite numbers");
    }
    if (!isfinite(s) || s <= 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: scale must be a positive number (0 means 1), got %g", v->scale);
    if (!isfinite(v->eye_distance) || v->eye_distance < 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: eye_distance must be >= 0 (0 means twice the Vbb diagonal), got %g",
                         v->eye_distance);
    if (v->projection != DVR_PROJECTION_PERSPECTIVE && v->projection != DVR_PROJECTION_ORTHOGRAPHIC)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: unknown projection %d",
                         (int)v->projection);
    f->ortho = v->projection == DVR_PROJECTION_ORTHOGRAPHIC;

    /* The Vbb: the scene's bounds, clipped to the restrict box. */
    memcpy(f->vbb, in->bounds, sizeof f->vbb);
    f->has_box = v->has_restrict_box != 0;
    if (f->has_box) {
        const double *b = v->restrict_box;
        for (i = 0; i < 3; i++) {
            if (!isfinite(b[i]) || !isfinite(b[i + 3]) || !(b[i] < b[i + 3]))
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                                 "view: restrict box needs finite min < max on every axis; "
                                 "axis %d has [%g, %g]", i, b[i], b[i + 3]);
            if (b[i] > f->vbb[i]) f->vbb[i] = b[i];
            if (b[i + 3] < f->vbb[i + 3]) f->vbb[i + 3] = b[i + 3];
            if (!(f->vbb[i] < f->vbb[i + 3]))
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                                 "view: the restrict box [%g, %g] on axis %d does not meet "
                                 "the scene's bounds [%g, %g]",
                                 b[i], b[i + 3], i, in->bounds[i], in->bounds[i + 3]);
        }
    }
    f->d = 0;
    for (i = 0; i < 3; i++) {
        double e = f->vbb[i + 3] - f->vbb[i];
        f->c[i] = 0.5 * (f->vbb[i] + f->vbb[i + 3]);
        f->d += e * e;
    }
    f->d = sqrt(f->d);
    if (!(f->d > 0) || !isfinite(f->d))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: the visible region has no extent (diagonal %g)", f->d);

    /* R = Rz * Ry * Rx: about X first, then Y, then Z. */
    rx = v->rotate[0] * (3.14159265358979323846 / 180.0);
    ry = v->rotate[1] * (3.14159265358979323846 / 180.0);
    rz = v->rotate[2] * (3.14159265358979323846 / 180.0);
    cx = cos(rx); sx = sin(rx);
    cy = cos(ry); sy = sin(ry);
    cz = cos(rz); sz = sin(rz);
    f->R[0] = cz * cy; f->R[1] = cz * sy * sx - sz * cx; f->R[2] = cz * sy * cx + sz * sx;
    f->R[3] = sz * cy; f->R[4] = sz * sy * sx + cz * cx; f->R[5] = sz * sy * cx - cz * sx;
    f->R[6] = -sy;     f->R[7] = cy * sx;                f->R[8] = cy * cx;

    memcpy(f->t, v->translate, sizeof f->t);
    f->pixels_per_unit = s * (double)f->H / f->d;
    f->eo = v->eye_distance > 0 ? v->eye_distance : 2.0 * f->d;
    if (!f->ortho && f->t[2] + 0.5 * f->d + 0.05 * f->eo > f->eo)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: translate z = %g puts the eye inside or too near the visible "
                         "region; it must be at most eye_distance - diagonal/2 - "
                         "0.05*eye_distance = %g (paper §6)",
                         f->t[2], f->eo - 0.5 * f->d - 0.05 * f->eo);
    f->es = f->eo * s * (double)f->H / f->d;                 /* eq. (1) */
    f->A = f->eo - f->t[2];
    f->K = f->es * f->eo / f->A;
    f->near_w = 0.01 * f->eo;
    return DVR_OK;
}

/* World to screen, eq. (2), in double; x, y in image pixels (origin at
   the lower left corner). Returns 0 for a point at or behind the near plane. */
static int dvr__view_project(const dvr__frame *f, const double p[3], double out[3])
{
    double a = p[0] - f->c[0], b = p[1] - f->c[1], c = p[2] - f->c[2];
    double xv = f->R[0] * a + f->R[1] * b + f->R[2] * c;
    double yv = f->R[3] * a + f->R[4] * b + f->R[5] * c;
    double zv = f->R[6] * a + f->R[7] * b + f->R[8] * c;
    if (f->ortho) {
        double m = f->pixels_per_unit;
        out[0] = 0.5 * f->W + m * (xv + f->t[0]);
        out[1] = 0.5 * f->H + m * (yv + f->t[1]);
        out[2] = m * zv;
    } else {
        double w = f->A - zv;                                /* depth in front of the eye */
        double inv;
        if (!(w > f->near_w)) {
            out[0] = out[1] = out[2] = NAN;
            return 0;
        }
        inv = f->es / w;
        out[0] = 0.5 * f->W + (xv + f->t[0]) * inv;
        out[1] = 0.5 * f->H + (yv + f->t[1]) * inv;
        out[2] = f->K * zv / w;
    }
    return 1;
}

/* The same, stored in floats (the per-vertex array). */
static void dvr__view_project_f(const dvr__frame *f, const double p[3], float out[3])
{
    double d[3];
    dvr__view_project(f, p, d);
    out[0] = (float)d[0];
    out[1] = (float)d[1];
    out[2] = (float)d[2];
}

/* Step 1: every vertex of every grid, and the restrict box's corners. */
static void dvr__view_transform(dvr__frame *f)
{
    const dvr_scene *scene = f->scene;
    size_t gi, v;
    for (gi = 0; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        float *out = f->screen + 3 * G->vertex_offset;
        for (v = 0; v < G->vertex_count; v++) {
            double p[3];
            dvr__grid_point(&G->g, v, p);
            if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
                out[3 * v] = out[3 * v + 1] = out[3 * v + 2] = (float)NAN;
            else
                dvr__view_project_f(f, p, out + 3 * v);
        }
    }
    if (f->has_box) {
        int c;
        for (c = 0; c < 8; c++) {
            double p[3];
            p[0] = f->vbb[(c & 1) ? 3 : 0];
            p[1] = f->vbb[(c & 2) ? 4 : 1];
            p[2] = f->vbb[(c & 4) ? 5 : 2];
            dvr__view_project_f(f, p, f->box_screen[c]);
            if (c == 0 || f->box_screen[c][0] < f->box_rect[0]) f->box_rect[0] = f->box_screen[c][0];
            if (c == 0 || f->box_screen[c][1] < f->box_rect[1]) f->box_rect[1] = f->box_screen[c][1];
            if (c == 0 || f->box_screen[c][0] > f->box_rect[2]) f->box_rect[2] = f->box_screen[c][0];
            if (c == 0 || f->box_screen[c][1] > f->box_rect[3]) f->box_rect[3] = f->box_screen[c][1];
        }
    }
}

/* Screen position of vertex v of grid `grid` (or of box corner v). */
static const float *dvr__screen_vertex(const dvr__frame *f, int grid, size_t v)
{
    if ((size_t)grid == f->scene->grid_count) return f->box_screen[v];
    return f->screen + 3 * (f->scene->grids[grid].vertex_offset + v);
}

/* ---- >>impl-ybuckets --------------------------------------------------- */
/* Paper §3.2 and §4: each triangle goes to the y-bucket of the lowest
   scanline whose pixel centre it covers. Pass 1 counts per scanline, the
   counts become offsets into one array, and pass 2 recomputes each
   triangle's scanline and stores its ID: recomputing is cheaper than
   storing a scanline per polygon. The per-vertex screen positions are
   floats (12 bytes a vertex); a y-active's set-up projects its three
   vertices again in double, so coverage and depths have double precision
   while the array stays small. A triangle is dropped when its bounding
   box holds no pixel centre of the image, when it lies outside the restrict
   box, or when a vertex is at or behind the near plane (counted; that can
   happen only with a restrict box, since the Vbb is always in front of the
   eye). A boundary polygon behind the near plane is an error instead: the
   sight lines' inside/outside counts would start wrong. */

/* The scanline range [*y0, *y1] of pixel centres a triangle's bounding box
   covers; 0 if none (or off the image). */
static int dvr__triangle_rows(const dvr__frame *f, const float *a, const float *b, const float *c,
                              int *y0, int *y1)
{
    double xmin = a[0], xmax = a[0], ymin = a[1], ymax = a[1];
    double lo, hi;
    if (b[0] < xmin) xmin = b[0];
    if (b[0] > xmax) xmax = b[0];
    if (c[0] < xmin) xmin = c[0];
    if (c[0] > xmax) xmax = c[0];
    if (b[1] < ymin) ymin = b[1];
    if (b[1] > ymax) ymax = b[1];
    if (c[1] < ymin) ymin = c[1];
    if (c[1] > ymax) ymax = c[1];
    /* widened by more than the floats' rounding, so that no row the exact
       triangle covers is missed */
    xmin -= 1e-6 * (1 + fabs(xmin));
    ymin -= 1e-6 * (1 + fabs(ymin));
    xmax += 1e-6 * (1 + fabs(xmax));
    ymax += 1e-6 * (1 + fabs(ymax));
    /* pixel centre X = x + 0.5 is in [xmin, xmax) */
    lo = ceil(xmin - 0.5);
    hi = ceil(xmax - 0.5) - 1;
    if (lo < 0) lo = 0;
    if (hi > f->W - 1) hi = f->W - 1;
    if (!(lo <= hi)) return 0;
    lo = ceil(ymin - 0.5);
    hi = ceil(ymax - 0.5) - 1;
    if (lo < 0) lo = 0;
    if (hi > f->H - 1) hi = f->H - 1;
    if (!(lo <= hi)) return 0;
    *y0 = (int)lo;
    *y1 = (int)hi;
    return 1;
}

/* With a restrict box, an interior face can be dropped when neither of its
   cells reaches into the Vbb: then no sight line needs it, neither to be
   inside the box nor to interpolate the value where it enters the box
   (which takes the faces of the cell it enters in). The test: the bounding
   box of the face and of the far faces of its two cells. */
static int dvr__face_outside_box(const dvr__frame *f, const dvr_grid *g, int a, size_t base)
{
    size_t stride[3], su, sv, corner[12];
    double lo[3], hi[3], p[3];
    int i, k;
    stride[0] = 1;
    stride[1] = (size_t)g->ni;
    stride[2] = (size_t)g->ni * (size_t)g->nj;
    su = stride[dvr__axis_u[a]];
    sv = stride[dvr__axis_v[a]];
    for (k = 0; k < 3; k++) {                 /* an interior face has both cells */
        size_t b = k == 0 ? base : k == 1 ? base + stride[a] : base - stride[a];
        corner[4 * k] = b;
        corner[4 * k + 1] = b + su;
        corner[4 * k + 2] = b + su + sv;
        corner[4 * k + 3] = b + sv;
    }
    dvr__grid_point(g, corner[0], lo);
    memcpy(hi, lo, sizeof hi);
    for (k = 1; k < 12; k++) {
        dvr__grid_point(g, corner[k], p);
        for (i = 0; i < 3; i++) {
            if (p[i] < lo[i]) lo[i] = p[i];
            if (p[i] > hi[i]) hi[i] = p[i];
        }
    }
    for (i = 0; i < 3; i++)
        if (hi[i] < f->vbb[i] || lo[i] > f->vbb[i + 3]) return 1;
    return 0;
}

/* With a restrict box, nothing outside its screen rectangle is drawn. */
static int dvr__triangle_off_box(const dvr__frame *f, const float *a, const float *b, const float *c)
{
    const double *r = f->box_rect;
    return (a[0] < r[0] && b[0] < r[0] && c[0] < r[0]) || (a[0] > r[2] && b[0] > r[2] && c[0] > r[2])
        || (a[1] < r[1] && b[1] < r[1] && c[1] < r[1]) || (a[1] > r[3] && b[1] > r[3] && c[1] > r[3]);
}

/* One pass over every polygon: pass 1 counts into ybucket_start[y + 1],
   pass 2 stores IDs at the running offsets in `fill`. */
static void dvr__ybuckets_pass(dvr__frame *f, int pass, size_t *fill)
{
    const dvr_scene *scene = f->scene;
    size_t gi;
    int y0, y1;
    for (gi = 0; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        const dvr_grid *g = &G->g;
        const float *sv = f->screen + 3 * G->vertex_offset;
        int a;
        for (a = 0; a < 3; a++) {
            long n[3], ijk[3];
            int u = dvr__axis_u[a], w = dvr__axis_v[a];
            n[0] = g->ni; n[1] = g->nj; n[2] = g->nk;
            /* faces perpendicular to a: all a-layers, cells along u and w */
            for (ijk[2] = 0; ijk[2] < (a == 2 ? n[2] : n[2] - 1); ijk[2]++)
            for (ijk[1] = 0; ijk[1] < (a == 1 ? n[1] : n[1] - 1); ijk[1]++)
            for (ijk[0] = 0; ijk[0] < (a == 0 ? n[0] : n[0] - 1); ijk[0]++) {
                size_t base = (size_t)ijk[0] + (size_t)n[0] * ((size_t)ijk[1] + (size_t)n[1] * (size_t)ijk[2]);
                int half, sides;
                (void)u; (void)w;
                if (G->bad_cell) sides = dvr__face_sides(G, a, ijk);
                else sides = (ijk[a] > 0 ? 1 : 0) | (ijk[a] < n[a] - 1 ? 2 : 0);
                if (!sides) continue;
                if (f->has_box && sides == 3 && dvr__face_outside_box(f, g, a, base)) {
                    if (pass == 1) f->stats.polygons_total += 2;
                    continue;
                }
                for (half = 0; half < 2; half++) {
                    size_t v[3];
                    const float *p0, *p1, *p2;
                    dvr__face_triangle(g, base, a, half, v);
                    p0 = sv + 3 * v[0];
                    p1 = sv + 3 * v[1];
                    p2 = sv + 3 * v[2];
                    if (pass == 1) f->stats.polygons_total++;
                    if (isnan(p0[0]) || isnan(p1[0]) || isnan(p2[0])) {
                        if (pass == 1) f->stats.polygons_behind_eye++;
                        if (sides != 3) f->boundary_behind_eye = 1;
                        continue;
                    }
                    if (!dvr__triangle_rows(f, p0, p1, p2, &y0, &y1)) continue;
                    /* Boundary faces stay wherever the box is on screen: they
                       tell whether the sight line is inside the grid where it
                       enters the box. */
                    if (f->has_box && dvr__triangle_off_box(f, p0, p1, p2)) continue;
                    if (pass == 1)
                        f->ybucket_start[y0 + 1]++;
                    else
                        f->ybucket_ids[fill[y0]++] = dvr__polygon_id((int)gi, base, a, half);
                }
            }
        }
    }
    if (f->has_box) {
        uint64_t local;
        for (local = 0; local < 12; local++) {
            dvr__polygon p;
            uint64_t id = ((uint64_t)scene->grid_count << DVR__GRID_SHIFT) | local;
            dvr__polygon_decode(scene, id, &p);
            if (pass == 1) f->stats.polygons_total++;
            if (!dvr__triangle_rows(f, f->box_screen[p.v[0]], f->box_screen[p.v[1]],
                                    f->box_screen[p.v[2]], &y0, &y1))
                continue;
            if (pass == 1) f->ybucket_start[y0 + 1]++;
            else f->ybucket_ids[fill[y0]++] = id;
        }
    }
}

static dvr_result dvr__ybuckets_build(dvr__frame *f, dvr_error *err)
{
    size_t *fill;
    int y;
    f->ybucket_start = (size_t *)dvr__frame_alloc(f, (size_t)f->H + 1, sizeof(size_t));
    if (!f->ybucket_start) goto oom;
    memset(f->ybucket_start, 0, ((size_t)f->H + 1) * sizeof(size_t));
    dvr__ybuckets_pass(f, 1, NULL);
    if (f->boundary_behind_eye)
        return dvr__fail(err, DVR_ERROR_UNSUPPORTED,
                         "render: part of a grid's boundary lies at or behind the eye (the eye is "
                         "inside or close to a grid, which a restrict box allows); sight lines would "
                         "start with the wrong inside/outside state. Increase eye_distance, or use "
                         "the orthographic projection");
    for (y = 0; y < f->H; y++) f->ybucket_start[y + 1] += f->ybucket_start[y];
    f->stats.polygons_in_ybuckets = f->ybucket_start[f->H];
    f->ybucket_ids = (uint64_t *)dvr__frame_alloc(f, f->ybucket_start[f->H], sizeof(uint64_t));
    fill = (size_t *)dvr__frame_alloc(f, (size_t)f->H, sizeof(size_t));
    if (!f->ybucket_ids || !fill) {
        dvr__frame_release(f, fill);
        goto oom;
    }
    memcpy(fill, f->ybucket_start, (size_t)f->H * sizeof(size_t));
    dvr__ybuckets_pass(f, 2, fill);
    dvr__frame_release(f, fill);
    return DVR_OK;
oom:
    return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the y-buckets");
}

/* ---- >>impl-yactives --------------------------------------------------- */
/* Paper §3.2. Before scanline y, the y-actives lose the polygons whose last
   scanline was y - 1 and gain y's y-bucket. A polygon entering the
   y-actives is set up once: its three edges, its screen-z plane and its q
   plane (q = scalar * (z_s + K) in perspective, the scalar itself in
   orthographic: both are linear in screen x and y, see >>impl-view), and,
   for a boundary face, whether a sight line crossing it enters or leaves
   its grid.

   Edges are evaluated as x(Y) = lower.x + (Y - lower.y) * dx/dy with the
   lower end chosen by (y, then x): two triangles sharing an edge compute
   the same x from the same numbers, which with the half-open spans of
   >>impl-xactives makes the fill rule exact. */

static void dvr__edge(double *ex, double *ey, double *es, const double *lo, const double *hi)
{
    *ex = lo[0];
    *ey = lo[1];
    *es = hi[1] > lo[1] ? (hi[0] - lo[0]) / (hi[1] - lo[1]) : 0.0;
}

static int dvr__below(const double *a, const double *b)
{
    return a[1] < b[1] || (a[1] == b[1] && a[0] < b[0]);
}

/* Sets up y-active `a` for polygon `id`; returns 0 if the triangle is
   degenerate on screen (it then covers no pixel centre). */
static int dvr__yactive_setup(const dvr__frame *f, uint64_t id, dvr__active *a)
{
    const dvr_scene *scene = f->scene;
    dvr__polygon p;
    double P[3][3], s[3], det, e1[3], e2[3];
    const double *lo, *mid, *hi;
    int k;
    dvr__polygon_decode(scene, id, &p);
    for (k = 0; k < 3; k++) {         /* in double, from world (see >>impl-ybuckets) */
        double w[3];
        if ((size_t)p.grid == scene->grid_count) {
            w[0] = f->vbb[(p.v[k] & 1) ? 3 : 0];
            w[1] = f->vbb[(p.v[k] & 2) ? 4 : 1];
            w[2] = f->vbb[(p.v[k] & 4) ? 5 : 2];
            s[k] = 0.0;
        } else {
            dvr__grid_point(&scene->grids[p.grid].g, p.v[k], w);
            s[k] = dvr__grid_scalar(&scene->grids[p.grid].g, p.v[k]);
        }
        if (!dvr__view_project(f, w, P[k])) return 0;
    }
    for (k = 0; k < 3; k++) {
        e1[k] = P[1][k] - P[0][k];
        e2[k] = P[2][k] - P[0][k];
    }
    det = e1[0] * e2[1] - e2[0] * e1[1];
    if (det == 0 || !isfinite(det)) return 0;
    a->id = id;
    a->grid = p.grid;
    a->x0 = P[0][0];
    a->y0 = P[0][1];
    a->z0 = P[0][2];
    a->zx = (e1[2] * e2[1] - e2[2] * e1[1]) / det;
    a->zy = (e1[0] * e2[2] - e2[0] * e1[2]) / det;
    {
        double q[3], dq1, dq2;
        for (k = 0; k < 3; k++) q[k] = f->ortho ? s[k] : s[k] * (P[k][2] + f->K);
        dq1 = q[1] - q[0];
        dq2 = q[2] - q[0];
        a->q0 = q[0];
        a->qx = (dq1 * e2[1] - dq2 * e1[1]) / det;
        a->qy = (e1[0] * dq2 - e2[0] * dq1) / det;
    }
    a->zlo = a->zhi = P[0][2];
    a->slo = a->shi = s[0];
    for (k = 1; k < 3; k++) {
        if (P[k][2] < a->zlo) a->zlo = P[k][2];
        if (P[k][2] > a->zhi) a->zhi = P[k][2];
        if (s[k] < a->slo) a->slo = s[k];
        if (s[k] > a->shi) a->shi = s[k];
    }

    /* Edges: sort the vertices bottom to top. */
    lo = P[0]; mid = P[1]; hi = P[2];
    if (dvr__below(mid, lo)) { const double *t = lo; lo = mid; mid = t; }
    if (dvr__below(hi, mid)) { const double *t = mid; mid = hi; hi = t; }
    if (dvr__below(mid, lo)) { const double *t = lo; lo = mid; mid = t; }
    dvr__edge(&a->ex[0], &a->ey[0], &a->es[0], lo, hi);
    dvr__edge(&a->ex[1], &a->ey[1], &a->es[1], lo, mid);
    dvr__edge(&a->ex[2], &a->ey[2], &a->es[2], mid, hi);
    a->ymid = mid[1];
    a->ylast = (int)(ceil(hi[1] - 0.5) - 1);
    if (a->ylast > f->H - 1) a->ylast = f->H - 1;

    /* Boundary faces: does a sight line (going to -z on screen) enter the
       cell behind the face? Compare the side of the cell's opposite face
       with the side the viewer is on. The screen map keeps planes planar
       and sides sides, so this holds for any handedness. */
    a->kind = DVR__FACE_INTERIOR;
    if (p.boundary) {
        double n[3], side = 0, in[3] = { 0, 0, 0 };
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = det;
        if ((size_t)p.grid == scene->grid_count) {
            int c;
            for (c = 0; c < 8; c++)
                for (k = 0; k < 3; k++) in[k] += 0.125 * f->box_screen[c][k];
        } else {
            int c;
            for (c = 0; c < 4; c++) {
                const float *q = dvr__screen_vertex(f, p.grid, p.opposite[c]);
                for (k = 0; k < 3; k++) in[k] += 0.25 * q[k];
            }
        }
        for (k = 0; k < 3; k++) side += n[k] * (in[k] - P[0][k]);
        if (side * n[2] < 0) a->kind = DVR__FACE_ENTER;
        else if (side * n[2] > 0) a->kind = DVR__FACE_LEAVE;
    }
    return 1;
}

/* Step 4a. */
static dvr_result dvr__yactives_update(dvr__band *b, int y, dvr_error *err)
{
    dvr__frame *f = b->f;
    size_t i, keep = 0, k;
    size_t first = f->ybucket_start[y], last = f->ybucket_start[y + 1];
    for (i = 0; i < b->ya_count; i++)                 /* drop the finished */
        if (b->ya[i].ylast >= y) b->ya[keep++] = b->ya[i];
    b->ya_count = keep;
    if (!dvr__frame_grow(f, (void **)&b->ya, &b->ya_cap, keep + (last - first), sizeof *b->ya))
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the y-actives");
    for (k = first; k < last; k++)                     /* add this scanline's bucket */
        if (dvr__yactive_setup(f, f->ybucket_ids[k], &b->ya[b->ya_count])
            && b->ya[b->ya_count].ylast >= y)
            b->ya_count++;
    return DVR_OK;
}

/* ---- >>impl-xactives --------------------------------------------------- */
/* Paper §3.3. On scanline Y (= y + 0.5) every y-active covers the pixel
   centres X = x + 0.5 with xl <= X < xr, where xl and xr are where its
   edges cross Y; it goes into the x-bucket of its first pixel. Across the
   scanline, the x-actives lose the polygons whose span has ended, the
   survivors get their z and q at the new pixel, the new x-bucket is added,
   and an insertion sort (cheap: the list was sorted a pixel ago) restores
   front-to-back order: larger z_s first, ties by polygon ID. */

/* Step 4b: spans and x-buckets. */
static dvr_result dvr__xbuckets_build(dvr__band *b, int y, dvr_error *err)
{
    dvr__frame *f = b->f;
    double Y = y + 0.5;
    size_t i;
    int x, *count = b->xbucket_start;
    memset(count, 0, ((size_t)f->W + 1) * sizeof(int));
    if (!dvr__frame_grow(f, (void **)&b->xbucket_items, &b->xbucket_cap, b->ya_count, sizeof(int)))
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the x-buckets");
    for (i = 0; i < b->ya_count; i++) {
        dvr__active *a = &b->ya[i];
        int e = Y < a->ymid ? 1 : 2;
        double xa = a->ex[0] + (Y - a->ey[0]) * a->es[0];
        double xb = a->ex[e] + (Y - a->ey[e]) * a->es[e];
        double xl = xa < xb ? xa : xb, xr = xa < xb ? xb : xa;
        double lo = ceil(xl - 0.5), hi = ceil(xr - 0.5) - 1;
        a->xfirst = 1;
        a->xlast = 0;
        if (Y < a->ey[0]) continue;              /* the bucket's bounding box reached
                                                    this row, the triangle not yet */
        if (lo < 0) lo = 0;
        if (hi > f->W - 1) hi = f->W - 1;
        if (!(lo <= hi)) continue;
        a->xfirst = (int)lo;
        a->xlast = (int)hi;
        a->zrow = a->z0 + a->zy * (Y - a->y0) - a->zx * a->x0;
        a->qrow = a->q0 + a->qy * (Y - a->y0) - a->qx * a->x0;
        count[a->xfirst + 1]++;
    }
    for (x = 0; x < f->W; x++) count[x + 1] += count[x];
    for (i = 0; i < b->ya_count; i++) {
        const dvr__active *a = &b->ya[i];
        if (a->xfirst <= a->xlast) b->xbucket_items[count[a->xfirst]++] = (int)i;
    }
    /* count[x] now holds the end of bucket x; shift back to starts */
    for (x = f->W; x > 0; x--) count[x] = count[x - 1];
    count[0] = 0;
    return DVR_OK;
}

static void dvr__xactive_eval(const dvr__band *b, dvr__xactive *e, double X)
{
    const dvr__active *a = &b->ya[e->a];
    double z = a->zrow + a->zx * X;
    if (z < a->zlo) z = a->zlo;          /* a plane evaluated outside the triangle's */
    if (z > a->zhi) z = a->zhi;          /* vertices (rounding) stays in their range */
    e->z = z;
    e->q = a->qrow + a->qx * X;
}

static int dvr__xactive_before(const dvr__xactive *a, const dvr__xactive *b)
{
    return a->z > b->z || (a->z == b->z && a->id < b->id);
}

/* Step 4d, first half: the x-actives for pixel x. */
static void dvr__xactives_update(dvr__band *b, int x)
{
    double X = x + 0.5;
    size_t i, keep = 0;
    int k;
    for (i = 0; i < b->xa_count; i++) {             /* drop the ended, move the rest */
        dvr__xactive e = b->xa[i];
        if (b->ya[e.a].xlast < x) continue;
        dvr__xactive_eval(b, &e, X);
        b->xa[keep++] = e;
    }
    for (k = b->xbucket_start[x]; k < b->xbucket_start[x + 1]; k++) {  /* add the new */
        dvr__xactive e;
        e.a = b->xbucket_items[k];
        e.id = b->ya[e.a].id;
        dvr__xactive_eval(b, &e, X);
        b->xa[keep++] = e;
    }
    b->xa_count = keep;
    for (i = 1; i < keep; i++) {                      /* insertion sort, front first */
        dvr__xactive e = b->xa[i];
        size_t j = i;
        while (j > 0 && dvr__xactive_before(&e, &b->xa[j - 1])) {
            b->xa[j] = b->xa[j - 1];
            j--;
        }
        b->xa[j] = e;
    }
}

/* ---- >>impl-pixel ------------------------------------------------------ */
/* Paper §3.4. The x-actives are walked front to back; each adjacent pair
   bounds a segment. A segment is drawn when the sight line is inside the
   restrict box (if there is one: its first face starts the accumulation,
   its second stops it) and inside at least one grid (boundary faces count
   entries and exits per grid, so the hole of a non-convex grid and the gap
   between grids are skipped). The paper's rule: the transfer function at
   the mean of the two end values, alpha = 1 - exp(-tau * length), colour
   premultiplied, composited front to back:
       C += T * rgb * alpha,   T *= 1 - alpha.
   A restrict-box face carries no data; its value is interpolated linearly
   along the sight line between the nearest grid polygons before and after. */

static void dvr__tf_lookup(const dvr__tf *tf, double v, double out[4]);

/* The scalar an x-active carries at the pixel. */
static double dvr__xactive_value(const dvr__band *b, const dvr__xactive *e)
{
    const dvr__frame *f = b->f;
    const dvr__active *a = &b->ya[e->a];
    double s = f->ortho ? e->q : e->q / (e->z + f->K);
    if (s < a->slo) s = a->slo;
    if (s > a->shi) s = a->shi;
    return s;
}

/* World distance along the sight line between screen depths z1 >= z2,
   eqs. (3)-(4); `secant` is 1/cos(theta) of the pixel's sight line. */
static double dvr__segment_length(const dvr__frame *f, double z1, double z2, double secant)
{
    double dz = z1 - z2;
    if (!(dz > 0)) return 0;
    if (f->ortho) return dz / f->pixels_per_unit;
    return f->eo * f->es * dz / ((f->K + z1) * (f->K + z2)) * secant;
}

/* Value at an x-active; for a restrict-box face, interpolated between the
   nearest grid polygons in front (k0) and behind. */
static double dvr__value_at(const dvr__band *b, size_t k)
{
    const dvr__frame *f = b->f;
    const dvr__xactive *xa = b->xa;
    size_t gc = f->scene->grid_count, before, after;
    double vb, va, zb, za, t;
    if ((size_t)b->ya[xa[k].a].grid != gc) return dvr__xactive_value(b, &xa[k]);
    for (before = k; before-- > 0;)
        if ((size_t)b->ya[xa[before].a].grid != gc) break;
    for (after = k + 1; after < b->xa_count; after++)
        if ((size_t)b->ya[xa[after].a].grid != gc) break;
    if (before == (size_t)-1 && after == b->xa_count) return 0;
    if (before == (size_t)-1) return dvr__xactive_value(b, &xa[after]);
    if (after == b->xa_count) return dvr__xactive_value(b, &xa[before]);
    vb = dvr__xactive_value(b, &xa[before]);
    va = dvr__xactive_value(b, &xa[after]);
    zb = xa[before].z;
    za = xa[after].z;
    /* linear in world depth: distances from eq. (3) along the same line */
    {
        double l1 = dvr__segment_length(f, zb, xa[k].z, 1.0);
        double l2 = dvr__segment_length(f, zb, za, 1.0);
        t = l2 > 0 ? l1 / l2 : 0.0;
    }
    return vb + t * (va - vb);
}

/* Step 4d, second half: composite pixel (x, y). */
static void dvr__pixel_composite(dvr__band *b, int x, int y)
{
    const dvr__frame *f = b->f;
    const size_t gc = f->scene->grid_count;
    const dvr__xactive *xa = b->xa;
    float *out = f->image->rgba + 4 * ((size_t)y * (size_t)f->W + (size_t)x);
    double T = 1, C[3] = { 0, 0, 0 };
    double secant = 1, vprev = 0;
    int in_box = !f->has_box, grids_inside = 0;
    size_t k;
    if (!f->ortho) {
        double xs = x + 0.5 - 0.5 * f->W, ys = y + 0.5 - 0.5 * f->H;
        secant = sqrt(1.0 + (xs * xs + ys * ys) / (f->es * f->es));
    }
    b->fragments += b->xa_count;
    for (k = 0; k < b->xa_count; k++) {
        const dvr__active *a = &b->ya[xa[k].a];
        double v = 0;
        int need_value = (in_box && grids_inside > 0) || k + 1 < b->xa_count;
        if (need_value) v = dvr__value_at(b, k);
        if (k > 0 && in_box && grids_inside > 0) {       /* the segment (k-1, k) */
            double L = dvr__segment_length(f, xa[k - 1].z, xa[k].z, secant);
            if (L > 0) {
                double rgbt[4], alpha;
                dvr__tf_lookup(&f->tf, 0.5 * (vprev + v), rgbt);
                alpha = -expm1(-rgbt[3] * L);
                C[0] += T * rgbt[0] * alpha;
                C[1] += T * rgbt[1] * alpha;
                C[2] += T * rgbt[2] * alpha;
                T *= 1 - alpha;
                b->segments++;
                if (T < f->eps) {
                    b->pixels_terminated++;
                    break;
                }
            }
        }
        vprev = v;
        /* cross polygon k */
        if ((size_t)a->grid == gc) {
            if (a->kind == DVR__FACE_ENTER) in_box = 1;
            else if (a->kind == DVR__FACE_LEAVE) in_box = 0;
        } else if (a->kind == DVR__FACE_ENTER) {
            if (b->inside[a->grid]++ == 0) grids_inside++;
        } else if (a->kind == DVR__FACE_LEAVE) {
            if (b->inside[a->grid] > 0 && --b->inside[a->grid] == 0) grids_inside--;
        }
    }
    for (k = 0; k < b->xa_count; k++) {                 /* reset the counters touched */
        int g = b->ya[xa[k].a].grid;
        if ((size_t)g < gc) b->inside[g] = 0;
    }
    out[0] = (float)C[0];
    out[1] = (float)C[1];
    out[2] = (float)C[2];
    out[3] = (float)(1 - T);
}

/* Steps 3 and 4 for the scanlines y0 .. y1-1 of one band. A band that
   starts above row 0 first gathers its y-actives from the y-buckets below
   it (step 3); a band from row 0 starts empty. */
static dvr_result dvr__band_run(dvr__band *b, int y0, int y1, dvr_error *err)
{
    dvr__frame *f = b->f;
    const dvr_render_desc *desc = f->desc;
    int x, y;
    dvr_result r;
    b->xbucket_start = (int *)dvr__frame_alloc(f, (size_t)f->W + 1, sizeof(int));
    b->inside = (int *)dvr__frame_alloc(f, f->scene->grid_count + 1, sizeof(int));
    if (!b->xbucket_start || !b->inside)
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the scanlines");
    memset(b->inside, 0, (f->scene->grid_count + 1) * sizeof(int));
    b->ya_count = 0;                                              /* 3 */
    for (y = 0; y < y0; y++) {
        size_t k, first = f->ybucket_start[y], last = f->ybucket_start[y + 1];
        if (!dvr__frame_grow(f, (void **)&b->ya, &b->ya_cap, b->ya_count + (last - first), sizeof *b->ya))
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the y-actives");
        for (k = first; k < last; k++)
            if (dvr__yactive_setup(f, f->ybucket_ids[k], &b->ya[b->ya_count]) && b->ya[b->ya_count].ylast >= y0)
                b->ya_count++;
    }
    for (y = y0; y < y1; y++) {                                   /* 4 */
        if ((r = dvr__yactives_update(b, y, err)) != DVR_OK) return r;   /* 4a */
        if ((r = dvr__xbuckets_build(b, y, err)) != DVR_OK) return r;    /* 4b */
        if (!dvr__frame_grow(f, (void **)&b->xa, &b->xa_cap, b->ya_count, sizeof *b->xa))
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the x-actives");
        b->xa_count = 0;                                          /* 4c */
        for (x = 0; x < f->W; x++) {                              /* 4d */
            dvr__xactives_update(b, x);
            dvr__pixel_composite(b, x, y);
        }
        if (desc->progress && ((y & 15) == 15 || y == y1 - 1)
            && desc->progress((double)(y + 1 - y0) / (y1 - y0), desc->progress_user))
            return dvr__fail(err, DVR_ERROR_CANCELLED, "render: cancelled at scanline %d of %d",
                             y + 1, f->H);
    }
    return DVR_OK;
}

/* Steps 3 and 4: the scanlines, bottom to top, in f->band_count bands
   (0 or 1: one), run one after the other for now. Each band derives its
   own y-actives, so the image does not depend on how rows are split. */
static dvr_result dvr__scanlines(dvr__frame *f, dvr_error *err)
{
    int n = f->band_count > 1 ? f->band_count : 1, i;
    dvr_result r = DVR_OK;
    if (n > f->H) n = f->H;
    for (i = 0; i < n && r == DVR_OK; i++) {
        dvr__band b;
        memset(&b, 0, sizeof b);
        b.f = f;
        r = dvr__band_run(&b, (int)((long)f->H * i / n), (int)((long)f->H * (i + 1) / n), err);
        f->stats.fragments += b.fragments;
        f->stats.segments += b.segments;
        f->stats.pixels_terminated += b.pixels_terminated;
        dvr__band_free(&b);
    }
    return r;
}

/* ---- >>impl-tf --------------------------------------------------------- */
/* Piecewise-linear lookups in O(1): the value range is cut into bins, each
   remembering the last control point at or below its start, so a lookup
   walks at most the few points inside one bin. */

static dvr_result dvr__tf_check(const dvr_transfer_function *tf, dvr_error *err)
{
    size_t i;
    if (!tf->points || tf->point_count == 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "transfer function: needs at least one control point");
    for (i = 0; i < tf->point_count; i++) {
        const dvr_tf_point *p = &tf->points[i];
        if (!isfinite(p->value) || !isfinite(p->r) || !isfinite(p->g) || !isfinite(p->b)
            || !isfinite(p->tau))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "transfer function: point %zu has a non-finite number", i);
        if (p->r < 0 || p->g < 0 || p->b < 0 || p->tau < 0)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "transfer function: point %zu: colour and tau must be >= 0, got "
                             "%g %g %g %g", i, p->r, p->g, p->b, p->tau);
        if (i > 0 && p->value < tf->points[i - 1].value)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "transfer function: values must not decrease, but point %zu has "
                             "%g after %g", i, p->value, tf->points[i - 1].value);
    }
    return DVR_OK;
}

static dvr_result dvr__tf_prepare(dvr__frame *f, dvr_error *err)
{
    dvr__tf *tf = &f->tf;
    double span;
    int b;
    size_t i = 0;
    tf->p = f->desc->tf.points;
    tf->n = f->desc->tf.point_count;
    tf->v0 = tf->p[0].value;
    span = tf->p[tf->n - 1].value - tf->v0;
    tf->bins = tf->n > 1 && span > 0 ? 1024 : 1;
    tf->inv_bin = span > 0 ? tf->bins / span : 0;
    tf->bin_first = (int *)dvr__frame_alloc(f, (size_t)tf->bins, sizeof(int));
    if (!tf->bin_first)
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the transfer function");
    for (b = 0; b < tf->bins; b++) {
        double start = tf->v0 + b / tf->inv_bin;
        if (tf->inv_bin == 0) start = tf->v0;
        while (i + 2 < tf->n && tf->p[i + 1].value <= start) i++;
        tf->bin_first[b] = (int)i;
    }
    return DVR_OK;
}

/* rgb and tau at scalar v (constant beyond the end points; at a repeated
   value the later point holds). */
static void dvr__tf_lookup(const dvr__tf *tf, double v, double out[4])
{
    const dvr_tf_point *p = tf->p;
    size_t n = tf->n, i;
    double t;
    if (v != v) {                               /* NaN: nothing */
        out[0] = out[1] = out[2] = out[3] = 0;
        return;
    }
    if (v < p[0].value || v >= p[n - 1].value) {
        i = v < p[0].value ? 0 : n - 1;
        out[0] = p[i].r; out[1] = p[i].g; out[2] = p[i].b; out[3] = p[i].tau;
        return;
    }
    {   /* p[0].value <= v < p[n-1].value: find p[i].value <= v < p[i+1].value */
        int b = (int)((v - tf->v0) * tf->inv_bin);
        if (b >= tf->bins) b = tf->bins - 1;
        if (b < 0) b = 0;
        i = (size_t)tf->bin_first[b];
        while (i > 0 && p[i].value > v) i--;    /* rounding of the bin edges */
        while (p[i + 1].value <= v) i++;
    }
    t = (v - p[i].value) / (p[i + 1].value - p[i].value);
    out[0] = p[i].r + t * (p[i + 1].r - p[i].r);
    out[1] = p[i].g + t * (p[i + 1].g - p[i].g);
    out[2] = p[i].b + t * (p[i + 1].b - p[i].b);
    out[3] = p[i].tau + t * (p[i + 1].tau - p[i].tau);
}

/* ---- >>impl-plot3d ----------------------------------------------------- */
#include "tools/wip_plot3d.h"

/* ---- >>impl-api -------------------------------------------------------- */
/* The public entry points: check the arguments, resolve defaults, call. */

DVR_DEF const char *dvr_result_string(dvr_result r)
{
    switch (r) {
    case DVR_OK: return "ok";
    case DVR_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case DVR_ERROR_OUT_OF_MEMORY: return "out of memory";
    case DVR_ERROR_IO: return "i/o error";
    case DVR_ERROR_FORMAT: return "format error";
    case DVR_ERROR_UNSUPPORTED: return "unsupported";
    case DVR_ERROR_LIMIT: return "size limit exceeded";
    case DVR_ERROR_CANCELLED: return "cancelled";
    }
    return "unknown result";
}

/* Checks one grid's description; sets *out_n to its vertex count. */
static dvr_result dvr__grid_check(const dvr_grid *g, size_t gi, size_t *out_n, dvr_error *err)
{
    size_t n, faces;
    if (g->kind != DVR_GRID_CURVILINEAR && g->kind != DVR_GRID_RECTILINEAR)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: kind must be DVR_GRID_CURVILINEAR or DVR_GRID_RECTILINEAR, got %d",
                         gi, (int)g->kind);
    if (g->type != DVR_TYPE_FLOAT32 && g->type != DVR_TYPE_FLOAT64)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: type must be DVR_TYPE_FLOAT32 or DVR_TYPE_FLOAT64, got %d",
                         gi, (int)g->type);
    if (g->ni < 2 || g->nj < 2 || g->nk < 2)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: needs at least 2 vertices in each direction, got %d x %d x %d",
                         gi, g->ni, g->nj, g->nk);
    if (!g->x || !g->y || !g->z || !g->scalar)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: x, y, z and scalar must all be given (a NULL was found)", gi);
    if (!dvr__mul_size((size_t)g->ni, (size_t)g->nj, &n) || !dvr__mul_size(n, (size_t)g->nk, &n)
        || !dvr__mul_size(n, 6, &faces) || (uint64_t)faces > DVR__LOCAL_MASK
        || n > SIZE_MAX / 16)
        return dvr__fail(err, DVR_ERROR_LIMIT,
                         "grid %zu: %d x %d x %d vertices is more than polygon IDs can address",
                         gi, g->ni, g->nj, g->nk);
    if (g->kind == DVR_GRID_RECTILINEAR) {
        const void *ax[3];
        int nn[3], a, i;
        ax[0] = g->x; ax[1] = g->y; ax[2] = g->z;
        nn[0] = g->ni; nn[1] = g->nj; nn[2] = g->nk;
        for (a = 0; a < 3; a++) {
            double prev = dvr__read_real(ax[a], g->type, 0), dir = 0;
            if (!isfinite(prev))
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                                 "grid %zu: rectilinear axis %c value 0 is not finite", gi, 'x' + a);
            for (i = 1; i < nn[a]; i++) {
                double v = dvr__read_real(ax[a], g->type, (size_t)i);
                double step = v - prev;
                if (!isfinite(v) || step == 0 || (dir != 0 && step * dir < 0))
                    return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                                     "grid %zu: rectilinear axis %c must be finite and strictly "
                                     "monotonic, but value %d is %g after %g",
                                     gi, 'x' + a, i, v, prev);
                dir = step;
                prev = v;
            }
        }
    }
    *out_n = n;
    return DVR_OK;
}

/* Marks cells that cannot be drawn (IBLANK hole, or a non-finite vertex),
   fills the bounds and scalar range, and counts polygons. */
static dvr_result dvr__grid_prepare(dvr_scene *scene, dvr__grid *G, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    const size_t N = G->vertex_count;
    size_t ni = (size_t)g->ni, nj = (size_t)g->nj, nk = (size_t)g->nk, v, c;
    size_t bad_vertices = 0;
    unsigned char *vflag = (unsigned char *)dvr__alloc(&scene->allocator, N); /* 1 hole, 2 invalid */
    dvr_scene_info *in = &scene->info;
    if (!vflag) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    for (v = 0; v < N; v++) {
        double p[3], s;
        int finite_p;
        dvr__grid_point(g, v, p);
        s = dvr__grid_scalar(g, v);
        finite_p = isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
        vflag[v] = 0;
        if (g->iblank && g->iblank[v] == 0) vflag[v] = 1;
        else if (!finite_p || !isfinite(s)) vflag[v] = 2;
        if (vflag[v]) bad_vertices++;
        if (finite_p) {
            int a;
            for (a = 0; a < 3; a++) {
                if (p[a] < in->bounds[a]) in->bounds[a] = p[a];
                if (p[a] > in->bounds[a + 3]) in->bounds[a + 3] = p[a];
            }
        }
        if (!vflag[v]) {
            if (s < in->scalar_range[0]) in->scalar_range[0] = s;
            if (s > in->scalar_range[1]) in->scalar_range[1] = s;
        }
    }
    if (bad_vertices) {
        size_t cells = G->cell_count, i, j, k;
        G->bad_cell = (unsigned char *)dvr__alloc(&scene->allocator, (cells + 7) / 8);
        if (!G->bad_cell) {
            dvr__free(&scene->allocator, vflag);
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
        }
        memset(G->bad_cell, 0, (cells + 7) / 8);
        c = 0;
        for (k = 0; k + 1 < nk; k++)
            for (j = 0; j + 1 < nj; j++)
                for (i = 0; i + 1 < ni; i++, c++) {
                    size_t b = i + ni * (j + nj * k), sj = ni, sk = ni * nj;
                    int f = vflag[b] | vflag[b + 1] | vflag[b + sj] | vflag[b + sj + 1]
                          | vflag[b + sk] | vflag[b + sk + 1] | vflag[b + sk + sj]
                          | vflag[b + sk + sj + 1];
                    if (f) {
                        G->bad_cell[c >> 3] |= (unsigned char)(1u << (c & 7));
                        if (f & 1) in->hole_cell_count++;
                        else in->invalid_cell_count++;
                    }
                }
        in->bytes += (cells + 7) / 8;
    }
    dvr__free(&scene->allocator, vflag);

    /* polygons: two per drawn face */
    if (!G->bad_cell) {
        in->polygon_count += 2 * (ni * (nj - 1) * (nk - 1) + (ni - 1) * nj * (nk - 1)
                                  + (ni - 1) * (nj - 1) * nk);
    } else {
        int a;
        for (a = 0; a < 3; a++) {
            long n[3], ijk[3];
            n[0] = g->ni; n[1] = g->nj; n[2] = g->nk;
            for (ijk[2] = 0; ijk[2] < (a == 2 ? n[2] : n[2] - 1); ijk[2]++)
                for (ijk[1] = 0; ijk[1] < (a == 1 ? n[1] : n[1] - 1); ijk[1]++)
                    for (ijk[0] = 0; ijk[0] < (a == 0 ? n[0] : n[0] - 1); ijk[0]++)
                        if (dvr__face_sides(G, a, ijk)) in->polygon_count += 2;
        }
    }
    in->vertex_count += N;
    in->cell_count += G->cell_count;
    return DVR_OK;
}

DVR_DEF void dvr_scene_destroy(dvr_scene *scene)
{
    size_t i;
    dvr_allocator a;
    if (!scene) return;
    a = scene->allocator;
    if (scene->grids)
        for (i = 0; i < scene->grid_count; i++) dvr__free(&a, scene->grids[i].bad_cell);
    dvr__free(&a, scene->grids);
    dvr__free(&a, scene);
}

DVR_DEF dvr_result dvr_scene_create(const dvr_scene_desc *desc, dvr_scene **out_scene, dvr_error *err)
{
    dvr_scene *scene;
    size_t i, offset = 0;
    dvr_result r;
    if (!out_scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: out_scene is NULL");
    *out_scene = NULL;
    if (!desc) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: desc is NULL");
    if (!desc->grids || desc->grid_count == 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: needs at least one grid");
    if (desc->grid_count > 65535)
        return dvr__fail(err, DVR_ERROR_LIMIT, "scene: at most 65535 grids, got %zu", desc->grid_count);
    if (!desc->allocator.alloc != !desc->allocator.free)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "scene: allocator needs both alloc and free, or neither");
    for (i = 0; i < desc->grid_count; i++) {
        size_t n = 0;
        if ((r = dvr__grid_check(&desc->grids[i], i, &n, err)) != DVR_OK) return r;
        if (offset > SIZE_MAX / 16 - n)
            return dvr__fail(err, DVR_ERROR_LIMIT, "scene: too many vertices in all");
        offset += n;
    }
    scene = (dvr_scene *)dvr__alloc(&desc->allocator, sizeof *scene);
    if (!scene) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    memset(scene, 0, sizeof *scene);
    scene->allocator = desc->allocator;
    scene->grids = (dvr__grid *)dvr__alloc_array(&scene->allocator, desc->grid_count, sizeof(dvr__grid));
    if (!scene->grids) {
        dvr__free(&scene->allocator, scene);
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    }
    memset(scene->grids, 0, desc->grid_count * sizeof(dvr__grid));
    scene->grid_count = desc->grid_count;
    scene->info.bounds[0] = scene->info.bounds[1] = scene->info.bounds[2] = HUGE_VAL;
    scene->info.bounds[3] = scene->info.bounds[4] = scene->info.bounds[5] = -HUGE_VAL;
    scene->info.scalar_range[0] = HUGE_VAL;
    scene->info.scalar_range[1] = -HUGE_VAL;
    scene->info.bytes = sizeof *scene + desc->grid_count * sizeof(dvr__grid);
    offset = 0;
    for (i = 0; i < desc->grid_count; i++) {
        dvr__grid *G = &scene->grids[i];
        const dvr_grid *g = &desc->grids[i];
        G->g = *g;
        G->vertex_offset = offset;
        G->vertex_count = (size_t)g->ni * (size_t)g->nj * (size_t)g->nk;
        G->cell_count = (size_t)(g->ni - 1) * (size_t)(g->nj - 1) * (size_t)(g->nk - 1);
        offset += G->vertex_count;
        if ((r = dvr__grid_prepare(scene, G, err)) != DVR_OK) {
            dvr_scene_destroy(scene);
            return r;
        }
    }
    scene->vertex_count = offset;
    if (!(scene->info.bounds[0] <= scene->info.bounds[3])) {
        dvr_scene_destroy(scene);
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: no vertex has finite coordinates");
    }
    if (!(scene->info.scalar_range[0] <= scene->info.scalar_range[1]))
        scene->info.scalar_range[0] = scene->info.scalar_range[1] = 0;
    *out_scene = scene;
    return dvr__ok(err);
}

DVR_DEF void dvr_scene_get_info(const dvr_scene *scene, dvr_scene_info *out_info)
{
    if (!out_info) return;
    if (!scene) {
        memset(out_info, 0, sizeof *out_info);
        return;
    }
    *out_info = scene->info;
}

DVR_DEF void dvr_tf_default(const dvr_scene *scene, dvr_tf_point out[DVR_TF_DEFAULT_POINT_COUNT])
{
    static const double rgb[DVR_TF_DEFAULT_POINT_COUNT][3] = {
        { 0.10, 0.20, 0.90 }, { 0.00, 0.75, 1.00 }, { 0.20, 0.90, 0.30 },
        { 1.00, 0.90, 0.10 }, { 1.00, 0.50, 0.00 }, { 0.95, 0.10, 0.05 } };
    static const double tau[DVR_TF_DEFAULT_POINT_COUNT] = { 0.02, 0.25, 0.5, 0.75, 0.9, 1.0 };
    double lo = 0, hi = 1, diag = 1, top;
    int i;
    if (scene) {
        const dvr_scene_info *in = &scene->info;
        lo = in->scalar_range[0];
        hi = in->scalar_range[1];
        diag = sqrt((in->bounds[3] - in->bounds[0]) * (in->bounds[3] - in->bounds[0])
                    + (in->bounds[4] - in->bounds[1]) * (in->bounds[4] - in->bounds[1])
                    + (in->bounds[5] - in->bounds[2]) * (in->bounds[5] - in->bounds[2]));
        if (!(diag > 0) || !isfinite(diag)) diag = 1;
    }
    if (!(hi > lo)) hi = lo + 1;
    top = 16.0 / diag;                 /* optical depth 8 over half a diagonal */
    for (i = 0; i < DVR_TF_DEFAULT_POINT_COUNT; i++) {
        out[i].value = lo + (hi - lo) * i / (DVR_TF_DEFAULT_POINT_COUNT - 1);
        out[i].r = rgb[i][0];
        out[i].g = rgb[i][1];
        out[i].b = rgb[i][2];
        out[i].tau = top * tau[i];
    }
}

DVR_DEF dvr_result dvr_tf_parse(const char *text, size_t length, dvr_tf_point *points,
                                size_t capacity, size_t *out_count, dvr_error *err)
{
    size_t pos = 0, count = 0, line = 0;
    double prev = -HUGE_VAL;
    if (out_count) *out_count = 0;
    if (!text && length) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "tf: text is NULL");
    if (capacity && !points) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "tf: points is NULL");
    while (pos < length) {
        char buf[512];
        size_t end = pos, n;
        double v[5];
        int k = 0;
        const char *s;
        line++;
        while (end < length && text[end] != '\n') end++;
        n = end - pos;
        if (n >= sizeof buf)
            return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu is longer than %zu characters",
                             line, sizeof buf - 1);
        memcpy(buf, text + pos, n);
        buf[n] = '\0';
        pos = end + 1;
        {
            char *hash = strchr(buf, '#');
            if (hash) *hash = '\0';
        }
        s = buf;
        for (;;) {
            char *e;
            double x;
            while (*s == ' ' || *s == '\t' || *s == '\r' || *s == ',') s++;
            if (!*s) break;
            x = strtod(s, &e);
            if (e == s)
                return dvr__fail(err, DVR_ERROR_FORMAT,
                                 "tf: line %zu: expected a number, found \"%.20s\"", line, s);
            if (k == 5)
                return dvr__fail(err, DVR_ERROR_FORMAT,
                                 "tf: line %zu: expected 5 numbers (value r g b tau), found more",
                                 line);
            v[k++] = x;
            s = e;
        }
        if (k == 0) continue;
        if (k != 5)
            return dvr__fail(err, DVR_ERROR_FORMAT,
                             "tf: line %zu: expected 5 numbers (value r g b tau), found %d", line, k);
        for (k = 0; k < 5; k++)
            if (!isfinite(v[k]))
                return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu: number %d is not finite",
                                 line, k + 1);
        if (v[1] < 0 || v[2] < 0 || v[3] < 0 || v[4] < 0)
            return dvr__fail(err, DVR_ERROR_FORMAT,
                             "tf: line %zu: r, g, b and tau must be >= 0", line);
        if (v[0] < prev)
            return dvr__fail(err, DVR_ERROR_FORMAT,
                             "tf: line %zu: value %g is below the previous point's %g "
                             "(values must not decrease)", line, v[0], prev);
        prev = v[0];
        if (count < capacity) {
            points[count].value = v[0];
            points[count].r = v[1];
            points[count].g = v[2];
            points[count].b = v[3];
            points[count].tau = v[4];
        }
        count++;
    }
    if (count == 0)
        return dvr__fail(err, DVR_ERROR_FORMAT, "tf: no control points (expected lines of "
                                                "\"value r g b tau\")");
    if (out_count) *out_count = count;
    return dvr__ok(err);
}

DVR_DEF void dvr_image_to_rgba8(const dvr_image *image, const float background[3],
                                unsigned char *out)
{
    int x, y, c;
    if (!image || !image->rgba || !out) return;
    for (y = 0; y < image->height; y++) {
        const float *row = image->rgba + 4 * (size_t)(image->height - 1 - y) * (size_t)image->width;
        unsigned char *o = out + 4 * (size_t)y * (size_t)image->width;
        for (x = 0; x < image->width; x++) {
            float a = row[4 * x + 3];
            for (c = 0; c < 3; c++) {
                float v = row[4 * x + c] + (1 - a) * (background ? background[c] : 0.0f);
                v = v < 0 ? 0 : v > 1 ? 1 : v;
                o[4 * x + c] = (unsigned char)(v * 255.0f + 0.5f);
            }
            o[4 * x + 3] = 255;
        }
    }
}

DVR_DEF dvr_result dvr_render(const dvr_scene *scene, const dvr_render_desc *desc,
                              dvr_image *image, dvr_render_stats *stats, dvr_error *err)
{
    dvr__frame f;
    dvr_result r;
    size_t npix;
    if (stats) memset(stats, 0, sizeof *stats);
    if (!scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: scene is NULL");
    if (!desc) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: desc is NULL");
    if (!image || !image->rgba)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: image or image->rgba is NULL");
    if (image->width < 1 || image->height < 1 || image->width > 32768 || image->height > 32768)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "render: image size must be 1..32768 each way, got %d x %d",
                         image->width, image->height);
    if ((r = dvr__tf_check(&desc->tf, err)) != DVR_OK) return r;
    if (desc->segment_rule != DVR_SEGMENT_RULE_DEFAULT && desc->segment_rule != DVR_SEGMENT_RULE_AVERAGE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: unknown segment rule %d",
                         (int)desc->segment_rule);
    if (desc->transparency_epsilon != desc->transparency_epsilon || desc->transparency_epsilon >= 1)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "render: transparency_epsilon must be below 1, got %g",
                         desc->transparency_epsilon);
    memset(&f, 0, sizeof f);
    f.scene = scene;
    f.desc = desc;
    f.image = image;
    f.W = image->width;
    f.H = image->height;
    f.user_alloc = &scene->allocator;
    f.eps = desc->transparency_epsilon == 0 ? 1.0 / 1024 : desc->transparency_epsilon < 0 ? 0 : desc->transparency_epsilon;
    f.stats.width = f.W;
    f.stats.height = f.H;
    npix = (size_t)f.W * (size_t)f.H;
    memset(image->rgba, 0, npix * 4 * sizeof(float));
    f.screen = (float *)dvr__frame_alloc(&f, scene->vertex_count, 3 * sizeof(float));
    if (!f.screen) r = dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for %zu screen vertices", scene->vertex_count);
    else r = dvr__scan(&f, err);
    dvr__frame_free(&f);
    if (stats) *stats = f.stats;
    return r == DVR_OK ? dvr__ok(err) : r;
}

#endif /* DVR_IMPLEMENTATION */

/* ---- >>license ---------------------------------------------------------
   This file is available under two licences; choose whichever you prefer.
   A. MIT License. Copyright (c) 2026 the dvr authors. Permission is hereby
      granted, free of charge, to any person obtaining a copy of this
      software and associated documentation files (the "Software"), to deal
      in the Software without restriction, including without limitation the
      rights to use, copy, modify, merge, publish, distribute, sublicense,
      and/or sell copies of the Software, and to permit persons to whom the
      Software is furnished to do so, subject to the following conditions:
      The above copyright notice and this permission notice shall be
      included in all copies or substantial portions of the Software.
   B. Public domain (www.unlicense.org): this is free and unencumbered
      software released into the public domain; anyone is free to copy,
      modify, publish, use, compile, sell, or distribute it, for any
      purpose, by any means.
   THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS
   OR IMPLIED. IN NO EVENT SHALL THE AUTHORS BE LIABLE FOR ANY CLAIM,
   DAMAGES OR OTHER LIABILITY ARISING FROM THE SOFTWARE OR ITS USE. */
