#include "matfit/core/huge_pages.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>

namespace matfit {
namespace {

std::uintptr_t address(const void* p) { return reinterpret_cast<std::uintptr_t>(p); }

}  // namespace

// From kHugePage bytes up, an array starts on a 2 MiB boundary (a huge page can back it); below,
// it comes from operator new as usual.
TEST(HugePages, LargeArraysAreAlignedToAHugePage) {
    LargeVector<float> big(kHugePage / sizeof(float) + 1);
    EXPECT_EQ(address(big.data()) % kHugePage, 0u);
    LargeVector<double> exact(kHugePage / sizeof(double));
    EXPECT_EQ(address(exact.data()) % kHugePage, 0u);
    LargeVector<float> small(100);
    EXPECT_EQ(address(small.data()) % alignof(float), 0u);
    EXPECT_EQ(small.size(), 100u);
}

// A LargeVector value-initialises as std::vector does, through growth and copies.
TEST(HugePages, LargeVectorKeepsTheVectorsSemantics) {
    LargeVector<int> v(3 * kHugePage / sizeof(int));
    for (int x : v) ASSERT_EQ(x, 0);
    std::iota(v.begin(), v.end(), 0);
    v.resize(v.size() + 1000);  // grows past the capacity: moves, then zeros the new elements
    for (std::size_t i = 0; i < v.size(); ++i) ASSERT_EQ(v[i], i < 3 * kHugePage / sizeof(int) ? int(i) : 0);
    const LargeVector<int> copy = v;
    EXPECT_EQ(copy, v);
    v.assign(10, 7);
    EXPECT_EQ(v, LargeVector<int>(10, 7));
}

// A LargeBuffer keeps every element written, across growth; what a resize adds is the caller's
// to write (its values are not asserted), and values given explicitly are constructed as given.
TEST(HugePages, LargeBufferKeepsWhatWasWritten) {
    LargeBuffer<float> b;
    b.reserve(kHugePage);
    const float* before = b.data();
    b.resize(kHugePage / 2);
    EXPECT_EQ(b.data(), before);  // within the capacity: not moved
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = float(i);
    b.resize(2 * kHugePage);  // past the capacity: moved, the written part kept
    for (std::size_t i = 0; i < kHugePage / 2; ++i) ASSERT_EQ(b[i], float(i));
    LargeBuffer<float> filled(5, 2.5f);
    for (float x : filled) EXPECT_EQ(x, 2.5f);
}

}  // namespace matfit
