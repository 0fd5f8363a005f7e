#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "pipeline/manifest.hpp"
#include "temp_dir.hpp"
#include "toy_stages.hpp"

namespace chromasweep::pipeline {
namespace {

const StageRegistry& registry() {
    static const StageRegistry r = [] {
        StageRegistry x;
        testing::register_toy_stages(x);
        return x;
    }();
    return r;
}

Manifest parse(const std::string& text) { return parse_manifest(text, "m.json", ".", registry()); }

std::vector<ManifestIssue> issues_of(const std::string& text) {
    try {
        parse(text);
    } catch (const ManifestError& e) {
        return e.issues();
    }
    return {};
}

TEST(Manifest, ValidManifestParsesWithDefaultsFilled) {
    const Manifest m = parse(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "params": {"value": 3}},
        "b": {"stage": "toy.sum", "inputs": ["a"], "sweep": {"add": [1, 2]}}}})");
    EXPECT_EQ(m.experiment, "e");
    EXPECT_EQ(m.database, "results/e.sqlite");
    ASSERT_EQ(m.nodes.size(), 2u);
    EXPECT_EQ(m.nodes[0].params.at("fail"), false);
    EXPECT_EQ(m.nodes[0].params.at("sleep_ms"), 0);
    ASSERT_EQ(m.nodes[1].dims.size(), 1u);
    EXPECT_EQ(m.nodes[1].dims[0].values.size(), 2u);
}

TEST(Manifest, RankWithIsKeptOnTheNode) {
    const Manifest m = parse(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "params": {"value": 3}},
        "b": {"stage": "toy.constant", "params": {"value": 3}, "rank_with": "a"}}})");
    for (const NodeSpec& n : m.nodes) EXPECT_EQ(n.rank_with, n.name == "b" ? "a" : "");
}

TEST(Manifest, NodesAreOrderedInputsFirst) {
    const Manifest m = parse(R"({"experiment": "e", "nodes": {
        "late": {"stage": "toy.sum", "inputs": ["early"]},
        "early": {"stage": "toy.constant", "params": {"value": 1}}}})");
    EXPECT_EQ(m.nodes[0].name, "early");
    EXPECT_EQ(m.nodes[1].name, "late");
}

struct BadCase {
    const char* what;
    const char* json;
    const char* pointer;
    const char* message;
};

class MalformedManifest : public ::testing::TestWithParam<BadCase> {};

TEST_P(MalformedManifest, IsRejectedNamingThePointer) {
    const BadCase& c = GetParam();
    const auto issues = issues_of(c.json);
    ASSERT_FALSE(issues.empty()) << c.what << ": accepted";
    bool found = false;
    std::string all;
    for (const auto& i : issues) {
        all += i.pointer + ": " + i.message + "\n";
        if (i.pointer == c.pointer && i.message.find(c.message) != std::string::npos) found = true;
    }
    EXPECT_TRUE(found) << c.what << ": wanted " << c.pointer << ": ..." << c.message << "...\ngot:\n" << all;
}

const BadCase kBad[] = {
    {"not JSON", R"({"experiment": )", "/experiment", "not valid JSON at line 1"},
    {"not an object", R"([1, 2])", "", "a manifest is a JSON object"},
    {"unknown top key", R"({"experiment": "e", "nodez": {}, "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}}})",
     "/nodez", "unknown key 'nodez'"},
    {"no experiment", R"({"nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}}})", "/experiment", "missing"},
    {"bad experiment name", R"({"experiment": "a b", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}}})",
     "/experiment", "letters, digits"},
    {"no nodes", R"({"experiment": "e", "nodes": {}})", "/nodes", "non-empty object"},
    {"unknown stage", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.sun"}}})", "/nodes/a/stage",
     "unknown stage 'toy.sun' (known: toy.bump, toy.constant, toy.grouped, toy.hold, toy.spin, toy.sum, toy.take, toy.view); did you mean 'toy.sum'?"},
    {"misspelt parameter", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"valeu": 1}}}})",
     "/nodes/a/params/valeu", "unknown parameter 'valeu' of stage toy.constant"},
    {"suggestion", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"valeu": 1}}}})",
     "/nodes/a/params/valeu", "did you mean 'value'?"},
    {"missing required", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant"}}})", "/nodes/a/params",
     "needs parameter 'value'"},
    {"wrong type", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": "3"}}}})",
     "/nodes/a/params/value", "expected an integer, got a string"},
    {"wrong type bool", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1, "fail": 1}}}})",
     "/nodes/a/params/fail", "expected true or false"},
    {"out of range", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1, "sleep_ms": -5}}}})",
     "/nodes/a/params/sleep_ms", "-5 is outside [0, 60000]"},
    {"sweep value out of range",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "sweep": {"sleep_ms": [1, 2, 70000]}}}})",
     "/nodes/a/sweep/sleep_ms/2", "70000 is outside"},
    {"list in params", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": [1, 2]}}}})",
     "/nodes/a/params/value", "put them under /nodes/a/sweep/value"},
    {"empty sweep", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": []}}}})",
     "/nodes/a/sweep/value", "an empty array"},
    {"given twice",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "sweep": {"value": [1, 2]}}}})",
     "/nodes/a/sweep/value", "more than once"},
    {"zip lengths", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "zip": [{"value": [1, 2], "sleep_ms": [1]}]}}})",
     "/nodes/a/zip/0/sleep_ms", "equal lengths"},
    {"missing input", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}},
                                                       "b": {"stage": "toy.sum", "inputs": ["c"]}}})",
     "/nodes/b/inputs/0", "missing input node 'c'"},
    {"wrong arity", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "inputs": ["a"]}}})",
     "/nodes/a/inputs", "takes 0 inputs, got 1"},
    {"cycle", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.sum", "inputs": ["b"]}, "b": {"stage": "toy.sum", "inputs": ["a"]}}})",
     "/nodes/b/inputs", "cycle: a -> b -> a"},
    {"unknown node key", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "sweeps": {}}}})",
     "/nodes/a/sweeps", "unknown key 'sweeps' in a node"},
    {"dimension swept twice", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                                               "b": {"stage": "toy.spin", "inputs": ["a"]},
                                                               "c": {"stage": "toy.constant", "sweep": {"value": [3]}},
                                                               "d": {"stage": "toy.sum", "inputs": ["b", "c"], "sweep": {"add": [1]}},
                                                               "e": {"stage": "toy.sum", "inputs": ["a"], "sweep": {"add": [1]}},
                                                               "f": {"stage": "toy.sum", "inputs": ["e"], "sweep": {"add": [2]}}}})",
     "/nodes/f", "parameter 'add' is swept here and also upstream by node 'e'"},
    // Strictness: what a JSON reader would let through silently.
    {"duplicate parameter", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1, "value": 2}}}})",
     "/nodes/a/params/value", "'value' is given twice in this object"},
    {"duplicate node", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}, "a": {"stage": "toy.sum"}}})",
     "/nodes/a", "'a' is given twice in this object"},
    {"duplicate top key", R"({"experiment": "e", "experiment": "f", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}}})",
     "/experiment", "'experiment' is given twice"},
    {"duplicate sweep value", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 1]}}}})",
     "/nodes/a/sweep/value/2", "value 1 listed twice (also at 0)"},
    {"duplicate zip values", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "zip": [{"value": [1, 1], "sleep_ms": [5, 5]}]}}})",
     "/nodes/a/zip/0/value/1", "values (1, 5) listed twice (also at 0)"},
    {"description not a string", R"({"experiment": "e", "description": 5, "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}}})",
     "/description", "the description is a string, got an integer"},
    {"doc not a string", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "doc": [], "params": {"value": 1}}}})",
     "/nodes/a/doc", "doc is a string, got an array"},
    {"empty node name", R"({"experiment": "e", "nodes": {"": {"stage": "toy.constant", "params": {"value": 1}}}})", "/nodes/",
     "a node name uses letters, digits"},
    {"node name with a space", R"({"experiment": "e", "nodes": {"a b": {"stage": "toy.constant", "params": {"value": 1}}}})", "/nodes/a b",
     "a node name uses letters, digits"},
    {"number too large", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1e400}}}})", "/nodes/a/params/value",
     "number overflow parsing '1e400'"},
    // Gathered inputs.
    {"gather over a dimension the input lacks",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                      "b": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "valeu"}]}}})",
     "/nodes/b/inputs/0/gather", "node 'a' does not vary along 'valeu' (its dimensions: value); did you mean 'value'?"},
    {"gather into a stage that takes one job per input",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                      "b": {"stage": "toy.spin", "inputs": [{"node": "a", "gather": ["value"]}]}}})",
     "/nodes/b/inputs/0", "stage toy.spin takes one job per input; a gathered input goes to a stage that takes a list"},
    {"gather without a node",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                      "b": {"stage": "toy.sum", "inputs": [{"gather": "value"}]}}})",
     "/nodes/b/inputs/0/node", "a gathered input names its node"},
    {"gather of nothing",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                      "b": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": []}]}}})",
     "/nodes/b/inputs/0/gather", "names one or more dimensions"},
    {"gather a dimension twice",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                      "b": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": ["value", "value"]}]}}})",
     "/nodes/b/inputs/0/gather/1", "dimension 'value' listed twice"},
    {"unknown key of an input",
     R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
                                      "b": {"stage": "toy.sum", "inputs": [{"node": "a", "gather": "value", "over": 1}]}}})",
     "/nodes/b/inputs/0/over", "unknown key 'over' of an input (known: node, gather)"},
    {"an input of another type", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}},
                                                                  "b": {"stage": "toy.sum", "inputs": [5]}}})",
     "/nodes/b/inputs/0", "an input is a node name or {\"node\": NAME, \"gather\": [DIMENSION, ...]}, got an integer"},
    {"integer told exactly", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 9000000000000001}}}})",
     "/nodes/a/params/value", "9000000000000001 is outside [-1000000000000000, 1000000000000000]"},
    {"rank_with an unknown node", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "rank_with": "zz"}}})",
     "/nodes/a/rank_with", "no node 'zz' to rank with"},
    {"rank_with itself", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "rank_with": "a"}}})",
     "/nodes/a/rank_with", "not itself"},
    {"rank_with a chain", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}},
        "b": {"stage": "toy.constant", "params": {"value": 2}, "rank_with": "a"},
        "c": {"stage": "toy.constant", "params": {"value": 3}, "rank_with": "b"}}})",
     "/nodes/c/rank_with", "node 'b' ranks with 'a' itself: name that node"},
    {"rank_with another stage", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}},
        "b": {"stage": "toy.sum", "inputs": ["a"], "rank_with": "a"}}})",
     "/nodes/b/rank_with", "rankings join results of one stage"},
    {"rank_with empty", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "rank_with": ""}}})",
     "/nodes/a/rank_with", "rank_with names a node, got an empty string"},
    {"rank_with a stage without rankings", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}},
        "b": {"stage": "toy.sum", "inputs": ["a"]}, "c": {"stage": "toy.sum", "inputs": ["a"], "rank_with": "b"}}})",
     "/nodes/c/rank_with", "stage toy.sum has none"},
    {"rank_with other parameters", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}},
        "b": {"stage": "toy.constant", "params": {"value": 2}, "rank_with": "a"}}})",
     "/nodes/b/rank_with", "joined results must be scored alike"},
    {"rank_with other sweeps", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": [1, 2]}},
        "b": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}, "rank_with": "a"}}})",
     "/nodes/b/rank_with", "sweeps its own parameters otherwise"},
    {"rank_with not a string", R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}, "rank_with": 3}}})",
     "/nodes/a/rank_with", "rank_with names a node, got an integer"},
};

INSTANTIATE_TEST_SUITE_P(Table, MalformedManifest, ::testing::ValuesIn(kBad), [](const ::testing::TestParamInfo<BadCase>& p) {
    std::string n = p.param.what;
    for (char& ch : n)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    return n;
});

TEST(Manifest, ReportsEveryProblemNotJustTheFirst) {
    const auto issues = issues_of(R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "params": {"value": "x", "fail": 3}},
        "b": {"stage": "nope"}}})");
    EXPECT_EQ(issues.size(), 3u);
}

TEST(Manifest, MissingSourceFileIsNamed) {
    StageRegistry reg;
    reg.add(testing::path_reader_stage());
    try {
        parse_manifest(R"({"experiment": "e", "nodes": {"r": {"stage": "toy.reader", "params": {"path": "no/such.png"}}}})", "m.json", "/tmp", reg);
        FAIL() << "accepted";
    } catch (const ManifestError& e) {
        ASSERT_EQ(e.issues().size(), 1u);
        EXPECT_EQ(e.issues()[0].pointer, "/nodes/r/params/path");
        EXPECT_NE(e.issues()[0].message.find("source file not found: /tmp/no/such.png"), std::string::npos) << e.issues()[0].message;
        EXPECT_NE(std::string(e.what()).find("m.json: /nodes/r/params/path: source file not found"), std::string::npos);
    }
}

TEST(Manifest, VariablesAreSubstitutedInEveryStringOfTheNodes) {
    testing::TempDir dir("chromasweep_vars");
    std::ofstream(dir.path() / "a.png") << "x";
    StageRegistry reg;
    reg.add(testing::path_reader_stage());
    const Manifest m = parse_manifest(R"({"experiment": "e", "vars": {"folder": "sub", "name": "a"},
        "nodes": {"r": {"stage": "toy.reader", "params": {"path": "${name}.png"}}}})", "m.json", dir.path(), reg);
    EXPECT_EQ(m.nodes[0].params.at("path"), (dir.path() / "a.png").string());
    try {
        parse_manifest(R"({"experiment": "e", "vars": {"folder": "sub"},
            "nodes": {"r": {"stage": "toy.reader", "params": {"path": "${fodler}/a.png"}}}})", "m.json", dir.path(), reg);
        FAIL() << "accepted an unknown variable";
    } catch (const ManifestError& e) {
        // The first issue is the variable (the path it left unresolved is reported after it).
        ASSERT_FALSE(e.issues().empty());
        EXPECT_EQ(e.issues()[0].pointer, "/nodes/r/params/path");
        EXPECT_NE(e.issues()[0].message.find("unknown variable ${fodler}"), std::string::npos) << e.issues()[0].message;
        EXPECT_NE(e.issues()[0].message.find("did you mean 'folder'"), std::string::npos) << e.issues()[0].message;
    }
    const auto issues = issues_of(R"({"experiment": "e", "vars": {"n": 3}, "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1}}}})");
    ASSERT_EQ(issues.size(), 1u);
    EXPECT_EQ(issues[0].pointer, "/vars/n");
}

TEST(Manifest, AFileListingSweepsTheMatchingFilesSortedWithExclusions) {
    testing::TempDir dir("chromasweep_listing");
    std::filesystem::create_directories(dir.path() / "images");
    for (const char* f : {"c.png", "a.png", "b.png", "notes.txt"}) std::ofstream(dir.path() / "images" / f) << f;
    StageRegistry reg;
    reg.add(testing::path_reader_stage());
    const Manifest m = parse_manifest(R"({"experiment": "e", "nodes": {"r": {"stage": "toy.reader",
        "sweep": {"path": {"files": "images/*.png", "exclude": ["images/b.png"]}}}}})", "m.json", dir.path(), reg);
    ASSERT_EQ(m.nodes[0].dims.size(), 1u);
    const auto& values = m.nodes[0].dims[0].values;
    ASSERT_EQ(values.size(), 2u);
    EXPECT_EQ(values[0][0], (dir.path() / "images" / "a.png").string());
    EXPECT_EQ(values[1][0], (dir.path() / "images" / "c.png").string());
    auto fails = [&](const std::string& listing, const std::string& pointer, const std::string& words) {
        try {
            parse_manifest(R"({"experiment": "e", "nodes": {"r": {"stage": "toy.reader", "sweep": {"path": )" + listing + "}}}}", "m.json",
                           dir.path(), reg);
            ADD_FAILURE() << "accepted " << listing;
        } catch (const ManifestError& e) {
            ASSERT_FALSE(e.issues().empty());
            EXPECT_EQ(e.issues()[0].pointer, pointer) << listing;
            EXPECT_NE(e.issues()[0].message.find(words), std::string::npos) << e.issues()[0].message;
        }
    };
    fails(R"({"files": "images/*.jpg"})", "/nodes/r/sweep/path/files", "no file in");
    fails(R"({"files": "nowhere/*.png"})", "/nodes/r/sweep/path/files", "folder not found");
    fails(R"({"files": "images/*.png", "exclude": ["images/a.png", "images/b.png", "images/c.png"]})", "/nodes/r/sweep/path/files",
          "after the exclusions");
    fails(R"({"files": "images/*.png", "skip": []})", "/nodes/r/sweep/path/skip", "unknown key 'skip'");
    const auto issues = issues_of(R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "sweep": {"value": {"files": "*.png"}}}}})");
    ASSERT_FALSE(issues.empty());
    EXPECT_NE(issues[0].message.find("sweeps a path parameter"), std::string::npos) << issues[0].message;
}

TEST(Manifest, UnreadableFileIsAManifestError) {
    EXPECT_THROW(load_manifest("/nonexistent/manifest.json", registry()), ManifestError);
}

}  // namespace
}  // namespace chromasweep::pipeline
