#include <gtest/gtest.h>

#include <set>
#include <string>

#include "stages/colour/space.hpp"

namespace chromasweep {
namespace {

TEST(Space, TheStudys21ThenEightBeyondInEnumOrderWithUniqueNames) {
    ASSERT_EQ(all_spaces().size(), 29u);
    ASSERT_EQ(study_spaces().size(), 21u);
    EXPECT_EQ(study_spaces().back().space, Space::xyY);
    EXPECT_TRUE(is_study_space(Space::xyY));
    EXPECT_FALSE(is_study_space(Space::Oklab));
    std::set<std::string> names;
    for (std::size_t i = 0; i < all_spaces().size(); ++i) {
        const SpaceInfo& s = all_spaces()[i];
        EXPECT_EQ(static_cast<std::size_t>(s.space), i);
        EXPECT_TRUE(names.insert(std::string(s.name)).second) << s.name;
        EXPECT_TRUE(s.channels >= 1 && s.channels <= 3) << s.name;
        for (int c = 0; c < s.channels; ++c) EXPECT_FALSE(s.channel_names[c].empty()) << s.name;
    }
}

TEST(Space, TwoChannelSpacesAreRgNoppCoppLogChromaAndLogInvHasOne) {
    for (const SpaceInfo& s : all_spaces()) {
        const bool two = s.space == Space::rg || s.space == Space::Nopp || s.space == Space::Copp ||
                         s.space == Space::LogChroma;
        EXPECT_EQ(s.channels, s.space == Space::LogInv ? 1 : two ? 2 : 3) << s.name;
    }
}

TEST(Space, HuesAreTheOnlyCircularChannels) {
    for (const SpaceInfo& s : all_spaces()) {
        const bool hue = s.space == Space::HSI || s.space == Space::HSV || s.space == Space::HSL;
        EXPECT_EQ(s.circular_channel, hue ? 0 : s.space == Space::OkLCh ? 2 : -1) << s.name;
    }
}

TEST(Space, NamesMatchCaseInsensitively) {
    EXPECT_EQ(find_space("c1c2c3"), Space::C1C2C3);
    EXPECT_EQ(find_space("LAB"), Space::Lab);
    EXPECT_EQ(find_space("ycrcb"), Space::YCrCb);
    EXPECT_EQ(find_space("nOpP"), Space::Nopp);
    EXPECT_EQ(find_space("XYY"), Space::xyY);
    EXPECT_EQ(find_space("uvw"), Space::UVW);
    EXPECT_EQ(find_space("oklch"), Space::OkLCh);
    EXPECT_EQ(find_space("cam16ucs"), Space::CAM16UCS);
    EXPECT_EQ(find_space("ictcp"), Space::ICtCp);
}

TEST(Space, ExactSpellingSeparatesXyzFromXYZ) {
    EXPECT_EQ(find_space("XYZ"), Space::XYZ);
    EXPECT_EQ(find_space("xyz"), Space::xyz);
    EXPECT_EQ(find_space("Xyz"), std::nullopt);
    EXPECT_EQ(case_insensitive_matches("Xyz").size(), 2u);
}

TEST(Space, UnknownNamesAreRejected) {
    EXPECT_EQ(find_space(""), std::nullopt);
    EXPECT_EQ(find_space("LCh"), std::nullopt);
    EXPECT_EQ(find_space("RGB "), std::nullopt);
}

TEST(Space, TrailingPrimeSelectsNormalised) {
    const auto s = parse_space_spec("XYZ'");
    ASSERT_TRUE(s);
    EXPECT_EQ(s->space, Space::XYZ);
    EXPECT_TRUE(s->normalised);
    const auto t = parse_space_spec("hsi");
    ASSERT_TRUE(t);
    EXPECT_FALSE(t->normalised);
    EXPECT_EQ(display_name(Space::HSI, true), "HSI'");
    EXPECT_FALSE(parse_space_spec("'"));
}

}  // namespace
}  // namespace chromasweep
