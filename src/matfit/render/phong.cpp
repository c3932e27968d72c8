#include "matfit/render/phong.h"

#include <algorithm>

#include "matfit/core/fast_math.h"
#include "matfit/core/parallel.h"
#include "matfit/render/lighting.h"

namespace matfit {

Rgb shade_phong(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                const PhongMaterial& m) {
    const double alpha = phong_exponent(m.highlight_angle_deg);
    Rgb out = m.ambient_reflectance() * scene.ambient;
    const Vec3& n = hit.normal;
    for (const Light& light : scene.lights) {
        const Incidence inc = incidence(light, hit.position);
        const double n_dot_l = dot(n, inc.to_light);
        if (n_dot_l <= 0 || !visible(rays, hit, inc)) continue;
        const Vec3 r = reflect(inc.to_light, n);
        const double r_dot_v = std::max(0.0, dot(r, to_eye));
        out += inc.intensity * (m.kd * n_dot_l) + inc.intensity * (m.ks * std::pow(r_dot_v, alpha));
    }
    return out;
}

PhongTerms precompute_phong_terms(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> visible_px,
                                  int spp) {
    const int n_samples = std::max(1, spp);
    const double w = 1.0 / n_samples;
    const std::size_t n = visible_px.size();
    const CameraFrame frame = camera_frame(scene.camera);

    // Per pixel, gather locally; concatenate in pixel order afterwards (deterministic).
    struct Local {
        Rgb diffuse;
        double coverage = 0;
        std::vector<Rgb> weight;
        std::vector<double> cosine;
    };
    std::vector<Local> local(n);
    parallel_for(
        n,
        [&](std::size_t k) {
            const std::uint32_t idx = visible_px[k];
            const int x = static_cast<int>(idx % scene.camera.width), y = static_cast<int>(idx / scene.camera.width);
            Local& L = local[k];
            for (int s = 0; s < n_samples; ++s) {
                double dx, dy;
                pixel_sample(s, n_samples, dx, dy);
                const Ray ray = camera_ray(scene.camera, frame, x + dx, y + dy);
                const auto hit = rays.intersect(ray);
                if (!hit) continue;
                L.coverage += w;
                const Vec3 to_eye = -ray.direction;
                for (const Light& light : scene.lights) {
                    const Incidence inc = incidence(light, hit->position);
                    const double n_dot_l = dot(hit->normal, inc.to_light);
                    if (n_dot_l <= 0 || !visible(rays, *hit, inc)) continue;
                    L.diffuse += inc.intensity * (w * n_dot_l);
                    const double r_dot_v = dot(reflect(inc.to_light, hit->normal), to_eye);
                    if (r_dot_v > 0) {
                        L.weight.push_back(inc.intensity * w);
                        L.cosine.push_back(r_dot_v);
                    }
                }
            }
        },
        16);

    PhongTerms t;
    t.pixel.assign(visible_px.begin(), visible_px.end());
    t.diffuse.resize(n);
    t.coverage.resize(n);
    t.specular_begin.resize(n + 1);
    for (std::size_t k = 0; k < n; ++k) {
        t.diffuse[k] = local[k].diffuse;
        t.coverage[k] = local[k].coverage;
        t.specular_begin[k] = static_cast<std::uint32_t>(t.specular_weight.size());
        t.specular_weight.insert(t.specular_weight.end(), local[k].weight.begin(), local[k].weight.end());
        for (double c : local[k].cosine) t.specular_log_cosine.push_back(std::log(c));
    }
    t.specular_begin[n] = static_cast<std::uint32_t>(t.specular_weight.size());
    return t;
}

MATFIT_TARGET_CLONES
void phong_shade_block(const PhongTerms& t, std::size_t begin, std::span<Rgb> out, const PhongMaterial& m, double alpha,
                       const Rgb& ambient) {
    const std::uint32_t j0 = t.specular_begin[begin], j1 = t.specular_begin[begin + out.size()];
    thread_local std::vector<float> e;
    e.resize(j1 - j0);
    const double* log_cos = t.specular_log_cosine.data() + j0;
    for (std::size_t j = 0; j < e.size(); ++j) {
        const float x = static_cast<float>(alpha * log_cos[j]);
        e[j] = zero_if(x < -60, fast_expf(x));  // (R.V)^alpha; below: under 1e-26, skipped
    }
    const Rgb base = m.ambient_reflectance() * ambient;
    for (std::size_t k = 0; k < out.size(); ++k) {
        Rgb spec;
        for (std::uint32_t j = t.specular_begin[begin + k]; j < t.specular_begin[begin + k + 1]; ++j)
            spec += t.specular_weight[j] * static_cast<double>(e[j - j0]);
        out[k] = base * t.coverage[begin + k] + m.kd * t.diffuse[begin + k] + spec * m.ks;
    }
}

}  // namespace matfit
