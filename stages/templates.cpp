#include "stages/templates.hpp"

#include <cmath>

#include <map>
#include <stdexcept>

#include "stages/detail/bytes.hpp"

namespace chromasweep {
namespace {

constexpr const char* kWhat = "templates";
constexpr std::uint32_t kMagic = 0x54504c43;  // "CLPT"
constexpr std::uint32_t kFormat = 1;
// Format 2: format 1 with the conventions after the black convention (as
// the cell counts' format 3), written only when one differs from the default.
constexpr std::uint32_t kFormatConventions = 2;

}  // namespace

const ColourTemplate* Templates::find(std::uint8_t label) const {
    for (const auto& c : colours)
        if (c.label == label) return &c;
    return nullptr;
}

namespace {

// Templates described as the counts they are made from (space, conventions,
// bins, classes), without a colour yet.
Templates described_as(const CellCounts& c) {
    Templates t;
    t.space = c.space;
    t.normalised = c.normalised;
    t.black = c.black;
    t.rounded = c.rounded;
    t.conversion = c.conversion;
    t.bins = c.bins;
    t.channels = c.channels;
    t.classes = c.classes;
    return t;
}

// What two records must agree in to be added or subtracted; "" when they do.
std::string disagreement(const Templates& a, const Templates& b) {
    if (a.space != b.space || a.normalised != b.normalised || a.black != b.black || a.rounded != b.rounded || a.conversion != b.conversion)
        return display_name(a.space, a.normalised) + " vs " + display_name(b.space, b.normalised) + " (or their conventions)";
    if (a.bins != b.bins || a.channels != b.channels) return std::to_string(a.bins) + " bins vs " + std::to_string(b.bins);
    if (classes_or_wheel(a.classes) != classes_or_wheel(b.classes))
        return "classes " + classes_or_wheel(a.classes).names() + " vs " + classes_or_wheel(b.classes).names();
    return "";
}

}  // namespace

Templates make_templates(const CellCounts& ref) {
    Templates t = described_as(ref);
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

Templates pool_templates(const std::vector<const CellCounts*>& images) {
    if (images.empty()) throw std::invalid_argument("pool: no images to pool");
    Templates t = described_as(*images.front());
    std::map<std::uint8_t, std::map<std::uint32_t, std::uint64_t>> by_label;
    for (std::size_t k = 0; k < images.size(); ++k) {
        const CellCounts& c = *images[k];
        const std::string differs = disagreement(described_as(c), t);
        if (!differs.empty()) throw std::invalid_argument("pool: image " + std::to_string(k + 1) + " of " + std::to_string(images.size()) + " differs from the first: " + differs);
        for (std::size_t i = 0; i < c.cells.size(); ++i)
            if (c.labels[i] != kBackgroundLabel) by_label[c.labels[i]][c.cells[i]] += c.counts[i];
    }
    for (const auto& [label, cells] : by_label) {
        ColourTemplate ct;
        ct.label = label;
        for (const auto& [cell, count] : cells) {
            if (count > 0xffffffffull) throw std::invalid_argument("pool: more than 2^32 pixels of one label in one cell");
            ct.cells.push_back(cell);
            ct.counts.push_back(static_cast<std::uint32_t>(count));
            ct.pixels += count;
        }
        t.colours.push_back(std::move(ct));
    }
    return t;
}

Templates holdout_templates(const Templates& all, const Templates& part) {
    const std::string differs = disagreement(part, all);
    if (!differs.empty()) throw std::invalid_argument("holdout: the fold's templates differ from the whole set's: " + differs);
    Templates t = all;
    t.colours.clear();
    for (const ColourTemplate& a : all.colours) {
        const ColourTemplate* p = part.find(a.label);
        ColourTemplate out;
        out.label = a.label;
        std::size_t k = 0;
        for (std::size_t i = 0; i < a.cells.size(); ++i) {
            std::uint32_t count = a.counts[i];
            if (p && k < p->cells.size() && p->cells[k] == a.cells[i]) {
                if (p->counts[k] > count)
                    throw std::invalid_argument("holdout: label " + std::to_string(a.label) + " has more pixels in cell " + std::to_string(a.cells[i]) +
                                                " in the fold than in the whole set: the fold is not a subset of it");
                count -= p->counts[k++];
            } else if (p && k < p->cells.size() && p->cells[k] < a.cells[i]) {
                break;  // reported below: a fold cell the whole set lacks
            }
            if (count == 0) continue;
            out.cells.push_back(a.cells[i]);
            out.counts.push_back(count);
            out.pixels += count;
        }
        if (p && k != p->cells.size())
            throw std::invalid_argument("holdout: label " + std::to_string(a.label) + " of the fold has cells the whole set lacks: the fold is not a subset of it");
        if (out.pixels > 0) t.colours.push_back(std::move(out));
    }
    for (const ColourTemplate& p : part.colours)
        if (!all.find(p.label)) throw std::invalid_argument("holdout: label " + std::to_string(p.label) + " is in the fold and not in the whole set");
    return t;
}

std::vector<std::uint8_t> encode_templates(const Templates& t) {
    std::vector<std::uint8_t> out;
    const std::int32_t conventions = conventions_word(t.rounded, t.conversion);
    detail::put_header(out, kMagic, conventions ? kFormatConventions : kFormat);
    detail::put_raw(out, static_cast<std::int32_t>(t.space));
    detail::put_raw(out, static_cast<std::int32_t>(t.normalised));
    detail::put_raw(out, static_cast<std::int32_t>(t.black));
    if (conventions) detail::put_raw(out, conventions);
    detail::put_raw(out, static_cast<std::int32_t>(t.bins));
    detail::put_raw(out, static_cast<std::int32_t>(t.channels));
    detail::put_raw(out, static_cast<std::uint32_t>(t.colours.size()));
    for (const auto& c : t.colours) {
        detail::put_raw(out, c.label);
        detail::put_raw(out, c.pixels);
        detail::put_raw(out, static_cast<std::uint32_t>(c.cells.size()));
        for (std::size_t i = 0; i < c.cells.size(); ++i) {
            detail::put_raw(out, c.cells[i]);
            detail::put_raw(out, c.counts[i]);
        }
    }
    if (t.learned) encode_projections(out, *t.learned);
    append_class_trailer(out, t.classes);
    return out;
}

Templates decode_templates(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    const auto magic = detail::get_raw<std::uint32_t>(b, at, kWhat), format = detail::get_raw<std::uint32_t>(b, at, kWhat);
    if (magic != kMagic || (format != kFormat && format != kFormatConventions))
        throw std::runtime_error("templates: not a chromasweep templates record (format 1 or 2)");
    Templates t;
    t.space = detail::get_space(b, at, kWhat);
    t.normalised = detail::get_raw<std::int32_t>(b, at, kWhat) != 0;
    t.black = static_cast<BlackConvention>(detail::get_raw<std::int32_t>(b, at, kWhat));
    if (format == kFormatConventions) {
        read_conventions(detail::get_raw<std::int32_t>(b, at, kWhat), t.space, t.normalised, kWhat, t.rounded, t.conversion);
    }
    t.bins = detail::get_raw<std::int32_t>(b, at, kWhat);
    t.channels = detail::get_raw<std::int32_t>(b, at, kWhat);
    const auto n = detail::get_raw<std::uint32_t>(b, at, kWhat);
    if (n > 255) throw std::runtime_error("templates: more colours than labels");
    for (std::uint32_t k = 0; k < n; ++k) {
        ColourTemplate c;
        c.label = detail::get_raw<std::uint8_t>(b, at, kWhat);
        c.pixels = detail::get_raw<std::uint64_t>(b, at, kWhat);
        const auto cells = detail::get_raw<std::uint32_t>(b, at, kWhat);
        if (cells > (b.size() - at) / 8) throw std::runtime_error("templates: cell count larger than the data");
        c.cells.resize(cells);
        c.counts.resize(cells);
        for (std::uint32_t i = 0; i < cells; ++i) {
            c.cells[i] = detail::get_raw<std::uint32_t>(b, at, kWhat);
            c.counts[i] = detail::get_raw<std::uint32_t>(b, at, kWhat);
        }
        t.colours.push_back(std::move(c));
    }
    if (t.bins < 1 || t.bins > 1024 || t.channels < 1 || t.channels > 3)
        throw std::runtime_error("templates: " + std::to_string(t.bins) + " bins and " + std::to_string(t.channels) + " channels");
    if (next_is_projections(b, at)) {
        t.learned = std::make_shared<const LearnedProjections>(decode_projections(b, at, kWhat));
        const LearnedProjections& l = *t.learned;
        bool ok = is_learned(t.space) && t.space == learned_space(l.input) && t.channels == 2 && l.classes.size() == t.colours.size();
        const std::uint64_t cells = static_cast<std::uint64_t>(t.bins) * static_cast<std::uint64_t>(t.bins);
        for (std::size_t k = 0; ok && k < t.colours.size(); ++k) {
            const ClassProjection& c = l.classes[k];
            ok = c.label == t.colours[k].label;
            for (const auto& w : c.w)
                for (double x : w) ok = ok && std::isfinite(x);
            for (const auto& r : c.range) ok = ok && std::isfinite(r.lo) && std::isfinite(r.hi) && r.lo <= r.hi;
            for (std::uint32_t cell : t.colours[k].cells) ok = ok && cell < cells;
        }
        if (!ok) throw std::runtime_error("templates: projections that do not match the record's space, bins or classes");
    } else if (is_learned(t.space)) {
        throw std::runtime_error("templates: a learned space's record without its projections");
    }
    t.classes = read_class_trailer(b, at, kWhat);
    return t;
}

}  // namespace chromasweep
