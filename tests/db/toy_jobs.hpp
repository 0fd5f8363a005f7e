// Finished jobs of a toy stage "s" for the result-table tests: each job's
// artifact is its bytes, and its rows are what the table makes of them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "db/store.hpp"

namespace chromasweep::db::testing_toys {

inline FinishedJob toy_job(const std::string& key, std::vector<std::uint8_t> artifact, const ResultTableSpec& t, bool store_artifact = true) {
    FinishedJob f;
    f.key = key;
    f.stage = "s";
    f.version = "1";
    f.params = "{}";
    f.inputs = "[]";
    f.reason = "new";
    f.artifact = std::move(artifact);
    f.artifact_type = "Byte";
    f.store_artifact = store_artifact;
    f.result_table = &t;
    f.result_rows = t.rows_from_artifact(f.artifact);
    return f;
}

// A 32-digit key of one repeated character.
inline std::string key(char c) { return std::string(32, c); }

}  // namespace chromasweep::db::testing_toys
