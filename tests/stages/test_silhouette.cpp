#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <span>

#include "stages/silhouette.hpp"

namespace chromasweep {
namespace {

WeightedPoints points(int dims, const std::vector<double>& x, const std::vector<std::uint32_t>& labels) {
    WeightedPoints p;
    p.dims = dims;
    for (std::size_t i = 0; i < labels.size(); ++i) p.add(&x[i * static_cast<std::size_t>(dims)], labels[i]);
    return p;
}

TEST(Silhouette, HandWorkedOneDimension) {
    // A = {0, 2}, B = {5, 7}: s = 2/3, 1/2, 1/2, 2/3, mean 7/12.
    EXPECT_NEAR(silhouette_score(points(1, {0, 2, 5, 7}, {0, 0, 1, 1})), 7.0 / 12.0, 1e-15);
    EXPECT_NEAR(silhouette_reference({0, 2, 5, 7}, 1, {0, 0, 1, 1}), 7.0 / 12.0, 1e-15);
    // A singleton cluster scores 0 and counts in the mean: 7/3 over 5 samples.
    EXPECT_NEAR(silhouette_score(points(1, {0, 2, 5, 7, 100}, {0, 0, 1, 1, 2})), 7.0 / 15.0, 1e-15);
}

TEST(Silhouette, HandWorkedTwoDimensionsWithARepeatedPoint) {
    // A = {(0,0), (3,4)}, B = {(6,8), (6,8)}: s = 1/2, 0, 1, 1.
    const std::vector<double> x{0, 0, 3, 4, 6, 8, 6, 8};
    const std::vector<std::uint32_t> l{0, 0, 1, 1};
    EXPECT_NEAR(silhouette_score(points(2, x, l)), 0.625, 1e-15);
    EXPECT_NEAR(silhouette_score(merge_duplicates(points(2, x, l))), 0.625, 1e-15);
    EXPECT_EQ(merge_duplicates(points(2, x, l)).size(), 3u);
}

TEST(Silhouette, WeightedEqualsUnweightedOnDataWithRepeats) {
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<int> value(0, 3), lab(0, 3);
    std::vector<double> x;
    std::vector<std::uint32_t> l;
    for (int i = 0; i < 400; ++i) {
        for (int c = 0; c < 3; ++c) x.push_back(value(rng) * 0.25);
        l.push_back(static_cast<std::uint32_t>(lab(rng)));
    }
    const WeightedPoints all = points(3, x, l), merged = merge_duplicates(all);
    EXPECT_LT(merged.size(), 250u);  // many repeats
    const double reference = silhouette_reference(x, 3, l);
    EXPECT_NEAR(silhouette_score(all), reference, 1e-12);
    EXPECT_NEAR(silhouette_score(merged), reference, 1e-12);
}

TEST(Silhouette, EqualsTheTextbookLoopOnClusteredData) {
    for (int dims : {1, 2, 3, 5}) {
        std::mt19937_64 rng(static_cast<std::uint64_t>(dims));
        std::normal_distribution<double> noise(0.0, 0.15);
        std::vector<double> x;
        std::vector<std::uint32_t> l;
        for (int i = 0; i < 1500; ++i) {
            const auto k = static_cast<std::uint32_t>(i % 12);
            for (int c = 0; c < dims; ++c) x.push_back(std::sin(k * 1.3 + c) + noise(rng));
            l.push_back(k);
        }
        EXPECT_NEAR(silhouette_score(points(dims, x, l)), silhouette_reference(x, dims, l), 1e-12) << dims << " dimensions";
    }
}

TEST(Silhouette, ThreeDimensionalBlocksOfFourHandleEveryClusterSize) {
    // The 3-D path takes rows four at a time: clusters of 1 to 9 points
    // exercise the blocks, the pairs inside them and the remainders.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> x;
    std::vector<std::uint32_t> l;
    for (std::uint32_t k = 0; k < 9; ++k)
        for (std::uint32_t i = 0; i <= k; ++i) {
            for (int c = 0; c < 3; ++c) x.push_back(u(rng) + 0.3 * k);
            l.push_back(k);
        }
    EXPECT_NEAR(silhouette_score(points(3, x, l)), silhouette_reference(x, 3, l), 1e-13);
}

TEST(Silhouette, RejectsWhatScikitLearnRejects) {
    EXPECT_THROW(silhouette_score(points(1, {0, 1, 2}, {0, 0, 0})), std::invalid_argument);  // one cluster
    EXPECT_THROW(silhouette_score(points(1, {0, 1, 2}, {0, 1, 2})), std::invalid_argument);  // as many clusters as samples
    WeightedPoints p = points(1, {0, 1, 2, 3}, {0, 0, 1, 1});
    p.weight[2] = 0;
    EXPECT_THROW(silhouette_score(p), std::invalid_argument);
    // Two samples of one point in each of two clusters is fine (both a = 0).
    WeightedPoints q = points(1, {0, 1}, {0, 1});
    q.weight = {2, 2};
    EXPECT_NEAR(silhouette_score(q), 1.0, 1e-15);
}

TEST(Silhouette, SeveralLabellingsInOnePassEqualEachAlone) {
    // Two labellings of 3-D and 2-D points (clustered, overlapping, with
    // weights) against one silhouette_score each; an undefined labelling is NaN.
    for (const int dims : {2, 3}) {
        std::mt19937_64 rng(21 + dims);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        std::uniform_int_distribution<std::uint32_t> la(0, 4), lb(0, 11);
        std::vector<double> x, w;
        std::vector<std::uint32_t> a, b, one;
        for (int i = 0; i < 700; ++i) {
            a.push_back(la(rng));
            b.push_back((a.back() * 3 + lb(rng) % 3) % 12);
            for (int c = 0; c < dims; ++c) x.push_back(u(rng) * 0.5 + 0.2 * a.back());
            w.push_back(1 + i % 5);
            one.push_back(7);
        }
        const std::span<const std::uint32_t> labellings[] = {a, b, one};
        const std::vector<double> s = silhouette_scores(dims, x, w, labellings);
        ASSERT_EQ(s.size(), 3u);
        for (int k = 0; k < 2; ++k) {
            WeightedPoints p;
            p.dims = dims;
            for (std::size_t i = 0; i < w.size(); ++i) p.add(&x[i * static_cast<std::size_t>(dims)], k == 0 ? a[i] : b[i], w[i]);
            EXPECT_NEAR(s[static_cast<std::size_t>(k)], silhouette_score(p), 1e-12) << dims << " dimensions, labelling " << k;
        }
        EXPECT_TRUE(std::isnan(s[2]));
    }
}

}  // namespace
}  // namespace chromasweep
