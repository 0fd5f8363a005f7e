// The swatches stage: a synthetic labelled image of the twelve wheel colours,
// for examples and tests that need real pixels without a renderer or a data
// set. Twelve patches in a 4x3 grid on a grey ground, each shaded from
// `shade_low` to 1 down the patch (like a lit object) and with Gaussian noise.
// Deterministic: the same parameters give the same bytes on any machine.
#pragma once

#include <cstdint>

#include "stages/image.hpp"

namespace chromasweep {

struct SwatchesParams {
    int width = 160;
    int height = 120;
    std::uint64_t seed = 1;
    double shade_low = 0.35;  // darkest shading factor, in [0, 1]
    double noise = 4.0;       // standard deviation, in 8-bit units
};

LabelledImage make_swatches(const SwatchesParams& p);

}  // namespace chromasweep
