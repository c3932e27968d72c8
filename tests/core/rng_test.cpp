#include <gtest/gtest.h>

#include "matfit/core/rng.h"

namespace matfit {

TEST(Rng, StreamsArePureFunctionsOfTheirKey) {
    Rng a(42, 3, 7), b(42, 3, 7), c(42, 3, 8), d(43, 3, 7);
    for (int i = 0; i < 100; ++i) {
        const auto x = a.next_u64();
        EXPECT_EQ(x, b.next_u64());
        EXPECT_NE(x, c.next_u64());
        EXPECT_NE(x, d.next_u64());
    }
}

TEST(Rng, UniformIsInRangeWithTheRightMean) {
    Rng r(1);
    double sum = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        const double u = r.uniform();
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        sum += u;
    }
    EXPECT_NEAR(sum / n, 0.5, 0.005);
}

TEST(Rng, BelowCoversEveryValue) {
    Rng r(5);
    int counts[7] = {};
    for (int i = 0; i < 70000; ++i) {
        const auto v = r.below(7);
        ASSERT_LT(v, 7u);
        ++counts[v];
    }
    for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

}  // namespace matfit
