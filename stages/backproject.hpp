// Histogram backprojection (Swain & Ballard), scored against ground truth
// from cell counts alone.
//
// A template's histogram h over the cells of `bins` equal-width bins per
// channel gives every pixel the value h(cell(pixel)) / max h: the
// backprojection map. A pixel is detected for a colour when its value is at
// least theta. The map is a function of the cell alone, so the true
// positives (detected pixels of that colour), false positives (detected
// pixels of any other label, background included) and false negatives
// follow from the image's joint (cell, label) counts, without the pixels
// (DESIGN.md). Coarser bin counts are exact merges of the finest cells.
//
// Average precision, over every threshold: the pixels ranked by map value,
// AP = sum over the distinct values v, descending, of (R(v) - R(v+)) P(v),
// where R and P are recall and precision of "value >= v"; the last value is
// 0 (every pixel detected) when some pixels' cells are not in the template.
// This is scikit-learn's average_precision_score on per-pixel scores
// (scripts/check_sklearn_ap.py checks it).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "stages/convert.hpp"
#include "stages/templates.hpp"

namespace chromasweep {

// What the `bins` parameter counts.
enum class Binning : int {
    Count,  // bins per channel
    Width,  // the width of a bin on a channel scaled to 0-255: 256 / bins bins per channel ("the larger the bins, the more tolerant")
};

// When a pixel counts as detected.
enum class Threshold : int {
    Theta,  // where the map h / max h is at least theta
    Any,    // where its cell holds any template mass, h > 0; stored as theta 0
    // Where the study's 8-bit map is > 0: calcBackProject of the histogram
    // min-max scaled to 0-255, saturate_cast to 8 bits (halves to even), so
    // round(255 (h - min h) / (max h - min h)) > 0, min h over every cell of
    // the histogram (0 unless the template fills them all); about
    // h / max h > 1/510. Stored as theta 1/510.
    Map8,
};

// The theta stored for Threshold::Map8.
inline constexpr double kMap8Theta = 1.0 / 510.0;

struct BackprojectParams {
    int bins = 32;
    double theta = 0.1;  // detected where h / max h >= theta
    Binning binning = Binning::Count;
    Threshold threshold = Threshold::Theta;
};

// The bins per channel the parameters give; throws std::invalid_argument
// when a width does not divide 256.
int bins_per_channel(const BackprojectParams& p);

struct ColourDetection {
    std::uint8_t label = 0;
    std::uint64_t positives = 0;  // pixels of this label in the image
    std::uint64_t tp = 0, fp = 0, fn = 0;
    double ap = 0;                // NaN when the image has no pixel of this label
    std::uint32_t template_cells = 0;
};

struct Detections {
    Space space = Space::RGB;
    bool normalised = false;
    int bins = 0;      // per channel
    double theta = 0;  // 0: Threshold::Any
    std::uint64_t pixels = 0;
    std::vector<ColourDetection> colours;  // one per template colour, ascending label
    std::shared_ptr<const ClassSet> classes;  // the templates'; nullptr: the colour wheel's
};

// Throws std::invalid_argument when image and templates differ in space,
// normalisation, black convention or finest bins, or bins does not divide them.
Detections detect(const CellCounts& image, const Templates& templates, const BackprojectParams& p);

std::vector<std::uint8_t> encode_detections(const Detections& d);
Detections decode_detections(std::span<const std::uint8_t> bytes);

// The backprojection map itself, for inspection: the template is the pixels
// of `tpl` where `tpl_mask` is non-zero; result CV_8UC1, round(255 h / max h)
// (0 everywhere if the template is empty). Both images 8-bit RGB.
cv::Mat backproject_map(const cv::Mat& image_rgb, const cv::Mat& tpl_rgb, const cv::Mat& tpl_mask, Space space, bool pixelwise,
                        BlackConvention black, int bins);

}  // namespace chromasweep
