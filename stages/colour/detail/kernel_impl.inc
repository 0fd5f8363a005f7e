// The body of the image kernel, compiled once per instruction set: included by
// kernel_baseline.cpp and kernel_avx2.cpp, which differ only in compiler flags
// and in the name of the entry point they export.
//
// Pixels go through in blocks: gather R,G,B (and their linearised values) into
// planar float arrays, apply one space's formula to the whole block in a loop
// with no branches the compiler cannot turn into selects (so it vectorises),
// then interleave the channels into the output. The formulas are those of
// reference.cpp, in float; fastmath.hpp supplies cbrt and atan2.

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "stages/colour/beyond.hpp"
#include "stages/colour/detail/kernel_tables.hpp"
#include "stages/colour/fastmath.hpp"
#include "stages/colour/reference.hpp"
#include "stages/detail/vector_math.hpp"

namespace {

namespace fm = chromasweep::fastmath;
using chromasweep::BlackConvention;
using chromasweep::ConvertOptions;
using chromasweep::Space;
using chromasweep::detail::KernelTables;
namespace beyond = chromasweep::beyond;

constexpr int kBlock = 256;

struct Block {
    alignas(64) float r[kBlock];
    alignas(64) float g[kBlock];
    alignas(64) float b[kBlock];
    alignas(64) float lr[kBlock];
    alignas(64) float lg[kBlock];
    alignas(64) float lb[kBlock];
    // The pixel as exact integers over a denominator: R = ir / den, ... (den
    // is 255, or R+G+B for normalised input). Hues, C1C2C3 and saturations
    // are ratios of differences; computed from these they lose nothing to
    // cancellation near the grey axis or near white.
    alignas(64) float ir[kBlock];
    alignas(64) float ig[kBlock];
    alignas(64) float ib[kBlock];
    alignas(64) float den[kBlock];
    alignas(64) float o0[kBlock];
    alignas(64) float o1[kBlock];
    alignas(64) float o2[kBlock];
};

struct Out {
    float a, b, c;
};

// One pixel's formula inputs (see Block).
struct In {
    float r, g, b, lr, lg, lb, ir, ig, ib, den;
};

constexpr float M00 = 0.412453f, M01 = 0.357580f, M02 = 0.180423f;
constexpr float M10 = 0.212671f, M11 = 0.715160f, M12 = 0.072169f;
constexpr float M20 = 0.019334f, M21 = 0.119193f, M22 = 0.950227f;
constexpr double kWx = chromasweep::kWhiteX, kWy = chromasweep::kWhiteY, kWz = chromasweep::kWhiteZ;
constexpr double kWhiteDen = kWx + 15.0 * kWy + 3.0 * kWz;
constexpr float kUn1976 = static_cast<float>(4.0 * kWx / kWhiteDen);
constexpr float kVn1976 = static_cast<float>(9.0 * kWy / kWhiteDen);
constexpr float kU0 = static_cast<float>(4.0 * kWx / kWhiteDen);
constexpr float kV0 = static_cast<float>(6.0 * kWy / kWhiteDen);
constexpr float kRadToDeg = static_cast<float>(180.0 / 3.14159265358979323846);
constexpr float kSqrt2 = 1.41421356237309505f, kSqrt3 = 1.73205080756887729f;
constexpr float kSqrt6 = 2.44948974278317810f;

inline float lab_f(float t) {
    return fm::select(t > 0.008856f, fm::cbrt(t), 7.787f * t + 16.0f / 116.0f);
}

inline float hue_degrees(float radians) {
    float h = radians * kRadToDeg;
    h = fm::select(h < 0.0f, h + 360.0f, h);
    return fm::select(h >= 360.0f, h - 360.0f, h);
}

// Hexagonal hue of integer-valued r, g, b (exact differences).
inline float hexagonal_hue(float r, float g, float b, float mx, float c) {
    const float safe_c = fm::select(c > 0.0f, c, 1.0f);
    // Choose the sector first, then divide once.
    const bool at_r = mx == r, at_g = !at_r && mx == g;
    const float num = fm::select(at_r, g - b, fm::select(at_g, b - r, r - g));
    const float base = fm::select(at_r, 0.0f, fm::select(at_g, 120.0f, 240.0f));
    float h = base + 60.0f * num / safe_c;
    h = fm::select(h < 0.0f, h + 360.0f, h);
    return fm::select(c > 0.0f, h, 0.0f);
}

template <Space S>
inline Out formula(const In& p, bool grey) {
    const float r = p.r, g = p.g, b = p.b;
    const float sum = r + g + b;
    const bool black = !(sum > 0.0f);
    const float safe_sum = fm::select(black, 1.0f, sum);
    // Integer-valued: sums and differences of these are exact in float.
    const float ir = p.ir, ig = p.ig, ib = p.ib;
    const float imx = fm::max(ir, fm::max(ig, ib));
    const float imn = fm::min(ir, fm::min(ig, ib));
    const float ic = imx - imn;
    const float mx = fm::max(r, fm::max(g, b));
    const float X = M00 * p.lr + M01 * p.lg + M02 * p.lb;
    const float Y = M10 * p.lr + M11 * p.lg + M12 * p.lb;
    const float Z = M20 * p.lr + M21 * p.lg + M22 * p.lb;
    const float y_luma = 0.299f * r + 0.587f * g + 0.114f * b;

    if constexpr (S == Space::RGB) {
        return {r, g, b};
    } else if constexpr (S == Space::XYZ) {
        return {X, Y, Z};
    } else if constexpr (S == Space::I1I2I3) {
        return {sum / 3.0f, (r - b) / 2.0f, (2.0f * g - r - b) / 4.0f};
    } else if constexpr (S == Space::HSI) {
        const float isum = ir + ig + ib;
        const float sat = fm::select(isum > 0.0f, 1.0f - 3.0f * imn / fm::select(isum > 0.0f, isum, 1.0f), 0.0f);
        // Hue is scale-invariant: the integer numerators give it exactly.
        const float h = hue_degrees(fm::atan2(kSqrt3 / 2.0f * (ig - ib), ir - (ig + ib) / 2.0f));
        return {h, fm::max(0.0f, sat), sum / 3.0f};
    } else if constexpr (S == Space::YIQ) {
        return {y_luma, 0.59590059f * r - 0.27455667f * g - 0.32134392f * b,
                0.21153661f * r - 0.52273617f * g + 0.31119955f * b};
    } else if constexpr (S == Space::Lab) {
        const float fx = lab_f(X * static_cast<float>(1.0 / kWx));
        const float fy = lab_f(Y);
        const float fz = lab_f(Z * static_cast<float>(1.0 / kWz));
        return {116.0f * fy - 16.0f, 500.0f * (fx - fy), 200.0f * (fy - fz)};
    } else if constexpr (S == Space::YCrCb) {
        return {y_luma, 0.713f * (r - y_luma) + 0.5f, 0.564f * (b - y_luma) + 0.5f};
    } else if constexpr (S == Space::rg) {
        const float bv = grey ? 1.0f / 3.0f : 0.0f;
        return {fm::select(black, bv, r / safe_sum), fm::select(black, bv, g / safe_sum), 0.0f};
    } else if constexpr (S == Space::HSV) {
        const float sat = fm::select(ic > 0.0f, ic / fm::select(imx > 0.0f, imx, 1.0f), 0.0f);
        return {hexagonal_hue(ir, ig, ib, imx, ic), sat, mx};
    } else if constexpr (S == Space::C1C2C3) {
        const float bv = grey ? fm::kPi / 4.0f : 0.0f;
        // atan2(c, max of the others), all arguments >= 0. For a channel
        // below the maximum it is atan(c / mx); for a maximal one it is
        // pi/2 - atan(mid / mx), mid the second largest. One reciprocal serves all three.
        const float mid = ir + ig + ib - imx - imn;  // exact: integers
        const float inv = 1.0f / fm::select(imx > 0.0f, imx, 1.0f);
        const float amid = fm::kHalfPi - fm::atan_unit(mid * inv);
        const auto angle = [&](float c) {
            return fm::select(c == imx, amid, fm::atan_unit(c * inv));
        };
        return {fm::select(black, bv, angle(ir)), fm::select(black, bv, angle(ig)),
                fm::select(black, bv, angle(ib))};
    } else if constexpr (S == Space::Opp) {
        return {(r - g) / kSqrt2, (r + g - 2.0f * b) / kSqrt6, sum / kSqrt3};
    } else if constexpr (S == Space::Nopp) {
        // O1/O3 = sqrt(3/2) (R-G)/S, O2/O3 = (R+G-2B)/(sqrt(2) S).
        const float n1 = static_cast<float>(1.22474487139158905) * (r - g) / safe_sum;
        const float n2 = (r + g - 2.0f * b) / (kSqrt2 * safe_sum);
        return {fm::select(black, 0.0f, n1), fm::select(black, 0.0f, n2), 0.0f};
    } else if constexpr (S == Space::Copp) {
        return {(r - g) / kSqrt2, (r + g - 2.0f * b) / kSqrt6, 0.0f};
    } else if constexpr (S == Space::Luv) {
        const float l = 116.0f * lab_f(Y) - 16.0f;
        const float den = X + 15.0f * Y + 3.0f * Z;
        const bool dark = !(den > 0.0f);
        const float safe_den = fm::select(dark, 1.0f, den);
        const float u1 = 4.0f * X / safe_den, v1 = 9.0f * Y / safe_den;
        return {l, fm::select(dark, 0.0f, 13.0f * l * (u1 - kUn1976)),
                fm::select(dark, 0.0f, 13.0f * l * (v1 - kVn1976))};
    } else if constexpr (S == Space::xyz || S == Space::xyY) {
        const float t = X + Y + Z;
        const bool dark = !(t > 0.0f);
        const float safe_t = fm::select(dark, 1.0f, t);
        const float wsum = static_cast<float>(kWx + kWy + kWz);
        const float x = fm::select(dark, grey ? static_cast<float>(kWx) / wsum : 0.0f, X / safe_t);
        const float y = fm::select(dark, grey ? static_cast<float>(kWy) / wsum : 0.0f, Y / safe_t);
        if constexpr (S == Space::xyz) {
            const float z =
                fm::select(dark, grey ? static_cast<float>(kWz) / wsum : 0.0f, Z / safe_t);
            return {x, y, z};
        } else {
            return {x, y, Y};
        }
    } else if constexpr (S == Space::YES) {
        return {0.253f * r + 0.684f * g + 0.063f * b, (r - g) / 2.0f, (r + g) / 4.0f - b / 2.0f};
    } else if constexpr (S == Space::CMY) {
        return {1.0f - r, 1.0f - g, 1.0f - b};
    } else if constexpr (S == Space::YUV) {
        return {y_luma, static_cast<float>(0.436 / (1.0 - 0.114)) * (b - y_luma),
                static_cast<float>(0.615 / (1.0 - 0.299)) * (r - y_luma)};
    } else if constexpr (S == Space::HSL) {
        // With L = (mx + mn) / (2 den): 2L = (mx + mn) / den, 2 - 2L = (2 den - mx - mn) / den.
        const float two_l = imx + imn;
        const float d = fm::select(two_l <= p.den, two_l, 2.0f * p.den - two_l);
        const float sat = fm::select(ic > 0.0f, ic / fm::select(ic > 0.0f, d, 1.0f), 0.0f);
        return {hexagonal_hue(ir, ig, ib, imx, ic), sat, two_l / (2.0f * p.den)};
    } else if constexpr (S == Space::UVW) {
        const float w = 25.0f * fm::cbrt(100.0f * Y) - 17.0f;
        const float den = X + 15.0f * Y + 3.0f * Z;
        const bool dark = !(den > 0.0f);
        const float safe_den = fm::select(dark, 1.0f, den);
        const float u = 4.0f * X / safe_den, v = 6.0f * Y / safe_den;
        return {fm::select(dark, 0.0f, 13.0f * w * (u - kU0)),
                fm::select(dark, 0.0f, 13.0f * w * (v - kV0)), w};
    }
}

template <Space S>
void apply(Block& blk, int n, bool grey) {
    for (int i = 0; i < n; ++i) {
        const In p{blk.r[i],  blk.g[i],  blk.b[i],  blk.lr[i], blk.lg[i],
                   blk.lb[i], blk.ir[i], blk.ig[i], blk.ib[i], blk.den[i]};
        const Out o = formula<S>(p, grey);
        blk.o0[i] = o.a;
        blk.o1[i] = o.b;
        blk.o2[i] = o.c;
    }
}

// lr = linear[r] etc. as scalar loads: hardware gathers are slower than
// these on the AMD cores we run on (measured: XYZ 2.31 ms with gathers,
// 1.94 ms without), so the vectoriser is kept out of this loop.
__attribute__((optimize("no-tree-vectorize"))) void gather_linear(Block& blk,
                                                                   const std::uint8_t* px, int n,
                                                                   const KernelTables& t) {
    for (int i = 0; i < n; ++i) {
        blk.lr[i] = t.linear[px[3 * i]];
        blk.lg[i] = t.linear[px[3 * i + 1]];
        blk.lb[i] = t.linear[px[3 * i + 2]];
    }
}

void load(Block& blk, const std::uint8_t* px, int n, const ConvertOptions& opt, bool linear,
          const KernelTables& t) {
    if (!opt.normalised) {
        // Plain conversions and a multiplication (within one ulp of v / 255;
        // a division per channel would cost more than the whole formula).
        constexpr float kInv255 = 1.0f / 255.0f;
        for (int i = 0; i < n; ++i) {
            const float r = px[3 * i], g = px[3 * i + 1], b = px[3 * i + 2];
            blk.ir[i] = r;
            blk.ig[i] = g;
            blk.ib[i] = b;
            blk.r[i] = r * kInv255;
            blk.g[i] = g * kInv255;
            blk.b[i] = b * kInv255;
            blk.den[i] = 255.0f;
        }
        if (linear) gather_linear(blk, px, n, t);
        return;
    }
    const bool grey = opt.black == BlackConvention::Grey;
    const float black_value = grey ? 1.0f / 3.0f : 0.0f;
    const float black_linear = grey ? t.linear_third : 0.0f;
    for (int i = 0; i < n; ++i) {
        const int r = px[3 * i], g = px[3 * i + 1], b = px[3 * i + 2];
        const int s = r + g + b;
        if (s == 0) {
            blk.r[i] = blk.g[i] = blk.b[i] = black_value;
            blk.lr[i] = blk.lg[i] = blk.lb[i] = black_linear;
            // Normalised black as integers: (1,1,1)/3 (grey) or (0,0,0)/1 (zero).
            blk.ir[i] = blk.ig[i] = blk.ib[i] = grey ? 1.0f : 0.0f;
            blk.den[i] = grey ? 3.0f : 1.0f;
            continue;
        }
        blk.ir[i] = static_cast<float>(r);
        blk.ig[i] = static_cast<float>(g);
        blk.ib[i] = static_cast<float>(b);
        blk.den[i] = static_cast<float>(s);
        // One reciprocal of the exact integer sum: within an ulp of the exact
        // ratios, with nothing rounded through 8 bits.
        const float inv = 1.0f / static_cast<float>(s);
        blk.r[i] = static_cast<float>(r) * inv;
        blk.g[i] = static_cast<float>(g) * inv;
        blk.b[i] = static_cast<float>(b) * inv;
        if (linear) {
            const float* row = t.linear_ratio + static_cast<std::size_t>(s) * 256;
            blk.lr[i] = row[r];
            blk.lg[i] = row[g];
            blk.lb[i] = row[b];
        }
    }
}

void store(const Block& blk, float* out, int n, int channels) {
    if (channels == 3) {
        for (int i = 0; i < n; ++i) {
            out[3 * i] = blk.o0[i];
            out[3 * i + 1] = blk.o1[i];
            out[3 * i + 2] = blk.o2[i];
        }
    } else if (channels == 2) {
        for (int i = 0; i < n; ++i) {
            out[2 * i] = blk.o0[i];
            out[2 * i + 1] = blk.o1[i];
        }
    } else {
        for (int i = 0; i < n; ++i) out[i] = blk.o0[i];
    }
}

// --- The spaces beyond the study, in double (beyond.hpp says why). ---

// beyond.hpp's math policy with vectorisable functions: ln, e^x and x^y of
// vector_math.hpp, atan2 from fastmath's polynomial evaluated in double
// (within 3e-7 rad, 2e-5 degrees).
#define CHROMASWEEP_VM [[gnu::always_inline]] static
struct VecMath {
    CHROMASWEEP_VM double cbrt(double x) { return x > 0.0 ? chromasweep::detail::pow_positive(x > 0.0 ? x : 1.0, 1.0 / 3.0) : 0.0; }
    CHROMASWEEP_VM double pow(double x, double y) { return chromasweep::detail::pow_positive(x, y); }
    CHROMASWEEP_VM double log(double x) { return chromasweep::detail::log_positive(x); }
    CHROMASWEEP_VM double sqrt(double x) { return __builtin_sqrt(x); }
    CHROMASWEEP_VM double atan2_degrees(double y, double x) {
        const double ax = x < 0.0 ? -x : x, ay = y < 0.0 ? -y : y;
        const double hi = ax > ay ? ax : ay, lo = ax > ay ? ay : ax;
        const double t = hi > 0.0 ? lo / hi : 0.0, u = t * t;
        double p = 0.0068117738047342585;
        p = p * u - 0.03360416764863973;
        p = p * u + 0.07962362302054879;
        p = p * u - 0.13233340495591533;
        p = p * u + 0.19807815671006188;
        p = p * u - 0.3331736818332066;
        p = p * u + 0.9999961116780782;
        double a = t * p;
        constexpr double kPi = 3.14159265358979323846;
        a = ay > ax ? kPi / 2.0 - a : a;
        a = x < 0.0 ? kPi - a : a;
        a = y < 0.0 ? -a : a;
        double h = a * (180.0 / kPi);
        h = h < 0.0 ? h + 360.0 : h;
        return h >= 360.0 ? h - 360.0 : h;
    }
};

constexpr bool is_beyond(Space s) { return static_cast<int>(s) >= static_cast<int>(Space::Oklab); }

struct BlockD {
    alignas(64) double lr[kBlock];
    alignas(64) double lg[kBlock];
    alignas(64) double lb[kBlock];
    // 1 where R = G = B (normalised black counts as grey), else 0: a double, as
    // the other planes, so the formula's loop vectorises at one width.
    alignas(64) double grey[kBlock];
};

void load_d(BlockD& blk, const std::uint8_t* px, int n, const ConvertOptions& opt, const KernelTables& t) {
    const bool grey = opt.black == BlackConvention::Grey;
    for (int i = 0; i < n; ++i) {
        const int r = px[3 * i], g = px[3 * i + 1], b = px[3 * i + 2];
        blk.grey[i] = r == g && g == b ? 1.0 : 0.0;
        if (!opt.normalised) {
            blk.lr[i] = t.linear_d[r];
            blk.lg[i] = t.linear_d[g];
            blk.lb[i] = t.linear_d[b];
            continue;
        }
        const int sum = r + g + b;
        if (sum == 0) {
            blk.lr[i] = blk.lg[i] = blk.lb[i] = grey ? t.linear_third_d : 0.0;
            continue;
        }
        const double* row = t.linear_ratio_d + static_cast<std::size_t>(sum) * 256;
        blk.lr[i] = row[r];
        blk.lg[i] = row[g];
        blk.lb[i] = row[b];
    }
}

template <Space S>
[[gnu::always_inline]] inline beyond::Vec3 formula_d(double lr, double lg, double lb, bool grey, const beyond::Cam16Environment& env) {
    const beyond::Vec3 lin{lr, lg, lb};
    // XYZ as reference.cpp's to_xyz computes it: the same doubles.
    const beyond::Vec3 xyz = beyond::mul(chromasweep::kRgbToXyz, lin);
    if constexpr (S == Space::Oklab) return beyond::oklab<VecMath>(lin);
    else if constexpr (S == Space::OkLCh) return beyond::oklch<VecMath>(lin, grey);
    else if constexpr (S == Space::CAM16UCS) return beyond::cam16_ucs<VecMath>(xyz, env);
    else if constexpr (S == Space::Jzazbz) return beyond::jzazbz<VecMath>(xyz);
    else if constexpr (S == Space::ICtCp) return beyond::ictcp<VecMath>(xyz);
    else if constexpr (S == Space::IPT) return beyond::ipt<VecMath>(xyz);
    else if constexpr (S == Space::LogChroma) return beyond::log_chroma<VecMath>(lin);
    else return beyond::log_invariant<VecMath>(lin);
}

template <Space S>
void convert_space_d(const std::uint8_t* rgb, std::size_t n, float* out, const ConvertOptions& opt,
                     const KernelTables& t) {
    const int channels = chromasweep::channel_count(S);
    const beyond::Cam16Environment env = beyond::cam16_environment();
    BlockD blk;
    Block o;
    for (std::size_t start = 0; start < n; start += kBlock) {
        const int m = static_cast<int>(std::min<std::size_t>(kBlock, n - start));
        load_d(blk, rgb + 3 * start, m, opt, t);
        for (int i = 0; i < m; ++i) {
            const beyond::Vec3 v = formula_d<S>(blk.lr[i], blk.lg[i], blk.lb[i], blk.grey[i] != 0.0, env);
            o.o0[i] = static_cast<float>(v[0]);
            o.o1[i] = static_cast<float>(v[1]);
            o.o2[i] = static_cast<float>(v[2]);
        }
        store(o, out + channels * start, m, channels);
    }
}

template <Space S>
void convert_space_f(const std::uint8_t* rgb, std::size_t n, float* out, const ConvertOptions& opt,
                     const KernelTables& t) {
    constexpr bool kLinear = S == Space::XYZ || S == Space::Lab || S == Space::Luv ||
                             S == Space::xyz || S == Space::UVW || S == Space::xyY;
    const int channels = chromasweep::channel_count(S);
    const bool grey = opt.black == BlackConvention::Grey;
    Block blk;
    if constexpr (!kLinear) {
        // Keep the unused planes defined so the formula's shared terms read no garbage.
        std::fill(std::begin(blk.lr), std::end(blk.lr), 0.0f);
        std::fill(std::begin(blk.lg), std::end(blk.lg), 0.0f);
        std::fill(std::begin(blk.lb), std::end(blk.lb), 0.0f);
    }
    for (std::size_t start = 0; start < n; start += kBlock) {
        const int m = static_cast<int>(std::min<std::size_t>(kBlock, n - start));
        load(blk, rgb + 3 * start, m, opt, kLinear, t);
        apply<S>(blk, m, grey);
        store(blk, out + channels * start, m, channels);
    }
}

template <Space S>
void convert_space(const std::uint8_t* rgb, std::size_t n, float* out, const ConvertOptions& opt,
                   const KernelTables& t) {
    if constexpr (is_beyond(S))
        convert_space_d<S>(rgb, n, out, opt, t);
    else
        convert_space_f<S>(rgb, n, out, opt, t);
}

void convert_dispatch(Space s, const std::uint8_t* rgb, std::size_t n, float* out,
                      const ConvertOptions& opt, const KernelTables& t) {
    switch (s) {
#define CHROMASWEEP_CASE(name) \
    case Space::name:          \
        return convert_space<Space::name>(rgb, n, out, opt, t);
        CHROMASWEEP_CASE(RGB)
        CHROMASWEEP_CASE(XYZ)
        CHROMASWEEP_CASE(I1I2I3)
        CHROMASWEEP_CASE(HSI)
        CHROMASWEEP_CASE(YIQ)
        CHROMASWEEP_CASE(Lab)
        CHROMASWEEP_CASE(YCrCb)
        CHROMASWEEP_CASE(rg)
        CHROMASWEEP_CASE(HSV)
        CHROMASWEEP_CASE(C1C2C3)
        CHROMASWEEP_CASE(Opp)
        CHROMASWEEP_CASE(Nopp)
        CHROMASWEEP_CASE(Copp)
        CHROMASWEEP_CASE(Luv)
        CHROMASWEEP_CASE(xyz)
        CHROMASWEEP_CASE(YES)
        CHROMASWEEP_CASE(CMY)
        CHROMASWEEP_CASE(YUV)
        CHROMASWEEP_CASE(HSL)
        CHROMASWEEP_CASE(UVW)
        CHROMASWEEP_CASE(xyY)
        CHROMASWEEP_CASE(Oklab)
        CHROMASWEEP_CASE(OkLCh)
        CHROMASWEEP_CASE(CAM16UCS)
        CHROMASWEEP_CASE(Jzazbz)
        CHROMASWEEP_CASE(ICtCp)
        CHROMASWEEP_CASE(IPT)
        CHROMASWEEP_CASE(LogChroma)
        CHROMASWEEP_CASE(LogInv)
#undef CHROMASWEEP_CASE
        case Space::FisherLin:
        case Space::FisherLog:
            break;  // learned per class: convert_pixels refuses them
    }
}

}  // namespace
