#!/usr/bin/env bash
# `chromasweep report --out` and `chromasweep export` as a user runs them on
# a small experiment with every kind of result: every figure the page names
# exists and is not empty, its tables hold the database's numbers, a
# database with search results only gets a search section only, every view
# is exported, errors are named and leave the database as it was.
source "$(dirname "$0")/checks.sh"
bin=$1

cat > "$d/m.json" <<'JSON'
{"experiment": "small", "description": "A small experiment with every section.", "nodes": {
  "render": {"stage": "render", "params": {"width": 160, "height": 128, "shape": "sphere", "camera": 0}, "sweep": {"lighting": [0, 20]}},
  "reference": {"stage": "render", "params": {"width": 160, "height": 128, "shape": "sphere", "camera": 0, "lighting": 54}},
  "normalise": {"stage": "normalise", "inputs": ["render"], "sweep": {"mode": ["none", "pixelwise"]}},
  "reference_normalise": {"stage": "normalise", "inputs": ["reference"], "sweep": {"mode": ["none", "pixelwise"]}},
  "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "HSV", "C1C2C3"]}},
  "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "sweep": {"space": ["RGB", "HSV", "C1C2C3"]}},
  "template": {"stage": "template", "inputs": ["reference_convert"]},
  "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "sweep": {"bins": [32, 64], "theta": [0.1, 0.3]}},
  "cluster": {"stage": "cluster", "inputs": ["convert"]},
  "search": {"stage": "search", "params": {"target": "red can", "width": 160, "height": 128},
             "zip": [{"space": ["C1C2C3", "none"], "normalised": [false, false]}]}}}
JSON
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "the small experiment runs" "[ $st = 0 ]"
before=$(sha256sum "$d/r.sqlite" | cut -d' ' -f1)

out=$("$bin" report --db "$d/r.sqlite" --out "$d/rep" 2>&1); st=$?
check "report --out exits 0 and names the page" "[ $st = 0 ] && [[ \"$out\" == *\"$d/rep/index.html\"* ]]"
check "it lists the three sections" "[[ \"$out\" == *'small: detectability, small: discriminability, small: search'* ]]"
figures=$(grep -o 'src="[^"]*"' "$d/rep/index.html" | sed 's/src="//; s/"$//')
n=$(echo "$figures" | grep -c .)
missing=0
for f in $figures; do [ -s "$d/rep/$f" ] || missing=$((missing + 1)); done
check "every figure the page shows exists and is not empty ($n figures)" '[ $n -ge 10 ] && [ $missing = 0 ]'
check "SVG charts and PNG sample panels among them" '[ $(echo "$figures" | grep -c "\.svg$") -ge 6 ] && [ $(echo "$figures" | grep -c "\.png$") -ge 3 ]'
check "the count printed is the count on the page" "[[ \"$out\" == *\"($n figures\"* ]]"
check "the page states the manifest, the version and the jobs" "grep -q 'A small experiment with every section' $d/rep/index.html && grep -q 'chromasweep 0\.' $d/rep/index.html && grep -q '<td>backproject</td><td>48</td>' $d/rep/index.html"
check "the precision-recall figure has a curve through both thetas" "grep -l 'Precision-recall' $d/rep/*.svg | head -1 | xargs grep -q '<path d=\"M[0-9.]* [0-9.]* L'"

# The tables hold the database's numbers.
q="SELECT space || CASE normalised WHEN 1 THEN '''' ELSE '' END || ' <span class=\"v\">' || printf('%.3f', f_measure) FROM detectability_by_colour WHERE node='backproject' AND theta=0.1 AND colour='r' ORDER BY f_measure DESC LIMIT 1"
best=$("$bin" query --db "$d/r.sqlite" "$q" | tail -1 | sed 's/^"//; s/"$//; s/""/"/g')
row=$(grep '<tr data-colour="r">' "$d/rep/index.html" | head -1)
check "red's best space by F is the database's ($best)" "[ -n \"\$best\" ] && [[ \"\$row\" == *\"<td>\$best\"* ]]"
q="SELECT label || ' <span class=\"v\">' || printf('%.3f', silhouette_em) FROM discriminability ORDER BY round(silhouette_em, 12) DESC, space, normalised LIMIT 1"
top=$("$bin" query --db "$d/r.sqlite" "$q" | tail -1 | sed 's/^"//; s/"$//; s/""/"/g')
check "the best silhouette is the database's ($top)" "[ -n \"\$top\" ] && grep -qF \"\$top\" $d/rep/index.html"
q="SELECT label || ' <span class=\"v\">' || printf('%.1f', mean_time) FROM search_by_space ORDER BY mean_time LIMIT 1"
fastest=$("$bin" query --db "$d/r.sqlite" "$q" | tail -1 | sed 's/^"//; s/"$//; s/""/"/g')
avg=$(grep '<tr class="total"><th>average</th>' "$d/rep/index.html")
check "the fastest space on average is the database's ($fastest)" "[ -n \"\$fastest\" ] && [[ \"\$avg\" == *\"<td>\$fastest\"* ]]"
q="SELECT 'best ' || label || ' (F ' || printf('%.3f', f_measure) || ')' FROM detectability_ranking WHERE node='backproject' AND theta=0.1 ORDER BY f_measure DESC LIMIT 1"
winner=$("$bin" query --db "$d/r.sqlite" "$q" | tail -1 | sed "s/'/\&#39;/g")
glance=$(grep -o '<div class="glance">.*</div>' "$d/rep/index.html")
check "at a glance: the best space overall is the database's ($winner)" "[ -n \"\$winner\" ] && [[ \"\$glance\" == *\"Detectability\"*\"\$winner\"*'Discriminability'*'Visual search'* ]]"
check "the database is unchanged by the report" "[ \"\$(sha256sum $d/r.sqlite | cut -d' ' -f1)\" = $before ]"

# A database with search results only: a search section only.
cat > "$d/s.json" <<'JSON'
{"experiment": "only-search", "nodes": {"trial": {"stage": "search", "params": {"target": "orange can", "width": 96, "height": 80},
  "zip": [{"space": ["RGB", "none"], "normalised": [false, false]}]}}}
JSON
"$bin" submit "$d/s.json" --db "$d/s.sqlite" --quiet > /dev/null 2>&1
out=$("$bin" report --db "$d/s.sqlite" --out "$d/srep" 2>&1); st=$?
check "a search-only database gets the search section alone (and the study's search claims on it)" "[ $st = 0 ] && [[ \"$out\" == *'sections: only-search: search, only-search: claims)'* ]] && ! grep -q 'id=\"only-search-detectability\"' $d/srep/index.html && grep -q 'id=\"only-search-search\"' $d/srep/index.html"

# Export.
out=$("$bin" export --db "$d/r.sqlite" --format csv --out "$d/csv" 2>&1); st=$?
# Every view but a result table read through one (the numbered detections, whose rows are in backproject_counts_by_experiment).
views=$("$bin" query --db "$d/r.sqlite" "SELECT count(*) FROM sqlite_master WHERE type='view' AND name <> 'backproject_counts'" | tail -1)
check "export writes every view as CSV ($views)" "[ $st = 0 ] && [ \$(ls $d/csv/*.csv | wc -l) = $views ] && [[ \"$out\" == *\"exported $views views\"* ]]"
check "but not the detections' table, which is a view: its rows are in backproject_counts_by_experiment" "[ ! -e $d/csv/backproject_counts.csv ] && [ -s $d/csv/backproject_counts_by_experiment.csv ] && [ \"\$(\"$bin\" query --db $d/r.sqlite \"SELECT type FROM sqlite_master WHERE name = 'backproject_counts'\" | tail -1)\" = view ]"
rows=$("$bin" query --db "$d/r.sqlite" "SELECT count(*) FROM detectability" | tail -1)
check "a view's CSV holds its rows ($rows)" "[ \$(tail -n +2 $d/csv/detectability.csv | wc -l) = $rows ]"
out=$("$bin" export --db "$d/r.sqlite" --format json --out "$d/json" 2>&1); st=$?
jrows=$(/usr/bin/python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))))" "$d/json/detectability.json" 2>&1)
check "and as JSON, the same rows ($jrows)" "[ $st = 0 ] && [ \"$jrows\" = $rows ] && [ \$(ls $d/json/*.json | wc -l) = $views ]"
check "no partial files left" "[ -z \"\$(ls $d/csv $d/json | grep part)\" ]"

# Errors, named; nothing stored changes.
out=$("$bin" report --db "$d/none.sqlite" --out "$d/x" 2>&1); st=$?
check "a missing database is refused, named" "[ $st = 2 ] && [[ \"$out\" == *'none.sqlite'* ]]"
out=$("$bin" report --db "$d/r.sqlite" --out "$d/x" --experiment nope 2>&1); st=$?
check "an unknown experiment is refused, the known ones listed" "[ $st = 2 ] && [[ \"$out\" == *\"no experiment 'nope' (known: small)\"* ]]"
touch "$d/afile"
out=$("$bin" report --db "$d/r.sqlite" --out "$d/afile" 2>&1); st=$?
check "an output directory that is a file is refused, named" "[ $st = 2 ] && [[ \"$out\" == *'afile: cannot create the report directory'* ]]"
out=$("$bin" report --db "$d/r.sqlite" search --out "$d/x" 2>&1); st=$?
check "WHAT with --out is refused saying why" "[ $st = 2 ] && [[ \"$out\" == *'--out writes every section'* ]]"
out=$("$bin" export --db "$d/r.sqlite" --format xml --out "$d/x" 2>&1); st=$?
check "an unknown export format is refused" "[ $st != 0 ] && [[ \"$out\" == *'--format'* ]]"
out=$("$bin" export --db "$d/r.sqlite" --out "$d/afile" 2>&1); st=$?
check "export to a file is refused, named" "[ $st = 2 ] && [[ \"$out\" == *'afile: cannot create the export directory'* ]]"
check "the database is unchanged after all of it" "[ \"\$(sha256sum $d/r.sqlite | cut -d' ' -f1)\" = $before ]"
exit $fail
