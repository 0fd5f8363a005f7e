#!/usr/bin/env python3
"""Optional cross-check: `chromasweep silhouette` against scikit-learn's silhouette_score.

Usage: check_sklearn_silhouette.py BUILD/chromasweep
Random data sets (1 to 5 dimensions, 2 to 12 clusters, with repeated rows
and a singleton cluster) go to the command as CSV; its value must equal
sklearn.metrics.silhouette_score to 1e-9. Exit 77 (ctest's skip) without
numpy or scikit-learn.
"""
import subprocess
import sys


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    try:
        import numpy as np
        from sklearn.metrics import silhouette_score
    except ImportError:
        print("skip: numpy or scikit-learn not installed (make deps-optional)")
        return 77
    rng = np.random.default_rng(2026)
    failures = 0
    cases = [(1, 2, 50), (2, 3, 300), (3, 12, 2000), (3, 12, 3000), (4, 5, 800), (5, 7, 600)]
    for dims, k, n in cases:
        centres = rng.normal(size=(k, dims))
        labels = rng.integers(0, k, size=n)
        x = centres[labels] + rng.normal(scale=0.4, size=(n, dims))
        x = np.round(x, 2)                      # repeated rows
        x[: n // 10] = x[n // 10: 2 * (n // 10)]
        labels[: n // 10] = labels[n // 10: 2 * (n // 10)]
        labels[-1] = k                          # a singleton cluster
        text = "".join(",".join(repr(float(v)) for v in row) + f",{lab}\n" for row, lab in zip(x, labels))
        p = subprocess.run([sys.argv[1], "silhouette"], input=text, capture_output=True, text=True)
        ours = float(p.stdout) if p.returncode == 0 else float("nan")
        theirs = float(silhouette_score(x, labels))
        ok = abs(ours - theirs) <= 1e-9
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {n} points, {dims}-D, {k + 1} clusters: chromasweep {ours:.12f}, scikit-learn {theirs:.12f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
