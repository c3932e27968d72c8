// The plastic model's hooks (render/model.h): material file, parameters, reference shading, the
// fit path's terms (render/plastic.h).
#include <cstdio>

#include "matfit/core/error.h"
#include "matfit/render/plastic.h"
#include "matfit/render/renderer.h"

namespace matfit {
namespace {

using Traits = ModelTraits<PlasticMaterial>;

constexpr ValueRange kReflectance{0, 1, false, false, "a reflectance"};
constexpr ValueRange kRoughness{0, 1, true, false, "a GGX roughness"};
constexpr ValueRange kEta{1, 3, false, false, "a relative index of refraction"};
constexpr ValueRange kSpecular{0, kInfinity, false, true, "a specular weight"};

class PlasticShader final : public ReferenceShader {
public:
    PlasticShader(const Scene& scene, const RayScene& rays, const PlasticMaterial& m, int ambient_rays)
        : m_scene(scene), m_rays(rays), m_m(m), m_coating(plastic_coating(m.alpha, m.eta)),
          m_ambient_rays(ambient_rays) {}
    Rgb shade(const SurfaceHit& hit, const Vec3& to_eye) const override {
        return shade_plastic(m_scene, m_rays, hit, to_eye, m_m, *m_coating, m_ambient_rays);
    }

private:
    const Scene& m_scene;
    const RayScene& m_rays;
    PlasticMaterial m_m;
    std::shared_ptr<const PlasticCoating> m_coating;
    int m_ambient_rays;
};

}  // namespace

PlasticMaterial Traits::parse(JsonObject& o) {
    PlasticMaterial m;
    m.kd = checked_rgb(o, "kd", kReflectance);
    m.alpha = checked_number(o, "alpha", kRoughness);
    m.eta = checked_number(o, "eta", kEta);
    m.ks = checked_number(o, "ks", kSpecular, 1.0);
    if (o.has("nonlinear")) m.nonlinear = o.boolean("nonlinear");
    o.finish({"model", "kd", "alpha", "eta", "ks", "nonlinear"});
    return m;
}

Json Traits::to_json(const PlasticMaterial& m) {
    Json j = {{"model", name}, {"kd", {m.kd.r, m.kd.g, m.kd.b}}, {"alpha", m.alpha}, {"eta", m.eta}, {"ks", m.ks}};
    if (m.nonlinear) j["nonlinear"] = true;
    return j;
}

std::vector<ParameterInfo> Traits::parameters() {
    // alpha spans decades (0.005: a near-mirror coating; 1: extremely rough) and is searched as its
    // logarithm; eta from just above 1 (a coating that nearly vanishes) to 3.
    return {{"kd_r", 0.0, 1.0, 0.5, "", false, kReflectance}, {"kd_g", 0.0, 1.0, 0.5, "", false, kReflectance},
            {"kd_b", 0.0, 1.0, 0.5, "", false, kReflectance}, {"alpha", 0.005, 1.0, 0.1, "", true, kRoughness},
            {"eta", 1.01, 3.0, 1.5, "", false, kEta},         {"ks", 0.0, 1.0, 1.0, "", false, kSpecular}};
}

std::vector<double> Traits::to_vector(const PlasticMaterial& m) {
    return {m.kd.r, m.kd.g, m.kd.b, m.alpha, m.eta, m.ks};
}

PlasticMaterial Traits::from_vector(const PlasticMaterial& prototype, std::span<const double> x) {
    PlasticMaterial m = prototype;
    m.kd = {x[0], x[1], x[2]};
    m.alpha = x[3];
    m.eta = x[4];
    m.ks = x[5];
    return m;
}

// Every parameter shapes the image: alpha and eta also set the coating's transmittance, so even
// with ks = 0 they are seen.
std::vector<bool> Traits::unused(const PlasticMaterial&, std::span<const std::optional<double>>) {
    return std::vector<bool>(6, false);
}

std::string Traits::unused_reason(const PlasticMaterial&, const std::string& parameter) {
    return parameter + " is always used";
}

std::unique_ptr<const ReferenceShader> Traits::reference(const Scene& scene, const RayScene& rays,
                                                         const PlasticMaterial& m, const RenderOptions& options) {
    return std::make_unique<PlasticShader>(scene, rays, m, options.ambient_rays);
}

std::shared_ptr<const PlasticTerms> Traits::build_cache(const Scene& scene, const RayScene& rays,
                                                        std::span<const std::uint32_t> pixels,
                                                        const RenderOptions& options) {
    return std::make_shared<const PlasticTerms>(scene, rays, pixels, options.samples_per_pixel,
                                                options.ambient_terms || !scene.ambient.is_black(),
                                                options.ambient_rays);
}

std::size_t Traits::cache_bytes(const PlasticTerms& c) { return c.bytes(); }

std::shared_ptr<const PlasticCoating> Traits::prepare(const PlasticTerms&, const PlasticMaterial& m) {
    return plastic_coating(m.alpha, m.eta);
}

void Traits::shade_block(const PlasticTerms& c, const Scene&, std::span<const PlasticMaterial* const> ms,
                         std::span<const Prepared> prepared, std::span<const Rgb> ambient, std::size_t begin,
                         std::size_t count, std::span<Rgb> out) {
    for (std::size_t i = 0; i < ms.size(); ++i)
        c.shade(begin, out.subspan(i * count, count), *ms[i], *prepared[i], ambient[i]);
}

void Traits::fit_cache_options(RenderOptions&, const ParameterRanges&) {}

std::optional<double> Traits::refined_spacing_mm(const PlasticMaterial&, const RenderOptions&) { return std::nullopt; }

void Traits::warn_about(const Scene&) {}

}  // namespace matfit
