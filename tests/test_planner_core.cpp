// Planner building blocks: metric, nearest neighbour, subdivision refine, contact-aware extension.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "models/surface_sampler.h"
#include "planner/contact_extender.h"
#include "planner/metric.h"
#include "planner/nearest_neighbor.h"
#include "planner/rrt_planner.h"
#include "planner/subdivision_sampler.h"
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
  const Eigen::Matrix3d r = random_rotation(rng);
  for (auto& p : pts) p = rotate_config(r, p);
  nn.rebuild(pts);
  EXPECT_EQ(nn.indexed(), 0u);
  check(600);
  EXPECT_EQ(nn.indexed(), nn.size());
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

// A static mesh (96^3 or the given resolution, padding 0.2) and a moving cube 0.1 wide with
// 2000 surface samples.
struct CubeFixture {
  std::shared_ptr<const SdfGrid> grid;
  std::unique_ptr<ClearanceOracle> oracle;
  explicit CubeFixture(const Mesh& obstacles, int resolution = 96) {
    SdfGridConfig c;
    c.resolution = resolution;
    c.padding = 0.2;
    grid = std::make_shared<const SdfGrid>(SdfGrid::build(obstacles, c));
    const Mesh part = test::box_mesh({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
    oracle = std::make_unique<ClearanceOracle>(grid, sample_surface(part, 2000, 5).points);
  }
};

// A large static slab with its top face at z = 0.
struct SlabFixture : CubeFixture {
  SlabFixture() : CubeFixture(test::box_mesh({-0.8, -0.8, -0.4}, {0.8, 0.8, 0.0})) {}
};

// The extension variants every sliding test runs: (retraction, step halvings, clustering).
std::vector<ExtendConfig> extension_variants() {
  std::vector<ExtendConfig> v(6);  // v[0]: the default, Gauss-Newton then Adam
  v[5].retraction = ExtendConfig::Retraction::kGaussNewton;
  v[1].retraction = ExtendConfig::Retraction::kProjection;
  v[2].retraction = ExtendConfig::Retraction::kProjection;
  v[2].step_halvings = 3;
  v[3].retraction = ExtendConfig::Retraction::kAdam;
  // TR-RRT's K-means clusters and Adam retraction with our tangent cone. (With TR-RRT's
  // equality projection as well it slides along the plane but stops at the edge: see
  // SlidesAroundAnEdge.)
  v[4].retraction = ExtendConfig::Retraction::kAdam;
  v[4].clustering = ContactClustering::kKMeans;
  return v;
}

std::string describe(const ExtendConfig& ec) {
  return std::string(to_string(ec.retraction)) + " halvings " + std::to_string(ec.step_halvings) +
         " " + to_string(ec.clustering) + (ec.tangent_cone ? " cone" : " equality");
}

// One extension from `from` to `target` on the slab, steps of 0.01.
std::vector<Config> slide(const StateValidity& sv, ExtendConfig ec, int max_steps,
                          const Config& from, const Config& target, ExtendStats& stats) {
  ec.eta = 0.01;
  ec.max_steps = max_steps;
  std::vector<Config> chain;
  ExtendWorkspace ws;
  ContactExtender(sv, ec).extend(from, target, chain, ws, stats);
  return chain;
}

TEST(ContactExtender, SlidesAlongAPlaneWithoutPenetrating) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  // Resting on the slab (bottom face at z = 0), aiming down-and-sideways into the slab.
  Config from = Config::Zero();
  from[2] = 0.05;
  Config target = from;
  target[0] = 0.4;
  target[2] = -0.3;
  for (const ExtendConfig& ec : extension_variants()) {
    SCOPED_TRACE(describe(ec));
    ExtendStats stats;
    const std::vector<Config> chain = slide(sv, ec, 60, from, target, stats);
    ASSERT_GT(chain.size(), 10u);
    EXPECT_GT(stats.contact_steps, 5u);
    // It slid sideways, stayed in contact and never penetrated beyond delta.
    EXPECT_GT(chain.back()[0], 0.2);
    for (const auto& q : chain) {
      const double c = sv.clearance(q);
      EXPECT_GT(c, -sv.delta()) << q.transpose();
      EXPECT_LT(c, 0.02) << "lost contact at " << q.transpose();
    }
    // A plain straight extension stops at the plane instead.
    ExtendConfig straight = ec;
    straight.contact_aware = false;
    const std::vector<Config> chain2 = slide(sv, straight, 60, from, target, stats);
    EXPECT_LT(chain2.empty() ? 0.0 : chain2.back()[0], 0.05);
  }
}

// Gauss-Newton aims the penetrating samples at retract_target x delta. Against the flat slab the
// distance is linear in the translation, so one step lifts the cube's bottom face to about that
// clearance: slightly short (measured 0.06 delta at every target), most likely because the
// side-face samples just above the bottom edge penetrate less and share the least-squares fit.
// The targets are at least 0.25 delta apart.
TEST(ContactExtender, RetractionLandsAtTheTarget) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  for (const double aim : {0.25, 0.0, 0.6}) {
    SCOPED_TRACE(aim);
    ExtendConfig ec;
    ec.node_margin = 0.5;  // the pose below is 0.8 delta deep: it must be retracted
    ec.retract_target = aim;
    const ContactExtender extender(sv, ec);
    Config q = Config::Zero();
    q[0] = 0.1;
    q[2] = 0.05 - 0.8 * sv.delta();  // bottom face 0.8 delta into the slab
    ASSERT_LT(sv.clearance(q), -0.7 * sv.delta());
    ExtendWorkspace ws;
    ExtendStats stats;
    ASSERT_TRUE(extender.retract(q, ws, stats));
    EXPECT_EQ(stats.retractions, 1u);
    EXPECT_NEAR(sv.clearance(q), aim * sv.delta(), 0.1 * sv.delta());
  }
}

TEST(ContactExtender, SlidesAroundAnEdge) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  // Along the top face toward and over the edge at x = 0.8, target below the slab's side.
  Config from = Config::Zero();
  from[0] = 0.6;
  from[2] = 0.05;
  Config target = from;
  target[0] = 0.9;
  target[2] = -0.3;
  for (const ExtendConfig& ec : extension_variants()) {
    SCOPED_TRACE(describe(ec));
    ExtendStats stats;
    const std::vector<Config> chain = slide(sv, ec, 200, from, target, stats);
    ASSERT_FALSE(chain.empty());
    for (const auto& q : chain) EXPECT_GT(sv.clearance(q), -sv.delta());
    EXPECT_GT(chain.back()[0], 0.84);   // went past the edge
    EXPECT_LT(chain.back()[2], -0.05);  // and down the side
  }
  // The tangent cone is what takes it round. With TR-RRT's equality projection (either
  // clustering) the slide stops where the cube's front reaches the edge (measured x = 0.74-0.75).
  // Our reading: the edge's contact rows lean forward, so projecting onto the tangent space of
  // every contact removes the forward motion too; the cone keeps it (moving on does not push in).
  for (const ContactClustering clustering :
       {ContactClustering::kGreedy, ContactClustering::kKMeans}) {
    ExtendConfig ec;
    ec.retraction = ExtendConfig::Retraction::kAdam;
    ec.clustering = clustering;
    ec.tangent_cone = false;
    SCOPED_TRACE(describe(ec));
    ExtendStats stats;
    const std::vector<Config> chain = slide(sv, ec, 200, from, target, stats);
    ASSERT_FALSE(chain.empty());
    for (const auto& q : chain) EXPECT_GT(sv.clearance(q), -sv.delta());
    EXPECT_LT(chain.back()[0], 0.8);
    EXPECT_GT(chain.back()[2], 0.0);
  }
}

// A cube 0.1 wide between a wall (its whole -y face touches) and a rib 0.03 wide (under a
// third of the +y face touches): centred, each side penetrates 0.0035.
struct RibSlotFixture : CubeFixture {
  RibSlotFixture()
      : CubeFixture(test::merged_mesh(test::box_mesh({-0.3, -0.3, -0.3}, {0.3, -0.0465, 0.3}),
                                      test::box_mesh({-0.015, 0.0465, -0.3}, {0.015, 0.3, 0.3})),
                    128) {}
  /// 0.002 off centre toward the rib: below -0.98 delta, where Gauss-Newton fails.
  static Config off_centre() {
    Config q = Config::Zero();
    q[1] = 0.002;
    return q;
  }
};

TEST(ContactExtender, ProjectionHoldsASlotWhereLeastSquaresIsOutvoted) {
  // From 0.002 off centre toward the rib, least squares weighs the ~3x more wall samples and
  // settles deep in the rib; the projection satisfies every linearized contact and lands inside the
  // 0.98 delta margin.
  const RibSlotFixture f;
  const StateValidity sv(*f.oracle);
  const Config off = RibSlotFixture::off_centre();
  ASSERT_LT(sv.clearance(off), -0.98 * sv.delta());
  ExtendConfig ec;
  ec.retraction = ExtendConfig::Retraction::kGaussNewton;
  ec.node_margin = 0.98;
  ExtendWorkspace ws;
  ExtendStats stats;
  Config q = off;
  EXPECT_FALSE(ContactExtender(sv, ec).retract(q, ws, stats)) << q.transpose();
  ec.retraction = ExtendConfig::Retraction::kProjection;
  q = off;
  ASSERT_TRUE(ContactExtender(sv, ec).retract(q, ws, stats));
  EXPECT_GT(sv.clearance(q), -0.98 * sv.delta()) << q.transpose();
  EXPECT_LT((q - off).norm(), 0.01);  // a small correction, not a jump
}

TEST(ContactExtender, GaussNewtonFallsBackToAdamWhereLeastSquaresIsOutvoted) {
  // The default retraction: where Gauss-Newton is outvoted (it ends 1.33 delta deep, 0.08 away),
  // Adam from the stepped pose pulls every contact toward the surface and lands inside the
  // margin; the result is Adam's own.
  const RibSlotFixture f;
  const StateValidity sv(*f.oracle);
  const Config off = RibSlotFixture::off_centre();
  auto retract = [&](ExtendConfig::Retraction r, Config& q) {
    ExtendConfig ec;
    ec.retraction = r;
    ec.node_margin = 0.98;
    ExtendWorkspace ws;
    ExtendStats stats;
    q = off;
    const bool ok = ContactExtender(sv, ec).retract(q, ws, stats);
    EXPECT_EQ(stats.retractions, 1u);
    EXPECT_EQ(stats.adam_rescues, r == ExtendConfig::Retraction::kGaussNewtonAdam ? 1u : 0u);
    return ok;
  };
  Config gn, adam, both;
  EXPECT_FALSE(retract(ExtendConfig::Retraction::kGaussNewton, gn));
  ASSERT_TRUE(retract(ExtendConfig::Retraction::kAdam, adam));
  ASSERT_TRUE(retract(ExtendConfig::Retraction::kGaussNewtonAdam, both));
  EXPECT_EQ(ExtendConfig{}.retraction, ExtendConfig::Retraction::kGaussNewtonAdam);
  EXPECT_GT(sv.clearance(both), -0.98 * sv.delta()) << both.transpose();
  EXPECT_LT((both - off).norm(), 0.02);
  EXPECT_EQ(both, adam);
}

TEST(ContactExtender, SectionSearchRescuesAFailedRetractionAcrossTheStep) {
  // The slot of ProjectionHoldsASlotWhereLeastSquaresIsOutvoted, where Gauss-Newton fails: the
  // compass search over the cross-section orthogonal to the step (+x, along the slot) finds the
  // centred pose, without moving along the step.
  const RibSlotFixture f;
  const StateValidity sv(*f.oracle);
  const Config off = RibSlotFixture::off_centre();
  ExtendConfig ec;
  ec.retraction = ExtendConfig::Retraction::kGaussNewton;
  ec.node_margin = 0.98;
  ec.section_search = 300;
  const ContactExtender extender(sv, ec);
  ExtendWorkspace ws;
  ExtendStats stats;
  Config q = off;
  EXPECT_FALSE(extender.retract(q, ws, stats));  // no step direction: no search
  EXPECT_EQ(stats.section_searches, 0u);
  Config step = Config::Zero();
  step[0] = 1.0;
  q = off;
  ASSERT_TRUE(extender.retract(q, ws, stats, &step)) << q.transpose();
  EXPECT_EQ(stats.section_searches, 1u);
  EXPECT_EQ(stats.section_rescues, 1u);
  EXPECT_GT(sv.clearance(q), -0.98 * sv.delta()) << q.transpose();
  EXPECT_LT(std::abs(q[0] - off[0]), 1e-3);  // did not undo (or overshoot) the step
  EXPECT_LT((q - off).norm(), 0.01);
  // The contacts it leaves are those of the final pose (the next step projects against them).
  for (const Contact& c : ws.contacts) EXPECT_GT(c.distance, -0.98 * sv.delta());
  // A step across the slot (+y) leaves no room: centring would move along the step.
  step = Config::Zero();
  step[1] = 1.0;
  q = off;
  EXPECT_FALSE(extender.retract(q, ws, stats, &step)) << q.transpose();
  EXPECT_EQ(stats.section_searches, 2u);
  EXPECT_EQ(stats.section_rescues, 1u);
}

TEST(ContactExtender, DeepMarginOpensASlotNarrowerThanTheNodeMargin) {
  // A cube 0.1 wide in a slot 0.093 wide: centred, each side penetrates 0.0035 = 0.7 delta,
  // deeper than the default node margin (0.5 delta) allows, shallower than -delta.
  const Mesh walls = test::merged_mesh(test::box_mesh({-0.8, -0.4, -0.4}, {0.8, -0.0465, 0.4}),
                                       test::box_mesh({-0.8, 0.0465, -0.4}, {0.8, 0.4, 0.4}));
  const CubeFixture f(walls);
  const StateValidity sv(*f.oracle);
  const Config from = Config::Zero();
  ASSERT_NEAR(sv.clearance(from), -0.0035, 3e-4);
  Config target = from;
  target[0] = 0.4;
  ExtendConfig ec;
  ec.max_steps = 60;
  ec.node_margin = 0.5;
  ec.section_search = 0;
  std::vector<Config> chain;
  ExtendWorkspace ws;
  ExtendStats stats;
  ContactExtender(sv, ec).extend(from, target, chain, ws, stats);
  EXPECT_LT(chain.empty() ? 0.0 : chain.back()[0], 0.02);  // no node clears -0.5 delta
  EXPECT_GT(stats.retraction_failures, 0u);
  ec.deep_margin = 0.98;
  ExtendStats deep;
  chain.clear();
  ContactExtender(sv, ec).extend(from, target, chain, ws, deep);
  ASSERT_FALSE(chain.empty());
  EXPECT_GT(chain.back()[0], 0.39);  // slid the whole way
  EXPECT_GT(deep.deep_nodes, 30u);
  for (const auto& q : chain) EXPECT_GT(sv.clearance(q), -0.98 * sv.delta()) << q.transpose();
}

TEST(ContactExtender, ReverseContactsSlideOverAKnifeEdgeTheForwardSamplesMiss) {
  // A long plate resting on a short knife edge 0.01 wide (top at z = 0). The plate's own samples
  // sit at |y| >= 0.04, so none is ever above the edge: only the edge's samples inside the plate
  // (reverse direction) see the contact. Aiming down-and-sideways, the extension needs their
  // rows to slide; without them the first step fails its (two-sided) check and the retraction
  // has nothing to pull on. The edge stays under the plate's flat bottom all the way.
  const Mesh knife = test::box_mesh({-0.02, -0.005, -0.4}, {0.02, 0.005, 0.0});
  const Mesh plate = test::box_mesh({-0.4, -0.15, -0.05}, {0.4, 0.15, 0.05});
  SdfGridConfig c;
  c.resolution = 128;
  c.padding = 0.2;
  const auto knife_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(knife, c));
  const auto plate_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(plate, c));
  std::vector<Eigen::Vector3f> plate_points;
  for (int i = -19; i <= 19; ++i)
    for (float y : {-0.14f, -0.1f, -0.07f, -0.04f, 0.04f, 0.07f, 0.1f, 0.14f})
      for (float z : {-0.05f, 0.05f}) plate_points.emplace_back(0.02f * i, y, z);
  const ClearanceOracle oracle(knife_sdf, plate_points, OracleConfig{}, plate_sdf,
                               sample_surface(knife, 20000, 9).points);
  const StateValidity sv(oracle);
  Config from = Config::Zero();
  from[2] = 0.051;  // the plate's bottom face just above the edge
  ASSERT_GT(sv.clearance(from), 0.0);
  Config target = from;
  target[0] = 0.3;
  target[2] = -0.3;
  ExtendConfig ec;
  ec.max_steps = 80;
  ec.section_search = 0;  // no derivative-free fallback: the rows alone must do it
  ec.reverse_contacts = false;
  std::vector<Config> chain;
  ExtendWorkspace ws;
  ExtendStats blind;
  ContactExtender(sv, ec).extend(from, target, chain, ws, blind);
  EXPECT_LT(chain.empty() ? 0.0 : chain.back()[0], 0.05);
  ec.reverse_contacts = true;
  ExtendStats seeing;
  chain.clear();
  ContactExtender(sv, ec).extend(from, target, chain, ws, seeing);
  ASSERT_FALSE(chain.empty());
  EXPECT_GT(chain.back()[0], 0.25) << chain.size() << " nodes, last " << chain.back().transpose();
  EXPECT_GT(seeing.contact_steps, 10u);
  for (const auto& q : chain) {
    EXPECT_GT(sv.clearance(q), -ec.node_margin * sv.delta()) << q.transpose();
    EXPECT_LT(sv.clearance(q), 0.02) << "lost contact at " << q.transpose();
  }
}

TEST(StateValidity, CertifiedEdgesNeverCrossTheSlab) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  std::mt19937_64 rng(9);
  int accepted = 0;
  for (int n = 0; n < 300; ++n) {
    Config a = Config::Zero(), b = Config::Zero();
    a[0] = uniform01(rng) - 0.5;
    b[0] = uniform01(rng) - 0.5;
    a[2] = 0.06 + 0.1 * uniform01(rng);
    b[2] = 0.06 + 0.1 * uniform01(rng);
    for (int i = 3; i < 6; ++i) {
      a[i] = uniform01(rng) - 0.5;
      b[i] = uniform01(rng) - 0.5;
    }
    if (!sv.valid(a) || !sv.valid(b)) continue;
    if (!sv.edge_valid(a, b)) continue;
    ++accepted;
    for (int s = 0; s <= 200; ++s)
      EXPECT_GT(sv.clearance(interpolate(a, b, s / 200.0)), -sv.delta());
  }
  EXPECT_GT(accepted, 30);
  // Through the slab: rejected.
  Config a = Config::Zero(), b = Config::Zero();
  a[2] = 0.2;
  b[2] = -0.6;
  EXPECT_FALSE(sv.edge_valid(a, b));
}

// An extension certifies its steps in a chain, each edge starting where the last one ended; the
// oracle then reads the cluster values at the shared end instead of evaluating them again. The
// answers must be those of edges certified on their own (an unrelated edge in between empties the
// reuse), near contact where some edges fail and some pass.
TEST(StateValidity, ChainedEdgesReuseEndValuesWithTheSameAnswers) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  std::mt19937_64 rng(17);
  std::vector<Config> chain(1, Config::Zero());
  chain[0][2] = 0.05;
  for (int k = 0; k < 400; ++k) {
    Config q = chain.back();
    q[0] += 0.004 * (uniform01(rng) - 0.3);
    q[1] += 0.004 * (uniform01(rng) - 0.5);
    q[2] = 0.05 + sv.delta() * (2.4 * uniform01(rng) - 0.8);  // from 0.8 delta deep to 1.6 above
    for (int i = 3; i < 6; ++i) q[i] += 0.01 * (uniform01(rng) - 0.5);
    chain.push_back(q);
  }
  Config far_a = Config::Zero(), far_b = Config::Zero();
  far_a[2] = far_b[2] = 0.5;
  far_b[0] = 0.01;
  std::vector<char> chained, alone;
  OracleCounters chained_work, alone_work;
  auto certify = [&](const Config& a, const Config& b, OracleCounters& work) {
    const OracleCounters before = oracle_counters();
    const bool ok = sv.edge_valid(a, b);
    work.points += oracle_counters().points - before.points;
    work.reused_points += oracle_counters().reused_points - before.reused_points;
    return ok;
  };
  for (std::size_t k = 0; k + 1 < chain.size(); ++k)
    chained.push_back(certify(chain[k], chain[k + 1], chained_work));
  for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
    ASSERT_TRUE(sv.edge_valid(far_a, far_b));
    alone.push_back(certify(chain[k], chain[k + 1], alone_work));
  }
  EXPECT_EQ(chained, alone);
  // As in an extension: the contact band at each new node, then its edge; the edge reads the
  // band's values at its end.
  std::vector<char> banded;
  OracleCounters banded_work;
  std::vector<Contact> contacts;
  for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
    sv.oracle_samples_below(chain[k + 1], sv.delta(), contacts, true);
    banded.push_back(certify(chain[k], chain[k + 1], banded_work));
  }
  EXPECT_EQ(banded, alone);
  EXPECT_EQ(banded_work.points, alone_work.points);
  EXPECT_GT(banded_work.reused_points, chained_work.reused_points);
  const auto passed = std::count(chained.begin(), chained.end(), 1);
  EXPECT_GT(passed, 50);
  EXPECT_LT(passed, 350);
  // Reused values count as points, so both read the same number; measured: 0.40 of the chained
  // edges' values are reused (284 of the 400 edges pass).
  EXPECT_EQ(chained_work.points, alone_work.points);
  EXPECT_EQ(alone_work.reused_points, 0u);
  EXPECT_GT(chained_work.reused_points, 0.3 * chained_work.points)
      << chained_work.reused_points << " of " << chained_work.points;
}

}  // namespace
}  // namespace cmg
