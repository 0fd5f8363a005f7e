// Real photographs with per-pixel ground truth, in the dataset layout of
// docs/datasets.md:
//
//   <dataset>/images/<name>.<ext>   8-bit RGB (any format OpenCV reads; PNG in the shipped set)
//   <dataset>/labels/<name>.png     8-bit single channel, same size: 0 = not ground truth,
//                                   1..12 = bg, b, g, gy, o, or, r, rv, vb, v, yo, y
//
// Colour-checker charts come two more ways: patch rectangles a user gives on
// their own chart photo, and the chart's published reference sRGB values
// drawn as flat patches; both become labelled images, so templates are built
// from them by the same template stage as from any labelled image.
// Thread-safety: pure functions.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "stages/image.hpp"

namespace chromasweep {

// The photo stage's parameter: the photo; its mask is found by label_path_for.
struct PhotoParams {
    std::filesystem::path image;
};

// <dataset>/labels/<stem>.png for <dataset>/images/<stem>.<ext>.
std::filesystem::path label_path_for(const std::filesystem::path& image);

// Reads a photo and its label mask, whose values are 0 (background), 255
// (ignore) or classes of `classes` (nullptr: the colour wheel's 1..12).
// Throws std::runtime_error naming the file: unreadable or not an image, a
// mask that is not 8-bit single channel, sizes that differ, an undeclared
// label (with its pixel). The image's class set is left unset (the wheel's).
LabelledImage read_photo(const std::filesystem::path& image, const std::filesystem::path& labels, const ClassSet* classes = nullptr);

// Throws std::runtime_error naming `file`, the first value of `mask` that is
// neither 0, 255 nor a class of `classes`, and a pixel that has it.
void check_label_values(const cv::Mat& mask, const ClassSet& classes, const std::filesystem::path& file);

// One patch of a chart photo: the rectangle [x, x + w) x [y, y + h) serves
// colour group `label` (1..12).
struct ChartPatch {
    int label = 0;
    int x = 0, y = 0, w = 0, h = 0;
};

// "r 10 20 30 30; g 50 20 30 30": a group code and x y w h a patch,
// separated by ';'. Throws std::invalid_argument saying what is wrong.
std::vector<ChartPatch> parse_chart_patches(const std::string& text);

// The photo labelled by its patches only (everything else 0). Throws
// std::runtime_error naming the file when it cannot be read or a patch
// falls outside it, or two patches overlap.
LabelledImage read_chart_patches(const std::filesystem::path& image, const std::vector<ChartPatch>& patches);

// The chart_patches stage's parameters.
struct ChartPatchesParams {
    std::filesystem::path image;
    std::vector<ChartPatch> patches;
};

// The 18 chromatic patches of the X-Rite (GretagMacbeth) ColorChecker
// Classic at their published sRGB values, each `size` pixels square,
// labelled by the group whose CIELAB hue is nearest its own
// (docs/datasets.md lists the table). Neutral patches are left out.
struct ReferencePatch {
    const char* name;
    unsigned char r, g, b;
    int label;  // 1..12
};
const std::vector<ReferencePatch>& colorchecker_reference();
LabelledImage colorchecker_image(int size);

// The chart_reference stage's parameter.
struct ChartReferenceParams {
    int size = 32;  // pixels a side of each patch
};

}  // namespace chromasweep
