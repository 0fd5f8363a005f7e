// Progress of a run: a live bar with counts, rate and ETA on a terminal;
// plain lines every few seconds otherwise; nothing with --quiet.
// Thread-safety: counters are atomics bumped from any thread; one reporter thread prints.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <ostream>
#include <thread>

namespace chromasweep::pipeline {

enum class ProgressMode { Auto, Bar, Lines, None };

struct ProgressCounters {
    std::atomic<std::int64_t> executed{0}, rebuilt{0}, failed{0}, skipped{0};
    std::int64_t to_run = 0;  // set before the run starts
    std::int64_t finished() const { return executed + rebuilt + failed + skipped; }
};

class ProgressReporter {
public:
    ProgressReporter(const ProgressCounters& c, std::ostream& out, ProgressMode mode, double line_interval_s = 10.0);
    ~ProgressReporter();  // stops the thread and clears the bar
    ProgressReporter(const ProgressReporter&) = delete;
    ProgressReporter& operator=(const ProgressReporter&) = delete;

private:
    void loop();
    void print(bool final);
    const ProgressCounters& c_;
    std::ostream& out_;
    ProgressMode mode_;
    double interval_;
    double start_;
    std::mutex m_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::thread thread_;
};

}  // namespace chromasweep::pipeline
