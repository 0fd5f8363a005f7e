#!/usr/bin/env python3
"""Optional cross-check: backproject's AP and counts against scikit-learn, per pixel.

Usage: check_sklearn_ap.py BUILD/chromasweep
Renders two small study images with `chromasweep render` (an image and the
reference its templates come from), runs the same two renders through a
pipeline experiment (render -> normalise -> convert RGB -> template ->
backproject at 16 and 32 bins), and recomputes every colour's result from
the PNGs in numpy: RGB bins are floor(v * bins / 255) with 255 in the last
bin, the template histogram is the reference's pixels of that label, each
pixel's score h / max h. Requires, for every colour and bin count:
TP/FP/FN equal to the pipeline's at theta, and AP equal to
sklearn.metrics.average_precision_score within 1e-9.
Exit 77 (ctest's skip) when numpy, scikit-image or scikit-learn is missing.
"""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    binary = os.path.abspath(sys.argv[1])
    try:
        import numpy as np
        from skimage import io
        from sklearn.metrics import average_precision_score
    except ImportError:
        print("skip: numpy, scikit-image or scikit-learn not installed (make deps-optional)")
        return 77
    theta = 0.1
    image = {"shape": "cylinder", "camera": 5, "lighting": 77}
    reference = {"shape": "cylinder", "camera": 0, "lighting": 54}
    size = {"width": 192, "height": 160}
    failures = 0
    with tempfile.TemporaryDirectory() as d:
        def render(p, tag):
            subprocess.run([binary, "render", "--study", p["shape"], "--camera", str(p["camera"]), "--lighting", str(p["lighting"]),
                            "--width", str(size["width"]), "--height", str(size["height"]),
                            "--out", os.path.join(d, tag + ".png"), "--labels", os.path.join(d, tag + "_labels.png")],
                           check=True, capture_output=True)
            return io.imread(os.path.join(d, tag + ".png")).astype(np.int64), io.imread(os.path.join(d, tag + "_labels.png"))
        img, img_labels = render(image, "image")
        ref, ref_labels = render(reference, "reference")
        manifest = {"experiment": "ap-check", "nodes": {
            "render": {"stage": "render", "params": dict(size, camera=image["camera"], lighting=image["lighting"]),
                       "sweep": {"shape": [image["shape"]]}},
            "reference": {"stage": "render", "params": dict(size, camera=reference["camera"], lighting=reference["lighting"]),
                          "sweep": {"shape": [reference["shape"]]}},
            "normalise": {"stage": "normalise", "inputs": ["render"]},
            "reference_normalise": {"stage": "normalise", "inputs": ["reference"]},
            "convert": {"stage": "convert", "inputs": ["normalise"], "params": {"space": "RGB"}},
            "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "params": {"space": "RGB"}},
            "template": {"stage": "template", "inputs": ["reference_convert"]},
            "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "params": {"theta": theta},
                            "sweep": {"bins": [16, 32]}}}}
        mpath, db = os.path.join(d, "m.json"), os.path.join(d, "m.sqlite")
        with open(mpath, "w") as f:
            json.dump(manifest, f)
        subprocess.run([binary, "submit", mpath, "--db", db, "--quiet"], check=True, capture_output=True)
        rows = sqlite3.connect(db).execute("SELECT bins, label, tp, fp, fn, ap FROM backproject_counts").fetchall()
        if len(rows) < 20:
            print(f"FAIL: only {len(rows)} result rows")
            return 1
        for bins, label, tp, fp, fn, ap in rows:
            def cells(rgb):
                b = np.minimum(rgb * bins // 255, bins - 1)
                return b[..., 0] + bins * (b[..., 1] + bins * b[..., 2])
            tpl = cells(ref)[ref_labels == label]
            hist = np.bincount(tpl, minlength=bins ** 3).astype(float)
            score = (hist / hist.max())[cells(img)].ravel()
            truth = (img_labels == label).ravel()
            detected = score >= theta
            mine = (int((detected & truth).sum()), int((detected & ~truth).sum()), int((~detected & truth).sum()))
            expected_ap = average_precision_score(truth, score) if truth.any() else None
            ok = mine == (tp, fp, fn) and ((ap is None and expected_ap is None) or abs(ap - expected_ap) <= 1e-9)
            failures += not ok
            ap_text = "none" if ap is None else f"{ap:.12f}"
            ex_text = "none" if expected_ap is None else f"{expected_ap:.12f}"
            print(f"{'ok  ' if ok else 'FAIL'} bins {bins:3d} label {label:2d}: tp/fp/fn {tp}/{fp}/{fn} (numpy {mine[0]}/{mine[1]}/{mine[2]}), "
                  f"AP {ap_text} (sklearn {ex_text})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
