#include "db/merge.hpp"

#include "db/result_storage.hpp"

#include <sqlite3.h>
#include <xxhash.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <unordered_map>
#include <unordered_set>

namespace chromasweep::db {
namespace {

namespace fs = std::filesystem;

std::optional<std::string> meta(Database& d, const std::string& key) {
    Statement st(d, "SELECT value FROM meta WHERE key=?");
    st.bind(1, key);
    if (!st.step()) return std::nullopt;
    return st.column_text(0);
}

// A result table's columns as "name type; ...", to compare two databases'
// tables (rows are copied by column name, into the target's own layout).
std::string layout(Database& d, const std::string& schema, const std::string& table) {
    Statement st(d, "SELECT name, upper(type) FROM " + schema + ".pragma_table_info(?) ORDER BY cid");
    st.bind(1, table);
    std::string out;
    while (st.step()) out += st.column_text(0) + " " + st.column_text(1) + "; ";
    return out;
}

// The result tables a database records having made from their declarations.
std::vector<std::string> result_tables(Database& d) {
    std::vector<std::string> out;
    Statement st(d, "SELECT substr(key, 14) FROM meta WHERE substr(key, 1, 13) = 'result_table:' ORDER BY key");
    while (st.step()) out.push_back(st.column_text(0));
    return out;
}


void bind_value(Statement& to, int i, const Statement& from, int c) {
    switch (from.column_type(c)) {
        case ColumnType::Integer: to.bind(i, from.column_int(c)); break;
        case ColumnType::Float: to.bind(i, from.column_double(c)); break;
        case ColumnType::Text: to.bind(i, from.column_view(c)); break;
        case ColumnType::Blob: to.bind_blob(i, from.column_blob(c)); break;
        case ColumnType::Null: to.bind_null(i); break;
    }
}

// chromasweep_checksum(blob): the checksum artifacts carry (XXH3-64 as a signed integer).
void checksum_function(sqlite3_context* ctx, int, sqlite3_value** argv) {
    const void* data = sqlite3_value_blob(argv[0]);
    const int n = sqlite3_value_bytes(argv[0]);
    sqlite3_result_int64(ctx, static_cast<sqlite3_int64>(XXH3_64bits(data, static_cast<std::size_t>(n))));
}

void register_checksum_function(Database& d) {
    d.check(sqlite3_create_function_v2(d.handle(), "chromasweep_checksum", 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr, checksum_function, nullptr,
                                       nullptr, nullptr),
            "chromasweep_checksum");
}

struct Refused : DbError {
    Refused(const std::string& file, const std::string& why) : DbError("shard '" + file + "' " + why + "; nothing was merged", 0) {}
};

}  // namespace

std::string manifest_digest(const std::string& text) {
    const XXH128_hash_t h = XXH3_128bits(text.data(), text.size());
    char hex[33];
    std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(h.high64), static_cast<unsigned long long>(h.low64));
    return hex;
}

void write_shard_record(Database& d, const ShardRecord& r) {
    Statement st(d, "INSERT INTO meta(key, value) VALUES(?, ?) ON CONFLICT(key) DO UPDATE SET value=excluded.value");
    const std::pair<const char*, std::string> rows[] = {
        {"shard_experiment", r.experiment}, {"shard_manifest", r.manifest_digest}, {"shard_run", std::to_string(r.run)},
        {"shard_wave", std::to_string(r.wave)}, {"shard_index", std::to_string(r.shard)}, {"shard_jobs", std::to_string(r.jobs)}};
    for (const auto& [k, v] : rows) {
        st.bind(1, k).bind(2, v).run();
        st.reset();
    }
}

std::optional<ShardRecord> read_shard_record(Database& d) {
    const auto experiment = meta(d, "shard_experiment");
    if (!experiment) return std::nullopt;
    ShardRecord r;
    r.experiment = *experiment;
    r.manifest_digest = meta(d, "shard_manifest").value_or("");
    try {
        r.run = std::stoll(meta(d, "shard_run").value_or("0"));
        r.wave = std::stoll(meta(d, "shard_wave").value_or("0"));
        r.shard = std::stoll(meta(d, "shard_index").value_or("0"));
        r.jobs = std::stoll(meta(d, "shard_jobs").value_or("0"));
    } catch (const std::exception&) {
        throw DbError("'" + d.path() + "': its shard record is not numbers", 0);
    }
    return r;
}

MergeOutcome merge_shard(Store& into, const std::string& path, const std::string& experiment, const std::string& digest) {
    const FileCheck f = check_database_file(path);
    switch (f.kind) {
        case FileKind::Missing: throw Refused(path, "does not exist");
        case FileKind::NotAFile: throw Refused(path, "is " + f.what + ", not a database file");
        case FileKind::Empty: throw Refused(path, "is empty");
        case FileKind::NotSqlite: throw Refused(path, "is not an SQLite file");
        case FileKind::ForeignSqlite: throw Refused(path, "is an SQLite database but not a chromasweep one (" + f.what + ")");
        case FileKind::Chromasweep: break;
    }
    std::unique_ptr<Store> shard;
    try {
        shard = std::make_unique<Store>(path, Store::Mode::Immutable);
    } catch (const DbError& e) {
        throw Refused(path, std::string("cannot be read: ") + e.what());
    }
    MergeOutcome out;
    if (shard->schema_version() != into.schema_version())
        throw Refused(path, "has schema version " + std::to_string(shard->schema_version()) + " and '" + into.path() + "' has " +
                                std::to_string(into.schema_version()) + " (it was written by " +
                                (shard->schema_version() > into.schema_version() ? "a newer" : "an older") + " chromasweep)");
    const auto rec = read_shard_record(shard->db());
    if (!rec) throw Refused(path, "records no shard (it is not a cluster run's shard database)");
    out.shard = *rec;
    if (rec->experiment != experiment) throw Refused(path, "is a shard of experiment '" + rec->experiment + "', not of '" + experiment + "'");
    if (rec->manifest_digest != digest)
        throw Refused(path, "was planned from another manifest of experiment '" + experiment + "' than the one '" + into.path() +
                                "' holds (manifest digest " + rec->manifest_digest + ", not " + digest + ")");
    // The result tables: the target's own (made from this build's
    // declarations), never a name the shard alone gives (it could name any
    // table). A result table the shard has and the target has not is refused.
    std::vector<std::pair<std::string, std::string>> tables;
    const std::vector<std::string> ours_list = result_tables(into.db());
    for (const std::string& t : result_tables(shard->db()))
        if (std::find(ours_list.begin(), ours_list.end(), t) == ours_list.end() && !layout(shard->db(), "main", t).empty())
            throw Refused(path, "has result table '" + t + "', which '" + into.path() + "' has not");
    for (const std::string& t : ours_list) {
        if (!is_identifier(t)) continue;
        const std::string theirs = layout(shard->db(), "main", t);
        if (theirs.empty()) continue;
        const std::string ours = layout(into.db(), "main", t);
        if (ours.empty()) continue;
        if (ours != theirs) throw Refused(path, "has result table " + t + " with other columns than '" + into.path() + "' (" + theirs + "against " + ours + ")");
        tables.emplace_back(t, ours);
    }

    // SQLite copies the rows itself (INSERT ... SELECT from the shard
    // attached as an immutable file): no row goes through C++. Measured on
    // the paper-synthetic shards in docs/benchmarks.md.
    Database& to = into.db();
    register_checksum_function(to);
    {
        std::string uri;
        for (char ch : immutable_uri(fs::absolute(path).string())) uri += ch == '\'' ? std::string("''") : std::string(1, ch);
        to.exec("ATTACH DATABASE '" + uri + "' AS shard");
    }
    struct Detach {
        Database& d;
        ~Detach() {
            try {
                d.exec("DETACH DATABASE shard");
            } catch (...) {
            }
        }
    } detach{to};
    {
        Transaction tx(to);
        to.exec("CREATE TEMP TABLE IF NOT EXISTS merge_take(key TEXT PRIMARY KEY) WITHOUT ROWID; DELETE FROM temp.merge_take;");
        // Taken: done in the shard, and not done here (or done without the
        // artifact the shard brings).
        to.exec(R"(INSERT INTO temp.merge_take SELECT s.key FROM shard.jobs s LEFT JOIN main.jobs m ON m.key = s.key
                   WHERE s.status = 'done' AND (m.key IS NULL OR m.status <> 'done' OR
                     (NOT EXISTS (SELECT 1 FROM main.artifacts a WHERE a.job_key = s.key) AND
                      EXISTS (SELECT 1 FROM shard.artifacts b WHERE b.job_key = s.key))))");
        out.taken = query_int(to, "SELECT count(*) FROM temp.merge_take").value_or(0);
        out.present = query_int(to, "SELECT count(*) FROM shard.jobs WHERE status = 'done'").value_or(0) - out.taken;
        {
            Statement bad(to, R"(SELECT a.job_key FROM shard.artifacts a JOIN temp.merge_take t ON t.key = a.job_key
                                 WHERE a.size <> length(a.data) OR a.checksum <> chromasweep_checksum(a.data) LIMIT 1)");
            if (bad.step()) throw Refused(path, "holds an artifact of job " + bad.column_text(0) + " that does not match its checksum");
        }
        const char* cols = "key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id";
        const char* from = "key, stage, version, params, inputs, status, reason, error, started_at, seconds, NULL";
        // Failures of jobs this database knows nothing of.
        to.exec(std::string("INSERT INTO main.jobs(") + cols + ") SELECT " + from +
                " FROM shard.jobs s WHERE s.status <> 'done' AND NOT EXISTS (SELECT 1 FROM main.jobs m WHERE m.key = s.key)");
        out.failed = to.changes();
        to.exec(std::string("INSERT OR REPLACE INTO main.jobs(") + cols + ") SELECT " + from +
                " FROM shard.jobs WHERE key IN (SELECT key FROM temp.merge_take)");
        to.exec(R"(DELETE FROM main.artifacts WHERE job_key IN (SELECT key FROM temp.merge_take);
                   INSERT INTO main.artifacts(job_key, type, size, checksum, data)
                     SELECT job_key, type, size, checksum, data FROM shard.artifacts WHERE job_key IN (SELECT key FROM temp.merge_take))");
        // Result rows of the jobs taken: any held here for them (of an
        // attempt that did not finish) replaced. Same columns (checked
        // above), copied by name into this database's layout (a numbered
        // table's jobs take this database's numbers).
        for (const auto& [t, columns] : tables) {
            const ResultTableSpec spec = stored_spec(to, "main", t);
            delete_rows(to, spec, "temp.merge_take");
            out.rows += copy_rows(to, spec, "shard." + t, "temp.merge_take").rows;
        }
        to.exec("DELETE FROM temp.merge_take");
        tx.commit();
    }
    return out;
}

std::vector<std::string> copy_jobs(Store& into, const std::string& from, const std::vector<std::string>& keys) {
    Store src(from, Store::Mode::ReadOnly);
    Database& to = into.db();
    Transaction tx(to);
    Statement read(src.db(),
                   "SELECT j.key, j.stage, j.version, j.params, j.inputs, j.status, j.reason, j.error, j.started_at, j.seconds, "
                   "a.type, a.size, a.checksum, a.data FROM jobs j JOIN artifacts a ON a.job_key = j.key WHERE j.key = ? AND j.status = 'done'");
    Statement put(to,
                  "INSERT OR REPLACE INTO jobs(key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id) "
                  "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, NULL)");
    Statement put_artifact(to, "INSERT OR REPLACE INTO artifacts(job_key, type, size, checksum, data) VALUES(?, ?, ?, ?, ?)");
    std::vector<std::string> bad;
    for (const std::string& key : keys) {
        read.bind(1, key);
        bool good = read.step();
        if (good) {
            const std::vector<std::uint8_t> data = read.column_blob(13);
            good = static_cast<std::int64_t>(data.size()) == read.column_int(11) &&
                   static_cast<std::int64_t>(XXH3_64bits(data.data(), data.size())) == read.column_int(12);
        }
        if (!good) {
            bad.push_back(key);
            read.reset();
            continue;
        }
        for (int c = 0; c < 10; ++c) bind_value(put, c + 1, read, c);
        put.run();
        put.reset();
        put_artifact.bind(1, key);
        for (int c = 10; c < 14; ++c) bind_value(put_artifact, c - 8, read, c);
        put_artifact.run();
        put_artifact.reset();
        read.reset();
    }
    tx.commit();
    return bad;
}

}  // namespace chromasweep::db
