#!/usr/bin/env python3
"""Scale-out benchmarks of docs/benchmarks.md (docs/cluster.md), through the real command line.

Usage: bench_scaleout.py BUILD_DIR [--pairs N] [--shards K] [--cameras C] [--only overhead|merge|planning]...
  overhead  an experiment run here (submit, --jobs 2) and through a local single-node Slurm
            (scripts/slurm-local.sh; submit --backend slurm --shards K --cpus-per-task 1 --wait:
            two tasks at once on the same two cores), in turn, each in a fresh database: wall-time
            ratio pair by pair, median. Experiments: paper-real, and paper-synthetic with C of its
            12 cameras (a larger synthetic subset).
  merge     the whole paper-synthetic sweep through the local Slurm in K shards: the merge job's own
            time and jobs a second (from its log) against the sweep's.
  planning  a generated toy manifest of 10^7 jobs (10^5 sources x 100 consumers) planned into
            shards and submitted held (sbatch --hold), then cancelled: time and peak memory of the
            submitting process, the shard files' size.
Needs root and Slurm (make deps-optional); starts and stops its own Slurm.
"""
import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def timed(cmd):
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout}\n{p.stderr}")
    return time.perf_counter() - t, p.stdout


def subset_manifest(d, cameras):
    m = json.load(open(os.path.join(ROOT, "experiments", "paper-synthetic.json")))
    m["experiment"] = f"paper-synthetic-{cameras}cam"
    m["nodes"]["render"]["sweep"]["camera"] = m["nodes"]["render"]["sweep"]["camera"][:cameras]
    p = os.path.join(d, f"synthetic-{cameras}cam.json")
    with open(p, "w") as f:
        json.dump(m, f)
    return p


def overhead(binary, d, manifests, pairs, shards):
    rows = []
    for name, manifest in manifests:
        ratios, local, cluster = [], [], []
        for k in range(pairs):
            tl, _ = timed([binary, "submit", manifest, "--db", os.path.join(d, f"{name}-l{k}.sqlite"), "--quiet", "--jobs", "2"])
            tc, out = timed([binary, "submit", manifest, "--db", os.path.join(d, f"{name}-c{k}.sqlite"), "--quiet", "--backend", "slurm",
                             "--shards", str(shards), "--cpus-per-task", "1", "--wait", "--poll-seconds", "0.2"])
            local.append(tl), cluster.append(tc), ratios.append(tc / tl)
            merged = json.load(open(os.path.join(d, f"{name}-c{k}.sqlite.runs", "1", "merged.json")))
            print(f"  {name} pair {k}: here {tl:.1f} s, through Slurm {tc:.1f} s, ratio {tc / tl:.2f} "
                  f"(its merge {merged['seconds']:.1f} s for {merged['taken']} jobs)", flush=True)
        rows.append((name, statistics.median(local), statistics.median(cluster), statistics.median(ratios)))
    print("\noverhead (median of pairs): experiment | here s | Slurm s | ratio")
    for r in rows:
        print(f"  {r[0]} | {r[1]:.1f} | {r[2]:.1f} | {r[3]:.2f}")


def merge(binary, d, shards):
    manifest = os.path.join(ROOT, "experiments", "paper-synthetic.json")
    db = os.path.join(d, "synthetic.sqlite")
    t, out = timed([binary, "submit", manifest, "--db", db, "--quiet", "--backend", "slurm", "--shards", str(shards), "--cpus-per-task", "1",
                    "--wait", "--poll-seconds", "1"])
    run_dir = db + ".runs/1"
    log = open(os.path.join(run_dir, "merge.log")).read()
    m = re.search(r"merged (\d+) shards \((\d+) jobs taken, (\d+) already here\) in ([0-9.]+) s \((\d+) jobs/s\)", log)
    ranking = re.search(r"ranked configurations .* in ([0-9.]+) s", log)
    merged = json.load(open(os.path.join(run_dir, "merged.json")))
    # Where the time went: each shard's own run (from its log), by wave.
    rec = json.load(open(os.path.join(run_dir, "run.json")))
    for w, wave in enumerate(rec["waves"]):
        secs = []
        for k in range(wave["shards"]):
            text = open(os.path.join(run_dir, f"wave-{w}", f"shard-{k}.log")).read()
            found = re.findall(r"shard \d+: executed .* in ([0-9.]+) s", text)
            secs.append(float(found[-1]) if found else float("nan"))
        print(f"  wave {w}: {wave['shards']} shards, {wave['jobs']} jobs; task run times: sum {sum(secs):.0f} s, "
              f"max {max(secs):.0f} s, min {min(secs):.0f} s", flush=True)
    print(f"\nmerge: paper-synthetic in {shards} shards: whole submit --wait {t:.0f} s; the merge job: {m.group(1)} shards, "
          f"{m.group(2)} jobs in {m.group(4)} s ({m.group(5)} jobs/s) = {100 * float(m.group(4)) / t:.1f} % of the sweep's time; "
          f"then rankings {ranking.group(1) if ranking else '?'} s; complete {merged['complete']}", flush=True)


def planning(binary_toy, d, sources, consumers):
    m = {"experiment": "big", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": list(range(sources))}},
        "b": {"stage": "toy.sum", "inputs": ["a"], "sweep": {"add": list(range(1, consumers))}}}}
    p = os.path.join(d, "big.json")
    with open(p, "w") as f:
        json.dump(m, f)
    db = os.path.join(d, "big.sqlite")
    cmd = ["/usr/bin/time", "-f", "%e %M", binary_toy, "submit", p, "--db", db, "--quiet", "--backend", "slurm", "--shards", "1000",
           "--sbatch-arg=--hold", "--max-jobs", "20000000"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"planning failed: {r.stdout}\n{r.stderr}")
    secs, kb = r.stderr.strip().splitlines()[-1].split()
    rec = json.load(open(db + ".runs/1/run.json"))
    size = 0
    for root, _, files in os.walk(db + ".runs/1"):
        size += sum(os.path.getsize(os.path.join(root, f)) for f in files if f.endswith(".json"))
    ids = [w["job_id"] for w in rec["waves"]] + [rec["merge"]["job_id"]]
    subprocess.run(["scancel"] + ids)
    print(f"\nplanning: {sources * consumers} jobs into {sum(w['shards'] for w in rec['waves'])} shards in {len(rec['waves'])} waves: "
          f"{secs} s, peak {int(kb) / 1024:.0f} MiB; shard files {size / 1e6:.0f} MB", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--shards", type=int, default=8)
    ap.add_argument("--cameras", type=int, default=2)
    ap.add_argument("--only", action="append", choices=["overhead", "merge", "planning"])
    ap.add_argument("--sources", type=int, default=100000)
    a = ap.parse_args()
    what = a.only or ["overhead", "merge", "planning"]
    binary = os.path.abspath(os.path.join(a.build, "chromasweep"))
    toy = os.path.abspath(os.path.join(a.build, "chromasweep_toy"))
    with tempfile.TemporaryDirectory(dir=os.environ.get("BENCH_DIR")) as d:
        sd = os.path.join(d, "slurm")
        st = subprocess.run(["bash", os.path.join(HERE, "slurm-local.sh"), "start", sd], capture_output=True, text=True)
        if st.returncode != 0:
            sys.exit(f"no local Slurm: {st.stdout}{st.stderr}")
        os.environ["SLURM_CONF"] = os.path.join(sd, "slurm.conf")
        try:
            if "overhead" in what:
                overhead(binary, d, [("paper-real", os.path.join(ROOT, "experiments", "paper-real.json")),
                                     (f"synthetic-{a.cameras}cam", subset_manifest(d, a.cameras))], a.pairs, a.shards)
            if "planning" in what:
                planning(toy, d, a.sources, 100)
            if "merge" in what:
                merge(binary, d, 16 if a.shards == 8 else a.shards)
        finally:
            subprocess.run(["bash", os.path.join(HERE, "slurm-local.sh"), "stop", sd], capture_output=True)


if __name__ == "__main__":
    main()
