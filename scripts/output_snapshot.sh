#!/usr/bin/env bash
# Everything a user reads from a results database, written to one folder, so
# that two builds can be compared byte for byte on the same databases (a
# refactoring must change none of it):
#
#   scripts/output_snapshot.sh BIN DB_DIR OUT_DIR [EXPERIMENT...]
#
# For each experiment (default: quick, paper-real, colour-tables) whose
# database DB_DIR/<experiment>.sqlite does not exist yet, BIN submits
# experiments/<experiment>.json into it first. Then BIN writes into
# OUT_DIR/<experiment>/: `export` as CSV and JSON, the text `report` of every
# section the database has, and the HTML `report --out` with its figures.
# Compare two builds with: diff -r OUT_A OUT_B.
set -euo pipefail
bin=$(realpath "$1")
dbs=$2
out=$3
shift 3
experiments=("$@")
[ ${#experiments[@]} -gt 0 ] || experiments=(quick paper-real colour-tables)
cd "$(dirname "$0")/.."
mkdir -p "$dbs" "$out"
for e in "${experiments[@]}"; do
    db="$dbs/$e.sqlite"
    [ -f "$db" ] || "$bin" submit "experiments/$e.json" --db "$db" --quiet > /dev/null
    o="$out/$e"
    rm -rf "$o"
    mkdir -p "$o"
    "$bin" export --db "$db" --format csv --out "$o/csv" > /dev/null
    "$bin" export --db "$db" --format json --out "$o/json" > /dev/null
    for what in detectability discriminability search; do
        # A section the database has no results for is an error; its message is output too.
        "$bin" report --db "$db" "$what" > "$o/report-$what.txt" 2>&1 || echo "exit $?" >> "$o/report-$what.txt"
    done
    "$bin" report --db "$db" --out "$o/html" > "$o/report-html.txt" 2>&1
    sed -i "s|$o|OUT|g" "$o/report-html.txt"
done
