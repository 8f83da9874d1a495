/* dvr_render.c - the dvr command-line renderer (built as build/dvr).

   Reads a Plot3D grid (and a solution or function file), VTK legacy files,
   tet OFF volumes, AFLR3 UGRID meshes and OFF/VTK surfaces (tools/dvr_io.h),
   builds one scene of every grid and surface of all of them, renders it
   with dvr.h and writes a PNG, a raw float image and/or statistics.
   `dvr --help` lists the options.

   Exit status: 0 done, 1 an error (a file, the data, the render: one line
   "dvr: ..." on stderr), 2 bad usage (the same, for the command line).

   cc -std=c99 -O2 -I. tools/dvr_render.c -o build/dvr -lm -lpthread
   (stb_image_write.h from /usr/include/stb, Debian package libstb-dev) */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L   /* clock_gettime */
#endif

#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "demo_scene.h"
#include "dvr_io.h"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#endif
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO       /* we write through our own FILE, for the errors */
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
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

static void cli_print_help(FILE *out)
{
    fputs(
"usage: dvr --xyz FILE [--q FILE] [--f FILE] [--function NAME] [options]\n"
"       dvr --vtk FILE [--array NAME] | --off FILE | --ugrid FILE [--ugrid-scalar S]\n"
"           | --surface FILE [--surface-color R,G,B,A] ... [options]\n"
"       dvr --demo [options]\n"
"       dvr --help | --version\n"
"\n"
"Direct volume rendering of irregular grids, in software. Every block of a\n"
"Plot3D multi-grid file and every file given becomes a grid of one scene.\n"
"\n"
"input (any number of --vtk, --off, --ugrid, --surface, with or without --xyz)\n"
"  --vtk FILE         VTK legacy file, ASCII or BINARY, version 1.0 .. 5.1:\n"
"                     UNSTRUCTURED_GRID (tetra, hexahedron, wedge, pyramid),\n"
"                     STRUCTURED_GRID, RECTILINEAR_GRID, STRUCTURED_POINTS, or\n"
"                     POLYDATA (drawn as a surface)\n"
"  --array NAME       after --vtk: the point or cell array to render (SCALARS,\n"
"                     FIELD, VECTORS...: several components give the magnitude;\n"
"                     default: the first one-component point array, else cell)\n"
"  --off FILE         tet OFF volume: 'nverts ntets', 'x y z s' per vertex, 4\n"
"                     0-based vertex indices per tetrahedron\n"
"  --ugrid FILE       AFLR3 UGRID (ASCII) volume mesh; it has no field, so:\n"
"  --ugrid-scalar S   after --ugrid: x, y, z (a coordinate) or distance (from\n"
"                     the centroid of all nodes; the default)\n"
"  --surface FILE     a surface drawn in the volume: OFF, or VTK POLYDATA\n"
"  --surface-color R,G,B,A\n"
"                     after --surface: its colour and opacity, 0..1 each\n"
"                     (default 0.8,0.8,0.8,1: opaque grey)\n"
"  --xyz FILE         Plot3D grid file (byte order, record markers or none,\n"
"                     ASCII, single or multi-grid, float or double, IBLANK:\n"
"                     all detected)\n"
"  --q FILE           Plot3D solution file; its blocks must match the grid's\n"
"  --f FILE           Plot3D function file; its blocks must match the grid's\n"
"  --function NAME    the scalar to render:\n"
"                       ", out);
    for (int f = 0; f < DVR_P3D_FUNCTION_COUNT; f++) {
        const char *name = dvr_plot3d_function_name((dvr_plot3d_function)f);
        fputs(name ? name : "?", out);
        if (f + 1 < DVR_P3D_FUNCTION_COUNT)
            fputs(f % 6 == 5 ? ",\n                       " : ", ", out);
    }
    fputs(
"\n"
"                       (derived from --q; density is the default with --q)\n"
"                     f1, f2, ..: variable K of --f (f1 is the default with\n"
"                       --f and no --q)\n"
"                     x, y, z: a coordinate of the grid\n"
"                     Without --q and --f, --function x|y|z is required.\n"
"  --gamma G          ratio of specific heats for the derived functions\n"
"                     (default: the Q file's OVERFLOW value, else 1.4)\n"
"  --p3d LIST         force Plot3D properties instead of detecting them, comma-\n"
"                     separated: le|be, c|f4|f8|ascii, single|multi,\n"
"                     float|double, iblank|noiblank (for --xyz),\n"
"                     overflow|nooverflow (for --q)\n"
"  --demo             render the built-in demo scene, a twisted duct, with a\n"
"                     transfer function of its own unless --tf; no file\n"
"  --info             print the detected formats, block sizes, bounds and scalar\n"
"                     range, and exit without rendering\n"
"view\n"
"  --size WxH         image size in pixels, 1..32768 each (default 500x500)\n"
"  --rotate RX,RY,RZ  degrees about X, then Y, then Z (default 0,0,0)\n"
"  --scale S          > 0; at 1 the diagonal of the visible box spans the image\n"
"                     height (default 1)\n"
"  --translate X,Y,Z  world units, after the rotation (default 0,0,0)\n"
"  --eye-distance E   > 0, world units from the eye to the centre of the visible\n"
"                     box (default: twice its diagonal)\n"
"  --ortho            orthographic projection (default: perspective)\n"
"  --restrict X0,Y0,Z0,X1,Y1,Z1\n"
"                     draw only the part of the volume inside this box (world,\n"
"                     X0 < X1, Y0 < Y1, Z0 < Z1)\n"
"transfer function\n"
"  --tf FILE          control points, one \"value r g b tau\" per line, values\n"
"                     non-decreasing, '#' comments (default: a blue-cyan-green-\n"
"                     yellow-red ramp over the scalar range)\n"
"  --opacity F        >= 0, multiplies every tau (default 1)\n"
"  --background R,G,B colour behind the volume in the PNG, 0..1 each\n"
"                     (default 0,0,0)\n"
"output\n", out);
    fputs(
"  --out FILE.png     the image as PNG (default dvr.png when neither --out nor\n"
"                     --rgba is given)\n"
"  --rgba FILE        the image as raw float32 RGBA, premultiplied alpha, little-\n"
"                     endian, rows bottom to top, no header: W*H*16 bytes\n"
"  --stats FILE.json  counts, times and memory of the scene and the render\n"
"  --integrate RULE   the segment rule: exact (default: the emission-absorption\n"
"                     integral of the linear segment), average (the paper's:\n"
"                     the transfer function at the mean of the two end values;\n"
"                     faster, misses narrow features), table (exact with Psi\n"
"                     from a table)\n"
"  --transform T      stable (default; the paper's, set up in double),\n"
"                     stable-float or standard (eye at the origin, in float):\n"
"                     the last two are for comparisons\n"
"  --preview ERR      a preview (paper section 5.3): k-d tree nodes whose model\n"
"                     error is below ERR times the scalar range are drawn by\n"
"                     their trilinear model, the rest in full detail (0: the\n"
"                     full render; 0.05 is a quick look)\n"
"  --refine           with --preview: write the preview first, as NAME-preview.EXT\n"
"                     for each of --out, --rgba and --stats, then render and\n"
"                     write the full image under the given names\n"
"  --preview-mode M   mixed (default; as above) or models (the paper's: the\n"
"                     leaves are drawn by their models too)\n"
"  --preview-measure M  scalar (default: ERR is a fraction of the scalar range)\n"
"                     or optical (ERR bounds the change of optical depth and\n"
"                     colour the model can make along a sight line through a\n"
"                     node, from the transfer function's slopes)\n"
"  --preview-box N    split a model box larger than N pixels on screen\n"
"                     (default 128)\n"
"  --threads N        render with N threads, 1..256 (default: the number of\n"
"                     online CPUs, at most 256); the image does not depend on N\n"
"  --quiet            no progress line on stderr\n"
"  --help             this text\n"
"  --version          the version of dvr (the same as dvr.h's)\n"
"\n"
"Options take their value as the next argument or after '=' (--size=64x48).\n"
"Exit status: 0 done, 1 an error in a file, the data or the render,\n"
"2 bad usage.\n", out);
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
    dvr_segment_rule rule;          /* --integrate */
    dvr_transform transform;        /* --transform */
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
    const char *out_path, *rgba_path, *stats_path;
    int quiet, demo, info;
    int preview, refine;            /* --preview ERR, --refine */
    double preview_error;
    dvr_preview preview_mode;       /* --preview-mode */
    int preview_box;                /* --preview-box */
    dvr_preview_measure preview_measure;   /* --preview-measure */
    int has_measure;
} cli_options;

/* A finite double filling all of s. */
static int cli_parse_double(const char *s, double *out)
{
    char *end;
    if (!*s) return 0;
    errno = 0;
    *out = strtod(s, &end);
    return *end == '\0' && errno != ERANGE && isfinite(*out);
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
    char buf[256];
    if (strlen(s) >= sizeof buf || !*s) return 0;
    strcpy(buf, s);
    for (char *w = strtok(buf, ","); w; w = strtok(NULL, ",")) {
        if (!strcmp(w, "le")) p->byte_order = DVR_P3D_LITTLE_ENDIAN;
        else if (!strcmp(w, "be")) p->byte_order = DVR_P3D_BIG_ENDIAN;
        else if (!strcmp(w, "c")) p->encoding = DVR_P3D_C_BINARY;
        else if (!strcmp(w, "f4")) p->encoding = DVR_P3D_FORTRAN4;
        else if (!strcmp(w, "f8")) p->encoding = DVR_P3D_FORTRAN8;
        else if (!strcmp(w, "ascii")) p->encoding = DVR_P3D_ASCII;
        else if (!strcmp(w, "single")) p->multi_grid = DVR_P3D_NO;
        else if (!strcmp(w, "multi")) p->multi_grid = DVR_P3D_YES;
        else if (!strcmp(w, "float")) p->precision = 4;
        else if (!strcmp(w, "double")) p->precision = 8;
        else if (!strcmp(w, "noiblank")) p->iblank = DVR_P3D_NO;
        else if (!strcmp(w, "iblank")) p->iblank = DVR_P3D_YES;
        else if (!strcmp(w, "nooverflow")) p->overflow = DVR_P3D_NO;
        else if (!strcmp(w, "overflow")) p->overflow = DVR_P3D_YES;
        else return 0;
    }
    return 1;
}

/* Fills o from argv. Returns 0 to go on, or an exit status (after --help
   and --version: 0 with *stop set). */
static int cli_parse_args(int argc, char **argv, cli_options *o, int *stop)
{
    memset(o, 0, sizeof *o);
    o->width = o->height = 500;
    o->view.scale = 1.0;
    o->opacity = 1.0;
    *stop = 0;

    for (int a = 1; a < argc; a++) {
        const char *arg = argv[a];
        char name[64];
        const char *value = NULL;
        const char *eq;
        double v[6];

        if (arg[0] != '-' || arg[1] != '-' || !arg[2])
            return cli_usage_error("unexpected argument '%s'", arg);
        eq = strchr(arg, '=');
        if (eq) {
            size_t len = (size_t)(eq - arg);
            if (len >= sizeof name) return cli_usage_error("unknown option '%s'", arg);
            memcpy(name, arg, len);
            name[len] = '\0';
            value = eq + 1;
        } else {
            if (strlen(arg) >= sizeof name) return cli_usage_error("unknown option '%s'", arg);
            strcpy(name, arg);
        }

        /* options without a value */
        if (!strcmp(name, "--help") || !strcmp(name, "--version") || !strcmp(name, "--ortho")
            || !strcmp(name, "--quiet") || !strcmp(name, "--demo") || !strcmp(name, "--info")
            || !strcmp(name, "--refine")) {
            if (value) return cli_usage_error("%s takes no value", name);
            if (!strcmp(name, "--help")) {
                cli_print_help(stdout);
                *stop = 1;
                return 0;
            }
            if (!strcmp(name, "--version")) {
                printf("dvr %d.%d.%d\n", DVR_VERSION_MAJOR, DVR_VERSION_MINOR,
                       DVR_VERSION_PATCH);
                *stop = 1;
                return 0;
            }
            if (!strcmp(name, "--ortho")) o->view.projection = DVR_PROJECTION_ORTHOGRAPHIC;
            if (!strcmp(name, "--quiet")) o->quiet = 1;
            if (!strcmp(name, "--demo")) o->demo = 1;
            if (!strcmp(name, "--info")) o->info = 1;
            if (!strcmp(name, "--refine")) o->refine = 1;
            continue;
        }

        /* options with a value */
        if (!value) {
            static const char *const known[] = {
                "--xyz", "--q", "--f", "--function", "--tf", "--size", "--rotate", "--scale",
                "--translate", "--eye-distance", "--restrict", "--out", "--rgba", "--stats",
                "--background", "--opacity", "--gamma", "--p3d", "--vtk", "--off", "--ugrid",
                "--surface", "--array", "--ugrid-scalar", "--surface-color", "--threads",
                "--integrate", "--transform", "--preview", "--preview-mode", "--preview-box",
                "--preview-measure"
            };
            int is_known = 0;
            for (size_t i = 0; i < sizeof known / sizeof known[0]; i++)
                if (!strcmp(name, known[i])) is_known = 1;
            if (!is_known) return cli_usage_error("unknown option '%s'", name);
            if (a + 1 >= argc) return cli_usage_error("%s needs a value", name);
            value = argv[++a];
        }

        if (!strcmp(name, "--xyz") || !strcmp(name, "--q") || !strcmp(name, "--f")
            || !strcmp(name, "--tf") || !strcmp(name, "--out") || !strcmp(name, "--rgba")
            || !strcmp(name, "--stats")) {
            if (!*value) return cli_usage_error("%s needs a file name", name);
            if (!strcmp(name, "--xyz")) o->xyz_path = value;
            else if (!strcmp(name, "--q")) o->q_path = value;
            else if (!strcmp(name, "--f")) o->f_path = value;
            else if (!strcmp(name, "--tf")) o->tf_path = value;
            else if (!strcmp(name, "--out")) o->out_path = value;
            else if (!strcmp(name, "--rgba")) o->rgba_path = value;
            else o->stats_path = value;
        } else if (!strcmp(name, "--vtk") || !strcmp(name, "--off") || !strcmp(name, "--ugrid")
                   || !strcmp(name, "--surface")) {
            cli_input *in;
            if (!*value) return cli_usage_error("%s needs a file name", name);
            if (o->input_count >= CLI_MAX_INPUTS)
                return cli_usage_error("more than %d --vtk, --off, --ugrid and --surface files",
                                       CLI_MAX_INPUTS);
            in = &o->inputs[o->input_count++];
            in->kind = !strcmp(name, "--vtk") ? CLI_INPUT_VTK : !strcmp(name, "--off")
                       ? CLI_INPUT_TET_OFF : !strcmp(name, "--ugrid") ? CLI_INPUT_UGRID
                       : CLI_INPUT_SURFACE;
            in->path = value;
            in->ugrid_scalar = DVR_IO_UGRID_DISTANCE;
            in->color[0] = in->color[1] = in->color[2] = 0.8f;
            in->color[3] = 1.0f;
        } else if (!strcmp(name, "--array") || !strcmp(name, "--ugrid-scalar")
                   || !strcmp(name, "--surface-color")) {
            cli_input_kind want = !strcmp(name, "--array") ? CLI_INPUT_VTK
                                  : !strcmp(name, "--ugrid-scalar") ? CLI_INPUT_UGRID
                                  : CLI_INPUT_SURFACE;
            cli_input *in = o->input_count ? &o->inputs[o->input_count - 1] : NULL;
            if (!in || in->kind != want)
                return cli_usage_error("%s applies to the %s FILE just before it, and there is "
                                       "none", name, cli_input_option[want]);
            if (want == CLI_INPUT_VTK) {
                if (in->array) return cli_usage_error("--array given twice for '%s'", in->path);
                if (!*value) return cli_usage_error("--array needs an array name");
                in->array = value;
            } else if (want == CLI_INPUT_UGRID) {
                if (in->ugrid_scalar_name)
                    return cli_usage_error("--ugrid-scalar given twice for '%s'", in->path);
                if (!dvr_io_ugrid_scalar_from_name(value, &in->ugrid_scalar))
                    return cli_usage_error("--ugrid-scalar: expected x, y, z or distance, got "
                                           "'%s'", value);
                in->ugrid_scalar_name = value;
            } else {
                if (in->has_color)
                    return cli_usage_error("--surface-color given twice for '%s'", in->path);
                if (!cli_parse_list(value, v, 4) || v[0] < 0 || v[0] > 1 || v[1] < 0 || v[1] > 1
                    || v[2] < 0 || v[2] > 1 || v[3] < 0 || v[3] > 1)
                    return cli_usage_error("--surface-color: expected R,G,B,A in 0..1, got '%s'",
                                           value);
                for (int c = 0; c < 4; c++) in->color[c] = (float)v[c];
                in->has_color = 1;
            }
        } else if (!strcmp(name, "--threads")) {
            if (!cli_parse_int(value, 1, CLI_MAX_THREADS, &o->threads))
                return cli_usage_error("--threads: expected a whole number in 1..%d, got '%s'",
                                       CLI_MAX_THREADS, value);
        } else if (!strcmp(name, "--function")) {
            if (!cli_parse_function(value, o))
                return cli_usage_error("--function: unknown function '%s'", value);
        } else if (!strcmp(name, "--size")) {
            if (!cli_parse_size(value, &o->width, &o->height))
                return cli_usage_error("--size: expected WxH with W and H in 1..%d, got '%s'",
                                       CLI_MAX_SIZE, value);
        } else if (!strcmp(name, "--rotate")) {
            if (!cli_parse_list(value, o->view.rotate, 3))
                return cli_usage_error("--rotate: expected RX,RY,RZ (degrees), got '%s'", value);
        } else if (!strcmp(name, "--translate")) {
            if (!cli_parse_list(value, o->view.translate, 3))
                return cli_usage_error("--translate: expected X,Y,Z, got '%s'", value);
        } else if (!strcmp(name, "--scale")) {
            if (!cli_parse_double(value, &o->view.scale) || !(o->view.scale > 0))
                return cli_usage_error("--scale: expected a number > 0, got '%s'", value);
        } else if (!strcmp(name, "--eye-distance")) {
            if (!cli_parse_double(value, &o->view.eye_distance) || !(o->view.eye_distance > 0))
                return cli_usage_error("--eye-distance: expected a number > 0, got '%s'", value);
        } else if (!strcmp(name, "--restrict")) {
            if (!cli_parse_list(value, v, 6) || !(v[0] < v[3]) || !(v[1] < v[4])
                || !(v[2] < v[5]))
                return cli_usage_error("--restrict: expected X0,Y0,Z0,X1,Y1,Z1 with X0 < X1, "
                                       "Y0 < Y1, Z0 < Z1, got '%s'", value);
            o->view.has_restrict_box = 1;
            memcpy(o->view.restrict_box, v, sizeof o->view.restrict_box);
        } else if (!strcmp(name, "--background")) {
            if (!cli_parse_list(value, v, 3) || v[0] < 0 || v[0] > 1 || v[1] < 0 || v[1] > 1
                || v[2] < 0 || v[2] > 1)
                return cli_usage_error("--background: expected R,G,B in 0..1, got '%s'", value);
            for (int c = 0; c < 3; c++) o->background[c] = (float)v[c];
        } else if (!strcmp(name, "--integrate")) {
            if (!strcmp(value, "average")) o->rule = DVR_SEGMENT_RULE_AVERAGE;
            else if (!strcmp(value, "exact")) o->rule = DVR_SEGMENT_RULE_EXACT;
            else if (!strcmp(value, "table")) o->rule = DVR_SEGMENT_RULE_TABLE;
            else return cli_usage_error("--integrate: expected average, exact or table, got '%s'", value);
        } else if (!strcmp(name, "--preview")) {
            if (!cli_parse_double(value, &o->preview_error) || o->preview_error < 0)
                return cli_usage_error("--preview: expected an acceptable error >= 0 (a fraction "
                                       "of the scalar range, e.g. 0.05), got '%s'", value);
            o->preview = 1;
        } else if (!strcmp(name, "--preview-mode")) {
            if (!strcmp(value, "mixed")) o->preview_mode = DVR_PREVIEW_MIXED;
            else if (!strcmp(value, "models")) o->preview_mode = DVR_PREVIEW_MODELS;
            else return cli_usage_error("--preview-mode: expected mixed or models, got '%s'", value);
        } else if (!strcmp(name, "--preview-measure")) {
            if (!strcmp(value, "scalar")) o->preview_measure = DVR_PREVIEW_SCALAR;
            else if (!strcmp(value, "optical")) o->preview_measure = DVR_PREVIEW_OPTICAL;
            else return cli_usage_error("--preview-measure: expected scalar or optical, got '%s'", value);
            o->has_measure = 1;
        } else if (!strcmp(name, "--preview-box")) {
            if (!cli_parse_int(value, 1, CLI_MAX_SIZE, &o->preview_box))
                return cli_usage_error("--preview-box: expected pixels in 1..%d, got '%s'", CLI_MAX_SIZE, value);
        } else if (!strcmp(name, "--transform")) {
            if (!strcmp(value, "stable")) o->transform = DVR_TRANSFORM_STABLE;
            else if (!strcmp(value, "stable-float")) o->transform = DVR_TRANSFORM_STABLE_FLOAT;
            else if (!strcmp(value, "standard")) o->transform = DVR_TRANSFORM_STANDARD;
            else return cli_usage_error("--transform: expected stable, stable-float or standard, got '%s'", value);
        } else if (!strcmp(name, "--opacity")) {
            if (!cli_parse_double(value, &o->opacity) || o->opacity < 0)
                return cli_usage_error("--opacity: expected a number >= 0, got '%s'", value);
        } else if (!strcmp(name, "--gamma")) {
            if (!cli_parse_double(value, &o->gamma) || !(o->gamma > 1))
                return cli_usage_error("--gamma: expected a number > 1, got '%s'", value);
        } else if (!strcmp(name, "--p3d")) {
            if (!cli_parse_p3d(value, &o->p3d))
                return cli_usage_error("--p3d: expected a comma-separated list of le, be, c, "
                                       "f4, f8, ascii, single, multi, float, double, iblank, "
                                       "noiblank, overflow, nooverflow, got '%s'", value);
        }
    }

    /* what goes with what */
    if (o->demo) {
        if (o->xyz_path || o->q_path || o->f_path || o->input_count)
            return cli_usage_error("--demo renders the built-in scene: no --xyz, --q, --f, --vtk, "
                                   "--off, --ugrid or --surface");
        if (o->scalar_kind != CLI_SCALAR_NONE)
            return cli_usage_error("--demo has one scalar: no --function");
    } else if (!o->xyz_path) {
        if (!o->input_count)
            return cli_usage_error("no input: give --xyz FILE, --vtk FILE, --off FILE, --ugrid "
                                   "FILE or --surface FILE (or --demo)");
        if (o->q_path || o->f_path)
            return cli_usage_error("%s is a Plot3D file: it needs --xyz FILE",
                                   o->q_path ? "--q" : "--f");
        if (o->scalar_kind != CLI_SCALAR_NONE)
            return cli_usage_error("--function chooses the scalar of a Plot3D grid: it needs "
                                   "--xyz FILE");
    } else {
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
    }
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

    if ((rc = cli_read_plot3d(o->xyz_path, DVR_PLOT3D_XYZ, o, &s->xyz))) return rc;
    if (o->q_path && (rc = cli_read_plot3d(o->q_path, DVR_PLOT3D_Q, o, &s->q))) return rc;
    if (o->f_path && (rc = cli_read_plot3d(o->f_path, DVR_PLOT3D_FUNCTION, o, &s->f)))
        return rc;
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
    for (size_t b = 0; b < s->grid_count; b++) {
        const dvr_plot3d_block *g = &s->xyz->blocks[b];
        if (dvr_plot3d_grid(s->xyz, (int)b, g->x, g->type, &s->grids[b], &err) != DVR_OK)
            return cli_error("%s: %s", o->xyz_path, err.message);
        if ((rc = cli_block_scalar(o, s, b, &s->grids[b].scalar))) return rc;
    }
    return 0;
}

/* Reads the --vtk, --off, --ugrid and --surface files into s->meshes and
   appends their grids to s->grids (after the Plot3D blocks, if any). */
static int cli_load_meshes(const cli_options *o, cli_state *s)
{
    if (!o->input_count) return 0;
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

static int cli_load_tf(const cli_options *o, cli_state *s)
{
    dvr_error err;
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
    for (size_t i = 0; i < s->tf_count; i++) s->tf[i].tau *= o->opacity;
    return 0;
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
        printf("  k-d tree: %" PRIu64 " nodes over %" PRIu64 " polygons, ", info.kdtree_nodes, info.kdtree_polygons);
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
typedef struct cli_file_sink {
    FILE *fp;
    int failed;
} cli_file_sink;

static void cli_sink_write(void *context, void *data, int size)
{
    cli_file_sink *sink = (cli_file_sink *)context;
    if (!sink->failed && size > 0 && fwrite(data, 1, (size_t)size, sink->fp) != (size_t)size)
        sink->failed = 1;
}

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
    cli_file_sink sink;
    int ok;
    free(s->rgb8);
    s->rgb8 = (unsigned char *)malloc(n * 4);
    if (!s->rgb8) return cli_error("out of memory converting the image");
    dvr_image_to_rgba8(image, o->background, s->rgb8);
    for (size_t i = 0; i < n; i++) {   /* alpha is 255 everywhere: keep RGB */
        s->rgb8[3 * i + 0] = s->rgb8[4 * i + 0];
        s->rgb8[3 * i + 1] = s->rgb8[4 * i + 1];
        s->rgb8[3 * i + 2] = s->rgb8[4 * i + 2];
    }
    sink.fp = fopen(path, "wb");
    sink.failed = 0;
    if (!sink.fp) return cli_error("cannot create '%s': %s", path, strerror(errno));
    errno = 0;
    ok = stbi_write_png_to_func(cli_sink_write, &sink, image->width, image->height, 3, s->rgb8,
                                image->width * 3);
    if (!ok && !sink.failed) {
        fclose(sink.fp);
        return cli_error("cannot encode the PNG for '%s' (out of memory?)", path);
    }
    return cli_close(sink.fp, path, sink.failed);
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
    fprintf(fp, "]},\n  \"threads\": %d\n}\n", o->threads);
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
    if (!rc && paths[0]) rc = cli_write_png(o, s, image, paths[0]);
    if (!rc && paths[1]) rc = cli_write_rgba(paths[1], image);
    if (!rc && paths[2]) rc = cli_write_stats(o, s, stats, paths[2], preview);
    if (!rc && refine && !o->quiet) fprintf(stderr, "dvr: preview written%s%s%s%s%s%s\n",
                                            paths[0] ? " to " : "", paths[0] ? paths[0] : "",
                                            paths[1] ? " and " : "", paths[1] ? paths[1] : "",
                                            paths[2] ? " and " : "", paths[2] ? paths[2] : "");
    for (i = 0; i < 3; i++) free(made[i]);
    return rc;
}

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
    if (dvr_scene_create(&sd, &s->scene, &err) != DVR_OK) {
        s->scene = NULL;
        return cli_error("%s", err.message);
    }
    if (o->info) {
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
    rd.segment_rule = o->rule;
    rd.view.transform = o->transform;
    progress.start = cli_seconds();
    progress.shown = 0;
    progress.percent = -1;
    if (!o->quiet) {
        rd.progress = cli_on_progress;
        rd.progress_user = &progress;
    }
    if (o->preview) {                        /* the preview: alone, or before the full image */
        rd.preview = o->preview_mode;
        rd.preview_error = o->preview_error;
        rd.preview_box_pixels = o->preview_box;
        rd.preview_measure = o->preview_measure;
        r = dvr_render(s->scene, &rd, &image, &stats, &err);
        if (progress.shown) fputc('\n', stderr);
        if (r != DVR_OK) return cli_error("%s", err.message);
        if ((rc = cli_write_outputs(o, s, &image, &stats, 1, o->refine))) return rc;
        if (!o->refine) return 0;
        rd.preview = DVR_PREVIEW_OFF;
        progress.start = cli_seconds();
        progress.shown = 0;
        progress.percent = -1;
    }
    r = dvr_render(s->scene, &rd, &image, &stats, &err);
    if (progress.shown) fputc('\n', stderr);
    if (r != DVR_OK) return cli_error("%s", err.message);

    /* 6. the outputs */
    return cli_write_outputs(o, s, &image, &stats, 0, 0);
}

int main(int argc, char **argv)
{
    cli_options opts;
    cli_state state;
    int stop, rc;

    rc = cli_parse_args(argc, argv, &opts, &stop);
    if (!rc && !stop) {
        memset(&state, 0, sizeof state);
        rc = cli_run(&opts, &state);
        cli_state_free(&state);
    }
    /* --help, --version, --info write to stdout: a full disk is an error too */
    if ((fflush(stdout) != 0 || ferror(stdout)) && !rc)
        rc = cli_error("cannot write to standard output");
    return rc;
}
