// Histogram cells: equal-width bins over each channel's exact range
// (ranges.hpp), hues on the circle, a constant channel in one bin.
// Thread-safety: immutable after construction.
#pragma once

#include <array>
#include <cstdint>

#include "stages/colour/ranges.hpp"

namespace chromasweep {

class Quantiser {
public:
    Quantiser(Space s, const ConvertOptions& opt, int bins);
    int bins() const { return bins_; }
    int channels() const { return channels_; }
    // The bin of one channel value, in [0, bins).
    int bin(int channel, double v) const;
    // A channel value's position in its histogram support, in [0, 1] (a
    // constant channel is 0): the feature scaling of the cluster stage.
    double unit(int channel, double v) const;
    // All channels packed: b0 + bins * (b1 + bins * b2).
    std::uint32_t cell(const Channels& v) const;
    std::uint32_t cell_count() const;  // bins^channels

private:
    int bins_, channels_;
    std::array<double, 3> lo_{}, scale_{};
    std::array<bool, 3> circular_{}, constant_{};
};

}  // namespace chromasweep
