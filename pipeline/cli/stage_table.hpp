// The recipe: every chromasweep stage with its name, version, parameters,
// input and output types. The one place where the engine meets colour.
#pragma once

#include "pipeline/stage.hpp"

namespace chromasweep::cli {

void register_stages(pipeline::StageRegistry& registry);

// The data types, for tests and for stages registered elsewhere.
const pipeline::DataType& labelled_image_type();
const pipeline::DataType& normalised_image_type();
const pipeline::DataType& cell_counts_type();
const pipeline::DataType& templates_type();
const pipeline::DataType& detections_type();

}  // namespace chromasweep::cli
