// Renderer throughput on the study's scene (docs/benchmarks.md, "Renderer").
//
// Usage: bench_render [--reps N] [--width W] [--height H] [--camera K] [--lighting L] [--mode M]
// (--mode: that mode alone, e.g. to profile it)
// For each study shape, best of N after a warm-up render:
//   primary   1 thread, no shadow rays: the ray-casting rate alone;
//   shaded    1 thread, shadows: ms a render, Mrays/s (primary + shadow rays
//             cast, those the scene's bounds clear counted as if traced);
//   centre    1 thread, the centre rays alone (Renderer::centre_hits);
//   reused    shaded, given those centre hits: what a render costs whose
//             camera was traced for another light (Mrays/s counts the
//             centre rays as if traced);
//   bounds    reused, with every shadow ray traced and then with only those
//             the scene's bounds cannot clear (RenderOptions::
//             bound_shadow_rays): ms a render each, and the share traced;
//   split     one image on 2 threads (RenderOptions::threads = 2);
//   pairs     two images at once, one a thread, as the pipeline runs them:
//             wall time over two renders;
//   job       the render stage's job as the pipeline runs it, one thread, a
//             camera already traced: its parts' best-of-N times (scene and
//             Embree BVH built, shaded given the kept centre hits, distinct
//             colours counted, artifact encoded) and the whole.
// Prints one JSON object a line; scripts/bench_render_report.py makes the table.
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "stages/distinct.hpp"
#include "stages/image.hpp"
#include "stages/render/renderer.hpp"
#include "stages/render/study_render.hpp"
#include "stages/render/study_scene.hpp"

namespace {

using namespace chromasweep::render;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Timing {
    double seconds = 1e300;
    std::uint64_t rays = 0;
};

template <class F>
Timing best_of(int reps, F&& f) {
    f();  // warm-up
    Timing best;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        const std::uint64_t rays = f();
        const double s = seconds_since(t0);
        if (s < best.seconds) best = {s, rays};
    }
    return best;
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 5, width = 1280, height = 1024, camera = 0, lighting = 20;
    std::string only;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        const int v = std::atoi(argv[i + 1]);
        if (a == "--mode") only = argv[i + 1];
        else if (a == "--reps") reps = v;
        else if (a == "--width") width = v;
        else if (a == "--height") height = v;
        else if (a == "--camera") camera = v;
        else if (a == "--lighting") lighting = v;
        else {
            std::cerr << "bench_render: unknown option " << a << '\n';
            return 2;
        }
    }
    for (const char* name : {"sphere", "cylinder", "cube"}) {
        StudySceneParams p;
        p.shape = *study_shape_from_name(name);
        p.camera = camera;
        p.lighting = lighting;
        p.width = width;
        p.height = height;
        const Scene scene = study_scene(p);
        const Renderer renderer(scene);
        auto run = [&](bool shadows, int threads) {
            return [&renderer, shadows, threads] {
                RenderOptions o;
                o.shadows = shadows;
                o.threads = threads;
                return renderer.render(o).rays;
            };
        };
        auto report = [&](const char* mode, const Timing& t, int images) {
            nlohmann::json j = {{"shape", name},
                                {"mode", mode},
                                {"width", width},
                                {"height", height},
                                {"ms_per_render", 1e3 * t.seconds / images},
                                {"mrays_per_s", t.rays / t.seconds / 1e6},
                                {"rays_per_render", t.rays / images}};
            std::cout << j.dump() << std::endl;
        };
        auto wanted = [&](const char* mode) { return only.empty() || only == mode; };
        if (wanted("primary")) report("primary", best_of(reps, run(false, 1)), 1);
        if (wanted("shaded")) report("shaded", best_of(reps, run(true, 1)), 1);
        // The centre rays alone, and a shaded render given them (a render of
        // a camera already traced under another light, as the study's
        // lightings share theirs: stages/render/study_render.hpp).
        if (wanted("centre")) report("centre", best_of(reps, [&] { return static_cast<std::uint64_t>(renderer.centre_hits(scene.camera).camera().width) * height; }), 1);
        const CentreHits hits = renderer.centre_hits(scene.camera);
        if (wanted("reused")) report("reused", best_of(reps, [&] { return renderer.render(scene.camera, scene.lights, hits).rays; }), 1);
        if (wanted("bounds")) {
            RenderOptions every, bounded;
            every.bound_shadow_rays = false;
            const Timing all = best_of(reps, [&] { return renderer.render(scene.camera, scene.lights, hits, every).rays; });
            const Timing some = best_of(reps, [&] { return renderer.render(scene.camera, scene.lights, hits, bounded).rays; });
            const Rendered r = renderer.render(scene.camera, scene.lights, hits, bounded);
            // One sample a pixel: one centre ray each, the rest shadow rays.
            const double shadow_rays = static_cast<double>(r.rays) - static_cast<double>(width) * height;
            std::cout << nlohmann::json{{"shape", name},
                                        {"mode", "bounds"},
                                        {"width", width},
                                        {"height", height},
                                        {"lighting", lighting},
                                        {"ms_every_shadow_ray", 1e3 * all.seconds},
                                        {"ms_bounded", 1e3 * some.seconds},
                                        {"shadow_rays_traced_share", shadow_rays > 0 ? static_cast<double>(r.shadow_rays_traced) / shadow_rays : 0.0}}
                             .dump()
                      << std::endl;
        }
        if (wanted("split")) report("split", best_of(reps, run(true, 2)), 1);
        if (wanted("pairs"))
            report("pairs",
               best_of(reps,
                       [&] {
                           std::uint64_t other = 0;
                           std::thread t([&] { other = run(true, 1)(); });
                           const std::uint64_t mine = run(true, 1)();
                           t.join();
                           return mine + other;
                       }),
               2);
        if (!wanted("job")) continue;
        // The stage's job: what render_study and the registry's run do.
        StudyRenderParams job;
        job.scene = p;
        clear_study_memo();
        (void)render_study(job);  // traces this camera's centre hits
        const Timing build = best_of(reps, [&] {
            const Renderer r(study_scene(p));
            return std::uint64_t{0};
        });
        const Timing whole = best_of(reps, [&] {
            chromasweep::LabelledImage img = render_study(job);
            img.distinct = std::make_shared<const chromasweep::DistinctColours>(chromasweep::distinct_colours(img));
            return static_cast<std::uint64_t>(chromasweep::encode_labelled_image(img).size());
        });
        chromasweep::LabelledImage img = render_study(job);
        const Timing distinct = best_of(reps, [&] { return static_cast<std::uint64_t>(chromasweep::distinct_colours(img).keys.size()); });
        img.distinct = std::make_shared<const chromasweep::DistinctColours>(chromasweep::distinct_colours(img));
        const Timing encode = best_of(reps, [&] { return static_cast<std::uint64_t>(chromasweep::encode_labelled_image(img).size()); });
        const Timing shaded = best_of(reps, [&] { return renderer.render(scene.camera, scene.lights, hits).rays; });
        clear_study_memo();
        std::cout << nlohmann::json{{"shape", name},
                                    {"mode", "job"},
                                    {"width", width},
                                    {"height", height},
                                    {"ms_per_render", 1e3 * whole.seconds},
                                    {"ms_build", 1e3 * build.seconds},
                                    {"ms_shade", 1e3 * shaded.seconds},
                                    {"ms_distinct", 1e3 * distinct.seconds},
                                    {"ms_encode", 1e3 * encode.seconds},
                                    {"artifact_bytes", whole.rays}}
                         .dump()
                  << std::endl;
    }
    return 0;
}
