// The normalise stage: an image as the convert stage reads it, original or pixel-wise normalised (stages/distinct.hpp).
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/distinct.hpp"

namespace chromasweep::registry {

void declare_normalise(Catalogue& c) {
    using P = NormaliseParams;
    pipeline::Declaration<P, NormalisedImage, LabelledImage> d("normalise", "1",
                                                               "Original or pixel-wise normalised (R,G,B)/(R+G+B); a view, applied exactly inside convert");
    d.choice("mode", &P::pixelwise, {{"none", false}, {"pixelwise", true}}, "none", "none | pixelwise");
    d.not_stored();
    // The image itself, not a copy: the view holds it while its conversions run.
    d.run([](const P& p, std::shared_ptr<const LabelledImage> image) { return normalise(std::move(image), p); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
