#include "pipeline/manifest.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <cstdio>
#include <cstring>

#include "stages/detail/text.hpp"  // header-only, no colour in it

namespace chromasweep::pipeline {
namespace {

using Ordered = nlohmann::ordered_json;

std::string escape_pointer(const std::string& token) {
    std::string out;
    for (char c : token) {
        if (c == '~') out += "~0";
        else if (c == '/') out += "~1";
        else out += c;
    }
    return out;
}

std::string type_name(const Ordered& v) {
    if (v.is_null()) return "null";
    if (v.is_boolean()) return "a boolean";
    if (v.is_number_integer() || v.is_number_unsigned()) return "an integer";
    if (v.is_number()) return "a number";
    if (v.is_string()) return "a string";
    if (v.is_array()) return "an array";
    return "an object";
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> d(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t prev = d[0];
        d[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t cur = d[j];
            d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
            prev = cur;
        }
    }
    return d[b.size()];
}

std::string suggest(const std::string& word, const std::vector<std::string>& known) {
    std::string best;
    std::size_t best_d = 3;
    for (const auto& k : known) {
        const std::size_t dist = edit_distance(word, k);
        if (dist < best_d) best_d = dist, best = k;
    }
    return best.empty() ? "" : "; did you mean '" + best + "'?";
}

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
    std::string out;
    for (const auto& s : v) {
        if (!out.empty()) out += sep;
        out += s;
    }
    return out;
}

// Shell-style wildcard match of a file name: '*' any run, '?' one character.
bool wildcard_match(const std::string& pattern, const std::string& name) {
    std::size_t p = 0, n = 0, star = std::string::npos, mark = 0;
    while (n < name.size()) {
        if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == name[n])) {
            ++p, ++n;
        } else if (p < pattern.size() && pattern[p] == '*') {
            star = p++;
            mark = n;
        } else if (star != std::string::npos) {
            p = star + 1;
            n = ++mark;
        } else {
            return false;
        }
    }
    while (p < pattern.size() && pattern[p] == '*') ++p;
    return p == pattern.size();
}

// Replaces ${name} in every string under v by vars[name]; unknown names are
// issues at the string's pointer.
void substitute_vars(Ordered& v, const std::map<std::string, std::string>& vars, const std::string& pointer,
                     std::vector<ManifestIssue>& issues) {
    if (v.is_string()) {
        const std::string text = v.get<std::string>();
        std::string out;
        for (std::size_t i = 0; i < text.size();) {
            const std::size_t open = text.find("${", i);
            if (open == std::string::npos) {
                out += text.substr(i);
                break;
            }
            const std::size_t close = text.find('}', open);
            if (close == std::string::npos) {
                issues.push_back({pointer, "unterminated ${ in '" + text + "'"});
                return;
            }
            out += text.substr(i, open - i);
            const std::string name = text.substr(open + 2, close - open - 2);
            const auto it = vars.find(name);
            if (it == vars.end()) {
                std::vector<std::string> known;
                for (const auto& [k, _] : vars) known.push_back(k);
                issues.push_back({pointer, "unknown variable ${" + name + "} (defined in /vars: " + (known.empty() ? "none" : join(known)) + ")" +
                                               suggest(name, known)});
                return;
            }
            out += it->second;
            i = close + 1;
        }
        v = out;
    } else if (v.is_array()) {
        for (std::size_t i = 0; i < v.size(); ++i) substitute_vars(v[i], vars, pointer + "/" + std::to_string(i), issues);
    } else if (v.is_object()) {
        for (auto& [k, child] : v.items()) substitute_vars(child, vars, pointer + "/" + escape_pointer(k), issues);
    }
}

// A number as the manifest would write it: integers exactly (9000000000000001,
// not 9e+15), others in the shortest form that reads back the same.
std::string format_number(double v) {
    char buf[32];
    if (std::floor(v) == v && std::abs(v) < 1e16) {
        std::snprintf(buf, sizeof buf, "%.0f", v);
        return buf;
    }
    std::snprintf(buf, sizeof buf, "%.17g", v);
    for (int digits = 1; digits <= 17; ++digits) {
        char shorter[32];
        std::snprintf(shorter, sizeof shorter, "%.*g", digits, v);
        if (std::strtod(shorter, nullptr) == v && std::strlen(shorter) < std::strlen(buf)) return shorter;
    }
    return buf;
}

std::string format_value(const Json& v) { return v.is_number_float() ? format_number(v.get<double>()) : v.dump(); }

// Line and column (1-based) of a byte offset in text.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t byte) {
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
        if (text[i] == '\n') ++line, col = 1;
        else ++col;
    }
    return {line, col};
}

// Builds the ordered document in linear time (nlohmann's ordered_json looks
// every key up in its object as it inserts: quadratic in a large object),
// and reports every key an object gives twice at its JSON pointer; the
// first value stays.
class StrictParser {
public:
    using string_t = Ordered::string_t;
    explicit StrictParser(std::vector<ManifestIssue>& issues) : issues_(issues) {}

    bool null() { return value(Ordered(nullptr)); }
    bool boolean(bool b) { return value(Ordered(b)); }
    bool number_integer(Ordered::number_integer_t v) { return value(Ordered(v)); }
    bool number_unsigned(Ordered::number_unsigned_t v) { return value(Ordered(v)); }
    bool number_float(Ordered::number_float_t v, const string_t&) { return value(Ordered(v)); }
    bool string(string_t& v) { return value(Ordered(std::move(v))); }
    bool binary(Ordered::binary_t& v) { return value(Ordered(std::move(v))); }
    bool start_object(std::size_t) {
        frames_.push_back({Ordered::object(), {}, {}, false, 0});
        return true;
    }
    bool key(string_t& k) {
        Frame& f = frames_.back();
        f.skip = !f.keys.insert(k).second;
        if (f.skip) issues_.push_back({pointer() + "/" + escape_pointer(k), "'" + k + "' is given twice in this object; each key once (the first is kept)"});
        f.key = std::move(k);
        return true;
    }
    bool end_object() { return end(); }
    bool start_array(std::size_t) {
        frames_.push_back({Ordered::array(), {}, {}, false, 0});
        return true;
    }
    bool end_array() { return end(); }
    bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& e) {
        error_position_ = position;
        error_ = e.what();
        error_pointer_ = pointer();
        if (!frames_.empty() && frames_.back().value.is_object() && !frames_.back().key.empty()) error_pointer_ += "/" + escape_pointer(frames_.back().key);
        return false;
    }

    Ordered root;
    std::size_t error_position_ = 0;
    std::string error_, error_pointer_;

private:
    struct Frame {
        Ordered value;
        std::string key;
        std::unordered_set<std::string> keys;
        bool skip = false;
        std::size_t index = 0;
    };
    std::string pointer() const {
        std::string p;
        for (std::size_t i = 0; i + 1 < frames_.size(); ++i)
            p += "/" + (frames_[i].value.is_object() ? escape_pointer(frames_[i].key) : std::to_string(frames_[i].index));
        return p;
    }
    bool value(Ordered v) {
        if (frames_.empty()) {
            root = std::move(v);
            return true;
        }
        Frame& f = frames_.back();
        if (f.value.is_array()) {
            f.value.get_ref<Ordered::array_t&>().push_back(std::move(v));
            ++f.index;
        } else if (!f.skip) {
            static_cast<Ordered::object_t::Container&>(f.value.get_ref<Ordered::object_t&>()).emplace_back(f.key, std::move(v));
        }
        return true;
    }
    bool end() {
        Ordered done = std::move(frames_.back().value);
        frames_.pop_back();
        return value(std::move(done));
    }
    std::vector<ManifestIssue>& issues_;
    std::vector<Frame> frames_;
};

// Experiment and node names: letters, digits, '-', '_' and '.', at least one.
bool valid_name(const std::string& n) {
    return !n.empty() && std::all_of(n.begin(), n.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'; });
}

class Validator {
public:
    Validator(std::string file, std::filesystem::path base, const StageRegistry& reg)
        : file_(std::move(file)), base_(std::move(base)), reg_(reg) {}

    Manifest run(const std::string& text);

private:
    void issue(const std::string& pointer, const std::string& message) { issues_.push_back({pointer, message}); }
    void parse_node(const std::string& name, const Ordered& node, NodeSpec& out);
    bool check_value(const ParamSpec& spec, const Ordered& v, const std::string& pointer, Json& out);
    bool expand_files(const ParamSpec& spec, const Ordered& listing, const std::string& pointer, Ordered& out);
    void order_nodes(std::vector<NodeSpec>& nodes, const std::map<std::string, std::size_t>& index);
    void check_edges(const std::vector<NodeSpec>& nodes);

    std::string file_;
    std::filesystem::path base_;
    const StageRegistry& reg_;
    std::vector<ManifestIssue> issues_;
    bool study_ = false;  // "conventions": "study"
};

bool Validator::check_value(const ParamSpec& spec, const Ordered& v, const std::string& pointer, Json& out) {
    std::string err;
    out = validate_param_value(spec, Json::parse(v.dump()), base_, err);
    if (!err.empty()) {
        issue(pointer, err);
        return false;
    }
    return true;
}

// {"files": "dir/*.png", "exclude": ["dir/x.png", ...]}: the files of one
// folder whose names match, sorted, as the values of a path parameter.
bool Validator::expand_files(const ParamSpec& spec, const Ordered& listing, const std::string& pointer, Ordered& out) {
    if (spec.type != ParamType::Path) {
        issue(pointer, "a file listing {\"files\": ...} sweeps a path parameter; '" + spec.name + "' is not one");
        return false;
    }
    for (const auto& [k, _] : listing.items())
        if (k != "files" && k != "exclude")
            issue(pointer + "/" + escape_pointer(k), "unknown key '" + k + "' in a file listing (known: files, exclude)");
    if (!listing.contains("files") || !listing["files"].is_string() || listing["files"].get<std::string>().empty()) {
        issue(pointer + "/files", "a file listing needs \"files\": a pattern such as \"images/*.png\"");
        return false;
    }
    const std::filesystem::path pattern = listing["files"].get<std::string>();
    std::filesystem::path dir = pattern.parent_path();
    if (dir.is_relative()) dir = base_ / dir;
    const std::string name_pattern = pattern.filename().string();
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) {
        issue(pointer + "/files", "folder not found: " + dir.lexically_normal().string());
        return false;
    }
    std::set<std::filesystem::path> excluded;
    if (listing.contains("exclude")) {
        const Ordered& ex = listing["exclude"];
        if (!ex.is_array()) {
            issue(pointer + "/exclude", "exclude is an array of file paths, got " + type_name(ex));
        } else {
            for (std::size_t i = 0; i < ex.size(); ++i) {
                if (!ex[i].is_string()) {
                    issue(pointer + "/exclude/" + std::to_string(i), "an excluded file is a path string, got " + type_name(ex[i]));
                    continue;
                }
                std::filesystem::path e = ex[i].get<std::string>();
                if (e.is_relative()) e = base_ / e;
                excluded.insert(std::filesystem::weakly_canonical(e, ec));
            }
        }
    }
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
        if (entry.is_regular_file(ec) && wildcard_match(name_pattern, entry.path().filename().string()) &&
            !excluded.count(std::filesystem::weakly_canonical(entry.path(), ec)))
            files.push_back(entry.path());
    if (files.empty()) {
        issue(pointer + "/files", "no file in " + dir.lexically_normal().string() + " matches '" + name_pattern + "'" +
                                      (excluded.empty() ? "" : " (after the exclusions)"));
        return false;
    }
    std::sort(files.begin(), files.end());
    // Each file as the pattern names its folder (relative to the manifest's
    // folder if the pattern is), so that it resolves like any path value.
    out = Ordered::array();
    for (const auto& f : files) out.push_back((pattern.parent_path() / f.filename()).lexically_normal().string());
    return true;
}

void Validator::parse_node(const std::string& name, const Ordered& node, NodeSpec& out) {
    const std::string at = "/nodes/" + escape_pointer(name);
    out.name = name;
    if (!valid_name(name)) issue(at, "a node name uses letters, digits, '-', '_' and '.' only, and at least one: '" + name + "'");
    if (!node.is_object()) {
        issue(at, "a node is an object with \"stage\", \"inputs\", \"params\", \"sweep\", \"zip\"; got " + type_name(node));
        return;
    }
    static const std::vector<std::string> kNodeKeys = {"stage", "inputs", "params", "sweep", "zip", "doc", "rank_with"};
    for (const auto& [k, _] : node.items())
        if (std::find(kNodeKeys.begin(), kNodeKeys.end(), k) == kNodeKeys.end())
            issue(at + "/" + escape_pointer(k), "unknown key '" + k + "' in a node (known: " + join(kNodeKeys) + ")" + suggest(k, kNodeKeys));
    if (!node.contains("stage") || !node["stage"].is_string()) {
        issue(at + "/stage", node.contains("stage") ? "the stage is a string, got " + type_name(node["stage"]) : "missing \"stage\"");
        return;
    }
    if (node.contains("doc") && !node["doc"].is_string()) issue(at + "/doc", "doc is a string, got " + type_name(node["doc"]));
    if (node.contains("rank_with")) {
        if (!node["rank_with"].is_string()) issue(at + "/rank_with", "rank_with names a node, got " + type_name(node["rank_with"]));
        else if (node["rank_with"].get<std::string>().empty()) issue(at + "/rank_with", "rank_with names a node, got an empty string");
        else out.rank_with = node["rank_with"].get<std::string>();
    }
    const std::string stage_name = node["stage"].get<std::string>();
    out.stage = reg_.find(stage_name);
    if (!out.stage) {
        issue(at + "/stage", "unknown stage '" + stage_name + "' (known: " + join(reg_.names()) + ")" + suggest(stage_name, reg_.names()));
        return;
    }
    const StageDef& st = *out.stage;
    if (node.contains("inputs")) {
        const Ordered& in = node["inputs"];
        if (!in.is_array()) {
            issue(at + "/inputs", "inputs is an array of node names, got " + type_name(in));
        } else {
            for (std::size_t i = 0; i < in.size(); ++i) {
                const std::string ip = at + "/inputs/" + std::to_string(i);
                if (in[i].is_string()) {
                    out.inputs.push_back(in[i].get<std::string>());
                    out.gather.emplace_back();
                    continue;
                }
                if (!in[i].is_object()) {
                    issue(ip, "an input is a node name or {\"node\": NAME, \"gather\": [DIMENSION, ...]}, got " + type_name(in[i]));
                    continue;
                }
                static const std::vector<std::string> kInputKeys = {"node", "gather"};
                for (const auto& [k, _] : in[i].items())
                    if (std::find(kInputKeys.begin(), kInputKeys.end(), k) == kInputKeys.end())
                        issue(ip + "/" + escape_pointer(k), "unknown key '" + k + "' of an input (known: node, gather)" + suggest(k, kInputKeys));
                if (!in[i].contains("node") || !in[i]["node"].is_string()) {
                    issue(ip + "/node", "a gathered input names its node: \"node\": NAME");
                    continue;
                }
                std::vector<std::string> over;
                const Ordered* g = in[i].contains("gather") ? &in[i]["gather"] : nullptr;
                if (g && g->is_string()) over.push_back(g->get<std::string>());
                else if (g && g->is_array())
                    for (std::size_t k = 0; k < g->size(); ++k) {
                        if (!(*g)[k].is_string()) issue(ip + "/gather/" + std::to_string(k), "a dimension is a parameter name, got " + type_name((*g)[k]));
                        else if (std::find(over.begin(), over.end(), (*g)[k].get<std::string>()) != over.end())
                            issue(ip + "/gather/" + std::to_string(k), "dimension '" + (*g)[k].get<std::string>() + "' listed twice");
                        else over.push_back((*g)[k].get<std::string>());
                    }
                if (over.empty()) issue(ip + "/gather", "\"gather\" names one or more dimensions of the input to gather over (\"gather\": \"image\")");
                out.inputs.push_back(in[i]["node"].get<std::string>());
                out.gather.push_back(std::move(over));
            }
        }
    }
    std::vector<std::string> param_names;
    for (const auto& p : st.params) param_names.push_back(p.name);
    auto find_spec = [&](const std::string& key, const std::string& pointer) -> const ParamSpec* {
        for (const auto& p : st.params)
            if (p.name == key) return &p;
        issue(pointer, "unknown parameter '" + key + "' of stage " + st.name +
                           (param_names.empty() ? " (it takes none)" : " (known: " + join(param_names) + ")") + suggest(key, param_names));
        return nullptr;
    };
    std::set<std::string> given;
    if (node.contains("params")) {
        const Ordered& ps = node["params"];
        if (!ps.is_object()) {
            issue(at + "/params", "params is an object, got " + type_name(ps));
        } else {
            for (const auto& [k, v] : ps.items()) {
                const std::string p = at + "/params/" + escape_pointer(k);
                const ParamSpec* spec = find_spec(k, p);
                if (!spec) continue;
                given.insert(k);
                if (v.is_array()) {
                    issue(p, "expected one value, got an array; to sweep several values put them under " + at + "/sweep/" + escape_pointer(k));
                    continue;
                }
                Json norm;
                if (check_value(*spec, v, p, norm)) out.params[k] = norm;
            }
        }
    }
    auto add_dimension = [&](const std::vector<std::pair<std::string, const Ordered*>>& cols, const std::string& base_ptr) {
        Dimension dim;
        std::size_t len = 0;
        bool ok = true;
        for (std::size_t c = 0; c < cols.size(); ++c) {
            const std::string& k = cols[c].first;
            const Ordered* list = cols[c].second;
            const std::string p = base_ptr + "/" + escape_pointer(k);
            const ParamSpec* spec = find_spec(k, p);
            if (!spec) { ok = false; continue; }
            if (spec->convention) {
                // A node's rankings compare its configurations; a swept convention would be pooled into them.
                issue(p, "'" + k + "' is a convention and is not swept: the rankings of a node compare its spaces under one set of "
                         "conventions; give each value its own node (as experiments/paper-conventions.json does)");
                ok = false;
                continue;
            }
            if (!given.insert(k).second) {
                issue(p, "parameter '" + k + "' is given more than once (params, sweep or zip)");
                ok = false;
                continue;
            }
            Ordered listed;
            if (list->is_object() && list->contains("files")) {
                if (!expand_files(*spec, *list, p, listed)) {
                    ok = false;
                    continue;
                }
                list = &listed;
            }
            if (!list->is_array() || list->empty()) {
                issue(p, "a swept parameter takes a non-empty array of values, got " + (list->is_array() ? std::string("an empty array") : type_name(*list)));
                ok = false;
                continue;
            }
            if (c > 0 && list->size() != len) {
                issue(p, "zipped parameters vary together and need equal lengths: '" + k + "' has " + std::to_string(list->size()) +
                             " values, '" + cols[0].first + "' has " + std::to_string(len));
                ok = false;
                continue;
            }
            len = list->size();
            dim.params.push_back(k);
            if (dim.values.empty()) dim.values.resize(len);
            for (std::size_t i = 0; i < list->size(); ++i) {
                Json norm;
                if (check_value(*spec, (*list)[i], p + "/" + std::to_string(i), norm)) dim.values[i].push_back(norm);
                else ok = false;
            }
        }
        if (ok && !dim.params.empty()) {
            // A value twice would make the same jobs twice.
            std::unordered_map<std::string, std::size_t> seen;
            for (std::size_t i = 0; i < dim.values.size(); ++i) {
                std::string v;
                for (const Json& x : dim.values[i]) v += (v.empty() ? "" : ", ") + format_value(x);
                const auto [it, fresh] = seen.emplace(v, i);
                if (!fresh) {
                    issue(base_ptr + "/" + escape_pointer(cols[0].first) + "/" + std::to_string(i),
                          (cols.size() == 1 ? "value " : "values (") + v + (cols.size() == 1 ? "" : ")") + " listed twice (also at " +
                              std::to_string(it->second) + "); each once");
                    ok = false;
                }
            }
        }
        if (ok && !dim.params.empty()) out.dims.push_back(std::move(dim));
    };
    if (node.contains("sweep")) {
        const Ordered& sw = node["sweep"];
        if (!sw.is_object()) issue(at + "/sweep", "sweep is an object of parameter: [values], got " + type_name(sw));
        else
            for (const auto& [k, v] : sw.items()) add_dimension({{k, &v}}, at + "/sweep");
    }
    if (node.contains("zip")) {
        const Ordered& zp = node["zip"];
        if (!zp.is_array()) {
            issue(at + "/zip", "zip is an array of groups {parameter: [values], ...}, got " + type_name(zp));
        } else {
            for (std::size_t g = 0; g < zp.size(); ++g) {
                const std::string gp = at + "/zip/" + std::to_string(g);
                if (!zp[g].is_object() || zp[g].empty()) {
                    issue(gp, "a zip group is a non-empty object {parameter: [values], ...}");
                    continue;
                }
                std::vector<std::pair<std::string, const Ordered*>> cols;
                for (const auto& [k, v] : zp[g].items()) cols.emplace_back(k, &v);
                add_dimension(cols, gp);
            }
        }
    }
    for (const auto& p : st.params) {
        if (given.count(p.name)) continue;
        if (p.default_value.is_null()) issue(at + "/params", "stage " + st.name + " needs parameter '" + p.name + "' (" + p.doc + ")");
        else out.params[p.name] = study_ && p.convention ? p.study_value : p.default_value;
    }
}

void Validator::order_nodes(std::vector<NodeSpec>& nodes, const std::map<std::string, std::size_t>& index) {
    // Depth-first, inputs first; manifest order breaks ties. Reports a cycle
    // with its path. A loop, not recursion: a chain of a million nodes is as
    // deep as the stack would need to be.
    const std::size_t n = nodes.size(), none = static_cast<std::size_t>(-1);
    std::vector<int> state(n, 0);                 // 0 new, 1 on the path, 2 done
    std::vector<std::size_t> next(n, 0), position(n, none), order, path;
    for (std::size_t root = 0; root < n; ++root) {
        if (state[root] != 0) continue;
        state[root] = 1;
        position[root] = 0;
        path.push_back(root);
        while (!path.empty()) {
            const std::size_t i = path.back();
            if (next[i] == nodes[i].inputs.size()) {
                state[i] = 2;
                order.push_back(i);
                path.pop_back();
                continue;
            }
            const auto it = index.find(nodes[i].inputs[next[i]++]);
            if (it == index.end() || state[it->second] == 2) continue;
            const std::size_t j = it->second;
            if (state[j] == 1) {
                std::string cycle;
                const std::size_t from = position[j], length = path.size() - from;
                for (std::size_t k = from; k < path.size(); ++k) {
                    if (length > 20 && k == from + 10) {
                        cycle += "... (" + std::to_string(length - 20) + " more) -> ";
                        k = path.size() - 10;
                    }
                    cycle += nodes[path[k]].name + " -> ";
                }
                issue("/nodes/" + escape_pointer(nodes[i].name) + "/inputs", "cycle: " + cycle + nodes[j].name);
                continue;
            }
            state[j] = 1;
            position[j] = path.size();
            path.push_back(j);
        }
    }
    std::vector<NodeSpec> sorted;
    sorted.reserve(n);
    for (std::size_t i : order) sorted.push_back(std::move(nodes[i]));
    nodes = std::move(sorted);
}

void Validator::check_edges(const std::vector<NodeSpec>& nodes) {
    std::map<std::string, const NodeSpec*> by_name;
    for (const auto& n : nodes) by_name[n.name] = &n;
    std::map<std::string, std::map<std::string, std::string>> dims;  // node -> dim -> node that sweeps it
    std::vector<std::string> names;  // every node's, when a missing input needs them
    int suggested = 0;
    for (const auto& n : nodes) {
        const std::string at = "/nodes/" + escape_pointer(n.name);
        if (!n.stage) continue;
        const StageDef& st = *n.stage;
        const std::size_t want = st.inputs.size();
        if (st.variadic_inputs ? n.inputs.empty() : n.inputs.size() != want) {
            std::string need = st.variadic_inputs ? "one or more inputs" : std::to_string(want) + (want == 1 ? " input" : " inputs");
            std::vector<std::string> types;
            for (auto* t : st.inputs) types.push_back(t->name);
            issue(at + "/inputs", "stage " + st.name + " takes " + need + (types.empty() ? "" : " (" + join(types) + ")") + ", got " +
                                      std::to_string(n.inputs.size()));
        }
        auto& mine = dims[n.name];
        for (std::size_t i = 0; i < n.inputs.size(); ++i) {
            const std::string p = at + "/inputs/" + std::to_string(i);
            const auto it = by_name.find(n.inputs[i]);
            if (it == by_name.end()) {
                if (names.empty())
                    for (const auto& [k, _] : by_name) names.push_back(k);
                // A suggestion is an edit distance to every name: for the first few only.
                issue(p, "missing input node '" + n.inputs[i] + "'" + (++suggested <= 20 ? suggest(n.inputs[i], names) : std::string()));
                continue;
            }
            const NodeSpec& src = *it->second;
            if (src.stage && !st.inputs.empty()) {
                const DataType* want_t = st.inputs[st.variadic_inputs ? 0 : std::min(i, st.inputs.size() - 1)];
                if (i < st.inputs.size() || st.variadic_inputs)
                    if (src.stage->output != want_t)
                        issue(p, "node '" + src.name + "' (stage " + src.stage->name + ") produces " + src.stage->output->name + "; stage " +
                                     st.name + " needs " + want_t->name + " here");
            }
            const auto& over = i < n.gather.size() ? n.gather[i] : std::vector<std::string>{};
            if (!over.empty() && !st.variadic_inputs)
                issue(p, "stage " + st.name + " takes one job per input; a gathered input goes to a stage that takes a list (one or more inputs)");
            for (std::size_t k = 0; k < over.size(); ++k)
                if (!dims[src.name].count(over[k])) {
                    std::vector<std::string> known;
                    for (const auto& [d, _] : dims[src.name]) known.push_back(d);
                    issue(p + "/gather" + (over.size() > 1 ? "/" + std::to_string(k) : std::string()),
                          "node '" + src.name + "' does not vary along '" + over[k] + "' (its dimensions: " + (known.empty() ? "none" : join(known)) + ")" +
                              suggest(over[k], known));
                }
            for (const auto& [d, owner] : dims[src.name])
                if (std::find(over.begin(), over.end(), d) == over.end()) mine.emplace(d, owner);
        }
        for (std::size_t k = 0; k < n.dims.size(); ++k)
            for (const auto& p : n.dims[k].params) {
                const auto it = mine.find(p);
                if (it != mine.end() && it->second != n.name)
                    issue(at, "parameter '" + p + "' is swept here and also upstream by node '" + it->second +
                                  "'; a dimension name must be swept once along a path (rename or move the sweep)");
                mine[p] = n.name;
            }
    }
    // rank_with: a backproject node whose results join another's rankings
    // must score what that one scores: the same own parameters and sweeps,
    // the same dimensions along its ancestry but for the configuration's
    // own (space, a learned space's input).
    for (const auto& n : nodes) {
        if (n.rank_with.empty()) continue;
        const std::string at = "/nodes/" + escape_pointer(n.name) + "/rank_with";
        const auto it = by_name.find(n.rank_with);
        if (it == by_name.end()) {
            issue(at, "no node '" + n.rank_with + "' to rank with");
            continue;
        }
        const NodeSpec& t = *it->second;
        if (&t == &n) issue(at, "a node ranks with another node, not itself");
        else if (!t.rank_with.empty()) issue(at, "node '" + n.rank_with + "' ranks with '" + t.rank_with + "' itself: name that node");
        else if (n.stage && t.stage && n.stage != t.stage)
            issue(at, "node '" + n.rank_with + "' is a " + t.stage->name + " node, this one " + n.stage->name + ": rankings join results of one stage");
        else if (n.stage && !n.stage->ranked)
            issue(at, "rank_with joins rankings made unit by unit (the backproject stage's); stage " + n.stage->name + " has none");
        else if (n.params != t.params)
            issue(at, "node '" + n.rank_with + "' has parameters " + t.params.dump() + ", this one " + n.params.dump() +
                          ": joined results must be scored alike");
        else {
            auto own = [](const NodeSpec& x) {
                std::map<std::string, std::vector<Json>> out;  // parameter -> its values
                for (const Dimension& d : x.dims)
                    for (std::size_t k = 0; k < d.params.size(); ++k)
                        for (const auto& v : d.values) out[d.params[k]].push_back(v[k]);
                return out;
            };
            auto ancestry = [&](const NodeSpec& x) {
                std::vector<std::string> out;
                for (const auto& [d, _] : dims[x.name])
                    if (d != "space" && d != "input") out.push_back(d);
                return out;
            };
            if (own(n) != own(t)) issue(at, "node '" + n.rank_with + "' sweeps its own parameters otherwise: joined results must be scored alike (same bins, theta)");
            else if (ancestry(n) != ancestry(t))
                issue(at, "node '" + n.rank_with + "' varies along " + join(ancestry(t)) + ", this one along " + join(ancestry(n)) +
                              " (besides space and input): joined rankings pair the same units");
        }
    }
}

Manifest Validator::run(const std::string& text) {
    Manifest m;
    m.file = file_;
    m.base_dir = base_;
    m.text = text;
    Ordered doc;
    {
        StrictParser parser(issues_);
        if (!Ordered::sax_parse(text, &parser)) {
            const auto [line, col] = line_column(text, parser.error_position_);
            throw ManifestError(file_, {{parser.error_pointer_, "not valid JSON at line " + std::to_string(line) + ", column " + std::to_string(col) + ": " +
                                                                    parser.error_}});
        }
        doc = std::move(parser.root);
    }
    if (!doc.is_object()) throw ManifestError(file_, {{"", "a manifest is a JSON object, got " + type_name(doc)}});
    static const std::vector<std::string> kTop = {"experiment", "database", "description", "conventions", "vars", "nodes", "$schema"};
    for (const auto& [k, _] : doc.items())
        if (std::find(kTop.begin(), kTop.end(), k) == kTop.end())
            issue("/" + escape_pointer(k), "unknown key '" + k + "' (known: " + join(kTop) + ")" + suggest(k, kTop));
    if (!doc.contains("experiment") || !doc["experiment"].is_string() || doc["experiment"].get<std::string>().empty()) {
        issue("/experiment", "missing or empty \"experiment\": the experiment's name");
    } else {
        m.experiment = doc["experiment"].get<std::string>();
        if (!valid_name(m.experiment)) issue("/experiment", "an experiment name uses letters, digits, '-', '_' and '.' only: '" + m.experiment + "'");
    }
    if (doc.contains("database")) {
        if (!doc["database"].is_string() || doc["database"].get<std::string>().empty()) issue("/database", "the database is a path string");
        else m.database = doc["database"].get<std::string>();
    } else if (!m.experiment.empty()) {
        m.database = "results/" + m.experiment + ".sqlite";
    }
    if (doc.contains("description")) {
        if (doc["description"].is_string()) m.description = doc["description"].get<std::string>();
        else issue("/description", "the description is a string, got " + type_name(doc["description"]));
    }
    if (doc.contains("conventions")) {
        const Ordered& c = doc["conventions"];
        static const std::vector<std::string> kConventions = {"chromasweep", "study"};
        if (!c.is_string() || std::find(kConventions.begin(), kConventions.end(), c.get<std::string>()) == kConventions.end()) {
            issue("/conventions", "conventions is \"chromasweep\" (the default: exact normalisation, the CIE definitions, bin counts, theta) or \"study\" "
                                  "(the authors' code: 8-bit normalisation, OpenCV's conversions, bin widths, the 8-bit map > 0); got " +
                                      (c.is_string() ? "\"" + c.get<std::string>() + "\"" : type_name(c)));
        } else {
            m.conventions = c.get<std::string>();
            study_ = m.conventions == "study";
        }
    }
    if (doc.contains("$schema") && !doc["$schema"].is_string()) issue("/$schema", "$schema is a string (a path or URL of the schema), got " + type_name(doc["$schema"]));
    if (!doc.contains("nodes") || !doc["nodes"].is_object() || doc["nodes"].empty()) {
        issue("/nodes", "\"nodes\" is a non-empty object: node name -> {stage, inputs, params, sweep, zip}");
        throw ManifestError(file_, issues_);
    }
    // Variables: "${name}" in any string of the nodes, one place to change a
    // dataset folder, say.
    std::map<std::string, std::string> vars;
    if (doc.contains("vars")) {
        const Ordered& vs = doc["vars"];
        if (!vs.is_object()) {
            issue("/vars", "vars is an object of name: string, got " + type_name(vs));
        } else {
            for (const auto& [k, v] : vs.items()) {
                if (!v.is_string()) issue("/vars/" + escape_pointer(k), "a variable's value is a string, got " + type_name(v));
                else vars[k] = v.get<std::string>();
            }
        }
    }
    substitute_vars(doc["nodes"], vars, "/nodes", issues_);
    std::map<std::string, std::size_t> index;
    for (const auto& [name, node] : doc["nodes"].items()) {
        index[name] = m.nodes.size();
        m.nodes.emplace_back();
        parse_node(name, node, m.nodes.back());
    }
    order_nodes(m.nodes, index);
    check_edges(m.nodes);
    if (!issues_.empty()) throw ManifestError(file_, issues_);
    return m;
}

}  // namespace

const NodeSpec* Manifest::node(const std::string& name) const {
    for (const auto& n : nodes)
        if (n.name == name) return &n;
    return nullptr;
}

ManifestError::ManifestError(std::string file, std::vector<ManifestIssue> issues)
    : std::runtime_error([&] {
          std::string s;
          for (const auto& i : issues) {
              if (!s.empty()) s += '\n';
              s += file + ": " + (i.pointer.empty() ? "" : i.pointer + ": ") + i.message;
          }
          return s;
      }()),
      file_(std::move(file)),
      issues_(std::move(issues)) {}

Json validate_param_value(const ParamSpec& spec, const Json& v, const std::filesystem::path& base_dir, std::string& error) {
    error.clear();
    auto got = [&] { return type_name(Ordered::parse(v.dump())); };
    switch (spec.type) {
        case ParamType::Int: {
            if (!(v.is_number_integer() || v.is_number_unsigned() ||
                  (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>()))) {
                error = "expected an integer, got " + got();
                return {};
            }
            const double d = v.get<double>();
            if (d < spec.min || d > spec.max || (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(spec.max))) {
                error = format_value(v) + " is outside [" + format_number(spec.min) + ", " + format_number(spec.max) + "]";
                return {};
            }
            if (v.is_number_integer()) return v.get<std::int64_t>();
            if (v.is_number_unsigned()) return static_cast<std::int64_t>(v.get<std::uint64_t>());
            return static_cast<std::int64_t>(d);
        }
        case ParamType::Double: {
            if (!v.is_number()) {
                error = "expected a number, got " + got();
                return {};
            }
            const double d = v.get<double>();
            if (!(d >= spec.min && d <= spec.max)) {
                error = format_number(d) + " is outside [" + format_number(spec.min) + ", " + format_number(spec.max) + "]";
                return {};
            }
            return d;
        }
        case ParamType::Bool:
            if (!v.is_boolean()) {
                error = "expected true or false, got " + got();
                return {};
            }
            return v;
        case ParamType::String:
            if (!v.is_string()) {
                error = "expected a string, got " + got();
                return {};
            }
            return v;
        case ParamType::Choice: {
            if (!v.is_string()) {
                error = "expected one of " + join(spec.choices) + ", got " + got();
                return {};
            }
            const std::string s = v.get<std::string>();
            for (const auto& c : spec.choices)
                if (c == s) return c;
            if (spec.choices_case_insensitive) {
                std::vector<std::string> hits;
                for (const auto& c : spec.choices)
                    if (detail::iequal(c, s)) hits.push_back(c);
                if (hits.size() == 1) return hits[0];
                if (hits.size() > 1) {
                    error = "'" + s + "' is ambiguous: " + join(hits) + " (spell the case exactly)";
                    return {};
                }
            }
            error = "unknown " + spec.name + " '" + s + "' (known: " + join(spec.choices) + ")" + suggest(s, spec.choices);
            return {};
        }
        case ParamType::Path: {
            if (v.is_string() && v.get<std::string>().empty() && spec.default_value == Json("")) return "";  // an optional file, not given
            if (!v.is_string() || v.get<std::string>().empty()) {
                error = "expected a file path, got " + got();
                return {};
            }
            std::filesystem::path p = v.get<std::string>();
            if (p.is_relative()) p = base_dir / p;
            std::error_code ec;
            const auto st = std::filesystem::status(p, ec);
            if (!std::filesystem::exists(st)) {
                error = "source file not found: " + p.lexically_normal().string();
                return {};
            }
            if (!std::filesystem::is_regular_file(st)) {
                error = "source file " + p.lexically_normal().string() + " is " + (std::filesystem::is_directory(st) ? "a directory" : "not a regular file") +
                        " (a device or a FIFO is never done being read)";
                return {};
            }
            return std::filesystem::weakly_canonical(p).string();
        }
    }
    return {};
}

Manifest load_manifest(const std::filesystem::path& path, const StageRegistry& registry) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(st)) throw ManifestError(path.string(), {{"", "no such manifest file"}});
    // A file, or a pipe (submit <(generate)); never a device, which would be read forever.
    if (!std::filesystem::is_regular_file(st) && !std::filesystem::is_fifo(st))
        throw ManifestError(path.string(), {{"", std::string("is ") + (std::filesystem::is_directory(st) ? "a directory" : "a device or a socket") +
                                                     ", not a manifest file"}});
    constexpr std::size_t kLargest = std::size_t{256} << 20;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ManifestError(path.string(), {{"", "cannot read the manifest file"}});
    std::string text;
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
        text.append(buf, static_cast<std::size_t>(in.gcount()));
        if (text.size() > kLargest) throw ManifestError(path.string(), {{"", "is larger than 256 MiB, the most a manifest may be"}});
    }
    return parse_manifest(text, path.string(), path.parent_path().empty() ? "." : path.parent_path(), registry);
}

Manifest parse_manifest(const std::string& text, const std::string& file, const std::filesystem::path& base_dir,
                        const StageRegistry& registry) {
    return Validator(file, base_dir, registry).run(text);
}

}  // namespace chromasweep::pipeline
