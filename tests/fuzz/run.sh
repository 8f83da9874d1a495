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

for h in "$@"; do
    bin="$B/fuzz/fuzz_$h"
    src="tests/fuzz/fuzz_$h.c"
    seeds="tests/fuzz/corpus/$h"
    work="$B/fuzz/corpus/$h"
    log="$B/fuzz/logs/$h.log"
    mkdir -p "$work"
    before=$(ls "$B/fuzz/findings" | grep -c "^$h-" )
    echo "== fuzz_$h: $SECONDS_EACH s"
    # -close_fd_mask=3: the harnesses' own output (the CLI's messages, --help) is not shown;
    # libFuzzer's and the sanitizers' reports still are
    "$bin" -max_total_time="$SECONDS_EACH" -print_final_stats=1 -close_fd_mask=3 -timeout=20 \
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
        status=1
    fi
    [ "$found" -ne 0 ] || [ "$rc" -eq 0 ] || found="exit $rc"
    [ "$found" = 0 ] || status=1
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
    printf '%-8s %6s %11s %8s %6s  %-18s %20s %20s %8s\n' "$h" "$SECONDS_EACH" "${execs:--}" "${rate:--}" \
        "${edges:--}" "$file" "${lines_file:--}" "${lines_fn:--}" "$found" >> "$table"
done
echo
cat "$table"
[ "$status" -eq 0 ] || echo "make fuzz: findings in $B/fuzz/findings/ (replay one: $B/fuzz/fuzz_NAME FILE)"
exit $status
