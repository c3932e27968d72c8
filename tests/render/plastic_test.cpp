// The plastic model (render/plastic.h) against independent checks: the coating's tables against a
// brute-force integration over the microfacet normals, their smooth limit against the exact
// Fresnel reflectance, energy and reciprocity of the BSDF by integration over the hemisphere, and
// the fit path's terms against the reference renderer.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "matfit/core/rng.h"
#include "matfit/render/microfacet.h"
#include "matfit/render/plastic.h"
#include "matfit/render/plastic_grid.h"
#include "matfit/render/plastic_quadrature.h"
#include "matfit/render/renderer.h"

namespace matfit {
namespace {

// The rough interface's transmittance and reflectance at cosine mu, integrated directly over the
// microfacet normals m (theta_m = atan(alpha u), u = tan(pi s / 2), midpoint rule; the same
// substitution as microfacet_test.cpp), weighting each by the density of normals visible from wi,
// D(m) G1(wi, m) (wi.m) / cos_i, and each outgoing direction by its own G1 (Walter 2007 eq. 18-21).
struct Brute {
    double t = 0, r_out = 0, r_in = 0;
};
Brute brute_force(double mu, double alpha, double eta, int n_theta = 1200, int n_phi = 600) {
    const Vec3 wi{std::sqrt(1 - mu * mu), 0, mu};
    Brute out;
    for (int i = 0; i < n_theta; ++i) {
        const double s = (i + 0.5) / n_theta, u = std::tan(0.5 * kPi * s), theta = std::atan(alpha * u);
        const double jac = alpha / (1 + alpha * alpha * u * u) * 0.5 * kPi * (1 + u * u) / n_theta;
        for (int j = 0; j < n_phi; ++j) {
            const double phi = 2 * kPi * (j + 0.5) / n_phi;
            const Vec3 m{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
            const double c = dot(wi, m);
            if (c <= 0) continue;
            const double w = ggx_distribution(m.z, alpha) * ggx_smith_g1(mu, c, alpha) * c / mu * std::sin(theta) *
                             jac * (2 * kPi / n_phi);
            const Vec3 wr = 2 * c * m - wi;
            if (wr.z > 0) {
                out.r_out += w * fresnel_fr(eta, c) * ggx_smith_g1(wr.z, c, alpha);
                out.r_in += w * fresnel_reflectance(c, eta, 1) * ggx_smith_g1(wr.z, c, alpha);
            }
            const double ct2 = 1 - (1 - c * c) / (eta * eta);
            if (ct2 > 0) {
                const Vec3 wt = -wi / eta + (c / eta - std::sqrt(ct2)) * m;
                if (wt.z < 0) out.t += w * (1 - fresnel_fr(eta, c)) * ggx_smith_g1(wt.z, dot(wt, m), alpha);
            }
        }
    }
    return out;
}

double node(int j) { return std::max(1e-6, double(j) / (PlasticCoating::kTable - 1)); }

// A unit sphere at the origin seen from +z by a w x w orthographic camera.
Scene sphere_scene(int w) {
    Scene s;
    s.camera.type = Camera::Type::orthographic;
    s.camera.eye = {0, 0, 5};
    s.camera.look_at = {0, 0, 0};
    s.camera.view_height = 2.5;
    s.camera.width = s.camera.height = w;
    s.shapes.push_back(Sphere{{0, 0, 0}, 1.0});
    return s;
}

}  // namespace

// The tables of compute_plastic_coating (interpolated in the grid for alpha >= 0.02, by the 24 x 24
// quadrature below: alpha 0.008) against the brute-force sum over normals: t within 1e-4, E within
// 1e-3, the accuracy docs/models.md quotes.
TEST(PlasticCoating, TablesMatchABruteForceIntegralOverTheMicrofacetNormals) {
    for (double alpha : {0.008, 0.02, 0.2, 0.7}) {
        for (double eta : {1.1, 1.5, 2.5}) {
            const PlasticCoating c = compute_plastic_coating(alpha, eta);
            for (int j : {3, 20, 45, 63}) {
                const Brute b = brute_force(node(j), alpha, eta, 600, 300);
                EXPECT_NEAR(c.transmittance[j], b.t, 1e-4) << alpha << " " << eta << " " << node(j);
                EXPECT_NEAR(c.reflectance[j], b.r_out, 1e-3) << alpha << " " << eta << " " << node(j);
            }
        }
    }
}

// The grid (render/plastic_grid.h) against the quadrature it was computed by (96 x 96 nodes) at
// random (alpha, eta) over its box, log-uniform in alpha and eta - 1: t within 1e-5, E within 3e-4
// and Fdr_int within 6e-4 (measured at 400 points: 3.3e-6, 1.1e-4 and 2.9e-4; the 24 x 24
// quadrature a candidate computed before is 5.1e-6, 1.2e-3 and 3.2e-3 from it). At the grid's
// nodes it is the node's integrals to float rounding, and outside the box compute_plastic_coating
// is the 24 x 24 quadrature.
TEST(PlasticCoating, GridMatchesItsQuadratureInsideTheSearchBox) {
    Rng rng(2024);
    for (int trial = 0; trial < 60; ++trial) {
        const double alpha =
            plastic_grid::kAlphaMin * std::pow(plastic_grid::kAlphaMax / plastic_grid::kAlphaMin, rng.uniform());
        const double eta = 1 + (plastic_grid::kEtaMin - 1) *
                                   std::pow((plastic_grid::kEtaMax - 1) / (plastic_grid::kEtaMin - 1), rng.uniform());
        ASSERT_TRUE(plastic_grid::contains(alpha, eta));
        const PlasticCoating c = compute_plastic_coating(alpha, eta);
        const CoatingIntegrals q = integrate_coating<plastic_grid::kQuadratureNodes>(alpha, eta);
        for (int j = 0; j < PlasticCoating::kTable; ++j) {
            EXPECT_NEAR(c.transmittance[j], q.transmittance[j], 1e-5) << alpha << " " << eta << " " << j;
            EXPECT_NEAR(c.reflectance[j], q.reflectance[j], 3e-4) << alpha << " " << eta << " " << j;
        }
        EXPECT_NEAR(c.internal_reflectance, q.internal_reflectance, 6e-4) << alpha << " " << eta;
    }
    for (const auto& [a, e] : {std::pair{0, 0}, {7, 31}, {44, 59}, {20, 0}, {44, 12}}) {
        const double alpha = plastic_grid::node_alpha(a), eta = plastic_grid::node_eta(e);
        const CoatingIntegrals g = plastic_grid::interpolate(alpha, eta),
                               q = integrate_coating<plastic_grid::kQuadratureNodes>(alpha, eta);
        for (int j = 0; j < PlasticCoating::kTable; ++j) {
            EXPECT_NEAR(g.transmittance[j], q.transmittance[j], 1e-6) << a << " " << e << " " << j;
            EXPECT_NEAR(g.reflectance[j], q.reflectance[j], 1e-6) << a << " " << e << " " << j;
        }
        EXPECT_NEAR(g.internal_reflectance, q.internal_reflectance, 1e-6) << a << " " << e;
    }
    for (const auto& [alpha, eta] : {std::pair{0.0199, 1.5}, {0.3, 1.005}, {0.3, 3.2}}) {
        ASSERT_FALSE(plastic_grid::contains(alpha, eta));
        const PlasticCoating c = compute_plastic_coating(alpha, eta);
        const CoatingIntegrals q = integrate_coating<24>(alpha, eta);
        EXPECT_EQ(c.transmittance, q.transmittance) << alpha << " " << eta;
        EXPECT_EQ(c.internal_reflectance, q.internal_reflectance) << alpha << " " << eta;
    }
}

// alpha -> 0: the coating is a smooth interface: t = 1 - F, E = F (the exact Fresnel reflectance),
// and Fdr_int Mitsuba's estimate 2 mean_j F_int(mu_j) mu_j, which lies within 2% below the
// hemispherical integral 2 int F_int mu dmu (Simpson, 200000 intervals).
TEST(PlasticCoating, SmoothLimitIsTheFresnelInterface) {
    for (double eta : {1.2, 1.5, 2.0}) {
        const PlasticCoating c = compute_plastic_coating(1e-4, eta);
        double estimate = 0;
        for (int j = 0; j < PlasticCoating::kTable; ++j) {
            estimate += 2 * fresnel_reflectance(node(j), eta, 1) * node(j) / PlasticCoating::kTable;
            // Not at exactly grazing incidence (mu = 1e-6), where the masking of the reflected
            // direction takes part of the reflection for any roughness.
            if (j == 0) continue;
            EXPECT_NEAR(c.transmittance[j], 1 - fresnel_fr(eta, node(j)), 2e-4) << eta << " " << node(j);
            EXPECT_NEAR(c.reflectance[j], fresnel_fr(eta, node(j)), 2e-4) << eta << " " << node(j);
        }
        EXPECT_NEAR(c.internal_reflectance, estimate, 1e-3) << eta;
        const int n = 200000;
        double integral = 0;
        for (int i = 0; i <= n; ++i) {
            const double mu = double(i) / n, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
            integral += w * 2 * fresnel_reflectance(mu, eta, 1) * mu / (3.0 * n);
        }
        EXPECT_LT(c.internal_reflectance, integral) << eta;
        EXPECT_GT(c.internal_reflectance, 0.98 * integral) << eta;
        // And the energy identity of a smooth interface: 1 - Fdr_ext = eta^2 (1 - Fdr_int)
        // (both integrals exact), which makes the smooth plastic's diffuse albedo t(cos_i).
        double external = 0;
        for (int i = 0; i <= n; ++i) {
            const double mu = double(i) / n, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
            external += w * 2 * fresnel_fr(eta, mu) * mu / (3.0 * n);
        }
        EXPECT_NEAR(1 - external, eta * eta * (1 - integral), 1e-6) << eta;
    }
}

TEST(PlasticCoating, InternalReflectanceMatchesItsIntegralAtEveryRoughness) {
    // Fdr_int from the brute-force R_int at Mitsuba's 64 cosines, for a rough coating: within the
    // 1.1e-3 measured over the bounds (docs/models.md), with the brute force's own error.
    for (double alpha : {0.1, 0.5}) {
        const double eta = 1.5;
        const PlasticCoating c = compute_plastic_coating(alpha, eta);
        double estimate = 0;
        for (int j = 0; j < PlasticCoating::kTable; j += 1)
            estimate += 2 * brute_force(node(j), alpha, eta, 300, 200).r_in * node(j) / PlasticCoating::kTable;
        EXPECT_NEAR(c.internal_reflectance, estimate, 1.5e-3) << alpha;
    }
}

// The directional albedo int f cos dwo for kd = 1 stays at or below 1 at every angle (midpoint
// rule in cos theta_o and phi_o, fine enough to resolve the sharpest lobe tested).
TEST(Plastic, AlbedoOfAWhiteBaseIsAtMostOneAtEveryAngle) {
    const Vec3 n{0, 0, 1};
    for (bool nonlinear : {false, true}) {
        for (double alpha : {0.05, 0.3, 1.0}) {
            for (double eta : {1.05, 1.5, 3.0}) {
                const PlasticMaterial m{.kd = {1, 1, 1}, .alpha = alpha, .eta = eta, .ks = 1, .nonlinear = nonlinear};
                const PlasticCoating c = compute_plastic_coating(alpha, eta);
                for (double cos_i : {0.05, 0.3, 0.7, 1.0}) {
                    const Vec3 wi{std::sqrt(1 - cos_i * cos_i), 0, cos_i};
                    const int n_mu = 800, n_phi = 400;
                    double albedo = 0;
                    for (int a = 0; a < n_mu; ++a) {
                        const double mu = (a + 0.5) / n_mu, s = std::sqrt(1 - mu * mu);
                        for (int b = 0; b < n_phi; ++b) {
                            const double phi = 2 * kPi * (b + 0.5) / n_phi;
                            const Vec3 wo{s * std::cos(phi), s * std::sin(phi), mu};
                            albedo += plastic_eval(wi, wo, n, m, c).r * (1.0 / n_mu) * (2 * kPi / n_phi);
                        }
                    }
                    EXPECT_LE(albedo, 1.0) << nonlinear << " " << alpha << " " << eta << " " << cos_i;
                    // and at least the coating's own reflection (the base adds light, never takes it)
                    EXPECT_GT(albedo, c.e(cos_i) - 1e-3) << nonlinear << " " << alpha << " " << eta << " " << cos_i;
                }
            }
        }
    }
}

TEST(Plastic, IsReciprocal) {
    Rng rng(11);
    const Vec3 n{0, 0, 1};
    for (int trial = 0; trial < 200; ++trial) {
        const PlasticMaterial m{.kd = {rng.uniform(), rng.uniform(), rng.uniform()},
                                .alpha = rng.uniform(0.01, 1),
                                .eta = rng.uniform(1.01, 3),
                                .ks = rng.uniform(),
                                .nonlinear = trial % 2 == 1};
        const auto c = plastic_coating(m.alpha, m.eta);
        auto dir = [&] {
            const double mu = rng.uniform(0.01, 1), phi = rng.uniform(0, 2 * kPi), s = std::sqrt(1 - mu * mu);
            return Vec3{s * std::cos(phi), s * std::sin(phi), mu};
        };
        const Vec3 a = dir(), b = dir();
        const Rgb ab = plastic_eval(a, b, n, m, *c) * (1 / b.z), ba = plastic_eval(b, a, n, m, *c) * (1 / a.z);
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(ab[ch], ba[ch], 1e-12 * std::max(1.0, ab[ch])) << trial;
    }
}

// The fit path against the reference renderer, with shadows, two lights, ambient light and
// several samples per pixel, at random materials across the bounds (as Phong's, 1e-5).
// Both ways of summing a pixel's lights: lights of two colours (per channel), and lights of one
// chromaticity (scalar sums, the magnitudes in the pairs' weights).
TEST(Plastic, ShadingCacheMatchesTheReferenceRendererAtRandomMaterials) {
    for (const bool one_chromaticity : {false, true}) {
        Scene s = sphere_scene(40);
        s.shapes.push_back(Sphere{{0.9, 0.6, 0.9}, 0.3});  // casts a shadow and occludes ambient light
        s.lights.push_back(PointLight{{3, 3, 4}, Rgb(20, 18, 15)});
        s.lights.push_back(DirectionalLight{normalize(Vec3{1, 0.2, -1}),  // unit, as scene files give it
                                            one_chromaticity ? Rgb(0.4, 0.36, 0.3) : Rgb(0.3, 0.4, 0.5)});
        s.exposure = 0.7;
        const RayScene rays(s);
        const auto px = visible_pixels(s, rays);
        ASSERT_GT(px.size(), 400u);
        for (double ambient : {0.0, 0.1}) {
            s.ambient = Rgb(ambient, 0.8 * ambient, 0.6 * ambient);
            for (int spp : {1, 3}) {
                const RenderOptions options{.samples_per_pixel = spp};
                const ShadingCache cache(s, rays, px, PlasticMaterial{}, options);
                Rng rng(5, spp, ambient > 0);
                for (int trial = 0; trial < 6; ++trial) {
                    const PlasticMaterial m{.kd = {rng.uniform(), rng.uniform(), rng.uniform()},
                                            .alpha = std::exp(rng.uniform(std::log(0.005), 0.0)),
                                            .eta = rng.uniform(1.01, 3),
                                            .ks = rng.uniform(),
                                            .nonlinear = trial % 2 == 1};
                    const Image ref = render(s, rays, m, options);
                    const Image fast = cache.image(m);
                    for (std::uint32_t p : px)
                        for (int c = 0; c < 3; ++c)
                            ASSERT_NEAR(fast.at(p)[c], ref.at(p)[c], 1e-5 * std::max(1e-3, ref.at(p)[c]))
                                << p << " alpha " << m.alpha << " eta " << m.eta << " ambient " << ambient << " spp "
                                << spp << " one chromaticity " << one_chromaticity;
                }
            }
        }
    }
}

// Ambient light on an unoccluded convex object: the cosine integral is exact, kd' t(cos_i) / (pi
// eta^2) 2 pi int t mu dmu + ks E(cos_i), by hand from the tables.
TEST(Plastic, AmbientLightOnAnUnoccludedSphere) {
    Scene s = sphere_scene(9);
    s.ambient = Rgb(0.5, 0.5, 0.5);
    const RayScene rays(s);
    const PlasticMaterial m{.kd = {0.4, 0.4, 0.4}, .alpha = 0.2, .eta = 1.4, .ks = 1};
    const PlasticCoating c = compute_plastic_coating(m.alpha, m.eta);
    const auto hit = rays.intersect(Ray{{0, 0, 5}, {0, 0, -1}});
    ASSERT_TRUE(hit.has_value());
    double integral = 0;  // 2 pi int_0^1 t(mu) mu dmu, midpoint rule on the piecewise-linear table
    for (int i = 0; i < 100000; ++i) {
        const double mu = (i + 0.5) / 100000;
        integral += 2 * kPi * c.t(mu) * mu / 100000;
    }
    const double expected = 0.5 * (c.base(m).r * c.t(1) / (kPi * m.eta * m.eta) * integral + c.e(1));
    EXPECT_NEAR(shade_plastic(s, rays, *hit, {0, 0, 1}, m, c, 32).r, expected, 1e-9);
    // A second sphere beside it blocks part of the sky: less light.
    s.shapes.push_back(Sphere{{1.6, 0, 0}, 0.5});
    const RayScene rays2(s);
    const auto side = rays2.intersect(Ray{{0.9, 0, 5}, {0, 0, -1}});
    ASSERT_TRUE(side.has_value());
    Scene alone = s;
    alone.shapes.pop_back();
    const RayScene rays1(alone);
    EXPECT_LT(shade_plastic(s, rays2, *side, {0, 0, 1}, m, c, 32).r,
              shade_plastic(alone, rays1, *side, {0, 0, 1}, m, c, 32).r * 0.99);
}

// The fit path's table lookup (plastic_kernels::lerp_table, AVX-512 permutes where the CPU has them)
// against the portable loop, bit for bit, at every length from 0 to 40 (whole vectors and tails),
// and both against PlasticCoating::lerp in double (an independent formula: (1 - w) t_i + w t_i+1)
// within single precision's rounding: at the nodes, between them, at 0 and at 1.
TEST(PlasticCoating, TableLookupOfTheFitPathMatchesTheInterpolationInDouble) {
    const PlasticCoating coating = compute_plastic_coating(0.3, 1.5);
    float t[PlasticCoating::kTable], d[PlasticCoating::kTable];
    for (int i = 0; i < PlasticCoating::kTable; ++i) t[i] = static_cast<float>(coating.transmittance[i]);
    for (int i = 0; i + 1 < PlasticCoating::kTable; ++i) d[i] = t[i + 1] - t[i];
    d[PlasticCoating::kTable - 1] = 0;
    Rng rng(11, 0, 0, 0);
    std::vector<float> c;
    for (int i = 0; i < PlasticCoating::kTable; ++i) c.push_back(static_cast<float>(i) / (PlasticCoating::kTable - 1));
    while (c.size() < 400) c.push_back(static_cast<float>(rng.uniform()));
    c.push_back(0.0f);
    c.push_back(1.0f);
    for (std::size_t n = 0; n <= 40; ++n) {
        std::vector<float> fast(n + 1, -1.0f), portable(n + 1, -2.0f);
        plastic_kernels::lerp_table(t, d, c.data() + 3, n, fast.data());
        plastic_kernels::lerp_table_portable(t, d, c.data() + 3, n, portable.data());
        for (std::size_t j = 0; j < n; ++j)
            ASSERT_EQ(std::bit_cast<std::uint32_t>(fast[j]), std::bit_cast<std::uint32_t>(portable[j]))
                << n << " " << j;
        EXPECT_EQ(fast[n], -1.0f);  // nothing written past n
    }
    std::vector<float> out(c.size());
    plastic_kernels::lerp_table(t, d, c.data(), c.size(), out.data());
    for (std::size_t j = 0; j < c.size(); ++j)
        EXPECT_NEAR(out[j], PlasticCoating::lerp(coating.transmittance, c[j]), 4e-7) << "cosine " << c[j];
}

}  // namespace matfit
