// `chromasweep office`: the visual-search office of a seed and configuration
// (stages/search/office.hpp), to look at: a summary, the occupancy map as a
// PNG, the robot's view from a start pose, the scene as JSON.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "stages/search/search.hpp"

namespace chromasweep::cli {

struct OfficeArgs {
    std::uint64_t seed = 1;
    int configuration = 0;
    std::string map;         // PNG of the occupancy map, targets and starts
    int view = -1;           // a start pose (0-3) to render from
    double pan = 0, tilt = 0;
    int width = 640, height = 512;
    std::string out, labels; // the view and its label mask
    std::string save_scene;
};

// Throws std::runtime_error on files that cannot be written.
int run_office(const OfficeArgs& a, std::ostream& out);

// `chromasweep search`: one trial of the visual search in an office, printed
// (and drawn: the floor plan, the path, the looks, the final probability).
// Its parameters are the search stage's (the command line's options mirror
// them, pipeline/cli/stage_options.hpp).
struct SearchArgs {
    search::TrialParams trial;
    std::string space;  // as given ("XYZ'", "none"), for the summary line
    std::string png;
};

// Throws std::runtime_error on a file that cannot be written.
int run_search_trial(const SearchArgs& a, std::ostream& out);

}  // namespace chromasweep::cli
