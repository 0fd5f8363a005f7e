// `chromasweep stages`: every registered stage with its inputs, output and
// parameters; `--schema` prints the manifest JSON Schema generated from them
// (experiments/manifest.schema.json is this output, checked by a test).
#pragma once

#include <ostream>

#include "pipeline/stage.hpp"

namespace chromasweep::cli {

void print_stages(const pipeline::StageRegistry& reg, std::ostream& out);
pipeline::Json manifest_schema(const pipeline::StageRegistry& reg);

}  // namespace chromasweep::cli
