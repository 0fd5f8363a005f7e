#include "stages/silhouette.hpp"

#include "stages/detail/clones.hpp"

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
// and serves both points. Points are stored by dimension (soa[c][j]), as T:
// distances are computed in T and summed in double.
template <int D, class T>
double pair_block(const T* const* soa, const double* w, std::size_t i, std::size_t j0, std::size_t j1, double* col) {
    T xi[D > 0 ? D : 1];
    for (int c = 0; c < D; ++c) xi[c] = soa[c][i];
    const double wi = w[i];
    double row = 0;
#pragma omp simd reduction(+ : row)
    for (std::size_t j = j0; j < j1; ++j) {
        T s = 0;
        for (int c = 0; c < D; ++c) {
            const T t = xi[c] - soa[c][j];
            s += t * t;
        }
        const double d = std::sqrt(s);
        row += w[j] * d;
        col[j] += wi * d;
    }
    return row;
}

template <class T>
double pairs(int dims, const T* const* soa, const double* w, std::size_t i, std::size_t j0, std::size_t j1, double* col) {
    switch (dims) {
        case 1: return pair_block<1>(soa, w, i, j0, j1, col);
        case 2: return pair_block<2>(soa, w, i, j0, j1, col);
        case 3: return pair_block<3>(soa, w, i, j0, j1, col);
        case 4: return pair_block<4>(soa, w, i, j0, j1, col);
        default: break;
    }
    double row = 0;
    for (std::size_t j = j0; j < j1; ++j) {
        T s = 0;
        for (int c = 0; c < dims; ++c) {
            const T t = soa[c][i] - soa[c][j];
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
// AVX-512 or AVX2 build at load time where the CPU has it). In single
// precision the distances take 16 lanes instead of 8 (2.4x, measured).
template <class T>
CHROMASWEEP_CLONES void rows4_3d(const T* const* soa, const double* w, const std::size_t i, std::size_t j0, std::size_t j1, double* col, double* rows) {
    const T* x0 = soa[0];
    const T* x1 = soa[1];
    const T* x2 = soa[2];
    const T a0 = x0[i], a1 = x0[i + 1], a2 = x0[i + 2], a3 = x0[i + 3];
    const T b0 = x1[i], b1 = x1[i + 1], b2 = x1[i + 2], b3 = x1[i + 3];
    const T c0 = x2[i], c1 = x2[i + 1], c2 = x2[i + 2], c3 = x2[i + 3];
    const double w0 = w[i], w1 = w[i + 1], w2 = w[i + 2], w3 = w[i + 3];
    double r0 = 0, r1 = 0, r2 = 0, r3 = 0;
#pragma omp simd reduction(+ : r0, r1, r2, r3)
    for (std::size_t j = j0; j < j1; ++j) {
        const T p = x0[j], q = x1[j], t = x2[j];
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

// into[k] += row[k]: additions only, so every build adds alike.
CHROMASWEEP_CLONES void add_row(double* into, const double* row, std::size_t m) {
#pragma omp simd
    for (std::size_t k = 0; k < m; ++k) into[k] += row[k];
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

namespace {

// The points sorted by their tuple of labels (the first labelling most
// significant), by dimension, with the runs of equal tuples ("segments") and
// sums[s * m + k] = the sum over the points j of segment s of w_j |x_k - x_j|.
// Each pair's distance is computed once (pair-once blocks over segment pairs).
struct SegmentSums {
    std::size_t m = 0;
    std::vector<std::size_t> order;  // sorted position -> input point
    std::vector<double> w;           // weights, sorted
    std::vector<std::size_t> start;  // segment s is [start[s], start[s + 1])
    std::vector<double> sums;
};

template <class T>
SegmentSums segment_sums(int dims, std::span<const double> x, std::span<const double> weight,
                         std::span<const std::span<const std::uint32_t>> labellings) {
    SegmentSums out;
    const std::size_t m = out.m = weight.size();
    if (dims < 1 || x.size() != m * static_cast<std::size_t>(dims))
        throw std::invalid_argument("silhouette: features, labels and weights differ in size");
    for (const auto& l : labellings)
        if (l.size() != m) throw std::invalid_argument("silhouette: features, labels and weights differ in size");
    out.order.resize(m);
    std::iota(out.order.begin(), out.order.end(), 0);
    auto less = [&](std::size_t a, std::size_t b) {
        for (const auto& l : labellings)
            if (l[a] != l[b]) return l[a] < l[b];
        return false;
    };
    std::stable_sort(out.order.begin(), out.order.end(), less);
    const auto d = static_cast<std::size_t>(dims);
    std::vector<std::vector<T>> cols(d, std::vector<T>(m));
    out.w.resize(m);
    out.start = {0};
    for (std::size_t k = 0; k < m; ++k) {
        const std::size_t i = out.order[k];
        if (!(weight[i] > 0)) throw std::invalid_argument("silhouette: weights must be positive");
        for (std::size_t c = 0; c < d; ++c) cols[c][k] = static_cast<T>(x[i * d + c]);
        out.w[k] = weight[i];
        if (k > 0 && less(out.order[k - 1], i)) out.start.push_back(k);
    }
    out.start.push_back(m);
    if (m == 0) out.start = {0};
    const std::size_t segments = out.start.size() - 1;
    const std::vector<std::size_t>& start = out.start;
    std::vector<const T*> soa;
    for (const auto& c : cols) soa.push_back(c.data());
    const double* w = out.w.data();
    out.sums.assign(segments * m, 0.0);
    double* sums = out.sums.data();
    for (std::size_t a = 0; a < segments; ++a)
        for (std::size_t b = a; b < segments; ++b) {
            std::size_t i = start[a];
            if (dims == 3)
                for (; i + 4 <= start[a + 1]; i += 4) {
                    double* rows = sums + b * m + i;
                    double* col = sums + a * m;
                    if (a == b)  // the pairs inside the block of four
                        for (std::size_t u = i; u < i + 4; ++u) rows[u - i] += pairs(3, soa.data(), w, u, u + 1, i + 4, col);
                    const std::size_t j0 = a == b ? i + 4 : start[b];
                    if (j0 < start[b + 1]) rows4_3d(soa.data(), w, i, j0, start[b + 1], col, rows);
                }
            for (; i < start[a + 1]; ++i) {
                const std::size_t j0 = a == b ? i + 1 : start[b];
                if (j0 >= start[b + 1]) continue;
                sums[b * m + i] += pairs(dims, soa.data(), w, i, j0, start[b + 1], sums + a * m);
            }
        }
    return out;
}

// The silhouette of one labelling from the segment sums; NaN when it has
// fewer than 2 clusters or more than samples - 1.
double score_labelling(const SegmentSums& s, std::span<const std::uint32_t> label) {
    const std::size_t m = s.m, segments = s.start.size() - 1;
    // Clusters of this labelling, numbered densely; each segment lies in one.
    std::map<std::uint32_t, std::size_t> index;
    for (std::size_t g = 0; g < segments; ++g) index.emplace(label[s.order[s.start[g]]], 0);
    std::size_t next = 0;
    for (auto& [l, i] : index) i = next++;
    const std::size_t clusters = index.size();
    std::vector<std::size_t> cluster_of(segments);
    std::vector<double> cluster_weight(clusters, 0.0);
    double total = 0;
    for (std::size_t g = 0; g < segments; ++g) {
        cluster_of[g] = index[label[s.order[s.start[g]]]];
        for (std::size_t k = s.start[g]; k < s.start[g + 1]; ++k) cluster_weight[cluster_of[g]] += s.w[k];
    }
    for (double v : cluster_weight) total += v;
    if (m == 0 || clusters < 2 || static_cast<double>(clusters) > total - 1) return std::numeric_limits<double>::quiet_NaN();
    // to[c * m + k]: the sum of point k's distances to cluster c, its
    // segments' sums added in segment order, each a pass along the points
    // (the order a point at a time would add them in: the same bits).
    std::vector<double> to(clusters * m, 0.0);
    for (std::size_t h = 0; h < segments; ++h) add_row(to.data() + cluster_of[h] * m, s.sums.data() + h * m, m);
    double acc = 0;
    for (std::size_t g = 0; g < segments; ++g) {
        const std::size_t own = cluster_of[g];
        if (cluster_weight[own] <= 1.0) continue;  // a cluster of one sample scores 0
        for (std::size_t k = s.start[g]; k < s.start[g + 1]; ++k) {
            const double a = to[own * m + k] / (cluster_weight[own] - 1.0);
            double b = std::numeric_limits<double>::infinity();
            for (std::size_t c = 0; c < clusters; ++c)
                if (c != own) b = std::min(b, to[c * m + k] / cluster_weight[c]);
            acc += s.w[k] * score_of(a, b);
        }
    }
    return acc / total;
}

}  // namespace

double silhouette_score(const WeightedPoints& p) {
    const std::size_t m = p.size();
    if (p.weight.size() != m) throw std::invalid_argument("silhouette: features, labels and weights differ in size");
    for (double v : p.x)
        if (!(std::abs(v) <= 1e150)) throw std::invalid_argument("silhouette: a feature is not finite or too large (at most 1e150 in magnitude: squared distances must not overflow)");
    const std::span<const std::uint32_t> labels[] = {p.label};
    const SegmentSums sums = segment_sums<double>(p.dims, p.x, p.weight, labels);
    const double s = score_labelling(sums, p.label);
    if (std::isnan(s)) {
        double total = 0;
        for (double w : p.weight) total += w;
        throw std::invalid_argument("silhouette: needs 2 <= clusters <= samples - 1, got " + std::to_string(sums.start.size() - 1) +
                                    " clusters of " + std::to_string(static_cast<long long>(total)) + " samples");
    }
    return s;
}

std::vector<double> silhouette_scores(int dims, std::span<const double> x, std::span<const double> weight,
                                      std::span<const std::span<const std::uint32_t>> labellings, DistancePrecision precision) {
    const SegmentSums sums = precision == DistancePrecision::Single ? segment_sums<float>(dims, x, weight, labellings)
                                                                    : segment_sums<double>(dims, x, weight, labellings);
    std::vector<double> out;
    for (const auto& l : labellings) out.push_back(score_labelling(sums, l));
    return out;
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
