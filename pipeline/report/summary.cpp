#include "pipeline/report/summary.hpp"

#include <memory>

#include "pipeline/report/common.hpp"
#include "pipeline/report/page.hpp"

namespace chromasweep::report {
namespace {

using Table = std::vector<std::vector<std::string>>;  // the header, then the rows

Table read(db::Database& d, const SummaryTable& t, const std::string& experiment, const std::string& node) {
    db::Statement st(d, t.select);
    st.bind(1, experiment).bind(2, node);
    Table out(1);
    for (int i = 0; i < st.column_count(); ++i) out[0].push_back(st.column_name(i));
    while (st.step()) {
        std::vector<std::string> row;
        for (int i = 0; i < st.column_count(); ++i) {
            switch (st.column_type(i)) {
                case db::ColumnType::Null: row.emplace_back("-"); break;
                case db::ColumnType::Float: row.push_back(fixed(st.column_double(i))); break;
                default: row.push_back(st.column_text(i));
            }
        }
        out.push_back(std::move(row));
    }
    return out;
}

}  // namespace

Section summary_section(SummaryTable table) {
    auto t = std::make_shared<const SummaryTable>(std::move(table));
    Section s;
    s.name = t->name;
    s.stage = t->stage;
    s.doc = t->title;
    s.text = [t](db::Database& d, const ReportArgs& a, std::ostream& out) {
        if (!has_view(d, t->view)) throw ReportError(a.db + ": no " + t->name + " results (run an experiment with a " + t->stage + " node first)");
        const std::string experiment = resolve_experiment(d, a, t->stage, t->name);
        const Table rows = read(d, *t, experiment, a.node);
        if (rows.size() < 2) throw ReportError(a.db + ": experiment '" + experiment + "' has no finished " + t->stage + " jobs" + of_node(a) + " yet");
        out << t->title << ": experiment " << experiment << "\n\n";
        print_columns(rows, out);
        out << '\n';
    };
    s.html = [t](HtmlContext& c) {
        if (!has_view(c.store.db(), t->view)) return false;
        const Table rows = read(c.store.db(), *t, c.experiment.name, "");
        if (rows.size() < 2) return false;
        c.out << "<h3 id=\"" << h(slug(c.experiment.name)) << "-" << h(slug(t->name)) << "\">" << h(t->title) << "</h3>\n<table class=\"grid\"><tr>";
        for (const auto& name : rows[0]) c.out << "<th>" << h(name) << "</th>";
        c.out << "</tr>\n";
        for (std::size_t r = 1; r < rows.size(); ++r) {
            c.out << "<tr>";
            for (const auto& cell : rows[r]) c.out << "<td>" << h(cell) << "</td>";
            c.out << "</tr>\n";
        }
        c.out << "</table>\n";
        return true;
    };
    return s;
}

}  // namespace chromasweep::report
