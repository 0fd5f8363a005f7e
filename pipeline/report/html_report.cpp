#include "pipeline/report/html_report.hpp"

#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "db/sqlite.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/page.hpp"

#ifndef CHROMASWEEP_VERSION
#define CHROMASWEEP_VERSION "unknown"
#endif

namespace fs = std::filesystem;

namespace chromasweep::report {
namespace {

// ---- header ---------------------------------------------------------------

// The experiment's name, description, headlines (`glance`), runs, jobs and manifest.
void header_section(db::Database& d, const Experiment& e, const std::vector<std::string>& glance, SharedReads& reads, std::ostringstream& o) {
    std::string description;
    const nlohmann::json m = nlohmann::json::parse(e.manifest, nullptr, false);
    if (m.is_object() && m.contains("description") && m["description"].is_string()) description = m["description"].get<std::string>();
    o << "<h2 id=\"" << h(slug(e.name)) << "\">Experiment " << h(e.name) << "</h2>\n";
    if (!description.empty()) o << "<p class=\"desc\">" << h(description) << "</p>\n";
    if (!glance.empty()) {
        o << "<div class=\"glance\"><h3>At a glance</h3><ul>";
        for (const auto& g : glance) o << "<li>" << g << "</li>";
        o << "</ul></div>\n";
    }
    o << "<table class=\"facts\"><tr><th>manifest</th><td><code>" << h(e.manifest_path) << "</code></td></tr>"
      << "<tr><th>status</th><td>" << h(e.status) << ", submitted " << h(e.submitted) << "</td></tr>"
      << "<tr><th>software</th><td>chromasweep " << h(CHROMASWEEP_VERSION) << "</td></tr>";
    {
        db::Statement st(d, "SELECT count(*), coalesce(sum(executed), 0), coalesce(sum(cached), 0), coalesce(sum(failed), 0), "
                            "coalesce(sum((julianday(finished_at) - julianday(started_at)) * 86400.0), 0), min(started_at), max(finished_at), "
                            "max(threads) FROM runs WHERE experiment_id=?");
        st.bind(1, e.id);
        if (st.step())
            o << "<tr><th>runs</th><td>" << st.column_int(0) << " (" << st.column_int(1) << " jobs executed, " << st.column_int(2) << " cached, "
              << st.column_int(3) << " failed), " << fixed(st.column_double(4), 1) << " s wall on up to " << st.column_int(7) << " threads"
              << (st.is_null(5) ? std::string() : ", " + st.column_text(5) + " to " + (st.is_null(6) ? std::string("(running)") : st.column_text(6)))
              << "</td></tr>";
    }
    o << "</table>\n<table class=\"grid\"><tr><th>stage</th><th>jobs</th><th>done</th><th>failed</th><th>skipped or pending</th>"
         "<th>CPU s</th></tr>\n";
    // Per stage, in stage order: the jobs as job_overview has them (a job in
    // two nodes counted twice, one with no job row yet pending).
    std::map<std::string, NodeJobs> by_stage;
    for (const NodeJobs& n : reads.node_jobs()) {
        NodeJobs& s = by_stage[n.stage];
        s.jobs += n.jobs, s.done += n.done, s.failed += n.failed, s.other += n.other, s.seconds += n.seconds;
    }
    std::int64_t jobs = 0;
    double cpu = 0;
    for (const auto& [stage, s] : by_stage) {
        o << "<tr><td>" << h(stage) << "</td><td>" << s.jobs << "</td><td>" << s.done << "</td><td>" << s.failed << "</td><td>" << s.other << "</td><td>"
          << fixed(s.seconds, 1) << "</td></tr>\n";
        jobs += s.jobs;
        cpu += s.seconds;
    }
    o << "<tr class=\"total\"><td>all</td><td>" << jobs << "</td><td colspan=\"3\"></td><td>" << fixed(cpu, 1) << "</td></tr></table>\n";
    o << "<details><summary>manifest</summary><pre>" << h(m.is_object() ? m.dump(2) : e.manifest) << "</pre></details>\n";
}

const char* kStyle = R"(
body { font-family: Helvetica, Arial, sans-serif; margin: 24px auto; max-width: 1440px; color: #222; padding: 0 16px; }
h1 { font-size: 26px; margin-bottom: 4px; } h2 { border-bottom: 2px solid #333; padding-bottom: 4px; margin-top: 40px; }
h3 { margin-top: 28px; } h4 { margin: 18px 0 6px; color: #444; }
p.desc, p.lead { max-width: 900px; line-height: 1.45; }
figure { margin: 8px 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figure.half { display: inline-block; vertical-align: top; margin-right: 12px; }
table { border-collapse: collapse; margin: 10px 0 18px; font-size: 13px; }
table.grid td, table.grid th { border: 1px solid #ccc; padding: 4px 8px; text-align: left; vertical-align: top; }
table.grid tr:nth-child(even) td { background: #f7f7f7; }
table.facts th { text-align: left; padding-right: 14px; color: #555; font-weight: normal; }
caption { text-align: left; font-weight: bold; padding: 4px 0; }
.v { font-weight: bold; font-variant-numeric: tabular-nums; } .minor { color: #666; font-size: 12px; }
.sw { display: inline-block; width: 12px; height: 12px; margin-right: 6px; border: 1px solid #999; vertical-align: -1px; }
tr.total td, tr.total th { border-top: 2px solid #666; font-weight: bold; }
table.samples img { max-width: 100%; } .cap { color: #555; font-size: 12px; margin-top: 2px; }
nav a { margin-right: 14px; }
table.claims td.holds { background: #e3f2e3; } table.claims td.consistent { background: #fdf6dc; } table.claims td.contradicted { background: #f9e0e0; }
div.glance { background: #f3f7fb; border-left: 4px solid #0072B2; padding: 4px 16px; margin: 12px 0; }
div.glance li { margin: 6px 0; line-height: 1.6; } .win { white-space: nowrap; margin-right: 8px; } pre { background: #f5f5f5; padding: 10px; overflow-x: auto; font-size: 12px; }
)";

}  // namespace

HtmlReportResult write_html_report(const HtmlReportArgs& a, const std::vector<Section>& sections) {
    if (!fs::exists(a.db)) throw std::runtime_error(a.db + ": no such database");
    db::Store store(a.db, db::Store::Mode::ReadOnly);  // read-only: a report never changes results
    db::Database& d = store.db();
    std::vector<Experiment> experiments;
    {
        db::Statement st(d, "SELECT id, name, manifest, manifest_path, status, submitted_at FROM experiments ORDER BY id");
        while (st.step()) experiments.push_back({st.column_int(0), st.column_text(1), st.column_text(2), st.column_text(3), st.column_text(4), st.column_text(5)});
    }
    if (experiments.empty()) throw std::runtime_error(a.db + ": no experiments in this database (submit a manifest first)");
    if (!a.experiment.empty()) {
        std::string known;
        for (const auto& e : experiments) known += (known.empty() ? "" : ", ") + e.name;
        std::erase_if(experiments, [&](const Experiment& e) { return e.name != a.experiment; });
        if (experiments.empty()) throw std::runtime_error(a.db + ": no experiment '" + a.experiment + "' (known: " + known + ")");
    }
    std::error_code ec;
    fs::create_directories(a.out, ec);
    if (ec || !fs::is_directory(a.out)) throw std::runtime_error(a.out + ": cannot create the report directory" + (ec ? " (" + ec.message() + ")" : ""));
    HtmlReportResult result;
    std::ostringstream body;
    for (const auto& e : experiments) {
        Page page(a.out, e.name);
        std::ostringstream parts;
        std::vector<std::string> glance;
        const std::vector<RankedConfig> confidence = confidence_of(d, e.name);
        SharedReads reads(d, e.name);
        HtmlContext context{store, e, page, parts, glance, confidence, reads};
        for (const Section& s : sections)
            if (s.html && s.html(context)) result.sections.push_back(e.name + ": " + s.name);
        header_section(d, e, glance, reads, body);
        body << parts.str();
        result.figures.insert(result.figures.end(), page.files().begin(), page.files().end());
    }
    std::ostringstream o;
    o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>chromasweep report: " << h(fs::path(a.db).filename().string())
      << "</title><style>" << kStyle << "</style></head><body>\n<h1>chromasweep: which colour space finds my object best?</h1>\n"
      << "<p class=\"lead\">Results database <code>" << h(a.db) << "</code>, chromasweep " << h(CHROMASWEEP_VERSION)
      << ". The study reproduced: Rasouli &amp; Tsotsos, <i>The Effect of Color Space Selection on Detectability and Discriminability of Colored "
         "Objects</i>.</p>\n<nav>";
    for (const auto& e : experiments) o << "<a href=\"#" << h(slug(e.name)) << "\">" << h(e.name) << "</a>";
    o << "</nav>\n" << body.str() << "</body></html>\n";
    result.index = (fs::path(a.out) / "index.html").string();
    Page::write(result.index, o.str());
    return result;
}

}  // namespace chromasweep::report
