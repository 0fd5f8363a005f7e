#!/usr/bin/python3
"""The whole paper sweep on two cores: time, memory, bytes (docs/benchmarks.md, "The whole sweep").

Usage: bench_sweep_report.py BUILD_DIR --work DIR [--reference OLD_CHROMASWEEP] [--json FILE]
       bench_sweep_report.py BUILD_DIR --work DIR --half-only [--full-json FILE] [--json FILE]

Into DIR (it needs about 12 GB with a reference), with BUILD_DIR/chromasweep and,
if given, an earlier build's binary, each in turn, in this one command:

  1. experiments/paper-synthetic.json from an empty database, --jobs 2: the
     whole command's time and peak memory, the database's bytes by table and
     by artifact type, each stage's job time from the job table;
  2. its fully cached rerun (best of 3);
  3. `report --out` on that database;
  4. the same manifest with half the lightings, from empty, two ways: the
     first 66 (0-65) and every other one (0, 2, ..., 130, the full sweep's
     mix of directional and point lights): the full sweep's time, bytes and
     jobs' CPU over each (the cost of a sweep twice as long);
  5. on copies of the full database: a backproject parameter changed (theta
     0.1 -> 0.2), a cluster parameter changed (tol 1e-3 -> 1e-4), and a space
     added (Oklab) to both conversion nodes: each rerun's time, and that
     it rendered nothing.

Step 4 runs for this build only. The reference's step 5 needs a build that
knows the changed parameters and the added space (every build since issue 21
does). Prints the tables as markdown; --json writes every figure.
"""
import argparse
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MANIFEST = os.path.join(ROOT, "experiments", "paper-synthetic.json")


def run(cmd, log):
    """Runs cmd; returns (seconds, peak kB, output). GNU time gives the peak."""
    t = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "PEAK %M"] + cmd, capture_output=True, text=True, cwd=ROOT)
    seconds = time.perf_counter() - t
    out = p.stdout + p.stderr
    with open(log, "a") as f:
        f.write(f"$ {' '.join(cmd)}\n{out}\n[{seconds:.1f} s]\n")
    if p.returncode != 0:
        why = "killed (out of memory?)" if p.returncode in (-9, 137) or "signal 9" in out else f"exit status {p.returncode}"
        raise StepFailed(f"{' '.join(cmd)}: {why}")
    peak = int(re.findall(r"PEAK (\d+)", out)[-1])
    return seconds, peak, out


class StepFailed(RuntimeError):
    pass


def fresh(path):
    for suffix in ("", "-wal", "-shm"):
        if os.path.exists(path + suffix):
            os.remove(path + suffix)


def database_bytes(path):
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    tables = dict(db.execute("SELECT name, sum(pgsize) FROM dbstat GROUP BY name"))
    artifacts = {t: (n, b) for t, n, b in db.execute("SELECT type, count(*), sum(size) FROM artifacts GROUP BY type")}
    stages = {s: (n, secs) for s, n, secs in db.execute("SELECT stage, count(*), sum(seconds) FROM jobs GROUP BY stage")}
    rendered = db.execute("SELECT count(*) FROM jobs WHERE stage = 'render'").fetchone()[0]
    db.close()
    return {"file": os.path.getsize(path), "tables": tables, "artifacts": artifacts, "stages": stages, "renders": rendered}


def manifest_with(edit, path):
    m = json.load(open(MANIFEST))
    edit(m)
    json.dump(m, open(path, "w"), indent=1)
    return path


def half_lightings(m):
    m["experiment"] = "paper-synthetic-half"
    m["nodes"]["render"]["sweep"]["lighting"] = list(range(66))


def even_lightings(m):
    m["experiment"] = "paper-synthetic-even"
    m["nodes"]["render"]["sweep"]["lighting"] = list(range(0, 132, 2))


def half_sweeps(binary, work, log):
    """Step 4: the sweep over half the lightings, two ways: the first 66
    (0-65: all 12 directional lights and 54 point lights) and every other one
    (6 and 60, the full sweep's mix); each one's time, bytes and jobs' CPU."""
    r = {}
    for name, edit in (("half", half_lightings), ("even", even_lightings)):
        hdb = os.path.join(work, f"{name}.sqlite")
        fresh(hdb)
        hm = manifest_with(edit, os.path.join(work, f"{name}.json"))
        r[f"{name}_s"], r[f"{name}_peak_kb"], _ = run([binary, "submit", hm, "--db", hdb, "--jobs", "2", "--quiet"], log)
        r[f"{name}_bytes"] = os.path.getsize(hdb)
        r[f"{name}_job_cpu_s"] = sqlite3.connect(f"file:{hdb}?mode=ro", uri=True).execute("SELECT sum(seconds) FROM jobs").fetchone()[0]
        fresh(hdb)
    return r


def backproject_theta(m):
    m["nodes"]["backproject"].setdefault("params", {})["theta"] = 0.2


def cluster_tol(m):
    m["nodes"]["cluster"].setdefault("params", {})["tol"] = 1e-4


def add_space(m):
    for node in ("convert", "reference_convert"):
        m["nodes"][node]["sweep"]["space"].append("Oklab")


def sweep(binary, work, tag, log, half):
    r = {}
    db = os.path.join(work, f"{tag}.sqlite")
    fresh(db)
    cmd = [binary, "submit", MANIFEST, "--db", db, "--jobs", "2", "--quiet"]
    r["fresh_s"], r["fresh_peak_kb"], _ = run(cmd, log)
    r["bytes"] = database_bytes(db)
    cached = [run(cmd, log) for _ in range(3)]
    r["cached_s"] = min(c[0] for c in cached)
    r["cached_peak_kb"] = max(c[1] for c in cached)
    out_dir = os.path.join(work, f"{tag}-report")
    shutil.rmtree(out_dir, ignore_errors=True)
    r["report_s"], r["report_peak_kb"], _ = run([binary, "report", "--db", db, "--out", out_dir], log)
    r["job_cpu_s"] = sqlite3.connect(f"file:{db}?mode=ro", uri=True).execute("SELECT sum(seconds) FROM jobs").fetchone()[0]
    if half:
        r.update(half_sweeps(binary, work, log))
    for name, edit in (("theta", backproject_theta), ("tol", cluster_tol), ("space", add_space)):
        copy = os.path.join(work, f"{tag}-{name}.sqlite")
        fresh(copy)
        shutil.copyfile(db, copy)
        mp = manifest_with(edit, os.path.join(work, f"{name}.json"))
        before = database_bytes(copy)["renders"]
        try:
            secs, peak, out = run([binary, "submit", mp, "--db", copy, "--jobs", "2", "--quiet"], log)
        except StepFailed as e:  # recorded, not fatal: an earlier build may not manage a step
            r[f"{name}_failed"] = str(e)
            fresh(copy)
            continue
        r[f"{name}_peak_kb"] = peak
        after = database_bytes(copy)
        r[f"{name}_s"] = secs
        r[f"{name}_executed"] = int(re.search(r"executed (\d+)", out).group(1))
        r[f"{name}_renders_added"] = after["renders"] - before
        r[f"{name}_render_jobs_run"] = int(sqlite3.connect(f"file:{copy}?mode=ro", uri=True).execute(
            "SELECT count(*) FROM jobs WHERE stage = 'render' AND run_id = (SELECT max(id) FROM runs)").fetchone()[0])
        fresh(copy)
    return r


def mb(b):
    return f"{b / 1e6:.0f} MB" if b < 1e9 else f"{b / 1e9:.2f} GB"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build")
    ap.add_argument("--work", required=True)
    ap.add_argument("--reference")
    ap.add_argument("--json")
    ap.add_argument("--half-only", action="store_true", help="step 4 alone, for this build (the full sweep's figures from --full-json)")
    ap.add_argument("--full-json", help="with --half-only: an earlier --json of this build, for the full sweep's time and bytes")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    log = os.path.join(args.work, "bench_sweep.log")
    if args.half_only:
        t = half_sweeps(os.path.join(args.build, "chromasweep"), args.work, log)
        full = json.load(open(args.full_json))["this"] if args.full_json else None
        this_db = os.path.join(args.work, "this.sqlite")
        if full and "job_cpu_s" not in full and os.path.exists(this_db):  # a --json from before the figure was kept
            full["job_cpu_s"] = sqlite3.connect(f"file:{this_db}?mode=ro", uri=True).execute("SELECT sum(seconds) FROM jobs").fetchone()[0]
        for name in ("half", "even"):
            line = f"{name}: {t[name + '_s']:.0f} s, {mb(t[name + '_bytes'])}, jobs' CPU {t[name + '_job_cpu_s']:.0f} s"
            if full:
                line += f"; the full sweep {full['fresh_s'] / t[name + '_s']:.2f}x the time, {full['bytes']['file'] / t[name + '_bytes']:.2f}x the bytes"
                if "job_cpu_s" in full:
                    line += f", {full['job_cpu_s'] / t[name + '_job_cpu_s']:.2f}x the jobs' CPU"
            print(line)
        if args.json:
            json.dump(t, open(args.json, "w"), indent=1)
        return
    results = {"this": sweep(os.path.join(args.build, "chromasweep"), args.work, "this", log, half=True)}
    if args.reference:
        results["reference"] = sweep(args.reference, args.work, "reference", log, half=False)
    if args.json:
        json.dump(results, open(args.json, "w"), indent=1)

    cols = [k for k in ("reference", "this") if k in results]
    print("| experiments/paper-synthetic.json, --jobs 2 | " + " | ".join(cols) + (" | ratio |" if len(cols) == 2 else " |"))
    print("|---|" + "---:|" * (len(cols) + (1 if len(cols) == 2 else 0)))

    def row(label, key, fmt, sub=None):
        vals = [(results[c].get(key) if sub is None else sub(results[c])) for c in cols]
        shown = [fmt(v) if v is not None else "failed: " + results[c].get(key.replace("_s", "_failed"), "?") for c, v in zip(cols, vals)]
        ratio = f" | {vals[0] / vals[1]:.2f}×" if len(cols) == 2 and None not in vals and vals[1] else (" |" if len(cols) == 2 else "")
        print(f"| {label} | " + " | ".join(shown) + ratio)

    row("fresh database: whole command", "fresh_s", lambda v: f"{v:.0f} s ({v / 60:.1f} min)")
    row("peak memory", "fresh_peak_kb", lambda v: f"{v / 1e6:.2f} GB")
    row("database", None, mb, sub=lambda r: r["bytes"]["file"])
    row("fully cached rerun (best of 3)", "cached_s", lambda v: f"{v:.1f} s")
    row("its peak memory", "cached_peak_kb", lambda v: f"{v / 1e6:.2f} GB")
    row("`report --out` on it", "report_s", lambda v: f"{v:.1f} s")
    row("its peak memory", "report_peak_kb", lambda v: f"{v / 1e6:.2f} GB")
    for name, label in (("theta", "backproject theta 0.1 → 0.2"), ("tol", "cluster tol 1e-3 → 1e-4"), ("space", "a space added (Oklab)")):
        row(f"{label}: rerun", f"{name}_s", lambda v: f"{v:.0f} s")
    print()
    t = results["this"]
    for name, label in (("half", "the first 66"), ("even", "every other one")):
        print(f"Half the lightings, {label}: {t[name + '_s']:.0f} s, {mb(t[name + '_bytes'])}, jobs' CPU {t[name + '_job_cpu_s']:.0f} s; "
              f"the full sweep is {t['fresh_s'] / t[name + '_s']:.2f}× the time, {t['bytes']['file'] / t[name + '_bytes']:.2f}× the bytes "
              f"and {t['job_cpu_s'] / t[name + '_job_cpu_s']:.2f}× the jobs' CPU.")
    for c in cols:
        r = results[c]
        done = [n for n in ("theta", "tol", "space") if n + "_s" in r]
        print(f"\n{c}: renders run by the parameter changes: " + ", ".join(f"{n} {r[n + '_render_jobs_run']}" for n in done)
              + "; jobs executed: " + ", ".join(f"{n} {r[n + '_executed']}" for n in done)
              + "; peak memory: " + ", ".join(f"{n} {r[n + '_peak_kb'] / 1e6:.2f} GB" for n in done))
        print(f"{c}: bytes by table: " + ", ".join(f"{k} {mb(v)}" for k, v in sorted(r["bytes"]["tables"].items(), key=lambda kv: -kv[1])[:8]))
        print(f"{c}: artifacts: " + ", ".join(f"{k} {n} ({mb(b)})" for k, (n, b) in r["bytes"]["artifacts"].items()))
        print(f"{c}: job time by stage: " + ", ".join(f"{k} {n} jobs {s:.0f} s" for k, (n, s) in r["bytes"]["stages"].items()))


if __name__ == "__main__":
    main()
