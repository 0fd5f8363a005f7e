// Ours: the float image kernel, 8-bit RGB in, float channels out, one thread.
#include <benchmark/benchmark.h>

#include "common.hpp"
#include "stages/colour/kernel.hpp"

namespace chromasweep::bench {
namespace {

void BM_Chromasweep(benchmark::State& state, Space s, bool normalised) {
    const cv::Mat& img = test_image();
    cv::Mat out;
    convert_image(s, img, out, {normalised, BlackConvention::Grey});
    for (auto _ : state) {
        convert_image(s, img, out, {normalised, BlackConvention::Grey});
        benchmark::DoNotOptimize(out.data);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(state.iterations() * img.total());
    state.SetLabel(std::string(kernel_isa()));
}

const bool kRegistered = [] {
    for (const SpaceInfo& s : all_spaces()) {
        benchmark::RegisterBenchmark(("ours/" + std::string(s.name)).c_str(), BM_Chromasweep,
                                     s.space, false)
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("ours_primed/" + std::string(s.name)).c_str(),
                                     BM_Chromasweep, s.space, true)
            ->Unit(benchmark::kMillisecond);
    }
    return true;
}();

}  // namespace
}  // namespace chromasweep::bench
