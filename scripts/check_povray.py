#!/usr/bin/env python3
"""Optional cross-check: chromasweep's renderer against POV-Ray on the study's scenes.

Usage: check_povray.py BUILD/chromasweep
Renders each study shape under a directional and a point lighting with both
renderers (POV-Ray through scripts/scene_to_pov.py: same geometry, camera,
lights and shading model, no anti-aliasing) and requires the 8-bit sRGB
images to agree: mean absolute difference at most 0.6 level, 99th percentile
of the per-pixel largest channel difference at most 3 levels, and at most
0.05 % of pixels more than 10 levels apart (silhouette pixels, where the two
renderers' float rounding picks different objects). Measured at 640x512: mean
0.000-0.004 under the directional light, 0.38 under the point light (POV-Ray's
falloff is 2 / (1 + d^2), 1 % off 1 / d^2), p99 0-2, far pixels <= 0.002 %.
Exit 77 (ctest's skip) when POV-Ray or numpy/scikit-image are missing.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    binary = os.path.abspath(sys.argv[1])
    povray = shutil.which("povray")
    try:
        import numpy as np
        from skimage import io
    except ImportError:
        print("skip: numpy / scikit-image not installed (make deps-optional)")
        return 77
    if not povray:
        print("skip: povray not installed (make deps-optional)")
        return 77
    sys.path.insert(0, HERE)
    import scene_to_pov

    failures = 0
    with tempfile.TemporaryDirectory() as d:
        for shape in ("sphere", "cylinder", "cube"):
            for camera, lighting in ((2, 7), (9, 101)):
                tag = f"{shape} camera {camera} lighting {lighting}"
                scene, ours, pov, src = (os.path.join(d, f"{shape}{lighting}.{e}") for e in ("json", "ours.png", "pov.png", "pov"))
                subprocess.run([binary, "render", "--study", shape, "--camera", str(camera), "--lighting", str(lighting),
                                "--width", "640", "--height", "512", "--save-scene", scene, "--out", ours],
                               check=True, capture_output=True)
                with open(scene) as f, open(src, "w") as g:
                    g.write(scene_to_pov.convert(json.load(f)))
                subprocess.run([povray, f"+I{src}", f"+O{pov}", "+W640", "+H512", "-D", "-A", "+WT1", "File_Gamma=sRGB", "+FN8"],
                               check=True, capture_output=True, cwd=d)
                a = io.imread(ours).astype(int)
                b = io.imread(pov).astype(int)[..., :3]
                diff = np.abs(a - b).max(axis=2)
                mean, p99, far = np.abs(a - b).mean(), np.percentile(diff, 99), (diff > 10).mean()
                ok = mean <= 0.6 and p99 <= 3 and far <= 0.0005
                failures += not ok
                print(f"{'ok  ' if ok else 'FAIL'} {tag}: mean {mean:.3f}, p99 {p99:.0f}, >10 levels {100 * far:.3f} %")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
