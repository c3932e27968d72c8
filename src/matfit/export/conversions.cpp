#include "matfit/export/conversions.h"

#include <algorithm>
#include <cmath>

#include "matfit/core/quadrature.h"
#include "matfit/render/plastic.h"

namespace matfit::exporting {

namespace {

double max_channel(const Rgb& c) { return std::max({c.r, c.g, c.b}); }

// Blinn-Phong exponent 4a for the Phong exponent a, then Beckmann's alpha sqrt(2 / (n + 2))
// (Walter et al. 2007, section 5.2).
double ggx_alpha_for_phong_exponent(double a) { return std::sqrt(2 / (4 * a + 2)); }

}  // namespace

MicrofacetPhong phong_as_microfacet(const PhongMaterial& m) {
    MicrofacetPhong out;
    out.diffuse_albedo = m.kd * kPi;
    out.ggx_alpha = ggx_alpha_for_phong_exponent(phong_exponent(m.highlight_angle_deg));
    // Peak of the GGX lobe at normal incidence and view, per unit irradiance: D(n) G1 G1 / (4 cos_i)
    // = 1 / (4 pi alpha^2) (G = 1 there); Phong's peak is ks.
    out.glossy_weight = m.ks * 4 * kPi * out.ggx_alpha * out.ggx_alpha;
    return out;
}

ModifiedPhong phong_as_modified_phong(const PhongMaterial& m) {
    ModifiedPhong out;
    out.exponent = phong_exponent(m.highlight_angle_deg);
    out.diffuse_reflectance = m.kd * kPi;
    out.specular_reflectance = Rgb(2 * kPi * m.ks / (out.exponent + 2));
    return out;
}

Medium dipole_medium(const DipoleMaterial& m, double unit_mm) {
    return Medium{m.sigma_a, m.sigma_s, unit_mm, m.g, m.eta};
}

Mitsuba3Medium mitsuba3_medium(const DipoleMaterial& m, double unit_mm) {
    Mitsuba3Medium out;
    const Rgb sigma_t = m.sigma_a + m.sigma_s;
    const double top = max_channel(sigma_t);
    for (int c = 0; c < 3; ++c) {
        out.sigma_t[c] = sigma_t[c] / top;
        out.albedo[c] = m.sigma_s[c] / sigma_t[c];
    }
    out.scale = top * unit_mm;
    out.g = m.g;
    return out;
}

double cycles_single_scattering_albedo(double A, double g) {
    // Chiang, Kutz, Burley 2016 ("Practical and Controllable Subsurface Scattering for Production
    // Path Tracing") with the anisotropic coefficients of Cycles 3.4's subsurface_random_walk_remap.
    // Each coefficient of the fit is a polynomial of degree 7 in g (two of them exponentiated).
    auto poly = [g](std::array<double, 8> c) {
        double v = 0;
        for (int k = 7; k >= 0; --k) v = v * g + c[k];
        return v;
    };
    const double a = poly({1.8260523782, -1.28451056436, -1.79904629312, 9.19393289202, -22.8215585862,
                           32.0234874259, -23.6264803333, 7.21067002658});
    const double b = 4.98511194385 + 0.127355959438 * std::exp(poly({0, 31.1491581433, -201.847017512, 841.576016723,
                                                                      -2018.09288505, 2731.71560286, -1935.41424244,
                                                                      559.009054474}));
    const double c = poly({1.09686102424, -0.394704063468, 1.05258115941, -8.83963712726, 28.8643230661,
                           -46.8802913581, 38.5402837518, -12.7181042538});
    const double d = poly({0.496310210422, 0.360146581622, -2.15139309747, 17.8896899217, -55.2984010333,
                           82.065982243, -58.5106008578, 15.8478295021});
    const double e = 4.23190299701 + 0.00310603949088 * std::exp(poly({0, 76.7316253952, -594.356773233,
                                                                        2448.8834203, -5576.68528998, 7116.60171912,
                                                                        -4763.54467887, 1303.5318055}));
    const double f = poly({2.40602999408, -2.51814844609, 9.18494908356, -79.2191708682, 259.082868209,
                           -403.613804597, 302.85712436, -87.4370473567});
    const double blend = std::pow(A, 0.25);
    const double alpha = (1 - blend) * a * std::pow(std::atan(b * A), c) + blend * d * std::pow(std::atan(e * A), f);
    return std::clamp(alpha, 0.0, 0.999999);
}

CyclesSubsurface cycles_subsurface(const DipoleMaterial& m, double unit_mm) {
    CyclesSubsurface out;
    out.anisotropy = m.g;
    out.ior = m.eta;
    for (int c = 0; c < 3; ++c) {
        const double sigma_t = (m.sigma_a[c] + m.sigma_s[c]) * unit_mm;  // per scene unit
        out.radius[c] = 1 / (sigma_t * (1 - m.g));
        const double target = m.sigma_s[c] / (m.sigma_a[c] + m.sigma_s[c]);
        double lo = 0, hi = 1;
        for (int i = 0; i < 60; ++i) {
            const double mid = 0.5 * (lo + hi);
            (cycles_single_scattering_albedo(mid, m.g) < target ? lo : hi) = mid;
        }
        out.color[c] = 0.5 * (lo + hi);
    }
    return out;
}

double highlight_ggx_alpha(double highlight_angle_deg) {
    return ggx_alpha_for_phong_exponent(phong_exponent(highlight_angle_deg));
}

BlenderLight blender_point_light(const Rgb& intensity) {
    BlenderLight out;
    const double top = max_channel(intensity);
    if (top <= 0) return out;
    out.color = intensity * (1 / top);
    out.energy = 4 * kPi * top;
    return out;
}

BlenderLight blender_sun_light(const Rgb& irradiance) {
    BlenderLight out;
    const double top = max_channel(irradiance);
    if (top <= 0) return out;
    out.color = irradiance * (1 / top);
    out.energy = top;
    return out;
}

double principled_specular(double eta) {
    const double f0 = (eta - 1) / (eta + 1);
    return f0 * f0 / 0.08;
}

BlenderCoatedDiffuse blender_coated_diffuse(const PlasticMaterial& m) {
    const PlasticCoating coating = compute_plastic_coating(m.alpha, m.eta);
    auto principled_factor = [](double mu) { return 1 - 0.5 * std::pow(1 - mu, 5); };
    // light_scale: int t(mu) mu dmu / int (1 - 0.5 (1 - mu)^5) mu dmu over [0, 1], by Gauss-Legendre
    // per table interval (t is linear there, the other factor a polynomial of degree 6: exact).
    const GaussLegendre<8> rule;
    double num = 0, den = 0;
    const int n = PlasticCoating::kTable - 1;
    for (int j = 0; j < n; ++j) {
        const double a = double(j) / n, b = double(j + 1) / n;
        for (int k = 0; k < 8; ++k) {
            const double mu = a + (b - a) * rule.x[k], w = (b - a) * rule.w[k];
            num += w * coating.t(mu) * mu;
            den += w * principled_factor(mu) * mu;
        }
    }
    BlenderCoatedDiffuse out;
    out.light_scale = num / den;
    out.base = coating.base(m) * (out.light_scale / (m.eta * m.eta));
    // 32 stops (Blender's colour ramp holds at most 32), denser towards grazing where t falls
    // fastest: mu_k = 1 - (1 - k / 31)^2.
    for (int k = 0; k < 32; ++k) {
        const double s = 1 - double(k) / 31;
        const double mu = k == 31 ? 1.0 : 1 - s * s;
        out.view_ramp.emplace_back(mu, coating.t(mu) / principled_factor(mu));
    }
    out.specular = principled_specular(m.eta);
    out.roughness = std::sqrt(m.alpha);
    return out;
}

}  // namespace matfit::exporting
