#!/usr/bin/env bash
# build/chromasweep backproject and report, as a user types them: outputs,
# exit codes, and errors that name what is wrong.
source "$(dirname "$0")/checks.sh"
bin=$1

"$bin" render --study cube --camera 0 --lighting 54 --width 160 --height 128 --out "$d/ref.png" --labels "$d/ref_labels.png" > /dev/null
"$bin" render --study cube --camera 3 --lighting 20 --width 160 --height 128 --out "$d/img.png" > /dev/null
out=$("$bin" backproject --image "$d/img.png" --template "$d/ref.png" --template-mask "$d/ref_labels.png" --space "rg'" --bins 16 --out "$d/map.png" 2>&1); st=$?
check "backproject exits 0" "[ $st = 0 ]"
check "backproject writes the map" "[ -s $d/map.png ]"
check "backproject says what it did (primed space read as normalised)" "[[ \"$out\" == *\"in rg' at 16 bins over 160x128\"* ]]"
out=$("$bin" backproject --image "$d/none.png" --template "$d/ref.png" --space HSV --out "$d/x.png" 2>&1); st=$?
check "a missing image exits 2 naming it" "[ $st = 2 ] && [[ \"$out\" == *'--image'*'none.png'* ]]"
out=$("$bin" backproject --image "$d/img.png" --template "$d/ref.png" --space HSB --out "$d/x.png" 2>&1); st=$?
check "an unknown space exits 2 listing the known ones" "[ $st = 2 ] && [[ \"$out\" == *'unknown colour space'*'HSV'* ]]"
out=$("$bin" backproject --image "$d/img.png" --template "$d/ref.png" --template-mask "$d/img.png" --space HSV --bins 0 --out "$d/x.png" 2>&1); st=$?
check "bins 0 exits 2" "[ $st = 2 ] && [[ \"$out\" == *'--bins'* ]]"
check "nothing written on error" "[ ! -e $d/x.png ]"

# A small detectability experiment on swatches: images and templates from two seeds.
cat > "$d/m.json" <<'JSON'
{"experiment": "mini", "nodes": {
  "image": {"stage": "swatches", "params": {"width": 64, "height": 48}, "sweep": {"seed": [1, 2]}},
  "reference": {"stage": "swatches", "params": {"width": 64, "height": 48, "seed": 99, "noise": 1}},
  "normalise": {"stage": "normalise", "inputs": ["image"], "sweep": {"mode": ["none", "pixelwise"]}},
  "reference_normalise": {"stage": "normalise", "inputs": ["reference"], "sweep": {"mode": ["none", "pixelwise"]}},
  "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "HSV", "rg"]}},
  "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "sweep": {"space": ["RGB", "HSV", "rg"]}},
  "template": {"stage": "template", "inputs": ["reference_convert"]},
  "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "sweep": {"bins": [16, 32]}}}}
JSON
out=$("$bin" submit "$d/m.json" --db "$d/m.sqlite" --quiet 2>&1); st=$?
check "the mini experiment runs" "[ $st = 0 ]"
rows=$("$bin" query --db "$d/m.sqlite" "SELECT count(*) FROM backproject_counts_by_experiment")
check "12 colours x 2 images x 6 configurations x 2 bin counts = 288 count rows" "[ \"$rows\" = \$'count(*)\\n288' ]"
sums=$("$bin" query --db "$d/m.sqlite" "SELECT (SELECT sum(tp) FROM detectability) = (SELECT sum(tp) FROM backproject_counts), (SELECT sum(fn) FROM detectability) = (SELECT sum(fn) FROM backproject_counts)")
check "the detectability view sums the stored counts" "[[ \"$sums\" == *'1,1'* ]]"
ranks=$("$bin" query --db "$d/m.sqlite" "SELECT count(*) FROM detectability_ranking WHERE rank_combined BETWEEN 1 AND 6")
check "the ranking has the 6 configurations" "[ \"$ranks\" = \$'count(*)\\n6' ]"
sed -e 's/"bins": \[16, 32\]/"bins": [16, 48]/' -e 's/"mini"/"mini-bad"/' "$d/m.json" > "$d/bad.json"
before=$("$bin" query --db "$d/m.sqlite" "SELECT count(*) FROM backproject_counts")
out=$("$bin" submit "$d/bad.json" --db "$d/m.sqlite" --quiet 2>&1); st=$?
check "bins that do not divide the conversion's fail their jobs (exit 1), naming node and reason" "[ $st = 1 ] && [[ \"$out\" == *'backproject ['*'bins 48 must divide the finest bin count 128'* ]]"
check "and the stored results are untouched" "[ \"$before\" = \"\$(\"$bin\" query --db \"$d/m.sqlite\" 'SELECT count(*) FROM backproject_counts')\" ]"
out=$("$bin" report --db "$d/m.sqlite" detectability --experiment mini 2>&1); st=$?
check "report exits 0" "[ $st = 0 ]"
check "report has a row per colour group" "[ \$(echo \"$out\" | sed '/^Which differences/,\$d' | grep -cE '^(bg|b|g|gy|o|or|r|rv|vb|v|yo|y) ') = 12 ]"
check "and each colour's group tied with the best" "[ \$(echo \"$out\" | sed -n '/^Per colour group: the configurations tied/,\$p' | grep -cE '^(bg|b|g|gy|o|or|r|rv|vb|v|yo|y) .* of [0-9]+\\)') = 12 ]"
check "report ranks original, normalised and combined" "[[ \"$out\" == *'original'*'normalised'*'combined'* ]]"
check "report names the bin counts it averages" "[[ \"$out\" == *'averaged over 16/32 bins a channel'* ]]"
top_view=$("$bin" query --db "$d/m.sqlite" "SELECT label || ' ' || printf('%.3f', f_measure) FROM detectability_ranking WHERE experiment = 'mini' ORDER BY f_measure DESC, space, normalised LIMIT 1" | tail -1)
top_report=$(echo "$out" | awk '/^1 /{print $(NF-7), $(NF-6)}')
check "report's combined first place is the ranking view's ($top_view)" "[ \"$top_view\" = \"$top_report\" ]"
out=$("$bin" report --db "$d/m.sqlite" detectability 2>&1); st=$?
check "report with two experiments and no --experiment exits 2 listing them" "[ $st = 2 ] && [[ \"$out\" == *'several experiments'*'mini, mini-bad'* ]]"
out=$("$bin" report --db "$d/m.sqlite" detectability --experiment nope 2>&1); st=$?
check "report on an unknown experiment exits 2 naming those there are" "[ $st = 2 ] && [[ \"$out\" == *\"'nope'\"*'mini'* ]]"
"$bin" submit <(echo '{"experiment": "plain", "nodes": {"s": {"stage": "swatches"}}}') --db "$d/plain.sqlite" --quiet > /dev/null 2>&1
out=$("$bin" report --db "$d/plain.sqlite" detectability 2>&1); st=$?
check "report on a database without detectability exits 2 saying so" "[ $st = 2 ] && [[ \"$out\" == *'no detectability results'* ]]"
out=$("$bin" report --db "$d/absent.sqlite" detectability 2>&1); st=$?
check "report on a missing database exits 2" "[ $st = 2 ] && [ ! -e $d/absent.sqlite ]"
exit $fail
