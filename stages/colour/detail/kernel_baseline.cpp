// The image kernel for baseline x86-64 (SSE2); see kernel_impl.inc.
#include "stages/colour/detail/kernel_impl.inc"

namespace chromasweep::detail {

void convert_pixels_baseline(Space s, const std::uint8_t* rgb, std::size_t n, float* out,
                             const ConvertOptions& opt, const KernelTables& t) {
    convert_dispatch(s, rgb, n, out, opt, t);
}

}  // namespace chromasweep::detail
