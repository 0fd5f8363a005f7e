#include "pipeline/report/confidence.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <initializer_list>
#include <functional>
#include <map>
#include <ostream>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <unordered_map>

#include <nlohmann/json.hpp>
#include <sqlite3.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "pipeline/report/common.hpp"
#include "pipeline/report/shared_reads.hpp"
#include "stages/stats/bootstrap.hpp"
#include "stages/stats/rank_tests.hpp"

namespace chromasweep::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMinResamples = 100, kMaxResamples = 20000;


// Ids in first-seen order, renumbered by sorted key once everything is read,
// so nothing depends on the order rows come from the database.
template <class Key>
struct Interner {
    std::map<Key, int> ids;
    std::vector<const Key*> keys;
    int operator()(const Key& k) {
        auto [it, fresh] = ids.try_emplace(k, static_cast<int>(keys.size()));
        if (fresh) keys.push_back(&it->first);
        return it->second;
    }
    int size() const { return static_cast<int>(keys.size()); }
    // first-seen id -> sorted position
    std::vector<int> sorted() const {
        std::vector<int> out(keys.size());
        int pos = 0;
        for (const auto& [k, id] : ids) out[static_cast<std::size_t>(id)] = pos++;
        return out;
    }
    std::vector<Key> sorted_keys() const {
        std::vector<Key> out;
        for (const auto& kv : ids) out.push_back(kv.first);
        return out;
    }
};

using ConfigKey = std::pair<std::string, bool>;  // space, normalised
using Slot = std::pair<std::int64_t, std::string>;

// One result row: its unit, configuration, group (what the unit must have
// for each configuration: a bin count, a target; 0 if one), slot (the
// components' place within the configuration), and its components: up to
// three counts (a detection's TP, FP, FN) and a value (its AP, a
// silhouette, a time; NaN: undefined). 32 bytes: the paper sweep's 9.6 M
// detections were 56 a row, 0.54 GB, most of the peak memory of a submit.
struct Record {
    std::int32_t unit, config;
    std::uint16_t group, slot;
    std::uint32_t count[3];
    double value;
};
static_assert(sizeof(Record) == 32);

// A slot's components in the table: the counts, if the block has them
// (kCountedWidth), then the sum of the defined values and their number.
constexpr int kValueWidth = 2, kCountedWidth = 5;

// The rows of one ranking block (node and theta or bins), as read.
struct Collected {
    Interner<std::string> units;
    Interner<ConfigKey> configs;
    Interner<std::int64_t> groups;
    Interner<Slot> slots;  // what the components are of: (bins, colour) for detectability, ("", target) for the search
    std::deque<Record> records;  // a deque: no copy of them all as it grows
    std::string unit_name;
    // Ids held in a Record's 16 bits.
    static void check_ids(std::size_t group, std::size_t slot) {
        if (group > 0xffff || slot > 0xffff) throw std::runtime_error("rankings: more than 65536 groups or slots in a block");
    }
    void add(int unit, int config, int group, int slot, double value, std::initializer_list<std::int64_t> counts = {}) {
        check_ids(static_cast<std::size_t>(group), static_cast<std::size_t>(slot));
        Record r{unit, config, static_cast<std::uint16_t>(group), static_cast<std::uint16_t>(slot), {0, 0, 0}, value};
        std::size_t i = 0;
        for (std::int64_t n : counts) {
            if (n < 0 || n > 0xffffffffLL)
                throw std::runtime_error("rankings: a count of " + std::to_string(n) + " is out of range (0 to 2^32 - 1: an image of more than 4 G pixels)");
            r.count[i++] = static_cast<std::uint32_t>(n);
        }
        records.push_back(r);
    }
};

// A statistic of a configuration's components (their sums over the units
// resampled, or one unit's own): NaN where undefined.
struct Statistic {
    std::string measure, subset;
    std::function<double(const double*)> of;
};

// The data of a block ready to resample: units x configurations x width.
struct Table {
    std::vector<ConfigKey> configs;
    int units = 0, width = 0;
    std::vector<double> x;
    std::string unit_name;
    const double* at(int u, int c) const {
        return x.data() + (static_cast<std::size_t>(u) * configs.size() + static_cast<std::size_t>(c)) * static_cast<std::size_t>(width);
    }
};

struct BlockId {
    std::string analysis, node;
    double theta = 0;
    std::int64_t bins = 0;
    bool lower_is_better = false;
    bool scopes = true;  // original / normalised / combined; else combined only
};

// The configurations with results on the most units (a configuration with
// fewer, e.g. some of its jobs failed, is left out of the ranking rather than
// shrinking it), and the units where each of those has every group, in
// sorted order; their components laid out by slot (`slot_width` values each).
Table tabulate(const Collected& c, int slot_width) {
    const std::vector<int> unit_pos = c.units.sorted(), config_pos = c.configs.sorted(), slot_pos = c.slots.sorted();
    const auto U = static_cast<std::size_t>(c.units.size()), C = static_cast<std::size_t>(c.configs.size()),
               G = static_cast<std::size_t>(c.groups.size());
    std::vector<char> seen(U * C * G, 0);
    for (const Record& r : c.records)
        seen[(static_cast<std::size_t>(unit_pos[static_cast<std::size_t>(r.unit)]) * C + static_cast<std::size_t>(config_pos[static_cast<std::size_t>(r.config)])) * G +
             static_cast<std::size_t>(r.group)] = 1;
    auto complete = [&](std::size_t u, std::size_t k) {
        const auto from = seen.begin() + static_cast<std::ptrdiff_t>((u * C + k) * G);
        return std::all_of(from, from + static_cast<std::ptrdiff_t>(G), [](char v) { return v != 0; });
    };
    std::vector<std::size_t> coverage(C, 0);
    for (std::size_t u = 0; u < U; ++u)
        for (std::size_t k = 0; k < C; ++k) coverage[k] += complete(u, k);
    const std::size_t most = C ? *std::max_element(coverage.begin(), coverage.end()) : 0;
    const std::vector<ConfigKey> keys = c.configs.sorted_keys();
    std::vector<int> config_kept(C, -1);  // sorted position -> column in the table
    Table t;
    for (std::size_t k = 0; k < C; ++k)
        if (most > 0 && coverage[k] == most) config_kept[k] = static_cast<int>(t.configs.size()), t.configs.push_back(keys[k]);
    std::vector<int> kept(U, -1);
    int n = 0;
    for (std::size_t u = 0; u < U; ++u) {
        bool all = !t.configs.empty();
        for (std::size_t k = 0; k < C && all; ++k)
            if (config_kept[k] >= 0) all = complete(u, k);
        if (all) kept[u] = n++;
    }
    t.units = n;
    t.width = c.slots.size() * slot_width;
    t.unit_name = c.unit_name;
    t.x.assign(static_cast<std::size_t>(n) * t.configs.size() * static_cast<std::size_t>(t.width), 0.0);
    for (const Record& r : c.records) {
        const int u = kept[static_cast<std::size_t>(unit_pos[static_cast<std::size_t>(r.unit)])];
        const int k = config_kept[static_cast<std::size_t>(config_pos[static_cast<std::size_t>(r.config)])];
        if (u < 0 || k < 0) continue;
        double* cell = const_cast<double*>(t.at(u, k)) + static_cast<std::ptrdiff_t>(slot_pos[static_cast<std::size_t>(r.slot)]) * slot_width;
        if (slot_width == kCountedWidth)
            for (int j = 0; j < 3; ++j) *cell++ += r.count[j];
        if (!std::isnan(r.value)) cell[0] += r.value, cell[1] += 1;
    }
    return t;
}

// What a unit is: the names of its coordinates.
std::string unit_name_of(const nlohmann::json& unit) {
    std::string out;
    for (const auto& [k, v] : unit.items()) out += (out.empty() ? "" : " x ") + k;
    return out.empty() ? std::string("result") : out;  // no coordinates of its own: one unit
}

// The coordinates of a result without the ranking's own: its unit. The rows
// of one job come together, so the last one is remembered.
struct UnitOf {
    explicit UnitOf(std::vector<std::string> d) : drop(std::move(d)) {}
    std::vector<std::string> drop;
    std::string last_coords, last_unit;
    nlohmann::json last_json;
    bool fresh = false;  // whether the last call parsed new coordinates
    const std::string& operator()(std::string_view coords) {
        fresh = !(coords == last_coords && !last_unit.empty());
        if (!fresh) return last_unit;
        nlohmann::json j = nlohmann::json::parse(coords, nullptr, false);
        if (!j.is_object()) j = nlohmann::json::object();
        for (const auto& k : drop) j.erase(k);
        last_coords.assign(coords);
        last_unit = j.dump();
        last_json = std::move(j);
        return last_unit;
    }
};

void rank_block(const BlockId& id, const Table& t, const std::vector<Statistic>& stats, const ConfidenceOptions& o, std::vector<RankedConfig>& result) {
    const int C = static_cast<int>(t.configs.size()), S = static_cast<int>(stats.size()), R = o.resamples, U = t.units;
    if (U == 0 || C == 0) return;
    const std::size_t W = static_cast<std::size_t>(t.width), row = static_cast<std::size_t>(C) * W;
    // Point values: the sums over every unit.
    std::vector<double> total(row, 0.0);
    for (int u = 0; u < U; ++u)
        for (std::size_t k = 0; k < row; ++k) total[k] += t.x[static_cast<std::size_t>(u) * row + k];
    std::vector<double> point(static_cast<std::size_t>(S * C));
    for (int s = 0; s < S; ++s)
        for (int c = 0; c < C; ++c) point[static_cast<std::size_t>(s * C + c)] = stats[static_cast<std::size_t>(s)].of(total.data() + static_cast<std::size_t>(c) * W);
    // The bootstrap distributions: values[(s * C + c) * R + r].
    std::vector<double> values(static_cast<std::size_t>(S) * static_cast<std::size_t>(C) * static_cast<std::size_t>(R));
    const stats::Values finite = stats::values_of(t.x.data(), t.x.size());  // checked once, not once a chunk
    constexpr int kChunk = 128;  // resamples a task: x is read once a chunk (stages/stats/bootstrap.cpp)
    auto chunk = [&](int r0) {
        const int r1 = std::min(R, r0 + kChunk);
        std::vector<double> sums(static_cast<std::size_t>(r1 - r0) * row);
        stats::resampled_sums(U, o.seed, r0, r1, t.x.data(), static_cast<int>(row), sums.data(), finite);
        for (int r = r0; r < r1; ++r)
            for (int s = 0; s < S; ++s)
                for (int c = 0; c < C; ++c)
                    values[(static_cast<std::size_t>(s * C + c)) * static_cast<std::size_t>(R) + static_cast<std::size_t>(r)] =
                        stats[static_cast<std::size_t>(s)].of(sums.data() + static_cast<std::size_t>(r - r0) * row + static_cast<std::size_t>(c) * W);
    };
    {
        tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
        arena.execute([&] { tbb::parallel_for(0, (R + kChunk - 1) / kChunk, [&](int k) { chunk(k * kChunk); }); });
    }
    auto better = [&](double a, double b) { return id.lower_is_better ? a < b : a > b; };
    const std::vector<std::string> scopes = id.scopes ? std::vector<std::string>{"original", "normalised", "combined"} : std::vector<std::string>{"combined"};
    // With one unit there is no spread to resample: no intervals, and no
    // difference can be told from none (every configuration tied, p = 1).
    const bool resampled = U >= 2;
    std::vector<std::vector<RankedConfig>> per_statistic(static_cast<std::size_t>(S));
    auto statistic = [&](int s) {
        std::vector<RankedConfig>& out = per_statistic[static_cast<std::size_t>(s)];
        const Statistic& st = stats[static_cast<std::size_t>(s)];
        struct Paired {
            stats::Interval interval;
            double p = 1;
            stats::Wilcoxon wilcoxon;
        };
        std::map<std::pair<int, int>, Paired> paired_with;  // (configuration, best)
        // Each configuration's interval (the same in every scope).
        std::vector<stats::Interval> interval(static_cast<std::size_t>(C), {kNaN, kNaN});
        if (resampled)
            for (int c = 0; c < C; ++c) {
                const double* vc = values.data() + static_cast<std::size_t>(s * C + c) * static_cast<std::size_t>(R);
                interval[static_cast<std::size_t>(c)] = stats::percentile_interval(std::vector<double>(vc, vc + R), o.level);
            }
        // Each unit's own score, for the signed-rank test.
        std::vector<double> own(static_cast<std::size_t>(C) * static_cast<std::size_t>(U));
        for (int c = 0; c < C; ++c)
            for (int u = 0; u < U; ++u) own[static_cast<std::size_t>(c) * static_cast<std::size_t>(U) + static_cast<std::size_t>(u)] = st.of(t.at(u, c));
        for (const std::string& scope : scopes) {
            std::vector<int> members;  // in name order
            for (int c = 0; c < C; ++c) {
                const bool norm = t.configs[static_cast<std::size_t>(c)].second;
                if (scope == "original" && (norm || t.configs[static_cast<std::size_t>(c)].first == "none")) continue;
                if (scope == "normalised" && !norm) continue;
                if (std::isnan(point[static_cast<std::size_t>(s * C + c)])) continue;
                members.push_back(c);
            }
            if (members.empty()) continue;
            int best = members.front();
            for (int c : members)
                if (better(point[static_cast<std::size_t>(s * C + c)], point[static_cast<std::size_t>(s * C + best)])) best = c;
            const double* vb = values.data() + static_cast<std::size_t>(s * C + best) * static_cast<std::size_t>(R);
            const std::size_t first = out.size();
            std::vector<double> p_boot, p_wil;
            for (int c : members) {
                RankedConfig r;
                r.node = id.node, r.analysis = id.analysis, r.measure = st.measure, r.theta = id.theta, r.bins = id.bins;
                r.scope = scope, r.subset = st.subset;
                r.space = t.configs[static_cast<std::size_t>(c)].first, r.normalised = t.configs[static_cast<std::size_t>(c)].second;
                r.label = space_label(r.space, r.normalised);
                r.value = point[static_cast<std::size_t>(s * C + c)];
                const double* vc = values.data() + static_cast<std::size_t>(s * C + c) * static_cast<std::size_t>(R);
                r.lo = interval[static_cast<std::size_t>(c)].lo, r.hi = interval[static_cast<std::size_t>(c)].hi;
                r.rank = 1;
                for (int other : members) r.rank += better(point[static_cast<std::size_t>(s * C + other)], r.value);
                r.best = space_label(t.configs[static_cast<std::size_t>(best)].first, t.configs[static_cast<std::size_t>(best)].second);
                r.diff = r.value - point[static_cast<std::size_t>(s * C + best)];
                // The paired comparison with the best: the same in every
                // scope with that best, so computed once.
                auto [hit, fresh] = paired_with.try_emplace({c, best});
                Paired& pc = hit->second;
                if (fresh) {
                    std::vector<double> d(static_cast<std::size_t>(R));
                    for (int k = 0; k < R; ++k) d[static_cast<std::size_t>(k)] = vc[k] - vb[k];
                    pc.interval = resampled ? stats::percentile_interval(d, o.level) : stats::Interval{kNaN, kNaN};
                    pc.p = stats::bootstrap_p(d);
                    if (std::isnan(pc.p)) pc.p = 1;
                    std::vector<double> paired;
                    for (int u = 0; u < U; ++u) {
                        const double a = own[static_cast<std::size_t>(c) * static_cast<std::size_t>(U) + static_cast<std::size_t>(u)],
                                     b = own[static_cast<std::size_t>(best) * static_cast<std::size_t>(U) + static_cast<std::size_t>(u)];
                        if (!std::isnan(a) && !std::isnan(b)) paired.push_back(a - b);
                    }
                    pc.wilcoxon = stats::wilcoxon(paired);
                }
                r.diff_lo = pc.interval.lo, r.diff_hi = pc.interval.hi;
                r.wilcoxon = pc.wilcoxon.statistic;
                if (c == best || !resampled) {
                    r.p_bootstrap = r.p_wilcoxon = 1;
                    p_boot.push_back(kNaN), p_wil.push_back(kNaN);  // not a test: out of Holm's count
                } else {
                    r.p_bootstrap = pc.p;
                    r.p_wilcoxon = pc.wilcoxon.p;
                    p_boot.push_back(r.p_bootstrap), p_wil.push_back(r.p_wilcoxon);
                }
                r.units = U;
                r.unit = t.unit_name;
                r.lower_is_better = id.lower_is_better;
                r.resamples = R, r.seed = o.seed, r.level = o.level;
                out.push_back(std::move(r));
            }
            const std::vector<double> hb = stats::holm(p_boot), hw = stats::holm(p_wil);
            for (std::size_t k = 0; k < members.size(); ++k) {
                RankedConfig& r = out[first + k];
                r.p_bootstrap_holm = std::isnan(hb[k]) ? 1.0 : hb[k];
                r.p_wilcoxon_holm = std::isnan(hw[k]) ? 1.0 : hw[k];
                r.tied = members[k] == best || r.p_bootstrap_holm >= 1 - o.level - 1e-12;  // p exactly 0.05 is tied (1 - 0.95 is 0.05000000000000004)
            }
        }
    };
    {
        tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
        arena.execute([&] { tbb::parallel_for(0, S, statistic); });
    }
    for (auto& rows : per_statistic)
        for (auto& r : rows) result.push_back(std::move(r));
}

// ---- detectability ----------------------------------------------------------

enum class Score { Recall, Precision, F, AP };

// A detection slot's components: tp, fp, fn summed over units, and the sum
// and count of the units' defined average precisions.
constexpr int kDetectionWidth = kCountedWidth;

// A measure of (tp, fp, fn, AP sum, AP count) as the views compute it:
// recall undefined without positives; precision and F 0 where undefined
// (nothing detected); AP the mean of the images' defined APs.
double score(Score m, const double* v) {
    const double tp = v[0], fp = v[1], fn = v[2];
    switch (m) {
        case Score::Recall: return tp + fn > 0 ? tp / (tp + fn) : kNaN;
        case Score::Precision: return tp + fp > 0 ? tp / (tp + fp) : 0.0;
        case Score::F: return 2 * tp + fp + fn > 0 ? 2 * tp / (2 * tp + fp + fn) : 0.0;
        case Score::AP: return v[4] > 0 ? v[3] / v[4] : kNaN;
    }
    return kNaN;
}

// The mean of the defined values (SQL's avg); none: NaN.
double mean_defined(double sum, int n) { return n ? sum / n : kNaN; }

// Node -> the node whose rankings its results join (a manifest node's
// "rank_with"), from the experiment's stored manifest. Nodes not named rank as themselves.
std::map<std::string, std::string> ranked_with(db::Database& d, std::int64_t experiment_id) {
    std::map<std::string, std::string> out;
    db::Statement st(d, "SELECT manifest FROM experiments WHERE id = ?");
    st.bind(1, experiment_id);
    if (!st.step()) return out;
    const nlohmann::json m = nlohmann::json::parse(st.column_text(0), nullptr, false);
    if (!m.is_object() || !m.contains("nodes") || !m["nodes"].is_object()) return out;
    for (const auto& [name, node] : m["nodes"].items())
        if (node.is_object() && node.contains("rank_with") && node["rank_with"].is_string()) out[name] = node["rank_with"].get<std::string>();
    return out;
}

// Joined blocks (rank_with): which node each configuration comes from, and
// each node's units, so that a join cannot add two nodes' counts together
// or rank configurations on different units.
struct Sources {
    std::map<int, std::string> node_of_config;
    std::map<std::string, std::set<int>> units_of_node;
};

// That configuration `config` (key) comes from `node`.
void note_source(Sources& src, int config, const std::string& node, const ConfigKey& key) {
    const auto [it, fresh] = src.node_of_config.emplace(config, node);
    if (!fresh && it->second != node)
        throw std::runtime_error("rankings: " + key.first + (key.second ? "'" : "") + " comes from node " + std::min(it->second, node) + " and from node " +
                                 std::max(it->second, node) + ", which rank_with joins: a configuration must come from one node");
}

// What the detection rows of a range of members make: each block's rows
// (node and theta), with the sources of joined ones. Two readers of
// consecutive ranges, the second appended to the first (append), make what
// one reader of both makes: ids are first-seen, and the second's first
// sightings come after the first's.
struct DetectionRows {
    const std::map<std::string, std::string>* joins = nullptr;
    std::map<std::pair<std::string, double>, Collected> blocks;  // (node, theta)
    std::map<std::pair<std::string, double>, Sources> sources;
    // One job's rows come together: its block, unit and configuration are
    // looked up once a job; a row's slot is its (bins, colour).
    Collected* block = nullptr;
    const Members::Row* last_member = nullptr;
    int unit = -1, config = -1;
    std::string node, space;
    double theta = kNaN;

    void row(const Members& members, const db::Statement& st, const Members::Row& member) {
        const std::string_view n = members.nodes[static_cast<std::size_t>(member.node)];
        const double th = st.column_double(1);
        const std::string& u = members.units[static_cast<std::size_t>(member.unit)];
        if (!block || n != node || th != theta || &member != last_member) {
            node.assign(n), theta = th, last_member = &member;
            const auto joined = joins->find(node);
            const std::pair<std::string, double> key{joined == joins->end() ? node : joined->second, theta};
            block = &blocks[key];
            if (block->unit_name.empty()) block->unit_name = unit_name_of(nlohmann::json::parse(u));
            unit = block->units(u);
            space.assign(st.column_view(2));
            const bool normalised = st.column_int(3) != 0;
            config = block->configs({space, normalised});
            if (!joins->empty()) {
                Sources& src = sources[key];
                note_source(src, config, node, {space, normalised});
                src.units_of_node[node].insert(unit);
            }
        }
        const std::int64_t bins = st.column_int(4);
        const double ap = st.is_null(9) ? kNaN : st.column_double(9);
        block->add(unit, config, block->groups(bins), block->slots({bins, std::string(st.column_view(5))}), ap,
                   {count_of(st, 6, "backproject_counts", "tp"), count_of(st, 7, "backproject_counts", "fp"), count_of(st, 8, "backproject_counts", "fn")});
    }

    // Appends what `next`, the reader of the range after this one's, read.
    void append(DetectionRows&& next) {
        for (auto& [key, c] : next.blocks) {
            Collected& to = blocks[key];
            if (to.unit_name.empty()) to.unit_name = c.unit_name;
            auto ids = [](auto& into, const auto& from) {
                std::vector<int> out;
                out.reserve(from.keys.size());
                for (const auto* k : from.keys) out.push_back(into(*k));
                return out;
            };
            const std::vector<int> units = ids(to.units, c.units), configs = ids(to.configs, c.configs), groups = ids(to.groups, c.groups),
                                   slots = ids(to.slots, c.slots);
            Collected::check_ids(std::max<std::size_t>(to.groups.size(), 1) - 1, std::max<std::size_t>(to.slots.size(), 1) - 1);  // the largest ids
            // Moved a record at a time, each block of the deque freed as it empties (the paper sweep's second half is 150 MB).
            while (!c.records.empty()) {
                Record r = c.records.front();
                c.records.pop_front();
                r.unit = units[static_cast<std::size_t>(r.unit)], r.config = configs[static_cast<std::size_t>(r.config)];
                r.group = static_cast<std::uint16_t>(groups[r.group]), r.slot = static_cast<std::uint16_t>(slots[r.slot]);
                to.records.push_back(r);
            }
            c = Collected{};
            if (const auto src = next.sources.find(key); src != next.sources.end()) {
                Sources& into = sources[key];
                for (const auto& [from, node_name] : src->second.node_of_config) {
                    const int id = configs[static_cast<std::size_t>(from)];
                    note_source(into, id, node_name, *to.configs.keys[static_cast<std::size_t>(id)]);
                }
                for (const auto& [node_name, of_node] : src->second.units_of_node)
                    for (int u : of_node) into.units_of_node[node_name].insert(units[static_cast<std::size_t>(u)]);
            }
        }
    }
};

// Where to halve the members for two readers: between two keys (a job in
// two nodes is a member twice, and a reader takes all of a key's rows).
std::size_t split_point(const Members& m) {
    std::size_t at = m.rows.size() / 2;
    while (at > 0 && at < m.rows.size() && m.key(m.rows[at - 1]) == m.key(m.rows[at])) ++at;
    return at;
}

// Whether another connection to d's file reads what d does: a file (not in
// memory, not a URI: an immutable one ignores the log another reads), d in
// no transaction (whose changes only d sees), and d the writer's (its
// holder writes nothing meanwhile, and a run's writer lock keeps others
// out: both connections read the same commit). A reader (the report)
// reads on one thread.
bool separate_reader_sees_all(db::Database& d) {
    return !d.path().empty() && d.path() != ":memory:" && d.path().rfind("file:", 0) != 0 && sqlite3_get_autocommit(d.handle()) != 0 &&
           sqlite3_db_readonly(d.handle(), "main") == 0;
}

// The detection rows of members [from, to), through connection d.
void read_detections(db::Database& d, const Members& members, std::size_t from, std::size_t to, DetectionRows& out) {
    merge_rows(d, members, from, to, "SELECT job_key, theta, space, normalised, bins, colour, tp, fp, fn, ap FROM backproject_counts", "job_key",
               [&](const db::Statement& st, const Members::Row& member) { out.row(members, st, member); });
}

void detectability(db::Database& d, std::int64_t experiment_id, const ConfidenceOptions& o, std::vector<RankedConfig>& out) {
    if (!has_table_or_view(d, "backproject_counts")) return;
    const std::map<std::string, std::string> joins = ranked_with(d, experiment_id);
    // A fold is a photo's placement, not more of the unit; a learned space's input is its configuration.
    UnitOf unit_of({"space", "mode", "normalised", "bins", "theta", "fold", "input"});
    // The memberships in key order beside the rows in theirs (a merge,
    // shared_reads.hpp: SQLite's join looked each of the paper sweep's
    // 0.8 M jobs up in a B-tree).
    std::optional<Members> read = read_members(d, experiment_id, {"", "backproject", [&unit_of](std::string_view coords) { return unit_of(coords); }});
    const Members& members = *read;
    // On two threads, the second half of the keys through a connection of
    // its own (the paper sweep's 9.6 M rows: 5.6 s on one): a file's, in no
    // transaction of d's, which it would not see.
    DetectionRows rows;
    rows.joins = &joins;
    const std::size_t half = split_point(members);
    std::optional<db::Database> d2;
    if (o.threads != 1 && half > 0 && half < members.rows.size() && separate_reader_sees_all(d)) {
        db::OpenOptions ro;
        ro.read_only = true;
        ro.mapped = false;  // its pages would count in the run's resident size
        try {
            d2.emplace(d.path(), ro);
        } catch (const db::DbError&) {
            d2.reset();  // (out of file handles, say): one reader does it all
        }
    }
    if (d2) {
        DetectionRows second;
        second.joins = &joins;
        std::exception_ptr failed_first, failed_second;
        std::thread other([&] {
            try {
                read_detections(*d2, members, half, members.rows.size(), second);
            } catch (...) {
                failed_second = std::current_exception();
            }
        });
        try {
            read_detections(d, members, 0, half, rows);
        } catch (...) {
            failed_first = std::current_exception();
        }
        other.join();
        // The error a single reader would meet first: the first range's.
        if (failed_first) std::rethrow_exception(failed_first);
        if (failed_second) std::rethrow_exception(failed_second);
        rows.append(std::move(second));
    } else {
        read_detections(d, members, 0, members.rows.size(), rows);
    }
    std::map<std::pair<std::string, double>, Collected>& blocks = rows.blocks;
    const std::map<std::pair<std::string, double>, Sources>& sources = rows.sources;
    read.reset();  // before the tables are made
    // A joined node with no unit in common with the others is a mistake (other
    // images, another dataset); partial cover is a failed job's, handled as
    // any: a configuration missing units is left out of its ranking.
    for (const auto& [key, src] : sources)
        for (const auto& [n, units] : src.units_of_node) {
            const auto& [first, first_units] = *src.units_of_node.begin();
            if (n == first) continue;
            if (std::none_of(units.begin(), units.end(), [&](int u) { return first_units.count(u) > 0; }))
                throw std::runtime_error("rankings: nodes " + first + " and " + n + ", which rank_with joins, score no unit in common (" +
                                         std::to_string(first_units.size()) + " and " + std::to_string(units.size()) + " units)");
        }
    for (auto& [key, c] : blocks) {
        // The slots in sorted order: by bins, then colour.
        const std::vector<Slot> slots = c.slots.sorted_keys();
        std::vector<std::string> colours;
        std::vector<std::int64_t> bins;
        std::vector<std::pair<int, int>> where;  // slot -> (bins index, colour index)
        for (const Slot& s : slots) {
            if (std::find(bins.begin(), bins.end(), s.first) == bins.end()) bins.push_back(s.first);
            if (std::find(colours.begin(), colours.end(), s.second) == colours.end()) colours.push_back(s.second);
        }
        std::sort(colours.begin(), colours.end());
        for (const Slot& s : slots) {
            const auto b = std::find(bins.begin(), bins.end(), s.first) - bins.begin();
            const auto g = std::find(colours.begin(), colours.end(), s.second) - colours.begin();
            where.push_back({static_cast<int>(b), static_cast<int>(g)});
        }
        const Table t = tabulate(c, kCountedWidth);
        c = Collected{};  // the rows are in the table now
        // slot of (bins b, colour g): -1 where that pair has no rows
        std::vector<int> slot_of(bins.size() * colours.size(), -1);
        for (std::size_t s = 0; s < where.size(); ++s)
            slot_of[static_cast<std::size_t>(where[s].first) * colours.size() + static_cast<std::size_t>(where[s].second)] = static_cast<int>(s);
        const std::size_t B = bins.size(), G = colours.size();
        // A colour's score: the mean over bin counts (recall: of the defined ones).
        auto colour_score = [slot_of, B, G](Score m, std::size_t g, const double* x) {
            double sum = 0;
            int n = 0;
            for (std::size_t b = 0; b < B; ++b) {
                const int s = slot_of[b * G + g];
                if (s < 0) continue;
                const double v = score(m, x + kDetectionWidth * s);
                if (!std::isnan(v)) sum += v, ++n;
            }
            return mean_defined(sum, n);
        };
        std::vector<Statistic> stats;
        for (auto [m, name] : {std::pair{Score::F, "f_measure"}, std::pair{Score::Recall, "recall"}, std::pair{Score::Precision, "precision"},
                               std::pair{Score::AP, "ap"}}) {
            stats.push_back({name, "", [colour_score, m = m, G](const double* x) {
                                 double sum = 0;
                                 int n = 0;
                                 for (std::size_t g = 0; g < G; ++g) {
                                     const double v = colour_score(m, g, x);
                                     if (!std::isnan(v)) sum += v, ++n;
                                 }
                                 return mean_defined(sum, n);
                             }});
            for (std::size_t g = 0; g < G; ++g) stats.push_back({name, colours[g], [colour_score, m = m, g](const double* x) { return colour_score(m, g, x); }});
        }
        rank_block({"detectability", key.first, key.second, 0, false, true}, t, stats, o, out);
    }
}

// ---- discriminability -------------------------------------------------------

void discriminability(db::Database& d, std::int64_t experiment_id, const ConfidenceOptions& o, std::vector<RankedConfig>& out) {
    if (!has_table(d, "cluster_scores")) return;
    std::map<std::pair<std::string, std::int64_t>, Collected> blocks;  // (node, bins)
    UnitOf unit_of({"space", "mode", "normalised", "bins", "fold"});
    db::Statement st(d, "SELECT ej.node, ej.coords, r.bins, r.space, r.normalised, r.silhouette_em "
                        "FROM experiment_jobs ej JOIN cluster_scores r ON r.job_key = ej.job_key WHERE ej.experiment_id = ?");
    st.bind(1, experiment_id);
    while (st.step()) {
        Collected& c = blocks[{st.column_text(0), st.column_int(2)}];
        const std::string& unit = unit_of(st.column_text(1));
        if (c.unit_name.empty()) c.unit_name = unit_name_of(unit_of.last_json);
        const bool defined = !st.is_null(5);
        c.add(c.units(unit), c.configs({st.column_text(3), st.column_int(4) != 0}), c.groups(0), c.slots({0, ""}), defined ? st.column_double(5) : kNaN);
    }
    for (auto& [key, c] : blocks) {
        const Table t = tabulate(c, kValueWidth);
        c = Collected{};
        // The mean over images of the defined silhouettes.
        std::vector<Statistic> stats{{"silhouette_em", "", [](const double* x) { return x[1] > 0 ? x[0] / x[1] : kNaN; }}};
        rank_block({"discriminability", key.first, 0, key.second, false, true}, t, stats, o, out);
    }
}

// ---- search -----------------------------------------------------------------

void search(db::Database& d, std::int64_t experiment_id, const ConfidenceOptions& o, std::vector<RankedConfig>& out) {
    if (!has_table(d, "search_trials")) return;
    std::map<std::string, Collected> blocks;  // node
    UnitOf unit_of({"space", "normalised", "target"});
    db::Statement st(d, "SELECT ej.node, ej.coords, r.target, r.space, r.normalised, r.time "
                        "FROM experiment_jobs ej JOIN search_trials r ON r.job_key = ej.job_key WHERE ej.experiment_id = ?");
    st.bind(1, experiment_id);
    while (st.step()) {
        Collected& c = blocks[st.column_text(0)];
        const std::string& unit = unit_of(st.column_text(1));
        if (c.unit_name.empty()) c.unit_name = unit_name_of(unit_of.last_json);
        const std::string target = st.column_text(2);
        const int slot = c.slots({0, target});
        // A time is always defined (a NULL one reads as 0, as it always has).
        c.add(c.units(unit), c.configs({st.column_text(3), st.column_int(4) != 0}), c.groups(slot), slot, st.column_double(5));
    }
    for (auto& [node, c] : blocks) {
        std::vector<std::string> names;
        for (const Slot& k : c.slots.sorted_keys()) names.push_back(k.second);
        const Table t = tabulate(c, kValueWidth);
        c = Collected{};
        const std::size_t T = names.size();
        // Each target's mean time; the whole ranking: their mean (each target counts once).
        std::vector<Statistic> stats{{"time", "", [T](const double* x) {
                                          double sum = 0;
                                          int n = 0;
                                          for (std::size_t k = 0; k < T; ++k)
                                              if (x[2 * k + 1] > 0) sum += x[2 * k] / x[2 * k + 1], ++n;
                                          return mean_defined(sum, n);
                                      }}};
        for (std::size_t k = 0; k < T; ++k) stats.push_back({"time", names[k], [k](const double* x) { return x[2 * k + 1] > 0 ? x[2 * k] / x[2 * k + 1] : kNaN; }});
        rank_block({"search", node, 0, 0, true, false}, t, stats, o, out);
    }
}

// The fixed order of rows (the order they are computed in, made explicit).
bool row_order(const RankedConfig& a, const RankedConfig& b) {
    return std::tie(a.node, a.analysis, a.theta, a.bins, a.measure, a.subset, a.scope, a.space, a.normalised) <
           std::tie(b.node, b.analysis, b.theta, b.bins, b.measure, b.subset, b.scope, b.space, b.normalised);
}

std::int64_t experiment_id(db::Database& d, const std::string& experiment) {
    db::Statement st(d, "SELECT id FROM experiments WHERE name = ?");
    st.bind(1, experiment);
    return st.step() ? st.column_int(0) : -1;
}

void check_options(const ConfidenceOptions& o) {
    if (o.resamples < kMinResamples || o.resamples > kMaxResamples)
        throw std::invalid_argument("resamples must be from " + std::to_string(kMinResamples) + " to " + std::to_string(kMaxResamples));
    if (!(o.level >= 0.5 && o.level < 1)) throw std::invalid_argument("the interval level must be in [0.5, 1)");
}

std::int64_t latest_run(db::Database& d, std::int64_t experiment_id) {
    db::Statement st(d, "SELECT coalesce(max(id), 0) FROM runs WHERE experiment_id = ?");
    st.bind(1, experiment_id);
    return st.step() ? st.column_int(0) : 0;
}

// The manifest's rank_with joins as text: rankings made under other joins are stale.
std::string joins_text(db::Database& d, std::int64_t experiment_id) {
    return nlohmann::json(ranked_with(d, experiment_id)).dump();
}

void record_run(db::Database& d, std::int64_t experiment_id) {
    db::Statement st(d, "INSERT INTO meta(key, value) VALUES(?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value");
    st.bind(1, "rankings_run:" + std::to_string(experiment_id)).bind(2, std::to_string(latest_run(d, experiment_id))).run();
    st.reset();
    st.bind(1, "rankings_joins:" + std::to_string(experiment_id)).bind(2, joins_text(d, experiment_id)).run();
}

constexpr const char* kColumns =
    "node, analysis, measure, theta, bins, scope, subset, space, normalised, label, value, lo, hi, rank, best, diff, diff_lo, diff_hi, "
    "p_bootstrap, p_bootstrap_holm, wilcoxon, p_wilcoxon, p_wilcoxon_holm, tied, units, unit, lower_is_better";


}  // namespace

std::map<std::string, std::string> rank_with_joins(db::Database& d, const std::string& experiment) {
    const std::int64_t id = experiment_id(d, experiment);
    return id < 0 ? std::map<std::string, std::string>{} : ranked_with(d, id);
}

std::vector<RankedConfig> compute_confidence(db::Database& d, const std::string& experiment, const ConfidenceOptions& o) {
    check_options(o);
    std::vector<RankedConfig> out;
    const std::int64_t id = experiment_id(d, experiment);
    if (id < 0) return out;
    detectability(d, id, o, out);
    discriminability(d, id, o, out);
    search(d, id, o, out);
    std::stable_sort(out.begin(), out.end(), row_order);
    return out;
}

std::vector<RankedConfig> rank_unit_means(const std::vector<std::pair<std::string, bool>>& configs, int units, const std::vector<double>& values,
                                          bool lower_is_better, const ConfidenceOptions& o) {
    check_options(o);
    if (values.size() != configs.size() * static_cast<std::size_t>(units)) throw std::invalid_argument("rank_unit_means: values are not configs x units");
    Collected c;
    for (std::size_t k = 0; k < configs.size(); ++k)
        for (int u = 0; u < units; ++u) {
            char unit[16];
            std::snprintf(unit, sizeof unit, "%09d", u);
            const double v = values[k * static_cast<std::size_t>(units) + static_cast<std::size_t>(u)];
            c.add(c.units(unit), c.configs(configs[k]), c.groups(0), c.slots({0, ""}), v);
        }
    c.unit_name = "unit";
    std::vector<RankedConfig> out;
    const std::vector<Statistic> stats{{"mean", "", [](const double* x) { return x[1] > 0 ? x[0] / x[1] : kNaN; }}};
    rank_block({"", "", 0, 0, lower_is_better, true}, tabulate(c, kValueWidth), stats, o, out);
    return out;
}

std::vector<RankedConfig> read_confidence(db::Database& d, const std::string& experiment) {
    std::vector<RankedConfig> out;
    if (!has_table(d, "rankings")) return out;
    db::Statement st(d, std::string("SELECT ") + kColumns + ", resamples, seed, level FROM rankings WHERE experiment_id = (SELECT id FROM experiments WHERE name = ?) ORDER BY seq");
    st.bind(1, experiment);
    while (st.step()) {
        RankedConfig r;
        r.node = st.column_text(0), r.analysis = st.column_text(1), r.measure = st.column_text(2);
        r.theta = st.column_double(3), r.bins = st.column_int(4);
        r.scope = st.column_text(5), r.subset = st.column_text(6), r.space = st.column_text(7), r.normalised = st.column_int(8) != 0;
        r.label = st.column_text(9);
        r.value = nullable(st, 10), r.lo = nullable(st, 11), r.hi = nullable(st, 12);
        r.rank = st.column_int(13), r.best = st.column_text(14);
        r.diff = nullable(st, 15), r.diff_lo = nullable(st, 16), r.diff_hi = nullable(st, 17);
        r.p_bootstrap = nullable(st, 18), r.p_bootstrap_holm = nullable(st, 19);
        r.wilcoxon = nullable(st, 20), r.p_wilcoxon = nullable(st, 21), r.p_wilcoxon_holm = nullable(st, 22);
        r.tied = st.column_int(23) != 0, r.units = st.column_int(24), r.unit = st.column_text(25), r.lower_is_better = st.column_int(26) != 0;
        r.resamples = static_cast<int>(st.column_int(27)), r.seed = static_cast<std::uint64_t>(st.column_int(28)), r.level = st.column_double(29);
        out.push_back(std::move(r));
    }
    return out;
}

void store_confidence(db::Database& d, const std::string& experiment, const std::vector<RankedConfig>& rows, const ConfidenceOptions& o) {
    const std::int64_t id = experiment_id(d, experiment);
    if (id < 0) throw std::invalid_argument("no experiment '" + experiment + "' to store rankings for");
    db::Transaction tx(d);
    {
        db::Statement del(d, "DELETE FROM rankings WHERE experiment_id = ?");
        del.bind(1, id).run();
    }
    std::string marks;
    for (int k = 1; k <= 32; ++k) marks += (k > 1 ? ", ?" : "?") + std::to_string(k);
    db::Statement ins(d, std::string("INSERT INTO rankings(experiment_id, seq, ") + kColumns + ", resamples, seed, level) VALUES(" + marks + ")");
    auto real = [&](int i, double v) {
        if (std::isnan(v)) ins.bind_null(i);
        else ins.bind(i, v);
    };
    std::int64_t seq = 0;
    for (const RankedConfig& r : rows) {
        ins.bind(1, id).bind(2, seq++).bind(3, r.node).bind(4, r.analysis).bind(5, r.measure).bind(6, r.theta).bind(7, r.bins).bind(8, r.scope);
        ins.bind(9, r.subset).bind(10, r.space).bind(11, static_cast<std::int64_t>(r.normalised)).bind(12, r.label);
        real(13, r.value), real(14, r.lo), real(15, r.hi);
        ins.bind(16, r.rank).bind(17, r.best);
        real(18, r.diff), real(19, r.diff_lo), real(20, r.diff_hi), real(21, r.p_bootstrap), real(22, r.p_bootstrap_holm);
        real(23, r.wilcoxon), real(24, r.p_wilcoxon), real(25, r.p_wilcoxon_holm);
        ins.bind(26, static_cast<std::int64_t>(r.tied)).bind(27, r.units).bind(28, r.unit).bind(29, static_cast<std::int64_t>(r.lower_is_better));
        ins.bind(30, static_cast<std::int64_t>(o.resamples)).bind(31, static_cast<std::int64_t>(o.seed)).bind(32, o.level);
        ins.run();
        ins.reset();
    }
    record_run(d, id);
    tx.commit();
}

bool confidence_is_current(db::Database& d, const std::string& experiment, const ConfidenceOptions* o) {
    const std::int64_t id = experiment_id(d, experiment);
    if (id < 0 || !has_table(d, "rankings")) return false;
    db::Statement st(d, "SELECT value FROM meta WHERE key = ?");
    st.bind(1, "rankings_run:" + std::to_string(id));
    if (!st.step() || st.column_text(0) != std::to_string(latest_run(d, id))) return false;
    st.reset();
    st.bind(1, "rankings_joins:" + std::to_string(id));
    // Rankings stored before joins were recorded were made without any.
    const std::string stored = st.step() ? st.column_text(0) : "{}";
    if (stored != joins_text(d, id)) return false;
    if (!o) return true;
    db::Statement opts(d, "SELECT count(*) FROM rankings WHERE experiment_id = ? AND (resamples != ? OR seed != ? OR level != ?)");
    opts.bind(1, id).bind(2, static_cast<std::int64_t>(o->resamples)).bind(3, static_cast<std::int64_t>(o->seed)).bind(4, o->level);
    return opts.step() && opts.column_int(0) == 0;
}

void confirm_confidence(db::Database& d, const std::string& experiment) {
    const std::int64_t id = experiment_id(d, experiment);
    if (id >= 0) record_run(d, id);
}

std::vector<RankedConfig> confidence_of(db::Database& d, const std::string& experiment) {
    if (confidence_is_current(d, experiment)) return read_confidence(d, experiment);
    // Stale: recomputed with the options they were stored with, if any.
    ConfidenceOptions o;
    if (has_table(d, "rankings")) {
        db::Statement st(d, "SELECT resamples, seed, level FROM rankings WHERE experiment_id = ? ORDER BY seq LIMIT 1");
        st.bind(1, experiment_id(d, experiment));
        if (st.step()) o.resamples = static_cast<int>(st.column_int(0)), o.seed = static_cast<std::uint64_t>(st.column_int(1)), o.level = st.column_double(2);
    }
    return compute_confidence(d, experiment, o);
}

std::vector<const RankedConfig*> ranking(const std::vector<RankedConfig>& all, const std::string& analysis, const std::string& node,
                                         const std::string& measure, const std::string& scope, const std::string& subset, double theta,
                                         std::int64_t bins) {
    std::vector<const RankedConfig*> out;
    for (const RankedConfig& r : all)
        if (r.analysis == analysis && r.node == node && r.measure == measure && r.scope == scope && r.subset == subset && r.theta == theta && r.bins == bins)
            out.push_back(&r);
    return out;
}

std::vector<std::string> tied_group(const std::vector<const RankedConfig*>& rows) {
    std::vector<std::string> out;
    for (const RankedConfig* r : rows)
        if (r->tied && r->label == r->best) out.insert(out.begin(), r->label);
        else if (r->tied) out.push_back(r->label);
    return out;
}

const RankedConfig* row_of(const std::vector<const RankedConfig*>& rows, const std::string& label) {
    for (const RankedConfig* r : rows)
        if (r->label == label) return r;
    return nullptr;
}

std::string tied_with_text(const std::vector<const RankedConfig*>& rows) {
    if (!rows.empty() && rows.front()->units < 2) return "; one " + rows.front()->unit + " a configuration: no difference can be told from chance";
    const std::vector<std::string> group = tied_group(rows);
    if (group.size() < 2) return "";
    std::string out;
    for (std::size_t k = 1; k < group.size(); ++k) out += (k > 1 ? ", " : "") + group[k];
    return "; tied with it: " + out + " (" + std::to_string(group.size()) + " of " + std::to_string(rows.size()) + " tied)";
}

std::string tied_text(const std::vector<const RankedConfig*>& rows) {
    std::string out;
    const std::vector<std::string> group = tied_group(rows);
    for (const std::string& l : group) out += (out.empty() ? "" : ", ") + l;
    return out + " (" + std::to_string(group.size()) + " of " + std::to_string(rows.size()) + ")";
}

std::string confidence_note(const RankedConfig& r) {
    if (r.units < 2)
        return "one unit (" + r.unit + ") a configuration: no intervals, and no difference can be told from chance; every configuration counts as tied";
    return fixed(100 * r.level, 0) + " % intervals: bootstrap over " + std::to_string(r.units) + (r.units == 1 ? " unit (" : " units (") + r.unit + "), " +
           std::to_string(r.resamples) + " resamples, seed " + std::to_string(r.seed) +
           "; tied: not told apart from the best (Holm-adjusted paired bootstrap p >= " + fixed(1 - r.level, 2) + ")";
}

void print_ranking(const std::vector<const RankedConfig*>& rows, const std::string& score_name, int digits, std::ostream& out) {
    std::vector<const RankedConfig*> v = rows;
    std::stable_sort(v.begin(), v.end(), [](const RankedConfig* a, const RankedConfig* b) { return a->rank < b->rank; });
    auto signed_fixed = [digits](double x) { return std::isnan(x) ? std::string("-") : (x >= 0 ? "+" : "") + fixed(x, digits); };
    auto interval = [digits](double lo, double hi) {
        return std::isnan(lo) ? std::string("-") : "[" + fixed(lo, digits) + ", " + fixed(hi, digits) + "]";
    };
    auto p_text = [](double p) { return p < 0.0005 ? std::string("<0.001") : fixed(p, 3); };
    std::vector<std::vector<std::string>> table{{"rank", "space", score_name, "interval", "vs best", "its interval", "p Holm", "Wilcoxon Holm", ""}};
    for (const RankedConfig* r : v) {
        const bool best = r->label == r->best;
        table.push_back({std::to_string(r->rank), r->label, fixed_or_dash(r->value, digits), interval(r->lo, r->hi), best ? "best" : signed_fixed(r->diff),
                         best ? "" : interval(r->diff_lo, r->diff_hi), best ? "" : p_text(r->p_bootstrap_holm), best ? "" : p_text(r->p_wilcoxon_holm),
                         best ? "" : r->tied ? "tied" : ""});
    }
    print_columns(table, out);
}

}  // namespace chromasweep::report
