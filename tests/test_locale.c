/* test_locale.c - numbers in text files read the same whatever LC_NUMERIC says.

   A host program (a GUI, many European codes) may set a locale whose
   decimal point is a comma; strtod then reads "0.25" as 0. dvr_tf_parse and
   every reader of text in tools/dvr_io.h (ASCII Plot3D grid, solution and
   function files; VTK ASCII; tet OFF; OFF; UGRID) must give exactly the
   values they give in the C locale. The test reads each once in the C
   locale, then sets a comma-decimal LC_NUMERIC, checks that strtod itself
   now misreads "0.25" (so the locale is really in force), and reads each
   again: every value must be bit for bit the same.

   The locale: the first installed one of a list (de_DE.UTF-8, fr_FR.UTF-8,
   ...). When none is, the test builds de_DE.UTF-8 with
   `localedef -i de_DE -f UTF-8 DIR/de_DE.UTF-8` into a temporary DIR (Debian:
   localedef is in libc-bin, the de_DE source and the UTF-8 charmap in the
   locales package) and runs itself again with LOCPATH=DIR, since glibc
   reads LOCPATH when the program first sets a locale. If that fails too,
   the test fails and says what to install: it does not skip. */
#define DVR_IMPLEMENTATION
#include "../dvr.h"
#include "../tools/dvr_io.h"
#include "test.h"

#include <locale.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

/* ---- the inputs: every number with a decimal point -------------------------- */
static const char tf_text[] =
    "# value r g b tau\n"
    "0.125 0.1 0.2 0.9 0.0\n"
    "0.25, 0.5, 0.5, 0.5, 1.5\n"
    "2.5e0 1.0 0.9 0.1 1.5e-1\n";

/* 2 x 2 x 2 points: Fortran D exponents, a bare exponent sign (1.0-1), a
   repeat count (2*0.5), a comma between numbers */
static const char p3d_xyz[] =
    "2 2 2\n"
    "0.0 1.5 0.0 1.5 0.0 1.5 0.0 1.5\n"
    "0.0 0.0 1.25 1.25, 0.0 0.0 1.25 1.25\n"
    "0.0 0.0 0.0 0.0 2.5D-1 2.5d-1 1.0-1 2.5E-01\n";
static const char p3d_q[] =
    "2 2 2\n"
    "0.5 1.25 1000.5 0.0\n"
    "1.0 1.125 0.875 1.0 1.25 0.75 1.0 1.0\n"
    "0.25 0.25 0.125 0.5 0.5 0.375 2*0.5\n"
    "0.0 0.0 0.125 0.125 0.0 0.0 0.125 0.125\n"
    "0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0\n"
    "2.5 2.75 2.25 2.5 2.625 2.375 2.5 2.5\n";
static const char p3d_f[] =
    "2 2 2 1\n"
    "0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8\n";

static const char vtk_ugrid[] =
    "# vtk DataFile Version 3.0\n"
    "a tetrahedron\n"
    "ASCII\n"
    "DATASET UNSTRUCTURED_GRID\n"
    "POINTS 4 double\n"
    "0.5 0.25 0.125  1.5 0.25 0.125  0.5 1.75 0.125  0.5 0.25 2.5e-1\n"
    "CELLS 1 5\n"
    "4 0 1 2 3\n"
    "CELL_TYPES 1\n"
    "10\n"
    "POINT_DATA 4\n"
    "SCALARS s double 1\n"
    "LOOKUP_TABLE default\n"
    "0.25 -1.5 inf 3.0E-2\n";
static const char vtk_points[] =
    "# vtk DataFile Version 2.0\n"
    "structured points\n"
    "ASCII\n"
    "DATASET STRUCTURED_POINTS\n"
    "DIMENSIONS 2 2 2\n"
    "ORIGIN 1.5 -0.25 0.125\n"
    "SPACING 0.5 0.25 2.5\n"
    "POINT_DATA 8\n"
    "SCALARS s float\n"
    "LOOKUP_TABLE default\n"
    "0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8\n";
static const char tet_off[] =
    "4 1\n"
    "0.0 0.0 0.0 0.25\n"
    "1.5 0 0 0.5\n"
    "0 1.25 0 0.75\n"
    "0 0 2.5e-1 1.0\n"
    "0 1 2 3\n";
static const char off[] =
    "OFF\n"
    "3 1 0\n"
    "0.5 0.25 0.125\n"
    "1.5 0.25 0.125\n"
    "0.5 1.75 0.125\n"
    "3 0 1 2\n";
static const char ugrid[] =
    "4 0 0 1 0 0 0\n"
    "0.5 0.25 0.125\n"
    "1.5 0.25 0.125\n"
    "0.5 1.75 0.125\n"
    "0.5 0.25 2.5\n"
    "1 2 3 4\n";

/* ---- everything read, as one list of doubles ------------------------------------ */
#define SNAP_MAX 1024

typedef struct snapshot {
    double v[SNAP_MAX];
    size_t n;
    int failures;                /* parses that failed (their messages printed) */
} snapshot;

static void snap_put(snapshot *s, double x)
{
    if (s->n < SNAP_MAX) s->v[s->n] = x;
    s->n++;
}

static void snap_array(snapshot *s, const void *a, dvr_type t, size_t n)
{
    size_t i;
    for (i = 0; a && i < n; i++) snap_put(s, dvr__read_real(a, t, i));
}

static void snap_failed(snapshot *s, const char *what, const char *locale, const dvr_error *e)
{
    s->failures++;
    fprintf(stderr, "  %s in the %s locale: %s\n", what, locale, e->message);
}

static void snap_tf(snapshot *s, const char *locale)
{
    dvr_tf_point p[8];
    size_t n = 0, i;
    dvr_error e;
    if (dvr_tf_parse(tf_text, sizeof tf_text - 1, p, 8, &n, &e) != DVR_OK) {
        snap_failed(s, "dvr_tf_parse", locale, &e);
        return;
    }
    for (i = 0; i < n; i++) {
        snap_put(s, p[i].value);
        snap_put(s, p[i].r);
        snap_put(s, p[i].g);
        snap_put(s, p[i].b);
        snap_put(s, p[i].tau);
    }
}

static void snap_plot3d(snapshot *s, const char *text, size_t size, dvr_plot3d_kind kind,
                        const char *what, const char *locale)
{
    dvr_plot3d *p = NULL;
    dvr_error e;
    int b;
    if (dvr_plot3d_parse(text, size, kind, NULL, &p, &e) != DVR_OK) {
        snap_failed(s, what, locale, &e);
        return;
    }
    for (b = 0; b < p->block_count; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        snap_array(s, k->x, k->type, k->point_count);
        snap_array(s, k->y, k->type, k->point_count);
        snap_array(s, k->z, k->type, k->point_count);
        snap_array(s, k->q, k->type, k->point_count * (size_t)k->nq);
        snap_array(s, k->f, k->type, k->point_count * (size_t)k->nvar);
        snap_put(s, k->fsmach);
        snap_put(s, k->alpha);
        snap_put(s, k->re);
        snap_put(s, k->time);
    }
    dvr_plot3d_free(p);
}

static void snap_mesh(snapshot *s, const char *text, dvr_io_format format, const char *what,
                      const char *locale)
{
    dvr_io_options o;
    dvr_io_mesh m;
    dvr_error e;
    size_t n;
    memset(&o, 0, sizeof o);
    o.ugrid_scalar = DVR_IO_UGRID_DISTANCE;   /* a square root of decimals, too */
    if (dvr_io_parse(text, strlen(text), what, format, &o, &m, &e) != DVR_OK) {
        snap_failed(s, what, locale, &e);
        return;
    }
    if (m.grid.kind == DVR_GRID_RECTILINEAR) {
        snap_array(s, m.x, m.grid.type, (size_t)m.grid.ni);
        snap_array(s, m.y, m.grid.type, (size_t)m.grid.nj);
        snap_array(s, m.z, m.grid.type, (size_t)m.grid.nk);
        n = (size_t)m.grid.ni * (size_t)m.grid.nj * (size_t)m.grid.nk;
    } else {
        n = m.grid.point_count;
        snap_array(s, m.x, m.grid.type, n);
        snap_array(s, m.y, m.grid.type, n);
        snap_array(s, m.z, m.grid.type, n);
    }
    snap_array(s, m.scalar, m.grid.type, n);
    dvr_io_mesh_free(&m);
}

static void snapshot_all(snapshot *s, const char *locale)
{
    memset(s, 0, sizeof *s);
    snap_tf(s, locale);
    snap_plot3d(s, p3d_xyz, sizeof p3d_xyz - 1, DVR_PLOT3D_XYZ, "ASCII Plot3D grid", locale);
    snap_plot3d(s, p3d_q, sizeof p3d_q - 1, DVR_PLOT3D_Q, "ASCII Plot3D solution", locale);
    snap_plot3d(s, p3d_f, sizeof p3d_f - 1, DVR_PLOT3D_FUNCTION, "ASCII Plot3D function",
                locale);
    snap_mesh(s, vtk_ugrid, DVR_IO_FORMAT_VTK, "VTK ASCII UNSTRUCTURED_GRID", locale);
    snap_mesh(s, vtk_points, DVR_IO_FORMAT_VTK, "VTK ASCII STRUCTURED_POINTS", locale);
    snap_mesh(s, tet_off, DVR_IO_FORMAT_TET_OFF, "tet OFF", locale);
    snap_mesh(s, off, DVR_IO_FORMAT_OFF, "OFF", locale);
    snap_mesh(s, ugrid, DVR_IO_FORMAT_UGRID, "UGRID", locale);
}

/* ---- a comma-decimal locale ----------------------------------------------------- */
static const char *const comma_locales[] = {
    "de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8", "es_ES.UTF-8", "it_IT.UTF-8",
    "nl_NL.UTF-8", "pt_BR.UTF-8", "ru_RU.UTF-8", "de_DE", "fr_FR"
};

/* Sets the first comma-decimal LC_NUMERIC that is installed; its name, or NULL. */
static const char *set_comma_locale(void)
{
    size_t i;
    for (i = 0; i < sizeof comma_locales / sizeof comma_locales[0]; i++) {
        const char *got = setlocale(LC_NUMERIC, comma_locales[i]);
        if (got && !strcmp(localeconv()->decimal_point, ",")) return comma_locales[i];
    }
    setlocale(LC_NUMERIC, "C");
    return NULL;
}

#define BUILT_ENV "DVR_TEST_LOCALE_BUILT"   /* set in the run with a locale built by localedef */

/* Builds de_DE.UTF-8 into a new temporary directory and runs this program
   again with LOCPATH pointing there. Returns only when that cannot be done,
   with the reason in why. */
static void build_locale_and_rerun(char **argv, char *why, size_t cap)
{
    char dir[256], cmd[700];
    const char *tmp = getenv("TMPDIR") && *getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
    int rc;
    snprintf(dir, sizeof dir, "%s/dvr_locale.XXXXXX", tmp);
    if (!mkdtemp(dir)) {
        snprintf(why, cap, "no temporary directory in %s for localedef", tmp);
        return;
    }
    snprintf(cmd, sizeof cmd, "localedef -i de_DE -f UTF-8 '%s/de_DE.UTF-8' >'%s/log' 2>&1",
             dir, dir);
    rc = system(cmd);
    if (rc != 0) {
        char log[300] = "";
        FILE *fp;
        snprintf(cmd, sizeof cmd, "%s/log", dir);
        if ((fp = fopen(cmd, "r")) != NULL) {
            size_t got = fread(log, 1, sizeof log - 1, fp);
            log[got] = '\0';
            fclose(fp);
        }
        for (char *c = log; *c; c++)
            if (*c == '\n') *c = ' ';
        snprintf(why, cap, "`localedef -i de_DE -f UTF-8 %s/de_DE.UTF-8` failed (exit status "
                 "%d: %.200s)", dir, WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, log);
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
        if (system(cmd) != 0) fprintf(stderr, "test_locale: cannot remove %s\n", dir);
        return;
    }
    setenv("LOCPATH", dir, 1);
    setenv(BUILT_ENV, dir, 1);
    fflush(stdout);
    fflush(stderr);
    execv(argv[0], argv);
    snprintf(why, cap, "cannot run %s again with LOCPATH=%s", argv[0], dir);
}

int main(int argc, char **argv)
{
    static snapshot in_c, in_comma;
    const char *built = getenv(BUILT_ENV), *name;
    char why[600] = "";
    double wrong;
    size_t i, differ = 0, first = 0;
    (void)argc;

    /* 1. A comma-decimal LC_NUMERIC: installed, or built and this program
       run again (before it has printed anything). */
    name = set_comma_locale();
    if (!name && !built) build_locale_and_rerun(argv, why, sizeof why);
    if (!name) {
        CHECK_MSG(0, "no comma-decimal locale: setlocale(LC_NUMERIC, ...) refused de_DE.UTF-8, "
                  "fr_FR.UTF-8 and the others%s%s%s; install Debian's locales package "
                  "(localedef's de_DE source and UTF-8 charmap) or locales-all",
                  why[0] ? ", and " : "", why, built ? " (even with LOCPATH set to the one "
                  "localedef built)" : "");
        return test_summary();
    }
    printf("LC_NUMERIC %s%s%s: decimal point '%s'\n", name, built ? ", built by localedef in "
           : "", built ? built : "", localeconv()->decimal_point);

    /* 2. Every reader in the C locale. */
    setlocale(LC_NUMERIC, "C");
    snapshot_all(&in_c, "C");
    CHECK_MSG(in_c.failures == 0, "%d parses failed in the C locale", in_c.failures);
    CHECK_MSG(in_c.n > 100 && in_c.n <= SNAP_MAX, "%zu values read", in_c.n);
    CHECK(in_c.n > 0 && in_c.v[5] == 0.25);    /* the tf's second point: 0.25 */

    /* 3. The comma locale is in force: strtod itself misreads "0.25". */
    CHECK(setlocale(LC_NUMERIC, name) != NULL && !strcmp(localeconv()->decimal_point, ","));
    wrong = strtod("0.25", NULL);
    CHECK_MSG(wrong != 0.25, "strtod(\"0.25\") is still 0.25 under %s", name);

    /* 4. dvr_parse_number itself, on the forms the readers hand it. */
    {
        static const char *const texts[] = { "0.25", "-1.5e-3", "+.5", "2.", "1e300",
                                             "123456789.000000001", "0.1" };
        static const double values[] = { 0.25, -1.5e-3, 0.5, 2.0, 1e300, 123456789.000000001,
                                         0.1 };
        for (i = 0; i < sizeof texts / sizeof texts[0]; i++) {
            const char *end;
            double v = dvr_parse_number(texts[i], &end);
            CHECK_MSG(v == values[i] && *end == '\0', "dvr_parse_number(\"%s\") = %a under "
                      "%s", texts[i], v, name);
        }
    }
    {   /* the sign of a zero is the text's own, whatever was parsed before it */
        static const char *const zeros[] = { "0", "-0", "0.000", "-0.0e5", "+0", "00.0" };
        static const int negative[] = { 0, 1, 0, 1, 0, 0 };
        int wrong_sign = 0;
        for (i = 0; i < sizeof zeros / sizeof zeros[0]; i++)
            for (int before = 0; before < 2; before++) {
                (void)dvr_parse_number(before ? "-7.5" : "7.5", NULL);
                double z = dvr_parse_number(zeros[i], NULL);
                if (z != 0 || (signbit(z) != 0) != negative[i]) {
                    wrong_sign++;
                    fprintf(stderr, "dvr_parse_number(\"%s\") = %g after \"%s\"\n", zeros[i], z,
                            before ? "-7.5" : "7.5");
                }
            }
        CHECK_MSG(wrong_sign == 0, "%d zeros parsed with the wrong sign", wrong_sign);
    }

    /* 5. Every reader again: the same values, bit for bit (the messages
       printed in the C locale again, so that they show decimal points). */
    snapshot_all(&in_comma, name);
    setlocale(LC_NUMERIC, "C");
    for (i = 0; i < in_c.n && i < in_comma.n && i < SNAP_MAX; i++)
        if (memcmp(&in_c.v[i], &in_comma.v[i], sizeof(double)) != 0 && differ++ == 0) first = i;
    CHECK_MSG(in_comma.failures == 0, "%d parses failed under %s (messages above)",
              in_comma.failures, name);
    CHECK_MSG(in_comma.n == in_c.n, "%zu values read under %s, %zu in the C locale",
              in_comma.n, name, in_c.n);
    CHECK_MSG(differ == 0, "%zu values differ under %s; the first, number %zu: %.17g, in the C "
              "locale %.17g", differ, name, first, in_comma.v[first], in_c.v[first]);
    if (built) {
        char cmd[400];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", built);
        if (system(cmd) != 0) fprintf(stderr, "test_locale: cannot remove %s\n", built);
    }
    return test_summary();
}
