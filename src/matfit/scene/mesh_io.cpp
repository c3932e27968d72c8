#include "matfit/scene/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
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

// A PLY header's elements, as far as the body check needs them.
struct PlyProperty {
    std::string name, type, count_type;  // count_type: empty unless a list
};
struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

std::uint64_t ply_type_size(const std::string& t) {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "double" || t == "float64") return 8;
    return 4;
}

// The largest length a list count of (integer) type t holds.
std::uint64_t ply_count_max(const std::string& t) {
    const std::uint64_t bits = 8 * ply_type_size(t);
    return t[0] == 'u' ? (std::uint64_t(1) << bits) - 1 : (std::uint64_t(1) << (bits - 1)) - 1;
}

// Assimp 5.2 sizes each list of a PLY body by the count it reads, before it reads an item
// (PropertyInstance::ParseInstance: avList.resize): "6666...62" read as a uchar count took 18 GB
// from a file of 351 bytes (found by fuzz_mesh, fuzz/regressions/mesh/assimp-ply-list-count). Every
// item takes at least one byte (binary: its type's size), so a count that the rest of the file
// cannot hold, or that its type cannot, is refused. ASCII: one element instance a line, as Assimp
// reads them, the count a whole number, every instance there; binary: a short body is Assimp's
// to report (it does).
void check_ply_body(const std::string& path, const std::string& data, std::size_t at, const std::string& format,
                    int header_lines, const std::vector<PlyElement>& elements) {
    const std::size_t n = data.size();
    auto refuse = [&](const std::string& where, const PlyProperty& p, const std::string& count,
                      const std::string& why) {
        throw_input_error(path, "", where + ": the list '" + p.name + "' declares " + count + " items, " + why);
    };
    if (format == "ascii") {
        // Text only, lines ending in LF or CR LF: Assimp also ends a line at CR, NUL and form feed,
        // and skips to the next LF after one that starts with them, so that a count can hide behind
        // a NUL (fuzz/regressions/mesh/assimp-ply-nul-line) where a line-by-line check cannot see it.
        for (std::size_t i = at, line = header_lines + 1; i < n; ++i) {
            const unsigned char ch = static_cast<unsigned char>(data[i]);
            if (ch == '\n') ++line;
            const bool text = ch == '\t' || ch == '\n' || (ch == '\r' && i + 1 < n && data[i + 1] == '\n') ||
                              (ch >= 0x20 && ch <= 0x7e);
            if (!text) {
                char hex[8];
                std::snprintf(hex, sizeof hex, "0x%02x", ch);
                throw_input_error(path, "",
                                  "PLY line " + std::to_string(line) + ": byte " + hex +
                                      " in an ASCII body (expected text: printable characters, tabs, "
                                      "line breaks)");
            }
        }
        int number = header_lines;
        for (const PlyElement& e : elements) {
            const bool lists = std::any_of(e.properties.begin(), e.properties.end(),
                                           [](const auto& p) { return !p.count_type.empty(); });
            for (std::uint64_t i = 0; i < e.count; ++i) {
                for (; at < n && (data[at] == '\n' || data[at] == '\r'); ++at)  // Assimp skips empty lines
                    if (data[at] == '\n') ++number;
                // Past the last line Assimp parses the last one again for every instance left (a
                // count on it sized each list: fuzz/regressions/mesh/assimp-ply-short-body).
                if (at >= n)
                    throw_input_error(path, "",
                                      "the ASCII body ends at line " + std::to_string(number) + " in instance " +
                                          std::to_string(i) + " of the " + std::to_string(e.count) + " of element '" +
                                          e.name + "' (one instance a line)");
                std::size_t end = data.find('\n', at);
                if (end == std::string::npos) end = n;
                ++number;
                if (lists) {
                    std::vector<std::string> w;
                    std::istringstream words(data.substr(at, end - at));
                    for (std::string x; words >> x;) w.push_back(x);
                    std::size_t k = 0;
                    for (const PlyProperty& p : e.properties) {
                        if (k >= w.size()) break;
                        if (p.count_type.empty()) {
                            ++k;
                            continue;
                        }
                        const std::string& c = w[k];
                        const std::string where = "PLY line " + std::to_string(number);
                        if (c.find_first_not_of("0123456789") != std::string::npos)
                            throw_input_error(path, "",
                                              where + ": the count '" + c.substr(0, 30) + "' of the list '" + p.name +
                                                  "' is not a whole number");
                        const std::uint64_t count = c.size() > 19 ? ~std::uint64_t(0) : std::stoull(c);
                        if (count > ply_count_max(p.count_type))
                            refuse(where, p, c, "more than its count type " + p.count_type + " holds");
                        if (count > n - at)
                            refuse(where, p, c, "but the file has only " + std::to_string(n) + " bytes");
                        k += 1 + count;
                    }
                }
                at = end + 1;
            }
        }
        return;
    }
    const bool big = format == "binary_big_endian";
    for (const PlyElement& e : elements) {
        if (at > n) return;
        std::uint64_t stride = 0;
        bool lists = false;
        for (const PlyProperty& p : e.properties) {
            stride += ply_type_size(p.type);
            lists = lists || !p.count_type.empty();
        }
        if (!lists) {
            if (e.count > (n - at) / std::max<std::uint64_t>(stride, 1)) return;  // short: Assimp's to report
            at += e.count * stride;
            continue;
        }
        for (std::uint64_t i = 0; i < e.count; ++i)
            for (const PlyProperty& p : e.properties) {
                if (p.count_type.empty()) {
                    at += ply_type_size(p.type);
                    continue;
                }
                if (at > n) return;
                const std::uint64_t size = ply_type_size(p.count_type), item = ply_type_size(p.type);
                if (at + size > n) return;
                std::uint64_t raw = 0;
                for (std::uint64_t b = 0; b < size; ++b)
                    raw |= std::uint64_t(static_cast<unsigned char>(data[at + (big ? b : size - 1 - b)]))
                           << (8 * (size - 1 - b));
                at += size;
                const std::string where = "PLY element '" + e.name + "' " + std::to_string(i);
                if (p.count_type[0] != 'u' && (raw >> (8 * size - 1)))
                    throw_input_error(path, "", where + ": the list '" + p.name + "' has a negative count");
                if (raw > (n - at) / item)
                    refuse(where, p, std::to_string(raw), "but only " + std::to_string(n - at) + " bytes follow");
                at += raw * item;
            }
    }
}

// What the PLY and OFF checks share: a count the file cannot hold (every element takes at least
// one byte) is refused.
struct DeclaredCounts {
    const std::string& path;
    std::uintmax_t bytes;
    bool too_many(const std::string& token) const {
        if (token.empty() || token.find_first_not_of("0123456789") != std::string::npos) return false;
        return token.size() > 19 || std::stoull(token) > bytes;
    }
    [[noreturn]] void refuse(const std::string& what, const std::string& count) const {
        throw_input_error(
            path, "",
            "the header declares " + count + " " + what + " but the file has only " + std::to_string(bytes) + " bytes");
    }
};

// The whole PLY header, strictly, then the body's list counts (check_ply_body): Assimp 5.2's PLY
// reader loops forever on some malformed header lines (found by fuzz_mesh,
// fuzz/regressions/mesh/assimp-ply-header-loop), and it takes the magic word in any case ("pLy":
// fuzz/regressions/mesh/assimp-ply-magic-case).
void check_ply(const std::string& head, const DeclaredCounts& counts) {
    const std::string& path = counts.path;
    std::istringstream lines(head);
    std::string line;
    static const std::vector<std::string> kTypes = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                                                    "float", "double", "int8",    "uint8",  "int16", "uint16",
                                                    "int32", "uint32", "float32", "float64"};
    auto is_type = [&](const std::string& t) { return std::find(kTypes.begin(), kTypes.end(), t) != kTypes.end(); };
    int number = 0;
    bool ended = false;
    std::size_t body = 0;  // the body's offset: after end_header's line
    std::string format;
    std::vector<PlyElement> elements;
    while (std::getline(lines, line)) {
        ++number;
        body += line.size() + 1;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream words(line);
        std::vector<std::string> w;
        for (std::string x; words >> x;) w.push_back(x);
        auto bad = [&] {
            std::string shown = line.substr(0, 60);  // control characters shown as '?': one line
            for (char& ch : shown)
                if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) > 0x7e) ch = '?';
            throw_input_error(
                path, "", "PLY header line " + std::to_string(number) + " is not a PLY header line: '" + shown + "'");
        };
        // Words of printable ASCII between spaces or tabs: Assimp ends a header line at a line
        // break only ("end_header\v": fuzz/regressions/mesh/assimp-ply-header-vtab).
        if (std::any_of(line.begin(), line.end(),
                        [](unsigned char ch) { return ch != '\t' && (ch < 0x20 || ch > 0x7e); }))
            bad();
        if (number == 1) {
            if (line != "ply")
                throw_input_error(path, "",
                                  "not a PLY file: its first line is '" + line.substr(0, 60) + "', expected 'ply'");
            continue;
        }
        if (w.empty()) bad();
        if (w[0] == "end_header") {
            if (w.size() != 1) bad();
            ended = true;
            break;
        }
        if (w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "format") {
            if (w.size() != 3 || (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
                bad();
            format = w[1];
        } else if (w[0] == "element") {
            // A name that starts with a digit is read as the count by Assimp (an unknown element's
            // name is not skipped: fuzz/regressions/mesh/assimp-ply-digit-name).
            if (w.size() != 3 || w[2].find_first_not_of("0123456789") != std::string::npos ||
                !(std::isalpha(static_cast<unsigned char>(w[1][0])) || w[1][0] == '_'))
                bad();
            if (counts.too_many(w[2])) counts.refuse(w[1] + " elements", w[2]);
            elements.push_back({w[1], std::stoull(w[2]), {}});
        } else if (w[0] == "property") {
            // A list's count of an integer type (Assimp converts a float count to any length).
            const bool list = w.size() == 5 && w[1] == "list" && is_type(w[2]) && is_type(w[3]) &&
                              w[2].find("float") == std::string::npos && w[2] != "double";
            if (!list && !(w.size() == 3 && is_type(w[1]))) bad();
            if (elements.empty()) bad();  // a property before any element
            elements.back().properties.push_back(list ? PlyProperty{w[4], w[3], w[2]} : PlyProperty{w[2], w[1], ""});
        } else {
            bad();
        }
    }
    if (!ended) throw_input_error(path, "", "PLY header without end_header in its first 64 KiB");
    if (format.empty()) throw_input_error(path, "", "PLY header without a format line");
    std::ifstream whole(path, std::ios::binary);
    const std::string data((std::istreambuf_iterator<char>(whole)), std::istreambuf_iterator<char>());
    check_ply_body(path, data, std::min(body, data.size()), format, number, elements);
}

// OFF, read as Assimp 5.2's OFF reader reads it (code/AssetLib/OFF/OFFLoader.cpp): blanks and
// '#' comments skipped (a comment ends at '\n', '\r' or NUL: assimp-off-comment-cr), an optional
// keyword of the letters ST, C, N, 4, n in that order and then OFF, glued to what follows it or
// not (nOFF: a dimension first), then the vertex and face counts as strtoul10 reads them, the
// digits at the cursor whatever follows them. Reading whole words instead let "OFF4 4444...4$4"
// through (fuzz/regressions/mesh/assimp-off-glued-count).
void check_off(const std::string& head, bool off_extension, const DeclaredCounts& counts) {
    std::size_t at = 0;
    auto skip = [&] {
        for (;;) {
            while (at < head.size() && (head[at] == ' ' || head[at] == '\t' || head[at] == '\n' || head[at] == '\r'))
                ++at;
            if (at >= head.size() || head[at] != '#') return;
            while (at < head.size() && head[at] != '\n' && head[at] != '\r' && head[at] != '\0') ++at;
        }
    };
    auto digits = [&] {
        const std::size_t from = at;
        while (at < head.size() && head[at] >= '0' && head[at] <= '9') ++at;
        return head.substr(from, at - from);
    };
    skip();
    if (head.compare(at, 2, "ST") == 0) at += 2;
    if (head.compare(at, 1, "C") == 0) ++at;
    if (head.compare(at, 1, "N") == 0) ++at;
    if (head.compare(at, 1, "4") == 0) ++at;
    const bool dimension = head.compare(at, 1, "n") == 0;
    if (dimension) ++at;
    if (head.compare(at, 3, "OFF") == 0) {
        at += 3;
    } else if (!off_extension || (skip(), at >= head.size() || head[at] < '0' || head[at] > '9')) {
        return;  // not OFF, or no keyword and no count: Assimp refuses it
    }
    // Without the keyword the letters before it are consumed all the same ("4    1\n999...":
    // the counts are 1 and 999..., fuzz/regressions/mesh/assimp-off-no-keyword).
    skip();
    if (dimension) {
        digits();
        skip();
    }
    const std::string vertices = digits();
    skip();
    const std::string faces = digits();
    if (counts.too_many(vertices)) counts.refuse("vertices", vertices);
    if (counts.too_many(faces)) counts.refuse("faces", faces);
}

// Assimp allocates the element counts a PLY or OFF header declares before it reads a single
// element (Assimp 5.2: an OFF header of 10^37 vertices is one allocation of that size, which ends
// the process; found by fuzz_mesh, fuzz/regressions/mesh/assimp-off-count-oom), and its PLY reader
// hangs on some malformed headers: both are refused before Assimp sees the file (the PLY checks
// strictly, the OFF counts as Assimp reads them). Other formats size their arrays by what they read.
void check_declared_counts(const std::string& path) {
    std::error_code ec;
    const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
    if (ec) return;  // Assimp reports what it cannot read
    std::ifstream in(path, std::ios::binary);
    std::string head(65536, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    const DeclaredCounts counts{path, bytes};
    const std::string ext = lower_extension(path);
    std::string magic = head.substr(0, 3);
    std::transform(magic.begin(), magic.end(), magic.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".ply" || magic == "ply")
        check_ply(head, counts);
    else
        check_off(head, ext == ".off", counts);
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
