// Phong's kd and ks enter the render linearly before the display encoding (paper eq. 1:
// I = ka Ia + sum_l v I_l (kd N.L + ks (R.V)^alpha), with ka = kd unless given): for a fixed
// highlight angle b the kd and ks that best match the target's linear radiance are the solution of
// 4 x 4 normal equations. A fit then searches b alone (variable projection, Golub & Pereyra 1973)
// and a local method polishes all five on the real objective. Exact on a noise-free target that
// the model rendered: the true kd, ks give zero residual in linear and in display space alike.
#pragma once

#include "matfit/fit/objective.h"

namespace matfit {

struct PhongLinearSolution {
    Rgb kd;
    double ks = 0;
};

// Least squares over the cache's pixels in linear radiance (Target::linear; clipped pixels left
// out), kd and ks clamped to [0, 1].
PhongLinearSolution solve_phong_linear(const ShadingCache& cache, const Target& target, double highlight_angle_deg);
// Over several views (fit/objective.h): each view's normal equations divided by its pixel count
// and mean squared linear target, so each counts as much as the others (as in the objective).
PhongLinearSolution solve_phong_linear(std::span<const FitView> views, double highlight_angle_deg);

// The weight of a view's normal equations among several: 1 / (N_v mean_p |t_p|^2) over the view's
// unclipped pixels in linear radiance; 1 for a single view.
double linear_view_weight(const FitView& view, std::size_t views);

}  // namespace matfit
