#!/usr/bin/env bash
# `chromasweep stats`: the rankings' statistics on one's own numbers, and
# `chromasweep rankings`' errors.
source "$(dirname "$0")/checks.sh"
bin=$1

out=$(echo "1 2 3 4 5 6 7 8 9 -0.5" | "$bin" stats wilcoxon); st=$?
want='{"n": 10, "statistic": 1, "p": 0.00390625, "exact": true}'
check "wilcoxon: SciPy's statistic and exact p (1, 0.00390625)" '[ $st = 0 ] && [ "$out" = "$want" ]'
out=$(printf '0.01\n0.04,0.03\n' | "$bin" stats holm); st=$?
check "holm: adjusted in the order given" "[ $st = 0 ] && [ \"\$(echo \"$out\" | tr '\n' ' ')\" = '0.029999999999999999 0.059999999999999998 0.059999999999999998 ' ]"
out=$(seq 1 100 | "$bin" stats bootstrap --resamples 500 --seed 3); st=$?
again=$(seq 1 100 | "$bin" stats bootstrap --resamples 500 --seed 3)
check "bootstrap: the interval holds the mean, and the seed repeats it" '[ $st = 0 ] && [[ "$out" == "{\"mean\": 50.5, \"lo\": 4"* ]] && [ "$out" = "$again" ]'

out=$(printf '1 2\n3 x4\n' | "$bin" stats wilcoxon 2>&1); st=$?
check "a word that is not a number is named with its line (exit 2)" "[ $st = 2 ] && [[ \"$out\" == *\"line 2: 'x4' is not a finite number\"* ]]"
out=$(echo "0.5 1.5" | "$bin" stats holm 2>&1); st=$?
check "a p-value outside [0, 1] is refused" "[ $st = 2 ] && [[ \"$out\" == *'1.5 is outside [0, 1]'* ]]"
out=$(echo "nan" | "$bin" stats bootstrap 2>&1); st=$?
check "NaN is refused" "[ $st = 2 ] && [[ \"$out\" == *'not a finite number'* ]]"
out=$(echo "1 2 3" | "$bin" stats bootstrap --level nan 2>&1); st=$?
check "--level nan is refused" "[ $st = 2 ]"
out=$(echo "1e308 1e308 1e308" | "$bin" stats bootstrap 2>&1); st=$?
check "values whose sums overflow are refused, not printed as inf (exit 2)" "[ $st = 2 ] && [[ \"$out\" == *'overflow'* ]]"
out=$(echo "1e-310 3e-310" | "$bin" stats bootstrap 2>&1); st=$?
check "subnormal numbers are numbers" "[ $st = 0 ]"
out=$("$bin" stats bootstrap < /dev/null 2>&1); st=$?
check "no numbers: said, exit 2" "[ $st = 2 ] && [[ \"$out\" == *'no numbers'* ]]"
out=$(echo 1 | "$bin" stats anova 2>&1); st=$?
check "an unknown test is refused by name" "[ $st = 2 ] && [[ \"$out\" == *'anova'* ]]"

out=$("$bin" rankings --db "$d/none.sqlite" 2>&1); st=$?
check "rankings on a missing database: said, exit 2, nothing created" "[ $st = 2 ] && [[ \"$out\" == *'no database'* ]] && [ ! -e $d/none.sqlite ]"
echo '{"experiment": "tiny", "nodes": {"img": {"stage": "swatches", "params": {"width": 24, "height": 16}, "sweep": {"seed": [1, 2]}}}}' > "$d/t.json"
"$bin" submit "$d/t.json" --db "$d/t.sqlite" --quiet > /dev/null 2>&1
out=$("$bin" rankings --db "$d/t.sqlite" --experiment other 2>&1); st=$?
check "rankings of an experiment the database does not have: named, exit 2" "[ $st = 2 ] && [[ \"$out\" == *\"no experiment 'other'\"* ]]"
out=$("$bin" rankings --db "$d/t.sqlite" --resamples 99 2>&1); st=$?
check "fewer than 100 resamples are refused before anything is done" "[ $st = 2 ] && [[ \"$out\" == *'resamples'* ]]"
out=$("$bin" rankings --db "$d/t.sqlite" 2>&1); st=$?
check "an experiment without rankable results has none (exit 0)" "[ $st = 0 ] && [[ \"$out\" == *'tiny: 0 ranked configurations'* ]]"
exit $fail
