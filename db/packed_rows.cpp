#include "db/packed_rows.hpp"

#include <cstring>
#include <stdexcept>
#include <string>

namespace chromasweep::db {
namespace {

enum Tag : std::uint8_t { kInt = 0, kDouble = 1, kText = 2 };

void put_varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
    while (v >= 0x80) {
        out.push_back(static_cast<std::uint8_t>(v | 0x80));
        v >>= 7;
    }
    out.push_back(static_cast<std::uint8_t>(v));
}

// Packed in this process, running past the end is a bug here (logic_error);
// read back from storage, it is damaged data (runtime_error).
[[noreturn]] void fail(bool stored, const char* what) {
    if (stored) throw std::runtime_error(std::string("stored packed result rows: ") + what);
    throw std::logic_error(std::string("packed result rows: ") + what);
}

std::uint64_t get_varint(std::span<const std::uint8_t> in, std::size_t& at, bool stored) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
        if (at >= in.size()) fail(stored, "they end inside a number");
        const std::uint8_t b = in[at++];
        v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
        if (!(b & 0x80)) return v;
    }
    fail(stored, "they hold a number of more than 64 bits");
}

void unpack_bytes(std::span<const std::uint8_t> data, std::vector<Row>& into, bool stored) {
    std::size_t at = 0;
    const std::uint64_t n = data.empty() ? 0 : get_varint(data, at, stored);
    // Each row takes a byte at least: a count beyond the bytes is damage, not an allocation to try.
    if (n > data.size()) fail(stored, "their row count is larger than their bytes");
    into.resize(n);
    for (Row& row : into) {
        const std::uint64_t cells = get_varint(data, at, stored);
        if (cells > data.size() - at) fail(stored, "a row's cell count is larger than the bytes left");
        row.resize(cells);
        for (Cell& c : row) {
            if (at >= data.size()) fail(stored, "they end inside a row");
            switch (data[at++]) {
                case kInt: {
                    const std::uint64_t z = get_varint(data, at, stored);
                    c = static_cast<std::int64_t>((z >> 1) ^ (~(z & 1) + 1));
                    break;
                }
                case kDouble: {
                    if (data.size() - at < sizeof(double)) fail(stored, "they end inside a double");
                    double d;
                    std::memcpy(&d, data.data() + at, sizeof d);
                    at += sizeof d;
                    c = d;
                    break;
                }
                case kText: {
                    const std::uint64_t len = get_varint(data, at, stored);
                    if (data.size() - at < len) fail(stored, "they end inside a text");
                    const char* s = reinterpret_cast<const char*>(data.data() + at);
                    if (auto* t = std::get_if<std::string>(&c)) t->assign(s, len);
                    else c = std::string(s, len);
                    at += len;
                    break;
                }
                default: fail(stored, "they hold an unknown cell type");
            }
        }
    }
    if (at != data.size()) fail(stored, "they hold bytes after their last row");
}

}  // namespace

PackedRows PackedRows::pack(std::span<const Row> rows) {
    PackedRows p;
    if (rows.empty()) return p;
    put_varint(p.data_, rows.size());
    for (const Row& row : rows) {
        put_varint(p.data_, row.size());
        for (const Cell& c : row) {
            if (const auto* i = std::get_if<std::int64_t>(&c)) {
                p.data_.push_back(kInt);
                const auto u = static_cast<std::uint64_t>(*i);
                put_varint(p.data_, (u << 1) ^ (*i < 0 ? ~std::uint64_t{0} : 0));  // zigzag: small magnitudes, few bytes
            } else if (const auto* d = std::get_if<double>(&c)) {
                p.data_.push_back(kDouble);
                std::uint8_t b[sizeof(double)];
                std::memcpy(b, d, sizeof b);
                p.data_.insert(p.data_.end(), b, b + sizeof b);
            } else {
                const std::string& s = std::get<std::string>(c);
                p.data_.push_back(kText);
                put_varint(p.data_, s.size());
                p.data_.insert(p.data_.end(), s.begin(), s.end());
            }
        }
    }
    p.data_.shrink_to_fit();
    return p;
}

void PackedRows::unpack_stored(std::span<const std::uint8_t> bytes, std::vector<Row>& into) { unpack_bytes(bytes, into, true); }

std::size_t PackedRows::rows() const {
    std::size_t at = 0;
    return empty() ? 0 : get_varint(data_, at, false);
}

void PackedRows::unpack(std::vector<Row>& into) const { unpack_bytes(data_, into, false); }

}  // namespace chromasweep::db
