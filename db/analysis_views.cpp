#include "db/analysis_views.hpp"

namespace chromasweep::db {

std::vector<ViewDef> detectability_views() {
    return {
        {"detectability",
         "SELECT experiment, node, theta, space, normalised, bins, colour, count(*) AS images, "
         "sum(tp) AS tp, sum(fp) AS fp, sum(fn) AS fn, "
         "CAST(sum(tp) AS REAL) / NULLIF(sum(tp) + sum(fn), 0) AS recall, "
         "CAST(sum(tp) AS REAL) / NULLIF(sum(tp) + sum(fp), 0) AS precision, "
         "2.0 * sum(tp) / NULLIF(2 * sum(tp) + sum(fp) + sum(fn), 0) AS f_measure, "
         "avg(ap) AS ap "
         "FROM backproject_counts_by_experiment GROUP BY experiment, node, theta, space, normalised, bins, colour"},
        {"detectability_by_colour",
         "SELECT experiment, node, theta, space, normalised, colour, count(*) AS bin_counts, sum(images) AS images, "
         "avg(recall) AS recall, avg(coalesce(precision, 0)) AS precision, "
         "avg(coalesce(f_measure, 0)) AS f_measure, avg(ap) AS ap "
         "FROM detectability GROUP BY experiment, node, theta, space, normalised, colour"},
        {"detectability_ranking",
         "SELECT experiment, node, theta, space, normalised, space || CASE normalised WHEN 1 THEN '''' ELSE '' END AS label, "
         "count(*) AS colours, avg(recall) AS recall, avg(precision) AS precision, avg(f_measure) AS f_measure, avg(ap) AS ap, "
         "RANK() OVER (PARTITION BY experiment, node, theta, normalised ORDER BY avg(f_measure) DESC) AS rank_within, "
         "RANK() OVER (PARTITION BY experiment, node, theta ORDER BY avg(f_measure) DESC) AS rank_combined "
         "FROM detectability_by_colour GROUP BY experiment, node, theta, space, normalised"},
    };
}

std::vector<ViewDef> discriminability_views() {
    return {
        {"discriminability",
         "SELECT experiment, node, space, normalised, space || CASE normalised WHEN 1 THEN '''' ELSE '' END AS label, bins, "
         "count(*) AS images, count(silhouette_em) AS scored, "
         "avg(silhouette_em) AS silhouette_em, avg(silhouette_gt) AS silhouette_gt, avg(ari) AS ari, avg(nmi) AS nmi, "
         "avg(pixels) AS pixels, avg(points) AS points, "
         "RANK() OVER (PARTITION BY experiment, node, bins, normalised ORDER BY avg(silhouette_em) DESC) AS rank_within, "
         "RANK() OVER (PARTITION BY experiment, node, bins ORDER BY avg(silhouette_em) DESC) AS rank_combined "
         "FROM cluster_scores_by_experiment GROUP BY experiment, node, space, normalised, bins"},
    };
}

std::vector<ViewDef> search_views() {
    return {
        {"search",
         "SELECT experiment, node, target, space, normalised, "
         "CASE WHEN space = 'none' THEN 'no colour' ELSE space || CASE normalised WHEN 1 THEN '''' ELSE '' END END AS label, "
         "count(*) AS trials, sum(found) AS found, avg(time) AS mean_time, min(CASE WHEN found = 1 THEN time END) AS best_time, "
         "avg(path_length) AS mean_path, avg(looks) AS mean_looks, "
         "CASE WHEN sum(cue) > 0 THEN sum(cue_on_target) / sum(cue) END AS cue_on_target, "
         "RANK() OVER (PARTITION BY experiment, node, target ORDER BY avg(time)) AS rank "
         "FROM search_trials_by_experiment GROUP BY experiment, node, target, space, normalised"},
        {"search_by_space",
         "SELECT experiment, node, space, normalised, label, count(*) AS targets, sum(trials) AS trials, sum(found) AS found, "
         "avg(mean_time) AS mean_time, avg(mean_looks) AS mean_looks, avg(cue_on_target) AS cue_on_target, RANK() OVER (PARTITION BY experiment, node ORDER BY avg(mean_time)) AS rank "
         "FROM search GROUP BY experiment, node, space, normalised"},
    };
}

}  // namespace chromasweep::db
