#include "matfit/render/single_scatter.h"

#include <cmath>
#include <limits>
#include <vector>

#include "matfit/render/bssrdf.h"
#include "matfit/render/lighting.h"

namespace matfit {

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
    // Below a few ray epsilons Embree cannot tell x from the surface: there the surface is taken
    // as its tangent plane at x_o (exact for a flat surface).
    const double near = 16 * rays.epsilon();
    const double ft_o = fresnel_ft(m.eta, cos_o);
    const int n_samples = std::max(1, options.samples);

    std::vector<Incidence> at_hit;
    std::vector<bool> lit;
    for (const Light& light : scene.lights) {
        at_hit.push_back(incidence(light, hit.position));
        lit.push_back(dot(n, at_hit.back().to_light) > 0 && visible(rays, hit, at_hit.back()));
    }

    Rgb out;
    for (int c = 0; c < 3; ++c) {
        const double sigma_t = m.sigma_s[c] + m.sigma_a[c];
        double sum = 0;
        for (int k = 0; k < n_samples; ++k) {
            const double u = (k + 0.5) / n_samples;
            const double s_mm = -std::log1p(-u) / sigma_t;  // pdf sigma_t exp(-sigma_t s)
            const double s = s_mm / scene.unit_mm;
            if (s >= t_exit) continue;
            const Vec3 x = hit.position + s * d;
            for (std::size_t l = 0; l < scene.lights.size(); ++l) {
                const Light& light = scene.lights[l];
                Incidence inc;
                Vec3 n_i;
                double s_i;  // straight distance from x to the surface towards the light, mm
                if (s < near) {
                    if (!lit[l]) continue;
                    inc = at_hit[l];
                    n_i = n;
                    s_i = s_mm * -dot(d, n) / dot(n, inc.to_light);
                } else {
                    const Incidence to = incidence(light, x);
                    const auto exit = rays.intersect(Ray{x, to.to_light}, to.distance);
                    if (!exit) continue;  // through a hole, or the light is inside: no entry point
                    SurfaceHit xi = *exit;
                    xi.normal = -xi.normal;  // the hit faces x (inside): flip to the outward side
                    xi.geometric_normal = -xi.geometric_normal;
                    inc = incidence(light, xi.position);
                    if (dot(xi.normal, inc.to_light) <= 0 || !visible(rays, xi, inc)) continue;
                    n_i = xi.normal;
                    s_i = exit->t * scene.unit_mm;
                }
                const double cos_i = dot(n_i, inc.to_light);
                if (cos_i <= 0) continue;
                const auto w_i = refract(-inc.to_light, n_i, m.eta);  // the light's direction inside
                if (!w_i) continue;
                const double phase = henyey_greenstein(dot(*w_i, -d), m.g);
                // sigma_s F p I exp(-sigma_t (s + s'_i)) over the pdf sigma_t exp(-sigma_t s).
                sum += phase * fresnel_ft(m.eta, cos_i) * inc.intensity[c] *
                       std::exp(-sigma_t * refracted_distance(s_i, cos_i, m.eta));
            }
        }
        out[c] = m.sigma_s[c] / sigma_t * ft_o * sum / n_samples;
    }
    return out;
}

}  // namespace matfit
