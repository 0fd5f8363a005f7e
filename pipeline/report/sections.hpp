// The study's report sections, each declared by the stage whose results it
// reads (pipeline/registry/): detectability (backproject), discriminability
// (cluster) and visual search (search). Each prints its text report and
// writes its part of the HTML page from the measures of measures.hpp.
#pragma once

#include "pipeline/report/section.hpp"

namespace chromasweep::report {

// Table 2 and the rankings by F; per node and theta: bars of recall,
// precision and F per space, Table 2's shape, sample images with their
// backprojection maps in each colour's best and worst space, and
// precision-recall curves through the node's thresholds.
Section detectability_section();

// The silhouette ranking within original, normalised and combined, with
// the ground truth's silhouette, ARI and NMI; bars and Table 3's shape.
Section discriminability_section();

// Table 4: per target the spaces by mean time; the average over targets,
// the gains against the worst space and no colour, paired differences.
Section search_section();

}  // namespace chromasweep::report
