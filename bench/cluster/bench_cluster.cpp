// Cluster jobs on one 1280x1024 study render, one core (docs/benchmarks.md,
// "Discriminability"): for each (space, normalisation) the pipeline's job
// (features from the convert stage's 128-bin cell counts, EM, both
// silhouettes, ARI, NMI) and the same on exact features (every distinct
// colour through the double-precision formulas). The convert stage is its
// own job and runs before the clock starts. Prints one JSON object with each
// configuration's times and scores; --dump DIR writes each configuration's
// weighted points (exact and cells) as CSV (f1,..,fd,label,weight) so
// scripts/bench_cluster_report.py can fit scikit-learn on the same pixels.
//
// --seeds N refits the cells with N - 1 more seeds and reports how far the
// EM-dependent scores move with the seeding alone (beside how far they move
// between cells and exact features).
//
// Usage: bench_cluster [--reps N] [--shape S] [--camera K] [--lighting L]
//                      [--spaces A,B,..] [--dump DIR] [--seeds N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "stages/cluster.hpp"
#include "stages/convert.hpp"
#include "stages/distinct.hpp"
#include "stages/render/renderer.hpp"
#include "stages/render/study_scene.hpp"

namespace {

using namespace chromasweep;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void dump(const ClusterFeatures& f, const std::string& path) {
    std::ofstream out(path);
    char buf[64];
    for (std::size_t i = 0; i < f.size(); ++i) {
        for (int c = 0; c < f.dims; ++c) {
            std::snprintf(buf, sizeof buf, "%.17g,", f.x[i * static_cast<std::size_t>(f.dims) + static_cast<std::size_t>(c)]);
            out << buf;
        }
        out << f.label[i] << ',' << static_cast<std::uint64_t>(f.weight[i]) << '\n';
    }
}

nlohmann::json scores(const Discriminability& d, double seconds) {
    return {{"ms", seconds * 1e3},          {"points", d.points},           {"pixels", d.pixels},     {"clusters", d.clusters},
            {"silhouette_em", d.silhouette_em}, {"silhouette_gt", d.silhouette_gt}, {"ari", d.ari}, {"nmi", d.nmi},
            {"log_likelihood", d.log_likelihood}, {"iterations", d.iterations}, {"converged", d.converged}};
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 5, seeds = 1;
    render::StudySceneParams scene;
    std::string shape = "sphere";
    scene.shape = render::StudyShape::Sphere;
    scene.camera = 0;
    scene.lighting = 54;
    std::vector<Space> spaces;
    std::string dump_dir;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i], v = argv[i + 1];
        if (a == "--reps") reps = std::atoi(v.c_str());
        else if (a == "--shape") {
            const auto sh = render::study_shape_from_name(v);
            if (!sh) {
                std::cerr << "bench_cluster: unknown shape " << v << '\n';
                return 2;
            }
            scene.shape = *sh;
            shape = v;
        }
        else if (a == "--camera") scene.camera = std::atoi(v.c_str());
        else if (a == "--lighting") scene.lighting = std::atoi(v.c_str());
        else if (a == "--dump") dump_dir = v;
        else if (a == "--seeds") seeds = std::max(1, std::atoi(v.c_str()));
        else if (a == "--spaces") {
            std::stringstream ss(v);
            for (std::string s; std::getline(ss, s, ',');) {
                const auto sp = find_space(s);
                if (!sp) {
                    std::cerr << "bench_cluster: unknown space " << s << '\n';
                    return 2;
                }
                spaces.push_back(*sp);
            }
        } else {
            std::cerr << "bench_cluster: unknown option " << a << '\n';
            return 2;
        }
    }
    if (spaces.empty())
        for (const SpaceInfo& s : all_spaces()) spaces.push_back(s.space);

    const LabelledImage img = render::render_scene(render::study_scene(scene), {}).image;
    const DistinctColours colours = distinct_colours(img);
    nlohmann::json configs = nlohmann::json::array();
    double total_cells = 0, total_exact = 0, worst_cells = 0;
    for (const Space space : spaces)
        for (const bool normalised : {false, true}) {
            ConvertParams cp;
            cp.space = space;
            const CellCounts counts = convert_counts(colours, normalised, cp);
            const ClusterParams params;
            Discriminability cells, exact;
            double cells_s = 1e300, exact_s = 1e300;
            for (int r = 0; r < reps; ++r) {
                auto t = Clock::now();
                cells = discriminability(cell_features(counts, false), params);
                cells_s = std::min(cells_s, since(t));
                t = Clock::now();
                exact = discriminability(exact_features(colours, space, normalised, BlackConvention::Grey, false), params);
                exact_s = std::min(exact_s, since(t));
            }
            nlohmann::json by_seed = nlohmann::json::array();
            for (int seed = 1; seed < seeds; ++seed) {
                ClusterParams other;
                other.seed = static_cast<std::uint64_t>(seed);
                const Discriminability o = discriminability(cell_features(counts, false), other);
                by_seed.push_back({{"seed", seed}, {"silhouette_em", o.silhouette_em}, {"ari", o.ari}, {"nmi", o.nmi},
                                   {"log_likelihood", o.log_likelihood}});
            }
            const std::string label = std::string(name(space)) + (normalised ? "'" : "");
            if (!dump_dir.empty()) {
                const std::string stem = dump_dir + "/" + std::string(name(space)) + (normalised ? "_n" : "");
                dump(cell_features(counts, false), stem + "_cells.csv");
                dump(exact_features(colours, space, normalised, BlackConvention::Grey, false), stem + "_exact.csv");
            }
            total_cells += cells_s;
            total_exact += exact_s;
            worst_cells = std::max(worst_cells, cells_s);
            configs.push_back({{"space", label}, {"dims", channel_count(space)}, {"cells", scores(cells, cells_s)}, {"exact", scores(exact, exact_s)},
                               {"other_seeds", by_seed}});
        }
    const auto n = static_cast<double>(configs.size());
    std::cout << nlohmann::json{{"image", {{"shape", shape}, {"camera", scene.camera}, {"lighting", scene.lighting},
                                           {"width", img.rgb.cols}, {"height", img.rgb.rows},
                                           {"object_pixels", static_cast<std::uint64_t>(cv::countNonZero(img.labels))},
                                           {"distinct_colours", colours.colours}}},
                                {"mean_cells_ms", total_cells / n * 1e3},
                                {"worst_cells_ms", worst_cells * 1e3},
                                {"mean_exact_ms", total_exact / n * 1e3},
                                {"configs", configs}}
                     .dump()
              << std::endl;
    return 0;
}
