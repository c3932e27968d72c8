// matfit import-diligent: a scene file from a DiLiGenT-style photometric-stereo folder.
#include <cstdio>
#include <filesystem>
#include <iterator>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/scene/diligent.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

int run_import_diligent(const ImportArgs& args) {
    const std::filesystem::path out(args.output);
    if (out.extension() != ".json") throw InputError("-o " + args.output + ": expected a .json scene file");
    const std::string out_dir = out.parent_path().empty() ? "." : out.parent_path().string();
    if (!std::filesystem::is_directory(out_dir)) throw InputError("-o " + args.output + ": no folder " + out_dir);
    const DiligentImport imp = import_diligent(args.folder, args.image, out_dir);
    std::string text = "{\n";  // one line per section: easy to read and to edit
    for (auto it = imp.scene.begin(); it != imp.scene.end(); ++it)
        text += "  \"" + it.key() + "\": " + it.value().dump() + (std::next(it) == imp.scene.end() ? "\n" : ",\n");
    text += "}\n";
    parse_scene(text, args.output, out_dir);  // what is written must load (the normal map and mask included)
    write_text_atomic(args.output, text);
    const auto& light = imp.scene["lights"][0];
    std::printf(
        "wrote %s: %dx%d orthographic camera, normal map and mask of %s, one directional light from row %d\n"
        "  direction %s (the way the light travels), irradiance %s\n"
        "fit it:  matfit fit %s %s --target-encoding linear -o fit-%s\n",
        args.output.c_str(), imp.width, imp.height, args.folder.c_str(), imp.row, light["direction"].dump().c_str(),
        light["irradiance"].dump().c_str(), args.output.c_str(), imp.photo.c_str(),
        std::filesystem::path(imp.photo).stem().c_str());
    return 0;
}

}  // namespace matfit::app
