#!/usr/bin/env python3
"""Cross-checks `chromasweep colour` against scikit-image on every space they share.

Usage: check_skimage.py path/to/chromasweep
Exit 0 when every channel agrees to 1e-4 of its range over the sample, 1 when
one does not, 77 (ctest's skip) when scikit-image is not installed
(apt-get install python3-skimage). Shared spaces: XYZ, Lab, Luv, HSV, YIQ, YUV.
scikit-image's YCbCr and YPbPr use other constants and offsets than our
OpenCV-compatible YCrCb, so they are not compared; its D65 white differs from
OpenCV's by about 0.01 %, well inside the tolerance.
"""
import re
import subprocess
import sys

try:
    import numpy as np
    from skimage import color
except ImportError as e:  # optional check
    print(f"skipped: scikit-image not available ({e})")
    sys.exit(77)

TOLERANCE = 1e-4  # of each channel's range


def ranges(binary):
    """Original-input channel ranges, parsed from `chromasweep colour --list`."""
    out = subprocess.run([binary, "colour", "--list"], check=True, capture_output=True, text=True).stdout
    table = {}
    for line in out.splitlines():
        if line.startswith("#"):
            continue
        name = line.split()[0]
        table[name] = [float(hi) - float(lo) for lo, hi in re.findall(r"\[([-\d.e+]+), ([-\d.e+]+)\]", line)]
    return table


def ours(binary, space, rgb):
    text = "\n".join(f"{r} {g} {b}" for r, g, b in rgb) + "\n"
    out = subprocess.run([binary, "colour", space], input=text, check=True, capture_output=True, text=True).stdout
    return np.array([[float(v) for v in line.split()] for line in out.splitlines()])


def main():
    binary = sys.argv[1]
    rng = np.random.default_rng(2024)
    corners = [[r, g, b] for r in (0, 255) for g in (0, 255) for b in (0, 255)]
    greys = [[v, v, v] for v in range(0, 256, 17)]
    rgb = np.vstack([corners, greys, rng.integers(0, 256, size=(20000, 3))]).astype(np.uint8)
    unit = rgb.reshape(1, -1, 3).astype(np.float64) / 255.0
    widths = ranges(binary)
    theirs = {
        "XYZ": color.rgb2xyz(unit)[0],
        "Lab": color.rgb2lab(unit)[0],
        "Luv": color.rgb2luv(unit)[0],
        "HSV": color.rgb2hsv(unit)[0] * np.array([360.0, 1.0, 1.0]),
        "YIQ": color.rgb2yiq(unit)[0],
        "YUV": color.rgb2yuv(unit)[0],
    }
    failed = False
    for space, ref in theirs.items():
        got = ours(binary, space, rgb)
        diff = np.abs(got - ref)
        if space == "HSV":
            diff[:, 0] = np.minimum(diff[:, 0], 360.0 - diff[:, 0])
            widths_here = [360.0] + widths[space][1:]
        else:
            widths_here = widths[space]
        rel = diff.max(axis=0) / np.array(widths_here)
        ok = bool((rel <= TOLERANCE).all())
        failed |= not ok
        print(f"{'ok  ' if ok else 'FAIL'} {space:4s} max |ours - skimage| / range = "
              + "  ".join(f"{v:.2e}" for v in rel) + f"  (tolerance {TOLERANCE:g}, {len(rgb)} colours)")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
