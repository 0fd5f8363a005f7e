#include "pipeline/scaleout/shard.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <unordered_set>

namespace chromasweep::scaleout {
namespace {

constexpr std::int32_t kNone = -1, kMany = -2;

}  // namespace

ShardPlan make_shards(const pipeline::Plan& plan, const std::vector<char>& run, const ShardOptions& o) {
    const std::size_t n = plan.jobs.size();
    if (run.size() != n) throw std::invalid_argument("make_shards: run flags for " + std::to_string(run.size()) + " of " + std::to_string(n) + " jobs");
    if (o.shards == 0 && !(o.shard_seconds > 0)) throw std::invalid_argument("give a number of shards or a positive time a shard");
    if (o.cpus_per_task < 1) throw std::invalid_argument("cpus per task must be at least 1");
    if (o.max_array_size < 1) throw std::invalid_argument("the array size limit must be at least 1");

    // Jobs of equal key (two nodes asking for the same computation) are one:
    // the first stands for the others, which no shard computes again.
    std::vector<std::uint32_t> same_as(n);
    {
        std::unordered_map<pipeline::Key, std::uint32_t, pipeline::KeyHash> first;
        first.reserve(n);
        for (std::uint32_t j = 0; j < n; ++j) same_as[j] = run[j] ? first.emplace(plan.jobs[j].key, j).first->second : j;
    }
    std::vector<char> runs(run);
    for (std::uint32_t j = 0; j < n; ++j)
        if (same_as[j] != j) runs[j] = 0;

    // Each chain is named by its root, a job that runs and has no input that runs.
    // Pass 1: the root of every job that descends from one root alone (kMany:
    // from several); how many such joins read each root (its popularity).
    std::vector<std::int32_t> root(n, kNone);
    std::vector<std::uint32_t> popularity(n, 0);
    std::vector<std::int32_t> seen;
    auto distinct = [&](const pipeline::Job& job, const std::vector<std::int32_t>& of) {
        seen.clear();
        for (std::uint32_t input : job.inputs) {
            const std::uint32_t i = same_as[input];
            if (runs[i] && std::find(seen.begin(), seen.end(), of[i]) == seen.end()) seen.push_back(of[i]);
        }
    };
    for (std::uint32_t j = 0; j < n; ++j) {
        if (!runs[j]) continue;
        distinct(plan.jobs[j], root);
        if (seen.empty()) root[j] = static_cast<std::int32_t>(j);
        else if (seen.size() == 1) root[j] = seen[0];
        else {
            root[j] = kMany;
            for (std::int32_t r : seen)
                if (r >= 0) ++popularity[r];
        }
    }
    // Pass 2: every job's chain. A join goes with the least read of its
    // inputs' chains (ties: the earlier root); the others must finish first.
    // Every "before" edge goes from a chain to one before it in the order
    // (popularity, root), so the chains' graph has no cycle.
    auto before = [&](std::int32_t a, std::int32_t b) { return std::pair(popularity[a], a) < std::pair(popularity[b], b); };
    std::vector<std::int32_t> home(n, kNone);
    std::unordered_set<std::uint64_t> edges;  // (earlier chain << 32) | later chain
    std::size_t chains = 0;
    for (std::uint32_t j = 0; j < n; ++j) {
        if (!runs[j]) continue;
        distinct(plan.jobs[j], home);
        if (seen.empty()) {
            home[j] = static_cast<std::int32_t>(j);
            ++chains;
            continue;
        }
        const std::int32_t h = *std::min_element(seen.begin(), seen.end(), before);
        home[j] = h;
        for (std::int32_t other : seen)
            if (other != h) edges.insert((static_cast<std::uint64_t>(other) << 32) | static_cast<std::uint32_t>(h));
    }

    // Waves, as late as possible: depth(c) = 0 for a chain nothing waits
    // for, else 1 + the deepest chain waiting for it; wave = max depth - depth.
    std::vector<std::int32_t> roots;
    for (std::uint32_t j = 0; j < n; ++j)
        if (runs[j] && home[j] == static_cast<std::int32_t>(j)) roots.push_back(static_cast<std::int32_t>(j));
    std::unordered_map<std::int32_t, std::vector<std::int32_t>> waiting;  // chain -> chains that wait for it
    for (std::uint64_t e : edges) waiting[static_cast<std::int32_t>(e >> 32)].push_back(static_cast<std::int32_t>(e & 0xffffffffu));
    std::vector<std::int32_t> order = roots;
    std::sort(order.begin(), order.end(), before);  // the waiting come before what they wait for
    std::unordered_map<std::int32_t, std::int32_t> depth;
    std::int32_t max_depth = 0;
    for (std::int32_t c : order) {
        std::int32_t d = 0;
        if (auto it = waiting.find(c); it != waiting.end())
            for (std::int32_t w : it->second) d = std::max(d, depth.at(w) + 1);
        depth[c] = d;
        max_depth = std::max(max_depth, d);
    }

    // Costs: the stages' recorded means, else counts.
    double known_sum = 0;
    for (const auto& [stage, s] : o.stage_seconds) known_sum += s;
    const double fallback = o.stage_seconds.empty() ? 1.0 : known_sum / static_cast<double>(o.stage_seconds.size());
    std::unordered_map<const pipeline::StageDef*, double> stage_cost;
    for (const auto& node : plan.manifest->nodes) {
        const auto it = o.stage_seconds.find(node.stage->name);
        stage_cost[node.stage] = it != o.stage_seconds.end() ? std::max(it->second, 1e-6) : fallback;
    }
    std::unordered_map<std::int32_t, double> chain_cost;
    std::size_t jobs = 0;
    for (std::uint32_t j = 0; j < n; ++j)
        if (runs[j]) chain_cost[home[j]] += stage_cost.at(&plan.stage_of(plan.jobs[j])), ++jobs;

    ShardPlan out;
    out.jobs = jobs;
    out.chains = chains;
    out.timed = !o.stage_seconds.empty();
    out.wave_of.assign(n, -1);
    out.shard_of.assign(n, -1);
    out.same_as = same_as;
    if (jobs == 0) return out;
    const std::size_t n_waves = static_cast<std::size_t>(max_depth) + 1;
    std::vector<std::vector<std::int32_t>> wave_chains(n_waves);
    for (std::int32_t c : roots) wave_chains[static_cast<std::size_t>(max_depth - depth.at(c))].push_back(c);
    std::vector<double> wave_cost(n_waves, 0);
    for (std::size_t w = 0; w < n_waves; ++w)
        for (std::int32_t c : wave_chains[w]) wave_cost[w] += chain_cost.at(c);
    const double biggest = *std::max_element(wave_cost.begin(), wave_cost.end());

    out.waves.resize(n_waves);
    std::unordered_map<std::int32_t, std::pair<std::int32_t, std::int32_t>> place;  // chain -> (wave, shard)
    for (std::size_t w = 0; w < n_waves; ++w) {
        auto& cs = wave_chains[w];
        // --shards N: the costliest wave in N shards, the others in proportion;
        // a time a shard: as many as the wave's cost needs.
        double want = o.shards > 0 ? std::round(static_cast<double>(o.shards) * wave_cost[w] / biggest)
                                   : std::ceil(wave_cost[w] / (o.shard_seconds * o.cpus_per_task));
        std::size_t k = static_cast<std::size_t>(std::max(1.0, want));
        k = std::min({k, cs.size(), o.max_array_size});
        // Longest processing time first, into the least loaded shard.
        std::sort(cs.begin(), cs.end(), [&](std::int32_t a, std::int32_t b) {
            const double ca = chain_cost.at(a), cb = chain_cost.at(b);
            return ca != cb ? ca > cb : a < b;
        });
        using Load = std::pair<double, std::size_t>;
        std::priority_queue<Load, std::vector<Load>, std::greater<>> loads;
        for (std::size_t s = 0; s < k; ++s) loads.emplace(0.0, s);
        Wave& wave = out.waves[w];
        wave.shards.resize(k);
        wave.cost = wave_cost[w];
        for (std::int32_t c : cs) {
            auto [load, s] = loads.top();
            loads.pop();
            place[c] = {static_cast<std::int32_t>(w), static_cast<std::int32_t>(s)};
            wave.shards[s].cost += chain_cost.at(c);
            loads.emplace(load + chain_cost.at(c), s);
        }
    }
    for (std::uint32_t j = 0; j < n; ++j) {
        if (!runs[j]) continue;
        const auto [w, s] = place.at(home[j]);
        out.wave_of[j] = w;
        out.shard_of[j] = s;
        out.waves[static_cast<std::size_t>(w)].shards[static_cast<std::size_t>(s)].jobs.push_back(j);
    }
    for (std::uint32_t j = 0; j < n; ++j)
        if (run[j] && same_as[j] != j) out.wave_of[j] = out.wave_of[same_as[j]], out.shard_of[j] = out.shard_of[same_as[j]];
    return out;
}

std::string check_shards(const pipeline::Plan& plan, const std::vector<char>& run, const ShardPlan& s, std::size_t max_array_size) {
    const std::size_t n = plan.jobs.size();
    std::vector<std::int32_t> wave(n, -1), shard(n, -1);
    std::vector<std::uint32_t> position(n, 0);
    for (std::size_t w = 0; w < s.waves.size(); ++w) {
        if (s.waves[w].shards.size() > max_array_size)
            return "wave " + std::to_string(w) + " has " + std::to_string(s.waves[w].shards.size()) + " shards, more than the array limit " +
                   std::to_string(max_array_size);
        for (std::size_t k = 0; k < s.waves[w].shards.size(); ++k) {
            const auto& jobs = s.waves[w].shards[k].jobs;
            if (jobs.empty()) return "wave " + std::to_string(w) + " shard " + std::to_string(k) + " is empty";
            for (std::size_t p = 0; p < jobs.size(); ++p) {
                const std::uint32_t j = jobs[p];
                if (j >= n) return "a shard names job " + std::to_string(j) + " of a plan of " + std::to_string(n);
                if (!run[j]) return "job " + std::to_string(j) + " is cached but in a shard";
                if (wave[j] >= 0) return "job " + std::to_string(j) + " is in two shards";
                if (p > 0 && jobs[p - 1] >= j) return "wave " + std::to_string(w) + " shard " + std::to_string(k) + " is not in plan order";
                wave[j] = static_cast<std::int32_t>(w), shard[j] = static_cast<std::int32_t>(k), position[j] = static_cast<std::uint32_t>(p);
            }
        }
    }
    const auto same = [&](std::size_t j) -> std::size_t { return s.same_as.empty() ? j : s.same_as[j]; };
    for (std::size_t j = 0; j < n; ++j) {
        if (!run[j]) continue;
        if (same(j) != j) {
            if (plan.jobs[same(j)].key != plan.jobs[j].key) return "job " + std::to_string(j) + " stands in for a job of another key";
            if (wave[j] >= 0) return "job " + std::to_string(j) + " is computed twice (its key is job " + std::to_string(same(j)) + "'s)";
            continue;
        }
        if (wave[j] < 0) return "job " + std::to_string(j) + " runs but is in no shard";
        for (std::uint32_t input : plan.jobs[j].inputs) {
            const std::size_t i = same(input);
            if (!run[i]) continue;
            const bool here = wave[i] == wave[j] && shard[i] == shard[j];
            if (here ? position[i] >= position[j] : wave[i] >= wave[j])
                return "job " + std::to_string(j) + " (wave " + std::to_string(wave[j]) + ", shard " + std::to_string(shard[j]) + ") reads job " +
                       std::to_string(i) + " (wave " + std::to_string(wave[i]) + ", shard " + std::to_string(shard[i]) + "), which is not before it";
        }
    }
    return "";
}

}  // namespace chromasweep::scaleout
