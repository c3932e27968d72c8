#include <cstdio>

#include "commands.h"
#include "matfit/core/image.h"
#include "matfit/core/parallel.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

int run_render(const RenderArgs& args) {
    ThreadLimit limit(args.threads);
    check_render_options(args.options);
    image_format_from_path(args.output);  // reject an unwritable extension before any work
    Scene scene = load_scene(args.scene);
    apply_ambient(scene, args.ambient);
    warn_normal_maps(scene);
    const Material material = load_material(args.material);
    std::visit([&](const auto& m) { ModelTraits<std::decay_t<decltype(m)>>::warn_about(scene); }, material);
    const RayScene rays(scene);
    const Image img = render(scene, rays, material, args.options);
    write_image(args.output, img, args.png_bits);
    std::fprintf(stderr, "matfit: wrote %s (%dx%d, %d spp)\n", args.output.c_str(), img.width, img.height,
                 args.options.samples_per_pixel);
    return 0;
}

}  // namespace matfit::app
