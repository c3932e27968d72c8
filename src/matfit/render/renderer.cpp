#include "matfit/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/parallel.h"
#include "matfit/render/lighting.h"
#include "matfit/render/material_io.h"

namespace matfit {

std::string RenderOptions::validate() const {
    std::ostringstream os;
    if (samples_per_pixel < 1)
        os << "spp: " << samples_per_pixel << ": expected at least 1 sample per pixel";
    else if (!(dipole.max_solid_angle >= 0 && dipole.max_solid_angle < 4 * kPi))
        os << "max-solid-angle: " << dipole.max_solid_angle
           << ": expected a solid angle in [0, 4 pi) steradians (0 = brute force)";
    else if (!(dipole.max_spacing_mm > 0 && std::isfinite(dipole.max_spacing_mm)))
        os << "max-spacing: " << dipole.max_spacing_mm << ": expected a point spacing > 0 (mm)";
    else if (dipole.single.samples < 1)
        os << "single-samples: " << dipole.single.samples << ": expected at least 1";
    else if (!(dipole_cache.max_mib > 0))
        os << "max-cache-mib: " << dipole_cache.max_mib << ": expected a size > 0 (MiB)";
    return os.str();
}

std::vector<std::uint32_t> visible_pixels(const Scene& scene, const RayScene& rays) {
    const Camera& cam = scene.camera;
    const CameraFrame frame = camera_frame(cam);
    std::vector<std::uint8_t> hit(static_cast<std::size_t>(cam.width) * cam.height);
    parallel_for(static_cast<std::size_t>(cam.height), [&](std::size_t y) {
        for (int x = 0; x < cam.width; ++x)
            hit[y * cam.width + x] = rays.intersect(camera_ray(cam, frame, x + 0.5, y + 0.5)).has_value();
    });
    std::vector<std::uint32_t> out;
    for (std::size_t i = 0; i < hit.size(); ++i)
        if (hit[i]) out.push_back(static_cast<std::uint32_t>(i));
    return out;
}

Image render(const Scene& scene, const RayScene& rays, const Material& material, const RenderOptions& options) {
    const Camera& cam = scene.camera;
    const CameraFrame frame = camera_frame(cam);
    const int spp = std::max(1, options.samples_per_pixel);
    Image img(cam.width, cam.height);
    const std::unique_ptr<const ReferenceShader> shader = std::visit(
        [&](const auto& m) { return ModelTraits<std::decay_t<decltype(m)>>::reference(scene, rays, m, options); },
        material);
    parallel_for(static_cast<std::size_t>(cam.height), [&](std::size_t y) {
        for (int x = 0; x < cam.width; ++x) {
            Rgb sum;
            for (int s = 0; s < spp; ++s) {
                double dx, dy;
                pixel_sample(s, spp, dx, dy);
                const Ray ray = camera_ray(cam, frame, x + dx, y + dy);
                const auto hit = rays.intersect(ray);
                if (!hit) continue;
                sum += shader->shade(*hit, -ray.direction);
            }
            img.set(x, static_cast<int>(y), sum * (scene.exposure / spp));
        }
    });
    return img;
}

ShadingCache::ShadingCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels,
                           const Material& model, const RenderOptions& options)
    : m_scene(&scene), m_pixels(pixels.begin(), pixels.end()) {
    std::visit(
        [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            m_cache = ModelTraits<M>::build_cache(scene, rays, m_pixels, options);
        },
        model);
}

const char* ShadingCache::model() const {
    return std::visit(
        [](const auto& c) {
            using Cache = std::remove_const_t<typename std::decay_t<decltype(c)>::element_type>;
            const char* name = nullptr;
            for_each_model([&]<class M>(std::type_identity<M>) {
                if (std::is_same_v<typename ModelTraits<M>::Cache, Cache>) name = ModelTraits<M>::name;
            });
            return name;
        },
        m_cache);
}

std::size_t ShadingCache::bytes() const {
    return std::visit(
        [](const auto& c) {
            using Cache = std::remove_const_t<typename std::decay_t<decltype(c)>::element_type>;
            std::size_t bytes = 0;
            for_each_model([&]<class M>(std::type_identity<M>) {
                if constexpr (std::is_same_v<typename ModelTraits<M>::Cache, Cache>)
                    bytes = ModelTraits<M>::cache_bytes(*c);
            });
            return bytes;
        },
        m_cache);
}

void ShadingCache::shade_blocks(const Material& material, const BlockConsumer& consume, bool parallel,
                                const Rgb* ambient) const {
    shade_blocks_many(
        std::span<const Material>(&material, 1),
        [&](std::size_t, std::size_t begin, std::span<const Rgb> block) { consume(begin, block); }, parallel,
        ambient ? std::span<const Rgb>(ambient, 1) : std::span<const Rgb>());
}

void ShadingCache::shade_blocks_many(std::span<const Material> materials, const ManyBlockConsumer& consume,
                                     bool parallel, std::span<const Rgb> ambient) const {
    if (materials.empty()) return;
    for (const Material& m : materials)
        if (m.index() != m_cache.index())
            throw InternalError(std::string("ShadingCache: a ") + model_name(m) + " material, but the cache holds " +
                                model() + " terms");
    std::visit(
        [&](const auto& first) {
            shade_model_blocks<std::decay_t<decltype(first)>>(materials, consume, parallel, ambient);
        },
        materials.front());
}

template <class M>
void ShadingCache::shade_model_blocks(std::span<const Material> materials, const ManyBlockConsumer& consume,
                                      bool parallel, std::span<const Rgb> ambient_override) const {
    using Traits = ModelTraits<M>;
    const auto& cache = *std::get<std::shared_ptr<const typename Traits::Cache>>(m_cache);
    const std::size_t n = m_pixels.size(), blocks = (n + kBlock - 1) / kBlock, count = materials.size();
    const double exposure = m_scene->exposure;
    // Per material, once: its per-candidate constants; a generation's in parallel (each its own,
    // so the same values whatever the threads: a plastic coating's tables are a fifth of its
    // generation's work, which had run on one core).
    std::vector<const M*> ms;
    for (const Material& m : materials) ms.push_back(&std::get<M>(m));
    std::vector<typename Traits::Prepared> prepared(count);
    auto prepare = [&](std::size_t i) { prepared[i] = Traits::prepare(cache, *ms[i]); };
    if (const auto workers = static_cast<std::size_t>(worker_threads()); parallel && count > 1 && workers > 1)
        parallel_for(count, prepare, (count + workers - 1) / workers);  // one task a worker
    else
        for (std::size_t i = 0; i < count; ++i) prepare(i);
    MATFIT_CHECK(ambient_override.empty() || ambient_override.size() == count);
    std::vector<Rgb> scene_ambient;  // only when no candidate brings its own (no copy of theirs)
    if (ambient_override.empty()) scene_ambient.assign(count, m_scene->ambient);
    const std::span<const Rgb> ambient = ambient_override.empty() ? std::span<const Rgb>(scene_ambient) : ambient_override;
    auto one = [&](std::size_t b) {
        const std::size_t begin = b * kBlock, len = std::min(kBlock, n - begin);
        // No allocation per block: one buffer per worker (safe: nothing in here waits on other tasks,
        // so a worker never starts another block of this loop while one is in use).
        thread_local std::vector<Rgb> buffer;
        if (buffer.size() < count * len) buffer.resize(count * len);
        const std::span<Rgb> out(buffer.data(), count * len);
        Traits::shade_block(cache, *m_scene, ms, prepared, ambient, begin, len, out);
        if (exposure != 1.0)
            for (Rgb& v : out) v *= exposure;
        for (std::size_t i = 0; i < count; ++i) consume(i, begin, std::span<const Rgb>(out).subspan(i * len, len));
    };
    if (parallel)
        parallel_for(blocks, one);
    else
        for (std::size_t b = 0; b < blocks; ++b) one(b);
}
void ShadingCache::shade(const Material& material, std::span<Rgb> out, const Rgb* ambient) const {
    MATFIT_CHECK_EQ(out.size(), m_pixels.size());
    shade_blocks(
        material,
        [&](std::size_t begin, std::span<const Rgb> block) {
            std::copy(block.begin(), block.end(), out.begin() + static_cast<std::ptrdiff_t>(begin));
        },
        false, ambient);
}

Image ShadingCache::image(const Material& material, const Rgb* ambient) const {
    std::vector<Rgb> rad(m_pixels.size());
    shade(material, rad, ambient);
    Image img(m_scene->camera.width, m_scene->camera.height);
    for (std::size_t k = 0; k < m_pixels.size(); ++k) img.set(m_pixels[k], rad[k]);
    return img;
}

}  // namespace matfit
