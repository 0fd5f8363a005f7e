#!/usr/bin/env bash
# The views are a function of what was computed, not of the order it was
# written in: a database made on one worker, one made on two, and one killed
# half-way (SIGKILL) and resumed give every result view byte for byte alike,
# ranks included (job_overview, which records when and why jobs ran, aside).
source "$(dirname "$0")/checks.sh"
bin=$1

cat > "$d/m.json" <<'JSON'
{"experiment": "same", "nodes": {
  "render": {"stage": "render", "params": {"width": 320, "height": 256, "shape": "sphere", "camera": 0}, "sweep": {"lighting": [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110]}},
  "reference": {"stage": "render", "params": {"width": 320, "height": 256, "shape": "sphere", "camera": 0, "lighting": 54}},
  "normalise": {"stage": "normalise", "inputs": ["render"], "sweep": {"mode": ["none", "pixelwise"]}},
  "reference_normalise": {"stage": "normalise", "inputs": ["reference"], "sweep": {"mode": ["none", "pixelwise"]}},
  "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "HSV", "rg", "Nopp", "C1C2C3", "Lab", "YCrCb", "xyz"]}},
  "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "sweep": {"space": ["RGB", "HSV", "rg", "Nopp", "C1C2C3", "Lab", "YCrCb", "xyz"]}},
  "template": {"stage": "template", "inputs": ["reference_convert"]},
  "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "sweep": {"bins": [16, 32, 64, 128], "theta": [0.05, 0.1, 0.3]}},
  "cluster": {"stage": "cluster", "inputs": ["convert"], "sweep": {"seed": [0, 1, 2]}}}}
JSON
"$bin" submit "$d/m.json" --db "$d/one.sqlite" --jobs 1 --quiet > /dev/null 2>&1
"$bin" submit "$d/m.json" --db "$d/two.sqlite" --jobs 2 --quiet > /dev/null 2>&1
total=$("$bin" query --db "$d/one.sqlite" "SELECT count(*) FROM jobs WHERE status = 'done'" | tail -1)

# Finished jobs are staged as they finish and merged into jobs every few
# seconds (db/staging.hpp): counted in both, and the kill lands before the
# run's last merge, so the resume below first merges what the kill left staged.
finished() {
    local in_jobs staged
    in_jobs=$("$bin" query --db "$d/killed.sqlite" "SELECT count(*) FROM jobs WHERE status = 'done'" 2>/dev/null | tail -1)
    staged=$("$bin" query --db "$d/killed.sqlite" "SELECT count(*) FROM jobs__staged WHERE status = 'done'" 2>/dev/null | tail -1)
    echo $(( ${in_jobs:-0} + ${staged:-0} ))
}
staged_now() { "$bin" query --db "$d/killed.sqlite" "SELECT count(*) FROM jobs__staged" 2>/dev/null | tail -1; }
# A merge can commit between the poll that saw rows staged and the kill (a
# slow build, ASan's exit, makes that window wide): then the kill left
# nothing staged and the run is killed again from an empty database, at most
# five times, so the resume below always has staged rows to merge.
for attempt in 1 2 3 4 5; do
    rm -f "$d/killed.sqlite" "$d/killed.sqlite-wal" "$d/killed.sqlite-shm"
    "$bin" submit "$d/m.json" --db "$d/killed.sqlite" --jobs 2 --quiet > /dev/null 2>&1 &
    pid=$!
    for _ in $(seq 1 400); do
        n=$(staged_now)
        [ -n "$n" ] && [ "$n" -gt $((total / 4)) ] && break
        sleep 0.02
    done
    kill -9 $pid 2> /dev/null
    wait $pid 2> /dev/null
    staged_at_kill=$(staged_now)
    [ "${staged_at_kill:-0}" -gt 0 ] && break
done
done_at_kill=$(finished)
check "the kill landed half-way ($done_at_kill of $total jobs done, ${staged_at_kill:-0} of them staged, attempt $attempt)" "[ \"$done_at_kill\" -gt 0 ] && [ \"$done_at_kill\" -lt \"$total\" ] && [ \"${staged_at_kill:-0}\" -gt 0 ]"
current="SELECT count(*) FROM meta WHERE key = 'rankings_run:1' AND value = (SELECT CAST(max(id) AS TEXT) FROM runs)"
check "a killed run leaves no current rankings (a report computes them from what is there)" "[ \"\$(\"$bin\" query --db \"$d/killed.sqlite\" \"$current\" | tail -1)\" = 0 ]"
out=$("$bin" resume --db "$d/killed.sqlite" --quiet 2>&1); st=$?
check "resume finishes it" "[ $st = 0 ] && [[ \"\$out\" == *'failed 0, skipped 0'* ]]"

for db in one two killed; do "$bin" export --db "$d/$db.sqlite" --format csv --out "$d/$db" > /dev/null; rm -f "$d/$db/job_overview.csv"; done
views=$(ls "$d/one" | wc -l)
check "one worker and two give every view alike, byte for byte ($views views)" "[ $views -ge 9 ] && diff -r $d/one $d/two > /dev/null"
check "and so does the run killed and resumed" "diff -r $d/one $d/killed > /dev/null"
ties=$("$bin" query --db "$d/one.sqlite" "SELECT count(*) FROM detectability_ranking a JOIN detectability_ranking b ON a.node = b.node AND a.theta = b.theta AND a.space = b.space AND a.normalised = 0 AND b.normalised = 1 WHERE a.space IN ('rg', 'Nopp') AND a.f_measure = b.f_measure AND a.rank_combined = b.rank_combined" | tail -1)
check "exact ties (rg and rg', Nopp and Nopp') rank equal in every threshold ($ties of 6)" "[ \"$ties\" = 6 ]"
check "the resumed run's rankings are current" "[ \"\$(\"$bin\" query --db \"$d/killed.sqlite\" \"$current\" | tail -1)\" = 1 ]"
out=$("$bin" submit "$d/m.json" --db "$d/killed.sqlite" 2>&1)
check "a cached rerun keeps them (nothing recomputed) and they stay current" "[[ \"\$out\" == *'executed 0'* ]] && [[ \"\$out\" != *'ranked configurations'* ]] && [ \"\$(\"$bin\" query --db \"$d/killed.sqlite\" \"$current\" | tail -1)\" = 1 ]"
ties=$("$bin" query --db "$d/one.sqlite" "SELECT count(*) FROM discriminability a JOIN discriminability b ON a.node = b.node AND a.bins = b.bins AND a.space = b.space AND a.normalised = 0 AND b.normalised = 1 WHERE a.space IN ('rg', 'Nopp', 'C1C2C3') AND a.rank_combined = b.rank_combined" | tail -1)
check "and so do they by silhouette, whose means differ in their last bits with the order summed ($ties of 3)" "[ \"$ties\" = 3 ]"
sed 's/, 110]}/]}/' "$d/m.json" > "$d/fewer.json"
out=$("$bin" submit "$d/fewer.json" --db "$d/killed.sqlite" 2>&1)
units=$("$bin" query --db "$d/killed.sqlite" "SELECT group_concat(DISTINCT units) FROM detectability_confidence" | tail -1)
check "a changed manifest whose jobs are all cached ranks again, on its own units (12 lightings -> $units)" "[[ \"\$out\" == *'executed 0'* ]] && [[ \"\$out\" == *'ranked configurations'* ]] && [ \"$units\" = 11 ]"
# The rankings' intervals (table rankings, its views exported above) are part of that.
n=$("$bin" query --db "$d/one.sqlite" "SELECT (SELECT count(*) FROM detectability_confidence) || ' ' || (SELECT count(*) FROM discriminability_confidence) || ' ' || (SELECT count(DISTINCT units) FROM detectability_confidence)" | tail -1)
check "the rankings carry intervals for every configuration (detectability, discriminability rows; one unit count: $n)" "[[ \"$n\" =~ ^[1-9][0-9]*\ [1-9][0-9]*\ 1$ ]] && [ -s $d/one/detectability_confidence.csv ]"
same=$("$bin" query --db "$d/one.sqlite" "SELECT count(*) FROM detectability_confidence a JOIN detectability_confidence b ON a.node = b.node AND a.theta = b.theta AND a.measure = b.measure AND a.scope = 'combined' AND b.scope = 'combined' AND a.colour = b.colour AND a.space = b.space AND a.normalised = 0 AND b.normalised = 1 WHERE a.space IN ('rg', 'Nopp') AND a.value = b.value AND a.lo = b.lo AND a.hi = b.hi AND a.rank = b.rank AND a.tied = b.tied" | tail -1)
all=$("$bin" query --db "$d/one.sqlite" "SELECT count(*) FROM detectability_confidence WHERE scope = 'combined' AND space IN ('rg', 'Nopp') AND normalised = 0" | tail -1)
check "exact ties have the same interval, rank and tie flag in every ranking ($same of $all)" "[ \"$same\" = \"$all\" ] && [ \"$all\" -gt 0 ]"
"$bin" rankings --db "$d/two.sqlite" --jobs 1 > /dev/null 2>&1
"$bin" export --db "$d/two.sqlite" --format csv --out "$d/again" > /dev/null; rm -f "$d/again/job_overview.csv"
check "recomputed on one thread, the rankings are the same bytes" "diff -r $d/one $d/again > /dev/null"
"$bin" rankings --db "$d/two.sqlite" --confidence-seed 7 > /dev/null 2>&1
"$bin" export --db "$d/two.sqlite" --format csv --out "$d/seed7" > /dev/null
check "another seed gives other intervals" "! diff -q $d/one/detectability_confidence.csv $d/seed7/detectability_confidence.csv > /dev/null"
exit $fail
