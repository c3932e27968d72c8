// The translucent fit's highlight and exit terms (dipole_kernels.h: record_terms and its lanes),
// compiled without FMA contraction (CMakeLists.txt): a generation evaluates them vectorised over
// its candidates, one candidate at a time scalar over records, and the compiler fuses a product
// into an addition differently in the two, so with fusing allowed the two gave a candidate
// different last bits; every operation rounded on its own, both give the same.
#include <algorithm>
#include <cmath>

#include "matfit/core/fast_math.h"
#include "matfit/render/dipole_kernels.h"

namespace matfit::dipole_kernels {

namespace {

// Fr(eta, c) in single precision (record_terms).
// c in [1e-6, 1] (fresnel_fr_f clamps it).
[[gnu::always_inline]] inline float fresnel_fr_clamped(float eta, float c) {
    const float inv_eta = 1.0f / eta;
    const float sin_t2 = (1 - c * c) * inv_eta * inv_eta;  // < 1: no total internal reflection from outside
    const float cos_t = std::sqrt(1 - sin_t2);
    const float ns = c - eta * cos_t, ds = c + eta * cos_t, np = eta * c - cos_t, dp = eta * c + cos_t;
    const float ds2 = ds * ds, dp2 = dp * dp;
    return (ns * ns * dp2 + np * np * ds2) / (2.0f * ds2 * dp2);
}
inline float clamp_cosine(float c) { return std::min(1.0f, std::max(1e-6f, c)); }
[[gnu::always_inline]] inline float fresnel_fr_f(float eta, float c) { return fresnel_fr_clamped(eta, clamp_cosine(c)); }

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

// record_terms for kLanes candidates at one record (dipole_kernels.h): the same operations per lane.
MATFIT_TARGET_CLONES
void record_terms_lanes(const LightTerms* lights, float cos_o, std::size_t L, const float* eta_in, const float* alpha_in,
                        const std::int32_t* specular, float (*out)[kLanes]) {
    float eta[kLanes], alpha[kLanes], on[kLanes], s[3][kLanes] = {};
    for (std::size_t i = 0; i < kLanes; ++i) eta[i] = eta_in[i], alpha[i] = alpha_in[i], on[i] = specular[i] != 0;
    for (std::size_t l = 0; l < L; ++l) {
        const LightTerms li = lights[l];
        if (!(li.n_dot_l > 0)) continue;  // the light does not reach x_o: w = 0 in every lane
        // (the cosines clamped once: clamping the same value in every lane kept the loop scalar)
        const float n_dot_l = clamp_cosine(li.n_dot_l);
        for (std::size_t i = 0; i < kLanes; ++i) {
            const float w = fresnel_fr_clamped(eta[i], n_dot_l) * fast_expf(std::max(-100.0f, alpha[i] * li.log_r_dot_v));
            const float w_on = pick(on[i] != 0, w, 0.0f);
            s[0][i] += li.intensity[0] * w_on;
            s[1][i] += li.intensity[1] * w_on;
            s[2][i] += li.intensity[2] * w_on;
        }
    }
    float exit[kLanes];
    const float c_o = clamp_cosine(cos_o);
    for (std::size_t i = 0; i < kLanes; ++i) exit[i] = 1 - fresnel_fr_clamped(eta[i], c_o);
    for (std::size_t i = 0; i < kLanes; ++i) out[0][i] = s[0][i], out[1][i] = s[1][i], out[2][i] = s[2][i];
    for (std::size_t i = 0; i < kLanes; ++i) out[3][i] = exit[i];
}

}  // namespace matfit::dipole_kernels
