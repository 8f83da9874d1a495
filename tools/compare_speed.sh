#!/bin/sh
# compare_speed.sh OLD NEW [RUNS]: render times of two builds of the CLI,
# interleaved (old, new, old, new, ...) so that the machine's drift falls on
# both alike, on the blunt fin and the shuttle-sized overset set (written by
# build/make_overset into build/), 500x500, rotation (-90, -10, 0), 1 and 2
# threads. Prints, per case, the median of each build's render seconds (the
# --stats "total", the render alone) and the ratio new/old. Data from
# ../shared/data or $DVR_DATA.
OLD=$1
NEW=$2
RUNS=${3:-7}
DATA=${DVR_DATA:-../shared/data}
if [ ! -x "$OLD" ] || [ ! -x "$NEW" ]; then
    echo "usage: sh tools/compare_speed.sh OLD_DVR NEW_DVR [RUNS]"
    exit 2
fi
T=$(mktemp -d "${TMPDIR:-/tmp}/compare_speed.XXXXXX") || exit 2
trap 'rm -rf "$T"' EXIT
if [ ! -f build/shuttle.xyz ]; then
    build/make_overset --preset shuttle --out build/shuttle >/dev/null || exit 2
fi
total() { sed -n 's/.*"total": *\([0-9.eE+-]*\).*/\1/p' "$1" | head -n 1; }
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
run_case() {
    name=$1
    shift
    : >"$T/old.txt"
    : >"$T/new.txt"
    i=0
    while [ "$i" -lt "$RUNS" ]; do
        "$OLD" "$@" --quiet --rgba "$T/img" --stats "$T/s.json" && total "$T/s.json" >>"$T/old.txt"
        "$NEW" "$@" --quiet --rgba "$T/img" --stats "$T/s.json" && total "$T/s.json" >>"$T/new.txt"
        i=$((i + 1))
    done
    o=$(median <"$T/old.txt")
    n=$(median <"$T/new.txt")
    awk -v name="$name" -v o="$o" -v n="$n" 'BEGIN { printf "%-34s old %.4f s  new %.4f s  new/old %.3f\n", name, o, n, n / o }'
}
FIN="--xyz $DATA/bluntfin/bluntfinxyz.bin --q $DATA/bluntfin/bluntfinq.bin --rotate -90,-10,0 --size 500x500"
SHUTTLE="--xyz build/shuttle.xyz --q build/shuttle.q --rotate -90,-10,0 --size 500x500"
# shellcheck disable=SC2086
{
run_case "blunt fin, 1 thread" $FIN --threads 1
run_case "blunt fin, 2 threads" $FIN --threads 2
run_case "blunt fin, average rule, 1 thread" $FIN --threads 1 --integrate average
run_case "shuttle-sized, 1 thread" $SHUTTLE --threads 1
run_case "shuttle-sized, 2 threads" $SHUTTLE --threads 2
run_case "shuttle-sized, preview 0.3, 2 threads" $SHUTTLE --threads 2 --preview 0.3
}
