// Planner building blocks: metric, workspace, nearest neighbour, subdivision refine (the
// contact-aware extension: test_contact_extender.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "models/error.h"
#include "models/path.h"
#include "planner/geometry/metric.h"
#include "planner/search/nearest_neighbor.h"
#include "planner/search/rrt_planner.h"
#include "planner/search/subdivision_sampler.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

Config random_chart(std::mt19937_64& rng) {
  return random_config(rng, ChartBounds{});
}

TEST(Metric, PseudoMetricProperties) {
  std::mt19937_64 rng(1);
  for (int n = 0; n < 2000; ++n) {
    const Config a = random_chart(rng), b = random_chart(rng), c = random_chart(rng);
    EXPECT_DOUBLE_EQ(config_distance(a, a), 0.0);
    EXPECT_NEAR(config_distance(a, b), config_distance(b, a), 1e-12);
    EXPECT_LE(config_distance(a, c), config_distance(a, b) + config_distance(b, c) + 1e-12);
    EXPECT_LE((interpolate(a, b, 1.0) - canonical(b)).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE(config_distance(interpolate(a, b, 0.0), a), 1e-12);
  }
  // Wrap-around: roll -3.1 and 3.1 are 2pi - 6.2 apart, not 6.2.
  Config a = Config::Zero(), b = Config::Zero();
  a[3] = -3.1;
  b[3] = 3.1;
  EXPECT_NEAR(config_distance(a, b), 2 * M_PI - 6.2, 1e-12);
  const Config mid = interpolate(a, b, 0.5);
  EXPECT_NEAR(std::abs(mid[3]), M_PI, 1e-9);
}

TEST(Metric, DisplacementBoundHolds) {
  std::mt19937_64 rng(2);
  for (int n = 0; n < 500; ++n) {
    const Config a = random_chart(rng);
    Config b = a;
    for (int i = 0; i < 6; ++i) b[i] += 0.2 * (uniform01(rng) - 0.5);
    const Eigen::Vector3d p = Eigen::Vector3d::Random() * 0.5;
    const double bound = displacement_bound(a, b, p.norm());
    for (double t = 0; t <= 1.0; t += 0.1) {
      const Eigen::Vector3d x = config_to_isometry(interpolate(a, b, t)) * p;
      EXPECT_LE((x - config_to_isometry(a) * p).norm(), bound * t + 1e-9);
    }
  }
}

// The swept rotation angle (sum of the geodesic angles between 2,000 consecutive rotations of
// the chart segment) never exceeds rotation_travel_bound, including segments through and along
// pitch = +-90 deg; along pitch = -90 deg with roll and yaw turning the same way it is attained
// (so a bound without the cross term, sqrt(droll^2 + dpitch^2 + dyaw^2), fails here).
TEST(Metric, RotationTravelBoundHoldsAndIsTight) {
  auto swept = [](const Config& a, const Config& b) {
    double angle = 0;
    Eigen::Matrix3d prev = config_to_isometry(a).linear();
    for (int s = 1; s <= 2000; ++s) {
      const Eigen::Matrix3d r = config_to_isometry(interpolate(a, b, s / 2000.0)).linear();
      angle += Eigen::AngleAxisd(prev.transpose() * r).angle();
      prev = r;
    }
    return angle;
  };
  std::mt19937_64 rng(4);
  double ratio_sum = 0;
  int n = 0;
  for (; n < 300; ++n) {
    Config a = random_chart(rng);
    if (n % 3 == 0) a[4] = (n % 2 ? 1 : -1) * (M_PI / 2 - 0.05 * uniform01(rng));  // near a pole
    Config b = a;
    for (int i = 3; i < 6; ++i) b[i] += 0.6 * (uniform01(rng) - 0.5);
    const Config d = chart_difference(a, b);
    const double bound = rotation_travel_bound(d[3], d[4], d[5]);
    const double angle = swept(a, b);
    EXPECT_LE(angle, bound * (1 + 1e-9) + 1e-9) << a.transpose() << " -> " << b.transpose();
    EXPECT_LE(bound, std::abs(d[3]) + std::abs(d[4]) + std::abs(d[5]) + 1e-12);
    ratio_sum += angle / bound;
  }
  EXPECT_GT(ratio_sum / n, 0.5);  // not a uselessly loose bound either
  Config a = Config::Zero(), b = Config::Zero();
  a[4] = b[4] = -M_PI / 2;
  a[3] = -0.2;
  b[3] = 0.1;  // roll +0.3
  a[5] = 0.4;
  b[5] = 0.6;  // yaw +0.2
  EXPECT_NEAR(swept(a, b), rotation_travel_bound(0.3, 0.0, 0.2), 1e-6);
  EXPECT_NEAR(rotation_travel_bound(0.3, 0.0, 0.2), 0.5, 1e-12);
}

// Step counts for densifying and re-validating a motion: the smallest count that keeps each step
// within the resolution, and an InputError where the count would not fit (it overflowed to one
// step before, which re-validated a motion at its two ends only).
TEST(Metric, InterpolationStepsAreExactOrRefused) {
  EXPECT_EQ(interpolation_steps(0.0, 0.01), 1);
  EXPECT_EQ(interpolation_steps(0.01, 0.01), 1);
  EXPECT_EQ(interpolation_steps(0.0101, 0.01), 2);
  EXPECT_EQ(interpolation_steps(1.0, 0.001), 1000);
  EXPECT_EQ(interpolation_steps(1.0, 1e-8), 100000000);
  EXPECT_THROW(interpolation_steps(1.0, 1e-9), InputError);
  EXPECT_THROW(interpolation_steps(1e30, 0.001), InputError);
  EXPECT_THROW(interpolation_steps(std::nan(""), 0.001), InputError);
  EXPECT_THROW(interpolation_steps(1.0, 0.0), InputError);
  // densify (the replay's) follows the same rule.
  Path path;
  path.poses.resize(2);
  path.poses[1].position = Eigen::Vector3d(1, 0, 0);
  EXPECT_EQ(densify(path, 0.25, 1.0).poses.size(), 5u);
  EXPECT_THROW(densify(path, 1e-14, 1.0), InputError);
  // Found by fuzz_path (tests/fuzz/regressions/path/): one motion of 842960 units in steps of
  // 0.05 asked for 1.7e7 poses (each motion may take up to 1e8); over 1e6 in all is refused, so
  // 40,000 units (8e5 steps) pass and 60,000 (1.2e6) do not.
  Path far;
  far.poses = {Pose::from_wxyz({0, 0, 0}, 1, 0, 0, 0), Pose::from_wxyz({0, 0, 842960}, 1, 0, 0, 0)};
  EXPECT_THROW(densify(far, 0.05, 0.05), InputError);
  far.poses[1].position.z() = 10000;
  EXPECT_EQ(densify(far, 0.05, 0.05).poses.size(), 200001u);
  far.poses[1].position.z() = 40000;
  EXPECT_EQ(densify(far, 0.05, 0.05).poses.size(), 800001u);
  far.poses[1].position.z() = 60000;
  EXPECT_THROW(densify(far, 0.05, 0.05), InputError);
}

TEST(Workspace, AutoHoldsTheAssemblyStartAndGoalWithOneRadiusToSpare) {
  Config start = Config::Zero(), goal = Config::Zero();
  start << 0.3, -0.2, 0.1, 2.0, -1.0, 3.0;             // rotations do not count
  EXPECT_DOUBLE_EQ(auto_workspace(start, goal), 2.0);  // the unit sphere's box, + 1
  goal << 0.5, -2.5, 1.5, 0, 0, 0;
  EXPECT_DOUBLE_EQ(auto_workspace(start, goal), 3.5);  // |y| of the goal, + 1
  start[2] = 3.6;
  EXPECT_DOUBLE_EQ(auto_workspace(start, goal), 4.6);
  EXPECT_DOUBLE_EQ(auto_workspace(goal, start), 4.6);
}

TEST(NearestNeighbors, ExactAgainstBruteForceBeforeAndAfterRotation) {
  // Uniform points and RRT-like chains (clustered, near the angle wrap), enough of them that the
  // k-d tree holds most and a tail is scanned; queries near and across the +-pi seam.
  std::mt19937_64 rng(3);
  std::vector<Config> pts;
  NearestNeighbors nn;
  auto brute = [&](const Config& q) {
    int best = 0;
    for (int i = 1; i < static_cast<int>(pts.size()); ++i)
      if (config_distance(pts[i], q) < config_distance(pts[best], q)) best = i;
    return best;
  };
  auto check = [&](int queries) {
    for (int n = 0; n < queries; ++n) {
      Config q = random_chart(rng);
      if (n % 3 == 0) q[3] = M_PI - 1e-3 * uniform01(rng);  // at the seam
      if (n % 5 == 0) q = pts[rng() % pts.size()];          // exactly on a point
      const int got = nn.nearest(q), want = brute(q);
      EXPECT_NEAR(config_distance(pts[got], q), config_distance(pts[want], q), 1e-12);
      if (n % 5 == 0) {
        EXPECT_EQ(got, want);  // exact ties go to the first index, as a scan does
      }
    }
  };
  auto grow = [&](int count) {
    for (int i = 0; i < count; ++i) {
      if (i % 2 == 0 || pts.empty()) {
        pts.push_back(random_chart(rng));
      } else {  // a chain step from the previous point, wrapping through +-pi
        Config q = pts.back();
        for (int a = 0; a < 6; ++a) q[a] += 0.02 * (uniform01(rng) - 0.5);
        q[3] += 0.05;
        pts.push_back(canonical(q));
      }
      nn.add(pts.back());
    }
  };
  grow(500);
  check(50);  // a tail only
  grow(2500);
  EXPECT_EQ(nn.indexed(), 0u);  // no tree until the queries' scanning pays for one
  check(500);
  ASSERT_EQ(nn.indexed(), nn.size());
  grow(3000);  // the tail grows and is merged into the tree again and again
  ASSERT_GT(nn.indexed(), 3000u);
  ASSERT_LT(nn.indexed(), nn.size());  // both parts are searched
  check(400);
  // Rotations re-express every point: the tree is refitted (same leaves, new boxes), not
  // dropped, and must still answer exactly, also after several rotations and further growth.
  const std::size_t indexed = nn.indexed();
  for (int turn = 0; turn < 4; ++turn) {
    const Eigen::Matrix3d r = random_rotation(rng);
    for (auto& p : pts) p = rotate_config(r, p);
    nn.rebuild(pts);
    EXPECT_GE(nn.indexed(), indexed);
    check(300);
    grow(400);
    check(100);
  }
}

TEST(NearestNeighbors, RotationsBeforeAnyTreeStillLeadToOne) {
  // The planner rotates every 100 extensions; the scanning that pays for a first tree is counted
  // across those rebuilds, so a large tree is indexed in the end (it was scanned forever).
  std::mt19937_64 rng(5);
  std::vector<Config> pts;
  NearestNeighbors nn;
  for (int i = 0; i < 20000; ++i) {
    pts.push_back(random_chart(rng));
    nn.add(pts.back());
  }
  for (int turn = 0; turn < 60 && nn.indexed() == 0; ++turn) {
    const Eigen::Matrix3d r = random_rotation(rng);
    for (auto& p : pts) p = rotate_config(r, p);
    nn.rebuild(pts);
    for (int k = 0; k < 100; ++k) nn.nearest(random_chart(rng));
  }
  EXPECT_EQ(nn.indexed(), nn.size());
}

TEST(NearestNeighbors, ParkedPointsAreNeverReturned) {
  // The planner parks the nodes a failed lazy edge cut off. A query on a parked point's old
  // position gets the nearest live point, in the tail scan and in the k-d tree, also after a
  // rebuild with a parking mask.
  std::mt19937_64 rng(9);
  std::vector<Config> pts;
  std::vector<char> parked;
  NearestNeighbors nn;
  for (int i = 0; i < 6000; ++i) {
    pts.push_back(random_chart(rng));
    parked.push_back(i % 3 == 1);
    if (parked.back())
      nn.add_parked();
    else
      nn.add(pts.back());
  }
  auto brute = [&](const Config& q) {
    int best = -1;
    for (int i = 0; i < static_cast<int>(pts.size()); ++i)
      if (!parked[i] && (best < 0 || config_distance(pts[i], q) < config_distance(pts[best], q)))
        best = i;
    return best;
  };
  auto check = [&] {
    for (int n = 0; n < 300; ++n) {
      const Config q = n % 2 ? pts[3 * (rng() % 2000) + 1] : random_chart(rng);
      const int got = nn.nearest(q);
      ASSERT_FALSE(parked[got]) << n;
      const int want = brute(q);
      EXPECT_EQ(got, want) << n << " " << config_distance(pts[got], q) << " "
                           << config_distance(pts[want], q) << " indexed " << nn.indexed();
    }
  };
  check();  // the tail scan
  nn.build();
  check();  // the tree
  for (int i = 0; i < 6000; i += 5) parked[i] = 1;
  nn.rebuild(pts, &parked);
  check();
}

TEST(NearestNeighbors, FloatScanReturnsTheExactNearestAmongNearTies) {
  // Points on a thin shell around each query, their distances within float rounding of each
  // other (and across the angle seam): the float pre-filter of the scan may rank them wrongly,
  // the answer must still be the brute-force one. Fails when the filter drops its error margin.
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    Config q = random_chart(rng);
    for (int a = 0; a < 3; ++a) q[a] *= 3.0;  // translations up to 3: larger float error
    if (trial % 2) q[5] = M_PI - 1e-7;
    const double radius = 0.05 + 0.5 * uniform01(rng);
    std::vector<Config> pts;
    NearestNeighbors nn;
    for (int i = 0; i < 3000; ++i) {
      Config dir;
      for (int a = 0; a < 6; ++a) dir[a] = uniform01(rng) - 0.5;
      Config p = q + dir.normalized() * radius * (1.0 + 4e-7 * (uniform01(rng) - 0.5));
      for (int a = 3; a < 6; ++a) p[a] = wrap_angle(p[a]);
      pts.push_back(p);
      nn.add(p);
    }
    int want = 0;
    for (int i = 1; i < static_cast<int>(pts.size()); ++i)
      if (config_distance(pts[i], q) < config_distance(pts[want], q)) want = i;
    ASSERT_EQ(nn.indexed(), 0u);  // the tail scan answers
    EXPECT_EQ(nn.find(q), want) << "trial " << trial;
  }
}

TEST(SubdivisionSampler, RefineKeepsExactlyTheBoxesTheRuleKeeps) {
  // Analytic clearance: a point robot's distance to the plane x = 0.3 (rotation-independent).
  auto f = [](const Config& q) { return q[0] - 0.3; };
  auto near = [&f](const Config& q, double r) { return std::abs(f(q)) < r; };
  SubdivisionSampler s(ChartBounds{});
  for (int level = 0; level < 14; ++level) s.refine(near, 2);
  const double half = 0.5 * s.diagonal();
  ASSERT_GT(s.size(), 0u);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_LT(std::abs(f(s.center(i))), half);
  // Every contact configuration (x = 0.3) lies in some kept box.
  std::mt19937_64 rng(4);
  for (int n = 0; n < 200; ++n) {
    Config q = random_chart(rng);
    q[0] = 0.3;
    bool inside = false;
    for (std::size_t i = 0; i < s.size() && !inside; ++i) {
      const Config d = q - s.center(i);
      bool in = true;
      for (int a = 0; a < 6; ++a) in = in && std::abs(d[a]) <= 0.5 * s.side()[a] + 1e-6;
      inside = in;
    }
    EXPECT_TRUE(inside) << q.transpose();
  }
  // Samples come from the kept boxes.
  for (int n = 0; n < 1000; ++n) EXPECT_LT(std::abs(f(s.sample(rng))), 1.01 * s.diagonal());
  // The result does not depend on the thread count.
  SubdivisionSampler one(ChartBounds{});
  for (int level = 0; level < 14; ++level) one.refine(near, 1);
  ASSERT_EQ(one.size(), s.size());
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(one.center(i), s.center(i));
}

// Kolmogorov-Smirnov distance of values in [-1, 1] from the uniform distribution there.
double ks_uniform(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  double d = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double cdf = 0.5 * (v[i] + 1.0);
    d = std::max(
        {d, std::abs(cdf - double(i) / v.size()), std::abs(cdf - double(i + 1) / v.size())});
  }
  return d;
}

TEST(SubdivisionSampler, AStoppedRefineKeepsThePreviousLevel) {
  // A stop mid-level (Ctrl-C, time limit) leaves the boxes, the level and the statistics as
  // they were; the next refine then gives the level an unstopped one would have.
  auto near = [](const Config& q, double r) { return std::abs(q[0] - 0.3) < r; };
  SubdivisionSampler s(ChartBounds{}), reference(ChartBounds{});
  for (int level = 0; level < 14; ++level) {
    s.refine(near, 2);
    reference.refine(near, 2);
  }
  ASSERT_GE(s.size(), 3u * 4096u);  // three chunks or more: the third poll stops it mid-level
  const std::size_t size = s.size();
  const int level = s.level();
  const std::size_t recorded = s.levels().size();
  std::atomic<int> polls{0};
  EXPECT_FALSE(s.refine(near, 2, [&] { return ++polls > 2; }));
  EXPECT_EQ(s.size(), size);
  EXPECT_EQ(s.level(), level);
  EXPECT_EQ(s.levels().size(), recorded);
  EXPECT_TRUE(s.refine(near, 2));
  EXPECT_TRUE(reference.refine(near, 2));
  ASSERT_EQ(s.size(), reference.size());
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s.center(i), reference.center(i));
}

TEST(SubdivisionSampler, HaarMeasureSamplesRotationsUniformly) {
  // Under Haar-uniform rotations R v is uniform on the sphere for every fixed v, so each
  // coordinate of R e_x and R e_z is uniform on [-1, 1]. Checked at the root box and after
  // refinements that keep every box.
  auto keep_all = [](const Config&, double) { return true; };
  std::mt19937_64 rng(11);
  SubdivisionSampler s(ChartBounds{});
  for (int round = 0; round < 2; ++round) {
    std::vector<double> ex_z, ez_z, ex_z_chart;
    for (int n = 0; n < 20000; ++n) {
      const Eigen::Matrix3d r =
          config_to_isometry(s.sample(rng, SubdivisionSampler::Measure::kHaar)).linear();
      ex_z.push_back(r(2, 0));
      ez_z.push_back(r(2, 2));
      ex_z_chart.push_back(
          config_to_isometry(s.sample(rng, SubdivisionSampler::Measure::kChart)).linear()(2, 0));
    }
    // 1.63 / sqrt(n) is the 1% critical value; the chart measure is far off (pitch uniform).
    EXPECT_LT(ks_uniform(ex_z), 0.0115) << "round " << round;
    EXPECT_LT(ks_uniform(ez_z), 0.0115) << "round " << round;
    EXPECT_GT(ks_uniform(ex_z_chart), 0.05) << "round " << round;
    if (round > 0) break;
    for (int level = 0; level < 12; ++level) s.refine(keep_all, 1);
    ASSERT_EQ(s.size(), 4096u);
    ASSERT_LE(s.side()[4], M_PI / 4 + 1e-9);  // pitch in 4 ranges of unequal Haar share
  }
}

}  // namespace
}  // namespace cmg
