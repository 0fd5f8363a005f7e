#include "stages/colour/ranges.hpp"

#include <stdexcept>
#include <string>

namespace chromasweep {
namespace {

// [space][normalised][black][channel]
constexpr SpaceRanges kCubeRanges[kSpaceCount][2][2] = {
#include "stages/colour/cube_ranges.inc"
};

}  // namespace

const SpaceRanges& cube_ranges(Space s, const ConvertOptions& opt) {
    if (is_learned(s))
        throw std::logic_error("cube_ranges: " + std::string(name(s)) + " is learned per class; its ranges are its projections'");
    return kCubeRanges[static_cast<std::size_t>(s)][opt.normalised ? 1 : 0]
                      [opt.black == BlackConvention::Grey ? 0 : 1];
}

ChannelRange histogram_range(Space s, int c, const ConvertOptions& opt) {
    if (info(s).circular_channel == c) return {0.0, 360.0};
    return cube_ranges(s, opt)[static_cast<std::size_t>(c)];
}

}  // namespace chromasweep
