#include "matfit/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <vector>

#if defined(__SSE2__)
#include <tbb/parallel_for.h>
#include <xmmintrin.h>
#endif

namespace matfit {
namespace {

TEST(Parallel, EveryIndexOnceAndExceptionsReachTheCaller) {
    std::vector<std::atomic<int>> seen(1000);
    parallel_for(seen.size(), [&](std::size_t i) { ++seen[i]; }, 7);
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
    EXPECT_THROW(parallel_for(10, [](std::size_t i) { if (i == 3) throw std::runtime_error("three"); }),
                 std::runtime_error);
}

// Every body at once, on a thread of its own: eight bodies that each wait for all eight to have
// started (which a pool of fewer workers would never see) all get through; the first exception by
// index reaches the caller after every body has ended; none and one body work.
TEST(Parallel, RunConcurrentlyRunsEveryBodyAtOnce) {
    constexpr std::size_t n = 8;
    std::mutex m;
    std::condition_variable cv;
    std::size_t arrived = 0;
    std::vector<int> passed(n, 0);
    run_concurrently(n, [&](std::size_t i) {
        std::unique_lock lock(m);
        ++arrived;
        cv.notify_all();
        passed[i] = cv.wait_for(lock, std::chrono::seconds(20), [&] { return arrived == n; }) ? 1 : -1;
    });
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(passed[i], 1) << "body " << i << " did not see the others";
    std::atomic<int> ended{0};
    try {
        run_concurrently(5, [&](std::size_t i) {
            ++ended;
            if (i == 4) throw std::runtime_error("four");
            if (i == 2) throw std::logic_error("two");
        });
        ADD_FAILURE() << "no exception";
    } catch (const std::logic_error& e) {
        EXPECT_STREQ(e.what(), "two");
    }
    EXPECT_EQ(ended.load(), 5);
    run_concurrently(0, [](std::size_t) { ADD_FAILURE(); });
    int once = 0;
    run_concurrently(1, [&](std::size_t i) { once += static_cast<int>(i) + 1; });
    EXPECT_EQ(once, 1);
}

#if defined(__SSE2__)
// What Embree's BVH builds do: TBB tasks that leave flush-to-zero and denormals-are-zero set on
// the workers. parallel_for's bodies still see the caller's controls (here IEEE denormals), so
// 2^-130 survives a multiply by 1 on every thread, and the workers get theirs back afterwards.
TEST(Parallel, BodiesRunUnderTheCallersFloatingPointControls) {
    constexpr unsigned kFtzDaz = 0x8040;
    const unsigned caller = _mm_getcsr();
    ASSERT_EQ(caller & kFtzDaz, 0u) << "the test expects a caller with IEEE denormals";
    std::atomic<int> marked{0};
    tbb::parallel_for(0, 256, [&](int) {
        if ((_mm_getcsr() & kFtzDaz) == 0) ++marked;
        _mm_setcsr(_mm_getcsr() | kFtzDaz);  // left set, as Embree leaves it
        volatile double spin = 0;
        for (int k = 0; k < 20000; ++k) spin = spin + k;
    });
    _mm_setcsr(caller);  // the calling thread may have run some of those tasks
    ASSERT_GT(marked.load(), 0);
    std::vector<float> out(512);
    std::vector<unsigned> controls(out.size());
    volatile float one = 1.0f, tiny = 0x1p-130f;  // a denormal float
    parallel_for(out.size(), [&](std::size_t i) {
        out[i] = tiny * one;
        controls[i] = _mm_getcsr() & kFtzDaz;
        volatile double spin = 0;
        for (int k = 0; k < 2000; ++k) spin = spin + k;
    });
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_EQ(controls[i], 0u) << "index " << i;
        EXPECT_EQ(out[i], 0x1p-130f) << "index " << i;
    }
    EXPECT_EQ(_mm_getcsr() & kFtzDaz, 0u);
}
#endif

}  // namespace
}  // namespace matfit
