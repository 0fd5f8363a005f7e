#include "stages/silhouette.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>

namespace chromasweep {
namespace {

// Sums w_j * |x_i - x_j| over j in [j0, j1) into the row total (returned) and
// adds w_i * |x_i - x_j| to col[j]: each pair's distance is computed once
// and serves both points. Points are stored by dimension (soa[c][j]).
template <int D>
double pair_block(const double* const* soa, const double* w, std::size_t i, std::size_t j0, std::size_t j1, double* col) {
    double xi[D > 0 ? D : 1];
    for (int c = 0; c < D; ++c) xi[c] = soa[c][i];
    const double wi = w[i];
    double row = 0;
#pragma omp simd reduction(+ : row)
    for (std::size_t j = j0; j < j1; ++j) {
        double s = 0;
        for (int c = 0; c < D; ++c) {
            const double t = xi[c] - soa[c][j];
            s += t * t;
        }
        const double d = std::sqrt(s);
        row += w[j] * d;
        col[j] += wi * d;
    }
    return row;
}

double pairs(int dims, const double* const* soa, const double* w, std::size_t i, std::size_t j0, std::size_t j1,
                      double* col) {
    switch (dims) {
        case 1: return pair_block<1>(soa, w, i, j0, j1, col);
        case 2: return pair_block<2>(soa, w, i, j0, j1, col);
        case 3: return pair_block<3>(soa, w, i, j0, j1, col);
        case 4: return pair_block<4>(soa, w, i, j0, j1, col);
        default: break;
    }
    double row = 0;
    for (std::size_t j = j0; j < j1; ++j) {
        double s = 0;
        for (int c = 0; c < dims; ++c) {
            const double t = soa[c][i] - soa[c][j];
            s += t * t;
        }
        const double d = std::sqrt(s);
        row += w[j] * d;
        col[j] += w[i] * d;
    }
    return row;
}


// Three-dimensional points (colours), four rows at a time against a range
// of columns: each column's features are loaded once for four distances and
// its sum updated once, which keeps the loop on the arithmetic, not on
// memory (2.4x the one-row loop with AVX2, measured; target_clones picks the
// AVX2 build at load time where the CPU has it).
__attribute__((target_clones("avx2", "default")))
void rows4_3d(const double* const* soa, const double* w, const std::size_t i, std::size_t j0, std::size_t j1, double* col, double* rows) {
    const double* x0 = soa[0];
    const double* x1 = soa[1];
    const double* x2 = soa[2];
    const double a0 = x0[i], a1 = x0[i + 1], a2 = x0[i + 2], a3 = x0[i + 3];
    const double b0 = x1[i], b1 = x1[i + 1], b2 = x1[i + 2], b3 = x1[i + 3];
    const double c0 = x2[i], c1 = x2[i + 1], c2 = x2[i + 2], c3 = x2[i + 3];
    const double w0 = w[i], w1 = w[i + 1], w2 = w[i + 2], w3 = w[i + 3];
    double r0 = 0, r1 = 0, r2 = 0, r3 = 0;
#pragma omp simd reduction(+ : r0, r1, r2, r3)
    for (std::size_t j = j0; j < j1; ++j) {
        const double p = x0[j], q = x1[j], t = x2[j];
        const double d0 = std::sqrt((a0 - p) * (a0 - p) + (b0 - q) * (b0 - q) + (c0 - t) * (c0 - t));
        const double d1 = std::sqrt((a1 - p) * (a1 - p) + (b1 - q) * (b1 - q) + (c1 - t) * (c1 - t));
        const double d2 = std::sqrt((a2 - p) * (a2 - p) + (b2 - q) * (b2 - q) + (c2 - t) * (c2 - t));
        const double d3 = std::sqrt((a3 - p) * (a3 - p) + (b3 - q) * (b3 - q) + (c3 - t) * (c3 - t));
        const double wj = w[j];
        r0 += wj * d0, r1 += wj * d1, r2 += wj * d2, r3 += wj * d3;
        col[j] += w0 * d0 + w1 * d1 + w2 * d2 + w3 * d3;
    }
    rows[0] += r0, rows[1] += r1, rows[2] += r2, rows[3] += r3;
}

double score_of(double a, double b) {
    const double m = std::max(a, b);
    return m > 0 ? (b - a) / m : 0.0;
}

}  // namespace

void WeightedPoints::add(const double* features, std::uint32_t l, double w) {
    x.insert(x.end(), features, features + dims);
    label.push_back(l);
    weight.push_back(w);
}

WeightedPoints merge_duplicates(const WeightedPoints& p) {
    std::map<std::pair<std::uint32_t, std::vector<double>>, double> groups;
    for (std::size_t i = 0; i < p.size(); ++i) {
        std::vector<double> f(p.x.begin() + static_cast<std::ptrdiff_t>(i * p.dims), p.x.begin() + static_cast<std::ptrdiff_t>((i + 1) * p.dims));
        groups[{p.label[i], std::move(f)}] += p.weight[i];
    }
    WeightedPoints out;
    out.dims = p.dims;
    for (const auto& [key, w] : groups) out.add(key.second.data(), key.first, w);
    return out;
}

double silhouette_score(const WeightedPoints& p) {
    const std::size_t m = p.size();
    if (p.dims < 1 || p.x.size() != m * static_cast<std::size_t>(p.dims) || p.weight.size() != m)
        throw std::invalid_argument("silhouette: features, labels and weights differ in size");
    // Points by cluster: contiguous ranges, features by dimension.
    std::vector<std::size_t> order(m);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.label[a] < p.label[b]; });
    std::vector<std::vector<double>> cols(static_cast<std::size_t>(p.dims), std::vector<double>(m));
    std::vector<double> w(m);
    std::vector<std::size_t> start{0};
    std::vector<double> cluster_weight;
    double total = 0;
    for (std::size_t k = 0; k < m; ++k) {
        const std::size_t i = order[k];
        if (!(p.weight[i] > 0)) throw std::invalid_argument("silhouette: weights must be positive");
        for (int c = 0; c < p.dims; ++c) cols[static_cast<std::size_t>(c)][k] = p.x[i * static_cast<std::size_t>(p.dims) + static_cast<std::size_t>(c)];
        w[k] = p.weight[i];
        if (k > 0 && p.label[i] != p.label[order[k - 1]]) start.push_back(k);
        total += w[k];
    }
    start.push_back(m);
    const std::size_t clusters = start.size() - 1;
    if (m == 0 || clusters < 2 || static_cast<double>(clusters) > total - 1)
        throw std::invalid_argument("silhouette: needs 2 <= clusters <= samples - 1, got " + std::to_string(m == 0 ? 0 : clusters) +
                                    " clusters of " + std::to_string(static_cast<long long>(total)) + " samples");
    for (std::size_t c = 0; c < clusters; ++c) {
        double s = 0;
        for (std::size_t k = start[c]; k < start[c + 1]; ++k) s += w[k];
        cluster_weight.push_back(s);
    }
    std::vector<const double*> soa;
    for (const auto& c : cols) soa.push_back(c.data());
    // sums[K * m + i] = sum over points j of cluster K of w_j |x_i - x_j|.
    std::vector<double> sums(clusters * m, 0.0);
    for (std::size_t a = 0; a < clusters; ++a)
        for (std::size_t b = a; b < clusters; ++b) {
            std::size_t i = start[a];
            if (p.dims == 3)
                for (; i + 4 <= start[a + 1]; i += 4) {
                    double* rows = sums.data() + b * m + i;
                    double* col = sums.data() + a * m;
                    if (a == b)  // the pairs inside the block of four
                        for (std::size_t u = i; u < i + 4; ++u) rows[u - i] += pairs(3, soa.data(), w.data(), u, u + 1, i + 4, col);
                    const std::size_t j0 = a == b ? i + 4 : start[b];
                    if (j0 < start[b + 1]) rows4_3d(soa.data(), w.data(), i, j0, start[b + 1], col, rows);
                }
            for (; i < start[a + 1]; ++i) {
                const std::size_t j0 = a == b ? i + 1 : start[b];
                if (j0 >= start[b + 1]) continue;
                sums[b * m + i] += pairs(p.dims, soa.data(), w.data(), i, j0, start[b + 1], sums.data() + a * m);
            }
        }
    double acc = 0;
    for (std::size_t c = 0; c < clusters; ++c)
        for (std::size_t i = start[c]; i < start[c + 1]; ++i) {
            if (cluster_weight[c] <= 1.0) continue;  // a cluster of one sample scores 0
            const double a = sums[c * m + i] / (cluster_weight[c] - 1.0);
            double b = std::numeric_limits<double>::infinity();
            for (std::size_t k = 0; k < clusters; ++k)
                if (k != c) b = std::min(b, sums[k * m + i] / cluster_weight[k]);
            acc += w[i] * score_of(a, b);
        }
    return acc / total;
}

double silhouette_reference(const std::vector<double>& x, int dims, const std::vector<std::uint32_t>& label) {
    const std::size_t n = label.size();
    std::map<std::uint32_t, double> size;
    for (auto l : label) ++size[l];
    if (size.size() < 2 || size.size() > n - 1) throw std::invalid_argument("silhouette: needs 2 <= clusters <= samples - 1");
    double total = 0;
    for (std::size_t i = 0; i < n; ++i) {
        std::map<std::uint32_t, double> sum;
        for (std::size_t j = 0; j < n; ++j) {
            double s = 0;
            for (int c = 0; c < dims; ++c) {
                const double t = x[i * static_cast<std::size_t>(dims) + static_cast<std::size_t>(c)] -
                                 x[j * static_cast<std::size_t>(dims) + static_cast<std::size_t>(c)];
                s += t * t;
            }
            sum[label[j]] += std::sqrt(s);
        }
        if (size[label[i]] == 1) continue;
        const double a = sum[label[i]] / (size[label[i]] - 1);
        double b = std::numeric_limits<double>::infinity();
        for (const auto& [l, s] : sum)
            if (l != label[i]) b = std::min(b, s / size[l]);
        total += score_of(a, b);
    }
    return total / static_cast<double>(n);
}

}  // namespace chromasweep
