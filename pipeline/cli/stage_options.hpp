// Command-line options that mirror a stage's parameters. Each option takes
// its help, its default and its range or choices from the stage's
// declaration, and its value is validated as a manifest's would be, so the
// command and the stage cannot drift apart: `chromasweep cluster --tol`
// means what the cluster stage's `tol` means.
#pragma once

#include <any>
#include <list>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "pipeline/stage.hpp"

namespace chromasweep::cli {

class StageOptions {
public:
    StageOptions(CLI::App* command, const pipeline::StageDef& stage);

    // --<param> with '_' written '-' (or `flag`), for the parameter `param`;
    // `default_value`, when given, replaces the declaration's default.
    // Throws std::logic_error for a parameter the stage does not have.
    StageOptions& add(const std::string& param, const std::string& flag = "", pipeline::Json default_value = nullptr);

    // Sets a parameter from elsewhere on the command line (the search's
    // --space "XYZ'" gives space and normalised, say); `flag` names it in errors.
    void set(const std::string& param, pipeline::Json value, const std::string& flag = "");

    // The stage's parameters: those given, then the defaults (the option's,
    // then the declaration's), each validated as in a manifest. Throws
    // std::runtime_error naming the option and the problem.
    pipeline::Json values() const;
    // One parameter's value, validated.
    pipeline::Json value(const std::string& param) const;
    // The stage's typed parameters, as its jobs get them.
    template <class P>
    P parse() const {
        return std::any_cast<P>(parse_any());
    }

private:
    std::any parse_any() const;
    pipeline::Json checked(const pipeline::ParamSpec& spec, const pipeline::Json& v, const std::string& flag) const;

    CLI::App* command_;
    const pipeline::StageDef& stage_;
    struct Option {
        std::string flag;
        std::string text;  // as given
        CLI::Option* option = nullptr;
        pipeline::Json default_value;
    };
    std::map<std::string, Option> options_;  // by parameter; stable addresses for CLI11
    std::map<std::string, std::pair<pipeline::Json, std::string>> set_;  // value, flag
};

}  // namespace chromasweep::cli
