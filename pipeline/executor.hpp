// Runs a Plan: every job whose result is not cached, in parallel under
// oneTBB, each as soon as its inputs are ready, writing finished work to the
// database in small transactions as it goes.
//
// A stage that throws fails its job, never the process: the error is
// recorded, the jobs downstream of it are skipped, independent jobs go on
// (unless fail_fast). A stop request (SIGINT, SIGTERM) lets running jobs
// finish, keeps everything finished, and leaves the rest for a later run.
#pragma once

#include <functional>
#include <optional>
#include <atomic>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "db/store.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/progress.hpp"

namespace chromasweep::pipeline {

struct RunOptions {
    int jobs = 2;                  // worker threads
    bool fail_fast = false;        // stop scheduling at the first failure
    ProgressMode progress = ProgressMode::Auto;
    std::ostream* log = nullptr;   // messages and progress; null: std::cerr
    const std::atomic<bool>* stop = nullptr;  // set asynchronously to stop cleanly
    std::size_t batch_jobs = 512;  // most finished jobs in one transaction
    double batch_seconds = 0.05;   // longest a finished job waits to be written
    std::size_t max_queued = 4096; // finished jobs waiting for the writer before workers wait
    // When the writer merges what is staged into the tables (db/staging.hpp):
    // once merge_jobs are staged, or merge_seconds after the last merge (the
    // run's start), an interval that doubles from merge_seconds to
    // merge_seconds_most; and at the end. Readers (status, query) see a run's
    // jobs as each merge commits: the first after 2 s, then at most a minute
    // behind. (A merge rewrites the pages of the tables it touches, so merges
    // every few seconds all through the paper sweep would write about what
    // writing each job did.)
    std::int64_t merge_jobs = 262144;
    double merge_seconds = 2;
    double merge_seconds_most = 60;
    // Finished jobs that may wait while the writer merges (a paper-sweep
    // merge takes up to 25 s, in which the workers finish about 100k jobs:
    // they go on; a detection's job waits with its rows packed, about 1.3 kB).
    std::size_t max_queued_merging = 131072;
    // A shard's run (pipeline/scaleout/): only the jobs `only` marks run and
    // are the experiment's members here; every other stored job is read from
    // input_databases[input_source[j]] (opened as immutable files) and is
    // never recomputed here (its own inputs are elsewhere): a missing or
    // corrupt one fails the jobs that read it. Views are rebuilt as always.
    const std::vector<char>* only = nullptr;
    std::vector<std::string> input_databases;
    const std::vector<std::int32_t>* input_source = nullptr;  // -1: the run's own database
};

struct RunSummary {
    db::RunCounts counts;
    std::int64_t planned = 0;
    std::int64_t not_run = 0;      // left pending by a stop
    db::RunStatus status = db::RunStatus::Running;  // Complete, Failed or Interrupted once run
    double seconds = 0;
    std::vector<std::string> failures;  // "node [coords]: message", the first few
    bool membership_changed = true;     // the plan's jobs were not the experiment's jobs before
    std::string line() const;      // "executed N, cached M, failed F, skipped S"
};

// Why a job that is not cached runs; also recorded in its row.
enum class Reason { New, ParamsChanged, VersionChanged, InputChanged, FailedBefore, Interrupted, ArtifactCorrupt };
const char* reason_text(Reason r);

struct JobDecision {
    bool run = false;
    Reason reason = Reason::New;
};

// What decide() may ask of the database about jobs that must run, to say
// why: the experiment's membership before this plan ("node\ncoords" ->
// key), read only if some job is not cached; and a job in full by key.
struct JobHistory {
    std::function<const std::unordered_map<std::string, std::string>&()> previous;
    std::function<std::optional<db::JobState>(const std::string& key)> state;
};

// Which jobs must run, and why, against what the database holds.
std::vector<JobDecision> decide(const Plan& plan, const db::JobIndex& known, const JobHistory& history);
// The history of a database (its experiment's membership read once, when first asked).
JobHistory history_of(db::Store& store, std::int64_t experiment_id);

// What run_plan does before it runs anything: the result tables made as
// declared, the plan recorded as the experiment's membership (with
// opt.only, only those jobs), the experiment marked running. Returns which
// jobs must run, and why.
// *changed (if given): whether the membership was rewritten (it differed).
std::vector<JobDecision> record_plan(const Plan& plan, db::Store& store, std::int64_t experiment_id, const RunOptions& opt,
                                     bool* changed = nullptr);

// Records the plan as the experiment's membership, then runs it.
RunSummary run_plan(const Plan& plan, db::Store& store, std::int64_t experiment_id, const RunOptions& opt);

// Membership text of a job's coordinates: a JSON object, keys sorted.
std::string coords_json(const Plan& plan, const Job& job);

}  // namespace chromasweep::pipeline
