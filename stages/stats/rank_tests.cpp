#include "stages/stats/rank_tests.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace chromasweep::stats {
namespace {

constexpr int kExactUpTo = 50;

// P(W+ <= w) under the null for n differences: subsets of {1..n} by their
// sum, counted exactly (at most C(50, 25) < 2^53 each) then scaled by 2^-n.
std::vector<double> null_counts(int n) {
    std::vector<double> c(static_cast<std::size_t>(n * (n + 1) / 2 + 1), 0.0);
    c[0] = 1;
    int top = 0;
    for (int k = 1; k <= n; ++k) {
        top += k;
        for (int s = top; s >= k; --s) c[static_cast<std::size_t>(s)] += c[static_cast<std::size_t>(s - k)];
    }
    return c;
}

}  // namespace

Wilcoxon wilcoxon(const std::vector<double>& differences) {
    std::vector<double> d;
    bool had_zeros = false;  // NaN values are left out, not counted as zeros
    for (double v : differences) {
        if (v == 0) had_zeros = true;
        else if (!std::isnan(v)) d.push_back(v);
    }
    Wilcoxon out;
    out.n = static_cast<int>(d.size());
    if (d.empty()) return out;
    // Ranks of |d|, ties averaged.
    std::vector<std::size_t> order(d.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
    std::vector<double> rank(d.size());
    double tie_term = 0;  // sum over tie groups of t (t^2 - 1)
    bool ties = false;
    for (std::size_t i = 0; i < order.size();) {
        std::size_t j = i;
        while (j + 1 < order.size() && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
        const double r = 0.5 * static_cast<double>(i + j) + 1;
        for (std::size_t k = i; k <= j; ++k) rank[order[k]] = r;
        const double t = static_cast<double>(j - i + 1);
        if (t > 1) ties = true, tie_term += t * (t * t - 1);
        i = j + 1;
    }
    double plus = 0, minus = 0;
    for (std::size_t i = 0; i < d.size(); ++i) (d[i] > 0 ? plus : minus) += rank[i];
    out.statistic = std::min(plus, minus);
    const double n = static_cast<double>(out.n);
    if (out.n <= kExactUpTo && !had_zeros && !ties) {
        out.exact = true;
        const std::vector<double> c = null_counts(out.n);
        const auto w = static_cast<std::size_t>(plus);
        if (w == (c.size() - 1) / 2) {  // the centre (floor), as SciPy
            out.p = 1;
            return out;
        }
        double less = 0, greater = 0;
        for (std::size_t s = 0; s < c.size(); ++s) (s <= w ? less : greater) += c[s];
        greater += c[w];  // P(W+ >= w) includes w itself
        out.p = std::min(1.0, 2 * std::min(less, greater) * std::ldexp(1.0, -out.n));
        return out;
    }
    const double mean = n * (n + 1) / 4;
    const double sd = std::sqrt((n * (n + 1) * (2 * n + 1) - 0.5 * tie_term) / 24);
    if (sd == 0) return out;
    const double z = (out.statistic - mean) / sd;
    out.p = std::min(1.0, std::erfc(std::abs(z) / std::sqrt(2.0)));
    return out;
}

std::vector<double> holm(const std::vector<double>& p) {
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (!std::isnan(p[i])) order.push_back(i);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
    std::vector<double> out(p.size(), std::nan(""));
    const double m = static_cast<double>(order.size());
    double running = 0;
    for (std::size_t k = 0; k < order.size(); ++k) {
        running = std::max(running, std::min(1.0, (m - static_cast<double>(k)) * p[order[k]]));
        out[order[k]] = running;
    }
    return out;
}

}  // namespace chromasweep::stats
