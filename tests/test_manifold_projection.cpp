// Newton projection of chart points onto the contact manifold F = 0, against exact geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "models/surface_sampler.h"
#include "planner/geometry/sdf_grid.h"
#include "planner/search/manifold_projection.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// A cube of half-edge 0.05 (surface samples) over a large slab whose top face is z = 0, thick
// enough that a cube in it is always nearest the top face (F's gradient then points up).
struct CubeOverSlab {
  std::unique_ptr<ClearanceOracle> oracle;
  CubeOverSlab() {
    SdfGridConfig c;
    c.resolution = 96;
    c.padding = 0.2;
    auto grid = std::make_shared<const SdfGrid>(
        SdfGrid::build(test::box_mesh({-0.8, -0.8, -0.8}, {0.8, 0.8, 0.0}), c));
    const Mesh part = test::box_mesh({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
    oracle = std::make_unique<ClearanceOracle>(grid, sample_surface(part, 4000, 5).points);
  }
};

// Exact clearance of the cube above the slab (away from the slab's sides): the lowest vertex's
// height.
double exact_clearance(const Config& q) {
  const Eigen::Isometry3d t = config_to_isometry(q);
  double lowest = 1e9;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d v((i & 1) ? 0.05 : -0.05, (i & 2) ? 0.05 : -0.05, (i & 4) ? 0.05 : -0.05);
    lowest = std::min(lowest, (t * v).z());
  }
  return lowest;
}

TEST(ManifoldProjection, CarriesPointsOntoTheContactSurface) {
  const CubeOverSlab f;
  const double tolerance = 5e-4;
  ChartBounds bounds;
  std::mt19937_64 rng(11);
  std::vector<Contact> scratch;
  int converged = 0, n = 200;
  for (int i = 0; i < n; ++i) {
    Config q = random_config(rng, bounds);
    q[0] *= 0.4;
    q[1] *= 0.4;
    q[2] = -0.15 + 0.45 * uniform01(rng);  // from deep in the slab to well above it
    ManifoldProjectionStats st;
    const Config p = project_to_manifold(*f.oracle, q, 20, tolerance, 0.25, bounds, scratch, &st);
    EXPECT_DOUBLE_EQ(st.final_clearance, f.oracle->clearance(p));
    if (std::abs(st.final_clearance) < tolerance) ++converged;
    // On the manifold by the exact geometry too, up to the samples' spacing (about 0.004: a
    // lowest vertex is not itself a sample) and the grid's error.
    EXPECT_LT(std::abs(exact_clearance(p)), 0.006) << q.transpose() << " -> " << p.transpose();
    // It moved in height (and tilt) only as far as needed: the slab's normal is +z.
    EXPECT_NEAR(p[0], q[0], 0.1);
    EXPECT_NEAR(p[1], q[1], 0.1);
  }
  EXPECT_GE(converged, n * 95 / 100);
}

TEST(ManifoldProjection, ZeroStepsLeaveThePointAndStepsStayInTheBounds) {
  const CubeOverSlab f;
  std::vector<Contact> scratch;
  Config q = Config::Zero();
  q[2] = -0.1;  // upright, deep in the slab
  EXPECT_EQ(project_to_manifold(*f.oracle, q, 0, 1e-4, 0.25, ChartBounds{}, scratch), q);
  // With the bounds' ceiling below the surface, the steps stop at the ceiling.
  ChartBounds low;
  low.hi.z() = 0.0;
  ManifoldProjectionStats st;
  const Config p = project_to_manifold(*f.oracle, q, 10, 1e-4, 0.25, low, scratch, &st);
  EXPECT_DOUBLE_EQ(p[2], 0.0);
  EXPECT_NEAR(st.final_clearance, -0.05, 0.006);
  // Unbounded, the same point lands on the surface.
  const Config free = project_to_manifold(*f.oracle, q, 10, 1e-4, 0.25, ChartBounds{}, scratch);
  EXPECT_NEAR(exact_clearance(free), 0.0, 0.006);
  EXPECT_GT(free[2], 0.0);
}

}  // namespace
}  // namespace cmg
