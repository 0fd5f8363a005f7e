// The chart_patches stage: a chart photo labelled by the patch rectangles a user gives (stages/photo.hpp).
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/photo.hpp"

namespace chromasweep::registry {

void declare_chart_patches(Catalogue& c) {
    using P = ChartPatchesParams;
    pipeline::Declaration<P, LabelledImage> d("chart_patches", "1",
                                              "A colour-chart photo labelled by patch rectangles the user gives (for templates from their own chart)");
    d.path("image", &P::image, "the chart photo");
    d.text("patches", &P::patches, parse_chart_patches, pipeline::required, "'code x y w h; ...': a colour group code and a rectangle a patch");
    d.run([](const P& p) { return read_chart_patches(p.image, p.patches); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
