// What chromasweep is made of: every stage the engine can run and every
// report section, filled once by register_stages (registry.hpp) and then
// read from any thread.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "pipeline/report/section.hpp"
#include "pipeline/stage.hpp"

namespace chromasweep::registry {

struct Catalogue {
    pipeline::StageRegistry stages;
    std::vector<report::Section> reports;  // in registration order: the order of the HTML page

    void add(pipeline::StageDef stage) { stages.add(std::move(stage)); }
    // Throws std::logic_error for a second section of one name.
    void add(report::Section section);
    const report::Section* report(const std::string& name) const;
};

}  // namespace chromasweep::registry
