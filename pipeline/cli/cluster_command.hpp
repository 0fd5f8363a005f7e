// `chromasweep cluster`: the cluster stage's computation on CSV rows
// `f1,...,fd,label` from standard input (label: the ground truth): a
// Gaussian mixture by EM with the stage's defaults, the silhouettes of its
// clustering and of the labels, ARI and NMI; prints the scores and the fitted
// mixture as JSON, and each row's cluster to --labels FILE.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>

#include "stages/cluster.hpp"

namespace chromasweep::cli {

struct ClusterArgs {
    ClusterParams params;
    std::string labels_out;  // one cluster a row, in input order
};

// 0 on success; 2 with a message naming the line or the parameter on bad input.
int run_cluster(const ClusterArgs& a, std::istream& in, std::ostream& out, std::ostream& err);

}  // namespace chromasweep::cli
