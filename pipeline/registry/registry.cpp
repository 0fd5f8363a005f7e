#include "pipeline/registry/registry.hpp"

namespace chromasweep::registry {

void register_stages(Catalogue& c) {
    declare_render(c);
    declare_swatches(c);
    declare_photo(c);
    declare_chart_patches(c);
    declare_chart_reference(c);
    declare_normalise(c);
    declare_convert(c);
    declare_template(c);
    declare_backproject(c);
    declare_cluster(c);
    declare_search(c);
    declare_clipping(c);
}

}  // namespace chromasweep::registry
