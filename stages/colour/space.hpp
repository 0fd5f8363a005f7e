// The colour spaces: the study's 21 and the eight added since (issue 21):
// their names, channels and conventions.
//
// This header is the registry: every other piece of code finds a space by its
// `Space` value or by name through `find_space`. The formulas live in
// reference.cpp (double precision, the definition) and kernel.cpp (the fast
// float image kernel, checked against the reference over the whole sRGB cube).
// Thread-safety: everything here is immutable and safe from any thread.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace chromasweep {

enum class Space : int {
    RGB,
    XYZ,
    I1I2I3,
    HSI,
    YIQ,
    Lab,
    YCrCb,
    rg,
    HSV,
    C1C2C3,
    Opp,
    Nopp,
    Copp,
    Luv,
    xyz,
    YES,
    CMY,
    YUV,
    HSL,
    UVW,
    xyY,
    // Beyond the study (docs/colour-spaces.md, "Beyond the study"). Appended,
    // so the study's spaces keep their numbers in stored records.
    Oklab,
    OkLCh,
    CAM16UCS,
    Jzazbz,
    ICtCp,
    IPT,
    LogChroma,
    LogInv,
    // Learned for each class from training images (stages/learned.hpp): not
    // conversions of a pixel but a projection per class, so they are not in
    // all_spaces(), have no cube ranges and no kernel; detections name them.
    FisherLin,  // Fisher's discriminant of linear RGB
    FisherLog,  // Fisher's discriminant of log RGB
};

// The fixed spaces: every pixel has one value in them (all_spaces()).
inline constexpr std::size_t kSpaceCount = 29;
// The learned ones after them; records store any of the kRecordSpaceCount.
inline constexpr std::size_t kLearnedSpaceCount = 2;
inline constexpr std::size_t kRecordSpaceCount = kSpaceCount + kLearnedSpaceCount;
// The study's: RGB and the 20 of its Table 1, the first 21 enumerators.
inline constexpr std::size_t kStudySpaceCount = 21;

// How black (R = G = B = 0), where several formulas divide by zero, is mapped.
enum class BlackConvention : int {
    // The limit along the grey axis: black sits where every grey sits
    // (normalised black is (1/3, 1/3, 1/3), rg -> (1/3, 1/3), x,y -> D65 ...).
    Grey,
    // The "set to 0" convention of the tracking papers: every undefined
    // quantity, and the normalisation of black itself, is 0.
    Zero,
};

// Input options shared by the reference formulas and the image kernel.
struct ConvertOptions {
    bool normalised = false;  // pixel-wise normalisation (R,G,B)/(R+G+B): the primed spaces
    BlackConvention black = BlackConvention::Grey;
};

struct SpaceInfo {
    Space space;
    std::string_view name;  // canonical spelling, as in the study's Table 1
    int channels;           // 1, 2 or 3
    std::array<std::string_view, 3> channel_names;
    // Channel index whose values are angles on a circle (hues, degrees in
    // [0, 360)), or -1. Histograms treat it as circular.
    int circular_channel;
    bool uses_linear_rgb;  // CIE-derived: works on linearised sRGB
    std::string_view units;  // short description of the natural units
};

// All spaces in the order of the enum (RGB first, then the study's Table 1,
// then the spaces beyond the study).
std::span<const SpaceInfo> all_spaces();
// The study's 21: the first kStudySpaceCount of all_spaces().
std::span<const SpaceInfo> study_spaces();
bool is_study_space(Space s);
// FisherLin, FisherLog: learned per class (info() knows them; all_spaces() does not).
std::span<const SpaceInfo> learned_spaces();
bool is_learned(Space s);
const SpaceInfo& info(Space s);
std::string_view name(Space s);
int channel_count(Space s);

// Looks a space up by name. An exact spelling wins; otherwise a unique
// case-insensitive match ("c1c2c3", "lab", "ycrcb"). "xyz" and "XYZ" are two
// different spaces, so "Xyz" is ambiguous and gives nullopt. A trailing prime
// ("XYZ'") is not part of the name: see parse_space_spec.
std::optional<Space> find_space(std::string_view name);

// Every space whose name equals `name` ignoring case ("xyz" gives XYZ and xyz).
std::vector<Space> case_insensitive_matches(std::string_view name);

// A space name as a user writes it, with an optional trailing ' for the
// primed (pixel-wise normalised) variant.
struct SpaceSpec {
    Space space;
    bool normalised;
};
std::optional<SpaceSpec> parse_space_spec(std::string_view text);
// The name in such a text, without its prime: "XYZ'" -> "XYZ".
std::string_view space_name_of(std::string_view text);

// "RGB, XYZ, I1I2I3, ..." for error messages.
std::string known_space_names();

// "XYZ" or "XYZ'": the one rule naming a space and its normalisation.
std::string display_name(Space s, bool normalised);
std::string display_name(std::string_view space_name, bool normalised);

}  // namespace chromasweep
