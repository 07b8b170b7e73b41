// sim::PointDepth against exact geometry (a box pushed into a box: the depth is the overlap), the
// premise of the replay's piece-depth review (two crossing bars: the pieces' separating translation
// is twice the deepest point's depth), and the review inside replay_path: such a pose gets a
// warning, not a failure (a path pushed into a wall still fails: tests/test_sim_replay.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "models/error.h"
#include "models/problem.h"
#include "sim/convex_hull.h"
#include "sim/fcl_check.h"
#include "sim/point_depth.h"
#include "sim/replay.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Eigen::Vector3d;

Eigen::Isometry3d shifted(const Vector3d& t) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.translation() = t;
  return x;
}

bool mentions(const std::vector<std::string>& lines, const std::string& a, const std::string& b) {
  for (const auto& l : lines)
    if (l.find(a) != std::string::npos && l.find(b) != std::string::npos) return true;
  return false;
}

TEST(SimPointDepth, BoxPushedIntoABoxReadsTheOverlap) {
  const Mesh big = test::box_mesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  const Mesh small = test::box_mesh({-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1});
  const sim::PointDepth depth(big, small, {20000, 3});
  EXPECT_EQ(depth.points(), 2u * 20000 + 16);
  // The small box's face enters the big one's top face: its 4 vertices (and the area samples on
  // the face) are `overlap` deep; nothing is deeper.
  for (double overlap : {0.002, 0.01, 0.05}) {
    const sim::PointDepthResult r = depth.at(shifted({0.13, -0.2, 0.6 - overlap}));
    // 1e-7: the area samples are floats.
    EXPECT_NEAR(r.clearance, -overlap, 1e-7) << overlap;
    EXPECT_TRUE(r.moving_point);
    EXPECT_NEAR(r.world.z(), 0.5 - overlap, 1e-7);
  }
  // Above the big box: no point is inside the other's bounding box, none is looked at.
  EXPECT_EQ(depth.at(shifted({0, 0, 0.7})).clearance, std::numeric_limits<double>::infinity());
  // Resting on the top face: the points on the shared plane read 0.
  EXPECT_NEAR(depth.at(shifted({0, 0, 0.6})).clearance, 0.0, 1e-7);
  // A turned box centred on the face: its lowest vertex (0.14 down) is the deepest point; the big
  // box's face points inside the small one are at most 0.1 from its faces.
  const Eigen::Isometry3d turned = shifted({0, 0, 0.5}) *
                                   Eigen::AngleAxisd(0.3, Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(0.2, Vector3d::UnitY());
  double lowest = 1e9;
  for (const auto& v : small.vertices) lowest = std::min(lowest, (turned * v).z());
  const sim::PointDepthResult r = depth.at(turned);
  EXPECT_NEAR(r.clearance, lowest - 0.5, 1e-7);
  EXPECT_LT(r.clearance, -0.12);
  EXPECT_TRUE(r.moving_point);
  EXPECT_THROW(sim::PointDepth(big, small, {0, 1}), InputError);
}

// The branch and bound against every point: random poses of a torus around and through a
// rod (deep, shallow and apart), the same deepest value and point.
TEST(SimPointDepth, BranchAndBoundEqualsBruteForce) {
  const Mesh rod = test::box_mesh({-0.06, -0.06, -1.0}, {0.06, 0.06, 1.0});
  const Mesh ring = test::torus_mesh(0.3, 0.08);
  const sim::PointDepth depth(rod, ring, {20000, 7});
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inside = 0, apart = 0;
  for (int k = 0; k < 60; ++k) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(3.2 * u(rng), Vector3d(u(rng), u(rng), u(rng)).normalized())
                        .toRotationMatrix();
    pose.translation() = Vector3d(0.3 * u(rng), 0.3 * u(rng), 0.5 * u(rng));
    const sim::PointDepthResult a = depth.at(pose), b = depth.brute_force(pose, 2);
    ASSERT_EQ(a.clearance, b.clearance) << "pose " << k;
    EXPECT_EQ(a.moving_point, b.moving_point) << "pose " << k;
    EXPECT_EQ(a.world, b.world) << "pose " << k;
    inside += a.clearance < 0;
    apart += a.clearance > 0;
  }
  EXPECT_GT(inside, 10);  // both kinds of pose were drawn
  EXPECT_GT(apart, 5);
  // Far away: no point lies in the other part's box, so there is no depth at all.
  const sim::PointDepthResult far = depth.at(shifted({5, 0, 0}));
  EXPECT_EQ(far.clearance, depth.brute_force(shifted({5, 0, 0}), 2).clearance);
  EXPECT_EQ(far.clearance, std::numeric_limits<double>::infinity());
}

// Bar A along x, bar B along y, both w wide and w tall; B is lifted by 0.1 w, so they overlap in
// a w x w x 0.9 w block. Separating translation: 0.9 w (lift B); the deepest surface point: the
// middle of B's side face, which lies on A's mid-plane, w / 2 from A's surface.
struct CrossingBars {
  static constexpr double w = 0.01;
  Mesh a = test::box_mesh({-1, -w / 2, 0}, {1, w / 2, w});
  Mesh b = test::box_mesh({-w / 2, -1, 0.1 * w}, {w / 2, 1, 1.1 * w});
};

TEST(SimPointDepth, CrossingPiecesOverlapDeeperThanAnyPoint) {
  const CrossingBars bars;
  const auto hull = [](const Mesh& m) { return *sim::convex_hull(m.vertices); };
  const sim::FclChecker fcl(bars.a, bars.b, {hull(bars.a)}, {hull(bars.b)});
  const sim::FclResult f = fcl.check(Eigen::Isometry3d::Identity());
  ASSERT_TRUE(f.overlapping);
  EXPECT_NEAR(f.value, -0.9 * bars.w, 1e-6);
  // 100k samples on 0.08 of bar area (one per 0.0009^2): the nearest to the w / 2 peak of the
  // pyramid-shaped depth on B's side face is within about 0.1 w of it.
  const sim::PointDepth depth(bars.a, bars.b, {100000, 5});
  const double d = -depth.at(Eigen::Isometry3d::Identity()).clearance;
  EXPECT_LE(d, 0.5 * bars.w + 1e-7);
  EXPECT_GT(d, 0.4 * bars.w);
  EXPECT_GT(-f.value, 1.75 * d);
}

struct BarsProblem {
  PreparedProblem prepared;
  double scale;
};

// The crossing bars as a problem whose delta lies between the point depth and the piece depth.
const BarsProblem& bars_problem() {
  static const BarsProblem p = [] {
    const CrossingBars bars;
    Problem pr;
    pr.name = "crossing_bars";
    pr.static_mesh = bars.a;
    pr.moving_mesh = bars.b;
    pr.goal.position = {0, 0, 0.5};
    const double s = normalize(pr).normalization.scale;
    SetupConfig setup;
    setup.sdf.resolution = 64;
    setup.samples = 2000;
    setup.oracle.delta = 0.7 * bars.w * s;  // 0.5 w s < delta < 0.9 w s
    return BarsProblem{prepare_problem(pr, setup), s};
  }();
  return p;
}

sim::ReplayConfig replay_config(int point_samples) {
  static const auto dir = test::shared_cache_dir("sim_point_depth_cache");
  sim::ReplayConfig c;
  c.cache_dir = dir;
  c.point_depth.area_samples = point_samples;
  return c;
}

TEST(SimPointDepth, ReplayWarnsInsteadOfFailingOnCrossingPieces) {
  const BarsProblem& b = bars_problem();
  const Path path{{b.prepared.problem.start, b.prepared.problem.goal}};
  const sim::ReplayReport r = sim::replay_path(b.prepared, path, replay_config(100000));
  EXPECT_GT(r.max_penetration_fcl, r.allowance_pieces);
  const sim::PointDepthReview& v = r.point_review;
  EXPECT_TRUE(v.ran);
  EXPECT_GT(v.piece_flagged, 0);
  EXPECT_GE(v.examined, v.piece_flagged);
  EXPECT_EQ(v.beyond_delta, 0);
  EXPECT_EQ(v.confirmed_pose, -1);
  EXPECT_EQ(v.worst_pose, 0);  // the start: deepest for the pieces and the points
  EXPECT_LE(-v.worst_clearance, 0.5 * CrossingBars::w * b.scale + 1e-7);
  EXPECT_GT(-v.worst_clearance, 0.4 * CrossingBars::w * b.scale);
  EXPECT_FALSE(mentions(r.failures, "FCL", "piece bulge")) << sim::summary(r);
  EXPECT_FALSE(mentions(r.failures, "MuJoCo", "piece bulge")) << sim::summary(r);
  EXPECT_TRUE(mentions(r.warnings, "FCL", "within delta")) << sim::summary(r);
  EXPECT_TRUE(mentions(r.warnings, "MuJoCo", "within delta")) << sim::summary(r);
  EXPECT_TRUE(std::isnan(r.poses.back().point_depth));  // apart: not examined
  const auto j = sim::to_json(r);
  EXPECT_EQ(j["point_depth_review"]["piece_flagged_poses"], v.piece_flagged);
  EXPECT_EQ(j["point_depth_review"]["examined_poses"], v.examined);
  EXPECT_TRUE(j["point_depth_review"]["confirmed_pose"].is_null());
  EXPECT_TRUE(j["poses"][0].contains("point_depth"));
  // The dynamic run starts in the same crossing: its contacts are as deep as the pieces, and the
  // exact depth at the part's pose there turns that into a warning too.
  sim::ReplayConfig dc = replay_config(100000);
  dc.dynamic = true;
  const sim::ReplayReport dr = sim::replay_path(b.prepared, path, dc);
  ASSERT_TRUE(dr.dynamic.ran);
  EXPECT_GT(dr.dynamic.max_penetration, dr.allowance_pieces) << sim::summary(dr);
  EXPECT_GT(dr.point_review.dynamic_flagged, 0);
  EXPECT_EQ(dr.point_review.dynamic_beyond_delta, 0);
  EXPECT_LE(-dr.point_review.dynamic_worst_clearance, 0.5 * CrossingBars::w * b.scale + 1e-7);
  EXPECT_FALSE(mentions(dr.failures, "dynamic: penetration", "piece bulge")) << sim::summary(dr);
  EXPECT_TRUE(mentions(dr.warnings, "dynamic: penetration", "within delta")) << sim::summary(dr);
  dc.point_depth.area_samples = 0;
  const sim::ReplayReport dr_off = sim::replay_path(b.prepared, path, dc);
  EXPECT_TRUE(mentions(dr_off.failures, "dynamic: penetration", "piece bulge"))
      << sim::summary(dr_off);
  // Without the review the piece depths fail the path by themselves, as before.
  const sim::ReplayReport off = sim::replay_path(b.prepared, path, replay_config(0));
  EXPECT_FALSE(off.point_review.ran);
  EXPECT_EQ(off.verdict, "fail");
  EXPECT_TRUE(mentions(off.failures, "FCL", "piece bulge"));
}

}  // namespace
}  // namespace cmg
