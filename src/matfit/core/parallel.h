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
