#include "toy_stages.hpp"

#include "pipeline/declare.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>

namespace chromasweep::testing {

using pipeline::Json;
using pipeline::ParamType;
using pipeline::StageDef;
using pipeline::Value;

const pipeline::DataType& int_type() {
    static const pipeline::DataType t{
        "Int",
        [](const void* p) {
            const auto v = *static_cast<const std::int64_t*>(p);
            std::vector<std::uint8_t> out(8);
            for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i));
            return out;
        },
        [](std::span<const std::uint8_t> b) -> std::shared_ptr<const void> {
            if (b.size() != 8) throw std::runtime_error("Int: expected 8 bytes");
            std::uint64_t v = 0;
            for (int i = 0; i < 8; ++i) v |= std::uint64_t{b[i]} << (8 * i);
            return std::make_shared<const std::int64_t>(static_cast<std::int64_t>(v));
        }};
    return t;
}

ToyCounters& toy_counters() {
    static ToyCounters c;
    return c;
}

Held::Held(std::int64_t v) : value(v) {
    const long now = ++toy_counters().held_live;
    long peak = toy_counters().held_peak.load();
    while (now > peak && !toy_counters().held_peak.compare_exchange_weak(peak, now)) {
    }
}
Held::Held(const Held& o) : Held(o.value) {}
Held::~Held() { --toy_counters().held_live; }

namespace {

struct ConstantParams {
    std::int64_t value = 0;
    bool fail = false;
    int sleep_ms = 0;
};
struct SumParams {
    std::int64_t add, fail_if;
};
struct Add {
    std::int64_t add = 0;
};

}  // namespace

}  // namespace chromasweep::testing

namespace chromasweep::pipeline {
template <>
const DataType& data_type<std::int64_t>() {
    return testing::int_type();
}
template <>
const DataType& data_type<testing::Held>() {
    static const DataType t{
        "Held",
        [](const void* p) { return testing::int_type().encode(&static_cast<const testing::Held*>(p)->value); },
        [](std::span<const std::uint8_t> b) -> std::shared_ptr<const void> {
            return std::make_shared<const testing::Held>(*static_cast<const std::int64_t*>(testing::int_type().decode(b).get()));
        }};
    return t;
}
}  // namespace chromasweep::pipeline

namespace chromasweep::testing {

void register_toy_stages(pipeline::StageRegistry& reg, const std::string& sum_version) {
    {
        pipeline::Declaration<ConstantParams, std::int64_t> c("toy.constant", "1", "");
        c.ranked();  // for the manifest's rank_with checks
        c.param("value", &ConstantParams::value, pipeline::required, {-1e15, 1e15}, "the value");
        c.flag("fail", &ConstantParams::fail, false, "throw instead");
        c.param("sleep_ms", &ConstantParams::sleep_ms, 0, {0, 60000}, "sleep before returning");
        c.run([](const ConstantParams& p) {
            ++toy_counters().constant;
            if (p.sleep_ms) std::this_thread::sleep_for(std::chrono::milliseconds(p.sleep_ms));
            if (p.fail) throw std::runtime_error("toy.constant asked to fail");
            return p.value;
        });
        reg.add(c.build());
    }

    {
        struct Grouped {
            std::int64_t value = 0, group = 0;
        };
        pipeline::Declaration<Grouped, std::int64_t> g("toy.grouped", "1", "");
        g.param("value", &Grouped::value, pipeline::required, {-1e15, 1e15}, "the value");
        g.param("group", &Grouped::group, 0, {-1e15, 1e15}, "jobs of one group run one after another");
        g.run_together({"group"});
        g.release([] {
            std::lock_guard<std::mutex> lock(toy_counters().m);
            toy_counters().grouped_released.push_back(toy_counters().grouped_order.size());
        });
        g.run([](const Grouped& p) {
            std::lock_guard<std::mutex> lock(toy_counters().m);
            toy_counters().grouped_order.emplace_back(std::this_thread::get_id(), p.group);
            return p.value;
        });
        reg.add(g.build());
    }

    // Variadic inputs: declared by hand, as the engine sees every stage.
    StageDef s;
    s.name = "toy.sum";
    s.version = sum_version;
    s.params = {{"add", ParamType::Int, 0, -1e15, 1e15, {}, false, "added to the sum", false, Json(), {}},
                {"fail_if", ParamType::Int, -999999, -1e15, 1e15, {}, false, "throw when the result equals this", false, Json(), {}}};
    s.inputs = {&int_type()};
    s.variadic_inputs = true;
    s.output = &int_type();
    s.parse = [](const Json& j) -> std::any { return SumParams{j.at("add").get<std::int64_t>(), j.at("fail_if").get<std::int64_t>()}; };
    s.run = [](const std::any& a, std::span<const Value> in, const pipeline::JobContext&) {
        const auto& p = std::any_cast<const SumParams&>(a);
        ++toy_counters().sum;
        std::int64_t total = p.add;
        for (const Value& v : in) total += v.as<std::int64_t>();
        if (total == p.fail_if) throw std::runtime_error("toy.sum reached " + std::to_string(total));
        return pipeline::make_value(total, int_type());
    };
    pipeline::ResultTable results;
    results.spec.name = "toy_results";
    results.spec.columns = {{"value", "INTEGER"}};
    results.rows = [](const Value& v) { return std::vector<pipeline::Row>{{v.as<std::int64_t>()}}; };
    s.results = std::move(results);
    reg.add(std::move(s));

    {
        struct Spin {
            std::int64_t iterations = 0;
        };
        pipeline::Declaration<Spin, std::int64_t, std::int64_t> spin("toy.spin", "1", "");
        spin.param("iterations", &Spin::iterations, 1000000, {0, 1e12}, "busy-loop length");
        spin.run([](const Spin& p, const std::int64_t& in) {
            ++toy_counters().spin;
            std::uint64_t x = static_cast<std::uint64_t>(in) | 1;
            for (std::int64_t i = 0; i < p.iterations; ++i) x = x * 6364136223846793005ull + 1442695040888963407ull;
            return static_cast<std::int64_t>(x >> 40);
        });
        reg.add(spin.build());
    }

    pipeline::Declaration<Add, std::int64_t, std::int64_t> view("toy.view", "1", "");
    view.param("add", &Add::add, 0, {-1e15, 1e15}, "added");
    view.not_stored();
    view.run([](const Add& p, const std::int64_t& in) {
        ++toy_counters().view;
        return in + p.add;
    });
    reg.add(view.build());

    struct None {};
    pipeline::Declaration<None, Held, std::int64_t> hold("toy.hold", "1", "");
    hold.not_stored();
    hold.run([](const None&, const std::int64_t& in) { return Held(in); });
    reg.add(hold.build());
    pipeline::Declaration<Add, Held, Held> bump("toy.bump", "1", "");
    bump.param("add", &Add::add, 0, {-1e15, 1e15}, "added");
    bump.not_stored();
    bump.run([](const Add& p, const Held& in) { return Held(in.value + p.add); });
    reg.add(bump.build());
    pipeline::Declaration<Add, std::int64_t, Held> take("toy.take", "1", "");
    take.param("add", &Add::add, 0, {-1e15, 1e15}, "added");
    take.run([](const Add& p, const Held& in) { return in.value + p.add; });
    reg.add(take.build());
}

pipeline::StageDef path_reader_stage() {
    struct Reader {
        std::string path;
    };
    pipeline::Declaration<Reader, std::int64_t> d("toy.reader", "1", "");
    d.path("path", &Reader::path, "a file");
    d.run([](const Reader&) { return std::int64_t{0}; });
    return d.build();
}

}  // namespace chromasweep::testing
