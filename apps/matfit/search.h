// The search of a fit, shared by `fit` and `study`: which optimiser (--optimizer) with which
// budget, then running it on an objective. Only wiring: the methods live in optim/, the
// objective in fit/.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "matfit/fit/objective.h"
#include "matfit/optim/ga.h"
#include "matfit/optim/local.h"
#include "matfit/optim/trace.h"

namespace matfit::app {

enum class Global { ga, cmaes, de, varpro, none };

struct SearchPlan {
    std::string name;                        // what runs ("auto" resolved)
    Global global = Global::ga;
    std::optional<optim::LocalMethod> local;
    std::size_t max_evaluations = 0;         // all stages together; 0: each stage's default
    bool automatic = false;                  // chosen by "auto": may fall back (check_search)
};

// --optimizer and --max-evaluations for `model`; throws InputError for an unknown method.
SearchPlan plan_search(const std::string& optimizer, const std::string& model, std::size_t max_evaluations);
// Where the plan cannot search this space (varpro needs kd, ks, b free and nothing else): an
// automatic plan falls back to ga+bobyqa, a requested one is refused (InputError).
void check_search(SearchPlan& plan, const ParameterSpace& space);

struct SearchOutcome {
    optim::GaResult result;  // best, error, evaluations (all stages), GA history
    std::optional<optim::LocalResult> polish;
    int evolution_runs = 0;
};

// What a caller may attach to a search: the GA's per-generation callback and checkpoints, a
// state to resume the GA from, and a stop flag (set by a signal handler) that ends the search at
// the next safe point with the best so far (stop_reason "interrupted", later stages skipped).
struct SearchHooks {
    std::function<bool(const optim::GaGeneration&)> on_generation;
    optim::GaCheckpoint checkpoint;
    const optim::GaState* resume = nullptr;
    const std::atomic<bool>* stop = nullptr;
};

// Runs the plan; `traced` wraps `objective` (every stage evaluates through it). `init` is
// "paper" or "random".
SearchOutcome run_search(const SearchPlan& plan, ImageObjective& objective, const optim::TracedObjective& traced,
                         const ParameterSpace& space, const ShadingCache& cache, const Target& target,
                         const optim::GaOptions& ga_options, const std::string& init, bool quiet,
                         const SearchHooks& hooks = {});

}  // namespace matfit::app
