// What the engine knows of a stage: its name, version, parameters, input and
// output types, whether its result is stored, and the function to call.
//
// The engine never sees a stage's C++ types: values travel type-erased
// (Value), each with a DataType that can encode it to bytes for the cache.
// Stages are declared with the typed builder of pipeline/declare.hpp, one
// file a stage in pipeline/registry/, and registered in
// pipeline/registry/registry.cpp.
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
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "db/store.hpp"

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
    // A convention (docs/conventions.md): a way of doing one step that the
    // study's authors did differently. At its default it leaves a job's key
    // as it was before the parameter existed (results stored then stay
    // cached); "conventions": "study" in a manifest sets it to study_value
    // wherever a node does not set it.
    // A convention that does nothing for some values of the others (the
    // rounding of an image that is not normalised) says so here: where it
    // does not apply it is left out of the key as at its default, and jobs
    // it cannot change are shared.
    bool convention = false;
    Json study_value;
    std::function<bool(const Json& params)> convention_applies;
    // Added to a stage after results were stored: at its default it is left
    // out of the key too, so those results stay cached. An optional file
    // (a Path whose default is "", none) is always so.
    bool omit_default = false;
    // Places a job in the experiment without changing what it computes (the
    // cross-validation fold of a photo): a coordinate other nodes join on,
    // never in the key, so jobs that differ only in it are one job.
    bool placement = false;
    // A Path read only in part (one image's records of a COCO file): its
    // content is not in the key; the stage's key_text says what of it is.
    bool read_in_part = false;
};

// Thrown by a stage's parse function for an invalid combination of
// parameter values; `param` names the one to point at.
struct ParamError : std::runtime_error {
    ParamError(std::string param_name, const std::string& what)
        : std::runtime_error(what), param(std::move(param_name)) {}
    std::string param;
};

using Cell = db::Cell;
using Row = db::Row;

// Rows a stage's result contributes to its SQL table (one table a stage).
struct ResultTable {
    // The table, its columns and views; StageRegistry::add fills in its
    // stage and how to rebuild its rows from a stored artifact.
    db::ResultTableSpec spec;
    // One job's rows, each with a cell for every column, in order.
    std::function<std::vector<Row>(const Value&)> rows;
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
    // Its results are ranked with intervals, paired unit by unit (the
    // backproject stage's detectability): a node of it may join another's
    // rankings with "rank_with" (manifest.md).
    bool ranked = false;
    // Canonical params (defaults filled, validated) to the stage's typed
    // params, once per job. Throws ParamError.
    std::function<std::any(const Json&)> parse;
    // The stage's function. Whatever it throws fails its job, not the run.
    std::function<Value(const std::any& params, std::span<const Value> inputs, const JobContext&)> run;
    std::optional<ResultTable> results;
    // Files a job reads besides its Path parameters, derived from its typed
    // params (a photo's label mask beside it): their contents join the job's
    // key, as Path parameters' do, so editing one reruns exactly its jobs.
    // Empty: none.
    std::function<std::vector<std::string>(const std::any& params)> key_files;
    // What a job reads of files it reads only in part (read_in_part Paths),
    // as canonical text: it joins the key ("$part"), so editing one image's
    // annotations in a shared file reruns that image's jobs only. Throws
    // std::exception for a file it cannot read (a planning error). Empty: none.
    std::function<std::string(const std::any& params)> key_text;
    // A change to the stage that alters the results of some jobs only: each
    // revision whose predicate holds for a job's canonical params joins its
    // key ("$revisions"), so exactly those jobs and what reads them rerun,
    // where bumping `version` would rerun them all.
    struct Revision {
        std::string tag;
        std::function<bool(const Json& params)> applies;
    };
    std::vector<Revision> revisions;
    // Parameters whose values, when equal, let jobs share work the stage
    // keeps between them (the render stage's shape and camera: its centre
    // rays, stages/render/study_render.hpp): the executor starts a node's
    // jobs that are ready at once grouped by them, so a group's jobs run one
    // after another. Order only: no result depends on it. Empty: plan order.
    std::vector<std::string> run_together;
    // Drops what the stage keeps between its jobs (its memo), once a run has
    // finished every job of the stage it runs (of all its nodes); the next
    // run's jobs start without it. Must not throw. Empty: nothing kept.
    std::function<void()> release;

    // The parameter of this name, or nullptr.
    const ParamSpec* param(std::string_view name) const;
};

class StageRegistry {
public:
    // Throws std::logic_error on a duplicate name, a stage without output,
    // parse or run, or a result table whose name another stage uses.
    void add(StageDef def);
    const StageDef* find(const std::string& name) const;
    std::vector<std::string> names() const;
    // Every stage's result table, in name order of the stages.
    std::vector<const db::ResultTableSpec*> result_tables() const;

private:
    std::map<std::string, std::unique_ptr<StageDef>> stages_;
};

}  // namespace chromasweep::pipeline
