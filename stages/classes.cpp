#include "stages/classes.hpp"

#include <stdexcept>

#include "stages/colour/groups.hpp"
#include "stages/detail/bytes.hpp"

namespace chromasweep {

const ClassInfo* ClassSet::find(std::uint8_t value) const {
    for (const auto& c : classes)
        if (c.value == value) return &c;
    return nullptr;
}

const ClassInfo* ClassSet::find(const std::string& name) const {
    for (const auto& c : classes)
        if (c.name == name) return &c;
    return nullptr;
}

std::string ClassSet::name_of(std::uint8_t value) const {
    const ClassInfo* c = find(value);
    return c ? c->name : "label" + std::to_string(value);
}

std::string ClassSet::names() const {
    std::string out;
    for (const auto& c : classes) out += (out.empty() ? "" : ", ") + c.name;
    return out;
}

const ClassSet& colour_wheel_classes() {
    static const ClassSet set = [] {
        ClassSet s;
        for (const ColourGroup& g : kGroups) s.classes.push_back({static_cast<std::uint8_t>(label_of(g)), std::string(g.code), g.srgb});
        return s;
    }();
    return set;
}

const std::shared_ptr<const ClassSet>& colour_wheel_classes_ptr() {
    static const std::shared_ptr<const ClassSet> p = std::make_shared<const ClassSet>(colour_wheel_classes());
    return p;
}

bool is_colour_wheel(const ClassSet* set) { return !set || *set == colour_wheel_classes(); }

void check_classes(const ClassSet& set) {
    if (set.classes.empty()) throw std::invalid_argument("no classes declared");
    for (std::size_t i = 0; i < set.classes.size(); ++i) {
        const ClassInfo& c = set.classes[i];
        const std::string which = "class " + std::to_string(c.value) + (c.name.empty() ? "" : " '" + c.name + "'");
        if (c.value == kBackgroundLabel || c.value == kIgnoreLabel)
            throw std::invalid_argument(which + ": values 1..254 name classes (0 is background, 255 ignore)");
        if (i > 0 && c.value <= set.classes[i - 1].value) throw std::invalid_argument(which + ": values must be ascending and given once");
        if (c.name.empty()) throw std::invalid_argument(which + ": a class needs a name");
        if (c.name.size() > 100) throw std::invalid_argument(which + ": a name is at most 100 bytes");
        for (unsigned char ch : c.name)
            if (ch < 0x20 || ch == 0x7f) throw std::invalid_argument(which + ": a name has no control characters");
        for (std::size_t k = 0; k < i; ++k)
            if (set.classes[k].name == c.name)
                throw std::invalid_argument(which + ": the name is also class " + std::to_string(set.classes[k].value) + "'s");
    }
}

void append_classes(std::vector<std::uint8_t>& out, const ClassSet& set) {
    detail::put_raw(out, static_cast<std::uint32_t>(set.classes.size()));
    for (const auto& c : set.classes) {
        detail::put_raw(out, c.value);
        detail::put_raw(out, static_cast<std::uint8_t>(c.colour.has_value()));
        const auto rgb = c.colour.value_or(std::array<std::uint8_t, 3>{});
        for (std::uint8_t v : rgb) detail::put_raw(out, v);
        detail::put_raw(out, static_cast<std::uint32_t>(c.name.size()));
        out.insert(out.end(), c.name.begin(), c.name.end());
    }
}

ClassSet read_classes(std::span<const std::uint8_t> b, std::size_t& at, const char* what) {
    ClassSet set;
    const auto n = detail::get_raw<std::uint32_t>(b, at, what);
    if (n > 254) throw std::runtime_error(std::string(what) + ": more classes than label values");
    for (std::uint32_t i = 0; i < n; ++i) {
        ClassInfo c;
        c.value = detail::get_raw<std::uint8_t>(b, at, what);
        const bool has_colour = detail::get_raw<std::uint8_t>(b, at, what) != 0;
        std::array<std::uint8_t, 3> rgb{};
        for (auto& v : rgb) v = detail::get_raw<std::uint8_t>(b, at, what);
        if (has_colour) c.colour = rgb;
        const auto len = detail::get_raw<std::uint32_t>(b, at, what);
        if (len > b.size() - at) throw std::runtime_error(std::string(what) + ": a class name longer than the data");
        c.name.assign(reinterpret_cast<const char*>(b.data() + at), len);
        at += len;
        set.classes.push_back(std::move(c));
    }
    try {
        check_classes(set);
    } catch (const std::invalid_argument& e) {
        throw std::runtime_error(std::string(what) + ": stored class set is invalid: " + e.what());
    }
    return set;
}

namespace {
constexpr std::uint32_t kClassTag = 0x53414c43;  // "CLAS"
}

void append_class_trailer(std::vector<std::uint8_t>& out, const std::shared_ptr<const ClassSet>& set) {
    if (is_colour_wheel(set.get())) return;
    detail::put_raw(out, kClassTag);
    append_classes(out, *set);
}

std::shared_ptr<const ClassSet> read_class_trailer(std::span<const std::uint8_t> b, std::size_t& at, const char* what) {
    if (at == b.size()) return nullptr;
    if (detail::get_raw<std::uint32_t>(b, at, what) != kClassTag) throw std::runtime_error(std::string(what) + ": trailing bytes");
    auto set = std::make_shared<const ClassSet>(read_classes(b, at, what));
    if (at != b.size()) throw std::runtime_error(std::string(what) + ": trailing bytes after the class set");
    return set;
}

}  // namespace chromasweep
