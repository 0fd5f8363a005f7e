// The template stages (stages/templates.hpp): one backprojection template per
// class from a reference image; pooled from a training set of images (a
// gathered input); and a cross-validation fold's, the whole set's less the fold's.
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"

namespace chromasweep::registry {
namespace {

struct TemplateRow {
    const Templates* all;
    const ColourTemplate* colour;
};

// The table each template stage writes: one row a class.
template <class D>
void template_table(D& d, const std::string& table) {
    d.template results<TemplateRow>(table,
                                    [](const Templates& t) {
                                        std::vector<TemplateRow> rows;
                                        for (const auto& colour : t.colours) rows.push_back({&t, &colour});
                                        return rows;
                                    })
        .column("space", [](const TemplateRow& r) { return name(r.all->space); })
        .column("normalised", [](const TemplateRow& r) { return r.all->normalised; })
        .column("colour", [](const TemplateRow& r) { return classes_or_wheel(r.all->classes).name_of(r.colour->label); })
        .key("label", [](const TemplateRow& r) { return r.colour->label; })
        .column("pixels", [](const TemplateRow& r) { return r.colour->pixels; })
        .column("cells", [](const TemplateRow& r) { return r.colour->cells.size(); });
}

}  // namespace

void declare_template(Catalogue& c) {
    using pipeline::NoParams;
    {
        pipeline::Declaration<NoParams, Templates, CellCounts> d("template", "1",
                                                                 "One backprojection template per colour group: its pixels' cells in a reference image's counts");
        d.run([](const NoParams&, const CellCounts& reference) { return make_templates(reference); });
        template_table(d, "templates");
        c.add(d.build());
    }
    {
        pipeline::Declaration<NoParams, Templates, CellCounts> d(
            "pool", "1",
            "Templates from a set of images: each class's cells summed over them (gather a convert node over its images: "
            "{\"node\": \"convert\", \"gather\": \"image\"})");
        d.run_list([](const NoParams&, const std::vector<const CellCounts*>& images) { return pool_templates(images); });
        template_table(d, "pool_templates");
        c.add(d.build());
    }
    {
        pipeline::Declaration<NoParams, Templates, Templates, Templates> d(
            "holdout", "1",
            "A cross-validation fold's templates: the whole set's pool less the fold's pool (inputs: all, fold), so no image scored "
            "with them is in them");
        d.run([](const NoParams&, const Templates& all, const Templates& fold) { return holdout_templates(all, fold); });
        template_table(d, "holdout_templates");
        c.add(d.build());
    }
}

}  // namespace chromasweep::registry
