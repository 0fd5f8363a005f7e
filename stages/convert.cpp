#include "stages/convert.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/radix_sort.hpp"
#include "stages/distinct.hpp"

namespace chromasweep {
namespace {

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

template <class T>
void put(std::vector<std::uint8_t>& out, const T& v) {
    const std::size_t at = out.size();
    out.resize(at + sizeof v);
    std::memcpy(out.data() + at, &v, sizeof v);
}

template <class T>
T get(std::span<const std::uint8_t> b, std::size_t& at) {
    if (at + sizeof(T) > b.size()) throw std::runtime_error("cell counts: truncated data");
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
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
    detail::radix_sort_bits(cell_label_count, 32, 32);  // by (cell, label); cells fit 24 bits
    for (std::size_t i = 0; i < cell_label_count.size();) {
        const std::uint64_t head = cell_label_count[i] >> 32;
        std::uint64_t total = 0;
        for (; i < cell_label_count.size() && (cell_label_count[i] >> 32) == head; ++i) total += cell_label_count[i] & 0xffffffffu;
        out.cells.push_back(static_cast<std::uint32_t>(head >> 8));
        out.labels.push_back(static_cast<std::uint8_t>(head & 255));
        out.counts.push_back(static_cast<std::uint32_t>(total));
    }
    return out;
}

std::vector<std::uint8_t> encode_cell_counts(const CellCounts& c) {
    std::vector<std::uint8_t> out;
    out.reserve(64 + c.cells.size() * 4);
    put(out, kMagic);
    put(out, kFormat);
    put(out, static_cast<std::int32_t>(c.space));
    put(out, static_cast<std::int32_t>(c.normalised));
    put(out, static_cast<std::int32_t>(c.black));
    put(out, static_cast<std::int32_t>(c.bins));
    put(out, static_cast<std::int32_t>(c.channels));
    put(out, c.pixels);
    put(out, c.distinct_colours);
    put(out, c.singular_pixels);
    put(out, static_cast<std::uint64_t>(c.cells.size()));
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
    if (get<std::uint32_t>(bytes, at) != kMagic || get<std::uint32_t>(bytes, at) != kFormat)
        throw std::runtime_error("cell counts: not a chromasweep cell table (format 2)");
    CellCounts c;
    c.space = static_cast<Space>(get<std::int32_t>(bytes, at));
    c.normalised = get<std::int32_t>(bytes, at) != 0;
    c.black = static_cast<BlackConvention>(get<std::int32_t>(bytes, at));
    c.bins = get<std::int32_t>(bytes, at);
    c.channels = get<std::int32_t>(bytes, at);
    c.pixels = get<std::uint64_t>(bytes, at);
    c.distinct_colours = get<std::uint64_t>(bytes, at);
    c.singular_pixels = get<std::uint64_t>(bytes, at);
    const auto n = get<std::uint64_t>(bytes, at);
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
