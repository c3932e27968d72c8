// The layered plastic model (issue 16; docs/models.md, "Plastic"), evaluated as Mitsuba 3's
// `roughplastic` (src/bsdfs/roughplastic.cpp) so that the same parameters mean the same material
// there. With wi towards the eye, wo towards the light, h their half vector, per unit irradiance
// and including the cosine cos_o:
//   specular  ks F(eta, wi.h) D(h) G1(wi, h) G1(wo, h) / (4 cos_i)          (Walter et al. 2007 eq. 20)
//   diffuse   kd' t(cos_i) t(cos_o) cos_o / (pi eta^2),  kd' = kd / (1 - Fdr_int)  (or kd Fdr_int: nonlinear)
// t(mu): the energy the rough coating transmits from outside at mu, tabulated at 64 cosines and
// interpolated linearly (Mitsuba's MI_ROUGH_TRANSMITTANCE_RES, lerp_gather); Fdr_int: the
// coating's reflectance from inside, averaged over the hemisphere as Mitsuba does.
// Ambient light of radiance La (uniform, from every direction the object does not block):
//   La (kd' t(cos_i) / (pi eta^2) int t(cos) V cos dw  +  ks E(cos_i) V(mirror))
// with E(mu) the coating's directional albedo from outside; the cosine integral is kept per pixel
// in 8 bins of the cosine (ambient occlusion from Embree rays; exact where nothing is occluded).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "matfit/render/ambient.h"
#include "matfit/render/plastic_material.h"
#include "matfit/render/plastic_quadrature.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

// The coating's tables for one (alpha, eta), shared by the reference renderer and the fit path:
// the integrals (t(mu_j), E(mu_j), Fdr_int: plastic_quadrature.h) and what is derived from them.
struct PlasticCoating : CoatingIntegrals {
    static constexpr int kTable = kCoatingTable;               // cosines 0, 1/63, ..., 1 (Mitsuba: max(1e-6, mu))
    static constexpr int kAmbientBins = matfit::kAmbientBins;  // render/ambient.h
    double alpha = 0, eta = 0;
    // Per ambient bin, int t(mu) mu dmu / int mu dmu over the bin (the piecewise-linear t, exactly).
    std::array<double, kAmbientBins> ambient_transmittance{};

    // Linear interpolation in a table at cosine mu in [0, 1] (Mitsuba's lerp_gather).
    static double lerp(const std::array<double, kTable>& table, double mu);
    double t(double mu) const { return lerp(transmittance, mu); }
    double e(double mu) const { return lerp(reflectance, mu); }
    // kd' of the base seen through the coating: kd / (1 - Fdr_int), or kd / (1 - kd Fdr_int) when nonlinear.
    Rgb base(const PlasticMaterial& m) const;
};

// Computes the tables: the transmittance, the reflectance from outside and Fdr_int, integrals over
// the visible GGX normals (plastic_quadrature.h): interpolated in the grid that the build computes
// (plastic_grid.h) for alpha in [0.02, 1] and eta in [1.01, 3], by the 24 x 24 quadrature elsewhere.
PlasticCoating compute_plastic_coating(double alpha, double eta);
// The same, remembered for the last few (alpha, eta) pairs (thread-safe): the GA's children often
// inherit both from a parent.
std::shared_ptr<const PlasticCoating> plastic_coating(double alpha, double eta);

// The BSDF times the cosine to the light, per unit irradiance (Mitsuba's BSDF::eval): wi towards the
// eye, wo towards the light, n the shading normal; zero unless both are above the surface.
Rgb plastic_eval(const Vec3& wi, const Vec3& wo, const Vec3& n, const PlasticMaterial& m, const PlasticCoating& c);

// Reference shading (traces shadow and occlusion rays).
Rgb shade_plastic(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                  const PlasticMaterial& m, const PlasticCoating& coating, int ambient_rays);

namespace plastic_kernels {
// t(c) for n cosines c in [0, 1] from a coating's table t of PlasticCoating::kTable nodes, as
// PlasticCoating::lerp in single precision: x = 63 c, k = min(trunc(x), 62), out = fma(x - k, d_k,
// t_k) with the slopes d_k = t_{k+1} - t_k. lerp_table picks a version at run time: with AVX-512
// (MATFIT_AVX512_KERNELS, core/fast_math.h) the table and the slopes sit in four registers each and
// sixteen cosines are looked up by two-register permutes (GCC's generic tuning emits no gathers and
// reads a vectorised lookup lane by lane: it was half of a candidate's shading); otherwise the
// portable loop. Both do the same operations, so they give the same bits.
void lerp_table(const float* t, const float* d, const float* c, std::size_t n, float* out);
void lerp_table_portable(const float* t, const float* d, const float* c, std::size_t n, float* out);
}  // namespace plastic_kernels

// The fit path: per (sample, light) pair the geometry the material does not change, per sample the
// ambient geometry (only when the scene or the fit has ambient light). Every pixel has the same
// number of pairs (samples x lights; an unlit one weighs 0), kept as arrays of floats, slot-major
// (a (sample, light) slot's pairs for every pixel together): a block's pairs are shaded slot by slot
// in one branch-free loop (vectorised, with x86-64-v3 and v4 clones picked at load time), then
// summed per pixel down the slots with the pair count known to the compiler.
class PlasticTerms {
public:
    PlasticTerms(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels, int samples_per_pixel,
                 bool ambient, int ambient_rays);
    std::size_t size() const { return m_coverage.size(); }
    std::size_t bytes() const;
    // Radiance (before exposure) of pixels [begin, begin + out.size()) for one material.
    void shade(std::size_t begin, std::span<Rgb> out, const PlasticMaterial& m, const PlasticCoating& c,
               const Rgb& ambient) const;

    // Per pair, what the kernel reads (structure of arrays, 20 bytes a pair).
    struct Pairs {
        std::vector<float> weight;   // sample weight x falloff (1 / d^2) (x magnitude: one chromaticity)
        std::vector<float> cos_i;    // to the eye
        std::vector<float> cos_o;    // to the light
        std::vector<float> sin2_h;   // sin^2 of the half vector to the normal
        std::vector<float> i_dot_h;  // eye to the half vector
        void resize(std::size_t n);
        void set(std::size_t j, double weight, double cos_i, double cos_o, double sin2_h, double i_dot_h);
        void set_unlit(std::size_t j, double eye_cosine);  // weight 0, finite geometry (cos_i in (0, 1])
        std::size_t size() const { return cos_o.size(); }
    };

private:
    struct AmbientSample {
        float weight;  // the sample's weight
        float cos_i;
        float mirror_visible;
        float cosine[PlasticCoating::kAmbientBins];
    };
    std::vector<double> m_coverage;
    std::size_t m_slots = 0;   // pairs per pixel: samples x lights
    std::size_t m_lights = 0;  // lights (a sample's slots)
    // Every light of one chromaticity: it, the weights carrying the lights' magnitudes; else per
    // slot its light's RGB.
    std::optional<Rgb> m_chroma;
    std::vector<float> m_slot_colour;
    Pairs m_pairs;
    std::vector<std::uint32_t> m_ambient_begin;  // CSR, empty without ambient terms
    std::vector<AmbientSample> m_ambient;
};

}  // namespace matfit
