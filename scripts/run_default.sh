#!/usr/bin/env bash
# `make run`: the default experiment (experiments/quick.json: the study's
# synthetic scene, 30 renders, in all 42 spaces, backprojection at four bin
# counts, EM clustering, 24 visual-search trials) through the pipeline, then
# the study's detectability tables, its discriminability ranking, the search
# table, the HTML report (results/quick-report/index.html) and where the
# results are.
set -euo pipefail
build=${1:-build}
bin="$build/chromasweep"
manifest=experiments/quick.json
db=results/quick.sqlite
report=results/quick-detectability.txt
separation=results/quick-discriminability.txt
searching=results/quick-search.txt
page=results/quick-report
"$bin" submit "$manifest" --db "$db"
echo
"$bin" report --db "$db" detectability --experiment quick --node backproject | tee "$report"
"$bin" report --db "$db" discriminability --experiment quick | tee "$separation"
"$bin" report --db "$db" search --experiment quick | tee "$searching"
"$bin" colour --list > results/spaces.txt
"$bin" report --db "$db" --out "$page"
echo "chromasweep $("$bin" --version)"
echo "  results database: $db   (chromasweep status --db $db; chromasweep query --db $db \"SELECT * FROM detectability_ranking\")"
echo "  detectability report (the study's Table 2 and rankings): $report"
echo "  discriminability report (silhouettes of EM clustering, ARI, NMI): $separation"
echo "  visual search report (time to find each target by space, the study's Table 4): $searching"
echo "  which differences are real (95 % intervals, tied with the best): the reports' last blocks; chromasweep query --db $db \"SELECT * FROM detectability_confidence\""
echo "  every view as CSV: chromasweep export --db $db --format csv --out results/quick-csv"
echo "  spaces and their exact channel ranges: results/spaces.txt"
echo "  run it again: only what changed is computed (try adding a lighting to $manifest)"
echo "  the report, figures and tables on one page: $page/index.html   (open it in a browser)"
