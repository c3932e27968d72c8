#include "matfit/scene/diligent.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <vector>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/vec.h"

namespace matfit {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> read_lines(const fs::path& file) {
    if (!file_exists(file)) throw_input_error(file.string(), "", "not found (a DiLiGenT-style folder holds it)");
    std::ifstream in(file);
    if (!in) throw_input_error(file.string(), "", "cannot open the file");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.find_first_not_of(" \t") != std::string::npos) lines.push_back(line);
    }
    return lines;
}

// Row `row` (0-based) of a table of three numbers per line.
std::array<double, 3> triple(const fs::path& file, const std::vector<std::string>& lines, std::size_t row) {
    std::istringstream is(lines[row]);
    std::array<double, 3> v{};
    std::string rest;
    if (!(is >> v[0] >> v[1] >> v[2]) || (is >> rest) || !std::isfinite(v[0] + v[1] + v[2]))
        throw InputError(file.string() + ":" + std::to_string(row + 1) + ": expected three numbers, found '" +
                         lines[row] + "'");
    return v;
}

// Relative to `dir` when the two share a folder below the root, else absolute.
std::string relative_to(const fs::path& file, const std::string& dir) {
    const fs::path a = fs::weakly_canonical(fs::absolute(file)),
                   b = fs::weakly_canonical(fs::absolute(dir.empty() ? "." : dir));
    auto ia = a.begin(), ib = b.begin();
    if (ia != a.end()) ++ia;  // the root
    if (ib != b.end()) ++ib;
    if (ia == a.end() || ib == b.end() || *ia != *ib) return a.generic_string();
    std::error_code ec;
    const fs::path rel = fs::relative(a, b, ec);
    return ec || rel.empty() ? a.generic_string() : rel.generic_string();
}

// The mask's sphere (diligent.h): centroid and area-equivalent radius of its pixels, then the map's
// normals against the sphere's at the pixel centres inside it.
DiligentSphere mask_sphere(const fs::path& mask_file, const Image& normals) {
    const int w = normals.width, h = normals.height;
    const std::vector<std::uint8_t> mask = read_mask(mask_file.string(), w, h);
    const auto centre_x = [w](int x) { return x + 0.5 - 0.5 * w; };
    const auto centre_y = [h](int y) { return 0.5 * h - (y + 0.5); };
    DiligentSphere s;
    double sx = 0, sy = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (mask[static_cast<std::size_t>(y) * w + x]) ++s.mask_pixels, sx += centre_x(x), sy += centre_y(y);
    if (s.mask_pixels < 4)
        throw_input_error(mask_file.string(), "",
                          "the mask holds " + std::to_string(s.mask_pixels) +
                              " pixels: too few for a sphere (expected the object's silhouette)");
    const double n = static_cast<double>(s.mask_pixels);
    s.center[0] = sx / n, s.center[1] = sy / n;
    s.radius = std::sqrt(n / std::numbers::pi);
    double angle2 = 0;
    std::size_t inside = 0, disc_only = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double dx = (centre_x(x) - s.center[0]) / s.radius, dy = (centre_y(y) - s.center[1]) / s.radius;
            const double r2 = dx * dx + dy * dy;
            if (!mask[static_cast<std::size_t>(y) * w + x]) {
                disc_only += r2 < 1;
                continue;
            }
            if (r2 >= 1) {
                ++s.outside;
                continue;
            }
            const Rgb v = normals.at(x, y);  // unit_rgb: n = 2 v - 1
            const Vec3 raw(2 * v.r - 1, 2 * v.g - 1, 2 * v.b - 1);
            if (!(length(raw) > 0.5)) continue;  // not a normal (the scene's loader refuses it, naming the pixel)
            const Vec3 m = normalize(raw);
            const double c = std::clamp(dot(m, Vec3(dx, dy, std::sqrt(1 - r2))), -1.0, 1.0);
            const double a = std::acos(c) * 180 / std::numbers::pi;
            angle2 += a * a, ++inside;
            s.map_max_deg = std::max(s.map_max_deg, a);
        }
    s.map_rms_deg = inside ? std::sqrt(angle2 / static_cast<double>(inside)) : 0;
    s.mismatch = static_cast<double>(s.outside + disc_only) / n;
    return s;
}

}  // namespace

DiligentImport import_diligent(const std::string& folder, const std::string& image, const std::string& scene_dir,
                               DiligentShape shape) {
    const fs::path dir(folder);
    if (!is_folder(dir)) throw InputError(folder + ": not a folder (expected a DiLiGenT-style folder)");
    const auto names = read_lines(dir / "filenames.txt");
    const auto directions = read_lines(dir / "light_directions.txt");
    const auto intensities = read_lines(dir / "light_intensities.txt");
    if (directions.size() != names.size() || intensities.size() != names.size()) {
        throw InputError((dir / "light_directions.txt").string() + ": " + std::to_string(directions.size()) +
                         " rows, " + "light_intensities.txt " + std::to_string(intensities.size()) +
                         " rows, filenames.txt " + std::to_string(names.size()) +
                         " rows: expected one row per photograph in each");
    }
    std::size_t row = names.size();
    for (std::size_t i = 0; i < names.size() && row == names.size(); ++i)
        if (names[i] == image || fs::path(names[i]).stem().string() == image) row = i;
    if (row == names.size()) {
        std::string some;
        for (std::size_t i = 0; i < std::min<std::size_t>(3, names.size()); ++i) some += (i ? ", " : "") + names[i];
        throw InputError((dir / "filenames.txt").string() + ": no photograph named '" + image + "' (it lists " +
                         std::to_string(names.size()) + (names.empty() ? "" : ": " + some + ", ...") + ")");
    }
    const auto to_light = triple(dir / "light_directions.txt", directions, row);
    const auto intensity = triple(dir / "light_intensities.txt", intensities, row);
    const double len = std::sqrt(to_light[0] * to_light[0] + to_light[1] * to_light[1] + to_light[2] * to_light[2]);
    if (!(len > 0))
        throw InputError((dir / "light_directions.txt").string() + ":" + std::to_string(row + 1) +
                         ": a zero direction");
    if (intensity[0] < 0 || intensity[1] < 0 || intensity[2] < 0)
        throw InputError((dir / "light_intensities.txt").string() + ":" + std::to_string(row + 1) +
                         ": expected intensities >= 0");

    const fs::path normals = dir / "Normal_gt.png", mask = dir / "mask.png", photo = dir / names[row];
    for (const fs::path& f : {normals, mask, photo})
        if (!file_exists(f)) throw InputError(f.string() + ": not found (a DiLiGenT-style folder holds it)");
    const Image n = read_image(normals.string());

    DiligentImport out;
    out.row = static_cast<int>(row + 1);
    out.width = n.width;
    out.height = n.height;
    out.photo = photo.string();
    Json& s = out.scene;
    const double h = n.height;
    s["camera"] = {{"type", "orthographic"}, {"eye", {0, 0, std::max(n.width, n.height)}},
                   {"look_at", {0, 0, 0}},   {"up", {0, 1, 0}},
                   {"view_height", h},       {"width", n.width},
                   {"height", n.height}};
    s["lights"] = Json::array({{{"type", "directional"},
                                {"direction", {-to_light[0] / len, -to_light[1] / len, -to_light[2] / len}},
                                {"irradiance", {intensity[0], intensity[1], intensity[2]}}}});
    out.mask = mask.string();
    if (shape == DiligentShape::sphere) {
        out.sphere = mask_sphere(mask, n);
        s["shapes"] = Json::array({{{"type", "sphere"},
                                    {"center", {out.sphere.center[0], out.sphere.center[1], 0}},
                                    {"radius", out.sphere.radius}}});
        return out;
    }
    s["shapes"] = Json::array({{{"type", "normal_map"},
                                {"normals", relative_to(normals, scene_dir)},
                                {"mask", relative_to(mask, scene_dir)},
                                {"encoding", "unit_rgb"}}});
    return out;
}

}  // namespace matfit
