// How far the float kernel may be from the double reference: 1e-6 of the
// channel's range. The range is the wider of the original and the normalised
// one, so a channel that normalisation makes constant (I1', I', O3') is held
// to its natural scale rather than to a width of zero. Hues compare on the circle.
#pragma once

#include <algorithm>
#include <cmath>

#include "stages/colour/ranges.hpp"

namespace chromasweep::testing {

inline constexpr double kKernelRelativeTolerance = 1e-6;

inline double channel_scale(Space s, int c, const ConvertOptions& opt) {
    if (info(s).circular_channel == c) return 360.0;
    const double orig = cube_ranges(s, {false, opt.black})[c].width();
    const double norm = cube_ranges(s, {true, opt.black})[c].width();
    return std::max(orig, norm);
}

inline double channel_error(Space s, int c, double got, double want) {
    double d = std::abs(got - want);
    if (info(s).circular_channel == c) d = std::min(d, 360.0 - d);
    return d;
}

}  // namespace chromasweep::testing
