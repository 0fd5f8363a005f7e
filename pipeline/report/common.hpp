// Small pieces every report section uses: number formats, the labels of
// spaces, text columns, whether a view exists.
#pragma once

#include <algorithm>

#include <cstdio>
#include <limits>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "db/sqlite.hpp"

namespace chromasweep::report {

// v with `digits` decimals, as printf's %.*f.
inline std::string fixed(double v, int digits = 3) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

// The same, or "-" for an undefined value (NaN: SQL's NULL).
inline std::string fixed_or_dash(double v, int digits = 3) { return v != v ? std::string("-") : fixed(v, digits); }

// Whether the database has this view (an experiment's results create it),
// or this table, or either: a result table is a view over two tables when its
// rows are numbered (db/result_storage.hpp) and a table otherwise.
bool has_view(db::Database& d, const std::string& name);
bool has_table(db::Database& d, const std::string& name);
bool has_table_or_view(db::Database& d, const std::string& name);

// A nullable REAL column: NaN for SQL's NULL.
inline double nullable(const db::Statement& st, int i) { return st.is_null(i) ? std::numeric_limits<double>::quiet_NaN() : st.column_double(i); }

// How a configuration is named in every table, figure and view: "XYZ",
// "XYZ'" for the normalised space, "no colour" for the search's baseline.
std::string space_label(std::string_view space, bool normalised);

// The same rule in SQL, over the columns `space` and `normalised`, for the
// views (tests/report/test_reports_read_views.cpp holds the two to each other).
inline constexpr const char* kSpaceLabelSql =
    "CASE WHEN space = 'none' THEN 'no colour' ELSE space || CASE normalised WHEN 1 THEN '''' ELSE '' END END";

// The runs of consecutive rows that agree on key(row), as pointers into rows.
template <class T, class Key>
std::vector<std::vector<const T*>> runs_of(const std::vector<T>& rows, Key key) {
    std::vector<std::vector<const T*>> out;
    for (const T& r : rows) {
        if (out.empty() || key(*out.back().front()) != key(r)) out.emplace_back();
        out.back().push_back(&r);
    }
    return out;
}

// Rows of cells in columns, left-aligned, two spaces apart, no trailing blanks.
void print_columns(const std::vector<std::vector<std::string>>& table, std::ostream& out);

// The order classes are listed in: the colour wheel's codes in the wheel's
// order (red first), then any other class names alphabetically.
bool colour_before(const std::string& a, const std::string& b);

// The distinct colours of rows (each with a .colour), in that order.
template <class T>
std::vector<std::string> colours_of(const std::vector<const T*>& rows) {
    std::vector<std::string> out;
    for (const T* r : rows)
        if (std::find(out.begin(), out.end(), r->colour) == out.end()) out.push_back(r->colour);
    std::sort(out.begin(), out.end(), colour_before);
    return out;
}

}  // namespace chromasweep::report
