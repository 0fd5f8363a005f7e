#include "pipeline/report/shared_reads.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <unordered_set>

#include "pipeline/report/common.hpp"

namespace chromasweep::report {

Members read_members_from(db::Statement& st, const std::function<std::string(std::string_view)>& unit) {
    Members m;
    std::map<std::string, int> node_index, unit_index;
    std::vector<std::string> node_names, node_stages;  // in first-met order
    std::string last_node;
    int node = -1;
    while (st.step()) {
        const std::string_view n = st.column_view(1);
        if (node < 0 || n != last_node) {
            last_node.assign(n);
            const auto [it, fresh] = node_index.try_emplace(last_node, static_cast<int>(node_names.size()));
            if (fresh) node_names.push_back(last_node), node_stages.push_back(st.column_text(2));
            node = it->second;
        }
        const std::string_view key = st.column_view(0);
        Members::Row r{m.keys_.size(), static_cast<std::uint32_t>(key.size()), node, -1};
        m.keys_.append(key);
        if (unit) {
            const auto [it, fresh] = unit_index.try_emplace(unit(st.column_view(3)), static_cast<int>(m.units.size()));
            if (fresh) m.units.push_back(it->first);
            r.unit = it->second;
        }
        m.rows.push_back(r);
    }
    // Nodes renumbered in name order.
    std::vector<int> renumber(node_names.size());
    for (const auto& [name, first_met] : node_index) {
        renumber[static_cast<std::size_t>(first_met)] = static_cast<int>(m.nodes.size());
        m.nodes.push_back(name), m.stages.push_back(node_stages[static_cast<std::size_t>(first_met)]);
    }
    for (Members::Row& r : m.rows) r.node = renumber[static_cast<std::size_t>(r.node)];
    std::sort(m.rows.begin(), m.rows.end(), [&m](const Members::Row& a, const Members::Row& b) {
        const std::string_view x = m.key(a), y = m.key(b);
        return x != y ? x < y : a.node < b.node;
    });
    return m;
}

const Members::Row* Members::find(std::string_view k) const {
    const auto it = std::lower_bound(rows.begin(), rows.end(), k, [this](const Row& r, std::string_view x) { return key(r) < x; });
    return it != rows.end() && key(*it) == k ? &*it : nullptr;
}

Members read_members(db::Database& d, const std::string& experiment, const MemberQuery& q) {
    db::Statement st(d, "SELECT ej.job_key, ej.node, ej.stage, ej.coords FROM experiment_jobs ej JOIN experiments e ON e.id = ej.experiment_id "
                        "WHERE e.name = ?1 AND (?2 = '' OR ej.node = ?2) AND (?3 = '' OR ej.stage = ?3)");
    st.bind(1, experiment).bind(2, q.node).bind(3, q.stage);
    return read_members_from(st, q.unit);
}

Members read_members(db::Database& d, std::int64_t experiment_id, const MemberQuery& q) {
    db::Statement st(d, "SELECT job_key, node, stage, coords FROM experiment_jobs WHERE experiment_id = ?1 AND (?2 = '' OR node = ?2) "
                        "AND (?3 = '' OR stage = ?3)");
    st.bind(1, experiment_id).bind(2, q.node).bind(3, q.stage);
    return read_members_from(st, q.unit);
}

std::int64_t count_of(const db::Statement& st, int column, std::string_view table, std::string_view name) {
    const db::ColumnType type = st.column_type(column);
    if (type == db::ColumnType::Integer) {
        const std::int64_t n = st.column_int(column);
        if (n >= 0) return n;
    }
    const std::string what = type == db::ColumnType::Null      ? std::string("NULL")
                             : type == db::ColumnType::Integer ? std::to_string(st.column_int(column))
                                                               : "'" + st.column_text(column) + "'";
    throw std::runtime_error(std::string(table) + ": job " + st.column_text(0) + " has " + std::string(name) + " = " + what +
                             ", not a count (an integer >= 0): the row is damaged; `chromasweep gc` and a rerun of its experiment rebuild it");
}

std::vector<NodeJobs> read_node_jobs(db::Database& d, const Members& m) {
    std::vector<NodeJobs> out(m.nodes.size());
    std::vector<std::unordered_set<std::string>> params(m.nodes.size());
    for (std::size_t n = 0; n < out.size(); ++n) out[n].node = m.nodes[n], out[n].stage = m.stages[n];
    std::vector<bool> found(m.rows.size(), false);
    merge_rows(d, m, "SELECT key, status, seconds, params FROM jobs", "key", [&](const db::Statement& st, const Members::Row& r) {
        NodeJobs& j = out[static_cast<std::size_t>(r.node)];
        found[static_cast<std::size_t>(&r - m.rows.data())] = true;
        const std::string_view status = st.column_view(1);
        ++j.jobs;
        if (status == "done") ++j.done;
        else if (status == "failed") ++j.failed;
        else ++j.other;
        if (!st.is_null(2)) j.seconds += st.column_double(2);
        params[static_cast<std::size_t>(r.node)].emplace(st.column_view(3));
    });
    for (std::size_t i = 0; i < m.rows.size(); ++i) {
        NodeJobs& j = out[static_cast<std::size_t>(m.rows[i].node)];
        if (j.first_key.empty()) j.first_key = m.key(m.rows[i]);  // the rows are in key order
        if (!found[i]) ++j.jobs, ++j.other;                   // no job row: pending
    }
    for (std::size_t n = 0; n < out.size(); ++n) {
        out[n].params.assign(params[n].begin(), params[n].end());
        std::sort(out[n].params.begin(), out[n].params.end());
    }
    return out;
}

std::vector<DetectionCell> read_detection_cells(db::Database& d, const Members& m) {
    if (!has_table_or_view(d, "backproject_counts")) return {};
    using Config = std::tuple<int, double, std::string, bool, std::int64_t>;  // node, theta, space, normalised, bins
    std::map<Config, std::vector<DetectionCell>> configs;                    // each one's colours in the order met
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::string space;
    // A job's rows (one a colour) come together and share its configuration:
    // it is looked up when the member or the configuration changes.
    const Members::Row* last = nullptr;
    std::vector<DetectionCell>* colours_of_last = nullptr;
    double last_theta = 0;
    bool last_normalised = false;
    std::int64_t last_bins = 0;
    // backproject_counts is keyed by (job_key, label): ORDER BY job_key is its
    // scan, no sort (an older database, keyed by rowid, is sorted).
    merge_rows(d, m, "SELECT job_key, theta, space, normalised, bins, colour, tp, fp, fn, ap, positives FROM backproject_counts", "job_key",
               [&](const db::Statement& st, const Members::Row& r) {
        const double theta = st.column_double(1);
        const bool normalised = st.column_int(3) != 0;
        const std::int64_t bins = st.column_int(4);
        if (&r != last || theta != last_theta || st.column_view(2) != space || normalised != last_normalised || bins != last_bins) {
            space.assign(st.column_view(2));
            last = &r, last_theta = theta, last_normalised = normalised, last_bins = bins;
            colours_of_last = &configs[{r.node, theta, space, normalised, bins}];
        }
        std::vector<DetectionCell>& colours = *colours_of_last;
        const std::string_view colour = st.column_view(5);
        auto cell = std::find_if(colours.begin(), colours.end(), [&](const DetectionCell& c) { return c.colour == colour; });
        if (cell == colours.end()) {
            colours.push_back({m.nodes[static_cast<std::size_t>(r.node)], theta, space, normalised, bins, std::string(colour), 0, 0, 0, 0, {}, {}, {}, {}, {}, {},
                               -1, {}});
            cell = colours.end() - 1;
        }
        const std::int64_t tp = count_of(st, 6, "backproject_counts", "tp"), fp = count_of(st, 7, "backproject_counts", "fp"),
                           fn = count_of(st, 8, "backproject_counts", "fn");
        ++cell->images, cell->tp += tp, cell->fp += fp, cell->fn += fn;
        if (!st.is_null(9)) cell->ap.add(st.column_double(9));
        // As the SQL would: an integer sum, then a division in double.
        cell->recall.add(tp + fn > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fn) : nan);
        const double precision = tp + fp > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fp) : nan;
        cell->precision.add(precision), cell->precision0.add(precision == precision ? precision : 0.0);
        const double f = 2 * tp + fp + fn > 0 ? 2.0 * static_cast<double>(tp) / static_cast<double>(2 * tp + fp + fn) : nan;
        cell->f.add(f), cell->f0.add(f == f ? f : 0.0);
        // Jobs come in key order: the first with the most is the smallest key.
        if (count_of(st, 10, "backproject_counts", "positives") > 0 && tp > cell->best_tp) cell->best_tp = tp, cell->best_job.assign(st.column_view(0));
    });
    // In key order: node names are numbered in name order.
    std::vector<DetectionCell> out;
    for (auto& [config, cells] : configs) {
        std::sort(cells.begin(), cells.end(), [](const DetectionCell& a, const DetectionCell& b) { return a.colour < b.colour; });
        for (DetectionCell& c : cells) out.push_back(std::move(c));
    }
    return out;
}

const Members& SharedReads::members() {
    if (!members_) members_ = read_members(d_, experiment_);
    return *members_;
}

const std::vector<DetectionCell>& SharedReads::detection_cells() {
    if (!cells_) cells_ = read_detection_cells(d_, members());
    return *cells_;
}

const std::vector<NodeJobs>& SharedReads::node_jobs() {
    if (!node_jobs_) node_jobs_ = read_node_jobs(d_, members());
    return *node_jobs_;
}

}  // namespace chromasweep::report
