// Shared by the benchmarks: the baseline a fit would pay without its cache, rendering the candidate
// with the reference renderer and then comparing it with the target.
#pragma once

#include <span>

#include "matfit/fit/objective.h"
#include "matfit/render/renderer.h"

namespace matfit::bench {

// The scene with its camera resized (the benchmarks' image sizes).
inline Scene at_size(Scene s, int size) {
    s.camera.width = s.camera.height = size;
    return s;
}

inline double reference_error(const Scene& scene, const RayScene& rays, const Material& candidate,
                              const Target& target, std::span<const std::uint32_t> pixels) {
    const Image img = render(scene, rays, candidate);
    double sum = 0;
    for (std::uint32_t p : pixels)
        sum += squared_distance(to_ycbcr(encode_for_comparison(img.at(p), false)),
                                to_ycbcr(srgb_encode(target.image.at(p))));
    return sum / static_cast<double>(pixels.size());
}

}  // namespace matfit::bench
