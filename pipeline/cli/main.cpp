// build/chromasweep: parses the command line and hands over to a command.
#include <CLI/CLI.hpp>

#include <iostream>

#include "pipeline/cli/colour_command.hpp"

int main(int argc, char** argv) {
    using namespace chromasweep::cli;
    CLI::App app{"chromasweep: which colour space finds my object best?"};
    app.set_version_flag("--version", CHROMASWEEP_VERSION);
    app.require_subcommand(1);

    ColourArgs colour;
    auto* c = app.add_subcommand(
        "colour", "Convert 'R G B' lines (0-255) from standard input to a colour space");
    c->add_option("SPACE", colour.space, "Colour space, e.g. Lab, c1c2c3, \"XYZ'\"");
    c->add_flag("--normalised", colour.normalised,
                "Pixel-wise normalise first, (R,G,B)/(R+G+B): the primed space");
    c->add_option("--black", colour.black, "Black, where formulas divide by zero: grey|zero")
        ->capture_default_str();
    c->add_flag("--list", colour.list, "List every space with its channels and exact ranges");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return 2;
    }

    if (c->parsed()) {
        if (!colour.list && colour.space.empty()) {
            std::cerr << "chromasweep colour: a SPACE is required (or --list)\n";
            return 2;
        }
        return run_colour(colour, std::cin, std::cout, std::cerr);
    }
    return 2;
}
