// Branch-free float approximations the compiler can vectorise, for the image
// kernel. Each states its accuracy; tests/stages/colour/test_fastmath.cpp and
// the whole-cube test hold them to it.
#pragma once

#include <bit>
#include <cstdint>
#include <numbers>

namespace chromasweep::fastmath {

inline constexpr float kPi = std::numbers::pi_v<float>;
inline constexpr float kHalfPi = kPi / 2.0f;

inline float select(bool c, float a, float b) { return c ? a : b; }
inline float min(float a, float b) { return a < b ? a : b; }
inline float max(float a, float b) { return a > b ? a : b; }
inline float abs(float a) { return std::bit_cast<float>(std::bit_cast<std::uint32_t>(a) & 0x7fffffffu); }

// Cube root of x >= 0, within 2 ulp: a bit-level first guess (about 3 %
// off), then two Halley steps (cubic convergence: 3e-2 -> 1e-5 -> 1e-15).
// cbrt(0) is exactly 0.
inline float cbrt(float x) {
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
    float y = std::bit_cast<float>(bits / 3u + 0x2a517d3cu);
    for (int i = 0; i < 2; ++i) {
        const float y3 = y * y * y;
        y = y * (y3 + 2.0f * x) / (2.0f * y3 + x);
    }
    return select(x > 0.0f, y, 0.0f);
}

// atan(t) for t in [0, 1]: t * P(t^2), P fitted by scripts/fit_atan_polynomial.py;
// max error 6e-9 rad in exact arithmetic, 7.5e-8 rad evaluated in float.
inline float atan_unit(float t) {
    const float u = t * t;
    float p = 0.002456719162370141f;
    p = p * u - 0.014401339086714399f;
    p = p * u + 0.039781199541931364f;
    p = p * u - 0.07234856165008172f;
    p = p * u + 0.10498946137371963f;
    p = p * u - 0.14161229491878707f;
    p = p * u + 0.19985906877583018f;
    p = p * u - 0.33332597043410866f;
    p = p * u + 0.9999998863892455f;
    return t * p;
}

// atan2(y, x) in (-pi, pi], atan2(0, 0) = 0, within 3.1e-7 rad (measured,
// tests/stages/colour/test_fastmath.cpp): the polynomial plus float rounding
// of the quadrant steps pi/2 - a and pi - a.
inline float atan2(float y, float x) {
    const float ax = abs(x), ay = abs(y);
    const float hi = max(ax, ay), lo = min(ax, ay);
    const float t = select(hi > 0.0f, lo / hi, 0.0f);
    float a = atan_unit(t);
    a = select(ay > ax, kHalfPi - a, a);
    a = select(x < 0.0f, kPi - a, a);
    return select(y < 0.0f, -a, a);
}

}  // namespace chromasweep::fastmath
