#include "stages/backproject.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/bytes.hpp"
#include "stages/detail/radix_sort.hpp"
#include "stages/distinct.hpp"

namespace chromasweep {
namespace {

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

constexpr const char* kWhat = "detections";
constexpr std::uint32_t kMagic = 0x54454443;  // "CDET"
// Format 2: each colour's counts as varints (format 1 had them as 8 bytes
// each): 580 bytes a job down to about 300, 0.2 GB of the paper sweep.
// Format 1 is still read.
constexpr std::uint32_t kFormatFixed = 1;
constexpr std::uint32_t kFormat = 2;

}  // namespace

int bins_per_channel(const BackprojectParams& p) {
    if (p.binning == Binning::Count) return p.bins;
    if (p.bins < 1 || p.bins > 256 || 256 % p.bins != 0)
        throw std::invalid_argument("backproject: a bin width of " + std::to_string(p.bins) + " does not divide 0-255 (256 levels) evenly");
    return 256 / p.bins;
}

Detections detect(const CellCounts& image, const Templates& templates, const BackprojectParams& p) {
    if (templates.learned) {
        // Each class in its own learned space: the image's RGB counts mapped
        // through the class's projection, then backprojected as any space's.
        if (image.normalised != templates.normalised)
            throw std::invalid_argument("backproject: the image is " + display_name(image.space, image.normalised) +
                                        ", the learned templates were trained on " + display_name(Space::RGB, templates.normalised));
        if (image.black != templates.black)
            throw std::invalid_argument(std::string("backproject: the image's black convention is ") + (image.black == BlackConvention::Grey ? "grey" : "zero") +
                                        ", the learned templates' " + (templates.black == BlackConvention::Grey ? "grey" : "zero"));
        if (image.rounded != templates.rounded || image.conversion != templates.conversion)
            throw std::invalid_argument("backproject: the image and the learned templates were made under different conventions (normalisation rounding or conversion)");
        Detections out;
        const auto inputs = learned_inputs(image, *templates.learned);
        Templates one = templates;
        one.learned = nullptr;
        one.colours.clear();
        for (const ColourTemplate& t : templates.colours) {
            const ClassProjection* proj = templates.learned->find(t.label);
            if (!proj) throw std::invalid_argument("backproject: learned templates without a projection for label " + std::to_string(t.label));
            const CellCounts counts = project_counts(image, inputs, *proj, templates.space, templates.bins);
            one.colours = {t};
            Detections d = detect(counts, one, p);
            if (out.colours.empty()) {
                out = d;
                out.colours.clear();
            }
            out.colours.push_back(d.colours.front());
        }
        return out;
    }
    if (image.space != templates.space || image.normalised != templates.normalised || image.black != templates.black ||
        image.bins != templates.bins)
        throw std::invalid_argument("backproject: the image is in " + display_name(image.space, image.normalised) + " at " +
                                    std::to_string(image.bins) + " bins, the templates in " + display_name(templates.space, templates.normalised) +
                                    " at " + std::to_string(templates.bins) + " bins");
    if (image.rounded != templates.rounded || image.conversion != templates.conversion)
        throw std::invalid_argument(std::string("backproject: the image and the templates were made under different conventions (normalisation ") +
                                    (image.rounded ? "uint8" : "exact") + " vs " + (templates.rounded ? "uint8" : "exact") + ", conversion " +
                                    (image.conversion == Conversion::OpenCV ? "opencv" : "cie") + " vs " +
                                    (templates.conversion == Conversion::OpenCV ? "opencv" : "cie") + ")");
    if (!(p.theta > 0.0 && p.theta <= 1.0)) throw std::invalid_argument("backproject: theta must be in (0, 1]");
    const int bins = bins_per_channel(p);
    const CellCounts merged = bins == image.bins ? image : merge_counts(image, bins);  // checks that bins divides
    const bool any = p.threshold == Threshold::Any, map8 = p.threshold == Threshold::Map8;

    if (classes_or_wheel(image.classes) != classes_or_wheel(templates.classes))
        throw std::invalid_argument("backproject: the image's classes (" + classes_or_wheel(image.classes).names() + ") are not the templates' (" +
                                    classes_or_wheel(templates.classes).names() + ")");
    Detections d;
    d.classes = templates.classes;
    d.space = image.space;
    d.normalised = image.normalised;
    d.bins = bins;
    d.theta = any ? 0.0 : map8 ? kMap8Theta : p.theta;
    std::uint64_t cell_count = 1;
    for (int c = 0; c < image.channels; ++c) cell_count *= static_cast<std::uint64_t>(bins);
    d.pixels = image.pixels;
    std::uint64_t positives[256] = {};
    for (std::size_t i = 0; i < merged.cells.size(); ++i) positives[merged.labels[i]] += merged.counts[i];

    struct Level {
        std::uint64_t h, tp, all;
    };
    std::vector<Level> levels;
    for (const ColourTemplate& t : templates.colours) {
        const Histogram h = merged_histogram(t, image.bins, bins, image.channels);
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
        // Detected: h / max >= theta, evaluated as the map's value is; any h > 0;
        // or the 8-bit min-max scaled map > 0, in integers: 510 (h - min) > max - min.
        std::uint64_t h_min = 0;
        if (h.cells.size() == cell_count) h_min = *std::min_element(h.counts.begin(), h.counts.end());
        auto detected = [&](std::uint64_t v) {
            if (any) return v > 0;
            if (map8) return h.max > h_min && 510 * (v - h_min) > h.max - h_min;
            return static_cast<double>(v) / static_cast<double>(h.max) >= p.theta;
        };
        for (const Level& l : levels)
            if (detected(l.h)) {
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
    detail::put_header(out, kMagic, kFormat);
    detail::put_raw(out, static_cast<std::int32_t>(d.space));
    detail::put_raw(out, static_cast<std::int32_t>(d.normalised));
    detail::put_raw(out, static_cast<std::int32_t>(d.bins));
    detail::put_raw(out, d.theta);
    detail::put_raw(out, d.pixels);
    detail::put_raw(out, static_cast<std::uint32_t>(d.colours.size()));
    for (const auto& c : d.colours) {
        detail::put_raw(out, c.label);
        detail::put_varint(out, c.positives);
        detail::put_varint(out, c.tp);
        detail::put_varint(out, c.fp);
        detail::put_varint(out, c.fn);
        detail::put_raw(out, c.ap);
        detail::put_varint(out, c.template_cells);
    }
    append_class_trailer(out, d.classes);
    return out;
}

Detections decode_detections(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    std::size_t format_at = 4;
    const bool fixed = b.size() >= 8 && detail::get_raw<std::uint32_t>(b, format_at, kWhat) == kFormatFixed;
    detail::expect_header(b, at, kWhat, kMagic, fixed ? kFormatFixed : kFormat);
    Detections d;
    d.space = detail::get_space(b, at, kWhat);
    d.normalised = detail::get_raw<std::int32_t>(b, at, kWhat) != 0;
    d.bins = detail::get_raw<std::int32_t>(b, at, kWhat);
    d.theta = detail::get_raw<double>(b, at, kWhat);
    d.pixels = detail::get_raw<std::uint64_t>(b, at, kWhat);
    const auto n = detail::get_raw<std::uint32_t>(b, at, kWhat);
    if (n > 255) throw std::runtime_error("detections: more colours than labels");
    for (std::uint32_t k = 0; k < n; ++k) {
        ColourDetection c;
        c.label = detail::get_raw<std::uint8_t>(b, at, kWhat);
        if (fixed) {
            c.positives = detail::get_raw<std::uint64_t>(b, at, kWhat);
            c.tp = detail::get_raw<std::uint64_t>(b, at, kWhat);
            c.fp = detail::get_raw<std::uint64_t>(b, at, kWhat);
            c.fn = detail::get_raw<std::uint64_t>(b, at, kWhat);
            c.ap = detail::get_raw<double>(b, at, kWhat);
            c.template_cells = detail::get_raw<std::uint32_t>(b, at, kWhat);
        } else {
            c.positives = detail::get_varint(b, at, kWhat);
            c.tp = detail::get_varint(b, at, kWhat);
            c.fp = detail::get_varint(b, at, kWhat);
            c.fn = detail::get_varint(b, at, kWhat);
            c.ap = detail::get_raw<double>(b, at, kWhat);
            const std::uint64_t cells = detail::get_varint(b, at, kWhat);
            if (cells > 0xffffffffu) throw std::runtime_error("detections: more template cells than a 32-bit count");
            c.template_cells = static_cast<std::uint32_t>(cells);
        }
        d.colours.push_back(c);
    }
    d.classes = read_class_trailer(b, at, "detections");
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
        if (it == cell_of.end()) it = cell_of.emplace(rgb, q.pixel_cell(px[0], px[1], px[2])).first;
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
