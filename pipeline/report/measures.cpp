#include "pipeline/report/measures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string_view>
#include <tuple>

#include <nlohmann/json.hpp>

#include "pipeline/report/common.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/shared_reads.hpp"

namespace chromasweep::report {
namespace {


// Equal scores: by space name, original before normalised.
template <class T>
bool name_order(const T& a, const T& b) {
    return a.space != b.space ? a.space < b.space : a.normalised < b.normalised;
}

}  // namespace

std::vector<DetectionCell> read_detection_cells(db::Database& d, const std::string& experiment, const std::string& node) {
    return read_detection_cells(d, read_members(d, experiment, {node, "", nullptr}));
}

std::vector<ColourScore> read_detectability(db::Database& d, const std::string& experiment, const std::string& node) {
    // A node that joins another's rankings (rank_with) is shown in that
    // node's tables: with joins, every node is read.
    const bool joined = !rank_with_joins(d, experiment).empty();
    return read_detectability(d, experiment, node, read_detection_cells(d, experiment, joined ? std::string() : node));
}

std::vector<ColourScore> read_detectability(db::Database& d, const std::string& experiment, const std::string& node,
                                            const std::vector<DetectionCell>& cells) {
    const std::map<std::string, std::string> joins = rank_with_joins(d, experiment);
    // The detectability view's row of each cell (its micro scores: of the
    // summed counts), averaged over the bin counts as detectability_by_colour
    // averages them: recall over the defined ones, a precision or F with
    // nothing detected as 0, AP over the defined ones.
    struct Acc {
        Mean recall, precision, f, ap;
        std::int64_t images = 0, bin_counts = 0;
    };
    using Key = std::tuple<std::string, double, std::string, bool, std::string>;  // node, theta, space, normalised, colour
    std::map<Key, Acc> acc;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const DetectionCell& c : cells) {
        if (!node.empty() && joins.empty() && c.node != node) continue;
        Acc& a = acc[{c.node, c.theta, c.space, c.normalised, c.colour}];
        const auto tp = static_cast<double>(c.tp);
        a.recall.add(c.tp + c.fn > 0 ? tp / static_cast<double>(c.tp + c.fn) : nan);
        a.precision.add(c.tp + c.fp > 0 ? tp / static_cast<double>(c.tp + c.fp) : 0.0);
        a.f.add(2 * c.tp + c.fp + c.fn > 0 ? 2.0 * tp / static_cast<double>(2 * c.tp + c.fp + c.fn) : 0.0);
        a.ap.add(c.ap.get());
        a.images += c.images, ++a.bin_counts;
    }
    std::vector<ColourScore> out;
    for (const auto& [k, a] : acc) {
        ColourScore c;
        c.node = std::get<0>(k);
        if (const auto j = joins.find(c.node); j != joins.end()) c.node = j->second;
        if (!node.empty() && c.node != node) continue;
        c.theta = std::get<1>(k);
        c.space = std::get<2>(k);
        c.normalised = std::get<3>(k);
        c.label = space_label(c.space, c.normalised);
        c.colour = std::get<4>(k);
        c.recall = a.recall.get(), c.precision = a.precision.get(), c.f = a.f.get(), c.ap = a.ap.get();
        c.images = a.images, c.bin_counts = a.bin_counts;
        out.push_back(std::move(c));
    }
    if (!joins.empty())
        std::stable_sort(out.begin(), out.end(), [](const ColourScore& a, const ColourScore& b) {
            return std::tie(a.node, a.theta, a.space, a.normalised, a.colour) < std::tie(b.node, b.theta, b.space, b.normalised, b.colour);
        });
    return out;
}

std::vector<SpaceScore> rank_spaces(const std::vector<const ColourScore*>& rows) {
    struct Sums {
        Mean recall, precision, f, ap;
        int colours = 0;
    };
    std::map<std::pair<std::string, bool>, Sums> sums;  // in name order; each one's colours in the order read
    for (const ColourScore* c : rows) {
        Sums& m = sums[{c->space, c->normalised}];
        m.recall.add(c->recall), m.precision.add(c->precision), m.f.add(c->f), m.ap.add(c->ap);
        ++m.colours;
    }
    std::vector<SpaceScore> out;
    for (const auto& [k, m] : sums)
        out.push_back({k.first, space_label(k.first, k.second), k.second, m.recall.get(), m.precision.get(), m.f.get(), m.ap.get(), m.colours});
    std::stable_sort(out.begin(), out.end(), [](const SpaceScore& a, const SpaceScore& b) { return a.f > b.f; });
    return out;
}

double value(const ColourScore& s, Measure m) { return m == Measure::Recall ? s.recall : m == Measure::Precision ? s.precision : s.f; }

std::vector<const ColourScore*> rank_for_colour(const std::vector<const ColourScore*>& rows, const std::string& colour, Measure m) {
    std::vector<const ColourScore*> out;
    for (const ColourScore* c : rows)
        if (c->colour == colour && !std::isnan(value(*c, m))) out.push_back(c);
    std::sort(out.begin(), out.end(), [m](const ColourScore* a, const ColourScore* b) {
        if (value(*a, m) != value(*b, m)) return value(*a, m) > value(*b, m);
        return name_order(*a, *b);
    });
    return out;
}

std::vector<Separation> read_discriminability(db::Database& d, const std::string& experiment, const std::string& node) {
    std::vector<Separation> out;
    db::Statement st(d, "SELECT node, bins, label, normalised, images, scored, silhouette_em, silhouette_gt, ari, nmi FROM discriminability "
                        "WHERE experiment=? AND (?2 = '' OR node = ?2) ORDER BY node, bins, round(silhouette_em, 12) DESC, space, normalised");
    st.bind(1, experiment).bind(2, node);
    while (st.step()) {
        Separation r;
        r.node = st.column_text(0);
        r.bins = st.column_int(1);
        r.label = st.column_text(2);
        r.normalised = st.column_int(3) != 0;
        r.images = st.column_int(4);
        r.scored = st.column_int(5);
        r.em = nullable(st, 6), r.gt = nullable(st, 7), r.ari = nullable(st, 8), r.nmi = nullable(st, 9);
        out.push_back(std::move(r));
    }
    return out;
}

std::vector<TargetTime> read_search(db::Database& d, const std::string& experiment, const std::string& node) {
    std::vector<TargetTime> out;
    db::Statement st(d, "SELECT node, target, label, mean_time, best_time, trials, found FROM search WHERE experiment=? "
                        "AND (?2 = '' OR node = ?2) ORDER BY node, target, mean_time, label");
    st.bind(1, experiment).bind(2, node);
    while (st.step())
        out.push_back({st.column_text(0), st.column_text(1), st.column_text(2), st.column_double(3), nullable(st, 4), st.column_int(5), st.column_int(6)});
    return out;
}

std::vector<SpaceTime> read_search_by_space(db::Database& d, const std::string& experiment, const std::string& node) {
    std::vector<SpaceTime> out;
    db::Statement st(d, "SELECT node, label, mean_time, mean_looks, cue_on_target, targets, trials, found FROM search_by_space "
                        "WHERE experiment=? AND (?2 = '' OR node = ?2) ORDER BY node, mean_time, label");
    st.bind(1, experiment).bind(2, node);
    while (st.step())
        out.push_back({st.column_text(0), st.column_text(1), st.column_double(2), st.column_double(3), nullable(st, 4), st.column_int(5),
                       st.column_int(6), st.column_int(7)});
    return out;
}

SearchGains search_gains(const std::vector<const SpaceTime*>& ranked) {
    SearchGains g;
    g.against_worst = g.against_none = std::nan("");
    for (const SpaceTime* s : ranked) {
        if (s->label == space_label("none", false)) {
            g.none = s;
            continue;
        }
        if (!g.best) g.best = s;
        else g.worst = s;
    }
    if (g.best && g.worst) g.against_worst = 100 * (g.worst->mean - g.best->mean) / g.worst->mean;
    if (g.best && g.none) g.against_none = 100 * (g.none->mean - g.best->mean) / g.none->mean;
    return g;
}

std::vector<PairedDifference> paired_differences(db::Database& d, const std::string& experiment, const std::string& node,
                                                 const std::string& best, const std::vector<std::string>& labels) {
    // trial (its coordinates but the space's) -> label -> time
    std::map<std::string, std::map<std::string, double>> times;
    db::Statement st(d, "SELECT coords, space, normalised, time FROM search_trials_by_experiment WHERE experiment=? AND node=?");
    st.bind(1, experiment).bind(2, node);
    while (st.step()) {
        nlohmann::json coords = nlohmann::json::parse(st.column_text(0), nullptr, false);
        if (coords.is_object()) coords.erase("space"), coords.erase("normalised");
        times[coords.dump()][space_label(st.column_text(1), st.column_int(2) != 0)] = st.column_double(3);
    }
    std::vector<PairedDifference> out;
    for (const std::string& label : labels) {
        if (label == best) continue;
        PairedDifference p{label, 0, 0, 0, 0, 0};
        double sum = 0, sq = 0;
        for (const auto& [trial, t] : times) {
            const auto mine = t.find(label), theirs = t.find(best);
            if (mine == t.end() || theirs == t.end()) continue;
            const double diff = mine->second - theirs->second;
            sum += diff, sq += diff * diff, ++p.trials;
            p.slower += diff > 1e-9, p.faster += diff < -1e-9;
        }
        if (p.trials < 2) continue;
        const int n = p.trials;
        p.mean = sum / n;
        p.half_width = 1.96 * std::sqrt(std::max(0.0, (sq - n * p.mean * p.mean) / (n - 1))) / std::sqrt(n);
        out.push_back(p);
    }
    return out;
}

}  // namespace chromasweep::report
