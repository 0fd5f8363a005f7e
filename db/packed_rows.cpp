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

// The buffer was written by pack() in this process: running past its end
// is a bug here, not bad input, and says so.
std::uint64_t get_varint(const std::vector<std::uint8_t>& in, std::size_t& at) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
        if (at >= in.size()) throw std::logic_error("packed result rows end inside a number");
        const std::uint8_t b = in[at++];
        v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
        if (!(b & 0x80)) return v;
    }
    throw std::logic_error("packed result rows hold a number of more than 64 bits");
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

std::size_t PackedRows::rows() const {
    std::size_t at = 0;
    return empty() ? 0 : get_varint(data_, at);
}

void PackedRows::unpack(std::vector<Row>& into) const {
    std::size_t at = 0;
    into.resize(empty() ? 0 : get_varint(data_, at));
    for (Row& row : into) {
        row.resize(get_varint(data_, at));
        for (Cell& c : row) {
            if (at >= data_.size()) throw std::logic_error("packed result rows end inside a row");
            switch (data_[at++]) {
                case kInt: {
                    const std::uint64_t z = get_varint(data_, at);
                    c = static_cast<std::int64_t>((z >> 1) ^ (~(z & 1) + 1));
                    break;
                }
                case kDouble: {
                    if (data_.size() - at < sizeof(double)) throw std::logic_error("packed result rows end inside a double");
                    double d;
                    std::memcpy(&d, data_.data() + at, sizeof d);
                    at += sizeof d;
                    c = d;
                    break;
                }
                case kText: {
                    const std::uint64_t n = get_varint(data_, at);
                    if (data_.size() - at < n) throw std::logic_error("packed result rows end inside a text");
                    const char* s = reinterpret_cast<const char*>(data_.data() + at);
                    if (auto* t = std::get_if<std::string>(&c)) t->assign(s, n);
                    else c = std::string(s, n);
                    at += n;
                    break;
                }
                default: throw std::logic_error("packed result rows hold an unknown cell type");
            }
        }
    }
    if (at != data_.size()) throw std::logic_error("packed result rows hold bytes after their last row");
}

}  // namespace chromasweep::db
