#include "pipeline/cli/stats_command.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "stages/stats/bootstrap.hpp"
#include "stages/stats/rank_tests.hpp"

namespace chromasweep::cli {
namespace {

// Every number of the input, in order; false (said on err) at the first that is not one.
bool read_numbers(std::istream& in, const std::string& test, std::vector<double>& out, std::ostream& err) {
    std::string word;
    int line = 1;
    char ch;
    auto flush = [&]() {
        if (word.empty()) return true;
        // strtod, not stod: a subnormal number (underflow) is a number.
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(word.c_str(), &end);
        const bool overflow = errno == ERANGE && std::abs(v) == HUGE_VAL;
        if (end != word.c_str() + word.size() || overflow || !std::isfinite(v)) {
            err << "chromasweep stats " << test << ": line " << line << ": '" << word << "' is not a finite number\n";
            return false;
        }
        out.push_back(v);
        word.clear();
        return true;
    };
    while (in.get(ch)) {
        if (ch == ' ' || ch == '\t' || ch == ',' || ch == '\r' || ch == '\n') {
            if (!flush()) return false;
            if (ch == '\n') ++line;
        } else {
            word += ch;
        }
    }
    return flush();
}

std::string g17(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

}  // namespace

int run_stats(const StatsArgs& a, std::istream& in, std::ostream& out, std::ostream& err) {
    std::vector<double> x;
    if (!read_numbers(in, a.test, x, err)) return 2;
    if (x.empty()) {
        err << "chromasweep stats " << a.test << ": no numbers on standard input\n";
        return 2;
    }
    if (a.test == "wilcoxon") {
        const stats::Wilcoxon w = stats::wilcoxon(x);
        out << "{\"n\": " << w.n << ", \"statistic\": " << g17(w.statistic) << ", \"p\": " << g17(w.p) << ", \"exact\": " << (w.exact ? "true" : "false") << "}\n";
        return 0;
    }
    if (a.test == "holm") {
        for (double p : x)
            if (p < 0 || p > 1) {
                err << "chromasweep stats holm: p-value " << g17(p) << " is outside [0, 1]\n";
                return 2;
            }
        for (double p : stats::holm(x)) out << g17(p) << '\n';
        return 0;
    }
    if (a.test == "bootstrap") {
        if (!(a.level >= 0.5 && a.level < 1)) {
            err << "chromasweep stats bootstrap: --level must be in [0.5, 1)\n";
            return 2;
        }
        const int n = static_cast<int>(x.size());
        std::vector<double> sums(static_cast<std::size_t>(a.resamples));
        stats::resampled_sums(n, a.seed, 0, a.resamples, x.data(), 1, sums.data());
        for (double& s : sums) s /= n;
        const stats::Interval iv = stats::percentile_interval(sums, a.level);
        double mean = 0;
        for (double v : x) mean += v;
        mean /= n;
        if (!std::isfinite(mean) || !std::isfinite(iv.lo) || !std::isfinite(iv.hi)) {
            err << "chromasweep stats bootstrap: the values' sums overflow (their magnitude is too large to average)\n";
            return 2;
        }
        out << "{\"mean\": " << g17(mean) << ", \"lo\": " << g17(iv.lo) << ", \"hi\": " << g17(iv.hi) << ", \"units\": " << n
            << ", \"resamples\": " << a.resamples << ", \"seed\": " << a.seed << "}\n";
        return 0;
    }
    err << "chromasweep stats: unknown test '" << a.test << "' (wilcoxon, holm, bootstrap)\n";
    return 2;
}

}  // namespace chromasweep::cli
