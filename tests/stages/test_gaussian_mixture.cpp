#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stages/agreement.hpp"
#include "stages/gaussian_mixture.hpp"

namespace chromasweep {
namespace {

struct Sample {
    std::vector<double> x;
    std::vector<std::uint32_t> truth;
};

// Three well-separated 2-D Gaussians with correlated covariances, weights
// 0.5, 0.3, 0.2.
Sample known_mixture(std::size_t n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> z(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double means[3][2] = {{0.2, 0.2}, {0.8, 0.3}, {0.5, 0.8}};
    // Cholesky factors of the covariances (lower triangular).
    const double chol[3][3] = {{0.05, 0.02, 0.03}, {0.03, -0.01, 0.06}, {0.04, 0.0, 0.02}};
    Sample s;
    for (std::size_t i = 0; i < n; ++i) {
        const double r = u(rng);
        const std::uint32_t k = r < 0.5 ? 0 : r < 0.8 ? 1 : 2;
        const double a = z(rng), b = z(rng);
        s.x.push_back(means[k][0] + chol[k][0] * a);
        s.x.push_back(means[k][1] + chol[k][1] * a + chol[k][2] * b);
        s.truth.push_back(k);
    }
    return s;
}

TEST(GaussianMixture, RecoversAKnownMixture) {
    const Sample s = known_mixture(6000, 3);
    const std::vector<double> w(s.truth.size(), 1.0);
    MixtureParams p;
    p.components = 3;
    const GaussianMixture g = fit_gaussian_mixture(2, s.x, w, p);
    EXPECT_TRUE(g.converged);
    const double means[3][2] = {{0.2, 0.2}, {0.8, 0.3}, {0.5, 0.8}};
    const double weights[3] = {0.5, 0.3, 0.2};
    const double cov[3][3] = {{0.0025, 0.001, 0.0004 + 0.0009}, {0.0009, -0.0003, 0.0001 + 0.0036}, {0.0016, 0.0, 0.0004}};
    for (int k = 0; k < 3; ++k) {
        // The fitted component nearest the true mean.
        int best = 0;
        double d = 1e9;
        for (int j = 0; j < 3; ++j) {
            const double e = std::hypot(g.means[j * 2] - means[k][0], g.means[j * 2 + 1] - means[k][1]);
            if (e < d) d = e, best = j;
        }
        EXPECT_LT(d, 0.01) << "component " << k;
        EXPECT_NEAR(g.weights[best], weights[k], 0.02) << "component " << k;
        const double* c = &g.covariances[static_cast<std::size_t>(best) * 4];
        EXPECT_NEAR(c[0], cov[k][0], 0.15 * cov[k][0]) << "component " << k;
        EXPECT_NEAR(c[1], cov[k][1], 0.0003) << "component " << k;
        EXPECT_NEAR(c[3], cov[k][2], 0.15 * cov[k][2]) << "component " << k;
        EXPECT_EQ(c[1], c[2]);
    }
    EXPECT_GT(agreement(s.truth, g.labels, w).ari, 0.97);
}

TEST(GaussianMixture, WeightsEqualRepeatedPoints) {
    const Sample s = known_mixture(900, 5);
    std::vector<double> x_rep, w, w_rep;
    for (std::size_t i = 0; i < s.truth.size(); ++i) {
        const int times = 1 + static_cast<int>(i % 3);
        w.push_back(times);
        for (int t = 0; t < times; ++t) {
            x_rep.insert(x_rep.end(), {s.x[2 * i], s.x[2 * i + 1]});
            w_rep.push_back(1.0);
        }
    }
    MixtureParams p;
    p.components = 3;
    const GaussianMixture a = fit_gaussian_mixture(2, s.x, w, p), b = fit_gaussian_mixture(2, x_rep, w_rep, p);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_NEAR(a.log_likelihood, b.log_likelihood, 1e-9);
    for (std::size_t j = 0; j < a.means.size(); ++j) EXPECT_NEAR(a.means[j], b.means[j], 1e-9);
    for (std::size_t j = 0; j < a.weights.size(); ++j) EXPECT_NEAR(a.weights[j], b.weights[j], 1e-9);
}

TEST(GaussianMixture, LogLikelihoodIsTheMixtureDensity) {
    // The fitted model's log-likelihood against the density written out with
    // std::exp and the inverse covariance.
    const Sample s = known_mixture(500, 11);
    const std::vector<double> w(s.truth.size(), 1.0);
    MixtureParams p;
    p.components = 3;
    const GaussianMixture g = fit_gaussian_mixture(2, s.x, w, p);
    double total = 0;
    for (std::size_t i = 0; i < s.truth.size(); ++i) {
        double density = 0;
        for (int k = 0; k < 3; ++k) {
            const double* c = &g.covariances[static_cast<std::size_t>(k) * 4];
            const double det = c[0] * c[3] - c[1] * c[2];
            const double dx = s.x[2 * i] - g.means[k * 2], dy = s.x[2 * i + 1] - g.means[k * 2 + 1];
            const double q = (c[3] * dx * dx - 2 * c[1] * dx * dy + c[0] * dy * dy) / det;
            density += g.weights[k] * std::exp(-0.5 * q) / (2 * M_PI * std::sqrt(det));
        }
        total += std::log(density);
    }
    EXPECT_NEAR(g.log_likelihood, total / static_cast<double>(s.truth.size()), 1e-12);
    EXPECT_NEAR(mean_log_likelihood(g, s.x, w), g.log_likelihood, 1e-12);
    GaussianMixture broken = g;
    broken.means.pop_back();
    EXPECT_THROW(mean_log_likelihood(broken, s.x, w), std::invalid_argument);
}

TEST(GaussianMixture, OneComponentIsTheWeightedMeanAndCovariance) {
    const std::vector<double> x{0, 0, 1, 0, 0, 2};
    const std::vector<double> w{2, 1, 1};
    MixtureParams p;
    p.reg_covar = 0;
    const GaussianMixture g = fit_gaussian_mixture(2, x, w, p);
    EXPECT_NEAR(g.means[0], 0.25, 1e-15);
    EXPECT_NEAR(g.means[1], 0.5, 1e-15);
    // E[(x - 0.25)^2] = (2 * 0.0625 + 0.5625 + 0.0625) / 4.
    EXPECT_NEAR(g.covariances[0], 0.1875, 1e-15);
    EXPECT_NEAR(g.covariances[3], 0.75, 1e-15);
    EXPECT_NEAR(g.covariances[1], (2 * 0.25 * 0.5 + 0.75 * -0.5 + -0.25 * 1.5) / 4, 1e-15);
    EXPECT_DOUBLE_EQ(g.weights[0], 1.0);
}

TEST(GaussianMixture, SameSeedSameFit) {
    const Sample s = known_mixture(2000, 17);
    const std::vector<double> w(s.truth.size(), 1.0);
    MixtureParams p;
    p.components = 5;  // more components than the data has: seeding matters
    p.seed = 42;
    const GaussianMixture a = fit_gaussian_mixture(2, s.x, w, p), b = fit_gaussian_mixture(2, s.x, w, p);
    EXPECT_EQ(a.labels, b.labels);
    EXPECT_EQ(a.means, b.means);
    EXPECT_EQ(a.log_likelihood, b.log_likelihood);
}

TEST(GaussianMixture, ThreeDimensionsAndMoreComponentsThanClusters) {
    std::mt19937_64 rng(2);
    std::normal_distribution<double> z(0.0, 0.02);
    std::vector<double> x;
    std::vector<std::uint32_t> truth;
    for (int i = 0; i < 3000; ++i) {
        const auto k = static_cast<std::uint32_t>(i % 4);
        x.insert(x.end(), {0.2 + 0.2 * k + z(rng), 0.5 + z(rng), (k % 2 ? 0.2 : 0.7) + z(rng)});
        truth.push_back(k);
    }
    const std::vector<double> w(truth.size(), 1.0);
    MixtureParams p;
    p.components = 4;
    const GaussianMixture g = fit_gaussian_mixture(3, x, w, p);
    EXPECT_NEAR(agreement(truth, g.labels, w).ari, 1.0, 1e-12);
    for (double v : g.weights) EXPECT_NEAR(v, 0.25, 1e-12);
}

TEST(GaussianMixture, RejectsBadInput) {
    const std::vector<double> x{0, 1, 2, 3};
    const std::vector<double> w{1, 1};
    MixtureParams p;
    p.components = 3;
    EXPECT_THROW(fit_gaussian_mixture(2, x, w, p), std::invalid_argument);  // more components than points
    p.components = 1;
    EXPECT_THROW(fit_gaussian_mixture(0, x, w, p), std::invalid_argument);
    EXPECT_THROW(fit_gaussian_mixture(5, std::vector<double>(10), w, p), std::invalid_argument);
    EXPECT_THROW(fit_gaussian_mixture(3, x, w, p), std::invalid_argument);  // sizes
    EXPECT_THROW(fit_gaussian_mixture(2, x, std::vector<double>{1, 0}, p), std::invalid_argument);
    EXPECT_THROW(fit_gaussian_mixture(2, std::vector<double>{0, 1, NAN, 3}, w, p), std::invalid_argument);
    p.max_iter = 0;
    EXPECT_THROW(fit_gaussian_mixture(2, x, w, p), std::invalid_argument);
}

TEST(Agreement, ScikitLearnsDocumentedValues) {
    const std::vector<double> w4(4, 1.0);
    using L = std::vector<std::uint32_t>;
    // adjusted_rand_score and normalized_mutual_info_score docstrings.
    EXPECT_DOUBLE_EQ(agreement(L{0, 0, 1, 1}, L{1, 1, 0, 0}, w4).ari, 1.0);
    EXPECT_NEAR(agreement(L{0, 0, 1, 2}, L{0, 0, 1, 1}, w4).ari, 0.5714285714285715, 1e-15);
    EXPECT_NEAR(agreement(L{0, 0, 1, 1}, L{0, 0, 1, 2}, w4).ari, 0.5714285714285715, 1e-15);
    EXPECT_DOUBLE_EQ(agreement(L{0, 0, 0, 0}, L{0, 1, 2, 3}, w4).ari, 0.0);
    EXPECT_NEAR(agreement(L{0, 0, 1, 1}, L{0, 0, 1, 1}, w4).nmi, 1.0, 1e-15);
    EXPECT_NEAR(agreement(L{0, 0, 1, 1}, L{1, 1, 0, 0}, w4).nmi, 1.0, 1e-15);
    EXPECT_DOUBLE_EQ(agreement(L{0, 0, 0, 0}, L{0, 1, 2, 3}, w4).nmi, 0.0);
    // By hand: H(true) = ln 2, H(pred) = 1.5 ln 2, MI = ln 2: 2 / 2.5.
    EXPECT_NEAR(agreement(L{0, 0, 1, 1}, L{0, 0, 1, 2}, w4).nmi, 0.8, 1e-15);
    // One cluster on both sides.
    EXPECT_DOUBLE_EQ(agreement(L{3, 3}, L{5, 5}, std::vector<double>(2, 1.0)).ari, 1.0);
    EXPECT_DOUBLE_EQ(agreement(L{3, 3}, L{5, 5}, std::vector<double>(2, 1.0)).nmi, 1.0);
}

TEST(Agreement, WeightsEqualRepeats) {
    std::mt19937_64 rng(9);
    std::uniform_int_distribution<std::uint32_t> a(0, 4), b(0, 6);
    std::vector<std::uint32_t> t, p, t_rep, p_rep;
    std::vector<double> w;
    for (int i = 0; i < 300; ++i) {
        t.push_back(a(rng));
        p.push_back(b(rng));
        w.push_back(1 + i % 4);
        for (int k = 0; k < 1 + i % 4; ++k) t_rep.push_back(t.back()), p_rep.push_back(p.back());
    }
    const Agreement x = agreement(t, p, w), y = agreement(t_rep, p_rep, std::vector<double>(t_rep.size(), 1.0));
    EXPECT_NEAR(x.ari, y.ari, 1e-13);
    EXPECT_NEAR(x.nmi, y.nmi, 1e-13);
    EXPECT_THROW(agreement(t, p, std::vector<double>(3, 1.0)), std::invalid_argument);
}

}  // namespace
}  // namespace chromasweep
