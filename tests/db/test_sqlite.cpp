#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "db/sqlite.hpp"

namespace chromasweep::db {
namespace {

TEST(Sqlite, StatementsBindAndReadEveryType) {
    Database db(":memory:");
    db.exec("CREATE TABLE t(i INTEGER, d REAL, s TEXT, b BLOB, n)");
    Statement ins(db, "INSERT INTO t VALUES(?, ?, ?, ?, ?)");
    const std::uint8_t blob[] = {0, 1, 255};
    ins.bind(1, std::int64_t{1} << 40).bind(2, 2.5).bind(3, std::string_view("héllo"));
    ins.bind_blob(4, blob).bind_null(5);
    ins.run();
    Statement q(db, "SELECT i, d, s, b, n FROM t");
    ASSERT_TRUE(q.step());
    EXPECT_EQ(q.column_int(0), std::int64_t{1} << 40);
    EXPECT_EQ(q.column_double(1), 2.5);
    EXPECT_EQ(q.column_text(2), "héllo");
    EXPECT_EQ(q.column_blob(3), std::vector<std::uint8_t>({0, 1, 255}));
    EXPECT_TRUE(q.is_null(4));
    EXPECT_EQ(q.column_name(2), "s");
    EXPECT_FALSE(q.step());
}

TEST(Sqlite, ErrorsCarrySqlitesMessageAndThePath) {
    Database db(":memory:");
    try {
        db.exec("SELEKT 1");
        FAIL() << "no exception";
    } catch (const DbError& e) {
        EXPECT_NE(std::string(e.what()).find("syntax error"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(":memory:"), std::string::npos) << e.what();
    }
    EXPECT_THROW(Statement(db, "SELECT * FROM missing"), DbError);
}

TEST(Sqlite, TransactionRollsBackUnlessCommitted) {
    Database db(":memory:");
    db.exec("CREATE TABLE t(x)");
    {
        Transaction tx(db);
        db.exec("INSERT INTO t VALUES(1)");
    }
    EXPECT_EQ(query_int(db, "SELECT count(*) FROM t"), 0);
    {
        Transaction tx(db);
        db.exec("INSERT INTO t VALUES(1)");
        tx.commit();
    }
    EXPECT_EQ(query_int(db, "SELECT count(*) FROM t"), 1);
}

TEST(Sqlite, FileDatabaseUsesWriteAheadLog) {
    const auto path = std::filesystem::temp_directory_path() / "chromasweep_test_wal.sqlite";
    std::filesystem::remove(path);
    {
        Database db(path.string());
        Statement q(db, "PRAGMA journal_mode");
        ASSERT_TRUE(q.step());
        EXPECT_EQ(q.column_text(0), "wal");
    }
    std::filesystem::remove(path);
    std::filesystem::remove(path.string() + "-wal");
    std::filesystem::remove(path.string() + "-shm");
}

TEST(Sqlite, OpeningANonDatabaseFileFailsClearly) {
    const auto path = std::filesystem::temp_directory_path() / "chromasweep_test_notdb.sqlite";
    {
        std::FILE* f = std::fopen(path.c_str(), "w");
        std::fputs("this is not a database, it is a long enough line of text to fill a header", f);
        std::fclose(f);
    }
    // Opening already reads the header (the WAL pragma): the error comes from
    // the constructor, which must not leak the connection (ASan checks).
    try {
        Database db(path.string());
        db.exec("SELECT count(*) FROM sqlite_master");
        FAIL() << "no exception";
    } catch (const DbError& e) {
        EXPECT_NE(std::string(e.what()).find("not a database"), std::string::npos) << e.what();
    }
    std::filesystem::remove(path);
}

TEST(Sqlite, ReadOnlyMissingFileIsNotCreated) {
    const auto path = std::filesystem::temp_directory_path() / "chromasweep_test_missing.sqlite";
    std::filesystem::remove(path);
    OpenOptions ro;
    ro.read_only = true;
    EXPECT_THROW(Database(path.string(), ro), DbError);
    EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace chromasweep::db
