// A fresh copy of tests/fixtures/previous-version.sqlite (written by the
// chromasweep before stages declared themselves; its README says how), for
// a test to open and change.
#pragma once

#include <filesystem>
#include <string>

#include "temp_dir.hpp"

namespace chromasweep::testing {

inline std::string previous_version_copy(const TempDir& dir) {
    const std::filesystem::path to = dir.path() / "previous-version.sqlite";
    std::filesystem::copy_file(std::filesystem::path(CHROMASWEEP_SOURCE_DIR) / "tests/fixtures/previous-version.sqlite", to,
                               std::filesystem::copy_options::overwrite_existing);
    return to.string();
}

}  // namespace chromasweep::testing
