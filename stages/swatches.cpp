#include "stages/swatches.hpp"

#include <algorithm>
#include <cmath>

#include "stages/colour/groups.hpp"
#include "stages/detail/random.hpp"

namespace chromasweep {
namespace {

// SplitMix64 and Box-Muller: specified bit for bit, unlike std::normal_distribution.
struct Rng {
    detail::SplitMix64 g;
    double uniform() { return (static_cast<double>(g.next() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1): log-safe
    double gaussian() { return std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * 3.14159265358979323846 * uniform()); }
};

}  // namespace

LabelledImage make_swatches(const SwatchesParams& p) {
    LabelledImage img;
    img.rgb.create(p.height, p.width, CV_8UC3);
    img.labels.create(p.height, p.width, CV_8UC1);
    Rng rng{{p.seed}};
    const int cols = 4, rows = 3;
    const int cw = p.width / cols, ch = p.height / rows;
    const int margin_x = std::max(1, cw / 8), margin_y = std::max(1, ch / 8);
    for (int y = 0; y < p.height; ++y)
        for (int x = 0; x < p.width; ++x) {
            const int gx = std::min(x / cw, cols - 1), gy = std::min(y / ch, rows - 1);
            const int lx = x - gx * cw, ly = y - gy * ch;
            const bool inside = lx >= margin_x && lx < cw - margin_x && ly >= margin_y && ly < ch - margin_y;
            const int group = gy * cols + gx;
            const double t = ch > 1 ? static_cast<double>(ly) / (ch - 1) : 0.0;
            const double shade = 1.0 - (1.0 - p.shade_low) * t;
            double base[3] = {128, 128, 124};
            if (inside)
                for (int k = 0; k < 3; ++k) base[k] = kGroups[static_cast<std::size_t>(group)].srgb[static_cast<std::size_t>(k)];
            auto* px = img.rgb.ptr<std::uint8_t>(y) + 3 * x;
            for (int k = 0; k < 3; ++k) {
                const double v = base[k] * shade + p.noise * rng.gaussian();
                px[k] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
            }
            img.labels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(inside ? group + 1 : 0);
        }
    return img;
}

}  // namespace chromasweep
