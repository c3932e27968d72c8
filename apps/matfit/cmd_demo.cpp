#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/parallel.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

#ifndef MATFIT_SCENES_DIR
#define MATFIT_SCENES_DIR "scenes"
#endif

namespace matfit::app {
namespace {

// Used when the shipped bunny scene cannot be found (e.g. the binary was moved away from the repo).
constexpr const char* kSphereScene = R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "up": [0, 1, 0],
             "fov_y_deg": 35, "width": 256, "height": 256},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [20, 20, 20]},
             {"type": "point", "position": [-4, 1, 2], "intensity": [8, 8, 8]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})";

}  // namespace

int run_demo(const DemoArgs& args) {
    if (args.model != "phong") throw InputError("--model: '" + args.model + "': the demo supports 'phong'");
    ThreadLimit limit(args.threads);
    std::filesystem::create_directories(args.outdir);
    const std::filesystem::path out(args.outdir);

    const std::filesystem::path bunny = std::filesystem::path(MATFIT_SCENES_DIR) / "bunny" / "scene.json";
    std::string scene_path = bunny.string();
    if (!std::filesystem::exists(bunny)) {
        scene_path = (out / "sphere_scene.json").string();
        write_text_atomic(scene_path, kSphereScene);
        std::fprintf(stderr, "matfit demo: %s not found; using a built-in sphere scene\n", bunny.string().c_str());
    }
    const PhongMaterial truth{.kd = {0.7, 0.4, 0.2}, .ks = 0.3, .highlight_angle_deg = 15};
    const std::string truth_path = (out / "truth.json").string();
    write_material(truth_path, truth);

    const Scene scene = load_scene(scene_path);
    const RayScene rays(scene);
    const std::string target = (out / "target.exr").string();
    const Image target_image = render(scene, rays, truth);
    write_image(target, target_image);
    write_image((out / "target.png").string(), target_image);
    std::printf("matfit demo: scene %s, truth kd=[0.7, 0.4, 0.2] ks=0.3 b=15 deg, target %s\n", scene_path.c_str(),
                target.c_str());
    std::printf("fitting with the paper's GA (40 individuals, 50 generations, probabilities 0.8, Table 2 start)...\n");
    std::fflush(stdout);

    FitArgs fit;
    fit.scene = scene_path;
    fit.target = target;
    fit.model = "phong";
    fit.outdir = (out / "fit").string();
    fit.truth = truth_path;
    fit.ga.seed = args.seed;
    fit.threads = args.threads;
    fit.quiet = true;
    const int rc = run_fit(fit);
    std::printf("images: %s (target), %s/best.png (fit), %s/gen_*.png (every 10 generations)\n",
                (out / "target.png").string().c_str(), fit.outdir.c_str(), fit.outdir.c_str());
    return rc;
}

}  // namespace matfit::app
