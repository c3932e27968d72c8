#include "matfit/scene/scene_io.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/json_reader.h"
#include "matfit/scene/camera.h"
#include "matfit/scene/mesh_io.h"

namespace matfit {
namespace {

Vec3 to_vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
Rgb to_rgb(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

Rgb non_negative_rgb(JsonObject& o, const std::string& key) {
    const Rgb c = to_rgb(o.vec3(key));
    if (c.r < 0 || c.g < 0 || c.b < 0) o.fail(key, "expected non-negative values");
    return c;
}

Camera parse_camera(JsonObject o) {
    Camera cam;
    const std::string type = o.string("type");
    if (type == "perspective") {
        cam.type = Camera::Type::perspective;
        cam.fov_y_deg = o.number("fov_y_deg");
        if (!(cam.fov_y_deg > 0 && cam.fov_y_deg < 180)) o.fail("fov_y_deg", "expected a value in (0, 180) degrees");
    } else if (type == "orthographic") {
        cam.type = Camera::Type::orthographic;
        cam.view_height = o.number("view_height");
        if (!(cam.view_height > 0)) o.fail("view_height", "expected a value > 0 (scene units)");
    } else {
        o.fail("type", "unknown camera type '" + type + "' (expected 'perspective' or 'orthographic')");
    }
    cam.eye = to_vec(o.vec3("eye"));
    cam.look_at = to_vec(o.vec3("look_at"));
    cam.up = to_vec(o.vec3("up", {0, 1, 0}));
    cam.width = o.integer("width");
    cam.height = o.integer("height");
    constexpr int kMaxSide = 16384;
    if (cam.width < 1 || cam.width > kMaxSide) o.fail("width", "expected an integer in [1, 16384]");
    if (cam.height < 1 || cam.height > kMaxSide) o.fail("height", "expected an integer in [1, 16384]");
    // The renders and the fit's per-pixel tables grow with the pixel count: refused with the
    // figure (a float RGB image alone is 12 bytes a pixel) rather than run out of memory.
    constexpr std::int64_t kMaxPixels = std::int64_t{1} << 26;  // 8192 x 8192
    if (const std::int64_t n = std::int64_t{cam.width} * cam.height; n > kMaxPixels)
        o.fail("width", std::to_string(cam.width) + "x" + std::to_string(cam.height) + " = " + std::to_string(n) +
                            " pixels, more than the limit of 67,108,864 (8192x8192; one float image alone would take " +
                            std::to_string(n * 12 >> 20) + " MiB)");
    const Vec3 fwd = cam.look_at - cam.eye;
    if (!(length(fwd) > 0)) o.fail("look_at", "must differ from eye");
    if (!(length(cross(normalize(fwd), cam.up)) > 1e-9)) o.fail("up", "must not be parallel to the viewing direction");
    o.finish({"type", "eye", "look_at", "up", "fov_y_deg", "view_height", "width", "height"});
    return cam;
}

Light parse_light(JsonObject o) {
    const std::string type = o.string("type");
    if (type == "point") {
        PointLight l{to_vec(o.vec3("position")), non_negative_rgb(o, "intensity")};
        o.finish({"type", "position", "intensity"});
        return l;
    }
    if (type == "directional") {
        const Vec3 d = to_vec(o.vec3("direction"));
        if (!(length(d) > 0)) o.fail("direction", "must be a non-zero vector");
        DirectionalLight l{normalize(d), non_negative_rgb(o, "irradiance")};
        o.finish({"type", "direction", "irradiance"});
        return l;
    }
    o.fail("type", "unknown light type '" + type + "' (expected 'point' or 'directional')");
}

std::string resolve(const std::string& file, const std::string& base_dir) {
    return std::filesystem::path(file).is_relative() ? (std::filesystem::path(base_dir) / file).string() : file;
}

// A normal map seen by the (orthographic) camera: see NormalMap.
NormalMap parse_normal_map(JsonObject& o, const Camera& cam, const std::string& base_dir) {
    if (cam.type != Camera::Type::orthographic)
        o.fail("type", "a normal_map shape needs an orthographic camera (its pixels are the camera's)");
    const std::string encoding = o.string("encoding", "unit_rgb");
    if (encoding != "unit_rgb")
        o.fail("encoding",
               "unknown encoding '" + encoding + "' (expected 'unit_rgb': n = 2 v - 1 per channel, v in [0, 1])");
    NormalMap map;
    map.file = resolve(o.string("normals"), base_dir);
    const std::string mask_file = o.has("mask") ? resolve(o.string("mask"), base_dir) : std::string();
    o.finish({"type", "normals", "mask", "encoding"});
    if (!file_exists(map.file)) o.fail("normals", "normal map not found: " + map.file);
    if (!mask_file.empty() && !file_exists(mask_file)) o.fail("mask", "mask not found: " + mask_file);
    const Image img = read_image(map.file);
    if (img.width != cam.width || img.height != cam.height) {
        o.fail("normals", map.file + " is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                              " but the camera is " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                              " (one normal per camera pixel)");
    }
    const std::vector<std::uint8_t> mask =
        mask_file.empty() ? std::vector<std::uint8_t>(img.size(), 1) : read_mask(mask_file, cam.width, cam.height);
    const CameraFrame f = camera_frame(cam);
    const double pixel = cam.view_height / cam.height;  // square pixels (camera_ray)
    const double half_w = 0.5 * pixel * cam.width, half_h = 0.5 * cam.view_height;
    map.width = cam.width;
    map.height = cam.height;
    map.facing = -f.forward;
    map.step_x = pixel * f.right;
    map.step_y = -pixel * f.up;
    map.corner = cam.look_at - half_w * f.right + half_h * f.up;
    map.normals.assign(img.size(), Vec3{});
    for (std::size_t i = 0; i < img.size(); ++i) {
        if (!mask[i]) continue;
        const Rgb v = img.at(i);
        const Vec3 n{2 * v.r - 1, 2 * v.g - 1, 2 * v.b - 1};  // unit_rgb: v = (n + 1) / 2
        const double len = length(n);
        if (!(len > 0.5 && len < 1.5)) {
            o.fail("normals", map.file + ": pixel (" + std::to_string(i % img.width) + ", " +
                                  std::to_string(i / img.width) + ") holds no unit normal (length " +
                                  std::to_string(len) + " after n = 2 v - 1); is it inside the mask?");
        }
        if (n.z <= 0) {  // seen edge-on or from behind: not a visible surface point
            ++map.facing_away;
            continue;
        }
        const Vec3 u = n * (1.0 / len);
        map.normals[i] = normalize(u.x * f.right + u.y * f.up + u.z * map.facing);
        ++map.pixels;
    }
    if (map.pixels == 0) o.fail(mask_file.empty() ? "normals" : "mask", "the normal map has no pixel inside the mask");
    return map;
}

Shape parse_shape(JsonObject o, const Camera& cam, const std::string& base_dir) {
    const std::string type = o.string("type");
    if (type == "normal_map") return parse_normal_map(o, cam, base_dir);
    if (type == "sphere") {
        Sphere s{to_vec(o.vec3("center")), o.number("radius")};
        if (!(s.radius > 0)) o.fail("radius", "expected a value > 0");
        o.finish({"type", "center", "radius"});
        return s;
    }
    if (type == "mesh") {
        const std::string file = resolve(o.string("file"), base_dir);
        MeshTransform xf;
        if (o.has("transform")) {
            JsonObject t = o.object("transform");
            xf.scale = t.number("scale", 1.0);
            if (!(xf.scale > 0)) t.fail("scale", "expected a value > 0");
            xf.rotate_deg = to_vec(t.vec3("rotate_deg", {0, 0, 0}));
            xf.translate = to_vec(t.vec3("translate", {0, 0, 0}));
            t.finish({"scale", "rotate_deg", "translate"});
        }
        o.finish({"type", "file", "transform"});
        if (!file_exists(file)) o.fail("file", "mesh file not found: " + file);
        return load_mesh(file, xf);
    }
    o.fail("type", "unknown shape type '" + type + "' (expected 'mesh', 'sphere' or 'normal_map')");
}

}  // namespace

void Bounds3::extend(const Vec3& p) {
    for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], p[i]);
        hi[i] = std::max(hi[i], p[i]);
    }
}

Bounds3 scene_bounds(const Scene& scene) {
    Bounds3 b;
    for (const auto& s : scene.shapes) {
        if (const auto* m = std::get_if<TriangleMesh>(&s)) {
            for (const auto& p : m->positions) b.extend(p);
        } else if (const auto* sp = std::get_if<Sphere>(&s)) {
            b.extend(sp->center - Vec3(sp->radius, sp->radius, sp->radius));
            b.extend(sp->center + Vec3(sp->radius, sp->radius, sp->radius));
        } else {
            const auto& nm = std::get<NormalMap>(s);
            b.extend(nm.corner);
            b.extend(nm.corner + nm.width * nm.step_x + nm.height * nm.step_y);
        }
    }
    return b;
}

Scene parse_scene(const std::string& json_text, const std::string& name, const std::string& base_dir) {
    return parse_scene_json(parse_json_text(json_text, name), name, base_dir);
}

Scene parse_scene_json(const Json& j, const std::string& name, const std::string& base_dir) {
    JsonObject root(j, name, "");
    Scene scene;
    scene.file = name;
    scene.camera = parse_camera(root.object("camera"));
    for (auto& l : root.object_list("lights")) scene.lights.push_back(parse_light(l));
    for (auto& s : root.object_list("shapes")) scene.shapes.push_back(parse_shape(s, scene.camera, base_dir));
    if (root.has("ambient")) scene.ambient = non_negative_rgb(root, "ambient");
    scene.unit_mm = root.number("unit_mm", 1.0);
    if (!(scene.unit_mm > 0)) root.fail("unit_mm", "expected a value > 0 (millimetres per scene unit)");
    scene.exposure = root.number("exposure", 1.0);
    if (!(scene.exposure > 0)) root.fail("exposure", "expected a value > 0");
    root.finish({"camera", "lights", "shapes", "ambient", "unit_mm", "exposure"});
    if (scene.shapes.empty()) root.fail("shapes", "the scene needs at least one shape");
    if (scene.lights.empty() && scene.ambient.is_black())
        root.fail("lights", "the scene needs at least one light (or a non-zero ambient)");
    return scene;
}

Scene load_scene(const std::string& path) {
    if (!file_exists(path)) throw_input_error(path, "", "scene file not found");
    const std::string dir = std::filesystem::path(path).parent_path().string();
    return parse_scene_json(parse_json_file(path), path, dir.empty() ? "." : dir);
}

}  // namespace matfit
