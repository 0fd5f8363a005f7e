// Figures for the HTML report (pipeline/report/html_report.hpp) as
// self-contained SVG: grouped bar charts and x-y charts (precision-recall
// with iso-F curves). Plain text out, no dependencies; sizes in px.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace chromasweep::report {

// One colour a series, cycling; chosen to stay apart in print and for the
// common colour-vision deficiencies (an Okabe-Ito-like set).
std::string palette(std::size_t i);

std::string escape_xml(std::string_view s);

// "Nice" axis ticks covering [lo, hi]: steps of 1, 2 or 5 x 10^k, about `count` of them.
std::vector<double> nice_ticks(double lo, double hi, int count = 5);

struct Series {
    std::string name, colour;
    std::vector<double> values;  // one a category; NaN: no bar
    std::vector<std::array<double, 2>> errors = {};  // optional, one a category: an error bar from [0] to [1] (NaN: none)
};

struct BarChart {
    std::string title, y_label;
    std::vector<std::string> categories;  // along x, labels turned 45 degrees when long
    std::vector<Series> series;           // bars side by side in each category
    std::vector<bool> marked;             // optional, one a category: shaded behind, its label bold (e.g. tied with the best)
    std::string marked_note;              // what the shading means, in the legend
    double y_min = 0, y_max = std::numeric_limits<double>::quiet_NaN();  // NaN: from the data
    int width = 1100, height = 380;
};
std::string render_svg(const BarChart& c);

struct Curve {
    std::string name, colour;
    std::vector<std::array<double, 2>> points;  // drawn in order, a dot at each
    bool faint = false;  // drawn thin and grey behind the others, one legend entry for all faint curves
};

struct XYChart {
    std::string title, x_label, y_label;
    double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
    std::vector<Curve> curves;
    bool iso_f = false;  // grey curves of constant F = 2PR/(P+R) at 0.2, 0.4, 0.6, 0.8
    int width = 620, height = 520;
};
std::string render_svg(const XYChart& c);

}  // namespace chromasweep::report
