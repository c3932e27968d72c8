#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "matfit/core/fast_math.h"

namespace matfit {

// fast_expf against the double-precision std::exp on a dense grid over its whole stated range:
// the relative error bound in its comment, and exact flushing below the range.
TEST(FastMath, ExpfStaysWithinItsStatedRelativeError) {
    double worst = 0;
    for (int i = 0; i <= 2'000'000; ++i) {
        const float x = -87.0f + 175.0f * static_cast<float>(i) / 2'000'000.0f;
        const double want = std::exp(static_cast<double>(x));
        worst = std::max(worst, std::abs(fast_expf(x) - want) / want);
    }
    EXPECT_LT(worst, 3e-7);
    EXPECT_EQ(fast_expf(0.0f), 1.0f);
    EXPECT_EQ(fast_expf(-87.5f), 0.0f);
    EXPECT_EQ(fast_expf(-1e30f), 0.0f);
    EXPECT_NEAR(fast_expf(1000.0f) / std::exp(88.0), 1.0, 3e-7);
}

// fast_logf against the double-precision std::log: over every binade of the normal floats (a
// dense grid in each) the absolute error stays below its stated 1e-7 max(1, |ln x|), including
// around x = 1 where ln x -> 0 and the split at sqrt(2).
TEST(FastMath, LogfStaysWithinItsStatedError) {
    double worst = 0;
    for (int e = -126; e <= 127; ++e)
        for (int i = 0; i < 20'000; ++i) {
            const float x = std::ldexp(1.0f + static_cast<float>(i) / 20'000.0f, e);
            const double want = std::log(static_cast<double>(x));
            worst = std::max(worst, std::abs(fast_logf(x) - want) / std::max(1.0, std::abs(want)));
        }
    for (float x :
         {1.0f, std::nextafter(1.0f, 2.0f), std::nextafter(1.0f, 0.0f), 1.41421356f, 1.41421365f, 0.70710677f})
        worst = std::max(worst, std::abs(fast_logf(x) - std::log(static_cast<double>(x))));
    EXPECT_LT(worst, 1e-7);
    EXPECT_EQ(fast_logf(1.0f), 0.0f);
}

// fast_inv_pow_1_5 and fast_reciprocal against double precision over every binade of their stated
// ranges (a dense grid in each, both signs for the reciprocal): the relative error bounds in their
// comments. The bounds are the ones that apply: three Newton steps, not two, are needed for them.
TEST(FastMath, InversePowerAndReciprocalStayWithinTheirStatedErrors) {
    double worst_pow = 0, worst_rcp = 0;
    for (int e = -126; e <= 125; ++e)
        for (int i = 0; i < 20'000; ++i) {
            const float x = std::ldexp(1.0f + static_cast<float>(i) / 20'000.0f, e);
            const double xd = x;
            if (e >= -84 && e < 84) {
                const double want = std::pow(xd, -1.5);
                worst_pow = std::max(worst_pow, std::abs(fast_inv_pow_1_5(x) - want) / want);
            }
            for (const float v : {x, -x})
                worst_rcp = std::max(worst_rcp, std::abs(fast_reciprocal(v) - 1.0 / v) * std::abs(v));
        }
    std::printf("fast_inv_pow_1_5: relative error %.3e; fast_reciprocal: %.3e\n", worst_pow, worst_rcp);
    EXPECT_LT(worst_pow, 5e-7);
    EXPECT_GT(worst_pow, 1e-8);
    EXPECT_LT(worst_rcp, 3e-7);
    EXPECT_LT(fast_reciprocal(-2.0f), 0.0f);  // the sign put back
}

}  // namespace matfit
