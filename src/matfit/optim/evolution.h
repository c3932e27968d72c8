// Evolution strategies from pagmo2 (ESA's parallel global optimisation library, Biscani & Izzo):
// CMA-ES (Hansen 2006, pagmo's `cmaes`) with IPOP restarts (Auger & Hansen 2005: each restart
// doubles the population) and differential evolution (Storn & Price 1997, pagmo's `de`,
// variant rand/1/exp), on the same Objective and BoxBounds as the GA. Each run's first
// population is one batch (Objective::evaluate); after that pagmo 2.18 asks for one candidate at a
// time, so callers that want all cores parallelise inside the objective.
// Deterministic: the same seed, options and objective give the same result.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "matfit/optim/objective.h"

namespace matfit::optim {

enum class EvolutionMethod { cmaes, de };

struct EvolutionOptions {
    EvolutionMethod method = EvolutionMethod::cmaes;
    std::size_t max_evaluations = 2000;  // all runs together
    std::size_t population = 0;          // 0: CMA-ES 4 + floor(3 ln n) (then doubled per restart); DE 10 n
    double sigma0 = 0.3;                 // CMA-ES initial step, as a fraction of each box width
    std::uint64_t seed = 1;
};

struct EvolutionResult {
    std::vector<double> best;
    double best_error = 0;
    std::size_t evaluations = 0;
    int runs = 0;             // 1 + restarts
    std::string stop_reason;  // "evaluations"
    double seconds = 0;
};

// `initial` (may be empty) is placed in the first run's population. Throws InvalidArgument on
// bad bounds or options.
EvolutionResult run_evolution(const Objective& objective, const BoxBounds& bounds, const std::vector<double>& initial,
                              const EvolutionOptions& options);

const char* evolution_method_name(EvolutionMethod m);

}  // namespace matfit::optim
