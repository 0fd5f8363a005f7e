// The HTML page's pieces that every section uses: escaping, file-name-safe
// names, images, colour swatches, and the figure files beside index.html.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace chromasweep::report {

// Text escaped for HTML and XML.
std::string h(std::string_view s);

// A file-name-safe form of a name: letters, digits, '-' kept, the rest '_'.
std::string slug(std::string_view s);

std::string img(const std::string& file, const std::string& alt);

// A small square of a colour group's wheel colour ("" for an unknown code).
std::string swatch(const std::string& code);

// A colour group's name ("blue-green"), or the code itself when unknown.
std::string colour_name(const std::string& code);

// The figure files of one experiment, named <experiment>-<section>-<n>.<ext>.
class Page {
public:
    Page(std::filesystem::path dir, const std::string& experiment);
    // Writes a figure file and returns its name (relative to the page).
    std::string figure(const std::string& section, const std::string& ext, const std::string& content);
    // The next figure's name (recorded as written); the caller writes the file.
    std::string figure_path(const std::string& section, const std::string& ext);
    // Throws std::runtime_error naming the file when it cannot be written.
    static void write(const std::filesystem::path& p, const std::string& content);
    const std::vector<std::string>& files() const { return files_; }
    const std::filesystem::path& dir() const { return dir_; }

private:
    std::filesystem::path dir_;
    std::string prefix_;
    std::map<std::string, int> count_;
    std::vector<std::string> files_;
};

}  // namespace chromasweep::report
