#include "stages/stats/bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "stages/detail/clones.hpp"
#include "stages/detail/random.hpp"

namespace chromasweep::stats {
namespace {

// Resamples at a time: their rows of the output stay in cache while the
// units' aggregates stream past once.
constexpr int kResampleBlock = 16;
constexpr int kColumnBlock = 512;

CHROMASWEEP_CLONES
void add_scaled(double* __restrict out, const double* __restrict x, double w, int n) {
    for (int k = 0; k < n; ++k) out[k] += w * x[k];
}

}  // namespace

void draw(int units, std::uint64_t seed, int r, std::uint32_t* out) {
    std::fill(out, out + units, 0u);
    detail::SplitMix64 stream{seed ^ (0xd1b54a32d192ed03ull * (static_cast<std::uint64_t>(r) + 1))};
    detail::SplitMix64 rng{stream.next()};
    const auto n = static_cast<std::uint64_t>(units);
    for (int i = 0; i < units; ++i) ++out[rng.next() % n];
}

void resampled_sums(int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out) {
    if (units < 0 || first > last) throw std::invalid_argument("resampled_sums: bad units or resample range");
    const std::size_t cols = static_cast<std::size_t>(columns), n_units = static_cast<std::size_t>(units);
    std::fill(out, out + static_cast<std::size_t>(last - first) * cols, 0.0);
    std::vector<std::uint32_t> times(static_cast<std::size_t>(kResampleBlock) * n_units);
    for (int r0 = first; r0 < last; r0 += kResampleBlock) {
        const int r1 = std::min(last, r0 + kResampleBlock);
        for (int r = r0; r < r1; ++r) draw(units, seed, r, times.data() + static_cast<std::size_t>(r - r0) * n_units);
        for (int k0 = 0; k0 < columns; k0 += kColumnBlock) {
            const int n = std::min(columns, k0 + kColumnBlock) - k0;
            for (std::size_t u = 0; u < n_units; ++u) {
                const double* xu = x + u * cols + static_cast<std::size_t>(k0);
                for (int r = r0; r < r1; ++r) {
                    const std::uint32_t w = times[static_cast<std::size_t>(r - r0) * n_units + u];
                    if (w) add_scaled(out + static_cast<std::size_t>(r - first) * cols + static_cast<std::size_t>(k0), xu, w, n);
                }
            }
        }
    }
}

Interval percentile_interval(std::vector<double> values, double level) {
    values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }), values.end());
    if (values.empty()) return {std::nan(""), std::nan("")};
    // The two order statistics about each quantile, by selection (no sort).
    auto quantile = [&](double q) {
        const double at = q * static_cast<double>(values.size() - 1);
        const auto i = static_cast<std::size_t>(std::floor(at));
        const auto nth = values.begin() + static_cast<std::ptrdiff_t>(i);
        std::nth_element(values.begin(), nth, values.end());
        if (i + 1 >= values.size()) return *nth;
        const double next = *std::min_element(nth + 1, values.end());
        return *nth + (at - static_cast<double>(i)) * (next - *nth);
    };
    const double lo = quantile((1 - level) / 2);
    return {lo, quantile((1 + level) / 2)};
}

double bootstrap_p(const std::vector<double>& differences) {
    std::size_t below = 0, above = 0, n = 0;
    for (double d : differences) {
        if (std::isnan(d)) continue;
        ++n;
        below += d <= 0;
        above += d >= 0;
    }
    if (n == 0) return std::nan("");
    return std::min(1.0, 2.0 * static_cast<double>(std::min(below, above)) / static_cast<double>(n));
}

}  // namespace chromasweep::stats
