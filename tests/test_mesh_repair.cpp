// Mesh repair (models/mesh_repair.h) and the winding-number sign: double-sided surfaces, shells
// that overlap, small gaps, open sheets, clean meshes, and OMPL.app's alpha puzzle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "models/error.h"
#include "models/mesh_repair.h"
#include "models/problem.h"
#include "models/winding_number.h"
#include "planner/geometry/problem_setup.h"
#include "planner/geometry/sdf_grid.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

Mesh repaired(const Mesh& input, MeshReport& report) {
  const Mesh welded = clean_mesh(input, report);
  return repair_mesh(welded, report);
}

SdfGrid grid_of(const Mesh& mesh, const MeshReport& report, int resolution = 48) {
  SdfGridConfig config;
  config.resolution = resolution;
  config.padding = 0.2;
  config.threads = 2;
  config.sign = report.sign;
  return SdfGrid::build(mesh, config);
}

float sdf_at(const SdfGrid& grid, double x, double y, double z) {
  return grid.value(Eigen::Vector3f(float(x), float(y), float(z)));
}

TEST(WindingNumber, HierarchyMatchesBruteForce) {
  // Open (a sphere with holes) and closed meshes; points near, on both sides and far.
  Mesh holey = test::sphere_mesh({0.1, 0, 0}, 1.0, 32, 16);
  for (int k = 0; k < 12; ++k) holey.triangles.erase(holey.triangles.begin() + 37 * k);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  const WindingNumberTree holey_tree(holey);
  double worst = 0.0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    worst = std::max(worst, std::abs(holey_tree(p) - winding_number(holey, p)));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(holey_tree.boundary_length(), 0.0);
  const Mesh torus = test::torus_mesh(1.0, 0.3);
  const WindingNumberTree tree(torus);
  EXPECT_NEAR(tree({1.0, 0.0, 0.0}), 1.0, 1e-9);
  EXPECT_NEAR(tree({0.0, 0.0, 0.0}), 0.0, 1e-9);
  EXPECT_NEAR(tree({5.0, 2.0, 1.0}), 0.0, 1e-9);
}

// Every triangle stored twice, once per winding, the first of each pair chosen at random: the
// kept triangles disagree in orientation until the repair orients them outward.
TEST(MeshRepair, DoubleSidedBoxGetsTheBoxInside) {
  const Mesh box = test::box_mesh({0, 0, 0}, {2, 1, 3});
  Mesh double_sided;
  double_sided.vertices = box.vertices;
  std::mt19937 rng(3);
  for (const auto& t : box.triangles) {
    const Eigen::Vector3i back(t[0], t[2], t[1]);
    const bool back_first = rng() & 1;
    double_sided.triangles.push_back(back_first ? back : t);
    double_sided.triangles.push_back(back_first ? t : back);
  }
  MeshReport report;
  const Mesh m = repaired(double_sided, report);
  EXPECT_EQ(report.twin_triangles, 12u);
  EXPECT_GT(report.repair.misoriented_edges_before, 0u);
  EXPECT_TRUE(report.repair.changed);
  EXPECT_GT(report.repair.reoriented_triangles, 0u);
  EXPECT_TRUE(report.closed()) << report.summary();
  EXPECT_EQ(report.sign, SignMethod::ray_parity);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_NEAR(m.volume(), 6.0, 1e-12);
  const SdfGrid grid = grid_of(m, report);
  // Within the interpolation bound h sqrt(3) (docs/sdf.md) of the true distances.
  const double bound = std::sqrt(3.0) * grid.spacing();
  EXPECT_NEAR(sdf_at(grid, 1.0, 0.5, 1.5), -0.5, bound);
  EXPECT_NEAR(sdf_at(grid, 2.3, 0.5, 1.5), 0.3, bound);
  EXPECT_NEAR(sdf_at(grid, -0.15, -0.15, -0.15), 0.15 * std::sqrt(3.0), bound);
}

// Two overlapping closed boxes: [0,2]^3 and [1,3]^3, union volume 8 + 8 - 1.
TEST(MeshRepair, OverlappingShellsBecomeTheirUnion) {
  const Mesh two =
      test::merged_mesh(test::box_mesh({0, 0, 0}, {2, 2, 2}), test::box_mesh({1, 1, 1}, {3, 3, 3}));
  MeshReport report;
  const Mesh m = repaired(two, report);
  EXPECT_EQ(report.repair.components, 2u);
  EXPECT_EQ(report.repair.closed_components, 2u);
  EXPECT_EQ(report.repair.merged_shells, 1u);
  EXPECT_TRUE(report.closed()) << report.summary();
  EXPECT_EQ(report.sign, SignMethod::ray_parity);
  EXPECT_NEAR(m.volume(), 15.0, 1e-9);  // internal faces would add the overlap's 1 (16)
  EXPECT_NEAR(m.area(), 2 * 24.0 - 6.0, 1e-9);
  // No face inside the union: just behind every face the winding number is 1, just in front 0.
  const WindingNumberTree winding(m);
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d centre = (a + b + c) / 3.0;
    EXPECT_NEAR(winding(centre - 1e-4 * n), 1.0, 1e-6);
    EXPECT_NEAR(winding(centre + 1e-4 * n), 0.0, 1e-6);
  }
  const SdfGrid grid = grid_of(m, report, 64);
  EXPECT_LT(sdf_at(grid, 1.5, 1.5, 1.5), -0.4);  // overlap
  EXPECT_LT(sdf_at(grid, 0.5, 0.5, 0.5), -0.4);  // first box only
  EXPECT_LT(sdf_at(grid, 2.5, 2.5, 2.5), -0.4);  // second box only
  EXPECT_GT(sdf_at(grid, 2.5, 0.5, 0.5), 0.4);   // in neither (a notch of the union)
}

// One corner of a box duplicated 1e-5 off for the triangles of one face: a gap along two edges.
TEST(MeshRepair, SmallGapIsStitched) {
  Mesh box = test::box_mesh({0, 0, 0}, {1, 1, 1});
  box.vertices.push_back(box.vertices[0] + Eigen::Vector3d(1e-5, -1e-5, 0.5e-5));
  const int copy = static_cast<int>(box.vertices.size()) - 1;
  for (int f = 0; f < 2; ++f)  // face {0, 2, 3, 1}: z = 0
    for (int c = 0; c < 3; ++c)
      if (box.triangles[f][c] == 0) box.triangles[f][c] = copy;
  MeshReport report;
  const Mesh m = repaired(box, report);
  EXPECT_GT(report.repair.open_edges_before, 0u);
  EXPECT_GE(report.repair.snapped_vertices, 1u);
  EXPECT_GE(report.repair.stitched_edges, 2u);
  EXPECT_TRUE(report.closed()) << report.summary();
  EXPECT_EQ(report.sign, SignMethod::ray_parity);
  EXPECT_EQ(m.vertices.size(), 8u);
  EXPECT_NEAR(m.volume(), 1.0, 1e-4);
  EXPECT_NEAR(report.repair.snap_tolerance, kSnapToleranceShare * box.bounds().diagonal().norm(),
              1e-12);
}

// A sphere missing one triangle: the hole is small (perimeter 0.8 of a diagonal of 3.5), so its
// patch is exactly the missing triangle; a sphere missing its top keeps its rim open.
TEST(MeshRepair, SmallHoleIsFilledLargeOneKept) {
  const Mesh sphere = test::sphere_mesh({0, 0, 0}, 1.0);
  Mesh holey = sphere;
  holey.triangles.erase(holey.triangles.begin() + 40);
  MeshReport report;
  const Mesh m = repaired(holey, report);
  EXPECT_EQ(report.repair.open_edges_before, 3u);
  EXPECT_EQ(report.repair.filled_holes, 1u);
  EXPECT_EQ(report.repair.hole_triangles, 1u);
  EXPECT_TRUE(report.closed()) << report.summary();
  EXPECT_EQ(report.sign, SignMethod::ray_parity);
  EXPECT_NEAR(m.volume(), sphere.volume(), 1e-12);

  Mesh topless = sphere;
  std::erase_if(topless.triangles, [&](const Eigen::Vector3i& t) {
    return topless.vertices[t[0]].z() + topless.vertices[t[1]].z() + topless.vertices[t[2]].z() >
           2.55;
  });
  MeshReport open_report;
  repaired(topless, open_report);
  EXPECT_EQ(open_report.repair.filled_holes, 0u);
  EXPECT_EQ(open_report.open_edges, 24u);
  EXPECT_EQ(open_report.sign, SignMethod::winding_number);
  EXPECT_GT(open_report.repair.enclosed_share, 0.5);
}

TEST(MeshRepair, OpenSheetIsRefused) {
  Mesh sheet;
  sheet.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  MeshReport report;
  report.source = "sheet.obj";
  repaired(sheet, report);
  EXPECT_EQ(report.sign, SignMethod::winding_number);
  EXPECT_EQ(report.repair.enclosed_share, 0.0);
  try {
    require_inside(report, "static mesh");
    FAIL() << "an open sheet was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("static mesh sheet.obj has no inside"), std::string::npos) << m;
    EXPECT_NE(m.find("4 open"), std::string::npos) << m;
  }
  // A box missing one face still has an inside (by the winding number).
  Mesh open_box = test::box_mesh({0, 0, 0}, {1, 1, 1});
  open_box.triangles.resize(10);
  MeshReport box_report;
  const Mesh b = repaired(open_box, box_report);
  EXPECT_EQ(box_report.sign, SignMethod::winding_number);
  EXPECT_GT(box_report.repair.enclosed_share, 0.5);
  EXPECT_NO_THROW(require_inside(box_report, "static mesh"));
  const SdfGrid grid = grid_of(b, box_report);
  EXPECT_LT(sdf_at(grid, 0.5, 0.5, 0.4), -0.3);
  EXPECT_GT(sdf_at(grid, 0.5, 0.5, 1.2), 0.1);
}

TEST(MeshRepair, ClosedCleanMeshPassesUnchanged) {
  for (const Mesh& input : {test::sphere_mesh({0.3, 0, 0}, 1.0), test::torus_mesh(1.0, 0.25)}) {
    MeshReport report;
    const Mesh welded = clean_mesh(input, report);
    const Mesh out = repair_mesh(welded, report);
    EXPECT_FALSE(report.repair.changed);
    EXPECT_EQ(report.sign, SignMethod::ray_parity);
    ASSERT_EQ(out.vertices.size(), welded.vertices.size());
    ASSERT_EQ(out.triangles.size(), welded.triangles.size());
    EXPECT_EQ(std::memcmp(out.vertices.data(), welded.vertices.data(),
                          welded.vertices.size() * sizeof(Eigen::Vector3d)),
              0);
    EXPECT_EQ(std::memcmp(out.triangles.data(), welded.triangles.data(),
                          welded.triangles.size() * sizeof(Eigen::Vector3i)),
              0);
  }
}

// A fuzz finding: a block with one vertex moved out so that the shell folds through itself. The
// faces around its extreme vertex project collinear, where PMP::is_outward_oriented asserts (and
// guesses when assertions are off); the signed volume decides instead, so every closed component
// comes out bounding a positive volume, whichever way its triangles were wound. (The former check
// threw CGAL's assertion on this file; CGAL's checks are on in mesh_repair.cpp in every build.)
TEST(MeshRepair, FoldedShellIsOrientedByItsSignedVolume) {
  const auto file = std::filesystem::path(CMG_SOURCE_DIR) /
                    "tests/fuzz/regressions/mesh_off/extreme_vertex_collinear_neighbours.off";
  for (const bool inverted : {false, true}) {
    MeshReport report;
    Mesh input = load_mesh(file, report);  // loaded and repaired
    if (inverted)
      for (auto& t : input.triangles) std::swap(t[1], t[2]);
    MeshReport again;
    const Mesh out = repaired(input, again);
    EXPECT_GT(out.volume(), 0.0) << (inverted ? "inverted: " : "") << again.summary();
  }
}

// OMPL.app's alpha puzzle: double-sided COLLADA whose 18 strips along the tube do not share their
// rims (gaps of 1.7e-4 to 4e-4 of the diagonal) and whose two tube ends are open (filled).
TEST(MeshRepair, AlphaPuzzleIsRepairedAndItsStartAndGoalAreFree) {
  const std::filesystem::path dir = "/work/shared/datasets/omplapp";
  if (!std::filesystem::exists(dir / "alpha_robot.dae"))
    GTEST_SKIP() << "OMPL.app dataset not at " << dir;
  for (const char* name : {"alpha_robot.dae", "alpha_env-1.5.dae", "alpha_env-1.2.dae"}) {
    MeshReport r;
    const Mesh m = load_mesh(dir / name, r);
    EXPECT_EQ(r.input_triangles, 2016u) << name;
    EXPECT_EQ(r.twin_triangles, 1008u) << name;
    EXPECT_EQ(r.repair.open_edges_before, 612u) << name;
    EXPECT_GT(r.repair.snapped_vertices, 0u) << name;
    EXPECT_GT(r.repair.stitched_edges, 250u) << name;
    EXPECT_EQ(r.repair.components, 1u) << name;
    EXPECT_EQ(r.repair.filled_holes, 2u) << name;  // the two open tube ends, 18 edges each
    EXPECT_EQ(r.open_edges, 0u) << name;
    EXPECT_EQ(r.nonmanifold_edges, 0u) << name;
    EXPECT_GT(r.repair.enclosed_share, 0.9) << name;
    EXPECT_NO_THROW(require_inside(r, "mesh")) << name;
  }
  // alpha-1.5.cfg: start (-21.91, -4.11, -14.14), goal z = 68.86, no rotation; OMPL.app's state
  // is the robot shifted by its vertex mean c = (-21.90968, -11.10698, -14.13548).
  const auto scratch = test::scratch_dir("alpha_instance");
  const Eigen::Vector3d c(-21.90968, -11.10698, -14.13548);
  auto position = [&](double z) {
    const Eigen::Vector3d p = Eigen::Vector3d(-21.91, -4.11, z) - c;
    return "[" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
           std::to_string(p.z()) + "]";
  };
  std::ofstream(scratch / "instance.json")
      << R"({"name": "alpha-1.5", "static": {"mesh": ")" << (dir / "alpha_env-1.5.dae").string()
      << R"("}, "moving": {"mesh": ")" << (dir / "alpha_robot.dae").string()
      << R"(", "start": {"position": )" << position(-14.14)
      << R"(, "quaternion_wxyz": [1, 0, 0, 0]}, "goal": {"position": )" << position(68.86)
      << R"(, "quaternion_wxyz": [1, 0, 0, 0]}}})";
  SetupConfig config;
  config.sdf.resolution = 160;
  config.samples = 4000;
  config.cache_dir = test::shared_cache_dir("alpha_sdf");
  const PreparedProblem p = prepare_problem(load_problem(scratch / "instance.json"), config);
  EXPECT_EQ(p.static_sdf_stats.sign, SignMethod::winding_number);
  for (const Pose& pose : {p.normalized.start, p.normalized.goal}) {
    EXPECT_GT(p.oracle->clearance(pose.isometry()), 0.0);
    EXPECT_GT(p.oracle->combined_clearance(pose.isometry()), 0.0);
  }
}

}  // namespace
}  // namespace cmg
