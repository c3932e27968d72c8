// matfit export: a material (and optionally its scene) in a renderer's own terms (docs/export.md).
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/export/export.h"
#include "matfit/render/material_io.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

exporting::Format parse_export_format(const std::string& flag, const std::string& name) {
    const auto f = exporting::parse_format(name);
    if (!f) throw InputError(flag + ": " + exporting::unknown_format_message(name));
    return *f;
}

void export_and_report(const Material& material, exporting::Format format, const Scene* scene,
                       const std::string& outdir, const exporting::ExportOptions& options) {
    const exporting::ExportResult r = exporting::export_material(material, format, scene, outdir, options);
    for (const std::string& w : r.warnings) std::fprintf(stderr, "matfit: warning: %s\n", w.c_str());
    std::string files;
    for (const std::string& f : r.files) files += (files.empty() ? "" : ",") + f;
    std::printf("exported to %s: %s/{%s}\n", exporting::format_name(format), outdir.c_str(), files.c_str());
    if (format == exporting::Format::blender && scene)
        std::printf("render: blender -b --python-exit-code 1 --python %s/scene.py -- --render render.exr\n",
                    outdir.c_str());
}

int run_export(const ExportArgs& args) {
    const exporting::Format format = parse_export_format("--to", args.format);
    const Material material = load_material(args.material);
    std::optional<Scene> scene;
    if (!args.scene.empty()) scene = load_scene(args.scene);
    exporting::ExportOptions options;
    options.samples = args.samples;
    options.overwrite = args.force;
    export_and_report(material, format, scene ? &*scene : nullptr, args.outdir, options);
    return 0;
}

}  // namespace matfit::app
