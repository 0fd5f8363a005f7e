#include <gtest/gtest.h>

#include "pipeline/cli/scene_json.hpp"
#include "stages/render/study_scene.hpp"

namespace chromasweep::cli {
namespace {

using render::Scene;

void expect_same(const Scene& a, const Scene& b) {
    EXPECT_EQ(a.camera.position, b.camera.position);
    EXPECT_EQ(a.camera.look_at, b.camera.look_at);
    EXPECT_EQ(a.camera.up, b.camera.up);
    EXPECT_EQ(a.camera.hfov_deg, b.camera.hfov_deg);
    EXPECT_EQ(a.camera.width, b.camera.width);
    EXPECT_EQ(a.camera.height, b.camera.height);
    EXPECT_EQ(a.ambient, b.ambient);
    EXPECT_EQ(a.exposure, b.exposure);
    EXPECT_EQ(a.background, b.background);
    ASSERT_EQ(a.lights.size(), b.lights.size());
    for (std::size_t i = 0; i < a.lights.size(); ++i) {
        EXPECT_EQ(a.lights[i].kind, b.lights[i].kind) << i;
        EXPECT_EQ(a.lights[i].vector, b.lights[i].vector) << i;
        EXPECT_EQ(a.lights[i].intensity, b.lights[i].intensity) << i;
    }
    ASSERT_EQ(a.primitives.size(), b.primitives.size());
    for (std::size_t i = 0; i < a.primitives.size(); ++i) {
        const auto &p = a.primitives[i], &q = b.primitives[i];
        EXPECT_EQ(p.shape, q.shape) << i;
        EXPECT_EQ(p.position, q.position) << i;
        EXPECT_EQ(p.size, q.size) << i;
        EXPECT_EQ(p.yaw_deg, q.yaw_deg) << i;
        EXPECT_EQ(p.material.srgb, q.material.srgb) << i;
        EXPECT_EQ(p.material.specular, q.material.specular) << i;
        EXPECT_EQ(p.material.shininess, q.material.shininess) << i;
        EXPECT_EQ(p.label, q.label) << i;
    }
}

TEST(SceneJson, WritingThenParsingGivesTheSameSceneForEveryStudyShapeAndLightKind) {
    for (auto shape : {render::StudyShape::Sphere, render::StudyShape::Cylinder, render::StudyShape::Cube})
        for (int lighting : {0, 7, 12, 131}) {
            render::StudySceneParams p;
            p.shape = shape;
            p.camera = lighting % 12;
            p.lighting = lighting;
            const Scene s = render::study_scene(p);
            // Through text, as a user's file would be.
            const Scene back = parse_scene(nlohmann::json::parse(scene_to_json(s).dump()), "roundtrip.json");
            expect_same(s, back);
        }
}

TEST(SceneJson, HandWrittenSceneSurvivesTheRoundTrip) {
    const auto j = nlohmann::json::parse(R"({
      "camera": {"position": [1, 2, 3], "look_at": [0, 0.5, 0], "hfov_deg": 60, "width": 64, "height": 48},
      "ambient": 0.3, "exposure": 1.5, "background": [10, 20, 30],
      "lights": [{"type": "directional", "direction": [0.1, -1, 0.2], "intensity": 2},
                 {"type": "point", "position": [0, 9, 1], "intensity": 50}],
      "primitives": [{"shape": "plane", "height": -0.5, "half_extent": 20},
                     {"shape": "box", "position": [0, 0.2, 0], "half_extents": [0.1, 0.2, 0.3], "yaw_deg": 33, "colour": "vb", "label": 9},
                     {"shape": "cylinder", "radius": 0.1, "half_height": 0.4, "material": "glossy", "shininess": 12, "label": 3}]})");
    const Scene s = parse_scene(j, "hand.json");
    expect_same(s, parse_scene(scene_to_json(s), "again.json"));
    EXPECT_EQ(scene_to_json(s)["primitives"][2]["material"], "glossy");
}

}  // namespace
}  // namespace chromasweep::cli
