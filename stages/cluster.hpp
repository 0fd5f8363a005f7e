// The cluster stage: the study's discriminability of one image in one colour
// space. Its colours are clustered by a Gaussian mixture fitted with EM
// (stages/gaussian_mixture.hpp) into as many clusters as there are colour
// groups present, and the clustering is scored:
//
//   silhouette_em  the Euclidean silhouette of the EM clustering (the study's measure)
//   silhouette_gt  the silhouette of the ground-truth labels: how separable the
//                  groups are in this space, whatever the clusterer does
//   ari, nmi       adjusted Rand index and normalised mutual information of the
//                  EM clustering against the ground truth (stages/agreement.hpp)
//
// Features are the channels scaled to [0, 1] over their exact ranges (the
// histogram support, hues on the circle's [0, 360)). Samples are pixels, but
// pixels with identical features carry one weighted point, so every score
// covers all of them exactly, never a subsample:
//
//   cells (the pipeline's default): the convert stage's (cell, label) counts
//        at its finest bin count (128 a channel); a pixel's feature is its
//        cell's centre, (bin + 1/2) / bins, at most 1/256 from its exact value;
//   exact: every distinct 8-bit colour through the double-precision formulas
//        (for checks; docs/discriminability.md measures the difference).
//
// Both silhouettes come from one pass over the pairs of points; on cells the
// distances are computed in single precision, exactly rounded (cell centres
// are multiples of 1/256: silhouette.hpp, DistancePrecision), on exact
// features in double.
//
// Background pixels (label 0) are left out unless asked for; then they are
// one more ground-truth group.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "stages/colour/space.hpp"
#include "stages/convert.hpp"
#include "stages/distinct.hpp"

namespace chromasweep {

struct ClusterFeatures {
    Space space = Space::RGB;
    bool normalised = false;
    int bins = 0;   // cell centres at this many bins a channel; 0: exact features
    int dims = 3;
    std::vector<double> x;             // point p's features at x[p * dims + c], in [0, 1]
    std::vector<std::uint32_t> label;  // its ground-truth label
    std::vector<double> weight;        // the pixels it stands for
    std::uint64_t pixels = 0;

    std::size_t size() const { return label.size(); }
};

// One point a (cell, label) entry of the counts.
ClusterFeatures cell_features(const CellCounts& c, bool background);
// One point a distinct (colour, label) pair of the image.
ClusterFeatures exact_features(const DistinctColours& colours, Space space, bool pixelwise, BlackConvention black, bool background);

struct ClusterParams {
    int clusters = 0;           // 0: one per ground-truth group present
    bool background = false;    // cluster background pixels too
    int max_iter = 100;         // EM (MixtureParams)
    double tol = 1e-3;
    double reg_covar = 1e-6;
    std::uint64_t seed = 0;
    int restarts = 1;           // fits from seeds seed, seed + 1, ...; the most likely one is kept
};

struct Discriminability {
    Space space = Space::RGB;
    bool normalised = false;
    int bins = 0;                  // as ClusterFeatures::bins
    std::uint64_t pixels = 0;      // samples clustered
    std::uint64_t points = 0;      // weighted points they made
    int groups = 0;                // ground-truth groups present
    int clusters = 0;              // mixture components fitted (at most the points)
    // NaN where undefined: no pixels, or a silhouette of fewer than 2 clusters.
    double silhouette_em = 0, silhouette_gt = 0, ari = 0, nmi = 0;
    double log_likelihood = 0;     // mean per pixel at the fitted mixture
    int iterations = 0, kmeans_iterations = 0;
    bool converged = false;
    std::uint64_t seed = 0;        // the seed of the fit kept
};

struct GaussianMixture;  // stages/gaussian_mixture.hpp

// Throws std::invalid_argument on a negative clusters parameter (the
// mixture's own checks cover the rest). The fitted mixture (with each
// point's cluster) goes to *fitted when given.
Discriminability discriminability(const ClusterFeatures& f, const ClusterParams& p, GaussianMixture* fitted = nullptr);

std::vector<std::uint8_t> encode_discriminability(const Discriminability& d);
Discriminability decode_discriminability(std::span<const std::uint8_t> bytes);

}  // namespace chromasweep
