#include "matfit/render/plastic.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <deque>
#include <mutex>

#include "matfit/core/error.h"
#include "matfit/core/parallel.h"
#include "matfit/core/rng.h"
#include "matfit/render/lighting.h"
#include "matfit/render/microfacet.h"

namespace matfit {
namespace {

// The quadrature over the disk of visible normals: Gauss-Legendre in s with the radius r = 1 - (1 -
// s)^2 (which makes the hemisphere's sqrt(1 - r^2) at the rim smooth), the midpoint rule in the
// angle over the half disk t1 >= 0 (the integrands are even in t1: wi lies in the xz plane).
// Against a brute-force sum over normals: t within 3e-5, Fdr_int within 1.1e-3 at 24 nodes
// (docs/models.md; tests/render/plastic_test.cpp).
constexpr int kRadiusNodes = 24;
constexpr int kAngleNodes = 24;

// Gauss-Legendre nodes and weights on [0, 1] (Newton on the Legendre recurrence).
struct GaussLegendre {
    std::array<double, kRadiusNodes> x{}, w{};
    GaussLegendre() {
        const int n = kRadiusNodes;
        for (int i = 0; i < n; ++i) {
            double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1, p1 = z;
                for (int k = 2; k <= n; ++k) {
                    const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n * (z * p1 - p0) / (z * z - 1);
                const double dz = p1 / dp;
                z -= dz;
                if (std::fabs(dz) < 1e-15) break;
            }
            x[i] = 0.5 * (1 - z);
            w[i] = 1 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
        }
    }
};

// A GGX normal visible from wi (Heitz 2018, "Sampling the GGX distribution of visible normals",
// JCGT 7(4), listing 1) for the point (t1, t2) of the unit disk: the visible normals' density is
// uniform over the disk, so that averaging over the disk integrates against D_wi(m) =
// G1(wi, m) max(0, wi.m) D(m) / cos theta_i.
Vec3 visible_normal(const Vec3& wi, double alpha, double t1, double t2) {
    const Vec3 vh = normalize(Vec3(alpha * wi.x, alpha * wi.y, wi.z));
    const double len2 = vh.x * vh.x + vh.y * vh.y;
    const Vec3 b1 = len2 > 0 ? Vec3(-vh.y, vh.x, 0) / std::sqrt(len2) : Vec3(1, 0, 0);
    const Vec3 b2 = cross(vh, b1);
    const double s = 0.5 * (1 + vh.z);
    t2 = (1 - s) * std::sqrt(std::max(0.0, 1 - t1 * t1)) + s * t2;
    const Vec3 nh = t1 * b1 + t2 * b2 + std::sqrt(std::max(0.0, 1 - t1 * t1 - t2 * t2)) * vh;
    return normalize(Vec3(alpha * nh.x, alpha * nh.y, std::max(0.0, nh.z)));
}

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

double tan2(double cos_t) { return std::max(0.0, 1 - cos_t * cos_t) / (cos_t * cos_t); }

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
    static const GaussLegendre gl;
    static const struct Angles {
        std::array<double, kAngleNodes> cos{}, sin{};
        Angles() {
            for (int b = 0; b < kAngleNodes; ++b) {
                const double phi = kPi * ((b + 0.5) / kAngleNodes - 0.5);  // t1 = r cos phi >= 0
                cos[b] = std::cos(phi);
                sin[b] = std::sin(phi);
            }
        }
    } angles;
    PlasticCoating c;
    c.alpha = alpha;
    c.eta = eta;
    const double inv_eta = 1 / eta;
    double internal_sum = 0;
    for (int j = 0; j < PlasticCoating::kTable; ++j) {
        const double mu = std::max(1e-6, double(j) / (PlasticCoating::kTable - 1));
        const Vec3 wi{std::sqrt(1 - mu * mu), 0, mu};
        double t = 0, r_out = 0, r_in = 0;
        for (int a = 0; a < kRadiusNodes; ++a) {
            const double r = 1 - (1 - gl.x[a]) * (1 - gl.x[a]);
            // (1/pi) r dr dphi over the whole disk, dr = 2 (1 - s) ds, the half disk counted twice
            const double wr = gl.w[a] * 2 * (1 - gl.x[a]) * r * 2.0 / kAngleNodes;
            for (int b = 0; b < kAngleNodes; ++b) {
                const Vec3 m = visible_normal(wi, alpha, r * angles.cos[b], r * angles.sin[b]);
                const double c_im = dot(wi, m);
                const double f_out = fresnel_fr(eta, c_im);
                // Reflection about m, seen from outside (eta) and from inside (1 / eta, total internal
                // reflection beyond the critical angle); masked by G1 along the reflected direction.
                const Vec3 wr_dir = 2 * c_im * m - wi;
                if (wr_dir.z > 0) {
                    const double g1 = ggx_smith_g1(wr_dir.z, c_im, alpha);
                    r_out += wr * f_out * g1;
                    r_in += wr * fresnel_reflectance(c_im, eta, 1.0) * g1;
                }
                // Refraction into the coating (Snell), masked by G1 along the refracted direction.
                const double cos_t2 = 1 - (1 - c_im * c_im) * inv_eta * inv_eta;
                if (cos_t2 > 0) {
                    const Vec3 wt = -inv_eta * wi + (inv_eta * c_im - std::sqrt(cos_t2)) * m;
                    if (wt.z < 0) t += wr * (1 - f_out) * ggx_smith_g1(wt.z, dot(wt, m), alpha);
                }
            }
        }
        c.transmittance[j] = t;
        c.reflectance[j] = r_out;
        internal_sum += r_in * mu;
    }
    // Mitsuba 3: m_internal_reflectance = 2 mean(eval_reflectance(distr, wi, 1 / eta) * mu) over the
    // same 64 cosines (an estimate of 2 int R_int(mu) mu dmu; docs/models.md gives its bias).
    c.internal_reflectance = 2 * internal_sum / PlasticCoating::kTable;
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

AmbientGeometry ambient_geometry(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                                 int ray_count) {
    constexpr int kBins = PlasticCoating::kAmbientBins;
    AmbientGeometry g;
    for (int b = 0; b < kBins; ++b) g.cosine[b] = kPi * double((b + 1) * (b + 1) - b * b) / (kBins * kBins);
    if (hit.shape >= 0 && std::holds_alternative<NormalMap>(scene.shapes[static_cast<std::size_t>(hit.shape)]))
        return g;  // a normal map has no geometry to occlude with
    const Vec3& n = hit.normal;
    const Vec3 mirror = reflect(to_eye, n);
    g.mirror_visible = dot(mirror, hit.geometric_normal) > 0 &&
                       !rays.occluded(rays.offset_origin(hit, mirror), mirror, std::numeric_limits<double>::infinity());
    // A frame about the shading normal (Duff et al. 2017's branchless basis).
    const double sign = std::copysign(1.0, n.z), a = -1 / (sign + n.z), bxy = n.x * n.y * a;
    const Vec3 t1{1 + sign * n.x * n.x * a, sign * bxy, -sign * n.x}, t2{bxy, sign + n.y * n.y * a, -n.y};
    // The R2 pattern (lighting.h's pixel_sample) turned by a hash of the point.
    std::uint64_t bits[3];
    std::memcpy(&bits[0], &hit.position.x, 8);
    std::memcpy(&bits[1], &hit.position.y, 8);
    std::memcpy(&bits[2], &hit.position.z, 8);
    Rng rng(bits[0], bits[1], bits[2], 0xa3b1);
    const double u0 = rng.uniform(0, 1), v0 = rng.uniform(0, 1);
    const double share = kPi / ray_count;
    for (int k = 0; k < ray_count; ++k) {
        double u, v;
        pixel_sample(k, std::max(2, ray_count), u, v);
        u = std::fmod(u + u0, 1.0);
        v = std::fmod(v + v0, 1.0);
        // Cosine-distributed (Malley): cos = sqrt(1 - u); each ray stands for pi / N of int cos dw.
        const double cos_t = std::sqrt(1 - u), sin_t = std::sqrt(u), phi = 2 * kPi * v;
        const Vec3 dir = normalize(sin_t * std::cos(phi) * t1 + sin_t * std::sin(phi) * t2 + cos_t * n);
        if (dot(dir, hit.geometric_normal) > 0 &&
            !rays.occluded(rays.offset_origin(hit, dir), dir, std::numeric_limits<double>::infinity()))
            continue;
        // Occluded: remove its share from its bin (the exact unoccluded value stays where nothing is blocked).
        g.cosine[std::min(kBins - 1, static_cast<int>(cos_t * kBins))] -= share;
    }
    return g;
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

PlasticTerms::PlasticTerms(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels, int spp,
                           bool ambient, int ambient_rays) {
    const int n_samples = std::max(1, spp);
    const double w = 1.0 / n_samples;
    const std::size_t n = pixels.size();
    const CameraFrame frame = camera_frame(scene.camera);
    struct Local {
        double coverage = 0;
        std::vector<Pair> pairs;
        std::vector<AmbientSample> ambient;
    };
    std::vector<Local> local(n);
    parallel_for(
        n,
        [&](std::size_t k) {
            const std::uint32_t idx = pixels[k];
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
                const double cos_i = dot(hit->normal, to_eye);
                if (cos_i <= 0) continue;
                for (const Light& light : scene.lights) {
                    const Incidence inc = incidence(light, hit->position);
                    const double cos_o = dot(hit->normal, inc.to_light);
                    if (cos_o <= 0 || !visible(rays, *hit, inc)) continue;
                    const Vec3 h = normalize(to_eye + inc.to_light);
                    const Rgb iw = inc.intensity * w;
                    L.pairs.push_back({{float(iw.r), float(iw.g), float(iw.b)},
                                       float(cos_o),
                                       float(cos_i),
                                       float(length_squared(cross(h, hit->normal))),  // sin^2, to full precision
                                       float(tan2(cos_i)),
                                       float(tan2(cos_o)),
                                       float(dot(to_eye, h))});
                }
                if (ambient) {
                    const AmbientGeometry g = ambient_geometry(scene, rays, *hit, to_eye, ambient_rays);
                    AmbientSample a{float(w), float(cos_i), float(g.mirror_visible), {}};
                    for (int b = 0; b < PlasticCoating::kAmbientBins; ++b) a.cosine[b] = float(g.cosine[b]);
                    L.ambient.push_back(a);
                }
            }
        },
        16);
    m_coverage.resize(n);
    m_pair_begin.resize(n + 1);
    if (ambient) m_ambient_begin.resize(n + 1);
    for (std::size_t k = 0; k < n; ++k) {
        m_coverage[k] = local[k].coverage;
        m_pair_begin[k] = static_cast<std::uint32_t>(m_pairs.size());
        m_pairs.insert(m_pairs.end(), local[k].pairs.begin(), local[k].pairs.end());
        if (ambient) {
            m_ambient_begin[k] = static_cast<std::uint32_t>(m_ambient.size());
            m_ambient.insert(m_ambient.end(), local[k].ambient.begin(), local[k].ambient.end());
        }
    }
    m_pair_begin[n] = static_cast<std::uint32_t>(m_pairs.size());
    if (ambient) m_ambient_begin[n] = static_cast<std::uint32_t>(m_ambient.size());
}

std::size_t PlasticTerms::bytes() const {
    return m_pairs.size() * sizeof(Pair) + m_ambient.size() * sizeof(AmbientSample) +
           (m_pair_begin.size() + m_ambient_begin.size()) * sizeof(std::uint32_t) + m_coverage.size() * sizeof(double);
}

void PlasticTerms::shade(std::size_t begin, std::span<Rgb> out, const PlasticMaterial& m, const PlasticCoating& c,
                         const Rgb& ambient) const {
    const Rgb base = c.base(m);
    const double diffuse_scale = 1 / (kPi * m.eta * m.eta), alpha = m.alpha;
    const bool with_ambient = !ambient.is_black();
    if (with_ambient && m_ambient_begin.empty())
        throw InternalError("PlasticTerms: ambient light, but the terms were built without it");
    const double a2 = alpha * alpha;
    for (std::size_t k = 0; k < out.size(); ++k) {
        const std::size_t p = begin + k;
        Rgb spec, diff;
        for (std::uint32_t j = m_pair_begin[p]; j < m_pair_begin[p + 1]; ++j) {
            const Pair& q = m_pairs[j];
            // F D G1 G1 / (4 cos_i) from the pair's scalars, the forms of microfacet.h: D = 1 / (pi a^2
            // (sin^2/a^2 + cos^2)^2), G1 = 2 / (1 + sqrt(1 + a^2 tan^2)); sines and tangents are kept
            // (not cosines) so that a sharp lobe keeps its precision.
            const double sin2 = q.sin2_h, dt = sin2 / a2 + (1 - sin2);
            const double d = 1 / (kPi * a2 * dt * dt);
            const double g = 4 / ((1 + std::sqrt(1 + a2 * q.tan2_i)) * (1 + std::sqrt(1 + a2 * q.tan2_o)));
            const double s = fresnel_fr(m.eta, q.i_dot_h) * d * g / (4 * q.cos_i);
            const double t = c.t(q.cos_i) * c.t(q.cos_o) * q.cos_o;
            for (int ch = 0; ch < 3; ++ch) {
                spec[ch] += q.weight[ch] * s;
                diff[ch] += q.weight[ch] * t;
            }
        }
        Rgb result = spec * m.ks + base * diff * diffuse_scale;
        if (with_ambient) {
            double a_diff = 0, a_spec = 0;
            for (std::uint32_t j = m_ambient_begin[p]; j < m_ambient_begin[p + 1]; ++j) {
                const AmbientSample& a = m_ambient[j];
                double cosine = 0;
                for (int b = 0; b < PlasticCoating::kAmbientBins; ++b) cosine += a.cosine[b] * c.ambient_transmittance[b];
                a_diff += a.weight * c.t(a.cos_i) * cosine;
                a_spec += a.weight * c.e(a.cos_i) * a.mirror_visible;
            }
            result += ambient * (base * (a_diff * diffuse_scale) + Rgb(1, 1, 1) * (a_spec * m.ks));
        }
        out[k] = result;
    }
}

}  // namespace matfit
