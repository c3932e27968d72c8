// The Phong model's hooks (render/model.h): material file, parameters, reference shading, the
// fit path's terms.
#include <cmath>

#include "matfit/core/error.h"
#include "matfit/render/phong.h"
#include "matfit/render/renderer.h"

namespace matfit {
namespace {

using Traits = ModelTraits<PhongMaterial>;

constexpr ValueRange kReflectance{0, kInfinity, false, true, "a reflectance"};
constexpr ValueRange kSpecular{0, kInfinity, false, true, "a specular weight"};
constexpr ValueRange kHighlightAngle{0, 90, true, true, "a highlight angle", " degrees"};

class PhongShader final : public ReferenceShader {
public:
    PhongShader(const Scene& scene, const RayScene& rays, const PhongMaterial& m)
        : m_scene(scene), m_rays(rays), m_m(m) {}
    Rgb shade(const SurfaceHit& hit, const Vec3& to_eye) const override {
        return shade_phong(m_scene, m_rays, hit, to_eye, m_m);
    }

private:
    const Scene& m_scene;
    const RayScene& m_rays;
    PhongMaterial m_m;
};

}  // namespace

PhongMaterial Traits::parse(JsonObject& o) {
    PhongMaterial m;
    m.kd = checked_rgb(o, "kd", kReflectance);
    m.ks = checked_number(o, "ks", kSpecular);
    m.highlight_angle_deg = checked_number(o, "b_deg", kHighlightAngle);
    if (o.has("ka")) m.ka = checked_rgb(o, "ka", kReflectance);
    o.finish({"model", "kd", "ks", "b_deg", "ka"});
    return m;
}

Json Traits::to_json(const PhongMaterial& m) {
    Json j = {{"model", name}, {"kd", {m.kd.r, m.kd.g, m.kd.b}}, {"ks", m.ks}, {"b_deg", m.highlight_angle_deg}};
    if (m.ka) j["ka"] = {m.ka->r, m.ka->g, m.ka->b};
    return j;
}

std::vector<ParameterInfo> Traits::parameters() {
    // b's lower bound 0.5 deg gives alpha ~ 1.8e4 (a near-mirror highlight); 60 deg gives alpha = 1.
    return {{"kd_r", 0.0, 1.0, 0.5, "", false, kReflectance},
            {"kd_g", 0.0, 1.0, 0.5, "", false, kReflectance},
            {"kd_b", 0.0, 1.0, 0.5, "", false, kReflectance},
            {"ks", 0.0, 1.0, 0.5, "", false, kSpecular},
            {"b_deg", 0.5, 60.0, 10.0, "deg", false, kHighlightAngle}};
}

std::vector<double> Traits::to_vector(const PhongMaterial& m) {
    return {m.kd.r, m.kd.g, m.kd.b, m.ks, m.highlight_angle_deg};
}

PhongMaterial Traits::from_vector(const PhongMaterial&, std::span<const double> x) {
    PhongMaterial m;
    m.kd = {x[0], x[1], x[2]};
    m.ks = x[3];
    m.highlight_angle_deg = x[4];
    return m;
}

// Phong with ks fixed to 0 is Lambertian: the highlight angle no longer changes the image.
std::vector<bool> Traits::unused(const PhongMaterial&, std::span<const std::optional<double>> fixed) {
    std::vector<bool> u(5, false);
    u[4] = fixed[3] && *fixed[3] == 0 && !fixed[4];
    return u;
}

std::string Traits::unused_reason(const PhongMaterial&, const std::string& parameter) {
    return parameter + " is not used when ks = 0 (a Lambertian fit)";
}

std::unique_ptr<const ReferenceShader> Traits::reference(const Scene& scene, const RayScene& rays,
                                                         const PhongMaterial& m, const RenderOptions&) {
    return std::make_unique<PhongShader>(scene, rays, m);
}

std::shared_ptr<const PhongTerms> Traits::build_cache(const Scene& scene, const RayScene& rays,
                                                      std::span<const std::uint32_t> pixels,
                                                      const RenderOptions& options) {
    return std::make_shared<const PhongTerms>(precompute_phong_terms(scene, rays, pixels, options.samples_per_pixel));
}

std::size_t Traits::cache_bytes(const PhongTerms& t) { return t.bytes(); }

double Traits::prepare(const PhongTerms&, const PhongMaterial& m) { return phong_exponent(m.highlight_angle_deg); }

void Traits::shade_block(const PhongTerms& c, const Scene&, std::span<const PhongMaterial* const> ms,
                         std::span<const double> alphas, std::span<const Rgb> ambient, std::size_t begin,
                         std::size_t count, std::span<Rgb> out) {
    for (std::size_t i = 0; i < ms.size(); ++i)
        phong_shade_block(c, begin, out.subspan(i * count, count), *ms[i], alphas[i], ambient[i]);
}

void Traits::fit_cache_options(RenderOptions&, const ParameterRanges&) {}

std::optional<double> Traits::refined_spacing_mm(const PhongMaterial&, const RenderOptions&) { return std::nullopt; }

void Traits::warn_about(const Scene&) {}

}  // namespace matfit
