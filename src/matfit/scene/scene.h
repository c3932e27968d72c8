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
    std::string file;                      // where it came from, for messages
    std::vector<Vec3> positions;
    std::vector<Vec3> normals;             // per vertex, unit length (smooth shading)
    std::vector<std::uint32_t> indices;    // 3 per triangle
    std::size_t boundary_edges = 0;        // edges used by one triangle only (holes in scans)

    std::size_t triangle_count() const { return indices.size() / 3; }
};

// Analytic sphere: exact intersection and normals.
struct Sphere {
    Vec3 center;
    double radius = 1;
};

using Shape = std::variant<TriangleMesh, Sphere>;

struct Scene {
    std::string file;  // the scene file, for messages
    Camera camera;
    std::vector<Light> lights;
    std::vector<Shape> shapes;
    Rgb ambient;              // the paper's I_a; zero when absent
    double unit_mm = 1.0;     // millimetres per scene unit
    double exposure = 1.0;    // applied to radiance before any display encoding
};

// Axis-aligned bounds of all shapes.
struct Bounds3 {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    void extend(const Vec3& p);
    double diagonal() const { return length(hi - lo); }
};
Bounds3 scene_bounds(const Scene& scene);

}  // namespace matfit
