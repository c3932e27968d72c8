// The coating's integrals (plastic_quadrature.h) tabulated over the plastic fit's search box,
// alpha in [0.02, 1] and eta in [1.01, 3], on a grid uniform in ln(alpha) and ln(eta - 1), and
// interpolated there by cubic Lagrange polynomials (docs/models.md, "Plastic"). The grid is
// computed at build time by plastic_grid_gen at 96 x 96 quadrature nodes per cosine, 16 times the
// points a coating computed per candidate takes: a candidate's tables cost 16 weighted sums of the
// grid's rows instead of 37,000 evaluations of the integrands. Outside the box (and below alpha =
// 0.02, where Mitsuba's 64-cosine estimate of Fdr_int is no smooth function of eta: a staircase
// as the critical angle crosses the cosines) the tables are computed by quadrature as before.
#pragma once

#include <cmath>

#include "matfit/render/plastic_quadrature.h"

namespace matfit::plastic_grid {

constexpr double kAlphaMin = 0.02, kAlphaMax = 1.0, kEtaMin = 1.01, kEtaMax = 3.0;
constexpr int kAlphaNodes = 45, kEtaNodes = 60;  // across the box; one more beyond each side
constexpr int kQuadratureNodes = 96;
constexpr int kValues = 2 * kCoatingTable + 1;  // t(mu_j), E(mu_j), Fdr_int

// The grid's coordinates: node a in [-1, kAlphaNodes] of alpha, node e in [-1, kEtaNodes] of eta.
inline double alpha_coordinate(double alpha) {
    return std::log(alpha / kAlphaMin) / std::log(kAlphaMax / kAlphaMin) * (kAlphaNodes - 1);
}
inline double eta_coordinate(double eta) {
    return std::log((eta - 1) / (kEtaMin - 1)) / std::log((kEtaMax - 1) / (kEtaMin - 1)) * (kEtaNodes - 1);
}
inline double node_alpha(int a) {
    return kAlphaMin * std::exp(std::log(kAlphaMax / kAlphaMin) * a / (kAlphaNodes - 1));
}
inline double node_eta(int e) {
    return 1 + (kEtaMin - 1) * std::exp(std::log((kEtaMax - 1) / (kEtaMin - 1)) * e / (kEtaNodes - 1));
}
// Where a node's values start in kData: alpha-major, padding nodes included.
constexpr int kNodes = (kAlphaNodes + 2) * (kEtaNodes + 2);
constexpr int row(int a, int e) { return ((a + 1) * (kEtaNodes + 2) + (e + 1)) * kValues; }
constexpr int kSize = kNodes * kValues;

bool contains(double alpha, double eta);
// The integrals at (alpha, eta) inside the box, interpolated.
CoatingIntegrals interpolate(double alpha, double eta);

extern const float kData[kSize];  // generated: plastic_grid.inc

}  // namespace matfit::plastic_grid
