// The whole-cube walk behind the generated range constants (see ranges.hpp).
#include <algorithm>
#include <limits>
#include <vector>

#include "stages/colour/ranges.hpp"

namespace chromasweep {
namespace {

void widen(SpaceRanges& r, const Channels& v, int channels) {
    for (int c = 0; c < channels; ++c) {
        r[c].lo = std::min(r[c].lo, v[c]);
        r[c].hi = std::max(r[c].hi, v[c]);
    }
}

}  // namespace

CubeRanges compute_cube_ranges(Space s, const CubeVisitor& visit) {
    const int channels = channel_count(s);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    CubeRanges out;
    std::vector<std::uint8_t> rgb(256 * 256 * 3);
    std::vector<Channels> ref(256 * 256);
    for (int norm = 0; norm < 2; ++norm) {
        const ConvertOptions grey{norm == 1, BlackConvention::Grey};
        const ConvertOptions zero{norm == 1, BlackConvention::Zero};
        // Every colour but black is unaffected by the black convention.
        SpaceRanges common;
        common.fill({kInf, -kInf});
        for (int r = 0; r < 256; ++r) {
            std::size_t n = 0;
            for (int g = 0; g < 256; ++g)
                for (int b = 0; b < 256; ++b, ++n) {
                    rgb[3 * n] = static_cast<std::uint8_t>(r);
                    rgb[3 * n + 1] = static_cast<std::uint8_t>(g);
                    rgb[3 * n + 2] = static_cast<std::uint8_t>(b);
                    ref[n] = convert_reference(s, rgb[3 * n], rgb[3 * n + 1], rgb[3 * n + 2], grey);
                    if (n > 0 || r > 0) widen(common, ref[n], channels);
                }
            if (visit) visit(norm == 1, rgb.data(), ref.data(), n);
        }
        for (int black = 0; black < 2; ++black) {
            SpaceRanges r = common;
            widen(r, convert_reference(s, 0, 0, 0, black == 0 ? grey : zero), channels);
            for (int c = channels; c < 3; ++c) r[c] = {0.0, 0.0};
            out[norm][black] = r;
        }
    }
    return out;
}

}  // namespace chromasweep
