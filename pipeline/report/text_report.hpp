// `chromasweep report --db DB WHAT`: one section's text report, from the
// results database opened read-only.
#pragma once

#include <ostream>
#include <vector>

#include "pipeline/report/section.hpp"

namespace chromasweep::report {

// Throws ReportError for a WHAT no section has (naming those there are),
// and whatever the section throws (no such results, an ambiguous or
// unknown experiment).
void run_report(const ReportArgs& a, const std::vector<Section>& sections, std::ostream& out);

}  // namespace chromasweep::report
