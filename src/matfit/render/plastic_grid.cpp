#include "matfit/render/plastic_grid.h"

#include <algorithm>

namespace matfit::plastic_grid {

const float kData[kSize] = {
#include "plastic_grid.inc"
};

bool contains(double alpha, double eta) {
    return alpha >= kAlphaMin && alpha <= kAlphaMax && eta >= kEtaMin && eta <= kEtaMax;
}

namespace {

// The Lagrange basis through the nodes -1, 0, 1, 2 at x in [0, 1] (Abramowitz & Stegun 25.2.13,
// four points): exact for cubics, error O(h^4).
void lagrange4(double x, double w[4]) {
    w[0] = -x * (x - 1) * (x - 2) / 6;
    w[1] = (x + 1) * (x - 1) * (x - 2) / 2;
    w[2] = -(x + 1) * x * (x - 2) / 2;
    w[3] = (x + 1) * x * (x - 1) / 6;
}

}  // namespace

CoatingIntegrals interpolate(double alpha, double eta) {
    const double x = alpha_coordinate(alpha), y = eta_coordinate(eta);
    const int a = std::clamp(static_cast<int>(x), 0, kAlphaNodes - 2),
              e = std::clamp(static_cast<int>(y), 0, kEtaNodes - 2);
    double wa[4], we[4];
    lagrange4(x - a, wa);
    lagrange4(y - e, we);
    double sum[kValues] = {};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const float* node = kData + row(a - 1 + i, e - 1 + j);
            const double w = wa[i] * we[j];
            for (int v = 0; v < kValues; ++v) sum[v] += w * node[v];
        }
    CoatingIntegrals out;
    std::copy(sum, sum + kCoatingTable, out.transmittance.begin());
    std::copy(sum + kCoatingTable, sum + 2 * kCoatingTable, out.reflectance.begin());
    out.internal_reflectance = sum[2 * kCoatingTable];
    return out;
}

}  // namespace matfit::plastic_grid
