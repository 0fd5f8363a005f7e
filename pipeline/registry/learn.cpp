// The learn stage: a space learned for each class from training templates
// (stages/learned.hpp), backprojected by the backproject stage like any
// templates, over the images' RGB counts.
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"

namespace chromasweep::registry {
namespace {

struct ProjectionRow {
    const Templates* all;
    const ClassProjection* projection;
    const ColourTemplate* colour;
};

}  // namespace

void declare_learn(Catalogue& c) {
    using P = LearnParams;
    pipeline::Declaration<P, Templates, Templates> d(
        "learn", "1",
        "A space learned for each class from RGB training templates: Fisher's two discriminant directions of linear or log RGB "
        "(regularised), the class's template in them; backproject it over the images' RGB counts");
    d.choice("input", &P::input, {{"linear", LearnedInput::Linear}, {"log", LearnedInput::Log}}, "linear",
             "project linear RGB (space FisherLin) or log RGB, zero channels floored at half a code value (FisherLog)");
    d.param("ridge", &P::ridge, 1e-3, {0.0, 1e3}, "added to the within-class scatter's diagonal, times its mean eigenvalue");
    d.param("bins", &P::bins, 128, {2, 1024}, "the learned channels' finest bins; the backproject node's bins must divide it");
    d.run([](const P& p, const Templates& rgb) { return learn_templates(rgb, p); });
    d.results<ProjectionRow>("learned_projections",
                             [](const Templates& t) {
                                 std::vector<ProjectionRow> rows;
                                 for (const auto& colour : t.colours) rows.push_back({&t, t.learned->find(colour.label), &colour});
                                 return rows;
                             })
        .column("space", [](const ProjectionRow& r) { return name(r.all->space); })
        .column("normalised", [](const ProjectionRow& r) { return r.all->normalised; })
        .column("colour", [](const ProjectionRow& r) { return classes_or_wheel(r.all->classes).name_of(r.colour->label); })
        .key("label", [](const ProjectionRow& r) { return r.colour->label; })
        .column("pixels", [](const ProjectionRow& r) { return r.colour->pixels; })
        .column("w1_r", [](const ProjectionRow& r) { return r.projection->w[0][0]; })
        .column("w1_g", [](const ProjectionRow& r) { return r.projection->w[0][1]; })
        .column("w1_b", [](const ProjectionRow& r) { return r.projection->w[0][2]; })
        .column("w2_r", [](const ProjectionRow& r) { return r.projection->w[1][0]; })
        .column("w2_g", [](const ProjectionRow& r) { return r.projection->w[1][1]; })
        .column("w2_b", [](const ProjectionRow& r) { return r.projection->w[1][2]; })
        .column("fisher", [](const ProjectionRow& r) { return r.projection->fisher; })
        .column("cells", [](const ProjectionRow& r) { return r.colour->cells.size(); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
