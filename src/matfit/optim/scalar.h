// Minimising a function of one bounded variable: a grid, then golden-section search (Kiefer 1953)
// in the bracket around the grid's best point. Deterministic; evaluates one point at a time.
#pragma once

#include <cstddef>
#include <functional>

namespace matfit::optim {

struct ScalarResult {
    double x = 0, value = 0;
    std::size_t evaluations = 0;
};

// `grid` >= 3 points evenly spaced on [lo, hi] (spaced in ln x when log_spacing, lo > 0), then
// golden-section steps until the bracket is below `x_tolerance` of (hi - lo) or `max_evaluations`.
// Throws InvalidArgument on a bad interval or options.
ScalarResult minimize_scalar(const std::function<double(double)>& f, double lo, double hi, bool log_spacing,
                             std::size_t grid, std::size_t max_evaluations, double x_tolerance = 1e-6);

}  // namespace matfit::optim
