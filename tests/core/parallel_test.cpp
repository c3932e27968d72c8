#include "matfit/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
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
