#!/usr/bin/env bash
# build/chromasweep office as a user runs it: the summary, the map and a view
# written, the same office for the same seed, errors named.
set -u
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi; }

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
exit $fail
