#include "pipeline/executor.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include <pthread.h>

namespace chromasweep::pipeline {
namespace {

double steady_now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string inputs_json(const Plan& plan, const Job& job) {
    Json a = Json::array();
    for (std::uint32_t i : job.inputs) a.push_back(plan.jobs[i].key.hex());
    return a.dump();
}

// The single writer: finished jobs queue up here and go to the database in
// transactions of up to batch_jobs, at least every batch_seconds.
class Writer {
public:
    Writer(db::Store& store, std::int64_t run_id, const RunOptions& opt)
        : store_(store), run_id_(run_id), opt_(opt), thread_([this] {
              // Named, so a profile or /proc/PID/task/*/comm tells its CPU apart from the workers'.
              pthread_setname_np(pthread_self(), "cs-writer");
              loop();
          }) {}
    ~Writer() { finish(); }

    // Blocks while max_queued jobs wait to be written: when the database is
    // the bottleneck, workers slow down instead of holding every finished
    // result in memory (the paper sweep peaked at 6.2 GB without this).
    void push(db::FinishedJob&& f) {
        bool full;
        {
            std::unique_lock<std::mutex> lk(m_);
            // While the writer merges (seconds, db/staging.hpp) the queue may
            // grow further, so the workers go on.
            room_.wait(lk, [this] {
                return queue_.size() < (merging_.load() ? opt_.max_queued_merging : opt_.max_queued) || done_ || failed_.load();
            });
            queue_.push_back(std::move(f));
            full = queue_.size() >= opt_.batch_jobs;
        }
        if (full) cv_.notify_one();
    }
    // Writes what is queued and stops; returns the first database error, if any.
    std::string finish() {
        {
            std::lock_guard<std::mutex> g(m_);
            done_ = true;
        }
        cv_.notify_one();
        room_.notify_all();
        if (thread_.joinable()) thread_.join();
        return fatal_;
    }
    bool failed() const { return failed_.load(); }

private:
    void loop() {
        std::vector<db::FinishedJob> batch;
        while (true) {
            {
                std::unique_lock<std::mutex> lk(m_);
                cv_.wait_for(lk, std::chrono::duration<double>(opt_.batch_seconds),
                             [this] { return done_ || queue_.size() >= opt_.batch_jobs; });
                batch.swap(queue_);
                if (batch.empty() && done_) break;
            }
            room_.notify_all();
            if (batch.empty() || !fatal_.empty()) {
                batch.clear();
                continue;
            }
            try {
                store_.stage_batch(batch, run_id_);
                // Readers (the workers loading artifacts) are almost always
                // open, which starves SQLite's own checkpoints: rewind the
                // WAL now and then (measured: 1.5 GB of WAL after 3 minutes
                // of the paper sweep without this).
                if (store_.staged_jobs() >= opt_.merge_jobs || steady_now() - last_merge_ >= merge_every_) {
                    merging_ = true;
                    room_.notify_all();
                    const MergingDone done{merging_};
                    store_.merge_staged(false);
                    store_.db().checkpoint_restart(50);
                    last_merge_ = steady_now();
                    merge_every_ = std::min(2 * merge_every_, std::max(opt_.merge_seconds, opt_.merge_seconds_most));
                } else if (++batches_ % kCheckpointEvery == 0) store_.db().checkpoint_restart(50);
            } catch (const std::exception& e) {
                fatal_ = e.what();
                failed_ = true;
            }
            batch.clear();
        }
        // What is staged goes to the tables, even after a failure (what
        // could not be merged stays staged, for the next open to merge).
        try {
            store_.merge_staged(true);
        } catch (const std::exception& e) {
            if (fatal_.empty()) fatal_ = e.what();
            failed_ = true;
        }
    }

    db::Store& store_;
    std::int64_t run_id_;
    const RunOptions& opt_;
    std::mutex m_;
    std::condition_variable cv_, room_;
    std::vector<db::FinishedJob> queue_;
    static constexpr std::uint64_t kCheckpointEvery = 16;
    std::uint64_t batches_ = 0;
    bool done_ = false;
    std::string fatal_;
    std::atomic<bool> failed_{false};
    std::atomic<bool> merging_{false};
    double last_merge_ = steady_now(), merge_every_ = opt_.merge_seconds;
    struct MergingDone {
        std::atomic<bool>& merging;
        ~MergingDone() { merging = false; }
    };
    std::thread thread_;
};

struct Slot {
    std::mutex m;
    Value value;
    std::atomic<int> deps_left{0};
    std::atomic<int> consumers_left{0};
    std::atomic<bool> input_failed{false};
};

class Execution {
public:
    Execution(const Plan& plan, db::Store& store, const std::vector<JobDecision>& decisions, std::int64_t run_id,
              const RunOptions& opt, std::ostream& log, ProgressCounters& counters)
        : plan_(plan), store_(store), dec_(decisions), opt_(opt), log_(log), counters_(counters),
          slots_(new Slot[plan.jobs.size()]), writer_(store, run_id, opt) {}

    void run(RunSummary& summary);

private:
    bool stopping() const { return stop_all_.load() || (opt_.stop && opt_.stop->load()) || writer_.failed(); }
    void execute(std::uint32_t j, tbb::task_group& tg);
    void finish_job(std::uint32_t j, bool ok, tbb::task_group& tg);
    void release_inputs(std::uint32_t j);
    void group_ready(std::vector<std::uint32_t>& ready) const;
    void release(const StageDef& st);
    Value obtain(std::uint32_t j);
    std::optional<std::vector<std::uint8_t>> read_input(std::uint32_t j);
    Value compute(std::uint32_t j);
    db::Store& reader();
    db::FinishedJob record(std::uint32_t j, db::JobStatus status, std::string reason, double started, double seconds);
    db::FinishedJob record_done(std::uint32_t j, const Value& v, Reason reason, double started, double seconds);
    void note_failure(std::uint32_t j, const std::string& message);

    const Plan& plan_;
    db::Store& store_;
    const std::vector<JobDecision>& dec_;
    const RunOptions& opt_;
    std::ostream& log_;
    ProgressCounters& counters_;
    std::unique_ptr<Slot[]> slots_;
    std::vector<std::uint32_t> consumer_start_, consumers_;  // CSR: consumers that run
    // Jobs still to finish of each stage with a release hook, one count for
    // all of a stage's nodes; by node, nullptr for a stage without one.
    std::vector<std::unique_ptr<std::atomic<std::int64_t>>> stage_left_;
    std::vector<std::atomic<std::int64_t>*> stage_left_of_node_;
    tbb::enumerable_thread_specific<std::unique_ptr<db::Store>> readers_;
    tbb::enumerable_thread_specific<std::vector<std::unique_ptr<db::Store>>> input_readers_;
    std::atomic<bool> stop_all_{false};
    std::mutex failures_m_, log_m_;
    std::vector<std::string> failures_;
    std::atomic<std::int64_t> repaired_{0}, rebuilt_{0};
    Writer writer_;
};

db::Store& Execution::reader() {
    auto& r = readers_.local();
    if (!r) r = std::make_unique<db::Store>(store_.path(), db::Store::Mode::ReadOnly);
    return *r;
}

// A stored job from elsewhere (a shard's inputs); nullopt if it is not there.
std::optional<std::vector<std::uint8_t>> Execution::read_input(std::uint32_t j) {
    const std::int32_t src = (*opt_.input_source)[j];
    auto& rs = input_readers_.local();
    if (rs.empty()) rs.resize(opt_.input_databases.size());
    auto& r = rs.at(static_cast<std::size_t>(src));
    if (!r) r = std::make_unique<db::Store>(opt_.input_databases[static_cast<std::size_t>(src)], db::Store::Mode::Immutable);
    return r->read_artifact(plan_.jobs[j].key.hex());
}

db::FinishedJob Execution::record(std::uint32_t j, db::JobStatus status, std::string reason, double started, double seconds) {
    const Job& job = plan_.jobs[j];
    const StageDef& st = plan_.stage_of(job);
    db::FinishedJob f;
    f.key = job.key.hex();
    f.stage = st.name;
    f.version = st.version;
    f.params = plan_.variant_of(job).key_text;
    f.inputs = inputs_json(plan_, job);
    f.status = status;
    f.reason = std::move(reason);
    f.started_at = started;
    f.seconds = seconds;
    return f;
}

// A finished job's row with its artifact (if stored) and result rows.
db::FinishedJob Execution::record_done(std::uint32_t j, const Value& v, Reason reason, double started, double seconds) {
    const StageDef& st = plan_.stage_of(plan_.jobs[j]);
    db::FinishedJob f = record(j, db::JobStatus::Done, reason_text(reason), started, seconds);
    if (st.persist) {
        f.artifact = st.output->encode(v.data.get());
        f.artifact_type = st.output->name;
        f.store_artifact = true;
    }
    if (st.results) {
        f.result_table = &st.results->spec;
        // Packed while it waits for the writer (db/packed_rows.hpp).
        f.packed_rows = db::PackedRows::pack(st.results->rows(v));
    }
    return f;
}

void Execution::note_failure(std::uint32_t j, const std::string& message) {
    const Job& job = plan_.jobs[j];
    std::string line = plan_.node_of(job).name + " [" + plan_.coords_text(job) + "] job " + job.key.hex().substr(0, 12) + ": " + message;
    std::lock_guard<std::mutex> g(failures_m_);
    if (failures_.size() < 20) failures_.push_back(line);
}

// A job's value: produced by its own task if it runs, else loaded from the
// cache (checksum verified) or, for a view, rebuilt from its inputs.
Value Execution::obtain(std::uint32_t j) {
    Slot& s = slots_[j];
    std::lock_guard<std::mutex> g(s.m);
    if (s.value.data) return s.value;
    const Job& job = plan_.jobs[j];
    const StageDef& st = plan_.stage_of(job);
    // A job that runs has set its value before its consumers start; only the
    // repair of a corrupt artifact upstream can ask sooner, and then it is computed here.
    if (dec_[j].run) return s.value = compute(j);
    if (!st.persist) {
        ++rebuilt_;  // a view: rebuilt from its inputs, never stored
        s.value = compute(j);
        release_inputs(j);  // it holds what it needs of them
        return s.value;
    }
    std::string problem;
    const bool elsewhere = opt_.input_source && (*opt_.input_source)[j] >= 0;
    try {
        if (auto bytes = elsewhere ? read_input(j) : reader().read_artifact(job.key.hex()))
            return s.value = Value{st.output->decode(*bytes), st.output};
        problem = "the artifact of job " + job.key.hex() + " is missing";
    } catch (const db::CorruptArtifact& e) {
        problem = e.what();
    }
    if (elsewhere || (opt_.only && !(*opt_.only)[j]))
        throw std::runtime_error(plan_.node_of(job).name + " [" + plan_.coords_text(job) + "], an input: " + problem + " in " +
                                 (elsewhere ? opt_.input_databases[static_cast<std::size_t>((*opt_.input_source)[j])] : store_.path()) +
                                 " (it is not computed here)");
    {
        // Workers repair in parallel; the log is one stream.
        std::lock_guard<std::mutex> log_guard(log_m_);
        log_ << "warning: " << plan_.node_of(job).name << " [" << plan_.coords_text(job) << "]: " << problem << "; recomputing it\n";
    }
    const double t0 = db::now_seconds(), s0 = steady_now();
    s.value = compute(j);
    writer_.push(record_done(j, s.value, Reason::ArtifactCorrupt, t0, steady_now() - s0));
    ++repaired_;
    return s.value;
}

Value Execution::compute(std::uint32_t j) {
    const Job& job = plan_.jobs[j];
    const StageDef& st = plan_.stage_of(job);
    std::vector<Value> inputs;
    inputs.reserve(job.inputs.size());
    for (std::uint32_t i : job.inputs) inputs.push_back(obtain(i));
    Value v = st.run(plan_.variant_of(job).typed, inputs, JobContext{plan_.node_of(job).name, job.key.hex()});
    if (v.type != st.output || !v.data)
        throw std::logic_error("stage " + st.name + " returned " + (v.type ? v.type->name : "nothing") + " instead of " + st.output->name);
    return v;
}

void Execution::execute(std::uint32_t j, tbb::task_group& tg) {
    if (stopping()) return;  // left pending for a later run
    Slot& s = slots_[j];
    if (s.input_failed) {
        writer_.push(record(j, db::JobStatus::Skipped, "an input failed", db::now_seconds(), 0));
        ++counters_.skipped;
        finish_job(j, false, tg);
        return;
    }
    const double t0 = db::now_seconds(), s0 = steady_now();
    std::string error;
    try {
        Value v = compute(j);
        const double secs = steady_now() - s0;
        db::FinishedJob f = record_done(j, v, dec_[j].reason, t0, secs);
        {
            std::lock_guard<std::mutex> g(s.m);
            if (s.consumers_left.load() > 0) s.value = std::move(v);
        }
        writer_.push(std::move(f));
        ++counters_.executed;
    } catch (const std::exception& e) {
        error = e.what();
        if (error.empty()) error = "the stage threw an exception with no message";
    } catch (...) {
        // Whatever a stage throws fails its job, never the run.
        error = "the stage threw something that is not a std::exception";
    }
    if (!error.empty()) {
        note_failure(j, error);
        db::FinishedJob f = record(j, db::JobStatus::Failed, reason_text(dec_[j].reason), t0, steady_now() - s0);
        f.error = error;
        writer_.push(std::move(f));
        ++counters_.failed;
        if (opt_.fail_fast) stop_all_ = true;
    }
    finish_job(j, error.empty(), tg);
}

// An input's value is dropped when the last job or view that reads it is done with it.
void Execution::release_inputs(std::uint32_t j) {
    for (std::uint32_t i : plan_.jobs[j].inputs) {
        Slot& in = slots_[i];
        if (in.consumers_left.fetch_sub(1) == 1) {
            std::lock_guard<std::mutex> g(in.m);
            in.value = {};
        }
    }
}

void Execution::finish_job(std::uint32_t j, bool ok, tbb::task_group& tg) {
    release_inputs(j);
    if (std::atomic<std::int64_t>* left = stage_left_of_node_[plan_.jobs[j].node]; left && left->fetch_sub(1) == 1) release(plan_.stage_of(plan_.jobs[j]));
    for (std::uint32_t k = consumer_start_[j]; k < consumer_start_[j + 1]; ++k) {
        const std::uint32_t c = consumers_[k];
        if (!ok) slots_[c].input_failed = true;
        if (slots_[c].deps_left.fetch_sub(1) == 1) tg.run([this, c, &tg] { execute(c, tg); });
    }
}

// A stage's memo dropped (StageDef::release).
void Execution::release(const StageDef& st) {
    try {
        st.release();
    } catch (const std::exception& e) {  // a memo not dropped costs memory, not a result
        std::lock_guard<std::mutex> g(log_m_);
        log_ << "stage " << st.name << ": dropping what it keeps between jobs failed: " << e.what() << "\n";
    }
}

// A node's ready jobs grouped by their stage's run_together parameters, in
// plan order within a group, so that a worker going through them (each takes
// from its own end of the spawned list) meets a group's jobs one after another.
void Execution::group_ready(std::vector<std::uint32_t>& ready) const {
    const bool any = std::any_of(ready.begin(), ready.end(), [&](std::uint32_t j) { return !plan_.stage_of(plan_.jobs[j]).run_together.empty(); });
    if (!any) return;
    struct Keyed {
        std::uint32_t node;
        std::string group;  // the run_together parameters' values
        std::uint32_t job;
    };
    std::vector<Keyed> keyed;
    keyed.reserve(ready.size());
    for (std::uint32_t j : ready) {
        const Job& job = plan_.jobs[j];
        std::string group;
        const Json& params = plan_.variant_of(job).params;
        for (const std::string& name : plan_.stage_of(job).run_together) {
            const auto it = params.find(name);
            group += it == params.end() ? std::string() : it->dump();
            group += '\n';
        }
        keyed.push_back({job.node, std::move(group), j});
    }
    std::stable_sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) { return std::tie(a.node, a.group) < std::tie(b.node, b.group); });
    for (std::size_t i = 0; i < ready.size(); ++i) ready[i] = keyed[i].job;
}

void Execution::run(RunSummary& summary) {
    const std::size_t n = plan_.jobs.size();
    // The views that will be rebuilt: those a running job reads, directly or
    // through other such views. Each holds its inputs' values only while it
    // is built, so an input is counted once for every running job and every
    // such view that reads it, and dropped when the last is done with it
    // (a rerun of backprojections over conversions, views of views of a
    // stored render, holds each render only while its conversions are built).
    std::vector<char> rebuilt(n, 0);
    {
        std::vector<std::uint32_t> todo;
        auto reach = [&](std::uint32_t c) {
            for (std::uint32_t i : plan_.jobs[c].inputs)
                if (!dec_[i].run && !plan_.stage_of(plan_.jobs[i]).persist && !rebuilt[i]) rebuilt[i] = 1, todo.push_back(i);
        };
        for (std::uint32_t c = 0; c < n; ++c)
            if (dec_[c].run) reach(c);
        while (!todo.empty()) {
            const std::uint32_t v = todo.back();
            todo.pop_back();
            reach(v);
        }
    }
    // Consumers that run, as compressed rows; dependency and consumer counts.
    std::vector<std::uint32_t> count(n + 1, 0);
    for (std::size_t c = 0; c < n; ++c)
        if (dec_[c].run || rebuilt[c])
            for (std::uint32_t i : plan_.jobs[c].inputs) {
                slots_[i].consumers_left.fetch_add(1);
                if (!dec_[c].run) continue;
                ++count[i];
                if (dec_[i].run) slots_[c].deps_left.fetch_add(1);
            }
    consumer_start_.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) consumer_start_[i + 1] = consumer_start_[i] + (dec_[i].run ? count[i] : 0);
    consumers_.resize(consumer_start_[n]);
    std::vector<std::uint32_t> fill(consumer_start_.begin(), consumer_start_.end() - 1);
    for (std::size_t c = 0; c < n; ++c)
        if (dec_[c].run)
            for (std::uint32_t i : plan_.jobs[c].inputs)
                if (dec_[i].run) consumers_[fill[i]++] = static_cast<std::uint32_t>(c);

    {
        std::map<const StageDef*, std::atomic<std::int64_t>*> by_stage;
        stage_left_of_node_.assign(plan_.manifest->nodes.size(), nullptr);
        for (std::size_t node = 0; node < plan_.manifest->nodes.size(); ++node) {
            const StageDef* st = plan_.manifest->nodes[node].stage;
            if (!st->release) continue;
            auto& left = by_stage[st];
            if (!left) left = stage_left_.emplace_back(std::make_unique<std::atomic<std::int64_t>>(0)).get();
            stage_left_of_node_[node] = left;
        }
        for (std::size_t j = 0; j < n; ++j)
            if (dec_[j].run && stage_left_of_node_[plan_.jobs[j].node]) stage_left_of_node_[plan_.jobs[j].node]->fetch_add(1);
    }

    tbb::task_arena arena(std::max(1, opt_.jobs));
    arena.execute([&] {
        // The ready set is taken before anything runs: once tasks start, they
        // bring counts to zero themselves, and would be spawned twice.
        std::vector<std::uint32_t> ready;
        for (std::uint32_t j = 0; j < n; ++j)
            if (dec_[j].run && slots_[j].deps_left.load() == 0) ready.push_back(j);
        group_ready(ready);
        tbb::task_group tg;
        for (std::uint32_t j : ready) tg.run([this, j, &tg] { execute(j, tg); });
        tg.wait();
    });
    // A stopped run leaves jobs of a stage unstarted: its memo is dropped all the same.
    for (std::size_t node = 0; node < stage_left_of_node_.size(); ++node)
        if (std::atomic<std::int64_t>* left = stage_left_of_node_[node]; left && left->exchange(0) > 0) release(*plan_.manifest->nodes[node].stage);
    const std::string db_error = writer_.finish();
    readers_.clear();

    summary.counts.executed = counters_.executed + repaired_;
    summary.counts.failed = counters_.failed;
    summary.counts.skipped = counters_.skipped;
    summary.counts.rebuilt = rebuilt_;
    std::int64_t to_run = 0;
    for (const auto& d : dec_) to_run += d.run ? 1 : 0;
    summary.counts.cached = static_cast<std::int64_t>(n) - to_run;
    summary.not_run = to_run - (counters_.executed + counters_.failed + counters_.skipped);
    summary.failures = failures_;
    if (!db_error.empty()) summary.failures.insert(summary.failures.begin(), "database: " + db_error);
    using db::RunStatus;
    if (!db_error.empty()) summary.status = RunStatus::Failed;
    else if (summary.not_run > 0) summary.status = stop_all_ ? RunStatus::Failed : RunStatus::Interrupted;  // fail-fast, or a stop request
    else if (summary.counts.failed > 0 || summary.counts.skipped > 0) summary.status = RunStatus::Failed;
    else summary.status = RunStatus::Complete;
}

}  // namespace

const char* reason_text(Reason r) {
    switch (r) {
        case Reason::New: return "new";
        case Reason::ParamsChanged: return "parameters changed";
        case Reason::VersionChanged: return "stage version changed";
        case Reason::InputChanged: return "input changed";
        case Reason::FailedBefore: return "earlier attempt failed";
        case Reason::Interrupted: return "earlier attempt interrupted";
        case Reason::ArtifactCorrupt: return "stored artifact missing or corrupt";
    }
    return "?";
}

std::string RunSummary::line() const {
    std::string s = "executed " + std::to_string(counts.executed) + ", cached " + std::to_string(counts.cached) + ", failed " +
                    std::to_string(counts.failed) + ", skipped " + std::to_string(counts.skipped);
    if (not_run > 0) s += ", not run " + std::to_string(not_run) + " (" + db::text(status) + ")";
    return s;
}

std::string coords_json(const Plan& plan, const Job& job) {
    // Each dimension's name as JSON, quoted once per plan (a rerun of the
    // paper sweep writes 1.2 M of these; dumping each name each time was a
    // fifth of its time).
    thread_local const Plan* quoted_for = nullptr;
    thread_local std::vector<std::string> quoted;
    if (quoted_for != &plan || quoted.size() != plan.dim_names.size()) {
        quoted.clear();
        for (const std::string& d : plan.dim_names) quoted.push_back(Json(d).dump() + ":");
        quoted_for = &plan;
    }
    std::string out = "{";
    for (const Coord& c : job.coords) {
        if (out.size() > 1) out += ',';
        out += quoted[c.dim];
        out += plan.dim_values[c.value];
    }
    return out + "}";
}

std::vector<JobDecision> decide(const Plan& plan, const db::JobIndex& known, const JobHistory& history) {
    const std::size_t n = plan.jobs.size();
    std::vector<JobDecision> d(n);
    for (std::size_t j = 0; j < n; ++j) {
        const Job& job = plan.jobs[j];
        const StageDef& st = plan.stage_of(job);
        if (const db::CachedJob* s = known.find(job.key.bytes)) {
            if (s->status == db::JobStatus::Done && (s->has_artifact || !st.persist)) continue;  // cached
            d[j].run = true;
            d[j].reason = s->status == db::JobStatus::Done ? Reason::ArtifactCorrupt : Reason::FailedBefore;
            continue;
        }
        d[j].run = true;
        const auto& previous = history.previous();
        const auto prev = previous.find(plan.node_of(job).name + '\n' + coords_json(plan, job));
        if (prev == previous.end()) continue;  // new
        if (prev->second == job.key.hex()) {
            d[j].reason = Reason::Interrupted;
            continue;
        }
        const auto ps = history.state(prev->second);
        if (!ps) continue;
        if (ps->version != st.version) d[j].reason = Reason::VersionChanged;
        else if (ps->params != plan.variant_of(job).key_text) d[j].reason = Reason::ParamsChanged;
        else d[j].reason = Reason::InputChanged;
    }
    return d;
}

JobHistory history_of(db::Store& store, std::int64_t experiment_id) {
    auto previous = std::make_shared<std::optional<std::unordered_map<std::string, std::string>>>();
    return {[&store, experiment_id, previous]() -> const std::unordered_map<std::string, std::string>& {
                if (!*previous) *previous = store.membership(experiment_id);
                return **previous;
            },
            [&store](const std::string& key) { return store.job_state(key); }};
}

std::vector<JobDecision> record_plan(const Plan& plan, db::Store& store, std::int64_t experiment_id, const RunOptions& opt, bool* changed) {
    std::ostream& log = opt.log ? *opt.log : std::cerr;

    // Result tables exist, as declared, before any row is written.
    std::set<const StageDef*> tables;
    for (const NodeSpec& node : plan.manifest->nodes)
        if (node.stage->results && tables.insert(node.stage).second)
            if (const auto rebuilt = store.ensure_result_table(node.stage->results->spec))
                log << "chromasweep: result table " << rebuilt->table << " rebuilt from " << rebuilt->jobs << " stored artifacts: " << rebuilt->change
                    << (rebuilt->unreadable.empty() ? "" : " (" + std::to_string(rebuilt->unreadable.size()) + " jobs to run again)") << '\n';
    store.ensure_overview_view();

    // The membership is read only when it is needed: to say why a job runs,
    // or when this plan's rows differ from it (their digests do).
    std::vector<JobDecision> dec = decide(plan, store.job_index(), history_of(store, experiment_id));
    if (opt.only)
        for (std::size_t j = 0; j < dec.size(); ++j)
            if (!(*opt.only)[j]) dec[j].run = false;

    // Unchanged on a plain rerun: no rewrite, and no rows held (1.2 M of
    // them are 0.3 GB) to find that out, only their digest.
    bool same = false;
    if (!opt.only) {
        std::uint64_t digest = 0;
        for (const Job& job : plan.jobs)
            digest += db::membership_row_hash(plan.node_of(job).name, coords_json(plan, job), job.key.hex(), plan.stage_of(job).name);
        const auto [stored, stored_rows] = store.membership_digest(experiment_id);
        same = stored_rows == static_cast<std::int64_t>(plan.jobs.size()) && stored == digest;
    }
    if (!same) {
        std::vector<db::MembershipRow> rows;
        rows.reserve(opt.only ? 0 : plan.jobs.size());
        for (const Job& job : plan.jobs)
            if (!opt.only || (*opt.only)[static_cast<std::size_t>(&job - plan.jobs.data())])
                rows.push_back({plan.node_of(job).name, coords_json(plan, job), job.key.hex(), plan.stage_of(job).name});
        store.replace_membership(experiment_id, rows);
    }
    if (changed) *changed = !same;
    store.set_experiment_status(experiment_id, db::RunStatus::Running);
    return dec;
}

RunSummary run_plan(const Plan& plan, db::Store& store, std::int64_t experiment_id, const RunOptions& opt) {
    std::ostream& log = opt.log ? *opt.log : std::cerr;
    const double t0 = steady_now();
    RunSummary summary;
    summary.planned = static_cast<std::int64_t>(plan.jobs.size());
    const std::vector<JobDecision> dec = record_plan(plan, store, experiment_id, opt, &summary.membership_changed);
    const std::int64_t run_id = store.begin_run(experiment_id, opt.jobs, summary.planned);

    ProgressCounters counters;
    for (const auto& x : dec) counters.to_run += x.run ? 1 : 0;
    if (counters.to_run == 0) {  // every job cached: nothing to schedule (a rerun of 1.2 M jobs saves 1 s and 0.2 GB)
        summary.counts.cached = summary.planned;
        summary.status = db::RunStatus::Complete;
    } else {
        ProgressReporter progress(counters, log, opt.progress);
        Execution exec(plan, store, dec, run_id, opt, log, counters);
        exec.run(summary);
    }
    summary.seconds = steady_now() - t0;
    store.finish_run(run_id, summary.counts, summary.status);
    store.set_experiment_status(experiment_id, summary.status);
    return summary;
}

}  // namespace chromasweep::pipeline
