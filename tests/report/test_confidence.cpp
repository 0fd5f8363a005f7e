// Rankings with their intervals (pipeline/report/confidence.hpp): exact ties
// rank equal with a difference of exactly 0, clear differences are not
// tied, the rows do not depend on threads, and the scores are the views'.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "db/store.hpp"
#include "pipeline/registry/registry.hpp"
#include "pipeline/report/common.hpp"
#include "pipeline/report/confidence.hpp"
#include "registry/fixture.hpp"
#include "stages/detail/random.hpp"

namespace chromasweep::report {
namespace {

// Per-unit scores: a unit effect shared by every configuration (what makes
// pairing worth it), plus each configuration's own noise and offset.
struct Scores {
    std::vector<std::pair<std::string, bool>> configs{{"HSV", false}, {"Lab", false}, {"RGB", false}, {"rg", false}, {"rg", true}};
    int units = 60;
    std::vector<double> values;
    Scores() {
        detail::SplitMix64 rng{11};
        std::vector<double> unit(static_cast<std::size_t>(units));
        for (double& u : unit) u = rng.uniform(0, 1);
        const double offset[] = {-0.05, 0.0, 0.004, 0.0, 0.0};  // HSV clearly worse; RGB as good as Lab but for noise
        for (std::size_t c = 0; c < configs.size(); ++c)
            for (int u = 0; u < units; ++u) {
                const bool copy = c == 4;  // rg' = rg exactly, unit by unit
                values.push_back(copy ? values[3 * static_cast<std::size_t>(units) + static_cast<std::size_t>(u)]
                                      : unit[static_cast<std::size_t>(u)] + offset[c] + rng.uniform(-0.01, 0.01));
            }
        // Lab best: a small lead over rg on every unit
        for (int u = 0; u < units; ++u) values[static_cast<std::size_t>(units + u)] += 0.004;
    }
};

const RankedConfig& find(const std::vector<RankedConfig>& rows, const std::string& scope, const std::string& label) {
    for (const auto& r : rows)
        if (r.scope == scope && r.label == label) return r;
    throw std::runtime_error("no row " + scope + " " + label);
}

TEST(Confidence, IdenticalUnitsDifferByExactlyZeroAndTie) {
    const Scores s;
    // rg and rg' alone in the combined ranking's lead: make HSV, Lab, RGB worse.
    std::vector<double> v = s.values;
    for (std::size_t k = 0; k < 3 * static_cast<std::size_t>(s.units); ++k) v[k] -= 0.5;
    const auto rows = rank_unit_means(s.configs, s.units, v, false);
    const RankedConfig &rg = find(rows, "combined", "rg"), &rg1 = find(rows, "combined", "rg'");
    EXPECT_EQ(rg.best, "rg");  // equal scores: the best by name, original first
    EXPECT_EQ(rg.value, rg1.value);
    EXPECT_EQ(rg.rank, 1);
    EXPECT_EQ(rg1.rank, 1);
    EXPECT_EQ(rg1.diff, 0.0);
    EXPECT_EQ(rg1.diff_lo, 0.0);
    EXPECT_EQ(rg1.diff_hi, 0.0);
    EXPECT_EQ(rg1.p_bootstrap, 1.0);
    EXPECT_EQ(rg1.p_wilcoxon, 1.0);
    EXPECT_TRUE(rg1.tied);
    EXPECT_EQ(rg.lo, rg1.lo);
    EXPECT_EQ(rg.hi, rg1.hi);
    // Listed by name, never by score or storage order.
    std::vector<std::string> combined;
    for (const auto& r : rows)
        if (r.scope == "combined") combined.push_back(r.label);
    EXPECT_EQ(combined, (std::vector<std::string>{"HSV", "Lab", "RGB", "rg", "rg'"}));
    std::vector<const RankedConfig*> ptrs;
    for (const auto& r : rows)
        if (r.scope == "combined") ptrs.push_back(&r);
    EXPECT_EQ(tied_group(ptrs), (std::vector<std::string>{"rg", "rg'"}));
}

TEST(Confidence, ClearDifferencesAreNotTiedSmallOnesAre) {
    const Scores s;
    const auto rows = rank_unit_means(s.configs, s.units, s.values, false);
    const RankedConfig &lab = find(rows, "original", "Lab"), &hsv = find(rows, "original", "HSV"), &rgb = find(rows, "original", "RGB");
    // Lab and RGB differ by noise alone: whichever leads, the other is tied with it.
    ASSERT_TRUE(lab.best == "Lab" || lab.best == "RGB") << lab.best;
    const RankedConfig& other = lab.best == "Lab" ? rgb : lab;
    EXPECT_TRUE(other.tied) << other.p_bootstrap_holm;
    EXPECT_LE(other.diff_lo, 0.0);
    EXPECT_GE(other.diff_hi, 0.0);
    EXPECT_FALSE(hsv.tied);
    EXPECT_LT(hsv.p_bootstrap_holm, 0.05);
    EXPECT_LT(hsv.p_wilcoxon_holm, 0.05);
    EXPECT_LT(hsv.diff_hi, 0.0);  // its whole interval below the best
    EXPECT_NEAR(hsv.diff, -0.054, 0.005);
    // Holm: the adjusted p is at least the raw one.
    for (const auto& r : rows) EXPECT_GE(r.p_bootstrap_holm, r.p_bootstrap);
    // The interval holds the score; 60 units of spread ~0.29: about +-0.07.
    EXPECT_LT(lab.lo, lab.value);
    EXPECT_GT(lab.hi, lab.value);
    EXPECT_NEAR(lab.hi - lab.lo, 0.14, 0.05);
    EXPECT_EQ(lab.units, 60);
}

TEST(Confidence, LowerIsBetterRanksTheOtherWay) {
    const Scores s;
    const auto rows = rank_unit_means(s.configs, s.units, s.values, true);
    EXPECT_EQ(find(rows, "original", "HSV").best, "HSV");
    EXPECT_EQ(find(rows, "original", "HSV").rank, 1);
    EXPECT_GT(find(rows, "original", "Lab").diff, 0.0);
}

bool same(const RankedConfig& a, const RankedConfig& b) {
    auto eq = [](double x, double y) { return (std::isnan(x) && std::isnan(y)) || x == y; };
    return a.label == b.label && a.scope == b.scope && a.rank == b.rank && a.tied == b.tied && eq(a.value, b.value) && eq(a.lo, b.lo) &&
           eq(a.hi, b.hi) && eq(a.diff_lo, b.diff_lo) && eq(a.diff_hi, b.diff_hi) && eq(a.p_bootstrap_holm, b.p_bootstrap_holm) &&
           eq(a.p_wilcoxon, b.p_wilcoxon);
}

TEST(Confidence, SameRowsOnOneThreadOrTwoAndWithTheSeed) {
    const Scores s;
    ConfidenceOptions one, two, other;
    one.threads = 1, two.threads = 2, other.seed = 2;
    const auto a = rank_unit_means(s.configs, s.units, s.values, false, one), b = rank_unit_means(s.configs, s.units, s.values, false, two);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(same(a[k], b[k])) << k;
    const auto c = rank_unit_means(s.configs, s.units, s.values, false, other);
    EXPECT_NE(a[0].lo, c[0].lo);  // another seed, other resamples
    EXPECT_NEAR(a[0].lo, c[0].lo, 0.02);
}

TEST(Confidence, OneUnitGivesNoIntervalAndNoDifference) {
    const auto rows = rank_unit_means({{"HSV", false}, {"Lab", false}}, 1, {0.2, 0.9}, false);
    for (const auto& r : rows) {
        EXPECT_TRUE(std::isnan(r.lo));
        EXPECT_TRUE(r.tied);
        EXPECT_EQ(r.units, 1);
    }
}

// A copy of the fixture database, its result tables in this build's layout.
db::Store fixture_store(const testing::TempDir& dir) {
    db::Store store(testing::previous_version_copy(dir));
    registry::Catalogue c;
    registry::register_stages(c);
    store.sync_result_tables(c.stages.result_tables());
    return store;
}

// On the fixture: the scores and ranks are the views'.
TEST(Confidence, ScoresAreTheViews) {
    const testing::TempDir dir("confidence");
    db::Store store = fixture_store(dir);
    const auto rows = compute_confidence(store.db(), "fixture");
    int checked = 0;
    for (const RankedConfig& r : rows) {
        std::string sql;
        if (r.analysis == "detectability" && r.subset.empty())
            sql = "SELECT " + r.measure + ", " + (r.scope == "combined" ? "rank_combined" : "rank_within") +
                  " FROM detectability_ranking WHERE experiment='fixture' AND node=?1 AND label=?2";
        else if (r.analysis == "detectability")
            sql = "SELECT " + r.measure + ", NULL FROM detectability_by_colour WHERE experiment='fixture' AND node=?1 AND " + kSpaceLabelSql + " = ?2 AND colour=?3";
        else if (r.analysis == "discriminability")
            sql = std::string("SELECT silhouette_em, ") + (r.scope == "combined" ? "rank_combined" : "rank_within") +
                  " FROM discriminability WHERE experiment='fixture' AND node=?1 AND label=?2 AND bins=?4";
        else if (r.subset.empty())
            sql = "SELECT mean_time, rank FROM search_by_space WHERE experiment='fixture' AND node=?1 AND label=?2";
        else
            sql = "SELECT mean_time, rank FROM search WHERE experiment='fixture' AND node=?1 AND label=?2 AND target=?3";
        db::Statement st(store.db(), sql);
        st.bind(1, r.node).bind(2, r.label);
        if (sql.find("?3") != std::string::npos) st.bind(3, r.subset);
        if (sql.find("?4") != std::string::npos) st.bind(4, r.bins);
        ASSERT_TRUE(st.step()) << r.analysis << " " << r.label << " " << r.subset;
        EXPECT_NEAR(r.value, st.column_double(0), 1e-12) << r.analysis << " " << r.measure << " " << r.label << " " << r.subset;
        if (!st.is_null(1) && (r.analysis != "detectability" || r.measure == "f_measure")) {
            EXPECT_EQ(r.rank, st.column_int(1)) << r.analysis << " " << r.measure << " " << r.label;
        }
        ++checked;
    }
    EXPECT_GT(checked, 400);
    // Stored and read back: the same rows.
    store_confidence(store.db(), "fixture", rows, {});
    const auto back = read_confidence(store.db(), "fixture");
    ASSERT_EQ(back.size(), rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) EXPECT_TRUE(same(rows[k], back[k])) << k;
}

// A configuration with results on fewer units (a failed job) is left out of
// its rankings; the others keep every unit.
TEST(Confidence, AConfigurationMissingAUnitIsLeftOutNotTheUnit) {
    const testing::TempDir dir("confidence_missing");
    db::Store store = fixture_store(dir);
    const auto before = compute_confidence(store.db(), "fixture");
    const auto all = ranking(before, "detectability", "backproject", "f_measure", "combined", "", 0.1);
    ASSERT_GT(all.size(), 2u);
    const std::int64_t units = all.front()->units;
    ASSERT_GE(units, 2);
    // Drop one unit's detections of the first configuration.
    store.db().exec("DELETE FROM backproject_counts WHERE job_key = (SELECT b.job_key FROM backproject_counts_by_experiment b WHERE b.space = '" +
                    all.front()->space + "' AND b.normalised = " + std::to_string(static_cast<int>(all.front()->normalised)) + " LIMIT 1)");
    const auto after = compute_confidence(store.db(), "fixture");
    const auto some = ranking(after, "detectability", "backproject", "f_measure", "combined", "", 0.1);
    EXPECT_EQ(some.size(), all.size() - 1);
    EXPECT_EQ(row_of(some, all.front()->label), nullptr);
    for (const RankedConfig* r : some) EXPECT_EQ(r->units, units) << r->label;
}

// The error compute_confidence refuses the fixture's rows with, after
// `update` (a failure if it ranks them).
std::string refusal_after(db::Store& store, const std::string& update) {
    store.db().exec(update);
    try {
        compute_confidence(store.db(), "fixture");
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    ADD_FAILURE() << "ranked after " << update;
    return "";
}

// The records hold counts in 32 bits: a count that does not fit (a
// damaged row, or an image of more than 4 G pixels) is an error naming it,
// not a wrapped number; the detections' scores are as before otherwise.
TEST(Confidence, ACountBeyond32BitsIsRefusedNotWrapped) {
    const testing::TempDir dir("confidence_count");
    db::Store store = fixture_store(dir);
    const std::string wide =
        refusal_after(store, "UPDATE backproject_counts SET fp = 5000000000 WHERE job_key = (SELECT min(job_key) FROM backproject_counts)");
    EXPECT_NE(wide.find("a count of 5000000000 is out of range"), std::string::npos) << wide;
    const std::string negative = refusal_after(store, "UPDATE backproject_counts SET fp = -1 WHERE job_key = (SELECT min(job_key) FROM backproject_counts)");
    EXPECT_NE(negative.find("backproject_counts: job "), std::string::npos) << negative;
    EXPECT_NE(negative.find(" has fp = -1, not a count"), std::string::npos) << negative;
}

TEST(Confidence, TooFewResamplesAreRefused) {
    ConfidenceOptions o;
    o.resamples = 99;
    EXPECT_THROW(rank_unit_means({{"HSV", false}}, 3, {0.1, 0.2, 0.3}, false, o), std::invalid_argument);
}

}  // namespace
}  // namespace chromasweep::report

namespace chromasweep::report {
namespace {

// Every row of two computations alike, bit for bit.
void expect_same_rows(const std::vector<RankedConfig>& a, const std::vector<RankedConfig>& b, const std::string& what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(same(a[k], b[k])) << what << ": row " << k << " " << a[k].label << " " << a[k].measure;
}

ConfidenceOptions on_threads(int n) {
    ConfidenceOptions o;
    o.threads = n;
    o.resamples = 200;
    return o;
}

// On two threads the detections are read in two halves of the keys, the
// second through a connection of its own, and put together as one reader
// would have met them: the same rows as on one thread, with rank_with joins
// whose configurations and units are met in both halves; a join's mistake
// met across the halves refused alike; a damaged row of the second half
// refused as on one thread.
TEST(Confidence, TheDetectionsReadInTwoHalvesRankAsReadInOne) {
    const testing::TempDir dir("confidence_halves");
    db::Store store = fixture_store(dir);
    const auto one = compute_confidence(store.db(), "fixture", on_threads(1));
    expect_same_rows(one, compute_confidence(store.db(), "fixture", on_threads(2)), "the fixture");
    ASSERT_GT(ranking(one, "detectability", "backproject", "f_measure", "combined", "", 0.1).size(), 3u);
    // rg's detections moved to a node of their own that rank_with joins back:
    // its jobs lie in both halves of the keys.
    store.db().exec("UPDATE experiment_jobs SET node = 'backproject_rg' WHERE node = 'backproject' AND job_key IN "
                    "(SELECT job_key FROM backproject_counts WHERE space = 'rg')");
    store.db().exec("UPDATE experiments SET manifest = json_set(manifest, '$.nodes.backproject_rg', json_object('stage', 'backproject', 'rank_with', 'backproject')) "
                    "WHERE name = 'fixture'");
    ASSERT_GT(db::query_int(store.db(), "SELECT count(*) FROM experiment_jobs WHERE node = 'backproject_rg'").value_or(0), 4);
    const auto joined = compute_confidence(store.db(), "fixture", on_threads(1));
    expect_same_rows(joined, compute_confidence(store.db(), "fixture", on_threads(2)), "joined");
    for (const auto* r : ranking(one, "detectability", "backproject", "f_measure", "combined", "", 0.1)) {
        const auto* j = row_of(ranking(joined, "detectability", "backproject", "f_measure", "combined", "", 0.1), r->label);
        ASSERT_NE(j, nullptr) << r->label;
        EXPECT_EQ(j->value, r->value) << r->label << ": a join ranks what the one node ranked";
    }
    // A configuration from two joined nodes: the rg jobs of the first half of
    // the keys in one, the second half's in the other (each half alone has
    // it from one node: only putting them together tells).
    store.db().exec("UPDATE experiment_jobs SET node = 'backproject' WHERE node = 'backproject_rg' AND job_key < (SELECT job_key FROM experiment_jobs "
                    "WHERE stage = 'backproject' ORDER BY job_key LIMIT 1 OFFSET (SELECT count(*) / 2 FROM experiment_jobs WHERE stage = 'backproject'))");
    ASSERT_GT(db::query_int(store.db(), "SELECT count(*) FROM experiment_jobs WHERE node = 'backproject_rg'").value_or(0), 1);
    std::string said[2];
    for (int threads : {1, 2}) {
        try {
            compute_confidence(store.db(), "fixture", on_threads(threads));
            ADD_FAILURE() << "ranked a configuration from two nodes, " << threads << " threads";
        } catch (const std::runtime_error& e) {
            said[threads - 1] = e.what();
            EXPECT_NE(said[threads - 1].find("comes from node backproject and from node backproject_rg"), std::string::npos) << e.what();
        }
    }
    EXPECT_EQ(said[0], said[1]);
}

TEST(Confidence, ADamagedRowOfTheSecondHalfIsRefusedAsOnOneThread) {
    const testing::TempDir dir("confidence_second_half");
    db::Store store = fixture_store(dir);
    store.db().exec("UPDATE backproject_counts SET fp = -1 WHERE job_key = (SELECT max(job_key) FROM backproject_counts)");
    for (int threads : {1, 2}) {
        try {
            compute_confidence(store.db(), "fixture", on_threads(threads));
            ADD_FAILURE() << "ranked, " << threads << " threads";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(" has fp = -1, not a count"), std::string::npos) << e.what();
        }
    }
    // Damaged in both halves: the error one reader meets first, the first half's.
    store.db().exec("UPDATE backproject_counts SET tp = -2 WHERE job_key = (SELECT min(job_key) FROM backproject_counts)");
    try {
        compute_confidence(store.db(), "fixture", on_threads(2));
        ADD_FAILURE() << "ranked";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(" has tp = -2, not a count"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace chromasweep::report
