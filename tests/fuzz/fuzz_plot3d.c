/* fuzz_plot3d.c - the Plot3D readers of tools/dvr_io.h: grid (XYZ),
   solution (Q) and function files, binary (C, Fortran 4- and 8-byte
   markers, both byte orders) and ASCII.

   Input: byte 0 chooses the kind (XYZ, Q, function: byte 0 % 3) and the
   IBLANK and OVERFLOW options (byte 0 / 3 % 3: detect, no, yes); byte 1,
   if its top bit is set, forces the layout from its other bits (bits 0-2
   the encoding, 3-4 the byte order, 5 multi-grid, 6 double), else it is
   detected; the rest is the file. On success: every block's sizes are
   consistent, the file matches itself, each XYZ block of 2+ points a way
   becomes a grid, and a Q block's density and stagnation energy (q1 and
   q5 "as read") come out of dvr_plot3d_derive equal to the arrays read.
   FUZZ_COVERAGE: tools/dvr_io.h ^dvr_(io__p3d|plot3d) */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "tools/dvr_io.h"
#include "fuzz.h"

static double fuzz_real(const void *a, dvr_type t, size_t i)
{
    return t == DVR_TYPE_FLOAT64 ? ((const double *)a)[i] : (double)((const float *)a)[i];
}

static void fuzz_check(const dvr_plot3d *p)
{
    dvr_error err;
    FUZZ_ASSERT(p->block_count >= 1 && p->blocks);
    FUZZ_ASSERT(dvr_plot3d_match(p, p, &err) == DVR_OK);
    for (int b = 0; b < p->block_count; b++) {
        const dvr_plot3d_block *k = &p->blocks[b];
        FUZZ_ASSERT(k->ni >= 1 && k->nj >= 1 && k->nk >= 1);
        FUZZ_ASSERT(k->point_count == (size_t)k->ni * (size_t)k->nj * (size_t)k->nk);
        FUZZ_ASSERT(k->type == DVR_TYPE_FLOAT32 || k->type == DVR_TYPE_FLOAT64);
        if (p->kind == DVR_PLOT3D_XYZ) {
            dvr_grid g;
            FUZZ_ASSERT(k->x && k->y && k->z);
            dvr_result r = dvr_plot3d_grid(p, b, k->x, k->type, &g, &err);
            if (k->ni >= 2 && k->nj >= 2 && k->nk >= 2) FUZZ_ASSERT(r == DVR_OK && g.x == k->x);
            else FUZZ_ASSERT(r == DVR_ERROR_UNSUPPORTED);
        } else if (p->kind == DVR_PLOT3D_Q) {
            FUZZ_ASSERT(k->q && k->nq >= 5);
            double *out = (double *)malloc(k->point_count * sizeof *out);
            FUZZ_ASSERT(out);
            for (int f = 0; f < DVR_P3D_FUNCTION_COUNT; f++) {
                dvr_result r = dvr_plot3d_derive(p, b, (dvr_plot3d_function)f, 0,
                                                 DVR_TYPE_FLOAT64, out, &err);
                FUZZ_ASSERT_MESSAGE(r, err);
                if (r != DVR_OK) continue;
                if (f == DVR_P3D_DENSITY || f == DVR_P3D_STAGNATION_ENERGY) {
                    size_t q = f == DVR_P3D_DENSITY ? 0 : 4;
                    for (size_t i = 0; i < k->point_count; i++) {
                        double v = fuzz_real(k->q, k->type, q * k->point_count + i);
                        FUZZ_ASSERT(out[i] == v || (out[i] != out[i] && v != v));
                    }
                }
            }
            free(out);
        } else {
            FUZZ_ASSERT(k->f && k->nvar >= 1);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dvr_plot3d_options o;
    dvr_plot3d *p = NULL;
    dvr_error err;
    if (size < 2) return 0;
    dvr_plot3d_kind kind = (dvr_plot3d_kind)(data[0] % 3);
    unsigned f = data[1];
    memset(&o, 0, sizeof o);
    o.iblank = o.overflow = (int)(data[0] / 3 % 3);   /* detect, no, yes */
    if (f & 0x80) {
        o.encoding = (int)(f & 7) % 5;                /* detect, C, F4, F8, ASCII */
        o.byte_order = (int)(f >> 3 & 3) % 3;         /* detect, little, big */
        o.multi_grid = (int)(f >> 5 & 1) + 1;         /* no, yes */
        o.precision = (f & 0x40) ? 8 : 4;
    }
    dvr_result r = dvr_plot3d_parse(data + 2, size - 2, kind, &o, &p, &err);
    FUZZ_ASSERT_MESSAGE(r, err);
    if (r != DVR_OK) {
        FUZZ_ASSERT(p == NULL);
        return 0;
    }
    FUZZ_ASSERT(p && p->kind == kind);
    fuzz_check(p);
    dvr_plot3d_free(p);
    return 0;
}
