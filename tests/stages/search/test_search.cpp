#include <gtest/gtest.h>

#include <cmath>

#include "stages/search/search.hpp"

namespace chromasweep::search {
namespace {

// A bare 4 x 4 m room, walls all round, the red can on the floor at
// (2.8, 2.0) and the robot at (1.0, 2.0).
Office bare_room() {
    Office o;
    o.width = 4;
    o.depth = 4;
    render::Primitive floor;
    floor.shape = render::Shape::Plane;
    floor.position = {2, 0, 2};
    floor.size = {4, 0, 0};
    floor.material.srgb = {128, 118, 104};
    o.scene.primitives.push_back(floor);
    render::Primitive can;
    can.shape = render::Shape::Cylinder;
    can.size = {0.1, 0.15, 0};
    can.position = {2.8, 0.15, 2.0};
    can.material.srgb = {254, 39, 18};
    can.label = target_infos()[4].label;
    o.target_primitive.fill(0);
    o.target_primitive[4] = o.scene.primitives.size();
    o.target_centre[4] = can.position;
    o.scene.primitives.push_back(can);
    render::Light l;
    l.kind = render::LightKind::Point;
    l.vector = {2, 2.4, 2};
    l.intensity = 5;
    o.scene.lights.push_back(l);
    o.scene.ambient = 0.3;
    OccupancyMap m;
    m.cell = 0.1;
    m.nx = m.nz = 40;
    m.blocked.assign(1600, 0);
    for (int i = 0; i < 40; ++i) m.blocked[static_cast<std::size_t>(i)] = m.blocked[39u * 40u + static_cast<std::size_t>(i)] =
        m.blocked[static_cast<std::size_t>(i) * 40u] = m.blocked[static_cast<std::size_t>(i) * 40u + 39u] = 1;
    o.map = m;
    o.walls = m;
    for (auto& s : o.starts) s = {1.0, 2.0, 270.0};  // facing away from the can
    return o;
}

SearchParams small(std::optional<Space> space) {
    SearchParams p;
    p.target = 4;
    p.space = space;
    p.width = 96;
    p.height = 80;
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
}

}  // namespace
}  // namespace chromasweep::search
