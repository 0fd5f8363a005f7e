// A Plan: the jobs a manifest expands to, each with its key, before anything runs.
//
// A node's own sweep and zip dimensions multiply into variants. A job's
// coordinates are the swept values along its whole ancestry; a node with
// several inputs pairs those input jobs that agree on every dimension they
// share (a natural join), so a detector picks the template of the same
// colour space, not every template. The key of a job hashes its stage name
// and version, its canonical parameters (a source file counts by its content
// hash, not its path), and the keys of its inputs, in order.
// Thread-safety: a Plan is immutable once made.
#pragma once

#include <any>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/key.hpp"
#include "pipeline/manifest.hpp"

namespace chromasweep::pipeline {

struct Coord {
    std::uint32_t dim;    // index into Plan::dim_names
    std::uint32_t value;  // index into Plan::dim_values (compact JSON text)
    bool operator==(const Coord&) const = default;
};

struct Variant {
    Json params;        // what the stage is given: canonical, absolute paths
    Json key_params;    // what the key hashes: source paths replaced by content hashes
    std::string key_text;  // key_params.dump(), made once (1.2 M jobs of the paper sweep share 182 variants)
    std::any typed;     // the stage's parsed parameters
    std::vector<Coord> coords;
};

struct Job {
    std::uint32_t node;                 // index into Manifest::nodes
    std::uint32_t variant;              // index into Plan::variants
    std::vector<std::uint32_t> inputs;  // indices into Plan::jobs, in input order
    std::vector<Coord> coords;          // sorted by dim
    Key key;
};

struct Plan {
    const Manifest* manifest = nullptr;
    std::vector<std::string> dim_names;
    std::vector<std::string> dim_values;
    std::vector<Variant> variants;
    std::vector<Job> jobs;  // topological: inputs before consumers
    std::vector<std::pair<std::uint32_t, std::uint32_t>> node_jobs;  // [begin, end) per node

    const NodeSpec& node_of(const Job& j) const { return manifest->nodes[j.node]; }
    const StageDef& stage_of(const Job& j) const { return *manifest->nodes[j.node].stage; }
    const Variant& variant_of(const Job& j) const { return variants[j.variant]; }
    // "mode=\"none\" space=\"HSV\"": canonical, stable across runs (identifies
    // the job's place in the experiment, whatever its key).
    std::string coords_text(const Job& j) const;
};

struct PlanOptions {
    // A plan of more jobs is refused before it is made, naming the node and
    // the sweeps that make it.
    std::uint64_t max_jobs = 10'000'000;
    // Set asynchronously (SIGINT, SIGTERM): planning stops with Interrupted.
    const std::atomic<bool>* stop = nullptr;
};

// What a job's key hashes of its canonical parameters, source files aside:
// the parameters without the conventions at their default (or where they
// do not apply), with the stage's revisions that apply ("$revisions").
// make_plan then puts every source file in by its content hash: a Path
// parameter's value becomes "content:<hash>", key_files' go in "$files".
Json key_params_of(const StageDef& st, const Json& params);

// Puts a variant's source files into key_params (key_params_of's) by
// content: each Path parameter given becomes content(path, "/params/NAME")
// ("read in part" for one its stage reads in part), key_files' go in
// "$files" (content(path, "")), key_text's hash in "$part". `typed` is
// the parsed parameters, nullptr when they did not parse (key_files and
// key_text then left out). content returns nullopt for a file it could not
// read, having reported it; what key_text throws goes to part_failed.
// The planner and the shard loader both compute keys so: one rule.
void add_source_contents(const StageDef& st, const Json& params, const std::any* typed, Json& key_params,
                         const std::function<std::optional<std::string>(const std::string& path, const std::string& param)>& content,
                         const std::function<void(const std::string& what)>& part_failed);

// Expands a validated manifest. Throws ManifestError for parameter
// combinations a stage rejects, a source file it cannot read, and a plan of
// more than o.max_jobs jobs; Interrupted when *o.stop is set.
Plan make_plan(const Manifest& m, const PlanOptions& o = {});

// The node-level graph in Graphviz DOT, with job counts.
std::string plan_dot(const Plan& p);

}  // namespace chromasweep::pipeline
