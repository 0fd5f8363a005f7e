// The Embree 3 renderer: one ray through each pixel centre for the exact
// label, n x n rays for colour, traced as 16-ray packets (4 x 4 pixel tiles), shading in linear light (ambient + Lambert +
// optional Blinn-Phong highlight, shadow rays for every light), then sRGB.
// Thread-safety: render() is const and Embree's scene is read-only once
// built, so one Renderer may render from several threads; RenderOptions::threads
// splits one image into bands of rows over that many threads.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "stages/image.hpp"
#include "stages/render/scene.hpp"

namespace chromasweep::render {

struct Rendered {
    LabelledImage image;  // 8-bit sRGB and labels
    cv::Mat depth;        // CV_32FC1 metres along the centre ray (0 where nothing is hit), if asked
    std::uint64_t rays = 0;  // primary + shadow rays cast
    // Of the shadow rays, those Embree traced: the rest passed farther from
    // every object than its bounds (RenderOptions::bound_shadow_rays).
    std::uint64_t shadow_rays_traced = 0;
};

// How hard Embree works on the scene's BVH: High (the default) traces
// fastest and suits one large image; Medium builds about 3x faster for a
// scene rendered at low resolution (the visual search's office). The hits,
// and so the images, are the same either way; depths agree to float
// rounding (tested).
enum class BuildQuality { Medium, High };

class Renderer;

// The ray through every pixel centre of one camera's image, as Embree hit it:
// what renders of the same objects from the same camera under other lights
// share (the study's 132 lightings of each shape and camera). A render given
// them traces no centre ray and makes the same bits as one that traces them
// itself (it does exactly that: render() without hits makes them first).
// Any Renderer of the same objects (shapes, positions, sizes, turns, in the
// same order) and build quality can use them, whatever their materials.
class CentreHits {
public:
    const Camera& camera() const { return camera_; }
    std::size_t bytes() const { return hit_.size() * sizeof(hit_[0]) + geometry_.size() * sizeof(geometry_[0]); }

private:
    friend class Renderer;
    static constexpr std::uint16_t kNone = 0xFFFF;
    std::vector<Primitive> objects_;  // those they were traced on
    BuildQuality quality_ = BuildQuality::High;  // and their BVH's
    Camera camera_;
    std::vector<std::array<float, 4>> hit_;  // a pixel's distance, then Embree's geometric normal (not of unit length)
    std::vector<std::uint16_t> geometry_;    // Embree's geometry id, kNone where the ray hits nothing
};

class Renderer {
public:
    // Builds the Embree scene; throws std::runtime_error.
    explicit Renderer(const Scene& scene, BuildQuality quality = BuildQuality::High);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    Rendered render(const RenderOptions& opt = {}) const;
    // The same scene from another camera: one BVH serves many views (the
    // visual search renders every look of a trial from one Renderer).
    Rendered render(const Camera& camera, const RenderOptions& opt = {}) const;
    // The same objects from `camera` under `lights` (the scene's own are not
    // used), its centre rays taken from `hits`, which must be of this camera
    // and of these objects (throws std::invalid_argument if not).
    Rendered render(const Camera& camera, std::span<const Light> lights, const CentreHits& hits, const RenderOptions& opt = {}) const;
    // Every centre ray of `camera`'s image traced, on `threads` threads.
    CentreHits centre_hits(const Camera& camera, int threads = 1) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Linear light in [0, 1] (clamped outside) to an 8-bit sRGB value, rounded
// to nearest, exactly as lround(255 * encode(v)): a table lookup and one
// comparison with a precomputed threshold instead of a pow a channel (pow was
// 12 % of a render; a binary search over the thresholds, 40 %).
class SrgbEncoder {
public:
    static const SrgbEncoder& instance();
    std::uint8_t operator()(double linear) const {
        if (!(linear > 0.0)) return 0;  // NaN too
        if (linear >= 1.0) return 255;
        unsigned b = first_[static_cast<std::size_t>(linear * kBins)];
        b += linear >= threshold_[b];
        return static_cast<std::uint8_t>(b);
    }

private:
    SrgbEncoder();
    static constexpr std::size_t kBins = 4096;
    std::array<double, 256> threshold_{};  // [255] = infinity
    std::array<std::uint8_t, kBins> first_{};
};

// Convenience: build and render.
Rendered render_scene(const Scene& scene, const RenderOptions& opt = {});

}  // namespace chromasweep::render
