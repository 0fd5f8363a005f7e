// Run-length masks by pycocotools' maskApi rules (see annotations.hpp).
// Written from the documented behaviour; the arithmetic follows maskApi's
// types where they decide a result (the scaled vertices and the traced
// boundary are C ints, the way back is in doubles).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "stages/annotations/annotations.hpp"

namespace chromasweep::annotations {
namespace {

std::uint64_t area_of(int h, int w) {
    if (h < 0 || w < 0) throw std::invalid_argument("RLE: negative size " + std::to_string(h) + "x" + std::to_string(w));
    const std::uint64_t n = static_cast<std::uint64_t>(h) * static_cast<std::uint64_t>(w);
    if (n > 0xffffffffu) throw std::invalid_argument("RLE: more than 2^32 pixels");
    return n;
}

std::uint64_t sum_of(const std::vector<std::uint32_t>& counts) {
    std::uint64_t s = 0;
    for (std::uint32_t c : counts) s += c;
    return s;
}

// maskApi scales vertices by 5 and rounds with (int)(5 * v + .5): C's
// truncation, so -0.3 goes to 0, not -1.
int scaled(double v) {
    const double s = 5.0 * v + 0.5;
    if (!std::isfinite(s) || std::fabs(s) > 1.0e9) throw std::invalid_argument("polygon: vertex coordinate " + std::to_string(v) + " out of range");
    return static_cast<int>(s);
}

}  // namespace

Rle rle_from_polygon(std::span<const double> xy, int h, int w) {
    const std::uint64_t n_pixels = area_of(h, w);
    if (xy.empty() || xy.size() % 2 != 0)
        throw std::invalid_argument("polygon: " + std::to_string(xy.size()) + " coordinates; a polygon has an even number, at least 2");
    constexpr double kScale = 5.0;
    const std::size_t k = xy.size() / 2;
    std::vector<int> vx(k + 1), vy(k + 1);
    for (std::size_t j = 0; j < k; ++j) {
        vx[j] = scaled(xy[2 * j]);
        vy[j] = scaled(xy[2 * j + 1]);
    }
    vx[k] = vx[0];
    vy[k] = vy[0];
    std::uint64_t trace_length = 0;
    for (std::size_t j = 0; j < k; ++j)
        trace_length += static_cast<std::uint64_t>(std::max(std::abs(vx[j] - vx[j + 1]), std::abs(vy[j] - vy[j + 1]))) + 1;
    if (trace_length > (std::uint64_t{1} << 28))
        throw std::invalid_argument("polygon: the outline is too long to trace (coordinates far outside any image?)");

    // The boundary, densely: every step of the longer axis of each edge, the
    // other coordinate interpolated from the edge's end with the smaller
    // value of that axis (so an edge gives the same points either way),
    // emitted in the edge's own direction.
    std::vector<int> u, v;
    for (std::size_t j = 0; j < k; ++j) {
        const int xs = vx[j], xe = vx[j + 1], ys = vy[j], ye = vy[j + 1];
        const int dx = std::abs(xe - xs), dy = std::abs(ye - ys);
        if (dx == 0 && dy == 0) {
            // A repeated vertex: one point, whose row is never read (its
            // neighbours share its column). maskApi divides 0 by 0 here.
            u.push_back(xs);
            v.push_back(ys);
            continue;
        }
        const bool along_x = dx >= dy;
        const bool reversed = along_x ? xs > xe : ys > ye;
        const int bx = reversed ? xe : xs, by = reversed ? ye : ys;  // the base end
        const int ex = reversed ? xs : xe, ey = reversed ? ys : ye;
        if (along_x) {
            const double slope = static_cast<double>(ey - by) / dx;
            for (int d = 0; d <= dx; ++d) {
                const int t = reversed ? dx - d : d;
                u.push_back(t + bx);
                v.push_back(static_cast<int>(by + slope * t + .5));
            }
        } else {
            const double slope = static_cast<double>(ex - bx) / dy;
            for (int d = 0; d <= dy; ++d) {
                const int t = reversed ? dy - d : d;
                v.push_back(t + by);
                u.push_back(static_cast<int>(bx + slope * t + .5));
            }
        }
    }

    // Back to pixels: a change of scaled column between 5c+2 and 5c+3 is the
    // boundary of pixel column c; its row is the upper of the two points',
    // mapped the same way and rounded up.
    std::vector<std::uint64_t> positions;
    for (std::size_t j = 1; j < u.size(); ++j) {
        if (u[j] == u[j - 1]) continue;
        double xd = u[j] < u[j - 1] ? u[j] : u[j] - 1;
        xd = (xd + .5) / kScale - .5;
        if (std::floor(xd) != xd || xd < 0 || xd > w - 1) continue;
        double yd = v[j] < v[j - 1] ? v[j] : v[j - 1];
        yd = (yd + .5) / kScale - .5;
        if (yd < 0)
            yd = 0;
        else if (yd > h)
            yd = h;
        yd = std::ceil(yd);
        positions.push_back(static_cast<std::uint64_t>(xd) * static_cast<std::uint64_t>(h) + static_cast<std::uint64_t>(yd));
    }
    positions.push_back(n_pixels);
    std::sort(positions.begin(), positions.end());

    // Gaps between successive boundary positions are the runs; a zero gap
    // (two boundary points at one position) cancels that toggle: the gap
    // after it joins the run before.
    std::vector<std::uint64_t> gaps(positions.size());
    std::uint64_t previous = 0;
    for (std::size_t j = 0; j < positions.size(); ++j) {
        gaps[j] = positions[j] - previous;
        previous = positions[j];
    }
    Rle out{h, w, {}};
    out.counts.push_back(static_cast<std::uint32_t>(gaps[0]));
    for (std::size_t j = 1; j < gaps.size();) {
        if (gaps[j] > 0) {
            out.counts.push_back(static_cast<std::uint32_t>(gaps[j++]));
        } else {
            ++j;
            if (j < gaps.size()) out.counts.back() += static_cast<std::uint32_t>(gaps[j++]);
        }
    }
    return out;
}

Rle rle_from_string(std::string_view s, int h, int w) {
    const std::uint64_t n_pixels = area_of(h, w);
    Rle out{h, w, {}};
    std::size_t p = 0;
    while (p < s.size()) {
        std::int64_t x = 0;
        int shift = 0;
        bool more = true;
        while (more) {
            if (p == s.size()) throw std::invalid_argument("RLE string ends inside a count");
            const int c = static_cast<unsigned char>(s[p]) - 48;
            if (c < 0 || c > 63)
                throw std::invalid_argument("RLE string: character '" + std::string(1, s[p]) + "' at " + std::to_string(p) +
                                            " is outside '0'..'o'");
            if (shift > 35) throw std::invalid_argument("RLE string: count at " + std::to_string(p) + " is too long");
            x |= static_cast<std::int64_t>(c & 0x1f) << shift;
            more = (c & 0x20) != 0;
            ++p;
            shift += 5;
            if (!more && (c & 0x10)) x |= -(std::int64_t{1} << shift);  // sign-extend
        }
        if (out.counts.size() > 2) x += out.counts[out.counts.size() - 2];
        if (x < 0 || x > 0xffffffffLL)
            throw std::invalid_argument("RLE string: count " + std::to_string(out.counts.size()) + " is " + std::to_string(x));
        out.counts.push_back(static_cast<std::uint32_t>(x));
    }
    const std::uint64_t total = sum_of(out.counts);
    if (total != n_pixels)
        throw std::invalid_argument("RLE counts sum to " + std::to_string(total) + ", not " + std::to_string(h) + " x " + std::to_string(w) + " = " +
                                    std::to_string(n_pixels));
    return out;
}

std::string rle_to_string(const Rle& rle) {
    std::string out;
    for (std::size_t i = 0; i < rle.counts.size(); ++i) {
        std::int64_t x = rle.counts[i];
        if (i > 2) x -= rle.counts[i - 2];
        for (bool more = true; more;) {
            int c = static_cast<int>(x & 0x1f);
            x >>= 5;  // arithmetic: the sign travels
            more = (c & 0x10) ? x != -1 : x != 0;
            if (more) c |= 0x20;
            out.push_back(static_cast<char>(c + 48));
        }
    }
    return out;
}

Rle rle_encode(const cv::Mat& binary) {
    if (binary.type() != CV_8UC1) throw std::invalid_argument("rle_encode: the mask must be CV_8UC1");
    Rle out{binary.rows, binary.cols, {}};
    area_of(binary.rows, binary.cols);
    std::uint32_t run = 0;
    bool value = false;
    for (int x = 0; x < binary.cols; ++x)
        for (int y = 0; y < binary.rows; ++y) {
            const bool set = binary.at<std::uint8_t>(y, x) != 0;
            if (set != value) {
                out.counts.push_back(run);
                run = 0;
                value = set;
            }
            ++run;
        }
    out.counts.push_back(run);
    return out;
}

cv::Mat rle_decode(const Rle& rle) {
    const std::uint64_t n_pixels = area_of(rle.h, rle.w);
    const std::uint64_t total = sum_of(rle.counts);
    if (total != n_pixels)
        throw std::invalid_argument("rle_decode: counts sum to " + std::to_string(total) + ", not " + std::to_string(n_pixels));
    // Column-major runs fill the transpose row by row.
    cv::Mat t(rle.w, rle.h, CV_8UC1, cv::Scalar(0));
    std::uint8_t* p = t.ptr<std::uint8_t>();  // continuous
    std::uint64_t at = 0;
    for (std::size_t i = 0; i < rle.counts.size(); ++i) {
        if (i % 2 == 1) std::memset(p + at, 1, rle.counts[i]);
        at += rle.counts[i];
    }
    return t.t();
}

Rle rle_union(const std::vector<Rle>& rles) {
    if (rles.empty()) throw std::invalid_argument("rle_union: no masks");
    const int h = rles[0].h, w = rles[0].w;
    const std::uint64_t n_pixels = area_of(h, w);
    // Set intervals [begin, end) of all masks, merged after sorting by start.
    std::vector<std::pair<std::uint64_t, std::uint64_t>> on;
    for (const Rle& r : rles) {
        if (r.h != h || r.w != w)
            throw std::invalid_argument("rle_union: sizes differ (" + std::to_string(h) + "x" + std::to_string(w) + " and " +
                                        std::to_string(r.h) + "x" + std::to_string(r.w) + ")");
        if (sum_of(r.counts) != n_pixels) throw std::invalid_argument("rle_union: counts do not sum to h * w");
        std::uint64_t at = 0;
        for (std::size_t i = 0; i < r.counts.size(); ++i) {
            if (i % 2 == 1 && r.counts[i] > 0) on.emplace_back(at, at + r.counts[i]);
            at += r.counts[i];
        }
    }
    std::sort(on.begin(), on.end());
    Rle out{h, w, {}};
    std::uint64_t cursor = 0;  // end of what has been emitted
    for (std::size_t i = 0; i < on.size();) {
        const std::uint64_t begin = on[i].first;
        std::uint64_t end = on[i].second;
        for (++i; i < on.size() && on[i].first <= end; ++i) end = std::max(end, on[i].second);
        out.counts.push_back(static_cast<std::uint32_t>(begin - cursor));
        out.counts.push_back(static_cast<std::uint32_t>(end - begin));
        cursor = end;
    }
    if (cursor < n_pixels || out.counts.empty()) out.counts.push_back(static_cast<std::uint32_t>(n_pixels - cursor));
    return out;
}

std::uint64_t rle_area(const Rle& rle) {
    std::uint64_t a = 0;
    for (std::size_t i = 1; i < rle.counts.size(); i += 2) a += rle.counts[i];
    return a;
}

}  // namespace chromasweep::annotations
