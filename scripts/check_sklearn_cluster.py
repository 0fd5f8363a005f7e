#!/usr/bin/env python3
"""Optional cross-check: `chromasweep cluster` (the cluster stage's computation) against scikit-learn.

Usage: check_sklearn_cluster.py BUILD/chromasweep
For mixtures in 1 to 4 dimensions (well separated, overlapping, and with
repeated rows, as pixels repeat colours), the command's fitted mixture,
labels and scores are compared with scikit-learn:

  log-likelihood  sklearn.mixture.GaussianMixture given our fitted weights,
                  means and covariances: score(X) equal to ours to 1e-10, and
                  its predict(X) equal to our labels;
  the fit         GaussianMixture(k, covariance_type='full') fitted by
                  scikit-learn itself: on well-separated data the same optimum
                  (log-likelihoods within 1e-3, ARI between the two > 0.99);
                  elsewhere ours must be at least as good less 0.05 (EM's
                  local optima depend on the seeding; printed either way);
  silhouettes     silhouette_score of our labels and of the ground truth, 1e-9;
  ARI, NMI        adjusted_rand_score and normalized_mutual_info_score of our
                  labels against the ground truth, 1e-12.
Exit 77 (ctest's skip) without numpy or scikit-learn.
"""
import json
import os
import subprocess
import sys
import tempfile


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    try:
        import numpy as np
        from sklearn.metrics import adjusted_rand_score, normalized_mutual_info_score, silhouette_score
        from sklearn.mixture import GaussianMixture
    except ImportError:
        print("skip: numpy or scikit-learn not installed (make deps-optional)")
        return 77
    rng = np.random.default_rng(7)
    failures = 0

    def check(ok, what):
        nonlocal failures
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {what}")

    # (dims, components, points, spread, separated, rounding)
    cases = [(3, 5, 3000, 0.03, True, None), (2, 4, 2000, 0.12, False, None), (3, 12, 4000, 0.05, False, 2),
             (1, 3, 1500, 0.02, True, None), (4, 6, 2500, 0.04, True, None)]
    for dims, k, n, spread, separated, rounding in cases:
        centres = rng.uniform(0.15, 0.85, size=(k, dims))
        if separated:  # on a grid-ish layout so no two centres are close
            centres = np.array([[(0.15 + 0.7 * ((j * 7 + c * 3) % k) / max(k - 1, 1)) for c in range(dims)] for j in range(k)])
            centres[:, 0] = np.linspace(0.1, 0.9, k)
        truth = rng.integers(0, k, size=n)
        x = centres[truth] + rng.normal(scale=spread, size=(n, dims)) @ np.diag(rng.uniform(0.5, 1.5, size=dims))
        if rounding is not None:
            x = np.round(x, rounding)
        name = f"{n} points, {dims}-D, {k} components{' (repeated rows)' if rounding else ''}{' separated' if separated else ''}"
        text = "".join(",".join(repr(float(v)) for v in row) + f",{t}\n" for row, t in zip(x, truth))
        with tempfile.TemporaryDirectory() as d:
            labels_file = os.path.join(d, "labels.txt")
            p = subprocess.run([sys.argv[1], "cluster", "--labels", labels_file], input=text, capture_output=True, text=True)
            if p.returncode != 0:
                check(False, f"{name}: chromasweep cluster exited {p.returncode}: {p.stderr.strip()}")
                continue
            ours = json.loads(p.stdout)
            labels = np.loadtxt(labels_file, dtype=int).reshape(-1)
        kk = ours["clusters"]
        gm = GaussianMixture(kk, covariance_type="full")
        gm.weights_ = np.array(ours["weights"])
        gm.means_ = np.array(ours["means"]).reshape(kk, dims)
        gm.covariances_ = np.array(ours["covariances"]).reshape(kk, dims, dims)
        gm.precisions_cholesky_ = np.array([np.linalg.inv(np.linalg.cholesky(c)).T for c in gm.covariances_])
        their_ll = gm.score(x)
        check(abs(their_ll - ours["log_likelihood"]) <= 1e-10,
              f"{name}: log-likelihood of our mixture {ours['log_likelihood']:.12f}, scikit-learn's score {their_ll:.12f}")
        check(np.array_equal(gm.predict(x), labels), f"{name}: scikit-learn's predict equals our labels")
        fit = GaussianMixture(kk, covariance_type="full", random_state=0).fit(x)
        fit_ll = fit.score(x)
        agree = adjusted_rand_score(fit.predict(x), labels)
        if separated:
            check(abs(fit_ll - ours["log_likelihood"]) <= 1e-3 and agree > 0.99,
                  f"{name}: same optimum as scikit-learn's own fit (log-likelihood {fit_ll:.6f} vs ours {ours['log_likelihood']:.6f}, ARI between them {agree:.4f})")
        else:
            check(ours["log_likelihood"] >= fit_ll - 0.05,
                  f"{name}: log-likelihood ours {ours['log_likelihood']:.6f}, scikit-learn's own fit {fit_ll:.6f} (ARI between them {agree:.4f})")
        s_em, s_gt = silhouette_score(x, labels), silhouette_score(x, truth)
        check(abs(s_em - ours["silhouette_em"]) <= 1e-9 and abs(s_gt - ours["silhouette_gt"]) <= 1e-9,
              f"{name}: silhouettes {ours['silhouette_em']:.12f} / {ours['silhouette_gt']:.12f}, scikit-learn {s_em:.12f} / {s_gt:.12f}")
        ari, nmi = adjusted_rand_score(truth, labels), normalized_mutual_info_score(truth, labels)
        check(abs(ari - ours["ari"]) <= 1e-12 and abs(nmi - ours["nmi"]) <= 1e-12,
              f"{name}: ARI {ours['ari']:.15f} NMI {ours['nmi']:.15f}, scikit-learn {ari:.15f} {nmi:.15f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
