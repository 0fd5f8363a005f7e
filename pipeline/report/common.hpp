// Small pieces both reports use: the text one (pipeline/cli/report_command)
// and the HTML page (pipeline/report/html_report).
#pragma once

#include <cstdio>
#include <string>

#include "db/sqlite.hpp"

namespace chromasweep::report {

// v with `digits` decimals, as printf's %.*f.
inline std::string fixed(double v, int digits = 3) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

// Whether the database has this view (an experiment's results create it).
inline bool has_view(db::Database& d, const std::string& name) {
    db::Statement st(d, "SELECT 1 FROM sqlite_master WHERE type='view' AND name=?");
    st.bind(1, name);
    return st.step();
}

}  // namespace chromasweep::report
