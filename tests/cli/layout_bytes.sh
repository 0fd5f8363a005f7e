#!/usr/bin/env bash
# scripts/layout_bytes.py (docs/benchmarks.md, "The floor for 1.5 GB") on a
# small real sweep: it reads the database without changing it, copies every
# row into each candidate layout (the counts in its JSON are the database's),
# and the numbered layouts it measures are smaller than the ones they replace;
# pointed at the database itself as its scratch file, it refuses.
source "$(dirname "$0")/checks.sh"
bin=$1
root=$2
q() { "$bin" query --db "$1" "$2" --format csv | tail -n +2; }
cat > "$d/m.json" <<'JSON'
{"experiment": "layout-small", "nodes": {
  "render": {"stage": "render", "params": {"width": 96, "height": 80}, "sweep": {"shape": ["sphere", "cube"], "camera": [0, 6], "lighting": [0, 77]}},
  "reference": {"stage": "render", "params": {"width": 96, "height": 80, "camera": 0, "lighting": 54}, "sweep": {"shape": ["sphere"]}},
  "normalise": {"stage": "normalise", "inputs": ["render"], "sweep": {"mode": ["none", "pixelwise"]}},
  "reference_normalise": {"stage": "normalise", "inputs": ["reference"], "sweep": {"mode": ["none", "pixelwise"]}},
  "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "Lab", "HSV"]}},
  "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "sweep": {"space": ["RGB", "Lab", "HSV"]}},
  "template": {"stage": "template", "inputs": ["reference_convert"]},
  "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "sweep": {"bins": [16, 32]}}
}}
JSON
"$bin" submit "$d/m.json" --db "$d/r.sqlite" --progress none > "$d/submit.log" 2>&1
check "the sweep runs (exit $?)" "[ -s $d/r.sqlite ]"
before=$(sha256sum < "$d/r.sqlite")
out=$(/usr/bin/python3 "$root/scripts/layout_bytes.py" "$d/r.sqlite" --scratch "$d/scratch.sqlite" --json "$d/l.json" 2>&1); st=$?
check "it runs (exit $st)" "[ $st = 0 ]"
check "and leaves the database as it was" "[ \"$before\" = \"\$(sha256sum < $d/r.sqlite)\" ]"
rows=$(q "$d/r.sqlite" "SELECT (SELECT count(*) FROM backproject_counts) || ' ' || (SELECT count(*) FROM jobs) || ' ' || (SELECT count(*) FROM experiment_jobs)")
got=$(/usr/bin/python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['rows']; print(r['backproject_counts'], r['jobs'], r['experiment_jobs'])" "$d/l.json")
check "every row measured: $got (the database: $rows)" "[ \"$got\" = \"$rows\" ] && [ \"${got%% *}\" -gt 100 ]"
copied=$(/usr/bin/python3 - "$d/scratch.sqlite" <<'PY'
import sqlite3, sys
s = sqlite3.connect(sys.argv[1])
print(*(s.execute(f"SELECT count(*) FROM {t}").fetchone()[0] for t in ("bp_rows", "bp_rows_nc", "jobs_blob", "job_numbers", "ej_num")))
# the numbered rows joined back are the rows as they are
print(s.execute("SELECT count(*) FROM (SELECT j.job_key, r.label, r.colour, r.tp, r.fp, r.fn, r.ap, j.space, j.bins FROM bp_rows r JOIN bp_jobs j ON j.job = r.job "
                "EXCEPT SELECT job_key, label, colour, tp, fp, fn, ap, space, bins FROM bp)").fetchone()[0])
PY
)
b=${rows%% *}; rest=${rows#* }; j=${rest%% *}; m=${rest#* }
check "each layout holds every row, the numbered rows joined back equal to them ($copied)" "[ \"$copied\" = \"$b $b $j $j $m
0\" ]"
sizes=$(/usr/bin/python3 -c "
import json,sys; p=json.load(open(sys.argv[1]))['packed']
print(int(p['backproject_counts: numbered (per-job table + rows)'] < p['backproject_counts: as it is']), int(p['jobs: keys as 16-byte blobs'] < p['jobs: as it is']))" "$d/l.json")
check "numbered rows and blob keys are smaller ($sizes)" "[ \"$sizes\" = '1 1' ]"
out=$(/usr/bin/python3 "$root/scripts/layout_bytes.py" "$d/r.sqlite" --scratch "$d/r.sqlite" 2>&1); st=$?
check "its own database as the scratch file is refused (exit $st)" "[ $st != 0 ] && [[ \"\$out\" == *'--scratch must not be the database itself'* ]]"
out=$(/usr/bin/python3 "$root/scripts/layout_bytes.py" "$d/none.sqlite" --scratch "$d/s2.sqlite" 2>&1); st=$?
check "a missing database is refused naming it (exit $st)" "[ $st != 0 ] && [[ \"\$out\" == *\"no database at $d/none.sqlite\"* ]]"
exit $fail
