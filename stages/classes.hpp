// The label set of a dataset: which mask values are which objects.
//
// A mask pixel holds 0 (background: counts as a negative everywhere), 255
// (ignore: counts nowhere: no template, no detection, no miss, no
// clustering point) or the value of a declared class, 1..254. A class has
// a name (what results and reports call it) and may have a display colour.
// The twelve groups of the traditional colour wheel are one such set, the
// default: values 1..12, named by their codes (bg, b, g, ...), so every
// result stored before class sets existed reads the same.
// Thread-safety: values; the default set is a constant.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace chromasweep {

inline constexpr std::uint8_t kBackgroundLabel = 0;
inline constexpr std::uint8_t kIgnoreLabel = 255;

struct ClassInfo {
    std::uint8_t value = 0;  // 1..254
    std::string name;        // not empty, unique within its set
    std::optional<std::array<std::uint8_t, 3>> colour;  // sRGB to draw it in, if given
    bool operator==(const ClassInfo&) const = default;
};

struct ClassSet {
    std::vector<ClassInfo> classes;  // ascending value

    const ClassInfo* find(std::uint8_t value) const;
    const ClassInfo* find(const std::string& name) const;
    // The class's name; "label<N>" for a value the set does not declare.
    std::string name_of(std::uint8_t value) const;
    // "forklift, vest, bin": for messages.
    std::string names() const;
    bool operator==(const ClassSet&) const = default;
};

// The twelve colour-wheel groups (stages/colour/groups.hpp): values 1..12,
// names bg, b, g, gy, o, or, r, rv, vb, v, yo, y, colours the wheel's.
const ClassSet& colour_wheel_classes();
// Shared, for the values that carry their set (nullptr stands for it too).
const std::shared_ptr<const ClassSet>& colour_wheel_classes_ptr();
// true for nullptr and for a set equal to the wheel's.
bool is_colour_wheel(const ClassSet* set);

// Checks a set: values 1..254 ascending and unique, names not empty,
// unique, at most 100 bytes, printable (no control characters). Throws
// std::invalid_argument saying which class and what.
void check_classes(const ClassSet& set);

// Compact bytes, for the values that store their set (decode checks it and
// throws std::runtime_error on bad data).
void append_classes(std::vector<std::uint8_t>& out, const ClassSet& set);
ClassSet read_classes(std::span<const std::uint8_t> bytes, std::size_t& at, const char* what);

// The optional end of a stored value that carries its set: nothing for the
// wheel's (nullptr or equal to it: the bytes stay as they were before class
// sets existed), else a tag and the set. read_class_trailer gives nullptr
// at the end of the bytes, and reads the trailer otherwise.
void append_class_trailer(std::vector<std::uint8_t>& out, const std::shared_ptr<const ClassSet>& set);
std::shared_ptr<const ClassSet> read_class_trailer(std::span<const std::uint8_t> bytes, std::size_t& at, const char* what);

// The set to name results by: `set`, or the wheel's for nullptr.
inline const ClassSet& classes_or_wheel(const std::shared_ptr<const ClassSet>& set) { return set ? *set : colour_wheel_classes(); }

}  // namespace chromasweep
