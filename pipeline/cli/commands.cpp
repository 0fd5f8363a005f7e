#include "pipeline/cli/commands.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <malloc.h>
#include <optional>
#include <set>
#include <sstream>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "db/lock.hpp"
#include "db/store.hpp"
#include "pipeline/cli/cluster_command.hpp"
#include "pipeline/cli/colour_command.hpp"
#include "pipeline/cli/command_support.hpp"
#include "pipeline/cli/annotations_command.hpp"
#include "pipeline/cli/recommend_command.hpp"
#include "pipeline/cli/scaleout_command.hpp"
#include "pipeline/cli/export_command.hpp"
#include "pipeline/cli/image_files.hpp"
#include "pipeline/cli/office_command.hpp"
#include "pipeline/cli/scene_json.hpp"
#include "pipeline/cli/silhouette_command.hpp"
#include "pipeline/cli/stage_options.hpp"
#include "pipeline/cli/stages_command.hpp"
#include "pipeline/cli/stats_command.hpp"
#include "pipeline/cli/table_output.hpp"
#include "pipeline/executor.hpp"
#include "pipeline/manifest.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/report/confidence.hpp"
#include "pipeline/report/html_report.hpp"
#include "pipeline/report/text_report.hpp"
#include "pipeline/scaleout/run_folder.hpp"
#include "stages/backproject.hpp"
#include "stages/colour/space.hpp"
#include "stages/render/renderer.hpp"
#include "stages/render/study_scene.hpp"

namespace chromasweep::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::Manifest;
using pipeline::ManifestError;

std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) {
    if (g_stop.exchange(true)) _exit(kInterrupted);  // a second signal: stop at once
    static const char msg[] = "\nchromasweep: stopping: what runs is finished, nothing more is started (again to abort)\n";
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, msg, sizeof msg - 1);
}

// The first 50 problems, then how many more.
void print_manifest_error(const ManifestError& e) {
    constexpr std::size_t kShown = 50;
    const auto& issues = e.issues();
    for (std::size_t k = 0; k < issues.size() && k < kShown; ++k)
        std::cerr << "chromasweep: " << e.file() << ": " << (issues[k].pointer.empty() ? "" : issues[k].pointer + ": ") << issues[k].message << '\n';
    if (issues.size() > kShown) std::cerr << "chromasweep: ... and " << issues.size() - kShown << " more\n";
    std::cerr << "chromasweep: " << issues.size() << (issues.size() == 1 ? " problem" : " problems") << " in the manifest; nothing was run or written\n";
}

}  // namespace

// Shared with the other command files (pipeline/cli/command_support.hpp).

bool stop_requested() { return g_stop.load(); }

void install_signal_handlers() {
    struct sigaction sa{};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}


pipeline::PlanOptions plan_options(const Common& c) {
    pipeline::PlanOptions o;
    o.max_jobs = c.max_jobs;
    o.stop = &g_stop;
    return o;
}

pipeline::RunOptions run_options(const Common& c) {
    pipeline::RunOptions o;
    o.jobs = c.jobs;
    o.fail_fast = c.fail_fast;
    o.batch_seconds = c.commit_seconds;
    o.stop = &g_stop;
    o.progress = c.quiet ? pipeline::ProgressMode::None
                 : c.progress == "bar" ? pipeline::ProgressMode::Bar
                 : c.progress == "lines" ? pipeline::ProgressMode::Lines
                 : c.progress == "none" ? pipeline::ProgressMode::None
                                        : pipeline::ProgressMode::Auto;
    return o;
}

// The writer lock of a database file, whatever its name.
std::optional<db::WriterLock> lock_db(const std::string& path, bool wait) {
    if (auto l = db::WriterLock::try_acquire(path)) return l;
    if (!wait) {
        std::cerr << "chromasweep: database '" << path << "' is in use by " << db::WriterLock::holder(path)
                  << "; nothing was changed. Run again when it is done, or add --wait to queue behind it\n";
        return std::nullopt;
    }
    std::cerr << "chromasweep: waiting for '" << path << "', in use by " << db::WriterLock::holder(path) << '\n';
    return db::WriterLock::acquire(path);
}

int stopped_before_start() {
    std::cerr << "chromasweep: stopped before anything was run\n";
    return kInterrupted;
}

int exit_status(const pipeline::RunSummary& s) {
    if (s.status == db::RunStatus::Interrupted) return kInterrupted;
    return s.status == db::RunStatus::Complete ? 0 : 1;
}

// What bringing a result table in line did: its rows moved (a change of
// layout alone) or rebuilt from the artifacts.
std::string synced(const db::TableSync& t) {
    if (t.layout_only)
        return "stored " + t.table + " anew: " + std::to_string(t.rows) + " rows of " + std::to_string(t.jobs) + " jobs moved by SQL (no artifact read): " + t.change;
    return "rebuilt " + t.table + " from " + std::to_string(t.jobs) + " stored artifacts (" + std::to_string(t.rows) + " rows): " + t.change;
}

// A database opened to write: its result tables brought in line with this
// build's declarations first (rebuilt from the stored artifacts where they
// differ, no job recomputed), what was rebuilt said on stderr.
db::Store open_for_writing(const std::string& path, const pipeline::StageRegistry& reg) {
    db::Store store(path);
    for (const db::TableSync& t : store.sync_result_tables(reg.result_tables())) {
        std::cerr << "chromasweep: " << synced(t) << '\n';
        for (const auto& u : t.unreadable) std::cerr << "chromasweep:   job " << u << "; it runs again at the next submit or resume\n";
        if (t.dropped) std::cerr << "chromasweep:   " << t.dropped << " rows of jobs that are not done were left out\n";
    }
    return store;
}

// A database opened to read results: refused, naming the table, if a result
// table differs from this build's declarations (`migrate` rebuilds it).
db::Store open_for_reading(const std::string& path, const pipeline::StageRegistry& reg) {
    db::Store store(path, db::Store::Mode::ReadOnly);
    store.check_result_tables(reg.result_tables());
    return store;
}

// The experiment's rankings with their intervals, recomputed from its
// results and stored (table rankings); what was done said on stderr.
void update_rankings(db::Store& store, const std::string& experiment, const Common& c) {
    const auto t0 = std::chrono::steady_clock::now();
    report::ConfidenceOptions o = c.confidence;
    o.threads = c.jobs;
    const auto rows = report::compute_confidence(store.db(), experiment, o);
    report::store_confidence(store.db(), experiment, rows, o);
    if (c.quiet || rows.empty()) return;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "chromasweep: " << experiment << ": " << rows.size() << " ranked configurations with " << 100 * o.level << " % intervals ("
              << o.resamples << " resamples, seed " << o.seed << ") in " << std::fixed << std::setprecision(1) << seconds << " s\n";
    std::cerr.unsetf(std::ios::floatfield);
}

// Plans and runs one experiment whose row exists; prints the outcome.
int run_experiment(const Manifest& m, db::Store& store, const db::ExperimentRow& row, const Common& c, std::optional<pipeline::Plan> planned) {
    pipeline::Plan plan = planned ? std::move(*planned) : pipeline::make_plan(m, plan_options(c));
    planned.reset();
    if (g_stop) return stopped_before_start();
    if (!c.quiet)
        std::cerr << "chromasweep: experiment " << m.experiment << ": " << plan.jobs.size() << " jobs, --jobs " << c.jobs << ", database "
                  << store.path() << '\n';
    // Rankings current before a run that changes no result stay current.
    const bool current = report::confidence_is_current(store.db(), m.experiment, &c.confidence);
    const pipeline::RunSummary s = pipeline::run_plan(plan, store, row.id, run_options(c));
    // The plan of the paper sweep is 0.4 GB, and the rankings' tables are
    // made after it; glibc keeps what the run freed in its heap unless told.
    plan = pipeline::Plan{};
    malloc_trim(0);
    std::cout << m.experiment << ": " << s.line() << " in " << std::fixed << std::setprecision(1) << s.seconds << " s\n";
    std::cout.unsetf(std::ios::floatfield);
    for (const auto& f : s.failures) std::cerr << "chromasweep: failed: " << f << '\n';
    if (s.status == db::RunStatus::Interrupted) {
        std::cerr << "chromasweep: interrupted; finished work is kept. Continue with: chromasweep resume --db " << store.path() << '\n';
        return exit_status(s);
    }
    if (current && s.counts.executed == 0 && s.counts.failed == 0 && s.counts.skipped == 0 && !s.membership_changed)
        report::confirm_confidence(store.db(), m.experiment);
    else update_rankings(store, m.experiment, c);
    return exit_status(s);
}

// Records and runs a manifest here (or only records it: queue).
int submit_manifest(const std::string& path, bool queue, const Common& c, const pipeline::StageRegistry& reg) {
    install_signal_handlers();  // first: a stop request before the run must also be clean
    const Manifest m = pipeline::load_manifest(path, reg);
    pipeline::Plan plan = pipeline::make_plan(m, plan_options(c));  // every error before anything is written
    if (g_stop) return stopped_before_start();
    const std::string dbp = resolve_db(c, &m);
    if (fs::path(dbp).has_parent_path()) fs::create_directories(fs::path(dbp).parent_path());
    auto lock = lock_db(dbp, c.wait);
    if (!lock) return kBusy;
    db::Store store = open_for_writing(dbp, reg);
    const auto row = store.upsert_experiment(m.experiment, m.text, fs::absolute(path).string(), fs::absolute(m.base_dir).string(),
                                             queue ? db::RunStatus::Queued : db::RunStatus::Running);
    if (queue) {
        std::cout << "queued experiment " << m.experiment << " in " << dbp << "; run it with: chromasweep worker --db " << dbp << '\n';
        return 0;
    }
    return run_experiment(m, store, row, c, std::move(plan));
}

Manifest manifest_from_row(const db::ExperimentRow& row, const pipeline::StageRegistry& reg) {
    return pipeline::parse_manifest(row.manifest, row.manifest_path, row.base_dir, reg);
}

// Commands on an existing database say so when it is missing or is no
// file (a directory, a device), and never create one or anything beside it.
bool database_exists(const std::string& path) {
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (!fs::exists(st)) {
        std::cerr << "chromasweep: no database at '" << path << "'\n";
        return false;
    }
    if (!fs::is_regular_file(st)) {
        std::cerr << "chromasweep: '" << path << "' is " << (fs::is_directory(st) ? "a directory" : "not a regular file") << ", not a database\n";
        return false;
    }
    return true;
}

std::string resolve_db(const Common& c, const Manifest* m) {
    if (!c.db.empty()) return c.db;
    return m ? m->database : std::string();
}

namespace {

// ---- submit ---------------------------------------------------------------

// ---- plan -----------------------------------------------------------------

int cmd_plan(const std::string& path, bool dot, const Common& c, const pipeline::StageRegistry& reg) {
    install_signal_handlers();
    const Manifest m = pipeline::load_manifest(path, reg);
    const pipeline::Plan plan = pipeline::make_plan(m, plan_options(c));
    if (dot) {
        std::cout << pipeline::plan_dot(plan);
        return 0;
    }
    const std::string dbp = resolve_db(c, &m);
    std::string db_note = "database " + dbp + " does not exist yet: everything would run";
    const std::unordered_map<std::string, std::string> no_membership;
    pipeline::JobHistory none{[&no_membership]() -> const std::unordered_map<std::string, std::string>& { return no_membership; },
                              [](const std::string&) { return std::optional<db::JobState>(); }};
    std::vector<pipeline::JobDecision> dec;
    if (fs::exists(dbp)) {
        db::Store store(dbp, db::Store::Mode::ReadOnly);
        const auto row = store.experiment(m.experiment);
        dec = pipeline::decide(plan, store.job_index(), row ? pipeline::history_of(store, row->id) : none);
        db_note = "database " + dbp;
    } else {
        dec = pipeline::decide(plan, db::JobIndex{}, none);
    }
    std::cout << "experiment " << m.experiment << " (" << db_note << ")\n";
    std::cout << std::left << std::setw(22) << "node" << std::setw(13) << "stage" << std::right << std::setw(9) << "jobs" << std::setw(9)
              << "cached" << std::setw(9) << "to run" << "  why\n";
    std::size_t total = 0, total_run = 0;
    for (std::size_t n = 0; n < m.nodes.size(); ++n) {
        const auto [b, e] = plan.node_jobs[n];
        std::map<std::string, std::size_t> why;
        std::size_t run = 0;
        for (auto j = b; j < e; ++j)
            if (dec[j].run) ++run, ++why[pipeline::reason_text(dec[j].reason)];
        std::string reasons;
        for (const auto& [r, k] : why) reasons += (reasons.empty() ? "" : ", ") + std::to_string(k) + " " + r;
        std::cout << std::left << std::setw(22) << m.nodes[n].name << std::setw(13) << m.nodes[n].stage->name << std::right << std::setw(9)
                  << (e - b) << std::setw(9) << (e - b - run) << std::setw(9) << run << "  " << reasons
                  << (m.nodes[n].stage->persist ? "" : " (a view: rebuilt when needed, never stored)") << '\n';
        total += e - b;
        total_run += run;
    }
    std::cout << "total: " << total << " jobs, " << total - total_run << " cached, " << total_run << " to run\n";
    return 0;
}

// ---- resume / worker ------------------------------------------------------

// `skip`: experiments resumed elsewhere (on the cluster), left alone here.
int cmd_resume(const std::string& experiment, const Common& c, const pipeline::StageRegistry& reg, const std::set<std::string>& skip = {}) {
    if (!database_exists(c.db)) return kBadInput;
    install_signal_handlers();
    auto lock = lock_db(c.db, c.wait);
    if (!lock) return kBusy;
    db::Store store = open_for_writing(c.db, reg);
    int status = 0, ran = 0;
    for (const auto& row : store.experiments()) {
        const bool unfinished = row.status == db::RunStatus::Running || row.status == db::RunStatus::Interrupted;
        if (experiment.empty() ? !unfinished : row.name != experiment) continue;
        if (skip.count(row.name)) continue;
        ++ran;
        const Manifest m = manifest_from_row(row, reg);
        status = std::max(status, run_experiment(m, store, row, c));
        if (g_stop) break;
    }
    if (ran == 0 && !skip.empty()) return 0;
    if (ran == 0) {
        if (!experiment.empty()) {
            std::cerr << "chromasweep: no experiment '" << experiment << "' in " << c.db << '\n';
            return kBadInput;
        }
        std::cout << "nothing to resume in " << c.db << ": every experiment is complete, failed or queued\n";
    }
    return status;
}

int cmd_worker(const Common& c, const pipeline::StageRegistry& reg) {
    if (!database_exists(c.db)) return kBadInput;
    install_signal_handlers();
    auto lock = lock_db(c.db, c.wait);
    if (!lock) return kBusy;
    db::Store store = open_for_writing(c.db, reg);
    int status = 0, ran = 0;
    while (!g_stop) {
        std::optional<db::ExperimentRow> next;
        for (const auto& row : store.experiments())
            if (row.status == db::RunStatus::Queued) {
                next = row;
                break;
            }
        if (!next) break;
        ++ran;
        status = std::max(status, run_experiment(manifest_from_row(*next, reg), store, *next, c));
    }
    if (ran == 0) std::cout << "no queued experiments in " << c.db << '\n';
    return status;
}

// ---- status ---------------------------------------------------------------

int cmd_status(const Common& c) {
    if (!database_exists(c.db)) return kBadInput;
    db::Store store(c.db, db::Store::Mode::ReadOnly);
    const auto exps = store.experiments();
    if (exps.empty()) std::cout << "no experiments in " << c.db << '\n';
    for (const auto& e : exps) {
        std::cout << "experiment " << e.name << ": " << e.status_text << " (submitted " << e.submitted_at << ")\n";
        db::Statement last(store.db(),
                           "SELECT started_at, finished_at, status, executed, cached, failed, skipped FROM runs WHERE experiment_id=? ORDER BY id "
                           "DESC LIMIT 1");
        last.bind(1, e.id);
        if (last.step())
            std::cout << "  last run " << last.column_text(0) << " .. " << (last.is_null(1) ? "(did not finish)" : last.column_text(1)) << ": "
                      << last.column_text(2) << ", executed " << last.column_int(3) << ", cached " << last.column_int(4) << ", failed "
                      << last.column_int(5) << ", skipped " << last.column_int(6) << '\n';
        db::Statement st(store.db(),
                         "SELECT ej.node, ej.stage, count(*), sum(j.status='done'), sum(j.status='failed'), sum(j.status='skipped'), "
                         "sum(j.key IS NULL), coalesce(sum(j.seconds), 0) FROM experiment_jobs ej LEFT JOIN jobs j ON j.key = ej.job_key "
                         "WHERE ej.experiment_id=? GROUP BY ej.node, ej.stage ORDER BY ej.node");
        st.bind(1, e.id);
        std::cout << "  " << std::left << std::setw(22) << "node" << std::setw(13) << "stage" << std::right << std::setw(9) << "jobs"
                  << std::setw(9) << "done" << std::setw(9) << "pending" << std::setw(9) << "failed" << std::setw(9) << "skipped"
                  << std::setw(12) << "cpu s" << '\n';
        while (st.step()) {
            char secs[32];
            std::snprintf(secs, sizeof secs, "%.2f", st.column_double(7));
            std::cout << "  " << std::left << std::setw(22) << st.column_text(0) << std::setw(13) << st.column_text(1) << std::right
                      << std::setw(9) << st.column_int(2) << std::setw(9) << st.column_int(3) << std::setw(9) << st.column_int(6)
                      << std::setw(9) << st.column_int(4) << std::setw(9) << st.column_int(5) << std::setw(12) << secs << '\n';
        }
    }
    print_cluster_status(c.db, std::cout);
    return 0;
}

// ---- query ----------------------------------------------------------------

int cmd_query(const std::string& sql, const std::string& format, const Common& c) {
    if (!database_exists(c.db)) return kBadInput;
    db::OpenOptions ro;
    ro.read_only = true;
    db::Database dbh(c.db, ro);  // read-only: a query never changes results
    db::Statement st = db::Statement::read_only_query(dbh, sql);
    write_rows(st, format, std::cout);
    return 0;
}

// ---- gc -------------------------------------------------------------------

int cmd_gc(bool vacuum, const Common& c, const pipeline::StageRegistry& reg) {
    if (!database_exists(c.db)) return kBadInput;
    auto lock = lock_db(c.db, c.wait);
    if (!lock) return kBusy;
    db::Store store = open_for_writing(c.db, reg);
    const auto before = fs::file_size(c.db);
    const std::int64_t removed = store.gc();
    if (vacuum) store.db().exec("VACUUM");
    std::cout << "removed " << removed << " jobs (with their artifacts and results) that no experiment references";
    if (vacuum) std::cout << "; database " << before << " -> " << fs::file_size(c.db) << " bytes";
    std::cout << '\n';
    return 0;
}

// ---- migrate --------------------------------------------------------------

int cmd_migrate(const Common& c, const pipeline::StageRegistry& reg) {
    if (!database_exists(c.db)) return kBadInput;
    if (db::check_database_file(c.db).kind == db::FileKind::Empty) {
        std::cerr << "chromasweep: '" << c.db << "' has no chromasweep schema; nothing to migrate and nothing was changed\n";
        return kBadInput;
    }
    auto lock = lock_db(c.db, c.wait);
    if (!lock) return kBusy;
    const int version = db::Store(c.db, db::Store::Mode::ReadOnly).schema_version();
    db::Store store(c.db);  // brings the schema to this build's
    const bool stepped = store.schema_version() != version;
    if (stepped) std::cout << "schema version " << version << " -> " << store.schema_version() << " (docs/database.md)\n";
    const auto rebuilt = store.sync_result_tables(reg.result_tables());
    for (const db::TableSync& t : rebuilt) {
        std::cout << synced(t) << '\n';
        for (const auto& u : t.unreadable) std::cout << "  job " << u << "; it runs again at the next submit or resume\n";
        if (t.dropped) std::cout << "  " << t.dropped << " rows of jobs that are not done were left out\n";
    }
    // Rankings for the experiments that have none (a database made before them).
    int ranked = 0;
    for (const db::ExperimentRow& e : store.experiments())
        if (!report::confidence_is_current(store.db(), e.name)) {
            update_rankings(store, e.name, c);
            std::cout << "ranked " << e.name << "'s results with intervals\n", ++ranked;
        }
    if (rebuilt.empty() && ranked == 0 && !stepped)
        std::cout << c.db << ": every result table is as this chromasweep declares it, every ranking stored; nothing to do\n";
    // What the old layout held is free pages now: reused by later writes, or given back.
    const std::int64_t free_bytes = db::query_int(store.db(), "PRAGMA freelist_count").value_or(0) * db::query_int(store.db(), "PRAGMA page_size").value_or(0);
    if ((stepped || !rebuilt.empty()) && free_bytes >= (std::int64_t{64} << 20))
        std::cout << c.db << ": " << free_bytes / 1000000 << " MB of the file are free pages, which later writes reuse; `chromasweep gc --db " << c.db
                  << " --vacuum` gives them back\n";
    return 0;
}

// ---- rankings ---------------------------------------------------------------

// Recomputes the rankings with their intervals (every experiment, or one).
int cmd_rankings(const std::string& experiment, const Common& c) {
    if (!database_exists(c.db)) return kBadInput;
    auto lock = lock_db(c.db, c.wait);
    if (!lock) return kBusy;
    db::Store store(c.db);
    std::vector<db::ExperimentRow> todo;
    for (const db::ExperimentRow& e : store.experiments())
        if (experiment.empty() || e.name == experiment) todo.push_back(e);
    if (todo.empty()) {
        std::cerr << "chromasweep: " << (experiment.empty() ? "no experiments in " + c.db : "no experiment '" + experiment + "' in " + c.db) << '\n';
        return kBadInput;
    }
    for (const db::ExperimentRow& e : todo) {
        update_rankings(store, e.name, c);
        db::Statement st(store.db(), "SELECT count(*), coalesce(sum(tied), 0) FROM rankings WHERE experiment_id = ?");
        st.bind(1, e.id);
        st.step();
        std::cout << e.name << ": " << st.column_int(0) << " ranked configurations, " << st.column_int(1) << " of them tied with their ranking's best ("
                  << c.confidence.resamples << " resamples, seed " << c.confidence.seed << ")\n";
    }
    return 0;
}

// ---- render ---------------------------------------------------------------

struct RenderArgs {
    std::string scene, study, out, labels, depth, save_scene;
    int threads = 1;
    bool no_shadows = false;
};

// The study's scene or a scene file, with the render stage's options.
int cmd_render(const RenderArgs& a, const StageOptions& stage) {
    if (a.scene.empty() == a.study.empty()) throw std::runtime_error("render takes either --scene FILE or --study SHAPE");
    if (a.out.empty() && a.save_scene.empty()) throw std::runtime_error("render needs --out IMAGE (or --save-scene FILE alone)");
    if (!a.out.empty()) check_image_path(a.out, "--out");  // before the work
    if (!a.labels.empty()) check_image_path(a.labels, "--labels");
    if (!a.depth.empty()) check_image_path(a.depth, "--depth");
    render::Scene scene;
    if (a.study.empty()) scene = load_scene(a.scene);
    else {
        StageOptions study = stage;
        study.set("shape", a.study, "--study");
        scene = render::study_scene(study.parse<render::StudyRenderParams>().scene);
    }
    if (!a.save_scene.empty()) {
        save_scene(scene, a.save_scene);
        std::cout << "scene -> " << a.save_scene << '\n';
        if (a.out.empty()) return 0;
    }
    const std::string &out = a.out, &labels = a.labels, &depth = a.depth;
    render::RenderOptions o;
    o.supersample = static_cast<int>(stage.value("supersample").get<std::int64_t>());
    o.shadows = !a.no_shadows;
    o.depth = !depth.empty();
    o.threads = a.threads;
    const auto t0 = std::chrono::steady_clock::now();
    const render::Rendered r = render::render_scene(scene, o);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cv::Mat bgr;
    cv::cvtColor(r.image.rgb, bgr, cv::COLOR_RGB2BGR);
    write_image(out, bgr, "--out");
    if (!labels.empty()) write_image(labels, r.image.labels, "--labels");
    if (!depth.empty()) write_image(depth, r.depth, "--depth");
    std::cout << "rendered " << scene.camera.width << "x" << scene.camera.height << ", " << r.rays << " rays in " << std::fixed
              << std::setprecision(3) << secs << " s -> " << out << '\n';
    return 0;
}

// ---- backproject ------------------------------------------------------------

struct BackprojectArgs {
    std::string image, tpl, tpl_mask, space, out;
    bool normalised = false, zero_black = false;
};

cv::Mat read_rgb(const std::string& path, const char* what) {
    try {
        return read_rgb_image(path);
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(std::string(what) + " " + e.what());
    }
}

int cmd_backproject(const BackprojectArgs& a, const StageOptions& stage) {
    const int bins = static_cast<int>(stage.value("bins").get<std::int64_t>());
    check_image_path(a.out, "--out");
    const auto spec = parse_space_spec(a.space);
    if (!spec) throw std::runtime_error("--space: unknown colour space '" + a.space + "' (known: " + known_space_names() + ")");
    const bool normalised = a.normalised || spec->normalised;
    const cv::Mat image = read_rgb(a.image, "--image"), tpl = read_rgb(a.tpl, "--template");
    cv::Mat mask;
    if (a.tpl_mask.empty()) {
        cv::Mat any;
        cv::reduce(tpl.reshape(1, static_cast<int>(tpl.total())), any, 1, cv::REDUCE_MAX);
        mask = any.reshape(1, tpl.rows) > 0;  // the template's non-black pixels
    } else {
        try {
            mask = read_image(a.tpl_mask, cv::IMREAD_GRAYSCALE);
        } catch (const std::runtime_error& e) {
            throw std::runtime_error(std::string("--template-mask ") + e.what());
        }
        if (mask.size() != tpl.size())
            throw std::runtime_error("--template-mask '" + a.tpl_mask + "' is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                                     ", the template " + std::to_string(tpl.cols) + "x" + std::to_string(tpl.rows));
        mask = mask > 0;
    }
    const int pixels = cv::countNonZero(mask);
    if (pixels == 0) throw std::runtime_error("the template has no pixels (all black, or an empty mask)");
    const cv::Mat map = backproject_map(image, tpl, mask, spec->space, normalised, a.zero_black ? BlackConvention::Zero : BlackConvention::Grey,
                                        bins);
    write_image(a.out, map, "--out");
    std::cout << "backprojected a " << pixels << "-pixel template in " << display_name(spec->space, normalised) << " at " << bins
              << " bins over " << image.cols << "x" << image.rows << ": " << cv::countNonZero(map) << " pixels non-zero -> " << a.out << '\n';
    return 0;
}

// The rankings' bootstrap (docs/confidence.md).
void add_confidence(CLI::App* cmd, Common& c) {
    cmd->add_option("--resamples", c.confidence.resamples, "Bootstrap resamples for the rankings' intervals")
        ->check(CLI::Range(100, 20000))
        ->capture_default_str();
    cmd->add_option("--confidence-seed", c.confidence.seed, "Seed of the rankings' bootstrap")->capture_default_str();
}

void add_common(CLI::App* cmd, Common& c, bool runs, bool needs_db, bool plans = false) {
    auto* db = cmd->add_option("--db", c.db, needs_db ? "Database file" : "Database file (overrides the manifest's)");
    if (needs_db) db->required();
    if (plans)
        cmd->add_option("--max-jobs", c.max_jobs, "Refuse a manifest that expands to more jobs (it says which node makes them)")
            ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 40))
            ->capture_default_str();
    cmd->add_option("--jobs,-j", c.jobs, "Worker threads")->check(CLI::Range(1, 256))->capture_default_str();
    cmd->add_flag("--wait", c.wait, "Wait for another process using the database instead of refusing");
    if (runs) {
        add_confidence(cmd, c);
        cmd->add_flag("--quiet,-q", c.quiet, "No progress output (the summary line is still printed)");
        cmd->add_flag("--fail-fast", c.fail_fast, "Stop scheduling at the first failed job");
        cmd->add_option("--commit-seconds", c.commit_seconds,
                        "Longest a finished job waits to be written, one transaction a batch: a kill loses about this much finished work")
            ->check(CLI::Range(0.001, 60.0))
            ->capture_default_str();
        cmd->add_option("--progress", c.progress, "auto | bar | lines | none")
            ->check(CLI::IsMember({"auto", "bar", "lines", "none"}))
            ->capture_default_str();
    }
}

}  // namespace

int run_cli(int argc, char** argv, const registry::Catalogue& catalogue) {
    const pipeline::StageRegistry& registry = catalogue.stages;
    auto stage = [&](const char* name) -> const pipeline::StageDef& {
        const pipeline::StageDef* st = registry.find(name);
        if (!st) throw std::logic_error(std::string("the command line needs stage ") + name);
        return *st;
    };
    CLI::App app{"chromasweep: which colour space finds my object best?"};
    app.set_version_flag("--version", CHROMASWEEP_VERSION);
    app.require_subcommand(1);

    ColourArgs colour;
    auto* c = app.add_subcommand("colour", "Convert 'R G B' lines (0-255) from standard input to a colour space");
    c->add_option("SPACE", colour.space, "Colour space, e.g. Lab, c1c2c3, \"XYZ'\"");
    c->add_flag("--normalised", colour.normalised, "Pixel-wise normalise first, (R,G,B)/(R+G+B): the primed space");
    c->add_option("--black", colour.black, "Black, where formulas divide by zero: grey|zero")->capture_default_str();
    c->add_flag("--list", colour.list, "List every space with its channels and exact ranges");

    Common common;
    std::string manifest, sql, format = "csv", experiment;
    bool queue = false, dot = false, vacuum = false;

    auto* submit = app.add_subcommand("submit", "Record an experiment manifest and run it (only what is not cached), here or on a Slurm cluster");
    submit->add_option("MANIFEST", manifest, "Experiment manifest (JSON)")->required();
    submit->add_flag("--queue", queue, "Only record it; `worker` runs it");
    add_common(submit, common, true, false, true);
    ClusterOptions cluster_opt;
    std::string backend = "local", resume_backend = "auto";
    auto add_cluster = [&](CLI::App* cmd, bool resuming) {
        cmd->add_option("--backend", resuming ? resume_backend : backend, resuming ? "auto (as the experiment's last run) | local | slurm" : "local (here, under oneTBB) | slurm (job arrays of shards, docs/cluster.md)")
            ->check(CLI::IsMember(resuming ? std::vector<std::string>{"auto", "local", "slurm"} : std::vector<std::string>{"local", "slurm"}))
            ->capture_default_str();
        cmd->add_option("--shards", cluster_opt.shards, "slurm: cut the largest wave into this many shards, the others in proportion (default 16)")
            ->check(CLI::Range(std::size_t{1}, std::size_t{10'000'000}));
        cmd->add_option("--shard-minutes", cluster_opt.shard_minutes, "slurm: or as many shards as make each take about this long")
            ->check(CLI::Range(0.01, 1e6));
        cmd->add_option("--max-running", cluster_opt.max_running, "slurm: at most this many tasks of an array at once (--array=0-N%K)")
            ->check(CLI::Range(std::size_t{1}, std::size_t{1'000'000}));
        cmd->add_option("--cpus-per-task", cluster_opt.cpus_per_task, "slurm: CPUs of each task (its oneTBB threads)")->check(CLI::Range(1, 1024))->capture_default_str();
        cmd->add_option("--partition", cluster_opt.partition, "slurm: the partition");
        cmd->add_option("--time", cluster_opt.time, "slurm: each task's time limit (sbatch --time)");
        cmd->add_option("--account", cluster_opt.account, "slurm: the account to charge");
        cmd->add_option("--sbatch-arg", cluster_opt.sbatch_args, "slurm: one more sbatch option for every script, as it is (repeatable)");
        cmd->add_option("--scratch", cluster_opt.scratch, "slurm: node-local directory for the tasks' databases (default $TMPDIR, else /tmp)");
        cmd->add_option("--publish-minutes", cluster_opt.publish_minutes, "slurm: each task publishes a snapshot of what it has done this often")
            ->check(CLI::Range(0.0, 1e6))
            ->capture_default_str();
        cmd->add_option("--poll-seconds", cluster_opt.poll_seconds, "slurm --wait: how often to ask squeue")->check(CLI::Range(0.1, 3600.0))->capture_default_str();
    };
    add_cluster(submit, false);

    RecommendArgs rec;
    auto* recommend = app.add_subcommand("recommend", "Which colour space finds my objects best: photos and their annotations (index PNG, VOC, LabelMe, COCO) "
                                                      "in, per class the spaces tied for best with intervals out (docs/recommend.md)");
    recommend->add_option("DATASET", rec.dataset, "The dataset folder: photos in DATASET/images/ (or JPEGImages/, or DATASET/) and their annotations")->required();
    recommend->add_option("--classes", rec.classes, "Classes file {\"classes\": [{\"value\": 1, \"name\": ...}]} (default: DATASET/classes.json, else the format's own)");
    recommend->add_option("--format", rec.format, "png | voc | labelme | coco (default: found from the folder)")
        ->check(CLI::IsMember({"png", "voc", "labelme", "coco"}));
    recommend->add_option("--annotations", rec.annotations, "coco: the COCO file (default: the one COCO file in DATASET or DATASET/annotations/)");
    recommend->add_option("--folds", rec.folds, "Cross-validation folds K, or loo (leave-one-out; used by itself when a fold would hold fewer than 2 photos)")
        ->capture_default_str();
    recommend->add_option("--seed", rec.seed, "Seed of the fold assignment (a hash of each file name: adding photos moves none)")
        ->check([](const std::string& v) { return v.find_first_not_of("0123456789") == std::string::npos ? std::string() : "a whole number >= 0"; })
        ->capture_default_str();
    recommend->add_option("--train", rec.train, "Templates from a named training split instead: a file listing photos of DATASET (the rest are scored), or a folder of its own");
    recommend->add_option("--chart", rec.chart, "Templates from this photo of DATASET (a colour chart's labelled patches) instead; it is not scored");
    recommend->add_option("--spaces", rec.spaces, "study | all | a list: Lab,HSV,rg (each also normalised)")->capture_default_str();
    recommend->add_option("--bins", rec.bins, "Backprojection bins per channel, a list")->capture_default_str();
    recommend->add_option("--out", rec.out, "Folder for the database, manifest and report (default results/recommend-<dataset>)");
    recommend->add_flag("--learned", rec.learned,
                        "Also learn a space for each class from the templates' photos (Fisher's discriminant of linear and of log RGB) "
                        "and rank it beside the fixed spaces, scored on the same held-out photos (docs/beyond.md)");
    recommend->add_option("--top", rec.top, "Discriminability: how many spaces to list")->check(CLI::Range(1, 100))->capture_default_str();
    add_common(recommend, common, true, false, true);

    MakeDatasetArgs made;
    auto* make_dataset = app.add_subcommand("make-dataset", "Write a small dataset of box objects with the same masks as index PNGs, VOC, LabelMe and COCO");
    make_dataset->add_option("OUT", made.out, "Folder to write OUT/{png,voc,labelme,coco} into")->required();
    make_dataset->add_option("--photos", made.photos, "How many photos")->capture_default_str();
    make_dataset->add_option("--seed", made.seed, "Layout and noise seed")->capture_default_str();
    ExportAnnotationsArgs exported;
    auto* export_ann = app.add_subcommand("export-annotations", "Write a dataset's index masks as a COCO file (compressed RLE) or as Pascal VOC palette PNGs");
    export_ann->add_option("DATASET", exported.dataset, "Dataset folder with images/ and labels/ (index masks)")->required();
    export_ann->add_option("--to", exported.to, "coco | voc")->required()->check(CLI::IsMember({"coco", "voc"}));
    export_ann->add_option("--out", exported.out, "coco: the JSON file; voc: the folder of masks")->required();
    export_ann->add_option("--classes", exported.classes, "Classes file (default DATASET/classes.json, else the colour wheel's)");

    auto* plan = app.add_subcommand("plan", "Show the jobs a manifest expands to and what is cached, running nothing");
    plan->add_option("MANIFEST", manifest, "Experiment manifest (JSON)")->required();
    plan->add_flag("--dot", dot, "Print the DAG in Graphviz DOT");
    add_common(plan, common, false, false, true);

    auto* resume = app.add_subcommand("resume", "Finish interrupted experiments in a database (a cluster run: merge what finished, resubmit what is missing)");
    resume->add_option("--experiment", experiment, "Only this experiment (runs it whatever its status)");
    add_common(resume, common, true, true, true);
    add_cluster(resume, true);

    std::string shard, scratch;
    auto* worker = app.add_subcommand("worker", "Run queued experiments, oldest first, until none is left; or, with --shard, one shard of a cluster run");
    add_common(worker, common, true, false, true);
    worker->add_option("--shard", shard, "Run this shard file of a cluster run and publish its database beside it (what an array task does)");
    worker->add_option("--scratch", scratch, "--shard: directory for the shard's database while it runs (default $TMPDIR, else /tmp)");
    double publish_minutes = 5;
    worker->add_option("--publish-minutes", publish_minutes, "--shard: publish a snapshot of what is done this often (0: only at the end)")
        ->check(CLI::Range(0.0, 1e6))
        ->capture_default_str();

    std::optional<std::int64_t> merge_run;
    std::vector<std::string> merge_files;
    auto* merge = app.add_subcommand("merge", "Union shard databases of a cluster run into the database by job key (idempotent, order-free)");
    merge->add_option("SHARD", merge_files, "Shard databases (.sqlite)");
    merge->add_option("--run", merge_run, "Every shard cluster run ID published (DB.runs/ID)");
    std::string merge_into;
    merge->add_option("--into", merge_into, "Instead of --db: merge the shards into this new shard database (a level of a merge tree)");
    add_common(merge, common, false, false);
    add_confidence(merge, common);
    merge->add_flag("--quiet,-q", common.quiet, "Only the summary");

    auto* status = app.add_subcommand("status", "Experiments and their per-stage job counts and time");
    add_common(status, common, false, true);

    auto* query = app.add_subcommand("query", "Run a read-only SQL query on a database");
    query->add_option("SQL", sql, "The query")->required();
    query->add_option("--format", format, "csv | table | json")->check(CLI::IsMember({"csv", "table", "json"}))->capture_default_str();
    add_common(query, common, false, true);

    RenderArgs ra;
    auto* rend = app.add_subcommand("render", "Render one scene (JSON, docs/scenes.md) to an sRGB image and a label mask");
    rend->add_option("--scene", ra.scene, "Scene file (JSON)");
    rend->add_option("--study", ra.study, "Or the study's scene: sphere | cylinder | cube");
    StageOptions render_options(rend, stage("render"));
    // The study's camera and lighting default to the first of each; the rest as the render stage's.
    render_options.add("camera", "", 0).add("lighting", "", 0).add("width").add("height").add("supersample");
    rend->add_option("--out", ra.out, "Image (PNG)");
    rend->add_option("--labels", ra.labels, "Label mask (8-bit PNG: 0 background, 1..12 colour groups)");
    rend->add_option("--depth", ra.depth, "Depth along the centre ray, metres (32-bit float; .exr or .tiff)");
    rend->add_option("--threads", ra.threads, "Threads for this image")->check(CLI::Range(1, 256))->capture_default_str();
    rend->add_flag("--no-shadows", ra.no_shadows, "Skip shadow rays");
    rend->add_option("--save-scene", ra.save_scene, "Also write the scene as JSON (docs/scenes.md), e.g. a --study scene");

    auto* silhouette = app.add_subcommand(
        "silhouette", "Mean silhouette coefficient of CSV rows f1,...,fd,label on standard input (scikit-learn's definition)");

    StatsArgs stats_args;
    auto* stats = app.add_subcommand("stats", "The rankings' statistics on numbers from standard input: wilcoxon (paired differences: signed-rank test), "
                                              "holm (p-values: Holm-adjusted), bootstrap (values: percentile interval of the mean)");
    stats->add_option("TEST", stats_args.test, "wilcoxon | holm | bootstrap")->required()->check(CLI::IsMember({"wilcoxon", "holm", "bootstrap"}));
    stats->add_option("--resamples", stats_args.resamples, "bootstrap: resamples")->check(CLI::Range(100, 1000000))->capture_default_str();
    stats->add_option("--seed", stats_args.seed, "bootstrap: seed")->capture_default_str();
    stats->add_option("--level", stats_args.level, "bootstrap: interval level")->check(CLI::Range(0.5, 0.999))->capture_default_str();

    OfficeArgs oa;
    auto* office = app.add_subcommand("office", "The visual-search office of a seed and configuration: a summary, its map, a view, its scene");
    StageOptions office_options(office, stage("search"));
    office_options.add("seed").add("configuration");
    office->add_option("--map", oa.map, "Write the floor plan (PNG): walls and furniture, targets, start poses");
    office->add_option("--view", oa.view, "Render the robot's view from this start pose")->check(CLI::Range(0, search::kStarts - 1));
    office->add_option("--pan", oa.pan, "Camera pan from the heading, degrees")->check(CLI::Range(-180.0, 180.0));
    office->add_option("--tilt", oa.tilt, "Camera tilt, degrees")->check(CLI::Range(-60.0, 60.0));
    office->add_option("--width", oa.width, "View width")->check(CLI::Range(8, 8192))->capture_default_str();
    office->add_option("--height", oa.height, "View height")->check(CLI::Range(8, 8192))->capture_default_str();
    office->add_option("--out", oa.out, "The view (PNG)");
    office->add_option("--labels", oa.labels, "The view's label mask (PNG: targets' group labels)");
    office->add_option("--save-scene", oa.save_scene, "The scene as JSON (docs/scenes.md)");

    SearchArgs sa;
    sa.space = "C1C2C3";
    auto* trial = app.add_subcommand("search", "One trial of the colour-guided visual search in an office, as a search job runs it, drawn if asked");
    StageOptions search_options(trial, stage("search"));
    search_options.add("seed").add("configuration").add("start").add("target", "", "blue cup").add("bins").add("width").add("height");
    search_options.add("time_cap").add("bias").add("cue_range");
    trial->add_option("--space", sa.space, "Colour space guiding the search (a trailing ' = normalised), or none")->capture_default_str();
    trial->add_option("--png", sa.png, "Draw the trial: floor plan, path, looks, final probability");

    ClusterArgs ca;
    auto* cluster = app.add_subcommand("cluster",
                                       "EM clustering of CSV rows f1,...,fd,label on standard input, as the cluster stage does: "
                                       "silhouettes, ARI, NMI and the mixture as JSON");
    StageOptions cluster_options(cluster, stage("cluster"));
    cluster_options.add("clusters").add("seed").add("restarts").add("max_iter").add("tol").add("reg_covar");
    cluster->add_option("--labels", ca.labels_out, "Write each row's cluster to this file, one a line");

    BackprojectArgs bp;
    auto* backproj = app.add_subcommand("backproject", "Write one template's histogram backprojection over an image as an 8-bit map");
    backproj->add_option("--image", bp.image, "Image (8-bit, any format OpenCV reads)")->required();
    backproj->add_option("--template", bp.tpl, "Template image: its non-black pixels are the template")->required();
    backproj->add_option("--template-mask", bp.tpl_mask, "Or: the template's pixels are where this mask is non-zero");
    backproj->add_option("--space", bp.space, "Colour space (a trailing ' = normalised, as in XYZ')")->required();
    backproj->add_flag("--normalised", bp.normalised, "Pixel-wise normalise both images first");
    backproj->add_flag("--zero-black", bp.zero_black, "Black convention: zero instead of the grey-axis limit");
    StageOptions backproject_options(backproj, stage("backproject"));
    backproject_options.add("bins", "", 32);
    backproj->add_option("--out", bp.out, "The map: PNG, round(255 h / max h)")->required();

    report::ReportArgs report_args;
    std::string report_out, report_help = "Print one section of the study's tables from a results database (";
    std::vector<std::string> sections;
    for (const auto& s : catalogue.reports) {
        report_help += (sections.empty() ? "" : "; ") + s.name + ": " + s.doc;
        sections.push_back(s.name);
    }
    report_help += "), or with --out write the HTML report of every section, figures included";
    report_args.what = sections.empty() ? std::string() : sections.front();
    auto* report = app.add_subcommand("report", report_help);
    std::string what_help;
    for (const auto& n : sections) what_help += (what_help.empty() ? "" : " | ") + n;
    report->add_option("WHAT", report_args.what, what_help)->check(CLI::IsMember(sections))->capture_default_str();
    report->add_option("--experiment", report_args.experiment, "Experiment (default: the only one with such results)");
    report->add_option("--node", report_args.node, "Only this node of the experiment (default: every node)");
    report->add_option("--top", report_args.top, "Spaces listed per colour and measure")->check(CLI::Range(1, 100))->capture_default_str();
    report->add_option("--claims", report_args.claims, "claims: judge this claims file instead of the study's (experiments/claims/study-claims.json)");
    auto* report_out_opt = report->add_option("--out", report_out, "Write DIR/index.html and its figures instead (every section with data)");
    add_common(report, common, false, true);

    ExportArgs export_args;
    auto* exp = app.add_subcommand("export", "Write every view of a results database to DIR/<view>.csv or .json");
    exp->add_option("--format", export_args.format, "csv | json")->check(CLI::IsMember({"csv", "json"}))->capture_default_str();
    exp->add_option("--out", export_args.out, "Directory to write the views into (created)")->required();
    add_common(exp, common, false, true);

    bool schema = false;
    auto* stages = app.add_subcommand("stages", "List the stages with their inputs, outputs and parameters");
    stages->add_flag("--schema", schema, "Print the manifest JSON Schema instead");

    auto* gc = app.add_subcommand("gc", "Remove jobs and artifacts no experiment references");
    gc->add_flag("--vacuum", vacuum, "Also compact the database file");
    add_common(gc, common, false, true);

    auto* migrate = app.add_subcommand("migrate",
                                       "Bring a database's result tables in line with this chromasweep's stage declarations, rebuilding them from "
                                       "the stored artifacts (no job is recomputed; submit, resume and worker do it too)");
    add_common(migrate, common, false, true);
    add_confidence(migrate, common);

    auto* rankings = app.add_subcommand("rankings",
                                        "Recompute every ranking's bootstrap intervals, paired differences and tied-with-the-best groups (table "
                                        "rankings; submit, resume and worker do it after each run)");
    rankings->add_option("--experiment", experiment, "Only this experiment");
    add_common(rankings, common, false, true);
    add_confidence(rankings, common);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return kBadInput;
    }

    try {
        if (c->parsed()) {
            if (!colour.list && colour.space.empty()) {
                std::cerr << "chromasweep colour: a SPACE is required (or --list)\n";
                return kBadInput;
            }
            return run_colour(colour, std::cin, std::cout, std::cerr);
        }
        cluster_opt.wait = common.wait;
        if (submit->parsed()) {
            if (backend == "slurm") {
                if (queue) throw std::runtime_error("--queue records an experiment for a local worker; it does not go with --backend slurm");
                return submit_cluster(manifest, cluster_opt, common, registry);
            }
            return submit_manifest(manifest, queue, common, registry);
        }
        if (plan->parsed()) return cmd_plan(manifest, dot, common, registry);
        if (recommend->parsed()) {
            rec.folds_given = recommend->get_option("--folds")->count() > 0;
            return recommend_command(rec, common, registry, catalogue.reports);
        }
        if (make_dataset->parsed()) return make_dataset_command(made);
        if (export_ann->parsed()) return export_annotations_command(exported);
        if (resume->parsed()) {
            const std::string& backend_ = resume_backend;
            if (backend_ == "slurm" || (backend_ == "auto" && !experiment.empty() && last_run_was_cluster(common.db, experiment)))
                return resume_cluster(experiment, cluster_opt, common, registry);
            if (backend_ == "auto" && experiment.empty()) {
                // Unfinished experiments whose last run went to the cluster go back to it (and only they).
                int st = 0;
                const auto onto_cluster = unfinished_cluster_experiments(common.db);
                for (const auto& e : onto_cluster) st = std::max(st, resume_cluster(e, cluster_opt, common, registry));
                if (!onto_cluster.empty())
                    return std::max(st, cmd_resume("", common, registry, std::set<std::string>(onto_cluster.begin(), onto_cluster.end())));
            }
            return cmd_resume(experiment, common, registry);
        }
        if (worker->parsed()) {
            if (!shard.empty()) return run_shard(shard, scratch, publish_minutes, common, registry);
            if (common.db.empty()) throw std::runtime_error("worker: --db DB (queued experiments) or --shard FILE (one shard of a cluster run) is required");
            return cmd_worker(common, registry);
        }
        if (merge->parsed()) {
            if (!merge_into.empty()) {
                if (!common.db.empty() || merge_run)
                    throw std::runtime_error("merge --into makes a new shard database; it does not go with --db or --run");
                return merge_into_shard(merge_into, merge_files, common, registry);
            }
            if (common.db.empty()) throw std::runtime_error("merge: --db DB is required (or --into FILE)");
            return merge_command(merge_run, merge_files, common, registry);
        }
        if (status->parsed()) return cmd_status(common);
        if (query->parsed()) return cmd_query(sql, format, common);
        if (gc->parsed()) return cmd_gc(vacuum, common, registry);
        if (migrate->parsed()) return cmd_migrate(common, registry);
        if (rankings->parsed()) return cmd_rankings(experiment, common);
        if (rend->parsed()) return cmd_render(ra, render_options);
        if (backproj->parsed()) return cmd_backproject(bp, backproject_options);
        if (silhouette->parsed()) return run_silhouette(std::cin, std::cout, std::cerr);
        if (stats->parsed()) return run_stats(stats_args, std::cin, std::cout, std::cerr);
        if (cluster->parsed()) {
            ca.params = cluster_options.parse<ClusterParams>();
            return run_cluster(ca, std::cin, std::cout, std::cerr);
        }
        if (office->parsed()) {
            oa.seed = office_options.value("seed").get<std::uint64_t>();
            oa.configuration = office_options.value("configuration").get<int>();
            return run_office(oa, std::cout);
        }
        if (trial->parsed()) {
            if (sa.space == "none") {
                search_options.set("space", "none");
                search_options.set("normalised", false);
            } else {
                const auto spec = parse_space_spec(sa.space);
                if (!spec) throw std::runtime_error("--space: unknown colour space '" + sa.space + "' (known: " + known_space_names() + ", none)");
                search_options.set("space", std::string(name(spec->space)));
                search_options.set("normalised", spec->normalised);
            }
            sa.trial = search_options.parse<search::TrialParams>();
            return run_search_trial(sa, std::cout);
        }
        if (report->parsed()) {
            if (!database_exists(common.db)) return kBadInput;
            open_for_reading(common.db, registry);
            report_args.db = common.db;
            if (report_out_opt->count() == 0) {
                report::run_report(report_args, catalogue.reports, std::cout);
                return 0;
            }
            if (report->get_option("WHAT")->count() > 0) {
                std::cerr << "chromasweep: report --out writes every section; leave out WHAT ('" << report_args.what << "')\n";
                return kBadInput;
            }
            const report::HtmlReportResult r = report::write_html_report({common.db, report_out, report_args.experiment}, catalogue.reports);
            std::cout << "report: " << r.index << " (" << r.figures.size() << " figures; sections: ";
            for (std::size_t i = 0; i < r.sections.size(); ++i) std::cout << (i ? ", " : "") << r.sections[i];
            std::cout << (r.sections.empty() ? "none with results yet" : "") << ")\n";
            return 0;
        }
        if (exp->parsed()) {
            if (!database_exists(common.db)) return kBadInput;
            open_for_reading(common.db, registry);
            export_args.db = common.db;
            const std::vector<std::string> files = run_export(export_args);
            std::cout << "exported " << files.size() << " views to " << export_args.out << " as " << export_args.format << '\n';
            return 0;
        }
        if (stages->parsed()) {
            if (schema) std::cout << manifest_schema(registry).dump(2) << '\n';
            else print_stages(registry, std::cout);
            return 0;
        }
    } catch (const ManifestError& e) {
        print_manifest_error(e);
        return kBadInput;
    } catch (const pipeline::Interrupted& e) {
        std::cerr << "chromasweep: " << e.what() << "; nothing was run or written\n";
        return kInterrupted;
    } catch (const std::exception& e) {
        std::cerr << "chromasweep: " << e.what() << '\n';
        return kBadInput;
    }
    return kBadInput;
}

}  // namespace chromasweep::cli
