#include <gtest/gtest.h>

#include "matfit/core/error.h"
#include "matfit/scene/mesh_io.h"
#include "test_util.h"

namespace matfit {

static const char* kTetrahedron =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

TEST(MeshIo, LoadsObjComputesNormalsAndCountsNoBoundaryOnAClosedMesh) {
    const auto dir = testing::temp_dir();
    const TriangleMesh m = load_mesh(testing::write_file(dir / "t.obj", kTetrahedron), {});
    EXPECT_EQ(m.triangle_count(), 4u);
    EXPECT_EQ(m.positions.size(), 4u);
    EXPECT_EQ(m.boundary_edges, 0u);
    for (const auto& n : m.normals) EXPECT_NEAR(length(n), 1, 1e-12);
    // The vertex at the origin is shared by three faces with outward normals -x, -y, -z
    // of equal area: its smooth normal is -(1,1,1)/sqrt(3).
    for (std::size_t i = 0; i < m.positions.size(); ++i)
        if (length(m.positions[i]) == 0) {
            EXPECT_NEAR(m.normals[i].x, -1 / std::sqrt(3.0), 1e-9);
        }
}

TEST(MeshIo, MeshesBeyondTheTriangleLimitAreRefusedWithTheFigure) {
    const auto dir = testing::temp_dir();
    const std::string file = testing::write_file(dir / "t.obj", kTetrahedron);
    EXPECT_NO_THROW(load_mesh(file, {}, 4));
    const std::string msg = testing::message_of<InputError>([&] { load_mesh(file, {}, 3); });
    EXPECT_NE(
        msg.find("t.obj: 4 triangles would need about 0 MiB, more than the limit of 3 triangles; decimate the mesh"),
        std::string::npos)
        << msg;
}

// Polygons become triangle fans (matfit's own: Assimp's triangulation aborts on some malformed
// files, fuzz/regressions/mesh/assimp-triangulate-abort).
TEST(MeshIo, PolygonsBecomeTriangleFans) {
    const auto dir = testing::temp_dir();
    const TriangleMesh m = load_mesh(
        testing::write_file(dir / "q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 1.5 0\nv 0 1 0\nf 1 2 3 4 5\n"), {});
    ASSERT_EQ(m.triangle_count(), 3u);
    double area = 0;
    for (std::size_t t = 0; t < 3; ++t) {
        const Vec3 &a = m.positions[m.indices[3 * t]], &b = m.positions[m.indices[3 * t + 1]],
                   &c = m.positions[m.indices[3 * t + 2]];
        area += 0.5 * length(cross(b - a, c - a));
    }
    EXPECT_NEAR(area, 1.25, 1e-12);  // the unit square and the triangle on top
}

TEST(MeshIo, OpenMeshReportsBoundaryEdges) {
    const auto dir = testing::temp_dir();
    const TriangleMesh m = load_mesh(testing::write_file(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), {});
    EXPECT_EQ(m.boundary_edges, 3u);
}

TEST(MeshIo, TransformScalesRotatesThenTranslates) {
    const auto dir = testing::temp_dir();
    MeshTransform xf;
    xf.scale = 2;
    xf.rotate_deg = {0, 0, 90};  // x -> y
    xf.translate = {10, 0, 0};
    const TriangleMesh m = load_mesh(testing::write_file(dir / "t.obj", kTetrahedron), xf);
    bool found = false;
    for (const auto& p : m.positions)
        if (std::abs(p.x - 10) < 1e-9 && std::abs(p.y - 2) < 1e-9 && std::abs(p.z) < 1e-9) found = true;
    EXPECT_TRUE(found) << "vertex (1,0,0) should land at (10, 2, 0)";
}

TEST(MeshIo, PlyAndStlLoad) {
    const auto dir = testing::temp_dir();
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    EXPECT_EQ(load_mesh(testing::write_file(dir / "t.ply", ply), {}).triangle_count(), 1u);
    const std::string stl =
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 "
        "0\nendloop\nendfacet\nendsolid t\n";
    EXPECT_EQ(load_mesh(testing::write_file(dir / "t.stl", stl), {}).triangle_count(), 1u);
}

TEST(MeshIo, BadMeshesAreInputErrors) {
    const auto dir = testing::temp_dir();
    auto msg = testing::message_of<InputError>([&] { load_mesh((dir / "none.obj").string(), {}); });
    EXPECT_NE(msg.find("not found"), std::string::npos);
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"), {}); });
    EXPECT_NE(msg.find("degenerate.obj"), std::string::npos);
    msg = testing::message_of<InputError>([&] { load_mesh(testing::write_file(dir / "junk.ply", "garbage"), {}); });
    EXPECT_NE(msg.find("junk.ply"), std::string::npos);
}

// Headers that declare more elements than the file could hold are refused before Assimp
// allocates them (fuzz/regressions/mesh/assimp-off-count-oom); honest OFF and PLY files load.
TEST(MeshIo, HeadersDeclaringMoreElementsThanTheFileHoldsAreRefused) {
    const auto dir = testing::temp_dir();
    const std::string tetra = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    const TriangleMesh ok = load_mesh(testing::write_file(dir / "ok.off", "OFF\n4 4 0\n" + tetra), {});
    EXPECT_EQ(ok.triangle_count(), 4u);
    std::string msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "huge.off", "OFF\n99999999999999999999999999994 4 0\n" + tetra), {});
    });
    EXPECT_NE(msg.find("huge.off: the header declares 99999999999999999999999999994 vertices but the file has only"),
              std::string::npos)
        << msg;
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "faces.off", "OFF 4 123456789 0\n" + tetra), {}); });
    EXPECT_NE(msg.find("declares 123456789 faces"), std::string::npos) << msg;
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "huge.ply",
                                      "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\n"
                                      "property float y\nproperty float z\nend_header\n0 0 0\n"),
                  {});
    });
    EXPECT_NE(msg.find("declares 4000000000 vertex elements"), std::string::npos) << msg;
    // PLY headers are read strictly (Assimp loops on some malformed ones).
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "typo.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperlfyt oat x\n"
                                                        "end_header\n0\n"),
                  {});
    });
    EXPECT_NE(msg.find("typo.ply: PLY header line 4 is not a PLY header line: 'properlfyt oat x'"), std::string::npos)
        << msg;
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "open.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"), {}); });
    EXPECT_NE(msg.find("without end_header"), std::string::npos) << msg;
}

}  // namespace matfit
