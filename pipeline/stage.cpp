#include "pipeline/stage.hpp"

namespace chromasweep::pipeline {

const ParamSpec* StageDef::param(std::string_view n) const {
    for (const ParamSpec& p : params)
        if (p.name == n) return &p;
    return nullptr;
}

void StageRegistry::add(StageDef def) {
    const std::string name = def.name;
    if (!def.output || !def.run || !def.parse)
        throw std::logic_error("stage '" + name + "' needs an output type, a parse and a run function");
    if (stages_.count(name)) throw std::logic_error("stage '" + name + "' registered twice");
    if (def.results) {
        db::ResultTableSpec& t = def.results->spec;
        for (const auto& [other, st] : stages_)
            if (st->results && st->results->spec.name == t.name)
                throw std::logic_error("stages '" + other + "' and '" + name + "' both declare result table '" + t.name + "'");
        t.stage = name;
        t.artifact_type = def.output->name;
        t.stored = def.persist;
        // A view's rows too: a stage that became a view (convert) left
        // artifacts in databases made before, and its jobs without one are
        // computed again.
        t.rows_from_artifact = [type = def.output, rows = def.results->rows](std::span<const std::uint8_t> bytes) {
            return rows(Value{type->decode(bytes), type});
        };
    }
    stages_.emplace(name, std::make_unique<StageDef>(std::move(def)));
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

std::vector<const db::ResultTableSpec*> StageRegistry::result_tables() const {
    std::vector<const db::ResultTableSpec*> out;
    for (const auto& [_, st] : stages_)
        if (st->results) out.push_back(&st->results->spec);
    return out;
}

}  // namespace chromasweep::pipeline
