// What the engine knows of a stage: its name, version, parameters, input and
// output types, whether its result is stored, and the function to call.
//
// The engine never sees a stage's C++ types: values travel type-erased
// (Value), each with a DataType that can encode it to bytes for the cache.
// pipeline/cli/stage_table.cpp is the one recipe that registers every stage.
// Thread-safety: a StageRegistry is filled once, then read from any thread.
#pragma once

#include <any>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

namespace chromasweep::pipeline {

using Json = nlohmann::json;

// A value's type: its name and how it goes to and from the cache.
struct DataType {
    std::string name;
    std::function<std::vector<std::uint8_t>(const void*)> encode;
    std::function<std::shared_ptr<const void>(std::span<const std::uint8_t>)> decode;
};

struct Value {
    std::shared_ptr<const void> data;
    const DataType* type = nullptr;

    template <class T>
    const T& as() const { return *static_cast<const T*>(data.get()); }
};

template <class T>
Value make_value(T v, const DataType& type) {
    return {std::make_shared<const T>(std::move(v)), &type};
}

// A parameter as a manifest writes it.
enum class ParamType { Int, Double, Bool, String, Choice, Path };

struct ParamSpec {
    std::string name;
    ParamType type;
    Json default_value;  // null: required
    double min = -1e300, max = 1e300;   // Int and Double
    std::vector<std::string> choices;   // Choice
    bool choices_case_insensitive = false;
    std::string doc;
};

// Thrown by a stage's parse function for an invalid combination of
// parameter values; `param` names the one to point at.
struct ParamError : std::runtime_error {
    ParamError(std::string param_name, const std::string& what)
        : std::runtime_error(what), param(std::move(param_name)) {}
    std::string param;
};

// A cell of a result row, for the SQL tables behind the views.
using Cell = std::variant<std::int64_t, double, std::string>;

// Rows a stage's result contributes to a SQL table (one table per stage).
struct ResultTable {
    std::string name;
    std::vector<std::pair<std::string, std::string>> columns;  // name, SQL type
    std::function<std::vector<std::vector<Cell>>(const Value&)> rows;
    // Views over <name>_by_experiment (and each other, in order) created with
    // the table: (view name, SELECT).
    std::vector<std::pair<std::string, std::string>> views;
};

// What a running job can see of its context (for error messages and logs).
struct JobContext {
    std::string node;
    std::string key_hex;
};

struct StageDef {
    std::string name;
    std::string version;  // bump to invalidate this stage's results and everything downstream
    std::string doc;
    std::vector<ParamSpec> params;
    std::vector<const DataType*> inputs;  // the types, in order
    bool variadic_inputs = false;          // inputs[0] repeated, one or more times
    const DataType* output = nullptr;
    // false: a view, cheap to rebuild: never stored, recomputed when a
    // consumer needs it (memoisation is a scheduling decision).
    bool persist = true;
    // Canonical params (defaults filled, validated) to the stage's typed
    // params, once per job. Throws ParamError.
    std::function<std::any(const Json&)> parse;
    std::function<Value(const std::any& params, std::span<const Value> inputs, const JobContext&)> run;
    std::optional<ResultTable> results;
    // Files a job reads besides its Path parameters, derived from them (a
    // photo's label mask beside it): their contents join the job's key, as
    // Path parameters' do, so editing one reruns exactly its jobs. Empty: none.
    std::function<std::vector<std::string>(const Json& params)> key_files;
};

class StageRegistry {
public:
    void add(StageDef def);  // throws std::logic_error on a duplicate name
    const StageDef* find(const std::string& name) const;
    std::vector<std::string> names() const;

private:
    std::map<std::string, std::unique_ptr<StageDef>> stages_;
};

}  // namespace chromasweep::pipeline
