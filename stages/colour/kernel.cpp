#include "stages/colour/kernel.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "stages/colour/detail/kernel_tables.hpp"
#include "stages/colour/reference.hpp"

namespace chromasweep {
namespace detail {

const KernelTables& kernel_tables() {
    static const KernelTables tables = [] {
        static std::vector<float> ratio(766 * 256, 0.0f);
        static std::vector<double> ratio_d(766 * 256, 0.0);
        KernelTables t{};
        for (int v = 0; v < 256; ++v) {
            t.linear_d[v] = srgb_to_linear(v / 255.0);
            t.linear[v] = static_cast<float>(t.linear_d[v]);
        }
        for (int s = 1; s <= 765; ++s)
            for (int v = 0; v <= std::min(s, 255); ++v) {
                const std::size_t i = static_cast<std::size_t>(s) * 256 + v;
                ratio_d[i] = srgb_to_linear(static_cast<double>(v) / s);
                ratio[i] = static_cast<float>(ratio_d[i]);
            }
        t.linear_ratio = ratio.data();
        t.linear_ratio_d = ratio_d.data();
        t.linear_third_d = srgb_to_linear(1.0 / 3.0);
        t.linear_third = static_cast<float>(t.linear_third_d);
        return t;
    }();
    return tables;
}

}  // namespace detail

namespace {

detail::ConvertFn choose_kernel() {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
        return detail::convert_pixels_avx2;
    return detail::convert_pixels_baseline;
}

const detail::ConvertFn kKernel = choose_kernel();

}  // namespace

void convert_pixels(Space s, const std::uint8_t* rgb, std::size_t n, float* out,
                    const ConvertOptions& opt) {
    if (is_learned(s))
        throw std::invalid_argument("convert_pixels: " + std::string(name(s)) +
                                    " is learned per class, not a conversion of a pixel");
    kKernel(s, rgb, n, out, opt, detail::kernel_tables());
}

void convert_image(Space s, const cv::Mat& rgb, cv::Mat& out, const ConvertOptions& opt) {
    if (rgb.type() != CV_8UC3)
        throw std::invalid_argument("convert_image: expected an 8-bit 3-channel image, got type " +
                                    std::to_string(rgb.type()));
    const int ch = channel_count(s);
    out.create(rgb.rows, rgb.cols, CV_32FC(ch));
    if (rgb.isContinuous() && out.isContinuous()) {
        convert_pixels(s, rgb.ptr<std::uint8_t>(), rgb.total(), out.ptr<float>(), opt);
        return;
    }
    for (int y = 0; y < rgb.rows; ++y)
        convert_pixels(s, rgb.ptr<std::uint8_t>(y), static_cast<std::size_t>(rgb.cols),
                       out.ptr<float>(y), opt);
}

std::string_view kernel_isa() {
    return kKernel == detail::convert_pixels_avx2 ? "avx2+fma" : "baseline";
}

}  // namespace chromasweep
