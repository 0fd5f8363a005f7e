// A cluster run on disk: the contract between a submission and the tasks of
// any batch system, "task index -> shard file -> shard database", kept apart
// from the commands of one (pipeline/scaleout/slurm.hpp submits it to Slurm;
// HTCondor's `queue N` or a Kubernetes indexed job could run the same files).
//
//   DB.runs/<id>/run.json                      what was submitted: experiment, options, waves, batch job ids
//   DB.runs/<id>/inputs.sqlite                 the cached jobs the shards read (written once, then immutable)
//   DB.runs/<id>/wave-<w>/shard-<i>.json       the plan of task i of wave w (immutable)
//   DB.runs/<id>/wave-<w>/shard-<i>.sqlite     its database: published by rename once it ran through
//   DB.runs/<id>/wave-<w>/shard-<i>.partial.sqlite   what a stopped task had finished
//   DB.runs/<id>/wave-<w>/shard-<i>.log        the task's output
//   DB.runs/<id>/merged.json                   what the last merge found
//
// A shard file is self-contained: the jobs to run, each with its stage,
// version, parameters and input keys, and the jobs they read that are not in
// the shard, each with the database it is read from (inputs.sqlite or an
// earlier wave's shard). A task plans nothing and reads no manifest: it
// checks every key against what it hashes and runs.
// Thread-safety: functions of their arguments.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "db/merge.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/scaleout/shard.hpp"

namespace chromasweep::scaleout {

namespace fs = std::filesystem;

// DB.runs beside the database.
fs::path runs_dir(const std::string& db_path);
fs::path wave_dir(const fs::path& run, std::size_t wave);
fs::path shard_file(const fs::path& run, std::size_t wave, std::size_t shard);
// The shard's database once complete, or partial.
fs::path shard_database(const fs::path& run, std::size_t wave, std::size_t shard, bool partial = false);
fs::path shard_log(const fs::path& run, std::size_t wave, std::size_t shard);

// The run ids there are, ascending.
std::vector<std::int64_t> run_ids(const std::string& db_path);

// What a submission writes into its shard files besides the jobs.
struct ShardHeader {
    std::int64_t run = 0;
    std::string experiment, manifest_text, manifest_path, base_dir;
    std::string database;  // the experiment's database, absolute
    bool has_inputs = false;  // inputs.sqlite was written
};

// Writes every shard file of the plan into `run` (which exists), each
// through a temporary file and a rename. `from_inputs[j]`: job j is cached
// and its artifact is in inputs.sqlite.
void write_shard_files(const fs::path& run, const pipeline::Plan& plan, const std::vector<char>& runs, const ShardPlan& shards,
                       const ShardHeader& header);

// The cached jobs shards read that are stored (their keys, for
// inputs.sqlite).
std::vector<std::string> cached_inputs(const pipeline::Plan& plan, const std::vector<char>& runs, const ShardPlan& shards);

// A shard file read back: a plan of its jobs and the jobs they read, and
// where those are.
struct LoadedShard {
    ShardHeader header;
    std::int64_t wave = 0, shard = 0;
    std::string path;  // the shard file
    fs::path run;      // its run folder
    std::unique_ptr<pipeline::Manifest> manifest;  // its nodes (name and stage) only
    pipeline::Plan plan;
    std::vector<char> only;               // the shard's own jobs
    std::vector<std::string> databases;   // absolute
    std::vector<std::int32_t> source;     // per job: index into databases, -1: none (its own, or a view)
    std::size_t jobs = 0;                 // its own
    db::ShardRecord record() const;
};

// Throws std::runtime_error naming the file and the JSON path of what is
// wrong: not a shard file, an unknown stage, a stage of another version than
// this build's, parameters its stage rejects, a key that is not the hash of
// its stage, parameters and inputs (an edited file, or another build).
LoadedShard load_shard(const std::string& path, const pipeline::StageRegistry& registry);

// Writes `text` to a temporary name beside `to`, then renames it: whoever
// sees `to` sees all of it.
void write_atomically(const fs::path& to, const std::string& text);

// Moves `from` to `to`: renamed where both are on one filesystem, else
// copied to a temporary name beside `to`, flushed, then renamed. Whoever
// sees `to` sees all of it.
void publish_file(const fs::path& from, const fs::path& to);

}  // namespace chromasweep::scaleout
