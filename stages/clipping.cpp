#include "stages/clipping.hpp"

#include <cmath>
#include <stdexcept>

#include "stages/detail/bytes.hpp"

namespace chromasweep {
namespace {

constexpr std::uint32_t kMagic = 0x50494c43;  // "CLIP"
constexpr std::uint32_t kFormat = 1;
constexpr const char* kWhat = "clipping";

}  // namespace

double Clipping::share() const { return objects ? static_cast<double>(clipped) / static_cast<double>(objects) : std::nan(""); }

Clipping clipping(const LabelledImage& img, const ClippingParams& p) {
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("clipping: needs an 8-bit RGB image with 8-bit labels of its size");
    Clipping c;
    for (int y = 0; y < img.rgb.rows; ++y) {
        const auto* rgb = img.rgb.ptr<cv::Vec3b>(y);
        const auto* label = img.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < img.rgb.cols; ++x) {
            if (label[x] == 0) continue;
            ++c.objects;
            c.clipped += rgb[x][0] >= p.level || rgb[x][1] >= p.level || rgb[x][2] >= p.level;
        }
    }
    return c;
}

std::vector<std::uint8_t> encode_clipping(const Clipping& c) {
    std::vector<std::uint8_t> out;
    detail::put_header(out, kMagic, kFormat);
    detail::put_raw(out, c.objects);
    detail::put_raw(out, c.clipped);
    return out;
}

Clipping decode_clipping(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    detail::expect_header(b, at, kWhat, kMagic, kFormat);
    Clipping c;
    c.objects = detail::get_raw<std::uint64_t>(b, at, kWhat);
    c.clipped = detail::get_raw<std::uint64_t>(b, at, kWhat);
    if (c.clipped > c.objects || at != b.size()) throw std::runtime_error("clipping: inconsistent data");
    return c;
}

}  // namespace chromasweep
