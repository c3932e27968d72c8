// Export of a fitted material, and optionally its scene, to the renderers people use: Blender
// (a Python script that builds the Cycles material, the scene and renders it), pbrt-v4, Mitsuba 3
// and Mitsuba 0.6 (docs/export.md: every mapping, its source, what is exact and what is not).
// The numbers come from export/conversions.h; this module only writes them in each format.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "matfit/render/material.h"
#include "matfit/scene/scene.h"

namespace matfit::exporting {

enum class Format { blender, pbrt_v4, mitsuba3, mitsuba06 };

// "blender", "pbrt-v4", "mitsuba3", "mitsuba0.6".
const char* format_name(Format f);
std::vector<std::string> format_names();
std::optional<Format> parse_format(const std::string& name);
// "--to: unknown format 'x' (expected one of ...); did you mean ...?" without the flag.
std::string unknown_format_message(const std::string& name);

struct ExportOptions {
    int samples = 256;       // samples per pixel of the exported render settings
    bool overwrite = false;  // write into an OUTDIR that is not empty (--force)
    // The scene's ambient radiance to export instead of the scene's (a fit's fitted ambient).
    std::optional<Rgb> ambient;
};

struct ExportResult {
    std::vector<std::string> files;     // written, relative to the output folder, in order
    std::vector<std::string> warnings;  // one line each: an approximation the format forces
};

// Writes the material (and, with `scene`, the camera, lights, meshes and render settings) into
// `outdir` (created). Files: Blender `material.py` or `scene.py`; pbrt-v4 `material.pbrt` or
// `scene.pbrt`; Mitsuba `material.xml` or `scene.xml`; meshes as `meshes/shape_N.ply` (world space,
// with matfit's shading normals, so every renderer shades the same surface). InputError for an
// OUTDIR that holds files (without `overwrite`) or a scene that cannot be exported (normal maps).
ExportResult export_material(const Material& material, Format format, const Scene* scene, const std::string& outdir,
                             const ExportOptions& options = {});

}  // namespace matfit::exporting
