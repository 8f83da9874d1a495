#!/usr/bin/env python3
"""make mutants: small, meaningful bugs put into dvr.h and tools/dvr_io.h one
at a time; every test suite is rebuilt and run against each, and each bug must
be caught by at least one suite.

    python3 tests/mutants.py [--list | --check] [--head] [--jobs N] [--timeout S] [NAME ...]

The tree is copied to build/mutants/tree (the working tree as it is, committed
or not; with --head, the last commit); the copy is built once unmutated and every suite must pass there.
Then, for each mutation: its edits are applied to the copy (each edit's text
must occur exactly once in the file, or the mutation "no longer applies" and
must be updated with the code), the suites are rebuilt optimised and run
(with ../shared/data or $DVR_DATA), and a suite catches the mutation when it
exits non-zero, reports a failed check, crashes or times out. A mutation that
does not compile is an error in its definition.

--check only verifies that every mutation still applies (make test runs it).
A full run writes the table to tests/mutants.md; a run of named mutations
writes build/mutants/partial.md. Exit status 1 if any mutation survives, no
longer applies or does not compile, or if the unmutated tree fails.
"""
import concurrent.futures
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

def makefile_tests():
    """The suites `make test` runs: the Makefile's TESTS list."""
    with open(os.path.join(ROOT, "Makefile")) as f:
        for line in f:
            m = re.match(r"^TESTS\s*=\s*(.*)$", line)
            if m:
                return m.group(1).split()
    sys.exit("mutants: no TESTS line in the Makefile")


SUITES = makefile_tests()
CLI = "test_cli"

# Each mutation: a name, the claim it breaks (what the README or the header
# promises), the file, and its edits: (text as it is, text with the bug).
M = []


def mutant(name, claim, path, *edits):
    M.append({"name": name, "claim": claim, "file": path, "edits": list(edits)})


# ---- compositing ----------------------------------------------------------
mutant("composite-order", "front-to-back over: C += T c, then T *= 1 - alpha", "dvr.h",
       ("    px->C[0] += px->T * rgba[0];\n"
        "    px->C[1] += px->T * rgba[1];\n"
        "    px->C[2] += px->T * rgba[2];\n"
        "    px->T *= 1 - rgba[3];\n",
        "    px->T *= 1 - rgba[3];\n"
        "    px->C[0] += px->T * rgba[0];\n"
        "    px->C[1] += px->T * rgba[1];\n"
        "    px->C[2] += px->T * rgba[2];\n"))
mutant("xactives-back-first", "x-actives in screen-z order, front first", "dvr.h",
       ("return a->z > b->z || (a->z == b->z && a->id < b->id);",
        "return a->z < b->z || (a->z == b->z && a->id < b->id);"))
# ---- the view and segment lengths (paper 6) -------------------------------
mutant("length-orthographic", "orthographic segment length dz / m (1% off)", "dvr.h",
       ("if (f->ortho) return dz / f->pixels_per_unit;",
        "if (f->ortho) return dz / (1.01 * f->pixels_per_unit);"))
mutant("eq3-eo", "eq. (3): e_o e_s dz / ((K + z1)(K + z2)), e_o not e_o - z_t", "dvr.h",
       ("return f->eo * f->es * dz / ((f->K + z1) * (f->K + z2)) * secant;",
        "return f->A * f->es * dz / ((f->K + z1) * (f->K + z2)) * secant;"))
mutant("eq4-secant", "eq. (4): the perspective length divides by cos(theta)", "dvr.h",
       ("return f->eo * f->es * dz / ((f->K + z1) * (f->K + z2)) * secant;",
        "return f->eo * f->es * dz / ((f->K + z1) * (f->K + z2));"))
mutant("eq2-zt", "eq. (2): depth e_o - z_t - z_v, the z translation", "dvr.h",
       ("    f->A = f->eo - f->t[2];\n", "    f->A = f->eo;\n"))
mutant("eye-distance", "eye_distance is e_o (0: twice the diagonal)", "dvr.h",
       ("if (v->eye_distance == 0) v->eye_distance = DVR__DEFAULT_EYE * d;",
        "v->eye_distance = DVR__DEFAULT_EYE * d;"))
mutant("eq2-xt", "eq. (2): x_s = e_s (x_v + x_t) / w, the x translation", "dvr.h",
       ("out[0] = 0.5 * f->W + (xv + f->t[0]) * inv;",
        "out[0] = 0.5 * f->W + (xv - f->t[0]) * inv;"))
mutant("eq1-scale", "eq. (1): e_s = e_o s h_s / d, the scale", "dvr.h",
       ("f->es = f->eo * s * (double)f->H / f->d;", "f->es = f->eo * (double)f->H / f->d;"))
mutant("perspective-correct", "scalars interpolated perspective-correctly (q = s (z_s + K))", "dvr.h",
       ("for (int k = 0; k < 3; k++) q[k] = f->ortho ? s[k] : s[k] * (P[k][2] + f->K);",
        "for (int k = 0; k < 3; k++) q[k] = s[k];"),
       ("double s = f->ortho ? e->q : e->q / (e->z + f->K);", "double s = e->q;"))
# ---- coverage ---------------------------------------------------------------
mutant("fill-rule-right-edge", "a pixel centre on a shared edge belongs to one triangle", "dvr.h",
       ("double lo = ceil(xl - 0.5), hi = ceil(xr - 0.5) - 1;",
        "double lo = ceil(xl - 0.5), hi = floor(xr - 0.5);"))
mutant("ybucket-row", "a triangle goes to the y-bucket of its lowest covered scanline", "dvr.h",
       ("|| !dvr__centres(r[1], r[3], f->H, &y0, &y1)) return;",
        "|| !dvr__centres(r[1] + 1, r[3], f->H, &y0, &y1)) return;"))
mutant("band-split", "each band starts with the y-actives of the rows below it", "dvr.h",
       ("if (f->ybucket_last[k] >= y0) dvr__yactive_add(b, k, y0);",
        "if (f->ybucket_last[k] > y0) dvr__yactive_add(b, k, y0);"))
# ---- inside, holes, overlap, the restrict box ----------------------------
mutant("inside-parity", "boundary crossings counted per grid (not a parity)", "dvr.h",
       ("    } else if (a->kind == DVR__FACE_ENTER) {\n"
        "        if (b->inside[a->grid]++ == 0) px->grids_inside++;\n"
        "    } else if (a->kind == DVR__FACE_LEAVE) {\n"
        "        if (b->inside[a->grid] > 0 && --b->inside[a->grid] == 0) px->grids_inside--;\n"
        "    }\n",
        "    } else if (a->kind == DVR__FACE_ENTER || a->kind == DVR__FACE_LEAVE) {\n"
        "        px->grids_inside = !px->grids_inside;\n"
        "    }\n"))
mutant("overlap-twice", "where grids overlap no stretch is counted twice", "dvr.h",
       ("double L = dvr__segment_length(f, xa[k - 1].z, xa[k].z, px->secant), va",
        "double L = px->grids_inside * dvr__segment_length(f, xa[k - 1].z, xa[k].z, px->secant), va"))
mutant("iblank-ignored", "a cell with an IBLANK 0 vertex is a hole", "dvr.h",
       ("unsigned char f = g->iblank && g->iblank[dvr__grid_at(g, v)] == 0 ? 1 :",
        "unsigned char f = g->iblank && g->iblank[dvr__grid_at(g, v)] == 0 && 0 ? 1 :"))
mutant("box-start", "the restrict box's first face starts the accumulation", "dvr.h",
       (".in_box = !f->has_box };", ".in_box = 1 };"))
mutant("box-stop", "the restrict box's second face stops the accumulation", "dvr.h",
       ("else if (a->kind == DVR__FACE_LEAVE) px->in_box = 0;",
        "else if (a->kind == DVR__FACE_LEAVE) px->in_box = 1;"))
mutant("boundary-side", "a boundary face's enter/leave from its cell's side", "dvr.h",
       ("if (side * n[2] < 0) a->kind = DVR__FACE_ENTER;\n"
        "        else if (side * n[2] > 0) a->kind = DVR__FACE_LEAVE;",
        "if (side * n[2] < 0) a->kind = DVR__FACE_LEAVE;\n"
        "        else if (side * n[2] > 0) a->kind = DVR__FACE_ENTER;"))
# ---- early termination, segment rules --------------------------------------
mutant("early-termination", "transparency_epsilon 0 means 1/1024", "dvr.h",
       ("#define DVR__DEFAULT_EPSILON (1.0 / 1024)", "#define DVR__DEFAULT_EPSILON (1.0 / 64)"))
mutant("exact-pieces", "the exact rule splits a segment at the control points it crosses", "dvr.h",
       ("while (i < n && p[i].value < sb) {", "while (0 && i < n && p[i].value < sb) {"))
mutant("exact-one-piece", "one closed-form piece only when no control point lies between", "dvr.h",
       ("if (c->ix == ix) dvr__int_piece(", "if (1) dvr__int_piece("))
mutant("exact-series", "the thin-piece Taylor series of 1 - Psi", "dvr.h",
       ("1.72619047619047630e-02", "1.72619047619047630e-03"))
mutant("default-rule", "the default segment rule is exact", "dvr.h",
       ("if (rd.segment_rule == DVR_SEGMENT_RULE_DEFAULT) rd.segment_rule = DVR_SEGMENT_RULE_EXACT;",
        "if (rd.segment_rule == DVR_SEGMENT_RULE_DEFAULT) rd.segment_rule = DVR_SEGMENT_RULE_AVERAGE;"))
# ---- the k-d tree and previews ---------------------------------------------
mutant("cull-visible", "culling never drops a visible polygon", "dvr.h",
       ("if (!dvr__centres(lo[0], hi[0], f->W, &c0, &c1) || !dvr__centres(lo[1], hi[1], f->H, &c0, &c1)) return 0;",
        "if (!dvr__centres(lo[0], hi[0], f->W * 3 / 4, &c0, &c1) || !dvr__centres(lo[1], hi[1], f->H, &c0, &c1)) return 0;"))
mutant("cull-near-box", "culling keeps faces of cells that reach into the restrict box", "dvr.h",
       ("c.near_box[k] = f->has_box ? f->vbb[k] - scene->max_cell : -HUGE_VAL;",
        "c.near_box[k] = f->has_box ? f->vbb[k] : -HUGE_VAL;"))
mutant("hierarchy-never", "a render that can cull builds the tree it needs (on demand)", "dvr.h",
       ("    if (!have) have = dvr__hierarchy(scene, 0, 1, f->threads, NULL, NULL);", "    if (!have) have = 0;"))
mutant("max-cell-late", "a render culling with a restrict box finds the longest cell diagonal first", "dvr.h",
       ("    if (have && f->has_box) built |= dvr__hierarchy_max_cell(scene, f->threads);", ""))
mutant("hierarchy-always", "a render that shows the whole scene builds no tree", "dvr.h",
       ("dvr__hierarchy_on_image(f) * 10 >= DVR__CULL_KEEP)\n        return 0;",
        "dvr__hierarchy_on_image(f) * 10 >= 11)\n        return 0;"))
mutant("model-node-shares", "the models do not depend on the number of workers that build them", "dvr.h",
       ("            if ((m->start[v] + m->start[m->end[v]]) / 2 * (size_t)m->workers / total == (size_t)t)",
        "            if ((m->start[v] + m->start[m->end[v]]) / 2 * (size_t)m->workers / total == 0)"))
mutant("model-corner-ends", "a cell is passed over in locating corners only when no node's corner can lie in its box", "dvr.h",
       ("m->ends[a][e1[a]] <= c->box[a + 3] && e1[a] - e0[a]", "m->ends[a][e1[a]] < c->box[a + 3] && e1[a] - e0[a]"))
mutant("model-end-search", "the search among the region ends finds the first at or above a value, whatever the bin", "dvr.h",
       ("    while (i > 0 && x[i - 1] >= q) i--;                  /* whatever the bin's rounding */",
        "    while (i > 0 && x[i - 1] > q) i--;                   /* whatever the bin's rounding */"))
mutant("model-start-strict", "a vertex's descent starts only where the descent from the root passes", "dvr.h",
       ("if (r[0] < p[0] && p[0] < r[3] && r[1] < p[1] && p[1] < r[4] && r[2] < p[2] && p[2] < r[5]) break;",
        "if (r[0] <= p[0] && p[0] <= r[3] && r[1] <= p[1] && p[1] <= r[4] && r[2] <= p[2] && p[2] <= r[5]) break;"))
mutant("model-own-sums", "every node's least-squares sums hold all its entries, on any number of workers", "dvr.h",
       ("if ((m->start[v] + m->start[v + 1]) / 2 * (size_t)m->workers / total != (size_t)t) continue;",
        "if ((m->start[v] + m->start[v + 1]) * (size_t)m->workers / total != (size_t)t) continue;"))
mutant("model-candidates", "a cell is tried at every corner point its box holds", "dvr.h",
       ("        for (size_t i = e0[0]; i < e1[0]; i++)\n            for (size_t j = e0[1]; j < e1[1]; j++)",
        "        for (size_t i = e0[0]; i < e0[0] + 1; i++)\n            for (size_t j = e0[1]; j < e1[1]; j++)"))
mutant("model-point-equal", "a corner point is found by all three of its coordinates", "dvr.h",
       ("        if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2]) return id;",
        "        if (p[0] == q[0] && p[1] == q[1]) return id;"))
mutant("model-error-bound", "a node's error is the largest |model - data| over its vertices (a subtree is passed over only when its bound shows it cannot raise that)", "dvr.h",
       ("        blo[i] = R[0] + dmin - margin;\n        bhi[i] = R[1] + dmax + margin;",
        "        blo[i] = R[0] - margin;\n        bhi[i] = R[1] + margin;"))
mutant("kd-leaf-rule", "a node is a leaf when its subtree holds fewer polygons than the leaf size", "dvr.h",
       ("    if (e - b < (size_t)s->leaf || depth >= DVR__KD_MAX_DEPTH) return;",
        "    if (e - b <= (size_t)s->leaf || depth >= DVR__KD_MAX_DEPTH) return;"))
mutant("kd-key-straddle", "a polygon's key from the split tables is its node's (the descent's)", "dvr.h",
       ("                s = p == i0 ? p : p | (1L << k);", "                s = p | (1L << k);"))
mutant("kd-face-box", "a face goes to the smallest node that holds both its triangles", "dvr.h",
       ("base * 3 + (size_t)axis), sides != 3, G, v, 4);", "base * 3 + (size_t)axis), sides != 3, G, v, 3);"))
mutant("entry-grid", "a tree entry's number names its grid: the last whose first number is at or below it", "dvr.h",
       ("        if (scene->grids[mid].entry_offset <= e) lo = mid;", "        if (scene->grids[mid].entry_offset < e) lo = mid;"))
mutant("kd-key-flat", "a scene of zero extent on an axis gets its keys by the descent", "dvr.h",
       ("    if (!b->tables) return dvr__kd_key_descend(b->scene->info.bounds, box);",
        "    if (!b->tables) return 0;"))
mutant("model-corner", "a model corner is the tetrahedral interpolant at the corner", "dvr.h",
       ("+ l[1] * (s[T[2]] - s[T[0]])",
        "+ l[1] * (s[T[3]] - s[T[0]])"))
# ---- readers ----------------------------------------------------------------
mutant("parse-zero-sign", "a number's text decides its sign, zeros too", "dvr.h",
       ("    if (kept == 0) return negative ? -0.0 : 0.0;", "    if (kept == 0) return 0.0;"))
mutant("p3d-byte-order", "Plot3D integers in the file's byte order", "tools/dvr_io.h",
       ("for (i = 0; i < n; i++) v = v << 8 | p[big_endian ? i : n - 1 - i];",
        "for (i = 0; i < n; i++) v = v << 8 | p[big_endian ? n - 1 - i : i];"))
mutant("p3d-real-run", "Plot3D reals in the file's byte order, read a subrecord at a time", "tools/dvr_io.h",
       ("    int native = in->big_endian == !*(const unsigned char *)&one;",
        "    int native = in->big_endian != !*(const unsigned char *)&one;"))
mutant("p3d-record-marker", "a Fortran record's trailing marker must match its leading one", "tools/dvr_io.h",
       ("if (trail == INT64_MIN || (uint64_t)(trail < 0 ? -trail : trail) != len64)",
        "if (trail == INT64_MIN)"))
mutant("vtk-byte-order", "VTK legacy binary is big-endian", "tools/dvr_io.h",
       ("for (k = 0; k < n; k++) u = (u << 8) | p[k];", "for (k = 0; k < n; k++) u = (u << 8) | p[n - 1 - k];"))

# in situ: updates, windows, colour maps
mutant("update-range", "a scalar update that keeps the cells takes the new range", "dvr.h",
       ("        dvr__widen(range, 1, &x);\n    }\n    return 1;", "        (void)x;\n    }\n    return 1;"))
mutant("update-same-cells", "a scalar update that changes the drawn cells drops the tree", "dvr.h",
       ("    if (dvr__is_structured(&a->g))\n        return !a->bad_cell == !b->bad_cell",
        "    if (1) return 1;\n    if (dvr__is_structured(&a->g))\n        return !a->bad_cell == !b->bad_cell"))
mutant("update-pointer", "dvr_scene_update_scalars reads the new array", "dvr.h",
       ("    if (scalar) g.scalar = scalar;", "    (void)scalar;"))
mutant("update-models", "an update drops the models made of the old values", "dvr.h",
       ("    dvr__hierarchy_drop(s, tree);", "    (void)tree;"))
mutant("window", "a grid inside a larger array is read through its window", "dvr.h",
       ("    if (!g->array_dims[0]) return v;", "    if (1) return v;"))
mutant("sum-polygons", "the scene's polygon count adds every grid's", "dvr.h",
       ("        in->polygon_count += p->polygon_count;", "        in->polygon_count += i ? 0 : p->polygon_count;"))
mutant("box-face-inside", "with a restrict box, a face with a corner in the Vbb is kept", "dvr.h",
       ("c |= (p[a] < f->vbb[a] ? 1u : 0u) << a", "c |= (p[a] < f->vbb[a + 3] ? 1u : 0u) << a"))
mutant("box-face-cells", "with a restrict box, a face is kept while either of its cells reaches into the Vbb", "dvr.h",
       ("    for (int k = 0; k < 12 && out; k++) {", "    for (int k = 0; k < 8 && out; k++) {"))
mutant("kd-vertex-place", "a vertex's high place among the splits counts the splits at it", "dvr.h",
       ("                P[a + 3] = (uint16_t)dvr__kd_place(b, a, h, 1);",
        "                P[a + 3] = (uint16_t)dvr__kd_place(b, a, h, 0);"))
mutant("map-byte-order", "a mapped Plot3D file's arrays are used in place only in this machine's byte order", "tools/dvr_io.h",
       ("|| in->big_endian == *(const unsigned char *)&one", "|| 0"))
mutant("map-read", "dvr_plot3d_read maps a file and uses its arrays in place where it can", "tools/dvr_io.h",
       ("#define DVR_IO__MMAP 1", "#define DVR_IO__MMAP 0"))
mutant("png-stored-block", "the PNG's deflate pieces are joined by empty stored blocks", "tools/dvr_io.h",
       ("        dvr_io__bits_put(b, 0xffff, 16);", "        dvr_io__bits_put(b, 0xfffe, 16);"))
mutant("png-paeth", "the PNG rows are filtered by the specification's Paeth predictor", "tools/dvr_io.h",
       ("? a : pb <= pc ? b : d;", "? a : pb < pc ? b : d;"))
mutant("scene-shares", "a scene made on several threads is the one made on one", "dvr.h",
       ("    for (int t = 0; t < W; t++) {            /* minima and maxima", "    for (int t = 0; t < 1; t++) {            /* minima and maxima"))
mutant("tf-volume-weight", "the default transfer function weighs each vertex by its volume", "dvr.h",
       ("dvr__hist_add(hist, lo, w, dvr__grid_scalar(G, v), sqrt(vol2), &total);",
        "dvr__hist_add(hist, lo, w, dvr__grid_scalar(G, v), 1 + 0 * vol2, &total);"))
mutant("tf-clear-band", "the default keeps the values about the dominant one clear", "dvr.h",
       ("    return v < c0 ? sqrt((c0 - v) / (c0 - lo)) : v > c1 ? sqrt((v - c1) / (hi - c1)) : 0.0;",
        "    return v < c0 ? sqrt((c0 - v) / (c0 - lo)) : v > c1 ? sqrt((v - c1) / (hi - c1)) : 0.01;"))
mutant("colormap-knot", "the colour maps follow their published tables", "dvr.h",
       ("{ 4314, 1519, 5007, 5576 }", "{ 4314, 1619, 5007, 5576 }"))

# memory: allocation failures, sizes the input can justify
mutant("oom-face-scratch", "a failed allocation leaks nothing (scene creation)", "dvr.h",
       ("    dvr__free(al, rec);\n    dvr__free(al, slot);", "    dvr__free(al, rec);"))
mutant("oom-frame", "a failed allocation leaks nothing (renders)", "dvr.h",
       ("f->row_width, f->band_start };", "f->row_width };"))
mutant("oom-tree-retry", "a lazy tree that failed for memory is built by a later render", "dvr.h",
       ("            scene->tid_count = scene->always_count = scene->node_count = 0;\n            return r;",
        "            scene->tid_count = scene->always_count = scene->node_count = 0;\n            scene->leaf = -1;\n"
        "            return r;"))
mutant("oom-io-mesh", "a reader that fails leaves the mesh empty and leaks nothing", "tools/dvr_io.h",
       ("    if (r != DVR_OK) dvr_io_mesh_free(out);   /* what the reader made before it failed */",
        "    (void)0;"))
mutant("io-err-cleared", "a reader that succeeds clears the caller's dvr_error", "tools/dvr_io.h",
       ("    return r == DVR_OK ? dvr__ok(err) : r;    /* success clears err, as in dvr.h */", "    return r;"))
mutant("polyhedral-cells", "a polyhedral cell_count beyond its faces is refused before any memory", "dvr.h",
       ("if (g->kind == DVR_GRID_POLYHEDRAL && g->cell_count > g->face_count + g->internal_face_count)",
        "if (0)"))
# ParaView presets (tools/dvr_io.h, >>io-impl-preset)
mutant("preset-diverging-white", "Diverging puts white between saturated ends over 0.33 pi apart", "tools/dvr_io.h",
       ("dh > 0.33 * pi", "dh > 3.3 * pi"))
mutant("preset-midpoint", "vtkPiecewiseFunction's midpoint bends the segment", "tools/dvr_io.h",
       ("t = below ? 0.5 * t / m : 0.5 + 0.5 * (t - m) / (1 - m);", "t = t;"))
mutant("preset-tau-unit", "tau = -ln(1 - a)/U", "tools/dvr_io.h",
       ("v[3] = -log1p(-a) / pv->unit;", "v[3] = -log1p(-a) / pv->unit * 1.5;"))
mutant("preset-refine", "the preset is resampled to within the tolerance", "tools/dvr_io.h",
       ("fits = dvr_io__pv_close(pv, line, v, 0.5);", "fits = dvr_io__pv_close(pv, line, v, 8);"))
mutant("preset-decreasing", "a preset's x must not decrease", "tools/dvr_io.h",
       ("if (i && v[i] < v[i - 4])", "if (0 && v[i] < v[i - 4])"))
mutant("preset-unit", "ParaView's default unit: the diagonal over the cube root of the cells", "tools/dvr_io.h",
       ("n = cbrt((double)info->cell_count);", "n = sqrt((double)info->cell_count);"))


# ---- the runner ---------------------------------------------------------------

def log(msg):
    print(msg, flush=True)


def copy_tree(dst, head):
    if os.path.isdir(dst):
        shutil.rmtree(dst)
    if head:
        os.makedirs(dst)
        arc = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-xf", "-"], cwd=dst, input=arc, check=True)
        return
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           cwd=ROOT, check=True, capture_output=True).stdout.split(b"\0")
    for f in files:
        if not f:
            continue
        rel = f.decode()
        src = os.path.join(ROOT, rel)
        if not os.path.isfile(src):
            continue                 # deleted in the working tree
        out = os.path.join(dst, rel)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        shutil.copy2(src, out)


def build(tree, jobs):
    targets = ["build/" + s for s in SUITES] + ["build/dvr"]
    r = subprocess.run(["make", "-j%d" % jobs, "CFLAGS=-O1 -g0"] + targets, cwd=tree,
                       capture_output=True, text=True)
    return r.returncode == 0, r.stdout + r.stderr


def summary(out):
    m = None
    for m in re.finditer(r"^(\d+) passed, (\d+) failed", out, re.M):
        pass
    return (int(m.group(1)), int(m.group(2))) if m else None


def run_suite(tree, suite, data, timeout):
    env = dict(os.environ, DVR_DATA=data)
    cmd = ["sh", "tests/test_cli.sh", "build/dvr"] if suite == CLI else ["build/" + suite]
    t0 = time.time()
    try:
        r = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout,
                           errors="replace")
    except subprocess.TimeoutExpired:
        return {"caught": True, "why": "timeout", "seconds": time.time() - t0}
    s = summary(r.stdout + r.stderr)
    dt = time.time() - t0
    if r.returncode < 0:
        return {"caught": True, "why": "signal %d" % -r.returncode, "seconds": dt}
    if s is None:
        return {"caught": True, "why": "no summary (exit %d)" % r.returncode, "seconds": dt}
    if s[1] > 0:
        fails = [l for l in (r.stdout + r.stderr).splitlines() if "failed" in l.lower() or "FAIL" in l]
        return {"caught": True, "why": "%d failed" % s[1], "seconds": dt, "passed": s[0],
                "detail": "\n".join(fails[:5])}
    if r.returncode != 0:
        return {"caught": True, "why": "exit %d" % r.returncode, "seconds": dt}
    return {"caught": False, "seconds": dt, "passed": s[0]}


def run_all(tree, data, jobs, timeout):
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as ex:
        futs = {s: ex.submit(run_suite, tree, s, data, timeout) for s in SUITES + [CLI]}
        return {s: f.result() for s, f in futs.items()}


def apply(tree, m):
    path = os.path.join(tree, m["file"])
    with open(path) as f:
        text = f.read()
    for old, new in m["edits"]:
        n = text.count(old)
        if n != 1:
            return None, "the text %r occurs %d times in %s (expected once): update the mutation" % (
                old.strip()[:60], n, m["file"])
        text = text.replace(old, new)
    return text, None


def main(argv):
    jobs, timeout, names, list_only, check, head = 2, 120, [], False, False, False
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--jobs":
            i += 1
            jobs = int(argv[i])
        elif a == "--timeout":
            i += 1
            timeout = float(argv[i])
        elif a == "--list":
            list_only = True
        elif a == "--check":
            check = True
        elif a == "--head":
            head = True
        elif a.startswith("-"):
            sys.exit("mutants: unknown option %s (see the top of tests/mutants.py)" % a)
        else:
            names.append(a)
        i += 1
    if list_only:
        for m in M:
            print("%-22s %-14s %s" % (m["name"], m["file"], m["claim"]))
        return 0
    known = {m["name"] for m in M}
    for n in names:
        if n not in known:
            sys.exit("mutants: no mutation named %s (--list shows them)" % n)
    chosen = [m for m in M if not names or m["name"] in names]
    if check:
        stale = []
        for m in chosen:
            if apply(ROOT, m)[0] is None:
                stale.append("%s: %s" % (m["name"], apply(ROOT, m)[1]))
        for s in stale:
            log("mutants: " + s)
        log("mutants: %d of %d mutations apply" % (len(chosen) - len(stale), len(chosen)))
        log("%d passed, %d failed, 0 skipped" % (len(chosen) - len(stale), len(stale)))
        return 1 if stale else 0
    data = os.path.abspath(os.path.join(ROOT, os.environ.get("DVR_DATA", "../shared/data")))
    if not os.path.isdir(data):
        log("mutants: warning: no data at %s: the suites skip what needs it, so fewer catches" % data)
    tree = os.path.join(ROOT, "build", "mutants", "tree")
    start = time.time()
    log("mutants: copying the tree to %s" % os.path.relpath(tree, ROOT))
    copy_tree(tree, head)
    pristine = {}
    for m in chosen:
        if m["file"] not in pristine:
            with open(os.path.join(tree, m["file"])) as f:
                pristine[m["file"]] = f.read()
    ok, out = build(tree, jobs)
    if not ok:
        log(out[-3000:])
        log("mutants: the unmutated tree does not build")
        return 1
    base = run_all(tree, data, jobs, timeout)
    bad = [s for s, r in base.items() if r["caught"]]
    if bad:
        log("mutants: the unmutated tree fails in %s: fix that first (%s)" % (
            ", ".join(bad), "; ".join("%s: %s" % (s, base[s]["why"]) for s in bad)))
        for s in bad:
            if base[s].get("detail"):
                log(base[s]["detail"])
        return 1
    log("mutants: unmutated: every suite passes (%d checks, %.0f s)" % (
        sum(r.get("passed", 0) for r in base.values()), time.time() - start))
    rows, failures = [], 0
    for k, m in enumerate(chosen):
        t0 = time.time()
        text, why = apply(tree, m)
        if text is None:
            rows.append((m, None, "does not apply: " + why))
            failures += 1
            log("[%d/%d] %s: DOES NOT APPLY: %s" % (k + 1, len(chosen), m["name"], why))
            continue
        path = os.path.join(tree, m["file"])
        with open(path, "w") as f:
            f.write(text)
        ok, out = build(tree, jobs)
        if not ok:
            rows.append((m, None, "does not compile"))
            failures += 1
            log("[%d/%d] %s: DOES NOT COMPILE\n%s" % (k + 1, len(chosen), m["name"], out[-2000:]))
        else:
            res = run_all(tree, data, jobs, timeout)
            caught = [s for s in SUITES + [CLI] if res[s]["caught"]]
            rows.append((m, res, None))
            if not caught:
                failures += 1
            log("[%d/%d] %s: %s (%.0f s)" % (k + 1, len(chosen), m["name"],
                                             "caught by " + ", ".join(caught) if caught else "SURVIVED",
                                             time.time() - t0))
        with open(path, "w") as f:
            f.write(pristine[m["file"]])
    write_table(rows, names, time.time() - start)
    log("mutants: %d mutations, %d caught, %d not (%.0f s in all)" % (
        len(rows), len(rows) - failures, failures, time.time() - start))
    return 1 if failures else 0


def write_table(rows, names, seconds):
    short = lambda s: s.replace("test_", "")
    lines = ["# Mutation testing", "",
             "Written by `make mutants` (tests/mutants.py): each row is one small bug put into",
             "the code, every suite rebuilt (optimised) and run; \"caught by\" lists the suites that",
             "failed on it, with how they failed. A row with no suite would be a claim no test",
             "guards. The run took %.0f s." % seconds, "",
             "| # | mutation | file | the claim it breaks | caught by |", "|---:|---|---|---|---|"]
    for k, (m, res, err) in enumerate(rows):
        if err:
            cell = "**" + err + "**"
        else:
            got = ["%s (%s)" % (short(s), res[s]["why"]) for s in SUITES + [CLI] if res[s]["caught"]]
            cell = ", ".join(got) if got else "**survived**"
        lines.append("| %d | `%s` | %s | %s | %s |" % (k + 1, m["name"], m["file"], m["claim"], cell))
    out = os.path.join(ROOT, "tests", "mutants.md") if not names else \
        os.path.join(ROOT, "build", "mutants", "partial.md")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    log("mutants: wrote %s" % os.path.relpath(out, ROOT))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
