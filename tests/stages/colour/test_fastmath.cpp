#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "stages/colour/fastmath.hpp"

namespace chromasweep::fastmath {
namespace {

TEST(FastMath, CbrtWithinStatedErrorOverKernelInputs) {
    // The kernel takes cube roots of X/Xn, Y, Z/Zn in [0, 1.1] and 100 Y in [0, 100].
    double worst = 0.0;
    for (int i = 1; i <= 2000000; ++i) {
        const float x = static_cast<float>(i) * 5e-5f;
        const double want = std::cbrt(static_cast<double>(x));
        worst = std::max(worst, std::abs(cbrt(x) - want) / want);
    }
    EXPECT_LT(worst, 1.6e-7);
    EXPECT_EQ(cbrt(0.0f), 0.0f);
    EXPECT_NEAR(cbrt(1e-6f), 1e-2, 1e-9);
}

TEST(FastMath, AtanUnitWithinStatedErrorOnZeroToOne) {
    double worst = 0.0;
    for (int i = 0; i <= 1000000; ++i) {
        const float t = static_cast<float>(i) / 1e6f;
        worst = std::max(worst, std::abs(atan_unit(t) - std::atan(static_cast<double>(t))));
    }
    EXPECT_LT(worst, 3.3e-7);
}

TEST(FastMath, Atan2CoversAllQuadrantsAndAxes) {
    double worst = 0.0;
    for (int i = -300; i <= 300; ++i)
        for (int j = -300; j <= 300; ++j) {
            const float y = static_cast<float>(i) / 100.0f, x = static_cast<float>(j) / 100.0f;
            worst = std::max(worst, std::abs(atan2(y, x) - std::atan2(double(y), double(x))));
        }
    EXPECT_LT(worst, 5e-7);
    EXPECT_EQ(atan2(0.0f, 0.0f), 0.0f);
    EXPECT_NEAR(atan2(1.0f, 0.0f), std::numbers::pi / 2, 1e-7);
    EXPECT_NEAR(atan2(0.0f, -1.0f), std::numbers::pi, 1e-7);
    EXPECT_NEAR(atan2(-1.0f, 0.0f), -std::numbers::pi / 2, 1e-7);
}

}  // namespace
}  // namespace chromasweep::fastmath
