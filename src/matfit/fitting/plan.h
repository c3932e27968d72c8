// Which optimiser a fit runs, with what budget (--optimizer, --max-evaluations): a global stage
// (the paper's GA, CMA-ES, DE, or variable projection) and/or a local NLopt stage. "auto" is what
// docs/optimizers.md found best for the model (ModelTraits<M>::default_optimizer) with the paper's
// budget. Only policy: the methods live in optim/, the objective in fit/.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "matfit/fit/parameter_space.h"
#include "matfit/optim/local.h"

namespace matfit::fitting {

enum class Global { ga, cmaes, de, varpro, none };

// The budgets, named (docs/optimizers.md).
inline constexpr std::size_t kAutoBudget = 2000;    // "auto" without --max-evaluations: the paper's 2,000
inline constexpr std::size_t kGlobalBudget = 2000;  // CMA-ES, DE, varpro without a budget
inline constexpr std::size_t kLocalBudget = 1000;   // a local stage without a budget
// Variable projection evaluates 3 to 40 highlight angles, each costing four basis shadings and
// one objective evaluation: counted as 5 evaluations; with a local stage it gets a quarter.
inline constexpr std::size_t kVarproMinValues = 3, kVarproMaxValues = 40, kVarproGrid = 16;
inline constexpr std::size_t kVarproCostPerValue = 5;
// Plastic's variable projection: the (alpha, eta) grid, then at most this many BOBYQA steps.
inline constexpr int kPlasticGridAlpha = 12, kPlasticGridEta = 8, kPlasticVarproLocal = 80;

struct SearchPlan {
    std::string name;  // what runs ("auto" resolved)
    Global global = Global::ga;
    std::optional<optim::LocalMethod> local;
    std::size_t max_evaluations = 0;  // all stages together; 0: each stage's default
    bool automatic = false;           // chosen by "auto": may fall back (check_search)
    double local_tolerance = 1e-5;    // the local stage's step tolerance (optim::LocalOptions::x_tolerance)

    // The global stage's share of `budget` evaluations: two thirds of it before a local stage
    // (integer division), all of it without one.
    std::size_t global_budget(std::size_t budget) const;
    // The evaluations a local stage or polish has after `used`: the budget's rest, or kLocalBudget
    // without a budget.
    std::size_t local_budget(std::size_t used) const;
};

// --optimizer and --max-evaluations for the space's model; throws InputError for an unknown
// method. Then, where the plan cannot search this space (varpro needs kd, ks, b of Phong free and
// nothing else), an automatic plan falls back to ga+bobyqa and a requested one is refused.
SearchPlan plan_search(const std::string& optimizer, const ParameterSpace& space, std::size_t max_evaluations);

}  // namespace matfit::fitting
