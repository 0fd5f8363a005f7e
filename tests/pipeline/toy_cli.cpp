// chromasweep_toy: the real command line with the toy stages added, for the
// process-level tests (SIGKILL and resume, two processes on one database).
#include "pipeline/cli/commands.hpp"
#include "pipeline/cli/stage_table.hpp"
#include "toy_stages.hpp"

int main(int argc, char** argv) {
    chromasweep::pipeline::StageRegistry registry;
    chromasweep::cli::register_stages(registry);
    chromasweep::testing::register_toy_stages(registry);
    return chromasweep::cli::run_cli(argc, argv, registry);
}
