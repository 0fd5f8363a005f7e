// The 12 colour groups of the traditional colour wheel, in the label order
// of the real datasets (../shared/datasets): label 1..12; 0 is background.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace chromasweep {

inline constexpr int kGroupCount = 12;

struct ColourGroup {
    std::string_view code;  // bg, b, g, ...
    std::string_view name;
    std::array<std::uint8_t, 3> srgb;  // the wheel colour (Wikimedia's public-domain RYB wheel)
};

// Index i is label i + 1.
inline constexpr std::array<ColourGroup, kGroupCount> kGroups{{
    {"bg", "blue-green", {3, 145, 206}},
    {"b", "blue", {2, 71, 254}},
    {"g", "green", {102, 176, 50}},
    {"gy", "green-yellow", {208, 234, 43}},
    {"o", "orange", {251, 153, 2}},
    {"or", "orange-red", {253, 83, 8}},
    {"r", "red", {254, 39, 18}},
    {"rv", "red-violet", {167, 25, 75}},
    {"vb", "violet-blue", {61, 1, 164}},
    {"v", "violet", {134, 1, 175}},
    {"yo", "yellow-orange", {250, 188, 2}},
    {"y", "yellow", {254, 254, 51}},
}};

}  // namespace chromasweep
