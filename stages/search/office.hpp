// The office the simulated robot searches (issue 8; ../shared/SEARCH_AND_SCENES.md):
// a seeded floor of three rooms with desks, shelves and chairs as boxes, over
// a hundred small distractor objects on their surfaces and on the floor (a
// share of them in colours near the targets'), and the study's six targets.
//
// Layout (x to the right, z forward, y up, metres): a 10 x 8 m floor with
// outer walls 2.5 m high; a wall at x = 5 with a 1.2 m door, and a wall at
// z = 4 across the right half with another door: three rooms. Desks
// (1.4 x 0.7 x 0.75 m) and shelves (0.9 x 0.35 x 1.8 m, four boards) stand
// against the walls facing into their room, chairs beside the desks; the
// middle of each room and the doors stay free. Objects stand on desk tops,
// shelf boards and the floor ("slots").
//
// Targets: blue cup, yellow cup, green cup (cylinders r 4 cm, 10 cm high),
// violet book (box 20 x 15 x 4 cm), red can and orange can (cylinders
// r 3.3 cm, 12 cm high), in the wheel colours b, y, g, v, r, o. Six target
// slots are drawn once per seed; configuration c puts target t in slot
// (t + c) mod 6, so over six configurations each target visits each slot
// once. Target pixels carry the target's colour-group label; everything else
// is label 0.
//
// Four start poses a configuration, in free space at least 2 m from every
// target slot. Thread-safety: pure functions.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "stages/render/scene.hpp"

namespace chromasweep::search {

inline constexpr int kTargets = 6;
inline constexpr int kStarts = 4;
inline constexpr double kRobotRadius = 0.25;  // m: how far from obstacles the robot's centre must stay

struct TargetInfo {
    const char* name;     // "blue cup", ...
    const char* code;     // its colour group: "b", ...
    std::uint8_t label;   // the group's label (1..12)
};
const std::array<TargetInfo, kTargets>& target_infos();

struct Pose {
    double x = 0, z = 0;
    double yaw_deg = 0;  // heading: 0 looks along +z, 90 along +x
};

// A 2-D grid over the floor: cell (i, k) covers x in [x0 + i c, x0 + (i+1) c),
// z likewise. blocked = walls and furniture footprints.
struct OccupancyMap {
    double cell = 0.1;
    double x0 = 0, z0 = 0;
    int nx = 0, nz = 0;
    std::vector<std::uint8_t> blocked;  // nz rows of nx

    bool inside(int i, int k) const { return i >= 0 && k >= 0 && i < nx && k < nz; }
    std::size_t index(int i, int k) const { return static_cast<std::size_t>(k) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i); }
    bool at(int i, int k) const { return !inside(i, k) || blocked[index(i, k)] != 0; }
    int col(double x) const;
    int row(double z) const;
    double x_of(int i) const { return x0 + (i + 0.5) * cell; }
    double z_of(int k) const { return z0 + (k + 0.5) * cell; }
    // Every cell within `radius` of a blocked one blocked too: where a robot
    // of that radius cannot put its centre.
    OccupancyMap inflated(double radius) const;
};

struct OfficeParams {
    std::uint64_t seed = 1;
    int configuration = 0;   // target placement: target t in slot (t + configuration) mod 6
    int distractors = 120;
    double near_share = 0.3; // share of distractors in colours near a target's
    double map_cell = 0.1;
    double robot_radius = kRobotRadius;  // for the start poses' clearance
};

struct Office {
    render::Scene scene;  // furniture, objects, targets, lights; the camera is the caller's
    double width = 10, depth = 8;
    std::array<std::size_t, kTargets> target_primitive{};  // index into scene.primitives
    std::array<render::Vec3, kTargets> target_centre{};
    std::array<Pose, kStarts> starts{};
    OccupancyMap map;           // walls and furniture
    OccupancyMap walls;         // walls alone (2.5 m high: they hide everything behind them)
    int distractors = 0;        // objects that are not targets
    int near_target_distractors = 0;
};

// Throws std::invalid_argument on a negative configuration or distractor
// count, or a near_share outside [0, 1].
Office make_office(const OfficeParams& p);

// The robot's camera (a ZED-like 110-degree camera 1.1 m up on the robot)
// at a pose, turned `pan_deg` from its heading and tilted `tilt_deg` up.
inline constexpr double kCameraHeight = 1.1;
render::Camera robot_camera(const Pose& pose, double pan_deg, double tilt_deg, int width, int height);

// Shortest paths on a map (8-connected, diagonal steps only where both side
// cells are free), by Dijkstra from one point: every cell's path length in
// metres (infinite where unreachable, or everywhere when the point is
// blocked) and its predecessor.
struct DistanceField {
    std::vector<double> dist;
    std::vector<std::int64_t> from;
};
DistanceField distance_field(const OccupancyMap& map, double x, double z);

// A path: its points (cell centres, from the start's cell to the goal's)
// and its length in metres.
struct Path {
    std::vector<std::array<double, 2>> points;  // (x, z)
    double length = 0;
};

// The path from the field's origin to (x, z); nullopt where unreachable.
std::optional<Path> path_to(const OccupancyMap& map, const DistanceField& field, double x, double z);

// The shortest path between two points; nullopt when either end is blocked
// or there is no way.
std::optional<Path> plan_path(const OccupancyMap& map, double x0, double z0, double x1, double z1);

}  // namespace chromasweep::search
