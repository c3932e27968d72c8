// Colour types and the one place where colour spaces are converted (STYLE.md habit 6).
//  - Rgb: linear radiance or reflectance, RGB primaries of sRGB/BT.709.
//  - EncodedRgb: display-encoded (sRGB transfer curve) values, 1.0 = white.
//  - YCbCr: BT.601 Y'CbCr of encoded values (the paper's error space, section 3.1).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "matfit/core/fast_math.h"

namespace matfit {

struct Rgb {
    double r = 0, g = 0, b = 0;

    constexpr Rgb() = default;
    constexpr Rgb(double r_, double g_, double b_) : r(r_), g(g_), b(b_) {}
    constexpr explicit Rgb(double v) : r(v), g(v), b(v) {}

    constexpr double operator[](int i) const { return i == 0 ? r : (i == 1 ? g : b); }
    constexpr double& operator[](int i) { return i == 0 ? r : (i == 1 ? g : b); }
    constexpr Rgb& operator+=(const Rgb& o) {
        r += o.r;
        g += o.g;
        b += o.b;
        return *this;
    }
    constexpr Rgb& operator*=(double s) {
        r *= s;
        g *= s;
        b *= s;
        return *this;
    }
    constexpr bool is_black() const { return r == 0 && g == 0 && b == 0; }
};

constexpr Rgb operator+(Rgb a, const Rgb& b) { return a += b; }
constexpr Rgb operator-(const Rgb& a, const Rgb& b) { return {a.r - b.r, a.g - b.g, a.b - b.b}; }
constexpr Rgb operator*(Rgb a, double s) { return a *= s; }
constexpr Rgb operator*(double s, Rgb a) { return a *= s; }
constexpr Rgb operator*(const Rgb& a, const Rgb& b) { return {a.r * b.r, a.g * b.g, a.b * b.b}; }
constexpr Rgb operator/(const Rgb& a, const Rgb& b) { return {a.r / b.r, a.g / b.g, a.b / b.b}; }

struct EncodedRgb {
    double r = 0, g = 0, b = 0;
};

struct YCbCr {
    double y = 0, cb = 0, cr = 0;
};

// sRGB transfer function (IEC 61966-2-1). Values above 1 follow the same power segment
// (the curve is extended for HDR targets); negative values map to 0.
inline double srgb_encode(double linear) {
    if (!(linear > 0.0)) return 0.0;
    if (linear <= 0.0031308) return 12.92 * linear;
    return 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

inline double srgb_decode(double encoded) {
    if (!(encoded > 0.0)) return 0.0;
    if (encoded <= 0.04045) return encoded / 12.92;
    return std::pow((encoded + 0.055) / 1.055, 2.4);
}

inline EncodedRgb srgb_encode(const Rgb& c) { return {srgb_encode(c.r), srgb_encode(c.g), srgb_encode(c.b)}; }

// The sRGB curve on [0, 1] in single precision without pow() or a table, for the objective's
// per-pixel encoding (a pow() or a table's gathers had dominated a candidate's cost): above the knee
// 1.055 x^(1/2.4) - 0.055 = 1.055 t^(5/3) - 0.055 with t = x^(1/4) (two square roots), as a degree-7
// polynomial in t - 0.618, fitted here to that curve on t in [0.0031308^(1/4), 1] (iteratively
// reweighted Chebyshev least squares: maximum error 3.2e-7 in exact arithmetic, 4.8e-7 in float);
// below it 12.92 x; both computed and one picked by a mask, so that a loop over it vectorises.
// Absolute error below 1e-6 (tested against srgb_encode; an 8-bit code is 3.9e-3). Values are
// clamped to [0, 1] (NaN: 0): above 1 callers use the exact curve.
inline float srgb_encode_unit(float linear) {
    const float x = std::min(std::max(0.0f, linear), 1.0f);  // NaN: 0
    const float u = std::sqrt(std::sqrt(x)) - 0.618f;
    // Horner with fused multiply-adds (std::fma: one rounding each, the same bits in every clone)
    float p = -7.619733798e-02f;
    p = std::fma(p, u, 6.501947595e-02f);
    p = std::fma(p, u, -4.605683510e-02f);
    p = std::fma(p, u, 6.473845538e-02f);
    p = std::fma(p, u, -1.239317401e-01f);
    p = std::fma(p, u, 6.881593658e-01f);
    p = std::fma(p, u, 1.275737180e+00f);
    p = std::fma(p, u, 4.180419478e-01f);
    return pick(x <= 0.0031308f, 12.92f * x, p);
}
// The objective's sRGB encoding: srgb_encode_unit on [0, 1], the exact curve above (HDR targets' highlights).
inline double srgb_encode_fast(double linear) {
    return linear > 1.0 ? srgb_encode(linear) : srgb_encode_unit(static_cast<float>(linear));
}
inline EncodedRgb srgb_encode_fast(const Rgb& c) {
    return {srgb_encode_fast(c.r), srgb_encode_fast(c.g), srgb_encode_fast(c.b)};
}
inline Rgb srgb_decode(const EncodedRgb& c) { return {srgb_decode(c.r), srgb_decode(c.g), srgb_decode(c.b)}; }

inline Rgb clamp01(const Rgb& c) {
    return {std::clamp(c.r, 0.0, 1.0), std::clamp(c.g, 0.0, 1.0), std::clamp(c.b, 0.0, 1.0)};
}

// BT.601 luma and colour differences (ITU-R BT.601; Poynton 1996, the paper's reference):
// Y' = 0.299 R' + 0.587 G' + 0.114 B', Cb = (B' - Y') / 1.772, Cr = (R' - Y') / 1.402
// (1.772 = 2 (1 - 0.114), 1.402 = 2 (1 - 0.299)). The only place these numbers are written: the
// objective's vectorised comparison and the uncertainty's noise transform use them from here.
namespace bt601 {
inline constexpr double kR = 0.299, kG = 0.587, kB = 0.114;  // luma weights
inline constexpr double kCbScale = 1.772, kCrScale = 1.402;
inline constexpr double kInvCb = 1.0 / kCbScale, kInvCr = 1.0 / kCrScale;  // reciprocals: no division per pixel
// Y'CbCr = kMatrix R'G'B', row by row.
inline constexpr double kMatrix[3][3] = {{kR, kG, kB},
                                         {-kR / kCbScale, -kG / kCbScale, (1 - kB) / kCbScale},
                                         {(1 - kR) / kCrScale, -kG / kCrScale, -kB / kCrScale}};
}  // namespace bt601

inline YCbCr to_ycbcr(const EncodedRgb& c) {
    const double y = bt601::kR * c.r + bt601::kG * c.g + bt601::kB * c.b;
    return {y, (c.b - y) * bt601::kInvCb, (c.r - y) * bt601::kInvCr};
}

inline double squared_distance(const YCbCr& a, const YCbCr& b) {
    const double dy = a.y - b.y, db = a.cb - b.cb, dr = a.cr - b.cr;
    return dy * dy + db * db + dr * dr;
}

}  // namespace matfit
