#include "stages/convert.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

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

void put_varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
    while (v >= 0x80) {
        out.push_back(static_cast<std::uint8_t>(v | 0x80));
        v >>= 7;
    }
    out.push_back(static_cast<std::uint8_t>(v));
}

std::uint64_t get_varint(std::span<const std::uint8_t> b, std::size_t& at) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
        if (at >= b.size()) throw std::runtime_error("cell counts: truncated data");
        const std::uint8_t byte = b[at++];
        v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
        if (!(byte & 0x80)) return v;
    }
    throw std::runtime_error("cell counts: malformed number");
}

// Sorts (cell << 40 | label << 32 | count) entries by (cell, label) and
// appends each pair once, counts summed, to out's table.
void append_sorted(std::vector<std::uint64_t>& packed, CellCounts& out) {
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

}  // namespace

CellCounts convert_counts(const NormalisedImage& in, const ConvertParams& p) {
    if (in.colours) return convert_counts(*in.colours, in.pixelwise, p);
    const DistinctColours colours = distinct_colours(*in.image);
    return convert_counts(colours, in.pixelwise, p);
}

CellCounts convert_counts(const DistinctColours& colours, bool pixelwise, const ConvertParams& p) {
    CellCounts out;
    out.space = p.space;
    out.normalised = pixelwise;
    out.black = p.black;
    out.bins = p.bins;
    out.channels = channel_count(p.space);
    out.pixels = colours.pixels;
    out.distinct_colours = colours.colours;

    const ConvertOptions opt{pixelwise, p.black};
    const Quantiser q(p.space, opt, p.bins);
    std::vector<std::uint64_t> cell_label_count;  // (cell << 40 | label << 32 | count) before merging
    cell_label_count.reserve(colours.keys.size());
    std::uint32_t last_rgb = 0xffffffffu, last_cell = 0;
    for (std::size_t i = 0; i < colours.keys.size(); ++i) {
        const std::uint32_t key = colours.keys[i], rgb = key >> 8;
        if (rgb != last_rgb) {
            last_rgb = rgb;
            last_cell = q.cell(convert_reference(p.space, DistinctColours::r(key), DistinctColours::g(key), DistinctColours::b(key), opt));
        }
        if (rgb == 0) out.singular_pixels += colours.counts[i];
        cell_label_count.push_back(std::uint64_t{last_cell} << 40 | std::uint64_t{DistinctColours::label(key)} << 32 | colours.counts[i]);
    }
    append_sorted(cell_label_count, out);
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
    CellCounts out = c;
    out.bins = bins;
    out.cells.clear();
    out.labels.clear();
    out.counts.clear();
    std::vector<std::uint64_t> packed;  // cell << 40 | label << 32 | count
    packed.reserve(c.cells.size());
    for (std::size_t i = 0; i < c.cells.size(); ++i)
        packed.push_back(std::uint64_t{merge_cell(c.cells[i], c.bins, bins, c.channels)} << 40 | std::uint64_t{c.labels[i]} << 32 |
                         c.counts[i]);
    append_sorted(packed, out);
    return out;
}

std::vector<std::uint8_t> encode_cell_counts(const CellCounts& c) {
    std::vector<std::uint8_t> out;
    out.reserve(64 + c.cells.size() * 4);
    detail::put_header(out, kMagic, kFormat);
    detail::put_raw(out, static_cast<std::int32_t>(c.space));
    detail::put_raw(out, static_cast<std::int32_t>(c.normalised));
    detail::put_raw(out, static_cast<std::int32_t>(c.black));
    detail::put_raw(out, static_cast<std::int32_t>(c.bins));
    detail::put_raw(out, static_cast<std::int32_t>(c.channels));
    detail::put_raw(out, c.pixels);
    detail::put_raw(out, c.distinct_colours);
    detail::put_raw(out, c.singular_pixels);
    detail::put_raw(out, static_cast<std::uint64_t>(c.cells.size()));
    std::uint32_t prev = 0;
    for (std::size_t i = 0; i < c.cells.size(); ++i) {
        put_varint(out, c.cells[i] - prev);
        prev = c.cells[i];
        out.push_back(c.labels[i]);
        put_varint(out, c.counts[i]);
    }
    return out;
}

CellCounts decode_cell_counts(std::span<const std::uint8_t> bytes) {
    std::size_t at = 0;
    detail::expect_header(bytes, at, kWhat, kMagic, kFormat);
    CellCounts c;
    c.space = detail::get_space(bytes, at, kWhat);
    c.normalised = detail::get_raw<std::int32_t>(bytes, at, kWhat) != 0;
    c.black = static_cast<BlackConvention>(detail::get_raw<std::int32_t>(bytes, at, kWhat));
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
        cell += get_varint(bytes, at);
        if (at >= bytes.size()) throw std::runtime_error("cell counts: truncated data");
        c.cells[i] = static_cast<std::uint32_t>(cell);
        c.labels[i] = bytes[at++];
        c.counts[i] = static_cast<std::uint32_t>(get_varint(bytes, at));
    }
    if (at != bytes.size()) throw std::runtime_error("cell counts: trailing bytes");
    return c;
}

}  // namespace chromasweep
