// Class files: {"classes": [{"value": 1, "name": "forklift", "colour": "#ffcc00"}, ...]}.
#include <stdexcept>
#include <string>

#include "stages/annotations/annotations.hpp"
#include "stages/annotations/detail.hpp"

namespace chromasweep::annotations {
namespace {

using detail::fail;
using nlohmann::json;

// A key as a JSON pointer token (RFC 6901).
std::string token(const std::string& key) {
    std::string out;
    for (char c : key) {
        if (c == '~')
            out += "~0";
        else if (c == '/')
            out += "~1";
        else
            out += c;
    }
    return out;
}

int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

std::optional<std::array<std::uint8_t, 3>> parse_colour(const json& v) {
    std::array<std::uint8_t, 3> rgb{};
    if (v.is_string()) {
        const std::string s = v.get<std::string>();
        if (s.size() != 7 || s[0] != '#') return std::nullopt;
        for (std::size_t i = 0; i < 3; ++i) {
            const int hi = hex_digit(s[1 + 2 * i]), lo = hex_digit(s[2 + 2 * i]);
            if (hi < 0 || lo < 0) return std::nullopt;
            rgb[i] = static_cast<std::uint8_t>(hi * 16 + lo);
        }
        return rgb;
    }
    if (!v.is_array() || v.size() != 3) return std::nullopt;
    for (std::size_t i = 0; i < 3; ++i) {
        const auto c = detail::as_integer(v[i]);
        if (!c || *c < 0 || *c > 255) return std::nullopt;
        rgb[i] = static_cast<std::uint8_t>(*c);
    }
    return rgb;
}

bool valid(const ClassSet& set) {
    try {
        check_classes(set);
        return true;
    } catch (const std::invalid_argument&) {
        return false;
    }
}

std::string quoted(const std::string& s) {
    try {
        return json(s).dump(-1, ' ', false, json::error_handler_t::strict);
    } catch (const json::exception&) {
        throw std::invalid_argument("class name '" + s + "' is not UTF-8");
    }
}

}  // namespace

ClassSet read_classes_file(const std::filesystem::path& file) {
    const json j = detail::read_json_file(file);
    if (!j.is_object()) fail(file, "the top level: a class file is an object {\"classes\": [...]}");
    for (const auto& [key, value] : j.items())
        if (key != "classes") fail(file, "/" + token(key) + ": unknown key (a class file has only \"classes\")");
    const auto list = j.find("classes");
    if (list == j.end()) fail(file, "/classes: missing");
    if (!list->is_array()) fail(file, "/classes: expected a list of classes, got " + detail::show(*list));
    ClassSet set;
    for (std::size_t i = 0; i < list->size(); ++i) {
        const json& c = (*list)[i];
        const std::string at = "/classes/" + std::to_string(i);
        if (!c.is_object()) fail(file, at + ": expected an object {\"value\", \"name\", \"colour\"}, got " + detail::show(c));
        for (const auto& [key, value] : c.items())
            if (key != "value" && key != "name" && key != "colour") fail(file, at + "/" + token(key) + ": unknown key (value, name, colour)");
        ClassInfo info;
        const auto value = c.find("value");
        if (value == c.end()) fail(file, at + "/value: missing");
        const auto v = detail::as_integer(*value);
        if (!v || *v < 0 || *v > 255) fail(file, at + "/value: expected an integer 1..254, got " + detail::show(*value));
        info.value = static_cast<std::uint8_t>(*v);
        const auto name = c.find("name");
        if (name == c.end()) fail(file, at + "/name: missing");
        if (!name->is_string()) fail(file, at + "/name: expected a string, got " + detail::show(*name));
        info.name = name->get<std::string>();
        if (const auto colour = c.find("colour"); colour != c.end()) {
            info.colour = parse_colour(*colour);
            if (!info.colour) fail(file, at + "/colour: expected \"#rrggbb\" or [r, g, b] (0..255), got " + detail::show(*colour));
        }
        set.classes.push_back(std::move(info));
    }
    if (set.classes.empty()) fail(file, "/classes: no classes declared");
    if (valid(set)) return set;
    // check_classes states the rules and checks in order: the first prefix it
    // rejects ends at the offending class; the field is the name if a name
    // no class has makes that prefix pass, else the value.
    for (std::size_t i = 0; i < set.classes.size(); ++i) {
        ClassSet prefix;
        prefix.classes.assign(set.classes.begin(), set.classes.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        try {
            check_classes(prefix);
        } catch (const std::invalid_argument& e) {
            std::string probe = "unused name";
            while (prefix.find(probe)) probe += "'";
            prefix.classes.back().name = probe;
            fail(file, "/classes/" + std::to_string(i) + (valid(prefix) ? "/name" : "/value") + ": " + e.what());
        }
    }
    check_classes(set);  // unreachable: some prefix fails when the whole does
    return set;
}

std::string classes_file_text(const ClassSet& classes) {
    check_classes(classes);
    std::string out = "{\n  \"classes\": [\n";
    for (std::size_t i = 0; i < classes.classes.size(); ++i) {
        const ClassInfo& c = classes.classes[i];
        out += "    {\"value\": " + std::to_string(c.value) + ", \"name\": " + quoted(c.name);
        if (c.colour) {
            static const char* hex = "0123456789abcdef";
            out += ", \"colour\": \"#";
            for (std::uint8_t v : *c.colour) {
                out += hex[v >> 4];
                out += hex[v & 15];
            }
            out += "\"";
        }
        out += i + 1 < classes.classes.size() ? "},\n" : "}\n";
    }
    out += "  ]\n}\n";
    return out;
}

}  // namespace chromasweep::annotations
