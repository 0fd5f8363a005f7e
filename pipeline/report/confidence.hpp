// Which differences in a ranking are real (docs/confidence.md): every
// detectability, discriminability and search ranking of an experiment with a
// bootstrap interval for each configuration, its paired difference from the
// best one (bootstrap interval, bootstrap p, Wilcoxon signed-rank p, both
// Holm-corrected across the ranking) and whether it is tied with the best.
//
// Scores are averages over resampling units: the image a result was computed
// on (a render's scene condition, shape x camera x lighting, whose colours
// stay together; a photograph) or the search trial (office seed x
// configuration x start, whose targets stay together). A unit is a result's
// coordinates without the ranking's own (space, normalisation, bins, theta;
// the search's target). Every configuration is resampled on the same units,
// so differences are paired. Units missing a configuration (an unfinished
// run) are left out, and the count of units is in every row.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "db/sqlite.hpp"

namespace chromasweep::report {

struct ConfidenceOptions {
    int resamples = 2000;  // 100 to 20000
    std::uint64_t seed = 1;
    double level = 0.95;  // of the intervals; tied: Holm-adjusted bootstrap p >= 1 - level
    int threads = 0;      // 0: every core
};

// One configuration in one ranking.
// The experiment's rank_with joins, node -> the node whose rankings it joins
// (from its stored manifest); reports show a joined node's results in that node's tables.
std::map<std::string, std::string> rank_with_joins(db::Database& d, const std::string& experiment);

struct RankedConfig {
    std::string node;
    std::string analysis;  // detectability | discriminability | search
    std::string measure;   // f_measure | recall | precision | ap | silhouette_em | time
    double theta = 0;      // detectability's threshold (0 otherwise)
    std::int64_t bins = 0; // discriminability's bins (0 otherwise)
    std::string scope;     // original | normalised | combined (the search: combined)
    std::string subset;    // "": the whole ranking; a colour code (detectability) or a target (search)
    std::string space, label;
    bool normalised = false;
    double value = 0, lo = 0, hi = 0;  // the score and its interval
    std::int64_t rank = 0;             // 1 + the configurations strictly better
    std::string best;                  // the best configuration's label (equal scores: by name)
    double diff = 0, diff_lo = 0, diff_hi = 0;  // value - best's value, and its paired interval
    double p_bootstrap = 1, p_bootstrap_holm = 1;
    double wilcoxon = 0, p_wilcoxon = 1, p_wilcoxon_holm = 1;  // on the units' own scores
    bool tied = false;                                      // with the best (the best itself: true)
    std::int64_t units = 0;
    std::string unit;  // what a unit is: the coordinates that name it, e.g. "shape x camera x lighting"
    bool lower_is_better = false;
    int resamples = 0;
    std::uint64_t seed = 0;
    double level = 0.95;
};

// Every ranking of the experiment's results, in a fixed order (node, analysis,
// theta, bins, measure, subset, scope, then configurations by name). The same
// database content and options give the same rows, bit for bit, whatever the
// threads.
std::vector<RankedConfig> compute_confidence(db::Database& d, const std::string& experiment, const ConfidenceOptions& o = {});

// One ranking of configurations (space, normalised) by the mean over units of
// their per-unit values (values[c * units + u]; NaN: undefined, left out of
// the mean), within original, normalised and combined, as discriminability
// ranks; for tests and tools. Rows as compute_confidence's, node and
// analysis empty.
std::vector<RankedConfig> rank_unit_means(const std::vector<std::pair<std::string, bool>>& configs, int units, const std::vector<double>& values,
                                          bool lower_is_better, const ConfidenceOptions& o = {});

// The rows stored for the experiment (table rankings, written after every
// run), in the order above; none: empty.
std::vector<RankedConfig> read_confidence(db::Database& d, const std::string& experiment);

// Replaces the experiment's stored rows, in one transaction, and records
// them as computed from its latest run (meta `rankings_run:<experiment id>`).
void store_confidence(db::Database& d, const std::string& experiment, const std::vector<RankedConfig>& rows, const ConfidenceOptions& o);

// Whether the stored rows were computed from the experiment's latest run
// (with these options, when given): a run since (even one killed) makes
// them stale.
bool confidence_is_current(db::Database& d, const std::string& experiment, const ConfidenceOptions* o = nullptr);

// Records the stored rows as current for the latest run, which changed no
// result (every job cached, the same jobs: RunSummary::membership_changed).
void confirm_confidence(db::Database& d, const std::string& experiment);


// The stored rows if they are current, else computed (never written): a
// database made before the rankings table, or after a run that was stopped.
std::vector<RankedConfig> confidence_of(db::Database& d, const std::string& experiment);

// The rows of one ranking: analysis, node, measure, scope, subset, and theta
// or bins; in name order.
std::vector<const RankedConfig*> ranking(const std::vector<RankedConfig>& all, const std::string& analysis, const std::string& node,
                                         const std::string& measure, const std::string& scope, const std::string& subset, double theta = 0,
                                         std::int64_t bins = 0);

// The labels tied with the best, best first, then by name.
std::vector<std::string> tied_group(const std::vector<const RankedConfig*>& rows);

// The row of a label in a ranking; none: nullptr.
const RankedConfig* row_of(const std::vector<const RankedConfig*>& rows, const std::string& label);

// ---- as text ----

// "C1C2C3', Nopp' (2 of 21)": the labels tied with the best, best first.
std::string tied_text(const std::vector<const RankedConfig*>& rows);

// "; tied with it: Nopp', rg' (3 of 42 tied)" when others are tied with the
// best, else "".
std::string tied_with_text(const std::vector<const RankedConfig*>& rows);

// How the intervals were made: "95 % intervals: bootstrap over 30 units
// (camera x lighting x shape), 2000 resamples, seed 1; ...".
std::string confidence_note(const RankedConfig& any);

// A ranking, best first (equal scores by name): rank, label, score, its
// interval, the paired difference from the best and its interval, the
// Holm-adjusted p of the bootstrap and of Wilcoxon's test, and "tied".
void print_ranking(const std::vector<const RankedConfig*>& rows, const std::string& score_name, int digits, std::ostream& out);

}  // namespace chromasweep::report
