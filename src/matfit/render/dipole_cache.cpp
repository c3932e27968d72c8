#include "matfit/render/dipole_cache.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <variant>

#include "matfit/core/error.h"
#include "matfit/core/fast_math.h"
#include "matfit/core/parallel.h"
#include "matfit/render/bssrdf.h"
#include "matfit/render/dipole_kernels.h"
#include "matfit/render/irradiance.h"
#include "matfit/render/lighting.h"
#include "matfit/render/profile.h"
#include "matfit/render/single_scatter.h"

namespace matfit {

using namespace dipole_kernels;

namespace {

// The first radius bin, as a fraction of the point spacing: below it the near-field cap holds Rd
// constant (dipole.h), so nothing nearer needs resolving.
constexpr double kInnerRadius = 0.05;
// A single-scattering node is kept where linear interpolation between its kept neighbours misses
// it by more than 1% (path length, Fresnel factor: relative; phase cosine: absolute); the
// image-level effect is in DipoleCache.MatchesTheReferenceRendererAcrossTheBounds.
constexpr double kPruneTolerance = 1e-2;
// The single-scattering nodes are traced coarse to fine (fill_single_table): every 4th, then the
// midpoints, and the nodes beside a midpoint only where it is not linear between its neighbours
// within half the pruning's tolerance (those nodes would be pruned).
constexpr std::size_t kCoarseStep = 4;
constexpr double kCoarseTolerance = 0.5 * kPruneTolerance;
// A node of a record whose neighbours' tables are at hand (DipoleCacheOptions::shared_single) is
// their mean where they agree within the pruning's tolerance (predict_single_segment), else traced.
constexpr double kShareTolerance = kPruneTolerance;
// Records set up together: the full single-scattering tables of a chunk exist at once (2,048
// records x 6 eta nodes x 3 lights x 33 nodes x 4 floats: 19 MiB).
constexpr std::size_t kChunk = 2048;
// At most this many records share a cut (collect_cut; DipoleCacheOptions::cut_group_radius).
constexpr std::size_t kCutGroupMax = 16;

}  // namespace

namespace {

// Whether node fk (fields s, h, phase cosine, factor) is what linear interpolation in s between
// nodes fa and fb gives, within `tol` (h and the factor relative, the cosine absolute).
bool single_nodes_linear(const float* fa, const float* fk, const float* fb, double tol) {
    const double span = fb[0] - fa[0];
    const double u = span > 0 ? (fk[0] - fa[0]) / span : 0.0;
    auto off = [&](int f) { return std::abs(fk[f] - (fa[f] + u * (fb[f] - fa[f]))); };
    return off(1) <= tol * std::abs(fk[1]) + 1e-6 &&                 // s + s'_i, relative
           off(2) <= tol &&                                          // phase cosine
           off(3) <= tol * std::max({fa[3], fk[3], fb[3], 1e-30f});  // Fresnel x fall-off
}

// Node out at depth s_mm by linear interpolation in s between nodes fa and fb.
void interpolate_single_node(const float* fa, const float* fb, double s_mm, float* out) {
    const double span = fb[0] - fa[0];
    const double u = span > 0 ? (s_mm - fa[0]) / span : 0.0;
    out[0] = static_cast<float>(s_mm);
    for (int f = 1; f < kSingleFields; ++f) out[f] = static_cast<float>(fa[f] + u * (fb[f] - fa[f]));
}

// Which distance nodes of one light a record keeps: those that linear interpolation between
// their kept neighbours does not reproduce (for every eta node; the first and last always). The
// per-candidate integral is exact for linear data, so on smooth geometry most of the nodes add
// nothing but cost. A light that reaches no node at any eta node keeps none (0). `tab`: the
// record's full table, [J][L][K][kSingleFields].
std::uint64_t kept_single_nodes(const float* tab, std::size_t l, std::size_t J, std::size_t L, std::size_t K) {
    // The nodes unlit at every eta node (factor 0), one bit each. An interval between two of them
    // adds exactly 0 however its path lengths run, so a node inside such a run is dropped without
    // the test (the unlit nodes' path lengths are not linear in s, and the test would keep them).
    std::uint64_t lit = 0;
    for (std::size_t j = 0; j < J; ++j)
        for (std::size_t k = 0; k < K; ++k)
            if (tab[((j * L + l) * K + k) * kSingleFields + 3] > 0) lit |= std::uint64_t{1} << k;
    if (lit == 0) return 0;
    auto dark = [&](std::size_t k) { return !(lit >> k & 1); };
    std::uint64_t keep = 1 | (std::uint64_t{1} << (K - 1));
    std::size_t a = 0;  // last kept node
    for (std::size_t k = 1; k + 1 < K; ++k) {
        if (dark(a) && dark(k) && dark(k + 1)) continue;
        bool needed = false;
        for (std::size_t j = 0; j < J && !needed; ++j) {
            const float* base = &tab[((j * L + l) * K) * kSingleFields];
            needed = !single_nodes_linear(base + a * kSingleFields, base + k * kSingleFields,
                                          base + (k + 1) * kSingleFields, kPruneTolerance);
        }
        if (needed) {
            keep |= std::uint64_t{1} << k;
            a = k;
        }
    }
    return keep;
}

// What a cut entry (a point or an octree node) contributes to the binned tables, one row of
// `stride` floats each: dA I_l c V_m(c) (M values per colour), dA (mm^2), with ambient light dA A_m
// (M values), zeros (a cut reads one row per entry: whole vectors). Points in leaf order; a node's
// row is the sum of its children's.
struct CutRows {
    std::size_t stride = 8;
    std::vector<float> point, node;
};

// ambient_basis: empty, or [kAmbientBins][M] mean_b(V_m) (then the points carry their ambient bins).
CutRows make_cut_rows(const IrradiancePoints& pts, const IrradianceOctree& tree, const FresnelBasis& fresnel,
                      std::size_t colours, double mm2, const std::vector<double>& ambient_basis) {
    auto colour = [&](const Rgb& i, std::size_t ch) {
        return colours == 3 ? i[static_cast<int>(ch)] : i.r + i.g + i.b;
    };
    const auto& order = tree.order();
    const bool ambient = !ambient_basis.empty();
    const std::size_t np = order.size(), row_len = kFresnelTerms * colours;
    const std::size_t used = row_len + 1 + (ambient ? kFresnelTerms : 0);
    CutRows rows;
    const std::size_t S = rows.stride = used <= 8 ? 8 : used <= 16 ? 16 : 24;
    MATFIT_CHECK_LE(used, S);
    std::vector<float>& point_q = rows.point;
    point_q.assign(np * S, 0.f);
    for (std::size_t k = 0; k < np; ++k) {
        const std::uint32_t i = order[k];
        double q[kFresnelTerms * 3] = {};
        for (std::size_t l = 0; l < pts.lights; ++l) {
            const double c = pts.cos_light[i * pts.lights + l];
            if (c <= 0) continue;
            double h[kFresnelTerms] = {};
            fresnel.add(c, c * pts.area[i] * mm2, h);
            const Rgb& inten = pts.incident[i * pts.lights + l];
            for (int m = 0; m < kFresnelTerms; ++m)
                for (std::size_t ch = 0; ch < colours; ++ch) q[m * colours + ch] += h[m] * colour(inten, ch);
        }
        for (std::size_t j = 0; j < row_len; ++j) point_q[k * S + j] = static_cast<float>(q[j]);
        point_q[k * S + row_len] = static_cast<float>(pts.area[i] * mm2);
        if (ambient)
            for (int m = 0; m < kFresnelTerms; ++m) {
                double a = 0;
                for (int b = 0; b < kAmbientBins; ++b) a += pts.ambient[i][b] * ambient_basis[b * kFresnelTerms + m];
                point_q[k * S + row_len + 1 + m] = static_cast<float>(a * pts.area[i] * mm2);
            }
    }
    const auto& tree_nodes = tree.nodes();
    std::vector<float>& node_q = rows.node;
    node_q.assign(tree_nodes.size() * S, 0.f);
    for (std::size_t n = tree_nodes.size(); n-- > 0;) {  // children come after their parent
        const auto& node = tree_nodes[n];
        std::vector<double> sum(used, 0.0);
        if (node.child_count == 0) {
            for (std::uint32_t k = node.first_point; k < node.first_point + node.point_count; ++k)
                for (std::size_t j = 0; j < used; ++j) sum[j] += point_q[k * S + j];
        } else {
            for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c)
                for (std::size_t j = 0; j < used; ++j) sum[j] += node_q[c * S + j];
        }
        for (std::size_t j = 0; j < used; ++j) node_q[n * S + j] = static_cast<float>(sum[j]);
        node_q[n * S + row_len] = static_cast<float>(node.area * mm2);
    }
    return rows;
}

// The single-scattering tables' eta nodes lie evenly in sqrt(eta - 1), not in eta. Near eta = 1
// the Fresnel transmittance at grazing entry or exit is no smooth function of eta: Snell's law
// gives cos_t = sqrt(1 - (1 - cos_i^2) / eta^2) ~ sqrt(2 (eta - 1)) at cos_i -> 0, so Ft changes
// over cosines up to about sqrt(2 (eta - 1)), and between nodes 1.0 and 1.2 linear interpolation
// missed the reference renderer by up to 6% RMS (eta 1.05, sphere; docs/models.md). Evenly in
// sqrt(eta - 1) the nodes follow that scale: on [1, 2] with J = 6 they are 1, 1.04, 1.16, 1.36,
// 1.64 and 2 (DipoleCache.SingleScatteringBetweenTheEtaNodes).
double eta_coordinate(double eta) { return std::sqrt(std::max(0.0, eta - 1)); }
double eta_at_node(const DipoleCacheOptions& opt, std::size_t j, std::size_t J) {
    if (J == 1 || j == 0) return opt.eta_min;
    if (j + 1 == J) return opt.eta_max;  // both ends exactly at the bounds
    const double lo = eta_coordinate(opt.eta_min), hi = eta_coordinate(opt.eta_max);
    const double v = lo + (hi - lo) * static_cast<double>(j) / static_cast<double>(J - 1);
    return 1 + v * v;
}

// What the single-scattering tables of every record share.
struct SingleGeometry {
    const Scene& scene;
    const RayScene& rays;
    const DipoleCacheOptions& opt;
    std::size_t J, L, K;  // eta nodes, lights, distance nodes
    double mm, diag_mm;   // millimetres per scene unit; the scene's diagonal, mm
    const TriangleVisibility& visibility;
};

// Segment `segment` (into the tables, [J][L][K][kSingleFields]: one eta node and light) of a record
// whose nodes lie at depths s_nodes, from the same segment of its neighbours' tables `nb` (two or
// four pixels around it): node k >= 1 is predicted (bit k of the result, the node written to `out`)
// where it lies within kShareTolerance of the neighbours' mean depth and they agree within
// kShareTolerance of their mean in the path length s + s'_i (relative), the phase cosine (absolute)
// and the factor (relative to the largest of their segment): their mean, with s'_i averaged (each
// record's nodes lie at its own s), not s + s'_i. Where none of them is lit the node is unlit
// whatever its path, and their mean path is taken. Single precision, as the tables.
std::uint64_t predict_single_segment(std::span<const float* const> nb, std::size_t segment,
                                     const std::vector<double>& s_nodes, float* out) {
    constexpr std::size_t kMax = 64;
    const std::size_t K = s_nodes.size();
    const float tol = static_cast<float>(kShareTolerance);
    const float inv_n = 1.0f / static_cast<float>(nb.size());  // 1/2 or 1/4: exact
    float depth[kMax], path[kMax], cosine[kMax], factor[kMax], f_scale = 0;  // the first K written below
    for (std::size_t i = 0; i < nb.size(); ++i) {
        const float* a = nb[i] + segment;
        for (std::size_t k = 0; k < K; ++k, a += kSingleFields) {
            if (i == 0)
                depth[k] = a[0], path[k] = a[1] - a[0], cosine[k] = a[2], factor[k] = a[3];
            else
                depth[k] += a[0], path[k] += a[1] - a[0], cosine[k] += a[2], factor[k] += a[3];
            f_scale = std::max(f_scale, a[3]);
        }
    }
    std::uint64_t ok = 0;
    for (std::size_t k = 1; k < K; ++k) {
        depth[k] *= inv_n, path[k] *= inv_n, cosine[k] *= inv_n, factor[k] *= inv_n;
        const float s = static_cast<float>(s_nodes[k]);
        ok |= std::uint64_t{std::abs(depth[k] - s) <= tol * s} << k;
    }
    const float f_tol = tol * f_scale;
    for (const float* t : nb) {
        const float* a = t + segment;
        for (std::size_t k = 1; k < K; ++k) {
            const float* f = a + k * kSingleFields;
            const bool lit = f[3] > 0 || factor[k] > 0;
            const bool off = std::abs(f[1] - f[0] - path[k]) > tol * std::max(1e-6f, f[0] + path[k]) ||
                             std::abs(f[2] - cosine[k]) > tol || std::abs(f[3] - factor[k]) > f_tol;
            ok &= ~(std::uint64_t{lit && off} << k);
        }
    }
    for (std::uint64_t bits = ok; bits; bits &= bits - 1) {
        const auto k = static_cast<std::size_t>(std::countr_zero(bits));
        float* o = out + k * kSingleFields;
        const float s = static_cast<float>(s_nodes[k]);
        o[0] = s, o[1] = s + path[k], o[2] = cosine[k], o[3] = factor[k];
    }
    return ok;
}

// One record's single-scattering table at full size, [J][L][K][kSingleFields] (ds still as s):
// per eta node the refracted view ray, its distance
// nodes (0, then half evenly in log s from min_distance_mm, the mean free paths of dense media,
// and half evenly in s, the geometry along the ray, merged in order) and each light's path to them.
// With `neighbours` (their full tables), each node but the first (no ray) is predicted from theirs
// where it can be (predict_single_segment), else traced; without, traced coarse to fine.
// Returns how many nodes were predicted.
std::size_t fill_single_table(const SingleGeometry& g, const SurfaceHit& hit, const Vec3& to_eye,
                              std::span<const std::uint8_t> lit, std::span<const Rgb> i_here, float* tab,
                              std::span<const float* const> neighbours = {}) {
    std::size_t predicted = 0;
    // Named variables, not a structured binding: the lambdas below capture them (clang 14, the
    // fuzzers' compiler, cannot capture bindings).
    const Scene& scene = g.scene;
    const RayScene& rays = g.rays;
    const DipoleCacheOptions& opt = g.opt;
    const std::size_t J = g.J, L = g.L, K = g.K;
    const double mm = g.mm, diag_mm = g.diag_mm;
    for (std::size_t j = 0; j < J; ++j) {
        const double eta = eta_at_node(opt, j, J), inv_eta = 1 / eta;
        const auto inward = refract(-to_eye, hit.normal, eta);
        if (!inward) continue;
        const Vec3 d = *inward;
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
        for (std::size_t l = 0; l < L; ++l) {
            const double i_sum = i_here[l].r + i_here[l].g + i_here[l].b, inv_i_sum = 1 / i_sum;
            auto node = [&](std::size_t k) { return &tab[(((j * L + l) * K) + k) * kSingleFields]; };
            auto trace = [&](std::size_t k) {
                const double s_mm = s_nodes[k];
                float* out = node(k);
                out[0] = static_cast<float>(s_mm);
                out[1] = static_cast<float>(s_mm);
                const LightEntry e = light_entry(scene, rays, hit, d, s_mm / mm, l, lit[l] != 0, &g.visibility);
                const bool lit_path = e.found && i_sum > 0;
                if (!lit_path && !e.has_path) return;
                // The light refracted into the medium at x_i, its refracted-distance correction and
                // Ft, as refract, refracted_distance and fresnel_ft (the reference renderer's) compute
                // them, from one transmitted cosine cos_t = sqrt(1 - (1 - cos_i^2) / eta^2):
                //   w_i = -to_light / eta + (cos_i / eta - cos_t) n_i,  s'_i = s_i cos_i / cos_t,
                //   rs = (cos_i - eta cos_t) / (cos_i + eta cos_t),  rp = (eta cos_i - cos_t) / (eta cos_i + cos_t).
                // A node whose x_i is not lit adds nothing (factor 0) but keeps its path's length and
                // phase cosine (cos_i clamped at 0: the limit of a path lit at grazing), which the
                // candidate's interpolation to its lit neighbours reads: left at h = s, beside a
                // node whose light crosses the body it made a small exponent where the
                // interpolated factor was not zero.
                const double c = std::clamp(e.cos_i, 0.0, 1.0);
                const double sin2_t = inv_eta * inv_eta * (1 - c * c);
                if (sin2_t >= 1) return;  // total internal reflection (eta < 1 only): as refract
                const double cos_t = std::sqrt(1 - sin2_t);
                const double phase_cos = -inv_eta * dot(e.to_light, -d) + (inv_eta * c - cos_t) * dot(e.normal, -d);
                out[1] = static_cast<float>(s_mm + e.straight * mm * c / cos_t);
                out[2] = static_cast<float>(phase_cos);
                if (!lit_path) return;
                const double rs = (c - eta * cos_t) / (c + eta * cos_t), rp = (eta * c - cos_t) / (eta * c + cos_t);
                const double ft = 1 - 0.5 * (rs * rs + rp * rp);
                out[3] = static_cast<float>(ft * (e.intensity.r + e.intensity.g + e.intensity.b) * inv_i_sum);
            };
            if (!neighbours.empty()) {
                const std::uint64_t ok =
                    predict_single_segment(neighbours, ((j * L + l) * K) * kSingleFields, s_nodes, node(0));
                predicted += static_cast<std::size_t>(std::popcount(ok));
                for (std::size_t k = 0; k < K; ++k)
                    if (!(ok >> k & 1)) trace(k);  // node 0 always (no ray); the others left cleared
                continue;
            }
            if ((K - 1) % kCoarseStep != 0) {
                for (std::size_t k = 0; k < K; ++k) trace(k);
                continue;
            }
            // Coarse to fine: every kCoarseStep-th node, then the midpoint of each coarse
            // interval; where the midpoint is what linear interpolation between the interval's
            // ends gives (kCoarseTolerance), the nodes on either side of it are interpolated
            // instead of traced, else traced.
            for (std::size_t k = 0; k < K; k += kCoarseStep) trace(k);
            for (std::size_t a = 0; a + kCoarseStep < K; a += kCoarseStep) {
                const std::size_t m = a + kCoarseStep / 2, b = a + kCoarseStep;
                trace(m);
                if (single_nodes_linear(node(a), node(m), node(b), kCoarseTolerance)) {
                    for (std::size_t k = a + 1; k < m; ++k)
                        interpolate_single_node(node(a), node(m), s_nodes[k], node(k));
                    for (std::size_t k = m + 1; k < b; ++k)
                        interpolate_single_node(node(m), node(b), s_nodes[k], node(k));
                } else {
                    for (std::size_t k = a + 1; k < b; ++k)
                        if (k != m) trace(k);
                }
            }
        }
    }
    return predicted;
}

// A camera sample of a pixel: where its ray hits the object (none: it misses) and towards the eye.
struct CameraSample {
    std::optional<SurfaceHit> hit;
    Vec3 to_eye;
};

// samples_per_pixel samples of each pixel (R2 pattern, as the reference renderer), pixel by pixel.
LargeVector<CameraSample> camera_samples(const Scene& scene, const RayScene& rays,
                                         std::span<const std::uint32_t> pixels, int samples_per_pixel) {
    const int spp = std::max(1, samples_per_pixel);
    const CameraFrame frame = camera_frame(scene.camera);
    LargeVector<CameraSample> samples(pixels.size() * spp);
    parallel_for(
        pixels.size(),
        [&](std::size_t p) {
            const int x = static_cast<int>(pixels[p] % scene.camera.width),
                      y = static_cast<int>(pixels[p] / scene.camera.width);
            for (int s = 0; s < spp; ++s) {
                double dx, dy;
                pixel_sample(s, spp, dx, dy);
                const Ray ray = camera_ray(scene.camera, frame, x + dx, y + dy);
                if (const auto hit = rays.intersect(ray)) samples[p * spp + s] = CameraSample{*hit, -ray.direction};
            }
        },
        64);
    return samples;
}

// Which records take their multiple scattering's far field from neighbours (DipoleCacheOptions::
// shared_bins_radius): per record up to four records (pixels on even rows and columns) whose far
// fields it averages, count 0 for a record that bins its whole cut. Only with one record a pixel.
struct SharedBins {
    std::vector<std::array<std::uint32_t, 4>> from;
    std::vector<std::uint8_t> count;
};

SharedBins shared_bins(const Scene& scene, std::span<const std::uint32_t> pixels, int samples_per_pixel,
                       const LargeVector<const CameraSample*>& records, double radius) {
    SharedBins out;
    out.from.resize(records.size());
    out.count.assign(records.size(), 0);
    if (!(radius > 0) || samples_per_pixel > 1 || records.size() != pixels.size()) return out;
    const std::size_t w = static_cast<std::size_t>(scene.camera.width);
    const std::size_t h = static_cast<std::size_t>(scene.camera.height);
    std::vector<std::int32_t> record_at(w * h, -1);
    for (std::size_t r = 0; r < records.size(); ++r) record_at[pixels[r]] = static_cast<std::int32_t>(r);
    const double r2 = radius * radius, tol = 0.1 * radius;
    parallel_for(
        records.size(),
        [&](std::size_t r) {
            const std::size_t x = pixels[r] % w, y = pixels[r] / w;
            if (x % 2 == 0 && y % 2 == 0) return;
            // An odd column: left and right; an odd row: above and below; both: the four diagonal ones.
            const std::size_t dx = x % 2, dy = y % 2;
            if (x + dx >= w || y + dy >= h) return;  // x, y >= 1 where odd
            const Vec3& p = records[r]->hit->position;
            Vec3 mean(0, 0, 0);
            std::size_t n = 0;
            for (std::size_t v = y - dy; v <= y + dy; v += 2)
                for (std::size_t u = x - dx; u <= x + dx; u += 2) {
                    const std::int32_t q = record_at[v * w + u];
                    if (q < 0) return;
                    const Vec3& pq = records[static_cast<std::size_t>(q)]->hit->position;
                    if (length_squared(pq - p) > r2) return;
                    mean += pq;
                    out.from[r][n++] = static_cast<std::uint32_t>(q);
                }
            if (length(mean / static_cast<double>(n) - p) > tol) return;  // a depth step between them
            out.count[r] = static_cast<std::uint8_t>(n);
        },
        256);
    return out;
}

// The anchors of shared_bins (pixels on even rows and columns) that predict their single-scattering
// tables in turn from the anchors two pixels to their left and right (DipoleCacheOptions::
// shared_single): those in columns 2 mod 4, where both lie within `radius` of it and their mean
// within a tenth of that of its own point, as shared_bins asks. Records in pixel order only.
struct RowAnchors {
    std::vector<std::array<std::uint32_t, 2>> from;  // x - 2, x + 2
    std::vector<std::uint8_t> has;                   // 1 where `from` holds them
};

RowAnchors row_anchors(const Scene& scene, std::span<const std::uint32_t> pixels,
                       const LargeVector<const CameraSample*>& records, double radius) {
    RowAnchors out;
    out.from.resize(records.size());
    out.has.assign(records.size(), 0);
    if (!(radius > 0) || records.size() != pixels.size() || !std::is_sorted(pixels.begin(), pixels.end())) return out;
    const std::size_t w = static_cast<std::size_t>(scene.camera.width);
    const double r2 = radius * radius, tol = 0.1 * radius;
    for (std::size_t r = 0; r < records.size(); ++r) {
        const std::size_t x = pixels[r] % w, y = pixels[r] / w;
        if (y % 2 != 0 || x % 4 != 2 || x + 2 >= w) continue;
        // Records are in pixel order: the pixels two columns away are at most two records away.
        std::int64_t q[2] = {-1, -1};
        for (std::size_t t = r >= 2 ? r - 2 : 0; t <= std::min(records.size() - 1, r + 2); ++t) {
            if (pixels[t] + 2 == pixels[r]) q[0] = static_cast<std::int64_t>(t);
            if (pixels[t] == pixels[r] + 2) q[1] = static_cast<std::int64_t>(t);
        }
        if (q[0] < 0 || q[1] < 0) continue;
        const Vec3& p = records[r]->hit->position;
        const Vec3& a = records[static_cast<std::size_t>(q[0])]->hit->position;
        const Vec3& b = records[static_cast<std::size_t>(q[1])]->hit->position;
        if (length_squared(a - p) > r2 || length_squared(b - p) > r2 || length((a + b) * 0.5 - p) > tol) continue;
        out.from[r] = {static_cast<std::uint32_t>(q[0]), static_cast<std::uint32_t>(q[1])};
        out.has[r] = 1;
    }
    return out;
}

// The tables' size before pruning (an upper bound), refused with the figure before allocating.
void check_table_size(const Scene& scene, const DipoleCacheOptions& opt, std::size_t nr, std::size_t B,
                      std::size_t row_len, std::size_t L, std::size_t J, std::size_t K, bool ambient) {
    const std::size_t ambient_len = ambient ? (B + 1) * kFresnelTerms : 0;
    const std::size_t per_record = sizeof(float) * (1 + B + B * row_len + row_len + J + ambient_len) +
                                   sizeof(float) * 6 * L + sizeof(std::uint16_t) + sizeof(std::uint32_t) * L +
                                   sizeof(std::uint8_t) * DipoleCache::kDepthLevels * L +
                                   (2 * sizeof(float) + 2 * sizeof(std::uint16_t)) * J * L * K;
    if (const double mib = static_cast<double>(nr) * per_record / (1 << 20); mib > opt.max_mib) {
        std::ostringstream os;
        os << scene.file << ": the translucent fit's tables for " << nr << " object samples would take up to "
           << std::lround(mib) << " MiB, more than the limit of " << std::lround(opt.max_mib)
           << " MiB; lower the resolution or the samples per pixel, or raise --max-cache-mib";
        throw InputError(os.str());
    }
}

}  // namespace

struct DipoleCandidate {
    std::array<double, kFresnelTerms> fresnel{};  // a_m(eta): Ft(eta, c) ~ sum_m a_m V_m(c) (Ft = 1: diffuse entry)
    std::array<float, kFresnelTerms> fresnel_f32{};
    int depth_level = -1;           // DipoleCache::m_single_depth's level for this sigma_t (-1: every node)
    float path_limit_mm = INFINITY;  // lights whose nodes all lie farther along s + s'_i are skipped
    std::vector<float> rd_bins;     // 3 x B: min(Rd_c(r_b), near-field cap)
    std::vector<float> rd_fresnel;  // B x M x 3: rd_bins times fresnel (per-channel tables only)
    Rgb rd_total;                   // the profile's total diffuse reflectance per channel
    double exit_scale = 0;          // 1 / pi, times 1 - F_dr with diffuse entry
    double alpha = 1;               // the highlight's Phong exponent
    int eta_node = 0;               // eta = (1 - eta_t) eta_node + eta_t eta_node+1 (single scattering)
    double eta_t = 0;
};

namespace {

using dipole_kernels::kLanes;

// record_terms_lanes's inputs for the lane group of candidates [c0, c0 + n_lanes): each lane's eta,
// highlight exponent and whether it has a highlight (idle lanes a copy of the last candidate).
void highlight_lanes(std::span<const DipoleMaterial* const> ms, std::span<const DipoleCandidate* const> pcs,
                     std::size_t c0, std::size_t n_lanes, float* eta, float* alpha, std::int32_t* specular) {
    for (std::size_t i = 0; i < kLanes; ++i) {
        const std::size_t c = c0 + std::min(i, n_lanes - 1);
        eta[i] = static_cast<float>(ms[c]->eta), alpha[i] = static_cast<float>(pcs[c]->alpha);
        specular[i] = ms[c]->specular ? 1 : 0;
    }
}

// multiple_lanes's inputs for the same group: each lane's Fresnel coefficients and Rd at the B bin
// radii ([3][B][kLanes]), zeros for idle lanes and candidates without multiple scattering; whether
// any lane has it.
bool multiple_lane_inputs(std::span<const DipoleMaterial* const> ms, std::span<const DipoleCandidate* const> pcs,
                          std::size_t c0, std::size_t n_lanes, std::size_t B,
                          float (*f)[kLanes], std::vector<float>& kc) {
    bool any = false;
    kc.assign(3 * B * kLanes, 0.f);
    for (std::size_t i = 0; i < kLanes; ++i) {
        const bool on = i < n_lanes && ms[c0 + i]->multiple;
        for (int mi = 0; mi < dipole_kernels::kFresnelTerms; ++mi) f[mi][i] = on ? pcs[c0 + i]->fresnel_f32[mi] : 0.f;
        if (!on) continue;
        any = true;
        for (int c = 0; c < 3; ++c)
            for (std::size_t b = 0; b < B; ++b) kc[(c * B + b) * kLanes + i] = pcs[c0 + i]->rd_bins[c * B + b];
    }
    return any;
}

}  // namespace

// Appends records [r0, r1)'s kept single-scattering nodes in record order, compacted: their
// positions first, then filled in parallel (the same tables whatever the thread count). ds, the
// distance to the light's next kept node, replaces s; field 3 takes the light's scale.
// Record r's binned cut (acc: B x S, per bin the W_bm values, then the binned dA) into the
// tables: the areas, the first bin that is not zero (those below it are skipped per candidate),
// and the W_bm in the layout the candidate kernels read.
// Record r's lights (LightRecord), its own irradiance I_l c V_m(c), whether each light reaches it
// and its intensity there, and per light the factor of the single-scattering tables' last field
// (|I_l(x_o)| with one chromaticity, else 1).
void DipoleCache::store_lights(const Scene& scene, const RayScene& rays, std::size_t r, const SurfaceHit& hit,
                               const Vec3& to_eye, std::uint8_t* lit, Rgb* i_here, float* scale) {
    const std::size_t L = m_lights, colours = static_cast<std::size_t>(m_colours), row_len = kFresnelTerms * colours;
    auto colour = [&](const Rgb& i, std::size_t ch) {
        return colours == 3 ? i[static_cast<int>(ch)] : i.r + i.g + i.b;
    };
    double q_here[kFresnelTerms * 3] = {};
    for (std::size_t l = 0; l < L; ++l) {
        const Incidence inc = incidence(scene.lights[l], hit.position);
        const double n_dot_l = dot(hit.normal, inc.to_light);
        lit[l] = n_dot_l > 0 && visible(rays, hit, inc);
        i_here[l] = inc.intensity;
        scale[l] = colours == 1 ? static_cast<float>(inc.intensity.r + inc.intensity.g + inc.intensity.b) : 1.0f;
        dipole_kernels::LightTerms& rec = m_light[r * L + l];
        rec.intensity[0] = static_cast<float>(inc.intensity.r);
        rec.intensity[1] = static_cast<float>(inc.intensity.g);
        rec.intensity[2] = static_cast<float>(inc.intensity.b);
        if (!lit[l]) continue;
        rec.n_dot_l = static_cast<float>(n_dot_l);
        const double r_dot_v = dot(reflect(inc.to_light, hit.normal), to_eye);
        rec.log_r_dot_v = r_dot_v > 0 ? static_cast<float>(std::log(r_dot_v)) : -INFINITY;
        double h[kFresnelTerms] = {};
        m_fresnel.add(n_dot_l, n_dot_l, h);
        for (int m = 0; m < kFresnelTerms; ++m)
            for (std::size_t ch = 0; ch < colours; ++ch) q_here[m * colours + ch] += h[m] * colour(inc.intensity, ch);
    }
    for (std::size_t j = 0; j < row_len; ++j) m_irradiance_here[r * row_len + j] = static_cast<float>(q_here[j]);
}

template <bool kAdd>
void DipoleCache::put_binned_rows(std::size_t r, const float* rows, std::size_t S, std::size_t b0) {
    const std::size_t B = static_cast<std::size_t>(m_bins), colours = static_cast<std::size_t>(m_colours),
                      row_len = kFresnelTerms * colours;
    auto put = [](float& to, float v) { to = kAdd ? to + v : v; };
    auto row = [&](std::size_t b) { return rows + (b - b0) * S; };
    for (std::size_t b = b0; b < B; ++b) put(m_binned_area[r * B + b], row(b)[row_len]);
    float* w_e = &m_binned_irradiance[r * B * row_len];
    if (colours == 3) {
        for (std::size_t b = b0; b < B; ++b)
            for (std::size_t j = 0; j < row_len; ++j) put(w_e[b * row_len + j], row(b)[j]);
    } else {
        for (std::size_t b = b0; b < B; ++b)
            for (int m = 0; m < kFresnelTerms; ++m) put(w_e[(b / 8) * 8 * kFresnelTerms + m * 8 + b % 8], row(b)[m]);
    }
    if (m_binned_ambient.empty()) return;
    float* w_a = &m_binned_ambient[r * B * kFresnelTerms];
    for (std::size_t b = b0; b < B; ++b)
        for (int m = 0; m < kFresnelTerms; ++m)
            put(w_a[(b / 8) * 8 * kFresnelTerms + m * 8 + b % 8], row(b)[row_len + 1 + m]);
}

void DipoleCache::store_binned_cut(std::size_t r, const std::vector<float>& acc, std::size_t S) {
    put_binned_rows<false>(r, acc.data(), S, 0);
    const std::size_t B = static_cast<std::size_t>(m_bins);
    std::size_t first = 0;  // bins below the nearest cut entry are zero: skipped per candidate
    while (first + 8 < B && std::all_of(&acc[first * S], &acc[(first + 8) * S], [](float w) { return w == 0; }))
        first += 8;
    m_first_bin[r] = static_cast<std::uint16_t>(first);
}

void DipoleCache::add_binned_rows(std::size_t r, const float* rows, std::size_t S, std::size_t b0) {
    put_binned_rows<true>(r, rows, S, b0);
    // Bins below b0 keep what they had; those from b0's block of eight on may now hold weight.
    m_first_bin[r] = std::min(m_first_bin[r], static_cast<std::uint16_t>(b0 / 8 * 8));
}

void DipoleCache::store_ambient(std::size_t r, const AmbientGeometry& g) {
    for (int m = 0; m < kFresnelTerms; ++m) {
        double a = 0;
        for (int b = 0; b < kAmbientBins; ++b) a += g.cosine[b] * m_ambient_basis[b * kFresnelTerms + m];
        m_ambient_here[r * kFresnelTerms + m] = static_cast<float>(a);
    }
}

void DipoleCache::append_single_nodes(std::size_t r0, std::size_t r1, const LargeVector<float>& full,
                                      const std::vector<std::uint64_t>& chunk_keep,
                                      const std::vector<float>& chunk_scale) {
    const std::size_t L = m_lights, J = static_cast<std::size_t>(m_eta_nodes),
                      K = static_cast<std::size_t>(m_dist_nodes);
    const std::size_t full_len = J * L * K * kSingleFields;
    for (std::size_t r = r0; r < r1; ++r)
        for (std::size_t l = 0; l < L; ++l)
            m_single_begin[r * L + l + 1] =
                m_single_begin[r * L + l] + static_cast<std::uint32_t>(std::popcount(chunk_keep[(r - r0) * L + l]));
    for (SingleTable& t : m_single) t.resize(m_single_begin[r1 * L]);  // unwritten: every node is written below
    parallel_for(
        r1 - r0,
        [&](std::size_t rc) {
            const std::size_t r = r0 + rc;
            for (std::size_t l = 0; l < L; ++l) {
                const std::uint64_t keep = chunk_keep[rc * L + l];
                const float scale = chunk_scale[rc * L + l];
                // The depth of each kept node along the view ray: the least over the eta nodes.
                float depth[64];
                std::fill(depth, depth + 64, std::numeric_limits<float>::infinity());
                for (std::size_t j = 0; j < J; ++j) {
                    const float* base = &full[rc * full_len + ((j * L + l) * K) * kSingleFields];
                    std::size_t i = 0;
                    for (std::uint64_t bits = keep; bits; bits &= bits - 1, ++i)
                        depth[i] =
                            std::min(depth[i], base[static_cast<std::size_t>(std::countr_zero(bits)) * kSingleFields]);
                }
                const int n_kept = std::popcount(keep);
                int shallower = 0;  // the depths increase, and so do the levels' limits
                for (int v = 0; v < kDepthLevels; ++v) {
                    const float limit = depth_limit_mm(v);
                    while (shallower < n_kept && depth[shallower] < limit) ++shallower;
                    m_single_depth[(r * L + l) * kDepthLevels + v] =
                        static_cast<std::uint8_t>(std::min(n_kept, shallower + 1));
                }
                float h_min = std::numeric_limits<float>::infinity();
                for (std::size_t j = 0; j < J; ++j) {
                    const float* base = &full[rc * full_len + ((j * L + l) * K) * kSingleFields];
                    std::size_t out = m_single_begin[r * L + l];
                    for (std::uint64_t bits = keep; bits; bits &= bits - 1, ++out) {
                        const auto k = static_cast<std::size_t>(std::countr_zero(bits));
                        const std::uint64_t rest = bits & (bits - 1);
                        const float* f = base + k * kSingleFields;
                        const float ds =
                            rest ? base[static_cast<std::size_t>(std::countr_zero(rest)) * kSingleFields] - f[0] : 0.0f;
                        SingleTable& tj = m_single[j];
                        tj.ds[out] = to_half(ds / m_ds_unit);
                        tj.h[out] = f[1];
                        if (f[3] > 0) h_min = std::min(h_min, f[1]);  // lit nodes
                        tj.one_minus_cos[out] = to_half(std::clamp(1 - f[2], 0.0f, 2.0f));
                        tj.factor[out] = f[3] * scale;
                    }
                }
                m_single_h_min[r * L + l] = h_min;
            }
        },
        64);
}

DipoleCache::DipoleCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels,
                         int samples_per_pixel, const DipoleOptions& options, const DipoleCacheOptions& opt,
                         int ambient_rays)
    : m_opt(opt), m_fresnel(opt.eta_min, opt.eta_max) {
    MATFIT_CHECK(opt.eta_min >= 1.0 && opt.eta_max >= opt.eta_min);
    MATFIT_CHECK(opt.radius_bins >= 8 && opt.radius_bins % 8 == 0 && opt.distance_nodes >= 1 && opt.eta_nodes >= 1);
    MATFIT_CHECK_LE(opt.distance_nodes + 1, 64);  // a segment's nodes are bits of a 64-bit mask
    MATFIT_CHECK_LE(static_cast<std::size_t>(opt.eta_nodes), dipole_kernels::kMaxEtaNodes);
    MATFIT_CHECK(opt.single_depth_mfp > 0);  // infinity: every node
    MATFIT_CHECK(opt.shared_bins_near > 0);
    const double mm = scene.unit_mm, mm2 = mm * mm;
    m_lights = scene.lights.size();
    m_bins = opt.radius_bins;
    m_eta_nodes = opt.eta_max > opt.eta_min ? std::max(2, opt.eta_nodes) : 1;
    m_dist_nodes = opt.distance_nodes + 1;
    // One point set for every candidate: the spacing cannot follow the material, so it is the
    // maximum; the near-field cap and the control variate keep opaque media accurate (docs/models.md).
    m_spacing_mm = options.spacing_mm > 0 ? options.spacing_mm : options.max_spacing_mm;
    const bool ambient = ambient_rays > 0;
    const IrradiancePoints pts =
        sample_irradiance_points(scene, rays, m_spacing_mm / mm, options.max_points, ambient ? ambient_rays : 0);
    if (ambient) {  // mean_b(V_m): the basis functions' mean over each cosine bin, weighted by the cosine
        m_ambient_basis.assign(kAmbientBins * kFresnelTerms, 0.0);
        for (int m = 0; m < kFresnelTerms; ++m) {
            const auto mean = ambient_bin_means([&](double mu) {
                double h[kFresnelTerms] = {};
                m_fresnel.add(mu, 1.0, h);
                return h[m];
            });
            for (int b = 0; b < kAmbientBins; ++b) m_ambient_basis[b * kFresnelTerms + m] = mean[b];
        }
    }
    const IrradianceOctree tree(pts);
    const double diag_mm = std::max(scene_bounds(scene).diagonal() * mm, 1e-6);
    m_r0_mm = kInnerRadius * m_spacing_mm;
    m_log_step =
        std::log(std::max(diag_mm * 1.01, 10 * m_r0_mm) / m_r0_mm) / (m_bins - 1);  // the last bin past the diagonal

    // Lights of one chromaticity (the usual case) let the colour factor out of the binned
    // irradiance: a third of the table to store and to stream per candidate.
    const std::optional<Rgb> chroma = shared_chromaticity(scene);
    m_colours = chroma ? 1 : 3;
    m_chroma = chroma ? *chroma : Rgb(1.0 / 3, 1.0 / 3, 1.0 / 3);
    const std::size_t colours = static_cast<std::size_t>(m_colours), row_len = kFresnelTerms * colours;
    const CutRows rows = make_cut_rows(pts, tree, m_fresnel, colours, mm2, m_ambient_basis);
    const std::size_t S = rows.stride;
    const std::vector<float>& point_q = rows.point;
    const std::vector<float>& node_q = rows.node;
    CutBinning binning;
    binning.d2_min = static_cast<float>((m_r0_mm / mm) * (m_r0_mm / mm));
    binning.half_inv_step = static_cast<float>(0.5 / m_log_step);
    binning.offset = static_cast<float>((std::log(mm) - std::log(m_r0_mm)) / m_log_step);
    binning.bins = static_cast<std::size_t>(m_bins);

    // Camera samples that hit the object: the records.
    m_sample_weight = 1.0 / std::max(1, samples_per_pixel);
    const LargeVector<CameraSample> samples = camera_samples(scene, rays, pixels, samples_per_pixel);
    m_pixel_begin.assign(pixels.size() + 1, 0);
    LargeVector<const CameraSample*> records;
    records.reserve(samples.size());
    const std::size_t spp = static_cast<std::size_t>(std::max(1, samples_per_pixel));
    for (std::size_t p = 0; p < pixels.size(); ++p) {
        for (std::size_t s = 0; s < spp; ++s)
            if (samples[p * spp + s].hit) records.push_back(&samples[p * spp + s]);
        m_pixel_begin[p + 1] = static_cast<std::uint32_t>(records.size());
    }
    const std::size_t nr = records.size(), B = m_bins, L = m_lights;
    const std::size_t J = m_eta_nodes, K = m_dist_nodes;
    check_table_size(scene, opt, nr, B, row_len, L, J, K, ambient);
    m_cos_o.assign(nr, 0.f);
    // The binned tables are left unwritten here: store_binned_cut writes every record's rows, on
    // the workers, which then touch their pages first (huge_pages.h).
    m_binned_area.resize(nr * B);
    m_first_bin.assign(nr, 0);
    m_binned_irradiance.resize(nr * B * row_len);
    m_irradiance_here.assign(nr * row_len, 0.f);
    if (ambient) {
        m_binned_ambient.resize(nr * B * kFresnelTerms);
        m_ambient_here.assign(nr * kFresnelTerms, 0.f);
    }
    m_light.assign(nr * L, dipole_kernels::LightTerms{});
    m_single_begin.assign(nr * L + 1, 0);
    m_single_depth.assign(nr * L * kDepthLevels, 0);
    m_single_h_min.assign(nr * L, std::numeric_limits<float>::infinity());
    m_single.assign(J, {});
    // Reserved at their upper bound (every node of every light kept): the capacity is address
    // space only until written (the pages are touched by the resizes below), and the appends of
    // the chunks then never move the tables (that copying had run on one thread: 6% of a set-up).
    for (SingleTable& t : m_single) t.reserve(nr * L * K);
    // ds <= s_end <= 2 diag_mm: a power of two keeps the stored halves below 32,768 (1 for any
    // scene under 16 m across).
    m_ds_unit = std::exp2(std::max(0.0, std::ceil(std::log2(2 * diag_mm / 32768.0))));

    // Shadow rays answered per triangle, resolved to the irradiance points' spacing.
    const TriangleVisibility visibility(scene, rays, m_spacing_mm / mm);

    // Neighbouring records (consecutive, within cut_group_radius point spacings of the first) share
    // one descent of the octree (collect_cut): the cut that serves each of them.
    const double group_radius = opt.cut_group_radius * m_spacing_mm / mm;
    // The far fields shared between neighbouring pixels: each record that some shared one reads
    // (an anchor) keeps its far field's bins [far_b0, B) in far_rows, in record order.
    const SharedBins shared =
        shared_bins(scene, pixels, samples_per_pixel, records, opt.shared_bins_radius * m_spacing_mm / mm);
    // Of those anchors, the ones in columns 2 mod 4 take theirs in turn from the anchors two pixels
    // to their left and right (row_anchors), which bin their whole cut.
    const RowAnchors in_rows = row_anchors(scene, pixels, records, opt.shared_bins_radius * m_spacing_mm / mm);
    const std::vector<std::uint8_t>& in_row = in_rows.has;
    const std::vector<std::array<std::uint32_t, 2>>& row_from = in_rows.from;
    constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> anchor_slot(nr, kNoSlot);
    std::uint32_t anchors = 0;
    for (std::size_t r = 0; r < nr; ++r) {
        for (std::size_t i = 0; i < shared.count[r]; ++i)
            if (anchor_slot[shared.from[r][i]] == kNoSlot) anchor_slot[shared.from[r][i]] = anchors++;
        if (in_row[r])
            for (const std::uint32_t q : row_from[r])
                if (anchor_slot[q] == kNoSlot) anchor_slot[q] = anchors++;
    }
    const double near_units = opt.shared_bins_near * m_spacing_mm / mm;
    const NearField near{static_cast<float>(near_units * near_units), static_cast<float>(4 * near_units * near_units)};
    // The lowest bin a far entry (d >= near_units) reaches: its nearest bin's lower neighbour.
    float t_near = near.inner2;
    cut_bin_positions(&t_near, 1, binning);  // the bin position of d^2 = inner2, as the entries get it
    const std::size_t far_b0 = static_cast<std::size_t>(std::max(0.0f, std::floor(t_near - 0.01f) - 1));
    const std::size_t far_len = (B - far_b0) * S;  // an anchor's far field: bins [far_b0, B)
    LargeVector<float> far_rows(static_cast<std::size_t>(anchors) * far_len);
    auto far_of = [&](std::size_t q) { return far_rows.data() + anchor_slot[q] * far_len; };
    // The records that predict their single-scattering tables from their neighbours' (the same as
    // share their far field; DipoleCacheOptions::shared_single), node by node where those agree.
    // Their neighbours lie on the rows above and below, so the chunks then end after an even row
    // and keep that row's tables (`carry`) for the next chunk's first row.
    const std::size_t width = static_cast<std::size_t>(scene.camera.width);
    // predicts: 0 traced, 1 from the even pixels around it (shared_bins), 2 an even pixel from those
    // two pixels left and right of it in its row (row_anchors), which are traced.
    // (The chunks need the records in pixel order, as row_anchors does.)
    std::vector<std::uint8_t> predicts(nr, 0);
    if (opt.shared_single && std::is_sorted(pixels.begin(), pixels.end()))
        for (std::size_t r = 0; r < nr; ++r) predicts[r] = shared.count[r] > 0 ? 1 : in_row[r] ? 2 : 0;
    const bool any_predicts =
        std::find_if(predicts.begin(), predicts.end(), [](std::uint8_t p) { return p != 0; }) != predicts.end();
    std::vector<std::size_t> chunk_end;  // each chunk's end record
    if (!any_predicts) {
        for (std::size_t r = kChunk; r < nr; r += kChunk) chunk_end.push_back(r);
    } else {
        auto row = [&](std::size_t r) { return pixels[r] / width; };
        std::vector<std::size_t> after_even_row;  // where a chunk may end
        for (std::size_t r = 1; r < nr; ++r)
            if (row(r) != row(r - 1) && row(r - 1) % 2 == 0) after_even_row.push_back(r);
        std::size_t r0 = 0;
        for (std::size_t i = 0; i < after_even_row.size();) {
            // The last end within kChunk records, or the first beyond (a pair of rows longer than that).
            std::size_t e = i;
            while (e + 1 < after_even_row.size() && after_even_row[e + 1] <= r0 + kChunk) ++e;
            r0 = after_even_row[e];
            chunk_end.push_back(r0);
            i = e + 1;
        }
    }
    chunk_end.push_back(nr);
    std::size_t chunk_max = 0;
    for (std::size_t c = 0, r0 = 0; c < chunk_end.size(); r0 = chunk_end[c++])
        chunk_max = std::max(chunk_max, chunk_end[c] - r0);
    // Records are set up in chunks: the single-scattering tables of a chunk are built at full
    // size, pruned, then appended compacted, so the full tables never exist all at once.
    const std::size_t full_len = J * L * K * kSingleFields;
    LargeVector<float> full(chunk_max * full_len), carry;
    std::size_t carry_begin = 0, carry_end = 0;  // the records whose tables `carry` holds
    std::vector<std::uint64_t> chunk_keep(chunk_max * L);
    std::vector<float> chunk_scale(chunk_max * L);  // the factor of field 3 (|I_l(x_o)| or 1)
    std::vector<std::uint8_t> chunk_lit(chunk_max * L);  // store_lights' answers, per record and light
    std::vector<Rgb> chunk_i_here(chunk_max * L);
    std::vector<std::uint32_t> chunk_predicted(any_predicts ? chunk_max : 0);
    std::vector<std::size_t> group_begin;
    for (std::size_t c = 0, r0 = 0; c < chunk_end.size(); r0 = chunk_end[c++]) {
        const std::size_t r1 = chunk_end[c];
        std::fill(full.begin(), full.end(), 0.f);
        std::fill(chunk_keep.begin(), chunk_keep.end(), 0);
        group_begin.clear();
        for (std::size_t r = r0; r < r1;) {
            group_begin.push_back(r - r0);
            const Vec3& first = records[r]->hit->position;
            std::size_t e = r + 1;
            while (e < r1 && e - r < kCutGroupMax && length(records[e]->hit->position - first) <= group_radius) ++e;
            r = e;
        }
        group_begin.push_back(r1 - r0);
        m_cut_groups += group_begin.size() - 1;
        auto setup_record = [&](std::size_t rc, const CutEntries& cut, std::span<const std::uint32_t> candidates) {
            const std::size_t r = r0 + rc;
            float* tab = full.data() + rc * full_len;  // empty without lights (ambient light alone)
            const SurfaceHit& hit = *records[r]->hit;
            const Vec3& to_eye = records[r]->to_eye;
            const double cos_o = dot(hit.normal, to_eye);
            m_cos_o[r] = static_cast<float>(std::max(0.0, cos_o));

            // Lights at the shading point (highlight, control variate, single-scattering ratios),
            // kept for the chunk (a record that predicts its single scattering reads them below).
            const std::span<std::uint8_t> lit(chunk_lit.data() + rc * L, L);
            const std::span<Rgb> i_here(chunk_i_here.data() + rc * L, L);
            store_lights(scene, rays, r, hit, to_eye, lit.data(), i_here.data(), chunk_scale.data() + rc * L);

            // Multiple scattering: the fixed cut, binned onto the radii. The buffers are the
            // worker's, kept from record to record (a cut has thousands of entries); safe, as
            // nothing in this body waits on other tasks, so a worker never interleaves two.
            thread_local std::vector<float> acc;  // per bin: W_bm (row_len values), then the binned dA
            thread_local std::vector<float> cut_t, near_acc;
            thread_local SplitBuffers split;
            acc.assign(B * S, 0.0f);
            auto bin_near = S == 8 ? bin_near_field<8> : S == 16 ? bin_near_field<16> : bin_near_field<24>;
            if (shared.count[r] > 0 || in_row[r]) {
                // The near field only; the far field is its neighbours', added once they are binned.
                bin_near(cut, candidates, hit.position, binning, near, split, acc.data());
            } else {
                (S == 8    ? bin_entries<8>
                 : S == 16 ? bin_entries<16>
                           : bin_entries<24>)(cut, hit.position, binning, cut_t, acc.data());
                if (anchor_slot[r] != kNoSlot) {  // its far field for its neighbours: the whole less the near
                    near_acc.assign(B * S, 0.0f);
                    bin_near(cut, candidates, hit.position, binning, near, split, near_acc.data());
                    float* out = far_of(r);
                    for (std::size_t k = far_b0 * S; k < B * S; ++k) out[k - far_b0 * S] = acc[k] - near_acc[k];
                }
            }
            store_binned_cut(r, acc, S);
            if (ambient) store_ambient(r, ambient_geometry(scene, rays, hit, to_eye, ambient_rays));

            // Single scattering: the refracted view ray and the light paths, per eta node (where the
            // record predicts its table, once its neighbours' are filled: below).
            if (cos_o <= 0 || predicts[r]) return;
            const SingleGeometry geo{scene, rays, opt, J, L, K, mm, diag_mm, visibility};
            fill_single_table(geo, hit, to_eye, lit, i_here, tab);
            // Prune the nodes linear interpolation reproduces.
            for (std::size_t l = 0; l < L; ++l) chunk_keep[rc * L + l] = kept_single_nodes(tab, l, J, L, K);
        };
        parallel_for(
            group_begin.size() - 1,
            [&](std::size_t gi) {
                const std::size_t g0 = group_begin[gi], g1 = group_begin[gi + 1];
                // The group's centre and radius (one record: exactly its point and 0, its own cut).
                Vec3 centre(0, 0, 0);
                for (std::size_t rc = g0; rc < g1; ++rc) centre += records[r0 + rc]->hit->position;
                centre = centre / static_cast<double>(g1 - g0);
                double radius = 0;
                for (std::size_t rc = g0; rc < g1; ++rc)
                    radius = std::max(radius, length(records[r0 + rc]->hit->position - centre));
                // The worker's buffers (see acc in setup_record).
                thread_local CutEntries cut;
                thread_local std::vector<std::uint32_t> candidates;
                // Where a record shares (or is an anchor), the entries any member's near field can
                // hold; where every member shares, only those are collected (visit_cut_group's
                // reach: the same entries in the same order).
                bool split = false, near_only = true;
                for (std::size_t rc = g0; rc < g1; ++rc) {
                    const bool shares = shared.count[r0 + rc] > 0 || in_row[r0 + rc];
                    split = split || shares || anchor_slot[r0 + rc] != kNoSlot;
                    near_only = near_only && shares;
                }
                const double reach = std::sqrt(double(near.outer2)) + radius;
                (S == 8    ? collect_cut<8>
                 : S == 16 ? collect_cut<16>
                           : collect_cut<24>)(tree, centre, radius, options.max_solid_angle, point_q.data(),
                                              node_q.data(), cut,
                                              near_only ? reach : std::numeric_limits<double>::infinity());
                candidates.clear();
                if (split) near_candidates(cut, centre, reach, candidates);
                for (std::size_t rc = g0; rc < g1; ++rc) setup_record(rc, cut, candidates);
            },
            4);
        if (any_predicts) {
            // The predicting records, now that their neighbours' tables are filled: first the even
            // pixels from their row's (traced), then the others from the even pixels around them
            // (in this chunk or on the last row of the one before).
            for (const std::uint8_t pass : {std::uint8_t{2}, std::uint8_t{1}})
                parallel_for(
                    r1 - r0,
                    [&](std::size_t rc) {
                        const std::size_t r = r0 + rc;
                        const SurfaceHit& hit = *records[r]->hit;
                        if (predicts[r] != pass || dot(hit.normal, records[r]->to_eye) <= 0) return;
                        std::array<const float*, 4> nb{};
                        std::size_t n = pass == 1 ? shared.count[r] : 2;
                        for (std::size_t i = 0; i < n; ++i) {
                            const std::size_t q = pass == 1 ? shared.from[r][i] : row_from[r][i];
                            nb[i] = q >= r0 && q < r1                   ? full.data() + (q - r0) * full_len
                                    : q >= carry_begin && q < carry_end ? carry.data() + (q - carry_begin) * full_len
                                                                        : nullptr;
                            if (!nb[i]) n = 0;  // not at hand (no row between chunks): traced
                        }
                        float* tab = full.data() + rc * full_len;
                        const SingleGeometry geo{scene, rays, opt, J, L, K, mm, diag_mm, visibility};
                        chunk_predicted[rc] = static_cast<std::uint32_t>(fill_single_table(
                            geo, hit, records[r]->to_eye, {chunk_lit.data() + rc * L, L},
                            {chunk_i_here.data() + rc * L, L}, tab, std::span<const float* const>(nb.data(), n)));
                        for (std::size_t l = 0; l < L; ++l) chunk_keep[rc * L + l] = kept_single_nodes(tab, l, J, L, K);
                    },
                    16);
            for (std::size_t rc = 0; rc < r1 - r0; ++rc) {
                m_predicted_single_nodes += chunk_predicted[rc];
                m_predicted_single_records += chunk_predicted[rc] > 0;
            }
            std::fill(chunk_predicted.begin(), chunk_predicted.end(), 0u);
            // The chunk's last row (even) for the next chunk's first.
            std::size_t first = r1;
            while (first > r0 && pixels[first - 1] / width == pixels[r1 - 1] / width) --first;
            carry.resize((r1 - first) * full_len);
            std::copy(full.begin() + (first - r0) * full_len, full.begin() + (r1 - r0) * full_len, carry.begin());
            carry_begin = first, carry_end = r1;
        }
        append_single_nodes(r0, r1, full, chunk_keep, chunk_scale);
    }
    // The shared far fields, now that every anchor is binned: the mean of the record's neighbours',
    // first those of the anchors in columns 2 mod 4 (from anchors that bin their whole cut), kept
    // where others read them, then the others'.
    // Record r's far field, the mean of the anchors `from` (two or four), added to its tables.
    auto add_mean_far = [&](std::size_t r, std::span<const std::uint32_t> from) -> const std::vector<float>& {
        thread_local std::vector<float> mean;
        mean.assign(far_len, 0.0f);
        for (const std::uint32_t q : from) {
            const float* src = far_of(q);
            for (std::size_t k = 0; k < far_len; ++k) mean[k] += src[k];
        }
        const float w = 1.0f / static_cast<float>(from.size());  // 1/2 or 1/4: exact
        for (float& v : mean) v *= w;
        add_binned_rows(r, mean.data(), S, far_b0);
        return mean;
    };
    parallel_for(
        nr,
        [&](std::size_t r) {
            if (!in_row[r]) return;
            const std::vector<float>& mean = add_mean_far(r, row_from[r]);
            if (anchor_slot[r] != kNoSlot) std::copy(mean.begin(), mean.end(), far_of(r));
        },
        256);
    parallel_for(
        nr,
        [&](std::size_t r) {
            if (shared.count[r] > 0) add_mean_far(r, {shared.from[r].data(), shared.count[r]});
        },
        256);
    for (std::size_t r = 0; r < nr; ++r) m_shared_bin_records += shared.count[r] > 0 || in_row[r];
    MATFIT_CHECK_LE(static_cast<std::size_t>(m_single_begin.back()), std::size_t{0xffffffffu} / kSingleFields);
    // Fifteen more (zero) nodes past the last: single_one reads whole vectors of 16.
    for (SingleTable& t : m_single) t.pad_with_zeros(m_single_begin.back(), 15);
}

std::size_t DipoleCache::bytes() const {
    std::size_t single = 0;
    for (const SingleTable& t : m_single) single += t.bytes();
    return single +
           sizeof(float) *
               (m_cos_o.size() + m_binned_area.size() + m_binned_irradiance.size() + m_irradiance_here.size() +
                m_binned_ambient.size() + m_ambient_here.size() + m_single_h_min.size()) +
           sizeof(double) * m_ambient_basis.size() + sizeof(dipole_kernels::LightTerms) * m_light.size() +
           sizeof(std::uint32_t) * (m_single_begin.size() + m_pixel_begin.size()) + m_single_depth.size() +
           sizeof(std::uint16_t) * m_first_bin.size();
}

// The vectorised, runtime-dispatched kernels it calls are in dipole_kernels (multiple_mono; single
// scattering and the highlight terms come precomputed from shade_many). Always inlined: GCC had
// kept it a call in shade_many's loop over (pixel, candidate), and inlined there the candidate's
// branches and the record's loads fold into the loop (a generation's GA 0.9x, the same bits).
[[gnu::always_inline]] inline void DipoleCache::shade_record(std::size_t r, const DipoleMaterial& m,
                                                             const PerCandidate& pc, const Rgb& ambient,
                                                             const float* terms, const float* single,
                                                             const double* multiple, Rgb& out) const {
    const std::size_t B = m_bins, row_len = kFresnelTerms * m_colours;
    const double cos_o = m_cos_o[r];
    if (m.multiple) {
        double e_here[3] = {}, s_area[3] = {}, s_e[3] = {};
        const float* wa = &m_binned_area[r * B];
        const std::size_t first = m_first_bin[r];
        if (m_colours == 3) {
            for (std::size_t b = first; b < B; ++b)
                for (int c = 0; c < 3; ++c) s_area[c] += pc.rd_bins[c * B + b] * wa[b];
            const float* q = &m_irradiance_here[r * row_len];
            for (int mi = 0; mi < kFresnelTerms; ++mi)
                for (int c = 0; c < 3; ++c) e_here[c] += pc.fresnel[mi] * q[mi * 3 + c];
            // 24 independent float accumulators (8 entries x RGB): vectorisable without reassociation.
            const float* we = &m_binned_irradiance[r * B * row_len];
            const float* gv = pc.rd_fresnel.data();
            float acc[24] = {};
            for (std::size_t o = first * row_len; o < B * row_len; o += 24)
                for (int i = 0; i < 24; ++i) acc[i] += gv[o + i] * we[o + i];
            for (int i = 0; i < 24; ++i) s_e[i % 3] += acc[i];
        } else {
            // One chromaticity: E = chroma * (scalar); V_b = sum_m Ft(eta, c_m) W_bm, then per channel
            // sum_b Rd_c(r_b) V_b, eight bins at a time (independent accumulators, no reassociation).
            const float* q = &m_irradiance_here[r * row_len];
            double e = 0;
            for (int mi = 0; mi < kFresnelTerms; ++mi) e += pc.fresnel[mi] * q[mi];
            if (multiple) {  // multiple_scattering's lanes: the same sums
                for (int c = 0; c < 3; ++c) s_e[c] = multiple[c], s_area[c] = multiple[3 + c];
            } else {
                multiple_mono(&m_binned_irradiance[r * B * row_len], wa, pc.fresnel_f32.data(), pc.rd_bins.data(),
                              first, B, s_e, s_area);
            }
            for (int c = 0; c < 3; ++c) {
                s_e[c] *= m_chroma[c];
                e_here[c] = m_chroma[c] * e;
            }
        }
        if (!ambient.is_black()) {
            // The ambient table is scalar (the radiance is the candidate's): E and the binned sum
            // per channel times La, in the same kernel as one chromaticity.
            const float* q = &m_ambient_here[r * kFresnelTerms];
            double e = 0, s_amb[3], unused[3];
            for (int mi = 0; mi < kFresnelTerms; ++mi) e += pc.fresnel[mi] * q[mi];
            if (multiple && m_colours == 1) {
                for (int c = 0; c < 3; ++c) s_amb[c] = multiple[6 + c];
            } else {
                multiple_mono(&m_binned_ambient[r * B * kFresnelTerms], wa, pc.fresnel_f32.data(), pc.rd_bins.data(),
                              first, B, s_amb, unused);
            }
            for (int c = 0; c < 3; ++c) {
                e_here[c] += ambient[c] * e;
                s_e[c] += ambient[c] * s_amb[c];
            }
        }
        const double scale = terms[3] * pc.exit_scale;  // Ft(eta, cos_o) (record_terms)
        for (int c = 0; c < 3; ++c) out[c] += std::max(0.0, e_here[c] * (pc.rd_total[c] - s_area[c]) + s_e[c]) * scale;
    }
    if (m.specular) out += Rgb(terms[0], terms[1], terms[2]);  // the highlight (record_terms)
    if (m.single && cos_o > 0) {
        // single_scattering's integral over the lights, leaving through Ft(eta, cos_o) at the
        // candidate's own eta (record_terms), not interpolated between eta nodes: near eta = 1 the
        // exit transmittance at grazing views is no smooth function of eta (eta_at_node): with the
        // interpolated one the sphere's single scattering was 3.1% RMS off at eta 1.002, with the
        // exact one at most 2.2% near 1 (DipoleCache.SingleScatteringBetweenTheEtaNodes).
        const double ft_o = terms[3];
        for (int c = 0; c < 3; ++c)
            out[c] += m.sigma_s[c] * ft_o * (m_colours == 1 ? m_chroma[c] : 1.0) * single[c];
    }
}

// Per record and candidate of the block, sum_l s_l int g exp(-sigma_t h) ds (dipole_kernels::
// single_lanes; s_l = I_l(x_o) per channel, or 1 with one chromaticity, whose |I_l| is in the
// tables) into out[3 (c nr + r - r0) ..], in lanes of (record, candidate) pairs: candidates at one
// record when there are enough of them to fill the lanes, otherwise records of one candidate.
void DipoleCache::single_scattering(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                                    std::size_t r0, std::size_t nr, float* out) const {
    using namespace dipole_kernels;
    const std::size_t L = m_lights, J = static_cast<std::size_t>(m_eta_nodes), nc = ms.size();
    std::fill(out, out + 3 * nc * nr, 0.f);
    // Lane i's candidate and record (none: count 0 at every light).
    struct Lane {
        std::size_t c = 0, r = 0;
        bool active = false;
    };
    thread_local SingleLanes nodes;
    Lane lanes[kLanes];
    std::int32_t count[kLanes];
    float scale[3][kLanes], total[3][kLanes];
    const float ds_scale = kHalfScale * m_ds_unit;
    auto eta_weights = [&](const PerCandidate& pc, std::size_t& j0, std::size_t& j1, float& u, float& t) {
        j0 = static_cast<std::size_t>(pc.eta_node), j1 = J > 1 ? j0 + 1 : j0;
        t = J > 1 ? static_cast<float>(pc.eta_t) : 0.f, u = 1 - t;
    };
    // A candidate's constants (sigma_t, its reciprocal, Henyey-Greenstein's terms).
    auto constants_of = [](const DipoleMaterial& m) {
        OneConstants k;
        for (int c = 0; c < 3; ++c) {
            k.sigma_t[c] = static_cast<float>(m.sigma_s[c] + m.sigma_a[c]);
            k.inv_sigma_t[c] = 1.0f / k.sigma_t[c];
        }
        k.hg_c = static_cast<float>((1 - m.g) * (1 - m.g));
        k.hg_b = static_cast<float>(2 * m.g);
        k.hg_norm = static_cast<float>((1 - m.g * m.g) / (4 * kPi));
        return k;
    };
    // How many of light l's `all` nodes at a record (rl = r L + l; h_min their least s + s'_i) a
    // candidate integrates: none without single scattering or where nothing lies within its depth
    // (path limit: single_depth_mfp mean free paths), else all of them or as many as its depth
    // level asks for.
    auto node_count = [&](std::size_t rl, std::size_t all, float h_min, bool single, int level,
                          float limit) -> std::size_t {
        if (!single || all == 0 || h_min > limit) return 0;
        return level < 0 ? all : m_single_depth[rl * kDepthLevels + level];
    };
    // The same for lane i's candidate at its record.
    auto nodes_of = [&](const Lane& lane, std::size_t l) -> std::size_t {
        if (!lane.active || !(m_cos_o[lane.r] > 0)) return 0;
        const PerCandidate& pc = *pcs[lane.c];
        const std::size_t rl = lane.r * L + l;
        return node_count(rl, m_single_begin[rl + 1] - m_single_begin[rl], m_single_h_min[rl], ms[lane.c]->single,
                          pc.depth_level, pc.path_limit_mm);
    };
    auto light_scale = [&](const Lane& lane, std::size_t l, int c) {
        return m_colours == 1 ? 1.0f : m_light[lane.r * L + l].intensity[c];
    };
    auto finish = [&]() {
        for (std::size_t i = 0; i < kLanes; ++i)
            if (lanes[i].active)
                for (int c = 0; c < 3; ++c) out[3 * (lanes[i].c * nr + lanes[i].r - r0) + c] = total[c][i];
    };
    auto table_nodes = [&](std::size_t j, std::size_t first) {
        const SingleTable& tj = m_single[j];
        return SingleNodes{&tj.ds[first], &tj.h[first], &tj.one_minus_cos[first], &tj.factor[first]};
    };
    if (candidates_in_lanes(nc)) {
        // Candidates in the lanes, record by record: each node's tables broadcast to all of them.
        LaneConstants q{};
        auto set_constants = [&](std::size_t i, const OneConstants& k) {
            for (int c = 0; c < 3; ++c) q.sigma_t[c][i] = k.sigma_t[c], q.inv_sigma_t[c][i] = k.inv_sigma_t[c];
            q.hg_c[i] = k.hg_c, q.hg_b[i] = k.hg_b, q.hg_norm[i] = k.hg_norm;
        };
        for (std::size_t i = 0; i < kLanes; ++i) set_constants(i, constants_of(*ms[0]));  // idle lanes: finite
        // The candidates grouped into lanes by their lower eta node, then their depth: a group reads
        // the eta nodes its candidates span (each lane weighting all of them) and integrates as many
        // nodes as its deepest candidate asks for. Each lane's values are its own whatever the group
        // (zero weights add nothing), so the grouping changes no bits.
        thread_local std::vector<std::size_t> order;  // the worker's, as the tables' buffers (no allocation a block)
        order.resize(nc);
        for (std::size_t c = 0; c < nc; ++c) order[c] = c;
        auto depth_key = [&](std::size_t c) { return pcs[c]->depth_level < 0 ? kDepthLevels : pcs[c]->depth_level; };
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            if (pcs[a]->eta_node != pcs[b]->eta_node) return pcs[a]->eta_node < pcs[b]->eta_node;
            return depth_key(a) < depth_key(b);
        });
        for (std::size_t c0 = 0; c0 < nc; c0 += kLanes) {
            std::size_t j_lo = J, j_hi = 0;
            LaneWeights w{};
            for (std::size_t i = 0; i < kLanes; ++i) {
                lanes[i] = Lane{c0 + i < nc ? order[c0 + i] : 0, 0, c0 + i < nc};
                if (!lanes[i].active) continue;
                const std::size_t c = lanes[i].c;
                set_constants(i, constants_of(*ms[c]));
                std::size_t j0, j1;
                float u, t;
                eta_weights(*pcs[c], j0, j1, u, t);
                w.plain[j0][i] = u, w.ds[j0][i] = u * ds_scale, w.half[j0][i] = u * kHalfScale;
                w.plain[j1][i] += t, w.ds[j1][i] += t * ds_scale, w.half[j1][i] += t * kHalfScale;
                j_lo = std::min(j_lo, j0), j_hi = std::max(j_hi, j1);
            }
            // What nodes_of and light_scale ask of each lane, hoisted out of the record loop (the
            // lanes share their record): whether it integrates single scattering, its depth level
            // (-1: every node) and its path limit.
            bool lane_single[kLanes];
            int lane_level[kLanes];
            float lane_limit[kLanes];
            for (std::size_t i = 0; i < kLanes; ++i) {
                lane_single[i] = lanes[i].active && ms[lanes[i].c]->single;
                lane_level[i] = lane_single[i] ? pcs[lanes[i].c]->depth_level : -1;
                lane_limit[i] = lane_single[i] ? pcs[lanes[i].c]->path_limit_mm : 0.f;
            }
            SingleNodes tables[kMaxEtaNodes];
            for (std::size_t r = r0; r < r0 + nr; ++r) {
                for (Lane& lane : lanes) lane.r = r;
                std::fill(&total[0][0], &total[0][0] + 3 * kLanes, 0.f);
                if (!(m_cos_o[r] > 0)) {  // nodes_of: no lane integrates anything here
                    finish();
                    continue;
                }
                for (std::size_t l = 0; l < L; ++l) {
                    // nodes_of for every lane at once, from the record's values read once.
                    const std::size_t rl = r * L + l, all = m_single_begin[rl + 1] - m_single_begin[rl];
                    if (all < 2) continue;  // every lane's count would be below 2
                    const float h_min = m_single_h_min[rl];
                    std::int32_t most = 0;
                    for (std::size_t i = 0; i < kLanes; ++i) {
                        count[i] = static_cast<std::int32_t>(
                            node_count(rl, all, h_min, lane_single[i], lane_level[i], lane_limit[i]));
                        most = std::max(most, count[i]);
                    }
                    if (most < 2) continue;
                    for (int c = 0; c < 3; ++c) {  // light_scale: the lanes' record's, the same for all
                        const float v = m_colours == 1 ? 1.0f : m_light[rl].intensity[c];
                        for (std::size_t i = 0; i < kLanes; ++i) scale[c][i] = v;
                    }
                    const std::size_t first = m_single_begin[rl], n = static_cast<std::size_t>(most);
                    for (std::size_t j = j_lo; j <= j_hi; ++j) tables[j] = table_nodes(j, first);
                    fill_candidate_lanes(tables, j_lo, j_hi, n, w, nodes);
                    single_lanes(nodes, n, count, q, scale, total);
                }
                finish();
            }
        }
        return;
    }
    // Fewer candidates: each at each record on its own, the nodes in whole vectors (single_one,
    // the same bits as a lane).
    for (std::size_t c = 0; c < nc; ++c) {
        const OneConstants one = constants_of(*ms[c]);
        std::size_t j0, j1;
        float u, t;
        eta_weights(*pcs[c], j0, j1, u, t);
        const SingleNodes t0 = table_nodes(j0, 0), t1 = table_nodes(j1, 0);
        for (std::size_t r = r0; r < r0 + nr; ++r) {
            const Lane lane{c, r, true};
            float sum[3] = {};
            SingleRun runs[kMaxRunNodes / 2];
            std::size_t run_count = 0, node_total = 0;
            for (std::size_t l = 0; l < L; ++l) {
                const std::size_t n = nodes_of(lane, l);
                if (n < 2) continue;
                if (node_total + n > kMaxRunNodes) {  // as many lights as fit, in light order
                    single_one(t0, t1, runs, run_count, u, t, ds_scale, one, sum);
                    run_count = node_total = 0;
                }
                SingleRun& run = runs[run_count++];
                run.first = m_single_begin[r * L + l], run.n = n;
                for (int ch = 0; ch < 3; ++ch) run.scale[ch] = light_scale(lane, l, ch);
                node_total += n;
            }
            if (run_count > 0) single_one(t0, t1, runs, run_count, u, t, ds_scale, one, sum);
            for (int ch = 0; ch < 3; ++ch) out[3 * (c * nr + r - r0) + ch] = sum[ch];
        }
    }
}

// Per record and candidate of the block (one chromaticity), multiple_mono's sums in lanes of
// candidates (dipole_kernels::multiple_lanes, the same bits): out[kMultipleSums (c nr + r - r0) ..]
// = sum_b k_c(r_b) V_b and sum_b k_c(r_b) A_b per channel, then the ambient table's sum per channel
// (0 without ambient light).
void DipoleCache::multiple_scattering(std::span<const DipoleMaterial* const> ms,
                                      std::span<const PerCandidate* const> pcs, std::span<const Rgb> ambient,
                                      std::size_t r0, std::size_t nr, std::vector<double>& out) const {
    using namespace dipole_kernels;
    const std::size_t B = m_bins, nc = ms.size();
    out.assign(kMultipleSums * nc * nr, 0.0);
    thread_local std::vector<float> kc;
    float f[kFresnelTerms][kLanes];
    double s_e[3][kLanes], s_area[3][kLanes];
    for (std::size_t c0 = 0; c0 < nc; c0 += kLanes) {
        const std::size_t n_lanes = std::min(kLanes, nc - c0);
        if (!multiple_lane_inputs(ms, pcs, c0, n_lanes, B, f, kc)) continue;
        bool any_ambient = false;
        for (std::size_t i = 0; i < n_lanes; ++i)
            any_ambient |= ms[c0 + i]->multiple && !ambient.empty() && !ambient[c0 + i].is_black() && has_ambient_terms();
        for (std::size_t r = r0; r < r0 + nr; ++r) {
            const float* wa = &m_binned_area[r * B];
            const std::size_t first = m_first_bin[r];
            multiple_lanes(&m_binned_irradiance[r * B * kFresnelTerms], wa, f, kc.data(), first, B, true, s_e, s_area);
            for (std::size_t i = 0; i < n_lanes; ++i) {
                double* o = &out[kMultipleSums * ((c0 + i) * nr + r - r0)];
                for (int c = 0; c < 3; ++c) o[c] = s_e[c][i], o[3 + c] = s_area[c][i];
            }
            if (!any_ambient) continue;
            multiple_lanes(&m_binned_ambient[r * B * kFresnelTerms], wa, f, kc.data(), first, B, false, s_e, s_area);
            for (std::size_t i = 0; i < n_lanes; ++i)
                for (int c = 0; c < 3; ++c) out[kMultipleSums * ((c0 + i) * nr + r - r0) + 6 + c] = s_e[c][i];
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
    RadialProfile ch[3] = {{m.sigma_s.r, m.sigma_a.r, m.g, m.eta},
                           {m.sigma_s.g, m.sigma_a.g, m.g, m.eta},
                           {m.sigma_s.b, m.sigma_a.b, m.g, m.eta}};
    pc.fresnel = m_fresnel.coefficients(m.eta, m.diffuse_entry);
    for (int mi = 0; mi < kFresnelTerms; ++mi) pc.fresnel_f32[mi] = static_cast<float>(pc.fresnel[mi]);
    pc.rd_bins.resize(B * 3);
    if (m_colours == 3) pc.rd_fresnel.resize(B * kFresnelTerms * 3);  // only the per-channel tables need it
    for (int c = 0; c < 3; ++c) {
        const double cap = near_field_rd_cap(ch[c], m_spacing_mm);
        pc.rd_total[c] = ch[c].rd_total();
        for (std::size_t b = 0; b < B; ++b) {
            const double rd = std::min(ch[c].rd(m_r0_mm * std::exp(m_log_step * b)), cap);
            pc.rd_bins[c * B + b] = rd < 1e-30 ? 0.f : static_cast<float>(rd);  // no float denormals (slow)
        }
    }
    if (m_colours == 3)
        for (std::size_t b = 0; b < B; ++b)
            for (int mi = 0; mi < kFresnelTerms; ++mi)
                for (int c = 0; c < 3; ++c)
                    pc.rd_fresnel[(b * kFresnelTerms + mi) * 3 + c] =
                        static_cast<float>(pc.rd_bins[c * B + b] * pc.fresnel[mi]);
    // Single scattering from deeper along the view ray than single_depth_mfp mean free paths of the
    // least extinguished channel is left out (DipoleCacheOptions::single_depth_mfp).
    const double sigma_t_min =
        std::min({m.sigma_s.r + m.sigma_a.r, m.sigma_s.g + m.sigma_a.g, m.sigma_s.b + m.sigma_a.b});
    const double depth_mm = sigma_t_min > 0 ? m_opt.single_depth_mfp / sigma_t_min : INFINITY;
    if (std::isfinite(depth_mm)) {
        // The first level at or beyond depth_mm.
        int v = static_cast<int>(std::ceil(kDepthLevelsPerOctave * (std::log2(depth_mm) + 4)));
        while (v < kDepthLevels && depth_limit_mm(v) < depth_mm) ++v;
        pc.depth_level = v < kDepthLevels ? std::max(v, 0) : -1;
        pc.path_limit_mm = static_cast<float>(depth_mm);  // and so along the whole light path
    }
    pc.exit_scale = (m.diffuse_entry ? 1.0 - diffuse_fresnel_reflectance(m.eta) : 1.0) / kPi;
    pc.alpha = phong_exponent(m.highlight_angle_deg);
    if (m_eta_nodes > 1) {
        // Linear in eta_coordinate between the two nodes around eta (eta_at_node).
        const double lo = eta_coordinate(m_opt.eta_min), hi = eta_coordinate(m_opt.eta_max);
        const double u = std::clamp((eta_coordinate(m.eta) - lo) / (hi - lo), 0.0, 1.0) * (m_eta_nodes - 1);
        pc.eta_node = std::min(m_eta_nodes - 2, static_cast<int>(u));
        pc.eta_t = u - pc.eta_node;
    }
    return pc_ptr;
}

void DipoleCache::shade(const DipoleMaterial& m, const PerCandidate& pc, std::size_t begin, std::span<Rgb> out,
                        const Rgb& ambient) const {
    const DipoleMaterial* ms[1] = {&m};
    const PerCandidate* pcs[1] = {&pc};
    const Rgb as[1] = {ambient};
    shade_many(ms, pcs, begin, out.size(), out, as);
}

// shade_many for a generation (candidates in lanes, one chromaticity, no ambient light): single
// scattering first, as shade_many has it; then record by record the lanes' highlight terms
// (record_terms_lanes) and multiple scattering's sums (multiple_lanes), combined at once with
// shade_record's operations written out per lane, so that those sums never go through the
// [candidate][record] arrays and the candidates' values come from arrays, not through their
// pointers (the same values as shade_many's way: a generation 0.93x).
void DipoleCache::shade_generation(std::span<const DipoleMaterial* const> ms,
                                   std::span<const PerCandidate* const> pcs, std::size_t begin, std::size_t count,
                                   std::span<Rgb> out) const {
    using namespace dipole_kernels;
    const std::size_t r0 = m_pixel_begin[begin], nr = m_pixel_begin[begin + count] - r0, nc = ms.size();
    const std::size_t B = m_bins;
    thread_local std::vector<float> single;
    single.resize(3 * nr * nc);
    single_scattering(ms, pcs, r0, nr, single.data());
    thread_local std::vector<float> kc;
    for (std::size_t c0 = 0; c0 < nc; c0 += kLanes) {
        const std::size_t n_lanes = std::min(kLanes, nc - c0);
        // The lanes' inputs to record_terms_lanes and multiple_lanes, and shade_record's
        // per-candidate values, per lane.
        float eta[kLanes], alpha[kLanes], f[kFresnelTerms][kLanes];
        std::int32_t specular[kLanes];
        highlight_lanes(ms, pcs, c0, n_lanes, eta, alpha, specular);
        const bool any_multiple = multiple_lane_inputs(ms, pcs, c0, n_lanes, B, f, kc);
        double k_fresnel[kFresnelTerms][kLanes], k_exit[kLanes], k_rd[3][kLanes], k_sigma_s[3][kLanes];
        bool k_multiple[kLanes], k_specular[kLanes], k_single[kLanes];
        for (std::size_t i = 0; i < kLanes; ++i) {
            const std::size_t c = c0 + std::min(i, n_lanes - 1);
            const DipoleMaterial& m = *ms[c];
            const PerCandidate& pc = *pcs[c];
            for (int mi = 0; mi < kFresnelTerms; ++mi) k_fresnel[mi][i] = pc.fresnel[mi];
            k_exit[i] = pc.exit_scale;
            for (int ch = 0; ch < 3; ++ch) k_rd[ch][i] = pc.rd_total[ch], k_sigma_s[ch][i] = m.sigma_s[ch];
            k_multiple[i] = m.multiple, k_specular[i] = m.specular, k_single[i] = m.single;
        }
        float terms[4][kLanes];
        double s_e[3][kLanes] = {}, s_area[3][kLanes] = {};
        Rgb sum[kLanes];
        for (std::size_t p = begin; p < begin + count; ++p) {
            for (std::size_t i = 0; i < n_lanes; ++i) sum[i] = Rgb();
            for (std::uint32_t r = m_pixel_begin[p]; r < m_pixel_begin[p + 1]; ++r) {
                record_terms_lanes(&m_light[r * m_lights], m_cos_o[r], m_lights, eta, alpha, specular, terms);
                if (any_multiple)
                    multiple_lanes(&m_binned_irradiance[r * B * kFresnelTerms], &m_binned_area[r * B], f, kc.data(),
                                   m_first_bin[r], B, true, s_e, s_area);
                // shade_record's sum for one chromaticity, no ambient light and the sums above, its
                // operations in its order (the same bits: the golden fits and
                // Objective.TranslucentBatchEvaluationEqualsOneAtATime hold them to it), with the
                // candidate's values from the lanes' arrays instead of through its pointers.
                const float* q = &m_irradiance_here[r * kFresnelTerms];
                const bool lit = m_cos_o[r] > 0;
                for (std::size_t i = 0; i < n_lanes; ++i) {
                    double e = 0;
                    for (int mi = 0; mi < kFresnelTerms; ++mi) e += k_fresnel[mi][i] * q[mi];
                    const double scale = terms[3][i] * k_exit[i], ft_o = terms[3][i];
                    const float* one = &single[3 * (nr * (c0 + i) + r - r0)];
                    Rgb v;
                    for (int ch = 0; ch < 3; ++ch) {
                        if (k_multiple[i]) {
                            const double s = s_e[ch][i] * m_chroma[ch], e_here = m_chroma[ch] * e;
                            v[ch] += std::max(0.0, e_here * (k_rd[ch][i] - s_area[ch][i]) + s) * scale;
                        }
                        if (k_specular[i]) v[ch] += terms[ch][i];
                        if (k_single[i] && lit) v[ch] += k_sigma_s[ch][i] * ft_o * m_chroma[ch] * one[ch];
                    }
                    sum[i] += v;
                }
            }
            for (std::size_t i = 0; i < n_lanes; ++i) out[(c0 + i) * count + p - begin] = sum[i] * m_sample_weight;
        }
    }
}

void DipoleCache::shade_many(std::span<const DipoleMaterial* const> ms, std::span<const PerCandidate* const> pcs,
                             std::size_t begin, std::size_t count, std::span<Rgb> out,
                             std::span<const Rgb> ambient) const {
    MATFIT_CHECK_EQ(ms.size(), pcs.size());
    MATFIT_CHECK_EQ(out.size(), ms.size() * count);
    MATFIT_CHECK_LE(begin + count, pixel_count());
    MATFIT_CHECK(ambient.empty() || ambient.size() == ms.size());
    for (std::size_t c = 0; c < ambient.size(); ++c)
        if (!ambient[c].is_black() && !has_ambient_terms())
            throw InternalError("DipoleCache: ambient light, but the tables were built without it");
    // A batch a few candidates past a whole number of lane groups (the profile intervals' rounds:
    // one candidate from each of the 2n sides, 17-18 for the dipole) would spend a whole group of
    // lanes on those few: they are shaded on their own, record by record (each candidate's values
    // are its own either way: the same bits).
    using dipole_kernels::kLanes;
    if (const std::size_t tail = ms.size() % kLanes;
        ms.size() > kLanes && tail > 0 && !dipole_kernels::candidates_in_lanes(tail)) {
        const std::size_t head = ms.size() - tail;
        shade_many(ms.first(head), pcs.first(head), begin, count, out.first(head * count),
                   ambient.empty() ? ambient : ambient.first(head));
        shade_many(ms.subspan(head), pcs.subspan(head), begin, count, out.subspan(head * count),
                   ambient.empty() ? ambient : ambient.subspan(head));
        return;
    }
    // Per candidate, what its eta and highlight need of the block's records, vectorised.
    const std::size_t r0 = m_pixel_begin[begin], nr = m_pixel_begin[begin + count] - r0;
    const bool no_ambient = std::all_of(ambient.begin(), ambient.end(), [](const Rgb& a) { return a.is_black(); });
    if (nr > 0 && dipole_kernels::candidates_in_lanes(ms.size()) && m_colours == 1 && no_ambient) {
        shade_generation(ms, pcs, begin, count, out);
        return;
    }
    thread_local std::vector<float> terms;
    terms.resize(4 * nr * ms.size());
    const bool lanes = nr > 0 && dipole_kernels::candidates_in_lanes(ms.size());  // a generation
    if (lanes) {
        for (std::size_t c0 = 0; c0 < ms.size(); c0 += kLanes) {
            const std::size_t n_lanes = std::min(kLanes, ms.size() - c0);
            float eta[kLanes], alpha[kLanes], lane_terms[4][kLanes];
            std::int32_t specular[kLanes];
            highlight_lanes(ms, pcs, c0, n_lanes, eta, alpha, specular);
            for (std::size_t r = r0; r < r0 + nr; ++r) {
                record_terms_lanes(&m_light[r * m_lights], m_cos_o[r], m_lights, eta, alpha, specular, lane_terms);
                for (std::size_t i = 0; i < n_lanes; ++i)
                    for (int q = 0; q < 4; ++q) terms[4 * (nr * (c0 + i) + r - r0) + q] = lane_terms[q][i];
            }
        }
    } else {
        for (std::size_t c = 0; c < ms.size() && nr > 0; ++c)
            record_terms(m_light.data() + r0 * m_lights, m_cos_o.data() + r0, nr, m_lights,
                         static_cast<float>(ms[c]->eta), static_cast<float>(pcs[c]->alpha), ms[c]->specular,
                         terms.data() + 4 * nr * c);
    }
    // Single scattering of every record for every candidate, in lanes.
    thread_local std::vector<float> single;
    single.resize(3 * nr * ms.size());
    if (nr > 0) single_scattering(ms, pcs, r0, nr, single.data());
    // Multiple scattering's sums, for a generation with one chromaticity, in lanes of candidates.
    thread_local std::vector<double> multiple;
    const bool multiple_in_lanes = lanes && m_colours == 1;
    if (multiple_in_lanes) multiple_scattering(ms, pcs, ambient, r0, nr, multiple);
    for (std::size_t k = 0; k < count; ++k) {
        const std::size_t p = begin + k;
        for (std::size_t c = 0; c < ms.size(); ++c) {  // the same sums as shade(), candidate by candidate
            Rgb sum;
            for (std::uint32_t r = m_pixel_begin[p]; r < m_pixel_begin[p + 1]; ++r) {
                Rgb v;
                const std::size_t at = nr * c + r - r0;
                shade_record(r, *ms[c], *pcs[c], ambient.empty() ? Rgb() : ambient[c], &terms[4 * at],
                             &single[3 * at], multiple_in_lanes ? &multiple[kMultipleSums * at] : nullptr, v);
                sum += v;
            }
            out[c * count + k] = sum * m_sample_weight;
        }
    }
}

}  // namespace matfit
