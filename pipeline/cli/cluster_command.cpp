#include "pipeline/cli/cluster_command.hpp"

#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/cli/csv_points.hpp"
#include "stages/gaussian_mixture.hpp"

namespace chromasweep::cli {

int run_cluster(const ClusterArgs& a, std::istream& in, std::ostream& out, std::ostream& err) {
    LabelledRows rows;
    if (!read_labelled_csv(in, "cluster", rows, err)) return 2;
    if (rows.size() == 0) {
        err << "chromasweep cluster: no rows on standard input (expected f1,...,fd,label)\n";
        return 2;
    }
    if (rows.dims > kMixtureMaxDims) {
        err << "chromasweep cluster: " << rows.dims << " features a row; at most " << kMixtureMaxDims << " are supported\n";
        return 2;
    }
    // Identical (features, label) rows become one weighted point, as pixels do in the stage.
    const auto d = static_cast<std::size_t>(rows.dims);
    ClusterFeatures f;
    f.dims = rows.dims;
    std::map<std::pair<std::uint32_t, std::vector<double>>, std::size_t> index;
    std::vector<std::size_t> point_of(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
        std::vector<double> key(rows.x.begin() + static_cast<std::ptrdiff_t>(r * d), rows.x.begin() + static_cast<std::ptrdiff_t>((r + 1) * d));
        const auto [it, added] = index.emplace(std::make_pair(rows.label[r], key), f.size());
        if (added) {
            f.x.insert(f.x.end(), key.begin(), key.end());
            f.label.push_back(rows.label[r]);
            f.weight.push_back(0.0);
        }
        f.weight[it->second] += 1.0;
        point_of[r] = it->second;
    }
    f.pixels = rows.size();
    try {
        GaussianMixture g;
        const Discriminability s = discriminability(f, a.params, &g);
        auto number = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
        nlohmann::json j{{"samples", s.pixels},
                         {"points", s.points},
                         {"groups", s.groups},
                         {"clusters", s.clusters},
                         {"silhouette_em", number(s.silhouette_em)},
                         {"silhouette_gt", number(s.silhouette_gt)},
                         {"ari", s.ari},
                         {"nmi", s.nmi},
                         {"log_likelihood", s.log_likelihood},
                         {"iterations", s.iterations},
                         {"kmeans_iterations", s.kmeans_iterations},
                         {"converged", s.converged},
                         {"seed", s.seed},
                         {"weights", g.weights},
                         {"means", g.means},
                         {"covariances", g.covariances}};
        if (!a.labels_out.empty()) {
            std::ofstream lab(a.labels_out);
            for (std::size_t r = 0; r < rows.size(); ++r) lab << g.labels[point_of[r]] << '\n';
            if (!lab) {
                err << "chromasweep cluster: --labels " << a.labels_out << ": cannot write\n";
                return 2;
            }
        }
        out << j.dump() << '\n';
        return 0;
    } catch (const std::invalid_argument& e) {
        err << "chromasweep cluster: " << e.what() << '\n';
        return 2;
    }
}

}  // namespace chromasweep::cli
