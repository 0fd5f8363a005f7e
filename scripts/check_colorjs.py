#!/usr/bin/env python3
"""Cross-check chromasweep's colour spaces against colorjs.io and culori (npm, Debian's node).

Usage: check_colorjs.py CHROMASWEEP NPM_DIR
NPM_DIR holds node_modules/colorjs.io and node_modules/culori (`make deps-optional` installs
them into build/npm). Exit 77 (skipped) when node or the packages are missing.

Colours: the cube's 8 corners, 32 greys and 2000 seeded random ones. Each space
chromasweep shares with a library is compared channel by channel; the worst
absolute deviation of each must be within the stated tolerance, which is the
size of the one convention the two sides differ in (docs/colour-spaces.md):
  XYZ, xyY    sRGB matrix: chromasweep (and OpenCV) use the 6-digit matrix of
              IEC 61966-2-1 (0.412453 ...), the libraries the one derived from
              the primaries and the D65 white in full precision (Z of blue:
              0.950227 and 0.950532): 5e-4 in X, Y, Z, 2e-4 in x, y.
  Lab, Luv    the same XYZ, through the cube root, and chromasweep's white
              OpenCV's (0.950456, 1, 1.088754), theirs that of the same
              primaries: 0.02 in L*, a*, b*; 0.05 in u*, v* (chromaticity
              ratios amplify it).
  HSV, HSL    no convention differs: what is left is chromasweep's printing
              (10 significant digits): 1e-7 (hue in degrees, compared where
              the colour is not grey, whose hue one side leaves undefined).
  YIQ         culori's YIQ is FCC's rounded matrix (Y = 0.29889531 R ...),
              chromasweep's the NTSC 1953 one of the study (0.299, 0.587, 0.114): 1e-3.
"""
import json
import os
import random
import shutil
import subprocess
import sys

TOLERANCE = {"XYZ": 5e-4, "xyY": 2e-4, "Lab": 0.02, "Luv": 0.05, "HSV": 1e-7, "HSL": 1e-7, "YIQ": 1e-3}


def main():
    exe, npm = sys.argv[1], sys.argv[2]
    node = shutil.which("node") or shutil.which("nodejs")
    if not node or not all(os.path.isdir(os.path.join(npm, "node_modules", p)) for p in ("colorjs.io", "culori")):
        print(f"skipped: node, or colorjs.io and culori in {npm}/node_modules, missing (make deps-optional installs them)")
        return 77
    rng = random.Random(1)
    colours = [[r, g, b] for r in (0, 255) for g in (0, 255) for b in (0, 255)]
    colours += [[v, v, v] for v in range(0, 256, 8)]
    colours += [[rng.randrange(256) for _ in range(3)] for _ in range(2000)]
    ref = json.loads(subprocess.run([node, os.path.join(os.path.dirname(os.path.abspath(__file__)), "colour_reference.mjs"), npm],
                                    input=json.dumps({"rgb": colours}), capture_output=True, text=True, check=True).stdout)
    lines = "".join(f"{r} {g} {b}\n" for r, g, b in colours)
    ours = {}
    for space in TOLERANCE:
        out = subprocess.run([exe, "colour", space], input=lines, capture_output=True, text=True, check=True).stdout.split("\n")
        ours[space] = [[float(x) for x in line.split()] for line in out if line.strip()]
        assert len(ours[space]) == len(colours), space
    failed = False
    print(f"{len(colours)} colours; colorjs.io {ref['versions']['colorjs']}, culori {ref['versions']['culori']}")
    print(f"{'space':6} {'library':8} {'worst |deviation| per channel':44} tolerance  verdict")
    for lib in ("colorjs", "culori"):
        for space, rows in ref[lib].items():
            worst = [0.0, 0.0, 0.0]
            hue = space in ("HSV", "HSL")
            for k, (a, b) in enumerate(zip(ours[space], rows)):
                grey = colours[k][0] == colours[k][1] == colours[k][2]
                for ch in range(3):
                    if b[ch] is None or (hue and ch == 0 and grey):
                        continue
                    d = abs(a[ch] - b[ch])
                    if hue and ch == 0:
                        d = min(d, 360 - d)
                    worst[ch] = max(worst[ch], d)
            ok = max(worst) <= TOLERANCE[space]
            failed |= not ok
            print(f"{space:6} {lib:8} {'  '.join(f'{w:.3g}' for w in worst):44} {TOLERANCE[space]:<9g}  {'ok' if ok else 'FAIL'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
