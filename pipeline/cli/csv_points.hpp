// CSV rows `f1,...,fd,label` from standard input, as the silhouette and
// cluster commands read them: numbers parsed exactly (from_chars), blank
// lines and lines starting with '#' skipped, labels any non-empty text.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace chromasweep::cli {

struct LabelledRows {
    int dims = 0;
    std::vector<double> x;             // row r's features at x[r * dims + c]
    std::vector<std::uint32_t> label;  // dense ids, in order of first appearance
    std::vector<std::string> names;    // id -> the label as written

    std::size_t size() const { return label.size(); }
};

// A feature's magnitude at most: squared distances of larger ones overflow.
inline constexpr double kLargestFeature = 1e150;

// False after writing "chromasweep COMMAND: line N: why (expected ...)" to err.
bool read_labelled_csv(std::istream& in, const std::string& command, LabelledRows& rows, std::ostream& err);

}  // namespace chromasweep::cli
