// Records every evaluation an optimiser makes through it (index, time, error, point), for
// convergence curves: how many evaluations and seconds a method needed to get somewhere. The
// index of a batch's candidates is their position in the batch after the evaluations before it,
// so the trace is the same whatever the thread count.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <vector>

#include "matfit/optim/objective.h"

namespace matfit::optim {

class TracedObjective final : public Objective {
public:
    struct Entry {
        std::size_t evaluation = 0;  // 1-based
        double seconds = 0;          // since construction
        double error = 0;
        std::vector<double> x;
    };

    explicit TracedObjective(const Objective& inner);
    double operator()(std::span<const double> x) const override;
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override;

    // The evaluations that improved on every earlier one, in evaluation order.
    std::vector<Entry> improvements() const;
    // The best evaluation so far (the earliest of equal errors), or nullopt before any.
    std::optional<Entry> best() const;
    std::size_t evaluations() const { return m_next.load(); }
    double seconds() const;  // since construction, or since the restored run's start
    // Continues a trace a checkpoint saved: its improvements, its evaluation count and its time.
    void restore(std::vector<Entry> improvements, std::size_t evaluations, double seconds);

private:
    void record(std::size_t index, double error, std::span<const double> x) const;

    const Objective& m_inner;
    std::chrono::steady_clock::time_point m_t0;
    mutable std::atomic<std::size_t> m_next{0};
    mutable std::mutex m_mutex;
    mutable std::vector<Entry> m_entries;
};

}  // namespace matfit::optim
