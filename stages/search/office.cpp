#include "stages/search/office.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>

#include "stages/colour/groups.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/random.hpp"

namespace chromasweep::search {
namespace {

using render::Primitive;
using render::Shape;
using render::Vec3;

constexpr double kWidth = 10.0, kDepth = 8.0, kWallHeight = 2.5, kWall = 0.1;

// An axis-aligned rectangle on the floor.
struct Rect {
    double x0, z0, x1, z1;
    bool overlaps(const Rect& o, double margin) const {
        return x0 - margin < o.x1 && o.x0 < x1 + margin && z0 - margin < o.z1 && o.z0 < z1 + margin;
    }
    bool contains(double x, double z) const { return x >= x0 && x <= x1 && z >= z0 && z <= z1; }
};

struct Room {
    Rect inner;
};

// A flat place objects can stand on.
struct Surface {
    Rect area;
    double height;
};

// A spot of a surface: the objects on it keep clear of each other.
struct Spot {
    double x, z, y, radius;
};

Primitive box(Vec3 centre, Vec3 half, std::array<std::uint8_t, 3> srgb, double specular = 0.0) {
    Primitive p;
    p.shape = Shape::Box;
    p.position = centre;
    p.size = half;
    p.material.srgb = srgb;
    p.material.specular = specular;
    return p;
}

std::array<std::uint8_t, 3> group_colour(const char* code) {
    const ColourGroup* g = group_of(code);
    if (!g) throw std::logic_error(std::string("unknown group code ") + code);
    return g->srgb;
}

double delta_e(const std::array<std::uint8_t, 3>& a, const std::array<std::uint8_t, 3>& b) {
    const Channels la = convert_reference(Space::Lab, a[0], a[1], a[2]), lb = convert_reference(Space::Lab, b[0], b[1], b[2]);
    return std::sqrt((la[0] - lb[0]) * (la[0] - lb[0]) + (la[1] - lb[1]) * (la[1] - lb[1]) + (la[2] - lb[2]) * (la[2] - lb[2]));
}

std::uint8_t clamp8(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// The outer walls, the wall at x = 5 with its two doors and the wall at
// z = 4 across the right half with one; returns the doors' floor rectangles.
std::vector<Rect> build_walls(render::Scene& s, std::vector<Rect>& footprints) {
    const std::array<std::uint8_t, 3> wall{196, 192, 184};
    auto wall_x = [&](double x, double z0, double z1) {  // along z at x
        s.primitives.push_back(box({x, kWallHeight / 2, (z0 + z1) / 2}, {kWall / 2, kWallHeight / 2, (z1 - z0) / 2}, wall));
        footprints.push_back({x - kWall / 2, z0, x + kWall / 2, z1});
    };
    auto wall_z = [&](double z, double x0, double x1) {  // along x at z
        s.primitives.push_back(box({(x0 + x1) / 2, kWallHeight / 2, z}, {(x1 - x0) / 2, kWallHeight / 2, kWall / 2}, wall));
        footprints.push_back({x0, z - kWall / 2, x1, z + kWall / 2});
    };
    wall_z(0.0, -kWall, kWidth + kWall);
    wall_z(kDepth, -kWall, kWidth + kWall);
    wall_x(0.0, 0.0, kDepth);
    wall_x(kWidth, 0.0, kDepth);
    wall_x(5.0, 0.0, 1.4);
    wall_x(5.0, 2.6, 5.4);
    wall_x(5.0, 6.6, kDepth);
    wall_z(4.0, 5.0, 7.0);
    wall_z(4.0, 8.2, kWidth);
    return {{4.4, 1.4, 5.6, 2.6}, {4.4, 5.4, 5.6, 6.6}, {7.0, 3.4, 8.2, 4.6}};
}

}  // namespace

const std::array<TargetInfo, kTargets>& target_infos() {
    static const std::array<TargetInfo, kTargets> t{{{"blue cup", "b", 2},
                                                     {"yellow cup", "y", 12},
                                                     {"green cup", "g", 3},
                                                     {"violet book", "v", 10},
                                                     {"red can", "r", 7},
                                                     {"orange can", "o", 5}}};
    return t;
}

int OccupancyMap::col(double x) const { return static_cast<int>(std::floor((x - x0) / cell)); }
int OccupancyMap::row(double z) const { return static_cast<int>(std::floor((z - z0) / cell)); }

OccupancyMap OccupancyMap::inflated(double radius) const {
    OccupancyMap out = *this;
    const int r = static_cast<int>(std::ceil(radius / cell));
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            if (!blocked[static_cast<std::size_t>(k) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i)]) continue;
            for (int dk = -r; dk <= r; ++dk)
                for (int di = -r; di <= r; ++di)
                    if ((di * di + dk * dk) * cell * cell <= radius * radius + 1e-12 && inside(i + di, k + dk))
                        out.blocked[index(i + di, k + dk)] = 1;
        }
    return out;
}

Office make_office(const OfficeParams& p) {
    if (p.configuration < 0) throw std::invalid_argument("office: configuration must be >= 0");
    if (p.distractors < 0) throw std::invalid_argument("office: distractors must be >= 0");
    if (!(p.near_share >= 0 && p.near_share <= 1)) throw std::invalid_argument("office: near_share must be in [0, 1]");
    if (!(p.map_cell > 0)) throw std::invalid_argument("office: map_cell must be > 0");
    detail::SplitMix64 rng{p.seed * 0x9e3779b97f4a7c15ull + 1};

    Office office;
    office.width = kWidth;
    office.depth = kDepth;
    render::Scene& s = office.scene;
    s.ambient = 0.3;
    s.background = {205, 205, 210};  // no ceiling: rays over the walls see a plain grey one
    {
        Primitive floor;
        floor.shape = Shape::Plane;
        floor.position = {kWidth / 2, 0.0, kDepth / 2};
        floor.size = {8.0, 0, 0};
        floor.material.srgb = {128, 118, 104};
        s.primitives.push_back(floor);
    }
    std::vector<Rect> footprints;  // walls and furniture, for the map
    const std::vector<Rect> doors = build_walls(s, footprints);
    const std::vector<Rect> wall_footprints = footprints;
    const std::array<Room, 3> rooms{{{{0.05, 0.05, 4.95, 7.95}}, {{5.05, 0.05, 9.95, 3.95}}, {{5.05, 4.05, 9.95, 7.95}}}};
    for (const Room& r : rooms) {
        render::Light l;
        l.kind = render::LightKind::Point;
        l.vector = {(r.inner.x0 + r.inner.x1) / 2, 2.4, (r.inner.z0 + r.inner.z1) / 2};
        l.intensity = 5.0;
        s.lights.push_back(l);
    }

    // Furniture against the walls, facing into its room, clear of the doors
    // and of each other. side: 0 z = z0, 1 z = z1, 2 x = x0, 3 x = x1.
    std::vector<Surface> surfaces;
    std::vector<Rect> furniture;
    auto place_against_wall = [&](const Room& room, double along, double deep, Rect& out, int& side) {
        for (int attempt = 0; attempt < 400; ++attempt) {
            side = rng.below(4);
            const bool along_x = side < 2;
            const double lo = along_x ? room.inner.x0 : room.inner.z0, hi = along_x ? room.inner.x1 : room.inner.z1;
            if (hi - lo < along + 0.2) continue;
            const double c = rng.uniform(lo + along / 2 + 0.1, hi - along / 2 - 0.1);
            Rect r{};
            if (side == 0) r = {c - along / 2, room.inner.z0, c + along / 2, room.inner.z0 + deep};
            if (side == 1) r = {c - along / 2, room.inner.z1 - deep, c + along / 2, room.inner.z1};
            if (side == 2) r = {room.inner.x0, c - along / 2, room.inner.x0 + deep, c + along / 2};
            if (side == 3) r = {room.inner.x1 - deep, c - along / 2, room.inner.x1, c + along / 2};
            bool ok = true;
            for (const Rect& d : doors) ok = ok && !r.overlaps(d, 0.7);
            for (const Rect& f : furniture) ok = ok && !r.overlaps(f, 0.5);
            if (ok) {
                out = r;
                return true;
            }
        }
        return false;
    };
    const std::array<std::uint8_t, 3> wood{150, 111, 74}, metal{92, 96, 104}, fabric{60, 62, 70};
    const int desks_per_room[3] = {3, 2, 2}, shelves_per_room[3] = {2, 1, 2};
    for (std::size_t ri = 0; ri < rooms.size(); ++ri) {
        const Room& room = rooms[ri];
        for (int d = 0; d < desks_per_room[ri]; ++d) {
            Rect r{};
            int side = 0;
            if (!place_against_wall(room, 1.4, 0.7, r, side)) continue;
            furniture.push_back(r);
            const double cx = (r.x0 + r.x1) / 2, cz = (r.z0 + r.z1) / 2;
            s.primitives.push_back(box({cx, 0.375, cz}, {(r.x1 - r.x0) / 2, 0.375, (r.z1 - r.z0) / 2}, wood, 0.1));
            surfaces.push_back({{r.x0 + 0.08, r.z0 + 0.08, r.x1 - 0.08, r.z1 - 0.08}, 0.75});
            // A chair in front of the desk, on the room's side.
            const double off = 0.35 + 0.225;
            double chx = cx, chz = cz;
            if (side == 0) chz = r.z1 + off - 0.225;
            if (side == 1) chz = r.z0 - off + 0.225;
            if (side == 2) chx = r.x1 + off - 0.225;
            if (side == 3) chx = r.x0 - off + 0.225;
            const Rect chair{chx - 0.225, chz - 0.225, chx + 0.225, chz + 0.225};
            bool ok = true;
            for (const Rect& f : furniture) ok = ok && (&f == &furniture.back() || !chair.overlaps(f, 0.2));
            for (const Rect& dr : doors) ok = ok && !chair.overlaps(dr, 0.5);
            if (ok) {
                furniture.push_back(chair);
                s.primitives.push_back(box({chx, 0.225, chz}, {0.225, 0.225, 0.225}, fabric));
                surfaces.push_back({{chx - 0.15, chz - 0.15, chx + 0.15, chz + 0.15}, 0.45});
            }
        }
        for (int h = 0; h < shelves_per_room[ri]; ++h) {
            Rect r{};
            int side = 0;
            if (!place_against_wall(room, 0.9, 0.35, r, side)) continue;
            furniture.push_back(r);
            const double cx = (r.x0 + r.x1) / 2, cz = (r.z0 + r.z1) / 2;
            const bool along_x = side < 2;
            const double hx = (r.x1 - r.x0) / 2, hz = (r.z1 - r.z0) / 2;
            // Two side panels and four boards, open at the front.
            for (int sgn : {-1, 1}) {
                if (along_x) s.primitives.push_back(box({cx + sgn * (hx - 0.01), 0.9, cz}, {0.01, 0.9, hz}, metal, 0.2));
                else s.primitives.push_back(box({cx, 0.9, cz + sgn * (hz - 0.01)}, {hx, 0.9, 0.01}, metal, 0.2));
            }
            for (double y : {0.40, 0.80, 1.20, 1.60}) {
                s.primitives.push_back(box({cx, y - 0.01, cz}, {hx, 0.01, hz}, metal, 0.2));
                surfaces.push_back({{r.x0 + 0.05, r.z0 + 0.05, r.x1 - 0.05, r.z1 - 0.05}, y});
            }
        }
    }
    footprints.insert(footprints.end(), furniture.begin(), furniture.end());

    // Six target slots on distinct surfaces (desk tops and shelf boards).
    std::vector<Spot> taken;
    auto free_spot = [&](const Surface& sf, double radius, Spot& out) {
        for (int attempt = 0; attempt < 60; ++attempt) {
            const double w = sf.area.x1 - sf.area.x0 - 2 * radius, d = sf.area.z1 - sf.area.z0 - 2 * radius;
            if (w <= 0 || d <= 0) return false;
            const Spot sp{sf.area.x0 + radius + rng.uniform() * w, sf.area.z0 + radius + rng.uniform() * d, sf.height, radius};
            bool ok = true;
            for (const Spot& t : taken)
                ok = ok && (std::abs(t.y - sp.y) > 0.05 || std::hypot(t.x - sp.x, t.z - sp.z) > t.radius + sp.radius + 0.03);
            if (ok) {
                out = sp;
                return true;
            }
        }
        return false;
    };
    std::vector<std::size_t> order(surfaces.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[static_cast<std::size_t>(rng.below(static_cast<int>(i)))]);
    std::vector<Spot> slots;
    for (std::size_t i : order) {
        if (slots.size() == kTargets) break;
        if (surfaces[i].height < 0.7) continue;  // not on chairs
        Spot sp{};
        if (free_spot(surfaces[i], 0.15, sp)) {  // room around the target for any of the six
            slots.push_back(sp);
            taken.push_back(sp);
        }
    }
    if (slots.size() < kTargets) throw std::runtime_error("office: no room for the six target slots (seed " + std::to_string(p.seed) + ")");
    for (int t = 0; t < kTargets; ++t) {
        const Spot& sp = slots[static_cast<std::size_t>((t + p.configuration) % kTargets)];
        const TargetInfo& info = target_infos()[static_cast<std::size_t>(t)];
        Primitive q;
        q.material.srgb = group_colour(info.code);
        q.material.specular = t < 3 ? 0.4 : 0.2;
        q.label = info.label;
        if (t < 3) {  // cups
            q.shape = Shape::Cylinder;
            q.size = {0.04, 0.05, 0};
            q.position = {sp.x, sp.y + 0.05, sp.z};
        } else if (t == 3) {  // book
            q.shape = Shape::Box;
            q.size = {0.10, 0.02, 0.075};
            q.position = {sp.x, sp.y + 0.02, sp.z};
            q.yaw_deg = rng.uniform(0, 180);
        } else {  // cans
            q.shape = Shape::Cylinder;
            q.size = {0.033, 0.06, 0};
            q.position = {sp.x, sp.y + 0.06, sp.z};
        }
        office.target_primitive[static_cast<std::size_t>(t)] = s.primitives.size();
        office.target_centre[static_cast<std::size_t>(t)] = q.position;
        s.primitives.push_back(q);
    }

    // Distractors: a share near a target's colour (within 30 CIELAB units of
    // it, at least 5 away), the rest other wheel colours and neutrals, on the
    // surfaces and a fifth on the floor.
    const std::array<std::array<std::uint8_t, 3>, 6> neutrals{{{230, 230, 226}, {40, 40, 42}, {120, 120, 124}, {160, 120, 80}, {90, 60, 40}, {200, 190, 160}}};
    std::vector<Rect> floor_objects;
    for (int n = 0; n < p.distractors; ++n) {
        Primitive q;
        const double kind = rng.uniform();
        std::array<std::uint8_t, 3> colour{};
        bool near = false;
        if (kind < p.near_share) {
            const auto base = group_colour(target_infos()[static_cast<std::size_t>(rng.below(kTargets))].code);
            for (int attempt = 0; attempt < 100; ++attempt) {
                for (int c = 0; c < 3; ++c) colour[static_cast<std::size_t>(c)] = clamp8(base[static_cast<std::size_t>(c)] + rng.uniform(-45, 45));
                const double de = delta_e(colour, base);
                if (de >= 5 && de <= 30) {
                    near = true;
                    break;
                }
            }
            if (!near) colour = neutrals[0];
        } else if (kind < p.near_share + (1 - p.near_share) / 2) {
            const auto base = kGroups[static_cast<std::size_t>(rng.below(kGroupCount))].srgb;
            for (int c = 0; c < 3; ++c) colour[static_cast<std::size_t>(c)] = clamp8(base[static_cast<std::size_t>(c)] + rng.uniform(-20, 20));
        } else {
            colour = neutrals[static_cast<std::size_t>(rng.below(static_cast<int>(neutrals.size())))];
        }
        q.material.srgb = colour;
        q.material.specular = rng.uniform() < 0.5 ? 0.0 : 0.3;
        const int shape = rng.below(3);
        const double size = rng.uniform(0.03, 0.08);
        Spot sp{};
        bool placed = false;
        if (rng.uniform() < 0.2) {  // on the floor, in a room, clear of furniture and doors
            for (int attempt = 0; attempt < 100 && !placed; ++attempt) {
                const Room& room = rooms[static_cast<std::size_t>(rng.below(3))];
                const double x = rng.uniform(room.inner.x0 + 0.3, room.inner.x1 - 0.3), z = rng.uniform(room.inner.z0 + 0.3, room.inner.z1 - 0.3);
                const Rect r{x - size, z - size, x + size, z + size};
                bool ok = true;
                for (const Rect& f : footprints) ok = ok && !r.overlaps(f, 0.3);
                for (const Rect& d : doors) ok = ok && !r.overlaps(d, 0.6);
                for (const Rect& f : floor_objects) ok = ok && !r.overlaps(f, 0.3);
                if (ok) {
                    sp = {x, z, 0.0, size};
                    floor_objects.push_back(r);
                    placed = true;
                }
            }
        } else {
            for (int attempt = 0; attempt < 20 && !placed; ++attempt)
                placed = free_spot(surfaces[static_cast<std::size_t>(rng.below(static_cast<int>(surfaces.size())))], size + 0.01, sp);
            if (placed) taken.push_back(sp);
        }
        if (!placed) continue;
        if (shape == 0) {
            q.shape = Shape::Sphere;
            q.size = {size, 0, 0};
            q.position = {sp.x, sp.y + size, sp.z};
        } else if (shape == 1) {
            q.shape = Shape::Cylinder;
            const double h = rng.uniform(0.04, 0.12);
            q.size = {size, h, 0};
            q.position = {sp.x, sp.y + h, sp.z};
        } else {
            q.shape = Shape::Box;
            const double h = rng.uniform(0.03, 0.10);
            q.size = {size * 0.7, h, size * 0.7};
            q.position = {sp.x, sp.y + h, sp.z};
            q.yaw_deg = rng.uniform(0, 90);
        }
        s.primitives.push_back(q);
        ++office.distractors;
        office.near_target_distractors += near;
    }
    footprints.insert(footprints.end(), floor_objects.begin(), floor_objects.end());

    // The map: a cell is blocked where any footprint overlaps it.
    OccupancyMap& m = office.map;
    m.cell = p.map_cell;
    m.x0 = -kWall;
    m.z0 = -kWall;
    m.nx = static_cast<int>(std::ceil((kWidth + 2 * kWall) / m.cell));
    m.nz = static_cast<int>(std::ceil((kDepth + 2 * kWall) / m.cell));
    m.blocked.assign(static_cast<std::size_t>(m.nx) * static_cast<std::size_t>(m.nz), 0);
    office.walls = m;
    auto rasterise = [](OccupancyMap& map, const std::vector<Rect>& rects) {
        for (const Rect& f : rects)
            for (int k = std::max(0, map.row(f.z0)); k <= std::min(map.nz - 1, map.row(f.z1)); ++k)
                for (int i = std::max(0, map.col(f.x0)); i <= std::min(map.nx - 1, map.col(f.x1)); ++i)
                    map.blocked[map.index(i, k)] = 1;
    };
    rasterise(m, footprints);
    rasterise(office.walls, wall_footprints);

    // Start poses: free for the robot, 2 m from every slot, 1.5 m apart.
    const OccupancyMap free = m.inflated(p.robot_radius);
    detail::SplitMix64 starts_rng{p.seed * 0x9e3779b97f4a7c15ull + 7 + 1000003ull * static_cast<std::uint64_t>(p.configuration)};
    int found = 0;
    for (int attempt = 0; attempt < 10000 && found < kStarts; ++attempt) {
        const Pose pose{starts_rng.uniform(0.3, kWidth - 0.3), starts_rng.uniform(0.3, kDepth - 0.3), 45.0 * starts_rng.below(8)};
        if (free.at(free.col(pose.x), free.row(pose.z))) continue;
        bool ok = true;
        for (const Spot& sp : slots) ok = ok && std::hypot(sp.x - pose.x, sp.z - pose.z) >= 2.0;
        for (int j = 0; j < found; ++j) ok = ok && std::hypot(office.starts[static_cast<std::size_t>(j)].x - pose.x, office.starts[static_cast<std::size_t>(j)].z - pose.z) >= 1.5;
        if (ok) office.starts[static_cast<std::size_t>(found++)] = pose;
    }
    if (found < kStarts) throw std::runtime_error("office: no room for four start poses (seed " + std::to_string(p.seed) + ")");
    return office;
}

render::Camera robot_camera(const Pose& pose, double pan_deg, double tilt_deg, int width, int height) {
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    const double yaw = (pose.yaw_deg + pan_deg) * kDeg, tilt = tilt_deg * kDeg;
    render::Camera c;
    c.position = {pose.x, kCameraHeight, pose.z};
    c.look_at = {pose.x + std::sin(yaw) * std::cos(tilt), kCameraHeight + std::sin(tilt), pose.z + std::cos(yaw) * std::cos(tilt)};
    c.up = {0, 1, 0};
    c.hfov_deg = 110.0;
    c.width = width;
    c.height = height;
    return c;
}

DistanceField distance_field(const OccupancyMap& m, double x, double z) {
    DistanceField f;
    f.dist.assign(m.blocked.size(), std::numeric_limits<double>::infinity());
    f.from.assign(m.blocked.size(), -1);
    const int si = m.col(x), sk = m.row(z);
    if (m.at(si, sk)) return f;
    using Item = std::pair<double, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    f.dist[m.index(si, sk)] = 0;
    open.push({0, m.index(si, sk)});
    while (!open.empty()) {
        const auto [d, at] = open.top();
        open.pop();
        if (d > f.dist[at]) continue;  // a stale entry
        const int i = static_cast<int>(at % static_cast<std::size_t>(m.nx)), k = static_cast<int>(at / static_cast<std::size_t>(m.nx));
        for (int dk = -1; dk <= 1; ++dk)
            for (int di = -1; di <= 1; ++di) {
                if ((!di && !dk) || m.at(i + di, k + dk)) continue;
                if (di && dk && (m.at(i + di, k) || m.at(i, k + dk))) continue;  // no corner cutting
                const double nd = d + (di && dk ? std::sqrt(2.0) : 1.0) * m.cell;
                const std::size_t n = m.index(i + di, k + dk);
                if (nd < f.dist[n]) {
                    f.dist[n] = nd;
                    f.from[n] = static_cast<std::int64_t>(at);
                    open.push({nd, n});
                }
            }
    }
    return f;
}

std::optional<Path> path_to(const OccupancyMap& m, const DistanceField& field, double x, double z) {
    const int gi = m.col(x), gk = m.row(z);
    if (!m.inside(gi, gk) || !std::isfinite(field.dist[m.index(gi, gk)])) return std::nullopt;
    Path path;
    path.length = field.dist[m.index(gi, gk)];
    for (std::int64_t at = static_cast<std::int64_t>(m.index(gi, gk)); at >= 0; at = field.from[static_cast<std::size_t>(at)]) {
        const auto u = static_cast<std::size_t>(at);
        path.points.push_back({m.x_of(static_cast<int>(u % static_cast<std::size_t>(m.nx))), m.z_of(static_cast<int>(u / static_cast<std::size_t>(m.nx)))});
    }
    std::reverse(path.points.begin(), path.points.end());
    return path;
}

std::optional<Path> plan_path(const OccupancyMap& map, double x0, double z0, double x1, double z1) {
    return path_to(map, distance_field(map, x0, z0), x1, z1);
}

}  // namespace chromasweep::search
