// RAII over SQLite's C API: a connection, a prepared statement, a transaction.
//
// Every return code goes through check(), which throws DbError with SQLite's
// own message and the database path. A Transaction must be committed
// explicitly; its destructor rolls back and never throws.
// Thread-safety: one Database (and its Statements) per thread.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace chromasweep::db {

// SQLite's fundamental column types (the values of SQLITE_INTEGER ... SQLITE_NULL).
enum class ColumnType { Integer = 1, Float = 2, Text = 3, Blob = 4, Null = 5 };

class DbError : public std::runtime_error {
public:
    DbError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
    int code() const { return code_; }  // SQLite's result code
private:
    int code_;
};

struct OpenOptions {
    bool read_only = false;
    bool create = true;
    int busy_timeout_ms = 5000;  // how long to wait for another process's lock
    bool wal = true;             // journal_mode=WAL (not for :memory:)
    // Read the file as it is and touch nothing: read-only, no locks, no
    // journal or shared-memory file made beside it (SQLite's immutable=1).
    // For a look at a file before deciding to open it for real.
    bool untouched = false;
    // Read pages through a memory map instead of a read() a page
    // (PRAGMA mmap_size; SQLite caps it, 2 GB in Debian's build). On for
    // read-only connections, not untouched ones (they take no lock, so a
    // file shrunk under them, by a vacuum, would fault a mapped read): a report's scans of the paper database spent
    // 35 of its 100 s in the kernel copying pages. Mapped pages count in the
    // process's resident size while they are in the page cache.
    bool mapped = true;
};

// The URI that opens (or ATTACHes) a file as immutable: read-only, no
// locks, nothing made beside it.
std::string immutable_uri(const std::string& path);

class Database {
public:
    explicit Database(const std::string& path, const OpenOptions& opt = {});
    ~Database();
    Database(Database&& other) noexcept;
    Database& operator=(Database&& other) noexcept;
    Database(const Database&) = delete;
    Database& operator=(const Database&) = delete;

    // Runs one or more statements that return no rows.
    void exec(std::string_view sql);
    std::int64_t last_insert_rowid() const;
    int changes() const;
    const std::string& path() const { return path_; }
    sqlite3* handle() const { return db_; }

    // A WAL checkpoint that also rewinds the log (SQLITE_CHECKPOINT_RESTART),
    // waiting at most wait_ms for readers; false if they kept it busy. Without
    // it a writer with readers always open grows the WAL without bound.
    bool checkpoint_restart(int wait_ms);

    // Makes the statement running on this connection (in another thread)
    // stop soon with SQLITE_INTERRUPT; safe to call from any thread.
    void interrupt();

    // Throws DbError unless rc is SQLITE_OK / SQLITE_ROW / SQLITE_DONE.
    void check(int rc, std::string_view context = {}) const;

private:
    sqlite3* db_ = nullptr;
    std::string path_;
    int busy_timeout_ms_ = 5000;
};

class Statement {
public:
    Statement(Database& db, std::string_view sql);
    // A user's query: exactly one statement that only reads. Throws DbError
    // saying why for empty text (or only blanks and comments), a second
    // statement, and a statement that writes (VACUUM INTO included) or
    // attaches another database.
    static Statement read_only_query(Database& db, std::string_view sql);
    ~Statement();
    Statement(Statement&& other) noexcept;
    Statement(const Statement&) = delete;
    Statement& operator=(const Statement&) = delete;
    Statement& operator=(Statement&&) = delete;

    // Parameters are 1-based, as in SQLite.
    Statement& bind(int index, std::int64_t v);
    Statement& bind(int index, double v);
    Statement& bind(int index, std::string_view text);
    Statement& bind_blob(int index, std::span<const std::uint8_t> blob);
    Statement& bind_null(int index);

    // Advances; true while a row is available.
    bool step();
    // Steps a statement that returns no rows.
    void run();
    void reset();  // and clears the bindings

    int column_count() const;
    std::string column_name(int i) const;
    bool is_null(int i) const;
    std::int64_t column_int(int i) const;
    double column_double(int i) const;
    std::string column_text(int i) const;
    // The same without a copy: valid until the next step, reset or column call on this column.
    std::string_view column_view(int i) const;
    std::vector<std::uint8_t> column_blob(int i) const;
    // The same without a copy, valid as column_view's.
    std::span<const std::uint8_t> column_blob_view(int i) const;
    ColumnType column_type(int i) const;

private:
    Statement(Database& db, sqlite3_stmt* stmt) : db_(&db), stmt_(stmt) {}
    Database* db_;
    sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE on construction: takes the write lock at once, so two
// writers never deadlock half-way through.
class Transaction {
public:
    explicit Transaction(Database& db);
    ~Transaction();  // rolls back unless committed; never throws
    Transaction(const Transaction&) = delete;
    Transaction& operator=(const Transaction&) = delete;
    void commit();

private:
    Database& db_;
    bool done_ = false;
};

// Runs a query and returns the first column of the first row, if any.
std::optional<std::int64_t> query_int(Database& db, std::string_view sql);

}  // namespace chromasweep::db
