#include "pipeline/report/text_report.hpp"

namespace chromasweep::report {

void run_report(const ReportArgs& a, const std::vector<Section>& sections, std::ostream& out) {
    std::string known;
    for (const Section& s : sections) {
        if (s.name == a.what) {
            db::OpenOptions ro;
            ro.read_only = true;
            db::Database d(a.db, ro);
            return s.text(d, a, out);
        }
        known += (known.empty() ? "" : ", ") + s.name;
    }
    throw ReportError("unknown report '" + a.what + "' (known: " + known + ")");
}

}  // namespace chromasweep::report
