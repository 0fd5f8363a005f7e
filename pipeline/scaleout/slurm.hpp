// The Slurm backend of a cluster run: the batch scripts of its waves and
// of its merge, submitted as job arrays chained by dependencies, and the
// queue read back. Only user commands: sbatch, squeue, scancel, scontrol
// show config; never sacct (many sites do not run it), never a call per job.
// Thread-safety: functions of their arguments.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace chromasweep::scaleout::slurm {

namespace fs = std::filesystem;

// Whether sbatch is in PATH.
bool available();

// The limits that bound a submission, from `scontrol show config`.
struct Config {
    std::size_t max_array_size = 1001;  // an array's indices are 0..max_array_size-1
    std::size_t max_job_count = 10000;
};
// Throws std::runtime_error with scontrol's own message when the controller
// cannot be reached.
Config read_config();
// The values of `scontrol show config` text (parsed; for the tests).
Config parse_config(const std::string& text);

struct Options {
    std::string partition, time, account;
    int cpus_per_task = 1;
    std::size_t max_running = 0;  // %K on the array: at most K tasks at once; 0: no limit
    std::vector<std::string> sbatch_args;  // given as they are, one #SBATCH line each
    std::string chromasweep;      // the binary the tasks run (absolute)
    std::string scratch;          // --scratch for the tasks ("": $TMPDIR, else /tmp)
    double publish_minutes = 5;   // --publish-minutes for the tasks
};

// wave-W/submit.sh: an array of `shards` tasks, task i running
// wave-W/shard-i.json. Readable and editable: what is submitted is this file.
fs::path write_wave_script(const fs::path& run, std::size_t wave, std::size_t shards, const std::string& job_name, const Options& o);
// merge.sh: merges the run's published shards into the database.
fs::path write_merge_script(const fs::path& run, const std::string& database, std::int64_t run_id, const std::string& job_name,
                            const Options& o);

// sbatch --parsable [--dependency=D --kill-on-invalid-dep=yes] SCRIPT:
// the job id. Throws std::runtime_error with sbatch's message.
std::string submit(const fs::path& script, const std::string& dependency);

// One squeue call for every job of the given names: (array job id, task
// index or -1) -> state code (PD, R, CG, ...). Tasks of a pending array are
// listed one by one. Throws std::runtime_error with squeue's message.
struct Task {
    std::string job_id;   // the array's id
    long index = -1;      // the task's index; -1 for a job that is not an array
    std::string name, state, reason;
};
std::vector<Task> queue(const std::vector<std::string>& job_names);
// The same from squeue's output (for the tests).
std::vector<Task> parse_queue(const std::string& text);

// scancel of the given job ids.
void cancel(const std::vector<std::string>& job_ids);

}  // namespace chromasweep::scaleout::slurm
