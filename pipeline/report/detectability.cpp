#include "pipeline/report/sections.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>

#include "pipeline/report/common.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/measures.hpp"
#include "pipeline/report/page.hpp"
#include "pipeline/report/sample_maps.hpp"
#include "pipeline/report/svg.hpp"
#include "stages/colour/groups.hpp"
#include "stages/colour/space.hpp"

namespace chromasweep::report {
namespace {

// The rows of each (node, theta), in order.
struct Block {
    std::string node;
    double theta = 0;
    std::vector<const ColourScore*> rows;
};

std::vector<Block> blocks_of(const std::vector<ColourScore>& all) {
    std::vector<Block> out;
    for (auto& rows : runs_of(all, [](const ColourScore& c) { return std::make_pair(c.node, c.theta); }))
        out.push_back({rows.front()->node, rows.front()->theta, std::move(rows)});
    return out;
}

// Which differences are real: the tied-with-the-best groups, every
// configuration with its interval, and each colour's tied group.
// Where the spaces beyond the study's 21 (and the learned ones) stand, per
// colour: the best of each kind with its interval, rank and whether it is
// tied with the best. Nothing when the rankings hold only the study's spaces.
template <class Of>
void text_beyond(const Of& of, const std::vector<std::string>& colours, std::ostream& out) {
    enum Kind { Study, Beyond, Learned };
    auto kind = [](const std::string& space) {
        for (const SpaceInfo& l : learned_spaces())
            if (l.name == space) return Learned;
        const auto s = find_space(space);
        return s && !is_study_space(*s) ? Beyond : Study;
    };
    const auto all = of("combined", "", "f_measure");
    if (std::all_of(all.begin(), all.end(), [&](const RankedConfig* r) { return kind(r->space) == Study; })) return;
    out << "\nBeyond the study's 21 spaces, by F (combined): per colour the best of each kind, its rank, and whether it is tied with the best\n";
    std::vector<std::vector<std::string>> table{{"colour", "best", "tied", "the study's best", "beyond the study", "learned"}};
    auto cell = [](const RankedConfig* r) {
        if (!r) return std::string("-");
        return r->label + " " + fixed(r->value) + " (" + std::to_string(r->rank) + (r->tied ? ", tied)" : ")");
    };
    std::vector<std::string> subsets{""};
    subsets.insert(subsets.end(), colours.begin(), colours.end());
    for (const std::string& code : subsets) {
        auto f = of("combined", code, "f_measure");
        std::stable_sort(f.begin(), f.end(), [](const RankedConfig* a, const RankedConfig* b) { return a->rank < b->rank; });
        if (f.empty() || !(f.front()->value > 0)) continue;  // nothing to tell apart
        const RankedConfig* best[3] = {nullptr, nullptr, nullptr};
        for (const RankedConfig* r : f)
            if (!best[kind(r->space)]) best[kind(r->space)] = r;
        table.push_back({code.empty() ? "all" : code, f.front()->label + " " + fixed(f.front()->value), std::to_string(tied_group(f).size()) + "/" + std::to_string(f.size()),
                         cell(best[Study]), cell(best[Beyond]), cell(best[Learned])});
    }
    print_columns(table, out);
}

void text_confidence(const std::vector<RankedConfig>& confidence, const Block& s, std::ostream& out) {
    auto of = [&](const char* scope, std::string_view subset, const char* measure) {
        return ranking(confidence, "detectability", s.node, measure, scope, std::string(subset), s.theta);
    };
    const auto combined = of("combined", "", "f_measure");
    if (combined.empty()) return;
    out << "\nWhich differences are real (" << confidence_note(*combined.front()) << ")\n";
    for (const char* scope : {"original", "normalised", "combined"})
        if (const auto r = of(scope, "", "f_measure"); !r.empty()) out << "  tied with the best by F, " << scope << ": " << tied_text(r) << '\n';
    out << "\nEvery configuration by F-measure, with its interval and its paired difference from the best\n";
    print_ranking(combined, "F", 3, out);
    out << "\nPer colour group: the configurations tied with the best by F (how many by recall, by precision)\n";
    std::vector<std::vector<std::string>> table{{"colour", "tied with the best by F", "recall", "precision"}};
    for (const std::string& code : colours_of(s.rows)) {
        const auto f = of("combined", code, "f_measure");
        if (f.empty()) continue;
        table.push_back({code, tied_text(f), std::to_string(tied_group(of("combined", code, "recall")).size()),
                         std::to_string(tied_group(of("combined", code, "precision")).size())});
    }
    print_columns(table, out);
    text_beyond(of, colours_of(s.rows), out);
}

// The study's Table 2 and rankings, as text.
void text(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "detectability_by_colour"))
        throw ReportError(a.db + ": no detectability results (run an experiment with a backproject node first)");
    const std::string experiment = resolve_experiment(d, a, "backproject", "detectability");
    // One pass over the costly view (it aggregates every detection row: 30 s
    // for the 9.6 M rows of the paper sweep); the rankings from its rows.
    const std::vector<ColourScore> all = read_detectability(d, experiment, a.node);
    if (all.empty()) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished backprojections" + of_node(a) + " yet");
    const std::vector<RankedConfig> confidence = confidence_of(d, experiment);
    for (const Block& s : blocks_of(all)) {
        std::int64_t images = 0, bin_counts = 0;
        for (const ColourScore* r : s.rows)
            images = std::max(images, r->images / std::max<std::int64_t>(1, r->bin_counts)), bin_counts = std::max(bin_counts, r->bin_counts);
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
        std::vector<std::vector<std::string>> table{{"colour", "recall", "precision", "F-measure"}};
        for (const std::string& code : colours_of(s.rows)) {
            std::vector<std::string> row{code};
            for (Measure m : {Measure::Recall, Measure::Precision, Measure::F}) {
                const auto ranked = rank_for_colour(s.rows, code, m);
                std::string cell;
                for (std::size_t k = 0; k < ranked.size() && k < static_cast<std::size_t>(a.top); ++k)
                    cell += (cell.empty() ? "" : ", ") + ranked[k]->label;
                row.push_back(ranked.empty() ? "-" : cell + " (" + fixed(value(*ranked[0], m)) + ")");
            }
            table.push_back(std::move(row));
        }
        print_columns(table, out);

        out << "\nOverall ranking by F-measure (mean over colours and bin counts; R, P, AP beside it)\n";
        std::array<std::vector<std::string>, 3> columns;  // original, normalised, combined
        const std::vector<SpaceScore> ranked = rank_spaces(s.rows);
        // Labels padded to 9, or one more than the longest (CAM16UCS', LogChroma').
        std::size_t label_width = 9;
        for (const SpaceScore& o : ranked) label_width = std::max(label_width, o.label.size() + 1);
        for (const SpaceScore& o : ranked) {
            std::string line = o.label;
            line.resize(label_width, ' ');
            line += fixed(o.f) + " (R " + fixed_or_dash(o.recall, 2) + " P " + fixed(o.precision, 2) + " AP " + fixed_or_dash(o.ap, 2) + ")";
            columns[o.normalised ? 1 : 0].push_back(line);
            columns[2].push_back(line);
        }
        const int width = static_cast<int>(label_width) + 32;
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
        text_confidence(confidence, s, out);
        out << '\n';
    }
}

int space_order(const std::string& name) {
    const auto s = find_space(name);
    return s ? static_cast<int>(*s) : 1000;
}

// Recall, precision and F bars per space; Table 2's shape; sample images
// with their maps; precision-recall curves through the node's thresholds.
bool html(HtmlContext& c) {
    db::Database& d = c.store.db();
    std::ostream& o = c.out;
    const Experiment& e = c.experiment;
    if (!has_view(d, "detectability_by_colour")) return false;
    const std::vector<ColourScore> all = read_detectability(d, e.name, "", c.reads.detection_cells());
    if (all.empty()) return false;
    const std::vector<Block> blocks = blocks_of(all);
    const std::vector<RankedConfig>& confidence = c.confidence;
    o << "<h3 id=\"" << h(slug(e.name)) << "-detectability\">Detectability: histogram backprojection</h3>\n"
         "<p>Recall, precision and F (micro: pixels summed over images, the four bin counts averaged, as the study does) of each colour's "
         "template backprojected over every image; a pixel is detected where h / max h &ge; &theta;. Scores averaged over the colours present.</p>\n";
    for (std::size_t first = 0; first < blocks.size();) {
        const std::string node = blocks[first].node;
        std::size_t last = first;
        while (last < blocks.size() && blocks[last].node == node) ++last;
        // Bars, tables and samples at one threshold: the stage's default 0.1
        // or the nearest; every threshold is in the precision-recall curves.
        std::set<double> thetas;
        for (std::size_t b = first; b < last; ++b) thetas.insert(blocks[b].theta);
        const double shown = *std::min_element(thetas.begin(), thetas.end(), [](double x, double y) { return std::abs(x - 0.1) < std::abs(y - 0.1); });
        std::map<double, std::vector<SpaceScore>> ranked;  // theta -> the configurations by F
        const Block* at_shown = nullptr;
        for (std::size_t b = first; b < last; ++b) {
            ranked[blocks[b].theta] = rank_spaces(blocks[b].rows);
            if (blocks[b].theta == shown) at_shown = &blocks[b];
        }
        const std::vector<SpaceScore>& at = ranked[shown];
        const double theta = shown;
        o << "<h4>Node <code>" << h(node) << "</code>, &theta; = " << fixed(theta, 3);
        if (thetas.size() > 1) o << " (of " << thetas.size() << " thresholds; all of them in the precision-recall curves below)";
        o << "</h4>\n";
        for (int group = 0; group < 3; ++group) {
            BarChart chart;
            chart.title = std::string(group == 0 ? "Original spaces" : group == 1 ? "Normalised spaces" : "All spaces, by F") + " (node " + node + ")";
            chart.y_label = "score";
            chart.y_max = 1;
            chart.series = {{"recall", palette(0), {}}, {"precision", palette(1), {}}, {"F", palette(2), {}}};
            std::vector<SpaceScore> pick;
            for (const auto& r : at)
                if (group == 2 || r.normalised == (group == 1)) pick.push_back(r);
            if (pick.empty()) continue;
            if (group < 2)  // the study's Table 1 order (RGB first), as the spaces are numbered
                std::sort(pick.begin(), pick.end(), [](const SpaceScore& a, const SpaceScore& b) { return space_order(a.space) < space_order(b.space); });
            // F's 95 % interval as an error bar; the configurations tied with the best by F shaded.
            const auto conf = ranking(confidence, "detectability", node, "f_measure", group == 0 ? "original" : group == 1 ? "normalised" : "combined", "", theta);
            chart.marked_note = "tied with the best by F (95 %)";
            for (const auto& r : pick) {
                chart.categories.push_back(r.label);
                chart.series[0].values.push_back(r.recall);
                chart.series[1].values.push_back(r.precision);
                chart.series[2].values.push_back(r.f);
                const RankedConfig* ci = row_of(conf, r.label);
                chart.series[2].errors.push_back(ci ? std::array<double, 2>{ci->lo, ci->hi} : std::array<double, 2>{std::nan(""), std::nan("")});
                chart.marked.push_back(ci && ci->tied);
            }
            if (group == 2) chart.width = 1400;
            o << "<figure>" << img(c.page.figure("detectability", "svg", render_svg(chart)), chart.title) << "</figure>\n";
        }
        // Table 2's shape: per colour, the top three spaces by F (all 42), recall and precision.
        const std::vector<std::string> colours = colours_of(at_shown->rows);
        {
            std::string line = "<b>Detectability</b> (node <code>" + h(node) + "</code>, &theta; = " + fixed(theta, 2) + "): best " + h(at.front().label) +
                               " (F " + fixed(at.front().f, 3) + ")" +
                               h(tied_with_text(ranking(confidence, "detectability", node, "f_measure", "combined", "", theta))) +
                               (colours.empty() ? "" : "; per colour (+n: others tied with it): ");
            for (const auto& code : colours) {
                const auto group = tied_group(ranking(confidence, "detectability", node, "f_measure", "combined", code, theta));
                std::string names;
                for (const auto& g : group) names += (names.empty() ? "" : ", ") + g;
                line += "<span class=\"win\"" + (group.size() > 1 ? " title=\"tied: " + h(names) + "\"" : std::string()) + ">" + swatch(code) +
                        h(rank_for_colour(at_shown->rows, code, Measure::F).front()->label) +
                        (group.size() > 1 ? " <span class=\"minor\">+" + std::to_string(group.size() - 1) + "</span>" : std::string()) + "</span> ";
            }
            c.glance.push_back(line);
        }
        o << "<table class=\"grid top3\"><caption>Per colour: the three best spaces by F, by recall and by precision (Table 2's shape)</caption>"
             "<tr><th>colour</th><th>by F</th><th>by recall</th><th>by precision</th><th>tied with the best by F (95 %)</th></tr>\n";
        for (const auto& code : colours) {
            o << "<tr data-colour=\"" << h(code) << "\"><th>" << swatch(code) << h(colour_name(code)) << "</th>";
            for (Measure m : {Measure::F, Measure::Recall, Measure::Precision}) {
                const auto v = rank_for_colour(at_shown->rows, code, m);
                o << "<td>";
                for (std::size_t k = 0; k < v.size() && k < 3; ++k) o << (k ? "<br>" : "") << h(v[k]->label) << " <span class=\"v\">" << fixed(value(*v[k], m), 3) << "</span>";
                o << "</td>";
            }
            const auto tied = ranking(confidence, "detectability", node, "f_measure", "combined", code, theta);
            o << "<td class=\"tied\">" << (tied.empty() ? std::string("-") : h(tied_text(tied))) << "</td>";
            o << "</tr>\n";
        }
        o << "</table>\n";
        if (const auto comb = ranking(confidence, "detectability", node, "f_measure", "combined", "", theta); !comb.empty())
            o << "<p class=\"minor\">Error bars: " << h(confidence_note(*comb.front())) << ". Every configuration's interval and paired difference: "
              << "<code>chromasweep report --db DB detectability</code> or the view <code>detectability_confidence</code>.</p>\n";
        // Sample images with their maps in the best and the worst space of each colour.
        std::vector<ColourPick> picks;
        for (const auto& code : colours) {
            const auto v = rank_for_colour(at_shown->rows, code, Measure::F);
            if (v.size() >= 2) picks.push_back({code, v.front()->space, v.front()->normalised, v.front()->f, v.back()->space, v.back()->normalised, v.back()->f});
        }
        if (!picks.empty()) {
            const std::vector<SampleRow> samples = sample_maps(c.store, node, theta, picks, c.reads);
            if (!samples.empty()) {
                o << "<table class=\"samples\"><caption>For each colour, the image in which its best space found most of its pixels, the colour's true "
                     "pixels, and its backprojection maps (white: h = max h) in the best and the worst space by F</caption>\n";
                for (const auto& s : samples) {
                    const std::string file = c.page.figure_path("samples", "png");
                    write_sample_png((c.page.dir() / file).string(), s);
                    o << "<tr><th>" << swatch(s.colour) << h(colour_name(s.colour)) << "</th><td>" << img(file, "samples " + s.colour) << "<div class=\"cap\">"
                      << h(s.image_name) << " &middot; best " << h(space_label(s.best_space, s.best_normalised)) << " (F " << fixed(s.best_f, 3)
                      << ") &middot; worst " << h(space_label(s.worst_space, s.worst_normalised)) << " (F " << fixed(s.worst_f, 3) << ")</div></td></tr>\n";
                }
                o << "</table>\n";
            }
        }
        // Precision-recall: every space through the node's thetas.
        for (int group = 0; group < 2; ++group) {
            XYChart chart;
            chart.title = std::string("Precision-recall, ") + (group ? "normalised" : "original") + " spaces (node " + node + ", " + std::to_string(thetas.size()) +
                          (thetas.size() == 1 ? " theta)" : " thetas)");
            chart.width = 680;
            chart.x_label = "recall (mean over colours)";
            chart.y_label = "precision (mean over colours)";
            chart.iso_f = true;
            std::map<std::string, std::vector<std::pair<double, std::array<double, 2>>>> curve;
            std::vector<std::pair<double, std::string>> by_f;  // F at the threshold shown, to pick the curves drawn in colour
            for (const auto& [t, rows] : ranked)
                for (const auto& r : rows)
                    if (r.normalised == (group == 1)) {
                        curve[r.label].push_back({t, {r.recall, r.precision}});
                        if (t == shown) by_f.push_back({-r.f, r.label});
                    }
            std::sort(by_f.begin(), by_f.end());
            constexpr std::size_t kColoured = 6;  // the best by F in colour, the rest grey
            for (std::size_t k = 0; k < by_f.size(); ++k) {
                auto& pts = curve[by_f[k].second];
                std::sort(pts.begin(), pts.end());
                Curve cv{by_f[k].second + " (F " + fixed(-by_f[k].first, 3) + ")", palette(k), {}, k >= kColoured};
                for (const auto& p : pts) cv.points.push_back(p.second);
                chart.curves.push_back(std::move(cv));
            }
            if (chart.curves.empty()) continue;
            // Axes zoomed to the points (synthetic scenes keep precision near
            // 1), on tenths, within [0, 1].
            double x0 = 1, x1 = 0, y0 = 1, y1 = 0;
            for (const auto& cv : chart.curves)
                for (const auto& p : cv.points) x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]), y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
            auto lo = [](double v) { return std::max(0.0, std::floor(v * 10 - 0.25) / 10); };
            auto hi = [](double v) { return std::min(1.0, std::ceil(v * 10 + 0.25) / 10); };
            chart.x_min = lo(x0), chart.x_max = hi(x1), chart.y_min = lo(y0), chart.y_max = hi(y1);
            o << "<figure class=\"half\">" << img(c.page.figure("detectability", "svg", render_svg(chart)), chart.title) << "</figure>";
        }
        o << "<p class=\"minor\">Each space's precision against its recall at every threshold of the node (means over colours; "
             "dashed: constant F); the six best by F at &theta; = " << fixed(shown, 3) << " in colour.</p>\n";
        first = last;
    }
    return true;
}

}  // namespace

Section detectability_section() {
    return {"detectability", "backproject", "the study's Table 2 and the rankings by F-measure", text, html};
}

}  // namespace chromasweep::report
