#include "stages/learned.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "stages/colour/beyond.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/bytes.hpp"
#include "stages/templates.hpp"

namespace chromasweep {
namespace {

using Vec = std::array<double, 3>;
using Mat = std::array<Vec, 3>;

constexpr std::uint32_t kProjectionTag = 0x4e52454cu;  // "LERN"

// Weighted first and second moments of a group of input values.
struct Moments {
    double n = 0;
    Vec sum{};
    Mat outer{};

    void add(const Vec& x, double w) {
        n += w;
        for (int i = 0; i < 3; ++i) {
            sum[i] += w * x[i];
            for (int j = 0; j < 3; ++j) outer[i][j] += w * x[i] * x[j];
        }
    }
    void add(const Moments& o) {
        n += o.n;
        for (int i = 0; i < 3; ++i) {
            sum[i] += o.sum[i];
            for (int j = 0; j < 3; ++j) outer[i][j] += o.outer[i][j];
        }
    }
    Vec mean() const { return {sum[0] / n, sum[1] / n, sum[2] / n}; }
    Mat covariance() const {
        const Vec m = mean();
        Mat c{};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) c[i][j] = outer[i][j] / n - m[i] * m[j];
        return c;
    }
};

double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec mul(const Mat& m, const Vec& v) { return {dot(m[0], v), dot(m[1], v), dot(m[2], v)}; }

Vec cross(const Vec& a, const Vec& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec unit(const Vec& v) {
    const double n = std::sqrt(dot(v, v));
    return {v[0] / n, v[1] / n, v[2] / n};
}

// Solves a symmetric positive definite 3 x 3 system by Cholesky.
Vec solve_spd(const Mat& a, const Vec& b) {
    Mat l{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j <= i; ++j) {
            double s = a[i][j];
            for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
            if (i == j) {
                if (!(s > 0)) throw std::invalid_argument("learn: the within-class scatter is singular even with the ridge");
                l[i][i] = std::sqrt(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    Vec y{};
    for (int i = 0; i < 3; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
        y[i] = s / l[i][i];
    }
    Vec x{};
    for (int i = 2; i >= 0; --i) {
        double s = y[i];
        for (int k = i + 1; k < 3; ++k) s -= l[k][i] * x[k];
        x[i] = s / l[i][i];
    }
    return x;
}

// The exact range of w . x over the cube: x in [0, 1]^3 (linear) or
// [ln floor, 0]^3 (log); the extremes are at corners, which are 8-bit colours.
ChannelRange range_of(const Vec& w, LearnedInput input) {
    ChannelRange r{0.0, 0.0};
    for (int i = 0; i < 3; ++i) {
        const double a = input == LearnedInput::Linear ? 0.0 : std::log(beyond::kLogFloor) * w[i];
        const double b = input == LearnedInput::Linear ? w[i] : 0.0;
        r.lo += std::min(a, b);
        r.hi += std::max(a, b);
    }
    return r;
}

ClassProjection fisher(std::uint8_t label, const Moments& cls, const Moments& rest, const LearnParams& p) {
    // The pooled within-class covariance, each group weighted by its pixels
    // (Fisher's scatter over n; scikit-learn's LDA covariance).
    Mat sw{};
    const Mat a = cls.covariance(), b = rest.covariance();
    const double fa = cls.n / (cls.n + rest.n), fb = rest.n / (cls.n + rest.n);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) sw[i][j] = fa * a[i][j] + fb * b[i][j];
    const double reg = p.ridge * (sw[0][0] + sw[1][1] + sw[2][2]) / 3.0 + 1e-12;
    for (int i = 0; i < 3; ++i) sw[i][i] += reg;
    const Vec mc = cls.mean(), mr = rest.mean();
    const Vec d{mc[0] - mr[0], mc[1] - mr[1], mc[2] - mr[2]};
    ClassProjection out;
    out.label = label;
    Vec w1 = solve_spd(sw, d);
    if (!(dot(w1, w1) > 0)) w1 = {1.0, 0.0, 0.0};  // the class's mean is the rest's: any direction
    w1 = unit(w1);
    out.fisher = dot(w1, d) * dot(w1, d) / dot(w1, mul(sw, w1));
    // The plane normal to w1: an orthonormal basis (u, v).
    const Vec seed = std::abs(w1[0]) < 0.9 ? Vec{1.0, 0.0, 0.0} : Vec{0.0, 1.0, 0.0};
    const Vec u = unit(cross(w1, seed)), v = cross(w1, u);
    // In it the criterion is the 2-D Fisher problem: z = (Q' Sw Q)^-1 Q' d.
    const double s_uu = dot(u, mul(sw, u)), s_uv = dot(u, mul(sw, v)), s_vv = dot(v, mul(sw, v));
    const double du = dot(u, d), dv = dot(v, d);
    const double det = s_uu * s_vv - s_uv * s_uv;
    double zu = (s_vv * du - s_uv * dv) / det, zv = (s_uu * dv - s_uv * du) / det;
    if (!(zu * zu + zv * zv > 1e-30)) {
        // d lies along w1: the plane's direction of least within-class spread.
        const double t = 0.5 * std::atan2(2.0 * s_uv, s_uu - s_vv) + std::acos(-1.0) / 2.0;
        zu = std::cos(t), zv = std::sin(t);
    }
    Vec w2 = unit({zu * u[0] + zv * v[0], zu * u[1] + zv * v[1], zu * u[2] + zv * v[2]});
    if (dot(w1, d) < 0) w1 = {-w1[0], -w1[1], -w1[2]};
    const int big = static_cast<int>(std::max_element(w2.begin(), w2.end(), [](double x, double y) { return std::abs(x) < std::abs(y); }) - w2.begin());
    if (w2[big] < 0) w2 = {-w2[0], -w2[1], -w2[2]};
    out.w = {w1, w2};
    out.range = {range_of(w1, p.input), range_of(w2, p.input)};
    return out;
}

int bin_of(double v, const ChannelRange& r, int bins) {
    const double width = r.width();
    if (!(width > 0)) return 0;
    const double b = std::floor((v - r.lo) / width * bins);
    if (b < 0) return 0;
    if (b >= bins) return bins - 1;
    return static_cast<int>(b);
}

// learned_input_of_cell's values, each channel's bin centres tabulated once.
class CentreTable {
public:
    CentreTable(int bins, LearnedInput input) : n_(static_cast<std::uint32_t>(bins)), v_(static_cast<std::size_t>(bins)) {
        for (std::uint32_t v = 0; v < n_; ++v) v_[v] = learned_input_of_cell(v, bins, input)[0];
    }
    std::array<double, 3> operator()(std::uint32_t cell) const { return {v_[cell % n_], v_[cell / n_ % n_], v_[cell / n_ / n_]}; }

private:
    std::uint32_t n_;
    std::vector<double> v_;
};

}  // namespace

const ClassProjection* LearnedProjections::find(std::uint8_t label) const {
    for (const auto& c : classes)
        if (c.label == label) return &c;
    return nullptr;
}

Space learned_space(LearnedInput input) { return input == LearnedInput::Linear ? Space::FisherLin : Space::FisherLog; }

std::array<double, 3> learned_input_of_cell(std::uint32_t cell, int bins, LearnedInput input) {
    std::array<double, 3> x{};
    const auto n = static_cast<std::uint32_t>(bins);
    for (int c = 0; c < 3; ++c, cell /= n) {
        const double lin = srgb_to_linear((static_cast<double>(cell % n) + 0.5) / bins);
        x[c] = input == LearnedInput::Linear ? lin : std::log(std::max(lin, beyond::kLogFloor));
    }
    return x;
}

std::uint32_t learned_cell(const ClassProjection& c, const std::array<double, 3>& x, int bins) {
    const int b0 = bin_of(dot(c.w[0], x), c.range[0], bins), b1 = bin_of(dot(c.w[1], x), c.range[1], bins);
    return static_cast<std::uint32_t>(b0) + static_cast<std::uint32_t>(bins) * static_cast<std::uint32_t>(b1);
}

Templates learn_templates(const Templates& rgb, const LearnParams& p) {
    if (rgb.space != Space::RGB || rgb.learned)
        throw std::invalid_argument("learn: the training templates must be in RGB, got " + display_name(rgb.space, rgb.normalised) +
                                    " (give the learn node an RGB template node)");
    if (rgb.colours.size() < 2)
        throw std::invalid_argument("learn: a class is learned against the others, and the training templates have " +
                                    std::to_string(rgb.colours.size()) + " class(es)");
    if (p.bins < 2 || p.bins > 1024) throw std::invalid_argument("learn: bins must be in [2, 1024]");
    if (rgb.bins < 1 || rgb.bins > 1024 || rgb.channels != 3) throw std::invalid_argument("learn: RGB templates with " + std::to_string(rgb.bins) + " bins");
    const std::uint64_t rgb_cells = static_cast<std::uint64_t>(rgb.bins) * rgb.bins * rgb.bins;
    for (const ColourTemplate& t : rgb.colours)
        for (std::uint32_t cell : t.cells)
            if (cell >= rgb_cells) throw std::invalid_argument("learn: a template cell beyond " + std::to_string(rgb.bins) + " bins a channel");
    if (!(p.ridge >= 0)) throw std::invalid_argument("learn: ridge must be >= 0");
    const CentreTable centre(rgb.bins, p.input);
    std::vector<Moments> moments(rgb.colours.size());
    for (std::size_t k = 0; k < rgb.colours.size(); ++k) {
        const ColourTemplate& t = rgb.colours[k];
        for (std::size_t i = 0; i < t.cells.size(); ++i) moments[k].add(centre(t.cells[i]), static_cast<double>(t.counts[i]));
    }
    auto projections = std::make_shared<LearnedProjections>();
    projections->input = p.input;
    projections->ridge = p.ridge;
    projections->rgb_bins = rgb.bins;
    Templates out;
    out.space = learned_space(p.input);
    out.normalised = rgb.normalised;
    out.black = rgb.black;
    out.rounded = rgb.rounded;
    out.conversion = rgb.conversion;
    out.bins = p.bins;
    out.channels = 2;
    out.classes = rgb.classes;
    for (std::size_t k = 0; k < rgb.colours.size(); ++k) {
        Moments rest;
        for (std::size_t j = 0; j < rgb.colours.size(); ++j)
            if (j != k) rest.add(moments[j]);
        const ColourTemplate& t = rgb.colours[k];
        const ClassProjection proj = fisher(t.label, moments[k], rest, p);
        projections->classes.push_back(proj);
        // The class's template: its training cells in its own projection.
        std::vector<std::pair<std::uint32_t, std::uint32_t>> cells;
        cells.reserve(t.cells.size());
        for (std::size_t i = 0; i < t.cells.size(); ++i)
            cells.push_back({learned_cell(proj, centre(t.cells[i]), p.bins), t.counts[i]});
        std::sort(cells.begin(), cells.end());
        ColourTemplate lt;
        lt.label = t.label;
        lt.pixels = t.pixels;
        for (const auto& [cell, count] : cells) {
            if (!lt.cells.empty() && lt.cells.back() == cell) {
                lt.counts.back() += count;
            } else {
                lt.cells.push_back(cell);
                lt.counts.push_back(count);
            }
        }
        out.colours.push_back(std::move(lt));
    }
    out.learned = std::move(projections);
    return out;
}

std::vector<std::array<double, 3>> learned_inputs(const CellCounts& image, const LearnedProjections& projections) {
    if (image.space != Space::RGB)
        throw std::invalid_argument("backproject: learned templates score an image's RGB counts, got " + display_name(image.space, image.normalised));
    if (image.bins != projections.rgb_bins)
        throw std::invalid_argument("backproject: the image's RGB counts are at " + std::to_string(image.bins) + " bins, the learned templates' at " +
                                    std::to_string(projections.rgb_bins));
    const CentreTable centre(image.bins, projections.input);
    const std::uint64_t cells = static_cast<std::uint64_t>(image.bins) * image.bins * image.bins;
    std::vector<std::array<double, 3>> out(image.cells.size());
    for (std::size_t i = 0; i < image.cells.size(); ++i) {
        if (image.cells[i] >= cells) throw std::invalid_argument("backproject: an RGB cell beyond " + std::to_string(image.bins) + " bins a channel");
        out[i] = centre(image.cells[i]);
    }
    return out;
}

CellCounts project_counts(const CellCounts& image, const std::vector<std::array<double, 3>>& inputs, const ClassProjection& c, Space learned,
                          int bins) {
    CellCounts out = counts_like(image);
    out.space = learned;
    out.bins = bins;
    out.channels = 2;
    std::vector<std::uint64_t> packed(image.cells.size());  // cell << 40 | label << 32 | count
    for (std::size_t i = 0; i < image.cells.size(); ++i)
        packed[i] = std::uint64_t{learned_cell(c, inputs[i], bins)} << 40 | std::uint64_t{image.labels[i]} << 32 | image.counts[i];
    append_sorted_counts(packed, out);
    return out;
}

CellCounts project_counts(const CellCounts& image, const LearnedProjections& projections, const ClassProjection& c, Space learned,
                          int bins) {
    return project_counts(image, learned_inputs(image, projections), c, learned, bins);
}

void encode_projections(std::vector<std::uint8_t>& out, const LearnedProjections& p) {
    detail::put_raw(out, kProjectionTag);
    detail::put_raw(out, static_cast<std::int32_t>(p.input));
    detail::put_raw(out, p.ridge);
    detail::put_raw(out, static_cast<std::int32_t>(p.rgb_bins));
    detail::put_raw(out, static_cast<std::uint32_t>(p.classes.size()));
    for (const ClassProjection& c : p.classes) {
        detail::put_raw(out, c.label);
        for (const auto& w : c.w)
            for (double x : w) detail::put_raw(out, x);
        for (const auto& r : c.range) {
            detail::put_raw(out, r.lo);
            detail::put_raw(out, r.hi);
        }
        detail::put_raw(out, c.fisher);
    }
}

bool next_is_projections(std::span<const std::uint8_t> b, std::size_t at) {
    if (b.size() - at < 4) return false;
    std::size_t peek = at;
    return detail::get_raw<std::uint32_t>(b, peek, "projections") == kProjectionTag;
}

LearnedProjections decode_projections(std::span<const std::uint8_t> b, std::size_t& at, const char* what) {
    if (detail::get_raw<std::uint32_t>(b, at, what) != kProjectionTag) throw std::runtime_error(std::string(what) + ": not a projections trailer");
    LearnedProjections p;
    const auto input = detail::get_raw<std::int32_t>(b, at, what);
    if (input != 0 && input != 1) throw std::runtime_error(std::string(what) + ": unknown learned input " + std::to_string(input));
    p.input = static_cast<LearnedInput>(input);
    p.ridge = detail::get_raw<double>(b, at, what);
    p.rgb_bins = detail::get_raw<std::int32_t>(b, at, what);
    if (p.rgb_bins < 1 || p.rgb_bins > 1024 || !(p.ridge >= 0))
        throw std::runtime_error(std::string(what) + ": projections with " + std::to_string(p.rgb_bins) + " RGB bins");
    const auto n = detail::get_raw<std::uint32_t>(b, at, what);
    if (n > 255) throw std::runtime_error(std::string(what) + ": more projections than labels");
    for (std::uint32_t k = 0; k < n; ++k) {
        ClassProjection c;
        c.label = detail::get_raw<std::uint8_t>(b, at, what);
        for (auto& w : c.w)
            for (double& x : w) x = detail::get_raw<double>(b, at, what);
        for (auto& r : c.range) {
            r.lo = detail::get_raw<double>(b, at, what);
            r.hi = detail::get_raw<double>(b, at, what);
        }
        c.fisher = detail::get_raw<double>(b, at, what);
        p.classes.push_back(c);
    }
    return p;
}

}  // namespace chromasweep
