// A job's result rows packed into one buffer, for the time they wait in the
// executor's queue for the writer: as Rows (a vector of 40-byte variants a
// row, each row its own allocation) a detection job's twelve rows take about
// 5 kB; packed, each cell is a tag and its value (integers as zigzag
// varints, doubles as their 8 bytes, text as its length and bytes), about
// 0.7 kB. Unpacking gives back every cell exactly: the same type, the same
// bits (a NaN's payload too), the same text.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "db/cell.hpp"

namespace chromasweep::db {

class PackedRows {
public:
    static PackedRows pack(std::span<const Row> rows);

    // The rows, into `into` (resized to the row count; the rows, cells and
    // texts already there are reused where they fit, so a writer unpacking
    // job after job of one stage allocates little).
    void unpack(std::vector<Row>& into) const;

    // No rows: no bytes (a moved-from PackedRows too).
    bool empty() const { return data_.empty(); }
    std::size_t rows() const;
    std::size_t bytes() const { return data_.size(); }

private:
    std::vector<std::uint8_t> data_;  // the row count, then each row; nothing for no rows
};

}  // namespace chromasweep::db
