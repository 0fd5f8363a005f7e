// Cutting the jobs of a plan that must run into shards for a batch system:
// waves of shards, every shard a set of whole dependency chains.
//
// A chain is a job with no input that runs (a render, a photograph, a
// reference) and everything downstream that needs only it. A job that
// joins chains (a backprojection reads a render's image and a reference's
// template) goes with the chain that fewest such joins read (the render),
// and the others (the reference, read by every render's joins) run in an
// earlier wave, which the later one waits for. Chains are never cut, so no
// job is computed in two shards, and a shard reads only what is cached or
// what an earlier wave published. Waves are as late as they can be: a
// chain nothing else reads runs in the last wave.
//
// Shards of a wave are balanced by expected CPU time (the stages' mean
// recorded seconds where the database has them, else one a job), longest
// chain first into the least loaded shard. Deterministic: the same plan and
// options give the same shards.
// Thread-safety: functions of their arguments.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "pipeline/plan.hpp"

namespace chromasweep::scaleout {

struct ShardOptions {
    // How many shards in all (split between the waves by their cost); 0:
    // from shard_seconds.
    std::size_t shards = 16;
    // Wall-clock seconds a shard should take on cpus_per_task cores, when
    // shards is 0.
    double shard_seconds = 0;
    int cpus_per_task = 1;
    // The most shards a wave may have: one array task a shard, indices
    // 0..max_array_size-1 (Slurm's MaxArraySize).
    std::size_t max_array_size = 1001;
    // Mean CPU seconds a job of a stage took, from the database; stages
    // without are counted at the mean of those with, or 1 s if none has.
    std::unordered_map<std::string, double> stage_seconds;
};

struct Shard {
    std::vector<std::uint32_t> jobs;  // plan indices, topological
    double cost = 0;                  // expected CPU seconds
};

struct Wave {
    std::vector<Shard> shards;
    double cost = 0;
};

struct ShardPlan {
    std::vector<Wave> waves;
    std::size_t jobs = 0, chains = 0;
    bool timed = false;  // sized by recorded times (else by counts)
    // Per plan job: (wave, shard) of a job that runs, (-1, -1) otherwise.
    // Jobs of equal key are one job: the first of them runs, in its shard;
    // the others (same_as[j] != j) are in none, and have its place here.
    std::vector<std::int32_t> wave_of, shard_of;
    std::vector<std::uint32_t> same_as;
};

// `run[j]` says whether plan job j must run (the rest is cached). Throws
// std::invalid_argument for options that cannot be met (no shards, a
// negative time).
ShardPlan make_shards(const pipeline::Plan& plan, const std::vector<char>& run, const ShardOptions& o);

// What is wrong with a shard plan, or "" if nothing: every job that runs is
// in exactly one shard (one of each key), a shard's jobs are in plan order, every input of a
// job is cached, earlier in its own shard, or in an earlier wave, and no
// wave has more shards than max_array_size.
std::string check_shards(const pipeline::Plan& plan, const std::vector<char>& run, const ShardPlan& s, std::size_t max_array_size);

}  // namespace chromasweep::scaleout
