// Single scattering of the translucent model (Jensen et al. 2001 section 4, eq. 9-10; the paper's
// eq. 5): light enters at x_i, refracts, travels s'_i to a point x on the refracted view ray,
// scatters once into the viewer by the Henyey-Greenstein phase function and leaves at x_o:
//   L1 = sigma_s sum_lights int_0^inf F p(w'_i . w'_o) exp(-sigma_t (s + s'_i)) I_l ds,
//   F = Ft(eta, cos theta_o) Ft(eta, cos theta_i),
//   s'_i = s_i |w_i . n_i| / sqrt(1 - (1/eta)^2 (1 - |w_i . n_i|^2))   (refracted-distance correction)
// with s_i the straight distance from x to where the ray towards the light leaves the object.
// Coefficients per mm, distances in mm (scene units times unit_mm).
#pragma once

#include <optional>

#include "matfit/render/material.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

// Snell refraction of the unit propagation direction `d` through a surface of unit normal `n`
// (on the side `d` comes from: dot(n, d) < 0) into a medium of relative index `eta_ratio`
// (n_to / n_from). Empty under total internal reflection.
inline std::optional<Vec3> refract(const Vec3& d, const Vec3& n, double eta_ratio) {
    const double cos_i = -dot(n, d);
    const double k = 1.0 / eta_ratio;
    const double sin2_t = k * k * std::max(0.0, 1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) return std::nullopt;
    const double cos_t = std::sqrt(1.0 - sin2_t);
    return normalize(k * d + (k * cos_i - cos_t) * n);
}

// Jensen 2001's refracted-distance correction: the length inside the medium of the refracted light
// path reaching depth s_i |cos_i| (a locally flat surface), from the straight distance s_i.
inline double refracted_distance(double s_i, double cos_i, double eta) {
    const double c = std::abs(cos_i);
    return s_i * c / std::sqrt(1.0 - (1.0 - c * c) / (eta * eta));
}

struct SingleScatterOptions {
    int samples = 16;  // stratified distances per channel along the refracted view ray
};

// Single-scattered radiance leaving `hit` towards the unit direction `to_eye`, estimated with
// stratified samples of s distributed as sigma_t exp(-sigma_t s) per channel (the reference
// estimator). A sample beyond where the refracted view ray leaves the object, or whose path
// towards a light finds no surface (a hole in an open mesh), has left the medium and adds nothing.
Rgb single_scattering(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                      const DipoleMaterial& m, const SingleScatterOptions& options = {});

}  // namespace matfit
