// Convex decomposition: exact mesh queries, hulls, and the fidelity of the pieces on the built-in
// puzzle parts (bulge beyond the true surface, coverage of it), plus the on-disk cache.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "models/problem.h"
#include "sim/convex_decomposition.h"
#include "sim/mesh_query.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Eigen::Vector3d;

NormalizedProblem scene(const std::string& type) {
  return normalize(load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/" + type + ".json"));
}

TEST(SimMeshQuery, SignedDistanceMatchesBruteForce) {
  const Mesh torus = test::torus_mesh(0.5, 0.2, 32, 16);
  const sim::MeshQuery q(torus);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (int i = 0; i < 300; ++i) {
    const Vector3d p(u(rng), u(rng), 0.4 * u(rng));
    EXPECT_NEAR(q.signed_distance(p), test::brute_signed_distance(torus, p), 1e-9) << p.transpose();
  }
}

TEST(SimMeshQuery, PointsInThePlaneOfAFaceGetTheRightSign) {
  // The closest point lies on an edge shared with a face whose plane contains the query point:
  // the face normal alone gives no sign there (a bug this test caught).
  const NormalizedProblem n = scene("peg_in_hole");
  const sim::MeshQuery q(n.static_part);
  std::mt19937_64 rng(3);
  const auto box = n.static_part.bounds();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int checked = 0;
  for (const auto& v : n.static_part.vertices)
    for (int axis = 0; axis < 3; ++axis) {
      // Points on the axis-aligned plane through a vertex: on a face plane of this box mesh.
      Vector3d p =
          box.min() + (box.max() - box.min()).cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
      p[axis] = v[axis];
      EXPECT_NEAR(q.signed_distance(p), test::brute_signed_distance(n.static_part, p), 1e-9)
          << p.transpose();
      ++checked;
    }
  EXPECT_GT(checked, 100);
}

TEST(SimMeshQuery, RaycastFindsTheOppositeWall) {
  const sim::MeshQuery q(test::box_mesh({-1, -1, -1}, {1, 1, 1}));
  EXPECT_NEAR(q.raycast({0.2, 0.1, 0}, {1, 0, 0}, 10), 0.8, 1e-12);
  EXPECT_NEAR(q.raycast({0, 0, 0.5}, {0, 0, -1}, 10), 1.5, 1e-12);
  EXPECT_EQ(q.raycast({0, 0, 0}, {0, 0, 1}, 0.5), 0.5);  // nothing within reach
}

TEST(SimConvexHull, BoxHullFlatInputAndTriangleTest) {
  std::vector<Vector3d> pts;
  for (int k = 0; k < 8; ++k) pts.emplace_back(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
  pts.emplace_back(0.1, 0.2, 0.3);  // interior: not a hull vertex
  const auto hull = sim::convex_hull(pts);
  ASSERT_TRUE(hull);
  EXPECT_EQ(hull->vertices.size(), 8u);
  EXPECT_EQ(hull->faces.size(), 12u);
  EXPECT_EQ(hull->planes.size(), 6u);
  EXPECT_NEAR(hull->volume(), 8.0, 1e-12);
  EXPECT_NEAR(hull->area(), 24.0, 1e-12);
  EXPECT_NEAR(hull->min_width(), 2.0, 1e-12);
  EXPECT_NEAR(hull->plane_distance({0, 0, 0}), -1.0, 1e-12);
  EXPECT_NEAR(hull->plane_distance({1.5, 0, 0}), 0.5, 1e-12);
  EXPECT_TRUE(sim::triangle_enters(*hull, {-3, 0, 0}, {3, 0.1, 0}, {0, 3, 0.1}, 0.01));
  EXPECT_FALSE(sim::triangle_enters(*hull, {2, 0, 0}, {3, 1, 0}, {2, 3, 1}, 0.0));
  // On a face: enters only the unshrunk hull's boundary, not 1e-6 deep.
  EXPECT_FALSE(sim::triangle_enters(*hull, {1, 0, 0}, {1, 0.5, 0}, {1, 0, 0.5}, 1e-6));
  std::vector<Vector3d> flat{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.2, 0}};
  EXPECT_FALSE(sim::convex_hull(flat));
}

TEST(SimDecomposition, ConvexBoxIsOnePieceWithoutBulge) {
  const Mesh box = test::box_mesh({-0.3, -0.2, -0.1}, {0.3, 0.2, 0.1});
  sim::DecompositionConfig c;
  sim::Decomposition d = sim::decompose(box, c);
  sim::measure_fidelity(box, d, c);
  ASSERT_EQ(d.pieces.size(), 1u);
  EXPECT_EQ(d.pieces[0].vertices.size(), 8u);
  EXPECT_LT(d.fidelity.max_bulge, 1e-12);
  EXPECT_EQ(d.fidelity.missed_area_fraction, 0.0);
  for (int t : d.triangle_piece) EXPECT_EQ(t, 0);
}

TEST(SimDecomposition, ThinPlateGetsAThinShell) {
  // A 0.01 thick plate: shells must not poke through the far side.
  const Mesh plate = test::box_mesh({-0.5, -0.5, 0}, {0.5, 0.5, 0.01});
  sim::DecompositionConfig c;
  sim::Decomposition d = sim::decompose(plate, c);
  sim::measure_fidelity(plate, d, c);
  EXPECT_LE(d.fidelity.median_thickness, c.wall_fraction * 0.01 * 1.8);
  EXPECT_LT(d.fidelity.max_bulge, 1e-12);
}

// The bound of the issue: on every built-in part the pieces stick out less than max_bulge
// (0.001 = delta / 5) and cover the whole surface.
TEST(SimDecomposition, BuiltInPartsStayUnderTheBulgeBound) {
  const sim::DecompositionConfig c;
  for (const std::string type : {"peg_in_hole", "twisted_slots", "ring_on_rod"}) {
    const NormalizedProblem n = scene(type);
    for (const Mesh* m : {&n.static_part, &n.moving_part}) {
      sim::Decomposition d = sim::decompose(*m, c);
      sim::measure_fidelity(*m, d, c);
      const auto& f = d.fidelity;
      SCOPED_TRACE(type + (m == &n.static_part ? " static" : " moving"));
      EXPECT_LE(f.max_bulge, c.max_bulge);
      EXPECT_LE(f.missed_area_fraction, 1e-3);
      EXPECT_EQ(f.dropped_pieces, 0);
      EXPECT_EQ(f.unresolved_pieces, 0);
      EXPECT_GT(f.bulge_samples, 10000u);
      // Independent of the sampled measure: points clearly outside the part lie in no piece.
      const sim::MeshQuery q(*m);
      std::mt19937_64 rng(11);
      auto box = m->bounds();
      const Vector3d pad = 0.2 * box.sizes();
      box.extend(box.max() + pad).extend(box.min() - pad);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      int outside = 0;
      for (int i = 0; i < 4000; ++i) {
        const Vector3d p =
            box.min() + (box.max() - box.min()).cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
        if (q.signed_distance(p) < 2 * c.max_bulge) continue;
        ++outside;
        for (const auto& piece : d.pieces) ASSERT_GT(piece.plane_distance(p), 0.0) << p.transpose();
      }
      EXPECT_GT(outside, 100);
    }
  }
}

TEST(SimDecomposition, NonConvexPartsAreSplitWhereTheyMustBe) {
  const NormalizedProblem n = scene("peg_in_hole");
  sim::Decomposition d = sim::decompose(n.static_part, {});
  EXPECT_GE(d.pieces.size(), 5u);  // four walls around the hole and the floor at least
  // The hole's axis (where the peg sits) is in no piece.
  for (double z = -0.35; z < 0.26; z += 0.05)
    for (const auto& piece : d.pieces) EXPECT_GT(piece.plane_distance({0, 0, z}), 0.1);
}

TEST(SimDecomposition, CacheRoundTripAndCorruptFile) {
  const auto dir = test::scratch_dir("sim_decomposition_cache");
  const NormalizedProblem n = scene("twisted_slots");
  const sim::DecompositionConfig c;
  const sim::Decomposition a = sim::decompose_cached(n.static_part, c, dir);
  EXPECT_FALSE(a.fidelity.cache_hit);
  const sim::Decomposition b = sim::decompose_cached(n.static_part, c, dir);
  EXPECT_TRUE(b.fidelity.cache_hit);
  ASSERT_EQ(a.pieces.size(), b.pieces.size());
  for (std::size_t i = 0; i < a.pieces.size(); ++i) {
    ASSERT_EQ(a.pieces[i].vertices.size(), b.pieces[i].vertices.size());
    EXPECT_EQ(a.pieces[i].vertices[0], b.pieces[i].vertices[0]);
    EXPECT_EQ(a.pieces[i].planes.size(), b.pieces[i].planes.size());
  }
  EXPECT_EQ(a.triangle_piece, b.triangle_piece);
  EXPECT_EQ(a.fidelity.max_bulge, b.fidelity.max_bulge);
  // Another config is another key; a truncated file is rebuilt, not trusted.
  sim::DecompositionConfig other = c;
  other.max_bulge = 0.002;
  EXPECT_FALSE(sim::decompose_cached(n.static_part, other, dir).fidelity.cache_hit);
  for (const auto& e : std::filesystem::directory_iterator(dir))
    std::filesystem::resize_file(e.path(), 100);
  const sim::Decomposition c2 = sim::decompose_cached(n.static_part, c, dir);
  EXPECT_FALSE(c2.fidelity.cache_hit);
  EXPECT_EQ(c2.pieces.size(), a.pieces.size());
}

}  // namespace
}  // namespace cmg
