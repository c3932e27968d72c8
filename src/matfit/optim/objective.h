// What an optimiser sees (pagmo's problem, reduced): a function of a bounded parameter vector.
// Nothing here knows about images or rendering.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace matfit::optim {

struct BoxBounds {
    std::vector<double> lower, upper;
    std::size_t dimension() const { return lower.size(); }
};

class Objective {
public:
    virtual ~Objective() = default;
    // Error to minimise; must be safe to call concurrently from several threads.
    virtual double operator()(std::span<const double> x) const = 0;
};

}  // namespace matfit::optim
