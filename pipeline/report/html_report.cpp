#include "pipeline/report/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>

#include "db/sqlite.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/sample_maps.hpp"
#include "pipeline/report/svg.hpp"
#include "stages/colour/groups.hpp"
#include "stages/colour/space.hpp"
#include "stages/search/office.hpp"

#ifndef CHROMASWEEP_VERSION
#define CHROMASWEEP_VERSION "unknown"
#endif

namespace fs = std::filesystem;

namespace chromasweep::report {
namespace {

std::string h(std::string_view s) { return escape_xml(s); }

// A file-name-safe form of a name: letters, digits, '-' and '_' kept, the rest '_'.
std::string slug(std::string_view s) {
    std::string out;
    for (char ch : s) out += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' ? ch : '_';
    return out;
}

std::string label_of(const std::string& space, bool normalised) { return space == "none" ? "no colour" : space + (normalised ? "'" : ""); }

int space_order(const std::string& name) {
    const auto s = find_space(name);
    return s ? static_cast<int>(*s) : 1000;
}

std::string colour_name(const std::string& code) {
    for (const auto& g : kGroups)
        if (g.code == code) return std::string(g.name);
    return code;
}

int colour_order(const std::string& code) {
    // The traditional wheel's order, red first.
    static const char* wheel[] = {"r", "or", "o", "yo", "y", "gy", "g", "bg", "b", "vb", "v", "rv"};
    for (int i = 0; i < 12; ++i)
        if (code == wheel[i]) return i;
    return 12;
}

std::string swatch(const std::string& code) {
    for (const auto& g : kGroups)
        if (g.code == code) {
            char buf[96];
            std::snprintf(buf, sizeof buf, "<span class=\"sw\" style=\"background:rgb(%d,%d,%d)\"></span>", g.srgb[0], g.srgb[1], g.srgb[2]);
            return buf;
        }
    return "";
}

class Page {
public:
    Page(fs::path dir, std::string experiment) : dir_(std::move(dir)), prefix_(slug(experiment)) {}
    // Writes a figure file and returns its name (relative to the page).
    std::string figure(const std::string& section, const std::string& ext, const std::string& content) {
        const std::string name = figure_path(section, ext);
        write(dir_ / name, content);
        return name;
    }
    // The next figure's name (recorded as written); the caller writes the file.
    std::string figure_path(const std::string& section, const std::string& ext) {
        const std::string name = prefix_ + "-" + section + "-" + std::to_string(++count_[section]) + "." + ext;
        files_.push_back((dir_ / name).string());
        return name;
    }
    static void write(const fs::path& p, const std::string& content) {
        std::ofstream f(p, std::ios::binary);
        f << content;
        if (!f) throw std::runtime_error(p.string() + ": cannot write");
    }
    const std::vector<std::string>& files() const { return files_; }
    const fs::path& dir() const { return dir_; }

private:
    fs::path dir_;
    std::string prefix_;
    std::map<std::string, int> count_;
    std::vector<std::string> files_;
};

std::string img(const std::string& file, const std::string& alt) { return "<img src=\"" + h(file) + "\" alt=\"" + h(alt) + "\">"; }

// ---- header ---------------------------------------------------------------

struct Experiment {
    std::int64_t id = 0;
    std::string name, manifest, manifest_path, status, submitted;
};

// The experiment's name, description, headlines (`glance`), runs, jobs and manifest.
void header_section(db::Database& d, const Experiment& e, const std::vector<std::string>& glance, std::ostringstream& o) {
    std::string description;
    const nlohmann::json m = nlohmann::json::parse(e.manifest, nullptr, false);
    if (m.is_object() && m.contains("description") && m["description"].is_string()) description = m["description"].get<std::string>();
    o << "<h2 id=\"" << h(slug(e.name)) << "\">Experiment " << h(e.name) << "</h2>\n";
    if (!description.empty()) o << "<p class=\"desc\">" << h(description) << "</p>\n";
    if (!glance.empty()) {
        o << "<div class=\"glance\"><h3>At a glance</h3><ul>";
        for (const auto& g : glance) o << "<li>" << g << "</li>";
        o << "</ul></div>\n";
    }
    o << "<table class=\"facts\"><tr><th>manifest</th><td><code>" << h(e.manifest_path) << "</code></td></tr>"
      << "<tr><th>status</th><td>" << h(e.status) << ", submitted " << h(e.submitted) << "</td></tr>"
      << "<tr><th>software</th><td>chromasweep " << h(CHROMASWEEP_VERSION) << "</td></tr>";
    {
        db::Statement st(d, "SELECT count(*), coalesce(sum(executed), 0), coalesce(sum(cached), 0), coalesce(sum(failed), 0), "
                            "coalesce(sum((julianday(finished_at) - julianday(started_at)) * 86400.0), 0), min(started_at), max(finished_at), "
                            "max(threads) FROM runs WHERE experiment_id=?");
        st.bind(1, e.id);
        if (st.step())
            o << "<tr><th>runs</th><td>" << st.column_int(0) << " (" << st.column_int(1) << " jobs executed, " << st.column_int(2) << " cached, "
              << st.column_int(3) << " failed), " << fixed(st.column_double(4), 1) << " s wall on up to " << st.column_int(7) << " threads"
              << (st.is_null(5) ? std::string() : ", " + st.column_text(5) + " to " + (st.is_null(6) ? std::string("(running)") : st.column_text(6)))
              << "</td></tr>";
    }
    o << "</table>\n<table class=\"grid\"><tr><th>stage</th><th>jobs</th><th>done</th><th>failed</th><th>skipped or pending</th>"
         "<th>CPU s</th></tr>\n";
    db::Statement st(d, "SELECT stage, count(*), sum(status = 'done'), sum(status = 'failed'), sum(status NOT IN ('done', 'failed')), "
                        "coalesce(sum(seconds), 0) FROM job_overview WHERE experiment=? GROUP BY stage ORDER BY min(rowid)");
    st.bind(1, e.name);
    std::int64_t jobs = 0;
    double cpu = 0;
    while (st.step()) {
        o << "<tr><td>" << h(st.column_text(0)) << "</td><td>" << st.column_int(1) << "</td><td>" << st.column_int(2) << "</td><td>" << st.column_int(3)
          << "</td><td>" << st.column_int(4) << "</td><td>" << fixed(st.column_double(5), 1) << "</td></tr>\n";
        jobs += st.column_int(1);
        cpu += st.column_double(5);
    }
    o << "<tr class=\"total\"><td>all</td><td>" << jobs << "</td><td colspan=\"3\"></td><td>" << fixed(cpu, 1) << "</td></tr></table>\n";
    o << "<details><summary>manifest</summary><pre>" << h(m.is_object() ? m.dump(2) : e.manifest) << "</pre></details>\n";
}

// ---- detectability --------------------------------------------------------

struct Score {
    std::string space, label, colour;
    bool normalised = false;
    double theta = 0, recall = 0, precision = 0, f = 0, ap = 0;
};

// Each section adds its headline to `glance` (HTML), shown under the
// experiment's header: which space wins, at a glance.
void detectability_section(db::Store& store, const Experiment& e, Page& page, std::ostringstream& o,
                           std::vector<std::string>& sections, std::vector<std::string>& glance) {
    db::Database& d = store.db();
    if (!has_view(d, "detectability_by_colour")) return;
    // One pass over detectability_by_colour (the costly view: it
    // aggregates every detection row); the ranking is its mean over colours,
    // as the detectability_ranking view defines it (SQL's avg: NULLs left out).
    std::map<std::string, std::vector<Score>> ranking, by_colour;  // node -> rows
    {
        db::Statement st(d, "SELECT node, theta, space, normalised, colour, recall, precision, f_measure, ap FROM detectability_by_colour "
                            "WHERE experiment=? ORDER BY node, theta, colour, f_measure DESC");
        st.bind(1, e.name);
        auto value = [&](int i) { return st.is_null(i) ? std::nan("") : st.column_double(i); };
        while (st.step())
            by_colour[st.column_text(0)].push_back({st.column_text(2), label_of(st.column_text(2), st.column_int(3) != 0), st.column_text(4),
                                                    st.column_int(3) != 0, st.column_double(1), value(5), value(6), value(7), value(8)});
    }
    if (by_colour.empty()) return;
    for (const auto& [node, rows] : by_colour) {
        struct Sum {
            double r = 0, p = 0, f = 0, ap = 0;
            int nr = 0, np = 0, nf = 0, nap = 0;
        };
        std::map<std::tuple<double, std::string, bool>, Sum> sums;
        for (const Score& c : rows) {
            Sum& x = sums[{c.theta, c.space, c.normalised}];
            if (!std::isnan(c.recall)) x.r += c.recall, ++x.nr;
            if (!std::isnan(c.precision)) x.p += c.precision, ++x.np;
            if (!std::isnan(c.f)) x.f += c.f, ++x.nf;
            if (!std::isnan(c.ap)) x.ap += c.ap, ++x.nap;
        }
        auto mean = [](double sum, int n) { return n ? sum / n : std::nan(""); };
        std::vector<Score>& out = ranking[node];
        for (const auto& [k, x] : sums)
            out.push_back({std::get<1>(k), label_of(std::get<1>(k), std::get<2>(k)), "", std::get<2>(k), std::get<0>(k), mean(x.r, x.nr), mean(x.p, x.np),
                           mean(x.f, x.nf), mean(x.ap, x.nap)});
        std::stable_sort(out.begin(), out.end(), [](const Score& x, const Score& y) { return x.theta != y.theta ? x.theta < y.theta : x.f > y.f; });
    }
    sections.push_back(e.name + ": detectability");
    o << "<h3 id=\"" << h(slug(e.name)) << "-detectability\">Detectability: histogram backprojection</h3>\n"
         "<p>Recall, precision and F (micro: pixels summed over images, the four bin counts averaged, as the study does) of each colour's "
         "template backprojected over every image; a pixel is detected where h / max h &ge; &theta;. Scores averaged over the colours present.</p>\n";
    for (const auto& [node, rows] : ranking) {
        std::set<double> thetas;
        for (const auto& r : rows) thetas.insert(r.theta);
        // Bars, tables and samples at one threshold: the stage's default 0.1
        // or the nearest; every threshold is in the precision-recall curves.
        const double shown = *std::min_element(thetas.begin(), thetas.end(), [](double x, double y) { return std::abs(x - 0.1) < std::abs(y - 0.1); });
        {
            const double theta = shown;
            o << "<h4>Node <code>" << h(node) << "</code>, &theta; = " << fixed(theta, 3);
            if (thetas.size() > 1) o << " (of " << thetas.size() << " thresholds; all of them in the precision-recall curves below)";
            o << "</h4>\n";
            std::vector<Score> at;
            for (const auto& r : rows)
                if (r.theta == theta) at.push_back(r);
            for (int group = 0; group < 3; ++group) {
                BarChart c;
                c.title = std::string(group == 0 ? "Original spaces" : group == 1 ? "Normalised spaces" : "All spaces, by F") + " (node " + node + ")";
                c.y_label = "score";
                c.y_max = 1;
                c.series = {{"recall", palette(0), {}}, {"precision", palette(1), {}}, {"F", palette(2), {}}};
                std::vector<Score> pick;
                for (const auto& r : at)
                    if (group == 2 || r.normalised == (group == 1)) pick.push_back(r);
                if (pick.empty()) continue;
                if (group < 2)  // the study's Table 1 order (RGB first), as the spaces are numbered
                    std::sort(pick.begin(), pick.end(), [](const Score& a, const Score& b) { return space_order(a.space) < space_order(b.space); });
                for (const auto& r : pick) {
                    c.categories.push_back(r.label);
                    c.series[0].values.push_back(r.recall);
                    c.series[1].values.push_back(r.precision);
                    c.series[2].values.push_back(r.f);
                }
                if (group == 2) c.width = 1400;
                o << "<figure>" << img(page.figure("detectability", "svg", render_svg(c)), c.title) << "</figure>\n";
            }
            // Table 2's shape: per colour, the top three spaces by F (all 42), recall and precision.
            std::map<std::string, std::vector<Score>> per;
            for (const auto& r : by_colour[node])
                if (r.theta == theta) per[r.colour].push_back(r);
            std::vector<std::string> colours;
            for (const auto& [code, v] : per) colours.push_back(code);
            std::sort(colours.begin(), colours.end(), [](const std::string& a, const std::string& b) { return colour_order(a) < colour_order(b); });
            {
                std::string line = "<b>Detectability</b> (node <code>" + h(node) + "</code>, &theta; = " + fixed(theta, 2) + "): best " +
                                   h(at.front().label) + " (F " + fixed(at.front().f, 3) + ")" + (colours.empty() ? "" : "; per colour: ");
                for (const auto& code : colours) {
                    const auto best = std::max_element(per[code].begin(), per[code].end(), [](const Score& x, const Score& y) { return x.f < y.f; });
                    line += "<span class=\"win\">" + swatch(code) + h(best->label) + "</span> ";
                }
                glance.push_back(line);
            }
            o << "<table class=\"grid top3\"><caption>Per colour: the three best spaces by F, by recall and by precision (Table 2's shape)</caption>"
                 "<tr><th>colour</th><th>by F</th><th>by recall</th><th>by precision</th></tr>\n";
            for (const auto& code : colours) {
                std::vector<Score> v = per[code];
                o << "<tr data-colour=\"" << h(code) << "\"><th>" << swatch(code) << h(colour_name(code)) << "</th>";
                for (int measure = 0; measure < 3; ++measure) {
                    auto value = [&](const Score& s) { return measure == 0 ? s.f : measure == 1 ? s.recall : s.precision; };
                    std::stable_sort(v.begin(), v.end(), [&](const Score& a, const Score& b) { return value(a) > value(b); });
                    o << "<td>";
                    for (std::size_t k = 0; k < v.size() && k < 3; ++k)
                        o << (k ? "<br>" : "") << h(v[k].label) << " <span class=\"v\">" << fixed(value(v[k]), 3) << "</span>";
                    o << "</td>";
                }
                o << "</tr>\n";
            }
            o << "</table>\n";
            // Sample images with their maps in the best and the worst space of each colour.
            std::vector<ColourPick> picks;
            for (const auto& code : colours) {
                std::vector<Score> v = per[code];
                std::sort(v.begin(), v.end(), [](const Score& a, const Score& b) { return a.f > b.f; });
                if (v.size() >= 2) picks.push_back({code, v.front().space, v.front().normalised, v.front().f, v.back().space, v.back().normalised, v.back().f});
            }
            if (!picks.empty()) {
                const std::vector<SampleRow> samples = sample_maps(store, e.name, node, theta, picks);
                if (!samples.empty()) {
                    o << "<table class=\"samples\"><caption>For each colour, the image in which its best space found most of its pixels, the colour's true "
                         "pixels, and its backprojection maps (white: h = max h) in the best and the worst space by F</caption>\n";
                    for (const auto& s : samples) {
                        const std::string file = page.figure_path("samples", "png");
                        write_sample_png((page.dir() / file).string(), s);
                        o << "<tr><th>" << swatch(s.colour) << h(colour_name(s.colour)) << "</th><td>" << img(file, "samples " + s.colour)
                          << "<div class=\"cap\">" << h(s.image_name) << " &middot; best " << h(label_of(s.best_space, s.best_normalised)) << " (F "
                          << fixed(s.best_f, 3) << ") &middot; worst " << h(label_of(s.worst_space, s.worst_normalised)) << " (F " << fixed(s.worst_f, 3)
                          << ")</div></td></tr>\n";
                    }
                    o << "</table>\n";
                }
            }
        }
        // Precision-recall: every space through the node's thetas.
        for (int group = 0; group < 2; ++group) {
            XYChart c;
            c.title = std::string("Precision-recall, ") + (group ? "normalised" : "original") + " spaces (node " + node + ", " +
                      std::to_string(thetas.size()) + (thetas.size() == 1 ? " theta)" : " thetas)");
            c.width = 680;
            c.x_label = "recall (mean over colours)";
            c.y_label = "precision (mean over colours)";
            c.iso_f = true;
            std::map<std::string, std::vector<std::pair<double, std::array<double, 2>>>> curve;
            std::vector<std::pair<double, std::string>> by_f;  // F at the threshold shown, to pick the curves drawn in colour
            for (const auto& r : rows)
                if (r.normalised == (group == 1)) {
                    curve[r.label].push_back({r.theta, {r.recall, r.precision}});
                    if (r.theta == shown) by_f.push_back({-r.f, r.label});
                }
            std::sort(by_f.begin(), by_f.end());
            constexpr std::size_t kColoured = 6;  // the best by F in colour, the rest grey
            for (std::size_t k = 0; k < by_f.size(); ++k) {
                auto& pts = curve[by_f[k].second];
                std::sort(pts.begin(), pts.end());
                Curve cv{by_f[k].second + " (F " + fixed(-by_f[k].first, 3) + ")", palette(k), {}, k >= kColoured};
                for (const auto& p : pts) cv.points.push_back(p.second);
                c.curves.push_back(std::move(cv));
            }
            if (c.curves.empty()) continue;
            // Axes zoomed to the points (synthetic scenes keep precision near
            // 1), on tenths, within [0, 1].
            double x0 = 1, x1 = 0, y0 = 1, y1 = 0;
            for (const auto& cv : c.curves)
                for (const auto& p : cv.points) x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]), y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
            auto lo = [](double v) { return std::max(0.0, std::floor(v * 10 - 0.25) / 10); };
            auto hi = [](double v) { return std::min(1.0, std::ceil(v * 10 + 0.25) / 10); };
            c.x_min = lo(x0), c.x_max = hi(x1), c.y_min = lo(y0), c.y_max = hi(y1);

            o << "<figure class=\"half\">" << img(page.figure("detectability", "svg", render_svg(c)), c.title) << "</figure>";
        }
        o << "<p class=\"minor\">Each space's precision against its recall at every threshold of the node (means over colours; "
             "dashed: constant F); the six best by F at &theta; = " << fixed(shown, 3) << " in colour.</p>\n";
    }
}

// ---- discriminability -----------------------------------------------------

void discriminability_section(db::Database& d, const Experiment& e, Page& page, std::ostringstream& o, std::vector<std::string>& sections,
                              std::vector<std::string>& glance) {
    if (!has_view(d, "discriminability")) return;
    struct Row {
        std::string label;
        bool normalised;
        double em, gt, ari, nmi;
        std::int64_t images;
    };
    std::map<std::pair<std::string, std::int64_t>, std::vector<Row>> blocks;
    db::Statement st(d, "SELECT node, bins, label, normalised, silhouette_em, silhouette_gt, ari, nmi, images FROM discriminability "
                        "WHERE experiment=? ORDER BY node, bins, silhouette_em DESC");
    st.bind(1, e.name);
    auto num = [&](int i) { return st.is_null(i) ? std::nan("") : st.column_double(i); };
    while (st.step())
        blocks[{st.column_text(0), st.column_int(1)}].push_back({st.column_text(2), st.column_int(3) != 0, num(4), num(5), num(6), num(7), st.column_int(8)});
    if (blocks.empty()) return;
    sections.push_back(e.name + ": discriminability");
    o << "<h3 id=\"" << h(slug(e.name)) << "-discriminability\">Discriminability: EM clustering</h3>\n<p>Each image's object colours clustered by EM into as many clusters as colours present; "
         "the silhouette of that clustering (EM) and of the true colour groups (ground truth), means over images.</p>\n";
    for (const auto& [key, rows] : blocks) {
        o << "<h4>Node <code>" << h(key.first) << "</code>, " << (key.second ? std::to_string(key.second) + " bins" : std::string("exact features"))
          << ", " << (rows.empty() ? 0 : rows.front().images) << " images</h4>\n";
        BarChart c;
        c.title = "Silhouettes, all spaces by the EM clustering's (node " + key.first + ")";
        c.y_label = "mean silhouette";
        c.y_min = std::min(0.0, [&] {
            double lo = 0;
            for (const auto& r : rows) lo = std::min({lo, std::isnan(r.em) ? 0 : r.em, std::isnan(r.gt) ? 0 : r.gt});
            return lo;
        }());
        c.y_max = 1;
        c.width = 1400;
        c.series = {{"EM clustering", palette(0), {}}, {"ground truth", palette(1), {}}};
        for (const auto& r : rows) {
            c.categories.push_back(r.label);
            c.series[0].values.push_back(r.em);
            c.series[1].values.push_back(r.gt);
        }
        o << "<figure>" << img(page.figure("discriminability", "svg", render_svg(c)), c.title) << "</figure>\n";
        if (!rows.empty())
            glance.push_back("<b>Discriminability</b> (node <code>" + h(key.first) + "</code>, " + std::to_string(key.second) + " bins): best " +
                             h(rows.front().label) + " (silhouette " + fixed(rows.front().em, 3) + ")");
        o << "<table class=\"grid top3\"><caption>The three best spaces by the EM clustering's silhouette (Table 3's shape), with ARI and NMI"
             "</caption><tr><th>rank</th><th>original</th><th>normalised</th><th>combined</th></tr>\n";
        std::vector<const Row*> orig, norm, all;
        for (const auto& r : rows) {
            all.push_back(&r);
            (r.normalised ? norm : orig).push_back(&r);
        }
        for (std::size_t k = 0; k < 3; ++k) {
            o << "<tr><th>" << (k + 1) << "</th>";
            for (const auto* list : {&orig, &norm, &all}) {
                o << "<td>";
                if (k < list->size()) {
                    const Row& r = *(*list)[k];
                    o << h(r.label) << " <span class=\"v\">" << fixed(r.em, 3) << "</span> <span class=\"minor\">(GT " << fixed(r.gt, 3) << ", ARI "
                      << fixed(r.ari, 3) << ", NMI " << fixed(r.nmi, 3) << ")</span>";
                }
                o << "</td>";
            }
            o << "</tr>\n";
        }
        o << "</table>\n";
    }
}

// ---- search ---------------------------------------------------------------

void search_section(db::Database& d, const Experiment& e, Page& page, std::ostringstream& o, std::vector<std::string>& sections,
                    std::vector<std::string>& glance) {
    if (!has_view(d, "search")) return;
    struct Row {
        std::string target, label;
        double mean, best;
        std::int64_t trials, found;
    };
    std::map<std::string, std::vector<Row>> nodes;
    db::Statement st(d, "SELECT node, target, label, mean_time, best_time, trials, found FROM search WHERE experiment=? ORDER BY node, target, mean_time");
    st.bind(1, e.name);
    while (st.step())
        nodes[st.column_text(0)].push_back(
            {st.column_text(1), st.column_text(2), st.column_double(3), st.is_null(4) ? std::nan("") : st.column_double(4), st.column_int(5), st.column_int(6)});
    if (nodes.empty()) return;
    sections.push_back(e.name + ": search");
    o << "<h3 id=\"" << h(slug(e.name)) << "-search\">Active visual search</h3>\n<p>Time for the simulated robot to find each target (travel, turning and 1 s a look; a trial not found "
         "counts its time cap), guided by the target's colour in each space; <i>no colour</i> is the unguided baseline.</p>\n";
    for (const auto& [node, rows] : nodes) {
        std::map<std::string, std::pair<double, int>> avg;
        std::int64_t trials = 0, found = 0;
        for (const auto& r : rows) {
            avg[r.label].first += r.mean, ++avg[r.label].second;
            trials += r.trials, found += r.found;
        }
        std::vector<std::pair<double, std::string>> ranked;
        for (const auto& [label, a] : avg) ranked.push_back({a.first / a.second, label});
        std::sort(ranked.begin(), ranked.end());
        o << "<h4>Node <code>" << h(node) << "</code>: " << trials << " trials, " << found << " found</h4>\n";
        BarChart c;
        c.title = "Mean search time, averaged over targets (node " + node + ")";
        c.y_label = "seconds";
        c.width = 700;
        c.series = {{"mean time", palette(0), {}}};
        for (const auto& [mean, label] : ranked) c.categories.push_back(label), c.series[0].values.push_back(mean);
        o << "<figure class=\"half\">" << img(page.figure("search", "svg", render_svg(c)), c.title) << "</figure>";
        BarChart t;
        t.title = "Mean search time per target (node " + node + ")";
        t.y_label = "seconds";
        std::vector<std::string> targets;
        for (const auto& info : search::target_infos())
            for (const auto& r : rows)
                if (r.target == info.name && std::find(targets.begin(), targets.end(), r.target) == targets.end()) targets.push_back(r.target);
        t.categories = targets;
        for (std::size_t s = 0; s < ranked.size(); ++s) {
            Series series{ranked[s].second, palette(s), {}};
            for (const auto& target : targets) {
                double v = std::nan("");
                for (const auto& r : rows)
                    if (r.target == target && r.label == ranked[s].second) v = r.mean;
                series.values.push_back(v);
            }
            t.series.push_back(std::move(series));
        }
        o << "<figure>" << img(page.figure("search", "svg", render_svg(t)), t.title) << "</figure>\n";
        o << "<table class=\"grid top3\"><caption>Per target: spaces by mean time, best trial's time in brackets (Table 4's shape)</caption>"
             "<tr><th>target</th><th>1</th><th>2</th><th>3</th><th>last</th></tr>\n";
        for (const auto& target : targets) {
            std::vector<const Row*> v;
            for (const auto& r : rows)
                if (r.target == target) v.push_back(&r);
            o << "<tr data-target=\"" << h(target) << "\"><th>" << h(target) << "</th>";
            auto cell = [&](const Row& r) {
                return h(r.label) + " <span class=\"v\">" + fixed(r.mean, 1) + "</span>" +
                       (std::isnan(r.best) ? std::string() : " <span class=\"minor\">(" + fixed(r.best, 1) + ")</span>");
            };
            for (std::size_t k = 0; k < 3; ++k) o << "<td>" << (k < v.size() ? cell(*v[k]) : std::string()) << "</td>";
            o << "<td>" << (v.size() > 3 ? cell(*v.back()) : std::string()) << "</td></tr>\n";
        }
        o << "<tr class=\"total\"><th>average</th>";
        for (std::size_t k = 0; k < 3; ++k)
            o << "<td>" << (k < ranked.size() ? h(ranked[k].second) + " <span class=\"v\">" + fixed(ranked[k].first, 1) + "</span>" : std::string()) << "</td>";
        o << "<td>" << (ranked.size() > 3 ? h(ranked.back().second) + " <span class=\"v\">" + fixed(ranked.back().first, 1) + "</span>" : std::string())
          << "</td></tr></table>\n";
        std::vector<std::pair<double, std::string>> spaces;
        double none = std::nan("");
        for (const auto& x : ranked) {
            if (x.second == "no colour") none = x.first;
            else spaces.push_back(x);
        }
        if (spaces.size() > 1)
            o << "<p>Best space (" << h(spaces.front().second) << ") against the worst (" << h(spaces.back().second) << "): <b>"
              << fixed(100 * (spaces.back().first - spaces.front().first) / spaces.back().first, 1) << " %</b> less time";
        if (!spaces.empty() && !std::isnan(none))
            o << (spaces.size() > 1 ? "; against no colour: <b>" : "<p>Against no colour: <b>") << fixed(100 * (none - spaces.front().first) / none, 1)
              << " %</b> less time";
        if (!spaces.empty()) {
            o << ". Paired intervals: <code>chromasweep report --db DB search</code>.</p>\n";
            glance.push_back("<b>Visual search</b> (node <code>" + h(node) + "</code>): fastest " + h(spaces.front().second) + " (" +
                             fixed(spaces.front().first, 1) + " s on average" +
                             (std::isnan(none) ? std::string() : ", " + fixed(100 * (none - spaces.front().first) / none, 0) + " % less than no colour") + ")");
        }
    }
}

const char* kStyle = R"(
body { font-family: Helvetica, Arial, sans-serif; margin: 24px auto; max-width: 1440px; color: #222; padding: 0 16px; }
h1 { font-size: 26px; margin-bottom: 4px; } h2 { border-bottom: 2px solid #333; padding-bottom: 4px; margin-top: 40px; }
h3 { margin-top: 28px; } h4 { margin: 18px 0 6px; color: #444; }
p.desc, p.lead { max-width: 900px; line-height: 1.45; }
figure { margin: 8px 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figure.half { display: inline-block; vertical-align: top; margin-right: 12px; }
table { border-collapse: collapse; margin: 10px 0 18px; font-size: 13px; }
table.grid td, table.grid th { border: 1px solid #ccc; padding: 4px 8px; text-align: left; vertical-align: top; }
table.grid tr:nth-child(even) td { background: #f7f7f7; }
table.facts th { text-align: left; padding-right: 14px; color: #555; font-weight: normal; }
caption { text-align: left; font-weight: bold; padding: 4px 0; }
.v { font-weight: bold; font-variant-numeric: tabular-nums; } .minor { color: #666; font-size: 12px; }
.sw { display: inline-block; width: 12px; height: 12px; margin-right: 6px; border: 1px solid #999; vertical-align: -1px; }
tr.total td, tr.total th { border-top: 2px solid #666; font-weight: bold; }
table.samples img { max-width: 100%; } .cap { color: #555; font-size: 12px; margin-top: 2px; }
nav a { margin-right: 14px; }
div.glance { background: #f3f7fb; border-left: 4px solid #0072B2; padding: 4px 16px; margin: 12px 0; }
div.glance li { margin: 6px 0; line-height: 1.6; } .win { white-space: nowrap; margin-right: 8px; } pre { background: #f5f5f5; padding: 10px; overflow-x: auto; font-size: 12px; }
)";

}  // namespace

HtmlReportResult write_html_report(const HtmlReportArgs& a) {
    if (!fs::exists(a.db)) throw std::runtime_error(a.db + ": no such database");
    db::Store store(a.db, db::Store::Mode::ReadOnly);  // read-only: a report never changes results
    db::Database& d = store.db();
    std::vector<Experiment> experiments;
    {
        db::Statement st(d, "SELECT id, name, manifest, manifest_path, status, submitted_at FROM experiments ORDER BY id");
        while (st.step()) experiments.push_back({st.column_int(0), st.column_text(1), st.column_text(2), st.column_text(3), st.column_text(4), st.column_text(5)});
    }
    if (experiments.empty()) throw std::runtime_error(a.db + ": no experiments in this database (submit a manifest first)");
    if (!a.experiment.empty()) {
        std::string known;
        for (const auto& e : experiments) known += (known.empty() ? "" : ", ") + e.name;
        std::erase_if(experiments, [&](const Experiment& e) { return e.name != a.experiment; });
        if (experiments.empty()) throw std::runtime_error(a.db + ": no experiment '" + a.experiment + "' (known: " + known + ")");
    }
    std::error_code ec;
    fs::create_directories(a.out, ec);
    if (ec || !fs::is_directory(a.out)) throw std::runtime_error(a.out + ": cannot create the report directory" + (ec ? " (" + ec.message() + ")" : ""));
    HtmlReportResult result;
    std::ostringstream body;
    for (const auto& e : experiments) {
        Page page(a.out, e.name);
        std::ostringstream sections;
        std::vector<std::string> glance;
        detectability_section(store, e, page, sections, result.sections, glance);
        discriminability_section(d, e, page, sections, result.sections, glance);
        search_section(d, e, page, sections, result.sections, glance);
        header_section(d, e, glance, body);
        body << sections.str();
        result.figures.insert(result.figures.end(), page.files().begin(), page.files().end());
    }
    std::ostringstream o;
    o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>chromasweep report: " << h(fs::path(a.db).filename().string())
      << "</title><style>" << kStyle << "</style></head><body>\n<h1>chromasweep: which colour space finds my object best?</h1>\n"
      << "<p class=\"lead\">Results database <code>" << h(a.db) << "</code>, chromasweep " << h(CHROMASWEEP_VERSION)
      << ". The study reproduced: Rasouli &amp; Tsotsos, <i>The Effect of Color Space Selection on Detectability and Discriminability of Colored "
         "Objects</i>.</p>\n<nav>";
    for (const auto& e : experiments) o << "<a href=\"#" << h(slug(e.name)) << "\">" << h(e.name) << "</a>";
    o << "</nav>\n" << body.str() << "</body></html>\n";
    result.index = (fs::path(a.out) / "index.html").string();
    Page::write(result.index, o.str());
    return result;
}

}  // namespace chromasweep::report
