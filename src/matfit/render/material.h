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

// The paper's translucent model (section 3.1.2): Jensen et al. 2001 diffuse approximation, plus
// a highlight rendered with b. Coefficients per millimetre, RGB; eta and g shared by the channels.
struct DipoleMaterial {
    double eta = 1.3;                 // relative index of refraction, >= 1
    double g = 0;                     // Henyey-Greenstein mean cosine, in (-1, 1)
    Rgb sigma_s{1, 1, 1};             // scattering coefficient, 1/mm
    Rgb sigma_a{1, 1, 1};             // absorption coefficient, 1/mm
    double highlight_angle_deg = 10;  // b of the highlight, in (0, 90)
    bool multiple = true;             // dipole multiple scattering
    bool single = true;               // single scattering (Jensen 2001 section 4)
    bool specular = true;             // Fresnel-weighted Phong highlight
    // Entry transmission of the dipole: "fresnel" (Jensen 2001: E_i carries Ft(eta, cos theta_i))
    // or "diffuse" (pbrt-v2's convention: no angular Fresnel, the sum times 1 - F_dr(eta)).
    bool diffuse_entry = false;
};

using Material = std::variant<PhongMaterial, DipoleMaterial>;

const char* model_name(const Material& m);

}  // namespace matfit
