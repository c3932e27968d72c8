#include "matfit/scene/camera.h"

#include <cmath>

namespace matfit {

CameraFrame camera_frame(const Camera& cam) {
    CameraFrame f;
    f.forward = normalize(cam.look_at - cam.eye);
    f.right = normalize(cross(f.forward, cam.up));
    f.up = cross(f.right, f.forward);
    return f;
}

Ray camera_ray(const Camera& cam, const CameraFrame& f, double px, double py) {
    const double aspect = static_cast<double>(cam.width) / cam.height;
    // Normalised image-plane coordinates in [-1, 1], y up.
    const double sx = (2.0 * px / cam.width - 1.0) * aspect;
    const double sy = 1.0 - 2.0 * py / cam.height;
    if (cam.type == Camera::Type::orthographic) {
        const double half = 0.5 * cam.view_height;
        return {cam.eye + (sx * half) * f.right + (sy * half) * f.up, f.forward};
    }
    const double t = std::tan(0.5 * radians(cam.fov_y_deg));
    return {cam.eye, normalize(f.forward + (sx * t) * f.right + (sy * t) * f.up)};
}

}  // namespace matfit
