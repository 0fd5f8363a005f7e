// Fixed-size values in and out of the stages' artifact byte strings
// (internal; the codecs of images, convert, templates, backproject and cluster).
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/colour/space.hpp"

namespace chromasweep::detail {

template <class T>
void put_raw(std::vector<std::uint8_t>& out, const T& v) {
    const std::size_t at = out.size();
    out.resize(at + sizeof v);
    std::memcpy(out.data() + at, &v, sizeof v);
}

// Reads a T at `at` and moves past it; `what` names the format in the
// error ("cell counts: truncated data").
template <class T>
T get_raw(std::span<const std::uint8_t> b, std::size_t& at, const char* what) {
    if (at + sizeof(T) > b.size()) throw std::runtime_error(std::string(what) + ": truncated data");
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
}

// An unsigned number in 7-bit groups, low first, the top bit saying more follow.
inline void put_varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
    while (v >= 0x80) {
        out.push_back(static_cast<std::uint8_t>(v | 0x80));
        v >>= 7;
    }
    out.push_back(static_cast<std::uint8_t>(v));
}

// Reads one and moves past it; throws "<what>: truncated data" or "<what>: malformed number".
inline std::uint64_t get_varint(std::span<const std::uint8_t> b, std::size_t& at, const char* what) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
        if (at >= b.size()) throw std::runtime_error(std::string(what) + ": truncated data");
        const std::uint8_t byte = b[at++];
        v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
        if (!(byte & 0x80)) return v;
    }
    throw std::runtime_error(std::string(what) + ": malformed number");
}

// Every record opens with its format's magic and version numbers.
inline void put_header(std::vector<std::uint8_t>& out, std::uint32_t magic, std::uint32_t format) {
    put_raw(out, magic);
    put_raw(out, format);
}

// Throws "<what>: not a chromasweep <what> record (format N)" unless b opens with them.
inline void expect_header(std::span<const std::uint8_t> b, std::size_t& at, const char* what, std::uint32_t magic, std::uint32_t format) {
    if (get_raw<std::uint32_t>(b, at, what) != magic || get_raw<std::uint32_t>(b, at, what) != format)
        throw std::runtime_error(std::string(what) + ": not a chromasweep " + what + " record (format " + std::to_string(format) + ")");
}

// A colour space stored as an int32; throws "<what>: unknown space N".
inline Space get_space(std::span<const std::uint8_t> b, std::size_t& at, const char* what) {
    const auto v = get_raw<std::int32_t>(b, at, what);
    if (v < 0 || v >= static_cast<std::int32_t>(kRecordSpaceCount)) throw std::runtime_error(std::string(what) + ": unknown space " + std::to_string(v));
    return static_cast<Space>(v);
}

}  // namespace chromasweep::detail
