#include "matfit/render/dipole_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "matfit/core/fast_math.h"

namespace matfit::dipole_kernels {

// The single-scattering tables of two eta nodes interpolated (dipole_kernels.h).
MATFIT_TARGET_CLONES
void single_nodes(const SingleNodes& n0, const SingleNodes& n1, std::size_t n, float u, float t, float ds_scale,
                  float hg_c, float hg_b, float hg_norm, float* __restrict dk, float* __restrict hk,
                  float* __restrict gk) {
    const std::uint16_t* __restrict d0 = n0.ds, * __restrict d1 = n1.ds;
    const std::uint16_t* __restrict w0 = n0.one_minus_cos, * __restrict w1 = n1.one_minus_cos;
    const float* __restrict h0 = n0.h, * __restrict h1 = n1.h, * __restrict g0 = n0.factor, * __restrict g1 = n1.factor;
    const float us = u * ds_scale, ts = t * ds_scale, uw = u * kHalfScale, tw = t * kHalfScale;
    for (std::size_t k0 = 0; k0 < n; k0 += 8)  // whole vectors (the caller's buffers allow it)
        for (std::size_t i = 0; i < 8; ++i) {
            const std::size_t k = k0 + i;
            dk[k] = us * half_bits_as_float(d0[k]) + ts * half_bits_as_float(d1[k]);
            hk[k] = u * h0[k] + t * h1[k];
            const float w = uw * half_bits_as_float(w0[k]) + tw * half_bits_as_float(w1[k]);  // 1 - cos
            const float d = std::max(hg_c + hg_b * w, 1e-12f);
            gk[k] = (u * g0[k] + t * g1[k]) * hg_norm / (d * std::sqrt(d));  // HG: (1 - g^2) / (4 pi d^1.5)
        }
    dk[n - 1] = 0;
}

MATFIT_TARGET_CLONES
void single_pad(std::size_t n, std::size_t n_pad, float* __restrict dk, float* __restrict hk, float* __restrict gk,
                float* __restrict inv_dh) {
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
    // The three channels in one pass over the nodes, each with its own partial sums (the same
    // additions in the same order as channel by channel, so the same bits): a record has a few
    // dozen nodes, and one channel's chain of additions alone left the loop waiting on latency.
    float st[3], inv_st[3];
    for (int c = 0; c < 3; ++c) {
        st[c] = sigma_t[c];
        inv_st[c] = 1.0f / st[c];
    }
    float ek[3][kMaxNodes + 1];
    for (std::size_t k = 0; k < n_pad; k += 8)
        for (int c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < 8; ++i) {
                const float x = st[c] * hk[k + i];
                ek[c][k + i] = zero_if(x > 40, fast_expf(-x));
            }
    for (int c = 0; c < 3; ++c) ek[c][n_pad] = ek[c][n_pad - 1];  // node n_pad - 1 is the last node or a copy of it
    float acc[3][8] = {};  // independent partial sums: vectorised without reassociating
    for (std::size_t k = 0; k < n_pad; k += 8)
        for (int c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < 8; ++i) {
                const std::size_t a = k + i;
                const float kappa = st[c] * (hk[a + 1] - hk[a]), ea = ek[c][a], eb = ek[c][a + 1];
                const bool small = std::abs(kappa) < 0.1f;
                const float inv = inv_dh[a] * inv_st[c];  // 1 / kappa, used where |kappa| >= 0.1
                const float phi1 =
                    small ? ea * (1 + kappa * (-0.5f + kappa * (1.f / 6 + kappa * (-1.f / 24 + kappa * (1.f / 120)))))
                          : (ea - eb) * inv;
                const float phi2 =
                    small ? ea * (0.5f +
                                  kappa * (-1.f / 3 + kappa * (1.f / 8 + kappa * (-1.f / 30 + kappa * (1.f / 144)))))
                          : (ea - eb * (1 + kappa)) * inv * inv;
                acc[c][i] += dk[a] * (gk[a] * phi1 + (gk[a + 1] - gk[a]) * phi2);
            }
    double sum[3] = {};
    for (std::size_t i = 0; i < 8; ++i)
        for (int c = 0; c < 3; ++c) sum[c] += acc[c][i];
    for (int c = 0; c < 3; ++c) out[c] = sum[c];
}

namespace {

// Fr(eta, c) in single precision (record_terms).
inline float fresnel_fr_f(float eta, float c) {
    c = std::min(1.0f, std::max(1e-6f, c));
    const float inv_eta = 1.0f / eta;
    const float sin_t2 = (1 - c * c) * inv_eta * inv_eta;  // < 1: no total internal reflection from outside
    const float cos_t = std::sqrt(1 - sin_t2);
    const float ns = c - eta * cos_t, ds = c + eta * cos_t, np = eta * c - cos_t, dp = eta * c + cos_t;
    const float ds2 = ds * ds, dp2 = dp * dp;
    return (ns * ns * dp2 + np * np * ds2) / (2.0f * ds2 * dp2);
}

}  // namespace

MATFIT_TARGET_CLONES
void record_terms(const LightTerms* lights, const float* cos_o, std::size_t n, std::size_t L, float eta, float alpha,
                  bool specular, float* out) {
    for (std::size_t k = 0; k < n; ++k) {
        float s[3] = {0, 0, 0};
        if (specular)
            for (std::size_t l = 0; l < L; ++l) {
                const LightTerms& li = lights[k * L + l];
                const float w = zero_if(!(li.n_dot_l > 0), fresnel_fr_f(eta, li.n_dot_l) *
                                                                fast_expf(std::max(-100.0f, alpha * li.log_r_dot_v)));
                for (int c = 0; c < 3; ++c) s[c] += li.intensity[c] * w;
            }
        out[4 * k] = s[0], out[4 * k + 1] = s[1], out[4 * k + 2] = s[2];
        out[4 * k + 3] = 1 - fresnel_fr_f(eta, cos_o[k]);
    }
}

// Multiple scattering with one chromaticity: sum_b k_c(r_b) sum_m f_m W_bm and sum_b k_c(r_b) A_b
// for the three channels over bins [first, B) (first a multiple of 8), W laid out [B / 8][M][8], k as [3][B]; eight
// independent accumulators per sum (vectorised without reassociating), cloned like the single-scattering kernels.
MATFIT_TARGET_CLONES
void multiple_mono(const float* we, const float* wa, const float* f, const float* kc, std::size_t first, std::size_t B,
                   double* s_e, double* s_area) {
    float acc[3][8] = {}, acc_area[3][8] = {};
    we += first * kFresnelTerms;
    for (std::size_t b = first; b < B; b += 8, we += 8 * kFresnelTerms) {
        float v[8] = {};
        for (int mi = 0; mi < kFresnelTerms; ++mi)
            for (int i = 0; i < 8; ++i) v[i] += f[mi] * we[mi * 8 + i];
        for (int c = 0; c < 3; ++c)
            for (int i = 0; i < 8; ++i) {
                acc[c][i] += kc[c * B + b + i] * v[i];
                acc_area[c][i] += kc[c * B + b + i] * wa[b + i];
            }
    }
    for (int c = 0; c < 3; ++c) {  // in locals: through the pointers every step was a store
        double e = 0, area = 0;
        for (int i = 0; i < 8; ++i) {
            e += acc[c][i];
            area += acc_area[c][i];
        }
        s_e[c] = e;
        s_area[c] = area;
    }
}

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

using Double8 = double __attribute__((vector_size(64)));

// acc[i - 1 .. i + 1] += w(u) row for each entry (t, row), i the nearest bin kept inside [1, B - 2],
// u = t - i, w the quadratic Lagrange weights; in double.
template <std::size_t S>
inline void add_cut_rows(const float* t, const float* const* rows, std::size_t n, std::size_t bins, double* acc) {
    const int i_max = static_cast<int>(bins) - 2;
    for (std::size_t e = 0; e < n; ++e) {
        const int i = std::clamp(static_cast<int>(t[e] + 0.5f), 1, i_max);
        const double u = static_cast<double>(t[e]) - i;
        const double w[3] = {0.5 * u * (u - 1), 1 - u * u, 0.5 * u * (u + 1)};
        const float* __restrict row = rows[e];
        double* __restrict a = acc + static_cast<std::size_t>(i - 1) * S;
        // In GCC's vectors of eight doubles (one AVX-512 register, two AVX2 ones, four SSE2 ones:
        // elementwise, so every clone rounds as the scalar loop would); its vectoriser had left
        // the loop scalar.
        for (std::size_t j0 = 0; j0 < S; j0 += 8) {
            Double8 r;
            for (int j = 0; j < 8; ++j) r[j] = row[j0 + j];
            for (int o = 0; o < 3; ++o) {
                Double8 v;
                std::memcpy(&v, a + o * S + j0, sizeof v);
                v += w[o] * r;
                std::memcpy(a + o * S + j0, &v, sizeof v);
            }
        }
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
MATFIT_TARGET_CLONES
void add_cut_rows_24(const float* t, const float* const* rows, std::size_t n, std::size_t bins, double* acc) {
    add_cut_rows<24>(t, rows, n, bins, acc);
}

template <std::size_t S>
void collect_cut(const IrradianceOctree& tree, const Vec3& centre, double radius, double max_solid_angle,
                 const float* point_rows, const float* node_rows, CutEntries& out) {
    out.x.clear(), out.y.clear(), out.z.clear(), out.rows.clear();
    const auto& nodes = tree.nodes();
    const auto& pos = tree.leaf_positions();
    auto add = [&](const Vec3& p, const float* row) {
        out.x.push_back(p.x), out.y.push_back(p.y), out.z.push_back(p.z);
        out.rows.push_back(row);
        __builtin_prefetch(row);  // read when binned
    };
    tree.visit_cut_group(
        centre, radius, max_solid_angle, [](const IrradianceOctree::Node& n) -> const Vec3& { return n.area_centroid; },
        [&](std::uint32_t n, double) { add(nodes[n].area_centroid, node_rows + n * S); },
        [&](std::uint32_t k, double) { add(pos[k], point_rows + k * S); });
}

template <std::size_t S>
void bin_entries(const CutEntries& e, const Vec3& x, const CutBinning& bin, std::vector<float>& t, double* acc) {
    const std::size_t n = e.rows.size();
    t.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        const double dx = x.x - e.x[k], dy = x.y - e.y[k], dz = x.z - e.z[k];
        t[k] = static_cast<float>(dx * dx + dy * dy + dz * dz);
    }
    cut_bin_positions(t.data(), n, bin);
    if constexpr (S == 8)
        add_cut_rows_8(t.data(), e.rows.data(), n, bin.bins, acc);
    else if constexpr (S == 16)
        add_cut_rows_16(t.data(), e.rows.data(), n, bin.bins, acc);
    else
        add_cut_rows_24(t.data(), e.rows.data(), n, bin.bins, acc);
}

template void collect_cut<8>(const IrradianceOctree&, const Vec3&, double, double, const float*, const float*,
                             CutEntries&);
template void collect_cut<16>(const IrradianceOctree&, const Vec3&, double, double, const float*, const float*,
                              CutEntries&);
template void collect_cut<24>(const IrradianceOctree&, const Vec3&, double, double, const float*, const float*,
                              CutEntries&);
template void bin_entries<8>(const CutEntries&, const Vec3&, const CutBinning&, std::vector<float>&, double*);
template void bin_entries<16>(const CutEntries&, const Vec3&, const CutBinning&, std::vector<float>&, double*);
template void bin_entries<24>(const CutEntries&, const Vec3&, const CutBinning&, std::vector<float>&, double*);

}  // namespace matfit::dipole_kernels
