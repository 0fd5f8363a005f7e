#include "toy_stages.hpp"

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

namespace {

struct ConstantParams {
    std::int64_t value;
    bool fail;
    int sleep_ms;
};
struct SumParams {
    std::int64_t add, fail_if;
};

}  // namespace

void register_toy_stages(pipeline::StageRegistry& reg, const std::string& sum_version) {
    StageDef c;
    c.name = "toy.constant";
    c.version = "1";
    c.params = {{"value", ParamType::Int, Json(), -1e15, 1e15, {}, false, "the value"},
                {"fail", ParamType::Bool, false, 0, 0, {}, false, "throw instead"},
                {"sleep_ms", ParamType::Int, 0, 0, 60000, {}, false, "sleep before returning"}};
    c.output = &int_type();
    c.parse = [](const Json& j) -> std::any {
        return ConstantParams{j.at("value").get<std::int64_t>(), j.at("fail").get<bool>(), j.at("sleep_ms").get<int>()};
    };
    c.run = [](const std::any& a, std::span<const Value>, const pipeline::JobContext&) {
        const auto& p = std::any_cast<const ConstantParams&>(a);
        ++toy_counters().constant;
        if (p.sleep_ms) std::this_thread::sleep_for(std::chrono::milliseconds(p.sleep_ms));
        if (p.fail) throw std::runtime_error("toy.constant asked to fail");
        return pipeline::make_value(p.value, int_type());
    };
    reg.add(std::move(c));

    StageDef s;
    s.name = "toy.sum";
    s.version = sum_version;
    s.params = {{"add", ParamType::Int, 0, -1e15, 1e15, {}, false, "added to the sum"},
                {"fail_if", ParamType::Int, -999999, -1e15, 1e15, {}, false, "throw when the result equals this"}};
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
    s.results = pipeline::ResultTable{"toy_results", {{"value", "INTEGER"}}, [](const Value& v) {
                                          return std::vector<std::vector<pipeline::Cell>>{{v.as<std::int64_t>()}};
                                      },
                                      {}};
    reg.add(std::move(s));

    StageDef spin;
    spin.name = "toy.spin";
    spin.version = "1";
    spin.params = {{"iterations", ParamType::Int, 1000000, 0, 1e12, {}, false, "busy-loop length"}};
    spin.inputs = {&int_type()};
    spin.output = &int_type();
    spin.parse = [](const Json& j) -> std::any { return j.at("iterations").get<std::int64_t>(); };
    spin.run = [](const std::any& a, std::span<const Value> in, const pipeline::JobContext&) {
        ++toy_counters().spin;
        std::uint64_t x = static_cast<std::uint64_t>(in[0].as<std::int64_t>()) | 1;
        for (std::int64_t i = 0, n = std::any_cast<std::int64_t>(a); i < n; ++i) x = x * 6364136223846793005ull + 1442695040888963407ull;
        return pipeline::make_value(static_cast<std::int64_t>(x >> 40), int_type());
    };
    reg.add(std::move(spin));

    StageDef view;
    view.name = "toy.view";
    view.version = "1";
    view.params = {{"add", ParamType::Int, 0, -1e15, 1e15, {}, false, "added"}};
    view.inputs = {&int_type()};
    view.output = &int_type();
    view.persist = false;
    view.parse = [](const Json& j) -> std::any { return j.at("add").get<std::int64_t>(); };
    view.run = [](const std::any& a, std::span<const Value> in, const pipeline::JobContext&) {
        ++toy_counters().view;
        return pipeline::make_value(in[0].as<std::int64_t>() + std::any_cast<std::int64_t>(a), int_type());
    };
    reg.add(std::move(view));
}

pipeline::StageDef path_reader_stage() {
    StageDef d;
    d.name = "toy.reader";
    d.version = "1";
    d.params = {{"path", ParamType::Path, Json(), 0, 0, {}, false, "a file"}};
    d.output = &int_type();
    d.parse = [](const Json&) -> std::any { return 0; };
    d.run = [](const std::any&, std::span<const Value>, const pipeline::JobContext&) {
        return pipeline::make_value<std::int64_t>(0, int_type());
    };
    return d;
}

}  // namespace chromasweep::testing
