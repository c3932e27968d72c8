#include "matfit/render/material_io.h"

#include <fstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/render/presets.h"

namespace matfit {

const char* model_name(const Material& m) {
    return std::visit([](const auto& v) -> const char* {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, PhongMaterial>) return "phong";
        else return "dipole";
    }, m);
}

static Rgb reflectance(JsonObject& o, const std::string& key) {
    const auto a = o.vec3(key);
    for (double v : a)
        if (v < 0) o.fail(key, "expected non-negative values");
    return {a[0], a[1], a[2]};
}

static Rgb positive_rgb(JsonObject& o, const std::string& key, bool allow_zero) {
    const auto a = o.vec3(key);
    for (double v : a)
        if (allow_zero ? !(v >= 0) : !(v > 0)) o.fail(key, allow_zero ? "expected values >= 0 (per mm)" : "expected values > 0 (per mm)");
    return {a[0], a[1], a[2]};
}

// Dipole fields; with a preset, every field is an optional override of it.
static Material parse_dipole(JsonObject& o, const std::optional<MeasuredMaterial>& preset) {
    DipoleMaterial m;
    const bool p = preset.has_value();
    m.eta = o.number("eta", p ? kPresetEta : m.eta);
    if (!p && !o.has("eta")) o.fail("eta", "missing required field");
    if (!(m.eta >= 1.0 && m.eta <= 3.0)) o.fail("eta", "expected a relative index of refraction in [1, 3]");
    m.g = o.number("g", p ? kPresetG : 0.0);
    if (!p && !o.has("g")) o.fail("g", "missing required field");
    if (!(m.g > -1.0 && m.g < 1.0)) o.fail("g", "expected a mean cosine in (-1, 1)");
    if (o.has("sigma_s") && o.has("sigma_s_prime")) o.fail("sigma_s_prime", "give sigma_s or sigma_s_prime, not both");
    if (o.has("sigma_s")) {
        m.sigma_s = positive_rgb(o, "sigma_s", false);
    } else if (o.has("sigma_s_prime")) {
        m.sigma_s = positive_rgb(o, "sigma_s_prime", false) * (1.0 / (1.0 - m.g));
    } else if (p) {
        m.sigma_s = preset->sigma_s_prime * (1.0 / (1.0 - m.g));  // keep the measured reduced coefficient
    } else {
        o.fail("sigma_s", "missing required field (or give sigma_s_prime)");
    }
    if (o.has("sigma_a")) m.sigma_a = positive_rgb(o, "sigma_a", true);
    else if (p) m.sigma_a = preset->sigma_a;
    else o.fail("sigma_a", "missing required field");
    m.highlight_angle_deg = o.number("b_deg", p ? kPresetHighlightDeg : -1.0);
    if (!p && !o.has("b_deg")) o.fail("b_deg", "missing required field");
    if (!(m.highlight_angle_deg > 0 && m.highlight_angle_deg < 90))
        o.fail("b_deg", "expected the highlight angle in (0, 90) degrees");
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

Material parse_material(const Json& j, const std::string& name) {
    JsonObject o(j, name, "");
    if (o.has("preset")) {
        const std::string preset = o.string("preset");
        const auto found = find_preset(preset);
        if (!found) {
            std::vector<std::string> names;
            for (const auto& m : jensen2001_presets()) names.push_back(m.name);
            std::string msg = "unknown preset '" + preset + "' (see matfit presets)";
            if (const auto s = closest_match(preset, names); !s.empty()) msg += "; did you mean '" + s + "'?";
            o.fail("preset", msg);
        }
        if (o.has("model") && o.string("model") != "dipole") o.fail("model", "presets are dipole materials");
        return parse_dipole(o, found);
    }
    const std::string model = o.string("model");
    if (model == "phong") {
        PhongMaterial m;
        m.kd = reflectance(o, "kd");
        m.ks = o.number("ks");
        if (m.ks < 0) o.fail("ks", "expected a value >= 0");
        m.highlight_angle_deg = o.number("b_deg");
        if (!(m.highlight_angle_deg > 0 && m.highlight_angle_deg < 90))
            o.fail("b_deg", "expected the highlight angle in (0, 90) degrees");
        if (o.has("ka")) m.ka = reflectance(o, "ka");
        o.finish({"model", "kd", "ks", "b_deg", "ka"});
        return m;
    }
    if (model == "dipole") return parse_dipole(o, std::nullopt);
    o.fail("model", "unknown model '" + model + "' (expected 'phong' or 'dipole')");
}

Material load_material(const std::string& spec) {
    const auto first = spec.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && spec[first] == '{') return parse_material(parse_json_text(spec, "--material"), "--material");
    return parse_material(parse_json_file(spec), spec);
}

Json material_to_json(const Material& m) {
    return std::visit([](const auto& v) -> Json {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, PhongMaterial>) {
            Json j = {{"model", "phong"},
                      {"kd", {v.kd.r, v.kd.g, v.kd.b}},
                      {"ks", v.ks},
                      {"b_deg", v.highlight_angle_deg}};
            if (v.ka) j["ka"] = {v.ka->r, v.ka->g, v.ka->b};
            return j;
        } else {
            Json comps = Json::array();
            if (v.multiple) comps.push_back("multiple");
            if (v.single) comps.push_back("single");
            if (v.specular) comps.push_back("specular");
            return Json{{"model", "dipole"},
                        {"eta", v.eta},
                        {"g", v.g},
                        {"sigma_s", {v.sigma_s.r, v.sigma_s.g, v.sigma_s.b}},
                        {"sigma_a", {v.sigma_a.r, v.sigma_a.g, v.sigma_a.b}},
                        {"b_deg", v.highlight_angle_deg},
                        {"components", comps},
                        {"entry_transmission", v.diffuse_entry ? "diffuse" : "fresnel"}};
        }
    }, m);
}

void write_material(const std::string& path, const Material& m) {
    write_text_atomic(path, material_to_json(m).dump(2) + "\n");
}

std::string set_dipole_components(DipoleMaterial& m, const std::vector<std::string>& names) {
    m.multiple = m.single = m.specular = false;
    for (const auto& c : names) {
        if (c == "multiple") m.multiple = true;
        else if (c == "single") m.single = true;
        else if (c == "specular") m.specular = true;
        else return "unknown component '" + c + "' (expected multiple, single, specular)";
    }
    if (!m.multiple && !m.single && !m.specular) return "expected at least one component";
    return "";
}

}  // namespace matfit
