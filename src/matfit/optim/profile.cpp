#include "matfit/optim/profile.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <string>

#include "matfit/core/parallel.h"
#include "matfit/optim/local.h"

namespace matfit::optim {
namespace {

// The sides' evaluations gathered into batches (Objective::evaluate): each side is a sequence of
// local refits, one evaluation at a time, but the sides run concurrently, so a batch can hold one
// evaluation of every side still running; an objective that shades a batch more cheaply per
// candidate than one at a time (fit/objective.cpp: each pixel block's tables read once for all
// of them) then serves the profiles at its generation speed. A batch forms once every running
// side has asked (the k-th evaluation of every side that makes k goes into the k-th batch), in
// side order; evaluate() gives each candidate what operator() would (its contract), so the
// profiles do not depend on the batching or the thread count.
class Batches {
public:
    Batches(const Objective& inner, std::size_t sides) : m_inner(inner), m_running(sides) {}

    double evaluate(std::size_t side, std::span<const double> x) {
        std::unique_lock lock(m_mutex);
        if (m_error) std::rethrow_exception(m_error);  // a batch failed (an interruption): end every side
        Request request{side, std::vector<double>(x.begin(), x.end())};
        m_waiting.push_back(&request);
        if (m_waiting.size() == m_running)
            run(lock);
        else
            m_ready.wait(lock, [&] { return request.done; });
        if (request.error) std::rethrow_exception(request.error);
        return request.value;
    }
    // A side has ended (also by an exception): the others' batch need not wait for it.
    void finished() {
        std::unique_lock lock(m_mutex);
        --m_running;
        if (m_running > 0 && m_waiting.size() == m_running) run(lock);
    }

private:
    struct Request {
        std::size_t side;
        std::vector<double> x;
        double value = 0;
        bool done = false;
        std::exception_ptr error;
    };
    // Evaluates the waiting requests (the lock held on entry and exit, released meanwhile: every
    // running side is waiting, so none asks again until this batch is done).
    void run(std::unique_lock<std::mutex>& lock) {
        std::vector<Request*> batch;
        batch.swap(m_waiting);
        std::sort(batch.begin(), batch.end(), [](const Request* a, const Request* b) { return a->side < b->side; });
        lock.unlock();
        std::vector<std::vector<double>> xs;
        xs.reserve(batch.size());
        for (const Request* r : batch) xs.push_back(r->x);
        std::vector<double> out(batch.size());
        std::exception_ptr error;
        try {
            m_inner.evaluate(xs, out);
        } catch (...) {
            error = std::current_exception();
        }
        lock.lock();
        for (std::size_t i = 0; i < batch.size(); ++i) {
            batch[i]->value = out[i];
            batch[i]->error = error;
            batch[i]->done = true;
        }
        if (error && !m_error) m_error = error;
        m_ready.notify_all();
    }

    const Objective& m_inner;
    std::mutex m_mutex;
    std::condition_variable m_ready;
    std::size_t m_running;
    std::vector<Request*> m_waiting;
    std::exception_ptr m_error;
};

// What one side's refits see: its evaluations go into the batches.
class SideObjective final : public Objective {
public:
    SideObjective(Batches& batches, std::size_t side) : m_batches(batches), m_side(side) {}
    double operator()(std::span<const double> x) const override { return m_batches.evaluate(m_side, x); }

private:
    Batches& m_batches;
    std::size_t m_side;
};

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

// Remembers one evaluation, so that a refit starting where the caller already evaluated does not
// pay for it twice (where the refit's first point is that one to the last bit), and counts the
// evaluations it passes on. One side's refit at a time calls it.
class Remembered final : public Objective {
public:
    Remembered(const Objective& inner, std::vector<double> y, double value)
        : m_inner(inner), m_y(std::move(y)), m_value(value) {}
    double operator()(std::span<const double> y) const override {
        if (std::equal(y.begin(), y.end(), m_y.begin(), m_y.end())) return m_value;
        ++m_passed;
        return m_inner(y);
    }
    std::size_t passed() const { return m_passed; }

private:
    const Objective& m_inner;
    std::vector<double> m_y;
    double m_value;
    mutable std::size_t m_passed = 0;
};

// The profile at x_j = c, the others refitted from `from` (a full point), or from `predicted` (the
// others extrapolated along the valley) where that starts lower.
Point profile_point(const Objective& f, const BoxBounds& bounds, std::size_t j, double c,
                    const std::vector<double>& from, const std::optional<std::vector<double>>& predicted,
                    const ProfileOptions& o, std::size_t& evaluations) {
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
    std::vector<double> start, guess;
    for (std::size_t i = 0; i < n; ++i) {
        if (i == j) continue;
        sub.lower.push_back(bounds.lower[i]);
        sub.upper.push_back(bounds.upper[i]);
        sub.log_scale.push_back(bounds.is_log(i));
        start.push_back(from[i]);
        if (predicted) guess.push_back((*predicted)[i]);
    }
    LocalOptions lo;
    lo.max_evaluations = o.refit_evaluations;
    lo.initial_step = 0.01;  // the previous point is close (smaller first steps stall BOBYQA early)
    std::optional<Remembered> remembered;  // where both starts were evaluated: the one taken
    if (predicted && guess != start) {
        const double at_start = held(start), at_guess = held(guess);
        evaluations += 2;
        const bool take_guess = at_guess < at_start;
        if (take_guess) start = guess;
        remembered.emplace(held, start, take_guess ? at_guess : at_start);
    }
    const LocalResult r = remembered ? refine_local(*remembered, sub, start, lo) : refine_local(held, sub, start, lo);
    evaluations += remembered ? remembered->passed() : r.evaluations;
    p.value = r.best_error;
    p.x = held.full(r.best);
    return p;
}

// The others at c extrapolated linearly from profile points a and b (the valley followed along
// its direction; between them, interpolated), clamped into the box.
std::vector<double> along_the_valley(const BoxBounds& bounds, double c, const Point& a, const Point& b) {
    std::vector<double> x = b.x;
    const double t = (c - b.c) / (b.c - a.c);
    for (std::size_t i = 0; i < x.size(); ++i)
        x[i] = std::clamp(b.x[i] + t * (b.x[i] - a.x[i]), bounds.lower[i], bounds.upper[i]);
    return x;
}

// Bisections of a side's bracket where its profile met a value below f_min, and the most
// refinements of one otherwise (profile_side).
constexpr int kStoppedShortBisections = 3;
constexpr int kMaxRefinements = 6;

// The distance at which the power law P = a d^p through (d_a, p_a) and (d_b, p_b) reaches
// `rise` (ln P linear in ln d; p_a, p_b and rise > 0, d_a != d_b, p_a != p_b).
double power_law_crossing(double d_a, double p_a, double d_b, double p_b, double rise) {
    return d_a * std::exp(std::log(d_b / d_a) * std::log(rise / p_a) / std::log(p_b / p_a));
}

struct Side {
    std::optional<double> crossing;
    std::size_t evaluations = 0;
    Point lowest;
};

// One side (dir = +1 or -1) of coordinate j's profile: steps out (doubling) until the profile
// rises past the level or the box ends, then refines the bracket by false position in
// sqrt(P - f_min) and interpolates the crossing the same way from the final ends (`crossing`).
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
    std::optional<Point> outside, previous;
    for (int k = 0; k <= o.max_expansions && inside.c != edge; ++k) {
        double c = best[j] + dir * step * std::ldexp(1.0, k);
        if (dir * (c - edge) > 0 || k == o.max_expansions) c = edge;
        std::optional<std::vector<double>> predicted;
        if (previous) predicted = along_the_valley(bounds, c, *previous, inside);
        const Point p = profile_point(f, bounds, j, c, inside.x, predicted, o, side.evaluations);
        note(p);
        if (p.value > level) {
            outside = p;
            break;
        }
        previous = inside;
        inside = p;
    }
    if (!outside) return side;  // below the level up to the box: unbounded on this side
    // Where the profile P crosses the level between the bracket's ends, in u = sqrt(P - f_min),
    // which is linear in the distance d from the optimum wherever P is quadratic about it (as a
    // profile is near the optimum, and a least-squares one asymptotically: Raue et al. 2009,
    // Bioinformatics 25(15), sec. 2.3): d linear in u between the ends, so that a quadratic's
    // crossing comes out exact from any bracket; once a third point is known (the end replaced
    // last), d quadratic in u through the three (inverse quadratic interpolation, as in Brent's
    // method), where that lands inside the bracket. Where the exponent p of P ~ d^p through the
    // two ends is outside [1, 4] (a flat valley ending in a wall: plastic's ks on the bunny), that
    // power law itself. (Fitted to every bracket, the power law moved the dipole demo's ends by up
    // to 0.7%: between close points near a quadratic its exponent follows the refits' own error.)
    // Where the inside end is the optimum itself: the two outside ends once there are two,
    // through their power law (a kink's p = 1 as well as a quadratic's), else the quadratic
    // through the optimum and the outside end.
    const double rise = level - best_error, u_level = std::sqrt(rise);
    auto distance = [&](const Point& p) { return std::abs(p.c - best[j]); };
    auto u = [&](const Point& p) { return std::sqrt(std::max(0.0, p.value - best_error)); };
    // The end replaced last. While the inside end is still the optimum, every refinement landed
    // outside, so it is the outside end before the present one.
    std::optional<Point> third;
    auto crossing = [&] {
        const double d_in = distance(inside), d_out = distance(*outside);
        const double p_in = inside.value - best_error, p_out = outside->value - best_error;
        double d = d_out * std::sqrt(rise / p_out);
        if (p_in > 0 && d_in > 0) {
            const double u_in = u(inside), u_out = u(*outside);
            d = d_in + (d_out - d_in) * (u_level - u_in) / (u_out - u_in);
            const double p_est = std::log(p_out / p_in) / std::log(d_out / d_in);
            if (!(p_est >= 1 && p_est <= 4)) {
                d = power_law_crossing(d_in, p_in, d_out, p_out, rise);
            } else if (third && third->value > best_error) {
                const double d_3 = distance(*third), u_3 = u(*third);
                if (u_3 != u_in && u_3 != u_out) {  // Lagrange's form of d(u) at u_level
                    const double q = d_in * (u_level - u_out) * (u_level - u_3) / ((u_in - u_out) * (u_in - u_3)) +
                                     d_out * (u_level - u_in) * (u_level - u_3) / ((u_out - u_in) * (u_out - u_3)) +
                                     d_3 * (u_level - u_in) * (u_level - u_out) / ((u_3 - u_in) * (u_3 - u_out));
                    if (q > d_in && q < d_out) d = q;
                }
            }
        } else if (third && third->value - best_error > p_out && distance(*third) > d_out) {
            d = power_law_crossing(d_out, p_out, distance(*third), third->value - best_error, rise);
        }
        return best[j] + dir * std::clamp(d, d_in, d_out);
    };
    // Where the side met a profile value below f_min, the fit's optimum is not the profile's
    // minimum (the search stopped short; the fit warns) and P is no quadratic about it: there the
    // bracket is bisected (kStoppedShortBisections in all) and the crossing interpolated linearly
    // in P, which assumes nothing of the minimum. (Phong's GA and CMA-ES golden fits, stopped at 20
    // generations and 300 evaluations, moved by up to 22% of a half-width with the quadratic's
    // interpolation; bisection agrees with ten refinements within 0.7%.)
    auto stopped_short = [&] { return side.lowest.value < best_error; };
    // False position, safeguarded (as Dekker's and Brent's root finders are): each refinement
    // refits at the estimated crossing (kept off the ends, so the bracket shrinks by a tenth at
    // least), which becomes the end on its side; after two on the same side (the other end stuck:
    // the interpolation's model is off) it bisects instead. A refinement whose refit lands within
    // 5% of the level in u has confirmed the estimate, and the side ends there, after one; else
    // past o.refinements it goes on, up to kMaxRefinements, until the last refit's u is within 10%
    // of the level's or the bracket is an eighth of the first (what three bisections leave).
    const double first_width = std::abs(outside->c - inside.c);
    int same_side = 0;  // consecutive refinements that landed on the same side
    bool last_out = false;
    double miss = std::numeric_limits<double>::infinity();  // the last refinement's |u - u_level| / u_level
    for (int b = 0;; ++b) {
        if (stopped_short() ? b >= kStoppedShortBisections
                            : b >= kMaxRefinements || miss <= 0.05 ||
                                  (b >= o.refinements && (miss <= 0.1 || std::abs(outside->c - inside.c) <= first_width / 8)))
            break;
        const double t = stopped_short() || same_side >= 2
                             ? 0.5
                             : std::clamp((crossing() - inside.c) / (outside->c - inside.c), 0.1, 0.9);
        const double c = inside.c + t * (outside->c - inside.c);
        const Point p =
            profile_point(f, bounds, j, c, inside.x, along_the_valley(bounds, c, *outside, inside), o, side.evaluations);
        note(p);
        const bool out = p.value > level;
        same_side = b > 0 && out == last_out ? same_side + 1 : 1;
        last_out = out;
        if (out) {
            third = outside;
            outside = p;
        } else {
            third = inside;
            inside = p;
        }
        miss = std::abs(u(p) - u_level) / u_level;
    }
    if (stopped_short()) {
        const double t = std::clamp((level - inside.value) / std::max(outside->value - inside.value, 1e-300), 0.0, 1.0);
        side.crossing = inside.c + t * (outside->c - inside.c);
    } else {
        side.crossing = crossing();
    }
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
    // The 2n sides are independent; each is sequential (its refits start from its own earlier
    // points), and their evaluations are batched across the sides (Batches).
    std::vector<std::size_t> running;
    for (std::size_t task = 0; task < 2 * n; ++task)
        if (bounds.upper[task / 2] - bounds.lower[task / 2] > 0) running.push_back(task);
    Batches batches(objective, running.size());
    run_concurrently(running.size(), [&](std::size_t k) {
        struct Finished {
            Batches& b;
            ~Finished() { b.finished(); }
        } finished{batches};
        const std::size_t task = running[k], j = task / 2;
        const int dir = task % 2 == 0 ? -1 : 1;
        const double width = bounds.upper[j] - bounds.lower[j];
        double step = j < o.first_steps.size() && o.first_steps[j] > 0 ? o.first_steps[j] : 0.05 * width;
        step = std::clamp(step, 1e-6 * width, width);
        const SideObjective side(batches, k);
        sides[task] = profile_side(side, bounds, best, best_error, j, dir, step, o);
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
