// Scene files (JSON, docs/scene-format.md). Every error names the file and the field.
#pragma once

#include <string>

#include "matfit/core/json_reader.h"
#include "matfit/scene/scene.h"

namespace matfit {

// Reads and validates a scene; mesh paths resolve against the scene file's folder.
Scene load_scene(const std::string& path);

// Same, from JSON text; `base_dir` resolves relative mesh paths, `name` labels errors.
Scene parse_scene(const std::string& json_text, const std::string& name, const std::string& base_dir);
// The same from parsed JSON (load_scene reads the file with core's parse_json_file).
Scene parse_scene_json(const Json& json, const std::string& name, const std::string& base_dir);

}  // namespace matfit
