// build/chromasweep: registers the stages and hands over to the command line.
#include "pipeline/cli/commands.hpp"
#include "pipeline/registry/registry.hpp"

int main(int argc, char** argv) {
    chromasweep::registry::Catalogue catalogue;
    chromasweep::registry::register_stages(catalogue);
    return chromasweep::cli::run_cli(argc, argv, catalogue);
}
