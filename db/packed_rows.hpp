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
#include <utility>
#include <vector>

#include "db/cell.hpp"

namespace chromasweep::db {

class PackedRows {
public:
    PackedRows() = default;
    // A moved-from PackedRows is empty (no rows), not a count without bytes.
    PackedRows(PackedRows&& o) noexcept : data_(std::move(o.data_)), rows_(std::exchange(o.rows_, 0)) { o.data_.clear(); }
    PackedRows& operator=(PackedRows&& o) noexcept {
        data_ = std::move(o.data_);
        o.data_.clear();
        rows_ = std::exchange(o.rows_, 0);
        return *this;
    }
    PackedRows(const PackedRows&) = default;
    PackedRows& operator=(const PackedRows&) = default;

    static PackedRows pack(std::span<const Row> rows);

    // The rows, into `into` (resized to the row count; the rows, cells and
    // texts already there are reused where they fit, so a writer unpacking
    // job after job of one stage allocates little).
    void unpack(std::vector<Row>& into) const;

    bool empty() const { return rows_ == 0; }
    std::size_t rows() const { return rows_; }
    std::size_t bytes() const { return data_.size(); }

private:
    std::vector<std::uint8_t> data_;
    std::size_t rows_ = 0;
};

}  // namespace chromasweep::db
