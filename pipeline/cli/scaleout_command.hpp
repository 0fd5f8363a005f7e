// The commands of a cluster run (docs/cluster.md): submit --backend slurm,
// worker --shard, merge, and what status and resume do for a cluster run.
// Thread-safety: for the command line's own thread.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "pipeline/cli/command_support.hpp"

namespace chromasweep::cli {

struct ClusterOptions {
    std::size_t shards = 0;        // --shards: the largest wave in this many (0: from shard_minutes, else 16)
    double shard_minutes = 0;      // --shard-minutes
    std::size_t max_running = 0;   // --max-running K: %K on every array
    int cpus_per_task = 1;         // --cpus-per-task
    std::string partition, time, account, scratch;
    double publish_minutes = 5;    // --publish-minutes: the tasks' partial snapshots
    std::vector<std::string> sbatch_args;
    bool wait = false;             // --wait: until the run is merged; its outcome is the exit status
    double poll_seconds = 5;       // how often --wait asks squeue (one call a run)
};

// submit MANIFEST --backend slurm: plans, records the experiment, cuts what
// is not cached into shards and submits them, waves chained by afterok and
// a merge job after the last.
int submit_cluster(const std::string& manifest_path, const ClusterOptions& o, const Common& c, const pipeline::StageRegistry& reg);

// worker --shard FILE: runs one shard into a database of its own on
// scratch, then publishes it into the run folder; while it runs, a snapshot
// every publish_minutes (0: none) as its partial database.
int run_shard(const std::string& shard_path, const std::string& scratch, double publish_minutes, const Common& c,
              const pipeline::StageRegistry& reg);

// merge --db DB (--run ID | SHARD.sqlite...): unions shards into the
// database by job key, then (finalise) brings the experiment's status, a
// run row and its rankings up to date; without, only the union (a shard
// merged while the run goes on).
int merge_command(std::optional<std::int64_t> run, const std::vector<std::string>& files, const Common& c, const pipeline::StageRegistry& reg,
                  bool finalise = true);

// merge --into OUT SHARD...: the shards (of one experiment and manifest)
// merged into a new shard database, which merges like any other: a level
// of a merge tree, run in parallel where one merge would be too slow.
int merge_into_shard(const std::string& into, const std::vector<std::string>& files, const Common& c, const pipeline::StageRegistry& reg);

// The cluster runs beside a database, shard by shard (one squeue call a run).
void print_cluster_status(const std::string& db_path, std::ostream& out);

// Whether an experiment's latest run went to a cluster (a run folder holds it).
bool last_run_was_cluster(const std::string& db_path, const std::string& experiment);

// The unfinished experiments (running, interrupted, failed) whose last run went to a cluster.
std::vector<std::string> unfinished_cluster_experiments(const std::string& db_path);

// resume for a cluster run: merges what the shards published and submits
// the jobs still missing as new shards (none while the run still has tasks
// queued or running).
int resume_cluster(const std::string& experiment, const ClusterOptions& o, const Common& c, const pipeline::StageRegistry& reg);

}  // namespace chromasweep::cli
