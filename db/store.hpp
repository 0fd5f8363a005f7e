// chromasweep's results database: experiments, the jobs they expand to, the
// cached artifacts, runs and the result tables behind the SQL views.
// docs/database.md describes every table; the schema is versioned and
// migrated forwards on open.
//
// Keys are 32-hex-digit TEXT, so users can join on them in `query`.
// Thread-safety: one Store per thread (it owns one connection).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <unordered_map>
#include <variant>
#include <vector>

#include "db/sqlite.hpp"

namespace chromasweep::db {

using Cell = std::variant<std::int64_t, double, std::string>;

// A forward migration from version `from` to `from + 1`, run in a transaction.
struct Migration {
    int from;
    std::string sql;
};

// The migrations this build knows; the schema's current version is the last
// `from + 1` (or 1 when there are none).
const std::vector<Migration>& schema_migrations();
int current_schema_version(const std::vector<Migration>& migrations = schema_migrations());

struct ExperimentRow {
    std::int64_t id = 0;
    std::string name, manifest, manifest_path, base_dir, status, submitted_at;
};

// What the database remembers of one job, for the cache and for the reason
// a job runs again.
struct JobState {
    std::string status;  // done | failed | skipped
    std::string stage, version, params, inputs;
    bool has_artifact = false;
};

// A finished job, as the executor hands it to the writer.
struct FinishedJob {
    std::string key, stage, version, params, inputs;  // inputs: JSON array of keys
    std::string status;                               // done | failed | skipped
    std::string reason, error;
    double started_at = 0, seconds = 0;
    std::vector<std::uint8_t> artifact;  // empty: none (a view, a failure)
    std::string artifact_type;
    bool store_artifact = false;
    std::string result_table;
    std::vector<std::vector<Cell>> result_rows;
};

struct MembershipRow {
    std::string node, coords, key, stage;
};

struct RunCounts {
    std::int64_t executed = 0, cached = 0, failed = 0, skipped = 0, rebuilt = 0;
};

class Store {
public:
    enum class Mode { ReadWrite, ReadOnly };
    // Opens (and creates, in ReadWrite) the database and brings its schema to
    // this build's version. Throws DbError naming the file on a file that is
    // not a chromasweep database or is from a newer chromasweep.
    Store(const std::string& path, Mode mode = Mode::ReadWrite,
          const std::vector<Migration>& migrations = schema_migrations());

    Database& db() { return db_; }
    const std::string& path() const { return db_.path(); }
    int schema_version();

    // Experiments.
    ExperimentRow upsert_experiment(const std::string& name, const std::string& manifest, const std::string& manifest_path,
                                    const std::string& base_dir, const std::string& status);
    std::optional<ExperimentRow> experiment(const std::string& name);
    std::vector<ExperimentRow> experiments();
    void set_experiment_status(std::int64_t id, const std::string& status);

    // The jobs an experiment currently consists of ("node\ncoords" -> key).
    std::unordered_map<std::string, std::string> membership(std::int64_t experiment_id);
    void replace_membership(std::int64_t experiment_id, const std::vector<MembershipRow>& rows);

    // Every job the database knows, by key.
    std::unordered_map<std::string, JobState> job_states();

    // Runs.
    std::int64_t begin_run(std::int64_t experiment_id, int threads, std::int64_t planned);
    void finish_run(std::int64_t run_id, const RunCounts& counts, const std::string& status);

    // One transaction for a batch of finished jobs: their rows, artifacts and result rows.
    void write_batch(const std::vector<FinishedJob>& batch, std::int64_t run_id);

    // The artifact of a job, its checksum verified. nullopt if absent;
    // throws CorruptArtifact if the stored bytes do not match their checksum.
    std::optional<std::vector<std::uint8_t>> read_artifact(const std::string& key);

    void ensure_result_table(const std::string& name, const std::vector<std::pair<std::string, std::string>>& columns);
    // (Re)creates a view over the result tables; sql is the SELECT.
    void ensure_view(const std::string& name, const std::string& select_sql);
    // <table>_by_experiment: a result table with experiment, node and coordinates.
    void ensure_result_view(const std::string& table);
    // job_overview: every job of every experiment with its status, reason and time.
    void ensure_overview_view();

    // Removes jobs (and their artifacts and result rows) that no experiment
    // references. Returns the number of jobs removed.
    std::int64_t gc();

private:
    void migrate(const std::vector<Migration>& migrations);
    Database db_;
};

struct CorruptArtifact : std::runtime_error {
    using std::runtime_error::runtime_error;
};

std::string now_iso8601();
double now_seconds();

}  // namespace chromasweep::db
