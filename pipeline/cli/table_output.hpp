// Rows of a query written as CSV, an aligned text table or JSON: what
// `chromasweep query` prints and `chromasweep export` writes a view to.
#pragma once

#include <ostream>
#include <string>

#include "db/sqlite.hpp"

namespace chromasweep::cli {

// Steps `st` to its end. format: csv (RFC 4180 quoting, a header line),
// table (columns padded, a rule under the header) or json (an array of
// objects, numbers as numbers, NULL as null). Throws std::invalid_argument
// on another format.
void write_rows(db::Statement& st, const std::string& format, std::ostream& out);

}  // namespace chromasweep::cli
