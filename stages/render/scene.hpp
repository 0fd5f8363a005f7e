// The scene model shared by the synthetic dataset and the search simulator:
// primitives with transforms and materials, a pinhole camera, lights.
// World units are metres; y is up; the ground is the plane y = 0.
// docs/scenes.md describes the JSON form (parsed in pipeline/cli).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace chromasweep::render {

using Vec3 = std::array<double, 3>;

enum class Shape { Sphere, Box, Cylinder, Plane };

struct Material {
    std::array<std::uint8_t, 3> srgb{200, 200, 200};  // albedo as 8-bit sRGB
    double specular = 0.0;    // 0: matte (Lambert); > 0: glossy (Lambert + Blinn-Phong highlight)
    double shininess = 40.0;  // Blinn-Phong exponent
    bool operator==(const Material&) const = default;
};

// A sphere of radius size[0] centred at `position`; a box of half-extents
// size, centred at position, turned by yaw_deg about the vertical axis; a
// vertical cylinder of radius size[0] and half-height size[1] centred at
// position; a horizontal plane at height position[1] (size[0]: half-extent).
struct Primitive {
    Shape shape = Shape::Sphere;
    Vec3 position{0, 0, 0};
    Vec3 size{0.5, 0.5, 0.5};
    double yaw_deg = 0.0;
    Material material;
    std::uint8_t label = 0;  // ground truth written for its pixels (0: background)
    bool operator==(const Primitive&) const = default;
};

struct Camera {
    Vec3 position{0, 1, -3};
    Vec3 look_at{0, 0.5, 0};
    Vec3 up{0, 1, 0};
    double hfov_deg = 110.0;  // horizontal field of view
    int width = 1280, height = 1024;
    bool operator==(const Camera&) const = default;
};

enum class LightKind { Directional, Point };

struct Light {
    LightKind kind = LightKind::Directional;
    Vec3 vector{0, -1, 0};  // directional: the direction light travels; point: the position
    double intensity = 1.0; // directional: irradiance on a facing surface; point: at 1 m (falls off as 1/d^2)
};

struct Scene {
    std::vector<Primitive> primitives;
    std::vector<Light> lights;
    Camera camera;
    double ambient = 0.15;   // irradiance from everywhere, unshadowed
    double exposure = 1.0;   // scale before sRGB encoding
    std::array<std::uint8_t, 3> background{0, 0, 0};  // where a ray hits nothing
};

struct RenderOptions {
    int supersample = 1;  // n x n colour samples a pixel; labels always from the pixel centre
    bool shadows = true;
    bool depth = false;   // also return the distance to the first hit along each centre ray
    int threads = 1;      // threads for this one image (the pipeline runs images in parallel instead)
    // Shadow rays traced only where they may pass near an object (a packet
    // at a time, by bounding spheres and the planes' sides): false traces
    // every one, for checks; the image is the same either way.
    bool bound_shadow_rays = true;
};

}  // namespace chromasweep::render
