#include "stages/render/renderer.hpp"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "stages/colour/reference.hpp"
#include "stages/detail/clones.hpp"
#include "stages/render/geometry.hpp"

namespace chromasweep::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

double srgb_encode(double v) {
    v = std::clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

}  // namespace

SrgbEncoder::SrgbEncoder() {
    // threshold_[k]: the least linear value whose byte is above k, found by
    // bisection on the byte function itself, so operator() agrees with
    // lround(255 * srgb_encode(v)) for every v (tested).
    auto byte = [](double v) { return std::lround(255.0 * srgb_encode(v)); };
    for (int k = 0; k < 255; ++k) {
        double lo = 0.0, hi = 1.0;  // byte(lo) <= k < byte(hi)
        while (true) {
            const double mid = lo + (hi - lo) / 2;
            if (mid == lo || mid == hi) break;
            (byte(mid) <= k ? lo : hi) = mid;
        }
        threshold_[static_cast<std::size_t>(k)] = hi;
    }
    threshold_[255] = std::numeric_limits<double>::infinity();
    // first_[i]: the byte at the start of the i-th of kBins equal steps of
    // [0, 1]. No step holds more than one threshold (the curve's steepest
    // part, at the linear segment's end, climbs 0.8 of a byte a step), so
    // operator() needs one lookup and at most one comparison; the constructor
    // checks that.
    for (std::size_t i = 0; i < kBins; ++i) {
        const double v = static_cast<double>(i) / kBins;
        first_[i] = static_cast<std::uint8_t>(std::upper_bound(threshold_.begin(), threshold_.end(), v) - threshold_.begin());
        const double next = static_cast<double>(i + 1) / kBins;
        if (first_[i] < 255 && threshold_[first_[i] + 1u] < next)
            throw std::logic_error("SrgbEncoder: a step of the lookup holds two thresholds");
    }
}

const SrgbEncoder& SrgbEncoder::instance() {
    static const SrgbEncoder e;
    return e;
}

namespace {

// RAII over the Embree handles. The device is Embree's default: one made
// with "threads=1" sets TBB's global_control to one thread for the whole
// process while it lives, so a Renderer kept between jobs would leave the
// executor one worker; the build is kept on one thread by its arena instead
// (Impl), so the BVH, and the hits on ties, are what they were. (Embree's
// own config files, .embree3 in $HOME or beside the executable, apply to it
// as they did to the device before, now for as long as a kept Renderer lives.)
struct Device {
    RTCDevice d = rtcNewDevice(nullptr);
    Device() {
        if (!d) throw std::runtime_error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
    }
    ~Device() { rtcReleaseDevice(d); }
};

struct Mesh {
    std::vector<float> vertices;  // x, y, z
    std::vector<unsigned> triangles;
    void vertex(const Vec3& v) {
        for (double c : v) vertices.push_back(static_cast<float>(c));
    }
    unsigned count() const { return static_cast<unsigned>(vertices.size() / 3); }
    void tri(unsigned a, unsigned b, unsigned c) { triangles.insert(triangles.end(), {a, b, c}); }
};

Mesh box_mesh(const Primitive& p) {
    Mesh m;
    const double c = std::cos(p.yaw_deg * kPi / 180.0), s = std::sin(p.yaw_deg * kPi / 180.0);
    for (int i = 0; i < 8; ++i) {
        const double x = (i & 1 ? 1 : -1) * p.size[0], y = (i & 2 ? 1 : -1) * p.size[1], z = (i & 4 ? 1 : -1) * p.size[2];
        m.vertex({p.position[0] + c * x + s * z, p.position[1] + y, p.position[2] - s * x + c * z});
    }
    const unsigned faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) {
        m.tri(f[0], f[1], f[2]);
        m.tri(f[0], f[2], f[3]);
    }
    return m;
}

// A vertical cylinder as 512 facets: within 2e-5 of the true radius, far
// below a pixel at the study's distances.
Mesh cylinder_mesh(const Primitive& p) {
    constexpr int kSegments = 512;
    Mesh m;
    const double r = p.size[0], h = p.size[1];
    for (int i = 0; i < kSegments; ++i) {
        const double a = 2 * kPi * i / kSegments;
        for (double y : {-h, h}) m.vertex({p.position[0] + r * std::cos(a), p.position[1] + y, p.position[2] + r * std::sin(a)});
    }
    const unsigned bottom = m.count(), top = bottom + 1;
    m.vertex({p.position[0], p.position[1] - h, p.position[2]});
    m.vertex({p.position[0], p.position[1] + h, p.position[2]});
    for (unsigned i = 0; i < kSegments; ++i) {
        const unsigned j = (i + 1) % kSegments;
        m.tri(2 * i, 2 * j, 2 * j + 1);
        m.tri(2 * i, 2 * j + 1, 2 * i + 1);
        m.tri(bottom, 2 * j, 2 * i);
        m.tri(top, 2 * i + 1, 2 * j + 1);
    }
    return m;
}

Mesh plane_mesh(const Primitive& p) {
    Mesh m;
    const double e = p.size[0], y = p.position[1];
    m.vertex({p.position[0] - e, y, p.position[2] - e});
    m.vertex({p.position[0] + e, y, p.position[2] - e});
    m.vertex({p.position[0] + e, y, p.position[2] + e});
    m.vertex({p.position[0] - e, y, p.position[2] + e});
    m.tri(0, 2, 1);
    m.tri(0, 3, 2);
    return m;
}

}  // namespace

namespace {

// Rays go to Embree 16 at a time (a 4 x 4 pixel tile, or one sub-sample of
// each of its pixels): packets are 2-4x faster than single rays here
// (../shared/SEARCH_AND_SCENES.md, docs/benchmarks.md).
constexpr int kLanes = 16;

// A packet's rays and their nearest hits, one array a quantity, so that the
// loops over its lanes vectorise (CHROMASWEEP_CLONES: AVX-512, AVX2 or the
// baseline). Each lane's arithmetic is geometry.hpp's scalar formula, the
// same operations in the same order, and none is fused into a multiply-add
// (-ffp-contract=off, stages/CMakeLists.txt): a lane's bits are those of the
// one-lane-at-a-time shading before (the pinned renders, tests/test_render.cpp).
struct Lanes {
    alignas(64) int valid[kLanes];  // Embree's mask: -1 in use, 0 not
    alignas(64) int hit[kLanes];    // -1 where the ray hit something, 0 not
    alignas(64) double dx[kLanes], dy[kLanes], dz[kLanes];  // unit directions
    alignas(64) double t[kLanes];                           // distance to the hit
    alignas(64) double nx[kLanes], ny[kLanes], nz[kLanes];  // its unit normal, facing the viewer
    std::uint32_t primitive[kLanes];                        // what it hit
};

// A shadow ray leaves its surface point this far along the normal, and
// stops this far short of a point light (shade).
constexpr double kShadowLift = 1e-4, kShadowShort = 2e-4;

// Where a scene's primitives can be, for its shadow rays: a packet whose
// rays all pass farther from every primitive than these bounds is not traced,
// as Embree would find nothing to hit (the bounds are the true shapes' with a
// margin far above Embree's single-precision error: shadow_rays_may_hit).
struct ShadowBounds {
    std::vector<double> x, y, z, reach;  // spheres holding the spheres, boxes and cylinders
    // The planes (each a horizontal square): heights, and spheres holding them.
    std::vector<double> plane_y, plane_x, plane_z, plane_reach;

    explicit ShadowBounds(std::span<const Primitive> primitives) {
        for (const Primitive& p : primitives) {
            const double a = p.size[0], b = p.size[1], c = p.size[2];
            const double r = p.shape == Shape::Sphere ? a
                             : p.shape == Shape::Cylinder ? std::sqrt(a * a + b * b)  // radius a, half height b
                             : p.shape == Shape::Box    ? std::sqrt(a * a + b * b + c * c)  // half sizes
                                                        : std::sqrt(2.0) * a;  // a plane: half its side
            const double bound = r + kMargin + kRelativeMargin * (std::abs(p.position[0]) + std::abs(p.position[1]) + std::abs(p.position[2]) + r);
            if (p.shape == Shape::Plane) {
                plane_y.push_back(p.position[1]), plane_x.push_back(p.position[0]), plane_z.push_back(p.position[2]), plane_reach.push_back(bound);
                continue;
            }
            x.push_back(p.position[0]), y.push_back(p.position[1]), z.push_back(p.position[2]);
            reach.push_back(bound);
        }
        // Padded to whole blocks of kBlock with bounds nothing is near (a
        // NaN centre: every comparison with it is false).
        constexpr double none = std::numeric_limits<double>::quiet_NaN();
        while (reach.size() % kBlock != 0) x.push_back(none), y.push_back(none), z.push_back(none), reach.push_back(0.0);
    }
    static constexpr std::size_t kBlock = 8;  // a vector of doubles (AVX-512)
    // A millimetre beyond each shape, and 1e-5 of its distance from the
    // origin: Embree's rays and shapes are in single precision (relative
    // error about 6e-8), so a ray it finds a hit for comes nowhere near these;
    // the millimetre also holds kEnd.
    static constexpr double kMargin = 1e-3, kRelativeMargin = 1e-5;
    // A ray to a point light ends kShadowShort short of it, from an origin
    // kShadowLift off its surface point: within this of the light.
    static constexpr double kEnd = kShadowLift + kShadowShort;
    // A shadow ray leaves a surface kShadowLift along its normal (shade): a
    // ray from the ground starts that far above it, and this far (with 1e-6
    // of the plane's height, above its single-precision rounding) is enough
    // to know it cannot come back down to a plane it is going up from.
    static constexpr double kPlaneMargin = 2e-5, kPlaneRelativeMargin = 1e-6;
};

// Whether any of a packet's shadow rays (the lanes lit != 0, from origin o
// towards the light: to the point `light` when `point`, else along the unit
// `towards` without end) can pass within a primitive's bounds. The rays lie
// within delta of the one from the centre of their origins' bounding box
// (segments to one point, or parallel half-lines, whose origins are that
// close), so one distance a primitive decides for all of them.
//
// A surface point within kShadowShort of a point light has no ray to trace
// (a tfar not above 0), which shade takes as shadowed: it is never cleared
// here, as its own shape's bounds hold it, and a plane's sides clear only
// rays to a light more than kEnd beyond it.
[[gnu::always_inline]] inline bool shadow_rays_may_hit(const ShadowBounds& b, const double* ox, const double* oy, const double* oz, const int* lit, bool point,
                                                       const Vec3& light, const Vec3& towards) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    double lo0 = inf, lo1 = inf, lo2 = inf, hi0 = -inf, hi1 = -inf, hi2 = -inf;
#pragma omp simd reduction(min : lo0, lo1, lo2) reduction(max : hi0, hi1, hi2)
    for (int i = 0; i < kLanes; ++i) {
        const bool on = lit[i] != 0;
        lo0 = std::min(lo0, on ? ox[i] : inf), hi0 = std::max(hi0, on ? ox[i] : -inf);
        lo1 = std::min(lo1, on ? oy[i] : inf), hi1 = std::max(hi1, on ? oy[i] : -inf);
        lo2 = std::min(lo2, on ? oz[i] : inf), hi2 = std::max(hi2, on ? oz[i] : -inf);
    }
    const double c0 = (lo0 + hi0) / 2, c1 = (lo1 + hi1) / 2, c2 = (lo2 + hi2) / 2;
    const double e0 = hi0 - lo0, e1 = hi1 - lo1, e2 = hi2 - lo2;
    // Every origin is within delta of c; and Embree's rays, in single
    // precision, stray from these by about 6e-8 of their origins' distance
    // from (0, 0, 0) besides the shapes' own (ShadowBounds::reach).
    const double delta = std::sqrt(e0 * e0 + e1 * e1 + e2 * e2) / 2 + ShadowBounds::kRelativeMargin * (std::abs(c0) + std::abs(c1) + std::abs(c2));
    // The reference ray: from c to the light's point (d its whole length,
    // its parameter clamped to [0, 1]), or along the direction (d of unit
    // length, [0, infinity)).
    const double d0 = point ? light[0] - c0 : towards[0], d1 = point ? light[1] - c1 : towards[1], d2 = point ? light[2] - c2 : towards[2];
    const double dd = d0 * d0 + d1 * d1 + d2 * d2;
    const double scale = point ? (dd > 0 ? 1.0 / dd : 0.0) : 1.0, top = point ? 1.0 : inf;
    // Whether the reference ray passes within reach + delta of (x, y, z).
    auto near = [&](double x, double y, double z, double reach) {
        const double w0 = x - c0, w1 = y - c1, w2 = z - c2;
        const double along = (w0 * d0 + w1 * d1 + w2 * d2) * scale;
        const double t = along < 0.0 ? 0.0 : along > top ? top : along;
        const double q0 = w0 - t * d0, q1 = w1 - t * d1, q2 = w2 - t * d2;
        const double r = reach + delta;
        return q0 * q0 + q1 * q1 + q2 * q2 <= r * r;
    };
    // A plane is clear of rays that all stay above it (or all below): their
    // origins and their end, the light's point or the direction's side; or
    // of rays that pass beyond the sphere holding its square.
    // (A point light's rays end within kEnd of it.)
    const double end_low = point ? light[1] - ShadowBounds::kEnd : towards[1] >= 0 ? inf : -inf,
                 end_high = point ? light[1] + ShadowBounds::kEnd : towards[1] <= 0 ? -inf : inf;
    for (std::size_t k = 0; k < b.plane_y.size(); ++k) {
        const double y = b.plane_y[k], m = ShadowBounds::kPlaneMargin + ShadowBounds::kPlaneRelativeMargin * std::abs(y);
        const bool above = lo1 > y + m && end_low > y + m, below = hi1 < y - m && end_high < y - m;
        if (!above && !below && near(b.plane_x[k], y, b.plane_z[k], b.plane_reach[k])) return true;
    }
    const std::size_t n = b.reach.size();
    const double *x = b.x.data(), *y = b.y.data(), *z = b.z.data(), *reach = b.reach.data();
    for (std::size_t k0 = 0; k0 < n; k0 += ShadowBounds::kBlock) {
        bool any = false;
        for (std::size_t k = k0; k < k0 + ShadowBounds::kBlock; ++k) any |= near(x[k], y[k], z[k], reach[k]);
        if (any) return true;
    }
    return false;
}

// What shading reads of a scene.
struct Surfaces {
    RTCScene scene;
    const Primitive* primitives;
    const Vec3* albedo;  // linear, per primitive
    double ambient;
    const ShadowBounds* bounds;
};

// normalize() of one lane's (x, y, z), in place: the same operations, so
// the same bits; inlined into the loops below, it vectorises with them.
inline void unit_length(double& x, double& y, double& z) {
    const double n = std::sqrt(x * x + y * y + z * z);
    const double inv = 1.0 / n;
    const bool positive = n > 0;
    x = positive ? x * inv : x;
    y = positive ? y * inv : y;
    z = positive ? z * inv : z;
}

// Each lane's direction: (vx, vy, vz) to unit length.
CHROMASWEEP_CLONES void unit_directions(const double* vx, const double* vy, const double* vz, Lanes& pk) {
    for (int i = 0; i < kLanes; ++i) {
        double x = vx[i], y = vy[i], z = vz[i];
        unit_length(x, y, z);
        pk.dx[i] = x, pk.dy[i] = y, pk.dz[i] = z;
    }
}

// Each lane's distance and unit normal, turned to face the viewer, from
// Embree's distance and geometric normal (zero in a lane without a hit).
CHROMASWEEP_CLONES void hit_normals(const float* t, const float* gx, const float* gy, const float* gz, Lanes& pk) {
    for (int i = 0; i < kLanes; ++i) {
        double ux = gx[i], uy = gy[i], uz = gz[i];
        unit_length(ux, uy, uz);
        const bool away = ux * pk.dx[i] + uy * pk.dy[i] + uz * pk.dz[i] > 0;
        pk.nx[i] = away ? ux * -1.0 : ux;
        pk.ny[i] = away ? uy * -1.0 : uy;
        pk.nz[i] = away ? uz * -1.0 : uz;
        pk.t[i] = t[i];
    }
}

// What shade counts: the shadow rays the image casts, and those of them
// Embree traced (the rest the scene's bounds showed clear).
struct ShadowCounts {
    std::uint64_t cast = 0, traced = 0;
};

// Linear-light radiance towards the camera from each lane's hit (zero where
// a lane hit nothing), ambient + Lambert + Blinn-Phong a light, shadow rays
// as one packet a light, traced only where the scene's bounds say one may
// hit something (`bound`; else every packet: the same bits).
CHROMASWEEP_CLONES void shade(const Surfaces& s, const Vec3& origin, const Lanes& pk, std::span<const Light> lights, bool shadows, bool bound,
                              double (&radiance)[3][kLanes], ShadowCounts& counts) {
    alignas(64) double px[kLanes], py[kLanes], pz[kLanes], ox[kLanes], oy[kLanes], oz[kLanes];
    alignas(64) double diffuse[kLanes], spec[kLanes], specular[kLanes], shininess[kLanes];
    alignas(64) double tx[kLanes], ty[kLanes], tz[kLanes], e[kLanes], dist[kLanes], cosine[kLanes], base[kLanes];
    alignas(64) int lit[kLanes];
    bool glossy = false;
    for (int i = 0; i < kLanes; ++i) {
        const Material* m = pk.hit[i] ? &s.primitives[pk.primitive[i]].material : nullptr;
        specular[i] = m ? m->specular : 0.0;
        shininess[i] = m ? m->shininess : 0.0;
        glossy |= specular[i] > 0;
    }
    const double o0 = origin[0], o1 = origin[1], o2 = origin[2];
    for (int i = 0; i < kLanes; ++i) {
        diffuse[i] = s.ambient;
        spec[i] = 0;
        px[i] = o0 + pk.dx[i] * pk.t[i];
        py[i] = o1 + pk.dy[i] * pk.t[i];
        pz[i] = o2 + pk.dz[i] * pk.t[i];
        ox[i] = px[i] + pk.nx[i] * kShadowLift;
        oy[i] = py[i] + pk.ny[i] * kShadowLift;
        oz[i] = pz[i] + pk.nz[i] * kShadowLift;
    }
    for (const Light& l : lights) {
        const double intensity = l.intensity;
        if (l.kind == LightKind::Directional) {
            const Vec3 towards = normalize(mul(l.vector, -1.0));
            for (int i = 0; i < kLanes; ++i) {
                tx[i] = towards[0], ty[i] = towards[1], tz[i] = towards[2];
                e[i] = intensity;
                dist[i] = std::numeric_limits<double>::infinity();
            }
        } else {
            const double lx = l.vector[0], ly = l.vector[1], lz = l.vector[2];
            for (int i = 0; i < kLanes; ++i) {
                const double ddx = lx - px[i], ddy = ly - py[i], ddz = lz - pz[i];
                const double d = std::sqrt(ddx * ddx + ddy * ddy + ddz * ddz);
                const double inv = 1.0 / d;
                dist[i] = d;
                tx[i] = ddx * inv, ty[i] = ddy * inv, tz[i] = ddz * inv;
                e[i] = intensity / (d * d);
            }
        }
        int any = 0;
        for (int i = 0; i < kLanes; ++i) {
            cosine[i] = pk.nx[i] * tx[i] + pk.ny[i] * ty[i] + pk.nz[i] * tz[i];
            const bool on = pk.hit[i] && cosine[i] > 0;
            lit[i] = on ? -1 : 0;
            any += on;
        }
        if (any == 0) continue;
        if (shadows && (!bound || shadow_rays_may_hit(*s.bounds, ox, oy, oz, lit, l.kind == LightKind::Point, l.vector, {tx[0], ty[0], tz[0]}))) {
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            RTCRay16 r;
            constexpr float inf = std::numeric_limits<float>::infinity();
            for (int i = 0; i < kLanes; ++i) {
                const bool on = lit[i] != 0;
                r.org_x[i] = static_cast<float>(on ? ox[i] : o0);
                r.org_y[i] = static_cast<float>(on ? oy[i] : o1);
                r.org_z[i] = static_cast<float>(on ? oz[i] : o2);
                r.dir_x[i] = static_cast<float>(on ? tx[i] : pk.dx[i]);
                r.dir_y[i] = static_cast<float>(on ? ty[i] : pk.dy[i]);
                r.dir_z[i] = static_cast<float>(on ? tz[i] : pk.dz[i]);
                r.tnear[i] = 0.0f;
                r.tfar[i] = !on || std::isinf(dist[i]) ? inf : static_cast<float>(dist[i] - kShadowShort);
                r.time[i] = 0.0f;
                r.mask[i] = 0xFFFFFFFFu;
                r.id[i] = static_cast<unsigned>(i);
                r.flags[i] = 0;
            }
            rtcOccluded16(lit, s.scene, &ctx, &r);
            counts.traced += static_cast<std::uint64_t>(any);
            for (int i = 0; i < kLanes; ++i) lit[i] = lit[i] && !(r.tfar[i] < 0) ? -1 : 0;  // Embree sets tfar to -inf when occluded
        }
        if (shadows) counts.cast += static_cast<std::uint64_t>(any);
        for (int i = 0; i < kLanes; ++i) diffuse[i] = lit[i] ? diffuse[i] + e[i] * cosine[i] : diffuse[i];
        if (!glossy) continue;
        for (int i = 0; i < kLanes; ++i) {
            // The half vector, normalize(to_light - dir), and max(0, n . half).
            double ux = tx[i] - pk.dx[i], uy = ty[i] - pk.dy[i], uz = tz[i] - pk.dz[i];
            unit_length(ux, uy, uz);
            const double c = pk.nx[i] * ux + pk.ny[i] * uy + pk.nz[i] * uz;
            base[i] = 0.0 < c ? c : 0.0;
        }
        for (int i = 0; i < kLanes; ++i)
            if (lit[i] && specular[i] > 0) spec[i] += e[i] * std::pow(base[i], shininess[i]);
    }
    alignas(64) double a0[kLanes], a1[kLanes], a2[kLanes];
    for (int i = 0; i < kLanes; ++i) {
        const Vec3& a = pk.hit[i] ? s.albedo[pk.primitive[i]] : Vec3{0, 0, 0};
        a0[i] = a[0], a1[i] = a[1], a2[i] = a[2];
    }
    for (int i = 0; i < kLanes; ++i) {
        const double ks = specular[i] * spec[i];
        const bool hit = pk.hit[i] != 0;
        radiance[0][i] = hit ? a0[i] * diffuse[i] + ks : 0.0;
        radiance[1][i] = hit ? a1[i] * diffuse[i] + ks : 0.0;
        radiance[2][i] = hit ? a2[i] * diffuse[i] + ks : 0.0;
    }
}

}  // namespace

struct Renderer::Impl {
    Device device;
    RTCScene scene = nullptr;
    Scene desc;
    std::vector<std::size_t> primitive_of_geometry;
    ShadowBounds bounds;
    std::vector<Vec3> albedo;  // linear, per primitive

    BuildQuality quality;

    Impl(const Scene& s, BuildQuality q) : desc(s), bounds(s.primitives), quality(q) {
        scene = rtcNewScene(device.d);
        rtcSetSceneBuildQuality(scene, q == BuildQuality::High ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
        for (std::size_t i = 0; i < s.primitives.size(); ++i) {
            const Primitive& p = s.primitives[i];
            RTCGeometry g;
            if (p.shape == Shape::Sphere) {
                g = rtcNewGeometry(device.d, RTC_GEOMETRY_TYPE_SPHERE_POINT);
                auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
                v[0] = static_cast<float>(p.position[0]);
                v[1] = static_cast<float>(p.position[1]);
                v[2] = static_cast<float>(p.position[2]);
                v[3] = static_cast<float>(p.size[0]);
            } else {
                const Mesh m = p.shape == Shape::Box ? box_mesh(p) : p.shape == Shape::Cylinder ? cylinder_mesh(p) : plane_mesh(p);
                g = rtcNewGeometry(device.d, RTC_GEOMETRY_TYPE_TRIANGLE);
                auto* v = static_cast<float*>(
                    rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.count()));
                std::copy(m.vertices.begin(), m.vertices.end(), v);
                auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                                         m.triangles.size() / 3));
                std::copy(m.triangles.begin(), m.triangles.end(), t);
            }
            rtcCommitGeometry(g);
            const unsigned id = rtcAttachGeometry(scene, g);
            rtcReleaseGeometry(g);
            if (primitive_of_geometry.size() <= id) primitive_of_geometry.resize(id + 1);
            primitive_of_geometry[id] = i;
            albedo.push_back({srgb_to_linear(p.material.srgb[0] / 255.0), srgb_to_linear(p.material.srgb[1] / 255.0),
                              srgb_to_linear(p.material.srgb[2] / 255.0)});
        }
        // Embree builds on TBB's tasks, in the caller's arena: here one of
        // one thread, so serially. (A "threads=1" device also built serially,
        // though Embree split the work by the caller's arena, the executor's
        // jobs; its binning is order-free and it sorts each leaf by primitive,
        // so the BVH does not depend on the split: the pinned renders, built
        // both ways, are the same bytes on each of the AVX-512, AVX2 and
        // baseline clones.)
        tbb::task_arena one(1);
        one.execute([this] { rtcCommitScene(scene); });
        if (rtcGetDeviceError(device.d) != RTC_ERROR_NONE)
            throw std::runtime_error("Embree: building the scene failed (error " + std::to_string(rtcGetDeviceError(device.d)) + ")");
    }
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
    }

    // The nearest hit of each valid lane's ray from `origin`, into `rh`.
    void intersect(const Vec3& origin, Lanes& pk, RTCRayHit16& rh) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // primary rays of one tile
        for (int i = 0; i < kLanes; ++i) {
            rh.ray.org_x[i] = static_cast<float>(origin[0]);
            rh.ray.org_y[i] = static_cast<float>(origin[1]);
            rh.ray.org_z[i] = static_cast<float>(origin[2]);
            rh.ray.dir_x[i] = static_cast<float>(pk.dx[i]);
            rh.ray.dir_y[i] = static_cast<float>(pk.dy[i]);
            rh.ray.dir_z[i] = static_cast<float>(pk.dz[i]);
            rh.ray.tnear[i] = 0.0f;
            rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
            rh.ray.time[i] = 0.0f;
            rh.ray.mask[i] = 0xFFFFFFFFu;
            rh.ray.id[i] = static_cast<unsigned>(i);
            rh.ray.flags[i] = 0;
            rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(pk.valid, scene, &ctx, &rh);
    }

    // The nearest hit of each valid lane's ray from `origin`.
    void trace(const Vec3& origin, Lanes& pk) const {
        RTCRayHit16 rh;
        intersect(origin, pk, rh);
        alignas(64) float t[kLanes], gx[kLanes], gy[kLanes], gz[kLanes];
        for (int i = 0; i < kLanes; ++i) {
            const bool hit = pk.valid[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
            pk.hit[i] = hit ? -1 : 0;
            pk.primitive[i] = hit ? static_cast<std::uint32_t>(primitive_of_geometry[rh.hit.geomID[i]]) : 0;
            t[i] = hit ? rh.ray.tfar[i] : 0.0f;
            gx[i] = hit ? rh.hit.Ng_x[i] : 0.0f;
            gy[i] = hit ? rh.hit.Ng_y[i] : 0.0f;
            gz[i] = hit ? rh.hit.Ng_z[i] : 0.0f;
        }
        hit_normals(t, gx, gy, gz, pk);
    }

    Surfaces surfaces() const { return {scene, desc.primitives.data(), albedo.data(), desc.ambient, &bounds}; }
};

// Denormals flushed to zero while a thread traces (Embree's advice for its
// speed), and the thread's own floating-point mode back when it is done: the
// thread that calls render() is a pipeline worker, and a job it runs next (an
// EM, a ranking's Wilcoxon p-value of 1e-310) must compute the same bits
// whether or not a render ran on that thread before it (a resumed sweep's
// renders are cached, a fresh one's are not).
class FlushDenormals {
public:
    FlushDenormals() : csr_(_mm_getcsr()) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    }
    ~FlushDenormals() { _mm_setcsr(csr_); }
    FlushDenormals(const FlushDenormals&) = delete;
    FlushDenormals& operator=(const FlushDenormals&) = delete;

private:
    unsigned csr_;
};

namespace {

constexpr int kSide = 4;  // 4 x 4 pixels = one packet of 16 rays

// Whether two lists of primitives are the same objects in the same places
// (their materials and labels aside): what decides every centre ray's hit.
bool same_objects(const std::vector<Primitive>& a, const std::vector<Primitive>& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const Primitive& x, const Primitive& y) {
        return x.shape == y.shape && x.position == y.position && x.size == y.size && x.yaw_deg == y.yaw_deg;
    });
}

// Pinhole::direction's parts of every pixel centre's column and row, made
// once a worker, on its thread with its denormals flushed as every pixel's
// arithmetic: at(x, y) is direction(x + 0.5, y + 0.5), the same operations,
// so the same bits, without its two divisions a pixel.
struct CentreRays {
    const Pinhole& pinhole;
    std::vector<Vec3> across, down;  // a tile's past the image's edge too
    CentreRays(const Pinhole& p, int w, int h) : pinhole(p), across(static_cast<std::size_t>(w) + kSide), down(static_cast<std::size_t>(h) + kSide) {
        for (std::size_t x = 0; x < across.size(); ++x) across[x] = pinhole.across(static_cast<double>(x) + 0.5);
        for (std::size_t y = 0; y < down.size(); ++y) down[y] = pinhole.down(static_cast<double>(y) + 0.5);
    }
    // A tile's centre directions, as pinhole.through(across[x], down[y]):
    // the sums here, their normalisation in unit_directions.
    void tile(int x0, int y0, Lanes& pk) const {
        alignas(64) double vx[kLanes], vy[kLanes], vz[kLanes];
        for (int i = 0; i < kLanes; ++i) {
            const Vec3& a = across[static_cast<std::size_t>(x0 + i % kSide)];
            const Vec3& d = down[static_cast<std::size_t>(y0 + i / kSide)];
            vx[i] = pinhole.fwd[0] + (a[0] + d[0]);
            vy[i] = pinhole.fwd[1] + (a[1] + d[1]);
            vz[i] = pinhole.fwd[2] + (a[2] + d[2]);
        }
        unit_directions(vx, vy, vz, pk);
    }
};

// Runs tile(x0, y0) for every 4 x 4 tile of a w x h image on `threads`
// threads, each taking bands of 4 pixel rows until none are left, with
// denormals flushed; then, on each thread, done(). Every pixel depends only
// on its own rays, so an image is the same for any number of threads (tested).
template <class MakeWorker>
void for_each_tile(int w, int h, int threads, MakeWorker&& make_worker) {
    const int bands = (h + kSide - 1) / kSide;
    std::atomic<int> next_band{0};
    auto work = [&] {
        const FlushDenormals flush;
        auto worker = make_worker();
        for (int band = next_band++; band < bands; band = next_band++)
            for (int x0 = 0; x0 < w; x0 += kSide) worker.tile(x0, band * kSide);
        worker.done();
    };
    std::vector<std::thread> helpers;
    for (int t = 1; t < std::clamp(threads, 1, bands); ++t) helpers.emplace_back(work);
    work();
    for (auto& t : helpers) t.join();
}

}  // namespace

Renderer::Renderer(const Scene& scene, BuildQuality quality) : impl_(std::make_unique<Impl>(scene, quality)) {}
Renderer::~Renderer() = default;

Rendered Renderer::render(const RenderOptions& opt) const { return render(impl_->desc.camera, opt); }

Rendered Renderer::render(const Camera& cam, const RenderOptions& opt) const {
    return render(cam, impl_->desc.lights, centre_hits(cam, opt.threads), opt);
}

CentreHits Renderer::centre_hits(const Camera& cam, int threads) const {
    static_assert(kSide * kSide == kLanes);
    const int w = cam.width, h = cam.height;
    const Pinhole pinhole(cam);
    CentreHits out;
    out.objects_ = impl_->desc.primitives;
    out.quality_ = impl_->quality;
    out.camera_ = cam;
    out.hit_.resize(static_cast<std::size_t>(w) * h);
    out.geometry_.assign(static_cast<std::size_t>(w) * h, CentreHits::kNone);
    struct Worker {
        const Impl& impl;
        const Pinhole& pinhole;
        CentreHits& out;
        int w, h;
        CentreRays centre;
        Lanes pk{};
        RTCRayHit16 rh{};
        void tile(int x0, int y0) {
            for (int i = 0; i < kLanes; ++i) pk.valid[i] = x0 + i % kSide < w && y0 + i / kSide < h ? -1 : 0;
            centre.tile(x0, y0, pk);
            impl.intersect(pinhole.origin, pk, rh);
            for (int i = 0; i < kLanes; ++i) {
                if (!pk.valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
                const std::size_t p = static_cast<std::size_t>(y0 + i / kSide) * w + x0 + i % kSide;
                out.hit_[p] = {rh.ray.tfar[i], rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]};
                out.geometry_[p] = static_cast<std::uint16_t>(rh.hit.geomID[i]);
            }
        }
        void done() {}
    };
    if (impl_->primitive_of_geometry.size() >= CentreHits::kNone)
        throw std::runtime_error("Embree: more geometries than centre hits can name (" + std::to_string(impl_->primitive_of_geometry.size()) + ")");
    for_each_tile(w, h, threads, [&] { return Worker{*impl_, pinhole, out, w, h, CentreRays(pinhole, w, h)}; });
    return out;
}

Rendered Renderer::render(const Camera& cam, std::span<const Light> lights, const CentreHits& hits, const RenderOptions& opt) const {
    if (!same_objects(hits.objects_, impl_->desc.primitives) || hits.quality_ != impl_->quality)
        throw std::invalid_argument("render: the centre hits are of other objects, or of another build quality");
    if (!(hits.camera_ == cam))
        throw std::invalid_argument("render: the centre hits are of another camera (" + std::to_string(hits.camera_.width) + "x" +
                                    std::to_string(hits.camera_.height) + ")");
    const int w = cam.width, h = cam.height, n = std::max(1, opt.supersample);
    if (hits.hit_.size() != static_cast<std::size_t>(w) * h || hits.geometry_.size() != hits.hit_.size())
        throw std::invalid_argument("render: the centre hits hold " + std::to_string(hits.geometry_.size()) + " pixels, not " + std::to_string(w) + "x" +
                                    std::to_string(h));
    const Pinhole pinhole(cam);
    const SrgbEncoder& encode = SrgbEncoder::instance();  // built, the first time, in the caller's floating-point mode
    Rendered out;
    out.image.rgb.create(h, w, CV_8UC3);
    out.image.labels.create(h, w, CV_8UC1);
    if (opt.depth) out.depth.create(h, w, CV_32FC1);
    const auto& bg = impl_->desc.background;
    const Vec3 background{srgb_to_linear(bg[0] / 255.0), srgb_to_linear(bg[1] / 255.0), srgb_to_linear(bg[2] / 255.0)};
    std::atomic<std::uint64_t> rays{0}, shadow_traced{0};
    // One worker's tiles: the centre hits give each pixel's label, and its
    // colour too at one sample a pixel; n x n samples are traced here.
    struct Worker {
        const Impl& impl;
        const Pinhole& pinhole;
        const CentreHits& hits;
        std::span<const Light> lights;
        const RenderOptions& opt;
        const Vec3& background;
        Rendered& out;
        std::atomic<std::uint64_t>& rays;
        std::atomic<std::uint64_t>& shadow_traced;
        int w, h, n;
        const SrgbEncoder& encode;
        CentreRays rays_of_centres;
        Surfaces surfaces = impl.surfaces();
        Lanes centre{}, sample{};
        alignas(64) double radiance[3][kLanes]{};
        alignas(64) double sum[3][kLanes]{};
        std::uint64_t primary = 0;  // centre and sample rays
        ShadowCounts shadow{};
        void tile(int x0, int y0) {
            // The label: the object hit by the ray through the pixel centre.
            alignas(64) float t[kLanes], gx[kLanes], gy[kLanes], gz[kLanes];
            for (int i = 0; i < kLanes; ++i) {
                const int x = x0 + i % kSide, y = y0 + i / kSide;
                const bool valid = x < w && y < h;
                centre.valid[i] = valid ? -1 : 0;
                primary += valid;
                const std::size_t p = valid ? static_cast<std::size_t>(y) * w + x : 0;
                const bool hit = valid && hits.geometry_[p] != CentreHits::kNone;
                centre.hit[i] = hit ? -1 : 0;
                centre.primitive[i] = hit ? static_cast<std::uint32_t>(impl.primitive_of_geometry[hits.geometry_[p]]) : 0;
                const std::array<float, 4> h4 = hit ? hits.hit_[p] : std::array<float, 4>{0, 0, 0, 0};
                t[i] = h4[0], gx[i] = h4[1], gy[i] = h4[2], gz[i] = h4[3];
            }
            rays_of_centres.tile(x0, y0, centre);
            hit_normals(t, gx, gy, gz, centre);
            for (int k = 0; k < 3; ++k)
                for (int i = 0; i < kLanes; ++i) sum[k][i] = 0;
            for (int sy = 0; sy < n; ++sy)
                for (int sx = 0; sx < n; ++sx) {
                    const Lanes* pk = &centre;
                    if (n > 1) {
                        for (int i = 0; i < kLanes; ++i) {
                            sample.valid[i] = centre.valid[i];
                            const Vec3 d = pinhole.direction(x0 + i % kSide + (sx + 0.5) / n, y0 + i / kSide + (sy + 0.5) / n);
                            sample.dx[i] = d[0], sample.dy[i] = d[1], sample.dz[i] = d[2];
                            if (sample.valid[i]) ++primary;
                        }
                        impl.trace(pinhole.origin, sample);
                        pk = &sample;
                    }
                    shade(surfaces, pinhole.origin, *pk, lights, opt.shadows, opt.bound_shadow_rays, radiance, shadow);
                    const double exposure = impl.desc.exposure;
                    for (int k = 0; k < 3; ++k)
                        for (int i = 0; i < kLanes; ++i) sum[k][i] = sum[k][i] + (pk->hit[i] ? radiance[k][i] * exposure : background[k]);
                }
            if (n > 1)  // at n = 1, x / 1 is x: the division skipped, not its result
                for (int k = 0; k < 3; ++k)
                    for (int i = 0; i < kLanes; ++i) sum[k][i] = sum[k][i] / (n * n);
            for (int i = 0; i < kLanes; ++i) {
                if (!centre.valid[i]) continue;
                const int x = x0 + i % kSide, y = y0 + i / kSide;
                const bool hit = centre.hit[i] != 0;
                out.image.labels.ptr<std::uint8_t>(y)[x] = hit ? impl.desc.primitives[centre.primitive[i]].label : 0;
                if (opt.depth) out.depth.ptr<float>(y)[x] = hit ? static_cast<float>(centre.t[i]) : 0.0f;
                auto* px = out.image.rgb.ptr<std::uint8_t>(y) + 3 * x;
                for (int k = 0; k < 3; ++k) px[k] = encode(sum[k][i]);
            }
        }
        void done() {
            rays += primary + shadow.cast;
            shadow_traced += shadow.traced;
        }
    };
    for_each_tile(w, h, opt.threads,
                  [&] { return Worker{*impl_, pinhole, hits, lights, opt, background, out, rays, shadow_traced, w, h, n, encode, CentreRays(pinhole, w, h)}; });
    out.rays = rays;
    out.shadow_rays_traced = shadow_traced;
    return out;
}

Rendered render_scene(const Scene& scene, const RenderOptions& opt) { return Renderer(scene).render(opt); }

}  // namespace chromasweep::render
