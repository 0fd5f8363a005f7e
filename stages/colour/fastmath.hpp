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

// Cube root of x >= 0 within 1.5e-7 relative (measured), with one division:
// a bit-level first guess of x^(-1/3) (3.4 % off at worst,
// scripts/fit_rcbrt_constant.py), one division-free Newton step for the
// reciprocal cube root (3.4e-2 -> 2.3e-3), then one Halley step for the cube
// root itself (cubic: -> 1e-8, then the final rounding). Measured faster than
// two Halley steps (two divisions) and than three Newton steps.
// cbrt(0) is exactly 0.
inline float cbrt(float x) {
    const bool positive = x > 0.0f;
    const float xs = select(positive, x, 1.0f);
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(xs);
    float y = std::bit_cast<float>(0x54a232a0u - bits / 3u);
    {
        const float y3 = y * y * y;
        y = y * (4.0f - xs * y3) * (1.0f / 3.0f);
    }
    float c = xs * y * y;
    {
        // Halley as a correction, c + c (x - c^3) / (2 c^3 + x): the small
        // term's rounding hardly matters, so only the final add rounds.
        const float c3 = c * c * c;
        c = c + c * (xs - c3) / (2.0f * c3 + xs);
    }
    return select(positive, c, 0.0f);
}

// atan(t) for t in [0, 1]: t * P(t^2), the 7-term fit of
// scripts/fit_atan_polynomial.py; max error 2.5e-7 rad in exact arithmetic,
// 3.3e-7 rad evaluated in float (measured). The kernel's budget is 1e-6 of the range:
// 1.6e-6 rad for C1C2C3, 6.3e-6 rad (3.6e-4 degrees) for hues.
inline float atan_unit(float t) {
    const float u = t * t;
    float p = 0.0068117738047342585f;
    p = p * u - 0.03360416764863973f;
    p = p * u + 0.07962362302054879f;
    p = p * u - 0.13233340495591533f;
    p = p * u + 0.19807815671006188f;
    p = p * u - 0.3331736818332066f;
    p = p * u + 0.9999961116780782f;
    return t * p;
}

// atan2(y, x) in (-pi, pi], atan2(0, 0) = 0, within 5e-7 rad (measured,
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
