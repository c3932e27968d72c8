// What render, fit, compare and study share: the render options' check, the warnings about geometry.
#include <cmath>
#include <cstdio>
#include <string>

#include "commands.h"
#include "matfit/core/error.h"

namespace matfit::app {

void check_render_options(const RenderOptions& options) {
    if (const std::string err = options.validate(); !err.empty()) throw InputError("--" + err);
}

void warn_normal_maps(const Scene& scene) {
    for (const auto& shape : scene.shapes)
        if (const auto* m = std::get_if<NormalMap>(&shape); m && m->facing_away > 0)
            std::fprintf(
                stderr,
                "matfit: warning: %s: %zu pixels of the mask have normals facing away from the camera (z <= 0); "
                "they are left out\n",
                m->file.c_str(), m->facing_away);
}

void apply_ambient(Scene& scene, const std::vector<double>& ambient) {
    if (ambient.empty()) return;
    for (double v : ambient)
        if (!(v >= 0 && std::isfinite(v)))
            throw InputError("--ambient: " + std::to_string(v) + ": expected three radiances >= 0 (R,G,B)");
    scene.ambient = Rgb(ambient[0], ambient[1], ambient[2]);
}

}  // namespace matfit::app
