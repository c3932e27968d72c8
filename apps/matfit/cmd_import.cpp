// matfit import-diligent: a scene file from a DiLiGenT-style photometric-stereo folder.
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <sstream>
#include <vector>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/fitting/capture.h"
#include "matfit/scene/diligent.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

namespace {

// When --shape sphere warns: a disc's pixels disagree with the disc of their area in under 1% of
// them (the shipped ball's mask in 0.1%), a square's in 18%, an ellipse's of axes 1 : 0.9 in 7%;
// the shipped ball's map departs from its sphere by 0.4 deg RMS.
constexpr double kNotADisc = 0.05, kNotASphereDeg = 5;

// One photograph's scene, written to `path` (it must load: the normal map and mask included).
DiligentImport write_diligent_scene(const std::string& folder, const std::string& image, const std::string& path,
                                    const std::string& out_dir, DiligentShape shape) {
    const DiligentImport imp = import_diligent(folder, image, out_dir, shape);
    std::string text = "{\n";  // one line per section: easy to read and to edit
    for (auto it = imp.scene.begin(); it != imp.scene.end(); ++it)
        text += "  \"" + it.key() + "\": " + it.value().dump() + (std::next(it) == imp.scene.end() ? "\n" : ",\n");
    text += "}\n";
    parse_scene(text, path, out_dir);
    write_text_atomic(path, text);
    return imp;
}

}  // namespace

int run_import_diligent(const ImportArgs& args) {
    const std::filesystem::path out(args.output);
    std::vector<std::string> images;
    std::stringstream list(args.image);
    for (std::string item; std::getline(list, item, ',');)
        if (!item.empty()) images.push_back(item);
    if (images.empty()) throw InputError("--image: '" + args.image + "': expected a photograph's name (052) or a list");
    if (out.extension() != ".json")
        throw InputError("-o " + args.output + ": expected a .json " + (images.size() == 1 ? "scene" : "capture") +
                         " file");
    const std::string out_dir = out.parent_path().empty() ? "." : out.parent_path().string();
    if (!std::filesystem::is_directory(out_dir)) throw InputError("-o " + args.output + ": no folder " + out_dir);
    const DiligentShape shape = args.shape == "sphere" ? DiligentShape::sphere : DiligentShape::normal_map;
    // The sphere's line (once): what it is and how far the folder's normal map is from it.
    const auto print_sphere = [&](const DiligentImport& imp) {
        if (shape != DiligentShape::sphere) return;
        const DiligentSphere& s = imp.sphere;
        std::printf(
            "  sphere of the mask's %zu pixels: centre [%.3f, %.3f, 0], radius %.3f; the normal map differs from "
            "it by %.2f deg RMS, up to %.1f deg, inside it (%zu mask pixels outside it)\n",
            s.mask_pixels, s.center[0], s.center[1], s.radius, s.map_rms_deg, s.map_max_deg, s.outside);
        // A mask that is no disc, or a map that is no sphere's: the object is likely not a sphere.
        if (s.mismatch > kNotADisc || s.map_rms_deg > kNotASphereDeg)
            std::fprintf(stderr,
                         "matfit: warning: %s: --shape sphere: the mask differs from the disc of its area in %.1f%% of "
                         "its pixels and the normal map from the sphere's normals by %.1f deg RMS: is the object a "
                         "sphere? (--shape normal_map uses the map)\n",
                         imp.mask.c_str(), 100 * s.mismatch, s.map_rms_deg);
    };
    if (images.size() == 1) {
        const DiligentImport imp = write_diligent_scene(args.folder, images[0], args.output, out_dir, shape);
        const auto& light = imp.scene["lights"][0];
        const bool sphere = shape == DiligentShape::sphere;
        std::printf(
            "wrote %s: %dx%d orthographic camera, %s of %s, one directional light from row %d\n"
            "  direction %s (the way the light travels), irradiance %s\n",
            args.output.c_str(), imp.width, imp.height, sphere ? "the sphere of the mask" : "normal map and mask",
            args.folder.c_str(), imp.row, light["direction"].dump().c_str(), light["irradiance"].dump().c_str());
        print_sphere(imp);
        std::printf("fit it:  matfit fit %s %s --target-encoding linear%s%s -o fit-%s\n", args.output.c_str(),
                    imp.photo.c_str(), sphere ? " --mask " : "", sphere ? imp.mask.c_str() : "",
                    std::filesystem::path(imp.photo).stem().c_str());
        return 0;
    }
    // Several photographs: a scene per photograph beside the capture file (NAME.IMAGE.json), and
    // the capture listing them (paths relative to its folder).
    fitting::Capture capture;
    const std::filesystem::path dir = std::filesystem::absolute(out_dir);
    for (const std::string& image : images) {
        const std::string stem = std::filesystem::path(image).stem().string();
        const std::filesystem::path scene = dir / (out.stem().string() + "." + stem + ".json");
        const DiligentImport imp = write_diligent_scene(args.folder, image, scene.string(), out_dir, shape);
        const auto relative = [&](const std::string& f) {
            return std::filesystem::absolute(f).lexically_relative(dir).string();
        };
        capture.views.push_back({.scene = scene.filename().string(),
                                 .target = relative(imp.photo),
                                 .target_encoding = "linear",
                                 .mask = shape == DiligentShape::sphere ? relative(imp.mask) : ""});
        std::printf("wrote %s (row %d)\n", scene.string().c_str(), imp.row);
        if (&image == &images.front()) print_sphere(imp);
    }
    fitting::write_capture(args.output, capture);
    std::printf("wrote %s: %zu views\nfit them together:  matfit fit --capture %s -o fit-%s\n", args.output.c_str(),
                capture.views.size(), args.output.c_str(), out.stem().c_str());
    return 0;
}

}  // namespace matfit::app
