#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <filesystem>
#include <sstream>
#include <thread>

#include "db/store.hpp"
#include "pipeline/executor.hpp"
#include "temp_dir.hpp"
#include "toy_stages.hpp"

namespace chromasweep::pipeline {
namespace {

namespace fs = std::filesystem;

// One temporary database per test, removed afterwards.
class Executor : public ::testing::Test {
protected:
    void SetUp() override {
        tmp_ = std::make_unique<testing::TempDir>("chromasweep_exec");
        dir_ = tmp_->path();
        testing::register_toy_stages(reg_);
        testing::register_toy_stages(reg_v2_, "2");
        testing::toy_counters().reset();
    }
    std::string db_path() const { return (dir_ / "r.sqlite").string(); }

    RunSummary run(const std::string& text, int jobs = 2, bool fail_fast = false, const StageRegistry* reg = nullptr,
                   const std::atomic<bool>* stop = nullptr) {
        manifests_.push_back(std::make_unique<Manifest>(parse_manifest(text, "m.json", dir_, reg ? *reg : reg_)));
        const Plan plan = make_plan(*manifests_.back());
        db::Store store(db_path());
        const auto row = store.upsert_experiment(manifests_.back()->experiment, text, "m.json", dir_.string(), db::RunStatus::Running);
        RunOptions o;
        o.jobs = jobs;
        o.fail_fast = fail_fast;
        o.progress = ProgressMode::None;
        o.log = &log_;
        o.stop = stop;
        o.merge_jobs = merge_jobs_;
        o.max_queued = max_queued_;
        return run_plan(plan, store, row.id, o);
    }

    std::vector<std::int64_t> sorted_results() {
        db::Store store(db_path());
        db::Statement st(store.db(), "SELECT value FROM toy_results ORDER BY value");
        std::vector<std::int64_t> out;
        while (st.step()) out.push_back(st.column_int(0));
        return out;
    }

    std::string one(const std::string& sql) {
        db::Store store(db_path());
        db::Statement st(store.db(), sql);
        return st.step() ? st.column_text(0) : "";
    }

    // Everything a run stores but its clock: the jobs, artifacts and result rows, as scans read them.
    std::string stored() {
        db::Store store(db_path());
        std::string out;
        for (const char* sql : {"SELECT key, stage, version, params, inputs, status, reason, error, run_id FROM jobs",
                                "SELECT job_key, type, size, checksum, hex(data) FROM artifacts", "SELECT * FROM toy_results",
                                "SELECT name FROM sqlite_master WHERE name LIKE '%staged%'"}) {
            db::Statement st(store.db(), sql);
            out += std::string(sql) + "\n";
            while (st.step()) {
                for (int i = 0; i < st.column_count(); ++i) out += (st.is_null(i) ? std::string("NULL") : st.column_text(i)) + "|";
                out += "\n";
            }
        }
        return out;
    }

    std::int64_t merge_jobs_ = RunOptions{}.merge_jobs;
    std::size_t max_queued_ = RunOptions{}.max_queued;
    std::unique_ptr<testing::TempDir> tmp_;
    fs::path dir_;
    StageRegistry reg_, reg_v2_;
    std::ostringstream log_;
    std::vector<std::unique_ptr<Manifest>> manifests_;
};

// 4 constants -> 4 sums -> 4 spins.
const char* kChain = R"({"experiment": "e", "nodes": {
    "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3, 4]}},
    "b": {"stage": "toy.sum", "inputs": ["a"], "params": {"add": 10}},
    "c": {"stage": "toy.spin", "inputs": ["b"], "params": {"iterations": 100}}}})";

std::string with(std::string text, const std::string& from, const std::string& to) {
    text.replace(text.find(from), from.size(), to);
    return text;
}

TEST_F(Executor, FirstRunExecutesEverythingAndARerunNothing) {
    const RunSummary first = run(kChain);
    EXPECT_EQ(first.counts.executed, 12);
    EXPECT_EQ(first.status, db::RunStatus::Complete);
    EXPECT_EQ(sorted_results(), (std::vector<std::int64_t>{11, 12, 13, 14}));
    testing::toy_counters().reset();
    const RunSummary again = run(kChain);
    EXPECT_EQ(again.counts.executed, 0);
    EXPECT_EQ(again.counts.cached, 12);
    EXPECT_EQ(again.line(), "executed 0, cached 12, failed 0, skipped 0");
    EXPECT_EQ(testing::toy_counters().constant + testing::toy_counters().sum + testing::toy_counters().spin, 0);
}

TEST_F(Executor, MergingWhatIsStagedEveryFewJobsStoresWhatOneMergeAtTheEndDoes) {
    std::string values;
    for (int v = 1; v <= 60; ++v) values += (v > 1 ? ", " : "") + std::to_string(v);
    const std::string sweep = with(kChain, "1, 2, 3, 4", values);
    run(sweep);
    const std::string once = stored();
    ASSERT_GT(std::count(once.begin(), once.end(), '\n'), 180) << once;
    EXPECT_EQ(once.find("__staged"), std::string::npos) << "no staging table left after a run";
    EXPECT_EQ(once.find("__packed"), std::string::npos) << "no staging table left after a run";
    fs::remove(db_path());
    // A merge every 3 jobs, the workers waiting on the writer after every job.
    merge_jobs_ = 3;
    max_queued_ = 1;
    for (int jobs : {1, 2}) {
        run(sweep, jobs);
        EXPECT_EQ(stored(), once) << jobs << " workers";
        fs::remove(db_path());
    }
}

// A stage's run_together parameters group its ready jobs. With the group the
// sweep's fastest axis, plan order changes group at every job; the executor
// starts them grouped, so each worker, taking jobs from its own end of the
// list, meets every group in one run of jobs and never comes back to it.
TEST_F(Executor, JobsOfAStagesRunTogetherGroupRunOneAfterAnother) {
    const char* grouped = R"({"experiment": "g", "nodes": {
        "a": {"stage": "toy.grouped", "sweep": {"group": [0, 1, 2, 3], "value": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]}}}})";
    for (int jobs : {1, 2}) {
        testing::toy_counters().reset();
        const RunSummary s = run(grouped, jobs);
        ASSERT_EQ(s.counts.executed, 48);
        std::map<std::thread::id, std::vector<std::int64_t>> by_thread;
        {
            std::lock_guard<std::mutex> g(testing::toy_counters().m);
            for (const auto& [thread, group] : testing::toy_counters().grouped_order) by_thread[thread].push_back(group);
        }
        std::size_t ran = 0;
        for (const auto& [thread, groups] : by_thread) {
            ran += groups.size();
            std::set<std::int64_t> left;  // groups this worker has finished with
            for (std::size_t i = 1; i < groups.size(); ++i)
                if (groups[i] != groups[i - 1]) {
                    left.insert(groups[i - 1]);
                    EXPECT_EQ(left.count(groups[i]), 0u) << jobs << " workers: a worker came back to group " << groups[i];
                }
        }
        EXPECT_EQ(ran, 48u);
        if (jobs == 1) {
            EXPECT_EQ(by_thread.size(), 1u);
        }
        // The stage's release hook: once, after its last job.
        EXPECT_EQ(testing::toy_counters().grouped_released, std::vector<std::size_t>{48});
        fs::remove(db_path());
    }
}

// Two nodes of the stage share one count: its memo is dropped once both are
// done; a rerun with nothing of the stage to run does not call it.
TEST_F(Executor, AStagesReleaseHookRunsOnceAfterTheLastJobOfAllItsNodes) {
    const char* two = R"({"experiment": "r", "nodes": {
        "a": {"stage": "toy.grouped", "sweep": {"value": [1, 2, 3]}},
        "b": {"stage": "toy.grouped", "sweep": {"value": [4, 5, 6, 7]}, "params": {"group": 1}},
        "c": {"stage": "toy.sum", "inputs": ["a"]}}})";
    testing::toy_counters().reset();
    run(two);
    EXPECT_EQ(testing::toy_counters().grouped_released, std::vector<std::size_t>{7});
    // A rerun of one node's jobs: released after those four.
    testing::toy_counters().reset();
    run(with(two, "\"group\": 1}", "\"group\": 2}"));
    EXPECT_EQ(testing::toy_counters().grouped_released, std::vector<std::size_t>{4});
    // A run stopped before any job starts: released once all the same.
    testing::toy_counters().reset();
    fs::remove(db_path());
    const std::atomic<bool> stop{true};
    const RunSummary stopped = run(two, 2, false, nullptr, &stop);
    EXPECT_EQ(stopped.counts.executed, 0);
    EXPECT_EQ(testing::toy_counters().grouped_released, std::vector<std::size_t>{0});
}

TEST_F(Executor, ChangedParametersRerunThatStageAndDownstreamOnly) {
    run(kChain);
    testing::toy_counters().reset();
    const RunSummary s = run(with(kChain, "\"add\": 10", "\"add\": 20"));
    EXPECT_EQ(s.counts.executed, 8);  // 4 sums + 4 spins
    EXPECT_EQ(s.counts.cached, 4);
    EXPECT_EQ(testing::toy_counters().constant, 0);
    EXPECT_EQ(testing::toy_counters().sum, 4);
    EXPECT_EQ(one("SELECT count(*) FROM jobs WHERE stage='toy.sum' AND reason='parameters changed'"), "4");
    EXPECT_EQ(one("SELECT count(*) FROM jobs WHERE stage='toy.spin' AND reason='input changed'"), "4");
}

TEST_F(Executor, StageVersionBumpRerunsThatStageAndDownstream) {
    run(kChain);
    testing::toy_counters().reset();
    const RunSummary s = run(kChain, 2, false, &reg_v2_);
    EXPECT_EQ(s.counts.executed, 8);
    EXPECT_EQ(testing::toy_counters().constant, 0);
    EXPECT_EQ(one("SELECT count(*) FROM jobs WHERE stage='toy.sum' AND reason='stage version changed'"), "4");
}

TEST_F(Executor, OneMoreSweepValueRunsOnlyTheNewJobs) {
    run(kChain);
    testing::toy_counters().reset();
    const RunSummary s = run(with(kChain, "[1, 2, 3, 4]", "[1, 2, 3, 4, 5]"));
    EXPECT_EQ(s.counts.executed, 3);
    EXPECT_EQ(s.counts.cached, 12);
    EXPECT_EQ(testing::toy_counters().constant, 1);
}

TEST_F(Executor, FailureIsRecordedDownstreamSkippedAndIndependentJobsGoOn) {
    const std::string m = with(kChain, "\"add\": 10}", "\"add\": 10, \"fail_if\": 12}");
    const RunSummary s = run(m);
    EXPECT_EQ(s.counts.failed, 1);
    EXPECT_EQ(s.counts.skipped, 1);
    EXPECT_EQ(s.counts.executed, 10);
    EXPECT_EQ(s.status, db::RunStatus::Failed);
    ASSERT_EQ(s.failures.size(), 1u);
    EXPECT_NE(s.failures[0].find("toy.sum reached 12"), std::string::npos) << s.failures[0];
    EXPECT_NE(s.failures[0].find("b [value=2]"), std::string::npos) << s.failures[0];
    EXPECT_EQ(one("SELECT error FROM jobs WHERE status='failed'"), "toy.sum reached 12");
    EXPECT_EQ(one("SELECT reason FROM jobs WHERE status='skipped'"), "an input failed");
    // Fixed, the failed job and the one it held back run again; nothing else.
    const RunSummary fixed = run(with(m, "\"fail_if\": 12", "\"fail_if\": 99"));
    EXPECT_EQ(fixed.status, db::RunStatus::Complete);
    EXPECT_EQ(fixed.counts.executed, 8);  // the sums' params changed, so all 4 sums and 4 spins
}

TEST_F(Executor, RetryAfterFailureSaysWhy) {
    const std::string m = R"({"experiment": "e", "nodes": {"a": {"stage": "toy.constant", "params": {"value": 1, "fail": true}}}})";
    EXPECT_EQ(run(m).counts.failed, 1);
    EXPECT_EQ(run(m).counts.failed, 1);
    EXPECT_EQ(one("SELECT reason FROM jobs"), "earlier attempt failed");
}

TEST_F(Executor, FailFastStopsSchedulingAtTheFirstFailure) {
    const std::string m = R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "params": {"fail": true}, "sweep": {"value": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}},
        "b": {"stage": "toy.sum", "inputs": ["a"]}}})";
    const RunSummary s = run(m, 1, true);
    EXPECT_EQ(s.counts.failed, 1);
    EXPECT_GT(s.not_run, 0);
    EXPECT_EQ(s.status, db::RunStatus::Failed);
}

TEST_F(Executor, StageExceptionsNeverEscapeOnOneTwoOrFourThreads) {
    const std::string m = R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]}},
        "b": {"stage": "toy.sum", "inputs": ["a"], "params": {"fail_if": 7}},
        "c": {"stage": "toy.spin", "inputs": ["b"], "params": {"iterations": 1000}}}})";
    std::vector<std::int64_t> first;
    for (int threads : {1, 2, 4}) {
        fs::remove(db_path());
        RunSummary s;
        ASSERT_NO_THROW(s = run(m, threads)) << threads;
        EXPECT_EQ(s.counts.failed, 1) << threads;
        EXPECT_EQ(s.counts.skipped, 1) << threads;
        EXPECT_EQ(s.counts.executed, 34) << threads;
        const auto r = sorted_results();
        if (first.empty()) first = r;
        EXPECT_EQ(r, first) << "results differ on " << threads << " threads";
    }
}

TEST_F(Executor, AStageThrowingWhatIsNoStdExceptionFailsOnlyItsJob) {
    struct Odd {
        std::int64_t value = 0;
    };
    Declaration<Odd, std::int64_t> d("toy.odd", "1", "throws an int for odd values");
    d.param("value", &Odd::value, required, {0, 100}, "");
    d.run([](const Odd& p) -> std::int64_t {
        if (p.value % 2) throw 42;
        return p.value;
    });
    reg_.add(d.build());
    const RunSummary s = run(R"({"experiment": "e", "nodes": {"a": {"stage": "toy.odd", "sweep": {"value": [1, 2, 3, 4]}},
                                                              "b": {"stage": "toy.sum", "inputs": ["a"]}}})");
    EXPECT_EQ(s.status, db::RunStatus::Failed);
    EXPECT_EQ(s.counts.failed, 2);
    EXPECT_EQ(s.counts.skipped, 2);
    EXPECT_EQ(s.counts.executed, 4);
    EXPECT_EQ(one("SELECT DISTINCT error FROM jobs WHERE status='failed'"), "the stage threw something that is not a std::exception");
    EXPECT_EQ(sorted_results(), (std::vector<std::int64_t>{2, 4}));
}

TEST_F(Executor, CorruptArtifactIsReportedAndRecomputed) {
    run(kChain);
    {
        db::Store store(db_path());
        store.db().exec("UPDATE artifacts SET data = x'0102030405060708' WHERE job_key IN (SELECT key FROM jobs WHERE stage='toy.sum')");
    }
    // The spins need the sums again: each stored sum fails its checksum.
    const RunSummary s = run(with(kChain, "\"iterations\": 100", "\"iterations\": 200"));
    EXPECT_EQ(s.status, db::RunStatus::Complete);
    EXPECT_EQ(s.counts.executed, 8);  // 4 spins + 4 repaired sums
    EXPECT_NE(log_.str().find("does not match its checksum; recomputing it"), std::string::npos) << log_.str();
    EXPECT_EQ(one("SELECT count(*) FROM jobs WHERE reason='stored artifact missing or corrupt'"), "4");
    EXPECT_EQ(sorted_results(), (std::vector<std::int64_t>{11, 12, 13, 14}));
    // Repaired: the next run reads them without complaint.
    log_.str("");
    run(with(kChain, "\"iterations\": 100", "\"iterations\": 300"));
    EXPECT_EQ(log_.str().find("checksum"), std::string::npos);
}

TEST_F(Executor, ViewsAreNeverStoredAndRebuiltOnlyWhenAConsumerRuns) {
    const std::string m = R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [1, 2, 3]}},
        "v": {"stage": "toy.view", "inputs": ["a"], "params": {"add": 100}},
        "b": {"stage": "toy.sum", "inputs": ["v"], "params": {"add": 1}}}})";
    const RunSummary s = run(m);
    EXPECT_EQ(s.counts.executed, 9);
    EXPECT_EQ(one("SELECT count(*) FROM artifacts a JOIN jobs j ON j.key=a.job_key WHERE j.stage='toy.view'"), "0");
    EXPECT_EQ(sorted_results(), (std::vector<std::int64_t>{102, 103, 104}));
    testing::toy_counters().reset();
    EXPECT_EQ(run(m).counts.executed, 0);
    EXPECT_EQ(testing::toy_counters().view, 0);
    const RunSummary changed = run(with(m, "\"add\": 1}", "\"add\": 2}"));
    EXPECT_EQ(changed.counts.executed, 3);
    EXPECT_EQ(changed.counts.rebuilt, 3);
    EXPECT_EQ(testing::toy_counters().view, 3);
}

TEST_F(Executor, ViewsOfViewsHoldTheirInputsOnlyWhileTheyAreBuilt) {
    // A stored value, two views over it, a stored consumer: when only the
    // consumer reruns, every view is rebuilt, and each value (the views'
    // and what they read) is dropped once nothing still to run reads it.
    std::string values;
    for (int i = 0; i < 200; ++i) values += (i ? ", " : "") + std::to_string(i);
    const std::string m = R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "sweep": {"value": [)" + values + R"(]}},
        "h": {"stage": "toy.hold", "inputs": ["a"]},
        "v": {"stage": "toy.bump", "inputs": ["h"], "params": {"add": 1000}},
        "t": {"stage": "toy.take", "inputs": ["v"], "params": {"add": 1}}}})";
    EXPECT_EQ(run(m).counts.executed, 800);
    EXPECT_EQ(testing::toy_counters().held_live, 0);
    testing::toy_counters().reset();
    const RunSummary changed = run(with(m, "\"add\": 1}", "\"add\": 2}"));
    EXPECT_EQ(changed.counts.executed, 200);
    EXPECT_EQ(changed.counts.rebuilt, 400);  // both views of every value
    EXPECT_EQ(testing::toy_counters().held_live, 0);
    // Two workers: a handful at once, never all 400 (each view's input kept for good).
    EXPECT_LE(testing::toy_counters().held_peak, 8);
    EXPECT_GE(testing::toy_counters().held_peak, 1);
}

TEST_F(Executor, StopRequestKeepsFinishedWorkAndTheNextRunFinishesTheRest) {
    const std::string m = R"({"experiment": "e", "nodes": {
        "a": {"stage": "toy.constant", "params": {"sleep_ms": 20}, "sweep": {"value": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]}},
        "b": {"stage": "toy.sum", "inputs": ["a"]}}})";
    std::atomic<bool> stop{false};
    testing::toy_counters().reset();
    // Stop once a third job has started: with two workers one has finished by then, however
    // loaded the machine (a fixed delay found none finished on a busy one).
    std::thread stopper([&] {
        for (int i = 0; i < 5000 && testing::toy_counters().constant < 3; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        stop = true;
    });
    const RunSummary s = run(m, 2, false, nullptr, &stop);
    stopper.join();
    EXPECT_EQ(s.status, db::RunStatus::Interrupted);
    EXPECT_GT(s.not_run, 0);
    const std::int64_t done = s.counts.executed;
    EXPECT_GT(done, 0);
    testing::toy_counters().reset();
    const RunSummary rest = run(m);
    EXPECT_EQ(rest.status, db::RunStatus::Complete);
    EXPECT_EQ(rest.counts.executed, 32 - done);
    EXPECT_EQ(rest.counts.cached, done);
    EXPECT_GT(std::stoi(one("SELECT count(*) FROM jobs WHERE reason='earlier attempt interrupted'")), 0);
}

// The membership is written before any job runs: a run stopped before its
// first job has it all the same, and one whose membership cannot be written
// fails before any job, keeping the membership it had.
TEST_F(Executor, TheMembershipIsWrittenEvenIfNoJobRuns) {
    std::atomic<bool> stop{true};
    const RunSummary s = run(kChain, 2, false, nullptr, &stop);
    EXPECT_EQ(s.status, db::RunStatus::Interrupted);
    EXPECT_EQ(s.counts.executed, 0);
    EXPECT_EQ(one("SELECT count(*) FROM experiment_jobs"), "12");
    EXPECT_EQ(one("SELECT count(*) FROM jobs"), "0");
}

TEST_F(Executor, AMembershipThatCannotBeWrittenFailsTheRunBeforeAnyJobAndKeepsTheOldOne) {
    run(kChain);
    const auto membership = [this] { return one("SELECT group_concat(node || coords || job_key, ' ') FROM (SELECT * FROM experiment_jobs ORDER BY 1, 2, 3, 4)"); };
    const std::string members = membership();
    ASSERT_EQ(one("SELECT count(*) FROM experiment_jobs"), "12");
    {
        db::Store store(db_path());
        store.db().exec("CREATE TRIGGER no_members BEFORE INSERT ON experiment_jobs BEGIN SELECT RAISE(ABORT, 'no new members'); END");
    }
    testing::toy_counters().reset();
    try {
        run(with(kChain, "1, 2, 3, 4", "1, 2, 3, 4, 5, 6"));
        ADD_FAILURE() << "the run went on without its membership";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("no new members"), std::string::npos) << e.what();
    }
    EXPECT_EQ(testing::toy_counters().constant + testing::toy_counters().sum + testing::toy_counters().spin, 0) << "no job ran";
    EXPECT_EQ(membership(), members);
    EXPECT_EQ(one("SELECT count(*) FROM jobs"), "12");
    EXPECT_EQ(one("SELECT count(*) FROM sqlite_master WHERE name LIKE '%staged%'"), "0");
}

TEST_F(Executor, RunsAreRecordedWithTheirCounts) {
    run(kChain);
    run(kChain);
    EXPECT_EQ(one("SELECT group_concat(executed || '/' || cached || '/' || status, ' ') FROM runs"), "12/0/complete 0/12/complete");
}

}  // namespace
}  // namespace chromasweep::pipeline
