// `chromasweep export --db DB --format csv|json --out DIR`: every SQL view of
// a results database (those the stages declare, pipeline/registry/, and the
// <table>_by_experiment views) written to DIR/<view>.csv or DIR/<view>.json.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace chromasweep::cli {

struct ExportArgs {
    std::string db, format = "csv", out;
};

// Returns the files written, in view-name order. Each file is written
// beside its final name and renamed into place, so a failure leaves no
// half-written file. Throws std::runtime_error naming the directory or
// file on a write error, std::invalid_argument on an unknown format.
std::vector<std::string> run_export(const ExportArgs& a);

}  // namespace chromasweep::cli
