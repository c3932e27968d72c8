// The paper's genetic algorithm (Munoz et al., sections 2 and 3.2), exactly:
//  - a population of chromosomes (parameter vectors), each gene inside its bounds;
//  - rank-based selection: sort by error, the worst `replacement` fraction is replaced by
//    descendants of the survivors (the best always survives; survivors keep their error);
//  - a descendant is, with probability `crossover`, a one-point crossover of two survivors
//    (genes [0, k) of one, [k, n) of the other), else a copy of one survivor;
//  - then each gene mutates with probability `mutation` by a uniform relative change in
//    +-`mutation_range` of its value, clamped to the bounds (a gene that is a logarithm,
//    BoxBounds::log_scale, moves by an absolute step in +-range: the same relative change of the
//    quantity it stands for);
//  - stop after `generations`, at `target_error`, or after `time_limit_s`, whichever is first.
// Determinism: every random draw comes from a stream keyed by (seed, generation, individual),
// and a generation's evaluations are independent, so results do not depend on thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "matfit/core/rng.h"
#include "matfit/optim/objective.h"

namespace matfit::optim {

struct GaOptions {
    int population = 40;              // individuals per generation (paper section 4: 40)
    int generations = 50;             // generations after the initial one (paper: 50)
    double replacement = 0.8;         // fraction of the population replaced each generation (paper: 0.8)
    double crossover = 0.8;           // probability a descendant is a crossover of two survivors (paper: 0.8)
    double mutation = 0.8;            // per-gene mutation probability (paper: 0.8)
    double mutation_range = 0.3;      // largest relative change of a mutated gene (paper: +-30%)
    double target_error = 0;          // stop once the best error is <= this; 0 = never
    double time_limit_s = 0;          // stop after this many seconds; 0 = no limit
    std::size_t max_evaluations = 0;  // stop before a generation that would exceed this; 0 = no limit
    std::uint64_t seed = 1;

    // Empty when valid, else "field: value: what is expected".
    std::string validate() const;
};

struct GaGeneration {
    int generation = 0;           // 0 = the initial population
    std::size_t evaluations = 0;  // objective calls so far
    double best_error = 0, mean_error = 0;
    std::vector<double> best;  // best chromosome so far
    double seconds = 0;        // since the start
};

struct GaResult {
    std::vector<double> best;
    double best_error = 0;
    std::size_t evaluations = 0;
    int generations = 0;      // generations completed after the initial one
    std::string stop_reason;  // "generations", "target_error", "time_limit", "evaluations", "interrupted"
    double seconds = 0;
    std::vector<GaGeneration> history;
};

// Called after each generation (the initial one included); returning false stops the run.
using GaCallback = std::function<bool(const GaGeneration&)>;

// The whole state of a run after a generation: enough to continue it exactly. No generator state
// is needed: every draw comes from a stream keyed by (seed, generation, individual).
struct GaState {
    int generation = 0;  // generations completed after the initial one
    std::size_t evaluations = 0;
    std::vector<std::vector<double>> genes;  // the population in rank order (best first)
    std::vector<double> errors;              // theirs (+inf for a failed evaluation)
    std::vector<GaGeneration> history;
    double seconds = 0;  // run time so far (the time limit counts it)
};
// Called after each generation's callback with the state to resume from.
using GaCheckpoint = std::function<void(const GaState&)>;

// `initial`: one chromosome every individual starts from (the paper's Table 2), or empty for a
// uniform random population within the bounds. `resume`: a state a checkpoint of a run with the
// same objective, bounds and options saw; the run continues from it and ends as the run it came
// from would have. Throws InvalidArgument on invalid options, bounds or state.
GaResult run_ga(const Objective& objective, const BoxBounds& bounds, const std::vector<double>& initial,
                const GaOptions& options, const GaCallback& callback = {}, const GaCheckpoint& checkpoint = {},
                const GaState* resume = nullptr);

// The operators, exposed for tests.
// Genes [0, cut) from a, [cut, n) from b.
std::vector<double> one_point_crossover(const std::vector<double>& a, const std::vector<double>& b, std::size_t cut);
// Each gene, with `probability`: x += u * max(|x|, 0.01 (upper - lower)), u uniform in [-range, range],
// then clamped to the bounds. The floor keeps a gene at exactly 0 (the paper starts g at 0) able to move.
void mutate(std::vector<double>& genes, const BoxBounds& bounds, double probability, double range, Rng& rng);

}  // namespace matfit::optim
