// The spaces beyond the study: Oklab, OkLCh, CAM16-UCS, Jzazbz, ICtCp, IPT,
// the log-chromaticity plane and its 1-D illuminant invariant.
//
// Each formula is written once, as a template over a math policy: the
// reference (reference.cpp) instantiates it with the C library's functions,
// the image kernel (detail/kernel_impl.inc) with the vectorisable ones of
// stages/detail/vector_math.hpp. Both evaluate in double: the PQ curves of
// Jzazbz and ICtCp raise a ratio to the power 134 and 79, which turns a float
// rounding of the ratio into 1e-5 of the output, and OkLCh's hue near the
// grey axis is a ratio of differences of nearly equal values.
// The conventions (white, luminance, viewing conditions) are stated where the
// constants are and in docs/colour-spaces.md, "Beyond the study".
// Thread-safety: pure functions and immutable data.
#pragma once

#include <array>
#include <cmath>

#include "stages/colour/space.hpp"

// Inlined into the kernel's loops, which vectorise only if nothing in them is a call.
#define CHROMASWEEP_FORMULA [[gnu::always_inline]] inline

namespace chromasweep::beyond {

using Vec3 = std::array<double, 3>;

CHROMASWEEP_FORMULA Vec3 mul(const double (&m)[3][3], const Vec3& v) {
    return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}

// --- Oklab (Ottosson 2020): defined on linear sRGB directly. ---
inline constexpr double kOklabM1[3][3] = {
    {0.4122214708, 0.5363325363, 0.0514459929},
    {0.2119034982, 0.6806995451, 0.1073969566},
    {0.0883024619, 0.2817188376, 0.6299787005},
};
inline constexpr double kOklabM2[3][3] = {
    {0.2104542553, 0.7936177850, -0.0040720468},
    {1.9779984951, -2.4285922050, 0.4505937099},
    {0.0259040371, 0.7827717662, -0.8086757660},
};

// --- CIE XYZ of linear sRGB: the study's 6-digit matrix (reference.hpp). ---
// CAM16, Jzazbz, ICtCp and IPT start from it, as Lab and Luv do, so a grey
// is the same white to all of them.

// --- CAM16 (Li et al. 2017) and its uniform space CAM16-UCS. ---
// Viewing conditions, colour-science's and colour.js's defaults: the D65
// white of the sRGB matrix scaled to Y_w = 100, adapting luminance
// L_A = 64/pi * 0.2 cd/m2 (an sRGB display's 64 lux, grey world), background
// Y_b = 20, average surround (F = 1, c = 0.69, N_c = 1), discounting off
// (the degree of adaptation D from L_A).
struct Cam16Environment {
    double la, yb, f, c, nc;
    double d;           // degree of adaptation
    Vec3 d_rgb;         // D Y_w / RGB_w + 1 - D
    double fl, fl4;     // luminance-level adaptation F_L and F_L^(1/4)
    double n, z, nbb;   // Y_b / Y_w, 1.48 + sqrt(n), 0.725 n^-0.2 (= N_cb)
    double aw;          // the white's achromatic response
    double cz;          // c z, the exponent of J
    double chroma_k;    // (1.64 - 0.29^n)^0.73
};
const Cam16Environment& cam16_environment();

inline constexpr double kCam16M[3][3] = {
    {0.401288, 0.650173, -0.051461},
    {-0.250268, 1.204414, 0.045854},
    {-0.002079, 0.048952, 0.953127},
};

// --- PQ (SMPTE ST 2084), on absolute luminance / 10000 cd/m2. ---
// sRGB's white (Y = 1) is put at 203 cd/m2, BT.2408's reference white, as
// colour.js does for Jzazbz and ICtCp.
inline constexpr double kSdrWhiteNits = 203.0;
inline constexpr double kPqM1 = 2610.0 / 16384.0;
inline constexpr double kPqM2 = 2523.0 / 4096.0 * 128.0;
inline constexpr double kPqC1 = 3424.0 / 4096.0;
inline constexpr double kPqC2 = 2413.0 / 4096.0 * 32.0;
inline constexpr double kPqC3 = 2392.0 / 4096.0 * 32.0;

// --- Jzazbz (Safdar et al. 2017). ---
inline constexpr double kJzB = 1.15, kJzG = 0.66;
inline constexpr double kJzP = 1.7 * 2523.0 / 32.0;  // its PQ's exponent m2
inline constexpr double kJzD = -0.56;
inline constexpr double kJzD0 = 1.6295499532821566e-11;
inline constexpr double kJzLms[3][3] = {
    {0.41478972, 0.579999, 0.0146480},
    {-0.2015100, 1.120649, 0.0531008},
    {-0.0166008, 0.264800, 0.6684799},
};
inline constexpr double kJzIab[3][3] = {
    {0.5, 0.5, 0.0},
    {3.524000, -4.066708, 0.542708},
    {0.199076, 1.096799, -1.295875},
};

// --- ICtCp (ITU-R BT.2100), from linear BT.2020 RGB. ---
inline constexpr double kXyzToBt2020[3][3] = {
    {1.7166511880, -0.3556707838, -0.2533662814},
    {-0.6666843518, 1.6164812366, 0.0157685458},
    {0.0176398574, -0.0427706133, 0.9421031212},
};
inline constexpr double kIctcpLms[3][3] = {
    {1688.0 / 4096, 2146.0 / 4096, 262.0 / 4096},
    {683.0 / 4096, 2951.0 / 4096, 462.0 / 4096},
    {99.0 / 4096, 309.0 / 4096, 3688.0 / 4096},
};
inline constexpr double kIctcpOut[3][3] = {
    {0.5, 0.5, 0.0},
    {6610.0 / 4096, -13613.0 / 4096, 7003.0 / 4096},
    {17933.0 / 4096, -17390.0 / 4096, -543.0 / 4096},
};

// --- IPT (Ebner & Fairchild 1998), XYZ D65 with Y in [0, 1]. ---
inline constexpr double kIptLms[3][3] = {
    {0.4002, 0.7075, -0.0807},
    {-0.2280, 1.1500, 0.0612},
    {0.0, 0.0, 0.9184},
};
inline constexpr double kIptOut[3][3] = {
    {0.4000, 0.4000, 0.2000},
    {4.4550, -4.8510, 0.3960},
    {0.8056, 0.3572, -1.1628},
};
inline constexpr double kIptExponent = 0.43;

// --- Log-chromaticity (Finlayson et al.) on linear sRGB. ---
// A zero channel has no logarithm: it is floored at half the smallest
// non-zero linear value, srgb_to_linear(0.5 / 255), as if half a code value.
inline constexpr double kLogFloor = 0.5 / 255.0 / 12.92;
// The 1-D invariant: the log-chromaticity point (ln R/G, ln B/G) projected on
// the unit vector across the line along which Planckian light moves it. For
// sRGB's primaries and the Planckian locus from 2500 K to 10000 K (Kim et
// al.'s cubic fit of the locus, every 100 K, through the inverse of the
// 6-digit matrix), the locus's principal direction is at 119.80 degrees; its
// normal, 29.80 degrees, is this vector. scripts/invariant_direction.py and
// tests/stages/colour/test_beyond.cpp recompute it.
inline constexpr double kInvariantAngleDegrees = 29.80319581927645;
inline const double kInvariantCos = std::cos(kInvariantAngleDegrees * (3.14159265358979323846 / 180.0));
inline const double kInvariantSin = std::sin(kInvariantAngleDegrees * (3.14159265358979323846 / 180.0));

// The formulas, over a math policy M with static cbrt, pow (x > 0), log
// (x > 0), sqrt, atan2_degrees ([0, 360)). Where an argument can be 0 the
// formula selects 0 itself, and hands M a safe 1 there: M is never asked for
// pow(0, y), even on a lane whose value is thrown away (the kernel evaluates
// both sides of a select).
template <class M>
CHROMASWEEP_FORMULA Vec3 oklab(const Vec3& lin) {
    const Vec3 lms = mul(kOklabM1, lin);
    const Vec3 root{M::cbrt(lms[0]), M::cbrt(lms[1]), M::cbrt(lms[2])};
    return mul(kOklabM2, root);
}

// Oklab's a, b to chroma and hue; `grey` (R = G = B, exactly, as integers)
// has chroma 0 and hue 0, where the matrices leave a, b a rounding away from 0.
template <class M>
CHROMASWEEP_FORMULA Vec3 oklch(const Vec3& lin, bool grey) {
    const Vec3 lab = oklab<M>(lin);
    const double c = M::sqrt(lab[1] * lab[1] + lab[2] * lab[2]), h = M::atan2_degrees(lab[2], lab[1]);
    return {lab[0], grey ? 0.0 : c, grey ? 0.0 : h};
}

// The post-adaptation compression of a cone response (positive for sRGB's cube).
template <class M>
CHROMASWEEP_FORMULA double cam16_compress(double x, double fl) {
    const double v = fl * x / 100.0;
    const double t = v > 0.0 ? M::pow(v > 0.0 ? v : 1.0, 0.42) : 0.0;
    return 400.0 * t / (t + 27.13) + 0.1;
}

template <class M>
CHROMASWEEP_FORMULA Vec3 cam16_ucs(const Vec3& xyz01, const Cam16Environment& e) {
    const Vec3 rgb = mul(kCam16M, Vec3{100.0 * xyz01[0], 100.0 * xyz01[1], 100.0 * xyz01[2]});
    const double ra = cam16_compress<M>(e.d_rgb[0] * rgb[0], e.fl);
    const double ga = cam16_compress<M>(e.d_rgb[1] * rgb[1], e.fl);
    const double ba = cam16_compress<M>(e.d_rgb[2] * rgb[2], e.fl);
    const double a = ra - 12.0 * ga / 11.0 + ba / 11.0;
    const double b = (ra + ga - 2.0 * ba) / 9.0;
    const double r = M::sqrt(a * a + b * b);
    const double ach = (2.0 * ra + ga + ba / 20.0 - 0.305) * e.nbb;
    const double ratio = ach / e.aw;
    const double j = ratio > 0.0 ? 100.0 * M::pow(ratio > 0.0 ? ratio : 1.0, e.cz) : 0.0;
    // e_t = (cos(h + 2) + 3.8) / 4, h in radians: cos(h + 2) = (a cos 2 - b sin 2) / r.
    constexpr double kCos2 = -0.41614683654714241, kSin2 = 0.90929742682568170;
    const double cos_h2 = r > 0.0 ? (a * kCos2 - b * kSin2) / (r > 0.0 ? r : 1.0) : kCos2;
    const double et = 0.25 * (cos_h2 + 3.8);
    const double t = 50000.0 / 13.0 * e.nc * e.nbb * et * r / (ra + ga + 21.0 / 20.0 * ba);
    const double c = t > 0.0 ? M::pow(t > 0.0 ? t : 1.0, 0.9) * M::sqrt(j / 100.0) * e.chroma_k : 0.0;
    const double mm = c * e.fl4;
    const double jp = 1.7 * j / (1.0 + 0.007 * j);
    const double mp = M::log(1.0 + 0.0228 * mm) / 0.0228;
    const double scale = r > 0.0 ? mp / r : 0.0;
    return {jp, scale * a, scale * b};
}

// PQ of a relative luminance-like value v (sRGB white's Y = 1), with the
// exponent m2 given (BT.2100's, or Jzazbz's 134.03).
template <class M>
CHROMASWEEP_FORMULA double pq(double v, double m2) {
    const double y = v * (kSdrWhiteNits / 10000.0);
    const double t = y > 0.0 ? M::pow(y > 0.0 ? y : 1.0, kPqM1) : 0.0;
    return M::pow((kPqC1 + kPqC2 * t) / (1.0 + kPqC3 * t), m2);
}

template <class M>
CHROMASWEEP_FORMULA Vec3 jzazbz(const Vec3& xyz01) {
    const double x = kJzB * xyz01[0] - (kJzB - 1.0) * xyz01[2];
    const double y = kJzG * xyz01[1] - (kJzG - 1.0) * xyz01[0];
    const Vec3 lms = mul(kJzLms, {x, y, xyz01[2]});
    const Vec3 p{pq<M>(lms[0], kJzP), pq<M>(lms[1], kJzP), pq<M>(lms[2], kJzP)};
    const Vec3 iab = mul(kJzIab, p);
    const double jz = (1.0 + kJzD) * iab[0] / (1.0 + kJzD * iab[0]) - kJzD0;
    return {jz, iab[1], iab[2]};
}

template <class M>
CHROMASWEEP_FORMULA Vec3 ictcp(const Vec3& xyz01) {
    const Vec3 lms = mul(kIctcpLms, mul(kXyzToBt2020, xyz01));
    return mul(kIctcpOut, {pq<M>(lms[0], kPqM2), pq<M>(lms[1], kPqM2), pq<M>(lms[2], kPqM2)});
}

template <class M>
CHROMASWEEP_FORMULA double signed_power(double x, double p) {
    const double ax = x < 0.0 ? -x : x;
    const double m = ax > 0.0 ? M::pow(ax > 0.0 ? ax : 1.0, p) : 0.0;
    return x < 0.0 ? -m : m;
}

template <class M>
CHROMASWEEP_FORMULA Vec3 ipt(const Vec3& xyz01) {
    const Vec3 lms = mul(kIptLms, xyz01);
    return mul(kIptOut, {signed_power<M>(lms[0], kIptExponent), signed_power<M>(lms[1], kIptExponent),
                         signed_power<M>(lms[2], kIptExponent)});
}

template <class M>
CHROMASWEEP_FORMULA Vec3 log_chroma(const Vec3& lin) {
    const auto floored = [](double v) { return v > kLogFloor ? v : kLogFloor; };
    const double lg = M::log(floored(lin[1]));
    return {M::log(floored(lin[0])) - lg, M::log(floored(lin[2])) - lg, 0.0};
}

template <class M>
CHROMASWEEP_FORMULA Vec3 log_invariant(const Vec3& lin) {
    const Vec3 chi = log_chroma<M>(lin);
    return {chi[0] * kInvariantCos + chi[1] * kInvariantSin, 0.0, 0.0};
}

}  // namespace chromasweep::beyond
