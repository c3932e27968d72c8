#include "matfit/optim/scalar.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "matfit/optim/objective.h"

namespace matfit::optim {

ScalarResult minimize_scalar(const std::function<double(double)>& f, double lo, double hi, bool log_spacing,
                             std::size_t grid, std::size_t max_evaluations, double x_tolerance) {
    if (!(lo < hi) || (log_spacing && !(lo > 0))) throw InvalidArgument("minimize_scalar: bad interval");
    if (grid < 3 || max_evaluations < grid) throw InvalidArgument("minimize_scalar: grid >= 3 and budget >= grid");
    // The search runs in u = x or u = ln x.
    const double u_lo = log_spacing ? std::log(lo) : lo, u_hi = log_spacing ? std::log(hi) : hi;
    auto x_of = [&](double u) { return log_spacing ? std::exp(u) : u; };
    ScalarResult r;
    auto eval = [&](double u) {
        ++r.evaluations;
        const double v = f(x_of(u));
        return std::isnan(v) ? INFINITY : v;
    };
    std::vector<double> us(grid), vs(grid);
    std::size_t best = 0;
    for (std::size_t i = 0; i < grid; ++i) {
        us[i] = u_lo + (u_hi - u_lo) * static_cast<double>(i) / static_cast<double>(grid - 1);
        vs[i] = eval(us[i]);
        if (vs[i] < vs[best]) best = i;
    }
    double a = us[best > 0 ? best - 1 : 0], b = us[best + 1 < grid ? best + 1 : grid - 1];
    double best_u = us[best], best_v = vs[best];
    constexpr double kInvPhi = 0.6180339887498949;
    double c = b - kInvPhi * (b - a), d = a + kInvPhi * (b - a);
    double fc = eval(c), fd = eval(d);
    while (r.evaluations < max_evaluations && (b - a) > x_tolerance * (u_hi - u_lo)) {
        if (fc < fd) {
            b = d, d = c, fd = fc;
            c = b - kInvPhi * (b - a);
            fc = eval(c);
        } else {
            a = c, c = d, fc = fd;
            d = a + kInvPhi * (b - a);
            fd = eval(d);
        }
    }
    for (const auto& [u, v] : {std::pair{c, fc}, std::pair{d, fd}})
        if (v < best_v) best_u = u, best_v = v;
    r.x = x_of(best_u);
    r.value = best_v;
    return r;
}

}  // namespace matfit::optim
