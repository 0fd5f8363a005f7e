// The learned spaces (stages/learned.hpp): Fisher's direction against an
// independent solution, the second direction's optimality on its plane, the
// exact ranges, backprojection over projected counts, the record's round trip,
// and the errors a user can make.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "stages/backproject.hpp"
#include "stages/colour/beyond.hpp"
#include "stages/colour/kernel.hpp"
#include "stages/learned.hpp"
#include "stages/templates.hpp"

namespace chromasweep {
namespace {

using Vec = std::array<double, 3>;

std::uint32_t rgb_cell(int r, int g, int b, int bins = 128) {
    auto bin = [bins](int v) { return static_cast<std::uint32_t>(std::min(bins - 1, v * bins / 255)); };
    return bin(r) + static_cast<std::uint32_t>(bins) * (bin(g) + static_cast<std::uint32_t>(bins) * bin(b));
}

// Three classes with spread along different axes, in RGB at 128 bins.
Templates training() {
    Templates t;
    t.space = Space::RGB;
    t.bins = 128;
    t.channels = 3;
    const int centres[3][3] = {{200, 40, 40}, {60, 160, 70}, {50, 60, 190}};
    for (int k = 0; k < 3; ++k) {
        ColourTemplate c;
        c.label = static_cast<std::uint8_t>(k + 1);
        std::vector<std::pair<std::uint32_t, std::uint32_t>> cells;
        for (int i = -3; i <= 3; ++i)
            for (int j = -2; j <= 2; ++j) {
                const int r = centres[k][0] + 6 * i, g = centres[k][1] + 4 * j + 2 * i, b = centres[k][2] + 3 * j;
                cells.push_back({rgb_cell(r, g, b), static_cast<std::uint32_t>(1 + (i + 3) * (j + 3))});
            }
        std::sort(cells.begin(), cells.end());
        for (const auto& [cell, n] : cells) {
            if (!c.cells.empty() && c.cells.back() == cell) {
                c.counts.back() += n;
            } else {
                c.cells.push_back(cell);
                c.counts.push_back(n);
            }
            c.pixels += n;
        }
        t.colours.push_back(c);
    }
    return t;
}

double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

struct Stats {
    Vec d;
    std::array<Vec, 3> sw;
};

// The class-vs-rest statistics, computed here on their own: weighted means,
// the pooled covariance (sum over both groups of n (x - m)(x - m)' / N), the ridge.
Stats stats_of(const Templates& t, std::uint8_t label, LearnedInput input, double ridge) {
    double n[2] = {0, 0};
    Vec m[2] = {{}, {}};
    for (const auto& c : t.colours)
        for (std::size_t i = 0; i < c.cells.size(); ++i) {
            const int g = c.label == label ? 0 : 1;
            const auto x = learned_input_of_cell(c.cells[i], t.bins, input);
            n[g] += c.counts[i];
            for (int a = 0; a < 3; ++a) m[g][a] += c.counts[i] * x[a];
        }
    for (int g = 0; g < 2; ++g)
        for (double& v : m[g]) v /= n[g];
    Stats s{};
    for (const auto& c : t.colours)
        for (std::size_t i = 0; i < c.cells.size(); ++i) {
            const int g = c.label == label ? 0 : 1;
            const auto x = learned_input_of_cell(c.cells[i], t.bins, input);
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) s.sw[a][b] += c.counts[i] * (x[a] - m[g][a]) * (x[b] - m[g][b]) / (n[0] + n[1]);
        }
    const double tr = s.sw[0][0] + s.sw[1][1] + s.sw[2][2];
    for (int a = 0; a < 3; ++a) s.sw[a][a] += ridge * tr / 3.0 + 1e-12;
    for (int a = 0; a < 3; ++a) s.d[a] = m[0][a] - m[1][a];
    return s;
}

// A 3 x 3 inverse by the adjugate: a different route from the stage's Cholesky.
std::array<Vec, 3> inverse(const std::array<Vec, 3>& a) {
    std::array<Vec, 3> c{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            c[j][i] = a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1];
        }
    const double det = a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0];
    for (auto& row : c)
        for (double& v : row) v /= det;
    return c;
}

Vec mul(const std::array<Vec, 3>& m, const Vec& v) { return {dot(m[0], v), dot(m[1], v), dot(m[2], v)}; }

double criterion(const Stats& s, const Vec& w) { return dot(w, s.d) * dot(w, s.d) / dot(w, mul(s.sw, w)); }

TEST(Learned, FirstDirectionIsFishersAndSecondIsTheBestOrthogonalOne) {
    for (const LearnedInput input : {LearnedInput::Linear, LearnedInput::Log}) {
        const Templates t = learn_templates(training(), {input, 1e-3, 64});
        ASSERT_TRUE(t.learned);
        EXPECT_EQ(t.space, input == LearnedInput::Linear ? Space::FisherLin : Space::FisherLog);
        ASSERT_EQ(t.learned->classes.size(), 3u);
        for (const ClassProjection& p : t.learned->classes) {
            const Stats s = stats_of(training(), p.label, input, 1e-3);
            Vec want = mul(inverse(s.sw), s.d);
            const double norm = std::sqrt(dot(want, want));
            for (double& v : want) v /= norm;
            for (int a = 0; a < 3; ++a) EXPECT_NEAR(p.w[0][a], want[a], 1e-9) << int(p.label);
            EXPECT_NEAR(dot(p.w[0], p.w[0]), 1.0, 1e-12);
            EXPECT_NEAR(dot(p.w[1], p.w[1]), 1.0, 1e-12);
            EXPECT_NEAR(dot(p.w[0], p.w[1]), 0.0, 1e-12);
            EXPECT_GT(dot(p.w[0], s.d), 0.0);  // towards the class
            EXPECT_NEAR(p.fisher, criterion(s, p.w[0]), 1e-9 * p.fisher);
            // On the plane normal to w1 no direction beats w2.
            const Vec u = p.w[1];
            const Vec v{p.w[0][1] * u[2] - p.w[0][2] * u[1], p.w[0][2] * u[0] - p.w[0][0] * u[2], p.w[0][0] * u[1] - p.w[0][1] * u[0]};
            const double best = criterion(s, p.w[1]);
            for (int k = 1; k < 360; ++k) {
                const double a = k * std::numbers::pi / 360.0;
                const Vec w{std::cos(a) * u[0] + std::sin(a) * v[0], std::cos(a) * u[1] + std::sin(a) * v[1],
                            std::cos(a) * u[2] + std::sin(a) * v[2]};
                EXPECT_LE(criterion(s, w), best * (1 + 1e-9)) << k;
            }
        }
    }
}

TEST(Learned, RangesAreExactOverTheCubeAndContainEveryCell) {
    for (const LearnedInput input : {LearnedInput::Linear, LearnedInput::Log}) {
        const Templates t = learn_templates(training(), {input, 1e-3, 64});
        for (const ClassProjection& p : t.learned->classes)
            for (int k = 0; k < 2; ++k) {
                double lo = 1e300, hi = -1e300;
                for (int corner = 0; corner < 8; ++corner) {
                    Vec x{};
                    for (int a = 0; a < 3; ++a) {
                        const bool on = (corner >> a) & 1;
                        x[a] = input == LearnedInput::Linear ? (on ? 1.0 : 0.0) : (on ? 0.0 : std::log(beyond::kLogFloor));
                    }
                    lo = std::min(lo, dot(p.w[k], x)), hi = std::max(hi, dot(p.w[k], x));
                }
                EXPECT_NEAR(p.range[k].lo, lo, 1e-12);
                EXPECT_NEAR(p.range[k].hi, hi, 1e-12);
                for (std::uint32_t cell : {0u, 128u * 128u * 128u - 1u, rgb_cell(10, 200, 30)}) {
                    const double v = dot(p.w[k], learned_input_of_cell(cell, 128, input));
                    EXPECT_GE(v, p.range[k].lo);
                    EXPECT_LE(v, p.range[k].hi);
                }
            }
    }
}

// An image's RGB counts: the training pixels again, plus a background label.
CellCounts image_counts(const Templates& rgb) {
    CellCounts img;
    img.space = Space::RGB;
    img.bins = rgb.bins;
    img.channels = 3;
    std::vector<std::tuple<std::uint32_t, std::uint8_t, std::uint32_t>> rows;
    for (const auto& c : rgb.colours)
        for (std::size_t i = 0; i < c.cells.size(); ++i) rows.push_back({c.cells[i], c.label, c.counts[i]});
    rows.push_back({rgb_cell(128, 128, 128), 0, 500});
    rows.push_back({rgb_cell(200, 40, 40), 0, 7});  // background the colour of class 1
    std::sort(rows.begin(), rows.end());
    for (const auto& [cell, label, n] : rows) {
        img.cells.push_back(cell), img.labels.push_back(label), img.counts.push_back(n);
        img.pixels += n;
    }
    return img;
}

TEST(Learned, BackprojectionIsEachClassInItsOwnProjection) {
    const Templates rgb = training();
    const Templates t = learn_templates(rgb, {LearnedInput::Log, 1e-3, 64});
    const CellCounts img = image_counts(rgb);
    for (const int bins : {16, 64}) {
        const Detections d = detect(img, t, {bins, 0.1, Binning::Count, Threshold::Theta});
        EXPECT_EQ(d.space, Space::FisherLog);
        EXPECT_EQ(d.bins, bins);
        ASSERT_EQ(d.colours.size(), 3u);
        for (const ColourDetection& c : d.colours) {
            // The same as projecting by hand and backprojecting that class alone.
            const CellCounts projected = project_counts(img, *t.learned, *t.learned->find(c.label), Space::FisherLog, 64);
            Templates one = t;
            one.learned = nullptr;
            one.colours = {*t.find(c.label)};
            const Detections alone = detect(projected, one, {bins, 0.1, Binning::Count, Threshold::Theta});
            EXPECT_EQ(c.tp, alone.colours[0].tp);
            EXPECT_EQ(c.fp, alone.colours[0].fp);
            EXPECT_EQ(c.fn, alone.colours[0].fn);
            EXPECT_EQ(c.positives, rgb.find(c.label)->pixels);
            EXPECT_EQ(c.tp + c.fn, c.positives);
        }
        EXPECT_GE(d.colours[0].fp, 7u);  // class 1's colour in the background is found as class 1
    }
}

TEST(Learned, RecordRoundTripsAndABareLearnedRecordIsRefused) {
    const Templates t = learn_templates(training(), {LearnedInput::Linear, 0.01, 32});
    const std::vector<std::uint8_t> bytes = encode_templates(t);
    const Templates back = decode_templates(bytes);
    ASSERT_TRUE(back.learned);
    EXPECT_EQ(encode_templates(back), bytes);
    EXPECT_EQ(back.learned->ridge, 0.01);
    EXPECT_EQ(back.learned->classes[1].w, t.learned->classes[1].w);
    Templates bare = t;
    bare.learned = nullptr;
    EXPECT_THROW(decode_templates(encode_templates(bare)), std::runtime_error);
    // The fixed spaces' records are unchanged: no trailer.
    const Templates rgb = training();
    EXPECT_FALSE(decode_templates(encode_templates(rgb)).learned);
}

// A record with one field changed, re-encoded as the encoder would write it.
template <class F>
std::vector<std::uint8_t> corrupted(F change) {
    Templates t = learn_templates(training(), {LearnedInput::Linear, 1e-3, 32});
    auto l = std::make_shared<LearnedProjections>(*t.learned);
    change(t, *l);
    t.learned = l;
    return encode_templates(t);
}

TEST(Learned, CorruptRecordsAreRefusedNotUsed) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    const std::vector<std::vector<std::uint8_t>> bad{
        corrupted([](Templates& t, LearnedProjections&) { t.bins = 0; }),
        corrupted([](Templates& t, LearnedProjections&) { t.bins = -16; }),
        corrupted([](Templates& t, LearnedProjections&) { t.channels = 3; }),
        corrupted([](Templates&, LearnedProjections& l) { l.classes[1].w[0][2] = nan; }),
        corrupted([](Templates&, LearnedProjections& l) { l.classes[0].range[1] = {1.0, -1.0}; }),
        corrupted([](Templates&, LearnedProjections& l) { l.classes[2].label = 9; }),
        corrupted([](Templates&, LearnedProjections& l) { l.input = LearnedInput::Log; }),
        corrupted([](Templates&, LearnedProjections& l) { l.rgb_bins = 0; }),
        corrupted([](Templates& t, LearnedProjections&) { t.colours[0].cells.back() = 32 * 32; }),
    };
    for (std::size_t k = 0; k < bad.size(); ++k) EXPECT_THROW(decode_templates(bad[k]), std::runtime_error) << k;
    // Cells beyond the bins in what a learn or backproject job is handed: an error, never a read past a table.
    Templates rgb = training();
    rgb.colours[1].cells.push_back(128u * 128u * 128u);
    rgb.colours[1].counts.push_back(1);
    EXPECT_THROW(learn_templates(rgb, {}), std::invalid_argument);
    const Templates t = learn_templates(training(), {});
    CellCounts img = image_counts(training());
    img.cells.back() = 128u * 128u * 128u + 5;
    EXPECT_THROW(detect(img, t, {32}), std::invalid_argument);
}

TEST(Learned, ErrorsNameTheProblem) {
    Templates lab = training();
    lab.space = Space::Lab;
    auto message = [](auto&& f) {
        try {
            f();
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message([&] { learn_templates(lab, {}); }).find("must be in RGB, got Lab"), std::string::npos);
    Templates one = training();
    one.colours.resize(1);
    EXPECT_NE(message([&] { learn_templates(one, {}); }).find("have 1 class(es)"), std::string::npos);
    EXPECT_NE(message([&] { learn_templates(training(), {LearnedInput::Linear, -1.0, 64}); }).find("ridge"), std::string::npos);
    const Templates t = learn_templates(training(), {});
    CellCounts img = image_counts(training());
    img.space = Space::HSV;
    EXPECT_NE(message([&] { detect(img, t, {32}); }).find("score an image's RGB counts, got HSV"), std::string::npos);
    img = image_counts(training());
    img.normalised = true;
    EXPECT_NE(message([&] { detect(img, t, {32}); }).find("trained on RGB"), std::string::npos);
    img = image_counts(training());
    img.black = BlackConvention::Zero;
    EXPECT_NE(message([&] { detect(img, t, {32}); }).find("black convention is zero, the learned templates' grey"), std::string::npos);
    EXPECT_THROW(cube_ranges(Space::FisherLin, {}), std::logic_error);
    const std::uint8_t px[3] = {1, 2, 3};
    float out[2];
    EXPECT_THROW(convert_pixels(Space::FisherLog, px, 1, out), std::invalid_argument);
}

}  // namespace
}  // namespace chromasweep
