// One trial of the active visual search (issue 8; ../shared/SEARCH_AND_SCENES.md):
// a robot in an office (office.hpp) looks for one target, choosing each next
// view greedily by probability over cost, guided by the target's colour.
//
//   world      a 3-D probability grid over the floor (voxel edge `voxel`,
//              heights 0 to 2 m), uniform prior over the voxels outside walls;
//   actions    (position, camera yaw, tilt): positions on a lattice of free
//              cells `lattice` apart (4 robot radii) plus the robot's own;
//              yaws in 30-degree steps around the circle (the base turns; the
//              authors' camera pans 35-degree steps up to +-158 degrees of it:
//              about the same coverage), tilts -20, 0, +20 degrees;
//   P(view)    the probability in the voxels inside the camera's frustum,
//              between range_min and range_max, and not behind a wall;
//   cost       travel (shortest path length / speed) + turning (pan_rate a degree)
//              + look_time (processing, a fixed time a look);
//   greedy     the action of largest P(view) / cost;
//   a look     renders the robot's camera (width x height, with depth) from
//              one Embree scene built for the trial; the target is found
//              when at least min_pixels of its own pixels lie between
//              range_min and range_max (the detector is the same for every
//              space, so spaces differ in guidance alone); with
//              recognise_in_space, at least recognise_share of those must
//              also be recognised: their backprojection in the chosen space
//              >= theta (the no-colour baseline recognises every pixel);
//   update     after a look that did not find it, Bayes: every voxel a ray
//              crossed within range (before its hit) is seen, and
//              p(c) <- p(c) (1 - detect_probability), renormalised; rays
//              every few pixels, at most half a voxel apart at range_max,
//              each traversed voxel by voxel;
//   colour cue then every pixel whose surface lies beyond range_max (up to
//              cue_range) adds bias x its backprojection (0-1) to its
//              surface's voxel, a pixel counted as the ZED pixels (1280 x
//              1024 over the same field) it spans: the authors'
//              p <- p + 0.005 bp at the study's resolution, whatever ours; a
//              voxel keeps its best sighting (no gain from seeing it again);
//              renormalised;
//   stop       found, or time_cap seconds.
//
// Templates: the target's pixels in a close-up render of it alone under the
// office lights, in the chosen space and normalisation, at `bins` a channel.
// Deterministic: no randomness at all. Thread-safety: a pure function.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "stages/colour/space.hpp"
#include "stages/search/office.hpp"

namespace chromasweep::search {

struct SearchParams {
    int target = 0;                  // index into target_infos()
    std::optional<Space> space;      // colour guidance; nullopt: the no-colour baseline
    bool normalised = true;
    int bins = 64;
    int width = 320, height = 256;   // the robot camera's resolution (the ZED's / 4)
    double voxel = 0.2;
    double lattice = 1.0;
    double range_min = 0.5, range_max = 3.0;
    double detect_probability = 0.9;
    double bias = 0.005;             // probability a ZED pixel (1280 x 1024) of full backprojection adds to its voxel
    double cue_range = 12.0;         // m: surfaces seen between range_max and this are colour cues (12: the whole office)
    double theta = 0.1;
    int min_pixels = 8;
    // false: a target seen (min_pixels in range) is found, in every space:
    // the spaces differ only in how they guide the search; true: it must
    // also be recognised in the space (recognise_share of its pixels).
    bool recognise_in_space = false;
    double recognise_share = 0.5;
    double speed = 0.35;             // m/s (Pioneer 3 in the authors' planner)
    double pan_rate = 0.027;         // s a degree
    double look_time = 1.0;          // s of processing a look
    double time_cap = 1200.0;        // s
};

struct Look {
    Pose pose;           // where it looked from; yaw_deg = the camera's yaw
    double tilt_deg = 0;
    double time = 0;     // when the look ended, s
    double p_view = 0;   // P(view) when it was chosen
    int target_pixels = 0, recognised_pixels = 0;
    // The colour cue this look gave (pixels beyond range_max weighted by
    // their backprojection, in ZED pixels), and the part of it on the target.
    double cue = 0, cue_on_target = 0;
};

struct SearchResult {
    bool found = false;
    double time = 0;          // s: travel + turning + looks
    double path_length = 0;   // m
    int looks = 0;
    int biased_voxels = 0;    // voxels the colour bias raised
    std::vector<Look> trace;
    std::vector<std::array<double, 2>> path;  // every point the robot passed, (x, z)
    // The final probability grid, summed over height: nz rows of nx, for pictures.
    std::vector<double> floor_probability;
    int grid_nx = 0, grid_nz = 0;
};

// Throws std::invalid_argument on a bad target index, start index or parameter.
SearchResult run_search(const Office& office, int start, const SearchParams& p);

// What the pipeline keeps of a trial (the search stage's result).
struct TrialRecord {
    int target = 0, configuration = 0, start = 0;
    std::optional<Space> space;
    bool normalised = false;
    bool found = false;
    double time = 0, path_length = 0;
    int looks = 0;
    int first_in_view = 0;  // the look that first had target pixels in range (0: none did)
    double cue = 0, cue_on_target = 0;  // the colour cue over the trial (Look::cue), and on the target
};
TrialRecord record_of(const SearchResult& r, int target, int configuration, int start, const SearchParams& p);

// The search stage: one trial, from the office to its record.
struct TrialParams {
    OfficeParams office;
    int start = 0;
    SearchParams search;
};
TrialRecord run_trial(const TrialParams& p);
std::vector<std::uint8_t> encode_trial(const TrialRecord& t);
TrialRecord decode_trial(std::span<const std::uint8_t> bytes);

}  // namespace chromasweep::search
