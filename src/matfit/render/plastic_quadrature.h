// The rough coating's integrals over the visible GGX normals, by quadrature (docs/models.md,
// "Plastic"): at each of the 64 tabulated cosines mu_j = j / 63 (Mitsuba 3's
// MI_ROUGH_TRANSMITTANCE_RES), the energy transmitted from outside t(mu_j), reflected from outside
// E(mu_j), and Mitsuba's estimate of the internal reflectance Fdr_int = 2 mean_j R_int(mu_j) mu_j.
// Self-contained (headers of core only): the build's grid generator links it alone.
#pragma once

#include <array>

namespace matfit {

constexpr int kCoatingTable = 64;

struct CoatingIntegrals {
    std::array<double, kCoatingTable> transmittance{};  // t(mu_j)
    std::array<double, kCoatingTable> reflectance{};    // E(mu_j)
    double internal_reflectance = 0;                    // Fdr_int
};

// Nodes: Gauss-Legendre nodes in the disk's radius and midpoint nodes in its half angle, each.
// Instantiated for 24 (a coating outside the grid, computed per candidate) and 96 (the grid,
// computed at build time by plastic_grid_gen).
template <int Nodes>
CoatingIntegrals integrate_coating(double alpha, double eta);

}  // namespace matfit
