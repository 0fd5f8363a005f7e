// The numbers the reports print, each defined once. They come from the
// views (docs/database.md; declared beside their stages in
// pipeline/registry/) and are summarised here, so that the text report and
// the HTML page print the same rankings, averages and gains, and a test can
// hold every one of them to its view (tests/report/test_reports_read_views.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "db/sqlite.hpp"

namespace chromasweep::report {

// ---- detectability ----------------------------------------------------------

// One row of detectability_by_colour: one configuration and colour, the
// study's scores averaged over the bin counts. NaN where SQL has NULL (a
// colour with no pixels has no recall; an image set without it no AP).
struct ColourScore {
    std::string node;
    double theta = 0;
    std::string space, label, colour;
    bool normalised = false;
    double recall = 0, precision = 0, f = 0, ap = 0;
    std::int64_t images = 0, bin_counts = 0;
};

// The mean of the defined values, as SQL's avg (NaN: none), of a sum that
// does not depend on the order the values come in: each value in [-1, 1]
// is added as an integer multiple of 2^-80 (exactly, for a ratio of counts
// below 2^27; deeper bits are cut), and the mean is the exact sum rounded
// once. Two configurations with the same values on every image (C1C2C3 and
// its normalised twin) are then tied exactly, whatever order their images
// were read in; a sum in double would differ by the last bit between two
// orders. Values outside [-1, 1] are summed in double.
struct Mean {
    __extension__ using Fixed = __int128;
    Fixed fixed = 0;
    double beyond = 0;
    std::int64_t n = 0;
    void add(double v) {
        if (v != v) return;
        ++n;
        if (v >= -1.0 && v <= 1.0) fixed += static_cast<Fixed>(std::ldexp(v, 80));
        else beyond += v;
    }
    double sum() const { return std::ldexp(static_cast<double>(fixed), -80) + beyond; }
    double get() const { return n ? sum() / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN(); }
};

// One (node, theta, configuration, bins, colour) of an experiment's
// backprojections: the counts summed over its images (what the
// detectability view's micro scores are made of) and the means over its
// images of each image's own scores (the macro averages). Where an image's
// score is undefined: left out (recall without positives, precision and F
// with nothing detected), or, for precision0 and f0, counted as 0.
struct DetectionCell {
    std::string node;
    double theta = 0;
    std::string space;
    bool normalised = false;
    std::int64_t bins = 0;
    std::string colour;
    std::int64_t images = 0, tp = 0, fp = 0, fn = 0;
    Mean ap, recall, precision, precision0, f, f0;
    // Of the images with pixels of the colour: the backproject job that
    // found the most of them (ties: the smallest key); best_tp -1: none.
    std::int64_t best_tp = -1;
    std::string best_job;
};

// Every cell of an experiment (of one node; "" for every node), in that
// key order: its rows of backproject_counts_by_experiment, summed here in
// one pass (shared_reads.hpp) instead of by the views' GROUP BY, which
// sorts the 9.6 M rows of the paper sweep (23 s a query where this takes 3).
std::vector<DetectionCell> read_detection_cells(db::Database& d, const std::string& experiment, const std::string& node);


// Every row of an experiment (of one node; "" for every node), by node,
// then theta, then configuration, then colour: the rows of the
// detectability_by_colour view, made from read_detection_cells (or from
// `cells`, when the caller has read them).
std::vector<ColourScore> read_detectability(db::Database& d, const std::string& experiment, const std::string& node);
std::vector<ColourScore> read_detectability(db::Database& d, const std::string& experiment, const std::string& node,
                                            const std::vector<DetectionCell>& cells);

// One configuration's scores averaged over the colours: what the
// detectability_ranking view gives (SQL's avg: NaN values left out; a mean
// of none is NaN).
struct SpaceScore {
    std::string space, label;
    bool normalised = false;
    double recall = 0, precision = 0, f = 0, ap = 0;
    int colours = 0;
};

// The configurations of rows of one node and theta, best F first; equal F by
// space name, original before normalised.
std::vector<SpaceScore> rank_spaces(const std::vector<const ColourScore*>& rows);

enum class Measure { Recall, Precision, F };
double value(const ColourScore& s, Measure m);

// The configurations of one colour (rows of one node and theta), best first
// by a measure, those where it is undefined left out; ties as rank_spaces.
std::vector<const ColourScore*> rank_for_colour(const std::vector<const ColourScore*>& rows, const std::string& colour, Measure m);

// ---- discriminability -------------------------------------------------------

// One row of the discriminability view: a configuration's mean silhouettes,
// ARI and NMI over the images where each is defined (NaN: none).
struct Separation {
    std::string node, label;
    std::int64_t bins = 0;
    bool normalised = false;
    double em = 0, gt = 0, ari = 0, nmi = 0;
    std::int64_t images = 0, scored = 0;
};

// By node, bins, then best silhouette of the EM clustering first (unscored
// last); equal ones by space name, original before normalised.
std::vector<Separation> read_discriminability(db::Database& d, const std::string& experiment, const std::string& node);

// ---- search -----------------------------------------------------------------

// One row of the search view: a configuration's trials for one target.
struct TargetTime {
    std::string node, target, label;
    double mean = 0, best = 0;  // best: NaN when no trial found it
    std::int64_t trials = 0, found = 0;
};

// By node, then target (the office's order), then fastest first; equal
// times by label.
std::vector<TargetTime> read_search(db::Database& d, const std::string& experiment, const std::string& node);

// One row of search_by_space: a configuration's mean times averaged over
// the targets, with its looks and the share of its colour cue that fell on
// the target (each target's share, averaged; NaN without a cue).
struct SpaceTime {
    std::string node, label;
    double mean = 0, looks = 0, cue_share = 0;
    std::int64_t targets = 0, trials = 0, found = 0;
};

// By node, then fastest first; equal times by label.
std::vector<SpaceTime> read_search_by_space(db::Database& d, const std::string& experiment, const std::string& node);

// The best colour space against the worst and against no colour, from one
// node's ranked rows: the share of time saved, NaN where there is no such pair.
struct SearchGains {
    const SpaceTime* best = nullptr;   // the fastest colour space (not "no colour")
    const SpaceTime* worst = nullptr;  // the slowest colour space, when there are two or more
    const SpaceTime* none = nullptr;   // the no-colour baseline
    double against_worst = 0, against_none = 0;  // 100 (t_other - t_best) / t_other
};
SearchGains search_gains(const std::vector<const SpaceTime*>& ranked);

// Each configuration's time minus `best`'s on the same trial (every
// coordinate of the trial but its space alike): mean, the half width of
// its 95 % interval (normal approximation), and the trials slower and faster.
struct PairedDifference {
    std::string label;
    double mean = 0, half_width = 0;
    int trials = 0, slower = 0, faster = 0;
};
std::vector<PairedDifference> paired_differences(db::Database& d, const std::string& experiment, const std::string& node,
                                                 const std::string& best, const std::vector<std::string>& labels);

}  // namespace chromasweep::report
