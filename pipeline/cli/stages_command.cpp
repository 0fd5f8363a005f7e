#include "pipeline/cli/stages_command.hpp"

#include <sstream>

namespace chromasweep::cli {

using pipeline::Json;
using pipeline::ParamSpec;
using pipeline::ParamType;

namespace {

const char* type_name(ParamType t) {
    switch (t) {
        case ParamType::Int: return "integer";
        case ParamType::Double: return "number";
        case ParamType::Bool: return "boolean";
        case ParamType::String: return "string";
        case ParamType::Choice: return "choice";
        case ParamType::Path: return "file path";
    }
    return "?";
}

Json value_schema(const ParamSpec& p) {
    Json s;
    switch (p.type) {
        case ParamType::Int:
            s = {{"type", "integer"}, {"minimum", p.min}, {"maximum", p.max}};
            break;
        case ParamType::Double:
            s = {{"type", "number"}, {"minimum", p.min}, {"maximum", p.max}};
            break;
        case ParamType::Bool: s = {{"type", "boolean"}}; break;
        case ParamType::String: s = {{"type", "string"}}; break;
        case ParamType::Path: s = {{"type", "string"}, {"minLength", p.default_value == Json("") ? 0 : 1}}; break;
        case ParamType::Choice:
            s = {{"type", "string"}};
            // Case-insensitive choices cannot be an enum; the tool checks them.
            if (!p.choices_case_insensitive) s["enum"] = p.choices;
            break;
    }
    s["description"] = p.doc;
    if (!p.default_value.is_null()) s["default"] = p.default_value;
    return s;
}

}  // namespace

void print_stages(const pipeline::StageRegistry& reg, std::ostream& out) {
    for (const auto& name : reg.names()) {
        const pipeline::StageDef& st = *reg.find(name);
        std::string ins;
        for (const auto* t : st.inputs) ins += (ins.empty() ? "" : ", ") + t->name;
        if (st.variadic_inputs) ins += "...";
        out << name << " v" << st.version << ": " << (ins.empty() ? "(no inputs)" : ins) << " -> " << st.output->name
            << (st.persist ? "" : " (a view, never stored)") << "\n  " << st.doc << '\n';
        for (const ParamSpec& p : st.params) {
            std::ostringstream line;
            line << "    " << p.name << " (" << type_name(p.type);
            if (p.type == ParamType::Int || p.type == ParamType::Double) line << " in [" << p.min << ", " << p.max << "]";
            if (p.type == ParamType::Choice) {
                line << ":";
                for (std::size_t i = 0; i < p.choices.size(); ++i) line << (i ? " | " : " ") << p.choices[i];
            }
            line << (p.default_value.is_null() ? ", required" : ", default " + p.default_value.dump())
                 << (p.convention ? ", study " + p.study_value.dump() : "") << "): " << p.doc;
            out << line.str() << '\n';
        }
    }
}

Json manifest_schema(const pipeline::StageRegistry& reg) {
    Json node_variants = Json::array();
    for (const auto& name : reg.names()) {
        const pipeline::StageDef& st = *reg.find(name);
        Json params = Json::object(), lists = Json::object();
        Json required = Json::array();
        for (const ParamSpec& p : st.params) {
            params[p.name] = value_schema(p);
            lists[p.name] = {{"type", "array"}, {"minItems", 1}, {"items", value_schema(p)}};
            if (p.type == ParamType::Path) {  // or a file listing: the files of a folder matching a pattern
                Json listing = {{"type", "object"}, {"additionalProperties", false}, {"required", Json::array({"files"})}};
                listing["properties"]["files"] = {{"type", "string"}, {"minLength", 1}, {"description", "folder/pattern, * and ? in the name"}};
                listing["properties"]["exclude"] = {{"type", "array"}, {"items", {{"type", "string"}}}};
                lists[p.name] = {{"oneOf", Json::array({lists[p.name], listing})}};
            }
        }
        Json node = {
            {"type", "object"},
            {"additionalProperties", false},
            {"required", {"stage"}},
            {"properties",
             {{"stage", {{"const", name}}},
              {"doc", {{"type", "string"}}},
              {"rank_with", {{"type", "string"}, {"description", "a node of the same stage whose rankings this node's results join"}}},
              {"inputs",
               {{"type", "array"},
                {"items",
                 {{"oneOf",
                   {{{"type", "string"}},
                    {{"type", "object"},
                     {"additionalProperties", false},
                     {"required", {"node", "gather"}},
                     {"properties",
                      {{"node", {{"type", "string"}}},
                       {"gather", {{"oneOf", {{{"type", "string"}}, {{"type", "array"}, {"items", {{"type", "string"}}}, {"minItems", 1}}}}}}}}}}}}}}},
              {"params", {{"type", "object"}, {"additionalProperties", false}, {"properties", params}}},
              {"sweep", {{"type", "object"}, {"additionalProperties", false}, {"properties", lists}}},
              {"zip", {{"type", "array"}, {"items", {{"type", "object"}, {"additionalProperties", false}, {"properties", lists}}}}}}},
            {"description", st.doc}};
        node_variants.push_back(node);
    }
    return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
            {"title", "chromasweep experiment manifest"},
            {"description", "Generated by `chromasweep stages --schema`; docs/manifest.md is the reference."},
            {"type", "object"},
            {"additionalProperties", false},
            {"required", {"experiment", "nodes"}},
            {"properties",
             {{"$schema", {{"type", "string"}}},
              {"experiment", {{"type", "string"}, {"pattern", "^[A-Za-z0-9._-]+$"}}},
              {"database", {{"type", "string"}, {"minLength", 1}}},
              {"description", {{"type", "string"}}},
              {"conventions",
               {{"enum", {"chromasweep", "study"}},
                {"description", "the defaults of the convention parameters: chromasweep's (exact), or the study's authors' (docs/conventions.md)"}}},
              {"vars",
               {{"type", "object"},
                {"additionalProperties", {{"type", "string"}}},
                {"description", "name: value; \"${name}\" in any string of the nodes is replaced by the value"}}},
              {"nodes", {{"type", "object"}, {"minProperties", 1}, {"additionalProperties", {{"oneOf", node_variants}}}}}}}};
}

}  // namespace chromasweep::cli
