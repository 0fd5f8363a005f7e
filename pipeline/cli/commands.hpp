// The chromasweep command line: parses arguments and runs one command.
//
// Exit statuses: 0 success; 1 a run finished with failed or skipped jobs;
// 2 bad input (arguments, manifest, database file, SQL); 3 the database is
// in use by another writer (use --wait); 130 stopped by SIGINT or SIGTERM.
#pragma once

#include "pipeline/registry/catalogue.hpp"

namespace chromasweep::cli {

// The stages and report sections come from `catalogue`
// (registry::register_stages; tests add toy stages to it).
int run_cli(int argc, char** argv, const registry::Catalogue& catalogue);

}  // namespace chromasweep::cli
