// `chromasweep report --db DB detectability | discriminability`: the study's
// tables from the stored results (the SQL views of db/analysis_views.hpp).
#pragma once

#include <ostream>
#include <stdexcept>
#include <string>

namespace chromasweep::cli {

struct ReportError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct ReportArgs {
    std::string db;
    std::string what = "detectability";
    std::string experiment;  // empty: the only one with such results
    std::string node;        // empty: every node of the experiment
    int top = 3;             // spaces listed per colour and measure
};

// Throws ReportError (no such results, ambiguous or unknown experiment).
void run_report(const ReportArgs& a, std::ostream& out);

}  // namespace chromasweep::cli
