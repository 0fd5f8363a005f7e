#include "db/merge.hpp"

#include <xxhash.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <memory>
#include <unordered_map>
#include <unordered_set>

namespace chromasweep::db {
namespace {

std::optional<std::string> meta(Database& d, const std::string& key) {
    Statement st(d, "SELECT value FROM meta WHERE key=?");
    st.bind(1, key);
    if (!st.step()) return std::nullopt;
    return st.column_text(0);
}

// A table's columns as "name type pk; ...", to compare two databases' tables.
std::string layout(Database& d, const std::string& schema, const std::string& table) {
    Statement st(d, "SELECT name, upper(type), pk FROM " + schema + ".pragma_table_info(?) ORDER BY cid");
    st.bind(1, table);
    std::string out;
    while (st.step()) out += st.column_text(0) + " " + st.column_text(1) + " " + st.column_text(2) + "; ";
    return out;
}

// The result tables a database records having made from their declarations.
std::vector<std::string> result_tables(Database& d) {
    std::vector<std::string> out;
    Statement st(d, "SELECT substr(key, 14) FROM meta WHERE substr(key, 1, 13) = 'result_table:' ORDER BY key");
    while (st.step()) out.push_back(st.column_text(0));
    return out;
}

bool is_identifier(const std::string& s) {
    if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
    for (char c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
    return true;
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

    Database& to = into.db();
    Transaction tx(to);
    std::unordered_set<std::string> taken;
    {
        Statement have(to, "SELECT j.status, EXISTS(SELECT 1 FROM artifacts a WHERE a.job_key = j.key) FROM jobs j WHERE j.key = ?");
        Statement read(shard->db(),
                       "SELECT j.key, j.stage, j.version, j.params, j.inputs, j.status, j.reason, j.error, j.started_at, j.seconds, "
                       "a.type, a.size, a.checksum, a.data FROM jobs j LEFT JOIN artifacts a ON a.job_key = j.key ORDER BY j.key");
        Statement put(to,
                      "INSERT OR REPLACE INTO jobs(key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id) "
                      "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, NULL)");
        Statement put_artifact(to, "INSERT OR REPLACE INTO artifacts(job_key, type, size, checksum, data) VALUES(?, ?, ?, ?, ?)");
        Statement drop_artifact(to, "DELETE FROM artifacts WHERE job_key = ?");
        while (read.step()) {
            const std::string key = read.column_text(0);
            const std::string status = read.column_text(5);
            const bool done = status == "done";
            have.bind(1, key);
            const bool known = have.step();
            // Done there with its artifact, or done and the shard brings none (a view).
            const bool known_done = known && have.column_text(0) == "done" && (have.column_int(1) != 0 || read.is_null(13));
            have.reset();
            if (known_done) {
                ++out.present;
                continue;
            }
            if (!done && known) continue;  // a failure the target has recorded already
            if (!read.is_null(13)) {
                const std::vector<std::uint8_t> data = read.column_blob(13);
                if (static_cast<std::int64_t>(data.size()) != read.column_int(11) ||
                    static_cast<std::int64_t>(XXH3_64bits(data.data(), data.size())) != read.column_int(12))
                    throw Refused(path, "holds an artifact of job " + key + " that does not match its checksum");
            }
            for (int c = 0; c < 10; ++c) bind_value(put, c + 1, read, c);
            put.run();
            put.reset();
            drop_artifact.bind(1, key).run();
            drop_artifact.reset();
            if (!read.is_null(13)) {
                put_artifact.bind(1, key);
                for (int c = 10; c < 14; ++c) bind_value(put_artifact, c - 8, read, c);
                put_artifact.run();
                put_artifact.reset();
            }
            if (done) ++out.taken, taken.insert(key);
            else ++out.failed;
        }
    }
    // Result rows of the jobs taken: any the target held for them (of an
    // attempt that did not finish) replaced.
    for (const auto& [t, columns] : tables) {
        Statement drop(to, "DELETE FROM " + t + " WHERE job_key = ?");
        for (const std::string& key : taken) {
            drop.bind(1, key).run();
            drop.reset();
        }
        Statement read(shard->db(), "SELECT * FROM " + t);
        const int n = read.column_count();
        std::string marks = "?";
        for (int c = 1; c < n; ++c) marks += ", ?";
        Statement put(to, "INSERT INTO " + t + " VALUES(" + marks + ")");
        while (read.step()) {
            if (!taken.count(std::string(read.column_view(0)))) continue;
            for (int c = 0; c < n; ++c) bind_value(put, c + 1, read, c);
            put.run();
            put.reset();
            ++out.rows;
        }
    }
    tx.commit();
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
