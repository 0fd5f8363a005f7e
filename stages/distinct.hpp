// An image's distinct (colour, label) pairs with their pixel counts: what
// every colour-space conversion of the image needs, computed once.
//
// Sorting the 1.3 M pixels of a 1280x1024 render is most of a conversion's
// cost, and it is the same for all 42 (space, normalisation) conversions of
// the image; the normalise stage computes it once and hands it to them
// (DESIGN.md; docs/benchmarks.md, "Detectability").
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "stages/image.hpp"

namespace chromasweep {

struct DistinctColours {
    // Sorted ascending, each pair once: key = R << 24 | G << 16 | B << 8 | label.
    std::vector<std::uint32_t> keys;
    std::vector<std::uint32_t> counts;
    std::uint64_t pixels = 0;
    std::uint64_t colours = 0;  // distinct RGB values (a colour with two labels counts once)

    static std::uint8_t r(std::uint32_t key) { return static_cast<std::uint8_t>(key >> 24); }
    static std::uint8_t g(std::uint32_t key) { return static_cast<std::uint8_t>(key >> 16); }
    static std::uint8_t b(std::uint32_t key) { return static_cast<std::uint8_t>(key >> 8); }
    static std::uint8_t label(std::uint32_t key) { return static_cast<std::uint8_t>(key); }
};

// Throws std::invalid_argument unless rgb is CV_8UC3 and labels CV_8UC1 of one size.
// Counted in a hash table of the pairs (a render has 10^2-10^4 of them
// among 1.3 M pixels), then the pairs sorted: 4x faster than sorting the
// pixels (docs/benchmarks.md, "The whole sweep"), and the same table.
DistinctColours distinct_colours(const LabelledImage& img);

// An image's pairs, ignored pixels' too, with each pixel's index into them:
// the palette form the labelled-image codec stores (stages/image.hpp).
struct Palette {
    std::vector<std::uint32_t> keys;    // sorted ascending, each pair once (DistinctColours' key)
    std::vector<std::uint32_t> counts;  // pixels of each
    std::vector<std::uint16_t> index;   // per pixel, row by row: its pair in keys
};
// nullopt when the image has more pairs than a 16-bit index holds (65536;
// a photograph can). Throws as distinct_colours.
std::optional<Palette> palette_of(const LabelledImage& img);

// The distinct colours of a palette's pairs (those of ignored pixels dropped).
DistinctColours distinct_from_pairs(const std::vector<std::uint32_t>& keys, const std::vector<std::uint32_t>& counts);

// The same, memoised per image object: while `img` lives, every call for it
// (from any thread) returns the one table, computed once (or the image's
// own, LabelledImage::distinct, when it came with one). The two normalise
// jobs of a render share their input image, so they share this. Thread-safe.
std::shared_ptr<const DistinctColours> shared_distinct_colours(const std::shared_ptr<const LabelledImage>& img);

// How a pixel-wise normalised pixel is kept.
enum class NormaliseRounding : int {
    // The exact ratios c / (R+G+B), never rounded (the convert stage divides
    // the integers itself).
    Exact,
    // As the study's code: round(255 c / (R+G+B)) stored as an 8-bit image,
    // which the conversions then read as any 8-bit image.
    Uint8,
};

// round(255 c / sum) as OpenCV's convertTo to 8 bits gives it for the double
// 255.0 * c / sum (halves to even), computed exactly in integers; 0 when sum
// is 0 (black stays black). c <= sum <= 765.
std::uint8_t normalised_uint8(int c, int sum);

// An image's distinct colours after that rounding: each pixel's colour
// replaced by its 8-bit normalisation, equal (colour, label) pairs merged.
DistinctColours rounded_normalised(const DistinctColours& colours);

// The normalise stage: the image as the convert stage reads it, original or
// pixel-wise normalised, its distinct colours sorted once for every
// conversion of it, original and normalised.
struct NormaliseParams {
    bool pixelwise = false;  // (R,G,B)/(R+G+B): the primed spaces
    NormaliseRounding rounding = NormaliseRounding::Exact;
};
NormalisedImage normalise(std::shared_ptr<const LabelledImage> image, const NormaliseParams& p);

}  // namespace chromasweep
