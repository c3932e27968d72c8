// matfit compare: how well a material predicts a photograph (the fit's error, without fitting):
// for relighting checks, a fitted material against photographs it was not fitted to.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/render/material_io.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

int run_compare(const CompareArgs& args) {
    ThreadLimit limit(args.threads);
    check_render_options(args.options);
    Scene scene = load_scene(args.scene);
    apply_ambient(scene, args.ambient);
    warn_normal_maps(scene);
    const Material material = load_material(args.material);
    const Target target = load_target(args.target, scene.camera, args.target_encoding);
    std::visit([&](const auto& m) { ModelTraits<std::decay_t<decltype(m)>>::warn_about(scene); }, material);
    // The space of this one material: every parameter fixed at its value (the cache needs no range).
    ParameterSpace space = ParameterSpace::for_material(material);
    space.fix_all(material);
    RenderOptions options = args.options;
    space.configure(options);
    const RayScene rays(scene);
    const std::vector<std::uint32_t> visible = visible_pixels(scene, rays);
    const std::vector<std::uint32_t> pixels =
        objective_pixels(visible, {}, args.keep_clipped ? std::span<const std::uint8_t>{} : target.clipped);
    if (pixels.empty())
        throw InputError(args.scene + ": the object covers no pixel of the camera (outside clipped pixels)");
    const std::size_t clipped = visible.size() - pixels.size();
    const ShadingCache cache(scene, rays, pixels, material, options);
    const ImageObjective objective(cache, space, target);
    const double error = objective.error(material);
    std::printf("error %.6e over %zu object pixels (%zu clipped left out)  %s vs %s\n", error, pixels.size(), clipped,
                args.material.c_str(), args.target.c_str());

    if (args.outdir.empty()) return 0;
    const std::filesystem::path out(args.outdir);
    std::filesystem::create_directories(out);
    // The render (the reference renderer), the target as linear radiance, and their difference in
    // display values times 4 (clipped pixels left out of the error in magenta).
    const Image img = render(scene, rays, material, options);
    const Image tgt = target.linear_image();
    Image diff(img.width, img.height);
    std::vector<std::uint8_t> used(img.size(), 0);
    for (std::uint32_t p : pixels) used[p] = 1;
    for (std::uint32_t p : visible) {
        if (!used[p]) {
            diff.set(p, Rgb(1, 0, 1));
            continue;
        }
        const EncodedRgb a = encode_for_comparison(img.at(p), target.ldr),
                         b = encode_for_comparison(tgt.at(p), target.ldr);
        diff.set(p,
                 srgb_decode(EncodedRgb{std::min(1.0, 4 * std::abs(a.r - b.r)), std::min(1.0, 4 * std::abs(a.g - b.g)),
                                        std::min(1.0, 4 * std::abs(a.b - b.b))}));
    }
    write_image((out / "render.png").string(), img);
    write_image((out / "target.png").string(), tgt);
    write_image((out / "diff.png").string(), diff);
    Json res;
    res["error"] = error;
    res["pixels"] = pixels.size();
    res["clipped_pixels"] = clipped;
    res["scene"] = args.scene;
    res["material"] = args.material;
    res["target"] = args.target;
    res["target_encoding"] = target.raw || !target.ldr ? "linear" : "srgb";
    write_text_atomic((out / "compare.json").string(), res.dump(2) + "\n");
    std::printf("wrote %s/{render.png,target.png,diff.png,compare.json}\n", args.outdir.c_str());
    return 0;
}

}  // namespace matfit::app
