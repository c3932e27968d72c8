#include "matfit/optim/ga.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace matfit::optim {

std::string GaOptions::validate() const {
    std::ostringstream os;
    auto prob = [&](const char* name, double v) {
        if (!(v >= 0 && v <= 1) && os.tellp() == 0) os << name << ": " << v << ": expected a probability in [0, 1]";
    };
    if (population < 2)
        os << "population: " << population << ": expected at least 2 individuals";
    else if (generations < 0)
        os << "generations: " << generations << ": expected >= 0";
    prob("replacement", replacement);
    prob("crossover", crossover);
    prob("mutation", mutation);
    if (os.tellp() == 0 && !(mutation_range > 0 && mutation_range <= 1))
        os << "mutation-range: " << mutation_range << ": expected a value in (0, 1]";
    if (os.tellp() == 0 && !(target_error >= 0)) os << "target-error: " << target_error << ": expected >= 0";
    if (os.tellp() == 0 && !(time_limit_s >= 0)) os << "time-limit: " << time_limit_s << ": expected >= 0 seconds";
    return os.str();
}

std::vector<double> one_point_crossover(const std::vector<double>& a, const std::vector<double>& b, std::size_t cut) {
    std::vector<double> child(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(cut));
    child.insert(child.end(), b.begin() + static_cast<std::ptrdiff_t>(cut), b.end());
    return child;
}

void mutate(std::vector<double>& genes, const BoxBounds& bounds, double probability, double range, Rng& rng) {
    for (std::size_t j = 0; j < genes.size(); ++j) {
        if (!(rng.uniform() < probability)) continue;
        const double u = rng.uniform(-range, range);
        // A log-scale gene x = ln q: the paper's relative step q (1 + u) becomes x + u, a factor e^u.
        const double scale =
            bounds.is_log(j) ? 1.0 : std::max(std::abs(genes[j]), 0.01 * (bounds.upper[j] - bounds.lower[j]));
        genes[j] = std::clamp(genes[j] + u * scale, bounds.lower[j], bounds.upper[j]);
    }
}

namespace {

struct Individual {
    std::vector<double> genes;
    double error = std::numeric_limits<double>::infinity();
};

// One batch per generation through the objective's parallel evaluation path.
void evaluate(const Objective& f, std::vector<Individual>& pop, std::size_t from) {
    std::vector<std::vector<double>> batch;
    for (std::size_t i = from; i < pop.size(); ++i) batch.push_back(pop[i].genes);
    std::vector<double> errors(batch.size());
    f.evaluate(batch, errors);
    for (std::size_t i = 0; i < batch.size(); ++i)
        pop[from + i].error = std::isnan(errors[i]) ? std::numeric_limits<double>::infinity() : errors[i];
}

// Rank order: error ascending, ties by position (stable), so selection is deterministic.
void rank(std::vector<Individual>& pop) {
    std::stable_sort(pop.begin(), pop.end(),
                     [](const Individual& a, const Individual& b) { return a.error < b.error; });
}

GaGeneration summarise(const std::vector<Individual>& pop, int generation, std::size_t evaluations, double seconds) {
    GaGeneration g;
    g.generation = generation;
    g.evaluations = evaluations;
    g.best_error = pop.front().error;
    g.best = pop.front().genes;
    double sum = 0;
    for (const auto& ind : pop) sum += ind.error;
    g.mean_error = sum / static_cast<double>(pop.size());
    g.seconds = seconds;
    return g;
}

// Options, bounds, start and resumed state checked before any evaluation (InvalidArgument).
void check_run(const BoxBounds& bounds, const std::vector<double>& initial, const GaOptions& options,
               const GaState* resume) {
    if (const std::string err = options.validate(); !err.empty()) throw InvalidArgument(err);
    const std::size_t n = bounds.dimension();
    if (n == 0 || bounds.upper.size() != n)
        throw InvalidArgument("bounds: expected matching, non-empty lower and upper");
    for (std::size_t j = 0; j < n; ++j)
        if (!(bounds.lower[j] <= bounds.upper[j]))
            throw InvalidArgument("bounds: lower > upper for gene " + std::to_string(j));
    if (!initial.empty() && initial.size() != n) throw InvalidArgument("initial: wrong number of genes");
    if (resume) {
        const auto pop_size = static_cast<std::size_t>(options.population);
        bool ok = resume->genes.size() == pop_size && resume->errors.size() == pop_size && resume->generation >= 0 &&
                  resume->generation <= options.generations &&
                  resume->history.size() == static_cast<std::size_t>(resume->generation) + 1;
        for (const auto& g : resume->genes) ok = ok && g.size() == n;
        if (!ok) throw InvalidArgument("resume: the state does not belong to a run with these options and bounds");
    }
}

// Individuals [survivors, P) replaced by descendants of the survivors (ranked best first): each
// from its own stream (seed, generation, index), a one-point crossover of two distinct survivors
// with probability `crossover`, else a copy of one, then mutated.
void breed(std::vector<Individual>& pop, std::size_t survivors, int generation, const BoxBounds& bounds,
           const GaOptions& options) {
    const std::size_t n = bounds.dimension();
    for (std::size_t i = survivors; i < pop.size(); ++i) {
        Rng rng(options.seed, static_cast<std::uint64_t>(generation), i);
        const std::size_t a = rng.below(survivors);
        std::vector<double> child;
        if (rng.uniform() < options.crossover && survivors > 1 && n > 1) {
            std::size_t b = rng.below(survivors - 1);
            if (b >= a) ++b;  // two distinct parents
            const std::size_t cut = 1 + rng.below(n - 1);
            child = one_point_crossover(pop[a].genes, pop[b].genes, cut);
        } else {
            child = pop[a].genes;
        }
        mutate(child, bounds, options.mutation, options.mutation_range, rng);
        pop[i].genes = std::move(child);
    }
}

}  // namespace

GaResult run_ga(const Objective& objective, const BoxBounds& bounds, const std::vector<double>& initial,
                const GaOptions& options, const GaCallback& callback, const GaCheckpoint& checkpoint,
                const GaState* resume) {
    check_run(bounds, initial, options, resume);
    const std::size_t n = bounds.dimension();
    const auto pop_size = static_cast<std::size_t>(options.population);
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    const double earlier = resume ? resume->seconds : 0.0;
    auto elapsed = [&] { return earlier + std::chrono::duration<double>(clock::now() - start).count(); };

    std::vector<Individual> pop(pop_size);
    GaResult result;
    std::size_t evaluations = 0;
    int generation = 0;
    auto save = [&] {
        if (!checkpoint) return;
        GaState st;
        st.generation = generation;
        st.evaluations = evaluations;
        for (const auto& ind : pop) {
            st.genes.push_back(ind.genes);
            st.errors.push_back(ind.error);
        }
        st.history = result.history;
        st.seconds = elapsed();
        checkpoint(st);
    };
    auto record = [&](int gen) {
        result.history.push_back(summarise(pop, gen, evaluations, elapsed()));
        const bool go = callback ? callback(result.history.back()) : true;
        save();
        return go;
    };
    result.stop_reason = "generations";
    bool go_on = true;
    if (resume) {
        for (std::size_t i = 0; i < pop_size; ++i) pop[i] = {resume->genes[i], resume->errors[i]};
        evaluations = resume->evaluations;
        generation = resume->generation;
        result.history = resume->history;
    } else {
        for (std::size_t i = 0; i < pop_size; ++i) {
            if (!initial.empty()) {
                pop[i].genes = initial;
                for (std::size_t j = 0; j < n; ++j)
                    pop[i].genes[j] = std::clamp(initial[j], bounds.lower[j], bounds.upper[j]);
            } else {
                Rng rng(options.seed, 0, i, 0x1417);
                pop[i].genes.resize(n);
                for (std::size_t j = 0; j < n; ++j) pop[i].genes[j] = rng.uniform(bounds.lower[j], bounds.upper[j]);
            }
        }
        // A shared initial chromosome is evaluated once: identical individuals have identical errors.
        if (!initial.empty()) {
            const double e = objective(pop[0].genes);
            for (auto& ind : pop) ind.error = std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
            evaluations = 1;
        } else {
            evaluate(objective, pop, 0);
            evaluations = pop_size;
        }
        rank(pop);
        go_on = record(0);
        if (!go_on) result.stop_reason = "interrupted";
    }

    // Replaced per generation: round(replacement * P), at most P - 1 so the best survives.
    const std::size_t replaced = std::min<std::size_t>(
        pop_size - 1, static_cast<std::size_t>(std::llround(options.replacement * static_cast<double>(pop_size))));
    const std::size_t survivors = pop_size - replaced;

    while (go_on && generation < options.generations) {
        if (options.target_error > 0 && pop.front().error <= options.target_error) {
            result.stop_reason = "target_error";
            break;
        }
        if (options.time_limit_s > 0 && elapsed() >= options.time_limit_s) {
            result.stop_reason = "time_limit";
            break;
        }
        if (options.max_evaluations > 0 && evaluations + replaced > options.max_evaluations) {
            result.stop_reason = "evaluations";
            break;
        }
        ++generation;
        breed(pop, survivors, generation, bounds, options);
        evaluate(objective, pop, survivors);
        evaluations += replaced;
        rank(pop);
        go_on = record(generation);
        if (!go_on) result.stop_reason = "interrupted";
    }
    if (go_on && generation == options.generations && options.target_error > 0 &&
        pop.front().error <= options.target_error)
        result.stop_reason = "target_error";

    result.best = pop.front().genes;
    result.best_error = pop.front().error;
    result.evaluations = evaluations;
    result.generations = generation;
    result.seconds = elapsed();
    return result;
}

}  // namespace matfit::optim
