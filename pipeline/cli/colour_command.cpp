#include "pipeline/cli/colour_command.hpp"

#include <algorithm>

#include <cctype>
#include <charconv>
#include <cstdio>
#include <istream>
#include <ostream>
#include <string_view>

#include "stages/colour/ranges.hpp"
#include "stages/colour/reference.hpp"
#include "stages/colour/space.hpp"

namespace chromasweep::cli {
namespace {

// At least 9 significant digits, as the command promises; -0 prints as 0.
std::string format_value(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v + 0.0);
    return buf;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    return s;
}

// Parses "R G B", three integers 0-255 separated by white space.
bool parse_rgb(std::string_view line, int (&rgb)[3], std::string& why) {
    int count = 0;
    std::size_t i = 0;
    while (true) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        if (i == line.size()) break;
        std::size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        const std::string_view tok = line.substr(i, j - i);
        if (count == 3) {
            why = "more than three values";
            return false;
        }
        int v = 0;
        const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
        if (ec != std::errc() || end != tok.data() + tok.size()) {
            why.assign("'").append(tok).append("' is not an integer");
            return false;
        }
        if (v < 0 || v > 255) {
            why.assign(tok).append(" is outside 0-255");
            return false;
        }
        rgb[count++] = v;
        i = j;
    }
    if (count != 3) {
        why = "expected three integers 'R G B', got " + std::to_string(count);
        return false;
    }
    return true;
}

std::string format_range(const SpaceInfo& s, int c, const ConvertOptions& opt) {
    const ChannelRange r = cube_ranges(s.space, opt)[static_cast<std::size_t>(c)];
    std::string out = std::string(s.channel_names[static_cast<std::size_t>(c)]) + " [";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g, %.6g", r.lo + 0.0, r.hi + 0.0);
    out += buf;
    out += s.circular_channel == c ? "] (circular, bins over [0, 360))" : "]";
    return out;
}

}  // namespace

void print_space_list(std::ostream& out) {
    out << "# space  channels: exact range over all 2^24 8-bit colours "
           "(black: grey-axis limit)\n";
    for (const SpaceInfo& s : all_spaces()) {
        if (static_cast<std::size_t>(s.space) == kStudySpaceCount)
            out << "# beyond the study (docs/colour-spaces.md, \"Beyond the study\")\n";
        for (const bool primed : {false, true}) {
            const ConvertOptions opt{primed, BlackConvention::Grey};
            std::string line = display_name(s.space, primed);
            line.resize(std::max<std::size_t>(line.size(), 9), ' ');
            for (int c = 0; c < s.channels; ++c) line += "  " + format_range(s, c, opt);
            out << line << '\n';
        }
    }
}

int run_colour(const ColourArgs& args, std::istream& in, std::ostream& out, std::ostream& err) {
    if (args.list) {
        print_space_list(out);
        return 0;
    }
    const auto spec = parse_space_spec(args.space);
    if (!spec) {
        const std::vector<Space> near = case_insensitive_matches(space_name_of(args.space));
        if (near.size() > 1) {
            err << "chromasweep colour: '" << args.space << "' is ambiguous:";
            for (Space s : near) err << ' ' << name(s);
            err << " (spell the case exactly)\n";
            return 2;
        }
        err << "chromasweep colour: unknown colour space '" << args.space
            << "'; known spaces (case-insensitive, a trailing ' selects the normalised "
               "variant): "
            << known_space_names() << '\n';
        return 2;
    }
    ConvertOptions opt{spec->normalised || args.normalised, BlackConvention::Grey};
    if (args.black == "zero") {
        opt.black = BlackConvention::Zero;
    } else if (args.black != "grey") {
        err << "chromasweep colour: --black must be 'grey' or 'zero', got '" << args.black
            << "'\n";
        return 2;
    }
    const int channels = channel_count(spec->space);
    std::string line;
    long line_no = 0;
    while (std::getline(in, line)) {
        ++line_no;
        if (trim(line).empty()) continue;
        int rgb[3];
        std::string why;
        if (!parse_rgb(line, rgb, why)) {
            err << "chromasweep colour: standard input, line " << line_no << ": " << why
                << " (expected 'R G B', integers 0-255)\n";
            return 2;
        }
        const Channels v = convert_reference(spec->space, static_cast<std::uint8_t>(rgb[0]),
                                             static_cast<std::uint8_t>(rgb[1]),
                                             static_cast<std::uint8_t>(rgb[2]), opt);
        for (int c = 0; c < channels; ++c) {
            if (c) out << ' ';
            out << format_value(v[static_cast<std::size_t>(c)]);
        }
        out << '\n';
    }
    return 0;
}

}  // namespace chromasweep::cli
