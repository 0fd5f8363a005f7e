// The report's sample panel: for a colour, one image of the experiment that
// shows it, with the backprojection maps of that colour's template in its
// best and its worst space. The images and templates are found by walking
// the stored jobs back from a backproject job (backproject <- convert <-
// normalise <- the image stage; template <- convert <- ... <- the reference
// image) and read from their stored artifacts; the maps are recomputed
// with stages/backproject.hpp's backproject_map.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "db/store.hpp"
#include "pipeline/report/measures.hpp"
#include "pipeline/report/shared_reads.hpp"

namespace chromasweep::report {

struct ColourPick {
    std::string colour;  // group code
    std::string best_space;
    bool best_normalised = false;
    double best_f = 0;
    std::string worst_space;
    bool worst_normalised = false;
    double worst_f = 0;
};

struct SampleRow : ColourPick {
    std::string image_name;  // the image job's node and coordinates
    int bins = 0;
    cv::Mat image, truth, best_map, worst_map;  // 8-bit RGB; the colour's pixels (255); 8-bit maps
};

// One row a pick whose images can be found (none where the backproject
// node's inputs are not stored images, e.g. swatches with their artifacts
// collected). `store` is the report's read-only store; the detection cells
// of `reads` (measures.hpp) name each cell's best job: for a pick, the
// job of its best space at `theta` in `node` that found the most pixels of
// its colour, 64 bins preferred, then the smallest key.
// An image is named by its node and coordinates in the experiment.
std::vector<SampleRow> sample_maps(db::Store& store, const std::string& node, double theta, const std::vector<ColourPick>& picks, SharedReads& reads);

// The image, its ground truth, the best map and the worst map side by side,
// labelled, as a PNG.
// Throws std::runtime_error if the file cannot be written.
void write_sample_png(const std::string& path, const SampleRow& row);

}  // namespace chromasweep::report
