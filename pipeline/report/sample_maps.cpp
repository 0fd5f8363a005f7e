#include "pipeline/report/sample_maps.hpp"

#include <map>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "db/store.hpp"
#include "pipeline/report/common.hpp"
#include "stages/backproject.hpp"
#include "stages/convert.hpp"
#include "stages/colour/groups.hpp"
#include "stages/colour/space.hpp"
#include "stages/image.hpp"

namespace chromasweep::report {
namespace {

struct Job {
    std::string stage;
    nlohmann::json params;  // the key's parameters, as stored
    std::vector<std::string> inputs;
};

std::optional<Job> job(db::Database& d, const std::string& key) {
    db::Statement st(d, "SELECT stage, params, inputs FROM jobs WHERE key=?");
    st.bind(1, key);
    if (!st.step()) return std::nullopt;
    Job j{st.column_text(0), nlohmann::json::parse(st.column_text(1), nullptr, false), {}};
    const nlohmann::json in = nlohmann::json::parse(st.column_text(2), nullptr, false);
    if (in.is_array())
        for (const auto& k : in)
            if (k.is_string()) j.inputs.push_back(k.get<std::string>());
    return j;
}

// What a convert job converted: the image job behind it (past a normalise
// view), whether it was normalised and the black convention, from the
// jobs' parameters (a conversion is a view, never stored).
struct Source {
    std::string image_key;
    bool normalised = false;
    BlackConvention black = BlackConvention::Grey;
};

std::optional<Source> source_of_convert(db::Store& store, const std::string& convert_key) {
    db::Database& d = store.db();
    const auto c = job(d, convert_key);
    if (!c || c->stage != "convert" || c->inputs.empty() || !c->params.is_object()) return std::nullopt;
    Source s;
    const auto black = c->params.find("black");
    if (black != c->params.end() && *black == "zero") s.black = BlackConvention::Zero;
    std::string key = c->inputs[0];
    const auto n = job(d, key);
    if (!n) return std::nullopt;
    if (n->stage == "normalise") {
        if (n->inputs.empty() || !n->params.is_object()) return std::nullopt;
        const auto mode = n->params.find("mode");
        s.normalised = mode != n->params.end() && *mode == "pixelwise";
        key = n->inputs[0];
    }
    s.image_key = key;
    return s;
}

std::optional<LabelledImage> image_of(db::Store& store, const std::string& key) {
    try {
        const auto bytes = store.read_artifact(key);
        if (!bytes) return std::nullopt;
        return decode_labelled_image(*bytes);
    } catch (const std::exception&) {
        return std::nullopt;  // not an image (or unreadable): no sample from it
    }
}

}  // namespace

std::vector<SampleRow> sample_maps(db::Store& store, const std::string& node, double theta, const std::vector<ColourPick>& picks, SharedReads& reads) {
    db::Database& d = store.db();
    const std::vector<DetectionCell>& cells = reads.detection_cells();
    std::vector<SampleRow> out;
    struct Candidate {
        std::string key;
        int bins = 0;
        std::int64_t tp = -1;
    };
    std::map<std::tuple<std::string, std::string, bool>, Candidate> best_job;
    for (const ColourPick& pick : picks) best_job[{pick.colour, pick.best_space, pick.best_normalised}];
    // Each cell's best job is its bin count's; across bin counts: 64 first,
    // then the most pixels found, then the smallest key.
    for (const DetectionCell& cell : cells) {
        if (cell.node != node || cell.theta != theta || cell.best_tp < 0) continue;
        const auto it = best_job.find({cell.colour, cell.space, cell.normalised});
        if (it == best_job.end()) continue;
        Candidate c{cell.best_job, static_cast<int>(cell.bins), cell.best_tp};
        Candidate& b = it->second;
        const auto rank = [](const Candidate& x) { return std::make_tuple(x.bins == 64, x.tp); };
        if (b.tp < 0 || rank(c) > rank(b) || (rank(c) == rank(b) && c.key < b.key)) b = c;
    }
    for (const ColourPick& pick : picks) {
        const Candidate& chosen = best_job[{pick.colour, pick.best_space, pick.best_normalised}];
        if (chosen.tp < 0) continue;
        const std::string bp_key = chosen.key;
        const int bins = chosen.bins;
        const auto bp = job(d, bp_key);
        if (!bp || bp->inputs.size() < 2) continue;
        const auto image_source = source_of_convert(store, bp->inputs[0]);
        const auto tpl = job(d, bp->inputs[1]);
        if (!image_source || !tpl || tpl->inputs.empty()) continue;
        const auto tpl_source = source_of_convert(store, tpl->inputs[0]);
        if (!tpl_source) continue;
        const auto image = image_of(store, image_source->image_key), reference = image_of(store, tpl_source->image_key);
        if (!image || !reference) continue;
        const auto best = find_space(pick.best_space), worst = find_space(pick.worst_space);
        if (!best || !worst) continue;
        const ClassInfo* cls = classes_or_wheel(reference->classes).find(pick.colour);
        if (!cls) continue;
        const cv::Mat mask = reference->labels == cls->value;
        SampleRow row;
        static_cast<ColourPick&>(row) = pick;
        row.bins = bins;
        row.image = image->rgb;
        row.truth = image->labels == cls->value;
        row.best_map = backproject_map(image->rgb, reference->rgb, mask, *best, pick.best_normalised, image_source->black, bins);
        row.worst_map = backproject_map(image->rgb, reference->rgb, mask, *worst, pick.worst_normalised, image_source->black, bins);
        // Its node from the membership read in key order; its coordinates
        // among that node's (the membership has no index by key).
        row.image_name = image_source->image_key;
        if (const Members::Row* m = reads.members().find(image_source->image_key)) {
            const std::string& image_node = reads.members().nodes[static_cast<std::size_t>(m->node)];
            db::Statement name(d, "SELECT ej.coords FROM experiment_jobs ej JOIN experiments e ON e.id = ej.experiment_id "
                                  "WHERE e.name = ? AND ej.node = ? AND ej.job_key = ?");
            name.bind(1, reads.experiment()).bind(2, image_node).bind(3, image_source->image_key);
            if (name.step()) row.image_name = image_node + " " + name.column_text(0);
        }
        row.image_name += ", maps at " + std::to_string(bins) + " bins";
        out.push_back(std::move(row));
    }
    return out;
}

void write_sample_png(const std::string& path, const SampleRow& row) {
    constexpr int kHeight = 200;
    auto fit = [&](const cv::Mat& m) {
        cv::Mat rgb = m;
        if (m.channels() == 1) cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB);
        cv::Mat out;
        cv::resize(rgb, out, cv::Size(std::max(1, m.cols * kHeight / std::max(1, m.rows)), kHeight), 0, 0, cv::INTER_AREA);
        return out;
    };
    const std::string best = space_label(row.best_space, row.best_normalised), worst = space_label(row.worst_space, row.worst_normalised);
    std::vector<std::pair<cv::Mat, std::string>> tiles{
        {fit(row.image), "image"}, {fit(row.truth), "ground truth"}, {fit(row.best_map), "best: " + best}, {fit(row.worst_map), "worst: " + worst}};
    int width = 0;
    for (const auto& t : tiles) width += t.first.cols + 6;
    cv::Mat canvas(kHeight + 24, width, CV_8UC3, cv::Scalar(255, 255, 255));
    int x = 0;
    for (const auto& [tile, text] : tiles) {
        tile.copyTo(canvas(cv::Rect(x, 24, tile.cols, tile.rows)));
        cv::putText(canvas, text, cv::Point(x + 2, 17), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
        x += tile.cols + 6;
    }
    cv::Mat bgr;
    cv::cvtColor(canvas, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imwrite(path, bgr)) throw std::runtime_error(path + ": cannot write");
}

}  // namespace chromasweep::report
