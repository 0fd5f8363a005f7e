#include "stages/cluster.hpp"

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "stages/agreement.hpp"
#include "stages/colour/quantise.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/bytes.hpp"
#include "stages/gaussian_mixture.hpp"
#include "stages/silhouette.hpp"

namespace chromasweep {
namespace {

constexpr const char* kWhat = "discriminability";
constexpr std::uint32_t kMagic = 0x43534453;  // "SDSC"
constexpr std::uint32_t kFormat = 1;

}  // namespace

ClusterFeatures cell_features(const CellCounts& c, bool background) {
    ClusterFeatures f;
    f.space = c.space;
    f.normalised = c.normalised;
    f.bins = c.bins;
    f.dims = c.channels;
    const auto bins = static_cast<std::uint32_t>(c.bins);
    for (std::size_t i = 0; i < c.cells.size(); ++i) {
        if (c.labels[i] == 0 && !background) continue;
        std::uint32_t cell = c.cells[i];
        for (int ch = 0; ch < c.channels; ++ch) {
            f.x.push_back((static_cast<double>(cell % bins) + 0.5) / c.bins);
            cell /= bins;
        }
        f.label.push_back(c.labels[i]);
        f.weight.push_back(c.counts[i]);
        f.pixels += c.counts[i];
    }
    return f;
}

ClusterFeatures exact_features(const DistinctColours& colours, Space space, bool pixelwise, BlackConvention black, bool background) {
    ClusterFeatures f;
    f.space = space;
    f.normalised = pixelwise;
    f.bins = 0;
    f.dims = channel_count(space);
    const ConvertOptions opt{pixelwise, black};
    const Quantiser q(space, opt, 1);  // only its scaling to [0, 1]
    for (std::size_t i = 0; i < colours.keys.size(); ++i) {
        const std::uint32_t key = colours.keys[i];
        if (DistinctColours::label(key) == 0 && !background) continue;
        const Channels v = convert_reference(space, DistinctColours::r(key), DistinctColours::g(key), DistinctColours::b(key), opt);
        for (int ch = 0; ch < f.dims; ++ch) f.x.push_back(q.unit(ch, v[static_cast<std::size_t>(ch)]));
        f.label.push_back(DistinctColours::label(key));
        f.weight.push_back(colours.counts[i]);
        f.pixels += colours.counts[i];
    }
    return f;
}

Discriminability discriminability(const ClusterFeatures& f, const ClusterParams& p, GaussianMixture* fitted) {
    if (p.clusters < 0) throw std::invalid_argument("cluster: clusters must be >= 0 (0: one per group present)");
    if (p.restarts < 1) throw std::invalid_argument("cluster: restarts must be >= 1");
    Discriminability d;
    d.space = f.space;
    d.normalised = f.normalised;
    d.bins = f.bins;
    d.pixels = f.pixels;
    d.points = f.size();
    d.groups = static_cast<int>(std::set<std::uint32_t>(f.label.begin(), f.label.end()).size());
    const double nan = std::numeric_limits<double>::quiet_NaN();
    d.silhouette_em = d.silhouette_gt = d.ari = d.nmi = d.log_likelihood = nan;
    if (f.size() == 0) return d;

    MixtureParams mp;
    const int wanted = p.clusters > 0 ? p.clusters : d.groups;
    mp.components = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(wanted), f.size()));
    mp.max_iter = p.max_iter;
    mp.tol = p.tol;
    mp.reg_covar = p.reg_covar;
    // EM finds a local optimum that depends on the seeding; with restarts the
    // most likely fit is kept (the first on ties), as scikit-learn's n_init.
    GaussianMixture g;
    for (int r = 0; r < p.restarts; ++r) {
        mp.seed = p.seed + static_cast<std::uint64_t>(r);
        GaussianMixture fit = fit_gaussian_mixture(f.dims, f.x, f.weight, mp);
        if (r == 0 || fit.log_likelihood > g.log_likelihood) {
            g = std::move(fit);
            d.seed = mp.seed;
        }
    }
    d.clusters = g.components;
    d.log_likelihood = g.log_likelihood;
    d.iterations = g.iterations;
    d.kmeans_iterations = g.kmeans_iterations;
    d.converged = g.converged;

    // Both silhouettes in one pass over the pairs. Cell centres are
    // multiples of 1/256, so their squared distances are exact in float and
    // each distance is its correctly rounded float (silhouette.hpp).
    const std::span<const std::uint32_t> labellings[] = {g.labels, f.label};
    const DistancePrecision precision = f.bins > 0 && f.bins <= 128 ? DistancePrecision::Single : DistancePrecision::Double;
    const std::vector<double> s = silhouette_scores(f.dims, f.x, f.weight, labellings, precision);
    d.silhouette_em = s[0];
    d.silhouette_gt = s[1];
    const Agreement a = agreement(f.label, g.labels, f.weight);
    d.ari = a.ari;
    d.nmi = a.nmi;
    if (fitted) *fitted = g;
    return d;
}

std::vector<std::uint8_t> encode_discriminability(const Discriminability& d) {
    std::vector<std::uint8_t> out;
    detail::put_header(out, kMagic, kFormat);
    detail::put_raw(out, static_cast<std::int32_t>(d.space));
    detail::put_raw(out, static_cast<std::int32_t>(d.normalised));
    detail::put_raw(out, static_cast<std::int32_t>(d.bins));
    detail::put_raw(out, d.pixels);
    detail::put_raw(out, d.points);
    detail::put_raw(out, static_cast<std::int32_t>(d.groups));
    detail::put_raw(out, static_cast<std::int32_t>(d.clusters));
    for (double v : {d.silhouette_em, d.silhouette_gt, d.ari, d.nmi, d.log_likelihood}) detail::put_raw(out, v);
    detail::put_raw(out, static_cast<std::int32_t>(d.iterations));
    detail::put_raw(out, static_cast<std::int32_t>(d.kmeans_iterations));
    detail::put_raw(out, static_cast<std::int32_t>(d.converged));
    detail::put_raw(out, d.seed);
    return out;
}

Discriminability decode_discriminability(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    detail::expect_header(b, at, kWhat, kMagic, kFormat);
    Discriminability d;
    d.space = detail::get_space(b, at, kWhat);
    d.normalised = detail::get_raw<std::int32_t>(b, at, kWhat) != 0;
    d.bins = detail::get_raw<std::int32_t>(b, at, kWhat);
    d.pixels = detail::get_raw<std::uint64_t>(b, at, kWhat);
    d.points = detail::get_raw<std::uint64_t>(b, at, kWhat);
    d.groups = detail::get_raw<std::int32_t>(b, at, kWhat);
    d.clusters = detail::get_raw<std::int32_t>(b, at, kWhat);
    for (double* v : {&d.silhouette_em, &d.silhouette_gt, &d.ari, &d.nmi, &d.log_likelihood}) *v = detail::get_raw<double>(b, at, kWhat);
    d.iterations = detail::get_raw<std::int32_t>(b, at, kWhat);
    d.kmeans_iterations = detail::get_raw<std::int32_t>(b, at, kWhat);
    d.converged = detail::get_raw<std::int32_t>(b, at, kWhat) != 0;
    d.seed = detail::get_raw<std::uint64_t>(b, at, kWhat);
    if (at != b.size()) throw std::runtime_error("discriminability: trailing bytes");
    return d;
}

}  // namespace chromasweep
