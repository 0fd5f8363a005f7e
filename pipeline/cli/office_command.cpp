#include "pipeline/cli/office_command.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/cli/image_files.hpp"
#include "pipeline/cli/scene_json.hpp"
#include "stages/render/renderer.hpp"
#include "stages/search/office.hpp"
#include "stages/colour/space.hpp"
#include "stages/search/search.hpp"

namespace chromasweep::cli {
namespace {

// Free white, blocked black, too close for the robot's centre grey; targets
// as dots of their colour, start poses as numbered blue arrows. 4 px a cell.
cv::Mat draw_map(const search::Office& o) {
    constexpr int kScale = 4;
    const search::OccupancyMap& m = o.map;
    const search::OccupancyMap inflated = m.inflated(search::kRobotRadius);
    cv::Mat img(m.nz * kScale, m.nx * kScale, CV_8UC3);
    for (int k = 0; k < m.nz; ++k)
        for (int i = 0; i < m.nx; ++i) {
            const cv::Scalar c = m.at(i, k) ? cv::Scalar(0, 0, 0) : inflated.at(i, k) ? cv::Scalar(190, 190, 190) : cv::Scalar(255, 255, 255);
            // z grows up the picture, as on a floor plan seen from above.
            cv::rectangle(img, cv::Rect(i * kScale, (m.nz - 1 - k) * kScale, kScale, kScale), c, cv::FILLED);
        }
    auto px = [&](double x, double z) {
        return cv::Point(static_cast<int>((x - m.x0) / m.cell * kScale), static_cast<int>((m.nz - (z - m.z0) / m.cell) * kScale));
    };
    for (std::size_t t = 0; t < search::kTargets; ++t) {
        const auto& srgb = o.scene.primitives[o.target_primitive[t]].material.srgb;
        const auto& c = o.target_centre[t];
        cv::circle(img, px(c[0], c[2]), 7, cv::Scalar(srgb[2], srgb[1], srgb[0]), cv::FILLED);
        cv::circle(img, px(c[0], c[2]), 7, cv::Scalar(0, 0, 0), 1);
    }
    for (std::size_t s = 0; s < search::kStarts; ++s) {
        const auto& p = o.starts[s];
        const double yaw = p.yaw_deg * 3.14159265358979323846 / 180.0;
        cv::arrowedLine(img, px(p.x, p.z), px(p.x + 0.6 * std::sin(yaw), p.z + 0.6 * std::cos(yaw)), cv::Scalar(200, 60, 0), 2);
        cv::putText(img, std::to_string(s), px(p.x, p.z) + cv::Point(-14, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(200, 60, 0), 1);
    }
    return img;
}

// The trial over the floor plan: the final probability (summed over height)
// in red, saturating at its 95th percentile (a colour cue can hold most of
// the mass in a few cells; the rest must stay visible), the path in blue,
// each look an arrow from where it was taken.
cv::Mat draw_trial(const search::Office& o, const search::SearchResult& r, std::size_t target) {
    cv::Mat img = draw_map(o);
    const search::OccupancyMap& m = o.map;
    const double scale = img.cols / static_cast<double>(m.nx);
    auto px = [&](double x, double z) {
        return cv::Point(static_cast<int>((x - m.x0) / m.cell * scale), static_cast<int>((m.nz - (z - m.z0) / m.cell) * scale));
    };
    std::vector<double> sorted;
    for (double v : r.floor_probability)
        if (v > 0) sorted.push_back(v);
    std::sort(sorted.begin(), sorted.end());
    const double top = sorted.empty() ? 0 : sorted[sorted.size() * 95 / 100];
    const double voxel = o.width / r.grid_nx;
    cv::Mat heat = img.clone();
    for (int k = 0; k < r.grid_nz; ++k)
        for (int i = 0; i < r.grid_nx; ++i) {
            const double v = top <= 0 ? 0 : std::min(1.0, r.floor_probability[static_cast<std::size_t>(k) * static_cast<std::size_t>(r.grid_nx) + static_cast<std::size_t>(i)] / top);
            if (v < 0.02) continue;
            cv::rectangle(heat, cv::Rect(px(i * voxel, (k + 1) * voxel), px((i + 1) * voxel, k * voxel)),
                          cv::Scalar(255 * (1 - v), 255 * (1 - v), 255), cv::FILLED);
        }
    cv::addWeighted(heat, 0.6, img, 0.4, 0, img);
    for (std::size_t i = 1; i < r.path.size(); ++i)
        cv::line(img, px(r.path[i - 1][0], r.path[i - 1][1]), px(r.path[i][0], r.path[i][1]), cv::Scalar(200, 60, 0), 2);
    for (const auto& look : r.trace) {
        const double yaw = look.pose.yaw_deg * 3.14159265358979323846 / 180.0;
        cv::arrowedLine(img, px(look.pose.x, look.pose.z), px(look.pose.x + 0.5 * std::sin(yaw), look.pose.z + 0.5 * std::cos(yaw)),
                        cv::Scalar(0, 140, 0), 1, cv::LINE_AA, 0, 0.3);
    }
    const auto& t = o.target_centre[target];
    cv::circle(img, px(t[0], t[2]), 11, r.found ? cv::Scalar(0, 160, 0) : cv::Scalar(0, 0, 220), 2);
    return img;
}

}  // namespace

int run_search_trial(const SearchArgs& a, std::ostream& out) {
    if (!a.png.empty()) check_image_path(a.png, "--png");  // before the trial
    const search::Office o = search::make_office(a.trial.office);
    const search::SearchParams& p = a.trial.search;
    const search::SearchResult r = search::run_search(o, a.trial.start, p);
    out << std::fixed << std::setprecision(1) << search::target_infos()[static_cast<std::size_t>(p.target)].name << " from start " << a.trial.start
        << " in " << a.space << ": " << (r.found ? "found" : "not found") << " after " << r.time << " s, " << r.looks << " looks, "
        << r.path_length << " m\n";
    int in_view = 0;
    for (const auto& look : r.trace)
        if (look.target_pixels > 0) {
            if (in_view++ == 0)
                out << "  first in view at look " << (&look - r.trace.data()) + 1 << " (" << look.time << " s): " << look.target_pixels
                    << " target pixels in range, " << look.recognised_pixels << " recognised\n";
        }
    double cue = 0, on_target = 0;
    for (const auto& look : r.trace) cue += look.cue, on_target += look.cue_on_target;
    out << "  in view in " << in_view << " of " << r.looks << " looks; colour cue " << std::setprecision(0) << cue << " ZED pixels ("
        << std::setprecision(1) << (cue > 0 ? 100 * on_target / cue : 0.0) << " % on the target), " << r.biased_voxels << " voxels raised\n";
    if (!a.png.empty()) {
        write_image(a.png, draw_trial(o, r, static_cast<std::size_t>(p.target)), "--png");
        out << "trial -> " << a.png << '\n';
    }
    return 0;
}

int run_office(const OfficeArgs& a, std::ostream& out) {
    search::OfficeParams p;
    p.seed = a.seed;
    p.configuration = a.configuration;
    search::Office o = search::make_office(p);
    out << "office seed " << a.seed << ", configuration " << a.configuration << ": " << o.width << " x " << o.depth << " m, "
        << o.scene.primitives.size() << " primitives, " << o.distractors << " distractors (" << o.near_target_distractors
        << " near a target's colour)\n";
    out << std::fixed << std::setprecision(2);
    for (std::size_t t = 0; t < search::kTargets; ++t) {
        const auto& c = o.target_centre[t];
        out << "  " << std::left << std::setw(12) << search::target_infos()[t].name << " at (" << c[0] << ", " << c[1] << ", " << c[2] << ")\n";
    }
    for (std::size_t s = 0; s < search::kStarts; ++s)
        out << "  start " << s << " at (" << o.starts[s].x << ", " << o.starts[s].z << "), heading " << o.starts[s].yaw_deg << " deg\n";
    if (!a.map.empty()) {
        write_image(a.map, draw_map(o), "--map");
        out << "map -> " << a.map << '\n';
    }
    if (a.view >= 0) o.scene.camera = search::robot_camera(o.starts[static_cast<std::size_t>(a.view)], a.pan, a.tilt, a.width, a.height);
    if (!a.save_scene.empty()) {
        save_scene(o.scene, a.save_scene);
        out << "scene -> " << a.save_scene << '\n';
    }
    if (!a.out.empty()) {
        if (a.view < 0) throw std::runtime_error("--out needs --view START (0-3): where the robot looks from");
        const render::Rendered r = render::render_scene(o.scene, {});
        cv::Mat bgr;
        cv::cvtColor(r.image.rgb, bgr, cv::COLOR_RGB2BGR);
        write_image(a.out, bgr, "--out");
        if (!a.labels.empty()) write_image(a.labels, r.image.labels, "--labels");
        out << "view from start " << a.view << " -> " << a.out << '\n';
    }
    return 0;
}

}  // namespace chromasweep::cli
