#include "stages/convert.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"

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
    const LabelledImage& img = *in.image;
    if (img.rgb.type() != CV_8UC3 || img.labels.type() != CV_8UC1 || img.rgb.size() != img.labels.size())
        throw std::invalid_argument("convert: expected 8-bit RGB pixels and 8-bit labels of the same size");
    CellCounts out;
    out.space = p.space;
    out.normalised = in.pixelwise;
    out.black = p.black;
    out.bins = p.bins;
    out.channels = channel_count(p.space);

    // (R, G, B, label) packed in 32 bits, sorted: runs are distinct pairs.
    std::vector<std::uint32_t> keys;
    keys.reserve(img.rgb.total());
    for (int y = 0; y < img.rgb.rows; ++y) {
        const std::uint8_t* px = img.rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* lb = img.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < img.rgb.cols; ++x)
            keys.push_back(std::uint32_t{px[3 * x]} << 24 | std::uint32_t{px[3 * x + 1]} << 16 | std::uint32_t{px[3 * x + 2]} << 8 | lb[x]);
    }
    out.pixels = keys.size();
    radix_sort(keys);

    const ConvertOptions opt{in.pixelwise, p.black};
    const Quantiser q(p.space, opt, p.bins);
    std::vector<std::uint64_t> cell_label_count;  // (cell << 40 | label << 32 | count) before merging
    std::uint32_t last_rgb = 0xffffffffu, last_cell = 0;
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i + 1;
        while (j < keys.size() && keys[j] == keys[i]) ++j;
        const std::uint32_t rgb = keys[i] >> 8;
        if (rgb != last_rgb) {
            last_rgb = rgb;
            ++out.distinct_colours;
            last_cell = q.cell(convert_reference(p.space, static_cast<std::uint8_t>(rgb >> 16), static_cast<std::uint8_t>(rgb >> 8),
                                                 static_cast<std::uint8_t>(rgb), opt));
        }
        if (rgb == 0) out.singular_pixels += j - i;
        cell_label_count.push_back(std::uint64_t{last_cell} << 40 | std::uint64_t{keys[i] & 255} << 32 | (j - i));
        i = j;
    }
    std::sort(cell_label_count.begin(), cell_label_count.end());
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
