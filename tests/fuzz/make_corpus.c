/* make_corpus.c - writes the seed files of tests/fuzz/corpus/ with the project's own writers:
   Plot3D files in every variant by tests/p3d_write.h; VTK legacy (every dataset, ASCII and
   BINARY, the old and the 5.x cell layouts), tet OFF, OFF and UGRID by the generators of
   tests/test_readers.c (included here, its main renamed); transfer functions in dvr --tf-out's
   format from dvr_tf_colormap and the demo scene's; command lines from the README's examples.
   Also inputs just past each bound (a mesh index one past the last point, bad option values) and
   numbers dvr_parse_number must read as strtod does. Every file is small (a few KB at most). The
   corpus holds besides these the inputs of fuzzing runs that add coverage (libFuzzer's
   -merge=1 -use_counters=0 into tests/fuzz/corpus/NAME), which are all the scene harness's
   seeds, and every input that ever crashed; make corpus rewrites only the seed-* files.

       make corpus        (build/make_corpus tests/fuzz/corpus) */
#define main test_readers_main
#include "../test_readers.c"
#undef main
#include "../p3d_write.h"
#include "../../tools/demo_scene.h"

#include <sys/stat.h>

static const char *corpus_root;
static int corpus_files, corpus_failed;

static void corpus_save(const char *harness, const char *name, const void *prefix, size_t np,
                        const void *data, size_t n)
{
    char path[512];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", corpus_root, harness);
    mkdir(path, 0777);
    snprintf(path, sizeof path, "%s/%s/seed-%s", corpus_root, harness, name);
    if (!(f = fopen(path, "wb")) || fwrite(prefix, 1, np, f) != np || fwrite(data, 1, n, f) != n) {
        fprintf(stderr, "make_corpus: cannot write %s\n", path);
        corpus_failed = 1;
    }
    if (f && fclose(f) != 0) corpus_failed = 1;
    corpus_files++;
}

/* ---- Plot3D: a 3 x 2 x 2 block and a 2 x 2 x 2 one -------------------------------------- */
static void corpus_plot3d(void)
{
    static double x[12], y[12], z[12], q[5 * 12], fv[2 * 12];
    static const int ib[12] = { 1, 1, 0, 1, 1, 1, -2, 1, 1, 2, 1, 1 };
    p3dw_block b[2];
    for (int i = 0; i < 12; i++) {
        x[i] = (double)(i % 3) * 0.5;
        y[i] = (double)(i / 3 % 2) + 0.125 * (double)(i % 3);
        z[i] = (double)(i / 6) * 2;
        q[i] = 1 + 0.01 * i;
        q[12 + i] = 0.5;
        q[24 + i] = 0.1 * i;
        q[36 + i] = -0.25;
        q[48 + i] = 2.5 + 0.02 * i;
        fv[i] = (double)i;
        fv[12 + i] = -(double)i * 0.5;
    }
    memset(b, 0, sizeof b);
    for (int k = 0; k < 2; k++) {
        b[k].ni = k ? 2 : 3;
        b[k].nj = 2;
        b[k].nk = 2;
        b[k].x = x; b[k].y = y; b[k].z = z; b[k].iblank = ib;
        b[k].fsmach = 0.5; b[k].alpha = 2; b[k].re = 1e6; b[k].time = 0;
        b[k].gaminf = 1.4;
        b[k].nq = 5;
        b[k].q = q;
        b[k].nvar = 2;
        b[k].f = fv;
    }
    static const struct { int enc, be, prec, multi, iblank, overflow, repeats, d, commas; const char *name; } v[] = {
        { P3DW_C_BINARY, 0, 4, 0, 0, 0, 0, 0, 0, "c-le-f" },
        { P3DW_C_BINARY, 1, 8, 1, 1, 0, 0, 0, 0, "c-be-d-multi-iblank" },
        { P3DW_FORTRAN4, 0, 4, 1, 0, 0, 0, 0, 0, "f4-le-f-multi" },
        { P3DW_FORTRAN4, 1, 8, 0, 1, 1, 0, 0, 0, "f4-be-d-iblank-overflow" },
        { P3DW_FORTRAN4, 0, 8, 1, 1, 1, 0, 0, 0, "f4-le-d-multi-iblank-overflow" },
        { P3DW_FORTRAN8, 0, 8, 0, 0, 0, 0, 0, 0, "f8-le-d" },
        { P3DW_FORTRAN8, 1, 4, 1, 1, 0, 0, 0, 0, "f8-be-f-multi-iblank" },
        { P3DW_ASCII, 0, 17, 1, 1, 0, 1, 1, 1, "ascii-multi-iblank-repeats-d-commas" },
        { P3DW_ASCII, 0, 9, 0, 0, 0, 0, 0, 0, "ascii" }
    };
    static const char *const kinds[3] = { "xyz", "q", "f" };
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        for (int kind = 0; kind < 3; kind++) {
            p3dw_layout l;
            p3dw_buf buf = { 0 };
            char name[128];
            /* byte 0: the kind, IBLANK and OVERFLOW detected (fuzz_plot3d.c) */
            unsigned char prefix[2] = { (unsigned char)kind, 0 };
            memset(&l, 0, sizeof l);
            l.encoding = v[i].enc;
            l.big_endian = v[i].be;
            l.precision = v[i].prec;
            l.multi_grid = v[i].multi;
            l.iblank = v[i].iblank;
            l.overflow = v[i].overflow && kind == 1;
            l.ascii_repeats = v[i].repeats;
            l.ascii_d = v[i].d;
            l.ascii_commas = v[i].commas;
            int nb = v[i].multi ? 2 : 1;
            int ok = kind == 0 ? p3dw_xyz(&buf, &l, b, nb) : kind == 1 ? p3dw_q(&buf, &l, b, nb)
                                                                      : p3dw_function(&buf, &l, b, nb);
            if (!ok || buf.failed) {
                corpus_failed = 1;
            } else {
                snprintf(name, sizeof name, "%s-%s", kinds[kind], v[i].name);
                corpus_save("plot3d", name, prefix, 2, buf.data, buf.size);
                if (i == 1 || i == 3) {            /* the same, its layout forced (byte 1) */
                    prefix[0] = (unsigned char)(kind + 3 * ((kind == 0 ? v[i].iblank : l.overflow) ? 2 : 1));
                    prefix[1] = (unsigned char)(0x80 | (unsigned)v[i].enc | (v[i].be ? 2 : 1) << 3
                                                | (v[i].multi ? 0x20 : 0) | (v[i].prec == 8 ? 0x40 : 0));
                    snprintf(name, sizeof name, "%s-%s-forced", kinds[kind], v[i].name);
                    corpus_save("plot3d", name, prefix, 2, buf.data, buf.size);
                }
            }
            p3dw_free(&buf);
        }
}

/* ---- the mesh formats, by test_readers.c's generators ------------------------------------ */
static void corpus_tbuf(const char *harness, const char *name, tbuf *b)
{
    corpus_save(harness, name, "", 0, b->p, b->n);
    tb_free(b);
}

static void corpus_meshes(void)
{
    tbuf b;
    vtk_opts o;
    for (int binary = 0; binary < 2; binary++)
        for (int v5 = 0; v5 < 2; v5++) {
            char name[64];
            const char *form = binary ? "binary" : "ascii";
            memset(&o, 0, sizeof o);
            o.binary = binary;
            o.v5 = v5;
            o.ptype = v5 ? "double" : "float";
            o.stype = binary ? "short" : "float";
            memset(&b, 0, sizeof b);
            gen_vtk_ugrid(&b, &o);
            snprintf(name, sizeof name, "ugrid-%s-%s", form, v5 ? "v5" : "v2");
            corpus_tbuf("vtk", name, &b);
            memset(&b, 0, sizeof b);
            gen_vtk_sgrid(&b, binary, v5, v5 ? "float" : "double");
            snprintf(name, sizeof name, "sgrid-%s-%s", form, v5 ? "v5" : "v3");
            corpus_tbuf("vtk", name, &b);
            memset(&b, 0, sizeof b);
            gen_vtk_rgrid(&b, binary, v5);
            snprintf(name, sizeof name, "rgrid-%s-%s", form, v5 ? "v5" : "v2");
            corpus_tbuf("vtk", name, &b);
            memset(&b, 0, sizeof b);
            gen_vtk_points(&b, binary, v5 ? "1.0" : "3.0", binary ? "unsigned_char" : "bit", v5);
            snprintf(name, sizeof name, "points-%s-%s", form, v5 ? "v1-cells" : "v3");
            corpus_tbuf("vtk", name, &b);
            memset(&b, 0, sizeof b);
            gen_vtk_poly(&b, binary, v5, 1, 1);
            snprintf(name, sizeof name, "poly-%s-%s", form, v5 ? "v5" : "v4");
            corpus_save("off", name, "", 0, b.p, b.n);       /* a surface too */
            corpus_tbuf("vtk", name, &b);
        }
    memset(&b, 0, sizeof b);
    gen_tet_off(&b);
    corpus_tbuf("tet_off", "cube", &b);
    memset(&b, 0, sizeof b);
    gen_off(&b);
    corpus_tbuf("off", "cube-pentagon", &b);
    for (int trailing = 0; trailing < 2; trailing++) {
        memset(&b, 0, sizeof b);
        gen_ugrid(&b, trailing);
        /* the last byte chooses the harness's scalar: the file ends in a newline (0x0a: y) */
        corpus_tbuf("ugrid", trailing ? "mesh-trailing" : "mesh", &b);
    }
}

/* ---- one index just past the last point in each mesh format: the readers' bounds ---------- */
static void corpus_bounds(void)
{
    static const char vtk[] = "# vtk DataFile Version 3.0\nan index one past the end\nASCII\n"
                              "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                              "CELLS 1 5\n4 0 1 2 4\nCELL_TYPES 1\n10\nPOINT_DATA 4\n"
                              "SCALARS s float 1\nLOOKUP_TABLE default\n0 1 2 3\n";
    static const char tet[] = "4 1\n0 0 0 0\n1 0 0 1\n0 1 0 2\n0 0 1 3\n0 1 2 4\n";
    static const char off[] = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
    static const char ugrid[] = "4 0 0 1 0 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 2 3 5\n";
    static const char ugrid0[] = "4 0 0 1 0 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 1 2 3\n";
    corpus_save("vtk", "index-past-end", "", 0, vtk, sizeof vtk - 1);
    corpus_save("tet_off", "index-past-end", "", 0, tet, sizeof tet - 1);
    corpus_save("off", "index-past-end", "", 0, off, sizeof off - 1);
    corpus_save("ugrid", "index-past-end", "", 0, ugrid, sizeof ugrid - 1);
    corpus_save("ugrid", "index-zero", "", 0, ugrid0, sizeof ugrid0 - 1);   /* 1-based */
}

/* ---- transfer functions, as dvr --tf-out writes them ------------------------------------- */
static void corpus_tf_write(const char *name, const dvr_tf_point *p, size_t n)
{
    tbuf b;
    memset(&b, 0, sizeof b);
    tb_printf(&b, "# value r g b tau (tau: extinction per world unit), written by dvr --tf-out\n");
    for (size_t i = 0; i < n; i++)
        tb_printf(&b, "%.17g %.17g %.17g %.17g %.17g\n", p[i].value, p[i].r, p[i].g, p[i].b, p[i].tau);
    corpus_tbuf("tf", name, &b);
}

static void corpus_tf(void)
{
    static const char *const maps[] = { "viridis", "cool-to-warm" };
    dvr_tf_point p[DVR_TF_COLORMAP_MAX_POINTS];
    size_t n;
    dvr_error err;
    for (int i = 0; i < 2; i++) {
        if (dvr_tf_colormap(maps[i], -1, 2.5, 0, 8, p, &n, &err) != DVR_OK) corpus_failed = 1;
        else corpus_tf_write(maps[i], p, n);
    }
    demo_scene_tf(p);
    corpus_tf_write("demo", p, DEMO_SCENE_TF_POINT_COUNT);
    static const char step[] = "# a step, commas, CRLF\r\n0, 0, 0, 1, 0\r\n0.5 0 0 1 0 # two at 0.5\r\n"
                               "0.5 1 0 0 50\r\n\r\n1e0 1 0 0 5E+1\n";
    corpus_save("tf", "step", "", 0, step, sizeof step - 1);
    /* numbers dvr_parse_number must read as strtod does: signed zeros, denormals, overflow, a
       halfway case whose tie is broken by a digit past the 767 it keeps */
    tbuf b;
    memset(&b, 0, sizeof b);
    tb_printf(&b, "-0 +0 -0.0e5 .5 5. 0.25 1e-320 4.9e-324 2e-324 1.7976931348623157e308 1e309 -1e-400 "
                  "123456789012345678901234567890 0x1p3 1e 1e+ 2E-3\n9007199254740993");
    for (int i = 0; i < 751; i++) tb_printf(&b, "0");
    tb_printf(&b, "1e-752\n9007199254740993.");             /* the same, the digit in the fraction */
    for (int i = 0; i < 751; i++) tb_printf(&b, "0");
    tb_printf(&b, "1\n");
    corpus_tbuf("tf", "numbers", &b);
}

/* ---- command lines: NUL-separated arguments ---------------------------------------------- */
static void corpus_cli(void)
{
    static const char *const lines[] = {
        "--demo --size 64x48 --out d.png",
        "--xyz g.xyz --q q.q --function mach --rotate -90,-10,0 --size 500x500 --preview 0.1 --refine --out b.png --quiet",
        "--xyz g.xyz --f f.f --function f2 --p3d f4,be,double,multi,iblank --threads 2 --integrate table",
        "--vtk a.vtk --array s --surface s.off --surface-color 1,0,0,0.5 --ugrid u.ugrid --ugrid-scalar z --off t.off",
        "--surface s.vtk --vtk v.vtk --tf t.tf --tf-out o.tf --rgba o.raw --stats o.json",
        "--demo --ortho --scale 2 --translate 0.1,0,0 --eye-distance 3 --restrict 0,0,0,1,1,1 --transform standard",
        "--demo --colormap viridis --range 0,1 --opacity 0.5 --background none --transparency-epsilon -1",
        "--demo --preview=0.05 --preview-mode=models --preview-box 64 --preview-measure optical",
        "--xyz g.xyz --function x --info",
        "--help",
        "--version",
        /* bad usage just past each bound */
        "--demo --restrict 0,0,1,1,1,0",
        "--demo --size 32769x16",
        "--demo --size 16x0",
        "--surface s.off --surface-color 1,1,1,1.5",
        "--demo --range 1,1 --background 0,0,-0.5"
    };
    for (size_t i = 0; i < sizeof lines / sizeof lines[0]; i++) {
        char buf[512], name[16];
        size_t n = strlen(lines[i]);
        memcpy(buf, lines[i], n);
        for (size_t k = 0; k < n; k++)
            if (buf[k] == ' ') buf[k] = '\0';
        snprintf(name, sizeof name, "%02zu", i);
        corpus_save("cli", name, "", 0, buf, n);
    }
}

int main(int argc, char **argv)
{
    corpus_root = argc > 1 ? argv[1] : "tests/fuzz/corpus";
    mkdir(corpus_root, 0777);
    corpus_plot3d();
    corpus_meshes();
    corpus_bounds();
    corpus_tf();
    corpus_cli();
    printf("make_corpus: %d seed files in %s\n", corpus_files, corpus_root);
    return corpus_failed;
}
