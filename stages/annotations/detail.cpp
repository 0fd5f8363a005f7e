#include "stages/annotations/detail.hpp"

#include <fstream>
#include <system_error>

namespace chromasweep::annotations::detail {

nlohmann::json read_json_file(const std::filesystem::path& file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) fail(file, "no such file");
    std::ifstream in(file, std::ios::binary);
    if (!in) fail(file, "cannot open the file");
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        fail(file, std::string("not valid JSON: ") + e.what());
    }
}

std::string show(const nlohmann::json& v) {
    std::string s = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

}  // namespace chromasweep::annotations::detail
