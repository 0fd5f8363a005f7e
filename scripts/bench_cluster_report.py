#!/usr/bin/env python3
"""Discriminability benchmark of docs/benchmarks.md: cluster jobs on 1280x1024 study renders, one core.

Usage: bench_cluster_report.py BUILD_DIR [--skip-sklearn]
build/bench_cluster times the cluster job (features from the 128-bin cells,
EM, both silhouettes, ARI, NMI; best of 5) in every (space, normalisation)
and the same on exact features, for a render of each shape (camera 0,
lighting 54), and writes the sphere render's weighted points (whose cells
it also refits with four more seeds, to separate the seeding's effect on
the EM-dependent scores from the quantisation's). This script
then fits scikit-learn's GaussianMixture(12, covariance_type='full') on the
same pixels (the points expanded by their weights) for a few
configurations, in the same command, and compares the log-likelihoods.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

SKLEARN_CONFIGS = ["RGB", "HSV", "Lab", "YIQ_n", "C1C2C3", "rg"]


# The heaviest cluster jobs of the paper sweep (most points, most EM
# iterations; from its cluster_scores table).
HEAVIEST = [("sphere", 4, 90, "RGB"), ("sphere", 8, 123, "CMY"), ("sphere", 8, 123, "RGB"), ("sphere", 10, 73, "CMY")]


def run_bench(build, shape, dump=None, extra=()):
    cmd = [os.path.join(build, "bench_cluster"), "--shape", shape, *extra]
    if dump:
        cmd += ["--dump", dump, "--seeds", "5"]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def main():
    build = sys.argv[1]
    skip = "--skip-sklearn" in sys.argv
    with tempfile.TemporaryDirectory() as d:
        shapes = {s: run_bench(build, s, d if s == "sphere" else None) for s in ["sphere", "cylinder", "cube"]}
        sk = {}
        if not skip:
            try:
                import numpy as np
                from sklearn.mixture import GaussianMixture
                for stem in SKLEARN_CONFIGS:
                    for mode in ["cells", "exact"] if stem in ("RGB", "C1C2C3") else ["cells"]:
                        data = np.loadtxt(os.path.join(d, f"{stem}_{mode}.csv"), delimiter=",")
                        dims = data.shape[1] - 2
                        pixels = np.repeat(data[:, :dims], data[:, -1].astype(int), axis=0)
                        k = len(np.unique(data[:, dims]))
                        t = time.perf_counter()
                        gm = GaussianMixture(k, covariance_type="full", random_state=0).fit(pixels)
                        seconds = time.perf_counter() - t
                        sk[(stem, mode)] = (seconds, gm.score(pixels), gm.n_iter_, len(pixels))
            except ImportError:
                pass
    sphere = shapes["sphere"]
    img = sphere["image"]
    print(f"Sphere render (camera {img['camera']}, lighting {img['lighting']}): {img['object_pixels']} object pixels, "
          f"{img['distinct_colours']} distinct colours.\n")
    print("| configuration | points (cells) | cluster job (cells) | EM iterations | log-likelihood ours | scikit-learn GaussianMixture | its log-likelihood | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    by_label = {c["space"]: c for c in sphere["configs"]}
    for stem in SKLEARN_CONFIGS:
        label = stem.replace("_n", "'")
        c = by_label[label]
        for mode in ["cells", "exact"]:
            if (stem, mode) not in sk and not (mode == "cells"):
                continue
            r = c[mode]
            s = sk.get((stem, mode))
            row = f"| {label} ({mode}) | {r['points']} | {r['ms']:.1f} ms | {r['iterations']} | {r['log_likelihood']:.4f} |"
            if s:
                row += f" {s[0]:.2f} s ({s[2]} it., {s[3]} pixels) | {s[1]:.4f} | **{s[0] * 1e3 / r['ms']:.0f}×** |"
            else:
                row += " not run | | |"
            print(row)
    print()
    print("| shape | mean cluster job, 42 configurations (cells) | slowest (configuration) | mean on exact features |")
    print("|---|---:|---:|---:|")
    for s, r in shapes.items():
        slowest = max(r["configs"], key=lambda c: c["cells"]["ms"])
        print(f"| {s} | {r['mean_cells_ms']:.1f} ms | {slowest['cells']['ms']:.1f} ms ({slowest['space']}, {slowest['cells']['points']} points) | {r['mean_exact_ms']:.1f} ms |")
    print()
    print("| heaviest jobs of the paper sweep (sphere renders) | points | EM iterations | cluster job, one core | target |")
    print("|---|---:|---:|---:|---|")
    for shape, camera, lighting, space in HEAVIEST:
        r = run_bench(build, shape, extra=("--camera", str(camera), "--lighting", str(lighting), "--spaces", space))
        c = r["configs"][0]["cells"]
        print(f"| camera {camera}, lighting {lighting}, {space} | {c['points']} | {c['iterations']} | **{c['ms']:.1f} ms** | ≤ 25 ms |")
    mean = sum(r["mean_cells_ms"] for r in shapes.values()) / 3
    print(f"\nMean over the three shapes {mean:.1f} ms a job: the study's 199,584 cluster jobs "
          f"= {199584 * mean / 1e3 / 60 / 2:.1f} min on two cores (clustering alone).")
    print()
    print("Quantisation (sphere render): exact features minus 128-bin cells, over the 42 configurations")
    import statistics
    for key in ["silhouette_gt", "silhouette_em", "ari", "nmi"]:
        diffs = [c["exact"][key] - c["cells"][key] for c in sphere["configs"]]
        print(f"  {key:14s} mean {statistics.mean(diffs):+.4f}, mean |diff| {statistics.mean(abs(x) for x in diffs):.4f}, "
              f"max |diff| {max(abs(x) for x in diffs):.4f}")
    print("Seeding alone (sphere render, cells): seeds 1-4 minus seed 0, over the 42 configurations")
    for key in ["silhouette_em", "ari", "nmi"]:
        diffs = [o[key] - c["cells"][key] for c in sphere["configs"] for o in c["other_seeds"]]
        print(f"  {key:14s} mean |diff| {statistics.mean(abs(x) for x in diffs):.4f}, max |diff| {max(abs(x) for x in diffs):.4f}")


if __name__ == "__main__":
    main()
