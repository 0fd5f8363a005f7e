// chromasweep_toy: the real command line with the toy stages added, for the
// process-level tests (SIGKILL and resume, two processes on one database).
#include "pipeline/cli/commands.hpp"
#include "pipeline/registry/registry.hpp"
#include "toy_stages.hpp"

int main(int argc, char** argv) {
    chromasweep::registry::Catalogue catalogue;
    chromasweep::registry::register_stages(catalogue);
    chromasweep::testing::register_toy_stages(catalogue.stages);
    return chromasweep::cli::run_cli(argc, argv, catalogue);
}
