// Ambient light: a uniform environment of radiance La around the object, blocked where the object
// itself is in the way. What every model needs of it at a surface point is the cosine integral
// int V(w) f(cos) cos dw of some angular factor f (a coating's or a boundary's transmittance), so
// that integral is kept in 8 bins of the cosine: int over [b/8, (b+1)/8) of V cos dw, from
// cosine-distributed occlusion rays, and f enters per candidate as its mean over each bin weighted
// by the cosine (exact where nothing is occluded, whatever f).
#pragma once

#include <array>

#include "matfit/core/quadrature.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

inline constexpr int kAmbientBins = 8;  // cosine bins [b/8, (b+1)/8)

// Per bin, int over the bin of V(w) cos dw (unoccluded: pi ((b+1)^2 - b^2) / 64, pi in all), and
// the visibility of the eye's mirror direction.
struct AmbientGeometry {
    std::array<double, kAmbientBins> cosine{};
    double mirror_visible = 1;
};

// Traces `ray_count` cosine-distributed occlusion rays (a fixed pattern turned by a hash of the
// point, so the same point gives the same answer on every path); normal-map shapes cast no rays
// (unoccluded). `to_eye` is used for the mirror direction only.
AmbientGeometry ambient_geometry(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                                 int ray_count);

// Per bin, int f(mu) mu dmu / int mu dmu over the bin, by 8-point Gauss-Legendre (f smooth in a bin).
template <class F>
std::array<double, kAmbientBins> ambient_bin_means(F&& f) {
    static const GaussLegendre<8> gl;
    std::array<double, kAmbientBins> out{};
    for (int b = 0; b < kAmbientBins; ++b) {
        const double lo = double(b) / kAmbientBins, hi = double(b + 1) / kAmbientBins;
        double sum = 0;
        for (int q = 0; q < 8; ++q) {
            const double mu = lo + (hi - lo) * gl.x[q];
            sum += gl.w[q] * (hi - lo) * f(mu) * mu;
        }
        out[b] = sum / (0.5 * (hi * hi - lo * lo));
    }
    return out;
}

}  // namespace matfit
