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

   CONTENTS   (search for the marker; the implementation in the order the data flows)
       >>doc-reference >>doc-defaults >>doc-threads >>doc-memory >>doc-errors
       >>api-errors >>api-memory >>api-grids >>api-scene >>api-view >>api-tf
       >>api-image >>api-render
       >>impl-config >>impl-util >>impl-scene    utilities, the data model
       >>impl-polygons >>impl-grids >>impl-kdtree ingestion (at scene creation)
       >>impl-frame                               the render's state and the driver
       >>impl-view >>impl-cull >>impl-ybuckets >>impl-yactives >>impl-xactives
       >>impl-pixel                               the render, step by step
       >>impl-threads                             the workers
       >>impl-tf >>impl-rules >>impl-transforms >>impl-models >>impl-preview
                                                  the extensions, behind small seams
       >>impl-api >>license

   DVR DOES NOT
       open windows, use a GPU, keep global state, print, exit or abort, copy your arrays, or
       create threads unless asked (>>doc-threads). It reads no file: the readers (Plot3D, VTK,
       OFF, UGRID) are in tools/dvr_io.h.

   BUILD SWITCHES   (#define before including; "impl" = in the DVR_IMPLEMENTATION file)
       DVR_STATIC        impl: all functions static (a private copy per file)
       DVR_NO_THREADS    impl: no <pthread.h>; every render runs on the calling thread
       DVR_NO_STDIO      tools/dvr_io.h leaves out its file functions (dvr.h reads no file)
       DVR_MALLOC(n), DVR_FREE(p)   impl: what a zero dvr_allocator uses; both or neither
       DVR_PNG           impl: dvr_image_write_png writes files, with a private (static) copy of
                         stb_image_write.h, which must be on the include path (Debian: libstb-dev,
                         -isystem /usr/include/stb; DVR_STB_IMAGE_WRITE "path" names another)

   CONCEPTS   (in the order the algorithm meets them)
       grid         cells with a scalar at every vertex: curvilinear or rectilinear (a lattice, i
                    fastest, as Plot3D), unstructured, polyhedral, or a surface of triangles
                    (>>api-grids). A hole: a cell with an IBLANK 0 vertex or a non-finite coordinate
                    or scalar. A scene holds any number of grids of any kinds, intersecting or not.
       polygon      a triangle: half of a cell face. A quadrilateral face of a structured grid is
                    split along the diagonal from its (0,0) to its (1,1) corner in its own index
                    directions (of an unstructured grid, through its smallest point index), so
                    the two cells that share a face share its triangles.
       polygon ID   a 64-bit integer: the grid index in the top 16 bits, then, for structured
                    grids, (vertex*3 + direction)*2 + half, vertex = i + ni*(j + nj*k) the face's
                    lowest corner and direction the axis it is perpendicular to; for the others
                    the index of a stored triangle. Nothing per structured polygon is stored.
       boundary     a face with a drawable cell on one side only. Crossing it, a sight line enters
                    or leaves the grid, by the geometry of the cell behind it (no handedness flag).
       view         everything that maps world to screen (dvr_view, >>api-view).
       restrict box an axis-aligned world box; only the volume inside is drawn. Its 12 triangles are
                    polygons: on a sight line the first starts compositing, the second stops it.
       Vbb          the scene's bounds clipped to the restrict box; its centre goes to screen-z 0
                    (or the view box's, when one frames the view: dvr_view.view_box).
       k-d tree     built over the interior polygons, each at the smallest node that wholly
                    contains it, all IDs in one array Tid in prefix order (>>impl-kdtree).
       nodal model  per node, a trilinear model over its region and its error (dvr_node_info).
       preview      a render that draws nodes of small enough error by their models (dvr_preview).
       transfer function   colour and extinction, piecewise linear in the scalar (>>api-tf).
       y-bucket     per scanline, the polygons whose lowest covered pixel centre lies on it.
       y-actives    the polygons covering a pixel centre on the current scanline.
       x-bucket     per pixel, the y-actives whose span on the scanline starts there.
       x-actives    the polygons covering the current pixel, front first.
       segment      the stretch of a sight line between two adjacent x-actives; its colour and
                    opacity come from the transfer function and its world length.
       image        float RGBA, premultiplied, rows bottom to top.

   ALGORITHM   (paper Figure 1; each step names its marker)
       0. scene creation: the grids checked, the unique faces of unstructured and polyhedral
          grids, the k-d tree, the nodal models       >>impl-grids >>impl-polygons >>impl-kdtree
       1. world -> screen for every vertex, eqs. (1)-(2)                            >>impl-view
       2. the possibly-visible polygons (§5.2; a preview: model boxes for some subtrees) into
          y-buckets by a two-pass counting sort                     >>impl-cull >>impl-ybuckets
       3. a band of scanlines starts with the y-actives of the rows below it
       4. for each scanline of the band, bottom to top:
          a. y-actives: drop the finished, set up the new                       >>impl-yactives
          b. x-buckets from the spans of the y-actives                          >>impl-xactives
          c. the x-actives start empty
          d. for each pixel, left to right: the x-actives updated and kept in screen-z order;
             segments composited front to back, lengths by eqs. (3)-(4) >>impl-xactives >>impl-pixel
       The driver, dvr__scan, and the loop nest of 3 and 4, dvr__band_scan, are at >>impl-frame.

   PIXELS AND THE FILL RULE
       Pixel (x, y) has its centre at (x + 0.5, y + 0.5) in screen pixels, y up. A triangle
       covers a centre when the centre lies in its closed interior, except that a centre on an
       edge or vertex belongs only to the triangle that contains the points just to its right
       (and, on a horizontal edge, just above): a centre on a shared edge is counted once.

   REFERENCE   >>doc-reference   (the declarations below say more)
       dvr_scene_create(desc, &scene, &err)  reads the grid descriptions (it copies the structs, not
           the arrays: those must outlive the scene), checks every size, index and value, finds the
           unique faces; the k-d tree and the nodal models wait for the first render that uses them
           (or DVR_HIERARCHY_AT_CREATE). Refuses NULLs, bad kinds and types, sizes that overflow,
           out-of-range indices, non-manifold meshes, a polyhedral cell_count its faces cannot give
           a face each, a scene with no finite vertex. Writes *scene only on success.
       dvr_scene_build_hierarchy(scene, &err)  builds the tree and the models now, if not built.
       dvr_scene_update_scalars(scene, grid, scalar, &err), dvr_scene_update_points(scene, grid, x,
           y, z, &err)  in situ: a grid's new values or positions (same layout; NULL: the same
           array, new contents). Renders after them equal renders of a scene created anew from
           the same arrays, bit for bit. Refuse what dvr_scene_create does, a grid index out of
           range, scalars for a surface; on any error the scene is as it was.
       dvr_scene_destroy(scene)  frees everything (NULL is fine).
       dvr_scene_get_info(scene, &info)  bounds, scalar range, counts, bytes.
       dvr_scene_visit_nodes(scene, fn, user)  every k-d tree node with its region and model, in
           prefix order, until fn returns nonzero.
       dvr_tf_default(scene, out)  a transfer function over the scene's range.
       dvr_tf_colormap(name, lo, hi, tau_lo, tau_hi, out, &count, &err)  a named colour map over a
           fixed range (frames of a time series share it); refuses an unknown name, lo >= hi.
       dvr_tf_parse(text, length, points, capacity, &count, &err)  the text format; refuses, naming
           the line, a line that is not 5 numbers, a negative colour or tau, a decreasing value.
       dvr_parse_number(s, &end)  a decimal number, whatever the locale.
       dvr_render(scene, desc, &image, &stats, &err)  overwrites the image (width x height x 4
           floats); refuses what dvr_render_desc_resolve does, and an image side outside
           1 .. DVR_MAX_IMAGE_SIZE; DVR_ERROR_CANCELLED when the progress callback asks (the image
           then holds what was done).
       dvr_render_desc_resolve(scene, desc, &out, &err)  the description with every default filled
           in, checked: refuses a non-finite view, a restrict box that misses the scene, an eye
           inside the volume, unknown enums, a bad transfer function, epsilon >= 1, too many
           threads, a preview on a scene without models.
       dvr_image_to_rgba8(image, background, out)  8-bit, top row first.
       dvr_image_write_png(image, background, path, &err)  a PNG file (with DVR_PNG).
       dvr_result_string(code)  a short text for a code.

   DEFAULTS   >>doc-defaults   (a zero field means this; dvr_render_desc_resolve shows them)
       dvr_scene_desc     kdtree_leaf_size 128 polygons (< 0: no tree); hierarchy on demand;
                          allocator malloc/free
       dvr_view           scale 1 (the Vbb's diagonal spans the image height); eye_distance twice
                          the Vbb's diagonal; perspective; the stable transform; no restrict box;
                          no view box (the Vbb frames the view)
       dvr_render_desc    segment_rule exact; transparency_epsilon 1/1024 (< 0: never stop
                          early); thread_count 1 (no thread is created); no culling limit;
                          preview off; preview_measure scalar; preview_box_pixels 512

   THREADS   >>doc-threads
       dvr.h keeps no mutable global or static state. A scene changes only in the update
       functions (dvr_scene_update_*: never while a render or another call uses it) and, for its
       k-d tree and nodal models, which are built on demand, under the scene's lock: any number of
       threads may render it at once, each with its own image and description. With
       DVR_NO_THREADS there is no lock: renders of one scene from several threads then need
       DVR_HIERARCHY_AT_CREATE or dvr_scene_build_hierarchy first. A render with thread_count
       n > 1 runs n workers, the calling thread being one of them, and joins them before it
       returns; workers never allocate (every buffer is sized first), so an allocator need not be
       thread-safe; the progress callback runs on the calling thread. Images do not depend on the
       thread count.

   MEMORY   >>doc-memory
       Every allocation goes through the scene's dvr_allocator (DVR_MALLOC / DVR_FREE when zero),
       the render's too. The scene keeps the grid structs (not the arrays), per structured grid a
       bit per cell if it has holes, per unstructured grid its unique triangles (12 bytes) and a
       boundary bit, the k-d tree (8 bytes a polygon in Tid, 16 a node) and the models (44 bytes a
       node), once built: dvr_scene_info.bytes. While they are built: 8 bytes a polygon of keys;
       24 bytes a data vertex, about 280 bytes a node and, per worker, 168 bytes a node.
       A render allocates the per-vertex screen positions (12 bytes a vertex), the y-buckets (12
       bytes a polygon in view) and per worker the scanline buffers: dvr_render_stats.peak_bytes.
       All of it is freed before dvr_render returns.

   ERRORS   >>doc-errors
       Every function that can fail returns a dvr_result and fills the caller's dvr_error (which
       may be NULL) with the code and a one-line message that names what was expected and what
       was found. On failure the out pointers are left NULL (or a count 0). Nothing aborts.

   REFERENCES
       J. Wilhelms, A. Van Gelder, P. Tarantino, J. Gibbs: Hierarchical and Parallelizable Direct
       Volume Rendering for Irregular and Multiple Grids. IEEE Visualization 1996 ("paper" below).
       N. Max: Optical models for direct volume rendering. IEEE TVCG 1995.
       P. Williams, N. Max: A volume density optical model. VolVis 1992.
       K. Moreland, E. Angel: A fast high accuracy volume renderer for unstructured data.
       VolVis 2004.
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

/* Limits a caller may need. */
#define DVR_MAX_GRIDS 65535          /* grids in a scene */
#define DVR_MAX_IMAGE_SIZE 32768     /* pixels along each side of an image */
#define DVR_MAX_THREADS 256          /* dvr_render_desc.thread_count */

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

/* A short text for a code: "ok", "out of memory", ... */
DVR_API const char *dvr_result_string(dvr_result r);

/* ---- >>api-memory ------------------------------------------------------ */
/* Zero: DVR_MALLOC / DVR_FREE (malloc, free). Set both or neither. The scene keeps a copy, so
   dvr_scene_destroy needs no allocator. */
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
    DVR_GRID_RECTILINEAR,      /* x: ni, y: nj, z: nk axis values (monotonic); scalar: ni*nj*nk, i fastest */
    DVR_GRID_UNSTRUCTURED,     /* points and cells: tetrahedra, hexahedra, wedges, pyramids */
    DVR_GRID_POLYHEDRAL,       /* points, polygonal faces, owner and neighbour cells (OpenFOAM's) */
    DVR_GRID_SURFACE           /* triangles of one RGBA colour, drawn among the volume */
} dvr_grid_kind;

typedef enum dvr_cell_type {   /* VTK's numbers and vertex orders */
    DVR_CELL_TETRA = 10,       /* 4 points */
    DVR_CELL_HEXAHEDRON = 12,  /* 8: bottom 0-3, top 4-7, 4 above 0 */
    DVR_CELL_WEDGE = 13,       /* 6: triangles 0-1-2 and 3-4-5, 3 above 0 */
    DVR_CELL_PYRAMID = 14      /* 5: base 0-3, apex 4 */
} dvr_cell_type;

typedef enum dvr_index_type {
    DVR_INDEX_INT32 = 0,
    DVR_INDEX_INT64
} dvr_index_type;

/* A grid points at the caller's arrays; nothing is copied, so the arrays must outlive every scene
   made from them. Fill the fields of its kind and leave the others zero. */
typedef struct dvr_grid {
    dvr_grid_kind kind;
    dvr_type type;               /* of x, y, z and scalar */
    /* CURVILINEAR, RECTILINEAR */
    int ni, nj, nk;              /* vertices per direction, each >= 2 */
    const void *x, *y, *z;       /* every kind */
    const void *scalar;          /* one value per vertex (not for SURFACE) */
    const int *iblank;           /* optional, ni*nj*nk; NULL: no holes. A cell with any vertex 0 is a hole. */
    int array_dims[3];           /* optional: the arrays hold a larger lattice, array_dims[0] x [1] x [2]
                                    vertices (a block with ghost layers, a Fortran array's parent), and
                                    the grid is the window from array_first; so for x, y, z (rectilinear:
                                    axes of array_dims[a] values), scalar and iblank alike. 0: the
                                    arrays hold just the grid */
    int array_first[3];          /* with array_dims: the window's first vertex, 0-based */
    /* UNSTRUCTURED, POLYHEDRAL, SURFACE */
    size_t point_count;          /* x, y, z (and scalar) hold point_count values */
    dvr_index_type index_type;   /* of cells, face_*, owner, neighbour, triangles */
    size_t cell_count;           /* UNSTRUCTURED, POLYHEDRAL (at most face_count + internal_face_count:
                                    every cell needs a face) */
    const void *cells;           /* UNSTRUCTURED: point indices, cell after cell (per its type) */
    const unsigned char *cell_types; /* UNSTRUCTURED: DVR_CELL_* per cell; NULL: all tetrahedra */
    int scalar_on_cells;         /* UNSTRUCTURED, POLYHEDRAL: scalar holds one value per cell
                                    (finite-volume data); each point gets the mean of the cells that use it */
    size_t face_count;           /* POLYHEDRAL */
    const void *face_offsets;    /* face_count + 1 entries: face f's points are face_points[face_offsets[f]
                                    .. face_offsets[f+1]) */
    const void *face_points;
    const void *owner;           /* face_count cells */
    const void *neighbour;       /* a cell per interior face: the first internal_face_count faces */
    size_t internal_face_count;
    size_t triangle_count;       /* SURFACE */
    const void *triangles;       /* 3 point indices per triangle */
    float color[4];              /* SURFACE: RGBA, each in [0, 1]; alpha 1 ends the sight line */
} dvr_grid;

/* ---- >>api-scene ------------------------------------------------------- */
/* When a scene builds its k-d tree and nodal models (>>doc-threads). */
typedef enum dvr_hierarchy {
    DVR_HIERARCHY_ON_DEMAND = 0,   /* the tree by the first render that can cull with it (a preview,
                                      a restrict box, or 40% or more of the scene's screen rectangle
                                      off the image) or by dvr_scene_visit_nodes; the models by the
                                      first preview */
    DVR_HIERARCHY_AT_CREATE        /* both by dvr_scene_create */
} dvr_hierarchy;

typedef struct dvr_scene_desc {
    const dvr_grid *grids;       /* copied (the structs, not the arrays) */
    size_t grid_count;           /* 1 .. DVR_MAX_GRIDS */
    dvr_allocator allocator;     /* zero: malloc/free */
    int kdtree_leaf_size;        /* k-d tree: a node with fewer polygons is a leaf; 0: 128; < 0: no tree
                                    (saves 4 bytes a face; nothing is culled, no preview). The
                                    tree's polygons are cell faces: a structured grid's face counts
                                    once (its two triangles go together), other faces are triangles */
    int no_models;               /* 1: no nodal models, so no previews (saves their build time) */
    dvr_hierarchy hierarchy;     /* when the tree and the models are built; 0: on demand */
    int thread_count;            /* workers that build them at creation or in dvr_scene_build_hierarchy
                                    (1 .. DVR_MAX_THREADS; 0: 1); a render that builds them uses its own */
} dvr_scene_desc;

typedef struct dvr_scene dvr_scene;    /* opaque, immutable but for the update functions */

typedef struct dvr_scene_info {
    double bounds[6];            /* xmin, ymin, zmin, xmax, ymax, zmax (finite points) */
    double scalar_range[2];      /* over finite values of cells that are drawn */
    uint64_t vertex_count;
    uint64_t cell_count;
    uint64_t hole_cell_count;    /* IBLANK holes */
    uint64_t invalid_cell_count; /* cells skipped for a NaN or Inf */
    uint64_t polygon_count;      /* triangles the renderer considers */
    uint64_t kdtree_nodes;       /* 0: the scene has no k-d tree (not yet, with DVR_HIERARCHY_ON_DEMAND) */
    uint64_t kdtree_polygons;    /* polygons (faces, as kdtree_leaf_size counts them) in the tree; the
                                    rest (boundary) are never culled */
    size_t kdtree_bytes;         /* Tid, nodes and the boundary list */
    size_t models_bytes;         /* the nodal models (8 corner values and an error per node); 0: none */
    double model_error_max;      /* the largest node error (scalar units) */
    double seconds_kdtree;       /* building the tree */
    double seconds_models;       /* building the nodal models */
    size_t bytes;                /* what the scene allocated */
} dvr_scene_info;

/* Create, destroy, inspect (>>doc-reference). */
DVR_API dvr_result dvr_scene_create(const dvr_scene_desc *desc, dvr_scene **out_scene,
                                    dvr_error *err);
DVR_API void dvr_scene_destroy(dvr_scene *scene);
DVR_API void dvr_scene_get_info(const dvr_scene *scene, dvr_scene_info *out_info);

/* Builds now what the scene's description asks for and is not built yet: the k-d tree (unless
   kdtree_leaf_size < 0) and its nodal models (unless no_models). When this fails (out of memory),
   the scene stays usable: renders that need no tree still work. Safe from any thread. */
DVR_API dvr_result dvr_scene_build_hierarchy(const dvr_scene *scene, dvr_error *err);

/* In situ, every few steps of a simulation: grid `grid` (0-based) now reads its scalars from
   `scalar` (same type and layout; NULL: the same array, new contents). The scene recomputes what
   depends on them: the scalar range, the cells a non-finite value leaves out, cell-to-point means;
   the models, and the tree if the drawn cells changed, are built again when next needed (by a
   render that uses them, or dvr_scene_build_hierarchy after the last update of a time step).
   Every render after it equals, bit for bit, the render of a scene created anew from the same
   arrays. Errors as dvr_scene_create's, and
   a grid out of range or a surface (no scalars); on any error the scene is exactly as it was. Not
   concurrent with renders or other calls on the same scene. */
DVR_API dvr_result dvr_scene_update_scalars(dvr_scene *scene, size_t grid, const void *scalar,
                                            dvr_error *err);

/* The same for new positions of grid `grid`: same topology, same layout (a NULL keeps that array,
   with new contents); the tree and the models are built again when next needed. */
DVR_API dvr_result dvr_scene_update_points(dvr_scene *scene, size_t grid, const void *x,
                                           const void *y, const void *z, dvr_error *err);

/* One k-d tree node with its nodal model (paper §5.3), for inspection. The model is trilinear over
   the node's region: corner c (bit 0: x max, bit 1: y max, bit 2: z max) has value corner[c]; the
   error is the largest |model - data| over the data vertices in the region (L-infinity, scalar
   units; >>impl-models says why this norm). */
typedef struct dvr_node_info {
    size_t index;                /* in prefix order; 0 is the root */
    int depth;                   /* the root is 0; the split axis is depth % 3 */
    double region[6];            /* xmin, ymin, zmin, xmax, ymax, zmax */
    uint64_t polygons;           /* in its subtree (faces, as kdtree_leaf_size counts them) */
    int is_leaf;
    int has_model;               /* 0: the scene was built with no_models */
    float corner[8];
    double error;
    double data_min, data_max;   /* of the data vertices in the region (min > max: none) */
} dvr_node_info;

/* Calls fn for every node in prefix order until it returns nonzero; builds the tree and models first
   if they are not built (nothing is visited if that fails). */
DVR_API void dvr_scene_visit_nodes(const dvr_scene *scene, int (*fn)(const dvr_node_info *node, void *user),
                                   void *user);

/* ---- >>api-view -------------------------------------------------------- */
typedef enum dvr_projection {
    DVR_PROJECTION_PERSPECTIVE = 0,   /* paper §6, eqs. (1)-(4) */
    DVR_PROJECTION_ORTHOGRAPHIC
} dvr_projection;

/* How screen coordinates are computed and kept. DVR_TRANSFORM_STABLE (the default) is paper §6:
   the Vbb's centre goes to screen-z 0, and the y-actives are set up in double from the world
   coordinates. The other two measure what that buys: DVR_TRANSFORM_STABLE_FLOAT keeps the stable
   screen coordinates as floats all the way (as the paper did); DVR_TRANSFORM_STANDARD is the
   textbook transform (Foley et al.), eye at the origin, screen depth proportional to 1/depth, in
   float: depths then cluster far from 0 and lose their low bits. Orthographic views ignore it. */
typedef enum dvr_transform {
    DVR_TRANSFORM_STABLE = 0,
    DVR_TRANSFORM_STABLE_FLOAT,
    DVR_TRANSFORM_STANDARD
} dvr_transform;

/* World to screen (paper §6): the Vbb's centre moved to the origin, rotated (right-handed) about X,
   then Y, then Z, the eye placed at (0, 0, eye_distance) looking down -z, the translation applied,
   and the result scaled so that at scale 1 the Vbb's diagonal spans the image height on the plane
   through the Vbb's centre. Every field's zero is its default. */
typedef struct dvr_view {
    double rotate[3];            /* degrees about X, Y, Z, applied in that order */
    double scale;                /* 0: 1 */
    double translate[3];         /* world units, after rotation; translate[2] <= 0.95*eye_distance -
                                    d/2 (d: the Vbb diagonal) keeps the Vbb in front of the eye */
    double eye_distance;         /* e_o, world units from the eye to the Vbb's centre; 0: 2*d. Ignored by
                                    orthographic. */
    dvr_projection projection;
    dvr_transform transform;     /* for comparisons: DVR_TRANSFORM_STANDARD */
    int has_restrict_box;
    double restrict_box[6];      /* xmin, ymin, zmin, xmax, ymax, zmax (world) */
    int has_view_box;            /* 1: the view is framed on view_box (its centre and diagonal) instead
                                    of the Vbb, so that renders of parts of a scene line up (sort-last
                                    rendering: tools/dvr_mpi.h) */
    double view_box[6];
} dvr_view;

/* ---- >>api-tf ---------------------------------------------------------- */
/* Transfer function: piecewise linear in the scalar, constant outside the first and last control
   points. r, g, b in [0, 1] are the colour emitted per unit of opacity (the particle model: a
   segment of length L with constant tau has alpha = 1 - exp(-tau*L) and premultiplied colour
   rgb*alpha); tau >= 0 is the extinction per world unit. */
typedef struct dvr_tf_point {
    double value, r, g, b, tau;
} dvr_tf_point;

typedef struct dvr_transfer_function {
    const dvr_tf_point *points;  /* values non-decreasing; a repeated value makes a step */
    size_t point_count;          /* >= 1 */
} dvr_transfer_function;

#define DVR_TF_DEFAULT_POINT_COUNT 16

/* The built-in transfer function, made from the scene's own values so that its structure shows.
   A histogram of the drawn vertices' scalars (256 bins over the scalar range, each vertex weighted
   by the volume about it; at most about 2^18 samples) gives the dominant value, such as a free
   stream: its fullest bin. The bins about it holding at least half as much are the clear band:
   tau = 0 there, so what fills most of the space does not hide the rest. Away from the band, tau
   grows as the square root of the distance, to tau_top at either end of the range; tau_top makes
   the volume's mean optical depth over half the scene's diagonal 1.75, so the opacity follows the
   scene's size and how much of it departs. The colour is viridis by value, spread over the 1st to
   the 99th percentile of the volume outside the band. 16 points (lo, hi, the band's edges, the
   mode, 11 even steps of the colours), deterministic; one pass over the samples. No scene (NULL):
   the same rule on [0, 1] with no values, a ramp from 0. */
DVR_API void dvr_tf_default(const dvr_scene *scene, dvr_tf_point out[DVR_TF_DEFAULT_POINT_COUNT]);

#define DVR_TF_COLORMAP_MAX_POINTS 32

/* A transfer function from a named colour map over the fixed range [lo, hi], so that the frames of
   a time series share their colours: "viridis", "magma", "inferno", "plasma" (van der Walt and
   Smith, 2015), "cividis" (Nunez, Anderton and Renslow, 2018) or "cool-to-warm" (Moreland, 2009).
   The colours are the published tables within half an 8-bit step; the extinction ramps linearly
   from tau_lo at lo to tau_hi at hi (per world unit). Writes *out_count points. */
DVR_API dvr_result dvr_tf_colormap(const char *name, double lo, double hi, double tau_lo,
                                   double tau_hi, dvr_tf_point out[DVR_TF_COLORMAP_MAX_POINTS],
                                   size_t *out_count, dvr_error *err);

/* Parses the text format: '#' starts a comment to the end of the line; every other non-blank line
   is one control point "value r g b tau" (numbers as dvr_parse_number reads them). Writes at most
   `capacity` points and sets *out_count to how many the text holds (capacity 0 counts). */
DVR_API dvr_result dvr_tf_parse(const char *text, size_t length, dvr_tf_point *points,
                                size_t capacity, size_t *out_count, dvr_error *err);

/* Reads one decimal number at s: an optional sign, digits with an optional '.' among or after
   them, an optional exponent (e or E, an optional sign, digits). The value is strtod's in the "C"
   locale, correctly rounded, whatever LC_NUMERIC says (a comma-decimal locale still reads "0.25").
   Sets *end (if not NULL) just past the number and returns its value; with no number at s, *end = s
   and 0 is returned. Beyond double's range: +-HUGE_VAL or 0, as strtod. No leading space,
   hexadecimal, "inf" or "nan". */
DVR_API double dvr_parse_number(const char *s, const char **end);

/* ---- >>api-image ------------------------------------------------------- */
typedef struct dvr_image {
    int width, height;           /* 1 .. DVR_MAX_IMAGE_SIZE each */
    float *rgba;                 /* width*height*4 floats, premultiplied, bottom row first */
} dvr_image;

/* 8-bit RGBA, top row first (as image files want): the image over an opaque background colour
   (0..1 each); alpha 255. */
DVR_API void dvr_image_to_rgba8(const dvr_image *image, const float background[3],
                                unsigned char *out);

/* The image as an 8-bit RGBA PNG file, dvr_image_to_rgba8's pixels (background NULL: black).
   Where the implementation was compiled without DVR_PNG: DVR_ERROR_UNSUPPORTED. */
DVR_API dvr_result dvr_image_write_png(const dvr_image *image, const float background[3],
                                       const char *path, dvr_error *err);

/* ---- >>api-render ------------------------------------------------------ */
typedef enum dvr_segment_rule {
    DVR_SEGMENT_RULE_DEFAULT = 0,  /* = DVR_SEGMENT_RULE_EXACT: accurate to rounding for every transfer
                                      function, at about 1.5 times the average rule's time (make chart) */
    DVR_SEGMENT_RULE_AVERAGE,      /* paper §3.4: the transfer function at the mean of the two end values */
    DVR_SEGMENT_RULE_EXACT,        /* the emission-absorption integral of the segment, the scalar linear
                                      along it, the transfer function piecewise linear: split at its
                                      control points, each piece in closed form (Williams & Max 1992;
                                      Moreland & Angel 2004) */
    DVR_SEGMENT_RULE_TABLE         /* the same with Psi from a table that does not depend on the transfer
                                      function (partial pre-integration) */
} dvr_segment_rule;

/* Previews (paper §5.3 and beyond): the k-d tree is traversed from the root; a node whose measure
   (preview_measure) is below the acceptable error is drawn as one box with its trilinear model
   (split on the fly into boxes of about preview_box_pixels on screen) instead of its polygons, and
   its subtree is not visited. Sight lines composite boxes and polygons in one depth order, so the
   nodes need no visibility sort. >>impl-preview: how the two kinds of region meet without cracks or
   double counting, and stay continuous. */
typedef enum dvr_preview {
    DVR_PREVIEW_OFF = 0,           /* the full render */
    DVR_PREVIEW_MIXED,             /* nodes within the error drawn by their model, the rest in full detail
                                      with their polygons: at error 0 this is the full render */
    DVR_PREVIEW_MODELS             /* the paper's preview: traversal also stops at the leaves, so every
                                      region with a node is drawn by a model */
} dvr_preview;

/* What preview_error measures. */
typedef enum dvr_preview_measure {
    DVR_PREVIEW_SCALAR = 0,        /* a node's model error, as a fraction of the scene's scalar range */
    DVR_PREVIEW_OPTICAL            /* the error times the steepest slope of the transfer function
                                      over the node's values (extinction, plus colour times
                                      extinction) times the node's diagonal: to first order, a bound
                                      on the change of optical depth and colour along any sight line
                                      through the node; one whose values all map to zero extinction
                                      is always modelled */
} dvr_preview_measure;

typedef struct dvr_render_desc {
    dvr_view view;
    dvr_transfer_function tf;
    dvr_segment_rule segment_rule;
    int no_culling;                /* 1: ignore the scene's k-d tree (the image is the same); 2: use
                                      its list even when it culls little, and keep a mixed preview
                                      on its own path even at error 0 or when it models no node
                                      (tests compare it with the full render it then equals) */
    double transparency_epsilon;   /* a pixel stops once its remaining transparency is below this;
                                      0: 1/1024 (under a quarter of an 8-bit step); < 0: never */
    int thread_count;              /* workers, the calling thread included; 0 or 1: no thread is created
                                      (see >>impl-threads) */
    /* Optional: called on the calling thread with the fraction done (0..1) every few scanlines and
       once at the end; a nonzero return stops the render with DVR_ERROR_CANCELLED. */
    int (*progress)(double fraction_done, void *user);
    void *progress_user;
    dvr_preview preview;
    double preview_error;          /* >= 0: a node is drawn by its model when its measure is below
                                      this (by default: its model error over the scalar range) */
    int preview_box_pixels;        /* a model box wider or taller on screen is split in 8; 0: 512 */
    dvr_preview_measure preview_measure;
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
    double seconds_hierarchy;      /* building the scene's tree or models, when this render did (on demand;
                                      not in seconds_total) */
    size_t peak_bytes;             /* the most the render had allocated at once */
    size_t bytes_vertices;         /* of those: the transformed vertices */
    size_t bytes_ybuckets;         /*           the y-buckets */
    size_t bytes_scanlines;        /*           the scanline buffers of all workers */
    int threads;                   /* workers used */
    uint64_t nodes_modelled;       /* previews: nodes drawn by their model (those outside the visible box
                                      draw no box) */
    uint64_t model_boxes;          /*           boxes drawn for them (after splitting) */
    uint64_t model_lookups;        /*           point locations in the tree */
} dvr_render_stats;

/* Renders the scene into image (overwriting it). stats may be NULL. */
DVR_API dvr_result dvr_render(const dvr_scene *scene, const dvr_render_desc *desc,
                              dvr_image *image, dvr_render_stats *stats, dvr_error *err);

/* The description as dvr_render uses it: every field checked against the scene (the same errors as
   dvr_render), every zero field replaced by its default (>>doc-defaults; the eye distance in world
   units); a mixed preview at error 0 becomes DVR_PREVIEW_OFF. Resolving twice changes nothing. */
DVR_API dvr_result dvr_render_desc_resolve(const dvr_scene *scene, const dvr_render_desc *desc,
                                           dvr_render_desc *out, dvr_error *err);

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
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifndef DVR_NO_THREADS
#include <pthread.h>
#endif
#ifdef DVR_PNG                    /* dvr_image_write_png's encoder, a private copy */
#ifndef DVR_STB_IMAGE_WRITE
#define DVR_STB_IMAGE_WRITE "stb_image_write.h"
#endif
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include DVR_STB_IMAGE_WRITE
#endif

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
/* Fills err (if any) and returns code: every error path is one call. */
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

/* Runs fn(ctx, 0) .. fn(ctx, n - 1) at once, on n - 1 new threads and the calling thread, and
   returns when all are done; a share whose thread cannot be created runs on the calling thread. */
typedef struct dvr__share { void (*fn)(void *, int); void *ctx; int index; } dvr__share;

#ifndef DVR_NO_THREADS
static void *dvr__share_main(void *arg)
{
    dvr__share *s = (dvr__share *)arg;
    s->fn(s->ctx, s->index);
    return NULL;
}
#endif

static void dvr__parallel(int n, void (*fn)(void *ctx, int index), void *ctx)
{
#ifndef DVR_NO_THREADS
    if (n > 1) {
        pthread_t th[DVR_MAX_THREADS];
        dvr__share share[DVR_MAX_THREADS];
        int made[DVR_MAX_THREADS];
        for (int t = 1; t < n; t++) {
            share[t] = (dvr__share){ fn, ctx, t };
            made[t] = pthread_create(&th[t], NULL, dvr__share_main, &share[t]) == 0;
        }
        fn(ctx, 0);
        for (int t = 1; t < n; t++) {
            if (made[t]) pthread_join(th[t], NULL);
            else fn(ctx, t);
        }
        return;
    }
#endif
    for (int t = 0; t < n; t++) fn(ctx, t);
}

/* ---- >>impl-scene ------------------------------------------------------ */
/* The internal data model. A scene is the caller's grid structs plus what is cheap to derive once
   and needed by every render: bounds, scalar range, one bit per cell "do not draw" (only for grids
   with holes), the unique triangles of unstructured grids, and the hierarchy. No structured polygon
   is stored: they are enumerated from the lattice, and an ID is decoded back into its vertices. A
   render owns a dvr__frame (>>impl-frame). */

#define DVR__GRID_SHIFT 48
#define DVR__BOX_TRIANGLES 12     /* a box (restrict or model): 6 faces, 2 triangles each */
#define DVR__LOCAL_MASK ((UINT64_C(1) << DVR__GRID_SHIFT) - 1)

typedef struct dvr__grid {
    dvr_grid g;
    size_t vertex_offset;        /* first vertex in the frame's screen array */
    size_t vertex_count;
    size_t cell_count;
    unsigned char *bad_cell;     /* structured: 1 bit per cell (hole or invalid); NULL: none */
    /* UNSTRUCTURED, POLYHEDRAL: the unique triangles, found once (the expensive part,
       >>impl-polygons); a boundary triangle is counter-clockwise seen from outside its grid. */
    uint32_t *tri;               /* 3 point indices per triangle */
    unsigned char *tri_boundary; /* 1 bit per triangle */
    size_t tri_count;
    double *point_scalar;        /* scalar_on_cells: the per-point means */
    dvr_scene_info part;         /* this grid's share of the scene's info (dvr__scene_sum) */
    size_t nonfinite_points;     /* vertices with a non-finite coordinate */
    uint32_t entry_offset;       /* its faces' first entry number in the k-d tree (dvr__entry_grid) */
} dvr__grid;

static int dvr__is_structured(const dvr_grid *g)
{
    return g->kind == DVR_GRID_CURVILINEAR || g->kind == DVR_GRID_RECTILINEAR;
}

/* A k-d tree node (>>impl-kdtree); nodes are in prefix order, so a left child is the next node. */
typedef struct dvr__node {
    uint64_t begin;              /* offset in Tid of this node's own polygons */
    uint32_t right;              /* index of the right child; 0: none */
    uint32_t has_left;           /* 1: the left child is the next node */
} dvr__node;

struct dvr_scene {
    dvr_allocator allocator;
    size_t grid_count;
    dvr__grid *grids;
    size_t vertex_count;         /* all grids */
    dvr_scene_info info;
    /* k-d tree (>>impl-kdtree) */
    uint32_t *tid;               /* interior polygons (entry numbers, dvr__entry_grid), in prefix order of the tree */
    size_t tid_count;
    dvr__node *nodes;
    size_t node_count;
    uint32_t *always;            /* boundary polygons and surface triangles: never culled by the tree */
    size_t always_count;
    float *model;                /* the nodal models, DVR__MODEL_FLOATS a node; NULL: none */
    double max_cell;             /* the longest cell diagonal of any grid, once max_cell_known */
    /* what is built on demand (>>impl-api); the flags are read and written under the lock */
    int leaf;                    /* the tree's leaf size; < 0: no tree */
    int no_models;
    int tree_built, models_built, max_cell_known;
    int threads;                 /* workers for building them at creation or by dvr_scene_build_hierarchy */
#ifndef DVR_NO_THREADS
    pthread_mutex_t lock;
    int has_lock;
#endif
};

/* Where vertex v of a grid is in its arrays: v, or, for a structured grid that is a window of a
   larger lattice (array_dims; refused for the other kinds), the place of v = i + ni*(j + nj*k). */
static size_t dvr__grid_at(const dvr_grid *g, size_t v)
{
    if (!g->array_dims[0]) return v;
    size_t ni = (size_t)g->ni, nj = (size_t)g->nj, i = v % ni, j = v / ni % nj, k = v / (ni * nj);
    return (size_t)g->array_first[0] + i + (size_t)g->array_dims[0]
           * ((size_t)g->array_first[1] + j + (size_t)g->array_dims[1] * ((size_t)g->array_first[2] + k));
}

/* The world position of vertex v of a grid (structured: v = i + ni*(j + nj*k)). */
static void dvr__grid_point(const dvr_grid *g, size_t v, double p[3])
{
    if (g->kind == DVR_GRID_RECTILINEAR) {
        size_t ni = (size_t)g->ni, nj = (size_t)g->nj;
        p[0] = dvr__read_real(g->x, g->type, (size_t)g->array_first[0] + v % ni);
        p[1] = dvr__read_real(g->y, g->type, (size_t)g->array_first[1] + v / ni % nj);
        p[2] = dvr__read_real(g->z, g->type, (size_t)g->array_first[2] + v / (ni * nj));
    } else {
        size_t m = dvr__grid_at(g, v);
        p[0] = dvr__read_real(g->x, g->type, m);
        p[1] = dvr__read_real(g->y, g->type, m);
        p[2] = dvr__read_real(g->z, g->type, m);
    }
}

/* The part of the scene's vertices [v0, v1) (numbered grid after grid) that is grid G's, as its
   own vertices [*lo, *hi); 0 if none is. */
static int dvr__grid_share(const dvr__grid *G, size_t v0, size_t v1, size_t *lo, size_t *hi)
{
    if (v1 <= G->vertex_offset || v0 >= G->vertex_offset + G->vertex_count) return 0;
    *lo = v0 > G->vertex_offset ? v0 - G->vertex_offset : 0;
    *hi = v1 - G->vertex_offset < G->vertex_count ? v1 - G->vertex_offset : G->vertex_count;
    return 1;
}

/* Corner c of box r (xmin, ymin, zmin, xmax, ymax, zmax): bit 0 of c is x max, bit 1 y, bit 2 z. */
static void dvr__box_corner(const double r[6], int c, double p[3])
{
    p[0] = r[(c & 1) ? 3 : 0];
    p[1] = r[(c & 2) ? 4 : 1];
    p[2] = r[(c & 4) ? 5 : 2];
}

static double dvr__grid_scalar(const dvr__grid *G, size_t v)
{
    if (G->point_scalar) return G->point_scalar[v];
    if (!G->g.scalar) return 0.0;
    return dvr__read_real(G->g.scalar, G->g.type, dvr__grid_at(&G->g, v));
}

static int64_t dvr__read_index(const void *array, dvr_index_type type, size_t i)
{
    return type == DVR_INDEX_INT64 ? ((const int64_t *)array)[i] : (int64_t)((const int32_t *)array)[i];
}

static int dvr__cell_is_bad(const dvr__grid *G, size_t c)
{
    return G->bad_cell && (G->bad_cell[c >> 3] >> (c & 7) & 1);
}

/* ---- >>impl-polygons --------------------------------------------------- */
/* Paper §3.1. Structured grids: the face perpendicular to axis a with lowest corner `base` spans
   the other two axes u < v: corners v00 = base, v10 = base + e_u, v11 = base + e_u + e_v, v01 =
   base + e_v; triangles (half 0, 1) (v00, v10, v11) and (v00, v11, v01). It lies between the cell
   below it in a (a-index base_a - 1) and the cell above (a-index base_a); it is drawn if either
   cell is drawable, and it is a boundary face if exactly one is.
   The restrict box is "grid" grid_count, local IDs 0..11; a preview's model box b (>>impl-preview)
   follows, local IDs 12 + 12 b .. 23 + 12 b, in the same corner order. */

typedef struct dvr__polygon {
    size_t v[3];                 /* vertex indices within the grid */
    int grid;
    int boundary;                /* 0 interior; else DVR__BOUNDARY_* */
    size_t opposite[4];          /* structured: its cell's opposite face, for the inside test */
} dvr__polygon;

enum {
    DVR__BOUNDARY_OPPOSITE = 1,  /* structured: the cell lies towards `opposite` */
    DVR__BOUNDARY_WOUND,         /* stored counter-clockwise seen from outside */
    DVR__BOUNDARY_BOX,           /* a restrict-box face: the box centre is inside */
    DVR__BOUNDARY_SURFACE        /* a surface triangle: no inside */
};

static const int dvr__axis_u[3] = { 1, 0, 0 };
static const int dvr__axis_v[3] = { 2, 2, 1 };

/* The lattice's strides: vertex (i, j, k) is i + s[1] j + s[2] k. */
static void dvr__strides(const dvr_grid *g, size_t s[3])
{
    s[0] = 1;
    s[1] = (size_t)g->ni;
    s[2] = (size_t)g->ni * (size_t)g->nj;
}

/* Which sides of the face (axis a, lowest corner base) have a drawable cell: bit 1 the one above,
   bit 0 the one below. Cells are numbered i + (ni-1) (j + (nj-1) k) by their lowest corner. */
static int dvr__face_sides(const dvr__grid *G, int a, size_t base)
{
    size_t ni = (size_t)G->g.ni, nj = (size_t)G->g.nj, n[3] = { ni, nj, (size_t)G->g.nk };
    size_t ijk[3] = { base % ni, base / ni % nj, base / (ni * nj) };
    size_t sc[3] = { 1, ni - 1, (ni - 1) * (nj - 1) }, c = ijk[0] + sc[1] * ijk[1] + sc[2] * ijk[2];
    int above = ijk[a] + 1 < n[a] && !dvr__cell_is_bad(G, c);
    return (above ? 2 : 0) | (ijk[a] > 0 && !dvr__cell_is_bad(G, c - sc[a]) ? 1 : 0);
}

static uint64_t dvr__polygon_id(int grid, size_t base, int a, int half)
{
    return ((uint64_t)grid << DVR__GRID_SHIFT) | ((((uint64_t)base * 3 + (uint64_t)a) << 1) | (uint64_t)half);
}

/* The three vertices of a triangle of a structured grid's face. */
static void dvr__face_triangle(const dvr_grid *g, size_t base, int a, int half, size_t v[3])
{
    size_t stride[3];
    dvr__strides(g, stride);
    size_t su = stride[dvr__axis_u[a]], sv = stride[dvr__axis_v[a]];
    v[0] = base;
    v[1] = half ? base + su + sv : base + su;
    v[2] = half ? base + sv : base + su + sv;
}

/* The restrict box: corner c has bit 0 = x max, bit 1 = y max, bit 2 = z max. Faces as corner
   quadruples, each split (q0,q1,q2), (q0,q2,q3). */
static const int dvr__box_quads[6][4] = {
    { 0, 2, 6, 4 }, { 1, 3, 7, 5 },   /* x min, x max */
    { 0, 1, 5, 4 }, { 2, 3, 7, 6 },   /* y min, y max */
    { 0, 1, 3, 2 }, { 4, 5, 7, 6 }    /* z min, z max */
};

/* Vertex k of stored or surface triangle t of a grid. */
static size_t dvr__tri_vertex(const dvr__grid *G, size_t t, int k)
{
    if (G->g.kind == DVR_GRID_SURFACE) return (size_t)dvr__read_index(G->g.triangles, G->g.index_type, 3 * t + (size_t)k);
    return G->tri[3 * t + (size_t)k];
}

/* Decodes a polygon ID: its vertices and what kind of boundary it is. */
static void dvr__polygon_decode(const dvr_scene *scene, uint64_t id, dvr__polygon *p)
{
    uint64_t local = id & DVR__LOCAL_MASK;
    p->grid = (int)(id >> DVR__GRID_SHIFT);
    if ((size_t)p->grid == scene->grid_count) {          /* the restrict box, or a model box */
        const int *q = dvr__box_quads[(local % DVR__BOX_TRIANGLES) >> 1];
        p->v[0] = (size_t)q[0];
        p->v[1] = (size_t)q[1 + (local & 1)];
        p->v[2] = (size_t)q[2 + (local & 1)];
        p->boundary = DVR__BOUNDARY_BOX;
        return;
    }
    const dvr__grid *G = &scene->grids[p->grid];
    const dvr_grid *g = &G->g;
    if (!dvr__is_structured(g)) {
        for (int k = 0; k < 3; k++) p->v[k] = dvr__tri_vertex(G, (size_t)local, k);
        p->boundary = g->kind == DVR_GRID_SURFACE ? DVR__BOUNDARY_SURFACE
                    : (G->tri_boundary[local >> 3] >> (local & 7) & 1) ? DVR__BOUNDARY_WOUND : 0;
        return;
    }
    int a = (int)((local >> 1) % 3);
    size_t base = (size_t)((local >> 1) / 3), s[3];
    int sides = dvr__face_sides(G, a, base);
    dvr__face_triangle(g, base, a, (int)(local & 1), p->v);
    p->boundary = sides != 3 ? DVR__BOUNDARY_OPPOSITE : 0;
    if (!p->boundary) return;
    dvr__strides(g, s);
    size_t ob = sides == 2 ? base + s[a] : base - s[a];
    dvr__face_triangle(g, ob, a, 0, p->opposite);         /* its v00, v10, v11, then v01 */
    p->opposite[3] = ob + s[dvr__axis_v[a]];
}

/* Unstructured grids (VTK's four cell types) and polyhedral grids (OpenFOAM's faces with owner and
   neighbour): the unique faces are found once, at scene creation, and stored as triangles.
   Cells: each face of each drawable cell is a record of its points in cyclic order, wound
   counter-clockwise seen from outside by the geometry (its normal against the direction from the
   cell's centroid), never by the input's order, so inverted cells are fine. Records meet in a hash
   table keyed by their sorted points: a face met once is a boundary face (outward winding kept),
   twice an interior face (stored once), a third time a non-manifold mesh (an error). A
   quadrilateral is split along the diagonal through its smallest point index, so the cells that
   share it agree.
   Polyhedral faces are listed once already: each is fan-triangulated from its first point, a
   boundary face wound outward of its drawn cell (whose centroid is the mean of its faces'). */

typedef struct dvr__face_rec {
    uint32_t p[4];               /* cyclic order, outward of its cell; p[3] unused for a triangle */
    uint32_t cell;
    unsigned char n;             /* 3 or 4 */
    unsigned char seen;          /* 0 boundary, 1 interior (kept), 2 interior (the twin) */
} dvr__face_rec;

/* VTK's faces per cell type, as local point indices (-1 ends a triangle). */
static const signed char dvr__tet_faces[4][4] = { { 0, 1, 3, -1 }, { 1, 2, 3, -1 }, { 2, 0, 3, -1 }, { 0, 2, 1, -1 } };
static const signed char dvr__hex_faces[6][4] = { { 0, 3, 2, 1 }, { 4, 5, 6, 7 }, { 0, 1, 5, 4 },
                                                  { 1, 2, 6, 5 }, { 2, 3, 7, 6 }, { 3, 0, 4, 7 } };
static const signed char dvr__wedge_faces[5][4] = { { 0, 1, 2, -1 }, { 3, 5, 4, -1 }, { 0, 3, 4, 1 },
                                                    { 1, 4, 5, 2 }, { 2, 5, 3, 0 } };
static const signed char dvr__pyramid_faces[5][4] = { { 0, 3, 2, 1 }, { 0, 1, 4, -1 }, { 1, 2, 4, -1 },
                                                      { 2, 3, 4, -1 }, { 3, 0, 4, -1 } };

static int dvr__cell_shape(int type, int *points, int *faces, const signed char (**f)[4])
{
    *points = *faces = 0;
    *f = dvr__tet_faces;
    switch (type) {
    case DVR_CELL_TETRA: *points = 4; *faces = 4; *f = dvr__tet_faces; return 1;
    case DVR_CELL_HEXAHEDRON: *points = 8; *faces = 6; *f = dvr__hex_faces; return 1;
    case DVR_CELL_WEDGE: *points = 6; *faces = 5; *f = dvr__wedge_faces; return 1;
    case DVR_CELL_PYRAMID: *points = 5; *faces = 5; *f = dvr__pyramid_faces; return 1;
    }
    return 0;
}

/* Makes a polygon of n points wind outward, away from `inside`: Newell's normal against the
   direction from `inside` to the points' centroid. */
static void dvr__face_orient(const dvr_grid *g, uint32_t *p, int n, const double inside[3])
{
    double q[8][3], nrm[3] = { 0, 0, 0 }, c[3] = { 0, 0, 0 };
    for (int k = 0; k < n; k++) dvr__grid_point(g, p[k], q[k]);
    for (int k = 0; k < n; k++) {
        const double *u = q[k], *w = q[(k + 1) % n];
        nrm[0] += (u[1] - w[1]) * (u[2] + w[2]);
        nrm[1] += (u[2] - w[2]) * (u[0] + w[0]);
        nrm[2] += (u[0] - w[0]) * (u[1] + w[1]);
        for (int a = 0; a < 3; a++) c[a] += u[a] / n;
    }
    if (nrm[0] * (c[0] - inside[0]) + nrm[1] * (c[1] - inside[1]) + nrm[2] * (c[2] - inside[2]) < 0)
        for (int k = 0; k < n / 2; k++) {
            uint32_t t = p[k];
            p[k] = p[n - 1 - k];
            p[n - 1 - k] = t;
        }
}

static uint64_t dvr__face_hash(const uint32_t key[4])
{
    uint64_t h = 1469598103934665603u;
    for (int k = 0; k < 4; k++) {
        h ^= key[k];
        h *= 1099511628211u;
        h ^= h >> 29;
    }
    return h;
}

static void dvr__face_key(const dvr__face_rec *r, uint32_t key[4])
{
    key[3] = UINT32_MAX;
    for (int i = 0; i < r->n; i++) key[i] = r->p[i];
    for (int i = 1; i < 4; i++)                  /* sort the 4 (insertion) */
        for (int j = i; j > 0 && key[j] < key[j - 1]; j--) {
            uint32_t t = key[j]; key[j] = key[j - 1]; key[j - 1] = t;
        }
}

/* Appends a face's triangles (a quad along its smallest point's diagonal). */
static void dvr__face_emit(dvr__grid *G, const uint32_t *p, int n, int boundary)
{
    int m = 0;
    for (int k = 1; n == 4 && k < 4; k++)
        if (p[k] < p[m]) m = k;
    for (int k = 1; k + 1 < n; k++) {
        size_t t = G->tri_count++;
        G->tri[3 * t] = p[m];
        G->tri[3 * t + 1] = p[(m + k) % n];
        G->tri[3 * t + 2] = p[(m + k + 1) % n];
        if (boundary) G->tri_boundary[t >> 3] |= (unsigned char)(1u << (t & 7));
    }
}

static int dvr__point_finite(const dvr__grid *G, size_t v, int need_scalar)
{
    double p[3];
    dvr__grid_point(&G->g, v, p);
    if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) return 0;
    return !need_scalar || G->g.scalar_on_cells || isfinite(dvr__grid_scalar(G, v));
}

/* Pass 1: the cells' types and point indices checked; *records: the face records they make. */
static dvr_result dvr__cells_check(const dvr_grid *g, size_t gi, size_t *records, dvr_error *err)
{
    size_t off = 0;
    *records = 0;
    for (size_t c = 0; c < g->cell_count; c++) {
        int type = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA, np, nf;
        const signed char(*fl)[4];
        if (!dvr__cell_shape(type, &np, &nf, &fl))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: cell %zu has type %d; expected %d (tetra), %d (hexahedron), "
                             "%d (wedge) or %d (pyramid)", gi, c, type, DVR_CELL_TETRA,
                             DVR_CELL_HEXAHEDRON, DVR_CELL_WEDGE, DVR_CELL_PYRAMID);
        for (int k = 0; k < np; k++) {
            int64_t v = dvr__read_index(g->cells, g->index_type, off + (size_t)k);
            if (v < 0 || (uint64_t)v >= g->point_count)
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                                 "grid %zu: cell %zu, point %d has index %lld; expected 0 .. %zu",
                                 gi, c, k, (long long)v, g->point_count - 1);
        }
        off += (size_t)np;
        *records += (size_t)nf;
    }
    if (*records > UINT32_MAX - 1)
        return dvr__fail(err, DVR_ERROR_LIMIT, "grid %zu: more than 2^32 cell faces", gi);
    return DVR_OK;
}

/* Record i into the hash table (cap slots): a face met for the first time takes a slot; met the
   second time, both records are marked (record i, the twin, is dropped). Returns UINT32_MAX, or,
   for a face met a third time (an error), the cell of its first record. */
static uint32_t dvr__face_match(dvr__face_rec *rec, uint32_t *slot, size_t cap, size_t i)
{
    uint32_t key[4], okey[4];
    dvr__face_key(&rec[i], key);
    for (uint64_t h = dvr__face_hash(key) & (cap - 1);; h = (h + 1) & (cap - 1)) {
        if (!slot[h]) {
            slot[h] = (uint32_t)(i + 1);
            return UINT32_MAX;
        }
        dvr__face_rec *y = &rec[slot[h] - 1];
        dvr__face_key(y, okey);
        if (memcmp(key, okey, sizeof key)) continue;
        if (y->seen) return y->cell;
        y->seen = 1;
        rec[i].seen = 2;
        return UINT32_MAX;
    }
}

/* Pass 2: every face of every drawable cell as a record, wound outward by the cell's geometry,
   matched in the hash table (cap slots, cleared here). */
static dvr_result dvr__cells_faces(dvr__grid *G, size_t gi, dvr__face_rec *rec, uint32_t *slot,
                                   size_t cap, size_t *out_nrec, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    size_t off = 0, nrec = 0;
    memset(slot, 0, cap * sizeof *slot);
    for (size_t c = 0; c < g->cell_count; c++) {
        int type = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA, np, nf, ok = 1;
        const signed char(*fl)[4];
        uint32_t pts[8];
        double centre[3] = { 0, 0, 0 };
        dvr__cell_shape(type, &np, &nf, &fl);
        for (int k = 0; k < np; k++) {
            pts[k] = (uint32_t)dvr__read_index(g->cells, g->index_type, off + (size_t)k);
            if (!dvr__point_finite(G, pts[k], 1)) ok = 0;
        }
        off += (size_t)np;
        if (!ok || (g->scalar_on_cells && !isfinite(dvr__read_real(g->scalar, g->type, c)))) {
            G->part.invalid_cell_count++;
            continue;
        }
        for (int k = 0; k < np; k++) {
            double q[3];
            dvr__grid_point(g, pts[k], q);
            centre[0] += q[0] / np; centre[1] += q[1] / np; centre[2] += q[2] / np;
        }
        for (int f = 0; f < nf; f++) {
            dvr__face_rec *x = &rec[nrec];
            *x = (dvr__face_rec){ .p[3] = UINT32_MAX, .cell = (uint32_t)c };
            x->n = (unsigned char)(fl[f][3] < 0 ? 3 : 4);
            for (int k = 0; k < x->n; k++) x->p[k] = pts[(int)fl[f][k]];
            dvr__face_orient(g, x->p, x->n, centre);
            uint32_t other = dvr__face_match(rec, slot, cap, nrec++), key[4];
            if (other == UINT32_MAX) continue;
            dvr__face_key(x, key);
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: non-manifold mesh: the face with points %u %u %u belongs "
                             "to cell %u, another cell and cell %zu (a face may have at most two)",
                             gi, key[0], key[1], key[2], (unsigned)other, c);
        }
    }
    *out_nrec = nrec;
    return DVR_OK;
}

static dvr_result dvr__tri_alloc(dvr_scene *scene, dvr__grid *G, size_t gi, size_t ntri, dvr_error *err)
{
    G->tri = (uint32_t *)dvr__alloc_array(&scene->allocator, ntri, 3 * sizeof(uint32_t));
    G->tri_boundary = (unsigned char *)dvr__alloc(&scene->allocator, (ntri + 7) / 8);
    if (!G->tri || !G->tri_boundary)
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "grid %zu: out of memory for %zu triangles", gi, ntri);
    memset(G->tri_boundary, 0, (ntri + 7) / 8);
    G->part.bytes += ntri * 3 * sizeof(uint32_t) + (ntri + 7) / 8;
    return DVR_OK;
}

/* An unstructured grid's unique faces, as triangles. */
static dvr_result dvr__cells_build(dvr_scene *scene, dvr__grid *G, size_t gi, dvr_error *err)
{
    const dvr_allocator *al = &scene->allocator;
    size_t nrec, cap, ntri = 0;
    dvr_result res = dvr__cells_check(&G->g, gi, &nrec, err);
    if (res != DVR_OK) return res;
    for (cap = 16; cap < 2 * nrec; cap *= 2) {}
    dvr__face_rec *rec = (dvr__face_rec *)dvr__alloc_array(al, nrec, sizeof *rec);
    uint32_t *slot = (uint32_t *)dvr__alloc_array(al, cap, sizeof *slot);
    if (!rec || !slot) res = dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "grid %zu: out of memory finding faces", gi);
    else res = dvr__cells_faces(G, gi, rec, slot, cap, &nrec, err);
    for (size_t r = 0; res == DVR_OK && r < nrec; r++)
        if (rec[r].seen != 2) ntri += (size_t)rec[r].n - 2;
    if (res == DVR_OK) res = dvr__tri_alloc(scene, G, gi, ntri, err);
    for (size_t r = 0; res == DVR_OK && r < nrec; r++)
        if (rec[r].seen != 2) dvr__face_emit(G, rec[r].p, rec[r].n, rec[r].seen == 0);
    dvr__free(al, rec);
    dvr__free(al, slot);
    return res;
}

/* A polyhedral grid's faces: offsets, owners, neighbours, point indices. */
static dvr_result dvr__faces_check(const dvr_grid *g, size_t gi, dvr_error *err)
{
    for (size_t f = 0; f < g->face_count; f++) {
        int64_t a = dvr__read_index(g->face_offsets, g->index_type, f);
        int64_t b = dvr__read_index(g->face_offsets, g->index_type, f + 1);
        int64_t o = dvr__read_index(g->owner, g->index_type, f);
        int64_t nb = f < g->internal_face_count ? dvr__read_index(g->neighbour, g->index_type, f) : -1;
        if (a < 0 || b - a < 3 || b - a > 1000000)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: face %zu has offsets %lld .. %lld; expected at least 3 points",
                             gi, f, (long long)a, (long long)b);
        if (o < 0 || (uint64_t)o >= g->cell_count || (f < g->internal_face_count && (nb < 0 || (uint64_t)nb >= g->cell_count)))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: face %zu has owner %lld and neighbour %lld; expected cells "
                             "0 .. %zu", gi, f, (long long)o, (long long)nb, g->cell_count - 1);
        for (size_t k = (size_t)a; k < (size_t)b; k++) {
            int64_t v = dvr__read_index(g->face_points, g->index_type, k);
            if (v < 0 || (uint64_t)v >= g->point_count)
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                                 "grid %zu: face %zu has point index %lld; expected 0 .. %zu",
                                 gi, f, (long long)v, g->point_count - 1);
        }
    }
    return DVR_OK;
}

/* Face f's points [*a, *b) in face_points, its owner and neighbour ((size_t)-1: boundary face). */
static void dvr__face_cells(const dvr_grid *g, size_t f, size_t *a, size_t *b, size_t *o, size_t *nb)
{
    *a = (size_t)dvr__read_index(g->face_offsets, g->index_type, f);
    *b = (size_t)dvr__read_index(g->face_offsets, g->index_type, f + 1);
    *o = (size_t)dvr__read_index(g->owner, g->index_type, f);
    *nb = f < g->internal_face_count ? (size_t)dvr__read_index(g->neighbour, g->index_type, f) : (size_t)-1;
}

/* Per cell: the sum of its faces' centroids and their count (centre, 4 each), and whether a point
   of it is not finite (bad, counted). */
static void dvr__faces_cells(dvr__grid *G, double *centre, unsigned char *bad)
{
    const dvr_grid *g = &G->g;
    memset(centre, 0, g->cell_count * 4 * sizeof(double));
    memset(bad, 0, g->cell_count);
    for (size_t f = 0; f < g->face_count; f++) {
        size_t a, b, cell[2];
        double fc[3] = { 0, 0, 0 };
        int finite = 1;
        dvr__face_cells(g, f, &a, &b, &cell[0], &cell[1]);
        for (size_t k = a; k < b; k++) {
            size_t v = (size_t)dvr__read_index(g->face_points, g->index_type, k);
            double q[3];
            if (!dvr__point_finite(G, v, 1)) finite = 0;
            dvr__grid_point(g, v, q);
            fc[0] += q[0] / (double)(b - a); fc[1] += q[1] / (double)(b - a); fc[2] += q[2] / (double)(b - a);
        }
        for (int side = 0; side < 2 && cell[side] != (size_t)-1; side++) {
            if (!finite) bad[cell[side]] = 1;
            for (int k = 0; k < 3; k++) centre[4 * cell[side] + (size_t)k] += fc[k];
            centre[4 * cell[side] + 3] += 1;
        }
    }
    for (size_t k = 0; k < g->cell_count; k++) {
        if (g->scalar_on_cells && !isfinite(dvr__read_real(g->scalar, g->type, k))) bad[k] = 1;
        if (bad[k]) G->part.invalid_cell_count++;
    }
}

/* A polyhedral grid's faces of drawable cells, fan-triangulated from their first point (pass 0
   counts the triangles, pass 1 stores them); a boundary face wound outward of its drawn cell. */
static dvr_result dvr__faces_build(dvr_scene *scene, dvr__grid *G, size_t gi, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    const dvr_allocator *al = &scene->allocator;
    size_t ntri = 0;
    dvr_result res = dvr__faces_check(g, gi, err);
    if (res != DVR_OK) return res;
    double *centre = (double *)dvr__alloc_array(al, g->cell_count, 4 * sizeof(double));
    unsigned char *bad = (unsigned char *)dvr__alloc(al, g->cell_count);
    if (!centre || !bad) res = dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "grid %zu: out of memory", gi);
    else dvr__faces_cells(G, centre, bad);
    for (int pass = 0; res == DVR_OK && pass < 2; pass++) {
        for (size_t f = 0; f < g->face_count; f++) {
            size_t a, b, o, nb;
            dvr__face_cells(g, f, &a, &b, &o, &nb);
            int lo = !bad[o], ln = nb != (size_t)-1 && !bad[nb];
            if (!lo && !ln) continue;
            if (!pass) ntri += b - a - 2;
            const double *m = centre + 4 * (lo ? o : nb);          /* its drawn cell's sums */
            for (size_t t = a + 1; pass && t + 1 < b; t++) {       /* a fan from the first point */
                uint32_t pts[3];
                pts[0] = (uint32_t)dvr__read_index(g->face_points, g->index_type, a);
                pts[1] = (uint32_t)dvr__read_index(g->face_points, g->index_type, t);
                pts[2] = (uint32_t)dvr__read_index(g->face_points, g->index_type, t + 1);
                if (lo != ln) {
                    double in[3] = { m[0] / m[3], m[1] / m[3], m[2] / m[3] };
                    dvr__face_orient(g, pts, 3, in);
                }
                dvr__face_emit(G, pts, 3, lo != ln);
            }
        }
        if (!pass) res = dvr__tri_alloc(scene, G, gi, ntri, err);
    }
    dvr__free(al, centre);
    dvr__free(al, bad);
    return res;
}

/* scalar_on_cells: each point gets the mean of the cells that use it (polyhedral grids: of the
   cells on either side of each face around it, counted once per face). */
static dvr_result dvr__cell_scalars_to_points(dvr_scene *scene, dvr__grid *G, size_t gi, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    G->point_scalar = (double *)dvr__alloc_array(&scene->allocator, g->point_count, sizeof(double));
    double *cnt = (double *)dvr__alloc_array(&scene->allocator, g->point_count, sizeof(double));
    if (!G->point_scalar || !cnt) {
        dvr__free(&scene->allocator, cnt);
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "grid %zu: out of memory for point scalars", gi);
    }
    for (size_t v = 0; v < g->point_count; v++) G->point_scalar[v] = cnt[v] = 0;
    if (g->kind == DVR_GRID_UNSTRUCTURED) {
        size_t off = 0;
        for (size_t c = 0; c < g->cell_count; c++) {
            int type = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA, np, nf;
            const signed char(*fl)[4];
            double s = dvr__read_real(g->scalar, g->type, c);
            dvr__cell_shape(type, &np, &nf, &fl);
            for (int k = 0; isfinite(s) && k < np; k++) {
                size_t p = (size_t)dvr__read_index(g->cells, g->index_type, off + (size_t)k);
                G->point_scalar[p] += s;
                cnt[p] += 1;
            }
            off += (size_t)np;
        }
    } else {
        for (size_t f = 0; f < g->face_count; f++) {
            size_t a, b, cell[2];
            dvr__face_cells(g, f, &a, &b, &cell[0], &cell[1]);
            for (int side = 0; side < 2 && cell[side] != (size_t)-1; side++) {
                double s = dvr__read_real(g->scalar, g->type, cell[side]);
                for (size_t k = a; isfinite(s) && k < b; k++) {
                    size_t p = (size_t)dvr__read_index(g->face_points, g->index_type, k);
                    G->point_scalar[p] += s;
                    cnt[p] += 1;
                }
            }
        }
    }
    for (size_t v = 0; v < g->point_count; v++)   /* a point no cell uses: NaN, never drawn */
        G->point_scalar[v] = cnt[v] > 0 ? G->point_scalar[v] / cnt[v] : NAN;
    dvr__free(&scene->allocator, cnt);
    G->part.bytes += g->point_count * sizeof(double);
    return DVR_OK;
}

/* The one way the scene's polygons are enumerated (the tree's build, the y-buckets without culling,
   the polygon counts): grid by grid, in units of work, in a fixed order, so a range of units is
   the same work for any number of workers. A structured grid's unit is a row of faces (an axis, a
   layer, a row: the i loop); `face` gets each face's axis, lowest corner and sides (as
   dvr__face_sides; faces with neither are left out) and stands for its two triangles. Stored
   triangles come DVR__TRI_UNIT to a unit, each to `tri` with its boundary bit (a surface's are all
   boundary). */
#define DVR__TRI_UNIT 1024
typedef void (*dvr__face_fn)(void *user, const dvr__grid *G, int gi, int axis, size_t base, int sides);
typedef void (*dvr__tri_fn)(void *user, const dvr__grid *G, int gi, size_t t, int boundary);

/* Faces perpendicular to axis a: returns their rows (layers of J rows), I faces a row. */
static size_t dvr__face_rows(const dvr_grid *g, int a, long *J, long *I)
{
    *J = a == 1 ? g->nj : g->nj - 1;
    *I = a == 0 ? g->ni : g->ni - 1;
    return (size_t)(a == 2 ? g->nk : g->nk - 1) * (size_t)*J;
}

static size_t dvr__grid_units(const dvr__grid *G)
{
    const dvr_grid *g = &G->g;
    if (!dvr__is_structured(g)) {
        size_t nt = g->kind == DVR_GRID_SURFACE ? g->triangle_count : G->tri_count;
        return (nt + DVR__TRI_UNIT - 1) / DVR__TRI_UNIT;
    }
    size_t n = 0;
    for (int a = 0; a < 3; a++) {
        long J, I;
        n += dvr__face_rows(g, a, &J, &I);
    }
    return n;
}

/* Units [u0, u1) of grid gi. */
static inline void dvr__grid_polygons(const dvr__grid *G, int gi, size_t u0, size_t u1, dvr__face_fn face,
                                      dvr__tri_fn tri, void *user)
{
    const dvr_grid *g = &G->g;
    if (!dvr__is_structured(g)) {
        size_t nt = g->kind == DVR_GRID_SURFACE ? g->triangle_count : G->tri_count;
        for (size_t t = u0 * DVR__TRI_UNIT; t < nt && t < u1 * DVR__TRI_UNIT; t++)
            tri(user, G, gi, t, g->kind == DVR_GRID_SURFACE || (G->tri_boundary[t >> 3] >> (t & 7) & 1));
        return;
    }
    size_t u = 0;
    for (int a = 0; a < 3 && u < u1; a++) {
        long J, I, n[3] = { g->ni, g->nj, g->nk };
        size_t rows = dvr__face_rows(g, a, &J, &I);
        /* cells numbered as in dvr__face_sides: the one below a face is sc[a] back */
        size_t sc[3] = { 1, (size_t)n[0] - 1, ((size_t)n[0] - 1) * ((size_t)n[1] - 1) };
        for (size_t row = u0 > u ? u0 - u : 0; row < rows && u + row < u1; row++) {
            long ijk[3];
            ijk[2] = (long)row / J;
            ijk[1] = (long)row % J;
            size_t base = (size_t)n[0] * ((size_t)ijk[1] + (size_t)n[1] * (size_t)ijk[2]);
            size_t cell = sc[1] * (size_t)ijk[1] + sc[2] * (size_t)ijk[2];
            for (ijk[0] = 0; ijk[0] < I; ijk[0]++, base++, cell++) {
                int above = ijk[a] < n[a] - 1, below = ijk[a] > 0;
                if (G->bad_cell) {
                    above = above && !dvr__cell_is_bad(G, cell);
                    below = below && !dvr__cell_is_bad(G, cell - sc[a]);
                }
                if (above || below) face(user, G, gi, a, base, (above ? 2 : 0) | (below ? 1 : 0));
            }
        }
        u += rows;
    }
}

/* Units [u0, u1) of the whole scene, grid after grid. */
static inline void dvr__scene_polygons(const dvr_scene *scene, size_t u0, size_t u1, dvr__face_fn face,
                                       dvr__tri_fn tri, void *user)
{
    size_t u = 0;
    for (size_t gi = 0; gi < scene->grid_count && u < u1; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        size_t n = dvr__grid_units(G);
        if (u + n > u0) dvr__grid_polygons(G, (int)gi, u0 > u ? u0 - u : 0, u1 - u < n ? u1 - u : n, face, tri, user);
        u += n;
    }
}

static size_t dvr__scene_units(const dvr_scene *scene)
{
    size_t n = 0;
    for (size_t gi = 0; gi < scene->grid_count; gi++) n += dvr__grid_units(&scene->grids[gi]);
    return n;
}

/* ---- >>impl-grids ----------------------------------------------------- */
/* Scene creation, grid by grid: the description checked (every size, index and value, before
   anything is allocated for it; *out_n: its vertex count), then prepared: the bounds of the finite
   points, the scalar range of the finite values of drawn cells, the holes of a structured grid (a
   bit per cell), the unique faces of the others (>>impl-polygons), the polygon, cell and vertex
   counts. */

/* UNSTRUCTURED, POLYHEDRAL, SURFACE: the arrays that must be there. */
static dvr_result dvr__grid_check_points(const dvr_grid *g, size_t gi, size_t *out_n, dvr_error *err)
{
    if (g->index_type != DVR_INDEX_INT32 && g->index_type != DVR_INDEX_INT64)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: index_type must be DVR_INDEX_INT32 or "
                         "DVR_INDEX_INT64, got %d", gi, (int)g->index_type);
    if (g->point_count < 3 || g->point_count >= UINT32_MAX)
        return dvr__fail(err, g->point_count < 3 ? DVR_ERROR_INVALID_ARGUMENT : DVR_ERROR_LIMIT,
                         "grid %zu: point_count must be 3 .. 2^32-2, got %zu", gi, g->point_count);
    if (!g->x || !g->y || !g->z)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: x, y and z must be given", gi);
    if (g->kind == DVR_GRID_SURFACE) {
        if (!g->triangles || g->triangle_count == 0)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: a surface needs triangles and triangle_count >= 1", gi);
        for (int c = 0; c < 4; c++)
            if (!(g->color[c] >= 0 && g->color[c] <= 1))
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: surface colour components must "
                                 "be in [0, 1], component %d is %g", gi, c, (double)g->color[c]);
        if (g->triangle_count > DVR__LOCAL_MASK)
            return dvr__fail(err, DVR_ERROR_LIMIT, "grid %zu: too many triangles", gi);
    } else {
        if (!g->scalar)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: scalar must be given", gi);
        if (g->cell_count == 0 || g->cell_count >= UINT32_MAX)
            return dvr__fail(err, g->cell_count ? DVR_ERROR_LIMIT : DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: cell_count must be 1 .. 2^32-2, got %zu", gi, g->cell_count);
        if (g->kind == DVR_GRID_UNSTRUCTURED && !g->cells)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: cells must be given", gi);
        if (g->kind == DVR_GRID_POLYHEDRAL
            && (!g->face_offsets || !g->face_points || !g->owner || g->face_count == 0
                || (g->internal_face_count && !g->neighbour) || g->internal_face_count > g->face_count))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: a polyhedral grid needs face_count >= 1, "
                             "face_offsets, face_points, owner, and neighbour for its internal_face_count (%zu) "
                             "<= face_count (%zu) interior faces", gi, g->internal_face_count, g->face_count);
        /* A polyhedral cell exists only as an owner or neighbour of a face, and no array of
           cell_count entries backs the count (but the scalars, on cells): every cell needs a face
           side, so the faces bound the count, and the per-cell memory, before anything is read. */
        if (g->kind == DVR_GRID_POLYHEDRAL && g->cell_count > g->face_count + g->internal_face_count)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: cell_count %zu is more than the "
                             "%zu face sides (face_count + internal_face_count) can give a face each", gi,
                             g->cell_count, g->face_count + g->internal_face_count);
    }
    *out_n = g->point_count;
    return DVR_OK;
}

/* RECTILINEAR: each axis finite and strictly monotonic. */
static dvr_result dvr__grid_check_axes(const dvr_grid *g, size_t gi, dvr_error *err)
{
    const void *ax[3] = { g->x, g->y, g->z };
    int nn[3] = { g->ni, g->nj, g->nk };
    for (int a = 0; a < 3; a++) {
        size_t f = (size_t)g->array_first[a];
        double prev = dvr__read_real(ax[a], g->type, f), dir = 0;
        if (!isfinite(prev))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                             "grid %zu: rectilinear axis %c value 0 is not finite", gi, 'x' + a);
        for (int i = 1; i < nn[a]; i++) {
            double v = dvr__read_real(ax[a], g->type, f + (size_t)i), step = v - prev;
            if (!isfinite(v) || step == 0 || (dir != 0 && step * dir < 0))
                return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: rectilinear axis %c must be finite "
                                 "and strictly monotonic, but value %d is %g after %g", gi, 'x' + a, i, v, prev);
            dir = step;
            prev = v;
        }
    }
    return DVR_OK;
}

static dvr_result dvr__grid_check(const dvr_grid *g, size_t gi, size_t *out_n, dvr_error *err)
{
    size_t n, faces;
    if (g->kind < DVR_GRID_CURVILINEAR || g->kind > DVR_GRID_SURFACE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: kind must be one of DVR_GRID_CURVILINEAR, _RECTILINEAR, "
                         "_UNSTRUCTURED, _POLYHEDRAL, _SURFACE; got %d", gi, (int)g->kind);
    if (g->type != DVR_TYPE_FLOAT32 && g->type != DVR_TYPE_FLOAT64)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: type must be DVR_TYPE_FLOAT32 or DVR_TYPE_FLOAT64, got %d", gi, (int)g->type);
    int window = g->array_dims[0] || g->array_dims[1] || g->array_dims[2] || g->array_first[0]
                 || g->array_first[1] || g->array_first[2];
    if (!dvr__is_structured(g))
        return window ? dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: array_dims and array_first "
                                  "are for structured grids only", gi)
                      : dvr__grid_check_points(g, gi, out_n, err);
    if (g->ni < 2 || g->nj < 2 || g->nk < 2)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: needs at least 2 vertices in each "
                         "direction, got %d x %d x %d", gi, g->ni, g->nj, g->nk);
    const int nn[3] = { g->ni, g->nj, g->nk };
    for (int a = 0; window && a < 3; a++)
        if (g->array_first[a] < 0 || g->array_dims[a] < nn[a] || g->array_first[a] > g->array_dims[a] - nn[a]
            || !dvr__mul_size((size_t)g->array_dims[0] * (size_t)g->array_dims[1], (size_t)g->array_dims[2], &n))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: the window from array_first (%d, %d, %d) "
                             "of %d x %d x %d vertices does not fit array_dims %d x %d x %d", gi,
                             g->array_first[0], g->array_first[1], g->array_first[2], g->ni, g->nj, g->nk,
                             g->array_dims[0], g->array_dims[1], g->array_dims[2]);
    if (!g->x || !g->y || !g->z || !g->scalar)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "grid %zu: x, y, z and scalar must all be given (a NULL was found)", gi);
    if (!dvr__mul_size((size_t)g->ni, (size_t)g->nj, &n) || !dvr__mul_size(n, (size_t)g->nk, &n)
        || !dvr__mul_size(n, 6, &faces) || (uint64_t)faces > DVR__LOCAL_MASK || n > SIZE_MAX / 16)
        return dvr__fail(err, DVR_ERROR_LIMIT, "grid %zu: %d x %d x %d vertices is more than polygon IDs "
                         "can address", gi, g->ni, g->nj, g->nk);
    *out_n = n;
    return g->kind == DVR_GRID_RECTILINEAR ? dvr__grid_check_axes(g, gi, err) : DVR_OK;
}

/* Widens range r (n lows, then n highs) to take in the n values p. */
static void dvr__widen(double *r, int n, const double *p)
{
    for (int a = 0; a < n; a++) {
        if (p[a] < r[a]) r[a] = p[a];
        if (p[a] > r[a + n]) r[a + n] = p[a];
    }
}

/* UNSTRUCTURED, POLYHEDRAL, SURFACE: a surface's triangle indices checked, or the unique faces
   (which checks the cells' indices) and the point scalars from cell scalars. */
static dvr_result dvr__grid_prepare_points(dvr_scene *scene, dvr__grid *G, size_t gi, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    dvr_scene_info *in = &G->part;
    int surface = g->kind == DVR_GRID_SURFACE;
    for (size_t t = 0; surface && t < 3 * g->triangle_count; t++) {
        int64_t i = dvr__read_index(g->triangles, g->index_type, t);
        if (i < 0 || (uint64_t)i >= g->point_count)
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "grid %zu: triangle %zu has point "
                             "index %lld; expected 0 .. %zu", gi, t / 3, (long long)i,
                             g->point_count - 1);
    }
    if (!surface) {
        dvr_result r = g->kind == DVR_GRID_UNSTRUCTURED ? dvr__cells_build(scene, G, gi, err)
                                                        : dvr__faces_build(scene, G, gi, err);
        if (r == DVR_OK && g->scalar_on_cells) r = dvr__cell_scalars_to_points(scene, G, gi, err);
        if (r != DVR_OK) return r;
        in->cell_count += g->cell_count;
        in->vertex_count += g->point_count;
    }
    in->polygon_count += surface ? g->triangle_count : G->tri_count;
    for (size_t v = 0; v < g->point_count; v++) {
        double p[3];
        dvr__grid_point(g, v, p);
        if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) {
            G->nonfinite_points++;
            continue;
        }
        dvr__widen(in->bounds, 3, p);
        double s = surface ? NAN : dvr__grid_scalar(G, v);
        if (isfinite(s)) dvr__widen(in->scalar_range, 1, &s);
    }
    return DVR_OK;
}

/* Structured: G->bad_cell, a bit for every cell with a flagged vertex,
   counted as a hole if any vertex is a hole, else as invalid. */
/* A share of a grid's cells, whole bytes of bad_cell (dvr__grid_mark_cells), or of its polygon
   units (the drawn faces counted). */
typedef struct dvr__mark {
    dvr__grid *G;
    const unsigned char *vflag;
    int workers;
    size_t holes, invalid;
    uint64_t faces;
} dvr__mark;

static void dvr__mark_task(void *ctx, int t)
{
    dvr__mark *w = (dvr__mark *)ctx + t;
    dvr__grid *G = w->G;
    const unsigned char *vflag = w->vflag;
    size_t ni = (size_t)G->g.ni, nj = (size_t)G->g.nj, sj = ni, sk = ni * nj, bytes = (G->cell_count + 7) / 8;
    size_t c = 8 * (bytes * (size_t)t / (size_t)w->workers), c1 = 8 * (bytes * (size_t)(t + 1) / (size_t)w->workers);
    if (c1 > G->cell_count) c1 = G->cell_count;
    if (c >= c1) return;
    size_t i = c % (ni - 1), j = c / (ni - 1) % (nj - 1), k = c / ((ni - 1) * (nj - 1));
    for (; c < c1; c++) {
        size_t b = i + ni * (j + nj * k);
        int f = vflag[b] | vflag[b + 1] | vflag[b + sj] | vflag[b + sj + 1]
              | vflag[b + sk] | vflag[b + sk + 1] | vflag[b + sk + sj] | vflag[b + sk + sj + 1];
        if (f) {
            G->bad_cell[c >> 3] |= (unsigned char)(1u << (c & 7));
            if (f & 1) w->holes++;
            else w->invalid++;
        }
        if (++i + 1 == ni) {
            i = 0;
            if (++j + 1 == nj) j = 0, k++;
        }
    }
}

static dvr_result dvr__grid_mark_cells(dvr_scene *scene, dvr__grid *G, const unsigned char *vflag, dvr__mark *w,
                                       int W, dvr_error *err)
{
    size_t bytes = (G->cell_count + 7) / 8;
    dvr_scene_info *in = &G->part;
    G->bad_cell = (unsigned char *)dvr__alloc(&scene->allocator, bytes);
    if (!G->bad_cell) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    memset(G->bad_cell, 0, bytes);
    for (int t = 0; t < W; t++) w[t] = (dvr__mark){ .G = G, .vflag = vflag, .workers = W };
    dvr__parallel(W, dvr__mark_task, w);
    for (int t = 0; t < W; t++) {
        in->hole_cell_count += w[t].holes;
        in->invalid_cell_count += w[t].invalid;
    }
    in->bytes += bytes;
    return DVR_OK;
}


static void dvr__count_face(void *user, const dvr__grid *G, int gi, int axis, size_t base, int sides)
{
    (void)G, (void)gi, (void)axis, (void)base, (void)sides;
    ++*(uint64_t *)user;
}

static void dvr__face_count_task(void *ctx, int t)
{
    dvr__mark *w = (dvr__mark *)ctx + t;
    size_t n = dvr__grid_units(w->G);
    dvr__grid_polygons(w->G, 0, n * (size_t)t / (size_t)w->workers, n * (size_t)(t + 1) / (size_t)w->workers,
                       dvr__count_face, NULL, &w->faces);
}

/* A share of a structured grid's vertices (dvr__grid_prepare): flags, bounds, scalar range, counts. */
typedef struct dvr__prep {
    const dvr__grid *G;
    unsigned char *vflag;
    int workers;
    double bounds[6], range[2];
    size_t bad, nonfinite;
} dvr__prep;

static void dvr__prep_task(void *ctx, int t)
{
    dvr__prep *w = (dvr__prep *)ctx + t;
    const dvr__grid *G = w->G;
    const dvr_grid *g = &G->g;
    size_t n = G->vertex_count, v0 = n * (size_t)t / (size_t)w->workers, v1 = n * (size_t)(t + 1) / (size_t)w->workers;
    for (int a = 0; a < 3; a++) w->bounds[a] = HUGE_VAL, w->bounds[a + 3] = -HUGE_VAL;
    w->range[0] = HUGE_VAL;
    w->range[1] = -HUGE_VAL;
    for (size_t v = v0; v < v1; v++) {
        double p[3];
        dvr__grid_point(g, v, p);
        double s = dvr__grid_scalar(G, v);
        int finite_p = isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
        unsigned char f = g->iblank && g->iblank[dvr__grid_at(g, v)] == 0 ? 1 : !finite_p || !isfinite(s) ? 2 : 0;
        w->vflag[v] = f;
        w->bad += f != 0;
        w->nonfinite += !finite_p;
        if (finite_p) dvr__widen(w->bounds, 3, p);
        if (!f) dvr__widen(w->range, 1, &s);
    }
}

#define DVR__PREP_SHARE 65536     /* vertices a worker of the scene's creation takes at least */

/* CURVILINEAR, RECTILINEAR: vflag[v] = 1 for an IBLANK hole, 2 for a non-finite position or scalar. */
static dvr_result dvr__grid_prepare(dvr_scene *scene, dvr__grid *G, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    size_t ni = (size_t)g->ni, nj = (size_t)g->nj, nk = (size_t)g->nk, bad_vertices = 0;
    dvr_scene_info *in = &G->part;
    unsigned char *vflag = (unsigned char *)dvr__alloc(&scene->allocator, G->vertex_count);
    int W = scene->threads;
    if ((size_t)W > G->vertex_count / DVR__PREP_SHARE) W = (int)(G->vertex_count / DVR__PREP_SHARE);
    if (W < 1) W = 1;
    dvr__prep *w = vflag ? (dvr__prep *)dvr__alloc_array(&scene->allocator, (size_t)W, sizeof(dvr__prep)) : NULL;
    if (!w) {
        dvr__free(&scene->allocator, vflag);
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    }
    for (int t = 0; t < W; t++) w[t] = (dvr__prep){ .G = G, .vflag = vflag, .workers = W };
    dvr__parallel(W, dvr__prep_task, w);
    for (int t = 0; t < W; t++) {            /* minima and maxima: the same for any number of shares */
        bad_vertices += w[t].bad;
        G->nonfinite_points += w[t].nonfinite;
        if (w[t].bounds[0] <= w[t].bounds[3]) {
            dvr__widen(in->bounds, 3, w[t].bounds);
            dvr__widen(in->bounds, 3, w[t].bounds + 3);
        }
        if (w[t].range[0] <= w[t].range[1]) {
            dvr__widen(in->scalar_range, 1, w[t].range);
            dvr__widen(in->scalar_range, 1, w[t].range + 1);
        }
    }
    dvr__mark *mk = (dvr__mark *)dvr__alloc_array(&scene->allocator, (size_t)W, sizeof(dvr__mark));
    dvr_result r = !mk ? dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory")
                 : bad_vertices ? dvr__grid_mark_cells(scene, G, vflag, mk, W, err) : DVR_OK;
    dvr__free(&scene->allocator, vflag);
    uint64_t faces = 0;                          /* drawn faces, two polygons each */
    if (r == DVR_OK && G->bad_cell) {
        for (int t = 0; t < W; t++) mk[t] = (dvr__mark){ .G = G, .workers = W };
        dvr__parallel(W, dvr__face_count_task, mk);
        for (int t = 0; t < W; t++) faces += mk[t].faces;
    } else faces = ni * (nj - 1) * (nk - 1) + (ni - 1) * nj * (nk - 1) + (ni - 1) * (nj - 1) * nk;
    dvr__free(&scene->allocator, w);
    dvr__free(&scene->allocator, mk);
    if (r != DVR_OK) return r;
    in->polygon_count += 2 * faces;
    in->vertex_count += G->vertex_count;
    in->cell_count += G->cell_count;
    return DVR_OK;
}

/* ---- >>impl-kdtree ----------------------------------------------------- */
/* Paper §5.1-5.2. The root's region is the scene's bounding box; a node halves its region on x, y,
   z in turn (round robin, by depth). A polygon goes to the left child if all its vertices lie below
   the split, to the right if all lie above, else it stays: it lives at the smallest node whose
   region wholly contains it, and no polygon is cut. A node with fewer than the leaf size polygons
   is a leaf. Tid holds all polygon IDs in prefix order (a node's own, its left subtree's, its right
   subtree's), so a subtree is one range; a node stores where its own begin (they end where the left
   child begins, the left subtree where the right child begins, the right where the parent's ends).
   Interior faces only: boundary faces go to a list that is never culled (>>impl-cull), as they
   decide whether a sight line is inside its grid, also where it meets the restrict box. Surface
   triangles join that list: a preview (>>impl-preview) draws a region by its model but must still
   draw the surfaces in it.
   The tree's polygons are the cells' faces as the paper has them: a structured grid's face is one
   entry (a quad, drawn as its two triangles); unstructured faces and surfaces are triangles. An
   entry is a 32-bit number (dvr__entry_grid), not a 64-bit polygon ID. So Tid holds a quarter of
   the bytes it would for the triangles' IDs, and both triangles of a face are culled, and filed,
   together. */

#define DVR__KD_DEFAULT_LEAF 128
#define DVR__KD_CUTOFF 512        /* subtrees smaller than this are not examined */
#define DVR__KD_MAX_DEPTH 48

/* The regions of a node's children: region r halved on `axis`. */
static void dvr__kd_halves(const double r[6], int axis, double lo[6], double hi[6])
{
    double mid = 0.5 * (r[axis] + r[axis + 3]);
    memcpy(lo, r, 6 * sizeof(double));
    memcpy(hi, r, 6 * sizeof(double));
    lo[axis + 3] = mid;
    hi[axis] = mid;
}

/* The floats next below and above x (x itself where it is a float). */
static void dvr__float_out(double x, float *lo, float *hi)
{
    *lo = *hi = (float)x;
    if ((double)*lo > x) *lo = nextafterf(*lo, -HUGE_VALF);
    if ((double)*hi < x) *hi = nextafterf(*hi, HUGE_VALF);
}

/* The float box of n vertices v of grid g, rounded outwards. */
static void dvr__points_box(const dvr_grid *g, const size_t *v, int n, float box[6])
{
    for (int k = 0; k < n; k++) {
        double q[3];
        dvr__grid_point(g, v[k], q);
        for (int a = 0; a < 3; a++) {
            float lo, hi;
            dvr__float_out(q[a], &lo, &hi);
            if (k == 0 || lo < box[a]) box[a] = lo;
            if (k == 0 || hi > box[a + 3]) box[a + 3] = hi;
        }
    }
}

static void dvr__polygon_box(const dvr_scene *scene, uint64_t id, float box[6])
{
    dvr__polygon p;
    dvr__polygon_decode(scene, id, &p);
    dvr__points_box(&scene->grids[p.grid].g, p.v, 3, box);
}

/* An entry of the tree (Tid or the boundary list) is a cell face: a structured grid's quad (drawn
   as its two triangles) or a triangle, numbered in 32 bits: grid g's faces from its entry_offset
   on, a structured grid's face (base, axis a) as base * 3 + a, another grid's triangle t as t. The
   grid of entry e, and its number within it. */
static int dvr__entry_grid(const dvr_scene *scene, uint32_t e, size_t *local)
{
    size_t lo = 0, hi = scene->grid_count;                   /* the last grid whose first entry <= e */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (scene->grids[mid].entry_offset <= e) lo = mid;
        else hi = mid;
    }
    *local = e - scene->grids[lo].entry_offset;
    return (int)lo;
}

/* The 4 vertices of a structured grid's face (base, axis a): v00, v10, v11, v01. */
static void dvr__face_quad(const dvr_grid *g, size_t base, int a, size_t v[4])
{
    dvr__face_triangle(g, base, a, 0, v);
    v[3] = v[0] + v[2] - v[1];
}

/* Building the tree. A polygon's node follows from its box alone (the descent: left while below the
   split, right while above, to the split that cuts it or to depth DVR__KD_MAX_DEPTH); the node's
   index in the prefix order of the complete tree of that depth is the polygon's key. Sorted by key,
   the polygons are in Tid's order, and the tree is read off the sorted keys (a node with fewer than
   the leaf size in its subtree is a leaf). So the build is a key per polygon and one sort, both on
   the workers, and it makes the tree a partitioning node by node would.
   The key without descending: the splits met on axis a (depths a, a + 3, ..., DVR__KD_LEVELS of
   them) depend only on the turns taken on that axis, so they are one table per axis, in order,
   each 0.5 (lo + hi) of its interval as the descent computes it. Each end of the box is placed
   among them (a guess from the position, then a comparison or two); the first split on the way
   down within the box is the one between the ends with the most trailing zero bits in its in-order
   index; with none, the box never straddles on that axis and the place of its ends is its path.
   The axes' paths, interleaved, end at the first straddle of any. Where a table does not increase
   strictly (an axis of zero extent) every key comes from the descent itself. */
#define DVR__KD_LEVELS 16                      /* per axis: DVR__KD_MAX_DEPTH / 3 */
#define DVR__KD_SPLITS (1L << DVR__KD_LEVELS)  /* per axis: splits 1 .. DVR__KD_SPLITS - 1, in order */

/* The key of box `box` (the definition, by descending from the scene's bounds). */
static uint64_t dvr__kd_key_descend(const double bounds[6], const float box[6])
{
    double r[6];
    uint64_t key = 0;
    memcpy(r, bounds, sizeof r);
    for (int d = 0; d < DVR__KD_MAX_DEPTH; d++) {
        int a = d % 3;
        double mid = 0.5 * (r[a] + r[a + 3]);
        if ((double)box[a + 3] < mid) {
            key += 1;                                           /* the left child: the next node */
            r[a + 3] = mid;
        } else if ((double)box[a] > mid) {
            key += UINT64_C(1) << (DVR__KD_MAX_DEPTH - d);      /* past the left subtree */
            r[a] = mid;
        } else
            break;
    }
    return key;
}

typedef struct dvr__kd_build {
    dvr_scene *scene;
    double *split[3];            /* per axis DVR__KD_SPLITS + 1 values: -inf, the splits in order, +inf */
    double lo[3], scale[3];      /* a value x lies near split (x - lo) * scale */
    int tables;                  /* 0: keys by descending */
    uint64_t *key;               /* per entry of scene->tid */
    uint16_t *vplace;            /* 6 per vertex of the scene (dvr__kd_place_task); NULL: none */
    size_t *at;                  /* per worker: interior and boundary counts, then where it fills */
    int workers, fill;
} dvr__kd_build;
typedef struct dvr__kd_work { dvr__kd_build *b; size_t in, bd; } dvr__kd_work;

static void dvr__kd_splits(double *t, long i, long half, double lo, double hi)
{
    double mid = 0.5 * (lo + hi);
    t[i] = mid;
    if (!half) return;
    dvr__kd_splits(t, i - half, half / 2, lo, mid);
    dvr__kd_splits(t, i + half, half / 2, mid, hi);
}

/* The number of splits on axis a below x (le 0), or at or below it (le 1). */
static long dvr__kd_place(const dvr__kd_build *b, int a, double x, int le)
{
    const double *t = b->split[a];
    double g = (x - b->lo[a]) * b->scale[a];
    long j = g > 0 ? (g < DVR__KD_SPLITS - 1 ? (long)g : DVR__KD_SPLITS - 1) : 0;
    while (j > 0 && !(le ? t[j] <= x : t[j] < x)) j--;
    while (j < DVR__KD_SPLITS - 1 && (le ? t[j + 1] <= x : t[j + 1] < x)) j++;
    return j;
}

/* Bit k of x (< 2^16) at bit 3k. */
static uint64_t dvr__kd_spread(uint64_t x)
{
    x = (x | x << 16) & UINT64_C(0x0000ff0000ff);
    x = (x | x << 8) & UINT64_C(0x00f00f00f00f);
    x = (x | x << 4) & UINT64_C(0x0c30c30c30c3);
    return (x | x << 2) & UINT64_C(0x249249249249);
}

/* The position of the highest set bit of x, 0 < x < 2^16. */
static int dvr__kd_high_bit(unsigned long x)
{
    int p = 0;
    if (x >> 8) x >>= 8, p += 8;
    if (x >> 4) x >>= 4, p += 4;
    if (x >> 2) x >>= 2, p += 2;
    return p + (int)(x >> 1);
}

/* The key from the box's places on each axis: place[a] of its low end (le 0), place[a + 3] of its
   high end (le 1). */
static uint64_t dvr__kd_key_placed(const long place[6])
{
    int stop = DVR__KD_MAX_DEPTH;
    uint64_t path[3];
    for (int a = 0; a < 3; a++) {
        long i0 = place[a] + 1, i1 = place[a + 3];
        int level = DVR__KD_LEVELS;
        path[a] = (uint64_t)(i0 - 1);                      /* no split within the box: its interval */
        if (i0 <= i1) {                                    /* the straddling split nearest the root */
            long s = i1;             /* past the common prefix p: p itself if it is i0, else p + 2^k */
            if (i0 != i1) {
                int k = dvr__kd_high_bit((unsigned long)(i0 ^ i1));
                long p = i1 & ~((2L << k) - 1);
                s = p == i0 ? p : p | (1L << k);
            }
            level = DVR__KD_LEVELS - 1 - dvr__kd_high_bit((unsigned long)(s & -s));
            path[a] = (uint64_t)s;
        }
        if (3 * level + a < stop) stop = 3 * level + a;
    }
    /* the turn at depth d = 3 t + a is bit (15 - t) of path[a]: bit 47 - d of the interleaved word */
    uint64_t B = dvr__kd_spread(path[0]) << 2 | dvr__kd_spread(path[1]) << 1 | dvr__kd_spread(path[2]);
    B &= ~((UINT64_C(1) << (DVR__KD_MAX_DEPTH - stop)) - 1);
    uint64_t ones = B - ((B >> 1) & UINT64_C(0x5555555555555555));            /* the bits set in B */
    ones = (ones & UINT64_C(0x3333333333333333)) + ((ones >> 2) & UINT64_C(0x3333333333333333));
    ones = (((ones + (ones >> 4)) & UINT64_C(0x0f0f0f0f0f0f0f0f)) * UINT64_C(0x0101010101010101)) >> 56;
    return (uint64_t)stop + 2 * B - ones;               /* 1 per turn, and 2^(48-d) - 1 per right turn */
}

static uint64_t dvr__kd_key(const dvr__kd_build *b, const float box[6])
{
    if (!b->tables) return dvr__kd_key_descend(b->scene->info.bounds, box);
    long place[6];
    for (int a = 0; a < 3; a++) {
        place[a] = dvr__kd_place(b, a, box[a], 0);
        place[a + 3] = dvr__kd_place(b, a, box[a + 3], 1);
    }
    return dvr__kd_key_placed(place);
}

/* The places of every vertex of the scene (at vertex_offset + v), 6 each: on each axis, of its
   coordinate rounded down to a float as a box's low end, and rounded up as its high end, as
   dvr__points_box rounds. Places grow with the value, so a face's box has the least of its
   corners' low places and the greatest of their high ones: the places are found once a vertex
   instead of once a corner. A vertex not finite: 0xffff and 0 on x (its faces' keys come from
   their boxes). */
static void dvr__kd_place_task(void *ctx, int t)
{
    dvr__kd_build *b = (dvr__kd_build *)ctx;
    const dvr_scene *scene = b->scene;
    size_t n = scene->vertex_count, v0 = n * (size_t)t / (size_t)b->workers, v1 = n * (size_t)(t + 1) / (size_t)b->workers;
    for (size_t gi = 0, lo, hi; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        if (!dvr__grid_share(G, v0, v1, &lo, &hi)) continue;
        for (size_t v = lo; v < hi; v++) {
            uint16_t *P = b->vplace + 6 * (G->vertex_offset + v);
            double q[3];
            dvr__grid_point(&G->g, v, q);
            if (!isfinite(q[0]) || !isfinite(q[1]) || !isfinite(q[2])) {
                P[0] = 0xffff, P[3] = 0;
                continue;
            }
            for (int a = 0; a < 3; a++) {
                float l, h;
                dvr__float_out(q[a], &l, &h);
                P[a] = (uint16_t)dvr__kd_place(b, a, l, 0);
                P[a + 3] = (uint16_t)dvr__kd_place(b, a, h, 1);
            }
        }
    }
}

/* The key of the face of grid G with n vertices v: from its corners' places, or from its box. */
static uint64_t dvr__kd_key_of(const dvr__kd_build *b, const dvr__grid *G, const size_t *v, int n)
{
    const uint16_t *P[4];
    int placed = b->vplace != NULL;
    for (int k = 0; placed && k < n; k++) {
        P[k] = b->vplace + 6 * (G->vertex_offset + v[k]);
        placed = P[k][0] != 0xffff || P[k][3] != 0;
    }
    if (!placed) {
        float box[6];
        dvr__points_box(&G->g, v, n, box);
        return dvr__kd_key(b, box);
    }
    long place[6];
    for (int a = 0; a < 3; a++) {
        unsigned l = P[0][a], h = P[0][a + 3];
        for (int k = 1; k < n; k++) {
            if (P[k][a] < l) l = P[k][a];
            if (P[k][a + 3] > h) h = P[k][a + 3];
        }
        place[a] = l;
        place[a + 3] = h;
    }
    return dvr__kd_key_placed(place);
}

static void dvr__kd_collect(dvr__kd_work *w, uint32_t id, int boundary, const dvr__grid *G, const size_t *v, int n)
{
    dvr__kd_build *b = w->b;
    if (boundary) {
        if (b->fill) b->scene->always[w->bd] = id;
        w->bd++;
        return;
    }
    if (b->fill) {
        b->scene->tid[w->in] = id;
        b->key[w->in] = dvr__kd_key_of(b, G, v, n);
    }
    w->in++;
}

static void dvr__kd_face(void *user, const dvr__grid *G, int gi, int axis, size_t base, int sides)
{
    size_t v[4];
    (void)gi;
    dvr__face_quad(&G->g, base, axis, v);
    dvr__kd_collect((dvr__kd_work *)user, G->entry_offset + (uint32_t)(base * 3 + (size_t)axis), sides != 3, G, v, 4);
}

static void dvr__kd_tri(void *user, const dvr__grid *G, int gi, size_t t, int boundary)
{
    size_t v[3];
    for (int k = 0; k < 3; k++) v[k] = dvr__tri_vertex(G, t, k);
    (void)gi;
    dvr__kd_collect((dvr__kd_work *)user, G->entry_offset + (uint32_t)t, boundary, G, v, 3);
}

/* Worker t's units of the scene's polygons: counted (pass 1), then filled with their keys. */
static void dvr__kd_share(void *ctx, int t)
{
    dvr__kd_build *b = (dvr__kd_build *)ctx;
    size_t n = dvr__scene_units(b->scene);
    dvr__kd_work w = { b, b->at[2 * t], b->at[2 * t + 1] };
    dvr__scene_polygons(b->scene, n * (size_t)t / (size_t)b->workers, n * (size_t)(t + 1) / (size_t)b->workers,
                        dvr__kd_face, dvr__kd_tri, &w);
    if (!b->fill) {
        b->at[2 * t] = w.in;
        b->at[2 * t + 1] = w.bd;
    }
}

/* One pass of an in-place most-significant-byte-first radix sort (American flag sort) of key[0, n),
   id with it, on the byte at `shift`; count[256] and start[257] are filled. */
static void dvr__kd_sort_byte(uint64_t *key, uint32_t *id, size_t n, int shift, size_t *count, size_t *start)
{
    size_t next[256];
    for (int d = 0; d < 256; d++) count[d] = 0;
    for (size_t i = 0; i < n; i++) count[(key[i] >> shift) & 255]++;
    start[0] = 0;
    for (int d = 0; d < 256; d++) start[d + 1] = start[d] + count[d];
    for (int d = 0; d < 256; d++) next[d] = start[d];
    for (int d = 0; d < 256; d++)
        while (next[d] < start[d + 1]) {
            uint64_t k = key[next[d]];
            uint32_t v = id[next[d]];
            for (int e = (int)((k >> shift) & 255); e != d; e = (int)((k >> shift) & 255)) {
                uint64_t k2 = key[next[e]];
                uint32_t v2 = id[next[e]];
                key[next[e]] = k;
                id[next[e]] = v;
                next[e]++;
                k = k2;
                v = v2;
            }
            key[next[d]] = k;
            id[next[d]] = v;
            next[d]++;
        }
}

/* Sorts key[0, n) (id with it) on the bytes at `shift` and below; small ranges by insertion. */
static void dvr__kd_sort(uint64_t *key, uint32_t *id, size_t n, int shift)
{
    if (n < 32) {
        for (size_t i = 1; i < n; i++)
            for (size_t j = i; j > 0 && key[j] < key[j - 1]; j--) {
                uint64_t k = key[j];
                uint32_t v = id[j];
                key[j] = key[j - 1];
                id[j] = id[j - 1];
                key[j - 1] = k;
                id[j - 1] = v;
            }
        return;
    }
    size_t count[256], start[257];
    dvr__kd_sort_byte(key, id, n, shift, count, start);
    for (int d = 0; shift > 0 && d < 256; d++)                     /* the last byte: bits 0 .. 7 */
        if (count[d] > 1) dvr__kd_sort(key + start[d], id + start[d], count[d], shift > 8 ? shift - 8 : 0);
}

#define DVR__KD_TOP_SHIFT 41     /* keys are < 2^49: their top byte */

/* After the top byte, worker t sorts the buckets whose middle lies in the t-th share of Tid. */
typedef struct dvr__kd_sorting { uint64_t *key; uint32_t *id; size_t n, count[256], start[257]; int workers; } dvr__kd_sorting;

static void dvr__kd_sort_share(void *ctx, int t)
{
    dvr__kd_sorting *s = (dvr__kd_sorting *)ctx;
    for (int d = 0; d < 256; d++) {
        size_t b = s->start[d], e = s->start[d + 1];
        if (e - b > 1 && (b + e) / 2 * (size_t)s->workers / s->n == (size_t)t)
            dvr__kd_sort(s->key + b, s->id + b, e - b, DVR__KD_TOP_SHIFT - 8);
    }
}

static void dvr__kd_sort_all(uint64_t *key, uint32_t *id, size_t n, int workers)
{
    dvr__kd_sorting s = { .key = key, .id = id, .n = n, .workers = workers };
    if (n < 32 || workers < 2) {
        dvr__kd_sort(key, id, n, DVR__KD_TOP_SHIFT);
        return;
    }
    dvr__kd_sort_byte(key, id, n, DVR__KD_TOP_SHIFT, s.count, s.start);
    dvr__parallel(workers, dvr__kd_sort_share, &s);
}

/* The first of key[b, e) (sorted) that is >= k. */
static size_t dvr__kd_lower(const uint64_t *key, size_t b, size_t e, uint64_t k)
{
    while (b < e) {
        size_t m = b + (e - b) / 2;
        if (key[m] < k) b = m + 1;
        else e = m;
    }
    return b;
}

/* The nodes, read off the sorted keys: the node of key K at `depth` over Tid[b, e), and its subtree,
   in prefix order; only counted while nodes is NULL. */
typedef struct dvr__kd_shape { dvr__node *nodes; size_t n; const uint64_t *key; int leaf; } dvr__kd_shape;

static void dvr__kd_node(dvr__kd_shape *s, size_t b, size_t e, uint64_t K, int depth)
{
    size_t me = s->n++;
    if (s->nodes) s->nodes[me] = (dvr__node){ b, 0, 0 };
    if (e - b < (size_t)s->leaf || depth >= DVR__KD_MAX_DEPTH) return;
    uint64_t right = K + (UINT64_C(1) << (DVR__KD_MAX_DEPTH - depth));     /* the right child's key */
    size_t own = dvr__kd_lower(s->key, b, e, K + 1), mid = dvr__kd_lower(s->key, own, e, right);
    if (mid > own) {
        if (s->nodes) s->nodes[me].has_left = 1;
        dvr__kd_node(s, own, mid, K + 1, depth + 1);
    }
    if (e > mid) {
        if (s->nodes) s->nodes[me].right = (uint32_t)s->n;
        dvr__kd_node(s, mid, e, right, depth + 1);
    }
}

/* The split tables, unless an axis has too little extent for them to increase strictly. */
static int dvr__kd_tables(dvr__kd_build *b)
{
    const double *r = b->scene->info.bounds;
    for (int a = 0; a < 3; a++) {
        double *t = b->split[a];
        t[0] = -HUGE_VAL;
        t[DVR__KD_SPLITS] = HUGE_VAL;
        dvr__kd_splits(t, DVR__KD_SPLITS / 2, DVR__KD_SPLITS / 4, r[a], r[a + 3]);
        for (long i = 1; i < DVR__KD_SPLITS; i++)
            if (!(t[i] > t[i - 1])) return 0;
        b->lo[a] = r[a];
        b->scale[a] = (double)DVR__KD_SPLITS / (r[a + 3] - r[a]);
        if (!isfinite(b->scale[a])) return 0;
    }
    return 1;
}

static dvr_result dvr__kdtree_build(dvr_scene *scene, int leaf, int threads, dvr_error *err)
{
    const dvr_allocator *al = &scene->allocator;
    int W = threads > 1 ? threads : 1;
    dvr__kd_build b = { .scene = scene, .workers = W };
    dvr_result r = DVR_OK;
    size_t n[2] = { 0, 0 }, in;                            /* interior, boundary */
    uint64_t entries = 0;                                  /* the faces' numbering (dvr__entry_grid) */
    for (size_t gi = 0; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        scene->grids[gi].entry_offset = (uint32_t)entries;
        entries += dvr__is_structured(&G->g) ? 3 * (uint64_t)G->vertex_count
                 : G->g.kind == DVR_GRID_SURFACE ? (uint64_t)G->g.triangle_count : (uint64_t)G->tri_count;
        if (entries > UINT32_MAX)
            return dvr__fail(err, DVR_ERROR_LIMIT, "scene: the k-d tree numbers at most %lu faces "
                             "(a structured grid's 3 per vertex); grids 0 .. %zu have %.0f (the scene "
                             "renders without the tree: nothing culled, no previews)",
                             (unsigned long)UINT32_MAX, gi, (double)entries);
    }
    b.at = (size_t *)dvr__alloc_array(al, 2 * (size_t)W, sizeof(size_t));
    for (int a = 0; a < 3; a++) b.split[a] = (double *)dvr__alloc_array(al, DVR__KD_SPLITS + 1, sizeof(double));
    if (!b.at || !b.split[0] || !b.split[1] || !b.split[2]) goto oom;
    for (int t = 0; t < 2 * W; t++) b.at[t] = 0;
    dvr__parallel(W, dvr__kd_share, &b);                   /* count */
    for (int t = 0; t < 2 * W; t++) {                      /* where each worker fills */
        size_t c = b.at[t];
        b.at[t] = n[t & 1];
        n[t & 1] += c;
    }
    in = n[0];
    scene->tid = (uint32_t *)dvr__alloc_array(al, in, sizeof(uint32_t));
    scene->always = (uint32_t *)dvr__alloc_array(al, n[1], sizeof(uint32_t));
    b.key = (uint64_t *)dvr__alloc_array(al, in, sizeof(uint64_t));
    if (!scene->tid || !scene->always || !b.key) goto oom;
    b.tables = dvr__kd_tables(&b);
    if (b.tables) {
        b.vplace = (uint16_t *)dvr__alloc_array(al, scene->vertex_count, 6 * sizeof(uint16_t));
        if (!b.vplace) goto oom;
        dvr__parallel(W, dvr__kd_place_task, &b);
    }
    b.fill = 1;
    dvr__parallel(W, dvr__kd_share, &b);                   /* fill, with the keys */
    dvr__free(al, b.vplace);
    b.vplace = NULL;
    scene->tid_count = in;
    scene->always_count = n[1];
    dvr__kd_sort_all(b.key, scene->tid, in, W);
    dvr__kd_shape sh = { NULL, 0, b.key, leaf };
    dvr__kd_node(&sh, 0, in, 0, 0);                        /* count the nodes */
    if (sh.n >= UINT32_MAX - 1) goto oom;               /* node indices leave two marks free */
    scene->nodes = (dvr__node *)dvr__alloc_array(al, sh.n, sizeof(dvr__node));
    if (!scene->nodes) goto oom;
    scene->node_count = sh.n;
    sh.nodes = scene->nodes;
    sh.n = 0;
    dvr__kd_node(&sh, 0, in, 0, 0);
    scene->info.kdtree_nodes = scene->node_count;
    scene->info.kdtree_polygons = scene->tid_count;
    scene->info.kdtree_bytes = (scene->tid_count + scene->always_count) * sizeof(uint32_t)
                             + scene->node_count * sizeof(dvr__node);
    scene->info.bytes += scene->info.kdtree_bytes;
    goto done;
oom:
    r = dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory for the k-d tree "
                  "(%zu polygons)", n[0] + n[1]);
done:
    dvr__free(al, b.at);
    dvr__free(al, b.key);
    dvr__free(al, b.vplace);
    for (int a = 0; a < 3; a++) dvr__free(al, b.split[a]);
    return r;
}

/* The square of box [lo, hi]'s diagonal. */
static double dvr__diag2(const double lo[3], const double hi[3])
{
    return (hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]);
}

/* A polyhedral grid's longest cell diagonal, from the true per-cell boxes;
   HUGE_VAL (no culling rather than a wrong one) when out of memory. */
static double dvr__polyhedral_max_cell(const dvr_scene *scene, const dvr_grid *g)
{
    double *box = (double *)dvr__alloc_array(&scene->allocator, g->cell_count, 6 * sizeof(double)), best = 0;
    if (!box) return HUGE_VAL;
    for (size_t c = 0; c < 6 * g->cell_count; c++) box[c] = c % 6 < 3 ? HUGE_VAL : -HUGE_VAL;
    for (size_t f = 0; f < g->face_count; f++) {
        size_t a, e, cell[2];
        dvr__face_cells(g, f, &a, &e, &cell[0], &cell[1]);
        for (int side = 0; side < 2 && cell[side] != (size_t)-1; side++)
            for (size_t k = a; k < e; k++) {
                double q[3];
                dvr__grid_point(g, (size_t)dvr__read_index(g->face_points, g->index_type, k), q);
                dvr__widen(box + 6 * cell[side], 3, q);
            }
    }
    for (size_t c = 0; c < g->cell_count; c++) {
        double d = dvr__diag2(box + 6 * c, box + 6 * c + 3);
        if (d > best && isfinite(d)) best = d;
    }
    dvr__free(&scene->allocator, box);
    return sqrt(best);
}

/* A structured grid's longest drawn cell diagonal, squared, over a worker's share of its cells. */
typedef struct dvr__max_cell_work { const dvr__grid *G; int workers; double best[DVR_MAX_THREADS]; } dvr__max_cell_work;
static void dvr__max_cell_task(void *ctx, int t)
{
    dvr__max_cell_work *w = (dvr__max_cell_work *)ctx;
    const dvr__grid *G = w->G;
    const dvr_grid *g = &G->g;
    size_t stride[3], n = G->cell_count, c0 = n * (size_t)t / (size_t)w->workers, c1 = n * (size_t)(t + 1) / (size_t)w->workers;
    size_t ci = (size_t)g->ni - 1, cj = (size_t)g->nj - 1;
    double best = 0;
    dvr__strides(g, stride);
    for (size_t c = c0; c < c1; c++) {
        size_t i = c % ci, j = c / ci % cj, k = c / (ci * cj), b = i + stride[1] * j + stride[2] * k;
        double r[6] = { HUGE_VAL, HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL };
        if (dvr__cell_is_bad(G, c)) continue;
        for (int corner = 0; corner < 8; corner++) {       /* a drawn cell's are finite */
            double q[3];
            dvr__grid_point(g, b + (corner & 1) + ((corner & 2) ? stride[1] : 0) + ((corner & 4) ? stride[2] : 0), q);
            dvr__widen(r, 3, q);
        }
        double d = dvr__diag2(r, r + 3);
        if (d > best) best = d;
    }
    w->best[t] = best;
}

/* The longest cell diagonal of a grid (an upper bound for unstructured cells: twice the longest
   face, each face at most twice its longest triangle), a structured grid's on `threads` workers. */
static double dvr__grid_max_cell(const dvr_scene *scene, const dvr__grid *G, int threads)
{
    const dvr_grid *g = &G->g;
    double best = 0;
    if (g->kind == DVR_GRID_POLYHEDRAL) return dvr__polyhedral_max_cell(scene, g);
    if (g->kind == DVR_GRID_UNSTRUCTURED) {
        for (size_t t = 0; t < G->tri_count; t++) {
            float b[6];
            dvr__polygon_box(scene, ((uint64_t)(G - scene->grids) << DVR__GRID_SHIFT) | t, b);
            double lo[3] = { b[0], b[1], b[2] }, hi[3] = { b[3], b[4], b[5] }, d = dvr__diag2(lo, hi);
            if (d > best) best = d;
        }
        return 4 * sqrt(best);
    }
    if (!dvr__is_structured(g) || !G->cell_count) return 0;     /* surfaces have no cells */
    dvr__max_cell_work w = { G, threads < 1 ? 1 : threads > DVR_MAX_THREADS ? DVR_MAX_THREADS : threads, { 0 } };
    dvr__parallel(w.workers, dvr__max_cell_task, &w);
    for (int t = 0; t < w.workers; t++)
        if (w.best[t] > best) best = w.best[t];
    return sqrt(best);
}

/* ---- >>impl-frame ------------------------------------------------------ */
/* A render's state, and Procedure scan (paper Figure 1; ALGORITHM at the top): the driver and the
   loop nest on one screen, each step a function of the sections that follow, in call order. The
   extensions (>>impl-tf, >>impl-rules, >>impl-models, >>impl-preview) are reached through the few
   functions declared here. */

typedef struct dvr__tf {         /* the transfer function, ready for lookups */
    const dvr_tf_point *p;
    size_t n;
    double v0, inv_bin;          /* bins over [p[0].value, p[n-1].value] */
    int bins;
    int *bin_first;              /* per bin: the last point at or below its start */
} dvr__tf;

/* A y-active polygon: everything the scanlines need, set up once when the polygon enters the
   y-actives (>>impl-yactives). */
typedef struct dvr__active {
    uint64_t id;                 /* polygon ID: ties in screen-z are broken by it */
    double lx, ly;               /* lowest vertex (pixels): edges 0, 1 and the planes start here */
    double mx, my;               /* middle vertex: edge 2 starts here */
    double es[3];                /* dx/dy of edges 0 (lowest-highest), 1 (lowest-middle), 2 */
    double zl, zx, zy;           /* screen-z plane: zl + zx*(X-lx) + zy*(Y-ly) */
    double ql, qx, qy;           /* the same for q (>>impl-yactives) */
    double zrow, qrow;           /* the planes at X = 0 on this scanline */
    float zlo, zhi, slo, shi;    /* ranges of z and of the scalar at the vertices, rounded outwards */
    float nrm[3];                /* surfaces: the unit normal, in the view's frame */
    int ylast;                   /* last scanline it covers */
    int xfirst, xlast;           /* this scanline's pixel span */
    uint16_t grid;               /* grid index; grid_count means the restrict box */
    unsigned char kind;          /* DVR__FACE_* */
    unsigned char data;          /* carries scalar values (not a box face or surface) */
} dvr__active;

static float dvr__float_down(double v)
{
    float f = (float)v;
    return (double)f > v ? nextafterf(f, -HUGE_VALF) : f;
}

static float dvr__float_up(double v)
{
    float f = (float)v;
    return (double)f < v ? nextafterf(f, HUGE_VALF) : f;
}

enum { DVR__FACE_INTERIOR = 0, DVR__FACE_ENTER, DVR__FACE_LEAVE, DVR__FACE_SURFACE, DVR__FACE_MODEL };

/* An x-active: one polygon at the current pixel. */
typedef struct dvr__xactive {
    double z;                    /* screen-z at the pixel centre */
    double q;
    uint64_t id;
    int a;                       /* index into the y-actives */
} dvr__xactive;

/* The render's state. Everything a render allocates hangs off it and is freed by dvr__frame_free;
   the counters feed dvr_render_stats. */
typedef struct dvr__frame {
    const dvr_scene *scene;
    const dvr_render_desc *desc;
    dvr_image *image;
    int W, H;
    dvr_render_stats stats;
    size_t bytes_now;            /* allocated now (stats.peak_bytes: the most) */
    const dvr_allocator *user_alloc;
    /* view (>>impl-view) */
    int ortho;
    int transform;               /* dvr_transform (>>impl-view) */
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
    unsigned char *outcode;      /* with a restrict box, per vertex: bit a set where its coordinate a is
                                    below the Vbb, bit a + 3 where above (dvr__face_outside_box) */
    int boundary_behind_eye;     /* a boundary polygon crossed the near plane */
    /* threads (>>impl-threads) */
    int threads;                 /* workers, the calling thread included */
    struct dvr__work *work;      /* one per worker; dvr__parallel (>>impl-util) runs them */
    size_t unit_count;           /* units of polygons (>>impl-ybuckets) */
    int64_t *row_cost;           /* active polygons per scanline (H + 1) */
    int64_t *row_width;          /* the sum of their widths (H + 1): the band balance */
    size_t max_active;           /* the most on any scanline: sizes the buffers */
    int band_count;              /* bands of scanlines; 0: DVR__BANDS_PER_WORKER each */
    int *band_start;             /* band_count + 1 */
    int next_band, rows_done, cancel;
#ifndef DVR_NO_THREADS
    pthread_mutex_t lock;        /* guards next_band, rows_done, cancel */
#endif
    dvr__tf tf;
    double eps;                  /* transparency_epsilon */
    int rule;                    /* dvr_segment_rule, resolved */
    double *psi_table;           /* DVR_SEGMENT_RULE_TABLE: DVR__PSI_TABLE^2 entries */
    /* y-buckets (>>impl-ybuckets) */
    int ybucket_pass;            /* the pass the workers run: 1 counts, 2 fills */
    size_t *ybucket_start;       /* H + 1 */
    uint64_t *ybucket_ids;
    int32_t *ybucket_last;       /* per ID: the last row its bounding box reaches */
    struct dvr__range *ranges;   /* the k-d tree's possibly-visible list, or NULL */
    size_t range_count;          /* (when ranges is not NULL) */
    /* previews (>>impl-preview) */
    int preview;                 /* dvr_preview */
    double preview_below;        /* a node error below this: drawn by its model */
    double box_pixels;           /* model boxes larger on screen are split */
    unsigned char *modelled;     /* per node: 1 if drawn by its model in this render */
    float *mcorner;              /* per node: the corners it is drawn with (8) */
    struct dvr__mbox *mbox;      /* the boxes drawn for them */
    size_t mbox_count, mbox_cap;
    double eye[3];               /* perspective: the eye, in world coordinates */
} dvr__frame;

/* The state of one band of scanlines (>>impl-yactives, >>impl-xactives, >>impl-pixel). A band reads
   the frame and writes only itself and its rows of the image, so bands can run side by side. */
typedef struct dvr__band {
    dvr__frame *f;
    dvr__active *ya;
    size_t ya_count, ya_cap;
    int *xbucket_start;          /* W + 1 */
    int *xbucket_items;          /* indices into ya, by first pixel */
    dvr__xactive *xa;
    size_t xa_count;
    int *inside;                 /* per grid: boundary crossings, enter - leave */
    uint64_t fragments, segments, pixels_terminated;
    /* previews (>>impl-preview): the sight line, world = ray_o + g(z_s) ray_d, its model region */
    double ray_o[3], ray_d[3];
    int model_unknown;           /* 1: look the region up before the next segment */
    long model_node;             /* the node whose model applies; -1: full detail */
    double model_r[6];           /* its region */
    /* the last model segment's back end: at x-active model_k, node model_last's value model_v */
    size_t model_k;
    long model_last;             /* -1: none */
    double model_v;
    uint64_t model_lookups;
} dvr__band;

/* A preview's model box (>>impl-preview): its 12 triangles are polygons of the restrict box's
   "grid" with local IDs 12 (b + 1) + t, drawn like any polygon. */
#define DVR__MBOX_UNIT 64        /* model boxes per unit of y-bucket work */
typedef struct dvr__mbox {
    double r[6];                 /* the box */
    double nr[6];                /* its node's region (the model's frame) */
    uint32_t node;
    float screen[8][3];          /* its corners on screen, as the per-vertex array */
} dvr__mbox;

/* The textbook transform, for comparisons (>>impl-transforms). */
static void dvr__transform_standard(const dvr__frame *f, const double p[3], float out[3]);

/* The seams to the extensions. A segment's colour by the segment rule (>>impl-rules), which may
   remember something from the pixel's last segment: */
typedef struct dvr__seg_cache {
    double v, tf[4];             /* the transfer function at value v ... */
    size_t ix;                   /* ... and its control-point count there */
    int ok;                      /* 0: nothing remembered yet */
} dvr__seg_cache;
static void dvr__segment_rgba(const dvr__frame *f, dvr__seg_cache *c, double va, double vb, double L,
                              double out_rgba[4]);
static void dvr__int_psi_table_build(double *table, int n);   /* the table rule's table */
/* A preview's segments in a model region take their end values from the model (>>impl-preview). */
static void dvr__preview_ray(const dvr__frame *f, dvr__band *b, int x, int y);
static void dvr__ybuckets_mboxes(struct dvr__work *w, int pass, size_t bx0, size_t bx1);
static double dvr__preview_face_value(const dvr__frame *f, const dvr__band *b, uint64_t id, double z);
static int dvr__preview_segment_ends(dvr__band *b, size_t k, double L, double *va, double *vb);

/* One worker's share of each stage. */
typedef struct dvr__work {
    dvr__frame *f;
    int index, count;            /* this worker, of how many */
    size_t *rows;                /* y-buckets: pass 1 counts per scanline, pass 2 fill positions */
    int64_t *active;             /* y-buckets: +1 at a polygon's first row, -1 after its last */
    int64_t *cost;               /* the same, weighted by the polygon's width in pixels */
    uint64_t polygons_total, polygons_behind_eye;
    int boundary_behind_eye;
    dvr__band band;              /* scanlines */
    dvr_result result;
    dvr_error error;
} dvr__work;

/* The render's allocations carry their size in 16 bytes before them, for the peak-bytes count. */
static void *dvr__frame_alloc(dvr__frame *f, size_t count, size_t size)
{
    size_t n;
    if (!dvr__mul_size(count, size, &n) || n > SIZE_MAX - 16) return NULL;
    unsigned char *p = (unsigned char *)dvr__alloc(f->user_alloc, n + 16);
    if (!p) return NULL;
    memcpy(p, &n, sizeof n);
    f->bytes_now += n;
    if (f->bytes_now > f->stats.peak_bytes) f->stats.peak_bytes = f->bytes_now;
    return p + 16;
}

static void dvr__frame_release(dvr__frame *f, void *ptr)
{
    if (!ptr) return;
    unsigned char *p = (unsigned char *)ptr - 16;
    size_t n;
    memcpy(&n, p, sizeof n);
    f->bytes_now -= n;
    dvr__free(f->user_alloc, p);
}

static void dvr__frame_free(dvr__frame *f)
{
    void *own[] = { f->screen, f->outcode, f->tf.bin_first, f->psi_table, f->ybucket_start, f->ybucket_ids,
                    f->ybucket_last, f->ranges, f->modelled, f->mcorner, f->mbox, f->row_cost,
                    f->row_width, f->band_start };
    for (size_t i = 0; i < sizeof own / sizeof *own; i++) dvr__frame_release(f, own[i]);
    for (int t = 0; f->work && t < f->threads; t++) {
        dvr__work *w = &f->work[t];
        void *per[] = { w->rows, w->active, w->cost, w->band.ya, w->band.xbucket_start,
                        w->band.xbucket_items, w->band.xa, w->band.inside };
        for (size_t i = 0; i < sizeof per / sizeof *per; i++) dvr__frame_release(f, per[i]);
    }
    dvr__frame_release(f, f->work);
}

static dvr_result dvr__tf_prepare(dvr__frame *f, dvr_error *err);        /* >>impl-tf */
#define DVR__PSI_TABLE 256       /* DVR_SEGMENT_RULE_TABLE: entries per axis */

/* A frame for one render (desc resolved by dvr_render_desc_resolve): workers, screen array. */
static dvr_result dvr__frame_init(dvr__frame *f, const dvr_scene *scene, const dvr_render_desc *desc,
                                  dvr_image *image, dvr_error *err)
{
    *f = (dvr__frame){ .scene = scene, .desc = desc, .image = image, .W = image->width,
                       .H = image->height, .user_alloc = &scene->allocator,
                       .stats = { .width = image->width, .height = image->height },
                       .eps = desc->transparency_epsilon < 0 ? 0 : desc->transparency_epsilon,
                       .preview = desc->preview, .rule = desc->segment_rule,
                       .threads = desc->thread_count };
#ifdef DVR_NO_THREADS
    f->threads = 1;
#else
    if (f->threads > 1 && pthread_mutex_init(&f->lock, NULL) != 0) f->threads = 1;
#endif
    f->work = (dvr__work *)dvr__frame_alloc(f, (size_t)f->threads, sizeof(dvr__work));
    for (int t = 0; f->work && t < f->threads; t++)
        f->work[t] = (dvr__work){ .f = f, .index = t, .count = f->threads, .band.f = f };
    f->screen = (float *)dvr__frame_alloc(f, scene->vertex_count, 3 * sizeof(float));
    if (desc->view.has_restrict_box)
        f->outcode = (unsigned char *)dvr__frame_alloc(f, scene->vertex_count + 1, 1);
    if (!f->work || !f->screen || (desc->view.has_restrict_box && !f->outcode))
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for %zu screen vertices",
                         scene->vertex_count);
    f->stats.bytes_vertices = scene->vertex_count * (3 * sizeof(float) + (f->outcode ? 1 : 0));
    f->stats.threads = f->threads;
    return DVR_OK;
}

/* The steps, defined below in this order. */
static void dvr__view_setup(dvr__frame *f);                                 /* §6 */
static void dvr__view_transform(dvr__frame *f);                             /* 1 */
static dvr_result dvr__ybuckets_build(dvr__frame *f, dvr_error *err);       /* 2 */
static void dvr__band_gather(dvr__band *b, int y0);                         /* 3 */
static dvr_result dvr__yactives_update(dvr__band *b, int y, dvr_error *err); /* 4a */
static void dvr__xbuckets_build(dvr__band *b, int y);                       /* 4b */
static void dvr__xactives_update(dvr__band *b, int x);                      /* 4d */
static void dvr__pixel_composite(dvr__band *b, int x, int y);               /* 4d */
static dvr_result dvr__scanlines(dvr__frame *f, dvr_error *err);   /* 3, 4 (>>impl-threads) */
static int dvr__band_row_done(dvr__band *b);

/* The driver: paper Figure 1, one call per step. */
static dvr_result dvr__scan(dvr__frame *f, dvr_error *err)
{
    dvr_result r;
    double t0 = dvr__seconds(), t1, t2, t3;
    dvr__view_setup(f);
    if ((r = dvr__tf_prepare(f, err)) != DVR_OK) return r;
    dvr__view_transform(f);                                  /* 1: world to screen */
    t1 = dvr__seconds();
    if ((r = dvr__ybuckets_build(f, err)) != DVR_OK) return r; /* 2: y-buckets */
    t2 = dvr__seconds();
    r = dvr__scanlines(f, err);                              /* 3, 4: the bands of scanlines */
    t3 = dvr__seconds();
    f->stats.seconds_transform = t1 - t0;
    f->stats.seconds_ybuckets = t2 - t1 - f->stats.seconds_hierarchy;
    f->stats.seconds_scanlines = t3 - t2;
    f->stats.seconds_total = t3 - t0 - f->stats.seconds_hierarchy;
    return r;
}

/* Steps 3 and 4 for scanlines y0 .. y1-1 of one band (>>impl-threads): the paper's loop nest. */
static dvr_result dvr__band_scan(dvr__band *b, int y0, int y1, dvr_error *err)
{
    const dvr__frame *f = b->f;
    dvr_result r;
    dvr__band_gather(b, y0);                                      /* 3: the y-actives at y0 */
    for (int y = y0; y < y1; y++) {                               /* 4: each scanline */
        if ((r = dvr__yactives_update(b, y, err)) != DVR_OK) return r;  /* 4a */
        dvr__xbuckets_build(b, y);                                /* 4b */
        b->xa_count = 0;                                          /* 4c */
        for (int x = 0; x < f->W; x++) {                          /* 4d: each pixel */
            dvr__xactives_update(b, x);
            dvr__pixel_composite(b, x, y);
        }
        if (!dvr__band_row_done(b)) return dvr__fail(err, DVR_ERROR_CANCELLED, "render: cancelled");
    }
    return DVR_OK;
}

/* ---- >>impl-view ------------------------------------------------------- */
/* Paper §6, the numerically stable perspective. With (x_v, y_v, z_v) the point after centring the
   Vbb at the origin and rotating, (x_t, y_t, z_t) the user translation, e_o the eye distance, d the
   Vbb diagonal, h_s the image height and s the scale:

       e_s = e_o * s * h_s / d                                       (1)
       x_s = e_s (x_v + x_t) / (e_o - z_t - z_v)                     (2)
       y_s = e_s (y_v + y_t) / (e_o - z_t - z_v)
       z_s = e_s z_v e_o / ((e_o - z_t)(e_o - z_t - z_v))

   so the Vbb's centre has z_s = 0, where floats are densest, and z_s grows towards the eye. With
   A = e_o - z_t and w = A - z_v (the depth in front of the eye), z_s = K z_v / w with
   K = e_s e_o / A, and z_s + K = K A / w is proportional to 1/w. Hence:
   - on a planar triangle 1/w, so z_s, is linear in screen x and y, and so is scalar / w, so
     q = scalar * (z_s + K): the scalar at a pixel is q / (z_s + K), perspective-correct;
   - eq. (3): z_v2 - z_v1 = e_o e_s (z_s2 - z_s1) / ((K + z_s2)(K + z_s1)).
   Eq. (4) divides by cos(theta) of the sight line: through screen point (x_s, y_s), from the
   image centre, 1/cos(theta) = sqrt(1 + (x_s^2 + y_s^2) / e_s^2), the paper's value, once a pixel.
   Orthographic: x_s = m (x_v + x_t), z_s = m z_v, m = s h_s / d, and lengths are dz_s / m. */

#define DVR__NEAR_PLANE 0.01     /* vertices nearer the eye than this times e_o are dropped */
#define DVR__NEAR_MARGIN 0.05    /* the Vbb must stay this times e_o in front of the eye */

/* The one coverage test of a screen rectangle (y-buckets, quads, k-d tree nodes): the pixel centres
   c + 0.5 (c = 0 .. n-1) in [lo, hi), widened at each end by DVR__COVER_EPS (1 + |end|), more than
   the per-vertex array's float rounding, so no centre the exact polygon covers is missed:
   [*first, *last], or 0 if none. */
#define DVR__COVER_EPS 1e-6
static inline int dvr__centres(double lo, double hi, int n, int *first, int *last)
{
    double a = ceil(lo - DVR__COVER_EPS * (1 + fabs(lo)) - 0.5);
    double b = ceil(hi + DVR__COVER_EPS * (1 + fabs(hi)) - 0.5) - 1;
    if (a < 0) a = 0;
    if (b > n - 1) b = n - 1;
    if (!(a <= b)) return 0;
    *first = (int)a;
    *last = (int)b;
    return 1;
}

/* The bounding rectangle of n screen points (x, y): xmin, ymin, xmax, ymax. */
static inline void dvr__screen_rect(const float *const *v, int n, double r[4])
{
    r[0] = r[2] = v[0][0];
    r[1] = r[3] = v[0][1];
    for (int k = 1; k < n; k++) {
        if (v[k][0] < r[0]) r[0] = v[k][0];
        if (v[k][0] > r[2]) r[2] = v[k][0];
        if (v[k][1] < r[1]) r[1] = v[k][1];
        if (v[k][1] > r[3]) r[3] = v[k][1];
    }
}

/* The Vbb (the scene's bounds, clipped to the restrict box if any), and the centre c and diagonal
   d of the box the view is framed on: the Vbb, or the view box. */
static void dvr__view_vbb(const dvr_scene *scene, const dvr_view *v, double vbb[6], double c[3], double *d)
{
    memcpy(vbb, scene->info.bounds, 6 * sizeof(double));
    if (v->has_restrict_box)
        for (int i = 0; i < 3; i++) {
            if (v->restrict_box[i] > vbb[i]) vbb[i] = v->restrict_box[i];
            if (v->restrict_box[i + 3] < vbb[i + 3]) vbb[i + 3] = v->restrict_box[i + 3];
        }
    const double *frame = v->has_view_box ? v->view_box : vbb;
    *d = 0;
    for (int i = 0; i < 3; i++) {
        double e = frame[i + 3] - frame[i];
        c[i] = 0.5 * (frame[i] + frame[i + 3]);
        *d += e * e;
    }
    *d = sqrt(*d);
}

/* The frame's view constants from the (resolved) view. */
static void dvr__view_setup(dvr__frame *f)
{
    const dvr_view *v = &f->desc->view;
    double s = v->scale;
    f->ortho = v->projection == DVR_PROJECTION_ORTHOGRAPHIC;
    f->transform = f->ortho ? DVR_TRANSFORM_STABLE : v->transform;
    f->has_box = v->has_restrict_box != 0;
    dvr__view_vbb(f->scene, v, f->vbb, f->c, &f->d);
    /* R = Rz * Ry * Rx: about X first, then Y, then Z */
    double rx = v->rotate[0] * (3.14159265358979323846 / 180.0), cx = cos(rx), sx = sin(rx);
    double ry = v->rotate[1] * (3.14159265358979323846 / 180.0), cy = cos(ry), sy = sin(ry);
    double rz = v->rotate[2] * (3.14159265358979323846 / 180.0), cz = cos(rz), sz = sin(rz);
    f->R[0] = cz * cy; f->R[1] = cz * sy * sx - sz * cx; f->R[2] = cz * sy * cx + sz * sx;
    f->R[3] = sz * cy; f->R[4] = sz * sy * sx + cz * cx; f->R[5] = sz * sy * cx - cz * sx;
    f->R[6] = -sy;     f->R[7] = cy * sx;                f->R[8] = cy * cx;
    memcpy(f->t, v->translate, sizeof f->t);
    f->pixels_per_unit = s * (double)f->H / f->d;
    f->eo = v->eye_distance;
    f->es = f->eo * s * (double)f->H / f->d;                 /* eq. (1) */
    f->A = f->eo - f->t[2];
    f->K = f->es * f->eo / f->A;
    f->near_w = DVR__NEAR_PLANE * f->eo;
    for (int i = 0; i < 3; i++)              /* the eye: view (-x_t, -y_t, A), back to world */
        f->eye[i] = f->c[i] - f->R[i] * f->t[0] - f->R[3 + i] * f->t[1] + f->R[6 + i] * f->A;
}

/* World to screen, eq. (2), in double; x, y in image pixels (origin at the lower left corner).
   Returns 0 for a point at or behind the near plane. */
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
        if (!(w > f->near_w)) {
            out[0] = out[1] = out[2] = NAN;
            return 0;
        }
        double inv = f->es / w;
        out[0] = 0.5 * f->W + (xv + f->t[0]) * inv;
        out[1] = 0.5 * f->H + (yv + f->t[1]) * inv;
        out[2] = f->K * zv / w;
    }
    return 1;
}

/* The same in floats (the per-vertex array); the textbook transform (>>impl-transforms). */
static void dvr__view_project_f(const dvr__frame *f, const double p[3], float out[3])
{
    double d[3];
    if (f->transform == DVR_TRANSFORM_STANDARD) {
        dvr__transform_standard(f, p, out);
        return;
    }
    dvr__view_project(f, p, d);
    for (int k = 0; k < 3; k++) out[k] = (float)d[k];
}

/* Step 1, worker t's range of the vertices of all grids. */
static void dvr__view_transform_task(void *frame, int t)
{
    const dvr__frame *f = (const dvr__frame *)frame;
    const dvr__work *w = &f->work[t];
    const dvr_scene *scene = f->scene;
    size_t n = scene->vertex_count, v0 = n * (size_t)w->index / (size_t)w->count,
           v1 = n * (size_t)(w->index + 1) / (size_t)w->count;
    for (size_t gi = 0, lo, hi; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        float *out = f->screen + 3 * G->vertex_offset;
        unsigned char *code = f->outcode ? f->outcode + G->vertex_offset : NULL;
        if (!dvr__grid_share(G, v0, v1, &lo, &hi)) continue;
        for (size_t v = lo; v < hi; v++) {
            double p[3];
            dvr__grid_point(&G->g, v, p);
            if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
                out[3 * v] = out[3 * v + 1] = out[3 * v + 2] = (float)NAN;
            else
                dvr__view_project_f(f, p, out + 3 * v);
            if (code) {                      /* (a coordinate that is not finite sets neither bit) */
                unsigned c = 0;
                for (int a = 0; a < 3; a++) c |= (p[a] < f->vbb[a] ? 1u : 0u) << a | (p[a] > f->vbb[a + 3] ? 8u : 0u) << a;
                code[v] = (unsigned char)c;
            }
        }
    }
}

/* Step 1: every vertex of every grid, and the restrict box's corners. */
static void dvr__view_transform(dvr__frame *f)
{
    dvr__parallel(f->threads, dvr__view_transform_task, f);
    if (!f->has_box) return;
    const float *v[8];
    for (int c = 0; c < 8; c++) {
        double p[3];
        dvr__box_corner(f->vbb, c, p);
        dvr__view_project_f(f, p, f->box_screen[c]);
        v[c] = f->box_screen[c];
    }
    dvr__screen_rect(v, 8, f->box_rect);
}

/* Screen position of vertex v of grid `grid` (or of box corner v). */
static const float *dvr__screen_vertex(const dvr__frame *f, int grid, size_t v)
{
    if ((size_t)grid == f->scene->grid_count) return f->box_screen[v];
    return f->screen + 3 * (f->scene->grids[grid].vertex_offset + v);
}

/* ---- >>impl-cull ------------------------------------------------------- */
/* Paper §5.2, at render time: the k-d tree traversed against the view and the restrict box gives
   the possibly-visible ranges of Tid. A subtree is dropped when its region is outside the view
   frustum, or its image holds no pixel centre, or it is farther from the Vbb than the longest cell
   diagonal (a face that far bounds no cell that reaches the Vbb). A subtree wholly inside both, a
   leaf, or one of fewer than DVR__KD_CUTOFF polygons is taken whole. The boundary list comes first
   and is never culled. */

/* A range of Tid, or of the boundary list, to be bucketed. */
typedef struct dvr__range { const uint32_t *ids; size_t count; int boundary; } dvr__range;

typedef struct dvr__cull {
    const dvr__frame *f;
    dvr__range *out;
    size_t n, cap;
    double near_box[6];          /* the Vbb grown by the longest cell diagonal */
} dvr__cull;

/* Where a world box lies: 0 outside the view (or the grown Vbb), 2 inside both, 1 in between. */
static int dvr__cull_test(const dvr__cull *c, const double r[6])
{
    const dvr__frame *f = c->f;
    double lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL };
    int in_box = 1;
    for (int k = 0; k < 3; k++) {
        if (r[k + 3] < c->near_box[k] || r[k] > c->near_box[k + 3]) return 0;
        if (r[k] < c->near_box[k] || r[k + 3] > c->near_box[k + 3]) in_box = 0;
    }
    for (int k = 0; k < 8; k++) {
        double p[3], q[3];
        dvr__box_corner(r, k, p);
        if (!dvr__view_project(f, p, q)) return 1;      /* too close to tell: look inside */
        for (int a = 0; a < 2; a++) {
            if (q[a] < lo[a]) lo[a] = q[a];
            if (q[a] > hi[a]) hi[a] = q[a];
        }
    }
    /* the box's image lies in the rectangle of its corners' images; if that holds no pixel centre,
       no polygon inside covers one (off the image, or a boundary layer's sub-pixel cells afar) */
    int c0, c1;
    if (!dvr__centres(lo[0], hi[0], f->W, &c0, &c1) || !dvr__centres(lo[1], hi[1], f->H, &c0, &c1)) return 0;
    return in_box && lo[0] >= 0 && hi[0] <= f->W && lo[1] >= 0 && hi[1] <= f->H ? 2 : 1;
}

/* Appends a range, merged with the last one when adjacent; 0 when the list is full. */
static int dvr__cull_add(dvr__cull *c, const uint32_t *ids, size_t count)
{
    const dvr_scene *scene = c->f->scene;
    int boundary = ids >= scene->always && ids < scene->always + scene->always_count;
    dvr__range *last = &c->out[c->n ? c->n - 1 : 0];
    if (!count) return 1;
    if (c->n && last->ids + last->count == ids && last->boundary == boundary) {
        last->count += count;
        return 1;
    }
    if (c->n == c->cap) return 0;
    c->out[c->n++] = (dvr__range){ ids, count, boundary };
    return 1;
}

/* §5.2's traversal of node `v` whose subtree ends at `end`, region r. */
static int dvr__cull_node(dvr__cull *c, size_t v, size_t end, const double r[6], int depth)
{
    const dvr_scene *scene = c->f->scene;
    const dvr__node *nd = &scene->nodes[v];
    size_t left = v + 1, right = nd->right;
    int where = dvr__cull_test(c, r);
    if (where == 0) return 1;
    size_t left_end = right ? scene->nodes[right].begin : end;
    size_t own_end = nd->has_left ? scene->nodes[left].begin : left_end;
    if (where == 2 || (!nd->has_left && !right) || end - nd->begin < DVR__KD_CUTOFF)
        return dvr__cull_add(c, scene->tid + nd->begin, end - nd->begin);
    if (!dvr__cull_add(c, scene->tid + nd->begin, own_end - nd->begin)) return 0;
    double rl[6], rr[6];
    dvr__kd_halves(r, depth % 3, rl, rr);
    if (nd->has_left && !dvr__cull_node(c, left, left_end, rl, depth + 1)) return 0;
    return !right || dvr__cull_node(c, right, end, rr, depth + 1);
}

static int dvr__preview_select(dvr__cull *c);           /* >>impl-preview */

/* The possibly-visible list: the boundary list, then the culled Tid ranges. Returns the number of
   ranges, or (size_t)-1 when out of memory. */
static size_t dvr__kdtree_visible(dvr__frame *f, dvr__range **out)
{
    const dvr_scene *scene = f->scene;
    dvr__cull c = { f, NULL, 0, scene->node_count + 2, { 0 } };
    c.out = (dvr__range *)dvr__frame_alloc(f, c.cap, sizeof(dvr__range));
    *out = c.out;                            /* the frame frees it, whatever happens below */
    if (!c.out) return (size_t)-1;
    for (int k = 0; k < 3; k++) {
        c.near_box[k] = f->has_box ? f->vbb[k] - scene->max_cell : -HUGE_VAL;
        c.near_box[k + 3] = f->has_box ? f->vbb[k + 3] + scene->max_cell : HUGE_VAL;
    }
    dvr__cull_add(&c, scene->always, scene->always_count);
    if (f->preview) {                        /* a preview's own traversal */
        if (!dvr__preview_select(&c)) return (size_t)-1;
    } else if (scene->node_count)
        dvr__cull_node(&c, 0, scene->tid_count, scene->info.bounds, 0);
    return c.n;
}

/* ---- >>impl-ybuckets --------------------------------------------------- */
/* Paper §3.2 and §4: each triangle goes to the y-bucket of the lowest scanline whose pixel centre
   it covers. Pass 1 counts per scanline, the counts become offsets into one array, and pass 2
   recomputes each triangle's scanline (cheaper than storing it) and stores its ID. A triangle is
   dropped when its bounding box holds no pixel centre, when it lies outside the restrict box, or
   when a vertex is at or behind the near plane (counted; only a restrict box allows that). A
   boundary polygon there is an error: the sight lines' inside/outside counts would start wrong. */

/* With a restrict box, an interior face can be dropped when neither of its cells reaches into the
   Vbb: no sight line needs it, to be inside the box or for the value where it enters the box. The
   test: the bounding box of the face and of the far faces of its two cells misses the Vbb, that
   is, all 12 points lie beyond one side of it (their outcodes, from step 1, share a bit). */
static int dvr__face_outside_box(const dvr__frame *f, const dvr__grid *G, int a, size_t base)
{
    size_t stride[3];
    dvr__strides(&G->g, stride);
    size_t su = stride[dvr__axis_u[a]], sv = stride[dvr__axis_v[a]];
    const unsigned char *code = f->outcode + G->vertex_offset;
    unsigned out = 0x3f;                      /* the sides of the Vbb all its points lie beyond */
    for (int k = 0; k < 12 && out; k++) {     /* the face, and the far faces of its two cells */
        size_t b = k < 4 ? base : k < 8 ? base + stride[a] : base - stride[a];
        int q = k & 3;
        out &= code[b + (q == 1 || q == 2 ? su : 0) + (q >= 2 ? sv : 0)];
    }
    return out != 0;
}

/* 1 if a quad's four (finite) screen vertices bound no pixel centre, so neither of its triangles
   can cover one; 0 otherwise, and for a vertex behind the near plane (then the careful path). */
static int dvr__quad_misses(const dvr__frame *f, const float *a, const float *b, const float *c, const float *d)
{
    const float *v[4] = { a, b, c, d };
    double r[4];
    int c0, c1;
    dvr__screen_rect(v, 4, r);
    if (!(r[0] == r[0]) || !(r[1] == r[1]) || !(r[2] == r[2]) || !(r[3] == r[3])) return 0;
    return !dvr__centres(r[0], r[2], f->W, &c0, &c1) || !dvr__centres(r[1], r[3], f->H, &c0, &c1);
}

/* Files one triangle: pass 1 counts it into its first scanline and into the active-row histogram,
   pass 2 stores its ID. Its rows and columns are those of the pixel centres in its bounding box. */
static void dvr__ybucket_put(dvr__work *w, int pass, const float *p0, const float *p1, const float *p2,
                             uint64_t id, int boundary)
{
    dvr__frame *f = w->f;
    const float *v[3] = { p0, p1, p2 };
    const double *box = f->box_rect;
    double r[4];
    int x0, x1, y0, y1;
    if (pass == 1) w->polygons_total++;
    if (isnan(p0[0]) || isnan(p1[0]) || isnan(p2[0])) {
        /* behind the eye (or a surface point that is not finite) */
        if (pass == 1) {
            w->polygons_behind_eye++;
            if (boundary) w->boundary_behind_eye = 1;
        }
        return;
    }
    dvr__screen_rect(v, 3, r);
    if (!dvr__centres(r[0], r[2], f->W, &x0, &x1)
        || !dvr__centres(r[1], r[3], f->H, &y0, &y1)) return;
    /* with a restrict box, nothing off its screen rectangle is drawn; boundary faces stay wherever
       the box is on screen: they tell whether the sight line is inside the grid where it enters */
    if (f->has_box && (r[2] < box[0] || r[0] > box[2] || r[3] < box[1] || r[1] > box[3])) return;
    if (pass == 1) {
        w->rows[y0 + 1]++;
        w->active[y0]++;
        w->active[y1 + 1]--;
        w->cost[y0] += x1 - x0 + 1;      /* pixels a row of it may cover: the band balance */
        w->cost[y1 + 1] -= x1 - x0 + 1;
    } else {
        f->ybucket_last[w->rows[y0]] = y1;
        f->ybucket_ids[w->rows[y0]++] = id;
    }
}

/* The y-buckets' view of the scene's polygons (dvr__scene_polygons). */
typedef struct dvr__yb { dvr__work *w; int pass; } dvr__yb;
static void dvr__ybucket_face(void *user, const dvr__grid *G, int gi, int a, size_t base, int sides)
{
    dvr__yb *y = (dvr__yb *)user;
    const dvr__frame *f = y->w->f;
    const float *sv = f->screen + 3 * G->vertex_offset;
    size_t q[4], v[3];
    /* most faces of a fine grid cover no pixel centre: test the quad once before its two triangles */
    dvr__face_triangle(&G->g, base, a, 0, q);               /* v00, v10, v11 */
    q[3] = q[0] + q[2] - q[1];                               /* v01 */
    if ((f->has_box && sides == 3 && dvr__face_outside_box(f, G, a, base))
        || dvr__quad_misses(f, sv + 3 * q[0], sv + 3 * q[1], sv + 3 * q[2], sv + 3 * q[3])) {
        if (y->pass == 1) y->w->polygons_total += 2;
        return;
    }
    for (int half = 0; half < 2; half++) {
        dvr__face_triangle(&G->g, base, a, half, v);
        dvr__ybucket_put(y->w, y->pass, sv + 3 * v[0], sv + 3 * v[1], sv + 3 * v[2],
                         dvr__polygon_id(gi, base, a, half), sides != 3);
    }
}

static void dvr__ybucket_tri(void *user, const dvr__grid *G, int gi, size_t t, int boundary)
{
    dvr__yb *y = (dvr__yb *)user;
    const float *sv = y->w->f->screen + 3 * G->vertex_offset;
    const float *p[3];
    for (int k = 0; k < 3; k++) p[k] = sv + 3 * dvr__tri_vertex(G, t, k);
    dvr__ybucket_put(y->w, y->pass, p[0], p[1], p[2], ((uint64_t)gi << DVR__GRID_SHIFT) | t,
                     boundary && G->g.kind != DVR_GRID_SURFACE);
}

/* Files the polygons of a list of IDs, all boundary polygons (and surfaces) or all interior ones:
   only their vertices are decoded. */
static void dvr__ybuckets_ids(dvr__work *w, int pass, const uint32_t *ids, size_t n, int boundary)
{
    const dvr__frame *f = w->f;
    dvr__yb y = { w, pass };
    for (size_t i = 0; i < n; i++) {
        size_t local;
        int gi = dvr__entry_grid(f->scene, ids[i], &local);
        const dvr__grid *G = &f->scene->grids[gi];
        if (dvr__is_structured(&G->g))       /* a face: both its triangles */
            dvr__ybucket_face(&y, G, gi, (int)(local % 3), local / 3, boundary ? 0 : 3);
        else
            dvr__ybucket_tri(&y, G, gi, local, boundary);
    }
}

/* The y-buckets' units of work, in a fixed order: the polygons (the k-d tree's possibly-visible
   ranges, DVR__TRI_UNIT IDs to a unit, or else the scene's own units, >>impl-polygons), a preview's
   model boxes (DVR__MBOX_UNIT to a unit) and the restrict box (one unit). A worker takes a
   contiguous range of units, so the polygons of each y-bucket come out in the same order for any
   number of workers. One pass over units [u0, u1); returns the number of units (pass 0 counts). */
static size_t dvr__ybuckets_units(dvr__work *w, int pass, size_t u0, size_t u1)
{
    const dvr__frame *f = w->f;
    const dvr_scene *scene = f->scene;
    size_t u = 0;
    if (f->ranges) {                         /* the k-d tree's possibly-visible list */
        for (size_t r = 0; r < f->range_count && u < u1; r++) {
            const dvr__range *rg = &f->ranges[r];
            for (size_t lo = 0; lo < rg->count; lo += DVR__TRI_UNIT, u++) {
                size_t n = rg->count - lo < DVR__TRI_UNIT ? rg->count - lo : DVR__TRI_UNIT;
                if (u >= u0 && u < u1) dvr__ybuckets_ids(w, pass, rg->ids + lo, n, rg->boundary);
            }
        }
    } else {                                 /* every polygon, from the lattices and lists */
        dvr__yb y = { w, pass };
        u = dvr__scene_units(scene);
        if (u0 < u) dvr__scene_polygons(scene, u0, u1 < u ? u1 : u, dvr__ybucket_face, dvr__ybucket_tri, &y);
    }
    for (size_t bx = 0; bx < f->mbox_count; bx += DVR__MBOX_UNIT, u++)   /* a preview's model boxes */
        if (u >= u0 && u < u1)
            dvr__ybuckets_mboxes(w, pass, bx, bx + DVR__MBOX_UNIT < f->mbox_count ? bx + DVR__MBOX_UNIT : f->mbox_count);
    if (f->has_box && u >= u0 && u < u1) {   /* the restrict box */
        for (uint64_t local = 0; local < DVR__BOX_TRIANGLES; local++) {
            dvr__polygon p;
            uint64_t id = ((uint64_t)scene->grid_count << DVR__GRID_SHIFT) | local;
            dvr__polygon_decode(scene, id, &p);
            dvr__ybucket_put(w, pass, f->box_screen[p.v[0]], f->box_screen[p.v[1]], f->box_screen[p.v[2]], id, 0);
        }
    }
    return u + (f->has_box ? 1 : 0);
}

/* Worker t's share of the units, in pass f->ybucket_pass. */
static void dvr__ybuckets_task(void *frame, int t)
{
    dvr__work *w = &((dvr__frame *)frame)->work[t];
    size_t n = w->f->unit_count;
    dvr__ybuckets_units(w, w->f->ybucket_pass, n * (size_t)w->index / (size_t)w->count,
                        n * (size_t)(w->index + 1) / (size_t)w->count);
}

/* What step 2 files (paper §5.2): the k-d tree's possibly-visible ranges, or, when they would keep
   DVR__CULL_KEEP in 10 of the polygons or more, every polygon from the lattices and lists: walking
   those is cheaper than decoding IDs, and the image is the same. A preview takes its own traversal;
   one that models no node is the full render and is rendered as one (no_culling 2 keeps it on its
   path, for tests). Returns 0 when out of memory. */
#define DVR__CULL_KEEP 6
static int dvr__hierarchy_for(dvr__frame *f);           /* whether to cull (>>impl-api) */
static int dvr__ybuckets_select(dvr__frame *f)
{
    const dvr_scene *scene = f->scene;
    int keep_path = f->desc->no_culling == 2;
    if (!dvr__hierarchy_for(f)) return 1;                  /* >>impl-api */
    f->range_count = dvr__kdtree_visible(f, &f->ranges);
    if (f->preview && f->range_count != (size_t)-1 && !f->stats.nodes_modelled && !keep_path) {
        f->preview = 0;
        dvr__frame_release(f, f->ranges);
        f->ranges = NULL;
        if (f->desc->no_culling == 1) return 1;
        f->range_count = dvr__kdtree_visible(f, &f->ranges);
    }
    if (f->range_count == (size_t)-1) return 0;
    size_t kept = 0;
    for (size_t r = 0; r < f->range_count; r++) kept += f->ranges[r].count;
    if (!keep_path && !f->preview && kept * 10 >= (scene->tid_count + scene->always_count) * DVR__CULL_KEEP) {
        dvr__frame_release(f, f->ranges);
        f->ranges = NULL;
    }
    return 1;
}

/* After pass 1: the workers' counts summed per scanline into the y-bucket offsets, the active
   polygons per row (which sizes the scanline buffers) and their widths (which balance the bands). */
static void dvr__ybuckets_histogram(dvr__frame *f)
{
    memset(f->ybucket_start, 0, ((size_t)f->H + 1) * sizeof(size_t));
    memset(f->row_cost, 0, ((size_t)f->H + 1) * sizeof(int64_t));
    memset(f->row_width, 0, ((size_t)f->H + 1) * sizeof(int64_t));
    for (int t = 0; t < f->threads; t++) {
        const dvr__work *w = &f->work[t];
        f->stats.polygons_total += w->polygons_total;
        f->stats.polygons_behind_eye += w->polygons_behind_eye;
        if (w->boundary_behind_eye) f->boundary_behind_eye = 1;
        for (int y = 0; y < f->H; y++) {
            f->ybucket_start[y + 1] += w->rows[y + 1];
            f->row_cost[y] += w->active[y];
            f->row_width[y] += w->cost[y];
        }
    }
    for (int y = 0; y < f->H; y++) {
        f->ybucket_start[y + 1] += f->ybucket_start[y];
        if (y > 0) f->row_cost[y] += f->row_cost[y - 1];      /* active polygons on row y */
        if (y > 0) f->row_width[y] += f->row_width[y - 1];    /* their widths: pixels to cover */
        if ((size_t)f->row_cost[y] > f->max_active) f->max_active = (size_t)f->row_cost[y];
        size_t pos = f->ybucket_start[y];                  /* where each worker fills */
        for (int t = 0; t < f->threads; t++) {
            size_t n = f->work[t].rows[y + 1];
            f->work[t].rows[y] = pos;
            pos += n;
        }
    }
}

/* Step 2 (paper §4): pass 1 counts per worker and scanline; the counts become one array partitioned
   by scanline and, within a scanline, by worker; pass 2 recomputes and fills. */
static dvr_result dvr__ybuckets_build(dvr__frame *f, dvr_error *err)
{
    size_t H1 = (size_t)f->H + 1;
    if (!dvr__ybuckets_select(f)) goto oom;
    f->unit_count = dvr__ybuckets_units(&f->work[0], 0, SIZE_MAX, SIZE_MAX);
    f->ybucket_start = (size_t *)dvr__frame_alloc(f, H1, sizeof(size_t));
    f->row_cost = (int64_t *)dvr__frame_alloc(f, H1, sizeof(int64_t));
    f->row_width = (int64_t *)dvr__frame_alloc(f, H1, sizeof(int64_t));
    if (!f->ybucket_start || !f->row_cost || !f->row_width) goto oom;
    for (int t = 0; t < f->threads; t++) {
        dvr__work *w = &f->work[t];
        w->rows = (size_t *)dvr__frame_alloc(f, H1, sizeof(size_t));
        w->active = (int64_t *)dvr__frame_alloc(f, H1, sizeof(int64_t));
        w->cost = (int64_t *)dvr__frame_alloc(f, H1, sizeof(int64_t));
        if (!w->rows || !w->active || !w->cost) goto oom;
        memset(w->rows, 0, H1 * sizeof(size_t));
        memset(w->active, 0, H1 * sizeof(int64_t));
        memset(w->cost, 0, H1 * sizeof(int64_t));
    }
    f->ybucket_pass = 1;
    dvr__parallel(f->threads, dvr__ybuckets_task, f);
    dvr__ybuckets_histogram(f);
    if (f->boundary_behind_eye)
        return dvr__fail(err, DVR_ERROR_UNSUPPORTED,
                         "render: part of a grid's boundary lies at or behind the eye (the eye is "
                         "inside or close to a grid, which a restrict box allows); sight lines would "
                         "start with the wrong inside/outside state. Increase eye_distance, or use "
                         "the orthographic projection");
    f->stats.polygons_in_ybuckets = f->ybucket_start[f->H];
    f->ybucket_ids = (uint64_t *)dvr__frame_alloc(f, f->ybucket_start[f->H], sizeof(uint64_t));
    f->ybucket_last = (int32_t *)dvr__frame_alloc(f, f->ybucket_start[f->H], sizeof(int32_t));
    if (!f->ybucket_ids || !f->ybucket_last) goto oom;
    f->stats.bytes_ybuckets = f->ybucket_start[f->H] * (sizeof(uint64_t) + sizeof(int32_t)) + H1 * sizeof(size_t);
    f->ybucket_pass = 2;
    dvr__parallel(f->threads, dvr__ybuckets_task, f);
    for (int t = 0; t < f->threads; t++) {                 /* the counts are done with */
        dvr__work *w = &f->work[t];
        dvr__frame_release(f, w->rows);
        dvr__frame_release(f, w->active);
        dvr__frame_release(f, w->cost);
        w->rows = NULL;
        w->active = w->cost = NULL;
    }
    return DVR_OK;
oom:
    return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the y-buckets");
}

/* ---- >>impl-yactives --------------------------------------------------- */
/* Paper §3.2. Before scanline y, the y-actives lose the polygons whose last scanline was y - 1 and
   gain y's y-bucket. A polygon entering the y-actives is set up once: its three edges, its screen-z
   plane and its q plane (q = scalar * (z_s + K), the scalar itself in orthographic, >>impl-view),
   and, for a boundary face, whether a sight line crossing it enters or leaves its grid.
   Edges are evaluated as x(Y) = lower.x + (Y - lower.y) * dx/dy with the lower end chosen by (y,
   then x): two triangles sharing an edge compute the same x from the same numbers, which with the
   half-open spans of >>impl-xactives makes the fill rule exact. */

static double dvr__edge_slope(const double *lo, const double *hi)
{
    return hi[1] > lo[1] ? (hi[0] - lo[0]) / (hi[1] - lo[1]) : 0.0;
}

static int dvr__below(const double *a, const double *b)
{
    return a[1] < b[1] || (a[1] == b[1] && a[0] < b[0]);
}

/* The seam to the polygon kinds and transform variants: polygon id's vertices in world coordinates
   (W), their scalars (s: 0 for a box face or a surface), their screen positions (P: x, y, z_s) and
   its model box (*mb, else NULL). The stable transform projects again in double, so coverage and
   depth have double precision while the per-vertex array stays float; the others take the floats.
   Returns 0 for a vertex at or behind the near plane. */
static int dvr__polygon_screen(const dvr__frame *f, uint64_t id, dvr__polygon *p, double W[3][3], double s[3],
                               double P[3][3], const dvr__mbox **mb)
{
    const dvr_scene *scene = f->scene;
    dvr__polygon_decode(scene, id, p);
    *mb = NULL;
    if ((size_t)p->grid == scene->grid_count && (id & DVR__LOCAL_MASK) >= DVR__BOX_TRIANGLES)
        *mb = &f->mbox[((id & DVR__LOCAL_MASK) - DVR__BOX_TRIANGLES) / DVR__BOX_TRIANGLES];
    for (int k = 0; k < 3; k++) {
        double *w = W[k];
        if ((size_t)p->grid == scene->grid_count) {              /* a box's corner */
            dvr__box_corner(*mb ? (*mb)->r : f->vbb, (int)p->v[k], w);
            s[k] = 0.0;
        } else {
            dvr__grid_point(&scene->grids[p->grid].g, p->v[k], w);
            s[k] = p->boundary == DVR__BOUNDARY_SURFACE ? 0.0 : dvr__grid_scalar(&scene->grids[p->grid], p->v[k]);
        }
        if (f->transform == DVR_TRANSFORM_STABLE) {
            if (!dvr__view_project(f, w, P[k])) return 0;
        } else {
            const float *q = *mb ? (*mb)->screen[p->v[k]] : dvr__screen_vertex(f, p->grid, p->v[k]);
            P[k][0] = q[0];
            P[k][1] = q[1];
            P[k][2] = f->transform == DVR_TRANSFORM_STANDARD ? (double)q[2] - f->K : q[2];   /* z_s + K */
            if (isnan(P[k][0])) return 0;
        }
    }
    return 1;
}

/* What crossing the polygon does to a sight line (going to -z on screen): nothing (interior),
   enter or leave its grid or the restrict box (a boundary face), composite a surface, or change a
   preview's model region. For a structured grid's or the box's boundary face: compare the side of
   the cell behind it (its opposite face's centre, or the box's centre) with the viewer's side; the
   screen map keeps planes planar and sides sides, so this holds for any handedness. */
static void dvr__yactive_kind(const dvr__frame *f, dvr__active *a, const dvr__polygon *p, const dvr__mbox *mb,
                              double W[3][3], double P[3][3], const double e1[3],
                              const double e2[3], double det)
{
    a->kind = DVR__FACE_INTERIOR;
    a->data = p->boundary != DVR__BOUNDARY_BOX && p->boundary != DVR__BOUNDARY_SURFACE;
    if (mb) {
        a->kind = DVR__FACE_MODEL;    /* no inside: the pixel looks its region up */
    } else if (p->boundary == DVR__BOUNDARY_WOUND) {
        /* counter-clockwise from outside: it faces the viewer (det > 0, the screen map preserves
           orientation) exactly where sight lines enter */
        a->kind = det > 0 ? DVR__FACE_ENTER : DVR__FACE_LEAVE;
    } else if (p->boundary == DVR__BOUNDARY_SURFACE) {
        /* the unit normal for the headlight, rotated into the view's frame (where the pixels'
           sight lines are easy to write down) */
        double u[3], v[3], n[3];
        for (int k = 0; k < 3; k++) {
            u[k] = W[1][k] - W[0][k];
            v[k] = W[2][k] - W[0][k];
        }
        n[0] = u[1] * v[2] - u[2] * v[1];
        n[1] = u[2] * v[0] - u[0] * v[2];
        n[2] = u[0] * v[1] - u[1] * v[0];
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(len > 0)) len = 1;
        for (int k = 0; k < 3; k++) {
            const double *row = f->R + 3 * k;
            a->nrm[k] = (float)((row[0] * n[0] + row[1] * n[1] + row[2] * n[2]) / len);
        }
        a->kind = DVR__FACE_SURFACE;
    } else if (p->boundary) {
        double n[3], side = 0, in[3] = { 0, 0, 0 };
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = det;
        if ((size_t)p->grid == f->scene->grid_count) {
            for (int c = 0; c < 8; c++)
                for (int k = 0; k < 3; k++) in[k] += 0.125 * f->box_screen[c][k];
        } else {
            for (int c = 0; c < 4; c++) {
                const float *q = dvr__screen_vertex(f, p->grid, p->opposite[c]);
                for (int k = 0; k < 3; k++) in[k] += 0.25 * q[k];
            }
        }
        if (f->transform == DVR_TRANSFORM_STANDARD) in[2] -= f->K;   /* the array holds z_s + K */
        for (int k = 0; k < 3; k++) side += n[k] * (in[k] - P[0][k]);
        if (side * n[2] < 0) a->kind = DVR__FACE_ENTER;
        else if (side * n[2] > 0) a->kind = DVR__FACE_LEAVE;
    }
}

/* Sets up y-active `a` for polygon `id`: its planes, the ranges of z and of the scalar at its
   vertices (rounded outwards), its edges and kind. 0 if degenerate on screen (covers nothing). */
static int dvr__yactive_setup(const dvr__frame *f, uint64_t id, dvr__active *a)
{
    dvr__polygon p;
    const dvr__mbox *mb;
    double W[3][3], s[3], P[3][3], e1[3], e2[3], q[3];
    if (!dvr__polygon_screen(f, id, &p, W, s, P, &mb)) return 0;
    for (int k = 0; k < 3; k++) {
        e1[k] = P[1][k] - P[0][k];
        e2[k] = P[2][k] - P[0][k];
    }
    double det = e1[0] * e2[1] - e2[0] * e1[1];
    if (det == 0 || !isfinite(det)) return 0;
    a->id = id;
    a->grid = (uint16_t)p.grid;
    a->zx = (e1[2] * e2[1] - e2[2] * e1[1]) / det;
    a->zy = (e1[0] * e2[2] - e2[0] * e1[2]) / det;
    for (int k = 0; k < 3; k++) q[k] = f->ortho ? s[k] : s[k] * (P[k][2] + f->K);
    double dq1 = q[1] - q[0], dq2 = q[2] - q[0];
    a->qx = (dq1 * e2[1] - dq2 * e1[1]) / det;
    a->qy = (e1[0] * dq2 - e2[0] * dq1) / det;
    double zlo = P[0][2], zhi = P[0][2], slo = s[0], shi = s[0];
    for (int k = 1; k < 3; k++) {
        if (P[k][2] < zlo) zlo = P[k][2];
        if (P[k][2] > zhi) zhi = P[k][2];
        if (s[k] < slo) slo = s[k];
        if (s[k] > shi) shi = s[k];
    }
    a->zlo = dvr__float_down(zlo);
    a->zhi = dvr__float_up(zhi);
    a->slo = dvr__float_down(slo);
    a->shi = dvr__float_up(shi);
    const double *lo = P[0], *mid = P[1], *hi = P[2];        /* the edges, bottom to top */
    if (dvr__below(mid, lo)) { const double *t = lo; lo = mid; mid = t; }
    if (dvr__below(hi, mid)) { const double *t = mid; mid = hi; hi = t; }
    if (dvr__below(mid, lo)) { const double *t = lo; lo = mid; mid = t; }
    a->lx = lo[0];
    a->ly = lo[1];
    a->mx = mid[0];
    a->my = mid[1];
    a->es[0] = dvr__edge_slope(lo, hi);
    a->es[1] = dvr__edge_slope(lo, mid);
    a->es[2] = dvr__edge_slope(mid, hi);
    int li = (int)((lo - P[0]) / 3);                         /* the planes start at the lowest */
    a->zl = P[li][2];
    a->ql = q[li];
    /* clamped in double: a vertex near the eye or an extreme zoom puts hi[1] past int's range */
    double ylast = ceil(hi[1] - 0.5) - 1;
    a->ylast = ylast > f->H - 1 ? f->H - 1 : ylast >= -1 ? (int)ylast : -1;
    dvr__yactive_kind(f, a, &p, mb, W, P, e1, e2, det);
    return 1;
}

/* Sets up the polygon of y-bucket entry k as the next y-active, kept if it covers row y. */
static void dvr__yactive_add(dvr__band *b, size_t k, int y)
{
    dvr__active *a = &b->ya[b->ya_count];
    if (dvr__yactive_setup(b->f, b->f->ybucket_ids[k], a) && a->ylast >= y) b->ya_count++;
}

/* Step 4a. */
static dvr_result dvr__yactives_update(dvr__band *b, int y, dvr_error *err)
{
    const dvr__frame *f = b->f;
    size_t keep = 0, first = f->ybucket_start[y], last = f->ybucket_start[y + 1];
    for (size_t i = 0; i < b->ya_count; i++)          /* drop the finished */
        if (b->ya[i].ylast >= y) b->ya[keep++] = b->ya[i];
    b->ya_count = keep;
    if (keep + (last - first) > b->ya_cap)            /* cannot happen: sized by pass 1 */
        return dvr__fail(err, DVR_ERROR_LIMIT, "render: internal: y-actives overflow at scanline %d", y);
    for (size_t k = first; k < last; k++) dvr__yactive_add(b, k, y);    /* this scanline's bucket */
    return DVR_OK;
}

/* Step 3 for a band that starts at row y0 > 0: its y-actives are the polygons of the y-buckets
   below it (entries 0 .. ybucket_start[y0] - 1) that still cover row y0. */
static void dvr__band_gather(dvr__band *b, int y0)
{
    const dvr__frame *f = b->f;
    memset(b->inside, 0, (f->scene->grid_count + 1) * sizeof(int));
    b->ya_count = 0;
    for (size_t k = 0; k < f->ybucket_start[y0]; k++)
        if (f->ybucket_last[k] >= y0) dvr__yactive_add(b, k, y0);
}

/* ---- >>impl-xactives --------------------------------------------------- */
/* Paper §3.3. On scanline Y (= y + 0.5) every y-active covers the pixel centres X = x + 0.5 with
   xl <= X < xr, where xl and xr are where its edges cross Y; it goes into the x-bucket of its first
   pixel. Across the scanline, the x-actives lose the polygons whose span has ended, the survivors
   get their z and q at the new pixel, the new x-bucket is added, and an insertion sort (cheap: the
   list was sorted a pixel ago) restores front-to-back order: larger z_s first, ties by ID. */

/* Step 4b: spans and x-buckets. */
static void dvr__xbuckets_build(dvr__band *b, int y)
{
    dvr__frame *f = b->f;
    double Y = y + 0.5;
    int *count = b->xbucket_start;
    memset(count, 0, ((size_t)f->W + 1) * sizeof(int));
    for (size_t i = 0; i < b->ya_count; i++) {
        dvr__active *a = &b->ya[i];
        double xa = a->lx + (Y - a->ly) * a->es[0];
        double xb = Y < a->my ? a->lx + (Y - a->ly) * a->es[1] : a->mx + (Y - a->my) * a->es[2];
        double xl = xa < xb ? xa : xb, xr = xa < xb ? xb : xa;
        double lo = ceil(xl - 0.5), hi = ceil(xr - 0.5) - 1;
        a->xfirst = 1;
        a->xlast = 0;
        if (Y < a->ly) continue;              /* its bounding box reached this row, it not yet */
        if (lo < 0) lo = 0;
        if (hi > f->W - 1) hi = f->W - 1;
        if (!(lo <= hi)) continue;
        a->xfirst = (int)lo;
        a->xlast = (int)hi;
        a->zrow = a->zl + a->zy * (Y - a->ly) - a->zx * a->lx;
        a->qrow = a->ql + a->qy * (Y - a->ly) - a->qx * a->lx;
        count[a->xfirst + 1]++;
    }
    for (int x = 0; x < f->W; x++) count[x + 1] += count[x];
    for (size_t i = 0; i < b->ya_count; i++) {
        const dvr__active *a = &b->ya[i];
        if (a->xfirst <= a->xlast) b->xbucket_items[count[a->xfirst]++] = (int)i;
    }
    /* count[x] now holds the end of bucket x; shift back to starts */
    for (int x = f->W; x > 0; x--) count[x] = count[x - 1];
    count[0] = 0;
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
    size_t keep = 0;
    for (size_t i = 0; i < b->xa_count; i++) {      /* drop the ended, move the rest */
        dvr__xactive e = b->xa[i];
        if (b->ya[e.a].xlast < x) continue;
        dvr__xactive_eval(b, &e, X);
        b->xa[keep++] = e;
    }
    for (int k = b->xbucket_start[x]; k < b->xbucket_start[x + 1]; k++) {  /* add the new */
        dvr__xactive e;
        e.a = b->xbucket_items[k];
        e.id = b->ya[e.a].id;
        dvr__xactive_eval(b, &e, X);
        b->xa[keep++] = e;
    }
    b->xa_count = keep;
    for (size_t i = 1; i < keep; i++) {               /* insertion sort, front first */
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
/* Paper §3.4. The x-actives are walked front to back; each adjacent pair bounds a segment. A
   segment is drawn when the sight line is inside the restrict box (if any: its first face starts
   the accumulation, its second stops it) and inside at least one grid (boundary faces count entries
   and exits per grid, so the hole of a non-convex grid and the gap between grids are skipped). The
   paper's rule: the transfer function at the mean of the two end values, alpha = 1 - exp(-tau *
   length), colour premultiplied, composited front to back:
       C += T * rgb * alpha,   T *= 1 - alpha.
   A restrict-box face carries no data; its value is interpolated linearly along the sight line
   between the nearest grid polygons before and after.

   Several grids: the segments between adjacent x-actives partition the sight line whichever grids
   the polygons belong to, so where grids overlap no stretch is counted twice; a segment takes its
   end values from the two polygons that bound it, of whichever grid (the paper's rule).

   Surfaces: crossing a surface triangle composites its colour with its alpha, lit by a headlight
   (DVR__HEADLIGHT_AMBIENT + (1 - DVR__HEADLIGHT_AMBIENT) |cos| of the angle between its normal and
   the sight line, both sides alike); an opaque surface ends the sight line. The volume's segments
   on either side of it take its value by interpolation, as at a box face. */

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

/* World distance along the sight line between screen depths z1 >= z2, eqs. (3)-(4); `secant` is
   1/cos(theta) of the pixel's sight line. */
static double dvr__segment_length(const dvr__frame *f, double z1, double z2, double secant)
{
    double dz = z1 - z2;
    if (!(dz > 0)) return 0;
    if (f->ortho) return dz / f->pixels_per_unit;
    return f->eo * f->es * dz / ((f->K + z1) * (f->K + z2)) * secant;
}

/* Whether x-active k carries a value (a grid polygon, or a model box's face, >>impl-preview), and
   that value in *v. */
static int dvr__carried_value(const dvr__band *b, size_t k, double *v)
{
    const dvr__active *a = &b->ya[b->xa[k].a];
    if (a->kind == DVR__FACE_MODEL) *v = dvr__preview_face_value(b->f, b, b->xa[k].id, b->xa[k].z);
    else if (a->data) *v = dvr__xactive_value(b, &b->xa[k]);
    else return 0;
    return 1;
}

/* Value at an x-active; for a polygon without one (a restrict-box face or a surface), interpolated
   between the nearest polygons in front and behind that carry one. */
static double dvr__value_at(const dvr__band *b, size_t k)
{
    const dvr__xactive *xa = b->xa;
    double vb, va;
    if (b->ya[xa[k].a].data) return dvr__xactive_value(b, &xa[k]);    /* the common case */
    if (dvr__carried_value(b, k, &vb)) return vb;
    size_t before = k, after = k + 1;
    while (before-- > 0 && !dvr__carried_value(b, before, &vb)) continue;
    while (after < b->xa_count && !dvr__carried_value(b, after, &va)) after++;
    if (before == (size_t)-1) return after == b->xa_count ? 0 : va;
    if (after == b->xa_count) return vb;
    /* linear in world depth: distances from eq. (3) along the same line */
    double l1 = dvr__segment_length(b->f, xa[before].z, xa[k].z, 1.0);
    double l2 = dvr__segment_length(b->f, xa[before].z, xa[after].z, 1.0);
    return vb + (l2 > 0 ? l1 / l2 : 0.0) * (va - vb);
}

/* A pixel's state while its x-actives are walked. */
typedef struct dvr__pixel {
    double T, C[3];              /* transparency left, colour so far */
    double secant;               /* 1/cos(theta) of the sight line (eq. 4) */
    int in_box, grids_inside;    /* inside the restrict box; grids the line is in */
    double v;                    /* the value at the current x-active ... */
    int v_ok;                    /* ... if a segment needed it already */
} dvr__pixel;                    /* (the extensions' memory is kept apart, so that this stays in registers) */

/* The segment between x-actives k-1 and k: its end values, its colour by the segment rule,
   composited over what lies in front. Returns 0 when the pixel is done (early termination). */
static int dvr__pixel_segment(dvr__band *b, dvr__pixel *px, dvr__seg_cache *seg, size_t k)
{
    const dvr__frame *f = b->f;
    const dvr__xactive *xa = b->xa;
    double L = dvr__segment_length(f, xa[k - 1].z, xa[k].z, px->secant), va, vb, rgba[4];
    if (!(L > 0)) return 1;
    if (!f->preview || !dvr__preview_segment_ends(b, k, L, &va, &vb)) {
        va = px->v_ok ? px->v : dvr__value_at(b, k - 1);       /* from the polygons */
        vb = dvr__value_at(b, k);
        px->v = vb;
        px->v_ok = 2;                /* 2: set for x-active k; 1 after the next step */
    }
    dvr__segment_rgba(f, seg, va, vb, L, rgba);
    px->C[0] += px->T * rgba[0];
    px->C[1] += px->T * rgba[1];
    px->C[2] += px->T * rgba[2];
    px->T *= 1 - rgba[3];
    b->segments++;
    if (px->T < f->eps) {
        b->pixels_terminated++;
        return 0;
    }
    return 1;
}

#define DVR__HEADLIGHT_AMBIENT 0.2   /* a surface's shade: this + the rest times |cos| */

/* The sight line crosses x-active k: a surface composites its lit colour, a restrict-box face
   starts or stops the accumulation, a boundary face counts an entry or exit of its grid. Returns 0
   when the pixel is done (an opaque surface, or early termination). */
static int dvr__pixel_cross(dvr__band *b, dvr__pixel *px, size_t k, int x, int y)
{
    const dvr__frame *f = b->f;
    const dvr__active *a = &b->ya[b->xa[k].a];
    if (a->kind == DVR__FACE_SURFACE) {
        const float *rgba = f->scene->grids[a->grid].g.color;
        double alpha = rgba[3], cosang, shade;
        if (!px->in_box) return 1;
        /* the sight line in the view's frame: (x_s/e_s, y_s/e_s, -1) */
        if (f->ortho) cosang = a->nrm[2];
        else {
            double xs = x + 0.5 - 0.5 * f->W, ys = y + 0.5 - 0.5 * f->H;
            cosang = (a->nrm[0] * xs / f->es + a->nrm[1] * ys / f->es - a->nrm[2]) / px->secant;
        }
        shade = DVR__HEADLIGHT_AMBIENT + (1 - DVR__HEADLIGHT_AMBIENT) * fabs(cosang);
        px->C[0] += px->T * alpha * shade * rgba[0];
        px->C[1] += px->T * alpha * shade * rgba[1];
        px->C[2] += px->T * alpha * shade * rgba[2];
        px->T *= 1 - alpha;
        if (px->T < f->eps || px->T == 0) {
            if (px->T > 0) b->pixels_terminated++;
            return 0;
        }
    } else if ((size_t)a->grid == f->scene->grid_count) {
        if (a->kind == DVR__FACE_ENTER) px->in_box = 1;
        else if (a->kind == DVR__FACE_LEAVE) px->in_box = 0;
        b->model_unknown = 1;        /* a box face: the model region may change */
    } else if (a->kind == DVR__FACE_ENTER) {
        if (b->inside[a->grid]++ == 0) px->grids_inside++;
    } else if (a->kind == DVR__FACE_LEAVE) {
        if (b->inside[a->grid] > 0 && --b->inside[a->grid] == 0) px->grids_inside--;
    }
    return 1;
}

/* Step 4d, second half: pixel (x, y) from its x-actives, front to back: segment, then crossing. */
static void dvr__pixel_composite(dvr__band *b, int x, int y)
{
    const dvr__frame *f = b->f;
    float *out = f->image->rgba + 4 * ((size_t)y * (size_t)f->W + (size_t)x);
    dvr__pixel px = { .T = 1, .secant = 1, .in_box = !f->has_box };
    dvr__seg_cache seg;          /* the segment rule's memory (>>impl-rules) */
    seg.ok = 0;
    if (!f->ortho) {
        double xs = x + 0.5 - 0.5 * f->W, ys = y + 0.5 - 0.5 * f->H;
        px.secant = sqrt(1.0 + (xs * xs + ys * ys) / (f->es * f->es));
    }
    if (f->preview) dvr__preview_ray(f, b, x, y);
    b->fragments += b->xa_count;
    for (size_t k = 0; k < b->xa_count; k++) {
        if (px.v_ok) px.v_ok--;      /* the value at k-1 carries over to segment (k-1, k) only */
        if (k > 0 && px.in_box && px.grids_inside > 0 && !dvr__pixel_segment(b, &px, &seg, k)) break;
        if (!dvr__pixel_cross(b, &px, k, x, y)) break;
    }
    for (size_t k = 0; k < b->xa_count; k++) b->inside[b->ya[b->xa[k].a].grid] = 0;  /* reset */
    out[0] = (float)px.C[0];
    out[1] = (float)px.C[1];
    out[2] = (float)px.C[2];
    out[3] = (float)(1 - px.T);
}

/* ---- >>impl-threads ---------------------------------------------------- */
/* Paper §4: all three stages run on `threads` workers, the calling thread being worker 0: the
   vertex transform (each worker a range of vertices), the two-pass y-buckets (each a range of
   units, >>impl-ybuckets), and the scanlines. For the scanlines the paper kept one shared y-actives
   list behind a critical section, which limited its speed-up; here the image is cut into bands of
   scanlines (DVR__BANDS_PER_WORKER per worker, balanced by the pixels the active polygons of each
   row may cover), workers take bands in turn, and each band derives its own y-actives from the
   y-buckets below it, so workers share nothing but a counter. Workers never allocate: every buffer
   is sized from pass 1's histogram first (the rest: >>doc-threads). Images do not depend on the
   number of workers: every pixel composites its polygons in (screen-z, polygon ID) order. */

#define DVR__BANDS_PER_WORKER 8

static void dvr__lock(dvr__frame *f)
{
#ifndef DVR_NO_THREADS
    if (f->threads > 1) pthread_mutex_lock(&f->lock);
#endif
    (void)f;
}

static void dvr__unlock(dvr__frame *f)
{
#ifndef DVR_NO_THREADS
    if (f->threads > 1) pthread_mutex_unlock(&f->lock);
#endif
    (void)f;
}

/* After each scanline of a band: counts it, calls the progress callback (worker 0, the calling
   thread, only) and tells whether to go on (0: cancelled, by the callback or a failed worker). */
static int dvr__band_row_done(dvr__band *b)
{
    dvr__frame *f = b->f;
    const dvr_render_desc *desc = f->desc;
    dvr__lock(f);
    f->rows_done++;
    int stop = f->cancel;
    double done = (double)f->rows_done / f->H;
    dvr__unlock(f);
    if (b == &f->work[0].band && desc->progress && !stop && desc->progress(done, desc->progress_user)) {
        dvr__lock(f);
        f->cancel = 1;
        dvr__unlock(f);
        stop = 1;
    }
    return !stop;
}

/* Worker t's loop: take the next band until none is left, or a band failed (which stops all). */
static void dvr__scanlines_task(void *frame, int t)
{
    dvr__frame *f = (dvr__frame *)frame;
    dvr__work *w = &f->work[t];
    w->result = DVR_OK;
    for (;;) {
        dvr__lock(f);
        if (w->result != DVR_OK) f->cancel = 1;
        int band = f->next_band < f->band_count && !f->cancel ? f->next_band++ : -1;
        dvr__unlock(f);
        if (band < 0) return;
        w->result = dvr__band_scan(&w->band, f->band_start[band], f->band_start[band + 1], &w->error);
    }
}

/* Steps 3 and 4: the scanlines, bottom to top, in bands of about the same cost. */
static dvr_result dvr__scanlines(dvr__frame *f, dvr_error *err)
{
    int64_t total = 0, acc = 0;
    dvr_result r = DVR_OK;
    if (f->band_count <= 0) f->band_count = f->threads == 1 ? 1 : DVR__BANDS_PER_WORKER * f->threads;
    if (f->band_count > f->H) f->band_count = f->H;
    f->band_start = (int *)dvr__frame_alloc(f, (size_t)f->band_count + 1, sizeof(int));
    if (!f->band_start) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the bands");
    /* a row costs the pixels its polygons may cover, plus one per pixel */
    for (int y = 0; y < f->H; y++) total += f->row_width[y] + f->W;
    f->band_start[0] = 0;
    int band = 1;
    for (int y = 0; y < f->H && band < f->band_count; y++) {
        acc += f->row_width[y] + f->W;
        if (acc * f->band_count >= total * band && y + 1 > f->band_start[band - 1]) f->band_start[band++] = y + 1;
    }
    for (; band <= f->band_count; band++) f->band_start[band] = f->H;
    for (int t = 0; t < f->threads; t++) {           /* every buffer, before any worker runs */
        dvr__band *b = &f->work[t].band;
        size_t cap = f->max_active > 0 ? f->max_active : 1;
        b->ya = (dvr__active *)dvr__frame_alloc(f, cap, sizeof *b->ya);
        b->xa = (dvr__xactive *)dvr__frame_alloc(f, cap, sizeof *b->xa);
        b->xbucket_items = (int *)dvr__frame_alloc(f, cap, sizeof(int));
        b->xbucket_start = (int *)dvr__frame_alloc(f, (size_t)f->W + 1, sizeof(int));
        b->inside = (int *)dvr__frame_alloc(f, f->scene->grid_count + 1, sizeof(int));
        b->ya_cap = cap;
        f->stats.bytes_scanlines += cap * (sizeof *b->ya + sizeof *b->xa + sizeof(int))
                                  + ((size_t)f->W + 1) * sizeof(int) + (f->scene->grid_count + 1) * sizeof(int);
        if (!b->ya || !b->xa || !b->xbucket_items || !b->xbucket_start || !b->inside)
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY,
                             "render: out of memory for the scanlines (%zu active polygons on a row)",
                             f->max_active);
    }
    f->next_band = f->rows_done = f->cancel = 0;
    if (f->desc->progress && f->desc->progress(0.0, f->desc->progress_user))
        return dvr__fail(err, DVR_ERROR_CANCELLED, "render: cancelled before the scanlines");
    dvr__parallel(f->threads, dvr__scanlines_task, f);
    for (int t = 0; t < f->threads; t++) {
        dvr__work *w = &f->work[t];
        f->stats.fragments += w->band.fragments;
        f->stats.segments += w->band.segments;
        f->stats.pixels_terminated += w->band.pixels_terminated;
        f->stats.model_lookups += w->band.model_lookups;
        /* the first worker's error that is not a consequence of another's */
        if (w->result != DVR_OK && (r == DVR_OK || (r == DVR_ERROR_CANCELLED && w->result != r))) {
            r = w->result;
            if (err) *err = w->error;
        }
    }
    if (r == DVR_OK && f->desc->progress) f->desc->progress(1.0, f->desc->progress_user);
    return r;
}

/* ---- >>impl-tf --------------------------------------------------------- */
/* Piecewise-linear lookups in O(1): the value range is cut into bins, each remembering the last
   control point at or below its start, so a lookup walks at most the few points inside one bin. */

static dvr_result dvr__tf_check(const dvr_transfer_function *tf, dvr_error *err)
{
    if (!tf->points || tf->point_count == 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "transfer function: needs at least one control point");
    for (size_t i = 0; i < tf->point_count; i++) {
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

/* The lookup bins, and the table rule's Psi table. */
static dvr_result dvr__tf_prepare(dvr__frame *f, dvr_error *err)
{
    dvr__tf *tf = &f->tf;
    tf->p = f->desc->tf.points;
    tf->n = f->desc->tf.point_count;
    tf->v0 = tf->p[0].value;
    double span = tf->p[tf->n - 1].value - tf->v0;
    /* one bin when the span is 0, overflows (values near +-DBL_MAX) or is so small (denormal)
       that 1024 / span does: then no product in dvr__tf_eval can be NaN or leave int's range */
    tf->bins = tf->n > 1 && span > 0 && span <= DBL_MAX && 1024 / span <= DBL_MAX ? 1024 : 1;
    tf->inv_bin = tf->bins > 1 ? tf->bins / span : 0;
    tf->bin_first = (int *)dvr__frame_alloc(f, (size_t)tf->bins, sizeof(int));
    if (!tf->bin_first)
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the transfer function");
    if (f->rule == DVR_SEGMENT_RULE_TABLE) {
        f->psi_table = (double *)dvr__frame_alloc(f, (size_t)DVR__PSI_TABLE * DVR__PSI_TABLE, sizeof(double));
        if (!f->psi_table)
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "render: out of memory for the Psi table");
        dvr__int_psi_table_build(f->psi_table, DVR__PSI_TABLE);
    }
    size_t i = 0;
    for (int b = 0; b < tf->bins; b++) {
        double start = tf->inv_bin == 0 ? tf->v0 : tf->v0 + b / tf->inv_bin;
        while (i + 2 < tf->n && tf->p[i + 1].value <= start) i++;
        tf->bin_first[b] = (int)i;
    }
    return DVR_OK;
}

/* rgb and tau at scalar v into out (constant beyond the end points; at a repeated value the later
   point holds; NaN gives 0), and returns how many control points have a value <= v: two segment
   ends with the same count have no control point between them. */
static size_t dvr__tf_eval(const dvr__tf *tf, double v, double out[4])
{
    const dvr_tf_point *p = tf->p;
    size_t n = tf->n, i;
    double t;
    int b;
    if (v != v) {
        out[0] = out[1] = out[2] = out[3] = 0;
        return 0;
    }
    if (v < p[0].value || v >= p[n - 1].value) {
        i = v < p[0].value ? 0 : n - 1;
        out[0] = p[i].r; out[1] = p[i].g; out[2] = p[i].b; out[3] = p[i].tau;
        return v < p[0].value ? 0 : n;
    }
    t = (v - tf->v0) * tf->inv_bin;     /* >= 0; NaN only with one bin (an overflowed span) */
    b = t < tf->bins ? (int)t : tf->bins - 1;
    if (b < 0) b = 0;
    i = (size_t)tf->bin_first[b];
    while (i > 0 && p[i].value > v) i--;
    while (p[i + 1].value <= v) i++;
    t = (v - p[i].value) / (p[i + 1].value - p[i].value);
    out[0] = p[i].r + t * (p[i + 1].r - p[i].r);
    out[1] = p[i].g + t * (p[i + 1].g - p[i].g);
    out[2] = p[i].b + t * (p[i + 1].b - p[i].b);
    out[3] = p[i].tau + t * (p[i + 1].tau - p[i].tau);
    return i + 1;
}

/* The same without the count. */
static void dvr__tf_lookup(const dvr__tf *tf, double v, double out[4])
{
    (void)dvr__tf_eval(tf, v, out);
}

/* ---- >>impl-rules ------------------------------------------------------ */
/* The segment rules (dvr_segment_rule, >>api-render): what a segment contributes to its pixel,
   through dvr__segment_rgba (the seam, at the end of this section).

   THE MODEL. Emission-absorption, particle form (Max 1995). Along a segment of world length L, s in
   [0, L] from the front, the scalar is linear from sf to sb, tau(s) and the colour C(s) come from
   the transfer function (>>api-tf), and the output is I (premultiplied) and alpha = 1 - T:
       I = integral_0^L C(s) tau(s) exp(-integral_0^s tau) ds,   T = exp(-integral_0^L tau).
   The average rule takes tau and C at (sf + sb)/2 (alpha = 1 - exp(-tau L)); the exact rule splits
   the segment at every control point strictly between sf and sb (at a step: different values
   either side), takes each piece, tau and colour linear along it, in closed form (Williams & Max
   1992), and composites them front to back; the table rule is the exact one with Psi bilinear from
   a table (partial pre-integration, Moreland & Angel 2004). An empty segment (L <= 0, L or an end
   NaN, no points) gives 0, 0, 0, 0. The output (out_rgba: premultiplied r, g, b, then alpha) is
   finite, with alpha in [0, 1] and colour >= 0, for any such input. Nothing here allocates or keeps
   state; everything is in double.

   ONE PIECE. Optical depths a = tau_f l, b = tau_b l at its ends, zeta = exp(-(a+b)/2), alpha =
   1 - zeta, Psi(a,b) = integral_0^1 exp(-a t - (b-a) t^2/2) dt, colour c = C_b (Psi - zeta) + C_f
   (1 - Psi). 1 - Psi and Psi - zeta are each computed without cancellation where it matters (thin
   pieces keep c/alpha = C to 1e-15, not 1e-16/alpha).

   PSI, by branch (dvr__int_psi_eval), m = max(a, b), d = b - a:
     m <= 0.08    a Taylor series in a and b to order 9, no exp (truncation <= 1.5e-16 of 1 - Psi)
     m <= 1       8-point Gauss-Legendre on the smooth integrand (good to 1e-16 only up to m = 1)
     |d| <= 1e-3  about the homogeneous case: Psi = sum_k (-d/2)^k/k! M_2k(a) to k = 4, M_k =
                  integral t^k exp(-a t) dt, M_0 = -expm1(-a)/a (a > 0.999 here, so the upward
                  recurrence for M_k is stable enough)
     d > 0        Psi = sqrt(pi)/s (erfcx(a/s) - zeta erfcx(b/s)), s = sqrt(2d)
     d < 0        Psi = 2/s (D(a/s) - zeta D(b/s)), s = sqrt(-2d), D Dawson
   zeta enters the closed forms directly: exp(x_a^2 - x_b^2) from the scaled arguments would cancel
   catastrophically. There a + b > 1, so the two terms cancel by at most ~2.5x. An infinite a or b
   gives Psi = 0. tests/test_integrate.c bounds the exact rule against an independent quadrature
   of the definition, and erfcx and D (below) against long-double quadrature. */

#define DVR__INT_SERIES_MAX 0.08     /* Taylor series for max(a, b) <= this */
#define DVR__INT_GL_N 8              /* Gauss-Legendre points ... */
#define DVR__INT_GL_MAX 1.0          /* ... for max(a, b) <= this */
#define DVR__INT_HOMOGENEOUS_D 1e-3  /* series about d = 0 for |b - a| <= this */

/* ---- tables ---------------------------------------------------------- */
/* erfcx(k/8) and D(k/8), k = 0..80, from 40-digit mpmath values. */
static const double dvr__int_erfcx_tab[81] = {
    1.00000000000000000e+00, 8.73221845082150838e-01, 7.70346547730996756e-01, 6.85857233101292874e-01,
    6.15690344192925898e-01, 5.56813880873362477e-01, 5.06937650293144859e-01, 4.64311583202669020e-01,
    4.27583576155806999e-01, 3.95698079552995907e-01, 3.67822916452361093e-01, 3.43295889862125392e-01,
    3.21585416454317485e-01, 3.02261209363485939e-01, 2.84972234737436381e-01, 2.69429985164670427e-01,
    2.55395676310505748e-01, 2.42670364612654538e-01, 2.31087258730391876e-01, 2.20505692204906678e-01,
    2.10806364061143586e-01, 2.01887554546017006e-01, 1.93662096279068691e-01, 1.86054934684471096e-01,
    1.79001151181389956e-01, 1.72444352102173598e-01, 1.66335348426821877e-01, 1.60631068126544402e-01,
    1.55293655608894299e-01, 1.50289722474269360e-01, 1.45589721275038553e-01, 1.41167419763051805e-01,
    1.36999457625061383e-01, 1.33064971241208252e-01, 1.29345274785987924e-01, 1.25823588194988067e-01,
    1.22484804273841424e-01, 1.19315288627133323e-01, 1.16302707210247311e-01, 1.13435877214740494e-01,
    1.10704637733068628e-01, 1.08099737246547464e-01, 1.05612735468891800e-01, 1.03235917478156927e-01,
    1.00962218399499093e-01, 9.87851571734075368e-02, 9.66987781697139226e-02, 9.46975995953630301e-02,
    9.27765678005383482e-02, 9.09310167188368546e-02, 8.91566317872743846e-02, 8.74494177846224935e-02,
    8.58056701048946074e-02, 8.42219490491401823e-02, 8.26950567750530663e-02, 8.12220165918880049e-02,
    7.98000543291529363e-02, 7.84265815426160168e-02, 7.70991803512598994e-02, 7.58155897246976795e-02,
    7.45736930628766864e-02, 7.33715069291729916e-02, 7.22071708146697633e-02, 7.10789378258943755e-02,
    6.99851662008809244e-02, 6.89243115693934094e-02, 6.78949198827205613e-02, 6.68956209468268143e-02,
    6.59251224999803515e-02, 6.49822047824194782e-02, 6.40657155512801418e-02, 6.31745654989950695e-02,
    6.23077240377746810e-02, 6.14642154166680638e-02, 6.06431151411436567e-02, 5.98435466681798561e-02,
    5.90646783525638902e-02, 5.83057206225054553e-02, 5.75659233648154675e-02, 5.68445735018120388e-02,
    5.61409927438225875e-02,
};
static const double dvr__int_dawson_tab[81] = {
    0.00000000000000000e+00, 1.23706018482839727e-01, 2.39839163562898222e-01, 3.41744255190610080e-01,
    4.24436383502022285e-01, 4.85062464208081412e-01, 5.23012767744518214e-01, 5.39698982896528956e-01,
    5.38079506912768402e-01, 5.22050495018007710e-01, 4.95827073964326126e-01, 4.63416940153956403e-01,
    4.28249071085398614e-01, 3.92976615397290674e-01, 3.59436420671742918e-01, 3.28724703146286990e-01,
    3.01340388923791946e-01, 2.77351855894004684e-01, 2.56554262844849168e-01, 2.38598345334465001e-01,
    2.23083722167435494e-01, 2.09618404432927785e-01, 1.97850947174154523e-01, 1.87483202035948288e-01,
    1.78271030610558295e-01, 1.70018710091576680e-01, 1.62570914560687008e-01, 1.55804555130853783e-01,
    1.49621593080756482e-01, 1.43943200223658668e-01, 1.38705239593591212e-01, 1.33854865705937853e-01,
    1.29348001236005122e-01, 1.25147468075508667e-01, 1.21221594294323651e-01, 1.17543163437397846e-01,
    1.14088610226824982e-01, 1.10837395206785441e-01, 1.07771511180244500e-01, 1.04875088322257559e-01,
    1.02134074424276841e-01, 9.95359732494679461e-02, 9.70696284732018855e-02, 9.47250438275885204e-02,
    9.24932323107547638e-02, 9.03660889502699294e-02, 8.83362828144753087e-02, 8.63971648702118178e-02,
    8.45426889745438531e-02, 8.27673438192902955e-02, 8.10660940610117287e-02, 7.94343291945253105e-02,
    7.78678189860698700e-02, 7.63626744884289832e-02, 7.49153138262156071e-02, 7.35224320738558368e-02,
    7.21809746582362938e-02, 7.08881138076120076e-02, 6.96412276421706916e-02, 6.84378815627093851e-02,
    6.72758116446306176e-02, 6.61529097868317068e-02, 6.50672104005724228e-02, 6.40168784532880591e-02,
    6.30001987075533842e-02, 6.20155660167933873e-02, 6.10614765575278814e-02, 6.01365198934565651e-02,
    5.92393717799721414e-02, 5.83687876290880578e-02, 5.75235965645783665e-02, 5.67026960055945148e-02,
    5.59050467243504615e-02, 5.51296683298227175e-02, 5.43756351349383646e-02, 5.36420723695401891e-02,
    5.29281527056256473e-02, 5.22330930650388922e-02, 5.15561516830262898e-02, 5.08966254039053753e-02,
    5.02538471875985313e-02,
};

/* 8-point Gauss-Legendre on [0, 1], from 40-digit mpmath nodes and weights. */
static const double dvr__int_gl_t[8] = {
    1.98550717512318842e-02, 1.01666761293186636e-01, 2.37233795041835505e-01, 4.08282678752175110e-01,
    5.91717321247824946e-01, 7.62766204958164495e-01, 8.98333238706813364e-01, 9.80144928248768088e-01,
};
static const double dvr__int_gl_w[8] = {
    5.06142681451881293e-02, 1.11190517226687241e-01, 1.56853322938943635e-01, 1.81341891689180995e-01,
    1.81341891689180995e-01, 1.56853322938943635e-01, 1.11190517226687241e-01, 5.06142681451881293e-02,
};

/* Thin pieces: 1 - Psi = sum_{1 <= i+j <= 9} c_ij a^i b^j + O(max(a,b)^10), from E(t) = a (t -
   t^2/2) + b t^2/2 and 1 - Psi = -sum_k (-1)^k/k! integral E^k: c_ij = (-1)^(k+1)/(i! j!)
   integral_0^1 (t - t^2/2)^i (t^2/2)^j dt, k = i + j (exact rationals, rounded). The terms of one
   order have one sign (both basis functions are >= 0), so nothing cancels inside an order. By
   powers of b, each by increasing powers of a; the first row starts at a^1. */
static const double dvr__int_ser[54] = {
    3.33333333333333315e-01, -6.66666666666666657e-02, 9.52380952380952467e-03, -1.05820105820105827e-03,
    9.62000962000961955e-05, -7.40000740000739972e-06, 4.93333826667159988e-07, -2.90196368627741191e-08,
    1.52734930856705882e-09,  /* b^0 */
    1.66666666666666657e-01, -7.49999999999999972e-02, 1.72619047619047630e-02, -2.68683862433862419e-03,
    3.16783910533910537e-04, -3.00986629111629125e-05, 2.39657140698807356e-06, -1.64295531368141665e-07,
    9.89120417473584402e-09,  /* b^1 */
    -2.50000000000000014e-02, 1.19047619047619041e-02, -2.85218253968253952e-03, 4.57702020202020222e-04,
    -5.52904849779849777e-05, 5.35922410922410922e-06, -4.33952855253406713e-07, 3.01813228618407913e-08,  /* b^2 */
    2.97619047619047603e-03, -1.44675925925925918e-03, 3.52483164983164994e-04, -5.73645104895104878e-05,
    7.01338591963592005e-06, -6.86935932225454279e-07, 5.61378245161462428e-08,  /* b^3 */
    -2.89351851851851836e-04, 1.42045454545454539e-04, -3.49043317793317810e-05, 5.72344322344322344e-06,
    -7.04470991120807336e-07, 6.94198625478456484e-08,  /* b^4 */
    2.36742424242424242e-05, -1.16853632478632487e-05, 2.88556929181929182e-06, -4.75287771358543412e-07,
    5.87419345784122601e-08,  /* b^5 */
    -1.66933760683760684e-06, 8.26719576719576754e-07, -2.04780262799564277e-07, 3.38267693164010229e-08,  /* b^6 */
    1.03339947089947094e-07, -5.12900472689075661e-08, 1.27308629348425523e-08,  /* b^7 */
    -5.69889414098972883e-09, 2.83278363733407577e-09,  /* b^8 */
    2.83278363733407588e-10,  /* b^9 */
};

/* ---- erfcx and Dawson ------------------------------------------------- */
static const double dvr__int_inv_k[14] = {
    0, 1.0, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5, 1.0 / 6, 1.0 / 7, 1.0 / 8, 1.0 / 9, 1.0 / 10,
    1.0 / 11, 1.0 / 12, 1.0 / 13
};

/* erfcx or D at 0 <= x < 10: f' = sign 2x f + beta (erfcx: +1, -2/sqrt(pi); D: -1, 1), so the
   Taylor series about the nearest x0 = k/8 (|x - x0| <= 1/16, 13 terms) from f(x0) = tab[k] has
   (j+1) c_{j+1} = sign (2 x0 c_j + 2 c_{j-1}). For x >= 10 the callers sum the asymptotic series,
   14 terms (the next < 1e-17); x < 0 by symmetry. */
static double dvr__int_taylor(const double tab[81], double x, double sign, double beta)
{
    int k = (int)(x * 8 + 0.5);
    double x0 = k * 0.125, h = x - x0, p = h, cm = tab[k];
    double c = sign * (2 * x0 * cm) + beta, s = cm + c * h;
    for (int j = 1; j < 13; j++) {
        double cn = sign * (2 * x0 * c + 2 * cm) * dvr__int_inv_k[j + 1];
        cm = c;
        c = cn;
        p *= h;
        s += c * p;
    }
    return s;
}

/* erfcx(x) = exp(x^2) erfc(x). */
static double dvr__int_erfcx(double x)
{
    if (x < 0) {                                 /* 2 exp(x^2) - erfcx(-x) */
        double y = -x;
        return y > 26.7 ? HUGE_VAL : 2 * exp(y * y) - dvr__int_erfcx(y);
    }
    if (x < 10) return dvr__int_taylor(dvr__int_erfcx_tab, x, 1, -1.12837916709551257390);  /* -2/sqrt(pi) */
    if (x > 1e150) return 0.56418958354775628695 / x;      /* 1/sqrt(pi) */
    double u = 0.5 / (x * x), s = 1;             /* (1/(x sqrt(pi))) sum (-1)^k (2k-1)!! / (2x^2)^k */
    for (int k = 13; k >= 1; k--) s = 1 - (2 * k - 1) * u * s;
    return s * 0.56418958354775628695 / x;
}

/* Dawson's integral D(x) = exp(-x^2) integral_0^x exp(t^2) dt. */
static double dvr__int_dawson(double x)
{
    if (x < 0) return -dvr__int_dawson(-x);
    if (x < 10) return dvr__int_taylor(dvr__int_dawson_tab, x, -1, 1);
    if (x > 1e150) return 0.5 / x;
    double u = 0.5 / (x * x), s = 1;             /* (1/(2x)) sum (2k-1)!! / (2x^2)^k */
    for (int k = 13; k >= 1; k--) s = 1 + (2 * k - 1) * u * s;
    return s * 0.5 / x;
}

/* ---- Psi -------------------------------------------------------------- */
/* Everything one piece needs: psi, 1 - psi, psi - zeta, zeta = exp(-(a+b)/2), alpha = 1 - zeta. */
typedef struct dvr__int_psiv { double psi, omp, pmz, zeta, alpha; } dvr__int_psiv;

static void dvr__int_zeta(double h, dvr__int_psiv *r)
{
    if (h <= DVR__INT_SERIES_MAX) {              /* -expm1(-h) to h^10: 3e-19 relative */
        r->alpha = h * (1 - h * (1.0 / 2 - h * (1.0 / 6 - h * (1.0 / 24 - h * (1.0 / 120 - h * (1.0 / 720
                   - h * (1.0 / 5040 - h * (1.0 / 40320 - h * (1.0 / 362880 - h * (1.0 / 3628800))))))))));
        r->zeta = 1 - r->alpha;
    } else if (h < 0.69314718055994530942) {     /* ln 2: alpha < 1/2 */
        r->alpha = -expm1(-h);
        r->zeta = 1 - r->alpha;
    } else {
        r->zeta = exp(-h);
        r->alpha = 1 - r->zeta;
    }
}

/* The parts from 1 - Psi (the series and Gauss-Legendre branches). */
static void dvr__int_psiv_omp(dvr__int_psiv *r, double omp)
{
    r->omp = omp;
    r->psi = 1 - omp;
    r->pmz = r->alpha - omp;                     /* cancels by at most 3x */
}

/* The parts from Psi (the closed forms and the table), zeta <= Psi <= 1. */
static void dvr__int_psiv_psi(dvr__int_psiv *r, double psi)
{
    if (psi > 1) psi = 1;
    if (psi < r->zeta) psi = r->zeta;
    r->psi = psi;
    r->omp = 1 - psi;
    r->pmz = psi - r->zeta;
}

/* 1 - Psi for m <= DVR__INT_SERIES_MAX: sum_j b^j Q_j(a), Horner. */
static double dvr__int_psi_series(double a, double b)
{
    const double *c = dvr__int_ser;
    double q0 = a * (c[0] + a * (c[1] + a * (c[2] + a * (c[3] + a * (c[4] + a * (c[5] + a * (c[6]
                + a * (c[7] + a * c[8]))))))));
    double q1 = c[9] + a * (c[10] + a * (c[11] + a * (c[12] + a * (c[13] + a * (c[14] + a * (c[15]
                + a * (c[16] + a * c[17])))))));
    double q2 = c[18] + a * (c[19] + a * (c[20] + a * (c[21] + a * (c[22] + a * (c[23]
                + a * (c[24] + a * c[25]))))));
    double q3 = c[26] + a * (c[27] + a * (c[28] + a * (c[29] + a * (c[30] + a * (c[31] + a * c[32])))));
    double q4 = c[33] + a * (c[34] + a * (c[35] + a * (c[36] + a * (c[37] + a * c[38]))));
    double q5 = c[39] + a * (c[40] + a * (c[41] + a * (c[42] + a * c[43])));
    double q6 = c[44] + a * (c[45] + a * (c[46] + a * c[47]));
    double q7 = c[48] + a * (c[49] + a * c[50]);
    double q8 = c[51] + a * c[52];
    return q0 + b * (q1 + b * (q2 + b * (q3 + b * (q4 + b * (q5 + b * (q6 + b * (q7 + b * (q8
           + b * c[53]))))))));
}

/* 1 - Psi for m <= DVR__INT_GL_MAX: Gauss-Legendre, each node by expm1. */
static double dvr__int_psi_gl(double a, double d)
{
    double omp = 0;
    for (int i = 0; i < DVR__INT_GL_N; i++) {
        double t = dvr__int_gl_t[i];
        omp -= dvr__int_gl_w[i] * expm1(-t * (a + 0.5 * d * t));
    }
    return omp;
}

/* Psi for m > DVR__INT_GL_MAX by the closed forms. */
static double dvr__int_psi_closed(double a, double b, double zeta)
{
    double d = b - a;
    if (fabs(d) <= DVR__INT_HOMOGENEOUS_D) {     /* sum_k q^k/k! M_2k(a), q = -d/2; a >= GL_MAX - 1e-3 */
        double ea = exp(-a), ia = 1 / a, M[9], q = -0.5 * d;
        M[0] = -expm1(-a) * ia;
        for (int k = 1; k <= 8; k++) M[k] = (k * M[k - 1] - ea) * ia;
        return M[0] + q * (M[2] + q * 0.5 * (M[4] + q * (1.0 / 3) * (M[6] + q * 0.25 * M[8])));
    }
    double s = 1.41421356237309504880 * sqrt(fabs(d));
    if (d > 0)
        return 1.77245385090551602730 / s * (dvr__int_erfcx(a / s) - zeta * dvr__int_erfcx(b / s));
    return 2 / s * (dvr__int_dawson(a / s) - zeta * dvr__int_dawson(b / s));
}

/* a, b >= 0 (+inf allowed). */
static void dvr__int_psi_eval(double a, double b, dvr__int_psiv *r)
{
    double m = a > b ? a : b;
    dvr__int_zeta(0.5 * a + 0.5 * b, r);
    if (!(m <= DBL_MAX)) dvr__int_psiv_psi(r, 0);    /* an infinite end: zeta = Psi = 0 */
    else if (m <= DVR__INT_SERIES_MAX) dvr__int_psiv_omp(r, dvr__int_psi_series(a, b));
    else if (m <= DVR__INT_GL_MAX) dvr__int_psiv_omp(r, dvr__int_psi_gl(a, b - a));
    else dvr__int_psiv_psi(r, dvr__int_psi_closed(a, b, r->zeta));
    if (r->pmz < 0) r->pmz = 0;
    if (r->omp < 0) r->omp = 0;
}

static double dvr__int_psi(double a, double b)
{
    dvr__int_psiv r;
    dvr__int_psi_eval(a, b, &r);
    return r.psi;
}

/* ---- the Psi table (partial pre-integration) ------------------------- */
/* table[i*n + j] = Psi(x(i), x(j)), x(i) = g/(1-g), g = i/(n-1): the last row and column are x =
   infinity, Psi = 0. n >= 2; n*n doubles. The error of the lookup (bilinear in g = x/(1+x)) decays
   like n^-2 for depths up to ~10 but only like n^-1/2 beyond: for small a, Psi ~ sqrt(pi/2b) =
   sqrt(pi (1-g)/(2g)), a square root at g -> 1 that bilinear cells cannot follow. */
static double dvr__int_table_depth(int i, int n)
{
    double g = (double)i / (n - 1);
    return i == n - 1 ? HUGE_VAL : g / (1 - g);
}

static void dvr__int_psi_table_build(double *table, int n)
{
    for (int i = 0; i < n; i++) {
        double a = dvr__int_table_depth(i, n);
        for (int j = 0; j < n; j++)
            table[(size_t)i * (size_t)n + (size_t)j] = dvr__int_psi(a, dvr__int_table_depth(j, n));
    }
}

/* The table cell of depth x on one axis, and *t, how far x is into it. */
static int dvr__int_table_cell(double x, int n, double *t)
{
    double g = x > 0 ? (x <= DBL_MAX ? x / (1 + x) : 1) : 0, f = g * (n - 1);
    int i = (int)f;
    if (i > n - 2) i = n - 2;
    *t = f - i;
    return i;
}

static double dvr__int_psi_table(const double *table, int n, double a, double b)
{
    double ta, tb;
    int ia = dvr__int_table_cell(a, n, &ta), ib = dvr__int_table_cell(b, n, &tb);
    const double *r0 = table + (size_t)ia * (size_t)n + (size_t)ib, *r1 = r0 + n;
    return (1 - ta) * ((1 - tb) * r0[0] + tb * r0[1]) + ta * ((1 - tb) * r1[0] + tb * r1[1]);
}

/* ---- one piece -------------------------------------------------------- */
/* A piece of length l >= 0 with linear tau and colour: front (tau_f, c_f), back (tau_b, c_b), Psi
   exact (table NULL) or from a table of tn x tn (zeta and alpha exact either way). out_rgba: c and
   alpha (ONE PIECE). Returns zeta, the piece's transparency (exact even when alpha rounds to 1). */
static inline double dvr__int_piece_from(const double *table, int tn, double tau_f, const double c_f[3], double tau_b,
                                         const double c_b[3], double l, double out_rgba[4])
{
    dvr__int_psiv r;
    double a = tau_f > 0 && l > 0 ? tau_f * l : 0, b = tau_b > 0 && l > 0 ? tau_b * l : 0;
    if (table) {
        dvr__int_zeta(0.5 * a + 0.5 * b, &r);
        dvr__int_psiv_psi(&r, dvr__int_psi_table(table, tn, a, b));
    } else {
        dvr__int_psi_eval(a, b, &r);
    }
    for (int k = 0; k < 3; k++) out_rgba[k] = c_b[k] * r.pmz + c_f[k] * r.omp;
    out_rgba[3] = r.alpha;
    return r.zeta;
}

static double dvr__int_piece(double tau_f, const double c_f[3], double tau_b, const double c_b[3],
                             double l, double out_rgba[4])
{
    return dvr__int_piece_from(NULL, 0, tau_f, c_f, tau_b, c_b, l, out_rgba);
}

/* ---- the transfer function, one-sided -------------------------------- */
/* First index whose value is > v (side > 0) or >= v (side <= 0); n if none. Branch-free halving
   (the compare picks the half by a conditional move): a branchy binary search over a 6-point TF
   costs ~13 ns in mispredictions on random segments. */
static size_t dvr__int_tf_search(const dvr_tf_point *p, size_t n, double v, int side)
{
    const dvr_tf_point *base = p;
    if (n == 0) return 0;
    if (side > 0) {
        while (n > 1) {
            size_t half = n / 2;
            base = base[half].value <= v ? base + half : base;
            n -= half;
        }
        return (size_t)(base - p) + (base->value <= v);
    }
    while (n > 1) {
        size_t half = n / 2;
        base = base[half].value < v ? base + half : base;
        n -= half;
    }
    return (size_t)(base - p) + (base->value < v);
}

static void dvr__int_tf_copy(const dvr_tf_point *p, double out[4])
{
    out[0] = p->r; out[1] = p->g; out[2] = p->b; out[3] = p->tau;
}

/* rgb, tau at v from its bracket: i = dvr__int_tf_search(p, n, v, side), so p[i-1].value <= v <
   p[i].value (side > 0) or p[i-1].value < v <= p[i].value (side <= 0). Constant beyond the end
   points. */
static void dvr__int_tf_at(const dvr_tf_point *p, size_t n, size_t i, double v, double out[4])
{
    if (i == 0 || i == n) {
        dvr__int_tf_copy(&p[i == 0 ? 0 : n - 1], out);
        return;
    }
    double t = (v - p[i - 1].value) / (p[i].value - p[i - 1].value);
    out[0] = (1 - t) * p[i - 1].r + t * p[i].r;
    out[1] = (1 - t) * p[i - 1].g + t * p[i].g;
    out[2] = (1 - t) * p[i - 1].b + t * p[i].b;
    out[3] = (1 - t) * p[i - 1].tau + t * p[i].tau;
}

/* rgb, tau at v, the limit from above (side > 0: what the renderer's lookup returns, the later
   point holding at a repeated value) or from below (side < 0). */
static void dvr__int_tf_side(const dvr_tf_point *p, size_t n, double v, int side, double out[4])
{
    dvr__int_tf_at(p, n, dvr__int_tf_search(p, n, v, side), v, out);
}

/* ---- segments --------------------------------------------------------- */
typedef struct dvr__int_acc {
    double c[3], T, A;                 /* colour so far, transparency, opacity (A = 1 - T, summed so it
                                          keeps its relative accuracy when thin) */
    const double *table;               /* NULL: exact Psi */
    int tn;
} dvr__int_acc;

static void dvr__int_acc_piece(dvr__int_acc *acc, const double f[4], const double b[4], double l)
{
    if (!(l > 0)) return;
    double rgba[4];
    double zeta = dvr__int_piece_from(acc->table, acc->tn, f[3], f, b[3], b, l, rgba);
    for (int k = 0; k < 3; k++) acc->c[k] += acc->T * rgba[k];
    acc->A += acc->T * rgba[3];
    acc->T *= zeta;
}

/* Walks the pieces front to back. Piece lengths come from differences of adjacent scalar values,
   not of positions u in [0, 1]: 1 - u loses the relative accuracy of a short last piece (a 1e-5
   piece at 1e8 extinction gave 4e-13 errors that way). */
static void dvr__int_segment_walk(const dvr_tf_point *p, size_t n, double sf, double sb, double L,
                                  const double *table, int tn, double out_rgba[4])
{
    out_rgba[0] = out_rgba[1] = out_rgba[2] = out_rgba[3] = 0;
    if (n == 0 || !p || !(L > 0) || sf != sf || sb != sb) return;
    if (L > DBL_MAX) L = DBL_MAX;
    dvr__int_acc acc = { { 0, 0, 0 }, 1, 0, table, tn };
    double front[4], back[4], v0 = sf;
    if (sf == sb) {
        dvr__int_tf_side(p, n, sf, 1, front);
        dvr__int_acc_piece(&acc, front, front, L);
    } else if (sf < sb) {                        /* ascending: split points in order */
        size_t i = dvr__int_tf_search(p, n, sf, 1);      /* first value > sf */
        double ds = sb - sf;
        dvr__int_tf_at(p, n, i, sf, front);
        while (i < n && p[i].value < sb) {
            size_t j = i;
            double v = p[i].value;
            while (j + 1 < n && p[j + 1].value == v) j++;
            dvr__int_tf_copy(&p[i], back);       /* the limit from below */
            dvr__int_acc_piece(&acc, front, back, (v - v0) / ds * L);
            dvr__int_tf_copy(&p[j], front);      /* the limit from above */
            v0 = v;
            i = j + 1;
        }
        dvr__int_tf_side(p, n, sb, -1, back);
        dvr__int_acc_piece(&acc, front, back, v0 == sf ? L : (sb - v0) / ds * L);
    } else {                                     /* descending */
        size_t i = dvr__int_tf_search(p, n, sf, -1);     /* first value >= sf */
        double ds = sf - sb;
        dvr__int_tf_at(p, n, i, sf, front);
        while (i > 0 && p[i - 1].value > sb) {
            size_t j = i - 1, k = i - 1;         /* k: last, j: first with this value */
            double v = p[k].value;
            while (j > 0 && p[j - 1].value == v) j--;
            dvr__int_tf_copy(&p[k], back);       /* the limit from above */
            dvr__int_acc_piece(&acc, front, back, (v0 - v) / ds * L);
            dvr__int_tf_copy(&p[j], front);      /* the limit from below */
            v0 = v;
            i = j;
        }
        dvr__int_tf_side(p, n, sb, 1, back);
        dvr__int_acc_piece(&acc, front, back, v0 == sf ? L : (v0 - sb) / ds * L);
    }
    memcpy(out_rgba, acc.c, sizeof acc.c);
    out_rgba[3] = acc.A < 1 ? acc.A : 1;
}

/* The exact rule: sf, sb the scalar at the front and back, L the world length, tf[0..n-1] the
   transfer function. */
static void dvr__int_segment_exact(const dvr_tf_point *tf, size_t n, double sf, double sb, double L,
                                   double out_rgba[4])
{
    dvr__int_segment_walk(tf, n, sf, sb, L, NULL, 0, out_rgba);
}

/* The table rule, the table built by dvr__int_psi_table_build(table, tn). */
static void dvr__int_segment_table(const double *table, int tn, const dvr_tf_point *tf, size_t n,
                                   double sf, double sb, double L, double out_rgba[4])
{
    dvr__int_segment_walk(tf, n, sf, sb, L, table, tn, out_rgba);
}

/* ---- the seam: a segment by the frame's rule ------------------------- */
/* Segment: va at the front, vb at the back, world length L. The exact rule remembers the transfer
   function at the last segment's back value, which is usually this one's front value: then it looks
   up only the back end, and when no control point lies between the two (the same count of points at
   or below each), the segment is one closed-form piece. */
static void dvr__segment_rgba(const dvr__frame *f, dvr__seg_cache *c, double va, double vb, double L,
                              double out_rgba[4])
{
    if (f->rule == DVR_SEGMENT_RULE_AVERAGE) {
        dvr__tf_lookup(&f->tf, 0.5 * (va + vb), out_rgba);
        double alpha = -expm1(-out_rgba[3] * L);
        for (int k = 0; k < 3; k++) out_rgba[k] *= alpha;
        out_rgba[3] = alpha;
    } else if (f->rule == DVR_SEGMENT_RULE_EXACT) {
        double back[4];
        if (!c->ok || c->v != va) c->ix = dvr__tf_eval(&f->tf, va, c->tf);
        size_t ix = dvr__tf_eval(&f->tf, vb, back);
        if (c->ix == ix) dvr__int_piece(c->tf[3], c->tf, back[3], back, L, out_rgba);
        else dvr__int_segment_exact(f->tf.p, f->tf.n, va, vb, L, out_rgba);
        memcpy(c->tf, back, sizeof back);
        c->ix = ix;
        c->v = vb;
        c->ok = 1;
    } else {
        dvr__int_segment_table(f->psi_table, DVR__PSI_TABLE, f->tf.p, f->tf.n, va, vb, L, out_rgba);
    }
}

/* ---- >>impl-transforms ------------------------------------------------- */
/* The variants of dvr_transform, for comparisons. STABLE_FLOAT is the stable transform kept in the
   per-vertex floats (the y-actives read them as they are: dvr__polygon_screen). STANDARD is the
   textbook one (Foley et al.) in float from the eye at the origin, screen depth K A / w (= z_s +
   K, the homogeneous 1/w scaled): subtracting K later gives eq. (2)'s z_s rounded near K, not 0. */
static void dvr__transform_standard(const dvr__frame *f, const double p[3], float out[3])
{
    float a = (float)p[0] - (float)f->c[0], b = (float)p[1] - (float)f->c[1], c = (float)p[2] - (float)f->c[2];
    float xe = (float)f->R[0] * a + (float)f->R[1] * b + (float)f->R[2] * c + (float)f->t[0];
    float ye = (float)f->R[3] * a + (float)f->R[4] * b + (float)f->R[5] * c + (float)f->t[1];
    float w = (float)f->A - ((float)f->R[6] * a + (float)f->R[7] * b + (float)f->R[8] * c);
    if (!(w > (float)f->near_w)) {
        out[0] = out[1] = out[2] = (float)NAN;
        return;
    }
    out[0] = (float)(0.5 * f->W) + (float)f->es * xe / w;
    out[1] = (float)(0.5 * f->H) + (float)f->es * ye / w;
    out[2] = (float)f->K * (float)f->A / w;                   /* = z_s + K */
}

/* ---- >>impl-models ----------------------------------------------------- */
/* Paper §5.3: each node carries a model of the data in its region, 8 corner values that induce a
   trilinear function over it, and an error.

   Corners. As in the paper, each corner is located in a grid cell and the value interpolated there:
   each drawable cell is cut into tetrahedra (a hexahedron into 6 around its main diagonal, a wedge
   into 3, a pyramid into 2, a polyhedron into a fan per face around its centroid) and the value is
   the tetrahedron's linear interpolant, so a field linear in x, y, z comes out exactly. Each cell
   descends the tree with its bounding box, and is tested only against the corners inside it. Where
   grids overlap, the smallest cell wins. A corner inside no cell (a region reaching past the data,
   as around a curved body) takes the value of the least-squares linear fit to the data vertices of
   its node, or of the nearest ancestor whose vertices spread over enough of its region to
   extrapolate from (a fit to a thin slab would send the far corners anywhere): exact for a linear
   field too, and only ever sampled inside the data, which a preview finds by the boundary faces.

   Error: the largest |model - data| over the data vertices in the region (between them the data is
   their interpolant), the L-infinity norm. A preview must not hide a feature, and a sharp transfer
   function often picks out a narrow range of values: an L2 or mean error averages a thin shock or
   a small vortex core away and calls the node smooth, while L-infinity bounds what the model gets
   wrong anywhere in the region, in scalar units, comparable with the spacing of the control
   points. Kept with it: the data vertices' range in the region, for the optical measure
   (>>impl-preview).

   Cost: per cell whose box holds, on every axis, an end of some node's region (the others can hold
   no corner), a look-up of the points those ends make among the nodes' corners (a large cell
   descends the tree instead), and one descent per data vertex, from near where the one before it
   ended (the vertices listed by the node where it ended, a subtree's in one run, with a float copy
   of each beside it to read in order); the least-squares sums bottom up; the errors bottom up by
   branch and bound (dvr__model_search), which passes over a subtree whose residuals, bounded from
   its own, cannot raise the error found. */

#define DVR__MODEL_FLOATS 11      /* per node: corners 0..7, error, data min, data max */
static float *dvr__model_of(const dvr_scene *scene, size_t v)
{
    return scene->model + DVR__MODEL_FLOATS * v;
}

/* Whether the closed region r meets the box [lo, hi]. */
static int dvr__region_meets(const double r[6], const double lo[3], const double hi[3])
{
    for (int a = 0; a < 3; a++)
        if (hi[a] < r[a] || lo[a] > r[a + 3]) return 0;
    return 1;
}

/* A cell as tetrahedra: point positions and values, and 4 indices each. */
typedef struct dvr__mcell {
    double p[9][3], s[9];
    const int (*tet)[4];
    int ntet;
    double box[6], size;         /* bounding box, and its diagonal squared */
    int edges;                   /* 1 once e and det are set (the first corner tried in the cell) */
    double e[6][3][3], det[6];   /* per tetrahedron: its edges from its first point, their determinant */
} dvr__mcell;

typedef struct dvr__mbuild {
    dvr_scene *scene;
    double *reg;                 /* 6 per node: its region */
    double *mid;                 /* per node: its split, 0.5 (lo + hi) on axis depth % 3 */
    uint32_t *parent;
    double *lsq;                 /* 14 per node: sums of b b^T (10) and s b (4), b = (1, u, v, w) */
    double *fit;                 /* 4 per node: the linear fit in the node's coordinates */
    uint32_t *fit_node;          /* the node whose fit a node uses */
    double *best;                /* 8 per node: size of the cell a corner was found in */
    unsigned char *need;         /* per node: it or a descendant has a corner in no cell */
    unsigned char *depth;        /* per node */
    size_t *end;                 /* per node: the node after its subtree */
    /* the data vertices by the node where their descent ends (dvr__model_bucket) */
    uint64_t *entry;             /* (copy << 56) | (grid << 40) | vertex */
    float *cache;                /* 4 per entry: x, y, z, scalar, where the grid's are floats */
    size_t *start;               /* per node + 1: where its entries begin */
    uint32_t *vend;              /* per vertex item: the node its descent ended at when counted */
    unsigned char *exact;        /* per grid: its entries' float copies are exact */
    double *range;               /* 4 per node: a bound of its residuals to its model, its data range */
    size_t *at_extreme;          /* 2 per node: the entries of its least and greatest residual found */
    double margin;               /* what rounding can add to a residual's bound (dvr__model_search) */
    double *ends[3];             /* per axis: the ends of the nodes' regions, sorted, each once */
    uint32_t *end_bin[3];        /* per axis: where a search among them starts (dvr__model_ends) */
    double *point;               /* 3 per corner point: the nodes' corners, each once (dvr__model_points) */
    size_t point_count;
    uint32_t *slot_point;        /* 8 per node: its corners' points */
    uint32_t *point_hash;        /* open addressing over the points; UINT32_MAX: empty */
    size_t hash_mask;
    size_t end_count[3];
    int pass;                    /* what the workers do (dvr__models_share) */
    int worker, workers;
    /* per worker: */
    size_t item0, item1;         /* its cells or vertices (dvr__model_items) */
    size_t *at;                  /* per node: its entries counted, then where it fills them */
    double *my_best;             /* per corner point: the size of the cell it was found in, for its cells */
    size_t *my_item;             /* per corner point: the cell (its item) that gave it */
    size_t item;                 /* the cell being located, as an item */
    float *my_corner;            /* per corner point: the value found there */
    double value_max;            /* the largest |value| among the entries it filled */
    dvr__mcell *cell;            /* the cell being located */
} dvr__mbuild;

/* Point p in the node's own coordinates: its region mapped to [-1, 1]^3. */
static void dvr__model_local(const double r[6], const double p[3], double u[3])
{
    for (int a = 0; a < 3; a++) {
        double h = 0.5 * (r[a + 3] - r[a]);
        u[a] = h > 0 ? (p[a] - 0.5 * (r[a] + r[a + 3])) / h : 0.0;
    }
}

/* The trilinear model of a node (m: its 8 corners) at world point p. */
static double dvr__model_eval(const float *m, const double r[6], const double p[3])
{
    double u[3];
    for (int a = 0; a < 3; a++) {
        double e = r[a + 3] - r[a];
        u[a] = e > 0 ? (p[a] - r[a]) / e : 0.0;
        if (u[a] < 0) u[a] = 0;
        if (u[a] > 1) u[a] = 1;
    }
    double c0 = (m[0] + (m[1] - m[0]) * u[0]) * (1 - u[1]) + (m[2] + (m[3] - m[2]) * u[0]) * u[1];
    double c1 = (m[4] + (m[5] - m[4]) * u[0]) * (1 - u[1]) + (m[6] + (m[7] - m[6]) * u[0]) * u[1];
    return c0 + (c1 - c0) * u[2];
}

/* Node v and its subtree before the corners are located: regions and parents, no sums, no corner
   found, empty data ranges. */
static size_t dvr__model_init(dvr__mbuild *m, size_t v, const double r[6], int depth, uint32_t parent)
{
    const dvr__node *nd = &m->scene->nodes[v];
    float *md = dvr__model_of(m->scene, v);
    double rl[6], rr[6];
    memcpy(m->reg + 6 * v, r, 6 * sizeof(double));
    m->mid[v] = 0.5 * (r[depth % 3] + r[depth % 3 + 3]);
    m->parent[v] = parent;
    m->depth[v] = (unsigned char)depth;
    for (int i = 0; i < 14; i++) m->lsq[14 * v + (size_t)i] = 0;
    for (int k = 0; k < 8; k++) m->best[8 * v + (size_t)k] = HUGE_VAL;
    md[9] = HUGE_VALF;
    md[10] = -HUGE_VALF;
    dvr__kd_halves(r, depth % 3, rl, rr);
    size_t e = v + 1;
    if (nd->has_left) e = dvr__model_init(m, v + 1, rl, depth + 1, (uint32_t)v);
    if (nd->right) e = dvr__model_init(m, nd->right, rr, depth + 1, (uint32_t)v);
    return m->end[v] = e;
}

/* Entry e's point and value. */
static double dvr__model_entry(const dvr__mbuild *m, size_t e, double p[3])
{
    uint64_t x = m->entry[e];
    const dvr__grid *G = &m->scene->grids[(x >> 40) & 0xffff];
    if (m->exact[(x >> 40) & 0xffff]) {                          /* the entries' copy is exact */
        const float *q = m->cache + 4 * e;
        for (int a = 0; a < 3; a++) p[a] = q[a];
        return q[3];
    }
    size_t k = (size_t)(x & ((UINT64_C(1) << 40) - 1));
    dvr__grid_point(&G->g, k, p);
    return dvr__grid_scalar(G, k);
}

/* Point p with value s into the least-squares sums L (14) of the node of region r. */
static void dvr__model_lsq_add(double *L, const double r[6], const double p[3], double s)
{
    double b[4] = { 1 };
    dvr__model_local(r, p, b + 1);
    for (int a = 0, n = 0; a < 4; a++)
        for (int c = a; c < 4; c++) L[n++] += b[a] * b[c];
    for (int a = 0; a < 4; a++) L[10 + a] += s * b[a];
}

/* Entry e's value less the model mc (region rc) at its point, as dvr__model_eval computes it. */
static double dvr__model_residual(const dvr__mbuild *m, size_t e, const float *mc, const double rc[6])
{
    double p[3], s = dvr__model_entry(m, e, p);
    return s - dvr__model_eval(mc, rc, p);
}

#define DVR__MODEL_SCAN 32           /* a subtree with no more entries is visited whole */

/* Entries [e0, e1) visited: into lo[0], hi[0], and where they are (at[0], at[1]). */
static void dvr__model_scan(const dvr__mbuild *m, const float *mv, const double rv[6], size_t e0, size_t e1,
                            double lo[2], double hi[2], size_t at[2])
{
    for (size_t e = e0; e < e1; e++) {
        double d = dvr__model_residual(m, e, mv, rv);
        if (d < lo[0]) lo[0] = d, at[0] = e;
        if (d > hi[0]) hi[0] = d, at[1] = e;
    }
}

/* The errors by branch and bound. Into [lo[0], hi[0]]: the least and greatest residual (value
   less model) to node v's model over the data vertices of node g's subtree that are visited, g in
   v's subtree and a bound of each child's residuals to its own model known (m->range); into
   [lo[1], hi[1]], a bound of those of the vertices not visited. Below g, a child's residuals to v's
   model lie within its own bound plus the range of (its model - v's model) over its region, a
   trilinear function whose range is that of its 8 corner values; a child whose bound, widened by
   `margin` (rounding), lies within +-(the largest |residual| visited) cannot raise that and is not
   visited. So the error comes out exact. Vertices are visited twice where they lie on a split
   plane, which a largest value does not see. */
static void dvr__model_search(const dvr__mbuild *m, const float *mv, const double rv[6], size_t g, double margin,
                              double lo[2], double hi[2], size_t at[2])
{
    const dvr__node *nd = &m->scene->nodes[g];
    size_t ch[2];
    double blo[2], bhi[2];
    int nc = 0;
    if (m->start[m->end[g]] - m->start[g] <= DVR__MODEL_SCAN) {
        dvr__model_scan(m, mv, rv, m->start[g], m->start[m->end[g]], lo, hi, at);
        return;
    }
    dvr__model_scan(m, mv, rv, m->start[g], m->start[g + 1], lo, hi, at);
    if (nd->has_left && m->range[4 * (g + 1)] <= m->range[4 * (g + 1) + 1]) ch[nc++] = g + 1;   /* with vertices */
    if (nd->right && m->range[4 * nd->right] <= m->range[4 * nd->right + 1]) ch[nc++] = nd->right;
    for (int i = 0; i < nc; i++) {
        const double *rc = m->reg + 6 * ch[i], *R = m->range + 4 * ch[i];
        const float *mc = dvr__model_of(m->scene, ch[i]);
        double dmin = HUGE_VAL, dmax = -HUGE_VAL;
        for (int k = 0; k < 8; k++) {
            double q[3], d;
            dvr__box_corner(rc, k, q);
            d = dvr__model_eval(mc, rc, q) - dvr__model_eval(mv, rv, q);
            if (d < dmin) dmin = d;
            if (d > dmax) dmax = d;
        }
        blo[i] = R[0] + dmin - margin;
        bhi[i] = R[1] + dmax + margin;
    }
    if (nc == 2 && fmax(bhi[1], -blo[1]) > fmax(bhi[0], -blo[0])) {       /* the wider first */
        size_t c = ch[0];
        double l = blo[0], h = bhi[0];
        ch[0] = ch[1], blo[0] = blo[1], bhi[0] = bhi[1];
        ch[1] = c, blo[1] = l, bhi[1] = h;
    }
    for (int i = 0; i < nc; i++) {
        double err = fmax(hi[0], -lo[0]);
        if (!(blo[i] >= -err && bhi[i] <= err)) dvr__model_search(m, mv, rv, ch[i], margin, lo, hi, at);
        else {
            lo[1] = fmin(lo[1], blo[i]);
            hi[1] = fmax(hi[1], bhi[i]);
        }
    }
}

/* Node v's error (the greatest |residual| over the data vertices of its closed region) and data
   range, its children's known. */
static void dvr__model_node(const dvr__mbuild *m, size_t v)
{
    const dvr__node *nd = &m->scene->nodes[v];
    float *md = dvr__model_of(m->scene, v);
    double *R = m->range + 4 * v, lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL };
    double smin = HUGE_VAL, smax = -HUGE_VAL;
    for (size_t e = m->start[v]; e < m->start[v + 1]; e++) {
        double p[3], s = dvr__model_entry(m, e, p);
        if (s < smin) smin = s;
        if (s > smax) smax = s;
    }
    for (int i = 0; i < 2; i++) {
        size_t c = i ? nd->right : nd->has_left ? v + 1 : 0;
        if (!c) continue;
        if (m->range[4 * c + 2] < smin) smin = m->range[4 * c + 2];
        if (m->range[4 * c + 3] > smax) smax = m->range[4 * c + 3];
    }
    size_t at[2] = { 0, 0 };
    for (int i = 0; i < 2; i++) {                       /* first the children's extremes */
        size_t c = i ? nd->right : nd->has_left ? v + 1 : 0;
        if (c && m->range[4 * c] <= m->range[4 * c + 1])
            for (int k = 0; k < 2; k++)
                dvr__model_scan(m, md, m->reg + 6 * v, m->at_extreme[2 * c + (size_t)k],
                                m->at_extreme[2 * c + (size_t)k] + 1, lo, hi, at);
    }
    dvr__model_search(m, md, m->reg + 6 * v, v, m->margin, lo, hi, at);
    m->at_extreme[2 * v] = at[0], m->at_extreme[2 * v + 1] = at[1];
    R[0] = fmin(lo[0], lo[1]), R[1] = fmax(hi[0], hi[1]), R[2] = smin, R[3] = smax;
    md[8] = dvr__float_up(lo[0] <= hi[0] ? fmax(md[8], fmax(hi[0], -lo[0])) : md[8]);
    md[9] = smin < HUGE_VAL ? dvr__float_down(smin) : HUGE_VALF;
    md[10] = smax > -HUGE_VAL ? dvr__float_up(smax) : -HUGE_VALF;
}

/* The subtrees whose errors a pass shares out: rooted at this depth (the nodes above it follow
   on one worker, their subtrees done). */
#define DVR__MODEL_SHARE_DEPTH 6

/* The least-squares sums of every node, bottom up: each entry once, into the node where its
   descent ended, in that node's coordinates; a node's sums then go into its parent's, moved to the
   parent's coordinates (b = (1, u) is affine in the child's: u_parent = beta + alpha u_child, per
   axis), less those of the copies made at the parent's split, which count only below it (each is
   also put, in its own coordinates, into the node at the depth its mark names: sub). The nodes'
   own entries are summed on the workers (dvr__model_own_sums), each node's by one in entry order;
   the rest follows on one. */
static void dvr__model_own_sums(dvr__mbuild *m, int t)
{
    size_t n = m->scene->node_count, total = m->start[n] ? m->start[n] : 1;
    for (size_t v = 0; v < n; v++) {
        if ((m->start[v] + m->start[v + 1]) / 2 * (size_t)m->workers / total != (size_t)t) continue;
        for (size_t e = m->start[v]; e < m->start[v + 1]; e++) {
            double p[3], s = dvr__model_entry(m, e, p);
            dvr__model_lsq_add(m->lsq + 14 * v, m->reg + 6 * v, p, s);
        }
    }
}

static void dvr__models_pass(dvr__mbuild *w, int pass);

static void dvr__model_sums(dvr__mbuild *w, double *sub)
{
    dvr__mbuild *m = &w[0];
    size_t n = m->scene->node_count;
    for (size_t i = 0; i < 14 * n; i++) sub[i] = 0;
    dvr__models_pass(w, 4);
    for (size_t v = 0; v < n; v++)
        for (size_t e = m->start[v]; e < m->start[v + 1]; e++) {
            unsigned mark = (unsigned)(m->entry[e] >> 56);
            if (!mark) continue;
            double p[3], s = dvr__model_entry(m, e, p);
            size_t x = v;
            while (m->depth[x] > mark) x = m->parent[x];
            dvr__model_lsq_add(sub + 14 * x, m->reg + 6 * x, p, s);
        }
    for (size_t v = n; v-- > 1;) {
        const double *rc = m->reg + 6 * v, *rp = m->reg + 6 * m->parent[v];
        double A[4][4] = { { 1 } }, M[4][4], t[4], *L = m->lsq + 14 * v, *Lp = m->lsq + 14 * m->parent[v];
        for (int a = 0; a < 3; a++) {
            double hp = 0.5 * (rp[a + 3] - rp[a]), hc = 0.5 * (rc[a + 3] - rc[a]);
            A[a + 1][0] = hp > 0 ? (0.5 * (rc[a] + rc[a + 3]) - 0.5 * (rp[a] + rp[a + 3])) / hp : 0.0;
            A[a + 1][a + 1] = hp > 0 ? hc / hp : 0.0;
        }
        for (int a = 0, k = 0; a < 4; a++)
            for (int c = a; c < 4; c++, k++) M[a][c] = M[c][a] = L[k] - sub[14 * v + (size_t)k];
        for (int a = 0; a < 4; a++) t[a] = L[10 + a] - sub[14 * v + 10 + (size_t)a];
        for (int i = 0, k = 0; i < 4; i++)
            for (int j = i; j < 4; j++, k++) {
                double acc = 0;
                for (int a = 0; a < 4; a++)
                    for (int c = 0; c < 4; c++) acc += A[i][a] * M[a][c] * A[j][c];
                Lp[k] += acc;
            }
        for (int i = 0; i < 4; i++) {
            double acc = 0;
            for (int a = 0; a < 4; a++) acc += A[i][a] * t[a];
            Lp[10 + i] += acc;
        }
    }
}

/* The corner points. A corner's value is its point's alone: every cell whose box holds the point is
   tried at it, whichever nodes share it. So the cells are tried at each point once, and a node's
   corners take their points' values (dvr__models_merge). */
static size_t dvr__model_point_slot(const dvr__mbuild *m, const double q[3])
{
    uint64_t h = UINT64_C(0x9e3779b97f4a7c15);
    for (int a = 0; a < 3; a++) {
        double x = q[a] + 0.0;                               /* -0 as 0: points are equal by value */
        uint64_t b;
        memcpy(&b, &x, sizeof b);
        h = (h ^ b) * UINT64_C(0xff51afd7ed558ccd);
        h ^= h >> 32;
    }
    return (size_t)h & m->hash_mask;
}

/* The point at q, or UINT32_MAX when no node has a corner there. */
static uint32_t dvr__model_point_find(const dvr__mbuild *m, const double q[3])
{
    for (size_t i = dvr__model_point_slot(m, q);; i = (i + 1) & m->hash_mask) {
        uint32_t id = m->point_hash[i];
        if (id == UINT32_MAX) return id;
        const double *p = m->point + 3 * (size_t)id;
        if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2]) return id;
    }
}

/* Every node's corners as points, each once. 0 when out of memory. */
static int dvr__model_points(dvr__mbuild *m)
{
    const dvr_allocator *al = &m->scene->allocator;
    size_t n = m->scene->node_count, cap = 16;
    while (cap < 16 * n) cap <<= 1;                          /* at most half full */
    m->point_hash = (uint32_t *)dvr__alloc_array(al, cap, sizeof(uint32_t));
    m->point = (double *)dvr__alloc_array(al, n, 24 * sizeof(double));
    m->slot_point = (uint32_t *)dvr__alloc_array(al, n, 8 * sizeof(uint32_t));
    if (!m->point_hash || !m->point || !m->slot_point) return 0;
    m->hash_mask = cap - 1;
    for (size_t i = 0; i < cap; i++) m->point_hash[i] = UINT32_MAX;
    m->point_count = 0;
    for (size_t v = 0; v < n; v++)
        for (int k = 0; k < 8; k++) {
            double q[3];
            dvr__box_corner(m->reg + 6 * v, k, q);
            uint32_t id = dvr__model_point_find(m, q);
            if (id == UINT32_MAX) {                          /* a new point: into the first free place */
                size_t i = dvr__model_point_slot(m, q);
                while (m->point_hash[i] != UINT32_MAX) i = (i + 1) & m->hash_mask;
                id = m->point_hash[i] = (uint32_t)m->point_count++;
                memcpy(m->point + 3 * (size_t)id, q, sizeof q);
            }
            m->slot_point[8 * v + (size_t)k] = id;
        }
    return 1;
}

static int dvr__double_order(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The ends of the nodes' regions on each axis, sorted and each once (m->ends): a cell's box holds a
   corner of some node only if it holds one of them on every axis. They are the scene's bounds and
   the splits of the nodes that have a child (a region's end is its own bound or an ancestor's
   split). m->end_bin[a][b]: the first end at or above the start of bin b of DVR__MODEL_END_BINS
   over the bounds, where a search starts. 0 when out of memory. */
#define DVR__MODEL_END_BINS 4096
#define DVR__MODEL_CANDIDATES 64   /* a cell whose box holds more ends' points than this goes down the tree */
static int dvr__model_ends(dvr__mbuild *m)
{
    const dvr_scene *scene = m->scene;
    size_t n = scene->node_count;
    const double *R = scene->info.bounds;
    for (int a = 0; a < 3; a++) {
        double *x = (double *)dvr__alloc_array(&scene->allocator, n + 2, sizeof(double));
        uint32_t *bin = (uint32_t *)dvr__alloc_array(&scene->allocator, DVR__MODEL_END_BINS + 1, sizeof(uint32_t));
        size_t k = 0, c = 0;
        m->ends[a] = x;
        m->end_bin[a] = bin;
        if (!x || !bin) return 0;
        x[c++] = R[a];
        x[c++] = R[a + 3];
        for (size_t v = 0; v < n; v++)
            if (m->depth[v] % 3 == a && (scene->nodes[v].has_left || scene->nodes[v].right))
                x[c++] = 0.5 * (m->reg[6 * v + (size_t)a] + m->reg[6 * v + 3 + (size_t)a]);
        qsort(x, c, sizeof(double), dvr__double_order);
        for (size_t i = 0; i < c; i++)
            if (!k || x[i] != x[k - 1]) x[k++] = x[i];
        m->end_count[a] = k;
        for (size_t b = 0, i = 0; b <= DVR__MODEL_END_BINS; b++) {
            double at = R[a] + (R[a + 3] - R[a]) * (double)b / DVR__MODEL_END_BINS;
            while (i < k && x[i] < at) i++;
            bin[b] = (uint32_t)i;
        }
    }
    return 1;
}

/* The first end on axis a at or above q (m->end_count[a] if none). */
static size_t dvr__model_end_at(const dvr__mbuild *m, int a, double q)
{
    const double *x = m->ends[a], *R = m->scene->info.bounds;
    size_t k = m->end_count[a];
    double g = (q - R[a]) / (R[a + 3] - R[a]) * DVR__MODEL_END_BINS;
    size_t i = m->end_bin[a][g > 0 ? (g < DVR__MODEL_END_BINS ? (size_t)g : DVR__MODEL_END_BINS) : 0];
    while (i > 0 && x[i - 1] >= q) i--;                  /* whatever the bin's rounding */
    while (i < k && x[i] < q) i++;
    return i;
}

/* The determinant of the rows a, b, c. */
static double dvr__model_det3(const double a[3], const double b[3], const double c[3])
{
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
         + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* The value at q of the first of the cell's tetrahedra that holds it (its barycentric coordinates
   within 1e-9), into *out; 0 if none holds it. */
static int dvr__mcell_value(dvr__mcell *c, const double q[3], float *out)
{
    if (!c->edges)
        for (int t = 0; t < c->ntet; t++) {
            const int *T = c->tet[t];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) c->e[t][j][i] = c->p[T[j + 1]][i] - c->p[T[0]][i];
            c->det[t] = dvr__model_det3(c->e[t][0], c->e[t][1], c->e[t][2]);
        }
    c->edges = 1;
    for (int t = 0; t < c->ntet; t++) {
        const int *T = c->tet[t];
        const double *A = c->p[T[0]], *s = c->s, det = c->det[t];
        double (*e)[3] = c->e[t];
        double d[3], l[3], tol = 1e-9;                      /* q - A */
        for (int i = 0; i < 3; i++) d[i] = q[i] - A[i];
        if (det == 0 || !isfinite(det)) continue;
        l[0] = dvr__model_det3(d, e[1], e[2]) / det;
        l[1] = dvr__model_det3(e[0], d, e[2]) / det;
        l[2] = dvr__model_det3(e[0], e[1], d) / det;
        if (l[0] < -tol || l[1] < -tol || l[2] < -tol || l[0] + l[1] + l[2] > 1 + tol) continue;
        *out = (float)(s[T[0]] + l[0] * (s[T[1]] - s[T[0]]) + l[1] * (s[T[2]] - s[T[0]])
                       + l[2] * (s[T[3]] - s[T[0]]));
        return 1;
    }
    return 0;
}

/* The cell being located (m->cell) tried at corner point id, unless it was found in a smaller cell:
   the cell's tetrahedra against the point. */
static void dvr__model_try(dvr__mbuild *m, uint32_t id)
{
    dvr__mcell *c = m->cell;
    double *best = m->my_best + id;
    if (c->size < *best && dvr__mcell_value(c, m->point + 3 * (size_t)id, m->my_corner + id)) {
        *best = c->size;
        m->my_item[id] = m->item;
    }
}

/* The descent of the cell being located (m->cell) through node v, whose closed region meets the
   cell's box, and, left first, each child whose region does (the parent's did: the child's need
   only be compared on the split axis): at each node, its corners inside the box are tried. */
static void dvr__model_descend(dvr__mbuild *m, size_t v, int depth)
{
    dvr__mcell *c = m->cell;
    const dvr__node *nd = &m->scene->nodes[v];
    const double *r = m->reg + 6 * v, *lo = c->box, *hi = c->box + 3;
    int in[3][2], a = 0;         /* in[a][h]: r's low (h 0) or high end on axis a is in the box */
    for (; a < 3; a++) {
        in[a][0] = lo[a] <= r[a] && r[a] <= hi[a];
        in[a][1] = lo[a] <= r[a + 3] && r[a + 3] <= hi[a];
        if (!in[a][0] && !in[a][1]) break;                  /* no corner in the box */
    }
    for (int k = 0; a == 3 && k < 8; k++)
        if (in[0][k & 1] && in[1][(k >> 1) & 1] && in[2][(k >> 2) & 1]) dvr__model_try(m, m->slot_point[8 * v + (size_t)k]);
    int axis = depth % 3;
    double mid = 0.5 * (r[axis] + r[axis + 3]);
    if (nd->has_left && lo[axis] <= mid) dvr__model_descend(m, v + 1, depth + 1);
    if (nd->right && hi[axis] >= mid) dvr__model_descend(m, nd->right, depth + 1);
}

/* Point k of a cell: vertex v of grid G. */
static void dvr__mcell_set(dvr__mcell *c, int k, const dvr__grid *G, size_t v)
{
    dvr__grid_point(&G->g, v, c->p[k]);
    c->s[k] = dvr__grid_scalar(G, v);
}

/* A cell whose np points are set: its box and size, then its location. A cell with a point or value
   not finite is left out. */
static void dvr__model_cell(dvr__mbuild *m, dvr__mcell *c, int np)
{
    for (int k = 0; k < np; k++) {
        if (!isfinite(c->s[k])) return;
        for (int a = 0; a < 3; a++) {
            if (!isfinite(c->p[k][a])) return;
            if (!k || c->p[k][a] < c->box[a]) c->box[a] = c->p[k][a];
            if (!k || c->p[k][a] > c->box[a + 3]) c->box[a + 3] = c->p[k][a];
        }
    }
    size_t e0[3], e1[3], candidates = 1;
    for (int a = 0; a < 3; a++) {                       /* a corner in the box needs an end on each axis */
        e0[a] = e1[a] = dvr__model_end_at(m, a, c->box[a]);
        while (e1[a] < m->end_count[a] && m->ends[a][e1[a]] <= c->box[a + 3] && e1[a] - e0[a] <= DVR__MODEL_CANDIDATES)
            e1[a]++;
        if (e1[a] == e0[a]) return;
        candidates *= e1[a] - e0[a];
    }
    c->size = dvr__diag2(c->box, c->box + 3);
    if (!dvr__region_meets(m->reg, c->box, c->box + 3)) return;
    c->edges = 0;
    m->cell = c;
    if (candidates <= DVR__MODEL_CANDIDATES) {          /* the points their ends make, where they are corners */
        for (size_t i = e0[0]; i < e1[0]; i++)
            for (size_t j = e0[1]; j < e1[1]; j++)
                for (size_t k = e0[2]; k < e1[2]; k++) {
                    double q[3] = { m->ends[0][i], m->ends[1][j], m->ends[2][k] };
                    uint32_t id = dvr__model_point_find(m, q);
                    if (id != UINT32_MAX) dvr__model_try(m, id);
                }
        m->cell = NULL;
        return;
    }
    size_t v = 0;                /* a large cell: down the tree from the deepest node that holds its box */
    int depth = 0;
    for (;;) {
        const dvr__node *nd = &m->scene->nodes[v];
        const double *r = m->reg + 6 * v;
        int a = depth % 3;
        double mid = 0.5 * (r[a] + r[a + 3]);
        if (!(r[a] <= c->box[a] && c->box[a + 3] <= r[a + 3])) break;    /* the root's may not */
        if (nd->has_left && c->box[a + 3] < mid) v = v + 1;
        else if (nd->right && c->box[a] > mid) v = nd->right;
        else break;
        depth++;
    }
    dvr__model_descend(m, v, depth);
    m->cell = NULL;
}

/* The cuts into tetrahedra, by point index in VTK order, but a hexahedron's in lattice order
   (corner bits: 1 = +i, 2 = +j, 4 = +k). Its 6 tetrahedra go around the diagonal from corner 0 to
   7: 0, 0+e_a, 0+e_a+e_b, 7 for each order a, b of the axes. */
static const int dvr__hex_tets[6][4] = {
    { 0, 1, 3, 7 }, { 0, 1, 5, 7 }, { 0, 2, 3, 7 }, { 0, 2, 6, 7 }, { 0, 4, 5, 7 }, { 0, 4, 6, 7 }
};
static const int dvr__wedge_tets[3][4] = { { 0, 1, 2, 3 }, { 1, 2, 3, 4 }, { 2, 3, 4, 5 } };
static const int dvr__pyramid_tets[2][4] = { { 0, 1, 2, 4 }, { 0, 2, 3, 4 } };
static const int dvr__tetra_tets[1][4] = { { 0, 1, 2, 3 } };

/* A polyhedral grid's cells as fans of tetrahedra from the cell's centroid (the mean of its faces'
   points) to each face, taken once for each cell it bounds (its owner, and its neighbour if
   internal): pass 0 sums x, y, z, scalar and count per cell, pass 1 locates the fans. */
static void dvr__model_locate_fans(dvr__mbuild *m, const dvr__grid *G)
{
    const dvr_grid *g = &G->g;
    const dvr_allocator *al = &m->scene->allocator;
    dvr__mcell c = { .tet = dvr__tetra_tets, .ntet = 1 };
    double *cen = (double *)dvr__alloc_array(al, g->cell_count, 5 * sizeof(double));
    if (!cen) return;                         /* the corners then come from the fits */
    for (size_t i = 0; i < 5 * g->cell_count; i++) cen[i] = 0;
    for (int pass = 0; pass < 2; pass++)
        for (size_t f = 0; f < g->face_count; f++) {
            size_t a0 = (size_t)dvr__read_index(g->face_offsets, g->index_type, f);
            size_t e = (size_t)dvr__read_index(g->face_offsets, g->index_type, f + 1);
            for (size_t side = 0; side < 2 && (side == 0 || f < g->internal_face_count); side++) {
                size_t cell = (size_t)dvr__read_index(side ? g->neighbour : g->owner, g->index_type, f);
                double *z = cen + 5 * cell;
                if (pass == 0) {
                    for (size_t q = a0; q < e; q++) {     /* the face's points, read as point 1 */
                        dvr__mcell_set(&c, 1, G, (size_t)dvr__read_index(g->face_points, g->index_type, q));
                        for (int a = 0; a < 3; a++) z[a] += c.p[1][a];
                        z[3] += c.s[1];
                        z[4] += 1;
                    }
                } else if (z[4] > 0) {
                    for (int a = 0; a < 3; a++) c.p[0][a] = z[a] / z[4];
                    c.s[0] = z[3] / z[4];
                    for (size_t q = a0 + 1; q + 1 < e; q++) {
                        size_t at[3] = { a0, q, q + 1 };
                        for (int k = 0; k < 3; k++)
                            dvr__mcell_set(&c, k + 1, G,
                                           (size_t)dvr__read_index(g->face_points, g->index_type, at[k]));
                        dvr__model_cell(m, &c, 4);
                    }
                }
            }
        }
    dvr__free(al, cen);
}

/* The items of grid G a pass shares out: its cells, or its vertices; a polyhedral grid's cells are
   one item. */
static size_t dvr__model_items(const dvr__grid *G, int cells)
{
    if (G->g.kind == DVR_GRID_SURFACE) return 0;
    if (!cells) return G->vertex_count;
    return G->g.kind == DVR_GRID_POLYHEDRAL ? 1 : G->cell_count;
}

/* Whether cell item `it` is the worker's: cells in chunks dealt round (their costs vary over the
   grids; vertices go in one run, [item0, item1), as their order matters: dvr__models_buckets). */
#define DVR__MODEL_CHUNK 1024
static int dvr__model_mine(dvr__mbuild *m, size_t it)
{
    m->item = it;
    return (it / DVR__MODEL_CHUNK) % (size_t)m->workers == (size_t)m->worker;
}

/* The corners, located cell by cell in grid G, whose first item is `it`. */
static void dvr__model_locate_grid(dvr__mbuild *m, const dvr__grid *G, size_t it)
{
    static const int hex_vtk[8] = { 0, 1, 3, 2, 4, 5, 7, 6 };   /* lattice corner -> VTK point */
    const dvr_grid *g = &G->g;
    dvr__mcell c = { .tet = dvr__hex_tets, .ntet = 6 };
    if (dvr__is_structured(g)) {
        size_t ni = (size_t)g->ni, sk = ni * (size_t)g->nj, cell = 0;
        for (long kk = 0; kk + 1 < g->nk; kk++)
            for (long j = 0; j + 1 < g->nj; j++)
                for (long i = 0; i + 1 < g->ni; i++, cell++) {
                    if (!dvr__model_mine(m, it + cell) || dvr__cell_is_bad(G, cell)) continue;
                    size_t b = (size_t)i + ni * ((size_t)j + (size_t)g->nj * (size_t)kk);
                    for (int k = 0; k < 8; k++)          /* lattice corner k */
                        dvr__mcell_set(&c, k, G,
                                       b + ((k & 1) ? 1 : 0) + ((k & 2) ? ni : 0) + ((k & 4) ? sk : 0));
                    dvr__model_cell(m, &c, 8);
                }
    } else if (g->kind == DVR_GRID_UNSTRUCTURED) {
        int np = 0, nf;
        const signed char(*fl)[4];
        for (size_t cell = 0, off = 0; cell < g->cell_count; off += (size_t)np, cell++) {
            int type = g->cell_types ? g->cell_types[cell] : DVR_CELL_TETRA;
            dvr__cell_shape(type, &np, &nf, &fl);
            if (!dvr__model_mine(m, it + cell)) continue;
            for (int k = 0; k < np; k++) {
                int slot = type == DVR_CELL_HEXAHEDRON ? hex_vtk[k] : k;
                dvr__mcell_set(&c, k, G, (size_t)dvr__read_index(g->cells, g->index_type, off + (size_t)slot));
            }
            if (type == DVR_CELL_HEXAHEDRON) { c.tet = dvr__hex_tets; c.ntet = 6; }
            else if (type == DVR_CELL_WEDGE) { c.tet = dvr__wedge_tets; c.ntet = 3; }
            else if (type == DVR_CELL_PYRAMID) { c.tet = dvr__pyramid_tets; c.ntet = 2; }
            else { c.tet = dvr__tetra_tets; c.ntet = 1; }
            dvr__model_cell(m, &c, np);
        }
    } else if (g->kind == DVR_GRID_POLYHEDRAL && dvr__model_mine(m, it))
        dvr__model_locate_fans(m, G);
}

/* Data vertex p (x, y, z, value) as an entry of node v: counted (fill 0), or filled with id and
   the vertex as floats. */
static void dvr__model_put(dvr__mbuild *m, size_t v, const double p[4], uint64_t copy, uint64_t id, int fill)
{
    if (fill) {
        float *q = m->cache + 4 * m->at[v];
        m->entry[m->at[v]] = copy << 56 | id;
        for (int k = 0; k < 4; k++) q[k] = (float)p[k];
        if (fabs(p[3]) > m->value_max) m->value_max = fabs(p[3]);
    }
    m->at[v]++;
}

/* Where the descent of data vertex p ends (a node without the child it would go on to), into m->at
   (dvr__model_put). On a split plane the descent goes both ways: the right one is a copy, marked
   with the depth of that split plus 1 (it counts only below it). Returns the node it ended at, or
   UINT32_MAX where it went both ways. */
static uint32_t dvr__model_end(dvr__mbuild *m, size_t v, int depth, const double p[4], uint64_t copy, uint64_t id,
                               int fill)
{
    for (;;) {
        const dvr__node *nd = &m->scene->nodes[v];
        int axis = depth % 3;
        double mid = m->mid[v];
        int left = nd->has_left && p[axis] <= mid, right = nd->right && p[axis] >= mid;
        if (left && right) {
            dvr__model_end(m, v + 1, depth + 1, p, copy, id, fill);
            dvr__model_end(m, nd->right, depth + 1, p, (uint64_t)depth + 1, id, fill);
            return UINT32_MAX;
        }
        if (!left && !right) {
            dvr__model_put(m, v, p, copy, id, fill);
            return (uint32_t)v;
        }
        v = left ? v + 1 : nd->right;
        depth++;
    }
}

/* Where the descent of p can start: the lowest node at or above `near` (where a nearby vertex's
   descent ended) whose region holds p strictly inside, or the root. The descent from the root
   passes through any such node: each split above it is a side of its region, and p lies strictly
   on the node's side of each. So `near` may be any node; a near one saves the climb. */
static size_t dvr__model_start(const dvr__mbuild *m, size_t v, const double p[3])
{
    for (; v > 0; v = m->parent[v]) {
        const double *r = m->reg + 6 * v;
        if (r[0] < p[0] && p[0] < r[3] && r[1] < p[1] && p[1] < r[4] && r[2] < p[2] && p[2] < r[5]) break;
    }
    return v;
}

/* The worker's data vertices (of every grid but surfaces, drawn, finite) to where their descents
   end: counted, each end kept in m->vend (UINT32_MAX - 1: the vertex is left out), or filled
   there (a descent made again only where it went both ways). A vertex's descent starts near the
   end of the one before it (dvr__model_start), as the vertices of a grid come in lattice order. */
static void dvr__model_bucket(dvr__mbuild *m, int fill)
{
    const dvr_scene *scene = m->scene;
    size_t near = 0;
    for (size_t gi = 0, it = 0; gi < scene->grid_count; it += dvr__model_items(&scene->grids[gi], 0), gi++) {
        const dvr__grid *G = &scene->grids[gi];
        if (G->g.kind == DVR_GRID_SURFACE) continue;
        if (m->item1 <= it) break;
        size_t lo = it > m->item0 ? 0 : m->item0 - it, hi = m->item1 - it < G->vertex_count ? m->item1 - it : G->vertex_count;
        for (size_t v = lo; v < hi; v++) {
            double p[4];
            uint32_t *end = m->vend + it + v;
            uint64_t id = (uint64_t)gi << 40 | v;
            if (fill && *end == UINT32_MAX - 1) continue;
            if (!fill && ((G->g.iblank && dvr__is_structured(&G->g) && G->g.iblank[dvr__grid_at(&G->g, v)] == 0)
                          || !dvr__point_finite(G, v, 1) || !isfinite(dvr__grid_scalar(G, v)))) {
                *end = UINT32_MAX - 1;
                continue;
            }
            p[3] = dvr__grid_scalar(G, v);
            dvr__grid_point(&G->g, v, p);
            if (!fill) {
                size_t v0 = dvr__model_start(m, near, p);
                *end = dvr__model_end(m, v0, m->depth[v0], p, 0, id, 0);
                if (*end != UINT32_MAX) near = *end;
            } else if (*end == UINT32_MAX) dvr__model_end(m, 0, 0, p, 0, id, 1);
            else dvr__model_put(m, *end, p, 0, id, 1);
        }
    }
}

/* Solves the 4x4 normal equations L by Cholesky; 0 if singular, or if the vertices fill too thin a
   part of the region to extrapolate from: pivot j > 0 is the count times the variance along axis j
   given the others, and must exceed 0.05 times the count (a uniform spread gives 1/3). */
static int dvr__model_solve(const double *L, double x[4])
{
    double A[4][4], y[4];
    if (L[0] < 4) return 0;                   /* fewer than 4 vertices */
    for (int i = 0, n = 0; i < 4; i++)
        for (int j = i; j < 4; j++) A[i][j] = A[j][i] = L[n++];
    for (int j = 0; j < 4; j++) {
        double d = A[j][j];
        for (int k = 0; k < j; k++) d -= A[j][k] * A[j][k];
        if (!(d > (j ? 0.05 : 0.5) * L[0])) return 0;
        A[j][j] = sqrt(d);
        for (int i = j + 1; i < 4; i++) {
            double s = A[i][j];
            for (int k = 0; k < j; k++) s -= A[i][k] * A[j][k];
            A[i][j] = s / A[j][j];
        }
    }
    for (int i = 0; i < 4; i++) {
        double s = L[10 + i];
        for (int k = 0; k < i; k++) s -= A[i][k] * y[k];
        y[i] = s / A[i][i];
    }
    for (int i = 3; i >= 0; i--) {
        double s = y[i];
        for (int k = i + 1; k < 4; k++) s -= A[k][i] * x[k];
        x[i] = s / A[i][i];
    }
    return 1;
}

/* Which nodes may need a fit: those that, or a descendant of which, have a corner in no cell. */
static int dvr__model_need(dvr__mbuild *m)
{
    size_t n = m->scene->node_count;
    for (size_t v = 0; v < n; v++) {
        m->need[v] = 0;
        for (int k = 0; k < 8; k++)
            if (!(m->best[8 * v + (size_t)k] < HUGE_VAL)) m->need[v] = 1;
    }
    for (size_t v = n; v-- > 1;)
        if (m->need[v]) m->need[m->parent[v]] = 1;
    return m->need[0];
}

/* The fits (their sums made by dvr__model_sums), and from them the corners inside no cell. The fits are
   solved in prefix order (parents first), and a node whose own is singular takes its parent's.
   The errors start at 0. */
static void dvr__model_fits(dvr__mbuild *m)
{
    size_t n = m->scene->node_count;
    for (size_t v = 0; v < n; v++) {
        float *md = dvr__model_of(m->scene, v);
        md[8] = 0;
        if (!m->need[v]) continue;
        if (dvr__model_solve(m->lsq + 14 * v, m->fit + 4 * v)) m->fit_node[v] = (uint32_t)v;
        else if (v > 0) m->fit_node[v] = m->fit_node[m->parent[v]];
        else {                                          /* the root: the mean, or 0 */
            m->fit[0] = m->lsq[0] > 0 ? m->lsq[10] / m->lsq[0] : 0.0;
            m->fit[1] = m->fit[2] = m->fit[3] = 0;
            m->fit_node[0] = 0;
        }
        const double *x = m->fit + 4 * m->fit_node[v], *xr = m->reg + 6 * m->fit_node[v];
        for (int k = 0; k < 8; k++) {
            double q[3], u[3];
            if (m->best[8 * v + (size_t)k] < HUGE_VAL) continue;
            dvr__box_corner(m->reg + 6 * v, k, q);
            dvr__model_local(xr, q, u);
            md[k] = (float)(x[0] + x[1] * u[0] + x[2] * u[1] + x[3] * u[2]);
        }
    }
}

/* What a worker does in each pass (m->pass): -1 its cells; 2 its vertices counted where their
   descents end, 3 filled there; 1 its nodes' errors. */
static void dvr__models_share(void *ctx, int t)
{
    dvr__mbuild *m = (dvr__mbuild *)ctx + t;
    const dvr_scene *scene = m->scene;
    size_t n = scene->node_count;
    if (m->pass < 0) {
        for (size_t i = 0; i < m->point_count; i++) m->my_best[i] = HUGE_VAL;
        for (size_t gi = 0, it = 0; gi < scene->grid_count; it += dvr__model_items(&scene->grids[gi], 1), gi++)
            dvr__model_locate_grid(m, &scene->grids[gi], it);
    } else if (m->pass == 4) {
        dvr__model_own_sums(m, t);
    } else if (m->pass >= 2) {
        if (m->pass == 2)
            for (size_t v = 0; v < n; v++) m->at[v] = 0;
        m->value_max = 0;
        dvr__model_bucket(m, m->pass == 3);
    } else {                      /* the subtrees at the share depth centred in this worker's share */
        size_t total = m->start[n] ? m->start[n] : 1;
        for (size_t v = 0; v < n; v++) {
            if (m->depth[v] != DVR__MODEL_SHARE_DEPTH) continue;
            if ((m->start[v] + m->start[m->end[v]]) / 2 * (size_t)m->workers / total == (size_t)t)
                for (size_t u = m->end[v]; u-- > v;) dvr__model_node(m, u);
        }
    }
}

/* One pass on the workers: -1 and 2, 3 over the cells or vertices shared out in order; 1 over the
   nodes, shared out by their work (their entries, the entries of each subtree being contiguous). */
static void dvr__models_pass(dvr__mbuild *w, int pass)
{
    const dvr_scene *scene = w[0].scene;
    size_t items = 0;
    int workers = w[0].workers;
    for (size_t gi = 0; gi < scene->grid_count; gi++) items += dvr__model_items(&scene->grids[gi], pass < 0);
    for (int t = 0; t < workers; t++) {
        w[t].pass = pass;
        w[t].item0 = items * (size_t)t / (size_t)workers;
        w[t].item1 = items * (size_t)(t + 1) / (size_t)workers;
    }
    dvr__parallel(workers, dvr__models_share, w);
}

/* The cells' corners merged as one worker would have found them: the smallest cell, of equals the
   first (each worker keeps the first of its own, and the cell's item says which came first). */
static void dvr__models_merge(dvr__mbuild *w)
{
    const dvr_scene *scene = w[0].scene;
    for (size_t c = 0; c < w[0].point_count; c++) {       /* per point, into worker 0's */
        int best = 0;
        for (int t = 1; t < w[0].workers; t++)
            if (w[t].my_best[c] < w[best].my_best[c]
                || (w[t].my_best[c] == w[best].my_best[c] && w[t].my_item[c] < w[best].my_item[c]))
                best = t;
        w[0].my_best[c] = w[best].my_best[c];
        w[0].my_corner[c] = w[best].my_corner[c];
    }
    for (size_t c = 0; c < 8 * scene->node_count; c++) {  /* each node's corners: their points' */
        uint32_t id = w[0].slot_point[c];
        w[0].best[c] = w[0].my_best[id];
        if (w[0].my_best[id] < HUGE_VAL) dvr__model_of(scene, c / 8)[c % 8] = w[0].my_corner[id];
    }
}

/* The vertices by where their descents end: counted per worker, the counts turned into fill
   positions (node by node, worker by worker: each node's entries in vertex order), filled. 0 when
   out of memory. */
static int dvr__models_buckets(dvr__mbuild *w)
{
    const dvr_scene *scene = w[0].scene;
    size_t n = scene->node_count, pos = 0, items = 0;
    for (size_t gi = 0; gi < scene->grid_count; gi++) items += dvr__model_items(&scene->grids[gi], 0);
    w[0].vend = (uint32_t *)dvr__alloc_array(&scene->allocator, items, sizeof(uint32_t));
    if (!w[0].vend) return 0;
    for (int t = 1; t < w[0].workers; t++) w[t].vend = w[0].vend;
    dvr__models_pass(w, 2);
    for (size_t v = 0; v < n; v++) {
        w[0].start[v] = pos;
        for (int t = 0; t < w[0].workers; t++) {
            size_t c = w[t].at[v];
            w[t].at[v] = pos;
            pos += c;
        }
    }
    w[0].start[n] = pos;
    w[0].entry = (uint64_t *)dvr__alloc_array(&scene->allocator, pos, sizeof(uint64_t));
    w[0].cache = (float *)dvr__alloc_array(&scene->allocator, pos, 4 * sizeof(float));
    if (!w[0].entry || !w[0].cache) return 0;
    for (int t = 0; t < w[0].workers; t++) {
        w[t].entry = w[0].entry;
        w[t].cache = w[0].cache;
    }
    dvr__models_pass(w, 3);
    return 1;
}

static dvr_result dvr__models_build(dvr_scene *scene, int threads, dvr_error *err)
{
    const dvr_allocator *al = &scene->allocator;
    size_t n = scene->node_count;
    dvr__mbuild m = { .scene = scene };
    dvr_result r = DVR_OK;
    int workers = threads > 1 && n > 1 ? threads : 1;
    size_t W = (size_t)workers;
    dvr__mbuild *w = (dvr__mbuild *)dvr__alloc_array(al, W, sizeof(dvr__mbuild));
    if (w) memset(w, 0, W * sizeof *w);               /* freed below even when nothing was built */
    double *my_best = NULL;                           /* per worker and corner point, once the points are known */
    size_t *my_item = NULL;
    float *my_corner = NULL;
    size_t *at = (size_t *)dvr__alloc_array(al, W * n, sizeof(size_t));
    scene->model = (float *)dvr__alloc_array(al, n, DVR__MODEL_FLOATS * sizeof(float));
    m.reg = (double *)dvr__alloc_array(al, n, 6 * sizeof(double));
    m.mid = (double *)dvr__alloc_array(al, n, sizeof(double));
    m.parent = (uint32_t *)dvr__alloc_array(al, n, sizeof(uint32_t));
    m.lsq = (double *)dvr__alloc_array(al, n, 14 * sizeof(double));
    double *sub = (double *)dvr__alloc_array(al, n, 14 * sizeof(double));
    m.fit = (double *)dvr__alloc_array(al, n, 4 * sizeof(double));
    m.fit_node = (uint32_t *)dvr__alloc_array(al, n, sizeof(uint32_t));
    m.best = (double *)dvr__alloc_array(al, n, 8 * sizeof(double));
    m.need = (unsigned char *)dvr__alloc_array(al, n, 1);
    m.depth = (unsigned char *)dvr__alloc_array(al, n, 1);
    m.end = (size_t *)dvr__alloc_array(al, n, sizeof(size_t));
    m.start = (size_t *)dvr__alloc_array(al, n + 1, sizeof(size_t));
    m.exact = (unsigned char *)dvr__alloc_array(al, scene->grid_count, 1);
    m.range = (double *)dvr__alloc_array(al, n, 4 * sizeof(double));
    m.at_extreme = (size_t *)dvr__alloc_array(al, n, 2 * sizeof(size_t));
    for (size_t gi = 0; m.exact && gi < scene->grid_count; gi++)
        m.exact[gi] = scene->grids[gi].g.type == DVR_TYPE_FLOAT32 && !scene->grids[gi].point_scalar;
    int ok = scene->model && m.reg && m.mid && m.parent && m.lsq && sub && m.fit && m.fit_node && m.best && m.need && m.depth
             && m.end && m.start && m.exact && m.range && m.at_extreme && w && at;
    if (ok) dvr__model_init(&m, 0, scene->info.bounds, 0, 0);
    ok = ok && dvr__model_ends(&m) && dvr__model_points(&m);
    if (ok) {
        my_best = (double *)dvr__alloc_array(al, W, m.point_count * sizeof(double));
        my_item = (size_t *)dvr__alloc_array(al, W, m.point_count * sizeof(size_t));
        my_corner = (float *)dvr__alloc_array(al, W, m.point_count * sizeof(float));
        ok = my_best && my_item && my_corner;
    }
    if (ok) {
        for (int t = 0; t < workers; t++) {
            w[t] = m;
            w[t].worker = t;
            w[t].workers = workers;
            w[t].my_best = my_best + m.point_count * (size_t)t;
            w[t].my_item = my_item + m.point_count * (size_t)t;
            w[t].my_corner = my_corner + m.point_count * (size_t)t;
            w[t].at = at + n * (size_t)t;
        }
        dvr__models_pass(w, -1);                         /* the corners, cell by cell */
        dvr__models_merge(w);
        dvr__free(al, my_best);                          /* the workers' corners: done with */
        dvr__free(al, my_item);
        dvr__free(al, my_corner);
        my_best = NULL, my_item = NULL, my_corner = NULL;
        ok = dvr__models_buckets(w);
        dvr__free(al, at);
        dvr__free(al, w[0].vend);
        at = NULL, w[0].vend = NULL;
    }
    if (ok) {
        if (dvr__model_need(&m)) dvr__model_sums(w, sub);       /* the least squares */
        dvr__model_fits(&m);
        double scale = 0;                                /* the margin: from the largest magnitude */
        for (size_t v = 0; v < n; v++)
            for (int k = 0; k < 8; k++) scale = fmax(scale, fabs(dvr__model_of(scene, v)[k]));
        for (int t = 0; t < workers; t++) scale = fmax(scale, w[t].value_max);   /* the entries' */
        for (int t = 0; t < workers; t++) w[t].margin = 1e-10 * scale;
        dvr__models_pass(w, 1);                          /* errors, data ranges: the subtrees */
        for (size_t v = n; v-- > 0;)                     /* and above them */
            if (m.depth[v] < DVR__MODEL_SHARE_DEPTH) dvr__model_node(&w[0], v);
        scene->info.models_bytes = n * DVR__MODEL_FLOATS * sizeof(float);
        scene->info.bytes += scene->info.models_bytes;
        for (size_t v = 0; v < n; v++)
            if (dvr__model_of(scene, v)[8] > scene->info.model_error_max)
                scene->info.model_error_max = dvr__model_of(scene, v)[8];
    } else {
        r = dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory for the nodal models (%zu nodes)", n);
        dvr__free(al, scene->model);
        scene->model = NULL;
    }
    void *tmp[] = { m.point, m.slot_point, m.point_hash, m.ends[0], m.ends[1], m.ends[2], m.end_bin[0], m.end_bin[1], m.end_bin[2], m.exact, m.range, m.at_extreme, m.reg, m.mid, m.parent, m.lsq, sub, m.fit, m.fit_node, m.best, m.need, m.depth, m.end, m.start,
                    w ? w[0].entry : NULL, w ? w[0].cache : NULL, w ? w[0].vend : NULL, my_best, my_item, my_corner, at, w };
    for (size_t i = 0; i < sizeof tmp / sizeof tmp[0]; i++) dvr__free(al, tmp[i]);
    return r;
}

/* ---- >>impl-preview ---------------------------------------------------- */
/* Previews (dvr_preview, >>api-render): paper §5.3, and the mixture its "future implementation"
   planned. A node is drawn by its model when its measure is below the acceptable error (in
   DVR_PREVIEW_MODELS also when it is a leaf); the extra faces of a box split on screen cut the
   sight line into shorter segments, along which the scalar is taken to be linear.

   How the two kinds of region meet. The boxes' 12 triangles go through the same y-buckets,
   y-actives and x-actives as every polygon, so the segments between adjacent x-actives still
   partition each sight line, and each lies wholly in one kind of region (a border between the
   kinds is a box face): no cracks or overlaps by construction, whatever the sizes of neighbouring
   boxes. A segment in a model region takes both end values from the model (the polygons passing
   through the region only cut it into more pieces); one in full detail takes them from its
   polygons, and a box face carries the model's value there, so the field is continuous across the
   border. What is inside a grid is still decided by the boundary polygons, which are never culled:
   a box draws only the part of its region that holds data.

   What the error bounds: a node's measure (dvr_preview_measure) bounds what its model does to the
   segments inside its region. The segments on the detailed side of a border take the model's value
   at the box face too, so a model's error reaches up to the next polygon into its detailed
   neighbour; neither measure counts that, and a sharp transfer function can show it. */

#define DVR__MBOX_MAX_SPLIT 6    /* a node's box is split at most 6 times (8^6 boxes) */

/* Appends box r of node v (region nr) to the frame's model boxes; 0 when out of memory or out of
   local polygon IDs. */
static int dvr__preview_box_add(dvr__frame *f, size_t v, const double nr[6], const double r[6])
{
    if (f->mbox_count == f->mbox_cap) {
        size_t cap = f->mbox_cap ? 2 * f->mbox_cap : 256;
        if ((cap * DVR__BOX_TRIANGLES) >> DVR__GRID_SHIFT) return 0;
        dvr__mbox *grown = (dvr__mbox *)dvr__frame_alloc(f, cap, sizeof *grown);
        if (!grown) return 0;
        if (f->mbox_count) memcpy(grown, f->mbox, f->mbox_count * sizeof *grown);
        dvr__frame_release(f, f->mbox);
        f->mbox = grown;
        f->mbox_cap = cap;
    }
    dvr__mbox *m = &f->mbox[f->mbox_count++];
    memcpy(m->r, r, sizeof m->r);
    memcpy(m->nr, nr, sizeof m->nr);
    m->node = (uint32_t)v;
    for (int k = 0; k < 8; k++) {
        double p[3];
        dvr__box_corner(r, k, p);
        dvr__view_project_f(f, p, m->screen[k]);
    }
    return 1;
}

/* The box r of node v (region nr), split until it is small on screen. Returns 0 when out of memory. */
static int dvr__preview_boxes(dvr__frame *f, size_t v, const double nr[6], const double r[6], int level)
{
    if (!dvr__region_meets(f->vbb, r, r + 3)) return 1;   /* outside the Vbb: no drawn segment */
    double lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL };
    int behind = 0;
    for (int k = 0; k < 8; k++) {
        double p[3], P[3];
        dvr__box_corner(r, k, p);
        if (!dvr__view_project(f, p, P)) behind = 1;
        for (int a = 0; a < 2; a++) {
            if (P[a] < lo[a]) lo[a] = P[a];
            if (P[a] > hi[a]) hi[a] = P[a];
        }
    }
    if (!behind && (hi[0] < 0 || lo[0] > f->W || hi[1] < 0 || lo[1] > f->H)) return 1;   /* off the image */
    if (!(behind || hi[0] - lo[0] > f->box_pixels || hi[1] - lo[1] > f->box_pixels)
        || level >= DVR__MBOX_MAX_SPLIT)
        return dvr__preview_box_add(f, v, nr, r);
    double mid[3];
    for (int k = 0; k < 3; k++) mid[k] = 0.5 * (r[k] + r[k + 3]);
    for (int o = 0; o < 8; o++) {                 /* octant o: bit k picks the high half on axis k */
        double c[6];
        for (int k = 0; k < 3; k++) {
            c[k] = (o >> k & 1) ? mid[k] : r[k];
            c[k + 3] = (o >> k & 1) ? r[k + 3] : mid[k];
        }
        if (!dvr__preview_boxes(f, v, nr, c, level + 1)) return 0;
    }
    return 1;
}

/* The optical measure of node v (region r), as DVR_PREVIEW_OPTICAL says, over the values the node
   can take: its data range and its corners, widened by its error. */
static double dvr__preview_optical(const dvr__frame *f, size_t v, const double r[6])
{
    const float *md = dvr__model_of(f->scene, v);
    const dvr_tf_point *p = f->tf.p;
    double e = md[8], lo = md[9], hi = md[10], s_tau = 0, s_col = 0, tau_max = 0, t[4];
    for (int k = 0; k < 8; k++) {
        if (md[k] < lo) lo = md[k];
        if (md[k] > hi) hi = md[k];
    }
    lo -= e;
    hi += e;
    for (size_t i = 0; i < f->tf.n; i++)          /* extinction at the points inside, and at the ends */
        if (p[i].value >= lo && p[i].value <= hi && p[i].tau > tau_max) tau_max = p[i].tau;
    dvr__tf_lookup(&f->tf, lo, t);
    if (t[3] > tau_max) tau_max = t[3];
    dvr__tf_lookup(&f->tf, hi, t);
    if (t[3] > tau_max) tau_max = t[3];
    for (size_t i = 0; i + 1 < f->tf.n; i++) {    /* slopes of the pieces that meet [lo, hi] */
        const dvr_tf_point *p0 = &p[i], *p1 = &p[i + 1];
        if (p1->value < lo || p0->value > hi) continue;
        double dv = p1->value - p0->value, dt = fabs(p1->tau - p0->tau);
        double dc = fmax(fabs(p1->r - p0->r), fmax(fabs(p1->g - p0->g), fabs(p1->b - p0->b)));
        if (dt == 0 && dc == 0) continue;
        if (!(dv > 0)) return HUGE_VAL;           /* a step inside: no bound */
        if (dt / dv > s_tau) s_tau = dt / dv;
        if (dc / dv > s_col) s_col = dc / dv;
    }
    if (s_tau == 0 && tau_max == 0) return 0;     /* clear whatever the model's error */
    return e * (s_tau + s_col * tau_max) * sqrt(dvr__diag2(r, r + 3));
}

/* The preview's traversal of node v (subtree ending at `end`, region r); `inside`: an ancestor lies
   wholly in the view. Returns 0 when out of memory, 1 when some of the region is drawn in full
   detail, 2 when none is (it is drawn by models, or culled). A node's own polygons cross its split
   plane; when neither side needs detail they would only cut model segments into more pieces, so
   they are left out too. */
static int dvr__preview_node(dvr__cull *c, size_t v, size_t end, const double r[6], int depth, int inside)
{
    dvr__frame *f = (dvr__frame *)c->f;
    const dvr_scene *scene = f->scene;
    const dvr__node *nd = &scene->nodes[v];
    size_t left = v + 1, right = nd->right;
    int where = inside ? 2 : f->desc->no_culling == 1 ? 1 : dvr__cull_test(c, r);
    if (where == 0) return 2;
    double error = f->desc->preview_measure == DVR_PREVIEW_OPTICAL ? dvr__preview_optical(f, v, r)
                                                                  : dvr__model_of(scene, v)[8];
    if (error < f->preview_below || (f->preview == DVR_PREVIEW_MODELS && !nd->has_left && !right)) {
        f->modelled[v] = 1;
        f->stats.nodes_modelled++;
        return dvr__preview_boxes(f, v, r, r, 0) ? 2 : 0;
    }
    size_t left_end = right ? scene->nodes[right].begin : end;
    size_t own_end = nd->has_left ? scene->nodes[left].begin : left_end;
    double rl[6], rr[6];
    int sl = 1, sr = 1;
    dvr__kd_halves(r, depth % 3, rl, rr);
    if (nd->has_left && !(sl = dvr__preview_node(c, left, left_end, rl, depth + 1, where == 2))) return 0;
    if (right && !(sr = dvr__preview_node(c, right, end, rr, depth + 1, where == 2))) return 0;
    if (nd->has_left && right && sl == 2 && sr == 2) return 2;
    return dvr__cull_add(c, scene->tid + nd->begin, own_end - nd->begin) ? 1 : 0;
}

/* Continuity between model boxes. Two nodes of one size that meet share their corners, located in
   the same data, so their models agree on the shared face. A smaller node against a larger one (a
   T-junction) does not: its corners on the larger node's face sample the data, where the larger
   model interpolates. So before drawing, every corner of a modelled node that lies on a larger
   modelled node takes that node's value there, larger nodes first; the smaller face is then the
   larger model's face, exactly (bilinear on a sub-rectangle of a bilinear face), and the field is
   continuous across every box border. The price: such a node's model is off the data by up to its
   own error plus the larger node's. */
typedef struct dvr__mnode { uint32_t node; int depth; double r[6]; } dvr__mnode;

typedef struct dvr__msnap {
    const dvr__frame *f;
    dvr__mnode *list;            /* the modelled nodes; or, */
    size_t n;
    const double *q;             /* for corner q, the largest modelled node holding it */
    dvr__mnode best;
    int found;
} dvr__msnap;

/* The modelled nodes in node v's subtree (region r): all of them into the list (s->q NULL), or the
   largest (least deep) whose closed region holds q. */
static void dvr__preview_descend(dvr__msnap *s, size_t v, const double r[6], int depth)
{
    const dvr__node *nd = &s->f->scene->nodes[v];
    const double *q = s->q;
    int axis = depth % 3;
    double mid = 0.5 * (r[axis] + r[axis + 3]), rl[6], rr[6];
    if (q && ((s->found && depth >= s->best.depth) || !dvr__region_meets(r, q, q))) return;
    if (s->f->modelled[v]) {
        dvr__mnode *o = q ? &s->best : &s->list[s->n++];
        o->node = (uint32_t)v;
        o->depth = depth;
        memcpy(o->r, r, sizeof o->r);
        s->found = 1;
        return;
    }
    dvr__kd_halves(r, axis, rl, rr);
    if (nd->has_left && (!q || q[axis] <= mid)) dvr__preview_descend(s, v + 1, rl, depth + 1);
    if (nd->right && (!q || q[axis] >= mid)) dvr__preview_descend(s, nd->right, rr, depth + 1);
}

static int dvr__mnode_cmp(const void *a, const void *b)
{
    const dvr__mnode *x = (const dvr__mnode *)a, *y = (const dvr__mnode *)b;
    if (x->depth != y->depth) return x->depth < y->depth ? -1 : 1;
    return x->node < y->node ? -1 : x->node > y->node;
}

/* The corners each modelled node is drawn with. Returns 0 when out of memory. */
static int dvr__preview_snap(dvr__frame *f)
{
    const dvr_scene *scene = f->scene;
    dvr__msnap s = { .f = f };
    s.list = (dvr__mnode *)dvr__frame_alloc(f, f->stats.nodes_modelled + 1, sizeof *s.list);
    f->mcorner = (float *)dvr__frame_alloc(f, scene->node_count, 8 * sizeof(float));
    if (!s.list || !f->mcorner) {
        dvr__frame_release(f, s.list);
        return 0;
    }
    dvr__preview_descend(&s, 0, scene->info.bounds, 0);
    for (size_t i = 0; i < s.n; i++)
        memcpy(f->mcorner + 8 * (size_t)s.list[i].node, dvr__model_of(scene, s.list[i].node),
               8 * sizeof(float));
    qsort(s.list, s.n, sizeof *s.list, dvr__mnode_cmp);       /* larger nodes first */
    for (size_t i = 0; i < s.n; i++)
        for (int k = 0; k < 8; k++) {
            const dvr__mnode *a = &s.list[i];
            double q[3];
            dvr__box_corner(a->r, k, q);
            s.q = q;
            s.found = 0;
            dvr__preview_descend(&s, 0, scene->info.bounds, 0);
            if (s.found && s.best.depth < a->depth)
                f->mcorner[8 * (size_t)a->node + (size_t)k] =
                    (float)dvr__model_eval(f->mcorner + 8 * (size_t)s.best.node, s.best.r, q);
        }
    dvr__frame_release(f, s.list);
    return 1;
}

/* The node whose model applies at world point p, and its region; -1 if p is in a region drawn in
   full detail. */
static long dvr__preview_find(const dvr__frame *f, const double p[3], double region[6])
{
    const dvr_scene *scene = f->scene;
    double r[6];
    size_t v = 0;
    memcpy(r, scene->info.bounds, sizeof r);
    for (int k = 0; k < 3; k++)
        if (!(p[k] >= r[k] && p[k] <= r[k + 3])) return -1;
    for (int depth = 0; !f->modelled[v]; depth++) {
        const dvr__node *nd = &scene->nodes[v];
        int axis = depth % 3;
        double mid = 0.5 * (r[axis] + r[axis + 3]);
        int high = !(p[axis] < mid);                   /* on the right child's side */
        if (high ? !nd->right : !nd->has_left) return -1;
        r[high ? axis : axis + 3] = mid;
        v = high ? nd->right : v + 1;
    }
    memcpy(region, r, sizeof r);
    return (long)v;
}

/* The pixel's sight line in world coordinates: the point at screen depth z is ray_o + g * ray_d,
   with g = A K / (K + z) (the depth w in front of the eye, from eq. (2)) in perspective and g = z
   in orthographic. */
static void dvr__preview_ray(const dvr__frame *f, dvr__band *b, int x, int y)
{
    double X = x + 0.5 - 0.5 * f->W, Y = y + 0.5 - 0.5 * f->H, v[3], o[3] = { 0, 0, 0 };
    if (f->ortho) {
        double ppu = f->pixels_per_unit;
        o[0] = X / ppu - f->t[0];
        o[1] = Y / ppu - f->t[1];
        v[0] = v[1] = 0;
        v[2] = 1 / ppu;
    } else {
        v[0] = X / f->es;
        v[1] = Y / f->es;
        v[2] = -1;
    }
    for (int k = 0; k < 3; k++) {                 /* world = c + R^T view */
        b->ray_d[k] = f->R[k] * v[0] + f->R[3 + k] * v[1] + f->R[6 + k] * v[2];
        b->ray_o[k] = f->ortho ? f->c[k] + f->R[k] * o[0] + f->R[3 + k] * o[1] + f->R[6 + k] * o[2] : f->eye[k];
    }
    b->model_unknown = 1;
    b->model_node = -1;
    b->model_last = -1;
}

/* The world point at screen depth z of the pixel's sight line. */
static void dvr__preview_point(const dvr__frame *f, const dvr__band *b, double z, double p[3])
{
    double g = f->ortho ? z : f->A * f->K / (f->K + z);
    for (int k = 0; k < 3; k++) p[k] = b->ray_o[k] + g * b->ray_d[k];
}

/* Node v's model as drawn (r: its region) at screen depth z. */
static double dvr__preview_model_at(const dvr__frame *f, const dvr__band *b, long v, const double r[6],
                                    double z)
{
    double p[3];
    dvr__preview_point(f, b, z, p);
    return dvr__model_eval(f->mcorner + 8 * (size_t)v, r, p);
}

/* The value a model box face carries: its own node's model at that point. */
static double dvr__preview_face_value(const dvr__frame *f, const dvr__band *b, uint64_t id, double z)
{
    const dvr__mbox *m = &f->mbox[((id & DVR__LOCAL_MASK) - DVR__BOX_TRIANGLES) / DVR__BOX_TRIANGLES];
    return dvr__preview_model_at(f, b, (long)m->node, m->nr, z);
}

/* The seam of the pixels: the end values of segment (k-1, k), of length L, if it lies in a model
   region (then 1), else 0 (full detail: the polygons' values). The region is looked up at the
   start and after each box face (between box faces it cannot change), at the segment's midpoint.
   A sliver between coincident faces (two boxes meeting, a grid face in a box face) has its
   midpoint on the border, so it may name either side: the lookup is repeated after it. */
static int dvr__preview_segment_ends(dvr__band *b, size_t k, double L, double *va, double *vb)
{
    const dvr__frame *f = b->f;
    const dvr__xactive *xa = b->xa;
    if (b->model_unknown) {
        double p[3];
        dvr__preview_point(f, b, 0.5 * (xa[k - 1].z + xa[k].z), p);
        b->model_node = dvr__preview_find(f, p, b->model_r);
        b->model_unknown = 0;
        b->model_lookups++;
        if (L < 1e-6 * f->d) b->model_unknown = 1;   /* a sliver */
    }
    if (b->model_node < 0) return 0;
    /* the front end is the last model segment's back end when that was this node's too */
    *va = b->model_last == b->model_node && b->model_k == k - 1
              ? b->model_v : dvr__preview_model_at(f, b, b->model_node, b->model_r, xa[k - 1].z);
    *vb = dvr__preview_model_at(f, b, b->model_node, b->model_r, xa[k].z);
    b->model_last = b->model_node;
    b->model_k = k;
    b->model_v = *vb;
    return 1;
}

/* The preview's part of step 2 (from dvr__kdtree_visible): the measure's threshold, the traversal
   that marks the nodes drawn by their models and collects the polygons kept in full detail, then
   the models' corners made continuous. Returns 0 when out of memory. */
static int dvr__preview_select(dvr__cull *c)
{
    dvr__frame *f = (dvr__frame *)c->f;
    const dvr_scene *scene = f->scene;
    double range = scene->info.scalar_range[1] - scene->info.scalar_range[0];
    f->preview_below = f->desc->preview_measure == DVR_PREVIEW_OPTICAL ? f->desc->preview_error
                     : f->desc->preview_error * (range > 0 ? range : 1.0);
    f->box_pixels = f->desc->preview_box_pixels;
    f->modelled = (unsigned char *)dvr__frame_alloc(f, scene->node_count, 1);
    if (!f->modelled) return 0;
    memset(f->modelled, 0, scene->node_count);
    if (!dvr__preview_node(c, 0, scene->tid_count, scene->info.bounds, 0, 0)) return 0;
    if (f->stats.nodes_modelled && !dvr__preview_snap(f)) return 0;
    f->stats.model_boxes = f->mbox_count;
    return 1;
}

/* A preview's model boxes bx0 .. bx1-1: their faces, except that a face inside its node is drawn
   once, as the min face of the boxes on its far side, which tile it. */
static void dvr__ybuckets_mboxes(dvr__work *w, int pass, size_t bx0, size_t bx1)
{
    const dvr__frame *f = w->f;
    for (size_t bx = bx0; bx < bx1; bx++) {
        const float (*sc)[3] = (const float (*)[3])f->mbox[bx].screen;
        for (uint64_t t = 0; t < DVR__BOX_TRIANGLES; t++) {
            const int *q = dvr__box_quads[t >> 1];
            int half = (int)(t & 1), axis = (int)(t >> 2);
            if ((t >> 1 & 1) && f->mbox[bx].r[axis + 3] != f->mbox[bx].nr[axis + 3]) continue;
            dvr__ybucket_put(w, pass, sc[q[0]], sc[q[half ? 2 : 1]], sc[q[half ? 3 : 2]],
                             ((uint64_t)f->scene->grid_count << DVR__GRID_SHIFT)
                                 | (DVR__BOX_TRIANGLES * (bx + 1) + t), 0);
        }
    }
}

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

/* ---- scenes ----------------------------------------------------------- */
/* What a grid's preparation allocated. */
static void dvr__grid_release(const dvr_allocator *a, dvr__grid *G)
{
    dvr__free(a, G->bad_cell);
    dvr__free(a, G->tri);
    dvr__free(a, G->tri_boundary);
    dvr__free(a, G->point_scalar);
}

DVR_DEF void dvr_scene_destroy(dvr_scene *scene)
{
    if (!scene) return;
    dvr_allocator a = scene->allocator;
    for (size_t i = 0; scene->grids && i < scene->grid_count; i++) dvr__grid_release(&a, &scene->grids[i]);
    dvr__free(&a, scene->grids);
    dvr__free(&a, scene->tid);
    dvr__free(&a, scene->always);
    dvr__free(&a, scene->nodes);
    dvr__free(&a, scene->model);
#ifndef DVR_NO_THREADS
    if (scene->has_lock) pthread_mutex_destroy(&scene->lock);
#endif
    dvr__free(&a, scene);
}

typedef struct dvr__visit {
    const dvr_scene *scene;
    int (*fn)(const dvr_node_info *, void *);
    void *user;
    int stop;
} dvr__visit;

static void dvr__visit_node(dvr__visit *vs, size_t v, size_t end, const double r[6], int depth)
{
    const dvr_scene *scene = vs->scene;
    const dvr__node *nd = &scene->nodes[v];
    if (vs->stop) return;
    dvr_node_info in = { .index = v, .depth = depth, .polygons = end - nd->begin,
                         .is_leaf = !nd->has_left && !nd->right,
                         .has_model = scene->model != NULL };
    memcpy(in.region, r, sizeof in.region);
    if (scene->model) {
        const float *m = scene->model + DVR__MODEL_FLOATS * v;
        memcpy(in.corner, m, sizeof in.corner);
        in.error = m[8];
        in.data_min = m[9];
        in.data_max = m[10];
    }
    vs->stop = vs->fn(&in, vs->user) != 0;
    if (vs->stop) return;
    double rl[6], rr[6];
    dvr__kd_halves(r, depth % 3, rl, rr);
    if (nd->has_left) dvr__visit_node(vs, v + 1, nd->right ? scene->nodes[nd->right].begin : end, rl, depth + 1);
    if (nd->right) dvr__visit_node(vs, nd->right, end, rr, depth + 1);
}

DVR_DEF void dvr_scene_visit_nodes(const dvr_scene *scene, int (*fn)(const dvr_node_info *, void *), void *user)
{
    if (!scene || !fn || dvr_scene_build_hierarchy(scene, NULL) != DVR_OK || !scene->node_count) return;
    dvr__visit vs = { scene, fn, user, 0 };
    dvr__visit_node(&vs, 0, scene->tid_count, scene->info.bounds, 0);
}

/* The description and every grid in it. */
static dvr_result dvr__scene_check(const dvr_scene_desc *desc, dvr_error *err)
{
    if (!desc->grids || desc->grid_count == 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: needs at least one grid");
    if (desc->grid_count > DVR_MAX_GRIDS)
        return dvr__fail(err, DVR_ERROR_LIMIT, "scene: at most %d grids, got %zu", DVR_MAX_GRIDS, desc->grid_count);
    if (!desc->allocator.alloc != !desc->allocator.free)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: allocator needs both alloc and free, or neither");
    if (desc->thread_count < 0 || desc->thread_count > DVR_MAX_THREADS)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: thread_count must be 0 .. %d, got %d",
                         DVR_MAX_THREADS, desc->thread_count);
    if (desc->hierarchy != DVR_HIERARCHY_ON_DEMAND && desc->hierarchy != DVR_HIERARCHY_AT_CREATE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "scene: unknown hierarchy %d; expected DVR_HIERARCHY_ON_DEMAND or _AT_CREATE",
                         (int)desc->hierarchy);
    size_t total = 0;
    for (size_t i = 0; i < desc->grid_count; i++) {
        size_t n = 0;
        dvr_result r = dvr__grid_check(&desc->grids[i], i, &n, err);
        if (r != DVR_OK) return r;
        if (total > SIZE_MAX / 16 - n) return dvr__fail(err, DVR_ERROR_LIMIT, "scene: too many vertices in all");
        total += n;
    }
    return DVR_OK;
}

/* The scene and its grids, zeroed; NULL when out of memory. */
static dvr_scene *dvr__scene_alloc(const dvr_scene_desc *desc)
{
    dvr_scene *scene = (dvr_scene *)dvr__alloc(&desc->allocator, sizeof *scene);
    if (!scene) return NULL;
    memset(scene, 0, sizeof *scene);
    scene->allocator = desc->allocator;
    scene->grids = (dvr__grid *)dvr__alloc_array(&scene->allocator, desc->grid_count, sizeof(dvr__grid));
    if (!scene->grids) {
        dvr__free(&scene->allocator, scene);
        return NULL;
    }
    memset(scene->grids, 0, desc->grid_count * sizeof(dvr__grid));
    scene->grid_count = desc->grid_count;
    return scene;
}

/* Empty bounds and scalar range, zero counts. */
static void dvr__info_empty(dvr_scene_info *in)
{
    memset(in, 0, sizeof *in);
    in->bounds[0] = in->bounds[1] = in->bounds[2] = in->scalar_range[0] = HUGE_VAL;
    in->bounds[3] = in->bounds[4] = in->bounds[5] = in->scalar_range[1] = -HUGE_VAL;
}

/* Grid G (its struct g set) prepared, into its own share of the info. */
static dvr_result dvr__grid_setup(dvr_scene *scene, dvr__grid *G, size_t gi, dvr_error *err)
{
    const dvr_grid *g = &G->g;
    int structured = dvr__is_structured(g);
    G->vertex_count = structured ? (size_t)g->ni * (size_t)g->nj * (size_t)g->nk : g->point_count;
    G->cell_count = structured ? (size_t)(g->ni - 1) * (size_t)(g->nj - 1) * (size_t)(g->nk - 1)
                               : g->cell_count;
    dvr__info_empty(&G->part);
    return structured ? dvr__grid_prepare(scene, G, err) : dvr__grid_prepare_points(scene, G, gi, err);
}

/* The scene's info from its grids' shares, in grid order (the same values, bit for bit, as one
   pass over every grid), beside what its tree and models hold. */
static dvr_result dvr__scene_sum(dvr_scene *scene, dvr_error *err)
{
    dvr_scene_info *in = &scene->info, keep = *in;
    dvr__info_empty(in);
    in->kdtree_nodes = keep.kdtree_nodes;
    in->kdtree_polygons = keep.kdtree_polygons;
    in->kdtree_bytes = keep.kdtree_bytes;
    in->models_bytes = keep.models_bytes;
    in->model_error_max = keep.model_error_max;
    in->seconds_kdtree = keep.seconds_kdtree;
    in->seconds_models = keep.seconds_models;
    in->bytes = sizeof *scene + scene->grid_count * sizeof(dvr__grid) + keep.kdtree_bytes + keep.models_bytes;
    for (size_t i = 0; i < scene->grid_count; i++) {
        const dvr_scene_info *p = &scene->grids[i].part;
        if (p->bounds[0] <= p->bounds[3]) {
            dvr__widen(in->bounds, 3, p->bounds);
            dvr__widen(in->bounds, 3, p->bounds + 3);
        }
        if (p->scalar_range[0] <= p->scalar_range[1]) {
            dvr__widen(in->scalar_range, 1, p->scalar_range);
            dvr__widen(in->scalar_range, 1, p->scalar_range + 1);
        }
        in->vertex_count += p->vertex_count;
        in->cell_count += p->cell_count;
        in->hole_cell_count += p->hole_cell_count;
        in->invalid_cell_count += p->invalid_cell_count;
        in->polygon_count += p->polygon_count;
        in->bytes += p->bytes;
    }
    if (!(in->scalar_range[0] <= in->scalar_range[1])) in->scalar_range[0] = in->scalar_range[1] = 0;
    if (!(in->bounds[0] <= in->bounds[3]))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: no vertex has finite coordinates");
    return DVR_OK;
}

/* Every grid in turn, each one's vertices numbered after the last's. */
static dvr_result dvr__scene_grids_prepare(dvr_scene *scene, const dvr_scene_desc *desc, dvr_error *err)
{
    size_t offset = 0;
    for (size_t i = 0; i < desc->grid_count; i++) {
        dvr__grid *G = &scene->grids[i];
        G->g = desc->grids[i];
        G->vertex_offset = offset;
        dvr_result r = dvr__grid_setup(scene, G, i, err);
        if (r != DVR_OK) return r;
        offset += G->vertex_count;
    }
    scene->vertex_count = offset;
    return dvr__scene_sum(scene, err);
}

/* The hierarchy, built once, on demand or at creation. The tree and the models are added under the
   scene's lock, and a render reads whether they are there under the same lock, so what it then
   reads of them was written before it looked. */
static void dvr__scene_lock(const dvr_scene *scene, int lock)
{
#ifndef DVR_NO_THREADS
    dvr_scene *s = (dvr_scene *)scene;
    if (s->has_lock) (void)(lock ? pthread_mutex_lock(&s->lock) : pthread_mutex_unlock(&s->lock));
#else
    (void)scene;
    (void)lock;
#endif
}

/* Under the lock: the tree (unless kdtree_leaf_size < 0), then, if `models`, its nodal models
   (unless no_models), each timed; what fails is freed again, so a later call may try once more. */
static dvr_result dvr__hierarchy_build(dvr_scene *scene, int models, int threads, dvr_error *err)
{
    const dvr_allocator *al = &scene->allocator;
    if (!scene->tree_built && scene->leaf >= 0) {
        double t0 = dvr__seconds();
        dvr_result r = dvr__kdtree_build(scene, scene->leaf, threads, err);
        scene->info.seconds_kdtree = dvr__seconds() - t0;
        if (r != DVR_OK) {
            dvr__free(al, scene->tid);
            dvr__free(al, scene->always);
            dvr__free(al, scene->nodes);
            scene->tid = scene->always = NULL;
            scene->nodes = NULL;
            scene->tid_count = scene->always_count = scene->node_count = 0;
            return r;
        }
        scene->tree_built = 1;
    }
    if (models && scene->tree_built && !scene->models_built && !scene->no_models && scene->node_count) {
        double t0 = dvr__seconds();
        dvr_result r = dvr__models_build(scene, threads, err);
        scene->info.seconds_models = dvr__seconds() - t0;
        if (r != DVR_OK) return r;
        scene->models_built = 1;
    }
    return DVR_OK;
}

/* Whether the tree is built (and, if `models`, the models), building them first, on `threads`
   workers, if `build`. */
static int dvr__hierarchy(const dvr_scene *scene, int models, int build, int threads, dvr_error *err,
                          dvr_result *out)
{
    dvr__scene_lock(scene, 1);
    dvr_result r = build ? dvr__hierarchy_build((dvr_scene *)scene, models, threads, err) : DVR_OK;
    int have = scene->tree_built && (!models || scene->models_built);
    dvr__scene_lock(scene, 0);
    if (out) *out = r;
    return have;
}

/* The part of the scene's screen rectangle that lies on the image; 0 if a corner is too near the
   eye to project. */
static double dvr__hierarchy_on_image(const dvr__frame *f)
{
    double lo[2] = { HUGE_VAL, HUGE_VAL }, hi[2] = { -HUGE_VAL, -HUGE_VAL }, p[3], q[3];
    for (int k = 0; k < 8; k++) {
        dvr__box_corner(f->scene->info.bounds, k, p);
        if (!dvr__view_project(f, p, q)) return 0;
        for (int a = 0; a < 2; a++) {
            if (q[a] < lo[a]) lo[a] = q[a];
            if (q[a] > hi[a]) hi[a] = q[a];
        }
    }
    double w = fmin(hi[0], f->W) - fmax(lo[0], 0), h = fmin(hi[1], f->H) - fmax(lo[1], 0);
    double area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    return w > 0 && h > 0 && area > 0 ? w * h / area : 0;
}

/* The longest cell diagonal, which only culling with a restrict box uses (>>impl-cull): found
   under the lock by the first such render after the tree is built, and kept with the tree; 1 if
   this call found it. */
static int dvr__hierarchy_max_cell(const dvr_scene *scene, int threads)
{
    dvr_scene *s = (dvr_scene *)scene;
    int found = 0;
    dvr__scene_lock(scene, 1);
    if (s->tree_built && !s->max_cell_known) {
        found = 1;
        s->max_cell = 0;
        for (size_t i = 0; i < s->grid_count; i++) {
            double m = dvr__grid_max_cell(s, &s->grids[i], threads);
            if (m > s->max_cell) s->max_cell = m;
        }
        s->max_cell_known = 1;
    }
    dvr__scene_lock(scene, 0);
    return found;
}

/* Whether the render culls with the tree: not when asked not to, nor when the tree is not built
   and, with no restrict box, DVR__CULL_KEEP in 10 of the scene's screen rectangle or more lies on
   the image (culling would keep about as much: walking the polygons costs less than building the
   tree); else the tree, built now if need be (without it if that fails: the image is the same),
   and with a restrict box the longest cell diagonal. */
static int dvr__hierarchy_for(dvr__frame *f)
{
    const dvr_scene *scene = f->scene;
    if (f->desc->no_culling == 1 && !f->preview) return 0;
    int have = dvr__hierarchy(scene, 0, 0, 1, NULL, NULL);
    if (!have && scene->leaf < 0) return 0;
    if (!have && !f->preview && !f->has_box && f->desc->no_culling != 2 && dvr__hierarchy_on_image(f) * 10 >= DVR__CULL_KEEP)
        return 0;
    double t0 = dvr__seconds();
    int built = !have;
    if (!have) have = dvr__hierarchy(scene, 0, 1, f->threads, NULL, NULL);
    if (have && f->has_box) built |= dvr__hierarchy_max_cell(scene, f->threads);
    if (built) f->stats.seconds_hierarchy += dvr__seconds() - t0;
    return have;
}

DVR_DEF dvr_result dvr_scene_build_hierarchy(const dvr_scene *scene, dvr_error *err)
{
    if (!scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: scene is NULL");
    dvr_result r;
    dvr__hierarchy(scene, 1, 1, scene->threads, err, &r);
    return r == DVR_OK ? dvr__ok(err) : r;
}

DVR_DEF dvr_result dvr_scene_create(const dvr_scene_desc *desc, dvr_scene **out_scene, dvr_error *err)
{
    if (!out_scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: out_scene is NULL");
    *out_scene = NULL;
    if (!desc) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "scene: desc is NULL");
    dvr_result r = dvr__scene_check(desc, err);
    if (r != DVR_OK) return r;
    dvr_scene *scene = dvr__scene_alloc(desc);
    if (!scene) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    scene->leaf = desc->kdtree_leaf_size ? desc->kdtree_leaf_size : DVR__KD_DEFAULT_LEAF;
    scene->no_models = desc->no_models != 0;
    scene->threads = desc->thread_count > 1 ? desc->thread_count : 1;
#ifndef DVR_NO_THREADS
    scene->has_lock = pthread_mutex_init(&scene->lock, NULL) == 0;
    if (!scene->has_lock) {
        dvr_scene_destroy(scene);
        return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "scene: cannot create its lock (pthread_mutex_init)");
    }
#endif
    r = dvr__scene_grids_prepare(scene, desc, err);
    if (r == DVR_OK && desc->hierarchy == DVR_HIERARCHY_AT_CREATE)
        r = dvr__hierarchy_build(scene, 1, scene->threads, err);
    if (r != DVR_OK) {
        dvr_scene_destroy(scene);
        return r;
    }
    *out_scene = scene;
    return dvr__ok(err);
}

DVR_DEF void dvr_scene_get_info(const dvr_scene *scene, dvr_scene_info *out_info)
{
    if (!out_info) return;
    memset(out_info, 0, sizeof *out_info);
    if (!scene) return;
    dvr__scene_lock(scene, 1);
    *out_info = scene->info;
    dvr__scene_lock(scene, 0);
}

/* ---- scenes updated in place ------------------------------------------ */
/* A grid's new arrays are prepared as at creation into a new dvr__grid beside the old one, which
   it then replaces; the scene's info is summed again, and what was made of what changed is
   dropped: the models always, the tree when the positions or the drawn cells changed. Both are
   built again when next needed (>>doc-threads), so a time step that updates every grid pays for
   them once. A scalar update that leaves the drawn cells as they were (finite positions, no
   non-finite value before or after) only reads the new values, for the range. */

/* Whether two preparations of a grid give the same polygons (the same drawn cells). */
static int dvr__grid_same_polygons(const dvr__grid *a, const dvr__grid *b)
{
    if (dvr__is_structured(&a->g))
        return !a->bad_cell == !b->bad_cell
               && (!a->bad_cell || memcmp(a->bad_cell, b->bad_cell, (a->cell_count + 7) / 8) == 0);
    if (a->g.kind == DVR_GRID_SURFACE) return 1;
    return a->tri_count == b->tri_count && memcmp(a->tri, b->tri, 3 * a->tri_count * sizeof(uint32_t)) == 0
           && memcmp(a->tri_boundary, b->tri_boundary, (a->tri_count + 7) / 8) == 0;
}

/* The tree (if `tree`) and the models freed and marked as not built. */
static void dvr__hierarchy_drop(dvr_scene *s, int tree)
{
    dvr__free(&s->allocator, s->model);
    s->model = NULL;
    s->models_built = 0;
    s->info.models_bytes = 0;
    s->info.model_error_max = 0;
    if (!tree) return;
    dvr__free(&s->allocator, s->tid);
    dvr__free(&s->allocator, s->always);
    dvr__free(&s->allocator, s->nodes);
    s->tid = s->always = NULL;
    s->nodes = NULL;
    s->tid_count = s->always_count = s->node_count = 0;
    s->max_cell = 0;
    s->max_cell_known = 0;
    s->tree_built = 0;
    s->info.kdtree_nodes = s->info.kdtree_polygons = 0;
    s->info.kdtree_bytes = 0;
}

/* Grid gi becomes *T, and *T the old grid (the caller releases it); `tree`: the tree is stale. On
   failure (no finite vertex is left) nothing changes. */
static dvr_result dvr__scene_swap_grid(dvr_scene *s, size_t gi, dvr__grid *T, int tree, dvr_error *err)
{
    dvr__grid old = s->grids[gi];
    dvr_scene_info info = s->info;
    s->grids[gi] = *T;
    dvr_result r = dvr__scene_sum(s, err);
    if (r != DVR_OK) {
        s->grids[gi] = old;
        s->info = info;
        return r;
    }
    dvr__hierarchy_drop(s, tree);
    dvr__scene_sum(s, NULL);                   /* the bytes without what was dropped */
    *T = old;
    return DVR_OK;
}

/* Grid gi with the struct g, prepared and swapped in; `tree`: the positions changed. */
static dvr_result dvr__scene_update(dvr_scene *scene, size_t gi, const dvr_grid *g, int tree, dvr_error *err)
{
    size_t n;
    dvr_result r = dvr__grid_check(g, gi, &n, err);
    if (r != DVR_OK) return r;
    dvr__grid T;
    memset(&T, 0, sizeof T);
    T.g = *g;
    T.vertex_offset = scene->grids[gi].vertex_offset;
    r = dvr__grid_setup(scene, &T, gi, err);
    if (r == DVR_OK) r = dvr__scene_swap_grid(scene, gi, &T, tree || !dvr__grid_same_polygons(&scene->grids[gi], &T), err);
    dvr__grid_release(&scene->allocator, &T);
    return r == DVR_OK ? dvr__ok(err) : r;
}

/* The new point scalars' range, if they leave the drawn cells as they are: the positions all
   finite, no cell left out for a non-finite value before, none now (an IBLANK 0 vertex aside). */
static int dvr__scalars_keep_cells(const dvr__grid *G, const void *scalar, double range[2])
{
    const dvr_grid *g = &G->g;
    const int *iblank = dvr__is_structured(g) ? g->iblank : NULL;
    if (G->nonfinite_points || G->part.invalid_cell_count || g->scalar_on_cells) return 0;
    range[0] = HUGE_VAL;
    range[1] = -HUGE_VAL;
    for (size_t v = 0; v < G->vertex_count; v++) {
        size_t m = dvr__grid_at(g, v);
        if (iblank && iblank[m] == 0) continue;
        double x = dvr__read_real(scalar, g->type, m);
        if (!isfinite(x)) return 0;
        dvr__widen(range, 1, &x);
    }
    return 1;
}

static dvr_result dvr__update_check(const dvr_scene *scene, size_t gi, dvr_error *err)
{
    if (!scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "update: scene is NULL");
    if (gi >= scene->grid_count)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "update: grid %zu, but the scene has grids 0 .. %zu",
                         gi, scene->grid_count - 1);
    return DVR_OK;
}

DVR_DEF dvr_result dvr_scene_update_scalars(dvr_scene *scene, size_t grid, const void *scalar, dvr_error *err)
{
    dvr_result r = dvr__update_check(scene, grid, err);
    if (r != DVR_OK) return r;
    dvr_grid g = scene->grids[grid].g;
    if (g.kind == DVR_GRID_SURFACE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "update: grid %zu is a surface, which has no scalars", grid);
    if (scalar) g.scalar = scalar;
    dvr__grid T = scene->grids[grid];
    if (!dvr__scalars_keep_cells(&T, g.scalar, T.part.scalar_range)) return dvr__scene_update(scene, grid, &g, 0, err);
    T.g.scalar = g.scalar;                     /* the same cells: T shares the grid's arrays */
    r = dvr__scene_swap_grid(scene, grid, &T, 0, err);
    return r == DVR_OK ? dvr__ok(err) : r;
}

DVR_DEF dvr_result dvr_scene_update_points(dvr_scene *scene, size_t grid, const void *x, const void *y,
                                           const void *z, dvr_error *err)
{
    dvr_result r = dvr__update_check(scene, grid, err);
    if (r != DVR_OK) return r;
    dvr_grid g = scene->grids[grid].g;
    if (x) g.x = x;
    if (y) g.y = y;
    if (z) g.z = z;
    return dvr__scene_update(scene, grid, &g, 1, err);
}

/* ---- transfer functions and images ------------------------------------ */
/* ---- colour maps ------------------------------------------------------ */
/* The knots of each map: the published table, linearly interpolated, reduced to the fewest knots
   that give it back within half an 8-bit step (tools/make_colormaps.py writes these tables and
   names the sources). */
static const unsigned short dvr__cmap_knots[][4] = {    /* t, r, g, b in 1/10000 */
    /* viridis */
    { 0, 2670, 49, 3294 }, { 275, 2760, 442, 3702 }, { 784, 2832, 1157, 4361 },
    { 1255, 2788, 1755, 4834 }, { 1725, 2651, 2330, 5166 }, { 2275, 2412, 2965, 5397 },
    { 3059, 2031, 3797, 5539 }, { 4314, 1519, 5007, 5576 }, { 5137, 1244, 5780, 5483 },
    { 5569, 1197, 6185, 5363 }, { 5882, 1281, 6477, 5235 }, { 6196, 1501, 6766, 5066 },
    { 6510, 1858, 7049, 4853 }, { 6902, 2461, 7389, 4520 }, { 7333, 3278, 7740, 4066 },
    { 7843, 4401, 8111, 3410 }, { 8431, 5857, 8467, 2499 }, { 9137, 7729, 8779, 1311 },
    { 9373, 8353, 8860, 1026 }, { 9529, 8762, 8911, 952 }, { 9686, 9162, 8961, 1007 },
    { 9882, 9649, 9023, 1239 }, { 10000, 9932, 9062, 1439 },
    /* magma */
    { 0, 15, 5, 139 }, { 157, 60, 48, 371 }, { 471, 248, 207, 1007 },
    { 1020, 834, 562, 2208 }, { 1373, 1294, 679, 3054 }, { 1725, 1848, 657, 3880 },
    { 1961, 2253, 604, 4317 }, { 2196, 2654, 602, 4618 }, { 2510, 3167, 717, 4854 },
    { 2980, 3904, 1004, 5019 }, { 3647, 4943, 1415, 5080 }, { 4314, 6009, 1777, 5004 },
    { 4941, 7035, 2106, 4790 }, { 5569, 8048, 2499, 4421 }, { 6039, 8742, 2919, 4062 },
    { 6431, 9219, 3411, 3774 }, { 6784, 9531, 3976, 3614 }, { 7098, 9716, 4542, 3610 },
    { 7412, 9835, 5133, 3742 }, { 7804, 9922, 5875, 4063 }, { 8275, 9968, 6755, 4613 },
    { 8824, 9967, 7768, 5410 }, { 9451, 9921, 8915, 6471 }, { 10000, 9871, 9914, 7495 },
    /* inferno */
    { 0, 15, 5, 139 }, { 118, 45, 34, 309 }, { 431, 224, 172, 973 },
    { 745, 564, 346, 1684 }, { 1098, 1046, 470, 2534 }, { 1412, 1558, 446, 3253 },
    { 1647, 1973, 384, 3675 }, { 1882, 2383, 366, 3964 }, { 2196, 2908, 456, 4186 },
    { 2627, 3603, 692, 4315 }, { 3176, 4474, 1016, 4311 }, { 3765, 5409, 1347, 4151 },
    { 4353, 6340, 1690, 3837 }, { 4941, 7241, 2097, 3374 }, { 5529, 8071, 2627, 2789 },
    { 6078, 8737, 3269, 2169 }, { 6627, 9265, 4054, 1503 }, { 7137, 9613, 4887, 843 },
    { 7529, 9784, 5579, 349 }, { 7686, 9829, 5866, 247 }, { 7843, 9860, 6158, 256 },
    { 8000, 9876, 6453, 399 }, { 8235, 9875, 6904, 800 }, { 8588, 9812, 7591, 1569 },
    { 8902, 9698, 8208, 2387 }, { 9176, 9568, 8741, 3240 }, { 9412, 9476, 9174, 4107 },
    { 9608, 9479, 9493, 4914 }, { 9804, 9618, 9759, 5719 }, { 10000, 9884, 9984, 6449 },
    /* plasma */
    { 0, 504, 298, 5280 }, { 118, 862, 261, 5427 }, { 353, 1406, 217, 5670 },
    { 824, 2280, 160, 6049 }, { 1451, 3314, 63, 6413 }, { 1961, 4116, 6, 6577 },
    { 2353, 4715, 57, 6599 }, { 2667, 5179, 216, 6541 }, { 3020, 5682, 558, 6395 },
    { 3569, 6410, 1165, 6021 }, { 4353, 7319, 2050, 5316 }, { 5255, 8197, 3068, 4483 },
    { 6196, 8961, 4157, 3664 }, { 7020, 9492, 5178, 2957 }, { 7725, 9806, 6130, 2346 },
    { 8353, 9938, 7047, 1830 }, { 8824, 9925, 7780, 1529 }, { 9176, 9840, 8353, 1425 },
    { 9529, 9684, 8946, 1470 }, { 9804, 9517, 9417, 1529 }, { 9922, 9442, 9619, 1469 },
    { 10000, 9400, 9752, 1313 },
    /* cividis */
    { 0, 0, 1351, 3048 }, { 510, 0, 1708, 3931 }, { 745, 0, 1869, 4355 },
    { 824, 0, 1910, 4411 }, { 902, 36, 1959, 4416 }, { 1059, 584, 2066, 4395 },
    { 1216, 956, 2176, 4366 }, { 1490, 1429, 2370, 4314 }, { 1961, 2044, 2698, 4251 },
    { 2745, 2871, 3241, 4234 }, { 3765, 3808, 3952, 4357 }, { 4627, 4551, 4567, 4590 },
    { 5059, 4923, 4882, 4715 }, { 5843, 5668, 5467, 4700 }, { 6706, 6522, 6137, 4537 },
    { 7529, 7365, 6806, 4240 }, { 8235, 8111, 7408, 3852 }, { 8824, 8751, 7931, 3397 },
    { 9294, 9277, 8365, 2906 }, { 9647, 9685, 8698, 2413 }, { 9843, 9922, 8884, 2055 },
    { 9882, 9948, 8930, 2034 }, { 10000, 9957, 9093, 2178 },
    /* cool-to-warm */
    { 0, 2300, 2990, 7540 }, { 586, 2994, 4002, 8400 }, { 1133, 3681, 4908, 9056 },
    { 1641, 4352, 5702, 9519 }, { 2148, 5046, 6431, 9831 }, { 2617, 5695, 7034, 9978 },
    { 3086, 6341, 7557, 9987 }, { 3555, 6970, 7989, 9859 }, { 4062, 7616, 8343, 9569 },
    { 4570, 8208, 8569, 9131 }, { 5000, 8654, 8654, 8653 }, { 5469, 9118, 8388, 7979 },
    { 5938, 9446, 8010, 7268 }, { 6445, 9650, 7481, 6474 }, { 6953, 9699, 6838, 5672 },
    { 7461, 9597, 6091, 4879 }, { 7969, 9348, 5251, 4110 }, { 8516, 8924, 4248, 3323 },
    { 9062, 8350, 3131, 2592 }, { 9453, 7856, 2221, 2111 }, { 9688, 7529, 1575, 1839 },
    { 9844, 7299, 1034, 1666 }, { 9922, 7181, 677, 1582 }, { 9961, 7121, 442, 1541 },
    { 10000, 7060, 160, 1500 },
};
static const struct { const char *name; int first, count; } dvr__cmaps[] = {
    { "viridis", 0, 23 }, { "magma", 23, 24 }, { "inferno", 47, 30 },
    { "plasma", 77, 22 }, { "cividis", 99, 23 }, { "cool-to-warm", 122, 25 }
};

DVR_DEF dvr_result dvr_tf_colormap(const char *name, double lo, double hi, double tau_lo, double tau_hi,
                                   dvr_tf_point out[DVR_TF_COLORMAP_MAX_POINTS], size_t *out_count,
                                   dvr_error *err)
{
    if (!name || !out || !out_count)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "colormap: name, out and out_count must be given");
    if (!(lo < hi) || !isfinite(lo) || !isfinite(hi))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "colormap: needs finite lo < hi, got [%g, %g]", lo, hi);
    if (!(tau_lo >= 0) || !(tau_hi >= 0) || !isfinite(tau_lo) || !isfinite(tau_hi))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "colormap: tau_lo and tau_hi must be finite and >= 0, got %g and %g", tau_lo, tau_hi);
    size_t m = 0, count = sizeof dvr__cmaps / sizeof dvr__cmaps[0];
    while (m < count && strcmp(name, dvr__cmaps[m].name) != 0) m++;
    if (m == count)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "colormap: unknown map '%.64s'; the maps are viridis, "
                         "magma, inferno, plasma, cividis and cool-to-warm", name);
    for (int k = 0; k < dvr__cmaps[m].count; k++) {
        const unsigned short *q = dvr__cmap_knots[dvr__cmaps[m].first + k];
        double t = q[0] / 10000.0;
        int last = k + 1 == dvr__cmaps[m].count;
        out[k] = (dvr_tf_point){ last ? hi : lo + (hi - lo) * t, q[1] / 10000.0, q[2] / 10000.0,
                                 q[3] / 10000.0, last ? tau_hi : tau_lo + (tau_hi - tau_lo) * t };
    }
    *out_count = (size_t)dvr__cmaps[m].count;
    return dvr__ok(err);
}

/* Component-wise value of a transfer function at v (r, g, b, tau): linear between its points,
   constant beyond its ends. */
static void dvr__tf_at(const dvr_tf_point *p, size_t n, double v, double out[4])
{
    size_t i = 0;
    while (i + 1 < n && p[i + 1].value < v) i++;
    const dvr_tf_point *a = &p[i], *b = i + 1 < n ? &p[i + 1] : &p[i];
    double t = v <= a->value || !(b->value > a->value) ? 0 : v >= b->value ? 1 : (v - a->value) / (b->value - a->value);
    out[0] = a->r + t * (b->r - a->r);
    out[1] = a->g + t * (b->g - a->g);
    out[2] = a->b + t * (b->b - a->b);
    out[3] = a->tau + t * (b->tau - a->tau);
}

/* The default's histogram: DVR__HIST_BINS bins over [lo, hi] of the scalars of the drawn
   vertices, each weighted by the volume about it, so that a grid's clustering near walls does not
   outweigh the space it fills: structured, the product of the distances to the next vertex along
   i, j and k; unstructured and polyhedral, the cube of the longest edge of each unique triangle
   given to its corners. At most about 2^18 samples: every stride-th. */
enum { DVR__HIST_BINS = 256 };
static void dvr__hist_add(double hist[DVR__HIST_BINS], double lo, double w, double s, double weight, double *total)
{
    if (!(s >= lo) || !(weight > 0) || !isfinite(weight)) return;
    int b = (int)fmin((s - lo) * w, DVR__HIST_BINS - 1);
    if (b >= DVR__HIST_BINS) return;
    hist[b] += weight;
    *total += weight;
}
static double dvr__tf_histogram(const dvr_scene *scene, double lo, double hi, double hist[DVR__HIST_BINS])
{
    size_t samples = 0;
    for (size_t gi = 0; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        dvr_grid_kind k = G->g.kind;
        samples += k == DVR_GRID_SURFACE ? 0 : k == DVR_GRID_UNSTRUCTURED ? G->g.cell_count
                 : k == DVR_GRID_POLYHEDRAL ? G->tri_count : G->vertex_count;
    }
    size_t stride = samples / (1u << 18) + 1;
    double total = 0, w = DVR__HIST_BINS / (hi - lo);
    for (size_t gi = 0; gi < scene->grid_count; gi++) {
        const dvr__grid *G = &scene->grids[gi];
        const dvr_grid *g = &G->g;
        if (g->kind == DVR_GRID_SURFACE) continue;
        if (g->kind == DVR_GRID_CURVILINEAR || g->kind == DVR_GRID_RECTILINEAR) {
            size_t ni = (size_t)g->ni, nj = (size_t)g->nj, nk = (size_t)g->nk;
            for (size_t v = 0; v < G->vertex_count; v += stride) {
                if (g->iblank && g->iblank[dvr__grid_at(g, v)] == 0) continue;
                size_t i = v % ni, j = v / ni % nj, k = v / (ni * nj);
                size_t n[3] = { i + 1 < ni ? v + 1 : v - 1, j + 1 < nj ? v + ni : v - ni, k + 1 < nk ? v + ni * nj : v - ni * nj };
                double p[3], q[3], vol2 = 1;
                dvr__grid_point(g, v, p);
                for (int a = 0; a < 3; a++) {
                    dvr__grid_point(g, n[a], q);
                    vol2 *= dvr__diag2(p, q);
                }
                dvr__hist_add(hist, lo, w, dvr__grid_scalar(G, v), sqrt(vol2), &total);
            }
        } else if (g->kind == DVR_GRID_UNSTRUCTURED) {
            /* a cell's volume from the edges at point 0, exact for an affine cell, shared by its points */
            static const signed char edge[4][4] = {          /* tetra, hexahedron, wedge, pyramid */
                { 1, 2, 3, 6 }, { 1, 3, 4, 1 }, { 1, 2, 3, 2 }, { 1, 3, 4, 3 } };
            int np = 0, nf;
            const signed char(*fl)[4];
            for (size_t c = 0, off = 0; c < g->cell_count; off += (size_t)np, c++) {
                int type = g->cell_types ? g->cell_types[c] : DVR_CELL_TETRA;
                dvr__cell_shape(type, &np, &nf, &fl);
                if (c % stride) continue;
                const signed char *e = edge[type == DVR_CELL_HEXAHEDRON ? 1 : type == DVR_CELL_WEDGE ? 2
                                            : type == DVR_CELL_PYRAMID ? 3 : 0];
                double p[4][3];
                for (int k = 0; k < 4; k++)
                    dvr__grid_point(g, (size_t)dvr__read_index(g->cells, g->index_type, off + (size_t)(k ? e[k - 1] : 0)), p[k]);
                double d[3][3];
                for (int k = 0; k < 3; k++)
                    for (int a = 0; a < 3; a++) d[k][a] = p[k + 1][a] - p[0][a];
                double vol = fabs(d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1]) - d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0])
                                  + d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0])) / e[3] / np;
                for (int k = 0; k < np; k++)
                    dvr__hist_add(hist, lo, w, dvr__grid_scalar(G, (size_t)dvr__read_index(g->cells, g->index_type, off + (size_t)k)),
                                  vol, &total);
            }
        } else {
            for (size_t t = 0; t < G->tri_count; t += stride) {
                double p[3][3], e = 0;
                for (int c = 0; c < 3; c++) dvr__grid_point(g, G->tri[3 * t + c], p[c]);
                for (int c = 0; c < 3; c++) e = fmax(e, sqrt(dvr__diag2(p[c], p[(c + 1) % 3])));
                for (int c = 0; c < 3; c++) dvr__hist_add(hist, lo, w, dvr__grid_scalar(G, G->tri[3 * t + c]), e * e * e, &total);
            }
        }
    }
    return total;
}

/* How far v departs from the clear band [c0, c1] towards the end of the range on its side: 0 in the
   band, 1 at lo or hi, as the square root of the distance (so that small departures show). */
static double dvr__tf_departure(double v, double lo, double c0, double c1, double hi)
{
    return v < c0 ? sqrt((c0 - v) / (c0 - lo)) : v > c1 ? sqrt((v - c1) / (hi - c1)) : 0.0;
}

/* The value below which a fraction q of the histogram's weight outside bins b0..b1 lies (from the
   top with from_top). */
static double dvr__tf_quantile(const double hist[DVR__HIST_BINS], int b0, int b1, double q, int from_top,
                               double lo, double bw)
{
    double out = 0, acc = 0;
    for (int b = 0; b < DVR__HIST_BINS; b++) out += b < b0 || b > b1 ? hist[b] : 0;
    for (int i = 0; i < DVR__HIST_BINS; i++) {
        int b = from_top ? DVR__HIST_BINS - 1 - i : i;
        acc += b < b0 || b > b1 ? hist[b] : 0;
        if (acc > q * out) return lo + (b + from_top) * bw;
    }
    return from_top ? lo : lo + DVR__HIST_BINS * bw;
}

DVR_DEF void dvr_tf_default(const dvr_scene *scene, dvr_tf_point out[DVR_TF_DEFAULT_POINT_COUNT])
{
    double lo = 0, hi = 1, diag = 1, hist[DVR__HIST_BINS] = { 0 }, total = 0;
    if (scene) {
        const dvr_scene_info *in = &scene->info;
        lo = in->scalar_range[0];
        hi = in->scalar_range[1];
        diag = sqrt(dvr__diag2(in->bounds, in->bounds + 3));
        if (!(diag > 0) || !isfinite(diag)) diag = 1;
    }
    if (!(hi > lo) || !isfinite(hi - lo)) hi = lo + 1;
    if (scene) total = dvr__tf_histogram(scene, lo, hi, hist);
    double bw = (hi - lo) / DVR__HIST_BINS;
    /* the dominant value: the fullest bin (the first of equals); the clear band: the bins about it
       that hold at least half as much */
    int m = 0, b0, b1;
    for (int b = 1; b < DVR__HIST_BINS; b++) if (hist[b] > hist[m]) m = b;
    for (b0 = m; b0 > 0 && hist[b0 - 1] >= 0.5 * hist[m]; b0--) {}
    for (b1 = m; b1 + 1 < DVR__HIST_BINS && hist[b1 + 1] >= 0.5 * hist[m]; b1++) {}
    double c0 = lo + b0 * bw, mode = lo + (m + 0.5) * bw, c1 = b1 + 1 == DVR__HIST_BINS ? hi : lo + (b1 + 1) * bw;
    if (!(total > 0)) c0 = mode = c1 = lo;     /* no values: a ramp from lo */
    /* the extinction: tau_top * departure, with tau_top such that the mean optical depth of the
       volume, over half the scene's diagonal, is 2 (the mean departure taken at least 0.02) */
    double mean = 0;
    for (int b = 0; b < DVR__HIST_BINS; b++) mean += hist[b] * dvr__tf_departure(lo + (b + 0.5) * bw, lo, c0, c1, hi);
    mean = total > 0 ? fmax(mean / total, 0.02) : 0.5;
    double tau_top = 1.75 / (mean * 0.5 * diag);
    /* the colours: viridis over the values of the departed volume, from its 1st to its 99th
       percentile (clamped beyond) */
    double k0 = total > 0 ? dvr__tf_quantile(hist, b0, b1, 0.01, 0, lo, bw) : lo;
    double k1 = total > 0 ? dvr__tf_quantile(hist, b0, b1, 0.01, 1, lo, bw) : hi;
    if (!(k1 > k0)) k0 = lo, k1 = hi;
    dvr_tf_point cm[DVR_TF_COLORMAP_MAX_POINTS];
    size_t ncm = 0;
    dvr_tf_colormap("viridis", k0, k1, 0, 0, cm, &ncm, NULL);
    /* the knots: lo, hi, the band's edges and the mode, and 11 evenly over [k0, k1], in order */
    enum { EVEN = DVR_TF_DEFAULT_POINT_COUNT - 5 };
    double knot[DVR_TF_DEFAULT_POINT_COUNT] = { lo, hi, c0, mode, c1 };
    for (int i = 0; i < EVEN; i++) knot[5 + i] = k0 + (k1 - k0) * i / (EVEN - 1);
    for (int i = 1; i < DVR_TF_DEFAULT_POINT_COUNT; i++)        /* insertion sort */
        for (int j = i; j > 0 && knot[j] < knot[j - 1]; j--) {
            double t = knot[j];
            knot[j] = knot[j - 1], knot[j - 1] = t;
        }
    for (int i = 0; i < DVR_TF_DEFAULT_POINT_COUNT; i++) {
        double c[4], v = fmin(fmax(knot[i], lo), hi);
        dvr__tf_at(cm, ncm, v, c);
        out[i] = (dvr_tf_point){ v, c[0], c[1], c[2], tau_top * dvr__tf_departure(v, lo, c0, c1, hi) };
    }
}

/* The digits go to strtod with no decimal point in them, as an integer and a shifted exponent
   ("12.5e-3" as "125e-4"), so no locale can change what it reads, and strtod still rounds
   correctly. Past 767 significant digits (more than any double needs to be told from its
   neighbours) the rest is kept as one sticky digit, so rounding stays right. */
DVR_DEF double dvr_parse_number(const char *s, const char **end)
{
    enum { KEEP = 767 };
    char buf[KEEP + 40];
    const char *p = s;
    size_t k = 0, kept = 0;
    long shift = 0, e = 0;
    int digits = 0, sticky = 0;
    if (end) *end = s;
    if (!s) return 0;
    int negative = *p == '-';
    if (*p == '+' || *p == '-') buf[k++] = *p++;
    for (; *p >= '0' && *p <= '9'; p++, digits++) {
        if (kept == 0 && *p == '0') continue;          /* leading zeros */
        if (kept < KEEP) buf[k++] = *p, kept++;
        else shift++, sticky |= *p != '0';
    }
    if (*p == '.') {
        for (p++; *p >= '0' && *p <= '9'; p++, digits++) {
            if (kept == 0 && *p == '0') { shift--; continue; }
            if (kept < KEEP) buf[k++] = *p, kept++, shift--;
            else sticky |= *p != '0';
        }
    }
    if (!digits) return 0;
    if ((*p == 'e' || *p == 'E')
        && ((p[1] >= '0' && p[1] <= '9') || ((p[1] == '+' || p[1] == '-') && p[2] >= '0' && p[2] <= '9'))) {
        int neg = *++p == '-';
        if (*p == '+' || *p == '-') p++;
        for (; *p >= '0' && *p <= '9'; p++)
            if (e < 100000000L) e = 10 * e + (*p - '0');   /* far beyond any double */
        if (neg) e = -e;
    }
    if (end) *end = p;
    if (kept == 0) return negative ? -0.0 : 0.0;
    if (sticky) buf[k++] = '1', shift--;
    snprintf(buf + k, sizeof buf - k, "e%ld", e + shift);
    return strtod(buf, NULL);
}

/* One line of a transfer-function file, in buf: *out_k = 0 for a blank or comment line, else 5 with
   the point, checked, in v (prev: the previous point's value). */
static dvr_result dvr__tf_parse_line(char *buf, size_t line, double prev, double v[5], int *out_k, dvr_error *err)
{
    char *hash = strchr(buf, '#');
    if (hash) *hash = '\0';
    const char *s = buf;
    int k = 0;
    for (;;) {
        while (*s == ' ' || *s == '\t' || *s == '\r' || *s == ',') s++;
        if (!*s) break;
        const char *e;
        double x = dvr_parse_number(s, &e);
        if (e == s)
            return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu: expected a number, found \"%.20s\"", line, s);
        if (k == 5)
            return dvr__fail(err, DVR_ERROR_FORMAT,
                             "tf: line %zu: expected 5 numbers (value r g b tau), found more", line);
        v[k++] = x;
        s = e;
    }
    *out_k = k;
    if (k == 0) return DVR_OK;
    if (k != 5)
        return dvr__fail(err, DVR_ERROR_FORMAT,
                         "tf: line %zu: expected 5 numbers (value r g b tau), found %d", line, k);
    for (int i = 0; i < 5; i++)
        if (!isfinite(v[i]))
            return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu: number %d is not finite", line, i + 1);
    if (v[1] < 0 || v[2] < 0 || v[3] < 0 || v[4] < 0)
        return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu: r, g, b and tau must be >= 0", line);
    if (v[0] < prev)
        return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu: value %g is below the previous point's %g "
                         "(values must not decrease)", line, v[0], prev);
    return DVR_OK;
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
        size_t end = pos;
        line++;
        while (end < length && text[end] != '\n') end++;
        if (end - pos >= sizeof buf)
            return dvr__fail(err, DVR_ERROR_FORMAT, "tf: line %zu is longer than %zu characters",
                             line, sizeof buf - 1);
        memcpy(buf, text + pos, end - pos);
        buf[end - pos] = '\0';
        pos = end + 1;
        double v[5];
        int k = 0;
        dvr_result r = dvr__tf_parse_line(buf, line, prev, v, &k, err);
        if (r != DVR_OK) return r;
        if (k == 0) continue;
        prev = v[0];
        if (count < capacity) points[count] = (dvr_tf_point){ v[0], v[1], v[2], v[3], v[4] };
        count++;
    }
    if (count == 0)
        return dvr__fail(err, DVR_ERROR_FORMAT, "tf: no control points (expected lines of \"value r g b tau\")");
    if (out_count) *out_count = count;
    return dvr__ok(err);
}

DVR_DEF void dvr_image_to_rgba8(const dvr_image *image, const float background[3], unsigned char *out)
{
    if (!image || !image->rgba || !out) return;
    for (int y = 0; y < image->height; y++) {
        const float *row = image->rgba + 4 * (size_t)(image->height - 1 - y) * (size_t)image->width;
        unsigned char *o = out + 4 * (size_t)y * (size_t)image->width;
        for (int x = 0; x < image->width; x++) {
            float a = row[4 * x + 3];
            for (int c = 0; c < 3; c++) {
                float v = row[4 * x + c] + (1 - a) * (background ? background[c] : 0.0f);
                v = v < 0 ? 0 : v > 1 ? 1 : v;
                o[4 * x + c] = (unsigned char)(v * 255.0f + 0.5f);
            }
            o[4 * x + 3] = 255;
        }
    }
}

DVR_DEF dvr_result dvr_image_write_png(const dvr_image *image, const float background[3], const char *path,
                                       dvr_error *err)
{
    if (!image || !image->rgba || !path)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "png: image, its rgba and path must be given");
    if (image->width < 1 || image->height < 1 || image->width > DVR_MAX_IMAGE_SIZE
        || image->height > DVR_MAX_IMAGE_SIZE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "png: image size %d x %d is outside 1 .. %d",
                         image->width, image->height, DVR_MAX_IMAGE_SIZE);
#ifdef DVR_PNG
    unsigned char *px = (unsigned char *)DVR_MALLOC(4 * (size_t)image->width * (size_t)image->height);
    if (!px) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "png: out of memory");
    dvr_image_to_rgba8(image, background, px);
    int ok = stbi_write_png(path, image->width, image->height, 4, px, 4 * image->width);
    DVR_FREE(px);
    if (!ok) return dvr__fail(err, DVR_ERROR_IO, "png: cannot write '%s'", path);
    return dvr__ok(err);
#else
    (void)background;
    return dvr__fail(err, DVR_ERROR_UNSUPPORTED, "png: dvr.h was compiled without DVR_PNG (define it where "
                     "DVR_IMPLEMENTATION is, with stb_image_write.h on the include path)");
#endif
}

/* ---- the defaults, resolved in one place (the table at the top: DEFAULTS) */
#define DVR__DEFAULT_EPSILON (1.0 / 1024)
#define DVR__DEFAULT_EYE 2.0               /* eye_distance: Vbb diagonals */
#define DVR__DEFAULT_BOX_PIXELS 512

/* The view checked against the scene, its zero fields resolved. */
static dvr_result dvr__view_resolve(const dvr_scene *scene, dvr_view *v, dvr_error *err)
{
    double vbb[6], c[3], d;
    for (int i = 0; i < 3; i++)
        if (!isfinite(v->rotate[i]) || !isfinite(v->translate[i]))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: rotate and translate must be finite numbers");
    if (!isfinite(v->scale) || v->scale < 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: scale must be a positive number (0 means 1), got %g", v->scale);
    if (!isfinite(v->eye_distance) || v->eye_distance < 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: eye_distance must be >= 0 (0 means twice the Vbb diagonal), got %g", v->eye_distance);
    if (v->projection != DVR_PROJECTION_PERSPECTIVE && v->projection != DVR_PROJECTION_ORTHOGRAPHIC)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: unknown projection %d", (int)v->projection);
    if (v->transform != DVR_TRANSFORM_STABLE && v->transform != DVR_TRANSFORM_STABLE_FLOAT
        && v->transform != DVR_TRANSFORM_STANDARD)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: unknown transform %d", (int)v->transform);
    for (int i = 0; v->has_restrict_box && i < 3; i++) {
        const double *b = v->restrict_box, *in = scene->info.bounds;
        if (!isfinite(b[i]) || !isfinite(b[i + 3]) || !(b[i] < b[i + 3]))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: restrict box needs finite min < max on every "
                             "axis; axis %d has [%g, %g]", i, b[i], b[i + 3]);
        if (!((b[i] > in[i] ? b[i] : in[i]) < (b[i + 3] < in[i + 3] ? b[i + 3] : in[i + 3])))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: the restrict box [%g, %g] on axis %d does not "
                             "meet the scene's bounds [%g, %g]", b[i], b[i + 3], i, in[i], in[i + 3]);
    }
    for (int i = 0; v->has_view_box && i < 3; i++)
        if (!isfinite(v->view_box[i]) || !isfinite(v->view_box[i + 3]) || !(v->view_box[i] <= v->view_box[i + 3]))
            return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: view_box needs finite min <= max on every "
                             "axis; axis %d has [%g, %g]", i, v->view_box[i], v->view_box[i + 3]);
    dvr__view_vbb(scene, v, vbb, c, &d);
    if (!(d > 0) || !isfinite(d))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "view: the visible region has no extent (diagonal %g)", d);
    if (v->scale == 0) v->scale = 1;
    if (v->eye_distance == 0) v->eye_distance = DVR__DEFAULT_EYE * d;
    if (v->projection == DVR_PROJECTION_PERSPECTIVE
        && v->translate[2] + 0.5 * d + DVR__NEAR_MARGIN * v->eye_distance > v->eye_distance)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "view: translate z = %g puts the eye inside or too near the visible region; it must be "
                         "at most eye_distance - diagonal/2 - %g*eye_distance = %g (paper §6)", v->translate[2],
                         DVR__NEAR_MARGIN, v->eye_distance - 0.5 * d - DVR__NEAR_MARGIN * v->eye_distance);
    return DVR_OK;
}

/* A preview's fields checked against the scene, its zero fields resolved; a mixed preview at error
   0 models nothing: the full render. */
static dvr_result dvr__preview_resolve(const dvr_scene *scene, dvr_render_desc *rd, dvr_error *err)
{
    if (rd->preview == DVR_PREVIEW_OFF) return DVR_OK;
    if (rd->preview != DVR_PREVIEW_MIXED && rd->preview != DVR_PREVIEW_MODELS)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "render: unknown preview %d; expected DVR_PREVIEW_OFF, _MIXED or _MODELS", (int)rd->preview);
    if (!(rd->preview_error >= 0) || !isfinite(rd->preview_error))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: preview_error must be a finite number >= 0 (a "
                         "fraction of the scalar range), got %g", rd->preview_error);
    if (rd->preview_measure != DVR_PREVIEW_SCALAR && rd->preview_measure != DVR_PREVIEW_OPTICAL)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "render: unknown preview_measure %d; expected DVR_PREVIEW_SCALAR or _OPTICAL",
                         (int)rd->preview_measure);
    if (rd->preview_box_pixels < 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: preview_box_pixels must be >= 0 (0: %d), got %d",
                         DVR__DEFAULT_BOX_PIXELS, rd->preview_box_pixels);
    if (scene->leaf < 0 || scene->no_models)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "render: a preview needs the scene's k-d tree and nodal models, and this scene was created "
                         "%s", scene->leaf < 0 ? "without a tree (kdtree_leaf_size < 0)" : "with no_models");
    if (rd->preview_box_pixels == 0) rd->preview_box_pixels = DVR__DEFAULT_BOX_PIXELS;
    if (rd->preview == DVR_PREVIEW_MIXED && rd->preview_error == 0 && rd->no_culling != 2)
        rd->preview = DVR_PREVIEW_OFF;
    return DVR_OK;
}

DVR_DEF dvr_result dvr_render_desc_resolve(const dvr_scene *scene, const dvr_render_desc *desc, dvr_render_desc *out,
                                           dvr_error *err)
{
    if (!scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: scene is NULL");
    if (!desc || !out) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: desc or out is NULL");
    dvr_render_desc rd = *desc;
    dvr_result r;
    if ((r = dvr__tf_check(&rd.tf, err)) != DVR_OK) return r;
    if ((r = dvr__view_resolve(scene, &rd.view, err)) != DVR_OK) return r;
    if (rd.segment_rule != DVR_SEGMENT_RULE_DEFAULT && rd.segment_rule != DVR_SEGMENT_RULE_AVERAGE
        && rd.segment_rule != DVR_SEGMENT_RULE_EXACT && rd.segment_rule != DVR_SEGMENT_RULE_TABLE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: unknown segment rule %d", (int)rd.segment_rule);
    if (rd.segment_rule == DVR_SEGMENT_RULE_DEFAULT) rd.segment_rule = DVR_SEGMENT_RULE_EXACT;
    if (rd.transparency_epsilon != rd.transparency_epsilon || rd.transparency_epsilon >= 1)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: transparency_epsilon must be below 1, got %g",
                         rd.transparency_epsilon);
    if (rd.transparency_epsilon == 0) rd.transparency_epsilon = DVR__DEFAULT_EPSILON;
    if (rd.thread_count < 0 || rd.thread_count > DVR_MAX_THREADS)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: thread_count must be 0 .. %d, got %d",
                         DVR_MAX_THREADS, rd.thread_count);
    if (rd.thread_count == 0) rd.thread_count = 1;
#ifdef DVR_NO_THREADS
    rd.thread_count = 1;
#endif
    if ((r = dvr__preview_resolve(scene, &rd, err)) != DVR_OK) return r;
    *out = rd;
    return dvr__ok(err);
}

DVR_DEF dvr_result dvr_render(const dvr_scene *scene, const dvr_render_desc *desc,
                              dvr_image *image, dvr_render_stats *stats, dvr_error *err)
{
    if (stats) memset(stats, 0, sizeof *stats);
    if (!scene) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: scene is NULL");
    if (!desc) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: desc is NULL");
    if (!image || !image->rgba)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: image or image->rgba is NULL");
    if (image->width < 1 || image->height < 1 || image->width > DVR_MAX_IMAGE_SIZE
        || image->height > DVR_MAX_IMAGE_SIZE)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "render: image size must be 1..%d each way, got %d x %d",
                         DVR_MAX_IMAGE_SIZE, image->width, image->height);
    dvr_render_desc rd;
    dvr_result r = dvr_render_desc_resolve(scene, desc, &rd, err);
    if (r != DVR_OK) return r;
    double built = dvr__seconds();
    if (rd.preview != DVR_PREVIEW_OFF) {                  /* the models, built on the first preview */
        dvr__hierarchy(scene, 1, 1, rd.thread_count, err, &r);
        if (r != DVR_OK) return r;
    }
    built = dvr__seconds() - built;
    memset(image->rgba, 0, (size_t)image->width * (size_t)image->height * 4 * sizeof(float));
    dvr__frame f;
    r = dvr__frame_init(&f, scene, &rd, image, err);
    if (r == DVR_OK) r = dvr__scan(&f, err);
    dvr__frame_free(&f);
#ifndef DVR_NO_THREADS
    if (f.threads > 1) pthread_mutex_destroy(&f.lock);
#endif
    f.stats.seconds_hierarchy += built;
    if (stats) *stats = f.stats;
    return r == DVR_OK ? dvr__ok(err) : r;
}

#endif /* DVR_IMPLEMENTATION */

/* ---- >>license ---------------------------------------------------------
   This file is available under two licences; choose whichever you prefer.
   A. MIT License. Copyright (c) 2026 the dvr authors. Permission is hereby granted, free of charge,
      to any person obtaining a copy of this software and associated documentation files (the
      "Software"), to deal in the Software without restriction, including without limitation the
      rights to use, copy, modify, merge, publish, distribute, sublicense, and/or sell copies of the
      Software, and to permit persons to whom the Software is furnished to do so, subject to the
      following conditions: The above copyright notice and this permission notice shall be included
      in all copies or substantial portions of the Software.
   B. Public domain (www.unlicense.org): this is free and unencumbered software released into the
      public domain; anyone is free to copy, modify, publish, use, compile, sell, or distribute it,
      for any purpose, by any means.
   THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED. IN NO EVENT
   SHALL THE AUTHORS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER LIABILITY ARISING FROM THE SOFTWARE
   OR ITS USE. */
