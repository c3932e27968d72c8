#include "matfit/render/ambient.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "matfit/core/rng.h"
#include "matfit/render/lighting.h"

namespace matfit {

AmbientGeometry ambient_geometry(const Scene& scene, const RayScene& rays, const SurfaceHit& hit, const Vec3& to_eye,
                                 int ray_count) {
    constexpr int kBins = kAmbientBins;
    AmbientGeometry g;
    for (int b = 0; b < kBins; ++b) g.cosine[b] = kPi * double((b + 1) * (b + 1) - b * b) / (kBins * kBins);
    if (hit.shape >= 0 && std::holds_alternative<NormalMap>(scene.shapes[static_cast<std::size_t>(hit.shape)]))
        return g;  // a normal map has no geometry to occlude with
    const Vec3& n = hit.normal;
    const Vec3 mirror = reflect(to_eye, n);
    g.mirror_visible = dot(mirror, hit.geometric_normal) > 0 &&
                       !rays.occluded(rays.offset_origin(hit, mirror), mirror, std::numeric_limits<double>::infinity());
    // A frame about the shading normal (Duff et al. 2017's branchless basis).
    const double sign = std::copysign(1.0, n.z), a = -1 / (sign + n.z), bxy = n.x * n.y * a;
    const Vec3 t1{1 + sign * n.x * n.x * a, sign * bxy, -sign * n.x}, t2{bxy, sign + n.y * n.y * a, -n.y};
    // The R2 pattern (lighting.h's pixel_sample) turned by a hash of the point.
    Rng rng(std::bit_cast<std::uint64_t>(hit.position.x), std::bit_cast<std::uint64_t>(hit.position.y),
            std::bit_cast<std::uint64_t>(hit.position.z), 0xa3b1);
    const double u0 = rng.uniform(0, 1), v0 = rng.uniform(0, 1);
    int rays_in[kBins] = {}, visible_in[kBins] = {};
    for (int k = 0; k < ray_count; ++k) {
        double u, v;
        pixel_sample(k, std::max(2, ray_count), u, v);
        u = std::fmod(u + u0, 1.0);
        v = std::fmod(v + v0, 1.0);
        // Cosine-distributed (Malley): cos = sqrt(1 - u).
        const double cos_t = std::sqrt(1 - u), sin_t = std::sqrt(u), phi = 2 * kPi * v;
        const Vec3 dir = normalize(sin_t * std::cos(phi) * t1 + sin_t * std::sin(phi) * t2 + cos_t * n);
        const int b = std::min(kBins - 1, static_cast<int>(cos_t * kBins));
        ++rays_in[b];
        if (dot(dir, hit.geometric_normal) > 0 &&
            !rays.occluded(rays.offset_origin(hit, dir), dir, std::numeric_limits<double>::infinity()))
            ++visible_in[b];
    }
    // Each bin's exact unoccluded value times the visible fraction of its rays (a ratio estimator:
    // never negative nor above the unoccluded value, exact where nothing is blocked). A bin no ray
    // fell in (the grazing ones hold 1/64, 3/64, ... of the rays) takes the fraction of the nearest
    // steeper bin that has rays.
    double fraction = 1;
    for (int b = kBins - 1; b >= 0; --b) {
        if (rays_in[b] > 0) fraction = double(visible_in[b]) / rays_in[b];
        g.cosine[b] *= fraction;
    }
    return g;
}

}  // namespace matfit
