#!/usr/bin/env bash
# `make fuzz`: both libFuzzer targets of tests/fuzz, side by side (one a
# core), each for SECONDS (default 600), from the seed corpora of
# scripts/fuzz_seeds.py. A crash, a leak or a hang (an input over 10 s) stops
# its target and is left in BUILD/crashes/; copy it into
# tests/fuzz/regressions/<target>/ once fixed, where every `make test`
# replays it. Prints each target's final figures.
set -euo pipefail
build=${1:-build-fuzz}
seconds=${2:-600}
cd "$(dirname "$0")/.."
corpus="$build/corpus"
/usr/bin/python3 scripts/fuzz_seeds.py "$corpus"
mkdir -p "$build/crashes"
status=0
for target in manifest artifacts; do
    "$build/fuzz_$target" "$corpus/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
        -artifact_prefix="$build/crashes/$target-" -print_final_stats=1 > "$build/fuzz_$target.log" 2>&1 &
    pids+=($!)
done
for i in 0 1; do
    target=$([ $i = 0 ] && echo manifest || echo artifacts)
    if wait "${pids[$i]}"; then r=ok; else r=FAILED; status=1; fi
    echo "fuzz_$target: $r ($seconds s)"
    grep -E '^stat::(number_of_executed_units|peak_rss_mb|new_units_added)|cov: ' "$build/fuzz_$target.log" | tail -4 | sed 's/^/  /'
done
ls "$build/crashes" | sed 's/^/  crash: /' || true
exit $status
