// The chart_reference stage: the ColorChecker's published colours as a labelled image (stages/photo.hpp).
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/photo.hpp"

namespace chromasweep::registry {

void declare_chart_reference(Catalogue& c) {
    using P = ChartReferenceParams;
    pipeline::Declaration<P, LabelledImage> d(
        "chart_reference", "1", "The ColorChecker Classic's 18 chromatic patches at their published sRGB values, each labelled with its colour group");
    d.param("size", &P::size, 32, {1, 1024}, "pixels a side of each patch");
    d.run([](const P& p) { return colorchecker_image(p.size); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
