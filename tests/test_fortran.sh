#!/bin/sh
# test_fortran.sh - the Fortran module (tools/dvr.f90), end to end.
#   sh tests/test_fortran.sh build        (from the repository root, after make)
# The module's types against the C structs (every size and field offset), errors as Fortran
# strings, the blunt fin rendered from Fortran against the command line (byte for byte), and the
# Fortran time loop's updated scene against a new one (bit for bit). Needs gfortran; data from
# ../shared/data (or $DVR_DATA). Prints "N passed, M failed, K skipped".
B=${1:-build}
DATA=${DVR_DATA:-../shared/data}
T=$(mktemp -d "${TMPDIR:-/tmp}/dvr_fortran.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
pass=0; fail=0; skipped=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
skip() { n=$1; shift; skipped=$((skipped + n)); echo "skip: $n checks: $*"; }

if ! command -v "${FC:-gfortran}" >/dev/null 2>&1 || [ ! -x "$B/07_fortran" ]; then
    skip 7 "no Fortran compiler (${FC:-gfortran}) or no $B/07_fortran: install gfortran, run make"
    echo "$pass passed, $fail failed, $skipped skipped"; exit 0
fi

# 1. layouts: every struct's size and every field's offset, C against Fortran
"$B/fortran/layout_c" >"$T/c" && "$B/fortran/layout_f" >"$T/f"
if [ -s "$T/c" ] && cmp -s "$T/c" "$T/f"; then ok
else bad "the module's types differ from dvr.h's structs: $(diff "$T/c" "$T/f" | head -5 | tr '\n' ' ')"; fi

# 2. errors (the program prints its own count)
"$B/fortran/errors" >"$T/e" 2>&1; rc=$?
cat "$T/e" | grep FAIL
line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$T/e")
if [ "$rc" -eq 0 ] && [ -n "$line" ]; then ok; else bad "tests/fortran/errors: status $rc: $(tail -c 300 "$T/e")"; fi

# 3. the blunt fin from Fortran equals the command line's, byte for byte
if [ -f "$DATA/bluntfin/bluntfinxyz.bin" ]; then
    X=$DATA/bluntfin/bluntfinxyz.bin Q=$DATA/bluntfin/bluntfinq.bin
    if "$B/07_fortran" "$X" "$Q" "$T/f.rgba" 2>"$T/err"; then ok; else bad "07_fortran failed: $(cat "$T/err")"; fi
    if "$B/dvr" --xyz "$X" --q "$Q" --rotate -90,-10,0 --rgba "$T/c.rgba" --quiet; then ok; else bad "dvr failed"; fi
    if [ -s "$T/c.rgba" ] && cmp -s "$T/f.rgba" "$T/c.rgba"; then ok
    else bad "07_fortran's image differs from build/dvr's ($(cmp "$T/f.rgba" "$T/c.rgba" 2>&1 | head -1))"; fi
else
    skip 3 "no blunt fin in $DATA"
fi

# 4. the Fortran time loop: updated scenes render as new ones, with and without a moving grid
for m in "" --move; do
    if "$B/08_fortran_insitu" --steps 40 --every 20 --frames "$T/frame$m" --check $m >"$T/o" 2>&1 \
       && grep -q 'bit for bit' "$T/o" && [ -s "$T/frame${m}0001.png" ]; then ok
    else bad "08_fortran_insitu $m: $(tail -c 300 "$T/o")"; fi
done
echo "$pass passed, $fail failed, $skipped skipped"
[ "$fail" -eq 0 ]
