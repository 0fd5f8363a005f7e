#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include <filesystem>

#include "db/store.hpp"

namespace chromasweep::db {
namespace {

namespace fs = std::filesystem;

fs::path temp_db(const char* name) {
    const fs::path p = fs::temp_directory_path() / (std::string("chromasweep_store_") + std::to_string(::getpid()) + "_" + name);
    fs::remove(p);
    return p;
}

TEST(Store, NewDatabaseGetsTheCurrentSchema) {
    const auto p = temp_db("new.sqlite");
    Store s(p.string());
    EXPECT_EQ(s.schema_version(), current_schema_version());
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name IN ('jobs','artifacts','experiments','runs','experiment_jobs')"), 5);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND tbl_name = 'experiment_jobs'"), 0)
        << "the membership has no index by key (version 3)";
    fs::remove(p);
}

TEST(Store, AMembershipGivingANodesCoordinatesTwiceIsRefused) {
    const auto p = temp_db("twice.sqlite");
    Store s(p.string());
    const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Queued);
    const std::string a(32, 'a'), b(32, 'b');
    s.replace_membership(e.id, {{"n", "{\"x\":1}", a, "s"}, {"m", "{\"x\":1}", a, "s"}});
    try {
        s.replace_membership(e.id, {{"n", "{\"x\":2}", a, "s"}, {"n", "{\"x\":1}", a, "s"}, {"n", "{\"x\":1}", b, "s"}});
        ADD_FAILURE() << "replaced";
    } catch (const DbError& err) {
        EXPECT_NE(std::string(err.what()).find("gives node n at {\"x\":1} twice (jobs " + a + " and " + b + ")"), std::string::npos) << err.what();
    }
    EXPECT_EQ(s.membership(e.id).size(), 2u) << "the membership as it was";
    EXPECT_EQ(s.membership(e.id).count("m\n{\"x\":1}"), 1u);
    fs::remove(p);
}

TEST(Store, MigratesForwardKeepingData) {
    const auto p = temp_db("migrate.sqlite");
    {
        Store s(p.string());
        s.upsert_experiment("old", "{}", "m.json", "/", RunStatus::Complete);
    }
    // Schema 1 as it was made by the first version, then this build's steps and one more.
    {
        Database raw(p.string());
        raw.exec("DROP VIEW detectability_confidence; DROP VIEW discriminability_confidence; DROP VIEW search_confidence; DROP TABLE rankings; "
                 "CREATE INDEX experiment_jobs_by_key ON experiment_jobs(job_key); UPDATE meta SET value = '1' WHERE key = 'schema_version'");
    }
    std::vector<Migration> next = schema_migrations();
    const int last = current_schema_version();
    next.push_back({last, "ALTER TABLE experiments ADD COLUMN owner TEXT NOT NULL DEFAULT 'nobody';"});
    Store s(p.string(), Store::Mode::ReadWrite, next);
    EXPECT_EQ(s.schema_version(), last + 1);
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name = 'rankings'"), 1);  // version 1 -> 2 ran too
    EXPECT_EQ(query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name = 'experiment_jobs_by_key'"), 0);  // and 2 -> 3
    Statement st(s.db(), "SELECT name, owner FROM experiments");
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.column_text(0), "old");
    EXPECT_EQ(st.column_text(1), "nobody");
    fs::remove(p);
}

TEST(Store, NewerSchemaIsRefusedAndLeftAlone) {
    const auto p = temp_db("newer.sqlite");
    {
        Store s(p.string());
        s.db().exec("UPDATE meta SET value='99' WHERE key='schema_version'");
    }
    try {
        Store s(p.string());
        FAIL() << "opened";
    } catch (const DbError& e) {
        EXPECT_NE(std::string(e.what()).find("newer chromasweep (schema version 99"), std::string::npos) << e.what();
    }
    Database raw(p.string());
    EXPECT_EQ(query_int(raw, "SELECT CAST(value AS INTEGER) FROM meta WHERE key='schema_version'"), 99);
    fs::remove(p);
}

TEST(Store, ForeignSqliteDatabaseIsRefused) {
    const auto p = temp_db("foreign.sqlite");
    {
        Database d(p.string());
        d.exec("CREATE TABLE photos(x)");
    }
    EXPECT_THROW(Store(p.string()), DbError);
    Database d(p.string());
    EXPECT_EQ(query_int(d, "SELECT count(*) FROM sqlite_master WHERE name='jobs'"), 0);
    fs::remove(p);
}

TEST(Store, ArtifactsRoundTripAndCorruptionIsDetected) {
    const auto p = temp_db("art.sqlite");
    Store s(p.string());
    FinishedJob f;
    f.key = "00112233445566778899aabbccddeeff";
    f.stage = "x";
    f.version = "1";
    f.params = "{}";
    f.inputs = "[]";
    f.status = JobStatus::Done;
    f.reason = "new";
    f.artifact = {1, 2, 3, 4, 5};
    f.artifact_type = "T";
    f.store_artifact = true;
    s.write_batch({f}, 1);
    EXPECT_EQ(s.read_artifact(f.key), f.artifact);
    EXPECT_EQ(s.read_artifact("ffffffffffffffffffffffffffffffff"), std::nullopt);
    s.db().exec("UPDATE artifacts SET data = x'0102030406'");
    EXPECT_THROW(s.read_artifact(f.key), CorruptArtifact);
    fs::remove(p);
}

TEST(Store, GcKeepsReferencedJobs) {
    const auto p = temp_db("gc.sqlite");
    Store s(p.string());
    const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
    std::vector<FinishedJob> batch(2);
    for (int i = 0; i < 2; ++i) {
        batch[i].key = std::string(31, '0') + std::to_string(i);
        batch[i].stage = "x", batch[i].version = "1", batch[i].params = "{}", batch[i].inputs = "[]";
        batch[i].status = JobStatus::Done, batch[i].reason = "new";
    }
    s.write_batch(batch, 1);
    s.replace_membership(e.id, {{"n", "{}", batch[0].key, "x"}});
    EXPECT_EQ(s.gc(), 1);
    EXPECT_TRUE(s.job_state(batch[0].key));
    EXPECT_FALSE(s.job_state(batch[1].key));
    const JobIndex index = s.job_index();
    EXPECT_EQ(index.size(), 1u);
    ASSERT_TRUE(index.find(key_bytes(batch[0].key)));
    EXPECT_EQ(index.find(key_bytes(batch[0].key))->status, JobStatus::Done);
    EXPECT_FALSE(index.find(key_bytes(batch[0].key))->has_artifact);
    EXPECT_FALSE(index.find(key_bytes(batch[1].key)));
    fs::remove(p);
}

TEST(Store, JobIndexKnowsEveryJobsStatusAndArtifactAndMembershipDigestIsOrderFree) {
    const auto p = temp_db("index.sqlite");
    Store s(p.string());
    const auto e = s.upsert_experiment("e", "{}", "m.json", "/", RunStatus::Complete);
    std::vector<FinishedJob> batch(300);
    for (int i = 0; i < 300; ++i) {
        char hex[33];
        std::snprintf(hex, sizeof hex, "%08x%024x", static_cast<unsigned>(i * 2654435761u), i);
        batch[i].key = hex;
        batch[i].stage = "x", batch[i].version = "1", batch[i].params = "{}", batch[i].inputs = "[]";
        batch[i].status = i % 7 == 0 ? JobStatus::Failed : JobStatus::Done, batch[i].reason = "new";
        if (i % 3 == 0) batch[i].artifact = {1, 2, 3}, batch[i].artifact_type = "T", batch[i].store_artifact = true;
    }
    s.write_batch(batch, 1);
    const JobIndex index = s.job_index();
    ASSERT_EQ(index.size(), 300u);
    for (const FinishedJob& f : batch) {
        const CachedJob* c = index.find(key_bytes(f.key));
        ASSERT_TRUE(c) << f.key;
        EXPECT_EQ(c->status, f.status);
        EXPECT_EQ(c->has_artifact, f.store_artifact) << f.key;
        const auto full = s.job_state(f.key);
        ASSERT_TRUE(full);
        EXPECT_EQ(full->has_artifact, f.store_artifact);
        EXPECT_EQ(full->stage, "x");
    }
    EXPECT_FALSE(index.find(key_bytes(std::string(32, 'f'))));
    EXPECT_THROW(key_bytes("not a key"), DbError);
    // The digest is the sum of the rows' hashes, whatever order they were written in.
    std::vector<MembershipRow> rows;
    std::uint64_t sum = 0;
    for (const FinishedJob& f : batch) {
        rows.push_back({"n", "{\"i\":" + f.key.substr(24) + "}", f.key, "x"});
        sum += membership_row_hash(rows.back().node, rows.back().coords, rows.back().key, rows.back().stage);
    }
    s.replace_membership(e.id, rows);
    EXPECT_EQ(s.membership_digest(e.id), std::make_pair(sum, std::int64_t{300}));
    std::reverse(rows.begin(), rows.end());
    rows.pop_back();
    s.replace_membership(e.id, rows);
    EXPECT_NE(s.membership_digest(e.id).first, sum);
    EXPECT_EQ(s.membership_digest(e.id).second, 299);
    // Length-prefixed: moving a character between fields changes the hash.
    EXPECT_NE(membership_row_hash("ab", "c", "k", "s"), membership_row_hash("a", "bc", "k", "s"));
    fs::remove(p);
}

}  // namespace
}  // namespace chromasweep::db
