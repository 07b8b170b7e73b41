// Mesh loading, welding and validation: every bad input gives the documented error.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/mesh.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

void write_text(const std::filesystem::path& f, const std::string& s) {
  std::ofstream out(f, std::ios::binary);
  out << s;
}

std::string cube_obj() {
  std::string s;
  const Mesh m = test::box_mesh({0, 0, 0}, {1, 1, 1});
  for (const auto& v : m.vertices)
    s += "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) +
         "\n";
  for (const auto& t : m.triangles)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
         std::to_string(t[2] + 1) + "\n";
  return s;
}

using test::expect_error;

TEST(MeshIo, LoadsObjCubeWatertight) {
  const auto dir = test::scratch_dir("mesh_obj");
  write_text(dir / "cube.obj", cube_obj());
  MeshReport r;
  const Mesh m = load_mesh(dir / "cube.obj", r);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(m.vertices.size(), 8u);
  EXPECT_TRUE(r.watertight());
  EXPECT_EQ(r.misoriented_edges, 0u);
  EXPECT_NEAR(m.volume(), 1.0, 1e-12);
  EXPECT_NEAR(m.area(), 6.0, 1e-12);
  EXPECT_TRUE(m.centroid().isApprox(Eigen::Vector3d(0.5, 0.5, 0.5), 1e-12));
}

TEST(MeshIo, LoadsStlPlyOffAndWelds) {
  const auto dir = test::scratch_dir("mesh_formats");
  const Mesh cube = test::box_mesh({0, 0, 0}, {2, 1, 1});
  // ASCII STL repeats vertices per facet: welding must close it.
  std::string stl = "solid c\n";
  for (const auto& t : cube.triangles) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int c = 0; c < 3; ++c) {
      const auto& v = cube.vertices[t[c]];
      stl += "vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
             std::to_string(v.z()) + "\n";
    }
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid c\n";
  write_text(dir / "c.stl", stl);
  std::string off = "OFF\n8 12 0\n";
  for (const auto& v : cube.vertices)
    off += std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
  for (const auto& t : cube.triangles)
    off += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
           "\n";
  write_text(dir / "c.off", off);
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 12\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  for (const auto& v : cube.vertices)
    ply += std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
  for (const auto& t : cube.triangles)
    ply += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
           "\n";
  write_text(dir / "c.ply", ply);
  for (const char* f : {"c.stl", "c.off", "c.ply"}) {
    MeshReport r;
    const Mesh m = load_mesh(dir / f, r);
    EXPECT_EQ(m.vertices.size(), 8u) << f;
    EXPECT_EQ(m.triangles.size(), 12u) << f;
    EXPECT_TRUE(r.watertight()) << f;
    EXPECT_NEAR(std::abs(m.volume()), 2.0, 1e-5) << f;
  }
}

TEST(MeshIo, BadFilesGiveClearErrors) {
  const auto dir = test::scratch_dir("mesh_bad");
  MeshReport r;
  expect_error([&] { load_mesh(dir / "missing.obj", r); }, {"not found", "missing.obj"});
  write_text(dir / "empty.obj", "");
  expect_error([&] { load_mesh(dir / "empty.obj", r); }, {"empty", "empty.obj"});
  write_text(dir / "garbage.stl", "this is not a mesh at all\n\x01\x02\x03");
  expect_error([&] { load_mesh(dir / "garbage.stl", r); }, {"garbage.stl"});
  write_text(dir / "nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n");
  expect_error([&] { load_mesh(dir / "nan.obj", r); }, {"nan.obj", "non-finite"});
  write_text(dir / "far.obj", "v 0 0 0\nv 1 0 0\nv 1e30 1 0\nf 1 2 3\n");
  expect_error([&] { load_mesh(dir / "far.obj", r); }, {"far.obj", "vertex 2", "too far"});
  write_text(dir / "degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n");
  expect_error([&] { load_mesh(dir / "degenerate.obj", r); }, {"degenerate.obj", "degenerate"});
  write_text(dir / "points.obj", "v 0 0 0\nv 1 0 0\n");
  expect_error([&] { load_mesh(dir / "points.obj", r); }, {"points.obj"});
  expect_error([&] { load_mesh(dir, r); }, {"directory"});
}

TEST(MeshIo, CountsOpenAndNonManifoldEdges) {
  Mesh open = test::box_mesh({0, 0, 0}, {1, 1, 1});
  open.triangles.pop_back();  // a hole: 3 open edges
  MeshReport r;
  clean_mesh(open, r);
  EXPECT_EQ(r.open_edges, 3u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_FALSE(r.watertight());
  EXPECT_NE(r.summary().find("NOT watertight"), std::string::npos);

  // Two cubes sharing one edge: that edge is used by 4 triangles.
  Mesh a = test::box_mesh({0, 0, 0}, {1, 1, 1});
  const Mesh b = test::box_mesh({1, 1, 0}, {2, 2, 1});
  const int base = static_cast<int>(a.vertices.size());
  for (const auto& v : b.vertices) a.vertices.push_back(v);
  for (const auto& t : b.triangles) a.triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
  MeshReport r2;
  const Mesh welded = clean_mesh(a, r2);
  EXPECT_EQ(r2.welded_vertices, 2u);
  EXPECT_EQ(r2.nonmanifold_edges, 1u);
  EXPECT_EQ(r2.open_edges, 0u);
  EXPECT_EQ(welded.vertices.size(), 14u);

  Mesh flipped = test::box_mesh({0, 0, 0}, {1, 1, 1});
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  MeshReport r3;
  clean_mesh(flipped, r3);
  EXPECT_EQ(r3.misoriented_edges, 3u);
}

TEST(MeshIo, RemovesDuplicateAndDegenerateTriangles) {
  Mesh m = test::box_mesh({0, 0, 0}, {1, 1, 1});
  m.triangles.push_back(m.triangles[0]);
  m.triangles.emplace_back(0, 0, 1);
  MeshReport r;
  const Mesh c = clean_mesh(m, r);
  EXPECT_EQ(c.triangles.size(), 12u);
  EXPECT_EQ(r.duplicate_triangles, 1u);
  EXPECT_EQ(r.degenerate_triangles, 1u);
  EXPECT_TRUE(r.watertight());
}

TEST(MeshIo, WriteObjRoundTripsAtomically) {
  const auto dir = test::scratch_dir("mesh_write");
  const Mesh cube = test::torus_mesh(1.0, 0.25);
  write_obj(cube, dir / "t.obj");
  EXPECT_FALSE(std::filesystem::exists(dir / "t.obj.tmp"));
  MeshReport r;
  const Mesh back = load_mesh(dir / "t.obj", r);
  EXPECT_EQ(back.triangles.size(), cube.triangles.size());
  EXPECT_TRUE(r.watertight());
  EXPECT_NEAR(back.volume(), cube.volume(), 1e-5);  // assimp reads single precision
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos);
}

// Found by fuzz_mesh_ply (tests/fuzz/mesh_ply/truncated_binary.ply): assimp's post-processing read
// past the vertices of a binary PLY whose face indexes vertex 100000000 and crashed; assimp's
// validation step now refuses it before.
TEST(MeshIo, BinaryPlyFaceIndexBeyondVerticesIsAnInputError) {
  const auto dir = test::scratch_dir("mesh_ply_bad_index");
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const float vertices[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  ply.append(reinterpret_cast<const char*>(vertices), sizeof vertices);
  const std::int32_t face[3] = {0, 1, 100000000};
  ply += '\3';
  ply.append(reinterpret_cast<const char*>(face), sizeof face);
  write_text(dir / "bad_index.ply", ply);
  MeshReport r;
  expect_error([&] { load_mesh(dir / "bad_index.ply", r); }, {"bad_index.ply", "out of range"});
}

// Found by fuzz_mesh_stl (tests/fuzz/regressions/mesh_stl/): a NUL byte after "vertex" makes
// assimp's ASCII STL importer throw; that is an InputError naming the file (the 2.4 KB assimp
// leaks then is its own, scripts/lsan.supp).
TEST(MeshIo, StlWithNulInVertexLineIsAnInputError) {
  const auto dir = test::scratch_dir("mesh_stl_nul");
  std::string stl = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex";
  stl += std::string("\2\0", 2);
  stl += " 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid x\n";
  write_text(dir / "nul.stl", stl);
  MeshReport r;
  expect_error([&] { load_mesh(dir / "nul.stl", r); }, {"nul.stl"});
}

// Found by fuzz_mesh_off and fuzz_mesh_ply (tests/fuzz/regressions/): assimp allocates what a
// header declares (1e9 faces: 16 GB before reading one) and loops forever on a PLY header
// without "end_header"; both are refused before assimp runs.
// Found by fuzz_mesh_dae: assimp's COLLADA importer read a null array for a <float_array> without
// a numeric count, and allocated gigabytes or looped on a non-integer in a <p> list.
TEST(MeshIo, MalformedColladaListsAreInputErrors) {
  const auto dir = test::scratch_dir("mesh_bad_collada");
  const auto seeds = std::filesystem::path(CMG_SOURCE_DIR) / "tests" / "fuzz" / "mesh_dae";
  const std::string cube = read_file(seeds / "cube.dae");
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string s = cube;
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    write_text(dir / name, s);
    return dir / name;
  };
  MeshReport r;
  EXPECT_NO_THROW(load_mesh(variant("good.dae", "<p>", "<p>"), r));
  expect_error([&] { load_mesh(variant("no_count.dae", "count=\"24\"", "size=\"24\""), r); },
               {"no_count.dae", "<float_array> has no count"});
  expect_error([&] { load_mesh(variant("count_text.dae", "count=\"24\"", "count=\"2x\""), r); },
               {"count_text.dae", "count \"2x\" is not a whole number"});
  expect_error(
      [&] { load_mesh(variant("count_big.dae", "count=\"24\"", "count=\"99999999\""), r); },
      {"count_big.dae", "up to the file's size"});
  expect_error([&] { load_mesh(variant("float_text.dae", "0 0 0 1", "0 0 0,1"), r); },
               {"float_text.dae", "<float_array> holds \"0,1\", not a number"});
  expect_error(
      [&] {
        load_mesh(variant("index_text.dae", "<p>0 2 1",
                          "<p>0 2 \xff"
                          "1"),
                  r);
      },
      {"index_text.dae", "<p> holds", "not an integer"});
  expect_error([&] { load_mesh(variant("index_negative.dae", "<p>0 2 1", "<p>0 -2 1"), r); },
               {"index_negative.dae", "<p> holds \"-2\""});
}

TEST(MeshIo, ImpossibleOffAndPlyHeadersAreInputErrors) {
  const auto dir = test::scratch_dir("mesh_bad_headers");
  write_text(dir / "many_faces.off", "OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(dir / "many_vertices.off", "COFF 2147483647 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  // The count glued to the keyword, which assimp reads too (found by fuzz_mesh_off).
  write_text(dir / "glued_count.off", "OFF2147483647\n8 12 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(dir / "no_end_header.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
             "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(dir / "many_faces.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 4000000000\n"
             "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  MeshReport r;
  expect_error([&] { load_mesh(dir / "many_faces.off", r); },
               {"many_faces.off", "1000000000 faces", "bytes"});
  expect_error([&] { load_mesh(dir / "many_vertices.off", r); },
               {"many_vertices.off", "2147483647 vertices"});
  expect_error([&] { load_mesh(dir / "glued_count.off", r); },
               {"glued_count.off", "2147483647 vertices"});
  expect_error([&] { load_mesh(dir / "no_end_header.ply", r); },
               {"no_end_header.ply", "end_header"});
  expect_error([&] { load_mesh(dir / "many_faces.ply", r); },
               {"many_faces.ply", "4000000000 face"});
  // The counts of a real file pass the check (the cube seeds load).
  const auto seeds = std::filesystem::path(CMG_SOURCE_DIR) / "tests" / "fuzz";
  EXPECT_EQ(load_mesh(seeds / "mesh_off" / "cube.off", r).triangles.size(), 12u);
  EXPECT_EQ(load_mesh(seeds / "mesh_ply" / "cube_binary.ply", r).triangles.size(), 12u);
}

}  // namespace
}  // namespace cmg
