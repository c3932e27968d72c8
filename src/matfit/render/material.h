// Reflectance models as a closed set (STYLE.md habit 7): copied by value into every GA individual.
#pragma once

#include <cmath>
#include <optional>
#include <variant>

#include "matfit/core/color.h"
#include "matfit/core/vec.h"

namespace matfit {

// Phong (paper section 3.1.1, eq. 1): kd per channel, ks and the highlight angle b shared by
// the three channels. ka is used only when the scene has ambient light; absent, it equals kd.
struct PhongMaterial {
    Rgb kd{0.5, 0.5, 0.5};
    double ks = 0.5;
    double highlight_angle_deg = 10;  // the paper's b, in degrees, in (0, 90)
    std::optional<Rgb> ka;

    Rgb ambient_reflectance() const { return ka ? *ka : kd; }
};

// Phong exponent from the highlight angle b (paper eq. 2): alpha = -ln 2 / ln(cos b),
// i.e. (R.V)^alpha falls to one half at an angle b from the mirror direction.
inline double phong_exponent(double highlight_angle_deg) {
    return -std::log(2.0) / std::log(std::cos(radians(highlight_angle_deg)));
}

using Material = std::variant<PhongMaterial>;

const char* model_name(const Material& m);

}  // namespace matfit
