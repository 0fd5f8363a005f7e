// Every number the text report and the HTML page print is the view's: the
// reports rank, average and compare as the views do, one definition of each
// measure (pipeline/report/measures.hpp). Checked on a copy of the fixture
// database (tests/fixtures), against SQL over the views written here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "db/store.hpp"
#include "pipeline/registry/registry.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/html_report.hpp"
#include "pipeline/report/text_report.hpp"
#include "stages/colour/space.hpp"
#include "registry/fixture.hpp"

namespace chromasweep::report {
namespace {

using testing::TempDir;

const registry::Catalogue& catalogue() {
    static const registry::Catalogue c = [] {
        registry::Catalogue out;
        registry::register_stages(out);
        return out;
    }();
    return c;
}

// Rows of text from a query: its columns joined by '|'. A number is
// formatted as the reports format it (fixed, printf's rounding, not SQLite's),
// with the digits its column's name ends in: "f_measure AS v3" gives 0.933.
std::vector<std::string> rows(db::Database& d, const std::string& sql) {
    std::vector<std::string> out;
    db::Statement st(d, sql);
    while (st.step()) {
        std::string r;
        for (int i = 0; i < st.column_count(); ++i) {
            const std::string name = st.column_name(i);
            const bool number = name.size() == 2 && name[0] == 'v' && std::isdigit(static_cast<unsigned char>(name[1]));
            r += (i ? "|" : "") + (number && !st.is_null(i) ? fixed(st.column_double(i), name[1] - '0') : st.column_text(i));
        }
        out.push_back(r);
    }
    return out;
}

// The fields of a row of rows().
std::vector<std::string> fields(const std::string& row) {
    std::vector<std::string> out;
    std::size_t i = 0;
    for (std::size_t bar; (bar = row.find('|', i)) != std::string::npos; i = bar + 1) out.push_back(row.substr(i, bar - i));
    out.push_back(row.substr(i));
    return out;
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
}

// A text table's cells: runs of two or more spaces separate them.
std::vector<std::string> cells_of(const std::string& line) {
    std::vector<std::string> out;
    std::size_t i = 0;
    while (i < line.size()) {
        const std::size_t gap = line.find("  ", i);
        out.push_back(line.substr(i, gap == std::string::npos ? std::string::npos : gap - i));
        if (gap == std::string::npos) break;
        i = line.find_first_not_of(' ', gap);
    }
    return out;
}

// The lines after the one starting with `heading`, up to a blank line.
std::vector<std::string> block_after(const std::vector<std::string>& lines, const std::string& heading) {
    std::vector<std::string> out;
    bool in = false;
    for (const auto& l : lines) {
        if (in && l.empty()) break;
        if (in) out.push_back(l);
        if (l.rfind(heading, 0) == 0) in = true;
    }
    return out;
}

// The contents of every <tag ...>...</tag> in html after `from`.
std::vector<std::string> elements(const std::string& html, const std::string& open, const std::string& close) {
    std::vector<std::string> out;
    for (std::size_t at = html.find(open); at != std::string::npos; at = html.find(open, at)) {
        const std::size_t start = html.find('>', at) + 1, end = html.find(close, start);
        out.push_back(html.substr(start, end - start));
        at = end;
    }
    return out;
}

std::string html_escaped(std::string s) {
    std::string out;
    for (char c : s) out += c == '\'' ? std::string("&#39;") : std::string(1, c);
    return out;
}

class Reports : public ::testing::Test {
protected:
    Reports() : dir_("reports"), path_(testing::previous_version_copy(dir_)), db_(path_, ro()) {}
    static db::OpenOptions ro() {
        db::OpenOptions o;
        o.read_only = true;
        return o;
    }
    std::string text(const std::string& what) {
        std::ostringstream out;
        run_report({path_, what, "", "", 3, ""}, catalogue().reports, out);
        return out.str();
    }
    const std::string& page() {
        if (page_.empty()) {
            const auto r = write_html_report({path_, (dir_.path() / "page").string(), ""}, catalogue().reports);
            std::ifstream in(r.index);
            std::stringstream s;
            s << in.rdbuf();
            page_ = s.str();
        }
        return page_;
    }
    std::string label_sql() const { return kSpaceLabelSql; }
    TempDir dir_;
    std::string path_;
    db::Database db_;
    std::string page_;
};

const char* kMeasures[] = {"recall", "precision", "f_measure"};

// The top three configurations of a colour by a measure, as the views rank
// them (equal ones by space name, original first), and the best's score.
std::vector<std::string> top3(db::Database& d, const std::string& label_sql, const std::string& colour, const std::string& measure) {
    return rows(d, "SELECT " + label_sql + ", " + measure + " AS v3 FROM detectability_by_colour WHERE colour = '" + colour + "' AND " + measure +
                       " IS NOT NULL ORDER BY " + measure + " DESC, space, normalised LIMIT 3");
}

TEST_F(Reports, DetectabilityTextPrintsTheViewsNumbers) {
    const auto lines = lines_of(text("detectability"));
    const auto table = block_after(lines, "colour  recall");
    ASSERT_EQ(table.size(), 12u);
    for (const std::string& line : table) {
        const auto c = cells_of(line);
        ASSERT_EQ(c.size(), 4u) << line;
        for (int m = 0; m < 3; ++m) {
            const auto top = top3(db_, label_sql(), c[0], kMeasures[m]);
            ASSERT_FALSE(top.empty());
            std::string want;
            for (const auto& t : top) want += (want.empty() ? "" : ", ") + t.substr(0, t.find('|'));
            want += " (" + top[0].substr(top[0].find('|') + 1) + ")";
            EXPECT_EQ(c[static_cast<std::size_t>(m) + 1], want) << c[0] << " by " << kMeasures[m];
        }
    }
    // The combined ranking: the last column, label and scores, in the view's order.
    const auto ranking = block_after(lines, "rank  original");
    const auto want = rows(db_, "SELECT label, f_measure AS v3, recall AS v2, precision AS v2, ap AS v2 FROM detectability_ranking "
                                "ORDER BY f_measure DESC, space, normalised");
    ASSERT_EQ(ranking.size(), want.size());
    for (std::size_t i = 0; i < ranking.size(); ++i) {
        const auto c = cells_of(ranking[i]);
        const auto w = fields(want[i]);
        ASSERT_GE(c.size(), 3u);
        EXPECT_EQ(c[c.size() - 2] + "|" + c.back(), w[0] + "|" + w[1] + " (R " + w[2] + " P " + w[3] + " AP " + w[4] + ")") << "rank " << i + 1;
        EXPECT_EQ(c[0], std::to_string(i + 1));
    }
}

TEST_F(Reports, DetectabilityPagePrintsTheViewsNumbers) {
    const std::string& html = page();
    const auto colour_rows = elements(html, "<tr data-colour=", "</tr>");
    ASSERT_EQ(colour_rows.size(), 12u);
    std::vector<std::string> codes;
    for (std::size_t at = html.find("<tr data-colour=\""); at != std::string::npos; at = html.find("<tr data-colour=\"", at + 1)) {
        const std::size_t start = at + std::string("<tr data-colour=\"").size();
        codes.push_back(html.substr(start, html.find('"', start) - start));
    }
    ASSERT_EQ(codes.size(), colour_rows.size());
    for (std::size_t r = 0; r < colour_rows.size(); ++r) {
        const std::string& row = colour_rows[r];
        const std::string& code = codes[r];
        const auto cells = elements(row, "<td", "</td>");
        ASSERT_EQ(cells.size(), 4u) << row;
        // The group tied with the best by F: the best first, out of every configuration with a score.
        const auto first = top3(db_, label_sql(), code, "f_measure").at(0);
        const auto configs = rows(db_, "SELECT count(*) FROM detectability_by_colour WHERE colour = '" + code + "' AND f_measure IS NOT NULL").at(0);
        EXPECT_EQ(cells[3].rfind(html_escaped(first.substr(0, first.find('|'))), 0), 0u) << cells[3];
        EXPECT_NE(cells[3].find(" of " + configs + ")"), std::string::npos) << cells[3];
        const char* order[] = {"f_measure", "recall", "precision"};
        for (int m = 0; m < 3; ++m) {
            std::string want;
            for (const auto& t : top3(db_, label_sql(), code, order[m]))
                want += (want.empty() ? "" : "<br>") + html_escaped(t.substr(0, t.find('|'))) + " <span class=\"v\">" + t.substr(t.find('|') + 1) + "</span>";
            EXPECT_EQ(cells[static_cast<std::size_t>(m)], want) << code << " by " << order[m];
        }
    }
    const auto best = fields(rows(db_, "SELECT label, f_measure AS v3 FROM detectability_ranking ORDER BY f_measure DESC, space, normalised LIMIT 1").at(0));
    const std::string glance = elements(html, "<div class=\"glance\"", "</div>").at(0);
    EXPECT_NE(glance.find("best " + html_escaped(best[0]) + " (F " + best[1] + ")"), std::string::npos) << glance;
}

TEST_F(Reports, DiscriminabilityTextAndPagePrintTheViewsNumbers) {
    const auto lines = lines_of(text("discriminability"));
    const auto ranking = block_after(lines, "rank  original");
    const auto want = rows(db_, "SELECT label, silhouette_em AS v3, silhouette_gt AS v3, ari AS v2, nmi AS v2, silhouette_em AS v4 FROM discriminability "
                                "ORDER BY round(silhouette_em, 12) DESC, space, normalised");
    ASSERT_EQ(ranking.size(), want.size());
    ASSERT_GE(want.size(), 3u);
    std::string top;
    for (std::size_t i = 0; i < ranking.size(); ++i) {
        const auto c = cells_of(ranking[i]);
        const auto w = fields(want[i]);
        EXPECT_EQ(c[c.size() - 2] + "|" + c.back(), w[0] + "|" + w[1] + " (GT " + w[2] + " ARI " + w[3] + " NMI " + w[4] + ")") << "rank " << i + 1;
        if (i < 3) top += (top.empty() ? "" : ", ") + w[0] + " " + w[5];
    }
    EXPECT_NE(std::find(lines.begin(), lines.end(), "  combined   " + top), lines.end()) << top;

    const std::string& html = page();
    const auto tables = elements(html, "<table class=\"grid top3\"><caption>The three best spaces by the EM", "</table>");
    ASSERT_EQ(tables.size(), 1u);
    auto ranks = elements(tables[0], "<tr><th>", "</tr>");
    ranks.erase(ranks.begin());  // the heading
    const auto html_want = rows(db_, "SELECT label, silhouette_em AS v3, silhouette_gt AS v3, ari AS v3, nmi AS v3 "
                                     "FROM discriminability ORDER BY round(silhouette_em, 12) DESC, space, normalised LIMIT 3");
    ASSERT_EQ(ranks.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
        const auto cells = elements(ranks[k], "<td", "</td>");
        ASSERT_EQ(cells.size(), 3u);
        const auto w = fields(html_want[k]);
        EXPECT_EQ(cells[2], html_escaped(w[0]) + " <span class=\"v\">" + w[1] + "</span> <span class=\"minor\">(GT " + w[2] + ", ARI " + w[3] +
                                ", NMI " + w[4] + ")</span>")
            << "combined, rank " << k + 1;
    }
}

TEST_F(Reports, SearchTextAndPagePrintTheViewsNumbers) {
    const auto lines = lines_of(text("search"));
    const auto average = block_after(lines, "Average over targets");
    const auto by_space = rows(db_, "SELECT label, mean_time AS v1, mean_looks AS v1, 100 * cue_on_target AS v0 FROM search_by_space ORDER BY mean_time, label");
    ASSERT_EQ(by_space.size(), 4u);
    for (std::size_t i = 0; i < by_space.size(); ++i) {
        const auto w = fields(by_space[i]);
        std::string label = w[0];
        label.resize(10, ' ');
        EXPECT_EQ(average.at(i), "  " + std::to_string(i + 1) + ". " + label + " " + w[1] + " s, " + w[2] + " looks" +
                                     (w[3].empty() ? "" : ", " + w[3] + " % of the cue on the target"));
    }
    // The gains: the best colour space against the worst and against no colour.
    const auto times = rows(db_, "SELECT label, mean_time FROM search_by_space ORDER BY mean_time, label");
    std::vector<std::pair<std::string, double>> spaces;
    double none = 0;
    for (const auto& r : times) {
        const auto w = fields(r);
        if (w[0] == "no colour") none = std::stod(w[1]);
        else spaces.emplace_back(w[0], std::stod(w[1]));
    }
    const auto& [best, b] = spaces.front();
    const auto& [worst, t] = spaces.back();
    const std::string against_none = fixed(100 * (none - b) / none, 1);
    for (const std::string& line : {"Best space (" + best + ") against the worst (" + worst + "): " + fixed(100 * (t - b) / t, 1) + " % less time",
                                    "Best space (" + best + ") against no colour: " + against_none + " % less time"})
        EXPECT_NE(std::find(lines.begin(), lines.end(), line), lines.end()) << line;
    // Per target: every configuration's mean and best (and how many trials
    // found it, if not all), the view's, in its order.
    for (const std::string target : {"red can", "blue cup"}) {
        std::string per_target;
        for (const auto& r : rows(db_, "SELECT label, mean_time AS v0, best_time AS v0, found, trials FROM search WHERE target = '" + target +
                                           "' ORDER BY mean_time, label")) {
            const auto w = fields(r);
            per_target += (per_target.empty() ? "" : ", ") + w[0] + " " + w[1] + " (" + (w[2].empty() ? "-" : w[2]) +
                          (w[3] != w[4] ? ", " + w[3] + "/" + w[4] + " found" : "") + ")";
        }
        std::string name = target;
        name.resize(8, ' ');
        EXPECT_NE(std::find(lines.begin(), lines.end(), name + "  " + per_target), lines.end()) << per_target;
    }

    const std::string& html = page();
    const auto total = elements(html, "<tr class=\"total\"><th>average</th>", "</tr>");
    ASSERT_EQ(total.size(), 1u);
    const auto cells = elements(total[0], "<td", "</td>");
    ASSERT_EQ(cells.size(), 4u);
    auto cell = [&](std::size_t k) {
        const auto w = fields(by_space[k]);
        return html_escaped(w[0]) + " <span class=\"v\">" + w[1] + "</span>";
    };
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(cells[k], cell(k));
    EXPECT_EQ(cells[3], cell(by_space.size() - 1));
    EXPECT_NE(html.find("against no colour: <b>" + against_none + " %</b>"), std::string::npos);
}

TEST(SpaceLabels, TheSqlRuleIsTheCxxRule) {
    db::Database d(":memory:");
    std::vector<std::pair<std::string, bool>> cases{{"none", false}};
    for (const auto& s : catalogue().stages.find("convert")->param("space")->choices) cases.push_back({s, false}), cases.push_back({s, true});
    ASSERT_EQ(cases.size(), 1u + 2u * kSpaceCount);
    for (const auto& [space, normalised] : cases) {
        db::Statement st(d, std::string("SELECT ") + kSpaceLabelSql + " FROM (SELECT ? AS space, ? AS normalised)");
        st.bind(1, space).bind(2, std::int64_t{normalised});
        ASSERT_TRUE(st.step());
        EXPECT_EQ(st.column_text(0), space_label(space, normalised));
    }
    EXPECT_EQ(space_label("XYZ", true), "XYZ'");
    EXPECT_EQ(space_label("none", false), "no colour");
}

}  // namespace
}  // namespace chromasweep::report
