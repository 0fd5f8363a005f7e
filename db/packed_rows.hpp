// A job's result rows packed into one buffer, for the time they wait in the
// executor's queue for the writer: as Rows (a vector of 40-byte variants a
// row, each row its own allocation) a detection job's twelve rows take about
// 5 kB; packed, each cell is a tag and its value (integers as zigzag
// varints, doubles as their 8 bytes, text as its length and bytes), about
// 0.7 kB. Unpacking gives back every cell exactly: the same type, the same
// bits (a NaN's payload too), the same text.
//
// The bytes are also what a run stages of a job's rows (db/staging.hpp),
// so they are a stored format, read back by later builds: a varint row
// count, then each row as a varint cell count and its cells, each a tag
// byte (0 integer, 1 double, 2 text) and its value (a zigzag varint; 8
// bytes, little-endian IEEE 754; a varint length and UTF-8 bytes). Varints
// are LEB128 (7 bits a byte, low first). No rows: no bytes.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "db/cell.hpp"

namespace chromasweep::db {

class PackedRows {
public:
    static PackedRows pack(std::span<const Row> rows);
    // Bytes read back from storage, unpacked as unpack() does; they are
    // not trusted: bytes that are not packed rows are a std::runtime_error
    // saying what is wrong with them.
    static void unpack_stored(std::span<const std::uint8_t> bytes, std::vector<Row>& into);

    // The rows, into `into` (resized to the row count; the rows, cells and
    // texts already there are reused where they fit, so a writer unpacking
    // job after job of one stage allocates little).
    void unpack(std::vector<Row>& into) const;

    // No rows: no bytes (a moved-from PackedRows too).
    bool empty() const { return data_.empty(); }
    std::size_t rows() const;
    std::size_t bytes() const { return data_.size(); }
    std::span<const std::uint8_t> data() const { return data_; }

private:
    std::vector<std::uint8_t> data_;  // the row count, then each row; nothing for no rows
};

}  // namespace chromasweep::db
