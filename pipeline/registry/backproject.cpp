// The backproject stage: detectability by histogram backprojection (stages/backproject.hpp),
// the detectability views and the detectability report.
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/sections.hpp"
#include "stages/colour/groups.hpp"

namespace chromasweep::registry {
namespace {

struct DetectionRow {
    const Detections* all;
    const ColourDetection* colour;
};

}  // namespace

void declare_backproject(Catalogue& c) {
    using P = BackprojectParams;
    pipeline::Declaration<P, Detections, CellCounts, Templates> d(
        "backproject", "1", "Histogram backprojection of every template over an image: TP, FP, FN at theta and average precision, per colour");
    d.param("bins", &P::bins, pipeline::required, {1, 256}, "bins per channel; must divide the conversion's finest bins (16, 32, 64, 128)");
    d.param("theta", &P::theta, 0.1, {1e-9, 1.0}, "detected where the map, h / max h, is at least theta");
    d.choice("binning", &P::binning, {{"count", Binning::Count}, {"width", Binning::Width}}, "count",
             "bins counts bins per channel, or the width of a bin on 0-255 (256 / bins bins per channel)")
        .convention("width");
    d.choice("threshold", &P::threshold, {{"theta", Threshold::Theta}, {"any", Threshold::Any}, {"map8", Threshold::Map8}}, "theta",
             "detected where h / max h >= theta; where the cell holds any template mass (h > 0; stored as theta 0); or where the study's 8-bit map, "
             "the histogram min-max scaled to 0-255, is > 0 (about h / max h > 1/510; stored as theta 1/510)")
        .convention("map8");
    d.check([](const P& p) {
        try {
            bins_per_channel(p);
        } catch (const std::invalid_argument& e) {
            throw pipeline::ParamError("bins", e.what());
        }
        // theta does nothing under any or map8: another value would make the same jobs again.
        if (p.threshold != Threshold::Theta && p.theta != BackprojectParams{}.theta)
            throw pipeline::ParamError("theta", "theta has no effect with threshold " + std::string(p.threshold == Threshold::Any ? "any" : "map8") +
                                                    ": leave it out (or use threshold theta)");
    });
    // Its rows are its result: no stage reads a detection, and storing each
    // job's detections beside the same numbers in backproject_counts took
    // 0.44 GB of the paper sweep. A view, then: recomputed (from the
    // conversion and the templates, 0.07 ms a job) when its rows must be.
    d.not_stored();
    d.run([](const P& p, const CellCounts& image, const Templates& templates) { return detect(image, templates, p); });
    d.ranked();
    // Twelve rows a job, whose space, normalisation, bins, theta and pixels
    // are the job's: held once a job (9.6 M rows of the paper sweep, 43
    // bytes a row against 90; docs/database.md).
    d.results<DetectionRow>("backproject_counts",
                            [](const Detections& det) {
                                std::vector<DetectionRow> rows;
                                for (const auto& colour : det.colours) rows.push_back({&det, &colour});
                                return rows;
                            })
        .job_column("space", [](const DetectionRow& r) { return name(r.all->space); })
        .job_column("normalised", [](const DetectionRow& r) { return r.all->normalised; })
        .job_column("bins", [](const DetectionRow& r) { return r.all->bins; })
        .job_column("theta", [](const DetectionRow& r) { return r.all->theta; })
        .column("colour", [](const DetectionRow& r) { return classes_or_wheel(r.all->classes).name_of(r.colour->label); })
        .key("label", [](const DetectionRow& r) { return r.colour->label; })
        .job_column("pixels", [](const DetectionRow& r) { return r.all->pixels; })
        .column("positives", [](const DetectionRow& r) { return r.colour->positives; })
        .column("tp", [](const DetectionRow& r) { return r.colour->tp; })
        .column("fp", [](const DetectionRow& r) { return r.colour->fp; })
        .column("fn", [](const DetectionRow& r) { return r.colour->fn; })
        .column("ap", [](const DetectionRow& r) { return r.colour->ap; });
    // Per (experiment, node, theta, space, normalised, bins, colour): the
    // counts summed over images; recall, precision and F of those sums
    // (micro); ap, the mean of per-image AP.
    d.view("detectability",
           "SELECT experiment, node, theta, space, normalised, bins, colour, count(*) AS images, "
           "sum(tp) AS tp, sum(fp) AS fp, sum(fn) AS fn, "
           "CAST(sum(tp) AS REAL) / NULLIF(sum(tp) + sum(fn), 0) AS recall, "
           "CAST(sum(tp) AS REAL) / NULLIF(sum(tp) + sum(fp), 0) AS precision, "
           "2.0 * sum(tp) / NULLIF(2 * sum(tp) + sum(fp) + sum(fn), 0) AS f_measure, "
           "avg(ap) AS ap "
           "FROM backproject_counts_by_experiment GROUP BY experiment, node, theta, space, normalised, bins, colour");
    // The same averaged over the bin counts (the study's averaging); a
    // precision with nothing detected counts as 0.
    d.view("detectability_by_colour",
           "SELECT experiment, node, theta, space, normalised, colour, count(*) AS bin_counts, sum(images) AS images, "
           "avg(recall) AS recall, avg(coalesce(precision, 0)) AS precision, "
           "avg(coalesce(f_measure, 0)) AS f_measure, avg(ap) AS ap "
           "FROM detectability GROUP BY experiment, node, theta, space, normalised, colour");
    // Per space and normalisation, averaged over colours; ranked by F within
    // original, within normalised, and combined.
    d.view("detectability_ranking",
           std::string("SELECT experiment, node, theta, space, normalised, ") + report::kSpaceLabelSql +
               " AS label, count(*) AS colours, avg(recall) AS recall, avg(precision) AS precision, avg(f_measure) AS f_measure, avg(ap) AS ap, "
               "RANK() OVER (PARTITION BY experiment, node, theta, normalised ORDER BY avg(f_measure) DESC) AS rank_within, "
               "RANK() OVER (PARTITION BY experiment, node, theta ORDER BY avg(f_measure) DESC) AS rank_combined "
               "FROM detectability_by_colour GROUP BY experiment, node, theta, space, normalised");
    c.add(d.build());
    c.add(report::detectability_section());
}

}  // namespace chromasweep::registry
