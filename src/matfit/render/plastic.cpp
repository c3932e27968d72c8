#include "matfit/render/plastic.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <mutex>

#include "matfit/core/error.h"
#include "matfit/core/fast_math.h"
#include "matfit/core/parallel.h"
#include "matfit/render/lighting.h"
#include "matfit/render/microfacet.h"
#include "matfit/render/plastic_grid.h"
#include "matfit/render/plastic_quadrature.h"

namespace matfit {
namespace {

// Integral of the piecewise-linear table times mu over [a, b] (Simpson per table interval: exact
// for the quadratic integrand).
double integrate_t_mu(const std::array<double, PlasticCoating::kTable>& table, double a, double b) {
    const int n = PlasticCoating::kTable - 1;
    double sum = 0;
    for (int j = 0; j < n; ++j) {
        const double lo = std::max(a, double(j) / n), hi = std::min(b, double(j + 1) / n);
        if (hi <= lo) continue;
        auto f = [&](double mu) { return PlasticCoating::lerp(table, mu) * mu; };
        sum += (hi - lo) / 6 * (f(lo) + 4 * f(0.5 * (lo + hi)) + f(hi));
    }
    return sum;
}

}  // namespace

double PlasticCoating::lerp(const std::array<double, kTable>& table, double mu) {
    const double x = std::clamp(mu, 0.0, 1.0) * (kTable - 1);
    const int i = std::min(static_cast<int>(x), kTable - 2);
    const double w = x - i;
    return (1 - w) * table[i] + w * table[i + 1];
}

Rgb PlasticCoating::base(const PlasticMaterial& m) const {
    Rgb out;
    for (int c = 0; c < 3; ++c)
        out[c] = m.kd[c] / (1 - (m.nonlinear ? m.kd[c] * internal_reflectance : internal_reflectance));
    return out;
}

PlasticCoating compute_plastic_coating(double alpha, double eta) {
    PlasticCoating c;
    static_cast<CoatingIntegrals&>(c) =
        plastic_grid::contains(alpha, eta) ? plastic_grid::interpolate(alpha, eta) : integrate_coating<24>(alpha, eta);
    c.alpha = alpha;
    c.eta = eta;
    for (int b = 0; b < PlasticCoating::kAmbientBins; ++b) {
        const double lo = double(b) / PlasticCoating::kAmbientBins, hi = double(b + 1) / PlasticCoating::kAmbientBins;
        c.ambient_transmittance[b] = integrate_t_mu(c.transmittance, lo, hi) / (0.5 * (hi * hi - lo * lo));
    }
    return c;
}

std::shared_ptr<const PlasticCoating> plastic_coating(double alpha, double eta) {
    static std::mutex mutex;
    static std::deque<std::shared_ptr<const PlasticCoating>> recent;  // newest first
    constexpr std::size_t kRemembered = 64;
    {
        const std::lock_guard lock(mutex);
        for (const auto& c : recent)
            if (c->alpha == alpha && c->eta == eta) return c;
    }
    auto c = std::make_shared<const PlasticCoating>(compute_plastic_coating(alpha, eta));
    const std::lock_guard lock(mutex);
    recent.push_front(c);
    if (recent.size() > kRemembered) recent.pop_back();
    return c;
}

Rgb plastic_eval(const Vec3& wi, const Vec3& wo, const Vec3& n, const PlasticMaterial& m, const PlasticCoating& c) {
    const double cos_i = dot(n, wi), cos_o = dot(n, wo);
    if (cos_i <= 0 || cos_o <= 0) return {};
    // microfacet_reflection is f (without the cosine): times cos_o, Mitsuba's F D G / (4 cos_i).
    const double specular = m.ks * microfacet_reflection(wi, wo, n, m.alpha, m.eta) * cos_o;
    const double diffuse = c.t(cos_i) * c.t(cos_o) * cos_o / (kPi * m.eta * m.eta);
    return c.base(m) * diffuse + Rgb(specular, specular, specular);
}

Rgb shade_plastic(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                  const PlasticMaterial& m, const PlasticCoating& c, int ambient_rays) {
    const Vec3& n = hit.normal;
    const double cos_i = dot(n, to_eye);
    if (cos_i <= 0) return {};
    const Rgb base = c.base(m);
    const double t_i = c.t(cos_i), diffuse_scale = 1 / (kPi * m.eta * m.eta);
    Rgb out;
    for (const Light& light : scene.lights) {
        const Incidence inc = incidence(light, hit.position);
        const double cos_o = dot(n, inc.to_light);
        if (cos_o <= 0 || !visible(rays, hit, inc)) continue;
        out += inc.intensity * plastic_eval(to_eye, inc.to_light, n, m, c);
    }
    if (!scene.ambient.is_black()) {
        const AmbientGeometry g = ambient_geometry(scene, rays, hit, to_eye, ambient_rays);
        double cosine = 0;
        for (int b = 0; b < PlasticCoating::kAmbientBins; ++b) cosine += g.cosine[b] * c.ambient_transmittance[b];
        const double specular = m.ks * c.e(cos_i) * g.mirror_visible;
        out += scene.ambient * (base * (t_i * diffuse_scale * cosine) + Rgb(specular, specular, specular));
    }
    return out;
}

void PlasticTerms::Pairs::resize(std::size_t n) {
    for (auto* v : {&weight, &cos_i, &cos_o, &sin2_h, &i_dot_h}) v->resize(n);
}

void PlasticTerms::Pairs::set(std::size_t j, double w, double ci, double co, double sin2, double i_h) {
    weight[j] = float(w);
    cos_i[j] = float(ci);
    cos_o[j] = float(co);
    sin2_h[j] = float(sin2);
    i_dot_h[j] = float(i_h);
}

void PlasticTerms::Pairs::set_unlit(std::size_t j, double eye_cosine) { set(j, 0, eye_cosine, 1, 0, 1); }

namespace plastic_kernels {

MATFIT_TARGET_CLONES
void lerp_table_portable(const float* __restrict t, const float* __restrict d, const float* __restrict c, std::size_t n,
                         float* __restrict out) {
    const float last = float(PlasticCoating::kTable - 1);
    for (std::size_t j = 0; j < n; ++j) {
        const float x = c[j] * last;
        const int k = std::min(static_cast<int>(x), PlasticCoating::kTable - 2);
        out[j] = std::fma(x - static_cast<float>(k), d[k], t[k]);
    }
}
#ifdef MATFIT_AVX512_KERNELS
[[gnu::target("avx512f")]] static void lerp_table_avx512(const float* __restrict t, const float* __restrict d,
                                                         const float* __restrict c, std::size_t n,
                                                         float* __restrict out) {
    static_assert(PlasticCoating::kTable == 64);
    const __m512 t0 = _mm512_loadu_ps(t), t1 = _mm512_loadu_ps(t + 16), t2 = _mm512_loadu_ps(t + 32),
                 t3 = _mm512_loadu_ps(t + 48);
    const __m512 d0 = _mm512_loadu_ps(d), d1 = _mm512_loadu_ps(d + 16), d2 = _mm512_loadu_ps(d + 32),
                 d3 = _mm512_loadu_ps(d + 48);
    const __m512 last = _mm512_set1_ps(float(PlasticCoating::kTable - 1));
    const __m512i k_max = _mm512_set1_epi32(PlasticCoating::kTable - 2), bit5 = _mm512_set1_epi32(32);
    std::size_t j = 0;
    for (; j + 16 <= n; j += 16) {
        const __m512 x = _mm512_mul_ps(_mm512_loadu_ps(c + j), last);
        // (the maskz forms with every lane set: GCC 12 warns about the plain ones' undefined sources)
        const __m512i k = _mm512_maskz_min_epi32(0xffff, _mm512_maskz_cvttps_epi32(0xffff, x), k_max);
        const __m512 f = _mm512_sub_ps(x, _mm512_maskz_cvtepi32_ps(0xffff, k));
        // entries 0-31 and 32-63 by the low five bits, then one or the other by bit 5
        const __mmask16 high = _mm512_test_epi32_mask(k, bit5);
        const __m512 tk =
            _mm512_mask_blend_ps(high, _mm512_permutex2var_ps(t0, k, t1), _mm512_permutex2var_ps(t2, k, t3));
        const __m512 dk =
            _mm512_mask_blend_ps(high, _mm512_permutex2var_ps(d0, k, d1), _mm512_permutex2var_ps(d2, k, d3));
        _mm512_storeu_ps(out + j, _mm512_fmadd_ps(f, dk, tk));
    }
    lerp_table_portable(t, d, c + j, n - j, out + j);
}
#endif
void lerp_table(const float* t, const float* d, const float* c, std::size_t n, float* out) {
#ifdef MATFIT_AVX512_KERNELS
    static const bool avx512 = __builtin_cpu_supports("avx512f");
    if (avx512) return lerp_table_avx512(t, d, c, n, out);
#endif
    lerp_table_portable(t, d, c, n, out);
}

}  // namespace plastic_kernels

namespace {

// The falloff a light's incident intensity at a point carries on top of its colour (lighting.h's
// light_colour), I_l = colour * falloff (lighting.h's incidence).
double light_falloff(const Light& light, const Incidence& inc) {
    return std::holds_alternative<PointLight>(light) ? 1.0 / (inc.distance * inc.distance) : 1.0;
}

}  // namespace

PlasticTerms::PlasticTerms(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels, int spp,
                           bool ambient, int ambient_rays) {
    const int n_samples = std::max(1, spp);
    const double w = 1.0 / n_samples;
    const std::size_t n = pixels.size();
    const CameraFrame frame = camera_frame(scene.camera);
    m_slots = static_cast<std::size_t>(n_samples) * scene.lights.size();
    m_lights = scene.lights.size();
    m_pairs.resize(n * m_slots);  // slot-major: pixel k's pair (sample s, light l) at (s * lights + l) * n + k
    // Lights of one chromaticity (the usual case): each pair's weight carries its light's
    // magnitude (the sum of its channels), and a pixel's sums are scalars.
    m_chroma = shared_chromaticity(scene);
    std::vector<double> magnitude;
    for (const Light& light : scene.lights) {
        const Rgb c = light_colour(light);
        magnitude.push_back(m_chroma ? c.r + c.g + c.b : 1.0);
    }
    if (!m_chroma)
        for (std::size_t slot = 0; slot < m_slots; ++slot) {
            const Rgb c = light_colour(scene.lights[slot % m_lights]);
            m_slot_colour.insert(m_slot_colour.end(), {float(c.r), float(c.g), float(c.b)});
        }
    m_coverage.assign(n, 0.0);
    std::vector<std::vector<AmbientSample>> local_ambient(ambient ? n : 0);
    parallel_for(
        n,
        [&](std::size_t k) {
            const std::uint32_t idx = pixels[k];
            const int x = static_cast<int>(idx % scene.camera.width), y = static_cast<int>(idx / scene.camera.width);
            for (int s = 0; s < n_samples; ++s) {
                auto pair = [&](std::size_t l) { return (static_cast<std::size_t>(s) * m_lights + l) * n + k; };
                double dx, dy;
                pixel_sample(s, n_samples, dx, dy);
                const Ray ray = camera_ray(scene.camera, frame, x + dx, y + dy);
                const auto hit = rays.intersect(ray);
                if (!hit) {
                    for (std::size_t l = 0; l < m_lights; ++l) m_pairs.set_unlit(pair(l), 1);
                    continue;
                }
                m_coverage[k] += w;
                const Vec3 to_eye = -ray.direction;
                const double cos_i = dot(hit->normal, to_eye);
                for (std::size_t l = 0; l < m_lights; ++l) {
                    const Light& light = scene.lights[l];
                    const Incidence inc = incidence(light, hit->position);
                    const double cos_o = dot(hit->normal, inc.to_light);
                    if (cos_i <= 0 || cos_o <= 0 || !visible(rays, *hit, inc)) {
                        // the sample's cos_i all the same: shade() looks t(cos_i) up once a sample
                        m_pairs.set_unlit(pair(l), cos_i > 0 ? cos_i : 1);
                        continue;
                    }
                    const Vec3 h = normalize(to_eye + inc.to_light);
                    // sin^2 from the cross product: full precision for a half vector near the normal
                    m_pairs.set(pair(l), w * light_falloff(light, inc) * magnitude[l], cos_i, cos_o,
                                length_squared(cross(h, hit->normal)), dot(to_eye, h));
                }
                if (ambient && cos_i > 0) {
                    const AmbientGeometry g = ambient_geometry(scene, rays, *hit, to_eye, ambient_rays);
                    AmbientSample a{float(w), float(cos_i), float(g.mirror_visible), {}};
                    for (int b = 0; b < PlasticCoating::kAmbientBins; ++b) a.cosine[b] = float(g.cosine[b]);
                    local_ambient[k].push_back(a);
                }
            }
        },
        16);
    if (ambient) m_ambient_begin.resize(n + 1);
    for (std::size_t k = 0; k < local_ambient.size(); ++k) {
        m_ambient_begin[k] = static_cast<std::uint32_t>(m_ambient.size());
        m_ambient.insert(m_ambient.end(), local_ambient[k].begin(), local_ambient[k].end());
    }
    if (ambient) m_ambient_begin[n] = static_cast<std::uint32_t>(m_ambient.size());
}

std::size_t PlasticTerms::bytes() const {
    return m_pairs.size() * 5 * sizeof(float) + m_ambient.size() * sizeof(AmbientSample) +
           m_ambient_begin.size() * sizeof(std::uint32_t) + m_coverage.size() * sizeof(double);
}

namespace {

// The eye's factor of the masking in shade_pairs, m_i = c_i + q_i with q_i = sqrt(c_i^2 + a^2 (1 -
// c_i^2)), for n cosines: once a sample, its lights sharing it.
MATFIT_TARGET_CLONES
void eye_masking(const float* __restrict ci, std::size_t n, float alpha, float* __restrict out) {
    const float a2 = alpha * alpha;
    for (std::size_t k = 0; k < n; ++k) {
        const float c_i = ci[k];
        const float q_i = std::sqrt(c_i * c_i + a2 * std::max(0.0f, 1 - c_i * c_i));
        out[k] = c_i + q_i;
    }
}

// Per pair j in [j0, j1): the coating's reflection F D G1 G1 / (4 cos_i) into spec[j - j0] and
// the base's t(cos_i) t(cos_o) cos_o into diff[j - j0] (t_i, t_o: the table at the pairs' cosines,
// lerp_table; t_i and m_i per pixel of the slot's sample), in single precision, branch-free. The
// forms of microfacet.h and bssrdf.h's exact Fresnel: D = 1 / (pi a^2 (sin^2/a^2 + cos^2)^2),
// G1 = 2 / (1 + sqrt(1 + a^2 tan^2)); F from cos_t = sqrt(1 - (1 - c^2) / eta^2) (no total
// internal reflection from outside).
MATFIT_TARGET_CLONES
void shade_pairs(const PlasticTerms::Pairs& q, std::size_t j0, std::size_t j1, float alpha, float eta,
                 const float* __restrict t_i, const float* __restrict m_i, const float* __restrict t_o,
                 float* __restrict spec, float* __restrict diff) {
    const float* __restrict weight = q.weight.data();
    const float a2 = alpha * alpha, inv_a2 = 1 / a2, inv_pi_a2 = 1 / (3.14159265358979f * a2);
    const float inv_eta2 = 1 / (eta * eta);
    const float* __restrict sin2 = q.sin2_h.data();
    const float* __restrict co = q.cos_o.data();
    const float* __restrict ih = q.i_dot_h.data();
    for (std::size_t j = j0; j < j1; ++j) {
        // The same product with one division (divisions and square roots bounded the loop):
        // G1(c) = 2 / (1 + sqrt(1 + a^2 tan^2)) = 2 c / (c + sqrt(c^2 + a^2 (1 - c^2))), so
        // D G1_i G1_o / (4 c_i) = c_o / (pi a^2 dt^2 (c_i + q_i) (c_o + q_o)) (m_i = c_i + q_i), and
        // F = (rs^2 + rp^2) / 2 = (Ns Dp^2 + Np Ds^2) / (2 Ds^2 Dp^2) with rs = (c - eta cos_t) / Ds,
        // Ds = c + eta cos_t, rp = (eta c - cos_t) / Dp, Dp = eta c + cos_t.
        const float s2 = sin2[j], dt = s2 * inv_a2 + (1 - s2);
        const float c_o = co[j];
        const float q_o = std::sqrt(c_o * c_o + a2 * std::max(0.0f, 1 - c_o * c_o));
        const float c = ih[j], cos_t = std::sqrt(1 - (1 - c * c) * inv_eta2);
        const float ns = c - eta * cos_t, ds = c + eta * cos_t, np = eta * c - cos_t, dp = eta * c + cos_t;
        const float ds2 = ds * ds, dp2 = dp * dp;
        const float num = 0.5f * (ns * ns * dp2 + np * np * ds2) * inv_pi_a2 * c_o;
        const float den = ds2 * dp2 * (dt * dt) * (m_i[j - j0] * (c_o + q_o));
        spec[j - j0] = weight[j] * (num / den);
        diff[j - j0] = weight[j] * (t_i[j - j0] * t_o[j - j0] * c_o);
    }
}

// Per pixel k of a block, the sums over its S pairs of its weighted spec and diff (the pair kernel
// multiplied the weights in; slot-major, pair l of pixel k at l * count + k, so the sums add down
// and vectorise), combined into its radiance ks spec + kd' diff / (pi eta^2) (`scale` = kd' / (pi
// eta^2) per channel), in single precision (a pixel's few pairs, within 1e-7 relative).
// Lights of several colours: the sums per channel with the slot's light colour. Every light of one
// chromaticity (`chroma`, its magnitudes in the weights): two scalar sums, then per channel chroma
// (ks spec + scale diff).
template <int S, bool kOneChroma>
[[gnu::always_inline]] inline void sum_pairs(const float* __restrict colour, const double* chroma,
                                             const float* __restrict sp, const float* __restrict df, std::size_t count,
                                             int slots, double ks, const double* scale, Rgb* __restrict out) {
    const int n = S > 0 ? S : slots;
    for (std::size_t k = 0; k < count; ++k) {
        if constexpr (kOneChroma) {
            float s = 0, d = 0;
            for (int l = 0; l < n; ++l) {
                s += sp[static_cast<std::size_t>(l) * count + k];
                d += df[static_cast<std::size_t>(l) * count + k];
            }
            out[k] = Rgb(chroma[0] * ks * s + chroma[0] * scale[0] * d, chroma[1] * ks * s + chroma[1] * scale[1] * d,
                         chroma[2] * ks * s + chroma[2] * scale[2] * d);
        } else {
            float s[3] = {0, 0, 0}, d[3] = {0, 0, 0};
            for (int l = 0; l < n; ++l) {
                const std::size_t j = static_cast<std::size_t>(l) * count + k;
                for (int c = 0; c < 3; ++c) {
                    s[c] += colour[3 * l + c] * sp[j];
                    d[c] += colour[3 * l + c] * df[j];
                }
            }
            out[k] = Rgb(s[0] * ks + scale[0] * d[0], s[1] * ks + scale[1] * d[1], s[2] * ks + scale[2] * d[2]);
        }
    }
}

// Every pixel of a block, the pair count a constant for the usual ones (inlined into each clone).
template <bool kOneChroma>
[[gnu::always_inline]] inline void sum_slots(const float* colour, const double* chroma, const float* sp,
                                             const float* df, std::size_t count, int slots, double ks,
                                             const double* scale, Rgb* out) {
    // clang-format off
    switch (slots) {
        case 1: sum_pairs<1, kOneChroma>(colour, chroma, sp, df, count, slots, ks, scale, out); break;
        case 2: sum_pairs<2, kOneChroma>(colour, chroma, sp, df, count, slots, ks, scale, out); break;
        case 3: sum_pairs<3, kOneChroma>(colour, chroma, sp, df, count, slots, ks, scale, out); break;
        case 4: sum_pairs<4, kOneChroma>(colour, chroma, sp, df, count, slots, ks, scale, out); break;
        default: sum_pairs<0, kOneChroma>(colour, chroma, sp, df, count, slots, ks, scale, out); break;
    }
    // clang-format on
}

// `chroma` null: per-channel sums with the slots' colours.
MATFIT_TARGET_CLONES
void sum_block(const float* colour, const double* chroma, const float* sp, const float* df, std::size_t count,
               int slots, double ks, const double* scale, Rgb* out) {
    if (chroma)
        sum_slots<true>(colour, chroma, sp, df, count, slots, ks, scale, out);
    else
        sum_slots<false>(colour, chroma, sp, df, count, slots, ks, scale, out);
}

}  // namespace

void PlasticTerms::shade(std::size_t begin, std::span<Rgb> out, const PlasticMaterial& m, const PlasticCoating& c,
                         const Rgb& ambient) const {
    const Rgb base = c.base(m);
    const double diffuse_scale = 1 / (kPi * m.eta * m.eta);
    const bool with_ambient = !ambient.is_black();
    if (with_ambient && m_ambient_begin.empty())
        throw InternalError("PlasticTerms: ambient light, but the terms were built without it");
    float t_table[PlasticCoating::kTable], slope[PlasticCoating::kTable];
    for (int i = 0; i < PlasticCoating::kTable; ++i) t_table[i] = static_cast<float>(c.transmittance[i]);
    for (int i = 0; i + 1 < PlasticCoating::kTable; ++i) slope[i] = t_table[i + 1] - t_table[i];
    slope[PlasticCoating::kTable - 1] = 0;  // never read: k <= 62
    // Slot by slot (the pairs are slot-major): t(cos_i) once a sample (its lights share cos_i),
    // t(cos_o) and the pair kernel per slot, into [slot][pixel] arrays that sum_block adds down.
    const std::size_t count = out.size(), n_pixels = size();
    thread_local std::vector<float> spec, diff, t_i, m_i, t_o;
    for (auto* v : {&spec, &diff}) v->resize(m_slots * count);
    for (auto* v : {&t_i, &m_i, &t_o}) v->resize(count);
    const float alpha = static_cast<float>(m.alpha);
    for (std::size_t slot = 0; slot < m_slots; ++slot) {
        const std::size_t j0 = slot * n_pixels + begin;
        if (slot % m_lights == 0) {
            plastic_kernels::lerp_table(t_table, slope, m_pairs.cos_i.data() + j0, count, t_i.data());
            eye_masking(m_pairs.cos_i.data() + j0, count, alpha, m_i.data());
        }
        plastic_kernels::lerp_table(t_table, slope, m_pairs.cos_o.data() + j0, count, t_o.data());
        shade_pairs(m_pairs, j0, j0 + count, alpha, static_cast<float>(m.eta), t_i.data(), m_i.data(), t_o.data(),
                    spec.data() + slot * count, diff.data() + slot * count);
    }
    const double scale[3] = {base.r * diffuse_scale, base.g * diffuse_scale, base.b * diffuse_scale};
    const Rgb ch = m_chroma.value_or(Rgb());
    const double chroma[3] = {ch.r, ch.g, ch.b};
    sum_block(m_slot_colour.data(), m_chroma ? chroma : nullptr, spec.data(), diff.data(), out.size(),
              static_cast<int>(m_slots), m.ks, scale, out.data());
    if (!with_ambient) return;
    for (std::size_t k = 0; k < out.size(); ++k) {
        const std::size_t p = begin + k;
        double a_diff = 0, a_spec = 0;
        for (std::uint32_t j = m_ambient_begin[p]; j < m_ambient_begin[p + 1]; ++j) {
            const AmbientSample& a = m_ambient[j];
            double cosine = 0;
            for (int b = 0; b < PlasticCoating::kAmbientBins; ++b) cosine += a.cosine[b] * c.ambient_transmittance[b];
            a_diff += a.weight * c.t(a.cos_i) * cosine;
            a_spec += a.weight * c.e(a.cos_i) * a.mirror_visible;
        }
        out[k] += ambient * (base * (a_diff * diffuse_scale) + Rgb(1, 1, 1) * (a_spec * m.ks));
    }
}

}  // namespace matfit
