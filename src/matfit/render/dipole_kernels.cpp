#include "matfit/render/dipole_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "matfit/core/fast_math.h"

namespace matfit::dipole_kernels {

namespace {

// fill_candidate_lanes over the `span` eta nodes from j_lo; S > 0: the span known at compile time
// (S = span), the loop over the eta nodes unrolled, so that each one's lane weights stay in
// registers across the distance nodes instead of being reloaded for each.
template <std::size_t S>
[[gnu::always_inline]] inline void fill_span(const SingleNodes* tables, std::size_t j_lo, std::size_t span,
                                             std::size_t n, const LaneWeights& w, SingleLanes& out) {
    const std::size_t m = S > 0 ? S : span;
    for (std::size_t k = 0; k < n; ++k) {
        float d[kLanes] = {}, h[kLanes] = {}, o[kLanes] = {}, f[kLanes] = {};
        for (std::size_t s = 0; s < m; ++s) {
            const std::size_t j = j_lo + s;
            const SingleNodes& tj = tables[j];
            const float dj = half_bits_as_float(tj.ds[k]), hj = tj.h[k], oj = half_bits_as_float(tj.one_minus_cos[k]),
                        fj = tj.factor[k];
            for (std::size_t i = 0; i < kLanes; ++i) {
                d[i] += w.ds[j][i] * dj;
                h[i] += w.plain[j][i] * hj;
                o[i] += w.half[j][i] * oj;
                f[i] += w.plain[j][i] * fj;
            }
        }
        for (std::size_t i = 0; i < kLanes; ++i) {
            out.ds[k][i] = d[i];
            out.h[k][i] = h[i];
            out.one_minus_cos[k][i] = o[i];
            out.factor[k][i] = f[i];
        }
    }
}

}  // namespace

// Candidate lanes: lane i's node k is sum_j w[j][i] X_j[k] over the eta nodes j in [j_lo, j_hi]
// (the lane's two weights, zeros elsewhere: adding w X = 0 leaves a sum unchanged, so a lane gets
// the value u X_j0 + t X_j1 of single_one below, in the same operations). Spans of up to six eta
// nodes (the default J) unrolled, the same operations in the same order.
MATFIT_TARGET_CLONES
void fill_candidate_lanes(const SingleNodes* tables, std::size_t j_lo, std::size_t j_hi, std::size_t n,
                          const LaneWeights& w, SingleLanes& out) {
    const std::size_t span = j_hi - j_lo + 1;
    switch (span) {
        case 1: return fill_span<1>(tables, j_lo, span, n, w, out);
        case 2: return fill_span<2>(tables, j_lo, span, n, w, out);
        case 3: return fill_span<3>(tables, j_lo, span, n, w, out);
        case 4: return fill_span<4>(tables, j_lo, span, n, w, out);
        case 5: return fill_span<5>(tables, j_lo, span, n, w, out);
        case 6: return fill_span<6>(tables, j_lo, span, n, w, out);
        default: return fill_span<0>(tables, j_lo, span, n, w, out);
    }
}

namespace {

// Interval a's share of one channel's integral: ds (g_a phi1 + (g_b - g_a) phi2) (single_lanes).
[[gnu::always_inline]] inline float interval_term(float st, float inv_st, float ha, float hb, float ea, float eb,
                                                  float inv_dh, float ds, float ga, float gb) {
    const float kappa = st * (hb - ha);
    const bool small = std::abs(kappa) < 0.1f;
    const float inv = inv_dh * inv_st;  // 1 / kappa, used where |kappa| >= 0.1
    const float phi1 = small ? ea * (1 + kappa * (-0.5f + kappa * (1.f / 6 + kappa * (-1.f / 24 + kappa * (1.f / 120)))))
                             : (ea - eb) * inv;
    const float phi2 =
        small ? ea * (0.5f + kappa * (-1.f / 3 + kappa * (1.f / 8 + kappa * (-1.f / 30 + kappa * (1.f / 144)))))
              : (ea - eb * (1 + kappa)) * inv * inv;
    return ds * (ga * phi1 + (gb - ga) * phi2);
}

}  // namespace

// Single scattering of kLanes (record, candidate) pairs at once (dipole_kernels.h).
MATFIT_TARGET_CLONES
void single_lanes(const SingleLanes& nd, std::size_t n, const std::int32_t* count, const LaneConstants& q,
                  const float (*scale)[kLanes], float (*total)[kLanes]) {
    float g[kMaxLightNodes][kLanes], e[3][kMaxLightNodes][kLanes];
    for (std::size_t k = 0; k < n; ++k)
        for (std::size_t i = 0; i < kLanes; ++i) {
            const float d = std::max(q.hg_c[i] + q.hg_b[i] * nd.one_minus_cos[k][i], 1e-12f);
            g[k][i] = nd.factor[k][i] * q.hg_norm[i] * fast_inv_pow_1_5(d);  // HG: (1 - g^2) / (4 pi d^1.5)
        }
    for (std::size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < kLanes; ++i) {
                const float x = q.sigma_t[c][i] * nd.h[k][i];
                e[c][k][i] = zero_if(x > 40, fast_expf(-x));
            }
    float acc[3][kLanes] = {};
    for (std::size_t a = 0; a + 1 < n; ++a) {
        float inv_dh[kLanes];
        for (std::size_t i = 0; i < kLanes; ++i) inv_dh[i] = fast_reciprocal(nd.h[a + 1][i] - nd.h[a][i]);  // 0 (padding): unused
        for (int c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < kLanes; ++i) {
                const float term = interval_term(q.sigma_t[c][i], q.inv_sigma_t[c][i], nd.h[a][i], nd.h[a + 1][i],
                                                 e[c][a][i], e[c][a + 1][i], inv_dh[i], nd.ds[a][i], g[a][i],
                                                 g[a + 1][i]);
                acc[c][i] += pick(static_cast<std::int32_t>(a) + 1 < count[i], term, 0.0f);
            }
    }
    for (int c = 0; c < 3; ++c)
        for (std::size_t i = 0; i < kLanes; ++i) total[c][i] += scale[c][i] * acc[c][i];
}

// One candidate at one record: single_lanes's operations for one lane, lights one after another
// in whole vectors of nodes, then each light's intervals added in the lane's order (dipole_kernels.h).
MATFIT_TARGET_CLONES
void single_one(const SingleNodes& n0, const SingleNodes& n1, const SingleRun* runs, std::size_t run_count, float u,
                float t, float ds_scale, const OneConstants& q, float* total) {
    constexpr std::size_t P = kMaxRunNodes + 17;
    float d[P], h[P], o[P], f[P], g[P], e[3][P], term[3][P];
    const float us = u * ds_scale, ts = t * ds_scale, uh = u * kHalfScale, th = t * kHalfScale;
    std::size_t at = 0;
    for (std::size_t r = 0; r < run_count;) {
        // Runs that follow each other in the tables (a record's lights, none cut short) in one span,
        // 16 nodes at a time (the tables are padded); what a span writes past its nodes the next overwrites.
        const std::size_t first = runs[r].first;
        std::size_t n = runs[r].n;
        for (++r; r < run_count && runs[r].first == first + n; ++r) n += runs[r].n;
        const std::size_t n_pad = (n + 15) / 16 * 16;
        for (std::size_t k = 0; k < n_pad; ++k) {
            const std::size_t x = first + k, y = at + k;
            d[y] = 0, h[y] = 0, o[y] = 0, f[y] = 0;  // as fill_candidate_lanes adds: from 0, the lower node first
            d[y] += us * half_bits_as_float(n0.ds[x]);
            h[y] += u * n0.h[x];
            o[y] += uh * half_bits_as_float(n0.one_minus_cos[x]);
            f[y] += u * n0.factor[x];
            d[y] += ts * half_bits_as_float(n1.ds[x]);
            h[y] += t * n1.h[x];
            o[y] += th * half_bits_as_float(n1.one_minus_cos[x]);
            f[y] += t * n1.factor[x];
        }
        at += n;
    }
    // Whole vectors: nodes up to n_pad (one more than the intervals' whole vectors need) finite, unused.
    const std::size_t n_pad = (at + 15) / 16 * 16;
    for (std::size_t k = at; k <= n_pad; ++k) d[k] = 0, h[k] = h[at - 1], o[k] = 0, f[k] = 0;
    for (std::size_t k = 0; k <= n_pad; ++k) {
        const float dd = std::max(q.hg_c + q.hg_b * o[k], 1e-12f);
        g[k] = f[k] * q.hg_norm * fast_inv_pow_1_5(dd);
    }
    for (int c = 0; c < 3; ++c)
        for (std::size_t k = 0; k <= n_pad; ++k) {
            const float x = q.sigma_t[c] * h[k];
            e[c][k] = zero_if(x > 40, fast_expf(-x));
        }
    for (int c = 0; c < 3; ++c)
        for (std::size_t a = 0; a < n_pad; ++a) {
            const float inv_dh = fast_reciprocal(h[a + 1] - h[a]);
            term[c][a] = interval_term(q.sigma_t[c], q.inv_sigma_t[c], h[a], h[a + 1], e[c][a], e[c][a + 1], inv_dh,
                                       d[a], g[a], g[a + 1]);
        }
    at = 0;
    for (std::size_t r = 0; r < run_count; ++r) {
        float acc[3] = {};
        for (std::size_t a = at; a + 1 < at + runs[r].n; ++a)
            for (int c = 0; c < 3; ++c) acc[c] += term[c][a];
        for (int c = 0; c < 3; ++c) total[c] += runs[r].scale[c] * acc[c];
        at += runs[r].n;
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

// multiple_mono for kLanes candidates at one record (dipole_kernels.h): per bin residue j (the
// eight accumulators of multiple_mono) a chain over the blocks of 8 bins, kept in registers.
MATFIT_TARGET_CLONES
void multiple_lanes(const float* we, const float* wa, const float (*f)[kLanes], const float* kc, std::size_t first,
                    std::size_t B, bool area, double (*s_e)[kLanes], double (*s_area)[kLanes]) {
    for (int c = 0; c < 3; ++c)
        for (std::size_t i = 0; i < kLanes; ++i) s_e[c][i] = 0, s_area[c][i] = 0;
    for (std::size_t j = 0; j < 8; ++j) {
        float acc[3][kLanes] = {}, acc_area[3][kLanes] = {};
        for (std::size_t b0 = first; b0 < B; b0 += 8) {
            const std::size_t b = b0 + j;
            const float* w = we + b0 * kFresnelTerms + j;  // W(b, m) = w[8 m]
            float v[kLanes] = {};
            for (int mi = 0; mi < kFresnelTerms; ++mi) {
                const float wm = w[8 * mi];
                for (std::size_t i = 0; i < kLanes; ++i) v[i] += f[mi][i] * wm;
            }
            const float a = wa[b];
            for (int c = 0; c < 3; ++c) {
                const float* k = kc + (static_cast<std::size_t>(c) * B + b) * kLanes;
                for (std::size_t i = 0; i < kLanes; ++i) acc[c][i] += k[i] * v[i];
                if (area)
                    for (std::size_t i = 0; i < kLanes; ++i) acc_area[c][i] += k[i] * a;
            }
        }
        for (int c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < kLanes; ++i) {
                s_e[c][i] += acc[c][i];
                s_area[c][i] += acc_area[c][i];
            }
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

using Float8 = float __attribute__((vector_size(32)));

// acc[i - 1 .. i + 1] += w(u) row for each entry (t, row), i the nearest bin kept inside [1, B - 2],
// u = t - i, w the quadratic Lagrange weights (times scale[e] when kScaled: bin_near_field's
// partition of unity); in float (bin_entries).
template <std::size_t S, bool kScaled>
inline void add_cut_rows(const float* t, const float* const* rows, const float* scale, std::size_t n,
                         std::size_t bins, float* acc) {
    const int i_max = static_cast<int>(bins) - 2;
    for (std::size_t e = 0; e < n; ++e) {
        const int i = std::clamp(static_cast<int>(t[e] + 0.5f), 1, i_max);
        const float u = t[e] - static_cast<float>(i);
        float w[3] = {0.5f * u * (u - 1), 1 - u * u, 0.5f * u * (u + 1)};
        if constexpr (kScaled)
            for (float& x : w) x *= scale[e];
        const float* __restrict row = rows[e];
        float* __restrict a = acc + static_cast<std::size_t>(i - 1) * S;
        // In GCC's vectors of eight floats (one AVX2 register, two SSE2 ones: elementwise, so the
        // AVX2 and AVX-512 clones round alike); its vectoriser leaves the plain loop scalar.
        for (std::size_t j0 = 0; j0 < S; j0 += 8) {
            Float8 r;
            std::memcpy(&r, row + j0, sizeof r);
            for (int o = 0; o < 3; ++o) {
                Float8 v;
                std::memcpy(&v, a + o * S + j0, sizeof v);
                v += w[o] * r;
                std::memcpy(a + o * S + j0, &v, sizeof v);
            }
        }
    }
}
MATFIT_TARGET_CLONES
void add_cut_rows_8(const float* t, const float* const* rows, std::size_t n, std::size_t bins, float* acc) {
    add_cut_rows<8, false>(t, rows, nullptr, n, bins, acc);
}
MATFIT_TARGET_CLONES
void add_cut_rows_16(const float* t, const float* const* rows, std::size_t n, std::size_t bins, float* acc) {
    add_cut_rows<16, false>(t, rows, nullptr, n, bins, acc);
}
MATFIT_TARGET_CLONES
void add_cut_rows_24(const float* t, const float* const* rows, std::size_t n, std::size_t bins, float* acc) {
    add_cut_rows<24, false>(t, rows, nullptr, n, bins, acc);
}
MATFIT_TARGET_CLONES
void add_cut_rows_scaled_8(const float* t, const float* const* rows, const float* scale, std::size_t n,
                           std::size_t bins, float* acc) {
    add_cut_rows<8, true>(t, rows, scale, n, bins, acc);
}
MATFIT_TARGET_CLONES
void add_cut_rows_scaled_16(const float* t, const float* const* rows, const float* scale, std::size_t n,
                            std::size_t bins, float* acc) {
    add_cut_rows<16, true>(t, rows, scale, n, bins, acc);
}
MATFIT_TARGET_CLONES
void add_cut_rows_scaled_24(const float* t, const float* const* rows, const float* scale, std::size_t n,
                            std::size_t bins, float* acc) {
    add_cut_rows<24, true>(t, rows, scale, n, bins, acc);
}

template <std::size_t S>
void collect_cut(const IrradianceOctree& tree, const Vec3& centre, double radius, double max_solid_angle,
                 const float* point_rows, const float* node_rows, CutEntries& out, double reach) {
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
        [&](std::uint32_t k, double) { add(pos[k], point_rows + k * S); }, reach);
}

template <std::size_t S>
void bin_entries(const CutEntries& e, const Vec3& x, const CutBinning& bin, std::vector<float>& t, float* acc) {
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

namespace {
// phi(d^2) of NearField.
float near_weight(float d2, const NearField& near) {
    const float q = std::clamp((d2 - near.inner2) / (near.outer2 - near.inner2), 0.0f, 1.0f);
    return 1 - q * q * (3 - 2 * q);  // smoothstep: C1 at both ends of the band
}
}  // namespace

void near_candidates(const CutEntries& e, const Vec3& centre, double limit, std::vector<std::uint32_t>& out) {
    out.clear();
    const double limit2 = limit * limit;
    for (std::size_t k = 0; k < e.rows.size(); ++k) {
        const double dx = centre.x - e.x[k], dy = centre.y - e.y[k], dz = centre.z - e.z[k];
        if (dx * dx + dy * dy + dz * dz < limit2) out.push_back(static_cast<std::uint32_t>(k));
    }
}

template <std::size_t S>
void bin_near_field(const CutEntries& e, std::span<const std::uint32_t> candidates, const Vec3& x,
                    const CutBinning& bin, const NearField& near, SplitBuffers& b, float* acc) {
    const std::size_t n = candidates.size();
    b.t.resize(n), b.scale.resize(n), b.rows.resize(n);
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i) {  // the entries of nonzero weight, compacted without branches
        const std::uint32_t k = candidates[i];
        const double dx = x.x - e.x[k], dy = x.y - e.y[k], dz = x.z - e.z[k];
        const float d2 = static_cast<float>(dx * dx + dy * dy + dz * dz), w = near_weight(d2, near);
        b.t[m] = d2, b.scale[m] = w, b.rows[m] = e.rows[k];
        m += w > 0;
    }
    cut_bin_positions(b.t.data(), m, bin);
    if constexpr (S == 8)
        add_cut_rows_scaled_8(b.t.data(), b.rows.data(), b.scale.data(), m, bin.bins, acc);
    else if constexpr (S == 16)
        add_cut_rows_scaled_16(b.t.data(), b.rows.data(), b.scale.data(), m, bin.bins, acc);
    else
        add_cut_rows_scaled_24(b.t.data(), b.rows.data(), b.scale.data(), m, bin.bins, acc);
}

template void bin_near_field<8>(const CutEntries&, std::span<const std::uint32_t>, const Vec3&, const CutBinning&,
                                const NearField&, SplitBuffers&, float*);
template void bin_near_field<16>(const CutEntries&, std::span<const std::uint32_t>, const Vec3&, const CutBinning&,
                                 const NearField&, SplitBuffers&, float*);
template void bin_near_field<24>(const CutEntries&, std::span<const std::uint32_t>, const Vec3&, const CutBinning&,
                                 const NearField&, SplitBuffers&, float*);
template void collect_cut<8>(const IrradianceOctree&, const Vec3&, double, double, const float*, const float*,
                             CutEntries&, double);
template void collect_cut<16>(const IrradianceOctree&, const Vec3&, double, double, const float*, const float*,
                              CutEntries&, double);
template void collect_cut<24>(const IrradianceOctree&, const Vec3&, double, double, const float*, const float*,
                              CutEntries&, double);
template void bin_entries<8>(const CutEntries&, const Vec3&, const CutBinning&, std::vector<float>&, float*);
template void bin_entries<16>(const CutEntries&, const Vec3&, const CutBinning&, std::vector<float>&, float*);
template void bin_entries<24>(const CutEntries&, const Vec3&, const CutBinning&, std::vector<float>&, float*);

}  // namespace matfit::dipole_kernels
