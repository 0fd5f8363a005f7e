#include "pipeline/cli/stage_options.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pipeline/manifest.hpp"

namespace chromasweep::cli {

using pipeline::Json;
using pipeline::ParamSpec;
using pipeline::ParamType;

namespace {

std::string help_of(const ParamSpec& p, const Json& default_value) {
    std::ostringstream s;
    s << p.doc;
    if (p.type == ParamType::Int || p.type == ParamType::Double) s << "; " << p.min << " to " << p.max;
    if (p.type == ParamType::Choice) {
        s << ";";
        for (std::size_t i = 0; i < p.choices.size(); ++i) s << (i ? " | " : " ") << p.choices[i];
    }
    if (!default_value.is_null()) s << " (default " << (default_value.is_string() ? default_value.get<std::string>() : default_value.dump()) << ")";
    return s.str();
}

// The JSON a manifest would hold for text typed on the command line.
Json from_text(const ParamSpec& p, const std::string& text, const std::string& flag) {
    switch (p.type) {
        case ParamType::Int:
        case ParamType::Double: {
            const Json v = Json::parse(text, nullptr, false);
            if (v.is_discarded() || !v.is_number()) throw std::runtime_error(flag + ": expected a number, got '" + text + "'");
            return v;
        }
        case ParamType::Bool:
            if (text == "true" || text == "1") return true;
            if (text == "false" || text == "0") return false;
            throw std::runtime_error(flag + ": expected true or false, got '" + text + "'");
        default: return text;
    }
}

}  // namespace

StageOptions::StageOptions(CLI::App* command, const pipeline::StageDef& stage) : command_(command), stage_(stage) {}

StageOptions& StageOptions::add(const std::string& param, const std::string& flag, Json default_value) {
    const ParamSpec* spec = stage_.param(param);
    if (!spec) throw std::logic_error("stage " + stage_.name + " has no parameter '" + param + "'");
    Option& o = options_[param];
    o.flag = flag;
    if (o.flag.empty()) {
        o.flag = "--" + param;
        for (char& ch : o.flag)
            if (ch == '_') ch = '-';
    }
    o.default_value = default_value.is_null() ? spec->default_value : default_value;
    o.option = command_->add_option(o.flag, o.text, help_of(*spec, o.default_value));
    o.option->type_name(spec->type == ParamType::Int      ? "INT"
                        : spec->type == ParamType::Double ? "NUMBER"
                        : spec->type == ParamType::Bool   ? "BOOL"
                        : spec->type == ParamType::Path   ? "FILE"
                                                          : "TEXT");
    return *this;
}

void StageOptions::set(const std::string& param, Json value, const std::string& flag) {
    if (!stage_.param(param)) throw std::logic_error("stage " + stage_.name + " has no parameter '" + param + "'");
    set_[param] = {std::move(value), flag.empty() ? "--" + param : flag};
}

Json StageOptions::checked(const ParamSpec& spec, const Json& v, const std::string& flag) const {
    std::string error;
    Json out = pipeline::validate_param_value(spec, v, ".", error);
    if (!error.empty()) throw std::runtime_error(flag + ": " + error);
    return out;
}

Json StageOptions::value(const std::string& param) const {
    const ParamSpec* spec = stage_.param(param);
    if (!spec) throw std::logic_error("stage " + stage_.name + " has no parameter '" + param + "'");
    if (const auto s = set_.find(param); s != set_.end()) return checked(*spec, s->second.first, s->second.second);
    const auto o = options_.find(param);
    if (o != options_.end() && o->second.option->count() > 0) return checked(*spec, from_text(*spec, o->second.text, o->second.flag), o->second.flag);
    const Json def = o != options_.end() ? o->second.default_value : spec->default_value;
    if (def.is_null()) throw std::runtime_error((o != options_.end() ? o->second.flag : "--" + param) + " is required (" + spec->doc + ")");
    return o != options_.end() ? checked(*spec, def, o->second.flag) : def;
}

Json StageOptions::values() const {
    Json out = Json::object();
    for (const ParamSpec& p : stage_.params) out[p.name] = value(p.name);
    return out;
}

std::any StageOptions::parse_any() const {
    try {
        return stage_.parse(values());
    } catch (const pipeline::ParamError& e) {
        const auto o = options_.find(e.param);
        throw std::runtime_error((o != options_.end() ? o->second.flag : "--" + e.param) + ": " + e.what());
    }
}

}  // namespace chromasweep::cli
