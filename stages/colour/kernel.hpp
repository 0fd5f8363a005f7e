// The fast image kernel: 8-bit sRGB pixels to float channels in natural units.
//
// It computes the same values as convert_reference (reference.hpp) to within
// 1e-6 of each channel's range, which tests/stages/colour/test_cube.cpp proves
// for every one of the 2^24 colours, original and normalised. It runs in
// blocks of pixels with branch-free float code that the compiler vectorises,
// compiled for baseline x86-64 and for AVX2+FMA, chosen at run time.
// Thread-safety: pure functions, safe from any thread (the lookup tables are
// built once, thread-safely, on first use).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include <opencv2/core.hpp>

#include "stages/colour/space.hpp"

namespace chromasweep {

// Converts n interleaved R,G,B bytes into n * channel_count(s) interleaved floats.
void convert_pixels(Space s, const std::uint8_t* rgb, std::size_t n, float* out,
                    const ConvertOptions& opt = {});

// The same for an image: `rgb` is CV_8UC3 in R,G,B order (not OpenCV's BGR);
// `out` becomes CV_32FC2 or CV_32FC3 of the same size.
void convert_image(Space s, const cv::Mat& rgb, cv::Mat& out, const ConvertOptions& opt = {});

// Which instruction set the dispatcher chose ("avx2+fma" or "baseline").
std::string_view kernel_isa();

}  // namespace chromasweep
