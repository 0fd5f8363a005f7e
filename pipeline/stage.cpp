#include "pipeline/stage.hpp"

namespace chromasweep::pipeline {

void StageRegistry::add(StageDef def) {
    const std::string name = def.name;
    if (!def.output || !def.run || !def.parse)
        throw std::logic_error("stage '" + name + "' needs an output type, a parse and a run function");
    if (!stages_.emplace(name, std::make_unique<StageDef>(std::move(def))).second)
        throw std::logic_error("stage '" + name + "' registered twice");
}

const StageDef* StageRegistry::find(const std::string& name) const {
    const auto it = stages_.find(name);
    return it == stages_.end() ? nullptr : it->second.get();
}

std::vector<std::string> StageRegistry::names() const {
    std::vector<std::string> out;
    for (const auto& [n, _] : stages_) out.push_back(n);
    return out;
}

}  // namespace chromasweep::pipeline
