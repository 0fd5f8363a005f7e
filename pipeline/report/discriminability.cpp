#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <map>

#include "pipeline/report/common.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/measures.hpp"
#include "pipeline/report/page.hpp"
#include "pipeline/report/sections.hpp"
#include "pipeline/report/svg.hpp"

namespace chromasweep::report {
namespace {

// The rows of each (node, bins), in order.
std::vector<std::vector<const Separation*>> blocks_of(const std::vector<Separation>& all) {
    return runs_of(all, [](const Separation& r) { return std::make_pair(r.node, r.bins); });
}

// The study's silhouette figure: spaces ranked by the mean silhouette of
// their EM clustering, within original and normalised and combined, with the
// ground truth's silhouette, ARI and NMI beside it; then the top spaces.
void text(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "discriminability"))
        throw ReportError(a.db + ": no discriminability results (run an experiment with a cluster node first)");
    const std::string experiment = resolve_experiment(d, a, "cluster", "discriminability");
    const std::vector<Separation> all = read_discriminability(d, experiment, a.node);
    if (all.empty()) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished cluster jobs" + of_node(a) + " yet");
    const std::vector<RankedConfig> confidence = confidence_of(d, experiment);
    for (const auto& rows : blocks_of(all)) {
        const Separation& b = *rows.front();
        std::int64_t images = 0;
        for (const Separation* r : rows) images = std::max(images, r->images);
        out << "Discriminability (EM clustering, one cluster per colour group present): experiment " << experiment << ", node " << b.node << "\n"
            << images << " images; features "
            << (b.bins > 0 ? "the centres of " + std::to_string(b.bins) + " bins a channel" : std::string("exact"))
            << ", scaled to [0, 1]; silhouettes over all clustered pixels, averaged over images\n\n";
        std::array<std::vector<std::string>, 3> columns;  // original, normalised, combined
        std::array<std::vector<const Separation*>, 3> top;
        std::size_t label_width = 9;  // or one more than the longest label (CAM16UCS')
        for (const Separation* r : rows) label_width = std::max(label_width, r->label.size() + 1);
        for (const Separation* r : rows) {
            std::string cell = r->label;
            cell.resize(label_width, ' ');
            const bool scored = r->scored > 0;
            cell += scored ? fixed(r->em) + " (GT " + fixed_or_dash(r->gt) + " ARI " + fixed_or_dash(r->ari, 2) + " NMI " + fixed_or_dash(r->nmi, 2) + ")"
                           : "-";
            columns[r->normalised ? 1 : 0].push_back(cell);
            columns[2].push_back(cell);
            if (scored) top[r->normalised ? 1 : 0].push_back(r), top[2].push_back(r);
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
        if (const auto combined = ranking(confidence, "discriminability", b.node, "silhouette_em", "combined", "", 0, b.bins); !combined.empty()) {
            out << "\nWhich differences are real (" << confidence_note(*combined.front()) << ")\n";
            for (const char* scope : {"original", "normalised", "combined"})
                if (const auto r = ranking(confidence, "discriminability", b.node, "silhouette_em", scope, "", 0, b.bins); !r.empty())
                    out << "  tied with the best, " << scope << ": " << tied_text(r) << '\n';
            out << "\nEvery configuration by the EM clustering's silhouette, with its interval and its paired difference from the best\n";
            print_ranking(combined, "silhouette", 4, out);
        }
        out << '\n';
    }
}

// Silhouette bars of every space and Table 3's shape, per node and bin count.
bool html(HtmlContext& c) {
    db::Database& d = c.store.db();
    std::ostream& o = c.out;
    const Experiment& e = c.experiment;
    if (!has_view(d, "discriminability")) return false;
    const std::vector<Separation> all = read_discriminability(d, e.name, "");
    if (all.empty()) return false;
    const std::vector<RankedConfig>& confidence = c.confidence;
    o << "<h3 id=\"" << h(slug(e.name)) << "-discriminability\">Discriminability: EM clustering</h3>\n<p>Each image's object colours clustered by EM into as many clusters as colours present; "
         "the silhouette of that clustering (EM) and of the true colour groups (ground truth), means over images.</p>\n";
    for (const auto& rows : blocks_of(all)) {
        const Separation& first = *rows.front();
        o << "<h4>Node <code>" << h(first.node) << "</code>, " << (first.bins ? std::to_string(first.bins) + " bins" : std::string("exact features")) << ", "
          << first.images << " images</h4>\n";
        BarChart chart;
        chart.title = "Silhouettes, all spaces by the EM clustering's (node " + first.node + ")";
        chart.y_label = "mean silhouette";
        double lo = 0;
        for (const Separation* r : rows) lo = std::min({lo, std::isnan(r->em) ? 0 : r->em, std::isnan(r->gt) ? 0 : r->gt});
        chart.y_min = std::min(0.0, lo);
        chart.y_max = 1;
        chart.width = 1400;
        chart.series = {{"EM clustering", palette(0), {}}, {"ground truth", palette(1), {}}};
        const auto conf = ranking(confidence, "discriminability", first.node, "silhouette_em", "combined", "", 0, first.bins);
        chart.marked_note = "tied with the best (95 %)";
        for (const Separation* r : rows) {
            chart.categories.push_back(r->label);
            chart.series[0].values.push_back(r->em);
            chart.series[1].values.push_back(r->gt);
            const RankedConfig* ci = row_of(conf, r->label);
            chart.series[0].errors.push_back(ci ? std::array<double, 2>{ci->lo, ci->hi} : std::array<double, 2>{std::nan(""), std::nan("")});
            chart.marked.push_back(ci && ci->tied);
        }
        o << "<figure>" << img(c.page.figure("discriminability", "svg", render_svg(chart)), chart.title) << "</figure>\n";
        if (!conf.empty())
            o << "<p class=\"minor\">Error bars on the EM silhouettes: " << h(confidence_note(*conf.front())) << "; tied with the best: "
              << h(tied_text(conf)) << ".</p>\n";
        c.glance.push_back("<b>Discriminability</b> (node <code>" + h(first.node) + "</code>, " + std::to_string(first.bins) + " bins): best " + h(first.label) +
                           " (silhouette " + fixed(first.em, 3) + ")" + h(tied_with_text(conf)));
        o << "<table class=\"grid top3\"><caption>The three best spaces by the EM clustering's silhouette (Table 3's shape), with ARI and NMI"
             "</caption><tr><th>rank</th><th>original</th><th>normalised</th><th>combined</th></tr>\n";
        std::vector<const Separation*> orig, norm;  // and rows: combined
        for (const Separation* r : rows) (r->normalised ? norm : orig).push_back(r);
        for (std::size_t k = 0; k < 3; ++k) {
            o << "<tr><th>" << (k + 1) << "</th>";
            const std::array<const std::vector<const Separation*>*, 3> lists{&orig, &norm, &rows};
            for (const auto* list : lists) {
                o << "<td>";
                if (k < list->size()) {
                    const Separation& r = *(*list)[k];
                    o << h(r.label) << " <span class=\"v\">" << fixed_or_dash(r.em, 3) << "</span> <span class=\"minor\">(GT " << fixed_or_dash(r.gt, 3) << ", ARI "
                      << fixed_or_dash(r.ari, 3) << ", NMI " << fixed_or_dash(r.nmi, 3) << ")</span>";
                }
                o << "</td>";
            }
            o << "</tr>\n";
        }
        o << "</table>\n";
    }
    return true;
}

}  // namespace

Section discriminability_section() {
    return {"discriminability", "cluster", "the silhouette ranking of EM clustering, with ARI and NMI", text, html};
}

}  // namespace chromasweep::report
