#include "pipeline/report/page.hpp"

#include <cctype>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "pipeline/report/svg.hpp"
#include "stages/colour/groups.hpp"

namespace chromasweep::report {

std::string h(std::string_view s) { return escape_xml(s); }

std::string slug(std::string_view s) {
    std::string out;
    for (char ch : s) out += std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' ? ch : '_';
    return out;
}

std::string img(const std::string& file, const std::string& alt) { return "<img src=\"" + h(file) + "\" alt=\"" + h(alt) + "\">"; }

std::string swatch(const std::string& code) {
    const ColourGroup* g = group_of(code);
    if (!g) return "";
    char buf[96];
    std::snprintf(buf, sizeof buf, "<span class=\"sw\" style=\"background:rgb(%d,%d,%d)\"></span>", g->srgb[0], g->srgb[1], g->srgb[2]);
    return buf;
}

std::string colour_name(const std::string& code) {
    const ColourGroup* g = group_of(code);
    return g ? std::string(g->name) : code;
}

Page::Page(std::filesystem::path dir, const std::string& experiment) : dir_(std::move(dir)), prefix_(slug(experiment)) {}

std::string Page::figure(const std::string& section, const std::string& ext, const std::string& content) {
    const std::string name = figure_path(section, ext);
    write(dir_ / name, content);
    return name;
}

std::string Page::figure_path(const std::string& section, const std::string& ext) {
    const std::string name = prefix_ + "-" + section + "-" + std::to_string(++count_[section]) + "." + ext;
    files_.push_back((dir_ / name).string());
    return name;
}

void Page::write(const std::filesystem::path& p, const std::string& content) {
    std::ofstream f(p, std::ios::binary);
    f << content;
    if (!f) throw std::runtime_error(p.string() + ": cannot write");
}

}  // namespace chromasweep::report
