// Scenes from photometric-stereo folders laid out as DiLiGenT's (Shi et al., CVPR 2016):
// filenames.txt (one photograph per row), light_directions.txt (per row: the unit direction from
// the surface towards the light, in the camera frame x right, y up, z towards the camera),
// light_intensities.txt (per row: the light's RGB intensity), Normal_gt.png ((n + 1) / 2 per
// channel) and mask.png, seen by an orthographic camera.
#pragma once

#include <string>

#include "matfit/core/json_reader.h"

namespace matfit {

struct DiligentImport {
    Json scene;         // a scene file's content (paths relative to the scene file's folder)
    std::string photo;  // the photograph of that row, as a path usable from the working directory
    int row = 0;        // 1-based row of filenames.txt
    int width = 0, height = 0;
};

// `image`: a name in filenames.txt, with or without its extension ("052", "052.png"). The scene
// has one directional light (row i's direction reversed: the scene gives the way light travels,
// with row i's intensities as its irradiance), the normal map and mask as a normal_map shape, and
// an orthographic camera of one scene unit per pixel. `scene_dir`: where the scene will be
// written (paths in it are made relative to it). Bad input: InputError naming the file and line.
DiligentImport import_diligent(const std::string& folder, const std::string& image, const std::string& scene_dir);

}  // namespace matfit
