// The colour-space formulas of COLOUR_SPACES.md, evaluated in double precision.
//
// This is the definition of every space in chromasweep: the `colour` command
// prints it, the channel ranges are computed from it over the whole 8-bit
// cube, and the fast image kernel (kernel.hpp) is tested against it. It is
// written for clarity, one formula per space, not for speed.
// Thread-safety: pure functions, safe from any thread.
#pragma once

#include <array>
#include <cstdint>

#include "stages/colour/space.hpp"

namespace chromasweep {

using Channels = std::array<double, 3>;  // unused third channel of 2-channel spaces is 0

// sRGB (IEC 61966-2-1) to linear light, c in [0, 1].
double srgb_to_linear(double c);

// sRGB primaries, D65 (the matrix OpenCV documents and scikit-image uses).
inline constexpr double kRgbToXyz[3][3] = {
    {0.412453, 0.357580, 0.180423},
    {0.212671, 0.715160, 0.072169},
    {0.019334, 0.119193, 0.950227},
};
// D65 / 2 degree white, as OpenCV has it (the row sums of kRgbToXyz).
inline constexpr double kWhiteX = 0.950456, kWhiteY = 1.0, kWhiteZ = 1.088754;

// A pixel as the formulas see it: gamma-encoded R, G, B in [0, 1] after the
// optional normalisation, their linearised values, and the same pixel as
// exact integers over a denominator (R = ir / den: den is 255, or R+G+B when
// normalised). Ratios of the integers (chromaticities, hues, saturations) are
// then computed without cancellation, and normalisation-invariant quantities
// come out bit-identical for the original and the normalised pixel.
struct PixelInput {
    double r, g, b;
    double lr, lg, lb;
    double ir, ig, ib, den;
};

// Normalises (if asked) and linearises one 8-bit pixel.
PixelInput prepare_pixel(std::uint8_t r, std::uint8_t g, std::uint8_t b, const ConvertOptions& opt);

// The channels of `s` in natural units (COLOUR_SPACES.md's table) for a
// prepared pixel. Never NaN or Inf; `black` decides the singular inputs.
Channels convert_reference(Space s, const PixelInput& px, BlackConvention black);

inline Channels convert_reference(Space s, std::uint8_t r, std::uint8_t g, std::uint8_t b,
                                  const ConvertOptions& opt = {}) {
    return convert_reference(s, prepare_pixel(r, g, b, opt), opt.black);
}

}  // namespace chromasweep
