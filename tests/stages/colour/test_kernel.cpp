#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "stages/colour/detail/kernel_tables.hpp"
#include "stages/colour/kernel.hpp"
#include "stages/colour/ranges.hpp"
#include "stages/colour/reference.hpp"
#include "tolerance.hpp"

namespace chromasweep {
namespace {

std::vector<std::uint8_t> random_pixels(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> d(0, 255);
    std::vector<std::uint8_t> px(3 * n);
    for (auto& v : px) v = static_cast<std::uint8_t>(d(rng));
    return px;
}

TEST(Kernel, ImageOutputHasTheSpacesChannelCount) {
    cv::Mat rgb(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));
    for (const SpaceInfo& s : all_spaces()) {
        cv::Mat out;
        convert_image(s.space, rgb, out);
        EXPECT_EQ(out.type(), CV_32FC(s.channels)) << s.name;
        EXPECT_EQ(out.size(), rgb.size()) << s.name;
    }
}

TEST(Kernel, RejectsImagesThatAreNot8BitThreeChannel) {
    cv::Mat grey(4, 4, CV_8UC1), floats(4, 4, CV_32FC3), out;
    EXPECT_THROW(convert_image(Space::Lab, grey, out), std::invalid_argument);
    EXPECT_THROW(convert_image(Space::Lab, floats, out), std::invalid_argument);
}

TEST(Kernel, NonContinuousRegionOfInterestMatchesPerPixel) {
    const auto px = random_pixels(64 * 64, 3);
    cv::Mat big(64, 64, CV_8UC3, const_cast<std::uint8_t*>(px.data()));
    const cv::Mat roi = big(cv::Rect(5, 7, 31, 17));
    ASSERT_FALSE(roi.isContinuous());
    cv::Mat out;
    convert_image(Space::HSV, roi, out);
    for (int y = 0; y < roi.rows; ++y)
        for (int x = 0; x < roi.cols; ++x) {
            const auto p = roi.at<cv::Vec3b>(y, x);
            float want[3];
            convert_pixels(Space::HSV, &p[0], 1, want);
            const auto got = out.at<cv::Vec3f>(y, x);
            for (int c = 0; c < 3; ++c) EXPECT_EQ(got[c], want[c]);
        }
}

TEST(Kernel, LengthsAcrossBlockBoundariesGiveTheSameValues) {
    const auto px = random_pixels(1000, 5);
    std::vector<float> whole(3000), piece(3000);
    convert_pixels(Space::Luv, px.data(), 1000, whole.data());
    // 1 + 255 + 256 + 257 + 231: short, exact and spilling blocks.
    std::size_t at = 0;
    for (std::size_t len : {1u, 255u, 256u, 257u, 231u}) {
        convert_pixels(Space::Luv, px.data() + 3 * at, len, piece.data() + 3 * at);
        at += len;
    }
    ASSERT_EQ(at, 1000u);
    EXPECT_EQ(whole, piece);
}

TEST(Kernel, BothInstructionSetBuildsAgreeWithTheReference) {
    const auto px = random_pixels(20000, 9);
    const auto& tables = detail::kernel_tables();
    for (const SpaceInfo& s : all_spaces()) {
        for (const bool norm : {false, true}) {
            for (const BlackConvention black : {BlackConvention::Grey, BlackConvention::Zero}) {
                const ConvertOptions opt{norm, black};
                std::vector<float> base(3 * 20000), avx(3 * 20000);
                detail::convert_pixels_baseline(s.space, px.data(), 20000, base.data(), opt, tables);
                if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
                    detail::convert_pixels_avx2(s.space, px.data(), 20000, avx.data(), opt, tables);
                else
                    avx = base;
                for (std::size_t i = 0; i < 20000; ++i) {
                    const Channels ref =
                        convert_reference(s.space, px[3 * i], px[3 * i + 1], px[3 * i + 2], opt);
                    for (int c = 0; c < s.channels; ++c) {
                        const double tol = testing::kKernelRelativeTolerance *
                                           testing::channel_scale(s.space, c, opt);
                        const auto k = static_cast<std::size_t>(s.channels) * i + c;
                        ASSERT_LE(testing::channel_error(s.space, c, base[k], ref[c]), tol)
                            << display_name(s.space, norm) << " baseline, channel " << c;
                        ASSERT_LE(testing::channel_error(s.space, c, avx[k], ref[c]), tol)
                            << display_name(s.space, norm) << " avx2, channel " << c;
                    }
                }
            }
        }
    }
}

TEST(Kernel, BlackFollowsTheChosenConvention) {
    const std::uint8_t black[3] = {0, 0, 0};
    for (const SpaceInfo& s : all_spaces())
        for (const bool norm : {false, true})
            for (const BlackConvention b : {BlackConvention::Grey, BlackConvention::Zero}) {
                const ConvertOptions opt{norm, b};
                float got[3];
                convert_pixels(s.space, black, 1, got, opt);
                const Channels ref = convert_reference(s.space, 0, 0, 0, opt);
                for (int c = 0; c < s.channels; ++c)
                    EXPECT_LE(testing::channel_error(s.space, c, got[c], ref[c]),
                              testing::kKernelRelativeTolerance *
                                  testing::channel_scale(s.space, c, opt))
                        << display_name(s.space, norm) << " channel " << c
                        << (b == BlackConvention::Zero ? ", zero" : ", grey");
            }
}

}  // namespace
}  // namespace chromasweep
