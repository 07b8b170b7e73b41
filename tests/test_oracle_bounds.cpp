// The oracle's grid-read-free bounds (SurfaceBoxes: level boxes and brick occupancy) against brute
// force over the grid. The oracle's answers on the configurations they decide are checked in
// test_oracle.cpp (UniformConfigurationsAndPositiveThresholds...).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "models/surface_sampler.h"
#include "planner/geometry/clearance_oracle.h"
#include "planner/geometry/oracle_kernels.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

struct BoundsFixture {
  Mesh mesh = test::torus_mesh(0.5, 0.15, 40, 20);
  SdfGrid grid;
  SurfaceBoxes boxes;
  BoundsFixture() {
    SdfGridConfig c;
    c.resolution = 64;
    c.padding = 0.12;
    grid = SdfGrid::build(mesh, c);
    boxes = SurfaceBoxes(grid);
  }
  // Smallest grid value at the centre and n - 1 random points in the sphere (about half of them
  // on its surface).
  float sphere_min(const Eigen::Vector3f& c, float r, int n, std::mt19937_64& rng) const {
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    float m = grid.value(c);
    for (int k = 1; k < n; ++k) {
      Eigen::Vector3f d(unit(rng), unit(rng), unit(rng));
      if (d.norm() > 1.0f) d.normalize();
      m = std::min(m, grid.value(c + r * d));
    }
    return m;
  }
  Eigen::Vector3f to_index(const Eigen::Vector3f& p) const {
    return (p - grid.origin()) / static_cast<float>(grid.spacing());
  }
  // Points near the surface, anywhere in (and around) the grid box, and far outside it.
  std::vector<Eigen::Vector3f> probe_points(int n, std::uint64_t seed) const {
    std::mt19937_64 rng(seed);
    const SurfaceSamples near = sample_surface(mesh, n, seed);
    std::normal_distribution<float> off(0.0f, 0.05f);
    std::uniform_real_distribution<float> wide(-1.3f, 1.3f);
    std::vector<Eigen::Vector3f> out;
    for (int i = 0; i < n; ++i) {
      out.push_back(near.points[i] + Eigen::Vector3f(off(rng), off(rng), off(rng)));
      out.push_back(Eigen::Vector3f(wide(rng), wide(rng), wide(rng)));
    }
    return out;
  }
};

TEST(OracleBounds, LevelsAreAscendingAndBoxesNested) {
  const BoundsFixture f;
  ASSERT_GE(f.boxes.levels.size(), 4u);
  ASSERT_EQ(f.boxes.lo.size(), f.boxes.levels.size());
  EXPECT_EQ(f.boxes.levels[0], 0.0f);
  for (std::size_t k = 1; k < f.boxes.levels.size(); ++k) {
    EXPECT_GT(f.boxes.levels[k], f.boxes.levels[k - 1]);
    EXPECT_TRUE((f.boxes.lo[k].array() <= f.boxes.lo[k - 1].array()).all());
    EXPECT_TRUE((f.boxes.hi[k].array() >= f.boxes.hi[k - 1].array()).all());
  }
  EXPECT_EQ(f.boxes.prefix.size(), static_cast<std::size_t>(SurfaceBoxes::kBrickLevels));
  EXPECT_EQ(f.boxes.level_for(-0.005f), 0);
  EXPECT_EQ(f.boxes.level_for(f.boxes.levels[2]), 2);
}

// Every point whose grid value is <= tau_k must lie in box k and in an occupied brick: a zero
// radius sphere there must not be reported clear. Near-surface points make this fail for a box
// or brick that is one cell too small, or for a boundary face not pushed to infinity.
TEST(OracleBounds, PointsAtOrBelowALevelAreNeverCleared) {
  const BoundsFixture f;
  int checked = 0, cleared_above = 0;
  for (const auto& p : f.probe_points(4000, 3)) {
    const float v = f.grid.value(p);
    const Eigen::Vector3f u = f.to_index(p);
    for (int k = 0; k < static_cast<int>(f.boxes.levels.size()); ++k) {
      const bool clear = f.boxes.misses(k, u, 0.0f) || f.boxes.misses_bricks(k, u, 0.0f);
      if (v <= f.boxes.levels[k]) {
        ++checked;
        EXPECT_FALSE(clear) << "value " << v << " level " << f.boxes.levels[k] << " at "
                            << p.transpose();
      } else if (clear) {
        ++cleared_above;
      }
    }
  }
  EXPECT_GT(checked, 5000);
  EXPECT_GT(cleared_above, 2000);  // the bounds do decide (else this test proves nothing)
}

// A cleared sphere holds only values above the level: random points inside cleared spheres,
// including spheres that reach outside the grid.
TEST(OracleBounds, ClearedSpheresHoldOnlyValuesAboveTheLevel) {
  const BoundsFixture f;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> radius(0.0f, 0.12f), unit(-1.0f, 1.0f);
  const float h = static_cast<float>(f.grid.spacing());
  int spheres = 0, by_bricks = 0, lowest = 0;
  for (const auto& c : f.probe_points(3000, 7)) {
    const float r = radius(rng);
    for (int k = 0; k < static_cast<int>(f.boxes.levels.size()); ++k) {
      const bool box = f.boxes.misses(k, f.to_index(c), r / h);
      const bool bricks = f.boxes.misses_bricks(k, f.to_index(c), r / h);
      if (!box && !bricks) continue;
      ++spheres;
      by_bricks += bricks && !box;
      EXPECT_GE(f.boxes.lower_bound(f.to_index(c), r / h),
                box ? f.boxes.levels[k] : -std::numeric_limits<float>::infinity());
      const float m = f.sphere_min(c, r, 60, rng);
      EXPECT_GT(m, f.boxes.levels[k]) << "centre " << c.transpose() << " r " << r;
      lowest += m < f.boxes.levels[k] + 2 * h;  // tight cases were exercised
      break;                                    // the lowest cleared level is the strongest claim
    }
  }
  EXPECT_GT(spheres, 1000);
  EXPECT_GT(by_bricks, 20);  // the torus hole: only the bricks clear it
  EXPECT_GT(lowest, 20);
}

// The reach field (level 0): a point at or below 0 is never cleared, and points inside cleared
// spheres (including spheres reaching outside the grid) read above 0. Each centre is tested at
// the largest radius the field clears (found by bisection), the tightest claim it makes.
TEST(OracleBounds, ReachClearsOnlySpheresAboveLevelZero) {
  const BoundsFixture f;
  ASSERT_EQ(f.boxes.reach.size(), static_cast<std::size_t>(f.boxes.lattice.prod()));
  int low = 0;
  for (const auto& p : f.probe_points(4000, 5)) {
    if (f.grid.value(p) > 0.0f) continue;
    ++low;
    EXPECT_FALSE(f.boxes.misses_reach(f.to_index(p), 0.0f)) << p.transpose();
  }
  EXPECT_GT(low, 1000);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  const float h = static_cast<float>(f.grid.spacing());
  int cleared = 0, tight = 0, large = 0, not_by_box = 0;
  for (const auto& c : f.probe_points(1500, 9)) {
    const Eigen::Vector3f u = f.to_index(c);
    if (!f.boxes.misses_reach(u, 0.0f)) continue;
    float lo = 0.0f, hi = 4.0f;  // radii in mesh units: lo is cleared, hi is not
    for (int it = 0; it < 30; ++it) {
      const float mid = 0.5f * (lo + hi);
      (f.boxes.misses_reach(u, mid / h) ? lo : hi) = mid;
    }
    const float r = lo;
    ++cleared;
    large += r > 0.2f;
    not_by_box += !f.boxes.misses(0, u, r / h);
    const float m = f.sphere_min(c, r, 400, rng);
    EXPECT_GT(m, 0.0f) << "centre " << c.transpose() << " r " << r;
    tight += m < 6 * h;  // the field rounds down and reads the nearest of every 4th node
  }
  EXPECT_GT(cleared, 1000);
  EXPECT_GT(large, 100);       // the large spheres of roots and groups
  EXPECT_GT(not_by_box, 100);  // the field decides where the level-0 box does not
  EXPECT_GT(tight, 200);       // cleared spheres that come close to the surface
}

// The coarse grid's sphere lower bound (with and without the cell deviations), also for centres
// outside the grid (the bound at the clamped centre plus the distance to the grid minus r) and in
// the strip outside the coarse box (radius grown by the clamp distance): never above any value on
// the sphere, at points inside and on spheres anywhere in and far around the grid. The closest
// point of the sphere to the surface is sought along the gradient, so the check is tight enough to
// fail when the bound drops its error slack.
TEST(OracleBounds, CoarseLowerBoundHoldsInAndAroundTheGrid) {
  const BoundsFixture f;
  const CoarseGrid coarse(f.grid);
  const oracle_detail::GridContext g(f.grid, coarse, f.boxes);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<float> radius(0.0f, 0.4f), unit(-1.0f, 1.0f), far(-2.0f, 2.0f);
  int outside = 0, tight = 0;
  std::vector<Eigen::Vector3f> centres = f.probe_points(1500, 19);
  for (int n = 0; n < 1500; ++n) centres.emplace_back(far(rng), far(rng), far(rng));
  for (const auto& c : centres) {
    const float r = radius(rng);
    const Eigen::Vector3f u = f.to_index(c);
    outside += std::isnan(g.coarse_value(u));  // centre outside the coarse box
    const float bound = g.coarse_lower_bound(u, r);
    ASSERT_TRUE(std::isfinite(bound)) << c.transpose();
    float m = f.sphere_min(c, r, 40, rng);
    const Eigen::Vector3f down = -f.grid.gradient(c).normalized();
    if (down.allFinite())
      for (int k = 0; k <= 10; ++k) m = std::min(m, f.grid.value(c + (0.1f * k * r) * down));
    EXPECT_LE(bound, m) << "centre " << c.transpose() << " r " << r;
    if (std::isnan(g.coarse_value(u))) {
      EXPECT_LE(g.coarse_lower_bound_outside(u, r, false), m) << "without deviation, r " << r;
    }
    tight += m - bound < 1.5f * g.coarse_slack;
  }
  EXPECT_GT(outside, 1000);
  EXPECT_GT(tight, 300);
}

// The per-cell deviation of the coarse grid bounds |G - Gc| on its cell: checked at every fine
// node of the coarse box (where G - Gc, trilinear on each fine cell, takes its extremes; this
// fails when the maximum is rounded down or skips the cells' upper faces) and at random points
// inside cells. The bound is also tight: some node comes within one unit of it.
TEST(OracleBounds, CoarseCellDeviationBoundsTheFineGrid) {
  const BoundsFixture f;
  const CoarseGrid coarse(f.grid);
  const oracle_detail::GridContext g(f.grid, coarse, f.boxes);
  const int k = CoarseGrid::kFactor;
  const float h = static_cast<float>(f.grid.spacing());
  float worst_slack = std::numeric_limits<float>::infinity();
  int checked = 0;
  auto check = [&](const Eigen::Vector3f& u) {
    float dev = 0.0f;
    const float c = g.coarse_value(u, &dev);
    ASSERT_TRUE(std::isfinite(c)) << u.transpose();
    const float fine = f.grid.value(f.grid.origin() + h * u);
    EXPECT_LE(std::abs(fine - c), dev) << "at index " << u.transpose();
    worst_slack = std::min(worst_slack, dev - std::abs(fine - c));
    ++checked;
  };
  for (int z = 0; z <= k * (coarse.nz - 1); ++z)
    for (int y = 0; y <= k * (coarse.ny - 1); ++y)
      for (int x = 0; x <= k * (coarse.nx - 1); ++x) check(Eigen::Vector3f(x, y, z));
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<float> ux(0.0f, k * (coarse.nx - 1.0f)),
      uy(0.0f, k * (coarse.ny - 1.0f)), uz(0.0f, k * (coarse.nz - 1.0f));
  for (int n = 0; n < 20000; ++n) check(Eigen::Vector3f(ux(rng), uy(rng), uz(rng)));
  EXPECT_GT(checked, 20000);
  EXPECT_LT(worst_slack, coarse.deviation_unit + 2e-5f);  // the largest deviation is attained
  EXPECT_LT(255 * coarse.deviation_unit, 3.0f * h);       // and far below the a-priori error
}

// Zero-radius spheres: the coarse bound at a point is then Gc - deviation (no Lipschitz loss),
// so it must stay <= G at points anywhere in and around the grid (fails without the deviation).
TEST(OracleBounds, CoarseLowerBoundAtPointsIsBelowTheValue) {
  const BoundsFixture f;
  const CoarseGrid coarse(f.grid);
  const oracle_detail::GridContext g(f.grid, coarse, f.boxes);
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<float> far(-2.0f, 2.0f);
  std::vector<Eigen::Vector3f> points = f.probe_points(5000, 31);
  for (int n = 0; n < 2000; ++n) points.emplace_back(far(rng), far(rng), far(rng));
  int tight = 0;
  for (const auto& p : points) {
    const float bound = g.coarse_lower_bound(f.to_index(p), 0.0f);
    const float v = f.grid.value(p);
    EXPECT_LE(bound, v) << p.transpose();
    tight += v - bound < 0.5f * static_cast<float>(f.grid.spacing());
  }
  EXPECT_GT(tight, 3000);
}

// An oriented box reported to miss level box k holds only values above tau_k: random boxes
// (random orientation, flat to cubic) about centres near and far from the surface, checked at
// their corners and random points inside, and none of those points lies in box k itself (that
// catches a separating-axis test that is too optimistic where box k is loose). The test must also
// decide poses the bounding sphere does not (else the oracle's root test gains nothing).
TEST(OracleBounds, ClearedOrientedBoxesHoldOnlyValuesAboveTheLevel) {
  const BoundsFixture f;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<float> extent(0.0f, 0.4f), unit(-1.0f, 1.0f);
  const float h = static_cast<float>(f.grid.spacing());
  int cleared = 0, not_by_sphere = 0, by_own_axes = 0, tight = 0;
  for (const auto& c : f.probe_points(8000, 19)) {
    const Eigen::Matrix3f axes =
        Eigen::Quaternionf(unit(rng), unit(rng), unit(rng), unit(rng)).normalized().matrix();
    const Eigen::Vector3f half(extent(rng), 0.3f * extent(rng), 0.1f * extent(rng));
    for (int k = 0; k < static_cast<int>(f.boxes.levels.size()); ++k) {
      if (!f.boxes.misses_oriented(k, f.to_index(c), axes, half / h)) continue;
      ++cleared;
      not_by_sphere += !f.boxes.misses(k, f.to_index(c), half.norm() / h);
      const Eigen::Vector3f u = f.to_index(c), r = axes.cwiseAbs() * half / h;
      by_own_axes += !((u - r).array() > f.boxes.hi[k].array()).any() &&
                     !((u + r).array() < f.boxes.lo[k].array()).any();
      float m = std::numeric_limits<float>::infinity();
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3f s(corner & 1 ? 1.0f : -1.0f, corner & 2 ? 1.0f : -1.0f,
                                corner & 4 ? 1.0f : -1.0f);
        m = std::min(m, f.grid.value(c + axes * half.cwiseProduct(s)));
      }
      for (int n = 0; n < 200; ++n) {
        const Eigen::Vector3f s(unit(rng), unit(rng), unit(rng));
        const Eigen::Vector3f p = c + axes * half.cwiseProduct(s);
        m = std::min(m, f.grid.value(p));
        // The geometric claim itself: no point of the oriented box lies in box k.
        const Eigen::Vector3f q = f.to_index(p);
        EXPECT_TRUE((q.array() < f.boxes.lo[k].array()).any() ||
                    (q.array() > f.boxes.hi[k].array()).any())
            << "centre " << c.transpose() << " level " << k;
      }
      EXPECT_GT(m, f.boxes.levels[k]) << "centre " << c.transpose() << " level " << k;
      tight += m < f.boxes.levels[k] + 3 * h;
      break;  // the lowest cleared level is the strongest claim
    }
  }
  EXPECT_GT(cleared, 1000);
  EXPECT_GT(not_by_sphere, 100);
  EXPECT_GT(by_own_axes, 20);  // separated only along an axis of the oriented box
  EXPECT_GT(tight, 25);
}

// The sample set's oriented box contains every sample (its extents are the exact projections).
TEST(OracleBounds, SampleBoxContainsEverySample) {
  std::mt19937_64 rng(23);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> points;
  const Eigen::Matrix3f stretch =
      Eigen::Vector3f(3.0f, 0.5f, 0.05f).asDiagonal() *
      Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).matrix();
  for (int i = 0; i < 5000; ++i)
    points.push_back(stretch * Eigen::Vector3f(n(rng), n(rng), n(rng)));
  const SampleHierarchy s(points);
  const auto& b = s.box();
  EXPECT_LT((b.axes.transpose() * b.axes - Eigen::Matrix3f::Identity()).norm(), 1e-5f);
  for (const auto& p : s.points())
    EXPECT_TRUE(((b.axes.transpose() * (p - b.center)).cwiseAbs().array() <= b.half.array()).all())
        << p.transpose();
  // The principal axes fit the stretched cloud: the box is much thinner than the root sphere.
  EXPECT_LT(b.half.minCoeff(), 0.1f * s.root().radius);
}

}  // namespace
}  // namespace cmg
