// Lookup tables shared by the ISA-specific builds of the image kernel.
// Internal to stages/colour; built once, on first use, thread-safely.
#pragma once

#include <cstddef>
#include <cstdint>

#include "stages/colour/space.hpp"

namespace chromasweep::detail {

struct KernelTables {
    float linear[256];  // srgb_to_linear(v / 255)
    // srgb_to_linear(v / s) for the normalised input, at [s * 256 + v], s in 1..765.
    const float* linear_ratio;
    float linear_third;  // srgb_to_linear(1/3): normalised black under the grey convention
    // The same in double, for the spaces beyond the study (beyond.hpp), which
    // the kernel evaluates in double.
    double linear_d[256];
    const double* linear_ratio_d;
    double linear_third_d;
};

const KernelTables& kernel_tables();

// One entry point per instruction-set build (kernel_baseline.cpp, kernel_avx2.cpp).
using ConvertFn = void (*)(Space, const std::uint8_t*, std::size_t, float*, const ConvertOptions&,
                           const KernelTables&);
void convert_pixels_baseline(Space, const std::uint8_t*, std::size_t, float*, const ConvertOptions&,
                             const KernelTables&);
void convert_pixels_avx2(Space, const std::uint8_t*, std::size_t, float*, const ConvertOptions&,
                         const KernelTables&);

}  // namespace chromasweep::detail
