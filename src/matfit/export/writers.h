// The format writers behind export_material (export.h): each returns the text of its one file and
// appends its warnings; meshes are written beforehand (their file names by shape index).
#pragma once

#include <string>
#include <vector>

#include "matfit/export/export.h"

namespace matfit::exporting {

struct SceneExport {
    const Scene* scene = nullptr;           // null: the material only
    std::vector<std::string> shape_files;   // per shape: "meshes/shape_N.ply", or "" for a sphere
    Rgb ambient;                            // the ambient radiance to export
    int samples = 256;
};

std::string write_blender(const Material& m, const SceneExport& s, std::vector<std::string>& warnings);
std::string write_pbrt_v4(const Material& m, const SceneExport& s, std::vector<std::string>& warnings);
std::string write_mitsuba3(const Material& m, const SceneExport& s, std::vector<std::string>& warnings);
std::string write_mitsuba06(const Material& m, const SceneExport& s, std::vector<std::string>& warnings);

// Shared by the writers: "%.9g" (enough digits for a float round trip, and a double's to 1e-9).
std::string num(double v);
// The camera's field of view along the image's shorter side, degrees (pbrt-v4's "fov").
double shorter_axis_fov_deg(const Camera& c);
// The vertical extent and aspect of an orthographic view.
double aspect(const Camera& c);

}  // namespace matfit::exporting
