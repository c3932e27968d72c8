#include "matfit/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace matfit {

namespace {

// The caller's floating-point controls (x86's MXCSR: flush-to-zero, denormals-are-zero, rounding,
// exception masks) on the worker for the length of a chunk, then the worker's own again. Embree's
// BVH builds run as TBB tasks and leave FTZ and DAZ set on the workers they ran on, while the
// calling thread keeps IEEE denormals: a block shaded on a worker then differed from the same block
// on the caller wherever a value fell below 2^-126 (a deep medium's single scattering did), so a
// result depended on where it ran (the serial and parallel paths of one fit: 2e-5 of an error).
class CallerFpControls {
public:
#if defined(__SSE2__)
    CallerFpControls() : m_control(_mm_getcsr() & ~kStatusFlags) {}
    // Within a chunk on any thread.
    class Scope {
    public:
        explicit Scope(const CallerFpControls& c) : m_saved(_mm_getcsr()) {
            if ((m_saved & ~kStatusFlags) != c.m_control) _mm_setcsr(c.m_control | (m_saved & kStatusFlags));
        }
        ~Scope() { _mm_setcsr(m_saved); }
        Scope(const Scope&) = delete;
        Scope& operator=(const Scope&) = delete;

    private:
        unsigned m_saved;
    };

private:
    static constexpr unsigned kStatusFlags = 0x3f;  // the sticky exception flags, not controls
    unsigned m_control;
#else
    class Scope {  // other architectures: the workers' controls as they are
    public:
        explicit Scope(const CallerFpControls&) {}
    };
#endif
};

}  // namespace

void parallel_for(std::size_t n, const std::function<void(std::size_t)>& body, std::size_t grain) {
    if (n == 0) return;
    const CallerFpControls fp;
#ifdef MATFIT_STD_THREADS
    // ThreadSanitizer builds: plain threads, whose creation and joining TSan sees. Debian's oneTBB
    // is not instrumented, so TSan cannot see the ordering its scheduler provides and would report
    // races that are not there; this backend keeps what the check is about (the workers' accesses
    // to shared data) and the same disjoint-output contract.
    const std::size_t g = grain ? grain : 1, chunks = (n + g - 1) / g;
    const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(worker_threads()), chunks);
    std::atomic<std::size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto work = [&] {
        const CallerFpControls::Scope scope(fp);
        for (std::size_t c; (c = next.fetch_add(1)) < chunks;) {
            try {
                for (std::size_t i = c * g; i < std::min(n, (c + 1) * g); ++i) body(i);
            } catch (...) {
                const std::lock_guard lock(error_mutex);
                if (!error) error = std::current_exception();
            }
        }
    };
    std::vector<std::thread> threads;
    for (std::size_t t = 1; t < workers; ++t) threads.emplace_back(work);
    work();
    for (auto& t : threads) t.join();
    if (error) std::rethrow_exception(error);
    return;
#endif
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain ? grain : 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          const CallerFpControls::Scope scope(fp);
                          for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
                      });
}

void run_concurrently(std::size_t n, const std::function<void(std::size_t)>& body) {
    if (n == 0) return;
    const CallerFpControls fp;
    std::vector<std::exception_ptr> errors(n);
    // Every thread waits until all exist (the bodies may wait on one another), or returns without
    // running its body when one could not be started.
    std::mutex gate_mutex;
    std::condition_variable gate;
    enum class Gate { closed, go, abort } state = Gate::closed;
    auto task = [&](std::size_t i) {
        {
            std::unique_lock lock(gate_mutex);
            gate.wait(lock, [&] { return state != Gate::closed; });
            if (state == Gate::abort) return;
        }
        const CallerFpControls::Scope scope(fp);
        try {
            body(i);
        } catch (...) {
            errors[i] = std::current_exception();
        }
    };
    auto open = [&](Gate s) {
        const std::lock_guard lock(gate_mutex);
        state = s;
        gate.notify_all();
    };
    std::vector<std::thread> threads;
    threads.reserve(n - 1);
    try {
        for (std::size_t i = 1; i < n; ++i) threads.emplace_back(task, i);
    } catch (...) {
        open(Gate::abort);
        for (auto& t : threads) t.join();
        throw;
    }
    open(Gate::go);
    task(0);
    for (auto& t : threads) t.join();
    for (const auto& e : errors)
        if (e) std::rethrow_exception(e);
}

struct ThreadLimit::Impl {
    std::unique_ptr<tbb::global_control> control;
};

ThreadLimit::ThreadLimit(int threads) : m_impl(std::make_unique<Impl>()) {
    if (threads > 0)
        m_impl->control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                                static_cast<std::size_t>(threads));
}

ThreadLimit::~ThreadLimit() = default;

int hardware_threads() { return tbb::info::default_concurrency(); }

int worker_threads() {
    return static_cast<int>(
        std::min<std::size_t>(static_cast<std::size_t>(hardware_threads()),
                              tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
}

}  // namespace matfit
