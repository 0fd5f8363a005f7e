// `chromasweep colour`: prints a colour space's channels for R G B lines.
#pragma once

#include <iosfwd>
#include <string>

namespace chromasweep::cli {

struct ColourArgs {
    std::string space;        // as typed: case-insensitive, optional trailing '
    bool normalised = false;  // --normalised
    std::string black = "grey";  // --black grey|zero
    bool list = false;        // --list
};

// Exit status: 0 on success, 2 on a bad argument or input line (the message,
// naming the line, goes to `err`). Lines already printed stay printed.
int run_colour(const ColourArgs& args, std::istream& in, std::ostream& out, std::ostream& err);

// The --list table: each space, its channels and their ranges, original and primed.
void print_space_list(std::ostream& out);

}  // namespace chromasweep::cli
