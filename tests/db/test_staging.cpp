// A run's write path (db/staging.hpp): jobs appended to staging tables as
// they finish and merged into the key-ordered tables in sorted runs. Whatever
// the order the jobs were staged in and however the merges fell, the tables
// hold exactly what writing each job into them held; a killed run's staging
// is merged by the next read-write open; a merge that cannot finish changes
// nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "db/result_storage.hpp"
#include "db/staging.hpp"
#include "db/store.hpp"
#include "temp_dir.hpp"
#include "db/toy_jobs.hpp"

namespace chromasweep::db {
namespace {

using testing_toys::toy_job;

// A toy table: row i of a job is (space "sp" + its first byte, label i,
// bins 16, value byte i / 4); numbered (space and bins once a job) or keyed.
ResultTableSpec spec(const std::string& name, bool per_job) {
    ResultTableSpec t;
    t.name = name;
    t.stage = "s";
    t.columns = {{"space", "TEXT"}, {"label", "INTEGER"}, {"bins", "INTEGER"}, {"value", "REAL"}};
    t.key = {"label"};
    if (per_job) t.per_job = {"space", "bins"};
    t.rows_from_artifact = [](std::span<const std::uint8_t> b) {
        std::vector<Row> rows;
        for (std::size_t i = 0; i < std::min<std::size_t>(b.size(), 12); ++i)
            rows.push_back({std::string("sp") + std::to_string(b[0]), static_cast<std::int64_t>(i), std::int64_t{16}, b[i] / 4.0});
        return rows;
    };
    return t;
}

// n jobs with random keys, in a random order: most with a small artifact
// (staged), every 17th with one larger than a page (written directly), every
// 5th a view's (no artifact stored), every 23rd a failure with no rows;
// alternately into the numbered table d and the keyed table k.
std::vector<FinishedJob> jobs(int n, const ResultTableSpec& d, const ResultTableSpec& k) {
    std::mt19937_64 rng(7);
    std::vector<FinishedJob> out;
    for (int i = 0; i < n; ++i) {
        char hex[33];
        std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(rng()), static_cast<unsigned long long>(rng()));
        std::vector<std::uint8_t> bytes(i % 17 == 0 ? kLargestStagedArtifact + 100 : 3 + i % 9);
        for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
        FinishedJob f = toy_job(hex, bytes, i % 2 ? d : k, i % 5 != 0);
        if (i % 23 == 0) {
            f.status = JobStatus::Failed;
            f.error = "job " + std::to_string(i) + " failed";
            f.result_rows.clear();
            f.store_artifact = false;
        }
        f.started_at = i;
        f.seconds = i / 8.0;
        out.push_back(std::move(f));
    }
    return out;
}

// Everything a merge writes, as a scan reads it (in key order, no ORDER BY).
std::string dump(Database& db) {
    std::string out;
    for (const char* sql : {"SELECT key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id FROM jobs",
                            "SELECT job_key, type, size, checksum, hex(data) FROM artifacts", "SELECT * FROM d_jobs", "SELECT * FROM d_rows",
                            "SELECT * FROM k"}) {
        out += std::string(sql) + "\n";
        Statement st(db, sql);
        while (st.step()) {
            for (int i = 0; i < st.column_count(); ++i) out += (st.is_null(i) ? std::string("NULL") : st.column_text(i)) + "|";
            out += "\n";
        }
    }
    return out;
}

std::int64_t count(Database& db, const std::string& sql) { return query_int(db, sql).value_or(-1); }

class Staging : public ::testing::Test {
public:  // (the helpers of the later tests take it whole)
    Staging() : dir_("staging") {}
    std::string path(const char* name) { return (dir_.path() / name).string(); }
    // A database with the two tables, each job written into it in turn (a
    // batch of one, staged and merged at once): what the tables should hold.
    std::string reference() {
        Store s(path("reference.sqlite"));
        s.ensure_result_table(d_);
        s.ensure_result_table(k_);
        for (const FinishedJob& f : jobs_) s.write_batch({f}, 1);
        return dump(s.db());
    }
    testing::TempDir dir_;
    ResultTableSpec d_ = spec("d", true), k_ = spec("k", false);
    std::vector<FinishedJob> jobs_ = jobs(600, d_, k_);
};

TEST_F(Staging, RowsPackedForTheQueueAreStoredAsTheRowsThemselves) {
    const std::string want = reference();
    Store s(path("packed.sqlite"));
    s.ensure_result_table(d_);
    s.ensure_result_table(k_);
    std::vector<FinishedJob> batch;
    std::size_t packed = 0;
    for (std::size_t i = 0; i < jobs_.size(); ++i) {
        FinishedJob f = jobs_[i];
        if (i % 3 != 0 && !f.result_rows.empty()) {  // most packed, some not, in the same batches
            f.packed_rows = PackedRows::pack(f.result_rows);
            f.result_rows.clear();
            ++packed;
        }
        batch.push_back(std::move(f));
        if (batch.size() == 50) {
            s.stage_batch(batch, 1);
            batch.clear();
        }
    }
    s.stage_batch(batch, 1);
    s.merge_staged(true);
    EXPECT_GT(packed, 300u);
    EXPECT_EQ(dump(s.db()), want);
}

TEST_F(Staging, AJobWithItsRowsBothPackedAndNotIsRefusedAndNothingIsStaged) {
    Store s(path("both.sqlite"));
    s.ensure_result_table(d_);
    FinishedJob f = jobs_[1];
    ASSERT_FALSE(f.result_rows.empty());
    f.packed_rows = PackedRows::pack(f.result_rows);
    try {
        s.stage_batch({jobs_[3], f}, 1);
        FAIL() << "staged";
    } catch (const std::logic_error& e) {
        EXPECT_NE(std::string(e.what()).find("both packed and not"), std::string::npos) << e.what();
    }
    EXPECT_EQ(s.staged_jobs(), 0);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM sqlite_master WHERE name LIKE '%\\_\\_staged' ESCAPE '\\' OR name LIKE '%\\_\\_packed' ESCAPE '\\'"), 0)
        << "the batch's transaction rolled back, the staging tables with it";
}

TEST_F(Staging, InAnyOrderAndAnyRunsOfMergesTheTablesHoldWhatWritingEachJobHeld) {
    const std::string want = reference();
    ASSERT_NE(want.find("|failed|"), std::string::npos);
    ASSERT_GT(std::count(want.begin(), want.end(), '\n'), 600 + 2 * 300) << "jobs, artifacts and rows of both tables";
    for (int every : {1, 5, 1000}) {
        const std::string p = path(("merged_every_" + std::to_string(every) + ".sqlite").c_str());
        Store s(p);
        s.ensure_result_table(d_);
        s.ensure_result_table(k_);
        std::vector<FinishedJob> order = jobs_;
        std::reverse(order.begin(), order.end());
        std::vector<FinishedJob> batch;
        int batches = 0;
        std::int64_t staged = 0;
        for (std::size_t i = 0; i < order.size(); ++i) {
            batch.push_back(order[i]);
            staged += order[i].store_artifact && order[i].artifact.size() > kLargestStagedArtifact ? 0 : 1;
            if (batch.size() == 37 || i + 1 == order.size()) {
                s.stage_batch(batch, 1);
                batch.clear();
                EXPECT_EQ(s.staged_jobs(), staged);
                if (++batches % every == 0) {
                    s.merge_staged(false);
                    staged = 0;
                    EXPECT_TRUE(has_staging(s.db())) << "kept until the run's last merge";
                }
            }
        }
        const auto staging_pages =
            count(s.db(), "SELECT count(*) FROM dbstat WHERE name LIKE '%\\_\\_staged' ESCAPE '\\' OR name LIKE '%\\_\\_packed' ESCAPE '\\'");
        s.merge_staged(true);
        EXPECT_EQ(s.staged_jobs(), 0);
        EXPECT_FALSE(has_staging(s.db())) << "every " << every;
        EXPECT_EQ(dump(s.db()), want) << "merged every " << every << " batches";
        // The staging tables were emptied before the tables grew: their
        // pages are the ones the rows took, and few are left free.
        // (Measured: 11 free of the 78 the staging held, merged once; left
        // in the staging tables, all 78 would be. The dropped tables' own
        // root pages are 4 of the free ones.)
        const auto free_pages = count(s.db(), "PRAGMA freelist_count");
        EXPECT_LT(free_pages, 6 + staging_pages / 4) << "of the " << staging_pages << " pages the staging held, every " << every;
    }
}

TEST_F(Staging, StagedJobsAreNotInTheTablesUntilMergedExceptThoseWrittenDirectly) {
    Store s(path("s.sqlite"));
    s.ensure_result_table(d_);
    s.ensure_result_table(k_);
    s.stage_batch(jobs_, 1);
    const auto direct = std::count_if(jobs_.begin(), jobs_.end(), [](const FinishedJob& f) { return f.store_artifact && f.artifact.size() > kLargestStagedArtifact; });
    ASSERT_GT(direct, 10);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs"), direct) << "a large artifact's job goes straight to the tables";
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM artifacts"), direct);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs__staged"), static_cast<std::int64_t>(jobs_.size()) - direct);
    auto first = [&](bool large) {
        return *std::find_if(jobs_.begin(), jobs_.end(), [&](const FinishedJob& f) {
            return f.store_artifact && (f.artifact.size() > kLargestStagedArtifact) == large;
        });
    };
    const FinishedJob large = first(true), small = first(false);
    EXPECT_EQ(s.read_artifact(large.key), large.artifact);
    EXPECT_FALSE(s.read_artifact(small.key).has_value());
    s.merge_staged(true);
    EXPECT_EQ(s.read_artifact(small.key), small.artifact);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs"), static_cast<std::int64_t>(jobs_.size()));
}

TEST_F(Staging, AJobStagedTwiceKeepsItsLastRowArtifactAndRowsOnly) {
    Store s(path("twice.sqlite"));
    s.ensure_result_table(d_);
    const std::string key(32, 'c');
    FinishedJob first = toy_job(key, {1, 2, 3, 4, 5}, d_), second = toy_job(key, {9, 8}, d_);
    first.reason = "new";
    second.reason = "interrupted";
    s.stage_batch({first}, 1);
    s.stage_batch({second}, 2);
    s.merge_staged(true);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs"), 1);
    Statement j(s.db(), "SELECT reason, run_id FROM jobs");
    ASSERT_TRUE(j.step());
    EXPECT_EQ(j.column_text(0), "interrupted");
    EXPECT_EQ(j.column_int(1), 2);
    EXPECT_EQ(s.read_artifact(key), second.artifact);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM d"), 2) << "the second run's two rows, not the first's five";
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM d WHERE space = 'sp9'"), 2);
}

TEST_F(Staging, AJobThatFailedTheSecondTimeKeepsNoArtifact) {
    Store s(path("failed_twice.sqlite"));
    s.ensure_result_table(d_);
    const std::string key(32, 'e');
    FinishedJob first = toy_job(key, {1, 2, 3}, d_), second = toy_job(key, {}, d_, false);
    second.status = JobStatus::Failed;
    second.error = "it failed";
    s.stage_batch({first}, 1);
    s.stage_batch({second}, 2);
    s.merge_staged(true);
    EXPECT_FALSE(s.read_artifact(key).has_value()) << "as writing it twice left it: the second row's REPLACE took the artifact";
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs WHERE status = 'failed'"), 1);
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM d"), 0);
}

TEST_F(Staging, RowsTheTablesKeyWouldRefuseAreRefusedWhenStagedNotWhenMerged) {
    const std::string p = path("bad_rows.sqlite");
    {
        Store s(p);
        s.ensure_result_table(d_);
        s.stage_batch({jobs_[1]}, 1);
        FinishedJob twice = toy_job(std::string(32, 'f'), {4, 5, 6}, d_);
        twice.result_rows[1] = twice.result_rows[0];  // two rows with label 0
        FinishedJob nan = toy_job(std::string(32, 'a'), {4, 5, 6}, d_);
        nan.result_rows[2][1] = std::nan("");  // no label
        // The first and the last of twelve rows with one label, the others
        // in descending order (the check sorts them: not only neighbours).
        FinishedJob far = toy_job(std::string(32, 'b'), {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, d_);
        for (std::size_t i = 0; i < far.result_rows.size(); ++i) far.result_rows[i][1] = static_cast<std::int64_t>(20 - i);
        far.result_rows.back()[1] = far.result_rows.front()[1];
        for (const FinishedJob* b : {&twice, &nan, &far}) {
            const FinishedJob& bad = *b;
            try {
                s.stage_batch({jobs_[3], bad}, 1);
                ADD_FAILURE() << "staged " << bad.key;
            } catch (const std::logic_error& e) {
                EXPECT_NE(std::string(e.what()).find("job " + bad.key), std::string::npos) << e.what();
                if (b != &nan) {
                    EXPECT_NE(std::string(e.what()).find("have the same key"), std::string::npos) << e.what();
                }
            }
        }
        EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs__staged"), 1) << "the refused batches staged nothing";
    }
    Store s(p);  // the next open merges what was staged
    EXPECT_FALSE(has_staging(s.db()));
    EXPECT_EQ(count(s.db(), "SELECT count(*) FROM jobs"), 1);
}

TEST_F(Staging, AKilledRunsStagedJobsAreMergedByTheNextReadWriteOpenAndReadersDoWithout) {
    const std::string want = reference();
    const std::string p = path("killed.sqlite");
    {
        Store s(p);
        s.ensure_result_table(d_);
        s.ensure_result_table(k_);
        s.stage_batch(std::vector<FinishedJob>(jobs_.begin(), jobs_.begin() + 300), 1);
        s.merge_staged(false);
        s.stage_batch(std::vector<FinishedJob>(jobs_.begin() + 300, jobs_.end()), 1);
        // Gone without its last merge, as after a kill.
    }
    {
        Store r(p, Store::Mode::ReadOnly);
        EXPECT_TRUE(has_staging(r.db()));
        EXPECT_LT(count(r.db(), "SELECT count(*) FROM jobs"), 320) << "a reader sees what the merges committed";
    }
    Store s(p);
    EXPECT_FALSE(has_staging(s.db()));
    EXPECT_EQ(dump(s.db()), want);
}

TEST_F(Staging, AMergeThatCannotFinishChangesNothingAndSaysWhy) {
    const std::string p = path("no_table.sqlite");
    {
        Store s(p);
        s.ensure_result_table(d_);
        s.ensure_result_table(k_);
        s.stage_batch(jobs_, 1);
        // Damage: a result table gone while its rows are staged.
        drop_storage(s.db(), "k");
    }
    std::int64_t direct_rows = 0;
    for (const FinishedJob& f : jobs_)
        if (f.result_table == &d_ && f.store_artifact && f.artifact.size() > kLargestStagedArtifact) direct_rows += static_cast<std::int64_t>(f.result_rows.size());
    ASSERT_GT(direct_rows, 0);
    Database raw(p);
    const auto staged = count(raw, "SELECT count(*) FROM jobs__staged"), rows = count(raw, "SELECT count(*) FROM k__packed");
    const auto stored = count(raw, "SELECT count(*) FROM jobs");
    ASSERT_GT(rows, 0);
    try {
        Store s(p);
        ADD_FAILURE() << "opened";
    } catch (const DbError& e) {
        const std::string w = e.what();
        EXPECT_NE(w.find(p), std::string::npos) << w;
        EXPECT_NE(w.find("rows of k are staged"), std::string::npos) << w;
        EXPECT_NE(w.find("k__packed"), std::string::npos) << "says what to drop to discard them: " << w;
        EXPECT_NE(w.find("nothing was changed"), std::string::npos) << w;
    }
    EXPECT_EQ(count(raw, "SELECT count(*) FROM jobs__staged"), staged);
    EXPECT_EQ(count(raw, "SELECT count(*) FROM k__packed"), rows);
    EXPECT_EQ(count(raw, "SELECT count(*) FROM jobs"), stored);
    EXPECT_EQ(count(raw, "SELECT count(*) FROM d"), direct_rows) << "only the rows of jobs written directly";
}

}  // namespace
}  // namespace chromasweep::db

namespace chromasweep::db {
namespace {

// What an earlier build staged, a row a row (<table>__staged: staged_job,
// job_key, then the table's columns), made here from the packed staging of
// the same jobs.
// Only the jobs staged at or before staged_job `upto` (all: -1); the rest stay packed.
void restage_row_by_row(Database& db, const ResultTableSpec& t, std::int64_t upto = -1) {
    std::string cols, marks;
    for (const auto& c : t.columns) cols += ", " + c.name, marks += ", ?";
    std::string create = "CREATE TABLE " + t.name + "__staged(staged_job INTEGER NOT NULL, job_key TEXT NOT NULL";
    for (const auto& c : t.columns) create += ", " + c.name + " " + c.type;
    db.exec(create + ")");
    Statement ins(db, "INSERT INTO " + t.name + "__staged(staged_job, job_key" + cols + ") VALUES(?, ?" + marks + ")");
    Statement st(db, "SELECT staged_job, job_key, packed_rows FROM " + t.name + "__packed WHERE ?1 < 0 OR staged_job <= ?1 ORDER BY rowid");
    st.bind(1, upto);
    std::vector<Row> rows;
    while (st.step()) {
        PackedRows::unpack_stored(st.column_blob_view(2), rows);
        for (const Row& r : rows) {
            ins.bind(1, st.column_int(0)).bind(2, st.column_text(1));
            for (std::size_t i = 0; i < r.size(); ++i) {
                if (const auto* n = std::get_if<std::int64_t>(&r[i])) ins.bind(static_cast<int>(i) + 3, *n);
                else if (const auto* d = std::get_if<double>(&r[i])) ins.bind(static_cast<int>(i) + 3, *d);
                else ins.bind(static_cast<int>(i) + 3, std::get<std::string>(r[i]));
            }
            ins.run();
        }
    }
    if (upto < 0) db.exec("DROP TABLE " + t.name + "__packed");
    else {
        Statement drop(db, "DELETE FROM " + t.name + "__packed WHERE staged_job <= ?");
        drop.bind(1, upto).run();
    }
}

TEST_F(Staging, AKilledRunOfAnEarlierBuildWhichStagedRowByRowIsMergedAsEver) {
    const std::string want = reference();
    const std::string p = path("row_by_row.sqlite");
    std::int64_t rows = 0;
    {
        Store s(p);
        s.ensure_result_table(d_);
        s.ensure_result_table(k_);
        s.stage_batch(std::vector<FinishedJob>(jobs_.begin(), jobs_.begin() + 250), 1);
        s.merge_staged(false);
        s.stage_batch(std::vector<FinishedJob>(jobs_.begin() + 250, jobs_.end()), 1);
        restage_row_by_row(s.db(), d_);
        restage_row_by_row(s.db(), k_);
        rows = count(s.db(), "SELECT count(*) FROM d__staged") + count(s.db(), "SELECT count(*) FROM k__staged");
        EXPECT_EQ(count(s.db(), "SELECT count(*) FROM sqlite_master WHERE name LIKE '%\\_\\_packed' ESCAPE '\\'"), 0);
    }
    ASSERT_GT(rows, 1000);
    Store s(p);
    EXPECT_FALSE(has_staging(s.db()));
    EXPECT_EQ(dump(s.db()), want);
}

TEST_F(Staging, RowsStagedBothWaysAtOnceAreMergedTogether) {
    const std::string want = reference();
    const std::string p = path("both_ways.sqlite");
    {
        Store s(p);
        s.ensure_result_table(d_);
        s.ensure_result_table(k_);
        s.stage_batch(jobs_, 1);
        const std::int64_t middle = count(s.db(), "SELECT max(rowid) / 2 FROM jobs__staged");
        restage_row_by_row(s.db(), d_, middle);
        restage_row_by_row(s.db(), k_, middle);
        for (const char* t : {"d__staged", "k__staged", "d__packed", "k__packed"}) ASSERT_GT(count(s.db(), std::string("SELECT count(*) FROM ") + t), 10) << t;
    }
    Store s(p);
    EXPECT_FALSE(has_staging(s.db()));
    EXPECT_EQ(dump(s.db()), want);
}

// Every job staged into `file`, then `damage` done to the first blob of
// `table` (given the job's key); each of two opens refuses to merge, naming
// the job, the table and `says`, and changes nothing.
template <class Damage>
void expect_damage_refused(Staging& f, const char* file, const std::string& table, const std::string& says, Damage damage) {
    const std::string p = f.path(file);
    std::string key;
    {
        Store s(p);
        s.ensure_result_table(f.d_);
        s.ensure_result_table(f.k_);
        s.stage_batch(f.jobs_, 1);
        Statement first(s.db(), "SELECT job_key FROM " + table + " ORDER BY rowid LIMIT 1");
        ASSERT_TRUE(first.step());
        key = first.column_text(0);
        damage(s.db(), key);
    }
    Database raw(p);
    const auto staged = count(raw, "SELECT count(*) FROM jobs__staged"), packed = count(raw, "SELECT count(*) FROM " + table);
    const auto stored = count(raw, "SELECT count(*) FROM jobs");
    for (int attempt = 0; attempt < 2; ++attempt) {
        try {
            Store s(p);
            ADD_FAILURE() << "opened";
        } catch (const DbError& e) {
            const std::string w = e.what();
            EXPECT_NE(w.find("job " + key), std::string::npos) << w;
            EXPECT_NE(w.find(table), std::string::npos) << w;
            EXPECT_NE(w.find(says), std::string::npos) << w;
            EXPECT_NE(w.find("nothing was changed"), std::string::npos) << w;
        }
        EXPECT_EQ(count(raw, "SELECT count(*) FROM jobs__staged"), staged) << "attempt " << attempt;
        EXPECT_EQ(count(raw, "SELECT count(*) FROM " + table), packed);
        EXPECT_EQ(count(raw, "SELECT count(*) FROM jobs"), stored);
    }
}

TEST_F(Staging, RowsThatDoNotFitTheirTableStopTheMergeNamingTheJobAndChangeNothing) {
    // Damage that still reads as packed rows: three cells a row for the table's four columns.
    expect_damage_refused(*this, "misfit.sqlite", "d__packed", "3 cells for 4 columns", [](Database& db, const std::string& key) {
        const PackedRows three = PackedRows::pack(std::vector<Row>{{std::string("sp1"), std::int64_t{0}, std::int64_t{16}}});
        Statement set(db, "UPDATE d__packed SET packed_rows = ? WHERE job_key = ?");
        set.bind_blob(1, three.data()).bind(2, key).run();
    });
}

TEST_F(Staging, RowsGivenOutOfKeyOrderAreStagedInKeyOrderAndStoredAsInOrder) {
    const std::string want = reference();
    Store s(path("reversed.sqlite"));
    s.ensure_result_table(d_);
    s.ensure_result_table(k_);
    std::vector<FinishedJob> reversed = jobs_;
    std::size_t turned = 0;
    for (FinishedJob& f : reversed)
        if (f.result_rows.size() > 1) std::reverse(f.result_rows.begin(), f.result_rows.end()), ++turned;
    ASSERT_GT(turned, 300u);
    s.stage_batch(reversed, 1);
    // Each blob holds its rows in key order (label ascending).
    Statement st(s.db(), "SELECT job_key, packed_rows FROM d__packed");
    std::vector<Row> rows;
    int blobs = 0;
    while (st.step()) {
        PackedRows::unpack_stored(st.column_blob_view(1), rows);
        for (std::size_t i = 1; i < rows.size(); ++i) ASSERT_LT(std::get<std::int64_t>(rows[i - 1][1]), std::get<std::int64_t>(rows[i][1])) << st.column_text(0);
        ++blobs;
    }
    EXPECT_GT(blobs, 100);
    s.merge_staged(true);
    EXPECT_EQ(dump(s.db()), want);
}

TEST_F(Staging, StagedRowsThatCannotBeReadStopTheMergeNamingTheJobAndChangeNothing) {
    // Damage: one job's rows cut short (their row count says 12, one row follows).
    expect_damage_refused(*this, "damaged.sqlite", "k__packed", "they end inside", [](Database& db, const std::string& key) {
        Statement cut(db, "UPDATE k__packed SET packed_rows = substr(packed_rows, 1, 9) WHERE job_key = ?");
        cut.bind(1, key).run();
    });
}

}  // namespace
}  // namespace chromasweep::db
