// The typed stage declaration (pipeline/declare.hpp): what one line a
// parameter and one line a column generate.
#include <gtest/gtest.h>

#include <filesystem>

#include "pipeline/declare.hpp"
#include "pipeline/executor.hpp"
#include "pipeline/manifest.hpp"
#include "pipeline/plan.hpp"
#include "temp_dir.hpp"
#include "toy_stages.hpp"

namespace chromasweep::pipeline {
namespace {

enum class Colour { Red, Green };

struct Inner {
    int depth = 0;
};

struct Params {
    int count = 0;
    std::uint64_t seed = 0;
    double weight = 0;
    bool on = false;
    Colour colour = Colour::Red;
    std::string name;
    std::vector<int> numbers;
    std::filesystem::path file;
    Inner inner;
};

struct Out {
    std::int64_t value = 0;
    double ratio = 0;
    bool flag = false;
    std::string text;
    std::vector<int> parts;
};

}  // namespace

template <>
const DataType& data_type<Out>() {
    static const DataType t{"Out", [](const void*) { return std::vector<std::uint8_t>(); },
                            [](std::span<const std::uint8_t>) -> std::shared_ptr<const void> { return std::make_shared<const Out>(); }};
    return t;
}

namespace {

std::vector<int> numbers_of(const std::string& s) {
    std::vector<int> out;
    for (char c : s) {
        if (c < '0' || c > '9') throw std::invalid_argument("'" + s + "' has a character that is not a digit");
        out.push_back(c - '0');
    }
    return out;
}

Declaration<Params, Out> full() {
    Declaration<Params, Out> d("test.full", "3", "every kind of parameter");
    d.param("count", &Params::count, 2, {0, 10}, "a count");
    d.param("seed", &Params::seed, required, {0, 9e15}, "a seed");
    d.param("weight", &Params::weight, 0.5, {0.0, 1.0}, "a weight");
    d.flag("on", &Params::on, true, "a switch");
    d.choice("colour", &Params::colour, {{"red", Colour::Red}, {"green", Colour::Green}}, "green", "a colour", true);
    d.text("name", &Params::name, "x", "a name");
    d.text("numbers", &Params::numbers, numbers_of, "123", "digits");
    d.path("file", &Params::file, "a file");
    d.param("depth", nested(&Params::inner, &Inner::depth), 1, {0, 5}, "a nested field");
    d.run([](const Params& p) { return Out{p.count, p.weight, p.on, p.name, p.numbers}; });
    return d;
}

TEST(Declaration, EachParameterLineGivesItsSpec) {
    const StageDef s = full().build();
    EXPECT_EQ(s.name, "test.full");
    EXPECT_EQ(s.version, "3");
    ASSERT_EQ(s.params.size(), 9u);
    const ParamSpec& count = *s.param("count");
    EXPECT_EQ(count.type, ParamType::Int);
    EXPECT_EQ(count.default_value, Json(2));
    EXPECT_EQ(count.min, 0);
    EXPECT_EQ(count.max, 10);
    EXPECT_EQ(count.doc, "a count");
    EXPECT_TRUE(s.param("seed")->default_value.is_null()) << "required";
    EXPECT_EQ(s.param("weight")->type, ParamType::Double);
    EXPECT_EQ(s.param("weight")->default_value.dump(), "0.5");
    EXPECT_EQ(s.param("on")->type, ParamType::Bool);
    EXPECT_EQ(s.param("colour")->type, ParamType::Choice);
    EXPECT_EQ(s.param("colour")->choices, (std::vector<std::string>{"red", "green"}));
    EXPECT_TRUE(s.param("colour")->choices_case_insensitive);
    EXPECT_EQ(s.param("numbers")->type, ParamType::String);
    EXPECT_EQ(s.param("file")->type, ParamType::Path);
    EXPECT_EQ(s.param("depth")->default_value, Json(1));
    EXPECT_EQ(s.param("nothing"), nullptr);
    EXPECT_EQ(s.output, &data_type<Out>());
    EXPECT_TRUE(s.inputs.empty());
}

TEST(Declaration, ParseBindsEveryValueToItsField) {
    const StageDef s = full().build();
    const Json j = {{"count", 7}, {"seed", 9000000000000000}, {"weight", 0.25}, {"on", false}, {"colour", "green"},
                    {"name", "abc"}, {"numbers", "407"}, {"file", "/tmp/f"}, {"depth", 4}};
    const auto p = std::any_cast<Params>(s.parse(j));
    EXPECT_EQ(p.count, 7);
    EXPECT_EQ(p.seed, 9000000000000000u);
    EXPECT_EQ(p.weight, 0.25);
    EXPECT_FALSE(p.on);
    EXPECT_EQ(p.colour, Colour::Green);
    EXPECT_EQ(p.name, "abc");
    EXPECT_EQ(p.numbers, (std::vector<int>{4, 0, 7}));
    EXPECT_EQ(p.file, "/tmp/f");
    EXPECT_EQ(p.inner.depth, 4);
}

TEST(Declaration, AConversionErrorIsTheParametersError) {
    const StageDef s = full().build();
    Json j = {{"count", 7}, {"seed", 1}, {"weight", 0.25}, {"on", false}, {"colour", "red"}, {"name", "abc"}, {"numbers", "4x"}, {"file", "f"}, {"depth", 0}};
    try {
        s.parse(j);
        FAIL() << "parsed";
    } catch (const ParamError& e) {
        EXPECT_EQ(e.param, "numbers");
        EXPECT_NE(std::string(e.what()).find("not a digit"), std::string::npos) << e.what();
    }
}

TEST(Declaration, ChecksSeeTheParsedParameters) {
    Declaration<Params, Out> d = full();
    d.check([](const Params& p) {
        if (p.on && p.count == 0) throw ParamError("count", "a switch on needs a count");
    });
    const StageDef s = d.build();
    Json j = {{"count", 0}, {"seed", 1}, {"weight", 0.25}, {"on", true}, {"colour", "red"}, {"name", ""}, {"numbers", ""}, {"file", "f"}, {"depth", 0}};
    EXPECT_THROW(s.parse(j), ParamError);
    j["on"] = false;
    EXPECT_NO_THROW(s.parse(j));
}

TEST(Declaration, MisdeclarationsAreCaught) {
    Declaration<Params, Out> twice("test.twice", "1", "");
    twice.param("count", &Params::count, 1, {0, 2}, "");
    EXPECT_THROW(twice.param("count", &Params::count, 1, {0, 2}, ""), std::logic_error);
    Declaration<Params, Out> no_run("test.norun", "1", "");
    EXPECT_THROW(no_run.build(), std::logic_error);
    Declaration<Params, Out> view_only("test.views", "1", "");
    view_only.run([](const Params&) { return Out{}; });
    view_only.view("v", "SELECT 1");
    EXPECT_THROW(view_only.build(), std::logic_error) << "views need a result table";
    Declaration<Params, Out> grouped("test.grouped", "1", "");
    grouped.param("count", &Params::count, 1, {0, 2}, "");
    EXPECT_THROW(grouped.run_together({"count", "camera"}), std::logic_error) << "run_together names a parameter the stage lacks";
    grouped.run_together({"count"});
    grouped.run([](const Params&) { return Out{}; });
    EXPECT_EQ(grouped.build().run_together, std::vector<std::string>{"count"});
}

TEST(Declaration, EachColumnLineGivesItsTypeAndItsCells) {
    Declaration<Params, Out> d = full();
    d.results("test_rows", "2")
        .column("value", &Out::value)
        .column("ratio", &Out::ratio)
        .column("flag", &Out::flag)
        .column("text", &Out::text)
        .column("twice", [](const Out& o) { return 2 * o.value; });
    d.view("test_view", "SELECT 1");
    const StageDef s = d.build();
    ASSERT_TRUE(s.results);
    EXPECT_EQ(s.results->spec.name, "test_rows");
    EXPECT_EQ(s.results->spec.version, "2");
    const std::vector<db::ResultColumn> want{{"value", "INTEGER"}, {"ratio", "REAL"}, {"flag", "INTEGER"}, {"text", "TEXT"}, {"twice", "INTEGER"}};
    EXPECT_EQ(s.results->spec.columns, want);
    ASSERT_EQ(s.results->spec.views.size(), 1u);
    const auto rows = s.results->rows(make_value(Out{21, 0.5, true, "t", {}}, data_type<Out>()));
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0], (Row{std::int64_t{21}, 0.5, std::int64_t{1}, std::string("t"), std::int64_t{42}}));
}

TEST(Declaration, ManyRowsAJobFromARowFunction) {
    Declaration<Params, Out> d = full();
    d.results<int>("test_parts", [](const Out& o) { return o.parts; })
        .key("part", [](int x) { return x; })
        .column("square", [](int x) { return x * x; });
    const StageDef s = d.build();
    const auto rows = s.results->rows(make_value(Out{0, 0, false, "", {3, 4}}, data_type<Out>()));
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[1], (Row{std::int64_t{4}, std::int64_t{16}}));
}

TEST(Declaration, RunGetsTypedInputs) {
    struct Add {
        std::int64_t add = 0;
    };
    Declaration<Add, std::int64_t, std::int64_t, std::int64_t> d("test.add2", "1", "");
    d.param("add", &Add::add, 0, {-100, 100}, "");
    d.run([](const Add& p, const std::int64_t& a, const std::int64_t& b) { return a + b + p.add; });
    const StageDef s = d.build();
    ASSERT_EQ(s.inputs.size(), 2u);
    EXPECT_EQ(s.inputs[0], &testing::int_type());
    const std::vector<Value> in{make_value<std::int64_t>(2, testing::int_type()), make_value<std::int64_t>(3, testing::int_type())};
    const Value v = s.run(s.parse(Json{{"add", 10}}), in, JobContext{});
    EXPECT_EQ(v.type, &testing::int_type());
    EXPECT_EQ(v.as<std::int64_t>(), 15);
    EXPECT_THROW(s.run(s.parse(Json{{"add", 10}}), std::span<const Value>(in.data(), 1), JobContext{}), std::logic_error);
}

TEST(Declaration, RunMayKeepAnInputAlive) {
    struct None {};
    Declaration<None, std::int64_t, std::int64_t> d("test.keep", "1", "");
    long seen = 0;
    d.run([&seen](const None&, std::shared_ptr<const std::int64_t> in) {
        seen = in.use_count();
        return *in;
    });
    const StageDef s = d.build();
    const std::vector<Value> in{make_value<std::int64_t>(5, testing::int_type())};
    EXPECT_EQ(s.run(s.parse(Json::object()), in, JobContext{}).as<std::int64_t>(), 5);
    EXPECT_GE(seen, 2) << "the run function held the input itself, not a copy";
}

// Through the engine: a declared stage's rows land in its table, and the
// table knows how to rebuild them from the artifact.
TEST(Declaration, RowsReachTheirTableThroughTheEngine) {
    const testing::TempDir dir("declare");
    struct V {
        std::int64_t value = 0;
    };
    Declaration<V, std::int64_t> d("test.rows", "1", "");
    d.param("value", &V::value, required, {0, 100}, "");
    d.run([](const V& p) { return p.value; });
    d.results("test_values").column("squared", [](const std::int64_t& v) { return v * v; }).column("value", [](const std::int64_t& v) { return v; });
    StageRegistry reg;
    reg.add(d.build());
    const db::ResultTableSpec& spec = *reg.result_tables().at(0);
    EXPECT_EQ(spec.stage, "test.rows");
    ASSERT_TRUE(spec.rows_from_artifact);
    const Manifest m = parse_manifest(R"({"experiment": "e", "nodes": {"n": {"stage": "test.rows", "sweep": {"value": [3, 5]}}}})", "m.json",
                                      dir.path(), reg);
    const Plan plan = make_plan(m);
    const std::string path = (dir.path() / "r.sqlite").string();
    db::Store store(path);
    const auto row = store.upsert_experiment("e", "{}", "m.json", dir.path().string(), db::RunStatus::Running);
    RunOptions o;
    o.progress = ProgressMode::None;
    const RunSummary sum = run_plan(plan, store, row.id, o);
    EXPECT_EQ(sum.status, db::RunStatus::Complete) << (sum.failures.empty() ? "" : sum.failures[0]);
    db::Statement st(store.db(), "SELECT value, squared FROM test_values ORDER BY value");
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.column_int(0), 3);
    EXPECT_EQ(st.column_int(1), 9);
    ASSERT_TRUE(st.step());
    EXPECT_EQ(st.column_int(1), 25);
    const auto artifact = store.read_artifact(plan.jobs[1].key.hex());
    ASSERT_TRUE(artifact);
    EXPECT_EQ(spec.rows_from_artifact(*artifact), (std::vector<Row>{{std::int64_t{25}, std::int64_t{5}}}));
}

TEST(StageRegistry, TwoStagesCannotShareATable) {
    auto stage = [](const char* name) {
        Declaration<NoParams, std::int64_t> d(name, "1", "");
        d.run([](const NoParams&) { return std::int64_t{1}; });
        d.results("shared").column("v", [](const std::int64_t& v) { return v; });
        return d.build();
    };
    StageRegistry reg;
    reg.add(stage("a"));
    EXPECT_THROW(reg.add(stage("b")), std::logic_error);
}

}  // namespace
}  // namespace chromasweep::pipeline
