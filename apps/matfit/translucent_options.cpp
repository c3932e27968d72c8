// What render, fit, compare and demo share: the translucent model's accuracy flags, the warnings about geometry.
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/render/renderer.h"

namespace matfit::app {

void apply_dipole_args(const DipoleArgs& args, RenderOptions& options) {
    if (!(args.max_solid_angle >= 0 && args.max_solid_angle < 4 * kPi))
        throw InputError("--max-solid-angle: expected a solid angle in [0, 4 pi) steradians (0 = brute force)");
    if (!(args.max_spacing_mm > 0 && std::isfinite(args.max_spacing_mm)))
        throw InputError("--max-spacing: expected a point spacing > 0 (mm)");
    if (args.single_samples < 1) throw InputError("--single-samples: expected at least 1");
    if (!(args.max_cache_mib > 0)) throw InputError("--max-cache-mib: expected a size > 0 (MiB)");
    options.dipole.max_solid_angle = args.max_solid_angle;
    options.dipole.max_spacing_mm = args.max_spacing_mm;
    options.dipole.single.samples = args.single_samples;
    options.dipole_cache.max_mib = args.max_cache_mib;
}

void warn_open_meshes(const Scene& scene) {
    for (const auto& shape : scene.shapes)
        if (const auto* m = std::get_if<TriangleMesh>(&shape); m && m->boundary_edges > 0)
            std::fprintf(stderr,
                         "matfit: warning: %s is not watertight (%zu boundary edges); the translucent model "
                         "treats it as closed where it can\n",
                         m->file.c_str(), m->boundary_edges);
}

void warn_normal_maps(const Scene& scene) {
    for (const auto& shape : scene.shapes)
        if (const auto* m = std::get_if<NormalMap>(&shape); m && m->facing_away > 0)
            std::fprintf(stderr,
                         "matfit: warning: %s: %zu pixels of the mask have normals facing away from the camera (z <= 0); "
                         "they are left out\n",
                         m->file.c_str(), m->facing_away);
}

}  // namespace matfit::app
