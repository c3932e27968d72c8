// The rough dielectric interface of a layered (plastic) material: Walter, Marschner, Li, Torrance
// 2007, "Microfacet models for refraction through rough surfaces", with the GGX (Trowbridge-Reitz)
// distribution (their eq. 33), Smith's separable masking-shadowing G = G1(wi, m) G1(wo, m) with
// the GGX G1 (their eq. 34), and the exact unpolarised dielectric Fresnel reflectance (bssrdf.h).
// The same forms as Mitsuba 3 (include/mitsuba/render/microfacet.h: eval, smith_g1, G), so that
// the same roughness alpha means the same surface there. Isotropic; directions are unit vectors
// pointing away from the surface, `n` its normal.
#pragma once

#include <cmath>

#include "matfit/core/vec.h"
#include "matfit/render/bssrdf.h"

namespace matfit {

// D(m) per steradian for a microfacet normal at cos theta_m to the normal, roughness alpha > 0:
// 1 / (pi alpha^2 (sin^2 theta_m / alpha^2 + cos^2 theta_m)^2); normalised so that the projected
// area of the microfacets is one, int D(m) cos theta_m dm = 1 (Walter eq. 4).
inline double ggx_distribution(double cos_theta_m, double alpha) {
    if (cos_theta_m <= 0) return 0;
    const double c2 = cos_theta_m * cos_theta_m, a2 = alpha * alpha;
    const double t = (1 - c2) / a2 + c2;
    return 1 / (kPi * a2 * t * t);
}

// Smith's G1 for GGX along v (cos theta_v to the normal, v.m to the microfacet normal):
// 2 / (1 + sqrt(1 + alpha^2 tan^2 theta_v)), zero where v sees the back of the microfacet.
inline double ggx_smith_g1(double cos_theta_v, double v_dot_m, double alpha) {
    if (v_dot_m * cos_theta_v <= 0) return 0;
    const double c2 = cos_theta_v * cos_theta_v;
    if (c2 >= 1) return 1;  // normal incidence: no masking
    const double tan2 = (1 - c2) / c2;
    return 2 / (1 + std::sqrt(1 + alpha * alpha * tan2));
}

// The interface's reflection BRDF (per steradian, without the cosine):
// f = F(eta, wi.h) D(h) G1(wi, h) G1(wo, h) / (4 cos theta_i cos theta_o), h the half vector
// (Walter eq. 20); zero unless both directions are above the surface. eta: the coating's index
// relative to the outside.
inline double microfacet_reflection(const Vec3& wi, const Vec3& wo, const Vec3& n, double alpha, double eta) {
    const double cos_i = dot(wi, n), cos_o = dot(wo, n);
    if (cos_i <= 0 || cos_o <= 0) return 0;
    const Vec3 h = normalize(wi + wo);
    const double i_dot_h = dot(wi, h), cos_h = dot(h, n);
    const double g = ggx_smith_g1(cos_i, i_dot_h, alpha) * ggx_smith_g1(cos_o, dot(wo, h), alpha);
    return fresnel_fr(eta, i_dot_h) * ggx_distribution(cos_h, alpha) * g / (4 * cos_i * cos_o);
}

}  // namespace matfit
