// Vector arithmetic on Vec3 and the pinhole camera's rays: the one
// definition the renderer traces with and the visual search follows.
// Thread-safety: values and pure functions.
#pragma once

#include <cmath>

#include "stages/render/scene.hpp"

namespace chromasweep::render {

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
// a / |a|; the zero vector stays zero.
inline Vec3 normalize(const Vec3& a) {
    const double n = std::sqrt(dot(a, a));
    return n > 0 ? mul(a, 1.0 / n) : a;
}

// A camera's frame: the viewer at `origin` looking along `fwd`, `right` and
// `up` spanning the image plane at distance 1, half-extents tx and ty.
struct Pinhole {
    Vec3 origin, fwd, right, up;
    double tx = 0, ty = 0;
    int w = 0, h = 0;

    explicit Pinhole(const Camera& c)
        : origin(c.position),
          fwd(normalize(sub(c.look_at, c.position))),
          right(normalize(cross(fwd, c.up))),
          up(cross(right, fwd)),
          tx(std::tan(c.hfov_deg * 3.14159265358979323846 / 360.0)),
          ty(tx * c.height / c.width),
          w(c.width),
          h(c.height) {}

    // The unit ray through image point (px, py): (0, 0) the top-left corner
    // of the image, (w, h) the bottom-right.
    Vec3 direction(double px, double py) const { return through(across(px), down(py)); }
    // direction()'s parts, for a renderer that makes each column's and each
    // row's once: the same operations in the same order, so the same bits.
    Vec3 across(double px) const { return mul(right, (2.0 * px / w - 1.0) * tx); }
    Vec3 down(double py) const { return mul(up, (1.0 - 2.0 * py / h) * ty); }
    Vec3 through(const Vec3& across_px, const Vec3& down_py) const { return normalize(add(fwd, add(across_px, down_py))); }
    // Through the centre of pixel (x, y).
    Vec3 pixel_ray(int x, int y) const { return direction(x + 0.5, y + 0.5); }
    // Whether p is inside the view frustum (at any distance in front).
    bool sees(const Vec3& p) const {
        const Vec3 d = sub(p, origin);
        const double z = dot(d, fwd);
        return z > 0 && std::abs(dot(d, right)) <= tx * z && std::abs(dot(d, up)) <= ty * z;
    }
};

}  // namespace chromasweep::render
