// The translucent fit path's kernels (dipole_cache.cpp): straight-line float loops over whole
// vectors, each compiled for the baseline, x86-64-v3 (AVX2 + FMA) and x86-64-v4 (AVX-512), the
// loader picking what the CPU runs (GCC target_clones, core/fast_math.h), so the default build runs
// on any x86-64.
// Set-up: the binning of an octree cut onto the radius bins. Per candidate: single scattering
// along the refracted view ray, multiple scattering with one chromaticity.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "matfit/core/vec.h"
#include "matfit/render/fresnel_basis.h"
#include "matfit/render/irradiance.h"

namespace matfit::dipole_kernels {

// The Fresnel basis functions per row of the binned tables (M, fresnel_basis.h).
inline constexpr int kFresnelTerms = FresnelBasis::kSize;
// Per node: ds, the distance to the light's next node (0 at its last: the interval to the next
// light's first node adds nothing), h = s + s'_i, the phase cosine, and Ft(eta_j, cos theta_i)
// I_l(x_i) / I_l(x_o), times |I_l(x_o)| (the sum of its channels) when the lights share one
// chromaticity (then the lights of a record are integrated together). Stored (DipoleCache) with ds
// and 1 - cosine in half precision (SingleHalf below), h and the factor in single precision.
inline constexpr int kSingleFields = 4;

// Non-negative values in IEEE half precision (binary16), for two of the single-scattering fields
// (issue 20: the tables' memory): stored rounded to nearest (relative error <= 2^-11 = 4.9e-4 for
// values >= 2^-14, absolute <= 2^-25 below: `DipoleCache.HalfPrecisionFieldsStayWithinTheirBound`),
// read back as the float whose bits are the half's shifted left by 13, times 2^112 (exact for
// every finite half, subnormals included): an integer shift and a multiply, which vectorise.
// (Written out rather than through _Float16, which clang 14, the fuzzers' compiler, lacks on x86.)
inline std::uint16_t to_half(float x) {
    const std::uint32_t f = std::bit_cast<std::uint32_t>(x);
    const auto sign = static_cast<std::uint16_t>((f >> 16) & 0x8000u);
    const std::uint32_t a = f & 0x7fffffffu;
    if (a >= 0x477ff000u)  // rounds to 65536 or beyond, or inf / NaN
        return static_cast<std::uint16_t>(sign | (a > 0x7f800000u ? 0x7e00u : 0x7c00u));
    if (a < 0x38800000u) {  // below 2^-14: a subnormal half (or 0), units of 2^-24, nearest even
        const float units = std::bit_cast<float>(a) * 0x1p24f;  // exact: a power-of-two scaling
        return static_cast<std::uint16_t>(sign | static_cast<std::uint16_t>(std::nearbyint(units)));
    }
    // Normal: the exponent rebiased (127 -> 15), 13 mantissa bits dropped, rounded half to even
    // (a carry moves into the exponent, as it should).
    const std::uint32_t rounded = a + 0xfffu + ((a >> 13) & 1u);
    return static_cast<std::uint16_t>(sign | ((rounded - 0x38000000u) >> 13));
}
inline constexpr float kHalfScale = 0x1p112f;
inline float half_bits_as_float(std::uint16_t h) { return std::bit_cast<float>(static_cast<std::uint32_t>(h) << 13); }
inline float from_half(std::uint16_t h) { return half_bits_as_float(h) * kHalfScale; }

// One eta node's single-scattering nodes, field by field.
struct SingleNodes {
    const std::uint16_t* ds;             // half: ds / ds_unit
    const float* h;                      // s + s'_i, mm
    const std::uint16_t* one_minus_cos;  // half: 1 - the phase cosine, in [0, 2]
    const float* factor;
};

// Single scattering is integrated for kLanes independent (record, candidate) pairs at once, lane
// by lane the same operations whatever the others: the GA's generation puts its candidates in the
// lanes (one record, the tables' values broadcast), one candidate at a time puts records there
// (the values copied in); both give a lane the same bits. A light has at most kMaxLightNodes
// nodes at a record (DipoleCache: K + 1 distance nodes, K <= 63).
inline constexpr std::size_t kLanes = 16;
// Whether a batch of n candidates is evaluated with the candidates in the lanes (at least half of
// them filled), else candidate by candidate; every kernel of a batch takes the same way.
inline constexpr bool candidates_in_lanes(std::size_t n) { return n * 2 >= kLanes; }
inline constexpr std::size_t kMaxLightNodes = 64;

// One light's nodes in lanes, node by node, interpolated in eta: ds (mm), h = s + s'_i (mm), 1 -
// the phase cosine, and the stored factor (Ft I_l(x_i) / I_l(x_o), see kSingleFields).
struct SingleLanes {
    float ds[kMaxLightNodes][kLanes];
    float h[kMaxLightNodes][kLanes];
    float one_minus_cos[kMaxLightNodes][kLanes];
    float factor[kMaxLightNodes][kLanes];
};

// Per eta node j and lane, the lane's interpolation weight (u at its lower node, t at the upper,
// 0 elsewhere), times the scale of the half-precision fields: ds (2^112 ds_unit) and 1 - cos (2^112).
inline constexpr std::size_t kMaxEtaNodes = 32;
struct LaneWeights {
    float plain[kMaxEtaNodes][kLanes];
    float ds[kMaxEtaNodes][kLanes];
    float half[kMaxEtaNodes][kLanes];
};

// Per lane, its candidate's: sigma_t and 1 / sigma_t per channel (mm^-1) and Henyey-Greenstein's
// 1 + g^2 - 2 g cos = hg_c + hg_b (1 - cos) = (1 - g)^2 + 2 g (1 - cos) (no cancellation near the
// forward peak) and hg_norm = (1 - g^2) / (4 pi).
struct LaneConstants {
    float sigma_t[3][kLanes], inv_sigma_t[3][kLanes];
    float hg_c[kLanes], hg_b[kLanes], hg_norm[kLanes];
};

// Nodes [0, n) of one light at one record for candidates in the lanes: from the tables of eta
// nodes j_lo..j_hi (each read at nodes 0..n-1), weighted by w (lanes without a candidate: 0).
void fill_candidate_lanes(const SingleNodes* tables, std::size_t j_lo, std::size_t j_hi, std::size_t n,
                          const LaneWeights& w, SingleLanes& out);
// Per lane i and channel c, int g(s) exp(-sigma_t h(s)) ds over the intervals a < count[i] - 1 of
// nodes [0, n), g (the phase function times the factor) and h linear between nodes (interval a
// from node a to a + 1, of length ds_a): per interval ds int_0^1 (g_a + (g_b - g_a) u)
// exp(-sigma_t (h_a + (h_b - h_a) u)) du = ds (g_a phi1 + (g_b - g_a) phi2), phi1 = (e_a - e_b) /
// kappa, phi2 = (e_a - e_b (1 + kappa)) / kappa^2, kappa = sigma_t (h_b - h_a); their Taylor series
// below |kappa| = 0.1 (truncation below 1e-8), exact on a flat slab. Nodes deeper than 40 mean free
// paths (exp < 5e-18) are zeroed, not left denormal (slow). total[c][i] += scale[c][i] times it.
void single_lanes(const SingleLanes& nodes, std::size_t n, const std::int32_t* count, const LaneConstants& q,
                  const float (*scale)[kLanes], float (*total)[kLanes]);

// What single_lanes computes for one lane, for one candidate (constants q) at one record: per run
// (a light: its nodes [first, first + n) of the two eta nodes' tables, n >= 2, read up to 15 nodes
// past: the tables are padded; at most kMaxRunNodes nodes in all) with weights u, t, total[c] +=
// scale[c] times its integral, run after run, in the same bits as the lane.
inline constexpr std::size_t kMaxRunNodes = 128;
struct SingleRun {
    std::size_t first = 0, n = 0;
    float scale[3] = {};
};
struct OneConstants {
    float sigma_t[3], inv_sigma_t[3];
    float hg_c, hg_b, hg_norm;
};
void single_one(const SingleNodes& n0, const SingleNodes& n1, const SingleRun* runs, std::size_t run_count, float u,
                float t, float ds_scale, const OneConstants& q, float* total);

// Multiple scattering with one chromaticity: sum_b k_c(r_b) sum_m f_m W_bm and sum_b k_c(r_b) A_b
// for the three channels over bins [first, B) (first a multiple of 8), W laid out [B / 8][M][8], k as [3][B]; eight
// independent accumulators per sum (vectorised without reassociating), cloned like the single-scattering kernels.
void multiple_mono(const float* we, const float* wa, const float* f, const float* kc, std::size_t first, std::size_t B,
                   double* s_e, double* s_area);

// multiple_mono for kLanes candidates at one record, the same bits per lane: f the lanes' Fresnel
// coefficients [M][kLanes], kc their k_c(r_b) as [3][B][kLanes]; s_area only when `area` (else 0).
void multiple_lanes(const float* we, const float* wa, const float (*f)[kLanes], const float* kc, std::size_t first,
                    std::size_t B, bool area, double (*s_e)[kLanes], double (*s_area)[kLanes]);

// What a record keeps of a light for the highlight: I_l(x_o) (RGB), N.L (0 where the light does
// not reach x_o) and ln R.V (-inf where R.V <= 0), R the mirror direction of the light.
struct LightTerms {
    float intensity[3];
    float n_dot_l = 0;
    float log_r_dot_v = -INFINITY;
};
static_assert(sizeof(LightTerms) == 5 * sizeof(float));

// Per record k < n (L lights each, lights[k L + l]), what depends on the candidate's eta and
// highlight exponent alpha, into out[4 k ..]: the highlight sum_l I_l Fr(eta, N.L) (R.V)^alpha
// (three values; zeros unless `specular`) and Ft(eta, cos_o[k]) (the exit's transmittance),
// Fr the exact unpolarised Fresnel reflectance from index 1 into eta >= 1 (bssrdf.h) in single
// precision with one division, F = (Ns^2 Dp^2 + Np^2 Ds^2) / (2 Ds^2 Dp^2) (rs = Ns / Ds, rp =
// Np / Dp), cosines clamped to [1e-6, 1], and (R.V)^alpha = exp(alpha ln R.V) (fast_expf: 0 for
// R.V <= 0). Scalar (GCC leaves the loop over a record's lights, of run-time length, unvectorised:
// -fopt-info-vec), but in float with one division where shade_record took a double Fresnel and a
// pow per light; cloned like the other kernels.
void record_terms(const LightTerms* lights, const float* cos_o, std::size_t n, std::size_t L, float eta, float alpha,
                  bool specular, float* out);

// record_terms of one record (its L lights, its cos_o) for kLanes candidates (eta, alpha and
// whether each has a highlight, per lane), into out[q][lane] for the four values q: the same bits
// per lane as record_terms, vectorised over the lanes.
void record_terms_lanes(const LightTerms* lights, float cos_o, std::size_t L, const float* eta, const float* alpha,
                        const std::int32_t* specular, float (*out)[kLanes]);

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
void cut_bin_positions(float* d2, std::size_t n, const CutBinning& bin);

// The fixed cut of a shading point, or of several neighbouring ones at once
// (IrradianceOctree::visit_cut_group: the cut that serves each of them), as its entries: per
// entry the point its distance is measured to (a node's area centroid, a point's position) and
// its row (S = 8, 16 or 24 floats: dA I_l c V_m(c), then dA, then with ambient light dA A_m,
// then zeros).
struct CutEntries {
    std::vector<double> x, y, z;
    std::vector<const float*> rows;
};
// The cut for every shading point within `radius` of `centre` (radius 0: centre's own cut); with
// a finite `reach`, only (at least) its entries within reach of centre (visit_cut_group).
template <std::size_t S>
void collect_cut(const IrradianceOctree& tree, const Vec3& centre, double radius, double max_solid_angle,
                 const float* point_rows, const float* node_rows, CutEntries& out,
                 double reach = std::numeric_limits<double>::infinity());
// Those entries binned onto the radii seen from x: each row is added to bins i - 1, i, i + 1 (i
// the nearest bin, kept inside [1, B - 2]) with quadratic Lagrange weights in t, so sum_k w_k
// f(r_k) ~ sum_b W_b f(r_b) to third order in the bin width. acc: B x S, zeroed by the caller; in
// single precision, as the tables it becomes (a cut's few thousand entries rounded in float sums:
// relative 1e-4 at worst, against the 0.5% the cache is held to).
// The descent collects first, the bin positions are computed together, then added (the
// descent's branches would otherwise stall on each logarithm).
template <std::size_t S>
void bin_entries(const CutEntries& e, const Vec3& x, const CutBinning& bin, std::vector<float>& t, float* acc);

// A cut split into its near and far fields by a partition of unity in the distance d (tables
// shared between neighbouring records, DipoleCacheOptions::shared_bins_radius): an entry weighs
// phi(d) in the near field and 1 - phi(d) in the far one, phi = 1 - smoothstep over d^2 from
// inner2 to outer2 (1 inside, 0 outside). The far field is then a smooth function of the
// record's position at the scale of inner, and interpolates between neighbours where the near
// field would not.
struct NearField {
    float inner2 = 0, outer2 = 0;  // squared, scene units
};
// The indices of the entries nearer than `limit` to `centre` (a cut group's: every entry the near
// field of a record within r of it can hold, for limit = outer + r).
void near_candidates(const CutEntries& e, const Vec3& centre, double limit, std::vector<std::uint32_t>& out);
struct SplitBuffers {  // a worker's, kept from record to record
    std::vector<float> t, scale;
    std::vector<const float*> rows;
};
// bin_entries of the near field seen from x (weights phi) over those candidates into acc (B x S,
// zeroed by the caller).
template <std::size_t S>
void bin_near_field(const CutEntries& e, std::span<const std::uint32_t> candidates, const Vec3& x,
                    const CutBinning& bin, const NearField& near, SplitBuffers& b, float* acc);

}  // namespace matfit::dipole_kernels
