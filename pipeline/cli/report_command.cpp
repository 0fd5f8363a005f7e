#include "pipeline/cli/report_command.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <cmath>
#include <map>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/sqlite.hpp"
#include "pipeline/report/common.hpp"
#include "stages/colour/groups.hpp"
#include "stages/search/office.hpp"

namespace chromasweep::cli {
namespace {

using report::fixed;
using report::has_view;

// The experiment to report: the one asked for, or the only one with results
// of `stage`; `what` names the results in the errors.
std::string resolve_experiment(db::Database& d, const ReportArgs& a, const std::string& stage, const std::string& what) {
    std::vector<std::string> experiments;
    {
        db::Statement st(d, "SELECT DISTINCT e.name FROM experiment_jobs ej JOIN experiments e ON e.id = ej.experiment_id "
                            "WHERE ej.stage = ? ORDER BY 1");
        st.bind(1, stage);
        while (st.step()) experiments.push_back(st.column_text(0));
    }
    std::string list;
    for (const auto& e : experiments) list += (list.empty() ? "" : ", ") + e;
    if (a.experiment.empty()) {
        if (experiments.empty()) throw ReportError(a.db + ": no " + what + " results yet");
        if (experiments.size() > 1)
            throw ReportError(a.db + ": several experiments have " + what + " results (" + list + "); choose one with --experiment");
        return experiments[0];
    }
    if (std::find(experiments.begin(), experiments.end(), a.experiment) == experiments.end())
        throw ReportError(a.db + ": experiment '" + a.experiment + "' has no " + what + " results (those that do: " +
                          (list.empty() ? "none" : list) + ")");
    return a.experiment;
}

// " in node N" when the report is limited to one node.
std::string of_node(const ReportArgs& a) { return a.node.empty() ? std::string() : " in node '" + a.node + "'"; }

// Prints rows of cells in columns, left-aligned, two spaces apart.
void print_columns(const std::vector<std::vector<std::string>>& table, std::ostream& out) {
    std::vector<std::size_t> w;
    for (const auto& r : table)
        for (std::size_t i = 0; i < r.size(); ++i) {
            if (w.size() <= i) w.push_back(0);
            w[i] = std::max(w[i], r[i].size());
        }
    for (const auto& r : table) {
        std::string line;
        for (std::size_t i = 0; i < r.size(); ++i) {
            std::string cell = r[i];
            if (i + 1 < r.size()) cell.resize(w[i], ' ');
            line += (i ? "  " : "") + cell;
        }
        while (!line.empty() && line.back() == ' ') line.pop_back();
        out << line << '\n';
    }
}

// One row of detectability_by_colour.
struct ColourScore {
    std::string space, label, colour;
    bool normalised = false;
    double recall = 0, precision = 0, f = 0, ap = 0;
    bool has_recall = false, has_ap = false;
    std::int64_t images = 0, bin_counts = 0;
};

struct Section {
    std::string node;
    double theta = 0;
    std::vector<ColourScore> rows;
};

// The study's Table 2 and rankings. The views are read once (one pass over
// the stored counts: 30 s for the 9.6 M rows of the paper sweep); the
// rankings average the per-colour rows here exactly as detectability_ranking
// does (tests/cli/detect_binary.sh compares the two).
void detectability(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "detectability_by_colour"))
        throw ReportError(a.db + ": no detectability results (run an experiment with a backproject node first)");
    const std::string experiment = resolve_experiment(d, a, "backproject", "detectability");
    std::vector<Section> sections;
    {
        db::Statement st(d, "SELECT node, theta, space, normalised, colour, recall, precision, f_measure, ap, images, bin_counts "
                            "FROM detectability_by_colour WHERE experiment=? AND (?2 = '' OR node = ?2) ORDER BY node, theta");
        st.bind(1, experiment);
        st.bind(2, a.node);
        while (st.step()) {
            const std::string node = st.column_text(0);
            const double theta = st.column_double(1);
            if (sections.empty() || sections.back().node != node || sections.back().theta != theta) sections.push_back({node, theta, {}});
            ColourScore c;
            c.space = st.column_text(2);
            c.normalised = st.column_int(3) != 0;
            c.label = c.space + (c.normalised ? "'" : "");
            c.colour = st.column_text(4);
            c.has_recall = !st.is_null(5);
            c.recall = c.has_recall ? st.column_double(5) : 0;
            c.precision = st.column_double(6);
            c.f = st.column_double(7);
            c.has_ap = !st.is_null(8);
            c.ap = c.has_ap ? st.column_double(8) : 0;
            c.images = st.column_int(9);
            c.bin_counts = st.column_int(10);
            sections.back().rows.push_back(std::move(c));
        }
    }
    if (sections.empty()) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished backprojections" + of_node(a) + " yet");
    for (const Section& s : sections) {
        std::int64_t images = 0, bin_counts = 0;
        for (const auto& r : s.rows) images = std::max(images, r.images / std::max<std::int64_t>(1, r.bin_counts)),
                                     bin_counts = std::max(bin_counts, r.bin_counts);
        std::string bins;
        {
            db::Statement st(d, "SELECT DISTINCT json_extract(ej.coords, '$.bins') AS b FROM experiment_jobs ej JOIN experiments e "
                                "ON e.id = ej.experiment_id WHERE e.name=? AND ej.node=? AND b IS NOT NULL ORDER BY b");
            st.bind(1, experiment).bind(2, s.node);
            while (st.step()) bins += (bins.empty() ? "" : "/") + st.column_text(0);
        }
        out << "Detectability (histogram backprojection): experiment " << experiment << ", node " << s.node << "\n"
            << images << " images; detected where h / max h >= " << s.theta << "; scores averaged over "
            << (bins.empty() ? std::to_string(bin_counts) + " bin counts" : bins + " bins a channel") << ", as the study does\n\n";

        // The study's Table 2: per colour group, the top spaces for each measure and the best score.
        out << "Per colour group: the top " << a.top << " spaces for each measure (the best one's score)\n";
        std::vector<std::vector<std::string>> table;
        table.push_back({"colour", "recall", "precision", "F-measure"});
        for (const ColourGroup& g : kGroups) {
            std::vector<const ColourScore*> of;
            for (const auto& r : s.rows)
                if (r.colour == g.code) of.push_back(&r);
            if (of.empty()) continue;
            std::vector<std::string> row{std::string(g.code)};
            for (int m = 0; m < 3; ++m) {
                auto value = [m](const ColourScore* c) { return m == 0 ? c->recall : m == 1 ? c->precision : c->f; };
                std::vector<const ColourScore*> ranked;
                for (const ColourScore* c : of)
                    if (m != 0 || c->has_recall) ranked.push_back(c);
                std::stable_sort(ranked.begin(), ranked.end(), [&](const ColourScore* x, const ColourScore* y) {
                    if (value(x) != value(y)) return value(x) > value(y);
                    return x->space != y->space ? x->space < y->space : x->normalised < y->normalised;
                });
                std::string cell;
                for (std::size_t k = 0; k < ranked.size() && k < static_cast<std::size_t>(a.top); ++k)
                    cell += (cell.empty() ? "" : ", ") + ranked[k]->label;
                row.push_back(ranked.empty() ? "-" : cell + " (" + fixed(value(ranked[0])) + ")");
            }
            table.push_back(std::move(row));
        }
        print_columns(table, out);

        // The overall ranking: the colours averaged per configuration (as detectability_ranking).
        struct Overall {
            std::string label, space;
            bool normalised;
            double recall = 0, precision = 0, f = 0, ap = 0;
            int n = 0, n_recall = 0, n_ap = 0;
        };
        std::map<std::pair<std::string, bool>, Overall> by_config;
        for (const auto& r : s.rows) {
            Overall& o = by_config[{r.space, r.normalised}];
            o.label = r.label, o.space = r.space, o.normalised = r.normalised;
            ++o.n;
            o.precision += r.precision, o.f += r.f;
            if (r.has_recall) o.recall += r.recall, ++o.n_recall;
            if (r.has_ap) o.ap += r.ap, ++o.n_ap;
        }
        std::vector<Overall> all;
        for (auto& [_, o] : by_config) {
            o.recall = o.n_recall ? o.recall / o.n_recall : 0;
            o.precision /= o.n, o.f /= o.n;
            o.ap = o.n_ap ? o.ap / o.n_ap : 0;
            all.push_back(o);
        }
        std::stable_sort(all.begin(), all.end(), [](const Overall& x, const Overall& y) {
            if (x.f != y.f) return x.f > y.f;
            return x.space != y.space ? x.space < y.space : x.normalised < y.normalised;
        });
        out << "\nOverall ranking by F-measure (mean over colours and bin counts; R, P, AP beside it)\n";
        std::vector<std::string> columns[3];  // original, normalised, combined
        for (const Overall& o : all) {
            std::string line = o.label;
            line.resize(9, ' ');
            line += fixed(o.f) + " (R " + fixed(o.recall, 2) + " P " + fixed(o.precision, 2) + " AP " +
                    (o.n_ap ? fixed(o.ap, 2) : std::string("-")) + ")";
            columns[o.normalised ? 1 : 0].push_back(line);
            columns[2].push_back(line);
        }
        const int width = 41;
        out << "rank  " << std::left << std::setw(width) << "original" << std::setw(width) << "normalised (')" << "combined\n";
        for (std::size_t r = 0; r < columns[2].size(); ++r) {
            out << std::left << std::setw(6) << (r + 1);
            for (int c = 0; c < 3; ++c) {
                const std::string cell = r < columns[c].size() ? columns[c][r] : "";
                if (c < 2) out << std::setw(width) << cell;
                else out << cell;
            }
            out << '\n';
        }
        out << '\n';
    }
}

// One row of the discriminability view.
struct Separation {
    std::string label;
    bool normalised = false;
    double em = 0, gt = 0, ari = 0, nmi = 0;
    bool scored = false;
    std::int64_t images = 0;
};

// The study's silhouette figure: spaces ranked by the mean silhouette of
// their EM clustering, within original and normalised and combined, with the
// ground truth's silhouette, ARI and NMI beside it; then the top spaces.
void discriminability(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "discriminability"))
        throw ReportError(a.db + ": no discriminability results (run an experiment with a cluster node first)");
    const std::string experiment = resolve_experiment(d, a, "cluster", "discriminability");
    struct Block {
        std::string node;
        std::int64_t bins = 0;
        std::vector<Separation> rows;
    };
    std::vector<Block> blocks;
    db::Statement st(d, "SELECT node, bins, label, normalised, images, scored, silhouette_em, silhouette_gt, ari, nmi "
                        "FROM discriminability WHERE experiment=? AND (?2 = '' OR node = ?2) ORDER BY node, bins, silhouette_em DESC, space, normalised");
    st.bind(1, experiment);
    st.bind(2, a.node);
    while (st.step()) {
        const std::string node = st.column_text(0);
        const std::int64_t bins = st.column_int(1);
        if (blocks.empty() || blocks.back().node != node || blocks.back().bins != bins) blocks.push_back({node, bins, {}});
        Separation r;
        r.label = st.column_text(2);
        r.normalised = st.column_int(3) != 0;
        r.images = st.column_int(4);
        r.scored = st.column_int(5) > 0;
        if (r.scored) r.em = st.column_double(6), r.gt = st.column_double(7), r.ari = st.column_double(8), r.nmi = st.column_double(9);
        blocks.back().rows.push_back(std::move(r));
    }
    if (blocks.empty()) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished cluster jobs" + of_node(a) + " yet");
    for (const Block& b : blocks) {
        std::int64_t images = 0;
        for (const auto& r : b.rows) images = std::max(images, r.images);
        out << "Discriminability (EM clustering, one cluster per colour group present): experiment " << experiment << ", node " << b.node
            << "\n"
            << images << " images; features "
            << (b.bins > 0 ? "the centres of " + std::to_string(b.bins) + " bins a channel" : std::string("exact"))
            << ", scaled to [0, 1]; silhouettes over all clustered pixels, averaged over images\n\n";
        std::vector<std::string> columns[3];  // original, normalised, combined
        std::vector<const Separation*> top[3];
        for (const Separation& r : b.rows) {
            std::string cell = r.label;
            cell.resize(9, ' ');
            cell += r.scored ? fixed(r.em) + " (GT " + fixed(r.gt) + " ARI " + fixed(r.ari, 2) + " NMI " + fixed(r.nmi, 2) + ")" : "-";
            columns[r.normalised ? 1 : 0].push_back(cell);
            columns[2].push_back(cell);
            if (r.scored) top[r.normalised ? 1 : 0].push_back(&r), top[2].push_back(&r);
        }
        out << "Ranking by the silhouette of the EM clustering (ground truth's silhouette, ARI, NMI beside it)\n";
        std::vector<std::vector<std::string>> table{{"rank", "original", "normalised (')", "combined"}};
        for (std::size_t r = 0; r < columns[2].size(); ++r) {
            std::vector<std::string> row{std::to_string(r + 1)};
            for (const auto& c : columns) row.push_back(r < c.size() ? c[r] : "");
            table.push_back(std::move(row));
        }
        print_columns(table, out);
        out << "\nTop " << a.top << " by silhouette\n";
        const char* names[] = {"original", "normalised", "combined"};
        for (int c = 0; c < 3; ++c) {
            std::string line;
            for (std::size_t k = 0; k < top[c].size() && k < static_cast<std::size_t>(a.top); ++k)
                line += (line.empty() ? "" : ", ") + top[c][k]->label + " " + fixed(top[c][k]->em, 4);
            out << "  " << std::left << std::setw(11) << names[c] << (line.empty() ? "-" : line) << '\n';
        }
        out << '\n';
    }
}

// Every trial of a search node by its coordinates other than the space:
// the trials two spaces ran alike, for paired comparisons.
struct PairedTimes {
    std::map<std::string, std::map<std::string, double>> times;  // trial -> label -> time
    std::map<std::string, double> looks, cue_share;               // label -> mean looks, cue on the target / cue
};

PairedTimes paired_times(db::Database& d, const std::string& experiment, const std::string& node) {
    PairedTimes p;
    db::Statement st(d, "SELECT coords, CASE WHEN space = 'none' THEN 'no colour' ELSE space || CASE normalised WHEN 1 THEN '''' ELSE '' END END, "
                        "time, looks, cue, cue_on_target FROM search_trials_by_experiment WHERE experiment=? AND node=?");
    st.bind(1, experiment);
    st.bind(2, node);
    std::map<std::string, std::array<double, 4>> acc;  // label -> looks, trials, cue, cue on the target
    while (st.step()) {
        nlohmann::json coords = nlohmann::json::parse(st.column_text(0), nullptr, false);
        if (coords.is_object()) coords.erase("space"), coords.erase("normalised");
        const std::string label = st.column_text(1);
        p.times[coords.dump()][label] = st.column_double(2);
        auto& a = acc[label];
        a[0] += st.column_double(3), a[1] += 1, a[2] += st.column_double(4), a[3] += st.column_double(5);
    }
    for (const auto& [label, a] : acc) {
        p.looks[label] = a[0] / a[1];
        if (a[2] > 0) p.cue_share[label] = a[3] / a[2];
    }
    return p;
}

// The study's Table 4: per target, the spaces ranked by mean search time
// (best time beside it); then the average over targets and the gains.
void search_report(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "search")) throw ReportError(a.db + ": no search results (run an experiment with a search node first)");
    const std::string experiment = resolve_experiment(d, a, "search", "search");
    struct Row {
        std::string node, target, label;
        double mean = 0, best = 0;
        bool has_best = false;
        std::int64_t trials = 0, found = 0;
    };
    std::vector<Row> rows;
    {
        db::Statement st(d, "SELECT node, target, label, mean_time, best_time, trials, found FROM search WHERE experiment=? "
                            "AND (?2 = '' OR node = ?2) ORDER BY node, target, mean_time, label");
        st.bind(1, experiment);
        st.bind(2, a.node);
        while (st.step()) {
            Row r;
            r.node = st.column_text(0);
            r.target = st.column_text(1);
            r.label = st.column_text(2);
            r.mean = st.column_double(3);
            r.has_best = !st.is_null(4);
            r.best = r.has_best ? st.column_double(4) : 0;
            r.trials = st.column_int(5);
            r.found = st.column_int(6);
            rows.push_back(std::move(r));
        }
    }
    if (rows.empty()) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished search trials" + of_node(a) + " yet");
    std::vector<std::string> nodes;
    for (const Row& r : rows)
        if (std::find(nodes.begin(), nodes.end(), r.node) == nodes.end()) nodes.push_back(r.node);
    for (const std::string& node : nodes) {
        std::int64_t trials = 0, found = 0;
        for (const Row& r : rows)
            if (r.node == node) trials += r.trials, found += r.found;
        out << "Visual search: experiment " << experiment << ", node " << node << "\n" << trials << " trials, " << found
            << " found; time in seconds (travel, turning and looks; a trial not found counts its time cap)\n\n";
        out << "Per target: spaces by mean search time (best time of a trial beside it)\n";
        std::vector<std::vector<std::string>> table{{"target", "ranking"}};
        std::map<std::string, std::pair<double, int>> by_space;  // label -> (sum of means, targets)
        for (const auto& info : search::target_infos()) {
            std::string cell;
            for (const Row& r : rows) {
                if (r.node != node || r.target != info.name) continue;
                cell += (cell.empty() ? "" : ", ") + r.label + " " + fixed(r.mean, 0) + " (" + (r.has_best ? fixed(r.best, 0) : std::string("-")) +
                        (r.found < r.trials ? ", " + std::to_string(r.found) + "/" + std::to_string(r.trials) + " found" : std::string()) + ")";
                auto& acc = by_space[r.label];
                acc.first += r.mean;
                ++acc.second;
            }
            if (!cell.empty()) table.push_back({info.name, cell});
        }
        print_columns(table, out);
        std::vector<std::pair<double, std::string>> average;
        for (const auto& [label, acc] : by_space) average.emplace_back(acc.first / acc.second, label);
        std::sort(average.begin(), average.end());
        const PairedTimes paired = paired_times(d, experiment, node);
        out << "\nAverage over targets (looks a trial; share of the colour cue that fell on the target)\n";
        for (std::size_t i = 0; i < average.size(); ++i) {
            const auto& [mean, label] = average[i];
            out << "  " << (i + 1) << ". " << std::left << std::setw(10) << label << std::right << " " << fixed(mean, 1) << " s";
            if (const auto it = paired.looks.find(label); it != paired.looks.end()) out << ", " << fixed(it->second, 1) << " looks";
            if (const auto it = paired.cue_share.find(label); it != paired.cue_share.end())
                out << ", " << fixed(100 * it->second, 0) << " % of the cue on the target";
            out << '\n';
        }
        // The gains: the best space against the worst space and against no colour.
        std::vector<std::pair<double, std::string>> spaces;
        for (const auto& x : average)
            if (x.second != "no colour") spaces.push_back(x);
        const auto none = std::find_if(average.begin(), average.end(), [](const auto& x) { return x.second == "no colour"; });
        if (spaces.size() > 1)
            out << "Best space (" << spaces.front().second << ") against the worst (" << spaces.back().second
                << "): " << fixed(100 * (spaces.back().first - spaces.front().first) / spaces.back().first, 1) << " % less time\n";
        if (!spaces.empty() && none != average.end())
            out << "Best space (" << spaces.front().second << ") against no colour: "
                << fixed(100 * (none->first - spaces.front().first) / none->first, 1) << " % less time\n";
        // Paired differences: every trial is run in every space, so each
        // space's time minus the best space's on the same trial, with a 95 %
        // interval (normal approximation) of its mean.
        if (spaces.size() > 1) {
            const std::string& best = spaces.front().second;
            out << "Paired with " << best << " on the same trials (mean extra time, 95 % interval; trials slower / faster)\n";
            for (const auto& [mean, label] : average) {
                if (label == best) continue;
                double sum = 0, sq = 0;
                int n = 0, slower = 0, faster = 0;
                for (const auto& [trial, times] : paired.times) {
                    const auto mine = times.find(label), theirs = times.find(best);
                    if (mine == times.end() || theirs == times.end()) continue;
                    const double diff = mine->second - theirs->second;
                    sum += diff, sq += diff * diff, ++n;
                    slower += diff > 1e-9, faster += diff < -1e-9;
                }
                if (n < 2) continue;
                const double m = sum / n, sd = std::sqrt(std::max(0.0, (sq - n * m * m) / (n - 1)));
                out << "  " << std::left << std::setw(10) << label << std::right << " " << (m >= 0 ? "+" : "") << fixed(m, 1) << " s +- "
                    << fixed(1.96 * sd / std::sqrt(n), 1) << " (" << n << " trials: " << slower << " slower, " << faster << " faster)\n";
            }
        }
        out << '\n';
    }
}

}  // namespace

void run_report(const ReportArgs& a, std::ostream& out) {
    db::OpenOptions ro;
    ro.read_only = true;
    db::Database d(a.db, ro);
    if (a.what == "detectability") return detectability(d, a, out);
    if (a.what == "discriminability") return discriminability(d, a, out);
    if (a.what == "search") return search_report(d, a, out);
    throw ReportError("unknown report '" + a.what + "' (known: detectability, discriminability, search)");
}

}  // namespace chromasweep::cli
