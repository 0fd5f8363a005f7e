#include "stages/colour/space.hpp"

#include "stages/detail/text.hpp"

#include <algorithm>
#include <cctype>

namespace chromasweep {
namespace {

using S = Space;

constexpr std::array<SpaceInfo, kSpaceCount> kSpaces{{
    {S::RGB, "RGB", 3, {"R", "G", "B"}, -1, false, "[0,1]"},
    {S::XYZ, "XYZ", 3, {"X", "Y", "Z"}, -1, true, "CIE XYZ of linear sRGB, Y in [0,1]"},
    {S::I1I2I3, "I1I2I3", 3, {"I1", "I2", "I3"}, -1, false, "Ohta 1980, [0,1] input"},
    {S::HSI, "HSI", 3, {"H", "S", "I"}, 0, false, "H degrees, S and I in [0,1]"},
    {S::YIQ, "YIQ", 3, {"Y", "I", "Q"}, -1, false, "NTSC YIQ, [0,1] input"},
    {S::Lab, "Lab", 3, {"L", "a", "b"}, -1, true, "CIE L*a*b* D65, L in [0,100]"},
    {S::YCrCb, "YCrCb", 3, {"Y", "Cr", "Cb"}, -1, false, "full range, [0,1]"},
    {S::rg, "rg", 2, {"r", "g", ""}, -1, false, "chromaticity R/S, G/S"},
    {S::HSV, "HSV", 3, {"H", "S", "V"}, 0, false, "H degrees, S and V in [0,1]"},
    {S::C1C2C3, "C1C2C3", 3, {"C1", "C2", "C3"}, -1, false, "radians in [0, pi/2]"},
    {S::Opp, "Opp", 3, {"O1", "O2", "O3"}, -1, false, "opponent axes, [0,1] input"},
    {S::Nopp, "Nopp", 2, {"O1/O3", "O2/O3", ""}, -1, false, "normalised opponent"},
    {S::Copp, "Copp", 2, {"O1", "O2", ""}, -1, false, "opponent chroma"},
    {S::Luv, "Luv", 3, {"L", "u", "v"}, -1, true, "CIE L*u*v* D65, L in [0,100]"},
    {S::xyz, "xyz", 3, {"x", "y", "z"}, -1, true, "chromaticity coordinates"},
    {S::YES, "YES", 3, {"Y", "E", "S"}, -1, false, "Xerox YES, [0,1] input"},
    {S::CMY, "CMY", 3, {"C", "M", "Y"}, -1, false, "[0,1]"},
    {S::YUV, "YUV", 3, {"Y", "U", "V"}, -1, false, "analog Y'UV, no offsets"},
    {S::HSL, "HSL", 3, {"H", "S", "L"}, 0, false, "H degrees, S and L in [0,1]"},
    {S::UVW, "UVW", 3, {"U", "V", "W"}, -1, true, "CIE 1964 U*V*W*, Y scaled to 0-100"},
    {S::xyY, "xyY", 3, {"x", "y", "Y"}, -1, true, "chromaticity x, y and luminance Y"},
}};

static_assert([] {
    for (std::size_t i = 0; i < kSpaces.size(); ++i)
        if (static_cast<std::size_t>(kSpaces[i].space) != i) return false;
    return true;
}(), "kSpaces must follow the order of enum Space");

}  // namespace

std::span<const SpaceInfo> all_spaces() { return kSpaces; }

const SpaceInfo& info(Space s) { return kSpaces.at(static_cast<std::size_t>(s)); }

std::string_view name(Space s) { return info(s).name; }

int channel_count(Space s) { return info(s).channels; }

std::optional<Space> find_space(std::string_view text) {
    for (const SpaceInfo& s : kSpaces)
        if (s.name == text) return s.space;
    const std::vector<Space> matches = case_insensitive_matches(text);
    if (matches.size() != 1) return std::nullopt;  // none, or "Xyz": XYZ or xyz?
    return matches.front();
}

std::vector<Space> case_insensitive_matches(std::string_view text) {
    std::vector<Space> out;
    for (const SpaceInfo& s : kSpaces)
        if (detail::iequal(s.name, text)) out.push_back(s.space);
    return out;
}

std::string_view space_name_of(std::string_view text) {
    if (!text.empty() && text.back() == '\'') text.remove_suffix(1);
    return text;
}

std::optional<SpaceSpec> parse_space_spec(std::string_view text) {
    const std::string_view bare = space_name_of(text);
    auto s = find_space(bare);
    if (!s) return std::nullopt;
    return SpaceSpec{*s, bare.size() < text.size()};
}

std::string known_space_names() {
    std::string out;
    for (const SpaceInfo& s : kSpaces) {
        if (!out.empty()) out += ", ";
        out += s.name;
    }
    return out;
}

std::string display_name(std::string_view space_name, bool normalised) {
    std::string out(space_name);
    if (normalised) out += '\'';
    return out;
}

std::string display_name(Space s, bool normalised) { return display_name(name(s), normalised); }

}  // namespace chromasweep
