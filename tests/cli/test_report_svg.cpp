#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pipeline/report/svg.hpp"

namespace chromasweep::report {
namespace {

int count(const std::string& s, const std::string& what) {
    int n = 0;
    for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
    return n;
}

TEST(ReportSvg, NiceTicksAreRoundStepsCoveringTheRange) {
    EXPECT_EQ(nice_ticks(0, 1), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
    EXPECT_EQ(nice_ticks(0, 58.2), (std::vector<double>{0, 20, 40}));  // a step of at least (hi - lo) / 5: 11.6 -> 20
    EXPECT_EQ(nice_ticks(0.93, 1.0).size(), 4u);                        // 0.94, 0.96, 0.98, 1.00
    EXPECT_NEAR(nice_ticks(0.93, 1.0)[0], 0.94, 1e-12);
}

TEST(ReportSvg, EscapesMarkup) { EXPECT_EQ(escape_xml("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"); }

TEST(ReportSvg, ABarPerValueWithItsValueInItsTooltipAndNoneForMissing) {
    BarChart c;
    c.title = "t";
    c.categories = {"RGB", "HSV'", "Lab"};
    c.series = {{"recall", "#111111", {0.5, 0.25, std::nan("")}}, {"F", "#222222", {1.0, 0.75, 0.125}}};
    const std::string svg = render_svg(c);
    EXPECT_EQ(count(svg, "fill=\"#111111\"><title>"), 2);  // the NaN has no bar
    EXPECT_EQ(count(svg, "fill=\"#222222\"><title>"), 3);
    EXPECT_NE(svg.find("<title>HSV&#39;, recall: 0.25</title>"), std::string::npos);
    EXPECT_NE(svg.find("<title>Lab, F: 0.125</title>"), std::string::npos);
    // Heights are proportional to the values on a 0..1 axis.
    std::vector<double> heights;
    const std::string tail = "\" fill=\"#222222\"><title>";
    for (std::size_t at = svg.find(tail); at != std::string::npos; at = svg.find(tail, at + 1)) {
        const std::size_t start = svg.rfind("height=\"", at) + 8;
        heights.push_back(std::stod(svg.substr(start, at - start)));
    }
    ASSERT_EQ(heights.size(), 3u);
    EXPECT_NEAR(heights[1] / heights[0], 0.75, 0.01);
    EXPECT_NEAR(heights[2] / heights[0], 0.125, 0.01);
    EXPECT_EQ(svg.rfind("</svg>"), svg.size() - 7);
}

TEST(ReportSvg, AnAutomaticAxisEndsOnATickAboveTheTallestBar) {
    BarChart c;
    c.categories = {"a", "b"};
    c.series = {{"time", "#333333", {58.2, 33.0}}};
    const std::string svg = render_svg(c);
    EXPECT_NE(svg.find(">80</text>"), std::string::npos);  // 58.2 x 1.05 = 61.1, on steps of 20: 80
    EXPECT_EQ(svg.find(">100</text>"), std::string::npos);
}

TEST(ReportSvg, PrecisionRecallCurvesWithIsoFLinesAndOneLegendEntryForTheFaint) {
    XYChart c;
    c.iso_f = true;
    c.curves = {{"A", "#123456", {{0.2, 0.9}, {0.5, 0.8}}, false}, {"B", "#654321", {{0.3, 0.7}}, true}, {"C", "#abcdef", {{0.4, 0.6}}, true}};
    const std::string svg = render_svg(c);
    EXPECT_EQ(count(svg, "stroke=\"#123456\""), 1);       // A's curve
    EXPECT_EQ(count(svg, "stroke-dasharray=\"4 3\""), 8);  // F = 0.2 .. 0.9
    EXPECT_NE(svg.find(">2 others</text>"), std::string::npos);
    EXPECT_EQ(count(svg, "<title>A: R 0.500, P 0.800</title>"), 1);
    EXPECT_EQ(svg.find("#654321"), std::string::npos);  // faint curves are grey
}

}  // namespace
}  // namespace chromasweep::report
