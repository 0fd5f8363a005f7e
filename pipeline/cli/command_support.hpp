// What the commands that run experiments share: the common options, the
// database opened and locked as every writer does, the stop request, the
// exit codes. Defined in commands.cpp.
// Thread-safety: for the command line's own thread (the stop flag is atomic).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "db/lock.hpp"
#include "db/store.hpp"
#include "pipeline/executor.hpp"
#include "pipeline/manifest.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/report/confidence.hpp"

namespace chromasweep::cli {

// Exit codes: bad input (a manifest, a file, an option), the database in use, stopped.
constexpr int kBadInput = 2, kBusy = 3, kInterrupted = 130;

struct Common {
    std::string db;
    std::uint64_t max_jobs = pipeline::PlanOptions{}.max_jobs;
    int jobs = 2;
    bool quiet = false;
    bool fail_fast = false;
    bool wait = false;
    double commit_seconds = pipeline::RunOptions{}.batch_seconds;
    std::string progress = "auto";
    report::ConfidenceOptions confidence;
};

// SIGINT and SIGTERM set the stop request (a second one exits at once).
void install_signal_handlers();
bool stop_requested();

pipeline::PlanOptions plan_options(const Common& c);
pipeline::RunOptions run_options(const Common& c);

// The writer lock of a database file, whatever its name; nullopt (after
// saying who holds it) when it is busy and !wait.
std::optional<db::WriterLock> lock_db(const std::string& path, bool wait);
int stopped_before_start();
int exit_status(const pipeline::RunSummary& s);

// Opened to write: result tables brought in line with this build first.
db::Store open_for_writing(const std::string& path, const pipeline::StageRegistry& reg);
db::Store open_for_reading(const std::string& path, const pipeline::StageRegistry& reg);
// The experiment's rankings with their intervals, recomputed and stored.
void update_rankings(db::Store& store, const std::string& experiment, const Common& c);
// Plans (unless given its plan) and runs one experiment whose row exists,
// here; prints the outcome. The plan is freed before the rankings are made.
int run_experiment(const pipeline::Manifest& m, db::Store& store, const db::ExperimentRow& row, const Common& c,
                   std::optional<pipeline::Plan> planned = std::nullopt);
// submit MANIFEST (local): validated and planned before anything is
// written, recorded, run (or only recorded: queue).
int submit_manifest(const std::string& path, bool queue, const Common& c, const pipeline::StageRegistry& reg);
pipeline::Manifest manifest_from_row(const db::ExperimentRow& row, const pipeline::StageRegistry& reg);
// Says so and returns false when the database is missing or not a file.
bool database_exists(const std::string& path);
std::string resolve_db(const Common& c, const pipeline::Manifest* m);

}  // namespace chromasweep::cli
