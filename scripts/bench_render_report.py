#!/usr/bin/env python3
"""Renderer benchmarks of docs/benchmarks.md.

Usage: bench_render_report.py BUILD_DIR [--reps N] [--sweep]
  1. build/bench_render: Mrays/s and ms a 1280x1024 render of the study's
     scene, each shape, 1 thread, the centre rays alone and a render given
     them (as a shape and camera's other lightings are), one image on 2
     threads, two images at once; and the render stage's job in its parts
     (the scene's BVH, which a kept Renderer builds once a shape, the
     shading, the distinct colours, the artifact);
  2. POV-Ray side by side (needs `povray`, make deps-optional): the same
     scene (scripts/scene_to_pov.py), same size, no anti-aliasing, shadows,
     whole command each (start, parse, render, write the PNG) and the
     render-only time each reports, on 1 and 2 threads; runs interleaved,
     best of N;
  3. with --sweep: into a fresh database, storage included, on 2 cores: the
     study's 4752 renders; then their detectability; then their
     discriminability (the rest of experiments/paper-synthetic.json); then
     the whole manifest's fully cached rerun.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import scene_to_pov  # noqa: E402


def timed(cmd, cwd=None):
    t = time.perf_counter()
    p = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=cwd)
    return time.perf_counter() - t, p.stdout + p.stderr


def renderer_table(build, reps):
    out = subprocess.run([os.path.join(build, "bench_render"), "--reps", str(reps)], check=True, capture_output=True, text=True).stdout
    rows = [json.loads(line) for line in out.splitlines()]
    by = {(r["shape"], r["mode"]): r for r in rows}
    print("| study scene, 1280×1024, 1 point light | primary rays only, 1 thread | shaded + shadow rays, 1 thread | the centre rays alone | shaded, given them | one image on 2 threads | two images at once on 2 threads |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for shape in ("sphere", "cylinder", "cube"):
        cells = []
        for mode in ("primary", "shaded", "centre", "reused", "split", "pairs"):
            r = by[(shape, mode)]
            cells.append(f"{r['ms_per_render']:.0f} ms, {r['mrays_per_s']:.1f} Mrays/s")
        rays = by[(shape, "shaded")]["rays_per_render"]
        print(f"| {shape}s ({rays / 1e6:.2f} M rays a render) | " + " | ".join(cells) + " |")
    print()
    # The render stage's job, its camera already traced, and its parts.
    print("| the render stage's job, 1 thread, camera traced | whole job | scene and BVH built | shaded, given the centre hits | distinct colours | artifact encoded |")
    print("|---|---:|---:|---:|---:|---:|")
    for shape in ("sphere", "cylinder", "cube"):
        r = by[(shape, "job")]
        print(f"| {shape}s | {r['ms_per_render']:.1f} ms | {r['ms_build']:.1f} ms | {r['ms_shade']:.1f} ms | {r['ms_distinct']:.1f} ms | "
              f"{r['ms_encode']:.1f} ms ({r['artifact_bytes'] / 1e3:.0f} kB) |")
    print()


def povray_table(build, reps):
    povray = shutil.which("povray")
    if not povray:
        print("(POV-Ray not installed: `make deps-optional`; side-by-side skipped)\n")
        return
    binary = os.path.join(build, "chromasweep")
    print("| study scene, 1280×1024 | threads | chromasweep: command / render | POV-Ray: command / trace | POV-Ray ÷ chromasweep: command / render |")
    print("|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as d:
        for shape in ("sphere", "cylinder", "cube"):
            scene, src = os.path.join(d, f"{shape}.json"), os.path.join(d, f"{shape}.pov")
            subprocess.run([binary, "render", "--study", shape, "--camera", "0", "--lighting", "20", "--save-scene", scene],
                           check=True, capture_output=True)
            with open(scene) as f, open(src, "w") as g:
                g.write(scene_to_pov.convert(json.load(f)))
            for threads in (1, 2):
                ours = [1e9, 1e9]
                theirs = [1e9, 1e9]
                for _ in range(reps):
                    t, out = timed([binary, "render", "--scene", scene, "--threads", str(threads), "--out", os.path.join(d, "ours.png")])
                    ours = [min(ours[0], t), min(ours[1], float(re.search(r"rays in ([0-9.]+) s", out).group(1)))]
                    t, out = timed([povray, f"+I{src}", f"+O{os.path.join(d, 'pov.png')}", "+W1280", "+H1024", "-D", "-A",
                                    f"+WT{threads}", "File_Gamma=sRGB", "+FN8"], cwd=d)
                    trace = float(re.search(r"Trace Time:.*\(([0-9.]+) seconds\)", out).group(1))
                    theirs = [min(theirs[0], t), min(theirs[1], trace)]
                print(f"| {shape}s | {threads} | {ours[0]:.3f} s / {ours[1]:.3f} s | {theirs[0]:.3f} s / {theirs[1]:.3f} s | "
                      f"**{theirs[0] / ours[0]:.1f}×** / {theirs[1] / ours[1]:.1f}× |")
    print()


def sweep(build):
    binary = os.path.join(build, "chromasweep")
    manifest = os.path.join(ROOT, "experiments", "paper-synthetic.json")
    with open(manifest) as f:
        full = json.load(f)
    with tempfile.TemporaryDirectory(dir=os.path.join(build)) as d:
        renders = os.path.join(d, "renders.json")
        with open(renders, "w") as f:
            json.dump({"experiment": "paper-synthetic-renders", "nodes": {"render": full["nodes"]["render"]}}, f)
        detect = os.path.join(d, "detectability.json")
        with open(detect, "w") as f:
            json.dump({"experiment": "paper-synthetic-detectability",
                       "nodes": {k: v for k, v in full["nodes"].items() if v["stage"] != "cluster"}}, f)
        db = os.path.join(d, "sweep.sqlite")
        first, out1 = timed([binary, "submit", renders, "--db", db, "--jobs", "2", "--quiet"])
        size1 = os.path.getsize(db)
        second, out2 = timed([binary, "submit", detect, "--db", db, "--jobs", "2", "--quiet"])
        size2 = os.path.getsize(db)
        third, out4 = timed([binary, "submit", manifest, "--db", db, "--jobs", "2", "--quiet"])
        size3 = os.path.getsize(db)
        again, out3 = timed([binary, "submit", manifest, "--db", db, "--jobs", "2", "--quiet"])
    print("| experiments/paper-synthetic.json, --jobs 2, one database | figure | target |")
    print("|---|---:|---|")
    print(f"| 1. the 4752 renders at 1280×1024 alone (render, PNG-encode, checksum, store) | **{first / 60:.1f} min** = {first / 4752 * 1e3:.0f} ms a render | < 10 min |")
    print(f"| database after the renders | {size1 / 1e9:.2f} GB ({size1 / 4752 / 1e3:.0f} kB a render) | |")
    print(f"| 2. then their detectability (199,584 conversions, 798,336 backprojections; renders cached) | **{second / 60:.1f} min** | < 10 min |")
    print(f"| database after both | {size2 / 1e9:.2f} GB (detectability: {(size2 - size1) / 4752 / 1e3:.0f} kB a render) | |")
    print(f"| 3. then their discriminability (199,584 cluster jobs; conversions recomputed from the cached renders, as they are views' consumers) | **{third / 60:.1f} min** | about 45 min |")
    print(f"| database after all three | {size3 / 1e9:.2f} GB (discriminability: {(size3 - size2) / 4752 / 1e3:.0f} kB a render) | whole paper cache < 20 GB |")
    print(f"| 4. fully cached rerun of the whole manifest | {again:.1f} s | |")
    print()
    for label, out in (("renders", out1), ("detectability", out2), ("discriminability", out4), ("rerun", out3)):
        print(f"{label}: {out.strip()}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--sweep", action="store_true")
    a = ap.parse_args()
    renderer_table(a.build, a.reps)
    povray_table(a.build, a.reps)
    if a.sweep:
        sweep(a.build)


if __name__ == "__main__":
    main()
