#include "matfit/render/renderer.h"

#include <algorithm>
#include <memory>

#include "matfit/core/error.h"
#include "matfit/core/parallel.h"
#include "matfit/render/lighting.h"

namespace matfit {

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
    std::unique_ptr<DipoleRenderer> dipole;
    if (const auto* d = std::get_if<DipoleMaterial>(&material)) {
        dipole = std::make_unique<DipoleRenderer>(scene, rays, dipole_spacing(*d, scene.unit_mm, options.dipole),
                                                  options.dipole);
        dipole->set_material(*d);
    }
    parallel_for(static_cast<std::size_t>(cam.height), [&](std::size_t y) {
        for (int x = 0; x < cam.width; ++x) {
            Rgb sum;
            for (int s = 0; s < spp; ++s) {
                double dx, dy;
                pixel_sample(s, spp, dx, dy);
                const Ray ray = camera_ray(cam, frame, x + dx, y + dy);
                const auto hit = rays.intersect(ray);
                if (!hit) continue;
                if (const auto* p = std::get_if<PhongMaterial>(&material))
                    sum += shade_phong(scene, rays, *hit, -ray.direction, *p);
                else
                    sum += dipole->shade(*hit, -ray.direction);
            }
            img.set(x, static_cast<int>(y), sum * (scene.exposure / spp));
        }
    });
    return img;
}

ShadingCache::ShadingCache(const Scene& scene, const RayScene& rays, std::span<const std::uint32_t> pixels,
                           const Material& model, const RenderOptions& options)
    : m_scene(&scene), m_pixels(pixels.begin(), pixels.end()) {
    std::visit([&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, PhongMaterial>)
            m_phong = precompute_phong_terms(scene, rays, m_pixels, options.samples_per_pixel);
        else
            m_dipole = std::make_shared<const DipoleCache>(scene, rays, m_pixels, options.samples_per_pixel,
                                                           options.dipole, options.dipole_cache);
    }, model);
}

void ShadingCache::shade_blocks(const Material& material, const BlockConsumer& consume, bool parallel) const {
    shade_blocks_many(std::span<const Material>(&material, 1),
                      [&](std::size_t, std::size_t begin, std::span<const Rgb> block) { consume(begin, block); }, parallel);
}

void ShadingCache::shade_blocks_many(std::span<const Material> materials, const ManyBlockConsumer& consume,
                                     bool parallel) const {
    const std::size_t n = m_pixels.size(), blocks = (n + kBlock - 1) / kBlock, count = materials.size();
    const double exposure = m_scene->exposure;
    for (const Material& m : materials)
        if (std::holds_alternative<DipoleMaterial>(m) != (m_dipole != nullptr))
            throw InternalError("ShadingCache: material model differs from the cached one");
    // Per material, once: the dipole's per-candidate constants, or Phong's exponent.
    std::vector<std::shared_ptr<const DipoleCache::PerCandidate>> prepared;
    std::vector<const DipoleMaterial*> dipoles;
    std::vector<const DipoleCache::PerCandidate*> pcs;
    std::vector<double> alphas;
    for (const Material& m : materials) {
        if (m_dipole) {
            dipoles.push_back(&std::get<DipoleMaterial>(m));
            prepared.push_back(m_dipole->prepare(*dipoles.back()));
            pcs.push_back(prepared.back().get());
        } else {
            alphas.push_back(phong_exponent(std::get<PhongMaterial>(m).highlight_angle_deg));
        }
    }
    if (!m_dipole) MATFIT_CHECK_EQ(m_phong.pixel.size(), n);
    auto one = [&](std::size_t b) {
        const std::size_t begin = b * kBlock, len = std::min(kBlock, n - begin);
        Rgb single[kBlock];  // one material (the one-at-a-time path): no allocation per block
        std::vector<Rgb> many(count > 1 ? count * len : 0);
        const std::span<Rgb> out = count > 1 ? std::span<Rgb>(many) : std::span<Rgb>(single, count * len);
        if (m_dipole) {
            m_dipole->shade_many(dipoles, pcs, begin, len, out);
        } else {
            for (std::size_t i = 0; i < count; ++i)
                phong_shade_block(m_phong, begin, out.subspan(i * len, len), std::get<PhongMaterial>(materials[i]), alphas[i],
                                  m_scene->ambient);
        }
        for (Rgb& v : out) v *= exposure;
        for (std::size_t i = 0; i < count; ++i) consume(i, begin, std::span<const Rgb>(out).subspan(i * len, len));
    };
    if (parallel) parallel_for(blocks, one);
    else for (std::size_t b = 0; b < blocks; ++b) one(b);
}

void ShadingCache::shade(const Material& material, std::span<Rgb> out) const {
    MATFIT_CHECK_EQ(out.size(), m_pixels.size());
    shade_blocks(material, [&](std::size_t begin, std::span<const Rgb> block) {
        std::copy(block.begin(), block.end(), out.begin() + static_cast<std::ptrdiff_t>(begin));
    });
}

Image ShadingCache::image(const Material& material) const {
    std::vector<Rgb> rad(m_pixels.size());
    shade(material, rad);
    Image img(m_scene->camera.width, m_scene->camera.height);
    for (std::size_t k = 0; k < m_pixels.size(); ++k) img.set(m_pixels[k], rad[k]);
    return img;
}

}  // namespace matfit
