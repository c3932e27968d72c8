#include "matfit/optim/evolution.h"

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/batch_evaluators/member_bfe.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace matfit::optim {
namespace {

// The objective on the unit box [0, 1]^n, so one step size and one tolerance fit every coordinate.
struct UnitBoxProblem {
    const Objective* objective = nullptr;
    const BoxBounds* bounds = nullptr;

    pagmo::vector_double fitness(const pagmo::vector_double& u) const {
        std::vector<double> x(u.size());
        for (std::size_t j = 0; j < u.size(); ++j)
            x[j] = bounds->lower[j] + std::clamp(u[j], 0.0, 1.0) * (bounds->upper[j] - bounds->lower[j]);
        const double e = (*objective)(x);
        return {std::isfinite(e) ? e : std::numeric_limits<double>::max()};
    }
    // Decision vectors stored one after another: one batch through Objective::evaluate.
    pagmo::vector_double batch_fitness(const pagmo::vector_double& dvs) const {
        const std::size_t n = bounds->dimension(), count = dvs.size() / n;
        std::vector<std::vector<double>> xs(count, std::vector<double>(n));
        for (std::size_t i = 0; i < count; ++i)
            for (std::size_t j = 0; j < n; ++j)
                xs[i][j] =
                    bounds->lower[j] + std::clamp(dvs[i * n + j], 0.0, 1.0) * (bounds->upper[j] - bounds->lower[j]);
        pagmo::vector_double out(count);
        objective->evaluate(xs, out);
        for (double& e : out)
            if (!std::isfinite(e)) e = std::numeric_limits<double>::max();
        return out;
    }
    std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
        return {pagmo::vector_double(bounds->dimension(), 0.0), pagmo::vector_double(bounds->dimension(), 1.0)};
    }
};

}  // namespace

const char* evolution_method_name(EvolutionMethod m) { return m == EvolutionMethod::cmaes ? "cmaes" : "de"; }

EvolutionResult run_evolution(const Objective& objective, const BoxBounds& bounds, const std::vector<double>& initial,
                              const EvolutionOptions& options) {
    const std::size_t n = bounds.dimension();
    if (n == 0 || bounds.upper.size() != n) throw InvalidArgument("evolution: bounds must be non-empty and matching");
    if (!initial.empty() && initial.size() != n) throw InvalidArgument("evolution: initial has the wrong size");
    for (std::size_t j = 0; j < n; ++j)
        if (!(bounds.lower[j] < bounds.upper[j]))
            throw InvalidArgument("evolution: empty box for coordinate " + std::to_string(j));
    const auto t0 = std::chrono::steady_clock::now();
    const bool cmaes = options.method == EvolutionMethod::cmaes;
    std::size_t lambda = options.population > 0
                             ? options.population
                             : (cmaes ? 4 + static_cast<std::size_t>(3 * std::log(static_cast<double>(n))) : 10 * n);
    lambda = std::max<std::size_t>(lambda, cmaes ? 4 : 5);  // pagmo's minimums (de needs 5)
    if (options.max_evaluations < 2 * lambda + (initial.empty() ? 0 : 1))
        throw InvalidArgument("evolution: max_evaluations must allow two generations of " + std::to_string(lambda));

    EvolutionResult result;
    result.best_error = std::numeric_limits<double>::infinity();
    result.stop_reason = "evaluations";
    const pagmo::problem prob{UnitBoxProblem{&objective, &bounds}};
    std::size_t used = 0;
    for (int run = 0;; ++run) {
        const bool seeded = run == 0 && !initial.empty();  // placing the start costs one evaluation
        const std::size_t extra = seeded ? 1 : 0;
        if (used + 2 * lambda + extra > options.max_evaluations) break;
        // The population itself is the first generation's worth of evaluations.
        const auto gens = static_cast<unsigned>((options.max_evaluations - used - extra) / lambda - 1);
        const auto seed = static_cast<unsigned>(options.seed * 1000003u + static_cast<unsigned>(run));
        // The first generation in one batch (pagmo 2.18's cmaes and de then ask for one candidate
        // at a time; the objective spreads each one's pixels over the workers instead).
        pagmo::population pop(prob, pagmo::bfe{pagmo::member_bfe{}}, lambda, seed);
        if (seeded) {
            pagmo::vector_double u(n);
            for (std::size_t j = 0; j < n; ++j)
                u[j] = std::clamp((initial[j] - bounds.lower[j]) / (bounds.upper[j] - bounds.lower[j]), 0.0, 1.0);
            pop.set_x(0, u);
        }
        pagmo::algorithm algo =
            cmaes ? pagmo::algorithm{pagmo::cmaes(gens, -1, -1, -1, -1, options.sigma0, 1e-12, 1e-9, false, true, seed)}
                  : pagmo::algorithm{pagmo::de(gens, 0.8, 0.9, 2u, 1e-12, 1e-9, seed)};
        pop = algo.evolve(pop);
        const auto fevals = static_cast<std::size_t>(pop.get_problem().get_fevals());
        used += fevals;
        ++result.runs;
        const double f = pop.champion_f()[0];
        if (f < result.best_error) {
            result.best_error = f;
            const auto u = pop.champion_x();
            result.best.resize(n);
            for (std::size_t j = 0; j < n; ++j)
                result.best[j] = bounds.lower[j] + u[j] * (bounds.upper[j] - bounds.lower[j]);
        }
        if (cmaes) lambda *= 2;  // IPOP
    }
    result.evaluations = used;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

}  // namespace matfit::optim
