#!/usr/bin/env python3
"""`chromasweep recommend` benchmark of docs/benchmarks.md ("Your own objects").

Usage: bench_recommend_report.py BUILD_DIR [--repeats N] [--dataset DIR]
On the shipped colorseg-sfu photographs (20 photos, index masks), the defaults
of recommend: all 21 spaces x original and normalised x bins 16/32/64/128,
5-fold cross-validation, two cores (--jobs 2). Medians of N (default 3) of:
  empty       recommend into an empty folder: the annotation checks, every job,
              the rankings with their 2000-resample intervals, the report;
  cached      the same command again: everything cached;
  reference   `chromasweep submit experiments/paper-real.json` into an empty
              database: the study's own real-image experiment on the same
              photos (8211 jobs: chart templates, no folds), in the same
              command, so the ratio says what cross-validation and the answer
              cost beyond the study's experiment.
Targets (the issue's): empty < 30 s, cached < 2 s on two cores.
"""
import argparse
import os
import shutil
import statistics
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def timed(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dataset", default=os.path.join(ROOT, "experiments", "data", "colorseg-sfu"))
    a = ap.parse_args()
    exe = os.path.join(os.path.abspath(a.build), "chromasweep")
    empty, cached, reference = [], [], []
    with tempfile.TemporaryDirectory(prefix="chromasweep-bench-recommend-") as tmp:
        out = os.path.join(tmp, "rec")
        for _ in range(a.repeats):
            shutil.rmtree(out, ignore_errors=True)
            empty.append(timed([exe, "recommend", a.dataset, "--out", out, "--jobs", "2", "--progress", "none"]))
            cached.append(timed([exe, "recommend", a.dataset, "--out", out, "--jobs", "2", "--progress", "none"]))
            db = os.path.join(tmp, "paper-real.sqlite")
            for f in (db, db + "-wal", db + "-shm"):
                if os.path.exists(f):
                    os.remove(f)
            reference.append(timed([exe, "submit", os.path.join(ROOT, "experiments", "paper-real.json"), "--db", db, "--jobs", "2", "--quiet"]))
        jobs = subprocess.run([exe, "query", "--db", os.path.join(out, "recommend.sqlite"), "SELECT count(*) FROM experiment_jobs", "--format", "csv"],
                              check=True, capture_output=True, text=True).stdout.split()[-1]
    e, c, r = statistics.median(empty), statistics.median(cached), statistics.median(reference)
    print(f"recommend {os.path.relpath(a.dataset, ROOT)} (defaults: 21 spaces x 2 x 4 bin counts, 5 folds; {jobs} jobs), --jobs 2, medians of {a.repeats}:")
    print(f"  from an empty folder   {e:6.2f} s   (target < 30 s)   runs: " + ", ".join(f"{x:.2f}" for x in empty))
    print(f"  cached rerun           {c:6.2f} s   (target < 2 s)    runs: " + ", ".join(f"{x:.2f}" for x in cached))
    print(f"  reference: paper-real  {r:6.2f} s   recommend / reference = {e / r:.2f}x")


if __name__ == "__main__":
    main()
