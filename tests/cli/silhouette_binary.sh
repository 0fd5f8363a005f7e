#!/usr/bin/env bash
# build/chromasweep silhouette: the value, and errors that name the line.
set -u
bin=$1
fail=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi; }
out=$(printf '0,a\n2,a\n5,b\n7,b\n' | "$bin" silhouette 2>&1); st=$?
check "hand-worked 7/12" "[ $st = 0 ] && [ \"$out\" = 0.583333333333 ]"
out=$(printf '# comment\n0,0,x\n\n3,4,x\n6,8,y\n6,8,y\n' | "$bin" silhouette 2>&1)
check "2-D with a repeat: 0.625 (comments and blank lines skipped)" "[ \"$out\" = 0.625 ]"
out=$(printf '0,a\n2,a\nx,b\n' | "$bin" silhouette 2>&1); st=$?
check "a bad number exits 2 naming line 3" "[ $st = 2 ] && [[ \"$out\" == *'line 3: feature 1'* ]]"
out=$(printf '0,a\n2,1,a\n' | "$bin" silhouette 2>&1); st=$?
check "a short line exits 2 naming line 2" "[ $st = 2 ] && [[ \"$out\" == *'line 2: 2 features where earlier lines have 1'* ]]"
out=$(printf '0,a\n2,a\n' | "$bin" silhouette 2>&1); st=$?
check "one cluster exits 2" "[ $st = 2 ] && [[ \"$out\" == *'2 <= clusters'* ]]"
exit $fail
