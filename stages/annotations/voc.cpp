// Pascal VOC label PNGs through libpng: palette indices, never the palette's
// colours (OpenCV's decoder would expand them).
//
// libpng reports errors by longjmp. Every function below that calls setjmp
// keeps only trivially destructible objects in its frame and in the frames
// a longjmp crosses (the callbacks), so the jump skips no destructor; the
// C++ side (files, cv::Mat) lives in the callers.
#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/annotations/annotations.hpp"
#include "stages/annotations/detail.hpp"

namespace chromasweep::annotations {
namespace {

using detail::fail;

struct PngState {
    const unsigned char* data = nullptr;  // reading: the file's bytes
    std::size_t size = 0, pos = 0;
    char message[256] = {};
};

void on_error(png_structp png, png_const_charp msg) {
    auto* state = static_cast<PngState*>(png_get_error_ptr(png));
    std::snprintf(state->message, sizeof state->message, "%s", msg);
    png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}

void on_read(png_structp png, png_bytep out, png_size_t n) {
    auto* state = static_cast<PngState*>(png_get_io_ptr(png));
    if (n > state->size - state->pos) png_error(png, "the file is truncated");
    std::memcpy(out, state->data + state->pos, n);
    state->pos += n;
}

struct PngHeader {
    png_uint_32 width = 0, height = 0;
    int bit_depth = 0, colour_type = 0;
};

// Gives the destination for width x height bytes once the header is known
// (nullptr refuses, with the reason in `message`). Must not throw.
using Allocate = unsigned char* (*)(void* context, const PngHeader& header, char* message, std::size_t message_size) noexcept;

const char* colour_type_name(int t) {
    switch (t) {
        case PNG_COLOR_TYPE_GRAY:
            return "greyscale";
        case PNG_COLOR_TYPE_PALETTE:
            return "palette";
        case PNG_COLOR_TYPE_RGB:
            return "RGB";
        case PNG_COLOR_TYPE_RGB_ALPHA:
            return "RGBA";
        case PNG_COLOR_TYPE_GRAY_ALPHA:
            return "greyscale with alpha";
        default:
            return "unknown colour type";
    }
}

// Palette indices or grey values, one byte a pixel. false with the reason in
// state.message on any failure.
bool decode_indices(PngState& state, Allocate allocate, void* context) {
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, on_error, on_warning);
    if (!png) {
        std::snprintf(state.message, sizeof state.message, "libpng could not start");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_read_struct(&png, nullptr, nullptr);
        std::snprintf(state.message, sizeof state.message, "libpng could not start");
        return false;
    }
    png_bytep* volatile rows = nullptr;
    if (setjmp(png_jmpbuf(png))) {
        std::free(static_cast<void*>(rows));
        png_destroy_read_struct(&png, &info, nullptr);
        return false;
    }
    png_set_read_fn(png, &state, on_read);
    png_read_info(png, info);
    PngHeader header;
    int interlace = 0;
    png_get_IHDR(png, info, &header.width, &header.height, &header.bit_depth, &header.colour_type, &interlace, nullptr, nullptr);
    if (header.colour_type != PNG_COLOR_TYPE_PALETTE && header.colour_type != PNG_COLOR_TYPE_GRAY)
        png_error(png, "a VOC mask is a palette or greyscale PNG");
    if (header.bit_depth > 8) png_error(png, "a VOC mask has 8 bits a pixel (or fewer)");
    if (header.bit_depth < 8) png_set_packing(png);  // one byte a pixel, values unscaled
    if (interlace != PNG_INTERLACE_NONE) png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != header.width) png_error(png, "unexpected row size after unpacking");
    unsigned char* pixels = allocate(context, header, state.message, sizeof state.message);
    if (!pixels) {
        png_destroy_read_struct(&png, &info, nullptr);
        return false;
    }
    rows = static_cast<png_bytep*>(std::malloc(sizeof(png_bytep) * header.height));
    if (!rows) png_error(png, "out of memory");
    for (png_uint_32 y = 0; y < header.height; ++y) rows[y] = pixels + static_cast<std::size_t>(y) * header.width;
    png_read_image(png, rows);
    png_read_end(png, nullptr);
    std::free(static_cast<void*>(rows));
    png_destroy_read_struct(&png, &info, nullptr);
    return true;
}

// A palette PNG of `pixels` (width x height bytes, rows `step` apart) to an
// open file. false with the reason in state.message.
bool encode_palette_png(PngState& state, std::FILE* f, const unsigned char* pixels, int width, int height, std::size_t step,
                        const png_color* palette) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, on_error, on_warning);
    if (!png) {
        std::snprintf(state.message, sizeof state.message, "libpng could not start");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(state.message, sizeof state.message, "libpng could not start");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_PLTE(png, info, palette, 256);
    png_write_info(png, info);
    for (int y = 0; y < height; ++y) png_write_row(png, pixels + static_cast<std::size_t>(y) * step);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

struct MaskTarget {
    cv::Mat mask;
    cv::Size expected;
};

unsigned char* allocate_mask(void* context, const PngHeader& header, char* message, std::size_t message_size) noexcept {
    auto* target = static_cast<MaskTarget*>(context);
    if (header.width != static_cast<png_uint_32>(target->expected.width) || header.height != static_cast<png_uint_32>(target->expected.height)) {
        std::snprintf(message, message_size, "the mask is %ux%u, the photo %dx%d", static_cast<unsigned>(header.width),
                      static_cast<unsigned>(header.height), target->expected.width, target->expected.height);
        return nullptr;
    }
    try {
        target->mask.create(target->expected, CV_8UC1);
    } catch (...) {
        std::snprintf(message, message_size, "out of memory");
        return nullptr;
    }
    return target->mask.ptr<unsigned char>();
}

}  // namespace

std::array<std::uint8_t, 3> voc_colour(std::uint8_t index) {
    std::array<std::uint8_t, 3> rgb{0, 0, 0};
    unsigned c = index;
    for (int j = 0; j < 8; ++j, c >>= 3)
        for (std::size_t channel = 0; channel < 3; ++channel)
            if (c & (1u << channel)) rgb[channel] = static_cast<std::uint8_t>(rgb[channel] | (0x80 >> j));
    return rgb;
}

cv::Mat read_voc_mask(const std::filesystem::path& png, cv::Size photo_size) {
    std::ifstream in(png, std::ios::binary);
    if (!in) fail(png, "cannot open the mask");
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) fail(png, "not a PNG file");
    // The colour type and depth first, for a message that says what the file is.
    if (bytes.size() >= 33) {
        const int bit_depth = bytes[24], colour_type = bytes[25];
        if (colour_type != PNG_COLOR_TYPE_PALETTE && colour_type != PNG_COLOR_TYPE_GRAY)
            fail(png, std::string("a VOC mask is a palette or greyscale PNG, this one is ") + colour_type_name(colour_type));
        if (bit_depth > 8) fail(png, "a VOC mask has 8 bits a pixel (or fewer), this one " + std::to_string(bit_depth));
    }
    PngState state;
    state.data = bytes.data();
    state.size = bytes.size();
    MaskTarget target{cv::Mat(), photo_size};
    if (!decode_indices(state, allocate_mask, &target)) fail(png, std::string("cannot read the mask: ") + state.message);
    return target.mask;
}

void write_voc_mask(const std::filesystem::path& png, const cv::Mat& labels, const ClassSet& classes) {
    if (labels.type() != CV_8UC1 || labels.empty()) throw std::invalid_argument("write_voc_mask: labels must be a non-empty CV_8UC1 mask");
    png_color palette[256];
    for (int v = 0; v < 256; ++v) {
        const ClassInfo* c = classes.find(static_cast<std::uint8_t>(v));
        const std::array<std::uint8_t, 3> rgb = c && c->colour ? *c->colour : voc_colour(static_cast<std::uint8_t>(v));
        palette[v] = png_color{rgb[0], rgb[1], rgb[2]};
    }
    std::FILE* f = std::fopen(png.c_str(), "wb");
    if (!f) fail(png, std::string("cannot write the mask: ") + std::strerror(errno));
    PngState state;
    const bool ok = encode_palette_png(state, f, labels.ptr<unsigned char>(), labels.cols, labels.rows, labels.step[0], palette);
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) {
        std::remove(png.c_str());
        fail(png, std::string("cannot write the mask: ") + (ok ? "closing the file failed" : state.message));
    }
}

}  // namespace chromasweep::annotations
