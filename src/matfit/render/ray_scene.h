// Embree 3 wrapper (RAII, STYLE.md habit 8): every ray query of matfit goes through here.
// Meshes are Embree triangle geometry; spheres are Embree's exact sphere primitive with the hit
// refined in double precision; normal maps are planes intersected here in double precision (their
// hits carry the map's normal). Hits carry a smooth shading normal facing the incoming ray.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "matfit/scene/camera.h"
#include "matfit/scene/scene.h"

namespace matfit {

struct SurfaceHit {
    Vec3 position;
    Vec3 normal;            // shading normal, unit, flipped to face the ray origin
    Vec3 geometric_normal;  // unit, same side as `normal`
    double t = 0;           // ray distance, scene units
    int shape = -1;         // index into Scene::shapes
    int primitive = -1;     // triangle index within a mesh
};

class RayScene {
public:
    // Throws InputError when a point light is inside a closed shape (enclosing_shape).
    explicit RayScene(const Scene& scene);
    ~RayScene();
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;

    std::optional<SurfaceHit> intersect(const Ray& ray, double tmax = 1e30) const;
    // True when something blocks the segment from `origin` along unit `dir` before `tmax`.
    bool occluded(const Vec3& origin, const Vec3& dir, double tmax) const;

    // Offset for secondary rays, relative to the scene's size (float precision of Embree).
    double epsilon() const { return m_epsilon; }
    // Origin for a secondary ray leaving `hit` towards `dir` (pushed off the surface on that side).
    Vec3 offset_origin(const SurfaceHit& hit, const Vec3& dir) const;

    // The shape that encloses `p` (odd crossings along three rays), or -1.
    int enclosing_shape(const Vec3& p) const;

private:
    void check_lights_outside() const;
    std::optional<SurfaceHit> intersect_normal_map(int shape, const Ray& ray, double tmax) const;

    struct Impl;
    std::unique_ptr<Impl> m_impl;
    const Scene* m_scene;
    double m_epsilon;
    std::vector<int> m_normal_maps;  // indices of the NormalMap shapes
    // Per mesh shape, each triangle's unit geometric normal normalize(cross(b - a, c - a)), computed
    // once (a hit would otherwise take a square root and a division for it); empty for other shapes.
    std::vector<std::vector<Vec3>> m_face_normals;
};

}  // namespace matfit
