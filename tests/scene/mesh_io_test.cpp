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
    // Counts as Assimp reads them: the digits at the cursor, glued to the keyword or to junk
    // (fuzz/regressions/mesh/assimp-off-glued-count), and a headerless .off file's first numbers.
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "glued.off", "OFF4 4444444444444$44;0\n" + tetra), {}); });
    EXPECT_NE(msg.find("declares 4444444444444 faces"), std::string::npos) << msg;
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "bare.off", "# no keyword\n987654321 4 0\n" + tetra), {}); });
    EXPECT_NE(msg.find("declares 987654321 vertices"), std::string::npos) << msg;
    msg = testing::message_of<InputError>(  // a comment ends at a carriage return (assimp-off-comment-cr)
        [&] { load_mesh(testing::write_file(dir / "cr.off", "OFF\n4\r# note\r400024413452 0\n" + tetra), {}); });
    EXPECT_NE(msg.find("declares 400024413452 faces"), std::string::npos) << msg;
    msg = testing::message_of<InputError>(  // no keyword, its letters consumed (assimp-off-no-keyword)
        [&] { load_mesh(testing::write_file(dir / "prefix.off", "\n4    1\n99999999999999999999\n" + tetra), {}); });
    EXPECT_NE(msg.find("declares 99999999999999999999 faces"), std::string::npos) << msg;
    const TriangleMesh commented =
        load_mesh(testing::write_file(dir / "commented.off", "# a comment\nOFF 4 4 0\n" + tetra), {});
    EXPECT_EQ(commented.triangle_count(), 4u);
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
    // The magic word exactly (Assimp reads "pLy" as PLY too: fuzz/regressions/mesh/assimp-ply-magic-case).
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "case.ply", "pLy\nformat ascii 1.0\nelement vertex 1\nend_header\n0\n"),
                  {});
    });
    EXPECT_NE(msg.find("case.ply: not a PLY file: its first line is 'pLy', expected 'ply'"), std::string::npos) << msg;
    // A body's list counts are checked before Assimp sizes its lists by them (assimp-ply-list-count).
    const std::string header =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
    const std::string verts = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
    const TriangleMesh ascii = load_mesh(
        testing::write_file(dir / "ascii.ply", header + verts + "3 0 2 1\n3 0 1 3\n\n3 0 3 2\n3 1 2 3\n"), {});
    EXPECT_EQ(ascii.triangle_count(), 4u);
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "list.ply", header + verts + "3 0 2 1\n66666666666666666662 1\n"), {});
    });
    EXPECT_NE(
        msg.find("list.ply: PLY line 15: the list 'vertex_indices' declares 66666666666666666662 items, more than "
                 "its count type uchar holds"),
        std::string::npos)
        << msg;
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "long.ply", header + verts + "200 0 2 1\n"), {}); });
    EXPECT_NE(msg.find("PLY line 14: the list 'vertex_indices' declares 200 items, but the file has only"),
              std::string::npos)
        << msg;
    msg = testing::message_of<InputError>(
        [&] { load_mesh(testing::write_file(dir / "sign.ply", header + verts + "-1 0 2 1\n"), {}); });
    EXPECT_NE(msg.find("PLY line 14: the count '-1' of the list 'vertex_indices' is not a whole number"),
              std::string::npos)
        << msg;
    // An ASCII body is text (Assimp ends lines at NUL too: assimp-ply-nul-line), and an element's
    // name does not start with a digit (Assimp reads it as the count: assimp-ply-digit-name).
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "nul.ply",
                                      header + verts + "3 0 2 1\n3 0 " + std::string(1, '\0') + "5555555555555 1\n"),
                  {});
    });
    EXPECT_NE(msg.find("nul.ply: PLY line 15: byte 0x00 in an ASCII body"), std::string::npos) << msg;
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "digit.ply", "ply\nformat ascii 1.0\nelement 2222vertex 4\nend_header\n"),
                  {});
    });
    EXPECT_NE(msg.find("digit.ply: PLY header line 3 is not a PLY header line: 'element 2222vertex 4'"),
              std::string::npos)
        << msg;
    msg = testing::message_of<InputError>(  // (Assimp reparses the last line: assimp-ply-short-body)
        [&] { load_mesh(testing::write_file(dir / "short.ply", header + verts + "3 0 2 1\n3 0 1 3\n"), {}); });
    EXPECT_NE(msg.find("short.ply: the ASCII body ends at line 15 in instance 2 of the 4 of element 'face'"),
              std::string::npos)
        << msg;
    // Binary: a face's int count of 2^30, and a negative one.
    auto binary = [&](const std::string& name, std::int32_t count) {
        std::string b =
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n";
        const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        const std::int32_t face[4] = {count, 0, 1, 2};
        b.append(reinterpret_cast<const char*>(xyz), sizeof xyz)
            .append(reinterpret_cast<const char*>(face), sizeof face);
        return testing::write_file(dir / name, b);
    };
    EXPECT_EQ(load_mesh(binary("binary.ply", 3), {}).triangle_count(), 1u);
    msg = testing::message_of<InputError>([&] { load_mesh(binary("huge-list.ply", 1 << 30), {}); });
    EXPECT_NE(msg.find("PLY element 'face' 0: the list 'vertex_indices' declares 1073741824 items, but only 12 bytes "
                       "follow"),
              std::string::npos)
        << msg;
    msg = testing::message_of<InputError>([&] { load_mesh(binary("negative.ply", -5), {}); });
    EXPECT_NE(msg.find("the list 'vertex_indices' has a negative count"), std::string::npos) << msg;
    // A header line ends at a line break only (Assimp loops on "end_header\v": assimp-ply-header-vtab).
    msg = testing::message_of<InputError>([&] {
        load_mesh(testing::write_file(dir / "vtab.ply", "ply\nformat ascii 1.0\nelement vertex 1\nend_header\v0\n"),
                  {});
    });
    EXPECT_NE(msg.find("vtab.ply: PLY header line 4 is not a PLY header line: 'end_header?0'"), std::string::npos)
        << msg;
}

}  // namespace matfit
