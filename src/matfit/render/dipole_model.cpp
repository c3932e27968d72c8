// The translucent model's hooks (render/model.h): material file (with the measured presets),
// parameters, reference rendering (render/dipole.h), the fit path's tables (render/dipole_cache.h).
#include <cstdio>

#include "matfit/core/error.h"
#include "matfit/render/dipole.h"
#include "matfit/render/dipole_cache.h"
#include "matfit/render/presets.h"
#include "matfit/render/renderer.h"

namespace matfit {
namespace {

using Traits = ModelTraits<DipoleMaterial>;

constexpr ValueRange kEta{1, 3, false, false, "a relative index of refraction"};
constexpr ValueRange kMeanCosine{-1, 1, true, true, "a mean cosine"};
constexpr ValueRange kScattering{0, kInfinity, true, true, "a scattering coefficient", " (per mm)"};
constexpr ValueRange kAbsorption{0, kInfinity, false, true, "an absorption coefficient", " (per mm)"};
constexpr ValueRange kHighlightAngle{0, 90, true, true, "a highlight angle", " degrees"};

// A fit is refined on finer tables only when the found medium asks for a spacing well below the
// one used (fitting/fit.cpp): a third below it.
constexpr double kRefineBelow = 0.67;

class DipoleShader final : public ReferenceShader {
public:
    DipoleShader(const Scene& scene, const RayScene& rays, const DipoleMaterial& m, const DipoleOptions& o,
                 int ambient_rays)
        : m_renderer(scene, rays, dipole_spacing(m, scene.unit_mm, o), o, ambient_rays) {
        m_renderer.set_material(m);
    }
    Rgb shade(const SurfaceHit& hit, const Vec3& to_eye) const override { return m_renderer.shade(hit, to_eye); }

private:
    DipoleRenderer m_renderer;
};

}  // namespace

std::string set_dipole_components(DipoleMaterial& m, const std::vector<std::string>& names) {
    m.multiple = m.single = m.specular = false;
    for (const auto& c : names) {
        if (c == "multiple")
            m.multiple = true;
        else if (c == "single")
            m.single = true;
        else if (c == "specular")
            m.specular = true;
        else
            return "unknown component '" + c + "' (expected multiple, single, specular)";
    }
    if (!m.multiple && !m.single && !m.specular) return "expected at least one component";
    return "";
}

// With a preset, every field is an optional override of it.
DipoleMaterial Traits::parse(JsonObject& o) {
    std::optional<MeasuredMaterial> preset;
    if (o.has("preset")) {
        const std::string name = o.string("preset");
        preset = find_preset(name);
        if (!preset) {
            std::vector<std::string> names;
            for (const auto& p : jensen2001_presets()) names.push_back(p.name);
            std::string msg = "unknown preset '" + name + "' (see matfit presets)";
            if (const auto s = closest_match(name, names); !s.empty()) msg += "; did you mean '" + s + "'?";
            o.fail("preset", msg);
        }
    }
    const bool p = preset.has_value();
    DipoleMaterial m;
    m.eta = checked_number(o, "eta", kEta, p ? std::optional(kPresetEta) : std::nullopt);
    m.g = checked_number(o, "g", kMeanCosine, p ? std::optional(kPresetG) : std::nullopt);
    if (o.has("sigma_s") && o.has("sigma_s_prime")) o.fail("sigma_s_prime", "give sigma_s or sigma_s_prime, not both");
    if (o.has("sigma_s")) {
        m.sigma_s = checked_rgb(o, "sigma_s", kScattering);
    } else if (o.has("sigma_s_prime")) {
        m.sigma_s = checked_rgb(o, "sigma_s_prime", kScattering) * (1.0 / (1.0 - m.g));
    } else if (p) {
        m.sigma_s = preset->sigma_s_prime * (1.0 / (1.0 - m.g));  // keep the measured reduced coefficient
    } else {
        o.fail("sigma_s", "missing required field (or give sigma_s_prime)");
    }
    if (o.has("sigma_a"))
        m.sigma_a = checked_rgb(o, "sigma_a", kAbsorption);
    else if (p)
        m.sigma_a = preset->sigma_a;
    else
        o.fail("sigma_a", "missing required field");
    m.highlight_angle_deg =
        checked_number(o, "b_deg", kHighlightAngle, p ? std::optional(kPresetHighlightDeg) : std::nullopt);
    if (o.has("components"))
        if (const std::string err = set_dipole_components(m, o.string_list("components")); !err.empty())
            o.fail("components", err);
    const std::string entry = o.string("entry_transmission", "fresnel");
    if (entry != "fresnel" && entry != "diffuse")
        o.fail("entry_transmission", "expected 'fresnel' or 'diffuse', found '" + entry + "'");
    m.diffuse_entry = entry == "diffuse";
    o.finish({"model", "preset", "eta", "g", "sigma_s", "sigma_s_prime", "sigma_a", "b_deg", "components",
              "entry_transmission"});
    return m;
}

Json Traits::to_json(const DipoleMaterial& m) {
    Json comps = Json::array();
    if (m.multiple) comps.push_back("multiple");
    if (m.single) comps.push_back("single");
    if (m.specular) comps.push_back("specular");
    return Json{{"model", name},
                {"eta", m.eta},
                {"g", m.g},
                {"sigma_s", {m.sigma_s.r, m.sigma_s.g, m.sigma_s.b}},
                {"sigma_a", {m.sigma_a.r, m.sigma_a.g, m.sigma_a.b}},
                {"b_deg", m.highlight_angle_deg},
                {"components", comps},
                {"entry_transmission", m.diffuse_entry ? "diffuse" : "fresnel"}};
}

std::vector<ParameterInfo> Traits::parameters() {
    // Table 2 starts: eta 1.3, g 0, sigma 1 per mm, b 10 deg. The coefficient boxes cover the
    // measured media of Jensen et al. 2001 (sigma_s' 0.07-21 per mm, sigma_a 0.0002-2.3 per mm).
    return {{"eta", 1.0, 2.0, 1.3, "", false, kEta},
            {"g", -0.9, 0.9, 0.0, "", false, kMeanCosine},
            {"sigma_s_r", 0.01, 100.0, 1.0, "1/mm", true, kScattering},
            {"sigma_s_g", 0.01, 100.0, 1.0, "1/mm", true, kScattering},
            {"sigma_s_b", 0.01, 100.0, 1.0, "1/mm", true, kScattering},
            {"sigma_a_r", 1e-4, 10.0, 1.0, "1/mm", true, kAbsorption},
            {"sigma_a_g", 1e-4, 10.0, 1.0, "1/mm", true, kAbsorption},
            {"sigma_a_b", 1e-4, 10.0, 1.0, "1/mm", true, kAbsorption},
            {"b_deg", 0.5, 60.0, 10.0, "deg", false, kHighlightAngle}};
}

std::vector<double> Traits::to_vector(const DipoleMaterial& m) {
    return {m.eta,       m.g,         m.sigma_s.r, m.sigma_s.g,          m.sigma_s.b,
            m.sigma_a.r, m.sigma_a.g, m.sigma_a.b, m.highlight_angle_deg};
}

DipoleMaterial Traits::from_vector(const DipoleMaterial& prototype, std::span<const double> x) {
    DipoleMaterial m = prototype;
    m.eta = x[0];
    m.g = x[1];
    m.sigma_s = {x[2], x[3], x[4]};
    m.sigma_a = {x[5], x[6], x[7]};
    m.highlight_angle_deg = x[8];
    return m;
}

// Without a medium component g and the coefficients do nothing; without the highlight, b.
std::vector<bool> Traits::unused(const DipoleMaterial& prototype, std::span<const std::optional<double>>) {
    std::vector<bool> u(9, false);
    const bool medium = prototype.multiple || prototype.single;
    for (std::size_t i = 1; i < 8; ++i) u[i] = !medium;
    u[8] = !prototype.specular;
    return u;
}

std::string Traits::unused_reason(const DipoleMaterial&, const std::string& parameter) {
    return parameter + " is not used by the chosen components (" +
           (parameter == "b_deg" ? std::string("add 'specular'") : std::string("add 'multiple' or 'single'")) + ")";
}

std::unique_ptr<const ReferenceShader> Traits::reference(const Scene& scene, const RayScene& rays,
                                                         const DipoleMaterial& m, const RenderOptions& options) {
    return std::make_unique<DipoleShader>(scene, rays, m, options.dipole, options.ambient_rays);
}

std::shared_ptr<const DipoleCache> Traits::build_cache(const Scene& scene, const RayScene& rays,
                                                       std::span<const std::uint32_t> pixels,
                                                       const RenderOptions& options) {
    const bool ambient = options.ambient_terms || !scene.ambient.is_black();
    return std::make_shared<const DipoleCache>(scene, rays, pixels, options.samples_per_pixel, options.dipole,
                                               options.dipole_cache, ambient ? options.ambient_rays : 0);
}

std::size_t Traits::cache_bytes(const DipoleCache& c) { return c.bytes(); }

Traits::Prepared Traits::prepare(const DipoleCache& c, const DipoleMaterial& m) { return c.prepare(m); }

void Traits::shade_block(const DipoleCache& c, const Scene&, std::span<const DipoleMaterial* const> ms,
                         std::span<const Prepared> prepared, std::span<const Rgb> ambient, std::size_t begin,
                         std::size_t count, std::span<Rgb> out) {
    constexpr std::size_t kOnStack = 64;
    const DipoleCandidate* on_stack[kOnStack];
    std::vector<const DipoleCandidate*> on_heap(ms.size() > kOnStack ? ms.size() : 0);
    const DipoleCandidate** pcs = ms.size() > kOnStack ? on_heap.data() : on_stack;
    for (std::size_t i = 0; i < ms.size(); ++i) pcs[i] = prepared[i].get();
    c.shade_many(ms, std::span<const DipoleCandidate* const>(pcs, ms.size()), begin, count, out, ambient);
}

void Traits::fit_cache_options(RenderOptions& options, const ParameterRanges& range) {
    std::tie(options.dipole_cache.eta_min, options.dipole_cache.eta_max) = range("eta");
}

// The spacing the found medium wants (half its diffusion length, dipole_spacing), when well below
// the one the fit's tables used; none where the spacing was set exactly.
std::optional<double> Traits::refined_spacing_mm(const DipoleMaterial& found, const RenderOptions& options) {
    if (options.dipole.spacing_mm > 0) return std::nullopt;
    const double want_mm = dipole_spacing(found, 1.0, options.dipole);  // unit 1: millimetres
    if (want_mm < kRefineBelow * options.dipole.max_spacing_mm) return want_mm;
    return std::nullopt;
}

void Traits::warn_about(const Scene& scene) {
    for (const auto& shape : scene.shapes)
        if (const auto* m = std::get_if<TriangleMesh>(&shape); m && m->boundary_edges > 0)
            std::fprintf(stderr,
                         "matfit: warning: %s is not watertight (%zu boundary edges); the translucent model "
                         "treats it as closed where it can\n",
                         m->file.c_str(), m->boundary_edges);
}

}  // namespace matfit
