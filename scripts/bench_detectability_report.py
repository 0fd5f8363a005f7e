#!/usr/bin/env python3
"""Detectability benchmark of docs/benchmarks.md: one 1280x1024 render, all of it, on one core.

Usage: bench_detectability_report.py BUILD_DIR [--reps N]
Runs build/bench_detectability for a render of each study shape (camera 0,
lighting 20; templates from lighting 54): 42 configurations x 4 bin counts x
12 colours, chromasweep's way (best of N) against a straightforward per-pixel
conversion with OpenCV's calcHist + calcBackProject per template (once),
which must give the same 2016 counts.
"""
import argparse
import json
import os
import subprocess


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()
    print("| one 1280×1024 render, 42 configurations × 4 bin counts × 12 colours, one core | distinct colours | chromasweep | straightforward (convert + calcBackProject) | ratio | counts equal | cache a render |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for shape in ("sphere", "cylinder", "cube"):
        p = subprocess.run([os.path.join(a.build, "bench_detectability"), "--reps", str(a.reps), "--shape", shape],
                           capture_output=True, text=True)
        if not p.stdout.strip():
            raise SystemExit(f"bench_detectability failed: {p.stderr}")
        r = json.loads(p.stdout)
        print(f"| {shape}s | {r['distinct_colours']} | **{r['ours_ms']:.0f} ms** | {r['straightforward_ms'] / 1e3:.1f} s "
              f"({r['straightforward_convert_ms'] / 1e3:.1f} + {r['straightforward_backproject_ms'] / 1e3:.1f}) | "
              f"**{r['ratio']:.0f}×** | {r['counts_equal']} of {r['scores']} | {r['cache_bytes_per_render'] / 1e3:.0f} kB |")
        if p.returncode != 0:
            raise SystemExit("the two implementations disagree")


if __name__ == "__main__":
    main()
