// The reference formulas against OpenCV's float cvtColor, a library nobody
// here wrote. Tolerances are OpenCV's own approximations, measured over this
// sample (every R and G, B in steps of 5: 3.4 M colours) and stated with
// headroom: its float Lab goes through an interpolated lookup table (0.19,
// 0.46, 0.33 units of L*, a*, b* measured), Luv through a coarser
// approximation (0.004, 0.013, 0.016), HSV and HLS hues to about 2e-3 degrees.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <vector>

#include "stages/colour/reference.hpp"

namespace chromasweep {
namespace {

struct Sample {
    std::vector<std::uint8_t> rgb;
    cv::Mat unit;  // CV_32FC3, R,G,B / 255
    int n = 0;
};

const Sample& sample() {
    static const Sample s = [] {
        Sample out;
        for (int r = 0; r < 256; ++r)
            for (int g = 0; g < 256; ++g)
                for (int b = 0; b < 256; b += 5) {
                    out.rgb.push_back(static_cast<std::uint8_t>(r));
                    out.rgb.push_back(static_cast<std::uint8_t>(g));
                    out.rgb.push_back(static_cast<std::uint8_t>(b));
                }
        out.n = static_cast<int>(out.rgb.size() / 3);
        cv::Mat(1, out.n, CV_8UC3, out.rgb.data()).convertTo(out.unit, CV_32F, 1.0 / 255.0);
        return out;
    }();
    return s;
}

// Max absolute difference per OpenCV output channel; `order[k]` is the
// reference channel OpenCV puts at position k; hue differences are circular.
std::array<double, 3> max_diff(const cv::Mat& ocv, Space s, std::array<int, 3> order) {
    const Sample& smp = sample();
    std::array<double, 3> worst{0, 0, 0};
    for (int i = 0; i < smp.n; ++i) {
        const Channels ref =
            convert_reference(s, smp.rgb[3 * i], smp.rgb[3 * i + 1], smp.rgb[3 * i + 2]);
        const float* p = ocv.ptr<float>() + 3 * i;
        for (int k = 0; k < 3; ++k) {
            double d = std::abs(p[k] - ref[order[k]]);
            if (info(s).circular_channel == order[k]) d = std::min(d, 360.0 - d);
            worst[k] = std::max(worst[k], d);
        }
    }
    return worst;
}

void expect_within(std::array<double, 3> got, std::array<double, 3> tol, const char* what) {
    for (int k = 0; k < 3; ++k) EXPECT_LE(got[k], tol[k]) << what << " channel " << k;
}

cv::Mat cvt(int code) {
    cv::Mat out;
    cv::cvtColor(sample().unit, out, code);
    return out;
}

TEST(OpenCV, LabWithinOpenCVsInterpolationError) {
    expect_within(max_diff(cvt(cv::COLOR_RGB2Lab), Space::Lab, {0, 1, 2}), {0.25, 0.6, 0.45},
                  "Lab");
}

TEST(OpenCV, LuvWithinOpenCVsApproximation) {
    expect_within(max_diff(cvt(cv::COLOR_RGB2Luv), Space::Luv, {0, 1, 2}), {0.01, 0.02, 0.025},
                  "Luv");
}

TEST(OpenCV, HsvAgrees) {
    expect_within(max_diff(cvt(cv::COLOR_RGB2HSV), Space::HSV, {0, 1, 2}), {5e-3, 1e-4, 1e-6},
                  "HSV");
}

TEST(OpenCV, HlsAgreesWithOurHslReordered) {
    // OpenCV's order is H, L, S; ours H, S, L.
    expect_within(max_diff(cvt(cv::COLOR_RGB2HLS), Space::HSL, {0, 2, 1}), {1e-3, 1e-6, 5e-5},
                  "HLS");
}

TEST(OpenCV, YCrCbAgreesToFloatPrecision) {
    expect_within(max_diff(cvt(cv::COLOR_RGB2YCrCb), Space::YCrCb, {0, 1, 2}),
                  {1e-6, 1e-6, 1e-6}, "YCrCb");
}

TEST(OpenCV, XyzIsOpenCVsMatrixOnLinearisedInput) {
    // OpenCV's RGB2XYZ does not linearise: feed it linear light ourselves.
    const Sample& smp = sample();
    cv::Mat lin(1, smp.n, CV_32FC3);
    for (int i = 0; i < 3 * smp.n; ++i)
        lin.ptr<float>()[i] = static_cast<float>(srgb_to_linear(smp.rgb[i] / 255.0));
    cv::Mat out;
    cv::cvtColor(lin, out, cv::COLOR_RGB2XYZ);
    expect_within(max_diff(out, Space::XYZ, {0, 1, 2}), {1e-6, 1e-6, 1e-6}, "XYZ");
}

}  // namespace
}  // namespace chromasweep
