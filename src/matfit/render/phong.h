// Phong shading (paper section 3.1.1, eq. 1, 2), exactly as the paper writes it:
//   I = ka Ia + sum_lights v (kd I_l max(0, N.L) + ks I_l max(0, R.V)^alpha),
// the specular term zero where N.L <= 0, R = 2 (N.L) N - L, V towards the eye, no 1/pi.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "matfit/render/material.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

// Radiance leaving `hit` towards the unit direction `to_eye` (reference path: traces shadow rays).
Rgb shade_phong(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                const PhongMaterial& m);

// Everything Phong shading needs that does not depend on the material, per visible pixel, in
// single precision and laid out so that a block of pixels is read as contiguous runs (issue 20).
// kd enters linearly, so the diffuse part is one RGB per pixel; the highlight keeps one
// (weight, ln R.V) pair per (sample, lit light) with R.V > 0, in `slots` slots per pixel (the most
// any pixel has; an unused slot weighs 0 and has ln R.V = kUnusedLogCosine, whose power is 0).
struct PhongTerms {
    static constexpr float kUnusedLogCosine = -100.0f;  // alpha >= 1: (R.V)^alpha < exp(-60), skipped
    std::vector<std::uint32_t> pixel;  // image index of each visible pixel
    std::size_t slots = 0;             // highlight pairs per pixel
    // [3][pixels], channel-major: sum over samples (weight) and lights of v I_l max(0, N.L)
    std::vector<float> diffuse;
    std::vector<float> coverage;  // fraction of the pixel's samples that hit the object
    // [slots][3][pixels]: weight * v * I_l; [slots][pixels]: ln(R.V), so (R.V)^alpha = exp(alpha ln(R.V))
    std::vector<float> specular_weight;
    std::vector<float> specular_log_cosine;
    std::size_t size() const { return pixel.size(); }
    std::size_t bytes() const {
        return sizeof(float) * (diffuse.size() + coverage.size() + specular_weight.size() + specular_log_cosine.size());
    }
};

// `visible` lists the image indices to precompute (pixels whose centre ray hits the object).
PhongTerms precompute_phong_terms(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> visible,
                                  int samples_per_pixel);

// Radiance (before exposure) of visible pixels [begin, begin + out.size()) (at most 256) from the
// precomputed terms, in single precision: the highlights' exps with fast_expf (relative error below
// 4e-6: the exponent alpha ln(R.V) in float, at most 60 in magnitude, then the polynomial), terms
// below exp(-60) zero; straight-line loops over the block that vectorise, with x86-64-v3 and v4 clones
// picked at load time.
inline constexpr std::size_t kPhongMaxBlock = 256;  // the most pixels phong_shade_block takes at once
void phong_shade_block(const PhongTerms& t, std::size_t begin, std::span<Rgb> out, const PhongMaterial& m, double alpha,
                       const Rgb& ambient);

}  // namespace matfit
