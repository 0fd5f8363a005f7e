// `chromasweep stats TEST`: the statistics behind the rankings' confidence
// (stages/stats), on numbers from standard input (whitespace- or
// comma-separated), for cross-checks and for one's own data:
//   wilcoxon   paired differences -> {"n", "statistic", "p", "exact"} (SciPy's wilcoxon, two-sided)
//   holm       p-values -> the Holm-adjusted p-values, one a line, in order
//   bootstrap  values -> {"mean", "lo", "hi", "units", "resamples", "seed"}: the percentile interval of the mean
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>

namespace chromasweep::cli {

struct StatsArgs {
    std::string test;
    int resamples = 2000;
    std::uint64_t seed = 1;
    double level = 0.95;
};

// 0 on success; 2 with a message naming the offending value on bad input.
int run_stats(const StatsArgs& a, std::istream& in, std::ostream& out, std::ostream& err);

}  // namespace chromasweep::cli
