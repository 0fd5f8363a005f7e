#include "pipeline/cli/csv_points.hpp"

#include <charconv>
#include <cmath>
#include <map>
#include <string_view>

namespace chromasweep::cli {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

}  // namespace

bool read_labelled_csv(std::istream& in, const std::string& command, LabelledRows& rows, std::ostream& err) {
    std::map<std::string, std::uint32_t> ids;
    std::string line;
    for (std::size_t number = 1; std::getline(in, line); ++number) {
        const std::string_view text = trim(line);
        if (text.empty() || text.front() == '#') continue;
        std::vector<std::string_view> fields;
        for (std::size_t at = 0;;) {
            const std::size_t comma = text.find(',', at);
            fields.push_back(trim(text.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at)));
            if (comma == std::string_view::npos) break;
            at = comma + 1;
        }
        auto fail = [&](const std::string& why) {
            err << "chromasweep " << command << ": line " << number << ": " << why << " (expected f1,...,fd,label)\n";
            return false;
        };
        if (fields.size() < 2) return fail("needs at least one feature and a label");
        const int dims = static_cast<int>(fields.size()) - 1;
        if (rows.dims == 0) rows.dims = dims;
        if (dims != rows.dims) return fail(std::to_string(dims) + " features where earlier lines have " + std::to_string(rows.dims));
        for (int c = 0; c < dims; ++c) {
            const std::string_view s = fields[static_cast<std::size_t>(c)];
            double v = 0;
            const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
            if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
                return fail("feature " + std::to_string(c + 1) + " '" + std::string(s) + "' is not a finite number");
            if (std::abs(v) > kLargestFeature)
                return fail("feature " + std::to_string(c + 1) + " '" + std::string(s) + "' is too large: at most 1e150 in magnitude, so that squared distances do not overflow");
            rows.x.push_back(v);
        }
        const std::string label(fields.back());
        if (label.empty()) return fail("empty label");
        const auto [it, added] = ids.emplace(label, static_cast<std::uint32_t>(ids.size()));
        if (added) rows.names.push_back(label);
        rows.label.push_back(it->second);
    }
    return true;
}

}  // namespace chromasweep::cli
