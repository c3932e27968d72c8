#include <cmath>
#include <cstdio>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/image.h"
#include "matfit/core/parallel.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

void apply_dipole_args(const DipoleArgs& args, RenderOptions& options) {
    if (!(args.max_solid_angle >= 0 && args.max_solid_angle < 4 * kPi))
        throw InputError("--max-solid-angle: expected a solid angle in [0, 4 pi) steradians (0 = brute force)");
    if (!(args.max_spacing_mm > 0 && std::isfinite(args.max_spacing_mm)))
        throw InputError("--max-spacing: expected a point spacing > 0 (mm)");
    if (args.single_samples < 1) throw InputError("--single-samples: expected at least 1");
    options.dipole.max_solid_angle = args.max_solid_angle;
    options.dipole.max_spacing_mm = args.max_spacing_mm;
    options.dipole.single.samples = args.single_samples;
}

void warn_open_meshes(const Scene& scene) {
    for (const auto& shape : scene.shapes)
        if (const auto* m = std::get_if<TriangleMesh>(&shape); m && m->boundary_edges > 0)
            std::fprintf(stderr,
                         "matfit: warning: %s is not watertight (%zu boundary edges); the translucent model "
                         "treats it as closed where it can\n",
                         m->file.c_str(), m->boundary_edges);
}

int run_render(const RenderArgs& args) {
    ThreadLimit limit(args.threads);
    image_format_from_path(args.output);  // reject an unwritable extension before any work
    const Scene scene = load_scene(args.scene);
    const Material material = load_material(args.material);
    RenderOptions options{.samples_per_pixel = args.spp};
    apply_dipole_args(args.dipole, options);
    if (std::holds_alternative<DipoleMaterial>(material)) warn_open_meshes(scene);
    const RayScene rays(scene);
    const Image img = render(scene, rays, material, options);
    write_image(args.output, img, args.png_bits);
    std::fprintf(stderr, "matfit: wrote %s (%dx%d, %d spp)\n", args.output.c_str(), img.width, img.height, args.spp);
    return 0;
}

}  // namespace matfit::app
