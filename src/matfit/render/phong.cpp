#include "matfit/render/phong.h"

#include <algorithm>

#include "matfit/core/error.h"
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

    // Chunks of pixels gather their pairs locally (no allocation per pixel); once the most pairs
    // any pixel has is known, the chunks write their slots in parallel. Deterministic: each pixel's
    // values and slot order are the same whatever the chunking.
    constexpr std::size_t kChunk = 1024;
    struct Pair {
        Rgb weight;
        double cosine;
    };
    struct Chunk {
        std::vector<Rgb> diffuse;
        std::vector<double> coverage;
        std::vector<std::uint32_t> begin;  // per pixel of the chunk, into pairs; size + 1
        std::vector<Pair> pairs;
    };
    const std::size_t chunks = (n + kChunk - 1) / kChunk;
    std::vector<Chunk> local(chunks);
    parallel_for(chunks, [&](std::size_t c) {
        Chunk& L = local[c];
        const std::size_t k0 = c * kChunk, k1 = std::min(n, k0 + kChunk);
        L.diffuse.assign(k1 - k0, Rgb{});
        L.coverage.assign(k1 - k0, 0.0);
        L.begin.reserve(k1 - k0 + 1);
        for (std::size_t k = k0; k < k1; ++k) {
            L.begin.push_back(static_cast<std::uint32_t>(L.pairs.size()));
            const std::uint32_t idx = visible_px[k];
            const int x = static_cast<int>(idx % scene.camera.width), y = static_cast<int>(idx / scene.camera.width);
            for (int s = 0; s < n_samples; ++s) {
                double dx, dy;
                pixel_sample(s, n_samples, dx, dy);
                const Ray ray = camera_ray(scene.camera, frame, x + dx, y + dy);
                const auto hit = rays.intersect(ray);
                if (!hit) continue;
                L.coverage[k - k0] += w;
                const Vec3 to_eye = -ray.direction;
                for (const Light& light : scene.lights) {
                    const Incidence inc = incidence(light, hit->position);
                    const double n_dot_l = dot(hit->normal, inc.to_light);
                    if (n_dot_l <= 0 || !visible(rays, *hit, inc)) continue;
                    L.diffuse[k - k0] += inc.intensity * (w * n_dot_l);
                    const double r_dot_v = dot(reflect(inc.to_light, hit->normal), to_eye);
                    if (r_dot_v > 0) L.pairs.push_back({inc.intensity * w, r_dot_v});
                }
            }
        }
        L.begin.push_back(static_cast<std::uint32_t>(L.pairs.size()));
    });

    PhongTerms t;
    t.pixel.assign(visible_px.begin(), visible_px.end());
    for (const Chunk& L : local)
        for (std::size_t i = 0; i + 1 < L.begin.size(); ++i) t.slots = std::max<std::size_t>(t.slots, L.begin[i + 1] - L.begin[i]);
    t.diffuse.resize(3 * n);
    t.coverage.resize(n);
    t.specular_weight.assign(t.slots * 3 * n, 0.0f);
    t.specular_log_cosine.assign(t.slots * n, PhongTerms::kUnusedLogCosine);
    parallel_for(chunks, [&](std::size_t c) {
        const Chunk& L = local[c];
        for (std::size_t i = 0; i + 1 < L.begin.size(); ++i) {
            const std::size_t k = c * kChunk + i;
            t.diffuse[k] = static_cast<float>(L.diffuse[i].r);
            t.diffuse[n + k] = static_cast<float>(L.diffuse[i].g);
            t.diffuse[2 * n + k] = static_cast<float>(L.diffuse[i].b);
            t.coverage[k] = static_cast<float>(L.coverage[i]);
            for (std::uint32_t j = L.begin[i]; j < L.begin[i + 1]; ++j) {
                const std::size_t slot = j - L.begin[i];
                float* wt = &t.specular_weight[slot * 3 * n];
                wt[k] = static_cast<float>(L.pairs[j].weight.r);
                wt[n + k] = static_cast<float>(L.pairs[j].weight.g);
                wt[2 * n + k] = static_cast<float>(L.pairs[j].weight.b);
                t.specular_log_cosine[slot * n + k] = static_cast<float>(std::log(L.pairs[j].cosine));
            }
        }
    });
    return t;
}

MATFIT_TARGET_CLONES
void phong_shade_block(const PhongTerms& t, std::size_t begin, std::span<Rgb> out, const PhongMaterial& m, double alpha,
                       const Rgb& ambient) {
    constexpr std::size_t kMax = kPhongMaxBlock;
    MATFIT_CHECK(out.size() <= kMax);
    const std::size_t n = t.size(), len = out.size();
    float sr[kMax] = {}, sg[kMax] = {}, sb[kMax] = {};
    const float a = static_cast<float>(alpha);
    for (std::size_t s = 0; s < t.slots; ++s) {
        const float* __restrict lc = t.specular_log_cosine.data() + s * n + begin;
        const float* __restrict wr = t.specular_weight.data() + s * 3 * n + begin;
        const float* __restrict wg = wr + n;
        const float* __restrict wb = wr + 2 * n;
        for (std::size_t k = 0; k < len; ++k) {
            const float x = a * lc[k];
            const float e = zero_if(x < -60, fast_expf(x));  // (R.V)^alpha; below: under 1e-26
            sr[k] += wr[k] * e;
            sg[k] += wg[k] * e;
            sb[k] += wb[k] * e;
        }
    }
    const Rgb base = m.ambient_reflectance() * ambient;
    const float br = static_cast<float>(base.r), bg = static_cast<float>(base.g), bb = static_cast<float>(base.b);
    const float kr = static_cast<float>(m.kd.r), kg = static_cast<float>(m.kd.g), kb = static_cast<float>(m.kd.b);
    const float ks = static_cast<float>(m.ks);
    const float* __restrict cov = t.coverage.data() + begin;
    const float* __restrict dr = t.diffuse.data() + begin;
    const float* __restrict dg = dr + n;
    const float* __restrict db = dr + 2 * n;
    double* __restrict o = &out[0].r;
    for (std::size_t k = 0; k < len; ++k) {
        o[3 * k] = br * cov[k] + kr * dr[k] + ks * sr[k];
        o[3 * k + 1] = bg * cov[k] + kg * dg[k] + ks * sg[k];
        o[3 * k + 2] = bb * cov[k] + kb * db[k] + ks * sb[k];
    }
}

}  // namespace matfit
