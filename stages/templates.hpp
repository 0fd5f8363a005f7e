// Colour templates for histogram backprojection: one histogram per colour
// group, at the finest bin count, in one space and normalisation.
//
// For the synthetic data a template is the object's pixels in a reference
// render, taken from that render's cell counts (so it is exactly what the
// image conversions would give for those pixels); the real-image issue adds
// colour-checker templates. The pipeline's `template` stage wraps this.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "stages/convert.hpp"
#include "stages/learned.hpp"

namespace chromasweep {

struct ColourTemplate {
    std::uint8_t label = 0;  // 1..12, the colour group (stages/colour/groups.hpp)
    std::uint64_t pixels = 0;
    std::vector<std::uint32_t> cells;   // ascending, at Templates::bins
    std::vector<std::uint32_t> counts;  // pixels in each cell
};

struct Templates {
    Space space = Space::RGB;
    bool normalised = false;
    BlackConvention black = BlackConvention::Grey;
    bool rounded = false;  // as CellCounts
    Conversion conversion = Conversion::Cie;
    int bins = 128;
    int channels = 3;
    std::vector<ColourTemplate> colours;  // ascending label, only labels with pixels
    std::shared_ptr<const ClassSet> classes;  // names the labels; nullptr: the colour wheel's
    // Learned templates (space FisherLin, FisherLog; learned.hpp): each class's
    // projection, its cells in it. nullptr for every fixed space.
    std::shared_ptr<const LearnedProjections> learned;

    const ColourTemplate* find(std::uint8_t label) const;
};

// One template per label 1..254 present in the reference (0, background, is
// never a template; 255, ignore, never reaches the counts).
Templates make_templates(const CellCounts& reference);

// The templates of several images together: each label's cell counts summed
// over them (a training set pooled). All in one space, normalisation,
// conventions, finest bins and class set; throws std::invalid_argument
// naming the first that differs.
Templates pool_templates(const std::vector<const CellCounts*>& images);

// `all` less `part`: the templates of the images pooled in `all` and not in
// `part` (a cross-validation fold's training set: every image less the
// fold's). Exact, in integers; a label left with no pixel has no template.
// Throws std::invalid_argument unless part's counts are within all's, cell
// by cell (part is a subset of the same images), and both agree in space,
// conventions, bins and classes.
Templates holdout_templates(const Templates& all, const Templates& part);

std::vector<std::uint8_t> encode_templates(const Templates& t);
Templates decode_templates(std::span<const std::uint8_t> bytes);  // throws std::runtime_error on bad data

}  // namespace chromasweep
