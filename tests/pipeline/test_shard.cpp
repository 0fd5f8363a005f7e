#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "db/store.hpp"
#include "pipeline/executor.hpp"
#include "pipeline/plan.hpp"
#include "pipeline/scaleout/run_folder.hpp"
#include "pipeline/scaleout/shard.hpp"
#include "temp_dir.hpp"
#include "toy_stages.hpp"

namespace chromasweep::scaleout {
namespace {

using pipeline::Manifest;
using pipeline::Plan;

struct Planned {
    std::unique_ptr<Manifest> manifest;
    Plan plan;
    std::vector<char> all;  // every job runs
    std::size_t node(const std::string& name) const {
        for (std::size_t n = 0; n < manifest->nodes.size(); ++n)
            if (manifest->nodes[n].name == name) return n;
        throw std::runtime_error("no node " + name);
    }
};

Planned plan_of(const std::string& text, const pipeline::StageRegistry& reg) {
    Planned p;
    p.manifest = std::make_unique<Manifest>(pipeline::parse_manifest(text, "m.json", "/tmp", reg));
    p.plan = pipeline::make_plan(*p.manifest);
    p.all.assign(p.plan.jobs.size(), 1);
    return p;
}

pipeline::StageRegistry registry() {
    pipeline::StageRegistry r;
    testing::register_toy_stages(r);
    return r;
}

// The study's shape: many sources (renders), each with its own chain, and a
// few shared references whose jobs every source's joins read (templates).
std::string study_like(int sources, int references) {
    // The references sweep other parameters than the renders, so every
    // backprojection reads every template (no dimension to join on).
    std::string values, refs;
    for (int i = 0; i < sources; ++i) values += (i ? ", " : "") + std::to_string(i);
    for (int i = 0; i < references; ++i) refs += (i ? ", " : "") + std::to_string(i);
    return R"({"experiment": "e", "nodes": {
      "render": {"stage": "toy.constant", "sweep": {"value": [)" + values + R"(]}},
      "convert": {"stage": "toy.sum", "inputs": ["render"], "sweep": {"add": [1, 2, 3]}},
      "view": {"stage": "toy.view", "inputs": ["convert"]},
      "reference": {"stage": "toy.constant", "params": {"value": 1000}, "sweep": {"sleep_ms": [)" + refs + R"(]}},
      "template": {"stage": "toy.spin", "inputs": ["reference"], "sweep": {"iterations": [1, 2, 3]}},
      "backproject": {"stage": "toy.sum", "inputs": ["view", "template"]}}})";
}

TEST(Shard, SharedReferencesRunInAnEarlierWaveAndChainsStayWhole) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(40, 2), reg);
    ShardOptions o;
    o.shards = 4;
    const ShardPlan s = make_shards(p.plan, p.all, o);
    EXPECT_EQ(check_shards(p.plan, p.all, s, o.max_array_size), "");
    ASSERT_EQ(s.waves.size(), 2u);
    EXPECT_EQ(s.chains, 42u);
    EXPECT_EQ(s.waves[1].shards.size(), 4u);  // the costliest wave in 4
    EXPECT_EQ(s.waves[0].shards.size(), 1u);  // the references' wave in proportion (2 chains of 42)
    // Every reference job is in wave 0, every render's job in wave 1, each
    // render's chain (render, its converts, views and backprojections) in one shard.
    const auto [rb, re] = p.plan.node_jobs[p.node("reference")];
    for (auto j = rb; j < re; ++j) EXPECT_EQ(s.wave_of[j], 0);
    const auto [tb, te] = p.plan.node_jobs[p.node("template")];
    for (auto j = tb; j < te; ++j) EXPECT_EQ(s.wave_of[j], 0);
    const auto [bb, be] = p.plan.node_jobs[p.node("backproject")];
    for (auto j = bb; j < be; ++j) {
        EXPECT_EQ(s.wave_of[j], 1);
        // Its render (through view and convert) is in the same shard.
        std::uint32_t up = p.plan.jobs[j].inputs[0];
        while (!p.plan.jobs[up].inputs.empty()) up = p.plan.jobs[up].inputs[0];
        EXPECT_EQ(s.shard_of[up], s.shard_of[j]);
        EXPECT_EQ(s.wave_of[up], 1);
    }
    // Balanced: 40 equal chains into 4 shards, 10 each.
    for (const Shard& sh : s.waves[1].shards) EXPECT_EQ(sh.jobs.size(), s.waves[1].shards[0].jobs.size());
}

TEST(Shard, EveryJobInExactlyOneShardWhateverTheShardCount) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(25, 3), reg);
    for (std::size_t k : {1, 2, 3, 7, 25, 100}) {
        ShardOptions o;
        o.shards = k;
        const ShardPlan s = make_shards(p.plan, p.all, o);
        EXPECT_EQ(check_shards(p.plan, p.all, s, o.max_array_size), "") << k << " shards";
        std::set<std::uint32_t> seen;
        std::size_t total = 0;
        for (const Wave& w : s.waves)
            for (const Shard& sh : w.shards) {
                EXPECT_FALSE(sh.jobs.empty());
                for (std::uint32_t j : sh.jobs) seen.insert(j), ++total;
            }
        EXPECT_EQ(total, p.plan.jobs.size());
        EXPECT_EQ(seen.size(), p.plan.jobs.size());
        EXPECT_EQ(s.waves.back().shards.size(), std::min<std::size_t>(k, 25));  // never more shards than chains
    }
}

TEST(Shard, NoWaveHasMoreShardsThanTheArrayLimit) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(50, 1), reg);
    ShardOptions o;
    o.shards = 40;
    o.max_array_size = 7;
    const ShardPlan s = make_shards(p.plan, p.all, o);
    EXPECT_EQ(check_shards(p.plan, p.all, s, 7), "");
    for (const Wave& w : s.waves) EXPECT_LE(w.shards.size(), 7u);
    EXPECT_EQ(s.waves.back().shards.size(), 7u);
    // And the checker catches a plan that breaks it.
    EXPECT_NE(check_shards(p.plan, p.all, s, 6), "");
}

TEST(Shard, CachedJobsAreInNoShardAndChainsStartBelowThem) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(10, 2), reg);
    std::vector<char> run = p.all;
    // The references and templates are cached: nothing to wait for, one wave.
    for (const char* n : {"reference", "template"}) {
        const auto [b, e] = p.plan.node_jobs[p.node(n)];
        for (auto j = b; j < e; ++j) run[j] = 0;
    }
    // And so are the renders: each convert starts a chain of its own.
    const auto [rb, re] = p.plan.node_jobs[p.node("render")];
    for (auto j = rb; j < re; ++j) run[j] = 0;
    ShardOptions o;
    o.shards = 5;
    const ShardPlan s = make_shards(p.plan, run, o);
    EXPECT_EQ(check_shards(p.plan, run, s, o.max_array_size), "");
    ASSERT_EQ(s.waves.size(), 1u);
    EXPECT_EQ(s.chains, 30u);
    for (std::size_t j = 0; j < run.size(); ++j)
        if (!run[j]) {
            EXPECT_EQ(s.wave_of[j], -1);
        }
    // The checker refuses a cached job in a shard, and a job in two.
    ShardPlan bad = s;
    bad.waves[0].shards[0].jobs.insert(bad.waves[0].shards[0].jobs.begin(), rb);
    EXPECT_NE(check_shards(p.plan, run, bad, o.max_array_size), "");
    bad = s;
    bad.waves[0].shards[1].jobs.push_back(bad.waves[0].shards[0].jobs.back());
    EXPECT_NE(check_shards(p.plan, run, bad, o.max_array_size), "");
}

TEST(Shard, TheCheckerRefusesAJobBeforeWhatItReads) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(6, 1), reg);
    ShardOptions o;
    o.shards = 3;
    ShardPlan s = make_shards(p.plan, p.all, o);
    ASSERT_EQ(s.waves.size(), 2u);
    std::swap(s.waves[0], s.waves[1]);  // the joins before the templates they read
    EXPECT_NE(check_shards(p.plan, p.all, s, o.max_array_size).find("not before it"), std::string::npos);
}

TEST(Shard, JobsOfEqualKeyAreComputedOnce) {
    const auto reg = registry();
    // Two nodes asking for the same constants, each with a consumer.
    const Planned p = plan_of(R"({"experiment": "e", "nodes": {
      "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}},
      "b": {"stage": "toy.constant", "sweep": {"value": [2, 3, 4]}},
      "a2": {"stage": "toy.sum", "inputs": ["a"], "params": {"add": 5}},
      "b2": {"stage": "toy.sum", "inputs": ["b"], "params": {"add": 5}},
      "both": {"stage": "toy.sum", "inputs": ["a2", "b2"]}}})",
                              reg);
    ShardOptions o;
    o.shards = 4;
    const ShardPlan s = make_shards(p.plan, p.all, o);
    EXPECT_EQ(check_shards(p.plan, p.all, s, o.max_array_size), "");
    std::set<std::string> keys;
    std::size_t listed = 0;
    for (const Wave& w : s.waves)
        for (const Shard& sh : w.shards)
            for (std::uint32_t j : sh.jobs) keys.insert(p.plan.jobs[j].key.hex()), ++listed;
    EXPECT_EQ(listed, keys.size());  // no key twice
    std::set<std::string> all;
    for (const auto& j : p.plan.jobs) all.insert(j.key.hex());
    EXPECT_EQ(keys, all);
    EXPECT_EQ(s.jobs, all.size());
}

TEST(Shard, SizesComeFromRecordedTimesWhereThereAreSome) {
    const auto reg = registry();
    const Planned p = plan_of(R"({"experiment": "e", "nodes": {
      "slow": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
      "fast": {"stage": "toy.spin", "inputs": ["slow"], "sweep": {"iterations": [1, 2, 3, 4, 5, 6, 7, 8]}},
      "other": {"stage": "toy.view", "inputs": ["slow"]}}})",
                              reg);
    ShardOptions o;
    o.shards = 2;
    o.stage_seconds = {{"toy.constant", 10.0}, {"toy.spin", 1.0}};
    const ShardPlan s = make_shards(p.plan, p.all, o);
    ASSERT_EQ(s.waves.size(), 1u);
    EXPECT_TRUE(s.timed);
    // Each chain: 10 s + 8 x 1 s + the view at the mean of the known stages (5.5 s).
    EXPECT_DOUBLE_EQ(s.waves[0].cost, 2 * (10 + 8 + 5.5));
    EXPECT_DOUBLE_EQ(s.waves[0].shards[0].cost, 23.5);
    // A time a shard: 23.5 CPU s a chain, 2 cpus, 12 s a shard: one chain each.
    o.shards = 0;
    o.shard_seconds = 12;
    o.cpus_per_task = 2;
    EXPECT_EQ(make_shards(p.plan, p.all, o).waves[0].shards.size(), 2u);
    o.shard_seconds = 100;
    EXPECT_EQ(make_shards(p.plan, p.all, o).waves[0].shards.size(), 1u);
    o.shard_seconds = -1;
    EXPECT_THROW(make_shards(p.plan, p.all, o), std::invalid_argument);
}

TEST(Shard, DeterministicForTheSamePlan) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(30, 3), reg);
    ShardOptions o;
    o.shards = 6;
    const ShardPlan a = make_shards(p.plan, p.all, o), b = make_shards(p.plan, p.all, o);
    ASSERT_EQ(a.waves.size(), b.waves.size());
    for (std::size_t w = 0; w < a.waves.size(); ++w)
        for (std::size_t k = 0; k < a.waves[w].shards.size(); ++k) EXPECT_EQ(a.waves[w].shards[k].jobs, b.waves[w].shards[k].jobs);
}

// Shard files round trip into plans a task runs, reading the earlier wave's database.
TEST(ShardFile, RoundTripsAndRefusesAnEditedKey) {
    const auto reg = registry();
    const Planned p = plan_of(study_like(4, 1), reg);
    ShardOptions o;
    o.shards = 2;
    const ShardPlan s = make_shards(p.plan, p.all, o);
    testing::TempDir dir("shard_file");
    ShardHeader h;
    h.run = 1;
    h.experiment = "e";
    h.manifest_text = "{}";
    h.database = (dir.path() / "db.sqlite").string();
    write_shard_files(dir.path(), p.plan, p.all, s, h);
    const LoadedShard l = load_shard(shard_file(dir.path(), 1, 0).string(), reg);
    EXPECT_EQ(l.wave, 1);
    EXPECT_EQ(l.jobs, s.waves[1].shards[0].jobs.size());
    ASSERT_EQ(l.databases.size(), 1u);  // the templates, from wave 0's shard
    EXPECT_EQ(std::filesystem::path(l.databases[0]), dir.path() / "wave-0" / "shard-0.sqlite");
    std::size_t read = 0;
    for (std::size_t j = 0; j < l.plan.jobs.size(); ++j) {
        if (l.source[j] >= 0) {
            ++read;
            EXPECT_FALSE(l.only[j]);
        }
    }
    EXPECT_EQ(read, 3u);  // the three templates (add 1, 2, 3) its backprojections read

    // Edited in place, the file is refused, naming the JSON path.
    const auto file = shard_file(dir.path(), 1, 0);
    const pipeline::Json original = pipeline::Json::parse(std::ifstream(file));
    auto refused_with = [&](const pipeline::Json& edited, const std::string& says) {
        std::ofstream(file) << edited.dump();
        try {
            load_shard(file.string(), reg);
            ADD_FAILURE() << "an edited shard file was loaded (expected: " << says << ")";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
        }
    };
    std::size_t sum_variant = 0;  // a variant of toy.sum (its own jobs' parameters)
    while (original["nodes"][original["variants"][sum_variant]["node"].get<std::size_t>()]["stage"] != "toy.sum") ++sum_variant;
    pipeline::Json e = original;
    e["variants"][sum_variant]["params"]["add"] = 9;  // the parameter run, not the one hashed
    refused_with(e, "give other key parameters");
    e["variants"][sum_variant]["key_params"]["add"] = 9;  // both: the key no longer matches
    refused_with(e, "is not the hash of its stage");
    std::size_t own = 0;  // a job of toy.view, which takes one input
    auto stage_of_job = [&](std::size_t j) {
        return original["nodes"][original["variants"][original["jobs"][j]["variant"].get<std::size_t>()]["node"].get<std::size_t>()]["stage"];
    };
    while (!original["jobs"][own]["run"].get<bool>() || stage_of_job(own) != "toy.view") ++own;
    e = original;
    e["jobs"][own]["inputs"].push_back(0);  // an input too many
    refused_with(e, "/jobs/" + std::to_string(own) + "/inputs");
    e = original;
    e["jobs"][own]["variant"] = 99;
    refused_with(e, "no such variant");
    e = original;
    e["read"] = {"../../elsewhere.sqlite"};
    refused_with(e, "outside the run folder");
    e = original;
    e["jobs"] = "not jobs";
    refused_with(e, "/jobs");
    e = original;
    e["shard"] = 1;  // another shard's place: it would publish over that one's database
    refused_with(e, "not this file's place");
    std::ofstream(file) << original.dump();
    EXPECT_NO_THROW(load_shard(file.string(), reg));
    std::ofstream(dir.path() / "not.json") << "{\"format\": \"something else\"}";
    EXPECT_THROW(load_shard((dir.path() / "not.json").string(), reg), std::runtime_error);
}

}  // namespace
}  // namespace chromasweep::scaleout
