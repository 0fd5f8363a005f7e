// Toy stages for testing the engine: integers in, integers out.
//   toy.constant {value, fail, sleep_ms}         -> Int
//   toy.sum      inputs Int... {add, fail_if}     -> Int (sum of inputs + add; fails when it equals fail_if)
//   toy.spin     input Int {iterations}           -> Int (CPU-bound busy loop, for scaling tests)
//   toy.view     input Int {add}                  -> Int, not persisted (a view)
//   toy.hold     input Int                        -> Held, a view; toy.bump Held {add} -> Held, a view;
//   toy.take     input Held {add}                 -> Int: Held values count themselves (ToyCounters::held_*),
//                                                    so a test can see how many the engine keeps at once
//   toy.grouped  {value, group}                   -> Int (value), run together by group (StageDef::run_together);
//                                                    appends (its thread, group) to ToyCounters::grouped_order;
//                                                    its release hook notes how many had run (grouped_released)
// `version_suffix` lets a test bump every toy stage's version.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "pipeline/declare.hpp"

namespace chromasweep::testing {

const pipeline::DataType& int_type();

// How many times each toy stage ran, process-wide (for incremental tests).
struct ToyCounters {
    std::atomic<long> constant{0}, sum{0}, spin{0}, view{0};
    std::atomic<long> held_live{0}, held_peak{0};  // Held values alive now, and at most
    std::mutex m;
    std::vector<std::pair<std::thread::id, std::int64_t>> grouped_order;  // toy.grouped's threads and groups, in the order its jobs ran
    std::vector<std::size_t> grouped_released;  // grouped_order's size at each call of toy.grouped's release
    void reset() {
        constant = sum = spin = view = held_peak = 0;
        std::lock_guard<std::mutex> g(m);
        grouped_order.clear();
        grouped_released.clear();
    }
};

// A value that counts how many of it are alive.
struct Held {
    explicit Held(std::int64_t v);
    Held(const Held& o);
    ~Held();
    Held& operator=(const Held&) = default;
    std::int64_t value;
};
ToyCounters& toy_counters();

void register_toy_stages(pipeline::StageRegistry& reg, const std::string& sum_version = "1");

// toy.reader {path}: a stage with a source-file parameter (for key and validation tests).
pipeline::StageDef path_reader_stage();

}  // namespace chromasweep::testing

namespace chromasweep::pipeline {
// The toy stages' values: an int64 as 8 little-endian bytes (int_type()).
template <>
const DataType& data_type<std::int64_t>();
template <>
const DataType& data_type<testing::Held>();
}  // namespace chromasweep::pipeline
