#include "stages/render/renderer.hpp"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "stages/colour/reference.hpp"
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

// RAII over the Embree handles.
struct Device {
    RTCDevice d = rtcNewDevice("threads=1");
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

struct Renderer::Impl {
    Device device;
    RTCScene scene = nullptr;
    Scene desc;
    std::vector<std::size_t> primitive_of_geometry;
    std::vector<Vec3> albedo;  // linear, per primitive

    BuildQuality quality;

    Impl(const Scene& s, BuildQuality q) : desc(s), quality(q) {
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
        rtcCommitScene(scene);
        if (rtcGetDeviceError(device.d) != RTC_ERROR_NONE)
            throw std::runtime_error("Embree: building the scene failed (error " + std::to_string(rtcGetDeviceError(device.d)) + ")");
    }
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
    }

    // Rays go to Embree 16 at a time (a 4 x 4 pixel tile, or one sub-sample
    // of each of its pixels): packets are 2-4x faster than single rays here
    // (../shared/SEARCH_AND_SCENES.md, docs/benchmarks.md).
    static constexpr int kLanes = 16;

    struct Hit {
        bool hit = false;
        double t = 0;
        std::size_t primitive = 0;
        Vec3 normal{0, 1, 0};
    };

    struct Packet {
        alignas(64) int valid[kLanes];  // -1: lane in use, 0: not
        Vec3 dir[kLanes];
        Hit hit[kLanes];
    };

    // Embree's nearest hit of each valid lane's ray from `origin`, into `rh`.
    void intersect(const Vec3& origin, int (&valid)[kLanes], const Vec3 (&dir)[kLanes], RTCRayHit16& rh) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // primary rays of one tile
        for (int i = 0; i < kLanes; ++i) {
            rh.ray.org_x[i] = static_cast<float>(origin[0]);
            rh.ray.org_y[i] = static_cast<float>(origin[1]);
            rh.ray.org_z[i] = static_cast<float>(origin[2]);
            rh.ray.dir_x[i] = static_cast<float>(dir[i][0]);
            rh.ray.dir_y[i] = static_cast<float>(dir[i][1]);
            rh.ray.dir_z[i] = static_cast<float>(dir[i][2]);
            rh.ray.tnear[i] = 0.0f;
            rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
            rh.ray.time[i] = 0.0f;
            rh.ray.mask[i] = 0xFFFFFFFFu;
            rh.ray.id[i] = static_cast<unsigned>(i);
            rh.ray.flags[i] = 0;
            rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, scene, &ctx, &rh);
    }

    // The last geometric normal normalised: a plane's pixels (most of an
    // image) share theirs, so its square root and division are done once.
    struct LastNormal {
        std::array<float, 3> ng{0, 0, 0};
        Vec3 unit{0, 0, 0};
        bool set = false;
    };

    // A hit as shading reads it, from what Embree returned for a ray along `dir`.
    Hit hit_of(const std::array<float, 4>& t_ng, unsigned geometry, const Vec3& dir, LastNormal& last) const {
        Hit h;
        h.hit = true;
        h.t = t_ng[0];
        h.primitive = primitive_of_geometry[geometry];
        const std::array<float, 3> ng{t_ng[1], t_ng[2], t_ng[3]};
        if (!last.set || std::memcmp(ng.data(), last.ng.data(), sizeof ng) != 0) {
            last.ng = ng;
            last.unit = normalize({ng[0], ng[1], ng[2]});
            last.set = true;
        }
        h.normal = last.unit;
        if (dot(h.normal, dir) > 0) h.normal = mul(h.normal, -1.0);  // face the viewer
        return h;
    }

    // The nearest hit of each valid lane's ray from `origin`.
    void trace(const Vec3& origin, Packet& pk, LastNormal& last) const {
        RTCRayHit16 rh;
        intersect(origin, pk.valid, pk.dir, rh);
        for (int i = 0; i < kLanes; ++i) {
            Hit& h = pk.hit[i];
            h = Hit{};
            if (!pk.valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
            h = hit_of({rh.ray.tfar[i], rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]}, rh.hit.geomID[i], pk.dir[i], last);
        }
    }

    // Linear-light radiance towards the camera from each lane's hit (zero
    // where a lane is unused or hit nothing); shadow rays go as packets too.
    void shade(const Vec3& origin, const Packet& pk, std::span<const Light> lights, bool shadows, Vec3 (&radiance)[kLanes],
               std::uint64_t& rays) const {
        Vec3 point[kLanes], offset[kLanes];
        double diffuse[kLanes], spec[kLanes];
        for (int i = 0; i < kLanes; ++i) {
            radiance[i] = {0, 0, 0};
            diffuse[i] = desc.ambient;
            spec[i] = 0;
            if (!pk.hit[i].hit) continue;
            point[i] = add(origin, mul(pk.dir[i], pk.hit[i].t));
            offset[i] = add(point[i], mul(pk.hit[i].normal, 1e-4));
        }
        for (const Light& l : lights) {
            alignas(64) int lit[kLanes];
            Vec3 to_light[kLanes];
            double e[kLanes], dist[kLanes], cosine[kLanes];
            int any = 0;
            const Vec3 towards = l.kind == LightKind::Directional ? normalize(mul(l.vector, -1.0)) : Vec3{};
            for (int i = 0; i < kLanes; ++i) {
                lit[i] = 0;
                if (!pk.hit[i].hit) continue;
                if (l.kind == LightKind::Directional) {
                    to_light[i] = towards;
                    e[i] = l.intensity;
                    dist[i] = std::numeric_limits<double>::infinity();
                } else {
                    const Vec3 d = sub(l.vector, point[i]);
                    dist[i] = std::sqrt(dot(d, d));
                    to_light[i] = mul(d, 1.0 / dist[i]);
                    e[i] = l.intensity / (dist[i] * dist[i]);
                }
                cosine[i] = dot(pk.hit[i].normal, to_light[i]);
                if (cosine[i] > 0) lit[i] = -1, ++any;
            }
            if (any == 0) continue;
            if (shadows) {
                RTCIntersectContext ctx;
                rtcInitIntersectContext(&ctx);
                RTCRay16 r;
                for (int i = 0; i < kLanes; ++i) {
                    const Vec3& o = lit[i] ? offset[i] : origin;
                    const Vec3& d = lit[i] ? to_light[i] : pk.dir[i];
                    r.org_x[i] = static_cast<float>(o[0]), r.org_y[i] = static_cast<float>(o[1]), r.org_z[i] = static_cast<float>(o[2]);
                    r.dir_x[i] = static_cast<float>(d[0]), r.dir_y[i] = static_cast<float>(d[1]), r.dir_z[i] = static_cast<float>(d[2]);
                    r.tnear[i] = 0.0f;
                    r.tfar[i] = !lit[i] || std::isinf(dist[i]) ? std::numeric_limits<float>::infinity() : static_cast<float>(dist[i] - 2e-4);
                    r.time[i] = 0.0f;
                    r.mask[i] = 0xFFFFFFFFu;
                    r.id[i] = static_cast<unsigned>(i);
                    r.flags[i] = 0;
                }
                rtcOccluded16(lit, scene, &ctx, &r);
                rays += static_cast<std::uint64_t>(any);
                for (int i = 0; i < kLanes; ++i)
                    if (lit[i] && r.tfar[i] < 0) lit[i] = 0;  // Embree sets tfar to -inf when occluded
            }
            for (int i = 0; i < kLanes; ++i) {
                if (!lit[i]) continue;
                diffuse[i] += e[i] * cosine[i];
                const Material& m = desc.primitives[pk.hit[i].primitive].material;
                if (m.specular > 0) {
                    const Vec3 half = normalize(sub(to_light[i], pk.dir[i]));
                    spec[i] += e[i] * std::pow(std::max(0.0, dot(pk.hit[i].normal, half)), m.shininess);
                }
            }
        }
        for (int i = 0; i < kLanes; ++i) {
            if (!pk.hit[i].hit) continue;
            const Vec3& a = albedo[pk.hit[i].primitive];
            const double ks = desc.primitives[pk.hit[i].primitive].material.specular * spec[i];
            radiance[i] = {a[0] * diffuse[i] + ks, a[1] * diffuse[i] + ks, a[2] * diffuse[i] + ks};
        }
    }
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
    Vec3 at(int x, int y) const { return pinhole.through(across[static_cast<std::size_t>(x)], down[static_cast<std::size_t>(y)]); }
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
    static_assert(kSide * kSide == Impl::kLanes);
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
        alignas(64) int valid[Impl::kLanes]{};
        Vec3 dir[Impl::kLanes]{};
        RTCRayHit16 rh{};
        void tile(int x0, int y0) {
            for (int i = 0; i < Impl::kLanes; ++i) {
                const int x = x0 + i % kSide, y = y0 + i / kSide;
                valid[i] = x < w && y < h ? -1 : 0;
                dir[i] = centre.at(x, y);
            }
            impl.intersect(pinhole.origin, valid, dir, rh);
            for (int i = 0; i < Impl::kLanes; ++i) {
                if (!valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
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
    std::atomic<std::uint64_t> rays{0};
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
        int w, h, n;
        const SrgbEncoder& encode;
        CentreRays rays_of_centres;
        Impl::Packet centre{}, sample{};
        Vec3 radiance[Impl::kLanes]{};
        Vec3 sum[Impl::kLanes]{};
        std::uint64_t traced = 0;
        Impl::LastNormal last{};
        void tile(int x0, int y0) {
            // The label: the object hit by the ray through the pixel centre.
            for (int i = 0; i < Impl::kLanes; ++i) {
                const int x = x0 + i % kSide, y = y0 + i / kSide;
                centre.valid[i] = x < w && y < h ? -1 : 0;
                centre.dir[i] = rays_of_centres.at(x, y);
                sum[i] = {0, 0, 0};
                centre.hit[i] = Impl::Hit{};
                if (!centre.valid[i]) continue;
                ++traced;
                const std::size_t p = static_cast<std::size_t>(y) * w + x;
                if (hits.geometry_[p] != CentreHits::kNone) centre.hit[i] = impl.hit_of(hits.hit_[p], hits.geometry_[p], centre.dir[i], last);
            }
            for (int sy = 0; sy < n; ++sy)
                for (int sx = 0; sx < n; ++sx) {
                    const Impl::Packet* pk = &centre;
                    if (n > 1) {
                        for (int i = 0; i < Impl::kLanes; ++i) {
                            sample.valid[i] = centre.valid[i];
                            sample.dir[i] = pinhole.direction(x0 + i % kSide + (sx + 0.5) / n, y0 + i / kSide + (sy + 0.5) / n);
                            if (sample.valid[i]) ++traced;
                        }
                        impl.trace(pinhole.origin, sample, last);
                        pk = &sample;
                    }
                    impl.shade(pinhole.origin, *pk, lights, opt.shadows, radiance, traced);
                    for (int i = 0; i < Impl::kLanes; ++i)
                        sum[i] = add(sum[i], pk->hit[i].hit ? mul(radiance[i], impl.desc.exposure) : background);
                }
            for (int i = 0; i < Impl::kLanes; ++i) {
                if (!centre.valid[i]) continue;
                const int x = x0 + i % kSide, y = y0 + i / kSide;
                const Impl::Hit& c = centre.hit[i];
                out.image.labels.ptr<std::uint8_t>(y)[x] = c.hit ? impl.desc.primitives[c.primitive].label : 0;
                if (opt.depth) out.depth.ptr<float>(y)[x] = c.hit ? static_cast<float>(c.t) : 0.0f;
                auto* px = out.image.rgb.ptr<std::uint8_t>(y) + 3 * x;
                if (n == 1)  // x / 1 is x: the division skipped, not its result
                    for (int k = 0; k < 3; ++k) px[k] = encode(sum[i][k]);
                else
                    for (int k = 0; k < 3; ++k) px[k] = encode(sum[i][k] / (n * n));
            }
        }
        void done() { rays += traced; }
    };
    for_each_tile(w, h, opt.threads, [&] { return Worker{*impl_, pinhole, hits, lights, opt, background, out, rays, w, h, n, encode, CentreRays(pinhole, w, h)}; });
    out.rays = rays;
    return out;
}

Rendered render_scene(const Scene& scene, const RenderOptions& opt) { return Renderer(scene).render(opt); }

}  // namespace chromasweep::render
