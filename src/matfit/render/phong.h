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

// Everything Phong shading needs that does not depend on the material, per visible pixel.
// kd enters linearly, so the diffuse part is one Rgb per pixel; the highlight keeps one
// (weight, R.V) pair per (sample, lit light) with R.V > 0.
struct PhongTerms {
    std::vector<std::uint32_t> pixel;           // image index of each visible pixel
    std::vector<Rgb> diffuse;                   // sum over samples (weight) and lights of v I_l max(0, N.L)
    std::vector<double> coverage;               // fraction of the pixel's samples that hit the object
    std::vector<std::uint32_t> specular_begin;  // CSR offsets into the two arrays below, size pixels + 1
    std::vector<Rgb> specular_weight;           // weight * v * I_l
    std::vector<double> specular_log_cosine;    // ln(R.V), R.V > 0: (R.V)^alpha = exp(alpha ln(R.V)), one exp, no pow
};

// `visible` lists the image indices to precompute (pixels whose centre ray hits the object).
PhongTerms precompute_phong_terms(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> visible,
                                  int samples_per_pixel);

// Radiance (before exposure) of visible pixels [begin, begin + out.size()) from the precomputed
// terms: the highlights' exps of a block are computed together in single precision (fast_expf,
// relative error of the block below 4e-6: the exponent alpha ln(R.V) rounded to float, at most 60
// in magnitude, then the polynomial), terms below exp(-60) skipped; vectorised, with an x86-64-v3
// clone picked at load time.
void phong_shade_block(const PhongTerms& t, std::size_t begin, std::span<Rgb> out, const PhongMaterial& m, double alpha,
                       const Rgb& ambient);

}  // namespace matfit
