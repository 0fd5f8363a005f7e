#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "pipeline/cli/colour_command.hpp"

namespace chromasweep::cli {
namespace {

struct Result {
    int status;
    std::string out, err;
};

Result run(ColourArgs args, const std::string& input) {
    std::istringstream in(input);
    std::ostringstream out, err;
    const int status = run_colour(args, in, out, err);
    return {status, out.str(), err.str()};
}

ColourArgs space(std::string s) {
    ColourArgs a;
    a.space = std::move(s);
    return a;
}

TEST(ColourCommand, PrintsOneLinePerInputWithTenSignificantDigits) {
    const Result r = run(space("Lab"), "255 0 0\n0 0 0\n");
    EXPECT_EQ(r.status, 0);
    EXPECT_EQ(r.out, "53.24058794 80.09416683 67.201537\n0 0 0\n");
    EXPECT_TRUE(r.err.empty());
}

TEST(ColourCommand, TwoChannelSpacesPrintTwoValues) {
    EXPECT_EQ(run(space("rg"), "100 50 50\n").out, "0.5 0.25\n");
}

TEST(ColourCommand, HuesInDegreesAndC1C2C3InRadians) {
    EXPECT_EQ(run(space("hsv"), "0 0 255\n").out, "240 1 1\n");
    EXPECT_EQ(run(space("C1C2C3"), "255 0 0\n").out, "1.570796327 0 0\n");
}

TEST(ColourCommand, PrimeOrFlagSelectsNormalisedInput) {
    ColourArgs flag = space("I1I2I3");
    flag.normalised = true;
    const std::string want = "0.3333333333 -0.5 -0.25\n";
    EXPECT_EQ(run(flag, "0 0 255\n").out, want);
    EXPECT_EQ(run(space("I1I2I3'"), "0 0 255\n").out, want);
}

TEST(ColourCommand, BlackConventionIsASwitch) {
    EXPECT_EQ(run(space("rg"), "0 0 0\n").out, "0.3333333333 0.3333333333\n");
    ColourArgs zero = space("rg");
    zero.black = "zero";
    EXPECT_EQ(run(zero, "0 0 0\n").out, "0 0\n");
    ColourArgs bad = space("rg");
    bad.black = "white";
    const Result r = run(bad, "0 0 0\n");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--black"), std::string::npos);
}

TEST(ColourCommand, ToleratesExtraWhitespaceAndBlankLines) {
    EXPECT_EQ(run(space("RGB"), "  255\t0   255  \n\n0 0 0").out, "1 0 1\n0 0 0\n");
}

TEST(ColourCommand, BadLineNamesItsNumberAndExitsTwo) {
    const struct {
        const char* input;
        const char* reason;
    } cases[] = {
        {"1 2 3\n4 5\n", "line 2: expected three integers"},
        {"1 2 3\n\n1 2 256\n", "line 3: 256 is outside 0-255"},
        {"1 2 x\n", "line 1: 'x' is not an integer"},
        {"1 2 3 4\n", "line 1: more than three values"},
        {"-1 2 3\n", "line 1: -1 is outside 0-255"},
        {"1.5 2 3\n", "line 1: '1.5' is not an integer"},
    };
    for (const auto& c : cases) {
        const Result r = run(space("HSV"), c.input);
        EXPECT_EQ(r.status, 2) << c.input;
        EXPECT_NE(r.err.find(c.reason), std::string::npos) << r.err;
    }
}

TEST(ColourCommand, LinesBeforeABadLineArePrinted) {
    const Result r = run(space("RGB"), "255 255 255\nnope\n");
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.out, "1 1 1\n");
}

TEST(ColourCommand, UnknownSpaceListsTheKnownOnes) {
    const Result r = run(space("LCh"), "1 2 3\n");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("unknown colour space 'LCh'"), std::string::npos);
    EXPECT_NE(r.err.find("C1C2C3"), std::string::npos);
    EXPECT_NE(r.err.find("xyY"), std::string::npos);
}

TEST(ColourCommand, AmbiguousCaseNamesBothCandidates) {
    const Result r = run(space("Xyz"), "");
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("ambiguous: XYZ xyz"), std::string::npos) << r.err;
}

TEST(ColourCommand, ListShowsEverySpaceOriginalAndPrimedWithRanges) {
    ColourArgs a;
    a.list = true;
    const Result r = run(a, "");
    EXPECT_EQ(r.status, 0);
    for (const char* line : {"\nXYZ        X [0, 0.950456]", "\nXYZ'", "\nI1I2I3'    I1 [0.333333, 0.333333]",
                             "\nLab        L [0, 100]  a [-86.1813, 98.2352]  b [-107.862, 94.4758]",
                             "H [0, 359.765] (circular", "\nxyY'", "\n# beyond the study",
                             "\nOklab      L [0, 1]", "\nOkLCh'", "h [0, 360] (circular",
                             "\nLogChroma' ", "\nLogInv     inv [-12.0006, 12.0006]"})
        EXPECT_NE(r.out.find(line), std::string::npos) << line;
    // A header, the study's 42 lines, a heading and the 16 lines beyond the study.
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 60);
    EXPECT_EQ(r.out.find("FisherLin"), std::string::npos);  // learned, not a conversion
}

}  // namespace
}  // namespace chromasweep::cli
