// A numbered result table (db/result_storage.hpp): the per-job columns once
// a job, the rows by job number, and a view that reads exactly as the keyed
// table did; moved between layouts by SQL, merged from shards, repaired
// through the view, and refused when a job's rows disagree.
#include <gtest/gtest.h>

#include <algorithm>

#include "db/merge.hpp"
#include "db/result_storage.hpp"
#include "db/store.hpp"
#include "temp_dir.hpp"
#include "db/toy_jobs.hpp"

namespace chromasweep::db {
namespace {

// A toy stage "s": each job's artifact is its bytes; row i of a job is
// (space = "sp" + first byte, colour i, value = byte i / 4). Its space is
// the same in every row of the job.
ResultTableSpec spec(bool per_job) {
    ResultTableSpec t;
    t.name = "d";
    t.stage = "s";
    t.columns = {{"space", "TEXT"}, {"label", "INTEGER"}, {"bins", "INTEGER"}, {"value", "REAL"}};
    t.key = {"label"};
    if (per_job) t.per_job = {"space", "bins"};
    t.views = {{"d_total", "SELECT experiment, space, sum(value) AS total, count(*) AS n FROM d_by_experiment GROUP BY experiment, space"}};
    t.rows_from_artifact = [](std::span<const std::uint8_t> b) {
        std::vector<Row> rows;
        for (std::size_t i = 0; i < b.size(); ++i)
            rows.push_back({std::string("sp") + std::to_string(b[0]), static_cast<std::int64_t>(i), std::int64_t{16}, b[i] / 4.0});
        return rows;
    };
    return t;
}

using testing_toys::key;
using testing_toys::toy_job;

// Keys: 'a'..; the two with a shared 60-bit prefix differ in the 16th digit.
const std::string kTwinA = std::string(15, '7') + "1" + std::string(16, '0');
const std::string kTwinB = std::string(15, '7') + "2" + std::string(16, '0');

std::vector<std::string> rows(Database& d, const std::string& from = "d") {
    std::vector<std::string> out;
    // As a scan reads them, no ORDER BY: in key order.
    Statement st(d, "SELECT job_key || ':' || space || ':' || label || ':' || bins || ':' || coalesce(value, 'NULL') FROM " + from);
    while (st.step()) out.push_back(st.column_text(0));
    return out;
}

std::vector<std::string> column_names(Database& d, const std::string& name) {
    std::vector<std::string> out;
    Statement st(d, "SELECT name || ' ' || upper(type) FROM pragma_table_info(?) ORDER BY cid");
    st.bind(1, name);
    while (st.step()) out.push_back(st.column_text(0));
    return out;
}

class ResultStorage : public ::testing::Test {
protected:
    ResultStorage() : dir_("result_storage"), path_((dir_.path() / "r.sqlite").string()) {}
    void fill(Store& s, const ResultTableSpec& t, bool reversed = false) {
        s.ensure_result_table(t);
        const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
        std::vector<FinishedJob> jobs{toy_job(key('b'), {2, 4, 6}, t), toy_job(key('a'), {1, 3}, t), toy_job(kTwinB, {9, 8}, t), toy_job(kTwinA, {7}, t)};
        if (reversed) std::reverse(jobs.begin(), jobs.end());
        s.write_batch(jobs, 1);
        std::vector<MembershipRow> m;
        for (const auto& j : jobs) m.push_back({"n", "{\"k\":\"" + j.key + "\"}", j.key, "s"});
        s.replace_membership(e.id, m);
    }
    testing::TempDir dir_;
    std::string path_;
    ResultTableSpec keyed_ = spec(false), numbered_ = spec(true);
};

TEST_F(ResultStorage, ANumberedTableReadsAsTheKeyedOneColumnForColumnRowForRow) {
    const std::string keyed_path = (dir_.path() / "k.sqlite").string();
    Store k(keyed_path), n(path_);
    fill(k, keyed_);
    fill(n, numbered_);
    EXPECT_EQ(stored_as(k.db(), "main", "d"), Storage::Keyed);
    EXPECT_EQ(stored_as(n.db(), "main", "d"), Storage::Numbered);
    EXPECT_EQ(column_names(n.db(), "d"), column_names(k.db(), "d"));
    EXPECT_EQ(rows(n.db()), rows(k.db()));
    const auto totals = [](Database& d) {
        std::vector<std::string> out;
        Statement st(d, "SELECT space || ':' || printf('%.17g', total) || ':' || n FROM d_total ORDER BY space");
        while (st.step()) out.push_back(st.column_text(0));
        return out;
    };
    EXPECT_EQ(totals(n.db()), totals(k.db())) << "the views read it alike";
    EXPECT_EQ(totals(n.db()).size(), 4u);
    // The per-job columns once a job; the rows without them.
    EXPECT_EQ(query_int(n.db(), "SELECT count(*) FROM d_jobs"), 4);
    EXPECT_EQ(query_int(n.db(), "SELECT count(*) FROM d_rows"), 8);
    EXPECT_EQ(column_names(n.db(), "d_rows"), (std::vector<std::string>{"job INTEGER", "label INTEGER", "value REAL"}));
    EXPECT_TRUE(n.sync_result_tables({&numbered_}).empty()) << "as declared";
}

TEST_F(ResultStorage, RowsAreReadInKeyOrderWhateverOrderTheJobsFinishedIn) {
    const std::string other = (dir_.path() / "o.sqlite").string();
    Store a(path_), b(other);
    fill(a, numbered_, false);
    fill(b, numbered_, true);
    const auto got = rows(a.db());
    EXPECT_EQ(got, rows(b.db()));
    EXPECT_TRUE(std::is_sorted(got.begin(), got.end()));
}

TEST_F(ResultStorage, TheNumberIsTheKeysFirstFifteenDigitsInCAndInSql) {
    Store s(path_);
    for (const std::string& k : {key('a'), std::string("0123456789abcdef0123456789abcdef"), std::string("FFFFFFFFFFFFFFF0") + std::string(16, '0')}) {
        Statement st(s.db(), "SELECT " + job_number_sql("?1"));
        st.bind(1, k);
        ASSERT_TRUE(st.step());
        EXPECT_EQ(st.column_int(0), job_number(k)) << k;
        EXPECT_EQ(job_number(k), static_cast<std::int64_t>(std::stoull(k.substr(0, 15), nullptr, 16))) << k;
    }
    EXPECT_THROW(job_number("0123456789abcdz"), DbError);
    EXPECT_THROW(job_number("0123"), DbError);
}

TEST_F(ResultStorage, TwoKeysSharingTheirNumberBothKeepTheirRows) {
    Store s(path_);
    fill(s, numbered_);
    // B was written first and A, the smaller key, after it: A takes the
    // number and B the next, as if they had come in key order.
    Statement st(s.db(), "SELECT job_key, job FROM d_jobs WHERE job_key IN (?, ?) ORDER BY job");
    st.bind(1, kTwinA).bind(2, kTwinB);
    std::vector<std::pair<std::string, std::int64_t>> got;
    while (st.step()) got.emplace_back(st.column_text(0), st.column_int(1));
    EXPECT_EQ(got, (std::vector<std::pair<std::string, std::int64_t>>{{kTwinA, job_number(kTwinA)}, {kTwinB, job_number(kTwinA) + 1}}));
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + kTwinB + "'"), 2);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + kTwinA + "'"), 1);
}

// Keys crowding one number, written in every order: the same numbers.
TEST_F(ResultStorage, CrowdedNumbersAreAFunctionOfTheKeysNotOfTheirOrder) {
    const std::string p = std::string(14, '3');
    // Own numbers n, n, n+1, n+1, n+3: placed in key order they take n .. n+4.
    std::vector<std::string> keys{p + "0" + "1" + std::string(16, '0'), p + "0" + "2" + std::string(16, '0'), p + "1" + "1" + std::string(16, '0'),
                                  p + "1" + "2" + std::string(16, '0'), p + "3" + "0" + std::string(16, '0')};
    std::sort(keys.begin(), keys.end());
    const std::int64_t n = job_number(keys[0]);
    int order = 0;
    do {
        const std::string path = (dir_.path() / ("p" + std::to_string(order++) + ".sqlite")).string();
        Store s(path);
        s.ensure_result_table(numbered_);
        std::vector<FinishedJob> jobs;
        for (const auto& k : keys) jobs.push_back(toy_job(k, {1}, numbered_));
        // One batch a job: each written as it would finish.
        for (auto& j : jobs) s.write_batch({j}, 1);
        std::vector<std::int64_t> got;
        Statement st(s.db(), "SELECT job FROM d_jobs ORDER BY job_key");
        while (st.step()) got.push_back(st.column_int(0));
        ASSERT_EQ(got, (std::vector<std::int64_t>{n, n + 1, n + 2, n + 3, n + 4}));
        EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d_rows r JOIN d_jobs j ON j.job = r.job"), 5) << "the rows moved with their jobs";
    } while (std::next_permutation(keys.begin(), keys.end()) && order < 40);
}

// Deleted jobs leave gaps; a key written after that still lands in key
// order, one by one or copied in bulk (a merge, a layout's move).
TEST_F(ResultStorage, NumbersIncreaseWithTheKeysAfterDeletionsToo) {
    const std::string p = std::string(14, '5');
    auto k = [&](const std::string& digits) { return p + digits + std::string(32 - 14 - digits.size(), '0'); };
    // Own numbers: 0a, 0b share P; 1a, 1b, 1c share P + 1.
    const std::string k0a = k("0a"), k0b = k("0b"), k1a = k("1a"), k1b = k("1b"), k1c = k("1c");
    Store s(path_);
    s.ensure_result_table(numbered_);
    for (const auto& key : {k0b, k1a, k0a}) s.write_batch({toy_job(key, {1}, numbered_)}, 1);
    s.db().exec("DELETE FROM d WHERE job_key = '" + k0b + "'");  // a gap at P + 1, 1a above it
    for (const auto& key : {k1b, k0b}) s.write_batch({toy_job(key, {1}, numbered_)}, 1);
    const auto in_key_order = [&] {
        std::vector<std::int64_t> numbers;
        Statement st(s.db(), "SELECT job FROM d_jobs ORDER BY job_key");
        while (st.step()) numbers.push_back(st.column_int(0));
        return std::is_sorted(numbers.begin(), numbers.end()) && std::adjacent_find(numbers.begin(), numbers.end()) == numbers.end();
    };
    EXPECT_TRUE(in_key_order());
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d"), 4);
    // In bulk: 1c's own number is free (0b and 1a gone), below 1b's; it must land above 1b.
    s.db().exec("DELETE FROM d WHERE job_key IN ('" + k1a + "', '" + k0b + "')");
    ASSERT_EQ(query_int(s.db(), "SELECT count(*) FROM d_jobs WHERE job = " + std::to_string(job_number(k1c))), 0);
    FinishedJob bare = toy_job(k1c, {1}, numbered_);
    bare.result_table = nullptr;
    bare.result_rows.clear();
    s.write_batch({bare}, 1);
    s.db().exec("CREATE TABLE src AS SELECT * FROM d WHERE 0; INSERT INTO src VALUES('" + k1c + "', 'sp9', 0, 16, 0.5); "
                "CREATE TABLE src_keys(key TEXT); INSERT INTO src_keys VALUES('" + k1c + "');");
    const Copied copied = copy_rows(s.db(), numbered_, "main.src", "main.src_keys");
    EXPECT_EQ(copied.rows, 1);
    EXPECT_EQ(copied.jobs, 1);
    EXPECT_TRUE(in_key_order());
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + k1c + "' AND space = 'sp9'"), 1);
}

TEST_F(ResultStorage, AJobWrittenAgainReplacesItsRows) {
    Store s(path_);
    fill(s, numbered_);
    s.write_batch({toy_job(key('a'), {5, 5, 5}, numbered_)}, 2);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + key('a') + "' AND space = 'sp5'"), 3);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + key('a') + "'"), 3);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d_jobs"), 4);
    // And a job no experiment holds goes with gc, rows and all.
    s.replace_membership(1, {{"n", "{}", key('b'), "s"}});
    EXPECT_EQ(s.gc(), 3);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d_jobs"), 1);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d_rows"), 3);
}

TEST_F(ResultStorage, RowsOfOneJobThatDisagreeInAPerJobColumnAreRefused) {
    Store s(path_);
    fill(s, numbered_);
    const auto before = rows(s.db());
    FinishedJob f = toy_job(key('c'), {1, 2}, numbered_);
    f.result_rows[1][0] = std::string("other");
    try {
        s.write_batch({f}, 2);
        ADD_FAILURE() << "written";
    } catch (const std::logic_error& e) {
        EXPECT_NE(std::string(e.what()).find("job " + key('c') + ": its rows of d differ in 'space', a column held once a job"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(rows(s.db()), before) << "the batch's transaction rolled back";
}

TEST_F(ResultStorage, UpdatesAndDeletesThroughTheViewReachTheTables) {
    Store s(path_);
    fill(s, numbered_);
    s.db().exec("UPDATE d SET value = 100, bins = 32 WHERE job_key = '" + key('b') + "' AND label = 1");
    EXPECT_EQ(query_int(s.db(), "SELECT value FROM d WHERE job_key = '" + key('b') + "' AND label = 1"), 100);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + key('b') + "' AND bins = 32"), 3) << "a per-job column is the job's";
    s.db().exec("DELETE FROM d WHERE job_key = '" + key('b') + "' AND label = 0");
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d WHERE job_key = '" + key('b') + "'"), 2);
    s.db().exec("DELETE FROM d WHERE job_key = '" + key('b') + "'");
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM d_jobs WHERE job_key = '" + key('b') + "'"), 0) << "its last row gone, the job's row goes";
    try {
        s.db().exec("UPDATE d SET job_key = '" + key('z') + "' WHERE job_key = '" + key('a') + "'");
        ADD_FAILURE() << "a row moved to another job";
    } catch (const DbError& e) {
        EXPECT_NE(std::string(e.what()).find("the job_key of a row of d cannot be changed"), std::string::npos) << e.what();
    }
}

// A stage that is a view stores no artifact: its rows can only move.
TEST_F(ResultStorage, AKeyedTableBecomesNumberedAndBackByMovingItsRowsNotRecomputingThem) {
    ResultTableSpec keyed = keyed_, numbered = numbered_;
    keyed.stored = numbered.stored = false;
    keyed.rows_from_artifact = numbered.rows_from_artifact = nullptr;
    std::vector<std::string> before;
    {
        Store s(path_);
        s.ensure_result_table(keyed);
        const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
        std::vector<FinishedJob> jobs{toy_job(key('b'), {2, 4, 6}, keyed_, false), toy_job(key('a'), {1, 3}, keyed_, false), toy_job(kTwinB, {9, 8}, keyed_, false),
                                      toy_job(kTwinA, {7}, keyed_, false)};
        for (auto& j : jobs) j.result_table = &keyed;
        s.write_batch(jobs, 1);
        std::vector<MembershipRow> m;
        for (const auto& j : jobs) m.push_back({"n", "{\"k\":\"" + j.key + "\"}", j.key, "s"});
        s.replace_membership(e.id, m);
        before = rows(s.db());
    }
    for (const ResultTableSpec* to : {&numbered, &keyed}) {
        Store s(path_);
        const auto synced = s.sync_result_tables({to});
        ASSERT_EQ(synced.size(), 1u);
        EXPECT_TRUE(synced[0].layout_only) << synced[0].change;
        EXPECT_TRUE(synced[0].unreadable.empty()) << "no job runs again";
        EXPECT_EQ(synced[0].rows, 8);
        EXPECT_EQ(synced[0].jobs, 4);
        EXPECT_EQ(stored_as(s.db(), "main", "d"), to == &numbered ? Storage::Numbered : Storage::Keyed);
        EXPECT_EQ(rows(s.db()), before);
        EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM jobs WHERE status = 'done'"), 4);
        EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name LIKE 'd\\_\\_old%' ESCAPE '\\'"), 0) << "nothing left aside";
        EXPECT_EQ(query_int(s.db(), "SELECT n FROM d_total WHERE space = 'sp2'"), 3) << "its views read the new storage";
    }
}

TEST_F(ResultStorage, RowsThatCannotBeNumberedAreRefusedAndNothingChanges) {
    ResultTableSpec keyed = keyed_, numbered = numbered_;
    keyed.rows_from_artifact = numbered.rows_from_artifact = nullptr;
    keyed.stored = numbered.stored = false;
    {
        Store s(path_);
        s.ensure_result_table(keyed);
        FinishedJob f = toy_job(key('a'), {1, 2}, keyed_, false);
        f.result_table = &keyed;
        f.result_rows[1][2] = std::int64_t{32};  // bins differ within the job
        s.write_batch({f}, 1);
    }
    Store s(path_);
    const auto before = rows(s.db());
    try {
        s.sync_result_tables({&numbered});
        ADD_FAILURE() << "numbered";
    } catch (const DbError& e) {
        EXPECT_NE(std::string(e.what()).find("the rows of job " + key('a') + " in main.d__old differ in a column d holds once a job (space, bins)"),
                  std::string::npos)
            << e.what();
    }
    EXPECT_EQ(stored_as(s.db(), "main", "d"), Storage::Keyed);
    EXPECT_EQ(rows(s.db()), before);
}

TEST_F(ResultStorage, AShardsRowsTakeTheTargetsNumbers) {
    const std::string shard_path = (dir_.path() / "shard.sqlite").string();
    const std::string digest = manifest_digest("{}");
    {
        Store target(path_);
        target.ensure_result_table(numbered_);
        target.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Running);
        target.write_batch({toy_job(kTwinB, {9, 8}, numbered_)}, 1);  // takes the twins' number first
    }
    {
        Store shard(shard_path);
        shard.ensure_result_table(numbered_);
        shard.write_batch({toy_job(kTwinA, {7}, numbered_), toy_job(key('a'), {1, 3}, numbered_)}, 1);
        write_shard_record(shard.db(), ShardRecord{"e", digest, 1, 0, 0, 2});
    }
    Store target(path_);
    const MergeOutcome m = merge_shard(target, shard_path, "e", digest);
    EXPECT_EQ(m.taken, 2);
    EXPECT_EQ(m.rows, 3);
    EXPECT_EQ(query_int(target.db(), "SELECT count(*) FROM d_jobs"), 3);
    EXPECT_EQ(rows(target.db()), (std::vector<std::string>{kTwinA + ":sp7:0:16:1.75", kTwinB + ":sp9:0:16:2.25", kTwinB + ":sp9:1:16:2.0",
                                                           key('a') + ":sp1:0:16:0.25", key('a') + ":sp1:1:16:0.75"}));
    EXPECT_EQ(query_int(target.db(), "SELECT job FROM d_jobs WHERE job_key = '" + kTwinB + "'"), job_number(kTwinA) + 1) << "moved up for A";
}

}  // namespace
}  // namespace chromasweep::db
