// `chromasweep report --db DB --out DIR`: one HTML page with its figures
// from a results database, for every experiment in it (or the one asked
// for): a header (the experiment, its description and manifest, the
// software version, the jobs run by stage and status, CPU and wall time of
// its runs, the headlines of its sections "at a glance"), then the part of
// every section (section.hpp) that the experiment has results for, in the
// order the sections are registered.
//
// Figures: SVG (charts) and PNG (images) beside index.html, named
// <experiment>-<section>-<n>. The database is opened read-only.
#pragma once

#include <string>
#include <vector>

#include "pipeline/report/section.hpp"

namespace chromasweep::report {

struct HtmlReportArgs {
    std::string db, out;     // database file; output directory (created)
    std::string experiment;  // empty: every experiment in the database
};

struct HtmlReportResult {
    std::string index;                 // out/index.html
    std::vector<std::string> figures;  // every figure file written
    std::vector<std::string> sections; // "experiment: section" written, in order
};

// Throws std::runtime_error naming the problem: an unknown experiment (with
// the known ones), a database without experiments, an output directory
// that cannot be created or written.
HtmlReportResult write_html_report(const HtmlReportArgs& a, const std::vector<Section>& sections);

}  // namespace chromasweep::report
