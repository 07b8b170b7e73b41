// planner/exact_depth.h, the reference the analysis tools compare F(q) against: its shortcuts
// (only points near the grid's minimum, only nearby triangles, signs from the farthest point
// down) must give the brute-force minimum over the same dense points, and known depths on boxes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planner/exact_depth.h"
#include "planner/sdf_grid.h"
#include "test_helpers.h"

namespace cmg {
namespace {

PreparedProblem two_boxes() {
  PreparedProblem pp;
  pp.normalized.static_part = test::box_mesh({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
  pp.normalized.moving_part = test::box_mesh({-0.1, -0.05, -0.05}, {0.1, 0.05, 0.05});
  SdfGridConfig c;
  c.resolution = 64;
  c.padding = 0.1;
  pp.static_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(pp.normalized.static_part, c));
  pp.moving_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(pp.normalized.moving_part, c));
  return pp;
}

// Brute force over every dense point, both directions.
double brute_min(const PreparedProblem& pp, const DensePoints& d, const Config& q) {
  const Eigen::Isometry3d t = config_to_isometry(q);
  double best = INFINITY;
  for (const auto& p : d.moving)
    best = std::min(best, test::brute_signed_distance(pp.normalized.static_part, t * p));
  for (const auto& p : d.fixed)
    best = std::min(best, test::brute_signed_distance(pp.normalized.moving_part, t.inverse() * p));
  return best;
}

TEST(ExactDepth, FaceOverlapAndCornerDepthsOfTwoBoxes) {
  const PreparedProblem pp = two_boxes();
  const DensePoints d = dense_points(pp, 2000);
  // The moving box's -x face 0.004 inside the static box's +x face: depth 0.004.
  Config q;
  q << 0.396, 0.0, 0.0, 0.0, 0.0, 0.0;
  EXPECT_NEAR(exact_depth(pp, d, q).depth, -0.004, 1e-6);  // area samples are floats
  // Turned 45 degrees about z: the moving box's corner edge (x extent 0.1 cos45 + 0.05 sin45)
  // presses 0.003 into the +x face; the deepest points are its vertices.
  const double reach = (0.1 + 0.05) / std::sqrt(2.0);
  q << 0.3 + reach - 0.003, 0.0, 0.0, 0.0, 0.0, M_PI / 4;
  const ExactDepth e = exact_depth(pp, d, q);
  EXPECT_NEAR(e.depth, -0.003, 1e-9);
  EXPECT_TRUE(e.moving_point);
  EXPECT_TRUE(e.vertex(d));
  // Apart by 0.02: a positive clearance.
  q << 0.42, 0.0, 0.0, 0.0, 0.0, 0.0;
  EXPECT_NEAR(exact_depth(pp, d, q).depth, 0.02, 1e-6);  // area samples are floats
}

TEST(ExactDepth, EqualsBruteForceOverTheSamePoints) {
  const PreparedProblem pp = two_boxes();
  const DensePoints d = dense_points(pp, 600);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(-0.4, 0.4), offset(-0.01, 0.006);
  int penetrating = 0;
  for (int trial = 0; trial < 12; ++trial) {
    // Near contact with the +x face, slightly turned: depths up to about a grid cell.
    Config q;
    q << 0.0, 0.1 * angle(rng), 0.1 * angle(rng), angle(rng), angle(rng), angle(rng);
    const Eigen::Isometry3d t = config_to_isometry(q);
    double reach = -INFINITY;
    for (const auto& p : pp.normalized.moving_part.vertices)
      reach = std::max(reach, (t.linear() * p).x());
    q[0] = 0.3 - reach + offset(rng);
    const double expected = brute_min(pp, d, q);
    penetrating += expected < 0;
    // A window wider than the grid's error on this grid (spacing about 0.011).
    EXPECT_NEAR(exact_depth(pp, d, q, 0.03).depth, expected, 1e-12) << "trial " << trial;
  }
  EXPECT_GE(penetrating, 6);  // the trials do exercise the inside search
}

}  // namespace
}  // namespace cmg
