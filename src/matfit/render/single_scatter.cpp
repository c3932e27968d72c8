#include "matfit/render/single_scatter.h"

#include <cmath>
#include <limits>
#include <vector>

#include "matfit/render/bssrdf.h"
#include "matfit/render/lighting.h"

namespace matfit {

LightEntry light_entry(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& d, double s,
                       std::size_t l, bool lit_at_hit) {
    LightEntry e;
    const Light& light = scene.lights[l];
    if (s < 16 * rays.epsilon()) {
        if (!lit_at_hit) return e;
        const Incidence inc = incidence(light, hit.position);
        e.normal = hit.normal;
        e.to_light = inc.to_light;
        e.cos_i = dot(hit.normal, inc.to_light);
        e.straight = s * -dot(d, hit.normal) / e.cos_i;
        e.intensity = inc.intensity;
        e.found = e.cos_i > 0;
        return e;
    }
    const Vec3 x = hit.position + s * d;
    const Incidence to = incidence(light, x);
    const auto exit = rays.intersect(Ray{x, to.to_light}, to.distance);
    if (!exit) return e;  // through a hole, or the light is inside: no entry point
    SurfaceHit xi = *exit;
    xi.normal = -xi.normal;  // the hit faces x (inside): flip to the outward side
    xi.geometric_normal = -xi.geometric_normal;
    const Incidence inc = incidence(light, xi.position);
    e.cos_i = dot(xi.normal, inc.to_light);
    if (e.cos_i <= 0 || !visible(rays, xi, inc)) return e;
    e.normal = xi.normal;
    e.to_light = inc.to_light;
    e.straight = exit->t;
    e.intensity = inc.intensity;
    e.found = true;
    return e;
}

Rgb single_scattering(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                      const DipoleMaterial& m, const SingleScatterOptions& options) {
    const Vec3& n = hit.normal;
    const double cos_o = dot(n, to_eye);
    if (cos_o <= 0) return {};
    const auto inward = refract(-to_eye, n, m.eta);  // w'_o reversed: the view ray inside
    if (!inward) return {};
    const Vec3 d = *inward;
    double t_exit = std::numeric_limits<double>::infinity();
    if (const auto back = rays.intersect(Ray{rays.offset_origin(hit, d), d})) t_exit = back->t;
    const double ft_o = fresnel_ft(m.eta, cos_o);
    const int n_samples = std::max(1, options.samples);
    std::vector<bool> lit;
    for (const Light& light : scene.lights) {
        const Incidence inc = incidence(light, hit.position);
        lit.push_back(dot(n, inc.to_light) > 0 && visible(rays, hit, inc));
    }

    Rgb out;
    for (int c = 0; c < 3; ++c) {
        const double sigma_t = m.sigma_s[c] + m.sigma_a[c];
        double sum = 0;
        for (int k = 0; k < n_samples; ++k) {
            const double u = (k + 0.5) / n_samples;
            const double s = -std::log1p(-u) / sigma_t / scene.unit_mm;  // pdf sigma_t exp(-sigma_t s)
            if (s >= t_exit) continue;                                   // beyond where the view ray leaves the object
            for (std::size_t l = 0; l < scene.lights.size(); ++l) {
                const LightEntry e = light_entry(scene, rays, hit, d, s, l, lit[l]);
                if (!e.found) continue;
                const auto w_i = refract(-e.to_light, e.normal, m.eta);  // the light's direction inside
                if (!w_i) continue;
                const double phase = henyey_greenstein(dot(*w_i, -d), m.g);
                const double s_i = refracted_distance(e.straight * scene.unit_mm, e.cos_i, m.eta);
                // sigma_s F p I exp(-sigma_t (s + s'_i)) over the pdf sigma_t exp(-sigma_t s).
                sum += phase * fresnel_ft(m.eta, e.cos_i) * e.intensity[c] * std::exp(-sigma_t * s_i);
            }
        }
        out[c] = m.sigma_s[c] / sigma_t * ft_o * sum / n_samples;
    }
    return out;
}

}  // namespace matfit
