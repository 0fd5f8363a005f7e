#!/usr/bin/env python3
"""Engine benchmarks of docs/benchmarks.md, through the real command line.

Usage: bench_pipeline_report.py BUILD_DIR [--jobs-count N]
Runs build/chromasweep_toy (the chromasweep command with the toy stages of
tests/pipeline) on generated manifests, each in a fresh database:
  1. N no-op jobs (toy.constant) on 2 threads: per-job overhead of scheduler plus cache;
  2. the same manifest again: a fully cached rerun;
  3. a CPU-bound stage (toy.spin), --jobs 1 and --jobs 2, in the same command sequence: the speed-up.
Times are wall-clock of the whole command (process start, parsing, planning, running, storing).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def timed(cmd):
    t = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return time.perf_counter() - t, out.strip()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--jobs-count", type=int, default=100000)
    a = ap.parse_args()
    toy = os.path.join(a.build, "chromasweep_toy")
    n = a.jobs_count
    with tempfile.TemporaryDirectory() as d:
        noop = os.path.join(d, "noop.json")
        with open(noop, "w") as f:
            json.dump({"experiment": "noop", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": list(range(n))}}}}, f)
        db = os.path.join(d, "noop.sqlite")
        first, out1 = timed([toy, "submit", noop, "--db", db, "--quiet", "--jobs", "2"])
        again, out2 = timed([toy, "submit", noop, "--db", db, "--quiet", "--jobs", "2"])
        size = os.path.getsize(db)

        spin = os.path.join(d, "spin.json")
        with open(spin, "w") as f:
            json.dump({"experiment": "spin", "nodes": {
                "a": {"stage": "toy.constant", "sweep": {"value": list(range(200))}},
                "b": {"stage": "toy.spin", "inputs": ["a"], "params": {"iterations": 20000000}}}}, f)
        t1, _ = timed([toy, "submit", spin, "--db", os.path.join(d, "s1.sqlite"), "--quiet", "--jobs", "1"])
        t2, _ = timed([toy, "submit", spin, "--db", os.path.join(d, "s2.sqlite"), "--quiet", "--jobs", "2"])

    print(f"| measure | figure | target |")
    print(f"|---|---:|---|")
    print(f"| {n} no-op jobs, --jobs 2, fresh database: whole command | {first:.2f} s = **{first / n * 1e6:.1f} µs a job** | ≤ 50 µs a job |")
    print(f"| the same, fully cached rerun: whole command | **{again:.2f} s** | < 5 s |")
    print(f"| database after the first run | {size / 1e6:.1f} MB ({size / n:.0f} bytes a job) | |")
    print(f"| 200 CPU-bound jobs (toy.spin, ~25 ms each): --jobs 1 / --jobs 2 | {t1:.2f} s / {t2:.2f} s = **{t1 / t2:.2f}×** | ≥ 1.8× |")
    print()
    print(f"first run: {out1}")
    print(f"rerun:     {out2}")


if __name__ == "__main__":
    sys.exit(main())
