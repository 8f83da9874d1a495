#!/bin/sh
# test_mpi.sh - tools/dvr_mpi.h on 1, 2, 3, 4, 5 and 8 ranks (build/test_mpi under mpirun,
# oversubscribed: more ranks than cores is fine for correctness), then under AddressSanitizer on 3.
#   sh tests/test_mpi.sh build
# Prints each run's summary, then "N passed, M failed, K skipped" over all of them.
B=${1:-build}
pass=0; fail=0; skipped=0
if ! command -v mpirun >/dev/null 2>&1 || [ ! -x "$B/test_mpi" ]; then
    echo "skip: no mpirun or no $B/test_mpi: install libopenmpi-dev and openmpi-bin, run make"
    echo "0 passed, 0 failed, 1 skipped"; exit 0
fi
root=""
[ "$(id -u)" = 0 ] && root="--allow-run-as-root"
# more ranks than cores; no single-copy shared memory (containers often forbid it: ptrace)
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
for n in 1 2 3 4 5 8; do
    out=$(OMPI_MCA_rmaps_base_oversubscribe=1 timeout 300 mpirun $root --oversubscribe -n $n "$B/test_mpi" 2>&1); rc=$?
    printf '%s\n' "$out" | grep -v '^$' | tail -n 12
    line=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
    if [ -z "$line" ]; then echo "FAIL: $n ranks: no summary (status $rc)"; fail=$((fail + 1)); continue; fi
    p=$(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')
    f=$(echo "$line" | sed -E 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/')
    s=$(echo "$line" | sed -nE 's/.* ([0-9]+) skipped.*/\1/p')
    [ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && { echo "FAIL: $n ranks: status $rc"; f=1; }
    pass=$((pass + p)); fail=$((fail + f)); skipped=$((skipped + ${s:-0}))
done
# the same under AddressSanitizer and UBSan on 3 ranks (MPI's own allocations are not ours to free)
if [ -x "$B/asan/test_mpi" ]; then
    out=$(ASAN_OPTIONS=detect_leaks=0 timeout 600 mpirun $root --oversubscribe -n 3 "$B/asan/test_mpi" 2>&1); rc=$?
    line=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
    if [ "$rc" -eq 0 ] && [ -n "$line" ] && ! printf '%s\n' "$out" | grep -q -E 'ERROR: AddressSanitizer|runtime error'; then
        pass=$((pass + 1))
    else fail=$((fail + 1)); echo "FAIL: $B/asan/test_mpi on 3 ranks: $(printf '%s\n' "$out" | grep -E 'ERROR|runtime error|FAIL' | head -3)"; fi
else
    skipped=$((skipped + 1)); echo "skip: 1 check: no $B/asan/test_mpi"
fi
# build/dvr_mpi against build/dvr (exact rule, no early termination) on 1 to 4 ranks: the two
# overlapping blunt-fin blocks (perspective, orthographic, a restrict box), post.vtk, the bullet; then an error on every
# rank (a missing file) ends the run with status 1 and no hang.
DATA=${DVR_DATA:-../shared/data}
D=$DATA/plot3d_multiblock_bluntfin
# maxdiff A B: the largest difference of two raw float images (1 if their sizes differ or A is blank)
maxdiff() {
    python3 -c "import struct,sys
a=open(sys.argv[1],'rb').read(); b=open(sys.argv[2],'rb').read()
x=struct.unpack('%df'%(len(a)//4),a); y=struct.unpack('%df'%(len(b)//4),b)
print(max(abs(p-q) for p,q in zip(x,y)) if len(a)==len(b) and sum(x)>1 else 1)" "$1" "$2" 2>/dev/null || echo 1
}
close() { python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 1e-5 else 1)" "$1"; }
T=$(mktemp -d "${TMPDIR:-/tmp}/dvr_mpi.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
if [ -x "$B/dvr_mpi" ] && [ -f "$D/multi-bin.xyz" ]; then
    P3D="--xyz $D/multi-bin.xyz --q $D/multi-bin.q"
    for v in "$P3D --rotate -90,-10,0" "$P3D --rotate 30,40,0 --ortho" "$P3D --rotate -60,20,0 --restrict -1,0,0,4,6,4" \
             "--vtk $DATA/post_tetra_vtk/post.vtk --rotate 30,20,0" "--ugrid $DATA/bullet_ugrid/bullet-inviscid.ugrid --rotate 0,60,0" \
             "$P3D --rotate -90,-10,0 --tf $(cd "$(dirname "$0")" && pwd)/presets.json"; do
        "$B/dvr" $v --size 160x140 --transparency-epsilon -1 --rgba "$T/one" --quiet
        for n in 1 2 3 4; do
            timeout 120 mpirun $root --oversubscribe -n $n "$B/dvr_mpi" $v --size 160x140 --transparency-epsilon -1 \
                --rgba "$T/many" --quiet
            d=$(maxdiff "$T/one" "$T/many")
            if close "$d"; then pass=$((pass + 1))
            else fail=$((fail + 1)); echo "FAIL: dvr_mpi on $n ranks ($v) differs from dvr by $d"; fi
        done
    done
    # rebalanced twice by the measured times (a restrict box on one side: the ranks elsewhere idle),
    # still build/dvr's image
    v="$P3D --rotate -60,20,0 --restrict -1,0,0,4,6,4 --size 160x140 --transparency-epsilon -1"
    "$B/dvr" $v --rgba "$T/one" --quiet
    timeout 120 mpirun $root --oversubscribe -n 3 "$B/dvr_mpi" $v --rebalance 2 --rgba "$T/many" 2>"$T/out"
    d=$(maxdiff "$T/one" "$T/many")
    if close "$d" && [ "$(grep -c 'dvr_mpi: 3 ranks: rebalanced' "$T/out")" = 2 ]; then pass=$((pass + 1))
    else fail=$((fail + 1)); echo "FAIL: dvr_mpi --rebalance 2 on 3 ranks differs from dvr by $d: $(head -c 300 "$T/out")"; fi
    timeout 60 mpirun $root --oversubscribe -n 3 "$B/dvr_mpi" --xyz "$T/none.xyz" --function x --rgba "$T/x" >"$T/out" 2>&1
    rc=$?
    if [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] && grep -q "none.xyz" "$T/out"; then pass=$((pass + 1))
    else fail=$((fail + 1)); echo "FAIL: dvr_mpi with a missing file: status $rc: $(head -c 300 "$T/out")"; fi
else
    skipped=$((skipped + 26)); echo "skip: 26 checks: no $B/dvr_mpi or no $D"
fi
# the shuttle-sized set (9 overset grids, made by build/make_overset) on 8 ranks, against build/dvr, at
# 1024 x 1024 (a migration that misses the polygons nearest a box face showed there, not at 200 x 200)
if [ -x "$B/dvr_mpi" ] && [ -x "$B/make_overset" ] && "$B/make_overset" --preset shuttle --out "$T/sh" >/dev/null 2>&1; then
    printf '0.70 0.1 0.2 1.0 40\n0.97 0.0 0.7 1.0 4\n1.00 0.5 0.5 0.5 0\n1.03 1.0 0.8 0.1 4\n1.34 1.0 0.1 0.0 40\n' >"$T/sh.tf"
    set -- --xyz "$T/sh.xyz" --q "$T/sh.q" --tf "$T/sh.tf" --rotate -90,-10,0 --size 1024x1024 --transparency-epsilon -1 --quiet
    "$B/dvr" "$@" --rgba "$T/one"
    timeout 300 mpirun $root --oversubscribe -n 8 "$B/dvr_mpi" "$@" --threads 1 --rgba "$T/many"
    d=$(maxdiff "$T/one" "$T/many")
    if close "$d"; then pass=$((pass + 1))
    else fail=$((fail + 1)); echo "FAIL: dvr_mpi on 8 ranks differs from dvr on the shuttle-sized set by $d"; fi
    rm -f "$T/sh.xyz" "$T/sh.q"
else
    skipped=$((skipped + 1)); echo "skip: 1 check: no $B/dvr_mpi or $B/make_overset"
fi

# the MPI module from Fortran (tools/dvr_mpi.f90): its own checks, on 1 to 3 ranks
if [ -x "$B/fortran/test_mpi_f" ]; then
    for n in 1 2 3; do
        out=$(timeout 120 mpirun $root --oversubscribe -n $n "$B/fortran/test_mpi_f" 2>&1)
        line=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
        p=$(echo "$line" | sed -nE 's/^([0-9]+) passed.*/\1/p'); f=$(echo "$line" | sed -nE 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/p')
        if [ -n "$p" ] && [ "$f" -eq 0 ]; then pass=$((pass + p))
        else fail=$((fail + 1)); echo "FAIL: Fortran MPI test on $n ranks: $(printf '%s' "$out" | grep FAIL | head -3)"; fi
    done
else
    skipped=$((skipped + 1)); echo "skip: 1 check: no $B/fortran/test_mpi_f (needs mpifort and gfortran)"
fi

# the MPI time loop: runs, and writes its frames
if [ -x "$B/09_mpi_insitu" ]; then
    if timeout 120 mpirun $root --oversubscribe -n 2 "$B/09_mpi_insitu" --steps 40 --every 20 --frames "$T/f" \
        >"$T/o9" 2>&1 && [ -s "$T/f0001.png" ]; then pass=$((pass + 1))
    else fail=$((fail + 1)); echo "FAIL: 09_mpi_insitu: $(tail -c 300 "$T/o9")"; fi
else
    skipped=$((skipped + 1)); echo "skip: 1 check: no $B/09_mpi_insitu"
fi
echo "$pass passed, $fail failed, $skipped skipped"
[ "$fail" -eq 0 ]
