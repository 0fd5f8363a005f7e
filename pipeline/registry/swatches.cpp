// The swatches stage: synthetic labelled images of the twelve wheel colours (stages/swatches.hpp).
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/swatches.hpp"

namespace chromasweep::registry {

void declare_swatches(Catalogue& c) {
    using P = SwatchesParams;
    pipeline::Declaration<P, LabelledImage> d("swatches", "1", "A synthetic labelled image of the twelve wheel colours, shaded and noisy");
    d.param("width", &P::width, 160, {8, 8192}, "image width in pixels");
    d.param("height", &P::height, 120, {6, 8192}, "image height in pixels");
    d.param("seed", &P::seed, 1, {0, 9.0e15}, "noise seed");
    d.param("shade_low", &P::shade_low, 0.35, {0.0, 1.0}, "darkest shading factor down each patch");
    d.param("noise", &P::noise, 4.0, {0.0, 64.0}, "noise standard deviation, 8-bit units");
    d.run([](const P& p) { return make_swatches(p); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
