#!/usr/bin/env bash
# Command-line options that mirror stage parameters take their ranges, help
# and defaults from the stage's declaration, and are validated as the
# manifest's values are: one definition, so the two cannot drift apart.
source "$(dirname "$0")/checks.sh"
bin=$1

out=$(printf '0,a\n1,a\n9,b\n10,b\n' | "$bin" cluster --reg-covar 5 2>&1); st=$?
check "cluster --reg-covar outside the stage's [0, 1] exits 2 saying so" "[ $st = 2 ] && [[ \"\$out\" == *'--reg-covar: 5 is outside [0, 1]'* ]]"
out=$(printf '0,a\n1,a\n9,b\n10,b\n' | "$bin" cluster --tol abc 2>&1); st=$?
check "a number that is not one is named" "[ $st = 2 ] && [[ \"\$out\" == *\"--tol: expected a number, got 'abc'\"* ]]"
out=$(printf '0,a\n1,a\n9,b\n10,b\n' | "$bin" cluster --reg-covar 0.5 --restarts 2 2>&1); st=$?
check "values inside the stage's ranges run" "[ $st = 0 ] && [[ \"\$out\" == *silhouette* ]]"
out=$("$bin" cluster --help 2>&1)
check "cluster --help gives the stage's own words and range" "[[ \"\$out\" == *\"added to each covariance's diagonal (features in [0, 1]); 0 to 1 (default 1e-06)\"* ]]"

out=$("$bin" render --study cube --supersample 9 --out "$d/x.png" 2>&1); st=$?
check "render --supersample takes the stage's [1, 8] (not 16)" "[ $st = 2 ] && [[ \"\$out\" == *'--supersample: 9 is outside [1, 8]'* ]] && [ ! -e $d/x.png ]"
out=$("$bin" render --study pyramid --out "$d/x.png" 2>&1); st=$?
check "an unknown study shape lists the stage's shapes" "[ $st = 2 ] && [[ \"\$out\" == *\"--study: unknown shape 'pyramid' (known: sphere, cylinder, cube)\"* ]]"
out=$("$bin" render --study sphere --camera 12 --out "$d/x.png" 2>&1); st=$?
check "a camera outside the study's 12 is refused" "[ $st = 2 ] && [[ \"\$out\" == *'--camera: 12 is outside [0, 11]'* ]]"
out=$("$bin" render --study sphere --camera 2 --lighting 30 --width 64 --height 48 --supersample 2 --out "$d/s.png" 2>&1); st=$?
check "and inside them it renders" "[ $st = 0 ] && [ -s $d/s.png ] && [[ \"\$out\" == *'rendered 64x48'* ]]"

out=$("$bin" search --bins 0 2>&1); st=$?
check "search --bins 0 is refused as the stage refuses it" "[ $st = 2 ] && [[ \"\$out\" == *'--bins: 0 is outside [1, 256]'* ]]"
out=$("$bin" search --space "Lab''" 2>&1); st=$?
check "an unknown space is named" "[ $st = 2 ] && [[ \"\$out\" == *\"--space: unknown colour space 'Lab''\"* ]]"
out=$("$bin" search --help 2>&1)
check "search --help describes the command, not the project's history" "[[ \"\$out\" != *issue* ]] && [[ \"\$out\" == *'give up after this many seconds'* ]]"
out=$("$bin" office --seed -1 2>&1); st=$?
check "office --seed takes the search stage's range" "[ $st = 2 ] && [[ \"\$out\" == *'--seed: -1 is outside [0, 9000000000000000]'* ]]"
out=$("$bin" office --configuration 2 2>&1); st=$?
check "office runs with a configuration" "[ $st = 0 ] && [[ \"\$out\" == *'office seed 1, configuration 2'* ]]"
out=$("$bin" backproject --image x --template y --space RGB --bins 300 --out "$d/m.png" 2>&1); st=$?
check "backproject --bins takes the stage's range" "[ $st = 2 ] && [[ \"\$out\" == *'--bins: 300 is outside [1, 256]'* ]]"
exit $fail
