// The real command line in separate processes: a sweep SIGKILLed at random
// moments and resumed gives exactly a clean run's results, with no finished
// job computed again and an intact database; two processes on one database.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "db/lock.hpp"
#include "db/sqlite.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
namespace db = chromasweep::db;

const std::string kToy = std::string(CHROMASWEEP_BINARY_DIR) + "/chromasweep_toy";

pid_t spawn(const std::vector<std::string>& args, const std::string& out_file) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, (out_file + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid;
    const int rc = posix_spawn(&pid, kToy.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start " + kToy);
    return pid;
}

int wait_status(pid_t pid) {
    int st = 0;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Output {
    int status;
    std::string out, err;
};

Output run(const std::vector<std::string>& args, const fs::path& dir) {
    const std::string f = (dir / "out.txt").string();
    std::vector<std::string> full{kToy};
    full.insert(full.end(), args.begin(), args.end());
    const int st = wait_status(spawn(full, f));
    return {st, slurp(f), slurp(f + ".err")};
}

class Processes : public ::testing::Test {
protected:
    void SetUp() override {
        tmp_ = std::make_unique<chromasweep::testing::TempDir>("chromasweep_proc");
        dir_ = tmp_->path();
        // 60 constants that each take 5 ms, 60 sums, 60 spins: about half a second on two threads.
        std::ofstream(dir_ / "m.json") << R"({"experiment": "sweep", "nodes": {
            "a": {"stage": "toy.constant", "params": {"sleep_ms": 5},
                  "sweep": {"value": [)" << values() << R"(]}},
            "b": {"stage": "toy.sum", "inputs": ["a"], "params": {"add": 1000}},
            "c": {"stage": "toy.spin", "inputs": ["b"], "params": {"iterations": 20000}},
            "d": {"stage": "toy.sum", "inputs": ["c", "b"]}}})";
    }
    static std::string values() {
        std::string s;
        for (int i = 1; i <= 60; ++i) s += (i > 1 ? ", " : "") + std::to_string(i);
        return s;
    }
    std::string manifest() const { return (dir_ / "m.json").string(); }
    // 200 jobs of 25 ms on two threads: 2.5 s of work, long enough that a
    // signal or a second process lands while it runs, even under a sanitizer.
    std::string slow_manifest() const {
        const std::string path = (dir_ / "slow.json").string();
        std::string values;
        for (int i = 1; i <= 200; ++i) values += (i > 1 ? "," : "") + std::to_string(i);
        std::ofstream(path) << R"({"experiment": "sweep", "nodes": {"a": {"stage": "toy.constant", "params": {"sleep_ms": 25},
            "sweep": {"value": [)" << values << "]}}}}";
        return path;
    }
    // Until `pid` holds the writer lock of db (the kernel's table of locks says so).
    static void wait_for_lock(const std::string& db, pid_t pid) {
        for (int i = 0; i < 800 && db::WriterLock::holder(db).find("pid " + std::to_string(pid)) == std::string::npos; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // Finished jobs, merged or still staged (db/staging.hpp: a run merges
    // what it staged every few seconds, and a killed run's staging is merged
    // by the next open that writes).
    int done_jobs(const std::string& db) {
        if (!fs::exists(db)) return 0;
        Output o = run({"query", "--db", db,
                        "SELECT count(*) FROM (SELECT key FROM jobs WHERE status='done' UNION SELECT key FROM jobs__staged WHERE status='done')"},
                       dir_);
        if (o.status != 0) o = run({"query", "--db", db, "SELECT count(*) FROM jobs WHERE status='done'"}, dir_);  // nothing staged
        return o.status == 0 ? std::stoi(o.out.substr(o.out.find('\n') + 1)) : 0;
    }
    std::string results_of(const std::string& db) {
        return run({"query", "--db", db,
                    "SELECT ej.node, ej.coords, r.value FROM experiment_jobs ej JOIN toy_results r ON r.job_key = ej.job_key "
                    "ORDER BY ej.node, ej.coords"},
                   dir_)
            .out;
    }
    std::unique_ptr<chromasweep::testing::TempDir> tmp_;
    fs::path dir_;
};

TEST_F(Processes, KilledSweepResumesToTheCleanRunsResults) {
    const std::string clean = (dir_ / "clean.sqlite").string();
    const Output c = run({"submit", manifest(), "--db", clean, "--quiet"}, dir_);
    ASSERT_EQ(c.status, 0) << c.err;
    const std::string want = results_of(clean);
    ASSERT_NE(want.find("d,"), std::string::npos);

    std::mt19937 rng(12345);
    std::uniform_int_distribution<int> delay_ms(30, 450);
    for (int trial = 0; trial < 5; ++trial) {
        const std::string db = (dir_ / ("killed" + std::to_string(trial) + ".sqlite")).string();
        const pid_t pid = spawn({kToy, "submit", manifest(), "--db", db, "--quiet"}, (dir_ / "killed.txt").string());
        const int wait = delay_ms(rng);
        std::this_thread::sleep_for(std::chrono::milliseconds(wait));
        kill(pid, SIGKILL);
        wait_status(pid);
        // What had finished before the kill.
        const int done_before = done_jobs(db);
        // Killed before it recorded the experiment, there is nothing to
        // resume: the documented way back is running the manifest again.
        const Output exp = run({"query", "--db", db, "SELECT count(*) FROM experiments"}, dir_);
        const bool recorded = exp.status == 0 && exp.out == "count(*)\n1\n";
        const Output r = recorded ? run({"resume", "--db", db, "--quiet"}, dir_) : run({"submit", manifest(), "--db", db, "--quiet"}, dir_);
        if (done_before < 240) {
            ASSERT_EQ(r.status, 0) << "trial " << trial << " after " << wait << " ms: " << r.err << r.out;
            // No finished job is computed again: this run executes exactly the rest.
            EXPECT_NE(r.out.find("executed " + std::to_string(240 - done_before) + ", cached " + std::to_string(done_before)),
                      std::string::npos)
                << "trial " << trial << ": " << r.out;
        }
        EXPECT_EQ(results_of(db), want) << "trial " << trial << " killed after " << wait << " ms";
        const Output check = run({"query", "--db", db, "PRAGMA integrity_check"}, dir_);
        EXPECT_EQ(check.out, "integrity_check\nok\n");
        const Output status = run({"status", "--db", db}, dir_);
        EXPECT_NE(status.out.find("experiment sweep: complete"), std::string::npos) << status.out;
    }
}

TEST_F(Processes, ResubmittingAKilledSweepAlsoCompletesIt) {
    const std::string db = (dir_ / "r.sqlite").string();
    const pid_t pid = spawn({kToy, "submit", manifest(), "--db", db, "--quiet"}, (dir_ / "k.txt").string());
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    kill(pid, SIGKILL);
    wait_status(pid);
    const Output r = run({"submit", manifest(), "--db", db, "--quiet"}, dir_);
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("failed 0, skipped 0"), std::string::npos) << r.out;
}

TEST_F(Processes, SecondWriterRefusesClearlyOrWaitsWithWait) {
    const std::string db = (dir_ / "r.sqlite").string();
    const std::string slow = slow_manifest();
    const pid_t first = spawn({kToy, "submit", slow, "--db", db, "--quiet"}, (dir_ / "first.txt").string());
    wait_for_lock(db, first);
    const Output refused = run({"submit", slow, "--db", db, "--quiet"}, dir_);
    EXPECT_EQ(refused.status, 3) << refused.err;
    EXPECT_NE(refused.err.find("is in use by pid " + std::to_string(first)), std::string::npos) << refused.err;
    EXPECT_NE(refused.err.find("--wait"), std::string::npos);
    const Output waited = run({"submit", slow, "--db", db, "--quiet", "--wait"}, dir_);
    EXPECT_EQ(waited.status, 0) << waited.err;
    EXPECT_EQ(wait_status(first), 0);
    EXPECT_NE(waited.out.find("executed 0, cached 200"), std::string::npos) << waited.out;
    // Readers never wait: status and query work while nobody writes, and the data is whole.
    EXPECT_EQ(run({"query", "--db", db, "PRAGMA integrity_check"}, dir_).out, "integrity_check\nok\n");
}

TEST_F(Processes, QueueAndWorker) {
    const std::string db = (dir_ / "q.sqlite").string();
    const Output q = run({"submit", manifest(), "--db", db, "--queue"}, dir_);
    EXPECT_EQ(q.status, 0) << q.err;
    EXPECT_NE(q.out.find("queued experiment sweep"), std::string::npos);
    EXPECT_EQ(run({"query", "--db", db, "SELECT count(*) FROM jobs"}, dir_).out, "count(*)\n0\n");
    const Output w = run({"worker", "--db", db, "--quiet"}, dir_);
    EXPECT_EQ(w.status, 0) << w.err;
    EXPECT_NE(w.out.find("sweep: executed 240"), std::string::npos) << w.out;
    EXPECT_NE(run({"worker", "--db", db}, dir_).out.find("no queued experiments"), std::string::npos);
}

TEST_F(Processes, BadManifestExitsTwoAndLeavesTheDatabaseUntouched) {
    const std::string db = (dir_ / "keep.sqlite").string();
    ASSERT_EQ(run({"submit", manifest(), "--db", db, "--quiet"}, dir_).status, 0);
    const auto before = run({"query", "--db", db, "SELECT count(*), sum(length(data)) FROM artifacts"}, dir_).out;
    std::ofstream(dir_ / "bad.json") << R"({"experiment": "sweep", "nodes": {"a": {"stage": "toy.constant", "params": {"value": "x"}}}})";
    const Output bad = run({"submit", (dir_ / "bad.json").string(), "--db", db}, dir_);
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("bad.json: /nodes/a/params/value: expected an integer, got a string"), std::string::npos) << bad.err;
    EXPECT_EQ(run({"query", "--db", db, "SELECT count(*), sum(length(data)) FROM artifacts"}, dir_).out, before);
    EXPECT_NE(run({"status", "--db", db}, dir_).out.find("experiment sweep: complete"), std::string::npos);
}

TEST_F(Processes, ForeignOrGarbageDatabaseFilesAreRefusedUnchanged) {
    const std::string junk = (dir_ / "junk.sqlite").string();
    std::ofstream(junk) << std::string(4096, 'x');
    const Output r = run({"submit", manifest(), "--db", junk}, dir_);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("not a database"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(junk), std::string(4096, 'x'));
    const std::string foreign = (dir_ / "foreign.sqlite").string();
    {
        chromasweep::db::Database other(foreign);
        other.exec("CREATE TABLE photos(id INTEGER); INSERT INTO photos VALUES(42)");
    }
    const Output f = run({"submit", manifest(), "--db", foreign}, dir_);
    EXPECT_EQ(f.status, 2);
    EXPECT_NE(f.err.find("not a chromasweep one"), std::string::npos) << f.err;
    EXPECT_EQ(run({"query", "--db", foreign, "SELECT group_concat(name) FROM sqlite_master"}, dir_).out,
              "group_concat(name)\nphotos\n");
    EXPECT_EQ(run({"query", "--db", (dir_ / "none.sqlite").string(), "SELECT 1"}, dir_).status, 2);
    EXPECT_FALSE(fs::exists(dir_ / "none.sqlite"));
}

TEST_F(Processes, QueryFormatsAndErrors) {
    const std::string db = (dir_ / "r.sqlite").string();
    ASSERT_EQ(run({"submit", manifest(), "--db", db, "--quiet"}, dir_).status, 0);
    const std::string sql = "SELECT node, count(*) AS n FROM experiment_jobs GROUP BY node ORDER BY node";
    EXPECT_EQ(run({"query", "--db", db, sql}, dir_).out, "node,n\na,60\nb,60\nc,60\nd,60\n");
    EXPECT_NE(run({"query", "--db", db, sql, "--format", "json"}, dir_).out.find("\"n\": 60"), std::string::npos);
    EXPECT_NE(run({"query", "--db", db, sql, "--format", "table"}, dir_).out.find("node | n "), std::string::npos);
    const Output bad = run({"query", "--db", db, "SELECT nope FROM jobs"}, dir_);
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("no such column: nope"), std::string::npos) << bad.err;
    const Output write = run({"query", "--db", db, "DELETE FROM jobs"}, dir_);
    EXPECT_EQ(write.status, 2);
    EXPECT_NE(write.err.find("only statements that read are run"), std::string::npos) << write.err;
}

TEST_F(Processes, QueryRunsExactlyOneStatementThatReads) {
    const std::string db = (dir_ / "r.sqlite").string();
    ASSERT_EQ(run({"submit", manifest(), "--db", db, "--quiet"}, dir_).status, 0);
    const std::string before = slurp(db);
    struct Case {
        std::string sql, says;
    };
    const std::vector<Case> refused{
        {"", "no SQL statement"},
        {"  ", "no SQL statement"},
        {";", "no SQL statement"},
        {"-- only a comment", "no SQL statement"},
        {"SELECT 1; DELETE FROM jobs", "one statement at a time"},
        {"SELECT 1; SELECT 2", "one statement at a time"},
        {"VACUUM INTO '" + (dir_ / "copy.sqlite").string() + "'", "only statements that read"},
        {"ATTACH '" + (dir_ / "other.sqlite").string() + "' AS o", "ATTACH and DETACH are refused"},
        {"PRAGMA journal_mode=DELETE", "only statements that read"},
    };
    for (const Case& c : refused) {
        const Output r = run({"query", "--db", db, c.sql}, dir_);
        EXPECT_EQ(r.status, 2) << c.sql;
        EXPECT_NE(r.err.find(c.says), std::string::npos) << c.sql << ": " << r.err;
    }
    EXPECT_FALSE(fs::exists(dir_ / "copy.sqlite"));
    EXPECT_FALSE(fs::exists(dir_ / "other.sqlite"));
    EXPECT_EQ(run({"query", "--db", db, "SELECT count(*) FROM jobs; -- and a comment"}, dir_).out, "count(*)\n240\n");
    EXPECT_EQ(slurp(db), before) << "the database is as it was";
}

// One writer per file, whatever its name: a hard link, a symlink and a
// path through '..' all meet the first writer's lock.
TEST_F(Processes, EveryNameOfTheDatabaseMeetsTheSameLock) {
    const std::string db = (dir_ / "r.sqlite").string();
    const std::string slow = slow_manifest();
    ASSERT_EQ(run({"submit", manifest(), "--db", db, "--quiet"}, dir_).status, 0);
    fs::create_directories(dir_ / "sub");
    fs::create_hard_link(db, dir_ / "hard.sqlite");
    fs::create_symlink(db, dir_ / "soft.sqlite");
    const pid_t first = spawn({kToy, "submit", slow, "--db", db, "--quiet"}, (dir_ / "first.txt").string());
    wait_for_lock(db, first);
    for (const std::string& other : std::vector<std::string>{(dir_ / "hard.sqlite").string(), (dir_ / "soft.sqlite").string(), (dir_ / "sub" / ".." / "r.sqlite").string()}) {
        const Output refused = run({"submit", slow, "--db", other, "--quiet"}, dir_);
        EXPECT_EQ(refused.status, 3) << other << ": " << refused.err;
        EXPECT_NE(refused.err.find("is in use by pid " + std::to_string(first)), std::string::npos) << refused.err;
        EXPECT_NE(refused.err.find("submit"), std::string::npos) << "the holder's command: " << refused.err;
    }
    EXPECT_EQ(wait_status(first), 0);
    EXPECT_EQ(run({"query", "--db", db, "PRAGMA integrity_check"}, dir_).out, "integrity_check\nok\n");
    EXPECT_FALSE(fs::exists(db + ".lock")) << "no lock file beside the database";
}

// Another program's file is refused before anything is written, made
// beside it, or switched: its bytes are as they were.
TEST_F(Processes, ForeignFilesAreRefusedUntouched) {
    const fs::path foreign = dir_ / "foreign.db";
    {
        db::Database d(foreign.string(), [] {
            db::OpenOptions o;
            o.wal = false;
            return o;
        }());
        d.exec("CREATE TABLE photos(x); INSERT INTO photos VALUES(1)");
    }
    const fs::path lookalike = dir_ / "lookalike.db";  // has tables called meta and jobs, and is not ours
    {
        db::Database d(lookalike.string(), [] {
            db::OpenOptions o;
            o.wal = false;
            return o;
        }());
        d.exec("CREATE TABLE meta(key, value); CREATE TABLE jobs(key); INSERT INTO meta VALUES('schema_version', '1')");
    }
    const fs::path wal = dir_ / "wal.db";  // another program's, in WAL mode
    {
        db::Database d(wal.string());
        d.exec("CREATE TABLE notes(x); INSERT INTO notes VALUES(1)");
    }
    std::ofstream(dir_ / "text.db") << "not a database at all\n";
    for (const fs::path& f : {foreign, lookalike, wal, dir_ / "text.db"}) {
        const std::string before = slurp(f.string());
        for (const std::vector<std::string>& cmd :
             {std::vector<std::string>{"submit", manifest(), "--db", f.string(), "--quiet"}, {"status", "--db", f.string()}, {"migrate", "--db", f.string()},
              {"resume", "--db", f.string()}, {"gc", "--db", f.string()}, {"report", "--db", f.string(), "search"}}) {
            const Output r = run(cmd, dir_);
            EXPECT_EQ(r.status, 2) << cmd[0] << " " << f << ": " << r.err;
            EXPECT_NE(r.err.find("not a chromasweep"), std::string::npos) << cmd[0] << " " << f << ": " << r.err;
        }
        EXPECT_EQ(slurp(f.string()), before) << f << " changed";
        for (const char* side : {"-wal", "-shm", "-journal", ".lock"}) EXPECT_FALSE(fs::exists(f.string() + side)) << f << side;
    }
    for (const char* dev : {"/dev/null", "/dev/full"}) {
        const Output r = run({"submit", manifest(), "--db", dev, "--quiet"}, dir_);
        EXPECT_EQ(r.status, 2) << dev;
        EXPECT_NE(r.err.find("is a character device, not a file"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(std::string(dev) + ".lock"));
        EXPECT_FALSE(fs::exists(std::string(dev) + "-wal"));
    }
    const Output d = run({"submit", manifest(), "--db", dir_.string(), "--quiet"}, dir_);
    EXPECT_EQ(d.status, 2);
    EXPECT_NE(d.err.find("is a directory, not a file"), std::string::npos) << d.err;
}

TEST_F(Processes, GcRemovesOnlyUnreferencedJobs) {
    const std::string db = (dir_ / "r.sqlite").string();
    ASSERT_EQ(run({"submit", manifest(), "--db", db, "--quiet"}, dir_).status, 0);
    std::string m = slurp(manifest());
    m.replace(m.find("\"add\": 1000"), 11, "\"add\": 2000");
    std::ofstream(dir_ / "m2.json") << m;
    ASSERT_EQ(run({"submit", (dir_ / "m2.json").string(), "--db", db, "--quiet"}, dir_).status, 0);
    const Output g = run({"gc", "--db", db, "--vacuum"}, dir_);
    EXPECT_EQ(g.status, 0) << g.err;
    EXPECT_NE(g.out.find("removed 180 jobs"), std::string::npos) << g.out;  // the old b, c, d
    EXPECT_NE(run({"submit", (dir_ / "m2.json").string(), "--db", db, "--quiet"}, dir_).out.find("sweep: executed 0, cached 240"),
              std::string::npos);
}

}  // namespace

namespace {

TEST_F(Processes, ProgressPrintsPlainLinesWhenNotATerminalAndNothingWhenQuiet) {
    const std::string db = (dir_ / "p.sqlite").string();
    const Output lines = run({"submit", manifest(), "--db", db, "--progress", "lines"}, dir_);
    EXPECT_EQ(lines.status, 0);
    EXPECT_NE(lines.err.find("progress: 240/240 jobs"), std::string::npos) << lines.err;
    EXPECT_NE(lines.out.find("sweep: executed 240, cached 0, failed 0, skipped 0"), std::string::npos) << lines.out;
    const Output quiet = run({"submit", manifest(), "--db", (dir_ / "q.sqlite").string(), "--quiet"}, dir_);
    EXPECT_EQ(quiet.err, "");
    EXPECT_NE(quiet.out.find("executed 240"), std::string::npos);
}

TEST_F(Processes, StatusShowsPerStageCountsAndTheViewsExist) {
    const std::string db = (dir_ / "s.sqlite").string();
    ASSERT_EQ(run({"submit", manifest(), "--db", db, "--quiet"}, dir_).status, 0);
    const Output st = run({"status", "--db", db}, dir_);
    EXPECT_NE(st.out.find("experiment sweep: complete"), std::string::npos) << st.out;
    EXPECT_NE(st.out.find("last run"), std::string::npos);
    EXPECT_NE(st.out.find("toy.spin"), std::string::npos);
    const Output v = run({"query", "--db", db, "SELECT count(*) FROM toy_results_by_experiment WHERE experiment='sweep'"}, dir_);
    EXPECT_EQ(v.out, "count(*)\n120\n");
    const Output o = run({"query", "--db", db, "SELECT status, count(*) FROM job_overview GROUP BY status"}, dir_);
    EXPECT_EQ(o.out, "status,count(*)\ndone,240\n");
}

}  // namespace

namespace {

TEST_F(Processes, SigintOrSigtermStopsCleanlyAndResumeFinishes) {
    const std::string slow = slow_manifest();
    for (const int sig : {SIGINT, SIGTERM}) {
        const std::string db = (dir_ / ("sig" + std::to_string(sig) + ".sqlite")).string();
        const std::string out = (dir_ / "sig.txt").string();
        const pid_t pid = spawn({kToy, "submit", slow, "--db", db, "--quiet"}, out);
        // Signal once some jobs are done (not after a fixed time: sanitizer builds start slowly).
        for (int i = 0; i < 400 && done_jobs(db) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(25));
        ASSERT_GT(done_jobs(db), 0);
        kill(pid, sig);
        EXPECT_EQ(wait_status(pid), 130) << "signal " << sig;
        EXPECT_NE(slurp(out + ".err").find("interrupted; finished work is kept"), std::string::npos) << slurp(out + ".err");
        EXPECT_NE(slurp(out).find("(interrupted)"), std::string::npos) << slurp(out);
        EXPECT_NE(run({"status", "--db", db}, dir_).out.find("experiment sweep: interrupted"), std::string::npos);
        const Output r = run({"resume", "--db", db, "--quiet"}, dir_);
        EXPECT_EQ(r.status, 0) << r.err;
        EXPECT_NE(run({"status", "--db", db}, dir_).out.find("experiment sweep: complete"), std::string::npos);
    }
}

TEST_F(Processes, TheExampleExperimentKilledAndResumedMatchesACleanRun) {
    const std::string example = std::string(CHROMASWEEP_SOURCE_DIR) + "/experiments/colour-tables.json";
    const std::string sql = "SELECT node, coords, space, normalised, pixels, distinct_colours, cells FROM convert_summary_by_experiment "
                            "ORDER BY node, coords";
    const std::string clean = (dir_ / "clean.sqlite").string(), killed = (dir_ / "killed.sqlite").string();
    ASSERT_EQ(run({"submit", example, "--db", clean, "--quiet"}, dir_).status, 0);
    const std::string want = run({"query", "--db", clean, sql}, dir_).out;
    ASSERT_GT(std::count(want.begin(), want.end(), '\n'), 336);
    const pid_t pid = spawn({kToy, "submit", example, "--db", killed, "--quiet"}, (dir_ / "k.txt").string());
    std::this_thread::sleep_for(std::chrono::milliseconds(800));
    kill(pid, SIGKILL);
    wait_status(pid);
    // Resume; or, if the kill came before the experiment was recorded, run the manifest again.
    const Output exp = run({"query", "--db", killed, "SELECT count(*) FROM experiments"}, dir_);
    const bool recorded = exp.status == 0 && exp.out == "count(*)\n1\n";
    const Output r = recorded ? run({"resume", "--db", killed, "--quiet"}, dir_) : run({"submit", example, "--db", killed, "--quiet"}, dir_);
    EXPECT_EQ(r.status, 0) << r.err << r.out;
    EXPECT_EQ(run({"query", "--db", killed, sql}, dir_).out, want);
    EXPECT_EQ(run({"query", "--db", killed, "PRAGMA integrity_check"}, dir_).out, "integrity_check\nok\n");
}

}  // namespace
