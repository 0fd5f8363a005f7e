// The chromasweep command line: parses arguments and runs one command.
//
// Exit statuses: 0 success; 1 a run finished with failed or skipped jobs;
// 2 bad input (arguments, manifest, database file, SQL); 3 the database is
// in use by another writer (use --wait); 130 stopped by SIGINT or SIGTERM.
#pragma once

#include "pipeline/stage.hpp"

namespace chromasweep::cli {

int run_cli(int argc, char** argv, const pipeline::StageRegistry& registry);

}  // namespace chromasweep::cli
