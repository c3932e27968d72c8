#include "matfit/fitting/search.h"

#include <chrono>
#include <cmath>
#include <functional>
#include <tuple>
#include <cstdio>
#include <limits>
#include <mutex>

#include "matfit/core/error.h"
#include "matfit/core/format.h"
#include "matfit/core/rng.h"
#include "matfit/fit/phong_linear.h"
#include "matfit/fit/plastic_linear.h"
#include "matfit/optim/evolution.h"
#include "matfit/optim/scalar.h"

namespace matfit::fitting {
namespace {

// The objective as the methods other than the GA see it: refuses to start an evaluation once a
// stop was asked for (optim::Interrupted, which the methods let pass), and reports each
// evaluation to the progress callback.
class ReportingObjective final : public optim::Objective {
public:
    ReportingObjective(const optim::Objective& inner, const std::atomic<bool>& stop, const ProgressCallback& progress)
        : m_inner(inner), m_stop(stop), m_progress(progress) {}

    void begin_stage(const std::string& stage) {
        const std::lock_guard lock(m_mutex);
        m_progress_state = Progress{.event = Progress::Event::evaluation, .stage = stage};
        m_best = std::numeric_limits<double>::infinity();
        m_t0 = std::chrono::steady_clock::now();
    }
    double operator()(std::span<const double> x) const override {
        check();
        const double e = m_inner(x);
        report(std::span<const double>(&e, 1));
        return e;
    }
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override {
        check();
        m_inner.evaluate(xs, out);
        report(out);
    }

private:
    void check() const {
        if (m_stop.load() || m_refused.load()) throw optim::Interrupted();
    }
    void report(std::span<const double> errors) const {
        if (!m_progress) return;
        const std::lock_guard lock(m_mutex);
        for (double e : errors) m_best = std::min(m_best, e);
        m_progress_state.evaluations += errors.size();
        m_progress_state.best_error = m_best;
        m_progress_state.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_t0).count();
        if (!m_progress(m_progress_state)) m_refused = true;
    }

    const optim::Objective& m_inner;
    const std::atomic<bool>& m_stop;
    const ProgressCallback& m_progress;
    mutable std::mutex m_mutex;
    mutable Progress m_progress_state;
    mutable double m_best = 0;
    mutable std::atomic<bool> m_refused{false};
    std::chrono::steady_clock::time_point m_t0;
};

// CMA-ES or DE (pagmo2) with the global stage's share of the budget; returns the stage's summary.
std::string evolution_stage(const SearchPlan& plan, ReportingObjective& reporting, const optim::BoxBounds& bounds,
                            const std::vector<double>& initial, std::uint64_t seed, SearchOutcome& out) {
    optim::EvolutionOptions eo;
    eo.method = plan.global == Global::cmaes ? optim::EvolutionMethod::cmaes : optim::EvolutionMethod::de;
    const std::size_t budget = plan.max_evaluations > 0 ? plan.max_evaluations : kGlobalBudget;
    eo.max_evaluations = plan.global_budget(budget);
    eo.seed = seed;
    const char* name = optim::evolution_method_name(eo.method);
    reporting.begin_stage(name);
    const optim::EvolutionResult er = run_evolution(reporting, bounds, initial, eo);
    optim::GaResult& result = out.result;
    result.best = er.best;
    result.best_error = er.best_error;
    result.evaluations = er.evaluations;
    result.stop_reason = er.stop_reason;
    result.seconds = er.seconds;
    out.evolution_runs = er.runs;
    return format("%s: %zu evaluations in %d run(s), error %.6e, %.2fs", name, er.evaluations, er.runs, er.best_error,
                  er.seconds);
}

// Variable projection (Phong): b alone is searched, kd and ks solved linearly for each b
// (fit/phong_linear.h); returns the stage's summary.
std::string varpro_stage(const SearchPlan& plan, ReportingObjective& reporting, const ParameterSpace& space,
                         std::span<const FitView> views, optim::GaResult& result) {
    const auto t_start = std::chrono::steady_clock::now();
    const std::size_t budget = plan.max_evaluations > 0 ? plan.max_evaluations : kGlobalBudget;
    const std::size_t b_evals = std::max<std::size_t>(
        kVarproMinValues,
        std::min<std::size_t>(kVarproMaxValues, (plan.local ? budget / 4 : budget) / kVarproCostPerValue));
    auto at_b = [&](double b) {
        const PhongLinearSolution lin = solve_phong_linear(views, b);
        return std::vector<double>{lin.kd.r, lin.kd.g, lin.kd.b, lin.ks, b};
    };
    const auto [b_lo, b_hi] = space.range("b_deg");
    reporting.begin_stage("varpro");
    const optim::ScalarResult sr = optim::minimize_scalar([&](double b) { return reporting(at_b(b)); }, b_lo, b_hi,
                                                          true, std::min<std::size_t>(kVarproGrid, b_evals), b_evals);
    result.best = at_b(sr.x);
    result.best_error = reporting(result.best);
    result.evaluations = kVarproCostPerValue * (sr.evaluations + 1);
    result.stop_reason = "evaluations";
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return format("varpro: b = %.6g deg after %zu b values, error %.6e, %.2fs", sr.x, sr.evaluations, result.best_error,
                  result.seconds);
}

// A full parameter vector's free part in search coordinates (ln of log-scale parameters).
std::vector<double> free_part(const ParameterSpace& space, const std::vector<double>& full) {
    std::vector<double> x;
    for (std::size_t i : space.free_indices()) x.push_back(space.parameters()[i].log ? std::log(full[i]) : full[i]);
    return x;
}

// A function as an optimiser's objective.
class FunctionObjective final : public optim::Objective {
public:
    explicit FunctionObjective(std::function<double(std::span<const double>)> f) : m_f(std::move(f)) {}
    double operator()(std::span<const double> x) const override { return m_f(x); }

private:
    std::function<double(std::span<const double>)> m_f;
};

// Variable projection (plastic): alpha and eta searched, kd, ks (unless fixed) and the ambient
// (with --fit-ambient) solved linearly for each (fit/plastic_linear.h): a grid over the free ones
// (alpha log-spaced), then BOBYQA from the grid's best; returns the stage's summary.
std::string plastic_varpro_stage(const SearchPlan& plan, ReportingObjective& reporting, const ParameterSpace& space,
                                 std::span<const FitView> views, optim::GaResult& result) {
    const auto t_start = std::chrono::steady_clock::now();
    const PlasticMaterial proto = std::get<PlasticMaterial>(space.prototype());
    const auto [a_lo, a_hi] = space.range("alpha");
    const auto [e_lo, e_hi] = space.range("eta");
    const auto [ks_lo, ks_hi] = space.range("ks");
    PlasticLinearProblem problem;
    problem.solve_ks = ks_lo < ks_hi;
    problem.ks_lower = ks_lo;
    problem.ks_upper = ks_hi;
    problem.solve_ambient = space.has_ambient();
    if (problem.solve_ambient) problem.ambient_upper = space.range("ambient_r").second;
    PlasticLinearSolver solver(views);  // one (alpha, eta) at a time: the methods below are serial
    auto at = [&](double alpha, double eta) {
        PlasticMaterial m = proto;
        m.alpha = alpha;
        m.eta = eta;
        m.ks = problem.solve_ks ? 1.0 : ks_lo;
        const PlasticLinearSolution sol = solver.solve(m, problem);
        std::vector<double> full = space.from_material(sol.material);
        if (problem.solve_ambient) {
            const int i = space.index_of("ambient_r");
            for (int c = 0; c < 3; ++c) full[static_cast<std::size_t>(i + c)] = sol.ambient[c];
        }
        return free_part(space, full);
    };
    const bool alpha_free = a_lo < a_hi, eta_free = e_lo < e_hi;
    // The stage's share of the budget (three quarters of it with a local stage after: the polish
    // of a varpro result takes few steps), in (alpha, eta) values: the full grid and BOBYQA steps
    // when it allows, else a grid shrunk evenly in both with 60% of the values.
    const std::size_t budget = plan.max_evaluations > 0 ? plan.max_evaluations : kGlobalBudget;
    const int values_allowed =
        std::max(8, static_cast<int>((plan.local ? budget * 3 / 4 : budget) / kVarproCostPerValue) - 1);
    int n_alpha = alpha_free ? kPlasticGridAlpha : 1, n_eta = eta_free ? kPlasticGridEta : 1;
    if (n_alpha * n_eta > values_allowed * 3 / 5) {
        const double g = values_allowed * 0.6;
        if (eta_free) n_eta = std::clamp(static_cast<int>(std::lround(std::sqrt(g / 1.5))), 2, kPlasticGridEta);
        if (alpha_free) n_alpha = std::clamp(static_cast<int>(g / n_eta), 3, kPlasticGridAlpha);
    }
    const int local_steps = std::min(kPlasticVarproLocal, std::max(0, values_allowed - n_alpha * n_eta));
    reporting.begin_stage("varpro");
    double best_error = std::numeric_limits<double>::infinity(), best_alpha = a_lo, best_eta = e_lo;
    std::size_t values = 0;
    for (int i = 0; i < n_alpha; ++i) {
        const double alpha = n_alpha == 1 ? a_lo : std::exp(std::log(a_lo) + (std::log(a_hi) - std::log(a_lo)) * i / (n_alpha - 1));
        for (int j = 0; j < n_eta; ++j) {
            const double eta = n_eta == 1 ? e_lo : e_lo + (e_hi - e_lo) * j / (n_eta - 1);
            const double e = reporting(at(alpha, eta));
            ++values;
            if (e < best_error) {
                best_error = e;
                best_alpha = alpha;
                best_eta = eta;
            }
        }
    }
    // BOBYQA over (ln alpha, eta), the free ones, from the grid's best.
    optim::BoxBounds box;
    std::vector<double> start;
    if (alpha_free) {
        box.lower.push_back(std::log(a_lo));
        box.upper.push_back(std::log(a_hi));
        box.log_scale.push_back(true);
        start.push_back(std::log(best_alpha));
    }
    if (eta_free) {
        box.lower.push_back(e_lo);
        box.upper.push_back(e_hi);
        box.log_scale.push_back(false);
        start.push_back(best_eta);
    }
    auto coords = [&](std::span<const double> y) {
        const double alpha = alpha_free ? std::exp(y[0]) : a_lo;
        const double eta = eta_free ? y[alpha_free ? 1 : 0] : e_lo;
        return std::pair{alpha, eta};
    };
    if (!start.empty() && local_steps >= 2 * static_cast<int>(start.size()) + 2) {  // BOBYQA's least
        const FunctionObjective projected([&](std::span<const double> y) {
            const auto [alpha, eta] = coords(y);
            return reporting(at(alpha, eta));
        });
        optim::LocalOptions lo;
        lo.max_evaluations = static_cast<std::size_t>(local_steps);
        lo.initial_step = 0.5 / std::max(n_alpha, n_eta);
        const optim::LocalResult lr = refine_local(projected, box, start, lo);
        values += lr.evaluations;
        if (lr.best_error < best_error) std::tie(best_alpha, best_eta) = coords(lr.best);
    }
    result.best = at(best_alpha, best_eta);
    result.best_error = reporting(result.best);
    result.evaluations = kVarproCostPerValue * (values + 1);
    result.stop_reason = "evaluations";
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return format("varpro: alpha = %.6g, eta = %.6g after %zu (alpha, eta) values, error %.6e, %.2fs", best_alpha,
                  best_eta, values, result.best_error, result.seconds);
}

}  // namespace

SearchOutcome run_search(const SearchPlan& plan, ResidualObjective& objective, const optim::TracedObjective& traced,
                         const ParameterSpace& space, std::span<const FitView> views,
                         const optim::GaOptions& ga_options, Init init, const SearchHooks& hooks) {
    const std::vector<double> initial = init == Init::paper ? space.free_paper_initial() : std::vector<double>{};
    const optim::BoxBounds bounds = space.free_bounds();
    SearchOutcome out;
    optim::GaResult& result = out.result;
    static const std::atomic<bool> never{false};
    const std::atomic<bool>& stop = hooks.stop ? *hooks.stop : never;
    ReportingObjective reporting(traced, stop, hooks.progress);
    auto stage_done = [&](const std::string& stage, std::string summary) {
        if (hooks.progress)
            hooks.progress(Progress{.event = Progress::Event::stage, .stage = stage, .summary = std::move(summary)});
    };
    // An interrupted method other than the GA: the best point the trace saw stands.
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
            if (plan.max_evaluations > 0) ga.max_evaluations = plan.global_budget(plan.max_evaluations);
            // The GA ends its generation, then stops.
            auto on_generation = [&](const optim::GaGeneration& g) {
                const bool go = !hooks.progress || hooks.progress(Progress{.event = Progress::Event::generation,
                                                                           .stage = "ga",
                                                                           .generation = g.generation,
                                                                           .generations = ga.generations,
                                                                           .evaluations = g.evaluations,
                                                                           .best_error = g.best_error,
                                                                           .mean_error = g.mean_error,
                                                                           .seconds = g.seconds,
                                                                           .ga = &g});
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
            const std::string summary = evolution_stage(plan, reporting, bounds, initial, ga_options.seed, out);
            stage_done(optim::evolution_method_name(plan.global == Global::cmaes ? optim::EvolutionMethod::cmaes
                                                                                 : optim::EvolutionMethod::de),
                       summary);
        } else if (plan.global == Global::varpro) {
            objective.set_parallel_pixels(true);
            stage_done("varpro", std::holds_alternative<PlasticMaterial>(space.prototype())
                                     ? plastic_varpro_stage(plan, reporting, space, views, result)
                                     : varpro_stage(plan, reporting, space, views, result));
        } else {
            // No global stage: the local method starts from the Table 2 point or one uniform draw in the box.
            result.best = initial;
            if (result.best.empty()) {
                Rng rng(ga_options.seed, 0, 0, 0x1417);
                for (std::size_t j = 0; j < bounds.dimension(); ++j)
                    result.best.push_back(rng.uniform(bounds.lower[j], bounds.upper[j]));
            }
            result.stop_reason = "skipped";
        }
        if (plan.local) {
            optim::LocalOptions lo;
            lo.method = *plan.local;
            lo.x_tolerance = plan.local_tolerance;
            lo.max_evaluations = plan.local_budget(result.evaluations);
            if (lo.max_evaluations > 0) {
                objective.set_parallel_pixels(true);  // one candidate at a time: every core on its pixels
                const char* name = optim::local_method_name(*plan.local);
                reporting.begin_stage(name);
                out.polish = refine_local(reporting, bounds, result.best, lo);
                const optim::LocalResult& polish = *out.polish;
                stage_done(name,
                           format("%s: %zu evaluations, error %.6e -> %.6e (%s), %.2fs", name, polish.evaluations,
                                  polish.start_error, polish.best_error, polish.stop_reason.c_str(), polish.seconds));
                if (polish.best_error <= result.best_error || plan.global == Global::none) {
                    result.best = polish.best;
                    result.best_error = polish.best_error;
                }
                result.evaluations += polish.evaluations;
                result.seconds += polish.seconds;
            }
        }
    } catch (const optim::Interrupted&) {
        return interrupted();
    }

    objective.set_parallel_pixels(false);
    return out;
}

}  // namespace matfit::fitting
