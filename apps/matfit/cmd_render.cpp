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
    image_format_from_path(args.output);  // reject an unwritable extension before any work
    const Scene scene = load_scene(args.scene);
    const Material material = load_material(args.material);
    if (std::holds_alternative<DipoleMaterial>(material))
        for (const auto& shape : scene.shapes)
            if (const auto* m = std::get_if<TriangleMesh>(&shape); m && m->boundary_edges > 0)
                std::fprintf(stderr,
                             "matfit: warning: %s is not watertight (%zu boundary edges); the translucent model "
                             "treats it as closed where it can\n",
                             m->file.c_str(), m->boundary_edges);
    const RayScene rays(scene);
    const Image img = render(scene, rays, material, RenderOptions{.samples_per_pixel = args.spp});
    write_image(args.output, img, args.png_bits);
    std::fprintf(stderr, "matfit: wrote %s (%dx%d, %d spp)\n", args.output.c_str(), img.width, img.height, args.spp);
    return 0;
}

}  // namespace matfit::app
