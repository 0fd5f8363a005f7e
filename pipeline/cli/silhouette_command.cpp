#include "pipeline/cli/silhouette_command.hpp"

#include <cstdio>
#include <stdexcept>

#include "pipeline/cli/csv_points.hpp"
#include "stages/silhouette.hpp"

namespace chromasweep::cli {

int run_silhouette(std::istream& in, std::ostream& out, std::ostream& err) {
    LabelledRows rows;
    if (!read_labelled_csv(in, "silhouette", rows, err)) return 2;
    if (rows.size() == 0) {
        err << "chromasweep silhouette: no rows on standard input (expected f1,...,fd,label)\n";
        return 2;
    }
    WeightedPoints pts;
    pts.dims = rows.dims;
    for (std::size_t r = 0; r < rows.size(); ++r) pts.add(&rows.x[r * static_cast<std::size_t>(rows.dims)], rows.label[r]);
    try {
        const double s = silhouette_score(merge_duplicates(pts));
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.12g", s);
        out << buf << '\n';
        return 0;
    } catch (const std::invalid_argument& e) {
        err << "chromasweep " << e.what() << '\n';
        return 2;
    }
}

}  // namespace chromasweep::cli
