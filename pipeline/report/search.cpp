#include <algorithm>
#include <cmath>
#include <iomanip>

#include "pipeline/report/common.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/measures.hpp"
#include "pipeline/report/page.hpp"
#include "pipeline/report/sections.hpp"
#include "pipeline/report/svg.hpp"
#include "stages/search/office.hpp"

namespace chromasweep::report {
namespace {

// The rows of one node (both views list a node's rows together).
template <class T>
std::vector<const T*> of_node(const std::vector<T>& all, const std::string& node) {
    for (auto& rows : runs_of(all, [](const T& r) { return r.node; }))
        if (rows.front()->node == node) return rows;
    return {};
}

std::vector<std::string> nodes_of(const std::vector<TargetTime>& all) {
    std::vector<std::string> out;
    for (const auto& rows : runs_of(all, [](const TargetTime& r) { return r.node; })) out.push_back(rows.front()->node);
    return out;
}

// The study's Table 4: per target, the spaces ranked by mean search time
// (best time beside it); then the average over targets and the gains.
void text(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "search")) throw ReportError(a.db + ": no search results (run an experiment with a search node first)");
    const std::string experiment = resolve_experiment(d, a, "search", "search");
    const std::vector<TargetTime> all = read_search(d, experiment, a.node);
    if (all.empty()) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished search trials" + report::of_node(a) + " yet");
    const std::vector<SpaceTime> by_space = read_search_by_space(d, experiment, a.node);
    const std::vector<RankedConfig> confidence = confidence_of(d, experiment);
    for (const std::string& node : nodes_of(all)) {
        const auto rows = of_node(all, node);
        std::int64_t trials = 0, found = 0;
        for (const TargetTime* r : rows) trials += r->trials, found += r->found;
        out << "Visual search: experiment " << experiment << ", node " << node << "\n" << trials << " trials, " << found
            << " found; time in seconds (travel, turning and looks; a trial not found counts its time cap)\n\n";
        out << "Per target: spaces by mean search time (best time of a trial beside it)\n";
        std::vector<std::vector<std::string>> table{{"target", "ranking"}};
        for (const auto& info : search::target_infos()) {
            std::string cell;
            for (const TargetTime* r : rows) {
                if (r->target != info.name) continue;
                cell += (cell.empty() ? "" : ", ") + r->label + " " + fixed(r->mean, 0) + " (" + fixed_or_dash(r->best, 0) +
                        (r->found < r->trials ? ", " + std::to_string(r->found) + "/" + std::to_string(r->trials) + " found" : std::string()) + ")";
            }
            if (!cell.empty()) table.push_back({info.name, cell});
        }
        print_columns(table, out);
        const auto average = of_node(by_space, node);
        out << "\nAverage over targets (looks a trial; share of the colour cue that fell on the target)\n";
        for (std::size_t i = 0; i < average.size(); ++i) {
            const SpaceTime& s = *average[i];
            out << "  " << (i + 1) << ". " << std::left << std::setw(10) << s.label << std::right << " " << fixed(s.mean, 1) << " s, " << fixed(s.looks, 1)
                << " looks";
            if (!std::isnan(s.cue_share)) out << ", " << fixed(100 * s.cue_share, 0) << " % of the cue on the target";
            out << '\n';
        }
        const SearchGains g = search_gains(average);
        if (g.worst)
            out << "Best space (" << g.best->label << ") against the worst (" << g.worst->label << "): " << fixed(g.against_worst, 1) << " % less time\n";
        if (g.best && g.none) out << "Best space (" << g.best->label << ") against no colour: " << fixed(g.against_none, 1) << " % less time\n";
        // Paired differences: every trial is run in every space, so each
        // space's time minus the best space's on the same trial.
        if (g.worst) {
            out << "Paired with " << g.best->label << " on the same trials (mean extra time, 95 % interval; trials slower / faster)\n";
            std::vector<std::string> labels;
            for (const SpaceTime* s : average) labels.push_back(s->label);
            for (const PairedDifference& p : paired_differences(d, experiment, node, g.best->label, labels))
                out << "  " << std::left << std::setw(10) << p.label << std::right << " " << (p.mean >= 0 ? "+" : "") << fixed(p.mean, 1) << " s +- "
                    << fixed(p.half_width, 1) << " (" << p.trials << " trials: " << p.slower << " slower, " << p.faster << " faster)\n";
        }
        if (const auto all_targets = ranking(confidence, "search", node, "time", "combined", ""); !all_targets.empty()) {
            out << "\nWhich differences are real (" << confidence_note(*all_targets.front()) << ")\n";
            out << "  tied with the fastest, averaged over targets: " << tied_text(all_targets) << '\n';
            for (const auto& info : search::target_infos())
                if (const auto r = ranking(confidence, "search", node, "time", "combined", info.name); !r.empty())
                    out << "  tied with the fastest for the " << info.name << ": " << tied_text(r) << '\n';
            out << "\nEvery configuration by mean time over targets, with its interval and its paired difference from the fastest\n";
            print_ranking(all_targets, "seconds", 1, out);
        }
        out << '\n';
    }
}

// Mean times per space and per target, Table 4's shape and the gains.
bool html(HtmlContext& c) {
    db::Database& d = c.store.db();
    std::ostream& o = c.out;
    const Experiment& e = c.experiment;
    if (!has_view(d, "search")) return false;
    const std::vector<TargetTime> all = read_search(d, e.name, "");
    if (all.empty()) return false;
    const std::vector<SpaceTime> by_space = read_search_by_space(d, e.name, "");
    const std::vector<RankedConfig>& confidence = c.confidence;
    o << "<h3 id=\"" << h(slug(e.name)) << "-search\">Active visual search</h3>\n<p>Time for the simulated robot to find each target (travel, turning and 1 s a look; a trial not found "
         "counts its time cap), guided by the target's colour in each space; <i>no colour</i> is the unguided baseline.</p>\n";
    for (const std::string& node : nodes_of(all)) {
        const auto rows = of_node(all, node);
        const auto ranked = of_node(by_space, node);
        std::int64_t trials = 0, found = 0;
        for (const TargetTime* r : rows) trials += r->trials, found += r->found;
        o << "<h4>Node <code>" << h(node) << "</code>: " << trials << " trials, " << found << " found</h4>\n";
        BarChart chart;
        chart.title = "Mean search time, averaged over targets (node " + node + ")";
        chart.y_label = "seconds";
        chart.width = 700;
        chart.series = {{"mean time", palette(0), {}}};
        const auto conf = ranking(confidence, "search", node, "time", "combined", "");
        chart.marked_note = "tied with the fastest (95 %)";
        for (const SpaceTime* s : ranked) {
            chart.categories.push_back(s->label), chart.series[0].values.push_back(s->mean);
            const RankedConfig* ci = row_of(conf, s->label);
            chart.series[0].errors.push_back(ci ? std::array<double, 2>{ci->lo, ci->hi} : std::array<double, 2>{std::nan(""), std::nan("")});
            chart.marked.push_back(ci && ci->tied);
        }
        o << "<figure class=\"half\">" << img(c.page.figure("search", "svg", render_svg(chart)), chart.title) << "</figure>";
        BarChart t;
        t.title = "Mean search time per target (node " + node + ")";
        t.y_label = "seconds";
        std::vector<std::string> targets;
        for (const auto& info : search::target_infos())
            if (std::any_of(rows.begin(), rows.end(), [&](const TargetTime* r) { return r->target == info.name; })) targets.emplace_back(info.name);
        t.categories = targets;
        for (std::size_t s = 0; s < ranked.size(); ++s) {
            Series series{ranked[s]->label, palette(s), {}};
            for (const auto& target : targets) {
                double v = std::nan("");
                for (const TargetTime* r : rows)
                    if (r->target == target && r->label == ranked[s]->label) v = r->mean;
                series.values.push_back(v);
            }
            t.series.push_back(std::move(series));
        }
        o << "<figure>" << img(c.page.figure("search", "svg", render_svg(t)), t.title) << "</figure>\n";
        o << "<table class=\"grid top3\"><caption>Per target: spaces by mean time, best trial's time in brackets (Table 4's shape)</caption>"
             "<tr><th>target</th><th>1</th><th>2</th><th>3</th><th>last</th></tr>\n";
        auto cell = [](const TargetTime& r) {
            return h(r.label) + " <span class=\"v\">" + fixed(r.mean, 1) + "</span>" +
                   (std::isnan(r.best) ? std::string() : " <span class=\"minor\">(" + fixed(r.best, 1) + ")</span>");
        };
        for (const auto& target : targets) {
            std::vector<const TargetTime*> v;
            for (const TargetTime* r : rows)
                if (r->target == target) v.push_back(r);
            o << "<tr data-target=\"" << h(target) << "\"><th>" << h(target) << "</th>";
            for (std::size_t k = 0; k < 3; ++k) o << "<td>" << (k < v.size() ? cell(*v[k]) : std::string()) << "</td>";
            o << "<td>" << (v.size() > 3 ? cell(*v.back()) : std::string()) << "</td></tr>\n";
        }
        auto average = [](const SpaceTime& s) { return h(s.label) + " <span class=\"v\">" + fixed(s.mean, 1) + "</span>"; };
        o << "<tr class=\"total\"><th>average</th>";
        for (std::size_t k = 0; k < 3; ++k) o << "<td>" << (k < ranked.size() ? average(*ranked[k]) : std::string()) << "</td>";
        o << "<td>" << (ranked.size() > 3 ? average(*ranked.back()) : std::string()) << "</td></tr></table>\n";
        const SearchGains g = search_gains(ranked);
        if (g.worst)
            o << "<p>Best space (" << h(g.best->label) << ") against the worst (" << h(g.worst->label) << "): <b>" << fixed(g.against_worst, 1) << " %</b> less time";
        if (g.best && g.none) o << (g.worst ? "; against no colour: <b>" : "<p>Against no colour: <b>") << fixed(g.against_none, 1) << " %</b> less time";
        if (g.best) {
            o << (g.worst || g.none ? ". " : "<p>") << "Paired intervals: <code>chromasweep report --db DB search</code>.</p>\n";
            c.glance.push_back("<b>Visual search</b> (node <code>" + h(node) + "</code>): fastest " + h(g.best->label) + " (" + fixed(g.best->mean, 1) +
                               " s on average" + (g.none ? ", " + fixed(g.against_none, 0) + " % less than no colour" : std::string()) + ")" +
                               h(tied_with_text(conf)));
            if (!conf.empty())
                o << "<p class=\"minor\">Error bars: " << h(confidence_note(*conf.front())) << "; tied with the fastest: " << h(tied_text(conf)) << ".</p>\n";
        }
    }
    return true;
}

}  // namespace

Section search_section() {
    return {"search", "search", "the study's Table 4: time to find each target by space, gains and paired differences", text, html};
}

}  // namespace chromasweep::report
