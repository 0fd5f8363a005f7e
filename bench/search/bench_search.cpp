// Visual-search costs (docs/benchmarks.md, "Visual search").
//
// Usage: bench_search [--reps N] [--seed S] [--configuration C]
// In one process, on one thread, best of N after a warm-up:
//   office     make_office: the seeded office, its map and scene;
//   bvh        building the office's Embree scene (a Renderer), at the
//              search's Medium quality and at the default High;
//   look       one robot-camera render (320 x 256, shadows, depth) on a
//              built scene (Medium, and High), and the same with its own
//              scene build (High), as
//              every look did before a trial kept one Renderer: their
//              ratio is what that saves a look;
//   trial      every target from start 0 in C1C2C3 and with no colour:
//              seconds a trial, looks, and the trial in units of one look's
//              render (how much of a trial is rendering).
// Prints one JSON object a line; scripts/bench_search_report.py makes the table.
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "stages/render/renderer.hpp"
#include "stages/search/office.hpp"
#include "stages/search/search.hpp"

namespace {

using namespace chromasweep;
using Clock = std::chrono::steady_clock;

template <class F>
double best_of(int reps, F&& f) {
    f();  // warm-up
    double best = 1e300;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        f();
        best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
    }
    return best;
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 5, configuration = 0;
    std::uint64_t seed = 1;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--reps") reps = std::atoi(argv[i + 1]);
        else if (a == "--seed") seed = std::strtoull(argv[i + 1], nullptr, 10);
        else if (a == "--configuration") configuration = std::atoi(argv[i + 1]);
        else {
            std::cerr << "bench_search: unknown option " << a << " (known: --reps, --seed, --configuration)\n";
            return 2;
        }
    }
    if (reps < 1) {
        std::cerr << "bench_search: --reps must be at least 1\n";
        return 2;
    }
    search::OfficeParams op;
    op.seed = seed;
    op.configuration = configuration;
    const double office_s = best_of(reps, [&] { (void)search::make_office(op); });
    const search::Office office = search::make_office(op);
    const search::SearchParams defaults;
    const double bvh_high_s = best_of(reps, [&] { const render::Renderer r(office.scene); });
    const double bvh_s = best_of(reps, [&] { const render::Renderer r(office.scene, render::BuildQuality::Medium); });
    const render::Renderer renderer(office.scene, render::BuildQuality::Medium), high(office.scene);
    const search::Pose& start = office.starts[0];
    const render::Camera camera = search::robot_camera({start.x, start.z, 0.0}, start.yaw_deg, 0.0, defaults.width, defaults.height);
    render::RenderOptions ro;
    ro.depth = true;
    const double look_s = best_of(reps, [&] { (void)renderer.render(camera, ro); });
    const double look_high_s = best_of(reps, [&] { (void)high.render(camera, ro); });
    render::Scene scene = office.scene;
    scene.camera = camera;
    const double look_built_s = best_of(reps, [&] { (void)render::render_scene(scene, ro); });
    std::cout << nlohmann::json{{"what", "costs"},           {"primitives", office.scene.primitives.size()},
                                {"office_ms", 1e3 * office_s}, {"bvh_ms", 1e3 * bvh_s},
                                {"bvh_high_ms", 1e3 * bvh_high_s}, {"look_high_ms", 1e3 * look_high_s},
                                {"look_ms", 1e3 * look_s},     {"look_with_build_ms", 1e3 * look_built_s},
                                {"width", defaults.width},     {"height", defaults.height}}
                     .dump()
              << '\n';
    for (const bool colour : {true, false}) {
        double seconds = 0;
        int looks = 0, trials = 0;
        for (int t = 0; t < search::kTargets; ++t) {
            search::SearchParams p;
            p.target = t;
            if (colour) p.space = Space::C1C2C3;
            p.normalised = false;
            search::SearchResult r;
            seconds += best_of(std::max(1, reps / 2), [&] { r = search::run_search(office, 0, p); });
            looks += r.looks;
            ++trials;
        }
        std::cout << nlohmann::json{{"what", "trials"},
                                    {"space", colour ? "C1C2C3" : "none"},
                                    {"trials", trials},
                                    {"trial_ms", 1e3 * seconds / trials},
                                    {"looks", static_cast<double>(looks) / trials},
                                    {"look_ms", 1e3 * seconds / looks},
                                    {"trial_in_renders", seconds / trials / look_s}}
                         .dump()
                  << '\n';
    }
    return 0;
}
