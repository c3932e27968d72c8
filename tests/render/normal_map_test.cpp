// The normal_map shape against an independent check: an exact sphere rendered through Embree.
#include <gtest/gtest.h>

#include <cmath>

#include "matfit/core/error.h"
#include "matfit/core/image.h"
#include "matfit/render/irradiance.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"
#include "test_util.h"

namespace matfit {
namespace {

// A unit sphere seen from +z by a W x W orthographic camera of view height 2.5, lit by one
// directional light from the upper right, as a scene file with `shape` in it.
std::string scene_text(int w, const std::string& shape) {
    return R"({"camera": {"type": "orthographic", "eye": [0, 0, 5], "look_at": [0, 0, 0], "view_height": 2.5, "width": )" +
           std::to_string(w) + R"(, "height": )" + std::to_string(w) + R"(},
      "lights": [{"type": "directional", "direction": [-0.6, -0.5, -0.62], "irradiance": [1.5, 1.2, 1.0]}],
      "shapes": [)" +
           shape + "]}";
}

// The sphere's normals in the map's frame (x right, y up, z towards the camera, rows top to
// bottom) encoded n = 2 v - 1, and a mask of the pixels whose centre is well inside the disc.
void write_sphere_map(const std::filesystem::path& dir, int w) {
    Image normals(w, w), mask(w, w);
    for (int y = 0; y < w; ++y)
        for (int x = 0; x < w; ++x) {
            const double u = ((x + 0.5) / w * 2 - 1) * 1.25, v = (1 - (y + 0.5) / w * 2) * 1.25;
            const double r2 = u * u + v * v;
            if (r2 > 0.95) continue;  // clear of the silhouette
            const Vec3 n{u, v, std::sqrt(1 - r2)};
            normals.set(x, y, Rgb(0.5 * (n.x + 1), 0.5 * (n.y + 1), 0.5 * (n.z + 1)));
            mask.set(x, y, Rgb(1, 1, 1));
        }
    write_image((dir / "normals.exr").string(), normals);
    write_image((dir / "mask.exr").string(), mask);
}

TEST(NormalMap, RendersAsTheSphereItsNormalsComeFrom) {
    const auto dir = testing::temp_dir();
    constexpr int kW = 64;
    write_sphere_map(dir, kW);
    const Scene sphere = parse_scene(scene_text(kW, R"({"type": "sphere", "center": [0, 0, 0], "radius": 1})"),
                                     "sphere.json", dir.string());
    const Scene map = parse_scene(
        scene_text(kW,
                   R"({"type": "normal_map", "normals": "normals.exr", "mask": "mask.exr", "encoding": "unit_rgb"})"),
        "map.json", dir.string());
    const auto& nm = std::get<NormalMap>(map.shapes[0]);
    EXPECT_EQ(nm.facing_away, 0u);
    const PhongMaterial m{{0.5, 0.4, 0.3}, 0.4, 12, {}};
    const RayScene rs(sphere), rm(map);
    const Image a = render(sphere, rs, m), b = render(map, rm, m);
    // Every masked pixel matches the sphere (the light is in front: no cast shadows on a sphere);
    // a mirrored frame (x or y flipped, rows bottom to top, z away) would move the lit side and
    // the highlight.
    std::size_t compared = 0;
    double worst = 0, brightest = 0;
    for (std::size_t p = 0; p < a.size(); ++p) {
        const Rgb ca = a.at(p), cb = b.at(p);
        if (nm.normals[p].x == 0 && nm.normals[p].y == 0 && nm.normals[p].z == 0) {
            EXPECT_EQ(cb.r + cb.g + cb.b, 0.0) << "outside the mask: background";
            continue;
        }
        ++compared;
        brightest = std::max(brightest, ca.r);
        worst = std::max({worst, std::abs(ca.r - cb.r), std::abs(ca.g - cb.g), std::abs(ca.b - cb.b)});
    }
    EXPECT_GT(compared, 1900u);  // pi 0.95 / 2.5^2 of 64^2: 1,956
    EXPECT_GT(brightest, 0.3);
    EXPECT_LT(worst, 1e-4 * brightest);
    // The lit side is the upper right, in image rows top to bottom.
    EXPECT_GT(b.at(kW * 3 / 4, kW / 4).r, 5 * b.at(kW / 4, kW * 3 / 4).r);
}

TEST(NormalMap, CastsNoShadowsAndCoversOnlyItsMask) {
    const auto dir = testing::temp_dir();
    constexpr int kW = 32;
    write_sphere_map(dir, kW);
    const Scene map =
        parse_scene(scene_text(kW, R"({"type": "normal_map", "normals": "normals.exr", "mask": "mask.exr"})"),
                    "map.json", dir.string());
    const RayScene rays(map);
    const auto& nm = std::get<NormalMap>(map.shapes[0]);
    EXPECT_EQ(visible_pixels(map, rays).size(), nm.pixels);
    // A shadow ray leaving the plane towards any light in front of it is never blocked.
    const auto hit = rays.intersect(camera_ray(map.camera, camera_frame(map.camera), kW / 2 + 0.5, kW / 2 + 0.5));
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->position.z, 0, 1e-12);
    for (const Vec3 d : {Vec3{0.6, 0.5, 0.62}, Vec3{-0.9, 0.1, 0.05}, Vec3{0, 0, 1}})
        EXPECT_FALSE(rays.occluded(rays.offset_origin(*hit, normalize(d)), normalize(d), 1e9));
}

TEST(NormalMap, PixelsFacingAwayAreLeftOutAndCounted) {
    const auto dir = testing::temp_dir();
    Image normals(4, 4);
    for (std::size_t p = 0; p < normals.size(); ++p) normals.set(p, Rgb(0.5, 0.5, 1.0));  // n = +z
    normals.set(1, 2, Rgb(0.5, 0.5, 0.0));                                                // n = -z
    normals.set(2, 2, Rgb(1.0, 0.5, 0.5));                                                // n = +x: edge-on
    write_image((dir / "n.exr").string(), normals);
    const Scene s = parse_scene(
        R"({"camera": {"type": "orthographic", "eye": [0, 0, 5], "look_at": [0, 0, 0], "view_height": 2, "width": 4, "height": 4},
            "lights": [{"type": "directional", "direction": [0, 0, -1], "irradiance": [1, 1, 1]}],
            "shapes": [{"type": "normal_map", "normals": "n.exr"}]})",
        "s.json", dir.string());
    const auto& m = std::get<NormalMap>(s.shapes[0]);
    EXPECT_EQ(m.facing_away, 2u);
    EXPECT_EQ(m.pixels, 14u);
    EXPECT_EQ(m.normal_at(1, 2), nullptr);
    ASSERT_NE(m.normal_at(0, 0), nullptr);
    EXPECT_NEAR(m.normal_at(0, 0)->z, 1.0, 1e-12);
    // Pixel (0, 0) is the top-left: its corner is at (-1, 1) on the plane z = 0.
    EXPECT_NEAR(m.corner.x, -1, 1e-12);
    EXPECT_NEAR(m.corner.y, 1, 1e-12);
    EXPECT_NEAR(m.step_y.y, -0.5, 1e-12);
}

TEST(NormalMap, TheTranslucentModelRefusesIt) {
    const auto dir = testing::temp_dir();
    write_sphere_map(dir, 16);
    const Scene map =
        parse_scene(scene_text(16, R"({"type": "normal_map", "normals": "normals.exr", "mask": "mask.exr"})"),
                    "map.json", dir.string());
    const RayScene rays(map);
    const std::string msg = testing::message_of<InputError>([&] { sample_irradiance_points(map, rays, 0.1, 1000000); });
    EXPECT_NE(msg.find("normals.exr: a normal_map shape has no volume"), std::string::npos) << msg;
}

// A point light inside a closed shape lights nothing the camera sees: refused, naming the light.
TEST(LightsOutside, ALightInsideAShapeIsRefused) {
    const std::string mesh = std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/bunny_res2.ply";  // open at its base
    auto scene_with = [&](const std::string& position, const std::string& shape) {
        return parse_scene(
            R"({"camera": {"type": "perspective", "eye": [0, 0.1, 1], "look_at": [0, 0.1, 0], "fov_y_deg": 30, "width": 8, "height": 8},
            "lights": [{"type": "directional", "direction": [0, 0, -1], "irradiance": [1, 1, 1]},
                       {"type": "point", "position": )" +
                position + R"(, "intensity": [1, 1, 1]}],
            "shapes": [)" +
                shape + "]}",
            "s.json", ".");
    };
    const std::string sphere = R"({"type": "sphere", "center": [0, 0.1, 0], "radius": 0.05})";
    const std::string bunny = R"({"type": "mesh", "file": ")" + mesh + R"("})";
    for (const auto& [pos, shape] :
         {std::pair{std::string("[0, 0.12, 0.01]"), sphere}, {std::string("[-0.017, 0.11, 0.0]"), bunny}}) {
        const Scene s = scene_with(pos, shape);
        const std::string msg = testing::message_of<InputError>([&] { RayScene r(s); });
        EXPECT_NE(msg.find("s.json: lights[1]: the point light at"), std::string::npos) << msg;
        EXPECT_NE(msg.find("is inside shapes[0]"), std::string::npos) << msg;
    }
    // Outside: above, beside, and in the bunny's open base's plane below it.
    for (const char* pos : {"[0, 0.5, 0.3]", "[0.3, 0.1, 0]", "[-0.02, 0.0, 0.0]"}) {
        const Scene s = scene_with(pos, bunny);
        EXPECT_NO_THROW(RayScene r(s)) << pos;
        const Scene t = scene_with(pos, sphere);
        EXPECT_NO_THROW(RayScene r(t)) << pos;
    }
}

struct BadMap {
    std::string camera_type, shape, expected;
};

TEST(NormalMap, BadInputIsRefusedNamingTheField) {
    const auto dir = testing::temp_dir();
    write_sphere_map(dir, 16);
    Image grey(16, 16);
    for (std::size_t p = 0; p < grey.size(); ++p) grey.set(p, Rgb(0.5, 0.5, 0.5));  // n = 0: not a normal
    write_image((dir / "grey.exr").string(), grey);
    write_image((dir / "empty.exr").string(), Image(16, 16));
    write_image((dir / "small.exr").string(), Image(8, 16));
    const std::string ortho =
        R"({"type": "orthographic", "eye": [0, 0, 5], "look_at": [0, 0, 0], "view_height": 2, "width": 16, "height": 16})";
    const std::string persp =
        R"({"type": "perspective", "eye": [0, 0, 5], "look_at": [0, 0, 0], "fov_y_deg": 30, "width": 16, "height": 16})";
    const std::vector<BadMap> cases = {
        {persp, R"({"type": "normal_map", "normals": "normals.exr"})", "needs an orthographic camera"},
        {ortho, R"({"type": "normal_map", "normals": "missing.png"})", "shapes[0].normals: normal map not found"},
        {ortho, R"({"type": "normal_map", "normals": "normals.exr", "mask": "nope.png"})",
         "shapes[0].mask: mask not found"},
        {ortho, R"({"type": "normal_map", "normals": "small.exr"})", "is 8x16 but the camera is 16x16"},
        {ortho, R"({"type": "normal_map", "normals": "normals.exr", "encoding": "xyz"})", "unknown encoding 'xyz'"},
        {ortho, R"({"type": "normal_map", "normals": "grey.exr"})", "holds no unit normal"},
        {ortho, R"({"type": "normal_map", "normals": "normals.exr", "mask": "empty.exr"})", "no pixel inside the mask"},
        {ortho, R"({"type": "normal_map", "normals": "normals.exr", "mask": "mask.exr", "scale": 2})",
         "unknown field 'scale'"},
    };
    for (const auto& c : cases) {
        const std::string text =
            R"({"camera": )" + c.camera_type +
            R"(, "lights": [{"type": "directional", "direction": [0, 0, -1], "irradiance": [1, 1, 1]}], "shapes": [)" +
            c.shape + "]}";
        const std::string msg = testing::message_of<InputError>([&] { parse_scene(text, "s.json", dir.string()); });
        EXPECT_NE(msg.find(c.expected), std::string::npos) << c.shape << "\n  got: " << msg;
        EXPECT_NE(msg.find("s.json"), std::string::npos) << msg;
    }
}

}  // namespace
}  // namespace matfit
