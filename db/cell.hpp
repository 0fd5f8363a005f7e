// A cell of a result row, and a row: what stages give the result tables.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace chromasweep::db {

// A cell of a result row; a NaN double is stored as SQL NULL.
using Cell = std::variant<std::int64_t, double, std::string>;
using Row = std::vector<Cell>;

}  // namespace chromasweep::db
