#!/usr/bin/env bash
# What a hostile or careless user can give the command line, handled: no
# crash, no hang, no runaway memory; a message naming file, pointer and
# problem; exit 2 (130 when stopped), and nothing written.
source "$(dirname "$0")/checks.sh"
bin=$1
toy=$2

python3=/usr/bin/python3
$python3 - "$d" <<'PY'
import json, sys, os
d = sys.argv[1]
n = 100000
chain = {"n0": {"stage": "toy.constant", "params": {"value": 1}}}
for i in range(1, n): chain["n%d" % i] = {"stage": "toy.sum", "inputs": ["n%d" % (i - 1)]}
json.dump({"experiment": "e", "nodes": chain}, open(os.path.join(d, "chain.json"), "w"))
cycle = {"n%d" % i: {"stage": "toy.sum", "inputs": ["n%d" % ((i + 1) % n)]} for i in range(n)}
json.dump({"experiment": "e", "nodes": cycle}, open(os.path.join(d, "cycle.json"), "w"))
big = {"a": {"stage": "swatches", "sweep": {"seed": list(range(1000)), "width": list(range(8, 1008)), "height": list(range(8, 1008))}}}
json.dump({"experiment": "e", "nodes": big}, open(os.path.join(d, "billion.json"), "w"))
json.dump({"experiment": "e", "nodes": {"a": {"stage": "swatches", "params": {"p%d" % i: 1 for i in range(200000)}}}}, open(os.path.join(d, "unknown.json"), "w"))
slow = {"a": {"stage": "toy.constant", "sweep": {"value": list(range(3000)), "sleep_ms": list(range(1000))}}}
json.dump({"experiment": "e", "nodes": slow}, open(os.path.join(d, "slowplan.json"), "w"))
PY

out=$("$toy" plan "$d/chain.json" --db "$d/none.sqlite" 2>&1); st=$?
check "a 100,000-node chain plans (no stack overflow)" "[ $st = 0 ] && [[ \"\$out\" == *'total: 100000 jobs'* ]]"
out=$("$toy" plan "$d/cycle.json" --db "$d/none.sqlite" 2>&1); st=$?
check "a 100,000-node cycle is one problem, told in short" "[ $st = 2 ] && [[ \"\$out\" == *'cycle: n0 -> n1'*'(99980 more)'* ]] && [[ \"\$out\" == *'1 problem'* ]]"
out=$("$bin" plan "$d/billion.json" --db "$d/none.sqlite" 2>&1); st=$?
check "a sweep of a billion jobs is refused before it is made, naming node, count and the flag" "[ $st = 2 ] && [[ \"\$out\" == *\"/nodes/a: node 'a' makes 1,000,000,000 jobs (seed 1000 x width 1000 x height 1000\"* ]] && [[ \"\$out\" == *'--max-jobs'* ]]"
out=$("$bin" plan "$d/billion.json" --db "$d/none.sqlite" --max-jobs 999 2>&1); st=$?
check "the limit is the user's to set" "[ $st = 2 ] && [[ \"\$out\" == *'more than 999 is refused'* ]]"
out=$("$bin" plan "$d/unknown.json" --db "$d/none.sqlite" 2>&1); st=$?
check "200,000 unknown parameters: the first 50 named, then how many more" "[ $st = 2 ] && [ \$(echo \"\$out\" | grep -c 'unknown parameter') = 50 ] && [[ \"\$out\" == *'... and 199950 more'* ]]"

out=$(timeout 10 "$bin" plan /dev/zero 2>&1); st=$?
check "plan /dev/zero is refused at once, by name" "[ $st = 2 ] && [[ \"\$out\" == *'/dev/zero: is a device or a socket, not a manifest file'* ]]"
out=$("$bin" plan "$d" 2>&1); st=$?
check "a directory is no manifest" "[ $st = 2 ] && [[ \"\$out\" == *'is a directory, not a manifest file'* ]]"
out=$(printf '{"experiment": "piped", "nodes": {"s": {"stage": "swatches"}}}' | "$bin" plan /dev/stdin --db "$d/none.sqlite" 2>&1); st=$?
check "a manifest from a pipe is read" "[ $st = 0 ] && [[ \"\$out\" == *'total: 1 jobs'* ]]"
out=$(printf '{"experiment": "piped", "nodes": {"s": {"stage": "swatches"}}}' | "$bin" submit /dev/stdin --db "$d/commit.sqlite" --commit-seconds 0 2>&1); st=$?
check "a commit interval of 0 is refused by name, before a database is made" "[ $st = 2 ] && [[ \"\$out\" == *'--commit-seconds: Value 0 not in range'* ]] && [ ! -e $d/commit.sqlite ]"
mkdir -p "$d/set/images" "$d/set/labels"
mkfifo "$d/set/images/p.png"
printf '{"experiment": "e", "nodes": {"p": {"stage": "photo", "params": {"image": "set/images/p.png"}}}}' > "$d/fifo.json"
out=$(timeout 10 "$bin" plan "$d/fifo.json" --db "$d/none.sqlite" 2>&1); st=$?
check "a FIFO as a photo is refused by name, not read forever" "[ $st = 2 ] && [[ \"\$out\" == *'/nodes/p/params/image: source file'*'p.png is not a regular file'* ]]"

# A stop request while planning, and while hashing a large source file: exit 130, nothing written.
# stopped SIGNAL OUT COMMAND...: runs the command, signals it after a second, and leaves its exit status in $st.
stopped() {
    local sig=$1 out=$2
    shift 2
    "$@" > "$out" 2>&1 &
    local pid=$!
    sleep 1
    kill -"$sig" $pid
    wait $pid; st=$?
}
stopped INT "$d/stop.txt" "$toy" submit "$d/slowplan.json" --db "$d/stopped.sqlite" --quiet
check "SIGINT while planning 3,000,000 jobs stops it: exit 130, no database" "[ $st = 130 ] && grep -q 'stopped while planning; nothing was run or written' $d/stop.txt && [ ! -e $d/stopped.sqlite ]"
rm "$d/set/images/p.png"
truncate -s 16G "$d/set/images/p.png"
stopped TERM "$d/hash.txt" "$bin" submit "$d/fifo.json" --db "$d/hashing.sqlite" --quiet
check "SIGTERM while hashing a 16 GB source stops it: exit 130, no database" "[ $st = 130 ] && grep -q 'stopped while reading' $d/hash.txt && [ ! -e $d/hashing.sqlite ]"

out=$(printf '0,a\n1e308,a\n5,b\n7,b\n' | "$bin" silhouette 2>&1); st=$?
check "silhouette of 1e308 says what is wrong with it" "[ $st = 2 ] && [[ \"\$out\" == *\"line 2: feature 1 '1e308' is too large\"* ]]"
out=$(printf '' | "$bin" silhouette 2>&1); st=$?
check "silhouette of nothing says so" "[ $st = 2 ] && [[ \"\$out\" == *'no rows on standard input'* ]]"
"$bin" render --study cube --width 64 --height 48 --out "$d/r.png" > /dev/null
out=$("$bin" backproject --image "$d/r.png" --template "$d/r.png" --space RGB --out "$d" 2>&1); st=$?
check "backproject --out a directory is named as one" "[ $st = 2 ] && [[ \"\$out\" == *\"--out '$d' is a directory\"* ]]"
out=$("$bin" render --study cube --out "$d/r.webpx" 2>&1); st=$?
check "an image format nobody writes is named before rendering" "[ $st = 2 ] && [[ \"\$out\" == *\"no image format for '.webpx'\"* ]]"
exit $fail
