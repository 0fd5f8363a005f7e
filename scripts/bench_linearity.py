#!/usr/bin/python3
"""Why the full paper sweep costs more than twice its first half (docs/benchmarks.md,
"Twice the lightings: where the extra goes").

Usage: bench_linearity.py BUILD_DIR --work DIR [--json FILE]

The same jobs, those of lightings 0-65, are run four ways in one command, and
each way's job seconds are summed by stage over exactly the jobs every way ran
(matched by key, so the sets are equal):

  small  the first-66 manifest into an empty database: a 0.6 M-job plan, a
         database growing from nothing (the half sweep of bench_sweep_report.py);
  large-db  the same manifest into a copy of a database that already holds
         lightings 66-131: the same plan, a database twice the size;
  large-plan  the full manifest into another copy of it: the 1.2 M-job plan,
         of which only the lightings 0-65 run (the rest is cached);
  full   the full manifest into an empty database: both halves run.

then `small` again, to see how far the machine drifted over the hour. If
large-db is slower than small, the extra grows with the database; if only
large-plan and full are, it grows with the plan; if only full, with the length
of the run (both halves executing in one process). Each run's wall time and
its process CPU (user and system) come from GNU time, its bytes read and
written (through the page cache: SQLite's reads and writes of the database
and its write-ahead log) from /proc/PID/io.
"""
import argparse
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time

from bench_sweep_report import MANIFEST, ROOT, fresh, manifest_with


def manifest(work, name, lightings):
    def edit(m):
        m["experiment"] = f"paper-synthetic-{name}"
        m["nodes"]["render"]["sweep"]["lighting"] = lightings
    return manifest_with(edit, os.path.join(work, f"{name}.json"))


def io_of_child(pid):
    """The I/O counters (/proc/PID/io: bytes and calls read and written,
    the page cache's included) of the process GNU time (pid) runs, or None."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            for child in f.read().split():
                with open(f"/proc/{child}/io") as g:
                    return {k: int(v) for k, v in (line.split(": ") for line in g.read().split("\n") if line)}
    except OSError:
        return None
    return None


def submit(binary, manifest_path, db, log):
    """Runs one submit; returns wall seconds, user and system CPU seconds,
    peak kB, and its I/O counters as last read, every 0.5 s, while it ran."""
    cmd = ["/usr/bin/time", "-f", "TIME %e %U %S %M", binary, "submit", manifest_path, "--db", db, "--jobs", "2", "--quiet"]
    t = time.perf_counter()
    # Its output to a file, not a pipe, which a chatty run could fill while nothing reads it.
    with tempfile.TemporaryFile(mode="w+") as f:
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
        io = {}
        while p.poll() is None:
            io = io_of_child(p.pid) or io
            time.sleep(0.5)
        f.seek(0)
        out = f.read()
    wall = time.perf_counter() - t
    with open(log, "a") as f:
        f.write(f"$ {' '.join(cmd)}\n{out}\n[{wall:.1f} s]\n")
    if p.returncode != 0:
        sys.exit(f"bench_linearity: {' '.join(cmd)} failed with exit status {p.returncode} (log: {log})")
    _, user, system, peak = re.findall(r"TIME (\S+) (\S+) (\S+) (\d+)", out)[-1]
    return {"wall_s": wall, "user_s": float(user), "system_s": float(system), "peak_kb": int(peak),
            "read_bytes": io.get("rchar", 0), "written_bytes": io.get("wchar", 0), "read_calls": io.get("syscr", 0), "write_calls": io.get("syscw", 0)}


def last_run_jobs(db):
    """Every job the database's last run executed: key -> (stage, seconds)."""
    c = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    rows = c.execute("SELECT key, stage, seconds FROM jobs WHERE run_id = (SELECT max(id) FROM runs) "
                     "AND status = 'done'").fetchall()
    c.close()
    return {k: (s, secs) for k, s, secs in rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build")
    ap.add_argument("--work", required=True, help="scratch directory (about 5 GB)")
    ap.add_argument("--json", help="write every figure here")
    args = ap.parse_args()
    binary = os.path.join(os.path.abspath(args.build), "chromasweep")
    os.makedirs(args.work, exist_ok=True)
    log = os.path.join(args.work, "bench_linearity.log")
    first = manifest(args.work, "first", list(range(66)))
    second = manifest(args.work, "second", list(range(66, 132)))

    def db(name):
        path = os.path.join(args.work, f"{name}.sqlite")
        fresh(path)
        return path

    runs, jobs = {}, {}
    prefilled = db("prefilled")
    runs["prefill (lightings 66-131)"] = submit(binary, second, prefilled, log)
    ways = [("small", first, None), ("large-db", first, prefilled), ("large-plan", MANIFEST, prefilled),
            ("full", MANIFEST, None), ("small again", first, None)]
    for name, m, base in ways:
        path = db(name.replace(" ", "-"))
        if base:
            shutil.copyfile(base, path)
        runs[name] = submit(binary, m, path, log)
        jobs[name] = last_run_jobs(path)
        fresh(path)
        print(f"{name}: {runs[name]['wall_s']:.1f} s, {len(jobs[name])} jobs", file=sys.stderr, flush=True)
    fresh(prefilled)

    common = set.intersection(*(set(j) for j in jobs.values()))
    stages = sorted({jobs["small"][k][0] for k in common})
    by_stage = {name: {s: 0.0 for s in stages} for name in jobs}
    for name, j in jobs.items():
        for k in common:
            stage, secs = j[k]
            by_stage[name][stage] += secs
    result = {"runs": runs, "common_jobs": len(common), "job_seconds_by_stage": by_stage}
    if args.json:
        json.dump(result, open(args.json, "w"), indent=1)

    print(f"The {len(common)} jobs of lightings 0-65 that every way ran: their job seconds by stage\n")
    print("| stage | " + " | ".join(jobs) + " |")
    print("|---|" + "---:|" * len(jobs))
    for s in stages + ["all"]:
        cells = []
        for name in jobs:
            v = sum(by_stage[name].values()) if s == "all" else by_stage[name][s]
            ratio = v / (sum(by_stage["small"].values()) if s == "all" else by_stage["small"][s])
            cells.append(f"{v:.1f} s ({ratio:.2f}×)")
        print(f"| {s} | " + " | ".join(cells) + " |")
    print("\n| run | wall | user CPU | system CPU | peak | read (calls) | written (calls) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, r in runs.items():
        print(f"| {name} | {r['wall_s']:.1f} s | {r['user_s']:.1f} s | {r['system_s']:.1f} s | {r['peak_kb'] / 1e6:.2f} GB | "
              f"{r['read_bytes'] / 1e9:.1f} GB ({r['read_calls'] / 1e6:.1f} M) | {r['written_bytes'] / 1e9:.1f} GB ({r['write_calls'] / 1e6:.1f} M) |")


if __name__ == "__main__":
    main()
