// The spaces beyond the study (stages/colour/beyond.hpp): published values,
// the properties each was built for, and the invariant direction recomputed
// from the Planckian locus. The whole-cube test (test_cube.cpp) covers their
// ranges and the kernel; scripts/check_colorjs.py compares them with
// colorjs.io and culori.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "stages/colour/beyond.hpp"
#include "stages/colour/kernel.hpp"
#include "stages/colour/reference.hpp"

namespace chromasweep {
namespace {

Channels ref(Space s, int r, int g, int b, bool normalised = false) {
    return convert_reference(s, static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
                             static_cast<std::uint8_t>(b), {normalised, BlackConvention::Grey});
}

// A pixel given by its linear values directly (beyond 8 bits).
PixelInput linear_pixel(double lr, double lg, double lb) {
    return {0.5, 0.5, 0.5, lr, lg, lb, 1.0, 2.0, 3.0, 255.0};
}

TEST(Beyond, OklabOfTheSrgbPrimariesAsOttossonPublishes) {
    // Ottosson's post (2020) and CSS Color 4's examples, to their 6 digits.
    const Channels red = ref(Space::Oklab, 255, 0, 0), blue = ref(Space::Oklab, 0, 0, 255);
    EXPECT_NEAR(red[0], 0.627955, 1e-6);
    EXPECT_NEAR(red[1], 0.224863, 1e-6);
    EXPECT_NEAR(red[2], 0.125846, 1e-6);
    EXPECT_NEAR(blue[0], 0.452014, 1e-6);
    EXPECT_NEAR(blue[1], -0.032457, 1e-6);
    EXPECT_NEAR(blue[2], -0.311528, 1e-6);
    const Channels white = ref(Space::Oklab, 255, 255, 255);
    EXPECT_NEAR(white[0], 1.0, 1e-8);
    EXPECT_NEAR(white[1], 0.0, 1e-7);
    EXPECT_NEAR(white[2], 0.0, 1e-7);
}

TEST(Beyond, OkLChIsOklabInPolarFormAndGreysHaveNoHue) {
    for (const auto& c : std::vector<std::array<int, 3>>{{255, 0, 0}, {10, 200, 90}, {128, 128, 129}}) {
        const Channels lab = ref(Space::Oklab, c[0], c[1], c[2]), lch = ref(Space::OkLCh, c[0], c[1], c[2]);
        EXPECT_DOUBLE_EQ(lch[0], lab[0]);
        EXPECT_NEAR(lch[1], std::hypot(lab[1], lab[2]), 1e-15);
        EXPECT_NEAR(lch[1] * std::cos(lch[2] * std::numbers::pi / 180.0), lab[1], 1e-12);
        EXPECT_NEAR(lch[1] * std::sin(lch[2] * std::numbers::pi / 180.0), lab[2], 1e-12);
    }
    for (int v : {0, 1, 77, 255}) {
        const Channels g = ref(Space::OkLCh, v, v, v);
        EXPECT_EQ(g[1], 0.0);
        EXPECT_EQ(g[2], 0.0);
        EXPECT_EQ(ref(Space::OkLCh, v, v, v, true)[2], 0.0);
    }
}

TEST(Beyond, Cam16UcsWhiteIsLightness100AndNotNeutralWithoutDiscounting) {
    const beyond::Cam16Environment& e = beyond::cam16_environment();
    EXPECT_NEAR(e.la, 64.0 / std::numbers::pi / 5.0, 1e-12);
    // D = F (1 - e^((-L_A - 42) / 92) / 3.6): 0.8317 at L_A = 4.07.
    EXPECT_NEAR(e.d, 0.8317, 1e-4);
    const Channels white = ref(Space::CAM16UCS, 255, 255, 255);
    EXPECT_NEAR(white[0], 100.0, 1e-9);  // J = 100 at the adopted white, and J' = 1.7 J / (1 + 0.7) too
    // Incomplete adaptation leaves the white a little chromatic (colour.js agrees, check_colorjs.py).
    EXPECT_GT(std::hypot(white[1], white[2]), 1.0);
    EXPECT_LT(std::hypot(white[1], white[2]), 3.0);
    const Channels black = ref(Space::CAM16UCS, 0, 0, 0);
    EXPECT_NEAR(black[0], 0.0, 1e-12);
    EXPECT_EQ(black[1], 0.0);
    EXPECT_EQ(black[2], 0.0);
    // J' grows with luminance along the grey axis.
    double last = -1.0;
    for (int v = 0; v < 256; v += 15) {
        const double j = ref(Space::CAM16UCS, v, v, v)[0];
        EXPECT_GT(j, last) << v;
        last = j;
    }
}

TEST(Beyond, PqPutsSrgbWhiteAt203NitsSignal) {
    // BT.2408: 203 cd/m2 is 58 % of the PQ signal (0.5807).
    const Channels white = ref(Space::ICtCp, 255, 255, 255);
    EXPECT_NEAR(white[0], 0.5807, 5e-5);
    EXPECT_NEAR(white[1], 0.0, 1e-4);  // the XYZ -> BT.2020 matrix's rounding, a few 1e-5
    EXPECT_NEAR(white[2], 0.0, 1e-4);
    // PQ(0) is c1^m2, not 0.
    EXPECT_NEAR(ref(Space::ICtCp, 0, 0, 0)[0], std::pow(beyond::kPqC1, beyond::kPqM2), 1e-18);
    const Channels jz = ref(Space::Jzazbz, 255, 255, 255);
    EXPECT_NEAR(jz[0], 0.2220, 1e-4);  // colour.js: 0.22206
    EXPECT_NEAR(ref(Space::Jzazbz, 0, 0, 0)[0], 0.0, 1e-15);  // d0 cancels PQ(0)
}

TEST(Beyond, IptWhiteIsIntensityOneAndNeutral) {
    const Channels white = ref(Space::IPT, 255, 255, 255);
    EXPECT_NEAR(white[0], 1.0, 1e-4);
    EXPECT_NEAR(white[1], 0.0, 3e-4);
    EXPECT_NEAR(white[2], 0.0, 3e-4);
    EXPECT_EQ(ref(Space::IPT, 0, 0, 0)[0], 0.0);
}

TEST(Beyond, LogChromaIgnoresIntensityAndFloorsZeroChannels) {
    const Channels a = convert_reference(Space::LogChroma, linear_pixel(0.2, 0.1, 0.05), BlackConvention::Grey);
    const Channels b = convert_reference(Space::LogChroma, linear_pixel(0.8, 0.4, 0.2), BlackConvention::Grey);
    EXPECT_NEAR(a[0], std::log(2.0), 1e-15);
    EXPECT_NEAR(a[1], std::log(0.5), 1e-15);
    EXPECT_NEAR(b[0], a[0], 1e-15);
    EXPECT_NEAR(b[1], a[1], 1e-15);
    // Zero channels sit at the floor, half a code value: red is ln(1 / floor).
    const Channels red = ref(Space::LogChroma, 255, 0, 0);
    EXPECT_NEAR(red[0], -std::log(beyond::kLogFloor), 1e-12);
    EXPECT_NEAR(red[1], 0.0, 1e-15);
    EXPECT_EQ(ref(Space::LogChroma, 0, 0, 0)[0], 0.0);
    EXPECT_EQ(ref(Space::LogChroma, 0, 0, 0, true)[0], 0.0);
}

// Kim et al.'s cubic fit of the Planckian locus in CIE xy.
std::array<double, 2> planckian_xy(double t) {
    const double x = t <= 4000 ? -0.2661239e9 / (t * t * t) - 0.2343589e6 / (t * t) + 0.8776956e3 / t + 0.179910
                               : -3.0258469e9 / (t * t * t) + 2.1070379e6 / (t * t) + 0.2226347e3 / t + 0.240390;
    const double y = t <= 2222   ? -1.1063814 * x * x * x - 1.34811020 * x * x + 2.18555832 * x - 0.20219683
                     : t <= 4000 ? -0.9549476 * x * x * x - 1.37418593 * x * x + 2.09137015 * x - 0.16748867
                                 : 3.0817580 * x * x * x - 5.87338670 * x * x + 3.75112997 * x - 0.37001483;
    return {x, y};
}

// Linear sRGB of XYZ (x/y, 1, z/y) through the inverse of the 6-digit matrix (Cramer's rule).
std::array<double, 3> linear_srgb_of(double x, double y) {
    const double X = x / y, Y = 1.0, Z = (1.0 - x - y) / y;
    const auto& m = kRgbToXyz;
    auto det = [](double a, double b, double c, double d, double e, double f, double g, double h, double i) {
        return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    };
    const double d = det(m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]);
    return {det(X, m[0][1], m[0][2], Y, m[1][1], m[1][2], Z, m[2][1], m[2][2]) / d,
            det(m[0][0], X, m[0][2], m[1][0], Y, m[1][2], m[2][0], Z, m[2][2]) / d,
            det(m[0][0], m[0][1], X, m[1][0], m[1][1], Y, m[2][0], m[2][1], Z) / d};
}

TEST(Beyond, InvariantDirectionIsTheNormalOfThePlanckianLocusInLogChroma) {
    std::vector<std::array<double, 2>> pts;
    for (int t = 2500; t <= 10000; t += 100) {
        const auto xy = planckian_xy(t);
        const auto lin = linear_srgb_of(xy[0], xy[1]);
        const Channels chi = convert_reference(Space::LogChroma, linear_pixel(lin[0], lin[1], lin[2]), BlackConvention::Grey);
        pts.push_back({chi[0], chi[1]});
    }
    // The principal axis of the points' 2x2 covariance, in closed form.
    double mx = 0, my = 0;
    for (const auto& p : pts) mx += p[0], my += p[1];
    mx /= pts.size(), my /= pts.size();
    double sxx = 0, syy = 0, sxy = 0;
    for (const auto& p : pts) {
        sxx += (p[0] - mx) * (p[0] - mx), syy += (p[1] - my) * (p[1] - my), sxy += (p[0] - mx) * (p[1] - my);
    }
    const double axis = 0.5 * std::atan2(2.0 * sxy, sxx - syy) * 180.0 / std::numbers::pi;  // the locus's direction
    double normal = axis + 90.0;
    while (normal > 90.0) normal -= 180.0;
    while (normal <= -90.0) normal += 180.0;
    EXPECT_NEAR(normal, beyond::kInvariantAngleDegrees, 1e-9);
    // Along the locus the 2-D point moves 2.3; the invariant moves under a twentieth of that.
    double lo = 1e9, hi = -1e9, along_lo = 1e9, along_hi = -1e9;
    const double c = std::cos(axis * std::numbers::pi / 180.0), s = std::sin(axis * std::numbers::pi / 180.0);
    for (int t = 2500; t <= 10000; t += 100) {
        const auto xy = planckian_xy(t);
        const auto lin = linear_srgb_of(xy[0], xy[1]);
        const double v = convert_reference(Space::LogInv, linear_pixel(lin[0], lin[1], lin[2]), BlackConvention::Grey)[0];
        const std::size_t k = static_cast<std::size_t>((t - 2500) / 100);
        const double along = pts[k][0] * c + pts[k][1] * s;
        lo = std::min(lo, v), hi = std::max(hi, v);
        along_lo = std::min(along_lo, along), along_hi = std::max(along_hi, along);
    }
    EXPECT_GT(along_hi - along_lo, 2.0);
    EXPECT_LT(hi - lo, 0.05 * (along_hi - along_lo));
}

TEST(Beyond, KernelWritesOneFloatPerPixelForTheOneChannelSpace) {
    const std::uint8_t px[] = {255, 0, 0, 10, 20, 30, 0, 0, 0};
    std::vector<float> out(4, -99.0f);
    convert_pixels(Space::LogInv, px, 3, out.data());
    for (int i = 0; i < 3; ++i)
        EXPECT_NEAR(out[i], ref(Space::LogInv, px[3 * i], px[3 * i + 1], px[3 * i + 2])[0], 1e-5);
    EXPECT_EQ(out[3], -99.0f);  // nothing written past n values
}

}  // namespace
}  // namespace chromasweep
