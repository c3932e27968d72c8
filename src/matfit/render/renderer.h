// Rendering entry points.
//  - render(): the reference renderer behind `matfit render`: traces every sample and shades it
//    directly from the model's equations.
//  - ShadingCache: the fit's fast path: traces once, keeps per visible pixel what the material does
//    not change, and shades any material of the same model from that.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "matfit/core/image.h"
#include "matfit/render/dipole.h"
#include "matfit/render/dipole_cache.h"
#include "matfit/render/material.h"
#include "matfit/render/phong.h"
#include "matfit/render/plastic.h"
#include "matfit/render/ray_scene.h"
#include "matfit/scene/scene.h"

namespace matfit {

struct RenderOptions {
    int samples_per_pixel = 1;        // 1: the pixel centre; more: R2 sub-pixel pattern, box filtered
    DipoleOptions dipole;             // translucent materials only
    DipoleCacheOptions dipole_cache;  // ShadingCache of a translucent material only
    // Ambient light (plastic): occlusion rays per point for its cosine integral, and whether the
    // ShadingCache keeps the ambient terms even when the scene has none (a fit with --fit-ambient).
    int ambient_rays = 32;
    bool ambient_terms = false;

    // "" when valid, else "name: value: what is expected", named as the CLI's flags.
    std::string validate() const;
};

// Image indices (y * width + x) of the pixels whose centre ray hits an object, in raster order.
std::vector<std::uint32_t> visible_pixels(const Scene& scene, const RayScene& rays);

// Linear radiance times the scene's exposure; background 0.
Image render(const Scene& scene, const RayScene& rays, const Material& material, const RenderOptions& options = {});

class ShadingCache {
public:
    // `model` names which model's terms to keep (a material of that model: only its type is used).
    ShadingCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels, const Material& model,
                 const RenderOptions& options = {});

    std::size_t size() const { return m_pixels.size(); }
    // Memory held by the precomputed terms (reported where large: the translucent tables; 0 for Phong).
    std::size_t bytes() const;
    std::span<const std::uint32_t> pixels() const { return m_pixels; }

    // Radiance times exposure of every cached pixel, in the order of pixels().
    void shade(const Material& material, std::span<Rgb> out, const Rgb* ambient = nullptr) const;
    // The same, handed over in consecutive blocks of at most kBlock pixels (the first at index
    // `begin`), so that a caller can consume each block while it is in cache and never hold a
    // whole candidate image (the objective's fused shade-and-compare).
    static constexpr std::size_t kBlock = 256;
    static_assert(kBlock <= kPhongMaxBlock, "the Phong kernel's buffers hold one block");
    using BlockConsumer = std::function<void(std::size_t begin, std::span<const Rgb> block)>;
    // parallel: blocks are shaded on all workers and `consume` is called concurrently (for
    // different blocks); the block boundaries are the same either way.
    void shade_blocks(const Material& material, const BlockConsumer& consume, bool parallel = false,
                      const Rgb* ambient = nullptr) const;
    // The same blocks for several materials of the cached model at once: consume(i, begin, block)
    // for material i, with the values shade_blocks() gives it. Each block's precomputed terms are
    // read once for all of them (a generation's evaluation; translucent tables are large).
    // `ambient`: per material, the ambient radiance to shade it under (a fit's candidates); empty:
    // the scene's for all.
    using ManyBlockConsumer = std::function<void(std::size_t material, std::size_t begin, std::span<const Rgb> block)>;
    void shade_blocks_many(std::span<const Material> materials, const ManyBlockConsumer& consume, bool parallel = false,
                           std::span<const Rgb> ambient = {}) const;
    // A full image (background 0) of `material` from the cache (under `ambient` if given, else the scene's).
    Image image(const Material& material, const Rgb* ambient = nullptr) const;

    // The model whose terms are cached.
    const char* model() const;

private:
    // Per model of the list, its precomputed terms (ModelTraits<M>::Cache); the alternative is the
    // cached model's.
    template <class V>
    struct CacheOf;
    template <class... M>
    struct CacheOf<std::variant<M...>> {
        using type = std::variant<std::shared_ptr<const typename ModelTraits<M>::Cache>...>;
    };
    template <class M>
    void shade_model_blocks(std::span<const Material> materials, const ManyBlockConsumer& consume, bool parallel,
                            std::span<const Rgb> ambient) const;

    const Scene* m_scene;
    std::vector<std::uint32_t> m_pixels;
    typename CacheOf<Material>::type m_cache;
};

}  // namespace matfit
