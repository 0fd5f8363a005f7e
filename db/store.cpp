#include "db/store.hpp"

#include <xxhash.h>

#include <chrono>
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

std::int64_t checksum(const std::vector<std::uint8_t>& data) {
    return static_cast<std::int64_t>(XXH3_64bits(data.data(), data.size()));
}

void bind_cell(Statement& st, int i, const Cell& c) {
    if (const auto* v = std::get_if<std::int64_t>(&c)) st.bind(i, *v);
    else if (const auto* d = std::get_if<double>(&c)) {
        if (std::isnan(*d)) st.bind_null(i);  // undefined (e.g. the AP of an absent colour) is SQL NULL
        else st.bind(i, *d);
    }
    else st.bind(i, std::get<std::string>(c));
}

bool is_identifier(const std::string& s) {
    if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
    for (char c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
    return true;
}

}  // namespace

const std::vector<Migration>& schema_migrations() {
    // Forward migrations, one per version step, appended as the schema grows.
    static const std::vector<Migration> m;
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

Store::Store(const std::string& path, Mode mode, const std::vector<Migration>& migrations)
    : db_(path, [&] {
          OpenOptions o;
          o.read_only = mode == Mode::ReadOnly;
          o.create = mode == Mode::ReadWrite;
          return o;
      }()) {
    // A file that is not SQLite fails here, with SQLite's "file is not a database".
    const bool has_meta = query_int(db_, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'").value_or(0) > 0;
    const auto tables = query_int(db_, "SELECT count(*) FROM sqlite_master WHERE type='table'").value_or(0);
    if (!has_meta && tables > 0)
        throw DbError("'" + path + "' is an SQLite database but not a chromasweep one (it has tables and no chromasweep schema)", 0);
    if (mode == Mode::ReadOnly) {
        if (!has_meta) throw DbError("'" + path + "' is empty: no chromasweep schema", 0);
        const int v = schema_version();
        if (v != current_schema_version(migrations))
            throw DbError("'" + path + "' has schema version " + std::to_string(v) + "; this chromasweep reads version " +
                              std::to_string(current_schema_version(migrations)) + " (open it read-write once to migrate)",
                          0);
        return;
    }
    migrate(migrations);
    // Keys are random 128-bit hashes, so every insert lands on a random page of
    // the jobs and artifacts B-trees: a 64 MB page cache keeps them in memory
    // (measured on 100k no-op jobs: 63 us a job with the 2 MB default, 29 us with this).
    db_.exec("PRAGMA cache_size=-65536");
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
                                       const std::string& base_dir, const std::string& status) {
    const std::string now = now_iso8601();
    Statement st(db_,
                 "INSERT INTO experiments(name, manifest, manifest_path, base_dir, status, submitted_at, updated_at) "
                 "VALUES(?, ?, ?, ?, ?, ?, ?) ON CONFLICT(name) DO UPDATE SET manifest=excluded.manifest, "
                 "manifest_path=excluded.manifest_path, base_dir=excluded.base_dir, status=excluded.status, "
                 "updated_at=excluded.updated_at");
    st.bind(1, name).bind(2, manifest).bind(3, manifest_path).bind(4, base_dir).bind(5, status).bind(6, now).bind(7, now);
    st.run();
    return *experiment(name);
}

std::optional<ExperimentRow> Store::experiment(const std::string& name) {
    Statement st(db_, "SELECT id, name, manifest, manifest_path, base_dir, status, submitted_at FROM experiments WHERE name=?");
    st.bind(1, name);
    if (!st.step()) return std::nullopt;
    return ExperimentRow{st.column_int(0),  st.column_text(1), st.column_text(2), st.column_text(3),
                         st.column_text(4), st.column_text(5), st.column_text(6)};
}

std::vector<ExperimentRow> Store::experiments() {
    std::vector<ExperimentRow> out;
    Statement st(db_, "SELECT id, name, manifest, manifest_path, base_dir, status, submitted_at FROM experiments ORDER BY id");
    while (st.step())
        out.push_back({st.column_int(0), st.column_text(1), st.column_text(2), st.column_text(3), st.column_text(4),
                       st.column_text(5), st.column_text(6)});
    return out;
}

void Store::set_experiment_status(std::int64_t id, const std::string& status) {
    Statement st(db_, "UPDATE experiments SET status=?, updated_at=? WHERE id=?");
    st.bind(1, status).bind(2, now_iso8601()).bind(3, id).run();
}

std::unordered_map<std::string, std::string> Store::membership(std::int64_t experiment_id) {
    std::unordered_map<std::string, std::string> out;
    Statement st(db_, "SELECT node, coords, job_key FROM experiment_jobs WHERE experiment_id=?");
    st.bind(1, experiment_id);
    while (st.step()) out.emplace(st.column_text(0) + '\n' + st.column_text(1), st.column_text(2));
    return out;
}

void Store::replace_membership(std::int64_t experiment_id, const std::vector<MembershipRow>& rows) {
    Transaction tx(db_);
    Statement del(db_, "DELETE FROM experiment_jobs WHERE experiment_id=?");
    del.bind(1, experiment_id).run();
    Statement ins(db_, "INSERT INTO experiment_jobs(experiment_id, node, coords, job_key, stage) VALUES(?, ?, ?, ?, ?)");
    for (const MembershipRow& r : rows) {
        ins.bind(1, experiment_id).bind(2, r.node).bind(3, r.coords).bind(4, r.key).bind(5, r.stage);
        ins.run();
    }
    tx.commit();
}

std::unordered_map<std::string, JobState> Store::job_states() {
    std::unordered_map<std::string, JobState> out;
    Statement st(db_,
                 "SELECT j.key, j.status, j.stage, j.version, j.params, j.inputs, a.job_key IS NOT NULL "
                 "FROM jobs j LEFT JOIN artifacts a ON a.job_key = j.key");
    while (st.step())
        out.emplace(st.column_text(0), JobState{st.column_text(1), st.column_text(2), st.column_text(3), st.column_text(4),
                                                st.column_text(5), st.column_int(6) != 0});
    return out;
}

std::int64_t Store::begin_run(std::int64_t experiment_id, int threads, std::int64_t planned) {
    Statement st(db_, "INSERT INTO runs(experiment_id, started_at, status, threads, planned) VALUES(?, ?, 'running', ?, ?)");
    st.bind(1, experiment_id).bind(2, now_iso8601()).bind(3, std::int64_t{threads}).bind(4, planned).run();
    return db_.last_insert_rowid();
}

void Store::finish_run(std::int64_t run_id, const RunCounts& c, const std::string& status) {
    Statement st(db_,
                 "UPDATE runs SET finished_at=?, status=?, executed=?, cached=?, failed=?, skipped=?, rebuilt=? WHERE id=?");
    st.bind(1, now_iso8601()).bind(2, status).bind(3, c.executed).bind(4, c.cached).bind(5, c.failed).bind(6, c.skipped);
    st.bind(7, c.rebuilt).bind(8, run_id).run();
}

void Store::write_batch(const std::vector<FinishedJob>& batch, std::int64_t run_id) {
    if (batch.empty()) return;
    Transaction tx(db_);
    Statement job(db_,
                  "INSERT OR REPLACE INTO jobs(key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id) "
                  "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    Statement art(db_, "INSERT OR REPLACE INTO artifacts(job_key, type, size, checksum, data) VALUES(?, ?, ?, ?, ?)");
    std::unordered_map<std::string, Statement> result_inserts;
    for (const FinishedJob& f : batch) {
        job.bind(1, f.key).bind(2, f.stage).bind(3, f.version).bind(4, f.params).bind(5, f.inputs).bind(6, f.status);
        job.bind(7, f.reason);
        if (f.error.empty()) job.bind_null(8);
        else job.bind(8, f.error);
        job.bind(9, f.started_at).bind(10, f.seconds).bind(11, run_id);
        job.run();
        if (f.store_artifact) {
            art.bind(1, f.key).bind(2, f.artifact_type).bind(3, static_cast<std::int64_t>(f.artifact.size()));
            art.bind(4, checksum(f.artifact)).bind_blob(5, f.artifact);
            art.run();
        }
        if (!f.result_rows.empty()) {
            auto it = result_inserts.find(f.result_table);
            if (it == result_inserts.end()) {
                std::string sql = "INSERT INTO " + f.result_table + " VALUES(?";
                for (std::size_t i = 0; i < f.result_rows[0].size(); ++i) sql += ", ?";
                sql += ")";
                it = result_inserts.emplace(f.result_table, Statement(db_, sql)).first;
            }
            for (const auto& row : f.result_rows) {
                it->second.bind(1, f.key);
                for (std::size_t i = 0; i < row.size(); ++i) bind_cell(it->second, static_cast<int>(i) + 2, row[i]);
                it->second.run();
            }
        }
    }
    tx.commit();
}

std::optional<std::vector<std::uint8_t>> Store::read_artifact(const std::string& key) {
    Statement st(db_, "SELECT size, checksum, data, type FROM artifacts WHERE job_key=?");
    st.bind(1, key);
    if (!st.step()) return std::nullopt;
    std::vector<std::uint8_t> data = st.column_blob(2);
    if (static_cast<std::int64_t>(data.size()) != st.column_int(0) || checksum(data) != st.column_int(1))
        throw CorruptArtifact("the stored artifact of job " + key + " (" + st.column_text(3) + ", " + std::to_string(data.size()) +
                              " bytes) does not match its checksum");
    return data;
}

void Store::ensure_result_table(const std::string& name, const std::vector<std::pair<std::string, std::string>>& columns) {
    if (!is_identifier(name)) throw DbError("not a table name: '" + name + "'", 0);
    std::string sql = "CREATE TABLE IF NOT EXISTS " + name + "(job_key TEXT NOT NULL REFERENCES jobs(key) ON DELETE CASCADE";
    for (const auto& [col, type] : columns) {
        if (!is_identifier(col)) throw DbError("not a column name: '" + col + "'", 0);
        sql += ", " + col + " " + type;
    }
    sql += "); CREATE INDEX IF NOT EXISTS " + name + "_by_job ON " + name + "(job_key);";
    db_.exec(sql);
}

void Store::ensure_result_view(const std::string& table) {
    ensure_view(table + "_by_experiment",
                "SELECT e.name AS experiment, ej.node AS node, ej.coords AS coords, r.* FROM experiment_jobs ej "
                "JOIN experiments e ON e.id = ej.experiment_id JOIN " + table + " r ON r.job_key = ej.job_key");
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
