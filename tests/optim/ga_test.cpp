#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "matfit/core/parallel.h"
#include "matfit/optim/ga.h"

namespace matfit::optim {

// Shifted sphere function: known minimum 0 at `centre`.
struct Sphere final : Objective {
    std::vector<double> centre;
    mutable std::atomic<int> calls{0};
    explicit Sphere(std::vector<double> c) : centre(std::move(c)) {}
    double operator()(std::span<const double> x) const override {
        ++calls;
        double s = 0;
        for (std::size_t i = 0; i < x.size(); ++i) s += (x[i] - centre[i]) * (x[i] - centre[i]);
        return s;
    }
};

static BoxBounds box(std::size_t n, double lo, double hi) {
    return {std::vector<double>(n, lo), std::vector<double>(n, hi)};
}

TEST(GaOperators, OnePointCrossoverTakesThePrefixOfOneParentAndTheSuffixOfTheOther) {
    const std::vector<double> a{1, 2, 3, 4, 5}, b{10, 20, 30, 40, 50};
    EXPECT_EQ(one_point_crossover(a, b, 2), (std::vector<double>{1, 2, 30, 40, 50}));
    EXPECT_EQ(one_point_crossover(a, b, 4), (std::vector<double>{1, 2, 3, 4, 50}));
}

TEST(GaOperators, MutationStaysWithinRangeAndBounds) {
    const BoxBounds b = box(4, 0, 1);
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<double> g{0.5, 0.999, 0.0, 0.2};
        Rng rng(3, trial);
        mutate(g, b, 1.0, 0.3, rng);
        EXPECT_GE(g[0], 0.5 * 0.7 - 1e-12);
        EXPECT_LE(g[0], 0.5 * 1.3 + 1e-12);
        EXPECT_LE(g[1], 1.0);  // clamped to the upper bound
        EXPECT_GE(g[2], 0.0);  // a zero gene moves by at most range * 0.01 * (hi - lo)
        EXPECT_LE(g[2], 0.003 + 1e-12);
        EXPECT_GE(g[3], 0.14 - 1e-12);
        EXPECT_LE(g[3], 0.26 + 1e-12);
    }
}

TEST(GaOperators, LogScaleGenesMutateByAnAbsoluteStep) {
    BoxBounds b = box(2, -10, 10);
    b.log_scale = {true, false};
    double lo = 1e9, hi = -1e9;
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<double> g{0.0, 0.0};  // ln q = 0 (q = 1): a relative step could not move it
        Rng rng(5, trial);
        mutate(g, b, 1.0, 0.3, rng);
        lo = std::min(lo, g[0]);
        hi = std::max(hi, g[0]);
        EXPECT_LE(std::abs(g[1]), 0.3 * 0.2 + 1e-12);  // the linear gene keeps the floor rule
    }
    EXPECT_GE(lo, -0.3 - 1e-12);
    EXPECT_LE(hi, 0.3 + 1e-12);
    EXPECT_LT(lo, -0.29);  // the whole +-range is used
    EXPECT_GT(hi, 0.29);
}

TEST(GaOperators, MutationProbabilityZeroChangesNothing) {
    std::vector<double> g{0.5, 0.25};
    Rng rng(1);
    mutate(g, box(2, 0, 1), 0.0, 0.3, rng);
    EXPECT_EQ(g, (std::vector<double>{0.5, 0.25}));
}

TEST(Ga, TheBestAlwaysSurvives) {
    Sphere f({0.3, 0.7, 0.1});
    GaOptions o;
    o.generations = 30;
    const GaResult r = run_ga(f, box(3, 0, 1), {}, o);
    ASSERT_EQ(r.history.size(), 31u);
    for (std::size_t i = 1; i < r.history.size(); ++i)
        EXPECT_LE(r.history[i].best_error, r.history[i - 1].best_error) << "generation " << i;
}

TEST(Ga, ConvergesOnAFunctionWithAKnownMinimum) {
    Sphere f({0.3, 0.7, 0.1, 0.55});
    GaOptions o;
    o.generations = 150;
    o.mutation = 0.3;
    const GaResult r = run_ga(f, box(4, 0, 1), std::vector<double>(4, 0.5), o);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.best[i], f.centre[i], 0.01) << i;
    EXPECT_EQ(r.stop_reason, "generations");
}

TEST(Ga, EvaluationCountIsReplacedTimesGenerationsPlusTheInitialPopulation) {
    Sphere f({0.5, 0.5});
    GaOptions o;
    o.population = 40;
    o.replacement = 0.8;
    o.generations = 10;
    const GaResult random_start = run_ga(f, box(2, 0, 1), {}, o);
    EXPECT_EQ(random_start.evaluations, 40u + 10u * 32u);
    EXPECT_EQ(f.calls.load(), 40 + 10 * 32);
    // A shared Table-2 start is evaluated once.
    const GaResult paper_start = run_ga(f, box(2, 0, 1), {0.2, 0.2}, o);
    EXPECT_EQ(paper_start.evaluations, 1u + 10u * 32u);
}

TEST(Ga, StopsAtTheTargetError) {
    Sphere f({0.5, 0.5});
    GaOptions o;
    o.generations = 1000;
    o.target_error = 1e-3;
    const GaResult r = run_ga(f, box(2, 0, 1), {}, o);
    EXPECT_EQ(r.stop_reason, "target_error");
    EXPECT_LE(r.best_error, 1e-3);
    EXPECT_LT(r.generations, 1000);
}

TEST(Ga, CallbackCanStopTheRun) {
    Sphere f({0.5, 0.5});
    GaOptions o;
    const GaResult r = run_ga(f, box(2, 0, 1), {}, o, [](const GaGeneration& g) { return g.generation < 3; });
    EXPECT_EQ(r.generations, 3);
    EXPECT_EQ(r.stop_reason, "interrupted");
}

TEST(Ga, BitIdenticalAcrossThreadCountsAndDifferentAcrossSeeds) {
    Sphere f({0.3, 0.7, 0.1, 0.9, 0.4});
    GaOptions o;
    o.generations = 20;
    o.seed = 11;
    GaResult one, two;
    {
        ThreadLimit limit(1);
        one = run_ga(f, box(5, 0, 1), {}, o);
    }
    {
        ThreadLimit limit(2);
        two = run_ga(f, box(5, 0, 1), {}, o);
    }
    EXPECT_EQ(one.best, two.best);
    EXPECT_EQ(one.best_error, two.best_error);
    for (std::size_t g = 0; g < one.history.size(); ++g)
        EXPECT_EQ(one.history[g].mean_error, two.history[g].mean_error);
    o.seed = 12;
    const GaResult other = run_ga(f, box(5, 0, 1), {}, o);
    EXPECT_NE(other.best, one.best);
}

TEST(GaOptions, ValidateNamesTheFieldAndTheBound) {
    GaOptions o;
    EXPECT_EQ(o.validate(), "");
    o.population = 1;
    EXPECT_EQ(o.validate(), "population: 1: expected at least 2 individuals");
    o = GaOptions{};
    o.crossover = 1.5;
    EXPECT_EQ(o.validate(), "crossover: 1.5: expected a probability in [0, 1]");
    o = GaOptions{};
    o.mutation = -0.1;
    EXPECT_EQ(o.validate(), "mutation: -0.1: expected a probability in [0, 1]");
    Sphere f({0.5});
    EXPECT_THROW(run_ga(f, box(1, 0, 1), {}, o), std::invalid_argument);
}

// A run resumed from the state its checkpoint saw after any generation ends exactly as the run
// that was never stopped: same best, error, evaluations and history (the random streams are
// keyed by generation, so no generator state is saved).
TEST(Ga, ResumedFromAnyCheckpointEndsAsTheUninterruptedRun) {
    const Sphere f({0.3, -0.2, 0.7, 0.1});
    GaOptions o;
    o.population = 12;
    o.generations = 15;
    o.seed = 5;
    std::vector<GaState> states;
    const GaResult full = run_ga(f, box(4, -1, 1), {}, o, {}, [&](const GaState& s) { states.push_back(s); });
    ASSERT_EQ(states.size(), 16u);  // the initial population and each generation
    for (int k : {0, 1, 7, 14, 15}) {
        const GaState& st = states[static_cast<std::size_t>(k)];
        EXPECT_EQ(st.generation, k);
        const GaResult r = run_ga(f, box(4, -1, 1), {}, o, {}, {}, &st);
        EXPECT_EQ(r.best, full.best) << k;
        EXPECT_EQ(r.best_error, full.best_error) << k;
        EXPECT_EQ(r.evaluations, full.evaluations) << k;
        EXPECT_EQ(r.generations, full.generations) << k;
        ASSERT_EQ(r.history.size(), full.history.size()) << k;
        for (std::size_t g = 0; g < r.history.size(); ++g) {
            EXPECT_EQ(r.history[g].best, full.history[g].best) << k << " " << g;
            EXPECT_EQ(r.history[g].mean_error, full.history[g].mean_error) << k << " " << g;
        }
    }
    // A state from other options is refused, not silently continued.
    GaOptions other = o;
    other.population = 10;
    EXPECT_THROW(run_ga(f, box(4, -1, 1), {}, other, {}, {}, &states[3]), std::invalid_argument);
}

// The callback's stop still leaves a checkpoint of the generation it ended.
TEST(Ga, AStoppedRunCheckpointsItsLastGeneration) {
    const Sphere f({0.3, -0.2});
    GaOptions o;
    o.population = 8;
    o.generations = 20;
    int last = -1;
    const GaResult r = run_ga(
        f, box(2, -1, 1), {}, o, [](const GaGeneration& g) { return g.generation < 4; },
        [&](const GaState& s) { last = s.generation; });
    EXPECT_EQ(r.stop_reason, "interrupted");
    EXPECT_EQ(r.generations, 4);
    EXPECT_EQ(last, 4);
}

}  // namespace matfit::optim
