#include <gtest/gtest.h>

#include <cmath>

#include "matfit/core/parallel.h"
#include "matfit/optim/trace.h"

namespace matfit::optim {
namespace {

struct Square final : Objective {
    double operator()(std::span<const double> x) const override { return x[0] * x[0]; }
};

}  // namespace

// Batches are numbered in batch order after the evaluations before them, at any thread count, and
// only improvements on every earlier evaluation are kept.
TEST(TracedObjective, NumbersBatchesInOrderAndKeepsImprovements) {
    for (int threads : {1, 2}) {
        const ThreadLimit limit(threads);
        const Square f;
        const TracedObjective t(f);
        EXPECT_EQ(t(std::vector<double>{3.0}), 9.0);                                // evaluation 1
        const std::vector<std::vector<double>> batch{{4.0}, {2.0}, {-1.0}, {5.0}};  // evaluations 2..5
        std::vector<double> out(batch.size());
        t.evaluate(batch, out);
        EXPECT_EQ(out[2], 1.0);
        EXPECT_EQ(t(std::vector<double>{0.5}), 0.25);  // evaluation 6
        EXPECT_EQ(t.evaluations(), 6u);
        const auto imp = t.improvements();
        ASSERT_EQ(imp.size(), 4u) << threads;
        const std::size_t want_index[4] = {1, 3, 4, 6};
        const double want_error[4] = {9, 4, 1, 0.25};
        for (int i = 0; i < 4; ++i) {
            EXPECT_EQ(imp[i].evaluation, want_index[i]);
            EXPECT_EQ(imp[i].error, want_error[i]);
        }
        EXPECT_EQ(imp[2].x[0], -1.0);
    }
}

}  // namespace matfit::optim
