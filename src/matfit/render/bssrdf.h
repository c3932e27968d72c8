// The diffuse-approximation BSSRDF of Jensen, Marschner, Levoy, Hanrahan 2001 (the paper's
// section 3.1.2, eq. 3-6, Table 1): Fresnel terms, the dipole diffuse reflectance Rd(r) and the
// Henyey-Greenstein phase function. Lengths in millimetres, coefficients per millimetre.
#pragma once

#include <cmath>

#include "matfit/core/vec.h"

namespace matfit {

// Exact unpolarised Fresnel reflectance of a dielectric interface for light arriving from a
// medium of index n_from into one of index n_to at cos_i (> 0) to the normal; 1 under total
// internal reflection. (Fresnel equations; e.g. Born & Wolf, or pbrt's FrDielectric.)
inline double fresnel_reflectance(double cos_i, double n_from, double n_to) {
    cos_i = std::min(1.0, std::max(0.0, cos_i));
    const double sin_t = n_from / n_to * std::sqrt(std::max(0.0, 1.0 - cos_i * cos_i));
    if (sin_t >= 1.0) return 1.0;
    const double cos_t = std::sqrt(std::max(0.0, 1.0 - sin_t * sin_t));
    const double rs = (n_from * cos_i - n_to * cos_t) / (n_from * cos_i + n_to * cos_t);
    const double rp = (n_to * cos_i - n_from * cos_t) / (n_to * cos_i + n_from * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// From air (index 1) into the object (relative index eta): the paper's Fr(eta, cos) and Ft = 1 - Fr.
inline double fresnel_fr(double eta, double cos_i) { return fresnel_reflectance(cos_i, 1.0, eta); }
inline double fresnel_ft(double eta, double cos_i) { return 1.0 - fresnel_fr(eta, cos_i); }

// Diffuse Fresnel reflectance, the polynomial fit of Table 1 (Jensen 2001 eq. 12, after Egan &
// Hilgeman): F_dr = -1.440 / eta^2 + 0.710 / eta + 0.668 + 0.0636 eta.
inline double diffuse_fresnel_reflectance(double eta) {
    return -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta;
}

// Henyey-Greenstein phase function of mean cosine g, per steradian:
// p(cos) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2)).
inline double henyey_greenstein(double cos_theta, double g) {
    const double d = 1.0 + g * g - 2.0 * g * cos_theta;
    return (1.0 - g * g) / (4.0 * kPi * d * std::sqrt(d));
}

// The radial profile of Jensen 2001's dipole for one colour channel (Table 1), precomputed from
// (sigma_s, sigma_a, g, eta). Used through RadialProfile (render/profile.h).
struct JensenDipoleProfile {
    double sigma_s_prime;  // (1 - g) sigma_s, 1/mm
    double sigma_t_prime;  // sigma_a + sigma_s', 1/mm
    double alpha_prime;    // sigma_s' / sigma_t'
    double sigma_tr;       // sqrt(3 sigma_a sigma_t') (the square root covers the product)
    double z_r, z_v;       // real and virtual source depths, mm
    double a;              // A = (1 + F_dr) / (1 - F_dr), the boundary condition (Jensen 2001 eq. 8)

    JensenDipoleProfile(double sigma_s, double sigma_a, double g, double eta) {
        sigma_s_prime = (1.0 - g) * sigma_s;
        sigma_t_prime = sigma_a + sigma_s_prime;
        alpha_prime = sigma_s_prime / sigma_t_prime;
        sigma_tr = std::sqrt(3.0 * sigma_a * sigma_t_prime);
        const double fdr = diffuse_fresnel_reflectance(eta);
        a = (1.0 + fdr) / (1.0 - fdr);
        z_r = 1.0 / sigma_t_prime;
        z_v = z_r * (1.0 + 4.0 * a / 3.0);
    }

    // Diffuse reflectance Rd(r) per mm^2 at distance r mm (the paper's eq. 6).
    double rd(double r) const {
        const double r2 = r * r;
        const double dr = std::sqrt(r2 + z_r * z_r), dv = std::sqrt(r2 + z_v * z_v);
        return alpha_prime / (4.0 * kPi) *
               (z_r * (sigma_tr + 1.0 / dr) * std::exp(-sigma_tr * dr) / (dr * dr) +
                z_v * (sigma_tr + 1.0 / dv) * std::exp(-sigma_tr * dv) / (dv * dv));
    }

    // Integral of Rd over the disc of radius r: int_0^r 2 pi s Rd(s) ds, in closed form.
    // d/ds [ exp(-sigma_tr d(s)) / d(s) ] = -s (sigma_tr + 1/d) exp(-sigma_tr d) / d^2, so each
    // pole integrates to 2 pi z (alpha' / 4 pi) [exp(-sigma_tr z)/z - exp(-sigma_tr d(r))/d(r)].
    double rd_disc(double r) const {
        auto pole = [&](double z) {
            const double d = std::sqrt(r * r + z * z);
            return z * (std::exp(-sigma_tr * z) / z - std::exp(-sigma_tr * d) / d);
        };
        return 0.5 * alpha_prime * (pole(z_r) + pole(z_v));
    }

    // Total diffuse reflectance int_0^inf 2 pi r Rd(r) dr (Jensen 2001 eq. 15):
    // (alpha'/2) (1 + exp(-(4/3) A sqrt(3 (1 - alpha')))) exp(-sqrt(3 (1 - alpha'))).
    double rd_total() const {
        const double s = std::sqrt(3.0 * (1.0 - alpha_prime));
        return 0.5 * alpha_prime * (1.0 + std::exp(-4.0 / 3.0 * a * s)) * std::exp(-s);
    }
};

}  // namespace matfit
