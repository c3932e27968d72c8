// Shared by the benchmarks: the baseline a fit would pay without its cache, rendering the candidate
// with the reference renderer and then comparing it with the target.
#pragma once

#include <span>

#include "matfit/fit/objective.h"
#include "matfit/optim/ga.h"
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

// A whole fit with the paper's settings (40 individuals, 50 generations, probabilities 0.8,
// Table 2 start), set-up included; the individuals of a generation run in parallel.
inline double paper_fit(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels,
                        const Material& model, const ParameterSpace& space, const Target& target) {
    const ShadingCache cache(scene, rays, pixels, model);
    const ImageObjective objective(cache, space, target);
    return optim::run_ga(objective, space.free_bounds(), space.free_paper_initial(), {}).best_error;
}

}  // namespace matfit::bench
