#include "pipeline/cli/scaleout_command.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "db/merge.hpp"
#include "pipeline/scaleout/run_folder.hpp"
#include "pipeline/scaleout/shard.hpp"
#include "pipeline/scaleout/slurm.hpp"

namespace chromasweep::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::Json;
namespace so = scaleout;

Json read_json(const fs::path& p) {
    std::ifstream in(p);
    if (!in) throw std::runtime_error("cannot read '" + p.string() + "'");
    try {
        return Json::parse(in);
    } catch (const Json::exception& e) {
        throw std::runtime_error("'" + p.string() + "' is not JSON: " + e.what());
    }
}

void write_json(const fs::path& p, const Json& j) { so::write_atomically(p, j.dump(2) + "\n"); }

// The result tables a shard brings, made in `target` as this build declares them if missing.
void ensure_tables_of(db::Store& target, const std::string& shard_path, const pipeline::StageRegistry& reg) {
    if (db::check_database_file(shard_path).kind != db::FileKind::Chromasweep) return;  // merge_shard says what it is
    db::Store s(shard_path, db::Store::Mode::Immutable);
    for (const db::ResultTableSpec* t : reg.result_tables())
        if (db::query_int(s.db(), "SELECT count(*) FROM meta WHERE key = 'result_table:" + t->name + "'").value_or(0)) target.ensure_result_table(*t);
}

std::string own_binary() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("cannot find this chromasweep's own path (/proc/self/exe): " + ec.message());
    return p.string();
}

std::string token() {
    std::random_device rd;
    std::ostringstream s;
    s << std::hex << std::setw(8) << std::setfill('0') << (rd() & 0xffffffffu);
    return s.str();
}

// The mean CPU seconds of a done job, by stage, over what the database has run.
std::unordered_map<std::string, double> stage_seconds(db::Store& store) {
    std::unordered_map<std::string, double> out;
    db::Statement st(store.db(), "SELECT stage, avg(seconds) FROM jobs WHERE status = 'done' AND seconds > 0 GROUP BY stage");
    while (st.step()) out[st.column_text(0)] = st.column_double(1);
    return out;
}

// Every job name of a run: its waves' and its merge's.
std::vector<std::string> job_names(const Json& run) {
    std::vector<std::string> out;
    for (const auto& w : run.at("waves")) out.push_back(w.at("job_name").get<std::string>());
    out.push_back(run.at("merge").at("job_name").get<std::string>());
    return out;
}

fs::path run_folder(const std::string& db_path, std::int64_t id) { return so::runs_dir(db_path) / std::to_string(id); }

struct ExperimentState {
    std::int64_t members = 0, done = 0, failed = 0;
    db::RunStatus status() const {
        if (done == members) return db::RunStatus::Complete;
        return failed > 0 ? db::RunStatus::Failed : db::RunStatus::Interrupted;
    }
};

ExperimentState experiment_state(db::Store& store, std::int64_t experiment_id) {
    db::Statement st(store.db(),
                     "SELECT count(*), coalesce(sum(j.status = 'done'), 0), coalesce(sum(j.status IN ('failed', 'skipped')), 0) "
                     "FROM experiment_jobs ej LEFT JOIN jobs j ON j.key = ej.job_key WHERE ej.experiment_id = ?");
    st.bind(1, experiment_id);
    st.step();
    return {st.column_int(0), st.column_int(1), st.column_int(2)};
}

// ---- submission -----------------------------------------------------------

struct Submitted {
    std::int64_t run = 0;
    Json record;
};

// Plans `m` against the database, records it as the experiment's jobs and
// submits what is not cached. nullopt: nothing to submit (run here instead).
std::optional<Submitted> submit_manifest(const pipeline::Manifest& m, const std::string& manifest_path, const ClusterOptions& o, const Common& c,
                                         db::Store& store, const db::ExperimentRow& row) {
    const pipeline::Plan plan = pipeline::make_plan(m, plan_options(c));
    if (stop_requested()) throw pipeline::Interrupted("stopped while planning");
    pipeline::RunOptions ro = run_options(c);
    const std::vector<pipeline::JobDecision> dec = pipeline::record_plan(plan, store, row.id, ro);
    std::vector<char> runs(plan.jobs.size(), 0);
    std::size_t to_run = 0;
    for (std::size_t j = 0; j < dec.size(); ++j) runs[j] = dec[j].run, to_run += dec[j].run;
    if (to_run == 0) return std::nullopt;
    // A view counts as cached, but it is rebuilt from its inputs: one whose
    // input runs must be in that input's chain (its readers wait for it).
    for (std::size_t j = 0; j < plan.jobs.size(); ++j)
        if (!runs[j] && !plan.stage_of(plan.jobs[j]).persist)
            for (std::uint32_t i : plan.jobs[j].inputs)
                if (runs[i]) {
                    runs[j] = 1, ++to_run;
                    break;
                }

    const so::slurm::Config config = so::slurm::read_config();
    so::ShardOptions so_opt;
    so_opt.shards = o.shards > 0 ? o.shards : (o.shard_minutes > 0 ? 0 : 16);
    so_opt.shard_seconds = o.shard_minutes * 60;
    so_opt.cpus_per_task = o.cpus_per_task;
    so_opt.max_array_size = config.max_array_size;
    so_opt.stage_seconds = stage_seconds(store);

    // A run id no folder has (a submission that failed half-way leaves its folder).
    std::int64_t id = 1;
    {
        std::error_code ec;
        const fs::path dir = so::runs_dir(store.path());
        if (fs::is_directory(dir, ec))
            for (const auto& e : fs::directory_iterator(dir, ec)) {
                const std::string name = e.path().filename().string();
                if (!name.empty() && name.size() < 18 && name.find_first_not_of("0123456789") == std::string::npos) id = std::max<std::int64_t>(id, std::stoll(name) + 1);
            }
    }
    const fs::path run = run_folder(store.path(), id);
    fs::create_directories(run.parent_path());
    if (!fs::create_directory(run)) throw std::runtime_error("run folder '" + run.string() + "' exists already");
    struct RemoveUnlessKept {
        fs::path dir;
        bool keep = false;
        ~RemoveUnlessKept() {
            std::error_code ec;
            if (!keep) fs::remove_all(dir, ec);
        }
    } cleanup{run};

    // The cached jobs shards read go with the run, so that no task opens the
    // live database (SQLite is not to be shared over a network filesystem).
    // One whose stored artifact is missing or corrupt is computed again
    // instead, as a local run would: then the shards are cut again.
    so::ShardPlan shards;
    std::vector<std::string> cached;
    bool has_inputs = false;
    for (int attempt = 0;; ++attempt) {
        shards = so::make_shards(plan, runs, so_opt);
        cached = so::cached_inputs(plan, runs, shards);
        std::error_code ec;
        for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(run.string() + "/inputs.sqlite" + suffix, ec);
        if (cached.empty()) break;
        std::vector<std::string> bad;
        {
            db::Store in((run / "inputs.sqlite").string());
            bad = db::copy_jobs(in, store.path(), cached);
            in.db().exec("PRAGMA journal_mode=DELETE");
        }
        has_inputs = true;
        if (bad.empty()) break;
        if (attempt > 0) throw std::runtime_error(std::to_string(bad.size()) + " cached inputs are unreadable after they were marked to run again");
        std::cerr << "chromasweep: " << bad.size() << " cached jobs the shards read have a missing or corrupt artifact; they run again\n";
        const std::set<std::string> again(bad.begin(), bad.end());
        for (std::size_t j = 0; j < plan.jobs.size(); ++j)
            if (!runs[j] && again.count(plan.jobs[j].key.hex())) runs[j] = 1, ++to_run;
    }
    if (const std::string bad = so::check_shards(plan, runs, shards, config.max_array_size); !bad.empty())
        throw std::logic_error("the shard plan is inconsistent: " + bad);
    std::size_t n_shards = 0;
    for (const auto& w : shards.waves) n_shards += w.shards.size();
    if (n_shards + 1 > config.max_job_count)
        throw std::runtime_error(std::to_string(n_shards) + " shards and a merge are more jobs than the cluster's MaxJobCount " +
                                 std::to_string(config.max_job_count) + "; ask for fewer (--shards or a longer --shard-minutes)");

    so::ShardHeader h;
    h.run = id;
    h.experiment = m.experiment;
    h.manifest_text = row.manifest;
    h.manifest_path = row.manifest_path;
    h.base_dir = row.base_dir;
    h.database = fs::absolute(store.path()).string();
    h.has_inputs = has_inputs;
    so::write_shard_files(run, plan, runs, shards, h);

    const std::string tok = token();
    so::slurm::Options so_slurm;
    so_slurm.partition = o.partition;
    so_slurm.time = o.time;
    so_slurm.account = o.account;
    so_slurm.cpus_per_task = o.cpus_per_task;
    so_slurm.max_running = o.max_running;
    so_slurm.sbatch_args = o.sbatch_args;
    so_slurm.chromasweep = own_binary();
    so_slurm.scratch = o.scratch;
    so_slurm.publish_minutes = o.publish_minutes;

    Json rec;
    rec["run"] = id;
    rec["token"] = tok;
    rec["experiment"] = m.experiment;
    rec["database"] = h.database;
    rec["manifest_digest"] = db::manifest_digest(row.manifest);
    rec["created_at"] = db::now_iso8601();
    rec["backend"] = "slurm";
    rec["jobs"] = shards.jobs;  // one of each key
    rec["members"] = to_run;
    rec["cached"] = plan.jobs.size() - to_run;
    rec["chains"] = shards.chains;
    rec["sizing"] = shards.timed ? "the stages' recorded CPU times" : "job counts";
    rec["options"] = {{"shards", o.shards},           {"shard_minutes", o.shard_minutes}, {"max_running", o.max_running},
                      {"cpus_per_task", o.cpus_per_task}, {"partition", o.partition},     {"time", o.time},
                      {"account", o.account},         {"scratch", o.scratch},             {"sbatch_args", o.sbatch_args},
                      {"publish_minutes", o.publish_minutes}};
    rec["waves"] = Json::array();
    for (std::size_t w = 0; w < shards.waves.size(); ++w) {
        std::size_t jobs = 0;
        for (const auto& s : shards.waves[w].shards) jobs += s.jobs.size();
        const std::string name = "cs-" + tok + "-w" + std::to_string(w);
        so::slurm::write_wave_script(run, w, shards.waves[w].shards.size(), name, so_slurm);
        rec["waves"].push_back({{"shards", shards.waves[w].shards.size()}, {"jobs", jobs}, {"cost_seconds", shards.waves[w].cost}, {"job_name", name}, {"job_id", ""}});
    }
    so::slurm::write_merge_script(run, h.database, id, "cs-" + tok + "-merge", so_slurm);
    rec["merge"] = {{"job_name", "cs-" + tok + "-merge"}, {"job_id", ""}};
    write_json(run / "run.json", rec);  // before anything is submitted: status can always find the run
    cleanup.keep = true;

    // Each wave after the one before has succeeded (a failed wave cancels
    // the later ones instead of leaving them pending forever); the merge
    // after every wave has ended, however.
    std::string previous, all;
    try {
        for (std::size_t w = 0; w < shards.waves.size(); ++w) {
            const std::string jid = so::slurm::submit(so::wave_dir(run, w) / "submit.sh", previous.empty() ? "" : "afterok:" + previous);
            rec["waves"][w]["job_id"] = jid;
            previous = jid;
            all += ":" + jid;
        }
        rec["merge"]["job_id"] = so::slurm::submit(run / "merge.sh", "afterany" + all);
    } catch (...) {
        write_json(run / "run.json", rec);
        throw;
    }
    write_json(run / "run.json", rec);
    (void)manifest_path;
    return Submitted{id, rec};
}

void print_submitted(const Submitted& s, const std::string& db_path) {
    const Json& r = s.record;
    std::cout << "cluster run " << s.run << " of " << r.at("experiment").get<std::string>() << ": " << r.at("jobs").get<std::size_t>()
              << " jobs to run (" << r.at("cached").get<std::size_t>() << " cached) in " << r.at("chains").get<std::size_t>() << " chains, sized by "
              << r.at("sizing").get<std::string>() << '\n';
    for (std::size_t w = 0; w < r.at("waves").size(); ++w) {
        const Json& wave = r["waves"][w];
        std::cout << "  wave " << w << ": " << wave.at("shards").get<std::size_t>() << " shards, " << wave.at("jobs").get<std::size_t>()
                  << " jobs, Slurm job " << wave.at("job_id").get<std::string>() << (w ? " (after wave " + std::to_string(w - 1) + ")" : "") << '\n';
    }
    std::cout << "  merge: Slurm job " << r.at("merge").at("job_id").get<std::string>() << " (after the last wave)\n";
    std::cout << "  run folder " << run_folder(db_path, s.run).string() << "; watch it with: chromasweep status --db " << db_path << '\n';
}

// Waits until no job of the run is queued or running; then its outcome.
// Waits until no job of the run is queued or running, merging every shard
// published complete as it appears (here, where the database is, while the
// others compute: the merge job at the end then finds them merged); then
// the run's outcome.
int wait_for_run(const std::string& db_path, std::int64_t id, const ClusterOptions& o, const Common& c, const pipeline::StageRegistry& reg) {
    const fs::path run = run_folder(db_path, id);
    const Json rec = read_json(run / "run.json");
    const std::vector<std::string> names = job_names(rec);
    std::cerr << "chromasweep: waiting for cluster run " << id << ", merging shards as they are published (Ctrl-C stops waiting, not the run)\n";
    std::set<std::string> merged_here;
    Common quiet = c;
    quiet.quiet = true;
    quiet.wait = true;
    while (!so::slurm::queue(names).empty()) {
        std::vector<std::string> ready;
        for (std::size_t w = 0; w < rec.at("waves").size(); ++w)
            for (std::size_t k = 0; k < rec["waves"][w].at("shards").get<std::size_t>(); ++k) {
                const std::string f = so::shard_database(run, w, k).string();
                if (!merged_here.count(f) && fs::exists(f)) ready.push_back(f);
            }
        if (!ready.empty() && merge_command(std::nullopt, ready, quiet, reg, false) == 0) merged_here.insert(ready.begin(), ready.end());
        for (int k = 0; k < static_cast<int>(o.poll_seconds * 10) && !stop_requested(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        if (stop_requested()) {
            std::cerr << "chromasweep: stopped waiting; the run goes on. Watch it with: chromasweep status --db " << db_path << '\n';
            return kInterrupted;
        }
    }
    print_cluster_status(db_path, std::cout);
    if (!fs::exists(run / "merged.json")) {
        std::cerr << "chromasweep: cluster run " << id << " ended without a merge (see " << (run / "merge.log").string() << ")\n";
        return 1;
    }
    const Json merged = read_json(run / "merged.json");
    return merged.value("complete", false) ? 0 : 1;
}

// While a shard runs: a snapshot of its database published as the shard's
// partial database every `period` seconds, so a task killed at once (its
// node lost, SIGKILL) loses only what finished since the last one.
class PartialPublisher {
public:
    PartialPublisher(fs::path scratch, fs::path to, double period) : scratch_(std::move(scratch)), to_(std::move(to)), period_(period) {
        if (period_ > 0) thread_ = std::thread([this] { loop(); });
    }
    ~PartialPublisher() { stop(); }
    void stop() {
        {
            std::lock_guard<std::mutex> g(m_);
            done_ = true;
            if (active_) active_->interrupt();  // a snapshot half-way: the final publish matters more
        }
        cv_.notify_all();
        if (thread_.joinable()) thread_.join();
    }
    int published() const { return published_; }

private:
    void loop() {
        std::unique_lock<std::mutex> lk(m_);
        while (!cv_.wait_for(lk, std::chrono::duration<double>(period_), [this] { return done_; })) {
            lk.unlock();
            try {
                // VACUUM INTO reads one snapshot while the writer goes on.
                const fs::path tmp = to_.string() + ".tmp." + std::to_string(::getpid());
                std::error_code ec;
                fs::remove(tmp, ec);
                db::OpenOptions ro;
                ro.read_only = true;
                db::Database snap(scratch_.string(), ro);
                std::string quoted;
                for (char ch : tmp.string()) quoted += ch == '\'' ? std::string("''") : std::string(1, ch);
                {
                    std::lock_guard<std::mutex> g(m_);
                    if (done_) break;
                    active_ = &snap;
                }
                struct Clear {
                    PartialPublisher* p;
                    ~Clear() {
                        std::lock_guard<std::mutex> g(p->m_);
                        p->active_ = nullptr;
                    }
                } clear{this};
                snap.exec("VACUUM INTO '" + quoted + "'");
                fs::rename(tmp, to_);
                ++published_;
            } catch (const std::exception& e) {
                std::error_code ec;
                fs::remove(to_.string() + ".tmp." + std::to_string(::getpid()), ec);
                std::lock_guard<std::mutex> g(m_);
                if (!done_) std::cerr << "chromasweep: warning: could not publish a partial snapshot: " << e.what() << '\n';
            }
            lk.lock();
        }
    }
    fs::path scratch_, to_;
    double period_;
    std::mutex m_;
    std::condition_variable cv_;
    bool done_ = false;
    db::Database* active_ = nullptr;  // the snapshot's connection while it runs
    std::atomic<int> published_{0};
    std::thread thread_;
};

// ---- shard states -----------------------------------------------------------

struct ShardState {
    std::string state;   // done | failed | running | pending | stopped | lost | not run
    std::string detail;
};

ShardState shard_state(const fs::path& run, std::size_t w, std::size_t k, const std::map<std::pair<std::string, long>, so::slurm::Task>& queue,
                       const std::string& array_id) {
    std::error_code ec;
    const fs::path complete = so::shard_database(run, w, k), partial = so::shard_database(run, w, k, true);
    if (fs::exists(complete, ec)) {
        try {
            db::Store s(complete.string(), db::Store::Mode::Immutable);
            db::Statement st(s.db(), "SELECT status, executed FROM runs ORDER BY id DESC LIMIT 1");
            if (st.step() && st.column_text(0) == "complete") return {"done", std::to_string(st.column_int(1)) + " jobs"};
            const auto failed = db::query_int(s.db(), "SELECT count(*) FROM jobs WHERE status IN ('failed', 'skipped')").value_or(0);
            return {"failed", std::to_string(failed) + " jobs failed or skipped"};
        } catch (const std::exception& e) {
            return {"failed", std::string("its database cannot be read: ") + e.what()};
        }
    }
    if (const auto it = queue.find({array_id, static_cast<long>(k)}); it != queue.end()) {
        const std::string& s = it->second.state;
        if (s == "PD") return {"pending", it->second.reason};
        return {"running", s == "R" ? "" : s};
    }
    if (fs::exists(partial, ec)) {
        try {
            db::Store s(partial.string(), db::Store::Mode::Immutable);
            const auto done = db::query_int(s.db(), "SELECT count(*) FROM jobs WHERE status = 'done'").value_or(0);
            return {"stopped", std::to_string(done) + " jobs finished, kept in " + partial.filename().string()};
        } catch (const std::exception& e) {
            return {"stopped", std::string("its partial database cannot be read: ") + e.what()};
        }
    }
    if (fs::exists(so::shard_log(run, w, k), ec)) return {"lost", "ended without publishing its database (killed, cancelled or out of time)"};
    return {"not run", "cancelled before it started (an earlier wave failed, or the run was cancelled)"};
}

std::string last_line(const fs::path& p) {
    std::ifstream in(p);
    std::string line, last;
    while (std::getline(in, line))
        if (!line.empty()) last = line;
    return last;
}

// ---- merging ----------------------------------------------------------------

struct MergeReport {
    std::int64_t taken = 0, failed = 0, present = 0, refused = 0, merged = 0;
};

}  // namespace

int merge_into_shard(const std::string& into, const std::vector<std::string>& files, const Common& c, const pipeline::StageRegistry& reg) {
    if (files.empty()) {
        std::cerr << "chromasweep merge --into: give the shard databases to merge\n";
        return kBadInput;
    }
    if (fs::exists(into)) {
        std::cerr << "chromasweep: '" << into << "' exists; --into makes a new shard database and overwrites nothing\n";
        return kBadInput;
    }
    // The first shard says which experiment and manifest; every other must agree.
    db::ShardRecord rec;
    {
        const db::FileCheck f = db::check_database_file(files.front());
        if (f.kind != db::FileKind::Chromasweep) {
            std::cerr << "chromasweep: shard '" << files.front() << "' is not a chromasweep database; nothing was merged\n";
            return kBadInput;
        }
        db::Store first(files.front(), db::Store::Mode::Immutable);
        const auto r = db::read_shard_record(first.db());
        if (!r) {
            std::cerr << "chromasweep: shard '" << files.front() << "' records no shard; nothing was merged\n";
            return kBadInput;
        }
        rec = *r;
    }
    const fs::path tmp = into + ".tmp." + std::to_string(::getpid());
    std::int64_t taken = 0;
    try {
        {
            db::Store out(tmp.string());
            db::ShardRecord merged = rec;
            merged.wave = -1, merged.shard = -1, merged.jobs = 0;  // a merge of shards, not one of the plan's
            db::write_shard_record(out.db(), merged);
            for (const std::string& f : files) {
                ensure_tables_of(out, f, reg);
                const db::MergeOutcome m = db::merge_shard(out, f, rec.experiment, rec.manifest_digest);
                taken += m.taken;
                if (!c.quiet) std::cout << "merged " << f << ": " << m.taken << " jobs taken, " << m.present << " already there\n";
            }
            out.db().exec("PRAGMA wal_checkpoint(TRUNCATE)");
            out.db().exec("PRAGMA journal_mode=DELETE");
        }
        fs::rename(tmp, into);
    } catch (...) {
        std::error_code ec;
        for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(tmp.string() + suffix, ec);
        throw;
    }
    std::cout << "wrote " << into << ": " << files.size() << " shards, " << taken << " jobs, a shard of " << rec.experiment
              << " that merges like any other\n";
    return 0;
}

int merge_command(std::optional<std::int64_t> run_id, const std::vector<std::string>& files, const Common& c, const pipeline::StageRegistry& reg,
                  bool finalise) {
    if (!database_exists(c.db)) return kBadInput;
    if (!run_id && files.empty()) {
        std::cerr << "chromasweep merge: give --run ID or shard databases\n";
        return kBadInput;
    }
    install_signal_handlers();
    auto lock = lock_db(c.db, c.wait);
    if (!lock) return kBusy;
    db::Store store = open_for_writing(c.db, reg);

    // What to merge: the files given, or every shard the run published
    // (complete, else partial), in wave and shard order.
    struct Item {
        std::string path;
        long wave = -1, shard = -1;
        bool partial = false;
    };
    std::vector<Item> items;
    Json rec, summary = Json::array();
    fs::path run;
    if (run_id) {
        run = run_folder(c.db, *run_id);
        if (!fs::exists(run / "run.json")) {
            std::cerr << "chromasweep: no cluster run " << *run_id << " beside " << c.db << " (no " << (run / "run.json").string() << ")\n";
            return kBadInput;
        }
        rec = read_json(run / "run.json");
        for (std::size_t w = 0; w < rec.at("waves").size(); ++w)
            for (std::size_t k = 0; k < rec["waves"][w].at("shards").get<std::size_t>(); ++k) {
                const fs::path complete = so::shard_database(run, w, k), partial = so::shard_database(run, w, k, true);
                if (fs::exists(complete)) items.push_back({complete.string(), static_cast<long>(w), static_cast<long>(k), false});
                else if (fs::exists(partial)) items.push_back({partial.string(), static_cast<long>(w), static_cast<long>(k), true});
                else summary.push_back({{"wave", w}, {"shard", k}, {"state", "missing"}});
            }
    }
    for (const auto& f : files) items.push_back({f});

    MergeReport total;
    const auto t0 = std::chrono::steady_clock::now();
    std::set<std::string> experiments;
    if (run_id) experiments.insert(rec.at("experiment").get<std::string>());
    for (const Item& it : items) {
        if (stop_requested()) break;
        Json entry = {{"file", it.path}};
        if (it.wave >= 0) entry["wave"] = it.wave, entry["shard"] = it.shard;
        try {
            // The experiment the shard says it is of; its manifest must be the one stored here.
            std::string experiment;
            if (run_id) experiment = rec.at("experiment").get<std::string>();
            else {
                const db::FileCheck f = db::check_database_file(it.path);
                if (f.kind == db::FileKind::Chromasweep) {
                    db::Store s(it.path, db::Store::Mode::Immutable);
                    if (const auto r = db::read_shard_record(s.db())) experiment = r->experiment;
                }
            }
            const auto row = experiment.empty() ? std::nullopt : store.experiment(experiment);
            if (row) ensure_tables_of(store, it.path, reg);
            if (!experiment.empty() && !row)
                throw db::DbError("shard '" + it.path + "' is of experiment '" + experiment + "', which '" + c.db + "' does not hold; nothing was merged", 0);
            const db::MergeOutcome m = db::merge_shard(store, it.path, experiment, row ? db::manifest_digest(row->manifest) : std::string());
            experiments.insert(experiment);
            total.taken += m.taken, total.failed += m.failed, total.present += m.present, ++total.merged;
            if (!c.quiet)
                std::cout << "merged " << it.path << " (wave " << m.shard.wave << ", shard " << m.shard.shard << (it.partial ? ", partial" : "")
                          << "): " << m.taken << " jobs taken, " << m.present << " already here, " << m.failed << " failures recorded\n";
            entry["state"] = it.partial ? "partial" : "merged";
            entry["taken"] = m.taken, entry["present"] = m.present, entry["failed"] = m.failed;
        } catch (const std::exception& e) {
            std::cerr << "chromasweep: " << e.what() << '\n';
            entry["state"] = "refused";
            entry["message"] = e.what();
            ++total.refused;
        }
        summary.push_back(entry);
    }

    const double merge_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!finalise) return total.refused > 0 ? kBadInput : 0;
    std::cout << "merged " << total.merged << " shards (" << total.taken << " jobs taken, " << total.present << " already here) in " << std::fixed
              << std::setprecision(2) << merge_seconds << " s (" << std::setprecision(0)
              << (merge_seconds > 0 ? static_cast<double>(total.taken + total.present) / merge_seconds : 0.0) << " jobs/s)\n";
    std::cout.unsetf(std::ios::floatfield);
    std::cout << std::setprecision(6);
    // Each experiment merged into: its status from its jobs, a run row for
    // the merge, its rankings when results came in.
    bool complete = total.refused == 0 && !experiments.empty();
    std::int64_t missing = 0;
    for (const std::string& name : experiments) {
        const auto row = store.experiment(name);
        if (!row) continue;
        const ExperimentState s = experiment_state(store, row->id);
        const std::int64_t run_row = store.begin_run(row->id, 0, s.members);
        db::RunCounts counts;
        counts.executed = total.taken;
        counts.cached = total.present;
        counts.failed = s.failed;
        store.finish_run(run_row, counts, s.status());
        store.set_experiment_status(row->id, s.status());
        complete = complete && s.status() == db::RunStatus::Complete;
        missing += s.members - s.done;
        std::cout << name << ": " << s.done << " of " << s.members << " jobs done" << (s.failed ? ", " + std::to_string(s.failed) + " failed or skipped" : "")
                  << " (" << db::text(s.status()) << ")\n";
        // Always: shards merged while the run went on (submit --wait) brought
        // results in that this merge finds present.
        if (s.done > 0) update_rankings(store, name, c);
    }
    if (run_id) {
        Json merged = {{"merged_at", db::now_iso8601()}, {"complete", complete}, {"missing_jobs", missing}, {"shards", summary},
                       {"taken", total.taken}, {"refused", total.refused}, {"seconds", merge_seconds}};
        write_json(run / "merged.json", merged);
    }
    if (total.refused > 0) return kBadInput;
    return complete ? 0 : 1;
}

int submit_cluster(const std::string& path, const ClusterOptions& o, const Common& c, const pipeline::StageRegistry& reg) {
    install_signal_handlers();
    if (!so::slurm::available()) {
        std::cerr << "chromasweep: --backend slurm needs Slurm's sbatch, squeue and scontrol in PATH (none found); nothing was submitted\n";
        return kBadInput;
    }
    const pipeline::Manifest m = pipeline::load_manifest(path, reg);
    pipeline::make_plan(m, plan_options(c));  // every error before anything is written
    if (stop_requested()) return stopped_before_start();
    const std::string dbp = resolve_db(c, &m);
    if (fs::path(dbp).has_parent_path()) fs::create_directories(fs::path(dbp).parent_path());
    std::optional<Submitted> s;
    {
        auto lock = lock_db(dbp, c.wait);
        if (!lock) return kBusy;
        db::Store store = open_for_writing(dbp, reg);
        const auto row = store.upsert_experiment(m.experiment, m.text, fs::absolute(path).string(), fs::absolute(m.base_dir).string(),
                                                 db::RunStatus::Running);
        s = submit_manifest(m, path, o, c, store, row);
        if (!s) {
            std::cout << m.experiment << ": every job is cached; nothing to submit\n";
            return run_experiment(m, store, row, c);
        }
    }
    print_submitted(*s, dbp);
    return o.wait ? wait_for_run(dbp, s->run, o, c, reg) : 0;
}

int run_shard(const std::string& shard_path, const std::string& scratch_opt, double publish_minutes, const Common& c,
              const pipeline::StageRegistry& reg) {
    install_signal_handlers();
    const so::LoadedShard s = so::load_shard(shard_path, reg);
    std::string dir = scratch_opt;
    if (dir.empty()) dir = std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp";
    fs::create_directories(dir);
    const fs::path scratch = fs::path(dir) / ("chromasweep-" + std::to_string(s.header.run) + "-w" + std::to_string(s.wave) + "-s" + std::to_string(s.shard) +
                                              "-" + std::to_string(::getpid()) + ".sqlite");
    auto remove_scratch = [&] {
        std::error_code ec;
        for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(scratch.string() + suffix, ec);
    };
    remove_scratch();
    std::cout << "shard " << s.shard << " of wave " << s.wave << " of cluster run " << s.header.run << " (" << s.header.experiment << "): " << s.jobs
              << " jobs, " << s.plan.jobs.size() - s.jobs << " read, on " << c.jobs << " threads, scratch " << scratch.string() << std::endl;
    // A task run again (requeued by Slurm, or by hand) goes on from what the
    // shard published before: its partial database is where scratch starts.
    const fs::path earlier = so::shard_database(s.run, static_cast<std::size_t>(s.wave), static_cast<std::size_t>(s.shard), true);
    if (fs::exists(earlier)) {
        try {
            std::int64_t done = 0;
            {
                db::Store prev(earlier.string(), db::Store::Mode::Immutable);
                const auto r = db::read_shard_record(prev.db());
                const db::ShardRecord want = s.record();
                if (!r || r->experiment != want.experiment || r->manifest_digest != want.manifest_digest || r->run != want.run || r->wave != want.wave ||
                    r->shard != want.shard)
                    throw std::runtime_error("it is not this shard's");
                done = db::query_int(prev.db(), "SELECT count(*) FROM jobs WHERE status = 'done'").value_or(0);
            }
            fs::copy_file(earlier, scratch);
            std::cout << "shard " << s.shard << ": going on from " << done << " jobs done in " << earlier.filename().string() << std::endl;
        } catch (const std::exception& e) {
            std::cerr << "chromasweep: warning: not going on from " << earlier.string() << ": " << e.what() << '\n';
            remove_scratch();
        }
    }
    pipeline::RunSummary summary;
    try {
        db::Store store(scratch.string());
        db::write_shard_record(store.db(), s.record());
        const auto row = store.upsert_experiment(s.header.experiment, s.header.manifest_text, s.header.manifest_path, s.header.base_dir,
                                                 db::RunStatus::Running);
        pipeline::RunOptions ro = run_options(c);
        ro.only = &s.only;
        ro.input_databases = s.databases;
        ro.input_source = &s.source;
        PartialPublisher snapshots(scratch, so::shard_database(s.run, static_cast<std::size_t>(s.wave), static_cast<std::size_t>(s.shard), true),
                                   publish_minutes * 60);
        summary = pipeline::run_plan(s.plan, store, row.id, ro);
        snapshots.stop();
        store.db().exec("PRAGMA wal_checkpoint(TRUNCATE)");
        store.db().exec("PRAGMA journal_mode=DELETE");
    } catch (...) {
        remove_scratch();
        throw;
    }
    std::cout << "shard " << s.shard << ": " << summary.line() << " in " << std::fixed << std::setprecision(1) << summary.seconds << " s" << std::endl;
    for (const auto& f : summary.failures) std::cerr << "chromasweep: failed: " << f << '\n';
    const bool partial = summary.status == db::RunStatus::Interrupted;
    const fs::path to = so::shard_database(s.run, static_cast<std::size_t>(s.wave), static_cast<std::size_t>(s.shard), partial);
    so::publish_file(scratch, to);
    remove_scratch();
    if (!partial) {
        std::error_code ec;  // a snapshot of it made while it ran is out of date
        fs::remove(so::shard_database(s.run, static_cast<std::size_t>(s.wave), static_cast<std::size_t>(s.shard), true), ec);
    }
    std::cout << "published " << to.string() << std::endl;
    return exit_status(summary);
}

void print_cluster_status(const std::string& db_path, std::ostream& out) {
    const auto ids = so::run_ids(db_path);
    if (ids.empty()) return;
    const bool slurm = so::slurm::available();
    for (std::int64_t id : ids) {
        const fs::path run = run_folder(db_path, id);
        Json rec;
        try {
            rec = read_json(run / "run.json");
        } catch (const std::exception& e) {
            out << "cluster run " << id << ": " << e.what() << '\n';
            continue;
        }
        std::map<std::pair<std::string, long>, so::slurm::Task> queue;
        std::string queue_note;
        if (slurm) {
            try {
                for (auto& t : so::slurm::queue(job_names(rec))) {
                    queue[{t.job_id, t.index}] = t;
                }
            } catch (const std::exception& e) {
                queue_note = std::string(" (") + e.what() + ": states from the run folder alone)";
            }
        } else {
            queue_note = " (no squeue here: states from the run folder alone)";
        }
        out << "cluster run " << id << " of " << rec.value("experiment", "?") << " (" << rec.value("backend", "?") << ", submitted "
            << rec.value("created_at", "?") << "): " << rec.value("jobs", 0) << " jobs in " << rec.at("waves").size() << " waves" << queue_note
            << (rec.contains("superseded_by") ? "; resumed as run " + rec["superseded_by"].dump() : "") << '\n';
        for (std::size_t w = 0; w < rec.at("waves").size(); ++w) {
            const Json& wave = rec["waves"][w];
            const std::string jid = wave.value("job_id", "");
            std::map<std::string, int> counts;
            std::vector<std::string> notes;
            const std::size_t n = wave.at("shards").get<std::size_t>();
            for (std::size_t k = 0; k < n; ++k) {
                const ShardState st = shard_state(run, w, k, queue, jid);
                ++counts[st.state];
                if (st.state != "done" && st.state != "running" && st.state != "pending") {
                    std::string note = "    shard " + std::to_string(k) + ": " + st.state + (st.detail.empty() ? "" : ": " + st.detail);
                    const fs::path log = so::shard_log(run, w, k);
                    if (fs::exists(log)) {
                        note += "; log " + log.string();
                        const std::string last = last_line(log);
                        if (!last.empty()) note += "\n      " + last;
                    }
                    notes.push_back(note);
                }
            }
            out << "  wave " << w << " (Slurm job " << (jid.empty() ? "not submitted" : jid) << "): " << n << " shards:";
            bool first = true;
            for (const char* s : {"done", "running", "pending", "failed", "stopped", "lost", "not run"})
                if (counts[s]) out << (first ? " " : ", ") << counts[s] << ' ' << s, first = false;
            out << '\n';
            for (const auto& note : notes) out << note << '\n';
        }
        const std::string mid = rec.at("merge").value("job_id", "");
        out << "  merge (Slurm job " << (mid.empty() ? "not submitted" : mid) << "): ";
        bool merge_queued = false;
        for (const auto& [k, t] : queue)
            if (t.job_id == mid) merge_queued = true, out << (t.state == "PD" ? "pending" : "running");
        if (!merge_queued) {
            if (fs::exists(run / "merged.json")) {
                try {
                    const Json mg = read_json(run / "merged.json");
                    out << "merged at " << mg.value("merged_at", "?") << ": "
                        << (mg.value("complete", false) ? "experiment complete" : std::to_string(mg.value("missing_jobs", 0)) + " jobs missing");
                    if (mg.value("refused", 0) > 0) out << ", " << mg.value("refused", 0) << " shards refused";
                } catch (const std::exception& e) {
                    out << e.what();
                }
            } else out << "not run" << (fs::exists(run / "merge.log") ? "; log " + (run / "merge.log").string() : "");
        }
        out << '\n';
    }
}

bool last_run_was_cluster(const std::string& db_path, const std::string& experiment) {
    const auto ids = so::run_ids(db_path);
    for (auto it = ids.rbegin(); it != ids.rend(); ++it) {
        try {
            const Json rec = read_json(run_folder(db_path, *it) / "run.json");
            if (rec.value("experiment", "") == experiment) return !rec.contains("superseded_by");
        } catch (const std::exception&) {
        }
    }
    return false;
}

std::vector<std::string> unfinished_cluster_experiments(const std::string& db_path) {
    std::vector<std::string> out;
    if (so::run_ids(db_path).empty() || !fs::exists(db_path)) return out;
    db::Store store(db_path, db::Store::Mode::ReadOnly);
    for (const auto& e : store.experiments())
        if (e.status != db::RunStatus::Complete && e.status != db::RunStatus::Queued && last_run_was_cluster(db_path, e.name)) out.push_back(e.name);
    return out;
}

int resume_cluster(const std::string& experiment, const ClusterOptions& given, const Common& c, const pipeline::StageRegistry& reg) {
    if (!database_exists(c.db)) return kBadInput;
    install_signal_handlers();
    // The experiment's latest cluster run.
    std::int64_t id = 0;
    Json rec;
    for (std::int64_t r : so::run_ids(c.db)) {
        const Json j = read_json(run_folder(c.db, r) / "run.json");
        if (experiment.empty() || j.value("experiment", "") == experiment) id = r, rec = j;
    }
    if (id == 0) {
        std::cerr << "chromasweep: no cluster run " << (experiment.empty() ? "" : "of " + experiment + " ") << "beside " << c.db << '\n';
        return kBadInput;
    }
    if (!so::slurm::available()) {
        std::cerr << "chromasweep: resuming cluster run " << id << " needs Slurm's sbatch and squeue in PATH; nothing was changed\n";
        return kBadInput;
    }
    // Tasks still queued or running: merge what they published, resubmit
    // nothing. Otherwise the run's merge job has nothing left to wait for:
    // it is cancelled (if it has not ended already) and the merge done here.
    const auto queued = so::slurm::queue(job_names(rec));
    const std::string merge_id = rec.at("merge").value("job_id", "");
    std::size_t tasks = 0;
    for (const auto& t : queued) tasks += t.job_id != merge_id;
    if (tasks == 0 && !queued.empty()) {
        try {
            so::slurm::cancel({merge_id});
        } catch (const std::exception& e) {
            std::cerr << "chromasweep: " << e.what() << " (the merge job had ended; going on)\n";
        }
    }
    const int merged = merge_command(id, {}, c, reg);
    if (merged == kBusy || merged == kInterrupted) return merged;
    if (merged == kBadInput) std::cerr << "chromasweep: some shards of cluster run " << id << " were refused (above): their jobs count as missing\n";
    if (merged == 0) {
        std::cout << "cluster run " << id << " is merged and complete; nothing to resubmit\n";
        return 0;
    }
    if (tasks > 0) {
        std::cout << "cluster run " << id << " still has " << tasks << " tasks queued or running; merged what finished, resubmitted nothing\n";
        return 0;
    }

    ClusterOptions o = given;
    const Json& opt = rec.at("options");
    if (o.shards == 0 && o.shard_minutes == 0) o.shards = opt.value("shards", std::size_t{0}), o.shard_minutes = opt.value("shard_minutes", 0.0);
    if (o.max_running == 0) o.max_running = opt.value("max_running", std::size_t{0});
    if (o.partition.empty()) o.partition = opt.value("partition", "");
    if (o.time.empty()) o.time = opt.value("time", "");
    if (o.account.empty()) o.account = opt.value("account", "");
    if (o.scratch.empty()) o.scratch = opt.value("scratch", "");
    if (o.sbatch_args.empty()) o.sbatch_args = opt.value("sbatch_args", std::vector<std::string>{});
    if (o.cpus_per_task == 1) o.cpus_per_task = opt.value("cpus_per_task", 1);

    std::optional<Submitted> s;
    {
        auto lock = lock_db(c.db, c.wait);
        if (!lock) return kBusy;
        db::Store store = open_for_writing(c.db, reg);
        const auto row = store.experiment(rec.at("experiment").get<std::string>());
        if (!row) {
            std::cerr << "chromasweep: cluster run " << id << " is of experiment " << rec.at("experiment") << ", which " << c.db << " does not hold\n";
            return kBadInput;
        }
        const pipeline::Manifest m = manifest_from_row(*row, reg);
        s = submit_manifest(m, row->manifest_path, o, c, store, *row);
        if (!s) {
            std::cout << row->name << ": every job is done; nothing to resubmit\n";
            return 0;
        }
    }
    rec["superseded_by"] = s->run;
    write_json(run_folder(c.db, id) / "run.json", rec);
    std::cout << "resumed cluster run " << id << " as run " << s->run << " with the " << s->record.at("jobs").get<std::size_t>() << " jobs still missing\n";
    print_submitted(*s, c.db);
    return o.wait ? wait_for_run(c.db, s->run, o, c, reg) : 0;
}

}  // namespace chromasweep::cli
