// Repair of failed edges (planner/search/edge_repair.h) around a slab's edge, checked against the
// exact geometry of the slab with points independent of the oracle's.
#include <gtest/gtest.h>

#include <algorithm>

#include "models/surface_sampler.h"
#include "planner/geometry/sdf_grid.h"
#include "planner/search/edge_repair.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

const Eigen::Vector3d kSlabLo(-0.8, -0.8, -0.4), kSlabHi(0.8, 0.8, 0.0);

// A cube of half-edge 0.05 (2000 samples) and a slab (its top face z = 0, its side x = 0.8).
struct CubeAndSlab {
  std::unique_ptr<ClearanceOracle> oracle;
  std::vector<Eigen::Vector3f> check_points;  // other samples of the cube, for the exact check
  CubeAndSlab() {
    SdfGridConfig c;
    c.resolution = 96;
    c.padding = 0.2;
    auto grid =
        std::make_shared<const SdfGrid>(SdfGrid::build(test::box_mesh(kSlabLo, kSlabHi), c));
    const Mesh part = test::box_mesh({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
    oracle = std::make_unique<ClearanceOracle>(grid, sample_surface(part, 2000, 5).points);
    check_points = sample_surface(part, 20000, 77).points;
  }
  // Exact depth of the deepest check point inside the slab at q (0 when none is inside).
  double exact_depth(const Config& q) const {
    const Eigen::Isometry3d t = config_to_isometry(q);
    double deepest = 0;
    for (const auto& p : check_points) {
      const Eigen::Vector3d w = t * p.cast<double>();
      const double inside = std::min((w - kSlabLo).minCoeff(), (kSlabHi - w).minCoeff());
      deepest = std::max(deepest, inside);
    }
    return deepest;
  }
};

// Upright, resting on the slab's edge (bottom face on the top face), and a step on, against the
// side face: the straight chart line between them (a few steps of eta long, like the tree edges
// that fail) cuts the slab's edge by about 2 delta.
Config on_top() {
  Config q = Config::Zero();
  q[0] = 0.83;
  q[2] = 0.05;
  return q;
}
Config on_side() {
  Config q = Config::Zero();
  q[0] = 0.85;
  q[2] = 0.03;
  return q;
}

TEST(EdgeRepair, TakesAFailedEdgeAroundTheSlabsEdge) {
  const CubeAndSlab f;
  const StateValidity sv(*f.oracle);
  const ContactExtender extender(sv, ExtendConfig{});
  const Config a = on_top(), b = on_side();
  ASSERT_TRUE(sv.valid(a));
  ASSERT_TRUE(sv.valid(b));
  ASSERT_FALSE(sv.edge_valid(a, b));
  ExtendWorkspace ws;
  ExtendStats stats;
  std::vector<Config> inserted;
  ASSERT_TRUE(repair_edge(extender, a, b, 4, inserted, ws, stats));
  ASSERT_GE(inserted.size(), 1u);
  EXPECT_LE(inserted.size(), 15u);
  std::vector<Config> chain{a};
  chain.insert(chain.end(), inserted.begin(), inserted.end());
  chain.push_back(b);
  double deepest = 0;
  for (std::size_t i = 1; i < chain.size(); ++i) {
    EXPECT_TRUE(sv.edge_valid(chain[i - 1], chain[i])) << "sub-edge " << i;
    for (int s = 0; s <= 50; ++s)
      deepest = std::max(deepest, f.exact_depth(interpolate(chain[i - 1], chain[i], s / 50.0)));
  }
  // By the slab's exact geometry the repaired motion stays within delta plus the grid's error
  // at the slab's edge, which trilinear interpolation over cells of 2/96 rounds off (measured:
  // 0.0080 with 2 inserted nodes, against 0.0100 for the straight edge).
  EXPECT_LT(deepest, sv.delta() + 0.004);
  // And the straight edge did not.
  double straight = 0;
  for (int s = 0; s <= 50; ++s)
    straight = std::max(straight, f.exact_depth(interpolate(a, b, s / 50.0)));
  EXPECT_GT(straight, 1.5 * sv.delta());
}

TEST(EdgeRepair, FailsThroughTheSlabAndLeavesNothingInserted) {
  const CubeAndSlab f;
  const StateValidity sv(*f.oracle);
  const ContactExtender extender(sv, ExtendConfig{});
  // Above the slab's middle and below it: no short detour exists.
  Config a = Config::Zero(), b = Config::Zero();
  a[2] = 0.06;
  b[2] = -0.46;
  ASSERT_TRUE(sv.valid(a));
  ASSERT_TRUE(sv.valid(b));
  ExtendWorkspace ws;
  ExtendStats stats;
  std::vector<Config> inserted{Config::Constant(0.3)};  // kept as it was
  EXPECT_FALSE(repair_edge(extender, a, b, 4, inserted, ws, stats));
  ASSERT_EQ(inserted.size(), 1u);
  EXPECT_EQ(inserted[0], Config::Constant(0.3));
  // Depth 0 only checks the edge: the corner edge then fails too.
  EXPECT_FALSE(repair_edge(extender, on_top(), on_side(), 0, inserted, ws, stats));
  // A valid edge needs nothing.
  Config c = on_top();
  c[0] = 0.3;
  EXPECT_TRUE(repair_edge(extender, on_top(), c, 4, inserted, ws, stats));
  EXPECT_EQ(inserted.size(), 1u);
}

}  // namespace
}  // namespace cmg
