#include "matfit/scene/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"

namespace matfit {

std::vector<Vec3> smooth_vertex_normals(const std::vector<Vec3>& positions, const std::vector<std::uint32_t>& indices) {
    std::vector<Vec3> n(positions.size());
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
        const Vec3 &a = positions[indices[t]], &b = positions[indices[t + 1]], &c = positions[indices[t + 2]];
        const Vec3 face = cross(b - a, c - a);  // length = 2 * area: area weighting for free
        for (int k = 0; k < 3; ++k) n[indices[t + k]] += face;
    }
    for (auto& v : n) {
        const double l = length(v);
        v = l > 0 ? v / l : Vec3(0, 0, 1);
    }
    return n;
}

std::size_t count_boundary_edges(const std::vector<std::uint32_t>& indices) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
    edges.reserve(indices.size());
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            std::uint32_t a = indices[t + k], b = indices[t + (k + 1) % 3];
            if (a > b) std::swap(a, b);
            edges.emplace_back(a, b);
        }
    std::sort(edges.begin(), edges.end());
    std::size_t boundary = 0;
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        if (j - i == 1) ++boundary;
        i = j;
    }
    return boundary;
}

static Vec3 rotate_xyz(const Vec3& p, const Vec3& deg) {
    Vec3 q = p;
    const double ax = radians(deg.x), ay = radians(deg.y), az = radians(deg.z);
    q = {q.x, std::cos(ax) * q.y - std::sin(ax) * q.z, std::sin(ax) * q.y + std::cos(ax) * q.z};
    q = {std::cos(ay) * q.x + std::sin(ay) * q.z, q.y, -std::sin(ay) * q.x + std::cos(ay) * q.z};
    q = {std::cos(az) * q.x - std::sin(az) * q.y, std::sin(az) * q.x + std::cos(az) * q.y, q.z};
    return q;
}

namespace {

// Assimp allocates the element counts a PLY or OFF header declares before it reads a single
// element (Assimp 5.2: an OFF header of 10^37 vertices is one allocation of that size, which ends
// the process; found by fuzz_mesh, fuzz/regressions/mesh/assimp-off-count-oom). Every element
// takes at least one byte of the file, so a count above the file's size is a broken header:
// refused before Assimp sees it. Other formats size their arrays by what they read.
void check_declared_counts(const std::string& path) {
    std::error_code ec;
    const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
    if (ec) return;  // Assimp reports what it cannot read
    std::ifstream in(path, std::ios::binary);
    std::string head(65536, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    auto refuse = [&](const std::string& what, const std::string& count) {
        throw_input_error(path, "", "the header declares " + count + " " + what + " but the file has only " +
                                        std::to_string(bytes) + " bytes");
    };
    auto too_many = [&](const std::string& token) {
        if (token.empty() || token.find_first_not_of("0123456789") != std::string::npos) return false;
        return token.size() > 19 || std::stoull(token) > bytes;
    };
    std::istringstream lines(head);
    std::string line;
    if (head.rfind("ply", 0) == 0) {
        // The whole header, strictly: Assimp 5.2's PLY reader loops forever on some malformed
        // header lines (found by fuzz_mesh, fuzz/regressions/mesh/assimp-ply-header-loop).
        static const std::vector<std::string> kTypes = {"char",  "uchar",  "short",  "ushort",  "int",
                                                        "uint",  "float",  "double", "int8",    "uint8",
                                                        "int16", "uint16", "int32",  "uint32",  "float32",
                                                        "float64"};
        auto is_type = [&](const std::string& t) { return std::find(kTypes.begin(), kTypes.end(), t) != kTypes.end(); };
        int number = 0;
        bool ended = false;
        while (std::getline(lines, line)) {
            ++number;
            if (!line.empty() && line.back() == '\r') line.pop_back();
            std::istringstream words(line);
            std::vector<std::string> w;
            for (std::string x; words >> x;) w.push_back(x);
            auto bad = [&] {
                throw_input_error(path, "", "PLY header line " + std::to_string(number) + " is not a PLY header line: '" +
                                                line.substr(0, 60) + "'");
            };
            if (number == 1) {
                if (w.size() != 1) bad();
                continue;
            }
            if (w.empty()) bad();
            if (w[0] == "end_header") {
                ended = true;
                break;
            }
            if (w[0] == "comment" || w[0] == "obj_info") continue;
            if (w[0] == "format") {
                if (w.size() != 3 || (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
                    bad();
            } else if (w[0] == "element") {
                if (w.size() != 3 || w[2].find_first_not_of("0123456789") != std::string::npos) bad();
                if (too_many(w[2])) refuse(w[1] + " elements", w[2]);
            } else if (w[0] == "property") {
                const bool list = w.size() == 5 && w[1] == "list" && is_type(w[2]) && is_type(w[3]);
                if (!list && !(w.size() == 3 && is_type(w[1]))) bad();
            } else {
                bad();
            }
        }
        if (!ended) throw_input_error(path, "", "PLY header without end_header in its first 64 KiB");
        return;
    }
    // OFF: an optional keyword line ("OFF", "COFF", "NOFF", ...), comments, then "vertices faces
    // edges": the header's first three words, comments skipped (the keyword may share its line
    // with the counts or stand alone).
    std::vector<std::string> tokens;
    while (tokens.size() < 3 && std::getline(lines, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream words(line);
        for (std::string w; tokens.size() < 3 && words >> w;) tokens.push_back(w);
    }
    if (tokens.empty() || tokens[0].size() > 8 || tokens[0].find("OFF") == std::string::npos) return;
    const std::vector<std::string> numbers(tokens.begin() + 1, tokens.end());
    if (!numbers.empty() && too_many(numbers[0])) refuse("vertices", numbers[0]);
    if (numbers.size() > 1 && too_many(numbers[1])) refuse("faces", numbers[1]);
}

}  // namespace

TriangleMesh load_mesh(const std::string& path, const MeshTransform& xf, std::size_t max_triangles) {
    if (!file_exists(path)) throw_input_error(path, "", "mesh file not found");
    check_declared_counts(path);
    Assimp::Importer importer;
    // Polygons are split into triangle fans below, not by aiProcess_Triangulate: Assimp 5.2.4's
    // triangulation aborts the process (an ai_assert) on some malformed files (found by fuzz_mesh,
    // fuzz/regressions/mesh/assimp-triangulate-abort). ValidateDataStructure turns broken imports
    // into errors before the other steps see them.
    const aiScene* ai = importer.ReadFile(
        path, aiProcess_ValidateDataStructure | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
    if (!ai || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || ai->mNumMeshes == 0)
        throw_input_error(path, "",
                          std::string("cannot read mesh: ") +
                              (importer.GetErrorString()[0] ? importer.GetErrorString() : "no meshes in file"));

    // Refused with the figure before the copies, the BVH and the irradiance points are built:
    // about 150 bytes a triangle in matfit and Embree together.
    std::size_t faces = 0;  // triangles, once polygons are fans
    for (unsigned m = 0; m < ai->mNumMeshes; ++m)
        for (unsigned f = 0; f < ai->mMeshes[m]->mNumFaces; ++f)
            faces += std::max(2u, ai->mMeshes[m]->mFaces[f].mNumIndices) - 2;
    if (faces > max_triangles)
        throw_input_error(path, "",
                          std::to_string(faces) + " triangles would need about " + std::to_string(faces * 150 >> 20) +
                              " MiB, more than the limit of " + std::to_string(max_triangles) +
                              " triangles; decimate the mesh");

    TriangleMesh mesh;
    mesh.file = path;
    bool all_have_normals = true;
    std::vector<Vec3> file_normals;
    for (unsigned m = 0; m < ai->mNumMeshes; ++m) {
        const aiMesh* am = ai->mMeshes[m];
        if (!(am->mPrimitiveTypes & (aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON))) continue;  // points, lines
        const auto base = static_cast<std::uint32_t>(mesh.positions.size());
        all_have_normals = all_have_normals && am->HasNormals();
        for (unsigned v = 0; v < am->mNumVertices; ++v) {
            const aiVector3D& p = am->mVertices[v];
            mesh.positions.emplace_back(p.x, p.y, p.z);
            file_normals.push_back(am->HasNormals() ? Vec3(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z)
                                                    : Vec3());
        }
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
            const aiFace& face = am->mFaces[f];
            for (unsigned k = 0; k < face.mNumIndices; ++k)
                if (face.mIndices[k] >= am->mNumVertices)
                    throw_input_error(path, "",
                                      "face " + std::to_string(f) + " refers to vertex " +
                                          std::to_string(face.mIndices[k]) + " of " + std::to_string(am->mNumVertices));
            // A triangle, or a polygon as a fan from its first vertex (exact for convex polygons,
            // the faces scanned meshes have); points and lines are dropped.
            for (unsigned k = 1; k + 1 < face.mNumIndices; ++k)
                for (unsigned idx : {face.mIndices[0], face.mIndices[k], face.mIndices[k + 1]})
                    mesh.indices.push_back(base + idx);
        }
    }

    // Transform: p' = T R S p; normals rotate only (uniform scale).
    if (!(xf.scale > 0) || !std::isfinite(xf.scale)) throw_input_error(path, "transform.scale", "must be > 0");
    for (auto& p : mesh.positions) p = rotate_xyz(p * xf.scale, xf.rotate_deg) + xf.translate;
    for (auto& n : file_normals) n = rotate_xyz(n, xf.rotate_deg);

    for (const auto& p : mesh.positions)
        if (!is_finite(p)) throw_input_error(path, "", "mesh has a vertex that is not a finite number");

    // Drop degenerate (zero-area) triangles: they have no normal and no area.
    std::vector<std::uint32_t> kept;
    kept.reserve(mesh.indices.size());
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const Vec3 &a = mesh.positions[mesh.indices[t]], &b = mesh.positions[mesh.indices[t + 1]],
                   &c = mesh.positions[mesh.indices[t + 2]];
        if (length(cross(b - a, c - a)) > 0)
            kept.insert(kept.end(), mesh.indices.begin() + t, mesh.indices.begin() + t + 3);
    }
    mesh.indices = std::move(kept);
    if (mesh.indices.empty()) throw_input_error(path, "", "mesh has no non-degenerate triangles");

    bool usable = all_have_normals;
    if (usable)
        for (auto& n : file_normals) {
            const double l = length(n);
            if (!(l > 0) || !std::isfinite(l)) {
                usable = false;
                break;
            }
            n = n / l;
        }
    mesh.normals = usable ? std::move(file_normals) : smooth_vertex_normals(mesh.positions, mesh.indices);
    mesh.boundary_edges = count_boundary_edges(mesh.indices);
    return mesh;
}

}  // namespace matfit
