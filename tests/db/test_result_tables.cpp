// Result tables against their declarations: a table that matches is left
// alone; one that differs is rebuilt from the stored artifacts (the source
// of truth) without recomputing a job; one that cannot be rebuilt is
// refused, naming the table and the column, and left as it was.
#include <gtest/gtest.h>

#include <algorithm>

#include "db/store.hpp"
#include "temp_dir.hpp"
#include "db/toy_jobs.hpp"

namespace chromasweep::db {
namespace {

// A toy stage "s" whose artifact is one byte x; version 1 of its table "t"
// holds a = x.
ResultTableSpec spec_v1() {
    ResultTableSpec t;
    t.name = "t";
    t.stage = "s";
    t.columns = {{"a", "INTEGER"}};
    t.views = {{"t_view", "SELECT experiment, sum(a) AS total FROM t_by_experiment GROUP BY experiment"}};
    t.rows_from_artifact = [](std::span<const std::uint8_t> b) { return std::vector<Row>{{std::int64_t{b[0]}}}; };
    return t;
}

using testing_toys::key;

FinishedJob job(const std::string& k, std::uint8_t x, const ResultTableSpec& t) { return testing_toys::toy_job(k, {x}, t); }

class ResultTables : public ::testing::Test {
protected:
    ResultTables() : dir_("result_tables"), path_((dir_.path() / "r.sqlite").string()) {
        Store s(path_);
        s.ensure_result_table(v1_);
        const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
        // Written out of key order: the table keeps them in key order.
        s.write_batch({job(key('b'), 7, v1_), job(key('a'), 3, v1_)}, 1);
        s.replace_membership(e.id, {{"n", "{\"x\":7}", key('b'), "s"}, {"n", "{\"x\":3}", key('a'), "s"}});
    }
    std::vector<std::string> column_list(Store& s) {
        std::vector<std::string> out;
        Statement st(s.db(), "SELECT name || ' ' || type FROM pragma_table_info('t') ORDER BY cid");
        while (st.step()) out.push_back(st.column_text(0));
        return out;
    }
    std::vector<std::string> rows(Store& s, const std::string& cols) {
        std::vector<std::string> out;
        // As a scan reads them: a table keeps its rows in key order.
        Statement st(s.db(), "SELECT job_key || ':' || " + cols + " FROM t");
        while (st.step()) out.push_back(st.column_text(0).substr(31));
        return out;
    }
    testing::TempDir dir_;
    std::string path_;
    ResultTableSpec v1_ = spec_v1();
};

TEST_F(ResultTables, ATableAsDeclaredIsLeftAlone) {
    Store s(path_);
    EXPECT_TRUE(s.sync_result_tables({&v1_}).empty());
    EXPECT_NO_THROW(s.check_result_tables({&v1_}));
    EXPECT_EQ(rows(s, "a"), (std::vector<std::string>{"a:3", "b:7"})) << "in key order, not the order written";
}

// Every scan sees a table's rows in one order, whatever order the jobs
// finished in: so an average a view takes sums them in one order, and a
// database written by one worker, by two, or resumed after a kill, gives
// the same views to the last bit.
TEST_F(ResultTables, ATablesRowsAreReadInKeyOrderWhateverOrderTheyWereWritten) {
    ResultTableSpec m;
    m.name = "m";
    m.stage = "s";
    m.columns = {{"part", "INTEGER"}, {"x", "REAL"}};
    m.key = {"part"};
    m.views = {{"m_total", "SELECT sum(x) AS total FROM m_by_experiment"}};
    const std::vector<double> values{1e16, 1.0, -1e16, 3.0};  // a sum that depends on its order
    auto write = [&](const std::string& path, bool reversed) {
        Store s(path);
        s.ensure_result_table(m);
        const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
        std::vector<FinishedJob> jobs;
        std::vector<MembershipRow> members;
        for (int j = 0; j < 2; ++j) {
            FinishedJob f = job(key(static_cast<char>('a' + j)), 1, v1_);
            f.result_table = &m;
            f.result_rows.clear();
            for (int p = 0; p < 2; ++p) f.result_rows.push_back({std::int64_t{p}, values[static_cast<std::size_t>(2 * j + p)]});
            if (reversed) std::reverse(f.result_rows.begin(), f.result_rows.end());
            jobs.push_back(std::move(f));
            members.push_back({"n", "{\"j\":" + std::to_string(j) + "}", jobs.back().key, "s"});
        }
        if (reversed) std::reverse(jobs.begin(), jobs.end());
        s.write_batch(jobs, 1);
        s.replace_membership(e.id, members);
        Statement st(s.db(), "SELECT printf('%.17g', total) FROM m_total");
        st.step();
        return st.column_text(0);
    };
    EXPECT_EQ(write((dir_.path() / "forward.sqlite").string(), false), write((dir_.path() / "backward.sqlite").string(), true));
}

TEST_F(ResultTables, AnAddedColumnIsRebuiltFromTheArtifacts) {
    ResultTableSpec v2 = v1_;
    v2.columns.push_back({"twice", "INTEGER"});
    v2.rows_from_artifact = [](std::span<const std::uint8_t> b) { return std::vector<Row>{{std::int64_t{b[0]}, std::int64_t{2 * b[0]}}}; };
    Store s(path_);
    const auto synced = s.sync_result_tables({&v2});
    ASSERT_EQ(synced.size(), 1u);
    EXPECT_EQ(synced[0].table, "t");
    EXPECT_EQ(synced[0].change, "column 'twice' added");
    EXPECT_EQ(synced[0].jobs, 2);
    EXPECT_EQ(synced[0].rows, 2);
    EXPECT_TRUE(synced[0].unreadable.empty());
    EXPECT_EQ(column_list(s), (std::vector<std::string>{"job_key TEXT", "a INTEGER", "twice INTEGER"}));
    EXPECT_EQ(rows(s, "a || ',' || twice"), (std::vector<std::string>{"a:3,6", "b:7,14"})) << "rows rebuilt";
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM jobs WHERE status = 'done'"), 2) << "no job touched";
    EXPECT_EQ(query_int(s.db(), "SELECT total FROM t_view"), 10) << "the views read the rebuilt table";
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM t_by_experiment WHERE twice > 0"), 2);
    EXPECT_TRUE(s.sync_result_tables({&v2}).empty()) << "and it is now as declared";
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name LIKE 't\\_\\_old%' ESCAPE '\\'"), 0) << "nothing left aside";
    EXPECT_EQ(query_int(s.db(), "SELECT wr FROM pragma_table_list WHERE name = 't'"), 1) << "keyed, without rowid";
}

TEST_F(ResultTables, EveryKindOfChangeIsNamed) {
    struct Case {
        std::vector<ResultColumn> columns;
        std::string version, change;
    };
    const std::vector<Case> cases{
        {{}, "1", "column 'a' removed"},
        {{{"b", "INTEGER"}}, "1", "column 'b' added; column 'a' removed"},  // a rename
        {{{"a", "REAL"}}, "1", "column 'a' is REAL, was INTEGER"},
        {{{"a", "INTEGER"}}, "2", "version 1 -> 2 (the rows of the same artifacts change)"},
    };
    for (const Case& c : cases) {
        const testing::TempDir dir("result_tables_case");
        const std::string path = (dir.path() / "c.sqlite").string();
        std::filesystem::copy_file(path_, path);
        ResultTableSpec t = v1_;
        t.columns = c.columns;
        t.version = c.version;
        t.views.clear();  // t_view reads column a: this declaration no longer has it, and it goes
        t.rows_from_artifact = [n = c.columns.size()](std::span<const std::uint8_t> b) { return std::vector<Row>{Row(n, std::int64_t{b[0]})}; };
        Store s(path);
        const auto synced = s.sync_result_tables({&t});
        ASSERT_EQ(synced.size(), 1u) << c.change;
        EXPECT_EQ(synced[0].change, c.change);
        EXPECT_EQ(synced[0].jobs, 2) << c.change;
        EXPECT_TRUE(s.sync_result_tables({&t}).empty()) << c.change;
    }
}

TEST_F(ResultTables, ReorderedColumnsAreRebuiltInTheDeclaredOrder) {
    ResultTableSpec t = v1_;
    t.columns = {{"b", "INTEGER"}, {"a", "INTEGER"}};
    t.rows_from_artifact = [](std::span<const std::uint8_t> b) { return std::vector<Row>{{std::int64_t{b[0] + 1}, std::int64_t{b[0]}}}; };
    {
        Store s(path_);
        s.sync_result_tables({&t});
    }
    ResultTableSpec swapped = t;
    swapped.columns = {{"a", "INTEGER"}, {"b", "INTEGER"}};
    swapped.rows_from_artifact = [](std::span<const std::uint8_t> b) { return std::vector<Row>{{std::int64_t{b[0]}, std::int64_t{b[0] + 1}}}; };
    Store s(path_);
    const auto synced = s.sync_result_tables({&swapped});
    ASSERT_EQ(synced.size(), 1u);
    EXPECT_EQ(synced[0].change, "columns reordered");
    EXPECT_EQ(rows(s, "a || ',' || b"), (std::vector<std::string>{"a:3,4", "b:7,8"}));
}

TEST_F(ResultTables, ReadOnlyUseIsRefusedNamingTheTableAndTheColumn) {
    ResultTableSpec v2 = v1_;
    v2.columns.push_back({"twice", "INTEGER"});
    Store s(path_, Store::Mode::ReadOnly);
    try {
        s.check_result_tables({&v2});
        FAIL() << "accepted";
    } catch (const DbError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("result table 't'"), std::string::npos) << m;
        EXPECT_NE(m.find("column 'twice' added"), std::string::npos) << m;
        EXPECT_NE(m.find("chromasweep migrate"), std::string::npos) << m;
    }
}

TEST_F(ResultTables, ATableThatCannotBeRebuiltIsRefusedAndLeftAsItWas) {
    ResultTableSpec v2 = v1_;
    v2.columns.push_back({"twice", "INTEGER"});
    v2.rows_from_artifact = nullptr;  // a stage that stores no artifacts
    Store s(path_);
    try {
        s.sync_result_tables({&v2});
        FAIL() << "rebuilt";
    } catch (const DbError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("result table 't'"), std::string::npos) << m;
        EXPECT_NE(m.find("column 'twice' added"), std::string::npos) << m;
        EXPECT_NE(m.find("nothing was changed"), std::string::npos) << m;
    }
    EXPECT_EQ(column_list(s), (std::vector<std::string>{"job_key TEXT", "a INTEGER"}));
    EXPECT_EQ(rows(s, "a"), (std::vector<std::string>{"a:3", "b:7"}));
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name LIKE 't\\_\\_old%' ESCAPE '\\'"), 0) << "nothing left aside";
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name = 't_view'"), 1);
}

TEST_F(ResultTables, AJobWhoseArtifactCannotBeReadRunsAgain) {
    ResultTableSpec v2 = v1_;
    v2.columns.push_back({"twice", "INTEGER"});
    v2.rows_from_artifact = [](std::span<const std::uint8_t> b) { return std::vector<Row>{{std::int64_t{b[0]}, std::int64_t{2 * b[0]}}}; };
    Store s(path_);
    s.db().exec("UPDATE artifacts SET data = x'09' WHERE job_key = '" + key('a') + "'");  // no longer its checksum
    const auto synced = s.sync_result_tables({&v2});
    ASSERT_EQ(synced.size(), 1u);
    EXPECT_EQ(synced[0].jobs, 1);
    ASSERT_EQ(synced[0].unreadable.size(), 1u);
    EXPECT_NE(synced[0].unreadable[0].find("checksum"), std::string::npos) << synced[0].unreadable[0];
    EXPECT_EQ(rows(s, "twice"), (std::vector<std::string>{"b:14"}));
    Statement st(s.db(), "SELECT status, error FROM jobs WHERE key = ?");
    st.bind(1, key('a'));
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.column_text(0), "failed") << "so the next run recomputes it";
    EXPECT_NE(st.column_text(1).find("result table t was rebuilt"), std::string::npos) << st.column_text(1);
    EXPECT_EQ(s.experiment("e")->status, RunStatus::Interrupted) << "so resume runs it";
}

TEST_F(ResultTables, AnArtifactOfAnotherTypeIsNotReadAsOne) {
    ResultTableSpec v2 = v1_;
    v2.version = "2";
    v2.artifact_type = "Byte";
    Store s(path_);
    s.db().exec("UPDATE artifacts SET type = 'Other' WHERE job_key = '" + key('b') + "'");
    const auto synced = s.sync_result_tables({&v2});
    ASSERT_EQ(synced.size(), 1u);
    ASSERT_EQ(synced[0].unreadable.size(), 1u);
    EXPECT_NE(synced[0].unreadable[0].find("is a Other, not a Byte"), std::string::npos) << synced[0].unreadable[0];
    EXPECT_EQ(rows(s, "a"), (std::vector<std::string>{"a:3"}));
}

TEST_F(ResultTables, RowsOfJobsThatAreNotDoneAreCountedAndLeftOut) {
    ResultTableSpec v2 = v1_;
    v2.version = "2";
    Store s(path_);
    s.db().exec("UPDATE jobs SET status = 'failed' WHERE key = '" + key('b') + "'");
    const auto synced = s.sync_result_tables({&v2});
    ASSERT_EQ(synced.size(), 1u);
    EXPECT_EQ(synced[0].dropped, 1);
    EXPECT_EQ(synced[0].jobs, 1);
}

TEST_F(ResultTables, TablesAreSyncedTogetherOrNotAtAll) {
    ResultTableSpec u;  // a second table, of a stage whose results are not stored
    u.name = "u";
    u.stage = "s";
    u.columns = {{"a", "INTEGER"}};
    {
        Store s(path_);
        s.ensure_result_table(u);
    }
    ResultTableSpec t2 = v1_, u2 = u;
    t2.version = u2.version = "2";
    Store s(path_);
    EXPECT_THROW(s.sync_result_tables({&t2, &u2}), DbError);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM meta WHERE key = 'result_table:t' AND value = '1'"), 1) << "t was not rebuilt either";
    EXPECT_EQ(rows(s, "a"), (std::vector<std::string>{"a:3", "b:7"}));
}

TEST_F(ResultTables, AViewTheRebuildWouldBreakIsNamedAndNothingChanges) {
    ResultTableSpec v2 = v1_;
    v2.columns = {{"renamed", "INTEGER"}};
    v2.views.clear();
    Store s(path_);
    s.db().exec("CREATE VIEW users_own AS SELECT a FROM t");
    try {
        s.sync_result_tables({&v2});
        FAIL() << "rebuilt";
    } catch (const DbError& e) {
        EXPECT_NE(std::string(e.what()).find("view 'users_own' broken"), std::string::npos) << e.what();
    }
    EXPECT_EQ(column_list(s), (std::vector<std::string>{"job_key TEXT", "a INTEGER"}));
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM users_own"), 2);
    EXPECT_EQ(query_int(s.db(), "SELECT total FROM t_view"), 10) << "the declared view that would go is still there";
    EXPECT_EQ(query_int(s.db(), "PRAGMA legacy_alter_table"), 0) << "renaming the modern way again, after a failure";
}

TEST_F(ResultTables, AViewAnEarlierDeclarationMadeGoesWithIt) {
    ResultTableSpec v2 = v1_;
    v2.columns = {{"renamed", "INTEGER"}};
    v2.views = {{"t_renamed", "SELECT count(renamed) AS n FROM t_by_experiment"}};
    Store s(path_);
    ASSERT_EQ(s.sync_result_tables({&v2}).size(), 1u);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name = 't_view'"), 0);
    EXPECT_EQ(query_int(s.db(), "SELECT n FROM t_renamed"), 2);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM meta WHERE key = 'view:t_view'"), 0);
}

TEST_F(ResultTables, LegacyRenamingIsOnlyForTheRebuild) {
    ResultTableSpec v2 = v1_;
    v2.version = "2";
    Store s(path_);
    ASSERT_EQ(s.sync_result_tables({&v2}).size(), 1u);
    EXPECT_EQ(query_int(s.db(), "PRAGMA legacy_alter_table"), 0);
}

TEST_F(ResultTables, ATableWithoutItsStageIsAMistakeOfTheCaller) {
    ResultTableSpec v2 = v1_;
    v2.version = "2";
    v2.stage.clear();
    Store s(path_);
    EXPECT_THROW(s.sync_result_tables({&v2}), std::logic_error);
    EXPECT_EQ(rows(s, "a"), (std::vector<std::string>{"a:3", "b:7"}));
}

TEST(Experiments, AStatusNoVersionWritesIsReadAsFailedAndKeptAsWritten) {
    const testing::TempDir dir("odd_status");
    Store s((dir.path() / "r.sqlite").string());
    s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
    s.db().exec("UPDATE experiments SET status = 'archived'");
    const auto all = s.experiments();
    ASSERT_EQ(all.size(), 1u);
    EXPECT_EQ(all[0].status, RunStatus::Failed);
    EXPECT_EQ(all[0].status_text, "archived");
}

TEST_F(ResultTables, RowsAreWrittenByColumnNameWhateverTheTablesOrder) {
    ResultTableSpec u;
    u.name = "u";
    u.stage = "s";
    u.columns = {{"a", "INTEGER"}, {"b", "TEXT"}};
    Store s(path_);
    s.db().exec("CREATE TABLE u(job_key TEXT NOT NULL, b TEXT, a INTEGER)");
    FinishedJob f = job(key('c'), 1, v1_);
    f.result_table = &u;
    f.result_rows = {{std::int64_t{5}, std::string("five")}};
    s.write_batch({f}, 1);
    Statement st(s.db(), "SELECT a, b FROM u");
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.column_int(0), 5);
    EXPECT_EQ(st.column_text(1), "five");
    FinishedJob bad = f;
    bad.key = key('d');
    bad.result_rows = {{std::int64_t{5}}};
    EXPECT_THROW(s.write_batch({bad}, 1), std::logic_error) << "a row without a cell for every column";
}

TEST(Statuses, EveryWordReadsBack) {
    for (RunStatus r : {RunStatus::Queued, RunStatus::Running, RunStatus::Complete, RunStatus::Failed, RunStatus::Interrupted})
        EXPECT_EQ(run_status_from(text(r)), r);
    for (JobStatus j : {JobStatus::Done, JobStatus::Failed, JobStatus::Skipped}) EXPECT_EQ(job_status_from(text(j)), j);
    EXPECT_THROW(run_status_from("finished"), DbError);
    EXPECT_THROW(job_status_from("pending"), DbError);
}

}  // namespace
}  // namespace chromasweep::db
