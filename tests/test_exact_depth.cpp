// planner/geometry/exact_depth.h, the reference the analysis tools compare F(q) against: its
// shortcuts (only points near the grid's minimum, only nearby triangles, signs from the farthest
// point down) must give the brute-force minimum over the same dense points, and known depths on
// boxes.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>

#include "models/surface_sampler.h"
#include "planner/geometry/exact_depth.h"
#include "planner/geometry/sdf_grid.h"
#include "planner/postprocess/exact_repair.h"
#include "test_helpers.h"

namespace cmg {
namespace {

PreparedProblem two_boxes(int resolution = 64) {
  PreparedProblem pp;
  pp.normalized.static_part = test::box_mesh({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
  pp.normalized.moving_part = test::box_mesh({-0.1, -0.05, -0.05}, {0.1, 0.05, 0.05});
  SdfGridConfig c;
  c.resolution = resolution;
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

const std::vector<Eigen::Vector3d>& two_boxes_moving_vertices() {
  static const Mesh m = test::box_mesh({-0.1, -0.05, -0.05}, {0.1, 0.05, 0.05});
  return m.vertices;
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
  // A NaN pose reads nothing (and must not upset the ordering of the point groups).
  q.setConstant(NAN);
  EXPECT_FALSE(std::isfinite(exact_depth(pp, d, q).depth));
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

// A random pose of the moving box at the static box's +x face: inside it with its farthest vertex
// `offset` beyond the face, or (`outside`) beyond it with its nearest vertex `offset` from the face
// (negative: that vertex is inside).
Config near_face(std::mt19937_64& rng, double max_angle, double offset, bool outside = false) {
  std::uniform_real_distribution<double> angle(-max_angle, max_angle);
  Config q;
  q << 0.0, 0.1 * angle(rng), 0.1 * angle(rng), angle(rng), angle(rng), angle(rng);
  const Eigen::Isometry3d t = config_to_isometry(q);
  double far = -INFINITY, near = INFINITY;
  for (const auto& p : two_boxes_moving_vertices()) {
    far = std::max(far, (t.linear() * p).x());
    near = std::min(near, (t.linear() * p).x());
  }
  q[0] = outside ? 0.3 - near + offset : 0.3 - far + offset;
  return q;
}

class LowReadings : public ::testing::TestWithParam<int> {};

// Also at the planner's 100,000 area samples, whose clusters are small.
INSTANTIATE_TEST_SUITE_P(ExactDepth, LowReadings, ::testing::Values(3000, 100000));

TEST_P(LowReadings, EqualAFullScanOfEveryPoint) {
  const PreparedProblem pp = two_boxes();
  const DensePoints d = dense_points(pp, GetParam());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> offset(-0.01, 0.02);
  int nonempty = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Config q = near_face(rng, 0.6, offset(rng));
    const Eigen::Isometry3d t = config_to_isometry(q), inv = t.inverse();
    // Every point's value, as exact_depth computed them before the clusters.
    std::vector<float> gm, gf;
    for (const auto& p : d.moving) gm.push_back(pp.static_sdf->value((t * p).cast<float>()));
    for (const auto& p : d.fixed) gf.push_back(pp.moving_sdf->value((inv * p).cast<float>()));
    float full_lowest = INFINITY;
    for (float g : gm) full_lowest = std::min(full_lowest, g);
    for (float g : gf) full_lowest = std::min(full_lowest, g);
    for (const float limit : {NAN, -0.002f, 0.004f}) {
      const float window = 0.0025f;
      const float cut = std::isnan(limit) ? full_lowest + window : limit;
      std::vector<std::pair<bool, std::uint32_t>> expected;
      for (std::uint32_t i = 0; i < gm.size(); ++i)
        if (gm[i] < cut) expected.push_back({true, i});
      for (std::uint32_t i = 0; i < gf.size(); ++i)
        if (gf[i] < cut) expected.push_back({false, i});
      float lowest = INFINITY;
      const std::vector<GridReading> got = low_readings(pp, d, q, limit, window, lowest);
      ASSERT_EQ(got.size(), expected.size()) << "trial " << trial << " limit " << limit;
      for (std::size_t k = 0; k < got.size(); ++k) {
        EXPECT_EQ(got[k].moving, expected[k].first);
        EXPECT_EQ(got[k].index, expected[k].second);
        EXPECT_EQ(got[k].grid, got[k].moving ? gm[got[k].index] : gf[got[k].index]);
      }
      if (!got.empty()) {
        EXPECT_EQ(lowest, full_lowest);
        ++nonempty;
      }
    }
  }
  EXPECT_GT(nonempty, 20);  // the cuts do select points (and skip clusters: see the cluster count)
  EXPECT_GT(d.moving_clusters.clusters.size(), 50u);
}

// At the default window the points at the surface (exact distance and reading both small) are the
// ones the reading cannot sign: they go through the gradient step, checked here against the
// winding number of every dense point.
TEST(ExactDepth, SurfaceContactsEqualBruteForceAtTheDefaultWindow) {
  const PreparedProblem pp = two_boxes(128);
  const DensePoints d = dense_points(pp, 1500);
  ASSERT_TRUE(d.static_closed && d.moving_closed);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> offset(-0.0015, 0.0004);
  for (int trial = 0; trial < 16; ++trial) {
    const Config q = near_face(rng, 0.05, offset(rng), true);
    EXPECT_NEAR(exact_depth(pp, d, q).depth, brute_min(pp, d, q), 1e-12) << "trial " << trial;
  }
}

// The signed distance of one dense point (its part's frame) to the other part at q, brute force.
double point_distance(const PreparedProblem& pp, const ExactContact& c, const Config& q) {
  const Eigen::Isometry3d t = config_to_isometry(q);
  return c.moving_point
             ? test::brute_signed_distance(pp.normalized.static_part, t * c.point)
             : test::brute_signed_distance(pp.normalized.moving_part, t.inverse() * c.point);
}

TEST(ExactDepth, ContactRowsMatchFiniteDifferences) {
  const PreparedProblem pp = two_boxes();
  const DensePoints d = dense_points(pp, 8000);
  // Face overlap 0.004 with a small turn: moving points inside the static box and static points
  // inside the moving one; rows against central differences of each point's exact distance.
  Config q;
  q << 0.396, 0.01, -0.005, 0.02, -0.03, 0.04;
  const std::vector<ExactContact> contacts = exact_contacts(pp, d, q, -0.002);
  int moving = 0, fixed = 0, checked = 0, exact = 0;
  for (const ExactContact& c : contacts) {
    EXPECT_LT(c.depth, -0.002);
    EXPECT_NEAR(c.depth, point_distance(pp, c, q), 1e-9);
    (c.moving_point ? moving : fixed)++;
    Config fd;
    for (int a = 0; a < 6; ++a) {
      Config hi = q, lo = q;
      hi[a] += 1e-6;
      lo[a] -= 1e-6;
      fd[a] = (point_distance(pp, c, hi) - point_distance(pp, c, lo)) / 2e-6;
    }
    if (std::abs(fd.head<3>().norm() - 1.0) > 1e-3) continue;  // at a kink of the exact distance
    ++checked;
    // Within a grid cell of another face the grid's gradient blends the two faces' normals: still
    // a separating direction, but not the exact gradient.
    EXPECT_GT(c.row.dot(fd), 0.5) << "row " << c.row.transpose() << "\nfd  " << fd.transpose();
    exact += (c.row - fd).norm() < 0.05;
  }
  EXPECT_GT(exact, 0.9 * checked);
  EXPECT_GT(moving, 10);
  EXPECT_GT(fixed, 10);
  EXPECT_GT(checked, 20);
}

// The planner's oracle over the problem's grids, both directions, 3,000 samples per part.
void add_oracle(PreparedProblem& pp) {
  pp.oracle = std::make_unique<ClearanceOracle>(
      pp.static_sdf, sample_surface(pp.normalized.moving_part, 3000, 1).points, OracleConfig{},
      pp.moving_sdf, sample_surface(pp.normalized.static_part, 3000, 2).points);
}

TEST(ExactRepair, LiftsAPoseBeyondTheTargetAndKeepsItsEdgesValid) {
  PreparedProblem pp = two_boxes();
  add_oracle(pp);
  const StateValidity sv(*pp.oracle);
  const double delta = sv.delta();
  // Apart, then the moving box's -x face 0.96 delta inside the +x face, then apart again.
  Config a, b, c;
  a << 0.42, 0.0, 0.0, 0.0, 0.0, 0.0;
  b << 0.4 - 0.96 * delta, 0.02, 0.0, 0.0, 0.0, 0.0;
  c << 0.42, 0.04, 0.0, 0.0, 0.0, 0.0;
  ASSERT_TRUE(sv.edge_valid(a, b) && sv.edge_valid(b, c));
  ExactRepairConfig rc;
  rc.measure.area_samples = 5000;
  rc.max_edge = 0.0;  // no splits of these long edges (tested at the end of LiftsAPose...)
  const DensePoints check =
      dense_points(pp, rc.measure.area_samples);  // not the repair's own points
  ASSERT_LT(exact_depth(pp, check, b).depth, -0.95 * delta);
  std::vector<Config> path{a, b, c};
  // A target beyond the pose's depth flags nothing.
  rc.target = 0.99;
  ExactRepairStats s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.poses_checked, 1u);
  EXPECT_EQ(s.flagged, 0u);
  EXPECT_EQ(path[1], b);
  rc.target = 0.9;
  s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.flagged, 1u);
  ASSERT_EQ(s.repaired, 1u);
  EXPECT_LT(s.worst_before, -0.95 * delta);
  EXPECT_GT(s.worst_after, -0.9 * delta);
  EXPECT_GT(exact_depth(pp, check, path[1]).depth, -0.9 * delta);
  EXPECT_LT((path[1] - b).norm(), 0.01);  // a small correction
  EXPECT_EQ(path[0], a);
  EXPECT_EQ(path[2], c);
  EXPECT_TRUE(sv.edge_valid(path[0], path[1]) && sv.edge_valid(path[1], path[2]));
  EXPECT_EQ(s.unconverged + s.edges_rejected, 0u);
  // Without corrections the pose stays where it was, counted as unconverged.
  path = {a, b, c};
  rc.iterations = 0;
  s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.flagged, 1u);
  EXPECT_EQ(s.repaired, 0u);
  EXPECT_EQ(s.unconverged, 1u);
  EXPECT_EQ(path[1], b);
  // At an output resolution of 0.01 the scans split the 0.02-0.03 long edges into pieces no
  // longer than that (the inserted poses lie on the edges, none needs repair).
  path = {a, b, c};
  rc.iterations = 32;
  rc.max_edge = 0.01;
  s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.repaired, 1u);
  EXPECT_GE(s.resolution_inserted, 4u);
  EXPECT_EQ(path.size(), 3 + s.resolution_inserted + s.midpoints_inserted);
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    EXPECT_LE(sv.displacement(path[i], path[i + 1]), rc.max_edge) << "edge " << i;
  EXPECT_EQ(path.front(), a);
  EXPECT_EQ(path.back(), c);
}

// A raised stop flag (Ctrl-C) starts no pose: the path stays as it was, and both the repair and
// the exact check say they were interrupted.
TEST(ExactRepair, AStopFlagLeavesThePathAndIsReported) {
  PreparedProblem pp = two_boxes();
  add_oracle(pp);
  const StateValidity sv(*pp.oracle);
  const double delta = sv.delta();
  Config a, b, c;  // as in LiftsAPose...: b is 0.96 delta deep
  a << 0.42, 0.0, 0.0, 0.0, 0.0, 0.0;
  b << 0.4 - 0.96 * delta, 0.02, 0.0, 0.0, 0.0, 0.0;
  c << 0.42, 0.04, 0.0, 0.0, 0.0, 0.0;
  ExactRepairConfig rc;
  rc.measure.area_samples = 5000;
  const std::vector<Config> before{a, b, c};
  std::vector<Config> path = before;
  const std::atomic<bool> stop{true};
  ExactRepairStats s = repair_exact_depth(pp, sv, path, rc, 2, &stop);
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.repaired, 0u);
  EXPECT_EQ(path, before);
  const std::atomic<bool> go{false};
  s = repair_exact_depth(pp, sv, path, rc, 2, &go);
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(s.repaired, 1u);
  const std::vector<Pose> poses{config_to_pose(a), config_to_pose(b), config_to_pose(c)};
  EXPECT_TRUE(exact_path_check(pp, poses, rc.measure, 2, &stop).interrupted);
  const ExactPathCheck ec = exact_path_check(pp, poses, rc.measure, 2, &go);
  EXPECT_FALSE(ec.interrupted);
  EXPECT_EQ(ec.poses_checked, 1u);
}

// A pose that cannot get above the target is still moved to the shallowest pose the corrections
// reach (counted as improved), rather than left where it was: the moving box (0.2 long in x) in a
// slot 1.85 delta too narrow for it, off-centre so one wall is 1.3 delta deep. No pose is within
// 0.9 delta of both walls; the centre is 0.925 delta from each. (The capped corrections of the
// infeasible QP get to 0.97 delta.)
TEST(ExactRepair, MovesAnUnrepairablePoseToTheShallowestCorrection) {
  const double delta = OracleConfig{}.delta;
  const double inner = 0.1 - 0.925 * delta;  // the walls' inner faces at x = +-inner
  PreparedProblem pp;
  pp.normalized.static_part =
      test::merged_mesh(test::box_mesh({-0.3, -0.3, -0.3}, {-inner, 0.3, 0.3}),
                        test::box_mesh({inner, -0.3, -0.3}, {0.3, 0.3, 0.3}));
  pp.normalized.moving_part = test::box_mesh({-0.1, -0.05, -0.05}, {0.1, 0.05, 0.05});
  SdfGridConfig gc;
  gc.resolution = 96;
  gc.padding = 0.1;
  pp.static_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(pp.normalized.static_part, gc));
  pp.moving_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(pp.normalized.moving_part, gc));
  add_oracle(pp);
  const StateValidity sv(*pp.oracle);
  Config a, b, c;
  a << 0.0, -0.02, 0.0, 0.0, 0.0, 0.0;
  b << -0.375 * delta, 0.0, 0.0, 0.0, 0.0, 0.0;
  c << 0.0, 0.02, 0.0, 0.0, 0.0, 0.0;
  ExactRepairConfig rc;
  rc.measure.area_samples = 5000;
  rc.max_edge = 0.0;       // these edges are 0.02-0.5 long: no splits (but see the end of Lifts...)
  rc.midpoint_rounds = 0;  // the midpoints in the slot are as deep: InsertsTheDeepMidpointOfAnEdge
  const DensePoints check = dense_points(pp, rc.measure.area_samples);
  const double depth_b = exact_depth(pp, check, b).depth;
  ASSERT_LT(depth_b, -1.25 * delta);
  std::vector<Config> path{a, b, c};
  const ExactRepairStats s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.flagged, 1u);
  EXPECT_EQ(s.repaired, 0u);
  ASSERT_EQ(s.improved, 1u);
  const double moved = exact_depth(pp, check, path[1]).depth;
  EXPECT_GT(moved, depth_b + 0.25 * delta);  // 1.3 -> 0.97 delta
  EXPECT_LT(moved, -0.9 * delta);            // the target is out of reach
  EXPECT_TRUE(sv.edge_valid(path[0], path[1]) && sv.edge_valid(path[1], path[2]));
  EXPECT_EQ(path[0], a);
  EXPECT_EQ(path[2], c);
}
// The middle of an edge can be deeper than both its ends: b on the static box's +x face and c on
// its +y face, turned a quarter about z, both 0.8 delta deep (below the 0.9 target); the straight
// edge between them cuts through the corner. The edge scan finds its midpoint below the limit and
// inserts it between b and c (here far too deep to repair with valid edges, so it stays on the
// segment); a second round inserts what the scans of the two new edges find.
TEST(ExactRepair, InsertsTheDeepMidpointOfAnEdge) {
  PreparedProblem pp = two_boxes();
  add_oracle(pp);
  const StateValidity sv(*pp.oracle);
  const double delta = sv.delta();
  Config a, b, c;
  a << 0.6, 0.2, 0.0, 0.0, 0.0, 0.0;
  b << 0.4 - 0.8 * delta, 0.2, 0.0, 0.0, 0.0, 0.0;
  c << 0.2, 0.4 - 0.8 * delta, 0.0, 0.0, 0.0, 1.5707963267948966;
  ExactRepairConfig rc;
  rc.measure.area_samples = 5000;
  rc.max_edge = 0.0;  // no splits of these long edges (tested at the end of LiftsAPose...)
  const DensePoints check = dense_points(pp, rc.measure.area_samples);
  ASSERT_GT(exact_depth(pp, check, b).depth, -0.85 * delta);
  ASSERT_GT(exact_depth(pp, check, c).depth, -0.85 * delta);
  const Config mid = interpolate(b, c, 0.5);
  ASSERT_LT(exact_depth(pp, check, mid).depth, -delta);
  std::vector<Config> path{a, b, c};
  rc.midpoint_rounds = 1;
  ExactRepairStats s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.flagged, 0u);
  EXPECT_EQ(s.midpoints_inserted, 1u);
  EXPECT_EQ(s.midpoints_repaired, 0u);
  ASSERT_EQ(path.size(), 4u);
  EXPECT_EQ(path[1], b);
  EXPECT_EQ(path[2], mid);
  EXPECT_EQ(path[3], c);
  EXPECT_LT(s.worst_before, -delta);
  // The last scan leaves both halves uncertified: their ends include the deep midpoint.
  EXPECT_EQ(s.edges_uncertified, 2u);
  EXPECT_LT(s.edge_bound, -delta);
  path = {a, b, c};
  rc.midpoint_rounds = 2;
  s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_GE(s.midpoints_inserted, 3u);
  ASSERT_EQ(path.size(), 3 + s.midpoints_inserted);
  EXPECT_NE(std::find(path.begin(), path.end(), mid), path.end());
  // Scan only: nothing inserted, the corner edge reported.
  path = {a, b, c};
  rc.midpoint_rounds = 0;
  s = repair_exact_depth(pp, sv, path, rc, 2);
  EXPECT_EQ(s.midpoints_inserted, 0u);
  EXPECT_EQ(path.size(), 3u);
  EXPECT_EQ(s.edges_uncertified, 1u);
  EXPECT_LT(s.edge_bound, -delta);
}

// Oracle test of the edge certificate: edges from the static box's +x face to its +y face across
// the corner of the configuration obstacle (unturned: depth min(0.4 - x, 0.35 - y) inside), ends
// 0.5-0.85 delta deep (not flagged) and 0.6-1.8 delta from the corner, so some dip beyond delta in
// the middle and some do not. Scans only (no insertion); an edge the scan certifies has no
// interpolant, of 400, deeper than edge_limit x delta on the repair's own points (seed 201), and
// an edge that has one is reported.
TEST(ExactRepair, CertifiedEdgesHoldAtEveryInterpolant) {
  PreparedProblem pp = two_boxes();
  add_oracle(pp);
  const StateValidity sv(*pp.oracle);
  const double delta = sv.delta();
  ExactRepairConfig rc;
  rc.measure.area_samples = 5000;
  rc.max_edge = 0.0;  // no splits of these long edges (tested at the end of LiftsAPose...)
  rc.midpoint_rounds = 0;
  const DensePoints own = dense_points(pp, rc.measure.area_samples, 201);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> end_depth(0.5, 0.85), corner(0.6, 1.8);
  int certified = 0, reported = 0, beyond = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const double ua = end_depth(rng), ra = corner(rng), ub = end_depth(rng), rb = corner(rng);
    Config p0, a, b, p3;
    p0 << 0.4 + 2.0 * delta, 0.35 - ra * delta, 0.0, 0.0, 0.0, 0.0;
    a << 0.4 - ua * delta, 0.35 - ra * delta, 0.0, 0.0, 0.0, 0.0;
    b << 0.4 - rb * delta, 0.35 - ub * delta, 0.0, 0.0, 0.0, 0.0;
    p3 << 0.4 - rb * delta, 0.35 + 2.0 * delta, 0.0, 0.0, 0.0, 0.0;
    std::vector<Config> path{p0, a, b, p3};
    const ExactRepairStats s = repair_exact_depth(pp, sv, path, rc, 2);
    ASSERT_EQ(s.poses_checked, 2u) << "trial " << trial;
    ASSERT_EQ(s.flagged, 0u) << "trial " << trial;
    EXPECT_EQ(path.size(), 4u);
    double lowest = INFINITY;
    for (int k = 0; k <= 400; ++k)
      lowest = std::min(lowest, exact_depth(pp, own, interpolate(a, b, k / 400.0)).depth);
    if (s.edges_uncertified == 0) {
      ++certified;
      EXPECT_GE(lowest, -rc.edge_limit * delta) << "trial " << trial << " certified wrongly";
    } else {
      ++reported;
      EXPECT_LT(s.edge_bound, -rc.edge_limit * delta);
    }
    if (lowest < -delta) {
      EXPECT_GT(s.edges_uncertified, 0u) << "trial " << trial;
    }
    // The deepest interpolant the scan reports is one of the edge's points (bisection: t = j /
    // 64 at most 6 levels deep, all among these 512), so it is never deeper than the edge's
    // deepest, and a report beyond delta is a real point beyond delta.
    double lowest_dyadic = INFINITY;
    for (int k = 0; k <= 512; ++k)
      lowest_dyadic =
          std::min(lowest_dyadic, exact_depth(pp, own, interpolate(a, b, k / 512.0)).depth);
    if (s.edges_uncertified > 0) {
      ASSERT_TRUE(std::isfinite(s.deepest_interpolant)) << "trial " << trial;
      EXPECT_GE(s.deepest_interpolant, lowest_dyadic - 1e-12) << "trial " << trial;
      // ... and never shallower than the bound of a span it ends (|d0 - d1| <= L).
      EXPECT_GE(s.deepest_interpolant, s.edge_bound - 1e-12) << "trial " << trial;
    }
    if (s.deepest_interpolant < -delta) ++beyond;
  }
  // Both verdicts occur, so neither half of the check is vacuous; some edges are reported
  // beyond delta between their poses.
  EXPECT_GE(certified, 4);
  EXPECT_GE(reported, 4);
  EXPECT_GE(beyond, 2);
}
// Oracle test of the compass lift: the moving box's -x face 1.3 delta inside the static box's +x
// face (depth 0.4 - x there). The search climbs above the limit by moving out along +x, returns
// the depth of the pose it leaves, and honours the grid floor and the move bound.
TEST(ExactRepair, CompassLiftClimbsOutOfAFaceAndHonoursItsBounds) {
  PreparedProblem pp = two_boxes();
  add_oracle(pp);
  const StateValidity sv(*pp.oracle);
  const double delta = sv.delta();
  const DensePoints dense = dense_points(pp, 5000, 201);
  Config q;
  q << 0.4 - 1.3 * delta, 0.02, 0.0, 0.0, 0.0, 0.0;
  const double d0 = exact_depth(pp, dense, q).depth;
  ASSERT_LT(d0, -1.25 * delta);
  const double limit = -0.5 * delta, no_floor = -INFINITY;
  Config lifted = q;
  const double d = lift_exact_depth(pp, sv, dense, lifted, d0, limit, 200, no_floor, 0.0, q);
  EXPECT_GT(d, limit);
  EXPECT_EQ(d, exact_depth(pp, dense, lifted).depth);
  EXPECT_GT(lifted[0], q[0]);
  // Steps of 2 delta halved: it stops at the first pose above the limit, within 2 delta.
  EXPECT_LE(sv.displacement(q, lifted), 2.0 * delta * (1 + 1e-9));
  // A floor no pose within the steps reaches on the grid: nothing is evaluated, q stays.
  Config held = q;
  EXPECT_EQ(lift_exact_depth(pp, sv, dense, held, d0, limit, 200, 5.0 * delta, 0.0, q), d0);
  EXPECT_EQ(held, q);
  // A move bound: the pose improves but stays within it, below the limit.
  Config bounded = q;
  const double db =
      lift_exact_depth(pp, sv, dense, bounded, d0, limit, 200, no_floor, 0.3 * delta, q);
  EXPECT_GT(db, d0 + 0.1 * delta);
  EXPECT_LT(db, limit);
  EXPECT_LE(sv.displacement(q, bounded), 0.3 * delta);
}
}  // namespace
}  // namespace cmg
