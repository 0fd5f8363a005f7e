// The convert stage: one image in one colour space, kept as the joint counts
// of (histogram cell, ground-truth label) at the finest bin count.
//
// A converted float image is 15.7 MB at 1280x1024 and cannot be cached for
// 200,000 (render, space, normalisation) jobs (DESIGN.md); what backprojection
// and clustering need of it is far smaller. The image's distinct
// (colour, label) pairs are found by sorting, each distinct colour goes
// through the double-precision formulas (reference.hpp) once, exactly (the
// pixel-wise normalisation divides the integers, nothing is rounded through
// 8 bits), and lands in a cell of `bins` equal-width bins per channel over
// the exact ranges. Coarser bin counts that divide `bins` are exact merges.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "stages/colour/space.hpp"
#include "stages/distinct.hpp"
#include "stages/image.hpp"

namespace chromasweep {

// Whose definition of a space the conversion follows.
enum class Conversion : int {
    // The CIE and published definitions (COLOUR_SPACES.md) in double
    // precision, binned over each channel's exact range over the cube.
    Cie,
    // OpenCV's cvtColor where OpenCV has the space (opencv_converts), as the
    // study's code used it: RGB2XYZ on the gamma-encoded values, Lab and Luv
    // through sRGB linearisation, HSV and HLS hexagonal; an 8-bit input gives
    // OpenCV's 8-bit channels (hue halved to [0, 180), L*255/100, a + 128 ...,
    // XYZ saturated at 255), binned over [0, 256) ([0, 180) for hue); an
    // exactly normalised input goes through OpenCV's float conversion, binned
    // over OpenCV's documented float ranges. C1C2C3, which OpenCV lacks, is
    // binned over the authors' range [-pi/2, pi/2] ((x + pi/2) / pi in their
    // code; the values fill its upper half). Other spaces as Cie.
    OpenCV,
};

// XYZ, Lab, Luv, HSV, HSL (OpenCV's HLS) and YCrCb.
bool opencv_converts(Space s);
// The spaces Conversion::OpenCV changes: OpenCV's and C1C2C3.
bool conversion_changes(Space s);

struct ConvertParams {
    Space space = Space::RGB;
    BlackConvention black = BlackConvention::Grey;
    int bins = 128;
    Conversion conversion = Conversion::Cie;
};

struct CellCounts {
    Space space = Space::RGB;
    bool normalised = false;
    BlackConvention black = BlackConvention::Grey;
    bool rounded = false;                   // normalised through 8 bits (NormaliseRounding::Uint8)
    Conversion conversion = Conversion::Cie;
    int bins = 128;
    int channels = 3;
    // Sorted by (cell, label), each pair once. cell = b0 + bins * (b1 + bins * b2).
    std::vector<std::uint32_t> cells;
    std::vector<std::uint8_t> labels;
    std::vector<std::uint32_t> counts;
    std::uint64_t pixels = 0;
    std::uint64_t distinct_colours = 0;  // distinct 8-bit RGB values in the image
    std::uint64_t singular_pixels = 0;   // R = G = B = 0: where the black convention applies
    std::shared_ptr<const ClassSet> classes;  // the image's; nullptr: the colour wheel's
};

// Throws std::invalid_argument on images that are not 8-bit RGB + labels.
CellCounts convert_counts(const NormalisedImage& img, const ConvertParams& p);
// The same from an image's distinct colours (stages/distinct.hpp); rounded:
// the colours are a normalised image's rounded to 8 bits (pixelwise then).
CellCounts convert_counts(const DistinctColours& colours, bool pixelwise, const ConvertParams& p, bool rounded = false);

// The same image's description (space, conventions, bins, pixel totals,
// classes) with empty tables, for a stage that fills them anew.
CellCounts counts_like(const CellCounts& c);

// Sorts (cell << 40 | label << 32 | count) entries, cells below 2^24, by
// (cell, label), and appends each pair once, counts summed, to out's tables.
void append_sorted_counts(std::vector<std::uint64_t>& packed, CellCounts& out);

// A cell at `from` bins a channel as a cell at `to` bins (to divides from).
std::uint32_t merge_cell(std::uint32_t cell, int from, int to, int channels);

// The same counts at a coarser bin count, sorted by (cell, label). Throws
// std::invalid_argument unless bins divides c.bins.
CellCounts merge_counts(const CellCounts& c, int bins);

// The conventions of cell counts and templates as their stored word (bit 0 rounded, bits 1-7
// the conversion; 0: the defaults), and back: read_conventions throws std::runtime_error
// "<what>: unknown conventions N" for a word no conversion of `space` could have written.
std::int32_t conventions_word(bool rounded, Conversion conversion);
void read_conventions(std::int32_t word, Space space, bool normalised, const char* what, bool& rounded, Conversion& conversion);

std::vector<std::uint8_t> encode_cell_counts(const CellCounts& c);
CellCounts decode_cell_counts(std::span<const std::uint8_t> bytes);

}  // namespace chromasweep
