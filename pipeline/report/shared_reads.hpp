// What the report reads of an experiment's jobs, read in key order.
//
// Every job and result table is keyed by job key, and an experiment's
// membership (experiment_jobs) by (node, coordinates). SQLite joins them
// by looking each membership's key up in the other table's B-tree: in the
// paper sweep 1.2 M random lookups, 2-3 s a query. Here the membership is
// read once, sorted by key, and joined to a table scanned in its own key
// order in one pass (a merge). SharedReads keeps what more than one
// section of a page reads, read once.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "db/sqlite.hpp"
#include "pipeline/report/measures.hpp"

namespace chromasweep::report {

// An experiment's memberships, sorted by job key: a job in two nodes is
// there twice. The keys are kept in one buffer (1.2 M of them in the paper
// sweep: 24 bytes a row, where a string each was about 80).
class Members {
public:
    struct Row {
        std::uint64_t at = 0;  // the key's place in the buffer
        std::uint32_t size = 0;
        int node = 0;   // into nodes
        int unit = -1;  // into units, if asked for
    };
    std::vector<std::string> nodes, stages;  // node names, in name order; each one's stage
    std::vector<std::string> units;          // the distinct units the query made, in first-met order
    std::vector<Row> rows;
    std::string_view key(const Row& r) const { return std::string_view(keys_).substr(r.at, r.size); }
    // The smallest and largest key (empty if there are no rows): a merge
    // scans only the table's keys between them.
    std::string_view first_key() const { return rows.empty() ? std::string_view() : key(rows.front()); }
    std::string_view last_key() const { return rows.empty() ? std::string_view() : key(rows.back()); }
    // The first member (in node name order) whose key is `key`, or null.
    const Row* find(std::string_view key) const;

private:
    friend Members read_members_from(db::Statement& st, const std::function<std::string(std::string_view)>& unit);
    std::string keys_;
};

// Which memberships: of one node and stage ("": every one); `unit`, if
// given, makes each one's unit from its coordinates (JSON).
struct MemberQuery {
    std::string node, stage;
    std::function<std::string(std::string_view coords)> unit;
};
Members read_members(db::Database& d, const std::string& experiment, const MemberQuery& q = {});
Members read_members(db::Database& d, std::int64_t experiment_id, const MemberQuery& q = {});

// The merge step: calls f(member) for each member before `end` whose key is
// `key`, for keys met in ascending order; `at` is the first member not yet
// passed (0, or where a range starts, to start).
template <class F>
void for_members(const Members& m, std::size_t& at, std::size_t end, std::string_view key, F&& f) {
    while (at < end && m.key(m.rows[at]) < key) ++at;
    for (std::size_t i = at; i < end && m.key(m.rows[i]) == key; ++i) f(m.rows[i]);
}

// The merge: `select` ("SELECT key_column, ... FROM table", the key first) is
// run over the keys between the members' first and last, ORDER BY
// `key_column` (a table keyed by it: its own scan, no sort), and f(st,
// member) is called for each row once a member with its key. Of the
// members [from, to) only, if given (a range that does not part a key's
// members: two such ranges read each row once between them).
template <class F>
void merge_rows(db::Database& d, const Members& m, std::size_t from, std::size_t to, const std::string& select, const std::string& key_column, F&& f) {
    if (from >= to || to > m.rows.size()) return;
    db::Statement st(d, select + " WHERE " + key_column + " BETWEEN ?1 AND ?2 ORDER BY " + key_column);
    st.bind(1, std::string(m.key(m.rows[from]))).bind(2, std::string(m.key(m.rows[to - 1])));
    std::size_t at = from;
    while (at < to && st.step()) for_members(m, at, to, st.column_view(0), [&](const Members::Row& r) { f(st, r); });
}
template <class F>
void merge_rows(db::Database& d, const Members& m, const std::string& select, const std::string& key_column, F&& f) {
    merge_rows(d, m, 0, m.rows.size(), select, key_column, std::forward<F>(f));
}

// A count of a result row (tp, fp, fn, positives) at `column` of a statement
// whose column 0 is the job key: an integer >= 0, or an error naming the
// table, the column and the job. A damaged or hand-edited row would
// otherwise read as 0 (NULL) or enter the sums negative, where the views
// leave a NULL out.
std::int64_t count_of(const db::Statement& st, int column, std::string_view table, std::string_view name);

// A node's jobs as the job table has them: what job_overview gives, summed.
struct NodeJobs {
    std::string node, stage;
    std::int64_t jobs = 0, done = 0, failed = 0, other = 0;  // other: skipped, or no job row yet (pending)
    double seconds = 0;                                       // the jobs' own time (every status, as job_overview)
    std::string first_key;                                    // the smallest job key
    std::vector<std::string> params;                          // the distinct stored parameter objects, sorted
};
// One a node of `m`, in node order.
std::vector<NodeJobs> read_node_jobs(db::Database& d, const Members& m);

// The cells of read_detection_cells (measures.hpp) from the members `m`.
std::vector<DetectionCell> read_detection_cells(db::Database& d, const Members& m);

class SharedReads {
public:
    // d: the report's connection; what it reads is of `experiment`.
    SharedReads(db::Database& d, std::string experiment) : d_(d), experiment_(std::move(experiment)) {}
    const std::string& experiment() const { return experiment_; }
    const Members& members();                            // of every node
    const std::vector<DetectionCell>& detection_cells();  // of every node
    const std::vector<NodeJobs>& node_jobs();

private:
    db::Database& d_;
    std::string experiment_;
    std::optional<Members> members_;
    std::optional<std::vector<DetectionCell>> cells_;
    std::optional<std::vector<NodeJobs>> node_jobs_;
};

}  // namespace chromasweep::report
