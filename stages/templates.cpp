#include "stages/templates.hpp"

#include <cstring>
#include <map>
#include <stdexcept>

namespace chromasweep {
namespace {

constexpr std::uint32_t kMagic = 0x54504c43;  // "CLPT"
constexpr std::uint32_t kFormat = 1;

template <class T>
void put(std::vector<std::uint8_t>& out, const T& v) {
    const std::size_t at = out.size();
    out.resize(at + sizeof v);
    std::memcpy(out.data() + at, &v, sizeof v);
}

template <class T>
T get(std::span<const std::uint8_t> b, std::size_t& at) {
    if (at + sizeof(T) > b.size()) throw std::runtime_error("templates: truncated data");
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
}

}  // namespace

const ColourTemplate* Templates::find(std::uint8_t label) const {
    for (const auto& c : colours)
        if (c.label == label) return &c;
    return nullptr;
}

Templates make_templates(const CellCounts& ref) {
    Templates t;
    t.space = ref.space;
    t.normalised = ref.normalised;
    t.black = ref.black;
    t.bins = ref.bins;
    t.channels = ref.channels;
    std::map<std::uint8_t, ColourTemplate> by_label;
    // ref is sorted by (cell, label): each label's cells come out ascending.
    for (std::size_t i = 0; i < ref.cells.size(); ++i) {
        if (ref.labels[i] == 0) continue;
        ColourTemplate& c = by_label[ref.labels[i]];
        c.label = ref.labels[i];
        c.pixels += ref.counts[i];
        c.cells.push_back(ref.cells[i]);
        c.counts.push_back(ref.counts[i]);
    }
    for (auto& [_, c] : by_label) t.colours.push_back(std::move(c));
    return t;
}

std::vector<std::uint8_t> encode_templates(const Templates& t) {
    std::vector<std::uint8_t> out;
    put(out, kMagic);
    put(out, kFormat);
    put(out, static_cast<std::int32_t>(t.space));
    put(out, static_cast<std::int32_t>(t.normalised));
    put(out, static_cast<std::int32_t>(t.black));
    put(out, static_cast<std::int32_t>(t.bins));
    put(out, static_cast<std::int32_t>(t.channels));
    put(out, static_cast<std::uint32_t>(t.colours.size()));
    for (const auto& c : t.colours) {
        put(out, c.label);
        put(out, c.pixels);
        put(out, static_cast<std::uint32_t>(c.cells.size()));
        for (std::size_t i = 0; i < c.cells.size(); ++i) {
            put(out, c.cells[i]);
            put(out, c.counts[i]);
        }
    }
    return out;
}

Templates decode_templates(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    if (get<std::uint32_t>(b, at) != kMagic || get<std::uint32_t>(b, at) != kFormat)
        throw std::runtime_error("templates: not a chromasweep template set (format 1)");
    Templates t;
    const auto space = get<std::int32_t>(b, at);
    if (space < 0 || space >= static_cast<std::int32_t>(kSpaceCount)) throw std::runtime_error("templates: unknown space");
    t.space = static_cast<Space>(space);
    t.normalised = get<std::int32_t>(b, at) != 0;
    t.black = static_cast<BlackConvention>(get<std::int32_t>(b, at));
    t.bins = get<std::int32_t>(b, at);
    t.channels = get<std::int32_t>(b, at);
    const auto n = get<std::uint32_t>(b, at);
    if (n > 255) throw std::runtime_error("templates: more colours than labels");
    for (std::uint32_t k = 0; k < n; ++k) {
        ColourTemplate c;
        c.label = get<std::uint8_t>(b, at);
        c.pixels = get<std::uint64_t>(b, at);
        const auto cells = get<std::uint32_t>(b, at);
        if (cells > (b.size() - at) / 8) throw std::runtime_error("templates: cell count larger than the data");
        c.cells.resize(cells);
        c.counts.resize(cells);
        for (std::uint32_t i = 0; i < cells; ++i) {
            c.cells[i] = get<std::uint32_t>(b, at);
            c.counts[i] = get<std::uint32_t>(b, at);
        }
        t.colours.push_back(std::move(c));
    }
    if (at != b.size()) throw std::runtime_error("templates: trailing bytes");
    return t;
}

}  // namespace chromasweep
