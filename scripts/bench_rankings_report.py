#!/usr/bin/env python3
"""Rankings-with-confidence benchmark of docs/benchmarks.md.

Usage: bench_rankings_report.py BUILD_DIR [--db DB --experiment E] [--repeats N]
Without --db, runs experiments/quick.json into a fresh database first.
Times, on the same database in the same command (medians of N, default 3):
  rankings -j2    `chromasweep rankings` on two cores: every ranking's 2000
                  resamples, paired tests and Holm, read, computed and stored;
  rankings -j1    the same on one core (the scaling);
  reference       one SQL pass over the rows it reads: the view
                  detectability_by_colour of the experiment (the aggregate the
                  text report's detectability section reads), so the ratio says
                  what the intervals cost beyond reading the results once.
The paper-synthetic figure (4752 renders x 42 configurations x 4 bin counts x
12 colours; target < 60 s on two cores) needs that database:
  build/chromasweep submit experiments/paper-synthetic.json --db DB   (about 13 min)
  scripts/bench_rankings_report.py build --db DB --experiment paper-synthetic
"""
import argparse
import os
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
    ap.add_argument("--db")
    ap.add_argument("--experiment", default="quick")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    binary = os.path.join(a.build, "chromasweep")
    tmp = None
    db = a.db
    if not db:
        tmp = tempfile.TemporaryDirectory(prefix="bench_rankings_")
        db = os.path.join(tmp.name, "quick.sqlite")
        subprocess.run([binary, "submit", os.path.join(ROOT, "experiments/quick.json"), "--db", db, "--quiet"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    count = subprocess.run([binary, "query", "--db", db, "SELECT (SELECT count(*) FROM backproject_counts_by_experiment WHERE experiment = '"
                            + a.experiment + "') || ' ' || (SELECT count(*) FROM rankings r JOIN experiments e ON e.id = r.experiment_id WHERE e.name = '"
                            + a.experiment + "')"], check=True, capture_output=True, text=True).stdout.split("\n")[1].split()
    two, one, ref = [], [], []
    for _ in range(a.repeats):
        two.append(timed([binary, "rankings", "--db", db, "--experiment", a.experiment, "--jobs", "2"]))
        one.append(timed([binary, "rankings", "--db", db, "--experiment", a.experiment, "--jobs", "1"]))
        ref.append(timed([binary, "query", "--db", db, "SELECT count(*), sum(f_measure) FROM detectability_by_colour WHERE experiment = '" + a.experiment + "'"]))
    m2, m1, mr = statistics.median(two), statistics.median(one), statistics.median(ref)
    print(f"Experiment {a.experiment}: {int(count[0]):,} detection rows, {int(count[1]):,} ranked configurations; medians of {a.repeats}:\n")
    print("| what | time | ratio to the reference |")
    print("|---|---:|---:|")
    print(f"| `chromasweep rankings`, two cores (read, 2000 resamples, tests, store) | {m2:.2f} s | {m2 / mr:.2f} |")
    print(f"| the same, one core | {m1:.2f} s | {m1 / mr:.2f} |")
    print(f"| reference: one SQL pass over `detectability_by_colour` | {mr:.2f} s | 1 |")
    print(f"\ntwo cores against one: {m1 / m2:.2f}x")


if __name__ == "__main__":
    main()
