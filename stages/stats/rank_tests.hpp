// Wilcoxon's signed-rank test and Holm's step-down correction
// (docs/confidence.md). Both as SciPy 1.10 and statsmodels compute them
// (tests/stages/test_stats.cpp, scripts/check_stats_scipy.py).
#pragma once

#include <vector>

namespace chromasweep::stats {

struct Wilcoxon {
    int n = 0;            // non-zero differences (zeros are left out: zero_method "wilcox")
    double statistic = 0; // min(W+, W-), ranks of |d| with ties averaged
    double p = 1;         // two-sided
    bool exact = false;   // the exact null distribution (n <= 50, no ties, no zeros), else normal
};

// The paired differences' test that their median is 0. Exact for at most 50
// differences without zeros or tied magnitudes; otherwise the normal
// approximation without continuity correction, its variance corrected for
// ties. No non-zero difference: statistic 0, p 1.
Wilcoxon wilcoxon(const std::vector<double>& differences);

// Holm's step-down adjusted p-values, in the order given: sorted ascending,
// the i-th (from 0) is multiplied by m - i, kept monotone, capped at 1. NaN
// values are left out of m and stay NaN.
std::vector<double> holm(const std::vector<double>& p);

}  // namespace chromasweep::stats
