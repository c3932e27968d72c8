// How sure a fit is of each parameter: the linearised (Gauss-Newton) covariance of the least-squares
// estimate at the optimum under a stated pixel-noise model, and flags for parameters the image
// barely constrains.
//
// Noise model: the target's display values R'G'B' carry independent noise of standard deviation
// sigma per channel (for an 8-bit image at least its quantisation, 1 / (255 sqrt 12)). The
// objective is unweighted least squares on Y'CbCr = T R'G'B', so with J the Jacobian of the
// Y'CbCr residuals in search coordinates (central differences), A = J^T J and
// M = sum_pixels J_p^T (T T^T) J_p, the covariance is sigma^2 A^-1 M A^-1 (the sandwich form of
// Seber & Wild, "Nonlinear Regression", sec. 2.1). sigma is estimated from the residuals at the
// optimum (sum r_p^T (T T^T)^-1 r_p / (3 N - n)) and never taken below the floor given.
// Directions along which A is singular (to 1e-12 of its largest eigenvalue) are unconstrained: the
// parameters that load on them get no finite uncertainty.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "matfit/fit/objective.h"

namespace matfit {

struct ParameterUncertainty {
    std::string name;
    double value = 0;                // physical units
    std::optional<double> sigma;     // one standard deviation, physical units (none: unconstrained)
    std::optional<double> relative;  // sigma / |value| (log-scale parameters: sigma of ln value)
    bool constrained = true;         // relative <= 0.1 (log-scale) or sigma <= 5% of the box width
    std::string correlated_with;     // the free parameter most correlated with this one, if |rho| > 0.9
    double correlation = 0;
};

struct UncertaintyReport {
    double pixel_sigma = 0;     // the noise standard deviation used (display units, per channel)
    double residual_sigma = 0;  // what the residuals alone give
    std::size_t evaluations = 0;
    std::vector<ParameterUncertainty> parameters;  // the free ones, in the space's order
    // Per free parameter, (A^-1)_jj in search coordinates (0 where unconstrained), and the pixel
    // count N: the objective's quadratic model rises by d^2 / (N (A^-1)_jj) along parameter j's
    // profile at distance d (fit/intervals.h takes its first steps from it).
    std::vector<double> inverse_curvature;
    std::size_t pixels = 0;
};

// `best`: the optimum in search coordinates (free parameters). `sigma_floor`: the smallest noise
// to assume (0 allowed: then the residuals alone set it).
UncertaintyReport estimate_uncertainty(const ResidualObjective& objective, const ParameterSpace& space,
                                       const std::vector<double>& best, double sigma_floor);

// 1 / (255 sqrt 12): the standard deviation of rounding to 8 bits.
inline constexpr double kEightBitNoise = 1.0 / (255.0 * 3.4641016151377544);

}  // namespace matfit
