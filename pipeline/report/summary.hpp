// A report section that is one table: a SQL query over a stage's view.
// For a stage whose report is a summary, one line of its declaration
// (docs/adding-a-stage.md): `chromasweep report --db DB NAME` prints the
// table, the HTML page shows it under the experiment.
#pragma once

#include <string>

#include "pipeline/report/section.hpp"

namespace chromasweep::report {

struct SummaryTable {
    std::string name;    // the section: what `chromasweep report` takes
    std::string stage;   // the stage whose results it reads
    std::string title;   // the table's heading
    std::string view;    // the view it reads (no such view: no such results)
    // A SELECT over the view: ?1 is the experiment, ?2 the node ('' for
    // every node). Its columns are shown as named; numbers with 3 decimals.
    std::string select;
};

Section summary_section(SummaryTable table);

}  // namespace chromasweep::report
