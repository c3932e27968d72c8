// Gauss-Legendre quadrature on [0, 1].
#pragma once

#include <array>
#include <cmath>

#include "matfit/core/vec.h"

namespace matfit {

// N nodes and weights on [0, 1]: the roots of P_N by Newton's method on the three-term recurrence
// (Abramowitz & Stegun 25.4.29), w = 2 / ((1 - z^2) P_N'(z)^2), halved for [0, 1].
template <int N>
struct GaussLegendre {
    std::array<double, N> x{}, w{};
    GaussLegendre() {
        for (int i = 0; i < N; ++i) {
            double z = std::cos(kPi * (i + 0.75) / (N + 0.5)), dp = 1;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1, p1 = z;
                for (int k = 2; k <= N; ++k) {
                    const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                dp = N * (z * p1 - p0) / (z * z - 1);
                const double dz = p1 / dp;
                z -= dz;
                if (std::fabs(dz) < 1e-15) break;
            }
            x[i] = 0.5 * (1 - z);
            w[i] = 1 / ((1 - z * z) * dp * dp);
        }
    }
};

}  // namespace matfit
