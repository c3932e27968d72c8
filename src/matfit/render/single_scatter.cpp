#include "matfit/render/single_scatter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <variant>
#include <vector>

#include "matfit/core/parallel.h"
#include "matfit/render/bssrdf.h"
#include "matfit/render/lighting.h"

namespace matfit {

TriangleVisibility::TriangleVisibility(const Scene& scene, const RayScene& rays, double spacing)
    : m_lights(scene.lights.size()) {
    constexpr int kMaxDivisions = 8;  // (8 + 1)(8 + 2) / 2 = 45 points a triangle at most
    m_state.resize(scene.shapes.size());
    for (std::size_t si = 0; si < scene.shapes.size(); ++si) {
        const auto* mesh = std::get_if<TriangleMesh>(&scene.shapes[si]);
        if (!mesh) continue;
        std::vector<std::uint8_t>& state = m_state[si];
        state.assign(mesh->triangle_count() * m_lights, kMixed);
        parallel_for(
            mesh->triangle_count(),
            [&](std::size_t t) {
                const std::uint32_t* tri = &mesh->indices[3 * t];
                const Vec3 a = mesh->positions[tri[0]], b = mesh->positions[tri[1]], c = mesh->positions[tri[2]];
                const double edge = std::max({length(b - a), length(c - b), length(a - c)});
                const double divisions = std::ceil(edge / spacing);
                if (!(divisions <= kMaxDivisions)) return;  // large (or degenerate): traced
                const int n = std::max(1, static_cast<int>(divisions));
                const Vec3 centre = (a + b + c) * (1.0 / 3), normal = normalize(cross(b - a, c - a));
                for (std::size_t l = 0; l < m_lights; ++l) {
                    int lit = 0, blocked = 0;
                    // The lattice a + (i (b - a) + j (c - a)) / n, i + j <= n, each point pulled 0.1%
                    // towards the centre (off the edges the neighbours share) and pushed off the plane
                    // on the light's side, as a shadow ray from a hit leaves (RayScene::offset_origin).
                    for (int i = 0; i <= n && lit * blocked == 0; ++i)
                        for (int j = 0; i + j <= n && lit * blocked == 0; ++j) {
                            Vec3 p = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
                            p = p + (centre - p) * 1e-3;
                            const Incidence inc = incidence(scene.lights[l], p);
                            const double side = dot(normal, inc.to_light);
                            if (std::abs(side) < 1e-3) lit = blocked = 1;  // nearly in the plane: mixed
                            else if (rays.occluded(p + (side > 0 ? 1.0 : -1.0) * rays.epsilon() * normal,
                                                   inc.to_light, inc.distance))
                                ++blocked;
                            else
                                ++lit;
                        }
                    state[t * m_lights + l] = blocked == 0 ? kLit : lit == 0 ? kShadowed : kMixed;
                }
            },
            64);
    }
}

LightEntry light_entry(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& d, double s,
                       std::size_t l, bool lit_at_hit, const TriangleVisibility* visibility) {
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
    // The hit faces x (inside): its normals flipped to the outward side. (Read through the optional,
    // not copied: the copy's unaligned reloads of just-written halves stalled on store forwarding.)
    const Vec3 n_i = -exit->normal;
    // x_i lies on the ray from x towards the light: the same direction, the light exit->t nearer.
    Incidence inc{to.to_light, to.intensity, to.distance - exit->t};
    if (const auto* pl = std::get_if<PointLight>(&light)) inc.intensity = pl->intensity * (1.0 / (inc.distance * inc.distance));
    e.normal = n_i;
    e.to_light = inc.to_light;
    e.cos_i = dot(n_i, inc.to_light);
    e.straight = exit->t;
    e.has_path = true;
    if (e.cos_i <= 0) return e;
    const TriangleVisibility::State known =
        visibility ? visibility->at(exit->shape, exit->primitive, l) : TriangleVisibility::kMixed;
    if (known == TriangleVisibility::kShadowed) return e;
    if (known == TriangleVisibility::kMixed) {
        SurfaceHit xi = *exit;
        xi.normal = n_i;
        xi.geometric_normal = -exit->geometric_normal;
        if (!visible(rays, xi, inc)) return e;
    }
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
