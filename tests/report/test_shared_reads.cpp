// The report's reads in key order (pipeline/report/shared_reads.hpp) give
// what SQL over the views gives: every detection cell, every node's jobs,
// the detectability_by_colour rows. Checked on a copy of the fixture
// database with two memberships added that the merge must handle: a
// backproject job that a second node shares and a membership whose job
// has no row yet (pending). And the mean those reads use does not depend
// on the order its values come in.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "db/sqlite.hpp"
#include "pipeline/report/measures.hpp"
#include "pipeline/report/shared_reads.hpp"
#include "registry/fixture.hpp"

namespace chromasweep::report {
namespace {

using testing::TempDir;

double nullable(const db::Statement& st, int i) { return st.is_null(i) ? std::nan("") : st.column_double(i); }

// Equal, NaN to NaN; else within a few ulps (the views sum in double, in
// their own order).
void expect_close(double got, double want, const std::string& what) {
    if (std::isnan(want)) {
        EXPECT_TRUE(std::isnan(got)) << what << ": " << got << " where SQL has NULL";
        return;
    }
    EXPECT_NEAR(got, want, 1e-14 * std::max(1.0, std::fabs(want))) << what;
}

class SharedReadsTest : public ::testing::Test {
protected:
    SharedReadsTest() : dir_("shared-reads"), path_(testing::previous_version_copy(dir_)), db_(path_) {
        // A second node sharing one backproject job (its rows count in both
        // nodes), and a membership of a job not yet run.
        db_.exec("INSERT INTO experiment_jobs(experiment_id, node, coords, job_key, stage) SELECT experiment_id, 'again', coords, job_key, stage "
                 "FROM experiment_jobs WHERE node = 'backproject' ORDER BY job_key LIMIT 1");
        db_.exec("INSERT INTO experiment_jobs(experiment_id, node, coords, job_key, stage) VALUES(1, 'backproject', '{\"later\":1}', "
                 "'ffffffffffffffffffffffffffffffff', 'backproject')");
    }
    TempDir dir_;
    std::string path_;
    db::Database db_;
};

TEST_F(SharedReadsTest, MembersAreEveryMembershipInKeyOrder) {
    const Members m = read_members(db_, "fixture");
    db::Statement st(db_, "SELECT count(*) FROM experiment_jobs");
    ASSERT_TRUE(st.step());
    ASSERT_EQ(static_cast<std::int64_t>(m.rows.size()), st.column_int(0));
    EXPECT_TRUE(std::is_sorted(m.rows.begin(), m.rows.end(), [&m](const Members::Row& a, const Members::Row& b) { return m.key(a) < m.key(b); }));
    EXPECT_TRUE(std::is_sorted(m.nodes.begin(), m.nodes.end()));
    EXPECT_EQ(std::count(m.nodes.begin(), m.nodes.end(), "again"), 1);
    const Members one = read_members(db_, "fixture", {"again", "", nullptr});
    ASSERT_EQ(one.rows.size(), 1u);
    EXPECT_EQ(one.nodes, std::vector<std::string>{"again"});
    EXPECT_EQ(one.stages, std::vector<std::string>{"backproject"});
    EXPECT_TRUE(read_members(db_, "no such experiment").rows.empty());
    // By stage, with units: each membership's unit is what the function made of its coordinates.
    const Members units = read_members(db_, std::int64_t{1}, {"", "backproject", [](std::string_view coords) { return std::to_string(coords.size()); }});
    db::Statement by_stage(db_, "SELECT count(*), count(DISTINCT length(coords)) FROM experiment_jobs WHERE stage = 'backproject'");
    ASSERT_TRUE(by_stage.step());
    EXPECT_EQ(static_cast<std::int64_t>(units.rows.size()), by_stage.column_int(0));
    EXPECT_EQ(static_cast<std::int64_t>(units.units.size()), by_stage.column_int(1));
    for (const Members::Row& r : units.rows) {
        db::Statement coords(db_, "SELECT length(coords) FROM experiment_jobs WHERE job_key = ? AND node = ?");
        coords.bind(1, std::string(units.key(r))).bind(2, units.nodes[static_cast<std::size_t>(r.node)]);
        ASSERT_TRUE(coords.step());
        EXPECT_EQ(units.units.at(static_cast<std::size_t>(r.unit)), std::to_string(coords.column_int(0)));
    }
}

TEST_F(SharedReadsTest, DetectionCellsAreTheViewsSums) {
    SharedReads reads(db_, "fixture");
    const std::vector<DetectionCell>& cells = reads.detection_cells();
    db::Statement st(db_,
                     "SELECT node, theta, space, normalised, bins, colour, count(*), sum(tp), sum(fp), sum(fn), avg(ap), "
                     "avg(CASE WHEN tp + fn > 0 THEN CAST(tp AS REAL) / (tp + fn) END), "
                     "avg(CASE WHEN tp + fp > 0 THEN CAST(tp AS REAL) / (tp + fp) END), "
                     "avg(CASE WHEN tp + fp > 0 THEN CAST(tp AS REAL) / (tp + fp) ELSE 0 END), "
                     "avg(CASE WHEN 2 * tp + fp + fn > 0 THEN 2.0 * tp / (2 * tp + fp + fn) END), "
                     "avg(CASE WHEN 2 * tp + fp + fn > 0 THEN 2.0 * tp / (2 * tp + fp + fn) ELSE 0 END), "
                     "max(CASE WHEN positives > 0 THEN tp END) "
                     "FROM backproject_counts_by_experiment WHERE experiment = 'fixture' "
                     "GROUP BY node, theta, space, normalised, bins, colour ORDER BY node, theta, space, normalised, bins, colour");
    std::size_t i = 0;
    bool shared_node = false;
    for (; st.step(); ++i) {
        ASSERT_LT(i, cells.size());
        const DetectionCell& c = cells[i];
        const std::string at = st.column_text(0) + " " + st.column_text(2) + " " + st.column_text(4) + " " + st.column_text(5);
        ASSERT_EQ(c.node, st.column_text(0)) << at;
        EXPECT_EQ(c.theta, st.column_double(1)) << at;
        EXPECT_EQ(c.space, st.column_text(2)) << at;
        EXPECT_EQ(c.normalised, st.column_int(3) != 0) << at;
        EXPECT_EQ(c.bins, st.column_int(4)) << at;
        EXPECT_EQ(c.colour, st.column_text(5)) << at;
        EXPECT_EQ(c.images, st.column_int(6)) << at;
        EXPECT_EQ(c.tp, st.column_int(7)) << at;
        EXPECT_EQ(c.fp, st.column_int(8)) << at;
        EXPECT_EQ(c.fn, st.column_int(9)) << at;
        expect_close(c.ap.get(), nullable(st, 10), at + " ap");
        expect_close(c.recall.get(), nullable(st, 11), at + " recall");
        expect_close(c.precision.get(), nullable(st, 12), at + " precision");
        expect_close(c.precision0.get(), nullable(st, 13), at + " precision0");
        expect_close(c.f.get(), nullable(st, 14), at + " f");
        expect_close(c.f0.get(), nullable(st, 15), at + " f0");
        EXPECT_EQ(c.best_tp, st.is_null(16) ? -1 : st.column_int(16)) << at;
        if (c.best_tp >= 0) {
            // The smallest key among the images with the most found.
            db::Statement best(db_, "SELECT min(job_key) FROM backproject_counts_by_experiment WHERE experiment = 'fixture' AND node = ? AND theta = ? "
                                    "AND space = ? AND normalised = ? AND bins = ? AND colour = ? AND positives > 0 AND tp = ?");
            best.bind(1, c.node).bind(2, c.theta).bind(3, c.space).bind(4, std::int64_t{c.normalised}).bind(5, c.bins).bind(6, c.colour).bind(7, c.best_tp);
            ASSERT_TRUE(best.step());
            EXPECT_EQ(c.best_job, best.column_text(0)) << at;
        }
        shared_node = shared_node || c.node == "again";
    }
    EXPECT_EQ(i, cells.size());
    EXPECT_GT(i, 100u);
    EXPECT_TRUE(shared_node) << "the shared job's rows count in its second node too";
    // One node's: the same cells as that node's of every node's.
    const std::vector<DetectionCell> again = read_detection_cells(db_, "fixture", "again");
    ASSERT_FALSE(again.empty());
    EXPECT_EQ(static_cast<std::ptrdiff_t>(again.size()),
              std::count_if(cells.begin(), cells.end(), [](const DetectionCell& c) { return c.node == "again"; }));
    // Its one job is the table's only key it reads (the scan bounded by the
    // members' first and last key, both ends included): the same sums.
    for (const DetectionCell& a : again) {
        const auto c = std::find_if(cells.begin(), cells.end(), [&a](const DetectionCell& x) {
            return x.node == a.node && x.space == a.space && x.normalised == a.normalised && x.bins == a.bins && x.colour == a.colour;
        });
        ASSERT_NE(c, cells.end()) << a.space << " " << a.colour;
        EXPECT_EQ(a.images, 1) << a.colour;
        EXPECT_EQ(std::make_tuple(a.images, a.tp, a.fp, a.fn, a.best_tp, a.best_job), std::make_tuple(c->images, c->tp, c->fp, c->fn, c->best_tp, c->best_job))
            << a.colour;
    }
}

// A damaged count (NULL, negative, text) is an error naming the table, the
// column and the job, not a 0 in the sums.
TEST_F(SharedReadsTest, ADamagedCountIsRefusedNamingItsJob) {
    db::Statement first(db_, "SELECT min(job_key) FROM backproject_counts");
    ASSERT_TRUE(first.step());
    const std::string key = first.column_text(0);
    for (const auto& [set, shown] : std::vector<std::pair<std::string, std::string>>{
             {"tp = NULL", "tp = NULL"}, {"fn = -3", "fn = -3"}, {"fp = 'many'", "fp = 'many'"}, {"positives = 2.5", "positives = '2.5'"}}) {
        const testing::TempDir dir("shared-reads-damaged");
        db::Database copy(testing::previous_version_copy(dir));
        copy.exec("UPDATE backproject_counts SET " + set + " WHERE job_key = '" + key + "'");
        try {
            read_detection_cells(copy, "fixture", "");
            ADD_FAILURE() << set << " was read";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find("backproject_counts: job " + key + " has " + shown + ", not a count"), std::string::npos) << e.what();
        }
    }
}

TEST_F(SharedReadsTest, DetectabilityIsTheViewsByColour) {
    SharedReads reads(db_, "fixture");
    for (const std::string node : {"", "backproject", "again"}) {
        const std::vector<ColourScore> got = read_detectability(db_, "fixture", node, reads.detection_cells());
        EXPECT_EQ(read_detectability(db_, "fixture", node).size(), got.size()) << node;
        db::Statement st(db_, "SELECT node, theta, space, normalised, colour, recall, precision, f_measure, ap, images, bin_counts "
                              "FROM detectability_by_colour WHERE experiment = 'fixture' AND (?1 = '' OR node = ?1) "
                              "ORDER BY node, theta, space, normalised, colour");
        st.bind(1, node);
        std::size_t i = 0;
        for (; st.step(); ++i) {
            ASSERT_LT(i, got.size()) << node;
            const ColourScore& c = got[i];
            const std::string at = node + ": " + c.node + " " + c.space + " " + c.colour;
            EXPECT_EQ(c.node, st.column_text(0)) << at;
            EXPECT_EQ(c.space, st.column_text(2)) << at;
            EXPECT_EQ(c.normalised, st.column_int(3) != 0) << at;
            EXPECT_EQ(c.colour, st.column_text(4)) << at;
            expect_close(c.recall, nullable(st, 5), at + " recall");
            expect_close(c.precision, nullable(st, 6), at + " precision");
            expect_close(c.f, nullable(st, 7), at + " f");
            expect_close(c.ap, nullable(st, 8), at + " ap");
            EXPECT_EQ(c.images, st.column_int(9)) << at;
            EXPECT_EQ(c.bin_counts, st.column_int(10)) << at;
        }
        EXPECT_EQ(i, got.size()) << node;
        EXPECT_GT(i, 0u) << node;
    }
}

TEST_F(SharedReadsTest, NodeJobsAreTheJobOverview) {
    SharedReads reads(db_, "fixture");
    const std::vector<NodeJobs>& jobs = reads.node_jobs();
    db::Statement st(db_, "SELECT node, min(stage), count(*), sum(status = 'done'), sum(status = 'failed'), sum(status NOT IN ('done', 'failed')), "
                          "coalesce(sum(seconds), 0), min(job_key) FROM job_overview WHERE experiment = 'fixture' GROUP BY node ORDER BY node");
    std::size_t i = 0;
    bool pending = false;
    for (; st.step(); ++i) {
        ASSERT_LT(i, jobs.size());
        const NodeJobs& j = jobs[i];
        const std::string node = st.column_text(0);
        EXPECT_EQ(j.node, node);
        EXPECT_EQ(j.stage, st.column_text(1)) << node;
        EXPECT_EQ(j.jobs, st.column_int(2)) << node;
        EXPECT_EQ(j.done, st.column_int(3)) << node;
        EXPECT_EQ(j.failed, st.column_int(4)) << node;
        EXPECT_EQ(j.other, st.column_int(5)) << node;
        EXPECT_NEAR(j.seconds, st.column_double(6), 1e-12 * std::max(1.0, st.column_double(6))) << node;
        EXPECT_EQ(j.first_key, st.column_text(7)) << node;
        std::vector<std::string> params;
        db::Statement p(db_, "SELECT DISTINCT j.params FROM experiment_jobs ej JOIN jobs j ON j.key = ej.job_key WHERE ej.experiment_id = 1 "
                             "AND ej.node = ? ORDER BY j.params");
        p.bind(1, node);
        while (p.step()) params.push_back(p.column_text(0));
        EXPECT_EQ(j.params, params) << node;
        pending = pending || (node == "backproject" && j.other > 0);
    }
    EXPECT_EQ(i, jobs.size());
    EXPECT_TRUE(pending) << "the membership with no job row counts as pending";
}

TEST(Mean, IsTheSameWhateverTheOrder) {
    std::mt19937_64 rng(7);
    std::vector<double> values;
    // Ratios of counts, as the reports average, and a few with deep bits.
    for (int i = 0; i < 5000; ++i) {
        const auto den = static_cast<double>(rng() % 1000000 + 1);
        values.push_back(static_cast<double>(rng() % static_cast<std::uint64_t>(den + 1)) / den);
    }
    values.push_back(std::ldexp(1.0, -70));
    values.push_back(std::nan(""));  // left out, as SQL's avg leaves out NULL
    Mean first;
    for (double v : values) first.add(v);
    EXPECT_EQ(first.n, 5001);
    long double exact = 0;
    for (double v : values)
        if (!std::isnan(v)) exact += v;
    EXPECT_NEAR(first.get(), static_cast<double>(exact / 5001), 1e-15);
    for (int round = 0; round < 20; ++round) {
        std::shuffle(values.begin(), values.end(), rng);
        Mean again;
        for (double v : values) again.add(v);
        EXPECT_EQ(again.get(), first.get()) << "round " << round;  // to the bit
    }
    // A sum in double is not: the reason for the fixed point.
    bool differs = false;
    double plain_first = 0;
    for (double v : values)
        if (!std::isnan(v)) plain_first += v;
    for (int round = 0; round < 20 && !differs; ++round) {
        std::shuffle(values.begin(), values.end(), rng);
        double plain = 0;
        for (double v : values)
            if (!std::isnan(v)) plain += v;
        differs = plain != plain_first;
    }
    EXPECT_TRUE(differs);
    // Outside [-1, 1]: summed in double, still counted.
    Mean wide;
    wide.add(3.0), wide.add(-0.5), wide.add(5.0);
    EXPECT_DOUBLE_EQ(wide.get(), 7.5 / 3);
    EXPECT_TRUE(std::isnan(Mean{}.get()));
}

}  // namespace
}  // namespace chromasweep::report
