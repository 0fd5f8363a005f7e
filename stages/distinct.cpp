#include "stages/distinct.hpp"

#include <stdexcept>

namespace chromasweep {
namespace {

// LSD radix sort of 32-bit keys, 8 bits a pass.
void radix_sort(std::vector<std::uint32_t>& keys) {
    std::vector<std::uint32_t> tmp(keys.size());
    for (int shift = 0; shift < 32; shift += 8) {
        std::size_t count[257] = {};
        for (std::uint32_t k : keys) ++count[((k >> shift) & 255) + 1];
        for (int i = 0; i < 256; ++i) count[i + 1] += count[i];
        for (std::uint32_t k : keys) tmp[count[(k >> shift) & 255]++] = k;
        keys.swap(tmp);
    }
}

}  // namespace

DistinctColours distinct_colours(const LabelledImage& img) {
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("expected 8-bit RGB pixels and 8-bit labels of the same size");
    std::vector<std::uint32_t> keys;
    keys.reserve(img.rgb.total());
    for (int y = 0; y < img.rgb.rows; ++y) {
        const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < img.rgb.cols; ++x)
            keys.push_back(std::uint32_t{px[3 * x]} << 24 | std::uint32_t{px[3 * x + 1]} << 16 | std::uint32_t{px[3 * x + 2]} << 8 | lb[x]);
    }
    DistinctColours out;
    out.pixels = keys.size();
    radix_sort(keys);
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i + 1;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        if (out.keys.empty() || (out.keys.back() >> 8) != (keys[i] >> 8)) ++out.colours;
        out.keys.push_back(keys[i]);
        out.counts.push_back(static_cast<std::uint32_t>(j - i));
        i = j;
    }
    return out;
}

}  // namespace chromasweep
