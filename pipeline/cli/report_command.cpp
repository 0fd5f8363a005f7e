#include "pipeline/cli/report_command.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <map>
#include <sstream>
#include <vector>

#include "db/sqlite.hpp"
#include "stages/colour/groups.hpp"

namespace chromasweep::cli {
namespace {

std::string fixed(double v, int digits = 3) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

bool has_view(db::Database& d, const std::string& name) {
    db::Statement st(d, "SELECT 1 FROM sqlite_master WHERE type='view' AND name=?");
    st.bind(1, name);
    return st.step();
}

struct Section {
    std::string node;
    double theta;
};

void detectability(db::Database& d, const ReportArgs& a, std::ostream& out) {
    if (!has_view(d, "detectability_ranking"))
        throw ReportError(a.db + ": no detectability results (run an experiment with a backproject node first)");
    std::vector<std::string> experiments;
    {
        db::Statement st(d, "SELECT DISTINCT experiment FROM backproject_counts_by_experiment ORDER BY 1");
        while (st.step()) experiments.push_back(st.column_text(0));
    }
    std::string list;
    for (const auto& e : experiments) list += (list.empty() ? "" : ", ") + e;
    std::string experiment = a.experiment;
    if (experiment.empty()) {
        if (experiments.empty()) throw ReportError(a.db + ": no detectability results yet");
        if (experiments.size() > 1) throw ReportError(a.db + ": several experiments have detectability results (" + list + "); choose one with --experiment");
        experiment = experiments[0];
    } else if (std::find(experiments.begin(), experiments.end(), experiment) == experiments.end()) {
        throw ReportError(a.db + ": experiment '" + experiment + "' has no detectability results (those that do: " +
                          (list.empty() ? "none" : list) + ")");
    }
    std::vector<Section> sections;
    {
        db::Statement st(d, "SELECT DISTINCT node, theta FROM detectability_ranking WHERE experiment=? ORDER BY 1, 2");
        st.bind(1, experiment);
        while (st.step()) sections.push_back({st.column_text(0), st.column_double(1)});
    }
    for (const Section& s : sections) {
        std::string bins;
        std::int64_t images = 0;
        {
            db::Statement st(d, "SELECT group_concat(bins, '/'), max(images) FROM (SELECT DISTINCT bins, images FROM detectability "
                                "WHERE experiment=? AND node=? AND theta=? ORDER BY bins)");
            st.bind(1, experiment).bind(2, s.node).bind(3, s.theta);
            if (st.step()) bins = st.column_text(0), images = st.column_int(1);
        }
        out << "Detectability (histogram backprojection): experiment " << experiment << ", node " << s.node << "\n"
            << images << " images; detected where h / max h >= " << s.theta << "; scores averaged over " << bins
            << " bins a channel, as the study does\n\n";

        // The study's Table 2: per colour group, the top spaces for each measure and the best score.
        out << "Per colour group: the top " << a.top << " spaces for each measure (the best one's score)\n";
        const char* measures[] = {"recall", "precision", "f_measure"};
        std::vector<std::vector<std::string>> rows;
        rows.push_back({"colour", "recall", "precision", "F-measure"});
        for (const ColourGroup& g : kGroups) {
            std::vector<std::string> row{std::string(g.code)};
            bool any = false;
            for (const char* m : measures) {
                db::Statement st(d, std::string("SELECT space || CASE normalised WHEN 1 THEN '''' ELSE '' END, ") + m +
                                        " FROM detectability_by_colour WHERE experiment=? AND node=? AND theta=? AND colour=? AND " + m +
                                        " IS NOT NULL ORDER BY " + m + " DESC, space, normalised LIMIT ?");
                st.bind(1, experiment).bind(2, s.node).bind(3, s.theta).bind(4, std::string(g.code)).bind(5, std::int64_t{a.top});
                std::string cell;
                double best = 0;
                int k = 0;
                while (st.step()) {
                    if (k++ == 0) best = st.column_double(1);
                    cell += (cell.empty() ? "" : ", ") + st.column_text(0);
                }
                if (k > 0) any = true;
                row.push_back(k > 0 ? cell + " (" + fixed(best) + ")" : "-");
            }
            if (any) rows.push_back(std::move(row));
        }
        std::vector<std::size_t> w(4, 0);
        for (const auto& r : rows)
            for (std::size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], r[i].size());
        for (const auto& r : rows) {
            for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "  " : "") << std::left << std::setw(static_cast<int>(w[i])) << r[i];
            out << '\n';
        }

        // The overall ranking: original, normalised, combined.
        out << "\nOverall ranking by F-measure (mean over colours and bin counts; R, P, AP beside it)\n";
        std::map<int, std::vector<std::string>> columns;  // 0 original, 1 normalised, 2 combined
        std::size_t longest = 0;
        for (int c = 0; c < 3; ++c) {
            std::string sql =
                "SELECT label, f_measure, recall, precision, ap FROM detectability_ranking WHERE experiment=? AND node=? AND theta=?";
            if (c < 2) sql += " AND normalised=" + std::to_string(c);
            sql += " ORDER BY f_measure DESC, space, normalised";
            db::Statement st(d, sql);
            st.bind(1, experiment).bind(2, s.node).bind(3, s.theta);
            while (st.step()) {
                std::string line = st.column_text(0);
                line.resize(9, ' ');
                line += fixed(st.column_double(1)) + " (R " + fixed(st.column_double(2), 2) + " P " + fixed(st.column_double(3), 2) +
                        " AP " + (st.is_null(4) ? std::string("-") : fixed(st.column_double(4), 2)) + ")";
                columns[c].push_back(line);
            }
            longest = std::max(longest, columns[c].size());
        }
        const int width = 41;
        out << "rank  " << std::left << std::setw(width) << "original" << std::setw(width) << "normalised (')" << "combined\n";
        for (std::size_t r = 0; r < longest; ++r) {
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

}  // namespace

void run_report(const ReportArgs& a, std::ostream& out) {
    db::OpenOptions ro;
    ro.read_only = true;
    db::Database d(a.db, ro);
    if (a.what == "detectability") return detectability(d, a, out);
    throw ReportError("unknown report '" + a.what + "' (known: detectability)");
}

}  // namespace chromasweep::cli
