#include "pipeline/scaleout/run_folder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace chromasweep::scaleout {
namespace {

using pipeline::Json;

constexpr const char* kFormat = "chromasweep-shard";
constexpr int kFormatVersion = 1;

std::string rel(std::size_t wave, std::size_t shard, const char* suffix) {
    return "wave-" + std::to_string(wave) + "/shard-" + std::to_string(shard) + suffix;
}


// Every job a shard's jobs read that is not in it, and (for a view, which is
// rebuilt) what that reads in turn, up to stored jobs.
// Jobs of equal key are one (ShardPlan::same_as): inputs name the first.
std::vector<std::uint32_t> context_of(const pipeline::Plan& plan, const ShardPlan& shards, const std::vector<std::uint32_t>& jobs,
                                      const std::vector<char>& in_shard) {
    std::set<std::uint32_t> context;
    std::vector<std::uint32_t> todo;
    auto reads = [&](std::uint32_t j) {
        for (std::uint32_t input : plan.jobs[j].inputs) {
            const std::uint32_t i = shards.same_as[input];
            if (!in_shard[i] && context.insert(i).second) todo.push_back(i);
        }
    };
    for (std::uint32_t j : jobs) reads(j);
    while (!todo.empty()) {
        const std::uint32_t i = todo.back();
        todo.pop_back();
        if (!plan.stage_of(plan.jobs[i]).persist) reads(i);
    }
    return {context.begin(), context.end()};
}

}  // namespace

void write_atomically(const fs::path& to, const std::string& text) {
    const fs::path tmp = to.string() + ".tmp." + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        out.flush();
        if (!out) throw std::runtime_error("cannot write '" + tmp.string() + "'");
    }
    fs::rename(tmp, to);
}

fs::path runs_dir(const std::string& db_path) { return fs::absolute(db_path + ".runs"); }
fs::path wave_dir(const fs::path& run, std::size_t wave) { return run / ("wave-" + std::to_string(wave)); }
fs::path shard_file(const fs::path& run, std::size_t wave, std::size_t shard) { return run / rel(wave, shard, ".json"); }
fs::path shard_database(const fs::path& run, std::size_t wave, std::size_t shard, bool partial) {
    return run / rel(wave, shard, partial ? ".partial.sqlite" : ".sqlite");
}
fs::path shard_log(const fs::path& run, std::size_t wave, std::size_t shard) { return run / rel(wave, shard, ".log"); }

std::vector<std::int64_t> run_ids(const std::string& db_path) {
    std::vector<std::int64_t> out;
    std::error_code ec;
    const fs::path dir = runs_dir(db_path);
    if (!fs::is_directory(dir, ec)) return out;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos || !fs::exists(e.path() / "run.json")) continue;
        out.push_back(std::stoll(name));
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<std::string> cached_inputs(const pipeline::Plan& plan, const std::vector<char>& runs, const ShardPlan& shards) {
    std::set<std::string> keys;
    for (const Wave& w : shards.waves)
        for (const Shard& s : w.shards) {
            std::vector<char> in(plan.jobs.size(), 0);
            for (std::uint32_t j : s.jobs) in[j] = 1;
            for (std::uint32_t i : context_of(plan, shards, s.jobs, in))
                if (!runs[i] && plan.stage_of(plan.jobs[i]).persist) keys.insert(plan.jobs[i].key.hex());
        }
    return {keys.begin(), keys.end()};
}

void write_shard_files(const fs::path& run, const pipeline::Plan& plan, const std::vector<char>& runs, const ShardPlan& shards,
                       const ShardHeader& h) {
    std::vector<char> in(plan.jobs.size(), 0);
    for (std::size_t w = 0; w < shards.waves.size(); ++w) {
        fs::create_directories(wave_dir(run, w));
        for (std::size_t k = 0; k < shards.waves[w].shards.size(); ++k) {
            const Shard& s = shards.waves[w].shards[k];
            for (std::uint32_t j : s.jobs) in[j] = 1;
            const std::vector<std::uint32_t> context = context_of(plan, shards, s.jobs, in);
            std::vector<std::uint32_t> all;
            std::merge(s.jobs.begin(), s.jobs.end(), context.begin(), context.end(), std::back_inserter(all));

            Json f;
            f["format"] = kFormat;
            f["version"] = kFormatVersion;
            f["run"] = h.run;
            f["wave"] = w;
            f["shard"] = k;
            f["experiment"] = h.experiment;
            f["manifest"] = h.manifest_text;
            f["manifest_path"] = h.manifest_path;
            f["base_dir"] = h.base_dir;
            f["database"] = h.database;
            f["dims"] = plan.dim_names;
            // The databases read, relative to the run folder.
            std::vector<std::string> read;
            std::map<std::string, int> read_index;
            auto source = [&](const std::string& r) {
                auto [it, fresh] = read_index.emplace(r, static_cast<int>(read.size()));
                if (fresh) read.push_back(r);
                return it->second;
            };
            Json nodes = Json::array(), variants = Json::array(), jobs = Json::array();
            std::unordered_map<std::uint32_t, std::size_t> node_index, variant_index, position;
            for (std::uint32_t j : all) {
                const pipeline::Job& job = plan.jobs[j];
                const auto [ni, nfresh] = node_index.emplace(job.node, nodes.size());
                if (nfresh) {
                    const auto& node = plan.manifest->nodes[job.node];
                    nodes.push_back({{"name", node.name}, {"stage", node.stage->name}, {"version", node.stage->version}});
                }
                const auto [vi, vfresh] = variant_index.emplace(job.variant, variants.size());
                if (vfresh)
                    variants.push_back({{"node", ni->second}, {"params", plan.variants[job.variant].params},
                                        {"key_params", plan.variants[job.variant].key_params}});
                Json o;
                o["key"] = job.key.hex();
                o["variant"] = vi->second;
                Json coords = Json::array();
                for (const pipeline::Coord& c : job.coords) coords.push_back({c.dim, plan.dim_values[c.value]});
                o["coords"] = std::move(coords);
                const bool own = in[j] != 0, stored = plan.stage_of(job).persist;
                if (own || !stored) {
                    Json ins = Json::array();
                    for (std::uint32_t i : job.inputs) ins.push_back(position.at(shards.same_as[i]));
                    o["inputs"] = std::move(ins);
                } else {
                    // Read, not computed: from the earlier wave's shard that ran it, or from the cached inputs.
                    o["read"] = source(runs[j] ? rel(static_cast<std::size_t>(shards.wave_of[j]), static_cast<std::size_t>(shards.shard_of[j]), ".sqlite")
                                               : std::string("inputs.sqlite"));
                }
                o["run"] = own;
                position[j] = jobs.size();
                jobs.push_back(std::move(o));
            }
            f["read"] = read;
            f["nodes"] = std::move(nodes);
            f["variants"] = std::move(variants);
            f["jobs"] = std::move(jobs);
            f["shard_jobs"] = s.jobs.size();
            write_atomically(shard_file(run, w, k), f.dump(1) + "\n");
            for (std::uint32_t j : s.jobs) in[j] = 0;
        }
    }
}

db::ShardRecord LoadedShard::record() const {
    db::ShardRecord r;
    r.experiment = header.experiment;
    r.manifest_digest = db::manifest_digest(header.manifest_text);
    r.run = header.run;
    r.wave = wave;
    r.shard = shard;
    r.jobs = static_cast<std::int64_t>(jobs);
    return r;
}

LoadedShard load_shard(const std::string& path, const pipeline::StageRegistry& registry) {
    auto fail = [&](const std::string& where, const std::string& what) -> std::runtime_error {
        return std::runtime_error("shard file '" + path + "': " + (where.empty() ? "" : where + ": ") + what);
    };
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw fail("", fs::exists(path, ec) ? "not a regular file" : "does not exist");
    Json f;
    {
        std::ifstream in(path, std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        try {
            f = Json::parse(text.str());
        } catch (const Json::exception& e) {
            throw fail("", std::string("not JSON: ") + e.what());
        }
    }
    LoadedShard s;
    std::string where;  // the JSON path being read, for the message
    try {
        if (!f.is_object() || !f.contains("format") || f["format"] != kFormat) throw fail("/format", "not a chromasweep shard file");
        if (!f.contains("version") || f["version"] != kFormatVersion)
            throw fail("/version", "format version " + f.value("version", Json()).dump() + "; this chromasweep reads " + std::to_string(kFormatVersion));
        s.path = path;
        s.run = fs::absolute(path).parent_path().parent_path();
        where = "/run";
        s.header.run = f.at("run").get<std::int64_t>();
        where = "/wave";
        s.wave = f.at("wave").get<std::int64_t>();
        where = "/shard";
        s.shard = f.at("shard").get<std::int64_t>();
        // Where it is published follows from its wave and shard: a copy
        // under another name would publish over another shard's database.
        if (s.wave < 0 || s.shard < 0 ||
            fs::weakly_canonical(path) != fs::weakly_canonical(shard_file(s.run, static_cast<std::size_t>(s.wave), static_cast<std::size_t>(s.shard))))
            throw fail("/shard", "says wave " + std::to_string(s.wave) + " shard " + std::to_string(s.shard) + ", which is not this file's place in its run folder");
        where = "/experiment";
        s.header.experiment = f.at("experiment").get<std::string>();
        where = "/manifest";
        s.header.manifest_text = f.at("manifest").get<std::string>();
        s.header.manifest_path = f.at("manifest_path").get<std::string>();
        s.header.base_dir = f.at("base_dir").get<std::string>();
        s.header.database = f.at("database").get<std::string>();
        where = "/read";
        for (const auto& r : f.at("read")) {
            const fs::path rel_path = r.get<std::string>();
            if (rel_path.is_absolute() || rel_path.lexically_normal().string().rfind("..", 0) == 0) throw fail(where, "a database outside the run folder");
            s.databases.push_back((s.run / rel_path).string());
        }

        s.manifest = std::make_unique<pipeline::Manifest>();
        pipeline::Manifest& m = *s.manifest;
        m.file = path;
        m.experiment = s.header.experiment;
        m.text = s.header.manifest_text;
        m.base_dir = s.header.base_dir;
        pipeline::Plan& p = s.plan;
        p.manifest = &m;
        where = "/dims";
        p.dim_names = f.at("dims").get<std::vector<std::string>>();
        const Json& nodes = f.at("nodes");
        for (std::size_t i = 0; i < nodes.size(); ++i) {
            where = "/nodes/" + std::to_string(i);
            pipeline::NodeSpec n;
            n.name = nodes[i].at("name").get<std::string>();
            const std::string stage = nodes[i].at("stage").get<std::string>(), version = nodes[i].at("version").get<std::string>();
            n.stage = registry.find(stage);
            if (!n.stage) throw fail(where, "unknown stage '" + stage + "'");
            if (n.stage->version != version)
                throw fail(where, "stage " + stage + " is version " + version + " in the shard and " + n.stage->version +
                                      " in this chromasweep: run the chromasweep that planned it");
            m.nodes.push_back(std::move(n));
        }
        // Each variant's key parameters recomputed from its parameters, files
        // hashed as they are now: an edited parameter, or a source file changed
        // since submission, no longer gives the key it is to be stored under.
        std::map<std::string, std::string> file_hashes;
        auto content = [&](const std::string& file) {
            auto it = file_hashes.find(file);
            if (it == file_hashes.end()) {
                try {
                    it = file_hashes.emplace(file, "content:" + pipeline::hash_file(file).hex()).first;
                } catch (const std::exception& e) {
                    throw fail(where, e.what());
                }
            }
            return it->second;
        };
        std::vector<std::size_t> variant_node;
        const Json& variants = f.at("variants");
        for (std::size_t i = 0; i < variants.size(); ++i) {
            where = "/variants/" + std::to_string(i);
            pipeline::Variant v;
            const std::size_t node = variants[i].at("node").get<std::size_t>();
            if (node >= m.nodes.size()) throw fail(where + "/node", "no such node");
            const pipeline::StageDef& st = *m.nodes[node].stage;
            v.params = variants[i].at("params");
            if (!v.params.is_object()) throw fail(where + "/params", "not an object");
            try {
                v.typed = st.parse(v.params);
            } catch (const std::exception& e) {
                throw fail(where + "/params", e.what());
            }
            v.key_params = pipeline::key_params_of(st, v.params);
            pipeline::add_source_contents(
                st, v.params, &v.typed, v.key_params, [&](const std::string& file, const std::string&) -> std::optional<std::string> { return content(file); },
                [&](const std::string& what) { throw fail(where, what); });
            if (v.key_params != variants[i].at("key_params"))
                throw fail(where, "its parameters and source files give other key parameters than it was planned with (" + v.key_params.dump() + ", not " +
                                      variants[i].at("key_params").dump() + "): the file was edited, or a source file changed since submission");
            v.key_text = v.key_params.dump();
            p.variants.push_back(std::move(v));
            variant_node.push_back(node);
        }
        std::unordered_map<std::string, std::uint32_t> values;
        const Json& jobs = f.at("jobs");
        p.jobs.reserve(jobs.size());
        for (std::size_t i = 0; i < jobs.size(); ++i) {
            where = "/jobs/" + std::to_string(i);
            const Json& o = jobs[i];
            pipeline::Job job;
            const std::size_t v = o.at("variant").get<std::size_t>();
            if (v >= p.variants.size()) throw fail(where + "/variant", "no such variant");
            job.variant = static_cast<std::uint32_t>(v);
            job.node = static_cast<std::uint32_t>(variant_node[v]);
            try {
                job.key = pipeline::Key::from_hex(o.at("key").get<std::string>());
            } catch (const std::invalid_argument& e) {
                throw fail(where + "/key", e.what());
            }
            for (const auto& c : o.at("coords")) {
                const std::uint32_t dim = c.at(0).get<std::uint32_t>();
                if (dim >= p.dim_names.size()) throw fail(where + "/coords", "no such dimension");
                const std::string text = c.at(1).get<std::string>();
                const auto [it, fresh] = values.emplace(text, static_cast<std::uint32_t>(p.dim_values.size()));
                if (fresh) p.dim_values.push_back(text);
                job.coords.push_back({dim, it->second});
            }
            std::sort(job.coords.begin(), job.coords.end(), [](const pipeline::Coord& x, const pipeline::Coord& y) { return x.dim < y.dim; });
            const bool own = o.at("run").get<bool>();
            const pipeline::StageDef& st = *m.nodes[job.node].stage;
            std::int32_t src = -1;
            if (o.contains("read")) {
                // Read, not computed: only a stored job of another shard or the cache.
                src = o.at("read").get<std::int32_t>();
                if (own || !st.persist || src < 0 || static_cast<std::size_t>(src) >= s.databases.size())
                    throw fail(where + "/read", own || !st.persist ? "a job that is run or not stored cannot be read" : "no such database");
            } else {
                for (const auto& in : o.at("inputs")) {
                    const std::size_t k = in.get<std::size_t>();
                    if (k >= i) throw fail(where + "/inputs", "an input that does not come before the job");
                    job.inputs.push_back(static_cast<std::uint32_t>(k));
                }
                // As many inputs as the stage takes, each of the type it takes.
                const std::size_t want = st.inputs.size();
                if (st.variadic_inputs ? job.inputs.empty() : job.inputs.size() != want)
                    throw fail(where + "/inputs", std::to_string(job.inputs.size()) + " inputs for stage " + st.name);
                for (std::size_t k = 0; k < job.inputs.size(); ++k) {
                    const pipeline::DataType* expected = st.inputs[st.variadic_inputs ? 0 : k];
                    if (p.stage_of(p.jobs[job.inputs[k]]).output != expected)
                        throw fail(where + "/inputs", "input " + std::to_string(k) + " is " + p.stage_of(p.jobs[job.inputs[k]]).output->name + ", not the " +
                                                          expected->name + " stage " + st.name + " takes");
                }
                pipeline::KeyHasher h;
                h.add("chromasweep-job/1").add(st.name).add(st.version).add(p.variants[v].key_text);
                for (std::uint32_t k : job.inputs) h.add(p.jobs[k].key);
                if (h.finish() != job.key)
                    throw fail(where + "/key", "job " + job.key.hex() + " is not the hash of its stage, parameters and inputs (the file was edited, or written by another chromasweep)");
            }
            if (!own && st.persist && src < 0) throw fail(where, "a stored job that is neither run nor read");
            p.jobs.push_back(std::move(job));
            s.only.push_back(own ? 1 : 0);
            s.source.push_back(src);
            s.jobs += own ? 1 : 0;
        }
    } catch (const Json::exception& e) {
        throw fail(where, e.what());
    }
    return s;
}

void publish_file(const fs::path& from, const fs::path& to) {
    // Node-local scratch is another filesystem than the run folder: copy
    // there, then rename. On the same filesystem a rename alone does.
    std::error_code ec;
    fs::rename(from, to, ec);
    if (!ec) return;
    const fs::path tmp = to.string() + ".tmp." + std::to_string(::getpid());
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing);
    const int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd >= 0) {
        ::fsync(fd);
        ::close(fd);
    }
    fs::rename(tmp, to);
}

}  // namespace chromasweep::scaleout
