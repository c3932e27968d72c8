// Mesh loading through Assimp (OBJ, PLY, STL and the other formats Assimp reads).
#pragma once

#include <string>

#include "matfit/scene/scene.h"

namespace matfit {

struct MeshTransform {
    double scale = 1.0;
    Vec3 rotate_deg;  // applied about x, then y, then z
    Vec3 translate;
};

// Loads every triangle of the file, applies `xf` (scale, rotate, translate: p' = T R S p),
// keeps the file's vertex normals or computes area-weighted smooth normals, drops degenerate
// triangles, and counts boundary edges. Throws InputError naming the file.
// Meshes of more than `max_triangles` (about 150 bytes each in matfit and Embree) are refused
// with the figure.
inline constexpr std::size_t kMaxTriangles = 20'000'000;
TriangleMesh load_mesh(const std::string& path, const MeshTransform& xf, std::size_t max_triangles = kMaxTriangles);

// Area-weighted vertex normals of an indexed mesh (zero-area triangles contribute nothing).
std::vector<Vec3> smooth_vertex_normals(const std::vector<Vec3>& positions, const std::vector<std::uint32_t>& indices);

// Number of edges used by exactly one triangle.
std::size_t count_boundary_edges(const std::vector<std::uint32_t>& indices);

}  // namespace matfit
