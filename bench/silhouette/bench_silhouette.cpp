// The exact silhouette of 20,000 points (3-D, 12 labels) on one core
// (docs/benchmarks.md, "Silhouette"): chromasweep's pair-once, vectorised
// sum by cluster against the textbook O(n^2) loop, which must give the same
// value to 1e-9. Writes the points as CSV (--csv FILE) so
// scripts/bench_silhouette_report.py can time scikit-learn on the same data.
//
// Usage: bench_silhouette [--points N] [--reps R] [--csv FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "stages/silhouette.hpp"

int main(int argc, char** argv) {
    using Clock = std::chrono::steady_clock;
    int n = 20000, reps = 3;
    std::string csv;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--points") n = std::atoi(argv[i + 1]);
        else if (a == "--reps") reps = std::atoi(argv[i + 1]);
        else if (a == "--csv") csv = argv[i + 1];
        else {
            std::cerr << "bench_silhouette: unknown option " << a << '\n';
            return 2;
        }
    }
    // Twelve overlapping Gaussian blobs in the unit cube, distinct points.
    std::mt19937_64 rng(12);
    std::normal_distribution<double> noise(0.0, 0.08);
    std::vector<double> x;
    std::vector<std::uint32_t> label;
    chromasweep::WeightedPoints p;
    p.dims = 3;
    for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::uint32_t>(i % 12);
        const double f[3] = {0.5 + 0.35 * std::cos(k * 0.5236) + noise(rng), 0.5 + 0.35 * std::sin(k * 0.5236) + noise(rng), 0.2 + 0.05 * k + noise(rng)};
        x.insert(x.end(), f, f + 3);
        label.push_back(k);
        p.add(f, k);
    }
    if (!csv.empty()) {
        std::ofstream out(csv);
        char buf[128];
        for (int i = 0; i < n; ++i) {
            std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%u\n", x[3 * i], x[3 * i + 1], x[3 * i + 2], label[i]);
            out << buf;
        }
    }
    double best = 1e300, ours = 0;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        ours = chromasweep::silhouette_score(p);
        best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const auto t0 = Clock::now();
    const double reference = chromasweep::silhouette_reference(x, 3, label);
    const double ref_s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::cout << nlohmann::json{{"points", n},       {"silhouette", ours},  {"reference", reference}, {"difference", std::fabs(ours - reference)},
                                {"ours_ms", best * 1e3}, {"reference_ms", ref_s * 1e3}, {"ratio_to_reference", ref_s / best}}
                     .dump()
              << std::endl;
    return std::fabs(ours - reference) <= 1e-9 ? 0 : 1;
}
