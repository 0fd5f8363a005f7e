// Experiment manifests: parsed and validated before anything is written.
//
//   { "experiment": "name", "database": "results/name.sqlite", "vars": {"dir": "..."},
//     "nodes": { "a": { "stage": "...", "inputs": ["..."], "params": {...},
//                       "sweep": {"p": [v, ...], "file": {"files": "${dir}/*.png", "exclude": [...]}},
//                       "zip": [{"q": [...], "r": [...]}] } } }
//   an input is a node name, or {"node": "...", "gather": ["dim", ...]}
//
// Every problem found is reported with the file and the JSON pointer of the
// value at fault; docs/manifest.md is the reference.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "pipeline/stage.hpp"

namespace chromasweep::pipeline {

// One axis a node varies along: one swept parameter, or a zip group of
// parameters whose values vary together. values[i][j] is parameter j's value
// at position i.
struct Dimension {
    std::vector<std::string> params;
    std::vector<std::vector<Json>> values;
};

struct NodeSpec {
    std::string name;
    const StageDef* stage = nullptr;
    std::vector<std::string> inputs;
    // Per input: the dimensions it gathers over (empty: a plain input). A
    // gathered input hands the job every job of that node that agrees with
    // it on the node's other dimensions, as a list (a pool of images' counts
    // into one template); the gathered dimensions stop there.
    std::vector<std::vector<std::string>> gather;
    Json params = Json::object();  // fixed values, validated and normalised
    std::vector<Dimension> dims;
    // Another node of the same stage whose rankings this node's results join
    // (a learned space's detections ranked beside the fixed spaces'); empty: its own.
    std::string rank_with;
};

struct Manifest {
    std::string file;                // as given, for messages
    std::filesystem::path base_dir;  // relative source paths resolve against it
    std::string experiment;
    std::string database;            // as written, or results/<experiment>.sqlite
    std::string description;
    std::string conventions = "chromasweep";  // or "study": the defaults of the convention parameters
    std::vector<NodeSpec> nodes;     // topological order: inputs before consumers
    std::string text;                // the manifest as submitted
    const NodeSpec* node(const std::string& name) const;
};

struct ManifestIssue {
    std::string pointer;
    std::string message;
};

class ManifestError : public std::runtime_error {
public:
    ManifestError(std::string file, std::vector<ManifestIssue> issues);
    const std::string& file() const { return file_; }
    const std::vector<ManifestIssue>& issues() const { return issues_; }

private:
    std::string file_;
    std::vector<ManifestIssue> issues_;
};

// Reads and validates a manifest file. Throws ManifestError.
Manifest load_manifest(const std::filesystem::path& path, const StageRegistry& registry);

// The same from text; `file` names it in messages, `base_dir` resolves paths.
Manifest parse_manifest(const std::string& text, const std::string& file,
                        const std::filesystem::path& base_dir, const StageRegistry& registry);

// Checks one value against its spec: returns the normalised value (the
// canonical spelling of a choice, an absolute path), or sets `error` to what
// is wrong and returns null. The command line validates its options that
// mirror stage parameters with it too.
Json validate_param_value(const ParamSpec& spec, const Json& value, const std::filesystem::path& base_dir,
                          std::string& error);

}  // namespace chromasweep::pipeline
