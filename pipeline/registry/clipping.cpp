// The clipping stage: the share of an image's object pixels that are
// overexposed (stages/clipping.hpp), its view and its report line.
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "pipeline/report/summary.hpp"
#include "stages/clipping.hpp"

namespace chromasweep::pipeline {
template <>
const DataType& data_type<Clipping>() {
    return stored_type<Clipping, encode_clipping, decode_clipping>("Clipping");
}
}  // namespace chromasweep::pipeline

namespace chromasweep::registry {

void declare_clipping(Catalogue& c) {
    using P = ClippingParams;
    pipeline::Declaration<P, Clipping, LabelledImage> d("clipping", "1", "The share of an image's object pixels with a channel at the top (overexposed)");
    d.param("level", &P::level, 255, {1, 255}, "a pixel is clipped where a channel is at least this");
    d.run([](const P& p, const LabelledImage& image) { return clipping(image, p); });
    d.results("clipping_counts").column("clipped", &Clipping::share);
    d.view("clipping",
           "SELECT experiment, node, count(*) AS images, avg(clipped) AS mean_clipped, max(clipped) AS max_clipped "
           "FROM clipping_counts_by_experiment GROUP BY experiment, node");
    c.add(d.build());
    c.add(report::summary_section({"clipping", "clipping", "Overexposed object pixels (a channel at the top)", "clipping",
                                   "SELECT node, images, mean_clipped, max_clipped FROM clipping WHERE experiment = ?1 AND (?2 = '' OR node = ?2) "
                                   "ORDER BY node"}));
}

}  // namespace chromasweep::registry
