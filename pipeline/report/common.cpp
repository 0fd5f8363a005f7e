#include "pipeline/report/common.hpp"

#include "stages/colour/groups.hpp"

#include <algorithm>

#include "pipeline/report/section.hpp"
#include "stages/colour/space.hpp"

namespace chromasweep::report {

namespace {

bool has_object(db::Database& d, const char* type, const std::string& name) {
    db::Statement st(d, "SELECT 1 FROM sqlite_master WHERE type=? AND name=?");
    st.bind(1, std::string_view(type)).bind(2, name);
    return st.step();
}

}  // namespace

bool has_view(db::Database& d, const std::string& name) { return has_object(d, "view", name); }
bool has_table(db::Database& d, const std::string& name) { return has_object(d, "table", name); }
bool has_table_or_view(db::Database& d, const std::string& name) { return has_table(d, name) || has_view(d, name); }

std::string space_label(std::string_view space, bool normalised) {
    return space == "none" ? std::string("no colour") : display_name(space, normalised);
}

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
        throw ReportError(a.db + ": experiment '" + a.experiment + "' has no " + what + " results (those that do: " + (list.empty() ? "none" : list) +
                          ")");
    return a.experiment;
}

std::string of_node(const ReportArgs& a) { return a.node.empty() ? std::string() : " in node '" + a.node + "'"; }

bool colour_before(const std::string& a, const std::string& b) {
    const int pa = wheel_position(a), pb = wheel_position(b);
    return pa != pb ? pa < pb : a < b;
}

}  // namespace chromasweep::report
