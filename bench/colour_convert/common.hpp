// The shared input of the colour-conversion benchmarks: one 1280x1024 8-bit
// RGB image with the statistics of a render (smooth shading, saturated
// objects, some noise), the same bytes for every variant.
#pragma once

#include <opencv2/core.hpp>

namespace chromasweep::bench {

inline constexpr int kWidth = 1280, kHeight = 1024;

const cv::Mat& test_image();  // CV_8UC3, R,G,B order

}  // namespace chromasweep::bench
