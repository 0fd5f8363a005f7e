#include "stages/backproject.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "stages/colour/quantise.hpp"
#include "stages/detail/radix_sort.hpp"
#include "stages/colour/reference.hpp"
#include "stages/distinct.hpp"

namespace chromasweep {
namespace {

void check_bins(int from, int to) {
    if (to < 1 || from % to != 0)
        throw std::invalid_argument("bins " + std::to_string(to) + " must divide the finest bin count " + std::to_string(from));
}

// (cell, count) pairs merged to a coarser bin count, summed per cell, ascending.
struct Histogram {
    std::vector<std::uint32_t> cells;
    std::vector<std::uint64_t> counts;
    std::uint64_t max = 0;
};

Histogram merged_histogram(const ColourTemplate& t, int from, int to, int channels) {
    std::vector<std::uint64_t> packed;
    packed.reserve(t.cells.size());
    for (std::size_t i = 0; i < t.cells.size(); ++i)
        packed.push_back(std::uint64_t{merge_cell(t.cells[i], from, to, channels)} << 32 | t.counts[i]);
    detail::radix_sort_bits(packed, 32, 32);
    Histogram h;
    for (std::size_t i = 0; i < packed.size();) {
        const std::uint32_t cell = static_cast<std::uint32_t>(packed[i] >> 32);
        std::uint64_t n = 0;
        for (; i < packed.size() && (packed[i] >> 32) == cell; ++i) n += packed[i] & 0xffffffffu;
        h.cells.push_back(cell);
        h.counts.push_back(n);
        h.max = std::max(h.max, n);
    }
    return h;
}

template <class T>
void put(std::vector<std::uint8_t>& out, const T& v) {
    const std::size_t at = out.size();
    out.resize(at + sizeof v);
    std::memcpy(out.data() + at, &v, sizeof v);
}

template <class T>
T get(std::span<const std::uint8_t> b, std::size_t& at) {
    if (at + sizeof(T) > b.size()) throw std::runtime_error("detections: truncated data");
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
}

constexpr std::uint32_t kMagic = 0x54454443;  // "CDET"
constexpr std::uint32_t kFormat = 1;

}  // namespace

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
    check_bins(c.bins, bins);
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
    detail::radix_sort_bits(packed, 32, 32);
    for (std::size_t i = 0; i < packed.size();) {
        const std::uint64_t head = packed[i] >> 32;
        std::uint64_t n = 0;
        for (; i < packed.size() && (packed[i] >> 32) == head; ++i) n += packed[i] & 0xffffffffu;
        out.cells.push_back(static_cast<std::uint32_t>(head >> 8));
        out.labels.push_back(static_cast<std::uint8_t>(head & 255));
        out.counts.push_back(static_cast<std::uint32_t>(n));
    }
    return out;
}

Detections detect(const CellCounts& image, const Templates& templates, const BackprojectParams& p) {
    if (image.space != templates.space || image.normalised != templates.normalised || image.black != templates.black ||
        image.bins != templates.bins)
        throw std::invalid_argument(std::string("backproject: the image is in ") + std::string(name(image.space)) +
                                    (image.normalised ? "'" : "") + " at " + std::to_string(image.bins) + " bins, the templates in " +
                                    std::string(name(templates.space)) + (templates.normalised ? "'" : "") + " at " +
                                    std::to_string(templates.bins) + " bins");
    check_bins(image.bins, p.bins);
    if (!(p.theta > 0.0 && p.theta <= 1.0)) throw std::invalid_argument("backproject: theta must be in (0, 1]");
    const CellCounts merged = p.bins == image.bins ? image : merge_counts(image, p.bins);

    Detections d;
    d.space = image.space;
    d.normalised = image.normalised;
    d.bins = p.bins;
    d.theta = p.theta;
    d.pixels = image.pixels;
    std::uint64_t positives[256] = {};
    for (std::size_t i = 0; i < merged.cells.size(); ++i) positives[merged.labels[i]] += merged.counts[i];

    struct Level {
        std::uint64_t h, tp, all;
    };
    std::vector<Level> levels;
    for (const ColourTemplate& t : templates.colours) {
        const Histogram h = merged_histogram(t, image.bins, p.bins, image.channels);
        ColourDetection c;
        c.label = t.label;
        c.positives = positives[t.label];
        c.template_cells = static_cast<std::uint32_t>(h.cells.size());
        // The image's counts in the template's cells: both sorted by cell.
        levels.clear();
        std::size_t i = 0;
        for (std::size_t k = 0; k < h.cells.size(); ++k) {
            while (i < merged.cells.size() && merged.cells[i] < h.cells[k]) ++i;
            Level l{h.counts[k], 0, 0};
            for (; i < merged.cells.size() && merged.cells[i] == h.cells[k]; ++i) {
                l.all += merged.counts[i];
                if (merged.labels[i] == t.label) l.tp += merged.counts[i];
            }
            if (l.all > 0) levels.push_back(l);
        }
        // Detected: h / max >= theta, evaluated as the map's value is.
        for (const Level& l : levels)
            if (static_cast<double>(l.h) / static_cast<double>(h.max) >= p.theta) {
                c.tp += l.tp;
                c.fp += l.all - l.tp;
            }
        c.fn = c.positives - c.tp;
        // Average precision over all thresholds: levels by value, descending.
        if (c.positives == 0) {
            c.ap = std::numeric_limits<double>::quiet_NaN();
        } else {
            std::sort(levels.begin(), levels.end(), [](const Level& a, const Level& b) { return a.h > b.h; });
            std::uint64_t tp = 0, all = 0;
            double ap = 0, recall = 0;
            for (std::size_t k = 0; k < levels.size();) {
                const std::uint64_t v = levels[k].h;
                for (; k < levels.size() && levels[k].h == v; ++k) tp += levels[k].tp, all += levels[k].all;
                const double r = static_cast<double>(tp) / static_cast<double>(c.positives);
                ap += (r - recall) * (static_cast<double>(tp) / static_cast<double>(all));
                recall = r;
            }
            if (all < image.pixels) {  // the pixels with value 0
                ap += (1.0 - recall) * (static_cast<double>(c.positives) / static_cast<double>(image.pixels));
            }
            c.ap = ap;
        }
        d.colours.push_back(c);
    }
    return d;
}

std::vector<std::uint8_t> encode_detections(const Detections& d) {
    std::vector<std::uint8_t> out;
    put(out, kMagic);
    put(out, kFormat);
    put(out, static_cast<std::int32_t>(d.space));
    put(out, static_cast<std::int32_t>(d.normalised));
    put(out, static_cast<std::int32_t>(d.bins));
    put(out, d.theta);
    put(out, d.pixels);
    put(out, static_cast<std::uint32_t>(d.colours.size()));
    for (const auto& c : d.colours) {
        put(out, c.label);
        put(out, c.positives);
        put(out, c.tp);
        put(out, c.fp);
        put(out, c.fn);
        put(out, c.ap);
        put(out, c.template_cells);
    }
    return out;
}

Detections decode_detections(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    if (get<std::uint32_t>(b, at) != kMagic || get<std::uint32_t>(b, at) != kFormat)
        throw std::runtime_error("detections: not a chromasweep detection table (format 1)");
    Detections d;
    const auto space = get<std::int32_t>(b, at);
    if (space < 0 || space >= static_cast<std::int32_t>(kSpaceCount)) throw std::runtime_error("detections: unknown space");
    d.space = static_cast<Space>(space);
    d.normalised = get<std::int32_t>(b, at) != 0;
    d.bins = get<std::int32_t>(b, at);
    d.theta = get<double>(b, at);
    d.pixels = get<std::uint64_t>(b, at);
    const auto n = get<std::uint32_t>(b, at);
    if (n > 255) throw std::runtime_error("detections: more colours than labels");
    for (std::uint32_t k = 0; k < n; ++k) {
        ColourDetection c;
        c.label = get<std::uint8_t>(b, at);
        c.positives = get<std::uint64_t>(b, at);
        c.tp = get<std::uint64_t>(b, at);
        c.fp = get<std::uint64_t>(b, at);
        c.fn = get<std::uint64_t>(b, at);
        c.ap = get<double>(b, at);
        c.template_cells = get<std::uint32_t>(b, at);
        d.colours.push_back(c);
    }
    if (at != b.size()) throw std::runtime_error("detections: trailing bytes");
    return d;
}

cv::Mat backproject_map(const cv::Mat& image_rgb, const cv::Mat& tpl_rgb, const cv::Mat& tpl_mask, Space space, bool pixelwise,
                        BlackConvention black, int bins) {
    if (image_rgb.type() != CV_8UC3 || tpl_rgb.type() != CV_8UC3) throw std::invalid_argument("backproject: expected 8-bit RGB images");
    if (tpl_mask.type() != CV_8UC1 || tpl_mask.size() != tpl_rgb.size())
        throw std::invalid_argument("backproject: the template mask must be 8-bit and the template's size");
    const ConvertOptions opt{pixelwise, black};
    const Quantiser q(space, opt, bins);
    std::unordered_map<std::uint32_t, std::uint32_t> cell_of;  // rgb -> cell, each colour converted once
    auto cell = [&](const std::uint8_t* px) {
        const std::uint32_t rgb = std::uint32_t{px[0]} << 16 | std::uint32_t{px[1]} << 8 | px[2];
        auto it = cell_of.find(rgb);
        if (it == cell_of.end()) it = cell_of.emplace(rgb, q.cell(convert_reference(space, px[0], px[1], px[2], opt))).first;
        return it->second;
    };
    std::unordered_map<std::uint32_t, std::uint64_t> hist;
    std::uint64_t max = 0;
    for (int y = 0; y < tpl_rgb.rows; ++y) {
        const std::uint8_t* px = tpl_rgb.ptr<std::uint8_t>(y);
        const std::uint8_t* m = tpl_mask.ptr<std::uint8_t>(y);
        for (int x = 0; x < tpl_rgb.cols; ++x)
            if (m[x]) max = std::max(max, ++hist[cell(px + 3 * x)]);
    }
    cv::Mat out(image_rgb.size(), CV_8UC1, cv::Scalar(0));
    if (max == 0) return out;
    for (int y = 0; y < image_rgb.rows; ++y) {
        const std::uint8_t* px = image_rgb.ptr<std::uint8_t>(y);
        std::uint8_t* o = out.ptr<std::uint8_t>(y);
        for (int x = 0; x < image_rgb.cols; ++x) {
            const auto it = hist.find(cell(px + 3 * x));
            if (it != hist.end()) o[x] = static_cast<std::uint8_t>(std::lround(255.0 * static_cast<double>(it->second) / static_cast<double>(max)));
        }
    }
    return out;
}

}  // namespace chromasweep
