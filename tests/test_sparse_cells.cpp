// Frontier expansion (planner/search/sparse_cells.h): picks are uniform over occupied cells,
// targets are Gaussian around the node.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "planner/geometry/metric.h"
#include "planner/search/sparse_cells.h"

namespace cmg {
namespace {

TEST(SparseCellIndex, PicksCellsUniformlyWhateverTheirSize) {
  // Cell A holds 1 node, cell B 99, cell C (negative coordinates) 20: each cell is picked a third
  // of the time, so the lone node of A is drawn ~1/3 of the time, not 1/120.
  SparseCellIndex cells(0.05);
  cells.add(Eigen::Vector3d(0.01, 0.01, 0.01), 0);
  for (int i = 1; i < 100; ++i) cells.add(Eigen::Vector3d(0.26 + 0.0004 * i, 0.01, 0.02), i);
  for (int i = 100; i < 120; ++i) cells.add(Eigen::Vector3d(-0.01, -0.03, -0.49), i);
  EXPECT_EQ(cells.cells(), 3u);
  std::mt19937_64 rng(3);
  std::map<int, int> by_cell;
  const int n = 30000;
  for (int k = 0; k < n; ++k) {
    const int id = cells.pick(rng);
    ASSERT_GE(id, 0);
    ASSERT_LT(id, 120);
    ++by_cell[id == 0 ? 0 : id < 100 ? 1 : 2];
  }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(by_cell[c] / double(n), 1.0 / 3.0, 0.015) << c;
  // Within a cell, uniform over its nodes: each of B's 99 about 1/297.
  std::map<int, int> in_b;
  for (int k = 0; k < n; ++k) {
    const int id = cells.pick(rng);
    if (id >= 1 && id < 100) ++in_b[id];
  }
  EXPECT_EQ(in_b.size(), 99u);
  EXPECT_EQ(SparseCellIndex(0.05).pick(rng), -1);
}

TEST(SparseCellIndex, CellEdgesAreHalfOpen) {
  SparseCellIndex cells(0.1);
  cells.add(Eigen::Vector3d(0.0, 0.0, 0.0), 0);
  cells.add(Eigen::Vector3d(0.0999, 0.0999, 0.0999), 1);  // same cell [0, 0.1)^3
  cells.add(Eigen::Vector3d(-1e-9, 0.0, 0.0), 2);         // the cell below
  cells.add(Eigen::Vector3d(0.1, 0.0, 0.0), 3);           // the cell above
  EXPECT_EQ(cells.cells(), 3u);
}

TEST(PerturbedConfig, GaussianOfTheGivenDeviationOnEveryCoordinate) {
  std::mt19937_64 rng(11);
  Config q;
  q << 0.1, -0.2, 0.3, 3.1, 0.2, -3.1;  // roll and yaw near the wrap
  const double sigma = 0.05;
  const int n = 20000;
  Config sum = Config::Zero(), sq = Config::Zero();
  for (int k = 0; k < n; ++k) {
    const Config p = perturbed_config(q, sigma, rng);
    const Config d = chart_difference(q, p);  // wrapped
    ASSERT_TRUE(std::isfinite(config_distance(q, p)));
    ASSERT_GE(p[3], -M_PI);
    ASSERT_LT(p[3], M_PI);
    sum += d;
    sq += d.cwiseProduct(d);
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(sum[i] / n, 0.0, 4.0 * sigma / std::sqrt(n)) << i;
    EXPECT_NEAR(std::sqrt(sq[i] / n), sigma, 0.03 * sigma) << i;
  }
}

}  // namespace
}  // namespace cmg
