#include "pipeline/report/claims.hpp"

#include "stages/colour/groups.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "pipeline/report/claims_data.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/measures.hpp"
#include "pipeline/report/page.hpp"
#include "stages/backproject.hpp"
#include "stages/colour/space.hpp"

namespace chromasweep::report {
namespace {

using Json = nlohmann::json;

const Json& member(const Json& j, const std::string& key, const std::string& at, const std::string& file) {
    if (!j.is_object() || !j.contains(key)) throw ReportError(file + ": " + at + ": missing \"" + key + "\"");
    return j.at(key);
}

std::string text_of(const Json& j, const std::string& key, const std::string& at, const std::string& file) {
    const Json& v = member(j, key, at, file);
    if (!v.is_string()) throw ReportError(file + ": " + at + "/" + key + ": expected a string");
    return v.get<std::string>();
}

ClaimRule parse_rule(const Json& r, const std::string& at, const std::string& file) {
    ClaimRule rule;
    rule.kind = text_of(r, "kind", at, file);
    rule.analysis = text_of(r, "analysis", at, file);
    rule.measure = text_of(r, "measure", at, file);
    rule.scope = text_of(r, "scope", at, file);
    rule.subset = text_of(r, "subset", at, file);
    static const std::map<std::string, std::set<std::string>> kMeasures = {
        {"detectability", {"f_measure", "recall", "precision"}}, {"discriminability", {"silhouette_em"}}, {"search", {"time"}}};
    const auto m = kMeasures.find(rule.analysis);
    if (m == kMeasures.end()) throw ReportError(file + ": " + at + "/analysis: '" + rule.analysis + "' is none of detectability, discriminability, search");
    if (!m->second.count(rule.measure)) throw ReportError(file + ": " + at + "/measure: '" + rule.measure + "' is not a measure of " + rule.analysis);
    if (rule.scope != "original" && rule.scope != "normalised" && rule.scope != "combined")
        throw ReportError(file + ": " + at + "/scope: '" + rule.scope + "' is none of original, normalised, combined");
    auto labels = [&](const Json& list, const std::string& where) {
        std::vector<std::string> out;
        if (!list.is_array() || list.empty()) throw ReportError(file + ": " + where + ": expected a non-empty array of labels");
        for (std::size_t i = 0; i < list.size(); ++i) {
            if (!list[i].is_string()) throw ReportError(file + ": " + where + "/" + std::to_string(i) + ": expected a label");
            out.push_back(list[i].get<std::string>());
        }
        return out;
    };
    if (rule.kind == "top") {
        rule.labels = labels(member(r, "labels", at, file), at + "/labels");
        const Json& w = member(r, "within", at, file);
        if (!w.is_number_integer() || w.get<int>() < 1) throw ReportError(file + ": " + at + "/within: expected a positive integer");
        rule.within = w.get<int>();
    } else if (rule.kind == "order") {
        rule.pairs.emplace_back(text_of(r, "better", at, file), text_of(r, "worse", at, file));
    } else if (rule.kind == "all_order") {
        const Json& ps = member(r, "pairs", at, file);
        if (!ps.is_array() || ps.empty()) throw ReportError(file + ": " + at + "/pairs: expected a non-empty array of [better, worse]");
        for (std::size_t i = 0; i < ps.size(); ++i) {
            const auto pair = labels(ps[i], at + "/pairs/" + std::to_string(i));
            if (pair.size() != 2) throw ReportError(file + ": " + at + "/pairs/" + std::to_string(i) + ": expected [better, worse]");
            rule.pairs.emplace_back(pair[0], pair[1]);
        }
    } else {
        throw ReportError(file + ": " + at + "/kind: '" + rule.kind + "' is none of top, order, all_order");
    }
    return rule;
}

// The stage's job parameters a node ran with: every distinct stored
// parameter object of its jobs (key parameters: a convention at its default
// is absent).
std::vector<Json> node_params(const NodeJobs& jobs) {
    std::vector<Json> out;
    for (const std::string& text : jobs.params) {
        try {
            out.push_back(Json::parse(text));
        } catch (const Json::exception&) {
        }
    }
    return out;
}

std::string set_name(const ConventionSet& s) {
    std::string out = s.experiment + "/" + s.node;
    if (s.analysis == "detectability")
        out += s.theta == 0 ? std::string(" any mass") : s.theta == kMap8Theta ? std::string(" 8-bit map > 0") : " theta " + fixed(s.theta, 3);
    if (s.analysis == "discriminability" && s.bins) out += " at " + std::to_string(s.bins) + " bins";
    return out;
}

std::string value_text(const RankedConfig& r, int digits) {
    return fixed(r.value, digits) + " [" + fixed(r.lo, digits) + ", " + fixed(r.hi, digits) + "]";
}

std::string place(const RankedConfig& r) { return r.label + " #" + std::to_string(r.rank); }

// Judges one claim on one ranking set.
ClaimCheck judge(const Claim& c, const ConventionSet& s, const std::vector<RankedConfig>& all) {
    ClaimCheck out{&c, &s, Verdict::NotChecked, ""};
    const auto rows = ranking(all, c.rule.analysis, s.node, c.rule.measure, c.rule.scope, c.rule.subset, s.theta, s.bins);
    if (rows.empty()) {
        out.numbers = "no " + c.rule.measure + " ranking" + (c.rule.subset.empty() ? "" : " for " + c.rule.subset) + " (" + c.rule.scope + ")";
        return out;
    }
    const int digits = c.rule.measure == "time" ? 1 : 3;
    std::vector<std::string> missing;
    auto find = [&](const std::string& label) {
        const RankedConfig* r = row_of(rows, label);
        if (!r) missing.push_back(label);
        return r;
    };
    std::string text;
    if (c.rule.kind == "top") {
        bool all_in = true, all_tied = true;
        for (const std::string& label : c.rule.labels) {
            const RankedConfig* r = find(label);
            if (!r) continue;
            const bool in = r->rank <= c.rule.within;
            all_in = all_in && in;
            all_tied = all_tied && (in || r->tied);
            text += (text.empty() ? "" : "; ") + place(*r) + " " + value_text(*r, digits) + (in ? "" : r->tied ? " (tied with the best)" : " (not tied)");
        }
        out.verdict = all_in ? Verdict::Holds : all_tied ? Verdict::Consistent : Verdict::Contradicted;
        const auto best = std::min_element(rows.begin(), rows.end(), [](const RankedConfig* a, const RankedConfig* b) { return a->rank < b->rank; });
        text += "; best " + (*best)->label + " " + fixed((*best)->value, digits) + " of " + std::to_string(rows.size());
        if (c.has_score) text += "; the study's best score " + fixed(c.score, 6);
    } else {
        int holds = 0, consistent = 0, contradicted = 0;
        for (const auto& [better, worse] : c.rule.pairs) {
            const RankedConfig* b = find(better);
            const RankedConfig* w = find(worse);
            if (!b || !w) continue;
            const bool wins = b->lower_is_better ? b->value < w->value : b->value > w->value;
            const bool overlap = !(b->hi < w->lo || w->hi < b->lo);
            (wins ? holds : overlap ? consistent : contradicted) += 1;
            if (c.rule.pairs.size() == 1 || !wins)
                text += (text.empty() ? "" : "; ") + better + " " + value_text(*b, digits) + (wins ? " beats " : overlap ? " overlaps " : " loses to ") +
                        worse + " " + value_text(*w, digits);
        }
        if (c.rule.pairs.size() > 1)
            text = std::to_string(holds) + " of " + std::to_string(c.rule.pairs.size()) + " pairs hold" +
                   (consistent ? ", " + std::to_string(consistent) + " overlap" : "") + (contradicted ? ", " + std::to_string(contradicted) + " reversed" : "") +
                   (text.empty() ? "" : ": " + text);
        out.verdict = contradicted ? Verdict::Contradicted : consistent ? Verdict::Consistent : Verdict::Holds;
    }
    if (!missing.empty()) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        out.verdict = Verdict::NotChecked;
        text = "not in the ranking: " + list + (text.empty() || text.rfind("; ", 0) == 0 ? text : "; " + text);
    }
    out.numbers = text;
    return out;
}

}  // namespace

const char* verdict_text(Verdict v) {
    switch (v) {
        case Verdict::Holds: return "holds";
        case Verdict::Consistent: return "consistent";
        case Verdict::Contradicted: return "contradicted";
        case Verdict::NotChecked: return "not checked";
    }
    return "?";
}

std::vector<Claim> parse_claims(const std::string& text, const std::string& file) {
    Json doc;
    try {
        doc = Json::parse(text);
    } catch (const Json::parse_error& e) {
        throw ReportError(file + ": not valid JSON: " + e.what());
    }
    const Json& list = member(doc, "claims", "", file);
    if (!list.is_array() || list.empty()) throw ReportError(file + ": /claims: expected a non-empty array of claims");
    std::vector<Claim> out;
    std::set<std::string> ids;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string at = "/claims/" + std::to_string(i);
        const Json& j = list[i];
        Claim c;
        c.id = text_of(j, "id", at, file);
        if (!ids.insert(c.id).second) throw ReportError(file + ": " + at + "/id: '" + c.id + "' is given twice");
        c.where = text_of(j, "where", at, file);
        c.words = text_of(j, "words", at, file);
        c.dataset = text_of(j, "dataset", at, file);
        if (c.dataset != "synthetic" && c.dataset != "real" && c.dataset != "search")
            throw ReportError(file + ": " + at + "/dataset: '" + c.dataset + "' is none of synthetic, real, search");
        if (j.contains("note")) c.note = text_of(j, "note", at, file);
        if (j.contains("score")) {
            if (!j["score"].is_number()) throw ReportError(file + ": " + at + "/score: expected a number");
            c.score = j["score"].get<double>();
            c.has_score = true;
        }
        c.rule = parse_rule(member(j, "rule", at, file), at + "/rule", file);
        out.push_back(std::move(c));
    }
    return out;
}

std::vector<Claim> load_claims(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ReportError(path + ": cannot read the claims file");
    std::ostringstream s;
    s << in.rdbuf();
    return parse_claims(s.str(), path);
}

ClaimsResult check_claims(db::Database& d, const std::vector<Claim>& claims, const std::vector<ConventionParam>& conventions,
                          const std::string& experiment, const std::vector<RankedConfig>* known, SharedReads* reads) {
    ClaimsResult r;
    std::map<std::string, std::vector<RankedConfig>> rankings;
    for (auto& [name, mine] : base_convention_sets(d, conventions, experiment, reads)) {
        auto& all = rankings[name];
        all = known && !experiment.empty() ? *known : confidence_of(d, name);
        // The study's claims are about the colour wheel's twelve groups: an
        // experiment on classes of its own (recommend on a user's objects) has none to check.
        if (std::any_of(all.begin(), all.end(), [](const RankedConfig& row) {
                return row.analysis == "detectability" && !row.subset.empty() && wheel_position(row.subset) == kGroupCount;
            }))
            continue;
        // And about the study's 21 spaces: rankings among more (the spaces beyond
        // the study, the learned ones: beyond.md) are not the study's rankings.
        // Such an experiment's study spaces are the jobs of paper-synthetic or
        // paper-real, cached: judge the claims there.
        if (std::any_of(all.begin(), all.end(), [](const RankedConfig& row) {
                if (row.space == "none") return false;  // the search's no-colour baseline
                const auto s = find_space(row.space);
                return !s || !is_study_space(*s);
            })) {
            r.beyond_the_study.push_back(name);
            continue;
        }
        for (const ConventionSet& base : mine) {
            std::set<std::pair<double, std::int64_t>> seen;
            for (const RankedConfig& row : all)
                if (row.node == base.node && row.analysis == base.analysis && seen.insert({row.theta, row.bins}).second) {
                    ConventionSet s = base;
                    s.theta = row.theta;
                    s.bins = row.bins;
                    r.sets.push_back(s);
                }
        }
    }
    for (const ConventionSet& s : r.sets)
        for (const Claim& c : claims)
            if (c.dataset == s.dataset && c.rule.analysis == s.analysis) r.checks.push_back(judge(c, s, rankings[s.experiment]));
    return r;
}

std::vector<std::pair<std::string, std::vector<ConventionSet>>> base_convention_sets(db::Database& d, const std::vector<ConventionParam>& conventions,
                                                                                     const std::string& experiment, SharedReads* reads) {
    std::vector<std::pair<std::string, std::vector<ConventionSet>>> out;
    std::vector<std::tuple<std::int64_t, std::string, std::string>> experiments;
    {
        db::Statement st(d, "SELECT id, name, manifest FROM experiments ORDER BY name");
        while (st.step())
            if (experiment.empty() || st.column_text(1) == experiment) experiments.emplace_back(st.column_int(0), st.column_text(1), st.column_text(2));
    }
    if (!experiment.empty() && experiments.empty()) throw ReportError("no experiment '" + experiment + "' in the database");
    static const std::map<std::string, std::string> kAnalysis = {{"backproject", "detectability"}, {"cluster", "discriminability"}, {"search", "search"}};
    for (const auto& [id, name, manifest_text] : experiments) {
        // The first input of each node as the manifest names it, ${vars} substituted.
        std::map<std::string, std::string> first_input;
        try {
            const Json m = Json::parse(manifest_text);
            std::map<std::string, std::string> vars;
            if (m.contains("vars") && m["vars"].is_object())
                for (const auto& [k, v] : m["vars"].items())
                    if (v.is_string()) vars["${" + k + "}"] = v.get<std::string>();
            if (m.contains("nodes") && m["nodes"].is_object())
                for (const auto& [n, spec] : m["nodes"].items())
                    if (spec.is_object() && spec.contains("inputs") && spec["inputs"].is_array() && !spec["inputs"].empty() && spec["inputs"][0].is_string()) {
                        std::string in = spec["inputs"][0].get<std::string>();
                        for (const auto& [k, v] : vars)
                            for (std::size_t at = in.find(k); at != std::string::npos; at = in.find(k, at + v.size())) in.replace(at, k.size(), v);
                        first_input[n] = in;
                    }
        } catch (const Json::exception&) {
        }
        // The graph as the jobs ran it: each node's stage, and (where the manifest does not
        // say) the node of one of its jobs' first input.
        std::optional<SharedReads> own;
        SharedReads& shared = reads && reads->experiment() == name ? *reads : own.emplace(d, name);
        std::map<std::string, std::pair<std::string, std::string>> nodes;  // node -> (stage, a job key)
        std::map<std::string, const NodeJobs*> jobs_of;
        for (const NodeJobs& j : shared.node_jobs()) nodes[j.node] = {j.stage, j.first_key}, jobs_of[j.node] = &j;
        db::Statement input_of(d, "SELECT inputs FROM jobs WHERE key = ?");
        auto upstream = [&](const std::string& key) -> std::string {
            input_of.bind(1, key);
            std::string first;
            if (input_of.step()) {
                try {
                    const Json in = Json::parse(input_of.column_text(0));
                    if (in.is_array() && !in.empty() && in[0].is_string()) first = in[0].get<std::string>();
                } catch (const Json::exception&) {
                }
            }
            input_of.reset();
            if (first.empty()) return "";
            // Its node (the first by name), from the membership read in key order.
            const Members::Row* m = shared.members().find(first);
            return m ? shared.members().nodes[static_cast<std::size_t>(m->node)] : std::string();
        };
        std::vector<ConventionSet> mine;
        for (const auto& [node, stage_key] : nodes) {
            const auto a = kAnalysis.find(stage_key.first);
            if (a == kAnalysis.end()) continue;
            ConventionSet s;
            s.experiment = name;
            s.node = node;
            s.analysis = a->second;
            // The chain upstream through first inputs: its stages, the dataset at its source.
            std::map<std::string, std::string> chain;  // stage -> node
            std::string at = node;
            for (int step = 0; step < 64 && nodes.count(at); ++step) {
                const auto& [st, key] = nodes.at(at);
                chain.emplace(st, at);
                if (st == "render") s.dataset = "synthetic";
                if (st == "photo") s.dataset = "real";
                if (st == "search") s.dataset = "search";
                // Jobs are shared between nodes (equal keys), so a job's input names its node only when no other has it.
                const auto named = first_input.find(at);
                at = named != first_input.end() && nodes.count(named->second) ? named->second : upstream(key);
            }
            bool study = true, any = false;
            std::map<std::string, std::vector<Json>> params;
            for (const ConventionParam& p : conventions) {
                const auto c = chain.find(p.stage);
                if (c == chain.end()) continue;
                auto& ps = params[c->second];
                if (ps.empty()) ps = node_params(*jobs_of.at(c->second));
                // A convention is a node's (manifests do not sweep one); its jobs store it unless
                // it is at its default or does nothing for them.
                std::set<std::string> values;
                for (const Json& j : ps)
                    if (j.contains(p.name) && j[p.name].is_string()) values.insert(j[p.name].get<std::string>());
                    else if (!p.applies || p.applies(j)) values.insert(p.default_value);
                if (values.empty()) values.insert(p.default_value);
                std::string v;
                for (const auto& x : values) v += (v.empty() ? "" : "|") + x;
                s.conventions += (s.conventions.empty() ? "" : ", ") + p.name + " " + v;
                study = study && v == p.study_value;
                any = true;
            }
            s.study = any && study;
            mine.push_back(s);
        }
        if (!mine.empty()) out.emplace_back(name, std::move(mine));
    }
    return out;
}

void print_claims(const ClaimsResult& r, const std::vector<Claim>& claims, const std::string& source, std::ostream& out) {
    out << "The study's claims (" << source << ": " << claims.size() << " claims), judged on the rankings with their intervals\n"
        << "holds: true of the point estimates; consistent: not, but the configurations named outside the claimed places are tied with the best\n"
        << "(an order: the two intervals overlap); contradicted: neither; not checked: the ranking lacks a configuration the claim names\n\n";
    for (const std::string& e : r.beyond_the_study)
        out << "Not judged: experiment " << e << " ranks spaces beyond the study's 21 (docs/beyond.md); its study spaces are paper-synthetic's or "
               "paper-real's jobs: submit those into the same database to judge the claims.\n";
    if (!r.beyond_the_study.empty()) out << '\n';
    if (r.sets.empty()) {
        out << "No detectability, discriminability or search results on the study's datasets (renders, photos, the office search) in this database.\n";
        return;
    }
    out << "Convention sets\n";
    std::vector<std::vector<std::string>> table = {{"set", "conventions", "claims", "holds", "consistent", "contradicted", "not checked"}};
    for (const ConventionSet& s : r.sets) {
        int n[4] = {0, 0, 0, 0};
        for (const ClaimCheck& c : r.checks)
            if (c.set == &s) ++n[static_cast<int>(c.verdict)];
        table.push_back({set_name(s) + " (" + s.dataset + ")", (s.conventions.empty() ? "-" : s.conventions) + (s.study ? " [study]" : ""),
                         std::to_string(n[0] + n[1] + n[2] + n[3]), std::to_string(n[0]), std::to_string(n[1]), std::to_string(n[2]), std::to_string(n[3])});
    }
    print_columns(table, out);
    // At a glance: a letter per claim and set (H holds, c consistent, X contradicted, - not checked).
    out << "\nBy claim (H holds, c consistent, X contradicted, - not checked; sets in the order above";
    std::vector<std::vector<std::string>> matrix;
    for (const Claim& c : claims) {
        std::vector<std::string> row = {c.id};
        std::string letters;
        for (const ConventionSet& s : r.sets) {
            const auto k = std::find_if(r.checks.begin(), r.checks.end(), [&](const ClaimCheck& x) { return x.claim == &c && x.set == &s; });
            if (k == r.checks.end()) continue;
            letters += k->verdict == Verdict::Holds ? 'H' : k->verdict == Verdict::Consistent ? 'c' : k->verdict == Verdict::Contradicted ? 'X' : '-';
        }
        if (letters.empty()) continue;
        row.push_back(letters);
        matrix.push_back(std::move(row));
    }
    out << ", of each claim's dataset and analysis)\n";
    print_columns(matrix, out);
    for (const Claim& c : claims) {
        bool header = false;
        for (const ClaimCheck& k : r.checks) {
            if (k.claim != &c) continue;
            if (!header) {
                out << "\n" << c.id << " (" << c.where << ")\n  \"" << c.words << "\"\n";
                header = true;
            }
            out << "  " << verdict_text(k.verdict) << std::string(13 - std::string(verdict_text(k.verdict)).size(), ' ') << set_name(*k.set) << ": " << k.numbers
                << "\n";
        }
    }
}

std::vector<MagnitudeSet> table_magnitudes(db::Database& d, const std::vector<Claim>& claims, const std::vector<ConventionParam>& conventions,
                                           const std::string& experiment, SharedReads* reads) {
    std::vector<MagnitudeSet> out;
    if (!has_view(d, "backproject_counts_by_experiment")) return out;
    std::map<std::pair<std::string, std::string>, std::vector<DetectionCell>> cells_of;  // (experiment, node) -> its cells
    for (auto& [name, sets] : base_convention_sets(d, conventions, experiment, reads))
        for (const ConventionSet& base : sets) {
            if (base.analysis != "detectability" || (base.dataset != "synthetic" && base.dataset != "real")) continue;
            std::vector<const Claim*> cells;
            for (const Claim& c : claims)
                if (c.has_score && c.dataset == base.dataset && c.rule.analysis == "detectability" && !c.rule.subset.empty()) cells.push_back(&c);
            if (cells.empty()) continue;
            // Per (theta, colour, space, normalised): each rule's recall, precision and F, averaged over bin counts.
            struct Acc {
                double sum[3][3] = {};  // [rule][measure: recall, precision, F]
                int n[3][3] = {};
            };
            std::map<std::tuple<double, std::string, std::string>, Acc> acc;  // (theta, colour, label)
            // Read once a node (convention sets of one node share its cells).
            auto read = cells_of.find({name, base.node});
            if (read == cells_of.end()) {
                std::vector<DetectionCell> of_node;
                if (reads && reads->experiment() == name)
                    std::copy_if(reads->detection_cells().begin(), reads->detection_cells().end(), std::back_inserter(of_node),
                                 [&](const DetectionCell& cell) { return cell.node == base.node; });
                else
                    of_node = read_detection_cells(d, name, base.node);
                read = cells_of.emplace(std::pair{name, base.node}, std::move(of_node)).first;
            }
            for (const DetectionCell& cell : read->second) {
                const auto space = find_space(cell.space);
                if (!space || !is_study_space(*space)) continue;  // the study's magnitudes are among its own spaces
                Acc& a = acc[{cell.theta, cell.colour, space_label(cell.space, cell.normalised)}];
                const auto tp = static_cast<double>(cell.tp), fp = static_cast<double>(cell.fp), fn = static_cast<double>(cell.fn);
                const double nan = std::numeric_limits<double>::quiet_NaN();
                // micro: of the summed counts; macro: the images' own scores
                // averaged (undefined ones left out); macro0: undefined as 0.
                const double v[3][3] = {
                    {tp + fn > 0 ? tp / (tp + fn) : nan, tp + fp > 0 ? tp / (tp + fp) : 0.0, 2 * tp + fp + fn > 0 ? 2 * tp / (2 * tp + fp + fn) : 0.0},
                    {cell.recall.get(), cell.precision.get(), cell.f.get()},
                    {cell.recall.get(), cell.precision0.get(), cell.f0.get()}};
                for (int r = 0; r < 3; ++r)
                    for (int m = 0; m < 3; ++m)
                        if (v[r][m] == v[r][m]) a.sum[r][m] += v[r][m], ++a.n[r][m];
            }
            std::set<double> thetas;
            for (const auto& [k, _] : acc) thetas.insert(std::get<0>(k));
            for (double theta : thetas) {
                MagnitudeSet ms{base, {}};
                ms.set.theta = theta;
                for (const Claim* c : cells) {
                    const int m = c->rule.measure == "recall" ? 0 : c->rule.measure == "precision" ? 1 : 2;
                    Magnitude g{c->rule.subset, c->rule.measure, c->score, {-1, -1, -1}, {}};
                    for (const auto& [k, a] : acc) {
                        if (std::get<0>(k) != theta || std::get<1>(k) != c->rule.subset) continue;
                        for (int r = 0; r < 3; ++r) {
                            if (!a.n[r][m]) continue;
                            const double v = a.sum[r][m] / a.n[r][m];
                            if (v > g.best[r] || (v == g.best[r] && std::get<2>(k) < g.label[r])) g.best[r] = v, g.label[r] = std::get<2>(k);
                        }
                    }
                    if (g.best[0] >= 0) ms.cells.push_back(g);
                }
                if (!ms.cells.empty()) out.push_back(std::move(ms));
            }
        }
    return out;
}

namespace {

// Per averaging rule: the cells with a value, the sum of |ours - study| over them, and those within 0.05.
struct MagnitudeSummary {
    int defined[3] = {0, 0, 0}, within[3] = {0, 0, 0};
    double err[3] = {0, 0, 0};
    double mean(int r) const { return err[r] / std::max(1, defined[r]); }
};

MagnitudeSummary summarise(const MagnitudeSet& s) {
    MagnitudeSummary m;
    for (const Magnitude& g : s.cells)
        for (int r = 0; r < 3; ++r)
            if (g.best[r] >= 0) {
                const double e = std::abs(g.best[r] - g.study);
                ++m.defined[r], m.err[r] += e, m.within[r] += e <= 0.05;
            }
    return m;
}

}  // namespace

void print_magnitudes(const std::vector<MagnitudeSet>& sets, std::ostream& out) {
    out << "Tables 2 and 3's magnitudes: the study's best score of each colour and measure against ours, the best over configurations\n"
        << "(original and normalised together), under three averaging rules: micro (counts pooled over images), macro (the mean of each\n"
        << "image's score, undefined ones left out), macro0 (undefined precision and F counted as 0); each then averaged over the bin counts\n";
    if (sets.empty()) {
        out << "\nNo detectability results on the study's datasets in this database.\n";
        return;
    }
    for (const MagnitudeSet& s : sets) {
        out << "\n" << set_name(s.set) << " (" << s.set.dataset << "; " << s.set.conventions << (s.set.study ? " [study]" : "") << ")\n";
        std::vector<std::vector<std::string>> t = {{"colour", "measure", "study", "micro", "", "macro", "", "macro0", ""}};
        for (const Magnitude& g : s.cells) {
            std::vector<std::string> row = {g.colour, g.measure, fixed(g.study, 3)};
            for (int r = 0; r < 3; ++r) {
                row.push_back(g.best[r] < 0 ? "-" : fixed(g.best[r], 3));
                row.push_back(g.label[r]);
            }
            t.push_back(std::move(row));
        }
        print_columns(t, out);
        const MagnitudeSummary m = summarise(s);
        out << "  mean |ours - study| over the cells with a value: ";
        for (int r = 0; r < 3; ++r)
            out << (r ? ", " : "") << kAveragings[r] << " " << fixed(m.mean(r), 3) << " (" << m.defined[r] << " cells, " << m.within[r] << " within 0.05)";
        out << "\n";
    }
}

namespace {

constexpr const char* kBuiltInClaims = "experiments/claims/study-claims.json";

// The claims a section judges: the file of --claims, or the study's, built in.
std::vector<Claim> claims_of(const ReportArgs& a) { return a.claims.empty() ? parse_claims(kStudyClaims, kBuiltInClaims) : load_claims(a.claims); }

}  // namespace

Section magnitudes_section(std::vector<ConventionParam> conventions) {
    Section s;
    s.name = "magnitudes";
    s.stage = "backproject";
    s.doc = "the study's best scores of Tables 2 and 3 against ours under three averaging rules (micro, macro, macro0), per convention set";
    s.text = [conventions](db::Database& d, const ReportArgs& a, std::ostream& out) {
        const std::vector<Claim> claims = claims_of(a);
        print_magnitudes(table_magnitudes(d, claims, conventions, a.experiment), out);
    };
    s.html = [conventions](HtmlContext& c) {
        const std::vector<Claim> claims = parse_claims(kStudyClaims, kBuiltInClaims);
        const std::vector<MagnitudeSet> sets = table_magnitudes(c.store.db(), claims, conventions, c.experiment.name, &c.reads);
        if (sets.empty()) return false;
        std::ostream& o = c.out;
        o << "<h3 id=\"" << h(slug(c.experiment.name)) << "-magnitudes\">Tables 2 and 3's magnitudes</h3>\n<p>The study's best score of each colour "
             "and measure against ours (the best over configurations), under three averaging rules: micro (counts pooled over images), macro (the "
             "mean of each image's score, undefined left out), macro0 (undefined precision and F counted as 0); each averaged over the bin counts.</p>\n";
        for (const MagnitudeSet& ms : sets) {
            o << "<table class=\"grid\"><caption>" << h(set_name(ms.set)) << " (" << h(ms.set.conventions) << ")</caption><tr><th>colour</th><th>measure</th>"
              << "<th>study</th><th>micro</th><th>macro</th><th>macro0</th></tr>\n";
            for (const Magnitude& g : ms.cells) {
                o << "<tr><td>" << swatch(g.colour) << h(colour_name(g.colour)) << "</td><td>" << h(g.measure) << "</td><td>" << fixed(g.study, 3) << "</td>";
                for (int r = 0; r < 3; ++r) o << "<td>" << (g.best[r] < 0 ? "-" : fixed(g.best[r], 3) + " <small>" + h(g.label[r]) + "</small>") << "</td>";
                o << "</tr>\n";
            }
            o << "<tr class=\"total\"><td colspan=\"3\">mean |ours - study| (cells within 0.05)</td>";
            const MagnitudeSummary m = summarise(ms);
            for (int r = 0; r < 3; ++r) o << "<td>" << fixed(m.mean(r), 3) << " (" << m.within[r] << " of " << m.defined[r] << ")</td>";
            o << "</tr>\n</table>\n";
        }
        return true;
    };
    return s;
}

Section claims_section(std::vector<ConventionParam> conventions) {
    Section s;
    s.name = "claims";
    s.stage = "backproject";
    s.doc = "each of the study's claims (experiments/claims/study-claims.json, or --claims FILE) under each convention set: holds, consistent or contradicted";
    s.text = [conventions](db::Database& d, const ReportArgs& a, std::ostream& out) {
        const std::vector<Claim> claims = claims_of(a);
        const ClaimsResult r = check_claims(d, claims, conventions, a.experiment);
        print_claims(r, claims, a.claims.empty() ? std::string(kBuiltInClaims) + ", built in" : a.claims, out);
    };
    s.html = [conventions](HtmlContext& c) {
        const std::vector<Claim> claims = parse_claims(kStudyClaims, kBuiltInClaims);
        const ClaimsResult r = check_claims(c.store.db(), claims, conventions, c.experiment.name, &c.confidence, &c.reads);
        if (r.sets.empty()) return false;
        std::ostream& o = c.out;
        o << "<h3 id=\"" << h(slug(c.experiment.name)) << "-claims\">The study's claims</h3>\n<p>Each ranking statement of the study's sections IV-V and each "
             "top-3 cell of its Tables 2-4 (experiments/claims/study-claims.json) judged on this experiment's rankings: <b>holds</b> (true of the point "
             "estimates), <b>consistent</b> (not, but what it names outside the claimed places is tied with the best; an order: the intervals overlap), "
             "<b>contradicted</b>, or not checked (a configuration it names is not in the ranking).</p>\n<ul>\n";
        std::vector<std::array<int, 4>> counts(r.sets.size(), {0, 0, 0, 0});
        for (const ClaimCheck& k : r.checks) ++counts[static_cast<std::size_t>(k.set - r.sets.data())][static_cast<std::size_t>(k.verdict)];
        for (std::size_t i = 0; i < r.sets.size(); ++i) {
            const auto& n = counts[i];
            o << "<li><code>" << h(set_name(r.sets[i])) << "</code> (" << h(r.sets[i].conventions) << (r.sets[i].study ? ", the study's" : "") << "): "
              << n[0] << " hold, " << n[1] << " consistent, " << n[2] << " contradicted, " << n[3] << " not checked</li>\n";
            if (i == 0) c.glance.push_back("Study's claims on <code>" + h(set_name(r.sets[i])) + "</code>: " + std::to_string(n[0]) + " hold, " +
                                           std::to_string(n[1]) + " consistent, " + std::to_string(n[2]) + " contradicted");
        }
        o << "</ul>\n<table class=\"grid claims\"><tr><th>claim</th><th>the study's words</th>";
        for (const ConventionSet& set : r.sets) o << "<th>" << h(set_name(set)) << "</th>";
        o << "</tr>\n";
        for (const Claim& cl : claims) {
            std::vector<const ClaimCheck*> row(r.sets.size(), nullptr);
            bool any = false;
            for (const ClaimCheck& k : r.checks)
                if (k.claim == &cl) row[static_cast<std::size_t>(k.set - r.sets.data())] = &k, any = true;
            if (!any) continue;
            o << "<tr><td><code>" << h(cl.id) << "</code><br><small>" << h(cl.where) << "</small></td><td><small>" << h(cl.words) << "</small></td>";
            for (const ClaimCheck* k : row) {
                if (!k) {
                    o << "<td></td>";
                    continue;
                }
                o << "<td class=\"" << (k->verdict == Verdict::NotChecked ? "unchecked" : verdict_text(k->verdict)) << "\"><b>" << verdict_text(k->verdict) << "</b><br><small>" << h(k->numbers)
                  << "</small></td>";
            }
            o << "</tr>\n";
        }
        o << "</table>\n";
        return true;
    };
    return s;
}

}  // namespace chromasweep::report
