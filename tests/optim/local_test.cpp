#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "matfit/optim/local.h"

namespace matfit::optim {
namespace {

// Rosenbrock's valley, a standard hard case for local methods: minimum 0 at (1, 1).
struct Rosenbrock final : Objective {
    double operator()(std::span<const double> x) const override {
        return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
    }
};

// A bowl whose minimum (0.25, -3) lies inside the box, with very different scales per axis.
struct Bowl final : Objective {
    double operator()(std::span<const double> x) const override {
        return std::pow((x[0] - 0.25) / 0.01, 2) + std::pow((x[1] + 3) / 10, 2);
    }
};

BoxBounds box(std::vector<double> lo, std::vector<double> hi) { return {std::move(lo), std::move(hi), {}}; }

}  // namespace

TEST(LocalRefine, BothMethodsFindTheRosenbrockMinimum) {
    for (LocalMethod m : {LocalMethod::bobyqa, LocalMethod::nelder_mead}) {
        LocalOptions o;
        o.method = m;
        o.max_evaluations = 4000;
        o.x_tolerance = 1e-9;
        const LocalResult r = refine_local(Rosenbrock{}, box({-2, -2}, {2, 2}), {-1.2, 1}, o);
        EXPECT_NEAR(r.best[0], 1.0, 1e-3) << local_method_name(m);
        EXPECT_NEAR(r.best[1], 1.0, 2e-3) << local_method_name(m);
        EXPECT_LT(r.best_error, 1e-6);
        EXPECT_NEAR(r.start_error, 24.2, 1e-9);  // f(-1.2, 1)
        EXPECT_LE(r.evaluations, 4000u);
    }
}

TEST(LocalRefine, StaysInTheBoxAndStopsAtItsBudget) {
    // The unconstrained minimum (0.25, -3) is outside [0.5, 1] x [0, 1]: the answer is the corner (0.5, 0).
    LocalOptions o;
    o.max_evaluations = 300;
    const LocalResult r = refine_local(Bowl{}, box({0.5, 0}, {1, 1}), {0.9, 0.9}, o);
    EXPECT_NEAR(r.best[0], 0.5, 1e-6);
    EXPECT_NEAR(r.best[1], 0.0, 1e-6);
    o.max_evaluations = 7;
    const LocalResult few = refine_local(Bowl{}, box({0, -10}, {1, 10}), {0.9, 5}, o);
    EXPECT_EQ(few.evaluations, 7u);
    EXPECT_EQ(few.stop_reason, "evaluations");
}

TEST(LocalRefine, SameStartSameResult) {
    LocalOptions o;
    o.method = LocalMethod::nelder_mead;
    o.max_evaluations = 500;
    const LocalResult a = refine_local(Rosenbrock{}, box({-2, -2}, {2, 2}), {0, 0}, o);
    const LocalResult b = refine_local(Rosenbrock{}, box({-2, -2}, {2, 2}), {0, 0}, o);
    EXPECT_EQ(a.best, b.best);
    EXPECT_EQ(a.evaluations, b.evaluations);
}

// A stop asked for mid-run reaches the caller as the objective's own exception (NLopt would
// report a generic failure), so the caller can keep the best point it saw.
TEST(LocalRefine, AStopPassesThroughAsInterrupted) {
    const Rosenbrock f;
    std::atomic<bool> stop{false};
    struct Counting final : Objective {
        const Objective& inner;
        std::atomic<bool>& stop;
        mutable int calls = 0;
        Counting(const Objective& i, std::atomic<bool>& s) : inner(i), stop(s) {}
        double operator()(std::span<const double> x) const override {
            if (++calls == 25) stop = true;
            return inner(x);
        }
    } counting(f, stop);
    const StoppableObjective stoppable(counting, stop);
    for (LocalMethod m : {LocalMethod::bobyqa, LocalMethod::nelder_mead}) {
        stop = false;
        counting.calls = 0;
        LocalOptions o;
        o.method = m;
        o.max_evaluations = 1000;
        EXPECT_THROW(refine_local(stoppable, box({-2, -2}, {2, 2}), {-1.2, 1.0}, o), Interrupted);
        EXPECT_EQ(counting.calls, 25);
    }
}

TEST(LocalRefine, BadInputIsRefused) {
    EXPECT_THROW(local_method_from_name("lbfgs"), std::invalid_argument);
    EXPECT_THROW(refine_local(Bowl{}, box({0}, {1}), {0.5, 0.5}, {}), std::invalid_argument);
}

}  // namespace matfit::optim
