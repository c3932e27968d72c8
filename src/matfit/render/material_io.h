// Material files (JSON, docs/scene-format.md#materials). `fit` writes the same schema it reads.
#pragma once

#include <string>
#include <vector>

#include "matfit/core/json_reader.h"
#include "matfit/render/material.h"

namespace matfit {

// `spec` is a path to a JSON file, or inline JSON text when it starts with '{'.
Material load_material(const std::string& spec);
Material parse_material(const Json& j, const std::string& name);
Json material_to_json(const Material& m);
void write_material(const std::string& path, const Material& m);

// A translucent material's components from their names ("multiple", "single", "specular"), as the
// material file's "components" and fit's --components give them: "" on success, else what is wrong.
std::string set_dipole_components(DipoleMaterial& m, const std::vector<std::string>& names);

}  // namespace matfit
