// Colour types and the one place where colour spaces are converted (STYLE.md habit 6).
//  - Rgb: linear radiance or reflectance, RGB primaries of sRGB/BT.709.
//  - EncodedRgb: display-encoded (sRGB transfer curve) values, 1.0 = white.
//  - YCbCr: BT.601 Y'CbCr of encoded values (the paper's error space, section 3.1).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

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

// The sRGB curve from a table: 4,097 samples on [0, 1], linear interpolation between them; the
// exact curve above 1. Absolute error below 2e-5 on [0, 1] (tested against srgb_encode; an 8-bit
// code is 3.9e-3), for the objective's per-pixel encoding, where pow() dominated.
namespace detail {
inline constexpr int kSrgbTableSize = 4096;
// Filled during static initialisation (color.cpp); nothing may use it before main().
extern const std::array<double, kSrgbTableSize + 2> kSrgbTable;
}  // namespace detail
inline double srgb_encode_fast(double linear) {
    if (!(linear > 0.0)) return 0.0;
    if (linear >= 1.0) return srgb_encode(linear);
    const double x = linear * detail::kSrgbTableSize;
    const int i = static_cast<int>(x);
    const double f = x - i;
    return detail::kSrgbTable[i] + f * (detail::kSrgbTable[i + 1] - detail::kSrgbTable[i]);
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
