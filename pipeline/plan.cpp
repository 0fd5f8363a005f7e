#include "pipeline/plan.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

namespace chromasweep::pipeline {
namespace {

struct Interner {
    std::vector<std::string>& items;
    std::unordered_map<std::string, std::uint32_t> index;
    std::uint32_t operator()(const std::string& s) {
        const auto [it, fresh] = index.emplace(s, static_cast<std::uint32_t>(items.size()));
        if (fresh) items.push_back(s);
        return it->second;
    }
};

std::vector<Coord> merge(const std::vector<Coord>& a, const std::vector<Coord>& b) {
    std::vector<Coord> out;
    std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out),
                   [](const Coord& x, const Coord& y) { return x.dim < y.dim; });
    return out;
}

// The values of `dims` in coords (both sorted), as a hashable string.
std::string project(const std::vector<Coord>& coords, const std::vector<std::uint32_t>& dims) {
    std::string out;
    auto it = coords.begin();
    for (std::uint32_t d : dims) {
        while (it != coords.end() && it->dim < d) ++it;
        const std::uint32_t v = (it != coords.end() && it->dim == d) ? it->value : 0xffffffffu;
        out.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
    return out;
}

}  // namespace

std::string Plan::coords_text(const Job& j) const {
    std::string out;
    for (const Coord& c : j.coords) {
        if (!out.empty()) out += ' ';
        out += dim_names[c.dim] + "=" + dim_values[c.value];
    }
    return out;
}

namespace {

std::uint64_t times(std::uint64_t a, std::uint64_t b) {  // saturating
    return b != 0 && a > std::numeric_limits<std::uint64_t>::max() / b ? std::numeric_limits<std::uint64_t>::max() : a * b;
}

// 12345678 -> "12,345,678" (saturated: "more than 18 billion billion").
std::string count_text(std::uint64_t n) {
    if (n == std::numeric_limits<std::uint64_t>::max()) return "more than 18,446,744,073,709,551,614";
    std::string d = std::to_string(n), out;
    for (std::size_t i = 0; i < d.size(); ++i) {
        if (i && (d.size() - i) % 3 == 0) out += ',';
        out += d[i];
    }
    return out;
}

}  // namespace

Json key_params_of(const StageDef& st, const Json& params) {
    Json kp = params;
    // A convention at its default, or where it changes nothing, is left
    // out: keys stay as they were before it, and jobs it cannot change are shared.
    for (const auto& spec : st.params) {
        if (!kp.contains(spec.name)) continue;
        if (spec.placement || ((spec.convention || spec.omit_default) && kp[spec.name] == spec.default_value) ||
            (spec.convention && spec.convention_applies && !spec.convention_applies(params)))
            kp.erase(spec.name);
    }
    Json revised = Json::array();
    for (const auto& r : st.revisions)
        if (r.applies(params)) revised.push_back(r.tag);
    if (!revised.empty()) kp["$revisions"] = std::move(revised);
    return kp;
}

void add_source_contents(const StageDef& st, const Json& params, const std::any* typed, Json& key_params,
                         const std::function<std::optional<std::string>(const std::string& path, const std::string& param)>& content,
                         const std::function<void(const std::string& what)>& part_failed) {
    for (const auto& spec : st.params) {
        if (spec.type != ParamType::Path || !params.contains(spec.name) || params[spec.name].get<std::string>().empty()) continue;  // "": not given
        if (spec.read_in_part) key_params[spec.name] = "read in part";  // key_text says what of it
        else if (auto c = content(params[spec.name].get<std::string>(), "/params/" + spec.name)) key_params[spec.name] = *c;
    }
    if (!typed) return;
    if (st.key_files) {
        Json contents = Json::array();
        for (const std::string& path : st.key_files(*typed))
            if (auto c = content(path, "")) contents.push_back(*c);
        key_params["$files"] = std::move(contents);
    }
    if (st.key_text) {
        try {
            const std::string text = st.key_text(*typed);
            if (!text.empty()) {
                KeyHasher h;
                h.add("chromasweep-part/1").add(text);
                key_params["$part"] = h.finish().hex();
            }
        } catch (const Interrupted&) {
            throw;
        } catch (const std::exception& e) {
            part_failed(e.what());
        }
    }
}

Plan make_plan(const Manifest& m, const PlanOptions& o) {
    Plan p;
    p.manifest = &m;
    Interner dim_ids{p.dim_names, {}}, value_ids{p.dim_values, {}};
    std::map<std::string, std::uint32_t> node_index;
    std::vector<std::vector<std::uint32_t>> node_dims(m.nodes.size());  // sorted dim ids per node
    std::map<std::string, Key> file_hashes;
    std::vector<ManifestIssue> issues;

    for (std::uint32_t n = 0; n < m.nodes.size(); ++n) {
        const NodeSpec& node = m.nodes[n];
        const StageDef& st = *node.stage;
        node_index[node.name] = n;
        const std::string at = "/nodes/" + node.name;

        // Variants: the cartesian product of this node's dimensions, counted
        // before any is made.
        std::uint64_t variant_count = 1;
        std::string sweeps;
        for (const auto& d : node.dims) {
            variant_count = times(variant_count, d.values.size());
            sweeps += (sweeps.empty() ? "" : " x ") + d.params[0] + (d.params.size() > 1 ? " (zipped)" : "") + " " + std::to_string(d.values.size());
        }
        auto refuse = [&](std::uint64_t jobs) {
            throw ManifestError(m.file, {{at, "node '" + node.name + "' makes " + count_text(jobs) + " jobs (" + (sweeps.empty() ? "its inputs" : sweeps + " and its inputs") +
                                                  "), and the plan would have " + count_text(p.jobs.size() + jobs) + "; more than " + count_text(o.max_jobs) +
                                                  " is refused (--max-jobs raises the limit)"}});
        };
        if (variant_count > o.max_jobs - std::min<std::uint64_t>(o.max_jobs, p.jobs.size())) refuse(variant_count);
        const std::uint32_t first_variant = static_cast<std::uint32_t>(p.variants.size());
        std::vector<std::size_t> idx(node.dims.size(), 0);
        std::vector<std::uint32_t> own_dims;
        for (const auto& d : node.dims)
            for (const auto& name : d.params) own_dims.push_back(dim_ids(name));
        while (true) {
            if (o.stop && o.stop->load()) throw Interrupted("stopped while planning");
            Variant v;
            v.params = node.params;
            for (std::size_t d = 0; d < node.dims.size(); ++d)
                for (std::size_t k = 0; k < node.dims[d].params.size(); ++k) {
                    const Json& val = node.dims[d].values[idx[d]][k];
                    v.params[node.dims[d].params[k]] = val;
                    v.coords.push_back({dim_ids(node.dims[d].params[k]), value_ids(val.dump())});
                }
            std::sort(v.coords.begin(), v.coords.end(), [](const Coord& a, const Coord& b) { return a.dim < b.dim; });
            v.key_params = key_params_of(st, v.params);
            // A file counts by its content ("content:<hash>"), each read once
            // a plan; an unreadable one is an issue at `pointer`.
            auto content = [&](const std::string& path, const std::string& pointer, const std::string& context) -> std::optional<std::string> {
                auto it = file_hashes.find(path);
                if (it == file_hashes.end()) {
                    try {
                        it = file_hashes.emplace(path, hash_file(path, o.stop)).first;
                    } catch (const Interrupted&) {
                        throw;
                    } catch (const std::exception& e) {
                        issues.push_back({pointer, e.what() + context});
                        return std::nullopt;
                    }
                }
                return "content:" + it->second.hex();
            };
            bool parsed = true;
            try {
                v.typed = st.parse(v.params);
            } catch (const ParamError& e) {
                parsed = false;
                issues.push_back({at + "/params/" + e.param, std::string(e.what()) + " (with " + v.params.dump() + ")"});
            }
            const std::string read_by = " (read by the job with " + v.params.dump() + ")";
            add_source_contents(
                st, v.params, parsed ? &v.typed : nullptr, v.key_params,
                [&](const std::string& path, const std::string& param) {
                    return param.empty() ? content(path, at, read_by) : content(path, at + param, "");
                },
                [&](const std::string& what) { issues.push_back({at, what + read_by}); });
            v.key_text = v.key_params.dump();
            p.variants.push_back(std::move(v));
            std::size_t d = 0;
            for (; d < node.dims.size(); ++d) {
                if (++idx[d] < node.dims[d].values.size()) break;
                idx[d] = 0;
            }
            if (d == node.dims.size()) break;
        }
        const std::uint32_t end_variant = static_cast<std::uint32_t>(p.variants.size());

        // Input combinations, joined on shared dimensions.
        struct Combo {
            std::vector<std::uint32_t> inputs;
            std::vector<Coord> coords;
        };
        std::vector<Combo> combos{Combo{}};
        std::vector<std::uint32_t> acc_dims;
        for (std::size_t input = 0; input < node.inputs.size(); ++input) {
            const std::uint32_t in = node_index.at(node.inputs[input]);
            const auto [b, e] = p.node_jobs[in];
            // A plain input offers each of its jobs; a gathered one each group
            // of its jobs equal on the dimensions it keeps, as one member, its
            // distinct jobs in key order (the set, not the listing order, makes the key).
            std::vector<std::uint32_t> gathered;
            if (input < node.gather.size())
                for (const std::string& d : node.gather[input]) gathered.push_back(dim_ids(d));
            std::sort(gathered.begin(), gathered.end());
            std::vector<std::uint32_t> in_dims;
            std::set_difference(node_dims[in].begin(), node_dims[in].end(), gathered.begin(), gathered.end(), std::back_inserter(in_dims));
            struct Member {
                std::vector<std::uint32_t> jobs;
                std::vector<Coord> coords;
            };
            std::vector<Member> members;
            if (!gathered.empty()) {
                std::unordered_map<std::string, std::size_t> group;
                for (std::uint32_t j = b; j < e; ++j) {
                    const auto [it, fresh] = group.emplace(project(p.jobs[j].coords, in_dims), members.size());
                    if (fresh) {
                        Member member;
                        for (const Coord& c : p.jobs[j].coords)
                            if (!std::binary_search(gathered.begin(), gathered.end(), c.dim)) member.coords.push_back(c);
                        members.push_back(std::move(member));
                    }
                    members[it->second].jobs.push_back(j);
                }
                // A set of distinct work: jobs of equal key (a photo listed twice, or
                // under two folds, or two identical files) are one member, once.
                for (Member& member : members) {
                    std::stable_sort(member.jobs.begin(), member.jobs.end(), [&](std::uint32_t x, std::uint32_t y) { return p.jobs[x].key < p.jobs[y].key; });
                    member.jobs.erase(
                        std::unique(member.jobs.begin(), member.jobs.end(), [&](std::uint32_t x, std::uint32_t y) { return p.jobs[x].key == p.jobs[y].key; }),
                        member.jobs.end());
                }
            }
            const bool plain = gathered.empty();
            const std::size_t member_count = plain ? e - b : members.size();
            auto coords_of = [&](std::size_t k) -> const std::vector<Coord>& { return plain ? p.jobs[b + k].coords : members[k].coords; };
            std::vector<std::uint32_t> shared;
            std::set_intersection(acc_dims.begin(), acc_dims.end(), in_dims.begin(), in_dims.end(), std::back_inserter(shared));
            std::unordered_map<std::string, std::vector<std::uint32_t>> by_shared;
            for (std::size_t k = 0; k < member_count; ++k) by_shared[project(coords_of(k), shared)].push_back(static_cast<std::uint32_t>(k));
            // Counted before made: a join can multiply.
            std::uint64_t next_count = 0;
            for (const Combo& c : combos) {
                const auto hit = by_shared.find(project(c.coords, shared));
                if (hit != by_shared.end()) next_count += hit->second.size();
            }
            const std::uint64_t room = o.max_jobs - std::min<std::uint64_t>(o.max_jobs, p.jobs.size());
            if (times(next_count, variant_count) > room) refuse(times(next_count, variant_count));
            std::vector<Combo> next;
            for (const Combo& c : combos) {
                const auto hit = by_shared.find(project(c.coords, shared));
                if (hit == by_shared.end()) continue;
                for (std::uint32_t k : hit->second) {
                    Combo nc{c.inputs, merge(c.coords, coords_of(k))};
                    if (plain) nc.inputs.push_back(b + k);
                    else nc.inputs.insert(nc.inputs.end(), members[k].jobs.begin(), members[k].jobs.end());
                    next.push_back(std::move(nc));
                }
            }
            combos = std::move(next);
            std::vector<std::uint32_t> u;
            std::set_union(acc_dims.begin(), acc_dims.end(), in_dims.begin(), in_dims.end(), std::back_inserter(u));
            acc_dims = std::move(u);
        }
        std::sort(own_dims.begin(), own_dims.end());
        std::set_union(acc_dims.begin(), acc_dims.end(), own_dims.begin(), own_dims.end(), std::back_inserter(node_dims[n]));

        const std::uint32_t first_job = static_cast<std::uint32_t>(p.jobs.size());
        if (times(combos.size(), end_variant - first_variant) > o.max_jobs - std::min<std::uint64_t>(o.max_jobs, p.jobs.size()))
            refuse(times(combos.size(), end_variant - first_variant));
        for (const Combo& c : combos)
            for (std::uint32_t v = first_variant; v < end_variant; ++v) {
                if ((p.jobs.size() & 4095) == 0 && o.stop && o.stop->load()) throw Interrupted("stopped while planning");
                Job j;
                j.node = n;
                j.variant = v;
                j.inputs = c.inputs;
                j.coords = merge(c.coords, p.variants[v].coords);
                KeyHasher h;
                h.add("chromasweep-job/1").add(st.name).add(st.version).add(p.variants[v].key_text);
                for (std::uint32_t in : j.inputs) h.add(p.jobs[in].key);
                j.key = h.finish();
                p.jobs.push_back(std::move(j));
            }
        p.node_jobs.emplace_back(first_job, static_cast<std::uint32_t>(p.jobs.size()));
    }
    if (!issues.empty()) throw ManifestError(m.file, issues);
    return p;
}

std::string plan_dot(const Plan& p) {
    std::ostringstream out;
    out << "digraph \"" << p.manifest->experiment << "\" {\n  rankdir=LR;\n  node [shape=box, fontname=\"sans-serif\"];\n";
    for (std::size_t n = 0; n < p.manifest->nodes.size(); ++n) {
        const NodeSpec& node = p.manifest->nodes[n];
        const auto [b, e] = p.node_jobs[n];
        out << "  \"" << node.name << "\" [label=\"" << node.name << "\\n" << node.stage->name << " v" << node.stage->version << "\\n"
            << (e - b) << (e - b == 1 ? " job" : " jobs") << "\"];\n";
    }
    for (const NodeSpec& node : p.manifest->nodes)
        for (std::size_t i = 0; i < node.inputs.size(); ++i) {
            out << "  \"" << node.inputs[i] << "\" -> \"" << node.name << "\"";
            if (i < node.gather.size() && !node.gather[i].empty()) {
                std::string over;
                for (const auto& d : node.gather[i]) over += (over.empty() ? "" : ", ") + d;
                out << " [label=\"gather " << over << "\", style=bold]";
            }
            out << ";\n";
        }
    out << "}\n";
    return out.str();
}

}  // namespace chromasweep::pipeline
