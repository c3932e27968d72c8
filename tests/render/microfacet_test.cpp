// The rough dielectric interface (render/microfacet.h) against independent checks: the GGX
// distribution's normalisation, reciprocity, energy, and its smooth limit, the exact Fresnel
// reflectance, by numerical integration over the hemisphere.
#include <gtest/gtest.h>

#include <cmath>

#include "matfit/core/rng.h"
#include "matfit/render/microfacet.h"

namespace matfit {
namespace {

// Integrates g(h) over the hemisphere of half vectors h with the substitution theta_h =
// atan(alpha u), u = tan(pi s / 2), s uniform in (0, 1): D(h) sin theta_h is smooth in s for every
// alpha (midpoint rule, n_theta x n_phi).
template <typename G>
double integrate_half_vectors(double alpha, int n_theta, int n_phi, G&& g) {
    double sum = 0;
    for (int i = 0; i < n_theta; ++i) {
        const double s = (i + 0.5) / n_theta, u = std::tan(0.5 * kPi * s);
        const double theta = std::atan(alpha * u);
        const double jac = alpha / (1 + alpha * alpha * u * u) * 0.5 * kPi * (1 + u * u) / n_theta;  // d theta
        for (int j = 0; j < n_phi; ++j) {
            const double phi = 2 * kPi * (j + 0.5) / n_phi;
            const Vec3 h{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
            sum += g(h) * std::sin(theta) * jac * (2 * kPi / n_phi);
        }
    }
    return sum;
}

// The directional albedo int f(wi, wo) cos theta_o d wo, in half-vector space (d wo = 4 (wi.h) d h).
double albedo(double theta_i, double alpha, double eta) {
    const Vec3 n{0, 0, 1}, wi{std::sin(theta_i), 0, std::cos(theta_i)};
    return integrate_half_vectors(alpha, 600, 256, [&](const Vec3& h) {
        const double i_dot_h = dot(wi, h);
        if (i_dot_h <= 0) return 0.0;
        const Vec3 wo = 2 * i_dot_h * h - wi;
        return microfacet_reflection(wi, wo, n, alpha, eta) * wo.z * 4 * i_dot_h;
    });
}

}  // namespace

TEST(Microfacet, GgxProjectedAreaIsOne) {
    for (double alpha : {1e-3, 0.05, 0.3, 1.0}) {
        const double area =
            integrate_half_vectors(alpha, 4000, 1, [&](const Vec3& h) { return ggx_distribution(h.z, alpha) * h.z; });
        EXPECT_NEAR(area, 1.0, 1e-6) << alpha;
    }
}

TEST(Microfacet, SmithMaskingIsOneAtNormalIncidenceAndFallsToZeroAtGrazing) {
    EXPECT_EQ(ggx_smith_g1(1.0, 1.0, 0.5), 1.0);
    EXPECT_EQ(ggx_smith_g1(0.5, -0.1, 0.5), 0.0);  // the back of the microfacet
    // tan^2 = 3 at 60 degrees: 2 / (1 + sqrt(1 + 3 alpha^2)), by hand for alpha = 1: 2 / 3.
    EXPECT_NEAR(ggx_smith_g1(0.5, 0.5, 1.0), 2.0 / 3.0, 1e-15);
    EXPECT_LT(ggx_smith_g1(1e-4, 1e-4, 0.3), 1e-2);
}

TEST(Microfacet, ReflectionIsReciprocal) {
    const Vec3 n{0, 0, 1};
    Rng rng(7, 0, 0);
    for (int k = 0; k < 200; ++k) {
        auto direction = [&] {
            const double z = rng.uniform(0.01, 1.0), phi = rng.uniform(0.0, 2 * kPi), r = std::sqrt(1 - z * z);
            return Vec3{r * std::cos(phi), r * std::sin(phi), z};
        };
        const Vec3 a = direction(), b = direction();
        const double alpha = rng.uniform(0.01, 1.0), eta = rng.uniform(1.0, 3.0);
        const double ab = microfacet_reflection(a, b, n, alpha, eta), ba = microfacet_reflection(b, a, n, alpha, eta);
        EXPECT_NEAR(ab, ba, 1e-12 * std::max(1.0, ab)) << k;
    }
}

// Energy: the interface never reflects more than arrives, at any angle and roughness, even where
// the Fresnel factor is 1 (eta -> infinity: F = 1 - O(1 / eta)); a smooth one reflects all of it
// at normal incidence (single scattering loses energy only as the surface roughens).
TEST(Microfacet, DirectionalAlbedoIsAtMostOne) {
    for (double alpha : {0.01, 0.1, 0.5, 1.0})
        for (double theta_deg : {0.0, 30.0, 60.0, 80.0, 89.0}) {
            const double a = albedo(theta_deg * kPi / 180, alpha, 1e6);
            EXPECT_GT(a, 0.0);
            EXPECT_LE(a, 1.0) << alpha << " " << theta_deg;
        }
    EXPECT_NEAR(albedo(0, 0.01, 1e6), 1.0, 1e-3);
    EXPECT_LT(albedo(0, 1.0, 1e6), 0.95);
}

// The smooth limit: as alpha -> 0 the albedo is the mirror's, the exact Fresnel reflectance.
TEST(Microfacet, SmoothLimitIsTheFresnelReflectance) {
    for (double eta : {1.1, 1.5, 2.5})
        for (double theta_deg : {0.0, 45.0, 75.0}) {
            const double theta = theta_deg * kPi / 180;
            EXPECT_NEAR(albedo(theta, 1e-4, eta) / fresnel_fr(eta, std::cos(theta)), 1.0, 1e-4)
                << eta << " " << theta_deg;
        }
}

}  // namespace matfit
