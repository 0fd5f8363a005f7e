// The study's claims checked from a results database (docs/conventions.md):
// each claim of experiments/claims/study-claims.json (a ranking statement of
// the study's sections IV-V or a top-3 cell of its Tables 2-4, with its
// words and where they are) is a rule on the rankings with their intervals
// (confidence.hpp), judged for every convention set the database holds: a
// detectability, discriminability or search node of an experiment on the
// claim's dataset, with the conventions its jobs ran under.
//
//   holds          true of the point estimates;
//   consistent     not, but not told apart: the configurations it names
//                  outside the claimed places are tied with the best (an
//                  order: the two intervals overlap);
//   contradicted   neither;
//   not checked    the ranking lacks a configuration the claim names.
#pragma once

#include <array>
#include <functional>

#include <nlohmann/json.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/report/confidence.hpp"
#include "pipeline/report/section.hpp"

namespace chromasweep::report {

// A convention parameter of a stage (pipeline::ParamSpec::convention), as
// the claims report names the conventions a node ran under.
struct ConventionParam {
    std::string stage, name, default_value, study_value;
    std::function<bool(const nlohmann::json& params)> applies;  // ParamSpec::convention_applies; empty: always
};

struct ClaimRule {
    std::string kind;  // top | order | all_order
    std::string analysis, measure, scope, subset;
    std::vector<std::string> labels;  // top
    int within = 0;                   // top
    std::vector<std::pair<std::string, std::string>> pairs;  // order (one), all_order: (better, worse)
};

struct Claim {
    std::string id, where, words, dataset, note;
    ClaimRule rule;
    bool has_score = false;  // the study printed a best score (table cells)
    double score = 0;
};

// Reads and checks a claims file. Throws ReportError naming the file and the
// JSON path of what is wrong.
std::vector<Claim> load_claims(const std::string& path);
std::vector<Claim> parse_claims(const std::string& text, const std::string& file);

// One convention set: a node's ranking of one theta (detectability) or bin
// count (discriminability) in one experiment.
struct ConventionSet {
    std::string experiment, node, analysis, dataset;  // dataset: synthetic | real | search | ""
    double theta = 0;
    std::int64_t bins = 0;
    std::string conventions;  // "rounding exact, conversion cie, binning count, threshold theta"
    bool study = false;       // every convention at its study value
};

enum class Verdict { Holds, Consistent, Contradicted, NotChecked };
const char* verdict_text(Verdict v);

struct ClaimCheck {
    const Claim* claim;
    const ConventionSet* set;
    Verdict verdict;
    std::string numbers;  // what the verdict rests on
};

// The convention sets of every experiment in the database, and each claim of
// their dataset and analysis judged on each.
struct ClaimsResult {
    std::vector<ConventionSet> sets;
    std::vector<ClaimCheck> checks;  // by set, then claim order
    // Experiments not judged because they rank spaces beyond the study's 21.
    std::vector<std::string> beyond_the_study;
};
// The detectability, discriminability and search nodes of every experiment
// (or the one named), with their datasets and conventions, by experiment;
// theta and bins not yet set.
// `reads`: the named experiment's shared reads, when the caller has them.
std::vector<std::pair<std::string, std::vector<ConventionSet>>> base_convention_sets(db::Database& d, const std::vector<ConventionParam>& conventions,
                                                                                     const std::string& experiment = "", SharedReads* reads = nullptr);

// `known`: the rankings of `experiment`, already computed.
ClaimsResult check_claims(db::Database& d, const std::vector<Claim>& claims, const std::vector<ConventionParam>& conventions,
                          const std::string& experiment = "", const std::vector<RankedConfig>* known = nullptr, SharedReads* reads = nullptr);

// The text report: counts per convention set, then every claim's verdicts.
void print_claims(const ClaimsResult& r, const std::vector<Claim>& claims, const std::string& source, std::ostream& out);

// Tables 2 and 3's magnitudes: for every detectability convention set (a
// node and theta on the synthetic or real dataset) and each averaging rule,
// the best score over configurations of each colour and measure the study
// prints a best score for (the claims with a score).
//   micro   the counts pooled over images, then the mean over bin counts (the views'; undefined precision 0)
//   macro   the mean over images of each image's score (undefined ones left out), then over bin counts
//   macro0  the same with an undefined precision or F counted as 0
inline constexpr const char* kAveragings[] = {"micro", "macro", "macro0"};
struct Magnitude {
    std::string colour, measure;
    double study = 0;
    std::array<double, 3> best{};         // per averaging rule
    std::array<std::string, 3> label{};   // the configuration with it
};
struct MagnitudeSet {
    ConventionSet set;
    std::vector<Magnitude> cells;  // in claims order
};
std::vector<MagnitudeSet> table_magnitudes(db::Database& d, const std::vector<Claim>& claims, const std::vector<ConventionParam>& conventions,
                                           const std::string& experiment = "",
                                           SharedReads* reads = nullptr);
void print_magnitudes(const std::vector<MagnitudeSet>& sets, std::ostream& out);
Section magnitudes_section(std::vector<ConventionParam> conventions);

// The section `chromasweep report --db DB claims` (the claims file: the
// one built in, or ReportArgs::claims).
Section claims_section(std::vector<ConventionParam> conventions);

}  // namespace chromasweep::report
