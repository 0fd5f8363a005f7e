// Result rows packed for the executor's queue (db/packed_rows.hpp): every
// cell comes back with its type and its bits, into rows reused job to job.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "db/packed_rows.hpp"

namespace chromasweep::db {
namespace {

std::uint64_t bits(double d) {
    std::uint64_t u;
    std::memcpy(&u, &d, sizeof u);
    return u;
}

// Equal as packing promises: the same type in every cell, integers and text
// equal, doubles bit for bit (so NaN payloads and -0.0 count).
void expect_same(const std::vector<Row>& want, const std::vector<Row>& got) {
    ASSERT_EQ(want.size(), got.size());
    for (std::size_t r = 0; r < want.size(); ++r) {
        ASSERT_EQ(want[r].size(), got[r].size()) << "row " << r;
        for (std::size_t c = 0; c < want[r].size(); ++c) {
            ASSERT_EQ(want[r][c].index(), got[r][c].index()) << "row " << r << " cell " << c;
            if (const auto* d = std::get_if<double>(&want[r][c])) EXPECT_EQ(bits(*d), bits(std::get<double>(got[r][c]))) << "row " << r << " cell " << c;
            else EXPECT_EQ(want[r][c], got[r][c]) << "row " << r << " cell " << c;
        }
    }
}

TEST(PackedRows, EveryCellComesBackWithItsTypeAndBits) {
    double payload;
    const std::uint64_t nan_bits = 0x7ff8000000abcdefULL;
    std::memcpy(&payload, &nan_bits, sizeof payload);
    const std::vector<Row> rows = {
        {std::int64_t{0}, std::int64_t{-1}, std::int64_t{1}, std::int64_t{63}, std::int64_t{-64}, std::int64_t{64},
         std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()},
        {0.0, -0.0, 0.1, -1e308, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::infinity(),
         -std::numeric_limits<double>::infinity(), std::nan(""), payload},
        {std::string(), std::string("RGB"), std::string(1000, 'x'), std::string("a\0b", 3)},
        {},
        {std::string("mixed"), std::int64_t{300}, 2.5},
    };
    const PackedRows p = PackedRows::pack(rows);
    EXPECT_EQ(p.rows(), rows.size());
    EXPECT_FALSE(p.empty());
    std::vector<Row> got;
    p.unpack(got);
    expect_same(rows, got);
}

TEST(PackedRows, UnpacksIntoRowsAlreadyHoldingOtherCells) {
    const std::vector<Row> a = {{std::string("long text beyond the small-string buffer"), std::int64_t{5}, 1.5}, {std::int64_t{7}}};
    const std::vector<Row> b = {{std::int64_t{9}, std::string("t"), std::string("u")}, {2.0, 3.0}, {std::string("third")}};
    std::vector<Row> reused;
    PackedRows::pack(a).unpack(reused);
    expect_same(a, reused);
    PackedRows::pack(b).unpack(reused);  // more rows, other types in each cell
    expect_same(b, reused);
    PackedRows::pack(a).unpack(reused);  // fewer again
    expect_same(a, reused);
}

TEST(PackedRows, ADetectionJobsRowsTakeAFractionOfTheirSizeAsRows) {
    // Twelve rows shaped like backproject_counts' (space, normalised, bins,
    // theta, colour, label, pixels, positives, tp, fp, fn, ap).
    std::vector<Row> rows;
    for (std::int64_t label = 1; label <= 12; ++label)
        rows.push_back({std::string("YCrCb"), std::int64_t{1}, std::int64_t{64}, 0.1, std::string("YO"), label, std::int64_t{1310720},
                        std::int64_t{9000 + label}, std::int64_t{8000}, std::int64_t{120}, std::int64_t{1000}, 0.875});
    const PackedRows p = PackedRows::pack(rows);
    const std::size_t as_rows = rows.size() * (sizeof(Row) + rows[0].size() * sizeof(Cell));
    EXPECT_LT(p.bytes() * 5, as_rows) << p.bytes() << " bytes packed, " << as_rows << " as rows";
    std::vector<Row> got;
    p.unpack(got);
    expect_same(rows, got);
}

TEST(PackedRows, TextIntoCellsAlreadyHoldingTextAndAMovedFromPackIsEmpty) {
    std::vector<Row> reused = {{std::string(200, 'a'), std::string("b")}};
    const std::vector<Row> want = {{std::string("short"), std::string(300, 'z')}};
    PackedRows p = PackedRows::pack(want);
    p.unpack(reused);
    expect_same(want, reused);
    PackedRows moved = std::move(p);
    EXPECT_TRUE(p.empty());  // NOLINT(bugprone-use-after-move): what a moved-from pack promises
    EXPECT_EQ(p.rows(), 0u);
    std::vector<Row> none = {{std::int64_t{1}}};
    p.unpack(none);
    EXPECT_TRUE(none.empty());
    EXPECT_EQ(moved.rows(), 1u);
    moved.unpack(reused);
    expect_same(want, reused);
}

TEST(PackedRows, NoRowsIsEmpty) {
    const PackedRows p = PackedRows::pack({});
    EXPECT_TRUE(p.empty());
    std::vector<Row> got = {{std::int64_t{1}}};
    p.unpack(got);
    EXPECT_TRUE(got.empty());
}

}  // namespace
}  // namespace chromasweep::db

namespace chromasweep::db {
namespace {

// Staged rows read back from a database are not trusted: damaged bytes are a
// runtime_error saying what is wrong, never a read past their end or a
// vast allocation; whole ones unpack as unpack() does.
TEST(PackedRows, StoredBytesAreReadBackWholeOrRefused) {
    const std::vector<Row> rows = {{std::string("HSV"), std::int64_t{-7}, 0.25}, {std::string("Lab"), std::int64_t{300}, -1.5}};
    const PackedRows p = PackedRows::pack(rows);
    std::vector<Row> got;
    PackedRows::unpack_stored(p.data(), got);
    expect_same(rows, got);
    const std::vector<std::uint8_t> whole(p.data().begin(), p.data().end());
    auto refused = [&](std::vector<std::uint8_t> bytes, const char* what) {
        try {
            PackedRows::unpack_stored(bytes, got);
            ADD_FAILURE() << what << ": read";
        } catch (const std::logic_error& e) {
            ADD_FAILURE() << what << ": a logic_error, as for a bug: " << e.what();
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find("stored packed result rows"), std::string::npos) << what << ": " << e.what();
        }
    };
    for (std::size_t n = 1; n < whole.size(); ++n) refused(std::vector<std::uint8_t>(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(n)), "cut short");
    std::vector<std::uint8_t> extra = whole;
    extra.push_back(0);
    refused(extra, "a byte after the last row");
    std::vector<std::uint8_t> tag = whole;
    tag[2] = 9;  // the first cell's tag (row count, cell count, tag)
    refused(tag, "an unknown tag");
    refused({0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x0f}, "a row count of 2^63");
    refused({0x01, 0xff, 0xff, 0xff, 0x0f}, "a cell count of 2^32");
    refused({0x01, 0x01, 0x02, 0xff, 0xff, 0xff, 0xff, 0x0f, 'a'}, "a text of 4 GB");
    refused({0x01, 0x01, 0x00, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x01}, "a number of more than 64 bits");
    PackedRows::unpack_stored({}, got);
    EXPECT_TRUE(got.empty()) << "no bytes: no rows";
}

}  // namespace
}  // namespace chromasweep::db
