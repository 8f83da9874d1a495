#!/bin/sh
# Runs each test command (a binary, or a quoted command line), echoes its
# output, sums the "N passed, M failed[, K skipped]" lines, and prints the
# total as the last line. The run fails (exit status 1) when a check failed,
# when a command printed no summary or exited non-zero (a crash, a leak
# report, ThreadSanitizer's exit 66: counted as one failed check, since its
# own summary cannot say so), or when anything was skipped although the data
# is there (../shared/data or $DVR_DATA): then every check must run, as in CI.
DATA=${DVR_DATA:-../shared/data}
P=0; F=0; S=0; status=0
for t in "$@"; do
    echo "== $t"
    out=$( $t 2>&1 ); rc=$?
    printf '%s\n' "$out" | tail -n 40
    line=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
    if [ -z "$line" ]; then
        echo "!! $t printed no summary (exit status $rc): counted as 1 failed"
        F=$((F + 1)); status=1; continue
    fi
    p=$(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')
    f=$(echo "$line" | sed -E 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/')
    s=$(echo "$line" | sed -nE 's/.* ([0-9]+) skipped.*/\1/p'); s=${s:-0}
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        echo "!! $t reported no failed check but exited with status $rc: counted as 1 failed"
        f=1
    fi
    P=$((P + p)); F=$((F + f)); S=$((S + s))
    if [ "$rc" -ne 0 ] || [ "$f" -ne 0 ]; then status=1; fi
done
if [ "$S" -ne 0 ] && [ -d "$DATA" ]; then
    echo "!! $S checks skipped although the data is in $DATA: every check must run there"
    status=1
fi
echo "total: $P passed, $F failed, $S skipped"
exit $status
