#include "stages/convert.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/bytes.hpp"
#include "stages/detail/radix_sort.hpp"
#include "stages/distinct.hpp"

namespace chromasweep {
namespace {

constexpr const char* kWhat = "cell counts";
constexpr std::uint32_t kMagic = 0x43435343;  // "CSCC"
// Format 2: entries as varint cell deltas (they are sorted), a label byte and
// a varint count: about 3.5 bytes an entry instead of 9 (measured on the
// example experiment: 108 kB a table in format 1, 37 kB in format 2).
constexpr std::uint32_t kFormat = 2;
// Format 3: format 2 with the conventions (bit 0 rounded, bits 1-7 the
// conversion) after the black convention, written only when one differs
// from the default, so tables made by default stay byte for byte as before.
constexpr std::uint32_t kFormatConventions = 3;

// OpenCV's conversion of one space: the cvtColor code, and per channel (in
// chromasweep's channel order) where OpenCV puts it and its float range.
struct OpenCvSpace {
    int code;
    std::array<int, 3> from;  // OpenCV's channel of each of ours (HLS is H, L, S; our HSL is H, S, L)
    std::array<ChannelRange, 3> float_range;
    int hue = -1;             // the hue channel: [0, 180) in 8 bits, [0, 360) in float
};

OpenCvSpace opencv_space(Space s) {
    switch (s) {
        case Space::XYZ: return {cv::COLOR_RGB2XYZ, {0, 1, 2}, {{{0, kWhiteX}, {0, kWhiteY}, {0, kWhiteZ}}}};
        case Space::Lab: return {cv::COLOR_RGB2Lab, {0, 1, 2}, {{{0, 100}, {-127, 127}, {-127, 127}}}};
        case Space::Luv: return {cv::COLOR_RGB2Luv, {0, 1, 2}, {{{0, 100}, {-134, 220}, {-140, 122}}}};
        case Space::HSV: return {cv::COLOR_RGB2HSV, {0, 1, 2}, {{{0, 360}, {0, 1}, {0, 1}}}, 0};
        case Space::HSL: return {cv::COLOR_RGB2HLS, {0, 2, 1}, {{{0, 360}, {0, 1}, {0, 1}}}, 0};
        case Space::YCrCb: return {cv::COLOR_RGB2YCrCb, {0, 1, 2}, {{{0, 1}, {0, 1}, {0, 1}}}};
        default: throw std::logic_error("OpenCV has no conversion to " + std::string(name(s)));
    }
}

// Equal-width bin of v over [lo, hi] (a circular channel wraps), clamped.
std::uint32_t range_bin(double v, const ChannelRange& r, int bins, bool circular) {
    double b = std::floor((v - r.lo) * bins / r.width());
    if (circular) b = std::fmod(b, bins), b += b < 0 ? bins : 0;
    return static_cast<std::uint32_t>(std::clamp(b, 0.0, static_cast<double>(bins - 1)));
}

// The cell of every distinct colour of `colours` (in key order, one per
// distinct colour) through OpenCV's cvtColor: 8-bit colours when `formula`
// is the original pixels, else the exactly normalised ones as floats.
std::vector<std::uint32_t> opencv_cells(const DistinctColours& colours, const ConvertOptions& formula, Space space, int bins) {
    const OpenCvSpace cs = opencv_space(space);
    std::vector<std::uint32_t> rgbs;
    for (std::size_t i = 0; i < colours.keys.size(); ++i)
        if (rgbs.empty() || rgbs.back() != colours.keys[i] >> 8) rgbs.push_back(colours.keys[i] >> 8);
    const int n = static_cast<int>(rgbs.size());
    std::vector<std::uint32_t> cells(rgbs.size());
    if (n == 0) return cells;
    const bool eight_bit = !formula.normalised;
    cv::Mat in(1, n, eight_bit ? CV_8UC3 : CV_32FC3), out;
    for (int i = 0; i < n; ++i) {
        const std::uint8_t r = static_cast<std::uint8_t>(rgbs[i] >> 16), g = static_cast<std::uint8_t>(rgbs[i] >> 8), b = static_cast<std::uint8_t>(rgbs[i]);
        if (eight_bit) {
            in.at<cv::Vec3b>(0, i) = {r, g, b};
        } else {
            const PixelInput px = prepare_pixel(r, g, b, formula);
            in.at<cv::Vec3f>(0, i) = {static_cast<float>(px.r), static_cast<float>(px.g), static_cast<float>(px.b)};
        }
    }
    cv::cvtColor(in, out, cs.code);
    const std::uint32_t ubins = static_cast<std::uint32_t>(bins);
    for (int i = 0; i < n; ++i) {
        std::uint32_t cell = 0;
        for (int c = 2; c >= 0; --c) {
            std::uint32_t bin;
            if (eight_bit) {
                const std::uint32_t v = out.at<cv::Vec3b>(0, i)[cs.from[c]], levels = c == cs.hue ? 180 : 256;
                bin = std::min(v, levels - 1) * ubins / levels;
            } else {
                bin = range_bin(out.at<cv::Vec3f>(0, i)[cs.from[c]], cs.float_range[c], bins, c == cs.hue);
            }
            cell = cell * ubins + bin;
        }
        cells[i] = cell;
    }
    return cells;
}

}  // namespace

bool opencv_converts(Space s) {
    return s == Space::XYZ || s == Space::Lab || s == Space::Luv || s == Space::HSV || s == Space::HSL || s == Space::YCrCb;
}

bool conversion_changes(Space s) { return opencv_converts(s) || s == Space::C1C2C3; }

CellCounts convert_counts(const NormalisedImage& in, const ConvertParams& p) {
    CellCounts out;
    if (in.colours) {
        out = convert_counts(*in.colours, in.pixelwise, p, in.rounded);
    } else {
        if (in.rounded) throw std::invalid_argument("convert: a rounded normalised image comes with its colours");
        out = convert_counts(distinct_colours(*in.image), in.pixelwise, p);
    }
    if (in.image) out.classes = in.image->classes;
    return out;
}

CellCounts convert_counts(const DistinctColours& colours, bool pixelwise, const ConvertParams& p, bool rounded) {
    if (rounded && !pixelwise) throw std::invalid_argument("convert: only a normalised image is rounded");
    CellCounts out;
    out.space = p.space;
    out.normalised = pixelwise;
    out.black = p.black;
    out.rounded = rounded;
    out.conversion = conversion_changes(p.space) ? p.conversion : Conversion::Cie;  // the same counts either way
    out.bins = p.bins;
    out.channels = channel_count(p.space);
    out.pixels = colours.pixels;
    out.distinct_colours = colours.colours;

    // The formulas read rounded colours as any 8-bit pixels.
    const ConvertOptions opt{pixelwise && !rounded, p.black};
    const Quantiser q(p.space, opt, p.bins);
    std::vector<std::uint32_t> opencv;  // a cell per distinct colour, when OpenCV converts
    if (p.conversion == Conversion::OpenCV && opencv_converts(p.space)) opencv = opencv_cells(colours, opt, p.space, p.bins);
    // The authors' C1C2C3 range, [-pi/2, pi/2] a channel.
    const bool authors_range = p.conversion == Conversion::OpenCV && p.space == Space::C1C2C3;
    const ChannelRange half_turn{-std::numbers::pi / 2, std::numbers::pi / 2};
    auto authors_cell = [&](const Channels& v) {
        std::uint32_t cell = 0;
        for (int c = 2; c >= 0; --c) cell = cell * static_cast<std::uint32_t>(p.bins) + range_bin(v[static_cast<std::size_t>(c)], half_turn, p.bins, false);
        return cell;
    };
    std::vector<std::uint64_t> cell_label_count;  // (cell << 40 | label << 32 | count) before merging
    cell_label_count.reserve(colours.keys.size());
    std::uint32_t last_rgb = 0xffffffffu, last_cell = 0;
    std::size_t colour = 0;
    for (std::size_t i = 0; i < colours.keys.size(); ++i) {
        const std::uint32_t key = colours.keys[i], rgb = key >> 8;
        if (rgb != last_rgb) {
            last_rgb = rgb;
            if (!opencv.empty()) {
                last_cell = opencv[colour++];
            } else if (authors_range) {
                last_cell = authors_cell(convert_reference(p.space, DistinctColours::r(key), DistinctColours::g(key), DistinctColours::b(key), opt));
            } else {
                last_cell = q.pixel_cell(DistinctColours::r(key), DistinctColours::g(key), DistinctColours::b(key));
            }
        }
        if (rgb == 0) out.singular_pixels += colours.counts[i];
        cell_label_count.push_back(std::uint64_t{last_cell} << 40 | std::uint64_t{DistinctColours::label(key)} << 32 | colours.counts[i]);
    }
    append_sorted_counts(cell_label_count, out);
    return out;
}

void append_sorted_counts(std::vector<std::uint64_t>& packed, CellCounts& out) {
    detail::radix_sort_bits(packed, 32, 32);  // cells fit 24 bits
    for (std::size_t i = 0; i < packed.size();) {
        const std::uint64_t head = packed[i] >> 32;
        std::uint64_t total = 0;
        for (; i < packed.size() && (packed[i] >> 32) == head; ++i) total += packed[i] & 0xffffffffu;
        out.cells.push_back(static_cast<std::uint32_t>(head >> 8));
        out.labels.push_back(static_cast<std::uint8_t>(head & 255));
        out.counts.push_back(static_cast<std::uint32_t>(total));
    }
}

CellCounts counts_like(const CellCounts& c) {
    CellCounts out;
    out.space = c.space;
    out.normalised = c.normalised;
    out.black = c.black;
    out.rounded = c.rounded;
    out.conversion = c.conversion;
    out.bins = c.bins;
    out.channels = c.channels;
    out.pixels = c.pixels;
    out.distinct_colours = c.distinct_colours;
    out.singular_pixels = c.singular_pixels;
    out.classes = c.classes;
    return out;
}

std::uint32_t merge_cell(std::uint32_t cell, int from, int to, int channels) {
    const auto f = static_cast<std::uint32_t>(from), t = static_cast<std::uint32_t>(to), k = f / t;
    std::uint32_t out = 0, scale = 1;
    for (int c = 0; c < channels; ++c) {
        out += (cell % f) / k * scale;
        cell /= f;
        scale *= t;
    }
    return out;
}

CellCounts merge_counts(const CellCounts& c, int bins) {
    if (bins < 1 || c.bins % bins != 0)
        throw std::invalid_argument("bins " + std::to_string(bins) + " must divide the finest bin count " + std::to_string(c.bins));
    CellCounts out = counts_like(c);
    out.bins = bins;
    std::vector<std::uint64_t> packed;  // cell << 40 | label << 32 | count
    packed.reserve(c.cells.size());
    for (std::size_t i = 0; i < c.cells.size(); ++i)
        packed.push_back(std::uint64_t{merge_cell(c.cells[i], c.bins, bins, c.channels)} << 40 | std::uint64_t{c.labels[i]} << 32 |
                         c.counts[i]);
    append_sorted_counts(packed, out);
    return out;
}

std::int32_t conventions_word(bool rounded, Conversion conversion) { return (rounded ? 1 : 0) | static_cast<std::int32_t>(conversion) << 1; }

void read_conventions(std::int32_t word, Space space, bool normalised, const char* what, bool& rounded, Conversion& conversion) {
    if (word <= 0 || (word >> 1) > static_cast<std::int32_t>(Conversion::OpenCV) || ((word & 1) && !normalised) ||
        ((word >> 1) != 0 && !conversion_changes(space)))
        throw std::runtime_error(std::string(what) + ": unknown conventions " + std::to_string(word));
    rounded = (word & 1) != 0;
    conversion = static_cast<Conversion>(word >> 1);
}

std::vector<std::uint8_t> encode_cell_counts(const CellCounts& c) {
    std::vector<std::uint8_t> out;
    out.reserve(64 + c.cells.size() * 4);
    const std::int32_t conventions = conventions_word(c.rounded, c.conversion);
    detail::put_header(out, kMagic, conventions ? kFormatConventions : kFormat);
    detail::put_raw(out, static_cast<std::int32_t>(c.space));
    detail::put_raw(out, static_cast<std::int32_t>(c.normalised));
    detail::put_raw(out, static_cast<std::int32_t>(c.black));
    if (conventions) detail::put_raw(out, conventions);
    detail::put_raw(out, static_cast<std::int32_t>(c.bins));
    detail::put_raw(out, static_cast<std::int32_t>(c.channels));
    detail::put_raw(out, c.pixels);
    detail::put_raw(out, c.distinct_colours);
    detail::put_raw(out, c.singular_pixels);
    detail::put_raw(out, static_cast<std::uint64_t>(c.cells.size()));
    std::uint32_t prev = 0;
    for (std::size_t i = 0; i < c.cells.size(); ++i) {
        detail::put_varint(out, c.cells[i] - prev);
        prev = c.cells[i];
        out.push_back(c.labels[i]);
        detail::put_varint(out, c.counts[i]);
    }
    append_class_trailer(out, c.classes);
    return out;
}

CellCounts decode_cell_counts(std::span<const std::uint8_t> bytes) {
    std::size_t at = 0;
    const auto magic = detail::get_raw<std::uint32_t>(bytes, at, kWhat), format = detail::get_raw<std::uint32_t>(bytes, at, kWhat);
    if (magic != kMagic || (format != kFormat && format != kFormatConventions))
        throw std::runtime_error("cell counts: not a chromasweep cell counts record (format 2 or 3)");
    CellCounts c;
    c.space = detail::get_space(bytes, at, kWhat);
    c.normalised = detail::get_raw<std::int32_t>(bytes, at, kWhat) != 0;
    c.black = static_cast<BlackConvention>(detail::get_raw<std::int32_t>(bytes, at, kWhat));
    if (format == kFormatConventions) {
        read_conventions(detail::get_raw<std::int32_t>(bytes, at, kWhat), c.space, c.normalised, kWhat, c.rounded, c.conversion);
    }
    c.bins = detail::get_raw<std::int32_t>(bytes, at, kWhat);
    c.channels = detail::get_raw<std::int32_t>(bytes, at, kWhat);
    c.pixels = detail::get_raw<std::uint64_t>(bytes, at, kWhat);
    c.distinct_colours = detail::get_raw<std::uint64_t>(bytes, at, kWhat);
    c.singular_pixels = detail::get_raw<std::uint64_t>(bytes, at, kWhat);
    const auto n = detail::get_raw<std::uint64_t>(bytes, at, kWhat);
    if (n > bytes.size()) throw std::runtime_error("cell counts: entry count larger than the data");
    c.cells.resize(n);
    c.labels.resize(n);
    c.counts.resize(n);
    std::uint64_t cell = 0;
    for (std::size_t i = 0; i < n; ++i) {
        cell += detail::get_varint(bytes, at, kWhat);
        if (at >= bytes.size()) throw std::runtime_error("cell counts: truncated data");
        c.cells[i] = static_cast<std::uint32_t>(cell);
        c.labels[i] = bytes[at++];
        c.counts[i] = static_cast<std::uint32_t>(detail::get_varint(bytes, at, kWhat));
    }
    c.classes = read_class_trailer(bytes, at, "cell counts");
    return c;
}

}  // namespace chromasweep
