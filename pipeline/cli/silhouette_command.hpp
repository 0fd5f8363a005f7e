// `chromasweep silhouette`: the mean silhouette coefficient of CSV rows
// `f1,...,fd,label` on standard input, as scikit-learn's silhouette_score
// computes it (Euclidean), printed with 12 significant digits.
#pragma once

#include <istream>
#include <ostream>

namespace chromasweep::cli {

// 0 on success; 2 with a message naming the line on bad input.
int run_silhouette(std::istream& in, std::ostream& out, std::ostream& err);

}  // namespace chromasweep::cli
