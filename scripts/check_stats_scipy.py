#!/usr/bin/env python3
"""Optional cross-check: `chromasweep stats` (the rankings' statistics) against SciPy and statsmodels.

Usage: check_stats_scipy.py BUILD/chromasweep
  wilcoxon   scipy.stats.wilcoxon(d) (two-sided, zero_method 'wilcox', no
             continuity correction, method 'auto') on data sets with and
             without ties and zeros, n from 6 to 400: the statistic exactly,
             the p-value to 1e-10 (relative). Exact and normal branches both.
             Where SciPy 1.10 applies its exact distribution to tied ranks
             (n <= 50, ties, no zeros: it truncates the tied rank sum), ours
             uses the normal approximation with the tie correction, which is
             the correct test there (docs/confidence.md); those sets are
             compared with scipy's method='approx' instead.
  holm       statsmodels' multipletests(p, method='holm') adjusted p-values to 1e-12.
  bootstrap  the interval brackets the mean and its width is within 15 % of
             scipy.stats.bootstrap's percentile interval (a different
             generator: only the size can agree).
Exit 77 (ctest's skip) without numpy, SciPy or statsmodels.
"""
import json
import subprocess
import sys
import warnings


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    try:
        import numpy as np
        from scipy import stats
        from statsmodels.stats.multitest import multipletests
    except ImportError as e:
        print(f"skipped: {e} (make deps-optional installs python3-scipy and python3-statsmodels)")
        return 77
    warnings.simplefilter("ignore")
    binary = sys.argv[1]

    def ours(test, values, *args):
        text = "\n".join(repr(float(v)) for v in values) + "\n"
        out = subprocess.run([binary, "stats", test, *args], input=text, capture_output=True, text=True, check=True).stdout
        return out

    rng = np.random.default_rng(20261217)
    failures = 0
    sets = []
    for n in (6, 10, 25, 50):
        sets.append(("continuous n=%d" % n, rng.normal(0.3, 1, n)))
    for n in (51, 120, 400):
        sets.append(("continuous n=%d" % n, rng.normal(0.1, 1, n)))
    sets.append(("zeros n=30", np.where(rng.random(30) < 0.2, 0.0, rng.normal(0.4, 1, 30))))
    sets.append(("ties and zeros n=200", np.round(rng.normal(0.1, 1, 200), 1)))
    sets.append(("ties n=80", np.round(rng.normal(0.2, 1, 80), 1)))
    sets.append(("ties n=20 (SciPy's exact branch on tied ranks)", np.array([1.0, 1.0, 2.0, -2.0, 3.0, 3.0, 3.0, -1.0, 4.0, 5.0, -5.0, 6.0, 7.0, 7.0, -8.0, 9.0, 9.0, 10.0, 11.0, -12.0])))
    for name, d in sets:
        got = json.loads(ours("wilcoxon", d))
        nz = d[d != 0]
        tied = len(np.unique(np.abs(nz))) < len(nz)
        method = "approx" if (tied and len(d) <= 50 and len(nz) == len(d)) else "auto"
        want = stats.wilcoxon(d, method=method)
        ok = got["statistic"] == float(want.statistic) and abs(got["p"] - want.pvalue) <= 1e-10 * max(1e-300, want.pvalue)
        print(f"wilcoxon {name:48s} ours T={got['statistic']:<9g} p={got['p']:.12g} ({'exact' if got['exact'] else 'normal'})  "
              f"scipy({method}) T={float(want.statistic):<9g} p={want.pvalue:.12g}  {'ok' if ok else 'DIFFERENT'}")
        failures += not ok
    for p in ([0.01, 0.04, 0.03, 0.005, 0.2, 0.5], list(rng.random(41) ** 3), [0.04, 0.04, 0.01, 0.9], [0.0, 1.0, 0.5]):
        got = [float(v) for v in ours("holm", p).split()]
        want = multipletests(p, method="holm")[1]
        worst = max(abs(a - b) for a, b in zip(got, want))
        ok = len(got) == len(want) and worst <= 1e-12
        print(f"holm     {len(p)} p-values: largest difference from statsmodels {worst:.3g}  {'ok' if ok else 'DIFFERENT'}")
        failures += not ok
    for n in (30, 200):
        x = rng.exponential(1.0, n)
        got = json.loads(ours("bootstrap", x, "--resamples", "4000"))
        ref = stats.bootstrap((x,), np.mean, n_resamples=4000, method="percentile", random_state=1).confidence_interval
        width, ref_width = got["hi"] - got["lo"], ref.high - ref.low
        ok = got["lo"] < np.mean(x) < got["hi"] and abs(width / ref_width - 1) < 0.15
        print(f"bootstrap n={n}: ours [{got['lo']:.4f}, {got['hi']:.4f}], scipy [{ref.low:.4f}, {ref.high:.4f}]  {'ok' if ok else 'DIFFERENT'}")
        failures += not ok
    print("all agree" if not failures else f"{failures} disagreements")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
