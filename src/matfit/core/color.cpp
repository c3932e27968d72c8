#include "matfit/core/color.h"

namespace matfit::detail {
namespace {

std::array<double, kSrgbTableSize + 2> make_srgb_table() {
    std::array<double, kSrgbTableSize + 2> t{};
    for (int i = 0; i <= kSrgbTableSize; ++i) t[i] = srgb_encode(static_cast<double>(i) / kSrgbTableSize);
    t[kSrgbTableSize + 1] = t[kSrgbTableSize];  // guard for x just below 1
    return t;
}

}  // namespace

const std::array<double, kSrgbTableSize + 2> kSrgbTable = make_srgb_table();

}  // namespace matfit::detail
