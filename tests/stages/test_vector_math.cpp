// The vectorisable double functions (stages/detail/vector_math.hpp) against the C library.
#include <gtest/gtest.h>

#include <cmath>

#include "stages/detail/vector_math.hpp"

namespace chromasweep {
namespace {

double relative(double got, double want) { return std::abs(got - want) / std::abs(want); }

TEST(VectorMath, LogWithinTwoUlpsOverTheNormalRange) {
    double worst = 0;
    for (double e = -1000; e <= 1000; e += 0.37) {
        const double x = std::exp2(e + 0.123);
        const double want = std::log(x);
        worst = std::max(worst, std::abs(detail::log_positive(x) - want) / std::max(std::abs(want), 1.0));
    }
    for (double x = 0.5; x < 2.0; x += 1e-4) {
        // Near 1 ln x is small: hold it to its absolute error.
        worst = std::max(worst, std::abs(detail::log_positive(x) - std::log(x)));
    }
    EXPECT_LT(worst, 5e-16);
}

TEST(VectorMath, ExpWithinTwoUlpsAndClamped) {
    double worst = 0;
    for (double x = -700; x <= 700; x += 0.0731) worst = std::max(worst, relative(detail::exp_clamped(x), std::exp(x)));
    EXPECT_LT(worst, 5e-16);
    EXPECT_EQ(detail::exp_clamped(-1e6), detail::exp_clamped(-708.0));
    EXPECT_TRUE(std::isfinite(detail::exp_clamped(1e6)));
}

TEST(VectorMath, PowAtTheKernelsExponents) {
    double worst = 0;
    for (double y : {1.0 / 3.0, 0.42, 0.43, 0.9, 2610.0 / 16384.0, 78.84375, 134.034375})
        for (double x = 1e-9; x < 1.0; x *= 1.013) {
            const double want = std::pow(x, y);
            // e^(y ln x) carries ln x's rounding times |y ln x| into the result.
            const double amplification = std::max(1.0, std::abs(y * std::log(x)));
            if (want > 1e-300) worst = std::max(worst, relative(detail::pow_positive(x, y), want) / amplification);
        }
    EXPECT_LT(worst, 1e-15);  // per unit of |y ln x|: a few ulps
}

}  // namespace
}  // namespace chromasweep
