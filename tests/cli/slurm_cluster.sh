#!/usr/bin/env bash
# The cluster backend against a real Slurm: Debian's slurmctld and slurmd,
# single node, started here by scripts/slurm-local.sh (as root, without
# systemd) and stopped on exit. Skipped (77) where Slurm is not installed:
# `make deps-optional` installs it.
#   1. the quick experiment in 4 shards, merged: every view equals a local run's;
#      the shard files: no job in two shards, every read from an earlier wave;
#   2. merging twice, and in reverse order, gives the same database; a foreign,
#      corrupt, newer or unrelated shard is refused and changes nothing;
#   3. scancel of a running task: status names the shard and its log, resume
#      reruns only the missing jobs, and the views then equal a local run's;
#   4. a stage failing on one input: --wait exits non-zero, status names the
#      failure and its log, the other shards' results are kept.
source "$(dirname "$0")/checks.sh"
bin=$1 toy=$2 src=$3
slurm_local="$src/scripts/slurm-local.sh"
sd=$d/slurm
bash "$slurm_local" start "$sd" > "$d/slurm-start.log" 2>&1
rc=$?
if [ $rc = 77 ]; then
    cat "$d/slurm-start.log"
    echo "skipped: no Slurm here (make deps-optional installs slurmctld, slurmd and slurm-client; the test runs as root)"
    exit 77
fi
if [ $rc != 0 ]; then
    cat "$d/slurm-start.log"
    exit 1
fi
trap 'bash "$slurm_local" stop "$sd" > /dev/null 2>&1; [ -n "${KEEP:-}" ] || rm -rf "$d"' EXIT
eval "$(bash "$slurm_local" env "$sd")"

run_json() { python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$1" "$2"; }
# Waits until no job of cluster run $2 of database $1 is queued or running.
wait_run() {
    local names
    names=$(run_json "$1.runs/$2/run.json" "','.join([w['job_name'] for w in r['waves']] + [r['merge']['job_name']])")
    for _ in $(seq 1 600); do
        [ -z "$(squeue --noheader --array --name="$names" 2> /dev/null)" ] && return 0
        sleep 0.5
    done
    echo "cluster run $2 of $1 did not end"; return 1
}
views() {  # every view but job_overview (when and why jobs ran) as CSV into $2
    "$bin" export --db "$1" --format csv --out "$2" > /dev/null && rm -f "$2/job_overview.csv"
}
q1() { "$bin" query --db "$1" "$2" | tail -1; }
checksums() { "$bin" query --db "$1" "SELECT job_key, size, checksum FROM artifacts ORDER BY job_key"; }
# What a refused merge must leave as it was besides the views: jobs with their status and error,
# membership, runs, experiments.
state() {
    "$bin" query --db "$1" "SELECT key, status, coalesce(error, '') FROM jobs ORDER BY key"
    "$bin" query --db "$1" "SELECT experiment_id, node, coords, job_key FROM experiment_jobs ORDER BY 1, 2, 3"
    "$bin" query --db "$1" "SELECT id, status, executed FROM runs UNION ALL SELECT id, status, name FROM experiments"
}

# ---- 1. quick in 4 shards --------------------------------------------------
q=$d/q
mkdir -p "$q"
# Held, so the database can be copied as it is before any merge (for 2.).
"$bin" submit "$src/experiments/quick.json" --db "$q/c.sqlite" --backend slurm --shards 4 --sbatch-arg=--hold > "$q/submit.out" 2>&1
st=$?
check "submit --backend slurm submits (exit $st)" "[ $st = 0 ] && grep -q 'wave 1: 4 shards' $q/submit.out"
cp "$q/c.sqlite" "$q/pre.sqlite"
ids=$(run_json "$q/c.sqlite.runs/1/run.json" "' '.join([w['job_id'] for w in r['waves']] + [r['merge']['job_id']])")
# shellcheck disable=SC2086
scontrol release $ids
wait_run "$q/c.sqlite" 1
"$bin" status --db "$q/c.sqlite" > "$q/status.out" 2>&1
check "status: every shard done, merged, the experiment complete" \
    "grep -q 'wave 1 (Slurm job [0-9]*): 4 shards: 4 done' $q/status.out && grep -q 'experiment complete' $q/status.out && grep -q 'experiment quick: complete' $q/status.out"
"$bin" submit "$src/experiments/quick.json" --db "$q/local.sqlite" --quiet > /dev/null 2>&1
views "$q/c.sqlite" "$q/v-cluster"
views "$q/local.sqlite" "$q/v-local"
n=$(ls "$q/v-local" | wc -l)
check "every view of the merged run equals a local run's, byte for byte ($n views)" "[ $n -ge 15 ] && diff -r $q/v-local $q/v-cluster > /dev/null"
check "and so do the artifacts' checksums" "diff <(checksums $q/c.sqlite) <(checksums $q/local.sqlite) > /dev/null"
max_array=$(scontrol show config | awk '/^MaxArraySize/ {print $3}')
plan_check=$(python3 - "$q/c.sqlite.runs/1" "$max_array" <<'PY'
import json, sys, glob, os
run, limit = sys.argv[1], int(sys.argv[2])
seen, problems = {}, []
for f in sorted(glob.glob(run + "/wave-*/shard-*.json")):
    s = json.load(open(f))
    for j in s["jobs"]:
        if j["run"]:
            if j["key"] in seen: problems.append(f"{j['key']} in {seen[j['key']]} and {f}")
            seen[j["key"]] = f
        elif "read" in j:
            src = s["read"][j["read"]]
            if src != "inputs.sqlite" and int(src.split("/")[0].split("-")[1]) >= s["wave"]:
                problems.append(f"{f} reads {src}, not an earlier wave")
r = json.load(open(run + "/run.json"))
for w in r["waves"]:
    if w["shards"] > limit: problems.append(f"{w['shards']} shards > MaxArraySize {limit}")
print(len(seen), len(problems), "; ".join(problems[:3]))
PY
)
keys=$(q1 "$q/c.sqlite" "SELECT count(DISTINCT job_key) FROM experiment_jobs")
check "the shard files: each of the $keys jobs in exactly one shard, reads only from earlier waves, within MaxArraySize $max_array ($plan_check)" \
    "[ \"$plan_check\" = \"$keys 0 \" ]"

# ---- 2. merging: idempotent, order-free, refusing what is not a shard of it --
mapfile -t shards < <(ls "$q"/c.sqlite.runs/1/wave-*/shard-*.sqlite | sort)
cp "$q/pre.sqlite" "$q/a.sqlite"
cp "$q/pre.sqlite" "$q/b.sqlite"
"$bin" merge --db "$q/a.sqlite" "${shards[@]}" > "$q/merge-a.out" 2>&1
out=$("$bin" merge --db "$q/a.sqlite" "${shards[@]}" 2>&1)
check "merging the same shards again takes nothing" "[ \$(grep -c '): 0 jobs taken' <<< \"\$out\") = ${#shards[@]} ]"
mapfile -t reversed < <(printf '%s\n' "${shards[@]}" | sort -r)
"$bin" merge --db "$q/b.sqlite" "${reversed[@]}" > /dev/null 2>&1
views "$q/a.sqlite" "$q/v-a"
views "$q/b.sqlite" "$q/v-b"
check "merged twice, and in reverse order: the same views as the merge job's" "diff -r $q/v-cluster $q/v-a > /dev/null && diff -r $q/v-cluster $q/v-b > /dev/null"
check "and the same artifacts" "diff <(checksums $q/a.sqlite) <(checksums $q/b.sqlite) > /dev/null && diff <(checksums $q/a.sqlite) <(checksums $q/c.sqlite) > /dev/null"

# A merge tree: two groups of shards merged into intermediate shards, then those into the database.
half=$(( ${#shards[@]} / 2 ))
"$bin" merge --into "$q/t1.sqlite" "${shards[@]:0:$half}" > /dev/null 2>&1
"$bin" merge --into "$q/t2.sqlite" "${shards[@]:$half}" > /dev/null 2>&1
cp "$q/pre.sqlite" "$q/t.sqlite"
"$bin" merge --db "$q/t.sqlite" "$q/t2.sqlite" "$q/t1.sqlite" > /dev/null 2>&1
views "$q/t.sqlite" "$q/v-t"
check "merged as a tree (${#shards[@]} shards into 2, then those): the same views and artifacts" \
    "diff -r $q/v-cluster $q/v-t > /dev/null && diff <(checksums $q/a.sqlite) <(checksums $q/t.sqlite) > /dev/null"
out=$("$bin" merge --into "$q/t1.sqlite" "${shards[0]}" 2>&1)
st=$?
check "--into never overwrites a file (exit $st)" "[ $st != 0 ] && [[ \"\$out\" == *exists* ]]"

cp "$q/pre.sqlite" "$q/r.sqlite"
views "$q/r.sqlite" "$q/v-before"
checksums "$q/r.sqlite" > "$q/sums-before"
state "$q/r.sqlite" > "$q/state-before"
refused() {  # $1: what, $2: the shard file, $3: what the message says
    local out st
    out=$("$bin" merge --db "$q/r.sqlite" "$2" 2>&1)
    st=$?
    views "$q/r.sqlite" "$q/v-after"
    check "$1 is refused (exit $st), saying so, and the database is unchanged" \
        "[ $st = 2 ] && [[ \"\$out\" == *\"$3\"* ]] && diff -r $q/v-before $q/v-after > /dev/null && diff $q/sums-before <(checksums $q/r.sqlite) > /dev/null && diff $q/state-before <(state $q/r.sqlite) > /dev/null"
}
cp "${shards[1]}" "$q/corrupt.sqlite"
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute(\"UPDATE artifacts SET data = zeroblob(length(data)) WHERE job_key = (SELECT max(job_key) FROM artifacts)\"); c.commit()" "$q/corrupt.sqlite"
refused "a shard with a corrupt artifact" "$q/corrupt.sqlite" "does not match its checksum"
cp "${shards[1]}" "$q/newer.sqlite"
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute(\"UPDATE meta SET value = '99' WHERE key = 'schema_version'\"); c.commit()" "$q/newer.sqlite"
refused "a shard of a newer schema" "$q/newer.sqlite" "newer chromasweep"
refused "a database that is no shard" "$q/local.sqlite" "records no shard"
head -c 5000 /dev/urandom > "$q/noise.sqlite"
refused "a file that is not SQLite" "$q/noise.sqlite" "not an SQLite file"
cp "${shards[1]}" "$q/other.sqlite"
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute(\"UPDATE meta SET value = '0123' WHERE key = 'shard_manifest'\"); c.commit()" "$q/other.sqlite"
refused "a shard planned from another manifest" "$q/other.sqlite" "another manifest"
cp "${shards[1]}" "$q/named.sqlite"
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute(\"INSERT INTO meta VALUES('result_table:experiment_jobs', '1')\"); c.commit()" "$q/named.sqlite"
refused "a shard naming a table of the schema as a result table" "$q/named.sqlite" "has result table 'experiment_jobs'"

# ---- 3. scancel a running task, then resume ----------------------------------
s=$d/s
mkdir -p "$s"
cat > "$s/m.json" <<'JSON'
{"experiment": "slow", "nodes": {
  "search": {"stage": "search", "params": {"width": 960, "height": 768}, "sweep": {"target": ["blue cup", "yellow cup", "green cup", "violet book", "red can", "orange can"], "start": [0, 1]}, "zip": [{"space": ["C1C2C3", "RGB"], "normalised": [false, false]}]}}}
JSON
"$bin" submit "$s/m.json" --db "$s/c.sqlite" --backend slurm --shards 4 > "$s/submit.out" 2>&1
array=$(run_json "$s/c.sqlite.runs/1/run.json" "r['waves'][-1]['job_id']")
w=$(run_json "$s/c.sqlite.runs/1/run.json" "len(r['waves']) - 1")
log=$s/c.sqlite.runs/1/wave-$w/shard-1.log
for _ in $(seq 1 600); do grep -q 'jobs, 0 read' "$log" 2> /dev/null && break; sleep 0.1; done
started=$(grep -c 'jobs, 0 read' "$log" 2> /dev/null)
published=$(ls "$s/c.sqlite.runs/1/wave-$w/shard-1.sqlite" 2> /dev/null | wc -l)
scancel "${array}_1"
check "the task of shard 1 was running when it was cancelled (started $started, published $published)" "[ \"$started\" = 1 ] && [ $published = 0 ]"
wait_run "$s/c.sqlite" 1
"$bin" status --db "$s/c.sqlite" > "$s/status.out" 2>&1
check "status names the cancelled shard and its log" "grep -q 'shard 1: \(stopped\|lost\).*log .*wave-$w/shard-1.log' $s/status.out && grep -q 'jobs missing' $s/status.out"
missing=$(q1 "$s/c.sqlite" "SELECT count(*) FROM experiment_jobs ej LEFT JOIN jobs j ON j.key = ej.job_key WHERE j.status IS NOT 'done'")
out=$("$bin" resume --db "$s/c.sqlite" --wait --poll-seconds 0.5 2>&1)
st=$?
echo "$out" > "$s/resume.out"
rerun=$(run_json "$s/c.sqlite.runs/2/run.json" "r['members']" 2> /dev/null)
check "resume reruns only the $missing missing jobs (exit $st, resubmitted $rerun)" "[ $st = 0 ] && [ \"$missing\" -gt 0 ] && [ \"$missing\" -lt 24 ] && [ \"$rerun\" = \"$missing\" ]"
"$bin" submit "$s/m.json" --db "$s/local.sqlite" --quiet > /dev/null 2>&1
views "$s/c.sqlite" "$s/v-cluster"
views "$s/local.sqlite" "$s/v-local"
check "and then every view equals a local run's" "diff -r $s/v-local $s/v-cluster > /dev/null && [ \$(ls $s/v-local | wc -l) -ge 3 ]"
check "status says the first run was resumed as the second" "\"$bin\" status --db $s/c.sqlite | grep -q 'resumed as run 2'"

# ---- 3b. SIGKILL (a node lost): the last snapshot a task published counts ----
k=$d/k
mkdir -p "$k"
"$bin" submit "$s/m.json" --db "$k/c.sqlite" --backend slurm --shards 1 --publish-minutes 0.01 > "$k/submit.out" 2>&1
array=$(run_json "$k/c.sqlite.runs/1/run.json" "r['waves'][-1]['job_id']")
snap=$k/c.sqlite.runs/1/wave-0/shard-0.partial.sqlite
for _ in $(seq 1 600); do
    [ -f "$snap" ] && [ "$(q1 "$snap" "SELECT count(*) FROM jobs WHERE status = 'done'" 2> /dev/null)" -ge 2 ] 2> /dev/null && break
    sleep 0.1
done
scancel --signal=KILL --full "${array}_0"
wait_run "$k/c.sqlite" 1
kept=$(q1 "$snap" "SELECT count(*) FROM jobs WHERE status = 'done'")
merged=$(q1 "$k/c.sqlite" "SELECT count(*) FROM jobs WHERE status = 'done'")
check "a task killed at once leaves its last snapshot ($kept jobs), and the merge keeps them ($merged)" "[ \"$kept\" -ge 2 ] && [ \"$kept\" -lt 24 ] && [ \"$merged\" = \"$kept\" ]"
"$bin" status --db "$k/c.sqlite" > "$k/status.out" 2>&1
check "status calls it stopped, naming what was kept" "grep -q 'shard 0: stopped: $kept jobs finished, kept in shard-0.partial.sqlite' $k/status.out"
# The task run again (as a requeue would, here by hand) goes on from its snapshot.
out=$("$bin" worker --shard "$k/c.sqlite.runs/1/wave-0/shard-0.json" --jobs 2 --quiet 2>&1)
check "a task run again goes on from its snapshot: it computes only the $((24 - kept)) jobs left" \
    "[[ \"\$out\" == *\"going on from $kept jobs done\"* ]] && [[ \"\$out\" == *\"executed $((24 - kept)), cached $kept,\"* ]]"
"$bin" merge --db "$k/c.sqlite" --run 1 > /dev/null 2>&1
check "and merged, the experiment is complete" "[ \"\$(q1 $k/c.sqlite \"SELECT status FROM experiments\")\" = complete ]"

# ---- 4. a stage failing on one input -----------------------------------------
f=$d/f
mkdir -p "$f"
cat > "$f/m.json" <<'JSON'
{"experiment": "fails", "nodes": {
  "a": {"stage": "toy.constant", "sweep": {"value": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]}},
  "b": {"stage": "toy.sum", "inputs": ["a"], "params": {"fail_if": 5}}}}
JSON
out=$("$toy" submit "$f/m.json" --db "$f/c.sqlite" --backend slurm --shards 3 --wait --poll-seconds 0.5 2>&1)
st=$?
check "--wait exits 1 when a task fails (exit $st)" "[ $st = 1 ]"
check "the failure is reported with its shard's log" "[[ \"\$out\" == *'1 jobs failed or skipped; log '*'/wave-0/shard-'*'.log'* ]]"
done_jobs=$(q1 "$f/c.sqlite" "SELECT count(*) FROM jobs WHERE status = 'done'")
error=$(q1 "$f/c.sqlite" "SELECT count(*) FROM jobs WHERE status = 'failed' AND error <> ''")
check "the other shards' results are kept ($done_jobs of 24 jobs done; the failure recorded with its message)" "[ \"$done_jobs\" = 23 ] && [ \"$error\" = 1 ]"
check "and the experiment is failed, not complete" "\"$toy\" status --db $f/c.sqlite | grep -q 'experiment fails: failed'"

# ---- recommend's manifest (gathered inputs, cross-validated templates) on the cluster --------------
r="$d/recommend"
"$bin" make-dataset "$r/data" --photos 6 > /dev/null
"$bin" recommend "$r/data/coco" --out "$r/local" --folds 3 --spaces Lab,rg --bins 16,32 --progress none > /dev/null 2>&1
out=$("$bin" submit "$r/local/recommend.manifest.json" --db "$r/cluster.sqlite" --backend slurm --shards 3 --wait --poll-seconds 0.5 2>&1); st=$?
views() { "$bin" query --db "$1" --format csv "SELECT space, normalised, bins, colour, images, tp, fp, fn, printf('%.12f', ap) FROM detectability ORDER BY 1, 2, 3, 4"
          "$bin" query --db "$1" --format csv "SELECT label, measure, subset, printf('%.12f', value), printf('%.12f', lo), printf('%.12f', hi), tied FROM rankings ORDER BY node, analysis, measure, subset, scope, label"; }
check "recommend's manifest (pools of gathered conversions, fold holdouts) runs through Slurm (exit $st)" "[ $st = 0 ]"
check "and gives the local run's detectability and rankings, byte for byte" "[ \"\$(views $r/local/recommend.sqlite)\" = \"\$(views $r/cluster.sqlite)\" ] && [ \$(views $r/cluster.sqlite | wc -l) -gt 100 ]"
exit $fail
