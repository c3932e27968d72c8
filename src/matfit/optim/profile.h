// Profile-likelihood intervals (Raue et al. 2009, "Structural and practical identifiability
// analysis of partially observed dynamical models by exploiting the profile likelihood",
// Bioinformatics 25(15)): for coordinate j the profile PL_j(c) = min over the other coordinates of
// f(x) with x_j = c, and the interval {c : PL_j(c) <= f_min + threshold}. Unlike a linearised
// covariance it follows the objective's real shape (valleys, bounds, non-identifiable directions).
// The caller states the threshold; nothing here knows what the objective measures.
#pragma once

#include <optional>
#include <vector>

#include "matfit/optim/objective.h"

namespace matfit::optim {

struct ProfileOptions {
    double threshold = 0;  // the rise of the objective above f_min that ends an interval (> 0)
    std::vector<double> extra_thresholds;  // optional, per coordinate: added to `threshold` for that one
    // Per coordinate, the first step away from the optimum (search coordinates): where the profile
    // is expected to cross (the caller's quadratic model); <= 0 or missing: 5% of the box width.
    std::vector<double> first_steps;
    int max_expansions = 8;               // step doublings per side before the box bound is taken
    // Refinements of the bracket around the crossing, each a refit where false position on
    // sqrt(profile - f_min) puts it (profile_side, docs/models.md "The crossing"). Two give the
    // dipole demo's ends within 0.13% of eight refinements' (three bisections, before session 19:
    // 0.9%, with 43% more evaluations); a side takes one where its refit confirms the estimate
    // (within 5% of the level in sqrt(P - f_min)), more, up to six, until the crossing is pinned
    // (the refit's value near the level, or the bracket an eighth of the first). A side whose
    // profile meets a value below f_min bisects three times instead.
    int refinements = 2;
    // BOBYQA evaluations per profile point (the others refitted). 100 left the translucent model's
    // refits short of their minimum along its flat valleys, and its intervals too narrow (marble at
    // 128x128: sigma_s_r's upper end 5.4 where 200 and 400 give 15.6); 200, each refit started
    // along the valley, gives 400's ends within 0.2% (docs/models.md, "Intervals").
    std::size_t refit_evaluations = 200;
};

struct ProfileInterval {
    // The crossings in search coordinates; none where the profile stays below the threshold up to
    // the box's bound on that side (unbounded there).
    std::optional<double> low, high;
    std::size_t evaluations = 0;
    // The lowest profile value met: below f_min when the refits found a better point than the
    // optimum given (then the optimum was not the minimum; the interval is still relative to f_min).
    double lowest = 0;
    std::vector<double> lowest_x;
};

// One interval per coordinate of `best` (an optimum of `objective` inside `bounds`, of error
// `best_error`). The profiles of the coordinates' two sides run concurrently, each a sequence of
// local refits from its previous point (or from the others extrapolated along the valley, where
// that starts lower), their evaluations handed to `objective.evaluate` in batches of one from each
// running side: the result depends neither on the batching nor on the thread count.
// Throws InvalidArgument for a threshold <= 0 or sizes that do not match.
std::vector<ProfileInterval> profile_intervals(const Objective& objective, const BoxBounds& bounds,
                                               const std::vector<double>& best, double best_error,
                                               const ProfileOptions& options);

}  // namespace matfit::optim
