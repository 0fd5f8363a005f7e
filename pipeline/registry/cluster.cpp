// The cluster stage: discriminability by EM clustering and silhouettes (stages/cluster.hpp),
// its view and the discriminability report.
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/sections.hpp"

namespace chromasweep::registry {

void declare_cluster(Catalogue& c) {
    using P = ClusterParams;
    using R = Discriminability;
    pipeline::Declaration<P, R, CellCounts> d("cluster", "2",  // 2: the cells' distances in single precision (scores move by < 1e-9)
                                              "EM clustering of an image's colours (one cluster per group present): silhouettes of the clustering and "
                                              "the ground truth, ARI, NMI");
    d.param("clusters", &P::clusters, 0, {0, 255}, "mixture components; 0: one per colour group present");
    d.flag("background", &P::background, false, "cluster background pixels too (as one more group)");
    d.param("max_iter", &P::max_iter, 100, {1, 100000}, "EM iterations at most");
    d.param("tol", &P::tol, 1e-3, {0.0, 1e9}, "stop when the mean log-likelihood changes by less");
    d.param("reg_covar", &P::reg_covar, 1e-6, {0.0, 1.0}, "added to each covariance's diagonal (features in [0, 1])");
    d.param("seed", &P::seed, 0, {0, 9.0e15}, "k-means++ seeding");
    d.param("restarts", &P::restarts, 1, {1, 1000}, "fits from seeds seed, seed + 1, ...; the most likely is kept");
    d.run([](const P& p, const CellCounts& counts) { return discriminability(cell_features(counts, p.background), p); });
    d.results("cluster_scores")
        .column("space", [](const R& r) { return name(r.space); })
        .column("normalised", &R::normalised)
        .column("bins", &R::bins)
        .column("pixels", &R::pixels)
        .column("points", &R::points)
        .column("groups", &R::groups)
        .column("clusters", &R::clusters)
        .column("silhouette_em", &R::silhouette_em)
        .column("silhouette_gt", &R::silhouette_gt)
        .column("ari", &R::ari)
        .column("nmi", &R::nmi)
        .column("log_likelihood", &R::log_likelihood)
        .column("iterations", &R::iterations)
        .column("converged", &R::converged)
        .column("seed", &R::seed);
    // Per (experiment, node, space, normalised, bins): images, the means over
    // images of silhouette_em, silhouette_gt, ari and nmi (images where a
    // score is undefined left out of its mean), and ranks by silhouette_em
    // within original / normalised and combined. Ranked on 12 decimals: a
    // mean over images depends in its last bits on the order it is summed
    // in, so exact ties (rg and rg', identical image by image) rank equal.
    d.view("discriminability",
           std::string("SELECT experiment, node, space, normalised, ") + report::kSpaceLabelSql +
               " AS label, bins, count(*) AS images, count(silhouette_em) AS scored, "
               "avg(silhouette_em) AS silhouette_em, avg(silhouette_gt) AS silhouette_gt, avg(ari) AS ari, avg(nmi) AS nmi, "
               "avg(pixels) AS pixels, avg(points) AS points, "
               "RANK() OVER (PARTITION BY experiment, node, bins, normalised ORDER BY round(avg(silhouette_em), 12) DESC) AS rank_within, "
               "RANK() OVER (PARTITION BY experiment, node, bins ORDER BY round(avg(silhouette_em), 12) DESC) AS rank_combined "
               "FROM cluster_scores_by_experiment GROUP BY experiment, node, space, normalised, bins");
    c.add(d.build());
    c.add(report::discriminability_section());
}

}  // namespace chromasweep::registry
