#include "stages/render/study_scene.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "stages/colour/groups.hpp"
#include "stages/render/renderer.hpp"

namespace chromasweep::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

constexpr double kDirectionalIntensity = 1.6;
// Irradiance at 10 m of 0.4, 0.8, 1.6 and 3.2: from dim to overexposed, like
// the study's low- and high-intensity samples.
constexpr double kPointIntensity[4] = {40, 80, 160, 320};

}  // namespace

std::optional<StudyShape> study_shape_from_name(std::string_view name) {
    for (const auto& [n, s] : kStudyShapes)
        if (n == name) return s;
    return std::nullopt;
}

std::optional<StudyMaterial> study_material_from_name(std::string_view name) {
    for (const auto& [n, m] : kStudyMaterials)
        if (n == name) return m;
    return std::nullopt;
}

Light study_lighting(int index) {
    if (index < 0 || index >= kStudyLightings) throw std::out_of_range("lighting index " + std::to_string(index) + " is outside 0..131");
    if (index < 12) {
        const double az = index * kPi / 6, tilt = kPi / 4;
        return {LightKind::Directional, {-std::sin(tilt) * std::cos(az), -std::cos(tilt), -std::sin(tilt) * std::sin(az)}, kDirectionalIntensity};
    }
    const int k = index - 12, level = k / 30, position = k % 30 / 6, rotation = k % 6;
    const double beta = (-2 + position) * kPi / 6;            // -pi/3 .. pi/3 from the zenith
    const double gamma = -kPi / 2 + rotation * (1.5 * kPi / 5);  // -pi/2 .. pi
    return {LightKind::Point, {10 * std::sin(beta) * std::cos(gamma), 10 * std::cos(beta), 10 * std::sin(beta) * std::sin(gamma)},
            kPointIntensity[level]};
}

Scene study_scene(const StudySceneParams& p) {
    if (p.camera < 0 || p.camera >= kStudyCameras) throw std::out_of_range("camera " + std::to_string(p.camera) + " is outside 0..11");
    Scene s;
    s.ambient = 0.1;
    s.background = {0, 0, 0};
    Primitive ground;
    ground.shape = Shape::Plane;
    ground.size = {60, 0, 0};
    ground.material.srgb = {150, 150, 145};
    ground.label = 0;
    s.primitives.push_back(ground);
    for (int i = 0; i < 12; ++i) {
        const double a = 2 * kPi * i / 12;
        Primitive o;
        switch (p.shape) {
            case StudyShape::Sphere:
                o.shape = Shape::Sphere;
                o.size = {0.25, 0, 0};
                o.position = {2 * std::cos(a), 0.25, 2 * std::sin(a)};
                break;
            case StudyShape::Cylinder:
                o.shape = Shape::Cylinder;
                o.size = {0.2, 0.25, 0};
                o.position = {2 * std::cos(a), 0.25, 2 * std::sin(a)};
                break;
            case StudyShape::Cube:
                o.shape = Shape::Box;
                o.size = {0.2, 0.2, 0.2};
                o.position = {2 * std::cos(a), 0.2, 2 * std::sin(a)};
                o.yaw_deg = -a * 180 / kPi;  // a face towards the centre
                break;
        }
        // Around the circle in wheel order, so neighbours are neighbouring hues.
        const ColourGroup& group = *group_of(kWheelOrder[static_cast<std::size_t>(i)]);
        const int label = label_of(group);
        o.material.srgb = group.srgb;
        const bool glossy = p.material == StudyMaterial::Glossy || (p.material == StudyMaterial::Mixed && i % 2 == 1);
        o.material.specular = glossy ? 0.5 : 0.0;
        o.label = static_cast<std::uint8_t>(label);
        s.primitives.push_back(o);
    }
    const double a = 2 * kPi * p.camera / 12;
    s.camera.position = {3 * std::cos(a), 1.0, 3 * std::sin(a)};
    s.camera.look_at = {2 * std::cos(a), 0.25, 2 * std::sin(a)};
    s.camera.hfov_deg = 110;
    s.camera.width = p.width;
    s.camera.height = p.height;
    s.lights = {study_lighting(p.lighting)};
    return s;
}

}  // namespace chromasweep::render
