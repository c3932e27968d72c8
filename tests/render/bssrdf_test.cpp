#include <gtest/gtest.h>

#include <cmath>

#include "matfit/render/bssrdf.h"
#include "matfit/render/profile.h"

namespace matfit {

// Composite Simpson rule on [a, b] with n (even) intervals.
template <typename F>
double simpson(F f, double a, double b, int n) {
    const double h = (b - a) / n;
    double s = f(a) + f(b);
    for (int i = 1; i < n; ++i) s += f(a + i * h) * (i % 2 ? 4 : 2);
    return s * h / 3;
}

TEST(Fresnel, NormalIncidenceIsTheSquaredRatio) {
    for (double eta : {1.1, 1.3, 1.5, 2.0}) {
        const double r0 = (eta - 1) * (eta - 1) / ((eta + 1) * (eta + 1));
        EXPECT_NEAR(fresnel_fr(eta, 1.0), r0, 1e-14);
        EXPECT_NEAR(fresnel_ft(eta, 1.0), 1 - r0, 1e-14);
    }
}

TEST(Fresnel, GrazingIsTotalAndBrewsterKillsP) {
    EXPECT_NEAR(fresnel_fr(1.5, 0.0), 1.0, 1e-12);
    // At Brewster's angle tan(theta) = eta, rp = 0 so Fr = rs^2 / 2.
    const double eta = 1.5, th = std::atan(eta), ci = std::cos(th);
    const double ct = std::sqrt(1 - std::pow(std::sin(th) / eta, 2));
    const double rs = (ci - eta * ct) / (ci + eta * ct);
    EXPECT_NEAR(fresnel_fr(eta, ci), 0.5 * rs * rs, 1e-14);
    // Inside the denser medium past the critical angle: total internal reflection.
    EXPECT_EQ(fresnel_reflectance(std::cos(0.8), 1.5, 1.0), 1.0);
}

TEST(Fresnel, DiffusePolynomialMatchesTheCosineWeightedInternalIntegral) {
    // F_dr approximates the hemispherical (cosine-weighted) Fresnel reflectance of light inside
    // the medium meeting the boundary to air: int 2 cos sin Fr(eta -> 1) dtheta.
    for (double eta : {1.2, 1.3, 1.4, 1.5}) {
        const double integral = simpson(
            [&](double th) { return 2 * std::cos(th) * std::sin(th) * fresnel_reflectance(std::cos(th), eta, 1.0); }, 0,
            kPi / 2, 20000);
        EXPECT_NEAR(diffuse_fresnel_reflectance(eta), integral, 0.01) << eta;
    }
}

TEST(HenyeyGreenstein, IntegratesToOneWithMeanCosineG) {
    for (double g : {-0.7, 0.0, 0.3, 0.9}) {
        const double norm = simpson([&](double mu) { return 2 * kPi * henyey_greenstein(mu, g); }, -1, 1, 200000);
        const double mean = simpson([&](double mu) { return 2 * kPi * mu * henyey_greenstein(mu, g); }, -1, 1, 200000);
        EXPECT_NEAR(norm, 1.0, 1e-6) << g;
        EXPECT_NEAR(mean, g, 1e-6) << g;
    }
}

struct Medium {
    double sigma_s, sigma_a, g, eta;
};

TEST(Dipole, RdOverThePlaneEqualsTheClosedFormTotalReflectance) {
    for (const Medium& m :
         {Medium{2.19, 0.0021, 0.0, 1.3}, Medium{0.74, 0.032, 0.0, 1.3}, Medium{7.38, 0.0002, 0.5, 1.5},
          Medium{0.18, 0.061, 0.2, 1.4}, Medium{1.0, 1.0, 0.0, 1.3}}) {
        const RadialProfile d(m.sigma_s, m.sigma_a, m.g, m.eta);
        // Integrate in u = log(r) to resolve both the peak near 0 and the long tail.
        const double numeric = simpson(
            [&](double u) {
                const double r = std::exp(u);
                return 2 * kPi * r * d.rd(r) * r;
            },
            std::log(1e-7), std::log(200.0 / d.sigma_tr + 50 * d.z_v), 400000);
        EXPECT_NEAR(numeric / d.rd_total(), 1.0, 1e-3) << m.sigma_s << " " << m.sigma_a;
        // The closed-form disc integral agrees with both.
        EXPECT_NEAR(d.rd_disc(1e6) / d.rd_total(), 1.0, 1e-9);
        const double half = simpson([&](double r) { return 2 * kPi * r * d.rd(r); }, 0, 0.7, 20000);
        EXPECT_NEAR(d.rd_disc(0.7) / half, 1.0, 1e-8);
    }
}

TEST(Dipole, TableOneQuantities) {
    const RadialProfile d(2.0, 0.5, 0.5, 1.3);
    EXPECT_DOUBLE_EQ(d.sigma_s_prime, 1.0);
    EXPECT_DOUBLE_EQ(d.sigma_t_prime, 1.5);
    EXPECT_DOUBLE_EQ(d.alpha_prime, 1.0 / 1.5);
    EXPECT_DOUBLE_EQ(d.sigma_tr, std::sqrt(3 * 0.5 * 1.5));
    const double fdr = -1.440 / 1.69 + 0.710 / 1.3 + 0.668 + 0.0636 * 1.3;
    const double a = (1 + fdr) / (1 - fdr);
    EXPECT_DOUBLE_EQ(d.z_r, 1 / 1.5);
    EXPECT_NEAR(d.z_v, (1 / 1.5) * (1 + 4 * a / 3), 1e-15);
}

}  // namespace matfit
