// The renderer against geometry worked out independently: analytic ray
// intersections in double precision for spheres, boxes, cylinders and the
// ground, and analytic shadows.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <tuple>

#include "stages/render/renderer.hpp"

namespace chromasweep::render {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Nearest t > 0 where o + t d meets the primitive, or inf.
double intersect(const Primitive& p, const Vec3& o, const Vec3& d) {
    switch (p.shape) {
        case Shape::Sphere: {
            const Vec3 oc = sub(o, p.position);
            const double b = dot(oc, d), c = dot(oc, oc) - p.size[0] * p.size[0], disc = b * b - c;
            if (disc < 0) return kInf;
            const double t = -b - std::sqrt(disc);
            return t > 0 ? t : kInf;
        }
        case Shape::Box: {
            const double a = -p.yaw_deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
            const Vec3 ol = sub(o, p.position);
            const Vec3 lo{c * ol[0] + s * ol[2], ol[1], -s * ol[0] + c * ol[2]}, ld{c * d[0] + s * d[2], d[1], -s * d[0] + c * d[2]};
            double t0 = 0, t1 = kInf;
            for (int k = 0; k < 3; ++k) {
                double ta = (-p.size[k] - lo[k]) / ld[k], tb = (p.size[k] - lo[k]) / ld[k];
                if (ta > tb) std::swap(ta, tb);
                t0 = std::max(t0, ta), t1 = std::min(t1, tb);
            }
            return t0 <= t1 && t0 > 0 ? t0 : kInf;
        }
        case Shape::Cylinder: {
            const double r = p.size[0], h = p.size[1];
            const double ox = o[0] - p.position[0], oz = o[2] - p.position[2];
            double best = kInf;
            const double A = d[0] * d[0] + d[2] * d[2], B = ox * d[0] + oz * d[2], C = ox * ox + oz * oz - r * r;
            if (A > 0 && B * B - A * C >= 0) {
                const double t = (-B - std::sqrt(B * B - A * C)) / A;
                const double y = o[1] + t * d[1] - p.position[1];
                if (t > 0 && std::abs(y) <= h) best = t;
            }
            for (double cap : {-h, h}) {
                const double t = (p.position[1] + cap - o[1]) / d[1];
                const double x = ox + t * d[0], z = oz + t * d[2];
                if (t > 0 && x * x + z * z <= r * r) best = std::min(best, t);
            }
            return best;
        }
        case Shape::Plane: {  // a square of half-extent size[0]
            const double t = (p.position[1] - o[1]) / d[1];
            const double x = o[0] + t * d[0] - p.position[0], z = o[2] + t * d[2] - p.position[2];
            return t > 0 && std::abs(x) <= p.size[0] && std::abs(z) <= p.size[0] ? t : kInf;
        }
    }
    return kInf;
}

Vec3 pixel_ray(const Camera& cam, double px, double py) {
    auto norm = [](Vec3 v) {
        const double n = std::sqrt(dot(v, v));
        return Vec3{v[0] / n, v[1] / n, v[2] / n};
    };
    const Vec3 f = norm(sub(cam.look_at, cam.position));
    const Vec3 r = norm({f[1] * cam.up[2] - f[2] * cam.up[1], f[2] * cam.up[0] - f[0] * cam.up[2], f[0] * cam.up[1] - f[1] * cam.up[0]});
    const Vec3 u{r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
    const double tx = std::tan(cam.hfov_deg * kPi / 360.0), ty = tx * cam.height / cam.width;
    const double x = (2 * px / cam.width - 1) * tx, y = (1 - 2 * py / cam.height) * ty;
    return norm({f[0] + x * r[0] + y * u[0], f[1] + x * r[1] + y * u[1], f[2] + x * r[2] + y * u[2]});
}

// The label the geometry says for each pixel centre.
cv::Mat analytic_labels(const Scene& s) {
    cv::Mat m(s.camera.height, s.camera.width, CV_8UC1);
    for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x) {
            const Vec3 d = pixel_ray(s.camera, x + 0.5, y + 0.5);
            double best = kInf;
            std::uint8_t label = 0;
            for (const Primitive& p : s.primitives) {
                const double t = intersect(p, s.camera.position, d);
                if (t < best) best = t, label = p.label;
            }
            m.at<std::uint8_t>(y, x) = label;
        }
    return m;
}

double iou(const cv::Mat& a, const cv::Mat& b, std::uint8_t label) {
    int inter = 0, uni = 0;
    for (int i = 0; i < a.rows * a.cols; ++i) {
        const bool x = a.data[i] == label, y = b.data[i] == label;
        inter += x && y;
        uni += x || y;
    }
    return uni ? static_cast<double>(inter) / uni : 1.0;
}

Scene base_scene(int w = 320, int h = 256) {
    Scene s;
    s.camera.width = w;
    s.camera.height = h;
    s.camera.position = {0, 1, -3};
    s.camera.look_at = {0, 0.4, 0};
    Primitive ground;
    ground.shape = Shape::Plane;
    ground.size = {50, 0, 0};
    ground.label = 0;
    s.primitives.push_back(ground);
    s.lights.push_back({LightKind::Directional, {0.3, -1, 0.2}, 2.0});
    return s;
}

Primitive object(Shape shape, Vec3 pos, Vec3 size, std::uint8_t label, double yaw = 0) {
    Primitive p;
    p.shape = shape;
    p.position = pos;
    p.size = size;
    p.yaw_deg = yaw;
    p.label = label;
    return p;
}

TEST(Renderer, SphereMaskMatchesItsAnalyticProjectionFromSeveralPoses) {
    for (const Vec3 cam : {Vec3{0, 1, -3}, Vec3{2, 1, -2.2}, Vec3{-1.5, 1.6, -1.2}, Vec3{0.3, 0.5, -1.0}}) {
        Scene s = base_scene();
        s.camera.position = cam;
        s.camera.look_at = {0, 0.35, 0};
        s.primitives.push_back(object(Shape::Sphere, {0, 0.35, 0}, {0.35, 0, 0}, 7));
        const Rendered r = render_scene(s);
        EXPECT_GE(iou(r.image.labels, analytic_labels(s), 7), 0.99) << cam[0] << "," << cam[1] << "," << cam[2];
    }
}

TEST(Renderer, BoxAndCylinderSilhouettesMatchTheirAnalyticShapes) {
    for (const double yaw : {0.0, 30.0, 63.0}) {
        Scene s = base_scene();
        s.primitives.push_back(object(Shape::Box, {-0.6, 0.3, 0.2}, {0.3, 0.3, 0.3}, 3, yaw));
        s.primitives.push_back(object(Shape::Cylinder, {0.6, 0.35, 0.1}, {0.25, 0.35, 0}, 9));
        const Rendered r = render_scene(s);
        const cv::Mat want = analytic_labels(s);
        EXPECT_GE(iou(r.image.labels, want, 3), 0.99) << "box, yaw " << yaw;
        EXPECT_GE(iou(r.image.labels, want, 9), 0.99) << "cylinder";
    }
}

TEST(Renderer, EveryLabelledPixelIsTheObjectTheGeometrySays) {
    Scene s = base_scene(400, 320);
    for (int i = 0; i < 12; ++i) {
        const double a = 2 * kPi * i / 12;
        const Shape shape = i % 3 == 0 ? Shape::Sphere : i % 3 == 1 ? Shape::Box : Shape::Cylinder;
        s.primitives.push_back(object(shape, {2 * std::cos(a), 0.3, 2 * std::sin(a)}, {0.3, 0.3, 0.3}, static_cast<std::uint8_t>(i + 1), 15.0 * i));
    }
    s.camera.position = {0, 1, -2.9};
    s.camera.look_at = {0, 0.3, 0};
    const Rendered r = render_scene(s);
    const cv::Mat want = analytic_labels(s);
    int differ = 0, labelled = 0;
    for (int i = 0; i < want.rows * want.cols; ++i) {
        differ += want.data[i] != r.image.labels.data[i];
        labelled += want.data[i] != 0;
    }
    EXPECT_GT(labelled, 1000);
    // Only pixel centres within float rounding of a silhouette may disagree.
    EXPECT_LE(differ, labelled / 200) << differ << " of " << labelled;
}

TEST(Renderer, ShadowFallsWhereTheGeometryPutsIt) {
    Scene s = base_scene();
    s.ambient = 0.1;
    s.lights = {{LightKind::Directional, {0.4, -1.0, 0.3}, 2.0}};
    s.primitives.push_back(object(Shape::Sphere, {0, 0.6, -1.2}, {0.3, 0, 0}, 5));
    const Rendered r = render_scene(s);
    // A ground pixel is in shadow when the ray from its point towards the light meets the sphere.
    const Vec3 to_light = [&] {
        const Vec3 l = s.lights[0].vector;
        const double n = std::sqrt(dot(l, l));
        return Vec3{-l[0] / n, -l[1] / n, -l[2] / n};
    }();
    int agree = 0, ground = 0, shadowed = 0;
    for (int y = 0; y < s.camera.height; ++y)
        for (int x = 0; x < s.camera.width; ++x) {
            if (r.image.labels.at<std::uint8_t>(y, x) != 0) continue;
            const Vec3 d = pixel_ray(s.camera, x + 0.5, y + 0.5);
            const double t = intersect(s.primitives[0], s.camera.position, d);
            if (!std::isfinite(t)) continue;
            const Vec3 q{s.camera.position[0] + t * d[0], 1e-6, s.camera.position[2] + t * d[2]};
            const bool in_shadow = std::isfinite(intersect(s.primitives[1], q, to_light));
            const bool dark = r.image.rgb.at<cv::Vec3b>(y, x)[1] < 140;  // lit ground ~200, shadowed ~90
            ++ground;
            shadowed += in_shadow;
            agree += in_shadow == dark;
        }
    EXPECT_GT(shadowed, 200);
    EXPECT_GE(static_cast<double>(agree) / ground, 0.995) << agree << " of " << ground;
}

TEST(Renderer, RenderingTwiceIsByteIdentical) {
    Scene s = base_scene();
    s.primitives.push_back(object(Shape::Sphere, {0, 0.35, 0}, {0.35, 0, 0}, 2));
    s.lights.push_back({LightKind::Point, {1, 10, -1}, 150.0});
    RenderOptions o;
    o.supersample = 2;
    const Rendered a = render_scene(s, o), b = render_scene(s, o);
    EXPECT_EQ(cv::norm(a.image.rgb, b.image.rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.image.labels, b.image.labels, cv::NORM_INF), 0.0);
}

// Rendering flushes denormals on its threads, the caller's among them, and
// hands the caller's floating-point mode back: what the calling thread
// computes next is what it would have computed had it not rendered.
TEST(Renderer, LeavesTheCallersDenormalsAsTheyWere) {
    Scene s = base_scene();
    s.primitives.push_back(object(Shape::Sphere, {0, 0.35, 0}, {0.35, 0, 0}, 2));
    s.lights.push_back({LightKind::Point, {1, 10, -1}, 150.0});
    volatile double tiny = std::numeric_limits<double>::min();
    const double before = tiny / 4;  // a denormal, as IEEE arithmetic makes it
    ASSERT_GT(before, 0.0);
    const unsigned csr = _mm_getcsr();
    RenderOptions o;
    o.threads = 2;
    const Rendered r = render_scene(s, o);
    EXPECT_GT(cv::countNonZero(r.image.labels == 2), 100);
    EXPECT_EQ(_mm_getcsr() & (_MM_FLUSH_ZERO_MASK | _MM_DENORMALS_ZERO_MASK), csr & (_MM_FLUSH_ZERO_MASK | _MM_DENORMALS_ZERO_MASK));
    EXPECT_EQ(tiny / 4, before) << "a denormal flushed to zero after a render";
}

TEST(Renderer, TwoThreadsGiveTheSameBytesAsOne) {
    Scene s = base_scene();
    s.camera.width = 203, s.camera.height = 97;  // bands and tiles that do not divide the image
    s.primitives.push_back(object(Shape::Cylinder, {0.2, 0.3, 0}, {0.3, 0.3, 0}, 4));
    s.primitives.push_back(object(Shape::Box, {-0.7, 0.2, 0.4}, {0.2, 0.2, 0.2}, 5));
    s.lights.push_back({LightKind::Point, {2, 8, -1}, 90.0});
    s.lights.push_back({LightKind::Directional, {0.3, -1, 0.2}, 0.7});
    RenderOptions one, two;
    one.supersample = two.supersample = 3;
    one.depth = two.depth = true;
    two.threads = 2;
    const Renderer r(s);
    const Rendered a = r.render(one), b = r.render(two);
    EXPECT_EQ(cv::norm(a.image.rgb, b.image.rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.image.labels, b.image.labels, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
    EXPECT_EQ(a.rays, b.rays);
    EXPECT_GT(cv::countNonZero(a.image.labels == 4), 100);
}

TEST(SrgbEncoder, AgreesWithRoundingTheSrgbCurveEverywhere) {
    auto reference = [](double v) {
        v = std::clamp(v, 0.0, 1.0);
        const double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
        return static_cast<int>(std::lround(255.0 * e));
    };
    const SrgbEncoder& enc = SrgbEncoder::instance();
    for (int i = -1000; i <= 1001000; ++i) {  // a grid over [-0.001, 1.001]
        const double v = i * 1e-6;
        ASSERT_EQ(enc(v), reference(v)) << v;
    }
    // Either side of every step of the byte, to the ulp.
    for (int k = 0; k < 255; ++k) {
        double lo = 0, hi = 1;
        while (std::nextafter(lo, 1.0) < hi) {
            const double mid = lo + (hi - lo) / 2;
            (reference(mid) <= k ? lo : hi) = mid;
        }
        EXPECT_EQ(enc(lo), reference(lo)) << k;
        EXPECT_EQ(enc(hi), reference(hi)) << k;
        EXPECT_EQ(enc(hi), k + 1);
    }
    EXPECT_EQ(enc(-5.0), 0);
    EXPECT_EQ(enc(7.0), 255);
}

TEST(Renderer, GlossyMaterialAddsAHighlightAndDepthIsTheHitDistance) {
    Scene s = base_scene();
    s.lights = {{LightKind::Directional, {0, -0.3, 1}, 2.0}};
    Primitive matte = object(Shape::Sphere, {-0.5, 0.3, 0}, {0.3, 0, 0}, 1);
    Primitive glossy = object(Shape::Sphere, {0.5, 0.3, 0}, {0.3, 0, 0}, 2);
    matte.material.srgb = glossy.material.srgb = {60, 60, 200};
    glossy.material.specular = 0.8;
    s.primitives.push_back(matte);
    s.primitives.push_back(glossy);
    RenderOptions o;
    o.depth = true;
    const Rendered r = render_scene(s, o);
    auto brightest = [&](std::uint8_t label) {
        int best = 0;
        for (int i = 0; i < r.image.labels.rows * r.image.labels.cols; ++i)
            if (r.image.labels.data[i] == label) best = std::max(best, int(r.image.rgb.data[3 * i]));
        return best;
    };
    EXPECT_GT(brightest(2), brightest(1) + 60);
    const int cx = s.camera.width / 2, cy = s.camera.height * 3 / 4;
    const Vec3 d = pixel_ray(s.camera, cx + 0.5, cy + 0.5);
    const double t = intersect(s.primitives[0], s.camera.position, d);
    EXPECT_NEAR(r.depth.at<float>(cy, cx), t, 1e-3 * t);
}

}  // namespace
}  // namespace chromasweep::render

#include "stages/render/study_scene.hpp"

namespace chromasweep::render {
namespace {

TEST(StudyScene, EveryCameraFacesItsNearestObjectFromOneMetre) {
    for (int cam = 0; cam < kStudyCameras; ++cam) {
        StudySceneParams p;
        p.camera = cam;
        p.width = 160;
        p.height = 128;
        const Scene s = study_scene(p);
        const Primitive& nearest = s.primitives[static_cast<std::size_t>(cam) + 1];
        const double dx = s.camera.position[0] - nearest.position[0], dz = s.camera.position[2] - nearest.position[2];
        EXPECT_NEAR(std::sqrt(dx * dx + dz * dz), 1.0, 1e-9);
        EXPECT_EQ(s.camera.position[1], 1.0);
        const Rendered r = render_scene(s);
        EXPECT_EQ(r.image.labels.at<std::uint8_t>(64, 80), nearest.label) << "camera " << cam;
    }
}

TEST(StudyScene, TwelveObjectsWithTheTwelveLabelsOnTheTwoMetreCircle) {
    for (StudyShape shape : {StudyShape::Sphere, StudyShape::Cylinder, StudyShape::Cube}) {
        StudySceneParams p;
        p.shape = shape;
        const Scene s = study_scene(p);
        ASSERT_EQ(s.primitives.size(), 13u);
        std::set<int> labels;
        for (std::size_t i = 1; i < s.primitives.size(); ++i) {
            labels.insert(s.primitives[i].label);
            EXPECT_NEAR(std::hypot(s.primitives[i].position[0], s.primitives[i].position[2]), 2.0, 1e-9);
        }
        EXPECT_EQ(labels.size(), 12u);
        EXPECT_EQ(*labels.begin(), 1);
        EXPECT_EQ(*labels.rbegin(), 12);
    }
}

// The study's point-light arc has 5 positions in pi/6 steps within
// [-pi/3, pi/3] from the zenith, turned 6 times: its middle position is the
// zenith whatever the turn, so 4 intensities x 5 of its 6 turns repeat.
TEST(StudyScene, The132LightingsRepeatOnlyAtTheZenithAndOutOfRangeIsRejected) {
    std::set<std::tuple<int, double, double, double, double>> seen;
    int directional = 0;
    for (int i = 0; i < kStudyLightings; ++i) {
        const Light l = study_lighting(i);
        directional += l.kind == LightKind::Directional;
        if (l.kind == LightKind::Point) {
            EXPECT_NEAR(std::sqrt(dot(l.vector, l.vector)), 10.0, 1e-9);
        }
        const bool zenith = l.kind == LightKind::Point && std::abs(l.vector[1] - 10.0) < 1e-9;
        const bool fresh = seen.insert({static_cast<int>(l.kind), std::round(l.vector[0] * 1e6), std::round(l.vector[1] * 1e6), std::round(l.vector[2] * 1e6), l.intensity}).second;
        EXPECT_TRUE(fresh || zenith) << "lighting " << i << " repeats another away from the zenith";
    }
    EXPECT_EQ(directional, 12);
    EXPECT_EQ(seen.size(), 12u + 4u * (4u * 6u + 1u));  // 112 distinct
    EXPECT_THROW(study_lighting(132), std::out_of_range);
    EXPECT_THROW(study_lighting(-1), std::out_of_range);
    StudySceneParams bad;
    bad.camera = 12;
    EXPECT_THROW(study_scene(bad), std::out_of_range);
}

}  // namespace
}  // namespace chromasweep::render

#include "stages/render/study_render.hpp"

namespace chromasweep::render {
namespace {

// FNV-1a over an image's colour and label bytes: pins a render's exact bits.
std::uint64_t image_hash(const Rendered& r) {
    std::uint64_t h = 1469598103934665603ull;
    for (const cv::Mat* m : {&r.image.rgb, &r.image.labels})
        for (int y = 0; y < m->rows; ++y)
            for (int x = 0; x < m->cols * m->channels(); ++x) h = (h ^ m->ptr<std::uint8_t>(y)[x]) * 1099511628211ull;
    return h;
}

StudySceneParams small_study(StudyShape shape, int camera, int lighting, StudyMaterial material = StudyMaterial::Mixed) {
    StudySceneParams p;
    p.shape = shape;
    p.camera = camera;
    p.lighting = lighting;
    p.material = material;
    p.width = 160;
    p.height = 128;
    return p;
}

// A camera's centre hits, traced on a scene of other materials under another
// light, give a render the same bits as tracing them itself; and the bits are
// those the renderer made before it kept centre hits at all (the hashes were
// taken from the build before, whose PNGs of these renders are byte-identical
// to this build's).
TEST(Renderer, CentreHitsTracedUnderAnotherLightAndMaterialGiveTheSameBits) {
    const std::pair<StudyShape, std::uint64_t> expected[] = {
        {StudyShape::Sphere, 0x804865b17b2966d4ull}, {StudyShape::Cylinder, 0xeb06edaa0b87340bull}, {StudyShape::Cube, 0x12e61055e9e2c704ull}};
    for (const auto& [shape, hash] : expected) {
        const Scene scene = study_scene(small_study(shape, 4, 40));
        const Scene other = study_scene(small_study(shape, 4, 3, StudyMaterial::Glossy));
        const Renderer mine(scene), theirs(other);
        const CentreHits hits = theirs.centre_hits(other.camera, 2);
        for (int n : {1, 2}) {
            RenderOptions o;
            o.supersample = n;
            o.depth = true;
            const Rendered traced = render_scene(scene, o), given = mine.render(scene.camera, scene.lights, hits, o);
            EXPECT_EQ(cv::norm(traced.image.rgb, given.image.rgb, cv::NORM_INF), 0.0) << static_cast<int>(shape) << " n=" << n;
            EXPECT_EQ(cv::norm(traced.image.labels, given.image.labels, cv::NORM_INF), 0.0);
            EXPECT_EQ(cv::norm(traced.depth, given.depth, cv::NORM_INF), 0.0);
            EXPECT_EQ(traced.rays, given.rays);
            if (n == 1) {
                EXPECT_EQ(image_hash(traced), hash) << "shape " << static_cast<int>(shape) << ": 0x" << std::hex << image_hash(traced);
            }
        }
    }
}

// The bytes of the build before centre hits, at a size whose edge tiles are
// partial, under a directional light (its direction made once a tile) and a
// point light, at 1 and 3 x 3 samples (sample packets share the normal cache),
// on 2 threads, depth included: `render --study` of that build and of this
// one wrote byte-identical PNGs and depth files for all twelve.
TEST(Renderer, StudyRendersKeepTheBytesOfTheRendererBeforeCentreHits) {
    const std::uint64_t expected[3][2][2] = {{{0x3d01163b600ff269ull, 0x3978bb0dae3a2e90ull}, {0xb389bec891cdb7e6ull, 0x6c23e1fc9b681ee4ull}}, {{0x440d7bbdefbfb1d8ull, 0x48895dd62ec31adcull}, {0xead20830964b9adull, 0x28904f7686c2a146ull}}, {{0xf4ae1b8704382d93ull, 0x4cdc58f282af16dcull}, {0x7065e3530471baa9ull, 0xeaff93598c9ea547ull}}};
    const StudyShape shapes[3] = {StudyShape::Sphere, StudyShape::Cylinder, StudyShape::Cube};
    for (int s = 0; s < 3; ++s)
        for (int l = 0; l < 2; ++l)
            for (int k = 0; k < 2; ++k) {
                StudySceneParams p = small_study(shapes[s], 7, l == 0 ? 5 : 100);
                p.width = 161, p.height = 127;
                RenderOptions o;
                o.supersample = k == 0 ? 1 : 3;
                o.threads = 2;
                o.depth = true;
                const Rendered r = render_scene(study_scene(p), o);
                std::uint64_t h = image_hash(r);
                for (int y = 0; y < r.depth.rows; ++y)
                    for (int x = 0; x < r.depth.cols * 4; ++x) h = (h ^ r.depth.ptr<std::uint8_t>(y)[x]) * 1099511628211ull;
                EXPECT_EQ(h, expected[s][l][k]) << "shape " << s << ", lighting " << p.lighting << ", n=" << o.supersample << ": 0x" << std::hex << h;
            }
}

TEST(Renderer, CentreHitsOfOtherObjectsAnotherCameraOrBuildAreRefused) {
    const Scene sphere = study_scene(small_study(StudyShape::Sphere, 0, 0));
    const Scene cube = study_scene(small_study(StudyShape::Cube, 0, 0));
    const Scene turned = study_scene(small_study(StudyShape::Sphere, 1, 0));
    const Renderer r(sphere), medium(sphere, BuildQuality::Medium);
    EXPECT_THROW((void)r.render(sphere.camera, sphere.lights, Renderer(cube).centre_hits(cube.camera)), std::invalid_argument);
    EXPECT_THROW((void)r.render(sphere.camera, sphere.lights, r.centre_hits(turned.camera)), std::invalid_argument);
    Camera larger = sphere.camera;
    larger.width = 200;
    EXPECT_THROW((void)r.render(sphere.camera, sphere.lights, r.centre_hits(larger)), std::invalid_argument);
    EXPECT_THROW((void)r.render(sphere.camera, sphere.lights, medium.centre_hits(sphere.camera)), std::invalid_argument);
    EXPECT_THROW((void)r.render(sphere.camera, sphere.lights, CentreHits{}), std::invalid_argument);
    EXPECT_NO_THROW((void)r.render(sphere.camera, sphere.lights, r.centre_hits(sphere.camera)));
}

// A scene rendered with every shadow ray traced, and with only those its
// bounds cannot clear (RenderOptions::bound_shadow_rays), from one trace of
// its centre rays.
struct BothWays {
    Rendered all, bounded;
};
BothWays render_both_ways(const Scene& s) {
    const Renderer r(s);
    const CentreHits hits = r.centre_hits(s.camera);
    RenderOptions every;
    every.bound_shadow_rays = false;
    return {r.render(s.camera, s.lights, hits, every), r.render(s.camera, s.lights, hits, {})};
}

// The shadow rays' bounds change no pixel: every shape and camera of the
// study under directional lights and point lights of every height and
// intensity, at a size whose edge tiles are partial, with every shadow ray
// traced and with only those the bounds cannot clear; and they clear most.
TEST(Renderer, ShadowRaysClearedByTheirBoundsChangeNoPixel) {
    std::uint64_t cast = 0, traced = 0;
    for (StudyShape shape : {StudyShape::Sphere, StudyShape::Cylinder, StudyShape::Cube})
        for (int camera = 0; camera < kStudyCameras; ++camera)
            for (int lighting : {0, 5, 11, 12, 23, 40, 47, 71, 100, 131}) {
                StudySceneParams p = small_study(shape, camera, lighting);
                p.width = 161, p.height = 127;
                const auto [all, bounded] = render_both_ways(study_scene(p));
                ASSERT_EQ(image_hash(bounded), image_hash(all)) << "shape " << static_cast<int>(shape) << ", camera " << camera << ", lighting " << lighting;
                EXPECT_EQ(bounded.rays, all.rays);
                // One sample a pixel: one centre ray each, the rest shadow rays.
                const std::uint64_t shadow_rays = all.rays - static_cast<std::uint64_t>(p.width) * p.height;
                EXPECT_EQ(all.shadow_rays_traced, shadow_rays);
                EXPECT_LE(bounded.shadow_rays_traced, shadow_rays);
                cast += shadow_rays, traced += bounded.shadow_rays_traced;
            }
    EXPECT_GT(cast, 0u);
    EXPECT_LT(traced, cast / 2) << traced << " of " << cast << " shadow rays traced";
}

// A plane the shadow rays cross is never taken for one they stay above: a
// square floating between the ground and the light (a point light, then a
// directional one, then a point light below a ceiling) casts its shadow with
// the bounds as without them, and the shadow is there.
TEST(Renderer, ShadowsOfPlanesAndOfObjectsUnderACeilingSurviveTheBounds) {
    for (int variant = 0; variant < 3; ++variant) {
        Scene s = base_scene(161, 127);
        Primitive square;
        square.shape = Shape::Plane;
        square.size = {0.3, 0, 0};
        square.position = {0, variant == 2 ? 2.5 : 0.6, 0};  // a ceiling above the light in the third
        square.label = 4;
        s.primitives.push_back(square);
        s.primitives.push_back(object(Shape::Sphere, {0.6, 0.25, -0.4}, {0.25, 0, 0}, 5));
        s.lights = {variant == 1 ? Light{LightKind::Directional, {0.2, -1, 0.1}, 2.0} : Light{LightKind::Point, {0.1, 2.0, 0.1}, 8.0}};
        const auto [all, bounded] = render_both_ways(s);
        RenderOptions none;
        none.shadows = false;
        const Rendered unshadowed = render_scene(s, none);
        EXPECT_EQ(image_hash(bounded), image_hash(all)) << "variant " << variant;
        EXPECT_GT(cv::norm(bounded.image.rgb, unshadowed.image.rgb, cv::NORM_L1), 1000.0) << "variant " << variant << ": no shadow to check";
        EXPECT_LT(bounded.shadow_rays_traced, all.shadow_rays_traced) << "variant " << variant;
    }
}

// The two ends of a shadow ray the bounds must not misjudge: a ray to a point
// light ends near it, not at it (2e-4 short of it, from 1e-4 off its surface),
// so a light just above the ground under a ceiling lights the same pixels; and
// a surface point within 2e-4 of its light has no ray to trace, which shading
// takes as shadowed, with the bounds as without them.
TEST(Renderer, ShadowRaysEndingNearTheirLightAreJudgedAsEmbreeWould) {
    struct Case {
        Vec3 light, camera, look_at;
        bool ceiling;
    };
    for (const Case& c : {Case{{10, 5e-5, 0}, {0, 0.25, -3}, {2, 0.1, 0}, true}, Case{{10, 8e-5, 0}, {0, 0.25, -3}, {2, 0.1, 0}, true},
                          Case{{0, 1.5e-4, 0}, {0, 1e-3, -1e-3}, {0, 0, 0}, false}}) {
        Scene s = base_scene(161, 127);
        s.camera.position = c.camera, s.camera.look_at = c.look_at;
        if (c.ceiling) {
            Primitive ceiling = s.primitives[0];
            ceiling.position = {0, 0.5, 0};
            s.primitives.push_back(ceiling);
        }
        s.lights = {Light{LightKind::Point, c.light, 50.0}};
        const auto [all, bounded] = render_both_ways(s);
        EXPECT_EQ(image_hash(bounded), image_hash(all)) << "light at height " << c.light[1];
    }
}

// The study's renders of one shape and camera trace its centre rays once and
// make the bits a render of their own makes; the memo keeps within its bytes.
TEST(StudyRender, LightingsOfOneCameraShareItsCentreRaysAndMakeTheSameBits) {
    clear_study_memo();
    const StudyMemoCounts before = study_memo_counts();
    EXPECT_EQ(before.entries, 0u);
    StudyRenderParams p;
    p.scene = small_study(StudyShape::Cylinder, 7, 0);
    for (int lighting : {0, 20, 131}) {
        p.scene.lighting = lighting;
        const LabelledImage memo = render_study(p);
        const Rendered own = render_scene(study_scene(p.scene));
        EXPECT_EQ(cv::norm(memo.rgb, own.image.rgb, cv::NORM_INF), 0.0) << "lighting " << lighting;
        EXPECT_EQ(cv::norm(memo.labels, own.image.labels, cv::NORM_INF), 0.0);
    }
    p.scene.material = StudyMaterial::Matte;  // other materials, the same objects: shared too
    (void)render_study(p);
    StudyMemoCounts after = study_memo_counts();
    EXPECT_EQ(after.traced - before.traced, 1u);
    EXPECT_EQ(after.reused - before.reused, 3u);
    EXPECT_EQ(after.entries, 1u);
    EXPECT_EQ(after.bytes, 160u * 128u * 18u);
    // At the study's size two cameras' hits are kept, the least recently used dropped.
    p.scene.width = 1280, p.scene.height = 1024;
    for (int camera : {0, 1, 2, 1}) {
        p.scene.camera = camera;
        (void)render_study(p);
        after = study_memo_counts();
        EXPECT_LE(after.bytes, kStudyMemoBytes);
    }
    EXPECT_EQ(after.entries, 2u);
    EXPECT_EQ(after.traced - before.traced, 4u);  // cameras 0, 1, 2; the 160x128 entry dropped, 1 still kept
    EXPECT_EQ(after.reused - before.reused, 4u);
    clear_study_memo();
    EXPECT_EQ(study_memo_counts().bytes, 0u);
}

// Every camera and lighting of a shape and material renders with one
// Renderer (its Embree BVH built once), the bits a Renderer of its own makes;
// and the Renderers it keeps leave the process all its threads (a kept Embree
// device made with "threads=1" limited TBB to one thread while it lived, so
// the executor ran one job at a time).
TEST(StudyRender, ShapesAndMaterialsKeepTheirRendererAndTheProcessItsThreads) {
    clear_study_memo();
    const std::size_t threads = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
    const StudyMemoCounts before = study_memo_counts();
    StudyRenderParams p;
    const std::tuple<StudyShape, StudyMaterial, int, int> renders[] = {
        {StudyShape::Cylinder, StudyMaterial::Mixed, 7, 0},  {StudyShape::Cylinder, StudyMaterial::Mixed, 3, 100},
        {StudyShape::Cylinder, StudyMaterial::Matte, 3, 100}, {StudyShape::Cube, StudyMaterial::Mixed, 0, 11},
        {StudyShape::Cylinder, StudyMaterial::Mixed, 11, 57}};
    for (const auto& [shape, material, camera, lighting] : renders) {
        p.scene = small_study(shape, camera, lighting, material);
        const LabelledImage memo = render_study(p);
        const Rendered own = render_scene(study_scene(p.scene));
        EXPECT_EQ(cv::norm(memo.rgb, own.image.rgb, cv::NORM_INF), 0.0) << "camera " << camera << ", lighting " << lighting;
        EXPECT_EQ(cv::norm(memo.labels, own.image.labels, cv::NORM_INF), 0.0);
        EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), threads);
    }
    const StudyMemoCounts after = study_memo_counts();
    EXPECT_EQ(after.renderers_built - before.renderers_built, 3u);  // cylinder mixed, cylinder matte, cube mixed
    EXPECT_EQ(after.renderers_reused - before.renderers_reused, 2u);
    EXPECT_EQ(after.renderers, 3u);
    clear_study_memo();
    EXPECT_EQ(study_memo_counts().renderers, 0u);
}

}  // namespace
}  // namespace chromasweep::render
