#include "stages/render/renderer.hpp"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/colour/reference.hpp"

namespace chromasweep::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalize(const Vec3& a) {
    const double n = std::sqrt(dot(a, a));
    return n > 0 ? mul(a, 1.0 / n) : a;
}

double srgb_encode(double v) {
    v = std::clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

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

    explicit Impl(const Scene& s) : desc(s) {
        scene = rtcNewScene(device.d);
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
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

    struct Hit {
        bool hit = false;
        double t = 0;
        std::size_t primitive = 0;
        Vec3 normal{0, 1, 0};
    };

    Hit trace(const Vec3& o, const Vec3& d) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRayHit rh{};
        rh.ray.org_x = static_cast<float>(o[0]), rh.ray.org_y = static_cast<float>(o[1]), rh.ray.org_z = static_cast<float>(o[2]);
        rh.ray.dir_x = static_cast<float>(d[0]), rh.ray.dir_y = static_cast<float>(d[1]), rh.ray.dir_z = static_cast<float>(d[2]);
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = std::numeric_limits<float>::infinity();
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        Hit h;
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
        h.hit = true;
        h.t = rh.ray.tfar;
        h.primitive = primitive_of_geometry[rh.hit.geomID];
        h.normal = normalize({rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z});
        if (dot(h.normal, d) > 0) h.normal = mul(h.normal, -1.0);  // face the viewer
        return h;
    }

    bool occluded(const Vec3& o, const Vec3& d, double tfar) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRay r{};
        r.org_x = static_cast<float>(o[0]), r.org_y = static_cast<float>(o[1]), r.org_z = static_cast<float>(o[2]);
        r.dir_x = static_cast<float>(d[0]), r.dir_y = static_cast<float>(d[1]), r.dir_z = static_cast<float>(d[2]);
        r.tnear = 0.0f;
        r.tfar = static_cast<float>(tfar);
        r.mask = 0xFFFFFFFFu;
        r.flags = 0;
        rtcOccluded1(scene, &ctx, &r);
        return r.tfar < 0;  // Embree sets tfar to -inf on a hit
    }

    // Linear-light radiance towards the camera from a hit.
    Vec3 shade(const Hit& h, const Vec3& p, const Vec3& view_dir, bool shadows, std::uint64_t& rays) const {
        const Primitive& prim = desc.primitives[h.primitive];
        const Vec3& a = albedo[h.primitive];
        const Vec3 o = add(p, mul(h.normal, 1e-4));
        double diffuse = desc.ambient, spec = 0.0;
        for (const Light& l : desc.lights) {
            Vec3 to_light;
            double e, dist;
            if (l.kind == LightKind::Directional) {
                to_light = normalize(mul(l.vector, -1.0));
                e = l.intensity;
                dist = std::numeric_limits<double>::infinity();
            } else {
                const Vec3 d = sub(l.vector, p);
                dist = std::sqrt(dot(d, d));
                to_light = mul(d, 1.0 / dist);
                e = l.intensity / (dist * dist);
            }
            const double cos = dot(h.normal, to_light);
            if (cos <= 0) continue;
            if (shadows) {
                ++rays;
                if (occluded(o, to_light, std::isinf(dist) ? std::numeric_limits<float>::infinity() : dist - 2e-4)) continue;
            }
            diffuse += e * cos;
            if (prim.material.specular > 0) {
                const Vec3 half = normalize(sub(to_light, view_dir));
                spec += e * std::pow(std::max(0.0, dot(h.normal, half)), prim.material.shininess);
            }
        }
        const double ks = prim.material.specular;
        return {a[0] * diffuse + ks * spec, a[1] * diffuse + ks * spec, a[2] * diffuse + ks * spec};
    }
};

Renderer::Renderer(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
Renderer::~Renderer() = default;

Rendered Renderer::render(const RenderOptions& opt) const {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    const Camera& cam = impl_->desc.camera;
    const int w = cam.width, h = cam.height, n = std::max(1, opt.supersample);
    const Vec3 fwd = normalize(sub(cam.look_at, cam.position));
    const Vec3 right = normalize(cross(fwd, cam.up));
    const Vec3 up = cross(right, fwd);
    const double tx = std::tan(cam.hfov_deg * kPi / 360.0), ty = tx * h / w;
    auto direction = [&](double px, double py) {
        const double x = (2.0 * px / w - 1.0) * tx, y = (1.0 - 2.0 * py / h) * ty;
        return normalize(add(fwd, add(mul(right, x), mul(up, y))));
    };
    Rendered out;
    out.image.rgb.create(h, w, CV_8UC3);
    out.image.labels.create(h, w, CV_8UC1);
    if (opt.depth) out.depth.create(h, w, CV_32FC1);
    const auto& bg = impl_->desc.background;
    for (int y = 0; y < h; ++y) {
        auto* px = out.image.rgb.ptr<std::uint8_t>(y);
        auto* lb = out.image.labels.ptr<std::uint8_t>(y);
        for (int x = 0; x < w; ++x) {
            // The label: the object hit by the ray through the pixel centre.
            const Vec3 dc = direction(x + 0.5, y + 0.5);
            const Impl::Hit centre = impl_->trace(cam.position, dc);
            ++out.rays;
            lb[x] = centre.hit ? impl_->desc.primitives[centre.primitive].label : 0;
            if (opt.depth) out.depth.at<float>(y, x) = centre.hit ? static_cast<float>(centre.t) : 0.0f;
            Vec3 sum{0, 0, 0};
            for (int sy = 0; sy < n; ++sy)
                for (int sx = 0; sx < n; ++sx) {
                    Impl::Hit hit = centre;
                    Vec3 d = dc;
                    if (n > 1) {
                        d = direction(x + (sx + 0.5) / n, y + (sy + 0.5) / n);
                        hit = impl_->trace(cam.position, d);
                        ++out.rays;
                    }
                    if (!hit.hit) {
                        for (int k = 0; k < 3; ++k) sum[k] += srgb_to_linear(bg[k] / 255.0);
                        continue;
                    }
                    const Vec3 p = add(cam.position, mul(d, hit.t));
                    sum = add(sum, mul(impl_->shade(hit, p, d, opt.shadows, out.rays), impl_->desc.exposure));
                }
            for (int k = 0; k < 3; ++k)
                px[3 * x + k] = static_cast<std::uint8_t>(std::lround(255.0 * srgb_encode(sum[k] / (n * n))));
        }
    }
    return out;
}

Rendered render_scene(const Scene& scene, const RenderOptions& opt) { return Renderer(scene).render(opt); }

}  // namespace chromasweep::render
