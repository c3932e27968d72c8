#include "matfit/render/ray_scene.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "matfit/core/error.h"

namespace matfit {

namespace {
void embree_error(void* user, RTCError code, const char* str) {
    auto* msg = static_cast<std::string*>(user);
    *msg = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (str ? str : "");
}
}  // namespace

struct RayScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::string error;
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
    void check(const char* what) {
        if (!error.empty()) throw InternalError(std::string(what) + ": " + error);
        const RTCError e = rtcGetDeviceError(device);
        if (e != RTC_ERROR_NONE) throw InternalError(std::string(what) + ": Embree error " + std::to_string(e));
    }
};

RayScene::RayScene(const Scene& scene) : m_impl(std::make_unique<Impl>()), m_scene(&scene) {
    // The meshes' face normals first, before Embree starts its worker threads: computed between
    // the device's creation and the BVH build, this loop pushed Embree's own writes out of
    // ThreadSanitizer's history, so that its reports on them lost the stacks scripts/tsan.supp
    // recognises them by.
    m_face_normals.resize(scene.shapes.size());
    for (std::size_t s = 0; s < scene.shapes.size(); ++s)
        if (const auto* mesh = std::get_if<TriangleMesh>(&scene.shapes[s])) {
            std::vector<Vec3>& face = m_face_normals[s];
            face.resize(mesh->triangle_count());
            for (std::size_t t = 0; t < face.size(); ++t) {
                const std::uint32_t* tri = &mesh->indices[3 * t];
                const Vec3 &p0 = mesh->positions[tri[0]], &p1 = mesh->positions[tri[1]], &p2 = mesh->positions[tri[2]];
                face[t] = normalize(cross(p1 - p0, p2 - p0));
            }
        }
    m_impl->device = rtcNewDevice(nullptr);
    if (!m_impl->device) throw InternalError("cannot create the Embree device");
    rtcSetDeviceErrorFunction(m_impl->device, embree_error, &m_impl->error);
    m_impl->scene = rtcNewScene(m_impl->device);
    rtcSetSceneBuildQuality(m_impl->scene, RTC_BUILD_QUALITY_HIGH);

    const Bounds3 b = scene_bounds(scene);
    double extent = b.diagonal();
    for (int i = 0; i < 3; ++i) extent = std::max({extent, std::abs(b.lo[i]), std::abs(b.hi[i])});
    m_epsilon = 1e-5 * extent;

    for (std::size_t s = 0; s < scene.shapes.size(); ++s) {
        if (std::holds_alternative<NormalMap>(scene.shapes[s])) {  // a textured plane: intersected here, exactly
            m_normal_maps.push_back(static_cast<int>(s));
            continue;
        }
        RTCGeometry geom = nullptr;
        if (const auto* mesh = std::get_if<TriangleMesh>(&scene.shapes[s])) {
            geom = rtcNewGeometry(m_impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                  3 * sizeof(float), mesh->positions.size()));
            for (std::size_t i = 0; i < mesh->positions.size(); ++i)
                for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(mesh->positions[i][k]);
            auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                       3 * sizeof(unsigned), mesh->triangle_count()));
            std::copy(mesh->indices.begin(), mesh->indices.end(), idx);
        } else {
            const auto& sp = std::get<Sphere>(scene.shapes[s]);
            geom = rtcNewGeometry(m_impl->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
            auto* v = static_cast<float*>(
                rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
            v[0] = static_cast<float>(sp.center.x);
            v[1] = static_cast<float>(sp.center.y);
            v[2] = static_cast<float>(sp.center.z);
            v[3] = static_cast<float>(sp.radius);
        }
        m_impl->check("creating geometry");
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(m_impl->scene, geom, static_cast<unsigned>(s));
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(m_impl->scene);
    m_impl->check("building the scene");
    check_lights_outside();
}

int RayScene::enclosing_shape(const Vec3& p) const {
    // A point inside a closed surface crosses it an odd number of times along any ray. Three
    // fixed, skew directions must all say so: a stray parity from a hole in a scanned mesh or a
    // grazing hit along one of them is not enough to call the point inside.
    const Vec3 dirs[3] = {normalize(Vec3{0.5773, 0.5774, 0.5775}), normalize(Vec3{-0.7071, 0.1, 0.7}),
                          normalize(Vec3{0.2, -0.95, -0.24})};
    std::vector<int> odd(m_scene->shapes.size(), 0);
    for (const Vec3& d : dirs) {
        std::vector<int> crossings(m_scene->shapes.size(), 0);
        Ray ray{p, d};
        for (int k = 0; k < 10000; ++k) {
            const auto hit = intersect(ray);
            if (!hit) break;
            ++crossings[static_cast<std::size_t>(hit->shape)];
            ray.origin = offset_origin(*hit, d);
        }
        for (std::size_t s = 0; s < odd.size(); ++s) odd[s] += crossings[s] % 2;
    }
    for (std::size_t s = 0; s < odd.size(); ++s)
        if (odd[s] == 3 && !std::holds_alternative<NormalMap>(m_scene->shapes[s])) return static_cast<int>(s);
    return -1;
}

void RayScene::check_lights_outside() const {
    for (std::size_t l = 0; l < m_scene->lights.size(); ++l) {
        const auto* pl = std::get_if<PointLight>(&m_scene->lights[l]);
        if (!pl) continue;
        if (const int s = enclosing_shape(pl->position); s >= 0) {
            const Vec3& q = pl->position;
            throw InputError(m_scene->file + ": lights[" + std::to_string(l) + "]: the point light at (" +
                             std::to_string(q.x) + ", " + std::to_string(q.y) + ", " + std::to_string(q.z) +
                             ") is inside shapes[" + std::to_string(s) +
                             "]: it would light only the inside; move it out");
        }
    }
}

RayScene::~RayScene() = default;

std::optional<SurfaceHit> RayScene::intersect_normal_map(int shape, const Ray& ray, double tmax) const {
    const auto& map = std::get<NormalMap>(m_scene->shapes[static_cast<std::size_t>(shape)]);
    const double denom = dot(ray.direction, map.facing);
    if (denom == 0) return std::nullopt;
    const double t = dot(map.corner - ray.origin, map.facing) / denom;
    if (!(t > 0.1 * m_epsilon && t < tmax)) return std::nullopt;
    const Vec3 p = ray.origin + t * ray.direction, d = p - map.corner;
    const double fx = dot(d, map.step_x) / dot(map.step_x, map.step_x);
    const double fy = dot(d, map.step_y) / dot(map.step_y, map.step_y);
    if (!(fx >= 0 && fy >= 0 && fx < map.width && fy < map.height)) return std::nullopt;
    const int x = static_cast<int>(fx), y = static_cast<int>(fy);
    const Vec3* n = map.normal_at(x, y);
    if (!n) return std::nullopt;
    SurfaceHit hit;
    hit.shape = shape;
    hit.primitive = y * map.width + x;
    hit.t = t;
    hit.position = p;
    hit.geometric_normal = map.facing;
    hit.normal = *n;
    return hit;
}

std::optional<SurfaceHit> RayScene::intersect(const Ray& ray, double tmax) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    rh.ray.org_x = static_cast<float>(ray.origin.x);
    rh.ray.org_y = static_cast<float>(ray.origin.y);
    rh.ray.org_z = static_cast<float>(ray.origin.z);
    rh.ray.dir_x = static_cast<float>(ray.direction.x);
    rh.ray.dir_y = static_cast<float>(ray.direction.y);
    rh.ray.dir_z = static_cast<float>(ray.direction.z);
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = static_cast<float>(std::min(tmax, 3e38));
    rh.ray.mask = 0xffffffffu;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(m_impl->scene, &ctx, &rh);
    if (!m_normal_maps.empty()) {
        std::optional<SurfaceHit> best;
        double t_best = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? tmax : static_cast<double>(rh.ray.tfar);
        for (const int s : m_normal_maps)
            if (auto h = intersect_normal_map(s, ray, t_best)) {
                t_best = h->t;
                best = h;
            }
        if (best) {
            if (dot(best->geometric_normal, ray.direction) > 0) best->geometric_normal = -best->geometric_normal;
            return best;  // the map's normal faces the camera side; seen from behind the plane, the point is unlit
        }
    }
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;

    SurfaceHit hit;
    hit.shape = static_cast<int>(rh.hit.geomID);
    hit.primitive = static_cast<int>(rh.hit.primID);
    const Shape& shape = m_scene->shapes[hit.shape];
    if (const auto* mesh = std::get_if<TriangleMesh>(&shape)) {
        const std::uint32_t* tri = &mesh->indices[3 * static_cast<std::size_t>(hit.primitive)];
        const double u = rh.hit.u, v = rh.hit.v, w = 1.0 - u - v;
        const Vec3 &a = mesh->positions[tri[0]], &b = mesh->positions[tri[1]], &c = mesh->positions[tri[2]];
        hit.position = w * a + u * b + v * c;  // barycentric point, in double
        hit.geometric_normal = m_face_normals[static_cast<std::size_t>(hit.shape)][static_cast<std::size_t>(hit.primitive)];
        const Vec3 n = w * mesh->normals[tri[0]] + u * mesh->normals[tri[1]] + v * mesh->normals[tri[2]];
        const double n_length = length(n);
        hit.normal = n_length > 0 ? n / n_length : hit.geometric_normal;
        hit.t = dot(hit.position - ray.origin, ray.direction);
    } else {
        // Refine the sphere hit in double precision: |o + t d - c|^2 = r^2, nearest root ahead.
        const auto& sp = std::get<Sphere>(shape);
        const Vec3 oc = ray.origin - sp.center;
        const double bq = dot(oc, ray.direction), cq = dot(oc, oc) - sp.radius * sp.radius;
        const double disc = bq * bq - cq;
        double t = rh.ray.tfar;
        if (disc >= 0) {
            const double sq = std::sqrt(disc);
            const double t0 = -bq - sq, t1 = -bq + sq;
            t = (t0 > m_epsilon * 0.1 || t1 <= m_epsilon * 0.1) ? t0 : t1;
            if (std::abs(t - rh.ray.tfar) > 1e-3 * (std::abs(t) + m_epsilon)) t = rh.ray.tfar;
        }
        hit.t = t;
        hit.position = ray.origin + t * ray.direction;
        hit.geometric_normal = normalize(hit.position - sp.center);
        hit.normal = hit.geometric_normal;
    }
    // Face the ray origin: scanned meshes are often inconsistently oriented or open.
    if (dot(hit.geometric_normal, ray.direction) > 0) hit.geometric_normal = -hit.geometric_normal;
    if (dot(hit.normal, hit.geometric_normal) < 0) hit.normal = -hit.normal;
    return hit;
}

bool RayScene::occluded(const Vec3& origin, const Vec3& dir, double tmax) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r{};
    r.org_x = static_cast<float>(origin.x);
    r.org_y = static_cast<float>(origin.y);
    r.org_z = static_cast<float>(origin.z);
    r.dir_x = static_cast<float>(dir.x);
    r.dir_y = static_cast<float>(dir.y);
    r.dir_z = static_cast<float>(dir.z);
    r.tnear = 0.0f;
    r.tfar = static_cast<float>(std::min(tmax - m_epsilon, 3e38));
    r.mask = 0xffffffffu;
    r.flags = 0;
    if (!(r.tfar > 0)) return false;
    for (const int s : m_normal_maps)
        if (intersect_normal_map(s, Ray{origin, dir}, r.tfar)) return true;
    rtcOccluded1(m_impl->scene, &ctx, &r);
    return r.tfar < 0;  // Embree sets tfar = -inf on a hit
}

Vec3 RayScene::offset_origin(const SurfaceHit& hit, const Vec3& dir) const {
    const double side = dot(hit.geometric_normal, dir) >= 0 ? 1.0 : -1.0;
    return hit.position + (side * m_epsilon) * hit.geometric_normal;
}

}  // namespace matfit
