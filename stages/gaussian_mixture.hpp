// A Gaussian mixture with full covariances, fitted by EM to weighted points.
//
// The same model and procedure as scikit-learn's
// GaussianMixture(covariance_type='full', init_params='kmeans'), with point
// weights (a point of weight w stands for w identical samples, so a million
// pixels cost what their distinct colours cost):
//
//   initialisation  k-means: greedy k-means++ seeding (2 + ln k candidates a
//                   centre, the one that lowers the potential most), then
//                   Lloyd iterations until no assignment changes, the
//                   centres move by at most kmeans_tol x the mean feature
//                   variance (squared, summed), or kmeans_max_iter; the
//                   hard assignments are the first responsibilities;
//   M-step          weights, means and covariances from the responsibilities,
//                   reg_covar added to every covariance's diagonal (so a
//                   component on a single colour stays a proper density);
//   E-step          responsibilities from the precision Cholesky factors,
//                   log-sum-exp over components;
//   convergence     the weighted mean log-likelihood changes by less than
//                   tol between iterations (scikit-learn's lower bound for
//                   this model), or max_iter EM iterations;
//   result          a last E-step at the final parameters gives the labels
//                   (argmax responsibility) and the log-likelihood, which is
//                   what scikit-learn's score(X) reports.
//
// Deterministic: the only randomness is the seeding, from `seed` by a fixed
// generator (SplitMix64), and the arithmetic does not depend on threads
// (there are none). Thread-safety: a pure function.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace chromasweep {

struct MixtureParams {
    int components = 1;
    int max_iter = 100;        // EM iterations at most
    double tol = 1e-3;         // on the change of the mean log-likelihood
    double reg_covar = 1e-6;   // added to each covariance's diagonal
    int kmeans_max_iter = 300;
    double kmeans_tol = 1e-4;  // relative to the mean per-feature variance
    std::uint64_t seed = 0;
};

struct GaussianMixture {
    int dims = 0;
    int components = 0;
    std::vector<double> weights;      // [k], summing to 1
    std::vector<double> means;        // [k * dims]
    std::vector<double> covariances;  // [k * dims * dims], row-major, reg_covar included
    double log_likelihood = 0;        // weighted mean of log p(x) at the final parameters
    int iterations = 0;               // EM iterations run
    int kmeans_iterations = 0;
    bool converged = false;
    std::vector<std::uint32_t> labels;  // each point's most responsible component
};

constexpr int kMixtureMaxDims = 4;

// x: the points row-major (x[i * dims + c]); w: their weights, each > 0.
// Throws std::invalid_argument unless 1 <= dims <= kMixtureMaxDims,
// 1 <= components <= points, the sizes agree and the weights are positive
// and finite.
GaussianMixture fit_gaussian_mixture(int dims, std::span<const double> x, std::span<const double> w, const MixtureParams& p);

// The weighted mean log-likelihood of points under a fitted mixture. Throws
// std::invalid_argument as fit_gaussian_mixture does, or when the mixture's
// parts do not fit its components and dimensions.
double mean_log_likelihood(const GaussianMixture& g, std::span<const double> x, std::span<const double> w);

}  // namespace chromasweep
