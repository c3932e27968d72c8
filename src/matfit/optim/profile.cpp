#include "matfit/optim/profile.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "matfit/core/parallel.h"
#include "matfit/optim/local.h"

namespace matfit::optim {
namespace {

// The objective with coordinate j held at a value: what a profile point refits.
class HeldCoordinate final : public Objective {
public:
    HeldCoordinate(const Objective& inner, std::size_t j, double value, std::size_t n)
        : m_inner(inner), m_j(j), m_value(value), m_n(n) {}
    double operator()(std::span<const double> y) const override {
        const std::vector<double> x = full(y);
        return m_inner(x);
    }
    std::vector<double> full(std::span<const double> y) const {
        std::vector<double> x(m_n);
        for (std::size_t i = 0, k = 0; i < m_n; ++i) x[i] = i == m_j ? m_value : y[k++];
        return x;
    }

private:
    const Objective& m_inner;
    std::size_t m_j;
    double m_value;
    std::size_t m_n;
};

struct Point {
    double c = 0, value = 0;
    std::vector<double> x;  // the full point (others refitted)
};

// The profile at x_j = c, the others refitted from `from` (a full point).
Point profile_point(const Objective& f, const BoxBounds& bounds, std::size_t j, double c,
                    const std::vector<double>& from, const ProfileOptions& o, std::size_t& evaluations) {
    const std::size_t n = bounds.dimension();
    const HeldCoordinate held(f, j, c, n);
    Point p{c, 0, {}};
    if (n == 1) {
        p.x = {c};
        p.value = f(p.x);
        ++evaluations;
        return p;
    }
    BoxBounds sub;
    std::vector<double> start;
    for (std::size_t i = 0; i < n; ++i) {
        if (i == j) continue;
        sub.lower.push_back(bounds.lower[i]);
        sub.upper.push_back(bounds.upper[i]);
        sub.log_scale.push_back(bounds.is_log(i));
        start.push_back(from[i]);
    }
    LocalOptions lo;
    lo.max_evaluations = o.refit_evaluations;
    lo.initial_step = 0.01;  // the previous point is close (smaller first steps stall BOBYQA early)
    const LocalResult r = refine_local(held, sub, start, lo);
    evaluations += r.evaluations;
    p.value = r.best_error;
    p.x = held.full(r.best);
    return p;
}

struct Side {
    std::optional<double> crossing;
    std::size_t evaluations = 0;
    Point lowest;
};

// One side (dir = +1 or -1) of coordinate j's profile: steps out (doubling) until the profile
// rises past the level or the box ends, then bisects the bracket; the crossing is interpolated
// linearly between the bracket's ends.
Side profile_side(const Objective& f, const BoxBounds& bounds, const std::vector<double>& best, double best_error,
                  std::size_t j, int dir, double step, const ProfileOptions& o) {
    const double level =
        best_error + o.threshold + (j < o.extra_thresholds.size() ? std::max(0.0, o.extra_thresholds[j]) : 0.0);
    const double edge = dir > 0 ? bounds.upper[j] : bounds.lower[j];
    Side side;
    Point inside{best[j], best_error, best};
    side.lowest = inside;
    auto note = [&](const Point& p) {
        if (p.value < side.lowest.value) side.lowest = p;
    };
    std::optional<Point> outside;
    for (int k = 0; k <= o.max_expansions && inside.c != edge; ++k) {
        double c = best[j] + dir * step * std::ldexp(1.0, k);
        if (dir * (c - edge) > 0 || k == o.max_expansions) c = edge;
        const Point p = profile_point(f, bounds, j, c, inside.x, o, side.evaluations);
        note(p);
        if (p.value > level) {
            outside = p;
            break;
        }
        inside = p;
    }
    if (!outside) return side;  // below the level up to the box: unbounded on this side
    for (int b = 0; b < o.bisections; ++b) {
        const Point p = profile_point(f, bounds, j, 0.5 * (inside.c + outside->c), inside.x, o, side.evaluations);
        note(p);
        if (p.value > level)
            outside = p;
        else
            inside = p;
    }
    const double t = std::clamp((level - inside.value) / std::max(outside->value - inside.value, 1e-300), 0.0, 1.0);
    side.crossing = inside.c + t * (outside->c - inside.c);
    return side;
}

}  // namespace

std::vector<ProfileInterval> profile_intervals(const Objective& objective, const BoxBounds& bounds,
                                               const std::vector<double>& best, double best_error,
                                               const ProfileOptions& o) {
    const std::size_t n = bounds.dimension();
    if (best.size() != n || bounds.upper.size() != n)
        throw InvalidArgument("profile_intervals: the optimum and the bounds must have the same size");
    if (!(o.threshold > 0) || !std::isfinite(o.threshold))
        throw InvalidArgument("profile_intervals: threshold must be > 0, found " + std::to_string(o.threshold));
    std::vector<Side> sides(2 * n);
    // The 2n sides are independent; each is sequential (its refits start from its previous point).
    parallel_for(2 * n, [&](std::size_t task) {
        const std::size_t j = task / 2;
        const int dir = task % 2 == 0 ? -1 : 1;
        const double width = bounds.upper[j] - bounds.lower[j];
        double step = j < o.first_steps.size() && o.first_steps[j] > 0 ? o.first_steps[j] : 0.05 * width;
        step = std::clamp(step, 1e-6 * width, width);
        if (width <= 0) return;
        sides[task] = profile_side(objective, bounds, best, best_error, j, dir, step, o);
    });
    std::vector<ProfileInterval> out(n);
    for (std::size_t j = 0; j < n; ++j) {
        const Side &lo = sides[2 * j], &hi = sides[2 * j + 1];
        out[j].low = lo.crossing;
        out[j].high = hi.crossing;
        out[j].evaluations = lo.evaluations + hi.evaluations;
        const Point& lowest = lo.lowest.value <= hi.lowest.value ? lo.lowest : hi.lowest;
        out[j].lowest = lowest.x.empty() ? best_error : lowest.value;
        out[j].lowest_x = lowest.x.empty() ? best : lowest.x;
    }
    return out;
}

}  // namespace matfit::optim
