// Exact channel ranges of every space over the whole 8-bit sRGB cube.
//
// The values are generated constants (cube_ranges.inc, written by
// `build/gen_cube_ranges`), computed by compute_cube_ranges: the reference
// formulas evaluated in double for all 2^24 colours. tests/stages/colour/
// test_cube.cpp recomputes them and requires them equal to the last bit.
// Histograms lay equal-width bins over histogram_range.
// Thread-safety: pure functions and immutable data.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>

#include "stages/colour/reference.hpp"
#include "stages/colour/space.hpp"

namespace chromasweep {

struct ChannelRange {
    double lo = 0.0, hi = 0.0;
    double width() const { return hi - lo; }
    bool operator==(const ChannelRange&) const = default;
};

using SpaceRanges = std::array<ChannelRange, 3>;  // third unused for 2-channel spaces

// The exact min and max of each channel of `s` over all 2^24 colours, for the
// original or normalised input and the chosen black convention.
const SpaceRanges& cube_ranges(Space s, const ConvertOptions& opt);

// The support of channel `c`'s histogram: the cube range, except a circular
// channel (hue), which is the whole circle [0, 360).
ChannelRange histogram_range(Space s, int c, const ConvertOptions& opt);

// All four variants of one space: [normalised][black convention].
using CubeRanges = std::array<std::array<SpaceRanges, 2>, 2>;

// Called for each chunk of the cube walk with the colours (interleaved R,G,B
// bytes) and their reference values, for the original or normalised input
// under the grey convention. Black (0,0,0) is in the first chunk.
using CubeVisitor =
    std::function<void(bool normalised, const std::uint8_t* rgb, const Channels* ref, std::size_t n)>;

// Recomputes the ranges of `s` by walking the whole cube (a few seconds).
CubeRanges compute_cube_ranges(Space s, const CubeVisitor& visit = {});

}  // namespace chromasweep
