// The reference: OpenCV 4.6's float cvtColor, single-threaded, for the spaces
// it has. Two variants: "opencv" does the whole task from the same 8-bit
// image (convertTo /255, plus linearisation by cv::LUT for XYZ, which
// OpenCV's RGB2XYZ lacks, then cvtColor); "opencv_cvt_only" times cvtColor
// alone on a prepared float image, the stricter comparison.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common.hpp"
#include "stages/colour/reference.hpp"

namespace chromasweep::bench {
namespace {

struct Shared {
    const char* name;
    int code;
    bool linearise;
};

constexpr Shared kShared[] = {{"Lab", cv::COLOR_RGB2Lab, false},
                              {"Luv", cv::COLOR_RGB2Luv, false},
                              {"HSV", cv::COLOR_RGB2HSV, false},
                              {"HSL", cv::COLOR_RGB2HLS, false},
                              {"YCrCb", cv::COLOR_RGB2YCrCb, false},
                              {"XYZ", cv::COLOR_RGB2XYZ, true}};

cv::Mat linear_lut() {
    cv::Mat lut(1, 256, CV_32FC1);
    for (int v = 0; v < 256; ++v) lut.at<float>(v) = static_cast<float>(srgb_to_linear(v / 255.0));
    return lut;
}

void prepare(const cv::Mat& img, const Shared& s, const cv::Mat& lut, cv::Mat& f) {
    if (s.linearise)
        cv::LUT(img, lut, f);
    else
        img.convertTo(f, CV_32F, 1.0 / 255.0);
}

void BM_OpenCV(benchmark::State& state, Shared s) {
    cv::setNumThreads(1);
    const cv::Mat& img = test_image();
    const cv::Mat lut = linear_lut();
    cv::Mat f, out;
    for (auto _ : state) {
        prepare(img, s, lut, f);
        cv::cvtColor(f, out, s.code);
        benchmark::DoNotOptimize(out.data);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * img.total());
}

void BM_OpenCVCvtOnly(benchmark::State& state, Shared s) {
    cv::setNumThreads(1);
    const cv::Mat& img = test_image();
    const cv::Mat lut = linear_lut();
    cv::Mat f, out;
    prepare(img, s, lut, f);
    for (auto _ : state) {
        cv::cvtColor(f, out, s.code);
        benchmark::DoNotOptimize(out.data);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * img.total());
}

const bool kRegistered = [] {
    for (const Shared& s : kShared) {
        benchmark::RegisterBenchmark((std::string("opencv/") + s.name).c_str(), BM_OpenCV, s)
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark((std::string("opencv_cvt_only/") + s.name).c_str(),
                                     BM_OpenCVCvtOnly, s)
            ->Unit(benchmark::kMillisecond);
    }
    return true;
}();

}  // namespace
}  // namespace chromasweep::bench
