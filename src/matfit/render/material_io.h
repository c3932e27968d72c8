// Material files (JSON, docs/scene-format.md#materials). `fit` writes the same schema it reads;
// each model parses and writes its own fields (ModelTraits, render/model.h).
#pragma once

#include <string>

#include "matfit/core/json_reader.h"
#include "matfit/render/material.h"

namespace matfit {

// `spec` is a path to a JSON file, or inline JSON text when it starts with '{'.
Material load_material(const std::string& spec);
Material parse_material(const Json& j, const std::string& name);
Json material_to_json(const Material& m);
void write_material(const std::string& path, const Material& m);

}  // namespace matfit
