#include "matfit/core/color.h"

#include <array>

namespace matfit {
namespace {

constexpr int kSrgbTableSize = 4096;

std::array<double, kSrgbTableSize + 2> make_srgb_table() {
    std::array<double, kSrgbTableSize + 2> t{};
    for (int i = 0; i <= kSrgbTableSize; ++i) t[i] = srgb_encode(static_cast<double>(i) / kSrgbTableSize);
    t[kSrgbTableSize + 1] = t[kSrgbTableSize];  // guard for x == 1
    return t;
}

const std::array<double, kSrgbTableSize + 2> kSrgbTable = make_srgb_table();

}  // namespace

double srgb_encode_fast(double linear) {
    if (!(linear > 0.0)) return 0.0;
    if (linear >= 1.0) return srgb_encode(linear);
    const double x = linear * kSrgbTableSize;
    const int i = static_cast<int>(x);
    const double f = x - i;
    return kSrgbTable[i] + f * (kSrgbTable[i + 1] - kSrgbTable[i]);
}

}  // namespace matfit
