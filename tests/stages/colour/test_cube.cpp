// The whole 8-bit cube, all 2^24 colours, original and normalised, for every
// space: every value finite and inside the generated ranges, the ranges
// recomputed equal to the constants to the last bit, and the float kernel
// within 1e-6 of each channel's range of the double reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "stages/colour/kernel.hpp"
#include "stages/colour/ranges.hpp"
#include "tolerance.hpp"

namespace chromasweep {
namespace {

struct CubeReport {
    CubeRanges recomputed;
    bool finite = true;
    double worst_kernel_error[2][3] = {};  // [normalised][channel], in units of channel scale
    std::string first_problem;
};

CubeReport walk(Space s) {
    CubeReport rep;
    std::vector<float> out(3 * 65536);
    const int ch = channel_count(s);
    rep.recomputed = compute_cube_ranges(
        s, [&](bool norm, const std::uint8_t* rgb, const Channels* ref, std::size_t n) {
            const ConvertOptions opt{norm, BlackConvention::Grey};
            convert_pixels(s, rgb, n, out.data(), opt);
            for (std::size_t i = 0; i < n; ++i)
                for (int c = 0; c < ch; ++c) {
                    const double want = ref[i][c];
                    const float got = out[ch * i + c];
                    if (!std::isfinite(want) || !std::isfinite(got)) {
                        if (rep.finite) {
                            std::ostringstream m;
                            m << "non-finite at (" << int(rgb[3 * i]) << "," << int(rgb[3 * i + 1])
                              << "," << int(rgb[3 * i + 2]) << ") channel " << c;
                            rep.first_problem = m.str();
                        }
                        rep.finite = false;
                        continue;
                    }
                    const double e = testing::channel_error(s, c, got, want) /
                                     testing::channel_scale(s, c, opt);
                    double& w = rep.worst_kernel_error[norm ? 1 : 0][c];
                    w = std::max(w, e);
                }
        });
    return rep;
}

// One test per space: ctest runs each in its own process, in parallel.
class WholeCube : public ::testing::TestWithParam<int> {
protected:
    Space space() const { return static_cast<Space>(GetParam()); }
};

TEST_P(WholeCube, FiniteInsideExactRangesAndKernelWithinTolerance) {
    const CubeReport rep = walk(space());
    EXPECT_TRUE(rep.finite) << rep.first_problem;
    std::printf("%-7s worst |kernel - reference| / range:", std::string(name(space())).c_str());
    for (int n = 0; n < 2; ++n)
        for (int c = 0; c < channel_count(space()); ++c)
            std::printf(" %s%s %.2e", std::string(info(space()).channel_names[c]).c_str(),
                        n ? "'" : "", rep.worst_kernel_error[n][c]);
    std::printf("\n");
    for (int n = 0; n < 2; ++n) {
        for (int b = 0; b < 2; ++b) {
            const ConvertOptions opt{n == 1, b == 0 ? BlackConvention::Grey : BlackConvention::Zero};
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(rep.recomputed[n][b][c], cube_ranges(space(), opt)[c])
                    << display_name(space(), n == 1) << " channel " << c << ", black "
                    << (b ? "zero" : "grey") << ": the constants are stale, run `make regen-ranges`";
        }
        for (int c = 0; c < channel_count(space()); ++c) {
            const ChannelRange r = rep.recomputed[n][0][c];
            const ChannelRange h = histogram_range(space(), c, {n == 1, BlackConvention::Grey});
            EXPECT_LE(r.lo, r.hi);
            EXPECT_GE(r.lo, h.lo);
            EXPECT_LE(r.hi, h.hi);
            if (info(space()).circular_channel == c) {
                EXPECT_LT(r.hi, 360.0);
            }
            EXPECT_LE(rep.worst_kernel_error[n][c], testing::kKernelRelativeTolerance)
                << display_name(space(), n == 1) << " channel " << info(space()).channel_names[c];
        }
    }
}

INSTANTIATE_TEST_SUITE_P(AllSpaces, WholeCube, ::testing::Range(0, static_cast<int>(kSpaceCount)),
                         [](const ::testing::TestParamInfo<int>& p) {
                             return std::string(name(static_cast<Space>(p.param)));
                         });

}  // namespace
}  // namespace chromasweep
