/* dvr_io.h - file readers for dvr.h: Plot3D grids, solutions and function
   files; VTK legacy, tet OFF, OFF surfaces and AFLR3 UGRID meshes; ParaView
   colour-map presets (JSON) as transfer functions. A
   companion header with dvr.h's conventions: a dvr_result and the caller's
   dvr_error, the caller's dvr_allocator, dvr.h's enums, no global state,
   nothing printed.

   USE
       #define DVR_IMPLEMENTATION   // in the one file that holds dvr.h's implementation
       #include "dvr.h"
       #include "tools/dvr_io.h"    // after dvr.h: its implementation compiles here too
   Every other file includes dvr.h and tools/dvr_io.h without the #define
   and gets the declarations only. One switch builds both implementations
   (dvr_io.h's needs dvr.h's, and includes dvr.h itself, so including
   dvr_io.h alone works too). dvr.h's build switches apply to both:
       DVR_STATIC        every function static (a private copy per file)
       DVR_NO_STDIO      no file functions (dvr_io_read, the *_read functions,
                         dvr_io_read_file, dvr_plot3d_read); the parsers of
                         memory remain
       DVR_MALLOC(n), DVR_FREE(p)   what a zero dvr_allocator uses

   CONTENTS   (search for the marker)
       >>io-api-mesh >>io-api-plot3d >>io-api-preset
       >>io-impl-common >>io-impl-text >>io-impl-mesh-build >>io-impl-tet-off
       >>io-impl-off >>io-impl-ugrid >>io-impl-vtk >>io-impl-mesh-api
       >>io-impl-plot3d (1 failures and candidates .. 7 blocks as dvr grids)
       >>io-impl-json >>io-impl-preset

   MEMORY
       Every reader allocates what it returns, and its scratch memory, with
       the caller's allocator: dvr_io_options.allocator for the mesh
       readers, dvr_plot3d_options.allocator for Plot3D,
       dvr_io_preset_options.allocator for presets (zero: DVR_MALLOC /
       DVR_FREE). The result keeps a copy: dvr_io_mesh_free,
       dvr_plot3d_free and dvr_io_preset_free free with it. A *_parse function does not keep the
       data it is given.

   NUMBERS
       Every number in a text file is read by dvr_parse_number (dvr.h), so
       a file gives the same values whatever the program's LC_NUMERIC says
       (a host that set a comma-decimal locale still reads "0.25"). Beyond
       dvr_parse_number's decimal numbers, the mesh readers accept nan and
       inf (any case, an optional sign, also "infinity" and "nan(...)"); no
       reader takes hexadecimal numbers.

   ERRORS
       A dvr_result and err->message (err may be NULL) naming the file, the
       place (text: "line N"; binary data: "byte offset N"), what was
       expected and what was found. DVR_ERROR_IO (cannot open or read),
       DVR_ERROR_FORMAT (the contents are wrong: truncated, bad numbers,
       wrong counts, indices out of range, unknown keywords, counts larger
       than the file could hold - checked before anything is allocated for
       them), DVR_ERROR_UNSUPPORTED (valid input these readers do not
       handle: other cell types, 2D data, string arrays, binary UGRID...),
       DVR_ERROR_INVALID_ARGUMENT (no array of the asked name, bad options),
       DVR_ERROR_OUT_OF_MEMORY, DVR_ERROR_LIMIT (more points or cells than
       dvr addresses). Non-finite coordinates and values are kept (dvr
       skips the cells that use them). On success err holds DVR_OK and an
       empty message, as with dvr.h's functions.

   THE MESH FORMATS   >>io-api-mesh
   Every mesh reader reads a whole file into memory and parses it into a
   dvr_io_mesh, which owns its arrays and holds a dvr_grid pointing into
   them, ready for dvr_scene_desc.grids. Free it with dvr_io_mesh_free
   (also after a failure, harmless: the mesh is then all zero). The *_parse
   functions do the same from memory; `name` is what the messages call the
   data (the path, for the *_read functions).

   VTK legacy (DVR_IO_FORMAT_VTK, dvr_io_vtk_read), "# vtk DataFile
   Version" 1.0 .. 5.1, ASCII or BINARY (big-endian, as the format requires):
     DATASET UNSTRUCTURED_GRID   -> DVR_GRID_UNSTRUCTURED; cell types 10
         tetra, 12 hexahedron, 13 wedge, 14 pyramid (any other type is
         refused, naming it and the cell); CELLS in the old layout (count,
         ids per cell) before 5.0, OFFSETS/CONNECTIVITY from 5.0
     DATASET STRUCTURED_GRID     -> DVR_GRID_CURVILINEAR
     DATASET RECTILINEAR_GRID    -> DVR_GRID_RECTILINEAR
     DATASET STRUCTURED_POINTS   -> DVR_GRID_RECTILINEAR, axes computed from
         DIMENSIONS, ORIGIN (default 0) and SPACING or ASPECT_RATIO (default 1)
     DATASET POLYDATA            -> DVR_GRID_SURFACE: POLYGONS fan-split
         into triangles, TRIANGLE_STRIPS split; VERTICES, LINES skipped
   FIELD data (anywhere), POINT_DATA and CELL_DATA with SCALARS (1..4
   components, then LOOKUP_TABLE), COLOR_SCALARS, LOOKUP_TABLE, VECTORS,
   NORMALS, TEXTURE_COORDINATES, TENSORS, TENSORS6, GLOBAL_IDS,
   PEDIGREE_IDS, EDGE_FLAGS, FIELD arrays (NULL_ARRAY too) and METADATA
   blocks are read or skipped. Types: bit, (unsigned_)char, (unsigned_)
   short, (unsigned_)int, (unsigned_)long (8 bytes in binary, as VTK on
   64-bit Unix writes it), float, double, vtkIdType (4 bytes, as VTK writes
   it), vtktype(u)int8..64, vtktypefloat32/64. String arrays are refused.
   The scalar: `array` NULL takes the first one-component array of the
   POINT_DATA (SCALARS or FIELD array, in file order), else the first of
   the CELL_DATA; a name takes the array of that name (point data first),
   and an array of several components gives its magnitude (POLYDATA: no
   scalar is read, `array` is ignored). Cell data becomes scalar_on_cells
   for an unstructured grid; on a structured grid each point gets the mean
   of the cells around it. The grid is double if the points (or axes) or
   the scalar are double in the file, else float.

   tet OFF (DVR_IO_FORMAT_TET_OFF, dvr_io_tet_off_read), the
   volume-rendering literature's text format: "nverts ntets", nverts lines
   "x y z s", ntets lines of four 0-based vertex indices ->
   DVR_GRID_UNSTRUCTURED tetrahedra, double.

   OFF surface (DVR_IO_FORMAT_OFF, dvr_io_off_read): "OFF", "nv nf ne", nv
   vertices "x y z", nf faces "n i0 .. i(n-1)" (anything after the indices
   on a face's line, such as a colour, is ignored; polygons are fan-split)
   -> DVR_GRID_SURFACE. '#' starts a comment in both OFF formats.

   AFLR3 UGRID, ASCII (DVR_IO_FORMAT_UGRID, dvr_io_ugrid_read): "nnode ntri
   nquad ntet npyr nprz nhex", coordinates, boundary triangles and quads
   and their surface ids (index-checked, then dropped), tetrahedra,
   pyramids, prisms, hexahedra (1-based); anything after them (AFLR3's
   optional data) is ignored. -> DVR_GRID_UNSTRUCTURED, double. UGRID's
   pyramid and prism vertex orders differ from VTK's and are converted:
     pyramid: UGRID's base is 1-2-5-4 with the apex 3 (1-based), so
              VTK (0-based) = UGRID [1, 0, 3, 4, 2]
     prism:   VTK = UGRID [1, 0, 2, 4, 3, 5] (the same triangles, 0-1-2
              and 3-4-5 with 3 above 0, wound the other way)
     tet, hex: as in VTK
   (NASA refine, src/ref_export.c, VTK_PYRAMID_ORDER and VTK_WEDGE_ORDER;
   meshio, src/meshio/ugrid/_ugrid.py, the pyramid permutation; dvr winds
   faces from the geometry, so only the pyramid's matters for the picture.)
   The file has no field: the scalar is synthesised, a coordinate (x, y,
   z) or the distance of each node from the centroid (the mean) of all
   nodes with finite coordinates.

   Surfaces (DVR_IO_FORMAT_SURFACE, dvr_io_surface_read): a VTK POLYDATA
   file (it starts "# vtk") or an OFF surface. Surfaces get the colour
   0.8, 0.8, 0.8, 1; change grid.color.

   THE PLOT3D FORMATS   >>io-api-plot3d   (below, before dvr_plot3d_kind)

   PARAVIEW PRESETS   >>io-api-preset   (below, before dvr_io_preset_options) */
#ifndef DVR_IO_H
#define DVR_IO_H

#include "../dvr.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- >>io-api-mesh ------------------------------------------------------ */
typedef enum dvr_io_format {
    DVR_IO_FORMAT_NONE = 0,
    DVR_IO_FORMAT_VTK,
    DVR_IO_FORMAT_TET_OFF,
    DVR_IO_FORMAT_OFF,
    DVR_IO_FORMAT_UGRID,
    DVR_IO_FORMAT_SURFACE        /* only asked for: VTK POLYDATA or OFF, by the
                                    first bytes; the mesh says which it was */
} dvr_io_format;

typedef enum dvr_io_ugrid_scalar {
    DVR_IO_UGRID_DISTANCE = 0,   /* from the centroid of all nodes */
    DVR_IO_UGRID_X,
    DVR_IO_UGRID_Y,
    DVR_IO_UGRID_Z
} dvr_io_ugrid_scalar;

typedef struct dvr_io_options {  /* all zero: the defaults */
    dvr_allocator allocator;     /* the mesh's arrays and the reader's scratch
                                    memory; zero: DVR_MALLOC / DVR_FREE */
    const char *array;           /* VTK: the array to render; NULL or "": the
                                    first one-component point array, else cell */
    dvr_io_ugrid_scalar ugrid_scalar;  /* UGRID: the synthesised scalar */
} dvr_io_options;

typedef struct dvr_io_mesh {
    dvr_grid grid;               /* points into the arrays below */
    void *x, *y, *z;             /* points (rectilinear: the axes), of grid.type */
    void *scalar;                /* of grid.type; NULL for a surface */
    void *cells;                 /* UNSTRUCTURED: of grid.index_type */
    unsigned char *cell_types;   /* UNSTRUCTURED: DVR_CELL_* */
    void *triangles;             /* SURFACE: of grid.index_type */
    dvr_io_format format;        /* VTK, TET_OFF, OFF or UGRID: what was read */
    char dataset[32];            /* "UNSTRUCTURED_GRID", ..., "tet OFF", "OFF", "UGRID" */
    char scalar_name[128];       /* the array rendered ("" for a surface) */
    int scalar_from_cells;       /* the file's values were cell data */
    int scalar_components;       /* 1, or the components whose magnitude it is */
    size_t cell_type_counts[4];  /* UNSTRUCTURED: tetra, hexahedron, wedge, pyramid */
    char summary[400];           /* one line describing what was read */
    dvr_allocator allocator;     /* what the arrays were allocated with
                                    (dvr_io_mesh_free uses it) */
} dvr_io_mesh;

/* Parses a whole file of the given format held in memory (size bytes) into
   *out, which need not be initialised. options may be NULL (all defaults);
   DVR_ERROR_INVALID_ARGUMENT for DVR_IO_FORMAT_NONE or an unknown format,
   an allocator with only one of alloc and free, or an unknown
   ugrid_scalar. On failure *out is all zero. */
DVR_API dvr_result dvr_io_parse(const void *data, size_t size, const char *name,
                                dvr_io_format format, const dvr_io_options *options,
                                dvr_io_mesh *out, dvr_error *err);
/* Frees the arrays with the allocator the mesh was made with and zeroes
   *m; NULL, or a mesh already freed (all zero), is allowed. */
DVR_API void dvr_io_mesh_free(dvr_io_mesh *m);

/* One function per format, for the common case; options NULL but for the
   argument each takes. */
DVR_API dvr_result dvr_io_vtk_parse(const void *data, size_t size, const char *name,
                                    const char *array, dvr_io_mesh *out, dvr_error *err);
DVR_API dvr_result dvr_io_tet_off_parse(const void *data, size_t size, const char *name,
                                        dvr_io_mesh *out, dvr_error *err);
DVR_API dvr_result dvr_io_off_parse(const void *data, size_t size, const char *name,
                                    dvr_io_mesh *out, dvr_error *err);
DVR_API dvr_result dvr_io_ugrid_parse(const void *data, size_t size, const char *name,
                                      dvr_io_ugrid_scalar scalar, dvr_io_mesh *out,
                                      dvr_error *err);
/* VTK POLYDATA or OFF, by the first bytes. */
DVR_API dvr_result dvr_io_surface_parse(const void *data, size_t size, const char *name,
                                        dvr_io_mesh *out, dvr_error *err);

#ifndef DVR_NO_STDIO
/* Reads the file at path (the scratch copy with options' allocator) and
   parses it as dvr_io_parse does; the messages start with the path. */
DVR_API dvr_result dvr_io_read(const char *path, dvr_io_format format,
                               const dvr_io_options *options, dvr_io_mesh *out,
                               dvr_error *err);
DVR_API dvr_result dvr_io_vtk_read(const char *path, const char *array, dvr_io_mesh *out,
                                   dvr_error *err);
DVR_API dvr_result dvr_io_tet_off_read(const char *path, dvr_io_mesh *out, dvr_error *err);
DVR_API dvr_result dvr_io_off_read(const char *path, dvr_io_mesh *out, dvr_error *err);
DVR_API dvr_result dvr_io_ugrid_read(const char *path, dvr_io_ugrid_scalar scalar,
                                     dvr_io_mesh *out, dvr_error *err);
DVR_API dvr_result dvr_io_surface_read(const char *path, dvr_io_mesh *out, dvr_error *err);

/* The whole file; *data comes from the default allocator (DVR_MALLOC:
   malloc unless the program defines it; free it with free, or DVR_FREE)
   and is NUL-terminated (the NUL not counted in *size). */
DVR_API dvr_result dvr_io_read_file(const char *path, unsigned char **data, size_t *size,
                                    dvr_error *err);
#endif

/* "x", "y", "z", "distance" -> *out; 0 if the name is none of them. */
DVR_API int dvr_io_ugrid_scalar_from_name(const char *name, dvr_io_ugrid_scalar *out);

/* ---- >>io-api-plot3d ---------------------------------------------------- */
/* Plot3D grid (XYZ), solution (Q) and function files, from memory or from
   a file. Plot3D files say nothing about their own variant, so the reader
   tries every layout the options allow and keeps the one that explains the
   file: byte order; C binary (no record markers), Fortran unformatted with
   4- or 8-byte record markers (subrecords of records over 2 GiB included),
   or ASCII (Fortran list-directed text: commas, r*value repeat counts, D
   exponents); single or multi-grid; 2D or 3D; float or double; IBLANK or
   not (XYZ); plain or OVERFLOW header (Q, Fortran markers only).

   The layout, one bracket per record (a Fortran record between its
   markers; in C binary and ASCII the same values without markers):
       [nblocks]                          multi-grid only
       [ni nj nk of every block]          2D: ni nj; a function file adds
                                          nvar per block; OVERFLOW Q: nq
                                          nqc after all the blocks
       per block:
         XYZ       [x.. y.. z.. [iblank..]]         (2D: no z)
         Q         [fsmach alpha re time]  or OVERFLOW's longer header
                   [fsmach alpha re time gaminf beta tinf igam ...]
                   (reals and one integer), then [q1.. q2.. ... q_nq..]
         function  [f1.. ... f_nvar..]
   Each array holds ni*nj*nk values, i fastest.

   A layout fits when it uses the file exactly, or up to trailing bytes that
   are all zero (reported in format.trailing_zero_bytes; the classic blunt
   fin Q file has 484). An exact fit beats a zero-padded one. If nothing
   fits, the error names the layout that came closest and what it found; if
   two layouts fit, the error lists both and the option that would choose.
   2D files are recognised and refused (DVR_ERROR_UNSUPPORTED). Integers
   (dimensions, counts, IBLANK) are 4 bytes in every binary variant; in
   ASCII they must be written without '.' or exponent, which is also how
   IBLANK is told from coordinates there. The whole-block layout is read;
   PLOT3D's /PLANES layout is not. Two layouts rarely fit one file, but it
   happens: a truncated Fortran file can be a valid, tiny C-binary file,
   for instance, and is then read as one.

   The reader checks every header value against the size of the file
   before it allocates anything, so memory stays proportional to the file
   (ASCII: at most 64 values per byte of text, for r*value repeats). Errors:
   DVR_ERROR_FORMAT (the bytes fit no layout, however absurd the header:
   negative or zero dimensions, sizes past 64 bits, block counts larger
   than the file), DVR_ERROR_UNSUPPORTED (2D), DVR_ERROR_LIMIT (ASCII
   repeat counts past the cap above, or a file larger than memory can
   address), DVR_ERROR_IO, DVR_ERROR_OUT_OF_MEMORY,
   DVR_ERROR_INVALID_ARGUMENT. Messages number blocks from 1. */
typedef enum dvr_plot3d_kind {
    DVR_PLOT3D_XYZ = 0,          /* grid: coordinates, optional IBLANK */
    DVR_PLOT3D_Q,                /* solution: free-stream values, q1..q5 (..nq) */
    DVR_PLOT3D_FUNCTION          /* function: nvar arbitrary scalars per point */
} dvr_plot3d_kind;

/* Values of the dvr_plot3d_options fields (0 always means "detect"). */
enum {
    DVR_P3D_DETECT = 0,
    /* byte_order */
    DVR_P3D_LITTLE_ENDIAN = 1,
    DVR_P3D_BIG_ENDIAN = 2,
    /* encoding (also dvr_plot3d_format.encoding) */
    DVR_P3D_C_BINARY = 1,        /* raw values, no markers (C fwrite, Fortran stream) */
    DVR_P3D_FORTRAN4 = 2,        /* Fortran unformatted sequential, 4-byte markers */
    DVR_P3D_FORTRAN8 = 3,        /* the same with 8-byte markers (old gfortran) */
    DVR_P3D_ASCII = 4,           /* Fortran list-directed text */
    /* multi_grid, iblank, overflow */
    DVR_P3D_NO = 1,
    DVR_P3D_YES = 2
};

typedef struct dvr_plot3d_options {  /* all zero: detect everything */
    int byte_order;      /* DVR_P3D_DETECT, _LITTLE_ENDIAN, _BIG_ENDIAN; ignored for ASCII */
    int encoding;        /* DVR_P3D_DETECT or DVR_P3D_C_BINARY .. DVR_P3D_ASCII.
                            Detect: a file of text characters only is ASCII,
                            any other file binary. */
    int multi_grid;      /* DVR_P3D_DETECT, _NO (no block count), _YES */
    int dimensions;      /* 0 detect, 2 or 3 (2D files are refused anyway) */
    int precision;       /* 0 detect, 4 float, 8 double. ASCII: the type of the
                            arrays, 8 (double) when 0. */
    int iblank;          /* DVR_P3D_DETECT, _NO, _YES; XYZ only, else ignored */
    int overflow;        /* DVR_P3D_DETECT, _NO, _YES; Q only, else ignored.
                            OVERFLOW needs Fortran record markers. */
    dvr_allocator allocator;  /* everything the reader allocates (the result,
                                 and the file's bytes in dvr_plot3d_read);
                                 zero: DVR_MALLOC / DVR_FREE */
} dvr_plot3d_options;

typedef struct dvr_plot3d_format {   /* what was detected (or forced) */
    int encoding;        /* DVR_P3D_C_BINARY, _FORTRAN4, _FORTRAN8 or _ASCII */
    int big_endian;      /* 1 big-endian, 0 little-endian (0 for ASCII) */
    int multi_grid;      /* 1: the file starts with a block count */
    int precision;       /* bytes per real in the file, 4 or 8; ASCII: of the arrays */
    int has_iblank;      /* XYZ: 1 if an IBLANK array follows each block's coordinates */
    int overflow;        /* Q: 1 if the file has OVERFLOW headers (nq, nqc, long
                            per-block header) */
    size_t trailing_zero_bytes;  /* zero bytes after the data (binary only) */
} dvr_plot3d_format;

/* One block (grid). Arrays hold point_count values each, i fastest, then j,
   then k (Fortran order, as in the file), of type `type`; every array is a
   separate allocation owned by the dvr_plot3d. Fields of the other kinds
   are zero / NULL. */
typedef struct dvr_plot3d_block {
    int ni, nj, nk;      /* points per direction, each >= 1 */
    size_t point_count;  /* ni*nj*nk */
    dvr_type type;       /* of x, y, z, q, f: the file's precision (ASCII:
                            options.precision, double by default) */
    /* XYZ */
    void *x, *y, *z;     /* coordinates */
    int *iblank;         /* as read (1 field, 0 hole, < 0 fringe, 2 wall...),
                            or NULL if the file has none */
    /* Q */
    double fsmach, alpha, re, time;  /* the free-stream values of this block */
    double gamma;        /* OVERFLOW GAMINF if the file gives one > 1, else 0
                            (unknown) */
    int nq;              /* variables per point: 5 (OVERFLOW: the file's nq;
                            q6, if present, is gamma per point) */
    int nqc;             /* OVERFLOW species count, else 0 */
    void *q;             /* nq arrays of point_count values, one after another:
                            rho, rho*u, rho*v, rho*w, e0 (stagnation energy
                            per unit volume), then the OVERFLOW extras */
    /* FUNCTION */
    int nvar;            /* variables per point */
    void *f;             /* nvar arrays of point_count values, one after another */
} dvr_plot3d_block;

typedef struct dvr_plot3d {
    dvr_plot3d_kind kind;
    int block_count;     /* >= 1 */
    dvr_plot3d_block *blocks;
    dvr_plot3d_format format;
    dvr_allocator allocator;   /* what it was allocated with (dvr_plot3d_free uses it) */
    /* dvr_plot3d_read's mapping of the file, which arrays may point into (NULL: none;
       dvr_plot3d_free unmaps it) */
    void *mapping;
    size_t mapping_size;
    int mapping_owned;
} dvr_plot3d;

/* Parses a whole Plot3D file held in memory (size bytes). options may be
   NULL (detect everything). On success *out is a new dvr_plot3d (free it
   with dvr_plot3d_free); on failure *out is NULL. The data is not kept. */
DVR_API dvr_result dvr_plot3d_parse(const void *data, size_t size, dvr_plot3d_kind kind,
                                    const dvr_plot3d_options *options, dvr_plot3d **out,
                                    dvr_error *err);
#ifndef DVR_NO_STDIO
/* Reads the file at path into memory and parses it (messages start with
   the path). DVR_ERROR_IO if it cannot be opened or read. With the default
   allocator on a POSIX system the file is mapped (copy on write) rather than
   read, and the arrays of a binary file in this machine's byte order point
   into the mapping, aligned as their type needs: nothing is copied, and the
   file's pages are the arrays (DVR_IO_NO_MMAP turns this off). */
DVR_API dvr_result dvr_plot3d_read(const char *path, dvr_plot3d_kind kind,
                                   const dvr_plot3d_options *options, dvr_plot3d **out,
                                   dvr_error *err);
#endif
/* Frees everything; NULL is allowed. */
DVR_API void dvr_plot3d_free(dvr_plot3d *p);

/* Checks that a Q or function file belongs to a grid: same block count, and
   the same ni, nj, nk in every block. DVR_ERROR_FORMAT names the first
   block that differs. */
DVR_API dvr_result dvr_plot3d_match(const dvr_plot3d *grid, const dvr_plot3d *data,
                                    dvr_error *err);

/* Block `block` (0-based) of an XYZ file as a dvr grid, ready for
   dvr_scene_desc.grids: *out becomes a DVR_GRID_CURVILINEAR grid of the
   block's type and ni, nj, nk, whose x, y, z and iblank (NULL when the
   file has none) point into xyz's arrays, and whose scalar is `scalar`:
   point_count values of scalar_type, which must be the block's type (one
   type per grid; dvr_plot3d_derive writes any function in it, and a
   coordinate array of the block serves as it is). Nothing is copied: xyz
   and scalar must outlive every scene made from the grid. Refused with
   DVR_ERROR_INVALID_ARGUMENT: xyz, scalar or out NULL, a Q or function
   file, a block out of range, a scalar_type other than the block's; with
   DVR_ERROR_UNSUPPORTED: a block with fewer than 2 points along i, j or k
   (a volume needs at least 2 each way). On failure *out is all zero. */
DVR_API dvr_result dvr_plot3d_grid(const dvr_plot3d *xyz, int block, const void *scalar,
                                   dvr_type scalar_type, dvr_grid *out, dvr_error *err);

/* Scalars derived from a Q block, with VTK's conventions: gas constant
   R = 1, free-stream density rho_inf = 1 and speed of sound c_inf = 1, so
   the free-stream pressure p_inf = 1/gamma_inf and cv = 1/(g-1).
   With rho = q1 (0 replaced by 1, as VTK does), u = (q2, q3, q4)/rho,
   V2 = |u|^2, e0 = q5, g = gamma:
     p = (g-1)*(e0 - rho*V2/2). Where a formula takes the square root or the
   logarithm of p (sound speed, Mach, entropy), p is first clamped to at
   least 1e-30, so a negative pressure (a bad solution, or the combustor,
   whose e0 is 0) gives a finite extreme instead of NaN. The other formulas
   use p as it is. A negative density (non-physical) gives NaN in those
   three, which a scene treats as a hole. */
typedef enum dvr_plot3d_function {
    DVR_P3D_DENSITY = 0,          /* q1 as read */
    DVR_P3D_PRESSURE,             /* p */
    DVR_P3D_TEMPERATURE,          /* p/(rho R) */
    DVR_P3D_MACH,                 /* sqrt(V2) / sqrt(g p / rho) */
    DVR_P3D_VELOCITY_MAGNITUDE,   /* sqrt(V2) */
    DVR_P3D_ENTROPY,              /* cv ln((p/p_inf) / rho^g) */
    DVR_P3D_STAGNATION_ENERGY,    /* q5 as read */
    DVR_P3D_ENTHALPY,             /* g (e0/rho - V2/2) */
    DVR_P3D_SOUND_SPEED,          /* sqrt(g p / rho) */
    DVR_P3D_KINETIC_ENERGY,       /* V2/2 (per unit mass) */
    DVR_P3D_PRESSURE_COEFFICIENT, /* (p - 1/gamma_inf) / (fsmach^2/2); needs fsmach != 0 */
    DVR_P3D_FUNCTION_COUNT
} dvr_plot3d_function;

/* "density", "pressure", "temperature", "mach", "velocity", "entropy",
   "energy", "enthalpy", "soundspeed", "kinetic", "cp"; NULL if out of range. */
DVR_API const char *dvr_plot3d_function_name(dvr_plot3d_function f);
/* The inverse, ignoring case; VTK's array names ("MachNumber",
   "VelocityMagnitude", "StagnationEnergy", ...) are accepted too.
   DVR_ERROR_INVALID_ARGUMENT lists the names. */
DVR_API dvr_result dvr_plot3d_function_from_name(const char *name, dvr_plot3d_function *out,
                                                 dvr_error *err);

/* Writes point_count values of function f for block `block` (0-based) of a
   Q file into out, as out_type. gamma: > 1 is used for g and gamma_inf
   everywhere; 0 means: gamma_inf = the block's GAMINF if the file gave
   one, else 1.4, and g = q6 per point when an OVERFLOW file has it (and
   it is > 1), else gamma_inf. */
DVR_API dvr_result dvr_plot3d_derive(const dvr_plot3d *q, int block, dvr_plot3d_function f,
                                     double gamma, dvr_type out_type, void *out,
                                     dvr_error *err);

/* ---- >>io-api-png ------------------------------------------------------- */
/* A PNG of width x height pixels of `channels` 8-bit values (3: RGB, 4: RGBA), rows top first,
   packed, into *out (malloc'd, *size bytes; free it with free()). Every row is filtered with
   Paeth; the rows are cut into `threads` runs (1 or less: one) deflated at once, each with the
   fixed Huffman codes and matches within its run (RFC 1951), joined by empty stored blocks, in
   one zlib stream (RFC 1950) in one IDAT chunk. */
DVR_API dvr_result dvr_io_png_encode(const unsigned char *pixels, int width, int height, int channels,
                                     int threads, unsigned char **out, size_t *size, dvr_error *err);

/* ---- >>io-api-preset ---------------------------------------------------- */
/* ParaView colour-map presets (the JSON that ParaView's "Export" of a colour map writes, and the
   presets it ships) as a dvr transfer function.

   The file is one JSON object or an array of them; from an array the reader takes the first,
   or the one whose "Name" equals options.name. The JSON reader is strict (RFC 8259: no comments,
   no trailing commas, no single quotes, nothing after the value) with one addition: the words
   NaN, Infinity and -Infinity, which some JSON writers emit for non-finite numbers, are read so
   that the error can say which number it was. Keys read (any other is ignored, "NanColor"
   included: dvr skips non-finite values instead of colouring them):
     "RGBPoints"   x, r, g, b quadruples, x non-decreasing (a repeated x is a step), r, g, b in
                   0..1. Required; a categorical preset ("IndexedColors" only) is refused
                   (DVR_ERROR_UNSUPPORTED).
     "ColorSpace"  how the colour is interpolated between two points, as vtkColorTransferFunction
                   does (VTK, Rendering/Core/vtkColorTransferFunction.cxx, GetTable): "RGB"
                   (linear in r, g, b), "HSV" (linear in hue, saturation, value; with "HSVWrap"
                   true the hue goes the short way round the circle, otherwise not: ParaView
                   applies a preset without "HSVWrap" as HSVWrap 0), "Lab" or "CIELAB" (linear
                   in CIE L*a*b*, with vtkMath's sRGB and D65 white 0.9505, 1, 1.089),
                   "Diverging" (Moreland's Msh interpolation, a white of M = max(88, M1, M2)
                   put between two saturated colours more than 0.33 pi apart in hue), "Step"
                   (each point's colour from the previous point's value on: x in (x[i-1], x[i]]
                   has colour i). "Lab/CIEDE2000" is read as "Lab" (ParaView's path of even
                   CIEDE2000 steps is not reproduced). Any case; missing: "RGB". Any other
                   name is an error that lists these.
     "Points"      the opacity function: x, a, midpoint, sharpness quadruples (a, midpoint and
                   sharpness in 0..1, x non-decreasing), interpolated as vtkPiecewiseFunction
                   does (VTK, Common/DataModel/vtkPiecewiseFunction.cxx, GetTable): on the
                   segment from point i to i+1, with t in 0..1 across it and m, h point i's
                   midpoint (kept within 1e-5 .. 1 - 1e-5) and sharpness, t is first bent
                   so that the midpoint lands half way: u = t/(2m) below m, else
                   1/2 + (t - m)/(2(1 - m)); then sharpness > 0.99 gives a step at u = 1/2,
                   sharpness < 0.01 the line a1 + u (a2 - a1); in between u is pushed
                   towards the ends, u' = (2u)^p / 2 below 1/2 and 1 - (2 - 2u)^p / 2 above,
                   p = 1 + 10h, and the opacity is the cubic Hermite curve from a1 to a2 whose
                   end slopes are both (1 - h)(a2 - a1), clamped to [min, max] of a1, a2.
                   Without "Points": opacity 0 at the first colour point's value, rising
                   linearly to 1 at the last (after the rescaling below).
     "UseLogScale" true is refused (DVR_ERROR_UNSUPPORTED); "HSVWrap" true/false or a number.

   Rescaling: with options.range lo < hi the preset is applied as ParaView applies one by
   default (vtkSMTransferFunctionProxy::ApplyPreset with rescale on: each array's first..last x
   is mapped linearly onto the current range, the colour and the opacity arrays each from its
   own span; a span of zero lands on the middle of the range). Range 0, 0: the values as the
   file gives them.

   Opacity to extinction: ParaView's opacity a is per "scalar opacity unit distance" U: a
   segment of length L has alpha = 1 - (1 - a)^(L/U), which is dvr's extinction
   tau = -ln(1 - a)/U. The opacity is first clamped to at most DVR_IO_PRESET_MAX_OPACITY
   (an opacity of 1 would be an infinite tau): tau <= ln(10^6)/U, about 13.8/U.
   dvr_io_preset_unit gives ParaView's own default U for a scene.

   Accuracy: the curves above are not linear in x (every colour space but RGB and Step, the
   midpoint and sharpness, and -ln(1 - a) itself), so they are resampled. Between consecutive
   breaks (every point of both arrays, every opacity midpoint, every Diverging segment's
   middle) the segment is bisected until the linear interpolation of its ends is within
   tolerance/2 of the exact curve at 7 evenly spaced points inside it; steps (repeated values,
   sharpness > 0.99, Step) stay exact steps. The result is within the tolerance (options, 0:
   DVR_IO_PRESET_TOLERANCE = 1e-3) of the exact curves: |r, g, b - exact| <= tolerance and
   |tau - exact| <= tolerance * (exact + 1/U) (relative where tau is large, 1e-3 of opacity
   per unit distance where it is small). tests/test_presets.c checks this on 20000 values.

   Errors: DVR_ERROR_FORMAT with "<name>: line L, column C: ..." naming what is wrong: bad JSON
   (and what was expected), a missing "RGBPoints", an array of the wrong length (not a
   multiple of 4, or empty), a value that is not a number, NaN or infinite, a decreasing x,
   a colour, opacity, midpoint or sharpness outside 0..1, an unknown "ColorSpace";
   DVR_ERROR_UNSUPPORTED (above); DVR_ERROR_LIMIT (JSON nested deeper than 256, a number of
   more than 511 characters, more than DVR_IO_PRESET_MAX_POINTS points);
   DVR_ERROR_INVALID_ARGUMENT (bad options, or no preset of options.name: the message lists
   the names there); DVR_ERROR_IO; DVR_ERROR_OUT_OF_MEMORY. */
#define DVR_IO_PRESET_TOLERANCE 1e-3
#define DVR_IO_PRESET_MAX_OPACITY (1.0 - 1e-6)
#define DVR_IO_PRESET_MAX_POINTS 1000000

typedef struct dvr_io_preset_options {   /* all zero: the defaults */
    dvr_allocator allocator;     /* the result and the scratch memory; zero: DVR_MALLOC, DVR_FREE */
    const char *name;            /* in an array: the preset of this "Name"; NULL or "": the first */
    double opacity_unit;         /* U > 0 in world units; 0: 1 (VTK's default) */
    double range[2];             /* lo < hi: rescale onto it; 0, 0: keep the file's values */
    double tolerance;            /* > 0; 0: DVR_IO_PRESET_TOLERANCE */
} dvr_io_preset_options;

typedef struct dvr_io_preset {
    dvr_tf_point *points;        /* point_count points, ready for dvr_transfer_function */
    size_t point_count;
    char name[128];              /* the preset's "Name" ("" if it has none) */
    char color_space[16];        /* as interpreted: "RGB", "HSV", "Lab", "Diverging", "Step" */
    int hsv_wrap;                /* HSV: the hue took the short way */
    int has_opacity;             /* 1: from "Points"; 0: the default ramp */
    size_t index;                /* which preset of an array (0 for an object) */
    double opacity_unit;         /* U used */
    size_t color_count, opacity_count;   /* points of "RGBPoints" and "Points" in the file */
    dvr_allocator allocator;     /* what points was allocated with */
} dvr_io_preset;

/* Parses a preset held in memory (size bytes; name is what the messages call it) into *out,
   which need not be initialised; options may be NULL. On failure *out is all zero. */
DVR_API dvr_result dvr_io_preset_parse(const void *data, size_t size, const char *name,
                                       const dvr_io_preset_options *options,
                                       dvr_io_preset *out, dvr_error *err);
#ifndef DVR_NO_STDIO
/* The same from the file at path (the messages start with the path). */
DVR_API dvr_result dvr_io_preset_read(const char *path, const dvr_io_preset_options *options,
                                      dvr_io_preset *out, dvr_error *err);
#endif
/* Frees the points and zeroes *p; NULL or an all-zero preset is allowed. */
DVR_API void dvr_io_preset_free(dvr_io_preset *p);

/* ParaView's default scalar opacity unit distance for a scene: the diagonal of its bounding
   box over the cube root of its cell count (the diagonal alone without cells; 1 without
   bounds or for a box of no size). This is the rule of ParaView's vtkSMBoundsDomain in its
   approximate_cell_length mode (Remoting/ServerManager/vtkSMBoundsDomain.cxx,
   SetDefaultValues), the domain from which ParaView's volume representation takes its
   ScalarOpacityUnitDistance; dvr's info.cell_count stands for ParaView's number of cells. */
DVR_API double dvr_io_preset_unit(const dvr_scene_info *info);

#ifdef __cplusplus
}
#endif
#endif /* DVR_IO_H */

/* ======================================================================== */
/*                              IMPLEMENTATION                              */
/* ======================================================================== */
#if defined(DVR_IMPLEMENTATION) && !defined(DVR_IO__IMPLEMENTED)
#define DVR_IO__IMPLEMENTED
/* dvr.h's implementation comes first (nothing happens if it is compiled
   already): the readers use its helpers dvr__fail, dvr__ok, dvr__alloc,
   dvr__alloc_array, dvr__free, dvr__mul_size, dvr__read_real, and DVR_DEF. */
#include "../dvr.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* dvr_plot3d_read maps files where it can (a POSIX system, not DVR_NO_STDIO or DVR_IO_NO_MMAP). */
#if !defined(DVR_IO_NO_MMAP) && !defined(DVR_NO_STDIO) && defined(_POSIX_C_SOURCE) \
    && _POSIX_C_SOURCE >= 200112L && (defined(__unix__) || defined(__APPLE__))
#define DVR_IO__MMAP 1
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#else
#define DVR_IO__MMAP 0
#endif

/* ---- >>io-impl-common --------------------------------------------------- */
/* dst = src, cut to cap - 1 characters. */
static void dvr_io__copy_name(char *dst, size_t cap, const char *src)
{
    size_t n = strlen(src);
    if (n >= cap) n = cap - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

/* ASCII only: the readers never follow the locale. */
static int dvr_io__lower(int ch) { return ch >= 'A' && ch <= 'Z' ? ch - 'A' + 'a' : ch; }

static int dvr_io__is_space(int ch)
{
    return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\f' || ch == '\v';
}

/* s[0..n) equals the string word, ignoring ASCII case. */
static int dvr_io__same_nocase(const char *s, size_t n, const char *word)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!word[i] || dvr_io__lower((unsigned char)s[i]) != dvr_io__lower((unsigned char)word[i]))
            return 0;
    return word[n] == '\0';
}

/* An allocator sets both functions or neither. */
static dvr_result dvr_io__check_allocator(const dvr_allocator *a, const char *what,
                                          dvr_error *err)
{
    if (!a->alloc == !a->free) return DVR_OK;
    return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "%s: set both alloc and free, or neither",
                     what);
}

/* nan, inf and infinity (any case, an optional sign, nan with an optional
   "(letters, digits, _)"): what strtod reads beyond decimal numbers,
   hexadecimal aside. 1 and *out set if s is one of them. */
static int dvr_io__nonfinite(const char *s, double *out)
{
    int neg = *s == '-';
    size_t n, i;
    if (*s == '+' || *s == '-') s++;
    n = strlen(s);
    if (dvr_io__same_nocase(s, n, "inf") || dvr_io__same_nocase(s, n, "infinity")) {
        *out = neg ? -HUGE_VAL : HUGE_VAL;
        return 1;
    }
    if (n < 3 || !dvr_io__same_nocase(s, 3, "nan")) return 0;
    if (n > 3) {                 /* nan(n-char-sequence) */
        if (s[3] != '(' || s[n - 1] != ')') return 0;
        for (i = 4; i + 1 < n; i++)
            if (!((s[i] >= '0' && s[i] <= '9') || (dvr_io__lower((unsigned char)s[i]) >= 'a'
                                                   && dvr_io__lower((unsigned char)s[i]) <= 'z')
                  || s[i] == '_'))
                return 0;
    }
    *out = neg ? -NAN : NAN;
    return 1;
}

#ifndef DVR_NO_STDIO
/* The whole file at path in one allocation of a (NUL-terminated, the NUL
   not counted in *size). A regular file is read into a buffer of its
   size; anything else (a pipe) into one that doubles as it fills. */
static dvr_result dvr_io__read_whole(const char *path, const dvr_allocator *a,
                                     unsigned char **data, size_t *size, dvr_error *err)
{
    unsigned char *buf;
    size_t used = 0, cap = (size_t)1 << 16;
    long length = -1;
    FILE *fp;
    *data = NULL;
    *size = 0;
    if (!path) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "no file name given");
    fp = fopen(path, "rb");
    if (!fp) return dvr__fail(err, DVR_ERROR_IO, "%s: cannot open: %s", path, strerror(errno));
    if (fseek(fp, 0, SEEK_END) == 0) {
        length = ftell(fp);
        if (fseek(fp, 0, SEEK_SET) != 0) length = -2;
    }
    if (length == -2 || (length >= 0 && (unsigned long)length >= (size_t)-1 / 2)) {
        fclose(fp);
        return length == -2 ? dvr__fail(err, DVR_ERROR_IO, "%s: cannot read: %s", path,
                                        strerror(errno))
                            : dvr__fail(err, DVR_ERROR_LIMIT, "%s: larger than memory can "
                                        "address", path);
    }
    if (length >= 0) cap = (size_t)length + 1;
    buf = (unsigned char *)dvr__alloc(a, cap);
    for (;;) {
        unsigned char *grown;
        int ch;
        if (!buf) {
            fclose(fp);
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "%s: out of memory reading %zu bytes",
                             path, cap);
        }
        used += fread(buf + used, 1, cap - 1 - used, fp);
        if (used + 1 < cap || (ch = fgetc(fp)) == EOF) break;   /* the end, or an error */
        if (cap > (size_t)-1 / 4) {
            dvr__free(a, buf);
            fclose(fp);
            return dvr__fail(err, DVR_ERROR_LIMIT, "%s: larger than memory can address", path);
        }
        grown = (unsigned char *)dvr__alloc(a, 2 * cap);
        if (grown) {
            memcpy(grown, buf, used);
            grown[used++] = (unsigned char)ch;
        }
        dvr__free(a, buf);
        buf = grown;
        cap *= 2;
    }
    if (ferror(fp)) {
        int e = errno;
        dvr__free(a, buf);
        fclose(fp);
        return dvr__fail(err, DVR_ERROR_IO, "%s: cannot read: %s", path,
                         e ? strerror(e) : "read error");
    }
    fclose(fp);
    buf[used] = '\0';
    *data = buf;
    *size = used;
    return DVR_OK;
}

DVR_DEF dvr_result dvr_io_read_file(const char *path, unsigned char **data, size_t *size,
                                    dvr_error *err)
{
    static const dvr_allocator none = { NULL, NULL, NULL };
    return dvr_io__read_whole(path, &none, data, size, err);
}
#endif

/* ---- >>io-impl-text: the cursor, tokens, numbers, places ----------------- */
typedef struct dvr_io__cur {
    const unsigned char *p;
    size_t n, pos;
    size_t line;                 /* line of pos, from 1 */
    int binary_seen;             /* binary data passed: places are byte offsets */
    int hash_comments;           /* '#' to the end of the line is a comment */
    const char *name;
    dvr_error *err;
    const dvr_allocator *alloc;  /* the caller's, for everything the reader allocates */
    const unsigned char *tok;    /* the last token (NULL: end of file) */
    size_t tok_len, tok_pos, tok_line;
} dvr_io__cur;

static void dvr_io__cur_init(dvr_io__cur *c, const void *data, size_t size, const char *name,
                             const dvr_allocator *alloc, dvr_error *err)
{
    memset(c, 0, sizeof *c);
    c->p = (const unsigned char *)data;
    c->n = data ? size : 0;
    c->line = 1;
    c->name = name ? name : "(memory)";
    c->err = err;
    c->alloc = alloc;
}

/* "line 12" or "byte offset 3456" for a place in the data. */
static void dvr_io__place(const dvr_io__cur *c, size_t pos, size_t line, char *buf, size_t cap)
{
    if (c->binary_seen) snprintf(buf, cap, "byte offset %zu", pos);
    else snprintf(buf, cap, "line %zu", line);
}

/* The last token, quoted and escaped, or "end of file". */
static void dvr_io__found(const dvr_io__cur *c, char *buf, size_t cap)
{
    size_t i, o = 0, len;
    if (!c->tok) {
        snprintf(buf, cap, "end of file (truncated?)");
        return;
    }
    len = c->tok_len;
    buf[o++] = '\'';
    for (i = 0; i < len && o + 8 < cap; i++) {
        unsigned char ch = c->tok[i];
        if (i == 40) {
            memcpy(buf + o, "...", 3);
            o += 3;
            break;
        }
        if (ch >= 0x20 && ch < 0x7f && ch != '\'') buf[o++] = (char)ch;
        else o += (size_t)snprintf(buf + o, cap - o, "\\x%02x", ch);
    }
    buf[o++] = '\'';
    buf[o] = '\0';
}

/* Fails at the last token's place: "<name>: line N: <message>". */
static dvr_result dvr_io__err_tok(dvr_io__cur *c, dvr_result code, const char *fmt, ...)
{
    char place[64], msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (c->tok) dvr_io__place(c, c->tok_pos, c->tok_line, place, sizeof place);
    else dvr_io__place(c, c->n, c->line, place, sizeof place);
    return dvr__fail(c->err, code, "%s: %s: %s", c->name, place, msg);
}

/* Fails at the cursor's place. */
static dvr_result dvr_io__err_here(dvr_io__cur *c, dvr_result code, const char *fmt, ...)
{
    char place[64], msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    dvr_io__place(c, c->pos, c->line, place, sizeof place);
    return dvr__fail(c->err, code, "%s: %s: %s", c->name, place, msg);
}

/* Fails without a place (whole-file facts). */
static dvr_result dvr_io__err_file(dvr_io__cur *c, dvr_result code, const char *fmt, ...)
{
    char msg[440];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return dvr__fail(c->err, code, "%s: %s", c->name, msg);
}

static void dvr_io__skip_space(dvr_io__cur *c)
{
    while (c->pos < c->n) {
        unsigned char ch = c->p[c->pos];
        if (ch == '\n') {
            c->line++;
            c->pos++;
        } else if (dvr_io__is_space(ch)) {
            c->pos++;
        } else if (ch == '#' && c->hash_comments) {
            while (c->pos < c->n && c->p[c->pos] != '\n') c->pos++;
        } else {
            break;
        }
    }
}

/* The next token: 1, or 0 at the end of the data (c->tok = NULL). */
static int dvr_io__next(dvr_io__cur *c)
{
    size_t start;
    dvr_io__skip_space(c);
    if (c->pos >= c->n) {
        c->tok = NULL;
        c->tok_len = 0;
        c->tok_pos = c->n;
        c->tok_line = c->line;
        return 0;
    }
    start = c->pos;
    while (c->pos < c->n && !dvr_io__is_space(c->p[c->pos])
           && !(c->hash_comments && c->p[c->pos] == '#'))
        c->pos++;
    c->tok = c->p + start;
    c->tok_len = c->pos - start;
    c->tok_pos = start;
    c->tok_line = c->line;
    return 1;
}

/* Past the end of the current line (its '\n' included). */
static void dvr_io__skip_line(dvr_io__cur *c)
{
    while (c->pos < c->n && c->p[c->pos] != '\n') c->pos++;
    if (c->pos < c->n) {
        c->pos++;
        c->line++;
    }
}

/* 1 if the rest of the current line holds only blanks. */
static int dvr_io__line_blank_rest(const dvr_io__cur *c)
{
    size_t i;
    for (i = c->pos; i < c->n && c->p[i] != '\n'; i++)
        if (!dvr_io__is_space(c->p[i])) return 0;
    return 1;
}

/* The token equals word, ignoring ASCII case. */
static int dvr_io__tok_is(const dvr_io__cur *c, const char *word)
{
    return c->tok && dvr_io__same_nocase((const char *)c->tok, c->tok_len, word);
}

/* The token as a C string in buf (0 if it does not fit). */
static int dvr_io__tok_str(const dvr_io__cur *c, char *buf, size_t cap)
{
    if (!c->tok || c->tok_len >= cap) return 0;
    memcpy(buf, c->tok, c->tok_len);
    buf[c->tok_len] = '\0';
    return 1;
}

/* The token as a decimal integer. */
static int dvr_io__tok_int(const dvr_io__cur *c, long long *out)
{
    char buf[32], *end;
    long long v;
    if (!dvr_io__tok_str(c, buf, sizeof buf)) return 0;
    if (!((buf[0] >= '0' && buf[0] <= '9') || ((buf[0] == '-' || buf[0] == '+')
                                                && buf[1] >= '0' && buf[1] <= '9')))
        return 0;
    errno = 0;
    v = strtoll(buf, &end, 10);
    if (*end != '\0' || errno == ERANGE) return 0;
    *out = v;
    return 1;
}

/* The token as a real: a decimal number, read the same in every locale
   (dvr_parse_number), or nan or inf. */
static int dvr_io__tok_real(const dvr_io__cur *c, double *out)
{
    char buf[96];
    const char *end;
    if (!dvr_io__tok_str(c, buf, sizeof buf)) return 0;
    *out = dvr_parse_number(buf, &end);
    if (end != buf) return *end == '\0';
    return dvr_io__nonfinite(buf, out);
}

/* Reads an integer in [lo, hi]. The message says "expected <what> ..." with
   what formatted from fmt (only when it fails). */
static dvr_result dvr_io__intf(dvr_io__cur *c, long long lo, long long hi, long long *out,
                               const char *fmt, ...)
{
    char found[160], what[200];
    long long v = 0;
    int got = dvr_io__next(c) && dvr_io__tok_int(c, &v);
    va_list ap;
    *out = 0;
    if (got && v >= lo && v <= hi) {
        *out = v;
        return DVR_OK;
    }
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    dvr_io__found(c, found, sizeof found);
    if (got)
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected %s in %lld .. %lld, found %s",
                               what, lo, hi, found);
    return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected %s (an integer), found %s", what,
                           found);
}

/* Reads a real number (nan, inf included). */
static dvr_result dvr_io__realf(dvr_io__cur *c, double *out, const char *fmt, ...)
{
    char found[160], what[200];
    va_list ap;
    *out = 0;
    if (dvr_io__next(c) && dvr_io__tok_real(c, out)) return DVR_OK;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    dvr_io__found(c, found, sizeof found);
    return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected %s (a number), found %s", what, found);
}

/* Expects the keyword word (any case). */
static dvr_result dvr_io__keyword(dvr_io__cur *c, const char *word, const char *context)
{
    char found[160];
    if (dvr_io__next(c) && dvr_io__tok_is(c, word)) return DVR_OK;
    dvr_io__found(c, found, sizeof found);
    return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected %s%s, found %s", word, context, found);
}

/* The text still to come could hold `count` values of at least 1 character
   and a separator each (the last one without). */
static int dvr_io__text_fits(const dvr_io__cur *c, size_t count)
{
    size_t left = c->n - c->pos;
    return count <= left / 2 + 1 && (count == 0 || left > 0);
}

/* Counts a, b multiplied, or a message. */
static dvr_result dvr_io__count_mul(dvr_io__cur *c, size_t a, size_t b, size_t *out,
                                    const char *what)
{
    *out = 0;
    if (dvr__mul_size(a, b, out)) return DVR_OK;
    return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s: %zu x %zu values is more than memory can "
                           "address", what, a, b);
}

static dvr_result dvr_io__oom(dvr_io__cur *c, const char *what, size_t n, size_t elem)
{
    return dvr_io__err_file(c, DVR_ERROR_OUT_OF_MEMORY, "out of memory for %s (%zu x %zu bytes)",
                            what, n, elem);
}


/* ---- >>io-impl-mesh-build: the arrays and grids of a mesh ---------------- */
static void dvr_io__idx_set(void *a, int is64, size_t i, long long v)
{
    if (is64) ((int64_t *)a)[i] = (int64_t)v;
    else ((int32_t *)a)[i] = (int32_t)v;
}

/* Index arrays are 64-bit only when 32 bits cannot hold every point index. */
static int dvr_io__index_is64(size_t points) { return points > INT32_MAX; }

/* n values (stride apart in src) as float or double, in a new array. */
static void *dvr_io__reals(const dvr_io__cur *c, const double *src, size_t n, size_t stride,
                           int dbl)
{
    void *a = dvr__alloc_array(c->alloc, n, dbl ? sizeof(double) : sizeof(float));
    size_t i;
    if (!a) return NULL;
    if (dbl)
        for (i = 0; i < n; i++) ((double *)a)[i] = src[i * stride];
    else
        for (i = 0; i < n; i++) ((float *)a)[i] = (float)src[i * stride];
    return a;
}

/* Arrays of n doubles for the points of a text format (and their scalar,
   if with_scalar), into m; 0 if one could not be allocated. */
static int dvr_io__alloc_points(const dvr_io__cur *c, dvr_io_mesh *m, size_t n, int with_scalar)
{
    m->x = dvr__alloc_array(c->alloc, n, sizeof(double));
    m->y = dvr__alloc_array(c->alloc, n, sizeof(double));
    m->z = dvr__alloc_array(c->alloc, n, sizeof(double));
    if (with_scalar) m->scalar = dvr__alloc_array(c->alloc, n, sizeof(double));
    return m->x && m->y && m->z && (!with_scalar || m->scalar);
}

/* point_count limits of dvr (3 .. 2^32-2) and cell limits, as messages. */
static dvr_result dvr_io__check_sizes(dvr_io__cur *c, size_t points, size_t cells,
                                      const char *pname, const char *cname)
{
    if (points < 3)
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "%zu %s: a grid needs at least 3 (4 for a "
                                "volume)", points, pname);
    if (points >= UINT32_MAX)
        return dvr_io__err_file(c, DVR_ERROR_LIMIT, "%zu %s: dvr addresses at most 2^32-2",
                                points, pname);
    if (cells == 0)
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "no %s: nothing to render", cname);
    if (cells >= UINT32_MAX)
        return dvr_io__err_file(c, DVR_ERROR_LIMIT, "%zu %s: dvr addresses at most 2^32-2",
                                cells, cname);
    return DVR_OK;
}

/* m->grid for the point arrays already in m: kind, type, x, y, z, the
   point count and the index type. */
static dvr_grid *dvr_io__grid_points(dvr_io_mesh *m, dvr_grid_kind kind, size_t points,
                                     int dbl, int is64)
{
    dvr_grid *g = &m->grid;
    memset(g, 0, sizeof *g);
    g->kind = kind;
    g->type = dbl ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32;
    g->x = m->x;
    g->y = m->y;
    g->z = m->z;
    g->point_count = points;
    g->index_type = is64 ? DVR_INDEX_INT64 : DVR_INDEX_INT32;
    return g;
}

static void dvr_io__grid_unstructured(dvr_io_mesh *m, size_t points, size_t cells, int dbl,
                                      int is64)
{
    dvr_grid *g = dvr_io__grid_points(m, DVR_GRID_UNSTRUCTURED, points, dbl, is64);
    g->scalar = m->scalar;
    g->cell_count = cells;
    g->cells = m->cells;
    g->cell_types = m->cell_types;
    g->scalar_on_cells = m->scalar_from_cells;
}

static void dvr_io__grid_surface(dvr_io_mesh *m, size_t points, size_t triangles, int dbl,
                                 int is64)
{
    dvr_grid *g = dvr_io__grid_points(m, DVR_GRID_SURFACE, points, dbl, is64);
    g->triangle_count = triangles;
    g->triangles = m->triangles;
    g->color[0] = g->color[1] = g->color[2] = 0.8f;
    g->color[3] = 1.0f;
}

/* The first bytes are text (printable ASCII, blanks, or UTF-8 bytes). */
static int dvr_io__looks_text(const unsigned char *p, size_t n)
{
    size_t i;
    if (n > 256) n = 256;
    for (i = 0; i < n; i++)
        if (p[i] < 0x20 && !dvr_io__is_space(p[i])) return 0;
    return 1;
}

/* n points of a text format into m's arrays, "x y z" each (then "s" if
   with_scalar); `noun` and `hint` go into the messages ("vertex",
   " ('x y z s')"). */
static dvr_result dvr_io__read_points(dvr_io__cur *c, dvr_io_mesh *m, size_t n, int with_scalar,
                                      const char *noun, const char *hint)
{
    double *xyz[3];
    size_t i;
    int k;
    dvr_result r;
    xyz[0] = (double *)m->x;
    xyz[1] = (double *)m->y;
    xyz[2] = (double *)m->z;
    for (i = 0; i < n; i++) {
        for (k = 0; k < 3; k++)
            if ((r = dvr_io__realf(c, &xyz[k][i], "the %c coordinate of %s %zu of %zu%s",
                                   'x' + k, noun, i + 1, n, hint)))
                return r;
        if (with_scalar && (r = dvr_io__realf(c, &((double *)m->scalar)[i], "the scalar s of %s "
                                            "%zu of %zu%s", noun, i + 1, n, hint)))
            return r;
    }
    return DVR_OK;
}

/* Nothing but blanks and comments after the last of `count` items. */
static dvr_result dvr_io__expect_end(dvr_io__cur *c, size_t count, const char *items,
                                     const char *item)
{
    char found[160];
    if (!dvr_io__next(c)) return DVR_OK;
    dvr_io__found(c, found, sizeof found);
    return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected the end of the file after %zu %s, "
                           "found %s (is the %s count right?)", count, items, found, item);
}

/* ---- >>io-impl-tet-off --------------------------------------------------- */
static dvr_result dvr_io__parse_tet_off(dvr_io__cur *c, dvr_io_mesh *out)
{
    dvr_io__cur peek;
    long long nv, nt, v;
    size_t n, t, i;
    int is64, k;
    dvr_result r;
    c->hash_comments = 1;
    if (!dvr_io__looks_text(c->p, c->n))
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "not a text file (a tet OFF file starts "
                                "with 'nverts ntets')");
    peek = *c;
    if (dvr_io__next(&peek) && (dvr_io__tok_is(&peek, "OFF") || dvr_io__tok_is(&peek, "COFF")
                                || dvr_io__tok_is(&peek, "NOFF")))
        return dvr_io__err_tok(&peek, DVR_ERROR_FORMAT, "expected 'nverts ntets' (tet OFF), found "
                               "the 'OFF' header of a surface OFF file (read it as a surface)");
    if ((r = dvr_io__intf(c, 0, LLONG_MAX, &nv, "the vertex count (tet OFF: 'nverts ntets')"))
        || (r = dvr_io__intf(c, 0, LLONG_MAX, &nt, "the tetrahedron count after %lld "
                             "(tet OFF: 'nverts ntets')", nv)))
        return r;
    n = (size_t)nv;
    t = (size_t)nt;
    if (nv < 4)
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%lld vertices: a tetrahedral mesh needs at "
                               "least 4", nv);
    if ((uint64_t)nv > SIZE_MAX / 8 || (uint64_t)nt > SIZE_MAX / 8
        || !dvr_io__text_fits(c, 4 * n + 4 * t))
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%lld vertices (4 numbers each) and %lld "
                               "tetrahedra (4 indices each) cannot fit in the %zu bytes left in "
                               "the file (wrong counts, or a truncated file)", nv, nt,
                               c->n - c->pos);
    if ((r = dvr_io__check_sizes(c, n, t, "vertices", "tetrahedra"))) return r;
    is64 = dvr_io__index_is64(n);
    out->cells = dvr__alloc_array(c->alloc, 4 * t, is64 ? 8 : 4);
    out->cell_types = (unsigned char *)dvr__alloc_array(c->alloc, t, 1);
    if (!dvr_io__alloc_points(c, out, n, 1) || !out->cells || !out->cell_types)
        return dvr_io__oom(c, "the mesh", n + t, 40);
    if ((r = dvr_io__read_points(c, out, n, 1, "vertex", " ('x y z s')"))) return r;
    for (i = 0; i < t; i++) {
        out->cell_types[i] = DVR_CELL_TETRA;
        for (k = 0; k < 4; k++) {
            if ((r = dvr_io__intf(c, 0, (long long)n - 1, &v, "vertex index %d of tetrahedron %zu "
                                  "of %zu (0-based indices)", k + 1, i + 1, t)))
                return r;
            dvr_io__idx_set(out->cells, is64, 4 * i + (size_t)k, v);
        }
    }
    if ((r = dvr_io__expect_end(c, t, "tetrahedra", "tetrahedron"))) return r;
    out->format = DVR_IO_FORMAT_TET_OFF;
    dvr_io__copy_name(out->dataset, sizeof out->dataset, "tet OFF");
    dvr_io__copy_name(out->scalar_name, sizeof out->scalar_name, "s");
    out->scalar_components = 1;
    out->cell_type_counts[0] = t;
    dvr_io__grid_unstructured(out, n, t, 1, is64);
    snprintf(out->summary, sizeof out->summary, "tet OFF: %zu vertices, %zu tetrahedra, scalar s",
             n, t);
    return DVR_OK;
}

/* ---- >>io-impl-off: OFF surfaces ------------------------------------------ */
/* "OFF", then "nv nf ne". */
static dvr_result dvr_io__off_header(dvr_io__cur *c, size_t *n, size_t *f)
{
    long long nv, nf, ne;
    char found[160];
    dvr_io__cur peek;
    dvr_result r;
    if (!dvr_io__next(c) || !dvr_io__tok_is(c, "OFF")) {
        dvr_io__found(c, found, sizeof found);
        if (c->tok && c->tok_len >= 3 && c->tok_len <= 5
            && !memcmp(c->tok + c->tok_len - 3, "OFF", 3))
            return dvr_io__err_tok(c, DVR_ERROR_UNSUPPORTED, "expected the header 'OFF', found "
                                   "%s: the OFF variants with colours, normals or texture "
                                   "coordinates are not read", found);
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected the header 'OFF', found %s", found);
    }
    peek = *c;
    if (dvr_io__next(&peek) && dvr_io__tok_is(&peek, "BINARY"))
        return dvr_io__err_tok(&peek, DVR_ERROR_UNSUPPORTED, "binary OFF is not read, only "
                               "the text form");
    if ((r = dvr_io__intf(c, 0, LLONG_MAX, &nv, "the vertex count ('nv nf ne' after OFF)"))
        || (r = dvr_io__intf(c, 0, LLONG_MAX, &nf, "the face count ('nv nf ne' after OFF)"))
        || (r = dvr_io__intf(c, 0, LLONG_MAX, &ne, "the edge count ('nv nf ne' after OFF)")))
        return r;
    *n = (size_t)nv;
    *f = (size_t)nf;
    if ((uint64_t)nv > SIZE_MAX / 8 || (uint64_t)nf > SIZE_MAX / 8
        || !dvr_io__text_fits(c, 3 * *n + 4 * *f))
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%lld vertices (3 numbers each) and %lld "
                               "faces (at least 4 numbers each) cannot fit in the %zu bytes left "
                               "in the file (wrong counts, or a truncated file)", nv, nf,
                               c->n - c->pos);
    return dvr_io__check_sizes(c, *n, *f, "vertices", "faces");
}

/* Room for `need` triangles in out->triangles (now `*cap`): a new array of
   twice the size plus `extra` triangles when it is short. */
static dvr_result dvr_io__off_room(dvr_io__cur *c, dvr_io_mesh *out, int is64, size_t used,
                                   size_t need, size_t extra, size_t *cap)
{
    size_t tri = 3 * (size_t)(is64 ? 8 : 4), ncap = *cap * 2 + extra, bytes;
    void *grown = NULL;
    if (need <= *cap) return DVR_OK;
    if (dvr__mul_size(ncap, tri, &bytes)) grown = dvr__alloc(c->alloc, bytes);
    if (!grown) return dvr_io__oom(c, "the triangles", ncap, 12);
    memcpy(grown, out->triangles, used * tri);
    dvr__free(c->alloc, out->triangles);
    out->triangles = grown;
    *cap = ncap;
    return DVR_OK;
}

/* f faces "n i0 .. i(n-1)", fan-split into *ntri triangles. */
static dvr_result dvr_io__off_faces(dvr_io__cur *c, dvr_io_mesh *out, size_t n, size_t f,
                                    int is64, size_t *ntri)
{
    size_t i, cap = f;           /* triangles, grown as needed */
    long long cnt, v;
    int k;
    dvr_result r;
    out->triangles = dvr__alloc_array(c->alloc, cap, 3 * (size_t)(is64 ? 8 : 4));
    if (!out->triangles) return dvr_io__oom(c, "the surface", n + f, 24);
    for (i = 0; i < f; i++) {
        long long first = 0, prev = 0;
        if ((r = dvr_io__intf(c, 3, 1 << 20, &cnt, "the vertex count of face %zu of %zu "
                              "(at least 3)", i + 1, f)))
            return r;
        if (!dvr_io__text_fits(c, (size_t)cnt))
            return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "face %zu of %zu has %lld vertices, more "
                                   "than the %zu bytes left in the file can hold", i + 1, f, cnt,
                                   c->n - c->pos);
        if ((r = dvr_io__off_room(c, out, is64, *ntri, *ntri + (size_t)cnt - 2, (size_t)cnt,
                                  &cap)))
            return r;
        for (k = 0; k < cnt; k++) {
            if ((r = dvr_io__intf(c, 0, (long long)n - 1, &v, "vertex index %d of face %zu of %zu "
                                  "(0-based indices)", k + 1, i + 1, f)))
                return r;
            if (k == 0) first = v;
            else if (k >= 2) {       /* fan from the first vertex */
                dvr_io__idx_set(out->triangles, is64, 3 * *ntri, first);
                dvr_io__idx_set(out->triangles, is64, 3 * *ntri + 1, prev);
                dvr_io__idx_set(out->triangles, is64, 3 * *ntri + 2, v);
                (*ntri)++;
            }
            prev = v;
        }
        dvr_io__skip_line(c);    /* a face colour, if any */
    }
    return DVR_OK;
}

static dvr_result dvr_io__parse_off(dvr_io__cur *c, dvr_io_mesh *out)
{
    size_t n, f, ntri = 0;
    int is64;
    dvr_result r;
    c->hash_comments = 1;
    if ((r = dvr_io__off_header(c, &n, &f))) return r;
    is64 = dvr_io__index_is64(n);
    if (!dvr_io__alloc_points(c, out, n, 0)) return dvr_io__oom(c, "the surface", n + f, 24);
    if ((r = dvr_io__read_points(c, out, n, 0, "vertex", ""))) return r;
    dvr_io__skip_line(c);        /* whatever else the last vertex line holds */
    if ((r = dvr_io__off_faces(c, out, n, f, is64, &ntri))
        || (r = dvr_io__expect_end(c, f, "faces", "face")))
        return r;
    if (ntri >= UINT32_MAX)
        return dvr_io__err_file(c, DVR_ERROR_LIMIT, "%zu triangles: too many", ntri);
    out->format = DVR_IO_FORMAT_OFF;
    dvr_io__copy_name(out->dataset, sizeof out->dataset, "OFF");
    dvr_io__grid_surface(out, n, ntri, 1, is64);
    snprintf(out->summary, sizeof out->summary, "OFF surface: %zu vertices, %zu faces, %zu "
             "triangles", n, f, ntri);
    return DVR_OK;
}

/* ---- >>io-impl-ugrid: AFLR3 UGRID (ASCII) ---------------------------------- */
/* The header counts, in the file's order, and the volume cell kinds (the
   counts cnt[3 + kind]), in the order the cells come. */
enum { DVR_IO__UGRID_HEADER = 7, DVR_IO__UGRID_KINDS = 4 };
static const char *const dvr_io__ugrid_hnames[DVR_IO__UGRID_HEADER] = {
    "nnode", "ntri", "nquad", "ntet", "npyr", "nprz", "nhex"
};
static const char *const dvr_io__ugrid_knames[DVR_IO__UGRID_KINDS] = {
    "tetrahedron", "pyramid", "prism", "hexahedron"
};
static const int dvr_io__ugrid_knodes[DVR_IO__UGRID_KINDS] = { 4, 5, 6, 8 };
static const unsigned char dvr_io__ugrid_ktypes[DVR_IO__UGRID_KINDS] = {
    DVR_CELL_TETRA, DVR_CELL_PYRAMID, DVR_CELL_WEDGE, DVR_CELL_HEXAHEDRON
};
/* UGRID -> VTK vertex order, per kind: vtk[k] = ugrid[perm[kind][k]] (see
   the top of the file) */
static const int dvr_io__ugrid_perm[DVR_IO__UGRID_KINDS][8] = {
    { 0, 1, 2, 3 }, { 1, 0, 3, 4, 2 }, { 1, 0, 2, 4, 3, 5 }, { 0, 1, 2, 3, 4, 5, 6, 7 }
};

/* "nnode ntri nquad ntet npyr nprz nhex" into cnt, checked against the
   size of the file; *cells and *nconn: the volume cells and their nodes. */
static dvr_result dvr_io__ugrid_header(dvr_io__cur *c, size_t cnt[DVR_IO__UGRID_HEADER],
                                       size_t *cells, size_t *nconn)
{
    long long h[DVR_IO__UGRID_HEADER];
    size_t total;
    int k;
    dvr_result r;
    *cells = *nconn = 0;
    for (k = 0; k < DVR_IO__UGRID_HEADER; k++) {
        if ((r = dvr_io__intf(c, 0, LLONG_MAX, &h[k], "%s, header value %d of 7 ('nnode ntri "
                              "nquad ntet npyr nprz nhex')", dvr_io__ugrid_hnames[k], k + 1)))
            return r;
        cnt[k] = (size_t)h[k];
        if ((uint64_t)h[k] > SIZE_MAX / 64)
            return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s = %lld cannot fit in the file",
                                   dvr_io__ugrid_hnames[k], h[k]);
    }
    /* values to come: coordinates, faces, surface ids, cells */
    total = 3 * cnt[0] + 3 * cnt[1] + 4 * cnt[2] + cnt[1] + cnt[2];
    for (k = 0; k < DVR_IO__UGRID_KINDS; k++) {
        total += (size_t)dvr_io__ugrid_knodes[k] * cnt[3 + k];
        *nconn += (size_t)dvr_io__ugrid_knodes[k] * cnt[3 + k];
        *cells += cnt[3 + k];
    }
    if (!dvr_io__text_fits(c, total))
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "the header (%lld %lld %lld %lld %lld %lld "
                               "%lld) asks for %zu values, more than the %zu bytes left in the "
                               "file can hold (wrong counts, or a truncated file)", h[0], h[1],
                               h[2], h[3], h[4], h[5], h[6], total, c->n - c->pos);
    if (cnt[0] < 4)
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "nnode = %zu: a volume mesh needs at least 4 "
                               "nodes", cnt[0]);
    return dvr_io__check_sizes(c, cnt[0], *cells, "nodes", "volume cells (tetrahedra, "
                               "pyramids, prisms or hexahedra)");
}

/* The boundary faces and their surface ids: checked, not kept. */
static dvr_result dvr_io__ugrid_boundary(dvr_io__cur *c, const size_t cnt[DVR_IO__UGRID_HEADER])
{
    size_t i, n = cnt[0], faces = cnt[1] + cnt[2];
    long long v;
    int k;
    dvr_result r;
    for (i = 0; i < faces; i++) {
        int tri = i < cnt[1], m = tri ? 3 : 4;
        size_t idx = tri ? i : i - cnt[1];
        for (k = 0; k < m; k++)
            if ((r = dvr_io__intf(c, 1, (long long)n, &v, "node %d of boundary %s %zu of %zu "
                                  "(1-based)", k + 1, tri ? "triangle" : "quad", idx + 1,
                                  tri ? cnt[1] : cnt[2])))
                return r;
    }
    for (i = 0; i < faces; i++)
        if ((r = dvr_io__intf(c, LLONG_MIN, LLONG_MAX, &v, "the surface id of boundary face %zu "
                              "of %zu", i + 1, faces)))
            return r;
    return DVR_OK;
}

/* The volume cells, kind by kind, in VTK's vertex order and 0-based. */
static dvr_result dvr_io__ugrid_cells(dvr_io__cur *c, dvr_io_mesh *out,
                                      const size_t cnt[DVR_IO__UGRID_HEADER], int is64)
{
    size_t i, cell = 0, off = 0, n = cnt[0];
    int kind, k;
    dvr_result r;
    for (kind = 0; kind < DVR_IO__UGRID_KINDS; kind++) {
        int m = dvr_io__ugrid_knodes[kind];
        for (i = 0; i < cnt[3 + kind]; i++, cell++) {
            long long u[8];
            for (k = 0; k < m; k++) {
                if ((r = dvr_io__intf(c, 1, (long long)n, &u[k], "node %d of %s %zu of %zu "
                                      "(1-based)", k + 1, dvr_io__ugrid_knames[kind], i + 1,
                                      cnt[3 + kind])))
                    return r;
            }
            for (k = 0; k < m; k++) dvr_io__idx_set(out->cells, is64, off + (size_t)k,
                                                    u[dvr_io__ugrid_perm[kind][k]] - 1);
            off += (size_t)m;
            out->cell_types[cell] = dvr_io__ugrid_ktypes[kind];
        }
    }
    return DVR_OK;
}

/* The synthesised scalar; centre: the mean of the finite nodes. */
static void dvr_io__ugrid_scalar(dvr_io_mesh *out, size_t n, dvr_io_ugrid_scalar scalar,
                                 double centre[3])
{
    const double *xyz[3];
    double *s = (double *)out->scalar;
    size_t i, finite = 0;
    int k;
    xyz[0] = (const double *)out->x;
    xyz[1] = (const double *)out->y;
    xyz[2] = (const double *)out->z;
    centre[0] = centre[1] = centre[2] = 0;
    for (i = 0; i < n; i++) {
        if (isfinite(xyz[0][i]) && isfinite(xyz[1][i]) && isfinite(xyz[2][i])) {
            for (k = 0; k < 3; k++) centre[k] += xyz[k][i];
            finite++;
        }
    }
    for (k = 0; k < 3; k++) centre[k] = finite ? centre[k] / (double)finite : 0;
    for (i = 0; i < n; i++) {
        if (scalar == DVR_IO_UGRID_DISTANCE) {
            double dx = xyz[0][i] - centre[0], dy = xyz[1][i] - centre[1];
            double dz = xyz[2][i] - centre[2];
            s[i] = sqrt(dx * dx + dy * dy + dz * dz);
        } else {
            s[i] = xyz[scalar == DVR_IO_UGRID_X ? 0 : scalar == DVR_IO_UGRID_Y ? 1 : 2][i];
        }
    }
}

static dvr_result dvr_io__parse_ugrid(dvr_io__cur *c, dvr_io_ugrid_scalar scalar,
                                      dvr_io_mesh *out)
{
    size_t cnt[DVR_IO__UGRID_HEADER], n, cells, nconn;
    double centre[3];
    int is64;
    dvr_result r;
    if (scalar != DVR_IO_UGRID_DISTANCE && scalar != DVR_IO_UGRID_X && scalar != DVR_IO_UGRID_Y
        && scalar != DVR_IO_UGRID_Z)
        return dvr_io__err_file(c, DVR_ERROR_INVALID_ARGUMENT, "unknown UGRID scalar %d",
                                (int)scalar);
    if (!dvr_io__looks_text(c->p, c->n))
        return dvr_io__err_file(c, DVR_ERROR_UNSUPPORTED, "not a text file: only ASCII UGRID is "
                                "read (not the binary .b8/.lb8/.r8 variants)");
    if ((r = dvr_io__ugrid_header(c, cnt, &cells, &nconn))) return r;
    n = cnt[0];
    is64 = dvr_io__index_is64(n);
    out->cells = dvr__alloc_array(c->alloc, nconn, is64 ? 8 : 4);
    out->cell_types = (unsigned char *)dvr__alloc_array(c->alloc, cells, 1);
    if (!dvr_io__alloc_points(c, out, n, 1) || !out->cells || !out->cell_types)
        return dvr_io__oom(c, "the mesh", n + cells, 40);
    if ((r = dvr_io__read_points(c, out, n, 0, "node", "")) || (r = dvr_io__ugrid_boundary(c, cnt))
        || (r = dvr_io__ugrid_cells(c, out, cnt, is64)))
        return r;
    /* whatever follows (AFLR3's optional records) is not needed */
    dvr_io__ugrid_scalar(out, n, scalar, centre);
    out->format = DVR_IO_FORMAT_UGRID;
    dvr_io__copy_name(out->dataset, sizeof out->dataset, "UGRID");
    dvr_io__copy_name(out->scalar_name, sizeof out->scalar_name,
                      scalar == DVR_IO_UGRID_DISTANCE ? "distance" : scalar == DVR_IO_UGRID_X
                      ? "x" : scalar == DVR_IO_UGRID_Y ? "y" : "z");
    out->scalar_components = 1;
    out->cell_type_counts[0] = cnt[3];
    out->cell_type_counts[1] = cnt[6];
    out->cell_type_counts[2] = cnt[5];
    out->cell_type_counts[3] = cnt[4];
    dvr_io__grid_unstructured(out, n, cells, 1, is64);
    if (scalar == DVR_IO_UGRID_DISTANCE)
        snprintf(out->summary, sizeof out->summary, "AFLR3 UGRID (ASCII): %zu nodes, %zu boundary "
                 "triangles, %zu quads, %zu tetrahedra, %zu pyramids, %zu prisms, %zu hexahedra; "
                 "scalar: distance from the centroid (%g, %g, %g)", n, cnt[1], cnt[2], cnt[3],
                 cnt[4], cnt[5], cnt[6], centre[0], centre[1], centre[2]);
    else
        snprintf(out->summary, sizeof out->summary, "AFLR3 UGRID (ASCII): %zu nodes, %zu boundary "
                 "triangles, %zu quads, %zu tetrahedra, %zu pyramids, %zu prisms, %zu hexahedra; "
                 "scalar: %s", n, cnt[1], cnt[2], cnt[3], cnt[4], cnt[5], cnt[6],
                 out->scalar_name);
    return DVR_OK;
}
/* ---- >>io-impl-vtk: VTK legacy, types and values ------------------------ */
enum {
    DVR_IO__VT_BIT = 1, DVR_IO__VT_U8, DVR_IO__VT_I8, DVR_IO__VT_U16, DVR_IO__VT_I16,
    DVR_IO__VT_U32, DVR_IO__VT_I32, DVR_IO__VT_U64, DVR_IO__VT_I64, DVR_IO__VT_F32,
    DVR_IO__VT_F64, DVR_IO__VT_STRING
};

typedef struct dvr_io__vtk_cand {  /* a scalar array kept */
    double *v;                   /* n values (magnitudes, for several components) */
    size_t n;
    int set, dbl, comps;
    char name[128], type[24];
} dvr_io__vtk_cand;

enum {
    DVR_IO__DS_POINTS = 1, DVR_IO__DS_SGRID, DVR_IO__DS_RGRID, DVR_IO__DS_UGRID, DVR_IO__DS_POLY
};

typedef struct dvr_io__vtk {
    dvr_io__cur c;
    int binary, major, minor, dataset;
    const char *want;            /* the array asked for, or NULL */
    int has_dims, has_origin, has_spacing;
    size_t dims[3];
    double origin[3], spacing[3];
    double *pts;                 /* 3 * npts, interleaved */
    size_t npts;
    int pts_dbl, has_pts;
    double *axis[3];
    size_t axis_n[3];
    int axis_dbl[3], has_axis[3];
    /* CELLS (slot 0) or VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS (slots 0-3) */
    long long *off[4], *conn[4];
    size_t ncell[4], nconn[4];
    int has_cells[4];
    char cells_place[4][48];     /* where each keyword was: "line 7", "byte offset 99" */
    long long *types;
    size_t ntypes;
    int has_types;
    char types_place[48];
    dvr_io__vtk_cand pt, cl;
    int section;                 /* 0 geometry, 1 POINT_DATA, 2 CELL_DATA */
    size_t section_n;
    char seen[320];              /* the arrays met, for a message */
} dvr_io__vtk;

static const char *const dvr_io__poly_kw[4] = { "VERTICES", "LINES", "POLYGONS",
                                                 "TRIANGLE_STRIPS" };

static size_t dvr_io__vt_size(int t)
{
    switch (t) {
    case DVR_IO__VT_U8: case DVR_IO__VT_I8: return 1;
    case DVR_IO__VT_U16: case DVR_IO__VT_I16: return 2;
    case DVR_IO__VT_U32: case DVR_IO__VT_I32: case DVR_IO__VT_F32: return 4;
    case DVR_IO__VT_U64: case DVR_IO__VT_I64: case DVR_IO__VT_F64: return 8;
    }
    return 0;
}

/* Reads a data type name; *name gets it (for messages). */
static dvr_result dvr_io__vtk_type(dvr_io__vtk *v, int *type, char *name, size_t cap,
                                      const char *context)
{
    static const struct { const char *name; int type; } table[] = {
        { "bit", DVR_IO__VT_BIT }, { "unsigned_char", DVR_IO__VT_U8 }, { "char", DVR_IO__VT_I8 },
        { "signed_char", DVR_IO__VT_I8 }, { "unsigned_short", DVR_IO__VT_U16 },
        { "short", DVR_IO__VT_I16 }, { "unsigned_int", DVR_IO__VT_U32 }, { "int", DVR_IO__VT_I32 },
        { "unsigned_long", DVR_IO__VT_U64 }, { "long", DVR_IO__VT_I64 },
        { "unsigned_long_long", DVR_IO__VT_U64 }, { "long_long", DVR_IO__VT_I64 },
        { "float", DVR_IO__VT_F32 }, { "double", DVR_IO__VT_F64 }, { "vtkidtype", DVR_IO__VT_I32 },
        { "vtktypeint8", DVR_IO__VT_I8 }, { "vtktypeuint8", DVR_IO__VT_U8 },
        { "vtktypeint16", DVR_IO__VT_I16 }, { "vtktypeuint16", DVR_IO__VT_U16 },
        { "vtktypeint32", DVR_IO__VT_I32 }, { "vtktypeuint32", DVR_IO__VT_U32 },
        { "vtktypeint64", DVR_IO__VT_I64 }, { "vtktypeuint64", DVR_IO__VT_U64 },
        { "vtktypefloat32", DVR_IO__VT_F32 }, { "vtktypefloat64", DVR_IO__VT_F64 },
        { "string", DVR_IO__VT_STRING }, { "utf8_string", DVR_IO__VT_STRING },
        { "variant", DVR_IO__VT_STRING }
    };
    size_t i;
    char found[160];
    if (dvr_io__next(&v->c)) {
        for (i = 0; i < sizeof table / sizeof table[0]; i++)
            if (dvr_io__tok_is(&v->c, table[i].name)) {
                *type = table[i].type;
                dvr_io__copy_name(name, cap, table[i].name);
                return DVR_OK;
            }
    }
    dvr_io__found(&v->c, found, sizeof found);
    return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "expected the data type of %s (float, double, "
                           "int, unsigned_char, short, long, vtktypeint64, ...), found %s",
                           context, found);
}

/* One big-endian binary value. */
static void dvr_io__be_value(const unsigned char *p, int t, double *d, long long *i, int *ok)
{
    uint64_t u = 0;
    size_t k, n = dvr_io__vt_size(t);
    for (k = 0; k < n; k++) u = (u << 8) | p[k];
    *ok = 1;
    switch (t) {
    case DVR_IO__VT_U8: case DVR_IO__VT_U16: case DVR_IO__VT_U32:
        *i = (long long)u;
        *d = (double)u;
        break;
    case DVR_IO__VT_U64:
        *d = (double)u;
        if (u > (uint64_t)LLONG_MAX) *ok = 0, *i = 0;
        else *i = (long long)u;
        break;
    case DVR_IO__VT_I8:
        *i = u >= 0x80 ? (long long)u - 0x100 : (long long)u;
        *d = (double)*i;
        break;
    case DVR_IO__VT_I16:
        *i = u >= 0x8000 ? (long long)u - 0x10000 : (long long)u;
        *d = (double)*i;
        break;
    case DVR_IO__VT_I32: {
        uint32_t w = (uint32_t)u;
        int32_t s;
        memcpy(&s, &w, 4);
        *i = s;
        *d = (double)s;
        break;
    }
    case DVR_IO__VT_I64: {
        int64_t s;
        memcpy(&s, &u, 8);
        *i = s;
        *d = (double)s;
        break;
    }
    case DVR_IO__VT_F32: {
        uint32_t w = (uint32_t)u;
        float f;
        memcpy(&f, &w, 4);
        *d = f;
        *ok = 0;                 /* not an integer type */
        *i = 0;
        break;
    }
    default: {
        double f;
        memcpy(&f, &u, 8);
        *d = f;
        *ok = 0;
        *i = 0;
        break;
    }
    }
}

/* Reads count values of type t: into *dst (count doubles, allocated here
   once the file is known to hold them), into *idst (count integers; the
   values must be integers), or nowhere (both NULL: checked and skipped).
   what names them for messages. */
static dvr_result dvr_io__vtk_values(dvr_io__vtk *v, int t, size_t count, double **dst,
                                        long long **idst, const char *what)
{
    dvr_io__cur *c = &v->c;
    double *d = NULL;
    long long *ix = NULL;
    size_t i;
    if (dst) *dst = NULL;
    if (idst) *idst = NULL;
    if (t == DVR_IO__VT_STRING)
        return dvr_io__err_tok(c, DVR_ERROR_UNSUPPORTED, "%s: string arrays are not read", what);
    if (idst && (t == DVR_IO__VT_F32 || t == DVR_IO__VT_F64 || t == DVR_IO__VT_BIT))
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s: expected an integer type (int, long, "
                               "vtktypeint64, ...), found a %s type", what,
                               t == DVR_IO__VT_BIT ? "bit" : "floating-point");
    if (v->binary) {
        size_t bytes, start;
        dvr_io__skip_line(c);    /* the data starts after the header line */
        start = c->pos;
        if (t == DVR_IO__VT_BIT) bytes = count / 8 + (count % 8 != 0);
        else if (!dvr__mul_size(count, dvr_io__vt_size(t), &bytes)) bytes = SIZE_MAX;
        if (bytes > c->n - start) {
            c->binary_seen = 1;
            return dvr_io__err_here(c, DVR_ERROR_FORMAT, "expected %zu bytes of %s (%zu values "
                                    "of %zu bytes), found %zu: a wrong count, or a truncated "
                                    "file", bytes, what, count, t == DVR_IO__VT_BIT ? (size_t)0
                                    : dvr_io__vt_size(t), c->n - start);
        }
        if (dst && !(d = (double *)dvr__alloc_array(c->alloc, count, sizeof *d)))
            return dvr_io__oom(c, what, count, sizeof *d);
        if (idst && !(ix = (long long *)dvr__alloc_array(c->alloc, count, sizeof *ix)))
            return dvr_io__oom(c, what, count, sizeof *ix);
        if (d || ix) {
            size_t sz = dvr_io__vt_size(t);
            for (i = 0; i < count; i++) {
                double dv;
                long long iv;
                int ok;
                if (t == DVR_IO__VT_BIT) {
                    dv = (double)((c->p[start + i / 8] >> (7 - i % 8)) & 1);
                    iv = (long long)dv;
                    ok = 1;
                } else {
                    dvr_io__be_value(c->p + start + i * sz, t, &dv, &iv, &ok);
                }
                if (d) d[i] = dv;
                if (ix) {
                    if (!ok) {
                        dvr__free(c->alloc, ix);
                        c->pos = start + i * sz;
                        c->binary_seen = 1;
                        return dvr_io__err_here(c, DVR_ERROR_FORMAT, "%s: value %zu of %zu is "
                                                "%g, beyond what an index can be", what, i + 1,
                                                count, dv);
                    }
                    ix[i] = iv;
                }
            }
        }
        c->pos = start + bytes;
        c->binary_seen = 1;
    } else {
        if (!dvr_io__text_fits(c, count))
            return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s: %zu values cannot fit in the %zu "
                                   "bytes left in the file (a wrong count, or a truncated file)",
                                   what, count, c->n - c->pos);
        if (dst && !(d = (double *)dvr__alloc_array(c->alloc, count, sizeof *d)))
            return dvr_io__oom(c, what, count, sizeof *d);
        if (idst && !(ix = (long long *)dvr__alloc_array(c->alloc, count, sizeof *ix)))
            return dvr_io__oom(c, what, count, sizeof *ix);
        for (i = 0; i < count; i++) {
            dvr_result r;
            if (ix) {
                long long iv;
                r = dvr_io__intf(c, LLONG_MIN, LLONG_MAX, &iv, "value %zu of %zu of %s", i + 1,
                                 count, what);
                ix[i] = iv;
            } else {
                double dv;
                r = dvr_io__realf(c, &dv, "value %zu of %zu of %s", i + 1, count, what);
                if (d) d[i] = dv;
            }
            if (r != DVR_OK) {
                dvr__free(c->alloc, d);
                dvr__free(c->alloc, ix);
                return r;
            }
        }
    }
    if (dst) *dst = d;
    if (idst) *idst = ix;
    return DVR_OK;
}

/* Skips a METADATA block (text up to a blank line) if one comes next. */
static void dvr_io__vtk_metadata(dvr_io__vtk *v)
{
    dvr_io__cur peek = v->c;
    if (!dvr_io__next(&peek) || !dvr_io__tok_is(&peek, "METADATA")) return;
    v->c = peek;
    dvr_io__skip_line(&v->c);
    while (v->c.pos < v->c.n) {
        int blank = dvr_io__line_blank_rest(&v->c);
        dvr_io__skip_line(&v->c);
        if (blank) break;
    }
}

/* A count after a keyword. */
static dvr_result dvr_io__vtk_count(dvr_io__vtk *v, size_t *out, const char *fmt,
                                       const char *kw)
{
    long long n;
    dvr_result r = dvr_io__intf(&v->c, 0, LLONG_MAX, &n, fmt, kw);
    *out = 0;
    if (r != DVR_OK) return r;
    if (r == DVR_OK && (uint64_t)n > SIZE_MAX / 16)
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s: the count %lld is larger than any "
                               "file", kw, n);
    *out = (size_t)n;
    return r;
}

/* Decodes VTK's %XX escapes of names. */
static void dvr_io__vtk_name(const dvr_io__cur *c, char *out, size_t cap)
{
    size_t i, o = 0;
    for (i = 0; i < c->tok_len && o + 1 < cap; i++) {
        unsigned char ch = c->tok[i];
        if (ch == '%' && i + 2 < c->tok_len) {
            char hex[3];
            char *end;
            long x;
            hex[0] = (char)c->tok[i + 1];
            hex[1] = (char)c->tok[i + 2];
            hex[2] = '\0';
            x = strtol(hex, &end, 16);
            if (*end == '\0' && end == hex + 2) {
                out[o++] = (char)x;
                i += 2;
                continue;
            }
        }
        out[o++] = (char)ch;
    }
    out[o] = '\0';
}

/* ---- VTK legacy: cells ------------------------------------------------------------ */
/* CELLS / VERTICES / LINES / POLYGONS / TRIANGLE_STRIPS into slot: offsets
   (ncell + 1) and connectivity; the old layout (before 5.0) is "n size"
   then per cell its point count and ids; from 5.0 "noffsets nconn" then
   OFFSETS and CONNECTIVITY arrays. */
static dvr_result dvr_io__vtk_cells(dvr_io__vtk *v, int slot, const char *kw)
{
    dvr_io__cur *c = &v->c;
    size_t a, b, i;
    long long *raw = NULL;
    char what[96], tname[24];
    dvr_result r;
    if (v->has_cells[slot])
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "a second %s section", kw);
    dvr_io__place(c, c->tok_pos, c->tok_line, v->cells_place[slot], sizeof v->cells_place[slot]);
    if ((r = dvr_io__vtk_count(v, &a, "the cell count after %s", kw))
        || (r = dvr_io__vtk_count(v, &b, "the size after %s", kw)))
        return r;
    if (v->major >= 5) {
        int t;
        long long *off, *conn;
        size_t noff = a;
        snprintf(what, sizeof what, "the OFFSETS of %s", kw);
        if ((r = dvr_io__keyword(c, "OFFSETS", " (a VTK 5 file's cells)"))
            || (r = dvr_io__vtk_type(v, &t, tname, sizeof tname, what))
            || (r = dvr_io__vtk_values(v, t, noff, NULL, &off, what)))
            return r;
        v->off[slot] = off;
        dvr_io__vtk_metadata(v);
        snprintf(what, sizeof what, "the CONNECTIVITY of %s", kw);
        if ((r = dvr_io__keyword(c, "CONNECTIVITY", " (a VTK 5 file's cells)"))
            || (r = dvr_io__vtk_type(v, &t, tname, sizeof tname, what))
            || (r = dvr_io__vtk_values(v, t, b, NULL, &conn, what)))
            return r;
        v->conn[slot] = conn;
        dvr_io__vtk_metadata(v);
        v->has_cells[slot] = 1;
        v->nconn[slot] = b;
        v->ncell[slot] = noff ? noff - 1 : 0;
        if (noff == 0 && b != 0)
            return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s: no OFFSETS but %zu CONNECTIVITY "
                                   "values", kw, b);
        for (i = 0; i < noff; i++) {
            long long want_first = 0;
            if ((i == 0 && off[0] != want_first) || (i > 0 && off[i] < off[i - 1])
                || off[i] > (long long)b || (i + 1 == noff && off[i] != (long long)b))
                return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s: OFFSETS value %zu of %zu is %lld; "
                                       "the offsets must start at 0, never decrease and end at "
                                       "the CONNECTIVITY size %zu", kw, i + 1, noff, off[i], b);
        }
        return DVR_OK;
    }
    /* the old layout */
    if (b < a)
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "%s %zu %zu: the size (point counts and ids) "
                               "cannot be less than the cell count", kw, a, b);
    snprintf(what, sizeof what, "%s", kw);
    if ((r = dvr_io__vtk_values(v, DVR_IO__VT_I32, b, NULL, &raw, what))) return r;
    dvr_io__vtk_metadata(v);
    v->off[slot] = (long long *)dvr__alloc_array(c->alloc, a + 1, sizeof(long long));
    if (!v->off[slot]) {
        dvr__free(c->alloc, raw);
        return dvr_io__oom(c, kw, a + 1, sizeof(long long));
    }
    v->conn[slot] = raw;         /* compacted in place: ids only */
    v->has_cells[slot] = 1;
    v->ncell[slot] = a;
    {
        size_t pos = 0, k = 0;
        for (i = 0; i < a; i++) {
            long long np = pos < b ? raw[pos] : -1;
            if (pos >= b || np < 0 || (uint64_t)np > b - pos - 1) {
                snprintf(what, sizeof what, "%s %zu %zu", kw, a, b);
                return dvr_io__err_file(c, DVR_ERROR_FORMAT, "%s (%s): cell %zu of %zu "
                                        "has %s%lld points, which runs past the size %zu (wrong "
                                        "counts?)", what, v->cells_place[slot], i, a,
                                        pos >= b ? "no room for its count: " : "", np, b);
            }
            v->off[slot][i] = (long long)k;
            memmove(raw + k, raw + pos + 1, (size_t)np * sizeof *raw);
            k += (size_t)np;
            pos += (size_t)np + 1;
        }
        v->off[slot][a] = (long long)k;
        if (pos != b)
            return dvr_io__err_file(c, DVR_ERROR_FORMAT, "%s %zu %zu (%s): the %zu cells use "
                                    "%zu of the %zu values (wrong counts?)", kw, a, b,
                                    v->cells_place[slot], a, pos, b);
        v->nconn[slot] = k;
    }
    return DVR_OK;
}

/* ---- VTK legacy: arrays of POINT_DATA, CELL_DATA and FIELD ------------------------- */
static void dvr_io__vtk_seen(dvr_io__vtk *v, const char *name)
{
    size_t used = strlen(v->seen);
    const char *where = v->section == 1 ? "point" : "cell";
    if (used + strlen(name) + 16 >= sizeof v->seen) {
        if (used + 5 < sizeof v->seen && (used < 4 || strcmp(v->seen + used - 3, "...")))
            strcat(v->seen, ", ...");
        return;
    }
    snprintf(v->seen + used, sizeof v->seen - used, "%s'%s' (%s)", used ? ", " : "", name, where);
}

/* One array of `tuples` x `comps` values: kept as the scalar if it is the
   one wanted, else skipped. by_default: it can be the default scalar. */
static dvr_result dvr_io__vtk_array(dvr_io__vtk *v, const char *kind, const char *name, int t,
                                       const char *tname, size_t comps, size_t tuples,
                                       int by_default)
{
    dvr_io__vtk_cand *cand = v->section == 1 ? &v->pt : v->section == 2 ? &v->cl : NULL;
    size_t count, i, k;
    char what[200];
    double *d = NULL;
    int named = v->want && !strcmp(name, v->want), take;
    dvr_result r;
    snprintf(what, sizeof what, "%s '%s'", kind, name);
    if ((r = dvr_io__count_mul(&v->c, tuples, comps, &count, what))) return r;
    if (cand) dvr_io__vtk_seen(v, name);
    if (cand && named && tuples != v->section_n)
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s has %zu tuples, but the %s has %zu",
                               what, tuples, v->section == 1 ? "POINT_DATA" : "CELL_DATA",
                               v->section_n);
    take = cand && !cand->set && tuples == v->section_n && t != DVR_IO__VT_STRING
           && (v->want ? named : by_default && comps == 1);
    if ((r = dvr_io__vtk_values(v, t, count, take ? &d : NULL, NULL, what))) return r;
    dvr_io__vtk_metadata(v);
    if (!take) return DVR_OK;
    if (comps > 1) {             /* the magnitude */
        for (i = 0; i < tuples; i++) {
            double s = 0;
            for (k = 0; k < comps; k++) s += d[i * comps + k] * d[i * comps + k];
            d[i] = sqrt(s);
        }
    }
    cand->v = d;
    cand->n = tuples;
    cand->set = 1;
    cand->dbl = t == DVR_IO__VT_F64;
    cand->comps = (int)comps;
    dvr_io__copy_name(cand->name, sizeof cand->name, name);
    dvr_io__copy_name(cand->type, sizeof cand->type, tname);
    return DVR_OK;
}

/* The name token of an array. */
static dvr_result dvr_io__vtk_array_name(dvr_io__vtk *v, char *name, size_t cap,
                                            const char *kw)
{
    char found[160];
    if (!dvr_io__next(&v->c)) {
        dvr_io__found(&v->c, found, sizeof found);
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "expected the array name after %s, found "
                               "%s", kw, found);
    }
    dvr_io__vtk_name(&v->c, name, cap);
    return DVR_OK;
}

/* FIELD name n, then n arrays "name comps tuples type" and their data. */
static dvr_result dvr_io__vtk_field(dvr_io__vtk *v)
{
    size_t n, i, comps, tuples;
    char name[128], tname[24], ctx[160];
    int t;
    dvr_result r;
    if ((r = dvr_io__vtk_array_name(v, name, sizeof name, "FIELD"))
        || (r = dvr_io__vtk_count(v, &n, "the array count after %s", "FIELD")))
        return r;
    if (!dvr_io__text_fits(&v->c, 4 * n))
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "FIELD %s: %zu arrays cannot fit in the "
                               "rest of the file", name, n);
    for (i = 0; i < n; i++) {
        if ((r = dvr_io__vtk_array_name(v, name, sizeof name, "FIELD"))) return r;
        if (!strcmp(name, "NULL_ARRAY")) continue;
        snprintf(ctx, sizeof ctx, "the FIELD array '%s'", name);
        if ((r = dvr_io__vtk_count(v, &comps, "the component count of %s", ctx))
            || (r = dvr_io__vtk_count(v, &tuples, "the tuple count of %s", ctx))
            || (r = dvr_io__vtk_type(v, &t, tname, sizeof tname, ctx)))
            return r;
        if (comps == 0)
            return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s has 0 components", ctx);
        if ((r = dvr_io__vtk_array(v, "FIELD array", name, t, tname, comps, tuples, 1))) return r;
    }
    return DVR_OK;
}

/* One attribute keyword of a POINT_DATA or CELL_DATA section (the token). */
static dvr_result dvr_io__vtk_attribute(dvr_io__vtk *v)
{
    dvr_io__cur *c = &v->c;
    char name[128], tname[24], kw[32];
    int t = 0;
    size_t n = v->section_n, comps = 0;
    dvr_result r;
    size_t i;
    if (!dvr_io__tok_str(c, kw, sizeof kw)) kw[0] = '\0';
    for (i = 0; kw[i]; i++)
        if (kw[i] >= 'a' && kw[i] <= 'z') kw[i] = (char)(kw[i] - 'a' + 'A');
    if (!strcmp(kw, "FIELD")) return dvr_io__vtk_field(v);
    if ((r = dvr_io__vtk_array_name(v, name, sizeof name, kw))) return r;
    if (!strcmp(kw, "SCALARS")) {
        dvr_io__cur peek;
        long long m = 1;
        if ((r = dvr_io__vtk_type(v, &t, tname, sizeof tname, "SCALARS"))) return r;
        peek = *c;
        if (dvr_io__next(&peek) && !dvr_io__tok_is(&peek, "LOOKUP_TABLE")) {
            if (!dvr_io__tok_int(&peek, &m) || m < 1 || m > 4) {
                char found[160];
                dvr_io__found(&peek, found, sizeof found);
                return dvr_io__err_tok(&peek, DVR_ERROR_FORMAT, "expected the component count "
                                       "(1 .. 4) or LOOKUP_TABLE after SCALARS %s %s, found %s",
                                       name, tname, found);
            }
            *c = peek;
        }
        if ((r = dvr_io__keyword(c, "LOOKUP_TABLE", " (SCALARS need one, e.g. 'LOOKUP_TABLE "
                                 "default')")))
            return r;
        if (!dvr_io__next(c)) {
            char found[160];
            dvr_io__found(c, found, sizeof found);
            return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected the table name after "
                                   "LOOKUP_TABLE, found %s", found);
        }
        return dvr_io__vtk_array(v, "SCALARS", name, t, tname, (size_t)m, n, 1);
    }
    if (!strcmp(kw, "COLOR_SCALARS")) {
        if ((r = dvr_io__vtk_count(v, &comps, "the component count of %s", "COLOR_SCALARS")))
            return r;
        return dvr_io__vtk_array(v, "COLOR_SCALARS", name, v->binary ? DVR_IO__VT_U8
                                 : DVR_IO__VT_F32, "unsigned_char", comps, n, 0);
    }
    if (!strcmp(kw, "LOOKUP_TABLE")) {
        size_t size;
        if ((r = dvr_io__vtk_count(v, &size, "the size of %s", "LOOKUP_TABLE"))) return r;
        return dvr_io__vtk_array(v, "LOOKUP_TABLE", name, v->binary ? DVR_IO__VT_U8
                                 : DVR_IO__VT_F32, "unsigned_char", 4, size, 0);
    }
    if (!strcmp(kw, "TEXTURE_COORDINATES")) {
        long long dim;
        if ((r = dvr_io__intf(c, 1, 3, &dim, "the dimension (1 .. 3) of TEXTURE_COORDINATES %s",
                              name)))
            return r;
        comps = (size_t)dim;
    } else if (!strcmp(kw, "VECTORS") || !strcmp(kw, "NORMALS")
              ) {
        comps = 3;
    } else if (!strcmp(kw, "TENSORS")) {
        comps = 9;
    } else if (!strcmp(kw, "TENSORS6")) {
        comps = 6;
    } else {                     /* GLOBAL_IDS, PEDIGREE_IDS, EDGE_FLAGS */
        comps = 1;
    }
    if ((r = dvr_io__vtk_type(v, &t, tname, sizeof tname, kw))) return r;
    return dvr_io__vtk_array(v, kw, name, t, tname, comps, n, 0);
}

/* ---- VTK legacy: the file ----------------------------------------------------------- */
/* What the parse allocated on the way (the mesh's arrays aside). */
static void dvr_io__vtk_free(dvr_io__vtk *v)
{
    const dvr_allocator *a = v->c.alloc;
    int k;
    dvr__free(a, v->pts);
    for (k = 0; k < 3; k++) dvr__free(a, v->axis[k]);
    for (k = 0; k < 4; k++) {
        dvr__free(a, v->off[k]);
        dvr__free(a, v->conn[k]);
    }
    dvr__free(a, v->types);
    dvr__free(a, v->pt.v);
    dvr__free(a, v->cl.v);
}

static const char *dvr_io__vtk_cell_name(long long t)
{
    switch (t) {
    case 1: return "vertex";
    case 2: return "poly_vertex";
    case 3: return "line";
    case 4: return "poly_line";
    case 5: return "triangle";
    case 6: return "triangle_strip";
    case 7: return "polygon";
    case 8: return "pixel";
    case 9: return "quad";
    case 10: return "tetra";
    case 11: return "voxel";
    case 12: return "hexahedron";
    case 13: return "wedge";
    case 14: return "pyramid";
    case 15: return "pentagonal_prism";
    case 16: return "hexagonal_prism";
    case 21: return "quadratic_edge";
    case 22: return "quadratic_triangle";
    case 23: return "quadratic_quad";
    case 24: return "quadratic_tetra";
    case 25: return "quadratic_hexahedron";
    case 26: return "quadratic_wedge";
    case 27: return "quadratic_pyramid";
    case 42: return "polyhedron";
    }
    return "not a VTK cell type this reader knows";
}

static const char *const dvr_io__vtk_ds_names[6] = { "?", "STRUCTURED_POINTS",
    "STRUCTURED_GRID", "RECTILINEAR_GRID", "UNSTRUCTURED_GRID", "POLYDATA" };

/* The points of the dataset as far as read (0: not known yet). */
static int dvr_io__vtk_points(const dvr_io__vtk *v, size_t *out)
{
    if (v->dataset == DVR_IO__DS_UGRID || v->dataset == DVR_IO__DS_POLY) {
        *out = v->npts;
        return v->has_pts;
    }
    if (!v->has_dims) return 0;
    *out = v->dims[0] * v->dims[1] * v->dims[2];   /* checked when read */
    return 1;
}

static int dvr_io__vtk_cells_known(const dvr_io__vtk *v, size_t *out)
{
    int k;
    switch (v->dataset) {
    case DVR_IO__DS_UGRID:
        *out = v->ncell[0];
        return v->has_cells[0];
    case DVR_IO__DS_POLY:
        *out = 0;
        for (k = 0; k < 4; k++) *out += v->ncell[k];
        return 1;
    default:
        if (!v->has_dims) return 0;
        *out = (v->dims[0] - 1) * (v->dims[1] - 1) * (v->dims[2] - 1);
        return 1;
    }
}

/* "# vtk DataFile Version x.y", the title, ASCII|BINARY, DATASET type. */
static dvr_result dvr_io__vtk_header(dvr_io__vtk *v)
{
    static const char magic[] = "# vtk DataFile Version";
    dvr_io__cur *c = &v->c;
    size_t len = 0, i, m = sizeof magic - 1;
    char line[96], found[160];
    int k;
    while (len < c->n && c->p[len] != '\n' && len + 1 < sizeof line) {
        line[len] = (char)c->p[len];
        len++;
    }
    line[len] = '\0';
    for (i = 0; i < len; i++)
        if ((unsigned char)line[i] < 0x20 && line[i] != '\r' && line[i] != '\t') line[i] = '?';
    if (len < m || memcmp(line, magic, m) != 0) {
        for (i = 0; i < len && i < m; i++) {
            if (dvr_io__lower((unsigned char)line[i]) != dvr_io__lower((unsigned char)magic[i]))
                break;
        }
        if (i < m || len < m) {
            if (len > 40) line[40] = '\0';
            return dvr__fail(c->err, DVR_ERROR_FORMAT, "%s: line 1: expected '%s x.y' (a VTK "
                                "legacy file), found '%s'", c->name, magic, c->n ? line : "");
        }
    }
    {
        const char *p = line + m;
        char *end;
        long a, b = 0;
        while (*p == ' ' || *p == '\t') p++;
        errno = 0;
        a = strtol(p, &end, 10);
        if (end == p || errno) a = -1;
        else if (*end == '.') {
            const char *q = end + 1;
            b = strtol(q, &end, 10);
            if (end == q) a = -1;
        }
        if (a < 0)
            return dvr__fail(c->err, DVR_ERROR_FORMAT, "%s: line 1: expected a version number "
                                "after '%s', found '%s'", c->name, magic, p);
        if (a < 1 || a > 5 || (a == 5 && b > 1))
            return dvr__fail(c->err, DVR_ERROR_UNSUPPORTED, "%s: line 1: VTK legacy version "
                                "%ld.%ld; this reader reads 1.0 .. 5.1", c->name, a, b);
        v->major = (int)a;
        v->minor = (int)b;
    }
    dvr_io__skip_line(c);        /* the version line */
    if (c->pos >= c->n)
        return dvr_io__err_here(c, DVR_ERROR_FORMAT, "expected the title line, found end of "
                                "file (truncated?)");
    dvr_io__skip_line(c);        /* the title, whatever it says */
    if (!dvr_io__next(c) || (!dvr_io__tok_is(c, "ASCII") && !dvr_io__tok_is(c, "BINARY"))) {
        dvr_io__found(c, found, sizeof found);
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected ASCII or BINARY (line 3 of a VTK "
                               "file), found %s", found);
    }
    v->binary = dvr_io__tok_is(c, "BINARY");
    if (!dvr_io__next(c) || !dvr_io__tok_is(c, "DATASET")) {
        dvr_io__found(c, found, sizeof found);
        return dvr_io__err_tok(c, dvr_io__tok_is(c, "FIELD") ? DVR_ERROR_UNSUPPORTED
                               : DVR_ERROR_FORMAT, "expected DATASET, found %s%s", found,
                               dvr_io__tok_is(c, "FIELD") ? " (a file of field data only has no "
                               "grid to render)" : "");
    }
    dvr_io__next(c);
    for (k = 1; k <= 5; k++)
        if (dvr_io__tok_is(c, dvr_io__vtk_ds_names[k])) {
            v->dataset = k;
            return DVR_OK;
        }
    dvr_io__found(c, found, sizeof found);
    return dvr_io__err_tok(c, c->tok ? DVR_ERROR_UNSUPPORTED : DVR_ERROR_FORMAT,
                           "expected the dataset type (STRUCTURED_POINTS, STRUCTURED_GRID, "
                           "RECTILINEAR_GRID, UNSTRUCTURED_GRID or POLYDATA), found %s", found);
}

/* DIMENSIONS nx ny nz */
static dvr_result dvr_io__vtk_dims(dvr_io__vtk *v)
{
    long long d[3];
    size_t n = 1;
    int k;
    dvr_result r;
    if (v->has_dims) return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "a second DIMENSIONS");
    for (k = 0; k < 3; k++)
        if ((r = dvr_io__intf(&v->c, 1, INT_MAX, &d[k], "DIMENSIONS value %d of 3 (points along "
                              "%c)", k + 1, 'x' + k)))
            return r;
    for (k = 0; k < 3; k++) {
        v->dims[k] = (size_t)d[k];
        if (!dvr__mul_size(n, v->dims[k], &n) || n > SIZE_MAX / 64)
            return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "DIMENSIONS %lld %lld %lld: more "
                                   "points than memory can address", d[0], d[1], d[2]);
    }
    if (d[0] < 2 || d[1] < 2 || d[2] < 2)
        return dvr_io__err_tok(&v->c, DVR_ERROR_UNSUPPORTED, "DIMENSIONS %lld %lld %lld: dvr "
                               "renders volumes, which need at least 2 points each way",
                               d[0], d[1], d[2]);
    v->has_dims = 1;
    return DVR_OK;
}

static dvr_result dvr_io__vtk_three(dvr_io__vtk *v, double out[3], int *has, const char *kw)
{
    int k;
    dvr_result r;
    if (*has) return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "a second %s", kw);
    for (k = 0; k < 3; k++)
        if ((r = dvr_io__realf(&v->c, &out[k], "%s value %d of 3", kw, k + 1))) return r;
    *has = 1;
    return DVR_OK;
}

/* POINTS n type */
static dvr_result dvr_io__vtk_points_kw(dvr_io__vtk *v)
{
    size_t n, count;
    int t;
    char tname[24];
    dvr_result r;
    if (v->has_pts) return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "a second POINTS section");
    if ((r = dvr_io__vtk_count(v, &n, "the point count after %s", "POINTS"))
        || (r = dvr_io__vtk_type(v, &t, tname, sizeof tname, "POINTS"))
        || (r = dvr_io__count_mul(&v->c, n, 3, &count, "POINTS")))
        return r;
    if (v->dataset == DVR_IO__DS_SGRID && v->has_dims
        && n != v->dims[0] * v->dims[1] * v->dims[2])
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "POINTS %zu, but DIMENSIONS %zu %zu %zu "
                               "make %zu points", n, v->dims[0], v->dims[1], v->dims[2],
                               v->dims[0] * v->dims[1] * v->dims[2]);
    if ((r = dvr_io__vtk_values(v, t, count, &v->pts, NULL, "POINTS"))) return r;
    dvr_io__vtk_metadata(v);
    v->npts = n;
    v->pts_dbl = t == DVR_IO__VT_F64;
    v->has_pts = 1;
    return DVR_OK;
}

/* X_COORDINATES n type (and Y, Z) */
static dvr_result dvr_io__vtk_axis(dvr_io__vtk *v, int a)
{
    static const char *const kw[3] = { "X_COORDINATES", "Y_COORDINATES", "Z_COORDINATES" };
    size_t n;
    int t;
    char tname[24];
    dvr_result r;
    if (v->has_axis[a]) return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "a second %s", kw[a]);
    if (!v->has_dims)
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s before DIMENSIONS", kw[a]);
    if ((r = dvr_io__vtk_count(v, &n, "the count after %s", kw[a]))) return r;
    if (n != v->dims[a])
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s %zu, but DIMENSIONS says %zu points "
                               "along %c", kw[a], n, v->dims[a], 'x' + a);
    if ((r = dvr_io__vtk_type(v, &t, tname, sizeof tname, kw[a]))
        || (r = dvr_io__vtk_values(v, t, n, &v->axis[a], NULL, kw[a])))
        return r;
    dvr_io__vtk_metadata(v);
    v->axis_n[a] = n;
    v->axis_dbl[a] = t == DVR_IO__VT_F64;
    v->has_axis[a] = 1;
    return DVR_OK;
}

/* CELL_TYPES n */
static dvr_result dvr_io__vtk_types(dvr_io__vtk *v)
{
    size_t n;
    dvr_result r;
    if (v->has_types) return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "a second CELL_TYPES");
    dvr_io__place(&v->c, v->c.tok_pos, v->c.tok_line, v->types_place, sizeof v->types_place);
    if ((r = dvr_io__vtk_count(v, &n, "the count after %s", "CELL_TYPES"))) return r;
    if (v->has_cells[0] && n != v->ncell[0])
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "CELL_TYPES %zu, but CELLS has %zu cells",
                               n, v->ncell[0]);
    if ((r = dvr_io__vtk_values(v, DVR_IO__VT_I32, n, NULL, &v->types, "CELL_TYPES"))) return r;
    dvr_io__vtk_metadata(v);
    v->ntypes = n;
    v->has_types = 1;
    return DVR_OK;
}

/* The geometry keyword in the token, for the dataset; 0 in *known if it is none. */
static dvr_result dvr_io__vtk_geometry(dvr_io__vtk *v, int *known)
{
    dvr_io__cur *c = &v->c;
    int ds = v->dataset, k;
    *known = 1;
    if (dvr_io__tok_is(c, "FIELD")) return dvr_io__vtk_field(v);
    if (ds != DVR_IO__DS_UGRID && ds != DVR_IO__DS_POLY && dvr_io__tok_is(c, "DIMENSIONS"))
        return dvr_io__vtk_dims(v);
    if (ds != DVR_IO__DS_POINTS && ds != DVR_IO__DS_RGRID && dvr_io__tok_is(c, "POINTS"))
        return dvr_io__vtk_points_kw(v);
    if (ds == DVR_IO__DS_POINTS) {
        if (dvr_io__tok_is(c, "ORIGIN"))
            return dvr_io__vtk_three(v, v->origin, &v->has_origin, "ORIGIN");
        if (dvr_io__tok_is(c, "SPACING") || dvr_io__tok_is(c, "ASPECT_RATIO"))
            return dvr_io__vtk_three(v, v->spacing, &v->has_spacing, dvr_io__tok_is(c, "SPACING")
                                     ? "SPACING" : "ASPECT_RATIO");
    }
    if (ds == DVR_IO__DS_RGRID) {
        if (dvr_io__tok_is(c, "X_COORDINATES")) return dvr_io__vtk_axis(v, 0);
        if (dvr_io__tok_is(c, "Y_COORDINATES")) return dvr_io__vtk_axis(v, 1);
        if (dvr_io__tok_is(c, "Z_COORDINATES")) return dvr_io__vtk_axis(v, 2);
    }
    if (ds == DVR_IO__DS_UGRID) {
        if (dvr_io__tok_is(c, "CELLS")) {
            dvr_result r = dvr_io__vtk_cells(v, 0, "CELLS");
            if (r == DVR_OK && v->has_types && v->ntypes != v->ncell[0])
                return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "CELLS has %zu cells, but CELL_TYPES "
                                       "has %zu", v->ncell[0], v->ntypes);
            return r;
        }
        if (dvr_io__tok_is(c, "CELL_TYPES")) return dvr_io__vtk_types(v);
    }
    if (ds == DVR_IO__DS_POLY)
        for (k = 0; k < 4; k++)
            if (dvr_io__tok_is(c, dvr_io__poly_kw[k]))
                return dvr_io__vtk_cells(v, k, dvr_io__poly_kw[k]);
    *known = 0;
    return DVR_OK;
}

/* POINT_DATA n or CELL_DATA n (the token). */
static dvr_result dvr_io__vtk_section(dvr_io__vtk *v, int section, int *done)
{
    const char *kw = section == 1 ? "POINT_DATA" : "CELL_DATA";
    size_t n, want;
    dvr_result r;
    if (done[section])
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "a second %s section", kw);
    if ((r = dvr_io__vtk_count(v, &n, "the count after %s", kw))) return r;
    if (!(section == 1 ? dvr_io__vtk_points(v, &want) : dvr_io__vtk_cells_known(v, &want)))
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s before the %s it belongs to", kw,
                               section == 1 ? (v->dataset == DVR_IO__DS_UGRID
                                               || v->dataset == DVR_IO__DS_POLY ? "POINTS"
                                               : "DIMENSIONS")
                               : (v->dataset == DVR_IO__DS_UGRID ? "CELLS" : "DIMENSIONS"));
    if (n != want)
        return dvr_io__err_tok(&v->c, DVR_ERROR_FORMAT, "%s %zu, but the %s has %zu %s", kw, n,
                               dvr_io__vtk_ds_names[v->dataset], want,
                               section == 1 ? "points" : "cells");
    v->section = section;
    v->section_n = n;
    done[section] = 1;
    return DVR_OK;
}

/* Each point: the mean of the finite values of the (up to 8) cells around it. */
static double *dvr_io__cells_to_points(const dvr_io__cur *c, const double *cv, size_t ni,
                                       size_t nj, size_t nk)
{
    size_t n = ni * nj * nk, i, j, k;
    double *s = (double *)dvr__alloc_array(c->alloc, n, sizeof *s);
    unsigned char *cnt = (unsigned char *)dvr__alloc_array(c->alloc, n, 1);
    if (!s || !cnt) {
        dvr__free(c->alloc, s);
        dvr__free(c->alloc, cnt);
        return NULL;
    }
    memset(cnt, 0, n);
    for (i = 0; i < n; i++) s[i] = 0;
    for (k = 0; k + 1 < nk; k++)
        for (j = 0; j + 1 < nj; j++)
            for (i = 0; i + 1 < ni; i++) {
                double val = cv[i + (ni - 1) * (j + (nj - 1) * k)];
                int a;
                if (!isfinite(val)) continue;
                for (a = 0; a < 8; a++) {
                    size_t p = (i + (size_t)(a & 1)) + ni * ((j + (size_t)(a >> 1 & 1))
                                                             + nj * (k + (size_t)(a >> 2)));
                    s[p] += val;
                    cnt[p]++;
                }
            }
    for (i = 0; i < n; i++) s[i] = cnt[i] ? s[i] / cnt[i] : NAN;
    dvr__free(c->alloc, cnt);
    return s;
}

/* "line 7" or "byte offset 123" of a keyword seen earlier. */
static void dvr_io__vtk_kw_place(const dvr_io__vtk *v, int slot, char *buf, size_t cap)
{
    dvr_io__copy_name(buf, cap, v->cells_place[slot]);
}

/* UNSTRUCTURED_GRID: every cell's type, point count and indices. */
static dvr_result dvr_io__vtk_check_cells(dvr_io__vtk *v, dvr_io_mesh *out)
{
    dvr_io__cur *c = &v->c;
    size_t nc = v->ncell[0], n, i;
    const long long *o = v->off[0], *cn = v->conn[0];
    char place[64];
    dvr_result r;
    int k;
    n = v->npts;
    dvr_io__vtk_kw_place(v, 0, place, sizeof place);
    if ((r = dvr_io__check_sizes(c, n, nc, "points", "cells"))) return r;
    for (i = 0; i < nc; i++) {
        long long t = v->types[i], np = o[i + 1] - o[i], want;
        long long j;
        switch (t) {
        case DVR_CELL_TETRA: want = 4; k = 0; break;
        case DVR_CELL_HEXAHEDRON: want = 8; k = 1; break;
        case DVR_CELL_WEDGE: want = 6; k = 2; break;
        case DVR_CELL_PYRAMID: want = 5; k = 3; break;
        default:
            return dvr_io__err_file(c, DVR_ERROR_UNSUPPORTED, "cell %zu (0-based) has VTK cell "
                                    "type %lld (%s) in CELL_TYPES (%s); dvr reads 10 (tetra), "
                                    "12 (hexahedron), 13 (wedge) and 14 (pyramid)", i, t,
                                    dvr_io__vtk_cell_name(t), v->types_place);
        }
        if (np != want)
            return dvr_io__err_file(c, DVR_ERROR_FORMAT, "cell %zu (0-based) is a %s (type "
                                    "%lld) with %lld points in CELLS (%s); a %s has %lld", i,
                                    dvr_io__vtk_cell_name(t), t, np, place,
                                    dvr_io__vtk_cell_name(t), want);
        for (j = o[i]; j < o[i + 1]; j++)
            if (cn[j] < 0 || (uint64_t)cn[j] >= n)
                return dvr_io__err_file(c, DVR_ERROR_FORMAT, "cell %zu (0-based), point %lld "
                                        "has index %lld in CELLS (%s); expected 0 .. %zu", i,
                                        j - o[i] + 1, cn[j], place, n - 1);
        out->cell_type_counts[k]++;
    }
    return DVR_OK;
}

/* ---- VTK legacy: from what was read to the mesh ------------------------------ */
/* The geometry each dataset needs is there. */
static dvr_result dvr_io__vtk_require(dvr_io__vtk *v)
{
    dvr_io__cur *c = &v->c;
    int ds = v->dataset, k;
    const char *dsn = dvr_io__vtk_ds_names[ds];
    if ((ds == DVR_IO__DS_POINTS || ds == DVR_IO__DS_SGRID || ds == DVR_IO__DS_RGRID)
        && !v->has_dims)
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "a %s needs DIMENSIONS; the file has none",
                                dsn);
    if ((ds == DVR_IO__DS_SGRID || ds == DVR_IO__DS_UGRID || ds == DVR_IO__DS_POLY)
        && !v->has_pts)
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "a %s needs POINTS; the file has none", dsn);
    if (ds == DVR_IO__DS_SGRID && v->npts != v->dims[0] * v->dims[1] * v->dims[2])
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "POINTS %zu, but DIMENSIONS %zu %zu %zu make "
                                "%zu points", v->npts, v->dims[0], v->dims[1], v->dims[2],
                                v->dims[0] * v->dims[1] * v->dims[2]);
    if (ds == DVR_IO__DS_RGRID)
        for (k = 0; k < 3; k++)
            if (!v->has_axis[k])
                return dvr_io__err_file(c, DVR_ERROR_FORMAT, "a RECTILINEAR_GRID needs "
                                        "X_COORDINATES, Y_COORDINATES and Z_COORDINATES; %c is "
                                        "missing", 'X' + k);
    if (ds == DVR_IO__DS_UGRID && (!v->has_cells[0] || !v->has_types))
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "an UNSTRUCTURED_GRID needs CELLS and "
                                "CELL_TYPES; %s is missing", v->has_cells[0] ? "CELL_TYPES"
                                : "CELLS");
    return DVR_OK;
}

/* The scalar array of a volume: the one asked for, else the first point
   array, else the first cell array. */
static dvr_result dvr_io__vtk_scalar(dvr_io__vtk *v, dvr_io__vtk_cand **out)
{
    dvr_io__vtk_cand *cand = v->pt.set ? &v->pt : v->cl.set ? &v->cl : NULL;
    *out = cand;
    if (!cand && v->want)
        return dvr_io__err_file(&v->c, DVR_ERROR_INVALID_ARGUMENT, "no POINT_DATA or CELL_DATA "
                                "array named '%s' (the arrays: %s)", v->want,
                                v->seen[0] ? v->seen : "none");
    if (!cand)
        return dvr_io__err_file(&v->c, DVR_ERROR_UNSUPPORTED, "no scalar to render: no "
                                "one-component SCALARS or FIELD array in the POINT_DATA or "
                                "CELL_DATA (the arrays: %s)", v->seen[0] ? v->seen : "none");
    return DVR_OK;
}

/* STRUCTURED_POINTS: the three axes from ORIGIN and SPACING. */
static dvr_result dvr_io__vtk_axes_from_spacing(dvr_io__vtk *v, dvr_io_mesh *out, int dbl)
{
    double org[3] = { 0, 0, 0 }, sp[3] = { 1, 1, 1 };
    void *ax[3];
    size_t i;
    int k;
    for (k = 0; k < 3; k++) {
        if (v->has_origin) org[k] = v->origin[k];
        if (v->has_spacing) sp[k] = v->spacing[k];
        if (!isfinite(org[k]) || !isfinite(sp[k]) || sp[k] == 0)
            return dvr_io__err_file(&v->c, DVR_ERROR_FORMAT, "ORIGIN %g and spacing %g along "
                                    "%c: expected finite numbers and a spacing other "
                                    "than 0", org[k], sp[k], 'x' + k);
    }
    for (k = 0; k < 3; k++) {
        size_t m = v->dims[k];
        ax[k] = dvr__alloc_array(v->c.alloc, m, dbl ? sizeof(double) : sizeof(float));
        if (!ax[k]) continue;
        for (i = 0; i < m; i++) {
            double val = org[k] + (double)i * sp[k];
            if (dbl) ((double *)ax[k])[i] = val;
            else ((float *)ax[k])[i] = (float)val;
        }
    }
    out->x = ax[0];
    out->y = ax[1];
    out->z = ax[2];
    return DVR_OK;
}

/* STRUCTURED_POINTS, STRUCTURED_GRID, RECTILINEAR_GRID. */
static dvr_result dvr_io__vtk_build_structured(dvr_io__vtk *v, const dvr_io__vtk_cand *cand,
                                               dvr_io_mesh *out)
{
    dvr_io__cur *c = &v->c;
    dvr_grid *g = &out->grid;
    int ds = v->dataset, dbl = cand->dbl;
    size_t ni = v->dims[0], nj = v->dims[1], nk = v->dims[2], n = ni * nj * nk;
    double *sv = cand->v;
    dvr_result r;
    if (ds == DVR_IO__DS_SGRID) dbl = dbl || v->pts_dbl;
    if (ds == DVR_IO__DS_RGRID) dbl = dbl || v->axis_dbl[0] || v->axis_dbl[1] || v->axis_dbl[2];
    if (out->scalar_from_cells && !(sv = dvr_io__cells_to_points(c, cand->v, ni, nj, nk)))
        return dvr_io__oom(c, "the point values", n, sizeof(double));
    out->scalar = dvr_io__reals(c, sv, n, 1, dbl);
    if (sv != cand->v) dvr__free(c->alloc, sv);
    if (ds == DVR_IO__DS_SGRID) {
        out->x = dvr_io__reals(c, v->pts, n, 3, dbl);
        out->y = dvr_io__reals(c, v->pts + 1, n, 3, dbl);
        out->z = dvr_io__reals(c, v->pts + 2, n, 3, dbl);
    } else if (ds == DVR_IO__DS_RGRID) {
        out->x = dvr_io__reals(c, v->axis[0], ni, 1, dbl);
        out->y = dvr_io__reals(c, v->axis[1], nj, 1, dbl);
        out->z = dvr_io__reals(c, v->axis[2], nk, 1, dbl);
    } else if ((r = dvr_io__vtk_axes_from_spacing(v, out, dbl))) {
        return r;
    }
    if (!out->x || !out->y || !out->z || !out->scalar)
        return dvr_io__oom(c, "the grid", n, 32);
    memset(g, 0, sizeof *g);
    g->kind = ds == DVR_IO__DS_SGRID ? DVR_GRID_CURVILINEAR : DVR_GRID_RECTILINEAR;
    g->type = dbl ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32;
    g->ni = (int)ni;
    g->nj = (int)nj;
    g->nk = (int)nk;
    g->x = out->x;
    g->y = out->y;
    g->z = out->z;
    g->scalar = out->scalar;
    snprintf(out->summary, sizeof out->summary, "VTK %d.%d %s %s: %zu x %zu x %zu points; "
             "scalar '%s' (%s data, %s%s)", v->major, v->minor, v->binary ? "BINARY" : "ASCII",
             dvr_io__vtk_ds_names[ds], ni, nj, nk, cand->name,
             out->scalar_from_cells ? "cell" : "point", cand->type,
             cand->comps > 1 ? ", magnitude" : "");
    return DVR_OK;
}

/* UNSTRUCTURED_GRID (its cells checked already). */
static dvr_result dvr_io__vtk_build_unstructured(dvr_io__vtk *v, const dvr_io__vtk_cand *cand,
                                                 dvr_io_mesh *out)
{
    dvr_io__cur *c = &v->c;
    size_t nc = v->ncell[0], total = v->nconn[0], off = 0, n = v->npts, i;
    const long long *o = v->off[0], *cn = v->conn[0];
    int dbl = cand->dbl || v->pts_dbl, is64 = dvr_io__index_is64(n);
    out->x = dvr_io__reals(c, v->pts, n, 3, dbl);
    out->y = dvr_io__reals(c, v->pts + 1, n, 3, dbl);
    out->z = dvr_io__reals(c, v->pts + 2, n, 3, dbl);
    out->scalar = dvr_io__reals(c, cand->v, cand->n, 1, dbl);
    out->cells = dvr__alloc_array(c->alloc, total, is64 ? 8 : 4);
    out->cell_types = (unsigned char *)dvr__alloc_array(c->alloc, nc, 1);
    if (!out->x || !out->y || !out->z || !out->scalar || !out->cells || !out->cell_types)
        return dvr_io__oom(c, "the grid", n + total, 32);
    for (i = 0; i < nc; i++) {
        long long j;
        out->cell_types[i] = (unsigned char)v->types[i];
        for (j = o[i]; j < o[i + 1]; j++) dvr_io__idx_set(out->cells, is64, off++, cn[j]);
    }
    dvr_io__grid_unstructured(out, n, nc, dbl, is64);
    snprintf(out->summary, sizeof out->summary, "VTK %d.%d %s %s: %zu points, %zu cells (%zu "
             "tetra, %zu hexahedra, %zu wedges, %zu pyramids); scalar '%s' (%s data, %s%s)",
             v->major, v->minor, v->binary ? "BINARY" : "ASCII",
             dvr_io__vtk_ds_names[v->dataset], n, nc, out->cell_type_counts[0],
             out->cell_type_counts[1], out->cell_type_counts[2], out->cell_type_counts[3],
             cand->name, out->scalar_from_cells ? "cell" : "point", cand->type,
             cand->comps > 1 ? ", magnitude" : "");
    return DVR_OK;
}

/* POLYDATA: checks the POLYGONS and TRIANGLE_STRIPS (slots 2, 3) and
   counts their triangles and cells. */
static dvr_result dvr_io__vtk_count_polygons(dvr_io__vtk *v, size_t *ntri, size_t *npoly)
{
    size_t n = v->npts, i;
    char place[64];
    int slot;
    *ntri = *npoly = 0;
    for (slot = 2; slot < 4; slot++) {
        const long long *o = v->off[slot], *cn = v->conn[slot];
        dvr_io__vtk_kw_place(v, slot, place, sizeof place);
        for (i = 0; i < v->ncell[slot]; i++) {
            long long np = o[i + 1] - o[i], j;
            if (np < 3)
                return dvr_io__err_file(&v->c, DVR_ERROR_FORMAT, "%s (%s): cell %zu (0-based) "
                                        "has %lld points; a %s needs at least 3",
                                        dvr_io__poly_kw[slot], place, i, np,
                                        slot == 2 ? "polygon" : "triangle strip");
            for (j = o[i]; j < o[i + 1]; j++)
                if (cn[j] < 0 || (uint64_t)cn[j] >= n)
                    return dvr_io__err_file(&v->c, DVR_ERROR_FORMAT, "%s (%s): cell %zu "
                                            "(0-based), point %lld has index %lld; expected 0 "
                                            ".. %zu", dvr_io__poly_kw[slot], place, i,
                                            j - o[i] + 1, cn[j], n ? n - 1 : 0);
            *ntri += (size_t)np - 2;
            (*npoly)++;
        }
    }
    return DVR_OK;
}

/* POLYDATA: a surface from POLYGONS (fans) and TRIANGLE_STRIPS. */
static dvr_result dvr_io__vtk_build_polydata(dvr_io__vtk *v, dvr_io_mesh *out)
{
    dvr_io__cur *c = &v->c;
    size_t n = v->npts, ntri, npoly, t = 0, i;
    int dbl = v->pts_dbl, is64 = dvr_io__index_is64(n), slot;
    dvr_result r;
    if ((r = dvr_io__vtk_count_polygons(v, &ntri, &npoly))) return r;
    if (ntri == 0)
        return dvr_io__err_file(c, DVR_ERROR_FORMAT, "a POLYDATA surface needs POLYGONS or "
                                "TRIANGLE_STRIPS; the file has none");
    if ((r = dvr_io__check_sizes(c, n, ntri, "points", "triangles"))) return r;
    out->x = dvr_io__reals(c, v->pts, n, 3, dbl);
    out->y = dvr_io__reals(c, v->pts + 1, n, 3, dbl);
    out->z = dvr_io__reals(c, v->pts + 2, n, 3, dbl);
    out->triangles = dvr__alloc_array(c->alloc, ntri, 3 * (size_t)(is64 ? 8 : 4));
    if (!out->x || !out->y || !out->z || !out->triangles)
        return dvr_io__oom(c, "the surface", n + ntri, 32);
    for (slot = 2; slot < 4; slot++) {
        const long long *o = v->off[slot], *cn = v->conn[slot];
        for (i = 0; i < v->ncell[slot]; i++) {
            long long np = o[i + 1] - o[i], j;
            const long long *p = cn + o[i];
            for (j = 2; j < np; j++, t++) {
                long long a = p[0], b = p[j - 1], d = p[j];
                if (slot == 3) {     /* strip: alternate the winding */
                    a = (j & 1) ? p[j - 1] : p[j - 2];
                    b = (j & 1) ? p[j - 2] : p[j - 1];
                }
                dvr_io__idx_set(out->triangles, is64, 3 * t, a);
                dvr_io__idx_set(out->triangles, is64, 3 * t + 1, b);
                dvr_io__idx_set(out->triangles, is64, 3 * t + 2, d);
            }
        }
    }
    dvr_io__grid_surface(out, n, ntri, dbl, is64);
    snprintf(out->summary, sizeof out->summary, "VTK %d.%d %s POLYDATA: %zu points, %zu "
             "polygons and strips, %zu triangles", v->major, v->minor,
             v->binary ? "BINARY" : "ASCII", n, npoly, ntri);
    return DVR_OK;
}

/* Everything read: make the mesh. */
static dvr_result dvr_io__vtk_build(dvr_io__vtk *v, dvr_io_mesh *out)
{
    dvr_io__vtk_cand *cand = NULL;
    int ds = v->dataset;
    dvr_result r;
    if ((r = dvr_io__vtk_require(v))) return r;
    if (ds == DVR_IO__DS_UGRID && (r = dvr_io__vtk_check_cells(v, out))) return r;
    if (ds != DVR_IO__DS_POLY && (r = dvr_io__vtk_scalar(v, &cand))) return r;
    out->format = DVR_IO_FORMAT_VTK;
    dvr_io__copy_name(out->dataset, sizeof out->dataset, dvr_io__vtk_ds_names[ds]);
    if (ds == DVR_IO__DS_POLY) return dvr_io__vtk_build_polydata(v, out);
    dvr_io__copy_name(out->scalar_name, sizeof out->scalar_name, cand->name);
    out->scalar_from_cells = cand == &v->cl;
    out->scalar_components = cand->comps;
    if (ds == DVR_IO__DS_UGRID) return dvr_io__vtk_build_unstructured(v, cand, out);
    return dvr_io__vtk_build_structured(v, cand, out);
}

/* The attribute keywords of a POINT_DATA or CELL_DATA section. */
static const char *const dvr_io__vtk_attributes[] = {
    "SCALARS", "COLOR_SCALARS", "LOOKUP_TABLE", "VECTORS", "NORMALS", "TEXTURE_COORDINATES",
    "TENSORS", "TENSORS6", "GLOBAL_IDS", "PEDIGREE_IDS", "EDGE_FLAGS", "FIELD"
};

/* The keyword in the token, in the geometry part or a data section. */
static dvr_result dvr_io__vtk_keyword(dvr_io__vtk *v, int *done)
{
    /* what a dataset's geometry part may hold, for the message */
    static const char *const expect[6] = { "",
        "DIMENSIONS, ORIGIN, SPACING, ASPECT_RATIO",
        "DIMENSIONS, POINTS",
        "DIMENSIONS, X_COORDINATES, Y_COORDINATES, Z_COORDINATES",
        "POINTS, CELLS, CELL_TYPES",
        "POINTS, VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS" };
    dvr_io__cur *c = &v->c;
    char found[160];
    size_t i;
    int known = 0;
    dvr_result r;
    if (dvr_io__tok_is(c, "POINT_DATA")) return dvr_io__vtk_section(v, 1, done);
    if (dvr_io__tok_is(c, "CELL_DATA")) return dvr_io__vtk_section(v, 2, done);
    if (v->section == 0) {
        r = dvr_io__vtk_geometry(v, &known);
        if (r != DVR_OK || known) return r;
        dvr_io__found(c, found, sizeof found);
        return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected a keyword of a %s (%s, FIELD, "
                               "POINT_DATA or CELL_DATA), found %s",
                               dvr_io__vtk_ds_names[v->dataset], expect[v->dataset], found);
    }
    for (i = 0; i < sizeof dvr_io__vtk_attributes / sizeof dvr_io__vtk_attributes[0]; i++)
        if (dvr_io__tok_is(c, dvr_io__vtk_attributes[i])) return dvr_io__vtk_attribute(v);
    dvr_io__found(c, found, sizeof found);
    return dvr_io__err_tok(c, DVR_ERROR_FORMAT, "expected an attribute of the %s (SCALARS, "
                           "VECTORS, NORMALS, TENSORS, TEXTURE_COORDINATES, COLOR_SCALARS, "
                           "LOOKUP_TABLE, FIELD, ...) or POINT_DATA/CELL_DATA, found %s",
                           v->section == 1 ? "POINT_DATA" : "CELL_DATA", found);
}

static dvr_result dvr_io__parse_vtk(const dvr_io__cur *c, const char *array, dvr_io_mesh *out)
{
    dvr_io__vtk *v;
    int done[3] = { 0, 0, 0 };
    dvr_result r;
    v = (dvr_io__vtk *)dvr__alloc(c->alloc, sizeof *v);   /* about 2 KB: not on the stack */
    if (!v) return dvr__fail(c->err, DVR_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(v, 0, sizeof *v);
    v->c = *c;
    v->want = array && *array ? array : NULL;
    r = dvr_io__vtk_header(v);
    while (r == DVR_OK && dvr_io__next(&v->c)) r = dvr_io__vtk_keyword(v, done);
    if (r == DVR_OK) r = dvr_io__vtk_build(v, out);
    dvr_io__vtk_free(v);
    dvr__free(c->alloc, v);
    return r;
}

/* ---- surfaces: VTK POLYDATA or OFF ------------------------------------------- */
static dvr_result dvr_io__parse_surface(dvr_io__cur *c, dvr_io_mesh *out)
{
    dvr_result r;
    if (c->n < 5 || memcmp(c->p, "# vtk", 5)) return dvr_io__parse_off(c, out);
    r = dvr_io__parse_vtk(c, NULL, out);
    if (r == DVR_OK && out->grid.kind != DVR_GRID_SURFACE)
        return dvr__fail(c->err, DVR_ERROR_FORMAT, "%s: a VTK %s, not POLYDATA: a surface is a "
                         "POLYDATA file (or OFF)", c->name, out->dataset);
    if (r == DVR_ERROR_UNSUPPORTED && c->err && strstr(c->err->message, "no scalar to render"))
        /* a volume without data: still not a surface */
        return dvr__fail(c->err, DVR_ERROR_FORMAT, "%s: not a POLYDATA file: a surface is a VTK "
                         "POLYDATA file (or OFF)", c->name);
    return r;
}

/* ---- >>io-impl-mesh-api: the entry points of the mesh readers -------------- */
DVR_DEF void dvr_io_mesh_free(dvr_io_mesh *m)
{
    dvr_allocator a;
    if (!m) return;
    a = m->allocator;
    dvr__free(&a, m->x);
    dvr__free(&a, m->y);
    dvr__free(&a, m->z);
    dvr__free(&a, m->scalar);
    dvr__free(&a, m->cells);
    dvr__free(&a, m->cell_types);
    dvr__free(&a, m->triangles);
    memset(m, 0, sizeof *m);
}

DVR_DEF dvr_result dvr_io_parse(const void *data, size_t size, const char *name,
                                dvr_io_format format, const dvr_io_options *options,
                                dvr_io_mesh *out, dvr_error *err)
{
    static const dvr_io_options defaults = { { NULL, NULL, NULL }, NULL, DVR_IO_UGRID_DISTANCE };
    const dvr_io_options *o = options ? options : &defaults;
    dvr_io__cur c;
    dvr_result r;
    if (!out) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "no output mesh given");
    memset(out, 0, sizeof *out);
    if ((r = dvr_io__check_allocator(&o->allocator, "dvr_io_options.allocator", err))) return r;
    out->allocator = o->allocator;
    dvr_io__cur_init(&c, data, size, name, &out->allocator, err);
    switch (format) {
    case DVR_IO_FORMAT_VTK: r = dvr_io__parse_vtk(&c, o->array, out); break;
    case DVR_IO_FORMAT_TET_OFF: r = dvr_io__parse_tet_off(&c, out); break;
    case DVR_IO_FORMAT_OFF: r = dvr_io__parse_off(&c, out); break;
    case DVR_IO_FORMAT_UGRID: r = dvr_io__parse_ugrid(&c, o->ugrid_scalar, out); break;
    case DVR_IO_FORMAT_SURFACE: r = dvr_io__parse_surface(&c, out); break;
    default:
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_io_parse: format %d is not a "
                         "dvr_io_format (VTK, TET_OFF, OFF, UGRID or SURFACE)", (int)format);
    }
    if (r != DVR_OK) dvr_io_mesh_free(out);   /* what the reader made before it failed */
    return r == DVR_OK ? dvr__ok(err) : r;    /* success clears err, as in dvr.h */
}

DVR_DEF dvr_result dvr_io_vtk_parse(const void *data, size_t size, const char *name,
                                    const char *array, dvr_io_mesh *out, dvr_error *err)
{
    dvr_io_options o;
    memset(&o, 0, sizeof o);
    o.array = array;
    return dvr_io_parse(data, size, name, DVR_IO_FORMAT_VTK, &o, out, err);
}

DVR_DEF dvr_result dvr_io_tet_off_parse(const void *data, size_t size, const char *name,
                                        dvr_io_mesh *out, dvr_error *err)
{
    return dvr_io_parse(data, size, name, DVR_IO_FORMAT_TET_OFF, NULL, out, err);
}

DVR_DEF dvr_result dvr_io_off_parse(const void *data, size_t size, const char *name,
                                    dvr_io_mesh *out, dvr_error *err)
{
    return dvr_io_parse(data, size, name, DVR_IO_FORMAT_OFF, NULL, out, err);
}

DVR_DEF dvr_result dvr_io_ugrid_parse(const void *data, size_t size, const char *name,
                                      dvr_io_ugrid_scalar scalar, dvr_io_mesh *out,
                                      dvr_error *err)
{
    dvr_io_options o;
    memset(&o, 0, sizeof o);
    o.ugrid_scalar = scalar;
    return dvr_io_parse(data, size, name, DVR_IO_FORMAT_UGRID, &o, out, err);
}

DVR_DEF dvr_result dvr_io_surface_parse(const void *data, size_t size, const char *name,
                                        dvr_io_mesh *out, dvr_error *err)
{
    return dvr_io_parse(data, size, name, DVR_IO_FORMAT_SURFACE, NULL, out, err);
}

#ifndef DVR_NO_STDIO
DVR_DEF dvr_result dvr_io_read(const char *path, dvr_io_format format,
                               const dvr_io_options *options, dvr_io_mesh *out,
                               dvr_error *err)
{
    static const dvr_allocator none = { NULL, NULL, NULL };
    const dvr_allocator *a = options ? &options->allocator : &none;
    unsigned char *data;
    size_t size;
    dvr_result r;
    if (!out) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "no output mesh given");
    memset(out, 0, sizeof *out);
    if ((r = dvr_io__check_allocator(a, "dvr_io_options.allocator", err))
        || (r = dvr_io__read_whole(path, a, &data, &size, err)))
        return r;
    r = dvr_io_parse(data, size, path, format, options, out, err);
    dvr__free(a, data);
    return r;
}

DVR_DEF dvr_result dvr_io_vtk_read(const char *path, const char *array, dvr_io_mesh *out,
                                   dvr_error *err)
{
    dvr_io_options o;
    memset(&o, 0, sizeof o);
    o.array = array;
    return dvr_io_read(path, DVR_IO_FORMAT_VTK, &o, out, err);
}

DVR_DEF dvr_result dvr_io_tet_off_read(const char *path, dvr_io_mesh *out, dvr_error *err)
{
    return dvr_io_read(path, DVR_IO_FORMAT_TET_OFF, NULL, out, err);
}

DVR_DEF dvr_result dvr_io_off_read(const char *path, dvr_io_mesh *out, dvr_error *err)
{
    return dvr_io_read(path, DVR_IO_FORMAT_OFF, NULL, out, err);
}

DVR_DEF dvr_result dvr_io_ugrid_read(const char *path, dvr_io_ugrid_scalar scalar,
                                     dvr_io_mesh *out, dvr_error *err)
{
    dvr_io_options o;
    memset(&o, 0, sizeof o);
    o.ugrid_scalar = scalar;
    return dvr_io_read(path, DVR_IO_FORMAT_UGRID, &o, out, err);
}

DVR_DEF dvr_result dvr_io_surface_read(const char *path, dvr_io_mesh *out, dvr_error *err)
{
    return dvr_io_read(path, DVR_IO_FORMAT_SURFACE, NULL, out, err);
}
#endif

DVR_DEF int dvr_io_ugrid_scalar_from_name(const char *name, dvr_io_ugrid_scalar *out)
{
    if (!name) return 0;
    if (!strcmp(name, "x")) *out = DVR_IO_UGRID_X;
    else if (!strcmp(name, "y")) *out = DVR_IO_UGRID_Y;
    else if (!strcmp(name, "z")) *out = DVR_IO_UGRID_Z;
    else if (!strcmp(name, "distance")) *out = DVR_IO_UGRID_DISTANCE;
    else return 0;
    return 1;
}

/* ---- >>io-impl-plot3d ---------------------------------------------------- */
/* The Plot3D reader. A Plot3D file does not say which
   variant it is, so the reader tries them all. Data flow, in the order of
   the code below:

     1. input layer     dvr_io__p3d_in reads "records" whatever the encoding:
                        a run of bytes (C binary), a Fortran record between
                        markers (with subrecords), or a count of numbers
                        (ASCII, through the tokenizer dvr_io__p3d_tok).
     2. the walk        dvr_io__p3d_walk follows one candidate layout through
                        the file: block count, dimensions, then each block's
                        records. With out == NULL it only checks: header
                        values plausible, every record where it must be,
                        every marker right; it allocates nothing and reads
                        no data. With out != NULL it also allocates and
                        converts. One function describes the layout, so the
                        check and the read cannot disagree.
     3. detection       dvr_plot3d_parse: text or binary, the candidate
                        list, a checking walk per candidate, then the
                        choice: an exact fit beats a zero-padded one; no
                        fit, or two, is an error that names the closest
                        candidate or both.
     4. reading         the chosen candidate walked again, filling the output.
     5. derived scalars dvr_plot3d_derive (VTK's formulas).
     6. dvr grids       dvr_plot3d_grid: a block as a curvilinear dvr_grid.

   Positions and sizes are size_t: the whole file is in memory, so anything
   that overflows size_t cannot be in it. */
/* ---- io-impl-plot3d 1: failures and candidates ---- */

/* Why a candidate does not fit, and how close it came (to pick the
   candidate an error message should describe). */
typedef struct dvr_io__p3d_fail {
    size_t progress;     /* bytes (ASCII: numbers) explained before the failure */
    size_t score;        /* closeness, from progress and gap (dvr_plot3d_parse) */
    int consistent;      /* 1: nothing read contradicted the candidate; the
                            file just ended too soon or went on too long */
    size_t gap;          /* bytes (numbers) missing or left over */
    dvr_result code;     /* DVR_ERROR_FORMAT, _LIMIT or _OUT_OF_MEMORY */
    int block_count;     /* as read by the candidate, 0 if it got no further */
    char text[320];
} dvr_io__p3d_fail;

/* Returns 0, so that a check can `return dvr_io__p3d_reject(...)`. */
static int dvr_io__p3d_reject(dvr_io__p3d_fail *f, size_t progress, int consistent, size_t gap,
                              dvr_result code, const char *fmt, ...)
{
    va_list ap;
    f->progress = progress;
    f->consistent = consistent;
    f->gap = gap;
    f->code = code;
    va_start(ap, fmt);
    vsnprintf(f->text, sizeof f->text, fmt, ap);
    va_end(ap);
    return 0;
}

/* One layout hypothesis. */
typedef struct dvr_io__p3d_cand {
    int encoding;        /* DVR_P3D_C_BINARY .. DVR_P3D_ASCII */
    int big_endian;
    int multi;           /* starts with a block count */
    int nd;              /* 2 or 3 coordinates */
    int precision;       /* bytes per real (ASCII: of the arrays) */
    int iblank;          /* XYZ */
    int overflow;        /* Q */
} dvr_io__p3d_cand;

/* "Fortran 4-byte markers, big-endian, multi-grid (3 blocks), 3D, float, no IBLANK" */
static void dvr_io__p3d_describe(const dvr_io__p3d_cand *c, dvr_plot3d_kind kind, int block_count,
                                 char *buf, size_t size)
{
    static const char *const encodings[] = {
        "?", "C binary", "Fortran 4-byte markers", "Fortran 8-byte markers", "ASCII"
    };
    char blocks[40] = "";
    if (c->multi && block_count > 0)
        snprintf(blocks, sizeof blocks, " (%d block%s)", block_count, block_count == 1 ? "" : "s");
    snprintf(buf, size, "%s%s, %s%s, %dD, %s%s", encodings[c->encoding],
             c->encoding == DVR_P3D_ASCII ? "" : c->big_endian ? ", big-endian" : ", little-endian",
             c->multi ? "multi-grid" : "single grid", blocks, c->nd,
             c->precision == 8 ? "double" : "float",
             kind == DVR_PLOT3D_XYZ ? (c->iblank ? ", IBLANK" : ", no IBLANK")
             : kind == DVR_PLOT3D_Q ? (c->overflow ? ", OVERFLOW header" : "") : "");
}

/* Whether candidate c is one the file's nature (text or not) and the
   options allow. 0 in an option means "any". */
static int dvr_io__p3d_allowed(const dvr_io__p3d_cand *c, const dvr_plot3d_options *o,
                               dvr_plot3d_kind kind, int ascii)
{
    int fortran = c->encoding == DVR_P3D_FORTRAN4 || c->encoding == DVR_P3D_FORTRAN8;
    if ((c->encoding == DVR_P3D_ASCII) != ascii) return 0;
    if (ascii && (c->big_endian || c->precision != (o->precision ? o->precision : 8)))
        return 0;                        /* ASCII: one byte order, precision = array type */
    if (c->overflow && !fortran) return 0;   /* OVERFLOW is detected from record lengths */
    if (o->encoding && o->encoding != c->encoding) return 0;
    if (!ascii && o->byte_order && (o->byte_order == DVR_P3D_BIG_ENDIAN) != c->big_endian)
        return 0;
    if (o->multi_grid && (o->multi_grid == DVR_P3D_YES) != c->multi) return 0;
    if (o->dimensions && o->dimensions != c->nd) return 0;
    if (!ascii && o->precision && o->precision != c->precision) return 0;
    if (kind == DVR_PLOT3D_XYZ && o->iblank && (o->iblank == DVR_P3D_YES) != c->iblank)
        return 0;
    if (kind == DVR_PLOT3D_Q && o->overflow && (o->overflow == DVR_P3D_YES) != c->overflow)
        return 0;
    return 1;
}

/* Every candidate allowed, in a fixed order (C binary first, little-endian
   first, single grid first, 3D first, float first); returns the count:
   at most 3*2*2*2*2*2 = 96 binary, or 2*2*2 = 8 ASCII candidates. */
static int dvr_io__p3d_candidates(const dvr_plot3d_options *o, dvr_plot3d_kind kind, int ascii,
                                  dvr_io__p3d_cand *list)
{
    int n = 0, i;
    for (i = 0; i < 4 * 32; i++) {       /* 4 encodings x 5 yes/no properties */
        dvr_io__p3d_cand c;
        int extra = i % 2;               /* IBLANK for a grid, OVERFLOW for a Q file */
        c.encoding = DVR_P3D_C_BINARY + i / 32;
        c.big_endian = i / 16 % 2;
        c.multi = i / 8 % 2;
        c.nd = i / 4 % 2 ? 2 : 3;
        c.precision = i / 2 % 2 ? 8 : 4;
        c.iblank = kind == DVR_PLOT3D_XYZ && extra;
        c.overflow = kind == DVR_PLOT3D_Q && extra;
        if (extra && kind == DVR_PLOT3D_FUNCTION) continue;
        if (dvr_io__p3d_allowed(&c, o, kind, ascii)) list[n++] = c;
    }
    return n;
}

/* ---- io-impl-plot3d 2: the ASCII tokenizer ---- */
/* Fortran list-directed input: numbers separated by white space or by one
   comma; `r*value` stands for r copies of value; exponents may be written
   with e, E, d or D, or (Fortran's three-digit exponents) as a bare sign:
   1.0-100. Null values (`,,` and `r*`) are not accepted. */

static int dvr_io__p3d_is_digit(int c) { return c >= '0' && c <= '9'; }

/* The characters a Plot3D text file can hold; any other byte means binary. */
static int dvr_io__p3d_is_text_char(int c)
{
    return dvr_io__p3d_is_digit(c) || dvr_io__is_space(c) || c == '+' || c == '-' || c == '.' ||
           c == 'e' || c == 'E' || c == 'd' || c == 'D' || c == '*' || c == ',';
}

/* Parses one number token s[0..n) (or, with out == NULL, only checks its
   syntax). dvr_parse_number does the conversion once the text is
   rewritten in its syntax ('d', 'D' and a bare exponent sign -> 'e'), so
   the value is the same in every locale. */
static int dvr_io__p3d_number(const char *s, size_t n, double *out, int *is_int)
{
    char buf[128];
    const char *end;
    size_t i = 0, k = 0, digits = 0, exp_digits = 0;
    int has_point = 0, has_exp = 0;
    if (n == 0 || n > 100) return 0;
    if (s[i] == '+' || s[i] == '-') buf[k++] = s[i++];
    while (i < n && dvr_io__p3d_is_digit(s[i])) { buf[k++] = s[i++]; digits++; }
    if (i < n && s[i] == '.') {
        buf[k++] = '.';
        has_point = 1;
        i++;
        while (i < n && dvr_io__p3d_is_digit(s[i])) { buf[k++] = s[i++]; digits++; }
    }
    if (digits == 0) return 0;
    if (i < n && (s[i] == 'e' || s[i] == 'E' || s[i] == 'd' || s[i] == 'D')) {
        has_exp = 1;
        i++;
    } else if (i < n && (s[i] == '+' || s[i] == '-')) {
        has_exp = 1;                  /* 1.0-100: the letter dropped */
    }
    if (has_exp) {
        buf[k++] = 'e';
        if (i < n && (s[i] == '+' || s[i] == '-')) buf[k++] = s[i++];
        while (i < n && dvr_io__p3d_is_digit(s[i])) { buf[k++] = s[i++]; exp_digits++; }
        if (exp_digits == 0) return 0;
    }
    if (i != n) return 0;
    *is_int = !has_point && !has_exp;
    if (!out) return 1;
    buf[k] = '\0';
    *out = dvr_parse_number(buf, &end);
    return end == buf + k && !isinf(*out);     /* isinf: beyond double's range */
}

typedef struct dvr_io__p3d_tok {
    const char *text;
    size_t size;
    size_t pos;          /* next character */
    size_t line;         /* of pos, from 1, for messages */
    size_t repeat;       /* copies of value still to hand out (r*value) */
    double value;
    int is_int;
} dvr_io__p3d_tok;

static void dvr_io__p3d_tok_init(dvr_io__p3d_tok *t, const void *text, size_t size)
{
    memset(t, 0, sizeof *t);
    t->text = (const char *)text;
    t->size = size;
    t->line = 1;
}

/* At most this many numbers per byte of text: r*value repeats could
   otherwise make a tiny file ask for any amount of memory. */
#define DVR_IO__P3D_ASCII_EXPANSION 64

/* Next number: 1, or 0 at the end of the text, or -1 on a syntax error
   (then f says what). `limit` caps repeat counts. With v == NULL the
   syntax is checked but nothing converted (the pre-pass). */
static int dvr_io__p3d_tok_next(dvr_io__p3d_tok *t, size_t limit, double *v, int *is_int,
                                dvr_io__p3d_fail *f)
{
    size_t start, star = (size_t)-1, n, r = 0, i;
    int commas = 0;
    if (t->repeat > 0) {
        t->repeat--;
        if (v) *v = t->value;
        *is_int = t->is_int;
        return 1;
    }
    /* separators: white space, at most one comma */
    while (t->pos < t->size) {
        char c = t->text[t->pos];
        if (c == ',') {
            if (++commas > 1) {
                dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_FORMAT,
                                   "ASCII line %zu: two commas with no number between them "
                                   "(Fortran null values are not supported)", t->line);
                return -1;
            }
        } else if (c == '\n') {
            t->line++;
        } else if (!dvr_io__is_space(c)) {
            break;
        }
        t->pos++;
    }
    if (t->pos == t->size) return 0;
    start = t->pos;
    while (t->pos < t->size && t->text[t->pos] != ',' && !dvr_io__is_space(t->text[t->pos])) {
        if (t->text[t->pos] == '*' && star == (size_t)-1) star = t->pos;
        t->pos++;
    }
    n = t->pos - start;
    if (star == (size_t)-1) {
        if (dvr_io__p3d_number(t->text + start, n, v, is_int)) return 1;
    } else {
        /* r*value: r is a positive integer without sign */
        for (i = start; i < star; i++) {
            if (!dvr_io__p3d_is_digit(t->text[i])) break;
            if (r > (limit - (size_t)(t->text[i] - '0')) / 10) {
                dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_LIMIT,
                                   "ASCII line %zu: repeat count in '%.*s' is larger than "
                                   "the %zu numbers a file of this size may hold", t->line,
                                   (int)(n < 40 ? n : 40), t->text + start, limit);
                return -1;
            }
            r = r * 10 + (size_t)(t->text[i] - '0');
        }
        if (i == star && r >= 1 &&
            dvr_io__p3d_number(t->text + star + 1, t->pos - star - 1, v, is_int)) {
            t->repeat = r - 1;
            t->value = v ? *v : 0.0;
            t->is_int = *is_int;
            return 1;
        }
    }
    dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_FORMAT,
                       "ASCII line %zu: '%.*s' is not a number, or is out of range (expected "
                       "e.g. 1.5, -2.0E+01, 1.0D-03 or a repeat like 3*0.0)", t->line,
                       (int)(n < 40 ? n : 40), t->text + start);
    return -1;
}

/* Skips k numbers. The pre-pass has checked the text, so only r*value
   tokens are parsed (a run may be left half used). */
static void dvr_io__p3d_tok_skip(dvr_io__p3d_tok *t, size_t k)
{
    while (k > 0) {
        size_t pos, line;
        int star = 0;
        if (t->repeat > 0) {
            size_t take = k < t->repeat ? k : t->repeat;
            t->repeat -= take;
            k -= take;
            continue;
        }
        pos = t->pos;
        line = t->line;
        while (t->pos < t->size && (t->text[t->pos] == ',' || dvr_io__is_space(t->text[t->pos]))) {
            if (t->text[t->pos] == '\n') t->line++;
            t->pos++;
        }
        if (t->pos == t->size) return;
        while (t->pos < t->size && t->text[t->pos] != ',' && !dvr_io__is_space(t->text[t->pos]))
            star |= t->text[t->pos++] == '*';
        if (star) {                      /* again, properly: the run's value is needed */
            dvr_io__p3d_fail ignored;
            double v;
            int is_int;
            t->pos = pos;
            t->line = line;
            if (dvr_io__p3d_tok_next(t, (size_t)-1, &v, &is_int, &ignored) != 1) return;
        }
        k--;
    }
}

/* The pre-pass over a text file: checks every token and counts the numbers
   (repeats expanded, capped). The count lets the walk check a candidate's
   layout without reading it. */
static int dvr_io__p3d_count_numbers(const char *text, size_t size, size_t *count,
                                     dvr_io__p3d_fail *f)
{
    dvr_io__p3d_tok t;
    size_t limit = size > ((size_t)-1 - 4096) / DVR_IO__P3D_ASCII_EXPANSION
                       ? (size_t)-1 : size * DVR_IO__P3D_ASCII_EXPANSION + 4096;
    int is_int, r;
    dvr_io__p3d_tok_init(&t, text, size);
    *count = 0;
    while ((r = dvr_io__p3d_tok_next(&t, limit, NULL, &is_int, f)) == 1) {
        if (1 + t.repeat > limit - *count) {
            return dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_LIMIT,
                                      "ASCII line %zu: the repeat counts add up to more than the "
                                      "%zu numbers a file of this size may hold", t.line, limit);
        }
        *count += 1 + t.repeat;
        t.repeat = 0;
    }
    return r == 0;
}

/* ---- io-impl-plot3d 3: the input layer (records over any encoding) ---- */

typedef struct dvr_io__p3d_in {
    const unsigned char *data;
    size_t size;
    int encoding, big_endian, precision;
    size_t marker;       /* bytes per Fortran record marker: 0 (C binary), 4 or 8 */
    size_t limit;        /* ASCII: cap on repeat counts */
    /* binary */
    size_t pos;          /* next byte */
    size_t piece_left;   /* payload bytes left in the current subrecord */
    size_t rec_left;     /* payload bytes (ASCII: numbers) left in the record */
    size_t rec_end;      /* binary: offset just past the record */
    /* ASCII */
    dvr_io__p3d_tok tok;
    size_t numbers;      /* numbers in the file (the pre-pass count) */
    size_t numbers_left; /* not yet consumed */
    int borrow;          /* arrays may point into data (dvr_io__p3d_borrow) */
} dvr_io__p3d_in;

static void dvr_io__p3d_in_init(dvr_io__p3d_in *in, const void *data, size_t size,
                                const dvr_io__p3d_cand *c, size_t numbers)
{
    memset(in, 0, sizeof *in);
    in->data = (const unsigned char *)data;
    in->size = size;
    in->encoding = c->encoding;
    in->big_endian = c->big_endian;
    in->precision = c->precision;
    in->marker = c->encoding == DVR_P3D_FORTRAN4 ? 4 : c->encoding == DVR_P3D_FORTRAN8 ? 8 : 0;
    dvr_io__p3d_tok_init(&in->tok, data, size);
    in->numbers = in->numbers_left = numbers;
    in->limit = numbers;
}

/* How far the reader is: bytes, or numbers consumed (ASCII). */
static size_t dvr_io__p3d_where(const dvr_io__p3d_in *in)
{
    return in->encoding == DVR_P3D_ASCII ? in->numbers - in->numbers_left : in->pos;
}

/* An unsigned integer of n bytes (n <= 8) in the file's byte order. */
static uint64_t dvr_io__p3d_uint(const unsigned char *p, size_t n, int big_endian)
{
    uint64_t v = 0;
    size_t i;
    for (i = 0; i < n; i++) v = v << 8 | p[big_endian ? i : n - 1 - i];
    return v;
}

/* A signed record marker (4 or 8 bytes, two's complement) at offset at. */
static int64_t dvr_io__p3d_marker_at(const dvr_io__p3d_in *in, size_t at)
{
    uint64_t u = dvr_io__p3d_uint(in->data + at, in->marker, in->big_endian);
    if (in->marker == 4) return u < 0x80000000u ? (int64_t)u : (int64_t)u - ((int64_t)1 << 32);
    return u <= (uint64_t)INT64_MAX ? (int64_t)u : -(int64_t)(~u) - 1;
}

/* "block 2 of 3: the coordinates record", or "the dimensions record"
   (block < 0), for messages. */
static const char *dvr_io__p3d_name(char *buf, size_t size, const char *what, int block, int nb)
{
    if (block < 0) snprintf(buf, size, "the %s record", what);
    else snprintf(buf, size, "block %d of %d: the %s record", block + 1, nb, what);
    return buf;
}

/* Reads the markers of the Fortran record at in->pos: one or more
   subrecords [len][payload][len]. A negative leading len means another
   subrecord follows (gfortran and ifort split records over 2 GiB); the
   trailing marker must have the same magnitude (its sign says whether a
   subrecord came before, which is not checked). If check_length, the
   payload must total `expected` bytes. Every marker is checked before any
   payload is used; the reader is left at the first payload byte. */
static int dvr_io__p3d_open_fortran(dvr_io__p3d_in *in, size_t expected, int check_length,
                                    const char *what, int block, int nb, size_t *total_out,
                                    dvr_io__p3d_fail *f)
{
    size_t m = in->marker, p = in->pos, total = 0, first_len = 0;
    int first = 1;
    char name[96];
    for (;;) {
        int64_t lead, trail;
        uint64_t len64;
        size_t len, left;
        int more;
        if (in->size - p < m)
            return dvr_io__p3d_reject(f, in->pos, 1, m - (in->size - p), DVR_ERROR_FORMAT,
                                      "%s: the file ends inside its record marker at byte %zu",
                                      dvr_io__p3d_name(name, sizeof name, what, block, nb), p);
        lead = dvr_io__p3d_marker_at(in, p);
        if (lead == INT64_MIN)
            return dvr_io__p3d_reject(f, in->pos, 0, (size_t)-1, DVR_ERROR_FORMAT,
                                      "%s: record marker at byte %zu is not a length",
                                      dvr_io__p3d_name(name, sizeof name, what, block, nb), p);
        more = lead < 0;
        len64 = (uint64_t)(more ? -lead : lead);
        len = len64 > (uint64_t)SIZE_MAX ? SIZE_MAX : (size_t)len64;
        if (check_length && (len > expected - total || (!more && total + len != expected))) {
            size_t says = len > SIZE_MAX - total ? SIZE_MAX : total + len;
            return dvr_io__p3d_reject(f, in->pos, 0,
                                      says > expected ? says - expected : expected - says,
                                      DVR_ERROR_FORMAT,
                                      "%s%s says %zu bytes, the layout needs %zu",
                                      dvr_io__p3d_name(name, sizeof name, what, block, nb),
                                      first ? "" : " (with its subrecords)", says, expected);
        }
        left = in->size - p - m;
        if (len > left || left - len < m)
            return dvr_io__p3d_reject(f, in->pos, 1, len > left ? len - left + m : m - (left - len),
                                      DVR_ERROR_FORMAT, "%s says %zu bytes, the file has %zu left",
                                      dvr_io__p3d_name(name, sizeof name, what, block, nb), len,
                                      left);
        trail = dvr_io__p3d_marker_at(in, p + m + len);
        if (trail == INT64_MIN || (uint64_t)(trail < 0 ? -trail : trail) != len64)
            return dvr_io__p3d_reject(f, in->pos, 0, (size_t)-1, DVR_ERROR_FORMAT,
                                      "%s: leading record marker %lld (byte %zu) and trailing "
                                      "marker %lld (byte %zu) differ",
                                      dvr_io__p3d_name(name, sizeof name, what, block, nb),
                                      (long long)lead, p, (long long)trail, p + m + len);
        if (first) first_len = len;
        total += len;
        p += 2 * m + len;
        first = 0;
        if (!more) break;
    }
    in->pos += m;
    in->piece_left = first_len;
    in->rec_left = total;
    in->rec_end = p;
    if (total_out) *total_out = total;
    return 1;
}

/* Begins a record holding n_ints 4-byte integers and n_reals reals. C
   binary: checks the bytes are there. Fortran: checks its markers and
   length. ASCII: checks enough numbers are left. */
static int dvr_io__p3d_begin(dvr_io__p3d_in *in, size_t n_ints, size_t n_reals, const char *what,
                             int block, int nb, dvr_io__p3d_fail *f)
{
    size_t a, b, bytes, left = in->size - in->pos;
    char name[96];
    if (in->encoding == DVR_P3D_ASCII) {
        size_t count = n_ints + n_reals;
        if (count < n_ints || count > in->numbers_left)
            return dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 1,
                                      count < n_ints ? (size_t)-1 : count - in->numbers_left,
                                      DVR_ERROR_FORMAT,
                                      "%s needs %zu numbers, the file has %zu left",
                                      dvr_io__p3d_name(name, sizeof name, what, block, nb),
                                      count, in->numbers_left);
        in->rec_left = count;
        return 1;
    }
    if (!dvr__mul_size(n_ints, 4, &a) || !dvr__mul_size(n_reals, (size_t)in->precision, &b) ||
        a + b < a)
        return dvr_io__p3d_reject(f, in->pos, 0, (size_t)-1, DVR_ERROR_LIMIT,
                                  "%s would hold more bytes than %d bits can count",
                                  dvr_io__p3d_name(name, sizeof name, what, block, nb),
                                  (int)(sizeof(size_t) * CHAR_BIT));
    bytes = a + b;
    if (in->marker)
        return dvr_io__p3d_open_fortran(in, bytes, 1, what, block, nb, NULL, f);
    if (bytes > left)
        return dvr_io__p3d_reject(f, in->pos, 1, bytes - left, DVR_ERROR_FORMAT,
                                  "%s needs %zu bytes, the file has %zu left",
                                  dvr_io__p3d_name(name, sizeof name, what, block, nb), bytes,
                                  left);
    in->piece_left = in->rec_left = bytes;
    in->rec_end = in->pos + bytes;
    return 1;
}

/* Skips n numbers of an ASCII record. */
static void dvr_io__p3d_skip_numbers(dvr_io__p3d_in *in, size_t n)
{
    if (n > in->rec_left) n = in->rec_left;
    dvr_io__p3d_tok_skip(&in->tok, n);
    in->rec_left -= n;
    in->numbers_left -= n;
}

/* Ends the record: whatever was not read is skipped (that is how the
   checking walk passes over data without reading it: a jump in a binary
   file, a scan without conversions in a text file). */
static void dvr_io__p3d_end(dvr_io__p3d_in *in)
{
    if (in->encoding == DVR_P3D_ASCII) {
        dvr_io__p3d_skip_numbers(in, in->rec_left);
    } else {
        in->pos = in->rec_end;
        in->piece_left = 0;
    }
    in->rec_left = 0;
}

/* The next n (<= 8) payload bytes of the record: a pointer into the file,
   or into tmp when they straddle two subrecords. NULL past the record. */
static const unsigned char *dvr_io__p3d_bytes(dvr_io__p3d_in *in, size_t n, unsigned char *tmp)
{
    size_t done = 0;
    if (n > in->rec_left) return NULL;
    in->rec_left -= n;
    if (in->piece_left >= n) {
        const unsigned char *p = in->data + in->pos;
        in->pos += n;
        in->piece_left -= n;
        return p;
    }
    while (done < n) {
        size_t k;
        if (in->piece_left == 0) {   /* step over trailing + leading marker */
            int64_t lead;
            in->pos += in->marker;
            lead = dvr_io__p3d_marker_at(in, in->pos);
            in->pos += in->marker;
            in->piece_left = (size_t)(lead < 0 ? -lead : lead);
        }
        k = n - done < in->piece_left ? n - done : in->piece_left;
        memcpy(tmp + done, in->data + in->pos, k);
        in->pos += k;
        in->piece_left -= k;
        done += k;
    }
    return tmp;
}

/* The next ASCII number of the record. */
static int dvr_io__p3d_token(dvr_io__p3d_in *in, double *v, int *is_int, const char *what,
                             dvr_io__p3d_fail *f)
{
    int r;
    if (in->rec_left == 0)
        return dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 0, 0, DVR_ERROR_FORMAT,
                                  "%s: internal error, ASCII reader out of step", what);
    r = dvr_io__p3d_tok_next(&in->tok, in->limit, v, is_int, f);
    if (r != 1) {
        if (r == 0)   /* cannot happen: the pre-pass counted the numbers */
            dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 1, 1, DVR_ERROR_FORMAT,
                               "%s: the text ends early", what);
        f->progress = dvr_io__p3d_where(in);
        return 0;
    }
    in->rec_left--;
    in->numbers_left--;
    return 1;
}

/* One 4-byte integer (ASCII: a number written without '.' or exponent). */
static int dvr_io__p3d_get_int(dvr_io__p3d_in *in, int32_t *v, const char *what,
                               dvr_io__p3d_fail *f)
{
    unsigned char tmp[8];
    const unsigned char *p;
    if (in->encoding == DVR_P3D_ASCII) {
        double d;
        int is_int;
        size_t line = in->tok.line;
        if (!dvr_io__p3d_token(in, &d, &is_int, what, f)) return 0;
        if (!is_int || d < -2147483648.0 || d > 2147483647.0)
            return dvr_io__p3d_reject(f, dvr_io__p3d_where(in) - 1, 0, 0, DVR_ERROR_FORMAT,
                                      "%s: expected a 4-byte integer near line %zu, found %g",
                                      what, line, d);
        *v = (int32_t)d;
        return 1;
    }
    p = dvr_io__p3d_bytes(in, 4, tmp);
    if (!p)
        return dvr_io__p3d_reject(f, in->pos, 0, 0, DVR_ERROR_FORMAT,
                                  "%s: internal error, read past the record", what);
    {
        uint64_t u = dvr_io__p3d_uint(p, 4, in->big_endian);
        *v = u < 0x80000000u ? (int32_t)u : (int32_t)((int64_t)u - ((int64_t)1 << 32));
    }
    return 1;
}

/* n reals into dst (of type `type`), or into nothing if dst is NULL. */
/* Binary: the values of [*i, n) that lie whole in the current subrecord, at once (a straight copy
   when the file's reals are the host's floats). */
static void dvr_io__p3d_run(dvr_io__p3d_in *in, size_t n, dvr_type type, void *dst, size_t *i)
{
    const uint16_t one = 1;
    size_t prec = (size_t)in->precision, m = in->piece_left / prec;
    if (m > n - *i) m = n - *i;
    if (m * prec > in->rec_left) m = in->rec_left / prec;
    const unsigned char *p = in->data + in->pos;
    int native = in->big_endian == !*(const unsigned char *)&one;
    if (!dst) {
    } else if (native && prec == 4 && type == DVR_TYPE_FLOAT32) {
        memcpy((float *)dst + *i, p, m * 4);
    } else if (native && prec == 8 && type == DVR_TYPE_FLOAT64) {
        memcpy((double *)dst + *i, p, m * 8);
    } else {
        for (size_t k = 0; k < m; k++) {
            uint64_t u = dvr_io__p3d_uint(p + k * prec, (int)prec, in->big_endian);
            uint32_t u4 = (uint32_t)u;
            float s;
            double d;
            memcpy(&s, &u4, 4);
            memcpy(&d, &u, 8);
            double v = prec == 4 ? (double)s : d;
            if (type == DVR_TYPE_FLOAT32) ((float *)dst)[*i + k] = prec == 4 ? s : (float)v;
            else ((double *)dst)[*i + k] = v;
        }
    }
    in->pos += m * prec;
    in->piece_left -= m * prec;
    in->rec_left -= m * prec;
    *i += m;
}

static int dvr_io__p3d_get_reals(dvr_io__p3d_in *in, size_t n, dvr_type type, void *dst,
                                 const char *what, dvr_io__p3d_fail *f)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (in->encoding != DVR_P3D_ASCII) {    /* the whole values of this subrecord at once */
            dvr_io__p3d_run(in, n, type, dst, &i);
            if (i == n) break;
        }
        double d = 0.0;
        float s = 0.0f;
        int single = 0;
        if (in->encoding == DVR_P3D_ASCII) {
            int is_int;
            if (!dvr_io__p3d_token(in, &d, &is_int, what, f)) return 0;
        } else {
            unsigned char tmp[8];
            const unsigned char *p = dvr_io__p3d_bytes(in, (size_t)in->precision, tmp);
            if (!p)
                return dvr_io__p3d_reject(f, in->pos, 0, 0, DVR_ERROR_FORMAT,
                                          "%s: internal error, read past the record", what);
            if (in->precision == 4) {   /* copy the bits: no rounding, NaNs kept */
                uint32_t u = (uint32_t)dvr_io__p3d_uint(p, 4, in->big_endian);
                memcpy(&s, &u, 4);
                single = 1;
            } else {
                uint64_t u = dvr_io__p3d_uint(p, 8, in->big_endian);
                memcpy(&d, &u, 8);
            }
        }
        if (!dst) continue;
        if (type == DVR_TYPE_FLOAT32) ((float *)dst)[i] = single ? s : (float)d;
        else ((double *)dst)[i] = single ? (double)s : d;
    }
    return 1;
}

/* n integers into dst, or into nothing if dst is NULL. */
static int dvr_io__p3d_get_ints(dvr_io__p3d_in *in, size_t n, int *dst, const char *what,
                                dvr_io__p3d_fail *f)
{
    size_t i;
    for (i = 0; i < n; i++) {
        int32_t v;
        if (!dvr_io__p3d_get_int(in, &v, what, f)) return 0;
        if (dst) dst[i] = (int)v;
    }
    return 1;
}

/* After the last block: the rest of the file must be empty, or zero bytes
   (binary), or no numbers (ASCII). */
static int dvr_io__p3d_finish(dvr_io__p3d_in *in, size_t *zeros, dvr_io__p3d_fail *f)
{
    size_t i;
    *zeros = 0;
    if (in->encoding == DVR_P3D_ASCII) {
        if (in->numbers_left > 0)
            return dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 1, in->numbers_left,
                                      DVR_ERROR_FORMAT, "the layout ends after %zu numbers, but "
                                      "the file has %zu more",
                                      dvr_io__p3d_where(in), in->numbers_left);
        return 1;
    }
    for (i = in->pos; i < in->size; i++) {
        if (in->data[i] != 0)
            return dvr_io__p3d_reject(f, in->pos, 1, in->size - in->pos, DVR_ERROR_FORMAT,
                                      "the data ends at byte %zu, but %zu more bytes follow and "
                                      "they are not zero padding (byte %zu is 0x%02x)",
                                      in->pos, in->size - in->pos, i, in->data[i]);
    }
    *zeros = in->size - in->pos;
    return 1;
}

/* ---- io-impl-plot3d 4: the walk (one layout, checked or read) ---- */

/* Allocates count values of the block's type. */
static void *dvr_io__p3d_alloc_values(const dvr_allocator *a, size_t count, dvr_type type)
{
    return dvr__alloc_array(a, count, type == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float));
}

/* n values of `size` bytes (the file's reals, or 4-byte integers) where they lie in the data,
   consumed, if the data may be kept (in->borrow), is binary in this machine's byte order, holds
   them in one subrecord and is aligned for them; else NULL (and nothing consumed). */
static void *dvr_io__p3d_borrow(dvr_io__p3d_in *in, size_t n, size_t size)
{
    const uint16_t one = 1;
    size_t bytes;
    const unsigned char *p = in->data + in->pos;
    if (!in->borrow || in->encoding == DVR_P3D_ASCII || in->big_endian == *(const unsigned char *)&one
        || !dvr__mul_size(n, size, &bytes) || bytes > in->piece_left || bytes > in->rec_left
        || (uintptr_t)p % size != 0)
        return NULL;
    in->pos += bytes;
    in->piece_left -= bytes;
    in->rec_left -= bytes;
    return (void *)(uintptr_t)p;
}

/* The dimensions of one block from the dimensions record: ni, nj, nk (nk =
   1 in 2D) and, for a function file, nvar. Checks they are >= 1 and that
   the point count fits in size_t. */
static int dvr_io__p3d_block_dims(dvr_io__p3d_in *in, const dvr_io__p3d_cand *c,
                                  dvr_plot3d_kind kind, int b, int nb, int32_t d[4],
                                  size_t *points, dvr_io__p3d_fail *f)
{
    size_t where = dvr_io__p3d_where(in), k, n = (size_t)c->nd + (kind == DVR_PLOT3D_FUNCTION);
    d[2] = 1;
    d[3] = 0;
    for (k = 0; k < n; k++) {
        if (!dvr_io__p3d_get_int(in, &d[k < (size_t)c->nd ? k : 3], "the dimensions record", f))
            return 0;
    }
    if (d[0] < 1 || d[1] < 1 || d[2] < 1 || (kind == DVR_PLOT3D_FUNCTION && d[3] < 1)) {
        char extra[32] = "";
        if (kind == DVR_PLOT3D_FUNCTION) snprintf(extra, sizeof extra, ", nvar %ld", (long)d[3]);
        if (c->nd == 3)
            return dvr_io__p3d_reject(f, where, 0, 0, DVR_ERROR_FORMAT,
                                      "block %d of %d has dimensions %ld x %ld x %ld%s; each must "
                                      "be at least 1", b + 1, nb, (long)d[0], (long)d[1],
                                      (long)d[2], extra);
        return dvr_io__p3d_reject(f, where, 0, 0, DVR_ERROR_FORMAT,
                                  "block %d of %d has dimensions %ld x %ld%s; each must be at "
                                  "least 1", b + 1, nb, (long)d[0], (long)d[1], extra);
    }
    if (!dvr__mul_size((size_t)d[0], (size_t)d[1], points) ||
        !dvr__mul_size(*points, (size_t)d[2], points))
        return dvr_io__p3d_reject(f, where, 0, (size_t)-1, DVR_ERROR_LIMIT,
                                  "block %d of %d: %ld x %ld x %ld points are more than %d bits "
                                  "can count", b + 1, nb, (long)d[0], (long)d[1], (long)d[2],
                                  (int)(sizeof(size_t) * CHAR_BIT));
    return 1;
}

/* The records before the blocks: [nblocks] (multi-grid only) and the
   dimensions record, whose every block's dimensions are checked here,
   before anything is allocated. *dims is left on the dimensions record
   (a copy of the reader) for the walk to read them again block by block;
   *nb, *nq, *nqc: the block count and (OVERFLOW) variable counts. */
static int dvr_io__p3d_walk_header(dvr_io__p3d_in *in, const dvr_io__p3d_cand *c,
                                   dvr_plot3d_kind kind, dvr_io__p3d_in *dims, int32_t *nb,
                                   int32_t *nq, int32_t *nqc, dvr_io__p3d_fail *f)
{
    size_t per_block = (size_t)c->nd + (kind == DVR_PLOT3D_FUNCTION), n_dims, points;
    int32_t d[4];
    int b;
    *nb = 1;
    *nq = c->nd == 3 ? 5 : 4;
    *nqc = 0;
    f->block_count = 0;
    if (c->multi) {
        size_t where = dvr_io__p3d_where(in);
        if (!dvr_io__p3d_begin(in, 1, 0, "block count", -1, 0, f)) return 0;
        if (!dvr_io__p3d_get_int(in, nb, "the block count record", f)) return 0;
        dvr_io__p3d_end(in);
        if (*nb < 1)
            return dvr_io__p3d_reject(f, where, 0, 0, DVR_ERROR_FORMAT,
                                      "the block count is %ld; it must be at least 1", (long)*nb);
    }
    f->block_count = *nb;
    if (!dvr__mul_size((size_t)*nb, per_block, &n_dims) || n_dims > (size_t)-1 - 2)
        return dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 0, (size_t)-1, DVR_ERROR_LIMIT,
                                  "%ld blocks' dimensions overflow size_t", (long)*nb);
    if (!dvr_io__p3d_begin(in, n_dims + (c->overflow ? 2 : 0), 0, "dimensions", -1, 0, f))
        return 0;
    *dims = *in;
    for (b = 0; b < *nb; b++) {
        if (!dvr_io__p3d_block_dims(in, c, kind, b, *nb, d, &points, f)) return 0;
    }
    if (c->overflow) {
        size_t where = dvr_io__p3d_where(in);
        if (!dvr_io__p3d_get_int(in, nq, "the dimensions record", f) ||
            !dvr_io__p3d_get_int(in, nqc, "the dimensions record", f))
            return 0;
        if (*nq < (c->nd == 3 ? 5 : 4) || *nqc < 0 || *nqc > *nq)
            return dvr_io__p3d_reject(f, where, 0, 0, DVR_ERROR_FORMAT,
                                      "OVERFLOW nq = %ld, nqc = %ld; expected nq >= %d and "
                                      "0 <= nqc <= nq", (long)*nq, (long)*nqc, c->nd == 3 ? 5 : 4);
    }
    dvr_io__p3d_end(in);
    return 1;
}

/* A grid block's record [x.. y.. [z..] [iblank..]]; blk NULL: checked only. */
static int dvr_io__p3d_walk_xyz(dvr_io__p3d_in *in, const dvr_io__p3d_cand *c,
                                const dvr_allocator *a, int b, int nb, size_t points,
                                dvr_plot3d_block *blk, dvr_io__p3d_fail *f)
{
    dvr_type type = c->precision == 8 ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32;
    size_t n_reals;
    if (!dvr__mul_size(points, (size_t)c->nd, &n_reals))
        return dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 0, (size_t)-1, DVR_ERROR_LIMIT,
                                  "block %d of %d: %zu points x %d coordinates overflow "
                                  "size_t", b + 1, nb, points, c->nd);
    if (!dvr_io__p3d_begin(in, c->iblank ? points : 0, n_reals, "coordinates", b, nb, f))
        return 0;
    if (blk) {
        void **xyz[3] = { &blk->x, &blk->y, &blk->z };
        static const char *const name[3] = { "x", "y", "z" };
        for (int k = 0; k < c->nd; k++) {           /* in the file's order: x, y, z, IBLANK */
            if ((*xyz[k] = dvr_io__p3d_borrow(in, points, (size_t)c->precision))) continue;
            if (!(*xyz[k] = dvr_io__p3d_alloc_values(a, points, type)))
                return dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_OUT_OF_MEMORY,
                                          "out of memory for block %d (%zu points)", b + 1,
                                          points);
            if (!dvr_io__p3d_get_reals(in, points, type, *xyz[k], name[k], f)) return 0;
        }
        if (c->iblank && sizeof(int) == 4 && (blk->iblank = (int *)dvr_io__p3d_borrow(in, points, 4))) {
        } else if (c->iblank) {
            if (!(blk->iblank = (int *)dvr__alloc_array(a, points, sizeof(int))))
                return dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_OUT_OF_MEMORY,
                                          "out of memory for block %d (%zu points)", b + 1,
                                          points);
            if (!dvr_io__p3d_get_ints(in, points, blk->iblank, "IBLANK", f)) return 0;
        }
    } else if (c->iblank && c->encoding == DVR_P3D_ASCII) {
        /* ASCII IBLANK values must be written as integers: part of the
           check, it tells IBLANK from coordinates */
        dvr_io__p3d_skip_numbers(in, n_reals);
        if (!dvr_io__p3d_get_ints(in, points, NULL, "IBLANK", f)) return 0;
    }
    dvr_io__p3d_end(in);
    return 1;
}

/* A record of n_reals values (a solution's q, a function file's f) into a
   new array *dst (dst NULL: checked only). */
static int dvr_io__p3d_walk_values(dvr_io__p3d_in *in, const dvr_io__p3d_cand *c,
                                   const dvr_allocator *a, int b, int nb, size_t points,
                                   int32_t nvar, const char *what, const char *name,
                                   void **dst, dvr_io__p3d_fail *f)
{
    dvr_type type = c->precision == 8 ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32;
    size_t n_reals;
    if (!dvr__mul_size(points, (size_t)nvar, &n_reals))
        return dvr_io__p3d_reject(f, dvr_io__p3d_where(in), 0, (size_t)-1, DVR_ERROR_LIMIT,
                                  "block %d: %ld variables of %zu points overflow size_t",
                                  b + 1, (long)nvar, points);
    if (!dvr_io__p3d_begin(in, 0, n_reals, what, b, nb, f)) return 0;
    if (dst && (*dst = dvr_io__p3d_borrow(in, n_reals, (size_t)c->precision))) {
    } else if (dst) {
        *dst = dvr_io__p3d_alloc_values(a, n_reals, type);
        if (!*dst)
            return dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_OUT_OF_MEMORY,
                                      "out of memory for block %d (%zu values)", b + 1,
                                      n_reals);
        if (!dvr_io__p3d_get_reals(in, n_reals, type, *dst, name, f)) return 0;
    }
    dvr_io__p3d_end(in);
    return 1;
}

/* A solution block: [fsmach alpha re time], or OVERFLOW's [fsmach alpha re
   time gaminf beta tinf igam(int) more reals...], then [q1.. ... q_nq..]. */
static int dvr_io__p3d_walk_q(dvr_io__p3d_in *in, const dvr_io__p3d_cand *c,
                              const dvr_allocator *a, int b, int nb, size_t points, int32_t nq,
                              int32_t nqc, dvr_plot3d_block *blk, dvr_io__p3d_fail *f)
{
    size_t real = (size_t)c->precision;
    double fs[5] = { 0, 0, 0, 0, 0 };
    if (c->overflow) {
        size_t len, where = dvr_io__p3d_where(in);
        if (!dvr_io__p3d_open_fortran(in, 0, 0, "OVERFLOW header", b, nb, &len, f)) return 0;
        if (len < 7 * real + 4 || (len - 4) % real != 0)
            return dvr_io__p3d_reject(f, where, 0, (size_t)-1, DVR_ERROR_FORMAT,
                                      "block %d of %d: the OVERFLOW header record has %zu "
                                      "bytes; expected 4 + %zu*n, n >= 7 (reals and one "
                                      "integer)", b + 1, nb, len, real);
        if (blk && !dvr_io__p3d_get_reals(in, 5, DVR_TYPE_FLOAT64, fs, "OVERFLOW header", f))
            return 0;
    } else {
        if (!dvr_io__p3d_begin(in, 0, 4, "free-stream values", b, nb, f)) return 0;
        if (blk && !dvr_io__p3d_get_reals(in, 4, DVR_TYPE_FLOAT64, fs, "free-stream", f))
            return 0;
    }
    dvr_io__p3d_end(in);
    if (blk) {
        blk->fsmach = fs[0];
        blk->alpha = fs[1];
        blk->re = fs[2];
        blk->time = fs[3];
        blk->gamma = fs[4] > 1.0 && fs[4] < 1e30 ? fs[4] : 0.0;
        blk->nq = nq;
        blk->nqc = nqc;
    }
    return dvr_io__p3d_walk_values(in, c, a, b, nb, points, nq, "solution", "solution",
                                   blk ? &blk->q : NULL, f);
}

/* Follows candidate c through the file (the layout: >>io-api-plot3d).
   out == NULL: checks only. out != NULL: allocates out->blocks and every
   array and reads the values (a failure leaves what was allocated in out
   for dvr_plot3d_free). */
static int dvr_io__p3d_walk(dvr_io__p3d_in *in, const dvr_io__p3d_cand *c, dvr_plot3d_kind kind,
                            dvr_plot3d *out, size_t *zeros, dvr_io__p3d_fail *f)
{
    const dvr_allocator *a = out ? &out->allocator : NULL;
    size_t points;
    int32_t nb, nq, nqc, d[4];
    int b;
    dvr_io__p3d_in dims;
    if (!dvr_io__p3d_walk_header(in, c, kind, &dims, &nb, &nq, &nqc, f)) return 0;
    if (out) {
        out->blocks = (dvr_plot3d_block *)dvr__alloc_array(a, (size_t)nb, sizeof *out->blocks);
        if (!out->blocks)
            return dvr_io__p3d_reject(f, 0, 0, 0, DVR_ERROR_OUT_OF_MEMORY,
                                      "out of memory for %ld blocks", (long)nb);
        memset(out->blocks, 0, (size_t)nb * sizeof *out->blocks);
        out->block_count = nb;
    }
    for (b = 0; b < nb; b++) {
        dvr_plot3d_block *blk = out ? &out->blocks[b] : NULL;
        int ok;
        if (!dvr_io__p3d_block_dims(&dims, c, kind, b, nb, d, &points, f)) return 0;
        if (blk) {
            blk->ni = d[0];
            blk->nj = d[1];
            blk->nk = d[2];
            blk->point_count = points;
            blk->type = c->precision == 8 ? DVR_TYPE_FLOAT64 : DVR_TYPE_FLOAT32;
            if (kind == DVR_PLOT3D_FUNCTION) blk->nvar = d[3];
        }
        if (kind == DVR_PLOT3D_XYZ)
            ok = dvr_io__p3d_walk_xyz(in, c, a, b, nb, points, blk, f);
        else if (kind == DVR_PLOT3D_Q)
            ok = dvr_io__p3d_walk_q(in, c, a, b, nb, points, nq, nqc, blk, f);
        else
            ok = dvr_io__p3d_walk_values(in, c, a, b, nb, points, d[3], "function values",
                                         "function", blk ? &blk->f : NULL, f);
        if (!ok) return 0;
    }
    return dvr_io__p3d_finish(in, zeros, f);
}

/* ---- io-impl-plot3d 5: detection, reading, and the other entry points ---- */

/* A text file: every byte is one a Plot3D ASCII file can hold. */
static int dvr_io__p3d_is_text(const unsigned char *data, size_t size, size_t *bad)
{
    size_t i;
    for (i = 0; i < size; i++) {
        if (!dvr_io__p3d_is_text_char(data[i])) {
            *bad = i;
            return 0;
        }
    }
    return 1;
}

static const char *dvr_io__p3d_kind_name(dvr_plot3d_kind kind)
{
    return kind == DVR_PLOT3D_XYZ ? "grid (XYZ)" : kind == DVR_PLOT3D_Q ? "solution (Q)"
                                                                        : "function";
}

/* The option that tells two fitting candidates apart. */
static const char *dvr_io__p3d_option_between(const dvr_io__p3d_cand *x, const dvr_io__p3d_cand *y)
{
    if (x->encoding != y->encoding) return "encoding";
    if (x->big_endian != y->big_endian) return "byte_order";
    if (x->multi != y->multi) return "multi_grid";
    if (x->nd != y->nd) return "dimensions";
    if (x->precision != y->precision) return "precision";
    if (x->iblank != y->iblank) return "iblank";
    return "overflow";
}

/* How close a failed candidate came, to describe the closest in the error.
   A contradiction explains the bytes before it; a candidate that nothing
   contradicted but the file's length explains those bytes, or the file
   less the bytes it lacks or has left over, whichever is more. (Numbers
   instead of bytes for ASCII.) */
static void dvr_io__p3d_score(dvr_io__p3d_fail *f, size_t size)
{
    size_t explained = f->gap < size ? size - f->gap : 0;
    f->score = f->consistent && explained > f->progress ? explained : f->progress;
}

/* x came closer than y: a higher score; on a tie, not contradicted; then
   the smaller gap. */
static int dvr_io__p3d_closer(const dvr_io__p3d_fail *x, const dvr_io__p3d_fail *y)
{
    if (x->score != y->score) return x->score > y->score;
    if (x->consistent != y->consistent) return x->consistent;
    return x->gap < y->gap;
}

/* The arguments and options of dvr_plot3d_parse; *o: the options to use. */
static dvr_result dvr_io__p3d_arguments(const void *data, size_t size, dvr_plot3d_kind kind,
                                        const dvr_plot3d_options *options, dvr_plot3d **out,
                                        dvr_plot3d_options *o, dvr_error *err)
{
    if (out) *out = NULL;
    if (!out || (!data && size > 0))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_plot3d_parse: %s is NULL",
                         out ? "data" : "out");
    if (kind != DVR_PLOT3D_XYZ && kind != DVR_PLOT3D_Q && kind != DVR_PLOT3D_FUNCTION)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "dvr_plot3d_parse: kind %d is not DVR_PLOT3D_XYZ, _Q or _FUNCTION",
                         (int)kind);
    if (options) *o = *options;
    else memset(o, 0, sizeof *o);
    if (o->byte_order < 0 || o->byte_order > 2 || o->encoding < 0 || o->encoding > 4 ||
        o->multi_grid < 0 || o->multi_grid > 2 || (o->dimensions && o->dimensions != 2 &&
        o->dimensions != 3) || (o->precision && o->precision != 4 && o->precision != 8) ||
        o->iblank < 0 || o->iblank > 2 || o->overflow < 0 || o->overflow > 2)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "dvr_plot3d_options: byte_order %d, encoding %d, multi_grid %d, "
                         "dimensions %d, precision %d, iblank %d, overflow %d: a value is "
                         "out of range", o->byte_order, o->encoding, o->multi_grid,
                         o->dimensions, o->precision, o->iblank, o->overflow);
    return dvr_io__check_allocator(&o->allocator, "dvr_plot3d_options.allocator", err);
}

/* A candidate that fits the file: which, its block count, its zero padding. */
typedef struct dvr_io__p3d_fit {
    int cand, block_count;
    size_t zeros;
} dvr_io__p3d_fit;

/* Steps 2 and 3 of the reader: walks every candidate without reading data
   and chooses the one that fits (an exact fit before a zero-padded one);
   *chosen: its index in cands. No fit, or two, is the error. */
static dvr_result dvr_io__p3d_detect(const void *data, size_t size, dvr_plot3d_kind kind,
                                     const dvr_io__p3d_cand *cands, int ncand, size_t numbers,
                                     int ascii, dvr_io__p3d_fit *chosen, dvr_error *err)
{
    dvr_io__p3d_fit fits[96];
    dvr_io__p3d_fail fail, best;
    dvr_io__p3d_in in;
    int nfit = 0, nexact = 0, i, pick = -1, best_cand = -1;
    char desc[160], desc2[160];
    memset(chosen, 0, sizeof *chosen);
    memset(&best, 0, sizeof best);
    for (i = 0; i < ncand; i++) {
        size_t zeros;
        dvr_io__p3d_in_init(&in, data, size, &cands[i], numbers);
        if (dvr_io__p3d_walk(&in, &cands[i], kind, NULL, &zeros, &fail)) {
            fits[nfit].cand = i;
            fits[nfit].block_count = fail.block_count;
            fits[nfit].zeros = zeros;
            nexact += zeros == 0;
            nfit++;
        } else {
            dvr_io__p3d_score(&fail, ascii ? numbers : size);
            if (best_cand < 0 || dvr_io__p3d_closer(&fail, &best)) {
                best = fail;
                best_cand = i;
            }
        }
    }
    if (nfit == 0) {
        dvr_io__p3d_describe(&cands[best_cand], kind, best.block_count, desc, sizeof desc);
        return dvr__fail(err, DVR_ERROR_FORMAT,
                         "no Plot3D %s layout fits this %zu-byte file; the closest, %s: %s",
                         dvr_io__p3d_kind_name(kind), size, desc, best.text);
    }
    for (i = 0; i < nfit; i++) {
        const dvr_io__p3d_cand *x, *y;
        if ((fits[i].zeros == 0) != (nexact > 0)) continue;
        if (pick < 0) {
            pick = i;
            continue;
        }
        x = &cands[fits[pick].cand];
        y = &cands[fits[i].cand];
        dvr_io__p3d_describe(x, kind, fits[pick].block_count, desc, sizeof desc);
        dvr_io__p3d_describe(y, kind, fits[i].block_count, desc2, sizeof desc2);
        return dvr__fail(err, DVR_ERROR_FORMAT,
                         "%d Plot3D %s layouts fit this %zu-byte file, e.g. (1) %s and "
                         "(2) %s; set dvr_plot3d_options.%s to choose",
                         nexact > 0 ? nexact : nfit, dvr_io__p3d_kind_name(kind), size, desc,
                         desc2, dvr_io__p3d_option_between(x, y));
    }
    *chosen = fits[pick];
    return DVR_OK;
}

/* Step 4: the chosen candidate walked again, filling a new dvr_plot3d. */
static dvr_result dvr_io__p3d_read_chosen(const void *data, size_t size, dvr_plot3d_kind kind,
                                          const dvr_io__p3d_cand *c, const dvr_io__p3d_fit *fit,
                                          size_t numbers, const dvr_allocator *a, int borrow,
                                          dvr_plot3d **out, dvr_error *err)
{
    dvr_io__p3d_fail fail;
    dvr_io__p3d_in in;
    dvr_plot3d *p;
    char desc[160];
    if (c->nd == 2) {
        dvr_io__p3d_describe(c, kind, fit->block_count, desc, sizeof desc);
        return dvr__fail(err, DVR_ERROR_UNSUPPORTED,
                         "this is a 2D Plot3D %s file (%s); dvr reads 3D files only",
                         dvr_io__p3d_kind_name(kind), desc);
    }
    p = (dvr_plot3d *)dvr__alloc(a, sizeof *p);
    if (!p) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(p, 0, sizeof *p);
    p->kind = kind;
    p->allocator = *a;
    dvr_io__p3d_in_init(&in, data, size, c, numbers);
    if ((in.borrow = borrow) != 0) {        /* the caller's mapping, which it unmaps on failure */
        p->mapping = (void *)(uintptr_t)data;
        p->mapping_size = size;
    }
    if (!dvr_io__p3d_walk(&in, c, kind, p, &p->format.trailing_zero_bytes, &fail)) {
        dvr_plot3d_free(p);
        dvr_io__p3d_describe(c, kind, fail.block_count, desc, sizeof desc);
        return dvr__fail(err, fail.code, "%s: %s", desc, fail.text);
    }
    p->format.encoding = c->encoding;
    p->format.big_endian = c->big_endian;
    p->format.multi_grid = c->multi;
    p->format.precision = c->precision;
    p->format.has_iblank = c->iblank;
    p->format.overflow = c->overflow;
    *out = p;
    return DVR_OK;
}

static dvr_result dvr_io__plot3d_parse(const void *data, size_t size, dvr_plot3d_kind kind,
                                       const dvr_plot3d_options *options, int borrow,
                                       dvr_plot3d **out, dvr_error *err);

DVR_DEF dvr_result dvr_plot3d_parse(const void *data, size_t size, dvr_plot3d_kind kind,
                                    const dvr_plot3d_options *options, dvr_plot3d **out,
                                    dvr_error *err)
{
    return dvr_io__plot3d_parse(data, size, kind, options, 0, out, err);
}

/* dvr_plot3d_parse; borrow: the arrays may point into data (dvr_plot3d_read's mapping). */
static dvr_result dvr_io__plot3d_parse(const void *data, size_t size, dvr_plot3d_kind kind,
                                       const dvr_plot3d_options *options, int borrow,
                                       dvr_plot3d **out, dvr_error *err)
{
    dvr_io__p3d_cand cands[96];
    dvr_io__p3d_fit fit;
    dvr_plot3d_options o;
    dvr_io__p3d_fail fail;
    size_t numbers = 0, bad = 0;
    int ncand, text, ascii;
    dvr_result r;
    if ((r = dvr_io__p3d_arguments(data, size, kind, options, out, &o, err))) return r;
    if (size == 0)
        return dvr__fail(err, DVR_ERROR_FORMAT, "the %s file is empty",
                         dvr_io__p3d_kind_name(kind));

    /* 1. Text or binary. A text file is counted (and its syntax checked)
       once, here. */
    text = dvr_io__p3d_is_text((const unsigned char *)data, size, &bad);
    if (o.encoding == DVR_P3D_ASCII && !text)
        return dvr__fail(err, DVR_ERROR_FORMAT,
                         "the options say ASCII, but byte %zu is 0x%02x, which a Plot3D text "
                         "file cannot hold", bad, ((const unsigned char *)data)[bad]);
    ascii = o.encoding == DVR_P3D_ASCII || (o.encoding == DVR_P3D_DETECT && text);
    if (ascii && !dvr_io__p3d_count_numbers((const char *)data, size, &numbers, &fail))
        return dvr__fail(err, fail.code, "%s", fail.text);

    /* 2, 3. The candidates, each walked without reading data; the choice. */
    ncand = dvr_io__p3d_candidates(&o, kind, ascii, cands);
    if (ncand == 0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "dvr_plot3d_options exclude every layout (an OVERFLOW Q file needs "
                         "Fortran record markers)");
    if ((r = dvr_io__p3d_detect(data, size, kind, cands, ncand, numbers, ascii, &fit, err)))
        return r;

    /* 4. Read it: the same walk, now filling the output. */
    if ((r = dvr_io__p3d_read_chosen(data, size, kind, &cands[fit.cand], &fit, numbers,
                                     &o.allocator, borrow, out, err)))
        return r;
    return dvr__ok(err);
}

/* Whether array x lies in p's file mapping. */
static int dvr_io__p3d_in_mapping(const dvr_plot3d *p, const void *x)
{
    uintptr_t m = (uintptr_t)p->mapping, a = (uintptr_t)x;
    return x && p->mapping && a >= m && a < m + p->mapping_size;
}

/* Whether any array of p lies in its file mapping. */
static int dvr_io__p3d_borrowed(const dvr_plot3d *p)
{
    for (int b = 0; p->blocks && b < p->block_count; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        const void *arr[6] = { k->x, k->y, k->z, k->iblank, k->q, k->f };
        for (int i = 0; i < 6; i++)
            if (dvr_io__p3d_in_mapping(p, arr[i])) return 1;
    }
    return 0;
}

#if DVR_IO__MMAP
/* The file at path mapped copy-on-write, its size in *size; NULL where it cannot be (then the
   file is read instead, which reports why it fails), and for an empty file or one whose size is a
   whole number of pages (a text file is parsed up to a NUL, which the rest of its last page
   gives). */
static void *dvr_io__map(const char *path, size_t *size)
{
    struct stat st;
    void *m = NULL;
    long page = sysconf(_SC_PAGESIZE);
    int fd = path ? open(path, O_RDONLY) : -1;
    if (fd < 0) return NULL;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0 && page > 0
        && (unsigned long long)st.st_size < (unsigned long long)((size_t)-1 / 2)
        && st.st_size % page != 0) {
        m = mmap(NULL, (size_t)st.st_size, PROT_READ | PROT_WRITE, MAP_PRIVATE, fd, 0);
        if (m == MAP_FAILED) m = NULL;
        else *size = (size_t)st.st_size;
    }
    close(fd);
    return m;
}
#endif

#ifndef DVR_NO_STDIO
DVR_DEF dvr_result dvr_plot3d_read(const char *path, dvr_plot3d_kind kind,
                                   const dvr_plot3d_options *options, dvr_plot3d **out,
                                   dvr_error *err)
{
    static const dvr_allocator none = { NULL, NULL, NULL };
    const dvr_allocator *a = options ? &options->allocator : &none;
    unsigned char *data;
    size_t size;
    dvr_result r;
    if (out) *out = NULL;
    if (!path || !out)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_plot3d_read: %s is NULL",
                         path ? "out" : "path");
    if ((r = dvr_io__check_allocator(a, "dvr_plot3d_options.allocator", err))) return r;
#if DVR_IO__MMAP
    if (!a->alloc && (data = (unsigned char *)dvr_io__map(path, &size)) != NULL) {
        r = dvr_io__plot3d_parse(data, size, kind, options, 1, out, err);
        if (r == DVR_OK && dvr_io__p3d_borrowed(*out)) (*out)->mapping_owned = 1;
        else {                                  /* nothing kept in it */
            if (r == DVR_OK) (*out)->mapping = NULL, (*out)->mapping_size = 0;
            munmap(data, size);
        }
    } else
#endif
    {
        if ((r = dvr_io__read_whole(path, a, &data, &size, err))) return r;
        r = dvr_plot3d_parse(data, size, kind, options, out, err);
        dvr__free(a, data);
    }
    if (r != DVR_OK && err) {
        char message[sizeof err->message];
        memcpy(message, err->message, sizeof message);
        dvr__fail(err, r, "%s: %s", path, message);
    }
    return r;
}
#endif

/* Frees every array (but those in the file's mapping), the blocks and p, with the allocator p
   was made with; unmaps the file. */
DVR_DEF void dvr_plot3d_free(dvr_plot3d *p)
{
    int b;
    dvr_allocator a;
    if (!p) return;
    a = p->allocator;
    for (b = 0; p->blocks && b < p->block_count; b++) {
        dvr_plot3d_block *blk = &p->blocks[b];
        void *arr[6] = { blk->x, blk->y, blk->z, blk->iblank, blk->q, blk->f };
        for (int k = 0; k < 6; k++)
            if (!dvr_io__p3d_in_mapping(p, arr[k])) dvr__free(&a, arr[k]);
    }
    dvr__free(&a, p->blocks);
#if DVR_IO__MMAP
    if (p->mapping && p->mapping_owned) munmap(p->mapping, p->mapping_size);
#endif
    dvr__free(&a, p);
}

DVR_DEF dvr_result dvr_plot3d_match(const dvr_plot3d *grid, const dvr_plot3d *data,
                                    dvr_error *err)
{
    int b;
    if (!grid || !data)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_plot3d_match: %s is NULL",
                         grid ? "data" : "grid");
    if (grid->block_count != data->block_count)
        return dvr__fail(err, DVR_ERROR_FORMAT,
                         "the grid has %d blocks, the %s file %d", grid->block_count,
                         dvr_io__p3d_kind_name(data->kind), data->block_count);
    for (b = 0; b < grid->block_count; b++) {
        const dvr_plot3d_block *g = &grid->blocks[b], *d = &data->blocks[b];
        if (g->ni != d->ni || g->nj != d->nj || g->nk != d->nk)
            return dvr__fail(err, DVR_ERROR_FORMAT,
                             "block %d: the grid is %d x %d x %d, the %s file %d x %d x %d",
                             b + 1, g->ni, g->nj, g->nk, dvr_io__p3d_kind_name(data->kind), d->ni,
                             d->nj, d->nk);
    }
    return dvr__ok(err);
}

/* ---- io-impl-plot3d 6: derived scalars ---- */

static const char *const dvr_io__p3d_function_names[DVR_P3D_FUNCTION_COUNT][2] = {
    /* our name, VTK's array name */
    { "density", "Density" },
    { "pressure", "Pressure" },
    { "temperature", "Temperature" },
    { "mach", "MachNumber" },
    { "velocity", "VelocityMagnitude" },
    { "entropy", "Entropy" },
    { "energy", "StagnationEnergy" },
    { "enthalpy", "Enthalpy" },
    { "soundspeed", "SoundSpeed" },
    { "kinetic", "KineticEnergy" },
    { "cp", "PressureCoefficient" },
};

DVR_DEF const char *dvr_plot3d_function_name(dvr_plot3d_function f)
{
    return (int)f >= 0 && f < DVR_P3D_FUNCTION_COUNT ? dvr_io__p3d_function_names[f][0] : NULL;
}

DVR_DEF dvr_result dvr_plot3d_function_from_name(const char *name, dvr_plot3d_function *out,
                                                 dvr_error *err)
{
    int i, k;
    if (!name || !out)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "dvr_plot3d_function_from_name: %s is NULL", name ? "out" : "name");
    for (i = 0; i < DVR_P3D_FUNCTION_COUNT; i++) {
        for (k = 0; k < 2; k++) {
            if (dvr_io__same_nocase(name, strlen(name), dvr_io__p3d_function_names[i][k])) {
                *out = (dvr_plot3d_function)i;
                return dvr__ok(err);
            }
        }
    }
    return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                     "unknown Plot3D function '%.64s'; expected density, pressure, "
                     "temperature, mach, velocity, entropy, energy, enthalpy, soundspeed, "
                     "kinetic or cp", name);
}

/* Pressure is clamped to this under square roots and logarithms. */
#define DVR_IO__P3D_MIN_PRESSURE 1e-30

DVR_DEF dvr_result dvr_plot3d_derive(const dvr_plot3d *q, int block, dvr_plot3d_function f,
                                     double gamma, dvr_type out_type, void *out,
                                     dvr_error *err)
{
    const dvr_plot3d_block *b;
    const unsigned char *base;
    size_t n, i, esize;
    double gamma_inf;
    int per_point_gamma;
    if (!q || !out)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_plot3d_derive: %s is NULL",
                         q ? "out" : "q");
    if (q->kind != DVR_PLOT3D_Q)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "dvr_plot3d_derive needs a Q file, this is a %s file",
                         dvr_io__p3d_kind_name(q->kind));
    if (block < 0 || block >= q->block_count)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "block %d does not exist (the file has %d blocks, numbered from 0)",
                         block, q->block_count);
    if ((int)f < 0 || f >= DVR_P3D_FUNCTION_COUNT)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "function %d is out of range", (int)f);
    if (out_type != DVR_TYPE_FLOAT32 && out_type != DVR_TYPE_FLOAT64)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "out_type %d is not a dvr_type",
                         (int)out_type);
    if (gamma != 0.0 && !(gamma > 1.0 && gamma < 1e30))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "gamma %g: expected 0 (the file's or 1.4) or a value > 1", gamma);
    b = &q->blocks[block];
    if (b->nq < 5 || !b->q)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "block %d has %d variables, not 5",
                         block, b->nq);
    if (f == DVR_P3D_PRESSURE_COEFFICIENT && b->fsmach == 0.0)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "the pressure coefficient divides by fsmach^2/2, and block %d has "
                         "fsmach = 0", block);
    n = b->point_count;
    esize = b->type == DVR_TYPE_FLOAT64 ? sizeof(double) : sizeof(float);
    base = (const unsigned char *)b->q;
    gamma_inf = gamma > 0.0 ? gamma : b->gamma > 1.0 ? b->gamma : 1.4;
    per_point_gamma = gamma == 0.0 && b->nq >= 6;   /* OVERFLOW q6 */

    for (i = 0; i < n; i++) {
        double rho = dvr__read_real(base, b->type, i);
        double mx = dvr__read_real(base + 1 * n * esize, b->type, i);
        double my = dvr__read_real(base + 2 * n * esize, b->type, i);
        double mz = dvr__read_real(base + 3 * n * esize, b->type, i);
        double e0 = dvr__read_real(base + 4 * n * esize, b->type, i);
        double g = gamma_inf, d, u, v, w, v2, p, pc, value;
        if (per_point_gamma) {
            double g6 = dvr__read_real(base + 5 * n * esize, b->type, i);
            if (g6 > 1.0) g = g6;
        }
        d = rho != 0.0 ? rho : 1.0;            /* VTK: density 0 is taken as 1 */
        u = mx / d;
        v = my / d;
        w = mz / d;
        v2 = u * u + v * v + w * w;
        p = (g - 1.0) * (e0 - 0.5 * d * v2);
        pc = p > DVR_IO__P3D_MIN_PRESSURE ? p : DVR_IO__P3D_MIN_PRESSURE;   /* for sqrt, log */
        switch (f) {
        case DVR_P3D_DENSITY: value = rho; break;
        case DVR_P3D_PRESSURE: value = p; break;
        case DVR_P3D_TEMPERATURE: value = p / d; break;                 /* R = 1 */
        case DVR_P3D_MACH: value = sqrt(v2) / sqrt(g * pc / d); break;
        case DVR_P3D_VELOCITY_MAGNITUDE: value = sqrt(v2); break;
        case DVR_P3D_ENTROPY:                      /* cv = R/(g-1), p_inf = 1/gamma_inf */
            value = 1.0 / (g - 1.0) * log((pc * gamma_inf) / pow(d, g));
            break;
        case DVR_P3D_STAGNATION_ENERGY: value = e0; break;
        case DVR_P3D_ENTHALPY: value = g * (e0 / d - 0.5 * v2); break;
        case DVR_P3D_SOUND_SPEED: value = sqrt(g * pc / d); break;
        case DVR_P3D_KINETIC_ENERGY: value = 0.5 * v2; break;
        case DVR_P3D_PRESSURE_COEFFICIENT:
            value = (p - 1.0 / gamma_inf) / (0.5 * b->fsmach * b->fsmach);
            break;
        default: value = 0.0; break;
        }
        if (out_type == DVR_TYPE_FLOAT32) ((float *)out)[i] = (float)value;
        else ((double *)out)[i] = value;
    }
    return dvr__ok(err);
}

/* ---- io-impl-plot3d 7: blocks as dvr grids ---- */
DVR_DEF dvr_result dvr_plot3d_grid(const dvr_plot3d *xyz, int block, const void *scalar,
                                   dvr_type scalar_type, dvr_grid *out, dvr_error *err)
{
    static const char *const types[2] = { "float32", "float64" };
    const dvr_plot3d_block *b;
    if (out) memset(out, 0, sizeof *out);
    if (!xyz || !scalar || !out)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_plot3d_grid: %s is NULL",
                         !xyz ? "xyz" : !scalar ? "scalar" : "out");
    if (xyz->kind != DVR_PLOT3D_XYZ)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "dvr_plot3d_grid needs a grid (XYZ) file, this is a %s file",
                         dvr_io__p3d_kind_name(xyz->kind));
    if (block < 0 || block >= xyz->block_count)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "block %d does not exist (the file has %d blocks, numbered from 0)",
                         block, xyz->block_count);
    b = &xyz->blocks[block];
    if (scalar_type != b->type)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT,
                         "block %d: the scalar is %s, the coordinates %s; a grid has one type "
                         "(derive the scalar in the block's type)", block + 1,
                         (unsigned)scalar_type < 2 ? types[scalar_type] : "not a dvr_type",
                         types[b->type == DVR_TYPE_FLOAT64]);
    if (b->ni < 2 || b->nj < 2 || b->nk < 2)
        return dvr__fail(err, DVR_ERROR_UNSUPPORTED, "block %d is %d x %d x %d; a volume needs "
                         "at least 2 points each way", block + 1, b->ni, b->nj, b->nk);
    out->kind = DVR_GRID_CURVILINEAR;
    out->type = b->type;
    out->ni = b->ni;
    out->nj = b->nj;
    out->nk = b->nk;
    out->x = b->x;
    out->y = b->y;
    out->z = b->z;
    out->iblank = b->iblank;
    out->scalar = scalar;
    return dvr__ok(err);
}
/* ---- >>io-impl-json: a strict JSON reader (RFC 8259) ----------------------- */
/* The whole text becomes an array of nodes in document order; a container's children follow
   it, linked by `next` (an object's children alternate key, value). Strings stay in the text
   and are decoded when compared. */
enum {
    DVR_IO__J_NULL = 0, DVR_IO__J_FALSE, DVR_IO__J_TRUE, DVR_IO__J_NUMBER, DVR_IO__J_STRING,
    DVR_IO__J_ARRAY, DVR_IO__J_OBJECT
};
#define DVR_IO__J_MAX_DEPTH 256

typedef struct dvr_io__jnode {
    int type;
    int word;                    /* NUMBER: 1 if written NaN, Infinity or -Infinity */
    size_t pos, len;             /* the value's text (STRING: between the quotes) */
    double num;
    size_t count;                /* ARRAY: elements; OBJECT: members */
    size_t first, next;          /* first child, next sibling (0: none; node 0 is the root) */
} dvr_io__jnode;

typedef struct dvr_io__json {
    const unsigned char *p;
    size_t n, pos;
    const char *name;
    dvr_error *err;
    const dvr_allocator *alloc;
    dvr_io__jnode *nodes;
    size_t count, cap;
} dvr_io__json;

/* "line L, column C" of a byte offset (columns count bytes, from 1). */
static void dvr_io__jplace(const dvr_io__json *J, size_t pos, char *buf, size_t cap)
{
    size_t i, line = 1, col = 1;
    for (i = 0; i < pos && i < J->n; i++) {
        if (J->p[i] == '\n') {
            line++;
            col = 1;
        } else {
            col++;
        }
    }
    snprintf(buf, cap, "line %zu, column %zu", line, col);
}

static dvr_result dvr_io__jfail(const dvr_io__json *J, size_t pos, dvr_result code,
                                const char *fmt, ...)
{
    char place[64], msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    dvr_io__jplace(J, pos, place, sizeof place);
    return dvr__fail(J->err, code, "%s: %s: %s", J->name, place, msg);
}

/* What is at pos, for "found ...": a quoted character or "the end of the file". */
static void dvr_io__jfound(const dvr_io__json *J, size_t pos, char *buf, size_t cap)
{
    unsigned char ch;
    if (pos >= J->n) {
        snprintf(buf, cap, "the end of the file");
        return;
    }
    ch = J->p[pos];
    if (ch >= 0x20 && ch < 0x7f) snprintf(buf, cap, "'%c'", ch);
    else snprintf(buf, cap, "byte 0x%02x", ch);
}

static void dvr_io__jspace(dvr_io__json *J)
{
    while (J->pos < J->n && (J->p[J->pos] == ' ' || J->p[J->pos] == '\t'
                             || J->p[J->pos] == '\n' || J->p[J->pos] == '\r'))
        J->pos++;
}

/* A new node (its index in *out), all zero but type and pos. */
static dvr_result dvr_io__jnew(dvr_io__json *J, int type, size_t pos, size_t *out)
{
    if (J->count == J->cap) {
        size_t cap = J->cap ? 2 * J->cap : 64;
        dvr_io__jnode *grown = cap > ((size_t)-1) / sizeof *grown ? NULL
            : (dvr_io__jnode *)dvr__alloc(J->alloc, cap * sizeof *grown);
        if (!grown)
            return dvr__fail(J->err, DVR_ERROR_OUT_OF_MEMORY, "%s: out of memory for %zu JSON "
                             "values", J->name, cap);
        if (J->count) memcpy(grown, J->nodes, J->count * sizeof *grown);
        dvr__free(J->alloc, J->nodes);
        J->nodes = grown;
        J->cap = cap;
    }
    memset(&J->nodes[J->count], 0, sizeof J->nodes[J->count]);
    J->nodes[J->count].type = type;
    J->nodes[J->count].pos = pos;
    *out = J->count++;
    return DVR_OK;
}

static int dvr_io__jhex(int ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    ch = dvr_io__lower(ch);
    return ch >= 'a' && ch <= 'f' ? ch - 'a' + 10 : -1;
}

/* A string, J->pos at its opening quote. */
static dvr_result dvr_io__jstring(dvr_io__json *J, size_t *out)
{
    size_t start = J->pos, i;
    dvr_result r = dvr_io__jnew(J, DVR_IO__J_STRING, start, out);
    if (r) return r;
    J->pos++;
    while (J->pos < J->n && J->p[J->pos] != '"') {
        unsigned char ch = J->p[J->pos];
        if (ch < 0x20)
            return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "a control character (byte 0x%02x) "
                                 "inside a string (write it as an escape)", ch);
        if (ch == '\\') {
            unsigned char e = J->pos + 1 < J->n ? J->p[J->pos + 1] : 0;
            if (e == 'u') {
                for (i = 0; i < 4; i++)
                    if (J->pos + 2 + i >= J->n || dvr_io__jhex(J->p[J->pos + 2 + i]) < 0)
                        return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "\\u must be followed "
                                             "by 4 hexadecimal digits");
                J->pos += 6;
                continue;
            }
            if (!e || !strchr("\"\\/bfnrt", e))
                return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "a bad escape in a string "
                                     "(\\\", \\\\, \\/, \\b, \\f, \\n, \\r, \\t or \\uXXXX)");
            J->pos += 2;
            continue;
        }
        J->pos++;
    }
    if (J->pos >= J->n)
        return dvr_io__jfail(J, start, DVR_ERROR_FORMAT, "a string that is never closed (no "
                             "closing '\"')");
    J->nodes[*out].pos = start + 1;
    J->nodes[*out].len = J->pos - start - 1;
    J->pos++;
    return DVR_OK;
}

/* A number (strict JSON grammar), or one of the words NaN, Infinity, -Infinity. */
static dvr_result dvr_io__jnumber(dvr_io__json *J, size_t *out)
{
    static const char *const words[3] = { "NaN", "Infinity", "-Infinity" };
    size_t start = J->pos, i = J->pos, w;
    char buf[512];
    const char *end;
    dvr_result r = dvr_io__jnew(J, DVR_IO__J_NUMBER, start, out);
    if (r) return r;
    for (w = 0; w < 3; w++) {
        size_t len = strlen(words[w]);
        if (J->n - start >= len && !memcmp(J->p + start, words[w], len)) {
            J->nodes[*out].word = 1;
            J->nodes[*out].num = w == 0 ? NAN : w == 1 ? HUGE_VAL : -HUGE_VAL;
            J->nodes[*out].len = len;
            J->pos = start + len;
            return DVR_OK;
        }
    }
    if (J->p[start] == 'N' || J->p[start] == 'I')
        return dvr_io__jfail(J, start, DVR_ERROR_FORMAT, "expected a value (an object, array, "
                             "string, number, true, false or null), found '%c'", J->p[start]);
    if (i < J->n && J->p[i] == '-') i++;
    if (i < J->n && J->p[i] == '0') {
        i++;
    } else if (i < J->n && J->p[i] >= '1' && J->p[i] <= '9') {
        while (i < J->n && J->p[i] >= '0' && J->p[i] <= '9') i++;
    } else {
        return dvr_io__jfail(J, start, DVR_ERROR_FORMAT, "a malformed number (a digit must "
                             "follow '-')");
    }
    if (i < J->n && J->p[i] == '.') {
        i++;
        if (!(i < J->n && J->p[i] >= '0' && J->p[i] <= '9'))
            return dvr_io__jfail(J, start, DVR_ERROR_FORMAT, "a malformed number (a digit must "
                                 "follow '.')");
        while (i < J->n && J->p[i] >= '0' && J->p[i] <= '9') i++;
    }
    if (i < J->n && (J->p[i] == 'e' || J->p[i] == 'E')) {
        i++;
        if (i < J->n && (J->p[i] == '+' || J->p[i] == '-')) i++;
        if (!(i < J->n && J->p[i] >= '0' && J->p[i] <= '9'))
            return dvr_io__jfail(J, start, DVR_ERROR_FORMAT, "a malformed number (digits must "
                                 "follow the exponent's 'e')");
        while (i < J->n && J->p[i] >= '0' && J->p[i] <= '9') i++;
    }
    if (i < J->n && ((J->p[i] >= '0' && J->p[i] <= '9') || J->p[i] == '.'))
        return dvr_io__jfail(J, start, DVR_ERROR_FORMAT, "a malformed number (JSON allows no "
                             "leading zeros)");
    if (i - start >= sizeof buf)
        return dvr_io__jfail(J, start, DVR_ERROR_LIMIT, "a number of %zu characters (at most "
                             "%zu)", i - start, sizeof buf - 1);
    memcpy(buf, J->p + start, i - start);
    buf[i - start] = '\0';
    J->nodes[*out].num = dvr_parse_number(buf, &end);
    J->nodes[*out].len = i - start;
    J->pos = i;
    return DVR_OK;
}

static dvr_result dvr_io__jvalue(dvr_io__json *J, int depth, size_t *out);

/* An array or an object, J->pos at '[' or '{'. */
static dvr_result dvr_io__jcontainer(dvr_io__json *J, int depth, size_t *out)
{
    int is_obj = J->p[J->pos] == '{';
    char close = is_obj ? '}' : ']', found[32];
    size_t self, prev = 0, child;
    dvr_result r = dvr_io__jnew(J, is_obj ? DVR_IO__J_OBJECT : DVR_IO__J_ARRAY, J->pos, &self);
    if (r) return r;
    *out = self;
    if (depth >= DVR_IO__J_MAX_DEPTH)
        return dvr_io__jfail(J, J->pos, DVR_ERROR_LIMIT, "arrays and objects nested more than %d "
                             "deep", DVR_IO__J_MAX_DEPTH);
    J->pos++;
    dvr_io__jspace(J);
    if (J->pos < J->n && J->p[J->pos] == close) {
        J->pos++;
        return DVR_OK;
    }
    for (;;) {
        dvr_io__jspace(J);
        if (is_obj) {
            size_t key;
            if (J->pos >= J->n || J->p[J->pos] != '"') {
                dvr_io__jfound(J, J->pos, found, sizeof found);
                return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "expected a key (a string in "
                                     "double quotes), found %s", found);
            }
            if ((r = dvr_io__jstring(J, &key))) return r;
            if (prev) J->nodes[prev].next = key;
            else J->nodes[self].first = key;
            prev = key;
            dvr_io__jspace(J);
            if (J->pos >= J->n || J->p[J->pos] != ':') {
                dvr_io__jfound(J, J->pos, found, sizeof found);
                return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "expected ':' after the key, "
                                     "found %s", found);
            }
            J->pos++;
        }
        if ((r = dvr_io__jvalue(J, depth + 1, &child))) return r;
        if (prev) J->nodes[prev].next = child;
        else J->nodes[self].first = child;
        prev = child;
        J->nodes[self].count++;
        dvr_io__jspace(J);
        if (J->pos < J->n && J->p[J->pos] == ',') {
            J->pos++;
            continue;
        }
        if (J->pos < J->n && J->p[J->pos] == close) {
            J->pos++;
            return DVR_OK;
        }
        dvr_io__jfound(J, J->pos, found, sizeof found);
        return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "expected ',' or '%c' %s, found %s",
                             close, is_obj ? "after a member of the object" : "after an element "
                             "of the array", found);
    }
}

static dvr_result dvr_io__jvalue(dvr_io__json *J, int depth, size_t *out)
{
    static const char *const words[3] = { "null", "false", "true" };
    char found[32];
    unsigned char ch;
    size_t w;
    dvr_io__jspace(J);
    if (J->pos >= J->n)
        return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "expected a value, found the end of "
                             "the file (truncated?)");
    ch = J->p[J->pos];
    if (ch == '{' || ch == '[') return dvr_io__jcontainer(J, depth, out);
    if (ch == '"') return dvr_io__jstring(J, out);
    if (ch == '-' || (ch >= '0' && ch <= '9') || ch == 'N' || ch == 'I')
        return dvr_io__jnumber(J, out);
    for (w = 0; w < 3; w++) {
        size_t len = strlen(words[w]);
        if (J->n - J->pos >= len && !memcmp(J->p + J->pos, words[w], len)) {
            dvr_result r = dvr_io__jnew(J, DVR_IO__J_NULL + (int)w, J->pos, out);
            J->nodes[*out].len = len;
            J->pos += len;
            return r;
        }
    }
    dvr_io__jfound(J, J->pos, found, sizeof found);
    return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "expected a value (an object, array, "
                         "string, number, true, false or null), found %s", found);
}

/* The whole text: one value and nothing after it but blanks (a UTF-8 byte-order mark before
   it is skipped). */
static dvr_result dvr_io__jparse(dvr_io__json *J)
{
    size_t root;
    dvr_result r;
    if (J->n >= 3 && J->p[0] == 0xef && J->p[1] == 0xbb && J->p[2] == 0xbf) J->pos = 3;
    if ((r = dvr_io__jvalue(J, 0, &root))) return r;
    dvr_io__jspace(J);
    if (J->pos < J->n) {
        char found[32];
        dvr_io__jfound(J, J->pos, found, sizeof found);
        return dvr_io__jfail(J, J->pos, DVR_ERROR_FORMAT, "text after the end of the JSON value "
                             "(found %s)", found);
    }
    return DVR_OK;
}

static void dvr_io__jput_utf8(char *buf, size_t cap, size_t *o, unsigned long u)
{
    unsigned char b[4];
    int k, n;
    if (u < 0x80) { b[0] = (unsigned char)u; n = 1; }
    else if (u < 0x800) {
        b[0] = (unsigned char)(0xc0 | (u >> 6)); b[1] = (unsigned char)(0x80 | (u & 0x3f)); n = 2;
    }
    else if (u < 0x10000) {
        b[0] = (unsigned char)(0xe0 | (u >> 12)); b[1] = (unsigned char)(0x80 | ((u >> 6) & 0x3f));
        b[2] = (unsigned char)(0x80 | (u & 0x3f)); n = 3;
    } else {
        b[0] = (unsigned char)(0xf0 | (u >> 18)); b[1] = (unsigned char)(0x80 | ((u >> 12) & 0x3f));
        b[2] = (unsigned char)(0x80 | ((u >> 6) & 0x3f)); b[3] = (unsigned char)(0x80 | (u & 0x3f));
        n = 4;
    }
    for (k = 0; k < n; k++) {
        if (*o + 1 < cap) buf[*o] = (char)b[k];
        (*o)++;
    }
}

static unsigned long dvr_io__jhex4(const unsigned char *s)
{
    return (unsigned long)(dvr_io__jhex(s[0]) << 12 | dvr_io__jhex(s[1]) << 8
                           | dvr_io__jhex(s[2]) << 4 | dvr_io__jhex(s[3]));
}

/* A STRING node decoded into buf (UTF-8, NUL-terminated, cut to cap - 1 bytes); 1 if it fit.
   A lone surrogate becomes U+FFFD. */
static int dvr_io__jstr(const dvr_io__json *J, size_t node, char *buf, size_t cap)
{
    const dvr_io__jnode *s = &J->nodes[node];
    const unsigned char *p = J->p + s->pos;
    size_t i = 0, o = 0;
    while (i < s->len) {
        if (p[i] != '\\') {
            if (o + 1 < cap) buf[o] = (char)p[i];
            o++;
            i++;
            continue;
        }
        if (p[i + 1] == 'u') {
            unsigned long u = dvr_io__jhex4(p + i + 2);
            i += 6;
            if (u >= 0xd800 && u < 0xdc00 && i + 6 <= s->len && p[i] == '\\' && p[i + 1] == 'u') {
                unsigned long lo = dvr_io__jhex4(p + i + 2);
                if (lo >= 0xdc00 && lo < 0xe000) {
                    u = 0x10000 + ((u - 0xd800) << 10) + (lo - 0xdc00);
                    i += 6;
                }
            }
            if (u >= 0xd800 && u < 0xe000) u = 0xfffd;
            dvr_io__jput_utf8(buf, cap, &o, u);
            continue;
        }
        {
            static const char from[] = "\"\\/bfnrt", to[] = "\"\\/\b\f\n\r\t";
            const char *k = strchr(from, p[i + 1]);
            if (o + 1 < cap) buf[o] = k ? to[k - from] : '?';
            o++;
            i += 2;
        }
    }
    buf[o < cap ? o : cap - 1] = '\0';
    return o < cap;
}

static const char *dvr_io__jtype_name(int type)
{
    static const char *const names[7] = { "null", "false", "true", "a number", "a string",
                                          "an array", "an object" };
    return type >= 0 && type < 7 ? names[type] : "?";
}

/* The value of member `key` of an OBJECT node: 1 and *out, 0 if absent; an error (returned in
   *r) if the key appears twice. */
static int dvr_io__jget(const dvr_io__json *J, size_t obj, const char *key, size_t *out,
                        dvr_result *r)
{
    size_t k, found = 0;
    char buf[64];
    *r = DVR_OK;
    for (k = J->nodes[obj].first; k; k = J->nodes[J->nodes[k].next].next) {
        if (dvr_io__jstr(J, k, buf, sizeof buf) && !strcmp(buf, key)) {
            if (found) {
                *r = dvr_io__jfail(J, J->nodes[k].pos - 1, DVR_ERROR_FORMAT, "\"%s\" appears "
                                   "twice in the object", key);
                return 0;
            }
            found = J->nodes[k].next;
        }
    }
    *out = found;
    return found != 0;
}

/* ---- >>io-impl-preset: ParaView presets as dvr transfer functions ----------- */
enum { DVR_IO__CS_RGB = 0, DVR_IO__CS_HSV, DVR_IO__CS_LAB, DVR_IO__CS_DIVERGING, DVR_IO__CS_STEP };
static const char *const dvr_io__cs_names[5] = { "RGB", "HSV", "Lab", "Diverging", "Step" };

/* The two curves of a preset, after rescaling: colour nodes x r g b, opacity nodes x a m h. */
typedef struct dvr_io__pv {
    int space, hsv_wrap;
    const double *c, *o;
    size_t nc, no;
    double unit, tol;
} dvr_io__pv;

/* vtkMath's conversions (Common/Core/vtkMath.cxx: RGBToHSV, HSVToRGB, RGBToXYZ, XYZToLab,
   LabToXYZ, XYZToRGB), the same formulas and constants: sRGB transfer curve, the sRGB/D65
   matrices to 4 digits, white 0.9505, 1, 1.089, CIE's 0.008856 and 7.787 linear toe. */
static void dvr_io__rgb_to_hsv(const double c[3], double hsv[3])
{
    double mx = c[0], mn = c[0];
    int k;
    for (k = 1; k < 3; k++) {
        if (c[k] > mx) mx = c[k];
        if (c[k] < mn) mn = c[k];
    }
    hsv[2] = mx;
    hsv[1] = mx > 0 ? (mx - mn) / mx : 0;
    if (hsv[1] > 0) {
        double d = mx - mn, h;
        if (c[0] == mx) h = (c[1] - c[2]) / d / 6;
        else if (c[1] == mx) h = 1.0 / 3 + (c[2] - c[0]) / d / 6;
        else h = 2.0 / 3 + (c[0] - c[1]) / d / 6;
        hsv[0] = h < 0 ? h + 1 : h;
    } else {
        hsv[0] = 0;
    }
}

static void dvr_io__hsv_to_rgb(const double hsv[3], double c[3])
{
    double h = hsv[0], s = hsv[1], v = hsv[2], f, p, q, t;
    int sector;
    h = (h - floor(h)) * 6;                 /* 0 .. 6, hue 1 is hue 0 */
    sector = (int)h;
    if (sector > 5) sector = 5;
    f = h - sector;
    p = v * (1 - s);
    q = v * (1 - s * f);
    t = v * (1 - s * (1 - f));
    switch (sector) {
    case 0: c[0] = v; c[1] = t; c[2] = p; break;
    case 1: c[0] = q; c[1] = v; c[2] = p; break;
    case 2: c[0] = p; c[1] = v; c[2] = t; break;
    case 3: c[0] = p; c[1] = q; c[2] = v; break;
    case 4: c[0] = t; c[1] = p; c[2] = v; break;
    default: c[0] = v; c[1] = p; c[2] = q; break;
    }
}

static const double dvr_io__white[3] = { 0.9505, 1.0, 1.089 };

static void dvr_io__rgb_to_lab(const double c[3], double lab[3])
{
    double l[3], f[3];
    int k;
    for (k = 0; k < 3; k++) l[k] = c[k] > 0.04045 ? pow((c[k] + 0.055) / 1.055, 2.4) : c[k] / 12.92;
    f[0] = (0.4124 * l[0] + 0.3576 * l[1] + 0.1805 * l[2]) / dvr_io__white[0];
    f[1] = (0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]) / dvr_io__white[1];
    f[2] = (0.0193 * l[0] + 0.1192 * l[1] + 0.9505 * l[2]) / dvr_io__white[2];
    for (k = 0; k < 3; k++) f[k] = f[k] > 0.008856 ? cbrt(f[k]) : 7.787 * f[k] + 16.0 / 116;
    lab[0] = 116 * f[1] - 16;
    lab[1] = 500 * (f[0] - f[1]);
    lab[2] = 200 * (f[1] - f[2]);
}

static void dvr_io__lab_to_rgb(const double lab[3], double c[3])
{
    double f[3], xyz[3], mx;
    int k;
    f[1] = (lab[0] + 16) / 116;
    f[0] = lab[1] / 500 + f[1];
    f[2] = f[1] - lab[2] / 200;
    for (k = 0; k < 3; k++) {
        double cube = f[k] * f[k] * f[k];
        xyz[k] = dvr_io__white[k] * (cube > 0.008856 ? cube : (f[k] - 16.0 / 116) / 7.787);
    }
    c[0] = 3.2406 * xyz[0] - 1.5372 * xyz[1] - 0.4986 * xyz[2];
    c[1] = -0.9689 * xyz[0] + 1.8758 * xyz[1] + 0.0415 * xyz[2];
    c[2] = 0.0557 * xyz[0] - 0.2040 * xyz[1] + 1.0570 * xyz[2];
    for (k = 0; k < 3; k++)
        c[k] = c[k] > 0.0031308 ? 1.055 * pow(c[k], 1 / 2.4) - 0.055 : 12.92 * c[k];
    mx = c[0] > c[1] ? c[0] : c[1];       /* out of gamut: scaled down, then clipped at 0 */
    if (c[2] > mx) mx = c[2];
    for (k = 0; k < 3; k++) {
        if (mx > 1) c[k] /= mx;
        if (c[k] < 0) c[k] = 0;
    }
}

/* Moreland's diverging interpolation as vtkColorTransferFunction does it
   (vtkColorTransferFunctionInterpolateDiverging): Msh is L*a*b* in polar form (M the length,
   s the angle from the L axis, h the hue angle). upper: the side of the inserted white that
   the interval being sampled lies on (t is in 0..1 across the whole segment). */
static void dvr_io__lab_to_msh(const double lab[3], double msh[3])
{
    msh[0] = sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
    msh[1] = msh[0] > 0.001 ? acos(lab[0] / msh[0]) : 0;
    msh[2] = msh[1] > 0.001 ? atan2(lab[2], lab[1]) : 0;
}

/* A hue for an unsaturated end that keeps the perceived change even (Moreland 2009). */
static double dvr_io__spin_hue(const double msh[3], double m_unsat)
{
    const double pi = 3.14159265358979323846;
    double spin;
    if (msh[0] >= m_unsat - 0.1) return msh[2];
    spin = msh[1] * sqrt(m_unsat * m_unsat - msh[0] * msh[0]) / (msh[0] * sin(msh[1]));
    return msh[2] > -0.3 * pi ? msh[2] + spin : msh[2] - spin;
}

static void dvr_io__diverging(const double c1[3], const double c2[3], double t, int upper,
                              double out[3])
{
    const double pi = 3.14159265358979323846;
    double lab[3], m1[3], m2[3], m[3], dh;
    int k;
    dvr_io__rgb_to_lab(c1, lab);
    dvr_io__lab_to_msh(lab, m1);
    dvr_io__rgb_to_lab(c2, lab);
    dvr_io__lab_to_msh(lab, m2);
    dh = fabs(m1[2] - m2[2]);
    while (dh >= 2 * pi) dh -= 2 * pi;
    if (dh > pi) dh = 2 * pi - dh;
    if (m1[1] > 0.05 && m2[1] > 0.05 && dh > 0.33 * pi) {
        double mid = m1[0] > m2[0] ? m1[0] : m2[0];
        if (mid < 88) mid = 88;
        if (!upper) {
            m2[0] = mid; m2[1] = 0; m2[2] = 0;
            t = 2 * t;
        } else {
            m1[0] = mid; m1[1] = 0; m1[2] = 0;
            t = 2 * t - 1;
        }
    }
    if (m1[1] < 0.05 && m2[1] > 0.05) m1[2] = dvr_io__spin_hue(m2, m1[0]);
    else if (m2[1] < 0.05 && m1[1] > 0.05) m2[2] = dvr_io__spin_hue(m1, m2[0]);
    for (k = 0; k < 3; k++) m[k] = (1 - t) * m1[k] + t * m2[k];
    lab[0] = m[0] * cos(m[1]);
    lab[1] = m[0] * sin(m[1]) * cos(m[2]);
    lab[2] = m[0] * sin(m[1]) * sin(m[2]);
    dvr_io__lab_to_rgb(lab, out);
}

/* The node interval of n nodes of `stride` doubles (x first) that holds ctx, which is never a
   node's value: -1 before the first, n - 1 after the last, else i with x[i] < ctx < x[i+1]. */
static long dvr_io__pv_find(const double *nodes, size_t n, size_t stride, double ctx)
{
    size_t lo = 0, hi = n - 1;
    if (ctx < nodes[0]) return -1;
    if (ctx > nodes[(n - 1) * stride]) return (long)n - 1;
    while (hi - lo > 1) {                  /* nodes[lo] < ctx < nodes[hi] */
        size_t mid = lo + (hi - lo) / 2;
        if (nodes[mid * stride] < ctx) lo = mid;
        else hi = mid;
    }
    return (long)lo;
}

/* The colour at x, on the interval of breaks around ctx (ctx decides the segment and the side of
   every break, x where on it: the ends of an interval get their one-sided values). */
static void dvr_io__pv_color(const dvr_io__pv *pv, double x, double ctx, double out[3])
{
    long i = dvr_io__pv_find(pv->c, pv->nc, 4, ctx);
    const double *a, *b;
    double t, t_ctx;
    int k;
    if (i < 0 || i >= (long)pv->nc - 1) {
        memcpy(out, pv->c + 4 * (i < 0 ? 0 : pv->nc - 1) + 1, 3 * sizeof(double));
        return;
    }
    a = pv->c + 4 * i;
    b = a + 4;
    if (!(b[0] - a[0] > 0)) {              /* no length (a step; or x values rescaled together) */
        memcpy(out, (ctx < a[0] ? a : b) + 1, 3 * sizeof(double));
        return;
    }
    t = (x - a[0]) / (b[0] - a[0]);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    t_ctx = (ctx - a[0]) / (b[0] - a[0]);
    switch (pv->space) {
    case DVR_IO__CS_STEP:
        memcpy(out, b + 1, 3 * sizeof(double));
        break;
    case DVR_IO__CS_HSV: {
        double h1[3], h2[3], h[3];
        dvr_io__rgb_to_hsv(a + 1, h1);
        dvr_io__rgb_to_hsv(b + 1, h2);
        if (pv->hsv_wrap && fabs(h1[0] - h2[0]) > 0.5) {
            if (h1[0] > h2[0]) h1[0] -= 1;
            else h2[0] -= 1;
        }
        for (k = 0; k < 3; k++) h[k] = (1 - t) * h1[k] + t * h2[k];
        if (h[0] < 0) h[0] += 1;
        dvr_io__hsv_to_rgb(h, out);
        break;
    }
    case DVR_IO__CS_LAB: {
        double l1[3], l2[3], l[3];
        dvr_io__rgb_to_lab(a + 1, l1);
        dvr_io__rgb_to_lab(b + 1, l2);
        for (k = 0; k < 3; k++) l[k] = (1 - t) * l1[k] + t * l2[k];
        dvr_io__lab_to_rgb(l, out);
        break;
    }
    case DVR_IO__CS_DIVERGING:
        dvr_io__diverging(a + 1, b + 1, t, t_ctx >= 0.5, out);
        break;
    default:
        for (k = 0; k < 3; k++) out[k] = (1 - t) * a[1 + k] + t * b[1 + k];
        break;
    }
}

/* The midpoint of opacity segment i, kept off its ends as VTK keeps it. */
static double dvr_io__pv_mid(const double *seg)
{
    double m = seg[2];
    return m < 0.00001 ? 0.00001 : m > 0.99999 ? 0.99999 : m;
}

/* The opacity at x (ctx as for the colour): vtkPiecewiseFunction's curve (see >>io-api-preset). */
static double dvr_io__pv_alpha(const dvr_io__pv *pv, double x, double ctx)
{
    long i = dvr_io__pv_find(pv->o, pv->no, 4, ctx);
    const double *a;
    double t, m, h, y1, y2, v, lo, hi;
    int below;
    if (i < 0 || i >= (long)pv->no - 1) return pv->o[4 * (i < 0 ? 0 : pv->no - 1) + 1];
    a = pv->o + 4 * i;
    y1 = a[1];
    y2 = a[5];
    if (!(a[4] - a[0] > 0)) return ctx < a[0] ? y1 : y2;    /* no length: a step (also where x values,
                                                               far apart in the file, rescale to one) */
    m = dvr_io__pv_mid(a);
    h = a[3];
    t = (x - a[0]) / (a[4] - a[0]);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    below = (ctx - a[0]) / (a[4] - a[0]) < m;
    t = below ? 0.5 * t / m : 0.5 + 0.5 * (t - m) / (1 - m);
    if (h > 0.99) return below ? y1 : y2;
    if (h < 0.01) return (1 - t) * y1 + t * y2;
    if (t < 0.5) t = 0.5 * pow(2 * t, 1 + 10 * h);
    else if (t > 0.5) t = 1 - 0.5 * pow(2 * (1 - t), 1 + 10 * h);
    {
        double t2 = t * t, t3 = t2 * t, slope = (1 - h) * (y2 - y1);
        v = (2 * t3 - 3 * t2 + 1) * y1 + (-2 * t3 + 3 * t2) * y2 + (t3 - 2 * t2 + t) * slope
            + (t3 - t2) * slope;
    }
    lo = y1 < y2 ? y1 : y2;
    hi = y1 < y2 ? y2 : y1;
    return v < lo ? lo : v > hi ? hi : v;
}

/* r, g, b, tau at x on the interval around ctx. */
static void dvr_io__pv_eval(const dvr_io__pv *pv, double x, double ctx, double v[4])
{
    double a = dvr_io__pv_alpha(pv, x, ctx);
    dvr_io__pv_color(pv, x, ctx, v);
    if (a > DVR_IO_PRESET_MAX_OPACITY) a = DVR_IO_PRESET_MAX_OPACITY;
    v[3] = -log1p(-a) / pv->unit;
}

/* v approximates w within the tolerance times `scale` (1: the check of the bisection; tiny: the
   same point twice). */
static int dvr_io__pv_close(const dvr_io__pv *pv, const double v[4], const double w[4],
                            double scale)
{
    double tol = pv->tol * scale;
    return fabs(v[0] - w[0]) <= tol && fabs(v[1] - w[1]) <= tol && fabs(v[2] - w[2]) <= tol
        && fabs(v[3] - w[3]) <= tol * (w[3] + 1 / pv->unit);
}

typedef struct dvr_io__pv_out {
    dvr_tf_point *p;
    size_t n, cap;
    const dvr_allocator *alloc;
} dvr_io__pv_out;

/* Appends (x, v), unless the last point is the same point (one-sided values that agree). */
static dvr_result dvr_io__pv_push(const dvr_io__pv *pv, dvr_io__pv_out *o, double x,
                                  const double v[4], dvr_error *err, const char *name)
{
    if (o->n) {
        const dvr_tf_point *q = &o->p[o->n - 1];
        double w[4];
        w[0] = q->r; w[1] = q->g; w[2] = q->b; w[3] = q->tau;
        if (q->value == x && dvr_io__pv_close(pv, v, w, 1e-9)) return DVR_OK;
    }
    if (o->n == o->cap) {
        size_t cap = o->cap ? 2 * o->cap : 256;
        dvr_tf_point *grown;
        if (o->n >= DVR_IO_PRESET_MAX_POINTS)
            return dvr__fail(err, DVR_ERROR_LIMIT, "%s: the transfer function needs more than %d "
                             "points at this tolerance", name, DVR_IO_PRESET_MAX_POINTS);
        grown = (dvr_tf_point *)dvr__alloc(o->alloc, cap * sizeof *grown);
        if (!grown)
            return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "%s: out of memory for %zu transfer "
                             "function points", name, cap);
        if (o->n) memcpy(grown, o->p, o->n * sizeof *grown);
        dvr__free(o->alloc, o->p);
        o->p = grown;
        o->cap = cap;
    }
    o->p[o->n].value = x;
    o->p[o->n].r = v[0];
    o->p[o->n].g = v[1];
    o->p[o->n].b = v[2];
    o->p[o->n].tau = v[3];
    o->n++;
    return DVR_OK;
}

/* The points strictly inside (a, b) that bring the line from (a, va) to (b, vb) within the
   tolerance of the curve, in order. */
static dvr_result dvr_io__pv_refine(const dvr_io__pv *pv, dvr_io__pv_out *o, double a,
                                    const double va[4], double b, const double vb[4], double ctx,
                                    int depth, dvr_error *err, const char *name)
{
    double m = 0.5 * (a + b), vm[4];
    int j, k, fits = 1;
    dvr_result r;
    for (j = 1; j < 8 && fits; j++) {
        double x = a + (b - a) * j / 8, v[4], line[4];
        dvr_io__pv_eval(pv, x, ctx, v);
        for (k = 0; k < 4; k++) line[k] = va[k] + (vb[k] - va[k]) * j / 8;
        fits = dvr_io__pv_close(pv, line, v, 0.5);
    }
    if (fits || depth >= 48 || !(m > a && m < b)) return DVR_OK;
    dvr_io__pv_eval(pv, m, ctx, vm);
    if ((r = dvr_io__pv_refine(pv, o, a, va, m, vm, ctx, depth + 1, err, name))
        || (r = dvr_io__pv_push(pv, o, m, vm, err, name)))
        return r;
    return dvr_io__pv_refine(pv, o, m, vm, b, vb, ctx, depth + 1, err, name);
}

static int dvr_io__cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The whole function: constant before the first break, every interval between breaks with its
   one-sided ends and the points inside, constant after the last. */
static dvr_result dvr_io__pv_build(const dvr_io__pv *pv, dvr_io__pv_out *o, dvr_error *err,
                                   const char *name)
{
    size_t nb = 0, i, cap = pv->nc + 2 * pv->no + (pv->space == DVR_IO__CS_DIVERGING ? pv->nc : 0);
    double *brk = (double *)dvr__alloc_array(o->alloc, cap, sizeof(double)), v[4], w[4];
    dvr_result r = DVR_OK;
    if (!brk) return dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    for (i = 0; i < pv->nc; i++) {
        brk[nb++] = pv->c[4 * i];
        if (pv->space == DVR_IO__CS_DIVERGING && i + 1 < pv->nc && pv->c[4 * i + 4] > pv->c[4 * i])
            brk[nb++] = 0.5 * (pv->c[4 * i] + pv->c[4 * i + 4]);
    }
    for (i = 0; i < pv->no; i++) {
        brk[nb++] = pv->o[4 * i];
        if (i + 1 < pv->no && pv->o[4 * i + 4] > pv->o[4 * i])
            brk[nb++] = pv->o[4 * i]
                        + dvr_io__pv_mid(pv->o + 4 * i) * (pv->o[4 * i + 4] - pv->o[4 * i]);
    }
    qsort(brk, nb, sizeof *brk, dvr_io__cmp_double);
    for (i = 1, cap = 1; i < nb; i++)
        if (brk[i] > brk[cap - 1]) brk[cap++] = brk[i];
    nb = cap;
    dvr_io__pv_eval(pv, brk[0], brk[0] - 1, v);         /* before everything */
    r = dvr_io__pv_push(pv, o, brk[0], v, err, name);
    for (i = 0; !r && i + 1 < nb; i++) {
        double a = brk[i], b = brk[i + 1], ctx = 0.5 * (a + b);
        dvr_io__pv_eval(pv, a, ctx, v);
        dvr_io__pv_eval(pv, b, ctx, w);
        if (!(r = dvr_io__pv_push(pv, o, a, v, err, name))
            && !(r = dvr_io__pv_refine(pv, o, a, v, b, w, ctx, 0, err, name)))
            r = dvr_io__pv_push(pv, o, b, w, err, name);
    }
    if (!r) {
        dvr_io__pv_eval(pv, brk[nb - 1], brk[nb - 1] + 1, v);   /* after everything */
        r = dvr_io__pv_push(pv, o, brk[nb - 1], v, err, name);
    }
    dvr__free(o->alloc, brk);
    return r;
}

/* A numeric array member of the preset: *vals (count numbers, allocated), checked to be numbers,
   finite, a multiple of 4 long and not empty; *at their places. 0 and *vals NULL if absent. */
static dvr_result dvr_io__preset_array(const dvr_io__json *J, size_t obj, const char *key,
                                       const char *layout, double **vals, size_t **at,
                                       size_t *count)
{
    size_t node, e, k = 0;
    dvr_result r;
    *vals = NULL;
    *at = NULL;
    *count = 0;
    if (!dvr_io__jget(J, obj, key, &node, &r)) return r;
    if (J->nodes[node].type != DVR_IO__J_ARRAY)
        return dvr_io__jfail(J, J->nodes[node].pos, DVR_ERROR_FORMAT, "\"%s\" must be an array of "
                             "numbers (%s per point), found %s", key, layout,
                             dvr_io__jtype_name(J->nodes[node].type));
    if (J->nodes[node].count == 0)
        return dvr_io__jfail(J, J->nodes[node].pos, DVR_ERROR_FORMAT, "\"%s\" is empty (%s per "
                             "point)", key, layout);
    if (J->nodes[node].count % 4)
        return dvr_io__jfail(J, J->nodes[node].pos, DVR_ERROR_FORMAT, "\"%s\" has %zu numbers, "
                             "not a multiple of 4 (%s per point)", key, J->nodes[node].count,
                             layout);
    *vals = (double *)dvr__alloc_array(J->alloc, J->nodes[node].count, sizeof(double));
    *at = (size_t *)dvr__alloc_array(J->alloc, J->nodes[node].count, sizeof(size_t));
    if (!*vals || !*at)
        return dvr__fail(J->err, DVR_ERROR_OUT_OF_MEMORY, "%s: out of memory for \"%s\"", J->name,
                         key);
    for (e = J->nodes[node].first; e; e = J->nodes[e].next, k++) {
        const dvr_io__jnode *v = &J->nodes[e];
        if (v->type != DVR_IO__J_NUMBER)
            return dvr_io__jfail(J, v->pos - (v->type == DVR_IO__J_STRING), DVR_ERROR_FORMAT,
                                 "\"%s\"[%zu] (point %zu): expected a number, found %s", key, k,
                                 k / 4 + 1, dvr_io__jtype_name(v->type));
        if (!isfinite(v->num))
            return dvr_io__jfail(J, v->pos, DVR_ERROR_FORMAT, "\"%s\"[%zu] (point %zu) is %s", key,
                                 k, k / 4 + 1, v->num != v->num ? "NaN" : v->word ? "infinite"
                                 : "too large (infinite as a double)");
        (*vals)[k] = v->num;
        (*at)[k] = v->pos;
    }
    *count = k;
    return DVR_OK;
}

/* Values non-decreasing, the others of each point in 0..1. */
static dvr_result dvr_io__preset_check(const dvr_io__json *J, const char *key, const double *v,
                                       const size_t *at, size_t n, const char *const what[4])
{
    size_t i;
    int k;
    for (i = 0; i < n; i += 4) {
        if (i && v[i] < v[i - 4])
            return dvr_io__jfail(J, at[i], DVR_ERROR_FORMAT, "\"%s\" point %zu: x = %.17g is below "
                                 "the previous point's %.17g (the values must not decrease)", key,
                                 i / 4 + 1, v[i], v[i - 4]);
        for (k = 1; k < 4; k++)
            if (v[i + k] < 0 || v[i + k] > 1)
                return dvr_io__jfail(J, at[i + k], DVR_ERROR_FORMAT, "\"%s\" point %zu: %s = "
                                     "%.17g is outside 0..1", key, i / 4 + 1, what[k], v[i + k]);
    }
    return DVR_OK;
}

/* The x of n points mapped from their first..last onto [lo, hi] (ParaView's rescaling). */
static void dvr_io__preset_rescale(double *v, size_t n, double lo, double hi)
{
    double x0 = v[0], x1 = v[n - 4];
    size_t i;
    for (i = 0; i < n; i += 4)
        v[i] = x1 > x0 ? lo + (v[i] - x0) / (x1 - x0) * (hi - lo) : 0.5 * (lo + hi);
    if (x1 > x0) {
        v[0] = lo;
        v[n - 4] = hi;
    }
}

/* The preset object of the document: the root object, or an element of the root array. */
static dvr_result dvr_io__preset_pick(const dvr_io__json *J, const char *want, size_t *obj,
                                      size_t *index)
{
    size_t e, k = 0, used = 0;
    char names[240], buf[128];
    dvr_result r;
    *index = 0;
    if (J->nodes[0].type == DVR_IO__J_OBJECT) {
        *obj = 0;
        if (want && *want) {
            size_t nm = 0;
            int named = dvr_io__jget(J, 0, "Name", &nm, &r)
                        && J->nodes[nm].type == DVR_IO__J_STRING;
            if (r) return r;
            if (!named)
                return dvr_io__jfail(J, 0, DVR_ERROR_INVALID_ARGUMENT, "no preset named '%s' (the "
                                     "file holds one preset, without a \"Name\")", want);
            dvr_io__jstr(J, nm, buf, sizeof buf);
            if (strcmp(buf, want))
                return dvr_io__jfail(J, 0, DVR_ERROR_INVALID_ARGUMENT, "no preset named '%s' (the "
                                     "file holds one preset, '%s')", want, buf);
        }
        return DVR_OK;
    }
    if (J->nodes[0].type != DVR_IO__J_ARRAY)
        return dvr_io__jfail(J, J->nodes[0].pos, DVR_ERROR_FORMAT, "expected a preset (an object) "
                             "or an array of presets, found %s",
                             dvr_io__jtype_name(J->nodes[0].type));
    if (!J->nodes[0].count)
        return dvr_io__jfail(J, 0, DVR_ERROR_FORMAT, "an empty array: no preset");
    names[0] = '\0';
    for (e = J->nodes[0].first; e; e = J->nodes[e].next, k++) {
        size_t nm;
        if (J->nodes[e].type != DVR_IO__J_OBJECT)
            return dvr_io__jfail(J, J->nodes[e].pos, DVR_ERROR_FORMAT, "element %zu of the array "
                                 "is %s, not a preset (an object)", k,
                                 dvr_io__jtype_name(J->nodes[e].type));
        if (!want || !*want) {
            *obj = e;
            return DVR_OK;
        }
        if (dvr_io__jget(J, e, "Name", &nm, &r) && J->nodes[nm].type == DVR_IO__J_STRING) {
            int fit = dvr_io__jstr(J, nm, buf, sizeof buf);
            if (fit && !strcmp(buf, want)) {
                *obj = e;
                *index = k;
                return DVR_OK;
            }
            if (used + strlen(buf) + 8 < sizeof names)
                used += (size_t)snprintf(names + used, sizeof names - used, "%s'%s'",
                                         used ? ", " : "", buf);
            else if (used + 5 < sizeof names && !strstr(names, "..."))
                used += (size_t)snprintf(names + used, sizeof names - used, ", ...");
        } else if (r) {
            return r;
        }
    }
    return dvr_io__jfail(J, 0, DVR_ERROR_INVALID_ARGUMENT, "no preset named '%s' among the %zu "
                         "of the array (%s)", want, k, used ? names : "none has a \"Name\"");
}

DVR_DEF void dvr_io_preset_free(dvr_io_preset *p)
{
    dvr_allocator a;
    if (!p) return;
    a = p->allocator;
    dvr__free(&a, p->points);
    memset(p, 0, sizeof *p);
}

static dvr_result dvr_io__preset(dvr_io__json *J, const dvr_io_preset_options *o,
                                 dvr_io_preset *out)
{
    static const char *const rgb_what[4] = { "x", "r", "g", "b" };
    static const char *const op_what[4] = { "x", "opacity", "midpoint", "sharpness" };
    size_t obj = 0, node, nat, rgb_n = 0, op_n = 0;
    double *rgb = NULL, *op = NULL, ramp[8];
    size_t *rgb_at = NULL, *op_at = NULL;
    dvr_io__pv pv;
    dvr_io__pv_out po;
    dvr_result r;
    char buf[64];
    memset(&pv, 0, sizeof pv);
    memset(&po, 0, sizeof po);
    po.alloc = J->alloc;
    if ((r = dvr_io__jparse(J)) || (r = dvr_io__preset_pick(J, o->name, &obj, &out->index)))
        return r;
    nat = J->nodes[obj].pos;
    if (dvr_io__jget(J, obj, "Name", &node, &r) && J->nodes[node].type == DVR_IO__J_STRING)
        dvr_io__jstr(J, node, out->name, sizeof out->name);
    if (r) return r;
    pv.space = DVR_IO__CS_RGB;
    if (dvr_io__jget(J, obj, "ColorSpace", &node, &r)) {
        static const struct { const char *name; int space; } spaces[] = {
            { "RGB", DVR_IO__CS_RGB }, { "HSV", DVR_IO__CS_HSV }, { "Lab", DVR_IO__CS_LAB },
            { "CIELAB", DVR_IO__CS_LAB }, { "Lab/CIEDE2000", DVR_IO__CS_LAB },
            { "Diverging", DVR_IO__CS_DIVERGING }, { "Step", DVR_IO__CS_STEP } };
        size_t s, found = 0;
        if (J->nodes[node].type != DVR_IO__J_STRING)
            return dvr_io__jfail(J, J->nodes[node].pos, DVR_ERROR_FORMAT, "\"ColorSpace\" must be "
                                 "a string, found %s", dvr_io__jtype_name(J->nodes[node].type));
        dvr_io__jstr(J, node, buf, sizeof buf);
        for (s = 0; s < sizeof spaces / sizeof spaces[0] && !found; s++)
            if (dvr_io__same_nocase(buf, strlen(buf), spaces[s].name)) {
                pv.space = spaces[s].space;
                found = 1;
            }
        if (!found)
            return dvr_io__jfail(J, J->nodes[node].pos - 1, DVR_ERROR_FORMAT, "unknown "
                                 "\"ColorSpace\" '%s' (expected RGB, HSV, Lab, CIELAB, "
                                 "Lab/CIEDE2000, Diverging or Step)", buf);
    }
    if (r) return r;
    if (dvr_io__jget(J, obj, "HSVWrap", &node, &r)) {
        int t = J->nodes[node].type;
        if (t != DVR_IO__J_TRUE && t != DVR_IO__J_FALSE
            && !(t == DVR_IO__J_NUMBER && isfinite(J->nodes[node].num)))
            return dvr_io__jfail(J, J->nodes[node].pos, DVR_ERROR_FORMAT, "\"HSVWrap\" must be "
                                 "true, false or a number, found %s", dvr_io__jtype_name(t));
        pv.hsv_wrap = t == DVR_IO__J_TRUE || (t == DVR_IO__J_NUMBER && J->nodes[node].num != 0);
    }
    if (r) return r;
    if (dvr_io__jget(J, obj, "UseLogScale", &node, &r)
        && (J->nodes[node].type == DVR_IO__J_TRUE
            || (J->nodes[node].type == DVR_IO__J_NUMBER && J->nodes[node].num != 0)))
        return dvr_io__jfail(J, J->nodes[node].pos, DVR_ERROR_UNSUPPORTED, "\"UseLogScale\": log-"
                             "scaled presets are not supported");
    if (r) return r;
    r = dvr_io__preset_array(J, obj, "RGBPoints", "x, r, g, b", &rgb, &rgb_at, &rgb_n);
    if (!r && !rgb) {
        int indexed = dvr_io__jget(J, obj, "IndexedColors", &node, &r);
        if (!r && indexed)
            r = dvr_io__jfail(J, nat, DVR_ERROR_UNSUPPORTED, "a categorical preset "
                              "(\"IndexedColors\"): only presets with \"RGBPoints\" are read");
        else if (!r)
            r = dvr_io__jfail(J, nat, DVR_ERROR_FORMAT, "the preset has no \"RGBPoints\" (x, r, "
                              "g, b per point)");
    }
    if (!r) r = dvr_io__preset_check(J, "RGBPoints", rgb, rgb_at, rgb_n, rgb_what);
    if (!r) r = dvr_io__preset_array(J, obj, "Points", "x, opacity, midpoint, sharpness", &op,
                                     &op_at, &op_n);
    if (!r && op) r = dvr_io__preset_check(J, "Points", op, op_at, op_n, op_what);
    if (!r) {
        double lo = o->range[0], hi = o->range[1];
        int rescale = lo < hi;
        out->has_opacity = op != NULL;
        out->color_count = rgb_n / 4;
        out->opacity_count = op_n / 4;
        if (rescale) {
            dvr_io__preset_rescale(rgb, rgb_n, lo, hi);
            if (op) dvr_io__preset_rescale(op, op_n, lo, hi);
        }
        if (!op) {             /* the default: a ramp 0 .. 1 over the colours' span */
            ramp[0] = rgb[0]; ramp[1] = 0; ramp[2] = 0.5; ramp[3] = 0;
            ramp[4] = rgb[rgb_n - 4]; ramp[5] = 1; ramp[6] = 0.5; ramp[7] = 0;
        }
        pv.c = rgb;
        pv.nc = rgb_n / 4;
        pv.o = op ? op : ramp;
        pv.no = op ? op_n / 4 : 2;
        pv.unit = o->opacity_unit > 0 ? o->opacity_unit : 1;
        pv.tol = o->tolerance > 0 ? o->tolerance : DVR_IO_PRESET_TOLERANCE;
        r = dvr_io__pv_build(&pv, &po, J->err, J->name);
    }
    dvr__free(J->alloc, rgb);
    dvr__free(J->alloc, rgb_at);
    dvr__free(J->alloc, op);
    dvr__free(J->alloc, op_at);
    if (r) {
        dvr__free(J->alloc, po.p);
        return r;
    }
    out->points = po.p;
    out->point_count = po.n;
    out->opacity_unit = pv.unit;
    out->hsv_wrap = pv.hsv_wrap;
    dvr_io__copy_name(out->color_space, sizeof out->color_space, dvr_io__cs_names[pv.space]);
    return dvr__ok(J->err);
}

DVR_DEF dvr_result dvr_io_preset_parse(const void *data, size_t size, const char *name,
                                       const dvr_io_preset_options *options,
                                       dvr_io_preset *out, dvr_error *err)
{
    static const dvr_io_preset_options defaults = { { NULL, NULL, NULL }, NULL, 0, { 0, 0 }, 0 };
    const dvr_io_preset_options *o = options ? options : &defaults;
    dvr_io__json J;
    dvr_result r;
    if (!out) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "no output preset given");
    memset(out, 0, sizeof *out);
    if ((r = dvr_io__check_allocator(&o->allocator, "dvr_io_preset_options.allocator", err)))
        return r;
    if (!data && size) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "preset: data is NULL");
    if (!(o->opacity_unit >= 0) || !isfinite(o->opacity_unit) || !(o->tolerance >= 0)
        || !isfinite(o->tolerance) || !isfinite(o->range[0]) || !isfinite(o->range[1])
        || o->range[0] > o->range[1] || (o->range[0] == o->range[1] && o->range[0] != 0))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "dvr_io_preset_options: opacity_unit "
                         "and tolerance must be >= 0 and finite, range lo < hi (or 0, 0)");
    out->allocator = o->allocator;
    memset(&J, 0, sizeof J);
    J.p = (const unsigned char *)data;
    J.n = data ? size : 0;
    J.name = name ? name : "(memory)";
    J.err = err;
    J.alloc = &out->allocator;
    r = dvr_io__preset(&J, o, out);
    dvr__free(J.alloc, J.nodes);
    if (r) dvr_io_preset_free(out);
    return r;
}

#ifndef DVR_NO_STDIO
DVR_DEF dvr_result dvr_io_preset_read(const char *path, const dvr_io_preset_options *options,
                                      dvr_io_preset *out, dvr_error *err)
{
    static const dvr_allocator none = { NULL, NULL, NULL };
    const dvr_allocator *a = options ? &options->allocator : &none;
    unsigned char *data;
    size_t size;
    dvr_result r;
    if (!out) return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "no output preset given");
    memset(out, 0, sizeof *out);
    if ((r = dvr_io__check_allocator(a, "dvr_io_preset_options.allocator", err))
        || (r = dvr_io__read_whole(path, a, &data, &size, err)))
        return r;
    r = dvr_io_preset_parse(data, size, path, options, out, err);
    dvr__free(a, data);
    return r;
}
#endif

DVR_DEF double dvr_io_preset_unit(const dvr_scene_info *info)
{
    double d2 = 0, n;
    int k;
    if (!info || !(info->bounds[0] <= info->bounds[3]) || !(info->bounds[1] <= info->bounds[4])
        || !(info->bounds[2] <= info->bounds[5]))
        return 1;
    for (k = 0; k < 3; k++)
        d2 += (info->bounds[k + 3] - info->bounds[k]) * (info->bounds[k + 3] - info->bounds[k]);
    if (!isfinite(d2)) return 1;
    if (!(d2 > 0)) return 1;          /* a point: ParaView would give 0, which is no unit */
    n = cbrt((double)info->cell_count);
    return n > 0 ? sqrt(d2) / n : sqrt(d2);
}

/* ---- >>io-impl-png ------------------------------------------------------ */
/* dvr_io_png_encode: a bit writer (deflate's bits go least significant first; a Huffman code
   most significant first), the fixed codes of RFC 1951 3.2.6, a greedy LZ77 with one candidate
   per 3-byte hash, and the chunks of the PNG specification. */
typedef struct dvr_io__bits {
    unsigned char *buf;
    size_t n, cap;
    uint64_t acc;
    int nacc, failed;
} dvr_io__bits;

static void dvr_io__bits_put(dvr_io__bits *b, uint32_t v, int n)
{
    b->acc |= (uint64_t)v << b->nacc;
    b->nacc += n;
    while (b->nacc >= 8) {
        if (b->n == b->cap) {
            size_t cap = b->cap ? 2 * b->cap : 4096;
            unsigned char *g = b->failed ? NULL : (unsigned char *)realloc(b->buf, cap);
            if (!g) {
                b->failed = 1;
                b->n = 0;             /* keep going, writing nothing */
            } else {
                b->buf = g;
                b->cap = cap;
            }
        }
        if (!b->failed) b->buf[b->n++] = (unsigned char)(b->acc & 255);
        b->acc >>= 8;
        b->nacc -= 8;
    }
}

static uint32_t dvr_io__reverse(uint32_t code, int len)
{
    uint32_t r = 0;
    for (int i = 0; i < len; i++) r |= ((code >> i) & 1u) << (len - 1 - i);
    return r;
}

static const unsigned short dvr_io__len_base[29] = { 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31,
                                                     35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258 };
static const unsigned char dvr_io__len_extra[29] = { 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2,
                                                     3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0 };
static const unsigned short dvr_io__dist_base[30] = { 1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129,
                                                      193, 257, 385, 513, 769, 1025, 1537, 2049, 3073,
                                                      4097, 6145, 8193, 12289, 16385, 24577 };
static const unsigned char dvr_io__dist_extra[30] = { 0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6,
                                                      7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13 };

typedef struct dvr_io__png_job {
    const unsigned char *pixels;
    unsigned char *filtered;     /* rows of 1 + width * channels bytes */
    size_t row, stride;          /* filtered row bytes, pixel row bytes */
    int width, height, channels, pieces;
    uint32_t code[288];          /* fixed literal/length codes, reversed, and their lengths */
    unsigned char clen[288];
    dvr_io__bits *out;           /* one per piece */
} dvr_io__png_job;

static void dvr_io__png_literal(dvr_io__bits *b, const dvr_io__png_job *j, int v)
{
    dvr_io__bits_put(b, j->code[v], j->clen[v]);
}

/* The match table's slot for the 3 bytes at p (15 bits of a multiplicative hash). */
static uint32_t dvr_io__png_hash(const unsigned char *p)
{
    return ((uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2]) * 2654435761u >> 17;
}

/* Piece t: its rows filtered, then deflated (the last piece's block final, the others followed by
   an empty stored block, which ends them on a byte). */
static void dvr_io__png_piece(void *ctx, int t)
{
    dvr_io__png_job *j = (dvr_io__png_job *)ctx;
    int y0 = (int)((long long)j->height * t / j->pieces), y1 = (int)((long long)j->height * (t + 1) / j->pieces);
    size_t c = (size_t)j->channels;
    for (int y = y0; y < y1; y++) {               /* Paeth: predicted from left, up, up-left */
        const unsigned char *cur = j->pixels + (size_t)y * j->stride, *up = y ? cur - j->stride : NULL;
        unsigned char *o = j->filtered + (size_t)y * j->row;
        o[0] = 4;
        for (size_t i = 0; i < j->stride; i++) {
            int a = i >= c ? cur[i - c] : 0, b = up ? up[i] : 0, d = up && i >= c ? up[i - c] : 0;
            int p = a + b - d, pa = abs(p - a), pb = abs(p - b), pc = abs(p - d);
            int pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : d;
            o[1 + i] = (unsigned char)(cur[i] - pred);
        }
    }
    dvr_io__bits *b = &j->out[t];
    const unsigned char *d = j->filtered + (size_t)y0 * j->row;
    size_t n = (size_t)(y1 - y0) * j->row;
    int32_t *head = (int32_t *)malloc(((size_t)1 << 15) * sizeof(int32_t));
    if (!head) {
        b->failed = 1;
        return;
    }
    for (size_t i = 0; i < ((size_t)1 << 15); i++) head[i] = -1;
    dvr_io__bits_put(b, t == j->pieces - 1 ? 1u : 0u, 1);    /* BFINAL */
    dvr_io__bits_put(b, 1, 2);                                 /* fixed Huffman codes */
    for (size_t i = 0; i < n;) {
        size_t len = 0, dist = 0;
        if (i + 3 <= n) {
            uint32_t h = dvr_io__png_hash(d + i);
            int32_t k = head[h];
            head[h] = (int32_t)i;
            if (k >= 0 && i - (size_t)k <= 32768 && d[k] == d[i] && d[k + 1] == d[i + 1] && d[k + 2] == d[i + 2]) {
                size_t most = n - i < 258 ? n - i : 258;
                for (len = 3; len < most && d[(size_t)k + len] == d[i + len]; len++) {}
                dist = i - (size_t)k;
            }
        }
        if (len < 3) {
            dvr_io__png_literal(b, j, d[i++]);
            continue;
        }
        int lc = 28, dc = 29;
        while (dvr_io__len_base[lc] > len) lc--;
        while (dvr_io__dist_base[dc] > dist) dc--;
        dvr_io__png_literal(b, j, 257 + lc);
        dvr_io__bits_put(b, (uint32_t)(len - dvr_io__len_base[lc]), dvr_io__len_extra[lc]);
        dvr_io__bits_put(b, dvr_io__reverse((uint32_t)dc, 5), 5);
        dvr_io__bits_put(b, (uint32_t)(dist - dvr_io__dist_base[dc]), dvr_io__dist_extra[dc]);
        for (size_t e = i + len, q = i + 1; q < e && q + 3 <= n; q++)   /* the matched bytes' hashes */
            head[dvr_io__png_hash(d + q)] = (int32_t)q;
        i += len;
    }
    dvr_io__png_literal(b, j, 256);                            /* end of block */
    if (t != j->pieces - 1) {                                  /* an empty stored block: on a byte */
        dvr_io__bits_put(b, 0, 3);
        if (b->nacc) dvr_io__bits_put(b, 0, 8 - b->nacc);
        dvr_io__bits_put(b, 0x0000, 16);
        dvr_io__bits_put(b, 0xffff, 16);
    } else if (b->nacc) {
        dvr_io__bits_put(b, 0, 8 - b->nacc);
    }
    free(head);
}

static uint32_t dvr_io__crc(uint32_t crc, const unsigned char *p, size_t n, const uint32_t *table)
{
    for (size_t i = 0; i < n; i++) crc = table[(crc ^ p[i]) & 255] ^ (crc >> 8);
    return crc;
}

static void dvr_io__be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24), p[1] = (unsigned char)(v >> 16), p[2] = (unsigned char)(v >> 8);
    p[3] = (unsigned char)v;
}

DVR_DEF dvr_result dvr_io_png_encode(const unsigned char *pixels, int width, int height, int channels,
                                     int threads, unsigned char **out, size_t *size, dvr_error *err)
{
    dvr_io__png_job j;
    size_t row, total, zsize = 0;
    if (out) *out = NULL;
    if (size) *size = 0;
    if (!pixels || !out || !size)
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "png: pixels, out and size must be given");
    if (width < 1 || height < 1 || (channels != 3 && channels != 4))
        return dvr__fail(err, DVR_ERROR_INVALID_ARGUMENT, "png: %d x %d pixels of %d channels (want >= 1 x 1, "
                         "3 or 4 channels)", width, height, channels);
    if (!dvr__mul_size((size_t)width, (size_t)channels, &row) || row >= ((size_t)1 << 30)
        || !dvr__mul_size(row + 1, (size_t)height, &total) || total >= ((size_t)1 << 31))
        return dvr__fail(err, DVR_ERROR_LIMIT, "png: %d x %d pixels are too many for one IDAT chunk", width, height);
    memset(&j, 0, sizeof j);
    j.pixels = pixels;
    j.width = width;
    j.height = height;
    j.channels = channels;
    j.stride = row;
    j.row = row + 1;
    j.pieces = threads < 1 ? 1 : threads > height ? height : threads;
    if (j.pieces > DVR_MAX_THREADS) j.pieces = DVR_MAX_THREADS;
    if (total < ((size_t)1 << 16)) j.pieces = 1;              /* too small to share */
    for (int v = 0; v < 288; v++) {
        uint32_t code = v < 144 ? 0x30u + (uint32_t)v : v < 256 ? 0x190u + (uint32_t)(v - 144)
                      : v < 280 ? (uint32_t)(v - 256) : 0xc0u + (uint32_t)(v - 280);
        j.clen[v] = (unsigned char)(v < 144 ? 8 : v < 256 ? 9 : v < 280 ? 7 : 8);
        j.code[v] = dvr_io__reverse(code, j.clen[v]);
    }
    j.filtered = (unsigned char *)malloc(total);
    j.out = (dvr_io__bits *)calloc((size_t)j.pieces, sizeof *j.out);
    dvr_result r = j.filtered && j.out ? DVR_OK : dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "png: out of memory");
    if (r == DVR_OK) dvr__parallel(j.pieces, dvr_io__png_piece, &j);
    for (int t = 0; r == DVR_OK && t < j.pieces; t++) {
        if (j.out[t].failed) r = dvr__fail(err, DVR_ERROR_OUT_OF_MEMORY, "png: out of memory");
        zsize += j.out[t].n;
    }
    unsigned char *png = NULL;
    size_t idat = 2 + zsize + 4, n = 8 + 25 + 12 + idat + 12;
    if (r == DVR_OK && (idat >= ((size_t)1 << 31) || !(png = (unsigned char *)malloc(n))))
        r = dvr__fail(err, idat >= ((size_t)1 << 31) ? DVR_ERROR_LIMIT : DVR_ERROR_OUT_OF_MEMORY,
                      "png: the compressed image does not fit");
    if (r == DVR_OK) {
        uint32_t table[256], a = 1, b = 0;
        for (uint32_t k = 0; k < 256; k++) {
            uint32_t c = k;
            for (int i = 0; i < 8; i++) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
            table[k] = c;
        }
        static const unsigned char sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };
        unsigned char *p = png;
        memcpy(p, sig, 8);
        p += 8;
        dvr_io__be32(p, 13);
        memcpy(p + 4, "IHDR", 4);
        dvr_io__be32(p + 8, (uint32_t)width);
        dvr_io__be32(p + 12, (uint32_t)height);
        p[16] = 8;                                  /* bits per channel */
        p[17] = channels == 4 ? 6 : 2;              /* RGBA or RGB */
        p[18] = p[19] = p[20] = 0;                  /* deflate, adaptive filters, no interlace */
        dvr_io__be32(p + 21, dvr_io__crc(0xffffffffu, p + 4, 17, table) ^ 0xffffffffu);
        p += 25;
        unsigned char *chunk = p;
        dvr_io__be32(p, (uint32_t)idat);
        memcpy(p + 4, "IDAT", 4);
        p += 8;
        *p++ = 0x78;                                /* zlib: deflate, 32 KB window */
        *p++ = 0x01;
        for (int t = 0; t < j.pieces; t++) {
            memcpy(p, j.out[t].buf, j.out[t].n);
            p += j.out[t].n;
        }
        for (size_t i = 0; i < total;) {            /* Adler-32, summed in runs that cannot overflow */
            size_t e = total - i < 5552 ? total : i + 5552;
            for (; i < e; i++) a += j.filtered[i], b += a;
            a %= 65521u;
            b %= 65521u;
        }
        dvr_io__be32(p, b << 16 | a);
        p += 4;
        dvr_io__be32(p, dvr_io__crc(0xffffffffu, chunk + 4, (size_t)(p - chunk - 4), table) ^ 0xffffffffu);
        p += 4;
        dvr_io__be32(p, 0);
        memcpy(p + 4, "IEND", 4);
        dvr_io__be32(p + 8, dvr_io__crc(0xffffffffu, p + 4, 4, table) ^ 0xffffffffu);
        *out = png;
        *size = n;
    }
    for (int t = 0; j.out && t < j.pieces; t++) free(j.out[t].buf);
    free(j.out);
    free(j.filtered);
    return r == DVR_OK ? dvr__ok(err) : r;
}

#endif /* DVR_IMPLEMENTATION */
