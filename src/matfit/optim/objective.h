// What an optimiser sees (pagmo's problem, reduced): a function of a bounded parameter vector.
// Nothing here knows about images or rendering.
#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace matfit::optim {

// Thrown by every method for options, bounds or a resumed state it cannot use, with a message
// naming the option and the value it needs ("evolution: max_evaluations must allow two
// generations of 13"). Callers turn it into their own input error (fitting/fit.cpp: exit 2).
class InvalidArgument : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

struct BoxBounds {
    std::vector<double> lower, upper;
    // Optional, per gene: true where the gene is the natural logarithm of a positive quantity that
    // spans decades. Such a gene has no natural zero, so a relative step means nothing for it;
    // methods that step relative to a gene's value step by an absolute amount there instead.
    std::vector<bool> log_scale;
    bool is_log(std::size_t j) const { return j < log_scale.size() && log_scale[j]; }
    std::size_t dimension() const { return lower.size(); }
};

class Objective {
public:
    virtual ~Objective() = default;
    // Error to minimise; must be safe to call concurrently from several threads.
    virtual double operator()(std::span<const double> x) const = 0;
    // Errors of a batch of candidates (a generation): out[i] = (*this)(xs[i]). Every method
    // evaluates its generations through this; the default runs the candidates concurrently, one
    // per worker. Results do not depend on the thread count.
    virtual void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const;
};

// Thrown by an evaluation after a stop was asked for (StoppableObjective); the methods let it pass
// (NLopt's callback included), so the caller can keep the best point seen so far.
struct Interrupted : std::exception {
    const char* what() const noexcept override { return "interrupted"; }
};

// `inner`, refusing to start an evaluation once `stop` is set (Interrupted): for methods that
// have no gentler way to end early (pagmo's, NLopt's). `stop` may be set from a signal handler.
class StoppableObjective final : public Objective {
public:
    StoppableObjective(const Objective& inner, const std::atomic<bool>& stop) : m_inner(inner), m_stop(stop) {}
    double operator()(std::span<const double> x) const override {
        if (m_stop.load()) throw Interrupted();
        return m_inner(x);
    }
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override {
        if (m_stop.load()) throw Interrupted();
        m_inner.evaluate(xs, out);
    }

private:
    const Objective& m_inner;
    const std::atomic<bool>& m_stop;
};

}  // namespace matfit::optim
