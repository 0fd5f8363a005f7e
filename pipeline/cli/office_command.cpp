#include "pipeline/cli/office_command.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/cli/scene_json.hpp"
#include "stages/render/renderer.hpp"
#include "stages/search/office.hpp"

namespace chromasweep::cli {
namespace {

// Free white, blocked black, too close for the robot's centre grey; targets
// as dots of their colour, start poses as numbered blue arrows. 4 px a cell.
cv::Mat draw_map(const search::Office& o) {
    constexpr int kScale = 4;
    const search::OccupancyMap& m = o.map;
    const search::OccupancyMap inflated = m.inflated(0.25);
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

}  // namespace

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
        if (!cv::imwrite(a.map, draw_map(o))) throw std::runtime_error("--map " + a.map + ": cannot write");
        out << "map -> " << a.map << '\n';
    }
    if (a.view >= 0) o.scene.camera = search::robot_camera(o.starts[static_cast<std::size_t>(a.view)], a.pan, a.tilt, a.width, a.height);
    if (!a.save_scene.empty()) {
        std::ofstream f(a.save_scene);
        f << scene_to_json(o.scene).dump(2) << '\n';
        if (!f.flush()) throw std::runtime_error("--save-scene " + a.save_scene + ": cannot write");
        out << "scene -> " << a.save_scene << '\n';
    }
    if (!a.out.empty()) {
        if (a.view < 0) throw std::runtime_error("--out needs --view START (0-3): where the robot looks from");
        const render::Rendered r = render::render_scene(o.scene, {});
        cv::Mat bgr;
        cv::cvtColor(r.image.rgb, bgr, cv::COLOR_RGB2BGR);
        if (!cv::imwrite(a.out, bgr)) throw std::runtime_error("--out " + a.out + ": cannot write");
        if (!a.labels.empty() && !cv::imwrite(a.labels, r.image.labels)) throw std::runtime_error("--labels " + a.labels + ": cannot write");
        out << "view from start " << a.view << " -> " << a.out << '\n';
    }
    return 0;
}

}  // namespace chromasweep::cli
