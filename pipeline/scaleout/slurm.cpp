#include "pipeline/scaleout/slurm.hpp"

#include <sys/stat.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "pipeline/scaleout/process.hpp"

namespace chromasweep::scaleout::slurm {
namespace {

// Single-quoted for bash: what is inside is taken as it is.
std::string quoted(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

std::string first_line(const std::string& s) {
    const auto nl = s.find('\n');
    return nl == std::string::npos ? s : s.substr(0, nl);
}

std::string trimmed(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
    return s;
}

void write_script(const fs::path& to, const std::string& text) {
    const fs::path tmp = to.string() + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << text;
        if (!out) throw std::runtime_error("cannot write '" + tmp.string() + "'");
    }
    ::chmod(tmp.c_str(), 0755);
    fs::rename(tmp, to);
}

std::string directives(const std::string& job_name, const Options& o, int cpus) {
    std::string s = "#SBATCH --job-name=" + job_name + "\n#SBATCH --cpus-per-task=" + std::to_string(cpus) + "\n";
    if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
    if (!o.account.empty()) s += "#SBATCH --account=" + o.account + "\n";
    if (!o.time.empty()) s += "#SBATCH --time=" + o.time + "\n";
    for (const auto& a : o.sbatch_args) s += "#SBATCH " + a + "\n";
    return s;
}

}  // namespace

bool available() { return have_program("sbatch"); }

Config parse_config(const std::string& text) {
    Config c;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        const auto eq = line.find('=');
        if (eq == std::string::npos) continue;
        std::string k = trimmed(line.substr(0, eq)), v = trimmed(line.substr(eq + 1));
        while (!v.empty() && v.front() == ' ') v.erase(v.begin());
        try {
            if (k == "MaxArraySize") c.max_array_size = std::stoul(v);
            else if (k == "MaxJobCount") c.max_job_count = std::stoul(v);
        } catch (const std::exception&) {
            throw std::runtime_error("scontrol show config: " + k + " = '" + v + "' is not a number");
        }
    }
    return c;
}

Config read_config() {
    const CommandResult r = run_command({"scontrol", "show", "config"});
    if (r.status != 0) throw std::runtime_error("scontrol show config failed: " + first_line(r.err.empty() ? r.out : r.err));
    return parse_config(r.out);
}

fs::path write_wave_script(const fs::path& run, std::size_t wave, std::size_t shards, const std::string& job_name, const Options& o) {
    const fs::path dir = run / ("wave-" + std::to_string(wave));
    std::string s = "#!/bin/bash\n";
    s += "# chromasweep: wave " + std::to_string(wave) + " of cluster run " + run.filename().string() + ", one array task a shard.\n";
    s += "# Task i runs the jobs of shard-i.json on its CPUs, in a database of its own on node-local\n";
    s += "# scratch, and publishes it as shard-i.sqlite (shard-i.partial.sqlite if it was stopped).\n";
    s += "#SBATCH --array=0-" + std::to_string(shards - 1) + (o.max_running ? "%" + std::to_string(o.max_running) : "") + "\n";
    s += directives(job_name, o, o.cpus_per_task);
    s += "#SBATCH --output=" + (dir / "shard-%a.log").string() + "\n";
    s += "exec " + quoted(o.chromasweep) + " worker --shard " + quoted(dir.string()) + "/shard-\"$SLURM_ARRAY_TASK_ID\".json --jobs \"${SLURM_CPUS_PER_TASK:-1}\"";
    if (!o.scratch.empty()) s += " --scratch " + quoted(o.scratch);
    std::ostringstream minutes;
    minutes << o.publish_minutes;
    s += " --publish-minutes " + minutes.str() + "\n";
    const fs::path to = dir / "submit.sh";
    write_script(to, s);
    return to;
}

fs::path write_merge_script(const fs::path& run, const std::string& database, std::int64_t run_id, const std::string& job_name,
                            const Options& o) {
    std::string s = "#!/bin/bash\n";
    s += "# chromasweep: merges what the shards of cluster run " + std::to_string(run_id) + " published into the database,\n";
    s += "# after the last wave has ended however it ended. Exits non-zero if a shard failed or is missing.\n";
    s += directives(job_name, o, 1);
    s += "#SBATCH --output=" + (run / "merge.log").string() + "\n";
    s += "exec " + quoted(o.chromasweep) + " merge --db " + quoted(database) + " --run " + std::to_string(run_id) + " --wait\n";
    const fs::path to = run / "merge.sh";
    write_script(to, s);
    return to;
}

std::string submit(const fs::path& script, const std::string& dependency) {
    std::vector<std::string> argv = {"sbatch", "--parsable"};
    if (!dependency.empty()) {
        argv.push_back("--dependency=" + dependency);
        argv.push_back("--kill-on-invalid-dep=yes");
    }
    argv.push_back(script.string());
    const CommandResult r = run_command(argv);
    if (r.status != 0) throw std::runtime_error("sbatch " + script.string() + " failed: " + trimmed(r.err.empty() ? r.out : r.err));
    std::string id = trimmed(r.out);
    if (const auto semi = id.find(';'); semi != std::string::npos) id = id.substr(0, semi);  // "id;cluster"
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
        throw std::runtime_error("sbatch " + script.string() + " printed '" + trimmed(r.out) + "', not a job id");
    return id;
}

std::vector<Task> parse_queue(const std::string& text) {
    std::vector<Task> out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream f(line);
        Task t;
        std::string index;
        if (!(f >> t.job_id >> index >> t.state >> t.name)) continue;
        std::getline(f, t.reason);
        t.reason = trimmed(t.reason);
        while (!t.reason.empty() && t.reason.front() == ' ') t.reason.erase(t.reason.begin());
        if (index == "N/A") {
            out.push_back(std::move(t));
            continue;
        }
        // One index, or a range of pending ones: [2-5%2], [1,3-4].
        if (index.front() == '[') index = index.substr(1, index.find_first_of("]%") - 1);
        std::istringstream parts(index);
        std::string part;
        while (std::getline(parts, part, ',')) {
            try {
                const auto dash = part.find('-');
                const long a = std::stol(part.substr(0, dash)), b = dash == std::string::npos ? a : std::stol(part.substr(dash + 1));
                for (long i = a; i <= b; ++i) {
                    Task e = t;
                    e.index = i;
                    out.push_back(std::move(e));
                }
            } catch (const std::exception&) {
                // not an index: a line of another format, left out
            }
        }
    }
    return out;
}

std::vector<Task> queue(const std::vector<std::string>& job_names) {
    if (job_names.empty()) return {};
    std::string names;
    for (const auto& n : job_names) names += (names.empty() ? "" : ",") + n;
    const CommandResult r = run_command({"squeue", "--noheader", "--array", "--name=" + names, "--format=%F %K %t %j %r"});
    if (r.status != 0) throw std::runtime_error("squeue failed: " + first_line(r.err.empty() ? r.out : r.err));
    return parse_queue(r.out);
}

void cancel(const std::vector<std::string>& job_ids) {
    if (job_ids.empty()) return;
    std::vector<std::string> argv = {"scancel"};
    argv.insert(argv.end(), job_ids.begin(), job_ids.end());
    const CommandResult r = run_command(argv);
    if (r.status != 0) throw std::runtime_error("scancel failed: " + first_line(r.err.empty() ? r.out : r.err));
}

}  // namespace chromasweep::scaleout::slurm
