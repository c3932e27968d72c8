#include <gtest/gtest.h>

#include <cmath>

#include "matfit/optim/evolution.h"

namespace matfit::optim {
namespace {

// A rotated, badly scaled ellipsoid: minimum 0 at (0.3, -0.2, 0.7, 0.1) inside the box.
struct Ellipsoid final : Objective {
    double operator()(std::span<const double> x) const override {
        const double a = x[0] - 0.3, b = x[1] + 0.2, c = x[2] - 0.7, d = x[3] - 0.1;
        return std::pow(a + b, 2) + 100 * std::pow(a - b, 2) + 10 * c * c + 1000 * d * d;
    }
};

BoxBounds box4() { return {{-1, -1, -1, -1}, {1, 1, 1, 1}, {}}; }

}  // namespace

TEST(Evolution, CmaesAndDeFindTheEllipsoidMinimum) {
    for (EvolutionMethod m : {EvolutionMethod::cmaes, EvolutionMethod::de}) {
        EvolutionOptions o;
        o.method = m;
        o.max_evaluations = m == EvolutionMethod::cmaes ? 3000 : 8000;
        const EvolutionResult r = run_evolution(Ellipsoid{}, box4(), {}, o);
        EXPECT_NEAR(r.best[0], 0.3, 1e-3) << evolution_method_name(m);
        EXPECT_NEAR(r.best[1], -0.2, 1e-3) << evolution_method_name(m);
        EXPECT_NEAR(r.best[2], 0.7, 1e-3) << evolution_method_name(m);
        EXPECT_NEAR(r.best[3], 0.1, 1e-3) << evolution_method_name(m);
        EXPECT_LE(r.evaluations, o.max_evaluations);
        EXPECT_GE(r.runs, 1);
    }
}

TEST(Evolution, SameSeedSameResultOtherSeedOtherPath) {
    EvolutionOptions o;
    o.max_evaluations = 400;
    const EvolutionResult a = run_evolution(Ellipsoid{}, box4(), {}, o), b = run_evolution(Ellipsoid{}, box4(), {}, o);
    EXPECT_EQ(a.best, b.best);
    EXPECT_EQ(a.evaluations, b.evaluations);
    o.seed = 2;
    EXPECT_NE(run_evolution(Ellipsoid{}, box4(), {}, o).best, a.best);
}

TEST(Evolution, TheInitialPointIsInTheFirstPopulation) {
    // With a tiny budget, the result can be no worse than the given start (the minimum itself here).
    EvolutionOptions o;
    o.max_evaluations = 24;
    const EvolutionResult r = run_evolution(Ellipsoid{}, box4(), {0.3, -0.2, 0.7, 0.1}, o);
    EXPECT_LT(r.best_error, 1e-20);
}

TEST(Evolution, BadInputIsRefused) {
    EvolutionOptions o;
    o.max_evaluations = 3;
    EXPECT_THROW(run_evolution(Ellipsoid{}, box4(), {}, o), std::invalid_argument);
    EXPECT_THROW(run_evolution(Ellipsoid{}, BoxBounds{{0}, {0}, {}}, {}, {}), std::invalid_argument);
}

}  // namespace matfit::optim
