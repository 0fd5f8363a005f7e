// The reference formulas against values worked out by hand from
// COLOUR_SPACES.md (black, white, greys, primaries and a few others), and the
// degeneracies and invariances it lists.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "stages/colour/reference.hpp"

namespace chromasweep {
namespace {

constexpr double kPi = std::numbers::pi;
const double kS2 = std::sqrt(2.0), kS3 = std::sqrt(3.0), kS6 = std::sqrt(6.0);
const double kLinGrey128 = std::pow((128.0 / 255.0 + 0.055) / 1.055, 2.4);  // 0.2158605

void expect_channels(Space s, int r, int g, int b, Channels want, double tol = 1e-9,
                     ConvertOptions opt = {}) {
    const Channels got = convert_reference(s, static_cast<std::uint8_t>(r),
                                           static_cast<std::uint8_t>(g),
                                           static_cast<std::uint8_t>(b), opt);
    for (int c = 0; c < channel_count(s); ++c)
        EXPECT_NEAR(got[c], want[c], tol)
            << display_name(s, opt.normalised) << " of (" << r << "," << g << "," << b
            << ") channel " << info(s).channel_names[c];
}

TEST(Reference, SrgbLinearisationHasBothSegments) {
    EXPECT_DOUBLE_EQ(srgb_to_linear(0.0), 0.0);
    EXPECT_DOUBLE_EQ(srgb_to_linear(1.0), 1.0);
    EXPECT_DOUBLE_EQ(srgb_to_linear(0.04), 0.04 / 12.92);
    EXPECT_NEAR(srgb_to_linear(0.5), 0.21404114, 1e-8);
}

TEST(Reference, RgbAndCmyArePlainAndMirrored) {
    expect_channels(Space::RGB, 255, 128, 0, {1.0, 128.0 / 255.0, 0.0});
    expect_channels(Space::CMY, 255, 128, 0, {0.0, 127.0 / 255.0, 1.0});
}

TEST(Reference, XyzOfWhiteIsD65AndOfGreyScalesLinearly) {
    expect_channels(Space::XYZ, 255, 255, 255, {0.950456, 1.0, 1.088754});
    expect_channels(Space::XYZ, 255, 0, 0, {0.412453, 0.212671, 0.019334});
    expect_channels(Space::XYZ, 128, 128, 128,
                    {0.950456 * kLinGrey128, kLinGrey128, 1.088754 * kLinGrey128});
}

TEST(Reference, OhtaI1I2I3OfPrimaries) {
    expect_channels(Space::I1I2I3, 0, 0, 255, {1.0 / 3.0, -0.5, -0.25});
    expect_channels(Space::I1I2I3, 0, 255, 0, {1.0 / 3.0, 0.0, 0.5});
    expect_channels(Space::I1I2I3, 255, 255, 255, {1.0, 0.0, 0.0});
}

TEST(Reference, HsiHueIsPolar) {
    expect_channels(Space::HSI, 255, 0, 0, {0.0, 1.0, 1.0 / 3.0});
    expect_channels(Space::HSI, 0, 255, 0, {120.0, 1.0, 1.0 / 3.0});
    expect_channels(Space::HSI, 0, 0, 255, {240.0, 1.0, 1.0 / 3.0});
    // Yellow: polar hue atan2(sqrt3/2, 1/2) = 60 degrees; S = 1 - 0/(2/3).
    expect_channels(Space::HSI, 255, 255, 0, {60.0, 1.0, 2.0 / 3.0});
    expect_channels(Space::HSI, 128, 128, 128, {0.0, 0.0, 128.0 / 255.0});
    // (255, 64, 0): polar hue atan2(sqrt3/2 g, 1 - g/2) = 13.96 degrees, not
    // HSV's hexagonal 60 g = 15.06.
    const double g = 64.0 / 255.0;
    const double h = std::atan2(kS3 / 2.0 * g, 1.0 - g / 2.0) * 180.0 / kPi;
    expect_channels(Space::HSI, 255, 64, 0, {h, 1.0, (1.0 + g) / 3.0});
    EXPECT_NEAR(h, 13.96, 0.01);
    EXPECT_NEAR(convert_reference(Space::HSV, 255, 64, 0)[0], 15.06, 0.01);
}

TEST(Reference, YiqOfRedAndWhite) {
    expect_channels(Space::YIQ, 255, 0, 0, {0.299, 0.59590059, 0.21153661});
    expect_channels(Space::YIQ, 255, 255, 255, {1.0, 0.0, 0.0}, 1e-7);
}

TEST(Reference, LabOfPrimariesMatchesPublishedValues) {
    // Published sRGB/D65 values (0.01 tolerance: white point and matrix digits differ).
    expect_channels(Space::Lab, 255, 0, 0, {53.24, 80.09, 67.20}, 0.01);
    expect_channels(Space::Lab, 0, 255, 0, {87.73, -86.18, 83.18}, 0.01);
    expect_channels(Space::Lab, 0, 0, 255, {32.30, 79.19, -107.86}, 0.01);
    expect_channels(Space::Lab, 255, 255, 255, {100.0, 0.0, 0.0}, 1e-9);
    expect_channels(Space::Lab, 0, 0, 0, {0.0, 0.0, 0.0});
    expect_channels(Space::Lab, 128, 128, 128, {116.0 * std::cbrt(kLinGrey128) - 16.0, 0.0, 0.0});
}

TEST(Reference, LabUsesTheLinearSegmentNearBlack) {
    // (1,1,1): Y = 1/255/12.92, below 0.008856, so L = 903.3 Y.
    const double y = 1.0 / 255.0 / 12.92;
    expect_channels(Space::Lab, 1, 1, 1, {116.0 * 7.787 * y, 0.0, 0.0}, 1e-9);
}

TEST(Reference, LuvOfPrimariesMatchesPublishedValues) {
    expect_channels(Space::Luv, 255, 0, 0, {53.24, 175.01, 37.76}, 0.01);
    expect_channels(Space::Luv, 0, 0, 255, {32.30, -9.40, -130.34}, 0.01);
    expect_channels(Space::Luv, 255, 255, 255, {100.0, 0.0, 0.0}, 1e-9);
    expect_channels(Space::Luv, 0, 0, 0, {0.0, 0.0, 0.0});
}

TEST(Reference, YCrCbIsFullRangeWithHalfOffsets) {
    expect_channels(Space::YCrCb, 255, 255, 255, {1.0, 0.5, 0.5}, 1e-9);
    expect_channels(Space::YCrCb, 255, 0, 0, {0.299, 0.713 * 0.701 + 0.5, 0.564 * -0.299 + 0.5});
    expect_channels(Space::YCrCb, 0, 0, 0, {0.0, 0.5, 0.5});
}

TEST(Reference, RgIsChromaticity) {
    expect_channels(Space::rg, 100, 50, 50, {0.5, 0.25, 0.0});
    expect_channels(Space::rg, 7, 7, 7, {1.0 / 3.0, 1.0 / 3.0, 0.0});
}

TEST(Reference, HsvHueIsHexagonal) {
    expect_channels(Space::HSV, 255, 0, 0, {0.0, 1.0, 1.0});
    expect_channels(Space::HSV, 0, 255, 0, {120.0, 1.0, 1.0});
    expect_channels(Space::HSV, 0, 0, 255, {240.0, 1.0, 1.0});
    expect_channels(Space::HSV, 255, 0, 255, {300.0, 1.0, 1.0});
    expect_channels(Space::HSV, 255, 128, 0, {60.0 * 128.0 / 255.0, 1.0, 1.0});
    expect_channels(Space::HSV, 128, 128, 128, {0.0, 0.0, 128.0 / 255.0});
    expect_channels(Space::HSV, 0, 0, 0, {0.0, 0.0, 0.0});
    expect_channels(Space::HSV, 100, 50, 50, {0.0, 0.5, 100.0 / 255.0});
}

TEST(Reference, HslSaturationUsesBothBranches) {
    expect_channels(Space::HSL, 255, 0, 0, {0.0, 1.0, 0.5});
    expect_channels(Space::HSL, 255, 255, 255, {0.0, 0.0, 1.0});
    // (102, 0, 0): L = 0.2 <= 0.5, S = C / 2L = 0.4 / 0.4.
    expect_channels(Space::HSL, 102, 0, 0, {0.0, 1.0, 51.0 / 255.0});
    // (255, 204, 204): L = 0.9, C = 0.2, S = 0.2 / 0.2 = 1.
    expect_channels(Space::HSL, 255, 204, 204, {0.0, 1.0, (1.0 + 0.8) / 2.0}, 1e-9);
    // (200, 100, 100): L = 150/255 > 0.5, S = (100/255) / (2 - 300/255).
    expect_channels(Space::HSL, 200, 100, 100,
                    {0.0, (100.0 / 255.0) / (2.0 - 300.0 / 255.0), 150.0 / 255.0});
}

TEST(Reference, C1C2C3IsPhotometricAngles) {
    expect_channels(Space::C1C2C3, 255, 0, 0, {kPi / 2.0, 0.0, 0.0});
    expect_channels(Space::C1C2C3, 90, 90, 90, {kPi / 4.0, kPi / 4.0, kPi / 4.0});
    expect_channels(Space::C1C2C3, 200, 100, 50,
                    {std::atan2(200.0, 100.0), std::atan2(100.0, 200.0), std::atan2(50.0, 200.0)});
}

TEST(Reference, OpponentFamily) {
    expect_channels(Space::Opp, 255, 0, 0, {1.0 / kS2, 1.0 / kS6, 1.0 / kS3});
    expect_channels(Space::Opp, 0, 0, 255, {0.0, -2.0 / kS6, 1.0 / kS3});
    expect_channels(Space::Copp, 255, 0, 0, {1.0 / kS2, 1.0 / kS6, 0.0});
    // Nopp = (O1/O3, O2/O3): red gives (sqrt(3/2), 1/sqrt2).
    expect_channels(Space::Nopp, 255, 0, 0, {std::sqrt(1.5), 1.0 / kS2, 0.0});
    expect_channels(Space::Nopp, 0, 0, 255, {0.0, -kS2, 0.0});
}

TEST(Reference, XyzChromaticitiesOfRedAndWhite) {
    const double sum = 0.412453 + 0.212671 + 0.019334;
    expect_channels(Space::xyz, 255, 0, 0, {0.412453 / sum, 0.212671 / sum, 0.019334 / sum});
    const double w = 0.950456 + 1.0 + 1.088754;
    expect_channels(Space::xyz, 255, 255, 255, {0.950456 / w, 1.0 / w, 1.088754 / w});
    expect_channels(Space::xyY, 255, 255, 255, {0.950456 / w, 1.0 / w, 1.0});
    expect_channels(Space::xyY, 255, 255, 255, {0.3127, 0.3290, 1.0}, 1e-4);
}

TEST(Reference, YesOfGreen) { expect_channels(Space::YES, 0, 255, 0, {0.684, -0.5, 0.25}); }

TEST(Reference, YuvIsAnalogWithoutOffsets) {
    expect_channels(Space::YUV, 0, 0, 255, {0.114, 0.436, 0.615 / 0.701 * -0.114});
    expect_channels(Space::YUV, 255, 0, 0, {0.299, 0.436 / 0.886 * -0.299, 0.615});
    expect_channels(Space::YUV, 255, 255, 255, {1.0, 0.0, 0.0}, 1e-9);
}

TEST(Reference, UvwOfWhiteBlackAndRed) {
    expect_channels(Space::UVW, 255, 255, 255, {0.0, 0.0, 25.0 * std::cbrt(100.0) - 17.0});
    expect_channels(Space::UVW, 0, 0, 0, {0.0, 0.0, -17.0});
    // Red, by hand: u = 4X/(X+15Y+3Z), v = 6Y/(...), W = 25 (100 Y)^(1/3) - 17.
    const double x = 0.412453, y = 0.212671, z = 0.019334, d = x + 15 * y + 3 * z;
    const double wd = 0.950456 + 15.0 + 3 * 1.088754;
    const double w = 25.0 * std::cbrt(100.0 * y) - 17.0;
    expect_channels(Space::UVW, 255, 0, 0,
                    {13 * w * (4 * x / d - 4 * 0.950456 / wd), 13 * w * (6 * y / d - 6.0 / wd), w});
}

TEST(Reference, BlackTakesTheGreyAxisLimitByDefault) {
    expect_channels(Space::rg, 0, 0, 0, {1.0 / 3.0, 1.0 / 3.0, 0.0});
    expect_channels(Space::Nopp, 0, 0, 0, {0.0, 0.0, 0.0});
    const double w = kWhiteX + kWhiteY + kWhiteZ;
    expect_channels(Space::xyz, 0, 0, 0, {kWhiteX / w, kWhiteY / w, kWhiteZ / w});
    expect_channels(Space::xyY, 0, 0, 0, {0.3127, 0.3290, 0.0}, 1e-4);
    expect_channels(Space::C1C2C3, 0, 0, 0, {kPi / 4.0, kPi / 4.0, kPi / 4.0});
    expect_channels(Space::HSI, 0, 0, 0, {0.0, 0.0, 0.0});
    expect_channels(Space::UVW, 0, 0, 0, {0.0, 0.0, -17.0});
    // Normalised black is (1/3, 1/3, 1/3), like every normalised grey.
    const ConvertOptions primed{true, BlackConvention::Grey};
    expect_channels(Space::RGB, 0, 0, 0, {1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0}, 1e-15, primed);
    expect_channels(Space::RGB, 9, 9, 9, {1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0}, 1e-15, primed);
}

TEST(Reference, ZeroConventionSetsUndefinedValuesToZero) {
    const ConvertOptions zero{false, BlackConvention::Zero};
    expect_channels(Space::rg, 0, 0, 0, {0.0, 0.0, 0.0}, 0.0, zero);
    expect_channels(Space::xyz, 0, 0, 0, {0.0, 0.0, 0.0}, 0.0, zero);
    expect_channels(Space::xyY, 0, 0, 0, {0.0, 0.0, 0.0}, 0.0, zero);
    expect_channels(Space::C1C2C3, 0, 0, 0, {0.0, 0.0, 0.0}, 0.0, zero);
    const ConvertOptions zero_primed{true, BlackConvention::Zero};
    expect_channels(Space::RGB, 0, 0, 0, {0.0, 0.0, 0.0}, 0.0, zero_primed);
    expect_channels(Space::I1I2I3, 0, 0, 0, {0.0, 0.0, 0.0}, 0.0, zero_primed);
    // Away from black the conventions agree.
    expect_channels(Space::rg, 100, 50, 50, {0.5, 0.25, 0.0}, 1e-15, zero);
}

TEST(Reference, NormalisationMakesIntensityChannelsConstant) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> d(0, 255);
    const ConvertOptions primed{true, BlackConvention::Grey};
    for (int i = 0; i < 2000; ++i) {
        const auto r = static_cast<std::uint8_t>(d(rng)), g = static_cast<std::uint8_t>(d(rng)),
                   b = static_cast<std::uint8_t>(d(rng));
        EXPECT_NEAR(convert_reference(Space::I1I2I3, r, g, b, primed)[0], 1.0 / 3.0, 1e-15);
        EXPECT_NEAR(convert_reference(Space::HSI, r, g, b, primed)[2], 1.0 / 3.0, 1e-15);
        EXPECT_NEAR(convert_reference(Space::Opp, r, g, b, primed)[2], 1.0 / kS3, 1e-15);
    }
}

TEST(Reference, ChromaticSpacesAndHuesAreUnchangedByNormalisation) {
    struct Invariant {
        Space s;
        int channels_mask;  // which channels are invariant
    };
    const Invariant inv[] = {{Space::rg, 0b11},    {Space::Nopp, 0b11}, {Space::C1C2C3, 0b111},
                             {Space::HSV, 0b011},  {Space::HSI, 0b011}, {Space::HSL, 0b001}};
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> d(0, 255);
    const ConvertOptions primed{true, BlackConvention::Grey};
    for (int i = 0; i < 2000; ++i) {
        const auto r = static_cast<std::uint8_t>(d(rng)), g = static_cast<std::uint8_t>(d(rng)),
                   b = static_cast<std::uint8_t>(d(rng));
        for (const Invariant& v : inv) {
            const Channels a = convert_reference(v.s, r, g, b);
            const Channels p = convert_reference(v.s, r, g, b, primed);
            for (int c = 0; c < 3; ++c) {
                if (!(v.channels_mask >> c & 1)) continue;
                double diff = std::abs(a[c] - p[c]);
                if (info(v.s).circular_channel == c) diff = std::min(diff, 360.0 - diff);
                EXPECT_LT(diff, 1e-9) << name(v.s) << " channel " << c << " of (" << int(r) << ","
                                      << int(g) << "," << int(b) << ")";
            }
        }
    }
}

TEST(Reference, CmyIsRgbMirrored) {
    for (int v = 0; v < 256; v += 5) {
        const auto u = static_cast<std::uint8_t>(v);
        const Channels rgb = convert_reference(Space::RGB, u, 255 - u, u / 2);
        const Channels cmy = convert_reference(Space::CMY, u, 255 - u, u / 2);
        for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(cmy[c], 1.0 - rgb[c]);
    }
}

}  // namespace
}  // namespace chromasweep
