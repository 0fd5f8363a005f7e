// The Embree 3 renderer: one ray through each pixel centre for the exact
// label, n x n rays for colour, shading in linear light (ambient + Lambert +
// optional Blinn-Phong highlight, shadow rays for every light), then sRGB.
// Thread-safety: a Renderer is built once per scene and may render from one
// thread at a time; separate Renderers are independent.
#pragma once

#include <memory>

#include <opencv2/core.hpp>

#include "stages/image.hpp"
#include "stages/render/scene.hpp"

namespace chromasweep::render {

struct Rendered {
    LabelledImage image;  // 8-bit sRGB and labels
    cv::Mat depth;        // CV_32FC1 metres along the centre ray (0 where nothing is hit), if asked
    std::uint64_t rays = 0;  // primary + shadow rays traced
};

class Renderer {
public:
    explicit Renderer(const Scene& scene);  // builds the Embree scene; throws std::runtime_error
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    Rendered render(const RenderOptions& opt = {}) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Convenience: build and render.
Rendered render_scene(const Scene& scene, const RenderOptions& opt = {});

}  // namespace chromasweep::render
