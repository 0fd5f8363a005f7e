#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "pipeline/plan.hpp"
#include "temp_dir.hpp"
#include "toy_stages.hpp"

namespace chromasweep::pipeline {
namespace {

StageRegistry make_registry(const std::string& sum_version = "1") {
    StageRegistry r;
    testing::register_toy_stages(r, sum_version);
    return r;
}

struct Planned {
    std::unique_ptr<Manifest> manifest;
    Plan plan;
    std::size_t jobs_of(const std::string& node) const {
        for (std::size_t n = 0; n < manifest->nodes.size(); ++n)
            if (manifest->nodes[n].name == node) return plan.node_jobs[n].second - plan.node_jobs[n].first;
        return 0;
    }
    const Job& first_of(const std::string& node) const {
        for (std::size_t n = 0; n < manifest->nodes.size(); ++n)
            if (manifest->nodes[n].name == node) return plan.jobs[plan.node_jobs[n].first];
        throw std::runtime_error("no node " + node);
    }
};

Planned plan_of(const std::string& text, const StageRegistry& reg) {
    Planned p;
    p.manifest = std::make_unique<Manifest>(parse_manifest(text, "m.json", "/tmp", reg));
    p.plan = make_plan(*p.manifest);
    return p;
}

TEST(Plan, SweepsMultiplyAsACartesianProduct) {
    const auto reg = make_registry();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3], "sleep_ms": [0, 1]}}}})", reg);
    EXPECT_EQ(p.jobs_of("a"), 6u);
}

TEST(Plan, ZipGroupsVaryTogether) {
    const auto reg = make_registry();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "zip": [{"value": [1, 2, 3], "sleep_ms": [10, 20, 30]}], "sweep": {"fail": [false, true]}}}})", reg);
    EXPECT_EQ(p.jobs_of("a"), 6u);
    std::set<std::pair<std::int64_t, std::int64_t>> pairs;
    for (const Job& j : p.plan.jobs)
        pairs.emplace(p.plan.variant_of(j).params["value"].get<std::int64_t>(), p.plan.variant_of(j).params["sleep_ms"].get<std::int64_t>());
    EXPECT_EQ(pairs, (std::set<std::pair<std::int64_t, std::int64_t>>{{1, 10}, {2, 20}, {3, 30}}));
}

TEST(Plan, DownstreamNodesMultiplyTheirInputs) {
    const auto reg = make_registry();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}},
        "b": {"stage": "toy.sum", "inputs": ["a"], "sweep": {"add": [10, 20]}},
        "c": {"stage": "toy.spin", "inputs": ["b"], "params": {"iterations": 5}}}})", reg);
    EXPECT_EQ(p.jobs_of("b"), 6u);
    EXPECT_EQ(p.jobs_of("c"), 6u);
}

TEST(Plan, BranchesOfOneSourceJoinOnTheirSharedDimensions) {
    const auto reg = make_registry();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
        "b": {"stage": "toy.spin", "inputs": ["a"], "sweep": {"iterations": [1, 2, 3]}},
        "c": {"stage": "toy.view", "inputs": ["a"]},
        "d": {"stage": "toy.sum", "inputs": ["b", "c"]}}})", reg);
    // Each d pairs b and c of the same value: 2 values x 3 iterations, not 6 x 2.
    EXPECT_EQ(p.jobs_of("d"), 6u);
    for (const Job& j : p.plan.jobs) {
        if (p.plan.node_of(j).name != "d") continue;
        const Job& b = p.plan.jobs[j.inputs[0]];
        const Job& c = p.plan.jobs[j.inputs[1]];
        EXPECT_EQ(p.plan.jobs[b.inputs[0]].key, p.plan.jobs[c.inputs[0]].key);
    }
}

TEST(Plan, SeparateSourcesPairOnEqualDimensionNamesAndCrossOtherwise) {
    const auto reg = make_registry();
    const auto same = plan_of(R"({"experiment": "e", "nodes": {
        "x": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}},
        "y": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}, "params": {"sleep_ms": 1}},
        "d": {"stage": "toy.sum", "inputs": ["x", "y"]}}})", reg);
    EXPECT_EQ(same.jobs_of("d"), 3u);
    const auto cross = plan_of(R"({"experiment": "e", "nodes": {
        "x": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}},
        "y": {"stage": "toy.constant", "params": {"value": 7}, "sweep": {"sleep_ms": [0, 1]}},
        "d": {"stage": "toy.sum", "inputs": ["x", "y"]}}})", reg);
    EXPECT_EQ(cross.jobs_of("d"), 6u);
}

const char* kChain = R"({"experiment": "e", "nodes": {
    "a": {"stage": "toy.constant", "params": {"value": 1}},
    "b": {"stage": "toy.sum", "inputs": ["a"], "params": {"add": 2}},
    "c": {"stage": "toy.spin", "inputs": ["b"], "params": {"iterations": 3}}}})";

TEST(Plan, KeysAreDeterministic) {
    const auto reg = make_registry();
    const auto p1 = plan_of(kChain, reg), p2 = plan_of(kChain, reg);
    for (std::size_t i = 0; i < p1.plan.jobs.size(); ++i) EXPECT_EQ(p1.plan.jobs[i].key, p2.plan.jobs[i].key);
}

TEST(Plan, KeysIgnoreNodeNamesAndSpellingOfDefaults) {
    const auto reg = make_registry();
    const auto p1 = plan_of(kChain, reg);
    const auto p2 = plan_of(R"({"experiment": "other", "nodes": {
        "source": {"stage": "toy.constant", "params": {"value": 1, "fail": false, "sleep_ms": 0}},
        "plus": {"stage": "toy.sum", "inputs": ["source"], "params": {"add": 2}}}})", reg);
    EXPECT_EQ(p1.first_of("a").key, p2.first_of("source").key);
    EXPECT_EQ(p1.first_of("b").key, p2.first_of("plus").key);
}

TEST(Plan, ParameterChangeChangesThatKeyAndEveryKeyDownstream) {
    const auto reg = make_registry();
    const auto p1 = plan_of(kChain, reg);
    std::string changed = kChain;
    changed.replace(changed.find("\"add\": 2"), 8, "\"add\": 5");
    const auto p2 = plan_of(changed, reg);
    EXPECT_EQ(p1.first_of("a").key, p2.first_of("a").key);
    EXPECT_NE(p1.first_of("b").key, p2.first_of("b").key);
    EXPECT_NE(p1.first_of("c").key, p2.first_of("c").key);
}

TEST(Plan, VersionBumpChangesThatStageAndDownstreamNotUpstream) {
    const auto r1 = make_registry("1"), r2 = make_registry("2");
    const auto p1 = plan_of(kChain, r1), p2 = plan_of(kChain, r2);
    EXPECT_EQ(p1.first_of("a").key, p2.first_of("a").key);
    EXPECT_NE(p1.first_of("b").key, p2.first_of("b").key);
    EXPECT_NE(p1.first_of("c").key, p2.first_of("c").key);
}

TEST(Plan, SourceFilesCountByContentNotPath) {
    StageRegistry reg;
    reg.add(testing::path_reader_stage());
    const auto dir = std::filesystem::temp_directory_path() / "chromasweep_plan_source";
    std::filesystem::create_directories(dir);
    auto write = [&](const char* name, const char* text) { std::ofstream(dir / name) << text; };
    write("one.txt", "same bytes");
    write("two.txt", "same bytes");
    auto key = [&](const char* file) {
        const std::string m = std::string(R"({"experiment": "e", "nodes": {"r": {"stage": "toy.reader", "params": {"path": ")") + file + "\"}}}}";
        return plan_of(m, reg).plan.jobs[0].key;  // relative to /tmp? no: absolute below
    };
    const std::string one = (dir / "one.txt").string(), two = (dir / "two.txt").string();
    const Key k1 = key(one.c_str()), k2 = key(two.c_str());
    EXPECT_EQ(k1, k2);
    write("one.txt", "edited bytes");
    EXPECT_NE(key(one.c_str()), k1);
    std::filesystem::remove_all(dir);
}

TEST(Plan, DotShowsNodesEdgesAndJobCounts) {
    const auto reg = make_registry();
    const auto p = plan_of(kChain, reg);
    const std::string dot = plan_dot(p.plan);
    EXPECT_NE(dot.find("digraph \"e\""), std::string::npos);
    EXPECT_NE(dot.find("\"a\" -> \"b\""), std::string::npos);
    EXPECT_NE(dot.find("\"b\" -> \"c\""), std::string::npos);
    EXPECT_NE(dot.find("toy.sum v1\\n1 job"), std::string::npos) << dot;
}

TEST(Plan, CoordinatesNameEverySweptValueAlongTheAncestry) {
    const auto reg = make_registry();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [4]}},
        "b": {"stage": "toy.sum", "inputs": ["a"], "sweep": {"add": [7]}}}})", reg);
    EXPECT_EQ(p.plan.coords_text(p.first_of("b")), "value=4 add=7");
}

TEST(Plan, AGatheredInputHandsAJobEveryJobThatAgreesOnTheOtherDimensions) {
    const auto reg = make_registry();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3], "sleep_ms": [0, 1]}},
        "pool": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value"}]},
        "all": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": ["value", "sleep_ms"]}]}}})", reg);
    ASSERT_EQ(p.jobs_of("pool"), 2u);  // one per sleep_ms, each with the 3 values
    ASSERT_EQ(p.jobs_of("all"), 1u);
    const Job& pool = p.first_of("pool");
    EXPECT_EQ(pool.inputs.size(), 3u);
    EXPECT_EQ(p.plan.coords_text(pool).find("value"), std::string::npos) << "the gathered dimension stops there: " << p.plan.coords_text(pool);
    EXPECT_NE(p.plan.coords_text(pool).find("sleep_ms"), std::string::npos);
    std::set<std::int64_t> sleeps;
    for (std::uint32_t in : pool.inputs) sleeps.insert(p.plan.variant_of(p.plan.jobs[in]).params["sleep_ms"].get<std::int64_t>());
    EXPECT_EQ(sleeps.size(), 1u) << "a member agrees with the job on the dimensions it keeps";
    EXPECT_EQ(p.first_of("all").inputs.size(), 6u);
    EXPECT_TRUE(std::is_sorted(pool.inputs.begin(), pool.inputs.end(), [&](std::uint32_t x, std::uint32_t y) { return p.plan.jobs[x].key < p.plan.jobs[y].key; }));
}

TEST(Plan, AGatheredJobsKeyIsThatOfTheSetNotTheListingOrder) {
    const auto reg = make_registry();
    const auto a = plan_of(R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}},
        "pool": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value"}]}}})", reg);
    const auto b = plan_of(R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [3, 1, 2]}},
        "pool": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value"}]}}})", reg);
    const auto c = plan_of(R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 4]}},
        "pool": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value"}]}}})", reg);
    EXPECT_EQ(a.first_of("pool").key, b.first_of("pool").key);
    EXPECT_NE(a.first_of("pool").key, c.first_of("pool").key);
}

TEST(Plan, AGatheredJobJoinsOthersOnTheDimensionsItKeeps) {
    const auto reg = make_registry();
    // b per (value, sleep_ms); pool per sleep_ms; c pairs each b job with the pool of its sleep_ms.
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3], "sleep_ms": [0, 1]}},
        "pool": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value"}]},
        "c": {"stage": "toy.sum", "inputs": ["a", "pool"]}}})", reg);
    ASSERT_EQ(p.jobs_of("c"), 6u);
    for (std::size_t n = 0; n < p.manifest->nodes.size(); ++n) {
        if (p.manifest->nodes[n].name != "c") continue;
        for (auto j = p.plan.node_jobs[n].first; j < p.plan.node_jobs[n].second; ++j) {
            const Job& job = p.plan.jobs[j];
            const Job& own = p.plan.jobs[job.inputs[0]];
            const Job& pool = p.plan.jobs[job.inputs[1]];
            EXPECT_EQ(p.plan.variant_of(own).params["sleep_ms"], p.plan.variant_of(p.plan.jobs[pool.inputs[0]]).params["sleep_ms"]);
        }
    }
}

// The toy stages and toy.placed: a value, and a fold that only places it.
StageRegistry with_placed_stage() {
    StageRegistry reg;
    struct P {
        std::int64_t value = 0, fold = 0;
    };
    Declaration<P, std::int64_t> d("toy.placed", "1", "");
    d.param("value", &P::value, 0, {0, 100}, "");
    d.param("fold", &P::fold, 0, {0, 100}, "").placement();
    d.run([](const P& p) { return p.value; });
    reg.add(d.build());
    testing::register_toy_stages(reg, "1");
    return reg;
}

TEST(Plan, AGatheredInputHoldsEachDistinctJobOnce) {
    const StageRegistry reg = with_placed_stage();
    // Value 1 under folds 0 and 1: one job twice. Pooled over everything it counts once.
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.placed", "zip": [{"value": [1, 1, 2], "fold": [0, 1, 1]}]},
        "all": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": ["value", "fold"]}]}}})", reg);
    EXPECT_EQ(p.first_of("all").inputs.size(), 2u);
}

TEST(Plan, APlacementParameterIsACoordinateAndNeverInTheKey) {
    const StageRegistry reg = with_placed_stage();
    const auto p = plan_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.placed", "zip": [{"value": [1, 1, 2], "fold": [0, 1, 1]}]},
        "pool": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value"}]}}})", reg);
    ASSERT_EQ(p.jobs_of("a"), 3u);
    const auto [b, e] = p.plan.node_jobs[0];
    EXPECT_EQ(p.plan.jobs[b].key, p.plan.jobs[b + 1].key) << "value 1 in folds 0 and 1: one job";
    EXPECT_NE(p.plan.jobs[b].key, p.plan.jobs[b + 2].key);
    EXPECT_FALSE(p.plan.variants[p.plan.jobs[b].variant].key_params.contains("fold"));
    EXPECT_EQ(p.jobs_of("pool"), 2u) << "one pool per fold: the placement is a dimension like any other";
}

TEST(Plan, AnOptionalFileAtItsDefaultLeavesTheKeyAsItWas) {
    struct P {
        std::int64_t value = 0;
        std::string extra;
    };
    auto make = [](bool with_extra) {
        StageRegistry reg;
        Declaration<P, std::int64_t> d("toy.optional", "1", "");
        d.param("value", &P::value, 0, {0, 100}, "");
        if (with_extra) d.optional_path("extra", &P::extra, "");
        d.run([](const P& p) { return p.value; });
        reg.add(d.build());
        return reg;
    };
    const auto before = make(false), after = make(true);
    const std::string text = R"({"experiment": "e", "nodes": {"a": {"stage": "toy.optional", "params": {"value": 3}}}})";
    EXPECT_EQ(plan_of(text, before).first_of("a").key, plan_of(text, after).first_of("a").key);
    const chromasweep::testing::TempDir dir("chromasweep_optional_file");
    const std::string extra = (dir.path() / "extra.txt").string();
    std::ofstream(extra) << "x";
    const auto given = plan_of(R"({"experiment": "e", "nodes": {"a": {"stage": "toy.optional", "params": {"value": 3, "extra": ")" + extra + R"("}}}})", after);
    EXPECT_NE(given.first_of("a").key, plan_of(text, after).first_of("a").key);
}

}  // namespace
}  // namespace chromasweep::pipeline
