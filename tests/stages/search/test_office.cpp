#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "stages/colour/groups.hpp"
#include "stages/render/renderer.hpp"
#include "stages/search/office.hpp"

namespace chromasweep::search {
namespace {

TEST(Office, SameSeedSameOfficeOtherSeedAnother) {
    const Office a = make_office({}), b = make_office({});
    ASSERT_EQ(a.scene.primitives.size(), b.scene.primitives.size());
    for (std::size_t i = 0; i < a.scene.primitives.size(); ++i) {
        EXPECT_EQ(a.scene.primitives[i].position, b.scene.primitives[i].position) << i;
        EXPECT_EQ(a.scene.primitives[i].material.srgb, b.scene.primitives[i].material.srgb) << i;
    }
    EXPECT_EQ(a.map.blocked, b.map.blocked);
    OfficeParams other;
    other.seed = 2;
    EXPECT_NE(make_office(other).map.blocked, a.map.blocked);
}

TEST(Office, HundredsOfDistractorsSomeNearTheTargetsColours) {
    for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
        OfficeParams p;
        p.seed = seed;
        const Office o = make_office(p);
        EXPECT_GE(o.distractors, 100) << "seed " << seed;
        EXPECT_GE(o.near_target_distractors, o.distractors / 5) << "seed " << seed;
        // Every primitive but the six targets is label 0; each target has its group's label and colour.
        std::set<std::size_t> targets(o.target_primitive.begin(), o.target_primitive.end());
        for (std::size_t i = 0; i < o.scene.primitives.size(); ++i) {
            if (targets.count(i)) continue;
            EXPECT_EQ(o.scene.primitives[i].label, 0) << i;
        }
        for (std::size_t t = 0; t < kTargets; ++t) {
            const auto& q = o.scene.primitives[o.target_primitive[t]];
            const TargetInfo& info = target_infos()[t];
            EXPECT_EQ(q.label, info.label);
            EXPECT_EQ(std::string_view(kGroups[info.label - 1u].code), info.code);
            EXPECT_EQ(q.material.srgb[0], kGroups[info.label - 1u].srgb[0]);
        }
    }
}

TEST(Office, ConfigurationsRotateEachTargetThroughEverySlot) {
    std::set<std::array<double, 2>> slots;
    std::array<std::set<std::array<double, 2>>, kTargets> visited;
    for (int c = 0; c < kTargets; ++c) {
        OfficeParams p;
        p.configuration = c;
        const Office o = make_office(p);
        for (std::size_t t = 0; t < kTargets; ++t) {
            const std::array<double, 2> at{std::round(o.target_centre[t][0] * 1e6), std::round(o.target_centre[t][2] * 1e6)};
            slots.insert(at);
            visited[t].insert(at);
        }
    }
    EXPECT_EQ(slots.size(), static_cast<std::size_t>(kTargets));
    for (std::size_t t = 0; t < kTargets; ++t) EXPECT_EQ(visited[t], slots) << target_infos()[t].name;
}

TEST(Office, StartsAreFreeFarFromTargetsAndConnected) {
    for (int c = 0; c < 3; ++c) {
        OfficeParams p;
        p.configuration = c;
        const Office o = make_office(p);
        const OccupancyMap free = o.map.inflated(p.robot_radius);
        for (const Pose& s : o.starts) {
            EXPECT_FALSE(free.at(free.col(s.x), free.row(s.z)));
            for (const auto& t : o.target_centre) EXPECT_GE(std::hypot(t[0] - s.x, t[2] - s.z), 2.0);
        }
        for (std::size_t i = 1; i < kStarts; ++i) {
            const auto path = plan_path(free, o.starts[0].x, o.starts[0].z, o.starts[i].x, o.starts[i].z);
            ASSERT_TRUE(path.has_value()) << "start " << i << " not reachable from start 0";
            EXPECT_GE(path->length, std::hypot(o.starts[i].x - o.starts[0].x, o.starts[i].z - o.starts[0].z) - 0.15);
        }
    }
}

TEST(Office, TheMapBlocksWallsAndFurniture) {
    const Office o = make_office({});
    // The wall at x = 5 is blocked away from its doors, open in them.
    EXPECT_TRUE(o.map.at(o.map.col(5.0), o.map.row(0.7)));
    EXPECT_FALSE(o.map.at(o.map.col(5.0), o.map.row(2.0)));
    EXPECT_TRUE(o.map.at(o.map.col(5.0), o.map.row(4.0)));
    // Every target stands on something blocked (a desk or a shelf).
    for (const auto& t : o.target_centre) EXPECT_TRUE(o.map.at(o.map.col(t[0]), o.map.row(t[2])));
}

TEST(Office, ARobotViewShowsOnlyTargetLabels) {
    const Office o = make_office({});
    std::set<int> seen;
    for (std::size_t s = 0; s < kStarts; ++s)
        for (double pan : {0.0, 90.0, 180.0, 270.0}) {
            render::Scene scene = o.scene;
            scene.camera = robot_camera(o.starts[s], pan, 0.0, 160, 128);
            const render::Rendered r = render::render_scene(scene, {});
            for (int y = 0; y < r.image.labels.rows; ++y)
                for (int x = 0; x < r.image.labels.cols; ++x) seen.insert(r.image.labels.at<std::uint8_t>(y, x));
        }
    std::set<int> allowed{0};
    for (const auto& t : target_infos()) allowed.insert(t.label);
    for (int l : seen) EXPECT_TRUE(allowed.count(l)) << l;
    EXPECT_GT(seen.size(), 1u) << "no target in sixteen views";
}

TEST(Office, OneMediumQualitySceneRendersEveryViewAsAFreshBuildWould) {
    // A trial builds the office's Embree scene once, at Medium quality, and
    // renders every look from it with the look's camera: the images and
    // labels must be those of a scene built for that camera alone, the
    // depths too up to float rounding (Embree's BVH layout changes the
    // order of a few operations: measured 2.4e-7 m at most).
    const Office o = make_office({});
    const render::Renderer shared(o.scene, render::BuildQuality::Medium);
    render::RenderOptions opt;
    opt.depth = true;
    for (double pan : {0.0, 135.0}) {
        render::Scene scene = o.scene;
        scene.camera = robot_camera(o.starts[1], pan, -20.0, 200, 160);
        const render::Rendered fresh = render::render_scene(scene, opt), reused = shared.render(scene.camera, opt);
        EXPECT_EQ(cv::norm(fresh.image.rgb, reused.image.rgb, cv::NORM_INF), 0.0) << pan;
        EXPECT_EQ(cv::norm(fresh.image.labels, reused.image.labels, cv::NORM_INF), 0.0) << pan;
        EXPECT_LE(cv::norm(fresh.depth, reused.depth, cv::NORM_INF), 1e-6) << pan;
        EXPECT_GT(cv::countNonZero(fresh.depth > 0), 200 * 160 / 2);
    }
}

TEST(PlanPath, StraightAroundAndBlocked) {
    OccupancyMap m;
    m.cell = 0.1;
    m.nx = 50;
    m.nz = 50;
    m.blocked.assign(2500, 0);
    auto straight = plan_path(m, 0.05, 0.05, 2.05, 0.05);
    ASSERT_TRUE(straight.has_value());
    EXPECT_NEAR(straight->length, 2.0, 1e-9);
    EXPECT_EQ(straight->points.size(), 21u);
    auto diagonal = plan_path(m, 0.05, 0.05, 1.05, 1.05);
    EXPECT_NEAR(diagonal->length, 10 * std::sqrt(2.0) * 0.1, 1e-9);
    for (int k = 0; k < 45; ++k) m.blocked[static_cast<std::size_t>(k) * 50 + 25] = 1;  // a wall with a gap at the top
    auto around = plan_path(m, 1.05, 0.05, 4.05, 0.05);
    ASSERT_TRUE(around.has_value());
    EXPECT_GT(around->length, 2 * 4.4);
    for (const auto& pt : around->points) EXPECT_FALSE(m.at(m.col(pt[0]), m.row(pt[1])));
    for (int k = 45; k < 50; ++k) m.blocked[static_cast<std::size_t>(k) * 50 + 25] = 1;  // closed
    EXPECT_FALSE(plan_path(m, 1.05, 0.05, 4.05, 0.05).has_value());
    EXPECT_FALSE(plan_path(m, 2.55, 0.05, 0.05, 0.05).has_value());  // starting on a wall
}

}  // namespace
}  // namespace chromasweep::search
