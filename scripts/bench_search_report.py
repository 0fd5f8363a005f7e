#!/usr/bin/env python3
"""Visual-search benchmark of docs/benchmarks.md.

Usage: bench_search_report.py BUILD_DIR [--configurations N] [--jobs J]
  1. build/bench_search (one thread, one process): the office, its BVH, one
     look's render with and without a scene build of its own, and whole
     trials in C1C2C3 and with no colour, in units of one look's render;
  2. experiments/paper-search.json through the pipeline into a fresh
     database on J cores (default 2): wall time, trials a minute; with
     --configurations N only the first N of its six configurations (N x 192
     trials), else all 1152 trials (target: under 60 minutes on two cores);
     then the same manifest again, fully cached.
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--configurations", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()

    lines = subprocess.run([os.path.join(a.build, "bench_search")], check=True, capture_output=True, text=True).stdout.splitlines()
    rows = [json.loads(x) for x in lines]
    costs = next(r for r in rows if r["what"] == "costs")
    print(f"One thread, office seed 1 ({costs['primitives']} primitives), robot camera {costs['width']} x {costs['height']}, best of 5:\n")
    print("| step | time |")
    print("|---|---:|")
    print(f"| make_office (office, map, scene) | {costs['office_ms']:.1f} ms |")
    print(f"| the office's Embree scene (BVH build), Medium quality as a trial builds it | {costs['bvh_ms']:.1f} ms |")
    print(f"| the same at High quality (the renderer's default) | {costs['bvh_high_ms']:.1f} ms "
          f"(**{costs['bvh_high_ms'] / costs['bvh_ms']:.1f}×**) |")
    print(f"| one look's render (shadows, depth) on the Medium scene | {costs['look_ms']:.2f} ms |")
    print(f"| the same on the High scene | {costs['look_high_ms']:.2f} ms |")
    print(f"| the same with its own scene build (every look before a trial kept one Renderer) | {costs['look_with_build_ms']:.1f} ms "
          f"(**{costs['look_with_build_ms'] / costs['look_ms']:.1f}×**) |")
    print()
    print("| trials (six targets, start 0) | ms a trial | looks | ms a look, everything | a trial in look renders |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        if r["what"] == "trials":
            print(f"| {r['space']} | {r['trial_ms']:.0f} | {r['looks']:.1f} | {r['look_ms']:.1f} | {r['trial_in_renders']:.0f} |")
    print()

    with open(os.path.join(ROOT, "experiments", "paper-search.json")) as f:
        manifest = json.load(f)
    n = max(1, min(6, a.configurations))
    manifest["nodes"]["trial"]["sweep"]["configuration"] = list(range(n))
    manifest["experiment"] = f"bench-search-{n}"
    manifest.pop("$schema", None)
    with tempfile.TemporaryDirectory(dir=a.build) as d:
        path = os.path.join(d, "search.json")
        with open(path, "w") as f:
            json.dump(manifest, f)
        db = os.path.join(d, "search.sqlite")
        cmd = [os.path.join(a.build, "chromasweep"), "submit", path, "--db", db, "--jobs", str(a.jobs), "--quiet"]
        t = time.perf_counter()
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        wall = time.perf_counter() - t
        t = time.perf_counter()
        again = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        cached = time.perf_counter() - t
        trials = 192 * n
        print(f"experiments/paper-search.json, {n} configuration(s): {trials} trials into a fresh database on {a.jobs} cores")
        print(f"  {out.strip()}")
        print(f"  wall {wall:.1f} s = **{trials / wall * 60:.0f} trials a minute**, {wall / trials * a.jobs:.2f} s a trial a core"
              + (f"; the whole experiment **{wall / 60:.1f} min** (target: under 60 min)" if n == 6 else
                 f"; all 1152 would take about {1152 / trials * wall / 60:.1f} min"))
        print(f"  again, fully cached: {cached:.2f} s ({again.strip()})")


if __name__ == "__main__":
    main()
