#include "stages/search/search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "stages/backproject.hpp"
#include "stages/detail/bytes.hpp"
#include "stages/render/geometry.hpp"
#include "stages/render/renderer.hpp"

namespace chromasweep::search {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGridHeight = 2.0;   // the probability grid covers heights 0 to 2 m
constexpr int kZedWidth = 1280, kZedHeight = 1024;  // the study's camera: the colour cue's unit pixel

using render::add;
using render::dot;
using render::mul;
using render::sub;
using render::Vec3;
// The renderer's pinhole, to follow its rays.
using Frame = render::Pinhole;

struct Grid {
    double v;
    int nx, ny, nz;
    std::size_t index(int i, int j, int k) const {
        return (static_cast<std::size_t>(k) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i)) * static_cast<std::size_t>(ny) +
               static_cast<std::size_t>(j);
    }
    std::size_t size() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz); }
    Vec3 centre(int i, int j, int k) const { return {(i + 0.5) * v, (j + 0.5) * v, (k + 0.5) * v}; }
    // Calls f(voxel index) for every voxel the ray o + t d (d a unit
    // vector) passes through for t in [t0, t1), in order (Amanatides & Woo's
    // traversal: exact, each voxel once).
    template <class F>
    void walk(Vec3 o, Vec3 d, double t0, double t1, F&& f) const {
        if (!(t1 > t0)) return;
        const Vec3 s = add(o, mul(d, t0));
        int cell[3] = {static_cast<int>(std::floor(s[0] / v)), static_cast<int>(std::floor(s[1] / v)), static_cast<int>(std::floor(s[2] / v))};
        const int n[3] = {nx, ny, nz};
        int step[3];
        double next[3], delta[3];
        for (int a = 0; a < 3; ++a) {
            step[a] = d[a] > 0 ? 1 : -1;
            delta[a] = d[a] != 0 ? v / std::abs(d[a]) : std::numeric_limits<double>::infinity();
            const double boundary = (cell[a] + (d[a] > 0 ? 1 : 0)) * v;
            next[a] = d[a] != 0 ? t0 + (boundary - s[a]) / d[a] : std::numeric_limits<double>::infinity();
        }
        for (double t = t0; t < t1;) {
            if (cell[0] >= 0 && cell[1] >= 0 && cell[2] >= 0 && cell[0] < n[0] && cell[1] < n[1] && cell[2] < n[2]) f(index(cell[0], cell[1], cell[2]));
            const int a = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
            t = next[a];
            next[a] += delta[a];
            cell[a] += step[a];
        }
    }
    // The voxel holding a point, or -1 outside the grid.
    std::int64_t at(Vec3 p) const {
        const int i = static_cast<int>(std::floor(p[0] / v)), j = static_cast<int>(std::floor(p[1] / v)), k = static_cast<int>(std::floor(p[2] / v));
        if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) return -1;
        return static_cast<std::int64_t>(index(i, j, k));
    }
};

// True when no wall cell lies on the floor segment from a to b.
bool clear_of_walls(const OccupancyMap& walls, double ax, double az, double bx, double bz) {
    const double len = std::hypot(bx - ax, bz - az);
    const int steps = std::max(1, static_cast<int>(std::ceil(len / (walls.cell * 0.5))));
    for (int s = 1; s < steps; ++s) {
        const double t = static_cast<double>(s) / steps;
        if (walls.at(walls.col(ax + t * (bx - ax)), walls.row(az + t * (bz - az)))) return false;
    }
    return true;
}

// Degrees to turn from one yaw to another, the short way round.
double turn_between(double from, double to) {
    const double t = std::fmod(std::abs(to - from), 360.0);
    return std::min(t, 360.0 - t);
}

struct Action {
    std::size_t position;
    double yaw, tilt;
    std::vector<std::uint32_t> voxels;  // in the frustum, in range, not behind a wall
};

// A close-up of the target alone under a neutral light: its pixels are the template.
LabelledImage target_reference(const Office& office, int target) {
    render::Scene s;
    render::Primitive q = office.scene.primitives[office.target_primitive[static_cast<std::size_t>(target)]];
    q.position = {0, q.size[1], 0};
    s.primitives.push_back(q);
    render::Light l;
    l.kind = render::LightKind::Point;
    l.vector = {0.3, 1.5, -0.8};
    l.intensity = 2.0;
    s.lights.push_back(l);
    s.ambient = office.scene.ambient;
    s.camera.position = {0, 0.25, -0.35};
    s.camera.look_at = {0, q.size[1], 0};
    s.camera.hfov_deg = 40;
    s.camera.width = s.camera.height = 96;
    return render::render_scene(s, {}).image;
}

}  // namespace

SearchResult run_search(const Office& office, int start, const SearchParams& p) {
    if (p.target < 0 || p.target >= kTargets) throw std::invalid_argument("search: target must be 0.." + std::to_string(kTargets - 1));
    if (start < 0 || start >= kStarts) throw std::invalid_argument("search: start must be 0.." + std::to_string(kStarts - 1));
    if (!(p.voxel > 0) || !(p.lattice > 0) || !(p.speed > 0) || !(p.look_time > 0) || !(p.range_max > p.range_min) || p.min_pixels < 1 ||
        !(p.detect_probability >= 0 && p.detect_probability < 1) || p.width < 8 || p.height < 8 ||
        !(p.recognise_share > 0 && p.recognise_share <= 1) || !(p.bias >= 0) || !(p.cue_range >= p.range_max))
        throw std::invalid_argument("search: voxel, lattice, speed, look_time > 0; range_max > range_min; min_pixels >= 1; "
                                    "detect_probability in [0, 1); recognise_share in (0, 1]; bias >= 0; cue_range >= range_max; width, height >= 8");
    const TargetInfo& info = target_infos()[static_cast<std::size_t>(p.target)];
    const Grid grid{p.voxel, static_cast<int>(std::ceil(office.width / p.voxel)), static_cast<int>(std::ceil(kGridHeight / p.voxel)),
                    static_cast<int>(std::ceil(office.depth / p.voxel))};

    // Uniform prior over the voxels outside walls.
    std::vector<double> prob(grid.size(), 0.0);
    for (int k = 0; k < grid.nz; ++k)
        for (int i = 0; i < grid.nx; ++i) {
            const Vec3 c = grid.centre(i, 0, k);
            if (office.walls.at(office.walls.col(c[0]), office.walls.row(c[2]))) continue;
            for (int j = 0; j < grid.ny; ++j) prob[grid.index(i, j, k)] = 1.0;
        }
    auto normalise = [&] {
        double total = 0;
        for (double v : prob) total += v;
        if (total > 0)
            for (double& v : prob) v /= total;
    };
    normalise();

    // Candidate positions and actions, with their voxels.
    const OccupancyMap free = office.map.inflated(kRobotRadius);
    std::vector<std::array<double, 2>> positions{{office.starts[static_cast<std::size_t>(start)].x, office.starts[static_cast<std::size_t>(start)].z}};
    for (double z = p.lattice / 2; z < office.depth; z += p.lattice)
        for (double x = p.lattice / 2; x < office.width; x += p.lattice)
            if (!free.at(free.col(x), free.row(z))) positions.push_back({x, z});
    std::vector<Action> actions;
    const int reach = static_cast<int>(std::ceil(p.range_max / p.voxel));
    std::vector<std::uint8_t> column_clear;  // a position's columns within reach: not behind a wall
    for (std::size_t pos = 0; pos < positions.size(); ++pos) {
        const double px = positions[pos][0], pz = positions[pos][1];
        const int ci = static_cast<int>(px / p.voxel), ck = static_cast<int>(pz / p.voxel);
        const int i0 = std::max(0, ci - reach), i1 = std::min(grid.nx - 1, ci + reach), k0 = std::max(0, ck - reach),
                  k1 = std::min(grid.nz - 1, ck + reach);
        const int span = i1 - i0 + 1;
        column_clear.assign(static_cast<std::size_t>(span) * static_cast<std::size_t>(k1 - k0 + 1), 0);
        for (int k = k0; k <= k1; ++k)
            for (int i = i0; i <= i1; ++i) {
                const Vec3 c = grid.centre(i, 0, k);
                column_clear[static_cast<std::size_t>(k - k0) * static_cast<std::size_t>(span) + static_cast<std::size_t>(i - i0)] =
                    clear_of_walls(office.walls, px, pz, c[0], c[2]);
            }
        for (int yaw = 0; yaw < 360; yaw += 30)
            for (double tilt : {-20.0, 0.0, 20.0}) {
                Action a{pos, static_cast<double>(yaw), tilt, {}};
                const Frame frame(robot_camera({px, pz, 0.0}, a.yaw, tilt, p.width, p.height));
                for (int k = k0; k <= k1; ++k)
                    for (int i = i0; i <= i1; ++i) {
                        if (!column_clear[static_cast<std::size_t>(k - k0) * static_cast<std::size_t>(span) + static_cast<std::size_t>(i - i0)]) continue;
                        for (int j = 0; j < grid.ny; ++j) {
                            const Vec3 c = grid.centre(i, j, k);
                            const double r = std::sqrt(dot(sub(c, frame.origin), sub(c, frame.origin)));
                            if (r >= p.range_min && r <= p.range_max && frame.sees(c)) a.voxels.push_back(static_cast<std::uint32_t>(grid.index(i, j, k)));
                        }
                    }
                actions.push_back(std::move(a));
            }
    }

    const LabelledImage reference = target_reference(office, p.target);
    cv::Mat reference_mask = reference.labels == info.label;

    const render::Renderer renderer(office.scene, render::BuildQuality::Medium);
    // The Bayes update follows every stride-th pixel ray in each direction:
    // rays at most half a voxel apart at range_max (every voxel a look sees
    // is crossed by several), measured at the image centre where pixels
    // subtend the most.
    const double pixel_angle = 2 * std::tan(robot_camera({0, 0, 0}, 0, 0, p.width, p.height).hfov_deg * kPi / 360.0) / p.width;
    const int stride = std::max(1, static_cast<int>(std::floor(0.5 * p.voxel / (p.range_max * pixel_angle))));
    SearchResult out;
    double x = positions[0][0], z = positions[0][1], yaw = office.starts[static_cast<std::size_t>(start)].yaw_deg;
    out.path.push_back({x, z});
    std::vector<std::uint32_t> stamp(grid.size(), 0);
    std::vector<double> cover(grid.size(), 0.0), best_cover(grid.size(), 0.0);  // a voxel's colour cue: this look, best so far
    std::vector<std::uint32_t> touched;
    // An action is taken once: what it would see again is what it saw, plus
    // what furniture hid from it, which looking again will not show.
    std::vector<std::uint8_t> taken(actions.size(), 0);
    std::uint32_t look_id = 0;
    while (out.time < p.time_cap) {
        // Greedy choice: P(view) / cost over the reachable actions.
        const DistanceField field = distance_field(free, x, z);
        std::size_t best = actions.size();
        double best_score = -1, best_travel = 0, best_p = 0;
        for (std::size_t a = 0; a < actions.size(); ++a) {
            if (taken[a]) continue;
            const auto& pos = positions[actions[a].position];
            const double travel = field.dist[free.index(free.col(pos[0]), free.row(pos[1]))];
            if (!std::isfinite(travel)) continue;
            double pv = 0;
            for (std::uint32_t v : actions[a].voxels) pv += prob[v];
            const double cost = travel / p.speed + turn_between(yaw, actions[a].yaw) * p.pan_rate + p.look_time;
            if (pv / cost > best_score) best_score = pv / cost, best = a, best_travel = travel, best_p = pv;
        }
        if (best == actions.size()) break;  // nowhere left to go
        const Action& act = actions[best];
        taken[best] = 1;
        const auto& goal = positions[act.position];
        // Move along the path, turn, look.
        if (best_travel > 0) {
            const std::vector<std::array<double, 2>> leg = path_to(free, field, goal[0], goal[1])->points;
            out.path.insert(out.path.end(), leg.begin() + 1, leg.end());
        }
        out.time += best_travel / p.speed + turn_between(yaw, act.yaw) * p.pan_rate + p.look_time;
        out.path_length += best_travel;
        x = goal[0], z = goal[1], yaw = act.yaw;

        const render::Camera camera = robot_camera({x, z, 0.0}, yaw, act.tilt, p.width, p.height);
        render::RenderOptions ro;
        ro.depth = true;
        const render::Rendered r = renderer.render(camera, ro);
        cv::Mat bp;
        if (p.space) bp = backproject_map(r.image.rgb, reference.rgb, reference_mask, *p.space, p.normalised, BlackConvention::Grey, p.bins);
        Look look{{x, z, yaw}, act.tilt, out.time, best_p, 0, 0};
        const auto threshold = static_cast<int>(std::ceil(p.theta * 255.0 - 1e-9));
        for (int py = 0; py < p.height; ++py)
            for (int px = 0; px < p.width; ++px) {
                const float d = r.depth.at<float>(py, px);
                if (r.image.labels.at<std::uint8_t>(py, px) != info.label || d < p.range_min || d > p.range_max) continue;
                ++look.target_pixels;
                if (!p.space || bp.at<std::uint8_t>(py, px) >= threshold) ++look.recognised_pixels;
            }
        ++out.looks;
        out.trace.push_back(look);
        if (look.target_pixels >= p.min_pixels && (!p.recognise_in_space || look.recognised_pixels >= p.recognise_share * look.target_pixels)) {
            out.found = true;
            break;
        }
        // Bayes on the voxels the look saw, then the colour cue.
        const Frame frame(camera);
        ++look_id;
        for (int py = stride / 2; py < p.height; py += stride)
            for (int px = stride / 2; px < p.width; px += stride) {
                const float d = r.depth.at<float>(py, px);
                const double until = std::min(d > 0 ? static_cast<double>(d) : p.range_max, p.range_max);
                grid.walk(frame.origin, frame.pixel_ray(px, py), p.range_min, until, [&](std::size_t v) {
                    if (stamp[v] == look_id) return;
                    stamp[v] = look_id;
                    prob[v] *= 1.0 - p.detect_probability;
                });
            }
        normalise();
        if (p.space) {
            // The colour cue: surfaces seen beyond range_max (too far to
            // recognise; nearer ones the look has examined) raise their
            // voxel by bias x backprojection for every pixel on them, as the
            // authors' p <- p + 0.005 bp, a pixel counted as the number of
            // ZED pixels (1280 x 1024 over the same field) it spans, so the
            // weight of a sighting does not depend on our resolution. A
            // voxel keeps its best sighting: seeing it again adds nothing
            // new, looking at it from within range lowers it.
            const double zed_pixels = static_cast<double>(kZedWidth) * kZedHeight / (static_cast<double>(p.width) * p.height);
            for (int py = 0; py < p.height; ++py)
                for (int px = 0; px < p.width; ++px) {
                    const float d = r.depth.at<float>(py, px);
                    if (d <= p.range_max || d > p.cue_range) continue;
                    const std::uint8_t b = bp.at<std::uint8_t>(py, px);
                    if (b == 0) continue;
                    const std::int64_t v = grid.at(add(frame.origin, mul(frame.pixel_ray(px, py), static_cast<double>(d) - 1e-3)));
                    if (v < 0) continue;
                    const double w = b / 255.0 * zed_pixels;
                    look.cue += w;
                    if (r.image.labels.at<std::uint8_t>(py, px) == info.label) look.cue_on_target += w;
                    if (cover[static_cast<std::size_t>(v)] == 0) touched.push_back(static_cast<std::uint32_t>(v));
                    cover[static_cast<std::size_t>(v)] += w;
                }
            for (std::uint32_t v : touched) {
                const double c = cover[v];
                cover[v] = 0;
                if (c <= best_cover[v]) continue;
                if (best_cover[v] == 0) ++out.biased_voxels;
                prob[v] += p.bias * (c - best_cover[v]);
                best_cover[v] = c;
            }
            touched.clear();
            normalise();
            out.trace.back() = look;
        }
    }
    out.grid_nx = grid.nx;
    out.grid_nz = grid.nz;
    out.floor_probability.assign(static_cast<std::size_t>(grid.nx) * static_cast<std::size_t>(grid.nz), 0.0);
    for (int k = 0; k < grid.nz; ++k)
        for (int i = 0; i < grid.nx; ++i)
            for (int j = 0; j < grid.ny; ++j)
                out.floor_probability[static_cast<std::size_t>(k) * static_cast<std::size_t>(grid.nx) + static_cast<std::size_t>(i)] += prob[grid.index(i, j, k)];
    return out;
}

TrialRecord run_trial(const TrialParams& p) {
    const Office office = make_office(p.office);
    return record_of(run_search(office, p.start, p.search), p.search.target, p.office.configuration, p.start, p.search);
}

TrialRecord record_of(const SearchResult& r, int target, int configuration, int start, const SearchParams& p) {
    TrialRecord t;
    t.target = target;
    t.configuration = configuration;
    t.start = start;
    t.space = p.space;
    t.normalised = p.normalised && p.space.has_value();
    t.found = r.found;
    t.time = r.time;
    t.path_length = r.path_length;
    t.looks = r.looks;
    for (std::size_t i = 0; i < r.trace.size(); ++i)
        if (r.trace[i].target_pixels > 0) {
            t.first_in_view = static_cast<int>(i) + 1;
            break;
        }
    for (const Look& l : r.trace) t.cue += l.cue, t.cue_on_target += l.cue_on_target;
    return t;
}

namespace {
constexpr const char* kWhat = "search trial";
constexpr std::uint32_t kMagic = 0x54525343;  // "CSRT"
constexpr std::uint32_t kFormat = 2;
}  // namespace

std::vector<std::uint8_t> encode_trial(const TrialRecord& t) {
    std::vector<std::uint8_t> out;
    detail::put_header(out, kMagic, kFormat);
    for (int v : {t.target, t.configuration, t.start, t.space ? static_cast<int>(*t.space) : -1, int{t.normalised}, int{t.found}, t.looks,
                  t.first_in_view})
        detail::put_raw(out, static_cast<std::int32_t>(v));
    detail::put_raw(out, t.time);
    detail::put_raw(out, t.path_length);
    detail::put_raw(out, t.cue);
    detail::put_raw(out, t.cue_on_target);
    return out;
}

TrialRecord decode_trial(std::span<const std::uint8_t> b) {
    std::size_t at = 0;
    detail::expect_header(b, at, kWhat, kMagic, kFormat);
    TrialRecord t;
    t.target = detail::get_raw<std::int32_t>(b, at, kWhat);
    t.configuration = detail::get_raw<std::int32_t>(b, at, kWhat);
    t.start = detail::get_raw<std::int32_t>(b, at, kWhat);
    const auto space = detail::get_raw<std::int32_t>(b, at, kWhat);
    if (space >= static_cast<std::int32_t>(kSpaceCount) || space < -1) throw std::runtime_error("search trial: unknown space");
    if (space >= 0) t.space = static_cast<Space>(space);
    t.normalised = detail::get_raw<std::int32_t>(b, at, kWhat) != 0;
    t.found = detail::get_raw<std::int32_t>(b, at, kWhat) != 0;
    t.looks = detail::get_raw<std::int32_t>(b, at, kWhat);
    t.first_in_view = detail::get_raw<std::int32_t>(b, at, kWhat);
    t.time = detail::get_raw<double>(b, at, kWhat);
    t.path_length = detail::get_raw<double>(b, at, kWhat);
    t.cue = detail::get_raw<double>(b, at, kWhat);
    t.cue_on_target = detail::get_raw<double>(b, at, kWhat);
    if (t.target < 0 || t.target >= kTargets || at != b.size()) throw std::runtime_error("search trial: malformed record");
    return t;
}

}  // namespace chromasweep::search
