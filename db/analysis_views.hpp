// The SQL views that turn stored per-image counts into the study's measures.
// Each is (view name, SELECT) and is created by the pipeline when a stage
// that feeds it runs (pipeline::ResultTable::views); docs/database.md lists
// their columns.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace chromasweep::db {

using ViewDef = std::pair<std::string, std::string>;

// Over backproject_counts_by_experiment:
//   detectability            per (experiment, node, theta, space, normalised, bins, colour):
//                            images, tp, fp, fn summed over images; recall, precision and
//                            F-measure of those sums (micro); ap = mean of per-image AP
//   detectability_by_colour  the same averaged over the bin counts (the study's averaging);
//                            a precision with nothing detected counts as 0
//   detectability_ranking    per space and normalisation, averaged over colours; ranked by
//                            F-measure within original, within normalised, and combined
std::vector<ViewDef> detectability_views();

// Over cluster_scores_by_experiment:
//   discriminability  per (experiment, node, space, normalised, bins): images, the means
//                     over images of silhouette_em, silhouette_gt, ari and nmi (images
//                     where a score is undefined are left out of its mean), and ranks
//                     by silhouette_em within original / normalised and combined
std::vector<ViewDef> discriminability_views();

// Over search_trials_by_experiment:
//   search           per (experiment, node, target, space, normalised): trials, found,
//                    mean time (a trial not found counts its capped time), best time
//                    (of those found), mean path length and looks; rank by mean time
//                    within the target
//   search_by_space  per (experiment, node, space, normalised): the targets' mean times
//                    averaged, trials, found; rank by that average
std::vector<ViewDef> search_views();

}  // namespace chromasweep::db
