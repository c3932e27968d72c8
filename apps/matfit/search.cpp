#include "search.h"

#include <chrono>
#include <cstdio>

#include "matfit/core/error.h"
#include "matfit/core/rng.h"
#include "matfit/fit/phong_linear.h"
#include "matfit/optim/evolution.h"
#include "matfit/optim/scalar.h"

namespace matfit::app {

SearchPlan plan_search(const std::string& requested, const std::string& model, std::size_t max_evaluations) {
    SearchPlan plan;
    // --optimizer: a global stage (the GA, CMA-ES, DE or Phong's variable projection) and/or a
    // local NLopt stage. "auto" (the default) is what docs/optimizers.md found best per model, with
    // the paper's budget of 2,000 evaluations unless --max-evaluations says otherwise.
    const bool automatic = requested == "auto";
    const std::string optimizer = !automatic ? requested : model == "dipole" ? "ga+bobyqa" : "varpro+bobyqa";
    const std::size_t max_evals = max_evaluations > 0 ? max_evaluations : automatic ? 2000 : 0;
    Global global = Global::ga;
    std::optional<optim::LocalMethod> local;
    {
        const auto plus = optimizer.find('+');
        const std::string first = optimizer.substr(0, plus);
        const std::string second = plus == std::string::npos ? "" : optimizer.substr(plus + 1);
        const bool first_local = first == "bobyqa" || first == "nelder-mead";
        const bool ok = (first == "ga" || first == "cmaes" || first == "de" || first == "varpro" ||
                         (first_local && plus == std::string::npos)) &&
                        (plus == std::string::npos || second == "bobyqa" || second == "nelder-mead");
        if (!ok)
            throw InputError("--optimizer: '" + optimizer +
                             "': expected ga, cmaes, de, varpro, bobyqa, nelder-mead, or ga, cmaes, de or varpro followed "
                             "by +bobyqa or +nelder-mead");
        global = first == "ga"      ? Global::ga
                 : first == "cmaes" ? Global::cmaes
                 : first == "de"    ? Global::de
                 : first == "varpro" ? Global::varpro
                                     : Global::none;
        if (first_local) local = optim::local_method_from_name(first);
        else if (!second.empty()) local = optim::local_method_from_name(second);
    }
    plan.name = optimizer;
    plan.global = global;
    plan.local = local;
    plan.max_evaluations = max_evals;
    plan.automatic = automatic;
    return plan;
}

void check_search(SearchPlan& plan, const ParameterSpace& space) {
    if (plan.global != Global::varpro || (space.model() == "phong" && space.free_indices().size() == 5)) return;
    if (plan.automatic) {  // a Phong parameter fixed (a Lambertian fit: ks = 0) or --fit-exposure
        plan.global = Global::ga;
        plan.name = "ga+bobyqa";
        return;
    }
    throw InputError("--optimizer: varpro solves kd and ks linearly and searches b: it needs the phong model with "
                         "kd, ks and b_deg all free and nothing else (not with --fit-exposure)");
}

SearchOutcome run_search(const SearchPlan& plan, ImageObjective& objective, const optim::TracedObjective& traced,
                         const ParameterSpace& space, const ShadingCache& cache, const Target& target,
                         const optim::GaOptions& ga_options, const std::string& init, bool quiet, const SearchHooks& hooks) {
    const std::vector<double> initial = init == "paper" ? space.free_paper_initial() : std::vector<double>{};
    const optim::BoxBounds bounds = space.free_bounds();
    SearchOutcome out;
    optim::GaResult& result = out.result;
    int& evolution_runs = out.evolution_runs;
    std::optional<optim::LocalResult>& polish = out.polish;
    static const std::atomic<bool> never{false};
    const std::atomic<bool>& stop = hooks.stop ? *hooks.stop : never;
    // The methods other than the GA stop at their next evaluation (optim::Interrupted) and the
    // best point the trace saw stands.
    const optim::StoppableObjective stoppable(traced, stop);
    auto interrupted = [&] {
        const auto best = traced.improvements();
        if (!best.empty()) {
            result.best = best.back().x;
            result.best_error = best.back().error;
        }
        result.evaluations = traced.evaluations();
        result.seconds = traced.seconds();
        result.stop_reason = "interrupted";
        objective.set_parallel_pixels(false);
        return out;
    };
    try {
        if (plan.global == Global::ga) {
            optim::GaOptions ga = ga_options;
            // With a budget and a local stage, the GA gets two thirds of it (as CMA-ES and DE do).
            if (plan.max_evaluations > 0) ga.max_evaluations = plan.local ? plan.max_evaluations * 2 / 3 : plan.max_evaluations;
            // The GA ends its generation, then stops.
            auto on_generation = [&](const optim::GaGeneration& g) {
                const bool go = hooks.on_generation ? hooks.on_generation(g) : true;
                return go && !stop.load();
            };
            result = run_ga(traced, bounds, initial, ga, on_generation, hooks.checkpoint, hooks.resume);
            if (result.stop_reason == "interrupted") {
                objective.set_parallel_pixels(false);
                return out;
            }
        } else if (plan.global == Global::cmaes || plan.global == Global::de) {
            // pagmo evaluates one candidate at a time: each evaluation uses every core instead.
            objective.set_parallel_pixels(true);
            optim::EvolutionOptions eo;
            eo.method = plan.global == Global::cmaes ? optim::EvolutionMethod::cmaes : optim::EvolutionMethod::de;
            const std::size_t budget = plan.max_evaluations > 0 ? plan.max_evaluations : 2000;
            eo.max_evaluations = plan.local ? budget * 2 / 3 : budget;
            eo.seed = ga_options.seed;
            const optim::EvolutionResult er = run_evolution(stoppable, bounds, initial, eo);
            if (!quiet)
                std::fprintf(stderr, "%s: %zu evaluations in %d run(s), error %.6e, %.2fs\n", optim::evolution_method_name(eo.method),
                             er.evaluations, er.runs, er.best_error, er.seconds);
            result.best = er.best;
            result.best_error = er.best_error;
            result.evaluations = er.evaluations;
            result.stop_reason = er.stop_reason;
            result.seconds = er.seconds;
            evolution_runs = er.runs;
        } else if (plan.global == Global::varpro) {
            // b alone is searched; kd, ks are solved linearly for each b (fit/phong_linear.h). A b costs
            // four basis shadings and one objective evaluation: counted as 5 evaluations.
            const auto t_start = std::chrono::steady_clock::now();
            objective.set_parallel_pixels(true);
            const std::size_t budget = plan.max_evaluations > 0 ? plan.max_evaluations : 2000;
            const std::size_t b_evals = std::max<std::size_t>(3, std::min<std::size_t>(40, (plan.local ? budget / 4 : budget) / 5));
            auto at_b = [&](double b) {
                const PhongLinearSolution lin = solve_phong_linear(cache, target, b);
                return std::vector<double>{lin.kd.r, lin.kd.g, lin.kd.b, lin.ks, b};
            };
            const auto [b_lo, b_hi] = space.range("b_deg");
            const optim::ScalarResult sr = optim::minimize_scalar([&](double b) { return stoppable(at_b(b)); }, b_lo, b_hi,
                                                                  true, std::min<std::size_t>(16, b_evals), b_evals);
            result.best = at_b(sr.x);
            result.best_error = stoppable(result.best);
            result.evaluations = 5 * (sr.evaluations + 1);
            result.stop_reason = "evaluations";
            result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
            if (!quiet)
                std::fprintf(stderr, "varpro: b = %.6g deg after %zu b values, error %.6e, %.2fs\n", sr.x, sr.evaluations,
                             result.best_error, result.seconds);
        } else {
            // No global stage: the local method starts from the Table 2 point or one uniform draw in the box.
            result.best = initial;
            if (result.best.empty()) {
                Rng rng(ga_options.seed, 0, 0, 0x1417);
                for (std::size_t j = 0; j < bounds.dimension(); ++j) result.best.push_back(rng.uniform(bounds.lower[j], bounds.upper[j]));
            }
            result.stop_reason = "skipped";
        }
        if (plan.local) {
            optim::LocalOptions lo;
            lo.method = *plan.local;
            const std::size_t used = result.evaluations;
            lo.max_evaluations = plan.max_evaluations > 0 ? (plan.max_evaluations > used ? plan.max_evaluations - used : 0) : 1000;
            if (lo.max_evaluations > 0) {
                objective.set_parallel_pixels(true);  // one candidate at a time: every core on its pixels
                polish = refine_local(stoppable, bounds, result.best, lo);
                if (!quiet)
                    std::fprintf(stderr, "%s: %zu evaluations, error %.6e -> %.6e (%s), %.2fs\n", optim::local_method_name(*plan.local),
                                 polish->evaluations, polish->start_error, polish->best_error, polish->stop_reason.c_str(),
                                 polish->seconds);
                if (polish->best_error <= result.best_error || plan.global == Global::none) {
                    result.best = polish->best;
                    result.best_error = polish->best_error;
                }
                result.evaluations += polish->evaluations;
                result.seconds += polish->seconds;
            }
        }
    } catch (const optim::Interrupted&) {
        return interrupted();
    }

    objective.set_parallel_pixels(false);
    return out;
}

}  // namespace matfit::app
