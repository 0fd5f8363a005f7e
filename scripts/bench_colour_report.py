#!/usr/bin/env python3
"""Runs bench_colour_convert and prints the colour-conversion table of docs/benchmarks.md.

Usage: bench_colour_report.py BUILD_DIR [--repetitions N] [--min-time S] [--json OUT]
Ratios are formed inside one run of the benchmark binary (same process, same
machine state), from the median of the repetitions: these machines are noisy.
"""
import argparse
import json
import statistics
import subprocess
import sys

SHARED = ["Lab", "Luv", "HSV", "HSL", "YCrCb", "XYZ"]
ORDER = ["RGB", "XYZ", "I1I2I3", "HSI", "YIQ", "Lab", "YCrCb", "rg", "HSV", "C1C2C3", "Opp",
         "Nopp", "Copp", "Luv", "xyz", "YES", "CMY", "YUV", "HSL", "UVW", "xyY",
         # beyond the study: evaluated in double inside the kernel (docs/colour-spaces.md)
         "Oklab", "OkLCh", "CAM16UCS", "Jzazbz", "ICtCp", "IPT", "LogChroma", "LogInv"]
STUDY = ORDER[:21]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--repetitions", type=int, default=10)
    ap.add_argument("--min-time", default="0.1")
    ap.add_argument("--json")
    a = ap.parse_args()
    # Random interleaving spreads every variant's repetitions over the whole run, so
    # drift in machine speed does not favour whichever ran first.
    cmd = [f"{a.build}/bench_colour_convert", f"--benchmark_repetitions={a.repetitions}",
           "--benchmark_enable_random_interleaving=true",
           f"--benchmark_min_time={a.min_time}", "--benchmark_format=json"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    if a.json:
        with open(a.json, "w") as f:
            f.write(out)
    runs = {}
    isa = ""
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        runs.setdefault(b["run_name"], []).append(b["real_time"])  # milliseconds
        isa = b.get("label", isa) or isa
    ms = {k: statistics.median(v) for k, v in runs.items()}
    mpx = lambda t: 1280 * 1024 / (t * 1e-3) / 1e6
    ours = {k.split("/")[1]: v for k, v in ms.items() if k.startswith("ours/")}
    primed = {k.split("/")[1]: v for k, v in ms.items() if k.startswith("ours_primed/")}
    fastest = min(ours.values())
    print(f"kernel: {isa}; 1280x1024 8-bit RGB to float, one thread, median of {a.repetitions}")
    print()
    print("| space | ours ms | ours Mpx/s | primed Mpx/s | vs our fastest | OpenCV 8-bit→float ms | ratio | cvtColor alone ms | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in ORDER:
        t = ours[name]
        row = f"| {name} | {t:.3f} | {mpx(t):.0f} | {mpx(primed[name]):.0f} | {t / fastest:.2f}× |"
        if name in SHARED:
            o, c = ms[f"opencv/{name}"], ms[f"opencv_cvt_only/{name}"]
            row += f" {o:.3f} | **{o / t:.2f}×** | {c:.3f} | {c / t:.2f}× |"
        else:
            row += " | | | |"
        print(row)
    study = {k: v for k, v in ours.items() if k in STUDY}
    slowest = max(study, key=study.get)
    print()
    print(f"slowest of the study's spaces {slowest}: {ours[slowest] / fastest:.2f}× our fastest ({min(ours, key=ours.get)})")
    beyond = {k: v for k, v in ours.items() if k not in STUDY}
    if beyond:
        b = max(beyond, key=beyond.get)
        print(f"slowest beyond the study {b}: {ours[b] / fastest:.2f}× our fastest, {ours[b] / ours['Lab']:.2f}× Lab")
    worst = min(SHARED, key=lambda n: ms[f'opencv/{n}'] / ours[n])
    print(f"lowest ratio against OpenCV: {worst} {ms[f'opencv/{worst}'] / ours[worst]:.2f}×")


if __name__ == "__main__":
    sys.exit(main())
