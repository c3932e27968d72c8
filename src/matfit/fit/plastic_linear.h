// The plastic model's linear parameters (render/plastic.h): for a fixed coating (alpha, eta) the
// radiance is linear in the base seen through the coating, kd' = kd / (1 - Fdr_int) (or kd / (1 -
// kd Fdr_int), nonlinear: one to one), and in ks; an ambient light's radiance La enters as
// La (kd' A + ks E), bilinear. Per channel c and pixel p:
//   I_c(p) = kd'_c (D_c(p) + La_c A_c(p)) + ks (S_c(p) + La_c E_c(p)).
// Given La the kd' and ks that best match the target's linear radiance solve 4 x 4 normal
// equations (as Phong's, fit/phong_linear.h); given kd' and ks each La_c is a 1 x 1 least squares;
// with La searched the two alternate. Variable projection (Golub & Pereyra 1973) then searches
// alpha and eta alone.
#pragma once

#include <optional>

#include "matfit/fit/objective.h"

namespace matfit {

struct PlasticLinearProblem {
    bool solve_ks = true;             // else ks stays at `at.ks`
    bool solve_ambient = false;       // else the ambient is `ambient`
    Rgb ambient;                      // the fixed ambient radiance (the scene's), or the start of the search
    double ks_lower = 0, ks_upper = 1;
    double ambient_upper = 1;
};

struct PlasticLinearSolution {
    PlasticMaterial material;  // `at` with kd (and ks) solved
    Rgb ambient;
};

// Least squares over the cache's pixels in linear radiance (Target::linear; clipped pixels left
// out); kd clamped to [0, 1], ks and the ambient to their ranges. The solver keeps the target's
// linear values and its buffers between solves (a search calls it for every alpha, eta): one
// solve at a time (each spreads its renders over the workers).
class PlasticLinearSolver {
public:
    PlasticLinearSolver(const ShadingCache& cache, const Target& target);
    // Over several views (fit/objective.h): the inner products summed over them, each view's
    // weighted by linear_view_weight (fit/phong_linear.h); the ambient is one for all.
    explicit PlasticLinearSolver(std::span<const FitView> views);
    PlasticLinearSolution solve(const PlasticMaterial& at, const PlasticLinearProblem& problem);

private:
    struct View {
        const ShadingCache* cache;
        double weight = 1;
        std::vector<std::uint32_t> used;  // cache indices of the pixels that count (not clipped)
        std::vector<Rgb> linear;          // the target's linear value at each of them
        std::vector<Rgb> basis[4];        // D, S, and the ambient's A, E (per unit kd', ks, La)
    };
    std::vector<View> m_views;
};

// One solve (a solver made for it).
PlasticLinearSolution solve_plastic_linear(const ShadingCache& cache, const Target& target, const PlasticMaterial& at,
                                           const PlasticLinearProblem& problem);

}  // namespace matfit
