// The fit's fast path for the translucent model: everything the material does not change is
// computed once, so that shading a candidate costs a few small dot products per pixel.
//
// Multiple scattering. The octree cut of each shading point is fixed (area-weighted centroids,
// material independent). Its entries are binned by distance onto B radii r_b spaced evenly in
// log r (quadratic Lagrange weights, so sum_k w_k Rd(r_k) ~ sum_b W_b Rd(r_b) to third order in
// the bin width), and the eta dependence of the irradiance is made linear by writing the Fresnel
// transmittance in a basis of M functions of the cosine, the leading singular vectors of Ft over
// the fit's eta range: Ft(eta, c) ~ sum_m a_m(eta) V_m(c). Per candidate, Rd(r_b) and a_m(eta)
// are computed once for all pixels; each pixel then needs sum_b sum_m Rd(r_b) a_m(eta) W_bm
// (B x M x 3 multiply-adds).
//
// Single scattering. The refracted view ray, its exit and the light paths depend on eta only;
// they are tabulated on J values of eta over the range the fit searches, at K+1 distances along
// the ray (0, then evenly in log s up to where the ray leaves the object). Per candidate the
// integral over s is exact for an exponent and a phase-Fresnel factor linear between nodes (exact
// on a flat slab), and the result is interpolated linearly in eta between the two nearest nodes.
//
// Highlight: per light, v I_l, N.L and R.V.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "matfit/render/dipole.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

// The Fresnel transmittance in a low-rank basis over an eta range: Ft(eta, c) ~ sum_m a_m(eta)
// V_m(c), V_m the leading right singular vectors of the matrix Ft(eta_i, c_j) on 33 values of eta
// over [eta_min, eta_max] and the cosines c_j = j / 256 (V linear between them), a_m(eta) =
// sum_j Ft(eta, c_j) V_m(c_j) the projection onto them. Five vectors over eta in [1, 2] reproduce
// c Ft(eta, c) within 5e-4 for eta >= 1.05 and within 5e-3 just above 1, where Ft cuts off at
// grazing (FresnelBasis.ReproducesTheTransmittanceOverTheRange), 0.05% RMS in the image; hat
// functions of the cosine alone would need more terms for 5e-3 (docs/models.md).
class FresnelBasis {
public:
    static constexpr int kSize = 5;       // M
    static constexpr int kCosines = 257;
    FresnelBasis(double eta_min, double eta_max);
    void add(double c, double w, double* out) const;  // out[m] += w V_m(c)
    // a_m(eta); with diffuse_entry, the coefficients of Ft = 1.
    std::array<double, kSize> coefficients(double eta, bool diffuse_entry) const;

private:
    std::vector<double> m_v;  // V_m(c_j), [j][m]
};

struct DipoleCandidate;  // per-candidate constants (dipole_cache.cpp)

struct DipoleCacheOptions {
    double eta_min = 1.0, eta_max = 2.0;  // the range of eta candidates will have
    int eta_nodes = 6;                    // J (1 when eta_min == eta_max)
    int distance_nodes = 32;              // K
    double min_distance_mm = 1e-3;        // first node after 0
    int radius_bins = 64;                 // B, a multiple of 8
    double max_mib = 8192;                // refuse (InputError) when the tables could exceed this
};

class DipoleCache {
public:

    // `pixels`: image indices (centre ray hits the object); samples_per_pixel as in RenderOptions.
    DipoleCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels,
                int samples_per_pixel, const DipoleOptions& options, const DipoleCacheOptions& cache_options);

    // Per-candidate constants (Rd at the bin radii, Fresnel at the interpolation nodes, ...).
    using PerCandidate = DipoleCandidate;
    std::shared_ptr<const PerCandidate> prepare(const DipoleMaterial& m) const;
    // Radiance (before exposure) of pixels [begin, begin + out.size()), in the constructor's order.
    void shade(const DipoleMaterial& m, const PerCandidate& pc, std::size_t begin, std::span<Rgb> out) const;
    // The same for several candidates at once, out[c * count + k] for candidate c and pixel
    // begin + k (values bit for bit those of shade()): each record's tables are read once for all
    // of them, which is what bounds a generation's evaluation (memory traffic).
    void shade_many(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                    std::size_t begin, std::size_t count, std::span<Rgb> out) const;

    std::size_t pixel_count() const { return m_pixel_begin.size() - 1; }
    std::size_t bytes() const;  // memory held by the tables

private:
    void shade_record(std::size_t r, const DipoleMaterial& m, const PerCandidate& pc, Rgb& out) const;

    DipoleCacheOptions m_opt;
    double m_spacing_mm = 0;
    std::size_t m_lights = 0;
    int m_colours = 3;  // 1: every light has chromaticity m_chroma, the irradiance tables are scalar
    Rgb m_chroma;
    int m_bins = 0, m_eta_nodes = 1, m_dist_nodes = 0;
    double m_r0_mm = 0, m_log_step = 0;  // r_b = r0 exp(b log_step)
    FresnelBasis m_fresnel;

    // A record is one camera sample that hits the object; pixel p owns records
    // [m_pixel_begin[p], m_pixel_begin[p + 1]), each of weight 1 / samples_per_pixel.
    std::vector<std::uint32_t> m_pixel_begin;
    double m_sample_weight = 1;
    std::vector<float> m_cos_o;     // per record
    std::vector<float> m_w_area;    // per record, B: binned dA (mm^2)
    std::vector<std::uint16_t> m_first_bin;  // per record: bins below it (a multiple of 8) are zero
    // Per record, binned dA I_l c V_m(c): with one chromaticity laid out in blocks of 8 bins,
    // [B / 8][M][8] (so the Fresnel sum of 8 bins is one vector multiply-add per node), otherwise
    // [B][M][3].
    std::vector<float> m_w_e;
    std::vector<float> m_q_here;    // per record, M x colours: the shading point's own I_l c V_m(c)
    std::vector<float> m_light;     // per record and light: I_l (3), N.L, R.V (0 where unlit)
    // Single scattering. Per record and light, the distance nodes that linear interpolation needs
    // (none where no light arrives at any eta node), nodes [m_single_begin[r L + l],
    // m_single_begin[r L + l + 1]) (a record's lights follow each other); per eta node j and field
    // f one array m_single[j * 4 + f] over all those nodes (a candidate streams those of two eta
    // nodes): the distance to the light's next node (mm; 0 at its last), s + s'_i (mm), the phase
    // cosine, and Ft(eta_j, cos theta_i) I_l(x_i) / I_l(x_o), times |I_l(x_o)| when the lights
    // share one chromaticity (a record's lights are then integrated in one pass). Per record and
    // eta node Ft(eta_j, cos theta_o).
    std::vector<std::uint32_t> m_single_begin;
    std::vector<std::vector<float>> m_single;
    std::vector<float> m_single_exit;
};

}  // namespace matfit
