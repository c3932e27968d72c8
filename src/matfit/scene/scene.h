// The scene as plain data (STYLE.md habit 1): camera, lights, shapes, global settings.
// Parsed and validated by load_scene(); rendering code never sees JSON.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "matfit/core/color.h"
#include "matfit/core/vec.h"
#include "matfit/scene/camera.h"

namespace matfit {

// Point light: incident radiance scale at distance d is intensity / d^2 (d in scene units).
struct PointLight {
    Vec3 position;
    Rgb intensity;
};

// Directional light: `direction` is the direction the light travels; irradiance on a surface
// facing it is `irradiance`.
struct DirectionalLight {
    Vec3 direction;
    Rgb irradiance;
};

using Light = std::variant<PointLight, DirectionalLight>;

// A triangle mesh in world space (the transform is already applied).
struct TriangleMesh {
    std::string file;  // where it came from, for messages
    std::vector<Vec3> positions;
    std::vector<Vec3> normals;           // per vertex, unit length (smooth shading)
    std::vector<std::uint32_t> indices;  // 3 per triangle
    std::size_t boundary_edges = 0;      // edges used by one triangle only (holes in scans)

    std::size_t triangle_count() const { return indices.size() / 3; }
};

// Analytic sphere: exact intersection and normals.
struct Sphere {
    Vec3 center;
    double radius = 1;
};

// Geometry from a normal map, as photometric-stereo data sets give it, seen by an orthographic
// camera: pixel (x, y) of the map is a surface point on the plane through the camera's look_at
// facing the camera, at the centre of camera pixel (x, y), with the map's normal there. Map frame:
// x right, y up, z towards the camera, rows top to bottom. No depth: nothing shadows anything
// (a shadow ray leaving the plane never meets it again).
struct NormalMap {
    std::string file;             // the normals image, for messages
    int width = 0, height = 0;    // the camera's
    std::vector<Vec3> normals;    // per pixel, world space, unit; zero outside the mask
    Vec3 corner;                  // world position of the top-left corner of pixel (0, 0)
    Vec3 step_x, step_y;          // world offset of one pixel right and one pixel down
    Vec3 facing;                  // the plane's unit normal, towards the camera
    std::size_t pixels = 0;       // pixels with a normal
    std::size_t facing_away = 0;  // masked pixels left out: their normal has z <= 0

    const Vec3* normal_at(int x, int y) const {
        if (x < 0 || y < 0 || x >= width || y >= height) return nullptr;
        const Vec3& n = normals[static_cast<std::size_t>(y) * width + x];
        return n.x == 0 && n.y == 0 && n.z == 0 ? nullptr : &n;
    }
};

using Shape = std::variant<TriangleMesh, Sphere, NormalMap>;

struct Scene {
    std::string file;  // the scene file, for messages
    Camera camera;
    std::vector<Light> lights;
    std::vector<Shape> shapes;
    Rgb ambient;            // the paper's I_a; zero when absent
    double unit_mm = 1.0;   // millimetres per scene unit
    double exposure = 1.0;  // applied to radiance before any display encoding
};

// Axis-aligned bounds of all shapes.
struct Bounds3 {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    void extend(const Vec3& p);
    double diagonal() const { return length(hi - lo); }
};
Bounds3 scene_bounds(const Scene& scene);

}  // namespace matfit
