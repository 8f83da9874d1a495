/* test_presets.c - ParaView colour-map presets (tools/dvr_io.h, dvr_io_preset_*): every kind of
   malformed file gets its own error naming what and where; the conversion against closed forms
   (linear opacity, a midpoint, a step, Hermite at its middle, HSV and Lab and Diverging half
   way, the opacity clamp, the rescaling, ParaView's default unit) and, on 20000 values, against
   a second implementation of ParaView's curves written here; and the renders: a preset against
   a text transfer function sampled at 512 values from the formulas, within 2e-3 mean absolute
   difference, on a generated scene and on the blunt fin of ../shared/data (skipped when absent).

   cc -std=c99 -D_POSIX_C_SOURCE=200809L -I. tests/test_presets.c -lm -lpthread */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "test.h"
#include "../tools/dvr_io.h"

#include <string.h>

#define PI 3.14159265358979323846

/* ---- helpers ----------------------------------------------------------------------------- */
static dvr_result parse(const char *json, const dvr_io_preset_options *o, dvr_io_preset *p,
                        dvr_error *err)
{
    return dvr_io_preset_parse(json, strlen(json), "t.json", o, p, err);
}

/* The preset must fail with code and a message holding every one of the NULL-ended strings. */
static void expect_error(const char *json, dvr_result code, const char *what, ...)
{
    dvr_io_preset p;
    dvr_error err;
    dvr_result r;
    va_list ap;
    const char *s;
    memset(&err, 0, sizeof err);
    r = parse(json, NULL, &p, &err);
    CHECK_MSG(r == code, "%s: result %d, expected %d (%s)", what, (int)r, (int)code, err.message);
    CHECK_MSG(p.points == NULL && p.point_count == 0, "%s: a failed parse leaves points", what);
    CHECK_MSG(strncmp(err.message, "t.json: ", 8) == 0, "%s: the message does not start with "
              "the name: %s", what, err.message);
    va_start(ap, what);
    while ((s = va_arg(ap, const char *)) != NULL)
        CHECK_MSG(strstr(err.message, s) != NULL, "%s: '%s' not in the message: %s", what, s,
                  err.message);
    va_end(ap);
    dvr_io_preset_free(&p);
}

/* The transfer function at v (linear between points, constant beyond; v off every step). */
static void tf_at(const dvr_tf_point *p, size_t n, double v, double out[4])
{
    size_t i = 0;
    if (v <= p[0].value) {
        out[0] = p[0].r; out[1] = p[0].g; out[2] = p[0].b; out[3] = p[0].tau;
        return;
    }
    while (i + 1 < n && p[i + 1].value < v) i++;
    if (i + 1 >= n) {
        out[0] = p[n - 1].r; out[1] = p[n - 1].g; out[2] = p[n - 1].b; out[3] = p[n - 1].tau;
        return;
    }
    {
        const dvr_tf_point *a = &p[i], *b = &p[i + 1];
        double t = (v - a->value) / (b->value - a->value);
        out[0] = a->r + t * (b->r - a->r);
        out[1] = a->g + t * (b->g - a->g);
        out[2] = a->b + t * (b->b - a->b);
        out[3] = a->tau + t * (b->tau - a->tau);
    }
}

static int load(const char *json, double unit, double lo, double hi, dvr_io_preset *p)
{
    dvr_io_preset_options o;
    dvr_error err;
    memset(&o, 0, sizeof o);
    o.opacity_unit = unit;
    o.range[0] = lo;
    o.range[1] = hi;
    if (parse(json, &o, p, &err) != DVR_OK) {
        fprintf(stderr, "preset: %s\n", err.message);
        return 0;
    }
    return 1;
}

/* ---- a second implementation of ParaView's curves, for the comparisons ---------------------- */
/* sRGB <-> CIE L*a*b* as vtkMath writes them (4-digit matrices, white 0.9505 1 1.089). */
static double srgb_lin(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }
static double srgb_enc(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1 / 2.4) - 0.055; }
static double lab_f(double t) { return t <= 0.008856 ? 7.787 * t + 16.0 / 116.0 : pow(t, 1.0 / 3.0); }
static double lab_finv(double f) { return f * f * f <= 0.008856 ? (f - 16.0 / 116.0) / 7.787 : f * f * f; }

static void ref_to_lab(const double rgb[3], double lab[3])
{
    double r = srgb_lin(rgb[0]), g = srgb_lin(rgb[1]), b = srgb_lin(rgb[2]);
    double X = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.9505;
    double Y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    double Z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.089;
    lab[0] = 116 * lab_f(Y) - 16;
    lab[1] = 500 * (lab_f(X) - lab_f(Y));
    lab[2] = 200 * (lab_f(Y) - lab_f(Z));
}

static void ref_from_lab(const double lab[3], double rgb[3])
{
    double fy = (lab[0] + 16) / 116, X = 0.9505 * lab_finv(fy + lab[1] / 500), Y = lab_finv(fy);
    double Z = 1.089 * lab_finv(fy - lab[2] / 200), m;
    int k;
    rgb[0] = srgb_enc(3.2406 * X - 1.5372 * Y - 0.4986 * Z);
    rgb[1] = srgb_enc(-0.9689 * X + 1.8758 * Y + 0.0415 * Z);
    rgb[2] = srgb_enc(0.0557 * X - 0.2040 * Y + 1.0570 * Z);
    m = fmax(rgb[0], fmax(rgb[1], rgb[2]));
    for (k = 0; k < 3; k++) rgb[k] = fmax(0, m > 1 ? rgb[k] / m : rgb[k]);
}

/* Moreland's Msh interpolation (his 2009 paper, with VTK's thresholds 0.05, 0.33 pi, 0.3 pi). */
static void ref_msh(const double rgb[3], double msh[3])
{
    double lab[3];
    ref_to_lab(rgb, lab);
    msh[0] = sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
    msh[1] = msh[0] > 0.001 ? acos(lab[0] / msh[0]) : 0;
    msh[2] = msh[1] > 0.001 ? atan2(lab[2], lab[1]) : 0;
}

static double ref_hue(const double sat[3], double m)
{
    double spin;
    if (sat[0] >= m - 0.1) return sat[2];
    spin = sat[1] * sqrt(m * m - sat[0] * sat[0]) / (sat[0] * sin(sat[1]));
    return sat[2] > -0.3 * PI ? sat[2] + spin : sat[2] - spin;
}

static void ref_diverging(const double c1[3], const double c2[3], double t, double out[3])
{
    double a[3], b[3], m[3], lab[3], dh;
    int k;
    ref_msh(c1, a);
    ref_msh(c2, b);
    dh = fmod(fabs(a[2] - b[2]), 2 * PI);
    if (dh > PI) dh = 2 * PI - dh;
    if (a[1] > 0.05 && b[1] > 0.05 && dh > 0.33 * PI) {
        double w = fmax(88, fmax(a[0], b[0]));
        if (t < 0.5) { b[0] = w; b[1] = 0; b[2] = 0; t *= 2; }
        else { a[0] = w; a[1] = 0; a[2] = 0; t = 2 * t - 1; }
    }
    if (a[1] < 0.05 && b[1] > 0.05) a[2] = ref_hue(b, a[0]);
    else if (b[1] < 0.05 && a[1] > 0.05) b[2] = ref_hue(a, b[0]);
    for (k = 0; k < 3; k++) m[k] = a[k] + t * (b[k] - a[k]);
    lab[0] = m[0] * cos(m[1]);
    lab[1] = m[0] * sin(m[1]) * cos(m[2]);
    lab[2] = m[0] * sin(m[1]) * sin(m[2]);
    ref_from_lab(lab, out);
}

/* HSV by its definition (hue in turns): value the largest channel, saturation the spread over
   it, hue from the sextant of the largest channel; back through chroma C = VS. */
static void ref_to_hsv(const double c[3], double hsv[3])
{
    double mx = fmax(c[0], fmax(c[1], c[2])), mn = fmin(c[0], fmin(c[1], c[2])), d = mx - mn;
    hsv[2] = mx;
    hsv[1] = mx > 0 ? d / mx : 0;
    if (d <= 0) hsv[0] = 0;
    else if (mx == c[0]) hsv[0] = fmod((c[1] - c[2]) / d + 6, 6) / 6;
    else if (mx == c[1]) hsv[0] = ((c[2] - c[0]) / d + 2) / 6;
    else hsv[0] = ((c[0] - c[1]) / d + 4) / 6;
}

static void ref_from_hsv(const double hsv[3], double c[3])
{
    double C = hsv[2] * hsv[1], H = fmod(hsv[0] * 6, 6), X = C * (1 - fabs(fmod(H, 2) - 1));
    double m = hsv[2] - C, r = 0, g = 0, b = 0;
    if (H < 1) { r = C; g = X; }
    else if (H < 2) { r = X; g = C; }
    else if (H < 3) { g = C; b = X; }
    else if (H < 4) { g = X; b = C; }
    else if (H < 5) { r = X; b = C; }
    else { r = C; b = X; }
    c[0] = r + m; c[1] = g + m; c[2] = b + m;
}

/* A preset's curves, already over their final values: colour nodes x r g b, opacity x a m h. */
typedef struct ref_preset {
    int space;                   /* 0 RGB, 1 Lab, 2 Diverging, 3 HSV (no wrap) */
    const double *c, *o;
    int nc, no;
} ref_preset;

static void ref_color(const ref_preset *P, double x, double out[3])
{
    int i = 0, k;
    double t;
    if (x <= P->c[0]) { memcpy(out, P->c + 1, 3 * sizeof(double)); return; }
    if (x >= P->c[4 * (P->nc - 1)]) { memcpy(out, P->c + 4 * (P->nc - 1) + 1, 3 * sizeof(double)); return; }
    while (P->c[4 * (i + 1)] < x) i++;
    t = (x - P->c[4 * i]) / (P->c[4 * i + 4] - P->c[4 * i]);
    if (P->space == 2) {
        ref_diverging(P->c + 4 * i + 1, P->c + 4 * i + 5, t, out);
    } else if (P->space == 3) {
        double h1[3], h2[3], h[3];
        ref_to_hsv(P->c + 4 * i + 1, h1);
        ref_to_hsv(P->c + 4 * i + 5, h2);
        for (k = 0; k < 3; k++) h[k] = h1[k] + t * (h2[k] - h1[k]);
        ref_from_hsv(h, out);
    } else if (P->space == 1) {
        double l1[3], l2[3], l[3];
        ref_to_lab(P->c + 4 * i + 1, l1);
        ref_to_lab(P->c + 4 * i + 5, l2);
        for (k = 0; k < 3; k++) l[k] = l1[k] + t * (l2[k] - l1[k]);
        ref_from_lab(l, out);
    } else {
        for (k = 0; k < 3; k++) out[k] = P->c[4 * i + 1 + k] + t * (P->c[4 * i + 5 + k] - P->c[4 * i + 1 + k]);
    }
}

/* vtkPiecewiseFunction's segment: midpoint bend, then sharpness (the Hermite form written out). */
static double ref_segment(double y1, double y2, double m, double h, double t)
{
    double u, p, H;
    m = fmin(fmax(m, 1e-5), 1 - 1e-5);
    u = t < m ? t / (2 * m) : 0.5 + (t - m) / (2 * (1 - m));
    if (h > 0.99) return u < 0.5 ? y1 : y2;
    if (h < 0.01) return y1 + u * (y2 - y1);
    p = 1 + 10 * h;
    if (u < 0.5) u = pow(2 * u, p) / 2;
    else if (u > 0.5) u = 1 - pow(2 - 2 * u, p) / 2;
    /* Hermite basis with both tangents (1 - h)(y2 - y1): y1 + (y2 - y1) (3u^2 - 2u^3 + (1 - h)(u - u^2)... */
    H = y1 * (1 - 3 * u * u + 2 * u * u * u) + y2 * (3 * u * u - 2 * u * u * u)
        + (1 - h) * (y2 - y1) * (u - 2 * u * u + u * u * u + u * u * u - u * u);
    return fmin(fmax(H, fmin(y1, y2)), fmax(y1, y2));
}

static double ref_alpha(const ref_preset *P, double x)
{
    int i = 0;
    if (x <= P->o[0]) return P->o[1];
    if (x >= P->o[4 * (P->no - 1)]) return P->o[4 * (P->no - 1) + 1];
    while (P->o[4 * (i + 1)] < x) i++;
    return ref_segment(P->o[4 * i + 1], P->o[4 * i + 5], P->o[4 * i + 2], P->o[4 * i + 3],
                       (x - P->o[4 * i]) / (P->o[4 * i + 4] - P->o[4 * i]));
}

static double ref_tau(double a, double unit)
{
    return -log(1 - fmin(a, 1 - 1e-6)) / unit;
}

/* ---- 1. malformed presets ------------------------------------------------------------------ */
static void test_errors(void)
{
    const dvr_result F = DVR_ERROR_FORMAT;
    /* bad JSON, each with its place */
    expect_error("{\"RGBPoints\": [0, 0, 0, 0,]}", F, "trailing comma", "line 1, column 27",
                 "expected a value", NULL);
    expect_error("{\"RGBPoints\" [0, 0, 0, 0]}", F, "missing colon", "line 1, column 14",
                 "expected ':'", NULL);
    expect_error("{\n  \"RGBPoints\": [0, 0, 0, 0]\n  \"Name\": \"x\"}", F, "missing comma",
                 "line 3, column 3", "expected ',' or '}'", NULL);
    expect_error("{\"Name\": \"abc}", F, "unterminated string", "line 1, column 10",
                 "never closed", NULL);
    expect_error("{\"Name\": 'abc'}", F, "single quotes", "line 1, column 10", "expected a value",
                 NULL);
    expect_error("{\"RGBPoints\": [01, 0, 0, 0]}", F, "leading zero", "line 1, column 16",
                 "leading zeros", NULL);
    expect_error("{\"RGBPoints\": [Nan, 0, 0, 0]}", F, "a word that is not NaN", "line 1, column 16",
                 "expected a value", "found 'N'", NULL);
    expect_error("{\"RGBPoints\": [-, 0, 0, 0]}", F, "lone minus", "line 1, column 16",
                 "malformed number", NULL);
    expect_error("{\"RGBPoints\": [0.e1, 0, 0, 0]}", F, "dot without digits", "line 1, column 16",
                 "malformed number", NULL);
    expect_error("{\"Name\": \"a\\qb\"}", F, "bad escape", "line 1, column 12", "bad escape", NULL);
    expect_error("{\"Name\": \"a\tb\"}", F, "control character", "line 1, column 12",
                 "control character", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0]} x", F, "text after the value", "line 1, column 29",
                 "text after the end", NULL);
    expect_error("[{\"RGBPoints\": [0, 0, 0", F, "truncated", "end of the file", NULL);
    expect_error("", F, "empty file", "line 1, column 1", "end of the file", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0], \"RGBPoints\": [1, 1, 1, 1]}", F, "duplicate key",
                 "\"RGBPoints\" appears twice", "column 29", NULL);
    expect_error("42", F, "not an object", "expected a preset", "found a number", NULL);
    expect_error("[]", F, "empty array", "an empty array", NULL);
    expect_error("[7, {\"RGBPoints\": [0, 0, 0, 0]}]", F, "a number in the array",
                 "line 1, column 2", "element 0 of the array is a number", NULL);
    {   /* nesting limit */
        char deep[700];
        memset(deep, '[', 600);
        deep[600] = '\0';
        expect_error(deep, DVR_ERROR_LIMIT, "deep nesting", "nested more than 256", NULL);
    }
    /* the preset's contents */
    expect_error("{\"Name\": \"x\", \"Points\": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}", F, "no RGBPoints",
                 "line 1, column 1", "has no \"RGBPoints\"", NULL);
    expect_error("{\"RGBPoints\": []}", F, "empty RGBPoints", "\"RGBPoints\" is empty", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0, 1, 1, 1]}", F, "RGBPoints of 7", "line 1, column 15",
                 "\"RGBPoints\" has 7 numbers, not a multiple of 4", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1],\n \"Points\": [0, 0, 0.5, 0, 1, 1]}", F,
                 "Points of 6", "line 2, column 12", "\"Points\" has 6 numbers, not a multiple of 4",
                 NULL);
    expect_error("{\"RGBPoints\": \"0 0 0 0\"}", F, "RGBPoints a string",
                 "\"RGBPoints\" must be an array of numbers", "found a string", NULL);
    expect_error("{\"RGBPoints\": [0, 0, \"0\", 0]}", F, "a string in RGBPoints",
                 "\"RGBPoints\"[2] (point 1): expected a number, found a string", "column 22", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0,\n 1, NaN, 1, 1]}", F, "NaN", "line 2, column 5",
                 "\"RGBPoints\"[5] (point 2) is NaN", NULL);
    expect_error("{\"RGBPoints\": [-Infinity, 0, 0, 0]}", F, "-Infinity", "column 16",
                 "\"RGBPoints\"[0] (point 1) is infinite", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0, 1e999, 1, 1, 1]}", F, "1e999", "column 28",
                 "too large", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1],\n\"Points\": [0, NaN, 0.5, 0]}", F,
                 "NaN in Points", "line 2, column 15", "\"Points\"[1] (point 1) is NaN", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1, 0.5, 0, 0, 0]}", F, "decreasing",
                 "column 40", "\"RGBPoints\" point 3: x = 0.5 is below the previous point's 1", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0], \"Points\": [2, 0, 0.5, 0, 1, 1, 0.5, 0]}", F,
                 "decreasing Points", "\"Points\" point 2: x = 1 is below", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 1.5, 0]}", F, "colour above 1", "column 22",
                 "\"RGBPoints\" point 1: g = 1.5 is outside 0..1", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0], \"Points\": [0, 1.25, 0.5, 0]}", F, "opacity above 1",
                 "\"Points\" point 1: opacity = 1.25 is outside 0..1", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0], \"Points\": [0, 1, -0.5, 0]}", F, "midpoint below 0",
                 "\"Points\" point 1: midpoint = -0.5 is outside 0..1", NULL);
    expect_error("{\"RGBPoints\": [0, 0, 0, 0], \"Points\": [0, 1, 0.5, 2]}", F, "sharpness above 1",
                 "\"Points\" point 1: sharpness = 2 is outside 0..1", NULL);
    expect_error("{\"ColorSpace\": \"Wobbly\", \"RGBPoints\": [0, 0, 0, 0]}", F, "unknown colour space",
                 "line 1, column 16", "unknown \"ColorSpace\" 'Wobbly'", "Diverging", "Step", NULL);
    expect_error("{\"ColorSpace\": 3, \"RGBPoints\": [0, 0, 0, 0]}", F, "colour space a number",
                 "\"ColorSpace\" must be a string", NULL);
    expect_error("{\"IndexedColors\": [1, 0, 0, 0, 1, 0]}", DVR_ERROR_UNSUPPORTED, "categorical",
                 "\"IndexedColors\"", NULL);
    expect_error("{\"RGBPoints\": [1, 0, 0, 0, 10, 1, 1, 1], \"UseLogScale\": true}",
                 DVR_ERROR_UNSUPPORTED, "log scale", "\"UseLogScale\"", NULL);
    {   /* a name that is not there: the names there are listed */
        static const char two[] = "[{\"Name\": \"Alpha\", \"RGBPoints\": [0, 0, 0, 0]},\n"
                                  " {\"Name\": \"Beta\", \"RGBPoints\": [0, 1, 1, 1]}]";
        dvr_io_preset_options o;
        dvr_io_preset p;
        dvr_error err;
        memset(&o, 0, sizeof o);
        o.name = "Gamma";
        CHECK(parse(two, &o, &p, &err) == DVR_ERROR_INVALID_ARGUMENT);
        CHECK_MSG(strstr(err.message, "no preset named 'Gamma'") && strstr(err.message, "'Alpha', 'Beta'"),
                  "%s", err.message);
        o.name = "Beta";
        CHECK(parse(two, &o, &p, &err) == DVR_OK);
        CHECK(p.index == 1 && !strcmp(p.name, "Beta") && p.point_count >= 1 && p.points[0].r == 1);
        dvr_io_preset_free(&p);
        o.name = NULL;
        CHECK(parse(two, &o, &p, &err) == DVR_OK);
        CHECK(p.index == 0 && !strcmp(p.name, "Alpha") && p.points[0].r == 0);
        dvr_io_preset_free(&p);
        o.opacity_unit = -1;
        CHECK(parse(two, &o, &p, &err) == DVR_ERROR_INVALID_ARGUMENT);
    }
    {   /* every truncation of a good preset fails cleanly, the whole one parses */
        static const char good[] = "[{\"Name\": \"T\\u00e9st\", \"ColorSpace\": \"Lab\", "
                                   "\"RGBPoints\": [0, 0.1, 0.2, 0.3, 1, 0.9, 0.8, 0.7], "
                                   "\"Points\": [0, 0, 0.5, 0, 1, 0.5, 0.5, 0], \"NanColor\": [1, 1, 0]}]";
        size_t n = strlen(good), k, bad = 0;
        for (k = 0; k < n; k++) {
            dvr_io_preset p;
            dvr_error err;
            if (dvr_io_preset_parse(good, k, "t.json", NULL, &p, &err) != DVR_ERROR_FORMAT
                || p.points || !strstr(err.message, "t.json: line 1, column "))
                bad++;
        }
        CHECK_MSG(bad == 0, "%zu of %zu truncations did not fail as bad JSON", bad, n);
        {
            dvr_io_preset p;
            dvr_error err;
            CHECK(dvr_io_preset_parse(good, n, "t.json", NULL, &p, &err) == DVR_OK);
            CHECK_MSG(!strcmp(p.name, "T\xc3\xa9st"), "the \\u00e9 escape: '%s'", p.name);
            CHECK(!strcmp(p.color_space, "Lab") && p.has_opacity && p.color_count == 2
                  && p.opacity_count == 2);
            dvr_io_preset_free(&p);
        }
    }
}

/* ---- 2. closed forms ------------------------------------------------------------------------ */
static void test_closed_forms(void)
{
    dvr_io_preset p;
    double v[4], U = 0.5;
    int i, worst_ok = 1;
    /* one opacity segment, midpoint 0.5, sharpness 0: a linear in x, tau = -ln(1 - a)/U */
    if (load("{\"RGBPoints\": [0, 0, 0.5, 1, 1, 1, 0.5, 0], \"Points\": [0, 0.1, 0.5, 0, 1, 0.9, 0.5, 0]}",
             U, 0, 0, &p)) {
        for (i = 0; i <= 1000 && worst_ok; i++) {
            double x = (i + 0.37) / 1000.0 * 0.999, a = 0.1 + 0.8 * x, tau = -log(1 - a) / U;
            tf_at(p.points, p.point_count, x, v);
            worst_ok = fabs(v[3] - tau) <= 1e-3 * (tau + 1 / U) && fabs(v[0] - x) < 1e-12
                       && fabs(v[1] - 0.5) < 1e-12 && fabs(v[2] - (1 - x)) < 1e-12;
            if (!worst_ok) fprintf(stderr, "linear opacity at %g: tau %.9g, exact %.9g\n", x, v[3], tau);
        }
        CHECK(worst_ok);
        CHECK_NEAR(p.points[0].tau, -log(0.9) / U, 1e-12);               /* the ends exactly */
        CHECK_NEAR(p.points[p.point_count - 1].tau, -log(0.1) / U, 1e-12);
        CHECK_NEAR(p.opacity_unit, U, 0);
        dvr_io_preset_free(&p);
    }
    /* midpoint 0.25, sharpness 0: a is linear on each side of x = 0.25, where it is (a0 + a1)/2 */
    if (load("{\"RGBPoints\": [0, 1, 1, 1, 1, 1, 1, 1], \"Points\": [0, 0, 0.25, 0, 1, 0.8, 0.5, 0]}",
             1, 0, 0, &p)) {
        tf_at(p.points, p.point_count, 0.25, v);
        CHECK_NEAR(v[3], -log(1 - 0.4), 1e-3 * (-log(0.6) + 1));
        tf_at(p.points, p.point_count, 0.125, v);
        CHECK_NEAR(v[3], -log(1 - 0.2), 1e-3 * (-log(0.8) + 1));
        tf_at(p.points, p.point_count, 0.625, v);
        CHECK_NEAR(v[3], -log(1 - 0.6), 1e-3 * (-log(0.4) + 1));
        dvr_io_preset_free(&p);
    }
    /* sharpness 1: a step at the midpoint (0.3 of the way), exactly: two points at one value */
    if (load("{\"RGBPoints\": [0, 1, 1, 1, 10, 1, 1, 1], \"Points\": [0, 0.2, 0.3, 1, 10, 0.7, 0.5, 0]}",
             1, 0, 0, &p)) {
        size_t k, steps = 0;
        for (k = 0; k + 1 < p.point_count; k++)
            if (p.points[k].value == p.points[k + 1].value && fabs(p.points[k].value - 3) < 1e-12
                && fabs(p.points[k].tau + log(0.8)) < 1e-12 && fabs(p.points[k + 1].tau + log(0.3)) < 1e-12)
                steps++;
        CHECK_MSG(steps == 1, "no exact step at x = 3 (%zu points)", p.point_count);
        tf_at(p.points, p.point_count, 2.999, v);
        CHECK_NEAR(v[3], -log(0.8), 1e-9);
        tf_at(p.points, p.point_count, 3.001, v);
        CHECK_NEAR(v[3], -log(0.3), 1e-9);
        dvr_io_preset_free(&p);
    }
    /* sharpness 0.5, midpoint 0.5: the Hermite curve passes (a0 + a1)/2 half way; a quarter of the way
       the bend gives u = (1/2)^6 / 2 and the value a0 + (a1 - a0)(3u^2 - 2u^3 + (u - u^2)/2) */
    if (load("{\"RGBPoints\": [0, 1, 1, 1, 1, 1, 1, 1], \"Points\": [0, 0.1, 0.5, 0.5, 1, 0.9, 0.5, 0]}",
             1, 0, 0, &p)) {
        double u = pow(0.5, 6) / 2, a = 0.1 + 0.8 * (3 * u * u - 2 * u * u * u + 0.5 * (u - u * u));
        tf_at(p.points, p.point_count, 0.5, v);
        CHECK_NEAR(v[3], -log(1 - 0.5), 1e-3 * (log(2) + 1));
        tf_at(p.points, p.point_count, 0.25, v);
        CHECK_NEAR(v[3], -log(1 - a), 1e-3 * (-log(1 - a) + 1));
        dvr_io_preset_free(&p);
    }
    /* HSV half way from red (hue 0) to blue (hue 2/3): green without HSVWrap, magenta with it */
    if (load("{\"ColorSpace\": \"HSV\", \"RGBPoints\": [0, 1, 0, 0, 1, 0, 0, 1]}", 1, 0, 0, &p)) {
        tf_at(p.points, p.point_count, 0.5, v);
        CHECK_MSG(fabs(v[0]) <= 1e-3 && fabs(v[1] - 1) <= 1e-3 && fabs(v[2]) <= 1e-3,
                  "HSV red-blue half way: %g %g %g, expected 0 1 0", v[0], v[1], v[2]);
        CHECK(!p.hsv_wrap && !strcmp(p.color_space, "HSV"));
        dvr_io_preset_free(&p);
    }
    if (load("{\"ColorSpace\": \"hsv\", \"HSVWrap\": 1, \"RGBPoints\": [0, 1, 0, 0, 1, 0, 0, 1]}", 1, 0, 0, &p)) {
        tf_at(p.points, p.point_count, 0.5, v);
        CHECK_MSG(fabs(v[0] - 1) <= 1e-3 && fabs(v[1]) <= 1e-3 && fabs(v[2] - 1) <= 1e-3,
                  "wrapped HSV red-blue half way: %g %g %g, expected 1 0 1", v[0], v[1], v[2]);
        tf_at(p.points, p.point_count, 0.25, v);   /* hue -1/6 + 1: red-magenta (1, 0, 0.5) */
        CHECK_MSG(fabs(v[0] - 1) <= 1e-3 && fabs(v[1]) <= 1e-3 && fabs(v[2] - 0.5) <= 1e-3,
                  "wrapped HSV a quarter of the way: %g %g %g, expected 1 0 0.5", v[0], v[1], v[2]);
        dvr_io_preset_free(&p);
    }
    /* Lab half way from black to white: L* = 50, a grey of Y = (66/116)^3, sRGB-encoded */
    if (load("{\"ColorSpace\": \"CIELAB\", \"RGBPoints\": [0, 0, 0, 0, 1, 1, 1, 1]}", 1, 0, 0, &p)) {
        double Y = pow(66.0 / 116.0, 3), g = 1.055 * pow(Y, 1 / 2.4) - 0.055;
        tf_at(p.points, p.point_count, 0.5, v);
        CHECK_MSG(fabs(v[0] - g) <= 2e-3 && fabs(v[1] - g) <= 2e-3 && fabs(v[2] - g) <= 2e-3,
                  "Lab black-white half way: %g %g %g, expected %g", v[0], v[1], v[2], g);
        CHECK(fabs(g - 0.4663) < 1e-3);          /* the grey itself, by hand */
        dvr_io_preset_free(&p);
    }
    /* Diverging half way from cool to warm (Moreland's end points): his white of M = 88, L* = 88 */
    if (load("{\"ColorSpace\": \"Diverging\", \"RGBPoints\": [0, 0.230, 0.299, 0.754, 1, 0.706, 0.016, 0.150]}",
             1, 0, 0, &p)) {
        double Y = pow(104.0 / 116.0, 3), g = 1.055 * pow(Y, 1 / 2.4) - 0.055;
        tf_at(p.points, p.point_count, 0.5, v);
        CHECK_MSG(fabs(v[0] - g) <= 2e-3 && fabs(v[1] - g) <= 2e-3 && fabs(v[2] - g) <= 2e-3,
                  "cool-to-warm half way: %g %g %g, expected the grey %g", v[0], v[1], v[2], g);
        CHECK(fabs(g - 0.8654) < 1e-3);          /* ParaView's own preset has 0.865 there */
        dvr_io_preset_free(&p);
    }
    /* Step: x in (x[i-1], x[i]] has colour i */
    if (load("{\"ColorSpace\": \"Step\", \"RGBPoints\": [0, 1, 0, 0, 1, 0, 1, 0, 2, 0, 0, 1]}", 1, 0, 0, &p)) {
        double a[4], b[4], c[4], d[4];
        tf_at(p.points, p.point_count, -0.5, a);
        tf_at(p.points, p.point_count, 0.5, b);
        tf_at(p.points, p.point_count, 1.5, c);
        tf_at(p.points, p.point_count, 2.5, d);
        CHECK(a[0] == 1 && a[1] == 0 && b[1] == 1 && b[0] == 0 && c[2] == 1 && c[1] == 0 && d[2] == 1);
        dvr_io_preset_free(&p);
    }
    /* no Points: opacity 0 .. 1 over the colours' span; 1 is clamped to 1 - 1e-6 */
    if (load("{\"RGBPoints\": [0, 1, 1, 1, 4, 1, 1, 1]}", 2, 0, 0, &p)) {
        tf_at(p.points, p.point_count, 2, v);
        CHECK_NEAR(v[3], log(2) / 2, 1e-3 * (log(2) / 2 + 0.5));
        CHECK(!p.has_opacity);
        CHECK_NEAR(p.points[p.point_count - 1].tau, -log(1e-6) / 2, 1e-9);
        CHECK(isfinite(p.points[p.point_count - 1].tau));
        dvr_io_preset_free(&p);
    }
    /* rescaling: each array from its own span onto the range */
    if (load("{\"RGBPoints\": [-1, 0, 0, 0, 1, 1, 1, 1], \"Points\": [0, 0, 0.5, 0, 0.5, 0.5, 0.5, 0]}",
             1, 10, 20, &p)) {
        CHECK(p.points[0].value == 10 && p.points[p.point_count - 1].value == 20);
        tf_at(p.points, p.point_count, 15, v);
        CHECK_NEAR(v[0], 0.5, 1e-12);                 /* colour half way */
        CHECK_NEAR(v[3], -log(1 - 0.25), 1e-3 * 1.3);  /* opacity half way: 0.25 */
        dvr_io_preset_free(&p);
    }
    /* ParaView's default unit: the diagonal over the cube root of the cells */
    {
        dvr_scene_info in;
        memset(&in, 0, sizeof in);
        in.bounds[3] = 1; in.bounds[4] = 2; in.bounds[5] = 2;   /* diagonal 3 */
        in.cell_count = 1000;
        CHECK_NEAR(dvr_io_preset_unit(&in), 0.3, 1e-12);
        in.cell_count = 0;
        CHECK_NEAR(dvr_io_preset_unit(&in), 3, 1e-12);
        in.bounds[0] = 2;                                        /* xmin > xmax: no bounds */
        CHECK(dvr_io_preset_unit(&in) == 1);
        CHECK(dvr_io_preset_unit(NULL) == 1);
    }
}

/* ---- 3. the stated bound, on 20000 values, against the second implementation ----------------- */
static const char cool_warm[] =
    "[{\"Name\": \"Cool to Warm\", \"ColorSpace\": \"Diverging\",\n"
    "  \"RGBPoints\": [-1, 0.230, 0.299, 0.754, 0.2, 0.865, 0.865, 0.865, 1, 0.706, 0.016, 0.150],\n"
    "  \"Points\": [-1, 0, 0.5, 0, -0.2, 0.05, 0.3, 0.4, 0.4, 0.6, 0.7, 0.8, 1, 0.95, 0.5, 0]}]";
static const double cool_warm_c[] = { -1, 0.230, 0.299, 0.754, 0.2, 0.865, 0.865, 0.865,
                                      1, 0.706, 0.016, 0.150 };
static const double cool_warm_o[] = { -1, 0, 0.5, 0, -0.2, 0.05, 0.3, 0.4, 0.4, 0.6, 0.7, 0.8,
                                      1, 0.95, 0.5, 0 };
static const char lab_ramp[] =
    "{\"Name\": \"Lab ramp\", \"ColorSpace\": \"Lab\",\n"
    "  \"RGBPoints\": [0, 0.05, 0.05, 0.4, 0.5, 0.1, 0.8, 0.3, 1, 1, 0.9, 0.1],\n"
    "  \"Points\": [0, 0, 0.5, 0, 0.35, 0.1, 0.6, 0.2, 0.7, 0.5, 0.4, 0.6, 1, 0.8, 0.5, 0]}";
static const double lab_ramp_c[] = { 0, 0.05, 0.05, 0.4, 0.5, 0.1, 0.8, 0.3, 1, 1, 0.9, 0.1 };
static const double lab_ramp_o[] = { 0, 0, 0.5, 0, 0.35, 0.1, 0.6, 0.2, 0.7, 0.5, 0.4, 0.6,
                                     1, 0.8, 0.5, 0 };
static const char hsv_rainbow[] =
    "{\"Name\": \"HSV rainbow\", \"ColorSpace\": \"HSV\",\n"
    "  \"RGBPoints\": [-1, 0, 0, 1, 0.5, 0.2, 0.9, 0.4, 1, 1, 0, 0],\n"
    "  \"Points\": [-1, 0.02, 0.5, 0, 1, 0.98, 0.2, 0.9]}";
static const double hsv_rainbow_c[] = { -1, 0, 0, 1, 0.5, 0.2, 0.9, 0.4, 1, 1, 0, 0 };
static const double hsv_rainbow_o[] = { -1, 0.02, 0.5, 0, 1, 0.98, 0.2, 0.9 };

/* src mapped from its own span onto [lo, hi], as ParaView rescales. */
static void rescale(const double *src, int n, double lo, double hi, double *dst)
{
    int i;
    for (i = 0; i < n; i++) {
        memcpy(dst + 4 * i, src + 4 * i, 4 * sizeof(double));
        dst[4 * i] = lo + (src[4 * i] - src[0]) / (src[4 * (n - 1)] - src[0]) * (hi - lo);
    }
}

static void test_bound(const char *json, const double *c, int nc, const double *o, int no, int space,
                       double tol)
{
    dvr_io_preset p;
    dvr_io_preset_options opt;
    dvr_error err;
    double cc[16], oo[16], worst_c = 0, worst_t = 0, U = 0.05, lo = 3, hi = 7;
    ref_preset R;
    int i;
    memset(&opt, 0, sizeof opt);
    opt.opacity_unit = U;
    opt.range[0] = lo;
    opt.range[1] = hi;
    opt.tolerance = tol;
    if (!json || parse(json, &opt, &p, &err) != DVR_OK) {
        CHECK_MSG(0, "%s", err.message);
        return;
    }
    rescale(c, nc, lo, hi, cc);
    rescale(o, no, lo, hi, oo);
    R.space = space; R.c = cc; R.nc = nc; R.o = oo; R.no = no;
    for (i = 0; i < 20000; i++) {
        double x = lo - 0.1 + (hi - lo + 0.2) * (i + 0.5) / 20000, v[4], rgb[3], tau;
        int k;
        tf_at(p.points, p.point_count, x, v);
        ref_color(&R, x, rgb);
        tau = ref_tau(ref_alpha(&R, x), U);
        for (k = 0; k < 3; k++) worst_c = fmax(worst_c, fabs(v[k] - rgb[k]));
        worst_t = fmax(worst_t, fabs(v[3] - tau) / (tau + 1 / U));
    }
    CHECK_MSG(worst_c <= tol && worst_t <= tol, "%s at tolerance %g: colour off by %.3g, tau by %.3g "
              "of (tau + 1/U), %zu points", p.name, tol, worst_c, worst_t, p.point_count);
    fprintf(stderr, "test_presets: %s at tolerance %g: %zu points, colour within %.2g, tau within "
            "%.2g (tau + 1/U)\n", p.name, tol, p.point_count, worst_c, worst_t);
    dvr_io_preset_free(&p);
}

/* ---- 4. renders: the preset against 512 samples of the formulas ---------------------------- */
/* The text transfer function of 512 values over [lo, hi], from the second implementation. */
static size_t sampled_tf(const ref_preset *R, double lo, double hi, double U, dvr_tf_point **out)
{
    char *text = (char *)malloc(512 * 160), *w = text;
    size_t count = 0;
    dvr_error err;
    int i;
    *out = NULL;
    if (!text) return 0;
    for (i = 0; i < 512; i++) {
        double x = lo + (hi - lo) * i / 511.0, rgb[3];
        ref_color(R, x, rgb);
        w += sprintf(w, "%.17g %.17g %.17g %.17g %.17g\n", x, rgb[0], rgb[1], rgb[2],
                     ref_tau(ref_alpha(R, x), U));
    }
    *out = (dvr_tf_point *)calloc(512, sizeof **out);
    if (!*out || dvr_tf_parse(text, (size_t)(w - text), *out, 512, &count, &err) != DVR_OK) {
        fprintf(stderr, "sampled tf: %s\n", err.message);
        count = 0;
    }
    free(text);
    return count;
}

static float *render(const dvr_scene *s, const dvr_tf_point *tf, size_t n, int W, int H)
{
    float *rgba = (float *)calloc((size_t)W * H * 4, sizeof(float));
    dvr_render_desc rd;
    dvr_image im;
    dvr_error err;
    memset(&rd, 0, sizeof rd);
    rd.view.scale = 1.0;
    rd.view.rotate[0] = 30;
    rd.view.rotate[1] = -40;
    rd.tf.points = tf;
    rd.tf.point_count = n;
    im.width = W;
    im.height = H;
    im.rgba = rgba;
    if (!rgba || dvr_render(s, &rd, &im, NULL, &err) != DVR_OK) {
        fprintf(stderr, "render: %s\n", err.message);
        free(rgba);
        return NULL;
    }
    return rgba;
}

/* Renders s with the preset (over the scene's range, ParaView's default unit) and with the 512
   samples; the mean absolute difference of all RGBA values. Negative: it could not run. */
static double preset_vs_samples(const dvr_scene *s, const char *json, const double *c, int nc,
                                const double *o, int no, int space, double unit_scale,
                                const char *what)
{
    dvr_scene_info in;
    dvr_io_preset p;
    dvr_io_preset_options opt;
    dvr_error err;
    dvr_tf_point *ref = NULL;
    double cc[16], oo[16], sum = 0, U;
    ref_preset R;
    size_t nref, i, n = 96 * 96 * 4;
    float *a, *b;
    dvr_scene_get_info(s, &in);
    U = dvr_io_preset_unit(&in) * unit_scale;
    memset(&opt, 0, sizeof opt);
    opt.opacity_unit = U;
    opt.range[0] = in.scalar_range[0];
    opt.range[1] = in.scalar_range[1];
    if (parse(json, &opt, &p, &err) != DVR_OK) {
        fprintf(stderr, "%s: %s\n", what, err.message);
        return -1;
    }
    rescale(c, nc, in.scalar_range[0], in.scalar_range[1], cc);
    rescale(o, no, in.scalar_range[0], in.scalar_range[1], oo);
    R.space = space; R.c = cc; R.nc = nc; R.o = oo; R.no = no;
    nref = sampled_tf(&R, in.scalar_range[0], in.scalar_range[1], U, &ref);
    a = render(s, p.points, p.point_count, 96, 96);
    b = nref == 512 ? render(s, ref, nref, 96, 96) : NULL;
    if (!a || !b) {
        free(a); free(b); free(ref);
        dvr_io_preset_free(&p);
        return -1;
    }
    for (i = 0; i < n; i++) sum += fabs((double)a[i] - b[i]);
    {
        double cover = 0;
        for (i = 3; i < n; i += 4) cover += a[i];
        fprintf(stderr, "test_presets: %s: %zu preset points against 512 samples, unit %.4g: mean "
                "|difference| %.3g (mean alpha %.3f)\n", what, p.point_count, U, sum / n, cover / (n / 4));
    }
    free(a); free(b); free(ref);
    dvr_io_preset_free(&p);
    return sum / n;
}

static void test_render_generated(void)
{
    enum { N = 20 };
    static double ax[N], sc[N * N * N];
    dvr_grid g;
    dvr_scene_desc d;
    dvr_scene *s = NULL;
    dvr_error err;
    int i, j, k;
    double m;
    for (i = 0; i < N; i++) ax[i] = -1 + 2.0 * i / (N - 1);
    for (k = 0; k < N; k++)
        for (j = 0; j < N; j++)
            for (i = 0; i < N; i++)
                sc[i + N * (j + N * k)] = exp(-2 * (ax[i] * ax[i] + ax[j] * ax[j] + ax[k] * ax[k]))
                                          + 0.2 * sin(3 * ax[i] + 2 * ax[k]);
    memset(&g, 0, sizeof g);
    g.kind = DVR_GRID_RECTILINEAR;
    g.type = DVR_TYPE_FLOAT64;
    g.ni = g.nj = g.nk = N;
    g.x = g.y = g.z = ax;
    g.scalar = sc;
    memset(&d, 0, sizeof d);
    d.grids = &g;
    d.grid_count = 1;
    if (dvr_scene_create(&d, &s, &err) != DVR_OK) {
        CHECK_MSG(0, "scene: %s", err.message);
        return;
    }
    m = preset_vs_samples(s, lab_ramp, lab_ramp_c, 3, lab_ramp_o, 4, 1, 1, "generated scene, Lab ramp");
    CHECK_MSG(m >= 0 && m <= 2e-3, "generated scene, Lab: mean |difference| %.3g > 2e-3", m);
    m = preset_vs_samples(s, cool_warm, cool_warm_c, 3, cool_warm_o, 4, 2, 1, "generated scene, Cool to Warm");
    CHECK_MSG(m >= 0 && m <= 2e-3, "generated scene, Diverging: mean |difference| %.3g > 2e-3", m);
    dvr_scene_destroy(s);
}

#define N_BLUNTFIN_CHECKS 3
static void test_render_bluntfin(void)
{
    char px[512], pq[512];
    dvr_plot3d *xyz = NULL, *q = NULL;
    dvr_grid g;
    dvr_scene_desc d;
    dvr_scene *s = NULL;
    dvr_error err;
    float *rho = NULL;
    FILE *f;
    double m;
    int start = test_checks();
    snprintf(px, sizeof px, "%s/bluntfin/bluntfinxyz.bin", test_data_dir());
    snprintf(pq, sizeof pq, "%s/bluntfin/bluntfinq.bin", test_data_dir());
    if (!(f = fopen(px, "rb"))) {
        SKIP(N_BLUNTFIN_CHECKS, "../shared/data is absent (set DVR_DATA): no blunt-fin preset render");
        return;
    }
    fclose(f);
    if (dvr_plot3d_read(px, DVR_PLOT3D_XYZ, NULL, &xyz, &err) == DVR_OK
        && dvr_plot3d_read(pq, DVR_PLOT3D_Q, NULL, &q, &err) == DVR_OK
        && (rho = (float *)malloc(xyz->blocks[0].point_count * sizeof(float)))
        && dvr_plot3d_derive(q, 0, DVR_P3D_DENSITY, 0, DVR_TYPE_FLOAT32, rho, &err) == DVR_OK
        && dvr_plot3d_grid(xyz, 0, rho, DVR_TYPE_FLOAT32, &g, &err) == DVR_OK) {
        memset(&d, 0, sizeof d);
        d.grids = &g;
        d.grid_count = 1;
        if (dvr_scene_create(&d, &s, &err) != DVR_OK) s = NULL;
    }
    if (!s) {
        CHECK_MSG(0, "the blunt fin: %s", err.message);
    } else {
        m = preset_vs_samples(s, cool_warm, cool_warm_c, 3, cool_warm_o, 4, 2, 1, "blunt fin, Cool to Warm");
        CHECK_MSG(m >= 0 && m <= 2e-3, "blunt fin: mean |difference| %.3g > 2e-3", m);
        m = preset_vs_samples(s, cool_warm, cool_warm_c, 3, cool_warm_o, 4, 2, 0.125,
                              "blunt fin, Cool to Warm, unit / 8");
        CHECK_MSG(m >= 0 && m <= 2e-3, "blunt fin: mean |difference| %.3g > 2e-3", m);
        dvr_scene_destroy(s);
    }
    free(rho);
    dvr_plot3d_free(xyz);
    dvr_plot3d_free(q);
    CHECKS_RAN(start, N_BLUNTFIN_CHECKS, "the blunt-fin preset render");
}

int main(void)
{
    test_errors();
    test_closed_forms();
    test_bound(cool_warm, cool_warm_c, 3, cool_warm_o, 4, 2, 1e-3);
    test_bound(cool_warm, cool_warm_c, 3, cool_warm_o, 4, 2, 1e-4);
    test_bound(lab_ramp, lab_ramp_c, 3, lab_ramp_o, 4, 1, 1e-3);
    test_bound(hsv_rainbow, hsv_rainbow_c, 3, hsv_rainbow_o, 2, 3, 1e-3);
    test_render_generated();
    test_render_bluntfin();
    return test_summary();
}
