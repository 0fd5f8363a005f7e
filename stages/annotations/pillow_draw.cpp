// Pillow's filled shapes on an 8-bit ("L") image, as labelme's shape_to_mask
// draws them, written from Pillow 9.4's observable rules and checked against
// it pixel for pixel (scripts/check_labelme_pil.py). The arithmetic is
// Pillow's: integer vertices, edge slopes and crossings in C floats (this
// file is compiled without floating-point contraction), its two roundings.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "stages/annotations/annotations.hpp"

namespace chromasweep::annotations {
namespace {

// Python float -> C int as Pillow's bindings convert coordinates: truncation.
int truncated(double v) {
    if (!std::isfinite(v) || std::fabs(v) >= 2147483520.0)
        throw std::invalid_argument("shape coordinate " + std::to_string(v) + " is out of range");
    return static_cast<int>(v);
}

// Pillow's two roundings of a crossing: half away from zero, and half
// towards zero. For f >= 0 the half is added in float, for f < 0 to the
// double fabs(f): as its macros do.
int round_up(float f) {
    return f >= 0.0 ? static_cast<int>(std::floor(static_cast<double>(f + 0.5F)))
                    : -static_cast<int>(std::floor(std::fabs(static_cast<double>(f)) + 0.5));
}
int round_down(float f) {
    return f >= 0.0 ? static_cast<int>(std::ceil(static_cast<double>(f - 0.5F)))
                    : -static_cast<int>(std::ceil(std::fabs(static_cast<double>(f)) - 0.5));
}

class Canvas {
public:
    explicit Canvas(cv::Size size) : m_(size, CV_8UC1, cv::Scalar(0)) {}
    int rows() const { return m_.rows; }
    // A run of pixels x0..x1 inclusive on row y, ends in either order,
    // clipped to the image.
    void hline(int x0, int y, int x1) {
        if (y < 0 || y >= m_.rows) return;
        if (x0 > x1) std::swap(x0, x1);
        if (x0 < 0)
            x0 = 0;
        else if (x0 >= m_.cols)
            return;
        if (x1 < 0)
            return;
        else if (x1 >= m_.cols)
            x1 = m_.cols - 1;
        std::memset(m_.ptr<std::uint8_t>(y) + x0, 1, static_cast<std::size_t>(x1 - x0 + 1));
    }
    cv::Mat take() { return std::move(m_); }

private:
    cv::Mat m_;
};

struct Edge {
    int x0 = 0, y0 = 0;  // the first end as given
    int xmin = 0, ymin = 0, xmax = 0, ymax = 0;
    float dx = 0;  // x per row; 0 for a horizontal edge
};

Edge make_edge(int x0, int y0, int x1, int y1) {
    Edge e;
    e.xmin = std::min(x0, x1);
    e.xmax = std::max(x0, x1);
    e.ymin = std::min(y0, y1);
    e.ymax = std::max(y0, y1);
    e.dx = y0 == y1 ? 0.0f : static_cast<float>(x1 - x0) / static_cast<float>(y1 - y0);
    e.x0 = x0;
    e.y0 = y0;
    return e;
}

float crossing(const Edge& e, int y) { return static_cast<float>(y - e.y0) * e.dx + static_cast<float>(e.x0); }

// The scanline fill, as Pillow 9.4 has it (later releases changed the
// corner rule below). Horizontal edges are drawn as
// they are. On every row from the top vertex to the bottom one (row `ysize`
// included), each edge spanning the row gives its crossing; an edge's lower
// end counts twice (except on the last row). Where a sloped edge's crossing
// is a whole number and an earlier edge sloping the same way starts (or
// ends) on this row at the same crossing, "connect discontiguous corners":
// both edges' crossings on the next row (the previous on the last row)
// give a joined crossing (their minimum, or maximum + 1, by side and
// slope), which Pillow stores at the earlier edge's index in the edge table,
// wherever that falls among the row's crossings. Crossings sorted, pairs
// filled from the first rounded up to the second rounded down (reversed
// pairs fill too: Pillow's hline swaps them).
void fill_edges(Canvas& canvas, const std::vector<Edge>& edges) {
    if (edges.empty()) return;
    int ymin = canvas.rows() - 1, ymax = 0;
    std::vector<const Edge*> table;
    for (const Edge& e : edges) {
        ymin = std::min(ymin, e.ymin);
        ymax = std::max(ymax, e.ymax);
        if (e.ymin == e.ymax) {
            canvas.hline(e.xmin, e.ymin, e.xmax);
            continue;
        }
        table.push_back(&e);
    }
    ymin = std::max(ymin, 0);
    ymax = std::min(ymax, canvas.rows());
    std::vector<float> xx;
    xx.reserve(2 * table.size());
    for (int y = ymin; y <= ymax; ++y) {
        xx.clear();
        for (std::size_t i = 0; i < table.size(); ++i) {
            const Edge& cur = *table[i];
            if (y < cur.ymin || y > cur.ymax) continue;
            xx.push_back(crossing(cur, y));
            if (y == cur.ymax && y < ymax) {
                xx.push_back(xx.back());
            } else if (cur.dx != 0 && std::roundf(xx.back()) == xx.back()) {
                for (std::size_t k = 0; k < i; ++k) {
                    const Edge& other = *table[k];
                    if ((cur.dx > 0 && other.dx <= 0) || (cur.dx < 0 && other.dx >= 0)) continue;
                    const bool both_start = y == cur.ymin && y == other.ymin, both_end = y == cur.ymax && y == other.ymax;
                    if (!(both_start || both_end) || xx.back() != crossing(other, y)) continue;
                    const int next = y == ymax ? y - 1 : y + 1;
                    const float adjacent = crossing(cur, next), adjacent_other = crossing(other, next);
                    float joined;
                    if (y == cur.ymax)
                        joined = cur.dx > 0 ? std::max(adjacent, adjacent_other) + 1 : std::min(adjacent, adjacent_other) - 1;
                    else
                        joined = cur.dx > 0 ? std::min(adjacent, adjacent_other) : std::max(adjacent, adjacent_other) + 1;
                    // Pillow writes the joined crossing at the other edge's
                    // index in the edge table, not at its crossing's place:
                    // it lands on whatever crossing has that index this row
                    // (none yet if the row has fewer).
                    if (k < xx.size()) xx[k] = joined;
                    break;
                }
            }
        }
        std::sort(xx.begin(), xx.end());
        for (std::size_t i = 1; i < xx.size(); i += 2) canvas.hline(round_up(xx[i - 1]), y, round_down(xx[i]));
    }
}

void fill_polygon(Canvas& canvas, std::span<const cv::Point2d> points) {
    std::vector<cv::Point> p;
    for (const cv::Point2d& q : points) p.emplace_back(truncated(q.x), truncated(q.y));
    if (p.empty()) return;
    std::vector<Edge> edges;
    for (std::size_t i = 0; i + 1 < p.size(); ++i) edges.push_back(make_edge(p[i].x, p[i].y, p[i + 1].x, p[i + 1].y));
    if (p.back() != p.front()) edges.push_back(make_edge(p.back().x, p.back().y, p.front().x, p.front().y));
    fill_edges(canvas, edges);
}

void fill_rectangle(Canvas& canvas, int x0, int y0, int x1, int y1) {
    if (y0 > y1) std::swap(y0, y1);
    if (y0 < 0)
        y0 = 0;
    else if (y0 >= canvas.rows())
        return;
    if (y1 < 0) return;
    y1 = std::min(y1, canvas.rows());
    for (int y = y0; y <= y1; ++y) canvas.hline(x0, y, x1);
}

// Pillow's ellipse: a walk over one quarter of the ellipse with semi-axes
// a/2, b/2 in doubled coordinates (points (2x + a%2, 2y + b%2)), from (a, b%2)
// up to (a%2, b), each step to whichever of up, up-left and left (the last
// two only while x > 1) deviates least from a^2 y^2 + b^2 x^2 = a^2 b^2,
// ties to the earlier.
class Quarter {
public:
    Quarter(int a, int b) {
        if (a < 0 || b < 0) {
            finished_ = true;
            return;
        }
        a2_ = static_cast<std::int64_t>(a) * a;
        b2_ = static_cast<std::int64_t>(b) * b;
        a2b2_ = a2_ * b2_;
        cx_ = a;
        cy_ = b % 2;
        ex_ = a % 2;
        ey_ = b;
        limit_ = static_cast<std::int64_t>(a) + b + 4;
    }
    bool next(int& x, int& y) {
        if (finished_) return false;
        x = cx_;
        y = cy_;
        if (cx_ == ex_ && cy_ == ey_) {
            finished_ = true;
            return true;
        }
        if (--limit_ < 0) throw std::logic_error("ellipse walk did not reach its end");
        int nx = cx_, ny = cy_ + 2;
        std::int64_t best = delta(nx, ny);
        if (nx > 1) {
            const std::int64_t up_left = delta(cx_ - 2, cy_ + 2);
            if (best > up_left) {
                nx = cx_ - 2;
                ny = cy_ + 2;
                best = up_left;
            }
            const std::int64_t left = delta(cx_ - 2, cy_);
            if (best > left) {
                nx = cx_ - 2;
                ny = cy_;
            }
        }
        cx_ = nx;
        cy_ = ny;
        return true;
    }

private:
    std::int64_t delta(std::int64_t x, std::int64_t y) const {
        const std::int64_t d = a2_ * y * y + b2_ * x * x - a2b2_;
        return d < 0 ? -d : d;
    }
    std::int64_t a2_ = 0, b2_ = 0, a2b2_ = 0, limit_ = 0;
    int cx_ = 0, cy_ = 0, ex_ = 0, ey_ = 0;
    bool finished_ = false;
};

// The rows of the ring between the outer quarter and one `width` smaller
// (for a fill, width a + b: no inner quarter at all), mirrored into four
// quarters; segments in doubled coordinates.
void fill_ellipse(Canvas& canvas, int x0, int y0, int x1, int y1) {
    const std::int64_t a64 = std::int64_t{x1} - x0, b64 = std::int64_t{y1} - y0;
    if (a64 < 0 || b64 < 0) return;
    // Pillow's deviations are int64 sums of up to 2 a^2 b^2: beyond this they
    // overflow (and the walk takes (a + b) / 2 steps).
    if (a64 * b64 > 2000000000 || a64 > (1 << 26) || b64 > (1 << 26))
        throw std::invalid_argument("ellipse " + std::to_string(a64) + "x" + std::to_string(b64) + " is too large for Pillow's rule");
    const int a = static_cast<int>(a64), b = static_cast<int>(b64);
    const int width = a + b;
    if (width < 1) return;
    Quarter outer(a, b), inner(a - 2 * (width - 1), b - 2 * (width - 1));
    const int leftmost = a % 2;
    int pr = 0, py = 0;
    if (!outer.next(pr, py)) return;
    int pl = leftmost;
    auto span = [&](int l, int y, int r) { canvas.hline(x0 + (l + a) / 2, y0 + (y + b) / 2, x0 + (r + a) / 2); };
    for (bool finished = false; !finished;) {
        const int y = py, r = pr;
        int l = pl;
        int cx = 0, cy = 0;
        bool got;
        while ((got = outer.next(cx, cy)) && cy <= y) {
        }
        if (!got) {
            finished = true;
        } else {
            pr = cx;
            py = cy;
        }
        while ((got = inner.next(cx, cy)) && cy <= y) l = cx;
        pl = got ? cx : leftmost;
        const bool right_part = l > 0 || l < r;
        if (right_part && y > 0) span(l == 0 ? 2 : l, y, r);
        if (y > 0) span(-r, y, -l);
        if (right_part) span(l == 0 ? 2 : l, -y, r);
        span(-r, -y, -l);
    }
}

}  // namespace

cv::Mat pillow_shape_mask(ShapeType type, std::span<const cv::Point2d> points, cv::Size size) {
    if (size.width < 0 || size.height < 0) throw std::invalid_argument("pillow_shape_mask: negative image size");
    Canvas canvas(size);
    switch (type) {
        case ShapeType::polygon:
            if (points.size() < 3) throw std::invalid_argument("a polygon needs at least 3 points, this one has " + std::to_string(points.size()));
            fill_polygon(canvas, points);
            break;
        case ShapeType::rectangle:
            if (points.size() != 2) throw std::invalid_argument("a rectangle has 2 points (corners), this one has " + std::to_string(points.size()));
            fill_rectangle(canvas, truncated(points[0].x), truncated(points[0].y), truncated(points[1].x), truncated(points[1].y));
            break;
        case ShapeType::circle: {
            if (points.size() != 2)
                throw std::invalid_argument("a circle has 2 points (centre, a point on it), this one has " + std::to_string(points.size()));
            // labelme: d = math.sqrt((cx - px) ** 2 + (cy - py) ** 2), Python's ** being C's pow.
            const double cx = points[0].x, cy = points[0].y;
            const double d = std::sqrt(std::pow(cx - points[1].x, 2.0) + std::pow(cy - points[1].y, 2.0));
            fill_ellipse(canvas, truncated(cx - d), truncated(cy - d), truncated(cx + d), truncated(cy + d));
            break;
        }
    }
    return canvas.take();
}

}  // namespace chromasweep::annotations
