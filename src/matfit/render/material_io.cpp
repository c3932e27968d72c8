#include "matfit/render/material_io.h"

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"

namespace matfit {

const char* model_name(const Material& m) {
    return std::visit([](const auto& v) { return ModelTraits<std::decay_t<decltype(v)>>::name; }, m);
}

std::vector<std::string> model_names() {
    std::vector<std::string> names;
    for_each_model([&]<class M>(std::type_identity<M>) { names.push_back(ModelTraits<M>::name); });
    return names;
}

std::optional<Material> default_material(const std::string& model) {
    std::optional<Material> out;
    for_each_model([&]<class M>(std::type_identity<M>) {
        if (model == ModelTraits<M>::name) out = M{};
    });
    return out;
}

std::string unknown_model_message(const std::string& model) {
    const std::vector<std::string> names = model_names();
    const std::string expected = quoted_alternatives(names);
    std::string msg = "unknown model '" + model + "' (expected " + expected + ")";
    if (const auto s = closest_match(model, names); !s.empty() && s != model) msg += "; did you mean '" + s + "'?";
    return msg;
}

Material parse_material(const Json& j, const std::string& name) {
    JsonObject o(j, name, "");
    // "preset" names a measured material of the model that has presets; "model" may then be left out.
    std::string model;
    const char* preset_model = nullptr;
    for_each_model([&]<class M>(std::type_identity<M>) {
        if (ModelTraits<M>::has_presets) preset_model = ModelTraits<M>::name;
    });
    if (o.has("preset") && preset_model && !o.has("model"))
        model = preset_model;
    else
        model = o.string("model");
    if (o.has("preset") && (!preset_model || model != preset_model))
        o.fail("model", std::string("presets are ") + (preset_model ? preset_model : "no model's") + " materials");
    std::optional<Material> out;
    for_each_model([&]<class M>(std::type_identity<M>) {
        if (model == ModelTraits<M>::name) out = ModelTraits<M>::parse(o);
    });
    if (!out) o.fail("model", unknown_model_message(model));
    return *out;
}

Material load_material(const std::string& spec) {
    const auto first = spec.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && spec[first] == '{')
        return parse_material(parse_json_text(spec, "--material"), "--material");
    return parse_material(parse_json_file(spec), spec);
}

Json material_to_json(const Material& m) {
    return std::visit([](const auto& v) { return ModelTraits<std::decay_t<decltype(v)>>::to_json(v); }, m);
}

void write_material(const std::string& path, const Material& m) {
    write_text_atomic(path, material_to_json(m).dump(2) + "\n");
}

}  // namespace matfit
