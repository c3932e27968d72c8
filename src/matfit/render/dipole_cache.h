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
// they are tabulated on J values of eta over the range the fit searches (evenly in sqrt(eta - 1):
// the Fresnel transmittance at grazing angles changes fastest near eta = 1), at K+1 distances along
// the ray (0, then half evenly in log s, half evenly in s, up to where the ray leaves the object).
// Per candidate the two nearest eta nodes' tables are interpolated node by node, linearly in
// sqrt(eta - 1), and the integral over s is exact for an exponent and a phase-Fresnel factor linear
// between nodes (exact on a flat slab); the light leaves through Ft at the candidate's own eta.
//
// Highlight: per light, v I_l, N.L and R.V.
//
// Ambient light (when asked for): each point's ambient irradiance La int V Ft(eta, cos) cos dw is
// linear in the same Fresnel basis, La sum_m a_m(eta) A_m with A_m = sum_b g_b mean_b(V_m) (g_b the
// binned cosine integral of render/ambient.h), so it is binned alongside the lights' as one more
// scalar table (the radiance La is the candidate's); the highlight and single scattering see the
// lights only, as in the reference renderer.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "matfit/core/huge_pages.h"
#include "matfit/render/ambient.h"
#include "matfit/render/dipole.h"
#include "matfit/render/dipole_kernels.h"
#include "matfit/render/fresnel_basis.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

struct DipoleCandidate;  // per-candidate constants (dipole_cache.cpp)

struct DipoleCacheOptions {
    double eta_min = 1.0, eta_max = 2.0;  // the range of eta candidates will have
    int eta_nodes = 6;                    // J (1 when eta_min == eta_max)
    int distance_nodes = 32;              // K
    double min_distance_mm = 1e-3;        // first node after 0
    int radius_bins = 64;                 // B, a multiple of 8
    double max_mib = 8192;                // refuse (InputError) when the tables could exceed this
    // How deep along the view ray a candidate integrates single scattering, in mean free paths of
    // its least extinguished channel (infinity: every node). Since s + s'_i >= s, what lies deeper
    // is at most exp(-20) = 2e-9 of the integrand's scale at the surface for the same light-path
    // factor, 30 times below single precision's 2^-24 (6e-8); a light whose nodes all have
    // s + s'_i beyond it is skipped. 30 until session 24 (docs/performance-history.md).
    double single_depth_mfp = 20;
    // Consecutive records (at most 16) within this many point spacings of the first share one octree
    // descent, each binning the cut that serves them all (0: every record its own cut). 4: the
    // bunny's set-up 0.85x at 256 x 256, 0.75x at 1024 x 1024 (docs/performance-history.md).
    double cut_group_radius = 4.0;
    // Multiple scattering's far field shared between neighbouring pixels where the pixels are finer
    // than the irradiance points (one record a pixel): a pixel not on an even row and column bins
    // only the near field of its cut, and takes the far field as the mean of its two (or four
    // diagonal) even neighbours' when each lies within this many point spacings of it and their
    // mean position within a tenth of that of its own (no depth step between them); an even pixel
    // in a column 2 mod 4 likewise from the even pixels two columns away. The near field is the cut
    // within shared_bins_near point spacings, blending into the far one out to twice that
    // (dipole_kernels::NearField). 0: every record bins its whole cut. docs/models.md.
    double shared_bins_radius = 0.5;
    double shared_bins_near = 4.0;
    // The same records' single-scattering tables predicted from their neighbours' node by node:
    // where the two (or four) neighbours' node lies at the record's own depth and agrees within the
    // pruning's tolerance (1%: path length, phase cosine, factor) it is their mean, else it is
    // traced; the even pixels in columns 2 mod 4 predict theirs from the even pixels two columns
    // away, before the others (docs/models.md).
    bool shared_single = true;
};

class DipoleCache {
public:
    // `pixels`: image indices (centre ray hits the object); samples_per_pixel as in RenderOptions.
    // ambient_rays > 0: the tables for ambient light too, from that many occlusion rays per point.
    DipoleCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels, int samples_per_pixel,
                const DipoleOptions& options, const DipoleCacheOptions& cache_options, int ambient_rays = 0);

    // Per-candidate constants (Rd at the bin radii, Fresnel at the interpolation nodes, ...).
    using PerCandidate = DipoleCandidate;
    std::shared_ptr<const PerCandidate> prepare(const DipoleMaterial& m) const;
    // Radiance (before exposure) of pixels [begin, begin + out.size()), in the constructor's order,
    // under ambient radiance `ambient` (non-zero needs the ambient tables).
    void shade(const DipoleMaterial& m, const PerCandidate& pc, std::size_t begin, std::span<Rgb> out,
               const Rgb& ambient = {}) const;
    // The same for several candidates at once, out[c * count + k] for candidate c and pixel
    // begin + k (values bit for bit those of shade()): each record's tables are read once for all
    // of them, which is what bounds a generation's evaluation (memory traffic). `ambient`: one
    // radiance per candidate, or empty (none).
    void shade_many(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                    std::size_t begin, std::size_t count, std::span<Rgb> out, std::span<const Rgb> ambient = {}) const;
    bool has_ambient_terms() const { return !m_ambient_here.empty(); }

    std::size_t pixel_count() const { return m_pixel_begin.size() - 1; }
    // Single scattering's depth levels (m_single_depth below): depth_limit_mm(v) = 2^(v / q - 4) mm
    // for v < kDepthLevels, q = kDepthLevelsPerOctave levels an octave from 1/16 mm to 512 mm.
    static constexpr int kDepthLevelsPerOctave = 2;
    static constexpr int kDepthLevels = 13 * kDepthLevelsPerOctave + 1;
    static float depth_limit_mm(int v) { return std::exp2(static_cast<float>(v) / kDepthLevelsPerOctave - 4.0f); }
    std::size_t bytes() const;  // memory held by the tables
    // How many octree descents the records' cuts took (DipoleCacheOptions::cut_group_radius).
    std::size_t cut_groups() const { return m_cut_groups; }
    // How many records took their far field from their neighbours (shared_bins_radius).
    std::size_t shared_bin_records() const { return m_shared_bin_records; }
    // How many records predicted some of their single-scattering table from their neighbours'
    // (shared_single), and how many of their (eta node, light, distance) nodes were predicted.
    std::size_t predicted_single_records() const { return m_predicted_single_records; }
    std::size_t predicted_single_nodes() const { return m_predicted_single_nodes; }

private:
    void store_lights(const Scene& scene, const RayScene& rays, std::size_t r, const SurfaceHit& hit,
                      const Vec3& to_eye, std::uint8_t* lit, Rgb* i_here, float* scale);
    void shade_generation(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                          std::size_t begin, std::size_t count, std::span<Rgb> out) const;
    void store_binned_cut(std::size_t r, const std::vector<float>& acc, std::size_t stride);
    void store_ambient(std::size_t r, const AmbientGeometry& g);
    // Rows (the cut's accumulator layout, stride S) of bins [b0, B) into record r's tables: written,
    // or added to what they hold (kAdd). add_binned_rows adds and widens the record's first bin.
    template <bool kAdd>
    void put_binned_rows(std::size_t r, const float* rows, std::size_t S, std::size_t b0);
    void add_binned_rows(std::size_t r, const float* rows, std::size_t S, std::size_t b0);
    void append_single_nodes(std::size_t r0, std::size_t r1, const LargeVector<float>& full,
                             const std::vector<std::uint64_t>& chunk_keep, const std::vector<float>& chunk_scale);
    // `terms`: the record's four values of dipole_kernels::record_terms for this candidate,
    // `single` its three of single_scattering, `multiple` its kMultipleSums of multiple_scattering
    // (nullptr: computed here).
    void shade_record(std::size_t r, const DipoleMaterial& m, const PerCandidate& pc, const Rgb& ambient,
                      const float* terms, const float* single, const double* multiple, Rgb& out) const;
    static constexpr std::size_t kMultipleSums = 9;
    void multiple_scattering(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                             std::span<const Rgb> ambient, std::size_t r0, std::size_t nr,
                             std::vector<double>& out) const;
    void single_scattering(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                           std::size_t r0, std::size_t nr, float* out) const;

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
    LargeVector<std::uint32_t> m_pixel_begin;
    double m_sample_weight = 1;
    LargeVector<float> m_cos_o;              // per record
    LargeBuffer<float> m_binned_area;        // per record, B: binned dA (mm^2)
    LargeVector<std::uint16_t> m_first_bin;  // per record: bins below it (a multiple of 8) are zero
    // Per record, binned dA I_l c V_m(c): with one chromaticity laid out in blocks of 8 bins,
    // [B / 8][M][8] (so the Fresnel sum of 8 bins is one vector multiply-add per node), otherwise
    // [B][M][3].
    LargeBuffer<float> m_binned_irradiance;
    LargeVector<float> m_irradiance_here;  // per record, M x colours: the shading point's own I_l c V_m(c)
    // Ambient light (empty without it): per bin and basis function, mean_b(V_m) (row b: M values);
    // per record the binned dA A_m, laid out [B / 8][M][8] like the one-chromaticity table, and
    // the shading point's own A_m (M values).
    std::vector<double> m_ambient_basis;
    LargeBuffer<float> m_binned_ambient;
    LargeVector<float> m_ambient_here;
    // What the highlight and single scattering need of a light at a shading point, per record and light.
    LargeVector<dipole_kernels::LightTerms> m_light;
    // Single scattering. Per record and light, the distance nodes that linear interpolation needs
    // (none where no light arrives at any eta node), nodes [m_single_begin[r L + l],
    // m_single_begin[r L + l + 1]) (a record's lights follow each other); per eta node j one
    // SingleTable over all those nodes, field by field (a candidate streams those of two eta
    // nodes): the distance to the light's next node (mm / m_ds_unit, half precision; 0 at its
    // last), s + s'_i (mm), 1 - the phase cosine (half precision), and Ft(eta_j, cos theta_i)
    // I_l(x_i) / I_l(x_o), times |I_l(x_o)| when the lights share one chromaticity (a record's
    // lights are then integrated in one pass). Per record and eta node Ft(eta_j, cos theta_o).
    LargeVector<std::uint32_t> m_single_begin;
    struct SingleTable {
        LargeBuffer<std::uint16_t> ds, one_minus_cos;  // resize() leaves new nodes unwritten
        LargeBuffer<float> h, factor;
        void reserve(std::size_t n) { ds.reserve(n), h.reserve(n), one_minus_cos.reserve(n), factor.reserve(n); }
        void resize(std::size_t n) { ds.resize(n), h.resize(n), one_minus_cos.resize(n), factor.resize(n); }
        // `extra` more nodes past the first n, written as zeros.
        void pad_with_zeros(std::size_t n, std::size_t extra) {
            ds.resize(n), h.resize(n), one_minus_cos.resize(n), factor.resize(n);
            ds.insert(ds.end(), extra, 0), one_minus_cos.insert(one_minus_cos.end(), extra, 0);
            h.insert(h.end(), extra, 0.f), factor.insert(factor.end(), extra, 0.f);
        }
        std::size_t bytes() const {
            return sizeof(std::uint16_t) * (ds.size() + one_minus_cos.size()) +
                   sizeof(float) * (h.size() + factor.size());
        }
    };
    std::vector<SingleTable> m_single;
    // Per record and light, for each depth level v (depth_limit_mm(v), 1/16 mm to 512 mm)
    // how many of its nodes a candidate needs when nothing beyond that depth along the view ray can
    // reach the eye: the nodes shallower than it at every eta node, and the first one past it.
    LargeVector<std::uint8_t> m_single_depth;
    // Per record and light, the least path length s + s'_i (mm) of its nodes at any eta node
    // (infinite: none): a candidate skips the light where that is beyond its depth
    // (DipoleCacheOptions::single_depth_mfp).
    LargeVector<float> m_single_h_min;
    float m_ds_unit = 1;  // a power of two: the stored ds values stay below 32,768
    std::size_t m_cut_groups = 0;
    std::size_t m_shared_bin_records = 0;
    std::size_t m_predicted_single_records = 0, m_predicted_single_nodes = 0;
};

}  // namespace matfit
