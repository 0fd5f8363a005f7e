// The search stage: one trial of the colour-guided visual search (stages/search/search.hpp),
// its views and the search report.
#include "pipeline/registry/common.hpp"
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/sections.hpp"

namespace chromasweep::registry {

void declare_search(Catalogue& c) {
    using P = search::TrialParams;
    using R = search::TrialRecord;
    using pipeline::nested;
    using search::OfficeParams;
    using search::SearchParams;
    pipeline::Declaration<P, R> d("search", "2", "One trial of the colour-guided visual search: a robot in a seeded office looks for one target (docs/search.md)");
    std::vector<std::pair<std::string, int>> targets;
    for (int t = 0; t < search::kTargets; ++t) targets.emplace_back(search::target_infos()[static_cast<std::size_t>(t)].name, t);
    std::vector<std::pair<std::string, std::optional<Space>>> spaces;
    for (const auto& [word, s] : space_choices()) spaces.emplace_back(word, s);
    spaces.emplace_back("none", std::nullopt);
    d.param("seed", nested(&P::office, &OfficeParams::seed), 1, {0, 9.0e15}, "the office");
    d.param("configuration", nested(&P::office, &OfficeParams::configuration), 0, {0, 1000000},
            "target placement: target t in slot t + configuration mod 6");
    d.param("start", &P::start, 0, {0, search::kStarts - 1}, "start pose");
    d.choice("target", nested(&P::search, &SearchParams::target), targets, pipeline::required, "what to find");
    d.choice("space", nested(&P::search, &SearchParams::space), spaces, pipeline::required,
             "colour space guiding and recognising; none: the no-colour baseline", true);
    d.flag("normalised", nested(&P::search, &SearchParams::normalised), false, "pixel-wise normalised images (the primed spaces)");
    d.param("bins", nested(&P::search, &SearchParams::bins), 64, {1, 256}, "template bins a channel");
    d.param("width", nested(&P::search, &SearchParams::width), 320, {8, 4096}, "robot camera width");
    d.param("height", nested(&P::search, &SearchParams::height), 256, {8, 4096}, "robot camera height");
    d.param("bias", nested(&P::search, &SearchParams::bias), 0.005, {0.0, 1.0},
            "colour cue: probability a ZED pixel (1280 x 1024) of full backprojection beyond recognition range adds to its voxel");
    d.param("cue_range", nested(&P::search, &SearchParams::cue_range), 12.0, {3.0, 100.0}, "colour cue: surfaces seen up to this far (m) count");
    d.param("time_cap", nested(&P::search, &SearchParams::time_cap), 1200.0, {1.0, 1e6}, "give up after this many seconds");
    d.check([](const P& p) {
        if (!p.search.space && p.search.normalised) throw pipeline::ParamError("normalised", "the no-colour baseline has no normalisation");
    });
    d.run([](const P& p) { return search::run_trial(p); });
    d.results("search_trials")
        .column("target", [](const R& t) { return search::target_infos()[static_cast<std::size_t>(t.target)].name; })
        .column("space", [](const R& t) { return t.space ? std::string(name(*t.space)) : std::string("none"); })
        .column("normalised", &R::normalised)
        .column("configuration", &R::configuration)
        .column("start", &R::start)
        .column("found", &R::found)
        .column("time", &R::time)
        .column("path_length", &R::path_length)
        .column("looks", &R::looks)
        .column("first_in_view", &R::first_in_view)
        .column("cue", &R::cue)
        .column("cue_on_target", &R::cue_on_target);
    // Per (experiment, node, target, space, normalised): trials, found, mean
    // time (a trial not found counts its capped time), best time (of those
    // found), mean path length and looks, the share of the colour cue on the
    // target; rank by mean time within the target.
    d.view("search",
           std::string("SELECT experiment, node, target, space, normalised, ") + report::kSpaceLabelSql +
               " AS label, count(*) AS trials, sum(found) AS found, avg(time) AS mean_time, min(CASE WHEN found = 1 THEN time END) AS best_time, "
               "avg(path_length) AS mean_path, avg(looks) AS mean_looks, "
               "CASE WHEN sum(cue) > 0 THEN sum(cue_on_target) / sum(cue) END AS cue_on_target, "
               "RANK() OVER (PARTITION BY experiment, node, target ORDER BY avg(time)) AS rank "
               "FROM search_trials_by_experiment GROUP BY experiment, node, target, space, normalised");
    // Per (experiment, node, space, normalised): the targets' means averaged
    // (each target counts once), trials, found; rank by that average.
    d.view("search_by_space",
           "SELECT experiment, node, space, normalised, label, count(*) AS targets, sum(trials) AS trials, sum(found) AS found, "
           "avg(mean_time) AS mean_time, avg(mean_looks) AS mean_looks, avg(cue_on_target) AS cue_on_target, "
           "RANK() OVER (PARTITION BY experiment, node ORDER BY avg(mean_time)) AS rank "
           "FROM search GROUP BY experiment, node, space, normalised");
    c.add(d.build());
    c.add(report::search_section());
}

}  // namespace chromasweep::registry
