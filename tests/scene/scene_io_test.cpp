#include <gtest/gtest.h>

#include "matfit/core/error.h"
#include "matfit/scene/scene_io.h"
#include "test_util.h"

namespace matfit {

static const std::string kCamera =
    R"("camera": {"type": "perspective", "eye": [0, 0, 5], "look_at": [0, 0, 0], "fov_y_deg": 30, "width": 8, "height": 6})";

static std::string scene_text(const std::string& extra_lights = "",
                              const std::string& shapes = R"([{"type": "sphere", "center": [0, 0, 0], "radius": 1}])") {
    return "{" + kCamera + R"(, "lights": [{"type": "point", "position": [1, 2, 3], "intensity": [1, 1, 1]})" +
           extra_lights + R"(], "shapes": )" + shapes + "}";
}

TEST(SceneIo, ParsesCameraLightsShapesAndDefaults) {
    const Scene s =
        parse_scene(scene_text(R"(, {"type": "directional", "direction": [0, 0, -2], "irradiance": [0.5, 0.5, 0.5]})"),
                    "s.json", ".");
    EXPECT_EQ(s.camera.width, 8);
    EXPECT_EQ(s.camera.height, 6);
    EXPECT_EQ(s.camera.up.y, 1);  // default up
    ASSERT_EQ(s.lights.size(), 2u);
    EXPECT_NEAR(std::get<DirectionalLight>(s.lights[1]).direction.z, -1, 1e-12);  // normalised
    ASSERT_EQ(s.shapes.size(), 1u);
    EXPECT_EQ(s.unit_mm, 1.0);
    EXPECT_EQ(s.exposure, 1.0);
    EXPECT_TRUE(s.ambient.is_black());
}

TEST(SceneIo, MeshPathsResolveAgainstTheSceneFolder) {
    const auto dir = testing::temp_dir();
    std::filesystem::create_directories(dir / "meshes");
    testing::write_file(dir / "meshes" / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const std::string path = testing::write_file(
        dir / "scene.json",
        scene_text("",
                   R"([{"type": "mesh", "file": "meshes/t.obj", "transform": {"scale": 2, "translate": [0, 0, 1]}}])"));
    const Scene s = load_scene(path);
    const auto& m = std::get<TriangleMesh>(s.shapes[0]);
    EXPECT_EQ(m.triangle_count(), 1u);
    EXPECT_EQ(m.positions[1].x, 2);
    EXPECT_EQ(m.positions[1].z, 1);
}

struct BadScene {
    std::string text, expected;
};

class SceneIoErrors : public ::testing::TestWithParam<BadScene> {};

TEST_P(SceneIoErrors, OneClearLineNamingFileAndField) {
    const auto msg = testing::message_of<InputError>([&] { parse_scene(GetParam().text, "s.json", "."); });
    EXPECT_NE(msg.find(GetParam().expected), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(
    All, SceneIoErrors,
    ::testing::Values(
        BadScene{"{\"camera\": ", "s.json: invalid JSON at line 1"},
        BadScene{R"({"lights": [], "shapes": []})", "s.json: camera: missing required field"},
        BadScene{"{" + kCamera + R"(, "lights": [], "shapes": [], "exposur": 2})",
                 "s.json: unknown field 'exposur'; did you mean 'exposure'?"},
        BadScene{scene_text("", R"([{"type": "cube"}])"), "s.json: shapes[0].type: unknown shape type 'cube'"},
        BadScene{scene_text("", R"([{"type": "sphere", "center": [0, 0, 0], "radius": -1}])"),
                 "s.json: shapes[0].radius: expected a value > 0"},
        BadScene{scene_text("", R"([{"type": "mesh", "file": "nope.ply"}])"),
                 "s.json: shapes[0].file: mesh file not found"},
        BadScene{scene_text(R"(, {"type": "spot"})"), "s.json: lights[1].type: unknown light type 'spot'"},
        BadScene{scene_text(R"(, {"type": "point", "position": [0, 0, 0], "intensity": [-1, 0, 0]})"),
                 "s.json: lights[1].intensity: expected non-negative values"},
        BadScene{
            R"({"camera": {"type": "perspective", "eye": [0, 0, 5], "look_at": [0, 0, 0], "fov_y_deg": 190, "width": 8, "height": 6}, "lights": [], "shapes": []})",
            "s.json: camera.fov_y_deg: expected a value in (0, 180) degrees"},
        BadScene{
            R"({"camera": {"type": "perspective", "eye": [0, 0, 5], "look_at": [0, 0, 0], "fov_y_deg": 30, "width": 0, "height": 6}, "lights": [], "shapes": []})",
            "s.json: camera.width: expected an integer in [1, 16384]"},
        BadScene{
            R"({"camera": {"type": "perspective", "eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 0, 1], "fov_y_deg": 30, "width": 8, "height": 6}, "lights": [], "shapes": []})",
            "s.json: camera.up: must not be parallel"},
        BadScene{"{" + kCamera + R"(, "lights": [], "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]})",
                 "s.json: lights: the scene needs at least one light"},
        BadScene{"{" + kCamera +
                     R"(, "lights": [{"type": "point", "position": [1, 2, 3], "intensity": [1, 1, 1]}], "shapes": []})",
                 "s.json: shapes: the scene needs at least one shape"}),
    [](const auto& c) { return testing::case_name(c.index, c.param.expected); });

}  // namespace matfit
