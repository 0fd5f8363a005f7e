#!/usr/bin/env bash
# `make run`: the default experiment (experiments/quick.json: the study's
# synthetic scene, 30 renders, in all 42 spaces) through the pipeline, then
# where its results are and how to look at them.
set -euo pipefail
build=${1:-build}
bin="$build/chromasweep"
manifest=experiments/quick.json
db=results/quick.sqlite
"$bin" submit "$manifest" --db "$db"
echo
echo "How many 128-bin cells each space spreads a render's colours over (mean over the 30 renders):"
"$bin" query --db "$db" --format table "
  SELECT space,
         round(avg(CASE WHEN normalised = 0 THEN cells END)) AS cells_original,
         round(avg(CASE WHEN normalised = 1 THEN cells END)) AS cells_normalised,
         round(avg(distinct_colours)) AS distinct_colours
  FROM convert_summary_by_experiment WHERE experiment = 'quick'
  GROUP BY space ORDER BY cells_original"
"$bin" colour --list > results/spaces.txt
echo
echo "chromasweep $("$bin" --version)"
echo "  results database: $db   (chromasweep status --db $db; chromasweep query --db $db \"SELECT ...\")"
echo "  spaces and their exact channel ranges: results/spaces.txt"
echo "  run it again: only what changed is computed (try adding a lighting to $manifest)"
