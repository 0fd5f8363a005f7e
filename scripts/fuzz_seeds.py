#!/usr/bin/env python3
"""Seed corpora for the fuzz targets (tests/fuzz), written into OUT/<target>/:
manifest: every shipped manifest (experiments/*.json) and the regression inputs;
artifacts: every stored artifact of the fixture database, behind the byte that
picks its decoder in fuzz_artifacts.cpp, and the regression inputs.

    scripts/fuzz_seeds.py OUT
"""
import glob
import os
import shutil
import sqlite3
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SELECTOR = {"CellCounts": 0, "Templates": 1, "Detections": 2, "Discriminability": 3, "SearchTrial": 4, "Clipping": 5, "LabelledImage": 6}


def main(out):
    for target in ("manifest", "artifacts"):
        os.makedirs(os.path.join(out, target), exist_ok=True)
        for f in glob.glob(os.path.join(ROOT, "tests", "fuzz", "regressions", target, "*")):
            shutil.copy(f, os.path.join(out, target))
    for f in glob.glob(os.path.join(ROOT, "experiments", "*.json")):
        if not f.endswith(".schema.json"):
            shutil.copy(f, os.path.join(out, "manifest"))
    db = sqlite3.connect("file:" + os.path.join(ROOT, "tests", "fixtures", "previous-version.sqlite") + "?mode=ro&immutable=1", uri=True)
    n = 0
    for key, kind, data in db.execute("SELECT job_key, type, data FROM artifacts WHERE size < 200000"):
        if kind in SELECTOR:
            with open(os.path.join(out, "artifacts", "%s-%s" % (kind, key[:12])), "wb") as f:
                f.write(bytes([SELECTOR[kind]]) + data)
            n += 1
    print("seeds: %d manifests, %d artifacts" % (len(os.listdir(os.path.join(out, "manifest"))), n))


if __name__ == "__main__":
    main(sys.argv[1])
