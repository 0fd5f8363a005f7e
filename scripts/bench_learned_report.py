#!/usr/bin/env python3
"""The learned spaces' cost, for docs/benchmarks.md ("Beyond the study").

Usage: bench_learned_report.py BUILD_DIR [--repeats N] [--dataset DIR]
On the shipped colorseg-sfu photographs, `chromasweep recommend` with its
defaults (the study's 21 spaces, 5-fold cross-validation) run with and
without --learned, one worker (--jobs 1, so each job's recorded time is its
own), each into an empty folder, N times (default 3), medians:
  - training per class: the learn jobs' time (as the pipeline records it,
    jobs.seconds) over the classes they learn, beside a holdout job (the
    fold's templates, the step before it) in the same run;
  - a learned backprojection job (each class's projection of the photo's
    RGB counts, then its backprojection) against a fixed space's, same run;
  - the whole command with --learned against without it, same command line
    otherwise: what asking for the learned spaces costs.
"""
import argparse
import os
import sqlite3
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(exe, dataset, out, learned):
    cmd = [exe, "recommend", dataset, "--out", out, "--jobs", "1", "--progress", "none"] + (["--learned"] if learned else [])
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
    per_class, holdout, learned_bp, fixed_bp, with_l, without_l = [], [], [], [], [], []
    with tempfile.TemporaryDirectory(prefix="chromasweep-bench-learned-") as tmp:
        for k in range(a.repeats):
            without_l.append(run(exe, a.dataset, os.path.join(tmp, f"plain{k}"), False))
            out = os.path.join(tmp, f"learned{k}")
            with_l.append(run(exe, a.dataset, out, True))
            db = sqlite3.connect(os.path.join(out, "recommend.sqlite"))
            classes = dict(db.execute("SELECT job_key, count(*) FROM learned_projections GROUP BY job_key"))
            learn = db.execute("SELECT key, seconds FROM jobs WHERE stage = 'learn'").fetchall()
            per_class.append(statistics.median(s / classes[key] for key, s in learn))
            holdout.append(statistics.median(s for (s,) in db.execute("SELECT seconds FROM jobs WHERE stage = 'holdout'")))
            q = ("SELECT j.seconds FROM jobs j JOIN experiment_jobs ej ON ej.job_key = j.key "
                 "WHERE j.stage = 'backproject' AND ej.node = ?")
            learned_bp.append(statistics.median(s for (s,) in db.execute(q, ("backproject_learned",))))
            fixed_bp.append(statistics.median(s for (s,) in db.execute(q, ("backproject_cv",))))
    m = statistics.median
    print(f"colorseg-sfu, recommend --jobs 1, medians of {a.repeats}")
    print("| measure | figure | reference in the same run | ratio |")
    print("|---|---:|---:|---:|")
    print(f"| training one class (learn job / its classes) | {1e3 * m(per_class):.2f} ms | a holdout job {1e3 * m(holdout):.2f} ms | {m(per_class) / m(holdout):.2f} |")
    print(f"| a learned backprojection job (12 projections + backprojections) | {1e3 * m(learned_bp):.2f} ms | a fixed space's {1e3 * m(fixed_bp):.2f} ms | {m(learned_bp) / m(fixed_bp):.2f} |")
    print(f"| recommend --learned, empty folder | {m(with_l):.2f} s | without --learned {m(without_l):.2f} s | {m(with_l) / m(without_l):.2f} |")


if __name__ == "__main__":
    main()
