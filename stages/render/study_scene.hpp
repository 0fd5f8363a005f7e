// The study's synthetic scene (Rasouli & Tsotsos, "Synthetic images";
// ../shared/SEARCH_AND_SCENES.md): twelve objects of one shape on a circle of
// radius 2 m, one per wheel colour; a 110-degree camera 1 m high on a 3 m
// circle, facing the nearest object from 1 m; one light 10 m up.
//
// Lighting index 0..131, the study's 132 lightings (docs/scenes.md says why):
//   0..11    a directional light, tilted 45 degrees from the vertical,
//            turned about the vertical axis in pi/6 steps, at one intensity;
//   12..131  a point light on an arc of radius 10 m over the scene: 5
//            positions in pi/6 steps within [-pi/3, pi/3] from the zenith, the
//            arc's plane turned 6 times within [-pi/2, pi], at 4 intensities:
//            index 12 + 30 * level + 6 * position + rotation.
#pragma once

#include <array>
#include <optional>
#include <string_view>
#include <utility>

#include "stages/image.hpp"
#include "stages/render/scene.hpp"

namespace chromasweep::render {

enum class StudyShape { Sphere, Cylinder, Cube };
enum class StudyMaterial { Matte, Glossy, Mixed };  // Mixed: every other object glossy

struct StudySceneParams {
    StudyShape shape = StudyShape::Sphere;
    int camera = 0;     // 0..11
    int lighting = 0;   // 0..131
    StudyMaterial material = StudyMaterial::Mixed;
    int width = 1280, height = 1024;
};

// The shapes and materials by name, in the order manifests list them.
inline constexpr std::array<std::pair<std::string_view, StudyShape>, 3> kStudyShapes{
    {{"sphere", StudyShape::Sphere}, {"cylinder", StudyShape::Cylinder}, {"cube", StudyShape::Cube}}};
inline constexpr std::array<std::pair<std::string_view, StudyMaterial>, 3> kStudyMaterials{
    {{"mixed", StudyMaterial::Mixed}, {"matte", StudyMaterial::Matte}, {"glossy", StudyMaterial::Glossy}}};

// A name of kStudyShapes or kStudyMaterials; nullopt otherwise.
std::optional<StudyShape> study_shape_from_name(std::string_view name);
std::optional<StudyMaterial> study_material_from_name(std::string_view name);

inline constexpr int kStudyCameras = 12;
inline constexpr int kStudyLightings = 132;

// The light of a lighting index (throws std::out_of_range outside 0..131).
Light study_lighting(int index);

Scene study_scene(const StudySceneParams& p);

// The render stage: the study's scene rendered.
struct StudyRenderParams {
    StudySceneParams scene;
    RenderOptions options;
};
// Shares work with the study renders before it (study_render.hpp).
LabelledImage render_study(const StudyRenderParams& p);

}  // namespace chromasweep::render
