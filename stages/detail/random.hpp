// A small, fixed random generator (internal): the same seed gives the same
// numbers on every platform and standard library, which std's distributions
// do not promise. SplitMix64 (Steele, Lea & Flood 2014).
#pragma once

#include <cstdint>

namespace chromasweep::detail {

struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    int below(int n) { return static_cast<int>(uniform() * n); }  // [0, n)
};

}  // namespace chromasweep::detail
