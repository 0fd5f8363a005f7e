#include "stages/colour/space.hpp"

#include "stages/detail/text.hpp"

#include <algorithm>
#include <cctype>

namespace chromasweep {
namespace {

using S = Space;

constexpr std::array<SpaceInfo, kRecordSpaceCount> kSpaces{{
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
    {S::Oklab, "Oklab", 3, {"L", "a", "b"}, -1, true, "Ottosson 2020, L in [0,1]"},
    {S::OkLCh, "OkLCh", 3, {"L", "C", "h"}, 2, true, "Oklab polar: h degrees, 0 for greys"},
    {S::CAM16UCS, "CAM16UCS", 3, {"J'", "a'", "b'"}, -1, true,
     "CAM16-UCS, D65, L_A 64/(5 pi) cd/m2, Y_b 20, average surround"},
    {S::Jzazbz, "Jzazbz", 3, {"Jz", "az", "bz"}, -1, true, "Safdar 2017, sRGB white at 203 cd/m2"},
    {S::ICtCp, "ICtCp", 3, {"I", "Ct", "Cp"}, -1, true, "BT.2100 PQ, sRGB white at 203 cd/m2"},
    {S::IPT, "IPT", 3, {"I", "P", "T"}, -1, true, "Ebner & Fairchild 1998, D65, Y in [0,1]"},
    {S::LogChroma, "LogChroma", 2, {"log(R/G)", "log(B/G)", ""}, -1, true,
     "ln of linear ratios, zero channels at half a code value"},
    {S::LogInv, "LogInv", 1, {"inv", "", ""}, -1, true,
     "LogChroma across sRGB's Planckian direction (29.80 degrees)"},
    {S::FisherLin, "FisherLin", 2, {"w1", "w2", ""}, -1, true,
     "learned per class: Fisher's two discriminant directions of linear RGB"},
    {S::FisherLog, "FisherLog", 2, {"w1", "w2", ""}, -1, true,
     "learned per class: Fisher's two discriminant directions of log RGB"},
}};

static_assert([] {
    for (std::size_t i = 0; i < kSpaces.size(); ++i)
        if (static_cast<std::size_t>(kSpaces[i].space) != i) return false;
    return true;
}(), "kSpaces must follow the order of enum Space");

}  // namespace

std::span<const SpaceInfo> all_spaces() { return std::span<const SpaceInfo>(kSpaces).first(kSpaceCount); }

std::span<const SpaceInfo> study_spaces() { return all_spaces().first(kStudySpaceCount); }

bool is_study_space(Space s) { return static_cast<std::size_t>(s) < kStudySpaceCount; }

std::span<const SpaceInfo> learned_spaces() { return std::span<const SpaceInfo>(kSpaces).subspan(kSpaceCount); }

bool is_learned(Space s) { return static_cast<std::size_t>(s) >= kSpaceCount; }

const SpaceInfo& info(Space s) { return kSpaces.at(static_cast<std::size_t>(s)); }

std::string_view name(Space s) { return info(s).name; }

int channel_count(Space s) { return info(s).channels; }

std::optional<Space> find_space(std::string_view text) {
    for (const SpaceInfo& s : all_spaces())
        if (s.name == text) return s.space;
    const std::vector<Space> matches = case_insensitive_matches(text);
    if (matches.size() != 1) return std::nullopt;  // none, or "Xyz": XYZ or xyz?
    return matches.front();
}

std::vector<Space> case_insensitive_matches(std::string_view text) {
    std::vector<Space> out;
    for (const SpaceInfo& s : all_spaces())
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
    for (const SpaceInfo& s : all_spaces()) {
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
