#include "matfit/optim/objective.h"

#include <stdexcept>

#include "matfit/core/parallel.h"

namespace matfit::optim {

void Objective::evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const {
    if (out.size() != xs.size()) throw InvalidArgument("Objective::evaluate: output size differs from the batch");
    parallel_for(xs.size(), [&](std::size_t i) { out[i] = (*this)(xs[i]); });
}

}  // namespace matfit::optim
