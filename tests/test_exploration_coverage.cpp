// ExplorationCoverage: cell counts and reach against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>

#include "planner/search/exploration_coverage.h"

namespace cmg {
namespace {

Config config(double x, double y, double z, double roll, double pitch, double yaw) {
  Config q;
  q << x, y, z, roll, pitch, yaw;
  return q;
}

TEST(ExplorationCoverage, CountsDistinctPoseCellsAndTheReachFromTheStart) {
  ExplorationCoverage c(config(0.01, 0.01, 0.01, 0, 0, 0));
  EXPECT_EQ(c.cells(), 1u);
  c.add(config(0.02, 0.03, 0.04, 0, 0, 0));  // same 0.05 cell, same rotation cell
  EXPECT_EQ(c.cells(), 1u);
  c.add(config(0.07, 0.01, 0.01, 0, 0, 0));  // next translation cell along x
  EXPECT_EQ(c.cells(), 2u);
  EXPECT_NEAR(c.farthest_translation(), 0.06, 1e-12);
  // A half turn about z moves the quaternion from (0, 0, 0, 1) to (0, 0, 1, 0): a new cell.
  c.add(config(0.01, 0.01, 0.01, 0, 0, M_PI / 2 * 1.999999));
  EXPECT_EQ(c.cells(), 3u);
  EXPECT_NEAR(c.farthest_rotation(), M_PI * 0.9999995, 1e-6);
  EXPECT_NEAR(c.farthest_translation(), 0.06, 1e-12);
}

TEST(ExplorationCoverage, OneRotationIsOneCellWhateverItsChartAngles) {
  // (roll, pitch, yaw) and (roll + pi, pi - pitch, yaw + pi) are the same rotation.
  const double r = 0.3, p = 0.4, y = -0.7;
  ExplorationCoverage c(config(0, 0, 0, r, p, y));
  c.add(config(0, 0, 0, r + M_PI, M_PI - p, y + M_PI));
  EXPECT_EQ(c.cells(), 1u);
  EXPECT_NEAR(c.farthest_rotation(), 0.0, 1e-7);
  // A small turn stays in the cell unless it crosses a quaternion step of 0.25.
  ExplorationCoverage d(config(0, 0, 0, 0, 0, 0));
  d.add(config(0, 0, 0, 0.1, 0, 0));  // q = (sin 0.05, 0, 0, cos 0.05): same cells
  EXPECT_EQ(d.cells(), 1u);
  d.add(config(0, 0, 0, 0.6, 0, 0));  // x component sin 0.3 = 0.296 > 0.25: next cell
  EXPECT_EQ(d.cells(), 2u);
}

TEST(ExplorationCoverage, FarNodesShareTheEdgeCellsInsteadOfWrapping) {
  ExplorationCoverage c(config(0, 0, 0, 0, 0, 0));
  c.add(config(1e6, 0, 0, 0, 0, 0));
  c.add(config(2e6, 0, 0, 0, 0, 0));  // clamped into the same outermost cell
  EXPECT_EQ(c.cells(), 2u);
  EXPECT_NEAR(c.farthest_translation(), 2e6, 1e-6);
}

}  // namespace
}  // namespace cmg
