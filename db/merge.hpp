// Bringing shard databases into the database of their experiment, by job
// key (pipeline/scaleout/ makes the shards; docs/cluster.md).
//
// A shard database is an ordinary chromasweep database that also records
// which run, wave and shard of which experiment (and manifest) it holds.
// Merging takes from it every job the target does not have done (with its
// artifact, checksum verified, and its result rows) and records the
// failures of jobs the target knows nothing of; a job the target has done is
// left as it is. So merging is idempotent and order-free: the same shards
// merged twice, or in any order, give the same jobs, artifacts and results.
// Thread-safety: one call at a time on a Store (it holds the writer's lock).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/store.hpp"

namespace chromasweep::db {

// What a shard database holds (its meta rows shard_*).
struct ShardRecord {
    std::string experiment;
    std::string manifest_digest;  // of the manifest text the experiment was submitted with
    std::int64_t run = 0, wave = 0, shard = 0;
    std::int64_t jobs = 0;        // the jobs the shard was given
};
void write_shard_record(Database& db, const ShardRecord& r);
// nullopt: the database records no shard (it is not one).
std::optional<ShardRecord> read_shard_record(Database& db);

struct MergeOutcome {
    ShardRecord shard;
    std::int64_t taken = 0;     // jobs done in the shard the target did not have done
    std::int64_t failed = 0;    // failed or skipped jobs recorded (the target knew nothing of them)
    std::int64_t present = 0;   // jobs the target had done already (left as they are)
    std::int64_t rows = 0;      // result rows brought in
};

// Merges one shard into `into`, all in one transaction. Throws DbError
// naming the file, and changes nothing, for a file that is not a
// chromasweep database, is of another schema version, records no shard, is
// a shard of another experiment or manifest than (experiment,
// manifest_digest), brings an artifact that does not match its checksum, or
// has a result table whose columns differ from the target's. The target's
// result tables must exist (Store::ensure_result_table).
MergeOutcome merge_shard(Store& into, const std::string& shard_path, const std::string& experiment, const std::string& manifest_digest);

// Copies the given done jobs (their rows and artifacts, not result rows)
// from the database at `from` into `into`, in one transaction: the cached
// inputs a cluster run's shards read. Returns the keys it did not copy:
// `from` has them not done, without an artifact, or with one that does not
// match its checksum (they must be computed again).
std::vector<std::string> copy_jobs(Store& into, const std::string& from, const std::vector<std::string>& keys);

// The digest merge_shard compares: 32 hex digits of the manifest text.
std::string manifest_digest(const std::string& manifest_text);

}  // namespace chromasweep::db
