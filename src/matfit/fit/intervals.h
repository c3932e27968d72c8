// Intervals that hold when the model is not exact (issue 17): profile-likelihood intervals
// (optim/profile.h) with the threshold from a stated discrepancy between the model and the data.
//
// Threshold. The objective f is the mean over the N pixels of |Y'CbCr(candidate) - Y'CbCr(target)|^2.
// A relative difference of E between the data and the model (renderer, calibration: --model-error)
// lets the true material's render differ from the target by up to E at every pixel, so the true
// material's error can be as large as
//     D(E) = mean_p max over s = +-1 of |Y'CbCr(enc(t_p (1 + s E))) - Y'CbCr(enc(t_p))|^2
// (t_p the target's linear value, enc the objective's encoding and clamp), and f_min >= 0: every
// parameter value whose profile stays within D(E) of f_min is as consistent with the data as the
// optimum. To that the pixel noise adds its own profile threshold, chi^2_1(0.95) = 3.84 in units
// of the noise as parameter j sees it: where f is quadratic its profile rises by d^2 / (N (A^-1)_jj)
// at distance d, and the noise-only covariance (fit/uncertainty.h) gives parameter j a variance
// sigma_j^2, so the noise term is 3.84 sigma_j^2 / (N (A^-1)_jj) (then at E = 0 the interval is
// the linearised +-1.96 sigma_j); without a finite sigma_j, 3.84 sigma^2 tr(T T^T) / (3 N) (T the
// BT.601 matrix, sigma the pixel sigma). The interval of parameter j is
// {c : PL_j(c) <= f_min + D(E) + noise_j}.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "matfit/fit/objective.h"
#include "matfit/fit/parameter_space.h"
#include "matfit/fit/uncertainty.h"

namespace matfit {

// D(E) above, over `pixels` of `target`; over several views, sum_v w_v D_v(E) (the objective's weights).
double discrepancy_error(const Target& target, std::span<const std::uint32_t> pixels, double relative);
double discrepancy_error(std::span<const FitView> views, double relative);

struct ParameterInterval {
    std::string name;
    double value = 0;
    std::optional<double> low, high;  // physical units; none: unbounded on that side (inside the box)
    bool wide = false;                // high - low > 10% of |value| (or a side unbounded)
    double noise_threshold = 0;       // this parameter's noise term
};

struct IntervalReport {
    double model_error = 0;       // E
    double threshold = 0;         // D(E) + the noise term: the rise of f that ends an interval
    double model_threshold = 0;   // D(E)
    double noise_threshold = 0;   // 3.84 sigma^2 tr(T T^T) / (3 N): the noise term of a parameter without sigma_j
    double lowest_error = 0;      // the lowest error the profiles met (below the fit's: a better point)
    std::vector<double> lowest_x;  // where, in search coordinates (the fit's optimum when none is lower)
    std::size_t evaluations = 0;  // the profiles' objective evaluations
    double seconds = 0;
    std::vector<ParameterInterval> parameters;  // the free ones, in the space's order
};

// `best`: the optimum in search coordinates, of error `best_error`; `uncertainty` (at best) gives
// the noise and the first steps (its curvature). Throws InputError for a model error outside [0, 0.5].
// `views`: the objective's (their caches' pixels, targets and weights).
IntervalReport estimate_intervals(const ResidualObjective& objective, const ParameterSpace& space,
                                  std::span<const FitView> views, const std::vector<double>& best, double best_error,
                                  const UncertaintyReport& uncertainty, double model_error);

}  // namespace matfit
