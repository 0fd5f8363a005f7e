#!/usr/bin/env bash
# The real build/chromasweep binary: output and exit statuses as a user sees them.
set -u
bin=$1
fail=0
check() {  # check NAME WANT_STATUS WANT_SUBSTRING GOT_STATUS GOT_TEXT
    if [ "$4" != "$2" ] || [[ "$5" != *"$3"* ]]; then
        echo "FAIL $1: status $4 (want $2), output: $5"
        fail=1
    else
        echo "ok   $1"
    fi
}
out=$(printf '255 0 0\n' | "$bin" colour lab 2>&1); check lab 0 "53.24058794 80.09416683 67.201537" $? "$out"
out=$(printf '0 0 0\n' | "$bin" colour "XYZ'" 2>&1); check primed 0 "0.08634104944 0.09084171118 0.09890427642" $? "$out"
out=$(printf '0 0 0\n' | "$bin" colour rg --black zero 2>&1); check zero 0 "0 0" $? "$out"
out=$(printf '1 2\n' | "$bin" colour hsv 2>&1); check badline 2 "line 1" $? "$out"
out=$("$bin" colour nosuch </dev/null 2>&1); check unknown 2 "known spaces" $? "$out"
out=$("$bin" colour </dev/null 2>&1); check nospace 2 "SPACE is required" $? "$out"
out=$("$bin" colour rgb --frobnicate </dev/null 2>&1); check badflag 2 "frobnicate" $? "$out"
out=$("$bin" colour --list 2>&1); check list 0 "C1C2C3'" $? "$out"
out=$("$bin" 2>&1); check nocommand 2 "subcommand" $? "$out"
exit $fail
