#include "stages/colour/reference.hpp"

#include "stages/colour/beyond.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <cmath>
#include <numbers>

namespace chromasweep {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kSqrt2 = std::numbers::sqrt2;
constexpr double kSqrt3 = std::numbers::sqrt3;
const double kSqrt6 = std::sqrt(6.0);

struct Xyz {
    double x, y, z;
};

Xyz to_xyz(const PixelInput& p) {
    const beyond::Vec3 c = beyond::mul(kRgbToXyz, {p.lr, p.lg, p.lb});
    return {c[0], c[1], c[2]};
}

// CIE's cube root with the linear segment near zero.
double lab_f(double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; }

double cie_lightness(double y) { return 116.0 * lab_f(y / kWhiteY) - 16.0; }

// Degrees in [0, 360) from radians in (-pi, pi]; -0 becomes +0.
double to_hue_degrees(double radians) {
    double h = radians * (180.0 / kPi);
    if (h < 0.0) h += 360.0;
    if (h >= 360.0) h -= 360.0;
    return h + 0.0;
}

// Hexagonal hue (HSV, HSL) in degrees; 0 for greys, as OpenCV and scikit-image.
double hexagonal_hue(double r, double g, double b) {
    const double mx = std::max({r, g, b});
    const double c = mx - std::min({r, g, b});
    if (c <= 0.0) return 0.0;
    double h;
    if (mx == r)
        h = 60.0 * (g - b) / c;
    else if (mx == g)
        h = 120.0 + 60.0 * (b - r) / c;
    else
        h = 240.0 + 60.0 * (r - g) / c;
    if (h < 0.0) h += 360.0;
    return h + 0.0;
}

// D65 white's chromaticities.
constexpr double kWhiteSum = kWhiteX + kWhiteY + kWhiteZ;
constexpr double kWhiteDenUcs = kWhiteX + 15.0 * kWhiteY + 3.0 * kWhiteZ;
constexpr double kWhiteU1976 = 4.0 * kWhiteX / kWhiteDenUcs;  // u'n
constexpr double kWhiteV1976 = 9.0 * kWhiteY / kWhiteDenUcs;  // v'n
constexpr double kWhiteU1960 = 4.0 * kWhiteX / kWhiteDenUcs;  // u0
constexpr double kWhiteV1960 = 6.0 * kWhiteY / kWhiteDenUcs;  // v0

// The C library's functions, for the formulas of beyond.hpp.
struct StdMath {
    static double cbrt(double x) { return std::cbrt(x); }
    static double pow(double x, double y) { return std::pow(x, y); }
    static double log(double x) { return std::log(x); }
    static double sqrt(double x) { return std::sqrt(x); }
    static double atan2_degrees(double y, double x) { return to_hue_degrees(std::atan2(y, x)); }
};

Channels from(const beyond::Vec3& v) { return {v[0], v[1], v[2]}; }

}  // namespace

namespace beyond {

const Cam16Environment& cam16_environment() {
    static const Cam16Environment env = [] {
        // The inputs read through volatile: every pow, exp and cbrt below is then
        // the C library's at run time in every build. Left visible, the optimiser
        // folds some of them at compile time (correctly rounded, where the
        // library may differ by an ulp) in one build and not in another, and the
        // generated cube ranges would hold for one build only.
        static volatile double la = 64.0 / kPi * 0.2, yb = 20.0, wx = kWhiteX, wy = kWhiteY, wz = kWhiteZ;
        Cam16Environment e{};
        e.la = la;
        e.yb = yb;
        e.f = 1.0, e.c = 0.69, e.nc = 1.0;  // average surround
        const Vec3 white{100.0 * wx, 100.0 * wy, 100.0 * wz};
        const Vec3 rgb_w = mul(kCam16M, white);
        e.d = std::clamp(e.f * (1.0 - 1.0 / 3.6 * std::exp((-e.la - 42.0) / 92.0)), 0.0, 1.0);
        for (int i = 0; i < 3; ++i) e.d_rgb[i] = e.d * white[1] / rgb_w[i] + 1.0 - e.d;
        const double k = 1.0 / (5.0 * e.la + 1.0), k4 = k * k * k * k;
        e.fl = 0.2 * k4 * (5.0 * e.la) + 0.1 * (1.0 - k4) * (1.0 - k4) * std::cbrt(5.0 * e.la);
        e.fl4 = std::pow(e.fl, 0.25);
        e.n = e.yb / white[1];
        e.z = 1.48 + std::sqrt(e.n);
        e.nbb = 0.725 * std::pow(e.n, -0.2);
        e.cz = e.c * e.z;
        e.chroma_k = std::pow(1.64 - std::pow(0.29, e.n), 0.73);
        double aw[3];
        for (int i = 0; i < 3; ++i) aw[i] = cam16_compress<StdMath>(e.d_rgb[i] * rgb_w[i], e.fl);
        e.aw = (2.0 * aw[0] + aw[1] + aw[2] / 20.0 - 0.305) * e.nbb;
        return e;
    }();
    return env;
}

}  // namespace beyond

double srgb_to_linear(double c) {
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

PixelInput prepare_pixel(std::uint8_t r8, std::uint8_t g8, std::uint8_t b8,
                         const ConvertOptions& opt) {
    double r = r8 / 255.0, g = g8 / 255.0, b = b8 / 255.0;
    if (!opt.normalised) {
        // The same doubles srgb_to_linear gives, looked up.
        static const std::array<double, 256> kLinear = [] {
            std::array<double, 256> t{};
            for (int v = 0; v < 256; ++v) t[v] = srgb_to_linear(v / 255.0);
            return t;
        }();
        return {r, g, b, kLinear[r8], kLinear[g8], kLinear[b8], double(r8), double(g8), double(b8), 255.0};
    }
    double ir = r8, ig = g8, ib = b8, den = r8 + g8 + b8;
    {
        const int s8 = r8 + g8 + b8;
        if (s8 == 0) {
            const bool grey = opt.black == BlackConvention::Grey;
            const double v = grey ? 1.0 / 3.0 : 0.0;
            r = g = b = v;
            // As integers: (1, 1, 1) / 3 on the grey axis, (0, 0, 0) / 1 for zero.
            ir = ig = ib = grey ? 1.0 : 0.0;
            den = grey ? 3.0 : 1.0;
        } else {
            // Exact ratios of the integers: no rounding through 8 bits.
            r = static_cast<double>(r8) / s8;
            g = static_cast<double>(g8) / s8;
            b = static_cast<double>(b8) / s8;
        }
    }
    return {r, g, b, srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), ir, ig, ib, den};
}

Channels convert_reference(Space s, const PixelInput& p, BlackConvention black) {
    const double r = p.r, g = p.g, b = p.b;
    const double sum = r + g + b;
    const double mx = std::max({r, g, b});
    // The integer numerators (see PixelInput): exact sums and differences.
    const double ir = p.ir, ig = p.ig, ib = p.ib;
    const double isum = ir + ig + ib;
    const double imx = std::max({ir, ig, ib}), imn = std::min({ir, ig, ib});
    const bool is_black = isum <= 0.0;
    const bool grey = black == BlackConvention::Grey;

    switch (s) {
        case Space::RGB:
            return {r, g, b};
        case Space::XYZ: {
            const Xyz c = to_xyz(p);
            return {c.x, c.y, c.z};
        }
        case Space::I1I2I3:
            return {sum / 3.0, (r - b) / 2.0, (2.0 * g - r - b) / 4.0};
        case Space::HSI: {
            // S = 1 - min/I = 1 - 3 min/S; clamped, as rounding could put it a hair below 0.
            const double sat = isum > 0.0 ? std::max(0.0, 1.0 - 3.0 * imn / isum) : 0.0;
            const double h = to_hue_degrees(std::atan2(kSqrt3 / 2.0 * (ig - ib), ir - (ig + ib) / 2.0));
            return {h, sat, sum / 3.0};
        }
        case Space::YIQ: {
            const double y = 0.299 * r + 0.587 * g + 0.114 * b;
            return {y, 0.59590059 * r - 0.27455667 * g - 0.32134392 * b,
                    0.21153661 * r - 0.52273617 * g + 0.31119955 * b};
        }
        case Space::Lab: {
            const Xyz c = to_xyz(p);
            const double fx = lab_f(c.x / kWhiteX), fy = lab_f(c.y / kWhiteY),
                         fz = lab_f(c.z / kWhiteZ);
            return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
        }
        case Space::YCrCb: {
            const double y = 0.299 * r + 0.587 * g + 0.114 * b;
            return {y, 0.713 * (r - y) + 0.5, 0.564 * (b - y) + 0.5};
        }
        case Space::rg:
            if (is_black) return grey ? Channels{1.0 / 3.0, 1.0 / 3.0, 0.0} : Channels{0, 0, 0};
            return {ir / isum, ig / isum, 0.0};
        case Space::HSV: {
            const double c = imx - imn;
            return {hexagonal_hue(ir, ig, ib), c > 0.0 ? c / imx : 0.0, mx};
        }
        case Space::C1C2C3:
            if (is_black) {
                const double v = grey ? kPi / 4.0 : 0.0;
                return {v, v, v};
            }
            return {std::atan2(ir, std::max(ig, ib)), std::atan2(ig, std::max(ir, ib)),
                    std::atan2(ib, std::max(ir, ig))};
        case Space::Opp:
            return {(r - g) / kSqrt2, (r + g - 2.0 * b) / kSqrt6, sum / kSqrt3};
        case Space::Nopp: {
            // Both conventions agree at black: the grey-axis limit is (0, 0).
            if (is_black) return {0.0, 0.0, 0.0};
            // O1/O3 = sqrt(3/2) (R-G)/S, O2/O3 = (R+G-2B) / (sqrt2 S).
            return {std::sqrt(1.5) * (ir - ig) / isum, (ir + ig - 2.0 * ib) / (kSqrt2 * isum), 0.0};
        }
        case Space::Copp:
            return {(r - g) / kSqrt2, (r + g - 2.0 * b) / kSqrt6, 0.0};
        case Space::Luv: {
            const Xyz c = to_xyz(p);
            const double l = cie_lightness(c.y);
            const double den = c.x + 15.0 * c.y + 3.0 * c.z;
            if (den <= 0.0) return {l, 0.0, 0.0};  // black: L = 0, so u = v = 0 either way
            const double u1 = 4.0 * c.x / den, v1 = 9.0 * c.y / den;
            return {l, 13.0 * l * (u1 - kWhiteU1976), 13.0 * l * (v1 - kWhiteV1976)};
        }
        case Space::xyz:
        case Space::xyY: {
            const Xyz c = to_xyz(p);
            const double t = c.x + c.y + c.z;
            double x, y, z;
            if (t <= 0.0) {
                x = grey ? kWhiteX / kWhiteSum : 0.0;
                y = grey ? kWhiteY / kWhiteSum : 0.0;
                z = grey ? kWhiteZ / kWhiteSum : 0.0;
            } else {
                x = c.x / t, y = c.y / t, z = c.z / t;
            }
            if (s == Space::xyz) return {x, y, z};
            return {x, y, c.y};
        }
        case Space::YES:
            return {0.253 * r + 0.684 * g + 0.063 * b, (r - g) / 2.0, (r + g) / 4.0 - b / 2.0};
        case Space::CMY:
            return {1.0 - r, 1.0 - g, 1.0 - b};
        case Space::YUV: {
            const double y = 0.299 * r + 0.587 * g + 0.114 * b;
            return {y, 0.436 / (1.0 - 0.114) * (b - y), 0.615 / (1.0 - 0.299) * (r - y)};
        }
        case Space::HSL: {
            // L = (mx + mn) / 2; S = C / 2L if L <= 1/2, else C / (2 - 2L): in integers,
            // 2L = (imx + imn) / den and 2 - 2L = (2 den - imx - imn) / den.
            const double two_l = imx + imn;
            const double c = imx - imn;
            double sat = 0.0;
            if (c > 0.0) sat = two_l <= p.den ? c / two_l : c / (2.0 * p.den - two_l);
            return {hexagonal_hue(ir, ig, ib), sat, two_l / (2.0 * p.den)};
        }
        case Space::UVW: {
            const Xyz c = to_xyz(p);
            const double w = 25.0 * std::cbrt(100.0 * c.y) - 17.0;
            const double den = c.x + 15.0 * c.y + 3.0 * c.z;
            // Black: (u, v) undefined. Grey-axis limit u = u0, v = v0 gives
            // U = V = 0; the zero convention sets U = V = 0 as well.
            if (den <= 0.0) return {0.0, 0.0, w};
            const double u = 4.0 * c.x / den, v = 6.0 * c.y / den;
            return {13.0 * w * (u - kWhiteU1960), 13.0 * w * (v - kWhiteV1960), w};
        }
        case Space::Oklab:
            return from(beyond::oklab<StdMath>({p.lr, p.lg, p.lb}));
        case Space::OkLCh:
            return from(beyond::oklch<StdMath>({p.lr, p.lg, p.lb}, ir == ig && ig == ib));
        case Space::CAM16UCS: {
            const Xyz c = to_xyz(p);
            return from(beyond::cam16_ucs<StdMath>({c.x, c.y, c.z}, beyond::cam16_environment()));
        }
        case Space::Jzazbz: {
            const Xyz c = to_xyz(p);
            return from(beyond::jzazbz<StdMath>({c.x, c.y, c.z}));
        }
        case Space::ICtCp: {
            const Xyz c = to_xyz(p);
            return from(beyond::ictcp<StdMath>({c.x, c.y, c.z}));
        }
        case Space::IPT: {
            const Xyz c = to_xyz(p);
            return from(beyond::ipt<StdMath>({c.x, c.y, c.z}));
        }
        case Space::LogChroma:
            return from(beyond::log_chroma<StdMath>({p.lr, p.lg, p.lb}));
        case Space::LogInv:
            return from(beyond::log_invariant<StdMath>({p.lr, p.lg, p.lb}));
        case Space::FisherLin:
        case Space::FisherLog:
            throw std::logic_error("convert_reference: " + std::string(name(s)) +
                                   " is learned per class, not a conversion of a pixel");
    }
    return {0.0, 0.0, 0.0};  // unreachable: every enumerator is handled above
}

}  // namespace chromasweep
