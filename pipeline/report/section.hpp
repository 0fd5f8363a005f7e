// A section of the reports: the text that `chromasweep report --db DB NAME`
// prints and the part of the HTML page that `report --out` writes, both
// from the views of the stage that declares the section (beside the stage,
// in pipeline/registry/). The sections of the study are in
// pipeline/report/{detectability,discriminability,search}.cpp; a stage with
// a simple summary declares one with summary_section (summary.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "db/store.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/shared_reads.hpp"

namespace chromasweep::report {

// No such results, an ambiguous or unknown experiment: a user's error.
struct ReportError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct ReportArgs {
    std::string db;
    std::string what;        // the section
    std::string experiment;  // empty: the only one with such results
    std::string node;        // empty: every node of the experiment
    int top = 3;             // spaces listed per colour and measure
    std::string claims;      // the claims report's file; empty: the study's, built in
};

// An experiment of the database, as the page shows it.
struct Experiment {
    std::int64_t id = 0;
    std::string name, manifest, manifest_path, status, submitted;
};

class Page;  // pipeline/report/page.hpp

// What a section writes into the HTML page for one experiment.
struct HtmlContext {
    db::Store& store;  // read-only
    const Experiment& experiment;
    Page& page;                        // its figures, beside index.html
    std::ostream& out;                 // the section's HTML
    std::vector<std::string>& glance;  // headlines (HTML) shown under the experiment's name
    const std::vector<RankedConfig>& confidence;  // the experiment's rankings with their intervals (confidence_of, once)
    SharedReads& reads;                           // what several sections read, read once
};

struct Section {
    std::string name;   // what `chromasweep report` takes: detectability, ...
    std::string stage;  // the stage whose results it reads
    std::string doc;    // one line for `report --help`
    // The text report. Throws ReportError.
    std::function<void(db::Database&, const ReportArgs&, std::ostream&)> text;
    // The page's section; false (and nothing written) when the experiment
    // has no such results.
    std::function<bool(HtmlContext&)> html;
};

// The experiment to report: the one asked for, or the only one with results
// of `stage`; `what` names the results in the errors. Throws ReportError.
std::string resolve_experiment(db::Database& d, const ReportArgs& a, const std::string& stage, const std::string& what);

// " in node 'N'" when the report is limited to one node.
std::string of_node(const ReportArgs& a);

}  // namespace chromasweep::report
