#!/bin/sh
# test_cli.sh - the command-line renderer, end to end.
#   sh tests/test_cli.sh build/dvr        (from the repository root)
# Data from ../shared/data (or $DVR_DATA); tests that need it skip without it,
# each skip counting the checks it leaves out (and where the data is there, a
# block checks that it ran that many, so the counts stay true).
# Prints one line per failure or skip, then "N passed, M failed, K skipped".

DVR=${1:-build/dvr}
DATA=${DVR_DATA:-../shared/data}
T=$(mktemp -d "${TMPDIR:-/tmp}/dvr_cli.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
pass=0
fail=0
skipped=0

ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
# skip N WHY: N checks not run
skip() { n=$1; shift; skipped=$((skipped + n)); echo "skip: $n checks: $*"; }
checks() { echo $((pass + fail)); }
# block_ran START N LABEL: the block that began at check count START ran N
# checks, the number its skip branch gives (one more check itself)
block_ran() {
    got=$(( $(checks) - $1 ))
    if [ "$got" -eq "$2" ]; then ok; else bad "$3: ran $got checks, but its skip counts $2: update the count"; fi
}

# run EXPECTED_STATUS ARGS...: runs dvr with stdout/stderr in $T/out, $T/err
# and checks the status. Statuses above 128 (a signal) always fail.
run() {
    want=$1
    shift
    "$DVR" "$@" >"$T/out" 2>"$T/err"
    got=$?
    if [ "$got" -ne "$want" ]; then
        bad "dvr $* -> status $got, expected $want; stderr: $(head -c 300 "$T/err")"
        return 1
    fi
    return 0
}

# err_is PATTERN LABEL: stderr is exactly one line, starts "dvr: " and
# contains PATTERN (fixed string).
err_is() {
    lines=$(wc -l <"$T/err")
    if [ "$lines" -ne 1 ] || ! grep -q '^dvr: ' "$T/err" || ! grep -qF -- "$1" "$T/err"; then
        bad "$2: stderr should be one 'dvr: ...' line with '$1', got: $(head -c 300 "$T/err")"
    else
        ok
    fi
}

size_of() { wc -c <"$1" | tr -d ' '; }

is_png() { [ -f "$1" ] && [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; }

if [ ! -x "$DVR" ] || [ -d "$DVR" ]; then
    echo "FAIL: $DVR is not an executable"
    echo "0 passed, 1 failed, 0 skipped"
    exit 1
fi
case $DVR in
    /*) ;;
    *) DVR=$(pwd)/$DVR ;;
esac

# ---- usage errors: status 2 and a message ----------------------------------
run 2 && err_is "--xyz" "no arguments"
run 2 --demo --frobnicate && err_is "unknown option '--frobnicate'" "unknown option"
run 2 --demo --size && err_is "--size needs a value" "missing value"
run 2 --demo --size 0x5 && err_is "--size" "--size 0x5"
run 2 --demo --size 64 && err_is "--size" "--size 64"
run 2 --demo --size 40000x10 && err_is "--size" "--size too large"
run 2 --demo --rotate 1,2 && err_is "--rotate" "--rotate 1,2"
run 2 --demo --rotate 1,2,3,4 && err_is "--rotate" "--rotate 1,2,3,4"
run 2 --demo --rotate 1,x,3 && err_is "--rotate" "--rotate 1,x,3"
run 2 --demo --scale 0 && err_is "--scale" "--scale 0"
run 2 --demo --scale nan && err_is "--scale" "--scale nan"
run 2 --demo --eye-distance -1 && err_is "--eye-distance" "--eye-distance -1"
run 2 --demo --restrict 0,0,0,1,1 && err_is "--restrict" "--restrict, 5 values"
run 2 --demo --restrict 1,0,0,0,1,1 && err_is "--restrict" "--restrict, X0 > X1"
run 2 --demo --background 2,0,0 && err_is "--background" "--background out of range"
run 2 --demo --opacity -1 && err_is "--opacity" "--opacity -1"
run 2 --demo --quiet=1 && err_is "--quiet takes no value" "flag with a value"
run 2 --demo stray && err_is "unexpected argument 'stray'" "positional argument"
run 2 --demo --xyz a.xyz && err_is "--demo" "--demo with --xyz"
run 2 --xyz a.xyz && err_is "--function x|y|z" "no scalar"
run 2 --xyz a.xyz --function nonsense && err_is "nonsense" "unknown function"
run 2 --xyz a.xyz --function density && err_is "--q" "derived function without --q"
run 2 --xyz a.xyz --function f2 && err_is "--f" "variable without --f"
run 2 --demo --p3d le,weird && err_is "--p3d" "bad --p3d"

# ---- help and version -------------------------------------------------------
if run 0 --help; then
    if grep -q -- "--xyz" "$T/out" && grep -q -- "--restrict" "$T/out" \
       && grep -q "density" "$T/out"; then ok; else bad "--help does not list the options"; fi
fi
# the option table: every option --help names is one the parser knows, and
# an unknown one is refused with or without '=VALUE'
run 2 --demo --frobnicate=3 && err_is "unknown option '--frobnicate'" "unknown option with a value"
if run 0 --help; then
    unknown=""
    for opt in $(grep -oE -- '--[a-z][a-z0-9-]*' "$T/out" | sort -u); do
        (cd "$T" && "$DVR" "$opt" >/dev/null 2>"$T/opt_err")   # --demo alone writes dvr.png
        if grep -q "unknown option" "$T/opt_err"; then unknown="$unknown $opt"; fi
    done
    if [ -z "$unknown" ]; then ok; else bad "--help names options the parser does not know:$unknown"; fi
fi
if run 0 --version; then
    if grep -q '^dvr [0-9]*\.[0-9]*\.[0-9]*$' "$T/out"; then ok; else bad "--version: $(cat "$T/out")"; fi
fi

# ---- errors in files: status 1 and a message naming the file ----------------
run 1 --xyz "$T/no_such_file.xyz" --function x && err_is "no_such_file.xyz" "missing --xyz"
printf 'not a plot3d file at all\n' >"$T/garbage.xyz"
run 1 --xyz "$T/garbage.xyz" --function x && err_is "garbage.xyz" "garbage --xyz"
: >"$T/empty.xyz"
run 1 --xyz "$T/empty.xyz" --function x && err_is "empty.xyz" "empty --xyz"
run 1 --demo --tf "$T/no_such.tf" --rgba "$T/x.rgba" && err_is "no_such.tf" "missing --tf"
printf '0 1 0 0 1\nthis is not a point\n' >"$T/bad.tf"
run 1 --demo --tf "$T/bad.tf" --rgba "$T/x.rgba" && err_is "bad.tf" "bad --tf"
run 1 --demo --out "$T/no_such_dir/x.png" && err_is "no_such_dir/x.png" "unwritable --out"

# ---- the demo: raw image size, PNG, stats ----------------------------------
if run 0 --demo --size 64x48 --rgba "$T/demo.rgba" --quiet; then
    n=$(size_of "$T/demo.rgba")
    if [ "$n" -eq $((64 * 48 * 16)) ]; then ok; else bad "--rgba wrote $n bytes, expected $((64 * 48 * 16))"; fi
fi
# the PNG encoder: decoded by the standard library (tests/png_check.py: zlib's inflate, the PNG row
# filters, the chunk CRCs) into exactly the bytes the raw float image converts to, in one deflate
# piece or several joined (threads), RGB and RGBA
for t in 1 3 7; do
    if run 0 --demo --size 300x200 --threads $t --out "$T/enc.png" --rgba "$T/enc.rgba" --quiet \
        && python3 "$(dirname "$0")/png_check.py" "$T/enc.png" "$T/enc.rgba" 300 200 >"$T/enc_out" 2>&1; then ok
    else bad "PNG on $t threads does not decode to the image: $(cat "$T/enc_out")"; fi
done
if run 0 --demo --size 257x190 --threads 4 --background none --out "$T/enc.png" --rgba "$T/enc.rgba" --quiet \
    && python3 "$(dirname "$0")/png_check.py" "$T/enc.png" "$T/enc.rgba" 257 190 --alpha >"$T/enc_out" 2>&1; then ok
else bad "RGBA PNG does not decode to the image: $(cat "$T/enc_out")"; fi

# the default output: dvr.png in the current directory, unless --rgba alone
mkdir "$T/cwd"
if (cd "$T/cwd" && "$DVR" --demo --size 16x16 --rgba x.rgba --quiet) && [ ! -e "$T/cwd/dvr.png" ]; then
    ok
else
    bad "--rgba alone: failed or also wrote dvr.png"
fi
if (cd "$T/cwd" && "$DVR" --demo --size 16x16 --quiet) && is_png "$T/cwd/dvr.png"; then
    ok
else
    bad "no --out and no --rgba: dvr.png not written"
fi
if run 0 --demo --size 80x60 --out "$T/demo.png" --quiet; then
    if is_png "$T/demo.png"; then ok; else bad "--demo --out did not write a PNG"; fi
fi
if run 0 --demo --size 80x60 --out "$T/demo2.png" --stats "$T/stats.json" --quiet; then
    if ! command -v python3 >/dev/null 2>&1; then
        skip 2 "no python3: --stats JSON not checked"
    elif python3 -m json.tool "$T/stats.json" >/dev/null 2>"$T/json_err"; then
        ok
        if python3 - "$T/stats.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
top = ["width", "height", "polygons_total", "polygons_in_ybuckets", "polygons_behind_eye",
       "fragments", "segments", "pixels_terminated", "seconds", "peak_bytes", "scene", "inputs"]
missing = [k for k in top if k not in d]
missing += ["seconds." + k for k in ["transform", "ybuckets", "scanlines", "total"]
            if k not in d.get("seconds", {})]
missing += ["scene." + k for k in ["vertices", "cells", "hole_cells", "invalid_cells",
            "polygons", "bytes"] if k not in d.get("scene", {})]
if missing:
    print("missing: " + ", ".join(missing)); sys.exit(1)
if d["width"] != 80 or d["height"] != 60:
    print("size %sx%s, expected 80x60" % (d["width"], d["height"])); sys.exit(1)
if d["scene"]["vertices"] <= 0 or d["polygons_total"] <= 0:
    print("empty scene"); sys.exit(1)
job, mem = d.get("job", {}), d.get("memory", {})
missing = [k for k in ["read", "derive", "scene", "kdtree", "models", "preview_render", "preview_written_at",
                       "render", "write", "total"] if k not in job]
missing += ["memory." + k for k in ["inputs", "scalars", "scene", "kdtree", "models", "render_peak", "image",
                                    "peak_rss"] if k not in mem]
if missing:
    print("missing job/memory: " + ", ".join(missing)); sys.exit(1)
if not (0 < job["render"] <= job["total"]) or mem["image"] != 80 * 60 * 16 or mem["peak_rss"] <= mem["image"]:
    print("job/memory: render %s of total %s s, image %s bytes, peak %s" % (job["render"], job["total"],
          mem["image"], mem["peak_rss"])); sys.exit(1)
if mem["kdtree"] != 0 or job["kdtree"] != 0:
    print("a render of the whole scene built the tree"); sys.exit(1)
EOF
        then ok; else bad "--stats JSON lacks fields"; fi
    else
        bad "--stats is not valid JSON: $(head -c 300 "$T/json_err")"
    fi
fi
if run 0 --demo --info; then
    if grep -q "bounds" "$T/out" && grep -q "scalar" "$T/out"; then ok; else bad "--demo --info: $(cat "$T/out")"; fi
fi
# rows bottom to top, premultiplied, finite, alpha in [0, 1]
if ! command -v python3 >/dev/null 2>&1; then
    skip 1 "no python3: --rgba values not checked"
elif [ ! -f "$T/demo.rgba" ]; then
    bad "--demo --rgba wrote no file to check"
else
    if python3 - "$T/demo.rgba" <<'EOF'
import math, struct, sys
data = open(sys.argv[1], "rb").read()
v = struct.unpack("<%df" % (len(data) // 4), data)
bad = 0
for p in range(0, len(v), 4):
    r, g, b, a = v[p:p + 4]
    if not all(math.isfinite(c) for c in (r, g, b, a)) or a < 0 or a > 1.0001 \
       or max(r, g, b) > a + 1e-4:
        bad += 1
if bad or max(v[3::4]) <= 0:
    print("%d bad pixels, max alpha %g" % (bad, max(v[3::4]))); sys.exit(1)
EOF
    then ok; else bad "--rgba values are not premultiplied RGBA in [0, 1]"; fi
fi

# ---- the blunt fin ----------------------------------------------------------
XYZ=$DATA/bluntfin/bluntfinxyz.bin
Q=$DATA/bluntfin/bluntfinq.bin
if [ -f "$XYZ" ] && [ -f "$Q" ]; then
    b0=$(checks)
    if run 0 --xyz "$XYZ" --q "$Q" --rotate -90,-10,0 --size 200x200 --out "$T/fin.png" --quiet; then
        if is_png "$T/fin.png"; then ok; else bad "blunt fin: no PNG"; fi
    fi
    if run 0 --xyz "$XYZ" --q "$Q" --info; then
        if grep -q "40 x 32 x 32" "$T/out"; then ok; else bad "blunt fin --info: $(cat "$T/out")"; fi
    fi
    run 0 --xyz "$XYZ" --function z --size 32x32 --rgba "$T/finz.rgba" --quiet && ok
    run 0 --xyz "$XYZ" --q "$Q" --function mach --size 32x32 --rgba "$T/finm.rgba" --quiet && ok
    run 1 --xyz "$XYZ" --q "$XYZ" --size 32x32 --quiet && err_is "bluntfinxyz.bin" "XYZ given as Q"
    C=$DATA/combustor/combq.bin
    if [ -f "$C" ]; then
        run 1 --xyz "$XYZ" --q "$C" --size 32x32 --quiet && err_is "combq.bin" "Q of another grid"
    else
        skip 1 "no $C: a Q of another grid not tried"
    fi
    block_ran "$b0" 6 "the blunt fin block"
else
    skip 7 "no $XYZ: blunt fin renders not run"
fi
M=$DATA/plot3d_multiblock_bluntfin
if [ -f "$M/multi-bin.xyz" ] && [ -f "$M/multi-bin.q" ]; then
    b0=$(checks)
    if run 0 --xyz "$M/multi-bin.xyz" --q "$M/multi-bin.q" --info; then
        if grep -q "block 2" "$T/out"; then ok; else bad "multi-block --info: $(cat "$T/out")"; fi
    fi
    run 0 --xyz "$M/multi-bin.xyz" --q "$M/multi-bin.q" --size 48x48 --rgba "$T/multi.rgba" --quiet && ok
    if [ -f "$M/multi-bin.f" ]; then
        run 0 --xyz "$M/multi-bin.xyz" --f "$M/multi-bin.f" --size 48x48 --rgba "$T/multif.rgba" --quiet && ok
        run 1 --xyz "$M/multi-bin.xyz" --f "$M/multi-bin.f" --function f999 --size 8x8 --quiet \
            && err_is "f999" "function variable out of range"
    else
        skip 2 "no $M/multi-bin.f: function-file renders not run"
    fi
    block_ran "$b0" 4 "the multi-block block"
else
    skip 5 "no $M: multi-block renders not run"
fi

# ---- mesh files: --vtk, --off, --ugrid, --surface, --threads --------------------
# a cube of 6 tetrahedra (tet OFF), a hexahedron and a wedge (VTK), a triangle (OFF)
cat >"$T/cube.off" <<'EOF_OFF'
8 6
0 0 0 0.5
1 0 0 1.5
0 1 0 2.5
1 1 0 3.5
0 0 1 4.5
1 0 1 5.5
0 1 1 6.5
1 1 1 7.5
0 1 3 7
0 3 2 7
0 2 6 7
0 6 4 7
0 4 5 7
0 5 1 7
EOF_OFF
cat >"$T/hex.vtk" <<'EOF_VTK'
# vtk DataFile Version 2.0
a hexahedron and a wedge
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 10 float
0 0 0  1 0 0  1 1 0  0 1 0
0 0 1  1 0 1  1 1 1  0 1 1
0 0 2  1 0 2
CELLS 2 16
8 0 1 2 3 4 5 6 7
6 4 5 6 7 8 9
CELL_TYPES 2
12
13
POINT_DATA 10
SCALARS s float
LOOKUP_TABLE default
0 1 2 3 4 5 6 7 8 9
EOF_VTK
printf 'OFF\n3 1 0\n0 0 0.5\n1 0 0.5\n0 1 0.5\n3 0 1 2\n' >"$T/tri.off"
if run 0 --off "$T/cube.off" --size 32x24 --rgba "$T/off.rgba" --quiet; then
    n=$(size_of "$T/off.rgba")
    if [ "$n" -eq $((32 * 24 * 16)) ]; then ok; else bad "--off: --rgba wrote $n bytes"; fi
fi
if run 0 --vtk "$T/hex.vtk" --size 40x40 --out "$T/hex.png" --quiet; then
    if is_png "$T/hex.png"; then ok; else bad "--vtk: no PNG"; fi
fi
run 0 --vtk "$T/hex.vtk" --array s --surface "$T/tri.off" --surface-color 1,0,0,0.5 \
    --off "$T/cube.off" --size 24x24 --rgba "$T/all.rgba" --quiet && ok
if run 0 --vtk "$T/hex.vtk" --off "$T/cube.off" --surface "$T/tri.off" --info; then
    if grep -q "3 grids" "$T/out" && grep -q "UNSTRUCTURED_GRID" "$T/out" \
       && grep -q "tet OFF" "$T/out"; then ok; else bad "meshes --info: $(cat "$T/out")"; fi
fi
if run 0 --vtk "$T/hex.vtk" --size 16x16 --rgba "$T/st.rgba" --stats "$T/mstats.json" --quiet; then
    if grep -q '"meshes"' "$T/mstats.json" && grep -q '"threads"' "$T/mstats.json"; then ok
    else bad "--stats lacks meshes/threads"; fi
fi
# the same image whatever the thread count
for args in "--off $T/cube.off" "--vtk $T/hex.vtk --surface $T/tri.off" "--demo"; do
    # shellcheck disable=SC2086
    if run 0 $args --size 64x48 --rotate 30,20,0 --threads 1 --rgba "$T/t1.rgba" --quiet \
       && run 0 $args --size 64x48 --rotate 30,20,0 --threads 2 --rgba "$T/t2.rgba" --quiet \
       && run 0 $args --size 64x48 --rotate 30,20,0 --threads 7 --rgba "$T/t7.rgba" --quiet; then
        if cmp -s "$T/t1.rgba" "$T/t2.rgba" && cmp -s "$T/t1.rgba" "$T/t7.rgba"; then ok
        else bad "$args: --threads 1, 2 and 7 give different images"; fi
    fi
done
# bad files: status 1, one message naming the file
head -n 5 "$T/cube.off" >"$T/short.off"
run 1 --off "$T/short.off" --quiet && err_is "short.off" "truncated tet OFF"
sed 's/^13$/5/' "$T/hex.vtk" >"$T/tri_cell.vtk"
run 1 --vtk "$T/tri_cell.vtk" --quiet && err_is "type 5 (triangle)" "unsupported VTK cell type"
sed 's/^6 4 5 6 7 8 9$/6 4 5 6 7 8 10/' "$T/hex.vtk" >"$T/index.vtk"
run 1 --vtk "$T/index.vtk" --quiet && err_is "index.vtk" "VTK index out of range"
run 1 --vtk "$T/hex.vtk" --array nosuch --quiet && err_is "nosuch" "VTK array not there"
run 1 --vtk "$T/no_such.vtk" --quiet && err_is "no_such.vtk" "missing --vtk"
printf '3 0 0 1 0 0 0\n0 0 0\n1 0 0\n0 1 0\n1 2 3 4\n' >"$T/bad.ugrid"
run 1 --ugrid "$T/bad.ugrid" --quiet && err_is "bad.ugrid" "UGRID index out of range"
run 1 --surface "$T/hex.vtk" --quiet && err_is "POLYDATA" "a volume as --surface"
run 1 --surface "$T/garbage.xyz" --quiet && err_is "garbage.xyz" "garbage --surface"
# usage
run 2 --array s --vtk "$T/hex.vtk" && err_is "--array" "--array before --vtk"
run 2 --off "$T/cube.off" --ugrid-scalar x && err_is "--ugrid-scalar" "--ugrid-scalar after --off"
run 2 --ugrid "$T/bad.ugrid" --ugrid-scalar w && err_is "--ugrid-scalar" "--ugrid-scalar w"
run 2 --surface "$T/tri.off" --surface-color 1,0,0 && err_is "--surface-color" "3 colour values"
run 2 --surface "$T/tri.off" --surface-color 1,0,0,2 && err_is "--surface-color" "colour > 1"
run 2 --demo --threads 0 && err_is "--threads" "--threads 0"
run 2 --demo --threads 257 && err_is "--threads" "--threads 257"
run 2 --demo --threads two && err_is "--threads" "--threads two"
run 2 --vtk "$T/hex.vtk" --function density && err_is "--function" "--function without --xyz"
run 2 --demo --vtk "$T/hex.vtk" && err_is "--demo" "--demo with --vtk"
if run 0 --help; then
    if grep -q -- "--vtk" "$T/out" && grep -q -- "--ugrid-scalar" "$T/out" \
       && grep -q -- "--surface-color" "$T/out" && grep -q -- "--threads" "$T/out"; then ok
    else bad "--help does not list the mesh options"; fi
fi
# the real meshes
P=$DATA/post_tetra_vtk/post.vtk
if [ -f "$P" ]; then
    b0=$(checks)
    if run 0 --vtk "$P" --rotate -60,20,0 --size 64x64 --out "$T/post.png" --quiet; then
        if is_png "$T/post.png"; then ok; else bad "post.vtk: no PNG"; fi
    fi
    if run 0 --vtk "$P" --info; then
        if grep -q "8750 cells" "$T/out" && grep -q "Pressure" "$T/out"; then ok
        else bad "post.vtk --info: $(cat "$T/out")"; fi
    fi
    block_ran "$b0" 2 "the post.vtk block"
else
    skip 3 "no $P: post.vtk not rendered"
fi
U=$DATA/bullet_ugrid/bullet-inviscid.ugrid
if [ -f "$U" ]; then
    if run 0 --ugrid "$U" --ugrid-scalar z --info; then
        if grep -q "76096 tetrahedra" "$T/out"; then ok; else bad "bullet --info: $(cat "$T/out")"; fi
    fi
else
    skip 1 "no $U: the bullet not read"
fi

# ---- previews: --preview ERR [--refine] -------------------------------------
run 2 --demo --preview && err_is "--preview needs a value" "preview without a value"
run 2 --demo --preview -0.1 && err_is "--preview: expected an acceptable error >= 0" "negative preview error"
run 2 --demo --preview nan && err_is "--preview: expected an acceptable error >= 0" "NaN preview error"
run 2 --demo --refine && err_is "--refine needs --preview ERR" "refine without preview"
run 2 --demo --preview-mode models && err_is "need --preview ERR" "preview mode without preview"
run 2 --demo --preview 0.1 --preview-mode fast && err_is "--preview-mode: expected mixed or models" "bad preview mode"
run 2 --demo --preview 0.1 --preview-box 0 && err_is "--preview-box: expected pixels" "bad preview box"
run 2 --demo --preview 0.1 --preview-measure loud && err_is "--preview-measure: expected scalar or optical" "bad preview measure"
run 2 --demo --preview-measure optical && err_is "need --preview ERR" "preview measure without preview"
if run 0 --demo --size 64x48 --quiet --preview 0.05 --preview-measure optical --stats "$T/o.json" --out "$T/o.png"; then
    if grep -q '"measure": "optical"' "$T/o.json" && is_png "$T/o.png"; then ok; else bad "--preview-measure optical: stats or PNG"; fi
fi
# the preview alone: one image, with the preview's counts in the stats
if run 0 --demo --size 64x48 --quiet --preview 0.2 --out "$T/p.png" --rgba "$T/p.rgba" --stats "$T/p.json"; then
    if is_png "$T/p.png" && [ "$(size_of "$T/p.rgba")" -eq $((64 * 48 * 16)) ]; then ok; else bad "--preview: outputs"; fi
    if grep -q '"preview": {"mode": "mixed", "measure": "scalar", "error": 0.2' "$T/p.json" && ! grep -q '"nodes_modelled": 0,' "$T/p.json"
    then ok; else bad "--preview: stats should name the preview and model some nodes: $(grep preview "$T/p.json")"; fi
    if [ ! -e "$T/p-preview.png" ]; then ok; else bad "--preview without --refine wrote a -preview file"; fi
fi
# at error 0 the mixed preview is the full render, byte for byte
if run 0 --demo --size 64x48 --quiet --rgba "$T/full.rgba" && run 0 --demo --size 64x48 --quiet --preview 0 --rgba "$T/p0.rgba"; then
    if cmp -s "$T/full.rgba" "$T/p0.rgba"; then ok; else bad "--preview 0 differs from the full render"; fi
fi
# --refine: the preview under NAME-preview.EXT, then the full image under the names given
if run 0 --demo --size 64x48 --quiet --preview 0.2 --refine --out "$T/r.png" --rgba "$T/r.rgba" --stats "$T/r.json"; then
    if is_png "$T/r-preview.png" && is_png "$T/r.png" && [ -f "$T/r-preview.json" ]; then ok
    else bad "--refine: expected r-preview.png, r-preview.json and r.png"; fi
    if cmp -s "$T/r.rgba" "$T/full.rgba"; then ok; else bad "--refine: the final image is not the full render"; fi
    if cmp -s "$T/r-preview.rgba" "$T/p.rgba"; then ok; else bad "--refine: the preview differs from --preview alone"; fi
    if grep -q '"preview"' "$T/r-preview.json" && ! grep -q '"preview"' "$T/r.json"; then ok
    else bad "--refine: only the preview's stats should carry the preview block"; fi
    # the preview written before the full image: its time within the job's, and the tree built for it
    if command -v python3 >/dev/null 2>&1; then
        if python3 -c "
import json, sys
d = json.load(open(sys.argv[1]))['job']
sys.exit(0 if 0 < d['preview_written_at'] < d['total'] and d['kdtree'] > 0 and d['models'] > 0 else 1)" "$T/r.json"
        then ok; else bad "--refine: the job's preview_written_at, kdtree and models: $(grep job "$T/r.json")"; fi
    else skip 1 "no python3: --refine job times not checked"; fi
fi
if run 0 --demo --size 64x48 --quiet --preview 0.1 --preview-mode models --preview-box 16 --out "$T/m.png"; then
    if is_png "$T/m.png"; then ok; else bad "--preview-mode models: no PNG"; fi
fi

# --colormap over --range, --tf-out: the written function renders the same image; viridis starts at
# its published first entry (0.267004, 0.004874, 0.329415) at LO
if run 0 --demo --size 64x48 --quiet --colormap viridis --range 0.1,0.9 --tf-out "$T/cm.tf" --rgba "$T/cm.rgba"; then
    if run 0 --demo --size 64x48 --quiet --tf "$T/cm.tf" --rgba "$T/cm2.rgba" && cmp -s "$T/cm.rgba" "$T/cm2.rgba"; then ok
    else bad "--tf-out: rendering the written transfer function gives another image"; fi
    first=$(grep -v '^#' "$T/cm.tf" | awk '$1 >= 0.1 { print; exit }')
    if echo "$first" | awk '{ d = ($2 - 0.267004)^2 + ($3 - 0.004874)^2 + ($4 - 0.329415)^2; exit !($1 == 0.1 && d < 1e-6) }'; then ok
    else bad "--colormap viridis --range 0.1,0.9: the point at 0.1 is '$first'"; fi
fi
if run 2 --demo --colormap jet; then
    if grep -q "unknown map 'jet'" "$T/err" && grep -q viridis "$T/err"; then ok; else bad "--colormap jet: $(cat "$T/err")"; fi
fi
if run 2 --demo --colormap viridis --range 1,0; then ok; fi
# --background none: an RGBA PNG (colour type 6 in its header), its alpha the image's
if run 0 --demo --size 64x48 --quiet --background none --out "$T/t.png"; then
    if [ "$(od -An -tu1 -j25 -N1 "$T/t.png" | tr -d ' ')" = 6 ]; then ok; else bad "--background none: not an RGBA PNG"; fi
fi

# ---- ParaView presets: --tf FILE.json, --opacity-unit, --tf-preset, --tf-out ------------------
PRESETS=$(cd "$(dirname "$0")" && pwd)/presets.json
# the written function renders the image of the preset; it spans --range, ends at the last colour,
# and its last tau is -ln(1 - 0.5)/U for the last opacity 0.5
if run 0 --demo --size 64x48 --quiet --tf "$PRESETS" --range 2,6 --opacity-unit 0.25 --tf-out "$T/p.tf" --rgba "$T/p.rgba"; then
    if run 0 --demo --size 64x48 --quiet --tf "$T/p.tf" --rgba "$T/p2.rgba" && cmp -s "$T/p.rgba" "$T/p2.rgba"; then ok
    else bad "--tf-out of a preset: rendering the written function gives another image"; fi
    if grep -v '^#' "$T/p.tf" | head -1 | awk '{ exit !($1 == 2 && $2 == 0.23 && $3 == 0.299 && $4 == 0.754 && $5 == 0) }'; then ok
    else bad "--tf preset --range 2,6: first point '$(grep -v '^#' "$T/p.tf" | head -1)'"; fi
    if tail -1 "$T/p.tf" | awk '{ t = -log(0.5) / 0.25; exit !($1 == 6 && $2 == 0.706 && $4 == 0.15 && ($5 - t)^2 < 1e-20) }'; then ok
    else bad "--tf preset --opacity-unit 0.25: last point '$(tail -1 "$T/p.tf")'"; fi
    if [ "$(grep -vc '^#' "$T/p.tf")" -gt 20 ]; then ok; else bad "--tf preset: only $(grep -vc '^#' "$T/p.tf") points (not resampled?)"; fi
fi
# --opacity-unit U: tau is proportional to 1/U
if run 0 --demo --size 8x8 --quiet --tf "$PRESETS" --opacity-unit 0.5 --tf-out "$T/u.tf" --rgba "$T/x.rgba"; then
    if paste "$T/u.tf" "$T/p.tf" | grep -v '^#' | awk '{ if ($10 > 0 && ($5 * 2 - $10)^2 > 1e-20 * $10^2) bad = 1 } END { exit bad }'; then ok
    else bad "--opacity-unit 0.5 against 0.25: tau not halved"; fi
fi
# without --opacity-unit: ParaView's default, the bounding box diagonal over the cube root of the cells
if run 0 --demo --info && grep -q 'bounds:' "$T/out"; then
    unit=$(awk '/ cells /{ for (i = 1; i <= NF; i++) if ($(i + 1) ~ /^cells/) c = $i } /bounds:/{ gsub(/[\[\],]/, " "); d = ($4 - $3)^2 + ($7 - $6)^2 + ($10 - $9)^2 } END { printf "%.17g", sqrt(d) / exp(log(c) / 3) }' "$T/out")
    if run 0 --demo --size 8x8 --quiet --tf "$PRESETS" --tf-out "$T/d.tf" --rgba "$T/x.rgba"; then
        if tail -1 "$T/d.tf" | awk -v u="$unit" '{ t = -log(0.5) / u; exit !(u > 0 && ($5 - t)^2 < 1e-8 * t^2) }'; then ok
        else bad "default --opacity-unit: last tau $(tail -1 "$T/d.tf" | awk '{print $5}'), expected -ln(0.5)/$unit"; fi
    fi
fi
# --tf-preset picks by Name; a preset recognised by its first character whatever the file is called
if run 0 --demo --size 8x8 --quiet --tf "$PRESETS" --tf-preset Rainbow --range 0,1 --tf-out "$T/r.tf" --rgba "$T/x.rgba"; then
    if grep -v '^#' "$T/r.tf" | head -1 | awk '{ exit !($1 == 0 && $2 == 0 && $3 == 0 && $4 == 1) }'; then ok
    else bad "--tf-preset Rainbow: first point '$(grep -v '^#' "$T/r.tf" | head -1)'"; fi
fi
cp "$PRESETS" "$T/presets.txt"
if run 0 --demo --size 8x8 --quiet --tf "$T/presets.txt" --range 2,6 --opacity-unit 0.25 --tf-out "$T/c.tf" --rgba "$T/x.rgba"; then
    if cmp -s "$T/c.tf" "$T/p.tf"; then ok; else bad "a preset named .txt: not read as the same preset"; fi
fi
run 1 --demo --tf "$PRESETS" --tf-preset Jet --rgba "$T/x.rgba" && err_is "no preset named 'Jet'" "--tf-preset Jet"
# errors: one line naming the file, the place and what is wrong
printf '[{"RGBPoints": [0, 0, 0, 1,\n  1, NaN, 0, 0]}]\n' >"$T/nan.json"
run 1 --demo --tf "$T/nan.json" --rgba "$T/x.rgba" && err_is "nan.json: line 2, column 6: \"RGBPoints\"[5] (point 2) is NaN" "preset with NaN"
printf '{"RGBPoints": [0, 0, 0, 1, 1, 1]}' >"$T/odd.json"
run 1 --demo --tf "$T/odd.json" --rgba "$T/x.rgba" && err_is "odd.json: line 1, column 15: \"RGBPoints\" has 6 numbers, not a multiple of 4" "preset of odd length"
printf '{"Points": [0, 0, 0.5, 0]}' >"$T/none.json"
run 1 --demo --tf "$T/none.json" --rgba "$T/x.rgba" && err_is "none.json: line 1, column 1: the preset has no \"RGBPoints\"" "preset without RGBPoints"
printf '{"RGBPoints": [1, 0, 0, 1, 0, 1, 0, 0]}' >"$T/dec.json"
run 1 --demo --tf "$T/dec.json" --rgba "$T/x.rgba" && err_is "dec.json: line 1, column 28: \"RGBPoints\" point 2: x = 0 is below the previous point's 1" "decreasing preset"
printf '{"ColorSpace": "Rainbow", "RGBPoints": [0, 0, 0, 1]}' >"$T/cs.json"
run 1 --demo --tf "$T/cs.json" --rgba "$T/x.rgba" && err_is "cs.json: line 1, column 16: unknown \"ColorSpace\" 'Rainbow'" "unknown colour space"
printf '{"RGBPoints": [0, 0, 0, 1],}' >"$T/comma.json"
run 1 --demo --tf "$T/comma.json" --rgba "$T/x.rgba" && err_is "comma.json: line 1, column 28: expected a key" "bad JSON"
# --opacity-unit and --tf-preset belong to presets
run 2 --demo --opacity-unit 0 && err_is "--opacity-unit: expected a number > 0" "--opacity-unit 0"
run 2 --demo --opacity-unit 0.5 --rgba "$T/x.rgba" && err_is "--opacity-unit and --tf-preset need --tf FILE.json" "--opacity-unit without --tf"
run 2 --demo --tf "$T/p.tf" --opacity-unit 0.5 --rgba "$T/x.rgba" && err_is "is a text transfer function" "--opacity-unit with a text --tf"
run 2 --demo --tf "$T/p.tf" --tf-preset X --rgba "$T/x.rgba" && err_is "need a ParaView preset" "--tf-preset with a text --tf"

echo "$pass passed, $fail failed, $skipped skipped"
[ "$fail" -eq 0 ]
