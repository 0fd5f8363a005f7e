// The bootstrap, Wilcoxon's signed-rank test and Holm's correction
// (stages/stats). Reference values from SciPy 1.10.1's scipy.stats.wilcoxon
// and statsmodels 0.13.5's multipletests(method="holm"), Debian bookworm;
// scripts/check_stats_scipy.py checks the same live when they are installed.
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "stages/detail/random.hpp"
#include "stages/stats/bootstrap.hpp"
#include "stages/stats/rank_tests.hpp"

namespace chromasweep::stats {
namespace {

// Normal(mean, 1) by Box-Muller from the fixed generator.
std::vector<double> normal_sample(detail::SplitMix64& rng, int n, double mean) {
    std::vector<double> out;
    while (static_cast<int>(out.size()) < n) {
        const double u1 = 1 - rng.uniform(), u2 = rng.uniform();
        const double r = std::sqrt(-2 * std::log(u1));
        out.push_back(mean + r * std::cos(2 * M_PI * u2));
        out.push_back(mean + r * std::sin(2 * M_PI * u2));
    }
    out.resize(static_cast<std::size_t>(n));
    return out;
}

TEST(Bootstrap, DrawsSumToTheUnitsAndRepeatWithTheSeed) {
    std::vector<std::uint32_t> a(57), b(57), c(57);
    draw(57, 9, 3, a.data());
    draw(57, 9, 3, b.data());
    draw(57, 9, 4, c.data());
    EXPECT_EQ(std::accumulate(a.begin(), a.end(), 0u), 57u);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

// The blocked path (finite x) against the general one, bit for bit: every
// tile shape and remainder (resamples not a multiple of the tile, columns
// not of a vector, units not of a panel), zeros as the detections have them
// (most columns of most units), fractions whose sums round, negatives (a
// silhouette) and -0.0; and x with a NaN or an infinity, which takes the
// general path (0 * inf is NaN, where not drawing the unit adds nothing).
TEST(Bootstrap, TheBlockedSumsAreTheGeneralOnesBitForBit) {
    detail::SplitMix64 rng{11};
    for (const auto [units, columns, first, last] : {std::array{1, 1, 0, 1}, std::array{3, 7, 0, 5}, std::array{129, 263, 3, 22},
                                                     std::array{300, 1000, 0, 33}, std::array{257, 513, 7, 8},
                                                     std::array{40, 48, 5, 300}}) {  // more resamples than a block
        std::vector<double> x(static_cast<std::size_t>(units) * static_cast<std::size_t>(columns));
        for (double& v : x) {
            const double u = rng.uniform();
            v = u < 0.6 ? 0.0 : u < 0.7 ? -0.0 : u < 0.8 ? std::floor(rng.uniform() * 1e6) : u < 0.9 ? rng.uniform() / 3 : -rng.uniform() * 1e-3;
        }
        const std::size_t n = static_cast<std::size_t>(last - first) * static_cast<std::size_t>(columns);
        std::vector<double> blocked(n, 7.0), general(n, 7.0);
        resampled_sums(units, 3, first, last, x.data(), columns, blocked.data());
        resampled_sums_general(units, 3, first, last, x.data(), columns, general.data());
        for (std::size_t i = 0; i < n; ++i) {
            ASSERT_EQ(std::signbit(blocked[i]), std::signbit(general[i])) << units << "x" << columns << " at " << i;
            ASSERT_EQ(blocked[i], general[i]) << units << "x" << columns << " at " << i;
        }
        // Each build of the blocked path the CPU can run, not only the one it picks.
        for (const int lanes : {2, 4, 8}) {
            std::vector<double> at(n, 7.0);
            if (!resampled_sums_blocked(lanes, units, 3, first, last, x.data(), columns, at.data())) continue;
            for (std::size_t i = 0; i < n; ++i)
                ASSERT_TRUE(std::memcmp(&at[i], &general[i], sizeof(double)) == 0) << lanes << " lanes, " << units << "x" << columns << " at " << i;
        }
        for (const double odd : {std::nan(""), std::numeric_limits<double>::infinity()}) {
            std::vector<double> y = x;
            y[y.size() / 2] = odd;
            resampled_sums(units, 3, first, last, y.data(), columns, blocked.data());
            resampled_sums_general(units, 3, first, last, y.data(), columns, general.data());
            for (std::size_t i = 0; i < n; ++i)
                ASSERT_TRUE(std::memcmp(&blocked[i], &general[i], sizeof(double)) == 0) << units << "x" << columns << " with " << odd << " at " << i;
        }
    }
}

TEST(Bootstrap, ResampledSumsAreTheDrawsTimesTheValuesWhateverTheSplit) {
    const int units = 37, columns = 600, R = 40;  // more columns than a block
    std::vector<double> x(static_cast<std::size_t>(units * columns));
    for (std::size_t k = 0; k < x.size(); ++k) x[k] = static_cast<double>((k * 7919) % 1000) / 7.0;
    std::vector<double> all(static_cast<std::size_t>(R * columns)), part(static_cast<std::size_t>(13 * columns));
    resampled_sums(units, 5, 0, R, x.data(), columns, all.data());
    resampled_sums(units, 5, 20, 33, x.data(), columns, part.data());
    std::vector<std::uint32_t> w(units);
    for (int r = 0; r < R; ++r) {
        draw(units, 5, r, w.data());
        for (int k = 0; k < columns; k += 97) {
            double expect = 0;
            for (int u = 0; u < units; ++u) expect += w[static_cast<std::size_t>(u)] * x[static_cast<std::size_t>(u * columns + k)];
            EXPECT_EQ(all[static_cast<std::size_t>(r * columns + k)], expect) << "in unit order, each product rounded, no fused multiply-add";
        }
    }
    for (int r = 20; r < 33; ++r)
        for (int k = 0; k < columns; ++k)
            ASSERT_EQ(part[static_cast<std::size_t>((r - 20) * columns + k)], all[static_cast<std::size_t>(r * columns + k)]) << r << " " << k;
}

// The percentile interval of a mean covers the true mean at about the stated
// rate: 1000 samples of 100 normal values, 2000 resamples each.
TEST(Bootstrap, IntervalOfAMeanCoversItAtTheStatedRate) {
    detail::SplitMix64 rng{2026};
    const int reps = 1000, n = 100, R = 2000;
    int covered = 0;
    std::vector<double> sums(R);
    for (int rep = 0; rep < reps; ++rep) {
        const std::vector<double> x = normal_sample(rng, n, 3.0);
        resampled_sums(n, static_cast<std::uint64_t>(rep), 0, R, x.data(), 1, sums.data());
        for (double& s : sums) s /= n;
        const Interval iv = percentile_interval(sums, 0.95);
        covered += iv.lo <= 3.0 && 3.0 <= iv.hi;
    }
    const double rate = static_cast<double>(covered) / reps;
    EXPECT_NEAR(rate, 0.95, 0.02) << covered << " of " << reps;
}

TEST(Bootstrap, PercentileIntervalInterpolatesAsNumpyQuantile) {
    // numpy.quantile(range(11), [0.025, 0.975]) = [0.25, 9.75]
    std::vector<double> v{10, 3, 7, 0, 1, 9, 2, 8, 4, 6, 5};
    const Interval iv = percentile_interval(v);
    EXPECT_DOUBLE_EQ(iv.lo, 0.25);
    EXPECT_DOUBLE_EQ(iv.hi, 9.75);
    v.push_back(std::nan(""));
    EXPECT_DOUBLE_EQ(percentile_interval(v).hi, 9.75);  // NaN left out
    EXPECT_TRUE(std::isnan(percentile_interval({}).lo));
}

TEST(Bootstrap, PairedPOfIdenticalColumnsIsOne) {
    EXPECT_EQ(bootstrap_p(std::vector<double>(2000, 0.0)), 1.0);
    std::vector<double> d(1000, 0.5);
    d[0] = -0.1;  // 1 of 1000 at or below 0
    EXPECT_DOUBLE_EQ(bootstrap_p(d), 0.002);
}

TEST(Wilcoxon, ExactAsScipy) {
    // scipy.stats.wilcoxon(d): statistic 20.0, p 0.4921875 (exact, n = 10)
    Wilcoxon w = wilcoxon({-1, 2, -3, 4, 5, -6, 7, 8, 9, -10});
    EXPECT_TRUE(w.exact);
    EXPECT_EQ(w.statistic, 20.0);
    EXPECT_DOUBLE_EQ(w.p, 0.4921875);
    // statistic 1.0, p 0.00390625
    w = wilcoxon({1, 2, 3, 4, 5, 6, 7, 8, 9, -0.5});
    EXPECT_EQ(w.statistic, 1.0);
    EXPECT_DOUBLE_EQ(w.p, 0.00390625);
    // The centre of the distribution: p 1 (statistic 105.0)
    w = wilcoxon({0.30123, 0.598746, 0.025862, -0.590592, -0.154671, -0.691647, 0.360144, 1.640215, -0.192207, -0.320475,
                  0.789842, 0.656887, 0.405414, -0.630468, 0.270748, 0.995303, -1.044215, -0.157616, -1.601223, -0.989538});
    EXPECT_EQ(w.statistic, 105.0);
    EXPECT_EQ(w.p, 1.0);
    // n = 30 without ties: still exact; statistic 165.0, p 0.17059839516878128
    std::vector<double> d;
    for (int k = 1; k <= 30; ++k) d.push_back(0.25 * k * (k % 3 == 0 ? -1 : 1));
    w = wilcoxon(d);
    EXPECT_TRUE(w.exact);
    EXPECT_EQ(w.statistic, 165.0);
    EXPECT_NEAR(w.p, 0.17059839516878128, 1e-12);
}

TEST(Wilcoxon, NormalWithZerosAndTiesAsScipy) {
    // zeros (switching SciPy to the normal approximation): statistic 9.0, p 0.059006038370505276
    Wilcoxon w = wilcoxon({1.5, -0.5, 2.0, 0.0, 3.0, -1.0, 2.5, 4.0, 0.0, 1.0, -2.0, 3.5});
    EXPECT_FALSE(w.exact);
    EXPECT_EQ(w.n, 10);
    EXPECT_EQ(w.statistic, 9.0);
    EXPECT_NEAR(w.p, 0.059006038370505276, 1e-12);
    // 80 values on tenths: ties and 5 zeros; statistic 1271.5, p 0.4171781759180797
    w = wilcoxon({-1.6, -0.0, -1.1, 0.5, 0.4, 0.0, -2.3, -0.3, 0.2, 0.3, -1.3, -0.3, -0.8, -0.6, 1.3, -0.6, 0.2, 1.1, -0.4, 0.1,
                  0.3, 0.3, -1.0, 0.3, 1.6, -1.3, 1.1, 0.3, -0.4, 2.2, 1.0, -1.0, 0.3, 0.8, 0.0, 0.9, 0.1, 0.9, 1.6, -0.5,
                  0.4, -0.3, 0.3, -1.0, -0.4, 0.0, 1.1, 1.3, -1.1, -0.6, 0.8, -1.8, -0.3, 0.1, 1.5, 0.9, -0.1, -0.2, -0.1, 1.7,
                  -0.2, -0.1, 0.6, 0.1, 0.0, -0.9, 0.2, -0.2, 1.4, 0.9, 0.2, 0.9, -0.1, 1.3, 0.2, 0.8, -1.1, 0.5, -1.5, -1.8});
    EXPECT_EQ(w.n, 75);
    EXPECT_EQ(w.statistic, 1271.5);
    EXPECT_NEAR(w.p, 0.4171781759180797, 1e-12);
}

TEST(Wilcoxon, AllZeroIsNoEvidence) {
    const Wilcoxon w = wilcoxon(std::vector<double>(40, 0.0));
    EXPECT_EQ(w.n, 0);
    EXPECT_EQ(w.p, 1.0);
}

TEST(Holm, AsStatsmodels) {
    // multipletests([0.01, 0.04, 0.03, 0.005, 0.2, 0.5], method="holm")[1]
    const std::vector<double> a = holm({0.01, 0.04, 0.03, 0.005, 0.2, 0.5});
    const std::vector<double> want{0.05, 0.12, 0.12, 0.03, 0.4, 0.5};
    for (std::size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(a[k], want[k], 1e-15) << k;
    // ties, and a cap: [0.12, 0.12, 0.04, 0.9]
    const std::vector<double> b = holm({0.04, 0.04, 0.01, 0.9});
    const std::vector<double> want_b{0.12, 0.12, 0.04, 0.9};
    for (std::size_t k = 0; k < want_b.size(); ++k) EXPECT_NEAR(b[k], want_b[k], 1e-15) << k;
    // By hand: m = 3, sorted 0.02, 0.03, 0.6 -> 0.06, max(0.06, 0.06), min(1, 0.6)
    const std::vector<double> c = holm({0.6, std::nan(""), 0.02, 0.03});
    EXPECT_DOUBLE_EQ(c[0], 0.6);
    EXPECT_TRUE(std::isnan(c[1]));
    EXPECT_DOUBLE_EQ(c[2], 0.06);
    EXPECT_DOUBLE_EQ(c[3], 0.06);
}

}  // namespace
}  // namespace chromasweep::stats
