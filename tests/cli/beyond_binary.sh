#!/usr/bin/env bash
# Beyond the study's spaces, as a user meets them (docs/beyond.md):
# - `colour --list` and `colour SPACE` know the eight new spaces; the learned
#   ones are not conversions and are refused there;
# - a synthetic sweep with new spaces and the learned projections ranks them
#   all in one ranking (rank_with), byte-identical on one worker and two, and
#   a rerun computes nothing;
# - mistakes: learn fed non-RGB templates fails that job naming the stage and
#   the problem; a bad rank_with is refused before anything is written.
source "$(dirname "$0")/checks.sh"
bin=$1
q() { "$bin" query --db "$1" "$2" --format csv | tail -n +2; }

list=$("$bin" colour --list)
for s in Oklab OkLCh CAM16UCS Jzazbz ICtCp IPT LogChroma LogInv; do
  check "colour --list shows $s and $s' with ranges" "grep -q '^$s  *[^ ].* \[' <<< \"\$list\" && grep -q \"^$s'\" <<< \"\$list\""
done
check "the learned spaces are not in the list" "! grep -q Fisher <<< \"\$list\""
out=$(printf '255 0 0\n' | "$bin" colour Oklab)
check "colour Oklab converts sRGB red to Ottosson's (0.628, 0.225, 0.126)" "[[ \"\$out\" == 0.62795* ]] && [[ \"\$out\" == *' 0.22486'* ]]"
out=$(printf '255 0 0\n' | "$bin" colour FisherLin 2>&1); st=$?
check "colour FisherLin is refused (exit $st)" "[ $st = 2 ] && [[ \"\$out\" == *\"unknown colour space 'FisherLin'\"* ]]"

cat > "$d/m.json" <<'JSON'
{"experiment": "beyond-small", "nodes": {
  "render": {"stage": "render", "params": {"width": 160, "height": 128}, "sweep": {"shape": ["sphere"], "camera": [0, 6], "lighting": [0, 20, 77]}},
  "reference": {"stage": "render", "params": {"width": 160, "height": 128, "camera": 0, "lighting": 54}, "sweep": {"shape": ["sphere"]}},
  "normalise": {"stage": "normalise", "inputs": ["render"], "sweep": {"mode": ["none", "pixelwise"]}},
  "reference_normalise": {"stage": "normalise", "inputs": ["reference"], "sweep": {"mode": ["none", "pixelwise"]}},
  "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "Lab", "Oklab", "ICtCp", "LogChroma", "LogInv"]}},
  "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "sweep": {"space": ["RGB", "Lab", "Oklab", "ICtCp", "LogChroma", "LogInv"]}},
  "template": {"stage": "template", "inputs": ["reference_convert"]},
  "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "sweep": {"bins": [16, 32]}},
  "cluster": {"stage": "cluster", "inputs": ["convert"]},
  "reference_convert_rgb": {"stage": "convert", "inputs": ["reference_normalise"], "params": {"space": "RGB"}},
  "template_rgb": {"stage": "template", "inputs": ["reference_convert_rgb"]},
  "learn": {"stage": "learn", "inputs": ["template_rgb"], "sweep": {"input": ["linear", "log"]}},
  "convert_rgb": {"stage": "convert", "inputs": ["normalise"], "params": {"space": "RGB"}},
  "backproject_learned": {"stage": "backproject", "rank_with": "backproject", "inputs": ["convert_rgb", "learn"], "sweep": {"bins": [16, 32]}}
}}
JSON
"$bin" submit "$d/m.json" --db "$d/one.sqlite" --jobs 1 --progress none > "$d/one.out" 2>&1; st=$?
check "the sweep runs on one worker (exit $st)" "[ $st = 0 ]"
"$bin" submit "$d/m.json" --db "$d/two.sqlite" --jobs 2 --progress none > /dev/null 2>&1; st=$?
check "and on two (exit $st)" "[ $st = 0 ]"
dump() {
  q "$1" "SELECT ej.node, ej.coords, j.key, a.checksum FROM experiment_jobs ej JOIN jobs j ON j.key = ej.job_key LEFT JOIN artifacts a ON a.job_key = j.key ORDER BY 1, 2"
  q "$1" "SELECT node, analysis, measure, bins, scope, subset, space, normalised, printf('%.12f %.12f %.12f', value, lo, hi), rank, tied FROM rankings ORDER BY seq"
}
dump "$d/one.sqlite" > "$d/one.txt"; dump "$d/two.sqlite" > "$d/two.txt"
check "one worker and two store the same jobs, artifacts and rankings, byte for byte ($(wc -l < "$d/one.txt") rows)" "cmp -s $d/one.txt $d/two.txt"
ranked=$(q "$d/one.sqlite" "SELECT DISTINCT space FROM rankings WHERE analysis = 'detectability' AND node = 'backproject' ORDER BY 1" | tr '\n' ' ')
check "the learned spaces are ranked in the fixed spaces' ranking: $ranked" "[[ \"\$ranked\" == *FisherLin*FisherLog*ICtCp*Lab*LogChroma*LogInv*Oklab*RGB* ]]"
check "no ranking of their own" "[ \"\$(q $d/one.sqlite \"SELECT count(*) FROM rankings WHERE node = 'backproject_learned'\")\" = 0 ]"
check "a projection per colour, input and normalisation" "[ \"\$(q $d/one.sqlite 'SELECT count(*) FROM learned_projections')\" = 48 ]"
units=$(q "$d/one.sqlite" "SELECT DISTINCT units FROM rankings WHERE analysis = 'detectability' AND node = 'backproject'" | tr '\n' ' ')
check "learned and fixed spaces are paired on the same 6 renders (units: $units)" "[ \"\$units\" = '6 ' ]"
claims=$("$bin" report --db "$d/one.sqlite" claims 2>&1)
check "the study's claims are not judged on rankings with more than its 21 spaces, and the report says so" "[[ \"\$claims\" == *'Not judged: experiment beyond-small ranks spaces beyond the study'* ]]"
rep=$("$bin" report --db "$d/one.sqlite" detectability 2>&1)
check "the report says per colour where the study's, the newer and the learned spaces stand" "grep -q \"^Beyond the study's 21 spaces\" <<< \"\$rep\" && grep -A2 \"^Beyond the study's 21\" <<< \"\$rep\" | grep -q '^all .*(.*).*(.*).*Fisher'"
out=$("$bin" submit "$d/m.json" --db "$d/one.sqlite" --progress none 2>&1)
check "a rerun computes nothing and keeps the rankings" "[[ \"\$out\" == *'executed 0, cached'* ]] && [[ \"\$out\" != *'ranked configurations'* ]]"
sed 's/"rank_with": "backproject", //' "$d/m.json" > "$d/apart.json"
out=$("$bin" submit "$d/apart.json" --db "$d/one.sqlite" --progress none 2>&1)
check "without rank_with the same results are ranked apart, recomputed though no job ran" "[[ \"\$out\" == *'executed 0, cached'* ]] && [[ \"\$out\" == *'ranked configurations'* ]] && [ \"\$(q $d/one.sqlite \"SELECT count(DISTINCT space) FROM rankings WHERE node = 'backproject_learned'\")\" = 2 ]"

# ---- mistakes -------------------------------------------------------------------
sed 's/"inputs": \["template_rgb"\]/"inputs": ["template"]/' "$d/m.json" > "$d/wrong.json"
out=$("$bin" submit "$d/wrong.json" --db "$d/wrong.sqlite" --progress none 2>&1); st=$?
check "learn on Lab templates fails those jobs naming the stage and the space (exit $st)" "[ $st != 0 ] && [[ \"\$out\" == *'learn'*'the training templates must be in RGB, got Lab'* ]]"
before=$(q "$d/one.sqlite" "SELECT count(*) FROM jobs")
sed 's/"rank_with": "backproject"/"rank_with": "backprojekt"/' "$d/m.json" > "$d/typo.json"
out=$("$bin" submit "$d/typo.json" --db "$d/one.sqlite" --progress none 2>&1); st=$?
check "a rank_with naming no node is refused with its pointer, exit 2 (got $st)" "[ $st = 2 ] && [[ \"\$out\" == *'/nodes/backproject_learned/rank_with'*\"no node 'backprojekt' to rank with\"* ]]"
check "and nothing stored changed" "[ \"\$(q $d/one.sqlite 'SELECT count(*) FROM jobs')\" = $before ]"
sed 's/"rank_with": "backproject", "inputs": \["convert_rgb", "learn"\], "sweep": {"bins": \[16, 32\]}/"rank_with": "backproject", "inputs": ["convert_rgb", "learn"], "sweep": {"bins": [16, 32, 64]}/' "$d/m.json" > "$d/bins.json"
out=$("$bin" submit "$d/bins.json" --db "$d/bins.sqlite" --progress none 2>&1); st=$?
check "joined nodes scored at other bins are refused before anything runs (exit $st)" "[ $st = 2 ] && [[ \"\$out\" == *'/nodes/backproject_learned/rank_with'*'scored alike'* ]] && [ ! -f $d/bins.sqlite ]"
sed 's/"sweep": {"input": \["linear", "log"\]}/"sweep": {"input": ["linear", "log"], "ridge": [0, 0.001]}/' "$d/m.json" > "$d/ridge.json"
out=$("$bin" submit "$d/ridge.json" --db "$d/ridge.sqlite" --progress none 2>&1); st=$?
check "a sweep on one side of a join is refused: its units would not pair (exit $st)" "[ $st = 2 ] && [[ \"\$out\" == *'ridge'*'pair the same units'* ]]"
python3 - "$d/m.json" "$d/twice.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
n = m["nodes"]
n["learn_big"] = {"stage": "learn", "inputs": ["template_rgb"], "params": {"ridge": 100}, "sweep": {"input": ["linear", "log"]}}
n["backproject_learned_big"] = {"stage": "backproject", "rank_with": "backproject", "inputs": ["convert_rgb", "learn_big"], "sweep": {"bins": [16, 32]}}
json.dump(m, open(sys.argv[2], "w"))
PY
out=$("$bin" submit "$d/twice.json" --db "$d/twice.sqlite" --progress none 2>&1); st=$?
check "two joined nodes making the same configuration are an error, not a sum (exit $st)" "[ $st != 0 ] && [[ \"\$out\" == *'rankings: Fisher'*' comes from node backproject_learned and from node backproject_learned_big, which rank_with joins'* ]]"
exit $fail
