// Local refinement through NLopt (Johnson, "The NLopt nonlinear-optimization package"):
// derivative-free methods that polish a point the GA has brought near a minimum. BOBYQA (Powell
// 2009) builds a quadratic model inside the box; Nelder-Mead (the simplex method) needs no model.
// Both see the same Objective and BoxBounds as the GA and nothing else. Deterministic: the same
// start, options and objective give the same result (they evaluate one point at a time).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "matfit/optim/objective.h"

namespace matfit::optim {

enum class LocalMethod { bobyqa, nelder_mead };

// "bobyqa" or "nelder-mead"; throws InvalidArgument otherwise.
LocalMethod local_method_from_name(const std::string& name);
const char* local_method_name(LocalMethod m);

struct LocalOptions {
    LocalMethod method = LocalMethod::bobyqa;
    std::size_t max_evaluations = 1000;
    double initial_step = 0.05;  // first step per coordinate, as a fraction of its box width
    double x_tolerance = 1e-5;   // stop when a step changes every coordinate by less than this fraction of its width
};

struct LocalResult {
    std::vector<double> best;
    double best_error = 0;
    double start_error = 0;
    std::size_t evaluations = 0;
    std::string stop_reason;  // "evaluations", "converged", "roundoff"
    double seconds = 0;
};

// Minimises `objective` from `start` (clamped into the box). Throws InvalidArgument on bad
// bounds or options.
LocalResult refine_local(const Objective& objective, const BoxBounds& bounds, const std::vector<double>& start,
                         const LocalOptions& options);

}  // namespace matfit::optim
