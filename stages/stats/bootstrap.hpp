// The bootstrap over resampling units (docs/confidence.md): seeded draws of
// units with replacement, kept as how often each unit is drawn, so that a
// resampled sum is a weighted sum of per-unit aggregates (resample indices,
// not rows); percentile intervals; the two-sided bootstrap p of a paired
// difference.
#pragma once

#include <cstdint>
#include <vector>

namespace chromasweep::stats {

// Resample r of `seed`: how often each of `units` units is drawn (out[u],
// summing to `units`). Each resample has a stream of its own, so any subset
// of resamples is drawn alike on every machine and thread (SplitMix64).
void draw(int units, std::uint64_t seed, int r, std::uint32_t* out);

// out[(r - first) * columns + k] = sum over units u of draw(r)[u] * x[u * columns + k]
// for the resamples r in [first, last). Each sum is taken in unit order, so
// the result does not depend on how resamples are split between threads.
//
// Each sum is the products w * x, each rounded, added in unit order (no
// fused multiply-add), so the bits are the same on every machine and
// path: x all finite takes a blocked path (a product of matrices in
// register tiles, for 16 columns or more), any other x the general one.
// `values`: whether x is all finite, if the caller knows (x read once
// for many calls, not once a call); Unknown: checked here.
enum class Values { Unknown, AllFinite, NotAllFinite };
void resampled_sums(int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out, Values values = Values::Unknown);
Values values_of(const double* x, std::size_t n);
// The general path alone, which skips the units a resample did not draw:
// for any x (NaN, infinities), and to check the blocked one against.
void resampled_sums_general(int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out);
// The blocked path alone at `lanes` doubles a vector (2, 4 or 8: the
// baseline, AVX2, AVX-512), for checks of the builds the CPU at hand does
// not pick; x must be finite. False, and nothing done, if the CPU cannot
// run that width.
bool resampled_sums_blocked(int lanes, int units, std::uint64_t seed, int first, int last, const double* x, int columns, double* out);

struct Interval {
    double lo = 0, hi = 0;
};

// The central `level` interval of a bootstrap distribution: its quantiles
// (1 - level) / 2 and (1 + level) / 2, interpolated linearly between order
// statistics (numpy.quantile's default). NaN values are left out; none left:
// NaN, NaN.
Interval percentile_interval(std::vector<double> values, double level = 0.95);

// Two-sided p of "the difference is 0" from its bootstrap distribution:
// min(1, 2 min(share <= 0, share >= 0)). Every draw exactly 0: 1.
double bootstrap_p(const std::vector<double>& differences);

}  // namespace chromasweep::stats
