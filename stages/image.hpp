// The images that travel between stages.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "stages/classes.hpp"

namespace chromasweep {

// An 8-bit sRGB image with its per-pixel ground truth.
struct DistinctColours;  // stages/distinct.hpp

struct LabelledImage {
    cv::Mat rgb;     // CV_8UC3, R,G,B order
    cv::Mat labels;  // CV_8UC1: 0 background, 1..254 a class of `classes`, 255 ignore (counts nowhere)
    std::shared_ptr<const ClassSet> classes;  // nullptr: the colour wheel's twelve groups (stages/classes.hpp)
    // The pixels' distinct (colour, label) pairs when they came with the
    // image (a render, a decoded palette-coded image), so no conversion of
    // it sorts its pixels again; nullptr: not known (computed on demand).
    // Whoever changes the pixels clears it.
    std::shared_ptr<const DistinctColours> distinct;
};

// A LabelledImage as the convert stage should read it: original, or with
// every pixel divided by its R+G+B. A view: it holds the image, not a copy,
// and the division happens exactly inside convert (no rounding to 8 bits).

struct NormalisedImage {
    std::shared_ptr<const LabelledImage> image;
    bool pixelwise = false;
    // The image's distinct (colour, label) pairs, if already computed (the
    // normalise stage does, once for all the conversions that read it);
    // convert computes them itself when absent.
    std::shared_ptr<const DistinctColours> colours;
    // Normalised and rounded to 8 bits (NormaliseRounding::Uint8): `colours`
    // holds the rounded colours, which the conversions read as original
    // 8-bit pixels; always set then.
    bool rounded = false;
};

// "png", "jpeg", "tiff", "bmp", "webp" or "pnm" from a file's first bytes;
// "" for anything else. Photos are read in these formats only: OpenCV picks
// a decoder by content, and some of the others (DICOM's, for one) abort the
// process on a malformed file instead of failing.
std::string image_format_of(const std::string& path);

// An image file in one of those formats, decoded as cv::imread's `flags`
// say; read_rgb_image gives 8-bit R,G,B. Throw std::runtime_error naming
// the file: missing, not a regular file, another format, undecodable.
cv::Mat read_image(const std::string& path, int flags);
cv::Mat read_rgb_image(const std::string& path);

// The width and height a PNG, JPEG or BMP file's header gives, read without
// decoding its pixels; nullopt for another format or an unreadable header.
std::optional<cv::Size> image_header_size(const std::string& path);

// A PNG file's header (IHDR), read without decoding: nullopt for a file that
// is not a PNG. colour_type 3 is a palette image (a Pascal VOC mask), 0 grey.
struct PngInfo {
    std::uint32_t width = 0, height = 0;
    int bit_depth = 0, colour_type = 0;
};
std::optional<PngInfo> png_info(const std::string& path);

// The pixels' distinct (colour, label) pairs and each pixel's 16-bit index
// into them, zstd-coded (an image with more than 65536 pairs: its four
// planes), then the class set unless it is the wheel's. A 1280x1024 render:
// 2 ms and 20-40 % smaller, where PNG took 50 ms (docs/benchmarks.md, "The
// whole sweep"). decode checks every size, index and order, reads the
// earlier two-PNG format too, and gives a palette-coded image its
// LabelledImage::distinct (counted from the indices, nothing sorted).
std::vector<std::uint8_t> encode_labelled_image(const LabelledImage& img);
LabelledImage decode_labelled_image(std::span<const std::uint8_t> bytes);

}  // namespace chromasweep
