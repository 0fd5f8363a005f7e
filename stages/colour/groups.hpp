// The 12 colour groups of the traditional colour wheel, in the label order
// of the real datasets (../shared/datasets): label 1..12; 0 is background.
#pragma once

#include <array>
#include <cstdint>
#include <string>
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

// The group of a code ("bg", ...), or nullptr.
constexpr const ColourGroup* group_of(std::string_view code) {
    for (const ColourGroup& g : kGroups)
        if (g.code == code) return &g;
    return nullptr;
}

// The group of a label 1..12, or nullptr.
constexpr const ColourGroup* group_by_label(int label) {
    return label >= 1 && label <= kGroupCount ? &kGroups[static_cast<std::size_t>(label - 1)] : nullptr;
}

// The label of a group (1..12).
constexpr int label_of(const ColourGroup& g) { return static_cast<int>(&g - kGroups.data()) + 1; }

// The label of a code, or 0 when no group has it.
constexpr int group_label(std::string_view code) {
    const ColourGroup* g = group_of(code);
    return g ? label_of(*g) : 0;
}

// The code of a label ("bg" for 1), or "label<N>" for one no group has.
inline std::string group_code(int label) {
    const ColourGroup* g = group_by_label(label);
    return g ? std::string(g->code) : "label" + std::to_string(label);
}

// The codes in label order, for messages: "bg, b, g, ...".
inline std::string group_codes() {
    std::string out;
    for (const ColourGroup& g : kGroups) out += (out.empty() ? "" : ", ") + std::string(g.code);
    return out;
}

// The traditional wheel's order, red first: neighbours are neighbouring hues.
inline constexpr std::array<std::string_view, kGroupCount> kWheelOrder{"r", "or", "o", "yo", "y", "gy", "g", "bg", "b", "vb", "v", "rv"};

// A code's place on the wheel (0 for red), kGroupCount for an unknown code.
constexpr int wheel_position(std::string_view code) {
    for (std::size_t i = 0; i < kWheelOrder.size(); ++i)
        if (kWheelOrder[i] == code) return static_cast<int>(i);
    return kGroupCount;
}

}  // namespace chromasweep
