#include "db/store.hpp"

#include "db/result_storage.hpp"
#include "db/staging.hpp"

#include <xxhash.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <ctime>

namespace chromasweep::db {
namespace {

// Version 1: the first schema. docs/database.md describes each table.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE experiments(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  manifest TEXT NOT NULL,
  manifest_path TEXT NOT NULL,
  base_dir TEXT NOT NULL,
  status TEXT NOT NULL,
  submitted_at TEXT NOT NULL,
  updated_at TEXT NOT NULL);
CREATE TABLE runs(
  id INTEGER PRIMARY KEY,
  experiment_id INTEGER NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,
  started_at TEXT NOT NULL,
  finished_at TEXT,
  status TEXT NOT NULL,
  threads INTEGER NOT NULL,
  planned INTEGER NOT NULL,
  executed INTEGER NOT NULL DEFAULT 0,
  cached INTEGER NOT NULL DEFAULT 0,
  failed INTEGER NOT NULL DEFAULT 0,
  skipped INTEGER NOT NULL DEFAULT 0,
  rebuilt INTEGER NOT NULL DEFAULT 0);
CREATE TABLE jobs(
  key TEXT PRIMARY KEY,
  stage TEXT NOT NULL,
  version TEXT NOT NULL,
  params TEXT NOT NULL,
  inputs TEXT NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('done', 'failed', 'skipped')),
  reason TEXT NOT NULL,
  error TEXT,
  started_at REAL,
  seconds REAL,
  run_id INTEGER) WITHOUT ROWID;
CREATE TABLE artifacts(
  job_key TEXT PRIMARY KEY REFERENCES jobs(key) ON DELETE CASCADE,
  type TEXT NOT NULL,
  size INTEGER NOT NULL,
  checksum INTEGER NOT NULL,
  data BLOB NOT NULL) WITHOUT ROWID;
CREATE TABLE experiment_jobs(
  experiment_id INTEGER NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,
  node TEXT NOT NULL,
  coords TEXT NOT NULL,
  job_key TEXT NOT NULL,
  stage TEXT NOT NULL,
  PRIMARY KEY (experiment_id, node, coords)) WITHOUT ROWID;
CREATE INDEX experiment_jobs_by_key ON experiment_jobs(job_key);
)sql";

std::string checked_name(const std::string& s, const char* what) {
    if (!is_identifier(s)) throw DbError(std::string("not a ") + what + " name: '" + s + "'", 0);
    return s;
}

std::string meta_key(const ResultTableSpec& t) { return "result_table:" + t.name; }

constexpr std::pair<RunStatus, const char*> kRunWords[] = {{RunStatus::Queued, "queued"},     {RunStatus::Running, "running"},
                                                           {RunStatus::Complete, "complete"}, {RunStatus::Failed, "failed"},
                                                           {RunStatus::Interrupted, "interrupted"}};
constexpr std::pair<JobStatus, const char*> kJobWords[] = {{JobStatus::Done, "done"}, {JobStatus::Failed, "failed"}, {JobStatus::Skipped, "skipped"}};

// The columns id, name, manifest, manifest_path, base_dir, status, submitted_at.
ExperimentRow experiment_row(const Statement& st) {
    ExperimentRow r{st.column_int(0), st.column_text(1), st.column_text(2), st.column_text(3), st.column_text(4), RunStatus::Failed,
                    st.column_text(6), st.column_text(5)};
    for (const auto& [v, w] : kRunWords)
        if (r.status_text == w) r.status = v;
    return r;
}

}  // namespace

std::int64_t artifact_checksum(std::span<const std::uint8_t> data) {
    return static_cast<std::int64_t>(XXH3_64bits(data.data(), data.size()));
}

const char* text(RunStatus s) {
    for (const auto& [v, w] : kRunWords)
        if (v == s) return w;
    return "?";
}

const char* text(JobStatus s) {
    for (const auto& [v, w] : kJobWords)
        if (v == s) return w;
    return "?";
}

RunStatus run_status_from(std::string_view word) {
    for (const auto& [v, w] : kRunWords)
        if (word == w) return v;
    throw DbError("unknown experiment or run status '" + std::string(word) + "'", 0);
}

JobStatus job_status_from(std::string_view word) {
    for (const auto& [v, w] : kJobWords)
        if (word == w) return v;
    throw DbError("unknown job status '" + std::string(word) + "'", 0);
}

const std::vector<Migration>& schema_migrations() {
    // Forward migrations, one per version step, appended as the schema grows.
    static const std::vector<Migration> m{
        // 1 -> 2: every ranking with its intervals, paired differences and
        // tied-with-the-best flags (pipeline/report/confidence.hpp), written
        // after each run; a view for each analysis.
        {1, R"sql(
CREATE TABLE rankings(
  experiment_id INTEGER NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  node TEXT NOT NULL, analysis TEXT NOT NULL, measure TEXT NOT NULL, theta REAL NOT NULL, bins INTEGER NOT NULL,
  scope TEXT NOT NULL, subset TEXT NOT NULL, space TEXT NOT NULL, normalised INTEGER NOT NULL, label TEXT NOT NULL,
  value REAL, lo REAL, hi REAL, rank INTEGER NOT NULL, best TEXT NOT NULL, diff REAL, diff_lo REAL, diff_hi REAL,
  p_bootstrap REAL, p_bootstrap_holm REAL, wilcoxon REAL, p_wilcoxon REAL, p_wilcoxon_holm REAL,
  tied INTEGER NOT NULL, units INTEGER NOT NULL, unit TEXT NOT NULL, lower_is_better INTEGER NOT NULL,
  resamples INTEGER NOT NULL, seed INTEGER NOT NULL, level REAL NOT NULL,
  PRIMARY KEY (experiment_id, seq)) WITHOUT ROWID;
CREATE VIEW detectability_confidence AS
  SELECT e.name AS experiment, r.node, r.theta, r.measure, r.scope, r.subset AS colour, r.space, r.normalised, r.label, r.value, r.lo, r.hi,
         r.rank, r.best, r.diff, r.diff_lo, r.diff_hi, r.p_bootstrap, r.p_bootstrap_holm, r.wilcoxon, r.p_wilcoxon, r.p_wilcoxon_holm, r.tied,
         r.units, r.unit, r.resamples, r.seed, r.level
  FROM rankings r JOIN experiments e ON e.id = r.experiment_id WHERE r.analysis = 'detectability';
CREATE VIEW discriminability_confidence AS
  SELECT e.name AS experiment, r.node, r.bins, r.measure, r.scope, r.space, r.normalised, r.label, r.value, r.lo, r.hi,
         r.rank, r.best, r.diff, r.diff_lo, r.diff_hi, r.p_bootstrap, r.p_bootstrap_holm, r.wilcoxon, r.p_wilcoxon, r.p_wilcoxon_holm, r.tied,
         r.units, r.unit, r.resamples, r.seed, r.level
  FROM rankings r JOIN experiments e ON e.id = r.experiment_id WHERE r.analysis = 'discriminability';
CREATE VIEW search_confidence AS
  SELECT e.name AS experiment, r.node, r.subset AS target, r.space, r.normalised, r.label, r.value AS mean_time, r.lo, r.hi,
         r.rank, r.best, r.diff, r.diff_lo, r.diff_hi, r.p_bootstrap, r.p_bootstrap_holm, r.wilcoxon, r.p_wilcoxon, r.p_wilcoxon_holm, r.tied,
         r.units, r.unit, r.resamples, r.seed, r.level
  FROM rankings r JOIN experiments e ON e.id = r.experiment_id WHERE r.analysis = 'search';
)sql"},
        // 2 -> 3: the membership keyed by (experiment, node, job key,
        // coordinates), without its index by key. The table being WITHOUT
        // ROWID, that index repeated each membership's node and coordinates:
        // 185 MB of the paper sweep's database, for lookups of one job's
        // experiments, which the report does from the membership it reads
        // in key order and a rebuild does in one pass. Keyed so, a node's
        // members are read in key order (every view that averages groups by
        // node: its sums see the rows in the order they had, read through
        // the index, and no other), and a node's job is found by its key.
        // (The plan makes each (node, coordinates) once.)
        {2, R"sql(
PRAGMA legacy_alter_table=ON;
CREATE TABLE experiment_jobs_v3(
  experiment_id INTEGER NOT NULL REFERENCES experiments(id) ON DELETE CASCADE,
  node TEXT NOT NULL,
  coords TEXT NOT NULL,
  job_key TEXT NOT NULL,
  stage TEXT NOT NULL,
  PRIMARY KEY (experiment_id, node, job_key, coords)) WITHOUT ROWID;
INSERT INTO experiment_jobs_v3(experiment_id, node, coords, job_key, stage)
  SELECT experiment_id, node, coords, job_key, stage FROM experiment_jobs ORDER BY experiment_id, node, job_key, coords;
DROP TABLE experiment_jobs;
ALTER TABLE experiment_jobs_v3 RENAME TO experiment_jobs;
PRAGMA legacy_alter_table=OFF;
)sql"}};
    return m;
}

int current_schema_version(const std::vector<Migration>& migrations) {
    return migrations.empty() ? 1 : migrations.back().from + 1;
}

std::string now_iso8601() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

double now_seconds() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool is_identifier(const std::string& s) {
    if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
    for (char c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
    return true;
}

FileCheck check_database_file(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (!fs::exists(st)) return {FileKind::Missing, ""};
    if (!fs::is_regular_file(st)) return {FileKind::NotAFile, fs::is_directory(st) ? "a directory" : "not a regular file"};
    if (fs::file_size(path, ec) == 0) return {FileKind::Empty, ""};
    char header[16] = {};
    {
        std::ifstream in(path, std::ios::binary);
        in.read(header, sizeof header);
        if (in.gcount() != sizeof header || std::memcmp(header, "SQLite format 3", 16) != 0) return {FileKind::NotSqlite, ""};
    }
    // A log beside it holds part of the database: read it with it (its
    // files exist already); otherwise read the file alone, as it is.
    OpenOptions o;
    const bool live = fs::exists(path + "-wal", ec) && fs::file_size(path + "-wal", ec) > 0;
    o.read_only = live;
    o.untouched = !live;
    Database probe(path, o);
    const auto id = query_int(probe, "PRAGMA application_id").value_or(0);
    std::vector<std::string> tables;
    {
        Statement t(probe, "SELECT name FROM sqlite_master WHERE type='table' ORDER BY name");
        while (t.step()) tables.push_back(t.column_text(0));
    }
    if (id == kApplicationId) return {FileKind::Chromasweep, ""};
    std::string list;
    for (const auto& t : tables) list += (list.empty() ? "" : ", ") + t;
    if (id != 0) return {FileKind::ForeignSqlite, "application id " + std::to_string(id) + (list.empty() ? "" : ", tables " + list)};
    if (tables.empty()) return {FileKind::Empty, ""};
    // Made before chromasweep set its application id: its whole schema.
    for (const char* need : {"meta", "experiments", "runs", "jobs", "artifacts", "experiment_jobs"})
        if (std::find(tables.begin(), tables.end(), need) == tables.end()) return {FileKind::ForeignSqlite, "tables " + list};
    if (!query_int(probe, "SELECT count(*) FROM meta WHERE key = 'schema_version'").value_or(0)) return {FileKind::ForeignSqlite, "tables " + list};
    return {FileKind::Chromasweep, ""};
}

namespace {

// The database, once the file is known to be one of chromasweep's (or none yet).
Database open_checked(const std::string& path, Store::Mode mode) {
    const FileCheck f = check_database_file(path);
    switch (f.kind) {
        case FileKind::NotAFile: throw DbError("'" + path + "' is " + f.what + ", not a database file; nothing was changed", 0);
        case FileKind::NotSqlite:
            throw DbError("'" + path + "' is not a chromasweep database (not an SQLite file: file is not a database); nothing was changed", 0);
        case FileKind::ForeignSqlite:
            throw DbError("'" + path + "' is an SQLite database but not a chromasweep one (" + f.what + "); nothing was changed", 0);
        case FileKind::Missing:
        case FileKind::Empty:
            if (mode != Store::Mode::ReadWrite) throw DbError("'" + path + "' is empty: no chromasweep schema", 0);
            break;
        case FileKind::Chromasweep: break;
    }
    OpenOptions o;
    o.read_only = mode == Store::Mode::ReadOnly;
    o.untouched = mode == Store::Mode::Immutable;
    o.create = mode == Store::Mode::ReadWrite;
    return Database(path, o);
}

}  // namespace

Store::Store(const std::string& path, Mode mode, const std::vector<Migration>& migrations) : db_(open_checked(path, mode)) {
    // A file that is not SQLite fails here, with SQLite's "file is not a database".
    const bool has_meta = query_int(db_, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'").value_or(0) > 0;
    const auto tables = query_int(db_, "SELECT count(*) FROM sqlite_master WHERE type='table'").value_or(0);
    if (!has_meta && tables > 0)
        throw DbError("'" + path + "' is an SQLite database but not a chromasweep one (it has tables and no chromasweep schema)", 0);
    if (mode != Mode::ReadWrite) {
        if (!has_meta) throw DbError("'" + path + "' is empty: no chromasweep schema", 0);
        // An older schema is read as it is: each step so far only added
        // tables (readers do without what is missing: a version-1 database
        // has no rankings, which a report then computes) or changed how
        // one is keyed (version 2's membership). A newer one is not.
        const int v = schema_version();
        if (v > current_schema_version(migrations) || v < 1)
            throw DbError("'" + path + "' has schema version " + std::to_string(v) + "; this chromasweep reads versions 1 to " +
                              std::to_string(current_schema_version(migrations)) + (v > 1 ? " (it was written by a newer chromasweep)" : ""),
                          0);
        return;
    }
    migrate(migrations);
    // Keys are random 128-bit hashes, so every insert lands on a random page of
    // the jobs and artifacts B-trees: a 64 MB page cache keeps them in memory
    // (measured on 100k no-op jobs: 63 us a job with the 2 MB default, 29 us with this).
    db_.exec("PRAGMA cache_size=-65536");
    // A run killed before its last merge left its finished jobs staged: they
    // go to the tables before anything reads them (db/staging.hpp).
    if (has_staging(db_)) {
        try {
            merge_staging(db_, true);
        } catch (const DbError& e) {
            throw DbError(std::string(e.what()) + " (merging the jobs a run left staged, tables named *__staged and *__packed; nothing was changed. " +
                              "Dropping them all discards those jobs, which then run again)",
                          e.code());
        }
    }
}

int Store::schema_version() {
    Statement st(db_, "SELECT value FROM meta WHERE key='schema_version'");
    if (!st.step()) return 0;
    return std::stoi(st.column_text(0));
}

void Store::migrate(const std::vector<Migration>& migrations) {
    const int target = current_schema_version(migrations);
    Transaction tx(db_);
    const bool has_meta = query_int(db_, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'").value_or(0) > 0;
    int v = has_meta ? schema_version() : 0;
    if (v > target)
        throw DbError("'" + db_.path() + "' was written by a newer chromasweep (schema version " + std::to_string(v) +
                          "; this build knows up to " + std::to_string(target) + "); nothing was changed",
                      0);
    if (v == 0) {
        db_.exec(kSchemaV1);
        v = 1;
    }
    if (query_int(db_, "PRAGMA application_id").value_or(0) != kApplicationId)
        db_.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
    for (const Migration& m : migrations)
        if (m.from == v) {
            db_.exec(m.sql);
            ++v;
        }
    if (v != target) throw DbError("no migration path from schema version " + std::to_string(v) + " to " + std::to_string(target), 0);
    Statement st(db_, "INSERT INTO meta(key, value) VALUES('schema_version', ?) ON CONFLICT(key) DO UPDATE SET value=excluded.value");
    st.bind(1, std::to_string(v)).run();
    tx.commit();
}

ExperimentRow Store::upsert_experiment(const std::string& name, const std::string& manifest, const std::string& manifest_path,
                                       const std::string& base_dir, RunStatus status) {
    const std::string now = now_iso8601();
    Statement st(db_,
                 "INSERT INTO experiments(name, manifest, manifest_path, base_dir, status, submitted_at, updated_at) "
                 "VALUES(?, ?, ?, ?, ?, ?, ?) ON CONFLICT(name) DO UPDATE SET manifest=excluded.manifest, "
                 "manifest_path=excluded.manifest_path, base_dir=excluded.base_dir, status=excluded.status, "
                 "updated_at=excluded.updated_at");
    st.bind(1, name).bind(2, manifest).bind(3, manifest_path).bind(4, base_dir).bind(5, text(status)).bind(6, now).bind(7, now);
    st.run();
    return *experiment(name);
}

std::optional<ExperimentRow> Store::experiment(const std::string& name) {
    Statement st(db_, "SELECT id, name, manifest, manifest_path, base_dir, status, submitted_at FROM experiments WHERE name=?");
    st.bind(1, name);
    if (!st.step()) return std::nullopt;
    return experiment_row(st);
}

std::vector<ExperimentRow> Store::experiments() {
    std::vector<ExperimentRow> out;
    Statement st(db_, "SELECT id, name, manifest, manifest_path, base_dir, status, submitted_at FROM experiments ORDER BY id");
    while (st.step())
        out.push_back(experiment_row(st));
    return out;
}

void Store::set_experiment_status(std::int64_t id, RunStatus status) {
    Statement st(db_, "UPDATE experiments SET status=?, updated_at=? WHERE id=?");
    st.bind(1, text(status)).bind(2, now_iso8601()).bind(3, id).run();
}

std::unordered_map<std::string, std::string> Store::membership(std::int64_t experiment_id) {
    std::unordered_map<std::string, std::string> out;
    Statement st(db_, "SELECT node, coords, job_key FROM experiment_jobs WHERE experiment_id=?");
    st.bind(1, experiment_id);
    while (st.step()) out.emplace(st.column_text(0) + '\n' + st.column_text(1), st.column_text(2));
    return out;
}

void Store::replace_membership(std::int64_t experiment_id, const std::vector<MembershipRow>& rows) {
    {
        // (hash of node and coords, row), sorted: equal hashes side by side, then compared in full.
        std::vector<std::pair<std::uint64_t, std::size_t>> seen;
        seen.reserve(rows.size());
        for (std::size_t i = 0; i < rows.size(); ++i) {
            const std::string_view n = rows[i].node, c = rows[i].coords;
            seen.emplace_back(XXH3_64bits_withSeed(c.data(), c.size(), XXH3_64bits(n.data(), n.size())), i);
        }
        std::sort(seen.begin(), seen.end());
        for (std::size_t i = 0; i + 1 < seen.size(); ++i)
            for (std::size_t j = i + 1; j < seen.size() && seen[j].first == seen[i].first; ++j) {
                const MembershipRow &a = rows[seen[i].second], &b = rows[seen[j].second];
                if (a.node == b.node && a.coords == b.coords)
                    throw DbError("'" + db_.path() + "': the membership of experiment " + std::to_string(experiment_id) + " gives node " + a.node +
                                      " at " + a.coords + " twice (jobs " + a.key + " and " + b.key + "); nothing was changed",
                                  0);
            }
    }
    // Inserted in the table's key order (node, job key, coords; SQLite's
    // BINARY collation is a byte comparison, as string_view's): each row goes
    // at the end of the B-tree, not at a random place in it (job keys are
    // hashes). The paper sweep's 1.2 M rows: 1.5 s instead of 6 s.
    std::vector<std::uint32_t> order(rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
    std::sort(order.begin(), order.end(), [&rows](std::uint32_t a, std::uint32_t b) {
        const MembershipRow &x = rows[a], &y = rows[b];
        if (const int c = std::string_view(x.node).compare(y.node)) return c < 0;
        if (const int c = std::string_view(x.key).compare(y.key)) return c < 0;
        return std::string_view(x.coords) < std::string_view(y.coords);
    });
    Transaction tx(db_);
    Statement del(db_, "DELETE FROM experiment_jobs WHERE experiment_id=?");
    del.bind(1, experiment_id).run();
    Statement ins(db_, "INSERT INTO experiment_jobs(experiment_id, node, coords, job_key, stage) VALUES(?, ?, ?, ?, ?)");
    for (std::uint32_t i : order) {
        const MembershipRow& r = rows[i];
        ins.bind(1, experiment_id).bind(2, r.node).bind(3, r.coords).bind(4, r.key).bind(5, r.stage);
        ins.run();
    }
    tx.commit();
}

KeyBytes key_bytes(std::string_view hex) {
    // Each character's value as a hex digit, or 16 for one that is not.
    static const std::array<std::uint8_t, 256> value = [] {
        std::array<std::uint8_t, 256> v{};
        v.fill(16);
        for (int c = 0; c < 10; ++c) v['0' + c] = static_cast<std::uint8_t>(c);
        for (int c = 0; c < 6; ++c) v['a' + c] = v['A' + c] = static_cast<std::uint8_t>(10 + c);
        return v;
    }();
    KeyBytes out{};
    bool bad = hex.size() != 32;
    for (std::size_t i = 0; !bad && i < 16; ++i) {
        const std::uint8_t hi = value[static_cast<unsigned char>(hex[2 * i])], lo = value[static_cast<unsigned char>(hex[2 * i + 1])];
        bad = hi > 15 || lo > 15;
        out[i] = static_cast<std::uint8_t>(hi << 4 | lo);
    }
    if (bad) throw DbError("job key '" + std::string(hex) + "' is not 32 hex digits", 0);
    return out;
}

const CachedJob* JobIndex::find(const KeyBytes& key) const {
    const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
    return it != keys_.end() && *it == key ? &jobs_[static_cast<std::size_t>(it - keys_.begin())] : nullptr;
}

std::uint64_t membership_row_hash(std::string_view node, std::string_view coords, std::string_view key, std::string_view stage) {
    thread_local std::string buf;
    buf.clear();
    for (std::string_view part : {node, coords, key, stage}) {
        const std::uint64_t n = part.size();  // length-prefixed: ("ab", "c") is not ("a", "bc")
        buf.append(reinterpret_cast<const char*>(&n), sizeof n).append(part);
    }
    return XXH3_64bits(buf.data(), buf.size());
}

JobIndex Store::job_index() {
    JobIndex out;
    {
        Statement st(db_, "SELECT key, status FROM jobs ORDER BY key");
        while (st.step()) {
            out.keys_.push_back(key_bytes(st.column_view(0)));
            out.jobs_.push_back({job_status_from(st.column_view(1)), false});
        }
    }
    // Hex digits sort as their bytes do (lower case, as every key is written),
    // so both scans come in the index's order; checked, not assumed.
    if (!std::is_sorted(out.keys_.begin(), out.keys_.end())) {
        std::vector<std::size_t> order(out.keys_.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return out.keys_[a] < out.keys_[b]; });
        JobIndex sorted;
        for (std::size_t i : order) sorted.keys_.push_back(out.keys_[i]), sorted.jobs_.push_back(out.jobs_[i]);
        out = std::move(sorted);
    }
    Statement st(db_, "SELECT job_key FROM artifacts");
    std::size_t at = 0;
    while (st.step()) {
        const KeyBytes k = key_bytes(st.column_view(0));
        // Usually the next job on from the last one: a step, not a search.
        while (at < out.keys_.size() && out.keys_[at] < k) ++at;
        if (at < out.keys_.size() && out.keys_[at] == k) {
            out.jobs_[at].has_artifact = true;
        } else {
            const auto it = std::lower_bound(out.keys_.begin(), out.keys_.end(), k);
            at = static_cast<std::size_t>(it - out.keys_.begin());
            if (it != out.keys_.end() && *it == k) out.jobs_[at].has_artifact = true;
        }
    }
    return out;
}

std::optional<JobState> Store::job_state(const std::string& key) {
    Statement st(db_,
                 "SELECT j.status, j.stage, j.version, j.params, j.inputs, EXISTS (SELECT 1 FROM artifacts a WHERE a.job_key = j.key) "
                 "FROM jobs j WHERE j.key = ?");
    st.bind(1, key);
    if (!st.step()) return std::nullopt;
    return JobState{job_status_from(st.column_text(0)), st.column_text(1), st.column_text(2), st.column_text(3), st.column_text(4),
                    st.column_int(5) != 0};
}

std::pair<std::uint64_t, std::int64_t> Store::membership_digest(std::int64_t experiment_id) {
    Statement st(db_, "SELECT node, coords, job_key, stage FROM experiment_jobs WHERE experiment_id=?");
    st.bind(1, experiment_id);
    std::uint64_t sum = 0;
    std::int64_t n = 0;
    while (st.step()) sum += membership_row_hash(st.column_view(0), st.column_view(1), st.column_view(2), st.column_view(3)), ++n;
    return {sum, n};
}

std::int64_t Store::begin_run(std::int64_t experiment_id, int threads, std::int64_t planned) {
    Statement st(db_, "INSERT INTO runs(experiment_id, started_at, status, threads, planned) VALUES(?, ?, 'running', ?, ?)");
    st.bind(1, experiment_id).bind(2, now_iso8601()).bind(3, std::int64_t{threads}).bind(4, planned).run();
    return db_.last_insert_rowid();
}

void Store::finish_run(std::int64_t run_id, const RunCounts& c, RunStatus status) {
    Statement st(db_,
                 "UPDATE runs SET finished_at=?, status=?, executed=?, cached=?, failed=?, skipped=?, rebuilt=? WHERE id=?");
    st.bind(1, now_iso8601()).bind(2, text(status)).bind(3, c.executed).bind(4, c.cached).bind(5, c.failed).bind(6, c.skipped);
    st.bind(7, c.rebuilt).bind(8, run_id).run();
}

void Store::write_batch(const std::vector<FinishedJob>& batch, std::int64_t run_id) {
    if (batch.empty()) return;
    stage_batch(batch, run_id);
    merge_staged(true);
}

void Store::stage_batch(const std::vector<FinishedJob>& batch, std::int64_t run_id) {
    if (batch.empty()) return;
    Transaction tx(db_);
    const std::int64_t n = stage(db_, batch, run_id);
    tx.commit();
    staged_ += n;
}

void Store::merge_staged(bool drop) {
    merge_staging(db_, drop);
    staged_ = 0;
}

std::optional<std::vector<std::uint8_t>> Store::read_artifact(const std::string& key) {
    Statement st(db_, "SELECT size, checksum, data, type FROM artifacts WHERE job_key=?");
    st.bind(1, key);
    if (!st.step()) return std::nullopt;
    std::vector<std::uint8_t> data = st.column_blob(2);
    if (static_cast<std::int64_t>(data.size()) != st.column_int(0) || artifact_checksum(data) != st.column_int(1))
        throw CorruptArtifact("the stored artifact of job " + key + " (" + st.column_text(3) + ", " + std::to_string(data.size()) +
                              " bytes) does not match its checksum");
    return data;
}

std::string Store::difference(const ResultTableSpec& t, bool* layout_only) {
    std::vector<ResultColumn> have;
    {
        Statement st(db_, "SELECT name, upper(type) FROM pragma_table_info(?) ORDER BY cid");
        st.bind(1, t.name);
        while (st.step())
            if (st.column_text(0) != "job_key") have.push_back({st.column_text(0), st.column_text(1)});
    }
    if (layout_only) *layout_only = false;
    if (have.empty()) return "";  // no such table
    std::string out;
    auto note = [&](const std::string& s) { out += (out.empty() ? "" : "; ") + s; };
    auto find = [](const std::vector<ResultColumn>& v, const std::string& name) {
        return std::find_if(v.begin(), v.end(), [&](const ResultColumn& c) { return c.name == name; });
    };
    for (const auto& c : t.columns) {
        const auto it = find(have, c.name);
        if (it == have.end()) note("column '" + c.name + "' added");
        else if (it->type != c.type) note("column '" + c.name + "' is " + c.type + ", was " + it->type);
    }
    for (const auto& c : have)
        if (find(t.columns, c.name) == t.columns.end()) note("column '" + c.name + "' removed");
    if (out.empty() && have != t.columns) note("columns reordered");
    Statement v(db_, "SELECT value FROM meta WHERE key=?");
    v.bind(1, meta_key(t));
    // A table made before declarations had versions holds version 1's rows.
    const std::string recorded = v.step() ? v.column_text(0) : "1";
    if (recorded != t.version) note("version " + recorded + " -> " + t.version + " (the rows of the same artifacts change)");
    const bool contents = !out.empty();
    // How the rows are stored: keyed, or numbered (db/result_storage.hpp).
    if (const std::string layout = storage_difference(db_, t); !layout.empty()) note(layout);
    if (layout_only) *layout_only = !contents && !out.empty();
    return out;
}

void Store::record(const ResultTableSpec& t) {
    Statement st(db_, "INSERT INTO meta(key, value) VALUES(?, ?) ON CONFLICT(key) DO UPDATE SET value=excluded.value");
    st.bind(1, meta_key(t)).bind(2, t.version).run();
}

void Store::create_views(const ResultTableSpec& t) {
    // The views an earlier declaration of this table made and this one does
    // not: dropped (each view made is recorded in meta as view:<name> = its table).
    std::vector<std::string> stale;
    {
        Statement st(db_, "SELECT substr(key, 6) FROM meta WHERE key LIKE 'view:%' AND value = ?");
        st.bind(1, t.name);
        while (st.step()) stale.push_back(st.column_text(0));
    }
    Statement forget(db_, "DELETE FROM meta WHERE key = ?");
    for (const std::string& v : stale)
        if (std::none_of(t.views.begin(), t.views.end(), [&](const ViewDef& d) { return d.first == v; })) {
            db_.exec("DROP VIEW IF EXISTS " + checked_name(v, "view"));
            forget.bind(1, "view:" + v).run();
        }
    ensure_view(t.name + "_by_experiment",
                "SELECT e.name AS experiment, ej.node AS node, ej.coords AS coords, r.* FROM experiment_jobs ej "
                "JOIN experiments e ON e.id = ej.experiment_id JOIN " + t.name + " r ON r.job_key = ej.job_key");
    Statement remember(db_, "INSERT INTO meta(key, value) VALUES(?, ?) ON CONFLICT(key) DO UPDATE SET value=excluded.value");
    for (const auto& [view, select] : t.views) {
        ensure_view(view, select);
        remember.bind(1, "view:" + view).bind(2, t.name).run();
    }
}

TableSync Store::rebuild(const ResultTableSpec& t, const std::string& change, bool layout_only) {
    if (t.stage.empty()) throw std::logic_error("result table " + t.name + " has no stage to rebuild its rows from");
    TableSync out{t.name, change, layout_only, 0, 0, {}, 0};
    const std::int64_t done = [&] {
        Statement st(db_, "SELECT count(*) FROM jobs WHERE stage=? AND status='done'");
        st.bind(1, t.stage);
        st.step();
        return st.column_int(0);
    }();
    if (done > 0 && !t.rows_from_artifact && !layout_only)
        throw DbError("'" + db_.path() + "': result table '" + t.name + "' differs from this chromasweep's declaration (" + change +
                          ") and cannot be rebuilt: stage " + t.stage + " stores no artifacts to rebuild its rows from; nothing was changed",
                      0);
    {
        Statement st(db_, "SELECT count(*) FROM " + t.name + " WHERE job_key NOT IN (SELECT key FROM jobs WHERE stage=? AND status='done')");
        st.bind(1, t.stage);
        st.step();
        out.dropped = st.column_int(0);
    }
    // The old storage set aside (the views that read it keep its name, and
    // read the new one), the new one made under the table's own names.
    const std::string old = set_aside(db_, t.name);
    create_storage(db_, t);
    std::vector<std::pair<std::string, std::string>> unreadable;  // key, why
    if (layout_only) {
        // The same rows, stored another way: moved by SQL, no job's rows
        // recomputed (a stage that is a view has no artifacts to read them from).
        db_.exec("CREATE TEMP TABLE IF NOT EXISTS rebuild_keys(key TEXT PRIMARY KEY) WITHOUT ROWID; DELETE FROM temp.rebuild_keys;");
        Statement keys(db_, "INSERT INTO temp.rebuild_keys SELECT key FROM jobs WHERE stage = ? AND status = 'done'");
        keys.bind(1, t.stage).run();
        const Copied copied = copy_rows(db_, t, "main." + old, "temp.rebuild_keys");
        out.rows = copied.rows;
        out.jobs = copied.jobs;
        db_.exec("DELETE FROM temp.rebuild_keys");
    } else {
        RowWriter ins(db_, t);
        // (The new table keeps its rows in key order, whatever order they come in.)
        Statement st(db_, "SELECT j.key, a.size, a.checksum, a.data, a.job_key IS NOT NULL, a.type FROM jobs j LEFT JOIN artifacts a ON a.job_key = j.key "
                          "WHERE j.stage = ? AND j.status = 'done' ORDER BY j.key");
        st.bind(1, t.stage);
        while (st.step()) {
            const std::string key = st.column_text(0);
            if (st.column_int(4) == 0) {
                unreadable.emplace_back(key, t.stored ? "its artifact is missing" : "its stage is a view (not stored)");
                continue;
            }
            if (!t.artifact_type.empty() && st.column_text(5) != t.artifact_type) {
                unreadable.emplace_back(key, "its artifact is a " + st.column_text(5) + ", not a " + t.artifact_type);
                continue;
            }
            const std::vector<std::uint8_t> data = st.column_blob(3);
            if (static_cast<std::int64_t>(data.size()) != st.column_int(1) || artifact_checksum(data) != st.column_int(2)) {
                unreadable.emplace_back(key, "its artifact does not match its checksum");
                continue;
            }
            std::vector<Row> rows;
            try {
                rows = t.rows_from_artifact(data);
            } catch (const std::exception& e) {
                unreadable.emplace_back(key, std::string("its artifact cannot be read: ") + e.what());
                continue;
            }
            ins.write(key, rows);
            ++out.jobs;
            out.rows += static_cast<std::int64_t>(rows.size());
        }
    }
    Statement fail(db_, "UPDATE jobs SET status='failed', error=? WHERE key=?");
    db_.exec("CREATE TEMP TABLE IF NOT EXISTS rebuild_failed(key TEXT PRIMARY KEY) WITHOUT ROWID; DELETE FROM temp.rebuild_failed;");
    Statement failed(db_, "INSERT OR IGNORE INTO temp.rebuild_failed VALUES(?)");
    for (const auto& [key, why] : unreadable) {
        fail.bind(1, "result table " + t.name + " was rebuilt and " + why + "; the job runs again").bind(2, key).run();
        failed.bind(1, key).run();
        out.unreadable.push_back(key + ": " + why);
    }
    // A complete experiment with such a job is no longer complete: resume
    // runs it (one pass over the membership, which has no index by key).
    if (!unreadable.empty()) {
        Statement reopen(db_, "UPDATE experiments SET status='interrupted', updated_at=? WHERE status='complete' AND id IN "
                              "(SELECT experiment_id FROM experiment_jobs WHERE job_key IN (SELECT key FROM temp.rebuild_failed))");
        reopen.bind(1, now_iso8601()).run();
    }
    db_.exec("DELETE FROM temp.rebuild_failed");
    drop_storage(db_, old);
    create_views(t);
    record(t);
    return out;
}

void Store::check_views() {
    std::vector<std::string> views;
    {
        Statement st(db_, "SELECT name FROM sqlite_master WHERE type='view' ORDER BY name");
        while (st.step()) views.push_back(st.column_text(0));
    }
    for (const std::string& v : views) {
        try {
            Statement st(db_, "SELECT * FROM \"" + v + "\" LIMIT 0");
        } catch (const DbError& e) {
            throw DbError("'" + db_.path() + "': rebuilding the result tables would leave view '" + v + "' broken (" + e.what() +
                              "); nothing was changed",
                          e.code());
        }
    }
}

std::optional<TableSync> Store::ensure_result_table(const ResultTableSpec& t) {
    checked_name(t.name, "table");
    std::optional<TableSync> out;
    Transaction tx(db_);
    bool layout_only = false;
    if (const std::string change = difference(t, &layout_only); !change.empty()) {
        out = rebuild(t, change, layout_only);
        check_views();
    } else {
        if (stored_as(db_, "main", t.name) == Storage::None) create_storage(db_, t);
        create_views(t);
        record(t);
    }
    tx.commit();
    return out;
}

std::vector<TableSync> Store::sync_result_tables(const std::vector<const ResultTableSpec*>& tables) {
    std::vector<TableSync> out;
    Transaction tx(db_);
    for (const ResultTableSpec* t : tables) {
        checked_name(t->name, "table");
        bool layout_only = false;
        if (const std::string change = difference(*t, &layout_only); !change.empty()) {
            out.push_back(rebuild(*t, change, layout_only));
        }
    }
    if (!out.empty()) check_views();
    tx.commit();
    return out;
}

void Store::check_result_tables(const std::vector<const ResultTableSpec*>& tables) {
    for (const ResultTableSpec* t : tables) {
        checked_name(t->name, "table");
        bool layout_only = false;
        const std::string change = difference(*t, &layout_only);
        // Rows stored another way hold the same values: readable as they are.
        if (!change.empty() && !layout_only)
            throw DbError("'" + db_.path() + "': result table '" + t->name + "' differs from this chromasweep's declaration (" + change +
                              "); `chromasweep migrate --db " + db_.path() + "` rebuilds it from the stored artifacts without recomputing any job",
                          0);
    }
}

void Store::ensure_overview_view() {
    ensure_view("job_overview",
                "SELECT e.name AS experiment, ej.node AS node, ej.stage AS stage, ej.coords AS coords, ej.job_key AS job_key, "
                "coalesce(j.status, 'pending') AS status, j.reason AS reason, j.error AS error, j.seconds AS seconds "
                "FROM experiment_jobs ej JOIN experiments e ON e.id = ej.experiment_id LEFT JOIN jobs j ON j.key = ej.job_key");
}

void Store::ensure_view(const std::string& name, const std::string& select_sql) {
    if (!is_identifier(name)) throw DbError("not a view name: '" + name + "'", 0);
    db_.exec("DROP VIEW IF EXISTS " + name + "; CREATE VIEW " + name + " AS " + select_sql + ";");
}

std::int64_t Store::gc() {
    Transaction tx(db_);
    db_.exec("DELETE FROM jobs WHERE key NOT IN (SELECT job_key FROM experiment_jobs)");
    const std::int64_t n = db_.changes();
    tx.commit();
    return n;
}

}  // namespace chromasweep::db
