#include "matfit/render/dipole_cache.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <variant>

#include <Eigen/SVD>

#include "matfit/core/error.h"
#include "matfit/core/fast_math.h"
#include "matfit/core/parallel.h"
#include "matfit/render/bssrdf.h"
#include "matfit/render/irradiance.h"
#include "matfit/render/lighting.h"
#include "matfit/render/single_scatter.h"

namespace matfit {
namespace {

constexpr int kM = FresnelBasis::kSize;
// Per node: ds, the distance to the light's next node (0 at its last: the interval to the next
// light's first node adds nothing), h = s + s'_i, the phase cosine, and Ft(eta_j, cos theta_i)
// I_l(x_i) / I_l(x_o), times |I_l(x_o)| (the sum of its channels) when the lights share one
// chromaticity (then the lights of a record are integrated together).
constexpr int kSingleFields = 4;

// Single scattering kernels work on nodes padded to a multiple of 8 (the padding repeats the last
// node with ds = 0), so that every loop is whole vectors; the nodes of several lights are
// integrated in one call, at most kMaxNodes.
constexpr std::size_t kMaxNodes = 128;

// The single-scattering tables of two eta nodes interpolated with weights (u, t): per node ds, the
// path length h and the phase-Fresnel factor (Henyey-Greenstein times the stored factor), n nodes
// padded to n_pad. Straight-line float arithmetic: vectorised, and compiled for the baseline and
// for x86-64-v3 (AVX2 + FMA), the loader picking what the CPU runs (GCC target_clones), so the
// default build runs on any x86-64.
MATFIT_TARGET_CLONES
void single_nodes(const float* const* n0, const float* const* n1, std::size_t n, std::size_t n_pad, float u, float t,
                  float hg_a, float hg_b, float hg_norm, float* __restrict dk, float* __restrict hk, float* __restrict gk,
                  float* __restrict inv_dh) {
    const float *__restrict d0 = n0[0], *__restrict d1 = n1[0], *__restrict h0 = n0[1], *__restrict h1 = n1[1];
    const float *__restrict c0 = n0[2], *__restrict c1 = n1[2], *__restrict g0 = n0[3], *__restrict g1 = n1[3];
    for (std::size_t k = 0; k < n; ++k) {
        dk[k] = u * d0[k] + t * d1[k];
        hk[k] = u * h0[k] + t * h1[k];
        const float d = std::max(hg_a - hg_b * (u * c0[k] + t * c1[k]), 1e-12f);
        gk[k] = (u * g0[k] + t * g1[k]) * hg_norm / (d * std::sqrt(d));  // HG: (1 - g^2) / (4 pi d^1.5)
    }
    for (std::size_t k = n; k < n_pad + 1; ++k) {
        dk[k] = 0;
        hk[k] = hk[n - 1];
        gk[k] = gk[n - 1];
    }
    for (std::size_t k = 0; k < n_pad; ++k) inv_dh[k] = 1.0f / (hk[k + 1] - hk[k]);  // inf where equal: unused
}

// Per channel c, int g(s) exp(-sigma_t[c] h(s)) ds over the nodes, g and h linear between them
// (interval a from node a to a + 1, of length dk[a]):
// per interval ds int_0^1 (g_a + (g_b - g_a) u) exp(-sigma_t (h_a + (h_b - h_a) u)) du =
// ds (g_a phi1 + (g_b - g_a) phi2), phi1 = (e_a - e_b) / kappa, phi2 = (e_a - e_b (1 + kappa)) /
// kappa^2, kappa = sigma_t (h_b - h_a); their Taylor series below |kappa| = 0.1 (truncation below
// 1e-8). Nodes deeper than 40 mean free paths (exp < 5e-18) add nothing and are zeroed, not left
// denormal (slow); where only one end of an interval is zeroed the interval holds < 5e-18 anyway.
MATFIT_TARGET_CLONES
void single_integrals(const float* dk, const float* hk, const float* gk, const float* inv_dh, std::size_t n_pad,
                      const float* sigma_t, double* out) {
    for (int c = 0; c < 3; ++c) {
        const float st = sigma_t[c], inv_st = 1.0f / st;
        float ek[kMaxNodes + 1];
        for (std::size_t k = 0; k < n_pad; k += 8)
            for (std::size_t i = 0; i < 8; ++i) {
                const float x = st * hk[k + i];
                ek[k + i] = zero_if(x > 40, fast_expf(-x));
            }
        ek[n_pad] = ek[n_pad - 1];  // node n_pad - 1 is the last node or a copy of it
        float acc[8] = {};  // independent partial sums: vectorised without reassociating
        for (std::size_t k = 0; k < n_pad; k += 8)
            for (std::size_t i = 0; i < 8; ++i) {
                const std::size_t a = k + i;
                const float kappa = st * (hk[a + 1] - hk[a]), ea = ek[a], eb = ek[a + 1];
                const bool small = std::abs(kappa) < 0.1f;
                const float inv = inv_dh[a] * inv_st;  // 1 / kappa, used where |kappa| >= 0.1
                const float phi1 = small ? ea * (1 + kappa * (-0.5f + kappa * (1.f / 6 + kappa * (-1.f / 24 + kappa * (1.f / 120)))))
                                         : (ea - eb) * inv;
                const float phi2 = small ? ea * (0.5f + kappa * (-1.f / 3 + kappa * (1.f / 8 + kappa * (-1.f / 30 + kappa * (1.f / 144)))))
                                         : (ea - eb * (1 + kappa)) * inv * inv;
                acc[i] += dk[a] * (gk[a] * phi1 + (gk[a + 1] - gk[a]) * phi2);
            }
        double sum = 0;
        for (float x : acc) sum += x;
        out[c] = sum;
    }
}

// Multiple scattering with one chromaticity: sum_b k_c(r_b) sum_m f_m W_bm and sum_b k_c(r_b) A_b
// for the three channels over bins [first, B) (first a multiple of 8), W laid out [B / 8][M][8], k as [3][B]; eight independent accumulators
// per sum (vectorised without reassociating), cloned like the single-scattering kernels.
MATFIT_TARGET_CLONES
void multiple_mono(const float* we, const float* wa, const float* f, const float* kc, std::size_t first, std::size_t B,
                   double* s_e, double* s_area) {
    float acc[3][8] = {}, acc_area[3][8] = {};
    we += first * kM;
    for (std::size_t b = first; b < B; b += 8, we += 8 * kM) {
        float v[8] = {};
        for (int mi = 0; mi < kM; ++mi)
            for (int i = 0; i < 8; ++i) v[i] += f[mi] * we[mi * 8 + i];
        for (int c = 0; c < 3; ++c)
            for (int i = 0; i < 8; ++i) {
                acc[c][i] += kc[c * B + b + i] * v[i];
                acc_area[c][i] += kc[c * B + b + i] * wa[b + i];
            }
    }
    for (int c = 0; c < 3; ++c) {
        s_e[c] = s_area[c] = 0;
        for (int i = 0; i < 8; ++i) {
            s_e[c] += acc[c][i];
            s_area[c] += acc_area[c][i];
        }
    }
}

// Where a cut entry at squared distance d^2 (scene units^2) falls among the radius bins:
// t = ln(r / r0) / log_step = ln(d^2) / (2 log_step) + offset, r clamped below at r0.
struct CutBinning {
    float d2_min = 0;         // (r0 / unit_mm)^2
    float half_inv_step = 0;  // 1 / (2 log_step)
    float offset = 0;         // (ln unit_mm - ln r0) / log_step
    std::size_t bins = 0;     // B
};

// t for n squared distances, in place: branch-free (fast_logf: t off by < 1e-5 bins), so
// vectorised and cloned like the other kernels.
MATFIT_TARGET_CLONES
void cut_bin_positions(float* d2, std::size_t n, const CutBinning& bin) {
    const float t_max = static_cast<float>(bin.bins - 1);
    for (std::size_t k = 0; k < n; ++k) {
        const float x = std::min(std::max(d2[k], bin.d2_min), 1e38f);
        d2[k] = std::min(std::max(bin.half_inv_step * fast_logf(x) + bin.offset, 0.0f), t_max);
    }
}

// acc[i - 1 .. i + 1] += w(u) row for each entry (t, row), i the nearest bin kept inside [1, B - 2],
// u = t - i, w the quadratic Lagrange weights; in double. (GCC 12 vectorises the baseline clone
// with SSE2 and keeps the x86-64-v3 one scalar with FMA; either is bound by the rows' loads.)
template <std::size_t S>
inline void add_cut_rows(const float* t, const float* const* rows, std::size_t n, std::size_t bins, double* acc) {
    const int i_max = static_cast<int>(bins) - 2;
    for (std::size_t e = 0; e < n; ++e) {
        const int i = std::clamp(static_cast<int>(t[e] + 0.5f), 1, i_max);
        const double u = static_cast<double>(t[e]) - i;
        const double w[3] = {0.5 * u * (u - 1), 1 - u * u, 0.5 * u * (u + 1)};
        const float* __restrict row = rows[e];
        double* __restrict a = acc + static_cast<std::size_t>(i - 1) * S;
        for (int o = 0; o < 3; ++o)
            for (std::size_t j = 0; j < S; ++j) a[o * S + j] += w[o] * row[j];
    }
}
MATFIT_TARGET_CLONES
void add_cut_rows_8(const float* t, const float* const* rows, std::size_t n, std::size_t bins, double* acc) {
    add_cut_rows<8>(t, rows, n, bins, acc);
}
MATFIT_TARGET_CLONES
void add_cut_rows_16(const float* t, const float* const* rows, std::size_t n, std::size_t bins, double* acc) {
    add_cut_rows<16>(t, rows, n, bins, acc);
}

// One shading point's fixed cut binned onto the radii: each entry's row (S floats: dA I_l c V_m(c),
// then dA, then zeros) is added to bins i - 1, i, i + 1 (i the nearest bin, kept inside [1, B - 2])
// with quadratic Lagrange weights in t, so sum_k w_k f(r_k) ~ sum_b W_b f(r_b) to third order in the
// bin width. acc: B x S, zeroed by the caller. In three passes: the descent collects the entries,
// then their bin positions are computed together, then added (the descent's branches would
// otherwise stall on each logarithm).
template <std::size_t S>
void bin_cut(const IrradianceOctree& tree, const Vec3& x, double max_solid_angle, const float* point_rows,
             const float* node_rows, const CutBinning& bin, std::vector<float>& t, std::vector<const float*>& rows,
             double* acc) {
    t.clear();
    rows.clear();
    tree.visit_cut(
        x, max_solid_angle, [](const IrradianceOctree::Node& n) -> const Vec3& { return n.area_centroid; },
        [&](std::uint32_t n, double d2) {
            t.push_back(static_cast<float>(d2));
            rows.push_back(node_rows + n * S);
            __builtin_prefetch(rows.back());  // read in the last pass
        },
        [&](std::uint32_t k, double d2) {
            t.push_back(static_cast<float>(d2));
            rows.push_back(point_rows + k * S);
            __builtin_prefetch(rows.back());
        });
    cut_bin_positions(t.data(), t.size(), bin);
    if constexpr (S == 8) add_cut_rows_8(t.data(), rows.data(), t.size(), bin.bins, acc);
    else add_cut_rows_16(t.data(), rows.data(), t.size(), bin.bins, acc);
}

}  // namespace

struct DipoleCandidate {
    std::array<double, kM> f{};            // a_m(eta): Ft(eta, c) ~ sum_m a_m V_m(c) (Ft = 1: diffuse entry)
    std::array<float, kM> f32{};
    std::vector<float> k;                  // 3 x B: min(Rd_c(r_b), cap)
    std::vector<float> g;                  // B x M x 3: k * f
    Rgb rd_total;
    double exit_scale = 0;
    double alpha = 1;
    int j0 = 0;
    double t = 0;                          // eta = (1 - t) eta_j0 + t eta_j0+1
};

FresnelBasis::FresnelBasis(double eta_min, double eta_max) : m_v(static_cast<std::size_t>(kCosines) * kSize) {
    constexpr int kEtas = 33;
    Eigen::MatrixXd a(kEtas, kCosines);
    for (int i = 0; i < kEtas; ++i) {
        const double eta = eta_min + (eta_max - eta_min) * i / (kEtas - 1);
        for (int j = 0; j < kCosines; ++j) a(i, j) = fresnel_ft(eta, static_cast<double>(j) / (kCosines - 1));
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinV);
    for (int j = 0; j < kCosines; ++j)
        for (int m = 0; m < kSize; ++m) m_v[static_cast<std::size_t>(j) * kSize + m] = svd.matrixV()(j, m);
}

void FresnelBasis::add(double c, double w, double* out) const {
    const double x = std::clamp(c, 0.0, 1.0) * (kCosines - 1);
    const int j = std::min(kCosines - 2, static_cast<int>(x));
    const double u = x - j;
    const double* v0 = &m_v[static_cast<std::size_t>(j) * kSize];
    for (int m = 0; m < kSize; ++m) out[m] += w * ((1 - u) * v0[m] + u * v0[kSize + m]);
}

std::array<double, FresnelBasis::kSize> FresnelBasis::coefficients(double eta, bool diffuse_entry) const {
    std::array<double, kSize> a{};
    for (int j = 0; j < kCosines; ++j) {
        const double ft = diffuse_entry ? 1.0 : fresnel_ft(eta, static_cast<double>(j) / (kCosines - 1));
        for (int m = 0; m < kSize; ++m) a[m] += ft * m_v[static_cast<std::size_t>(j) * kSize + m];
    }
    return a;
}

DipoleCache::DipoleCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels,
                         int samples_per_pixel, const DipoleOptions& options, const DipoleCacheOptions& opt)
    : m_opt(opt), m_fresnel(opt.eta_min, opt.eta_max) {
    MATFIT_CHECK(opt.eta_min >= 1.0 && opt.eta_max >= opt.eta_min);
    MATFIT_CHECK(opt.radius_bins >= 8 && opt.radius_bins % 8 == 0 && opt.distance_nodes >= 1 && opt.eta_nodes >= 1);
    const double mm = scene.unit_mm, mm2 = mm * mm;
    m_lights = scene.lights.size();
    m_bins = opt.radius_bins;
    m_eta_nodes = opt.eta_max > opt.eta_min ? std::max(2, opt.eta_nodes) : 1;
    m_dist_nodes = opt.distance_nodes + 1;
    // One point set for every candidate: the spacing cannot follow the material, so it is the
    // maximum; the near-field cap and the control variate keep opaque media accurate (docs/models.md).
    m_spacing_mm = options.spacing_mm > 0 ? options.spacing_mm : options.max_spacing_mm;
    const IrradiancePoints pts = sample_irradiance_points(scene, rays, m_spacing_mm / mm, options.max_points);
    const IrradianceOctree tree(pts);
    const double diag_mm = std::max(scene_bounds(scene).diagonal() * mm, 1e-6);
    m_r0_mm = 0.05 * m_spacing_mm;
    m_log_step = std::log(std::max(diag_mm * 1.01, 10 * m_r0_mm) / m_r0_mm) / (m_bins - 1);

    const auto& order = tree.order();
    // Lights of one chromaticity (the usual case) let the colour factor out of the binned
    // irradiance: a third of the table to store and to stream per candidate.
    m_colours = 1;
    {
        Rgb first;
        for (const Light& light : scene.lights) {
            const Rgb i = std::holds_alternative<PointLight>(light) ? std::get<PointLight>(light).intensity
                                                                      : std::get<DirectionalLight>(light).irradiance;
            const double sum = i.r + i.g + i.b;
            if (sum <= 0) continue;
            const Rgb chroma = i * (1.0 / sum);
            if (first.r + first.g + first.b == 0) first = chroma;
            else if (std::abs(chroma.r - first.r) + std::abs(chroma.g - first.g) + std::abs(chroma.b - first.b) > 1e-12)
                m_colours = 3;
        }
        m_chroma = first.r + first.g + first.b > 0 ? first : Rgb(1.0 / 3, 1.0 / 3, 1.0 / 3);
    }
    const std::size_t nc = static_cast<std::size_t>(m_colours);
    auto colour = [&](const Rgb& i, std::size_t ch) { return nc == 3 ? i[static_cast<int>(ch)] : i.r + i.g + i.b; };
    const std::size_t np = order.size(), q_len = kM * nc;
    // Per point (leaf order) and per node one row of S floats: dA I_l c V_m(c) (q_len values), dA
    // (mm^2), zeros (a cut reads one row per entry; whole vectors).
    const std::size_t S = q_len + 1 <= 8 ? 8 : 16;
    std::vector<float> point_q(np * S, 0.f);
    for (std::size_t k = 0; k < np; ++k) {
        const std::uint32_t i = order[k];
        double q[kM * 3] = {};
        for (std::size_t l = 0; l < pts.lights; ++l) {
            const double c = pts.cos_light[i * pts.lights + l];
            if (c <= 0) continue;
            double h[kM] = {};
            m_fresnel.add(c, c * pts.area[i] * mm2, h);
            const Rgb& inten = pts.incident[i * pts.lights + l];
            for (int m = 0; m < kM; ++m)
                for (std::size_t ch = 0; ch < nc; ++ch) q[m * nc + ch] += h[m] * colour(inten, ch);
        }
        for (std::size_t j = 0; j < q_len; ++j) point_q[k * S + j] = static_cast<float>(q[j]);
        point_q[k * S + q_len] = static_cast<float>(pts.area[i] * mm2);
    }
    const auto& tree_nodes = tree.nodes();
    std::vector<float> node_q(tree_nodes.size() * S, 0.f);
    for (std::size_t n = tree_nodes.size(); n-- > 0;) {  // children come after their parent
        const auto& node = tree_nodes[n];
        std::vector<double> sum(q_len, 0.0);
        if (node.child_count == 0) {
            for (std::uint32_t k = node.first_point; k < node.first_point + node.point_count; ++k)
                for (std::size_t j = 0; j < q_len; ++j) sum[j] += point_q[k * S + j];
        } else {
            for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c)
                for (std::size_t j = 0; j < q_len; ++j) sum[j] += node_q[c * S + j];
        }
        for (std::size_t j = 0; j < q_len; ++j) node_q[n * S + j] = static_cast<float>(sum[j]);
        node_q[n * S + q_len] = static_cast<float>(node.area * mm2);
    }
    CutBinning binning;
    binning.d2_min = static_cast<float>((m_r0_mm / mm) * (m_r0_mm / mm));
    binning.half_inv_step = static_cast<float>(0.5 / m_log_step);
    binning.offset = static_cast<float>((std::log(mm) - std::log(m_r0_mm)) / m_log_step);
    binning.bins = static_cast<std::size_t>(m_bins);

    // Camera samples that hit the object.
    const int spp = std::max(1, samples_per_pixel);
    m_sample_weight = 1.0 / spp;
    const CameraFrame frame = camera_frame(scene.camera);
    struct Sample {
        SurfaceHit hit;
        Vec3 to_eye;
    };
    std::vector<std::optional<Sample>> samples(pixels.size() * spp);
    parallel_for(pixels.size(), [&](std::size_t p) {
        const int x = static_cast<int>(pixels[p] % scene.camera.width), y = static_cast<int>(pixels[p] / scene.camera.width);
        for (int s = 0; s < spp; ++s) {
            double dx, dy;
            pixel_sample(s, spp, dx, dy);
            const Ray ray = camera_ray(scene.camera, frame, x + dx, y + dy);
            if (const auto hit = rays.intersect(ray)) samples[p * spp + s] = Sample{*hit, -ray.direction};
        }
    }, 64);
    m_pixel_begin.assign(pixels.size() + 1, 0);
    std::vector<const Sample*> records;
    for (std::size_t p = 0; p < pixels.size(); ++p) {
        for (int s = 0; s < spp; ++s)
            if (samples[p * spp + s]) records.push_back(&*samples[p * spp + s]);
        m_pixel_begin[p + 1] = static_cast<std::uint32_t>(records.size());
    }

    const std::size_t nr = records.size(), B = m_bins, L = m_lights;
    const std::size_t J = m_eta_nodes, K = m_dist_nodes;
    // The tables' size before pruning (an upper bound), refused with the figure before allocating.
    const std::size_t per_record = sizeof(float) * (1 + B + B * q_len + q_len + 5 * L + J) + sizeof(std::uint16_t) +
                                   sizeof(std::uint32_t) * L + sizeof(float) * J * L * K * kSingleFields;
    if (const double mib = static_cast<double>(nr) * per_record / (1 << 20); mib > opt.max_mib) {
        std::ostringstream os;
        os << scene.file << ": the translucent fit's tables for " << nr << " object samples would take up to " << std::lround(mib)
           << " MiB, more than the limit of " << std::lround(opt.max_mib)
           << " MiB; lower the resolution or the samples per pixel, or raise --max-cache-mib";
        throw InputError(os.str());
    }
    m_cos_o.assign(nr, 0.f);
    m_w_area.assign(nr * B, 0.f);
    m_first_bin.assign(nr, 0);
    m_w_e.assign(nr * B * q_len, 0.f);
    m_q_here.assign(nr * q_len, 0.f);
    m_light.assign(nr * L * 5, 0.f);
    m_single_exit.assign(nr * J, 0.f);
    m_single_begin.assign(nr * L + 1, 0);
    m_single.assign(J * kSingleFields, {});

    // Records are set up in chunks: the single-scattering tables of a chunk are built at full
    // size, pruned, then appended compacted, so the full tables never exist all at once.
    constexpr std::size_t kChunk = 2048;
    const std::size_t full_len = J * L * K * kSingleFields;
    std::vector<float> full(std::min(nr, kChunk) * full_len);
    std::vector<std::uint64_t> chunk_keep(std::min(nr, kChunk) * L);
    std::vector<float> chunk_scale(std::min(nr, kChunk) * L);  // the factor of field 3 (|I_l(x_o)| or 1)
    for (std::size_t r0 = 0; r0 < nr; r0 += kChunk) {
    const std::size_t r1 = std::min(nr, r0 + kChunk);
    std::fill(full.begin(), full.end(), 0.f);
    std::fill(chunk_keep.begin(), chunk_keep.end(), 0);
    parallel_for(r1 - r0, [&](std::size_t rc) {
        const std::size_t r = r0 + rc;
        float* tab = &full[rc * full_len];
        const SurfaceHit& hit = records[r]->hit;
        const Vec3& to_eye = records[r]->to_eye;
        const double cos_o = dot(hit.normal, to_eye);
        m_cos_o[r] = static_cast<float>(std::max(0.0, cos_o));

        // Lights at the shading point (highlight, control variate, single-scattering ratios).
        std::vector<bool> lit(L);
        std::vector<Rgb> i_here(L);
        double q_here[kM * 3] = {};
        for (std::size_t l = 0; l < L; ++l) {
            const Incidence inc = incidence(scene.lights[l], hit.position);
            const double n_dot_l = dot(hit.normal, inc.to_light);
            lit[l] = n_dot_l > 0 && visible(rays, hit, inc);
            i_here[l] = inc.intensity;
            chunk_scale[rc * L + l] = nc == 1 ? static_cast<float>(inc.intensity.r + inc.intensity.g + inc.intensity.b) : 1.0f;
            float* out = &m_light[(r * L + l) * 5];
            out[0] = static_cast<float>(inc.intensity.r);
            out[1] = static_cast<float>(inc.intensity.g);
            out[2] = static_cast<float>(inc.intensity.b);
            if (!lit[l]) continue;
            out[3] = static_cast<float>(n_dot_l);
            out[4] = static_cast<float>(std::max(0.0, dot(reflect(inc.to_light, hit.normal), to_eye)));
            double h[kM] = {};
            m_fresnel.add(n_dot_l, n_dot_l, h);
            for (int m = 0; m < kM; ++m)
                for (std::size_t ch = 0; ch < nc; ++ch) q_here[m * nc + ch] += h[m] * colour(inc.intensity, ch);
        }
        for (std::size_t j = 0; j < q_len; ++j) m_q_here[r * q_len + j] = static_cast<float>(q_here[j]);

        // Multiple scattering: the fixed cut, binned onto the radii.
        std::vector<double> acc(B * S, 0.0);  // per bin: W_bm (q_len values), then the binned dA
        std::vector<float> cut_t;
        std::vector<const float*> cut_rows;
        (S == 8 ? bin_cut<8> : bin_cut<16>)(tree, hit.position, options.max_solid_angle, point_q.data(), node_q.data(),
                                           binning, cut_t, cut_rows, acc.data());
        for (std::size_t b = 0; b < B; ++b) m_w_area[r * B + b] = static_cast<float>(acc[b * S + q_len]);
        std::size_t first = 0;  // bins below the nearest cut entry are zero: skipped per candidate
        while (first + 8 < B && std::all_of(&acc[first * S], &acc[(first + 8) * S], [](double w) { return w == 0; }))
            first += 8;
        m_first_bin[r] = static_cast<std::uint16_t>(first);
        float* w_e = &m_w_e[r * B * q_len];
        if (nc == 3) {
            for (std::size_t b = 0; b < B; ++b)
                for (std::size_t j = 0; j < q_len; ++j) w_e[b * q_len + j] = static_cast<float>(acc[b * S + j]);
        } else {
            for (std::size_t b = 0; b < B; ++b)
                for (int m = 0; m < kM; ++m) w_e[(b / 8) * 8 * kM + m * 8 + b % 8] = static_cast<float>(acc[b * S + m]);
        }

        // Single scattering: the refracted view ray and the light paths, per eta node.
        if (cos_o <= 0) return;
        for (std::size_t j = 0; j < J; ++j) {
            const double eta = J == 1 ? opt.eta_min : opt.eta_min + (opt.eta_max - opt.eta_min) * j / (J - 1);
            const auto inward = refract(-to_eye, hit.normal, eta);
            if (!inward) continue;
            const Vec3 d = *inward;
            m_single_exit[r * J + j] = static_cast<float>(fresnel_ft(eta, cos_o));
            double s_end = 2 * diag_mm;
            if (const auto back = rays.intersect(Ray{rays.offset_origin(hit, d), d})) s_end = std::min(s_end, back->t * mm);
            // Nodes: 0, then half evenly in log s from min_distance_mm (the mean free paths of dense
            // media) and half evenly in s (the geometry along the ray), merged in order.
            const double s_lo = std::min(opt.min_distance_mm, 0.5 * s_end);
            std::vector<double> s_nodes{0.0};
            const std::size_t n_log = (K - 1) / 2, n_lin = K - 1 - n_log;
            for (std::size_t i = 0; i < n_log; ++i)
                s_nodes.push_back(n_log == 1 ? s_lo : s_lo * std::pow(s_end / s_lo, double(i) / double(n_log - 1)));
            for (std::size_t i = 1; i <= n_lin; ++i) s_nodes.push_back(s_end * double(i) / double(n_lin));
            std::sort(s_nodes.begin(), s_nodes.end());
            for (std::size_t k = 0; k < K; ++k) {
                const double s_mm = s_nodes[k];
                for (std::size_t l = 0; l < L; ++l) {
                    float* out = &tab[(((j * L + l) * K) + k) * kSingleFields];
                    out[0] = static_cast<float>(s_mm);
                    out[1] = static_cast<float>(s_mm);
                    const LightEntry e = light_entry(scene, rays, hit, d, s_mm / mm, l, lit[l]);
                    const double i_sum = i_here[l].r + i_here[l].g + i_here[l].b;
                    if (!e.found || i_sum <= 0) continue;
                    const auto w_i = refract(-e.to_light, e.normal, eta);
                    if (!w_i) continue;
                    out[1] = static_cast<float>(s_mm + refracted_distance(e.straight * mm, e.cos_i, eta));
                    out[2] = static_cast<float>(dot(*w_i, -d));
                    out[3] = static_cast<float>(fresnel_ft(eta, e.cos_i) * (e.intensity.r + e.intensity.g + e.intensity.b) / i_sum);
                }
            }
        }
        // Prune nodes that linear interpolation between their kept neighbours reproduces (for
        // every eta node): the per-candidate integral is exact for linear data, so on smooth
        // geometry most of the 33 nodes add nothing but cost. A light that reaches no node at any
        // eta node keeps none.
        for (std::size_t l = 0; l < L; ++l) {
            bool lit_any = false;
            for (std::size_t j = 0; j < J && !lit_any; ++j)
                for (std::size_t k = 0; k < K && !lit_any; ++k) lit_any = tab[((j * L + l) * K + k) * kSingleFields + 3] > 0;
            if (!lit_any) continue;
            std::uint64_t keep = 1 | (std::uint64_t{1} << (K - 1));
            std::size_t a = 0;  // last kept node
            for (std::size_t k = 1; k + 1 < K; ++k) {
                bool needed = false;
                for (std::size_t j = 0; j < J && !needed; ++j) {
                    const float* base = &tab[((j * L + l) * K) * kSingleFields];
                    const float *fa = base + a * kSingleFields, *fk = base + k * kSingleFields,
                                *fb = base + (k + 1) * kSingleFields;
                    const double span = fb[0] - fa[0];
                    const double u = span > 0 ? (fk[0] - fa[0]) / span : 0.0;
                    auto off = [&](int f) { return std::abs(fk[f] - (fa[f] + u * (fb[f] - fa[f]))); };
                    needed = off(1) > 1e-2 * std::abs(fk[1]) + 1e-6 ||  // s + s'_i, relative
                             off(2) > 1e-2 ||                           // phase cosine
                             off(3) > 1e-2 * std::max({fa[3], fk[3], fb[3], 1e-30f});  // Fresnel x fall-off
                }
                if (needed) {
                    keep |= std::uint64_t{1} << k;
                    a = k;
                }
            }
            chunk_keep[rc * L + l] = keep;
        }
    }, 16);
    // Append the chunk's kept nodes in record order: their positions first, then filled in
    // parallel (the same tables whatever the thread count).
    for (std::size_t r = r0; r < r1; ++r)
        for (std::size_t l = 0; l < L; ++l)
            m_single_begin[r * L + l + 1] =
                m_single_begin[r * L + l] + static_cast<std::uint32_t>(std::popcount(chunk_keep[(r - r0) * L + l]));
    for (auto& t : m_single) t.resize(m_single_begin[r1 * L]);
    parallel_for(r1 - r0, [&](std::size_t rc) {
        const std::size_t r = r0 + rc;
        for (std::size_t l = 0; l < L; ++l) {
            const std::uint64_t keep = chunk_keep[rc * L + l];
            const float scale = chunk_scale[rc * L + l];
            for (std::size_t j = 0; j < J; ++j) {
                const float* base = &full[rc * full_len + ((j * L + l) * K) * kSingleFields];
                std::size_t out = m_single_begin[r * L + l];
                for (std::uint64_t bits = keep; bits; bits &= bits - 1, ++out) {
                    const auto k = static_cast<std::size_t>(std::countr_zero(bits));
                    const std::uint64_t rest = bits & (bits - 1);
                    const float* f = base + k * kSingleFields;
                    const float ds = rest ? base[static_cast<std::size_t>(std::countr_zero(rest)) * kSingleFields] - f[0] : 0.0f;
                    const float fields[kSingleFields] = {ds, f[1], f[2], f[3] * scale};
                    for (int i = 0; i < kSingleFields; ++i) m_single[j * kSingleFields + i][out] = fields[i];
                }
            }
        }
    }, 64);
    }
    MATFIT_CHECK_LE(static_cast<std::size_t>(m_single_begin.back()), std::size_t{0xffffffffu} / kSingleFields);
    for (auto& t : m_single) t.shrink_to_fit();
}

std::size_t DipoleCache::bytes() const {
    std::size_t single = 0;
    for (const auto& t : m_single) single += t.size();
    return sizeof(float) * (m_cos_o.size() + m_w_area.size() + m_w_e.size() + m_q_here.size() + m_light.size() +
                            single + m_single_exit.size()) +
           sizeof(std::uint32_t) * (m_single_begin.size() + m_pixel_begin.size()) +
           sizeof(std::uint16_t) * m_first_bin.size();
}

// The vectorised, runtime-dispatched kernels it calls are above (single_nodes, single_integrals,
// multiple_mono).
inline void DipoleCache::shade_record(std::size_t r, const DipoleMaterial& m, const PerCandidate& pc, Rgb& out) const {
    const std::size_t B = m_bins, L = m_lights, J = m_eta_nodes, q_len = kM * m_colours;
    const double cos_o = m_cos_o[r];
    if (m.multiple) {
        double e_here[3] = {}, s_area[3] = {}, s_e[3] = {};
        const float* wa = &m_w_area[r * B];
        const std::size_t first = m_first_bin[r];
        if (m_colours == 3) {
            for (std::size_t b = first; b < B; ++b)
                for (int c = 0; c < 3; ++c) s_area[c] += pc.k[c * B + b] * wa[b];
            const float* q = &m_q_here[r * q_len];
            for (int mi = 0; mi < kM; ++mi)
                for (int c = 0; c < 3; ++c) e_here[c] += pc.f[mi] * q[mi * 3 + c];
            // 24 independent float accumulators (8 entries x RGB): vectorisable without reassociation.
            const float* we = &m_w_e[r * B * q_len];
            const float* gv = pc.g.data();
            float acc[24] = {};
            for (std::size_t o = first * q_len; o < B * q_len; o += 24)
                for (int i = 0; i < 24; ++i) acc[i] += gv[o + i] * we[o + i];
            for (int i = 0; i < 24; ++i) s_e[i % 3] += acc[i];
        } else {
            // One chromaticity: E = chroma * (scalar); V_b = sum_m Ft(eta, c_m) W_bm, then per channel
            // sum_b Rd_c(r_b) V_b, eight bins at a time (independent accumulators, no reassociation).
            const float* q = &m_q_here[r * q_len];
            double e = 0;
            for (int mi = 0; mi < kM; ++mi) e += pc.f[mi] * q[mi];
            multiple_mono(&m_w_e[r * B * q_len], wa, pc.f32.data(), pc.k.data(), first, B, s_e, s_area);
            for (int c = 0; c < 3; ++c) {
                s_e[c] *= m_chroma[c];
                e_here[c] = m_chroma[c] * e;
            }
        }
        const double scale = fresnel_ft(m.eta, cos_o) * pc.exit_scale;
        for (int c = 0; c < 3; ++c)
            out[c] += std::max(0.0, e_here[c] * (pc.rd_total[c] - s_area[c]) + s_e[c]) * scale;
    }
    if (m.specular) {
        for (std::size_t l = 0; l < L; ++l) {
            const float* li = &m_light[(r * L + l) * 5];
            if (li[3] <= 0 || li[4] <= 0) continue;
            const double w = fresnel_fr(m.eta, li[3]) * std::pow(static_cast<double>(li[4]), pc.alpha);
            out += Rgb(li[0], li[1], li[2]) * w;
        }
    }
    if (m.single && cos_o > 0) {
        // The tables of the two eta nodes around eta, interpolated node by node, then integrated.
        const std::size_t j0 = static_cast<std::size_t>(pc.j0), j1 = J > 1 ? j0 + 1 : j0;
        const float t = J > 1 ? static_cast<float>(pc.t) : 0.f, u = 1 - t;
        const double ft_o = u * m_single_exit[r * J + j0] + t * m_single_exit[r * J + j1];
        const float hg_a = static_cast<float>(1 + m.g * m.g), hg_b = static_cast<float>(2 * m.g);
        const float hg_norm = static_cast<float>((1 - m.g * m.g) / (4 * kPi));
        const float sigma_t[3] = {static_cast<float>(m.sigma_s.r + m.sigma_a.r), static_cast<float>(m.sigma_s.g + m.sigma_a.g),
                                  static_cast<float>(m.sigma_s.b + m.sigma_a.b)};
        // Nodes [first, first + n) of the record (one light's, or several lights' in turn).
        auto integrate = [&](std::size_t first, std::size_t n, double* integral) {
            const float* n0[kSingleFields];
            const float* n1[kSingleFields];
            for (int i = 0; i < kSingleFields; ++i) {
                n0[i] = &m_single[j0 * kSingleFields + i][first];
                n1[i] = &m_single[j1 * kSingleFields + i][first];
            }
            const std::size_t n_pad = (n + 7) / 8 * 8;  // intervals 0..n-2 plus zero-length padding
            float dk[kMaxNodes + 9], hk[kMaxNodes + 9], gk[kMaxNodes + 9], inv_dh[kMaxNodes + 8];
            single_nodes(n0, n1, n, n_pad + 8, u, t, hg_a, hg_b, hg_norm, dk, hk, gk, inv_dh);
            single_integrals(dk, hk, gk, inv_dh, n_pad, sigma_t, integral);
        };
        const std::uint32_t* begin = &m_single_begin[r * L];
        if (m_colours == 1) {
            // One chromaticity: |I_l(x_o)| is in the tables, so whole lights are integrated together,
            // as many as fit in kMaxNodes (one light has at most 64 nodes).
            double sum[3] = {};
            for (std::size_t l = 0; l < L;) {
                std::size_t l1 = l + 1;
                while (l1 < L && begin[l1 + 1] - begin[l] <= kMaxNodes) ++l1;
                if (const std::size_t n = begin[l1] - begin[l]; n >= 2) {
                    double integral[3];
                    integrate(begin[l], n, integral);
                    for (int c = 0; c < 3; ++c) sum[c] += integral[c];
                }
                l = l1;
            }
            for (int c = 0; c < 3; ++c) out[c] += m.sigma_s[c] * ft_o * m_chroma[c] * sum[c];
        } else {
            for (std::size_t l = 0; l < L; ++l) {
                const std::size_t n = begin[l + 1] - begin[l];
                if (n < 2) continue;
                double integral[3];
                integrate(begin[l], n, integral);
                const float* li = &m_light[(r * L + l) * 5];
                for (int c = 0; c < 3; ++c) out[c] += m.sigma_s[c] * ft_o * li[c] * integral[c];
            }
        }
    }
}

std::shared_ptr<const DipoleCache::PerCandidate> DipoleCache::prepare(const DipoleMaterial& m) const {
    MATFIT_CHECK_LE(static_cast<std::size_t>(m_dist_nodes), 64u);
    if (m.single && (m.eta < m_opt.eta_min - 1e-12 || m.eta > m_opt.eta_max + 1e-12)) {
        throw InternalError("DipoleCache: eta " + std::to_string(m.eta) + " outside the tabulated range [" +
                            std::to_string(m_opt.eta_min) + ", " + std::to_string(m_opt.eta_max) + "]");
    }
    auto pc_ptr = std::make_shared<PerCandidate>();
    PerCandidate& pc = *pc_ptr;
    const std::size_t B = m_bins;
    DipoleChannel ch[3] = {{m.sigma_s.r, m.sigma_a.r, m.g, m.eta},
                           {m.sigma_s.g, m.sigma_a.g, m.g, m.eta},
                           {m.sigma_s.b, m.sigma_a.b, m.g, m.eta}};
    pc.f = m_fresnel.coefficients(m.eta, m.diffuse_entry);
    for (int mi = 0; mi < kM; ++mi) pc.f32[mi] = static_cast<float>(pc.f[mi]);
    pc.k.resize(B * 3);
    if (m_colours == 3) pc.g.resize(B * kM * 3);  // only the per-channel tables need it
    for (int c = 0; c < 3; ++c) {
        const double cap = near_field_rd_cap(ch[c], m_spacing_mm);
        pc.rd_total[c] = ch[c].rd_total(m.eta);
        for (std::size_t b = 0; b < B; ++b) {
            const double rd = std::min(ch[c].rd(m_r0_mm * std::exp(m_log_step * b)), cap);
            pc.k[c * B + b] = rd < 1e-30 ? 0.f : static_cast<float>(rd);  // no float denormals (slow)
        }
    }
    if (m_colours == 3)
        for (std::size_t b = 0; b < B; ++b)
            for (int mi = 0; mi < kM; ++mi)
                for (int c = 0; c < 3; ++c) pc.g[(b * kM + mi) * 3 + c] = static_cast<float>(pc.k[c * B + b] * pc.f[mi]);
    pc.exit_scale = (m.diffuse_entry ? 1.0 - diffuse_fresnel_reflectance(m.eta) : 1.0) / kPi;
    pc.alpha = phong_exponent(m.highlight_angle_deg);
    if (m_eta_nodes > 1) {
        const double u = std::clamp((m.eta - m_opt.eta_min) / (m_opt.eta_max - m_opt.eta_min), 0.0, 1.0) * (m_eta_nodes - 1);
        pc.j0 = std::min(m_eta_nodes - 2, static_cast<int>(u));
        pc.t = u - pc.j0;
    }
    return pc_ptr;
}

void DipoleCache::shade(const DipoleMaterial& m, const PerCandidate& pc, std::size_t begin, std::span<Rgb> out) const {
    const DipoleMaterial* ms[1] = {&m};
    const PerCandidate* pcs[1] = {&pc};
    shade_many(ms, pcs, begin, out.size(), out);
}

void DipoleCache::shade_many(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                             std::size_t begin, std::size_t count, std::span<Rgb> out) const {
    MATFIT_CHECK_EQ(ms.size(), pcs.size());
    MATFIT_CHECK_EQ(out.size(), ms.size() * count);
    MATFIT_CHECK_LE(begin + count, pixel_count());
    for (std::size_t k = 0; k < count; ++k) {
        const std::size_t p = begin + k;
        for (std::size_t c = 0; c < ms.size(); ++c) {  // the same sums as shade(), candidate by candidate
            Rgb sum;
            for (std::uint32_t r = m_pixel_begin[p]; r < m_pixel_begin[p + 1]; ++r) {
                Rgb v;
                shade_record(r, *ms[c], *pcs[c], v);
                sum += v;
            }
            out[c * count + k] = sum * m_sample_weight;
        }
    }
}

}  // namespace matfit
