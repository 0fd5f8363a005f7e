#include "db/staging.hpp"

#include "db/result_storage.hpp"

#include <algorithm>
#include <string>
#include <unordered_map>

namespace chromasweep::db {
namespace {

constexpr const char* kJobColumns = "key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id";
constexpr const char* kArtifactColumns = "job_key, type, size, checksum, data";
const std::string kSuffix = staged_table(""), kPackedSuffix = packed_staging_table("");  // "__staged", "__packed"

bool staged_directly(const FinishedJob& f) { return f.store_artifact && f.artifact.size() > kLargestStagedArtifact; }

// The result tables main holds staging for under `suffix` (kSuffix, a row
// a row; kPackedSuffix, a job's rows packed), by the table's name.
std::vector<std::string> result_tables_staged(Database& d, const std::string& suffix) {
    std::string pattern = "%";
    for (char c : suffix) pattern += c == '_' ? std::string("\\_") : std::string(1, c);
    std::vector<std::string> out;
    Statement st(d, "SELECT name FROM main.sqlite_master WHERE type = 'table' AND name LIKE ? ESCAPE '\\' AND name NOT IN (?, ?) ORDER BY name");
    st.bind(1, pattern).bind(2, staged_table("jobs")).bind(3, staged_table("artifacts"));
    while (st.step()) {
        const std::string n = st.column_text(0);
        out.push_back(n.substr(0, n.size() - suffix.size()));
    }
    return out;
}

// Where the table in main takes each of t's columns, if not in t's order
// (a table made by hand, or by a build that ordered them otherwise): its
// column i is t's column out[i]; empty if in t's order or not there (the
// merge then refuses, naming it). A DbError if the columns differ.
std::vector<int> stored_order(Database& d, const ResultTableSpec& t) {
    const ResultTableSpec stored = stored_spec(d, "main", t.name);
    if (stored.columns.empty()) return {};
    auto names = [](const ResultTableSpec& x) {
        std::string out;
        for (const auto& c : x.columns) out += (out.empty() ? "" : ", ") + c.name;
        return out;
    };
    std::vector<int> out;
    for (const auto& c : stored.columns) {
        const auto at = std::find_if(t.columns.begin(), t.columns.end(), [&](const ResultColumn& x) { return x.name == c.name; });
        if (at == t.columns.end() || stored.columns.size() != t.columns.size())
            throw DbError("'" + d.path() + "': table " + t.name + " holds the columns (" + names(stored) + "), its declaration (" + names(t) +
                              "); nothing was staged",
                          0);
        out.push_back(static_cast<int>(at - t.columns.begin()));
    }
    for (std::size_t i = 0; i < out.size(); ++i)
        if (out[i] != static_cast<int>(i)) return out;
    return {};
}

bool table_exists(Database& d, const std::string& name) {
    Statement st(d, "SELECT 1 FROM main.sqlite_master WHERE type = 'table' AND name = ?");
    st.bind(1, name);
    return st.step();
}

}  // namespace

bool has_staging(Database& d) {
    return table_exists(d, staged_table("jobs")) || table_exists(d, staged_table("artifacts")) || !result_tables_staged(d, kSuffix).empty() ||
           !result_tables_staged(d, kPackedSuffix).empty();
}

std::int64_t stage(Database& d, const std::vector<FinishedJob>& batch, std::int64_t run_id) {
    if (batch.empty()) return 0;
    d.exec("CREATE TABLE IF NOT EXISTS main." + staged_table("jobs") +
           "(key TEXT NOT NULL, stage TEXT NOT NULL, version TEXT NOT NULL, params TEXT NOT NULL, inputs TEXT NOT NULL, status TEXT NOT NULL, "
           "reason TEXT NOT NULL, error TEXT, started_at REAL, seconds REAL, run_id INTEGER)");
    d.exec("CREATE TABLE IF NOT EXISTS main." + staged_table("artifacts") +
           "(staged_job INTEGER NOT NULL, job_key TEXT NOT NULL, type TEXT NOT NULL, size INTEGER NOT NULL, checksum INTEGER NOT NULL, "
           "data BLOB NOT NULL)");
    const std::string marks = "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)";
    Statement staged_row(d, "INSERT INTO main." + staged_table("jobs") + "(" + kJobColumns + ") " + marks);
    Statement direct_job(d, std::string("INSERT OR REPLACE INTO main.jobs(") + kJobColumns + ") " + marks);
    Statement staged_art(d, "INSERT INTO main." + staged_table("artifacts") + "(" + kArtifactColumns + ", staged_job) VALUES(?, ?, ?, ?, ?, ?)");
    Statement direct_art(d, std::string("INSERT OR REPLACE INTO main.artifacts(") + kArtifactColumns + ") VALUES(?, ?, ?, ?, ?)");
    std::unordered_map<const ResultTableSpec*, RowWriter> direct_rows;
    std::int64_t staged = 0;
    struct Packed {
        RowChecker check;
        Statement insert;
        std::vector<int> from;  // a table whose columns are in another order: its column i is the declaration's from[i]
    };
    std::unordered_map<const ResultTableSpec*, Packed> packed;
    std::vector<Row> unpacked, ordered;  // a packed job's rows, the cells reused job to job
    for (const FinishedJob& f : batch) {
        const bool direct = staged_directly(f);
        Statement& job = direct ? direct_job : staged_row;
        job.bind(1, f.key).bind(2, f.stage).bind(3, f.version).bind(4, f.params).bind(5, f.inputs).bind(6, text(f.status));
        job.bind(7, f.reason);
        if (f.error.empty()) job.bind_null(8);
        else job.bind(8, f.error);
        job.bind(9, f.started_at).bind(10, f.seconds).bind(11, run_id);
        job.run();
        const std::int64_t staged_job = direct ? 0 : d.last_insert_rowid();
        if (f.store_artifact) {
            Statement& art = direct ? direct_art : staged_art;
            art.bind(1, f.key).bind(2, f.artifact_type).bind(3, static_cast<std::int64_t>(f.artifact.size()));
            art.bind(4, artifact_checksum(f.artifact)).bind_blob(5, f.artifact);
            if (!direct) art.bind(6, staged_job);
            art.run();
        }
        const std::vector<Row>* rows = &f.result_rows;
        if (!f.packed_rows.empty()) {
            if (!f.result_rows.empty()) throw std::logic_error("job " + f.key + " has result rows both packed and not");
            f.packed_rows.unpack(unpacked);
            rows = &unpacked;
        }
        if (!rows->empty()) {
            if (!f.result_table) throw std::logic_error("job " + f.key + " has result rows and no table");
            if (direct) {
                auto it = direct_rows.find(f.result_table);
                if (it == direct_rows.end()) it = direct_rows.emplace(f.result_table, RowWriter(d, *f.result_table)).first;
                it->second.write(f.key, *rows);
            } else {
                auto it = packed.find(f.result_table);
                if (it == packed.end()) {
                    create_packed_staging(d, *f.result_table);
                    it = packed.emplace(f.result_table, Packed{RowChecker(*f.result_table),
                                                               Statement(d, "INSERT INTO main." + packed_staging_table(f.result_table->name) +
                                                                                "(staged_job, job_key, packed_rows) VALUES(?, ?, ?)"),
                                                               stored_order(d, *f.result_table)})
                             .first;
                }
                Packed& p = it->second;
                // The rows staged in key order, as the merge writes them, their
                // cells in the order of the table's columns (the merge knows
                // the table, not the declaration); packed already and in
                // that order (a stage's usual case), as they came.
                PackedRows repacked;
                const PackedRows* bytes = &f.packed_rows;
                const bool in_order = p.check.check(f.key, *rows);
                if (!in_order || !p.from.empty()) {
                    ordered.resize(rows->size());
                    for (std::size_t k = 0; k < rows->size(); ++k) {
                        const Row& r = (*rows)[in_order ? k : p.check.order()[k]];
                        if (p.from.empty()) ordered[k] = r;
                        else {
                            ordered[k].resize(p.from.size());
                            for (std::size_t c = 0; c < p.from.size(); ++c) ordered[k][c] = r[static_cast<std::size_t>(p.from[c])];
                        }
                    }
                    repacked = PackedRows::pack(ordered);
                    bytes = &repacked;
                } else if (f.packed_rows.empty()) {
                    repacked = PackedRows::pack(*rows);
                    bytes = &repacked;
                }
                p.insert.bind(1, staged_job).bind(2, f.key).bind_blob(3, bytes->data());
                p.insert.run();
            }
        }
        staged += direct ? 0 : 1;
    }
    return staged;
}

void merge_staging(Database& d, bool drop) {
    Transaction tx(d);
    const std::string sj = staged_table("jobs"), sa = staged_table("artifacts");
    const bool jobs = table_exists(d, sj), arts = table_exists(d, sa);
    const std::vector<std::string> tables = result_tables_staged(d, kSuffix), packed = result_tables_staged(d, kPackedSuffix);
    if (!jobs && !arts && tables.empty() && packed.empty()) return;
    // Each staging table copied to temp in the order it goes in and emptied
    // first, so the pages it held are the ones the tables take (packed, a
    // job's rows take fewer pages staged than stored: the tables grow into
    // the freed pages and past them, and the last merge leaves none free).
    d.exec("DROP TABLE IF EXISTS temp.merge_jobs; DROP TABLE IF EXISTS temp.merge_artifacts; DROP TABLE IF EXISTS temp.merge_keys; "
           "DROP TABLE IF EXISTS temp.merge_last");
    d.exec("CREATE TEMP TABLE merge_keys(key TEXT PRIMARY KEY) WITHOUT ROWID; CREATE TEMP TABLE merge_last(staged_job INTEGER PRIMARY KEY)");
    if (jobs) {
        // A key staged twice (two nodes of a plan may make the same job)
        // takes its last row, and only that row's result rows, as writing
        // it twice did: the second row replaced the first and, by the
        // foreign keys' cascade, the first one's rows.
        d.exec("INSERT INTO temp.merge_last(staged_job) SELECT max(rowid) FROM main." + sj + " GROUP BY key");
        d.exec("CREATE TEMP TABLE merge_jobs AS SELECT " + std::string(kJobColumns) + " FROM main." + sj +
               " WHERE rowid IN (SELECT staged_job FROM temp.merge_last) ORDER BY key");
        d.exec("DELETE FROM main." + sj);
        d.exec("INSERT INTO temp.merge_keys(key) SELECT key FROM temp.merge_jobs ORDER BY rowid");
    }
    if (arts) {
        // Only the last staging of a key's artifact, if that one had any (a
        // job that failed the second time keeps none, as its row's REPLACE
        // took the first one's away).
        d.exec("CREATE TEMP TABLE merge_artifacts AS SELECT " + std::string(kArtifactColumns) + " FROM main." + sa +
               " WHERE staged_job IN (SELECT staged_job FROM temp.merge_last) ORDER BY job_key");
        d.exec("DELETE FROM main." + sa);
    }
    struct Pending {
        ResultTableSpec spec;
        std::string from;  // its rows (or its jobs' packed rows), copied to temp
        bool packed = false;
    };
    std::vector<Pending> pending;
    // Staged rows of a table main does not hold: the merge is refused, naming what to drop.
    auto check_held = [&](const std::string& name, const std::string& staging) {
        const Storage s = stored_as(d, "main", name);
        if (s == Storage::Keyed || s == Storage::Numbered) return true;
        if (!query_int(d, "SELECT count(*) FROM main." + staging).value_or(0)) return false;
        throw DbError("'" + d.path() + "': rows of " + name + " are staged (by a run that did not finish) but the database holds no table " + name +
                          " to merge them into; nothing was changed (dropping the staging tables, " + [&] {
                          std::string all = jobs ? sj : "";
                          if (arts) all += (all.empty() ? "" : ", ") + sa;
                          for (const auto& t : tables) all += (all.empty() ? "" : ", ") + staged_table(t);
                          for (const auto& t : packed) all += (all.empty() ? "" : ", ") + packed_staging_table(t);
                          return all;
                      }() + ", discards that run's unmerged jobs, which then run again)",
                      0);
    };
    // Rows staged by earlier builds, a row a row.
    for (std::size_t i = 0; i < tables.size(); ++i) {
        const std::string& name = tables[i];
        if (!check_held(name, staged_table(name))) continue;
        pending.push_back({stored_spec(d, "main", name), "temp.merge_rows_" + std::to_string(i)});
        const ResultTableSpec& t = pending.back().spec;
        const std::string& tmp = pending.back().from;
        d.exec("DROP TABLE IF EXISTS " + tmp);
        // A numbered table's rows sorted here, in key order, for its writer (below).
        std::string cols, order = " ORDER BY job_key";
        for (const auto& c : t.columns) cols += ", " + c.name;
        for (const auto& k : t.key) order += ", " + k;
        d.exec("CREATE TABLE " + tmp + " AS SELECT job_key" + cols + " FROM main." + staged_table(name) +
               " WHERE staged_job IN (SELECT staged_job FROM temp.merge_last)" + (numbered(t) ? order : ""));
        d.exec("DELETE FROM main." + staged_table(name));
        // A job's rows replace the ones it had (as when written directly: a
        // job runs again only when it failed or its artifact did, so there are none).
        delete_rows(d, t, "temp.merge_keys");
    }
    // Rows staged packed, a job's in one blob in key order: the jobs sorted
    // by key (a job's last staging only), their rows unpacked as written.
    for (std::size_t i = 0; i < packed.size(); ++i) {
        const std::string& name = packed[i];
        if (!check_held(name, packed_staging_table(name))) continue;
        pending.push_back({stored_spec(d, "main", name), "temp.merge_packed_" + std::to_string(i), true});
        const std::string& tmp = pending.back().from;
        d.exec("DROP TABLE IF EXISTS " + tmp);
        d.exec("CREATE TABLE " + tmp + " AS SELECT job_key, packed_rows FROM main." + packed_staging_table(name) +
               " WHERE staged_job IN (SELECT staged_job FROM temp.merge_last) ORDER BY job_key");
        d.exec("DELETE FROM main." + packed_staging_table(name));
        if (tables.end() == std::find(tables.begin(), tables.end(), name)) delete_rows(d, pending.back().spec, "temp.merge_keys");
    }
    if (jobs)
        d.exec("INSERT OR REPLACE INTO main.jobs(" + std::string(kJobColumns) + ") SELECT " + kJobColumns + " FROM temp.merge_jobs ORDER BY rowid");
    if (arts)
        d.exec("INSERT OR REPLACE INTO main.artifacts(" + std::string(kArtifactColumns) + ") SELECT " + kArtifactColumns +
               " FROM temp.merge_artifacts ORDER BY rowid");
    for (const Pending& p : pending) {
        // Numbered, through its writer in key order: a job's number is the
        // key before it's plus one at least, which the writer finds on the
        // page it just wrote (measured on the paper sweep, 262,144 jobs'
        // 2.1 M rows: 4.5 s where copy_rows' SQL, which checks the per-job
        // columns and finds the numbers taken, took 13 s). Keyed, by SQL.
        if (p.packed) write_packed_in_key_order(d, p.spec, p.from);
        else if (numbered(p.spec)) write_in_key_order(d, p.spec, p.from);
        else copy_rows(d, p.spec, p.from, "temp.merge_keys");
        d.exec("DROP TABLE " + p.from);
    }
    d.exec("DROP TABLE IF EXISTS temp.merge_jobs; DROP TABLE IF EXISTS temp.merge_artifacts; DROP TABLE temp.merge_keys; DROP TABLE temp.merge_last");
    if (drop) {
        for (const auto& name : tables) d.exec("DROP TABLE main." + staged_table(name));
        for (const auto& name : packed) d.exec("DROP TABLE main." + packed_staging_table(name));
        if (jobs) d.exec("DROP TABLE main." + sj);
        if (arts) d.exec("DROP TABLE main." + sa);
    }
    tx.commit();
}

}  // namespace chromasweep::db
