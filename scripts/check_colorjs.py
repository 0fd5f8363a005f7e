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
  Oklab       both libraries: Ottosson's M1 and M2 to 16 digits (colorjs.io's
              M1 through its XYZ), which the 10 digits of Ottosson's post move by
              3.7e-8 (b of white): 1e-7.
  OkLCh       the same in L and C: 1e-7; in h (degrees, compared where the
              colour is not grey) that error over the chroma, down to 0.0011 for
              (254, 255, 255): 1.9e-3 over all 2^24 colours, so 5e-3.
  CAM16UCS    colorjs.io only (culori has no CAM16); J' a' b' from its J, M, h.
              Its default viewing conditions are chromasweep's (L_A = 64/pi * 0.2,
              Y_b = 20, average, D from the formula) but for the white, that of
              its own sRGB matrix (0.9504559, 1, 1.0890578): what is left is the
              6-digit matrix, 5.4e-3 in J', 3e-3 in a', 4.1e-3 in b' over all
              2^24 colours: 0.01.
  CAM16UCS@matched  colorjs.io with chromasweep's white set (environment()),
              which is not the white of colorjs.io's own XYZ (Z 1.0890578): near
              white b' moves by 0.023 over all 2^24 colours: 0.03.
  Jzazbz      both at 203 cd/m2, Safdar's matrices and d0: the 6-digit matrix
              moves Jz az bz by up to 3.6e-5; culori also sets az = bz = 0 for
              greys, where Safdar's model has az = -1.6e-4, bz = -1.2e-4 at
              white (not neutral at D65): 2e-4.
  ICtCp       both: BT.2100's LMS and PQ, 203 cd/m2, XYZ to LMS through the
              BT.2020 matrix from its primaries: the 6-digit matrix, 5e-5 over
              all 2^24 colours: 1e-4.
  IPT         in neither library: not compared.
Spaces chromasweep does not list yet (`colour --list`) are reported, not failed.
"""
import json
import os
import random
import shutil
import subprocess
import sys

# The npm package behind each key of colour_reference.mjs's output.
PACKAGES = {"colorjs": "colorjs.io", "culori": "culori", "colorspace": "color-space"}
# colorjs.io and culori (the same conventions, the same tolerances).
CSS_LIBRARIES = {"XYZ": 5e-4, "xyY": 2e-4, "Lab": 0.02, "Luv": 0.05, "HSV": 1e-7, "HSL": 1e-7, "YIQ": 1e-3,
                 "Oklab": 1e-7, "OkLCh": (1e-7, 1e-7, 5e-3), "CAM16UCS": 0.01, "CAM16UCS@matched": 0.03,
                 "Jzazbz": 2e-4, "ICtCp": 1e-4}
TOLERANCE = {"colorjs": CSS_LIBRARIES, "culori": CSS_LIBRARIES,
             "colorspace": {"XYZ": 5e-4, "xyY": 2e-4, "Lab": 0.02, "Luv": 0.05, "UVW": float("inf"), "HSV": 1e-7,
                            "HSL": 1e-7, "HSI": float("inf"), "YIQ": float("inf"), "YUV": float("inf"), "YES": float("inf"),
                            "I1I2I3": float("inf"), "rg": float("inf"), "CMY": float("inf"), "Oklab": float("inf"),
                            "OkLCh": float("inf"), "Jzazbz": float("inf"), "ICtCp": float("inf"), "IPT": float("inf"),
                            "CAM16UCS": float("inf"), "CAM16UCS@matched": float("inf")}}
# Channel of each space that is a hue in degrees: circular, not compared for greys.
HUE = {"HSV": 0, "HSL": 0, "HSI": 0, "OkLCh": 2}
# chromasweep's spaces beyond the study that no library may have: reported when none does.
OURS_ONLY = ("IPT",)


def chromasweep_spaces(exe):
    out = subprocess.run([exe, "colour", "--list"], capture_output=True, text=True, check=True).stdout
    return {line.split()[0] for line in out.splitlines() if line.strip() and not line.startswith("#")}


def main():
    exe, npm = sys.argv[1], sys.argv[2]
    node = shutil.which("node") or shutil.which("nodejs")
    present = {lib: pkg for lib, pkg in PACKAGES.items() if os.path.isfile(os.path.join(npm, "node_modules", pkg, "package.json"))}
    if not node or not present:
        print(f"skipped: {'node' if not node else 'every reference package'} missing "
              f"({', '.join(PACKAGES.values())} in {npm}/node_modules; make deps-optional installs them)")
        return 77
    rng = random.Random(1)
    colours = [[r, g, b] for r in (0, 255) for g in (0, 255) for b in (0, 255)]
    colours += [[v, v, v] for v in range(0, 256, 8)]
    colours += [[rng.randrange(256) for _ in range(3)] for _ in range(2000)]
    ref = json.loads(subprocess.run([node, os.path.join(os.path.dirname(os.path.abspath(__file__)), "colour_reference.mjs"), npm],
                                    input=json.dumps({"rgb": colours}), capture_output=True, text=True, check=True).stdout)
    libs = [lib for lib in PACKAGES if lib in ref]
    lines = "".join(f"{r} {g} {b}\n" for r, g, b in colours)
    listed = chromasweep_spaces(exe)
    base = lambda key: key.split("@")[0]  # "CAM16UCS@matched": chromasweep's CAM16UCS
    wanted = dict.fromkeys(base(key) for lib in PACKAGES for key in TOLERANCE[lib])
    wanted.update(dict.fromkeys(OURS_ONLY))
    ours = {}
    for space in wanted:
        if space not in listed:
            continue
        out = subprocess.run([exe, "colour", space], input=lines, capture_output=True, text=True, check=True).stdout.split("\n")
        ours[space] = [[float(x) for x in line.split()] for line in out if line.strip()]
        assert len(ours[space]) == len(colours), space
    failed = False
    print(f"{len(colours)} colours; " + ", ".join(f"{PACKAGES[lib]} {ref['versions'][lib]}" for lib in libs)
          + "".join(f"; {pkg} missing, not compared" for pkg in ref.get("missing", [])))
    width = max(len(key) for lib in PACKAGES for key in TOLERANCE[lib])
    print(f"{'space':{width}} {'library':10} {'worst |deviation| per channel':44} tolerance  verdict")
    for lib in libs:
        for key, rows in ref[lib].items():
            space = base(key)
            if space not in ours:
                continue
            if key not in TOLERANCE[lib]:
                print(f"{key:{width}} {lib:10} no tolerance stated: not compared")
                continue
            channels = len(ours[space][0])
            worst = [0.0] * channels
            hue = HUE.get(space)
            for k, (a, b) in enumerate(zip(ours[space], rows)):
                grey = colours[k][0] == colours[k][1] == colours[k][2]
                assert len(b) == channels, (lib, key)
                for ch in range(channels):
                    if b[ch] is None or (ch == hue and grey):
                        continue
                    d = abs(a[ch] - b[ch])
                    if ch == hue:
                        d = min(d, 360 - d)
                    worst[ch] = max(worst[ch], d)
            tol = TOLERANCE[lib][key]
            tols = tol if isinstance(tol, tuple) else (tol,) * channels
            ok = all(w <= t for w, t in zip(worst, tols))
            failed |= not ok
            shown = ",".join(f"{t:g}" for t in tol) if isinstance(tol, tuple) else f"{tol:g}"
            print(f"{key:{width}} {lib:10} {'  '.join(f'{w:.3g}' for w in worst):44} {shown:<9}  {'ok' if ok else 'FAIL'}")
    offered = {base(key) for lib in libs for key in ref[lib]}
    for space in wanted:
        if space not in listed:
            print(f"{space}: not in chromasweep yet" + ("" if space in offered else " (and in no library present)"))
        elif space not in offered:
            print(f"{space}: in no library present, not compared")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
