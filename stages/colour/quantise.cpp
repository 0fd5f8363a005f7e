#include "stages/colour/quantise.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace chromasweep {

Quantiser::Quantiser(Space s, const ConvertOptions& opt, int bins) : bins_(bins), channels_(channel_count(s)) {
    if (bins < 1 || bins > 1024) throw std::invalid_argument("bins must be in [1, 1024]");
    for (int c = 0; c < channels_; ++c) {
        const ChannelRange r = histogram_range(s, c, opt);
        circular_[c] = info(s).circular_channel == c;
        // Normalisation makes I1', I' and O3' constant; their cube "range" is
        // rounding noise (1e-16 wide) that must not spread over bins.
        const double natural = std::max(cube_ranges(s, {false, opt.black})[c].width(), 1e-300);
        constant_[c] = r.width() <= 1e-9 * natural;
        lo_[c] = r.lo;
        scale_[c] = constant_[c] ? 0.0 : bins / r.width();
    }
}

int Quantiser::bin(int c, double v) const {
    if (constant_[c]) return 0;
    double b = std::floor((v - lo_[c]) * scale_[c]);
    if (circular_[c]) {
        b = std::fmod(b, bins_);
        if (b < 0) b += bins_;
    }
    if (b < 0) return 0;
    if (b >= bins_) return bins_ - 1;  // the range's upper end belongs to the last bin
    return static_cast<int>(b);
}

double Quantiser::unit(int c, double v) const {
    if (constant_[c]) return 0.0;
    double u = (v - lo_[c]) * scale_[c] / bins_;
    if (circular_[c]) u -= std::floor(u);
    return std::clamp(u, 0.0, 1.0);
}

std::uint32_t Quantiser::cell(const Channels& v) const {
    std::uint32_t out = 0;
    for (int c = channels_ - 1; c >= 0; --c) out = out * static_cast<std::uint32_t>(bins_) + static_cast<std::uint32_t>(bin(c, v[c]));
    return out;
}

std::uint32_t Quantiser::cell_count() const {
    std::uint32_t n = 1;
    for (int c = 0; c < channels_; ++c) n *= static_cast<std::uint32_t>(bins_);
    return n;
}

}  // namespace chromasweep
