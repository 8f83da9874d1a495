#!/bin/sh
# make fuzz: runs each harness named on the command line (built by make as $B/fuzz/fuzz_NAME)
# for $FUZZ_SECONDS seconds from its seeds, then replays what it kept through the coverage build
# ($B/fuzz/cov/fuzz_NAME, when llvm-profdata and llvm-cov are there) and prints one line per
# harness: executions, executions per second, edges (libFuzzer's cov:), line coverage of the
# code the harness aims at (its "FUZZ_COVERAGE: FILE FUNCTION-REGEX" line: all of FILE, and
# the functions whose names match) and findings. The grown corpus is build/fuzz/corpus/NAME;
# findings (crash-*, leak-*, timeout-*, oom-*) go to build/fuzz/findings/. Exit status 1 if
# anything was found or a harness did not run.
B=${B:-build}
SECONDS_EACH=${FUZZ_SECONDS:-60}
status=0

tool() {
    for t in "$@"; do
        if command -v "$t" >/dev/null 2>&1; then echo "$t"; return; fi
    done
}
PROFDATA=${LLVM_PROFDATA:-$(tool llvm-profdata llvm-profdata-14 llvm-profdata-15 llvm-profdata-16 llvm-profdata-13)}
COV=${LLVM_COV:-$(tool llvm-cov llvm-cov-14 llvm-cov-15 llvm-cov-16 llvm-cov-13)}
[ -n "$PROFDATA" ] && [ -n "$COV" ] || echo "make fuzz: no llvm-profdata / llvm-cov: no line coverage (Debian: apt-get install llvm)"

mkdir -p "$B/fuzz/findings" "$B/fuzz/corpus" "$B/fuzz/logs"
table="$B/fuzz/summary.txt"
printf '%-8s %6s %11s %8s %6s  %-18s %20s %20s %8s\n' harness seconds executions exec/s edges file "lines (file)" "lines (functions)" findings > "$table"

# One harness: its row of the table in $B/fuzz/rows/NAME (and NAME.failed on a finding).
run_one() {
    h=$1
    eval "secs=\${FUZZ_SECONDS_$h:-$SECONDS_EACH}"
    bin="$B/fuzz/fuzz_$h"
    src="tests/fuzz/fuzz_$h.c"
    seeds="tests/fuzz/corpus/$h"
    work="$B/fuzz/corpus/$h"
    log="$B/fuzz/logs/$h.log"
    mkdir -p "$work"
    before=$(ls "$B/fuzz/findings" | grep -c "^$h-" )
    echo "== fuzz_$h: $secs s"
    # -close_fd_mask=3: the harnesses' own output (the CLI's messages, --help) is not shown;
    # libFuzzer's and the sanitizers' reports still are
    "$bin" -max_total_time="$secs" -print_final_stats=1 -close_fd_mask=3 -timeout=20 \
        -rss_limit_mb=2048 -artifact_prefix="$B/fuzz/findings/$h-" "$work" $( [ -d "$seeds" ] && echo "$seeds" ) \
        > "$log" 2>&1
    rc=$?
    grep -E "ERROR|runtime error|FUZZ_ASSERT|Test unit written" "$log" | head -n 20
    execs=$(sed -nE 's/^stat::number_of_executed_units: *([0-9]+).*/\1/p' "$log" | tail -n 1)
    rate=$(sed -nE 's/^stat::average_exec_per_sec: *([0-9]+).*/\1/p' "$log" | tail -n 1)
    edges=$(sed -nE 's/.* cov: ([0-9]+) .*/\1/p' "$log" | tail -n 1)
    after=$(ls "$B/fuzz/findings" | grep -c "^$h-" )
    found=$((after - before))
    if [ -z "$execs" ]; then
        echo "!! fuzz_$h did not report its statistics (exit status $rc): see $log"
        echo 1 > "$B/fuzz/rows/$h.failed"
    fi
    [ "$found" -ne 0 ] || [ "$rc" -eq 0 ] || found="exit $rc"
    [ "$found" = 0 ] || echo 1 > "$B/fuzz/rows/$h.failed"
    lines_file="-"; lines_fn="-"; file="-"
    if [ -n "$PROFDATA" ] && [ -n "$COV" ] && [ -x "$B/fuzz/cov/fuzz_$h" ]; then
        target=$(sed -nE 's/.*FUZZ_COVERAGE: *([^ ]+) +([^ ]+).*/\1 \2/p' "$src" | head -n 1)
        file=${target% *}; regex=${target#* }
        rm -f "$B/fuzz/cov/$h".prof*
        LLVM_PROFILE_FILE="$B/fuzz/cov/$h.profraw" "$B/fuzz/cov/fuzz_$h" "$work" >/dev/null 2>&1
        if [ -n "$target" ] && "$PROFDATA" merge -sparse "$B/fuzz/cov/$h.profraw" -o "$B/fuzz/cov/$h.profdata" 2>/dev/null; then
            "$COV" report "$B/fuzz/cov/fuzz_$h" -instr-profile="$B/fuzz/cov/$h.profdata" \
                -show-functions "$file" > "$B/fuzz/cov/$h.functions.txt" 2>/dev/null
            "$COV" report "$B/fuzz/cov/fuzz_$h" -instr-profile="$B/fuzz/cov/$h.profdata" \
                > "$B/fuzz/cov/$h.files.txt" 2>/dev/null
            # the file's line: Filename Regions Miss Cover Functions Miss Cover Lines Miss Cover ...
            lines_file=$(awk -v f="$file" '$1 ~ f"$" { if ($8) printf "%d/%d (%.1f%%)", $8 - $9, $8, 100 * ($8 - $9) / $8 }' "$B/fuzz/cov/$h.files.txt")
            # per function: Name Regions Miss Cover Lines Miss Cover ... (static ones: file.c:name)
            lines_fn=$(awk -v re="$regex" '{ name = $1; sub(/^[^:]*:/, "", name) }   # static: "file.c:name"
                name ~ re && name != "TOTAL" && $5 ~ /^[0-9]+$/ { n += $5; m += $6 }
                END { if (n) printf "%d/%d (%.1f%%)", n - m, n, 100 * (n - m) / n }' "$B/fuzz/cov/$h.functions.txt")
        fi
    fi
    printf '%-8s %6s %11s %8s %6s  %-18s %20s %20s %8s\n' "$h" "$secs" "${execs:--}" "${rate:--}" \
        "${edges:--}" "$file" "${lines_file:--}" "${lines_fn:--}" "$found" > "$B/fuzz/rows/$h"
}

# FUZZ_JOBS=N: the harnesses in N lanes at once, each lane one harness at a time; the longest
# first, each to the lane with the fewest seconds so far. FUZZ_SECONDS_NAME sets one harness's
# seconds.
rm -rf "$B/fuzz/rows"
mkdir -p "$B/fuzz/rows"
jobs=${FUZZ_JOBS:-1}
longest_first=$(for h in "$@"; do eval "echo \${FUZZ_SECONDS_$h:-$SECONDS_EACH} $h"; done | sort -s -k1,1nr | awk '{print $2}')
for h in $longest_first; do
    eval "secs=\${FUZZ_SECONDS_$h:-$SECONDS_EACH}"
    best=0; l=0
    while [ "$l" -lt "$jobs" ]; do
        eval "t=\${lane_total_$l:-0}; tb=\${lane_total_$best:-0}"
        [ "$t" -lt "$tb" ] && best=$l
        l=$((l + 1))
    done
    eval "lane_total_$best=\$(( \${lane_total_$best:-0} + secs )); lane_list_$best=\"\${lane_list_$best} $h\""
done
l=0
while [ "$l" -lt "$jobs" ]; do
    eval "list=\${lane_list_$l}"
    ( for h in $list; do run_one "$h"; done ) &
    l=$((l + 1))
done
wait
for h in "$@"; do
    if [ -f "$B/fuzz/rows/$h" ]; then cat "$B/fuzz/rows/$h" >> "$table"; else echo "!! fuzz_$h made no row"; status=1; fi
    [ ! -f "$B/fuzz/rows/$h.failed" ] || status=1
done
echo
cat "$table"
# the same as Markdown; FUZZ_README=1 puts it in the README, between its fuzz-table markers
awk 'NR == 1 { print "| harness | seconds | executions | exec/s | lines of its functions | findings |"; print "|---|---:|---:|---:|---|---|"; next }
     { printf "| `%s` | %s | %s | %s | %s %s | %s |\n", $1, $2, $3, $4, $9, $10, $NF }' "$table" > "$B/fuzz/summary.md"
if [ -n "$FUZZ_README" ]; then
    settings="FUZZ_SECONDS=$SECONDS_EACH$( [ "$jobs" -gt 1 ] && echo " FUZZ_JOBS=$jobs")$(env | grep '^FUZZ_SECONDS_' | sort | sed 's/^/ /' | tr -d '\n')"
    python3 - "$B/fuzz/summary.md" "$settings" "$(nproc 2>/dev/null || echo '?')" "$(uptime | sed 's/.*load average: //; s/,.*//')" <<'PY'
import sys
table, settings, cpus, load = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
rows = open(table).read().rstrip("\n")
text = ("<!-- fuzz-table -->\nOne round of `make fuzz %s FUZZ_README=1` (%s cores, load %s at its "
        "end), lines covered of the functions each harness aims at:\n\n%s\n<!-- /fuzz-table -->"
        % (settings, cpus, load, rows))
r = open("README.md").read()
a, b = r.find("<!-- fuzz-table -->"), r.find("<!-- /fuzz-table -->")
if a < 0 or b < a:
    sys.exit("make fuzz: README.md has no <!-- fuzz-table --> ... <!-- /fuzz-table --> part")
open("README.md", "w").write(r[:a] + text + r[b + len("<!-- /fuzz-table -->"):])
print("make fuzz: the README's fuzz table rewritten")
PY
fi
[ "$status" -eq 0 ] || echo "make fuzz: findings in $B/fuzz/findings/ (replay one: $B/fuzz/fuzz_NAME FILE)"
exit $status
