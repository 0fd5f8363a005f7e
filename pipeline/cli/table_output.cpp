#include "pipeline/cli/table_output.hpp"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

namespace chromasweep::cli {
namespace {

std::string cell_text(db::Statement& st, int i) {
    switch (st.column_type(i)) {
        case db::ColumnType::Null: return "";
        case db::ColumnType::Float: {
            char buf[40];
            std::snprintf(buf, sizeof buf, "%.10g", st.column_double(i));
            return buf;
        }
        case db::ColumnType::Blob: return "<blob " + std::to_string(st.column_blob(i).size()) + " bytes>";
        default: return st.column_text(i);
    }
}

std::string csv_escape(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return out + "\"";
}

}  // namespace

void write_rows(db::Statement& st, const std::string& format, std::ostream& out) {
    if (format != "csv" && format != "table" && format != "json") throw std::invalid_argument("unknown format '" + format + "' (known: csv, table, json)");
    const int n = st.column_count();
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) names.push_back(st.column_name(i));
    if (format == "json") {
        nlohmann::json rows = nlohmann::json::array();
        while (st.step()) {
            nlohmann::json r = nlohmann::json::object();
            for (int i = 0; i < n; ++i) {
                switch (st.column_type(i)) {
                    case db::ColumnType::Integer: r[names[i]] = st.column_int(i); break;
                    case db::ColumnType::Float: r[names[i]] = st.column_double(i); break;
                    case db::ColumnType::Null: r[names[i]] = nullptr; break;
                    default: r[names[i]] = cell_text(st, i);
                }
            }
            rows.push_back(std::move(r));
        }
        out << rows.dump(2) << '\n';
        return;
    }
    std::vector<std::vector<std::string>> rows;
    while (st.step()) {
        std::vector<std::string> r;
        for (int i = 0; i < n; ++i) r.push_back(cell_text(st, i));
        rows.push_back(std::move(r));
    }
    if (format == "table") {
        std::vector<std::size_t> w(static_cast<std::size_t>(n));
        for (int i = 0; i < n; ++i) w[static_cast<std::size_t>(i)] = names[static_cast<std::size_t>(i)].size();
        for (const auto& r : rows)
            for (std::size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], r[i].size());
        auto line = [&](const std::vector<std::string>& r) {
            for (std::size_t i = 0; i < r.size(); ++i) out << (i ? " | " : "") << std::left << std::setw(static_cast<int>(w[i])) << r[i];
            out << '\n';
        };
        line(names);
        for (std::size_t i = 0; i < w.size(); ++i) out << (i ? "-+-" : "") << std::string(w[i], '-');
        out << '\n';
        for (const auto& r : rows) line(r);
        return;
    }
    for (std::size_t i = 0; i < names.size(); ++i) out << (i ? "," : "") << csv_escape(names[i]);
    out << '\n';
    for (const auto& r : rows) {
        for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << csv_escape(r[i]);
        out << '\n';
    }
}

}  // namespace chromasweep::cli
