#include "matfit/scene/diligent.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"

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

}  // namespace

DiligentImport import_diligent(const std::string& folder, const std::string& image, const std::string& scene_dir) {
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
    s["shapes"] = Json::array({{{"type", "normal_map"},
                                {"normals", relative_to(normals, scene_dir)},
                                {"mask", relative_to(mask, scene_dir)},
                                {"encoding", "unit_rgb"}}});
    return out;
}

}  // namespace matfit
