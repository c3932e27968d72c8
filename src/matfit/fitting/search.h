// Running a search plan (plan.h) on an image objective: the global stage, then the local one,
// every evaluation through one traced objective (trace.csv). Progress and stopping go through one
// callback; nothing here prints.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "matfit/fit/objective.h"
#include "matfit/fitting/plan.h"
#include "matfit/optim/ga.h"
#include "matfit/optim/local.h"
#include "matfit/optim/trace.h"

namespace matfit::fitting {

// What a fit reports while it runs (Ceres' IterationCallback, reduced).
struct Progress {
    enum class Event {
        generation,  // a GA generation ended (the initial one is generation 0)
        evaluation,  // an evaluation of a method other than the GA ended
        stage,       // a stage ended: `summary` says what it did
        note,        // something worth saying: `summary` ("resuming OUTDIR at generation 7 (225 evaluations)")
        warning,     // something the user should know: `summary`
    };
    Event event = Event::generation;
    std::string stage;                        // "ga", "cmaes", "de", "varpro", "bobyqa", "nelder-mead", "refinement"
    int generation = 0, generations = 0;      // GA: this generation and how many the run has
    std::size_t evaluations = 0;              // of the objective, in this stage
    double best_error = 0, mean_error = 0;    // best so far; mean of the generation (GA)
    double seconds = 0;                       // since the stage began
    std::string summary;                      // stage: "bobyqa: 120 evaluations, error 1e-5 -> 9e-6 (converged), 0.41s"
    const optim::GaGeneration* ga = nullptr;  // generation: the GA's record (best chromosome included)
    // generation and evaluation events from fitting::fit: every parameter (name, physical value)
    // at the best evaluation so far (empty before the first), computed only when called: most
    // callers never need it, and the events come once per evaluation.
    std::function<std::vector<std::pair<std::string, double>>()> best_parameters;
    std::size_t total_evaluations = 0;  // the same events: every stage's so far, as FitSummary::evaluations counts
};
// Called from the thread that runs the search (evaluation events: from any worker, one at a time).
// Returning false stops the fit at the next safe point, with the best so far (termination
// "interrupted"): the GA at the end of its generation, the other methods before their next evaluation.
using ProgressCallback = std::function<bool(const Progress&)>;

struct SearchOutcome {
    optim::GaResult result;  // best, error, evaluations (all stages), GA history
    std::optional<optim::LocalResult> polish;
    int evolution_runs = 0;
};

// What a caller may attach to a search: progress, the GA's checkpoints and a state to resume the
// GA from, and a stop flag (set by a signal handler) that ends the search like a callback's false.
struct SearchHooks {
    ProgressCallback progress;
    optim::GaCheckpoint checkpoint;
    const optim::GaState* resume = nullptr;
    const std::atomic<bool>* stop = nullptr;
};

enum class Init { paper, random };  // the paper's Table 2 start, or uniform in the box

// Runs the plan; `traced` wraps `objective` (every stage evaluates through it); `views` are the
// objective's (variable projection solves its linear parameters over them).
SearchOutcome run_search(const SearchPlan& plan, ResidualObjective& objective, const optim::TracedObjective& traced,
                         const ParameterSpace& space, std::span<const FitView> views,
                         const optim::GaOptions& ga_options, Init init, const SearchHooks& hooks = {});

}  // namespace matfit::fitting
