// chromasweep recommend DATASET: "which colour space finds my object best?"
// in one command (docs/recommend.md). It finds the photos and their
// annotations (index PNG, Pascal VOC, LabelMe, COCO), checks every
// annotation before anything runs, writes an experiment manifest beside the
// database (editable, rerun with `submit`), runs it with the usual caching,
// and prints per class the spaces tied for best by F and by average
// precision, with intervals, the discriminability ranking and a line of
// advice; then writes the HTML report.
//
// Templates never see the image they score: k-fold cross-validation over the
// photos (each photo's fold from a seeded hash of its file name, so adding
// photos moves none; leave-one-out for small sets), or a named training split,
// or a colour chart photographed in the set.
// Thread-safety: for the command line's own thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/cli/command_support.hpp"
#include "pipeline/report/section.hpp"

namespace chromasweep::cli {

struct RecommendArgs {
    std::string dataset;
    std::string classes;       // "": DATASET/classes.json if there, else the format's default
    std::string format;        // png | voc | labelme | coco; "": found from the folder
    std::string annotations;   // coco: the COCO file; "": DATASET/annotations.json or the one COCO file in DATASET
    std::string folds = "5";   // K, or "loo"
    bool folds_given = false;  // --folds on the command line (it does not go with --train or --chart)
    std::uint64_t seed = 1;    // of the fold assignment
    std::string train;         // a file list or a folder: a named training split instead of folds
    std::string chart;         // an image of the set whose labelled patches are the templates instead
    std::string spaces = "study";
    std::string bins = "16,32,64,128";
    std::string out;           // "": results/recommend-<dataset name>
    int top = 5;               // discriminability: how many spaces to list
    bool learned = false;      // also a space learned per class from the templates' pixels (docs/beyond.md)
};

// How the photos were split, for the output and the report.
struct FoldPlan {
    int folds = 0;             // 0: not cross-validated
    bool leave_one_out = false;
    std::vector<int> fold_of;  // per photo, in the listing order
};

// The fold of a photo: a seeded 64-bit hash of its file name, mod folds.
int fold_of_name(const std::string& file_name, std::uint64_t seed, int folds);

// Exit status: 0 done; 1 some jobs failed (the answer is from the rest); 2
// bad input (the dataset, an annotation, an option: each problem named,
// nothing run or written); 3 the database in use; 130 stopped.
int recommend_command(const RecommendArgs& a, const Common& c, const pipeline::StageRegistry& reg, const std::vector<report::Section>& sections);

}  // namespace chromasweep::cli
