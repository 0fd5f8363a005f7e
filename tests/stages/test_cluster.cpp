#include <gtest/gtest.h>

#include <cmath>

#include "stages/cluster.hpp"
#include "stages/silhouette.hpp"
#include "stages/swatches.hpp"

namespace chromasweep {
namespace {

CellCounts hand_counts() {
    // Four bins of RGB: cells (1, 0, 0), (3, 3, 3) and a background cell.
    CellCounts c;
    c.space = Space::RGB;
    c.bins = 4;
    c.channels = 3;
    c.cells = {0, 1, 1, 63};
    c.labels = {0, 7, 9, 7};
    c.counts = {50, 3, 2, 4};
    c.pixels = 59;
    return c;
}

TEST(ClusterFeatures, CellCentresWithPixelWeights) {
    const ClusterFeatures f = cell_features(hand_counts(), false);
    ASSERT_EQ(f.size(), 3u);
    EXPECT_EQ(f.dims, 3);
    EXPECT_EQ(f.bins, 4);
    EXPECT_EQ(f.pixels, 9u);
    EXPECT_EQ(f.x, (std::vector<double>{0.375, 0.125, 0.125, 0.375, 0.125, 0.125, 0.875, 0.875, 0.875}));
    EXPECT_EQ(f.label, (std::vector<std::uint32_t>{7, 9, 7}));
    EXPECT_EQ(f.weight, (std::vector<double>{3, 2, 4}));
    const ClusterFeatures all = cell_features(hand_counts(), true);
    EXPECT_EQ(all.size(), 4u);
    EXPECT_EQ(all.pixels, 59u);
    EXPECT_EQ(all.label[0], 0u);
}

TEST(ClusterFeatures, ExactFeaturesAreTheScaledChannels) {
    const LabelledImage img = make_swatches({});
    const DistinctColours colours = distinct_colours(img);
    const ClusterFeatures rgb = exact_features(colours, Space::RGB, false, BlackConvention::Grey, true);
    ASSERT_EQ(rgb.size(), colours.keys.size());
    for (std::size_t i = 0; i < rgb.size(); ++i) {
        EXPECT_DOUBLE_EQ(rgb.x[3 * i], DistinctColours::r(colours.keys[i]) / 255.0);
        EXPECT_DOUBLE_EQ(rgb.x[3 * i + 2], DistinctColours::b(colours.keys[i]) / 255.0);
    }
    const ClusterFeatures rg = exact_features(colours, Space::rg, true, BlackConvention::Grey, false);
    EXPECT_EQ(rg.dims, 2);
    for (double v : rg.x) EXPECT_TRUE(v >= 0.0 && v <= 1.0);
    EXPECT_EQ(rg.pixels, static_cast<std::uint64_t>(cv::countNonZero(img.labels)));
}

TEST(Discriminability, TwelveSwatchesInTwelveClusters) {
    const LabelledImage img = make_swatches({});
    const DistinctColours colours = distinct_colours(img);
    ConvertParams cp;
    cp.space = Space::Lab;
    const Discriminability d = discriminability(cell_features(convert_counts(colours, false, cp), false), {});
    EXPECT_EQ(d.groups, 12);
    EXPECT_EQ(d.clusters, 12);
    EXPECT_EQ(d.pixels, static_cast<std::uint64_t>(cv::countNonZero(img.labels)));
    EXPECT_TRUE(d.converged);
    for (double v : {d.silhouette_em, d.silhouette_gt}) EXPECT_TRUE(v > 0.0 && v <= 1.0) << v;
    EXPECT_GT(d.ari, 0.5);
    EXPECT_GT(d.nmi, 0.7);
    EXPECT_LE(d.nmi, 1.0);

    // The full-precision features give nearly the same ground-truth silhouette
    // (it does not depend on the clusterer): cells move a pixel by <= 1/256.
    const Discriminability exact = discriminability(exact_features(colours, Space::Lab, false, BlackConvention::Grey, false), {});
    EXPECT_NEAR(exact.silhouette_gt, d.silhouette_gt, 0.01);
    EXPECT_EQ(exact.bins, 0);
    EXPECT_EQ(d.bins, 128);

    // A cluster count given overrides the groups present.
    ClusterParams three;
    three.clusters = 3;
    EXPECT_EQ(discriminability(cell_features(convert_counts(colours, false, cp), false), three).clusters, 3);
    three.clusters = -1;
    EXPECT_THROW(discriminability(cell_features(convert_counts(colours, false, cp), false), three), std::invalid_argument);
}

TEST(Discriminability, SinglePrecisionDistancesOnCellsAgreeWithDouble) {
    // The stage computes the cells' distances in float: their squares are
    // exact there, so each distance is off by at most half a float ulp.
    const LabelledImage img = make_swatches({320, 240, 5, 0.2, 6.0});
    const DistinctColours colours = distinct_colours(img);
    for (const Space space : {Space::RGB, Space::HSV, Space::Lab, Space::rg}) {
        ConvertParams cp;
        cp.space = space;
        const ClusterFeatures f = cell_features(convert_counts(colours, false, cp), false);
        std::vector<std::uint32_t> other(f.label);
        for (std::size_t i = 0; i < other.size(); ++i) other[i] = (other[i] + (i % 3 == 0)) % 12;  // a second, noisier labelling
        const std::span<const std::uint32_t> labellings[] = {f.label, other};
        const auto single = silhouette_scores(f.dims, f.x, f.weight, labellings, DistancePrecision::Single);
        const auto exact = silhouette_scores(f.dims, f.x, f.weight, labellings, DistancePrecision::Double);
        for (int k = 0; k < 2; ++k) {
            EXPECT_NEAR(single[static_cast<std::size_t>(k)], exact[static_cast<std::size_t>(k)], 1e-7) << name(space) << " labelling " << k;
            EXPECT_NE(single[static_cast<std::size_t>(k)], 0.0);
        }
    }
}

TEST(Discriminability, RestartsKeepTheMostLikelyFit) {
    const LabelledImage img = make_swatches({});
    ConvertParams cp;
    cp.space = Space::HSV;
    const ClusterFeatures f = cell_features(convert_counts(distinct_colours(img), false, cp), false);
    double best = -1e300;
    std::uint64_t best_seed = 0;
    for (std::uint64_t seed = 3; seed < 7; ++seed) {
        ClusterParams one;
        one.seed = seed;
        const Discriminability d = discriminability(f, one);
        EXPECT_EQ(d.seed, seed);
        if (d.log_likelihood > best) best = d.log_likelihood, best_seed = seed;
    }
    ClusterParams four;
    four.seed = 3;
    four.restarts = 4;
    const Discriminability d = discriminability(f, four);
    EXPECT_EQ(d.log_likelihood, best);
    EXPECT_EQ(d.seed, best_seed);
    four.restarts = 0;
    EXPECT_THROW(discriminability(f, four), std::invalid_argument);
}

TEST(Discriminability, AnImageWithoutObjectsScoresNaN) {
    LabelledImage img{cv::Mat(8, 8, CV_8UC3, cv::Scalar(10, 20, 30)), cv::Mat::zeros(8, 8, CV_8UC1), nullptr, nullptr};
    ConvertParams cp;
    const Discriminability d = discriminability(cell_features(convert_counts(distinct_colours(img), false, cp), false), {});
    EXPECT_EQ(d.pixels, 0u);
    EXPECT_EQ(d.clusters, 0);
    EXPECT_TRUE(std::isnan(d.silhouette_em) && std::isnan(d.silhouette_gt) && std::isnan(d.ari) && std::isnan(d.nmi));
}

TEST(Discriminability, CodecRoundTripsAndRejectsDamage) {
    const LabelledImage img = make_swatches({});
    ConvertParams cp;
    cp.space = Space::HSV;
    const Discriminability d = discriminability(cell_features(convert_counts(distinct_colours(img), true, cp), false), {});
    const std::vector<std::uint8_t> bytes = encode_discriminability(d);
    const Discriminability e = decode_discriminability(bytes);
    EXPECT_EQ(e.space, Space::HSV);
    EXPECT_TRUE(e.normalised);
    EXPECT_EQ(e.silhouette_em, d.silhouette_em);
    EXPECT_EQ(e.ari, d.ari);
    EXPECT_EQ(e.points, d.points);
    EXPECT_EQ(e.iterations, d.iterations);
    EXPECT_EQ(e.seed, d.seed);
    EXPECT_THROW(decode_discriminability(std::span(bytes).first(bytes.size() - 1)), std::runtime_error);
    std::vector<std::uint8_t> bad = bytes;
    bad[0] ^= 1;
    EXPECT_THROW(decode_discriminability(bad), std::runtime_error);
}

}  // namespace
}  // namespace chromasweep
