// The export's numbers (export/conversions.h) against hand computations and independent checks.
#include "matfit/export/conversions.h"

#include <gtest/gtest.h>

#include <cmath>

#include "matfit/render/microfacet.h"
#include "matfit/render/plastic.h"

namespace matfit::exporting {
namespace {

TEST(ExportConversions, PhongAsDiffusePlusGgxByHand) {
    const PhongMaterial m{.kd = {0.1, 0.2, 0.3}, .ks = 0.3, .highlight_angle_deg = 10};
    const MicrofacetPhong p = phong_as_microfacet(m);
    // rho = pi kd; a = -ln 2 / ln cos 10deg = 45.2776021540; alpha = sqrt(2 / (4 a + 2)).
    EXPECT_NEAR(p.diffuse_albedo.g, 0.2 * 3.14159265358979, 1e-12);
    EXPECT_NEAR(p.ggx_alpha, 0.104510152617461, 1e-12);
    EXPECT_NEAR(p.glossy_weight, 0.0411763723624411, 1e-12);
    // Independent check of the weight: the GGX lobe at normal view and light (render/microfacet.h),
    // times the weight, gives Phong's peak ks per unit irradiance (radiance = f cos_l E).
    const Vec3 n{0, 0, 1};
    const double peak = microfacet_reflection(n, n, n, p.ggx_alpha, /*eta: F = 1 needs eta -> inf*/ 1e9);
    EXPECT_NEAR(p.glossy_weight * peak, m.ks, 1e-6 * m.ks);
}

TEST(ExportConversions, ModifiedPhongOfMitsuba06ByHand) {
    const ModifiedPhong p = phong_as_modified_phong({.kd = {0.1, 0.2, 0.3}, .ks = 0.3, .highlight_angle_deg = 10});
    EXPECT_NEAR(p.exponent, 45.277602154026354, 1e-9);
    // rho_s (n + 2) / (2 pi) = ks: rho_s = 2 pi 0.3 / 47.2776 = 0.0398699491.
    EXPECT_NEAR(p.specular_reflectance.r, 0.0398699491148653, 1e-12);
    EXPECT_NEAR(p.diffuse_reflectance.b, 0.3 * 3.14159265358979, 1e-12);
}

TEST(ExportConversions, Mitsuba3MediumNormalisedByHand) {
    DipoleMaterial m;
    m.sigma_a = {0.1, 0.2, 0.4};
    m.sigma_s = {1.0, 2.0, 3.6};
    m.g = 0.25;
    // unit_mm 10: sigma_t = (1.1, 2.2, 4.0) per mm = 40 per unit at most.
    const Mitsuba3Medium med = mitsuba3_medium(m, 10);
    EXPECT_NEAR(med.scale, 40, 1e-12);
    EXPECT_NEAR(med.sigma_t.r, 0.275, 1e-12);
    EXPECT_NEAR(med.sigma_t.g, 0.55, 1e-12);
    EXPECT_NEAR(med.sigma_t.b, 1.0, 1e-12);
    EXPECT_NEAR(med.albedo.r, 1.0 / 1.1, 1e-12);
    EXPECT_NEAR(med.albedo.b, 0.9, 1e-12);
    EXPECT_EQ(med.g, 0.25);
    // Back to sigma_a, sigma_s per scene unit: sigma_t scale albedo.
    EXPECT_NEAR(med.sigma_t.g * med.scale * med.albedo.g, 2.0 * 10, 1e-9);
    EXPECT_NEAR(med.sigma_t.g * med.scale * (1 - med.albedo.g), 0.2 * 10, 1e-9);
    const Medium pbrt = dipole_medium(m, 10);
    EXPECT_EQ(pbrt.scale, 10);
    EXPECT_EQ(pbrt.sigma_s.b, 3.6);  // the full coefficient, with g beside it
}

TEST(ExportConversions, CyclesRandomWalkInvertsItsAlbedoMap) {
    // The forward map at two points, evaluated by hand from Chiang et al. 2016's fit (Cycles 3.4).
    EXPECT_NEAR(cycles_single_scattering_albedo(0.5, 0), 0.913700742878569, 1e-9);
    EXPECT_NEAR(cycles_single_scattering_albedo(0.8, 0.3), 0.993645666931815, 1e-9);
    DipoleMaterial m;
    m.sigma_a = {0.0021, 0.041, 0.5};
    m.sigma_s = {2.19, 2.62, 3.0};
    m.g = 0.3;
    const CyclesSubsurface s = cycles_subsurface(m, 2.0);  // 2 mm per unit
    for (int c = 0; c < 3; ++c) {
        const double sigma_t = m.sigma_a[c] + m.sigma_s[c];
        // Cycles: sigma_t = 1 / (d (1 - g)) per scene unit.
        EXPECT_NEAR(1 / (s.radius[c] * (1 - m.g)), sigma_t * 2.0, 1e-9 * sigma_t);
        EXPECT_NEAR(cycles_single_scattering_albedo(s.color[c], m.g), m.sigma_s[c] / sigma_t, 1e-9);
        EXPECT_GT(s.color[c], 0);
        EXPECT_LT(s.color[c], 1);
    }
    EXPECT_GT(s.color.r, s.color.g);  // less absorption, brighter
    EXPECT_GT(s.color.g, s.color.b);
}

TEST(ExportConversions, BlenderLightsByHand) {
    const BlenderLight p = blender_point_light({2, 4, 1});
    EXPECT_NEAR(p.energy, 16 * 3.14159265358979, 1e-12);  // 4 pi x 4 W/sr
    EXPECT_EQ(p.color.r, 0.5);
    EXPECT_EQ(p.color.g, 1);
    EXPECT_EQ(p.color.b, 0.25);
    const BlenderLight s = blender_sun_light({0.5, 0.25, 0});
    EXPECT_EQ(s.energy, 0.5);
    EXPECT_EQ(s.color.g, 0.5);
    const BlenderLight off = blender_point_light({0, 0, 0});
    EXPECT_EQ(off.energy, 0);
}

TEST(ExportConversions, PrincipledSpecularGivesBackTheIndex) {
    EXPECT_NEAR(principled_specular(1.5), 0.5, 1e-12);  // F0 = 0.04
    for (double eta : {1.1, 1.33, 1.5, 2.0, 2.9}) {
        // Cycles' index from the Specular input: 2 / (1 - sqrt(0.08 s)) - 1.
        const double s = principled_specular(eta);
        EXPECT_NEAR(2 / (1 - std::sqrt(0.08 * s)) - 1, eta, 1e-12);
    }
}

TEST(ExportConversions, CoatedDiffuseRampIsExactInTheViewAndAlbedoPreserving) {
    const PlasticMaterial m{.kd = {0.6, 0.35, 0.2}, .alpha = 0.08, .eta = 1.5};
    const BlenderCoatedDiffuse b = blender_coated_diffuse(m);
    const PlasticCoating c = compute_plastic_coating(m.alpha, m.eta);
    ASSERT_EQ(b.view_ramp.size(), 32u);
    EXPECT_EQ(b.view_ramp.front().first, 0);
    EXPECT_EQ(b.view_ramp.back().first, 1);
    for (std::size_t k = 1; k < b.view_ramp.size(); ++k) EXPECT_GT(b.view_ramp[k].first, b.view_ramp[k - 1].first);
    // At every stop the Principled diffuse's view factor times the ramp is t(cos_v): the view's
    // transmittance is exact there.
    for (const auto& [mu, f] : b.view_ramp) EXPECT_NEAR(f * (1 - 0.5 * std::pow(1 - mu, 5)), c.t(mu), 1e-12);
    // light_scale against a brute-force midpoint sum of the two cosine-weighted integrals.
    double num = 0, den = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        const double mu = (i + 0.5) / n;
        num += c.t(mu) * mu;
        den += (1 - 0.5 * std::pow(1 - mu, 5)) * mu;
    }
    EXPECT_NEAR(b.light_scale, num / den, 1e-6);
    // base = kd' light_scale / eta^2, kd' = kd / (1 - Fdr_int).
    EXPECT_NEAR(b.base.r, m.kd.r / (1 - c.internal_reflectance) * b.light_scale / (1.5 * 1.5), 1e-12);
    EXPECT_NEAR(b.roughness * b.roughness, m.alpha, 1e-12);
    EXPECT_NEAR(b.specular, 0.5, 1e-12);
}

}  // namespace
}  // namespace matfit::exporting
