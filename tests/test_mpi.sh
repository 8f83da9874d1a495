#!/bin/sh
# test_mpi.sh - tools/dvr_mpi.h on 1, 2, 3, 4, 5 and 8 ranks (build/test_mpi under mpirun,
# oversubscribed: more ranks than cores is fine for correctness).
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
echo "$pass passed, $fail failed, $skipped skipped"
[ "$fail" -eq 0 ]
