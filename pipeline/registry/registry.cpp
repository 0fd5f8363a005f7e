#include "pipeline/registry/registry.hpp"

#include <algorithm>

#include "pipeline/report/claims.hpp"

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
    declare_learn(c);
    declare_backproject(c);
    declare_cluster(c);
    declare_search(c);
    declare_clipping(c);
    // The study's claims, judged under the conventions the stages declare.
    // In the order a pixel meets them: normalise, convert, backproject, then any other stage's.
    std::vector<report::ConventionParam> conventions;
    std::vector<std::string> stages = {"normalise", "convert", "backproject"};
    for (const auto& name : c.stages.names())
        if (std::find(stages.begin(), stages.end(), name) == stages.end()) stages.push_back(name);
    for (const auto& name : stages)
        for (const pipeline::ParamSpec& p : c.stages.find(name)->params)
            if (p.convention)
                conventions.push_back({name, p.name, p.default_value.get<std::string>(), p.study_value.get<std::string>(), p.convention_applies});
    c.add(report::magnitudes_section(conventions));
    c.add(report::claims_section(std::move(conventions)));
}

}  // namespace chromasweep::registry
