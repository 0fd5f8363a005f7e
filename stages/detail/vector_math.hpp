// Elementary functions in double precision written as plain arithmetic, so
// that loops calling them vectorise (the C library's are calls the compiler
// cannot inline): the EM E-step's log-sum-exp (gaussian_mixture.cpp) and the
// image kernel of the spaces beyond the study (stages/colour/beyond.hpp).
// Each is within a few ulps; tests/stages/test_vector_math.cpp measures them
// against the C library.
#pragma once

#include <bit>
#include <cstdint>
#include <utility>

namespace chromasweep::detail {

// 1/k! for k = 0..13.
constexpr double kInverseFactorial[] = {1.0,
                                        1.0,
                                        1.0 / 2,
                                        1.0 / 6,
                                        1.0 / 24,
                                        1.0 / 120,
                                        1.0 / 720,
                                        1.0 / 5040,
                                        1.0 / 40320,
                                        1.0 / 362880,
                                        1.0 / 3628800,
                                        1.0 / 39916800,
                                        1.0 / 479001600,
                                        1.0 / 6227020800};

// sum of r^k / k! for k = 0..13 by Horner's rule, unrolled at compile time
// (a loop here would stop the caller's loop vectorising).
template <std::size_t... K>
[[gnu::always_inline]] inline double horner(double r, std::index_sequence<K...>) {
    double p = kInverseFactorial[13];
    ((p = p * r + kInverseFactorial[12 - K]), ...);
    return p;
}

// e^x to about an ulp, in arithmetic the compiler vectorises (std::exp is a
// library call it cannot): Cody-Waite reduction by ln 2 (fdlibm's split
// constant), a degree-13 Taylor polynomial on |r| <= ln2/2 (truncation below
// 5e-18) and 2^n written into the exponent bits. x is clamped to [-708, 709]:
// below, e^x < 4e-308, and the EM's terms there sit beside a largest term of
// 1, which they cannot change.
[[gnu::always_inline]] inline double exp_clamped(double x) {
    x = x < -708.0 ? -708.0 : x;
    x = x > 709.0 ? 709.0 : x;
    constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
    const double t = x * 1.4426950408889634 + kRound;
    const double n = t - kRound;
    const double r = (x - n * 6.93147180369123816490e-01) - n * 1.90821492927058770002e-10;
    const double p = horner(r, std::make_index_sequence<13>{});
    // t's low mantissa bits hold n (t and kRound share their exponent).
    const std::int64_t e = std::bit_cast<std::int64_t>(t) - std::bit_cast<std::int64_t>(kRound);
    return p * std::bit_cast<double>((e + 1023) << 52);
}

// ln x for finite, normal x > 0, to about an ulp, vectorisable like
// exp_clamped: x = 2^e m with m in [sqrt(1/2), sqrt(2)), ln m =
// 2 atanh(s) with s = (m - 1)/(m + 1), |s| <= 0.172, by its series to s^21
// (truncation below 1e-18). e is read from the exponent bits as a double
// (2^52 + e + 1023 written into a mantissa), with integer lane operations
// only.
[[gnu::always_inline]] inline double log_positive(double x) {
    const auto bits = std::bit_cast<std::uint64_t>(x);
    double e = std::bit_cast<double>((bits >> 52) | 0x4330000000000000ull) - (4503599627370496.0 + 1023.0);
    double m = std::bit_cast<double>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull);  // [1, 2)
    const bool high = m > 1.4142135623730951;
    m = high ? m * 0.5 : m;
    e = high ? e + 1.0 : e;
    const double s = (m - 1.0) / (m + 1.0), z = s * s;
    double p = 1.0 / 21;
    p = p * z + 1.0 / 19;
    p = p * z + 1.0 / 17;
    p = p * z + 1.0 / 15;
    p = p * z + 1.0 / 13;
    p = p * z + 1.0 / 11;
    p = p * z + 1.0 / 9;
    p = p * z + 1.0 / 7;
    p = p * z + 1.0 / 5;
    p = p * z + 1.0 / 3;
    p = p * z + 1.0;
    return e * 6.93147180369123816490e-01 + (2.0 * s * p + e * 1.90821492927058770002e-10);
}

// x^y for normal x > 0: e^(y ln x). The relative error is a few ulps times
// |y ln x| (below 1e-14 for the kernel's arguments).
[[gnu::always_inline]] inline double pow_positive(double x, double y) { return exp_clamped(y * log_positive(x)); }

}  // namespace chromasweep::detail
