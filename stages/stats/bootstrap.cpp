#include "stages/stats/bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "stages/detail/clones.hpp"
#include "stages/detail/random.hpp"

namespace chromasweep::stats {
namespace {

// The sums are a product of matrices, times (resamples x units) by x (units
// x columns), each sum taken in unit order as products rounded and then
// added (no fused multiply-add: this file is built with -ffp-contract=off),
// so every path below gives the same bits.
//
// The general path skips the units a resample did not draw: kResampleBlock
// resamples' rows of out (in cache) against each unit's kColumnBlock values.
constexpr int kResampleBlock = 16;
constexpr int kColumnBlock = 512;

void check_range(int units, int first, int last, int columns) {
    if (units < 0 || first > last || columns < 0) throw std::invalid_argument("resampled_sums: bad units, columns or resample range");
}

CHROMASWEEP_CLONES
void add_scaled(double* __restrict out, const double* __restrict x, double w, int n) {
    for (int k = 0; k < n; ++k) out[k] += w * x[k];
}

}  // namespace

void resampled_sums_general(int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out) {
    check_range(units, first, last, columns);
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

namespace {

// The blocked path, for finite x (a unit not drawn adds 0 * x, a zero,
// which changes no sum, as skipping it did): a tile of kTileR resamples x
// kTileV vectors of columns held in registers over a panel of kPanelUnits
// units x kPanelColumns columns, which stays in L2 while every tile of the
// call's resamples runs over it. x is read from memory once a call, not
// once every 16 resamples (the general path is bound by that: 48 GB read
// for the paper sweep's detectability, 2000 resamples of 4752 x 10080).
constexpr int kTileR = 4, kTileV = 4;
constexpr int kPanelUnits = 128, kPanelColumns = 256;

// (The vectors never cross a call: every function taking or giving one is inlined.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
template <class V>
[[gnu::always_inline]] inline V load(const double* p) {
    V v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
template <class V>
[[gnu::always_inline]] inline void store(double* p, V v) {
    std::memcpy(p, &v, sizeof v);
}

// out[r][0, NV lanes) += the sum over u < units of w[u][r] * x[u][...], for r < R.
template <class V, int R, int NV>
[[gnu::always_inline]] inline void tile(const double* __restrict w, const double* __restrict x, int units, std::size_t ldx, double* __restrict out,
                                        std::size_t ldo) {
    constexpr int L = sizeof(V) / sizeof(double);
    V acc[R][NV];
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) acc[r][v] = load<V>(out + static_cast<std::size_t>(r) * ldo + v * L);
    for (int u = 0; u < units; ++u) {
        const double* xu = x + static_cast<std::size_t>(u) * ldx;
        V xv[NV];
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) xv[v] = load<V>(xu + v * L);
#pragma GCC unroll 8
        for (int r = 0; r < R; ++r) {
            const V wr = V{} + w[u * kTileR + r];
#pragma GCC unroll 8
            for (int v = 0; v < NV; ++v) acc[r][v] = acc[r][v] + wr * xv[v];
        }
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) store(out + static_cast<std::size_t>(r) * ldo + v * L, acc[r][v]);
}

// The columns [0, n) of a panel for a tile's R resamples: whole tiles, then
// single vectors, then the last few columns one by one.
template <class V, int R>
[[gnu::always_inline]] inline void panel_row(const double* w, const double* x, int units, std::size_t ldx, int n, double* out, std::size_t ldo) {
    constexpr int L = sizeof(V) / sizeof(double);
    int k = 0;
    for (; k + kTileV * L <= n; k += kTileV * L) tile<V, R, kTileV>(w, x + k, units, ldx, out + k, ldo);
    for (; k + L <= n; k += L) tile<V, R, 1>(w, x + k, units, ldx, out + k, ldo);
    for (; k < n; ++k)
        for (int r = 0; r < R; ++r) {
            double a = out[static_cast<std::size_t>(r) * ldo + static_cast<std::size_t>(k)];
            for (int u = 0; u < units; ++u) a += w[u * kTileR + r] * x[static_cast<std::size_t>(u) * ldx + static_cast<std::size_t>(k)];
            out[static_cast<std::size_t>(r) * ldo + static_cast<std::size_t>(k)] = a;
        }
}

// w: each tile's weights, [tile][unit][kTileR] (the last tile's missing
// resamples zeros, their rows not computed).
template <class V>
[[gnu::always_inline]] inline void blocked(int units, int resamples, const double* w, const double* x, int columns, double* out) {
    const std::size_t cols = static_cast<std::size_t>(columns);
    const int tiles = (resamples + kTileR - 1) / kTileR;
    for (int k0 = 0; k0 < columns; k0 += kPanelColumns) {
        const int n = std::min(columns - k0, kPanelColumns);
        for (int u0 = 0; u0 < units; u0 += kPanelUnits) {
            const int nu = std::min(units - u0, kPanelUnits);
            const double* xp = x + static_cast<std::size_t>(u0) * cols + static_cast<std::size_t>(k0);
            for (int t = 0; t < tiles; ++t) {
                const double* wt = w + (static_cast<std::size_t>(t) * static_cast<std::size_t>(units) + static_cast<std::size_t>(u0)) * kTileR;
                double* o = out + static_cast<std::size_t>(t) * kTileR * cols + static_cast<std::size_t>(k0);
                switch (std::min(kTileR, resamples - t * kTileR)) {
                    case 4: panel_row<V, 4>(wt, xp, nu, cols, n, o, cols); break;
                    case 3: panel_row<V, 3>(wt, xp, nu, cols, n, o, cols); break;
                    case 2: panel_row<V, 2>(wt, xp, nu, cols, n, o, cols); break;
                    default: panel_row<V, 1>(wt, xp, nu, cols, n, o, cols); break;
                }
            }
        }
    }
}

using V2 = double __attribute__((vector_size(16)));
using V4 = double __attribute__((vector_size(32)));
using V8 = double __attribute__((vector_size(64)));

// Built for the CPU at hand, picked at run time (as CHROMASWEEP_CLONES does;
// the vector width differs, so these are three functions, not clones).
__attribute__((target("avx512f"))) void blocked_avx512(int units, int resamples, const double* w, const double* x, int columns, double* out) {
    blocked<V8>(units, resamples, w, x, columns, out);
}
__attribute__((target("avx2"))) void blocked_avx2(int units, int resamples, const double* w, const double* x, int columns, double* out) {
    blocked<V4>(units, resamples, w, x, columns, out);
}
void blocked_baseline(int units, int resamples, const double* w, const double* x, int columns, double* out) {
    blocked<V2>(units, resamples, w, x, columns, out);
}

#pragma GCC diagnostic pop

bool all_finite(const double* x, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(x[i])) return false;
    return true;
}

}  // namespace

void draw(int units, std::uint64_t seed, int r, std::uint32_t* out) {
    std::fill(out, out + units, 0u);
    detail::SplitMix64 stream{seed ^ (0xd1b54a32d192ed03ull * (static_cast<std::uint64_t>(r) + 1))};
    detail::SplitMix64 rng{stream.next()};
    const auto n = static_cast<std::uint64_t>(units);
    for (int i = 0; i < units; ++i) ++out[rng.next() % n];
}

namespace {

// The blocked path at `lanes` doubles a vector (x finite; out zeroed: a
// sum starts at +0.0, which adding zeros never turns into -0.0), a block of
// kBlockResamples resamples at a time: their weights, [tile][unit][kTileR]
// as doubles to broadcast, are 4 kB a unit, whatever the call's resamples.
constexpr int kBlockResamples = 128;

void sums_blocked(int lanes, int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out) {
    const std::size_t n_units = static_cast<std::size_t>(units), cols = static_cast<std::size_t>(columns);
    std::vector<double> w;
    std::vector<std::uint32_t> times(n_units);
    for (int b0 = first; b0 < last; b0 += kBlockResamples) {
        const int b1 = std::min(last, b0 + kBlockResamples), resamples = b1 - b0, tiles = (resamples + kTileR - 1) / kTileR;
        w.assign(static_cast<std::size_t>(tiles) * n_units * kTileR, 0.0);
        for (int r = b0; r < b1; ++r) {
            draw(units, seed, r, times.data());
            const int t = (r - b0) / kTileR, lane = (r - b0) % kTileR;
            double* wt = w.data() + static_cast<std::size_t>(t) * n_units * kTileR;
            for (std::size_t u = 0; u < n_units; ++u) wt[u * kTileR + static_cast<std::size_t>(lane)] = times[u];
        }
        double* o = out + static_cast<std::size_t>(b0 - first) * cols;
        if (lanes == 8) blocked_avx512(units, resamples, w.data(), x, columns, o);
        else if (lanes == 4) blocked_avx2(units, resamples, w.data(), x, columns, o);
        else blocked_baseline(units, resamples, w.data(), x, columns, o);
    }
}

int widest_lanes() { return __builtin_cpu_supports("avx512f") ? 8 : __builtin_cpu_supports("avx2") ? 4 : 2; }

}  // namespace

// Fewer columns than this take the general path: a vector's worth of
// columns is what the tiles are made of (a single column, `chromasweep
// stats bootstrap`, would go one column at a time through the tail).
constexpr int kFewestBlockedColumns = 16;

void resampled_sums(int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out, Values values) {
    check_range(units, first, last, columns);
    const std::size_t cols = static_cast<std::size_t>(columns), n_units = static_cast<std::size_t>(units);
    if (columns < kFewestBlockedColumns || values == Values::NotAllFinite ||
        (values == Values::Unknown && !all_finite(x, n_units * cols)))
        return resampled_sums_general(units, seed, first, last, x, columns, out);
    std::fill(out, out + static_cast<std::size_t>(last - first) * cols, 0.0);
    if (units == 0 || first == last) return;
    sums_blocked(widest_lanes(), units, seed, first, last, x, columns, out);
}

Values values_of(const double* x, std::size_t n) { return all_finite(x, n) ? Values::AllFinite : Values::NotAllFinite; }

bool resampled_sums_blocked(int lanes, int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out) {
    check_range(units, first, last, columns);
    if ((lanes != 2 && lanes != 4 && lanes != 8) || lanes > widest_lanes()) return false;
    std::fill(out, out + static_cast<std::size_t>(last - first) * static_cast<std::size_t>(columns), 0.0);
    if (units > 0 && columns > 0 && first < last) sums_blocked(lanes, units, seed, first, last, x, columns, out);
    return true;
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
