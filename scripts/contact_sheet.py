#!/usr/bin/env python3
"""Contact sheet of sample renders of the study's scene and their label masks.

Usage: contact_sheet.py BUILD_DIR OUT.png
Renders each shape under a directional light, a dim and a bright point light
with build/chromasweep render --study, and tiles each image above its mask
(labels shown in their group's wheel colour, background black).
Needs numpy and scikit-image (make deps-optional); run with /usr/bin/python3.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from skimage import io

# Label order bg, b, g, gy, o, or, r, rv, vb, v, yo, y (stages/colour/groups.hpp).
WHEEL = np.array([[0, 0, 0], [3, 145, 206], [2, 71, 254], [102, 176, 50], [208, 234, 43], [251, 153, 2], [253, 83, 8],
                  [254, 39, 18], [167, 25, 75], [61, 1, 164], [134, 1, 175], [250, 188, 2], [254, 254, 51]], dtype=np.uint8)
SAMPLES = [("sphere", 0, 3), ("sphere", 5, 20), ("cylinder", 2, 77), ("cylinder", 9, 9), ("cube", 4, 131), ("cube", 7, 50)]


def main():
    build, out = sys.argv[1], sys.argv[2]
    tiles = []
    with tempfile.TemporaryDirectory() as d:
        for shape, camera, lighting in SAMPLES:
            img, lab = os.path.join(d, "i.png"), os.path.join(d, "l.png")
            subprocess.run([os.path.join(build, "chromasweep"), "render", "--study", shape, "--camera", str(camera), "--lighting",
                            str(lighting), "--width", "320", "--height", "256", "--supersample", "2", "--out", img, "--labels", lab],
                           check=True, capture_output=True)
            tiles.append(np.vstack([io.imread(img)[..., :3], WHEEL[io.imread(lab)]]))
    sheet = np.hstack([np.pad(t, ((4, 4), (4, 4), (0, 0)), constant_values=255) for t in tiles])
    io.imsave(out, sheet, check_contrast=False)
    print(f"wrote {out}: {len(SAMPLES)} renders with their masks")


if __name__ == "__main__":
    main()
