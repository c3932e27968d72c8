// Pinhole (perspective) and orthographic cameras: one ray per pixel through the pixel centre,
// row 0 at the top, right = normalize(forward x up).
#pragma once

#include "matfit/core/vec.h"

namespace matfit {

struct Ray {
    Vec3 origin, direction;  // direction is unit length
};

struct Camera {
    enum class Type { perspective, orthographic };
    Type type = Type::perspective;
    Vec3 eye{0, 0, 1}, look_at{0, 0, 0}, up{0, 1, 0};
    double fov_y_deg = 40;   // perspective: full vertical field of view
    double view_height = 1;  // orthographic: height of the image plane in scene units
    int width = 256, height = 256;
};

// Orthonormal frame of the camera, computed once.
struct CameraFrame {
    Vec3 forward, right, up;
};
CameraFrame camera_frame(const Camera& cam);

// Ray through image position (px, py) in pixel units: (x + 0.5, y + 0.5) is the centre of pixel (x, y).
Ray camera_ray(const Camera& cam, const CameraFrame& frame, double px, double py);

}  // namespace matfit
