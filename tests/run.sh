#!/bin/sh
# Runs each test command (a binary, or a quoted command line), echoes its
# output, sums the "N passed, M failed[, K skipped]" lines, and prints the
# total as the last line. Exit status 1 if anything failed or did not run.
P=0; F=0; S=0; status=0
for t in "$@"; do
    echo "== $t"
    out=$( $t 2>&1 ); rc=$?
    printf '%s\n' "$out" | tail -n 40
    line=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
    if [ -z "$line" ]; then
        echo "!! $t printed no summary (exit status $rc)"; F=$((F + 1)); status=1; continue
    fi
    p=$(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')
    f=$(echo "$line" | sed -E 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/')
    s=$(echo "$line" | sed -nE 's/.* ([0-9]+) skipped.*/\1/p'); s=${s:-0}
    P=$((P + p)); F=$((F + f)); S=$((S + s))
    if [ "$rc" -ne 0 ] || [ "$f" -ne 0 ]; then status=1; fi
done
echo "total: $P passed, $F failed, $S skipped"
exit $status
