// Agreement of a clustering with ground truth, over weighted samples: the
// adjusted Rand index (Hubert & Arabie 1985) and the normalised mutual
// information with the arithmetic mean of the entropies, both with
// scikit-learn's definitions (adjusted_rand_score,
// normalized_mutual_info_score) and its conventions for degenerate
// partitions: identical one-cluster (or empty) partitions score 1.
//
// A sample of weight w stands for w identical samples; weights are pixel
// counts, so the contingency table is exact.
#pragma once

#include <cstdint>
#include <span>

namespace chromasweep {

struct Agreement {
    double ari = 0;
    double nmi = 0;
};

// Throws std::invalid_argument when the three spans differ in length or a
// weight is negative or not finite.
Agreement agreement(std::span<const std::uint32_t> truth, std::span<const std::uint32_t> predicted, std::span<const double> weight);

}  // namespace chromasweep
