#include "matfit/export/export.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/json_reader.h"
#include "matfit/export/writers.h"

namespace matfit::exporting {

namespace {

constexpr Format kFormats[] = {Format::blender, Format::pbrt_v4, Format::mitsuba3, Format::mitsuba06};

// A binary little-endian PLY of the mesh as matfit shades it: world-space positions (the scene's
// transform applied) and matfit's per-vertex shading normals.
void write_ply(const std::string& path, const TriangleMesh& mesh) {
    const std::string tmp = temp_path_for(path);
    {
        std::ofstream out(tmp, std::ios::binary);
        if (!out) throw InputError(path + ": cannot write");
        out << "ply\nformat binary_little_endian 1.0\ncomment matfit export: world space, matfit's shading normals\n"
            << "element vertex " << mesh.positions.size()
            << "\nproperty float x\nproperty float y\nproperty float z\n"
               "property float nx\nproperty float ny\nproperty float nz\n"
            << "element face " << mesh.triangle_count() << "\nproperty list uchar int vertex_indices\nend_header\n";
        static_assert(std::endian::native == std::endian::little, "PLY output assumes a little-endian host");
        for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
            const Vec3& p = mesh.positions[i];
            const Vec3& n = mesh.normals[i];
            const float v[6] = {float(p.x), float(p.y), float(p.z), float(n.x), float(n.y), float(n.z)};
            out.write(reinterpret_cast<const char*>(v), sizeof v);
        }
        for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
            const unsigned char count = 3;
            out.write(reinterpret_cast<const char*>(&count), 1);
            for (int k = 0; k < 3; ++k) {
                const std::int32_t index = static_cast<std::int32_t>(mesh.indices[3 * t + k]);
                out.write(reinterpret_cast<const char*>(&index), sizeof index);
            }
        }
        if (!out) throw InputError(path + ": write failed");
    }
    commit_temp_file(tmp, path);
}

}  // namespace

const char* format_name(Format f) {
    switch (f) {
        case Format::blender: return "blender";
        case Format::pbrt_v4: return "pbrt-v4";
        case Format::mitsuba3: return "mitsuba3";
        case Format::mitsuba06: return "mitsuba0.6";
    }
    return "";
}

std::vector<std::string> format_names() {
    std::vector<std::string> out;
    for (Format f : kFormats) out.push_back(format_name(f));
    return out;
}

std::optional<Format> parse_format(const std::string& name) {
    for (Format f : kFormats)
        if (name == format_name(f)) return f;
    return std::nullopt;
}

std::string unknown_format_message(const std::string& name) {
    const std::vector<std::string> names = format_names();
    const std::string expected = quoted_alternatives(names);
    std::string msg = "unknown format '" + name + "' (expected " + expected + ")";
    // A prefix ("pbrt", "mitsuba") names its format; otherwise the closest spelling.
    std::string guess;
    for (const std::string& n : names)
        if (!name.empty() && n.rfind(name, 0) == 0) guess = guess.empty() ? n : "";
    if (guess.empty()) guess = closest_match(name, names);
    if (!guess.empty() && guess != name) msg += "; did you mean '" + guess + "'?";
    return msg;
}

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v == 0 ? 0.0 : v);  // no "-0"
    return buf;
}

double aspect(const Camera& c) { return double(c.width) / c.height; }

double shorter_axis_fov_deg(const Camera& c) {
    if (c.width >= c.height) return c.fov_y_deg;
    return 2 * std::atan(std::tan(radians(c.fov_y_deg) / 2) * aspect(c)) * 180 / kPi;
}

ExportResult export_material(const Material& material, Format format, const Scene* scene, const std::string& outdir,
                             const ExportOptions& options) {
    namespace fs = std::filesystem;
    if (options.samples < 1) throw InputError("export: samples must be at least 1, got " + std::to_string(options.samples));
    std::error_code ec;
    if (fs::exists(outdir, ec)) {
        if (!fs::is_directory(outdir, ec)) throw InputError(outdir + ": exists and is not a folder");
        if (!fs::is_empty(outdir, ec) && !options.overwrite)
            throw InputError(outdir + ": exists and is not empty (use --force to overwrite)");
    }
    SceneExport s;
    s.scene = scene;
    s.samples = options.samples;
    if (scene) {
        s.ambient = options.ambient ? *options.ambient : scene->ambient;
        for (const Shape& shape : scene->shapes)
            if (std::holds_alternative<NormalMap>(shape))
                throw InputError(scene->file + ": a normal-map shape has no surface to export (no depth); "
                                 "export the material alone (without --scene)");
    }
    fs::create_directories(outdir, ec);
    if (ec) throw InputError(outdir + ": cannot create the folder (" + ec.message() + ")");

    ExportResult result;
    if (scene) {
        for (std::size_t i = 0; i < scene->shapes.size(); ++i) {
            const auto* mesh = std::get_if<TriangleMesh>(&scene->shapes[i]);
            if (!mesh) {
                s.shape_files.emplace_back();
                continue;
            }
            fs::create_directories(fs::path(outdir) / "meshes", ec);
            const std::string name = "meshes/shape_" + std::to_string(i) + ".ply";
            write_ply((fs::path(outdir) / name).string(), *mesh);
            s.shape_files.push_back(name);
            result.files.push_back(name);
        }
    }
    using Writer = std::string (*)(const Material&, const SceneExport&, std::vector<std::string>&);
    const auto [write, extension] = [&]() -> std::pair<Writer, const char*> {
        switch (format) {
            case Format::blender: return {write_blender, ".py"};
            case Format::pbrt_v4: return {write_pbrt_v4, ".pbrt"};
            case Format::mitsuba3: return {write_mitsuba3, ".xml"};
            case Format::mitsuba06: return {write_mitsuba06, ".xml"};
        }
        throw InternalError("export: unknown format");
    }();
    const std::string file = std::string(scene ? "scene" : "material") + extension;
    const std::string text = write(material, s, result.warnings);
    write_text_atomic((fs::path(outdir) / file).string(), text);
    result.files.push_back(file);
    return result;
}

}  // namespace matfit::exporting
