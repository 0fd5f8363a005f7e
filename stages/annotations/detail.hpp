// Helpers shared by the annotation readers: errors that start with the file,
// JSON read from a file, typed member access.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace chromasweep::annotations::detail {

[[noreturn]] inline void fail(const std::filesystem::path& file, const std::string& what) {
    throw std::runtime_error(file.string() + ": " + what);
}

// The whole file as JSON; errors name the file (missing, unreadable, not JSON).
nlohmann::json read_json_file(const std::filesystem::path& file);

// A JSON value shown in a message, shortened.
std::string show(const nlohmann::json& v);

// An integer exactly (a JSON integer, or a float with an integral value,
// as Python's json writes 3.0), else nullopt.
inline std::optional<std::int64_t> as_integer(const nlohmann::json& v) {
    if (v.is_number_integer()) {
        if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            return std::nullopt;
        return v.get<std::int64_t>();
    }
    if (v.is_number_float()) {
        const double d = v.get<double>();
        if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9.0e15) return static_cast<std::int64_t>(d);
    }
    return std::nullopt;
}

inline std::optional<double> as_finite(const nlohmann::json& v) {
    if (!v.is_number()) return std::nullopt;
    const double d = v.get<double>();
    if (!std::isfinite(d)) return std::nullopt;
    return d;
}

}  // namespace chromasweep::annotations::detail
