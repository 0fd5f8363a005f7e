// The clipping stage: how much of an image's objects is overexposed. Where a
// channel reaches the top of its range the pixel's colour is no longer the
// object's, in any space; the study's brightest lightings clip, and this
// says how much. Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "stages/image.hpp"

namespace chromasweep {

struct ClippingParams {
    int level = 255;  // a pixel is clipped where a channel is at least this (1..255)
};

struct Clipping {
    std::uint64_t objects = 0;  // labelled pixels (label > 0)
    std::uint64_t clipped = 0;  // of those, clipped
    double share() const;       // clipped / objects; NaN without objects
};

// Throws std::invalid_argument unless img is 8-bit RGB with 8-bit labels of its size.
Clipping clipping(const LabelledImage& img, const ClippingParams& p);

std::vector<std::uint8_t> encode_clipping(const Clipping& c);
Clipping decode_clipping(std::span<const std::uint8_t> bytes);  // throws std::runtime_error on bad data

}  // namespace chromasweep
