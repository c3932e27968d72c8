// Single scattering of the translucent model (Jensen et al. 2001 section 4, eq. 9-10; the paper's
// eq. 5): light enters at x_i, refracts, travels s'_i to a point x on the refracted view ray,
// scatters once into the viewer by the Henyey-Greenstein phase function and leaves at x_o:
//   L1 = sigma_s sum_lights int_0^inf F p(w'_i . w'_o) exp(-sigma_t (s + s'_i)) I_l ds,
//   F = Ft(eta, cos theta_o) Ft(eta, cos theta_i),
//   s'_i = s_i |w_i . n_i| / sqrt(1 - (1/eta)^2 (1 - |w_i . n_i|^2))   (refracted-distance correction)
// with s_i the straight distance from x to where the ray towards the light leaves the object.
// Coefficients per mm, distances in mm (scene units times unit_mm).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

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

// Where the light reaches a scattering point x inside the object: the straight path from x
// towards light `l` leaves the object at x_i (outward normal n_i); with a locally flat surface
// Jensen 2001 refracts it there. Used by the reference estimator and the fit's tabulation.
struct LightEntry {
    bool found = false;   // false: shadowed at x_i, leaves through a hole, or the light is inside
    Vec3 normal;          // n_i, outward
    Vec3 to_light;        // unit, from x_i
    double cos_i = 0;     // n_i . to_light, > 0 where found
    double straight = 0;  // |x - x_i|, scene units
    Rgb intensity;        // I_l at x_i
    // The path's geometry (normal, to_light, cos_i, which may be <= 0, and straight) is also set
    // where x_i is found but not lit (shadowed, or the light behind its normal): the fit path's
    // tables keep the path length of such nodes (dipole_cache.cpp, fill_single_table).
    bool has_path = false;
};

// Whether each light reaches each mesh triangle throughout, tested on a lattice of points on it no
// coarser than `spacing` (scene units; the fit passes its irradiance points' spacing, so shadow
// edges are resolved as finely as multiple scattering resolves them), each point's shadow ray
// leaving the triangle's plane on the light's side (as RayScene::offset_origin has it): where every
// point sees the light the triangle is lit, where every point is blocked shadowed, else (a shadow
// edge crosses it, the light lies nearly in its plane, or it needs more than 45 points) mixed. The
// fit path's single-scattering tables (light_entry) then trace a shadow ray only from entry points
// on mixed triangles. Spheres and normal maps have no triangles: always traced. Parallel over
// triangles, the same for any thread count.
class TriangleVisibility {
public:
    enum State : std::uint8_t { kMixed = 0, kLit = 1, kShadowed = 2 };
    TriangleVisibility(const Scene& scene, const RayScene& rays, double spacing);
    State at(int shape, int primitive, std::size_t light) const {
        const auto& s = m_state[static_cast<std::size_t>(shape)];
        return s.empty() ? kMixed : static_cast<State>(s[static_cast<std::size_t>(primitive) * m_lights + light]);
    }

private:
    std::size_t m_lights = 0;
    std::vector<std::vector<std::uint8_t>> m_state;  // per shape: [triangle][light]; empty but for meshes
};

// x = hit.position + s d (s in scene units, d the refracted view ray). Below a few ray epsilons
// Embree cannot separate x from the surface; there the surface is its tangent plane at x_o and
// `lit_at_hit` (light l reaches x_o) decides visibility. With `visibility`, no shadow ray is traced
// from an entry point on a triangle it has decided (lit or shadowed).
LightEntry light_entry(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& d, double s,
                       std::size_t l, bool lit_at_hit, const TriangleVisibility* visibility = nullptr);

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
