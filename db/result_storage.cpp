#include "db/result_storage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace chromasweep::db {
namespace {

constexpr int kNumberDigits = 15;  // 60 bits: positive in SQLite's signed 64-bit integers

std::string name_of(const std::string& s, const char* what) {
    if (!is_identifier(s)) throw DbError(std::string("not a ") + what + " name: '" + s + "'", 0);
    return s;
}

std::string jobs_table(const std::string& name) { return name + "_jobs"; }
std::string rows_table(const std::string& name) { return name + "_rows"; }

bool is_per_job(const ResultTableSpec& t, const std::string& column) {
    return std::find(t.per_job.begin(), t.per_job.end(), column) != t.per_job.end();
}

// The column list "a, b" (each with `prefix`), of t's per-job or per-row columns.
std::string list(const ResultTableSpec& t, bool per_job, const std::string& prefix = "") {
    std::string out;
    for (const auto& c : t.columns)
        if (is_per_job(t, c.name) == per_job) out += (out.empty() ? "" : ", ") + prefix + c.name;
    return out;
}

std::string all_columns(const ResultTableSpec& t, const std::string& prefix = "") {
    std::string out;
    for (const auto& c : t.columns) out += ", " + prefix + c.name;
    return out;
}

std::string key_list(const ResultTableSpec& t, const std::string& prefix = "") {
    std::string out;
    for (const auto& k : t.key) out += ", " + prefix + k;
    return out;
}

// A per-job column must be declared, and not one that tells rows apart.
void check_numbered(const ResultTableSpec& t) {
    for (const auto& c : t.columns)
        if (c.name == "job" || c.name == "job_key")
            throw std::logic_error("result table " + t.name + ": column '" + c.name + "' is the numbered storage's own");
    for (const auto& p : t.per_job) {
        if (std::none_of(t.columns.begin(), t.columns.end(), [&](const ResultColumn& c) { return c.name == p; }))
            throw std::logic_error("result table " + t.name + ": per-job column '" + p + "' is not one of its columns");
        if (std::find(t.key.begin(), t.key.end(), p) != t.key.end())
            throw std::logic_error("result table " + t.name + ": column '" + p + "' tells a job's rows apart and cannot be held once a job");
    }
    if (t.key.empty()) throw std::logic_error("result table " + t.name + " holds columns once a job but has one row a job");
}

std::string view_select(const ResultTableSpec& t, const std::string& jobs, const std::string& rows) {
    std::string cols = "j.job_key AS job_key";
    for (const auto& c : t.columns) cols += ", " + std::string(is_per_job(t, c.name) ? "j." : "r.") + c.name + " AS " + c.name;
    return "SELECT " + cols + " FROM " + jobs + " j JOIN " + rows + " r ON r.job = j.job";
}

// (name, upper(type), pk) of a relation's columns, in order.
struct Col {
    std::string name, type;
    int pk = 0;
};
std::vector<Col> columns_of(Database& d, const std::string& schema, const std::string& name) {
    std::vector<Col> out;
    Statement st(d, "SELECT name, upper(type), pk FROM " + name_of(schema, "schema") + ".pragma_table_info(?) ORDER BY cid");
    st.bind(1, name);
    while (st.step()) out.push_back({st.column_text(0), st.column_text(1), static_cast<int>(st.column_int(2))});
    return out;
}

std::vector<std::string> primary_key(const std::vector<Col>& cols) {
    std::vector<std::pair<int, std::string>> pk;
    for (const auto& c : cols)
        if (c.pk > 0) pk.emplace_back(c.pk, c.name);
    std::sort(pk.begin(), pk.end());
    std::vector<std::string> out;
    for (auto& [_, n] : pk) out.push_back(std::move(n));
    return out;
}

std::string object_type(Database& d, const std::string& schema, const std::string& name) {
    Statement st(d, "SELECT type FROM " + name_of(schema, "schema") + ".sqlite_master WHERE name = ? AND type IN ('table', 'view')");
    st.bind(1, name);
    return st.step() ? st.column_text(0) : std::string();
}

bool without_rowid(Database& d, const std::string& schema, const std::string& name) {
    Statement st(d, "SELECT wr FROM pragma_table_list WHERE schema = ? AND name = ?");
    st.bind(1, schema).bind(2, name);
    return st.step() && st.column_int(0) != 0;
}

// PRAGMA legacy_alter_table=ON while it lives: renaming a table then leaves
// the views that read it alone (they are recreated and checked afterwards).
// Foreign keys being on, a child's REFERENCES follow its parent's new name.
class LegacyAlter {
public:
    explicit LegacyAlter(Database& d) : d_(d) { d_.exec("PRAGMA legacy_alter_table=ON"); }
    ~LegacyAlter() {
        try {
            d_.exec("PRAGMA legacy_alter_table=OFF");
        } catch (...) {
            // Never throws; a connection left in legacy mode only renames the old way.
        }
    }
    LegacyAlter(const LegacyAlter&) = delete;
    LegacyAlter& operator=(const LegacyAlter&) = delete;

private:
    Database& d_;
};

void bind_cell(Statement& st, int i, const Cell& c) {
    if (const auto* v = std::get_if<std::int64_t>(&c)) st.bind(i, *v);
    else if (const auto* x = std::get_if<double>(&c)) {
        if (std::isnan(*x)) st.bind_null(i);  // undefined (e.g. the AP of an absent colour) is SQL NULL
        else st.bind(i, *x);
    } else st.bind(i, std::get<std::string>(c));
}

// Equal as stored: two NaNs are both NULL.
bool same_cell(const Cell& a, const Cell& b) {
    const auto* x = std::get_if<double>(&a);
    const auto* y = std::get_if<double>(&b);
    if (x && y && std::isnan(*x) && std::isnan(*y)) return true;
    return a == b;
}

Cell read_cell(const Statement& st, int i) {
    switch (st.column_type(i)) {
        case ColumnType::Integer: return st.column_int(i);
        case ColumnType::Float: return st.column_double(i);
        case ColumnType::Null: return std::nan("");
        default: return st.column_text(i);
    }
}

std::string insert_jobs_sql(const ResultTableSpec& t) {
    std::string marks = "?, ?";
    for (const auto& c : t.columns)
        if (is_per_job(t, c.name)) marks += ", ?";
    const std::string per = list(t, true);
    return "INSERT INTO main." + jobs_table(t.name) + "(job, job_key" + (per.empty() ? "" : ", " + per) + ") VALUES(" + marks +
           ") ON CONFLICT(job) DO NOTHING";
}

// Numbers a job whose number another key holds (db/result_storage.hpp).
// The numbers increase with the keys; the new key takes max(its own number,
// the number of the key before it + 1), and the keys after it move up as
// far as that pushes them (back to front, into numbers just vacated or
// free; a key already above what it needs stops the walk, and every key
// after it is above it). Rows follow their job's number (ON UPDATE CASCADE).
std::int64_t place(Database& d, const ResultTableSpec& t, Statement& insert, const std::string& key, const std::vector<Cell>& per_job) {
    const std::string jobs = "main." + jobs_table(t.name);
    std::int64_t n = job_number(key);
    {
        Statement prev(d, "SELECT job FROM " + jobs + " WHERE job_key < ? ORDER BY job_key DESC LIMIT 1");
        prev.bind(1, key);
        if (prev.step()) n = std::max(n, prev.column_int(0) + 1);
    }
    std::vector<std::pair<std::int64_t, std::int64_t>> moves;  // (from, to), front to back
    {
        Statement next(d, "SELECT job, job_key FROM " + jobs + " WHERE job_key > ? ORDER BY job_key");
        next.bind(1, key);
        for (std::int64_t at = n; next.step();) {
            const std::int64_t has = next.column_int(0), needs = std::max(job_number(next.column_view(1)), at + 1);
            if (has >= needs) break;  // from here on every key is where it was
            moves.emplace_back(has, needs);
            at = needs;
        }
    }
    Statement move(d, "UPDATE " + jobs + " SET job = ? WHERE job = ?");
    for (auto it = moves.rbegin(); it != moves.rend(); ++it) move.bind(1, it->second).bind(2, it->first).run();
    insert.bind(1, n).bind(2, key);
    for (std::size_t i = 0; i < per_job.size(); ++i) bind_cell(insert, static_cast<int>(i) + 3, per_job[i]);
    insert.run();
    if (d.changes() != 1) throw std::logic_error("job " + key + ": number " + std::to_string(n) + " of " + t.name + " is taken");
    return n;
}

}  // namespace

bool numbered(const ResultTableSpec& t) { return !t.per_job.empty(); }

std::int64_t job_number(std::string_view key) {
    if (key.size() < kNumberDigits) throw DbError("job key '" + std::string(key) + "' is shorter than " + std::to_string(kNumberDigits) + " digits", 0);
    std::int64_t n = 0;
    for (int i = 0; i < kNumberDigits; ++i) {
        const char c = key[static_cast<std::size_t>(i)];
        int v = -1;
        if (c >= '0' && c <= '9') v = c - '0';
        else if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
        else if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
        if (v < 0) throw DbError("job key '" + std::string(key) + "' is not hex digits", 0);
        n = n << 4 | v;
    }
    return n;
}

std::string job_number_sql(const std::string& key_expr) {
    std::string out = "(";
    for (int i = 0; i < kNumberDigits; ++i)
        out += std::string(i ? " | " : "") + "((instr('0123456789abcdef', lower(substr(" + key_expr + ", " + std::to_string(i + 1) +
               ", 1))) - 1) << " + std::to_string(4 * (kNumberDigits - 1 - i)) + ")";
    return out + ")";
}

Storage stored_as(Database& d, const std::string& schema, const std::string& name) {
    const std::string type = object_type(d, schema, name);
    if (type.empty()) return Storage::None;
    if (type == "table") return Storage::Keyed;
    return object_type(d, schema, jobs_table(name)) == "table" && object_type(d, schema, rows_table(name)) == "table" ? Storage::Numbered
                                                                                                                        : Storage::Other;
}

std::string storage_difference(Database& d, const ResultTableSpec& t) {
    const Storage s = stored_as(d, "main", t.name);
    if (s == Storage::None) return "";
    if (!numbered(t)) {
        const std::vector<std::string> want = [&] {
            std::vector<std::string> w{"job_key"};
            w.insert(w.end(), t.key.begin(), t.key.end());
            return w;
        }();
        if (s == Storage::Keyed && primary_key(columns_of(d, "main", t.name)) == want && without_rowid(d, "main", t.name)) return "";
        std::string k;
        for (const auto& w : want) k += (k.empty() ? "" : ", ") + w;
        return "rows stored by key (" + k + "), in one order whatever order they were written in";
    }
    std::vector<std::string> per{"job", "job_key"}, want{"job"};
    want.insert(want.end(), t.key.begin(), t.key.end());
    for (const auto& c : t.columns)
        if (is_per_job(t, c.name)) per.push_back(c.name);
    if (s == Storage::Numbered) {
        std::vector<std::string> have_per;
        for (const auto& c : columns_of(d, "main", jobs_table(t.name))) have_per.push_back(c.name);
        if (have_per == per && primary_key(columns_of(d, "main", rows_table(t.name))) == want && without_rowid(d, "main", rows_table(t.name)))
            return "";
    }
    std::string k;
    for (const auto& w : want) k += (k.empty() ? "" : ", ") + w;
    return "rows numbered: " + list(t, true) + " once a job in " + jobs_table(t.name) + ", the rest in " + rows_table(t.name) + " by (" + k + ")";
}

ResultTableSpec stored_spec(Database& d, const std::string& schema, const std::string& name) {
    ResultTableSpec t;
    t.name = name;
    const Storage s = stored_as(d, schema, name);
    if (s == Storage::None || s == Storage::Other) return t;
    for (const auto& c : columns_of(d, schema, name))
        if (c.name != "job_key") t.columns.push_back({c.name, c.type});
    if (s == Storage::Keyed) {
        for (const auto& k : primary_key(columns_of(d, schema, name)))
            if (k != "job_key") t.key.push_back(k);
        return t;
    }
    for (const auto& c : columns_of(d, schema, jobs_table(name)))
        if (c.name != "job" && c.name != "job_key") t.per_job.push_back(c.name);
    for (const auto& k : primary_key(columns_of(d, schema, rows_table(name))))
        if (k != "job") t.key.push_back(k);
    return t;
}

void create_storage(Database& d, const ResultTableSpec& t) {
    name_of(t.name, "table");
    for (const auto& c : t.columns) name_of(c.name, "column");
    for (const auto& k : t.key) name_of(k, "column");
    if (!numbered(t)) {
        std::string sql = "CREATE TABLE main." + t.name + "(job_key TEXT NOT NULL REFERENCES jobs(key) ON DELETE CASCADE";
        for (const auto& c : t.columns) sql += ", " + c.name + " " + c.type;
        d.exec(sql + ", PRIMARY KEY(job_key" + key_list(t) + ")) WITHOUT ROWID");
        return;
    }
    check_numbered(t);
    const std::string jobs = jobs_table(t.name), rows = rows_table(t.name);
    std::string sj = "CREATE TABLE main." + jobs + "(job INTEGER PRIMARY KEY, job_key TEXT NOT NULL UNIQUE REFERENCES jobs(key) ON DELETE CASCADE";
    std::string sr = "CREATE TABLE main." + rows + "(job INTEGER NOT NULL REFERENCES " + jobs + "(job) ON DELETE CASCADE ON UPDATE CASCADE";
    for (const auto& c : t.columns) (is_per_job(t, c.name) ? sj : sr) += ", " + c.name + " " + c.type;
    d.exec(sj + ")");
    d.exec(sr + ", PRIMARY KEY(job" + key_list(t) + ")) WITHOUT ROWID");
    d.exec("CREATE VIEW main." + t.name + " AS " + view_select(t, jobs, rows));
    // UPDATE and DELETE through the view reach the tables; the key of a job
    // cannot change (its rows would belong to another job).
    std::string match = "job = (SELECT job FROM " + jobs + " WHERE job_key = OLD.job_key)";
    for (const auto& k : t.key) match += " AND " + k + " = OLD." + k;
    std::string set_rows, set_jobs;
    for (const auto& c : t.columns) (is_per_job(t, c.name) ? set_jobs : set_rows) += std::string(", ") + c.name + " = NEW." + c.name;
    d.exec("CREATE TRIGGER main." + t.name + "_update INSTEAD OF UPDATE ON " + t.name + " BEGIN "
           "SELECT RAISE(ABORT, 'the job_key of a row of " + t.name + " cannot be changed') WHERE NEW.job_key IS NOT OLD.job_key; "
           "UPDATE " + rows + " SET " + set_rows.substr(2) + " WHERE " + match + "; "
           "UPDATE " + jobs + " SET " + set_jobs.substr(2) + " WHERE job_key = OLD.job_key; END");
    d.exec("CREATE TRIGGER main." + t.name + "_delete INSTEAD OF DELETE ON " + t.name + " BEGIN "
           "DELETE FROM " + rows + " WHERE " + match + "; "
           "DELETE FROM " + jobs + " WHERE job_key = OLD.job_key AND NOT EXISTS (SELECT 1 FROM " + rows + " r WHERE r.job = " + jobs + ".job); END");
}

std::string set_aside(Database& d, const std::string& name) {
    const std::string old = name + "__old";
    drop_storage(d, old);
    const LegacyAlter legacy(d);
    switch (stored_as(d, "main", name)) {
        case Storage::None: return "";
        case Storage::Keyed: d.exec("ALTER TABLE main." + name + " RENAME TO " + old); return old;
        case Storage::Numbered: {
            const ResultTableSpec t = stored_spec(d, "main", name);
            d.exec("DROP VIEW main." + name);
            d.exec("ALTER TABLE main." + jobs_table(name) + " RENAME TO " + jobs_table(old));
            d.exec("ALTER TABLE main." + rows_table(name) + " RENAME TO " + rows_table(old));
            d.exec("CREATE VIEW main." + old + " AS " + view_select(t, jobs_table(old), rows_table(old)));
            return old;
        }
        case Storage::Other: break;
    }
    throw DbError("'" + d.path() + "': '" + name + "' is a view, not a result table's storage; nothing was changed", 0);
}

void drop_storage(Database& d, const std::string& name) {
    switch (stored_as(d, "main", name)) {
        case Storage::None: return;
        case Storage::Keyed: d.exec("DROP TABLE main." + name); return;
        case Storage::Numbered:
            d.exec("DROP VIEW main." + name + "; DROP TABLE main." + rows_table(name) + "; DROP TABLE main." + jobs_table(name) + ";");
            return;
        case Storage::Other: d.exec("DROP VIEW main." + name); return;
    }
}

std::string staged_table(const std::string& name) { return name + "__staged"; }

std::string packed_staging_table(const std::string& name) { return name + "__packed"; }

void create_packed_staging(Database& d, const ResultTableSpec& t) {
    d.exec("CREATE TABLE IF NOT EXISTS main." + packed_staging_table(name_of(t.name, "table")) +
           "(staged_job INTEGER NOT NULL, job_key TEXT NOT NULL, packed_rows BLOB NOT NULL)");
}

namespace {

std::vector<int> per_job_columns(const ResultTableSpec& t) {
    std::vector<int> out;
    for (std::size_t i = 0; i < t.columns.size(); ++i)
        if (numbered(t) && is_per_job(t, t.columns[i].name)) out.push_back(static_cast<int>(i));
    return out;
}

// What any write checks: each row has a cell a column, and the rows agree
// in the columns held once a job.
void check_shape(const ResultTableSpec& t, const std::vector<int>& per_job, const std::string& key, std::span<const Row> rows) {
    for (const Row& row : rows)
        if (row.size() != t.columns.size())
            throw std::logic_error("a row of " + t.name + " has " + std::to_string(row.size()) + " cells for " + std::to_string(t.columns.size()) +
                                   " columns");
    for (const Row& row : rows)
        for (int i : per_job)
            if (!same_cell(row[static_cast<std::size_t>(i)], rows.front()[static_cast<std::size_t>(i)]))
                throw std::logic_error("job " + key + ": its rows of " + t.name + " differ in '" + t.columns[static_cast<std::size_t>(i)].name +
                                       "', a column held once a job");
}

}  // namespace

RowChecker::RowChecker(const ResultTableSpec& t) : t_(&t), per_job_(per_job_columns(t)) {
    for (const auto& k : t.key)
        for (std::size_t i = 0; i < t.columns.size(); ++i)
            if (t.columns[i].name == k) key_.push_back(static_cast<int>(i));
}

bool RowChecker::check(const std::string& key, std::span<const Row> rows) {
    const ResultTableSpec& t = *t_;
    check_shape(t, per_job_, key, rows);
    for (const Row& row : rows)
        for (int i : key_)
            if (const auto* x = std::get_if<double>(&row[static_cast<std::size_t>(i)]); x && std::isnan(*x))
                throw std::logic_error("job " + key + ": a row of " + t.name + " has no value (NaN) in '" + t.columns[static_cast<std::size_t>(i)].name +
                                       "', a column of its key");
    // Sorted by key, equal keys side by side: n log n comparisons, not
    // every pair (a stage may give thousands of rows a job). With no
    // NaN, the cells' order (type, then value) holds two cells
    // equivalent exactly when they are equal.
    order_.resize(rows.size());
    for (std::size_t a = 0; a < rows.size(); ++a) order_[a] = static_cast<std::uint32_t>(a);
    auto less = [&](std::uint32_t a, std::uint32_t b) {
        for (int i : key_) {
            const Cell &x = rows[a][static_cast<std::size_t>(i)], &y = rows[b][static_cast<std::size_t>(i)];
            if (x < y) return true;
            if (y < x) return false;
        }
        return false;
    };
    bool sorted = true;
    for (std::size_t k = 1; k < rows.size() && sorted; ++k) sorted = less(static_cast<std::uint32_t>(k - 1), static_cast<std::uint32_t>(k));
    if (sorted) return true;  // in key order, every key told from the one before: no two alike
    std::sort(order_.begin(), order_.end(), less);
    for (std::size_t k = 1; k < order_.size(); ++k)
        if (!less(order_[k - 1], order_[k])) throw std::logic_error("job " + key + ": two rows of " + t.name + " have the same key");
    return false;
}

RowWriter::RowWriter(Database& d, const ResultTableSpec& t)
    : d_(&d),
      t_(&t),
      keyed_(!numbered(t)),
      jobs_(d, keyed_ ? "SELECT 1" : insert_jobs_sql(t)),
      rows_(d, [&] {
          // By name, so a row goes where its declaration says whatever order the table's columns are in.
          std::string cols = keyed_ ? "job_key" : "job", marks = "?";
          for (const auto& c : t.columns)
              if (keyed_ || !is_per_job(t, c.name)) cols += ", " + c.name, marks += ", ?";
          return "INSERT INTO main." + (keyed_ ? t.name : rows_table(t.name)) + "(" + cols + ") VALUES(" + marks + ")";
      }()),
      before_(d, keyed_ ? "SELECT 1" : "SELECT job FROM main." + jobs_table(t.name) + " WHERE job_key < ? ORDER BY job_key DESC LIMIT 1"),
      per_job_(per_job_columns(t)) {
    for (std::size_t i = 0; i < t.columns.size(); ++i)
        if (!(numbered(t) && is_per_job(t, t.columns[i].name))) per_row_.push_back(static_cast<int>(i));
}

void RowWriter::write(const std::string& key, std::span<const Row> rows) {
    const ResultTableSpec& t = *t_;
    check_shape(t, per_job_, key, rows);
    if (rows.empty()) return;
    if (keyed_) {
        const int first = 2;
        for (const Row& row : rows) {
            rows_.bind(1, key);
            for (std::size_t i = 0; i < row.size(); ++i) bind_cell(rows_, static_cast<int>(i) + first, row[i]);
            rows_.run();
        }
        return;
    }
    std::vector<Cell> cells;
    for (int i : per_job_) cells.push_back(rows.front()[static_cast<std::size_t>(i)]);
    // Its own number, or past the key before it (pushed up by an earlier
    // pair sharing 60 bits); every key after it holds at least that, so
    // the insert fails only where one holds exactly that, and place() moves it.
    std::int64_t number = job_number(key);
    before_.bind(1, key);
    if (before_.step()) number = std::max(number, before_.column_int(0) + 1);
    before_.reset();
    jobs_.bind(1, number).bind(2, key);
    for (std::size_t i = 0; i < cells.size(); ++i) bind_cell(jobs_, static_cast<int>(i) + 3, cells[i]);
    jobs_.run();
    if (d_->changes() != 1) number = place(*d_, t, jobs_, key, cells);
    for (const Row& row : rows) {
        rows_.bind(1, number);
        int at = 2;
        for (int i : per_row_) bind_cell(rows_, at++, row[static_cast<std::size_t>(i)]);
        rows_.run();
    }
}

Copied copy_rows(Database& d, const ResultTableSpec& t, const std::string& from, const std::string& keys) {
    const std::string in_keys = "s.job_key IN (SELECT key FROM " + keys + ")";
    Copied out;
    if (!numbered(t)) {
        d.exec("INSERT INTO main." + t.name + "(job_key" + all_columns(t) + ") SELECT s.job_key" + all_columns(t, "s.") + " FROM " + from +
               " s WHERE " + in_keys + " ORDER BY s.job_key" + key_list(t, "s."));
        out.rows = d.changes();
        // (Counted in the copy, by its key index: the rows just written.)
        Statement jobs(d, "SELECT count(DISTINCT s.job_key) FROM main." + t.name + " s WHERE " + in_keys);
        jobs.step();
        out.jobs = jobs.column_int(0);
        return out;
    }
    const std::string jobs = "main." + jobs_table(t.name), per = list(t, true), per_s = list(t, true, "s.");
    const std::string distinct = "SELECT DISTINCT s.job_key AS job_key, " + per_s + " FROM " + from + " s WHERE " + in_keys;
    {
        Statement bad(d, "SELECT job_key FROM (" + distinct + ") GROUP BY job_key HAVING count(*) > 1 LIMIT 1");
        if (bad.step())
            throw DbError("'" + d.path() + "': the rows of job " + bad.column_text(0) + " in " + from + " differ in a column " + t.name +
                              " holds once a job (" + per + "); nothing was changed",
                          0);
    }
    // In key order, each key its own number where that is free and above
    // the number of the key before it in the table: the numbers still
    // increase with the keys. The others are placed one by one below.
    d.exec("INSERT INTO " + jobs + "(job, job_key, " + per + ") SELECT n, job_key, " + per + " FROM (SELECT " + job_number_sql("job_key") +
           " AS n, * FROM (" + distinct + ")) c WHERE coalesce((SELECT p.job FROM " + jobs +
           " p WHERE p.job_key < c.job_key ORDER BY p.job_key DESC LIMIT 1), -1) < n ORDER BY job_key ON CONFLICT(job) DO NOTHING");
    out.jobs = d.changes();
    // Keys whose number another holds (they share 60 bits), placed in key order.
    std::vector<std::pair<std::string, Row>> left;
    {
        Statement st(d, distinct + " AND s.job_key NOT IN (SELECT job_key FROM " + jobs + ") ORDER BY s.job_key");
        while (st.step()) {
            Row r;
            for (int i = 1; i < st.column_count(); ++i) r.push_back(read_cell(st, i));
            left.emplace_back(st.column_text(0), std::move(r));
        }
    }
    if (!left.empty()) {
        Statement ins(d, insert_jobs_sql(t));
        for (const auto& [key, cells] : left) place(d, t, ins, key, cells);
        out.jobs += static_cast<std::int64_t>(left.size());
    }
    d.exec("INSERT INTO main." + rows_table(t.name) + "(job, " + list(t, false) + ") SELECT j.job, " + list(t, false, "s.") + " FROM " + from +
           " s JOIN " + jobs + " j ON j.job_key = s.job_key WHERE " + in_keys + " ORDER BY s.job_key" + key_list(t, "s."));
    out.rows = d.changes();
    return out;
}

Copied write_in_key_order(Database& d, const ResultTableSpec& t, const std::string& from) {
    RowWriter w(d, t);
    Statement st(d, "SELECT job_key" + all_columns(t) + " FROM " + from + " ORDER BY rowid");
    Copied out;
    std::string key;
    // A job's rows, in Rows kept from job to job (a merge of the paper
    // sweep reads 2 M rows: no allocation a row).
    std::vector<Row> rows;
    std::size_t used = 0;
    auto flush = [&] {
        if (used == 0) return;
        w.write(key, std::span<const Row>(rows.data(), used));
        ++out.jobs;
        used = 0;
    };
    const int columns = st.column_count();
    while (st.step()) {
        if (st.column_view(0) != key) {
            flush();
            key = st.column_text(0);
        }
        if (used == rows.size()) rows.emplace_back(static_cast<std::size_t>(columns - 1));
        Row& r = rows[used++];
        for (int i = 1; i < columns; ++i) r[static_cast<std::size_t>(i - 1)] = read_cell(st, i);
        ++out.rows;
    }
    flush();
    return out;
}

Copied write_packed_in_key_order(Database& d, const ResultTableSpec& t, const std::string& from) {
    RowWriter w(d, t);
    Statement st(d, "SELECT job_key, packed_rows FROM " + from + " ORDER BY rowid");
    Copied out;
    std::vector<Row> rows;  // a job's rows, the cells reused job to job
    while (st.step()) {
        const std::string key = st.column_text(0);
        // Bytes that are not packed rows, or rows that do not fit the table
        // (another cell count, a key twice): the job and table named, and the
        // merge's transaction left to roll back.
        auto refuse = [&](const std::string& why) {
            return DbError("'" + d.path() + "': the staged rows of job " + key + " in " + packed_staging_table(t.name) + " cannot be merged (" + why +
                               "); nothing was changed (dropping every staging table, jobs__staged, artifacts__staged and each *__packed and "
                               "*__staged, discards that run's unmerged jobs, which then run again)",
                           0);
        };
        try {
            PackedRows::unpack_stored(st.column_blob_view(1), rows);
        } catch (const std::runtime_error& e) {
            throw refuse(e.what());
        }
        try {
            w.write(key, rows);
        } catch (const std::logic_error& e) {
            throw refuse(e.what());
        } catch (const DbError& e) {
            throw refuse(e.what());
        }
        ++out.jobs;
        out.rows += static_cast<std::int64_t>(rows.size());
    }
    return out;
}

void delete_rows(Database& d, const ResultTableSpec& t, const std::string& keys) {
    d.exec("DELETE FROM main." + (numbered(t) ? jobs_table(t.name) : t.name) + " WHERE job_key IN (SELECT key FROM " + keys + ")");
}

}  // namespace chromasweep::db
