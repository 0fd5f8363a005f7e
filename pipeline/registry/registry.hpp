// The recipe: every chromasweep stage, each declared in a file of its own
// beside this one (its parameters, result columns, views, report section
// and the function it runs), registered in one list (registry.cpp).
// docs/adding-a-stage.md walks through adding one.
#pragma once

#include "pipeline/registry/catalogue.hpp"

namespace chromasweep::registry {

// Every stage and report section of chromasweep.
void register_stages(Catalogue& c);

// One a stage (pipeline/registry/<stage>.cpp).
void declare_render(Catalogue& c);
void declare_swatches(Catalogue& c);
void declare_photo(Catalogue& c);
void declare_chart_patches(Catalogue& c);
void declare_chart_reference(Catalogue& c);
void declare_normalise(Catalogue& c);
void declare_convert(Catalogue& c);
void declare_template(Catalogue& c);
void declare_backproject(Catalogue& c);
void declare_learn(Catalogue& c);
void declare_cluster(Catalogue& c);
void declare_search(Catalogue& c);
void declare_clipping(Catalogue& c);

}  // namespace chromasweep::registry
