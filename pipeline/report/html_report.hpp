// `chromasweep report --db DB --out DIR`: one HTML page with its figures
// from a results database, for every experiment in it (or the one asked
// for), with the sections that experiment has data for:
//
//   header            the experiment, its description and manifest, the
//                     software version, the jobs run by stage and status,
//                     CPU time and wall time of its runs;
//   detectability     per backproject node and theta: recall, precision and
//                     F per space (original, normalised, all 42 ranked by F)
//                     as bars; precision-recall of every space (a curve
//                     through the node's thetas, iso-F lines behind); per
//                     colour the top three spaces (the study's Table 2);
//                     sample images with their backprojection maps in the
//                     best and the worst space for each colour (PNG);
//   discriminability  per cluster node and bin count: silhouettes of the EM
//                     clustering and of the ground truth per space; the top
//                     three within original, normalised and combined
//                     (Table 3's shape), with ARI and NMI;
//   search            per search node: mean time per space averaged over
//                     targets and per target, the ranking per target (Table
//                     4's shape) with best times and the gains.
//
// Figures: SVG (charts) and PNG (images) beside index.html, named
// <experiment>-<section>-<n>. The database is opened read-only.
#pragma once

#include <string>
#include <vector>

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
HtmlReportResult write_html_report(const HtmlReportArgs& a);

}  // namespace chromasweep::report
