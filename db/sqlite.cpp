#include "db/sqlite.hpp"

#include <sqlite3.h>

#include <cctype>
#include <cstdio>
#include <utility>

namespace chromasweep::db {

namespace {

// file: URI of a path, for SQLite's URI options.
std::string file_uri(const std::string& path) {
    std::string out = "file:";
    for (unsigned char c : path) {
        if (std::isalnum(c) || c == '/' || c == '.' || c == '-' || c == '_' || c == '~') out += static_cast<char>(c);
        else {
            char hex[4];
            std::snprintf(hex, sizeof hex, "%%%02X", c);
            out += hex;
        }
    }
    return out;
}

}  // namespace

std::string immutable_uri(const std::string& path) { return file_uri(path) + "?mode=ro&immutable=1"; }

Database::Database(const std::string& path, const OpenOptions& opt) : path_(path) {
    int flags = opt.read_only || opt.untouched ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
    if (opt.create && !opt.read_only && !opt.untouched) flags |= SQLITE_OPEN_CREATE;
    flags |= SQLITE_OPEN_NOMUTEX;
    const std::string name = opt.untouched ? file_uri(path) + "?mode=ro&immutable=1" : path;
    // URIs on (ATTACH of an immutable file needs them); a path that does not
    // start with "file:" is read as a plain file name all the same.
    if (opt.untouched || name.rfind("file:", 0) != 0) flags |= SQLITE_OPEN_URI;
    const int rc = sqlite3_open_v2(name.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK) {
        std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
        sqlite3_close(db_);
        db_ = nullptr;
        throw DbError("cannot open database '" + path + "': " + msg, rc);
    }
    // The destructor does not run if the constructor throws: close here.
    try {
        sqlite3_extended_result_codes(db_, 1);
        busy_timeout_ms_ = opt.busy_timeout_ms;
        check(sqlite3_busy_timeout(db_, opt.busy_timeout_ms), "busy_timeout");
        if (opt.wal && !opt.read_only && !opt.untouched && path != ":memory:" && !path.empty()) {
            exec("PRAGMA journal_mode=WAL");
            exec("PRAGMA synchronous=NORMAL");
        }
        exec("PRAGMA foreign_keys=ON");
        if (opt.mapped && opt.read_only && !opt.untouched && path != ":memory:" && !path.empty()) exec("PRAGMA mmap_size=1099511627776");
    } catch (...) {
        sqlite3_close_v2(db_);
        db_ = nullptr;
        throw;
    }
}

Database::~Database() {
    if (db_) sqlite3_close_v2(db_);
}

Database::Database(Database&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), path_(std::move(other.path_)), busy_timeout_ms_(other.busy_timeout_ms_) {}

Database& Database::operator=(Database&& other) noexcept {
    if (this != &other) {
        if (db_) sqlite3_close_v2(db_);
        db_ = std::exchange(other.db_, nullptr);
        path_ = std::move(other.path_);
        busy_timeout_ms_ = other.busy_timeout_ms_;
    }
    return *this;
}

void Database::interrupt() {
    if (db_) sqlite3_interrupt(db_);
}

bool Database::checkpoint_restart(int wait_ms) {
    sqlite3_busy_timeout(db_, wait_ms);
    const int rc = sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_RESTART, nullptr, nullptr);
    sqlite3_busy_timeout(db_, busy_timeout_ms_);
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) return false;
    check(rc, "checkpoint");
    return true;
}

void Database::check(int rc, std::string_view context) const {
    if (rc == SQLITE_OK || rc == SQLITE_ROW || rc == SQLITE_DONE) return;
    std::string msg = "database '" + path_ + "'";
    if (!context.empty()) msg += " (" + std::string(context) + ")";
    msg += ": ";
    msg += db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    throw DbError(msg, rc);
}

void Database::exec(std::string_view sql) {
    std::string s(sql);
    char* err = nullptr;
    const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
    if (rc != SQLITE_OK) {
        std::string msg = "database '" + path_ + "': " + (err ? err : sqlite3_errstr(rc));
        sqlite3_free(err);
        throw DbError(msg, rc);
    }
}

std::int64_t Database::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }

int Database::changes() const { return sqlite3_changes(db_); }

Statement::Statement(Database& db, std::string_view sql) : db_(&db) {
    db.check(sqlite3_prepare_v2(db.handle(), sql.data(), static_cast<int>(sql.size()), &stmt_,
                                nullptr),
             sql);
}

namespace {

// Refuses ATTACH and DETACH while a user's query is prepared.
int deny_attach(void*, int action, const char*, const char*, const char*, const char*) {
    return action == SQLITE_ATTACH || action == SQLITE_DETACH ? SQLITE_DENY : SQLITE_OK;
}

}  // namespace

Statement Statement::read_only_query(Database& db, std::string_view sql) {
    sqlite3_set_authorizer(db.handle(), deny_attach, nullptr);
    sqlite3_stmt* stmt = nullptr;
    const char* tail = nullptr;
    const int rc = sqlite3_prepare_v2(db.handle(), sql.data(), static_cast<int>(sql.size()), &stmt, &tail);
    sqlite3_set_authorizer(db.handle(), nullptr, nullptr);
    if (rc != SQLITE_OK) {
        const std::string msg = sqlite3_errmsg(db.handle());
        throw DbError("query: " + msg + (msg == "not authorized" ? " (ATTACH and DETACH are refused: a query reads this database only)" : ""), rc);
    }
    Statement out(db, stmt);
    if (!stmt) throw DbError("query: no SQL statement (the text is empty, or only blanks and comments)", 0);
    // Whatever follows must be blanks, comments or semicolons: a second
    // statement is refused, not silently dropped.
    const char* end = sql.data() + sql.size();
    while (tail && tail < end) {
        sqlite3_stmt* next = nullptr;
        const char* after = nullptr;
        const int rc2 = sqlite3_prepare_v2(db.handle(), tail, static_cast<int>(end - tail), &next, &after);
        if (next) sqlite3_finalize(next);
        if (rc2 != SQLITE_OK || next) throw DbError("query: one statement at a time (there is more after the first)", 0);
        if (after == tail) break;
        tail = after;
    }
    if (!sqlite3_stmt_readonly(stmt)) throw DbError("query: only statements that read are run (this one writes)", 0);
    return out;
}

Statement::~Statement() {
    if (stmt_) sqlite3_finalize(stmt_);
}

Statement::Statement(Statement&& other) noexcept
    : db_(other.db_), stmt_(std::exchange(other.stmt_, nullptr)) {}

Statement& Statement::bind(int index, std::int64_t v) {
    db_->check(sqlite3_bind_int64(stmt_, index, v), "bind");
    return *this;
}

Statement& Statement::bind(int index, double v) {
    db_->check(sqlite3_bind_double(stmt_, index, v), "bind");
    return *this;
}

Statement& Statement::bind(int index, std::string_view text) {
    db_->check(sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()),
                                 SQLITE_TRANSIENT),
               "bind");
    return *this;
}

Statement& Statement::bind_blob(int index, std::span<const std::uint8_t> blob) {
    db_->check(sqlite3_bind_blob64(stmt_, index, blob.data(), blob.size(), SQLITE_TRANSIENT),
               "bind");
    return *this;
}

Statement& Statement::bind_null(int index) {
    db_->check(sqlite3_bind_null(stmt_, index), "bind");
    return *this;
}

bool Statement::step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    db_->check(rc, sqlite3_sql(stmt_));
    return false;
}

void Statement::run() {
    while (step()) {
    }
    reset();
}

void Statement::reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
}

int Statement::column_count() const { return sqlite3_column_count(stmt_); }

std::string Statement::column_name(int i) const { return sqlite3_column_name(stmt_, i); }

bool Statement::is_null(int i) const { return column_type(i) == ColumnType::Null; }

std::int64_t Statement::column_int(int i) const { return sqlite3_column_int64(stmt_, i); }

double Statement::column_double(int i) const { return sqlite3_column_double(stmt_, i); }

std::string_view Statement::column_view(int i) const {
    const auto* p = sqlite3_column_text(stmt_, i);
    return p ? std::string_view(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i))) : std::string_view();
}

std::string Statement::column_text(int i) const {
    const auto* p = sqlite3_column_text(stmt_, i);
    return p ? std::string(reinterpret_cast<const char*>(p),
                           static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i)))
             : std::string();
}

std::vector<std::uint8_t> Statement::column_blob(int i) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, i));
    const int n = sqlite3_column_bytes(stmt_, i);
    return p ? std::vector<std::uint8_t>(p, p + n) : std::vector<std::uint8_t>();
}

std::span<const std::uint8_t> Statement::column_blob_view(int i) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, i));
    return p ? std::span<const std::uint8_t>(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i))) : std::span<const std::uint8_t>();
}

static_assert(static_cast<int>(ColumnType::Integer) == SQLITE_INTEGER && static_cast<int>(ColumnType::Float) == SQLITE_FLOAT &&
              static_cast<int>(ColumnType::Text) == SQLITE_TEXT && static_cast<int>(ColumnType::Blob) == SQLITE_BLOB &&
              static_cast<int>(ColumnType::Null) == SQLITE_NULL);

ColumnType Statement::column_type(int i) const { return static_cast<ColumnType>(sqlite3_column_type(stmt_, i)); }

Transaction::Transaction(Database& db) : db_(db) { db_.exec("BEGIN IMMEDIATE"); }

Transaction::~Transaction() {
    if (done_) return;
    // Never throws: a failed rollback leaves SQLite to roll back on close.
    sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
    db_.exec("COMMIT");
    done_ = true;
}

std::optional<std::int64_t> query_int(Database& db, std::string_view sql) {
    Statement st(db, sql);
    if (!st.step() || st.is_null(0)) return std::nullopt;
    return st.column_int(0);
}

}  // namespace chromasweep::db
