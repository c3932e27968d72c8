// The Fresnel transmittance Ft(eta, cos) in a low-rank basis over an eta range, so that the
// translucent fit path's tables are linear in eta (dipole_cache.h).
#pragma once

#include <array>
#include <vector>

namespace matfit {

// The Fresnel transmittance in a low-rank basis over an eta range: Ft(eta, c) ~ sum_m a_m(eta)
// V_m(c), V_m the leading right singular vectors of the matrix Ft(eta_i, c_j) on 33 values of eta
// over [eta_min, eta_max] and the cosines c_j = j / 256 (V linear between them), a_m(eta) =
// sum_j Ft(eta, c_j) V_m(c_j) the projection onto them. Five vectors over eta in [1, 2] reproduce
// c Ft(eta, c) within 5e-4 for eta >= 1.05 and within 5e-3 just above 1, where Ft cuts off at
// grazing (FresnelBasis.ReproducesTheTransmittanceOverTheRange), 0.05% RMS in the image; hat
// functions of the cosine alone would need more terms for 5e-3 (docs/models.md).
class FresnelBasis {
public:
    static constexpr int kSize = 5;  // M
    static constexpr int kCosines = 257;
    FresnelBasis(double eta_min, double eta_max);
    void add(double c, double w, double* out) const;  // out[m] += w V_m(c)
    // a_m(eta); with diffuse_entry, the coefficients of Ft = 1.
    std::array<double, kSize> coefficients(double eta, bool diffuse_entry) const;

private:
    std::vector<double> m_v;  // V_m(c_j), [j][m]
};

}  // namespace matfit
