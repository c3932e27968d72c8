// The one parallel-loop primitive (STYLE.md habit 10), on oneTBB.
// Workers write disjoint outputs; anything order-dependent is reduced by the caller in index order.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>

namespace matfit {

// Calls body(i) for i in [0, n), in parallel. Exceptions thrown by body propagate to the caller.
// Every call of body runs under the caller's floating-point controls (on x86, flush-to-zero and
// denormals-are-zero as the caller has them), whatever another library left on the workers.
void parallel_for(std::size_t n, const std::function<void(std::size_t)>& body, std::size_t grain = 1);

// Calls body(i) for i in [0, n), each on a thread of its own, all at once; returns when every one
// has ended. For tasks that wait on one another (sequential methods whose evaluations are gathered
// into one batch: optim/profile.cpp), which parallel_for's worker_threads() could not all hold at
// once; their heavy work goes through parallel_for. The same contract as parallel_for: the caller's
// floating-point controls, and the first exception (by index) rethrown once all have ended.
void run_concurrently(std::size_t n, const std::function<void(std::size_t)>& body);

// Caps the worker threads for its lifetime (0 = all cores). Results never depend on the cap.
class ThreadLimit {
public:
    explicit ThreadLimit(int threads);
    ~ThreadLimit();
    ThreadLimit(const ThreadLimit&) = delete;
    ThreadLimit& operator=(const ThreadLimit&) = delete;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

int hardware_threads();
// The workers parallel_for may use now: hardware_threads() under the innermost ThreadLimit.
int worker_threads();

}  // namespace matfit
