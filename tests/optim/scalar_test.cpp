#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "matfit/optim/scalar.h"

namespace matfit::optim {

// A known minimum (x = 3 for (ln x - ln 3)^2 + 1, and one at an end of the interval), within the
// tolerance and the budget.
TEST(MinimizeScalar, FindsKnownMinimaWithinTheBudget) {
    const ScalarResult a =
        minimize_scalar([](double x) { return std::pow(std::log(x / 3), 2) + 1; }, 0.5, 60, true, 16, 60);
    EXPECT_NEAR(a.x, 3.0, 1e-4);
    EXPECT_NEAR(a.value, 1.0, 1e-9);
    EXPECT_LE(a.evaluations, 60u);
    const ScalarResult b = minimize_scalar([](double x) { return x; }, 2, 5, false, 5, 40);
    EXPECT_NEAR(b.x, 2.0, 1e-3);
    EXPECT_THROW(minimize_scalar([](double x) { return x; }, 0, 1, true, 5, 40), std::invalid_argument);
    EXPECT_THROW(minimize_scalar([](double x) { return x; }, 0, 1, false, 2, 40), std::invalid_argument);
}

}  // namespace matfit::optim
