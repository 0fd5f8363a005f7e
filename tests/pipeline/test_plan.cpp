#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "pipeline/plan.hpp"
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

}  // namespace
}  // namespace chromasweep::pipeline
