// A database made by the previous chromasweep, opened by this one: its
// result tables are what this version declares and its jobs are all cached;
// after a declaration changes, its tables are rebuilt from the stored
// artifacts, with no job recomputed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "fixture.hpp"
#include "pipeline/executor.hpp"
#include "pipeline/manifest.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/registry/registry.hpp"
#include "pipeline/registry/types.hpp"

namespace chromasweep::registry {
namespace {

using testing::previous_version_copy;
using testing::TempDir;

const Catalogue& catalogue() {
    static const Catalogue c = [] {
        Catalogue out;
        register_stages(out);
        return out;
    }();
    return c;
}

// The stored experiment as this build plans it, from its manifest in this
// checkout (its photos are named relative to it).
struct Stored {
    pipeline::Manifest manifest;
    pipeline::Plan plan;
    db::ExperimentRow row;
};

std::unique_ptr<Stored> stored(db::Store& s, const pipeline::StageRegistry& reg) {
    auto row = s.experiment("fixture");
    if (!row) throw std::runtime_error("the fixture has no experiment 'fixture'");
    const auto path = std::filesystem::path(CHROMASWEEP_SOURCE_DIR) / "tests/fixtures/previous-version.json";
    auto out = std::make_unique<Stored>(Stored{pipeline::load_manifest(path, reg), {}, *row});
    EXPECT_EQ(out->manifest.text, row->manifest) << "the fixture was made from this manifest";
    out->plan = pipeline::make_plan(out->manifest);
    return out;
}

// Every row of the result tables, in one order.
std::vector<std::string> dump(db::Store& s) {
    std::vector<std::string> out;
    for (const db::ResultTableSpec* t : catalogue().stages.result_tables()) {
        if (db::query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name = '" + t->name + "'").value_or(0) == 0) continue;
        std::string cols = "job_key";
        for (const auto& c : t->columns) cols += " || '|' || coalesce(" + c.name + ", 'NULL')";
        db::Statement st(s.db(), "SELECT '" + t->name + "|' || " + cols + " FROM " + t->name + " ORDER BY 1");
        while (st.step()) out.push_back(st.column_text(0));
    }
    return out;
}

TEST(PreviousVersion, ItsResultTablesAreReadAsTheyAreAndKeyedOnceWritten) {
    const TempDir dir("previous_version");
    const std::string path = previous_version_copy(dir);
    std::vector<std::string> before;
    {
        db::Store ro(path, db::Store::Mode::ReadOnly);
        EXPECT_NO_THROW(ro.check_result_tables(catalogue().stages.result_tables())) << "its columns are this version's";
        before = dump(ro);
    }
    EXPECT_GT(before.size(), 300u);
    db::Store s(path);
    // The previous version stored rows in the order jobs finished; this one
    // keeps them in key order, and the detections numbered (the per-job
    // columns once a job): every table is rebuilt once, the same rows.
    const auto synced = s.sync_result_tables(catalogue().stages.result_tables());
    ASSERT_EQ(synced.size(), 7u);
    for (const auto& t : synced) {
        EXPECT_TRUE(t.layout_only) << t.table << ": " << t.change;
        EXPECT_NE(t.change.find(t.table == "backproject_counts" ? "rows numbered: space, normalised, bins, theta, pixels once a job" : "rows stored by key (job_key"),
                  std::string::npos)
            << t.change;
        EXPECT_TRUE(t.unreadable.empty()) << t.table;
        EXPECT_EQ(t.dropped, 0) << t.table;
    }
    EXPECT_EQ(dump(s), before);
    EXPECT_TRUE(s.sync_result_tables(catalogue().stages.result_tables()).empty());
    for (const char* table : {"render_summary", "photo_summary", "convert_summary", "templates", "backproject_counts", "cluster_scores", "search_trials"})
        EXPECT_GT(db::query_int(s.db(), std::string("SELECT count(*) FROM ") + table).value_or(0), 0) << table;
    EXPECT_EQ(db::query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE type = 'view' AND name = 'backproject_counts'"), 1);
    EXPECT_EQ(db::query_int(s.db(), "SELECT count(*) FROM backproject_counts_jobs"),
              db::query_int(s.db(), "SELECT count(DISTINCT job_key) FROM backproject_counts"));
}

TEST(PreviousVersion, EveryOneOfItsJobsIsCachedHere) {
    const TempDir dir("previous_version");
    const std::string path = previous_version_copy(dir);
    db::Store s(path);
    const auto st = stored(s, catalogue().stages);
    const auto decisions = pipeline::decide(st->plan, s.job_index(), pipeline::history_of(s, st->row.id));
    ASSERT_EQ(decisions.size(), 90u);
    for (std::size_t j = 0; j < decisions.size(); ++j)
        EXPECT_FALSE(decisions[j].run) << st->plan.node_of(st->plan.jobs[j]).name << " " << st->plan.coords_text(st->plan.jobs[j])
                                       << ": the job key changed";
}

TEST(PreviousVersion, EveryStoredArtifactReencodesToItsOwnBytes) {
    // The values that now carry a class set store nothing for the colour
    // wheel's: what the previous version wrote reads back and writes the same bytes.
    const TempDir dir("previous_version_bytes");
    const std::string path = previous_version_copy(dir);
    db::Store s(path, db::Store::Mode::ReadOnly);
    std::map<std::string, const pipeline::DataType*> types;
    for (const pipeline::DataType* t : {&pipeline::data_type<LabelledImage>(), &pipeline::data_type<CellCounts>(), &pipeline::data_type<Templates>(),
                                        &pipeline::data_type<Detections>(), &pipeline::data_type<Discriminability>(),
                                        &pipeline::data_type<search::TrialRecord>()})
        types[t->name] = t;
    db::Statement st(s.db(), "SELECT job_key, type FROM artifacts ORDER BY job_key");
    std::map<std::string, int> checked;
    while (st.step()) {
        const std::string key = st.column_text(0), type = st.column_text(1);
        const auto it = types.find(type);
        ASSERT_NE(it, types.end()) << "artifact type " << type;
        const auto bytes = s.read_artifact(key);
        ASSERT_TRUE(bytes) << key;
        const auto value = it->second->decode(*bytes);
        const std::vector<std::uint8_t> again = it->second->encode(value.get());
        if (type == "LabelledImage") {
            // Written as PNG planes then, in the palette format now: the pixels, labels and the absent set are what must hold.
            const auto& a = *static_cast<const LabelledImage*>(value.get());
            const LabelledImage b = decode_labelled_image(again);
            EXPECT_EQ(b.classes, nullptr);
            EXPECT_EQ(cv::countNonZero(a.labels != b.labels), 0);
            EXPECT_EQ(cv::norm(a.rgb, b.rgb, cv::NORM_INF), 0.0);
            EXPECT_EQ(encode_labelled_image(b), again);
        } else if (type == "Detections") {
            // Format 1 then (fixed-width counts), format 2 now (varints): the same detections.
            const auto& a = *static_cast<const Detections*>(value.get());
            const Detections b = decode_detections(again);
            EXPECT_LT(again.size(), bytes->size());
            EXPECT_EQ(b.space, a.space);
            EXPECT_EQ(b.bins, a.bins);
            EXPECT_EQ(b.theta, a.theta);
            EXPECT_EQ(b.pixels, a.pixels);
            ASSERT_EQ(b.colours.size(), a.colours.size());
            for (std::size_t i = 0; i < a.colours.size(); ++i) {
                EXPECT_EQ(b.colours[i].label, a.colours[i].label);
                EXPECT_EQ(b.colours[i].positives, a.colours[i].positives);
                EXPECT_EQ(b.colours[i].tp, a.colours[i].tp);
                EXPECT_EQ(b.colours[i].fp, a.colours[i].fp);
                EXPECT_EQ(b.colours[i].fn, a.colours[i].fn);
                EXPECT_TRUE(b.colours[i].ap == a.colours[i].ap || (std::isnan(b.colours[i].ap) && std::isnan(a.colours[i].ap)));
                EXPECT_EQ(b.colours[i].template_cells, a.colours[i].template_cells);
            }
        } else {
            EXPECT_EQ(again, *bytes) << type << " " << key;
        }
        ++checked[type];
    }
    for (const char* t : {"LabelledImage", "CellCounts", "Templates", "Detections"}) EXPECT_GT(checked[t], 0) << t;
}

// The cluster stage's table as a later version might declare it: a column
// added (the gap between the two silhouettes), one removed (seed).
pipeline::StageRegistry with_changed_cluster_table() {
    pipeline::StageRegistry reg;
    for (const std::string& name : catalogue().stages.names()) {
        pipeline::StageDef d = *catalogue().stages.find(name);
        if (name == "cluster") {
            auto& columns = d.results->spec.columns;
            EXPECT_EQ(columns.back().name, "seed");
            columns.pop_back();
            columns.push_back({"silhouette_gap", "REAL"});
            d.results->rows = [old = d.results->rows](const pipeline::Value& v) {
                std::vector<pipeline::Row> rows = old(v);
                for (auto& r : rows) {
                    r.pop_back();
                    const double gap = std::get<double>(r[7]) - std::get<double>(r[8]);  // silhouette_em - silhouette_gt
                    r.emplace_back(std::in_place_type<double>, gap);
                }
                return rows;
            };
        }
        reg.add(std::move(d));
    }
    return reg;
}

TEST(PreviousVersion, AChangedDeclarationRebuildsItsTableWithoutRecomputingAJob) {
    const TempDir dir("previous_version");
    const std::string path = previous_version_copy(dir);
    const pipeline::StageRegistry reg = with_changed_cluster_table();
    std::int64_t before = 0;
    {
        db::Store ro(path, db::Store::Mode::ReadOnly);
        before = db::query_int(ro.db(), "SELECT count(*) FROM cluster_scores").value_or(0);
        EXPECT_THROW(ro.check_result_tables(reg.result_tables()), db::DbError) << "a reader is told to migrate";
    }
    db::Store s(path);
    const auto synced = s.sync_result_tables(reg.result_tables());
    const auto cluster = std::find_if(synced.begin(), synced.end(), [](const db::TableSync& t) { return t.table == "cluster_scores"; });
    ASSERT_NE(cluster, synced.end());
    EXPECT_EQ(cluster->change.rfind("column 'silhouette_gap' added; column 'seed' removed", 0), 0u) << cluster->change;
    EXPECT_FALSE(cluster->layout_only);
    EXPECT_EQ(cluster->jobs, 12);
    EXPECT_EQ(cluster->rows, before);
    EXPECT_TRUE(cluster->unreadable.empty());
    EXPECT_EQ(db::query_int(s.db(), "SELECT count(*) FROM pragma_table_info('cluster_scores') WHERE name = 'seed'"), 0);
    EXPECT_EQ(db::query_int(s.db(), "SELECT count(*) FROM cluster_scores WHERE abs(silhouette_em - silhouette_gt - silhouette_gap) < 1e-12"), before);
    EXPECT_GT(db::query_int(s.db(), "SELECT count(*) FROM discriminability").value_or(0), 0) << "the view over the rebuilt table";

    // The experiment runs again: everything is cached, nothing recomputed.
    const auto st = stored(s, reg);
    pipeline::RunOptions o;
    o.progress = pipeline::ProgressMode::None;
    const pipeline::RunSummary sum = pipeline::run_plan(st->plan, s, st->row.id, o);
    EXPECT_EQ(sum.status, db::RunStatus::Complete);
    EXPECT_EQ(sum.counts.executed, 0);
    EXPECT_EQ(sum.counts.cached, 90);
    EXPECT_TRUE(s.sync_result_tables(reg.result_tables()).empty());
}

TEST(PreviousVersion, ATableThatCannotBeRebuiltLeavesTheDatabaseAsItWas) {
    const TempDir dir("previous_version");
    const std::string path = previous_version_copy(dir);
    pipeline::StageRegistry reg = with_changed_cluster_table();
    std::vector<const db::ResultTableSpec*> tables = reg.result_tables();
    db::ResultTableSpec no_artifacts = reg.find("cluster")->results->spec;  // as if the stage stored nothing
    no_artifacts.rows_from_artifact = nullptr;
    for (auto& t : tables)
        if (t->name == "cluster_scores") t = &no_artifacts;
    db::Store s(path);
    try {
        s.sync_result_tables(tables);
        FAIL() << "rebuilt";
    } catch (const db::DbError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("'cluster_scores'"), std::string::npos) << m;
        EXPECT_NE(m.find("'silhouette_gap'"), std::string::npos) << m;
    }
    EXPECT_EQ(db::query_int(s.db(), "SELECT count(*) FROM pragma_table_info('cluster_scores') WHERE name = 'seed'"), 1) << "rolled back";
    EXPECT_EQ(db::query_int(s.db(), "SELECT count(*) FROM sqlite_master WHERE name LIKE 'cluster\\_scores\\_\\_old%' ESCAPE '\\'"), 0) << "nothing left aside";
}

}  // namespace
}  // namespace chromasweep::registry
