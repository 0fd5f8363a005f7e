// build/chromasweep: registers the stages and hands over to the command line.
#include "pipeline/cli/commands.hpp"
#include "pipeline/cli/stage_table.hpp"

int main(int argc, char** argv) {
    chromasweep::pipeline::StageRegistry registry;
    chromasweep::cli::register_stages(registry);
    return chromasweep::cli::run_cli(argc, argv, registry);
}
