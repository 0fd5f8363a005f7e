// LSD radix sorts for the stages' packed keys (internal).
//
// Conversions and merges sort thousands of (cell, label, count) entries
// packed in 64 bits, hundreds of thousands of times in a sweep; a radix sort
// on just the key bits is 2-3x faster than std::sort there (measured in
// bench_detectability). Stable, so equal keys keep their order.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace chromasweep::detail {

// Sorts by bits [lo, lo + bits) of each value, ascending; the other bits ride along.
template <class T>
void radix_sort_bits(std::vector<T>& v, int lo, int bits) {
    if (v.size() < 256) {
        const T mask = bits >= static_cast<int>(8 * sizeof(T)) ? ~T{0} : ((T{1} << bits) - 1) << lo;
        std::stable_sort(v.begin(), v.end(), [mask](T a, T b) { return (a & mask) < (b & mask); });
        return;
    }
    constexpr int kDigit = 11;
    std::vector<T> tmp(v.size());
    std::vector<std::size_t> count(std::size_t{1} << kDigit);
    for (int shift = lo; shift < lo + bits; shift += kDigit) {
        const int width = std::min(kDigit, lo + bits - shift);
        const T mask = (T{1} << width) - 1;
        std::fill(count.begin(), count.begin() + (std::size_t{1} << width), 0);
        for (T x : v) ++count[(x >> shift) & mask];
        std::size_t sum = 0;
        for (std::size_t i = 0; i < (std::size_t{1} << width); ++i) sum += std::exchange(count[i], sum);
        for (T x : v) tmp[count[(x >> shift) & mask]++] = x;
        v.swap(tmp);
    }
}

}  // namespace chromasweep::detail
