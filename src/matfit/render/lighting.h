// Direct illumination geometry shared by every model: the direction to each light, the light's
// incident scale I_l at the point, and shadow-ray visibility (Embree occlusion query).
#pragma once

#include <cmath>
#include <limits>
#include <optional>

#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

struct Incidence {
    Vec3 to_light;    // unit direction from the point towards the light (the paper's L)
    Rgb intensity;    // I_l: point light intensity / d^2 (d in scene units), or directional irradiance
    double distance;  // to the light, scene units (infinite for directional lights)
};

inline Incidence incidence(const Light& light, const Vec3& p) {
    if (const auto* pl = std::get_if<PointLight>(&light)) {
        const Vec3 d = pl->position - p;
        const double dist = length(d);
        return {d / dist, pl->intensity * (1.0 / (dist * dist)), dist};
    }
    const auto& dl = std::get<DirectionalLight>(light);
    return {-dl.direction, dl.irradiance, std::numeric_limits<double>::infinity()};
}

// A light's RGB: a point light's intensity, a directional light's irradiance (what Incidence's
// intensity scales by the falloff).
inline Rgb light_colour(const Light& light) {
    if (const auto* pl = std::get_if<PointLight>(&light)) return pl->intensity;
    return std::get<DirectionalLight>(light).irradiance;
}

// The chromaticity (colour / the sum of its channels) every light of the scene shares, or none
// when two differ (lights of zero intensity do not count; none lit: a neutral one).
inline std::optional<Rgb> shared_chromaticity(const Scene& scene) {
    Rgb first;
    for (const Light& light : scene.lights) {
        const Rgb i = light_colour(light);
        const double sum = i.r + i.g + i.b;
        if (sum <= 0) continue;
        const Rgb chroma = i * (1.0 / sum);
        if (first.r + first.g + first.b == 0)
            first = chroma;
        else if (std::abs(chroma.r - first.r) + std::abs(chroma.g - first.g) + std::abs(chroma.b - first.b) > 1e-12)
            return std::nullopt;
    }
    return first.r + first.g + first.b > 0 ? first : Rgb(1.0 / 3, 1.0 / 3, 1.0 / 3);
}

// True when the light reaches the point (nothing blocks the shadow ray).
inline bool visible(const RayScene& rays, const SurfaceHit& hit, const Incidence& inc) {
    return !rays.occluded(rays.offset_origin(hit, inc.to_light), inc.to_light, inc.distance);
}

// Sub-pixel sample positions: the pixel centre for one sample, else the R2 low-discrepancy
// sequence (Roberts 2018), deterministic and well spread for any count.
inline void pixel_sample(int index, int count, double& dx, double& dy) {
    if (count <= 1) {
        dx = dy = 0.5;
        return;
    }
    constexpr double a1 = 0.7548776662466927, a2 = 0.5698402909980532;
    dx = 0.5 + a1 * index;
    dy = 0.5 + a2 * index;
    dx -= static_cast<long long>(dx);
    dy -= static_cast<long long>(dy);
}

}  // namespace matfit
