#include <gtest/gtest.h>

#include <cmath>

#include "stages/search/search.hpp"

namespace chromasweep::search {
namespace {

// A bare room `width` x `depth` m, walls all round (in the map; the
// renderer shows the floor and the can), the red can on the floor at
// (can_x, can_z) and the robot at (1.0, depth / 2) heading `yaw`.
Office room(double width, double depth, double can_x, double can_z, double yaw) {
    Office o;
    o.width = width;
    o.depth = depth;
    render::Primitive floor;
    floor.shape = render::Shape::Plane;
    floor.position = {width / 2, 0, depth / 2};
    floor.size = {std::max(width, depth), 0, 0};
    floor.material.srgb = {128, 118, 104};
    o.scene.primitives.push_back(floor);
    render::Primitive can;
    can.shape = render::Shape::Cylinder;
    can.size = {0.1, 0.15, 0};
    can.position = {can_x, 0.15, can_z};
    can.material.srgb = {254, 39, 18};
    can.label = target_infos()[4].label;
    o.target_primitive.fill(0);
    o.target_primitive[4] = o.scene.primitives.size();
    o.target_centre[4] = can.position;
    o.scene.primitives.push_back(can);
    render::Light l;
    l.kind = render::LightKind::Point;
    l.vector = {width / 2, 2.4, depth / 2};
    l.intensity = 5;
    o.scene.lights.push_back(l);
    o.scene.ambient = 0.3;
    OccupancyMap m;
    m.cell = 0.1;
    m.nx = static_cast<int>(std::lround(width / m.cell));
    m.nz = static_cast<int>(std::lround(depth / m.cell));
    m.blocked.assign(static_cast<std::size_t>(m.nx) * static_cast<std::size_t>(m.nz), 0);
    for (int k = 0; k < m.nz; ++k)
        for (int i = 0; i < m.nx; ++i)
            if (i == 0 || k == 0 || i == m.nx - 1 || k == m.nz - 1) m.blocked[m.index(i, k)] = 1;
    o.map = m;
    o.walls = m;
    for (auto& s : o.starts) s = {1.0, depth / 2, yaw};
    return o;
}

// 4 x 4 m, the can at (2.8, 2.0), the robot facing away from it.
Office bare_room() { return room(4, 4, 2.8, 2.0, 270.0); }

// 8 x 8 m, the can 6.4 m ahead of the robot: beyond recognition range
// (3 m), well within the colour cue's.
Office long_room() { return room(8, 8, 7.4, 4.0, 90.0); }

// A box on the floor in the given colour, labelled as background.
void add_decoy(Office& o, render::Vec3 at, std::array<std::uint8_t, 3> srgb) {
    render::Primitive b;
    b.shape = render::Shape::Box;
    b.size = {0.1, 0.15, 0.1};
    b.position = at;
    b.material.srgb = srgb;
    o.scene.primitives.push_back(b);
}

SearchParams small(std::optional<Space> space) {
    SearchParams p;
    p.target = 4;
    p.space = space;
    p.width = 96;
    p.height = 80;
    return p;
}

// A camera sharp enough to see the can far away.
SearchParams sharp(std::optional<Space> space) {
    SearchParams p = small(space);
    p.width = 192;
    p.height = 160;
    return p;
}

TEST(Search, FindsATargetInABareRoomWithAndWithoutColour) {
    const Office o = bare_room();
    for (const auto& space : {std::optional<Space>{}, std::optional<Space>{Space::C1C2C3}}) {
        const SearchResult r = run_search(o, 0, small(space));
        EXPECT_TRUE(r.found) << (space ? "C1C2C3" : "none");
        EXPECT_LE(r.looks, 12);
        ASSERT_EQ(r.trace.size(), static_cast<std::size_t>(r.looks));
        const Look& last = r.trace.back();
        EXPECT_GE(last.target_pixels, 8);
        EXPECT_GE(last.recognised_pixels, last.target_pixels / 2);
        // Time is travel, turning and looks: never less than the looks or the travel.
        EXPECT_GE(r.time, r.looks * 1.0 - 1e-9);
        EXPECT_GE(r.time, r.path_length / 0.35 - 1e-9);
        for (std::size_t i = 1; i < r.trace.size(); ++i) EXPECT_GT(r.trace[i].time, r.trace[i - 1].time);
    }
}

TEST(Search, TheSameTrialTwiceIsTheSame) {
    const Office o = bare_room();
    const SearchResult a = run_search(o, 0, small(Space::HSV)), b = run_search(o, 0, small(Space::HSV));
    EXPECT_EQ(a.found, b.found);
    EXPECT_EQ(a.looks, b.looks);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.path, b.path);
    EXPECT_EQ(a.floor_probability, b.floor_probability);
}

TEST(Search, LooksThatMissMoveProbabilityAwayFromWhatTheySaw) {
    // With the target removed the search runs to its time cap; the grid
    // stays a distribution, and the start's surroundings, looked at first,
    // end with less than their share of it.
    Office o = bare_room();
    o.scene.primitives.pop_back();
    SearchParams p = small(std::nullopt);
    p.time_cap = 40;
    const SearchResult r = run_search(o, 0, p);
    EXPECT_FALSE(r.found);
    EXPECT_GE(r.time, 40.0);
    double total = 0;
    for (double v : r.floor_probability) total += v;
    EXPECT_NEAR(total, 1.0, 1e-9);
    // The start's surroundings (within 1 m, looked at first) hold less than their share.
    double near = 0, cells = 0;
    for (int k = 0; k < r.grid_nz; ++k)
        for (int i = 0; i < r.grid_nx; ++i) {
            const double x = (i + 0.5) * 0.2, z = (k + 0.5) * 0.2;
            if (std::hypot(x - 1.0, z - 2.0) < 1.0) {
                near += r.floor_probability[static_cast<std::size_t>(k) * static_cast<std::size_t>(r.grid_nx) + static_cast<std::size_t>(i)];
                ++cells;
            }
        }
    EXPECT_LT(near, cells / (r.grid_nx * r.grid_nz));
}

TEST(Search, TheColourCueLeadsTheRobotToATargetSeenFarAway) {
    // The first look (from the start, towards the can) sees it 7.4 m away:
    // with colour, its voxel is raised and the robot goes straight there;
    // without, it sweeps the room from the start outwards.
    const Office o = long_room();
    const SearchResult colour = run_search(o, 0, sharp(Space::C1C2C3)), none = run_search(o, 0, sharp(std::nullopt));
    ASSERT_TRUE(colour.found);
    ASSERT_TRUE(none.found);
    EXPECT_GT(colour.trace.front().cue, 0);
    EXPECT_EQ(colour.trace.front().cue_on_target, colour.trace.front().cue);  // nothing else is red
    EXPECT_GT(colour.biased_voxels, 0);
    EXPECT_LE(colour.looks, 3);
    EXPECT_LT(colour.looks, none.looks);
    EXPECT_LT(colour.time, 0.6 * none.time);
    EXPECT_EQ(none.biased_voxels, 0);
    for (const Look& l : none.trace) EXPECT_EQ(l.cue, 0);
}

TEST(Search, OnlyTheCueSetsSpacesApart) {
    // With no surface eligible as a cue (cue_range = range_max), a colour
    // space searches exactly like the no-colour baseline: the detector is
    // the same for every space.
    const Office o = long_room();
    SearchParams c = small(Space::C1C2C3), n = small(std::nullopt);
    c.cue_range = n.cue_range = c.range_max;
    const SearchResult a = run_search(o, 0, c), b = run_search(o, 0, n);
    EXPECT_EQ(a.looks, b.looks);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.path, b.path);
    EXPECT_EQ(a.biased_voxels, 0);
}

TEST(Search, ACueIsWeighedInZedPixelsWhateverTheResolution) {
    // The first look is the same action at any resolution (P(view) comes
    // from the frustum, not the pixels) and sees the can, all of it in the
    // template's colour (backprojection 1), 6.4 m away. Its cue, in ZED
    // pixels, is then the can's apparent size at the study's resolution:
    // its silhouette (0.2 x 0.3 m) over the distance squared, in ZED pixel
    // solid angles (2 tan 55 deg / 1280)^2 shrunk by cos^3 of its angle
    // below the camera's axis (centre 0.95 m below, 6.4 m ahead): 304.
    // Each resolution samples the can's outline, so it lands within 20 %.
    const Office o = long_room();
    const double pixel = std::pow(2 * std::tan(55.0 * std::acos(-1.0) / 180.0) / 1280, 2);
    const double off_axis = std::atan(0.95 / 6.4), expected = 0.2 * 0.3 / (6.4 * 6.4) / (pixel * std::pow(std::cos(off_axis), 3));
    EXPECT_NEAR(expected, 304, 1);
    SearchParams p = sharp(Space::C1C2C3);
    double first_yaw = -1;
    for (int scale : {1, 2, 4}) {
        p.width = 192 * scale;
        p.height = 160 * scale;
        const Look l = run_search(o, 0, p).trace.front();
        if (first_yaw < 0) first_yaw = l.pose.yaw_deg;
        EXPECT_EQ(l.pose.yaw_deg, first_yaw) << p.width;
        EXPECT_EQ(l.cue, l.cue_on_target) << p.width;
        EXPECT_NEAR(l.cue / expected, 1.0, 0.2) << p.width << " x " << p.height;
    }
}

TEST(Search, ADecoyOfTheTargetsColourTakesPartOfTheCueAnotherColourNone) {
    Office same = long_room(), other = long_room();
    add_decoy(same, {7.4, 0.15, 3.0}, {254, 39, 18});
    add_decoy(other, {7.4, 0.15, 3.0}, {2, 71, 254});
    const Look s = run_search(same, 0, sharp(Space::C1C2C3)).trace.front(), t = run_search(other, 0, sharp(Space::C1C2C3)).trace.front();
    EXPECT_GT(s.cue, s.cue_on_target * 1.5);
    EXPECT_EQ(t.cue, t.cue_on_target);
    EXPECT_GT(t.cue, 0);
}

TEST(Search, RejectsBadParameters) {
    const Office o = bare_room();
    SearchParams p = small(std::nullopt);
    EXPECT_THROW(run_search(o, 4, p), std::invalid_argument);
    p.target = 6;
    EXPECT_THROW(run_search(o, 0, p), std::invalid_argument);
    p = small(std::nullopt);
    p.range_max = 0.4;
    EXPECT_THROW(run_search(o, 0, p), std::invalid_argument);
    p = small(std::nullopt);
    p.recognise_share = 0;
    EXPECT_THROW(run_search(o, 0, p), std::invalid_argument);
    p = small(std::nullopt);
    p.cue_range = 2.0;  // nearer than range_max
    EXPECT_THROW(run_search(o, 0, p), std::invalid_argument);
    p = small(std::nullopt);
    p.bias = -0.1;
    EXPECT_THROW(run_search(o, 0, p), std::invalid_argument);
}

}  // namespace
}  // namespace chromasweep::search
