// The exact mean silhouette coefficient (Rousseeuw 1987), Euclidean, with
// scikit-learn's definition (silhouette_score): for a sample i in cluster C,
// a(i) = mean distance to the other samples of C, b(i) = the smallest mean
// distance to the samples of another cluster, s(i) = (b - a) / max(a, b),
// and s(i) = 0 when C has one sample (or a = b = 0); the score is the mean
// of s over all samples.
//
// Samples come as distinct points with weights (multiplicities): a point of
// weight w stands for w identical samples with the same label, so the
// score over a million pixels costs O(m^2) in the m distinct
// (feature, label) pairs, exactly, never a subsample. Weighted equals
// unweighted on data with repeats (tested).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace chromasweep {

struct WeightedPoints {
    int dims = 0;
    std::vector<double> x;             // point p's features at x[p * dims + c]
    std::vector<std::uint32_t> label;  // cluster of each point
    std::vector<double> weight;        // samples the point stands for (> 0)

    std::size_t size() const { return label.size(); }
    void add(const double* features, std::uint32_t l, double w = 1.0);
};

// Merges identical (features, label) points, adding their weights.
WeightedPoints merge_duplicates(const WeightedPoints& p);

// Throws std::invalid_argument unless 2 <= clusters <= samples - 1 (as
// scikit-learn does), or on a non-positive weight or mismatched sizes.
double silhouette_score(const WeightedPoints& p);

// How each pair's distance is computed; sums are always in double.
//   Double  every distance in double precision (silhouette_score's way);
//   Single  coordinates and distances in float, 2.4x faster: each distance
//           is the correctly rounded float of the exact one (relative error
//           <= 6e-8) when the coordinates and their squared differences are
//           exact in float, as for cell centres (multiples of 1/256 in
//           [0, 1]): the cluster stage's features.
enum class DistancePrecision { Double, Single };

// The silhouettes of several labellings of the same points (x row-major by
// dims, weights > 0) in one pass over the pairs, which is what one costs: the
// points are sorted by their tuple of labels and the distance sums are taken
// per run of equal tuples, then added up per cluster of each labelling. A
// labelling whose silhouette is undefined (fewer than 2 clusters, or more
// than samples - 1) gives NaN. Throws std::invalid_argument on mismatched
// sizes or a non-positive weight.
std::vector<double> silhouette_scores(int dims, std::span<const double> x, std::span<const double> weight,
                                      std::span<const std::span<const std::uint32_t>> labellings,
                                      DistancePrecision precision = DistancePrecision::Double);

// The O(n^2) textbook loop over unit-weight samples, for tests and benchmarks.
double silhouette_reference(const std::vector<double>& x, int dims, const std::vector<std::uint32_t>& label);

}  // namespace chromasweep
