#include "pipeline/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace chromasweep::report {
namespace {

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", v);
    return buf;
}

std::string tick_label(double v, double step) {
    char buf[32];
    const int digits = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

const char* kFont = "font-family=\"Helvetica, Arial, sans-serif\"";

void header(std::ostringstream& o, int w, int h, const std::string& title) {
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w << ' ' << h << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    if (!title.empty())
        o << "<text x=\"" << w / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\" " << kFont << '>' << escape_xml(title)
          << "</text>\n";
}

}  // namespace

std::string palette(std::size_t i) {
    static const char* colours[] = {"#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000",
                                    "#7F7F7F", "#8C564B", "#17BECF", "#BCBD22"};
    return colours[i % (sizeof colours / sizeof colours[0])];
}

std::string escape_xml(std::string_view s) {
    std::string out;
    for (char ch : s) {
        switch (ch) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&#39;"; break;
            default: out += ch;
        }
    }
    return out;
}

std::vector<double> nice_ticks(double lo, double hi, int count) {
    if (!(hi > lo)) hi = lo + 1;
    const double raw = (hi - lo) / std::max(1, count);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    std::vector<double> t;
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) t.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
    return t;
}

std::string render_svg(const BarChart& c) {
    double top = c.y_max;
    if (std::isnan(top)) {
        top = c.y_min;
        for (const auto& s : c.series)
            for (double v : s.values)
                if (!std::isnan(v)) top = std::max(top, v);
        // Up to the first tick at or above 5 % over the tallest bar.
        const std::vector<double> t = nice_ticks(c.y_min, top * 1.05);
        if (t.size() > 1) {
            const double step = t[1] - t[0];
            top = c.y_min + std::ceil((top * 1.05 - c.y_min) / step - 1e-9) * step;
        }
    }
    if (!(top > c.y_min)) top = c.y_min + 1;
    std::size_t longest = 0;
    for (const auto& cat : c.categories) longest = std::max(longest, cat.size());
    const bool turn = longest * 7.0 * c.categories.size() > c.width - 90.0;
    const bool note = !c.marked_note.empty() && std::find(c.marked.begin(), c.marked.end(), true) != c.marked.end();
    const double left = 64, right = 16, top_px = c.series.size() > 1 || note ? 58 : 38;
    const double bottom = turn ? 26 + 6.2 * static_cast<double>(longest) : 44;
    const double pw = c.width - left - right, ph = c.height - top_px - bottom;
    auto y_of = [&](double v) { return top_px + ph * (1 - (std::clamp(v, c.y_min, top) - c.y_min) / (top - c.y_min)); };
    std::ostringstream o;
    header(o, c.width, c.height, c.title);
    // Legend.
    double lx = left;
    if (c.series.size() > 1)
        for (const auto& s : c.series) {
            o << "<rect x=\"" << num(lx) << "\" y=\"32\" width=\"12\" height=\"12\" fill=\"" << s.colour << "\"/>"
              << "<text x=\"" << num(lx + 16) << "\" y=\"42\" font-size=\"12\" " << kFont << '>' << escape_xml(s.name) << "</text>\n";
            lx += 28 + 7.0 * static_cast<double>(s.name.size());
        }
    if (note) {
        o << "<rect x=\"" << num(lx) << "\" y=\"32\" width=\"12\" height=\"12\" fill=\"#fff1c1\" stroke=\"#ccc\"/>"
          << "<text x=\"" << num(lx + 16) << "\" y=\"42\" font-size=\"12\" " << kFont << '>' << escape_xml(c.marked_note) << "</text>\n";
    }
    // Axes and grid.
    const std::vector<double> ticks = nice_ticks(c.y_min, top);
    const double tick_step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
    for (double t : ticks) {
        const double y = y_of(t);
        o << "<line x1=\"" << left << "\" y1=\"" << num(y) << "\" x2=\"" << num(left + pw) << "\" y2=\"" << num(y) << "\" stroke=\"#e4e4e4\"/>"
          << "<text x=\"" << left - 6 << "\" y=\"" << num(y + 4) << "\" text-anchor=\"end\" font-size=\"11\" " << kFont << '>'
          << tick_label(t, tick_step) << "</text>\n";
    }
    o << "<text transform=\"translate(16," << num(top_px + ph / 2) << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\" " << kFont << '>'
      << escape_xml(c.y_label) << "</text>\n";
    const double slot = c.categories.empty() ? pw : pw / static_cast<double>(c.categories.size());
    const double bar = slot * 0.8 / std::max<std::size_t>(1, c.series.size());
    for (std::size_t i = 0; i < c.categories.size(); ++i) {
        const double x0 = left + slot * static_cast<double>(i) + slot * 0.1;
        const bool marked = i < c.marked.size() && c.marked[i];
        if (marked)
            o << "<rect class=\"marked\" x=\"" << num(left + slot * static_cast<double>(i)) << "\" y=\"" << num(top_px) << "\" width=\"" << num(slot)
              << "\" height=\"" << num(ph) << "\" fill=\"#fff1c1\"/>\n";
        for (std::size_t s = 0; s < c.series.size(); ++s) {
            const double v = i < c.series[s].values.size() ? c.series[s].values[i] : std::nan("");
            if (std::isnan(v)) continue;
            const double y = y_of(v), base = y_of(std::max(c.y_min, 0.0));
            char value[32];
            std::snprintf(value, sizeof value, "%.4g", v);
            o << "<rect x=\"" << num(x0 + bar * static_cast<double>(s)) << "\" y=\"" << num(std::min(y, base)) << "\" width=\"" << num(std::max(bar - 1, 1.0))
              << "\" height=\"" << num(std::abs(base - y)) << "\" fill=\"" << c.series[s].colour << "\"><title>" << escape_xml(c.categories[i]) << ", "
              << escape_xml(c.series[s].name) << ": " << value << "</title></rect>\n";
            if (i < c.series[s].errors.size() && !std::isnan(c.series[s].errors[i][0]) && !std::isnan(c.series[s].errors[i][1])) {
                const double ex = x0 + bar * (static_cast<double>(s) + 0.5) - 0.5, y0 = y_of(c.series[s].errors[i][0]), y1 = y_of(c.series[s].errors[i][1]);
                const double cap = std::min(4.0, bar * 0.3);
                o << "<path class=\"error\" d=\"M" << num(ex) << ' ' << num(y0) << 'V' << num(y1) << "M" << num(ex - cap) << ' ' << num(y0) << 'H' << num(ex + cap)
                  << "M" << num(ex - cap) << ' ' << num(y1) << 'H' << num(ex + cap) << "\" stroke=\"#222\" stroke-width=\"1\" fill=\"none\"/>\n";
            }
        }
        const double cx = left + slot * (static_cast<double>(i) + 0.5), cy = top_px + ph + 14;
        o << "<text x=\"" << num(cx) << "\" y=\"" << num(cy) << "\" font-size=\"11\" " << kFont
          << (turn ? " text-anchor=\"end\" transform=\"rotate(-45 " + num(cx) + ' ' + num(cy) + ")\"" : std::string(" text-anchor=\"middle\""))
          << (marked ? " font-weight=\"bold\"" : "") << '>'
          << escape_xml(c.categories[i]) << "</text>\n";
    }
    o << "<line x1=\"" << left << "\" y1=\"" << num(top_px + ph) << "\" x2=\"" << num(left + pw) << "\" y2=\"" << num(top_px + ph)
      << "\" stroke=\"#333\"/><line x1=\"" << left << "\" y1=\"" << top_px << "\" x2=\"" << left << "\" y2=\"" << num(top_px + ph) << "\" stroke=\"#333\"/>\n";
    o << "</svg>\n";
    return o.str();
}

std::string render_svg(const XYChart& c) {
    const double left = 60, right = 150, top = 36, bottom = 48;
    const double pw = c.width - left - right, ph = c.height - top - bottom;
    auto x_of = [&](double v) { return left + pw * (v - c.x_min) / (c.x_max - c.x_min); };
    auto y_of = [&](double v) { return top + ph * (1 - (v - c.y_min) / (c.y_max - c.y_min)); };
    std::ostringstream o;
    header(o, c.width, c.height, c.title);
    const std::vector<double> xt = nice_ticks(c.x_min, c.x_max), yt = nice_ticks(c.y_min, c.y_max);
    for (double t : xt)
        o << "<line x1=\"" << num(x_of(t)) << "\" y1=\"" << top << "\" x2=\"" << num(x_of(t)) << "\" y2=\"" << num(top + ph) << "\" stroke=\"#eee\"/>"
          << "<text x=\"" << num(x_of(t)) << "\" y=\"" << num(top + ph + 16) << "\" text-anchor=\"middle\" font-size=\"11\" " << kFont << '>'
          << tick_label(t, xt.size() > 1 ? xt[1] - xt[0] : 1) << "</text>\n";
    for (double t : yt)
        o << "<line x1=\"" << left << "\" y1=\"" << num(y_of(t)) << "\" x2=\"" << num(left + pw) << "\" y2=\"" << num(y_of(t)) << "\" stroke=\"#eee\"/>"
          << "<text x=\"" << left - 6 << "\" y=\"" << num(y_of(t) + 4) << "\" text-anchor=\"end\" font-size=\"11\" " << kFont << '>'
          << tick_label(t, yt.size() > 1 ? yt[1] - yt[0] : 1) << "</text>\n";
    if (c.iso_f)
        for (double f : {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9}) {
            // P = F R / (2R - F), sampled across the plot, split where it leaves it.
            std::string d;
            bool inside = false;
            for (int i = 0; i <= 240; ++i) {
                const double r = c.x_min + (c.x_max - c.x_min) * i / 240.0;
                const double p = 2 * r - f > 0 ? f * r / (2 * r - f) : std::numeric_limits<double>::infinity();
                const bool in = p >= c.y_min && p <= c.y_max;
                if (in) d += (inside ? " L" : " M") + num(x_of(r)) + ' ' + num(y_of(p));
                inside = in;
            }
            if (d.empty()) continue;
            o << "<path d=\"" << d << "\" fill=\"none\" stroke=\"#bbb\" stroke-dasharray=\"4 3\"/>";
            // The label where the curve leaves the plot: its right edge, or else its top.
            const double at_right = 2 * c.x_max - f > 0 ? f * c.x_max / (2 * c.x_max - f) : -1;
            const double at_top = 2 * c.y_max - f > 0 ? f * c.y_max / (2 * c.y_max - f) : -1;
            if (at_right >= c.y_min && at_right <= c.y_max)
                o << "<text x=\"" << num(x_of(c.x_max) - 4) << "\" y=\"" << num(y_of(at_right) - 4) << "\" text-anchor=\"end\" font-size=\"10\" fill=\"#888\" "
                  << kFont << ">F=" << tick_label(f, 0.1) << "</text>";
            else if (at_top >= c.x_min && at_top <= c.x_max)
                o << "<text x=\"" << num(x_of(at_top) + 3) << "\" y=\"" << num(top + 11) << "\" font-size=\"10\" fill=\"#888\" " << kFont << ">F="
                  << tick_label(f, 0.1) << "</text>";
            o << '\n';
        }
    double ly = top + 4;
    int faint = 0;
    for (int pass = 0; pass < 2; ++pass)  // faint curves first, underneath
        for (const auto& cv : c.curves) {
            if (cv.faint != (pass == 0)) continue;
            const std::string colour = cv.faint ? "#c8c8c8" : cv.colour;
            std::string d;
            for (const auto& p : cv.points) d += (d.empty() ? "M" : " L") + num(x_of(p[0])) + ' ' + num(y_of(p[1]));
            if (cv.points.size() > 1)
                o << "<path d=\"" << d << "\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"" << (cv.faint ? "1" : "1.8") << "\"/>\n";
            for (const auto& p : cv.points) {
                char value[64];
                std::snprintf(value, sizeof value, "R %.3f, P %.3f", p[0], p[1]);
                o << "<circle cx=\"" << num(x_of(p[0])) << "\" cy=\"" << num(y_of(p[1])) << "\" r=\"" << (cv.faint ? "2" : "3.2") << "\" fill=\"" << colour
                  << "\"><title>" << escape_xml(cv.name) << ": " << value << "</title></circle>\n";
            }
            if (cv.faint) {
                ++faint;
                continue;
            }
            o << "<circle cx=\"" << num(left + pw + 16) << "\" cy=\"" << num(ly) << "\" r=\"4\" fill=\"" << colour << "\"/><text x=\"" << num(left + pw + 26)
              << "\" y=\"" << num(ly + 4) << "\" font-size=\"11\" " << kFont << '>' << escape_xml(cv.name) << "</text>\n";
            ly += 15;
        }
    if (faint > 0)
        o << "<circle cx=\"" << num(left + pw + 16) << "\" cy=\"" << num(ly) << "\" r=\"4\" fill=\"#c8c8c8\"/><text x=\"" << num(left + pw + 26) << "\" y=\""
          << num(ly + 4) << "\" font-size=\"11\" " << kFont << ">" << faint << " others</text>\n";
    o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << num(pw) << "\" height=\"" << num(ph) << "\" fill=\"none\" stroke=\"#333\"/>\n"
      << "<text x=\"" << num(left + pw / 2) << "\" y=\"" << num(top + ph + 36) << "\" text-anchor=\"middle\" font-size=\"12\" " << kFont << '>'
      << escape_xml(c.x_label) << "</text>\n"
      << "<text transform=\"translate(16," << num(top + ph / 2) << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\" " << kFont << '>'
      << escape_xml(c.y_label) << "</text>\n</svg>\n";
    return o.str();
}

}  // namespace chromasweep::report
