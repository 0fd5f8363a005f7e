// How a result table's rows are stored, in one of two layouts.
//
// Keyed (the default): one table <name>, keyed by (job_key, key...) and
// WITHOUT ROWID, each row carrying its job's 32-digit key.
//
// Numbered (a declaration with columns held once a job, ResultTableSpec::
// per_job): the per-job columns in <name>_jobs, one row a job numbered
// `job`; the rest in <name>_rows, keyed by (job, key...) and WITHOUT ROWID;
// and a view <name> that joins them back into exactly the keyed layout's
// columns, in their order, so every reader and every view reads it
// unchanged. On the paper sweep's 9.6 M detection rows this is 43 bytes a
// row against 90 (docs/benchmarks.md, "The floor for 1.5 GB").
//
// A job's number is its key's first 15 hex digits as an integer, so the
// numbers sort as the keys do and both tables are scanned in key order,
// whatever order the jobs finished in (an average a view takes then sums
// its rows in one order on 1 or 2 workers, or after a resume). The numbers
// always increase with the keys: a key takes the larger of its own number
// and the one before it plus one, and where that is taken (two keys sharing
// 60 bits, about 1 in 10^6 for a sweep of a million jobs) the keys after it
// move up as far as they must. Written in any order, the same keys get the
// same numbers; after deletions there may be gaps, never a key out of order.
//
// The view takes UPDATE and DELETE (INSTEAD OF triggers), so a hand repair
// or a test's damage works as on a table, except that a per-job column
// is the job's: set on one row, it is set on all of the job's rows. Rows
// are only ever inserted by chromasweep (the view takes no INSERT). The
// columns `job` and `job_key` are the storage's own: a declaration cannot
// use them.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "db/sqlite.hpp"
#include "db/store.hpp"

namespace chromasweep::db {

bool numbered(const ResultTableSpec& t);
// The number a job's rows take: its key's first 15 hex digits (DbError for
// a key that is not hex). The SQL expression computes the same from a TEXT
// key expression, for the keys chromasweep makes; it does not check them.
std::int64_t job_number(std::string_view key);
std::string job_number_sql(const std::string& key_expr);

enum class Storage { None, Keyed, Numbered, Other };
// What `schema` holds under `name`: nothing, a table (Keyed), the numbered
// view with its two tables, or something else (a view of another kind).
Storage stored_as(Database& d, const std::string& schema, const std::string& name);

// What, of how t's rows are stored, differs from its declaration ("" if
// nothing); only the layout, not the columns (Store::difference).
std::string storage_difference(Database& d, const ResultTableSpec& t);

// The declaration's shape (name, columns, key, per-job columns) read back
// from what `schema` stores, for code that has no declaration (a merge).
ResultTableSpec stored_spec(Database& d, const std::string& schema, const std::string& name);

// Creates t's storage in main under its own names.
void create_storage(Database& d, const ResultTableSpec& t);
// Renames the storage under `name` to name + "__old" (a numbered one keeps
// a view of that name over its renamed tables) and returns that name.
std::string set_aside(Database& d, const std::string& name);
// Drops whatever storage is under `name` in main.
void drop_storage(Database& d, const std::string& name);

// The staging tables of t's rows (db/staging.hpp). <name>__packed, what a
// run stages: a plain table of staged_job (the rowid of the job's row in
// jobs__staged), job_key and packed_rows, the job's rows as PackedRows'
// bytes (db/packed_rows.hpp), checked and in key order (RowChecker),
// appended to in the order jobs finish. <name>__staged, what earlier builds
// staged, a row a row, and a killed run of theirs may have left: staged_job,
// then the keyed layout's columns (job_key, then t's columns in order), a
// row each; merged as ever, never written.
std::string packed_staging_table(const std::string& name);
std::string staged_table(const std::string& name);
// Creates t's packed staging table in main if it is missing.
void create_packed_staging(Database& d, const ResultTableSpec& t);

// A job's rows checked as t's storage would check them when merged, so that
// a staged row cannot hold back a merge (and every job staged with it): a
// cell a column, the same value in each column held once a job, no NaN in
// a key column, no two rows with the same key (std::logic_error naming
// the table, job and column: a stage's bug).
class RowChecker {
public:
    explicit RowChecker(const ResultTableSpec& t);
    // True if the rows are in t's key order already; otherwise order()
    // gives it (indices into rows).
    bool check(const std::string& key, std::span<const Row> rows);
    const std::vector<std::uint32_t>& order() const { return order_; }

private:
    const ResultTableSpec* t_;
    std::vector<int> per_job_, key_;  // positions in t.columns (key_: of t.key)
    std::vector<std::uint32_t> order_;
};

// Writes jobs' rows into t's storage, prepared once.
class RowWriter {
public:
    RowWriter(Database& d, const ResultTableSpec& t);
    // A numbered table's rows must agree in the per-job columns
    // (std::logic_error naming the table, job and column otherwise).
    void write(const std::string& key, std::span<const Row> rows);

private:
    Database* d_;
    const ResultTableSpec* t_;
    bool keyed_;  // a keyed table: rows written with their key
    Statement jobs_, rows_, before_;  // before_: the number of the key before one
    std::vector<int> per_job_, per_row_;  // positions in t.columns
};

// Copies into t's storage in main the rows of relation `from` (any
// schema, either layout, t's columns) of the jobs listed in `keys` (a
// relation with a column `key`), by SQL; numbers are taken in key order.
// Returns the rows and the jobs copied. A job whose rows disagree in a
// per-job column is a DbError naming the table and job.
struct Copied {
    std::int64_t rows = 0, jobs = 0;
};
Copied copy_rows(Database& d, const ResultTableSpec& t, const std::string& from, const std::string& keys);
// Writes into t's storage in main every row of relation `from` (job_key,
// then t's columns in order, read in rowid order, which must be key order:
// a job's rows together, jobs by key, a job's rows by t's key), job by job
// through a RowWriter: inserts in key order, each page of the tables
// touched once (a numbered table's merge: db/staging.hpp). Returns the rows
// and jobs written.
Copied write_in_key_order(Database& d, const ResultTableSpec& t, const std::string& from);
// The same from relation `from` of (job_key, packed_rows), read in rowid
// order, which must be key order: each job's rows unpacked (a DbError naming
// the job for bytes that are not packed rows) and written.
Copied write_packed_in_key_order(Database& d, const ResultTableSpec& t, const std::string& from);
// Deletes from t's storage in main the rows of the jobs listed in `keys`.
void delete_rows(Database& d, const ResultTableSpec& t, const std::string& keys);

}  // namespace chromasweep::db
