#include "stages/gaussian_mixture.hpp"

#include "stages/detail/clones.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "stages/detail/random.hpp"
#include "stages/detail/vector_math.hpp"

namespace chromasweep {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;

// The loops over points, each compiled for AVX-512, AVX2 and the baseline
// and picked at load time for the CPU at hand (CHROMASWEEP_CLONES). Points
// are stored by dimension: xs[c * m + i].

// Where centre k is nearer than best, it becomes the point's label.
template <int D>
CHROMASWEEP_CLONES void nearer_centre(const double* xs, std::size_t m, const double* ctr, std::uint32_t k, double* best, std::uint32_t* lab) {
#pragma omp simd
    for (std::size_t i = 0; i < m; ++i) {
        double s = 0;
        for (int c = 0; c < D; ++c) {
            const double t = xs[static_cast<std::size_t>(c) * m + i] - ctr[c];
            s += t * t;
        }
        const bool closer = s < best[i];
        best[i] = closer ? s : best[i];
        lab[i] = closer ? k : lab[i];
    }
}

// out[0] = sum w r, out[1 + c] = sum w r x_c.
template <int D>
CHROMASWEEP_CLONES void weighted_sums(const double* xs, const double* w, const double* r, std::size_t m, double* out) {
    const double* x0 = xs;
    const double* x1 = D > 1 ? xs + m : xs;
    const double* x2 = D > 2 ? xs + 2 * m : xs;
    const double* x3 = D > 3 ? xs + 3 * m : xs;
    double n = 0, s0 = 0, s1 = 0, s2 = 0, s3 = 0;
#pragma omp simd reduction(+ : n, s0, s1, s2, s3)
    for (std::size_t i = 0; i < m; ++i) {
        const double q = w[i] * r[i];
        n += q;
        s0 += q * x0[i];
        if constexpr (D > 1) s1 += q * x1[i];
        if constexpr (D > 2) s2 += q * x2[i];
        if constexpr (D > 3) s3 += q * x3[i];
    }
    const double all[] = {n, s0, s1, s2, s3};
    for (int c = 0; c <= D; ++c) out[c] = all[c];
}

// out[a * D + b] = sum w r (x_a - mu_a)(x_b - mu_b), both triangles.
template <int D>
CHROMASWEEP_CLONES void weighted_scatter(const double* xs, const double* w, const double* r, std::size_t m, const double* mu, double* out) {
    const double* x0 = xs;
    const double* x1 = D > 1 ? xs + m : xs;
    const double* x2 = D > 2 ? xs + 2 * m : xs;
    const double* x3 = D > 3 ? xs + 3 * m : xs;
    const double m0 = mu[0], m1 = D > 1 ? mu[1] : 0, m2 = D > 2 ? mu[2] : 0, m3 = D > 3 ? mu[3] : 0;
    double c00 = 0, c01 = 0, c02 = 0, c03 = 0, c11 = 0, c12 = 0, c13 = 0, c22 = 0, c23 = 0, c33 = 0;
#pragma omp simd reduction(+ : c00, c01, c02, c03, c11, c12, c13, c22, c23, c33)
    for (std::size_t i = 0; i < m; ++i) {
        const double q = w[i] * r[i];
        const double d0 = x0[i] - m0;
        c00 += q * d0 * d0;
        if constexpr (D > 1) {
            const double d1 = x1[i] - m1;
            c01 += q * d0 * d1;
            c11 += q * d1 * d1;
            if constexpr (D > 2) {
                const double d2 = x2[i] - m2;
                c02 += q * d0 * d2;
                c12 += q * d1 * d2;
                c22 += q * d2 * d2;
                if constexpr (D > 3) {
                    const double d3 = x3[i] - m3;
                    c03 += q * d0 * d3;
                    c13 += q * d1 * d3;
                    c23 += q * d2 * d3;
                    c33 += q * d3 * d3;
                }
            }
        }
    }
    const double all[4][4] = {{c00, c01, c02, c03}, {c01, c11, c12, c13}, {c02, c12, c22, c23}, {c03, c13, c23, c33}};
    for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) out[a * D + b] = all[a][b];
}

// out[i] = base - |(x_i - mu) U|^2 / 2: a component's log density (plus its
// log weight, in base), U its upper triangular precision factor; top[i]
// keeps the largest over the components so far.
template <int D>
CHROMASWEEP_CLONES void log_density(const double* xs, std::size_t m, const double* mu, const double* u, double base, double* out,
                                    double* top) {
    // The factor and mean in locals: loaded inside the loop they would keep
    // it from vectorising (the compiler cannot rule out aliasing with out).
    double uu[D][D], mm[D];
    for (int a = 0; a < D; ++a) {
        mm[a] = mu[a];
        for (int b = 0; b < D; ++b) uu[a][b] = u[a * D + b];
    }
    const double* x[D];
    for (int c = 0; c < D; ++c) x[c] = xs + static_cast<std::size_t>(c) * m;
#pragma omp simd
    for (std::size_t i = 0; i < m; ++i) {
        double s = 0;
        for (int b = 0; b < D; ++b) {
            double y = 0;
            // U is upper triangular: the terms below its diagonal add an
            // exact zero, and a fixed trip count lets the loop vectorise.
            for (int a = 0; a < D; ++a) y += (x[a][i] - mm[a]) * uu[a][b];
            s += y * y;
        }
        const double v = base - 0.5 * s, t = top[i];
        out[i] = v;
        top[i] = v > t ? v : t;
    }
}

// v = e^(v - top), added into sum.
CHROMASWEEP_CLONES void exp_accumulate(double* v, const double* top, std::size_t m, double* sum) {
#pragma omp simd
    for (std::size_t i = 0; i < m; ++i) {
        const double e = detail::exp_clamped(v[i] - top[i]);
        v[i] = e;
        sum[i] += e;
    }
}

// Returns sum w (top + ln sum) (the log-likelihood) and turns sum into
// w / sum: what turns a point's exponentials into its responsibility mass.
CHROMASWEEP_CLONES double log_likelihood_and_scale(const double* w, const double* top, double* sum, std::size_t m) {
    double ll = 0;
#pragma omp simd reduction(+ : ll)
    for (std::size_t i = 0; i < m; ++i) {
        ll += w[i] * (top[i] + detail::log_positive(sum[i]));
        sum[i] = w[i] / sum[i];
    }
    return ll;
}


// The fit for D-dimensional points, kept by dimension (xs[c * m + i]).
template <int D>
class Fitter {
public:
    Fitter(std::span<const double> x, std::span<const double> w, const MixtureParams& p)
        : m_(w.size()), k_(static_cast<std::size_t>(p.components)), p_(p), w_(w.begin(), w.end()), xs_(D * m_) {
        for (std::size_t i = 0; i < m_; ++i)
            for (int c = 0; c < D; ++c) xs_[c * m_ + i] = x[i * D + static_cast<std::size_t>(c)];
        for (double v : w_) total_ += v;
        resp_.assign(k_ * m_, 0.0);
        labels_.assign(m_, 0);
        mu_.assign(k_ * D, 0.0);
        cov_.assign(k_ * D * D, 0.0);
        chol_.assign(k_ * D * D, 0.0);
        pi_.assign(k_, 0.0);
        log_det_.assign(k_, 0.0);
    }

    GaussianMixture run() {
        GaussianMixture g;
        g.dims = D;
        g.components = static_cast<int>(k_);
        g.kmeans_iterations = kmeans();
        for (std::size_t i = 0; i < m_; ++i) resp_[labels_[i] * m_ + i] = 1.0;
        scale_ = w_;
        m_step();
        double bound = -std::numeric_limits<double>::infinity();
        for (int it = 1; it <= p_.max_iter; ++it) {
            const double previous = bound;
            bound = e_step();
            m_step();
            g.iterations = it;
            if (std::abs(bound - previous) < p_.tol) {
                g.converged = true;
                break;
            }
        }
        g.log_likelihood = e_step(true);  // and the labels at the final parameters
        g.weights = pi_;
        g.means = mu_;
        g.covariances = cov_;
        g.labels = labels_;
        return g;
    }

    double log_likelihood_of(const GaussianMixture& g) {
        pi_ = g.weights;
        mu_ = g.means;
        cov_ = g.covariances;
        for (std::size_t k = 0; k < k_; ++k) factor(k);
        return e_step(false);
    }

private:
    const double* col(int c) const { return xs_.data() + static_cast<std::size_t>(c) * m_; }

    double sq_dist(std::size_t i, const double* centre) const {
        double s = 0;
        for (int c = 0; c < D; ++c) {
            const double t = col(c)[i] - centre[c];
            s += t * t;
        }
        return s;
    }

    // Nearest centre of every point (the lowest index on ties), into labels_
    // and best_; returns how many labels changed.
    std::size_t assign(const std::vector<double>& centres) {
        best_.assign(m_, std::numeric_limits<double>::infinity());
        std::vector<std::uint32_t> next(m_, 0);
        for (std::size_t k = 0; k < k_; ++k)
            nearer_centre<D>(xs_.data(), m_, centres.data() + k * D, static_cast<std::uint32_t>(k), best_.data(), next.data());
        std::size_t changed = 0;
        for (std::size_t i = 0; i < m_; ++i) changed += next[i] != labels_[i];
        labels_.swap(next);
        return changed;
    }

    // pots[t] = sum over the points, in their order, of w_i min(closest_i,
    // |x_i - x_candidate_t|^2): four candidates a pass, each its own chain
    // of additions (the latency of one chain is what a pass waits on).
    void trial_potentials(const std::vector<std::size_t>& candidates, const std::vector<double>& closest, std::vector<double>& pots) const {
        for (std::size_t t0 = 0; t0 < candidates.size(); t0 += 4) {
            const std::size_t n = std::min<std::size_t>(4, candidates.size() - t0);
            double ctr[4][D];
            for (std::size_t t = 0; t < 4; ++t)
                for (int c = 0; c < D; ++c) ctr[t][c] = col(c)[candidates[t0 + std::min(t, n - 1)]];
            double p0 = 0, p1 = 0, p2 = 0, p3 = 0;
            for (std::size_t i = 0; i < m_; ++i) {
                const double w = w_[i], near = closest[i];
                p0 += w * std::min(near, sq_dist(i, ctr[0]));
                p1 += w * std::min(near, sq_dist(i, ctr[1]));
                p2 += w * std::min(near, sq_dist(i, ctr[2]));
                p3 += w * std::min(near, sq_dist(i, ctr[3]));
            }
            const double p[] = {p0, p1, p2, p3};
            for (std::size_t t = 0; t < n; ++t) pots[t0 + t] = p[t];
        }
    }

    // Each cluster's mass and weighted sum of features (labels_), a cluster
    // at a time over its points in point order, as one pass over the points
    // adds them (the same bits), but with the sums in registers, not a chain
    // of stores and loads through the same few addresses.
    void cluster_sums(std::vector<double>& mass_k, std::vector<double>& sum) {
        members_start_.assign(k_ + 1, 0);
        for (std::size_t i = 0; i < m_; ++i) ++members_start_[labels_[i] + 1];
        for (std::size_t k = 0; k < k_; ++k) members_start_[k + 1] += members_start_[k];
        members_.resize(m_);
        members_next_.assign(members_start_.begin(), members_start_.end() - 1);
        for (std::size_t i = 0; i < m_; ++i) members_[members_next_[labels_[i]]++] = static_cast<std::uint32_t>(i);
        for (std::size_t k = 0; k < k_; ++k) {
            double n = 0, s[D] = {};
            for (std::size_t at = members_start_[k]; at < members_start_[k + 1]; ++at) {
                const std::size_t i = members_[at];
                n += w_[i];
                for (int c = 0; c < D; ++c) s[c] += w_[i] * col(c)[i];
            }
            mass_k[k] = n;
            for (int c = 0; c < D; ++c) sum[k * D + static_cast<std::size_t>(c)] = s[c];
        }
    }

    // Greedy k-means++ seeding, then Lloyd iterations; labels_ holds the
    // final assignment. Returns the Lloyd iterations run.
    int kmeans() {
        detail::SplitMix64 rng{p_.seed};
        std::vector<double> centres(k_ * D);
        std::vector<double> cumulative(m_);
        // The running sums of mass, once for all the draws made from it.
        auto accumulate = [&](const std::vector<double>& mass) {
            double s = 0;
            for (std::size_t i = 0; i < m_; ++i) cumulative[i] = (s += mass[i]);
        };
        auto pick = [&](double r) {
            const auto at = std::lower_bound(cumulative.begin(), cumulative.end(), r);
            return std::min<std::size_t>(static_cast<std::size_t>(at - cumulative.begin()), m_ - 1);
        };
        accumulate(w_);
        const std::size_t first = pick(rng.uniform() * total_);
        for (int c = 0; c < D; ++c) centres[static_cast<std::size_t>(c)] = col(c)[first];
        std::vector<double> closest(m_), mass(m_);
        double potential = 0;
        for (std::size_t i = 0; i < m_; ++i) {
            closest[i] = sq_dist(i, centres.data());
            potential += w_[i] * closest[i];
        }
        const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k_)));
        std::vector<std::size_t> candidates(static_cast<std::size_t>(trials));
        std::vector<double> pots(static_cast<std::size_t>(trials));
        for (std::size_t k = 1; k < k_; ++k) {
            for (std::size_t i = 0; i < m_; ++i) mass[i] = w_[i] * closest[i];
            accumulate(mass);
            // Every candidate is drawn from the same mass, so all are known
            // before any potential: the potentials are summed four to a
            // pass, each in point order as one at a time would (the same bits),
            // and the chosen candidate's distances are recomputed after.
            for (std::size_t& c : candidates) c = pick(rng.uniform() * potential);
            trial_potentials(candidates, closest, pots);
            std::size_t chosen = 0;
            double chosen_potential = std::numeric_limits<double>::infinity();
            for (std::size_t t = 0; t < candidates.size(); ++t)
                if (pots[t] < chosen_potential) {
                    chosen_potential = pots[t];
                    chosen = candidates[t];
                }
            for (int c = 0; c < D; ++c) centres[k * D + static_cast<std::size_t>(c)] = col(c)[chosen];
            const double* centre = centres.data() + k * D;
            for (std::size_t i = 0; i < m_; ++i) closest[i] = std::min(closest[i], sq_dist(i, centre));
            potential = chosen_potential;
        }

        // Lloyd. The tolerance is scikit-learn's: relative to the mean variance.
        double mean_var = 0;
        for (int c = 0; c < D; ++c) {
            double s = 0, s2 = 0;
            for (std::size_t i = 0; i < m_; ++i) s += w_[i] * col(c)[i];
            const double mean = s / total_;
            for (std::size_t i = 0; i < m_; ++i) s2 += w_[i] * (col(c)[i] - mean) * (col(c)[i] - mean);
            mean_var += s2 / total_ / D;
        }
        const double tol = p_.kmeans_tol * mean_var;
        labels_.assign(m_, std::numeric_limits<std::uint32_t>::max());
        assign(centres);
        int it = 0;
        while (it < p_.kmeans_max_iter) {
            ++it;
            std::vector<double> sum(k_ * D, 0.0), mass_k(k_, 0.0);
            cluster_sums(mass_k, sum);
            std::vector<double> moved(centres);
            relocate_empty(mass_k, sum, moved);
            double shift = 0;
            for (std::size_t k = 0; k < k_; ++k)
                for (int c = 0; c < D; ++c) {
                    const std::size_t j = k * D + static_cast<std::size_t>(c);
                    if (mass_k[k] > 0) moved[j] = sum[j] / mass_k[k];
                    shift += (moved[j] - centres[j]) * (moved[j] - centres[j]);
                }
            centres.swap(moved);
            // Every pass ends with the assignment to the centres just
            // computed, so labels_ always belong to the final centres.
            if (assign(centres) == 0 || shift <= tol) break;
        }
        return it;
    }

    // A cluster left without points takes the point farthest (weighted) from
    // its centre, as scikit-learn relocates them; each point serves once.
    void relocate_empty(std::vector<double>& mass_k, std::vector<double>& sum, std::vector<double>& centres) {
        std::vector<std::size_t> empty;
        for (std::size_t k = 0; k < k_; ++k)
            if (mass_k[k] <= 0) empty.push_back(k);
        if (empty.empty()) return;
        std::vector<std::size_t> order(m_);
        for (std::size_t i = 0; i < m_; ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return w_[a] * best_[a] > w_[b] * best_[b]; });
        for (std::size_t e = 0; e < empty.size() && e < m_; ++e) {
            const std::size_t i = order[e], k = empty[e], from = labels_[i];
            if (!(best_[i] > 0)) break;  // every point sits on a centre: nothing to move
            for (int c = 0; c < D; ++c) {
                centres[k * D + static_cast<std::size_t>(c)] = col(c)[i];
                sum[from * D + static_cast<std::size_t>(c)] -= w_[i] * col(c)[i];
                sum[k * D + static_cast<std::size_t>(c)] = w_[i] * col(c)[i];
            }
            mass_k[from] -= w_[i];
            mass_k[k] = w_[i];
        }
    }

    // Cholesky of component k's covariance into its precision factor U
    // (upper triangular, U^T C U = I) and log det U.
    void factor(std::size_t k) {
        const double* c = cov_.data() + k * D * D;
        double l[D][D] = {};
        for (int i = 0; i < D; ++i)
            for (int j = 0; j <= i; ++j) {
                double s = c[i * D + j];
                for (int q = 0; q < j; ++q) s -= l[i][q] * l[j][q];
                if (i == j) {
                    if (!(s > 0))
                        throw std::runtime_error("Gaussian mixture: component " + std::to_string(k) +
                                                 " has a covariance that is not positive definite (raise reg_covar)");
                    l[i][i] = std::sqrt(s);
                } else {
                    l[i][j] = s / l[j][j];
                }
            }
        double inv[D][D] = {};  // L^-1, lower triangular
        for (int i = 0; i < D; ++i) {
            inv[i][i] = 1.0 / l[i][i];
            for (int j = 0; j < i; ++j) {
                double s = 0;
                for (int q = j; q < i; ++q) s += l[i][q] * inv[q][j];
                inv[i][j] = -s / l[i][i];
            }
        }
        double* u = chol_.data() + k * D * D;
        double log_det = 0;
        for (int a = 0; a < D; ++a) {
            for (int b = 0; b < D; ++b) u[a * D + b] = inv[b][a];
            log_det += std::log(u[a * D + a]);
        }
        log_det_[k] = log_det;
    }

    void m_step() {
        double sum_nk = 0;
        for (std::size_t k = 0; k < k_; ++k) {
            const double* r = resp_.data() + k * m_;
            double sums[D + 1];
            weighted_sums<D>(xs_.data(), scale_.data(), r, m_, sums);
            const double nk = sums[0] + 10 * std::numeric_limits<double>::epsilon();
            double* mu = mu_.data() + k * D;
            for (int c = 0; c < D; ++c) mu[c] = sums[c + 1] / nk;
            double* cov = cov_.data() + k * D * D;
            weighted_scatter<D>(xs_.data(), scale_.data(), r, m_, mu, cov);
            for (int c = 0; c < D * D; ++c) cov[c] /= nk;
            for (int a = 0; a < D; ++a) cov[a * D + a] += p_.reg_covar;
            pi_[k] = nk;
            sum_nk += nk;
            factor(k);
        }
        for (double& v : pi_) v /= sum_nk;
    }

    // Responsibilities (and labels_ = their argmax if asked); returns the
    // weighted mean log-likelihood. Point i's responsibility mass for
    // component k, w_i r_ki, is resp_[k * m + i] * scale_[i]: the division
    // by the point's sum is folded into one factor instead of a pass over
    // every component.
    double e_step(bool with_labels = false) {
        double* lp = resp_.data();
        top_.assign(m_, -std::numeric_limits<double>::infinity());
        for (std::size_t k = 0; k < k_; ++k) {
            const double base = std::log(pi_[k]) + log_det_[k] - 0.5 * D * kLog2Pi;
            log_density<D>(xs_.data(), m_, mu_.data() + k * D, chol_.data() + k * D * D, base, lp + k * m_, top_.data());
        }
        if (with_labels)  // the first component at the maximum, as numpy's argmax
            for (std::size_t i = 0; i < m_; ++i) {
                std::uint32_t k = 0;
                while (lp[k * m_ + i] != top_[i]) ++k;
                labels_[i] = k;
            }
        scale_.assign(m_, 0.0);
        for (std::size_t k = 0; k < k_; ++k) exp_accumulate(lp + k * m_, top_.data(), m_, scale_.data());
        return log_likelihood_and_scale(w_.data(), top_.data(), scale_.data(), m_) / total_;
    }

    std::size_t m_, k_;
    MixtureParams p_;
    std::vector<double> w_, xs_;
    double total_ = 0;
    std::vector<double> resp_;  // [k * m]: log densities, then responsibilities up to scale_
    std::vector<std::uint32_t> labels_;
    std::vector<double> scale_;  // per point: w / (sum of its exponentials), or w after k-means
    std::vector<double> best_, top_;
    std::vector<std::size_t> members_start_, members_next_;  // cluster_sums' buckets of points by label, and where each fills next
    std::vector<std::uint32_t> members_;
    std::vector<double> mu_, cov_, chol_, pi_, log_det_;
};

void check(int dims, std::span<const double> x, std::span<const double> w) {
    if (dims < 1 || dims > kMixtureMaxDims)
        throw std::invalid_argument("Gaussian mixture: dims must be 1.." + std::to_string(kMixtureMaxDims) + ", got " + std::to_string(dims));
    if (x.size() != w.size() * static_cast<std::size_t>(dims))
        throw std::invalid_argument("Gaussian mixture: " + std::to_string(x.size()) + " features for " + std::to_string(w.size()) +
                                    " points of " + std::to_string(dims) + " dimensions");
    for (std::size_t i = 0; i < w.size(); ++i)
        if (!(w[i] > 0) || !std::isfinite(w[i]))
            throw std::invalid_argument("Gaussian mixture: point " + std::to_string(i) + " has weight " + std::to_string(w[i]) +
                                        " (weights must be positive and finite)");
    for (std::size_t i = 0; i < x.size(); ++i)
        if (!std::isfinite(x[i]))
            throw std::invalid_argument("Gaussian mixture: point " + std::to_string(i / static_cast<std::size_t>(dims)) +
                                        " has a non-finite feature");
}

template <class F>
auto dispatch(int dims, F&& f) {
    switch (dims) {
        case 1: return f.template operator()<1>();
        case 2: return f.template operator()<2>();
        case 3: return f.template operator()<3>();
        default: return f.template operator()<4>();
    }
}

}  // namespace

GaussianMixture fit_gaussian_mixture(int dims, std::span<const double> x, std::span<const double> w, const MixtureParams& p) {
    check(dims, x, w);
    if (p.components < 1 || static_cast<std::size_t>(p.components) > w.size())
        throw std::invalid_argument("Gaussian mixture: " + std::to_string(p.components) + " components for " + std::to_string(w.size()) +
                                    " points (needs 1 <= components <= points)");
    if (p.max_iter < 1 || p.kmeans_max_iter < 1 || !(p.tol >= 0) || !(p.reg_covar >= 0) || !(p.kmeans_tol >= 0))
        throw std::invalid_argument("Gaussian mixture: iterations must be >= 1 and tolerances >= 0");
    return dispatch(dims, [&]<int D>() { return Fitter<D>(x, w, p).run(); });
}

double mean_log_likelihood(const GaussianMixture& g, std::span<const double> x, std::span<const double> w) {
    check(g.dims, x, w);
    const auto k = static_cast<std::size_t>(std::max(g.components, 0)), d = static_cast<std::size_t>(g.dims);
    if (g.components < 1 || g.weights.size() != k || g.means.size() != k * d || g.covariances.size() != k * d * d)
        throw std::invalid_argument("Gaussian mixture: the mixture's weights, means and covariances do not fit its " +
                                    std::to_string(g.components) + " components of " + std::to_string(g.dims) + " dimensions");
    MixtureParams p;
    p.components = g.components;
    return dispatch(g.dims, [&]<int D>() { return Fitter<D>(x, w, p).log_likelihood_of(g); });
}

}  // namespace chromasweep
