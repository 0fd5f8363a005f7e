#!/usr/bin/env python3
"""Cross-check chromasweep's colour spaces against colorjs.io, culori and color-space (npm, Debian's node).

Usage: check_colorjs.py CHROMASWEEP NPM_DIR
NPM_DIR holds node_modules/colorjs.io, node_modules/culori and node_modules/color-space
(`make deps-optional` installs them into build/npm). Each package present is compared and
each missing one reported; exit 77 (skipped) when node or all three are missing.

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
  IPT         in neither colorjs.io nor culori; color-space has it (below).
color-space 3.1.0 (CC0), each space through its own direct edges, rgb -> X or
rgb -> xyz -> X (the route its hub takes too), rescaled from its ranges (0-255,
0-100) to chromasweep's. Its XYZ is the matrix from the primaries, colorjs.io's
to 14 digits (Z of blue 0.95053215224966, white (0.9504559, 1, 1.0890578)).
Worst over all 2^24 colours in brackets (measured unprinted):
  XYZ, xyY, Lab, Luv   as colorjs.io, the same tolerances (Lab: its "lab-d65",
              white that of its XYZ; its "lab" is CSS's D50 Lab, not compared)
              [3.1e-4 in Z; 5.8e-5 in x; 0.013 in a*; 0.029 in v*].
  UVW         CIE 1964 U*V*W* from the 1960 (u, v), W* from Y in 0-100, white
              its XYZ's (its D65 table entry): the 6-digit matrix and OpenCV's
              white through the cube root and the chromaticity ratios [0.0195,
              0.019, 5.2e-3; the white alone: 0.012, 0.019 at white]: 0.03.
  HSV, HSL, HSI  the same formulas (HSI: Gonzalez-Woods' arccos hue, the angle
              chromasweep takes with atan2; S = 1 - 3 min / sum), unequal only in
              chromasweep's printing, 5e-8 in the hue (degrees, not compared for
              greys), 5e-11 in the rest [4.5e-12]: 1e-7, 1e-9, 1e-9.
  YIQ         the same Y; its I and Q rows are the FCC-rounded ones (0.595716,
              -0.274453, -0.321263; 0.211456, -0.522591, 0.311135), chromasweep's
              scikit-image's (0.59590059, -0.27455667, -0.32134392; 0.21153661,
              -0.52273617, 0.31119955): linear, so worst at a corner, 1.85e-4 in
              I (red), 1.45e-4 in Q (green): 1e-9, 3e-4, 3e-4.
  YUV, YES, I1I2I3 (its "ohta"), rg, CMY  the same formulas (YUV's U, V rows
              are 0.436/0.886 and 0.615/0.701 of B-Y, R-Y written out): the
              printing [1e-15]: 1e-9.
  Oklab       the same: Ottosson's 10-digit M1 on linear sRGB and M2 [1.7e-15]: 1e-9.
  OkLCh       the same, but chromasweep sets a grey's chroma to 0, color-space
              keeps the 10-digit matrices' 3.7e-8 (white); hue printing:
              1e-9, 1e-7, 1e-7.
  Jzazbz, ICtCp  colorjs.io's formulas and constants (203 cd/m2; 1e-13 and
              9e-11 on chromasweep's own XYZ): the 6-digit matrix [3.6e-5;
              5.0e-5]: 1e-4.
  IPT         XYZ D65 with Y in [0, 1] (its 0-100 over 100), no further white
              scaling, Ebner & Fairchild's M1 (Hunt-Pointer-Estevez normalised to
              D65: 0.4002, 0.7075, -0.0807; -0.2280, 1.1500, 0.0612; 0, 0, 0.9184),
              signed power 0.43, M2 (0.4, 0.4, 0.2; 4.455, -4.851, 0.396; 0.8056,
              0.3572, -1.1628): chromasweep's to 3e-15 on chromasweep's XYZ. Left:
              the 6-digit matrix [6.2e-5, 1.1e-4, 1.65e-4 (magenta)]: 3e-4.
  CAM16UCS    its CAM16 (colorjs.io's, whose compression leaves out the +0.1
              that cancels in A, a, b and adds 0.305 to t's denominator) under its
              default conditions: L_A = 64/pi * 0.2, Y_b = 20, average, D from the
              formula, chromasweep's, but white (0.95047, 1, 1.08883), which is
              neither its XYZ's (Z 1.0890578) nor chromasweep's; J' a' b' from its
              J, M, h by its own edge (J' = 1.7 J / (1 + 0.007 J), M' = ln(1 +
              0.0228 M) / 0.0228). Near white its XYZ is bluer than the white it
              adapts to [5.4e-3, 8.5e-3, 0.018 (255, 250, 250); with its XYZ's own
              white 5.4e-3, 3.0e-3, 4.1e-3, colorjs.io's default]: 0.03.
  CAM16UCS@matched  its environment() with chromasweep's white: as colorjs.io's
              [5.5e-3, 7.3e-3, 0.023]: 0.03 (to 6e-13 on chromasweep's own XYZ).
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
# color-space: its own conventions (the docstring).
COLOR_SPACE = {"XYZ": 5e-4, "xyY": 2e-4, "Lab": 0.02, "Luv": 0.05, "UVW": 0.03, "HSV": (1e-7, 1e-9, 1e-9),
               "HSL": (1e-7, 1e-9, 1e-9), "HSI": (1e-7, 1e-9, 1e-9), "YIQ": (1e-9, 3e-4, 3e-4), "YUV": 1e-9,
               "YES": 1e-9, "I1I2I3": 1e-9, "rg": 1e-9, "CMY": 1e-9, "Oklab": 1e-9, "OkLCh": (1e-9, 1e-7, 1e-7),
               "Jzazbz": 1e-4, "ICtCp": 1e-4, "IPT": 3e-4, "CAM16UCS": 0.03, "CAM16UCS@matched": 0.03}
TOLERANCE = {"colorjs": CSS_LIBRARIES, "culori": CSS_LIBRARIES, "colorspace": COLOR_SPACE}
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
    shown = lambda tol: ",".join(f"{t:g}" for t in tol) if isinstance(tol, tuple) else f"{tol:g}"
    tol_width = max(len(shown(tol)) for lib in libs for tol in TOLERANCE[lib].values())
    print(f"{'space':{width}} {'library':10} {'worst |deviation| per channel':44} {'tolerance':{tol_width}}  verdict")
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
            print(f"{key:{width}} {lib:10} {'  '.join(f'{w:.3g}' for w in worst):44} {shown(tol):{tol_width}}  {'ok' if ok else 'FAIL'}")
    offered = {base(key) for lib in libs for key in ref[lib]}
    for space in wanted:
        if space not in listed:
            print(f"{space}: not in chromasweep yet" + ("" if space in offered else " (and in no library present)"))
        elif space not in offered:
            print(f"{space}: in no library present, not compared")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
