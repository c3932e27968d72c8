// The numbers of an export (docs/export.md): matfit's parameters and lights in each renderer's own
// terms. Pure functions, so that each mapping is tested by a hand computation
// (tests/export/conversions_test.cpp); the writers (export.h) only format what these return.
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "matfit/core/color.h"
#include "matfit/render/dipole_material.h"
#include "matfit/render/phong_material.h"
#include "matfit/render/plastic_material.h"

namespace matfit::exporting {

// matfit's Phong (the paper's eq. 1, no 1/pi: radiance kd I cos_l + ks I (R.V)^a) as a Lambertian
// lobe plus a GGX lobe without Fresnel, the form every renderer has.
//   diffuse albedo rho = pi kd (exact: kd I cos_l = (rho / pi) I cos_l);
//   GGX alpha = sqrt(2 / (4 a + 2)): the Phong lobe (R.V)^a ~ exp(-a t^2 / 2) about the mirror
//   direction is Blinn-Phong (N.H)^(4a) (the half vector turns by t / 2), and Beckmann's alpha for a
//   Blinn-Phong exponent n is sqrt(2 / (n + 2)) (Walter et al. 2007, section 5.2), taken for GGX;
//   weight w = ks 4 pi alpha^2: the GGX lobe's peak at normal view and light, D(n) G / (4 cos_i) =
//   1 / (4 pi alpha^2) per unit irradiance, equals Phong's ks. Approximate (measured in docs/export.md).
struct MicrofacetPhong {
    Rgb diffuse_albedo;
    double ggx_alpha = 0;
    double glossy_weight = 0;
};
MicrofacetPhong phong_as_microfacet(const PhongMaterial& m);

// Mitsuba 0.6's `phong` (the modified Phong: rho_s (n + 2) / (2 pi) (R.V)^n times cos_l): n = a,
// rho_s = 2 pi ks / (a + 2), rho_d = pi kd. matfit's highlight has no cos_l: exact where the light is
// along the normal, cos_l times too dark elsewhere.
struct ModifiedPhong {
    Rgb diffuse_reflectance, specular_reflectance;
    double exponent = 0;
};
ModifiedPhong phong_as_modified_phong(const PhongMaterial& m);

// The dipole's medium per scene unit: matfit's coefficients are per mm, a scene unit is unit_mm mm,
// so sigma per unit = sigma per mm x unit_mm (the renderers take `scale` = unit_mm with the per-mm
// values; pbrt-v4 and Mitsuba 0.6 take the full sigma_s and g, as matfit).
struct Medium {
    Rgb sigma_a, sigma_s;  // per mm
    double scale = 1;      // unit_mm: multiplies both to per scene unit
    double g = 0, eta = 1;
};
Medium dipole_medium(const DipoleMaterial& m, double unit_mm);

// Mitsuba 3's homogeneous medium: sigma_t = sigma_a + sigma_s, albedo = sigma_s / sigma_t, the RGB
// value of sigma_t normalised to a largest channel of 1 (values in [0, 1] upsample to spectra in
// every variant) and `scale` = max(sigma_t) x unit_mm (per scene unit).
struct Mitsuba3Medium {
    Rgb sigma_t, albedo;
    double scale = 1;
    double g = 0;
};
Mitsuba3Medium mitsuba3_medium(const DipoleMaterial& m, double unit_mm);

// Cycles' random-walk subsurface scattering (Principled BSDF, "Random Walk (Fixed Radius)"):
// Cycles turns (colour A, radius d, anisotropy g) into sigma_t = 1 / (d (1 - g)) and a
// single-scattering albedo alpha(A, g) by Chiang et al. 2016's fit (Cycles 3.4,
// kernel/integrator/subsurface_random_walk.h, subsurface_random_walk_remap). Inverted here: d =
// 1 / (sigma_t (1 - g)) in scene units, A the root of alpha(A, g) = sigma_s / sigma_t (bisection;
// alpha is increasing in A).
struct CyclesSubsurface {
    Rgb color;   // the surface albedo A per channel
    Rgb radius;  // d per channel, scene units
    double anisotropy = 0, ior = 1;
};
CyclesSubsurface cycles_subsurface(const DipoleMaterial& m, double unit_mm);
// Cycles' forward map alpha(A, g) (the same fit), for the inversion and its test.
double cycles_single_scattering_albedo(double surface_albedo, double g);

// A GGX roughness for the dipole's Phong-like highlight of angle b (the highlight's exponent
// a = phong_exponent(b), then as phong_as_microfacet).
double highlight_ggx_alpha(double highlight_angle_deg);

// Blender's lights (Cycles): a point light of power P watts radiates P / (4 pi) W/sr (Cycles'
// point-light evaluation 1 / (4 pi) per watt), so P = 4 pi I; a sun's strength is its irradiance
// in W/m^2. Light colour = value / max channel, energy = max channel x the factor (a light of zero
// everywhere: colour white, energy 0).
struct BlenderLight {
    Rgb color{1, 1, 1};
    double energy = 0;
};
BlenderLight blender_point_light(const Rgb& intensity);
BlenderLight blender_sun_light(const Rgb& irradiance);

// Blender's Principled BSDF "Specular" for a dielectric of index eta: F0 = ((eta - 1) / (eta + 1))^2
// = 0.08 specular (Cycles derives its Fresnel's index from it: 2 / (1 - sqrt(0.08 s)) - 1 = eta).
double principled_specular(double eta);

// The plastic's diffuse base through its coating in Blender's nodes (docs/export.md, "Plastic in
// Blender"): Cycles' node shaders see the view direction but not the light's, so the view's
// transmittance t(cos_v) is exact (a colour ramp of `view_ramp` stops over cos_v, linear between
// them) and the light's t(cos_l) is replaced by the Principled diffuse's (1 - 0.5 (1 - cos_l)^5)
// times the constant `light_scale`, chosen so that the base's albedo under uniform light is exact:
// light_scale = int t(mu) mu dmu / int (1 - 0.5 (1 - mu)^5) mu dmu. Principled's diffuse is
// base / pi (1 - 0.5 F_l)(1 - 0.5 F_v) cos_l (Burley 2012 at roughness 0, F = (1 - cos)^5), so the
// ramp holds t(mu) / (1 - 0.5 (1 - mu)^5) and base colour = `base` x ramp(cos_v), with `base` =
// kd' light_scale / eta^2 (kd' = PlasticCoating::base).
struct BlenderCoatedDiffuse {
    Rgb base;                                           // kd' / eta^2 x light_scale
    std::vector<std::pair<double, double>> view_ramp;  // (cos_v, factor), increasing cos_v, at most 32
    double light_scale = 1;
    double specular = 0;   // principled_specular(eta)
    double roughness = 0;  // Blender's roughness: alpha = roughness^2
};
BlenderCoatedDiffuse blender_coated_diffuse(const PlasticMaterial& m);

}  // namespace matfit::exporting
