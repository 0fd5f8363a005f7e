#!/usr/bin/env bash
# build/chromasweep office as a user runs it: the summary, the map and a view
# written, the same office for the same seed, errors named.
source "$(dirname "$0")/checks.sh"
bin=$1

out=$("$bin" office --seed 3 --configuration 2 --map "$d/map.png" --view 1 --pan 30 --width 160 --height 128 --out "$d/view.png" --labels "$d/labels.png" --save-scene "$d/scene.json" 2>&1); st=$?
check "office exits 0" "[ $st = 0 ]"
check "it lists the six targets and four starts" '[ $(echo "$out" | grep -cE "^  (blue cup|yellow cup|green cup|violet book|red can|orange can) ") = 6 ] && [ $(echo "$out" | grep -c "^  start ") = 4 ]'
check "map, view, labels and scene written" "[ -s $d/map.png ] && [ -s $d/view.png ] && [ -s $d/labels.png ] && [ -s $d/scene.json ]"
again=$("$bin" office --seed 3 --configuration 2 2>&1)
check "the same seed and configuration give the same office" "[ \"\$(echo \"$out\" | grep -E '^  ')\" = \"\$(echo \"$again\" | grep -E '^  ')\" ]"
"$bin" render --scene "$d/scene.json" --out "$d/again.png" > /dev/null 2>&1
check "the saved scene renders to the same view" "cmp -s $d/view.png $d/again.png"
out=$("$bin" office --out "$d/x.png" 2>&1); st=$?
check "--out without --view exits 2 saying why" "[ $st = 2 ] && [[ \"$out\" == *'--out needs --view'* ]]"
out=$("$bin" office --view 4 2>&1); st=$?
check "a start pose outside 0-3 is refused" "[ $st != 0 ] && [[ \"$out\" == *'--view'* ]]"
out=$("$bin" search --target "orange can" --space "C1C2C3" --png "$d/trial.png" 2>&1); st=$?
check "a search trial runs, finds the orange can and draws itself" "[ $st = 0 ] && [[ \"$out\" == *'orange can from start 0 in C1C2C3: found after'* ]] && [ -s $d/trial.png ]"
out=$("$bin" search --target "mug" 2>&1); st=$?
check "an unknown target exits 2 listing the six" "[ $st = 2 ] && [[ \"$out\" == *\"unknown target 'mug'\"*'orange can'* ]]"
out=$("$bin" search --space "XYZZ" 2>&1); st=$?
check "an unknown space exits 2" "[ $st = 2 ] && [[ \"$out\" == *\"unknown colour space 'XYZZ'\"* ]]"

# Trials as pipeline jobs: the search stage, its views and report.
cat > "$d/s.json" <<'JSON'
{"experiment": "tiny-search", "nodes": {
  "trial": {"stage": "search", "params": {"target": "red can"}, "sweep": {"start": [0, 1]},
            "zip": [{"space": ["C1C2C3", "HSI", "none"], "normalised": [false, true, false]}]}}}
JSON
out=$("$bin" submit "$d/s.json" --db "$d/s.sqlite" --quiet 2>&1); st=$?
check "six search trials run as jobs" "[ $st = 0 ] && [[ \"$out\" == *'executed 6,'* ]]"
rows=$("$bin" query --db "$d/s.sqlite" "SELECT label || ':' || trials || ':' || found FROM search ORDER BY label" | tail -n +2 | tr '\n' ' ')
check "the search view has all three, found ($rows)" "[ \"$rows\" = \"C1C2C3:2:2 HSI':2:2 no colour:2:2 \" ]"
out=$("$bin" report --db "$d/s.sqlite" search 2>&1); st=$?
check "the search report ranks the spaces per target and on average" "[ $st = 0 ] && [[ \"$out\" == *'red can'*'Average over targets'*'against the worst'*'against no colour'*'Paired with'* ]]"
# Every trial ran in every space, so a space's paired mean difference with
# the best is the difference of their means (one target: the average is the mean).
means=$(echo "$out" | sed -nE 's/^  [0-9]+\. (.+[^ ]) +([0-9.]+) s,.*/\1=\2/p')
best=$(echo "$means" | head -1 | cut -d= -f2)
ok=1; n=0
while IFS='=' read -r label mean; do
  [ "$mean" = "$best" ] && continue
  paired=$(echo "$out" | grep -E "^  $label +[+-]" | sed -E 's/^  .* ([+-][0-9.]+) s.*/\1/')
  n=$((n + 1))
  awk -v m="$mean" -v b="$best" -v p="$paired" 'BEGIN { d = m - b - p; exit !(p != "" && d < 0.11 && d > -0.11) }' || ok=0
done <<< "$means"
check "paired differences equal the differences of the means ($n spaces)" '[ $ok = 1 ] && [ $n = 2 ]'
c1=$(echo "$means" | grep '^C1C2C3=' | cut -d= -f2); none=$(echo "$means" | grep '^no colour=' | cut -d= -f2)
check "guided by colour (C1C2C3 $c1 s) the red can is found sooner than without ($none s)" 'awk -v a="$c1" -v b="$none" "BEGIN { exit !(a + 0 < b + 0) }"'
sed -e 's/"normalised": \[false, true, false\]/"normalised": [false, true, true]/' -e 's/tiny-search/tiny-bad/' "$d/s.json" > "$d/bad.json"
out=$("$bin" submit "$d/bad.json" --db "$d/s.sqlite" --quiet 2>&1); st=$?
check "a normalised no-colour baseline is refused naming the parameter" '[ $st = 2 ] && [[ "$out" == *"/nodes/trial/params/normalised"*"no-colour baseline"* ]]'
exit $fail
