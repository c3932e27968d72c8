// Scenes from photometric-stereo folders laid out as DiLiGenT's (Shi et al., CVPR 2016):
// filenames.txt (one photograph per row), light_directions.txt (per row: the unit direction from
// the surface towards the light, in the camera frame x right, y up, z towards the camera),
// light_intensities.txt (per row: the light's RGB intensity), Normal_gt.png ((n + 1) / 2 per
// channel) and mask.png, seen by an orthographic camera.
#pragma once

#include <cstddef>
#include <string>

#include "matfit/core/json_reader.h"

namespace matfit {

// The object's geometry in the scene: the folder's normal map (the default), or, for a spherical
// object, an exact sphere fitted to the mask's silhouette (DiligentSphere below).
enum class DiligentShape { normal_map, sphere };

// A sphere from a mask seen by the orthographic camera of one scene unit per pixel: the circle of
// the same area as the mask's pixels (radius sqrt(n / pi)) about their centroid (pixel centres,
// x right, y up, the image centre at the origin), centred on the plane z = 0. `map_rms_deg`,
// `map_max_deg`: the RMS and largest angle between the normal map's normals and the sphere's over
// the mask pixels inside it; `outside`: mask pixels whose centre lies outside the sphere (their map
// normals have nothing to be compared with); `mismatch`: the pixels where the mask and the
// sphere's disc disagree (mask pixels outside it and others inside it), as a fraction of the
// mask's (under 1% for a rasterised disc, 18% for a square).
struct DiligentSphere {
    double center[2] = {0, 0}, radius = 0;
    double map_rms_deg = 0, map_max_deg = 0;
    std::size_t mask_pixels = 0, outside = 0;
    double mismatch = 0;
};

struct DiligentImport {
    Json scene;         // a scene file's content (paths relative to the scene file's folder)
    std::string mask;   // the mask, as a path usable from the working directory
    std::string photo;  // the photograph of that row, as a path usable from the working directory
    int row = 0;        // 1-based row of filenames.txt
    int width = 0, height = 0;
    DiligentSphere sphere;  // DiligentShape::sphere only
};

// `image`: a name in filenames.txt, with or without its extension ("052", "052.png"). The scene
// has one directional light (row i's direction reversed: the scene gives the way light travels,
// with row i's intensities as its irradiance), the normal map and mask as a normal_map shape, and
// an orthographic camera of one scene unit per pixel. `scene_dir`: where the scene will be
// written (paths in it are made relative to it). With DiligentShape::sphere the shape is the mask's
// sphere instead (the mask then restricts the objective from outside the scene: fit --mask, a
// capture view's "mask"). Bad input: InputError naming the file and line.
DiligentImport import_diligent(const std::string& folder, const std::string& image, const std::string& scene_dir,
                               DiligentShape shape = DiligentShape::normal_map);

}  // namespace matfit
