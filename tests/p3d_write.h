/* p3d_write.h - a small Plot3D writer, independent of dvr.h.

   Writes grid (XYZ), solution (Q, plain or OVERFLOW) and function files in
   every variant dvr's reader is meant to detect, into a growable memory
   buffer: C binary or Fortran unformatted (4- or 8-byte record markers,
   optionally split into subrecords), either byte order, float or double,
   single or multi-grid, 2D or 3D, with or without IBLANK, or ASCII (with
   optional r*value repeats, D exponents and commas). Used by the tests and
   by data generators. Header-only, C99.

       p3dw_buf buf = {0};
       p3dw_layout l = {0};
       l.encoding = P3DW_FORTRAN4; l.precision = 8; l.multi_grid = 1;
       p3dw_xyz(&buf, &l, blocks, 2);
       p3dw_save(&buf, "grid.xyz");
       p3dw_free(&buf);

   Layout written (PLOT3D.md §2), one bracket per Fortran record:
       [nblocks]                       multi-grid only
       [ni nj [nk] [nvar] ... [nq nqc]]  all blocks' dimensions together
       XYZ:  per block [x.. y.. [z..] [iblank..]]
       Q:    per block [fsmach alpha re time] or the OVERFLOW header
             [fsmach alpha re time gaminf beta tinf igam(int) 8 more reals],
             then [q1.. .. q_nq..]
       function: per block [f1.. .. f_nvar..]
   ASCII files have one bracket per line (or several lines). */
#ifndef P3D_WRITE_H
#define P3D_WRITE_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Every function is static inline: a program that uses only some of them
   gets no unused-function warnings. */
#define P3DW_DEF static inline

enum { P3DW_C_BINARY = 1, P3DW_FORTRAN4 = 2, P3DW_FORTRAN8 = 3, P3DW_ASCII = 4 };

typedef struct p3dw_buf {
    unsigned char *data;
    size_t size, cap;
    int failed;                 /* an allocation failed; the contents are incomplete */
} p3dw_buf;

typedef struct p3dw_layout {
    int encoding;               /* P3DW_C_BINARY .. P3DW_ASCII (0: C binary) */
    int big_endian;
    int multi_grid;             /* write the block count */
    int nd;                     /* 3 (0 means 3) or 2 */
    int precision;              /* 4 or 8 bytes per real (0: 4); ASCII: digits of a
                                   float (9) or of a double (17) */
    int iblank;                 /* XYZ: write IBLANK after the coordinates */
    int overflow;               /* Q: OVERFLOW dims (nq, nqc) and long header */
    size_t max_subrecord;       /* Fortran: longest subrecord payload; longer
                                   records are split (0: 2147483639, gfortran's) */
    int ascii_repeats;          /* ASCII: runs of equal values as r*value */
    int ascii_d;                /* ASCII: D exponents (1.0D+00) */
    int ascii_commas;           /* ASCII: commas between values */
    int ascii_per_line;         /* ASCII: values per line (0: 5) */
} p3dw_layout;

typedef struct p3dw_block {
    int ni, nj, nk;             /* nk unused in 2D */
    /* XYZ */
    const double *x, *y, *z;    /* ni*nj*nk each (z unused in 2D) */
    const int *iblank;          /* used if layout.iblank */
    /* Q */
    double fsmach, alpha, re, time;
    double gaminf;              /* OVERFLOW header only */
    int nq, nqc;                /* OVERFLOW: as written in the dims record;
                                   plain: the variables written (5, or 4 in 2D) */
    const double *q;            /* nq arrays of ni*nj*nk */
    /* function */
    int nvar;
    const double *f;            /* nvar arrays */
} p3dw_block;

/* ---- the byte buffer ---- */

P3DW_DEF void p3dw_put(p3dw_buf *b, const void *p, size_t n)
{
    if (b->failed) return;
    if (b->size + n > b->cap) {
        size_t cap = b->cap ? b->cap : 256;
        unsigned char *d;
        while (cap < b->size + n) cap *= 2;
        d = (unsigned char *)realloc(b->data, cap);
        if (!d) {
            b->failed = 1;
            return;
        }
        b->data = d;
        b->cap = cap;
    }
    memcpy(b->data + b->size, p, n);
    b->size += n;
}

P3DW_DEF void p3dw_free(p3dw_buf *b)
{
    free(b->data);
    memset(b, 0, sizeof *b);
}

P3DW_DEF int p3dw_save(const p3dw_buf *b, const char *path)
{
    FILE *fp = fopen(path, "wb");
    int ok;
    if (!fp) return 0;
    ok = fwrite(b->data, 1, b->size, fp) == b->size;
    return fclose(fp) == 0 && ok && !b->failed;
}

/* ---- the record writer ----
   A record's payload is gathered in `rec`, then emitted: as is (C
   binary), between markers and split into subrecords (Fortran: a negative
   leading marker means another subrecord follows, a negative trailing
   marker that one came before), or as text lines (ASCII). */

typedef struct p3dw_writer {
    p3dw_buf *out;
    const p3dw_layout *l;
    p3dw_buf rec;               /* binary payload of the current record */
    /* ASCII */
    char last[64];              /* the pending value's text, for repeats */
    size_t run;                 /* how many times it repeats */
    int on_line;                /* values on the current line */
} p3dw_writer;

P3DW_DEF void p3dw_uint(p3dw_buf *b, uint64_t v, int bytes, int big_endian)
{
    unsigned char t[8];
    int i;
    for (i = 0; i < bytes; i++) {
        int shift = 8 * (big_endian ? bytes - 1 - i : i);
        t[i] = (unsigned char)(v >> shift);
    }
    p3dw_put(b, t, (size_t)bytes);
}

P3DW_DEF void p3dw_marker(p3dw_writer *w, int64_t v)
{
    int bytes = w->l->encoding == P3DW_FORTRAN8 ? 8 : 4;
    p3dw_uint(w->out, (uint64_t)v, bytes, w->l->big_endian);
}

P3DW_DEF void p3dw_ascii_flush(p3dw_writer *w)
{
    char t[96];
    int per = w->l->ascii_per_line > 0 ? w->l->ascii_per_line : 5;
    if (w->run == 0) return;
    if (w->run > 1) snprintf(t, sizeof t, "%lu*%s", (unsigned long)w->run, w->last);
    else snprintf(t, sizeof t, "%s", w->last);
    if (w->on_line > 0) p3dw_put(w->out, w->l->ascii_commas ? ", " : " ", w->l->ascii_commas ? 2 : 1);
    p3dw_put(w->out, t, strlen(t));
    w->run = 0;
    if (++w->on_line >= per) {
        p3dw_put(w->out, "\n", 1);
        w->on_line = 0;
    }
}

P3DW_DEF void p3dw_ascii_value(p3dw_writer *w, const char *text)
{
    if (w->l->ascii_repeats && w->run > 0 && strcmp(text, w->last) == 0) {
        w->run++;
        return;
    }
    p3dw_ascii_flush(w);
    snprintf(w->last, sizeof w->last, "%s", text);
    w->run = 1;
    if (!w->l->ascii_repeats) p3dw_ascii_flush(w);
}

P3DW_DEF void p3dw_begin(p3dw_writer *w) { w->rec.size = 0; }

P3DW_DEF void p3dw_int(p3dw_writer *w, int v)
{
    if (w->l->encoding == P3DW_ASCII) {
        char t[32];
        snprintf(t, sizeof t, "%d", v);
        p3dw_ascii_value(w, t);
    } else {
        p3dw_uint(&w->rec, (uint64_t)(uint32_t)v, 4, w->l->big_endian);
    }
}

P3DW_DEF void p3dw_real(p3dw_writer *w, double v)
{
    int prec = w->l->precision == 8 ? 8 : 4;
    if (w->l->encoding == P3DW_ASCII) {
        char t[64], *e;
        if (w->l->ascii_d) {
            snprintf(t, sizeof t, prec == 8 ? "%.16E" : "%.8E", prec == 8 ? v : (double)(float)v);
            if ((e = strchr(t, 'E')) != NULL) *e = 'D';
        } else {
            snprintf(t, sizeof t, prec == 8 ? "%.17g" : "%.9g", prec == 8 ? v : (double)(float)v);
        }
        p3dw_ascii_value(w, t);
    } else if (prec == 4) {
        float s = (float)v;
        uint32_t u;
        memcpy(&u, &s, 4);
        p3dw_uint(&w->rec, u, 4, w->l->big_endian);
    } else {
        uint64_t u;
        memcpy(&u, &v, 8);
        p3dw_uint(&w->rec, u, 8, w->l->big_endian);
    }
}

P3DW_DEF void p3dw_end(p3dw_writer *w)
{
    if (w->l->encoding == P3DW_ASCII) {
        p3dw_ascii_flush(w);
        if (w->on_line > 0) p3dw_put(w->out, "\n", 1);
        w->on_line = 0;
    } else if (w->l->encoding == P3DW_C_BINARY || w->l->encoding == 0) {
        p3dw_put(w->out, w->rec.data, w->rec.size);
    } else {
        size_t max = w->l->max_subrecord ? w->l->max_subrecord : 2147483639u;
        size_t done = 0;
        int first = 1;
        do {
            size_t n = w->rec.size - done < max ? w->rec.size - done : max;
            int last = done + n == w->rec.size;
            p3dw_marker(w, last ? (int64_t)n : -(int64_t)n);
            if (n) p3dw_put(w->out, w->rec.data + done, n);
            p3dw_marker(w, first ? (int64_t)n : -(int64_t)n);
            done += n;
            first = 0;
        } while (done < w->rec.size);
    }
    if (w->rec.failed) w->out->failed = 1;
}

/* ---- the three file kinds ---- */

P3DW_DEF size_t p3dw_points(const p3dw_layout *l, const p3dw_block *b)
{
    return (size_t)b->ni * (size_t)b->nj * (size_t)(l->nd == 2 ? 1 : b->nk);
}

/* [nblocks] [dims...] */
P3DW_DEF void p3dw_header(p3dw_writer *w, const p3dw_block *b, int nb, int with_nvar,
                        int overflow)
{
    int i;
    if (w->l->multi_grid) {
        p3dw_begin(w);
        p3dw_int(w, nb);
        p3dw_end(w);
    }
    p3dw_begin(w);
    for (i = 0; i < nb; i++) {
        p3dw_int(w, b[i].ni);
        p3dw_int(w, b[i].nj);
        if (w->l->nd != 2) p3dw_int(w, b[i].nk);
        if (with_nvar) p3dw_int(w, b[i].nvar);
        /* the ASCII header: one line per block */
        if (w->l->encoding == P3DW_ASCII && !overflow) {
            p3dw_ascii_flush(w);
            p3dw_put(w->out, "\n", 1);
            w->on_line = 0;
        }
    }
    if (overflow) {
        p3dw_int(w, b[0].nq);
        p3dw_int(w, b[0].nqc);
    }
    p3dw_end(w);
}

P3DW_DEF void p3dw_reals(p3dw_writer *w, const double *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) p3dw_real(w, v[i]);
}

P3DW_DEF int p3dw_finish(p3dw_writer *w)
{
    int ok = !w->out->failed && !w->rec.failed;
    free(w->rec.data);
    return ok;
}

/* Appends a grid file to out. Returns 1, or 0 if memory ran out. */
P3DW_DEF int p3dw_xyz(p3dw_buf *out, const p3dw_layout *l, const p3dw_block *b, int nb)
{
    p3dw_writer w;
    int i;
    memset(&w, 0, sizeof w);
    w.out = out;
    w.l = l;
    p3dw_header(&w, b, nb, 0, 0);
    for (i = 0; i < nb; i++) {
        size_t n = p3dw_points(l, &b[i]), k;
        p3dw_begin(&w);
        p3dw_reals(&w, b[i].x, n);
        p3dw_reals(&w, b[i].y, n);
        if (l->nd != 2) p3dw_reals(&w, b[i].z, n);
        if (l->iblank)
            for (k = 0; k < n; k++) p3dw_int(&w, b[i].iblank[k]);
        p3dw_end(&w);
    }
    return p3dw_finish(&w);
}

/* Appends a solution file. Plain: [fsmach alpha re time] per block and
   b->nq variables (5 in 3D). OVERFLOW (layout.overflow, Fortran only): nq
   and nqc of block 0 in the dims record, then per block the 15-real +
   1-int header VTK reads (fsmach alpha re time gaminf beta tinf, igam,
   then 8 zero reals), then nq variables. */
P3DW_DEF int p3dw_q(p3dw_buf *out, const p3dw_layout *l, const p3dw_block *b, int nb)
{
    p3dw_writer w;
    int i, k;
    memset(&w, 0, sizeof w);
    w.out = out;
    w.l = l;
    p3dw_header(&w, b, nb, 0, l->overflow);
    for (i = 0; i < nb; i++) {
        size_t n = p3dw_points(l, &b[i]);
        p3dw_begin(&w);
        p3dw_real(&w, b[i].fsmach);
        p3dw_real(&w, b[i].alpha);
        p3dw_real(&w, b[i].re);
        p3dw_real(&w, b[i].time);
        if (l->overflow) {
            p3dw_real(&w, b[i].gaminf);
            p3dw_real(&w, 0.0);          /* beta */
            p3dw_real(&w, 0.0);          /* tinf */
            p3dw_int(&w, 0);             /* igam */
            for (k = 0; k < 8; k++) p3dw_real(&w, 0.0);
        }
        p3dw_end(&w);
        p3dw_begin(&w);
        p3dw_reals(&w, b[i].q, n * (size_t)b[i].nq);
        p3dw_end(&w);
    }
    return p3dw_finish(&w);
}

/* Appends a function file: dims with nvar per block, then nvar arrays. */
P3DW_DEF int p3dw_function(p3dw_buf *out, const p3dw_layout *l, const p3dw_block *b, int nb)
{
    p3dw_writer w;
    int i;
    memset(&w, 0, sizeof w);
    w.out = out;
    w.l = l;
    p3dw_header(&w, b, nb, 1, 0);
    for (i = 0; i < nb; i++) {
        p3dw_begin(&w);
        p3dw_reals(&w, b[i].f, p3dw_points(l, &b[i]) * (size_t)b[i].nvar);
        p3dw_end(&w);
    }
    return p3dw_finish(&w);
}

#endif /* P3D_WRITE_H */
