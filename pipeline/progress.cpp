#include "pipeline/progress.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace chromasweep::pipeline {
namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string duration(double s) {
    if (!(s >= 0) || s > 1e7) return "?";
    const long t = static_cast<long>(s + 0.5);
    char buf[32];
    if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
    return buf;
}

}  // namespace

ProgressReporter::ProgressReporter(const ProgressCounters& c, std::ostream& out, ProgressMode mode, double line_interval_s)
    : c_(c), out_(out), mode_(mode), interval_(line_interval_s), start_(now()) {
    if (mode_ == ProgressMode::Auto) mode_ = ::isatty(STDERR_FILENO) ? ProgressMode::Bar : ProgressMode::Lines;
    if (mode_ != ProgressMode::None && c_.to_run > 0) thread_ = std::thread([this] { loop(); });
}

ProgressReporter::~ProgressReporter() {
    {
        std::lock_guard<std::mutex> g(m_);
        stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) {
        thread_.join();
        print(true);  // clears the bar; in plain mode, the last line
    }
}

void ProgressReporter::loop() {
    std::unique_lock<std::mutex> lk(m_);
    const double step = mode_ == ProgressMode::Bar ? 0.2 : interval_;
    while (!cv_.wait_for(lk, std::chrono::duration<double>(step), [this] { return stop_; })) print(false);
}

void ProgressReporter::print(bool final) {
    const std::int64_t done = c_.finished(), total = c_.to_run;
    const double elapsed = now() - start_;
    const double rate = elapsed > 0 ? done / elapsed : 0;
    const double eta = rate > 0 ? (total - done) / rate : -1;
    char counts[160];
    std::snprintf(counts, sizeof counts, "%lld/%lld jobs, %.1f/s, ETA %s (executed %lld, failed %lld, skipped %lld)",
                  static_cast<long long>(done), static_cast<long long>(total), rate, duration(eta).c_str(),
                  static_cast<long long>(c_.executed + c_.rebuilt), static_cast<long long>(c_.failed.load()),
                  static_cast<long long>(c_.skipped.load()));
    if (mode_ == ProgressMode::Bar) {
        constexpr int kWidth = 30;
        const int filled = total > 0 ? static_cast<int>(kWidth * done / total) : kWidth;
        std::string bar(static_cast<std::size_t>(filled), '#');
        bar.resize(kWidth, '.');
        out_ << "\r[" << bar << "] " << counts << "\x1b[K";
        if (final) out_ << "\r\x1b[K";
        out_.flush();
    } else {
        out_ << "progress: " << counts << '\n';
        out_.flush();
    }
}

}  // namespace chromasweep::pipeline
