/* dvr_render.c - the dvr command-line renderer (built as build/dvr).

   Reads a Plot3D grid (and a solution or function file), VTK legacy files,
   tet OFF volumes, AFLR3 UGRID meshes and OFF/VTK surfaces (tools/dvr_io.h),
   builds one scene of every grid and surface of all of them, renders it
   with dvr.h (its transfer function from a text file, a ParaView preset
   or the default) and writes a PNG, a raw float image and/or statistics.
   `dvr --help` lists the options: each is one row of cli_option_table,
   from which the parser, its checks and the help text all come.

   Exit status: 0 done, 1 an error (a file, the data, the render: one line
   "dvr: ..." on stderr), 2 bad usage (the same, for the command line).

   cc -std=c99 -O2 -I. tools/dvr_render.c -o build/dvr -lm -lpthread
   (PNGs are written by tools/dvr_io.h's dvr_io_png_encode, on --threads threads)

   Built with mpicc and -DDVR_CLI_MPI it is build/dvr_mpi: `mpirun -n N build/dvr_mpi` takes the
   same options; every rank reads the input files and keeps a contiguous run of the grids (the
   Plot3D blocks, then the meshes); the grids are redistributed and rendered by tools/dvr_mpi.h,
   and rank 0 writes --out, --rgba and --stats. Not distributed yet: surfaces, --preview, --info,
   --demo.

   Compiled with -DDVR_CLI_NO_MAIN it has no main(): a program that includes this file can call
   the option parser, cli_parse_args, on an argv of its own (tests/fuzz/fuzz_cli.c does). */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L   /* clock_gettime */
#endif

#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "demo_scene.h"
#include "dvr_io.h"
#ifdef DVR_CLI_MPI               /* build/dvr_mpi: the same program, sort-last over MPI */
#include "dvr_mpi.h"
#endif


#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <sys/resource.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#define CLI_EXIT_ERROR 1
#define CLI_EXIT_USAGE 2
#define CLI_MAX_SIZE 32768
#define CLI_MAX_TF_BYTES ((size_t)64 << 20)
#define CLI_MAX_INPUTS 256        /* --vtk, --off, --ugrid, --surface files */
#define CLI_MAX_THREADS 256

/* ---- messages ------------------------------------------------------------ */
static void cli_vmessage(const char *fmt, va_list ap)
{
    char line[1024];
    vsnprintf(line, sizeof line, fmt, ap);
    /* one line, whatever the library or a file name put in it */
    for (char *c = line; *c; c++)
        if (*c == '\n' || *c == '\r') *c = ' ';
    fprintf(stderr, "dvr: %s\n", line);
}

/* Prints "dvr: <message>" and returns CLI_EXIT_ERROR. */
static int cli_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    cli_vmessage(fmt, ap);
    va_end(ap);
    return CLI_EXIT_ERROR;
}

/* The same for the command line: returns CLI_EXIT_USAGE. */
static int cli_usage_error(const char *fmt, ...)
{
    char line[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    fprintf(stderr, "dvr: %s (dvr --help lists the options)\n", line);
    return CLI_EXIT_USAGE;
}

/* ---- options ------------------------------------------------------------- */
typedef enum cli_scalar_kind {
    CLI_SCALAR_NONE = 0,      /* not chosen yet (default resolved later) */
    CLI_SCALAR_DERIVED,       /* a function of --q */
    CLI_SCALAR_VARIABLE,      /* variable K of --f */
    CLI_SCALAR_COORDINATE     /* x, y or z */
} cli_scalar_kind;

typedef enum cli_input_kind {
    CLI_INPUT_VTK = 0,
    CLI_INPUT_TET_OFF,
    CLI_INPUT_UGRID,
    CLI_INPUT_SURFACE
} cli_input_kind;

/* One --vtk, --off, --ugrid or --surface file, with its own options. */
typedef struct cli_input {
    cli_input_kind kind;
    const char *path;
    const char *array;              /* --array (VTK), or NULL */
    dvr_io_ugrid_scalar ugrid_scalar;
    const char *ugrid_scalar_name;  /* --ugrid-scalar as given, or NULL */
    float color[4];                 /* --surface-color */
    int has_color;
} cli_input;

static const char *const cli_input_option[4] = { "--vtk", "--off", "--ugrid", "--surface" };

typedef struct cli_options {
    const char *xyz_path, *q_path, *f_path, *tf_path;
    cli_input inputs[CLI_MAX_INPUTS];
    int input_count;
    int threads;                    /* 1 .. 256 (resolved from the CPUs if not given) */
    int rule;                       /* --integrate: a dvr_segment_rule */
    double epsilon;                 /* --transparency-epsilon (0: the default) */
    int rebalance;                  /* --rebalance (build/dvr_mpi) */
    int transform;                  /* --transform: a dvr_transform */
    const char *function_name;      /* as given, or the default's name */
    cli_scalar_kind scalar_kind;
    dvr_plot3d_function derived;    /* CLI_SCALAR_DERIVED */
    int variable;                   /* CLI_SCALAR_VARIABLE: 1-based */
    int coordinate;                 /* CLI_SCALAR_COORDINATE: 0, 1, 2 */
    double gamma;                   /* 0: the file's, else 1.4 */
    dvr_plot3d_options p3d;
    int width, height;
    dvr_view view;
    double opacity;
    float background[3];
    int transparent;                /* --background none: the PNG keeps the image's alpha */
    const char *colormap;           /* --colormap NAME */
    int has_range;                  /* --range LO,HI */
    double range[2];
    const char *tf_out_path;        /* --tf-out FILE */
    double opacity_unit;            /* --opacity-unit U (0: ParaView's default for the scene) */
    const char *tf_preset;          /* --tf-preset NAME */
    const char *out_path, *rgba_path, *stats_path;
    int quiet, demo, info;
    int preview, refine;            /* --preview ERR, --refine */
    double preview_error;
    int preview_mode;               /* --preview-mode: a dvr_preview */
    int preview_box;                /* --preview-box */
    int preview_measure;            /* --preview-measure: a dvr_preview_measure */
    int has_measure;
    int stop;                       /* --help or --version done: nothing more to do */
} cli_options;

/* A finite number filling all of s (after leading blanks, as strtod
   allows), read the same in every locale. */
static int cli_parse_double(const char *s, double *out)
{
    const char *end;
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\v' || *s == '\f' || *s == '\r') s++;
    errno = 0;
    *out = dvr_parse_number(s, &end);
    return end != s && *end == '\0' && errno != ERANGE && isfinite(*out);
}

/* Exactly n comma-separated finite doubles. */
static int cli_parse_list(const char *s, double *out, int n)
{
    char buf[512];
    char *p = buf;
    if (strlen(s) >= sizeof buf) return 0;
    strcpy(buf, s);
    for (int i = 0; i < n; i++) {
        char *comma = strchr(p, ',');
        if ((comma != NULL) != (i + 1 < n)) return 0;   /* too few or too many */
        if (comma) *comma = '\0';
        if (!cli_parse_double(p, &out[i])) return 0;
        p = comma ? comma + 1 : p;
    }
    return 1;
}

/* Exactly n comma-separated numbers in 0..1 (colours). */
static int cli_parse_unit_list(const char *s, float *out, int n)
{
    double v[4];
    if (n > 4 || !cli_parse_list(s, v, n)) return 0;
    for (int i = 0; i < n; i++)
        if (v[i] < 0 || v[i] > 1) return 0;
    for (int i = 0; i < n; i++) out[i] = (float)v[i];
    return 1;
}

/* A decimal int in [lo, hi] filling all of s. */
static int cli_parse_int(const char *s, int lo, int hi, int *out)
{
    char *end;
    long v;
    if (*s < '0' || *s > '9') return 0;
    errno = 0;
    v = strtol(s, &end, 10);
    if (*end != '\0' || errno == ERANGE || v < lo || v > hi) return 0;
    *out = (int)v;
    return 1;
}

static int cli_parse_size(const char *s, int *w, int *h)
{
    char buf[64];
    char *x;
    if (strlen(s) >= sizeof buf) return 0;
    strcpy(buf, s);
    x = strchr(buf, 'x');
    if (!x) x = strchr(buf, 'X');
    if (!x) return 0;
    *x = '\0';
    return cli_parse_int(buf, 1, CLI_MAX_SIZE, w) && cli_parse_int(x + 1, 1, CLI_MAX_SIZE, h);
}

/* --function NAME: a coordinate, fK, or a derived function name. */
static int cli_parse_function(const char *s, cli_options *o)
{
    dvr_error err;
    o->function_name = s;
    if (s[0] && !s[1] && s[0] >= 'x' && s[0] <= 'z') {
        o->scalar_kind = CLI_SCALAR_COORDINATE;
        o->coordinate = s[0] - 'x';
        return 1;
    }
    if (s[0] == 'f' && s[1] >= '1' && s[1] <= '9') {
        o->scalar_kind = CLI_SCALAR_VARIABLE;
        return cli_parse_int(s + 1, 1, INT_MAX, &o->variable);
    }
    if (dvr_plot3d_function_from_name(s, &o->derived, &err) != DVR_OK) return 0;
    o->scalar_kind = CLI_SCALAR_DERIVED;
    if (dvr_plot3d_function_name(o->derived)) /* "MachNumber" -> "mach" */
        o->function_name = dvr_plot3d_function_name(o->derived);
    return 1;
}

/* --p3d LIST */
static int cli_parse_p3d(const char *s, dvr_plot3d_options *p)
{
    static const struct { const char *word; size_t field; int value; } words[] = {
        { "le", offsetof(dvr_plot3d_options, byte_order), DVR_P3D_LITTLE_ENDIAN },
        { "be", offsetof(dvr_plot3d_options, byte_order), DVR_P3D_BIG_ENDIAN },
        { "c", offsetof(dvr_plot3d_options, encoding), DVR_P3D_C_BINARY },
        { "f4", offsetof(dvr_plot3d_options, encoding), DVR_P3D_FORTRAN4 },
        { "f8", offsetof(dvr_plot3d_options, encoding), DVR_P3D_FORTRAN8 },
        { "ascii", offsetof(dvr_plot3d_options, encoding), DVR_P3D_ASCII },
        { "single", offsetof(dvr_plot3d_options, multi_grid), DVR_P3D_NO },
        { "multi", offsetof(dvr_plot3d_options, multi_grid), DVR_P3D_YES },
        { "float", offsetof(dvr_plot3d_options, precision), 4 },
        { "double", offsetof(dvr_plot3d_options, precision), 8 },
        { "noiblank", offsetof(dvr_plot3d_options, iblank), DVR_P3D_NO },
        { "iblank", offsetof(dvr_plot3d_options, iblank), DVR_P3D_YES },
        { "nooverflow", offsetof(dvr_plot3d_options, overflow), DVR_P3D_NO },
        { "overflow", offsetof(dvr_plot3d_options, overflow), DVR_P3D_YES }
    };
    char buf[256];
    if (strlen(s) >= sizeof buf || !*s) return 0;
    strcpy(buf, s);
    for (char *w = strtok(buf, ","); w; w = strtok(NULL, ",")) {
        size_t i = 0;
        while (i < sizeof words / sizeof words[0] && strcmp(w, words[i].word)) i++;
        if (i == sizeof words / sizeof words[0]) return 0;
        *(int *)((char *)p + words[i].field) = words[i].value;
    }
    return 1;
}

/* ---- the option table ---------------------------------------------------- */
/* Every option is one row of cli_option_table: its name, its value's name
   in the help (NULL: it takes none), what the value must be, the field it
   sets, and its help text. The parser, the checks and --help all come from
   the table. */
typedef enum cli_kind {
    CLI_SECTION,         /* not an option: a heading of the help */
    CLI_FLAG,            /* no value: the int field becomes 1 */
    CLI_PATH,            /* a file name, not empty: the const char * field */
    CLI_NUMBER,          /* a finite number: the double field; > lo, or >= lo if closed */
    CLI_LIST,            /* count comma-separated numbers: the double[count] field */
    CLI_INT,             /* a whole number in lo..hi: the int field */
    CLI_CHOICE,          /* one of the words of choices: its value into the int field */
    CLI_CUSTOM           /* the handler parses, checks and sets */
} cli_kind;

typedef struct cli_option cli_option;
/* Parses and sets the value (NULL for a flag); 0, or the exit status of a
   usage error (after its message). */
typedef int (*cli_handler)(const cli_option *opt, const char *value, cli_options *o);

typedef struct cli_choice {
    const char *word;
    int value;
} cli_choice;

struct cli_option {
    const char *name;            /* "--size"; CLI_SECTION: the heading */
    const char *arg;             /* "WxH" in the help; NULL: no value */
    cli_kind kind;
    size_t field;                /* offsetof(cli_options, the field) */
    double lo, hi;               /* CLI_NUMBER, CLI_INT bounds */
    int closed;                  /* CLI_NUMBER: lo itself is allowed */
    int count;                   /* CLI_LIST: how many; CLI_CUSTOM: the handler's own number */
    const cli_choice *choices;   /* CLI_CHOICE: ends with { NULL, 0 } */
    const char *expect;          /* what the value must be, for the message */
    cli_handler handle;          /* CLI_CUSTOM; else, if set, called after the field is set */
    const char *help;            /* lines split at '\n'; a line "{functions}" lists the
                                    derived functions */
};

#define CLI_FIELD(f) offsetof(cli_options, f)

static int *cli_int_field(const cli_option *opt, cli_options *o)
{
    return (int *)((char *)o + opt->field);
}

static int cli_opt_help(const cli_option *opt, const char *value, cli_options *o);

static int cli_opt_version(const cli_option *opt, const char *value, cli_options *o)
{
    (void)opt;
    (void)value;
    printf("dvr %d.%d.%d\n", DVR_VERSION_MAJOR, DVR_VERSION_MINOR, DVR_VERSION_PATCH);
    o->stop = 1;
    return 0;
}

static int cli_opt_ortho(const cli_option *opt, const char *value, cli_options *o)
{
    (void)opt;
    (void)value;
    o->view.projection = DVR_PROJECTION_ORTHOGRAPHIC;
    return 0;
}

static int cli_opt_size(const cli_option *opt, const char *value, cli_options *o)
{
    if (cli_parse_size(value, &o->width, &o->height)) return 0;
    return cli_usage_error("%s: expected WxH with W and H in 1..%d, got '%s'", opt->name,
                           CLI_MAX_SIZE, value);
}

static int cli_opt_restrict(const cli_option *opt, const char *value, cli_options *o)
{
    double v[6];
    if (!cli_parse_list(value, v, 6) || !(v[0] < v[3]) || !(v[1] < v[4]) || !(v[2] < v[5]))
        return cli_usage_error("%s: expected X0,Y0,Z0,X1,Y1,Z1 with X0 < X1, Y0 < Y1, Z0 < Z1, "
                               "got '%s'", opt->name, value);
    o->view.has_restrict_box = 1;
    memcpy(o->view.restrict_box, v, sizeof o->view.restrict_box);
    return 0;
}

static int cli_opt_epsilon(const cli_option *opt, const char *value, cli_options *o)
{
    double e;
    if (cli_parse_double(value, &e) && e < 1 && e != 0) {
        o->epsilon = e;
        return 0;
    }
    return cli_usage_error("%s: expected a number below 1, not 0 (negative: never stop early), got '%s'",
                           opt->name, value);
}

static int cli_opt_range(const cli_option *opt, const char *value, cli_options *o)
{
    if (cli_parse_list(value, o->range, 2) && o->range[0] < o->range[1]) {
        o->has_range = 1;
        return 0;
    }
    return cli_usage_error("%s: expected LO,HI with LO < HI, got '%s'", opt->name, value);
}

static int cli_opt_background(const cli_option *opt, const char *value, cli_options *o)
{
    if (!strcmp(value, "none")) {
        o->transparent = 1;
        return 0;
    }
    if (cli_parse_unit_list(value, o->background, 3)) return 0;
    return cli_usage_error("%s: expected R,G,B in 0..1, got '%s'", opt->name, value);
}

static int cli_opt_function(const cli_option *opt, const char *value, cli_options *o)
{
    if (cli_parse_function(value, o)) return 0;
    return cli_usage_error("%s: unknown function '%s'", opt->name, value);
}

static int cli_opt_p3d(const cli_option *opt, const char *value, cli_options *o)
{
    if (cli_parse_p3d(value, &o->p3d)) return 0;
    return cli_usage_error("%s: expected a comma-separated list of le, be, c, f4, f8, ascii, "
                           "single, multi, float, double, iblank, noiblank, overflow, "
                           "nooverflow, got '%s'", opt->name, value);
}

/* After --preview ERR, --preview-measure M: that they were given. */
static int cli_opt_preview(const cli_option *opt, const char *value, cli_options *o)
{
    (void)opt;
    (void)value;
    o->preview = 1;
    return 0;
}

static int cli_opt_measure(const cli_option *opt, const char *value, cli_options *o)
{
    (void)opt;
    (void)value;
    o->has_measure = 1;
    return 0;
}

/* --vtk, --off, --ugrid, --surface FILE: a new input (opt->count: its kind). */
static int cli_opt_input(const cli_option *opt, const char *value, cli_options *o)
{
    cli_input *in;
    if (!*value) return cli_usage_error("%s needs a file name", opt->name);
    if (o->input_count >= CLI_MAX_INPUTS)
        return cli_usage_error("more than %d --vtk, --off, --ugrid and --surface files",
                               CLI_MAX_INPUTS);
    in = &o->inputs[o->input_count++];
    in->kind = (cli_input_kind)opt->count;
    in->path = value;
    in->ugrid_scalar = DVR_IO_UGRID_DISTANCE;
    in->color[0] = in->color[1] = in->color[2] = 0.8f;
    in->color[3] = 1.0f;
    return 0;
}

/* The input an option of one (opt->count: the kind it needs) applies to:
   the one just before it; NULL after the message. */
static cli_input *cli_last_input(const cli_option *opt, cli_options *o, int *rc)
{
    cli_input *in = o->input_count ? &o->inputs[o->input_count - 1] : NULL;
    if (in && in->kind == (cli_input_kind)opt->count) return in;
    *rc = cli_usage_error("%s applies to the %s FILE just before it, and there is none",
                          opt->name, cli_input_option[opt->count]);
    return NULL;
}

static int cli_opt_array(const cli_option *opt, const char *value, cli_options *o)
{
    int rc = 0;
    cli_input *in = cli_last_input(opt, o, &rc);
    if (!in) return rc;
    if (in->array) return cli_usage_error("%s given twice for '%s'", opt->name, in->path);
    if (!*value) return cli_usage_error("%s needs an array name", opt->name);
    in->array = value;
    return 0;
}

static int cli_opt_ugrid_scalar(const cli_option *opt, const char *value, cli_options *o)
{
    int rc = 0;
    cli_input *in = cli_last_input(opt, o, &rc);
    if (!in) return rc;
    if (in->ugrid_scalar_name)
        return cli_usage_error("%s given twice for '%s'", opt->name, in->path);
    if (!dvr_io_ugrid_scalar_from_name(value, &in->ugrid_scalar))
        return cli_usage_error("%s: expected x, y, z or distance, got '%s'", opt->name, value);
    in->ugrid_scalar_name = value;
    return 0;
}

static int cli_opt_surface_color(const cli_option *opt, const char *value, cli_options *o)
{
    int rc = 0;
    cli_input *in = cli_last_input(opt, o, &rc);
    if (!in) return rc;
    if (in->has_color) return cli_usage_error("%s given twice for '%s'", opt->name, in->path);
    if (!cli_parse_unit_list(value, in->color, 4))
        return cli_usage_error("%s: expected R,G,B,A in 0..1, got '%s'", opt->name, value);
    in->has_color = 1;
    return 0;
}

static const cli_choice cli_rules[] = {
    { "average", DVR_SEGMENT_RULE_AVERAGE }, { "exact", DVR_SEGMENT_RULE_EXACT },
    { "table", DVR_SEGMENT_RULE_TABLE }, { NULL, 0 }
};
static const cli_choice cli_transforms[] = {
    { "stable", DVR_TRANSFORM_STABLE }, { "stable-float", DVR_TRANSFORM_STABLE_FLOAT },
    { "standard", DVR_TRANSFORM_STANDARD }, { NULL, 0 }
};
static const cli_choice cli_preview_modes[] = {
    { "mixed", DVR_PREVIEW_MIXED }, { "models", DVR_PREVIEW_MODELS }, { NULL, 0 }
};
static const cli_choice cli_measures[] = {
    { "scalar", DVR_PREVIEW_SCALAR }, { "optical", DVR_PREVIEW_OPTICAL }, { NULL, 0 }
};

static const cli_option cli_option_table[] = {
    { .kind = CLI_SECTION,
      .name = "input (any number of --vtk, --off, --ugrid, --surface, with or without --xyz)" },
    { "--vtk", "FILE", CLI_CUSTOM, .count = CLI_INPUT_VTK, .handle = cli_opt_input,
      .help = "VTK legacy file, ASCII or BINARY, version 1.0 .. 5.1:\n"
              "UNSTRUCTURED_GRID (tetra, hexahedron, wedge, pyramid),\n"
              "STRUCTURED_GRID, RECTILINEAR_GRID, STRUCTURED_POINTS, or\n"
              "POLYDATA (drawn as a surface)" },
    { "--array", "NAME", CLI_CUSTOM, .count = CLI_INPUT_VTK, .handle = cli_opt_array,
      .help = "after --vtk: the point or cell array to render (SCALARS,\n"
              "FIELD, VECTORS...: several components give the magnitude;\n"
              "default: the first one-component point array, else cell)" },
    { "--off", "FILE", CLI_CUSTOM, .count = CLI_INPUT_TET_OFF, .handle = cli_opt_input,
      .help = "tet OFF volume: 'nverts ntets', 'x y z s' per vertex, 4\n"
              "0-based vertex indices per tetrahedron" },
    { "--ugrid", "FILE", CLI_CUSTOM, .count = CLI_INPUT_UGRID, .handle = cli_opt_input,
      .help = "AFLR3 UGRID (ASCII) volume mesh; it has no field, so:" },
    { "--ugrid-scalar", "S", CLI_CUSTOM, .count = CLI_INPUT_UGRID,
      .handle = cli_opt_ugrid_scalar,
      .help = "after --ugrid: x, y, z (a coordinate) or distance (from\n"
              "the centroid of all nodes; the default)" },
    { "--surface", "FILE", CLI_CUSTOM, .count = CLI_INPUT_SURFACE, .handle = cli_opt_input,
      .help = "a surface drawn in the volume: OFF, or VTK POLYDATA" },
    { "--surface-color", "R,G,B,A", CLI_CUSTOM, .count = CLI_INPUT_SURFACE,
      .handle = cli_opt_surface_color,
      .help = "after --surface: its colour and opacity, 0..1 each\n"
              "(default 0.8,0.8,0.8,1: opaque grey)" },
    { "--xyz", "FILE", CLI_PATH, CLI_FIELD(xyz_path),
      .help = "Plot3D grid file (byte order, record markers or none,\n"
              "ASCII, single or multi-grid, float or double, IBLANK:\n"
              "all detected)" },
    { "--q", "FILE", CLI_PATH, CLI_FIELD(q_path),
      .help = "Plot3D solution file; its blocks must match the grid's" },
    { "--f", "FILE", CLI_PATH, CLI_FIELD(f_path),
      .help = "Plot3D function file; its blocks must match the grid's" },
    { "--function", "NAME", CLI_CUSTOM, .handle = cli_opt_function,
      .help = "the scalar to render:\n"
              "{functions}\n"
              "  (derived from --q; density is the default with --q)\n"
              "f1, f2, ..: variable K of --f (f1 is the default with\n"
              "  --f and no --q)\n"
              "x, y, z: a coordinate of the grid\n"
              "Without --q and --f, --function x|y|z is required." },
    { "--gamma", "G", CLI_NUMBER, CLI_FIELD(gamma), .lo = 1, .expect = "a number > 1",
      .help = "ratio of specific heats for the derived functions\n"
              "(default: the Q file's OVERFLOW value, else 1.4)" },
    { "--p3d", "LIST", CLI_CUSTOM, .handle = cli_opt_p3d,
      .help = "force Plot3D properties instead of detecting them, comma-\n"
              "separated: le|be, c|f4|f8|ascii, single|multi,\n"
              "float|double, iblank|noiblank (for --xyz),\n"
              "overflow|nooverflow (for --q)" },
    { "--demo", NULL, CLI_FLAG, CLI_FIELD(demo),
      .help = "render the built-in demo scene, a twisted duct, with a\n"
              "transfer function of its own unless --tf; no file" },
    { "--info", NULL, CLI_FLAG, CLI_FIELD(info),
      .help = "print the detected formats, block sizes, bounds and scalar\n"
              "range, and exit without rendering" },
    { .kind = CLI_SECTION, .name = "view" },
    { "--size", "WxH", CLI_CUSTOM, .handle = cli_opt_size,
      .help = "image size in pixels, 1..32768 each (default 500x500)" },
    { "--rotate", "RX,RY,RZ", CLI_LIST, CLI_FIELD(view.rotate), .count = 3,
      .expect = "RX,RY,RZ (degrees)",
      .help = "degrees about X, then Y, then Z (default 0,0,0)" },
    { "--scale", "S", CLI_NUMBER, CLI_FIELD(view.scale), .lo = 0, .expect = "a number > 0",
      .help = "> 0; at 1 the diagonal of the visible box spans the image\n"
              "height (default 1)" },
    { "--translate", "X,Y,Z", CLI_LIST, CLI_FIELD(view.translate), .count = 3,
      .expect = "X,Y,Z", .help = "world units, after the rotation (default 0,0,0)" },
    { "--eye-distance", "E", CLI_NUMBER, CLI_FIELD(view.eye_distance), .lo = 0,
      .expect = "a number > 0",
      .help = "> 0, world units from the eye to the centre of the visible\n"
              "box (default: twice its diagonal)" },
    { "--ortho", NULL, CLI_CUSTOM, .handle = cli_opt_ortho,
      .help = "orthographic projection (default: perspective)" },
    { "--restrict", "X0,Y0,Z0,X1,Y1,Z1", CLI_CUSTOM, .handle = cli_opt_restrict,
      .help = "draw only the part of the volume inside this box (world,\n"
              "X0 < X1, Y0 < Y1, Z0 < Z1)" },
    { .kind = CLI_SECTION, .name = "transfer function" },
    { "--tf", "FILE", CLI_PATH, CLI_FIELD(tf_path),
      .help = "control points, one \"value r g b tau\" per line, values\n"
              "non-decreasing, '#' comments (default: made from the\n"
              "scene's values: the dominant value clear, departures from it\n"
              "visible, viridis by value); or a ParaView\n"
              "colour-map preset (FILE.json, or a file that starts with\n"
              "'{' or '['): RGBPoints in its ColorSpace, the opacity\n"
              "Points, rescaled onto --range (default: the scalar range)" },
    { "--opacity-unit", "U", CLI_NUMBER, CLI_FIELD(opacity_unit), .lo = 0,
      .expect = "a number > 0 (world units)",
      .help = "with a --tf preset: ParaView's scalar opacity unit distance,\n"
              "> 0: opacity a over a length L gives 1 - (1 - a)^(L/U)\n"
              "(default: ParaView's, the bounding box diagonal over the\n"
              "cube root of the cell count)" },
    { "--tf-preset", "NAME", CLI_PATH, CLI_FIELD(tf_preset),
      .help = "with a --tf preset file of several: the one of this Name\n"
              "(default: the first)" },
    { "--opacity", "F", CLI_NUMBER, CLI_FIELD(opacity), .lo = 0, .closed = 1,
      .expect = "a number >= 0", .help = ">= 0, multiplies every tau (default 1)" },
    { "--colormap", "NAME", CLI_PATH, CLI_FIELD(colormap),
      .help = "colours from a named map: viridis, magma, inferno, plasma,\n"
              "cividis or cool-to-warm, over --range (default: the\n"
              "scalar range); the extinction from --tf if given, else the\n"
              "default's" },
    { "--range", "LO,HI", CLI_CUSTOM, .handle = cli_opt_range,
      .help = "the values --colormap and a --tf preset span, LO < HI\n"
              "(fixed: frames of a time series share their colours)" },
    { "--tf-out", "FILE", CLI_PATH, CLI_FIELD(tf_out_path),
      .help = "write the transfer function used, in the --tf format" },
    { "--background", "R,G,B", CLI_CUSTOM, .handle = cli_opt_background,
      .help = "colour behind the volume in the PNG, 0..1 each\n"
              "(default 0,0,0); none: a transparent PNG that keeps the\n"
              "image's alpha" },
    { .kind = CLI_SECTION, .name = "output" },
    { "--out", "FILE.png", CLI_PATH, CLI_FIELD(out_path),
      .help = "the image as PNG (default dvr.png when neither --out nor\n"
              "--rgba is given)" },
    { "--rgba", "FILE", CLI_PATH, CLI_FIELD(rgba_path),
      .help = "the image as raw float32 RGBA, premultiplied alpha, little-\n"
              "endian, rows bottom to top, no header: W*H*16 bytes" },
    { "--stats", "FILE.json", CLI_PATH, CLI_FIELD(stats_path),
      .help = "counts, times and memory of the scene and the render" },
    { "--integrate", "RULE", CLI_CHOICE, CLI_FIELD(rule), .choices = cli_rules,
      .help = "the segment rule: exact (default: the emission-absorption\n"
              "integral of the linear segment), average (the paper's:\n"
              "the transfer function at the mean of the two end values;\n"
              "faster, misses narrow features), table (exact with Psi\n"
              "from a table)" },
    { "--transparency-epsilon", "E", CLI_CUSTOM, .handle = cli_opt_epsilon,
      .help = "a pixel stops when its remaining transparency falls below\n"
              "E (default 1/1024; negative: never stop early)" },
    { "--transform", "T", CLI_CHOICE, CLI_FIELD(transform), .choices = cli_transforms,
      .help = "stable (default; the paper's, set up in double),\n"
              "stable-float or standard (eye at the origin, in float):\n"
              "the last two are for comparisons" },
    { "--preview", "ERR", CLI_NUMBER, CLI_FIELD(preview_error), .lo = 0, .closed = 1,
      .expect = "an acceptable error >= 0 (a fraction of the scalar range, e.g. 0.05)",
      .handle = cli_opt_preview,
      .help = "a preview (paper section 5.3): k-d tree nodes whose model\n"
              "error is below ERR times the scalar range are drawn by\n"
              "their trilinear model, the rest in full detail (0: the\n"
              "full render; 0.05 is a quick look)" },
    { "--refine", NULL, CLI_FLAG, CLI_FIELD(refine),
      .help = "with --preview: write the preview first, as NAME-preview.EXT\n"
              "for each of --out, --rgba and --stats, then render and\n"
              "write the full image under the given names" },
    { "--preview-mode", "M", CLI_CHOICE, CLI_FIELD(preview_mode),
      .choices = cli_preview_modes,
      .help = "mixed (default; as above) or models (the paper's: the\n"
              "leaves are drawn by their models too)" },
    { "--preview-measure", "M", CLI_CHOICE, CLI_FIELD(preview_measure),
      .choices = cli_measures, .handle = cli_opt_measure,
      .help = "scalar (default: ERR is a fraction of the scalar range)\n"
              "or optical (ERR bounds the change of optical depth and\n"
              "colour the model can make along a sight line through a\n"
              "node, from the transfer function's slopes)" },
    { "--preview-box", "N", CLI_INT, CLI_FIELD(preview_box), .lo = 1, .hi = CLI_MAX_SIZE,
      .expect = "pixels",
      .help = "split a model box larger than N pixels on screen\n"
              "(default 512)" },
    { "--threads", "N", CLI_INT, CLI_FIELD(threads), .lo = 1, .hi = CLI_MAX_THREADS,
      .expect = "a whole number",
      .help = "render with N threads, 1..256 (default: the number of\n"
              "online CPUs, at most 256); the image does not depend on N" },
#ifdef DVR_CLI_MPI
    { "--rebalance", "N", CLI_INT, CLI_FIELD(rebalance), .lo = 0, .hi = 100, .expect = "a whole number",
      .help = "render, then N times: rebalance the ranks' boxes by the\n"
              "processor time each rank's render took, and render again;\n"
              "the last image is written (default 0)" },
#endif
    { "--quiet", NULL, CLI_FLAG, CLI_FIELD(quiet), .help = "no progress line on stderr" },
    { "--help", NULL, CLI_CUSTOM, .handle = cli_opt_help, .help = "this text" },
    { "--version", NULL, CLI_CUSTOM, .handle = cli_opt_version,
      .help = "the version of dvr (the same as dvr.h's)" },
};

#define CLI_OPTION_COUNT (sizeof cli_option_table / sizeof cli_option_table[0])

/* ---- --help, from the table ---------------------------------------------- */
#define CLI_HELP_COLUMN 21       /* where the help text of an option starts */

static const char cli_help_head[] =
    "usage: dvr --xyz FILE [--q FILE] [--f FILE] [--function NAME] [options]\n"
    "       dvr --vtk FILE [--array NAME] | --off FILE | --ugrid FILE [--ugrid-scalar S]\n"
    "           | --surface FILE [--surface-color R,G,B,A] ... [options]\n"
    "       dvr --demo [options]\n"
    "       dvr --help | --version\n"
    "\n"
    "Direct volume rendering of irregular grids, in software. Every block of a\n"
    "Plot3D multi-grid file and every file given becomes a grid of one scene.\n"
    "\n";
static const char cli_help_tail[] =
    "\n"
    "Options take their value as the next argument or after '=' (--size=64x48).\n"
    "Exit status: 0 done, 1 an error in a file, the data or the render,\n"
    "2 bad usage.\n";

/* The derived functions, six a line, at the help's column plus 2. */
static void cli_print_functions(FILE *out)
{
    fprintf(out, "%*s", CLI_HELP_COLUMN + 2, "");
    for (int f = 0; f < DVR_P3D_FUNCTION_COUNT; f++) {
        const char *name = dvr_plot3d_function_name((dvr_plot3d_function)f);
        fputs(name ? name : "?", out);
        if (f + 1 < DVR_P3D_FUNCTION_COUNT) {
            if (f % 6 == 5) fprintf(out, ",\n%*s", CLI_HELP_COLUMN + 2, "");
            else fputs(", ", out);
        }
    }
    fputc('\n', out);
}

/* "  --name ARG" then the help: on the same line from CLI_HELP_COLUMN (or
   two blanks further when the label reaches it), on the next when the label
   is longer; every further line at CLI_HELP_COLUMN. */
static void cli_print_option(FILE *out, const cli_option *opt)
{
    const char *line = opt->help;
    int label = fprintf(out, "  %s%s%s", opt->name, opt->arg ? " " : "", opt->arg ? opt->arg : "");
    if (label < CLI_HELP_COLUMN) fprintf(out, "%*s", CLI_HELP_COLUMN - label, "");
    else if (label <= CLI_HELP_COLUMN + 1) fputs("  ", out);
    else fprintf(out, "\n%*s", CLI_HELP_COLUMN, "");
    for (int first = 1; *line; first = 0) {
        const char *end = strchr(line, '\n');
        size_t n = end ? (size_t)(end - line) : strlen(line);
        if (n == 11 && !strncmp(line, "{functions}", 11)) {
            cli_print_functions(out);
        } else {
            if (!first) fprintf(out, "%*s", CLI_HELP_COLUMN, "");
            fprintf(out, "%.*s\n", (int)n, line);
        }
        line += end ? n + 1 : n;
    }
}

static void cli_print_help(FILE *out)
{
    fputs(cli_help_head, out);
    for (size_t i = 0; i < CLI_OPTION_COUNT; i++) {
        const cli_option *opt = &cli_option_table[i];
        if (opt->kind == CLI_SECTION) fprintf(out, "%s\n", opt->name);
        else cli_print_option(out, opt);
    }
    fputs(cli_help_tail, out);
}

static int cli_opt_help(const cli_option *opt, const char *value, cli_options *o)
{
    (void)opt;
    (void)value;
    cli_print_help(stdout);
    o->stop = 1;
    return 0;
}

/* ---- parsing, from the table --------------------------------------------- */
/* "expected average, exact or table": the words of a choice. */
static int cli_choice_error(const cli_option *opt, const char *value)
{
    char words[200] = "";
    size_t used = 0;
    for (const cli_choice *c = opt->choices; c->word; c++)
        used += (size_t)snprintf(words + used, sizeof words - used, "%s%s",
                                 c == opt->choices ? "" : c[1].word ? ", " : " or ", c->word);
    return cli_usage_error("%s: expected %s, got '%s'", opt->name, words, value);
}

/* One option with its value (NULL for a flag): the table's checks, then its
   handler. */
static int cli_apply(const cli_option *opt, const char *value, cli_options *o)
{
    void *field = (char *)o + opt->field;
    double d;
    int rc;
    switch (opt->kind) {
    case CLI_FLAG:
        *cli_int_field(opt, o) = 1;
        break;
    case CLI_PATH:
        if (!*value) return cli_usage_error("%s needs a file name", opt->name);
        *(const char **)field = value;
        break;
    case CLI_NUMBER:
        if (!cli_parse_double(value, &d) || !(opt->closed ? d >= opt->lo : d > opt->lo))
            return cli_usage_error("%s: expected %s, got '%s'", opt->name, opt->expect, value);
        *(double *)field = d;
        break;
    case CLI_LIST:
        if (!cli_parse_list(value, (double *)field, opt->count))
            return cli_usage_error("%s: expected %s, got '%s'", opt->name, opt->expect, value);
        break;
    case CLI_INT:
        if (!cli_parse_int(value, (int)opt->lo, (int)opt->hi, cli_int_field(opt, o)))
            return cli_usage_error("%s: expected %s in %d..%d, got '%s'", opt->name,
                                   opt->expect, (int)opt->lo, (int)opt->hi, value);
        break;
    case CLI_CHOICE: {
        const cli_choice *c = opt->choices;
        while (c->word && strcmp(c->word, value)) c++;
        if (!c->word) return cli_choice_error(opt, value);
        *cli_int_field(opt, o) = c->value;
        break;
    }
    case CLI_CUSTOM:
    case CLI_SECTION:
        break;
    }
    rc = opt->handle ? opt->handle(opt, value, o) : 0;
    return rc;
}

static const cli_option *cli_find_option(const char *name)
{
    for (size_t i = 0; i < CLI_OPTION_COUNT; i++)
        if (cli_option_table[i].kind != CLI_SECTION && !strcmp(cli_option_table[i].name, name))
            return &cli_option_table[i];
    return NULL;
}

/* Every argument, in order: "--name value", "--name=value" or "--flag". */
static int cli_parse_options(int argc, char **argv, cli_options *o)
{
    for (int a = 1; a < argc && !o->stop; a++) {
        const char *arg = argv[a], *eq, *value = NULL;
        const cli_option *opt;
        char name[64];
        size_t len;
        int rc;
        if (arg[0] != '-' || arg[1] != '-' || !arg[2])
            return cli_usage_error("unexpected argument '%s'", arg);
        eq = strchr(arg, '=');
        len = eq ? (size_t)(eq - arg) : strlen(arg);
        if (len >= sizeof name) return cli_usage_error("unknown option '%s'", arg);
        memcpy(name, arg, len);
        name[len] = '\0';
        if (eq) value = eq + 1;
        if (!(opt = cli_find_option(name))) return cli_usage_error("unknown option '%s'", name);
        if (!opt->arg && value) return cli_usage_error("%s takes no value", name);
        if (opt->arg && !value) {
            if (a + 1 >= argc) return cli_usage_error("%s needs a value", name);
            value = argv[++a];
        }
        if ((rc = cli_apply(opt, value, o))) return rc;
    }
    return 0;
}

/* What goes with what, once every option is in; the defaults that depend
   on other options. */
static int cli_check_inputs(cli_options *o)
{
    if (o->demo) {
        if (o->xyz_path || o->q_path || o->f_path || o->input_count)
            return cli_usage_error("--demo renders the built-in scene: no --xyz, --q, --f, --vtk, "
                                   "--off, --ugrid or --surface");
        if (o->scalar_kind != CLI_SCALAR_NONE)
            return cli_usage_error("--demo has one scalar: no --function");
        return 0;
    }
    if (!o->xyz_path) {
        if (!o->input_count)
            return cli_usage_error("no input: give --xyz FILE, --vtk FILE, --off FILE, --ugrid "
                                   "FILE or --surface FILE (or --demo)");
        if (o->q_path || o->f_path)
            return cli_usage_error("%s is a Plot3D file: it needs --xyz FILE",
                                   o->q_path ? "--q" : "--f");
        if (o->scalar_kind != CLI_SCALAR_NONE)
            return cli_usage_error("--function chooses the scalar of a Plot3D grid: it needs "
                                   "--xyz FILE");
        return 0;
    }
    switch (o->scalar_kind) {
    case CLI_SCALAR_NONE:
        if (o->q_path) {
            o->scalar_kind = CLI_SCALAR_DERIVED;
            o->derived = DVR_P3D_DENSITY;
            o->function_name = "density";
        } else if (o->f_path) {
            o->scalar_kind = CLI_SCALAR_VARIABLE;
            o->variable = 1;
            o->function_name = "f1";
        } else if (!o->info) {
            return cli_usage_error("no scalar: give --q FILE, --f FILE or --function x|y|z");
        }
        break;
    case CLI_SCALAR_DERIVED:
        if (!o->q_path) return cli_usage_error("--function %s needs --q FILE", o->function_name);
        break;
    case CLI_SCALAR_VARIABLE:
        if (!o->f_path) return cli_usage_error("--function %s needs --f FILE", o->function_name);
        break;
    case CLI_SCALAR_COORDINATE:
        break;
    }
    return 0;
}

/* Fills o from argv. Returns 0 to go on, or an exit status (after --help
   and --version: 0 with *stop set). */
static int cli_parse_args(int argc, char **argv, cli_options *o, int *stop)
{
    int rc;
    memset(o, 0, sizeof *o);
    o->width = o->height = 500;
    o->view.scale = 1.0;
    o->opacity = 1.0;
    rc = cli_parse_options(argc, argv, o);
    *stop = o->stop;
    if (rc || o->stop) return rc;
    if ((rc = cli_check_inputs(o))) return rc;
    if (!o->out_path && !o->rgba_path) o->out_path = "dvr.png";
    if (o->refine && !o->preview) return cli_usage_error("--refine needs --preview ERR");
    if ((o->preview_mode || o->preview_box || o->has_measure) && !o->preview)
        return cli_usage_error("--preview-mode, --preview-box and --preview-measure need --preview ERR");
    if (!o->preview_mode) o->preview_mode = DVR_PREVIEW_MIXED;
    if (!o->threads) {
        long cpus = -1;
#ifdef _SC_NPROCESSORS_ONLN
        cpus = sysconf(_SC_NPROCESSORS_ONLN);
#endif
        o->threads = cpus < 1 ? 1 : cpus > CLI_MAX_THREADS ? CLI_MAX_THREADS : (int)cpus;
    }
    return 0;
}

/* ---- input --------------------------------------------------------------- */
/* Everything the run allocates, freed in reverse order by cli_state_free. */
static double cli_seconds(void);

typedef struct cli_state {
    dvr_plot3d *xyz, *q, *f;
    demo_scene demo;
    void **scalars;            /* per block: derived or converted scalar, or NULL */
    size_t block_count;        /* Plot3D blocks: the first grids */
    dvr_io_mesh *meshes;       /* per --vtk, --off, --ugrid, --surface */
    size_t mesh_count;
    dvr_grid *grids;
    size_t grid_count;
    dvr_scene *scene;
    dvr_tf_point *tf;
    size_t tf_count;
    float *rgba;
    unsigned char *rgb8;
    /* the whole job, for --stats: wall seconds of each stage */
    double t_start, t_read, t_derive, t_scene, t_render, t_preview, t_write, t_preview_at;
} cli_state;

static void cli_state_free(cli_state *s)
{
    free(s->rgb8);
    free(s->rgba);
    free(s->tf);
    if (s->scene) dvr_scene_destroy(s->scene);
    free(s->grids);
    if (s->scalars)
        for (size_t b = 0; b < s->block_count; b++) free(s->scalars[b]);
    free(s->scalars);
    if (s->meshes)
        for (size_t m = 0; m < s->mesh_count; m++) dvr_io_mesh_free(&s->meshes[m]);
    free(s->meshes);
    demo_scene_free(&s->demo);
    if (s->f) dvr_plot3d_free(s->f);
    if (s->q) dvr_plot3d_free(s->q);
    if (s->xyz) dvr_plot3d_free(s->xyz);
}

static size_t cli_type_size(dvr_type t) { return t == DVR_TYPE_FLOAT64 ? 8 : 4; }

static int cli_read_plot3d(const char *path, dvr_plot3d_kind kind, const cli_options *o,
                           dvr_plot3d **out)
{
    dvr_plot3d_options p = o->p3d;
    dvr_error err;
    if (kind != DVR_PLOT3D_XYZ) p.iblank = DVR_P3D_DETECT;     /* ignored anyway */
    if (kind != DVR_PLOT3D_Q) p.overflow = DVR_P3D_DETECT;
    if (dvr_plot3d_read(path, kind, &p, out, &err) != DVR_OK) {
        *out = NULL;
        /* the reader's message may or may not name the file: make sure it does */
        if (strstr(err.message, path)) return cli_error("%s", err.message);
        return cli_error("%s: %s", path, err.message);
    }
    return 0;
}

/* The blocks of a Q or function file must match the grid's, one for one. */
static int cli_check_blocks(const dvr_plot3d *xyz, const dvr_plot3d *other, const char *xyz_path,
                            const char *other_path)
{
    dvr_error err;
    if (dvr_plot3d_match(xyz, other, &err) != DVR_OK)
        return cli_error("%s does not belong to %s: %s", other_path, xyz_path, err.message);
    return 0;
}

/* The scalar of block b as the chosen function, in the grid's real type
   (derived, converted, or an array of the files as it is). */
static int cli_block_scalar(const cli_options *o, cli_state *s, size_t b, const void **out)
{
    const dvr_plot3d_block *g = &s->xyz->blocks[b];
    size_t n = g->point_count, elem = cli_type_size(g->type);
    dvr_error err;
    switch (o->scalar_kind) {
    case CLI_SCALAR_NONE:           /* --info without a scalar: any array will do */
        *out = g->x;
        return 0;
    case CLI_SCALAR_COORDINATE:
        *out = o->coordinate == 0 ? g->x : o->coordinate == 1 ? g->y : g->z;
        return 0;
    case CLI_SCALAR_DERIVED:
        /* derived straight into the grid's type, whatever the Q file's */
        if (n > SIZE_MAX / elem || !(s->scalars[b] = malloc(n * elem)))
            return cli_error("out of memory deriving %s for block %zu", o->function_name, b + 1);
        if (dvr_plot3d_derive(s->q, (int)b, o->derived, o->gamma, g->type, s->scalars[b], &err)
            != DVR_OK)
            return cli_error("%s: block %zu: %s", o->q_path, b + 1, err.message);
        *out = s->scalars[b];
        return 0;
    case CLI_SCALAR_VARIABLE: {
        const dvr_plot3d_block *h = &s->f->blocks[b];
        const char *var;
        if (o->variable > h->nvar)
            return cli_error("%s: --function %s asks for variable %d, but block %zu has %d",
                             o->f_path, o->function_name, o->variable, b + 1, h->nvar);
        var = (const char *)h->f + (size_t)(o->variable - 1) * n * cli_type_size(h->type);
        *out = var;
        if (h->type == g->type) return 0;
        /* the function file's real type differs from the grid's: convert */
        if (n > SIZE_MAX / elem || !(s->scalars[b] = malloc(n * elem)))
            return cli_error("out of memory converting %s for block %zu", o->f_path, b + 1);
        for (size_t i = 0; i < n; i++) {
            if (g->type == DVR_TYPE_FLOAT64)
                ((double *)s->scalars[b])[i] = ((const float *)var)[i];
            else
                ((float *)s->scalars[b])[i] = (float)((const double *)var)[i];
        }
        *out = s->scalars[b];
        return 0;
    }
    }
    return cli_error("internal error: no scalar kind");
}

/* Reads the files named in o and fills s->grids, one per XYZ block. */
static int cli_load_plot3d(const cli_options *o, cli_state *s)
{
    int rc;
    dvr_error err;

    double t0 = cli_seconds();
    if ((rc = cli_read_plot3d(o->xyz_path, DVR_PLOT3D_XYZ, o, &s->xyz))) return rc;
    if (o->q_path && (rc = cli_read_plot3d(o->q_path, DVR_PLOT3D_Q, o, &s->q))) return rc;
    if (o->f_path && (rc = cli_read_plot3d(o->f_path, DVR_PLOT3D_FUNCTION, o, &s->f)))
        return rc;
    s->t_read += cli_seconds() - t0;
    if (s->xyz->block_count < 1)
        return cli_error("%s: no blocks", o->xyz_path);
    if (s->q && (rc = cli_check_blocks(s->xyz, s->q, o->xyz_path, o->q_path))) return rc;
    if (s->f && (rc = cli_check_blocks(s->xyz, s->f, o->xyz_path, o->f_path))) return rc;

    s->grid_count = (size_t)s->xyz->block_count;
    s->block_count = s->grid_count;
    /* room for the meshes too (cli_load_meshes) */
    s->grids = (dvr_grid *)calloc(s->grid_count + (size_t)o->input_count, sizeof *s->grids);
    s->scalars = (void **)calloc(s->grid_count, sizeof *s->scalars);
    if (!s->grids || !s->scalars) return cli_error("out of memory");

    /* each block as a grid (one too thin for a volume is refused before its
       scalar is made, with x standing in), then its scalar */
    t0 = cli_seconds();
    for (size_t b = 0; b < s->grid_count; b++) {
        const dvr_plot3d_block *g = &s->xyz->blocks[b];
        if (dvr_plot3d_grid(s->xyz, (int)b, g->x, g->type, &s->grids[b], &err) != DVR_OK)
            return cli_error("%s: %s", o->xyz_path, err.message);
        if ((rc = cli_block_scalar(o, s, b, &s->grids[b].scalar))) return rc;
    }
    s->t_derive += cli_seconds() - t0;
    if (o->scalar_kind == CLI_SCALAR_DERIVED && !o->info) {   /* the scalars are derived: Q is done with */
        dvr_plot3d_free(s->q);
        s->q = NULL;
    }
    return 0;
}

/* Reads the --vtk, --off, --ugrid and --surface files into s->meshes and
   appends their grids to s->grids (after the Plot3D blocks, if any). */
static int cli_load_meshes(const cli_options *o, cli_state *s)
{
    if (!o->input_count) return 0;
    double t0 = cli_seconds();
    if (!s->grids && !(s->grids = (dvr_grid *)calloc((size_t)o->input_count, sizeof *s->grids)))
        return cli_error("out of memory");
    s->meshes = (dvr_io_mesh *)calloc((size_t)o->input_count, sizeof *s->meshes);
    if (!s->meshes) return cli_error("out of memory");
    for (int i = 0; i < o->input_count; i++) {
        const cli_input *in = &o->inputs[i];
        dvr_io_mesh *m = &s->meshes[i];
        dvr_error err;
        dvr_result r;
        switch (in->kind) {
        case CLI_INPUT_VTK: r = dvr_io_vtk_read(in->path, in->array, m, &err); break;
        case CLI_INPUT_TET_OFF: r = dvr_io_tet_off_read(in->path, m, &err); break;
        case CLI_INPUT_UGRID: r = dvr_io_ugrid_read(in->path, in->ugrid_scalar, m, &err); break;
        default: r = dvr_io_surface_read(in->path, m, &err); break;
        }
        s->mesh_count = (size_t)i + 1;
        if (r != DVR_OK) {
            /* the readers' messages start with the path */
            if (strstr(err.message, in->path)) return cli_error("%s", err.message);
            return cli_error("%s: %s", in->path, err.message);
        }
        if (m->grid.kind == DVR_GRID_SURFACE)
            memcpy(m->grid.color, in->color, sizeof m->grid.color);
        s->grids[s->grid_count++] = m->grid;
    }
    s->t_read += cli_seconds() - t0;
    return 0;
}

static int cli_load_demo(cli_state *s)
{
    if (!demo_scene_build(&s->demo)) return cli_error("out of memory building the demo scene");
    s->grids = (dvr_grid *)calloc(1, sizeof *s->grids);
    if (!s->grids) return cli_error("out of memory");
    s->grids[0] = demo_scene_grid(&s->demo);
    s->grid_count = 1;
    return 0;
}

/* Reads a whole file (a transfer function) into a 0-terminated buffer. */
static int cli_read_text(const char *path, char **out, size_t *out_size)
{
    FILE *fp = fopen(path, "rb");
    char *buf = NULL;
    size_t size = 0, cap = 0;
    *out = NULL;
    if (!fp) return cli_error("cannot open '%s': %s", path, strerror(errno));
    for (;;) {
        size_t got;
        if (size + 4096 + 1 > cap) {
            char *grown;
            if (cap >= CLI_MAX_TF_BYTES) {
                free(buf);
                fclose(fp);
                return cli_error("%s: larger than %zu bytes", path, CLI_MAX_TF_BYTES);
            }
            cap = cap ? cap * 2 : 8192;
            grown = (char *)realloc(buf, cap);
            if (!grown) {
                free(buf);
                fclose(fp);
                return cli_error("out of memory reading '%s'", path);
            }
            buf = grown;
        }
        got = fread(buf + size, 1, cap - size - 1, fp);
        size += got;
        if (got == 0) break;
    }
    if (ferror(fp)) {
        free(buf);
        fclose(fp);
        return cli_error("cannot read '%s': %s", path, strerror(errno));
    }
    fclose(fp);
    if (!buf && !(buf = (char *)malloc(1))) return cli_error("out of memory");
    buf[size] = '\0';
    *out = buf;
    *out_size = size;
    return 0;
}

/* The library's messages start with the API's noun ("tf: line 3: ..."); after
   a file name that prefix says nothing. */
static const char *cli_strip_prefix(const char *message, const char *prefix)
{
    size_t n = strlen(prefix);
    return strncmp(message, prefix, n) == 0 ? message + n : message;
}

/* Component k (0 r, 1 g, 2 b, 3 tau) of a transfer function at value v: linear between its
   points, constant beyond its ends. */
static double cli_tf_at(const dvr_tf_point *p, size_t n, double v, int k)
{
    size_t i = 0;
    while (i + 1 < n && p[i + 1].value < v) i++;
    if (i + 1 >= n || v <= p[i].value) {
        const dvr_tf_point *q = v <= p[0].value ? &p[0] : &p[i];
        return k == 0 ? q->r : k == 1 ? q->g : k == 2 ? q->b : q->tau;
    }
    const dvr_tf_point *a = &p[i], *b = &p[i + 1];
    double t = b->value > a->value ? (v - a->value) / (b->value - a->value) : 1;
    double x[4] = { a->r, a->g, a->b, a->tau }, y[4] = { b->r, b->g, b->b, b->tau };
    return x[k] + t * (y[k] - x[k]);
}

/* --colormap: the colours of the named map over --range (or the scalar range), the extinction of the
   transfer function loaded so far (--tf, or the default): the two sets of control points merged in
   value order, each point's colour from the map and its tau from the loaded function (so a step in
   the --tf file stays a step). */
static int cli_apply_colormap(const cli_options *o, cli_state *s)
{
    dvr_tf_point cm[DVR_TF_COLORMAP_MAX_POINTS];
    size_t ncm = 0, n = s->tf_count, k = 0;
    dvr_scene_info in;
    dvr_error err;
    dvr_scene_get_info(s->scene, &in);
    double lo = o->has_range ? o->range[0] : in.scalar_range[0], hi = o->has_range ? o->range[1] : in.scalar_range[1];
    if (!(hi > lo)) hi = lo + 1;
    if (dvr_tf_colormap(o->colormap, lo, hi, 0, 0, cm, &ncm, &err) != DVR_OK)
        return cli_usage_error("--colormap: %s", cli_strip_prefix(err.message, "colormap: "));
    dvr_tf_point *out = (dvr_tf_point *)malloc((ncm + n) * sizeof *out);
    if (!out) return cli_error("out of memory");
    for (size_t i = 0, j = 0; i < ncm || j < n;) {
        int from_map = j >= n || (i < ncm && cm[i].value < s->tf[j].value);
        double v = from_map ? cm[i].value : s->tf[j].value;
        double tau = from_map ? cli_tf_at(s->tf, n, v, 3) : s->tf[j].tau;
        out[k++] = (dvr_tf_point){ v, cli_tf_at(cm, ncm, v, 0), cli_tf_at(cm, ncm, v, 1), cli_tf_at(cm, ncm, v, 2), tau };
        if (from_map) i++;
        else j++;
    }
    free(s->tf);
    s->tf = out;
    s->tf_count = k;
    return 0;
}

static int cli_close(FILE *fp, const char *path, int failed);

/* --tf-out: the transfer function in the --tf format, every digit kept. */
static int cli_write_tf(const char *path, const dvr_tf_point *p, size_t n)
{
    FILE *fp = fopen(path, "w");
    if (!fp) return cli_error("cannot create '%s': %s", path, strerror(errno));
    int failed = fprintf(fp, "# value r g b tau (tau: extinction per world unit), written by dvr --tf-out\n") < 0;
    for (size_t i = 0; i < n && !failed; i++)
        failed = fprintf(fp, "%.17g %.17g %.17g %.17g %.17g\n", p[i].value, p[i].r, p[i].g, p[i].b, p[i].tau) < 0;
    return cli_close(fp, path, failed);
}

/* --tf FILE.json, or a file whose first non-blank character is '{' or '[': a ParaView preset
   (a text transfer function starts with a number or '#'). */
static int cli_is_preset(const char *path, const char *text, size_t size)
{
    size_t n = strlen(path), i = 0;
    if (n >= 5 && (path[n - 5] == '.') && (path[n - 4] | 32) == 'j' && (path[n - 3] | 32) == 's'
        && (path[n - 2] | 32) == 'o' && (path[n - 1] | 32) == 'n')
        return 1;
    while (i < size && (text[i] == ' ' || text[i] == '\t' || text[i] == '\n' || text[i] == '\r')) i++;
    return i < size && (text[i] == '{' || text[i] == '[');
}

/* A ParaView preset over --range (or the scene's scalar range), with --opacity-unit or
   ParaView's default unit for the scene. */
static int cli_load_preset(const cli_options *o, cli_state *s, const char *text, size_t size)
{
    dvr_io_preset_options po;
    dvr_io_preset p;
    dvr_scene_info in;
    dvr_error err;
    dvr_scene_get_info(s->scene, &in);
    memset(&po, 0, sizeof po);
    po.name = o->tf_preset;
    po.opacity_unit = o->opacity_unit > 0 ? o->opacity_unit : dvr_io_preset_unit(&in);
    po.range[0] = o->has_range ? o->range[0] : in.scalar_range[0];
    po.range[1] = o->has_range ? o->range[1] : in.scalar_range[1];
    if (!(po.range[1] > po.range[0])) po.range[1] = po.range[0] + 1;
    if (dvr_io_preset_parse(text, size, o->tf_path, &po, &p, &err) != DVR_OK)
        return cli_error("%s", err.message);
    s->tf = p.points;          /* the default allocator: malloc, freed with free */
    s->tf_count = p.point_count;
    return 0;
}

static int cli_load_tf(const cli_options *o, cli_state *s)
{
    dvr_error err;
    if ((o->opacity_unit > 0 || o->tf_preset) && !o->tf_path)
        return cli_usage_error("--opacity-unit and --tf-preset need --tf FILE.json (a ParaView preset)");
    if (!o->tf_path && o->demo) {
        s->tf = (dvr_tf_point *)malloc(DEMO_SCENE_TF_POINT_COUNT * sizeof *s->tf);
        if (!s->tf) return cli_error("out of memory");
        demo_scene_tf(s->tf);
        s->tf_count = DEMO_SCENE_TF_POINT_COUNT;
    } else if (!o->tf_path) {
        s->tf = (dvr_tf_point *)malloc(DVR_TF_DEFAULT_POINT_COUNT * sizeof *s->tf);
        if (!s->tf) return cli_error("out of memory");
        dvr_tf_default(s->scene, s->tf);
        s->tf_count = DVR_TF_DEFAULT_POINT_COUNT;
    } else {
        char *text;
        size_t size = 0, count = 0;
        int rc = cli_read_text(o->tf_path, &text, &size);
        if (rc) return rc;
        if (cli_is_preset(o->tf_path, text, size)) {
            rc = cli_load_preset(o, s, text, size);
            free(text);
            if (rc) return rc;
            goto loaded;
        }
        if (o->opacity_unit > 0 || o->tf_preset) {
            free(text);
            return cli_usage_error("--opacity-unit and --tf-preset need a ParaView preset; %s is a "
                                   "text transfer function (its tau is per world unit already)",
                                   o->tf_path);
        }
        if (dvr_tf_parse(text, size, NULL, 0, &count, &err) != DVR_OK) {
            free(text);
            return cli_error("%s: %s", o->tf_path, cli_strip_prefix(err.message, "tf: "));
        }
        if (count == 0) {
            free(text);
            return cli_error("%s: no control points (one \"value r g b tau\" per line)",
                             o->tf_path);
        }
        s->tf = (dvr_tf_point *)calloc(count, sizeof *s->tf);
        if (!s->tf) {
            free(text);
            return cli_error("out of memory");
        }
        if (dvr_tf_parse(text, size, s->tf, count, &s->tf_count, &err) != DVR_OK) {
            free(text);
            return cli_error("%s: %s", o->tf_path, cli_strip_prefix(err.message, "tf: "));
        }
        free(text);
        if (s->tf_count > count) s->tf_count = count;
    }
loaded:
    if (o->colormap) {
        int rc = cli_apply_colormap(o, s);
        if (rc) return rc;
    }
    for (size_t i = 0; i < s->tf_count; i++) s->tf[i].tau *= o->opacity;
    return o->tf_out_path ? cli_write_tf(o->tf_out_path, s->tf, s->tf_count) : 0;
}

/* ---- --info -------------------------------------------------------------- */
static void cli_print_format(const char *role, const char *path, const dvr_plot3d *p)
{
    static const char *const encodings[] = {
        "?", "C binary", "Fortran, 4-byte record markers", "Fortran, 8-byte record markers",
        "ASCII"
    };
    const dvr_plot3d_format *f = &p->format;
    printf("%s: %s\n  format: %s", role, path,
           f->encoding >= 1 && f->encoding <= 4 ? encodings[f->encoding] : "?");
    if (f->encoding != 4) printf(", %s-endian", f->big_endian ? "big" : "little");
    printf(", %s, %s", f->precision == 8 ? "float64" : "float32",
           f->multi_grid ? "multi-grid" : "single grid");
    if (p->kind == DVR_PLOT3D_XYZ) printf(", %s", f->has_iblank ? "IBLANK" : "no IBLANK");
    if (f->overflow) printf(", OVERFLOW header");
    if (f->trailing_zero_bytes) printf(", %zu trailing zero bytes", f->trailing_zero_bytes);
    printf("\n");
    for (int b = 0; b < p->block_count; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        printf("  block %d: %d x %d x %d (%zu points)", b + 1, k->ni, k->nj, k->nk,
               k->point_count);
        if (p->kind == DVR_PLOT3D_Q) {
            printf(", nq %d", k->nq);
            if (k->nqc) printf(", nqc %d", k->nqc);
            printf(", fsmach %g, alpha %g, re %g, time %g", k->fsmach, k->alpha, k->re, k->time);
            if (k->gamma) printf(", gamma %g", k->gamma);
        } else if (p->kind == DVR_PLOT3D_FUNCTION) {
            printf(", %d variable%s", k->nvar, k->nvar == 1 ? "" : "s");
        }
        printf("\n");
    }
}

static void cli_print_bytes(size_t bytes)
{
    if (bytes >= ((size_t)1 << 20)) printf("%.1f MiB", (double)bytes / (1 << 20));
    else printf("%.1f KiB", (double)bytes / 1024.0);
}

static void cli_print_info(const cli_options *o, const cli_state *s)
{
    dvr_scene_info info;
    if (o->demo) {
        printf("demo: built-in twisted duct, 1 block, float32\n  block 1: %d x %d x %d "
               "(%zu points)\n", s->demo.ni, s->demo.nj, s->demo.nk,
               (size_t)s->demo.ni * s->demo.nj * s->demo.nk);
    } else if (o->xyz_path) {
        cli_print_format("xyz", o->xyz_path, s->xyz);
        if (s->q) cli_print_format("q", o->q_path, s->q);
        if (s->f) cli_print_format("f", o->f_path, s->f);
    }
    for (size_t m = 0; m < s->mesh_count; m++)
        printf("%s: %s\n  %s\n", cli_input_option[o->inputs[m].kind] + 2, o->inputs[m].path,
               s->meshes[m].summary);
    dvr_scene_get_info(s->scene, &info);
    printf("scene: %zu grid%s, %" PRIu64 " vertices, %" PRIu64 " cells (%" PRIu64 " holes, %"
           PRIu64 " invalid), %" PRIu64 " polygons, ", s->grid_count,
           s->grid_count == 1 ? "" : "s", info.vertex_count, info.cell_count,
           info.hole_cell_count, info.invalid_cell_count, info.polygon_count);
    cli_print_bytes(info.bytes);
    printf("\n  bounds: x [%g, %g]  y [%g, %g]  z [%g, %g]\n", info.bounds[0], info.bounds[3],
           info.bounds[1], info.bounds[4], info.bounds[2], info.bounds[5]);
    if (o->xyz_path && o->scalar_kind == CLI_SCALAR_NONE)
        printf("  scalar: none chosen for the Plot3D grid (--q, --f or --function x|y|z)\n");
    else if (o->demo || o->xyz_path)
        printf("  scalar %s: [%g, %g]\n", o->demo ? "(demo)" : o->function_name,
               info.scalar_range[0], info.scalar_range[1]);
    else if (info.scalar_range[0] <= info.scalar_range[1])
        printf("  scalar range: [%g, %g]\n", info.scalar_range[0], info.scalar_range[1]);
    else
        printf("  scalar: none (surfaces only)\n");
    if (info.kdtree_nodes) {
        printf("  k-d tree: %" PRIu64 " nodes over %" PRIu64 " faces, ", info.kdtree_nodes, info.kdtree_polygons);
        cli_print_bytes(info.kdtree_bytes);
        printf(", %.3f s", info.seconds_kdtree);
        if (info.models_bytes) {
            printf("; nodal models ");
            cli_print_bytes(info.models_bytes);
            printf(", %.3f s, largest node error %g (%.3g of the range)", info.seconds_models, info.model_error_max,
                   info.scalar_range[1] > info.scalar_range[0]
                   ? info.model_error_max / (info.scalar_range[1] - info.scalar_range[0]) : 0.0);
        }
        printf("\n");
    }
}

/* ---- progress ------------------------------------------------------------ */
static double cli_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct cli_progress {
    double start;
    int shown;              /* the line has been started */
    int percent;            /* last printed */
} cli_progress;

/* Prints "\rdvr: 37%" once the render has taken a second. */
static int cli_on_progress(double fraction_done, void *user)
{
    cli_progress *p = (cli_progress *)user;
    int percent;
    if (!p->shown && cli_seconds() - p->start < 1.0) return 0;
    if (!(fraction_done >= 0)) fraction_done = 0;
    if (fraction_done > 1) fraction_done = 1;
    percent = (int)(100.0 * fraction_done);
    if (!p->shown || percent != p->percent) {
        fprintf(stderr, "\rdvr: %d%%", percent);
        fflush(stderr);
        p->shown = 1;
        p->percent = percent;
    }
    return 0;
}

/* ---- output -------------------------------------------------------------- */
/* Closes fp and reports a write error, if any. */
static int cli_close(FILE *fp, const char *path, int failed)
{
    int saved = errno;
    if (fclose(fp) != 0 && !failed) {
        saved = errno;
        failed = 1;
    }
    if (failed) return cli_error("cannot write '%s': %s", path, saved ? strerror(saved) : "?");
    return 0;
}

static int cli_write_png(const cli_options *o, cli_state *s, const dvr_image *image, const char *path)
{
    size_t n = (size_t)image->width * (size_t)image->height;
    free(s->rgb8);
    s->rgb8 = (unsigned char *)malloc(n * 4);
    if (!s->rgb8) return cli_error("out of memory converting the image");
    int channels = o->transparent ? 4 : 3;
    if (o->transparent) {                /* straight (not premultiplied) colour and the alpha, top row first */
        for (int y = 0; y < image->height; y++)
            for (int x = 0; x < image->width; x++) {
                const float *c = image->rgba + 4 * ((size_t)(image->height - 1 - y) * image->width + (size_t)x);
                unsigned char *d = s->rgb8 + 4 * ((size_t)y * image->width + (size_t)x);
                float a = c[3] < 0 ? 0 : c[3] > 1 ? 1 : c[3];
                for (int k = 0; k < 3; k++) {
                    float v = a > 0 ? c[k] / a : 0;
                    d[k] = (unsigned char)((v < 0 ? 0 : v > 1 ? 1 : v) * 255.0f + 0.5f);
                }
                d[3] = (unsigned char)(a * 255.0f + 0.5f);
            }
    } else {
        dvr_image_to_rgba8(image, o->background, s->rgb8);
        for (size_t i = 0; i < n; i++) {   /* alpha is 255 everywhere: keep RGB */
            s->rgb8[3 * i + 0] = s->rgb8[4 * i + 0];
            s->rgb8[3 * i + 1] = s->rgb8[4 * i + 1];
            s->rgb8[3 * i + 2] = s->rgb8[4 * i + 2];
        }
    }
    unsigned char *png;
    size_t bytes;
    dvr_error err;
    if (dvr_io_png_encode(s->rgb8, image->width, image->height, channels, o->threads, &png, &bytes, &err)
        != DVR_OK)
        return cli_error("cannot encode the PNG for '%s': %s", path, err.message);
    FILE *fp = fopen(path, "wb");
    if (!fp) {
        free(png);
        return cli_error("cannot create '%s': %s", path, strerror(errno));
    }
    errno = 0;
    int failed = fwrite(png, 1, bytes, fp) != bytes;
    free(png);
    return cli_close(fp, path, failed);
}

/* The bytes of the arrays a grid refers to. */
static size_t cli_grid_bytes(const dvr_grid *g)
{
    size_t real = g->type == DVR_TYPE_FLOAT64 ? 8 : 4, index = g->index_type == DVR_INDEX_INT64 ? 8 : 4;
    if (g->kind == DVR_GRID_CURVILINEAR || g->kind == DVR_GRID_RECTILINEAR) {
        size_t n = (size_t)g->ni * (size_t)g->nj * (size_t)g->nk;
        size_t xyz = g->kind == DVR_GRID_RECTILINEAR ? (size_t)g->ni + (size_t)g->nj + (size_t)g->nk : 3 * n;
        return real * xyz + (g->iblank ? n * sizeof(int) : 0);
    }
    size_t b = 3 * real * g->point_count + (g->scalar ? real * (g->scalar_on_cells ? g->cell_count : g->point_count) : 0);
    if (g->kind == DVR_GRID_SURFACE) return b + 3 * index * g->triangle_count;
    if (g->kind == DVR_GRID_UNSTRUCTURED) return b + g->cell_count * (8 * index + (g->cell_types ? 1 : 0));
    return b + (g->face_count + 1) * index + 2 * g->face_count * index;   /* polyhedral, without face points */
}

/* The bytes a Plot3D file holds once read. */
static size_t cli_plot3d_bytes(const dvr_plot3d *p)
{
    size_t b = 0;
    for (int i = 0; p && i < p->block_count; i++) {
        const dvr_plot3d_block *k = &p->blocks[i];
        size_t real = k->type == DVR_TYPE_FLOAT64 ? 8 : 4;
        if (p->kind == DVR_PLOT3D_XYZ) b += 3 * real * k->point_count + (k->iblank ? k->point_count * sizeof(int) : 0);
        else if (p->kind == DVR_PLOT3D_Q) b += (size_t)k->nq * real * k->point_count;
        else b += (size_t)k->nvar * real * k->point_count;
    }
    return b;
}

/* The "job" and "memory" parts of --stats: every stage of the whole process, and where the memory
   went (the peak resident size is the operating system's). */
static void cli_write_job(FILE *fp, const cli_state *s, const dvr_render_stats *st)
{
    dvr_scene_info info;
    struct rusage ru;
    size_t inputs = cli_plot3d_bytes(s->xyz) + cli_plot3d_bytes(s->q) + cli_plot3d_bytes(s->f), scalars = 0;
    dvr_scene_get_info(s->scene, &info);
    for (size_t i = 0; i < s->mesh_count; i++) inputs += cli_grid_bytes(&s->meshes[i].grid);
    for (size_t b = 0; s->scalars && b < s->block_count; b++)
        if (s->scalars[b])
            scalars += s->grids[b].ni * (size_t)s->grids[b].nj * (size_t)s->grids[b].nk
                     * (s->grids[b].type == DVR_TYPE_FLOAT64 ? 8 : 4);
    long rss = getrusage(RUSAGE_SELF, &ru) == 0 ? ru.ru_maxrss : 0;
    fprintf(fp, "  \"job\": {\"read\": %.6f, \"derive\": %.6f, \"scene\": %.6f, \"kdtree\": %.6f, "
                "\"models\": %.6f, \"preview_render\": %.6f, \"preview_written_at\": %.6f, \"render\": %.6f, "
                "\"write\": %.6f, \"total\": %.6f},\n",
            s->t_read, s->t_derive, s->t_scene, info.seconds_kdtree, info.seconds_models, s->t_preview,
            s->t_preview_at, s->t_render, s->t_write, cli_seconds() - s->t_start);
    fprintf(fp, "  \"memory\": {\"inputs\": %zu, \"scalars\": %zu, \"scene\": %zu, \"kdtree\": %zu, "
                "\"models\": %zu, \"render_peak\": %zu, \"image\": %zu, \"peak_rss\": %lld},\n",
            inputs, scalars, info.bytes, info.kdtree_bytes, info.models_bytes, st->peak_bytes,
            (size_t)st->width * (size_t)st->height * 4 * sizeof(float), (long long)rss * 1024);
}

/* Raw float32 RGBA, little-endian whatever the host, rows bottom to top. */
static int cli_write_rgba(const char *path, const dvr_image *image)
{
    unsigned char buf[4096 * 4];
    size_t n = (size_t)image->width * (size_t)image->height * 4, used = 0;
    int failed = 0;
    FILE *fp = fopen(path, "wb");
    if (!fp) return cli_error("cannot create '%s': %s", path, strerror(errno));
    errno = 0;
    for (size_t i = 0; i < n && !failed; i++) {
        uint32_t bits;
        memcpy(&bits, &image->rgba[i], 4);
        buf[used++] = (unsigned char)(bits & 0xff);
        buf[used++] = (unsigned char)((bits >> 8) & 0xff);
        buf[used++] = (unsigned char)((bits >> 16) & 0xff);
        buf[used++] = (unsigned char)((bits >> 24) & 0xff);
        if (used == sizeof buf || i + 1 == n) {
            if (fwrite(buf, 1, used, fp) != used) failed = 1;
            used = 0;
        }
    }
    return cli_close(fp, path, failed);
}

static void cli_json_string(FILE *fp, const char *s)
{
    if (!s) {
        fputs("null", fp);
        return;
    }
    fputc('"', fp);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(fp, "\\%c", c);
        else if (c < 0x20) fprintf(fp, "\\u%04x", c);
        else fputc(c, fp);
    }
    fputc('"', fp);
}

static int cli_write_stats(const cli_options *o, const cli_state *s, const dvr_render_stats *st,
                           const char *path, int preview)
{
    dvr_scene_info info;
    FILE *fp = fopen(path, "wb");
    int failed;
    if (!fp) return cli_error("cannot create '%s': %s", path, strerror(errno));
    dvr_scene_get_info(s->scene, &info);
    errno = 0;
    fprintf(fp, "{\n  \"width\": %d,\n  \"height\": %d,\n", st->width, st->height);
    fprintf(fp, "  \"polygons_total\": %" PRIu64 ",\n", st->polygons_total);
    fprintf(fp, "  \"polygons_in_ybuckets\": %" PRIu64 ",\n", st->polygons_in_ybuckets);
    fprintf(fp, "  \"polygons_behind_eye\": %" PRIu64 ",\n", st->polygons_behind_eye);
    fprintf(fp, "  \"fragments\": %" PRIu64 ",\n", st->fragments);
    fprintf(fp, "  \"segments\": %" PRIu64 ",\n", st->segments);
    fprintf(fp, "  \"pixels_terminated\": %" PRIu64 ",\n", st->pixels_terminated);
    fprintf(fp, "  \"seconds\": {\"transform\": %.6f, \"ybuckets\": %.6f, \"scanlines\": %.6f, "
                "\"total\": %.6f},\n", st->seconds_transform, st->seconds_ybuckets,
            st->seconds_scanlines, st->seconds_total);
    fprintf(fp, "  \"peak_bytes\": %zu,\n", st->peak_bytes);
    fprintf(fp, "  \"bytes\": {\"vertices\": %zu, \"ybuckets\": %zu, \"scanlines\": %zu},\n",
            st->bytes_vertices, st->bytes_ybuckets, st->bytes_scanlines);
    fprintf(fp, "  \"render_threads\": %d,\n", st->threads);
    if (preview)
        fprintf(fp, "  \"preview\": {\"mode\": \"%s\", \"measure\": \"%s\", \"error\": %.9g, \"nodes_modelled\": %" PRIu64
                    ", \"model_boxes\": %" PRIu64 ", \"model_lookups\": %" PRIu64 "},\n",
                o->preview_mode == DVR_PREVIEW_MODELS ? "models" : "mixed",
                o->preview_measure == DVR_PREVIEW_OPTICAL ? "optical" : "scalar", o->preview_error,
                st->nodes_modelled, st->model_boxes, st->model_lookups);
    fprintf(fp, "  \"scene\": {\"grids\": %zu, \"vertices\": %" PRIu64 ", \"cells\": %" PRIu64
                ", \"hole_cells\": %" PRIu64 ", \"invalid_cells\": %" PRIu64
                ", \"polygons\": %" PRIu64 ", \"kdtree_nodes\": %" PRIu64 ", \"kdtree_bytes\": %zu"
                ", \"models_bytes\": %zu, \"seconds_kdtree\": %.6f, \"seconds_models\": %.6f"
                ", \"bytes\": %zu},\n", s->grid_count,
            info.vertex_count, info.cell_count, info.hole_cell_count, info.invalid_cell_count,
            info.polygon_count, info.kdtree_nodes, info.kdtree_bytes, info.models_bytes,
            info.seconds_kdtree, info.seconds_models, info.bytes);
    fputs("  \"inputs\": {\"demo\": ", fp);
    fputs(o->demo ? "true" : "false", fp);
    fputs(", \"xyz\": ", fp);
    cli_json_string(fp, o->xyz_path);
    fputs(", \"q\": ", fp);
    cli_json_string(fp, o->q_path);
    fputs(", \"f\": ", fp);
    cli_json_string(fp, o->f_path);
    fputs(", \"tf\": ", fp);
    cli_json_string(fp, o->tf_path);
    fputs(", \"function\": ", fp);
    cli_json_string(fp, o->demo || !o->xyz_path ? NULL : o->function_name);
    fputs(", \"meshes\": [", fp);
    for (int i = 0; i < o->input_count; i++) {
        const cli_input *in = &o->inputs[i];
        fprintf(fp, "%s{\"kind\": \"%s\", \"path\": ", i ? ", " : "",
                cli_input_option[in->kind] + 2);
        cli_json_string(fp, in->path);
        if (in->kind == CLI_INPUT_VTK) {
            fputs(", \"array\": ", fp);
            cli_json_string(fp, (size_t)i < s->mesh_count && s->meshes[i].scalar_name[0]
                                ? s->meshes[i].scalar_name : in->array);
        } else if (in->kind == CLI_INPUT_UGRID) {
            fputs(", \"scalar\": ", fp);
            cli_json_string(fp, in->ugrid_scalar == DVR_IO_UGRID_X ? "x" : in->ugrid_scalar
                                == DVR_IO_UGRID_Y ? "y" : in->ugrid_scalar == DVR_IO_UGRID_Z
                                ? "z" : "distance");
        } else if (in->kind == CLI_INPUT_SURFACE) {
            fprintf(fp, ", \"color\": [%g, %g, %g, %g]", in->color[0], in->color[1],
                    in->color[2], in->color[3]);
        }
        fputs("}", fp);
    }
    fprintf(fp, "]},\n");
    cli_write_job(fp, s, st);
    fprintf(fp, "  \"threads\": %d\n}\n", o->threads);
    failed = ferror(fp) != 0;
    return cli_close(fp, path, failed);
}

/* "dir/name.ext" -> "dir/name-preview.ext" (malloc'd; NULL when out of memory). */
static char *cli_preview_path(const char *path)
{
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    size_t n = strlen(path), cut;
    char *out = (char *)malloc(n + sizeof "-preview");
    if (!out) return NULL;
    cut = dot && (!slash || dot > slash + 1) ? (size_t)(dot - path) : n;
    memcpy(out, path, cut);
    memcpy(out + cut, "-preview", 8);
    memcpy(out + cut + 8, path + cut, n - cut + 1);
    return out;
}

/* Writes every output asked for; `preview`: the preview of --refine. */
static int cli_write_outputs(const cli_options *o, cli_state *s, const dvr_image *image,
                             const dvr_render_stats *stats, int preview, int refine)
{
    const char *paths[3];
    char *made[3] = { NULL, NULL, NULL };
    int rc = 0, i;
    paths[0] = o->out_path;
    paths[1] = o->rgba_path;
    paths[2] = o->stats_path;
    for (i = 0; i < 3; i++)
        if (paths[i] && refine) {
            made[i] = cli_preview_path(paths[i]);
            if (!made[i]) rc = cli_error("out of memory");
            paths[i] = made[i];
        }
    double t0 = cli_seconds();
    if (!rc && paths[0]) rc = cli_write_png(o, s, image, paths[0]);
    if (!rc && paths[1]) rc = cli_write_rgba(paths[1], image);
    s->t_write += cli_seconds() - t0;
    if (!rc && paths[2]) rc = cli_write_stats(o, s, stats, paths[2], preview);
    if (!rc && refine && !o->quiet) fprintf(stderr, "dvr: preview written%s%s%s%s%s%s\n",
                                            paths[0] ? " to " : "", paths[0] ? paths[0] : "",
                                            paths[1] ? " and " : "", paths[1] ? paths[1] : "",
                                            paths[2] ? " and " : "", paths[2] ? paths[2] : "");
    for (i = 0; i < 3; i++) free(made[i]);
    return rc;
}

#ifdef DVR_CLI_MPI
/* Every rank's rc, agreed: the largest (an error anywhere stops all). */
static int cli_agree(int rc)
{
    int all = rc;
    MPI_Allreduce(&rc, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return all;
}

static int cli_run_mpi(const cli_options *o, cli_state *s)
{
    int rank, size, rc = 0;
    dvr_error err;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (o->preview || o->info || o->demo)
        return cli_usage_error("dvr_mpi: --demo, --preview and --info are not distributed in this version");
    if (o->xyz_path && (rc = cli_agree(cli_load_plot3d(o, s)))) return rc;
    if ((rc = cli_agree(cli_load_meshes(o, s)))) return rc;
    dvr_scene_desc sd;                          /* every grid, for the transfer function's range */
    memset(&sd, 0, sizeof sd);
    sd.grids = s->grids;
    sd.grid_count = s->grid_count;
    sd.kdtree_leaf_size = -1;
    if (dvr_scene_create(&sd, &s->scene, &err) != DVR_OK) {
        s->scene = NULL;
        rc = cli_error("%s", err.message);
    }
    if ((rc = cli_agree(rc)) || (rc = cli_agree(cli_load_tf(o, s)))) return rc;
    dvr_grid *mine = (dvr_grid *)calloc(s->grid_count + 1, sizeof *mine);
    size_t n = 0;
    /* a contiguous run of blocks per rank: in rank order the grids are then in the files' order, which
       is the order in which coincident polygons of different grids are taken, as in build/dvr */
    size_t b0 = s->grid_count * (size_t)rank / (size_t)size, b1 = s->grid_count * (size_t)(rank + 1) / (size_t)size;
    for (size_t b = b0; mine && b < b1; b++) mine[n++] = s->grids[b];
    dvr_mpi_scene *ms = NULL;
    double t0 = cli_seconds();
    memset(&sd, 0, sizeof sd);
    sd.thread_count = o->threads;
    rc = cli_agree(mine ? 0 : cli_error("out of memory"));
    if (!rc && dvr_mpi_scene_create(MPI_COMM_WORLD, mine, n, &sd, &ms, &err) != DVR_OK)
        rc = rank == 0 ? cli_error("%s", err.message) : CLI_EXIT_ERROR;
    free(mine);
    s->t_scene = cli_seconds() - t0;
    dvr_image image = { o->width, o->height, NULL };
    if (!rc && rank == 0 && !(s->rgba = image.rgba = (float *)malloc((size_t)o->width * o->height * 4 * sizeof(float))))
        rc = cli_error("out of memory for the image");
    if ((rc = cli_agree(rc))) {
        dvr_mpi_scene_destroy(ms);
        return rc;
    }
    dvr_render_desc rd;
    memset(&rd, 0, sizeof rd);
    rd.view = o->view;
    rd.view.transform = (dvr_transform)o->transform;
    rd.tf.points = s->tf;
    rd.tf.point_count = s->tf_count;
    rd.thread_count = o->threads;
    rd.segment_rule = (dvr_segment_rule)o->rule;
    rd.transparency_epsilon = o->epsilon;
    dvr_mpi_stats ms_stats;
    for (int pass = 0; !rc && pass <= o->rebalance; pass++) {   /* --rebalance: again on new boxes */
        if (pass && dvr_mpi_rebalance(ms, NULL, &ms_stats, &err) != DVR_OK) {
            rc = rank == 0 ? cli_error("%s", err.message) : CLI_EXIT_ERROR;
            break;
        }
        if (pass) s->t_scene = ms_stats.seconds_rebalance;
        t0 = cli_seconds();
        if (dvr_mpi_render(ms, &rd, rank == 0 ? &image : NULL, 0, &ms_stats, &err) != DVR_OK)
            rc = rank == 0 ? cli_error("%s", err.message) : CLI_EXIT_ERROR;
        s->t_render = cli_seconds() - t0;
        unsigned long long bytes[2] = { rc ? 0 : ms_stats.bytes_sent, rc ? 0 : ms_stats.composite_bytes_sent }, most[2];
        MPI_Reduce(bytes, most, 2, MPI_UNSIGNED_LONG_LONG, MPI_MAX, 0, MPI_COMM_WORLD);
        if (!rc && rank == 0 && !o->quiet)
            fprintf(stderr, "dvr_mpi: %d ranks: %s %.3f s (migrated %zu bytes from rank 0, %llu at most from a rank); "
                    "render %.3f s, per rank %.3f s mean, %.3f s max (%.2f); compositing %.3f s (%llu bytes at most "
                    "from a rank)\n", size, pass ? "rebalanced" : "scene", s->t_scene, ms_stats.bytes_sent, most[0],
                    s->t_render, ms_stats.seconds_render_mean, ms_stats.seconds_render_max,
                    ms_stats.seconds_render_max / (ms_stats.seconds_render_mean > 0 ? ms_stats.seconds_render_mean : 1),
                    ms_stats.seconds_composite, most[1]);
    }
    dvr_mpi_scene_destroy(ms);
    if (!rc && rank == 0) {
        dvr_render_stats st;
        memset(&st, 0, sizeof st);
        st.width = o->width;
        st.height = o->height;
        st.seconds_total = s->t_render;
        st.threads = o->threads;
        rc = cli_write_outputs(o, s, &image, &st, 0, 0);
    }
    return cli_agree(rc);
}
#endif

/* ---- main ---------------------------------------------------------------- */
static int cli_run(const cli_options *o, cli_state *s)
{
    dvr_error err;
    dvr_render_desc rd;
    dvr_render_stats stats;
    dvr_image image;
    cli_progress progress;
    dvr_scene_desc sd;
    size_t floats;
    dvr_result r;
    int rc;

    /* 1. the grids: from the files, or the demo */
    rc = o->demo ? cli_load_demo(s) : o->xyz_path ? cli_load_plot3d(o, s) : 0;
    if (rc) return rc;
    if ((rc = cli_load_meshes(o, s))) return rc;

    /* 2. the scene */
    memset(&sd, 0, sizeof sd);
    sd.grids = s->grids;
    sd.grid_count = s->grid_count;
    sd.no_models = !o->preview && !o->info;    /* only previews use the nodal models */
    sd.thread_count = o->threads;               /* the scene's creation, and --info's hierarchy */
    double t0 = cli_seconds();
    if (dvr_scene_create(&sd, &s->scene, &err) != DVR_OK) {
        s->scene = NULL;
        return cli_error("%s", err.message);
    }
    s->t_scene = cli_seconds() - t0;
    if (o->info) {                             /* the tree and models are built on demand: now */
        if (dvr_scene_build_hierarchy(s->scene, &err) != DVR_OK) return cli_error("%s", err.message);
        cli_print_info(o, s);
        return 0;
    }

    /* 3. the transfer function (the default one needs the scene's range) */
    if ((rc = cli_load_tf(o, s))) return rc;

    /* 4. the image */
    floats = (size_t)o->width * (size_t)o->height * 4;
    s->rgba = (float *)malloc(floats * sizeof(float));
    if (!s->rgba)
        return cli_error("out of memory for a %dx%d image (%zu bytes)", o->width, o->height,
                         floats * sizeof(float));
    image.width = o->width;
    image.height = o->height;
    image.rgba = s->rgba;

    /* 5. the render */
    memset(&rd, 0, sizeof rd);
    memset(&stats, 0, sizeof stats);
    rd.view = o->view;
    rd.tf.points = s->tf;
    rd.tf.point_count = s->tf_count;
    rd.thread_count = o->threads;
    rd.segment_rule = (dvr_segment_rule)o->rule;
    rd.transparency_epsilon = o->epsilon;
    rd.view.transform = (dvr_transform)o->transform;
    progress.start = cli_seconds();
    progress.shown = 0;
    progress.percent = -1;
    if (!o->quiet) {
        rd.progress = cli_on_progress;
        rd.progress_user = &progress;
    }
    if (o->preview) {                        /* the preview: alone, or before the full image */
        rd.preview = (dvr_preview)o->preview_mode;
        rd.preview_error = o->preview_error;
        rd.preview_box_pixels = o->preview_box;
        rd.preview_measure = (dvr_preview_measure)o->preview_measure;
        t0 = cli_seconds();
        r = dvr_render(s->scene, &rd, &image, &stats, &err);
        s->t_preview = cli_seconds() - t0 - stats.seconds_hierarchy;
        if (progress.shown) fputc('\n', stderr);
        if (r != DVR_OK) return cli_error("%s", err.message);
        if ((rc = cli_write_outputs(o, s, &image, &stats, 1, o->refine))) return rc;
        s->t_preview_at = cli_seconds() - s->t_start;
        if (!o->refine) return 0;
        rd.preview = DVR_PREVIEW_OFF;
        progress.start = cli_seconds();
        progress.shown = 0;
        progress.percent = -1;
    }
    t0 = cli_seconds();
    r = dvr_render(s->scene, &rd, &image, &stats, &err);
    s->t_render = cli_seconds() - t0 - stats.seconds_hierarchy;
    if (progress.shown) fputc('\n', stderr);
    if (r != DVR_OK) return cli_error("%s", err.message);

    /* 6. the outputs */
    return cli_write_outputs(o, s, &image, &stats, 0, 0);
}

#ifndef DVR_CLI_NO_MAIN   /* defined: the program without main, for tests/fuzz/fuzz_cli.c */
int main(int argc, char **argv)
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
    cli_options opts;
    cli_state state;
    int stop, rc;

#ifdef DVR_CLI_MPI
    MPI_Init(&argc, &argv);
#endif
    rc = cli_parse_args(argc, argv, &opts, &stop);
    if (!rc && !stop) {
        memset(&state, 0, sizeof state);
        state.t_start = cli_seconds();
#ifdef DVR_CLI_MPI
        rc = cli_run_mpi(&opts, &state);
        (void)cli_run;
#else
        rc = cli_run(&opts, &state);
#endif
        cli_state_free(&state);
    }
#ifdef DVR_CLI_MPI
    MPI_Finalize();
#endif
    /* --help, --version, --info write to stdout: a full disk is an error too */
    if ((fflush(stdout) != 0 || ferror(stdout)) && !rc)
        rc = cli_error("cannot write to standard output");
    return rc;
}
#endif
