/* ---- >>api-plot3d ------------------------------------------------------ */
/* Plot3D grid (XYZ), solution (Q) and function files, from memory or from
   a file. The variant is detected: byte order, Fortran record markers (4 or
   8 bytes) or none (C binary) or text (ASCII, with r*v repeat counts and D
   exponents), single or multi-grid, 2D (rejected) or 3D, float or double,
   IBLANK or not, OVERFLOW Q headers. Zero options detect everything; a
   non-zero field forces that property. Ambiguous files (two variants fit)
   are an error that lists both. Trailing zero bytes after the data are
   accepted and reported in format.trailing_zero_bytes. */
typedef enum dvr_plot3d_kind {
    DVR_PLOT3D_XYZ = 0,
    DVR_PLOT3D_Q,
    DVR_PLOT3D_FUNCTION
} dvr_plot3d_kind;

typedef struct dvr_plot3d_options {
    int byte_order;      /* 0 detect, 1 little-endian, 2 big-endian */
    int encoding;        /* 0 detect, 1 C binary, 2 Fortran 4-byte markers,
                            3 Fortran 8-byte markers, 4 ASCII */
    int multi_grid;      /* 0 detect, 1 single grid, 2 multi-grid */
    int precision;       /* 0 detect, 4 float, 8 double */
    int iblank;          /* 0 detect, 1 without, 2 with (XYZ only) */
    dvr_allocator allocator;
} dvr_plot3d_options;

typedef struct dvr_plot3d_format {  /* what was detected (or forced) */
    int big_endian;      /* 1: big-endian */
    int encoding;        /* 1 C binary, 2 Fortran-4, 3 Fortran-8, 4 ASCII */
    int multi_grid;      /* 1: the file starts with a block count */
    int precision;       /* 4 or 8 bytes per real */
    int has_iblank;
    int overflow;        /* Q file with the OVERFLOW header (nq, nqc) */
    size_t trailing_zero_bytes;
} dvr_plot3d_format;

typedef struct dvr_plot3d_block {
    int ni, nj, nk;
    dvr_type type;       /* of x, y, z, q, f: the file's precision */
    /* XYZ */
    void *x, *y, *z;     /* ni*nj*nk each */
    int *iblank;         /* ni*nj*nk, or NULL */
    /* Q */
    double fsmach, alpha, re, time;
    double gamma;        /* OVERFLOW GAMINF, else 0 (unknown) */
    int nq;              /* variables per point: 5 (OVERFLOW: nq) */
    int nqc;             /* OVERFLOW species count, else 0 */
    void *q;             /* nq arrays of ni*nj*nk, one after another */
    /* FUNCTION */
    int nvar;
    void *f;             /* nvar arrays of ni*nj*nk */
} dvr_plot3d_block;

typedef struct dvr_plot3d {
    dvr_plot3d_kind kind;
    int block_count;
    dvr_plot3d_block *blocks;
    dvr_plot3d_format format;
    dvr_allocator allocator;   /* what it was allocated with */
} dvr_plot3d;

DVR_API dvr_result dvr_plot3d_parse(const void *data, size_t size, dvr_plot3d_kind kind,
                                    const dvr_plot3d_options *options, dvr_plot3d **out,
                                    dvr_error *err);
#ifndef DVR_NO_STDIO
DVR_API dvr_result dvr_plot3d_read(const char *path, dvr_plot3d_kind kind,
                                   const dvr_plot3d_options *options, dvr_plot3d **out,
                                   dvr_error *err);
#endif
DVR_API void dvr_plot3d_free(dvr_plot3d *p);

/* Scalars derived from a Q block (PLOT3D.md §6 conventions: R = 1,
   rho_inf = 1, c_inf = 1, rho = 0 replaced by 1). */
typedef enum dvr_plot3d_function {
    DVR_P3D_DENSITY = 0,        /* q1 */
    DVR_P3D_PRESSURE,           /* (g-1)(e0 - rho|u|^2/2) */
    DVR_P3D_TEMPERATURE,        /* p/(rho R) */
    DVR_P3D_MACH,               /* |u| / sqrt(g p / rho) */
    DVR_P3D_VELOCITY_MAGNITUDE, /* |m|/rho */
    DVR_P3D_ENTROPY,            /* cv ln((p/p_inf)/rho^g), p_inf = 1/g */
    DVR_P3D_STAGNATION_ENERGY,  /* q5 */
    DVR_P3D_ENTHALPY,           /* g (e0/rho - |u|^2/2) */
    DVR_P3D_SOUND_SPEED,        /* sqrt(g p / rho) */
    DVR_P3D_KINETIC_ENERGY,     /* |u|^2/2 */
    DVR_P3D_PRESSURE_COEFFICIENT, /* (p - 1/g)/(fsmach^2/2) */
    DVR_P3D_FUNCTION_COUNT
} dvr_plot3d_function;

/* "density", "pressure", "temperature", "mach", "velocity", "entropy",
   "energy", "enthalpy", "soundspeed", "kinetic", "cp"; NULL if out of range. */
DVR_API const char *dvr_plot3d_function_name(dvr_plot3d_function f);
DVR_API dvr_result dvr_plot3d_function_from_name(const char *name, dvr_plot3d_function *out,
                                                 dvr_error *err);

/* Writes ni*nj*nk values of function f for Q block `block` into out, as
   out_type. gamma: 0 means the block's gamma if the file had one, else 1.4. */
DVR_API dvr_result dvr_plot3d_derive(const dvr_plot3d *q, int block, dvr_plot3d_function f,
                                     double gamma, dvr_type out_type, void *out,
                                     dvr_error *err);
