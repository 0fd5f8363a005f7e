// The template stage: one backprojection template per colour group from a reference image (stages/templates.hpp).
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "stages/colour/groups.hpp"

namespace chromasweep::registry {
namespace {

struct TemplateRow {
    const Templates* all;
    const ColourTemplate* colour;
};

}  // namespace

void declare_template(Catalogue& c) {
    using pipeline::NoParams;
    pipeline::Declaration<NoParams, Templates, CellCounts> d("template", "1",
                                                             "One backprojection template per colour group: its pixels' cells in a reference image's counts");
    d.run([](const NoParams&, const CellCounts& reference) { return make_templates(reference); });
    d.results<TemplateRow>("templates",
                           [](const Templates& t) {
                               std::vector<TemplateRow> rows;
                               for (const auto& colour : t.colours) rows.push_back({&t, &colour});
                               return rows;
                           })
        .column("space", [](const TemplateRow& r) { return name(r.all->space); })
        .column("normalised", [](const TemplateRow& r) { return r.all->normalised; })
        .column("colour", [](const TemplateRow& r) { return group_code(r.colour->label); })
        .key("label", [](const TemplateRow& r) { return r.colour->label; })
        .column("pixels", [](const TemplateRow& r) { return r.colour->pixels; })
        .column("cells", [](const TemplateRow& r) { return r.colour->cells.size(); });
    c.add(d.build());
}

}  // namespace chromasweep::registry
