// chromasweep's results database: experiments, the jobs they expand to, the
// cached artifacts, runs and the result tables behind the SQL views.
// docs/database.md describes every table; the schema is versioned and
// migrated forwards on open.
//
// Keys are 32-hex-digit TEXT, so users can join on them in `query`.
// Thread-safety: one Store per thread (it owns one connection).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <variant>
#include <vector>

#include "db/cell.hpp"
#include "db/packed_rows.hpp"
#include "db/sqlite.hpp"

namespace chromasweep::db {

// Where an experiment or a run stands; stored as the words text() gives.
// Runs are never Queued.
enum class RunStatus { Queued, Running, Complete, Failed, Interrupted };
// How a job ended.
enum class JobStatus { Done, Failed, Skipped };
const char* text(RunStatus s);
const char* text(JobStatus s);
// Throws DbError naming the word for one that is none of them.
RunStatus run_status_from(std::string_view word);
JobStatus job_status_from(std::string_view word);

// A column of a result table, after its job_key.
struct ResultColumn {
    std::string name;
    std::string type;  // INTEGER | REAL | TEXT
    bool operator==(const ResultColumn&) const = default;
};

// A view: its name and its SELECT.
using ViewDef = std::pair<std::string, std::string>;

// A result table as its stage declares it. Its rows are a function of the
// job's stored artifact, which is the source of truth: when the declaration
// changes (a column added, removed, renamed, retyped, reordered, or the
// version bumped because the same artifact now gives other rows), the table
// is rebuilt from the artifacts without recomputing any job.
struct ResultTableSpec {
    std::string name;                  // the table
    std::string stage;                 // the stage whose jobs write it
    std::string version = "1";         // bump when the rows of an unchanged artifact change
    std::string artifact_type;         // the DataType name of the stage's stored results
    // false: the stage is a view. Its jobs are never stored; a rebuild reads
    // the artifacts earlier versions stored, and computes the others again.
    bool stored = true;
    std::vector<ResultColumn> columns;
    // The columns that tell a job's rows apart (none: one row a job). The
    // table is keyed by (job_key, key...) and stored in that order (a
    // numbered one by (job number, key...), the same order), so every
    // scan, and every average a view takes, sees its rows in one order
    // whatever order the jobs finished in.
    std::vector<std::string> key;
    // Columns whose value is the same in every row of a job (the space and
    // bins of a detection's twelve colours): held once a job, the rows
    // numbered (db/result_storage.hpp); the table a view with the same
    // columns. Empty: one keyed table.
    std::vector<std::string> per_job;
    // Created with the table, in order (each may read the ones before), over
    // <name>_by_experiment: the table with experiment, node and coordinates.
    std::vector<ViewDef> views;
    // One job's rows from its artifact; empty for a stage that stores none
    // (its table cannot be rebuilt).
    std::function<std::vector<Row>(std::span<const std::uint8_t>)> rows_from_artifact;
};

// What opening a database found of one result table, and what it did.
struct TableSync {
    std::string table;
    std::string change;            // "column 'x' added; ..."
    bool layout_only = false;      // only how the rows are stored changed (readers may read it as it is)
    std::int64_t jobs = 0, rows = 0;  // rebuilt from their artifacts
    // Jobs whose artifact is missing, corrupt or unreadable: marked failed,
    // so the next run recomputes them (and writes their rows); a complete
    // experiment with such a job becomes interrupted, so `resume` runs it.
    std::vector<std::string> unreadable;
    // Rows the old table held for jobs that are not done (or not of its
    // stage): not rebuilt.
    std::int64_t dropped = 0;
};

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
    std::string name, manifest, manifest_path, base_dir;
    RunStatus status = RunStatus::Queued;  // Failed for a word no version writes
    std::string submitted_at;
    std::string status_text;                // the word as stored
};

// What the database remembers of one job, for the cache and for the reason
// a job runs again.
struct JobState {
    JobStatus status = JobStatus::Done;
    std::string stage, version, params, inputs;
    bool has_artifact = false;
};

// A finished job, as the executor hands it to the writer.
struct FinishedJob {
    std::string key, stage, version, params, inputs;  // inputs: JSON array of keys
    JobStatus status = JobStatus::Done;
    std::string reason, error;
    double started_at = 0, seconds = 0;
    std::vector<std::uint8_t> artifact;  // empty: none (a view, a failure)
    std::string artifact_type;
    bool store_artifact = false;
    const ResultTableSpec* result_table = nullptr;  // where the result rows go (its columns, in order)
    std::vector<Row> result_rows;
    // Or the same rows packed (the executor's queue holds them so); a job
    // has one or the other.
    PackedRows packed_rows;
};

// The checksum stored with an artifact (XXH3, 64 bits, as SQLite's signed integer).
std::int64_t artifact_checksum(std::span<const std::uint8_t> data);

struct MembershipRow {
    std::string node, coords, key, stage;
};

// A job key's 16 bytes (its 32 hex digits read).
using KeyBytes = std::array<std::uint8_t, 16>;
// Throws DbError for text that is not 32 hex digits.
KeyBytes key_bytes(std::string_view hex);

// What the cache decision needs of every job: how it ended and whether its
// artifact is stored; sorted by key, found by binary search.
struct CachedJob {
    JobStatus status = JobStatus::Done;
    bool has_artifact = false;
};
class JobIndex {
public:
    const CachedJob* find(const KeyBytes& key) const;
    std::size_t size() const { return keys_.size(); }

private:
    friend class Store;
    std::vector<KeyBytes> keys_;
    std::vector<CachedJob> jobs_;
};

// One membership row's share of an experiment's membership digest: the sum
// of its rows' hashes, so the digest needs no order and no table in memory.
std::uint64_t membership_row_hash(std::string_view node, std::string_view coords, std::string_view key, std::string_view stage);

struct RunCounts {
    std::int64_t executed = 0, cached = 0, failed = 0, skipped = 0, rebuilt = 0;
};

// SQLite's application_id of a chromasweep database ("CSWP"), set when it is
// made (and on the first read-write open of one made before it was).
inline constexpr std::int32_t kApplicationId = 0x43535750;

// What a file holds, decided by reading it and touching nothing (no journal
// mode switched, no change counter bumped, no file made beside it).
enum class FileKind { Missing, Empty, Chromasweep, ForeignSqlite, NotSqlite, NotAFile };
struct FileCheck {
    FileKind kind = FileKind::Missing;
    std::string what;  // for the message: "a directory", "tables photos, tags", ...
};
FileCheck check_database_file(const std::string& path);

// Whether a name may stand in SQL unquoted as a table or column of ours
// (letters, digits, '_', not starting with a digit).
bool is_identifier(const std::string& s);

class Store {
public:
    // Immutable: a file no one changes any more (a published shard): read
    // without locks and nothing made beside it (safe on a network filesystem).
    enum class Mode { ReadWrite, ReadOnly, Immutable };
    // Opens (and creates, in ReadWrite) the database and brings its schema to
    // this build's version. First decides, reading the file and touching
    // nothing, whether it is a chromasweep database: throws DbError naming
    // the file, and changing nothing, for one that is not (a directory, a
    // device, another program's file, an SQLite database of other tables) or
    // is from a newer chromasweep.
    Store(const std::string& path, Mode mode = Mode::ReadWrite,
          const std::vector<Migration>& migrations = schema_migrations());

    Database& db() { return db_; }
    const std::string& path() const { return db_.path(); }
    int schema_version();

    // Experiments.
    ExperimentRow upsert_experiment(const std::string& name, const std::string& manifest, const std::string& manifest_path,
                                    const std::string& base_dir, RunStatus status);
    std::optional<ExperimentRow> experiment(const std::string& name);
    std::vector<ExperimentRow> experiments();
    void set_experiment_status(std::int64_t id, RunStatus status);

    // The jobs an experiment currently consists of ("node\ncoords" -> key).
    std::unordered_map<std::string, std::string> membership(std::int64_t experiment_id);
    // Each (node, coords) once (DbError naming the first given twice, and
    // nothing changed): the table is keyed by (experiment, node, job key,
    // coords), which does not hold it by itself.
    void replace_membership(std::int64_t experiment_id, const std::vector<MembershipRow>& rows);

    // Every job the database knows, with what the cache decision needs of
    // it, by key: two scans in key order,
    // merged (the paper sweep's 1.2 M jobs: 0.7 s, where looking up each
    // job's artifact took 4.2 s and holding every job's strings 3 s more).
    JobIndex job_index();
    // One job in full; nullopt if the database does not know it.
    std::optional<JobState> job_state(const std::string& key);
    // The sum of membership_row_hash over an experiment's rows, and how many there are.
    std::pair<std::uint64_t, std::int64_t> membership_digest(std::int64_t experiment_id);

    // Runs.
    std::int64_t begin_run(std::int64_t experiment_id, int threads, std::int64_t planned);
    void finish_run(std::int64_t run_id, const RunCounts& counts, RunStatus status);

    // A batch of finished jobs, their rows, artifacts and result rows, in the
    // tables: staged and merged at once (what a run does over many batches).
    void write_batch(const std::vector<FinishedJob>& batch, std::int64_t run_id);
    // A run's write path (db/staging.hpp): one transaction appending the
    // batch to the staging tables; merge_staged() moves what is staged into
    // the tables (drop: and drops the staging tables, at a run's end).
    void stage_batch(const std::vector<FinishedJob>& batch, std::int64_t run_id);
    void merge_staged(bool drop);
    // Jobs this connection staged since its last merge.
    std::int64_t staged_jobs() const { return staged_; }

    // The artifact of a job, its checksum verified. nullopt if absent;
    // throws CorruptArtifact if the stored bytes do not match their checksum.
    std::optional<std::vector<std::uint8_t>> read_artifact(const std::string& key);

    // Creates the table if it is missing, rebuilds it (as sync_result_tables
    // does) if it differs from its declaration, and (re)creates its views.
    // Returns what a rebuild found and did, if there was one.
    std::optional<TableSync> ensure_result_table(const ResultTableSpec& table);
    // Brings every result table the database has in line with its
    // declaration, rebuilding from the stored artifacts those that differ,
    // all in one transaction. A table no declaration names is left alone.
    // Returns what was found different. Throws DbError (and changes
    // nothing) for a table that differs and cannot be rebuilt, naming the
    // table and the change, and for a view the rebuild would leave broken,
    // naming the view.
    std::vector<TableSync> sync_result_tables(const std::vector<const ResultTableSpec*>& tables);
    // For read-only use: throws DbError naming the table and the change if a
    // table differs from its declaration (sync_result_tables would rebuild it).
    void check_result_tables(const std::vector<const ResultTableSpec*>& tables);
    // (Re)creates a view over the result tables; sql is the SELECT.
    void ensure_view(const std::string& name, const std::string& select_sql);
    // job_overview: every job of every experiment with its status, reason and time.
    void ensure_overview_view();

    // Removes jobs (and their artifacts and result rows) that no experiment
    // references. Returns the number of jobs removed.
    std::int64_t gc();

private:
    void migrate(const std::vector<Migration>& migrations);
    // How the table in the database differs from its declaration: "" if it
    // does not (or does not exist). *layout_only: what differs is only how
    // the rows are stored (their key), not what they hold.
    std::string difference(const ResultTableSpec& table, bool* layout_only = nullptr);
    // Inside the caller's transaction.
    // A change of layout alone moves the rows by SQL (the stage may store no
    // artifacts to rebuild them from); any other reads the artifacts.
    TableSync rebuild(const ResultTableSpec& table, const std::string& change, bool layout_only);
    void check_views();
    void create_views(const ResultTableSpec& table);
    void record(const ResultTableSpec& table);
    Database db_;
    std::int64_t staged_ = 0;
};

struct CorruptArtifact : std::runtime_error {
    using std::runtime_error::runtime_error;
};

std::string now_iso8601();
double now_seconds();

}  // namespace chromasweep::db
