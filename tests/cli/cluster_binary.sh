#!/usr/bin/env bash
# The cluster stage and `chromasweep report discriminability`, as a user
# runs them: the view against the stored scores, the same results on one
# worker and on two, a bad parameter named by its JSON path, errors.
source "$(dirname "$0")/checks.sh"
bin=$1

cat > "$d/m.json" <<'JSON'
{"experiment": "sep", "nodes": {
  "image": {"stage": "swatches", "params": {"width": 96, "height": 72}, "sweep": {"seed": [1, 2, 3]}},
  "normalise": {"stage": "normalise", "inputs": ["image"], "sweep": {"mode": ["none", "pixelwise"]}},
  "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "HSV", "rg", "Lab"]}},
  "cluster": {"stage": "cluster", "inputs": ["convert"]}}}
JSON
out=$("$bin" submit "$d/m.json" --db "$d/one.sqlite" --jobs 1 --quiet 2>&1); st=$?
check "the experiment runs on one worker" "[ $st = 0 ]"
out=$("$bin" submit "$d/m.json" --db "$d/two.sqlite" --jobs 2 --quiet 2>&1); st=$?
check "and on two" "[ $st = 0 ]"
q="SELECT coords, space, normalised, points, clusters, printf('%.17g %.17g %.17g %.17g %.17g', silhouette_em, silhouette_gt, ari, nmi, log_likelihood) AS scores, iterations FROM cluster_scores_by_experiment ORDER BY 1, 2, 3"
one=$("$bin" query --db "$d/one.sqlite" "$q" 2>&1); two=$("$bin" query --db "$d/two.sqlite" "$q" 2>&1)
check "24 cluster jobs scored" '[ $(echo "$one" | wc -l) = 25 ]'
check "one worker and two give the same scores to the last bit" '[ "$one" = "$two" ]'
groups=$("$bin" query --db "$d/one.sqlite" "SELECT min(groups), max(groups), min(clusters), max(clusters) FROM cluster_scores" | tail -1)
check "twelve groups present, twelve clusters fitted" "[ \"$groups\" = '12,12,12,12' ]"
view=$("$bin" query --db "$d/one.sqlite" "SELECT count(*), min(images), max(images) FROM discriminability" | tail -1)
check "the view has the 8 configurations of 3 images" "[ \"$view\" = '8,3,3' ]"
same=$("$bin" query --db "$d/one.sqlite" "SELECT abs((SELECT avg(silhouette_em) FROM cluster_scores WHERE space = 'HSV' AND normalised = 1) - (SELECT silhouette_em FROM discriminability WHERE space = 'HSV' AND normalised = 1)) < 1e-15" | tail -1)
check "the view averages the stored scores" "[ \"$same\" = 1 ]"
range=$("$bin" query --db "$d/one.sqlite" "SELECT min(silhouette_em) > -1 AND max(silhouette_em) <= 1 AND min(ari) > 0 AND max(nmi) <= 1 FROM cluster_scores" | tail -1)
check "scores lie in their ranges" "[ \"$range\" = 1 ]"

out=$("$bin" report --db "$d/one.sqlite" discriminability 2>&1); st=$?
check "report exits 0" "[ $st = 0 ]"
check "report ranks original, normalised and combined" "[[ \"$out\" == *'rank'*'original'*'normalised'*'combined'* ]]"
check "report has the 8 configurations" '[ $(echo "$out" | sed "/^Which differences/,\$d" | grep -cE "^[1-8]  ") = 8 ]'
check "and says which differences are real: the tied group, every configuration with its interval" "[[ \"\$out\" == *'tied with the best, combined: '*'of 8)'* ]] && [ \$(echo \"\$out\" | sed -n '/^Every configuration/,\$p' | grep -cE '^[1-8] +[^ ]+ +[-0-9.]+ +\\[') = 8 ]"
top_view=$("$bin" query --db "$d/one.sqlite" "SELECT label || ' ' || printf('%.4f', silhouette_em) FROM discriminability ORDER BY round(silhouette_em, 12) DESC, space, normalised LIMIT 1" | tail -1)
check "report's combined first place is the view's ($top_view)" "[[ \"$out\" == *\"combined   $top_view\"* ]]"
check "report states the features" "[[ \"$out\" == *'3 images; features the centres of 128 bins a channel'* ]]"

before=$("$bin" query --db "$d/one.sqlite" "SELECT count(*), sum(silhouette_em) FROM cluster_scores")
sed -e 's/"inputs": \["convert"\]}/"inputs": ["convert"], "params": {"clusters": -2}}/' -e 's/"sep"/"sep-bad"/' "$d/m.json" > "$d/bad.json"
out=$("$bin" submit "$d/bad.json" --db "$d/one.sqlite" --quiet 2>&1); st=$?
check "a negative cluster count is refused naming its JSON path (exit 2)" "[ $st = 2 ] && [[ \"$out\" == *'/nodes/cluster/params/clusters'* ]]"
check "and the stored results are untouched" "[ \"$before\" = \"\$(\"$bin\" query --db \"$d/one.sqlite\" 'SELECT count(*), sum(silhouette_em) FROM cluster_scores')\" ]"
out=$("$bin" report --db "$d/one.sqlite" discriminability --experiment nope 2>&1); st=$?
check "report on an unknown experiment exits 2 naming those there are" "[ $st = 2 ] && [[ \"$out\" == *\"'nope'\"*'sep'* ]]"
"$bin" submit <(echo '{"experiment": "plain", "nodes": {"s": {"stage": "swatches"}}}') --db "$d/plain.sqlite" --quiet > /dev/null 2>&1
out=$("$bin" report --db "$d/plain.sqlite" discriminability 2>&1); st=$?
check "report on a database without cluster results exits 2 saying so" "[ $st = 2 ] && [[ \"$out\" == *'no discriminability results'* ]]"

# chromasweep cluster: CSV in, the stage's computation out.
printf '0,0,a\n0.1,0,a\n0,0.1,a\n5,5,b\n5.1,5,b\n5,5.1,b\n5,5.1,b\n' > "$d/two.csv"
out=$("$bin" cluster --labels "$d/labels.txt" < "$d/two.csv" 2>&1); st=$?
check "cluster exits 0 with JSON scores" '[ $st = 0 ] && [[ "$out" == *"\"clusters\":2"* ]] && [[ "$out" == *"\"ari\":1.0"* ]]'
check "the repeated row is one weighted point of 7 samples" '[[ "$out" == *"\"points\":6"* ]] && [[ "$out" == *"\"samples\":7"* ]]'
check "--labels writes one cluster a row, the two groups apart" '[ "$(sort -u "$d/labels.txt" | wc -l)" = 2 ] && [ "$(head -3 "$d/labels.txt" | sort -u | wc -l)" = 1 ] && [ "$(wc -l < "$d/labels.txt")" = 7 ]'
out=$(printf '0,0,a\n1,x,b\n' | "$bin" cluster 2>&1); st=$?
check "a bad feature exits 2 naming the line" "[ $st = 2 ] && [[ \"$out\" == *'line 2'*'not a finite number'* ]]"
out=$(printf '0,0,a\n1,b\n' | "$bin" cluster 2>&1); st=$?
check "rows of different widths exit 2 naming the line" "[ $st = 2 ] && [[ \"$out\" == *'line 2: 1 features where earlier lines have 2'* ]]"
out=$("$bin" cluster < /dev/null 2>&1); st=$?
check "no rows exits 2" "[ $st = 2 ] && [[ \"$out\" == *'no rows'* ]]"
out=$(printf '0,0,0,0,0,a\n1,1,1,1,1,b\n' | "$bin" cluster 2>&1); st=$?
check "five features exit 2 saying at most 4" "[ $st = 2 ] && [[ \"$out\" == *'at most 4'* ]]"
out=$("$bin" cluster --clusters 9 < "$d/two.csv" 2>&1); st=$?
check "more clusters than distinct points are capped at the points (and say so)" '[ $st = 0 ] && [[ "$out" == *"\"clusters\":6"* ]]'
exit $fail
