#include "pipeline/registry/catalogue.hpp"

#include <stdexcept>

namespace chromasweep::registry {

void Catalogue::add(report::Section section) {
    if (report(section.name)) throw std::logic_error("report section '" + section.name + "' registered twice");
    reports.push_back(std::move(section));
}

const report::Section* Catalogue::report(const std::string& name) const {
    for (const auto& s : reports)
        if (s.name == name) return &s;
    return nullptr;
}

}  // namespace chromasweep::registry
