#include "pipeline/cli/silhouette_command.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "stages/silhouette.hpp"

namespace chromasweep::cli {
namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

}  // namespace

int run_silhouette(std::istream& in, std::ostream& out, std::ostream& err) {
    WeightedPoints pts;
    std::map<std::string, std::uint32_t> ids;
    std::string line;
    std::vector<double> f;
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
            err << "chromasweep silhouette: line " << number << ": " << why << " (expected f1,...,fd,label)\n";
            return 2;
        };
        if (fields.size() < 2) return fail("needs at least one feature and a label");
        const int dims = static_cast<int>(fields.size()) - 1;
        if (pts.dims == 0) pts.dims = dims;
        if (dims != pts.dims) return fail(std::to_string(dims) + " features where earlier lines have " + std::to_string(pts.dims));
        f.assign(static_cast<std::size_t>(dims), 0.0);
        for (int c = 0; c < dims; ++c) {
            const std::string_view s = fields[static_cast<std::size_t>(c)];
            double v = 0;
            const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
            if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
                return fail("feature " + std::to_string(c + 1) + " '" + std::string(s) + "' is not a finite number");
            f[static_cast<std::size_t>(c)] = v;
        }
        const std::string label(fields.back());
        if (label.empty()) return fail("empty label");
        const auto id = ids.emplace(label, static_cast<std::uint32_t>(ids.size())).first->second;
        pts.add(f.data(), id);
    }
    try {
        const double s = silhouette_score(merge_duplicates(pts));
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.12g", s);
        out << buf << '\n';
        return 0;
    } catch (const std::invalid_argument& e) {
        err << "chromasweep " << e.what() << '\n';
        return 2;
    }
}

}  // namespace chromasweep::cli
