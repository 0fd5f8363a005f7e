// A space learned for each class: a linear projection of linear RGB, or of
// log RGB, to two dimensions that separates the class from the other classes
// of the training pixels (Fisher's linear discriminant, regularised), on which
// the class's histogram and backprojection then run as for any space.
//
// Training pixels are the RGB templates of a training set (templates.hpp: the
// study's reference render, a colour chart, or a cross-validation fold's
// pooled photos), at the finest RGB bins: a pixel is its RGB cell's centre.
// Everything else the class is told apart from is the other classes' training
// pixels (the templates hold no background).
//
// The two directions: w1 = (S_w + r I)^-1 (m_class - m_rest), the Fisher
// direction, with S_w the pooled within-group covariance (each group's
// covariance weighted by its share of the pixels) and r = ridge * trace(S_w)
// / 3 (scikit-learn's shrinkage alpha = ridge / (1 + ridge) gives the same direction); w2 the same criterion's best direction orthogonal to w1
// (Foley & Sammon 1975), from the 2 x 2 problem on the plane normal to w1.
// Both unit length; w1 points from the rest to the class, w2's largest
// component is positive. Each channel's range is the projection's exact
// range over the 8-bit cube (its extremes are at cube corners), split into
// `bins` equal bins as every space's channels are.
//
// The learned templates are a Templates record in space FisherLin or
// FisherLog whose every class carries its own projection; detect()
// (backproject.hpp) backprojects them over an image's RGB counts by mapping
// each RGB cell through the class's projection.
// Thread-safety: pure functions.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "stages/colour/ranges.hpp"
#include "stages/convert.hpp"

namespace chromasweep {

enum class LearnedInput : int {
    Linear,  // linearised sRGB (of the normalised values, for normalised input)
    Log,     // ln of it, each channel floored at beyond::kLogFloor
};

struct LearnParams {
    LearnedInput input = LearnedInput::Linear;
    double ridge = 1e-3;  // r = ridge * trace(S_w) / 3 added to S_w's diagonal
    int bins = 128;       // the learned channels' finest bins; detection bins divide it
};

struct ClassProjection {
    std::uint8_t label = 0;
    std::array<std::array<double, 3>, 2> w{};  // the two directions
    std::array<ChannelRange, 2> range{};       // exact over the 8-bit cube
    double fisher = 0;  // the criterion (w1 . d)^2 / (w1 S_w w1) reached by w1
};

struct LearnedProjections {
    LearnedInput input = LearnedInput::Linear;
    double ridge = 0;
    int rgb_bins = 128;  // the RGB templates' (and the images' counts') finest bins
    std::vector<ClassProjection> classes;  // ascending label

    const ClassProjection* find(std::uint8_t label) const;
};

struct Templates;

// The space a learned input gives: FisherLin or FisherLog.
Space learned_space(LearnedInput input);

// Learns a projection for each class of `rgb` (templates in RGB, original or
// normalised) and makes its template in it. Throws std::invalid_argument
// naming what is wrong: templates not in RGB, fewer than two classes, bins
// out of [1, 1024], a negative ridge.
Templates learn_templates(const Templates& rgb, const LearnParams& p);

// A cell of `bins`^3 RGB cells (RGB's channels are [0, 1]) as the learned
// input: its centre, linearised, logged if asked.
std::array<double, 3> learned_input_of_cell(std::uint32_t cell, int bins, LearnedInput input);

// The learned cell of one input value under one class's projection.
std::uint32_t learned_cell(const ClassProjection& c, const std::array<double, 3>& x, int bins);

// An image's RGB counts mapped through one class's projection: the counts a
// conversion into that class's learned space would give (cells merged,
// sorted by (cell, label)). `image` must be RGB at projections.rgb_bins.
CellCounts project_counts(const CellCounts& image, const LearnedProjections& projections,
                          const ClassProjection& c, Space learned, int bins);
// The same in two steps, for projecting one image for every class: each
// row's input value (checks the image as above), then a class's counts.
std::vector<std::array<double, 3>> learned_inputs(const CellCounts& image, const LearnedProjections& projections);
CellCounts project_counts(const CellCounts& image, const std::vector<std::array<double, 3>>& inputs,
                          const ClassProjection& c, Space learned, int bins);

// The projections as the trailer of a Templates record (templates.cpp).
void encode_projections(std::vector<std::uint8_t>& out, const LearnedProjections& p);
bool next_is_projections(std::span<const std::uint8_t> bytes, std::size_t at);
LearnedProjections decode_projections(std::span<const std::uint8_t> bytes, std::size_t& at, const char* what);

}  // namespace chromasweep
