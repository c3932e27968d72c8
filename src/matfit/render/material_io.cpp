#include "matfit/render/material_io.h"

#include <fstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"

namespace matfit {

const char* model_name(const Material& m) {
    return std::visit([](const auto& v) -> const char* {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, PhongMaterial>) return "phong";
    }, m);
}

static Rgb reflectance(JsonObject& o, const std::string& key) {
    const auto a = o.vec3(key);
    for (double v : a)
        if (v < 0) o.fail(key, "expected non-negative values");
    return {a[0], a[1], a[2]};
}

Material parse_material(const Json& j, const std::string& name) {
    JsonObject o(j, name, "");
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
    o.fail("model", "unknown model '" + model + "' (expected 'phong')");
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
        }
    }, m);
}

void write_material(const std::string& path, const Material& m) {
    write_text_atomic(path, material_to_json(m).dump(2) + "\n");
}

}  // namespace matfit
