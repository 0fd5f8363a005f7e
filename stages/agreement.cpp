#include "stages/agreement.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

namespace chromasweep {
namespace {

double comb2(double n) { return n * (n - 1) / 2; }

double entropy(const std::vector<double>& sizes, double n) {
    double h = 0;
    for (double s : sizes)
        if (s > 0) h -= s / n * std::log(s / n);
    return h;
}

}  // namespace

Agreement agreement(std::span<const std::uint32_t> truth, std::span<const std::uint32_t> predicted, std::span<const double> weight) {
    if (truth.size() != predicted.size() || truth.size() != weight.size())
        throw std::invalid_argument("agreement: labels and weights differ in length");
    std::map<std::uint32_t, std::size_t> rows, cols;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        if (!(weight[i] >= 0) || !std::isfinite(weight[i])) throw std::invalid_argument("agreement: weights must be finite and >= 0");
        if (weight[i] == 0) continue;
        rows.emplace(truth[i], rows.size());
        cols.emplace(predicted[i], cols.size());
    }
    Agreement out;
    if ((rows.size() == 1 && cols.size() == 1) || rows.empty()) {
        out.ari = out.nmi = 1.0;
        return out;
    }
    std::vector<double> table(rows.size() * cols.size(), 0.0), a(rows.size(), 0.0), b(cols.size(), 0.0);
    double n = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        if (weight[i] == 0) continue;
        const std::size_t r = rows[truth[i]], c = cols[predicted[i]];
        table[r * cols.size() + c] += weight[i];
        a[r] += weight[i];
        b[c] += weight[i];
        n += weight[i];
    }

    // ARI from the pair counts (scikit-learn's pair confusion matrix).
    double sum_cells = 0, sum_a = 0, sum_b = 0;
    for (double v : table) sum_cells += comb2(v);
    for (double v : a) sum_a += comb2(v);
    for (double v : b) sum_b += comb2(v);
    const double pairs = comb2(n);
    const double tp = sum_cells, fp = sum_b - sum_cells, fn = sum_a - sum_cells, tn = pairs - sum_a - sum_b + sum_cells;
    out.ari = (fn == 0 && fp == 0) ? 1.0 : 2.0 * (tp * tn - fn * fp) / ((tp + fn) * (fn + tn) + (tp + fp) * (fp + tn));

    // NMI, arithmetic mean of the entropies.
    double mi = 0;
    for (std::size_t r = 0; r < a.size(); ++r)
        for (std::size_t c = 0; c < b.size(); ++c) {
            const double v = table[r * b.size() + c];
            if (v > 0) mi += v / n * (std::log(v) + std::log(n) - std::log(a[r]) - std::log(b[c]));
        }
    mi = std::max(mi, 0.0);
    const double mean_h = (entropy(a, n) + entropy(b, n)) / 2;
    out.nmi = mi / std::max(mean_h, std::numeric_limits<double>::epsilon());
    return out;
}

}  // namespace chromasweep
