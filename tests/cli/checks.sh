# Sourced by the shell tests of the real binary: `set -u`, a scratch
# directory $d removed on exit, and check NAME CONDITION, which prints ok or
# FAIL and remembers a failure in $fail (each test ends with `exit $fail`).
set -u
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi; }
