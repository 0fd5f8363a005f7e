#!/usr/bin/env python3
"""Silhouette benchmark of docs/benchmarks.md: 20,000 points, 3-D, 12 labels, one core.

Usage: bench_silhouette_report.py BUILD_DIR
build/bench_silhouette times chromasweep's exact silhouette (best of 3) and
the textbook O(n^2) loop (which must agree to 1e-9) and writes the points;
this script then times scikit-learn's silhouette_score on the same points
(best of 2) when it is installed, in the same command.
"""
import json
import os
import subprocess
import sys
import tempfile
import time


def main():
    build = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "points.csv")
        r = json.loads(subprocess.run([os.path.join(build, "bench_silhouette"), "--csv", csv], check=True,
                                      capture_output=True, text=True).stdout)
        sk = None
        try:
            import numpy as np
            from sklearn.metrics import silhouette_score
            data = np.loadtxt(csv, delimiter=",")
            best = 1e9
            for _ in range(2):
                t = time.perf_counter()
                value = silhouette_score(data[:, :3], data[:, 3].astype(int))
                best = min(best, time.perf_counter() - t)
            sk = (best, value)
        except ImportError:
            pass
    print("| 20,000 points, 3-D, 12 labels, one core | time | value | ratio |")
    print("|---|---:|---:|---:|")
    print(f"| chromasweep `silhouette_score` | **{r['ours_ms']:.0f} ms** | {r['silhouette']:.15f} | |")
    print(f"| textbook O(n²) loop | {r['reference_ms'] / 1e3:.2f} s | {r['reference']:.15f} (differs by {r['difference']:.1e}) | {r['ratio_to_reference']:.1f}× |")
    if sk:
        print(f"| scikit-learn `silhouette_score` | {sk[0]:.2f} s | {sk[1]:.15f} (differs by {abs(sk[1] - r['silhouette']):.1e}) | **{sk[0] * 1e3 / r['ours_ms']:.1f}×** |")
    else:
        print("| scikit-learn | not installed (`make deps-optional`) | | |")


if __name__ == "__main__":
    main()
