// Fixed-size values in and out of the stages' artifact byte strings
// (internal; the codecs of convert, templates and backproject).
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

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

}  // namespace chromasweep::detail
