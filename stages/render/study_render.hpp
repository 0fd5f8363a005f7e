// The render stage's kernel, render_study (declared in study_scene.hpp), and
// what consecutive study renders share, kept between them: the centre hits of
// the last few shapes and cameras (Renderer::centre_hits: 20-44 ms of a
// 60-100 ms render at 1280x1024, bench_render), which every lighting of a shape
// and camera traces alike, and the Renderers (Embree's BVH: 11 ms for the
// cylinders) of the last few shapes and materials, which every camera and
// lighting of them shares. A render given them makes the same bits as one
// without (tested), so the memo changes no result, only the time; the
// executor runs a shape and camera's renders one after another so that it is
// hit (the render stage's run_together, pipeline/registry/render.cpp).
// Thread-safety: render_study and the functions below may be called from any
// number of threads at once.
#pragma once

#include <cstddef>
#include <cstdint>

namespace chromasweep::render {

struct StudyMemoCounts {
    std::uint64_t traced = 0;  // renders that traced their centre rays
    std::uint64_t reused = 0;  // renders that took them from the memo
    std::size_t bytes = 0;     // centre hits held now
    std::size_t entries = 0;
    std::uint64_t renderers_built = 0;   // renders that built their Renderer
    std::uint64_t renderers_reused = 0;  // renders that took it from the memo
    std::size_t renderers = 0;           // Renderers held now
};

StudyMemoCounts study_memo_counts();

// The most centre hits kept, the cameras used last, dropped least recently
// used first: two at 1280x1024 (23.6 MB each), one for each of the two
// workers, each going through its own shape and camera; an image whose hits
// alone are more is rendered without keeping them.
inline constexpr std::size_t kStudyMemoBytes = 48u << 20;
// The most Renderers kept (a few MB each, the cylinders' BVH the largest):
// more than the two workers' shapes, so that neither evicts the other's.
inline constexpr std::size_t kStudyMemoRenderers = 4;

// Drops what the memo holds (its counts stay).
void clear_study_memo();

}  // namespace chromasweep::render
