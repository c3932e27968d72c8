#include "matfit/optim/local.h"

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

namespace matfit::optim {

LocalMethod local_method_from_name(const std::string& name) {
    if (name == "bobyqa") return LocalMethod::bobyqa;
    if (name == "nelder-mead") return LocalMethod::nelder_mead;
    throw InvalidArgument("unknown local method '" + name + "' (expected bobyqa or nelder-mead)");
}

const char* local_method_name(LocalMethod m) { return m == LocalMethod::bobyqa ? "bobyqa" : "nelder-mead"; }

namespace {

// NLopt works in a box scaled to [0, 1]^n here, so one tolerance and one step fit every coordinate.
struct Scaled {
    const Objective* objective;
    const BoxBounds* bounds;
    std::vector<double> x;  // scratch, unscaled
    std::size_t evaluations = 0;
    double best = std::numeric_limits<double>::infinity();
    std::vector<double> best_x;
    double first = std::numeric_limits<double>::quiet_NaN();  // NLopt's first call is the start
    std::exception_ptr error;  // what the objective threw (NLopt reports only "forced stop")
};

double scaled_objective(unsigned n, const double* u, double* grad, void* data) {
    (void)grad;  // derivative-free methods only
    auto* s = static_cast<Scaled*>(data);
    for (unsigned j = 0; j < n; ++j)
        s->x[j] = s->bounds->lower[j] + std::clamp(u[j], 0.0, 1.0) * (s->bounds->upper[j] - s->bounds->lower[j]);
    double e = 0;
    try {
        e = (*s->objective)(s->x);
    } catch (...) {
        s->error = std::current_exception();
        throw;  // NLopt's C++ wrapper stops the run (forced stop)
    }
    if (!std::isfinite(e)) e = std::numeric_limits<double>::max();
    if (s->evaluations++ == 0) s->first = e;
    if (e < s->best) {
        s->best = e;
        s->best_x = s->x;
    }
    return e;
}

}  // namespace

LocalResult refine_local(const Objective& objective, const BoxBounds& bounds, const std::vector<double>& start,
                         const LocalOptions& options) {
    const std::size_t n = bounds.dimension();
    if (n == 0 || bounds.upper.size() != n || start.size() != n)
        throw InvalidArgument("refine_local: bounds and start must have the same, non-zero size");
    if (options.max_evaluations < 1) throw InvalidArgument("refine_local: max_evaluations must be at least 1");
    if (!(options.initial_step > 0 && options.initial_step <= 1))
        throw InvalidArgument("refine_local: initial_step must be in (0, 1]");
    const auto t0 = std::chrono::steady_clock::now();

    Scaled s{&objective,
             &bounds,
             std::vector<double>(n),
             0,
             std::numeric_limits<double>::infinity(),
             {},
             std::numeric_limits<double>::quiet_NaN(),
             nullptr};
    std::vector<double> u(n), step(n);
    for (std::size_t j = 0; j < n; ++j) {
        const double w = bounds.upper[j] - bounds.lower[j];
        if (!(w >= 0)) throw InvalidArgument("refine_local: lower > upper for coordinate " + std::to_string(j));
        u[j] = w > 0 ? std::clamp((start[j] - bounds.lower[j]) / w, 0.0, 1.0) : 0.0;
        // A first step that would leave the box is taken the other way.
        step[j] = u[j] + options.initial_step <= 1 ? options.initial_step : -options.initial_step;
    }
    LocalResult result;

    nlopt::opt opt(options.method == LocalMethod::bobyqa ? nlopt::LN_BOBYQA : nlopt::LN_NELDERMEAD,
                   static_cast<unsigned>(n));
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_min_objective(scaled_objective, &s);
    opt.set_maxeval(static_cast<int>(options.max_evaluations));
    opt.set_xtol_abs(options.x_tolerance);
    opt.set_initial_step(std::vector<double>(step.begin(), step.end()));
    double minf = 0;
    result.stop_reason = "converged";
    try {
        nlopt::result r{};
        try {
            r = opt.optimize(u, minf);
        } catch (...) {
            // NLopt turns whatever the objective threw into its own failure: rethrow the original
            // (Interrupted, an input error) instead.
            if (s.error) std::rethrow_exception(s.error);
            throw;
        }
        if (r == nlopt::MAXEVAL_REACHED) result.stop_reason = "evaluations";
    } catch (const nlopt::roundoff_limited&) {
        result.stop_reason = "roundoff";  // the best point so far stands
    } catch (const std::invalid_argument& e) {
        if (s.error) throw;
        throw InvalidArgument(std::string("refine_local: NLopt refused the problem: ") + e.what());
    }
    result.start_error = s.first;
    result.best = s.best_x;
    result.best_error = s.best;
    result.evaluations = s.evaluations;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

}  // namespace matfit::optim
