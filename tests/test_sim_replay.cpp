// replay_path on built-in puzzles: clean paths pass (kinematic and dynamic), a path pushed into
// the wall fails with every checker naming it, a path into the floor gets stuck; report keys.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "models/error.h"
#include "models/problem.h"
#include "sim/replay.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Eigen::Vector3d;

const PreparedProblem& prepared(const std::string& type, int resolution) {
  static std::map<std::string, std::unique_ptr<PreparedProblem>> cache;
  auto& p = cache[type];
  if (!p) {
    SetupConfig s;
    s.sdf.resolution = resolution;
    s.samples = 6000;
    p = std::make_unique<PreparedProblem>(prepare_problem(
        load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/" + type + ".json"), s));
  }
  return *p;
}

sim::ReplayConfig config() {
  static const auto dir = test::shared_cache_dir("sim_replay_cache");
  sim::ReplayConfig c;
  c.cache_dir = dir;
  return c;
}

Pose moved(const Pose& p, const Vector3d& d) {
  Pose q = p;
  q.position += d;
  return q;
}

TEST(SimReplay, CleanPegPathPasses) {
  const auto& p = prepared("peg_in_hole", 64);
  const Path path{{p.problem.start, p.problem.goal}};
  const sim::ReplayReport r = sim::replay_path(p, path, config());
  EXPECT_EQ(r.verdict, "pass") << sim::summary(r);
  EXPECT_TRUE(r.failures.empty());
  EXPECT_EQ(r.path_poses, 2);
  EXPECT_GT(r.poses.size(), 400u);  // densified to 0.005
  EXPECT_EQ(r.poses.front().source_index, 0);
  EXPECT_EQ(r.poses.back().source_index, 1);
  EXPECT_EQ(r.max_penetration_fcl, 0.0);
  EXPECT_EQ(r.max_penetration_mujoco, 0.0);
  EXPECT_EQ(r.max_penetration_sdf, 0.0);
  EXPECT_EQ(r.disagreements, 0);
  // While the peg is in the hole all three see the 0.01 side clearance.
  const double c = 0.01 * r.scale;
  int in_hole = 0;
  for (const auto& pc : r.poses) {
    EXPECT_GT(pc.fcl, c - 1e-9);
    if (pc.fcl < c + 1e-6) {
      ++in_hole;
      EXPECT_NEAR(pc.mujoco, c, 1e-4);
      EXPECT_NEAR(pc.sdf, c, 0.005);
    }
  }
  EXPECT_GT(in_hole, 100);
  // mujoco-fcl; the largest differences are at the margin, where MuJoCo stops reporting.
  EXPECT_GT(r.agreement[1].compared, 100);
  EXPECT_LT(r.agreement[1].max_abs, 5e-4);
}

// A path may end turned against the goal pose and still put the part in the goal's place (a
// symmetry of the part): a warning. Turned into another place, it fails.
TEST(SimReplay, AnEndTurnedByASymmetryOfThePartReachesTheGoal) {
  const auto& p = prepared("peg_in_hole", 64);
  const Pose& goal = p.problem.goal;
  const Vector3d m = p.problem.moving_mesh.centroid();  // mesh frame
  auto turned = [&](const Eigen::Vector3d& axis, double angle) {
    // The goal turned about `axis` (world) through the peg's centroid.
    Pose q = goal;
    q.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)) * goal.orientation;
    q.position = goal.isometry() * m - q.orientation * m;
    return q;
  };
  // The square peg's half-turn about its long axis (z at the goal) maps it onto itself.
  const sim::ReplayReport same =
      sim::replay_path(p, Path{{p.problem.start, goal, turned(Vector3d::UnitZ(), M_PI)}}, config());
  EXPECT_EQ(same.verdict, "pass") << sim::summary(same);
  bool warned = false;
  for (const auto& w : same.warnings)
    warned = warned || w.find("a symmetry of the part") != std::string::npos;
  EXPECT_TRUE(warned);
  // A quarter turn about x stands the peg on its side: another place.
  const sim::ReplayReport other = sim::replay_path(
      p, Path{{p.problem.start, goal, turned(Vector3d::UnitX(), M_PI / 2)}}, config());
  EXPECT_EQ(other.verdict, "fail");
  bool failed = false;
  for (const auto& f : other.failures)
    failed = failed || f.find("from the problem's goal") != std::string::npos;
  EXPECT_TRUE(failed) << sim::summary(other);
}

TEST(SimReplay, PegPushedIntoTheWallFailsEveryChecker) {
  const auto& p = prepared("peg_in_hole", 64);
  const Pose up = moved(p.problem.start, {0, 0, 0.3});
  const Path path{{p.problem.start, up, moved(up, {0.03, 0, 0}), up, p.problem.goal}};
  const sim::ReplayReport r = sim::replay_path(p, path, config());
  EXPECT_EQ(r.verdict, "fail");
  const double depth = 0.02 * r.scale;  // 0.03 sideways against a 0.01 gap
  EXPECT_NEAR(r.max_penetration_fcl, depth, 1e-5);
  EXPECT_NEAR(r.max_penetration_mujoco, depth, 1e-4);
  EXPECT_GT(r.max_penetration_sdf, r.delta);
  std::string all;
  for (const auto& f : r.failures) all += f + "\n";
  EXPECT_NE(all.find("FCL"), std::string::npos) << all;
  EXPECT_NE(all.find("MuJoCo"), std::string::npos) << all;
  EXPECT_NE(all.find("SDF"), std::string::npos) << all;
  // The deepest pose is the pushed path pose itself.
  const auto deepest = std::min_element(
      r.poses.begin(), r.poses.end(),
      [](const sim::PoseCheck& a, const sim::PoseCheck& b) { return a.fcl < b.fcl; });
  EXPECT_EQ(deepest->source_index, 2);
  // The exact point depth on the meshes confirms the piece depth (a face pushed into a wall: the
  // two coincide), at the deepest pose.
  EXPECT_TRUE(r.point_review.ran);
  EXPECT_EQ(r.point_review.confirmed_pose, deepest->index);
  EXPECT_GT(r.point_review.beyond_delta, 0);
  EXPECT_GE(r.point_review.examined, r.point_review.beyond_delta);
  EXPECT_NEAR(r.poses[deepest->index].point_depth, -depth, 1e-7);
  EXPECT_NE(all.find("the exact point depth confirms it"), std::string::npos) << all;
  EXPECT_NE(all.find("exact point depth"), std::string::npos) << all;
  const auto j = sim::to_json(r);
  EXPECT_EQ(j["verdict"], "fail");
  EXPECT_EQ(j["point_depth_review"]["confirmed_pose"], deepest->index);
  EXPECT_EQ(j["poses"][deepest->index]["fcl_method"], "pieces_epa");
}

// Poses some checker puts deeper than 0.8 delta get the exact point depth: at 0.9 delta into the
// wall the path passes with those poses measured; at 1.1 delta the exact depth fails it (the
// peg's pieces are its exact boxes, so FCL, the SDF and the review all see it).
TEST(SimReplay, PosesNearTheLimitGetTheExactPointDepth) {
  const auto& p = prepared("peg_in_hole", 64);
  const double delta_input = p.oracle->config().delta / p.normalized.normalization.scale;
  const Pose up = moved(p.problem.start, {0, 0, 0.3});
  for (const double push : {0.9, 1.1}) {
    const Path path{
        {p.problem.start, up, moved(up, {0.01 + push * delta_input, 0, 0}), up, p.problem.goal}};
    const sim::ReplayReport r = sim::replay_path(p, path, config());
    std::string all;
    for (const auto& f : r.failures) all += f + "\n";
    const sim::PointDepthReview& v = r.point_review;
    EXPECT_TRUE(v.ran) << push;
    EXPECT_GT(v.examined, 0) << push;
    EXPECT_NEAR(-v.worst_clearance, push * r.delta, 1e-6) << push;
    int measured = 0;
    for (const auto& pc : r.poses) {
      const bool near = std::min({pc.sdf, pc.fcl, pc.mujoco}) < -0.8 * r.delta;
      EXPECT_EQ(near, !std::isnan(pc.point_depth)) << "pose " << pc.index;
      measured += near;
    }
    EXPECT_EQ(measured, v.examined);
    if (push > 1) {
      EXPECT_EQ(r.verdict, "fail");
      EXPECT_EQ(v.beyond_delta, v.piece_flagged);
      EXPECT_NE(all.find("exact point depth"), std::string::npos) << all;
    } else {
      EXPECT_EQ(r.verdict, "pass") << sim::summary(r);
      EXPECT_EQ(v.beyond_delta, 0);
    }
  }
}

// The deepest point can lie between two checked poses. The peg stands on the block's top face
// (beside the hole) and tilts about y through the angle at which its bottom edge reaches lowest,
// theta* = atan(0.2 / 0.6): that edge dips R cos(theta - theta*) below the centre (R = |(0.2,
// 0.6)|), 0.97 delta into the face at both checked poses and 1.05 delta half-way. The review
// alone passes the two poses; measuring the motion between them finds the excess, at t = 0.5, as
// deep as the geometry says (the edge's vertices are among the samples).
TEST(SimReplay, TheMotionBetweenDeepPosesIsMeasuredToo) {
  const auto& p = prepared("peg_in_hole", 64);
  const double delta_input = p.oracle->config().delta / p.normalized.normalization.scale;
  const double R = std::hypot(0.2, 0.6), theta_star = std::atan2(0.2, 0.6);
  const double phi = std::acos(1 - 0.08 * delta_input / R);  // R (1 - cos phi) = 0.08 delta
  const double zc = 1.0 + R - 1.05 * delta_input;            // top face at z = 1
  auto tilted = [&](double theta) {
    Pose q;
    q.position = Vector3d(0.35, 0, zc);  // the dipping edge over solid block, beside the hole
    q.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(theta, Vector3d::UnitY()));
    return q;
  };
  const Path path{{tilted(theta_star - phi), tilted(theta_star + phi)}};
  sim::ReplayConfig c = config();
  c.max_step = 0;  // exactly the two poses
  c.point_refine_steps = 0;
  const sim::ReplayReport off = sim::replay_path(p, path, c);
  ASSERT_EQ(off.poses.size(), 2u);
  EXPECT_EQ(off.point_review.examined, 2);
  EXPECT_NEAR(-off.point_review.worst_clearance, 0.97 * off.delta, 1e-6);
  EXPECT_EQ(off.point_review.beyond_delta, 0);
  EXPECT_EQ(off.point_review.refined_motions, 0);
  for (const auto& f : off.failures) EXPECT_EQ(f.find("exact point depth"), std::string::npos) << f;

  c.point_refine_steps = 8;
  const sim::ReplayReport on = sim::replay_path(p, path, c);
  const sim::PointDepthReview& v = on.point_review;
  EXPECT_EQ(v.refined_motions, 1);
  EXPECT_EQ(v.refined_poses, 7);
  EXPECT_EQ(v.refined_worst_after, 0);
  EXPECT_DOUBLE_EQ(v.refined_worst_t, 0.5);
  EXPECT_NEAR(-v.refined_worst_clearance, 1.05 * on.delta, 1e-6);
  // Beyond delta where R (1 - cos(theta - theta*)) < 0.05 delta (theta - theta* = phi (2t - 1)).
  int beyond = 0;
  for (int k = 1; k < 8; ++k)
    beyond += R * (1 - std::cos(phi * (2.0 * k / 8 - 1))) < 0.05 * delta_input;
  EXPECT_EQ(beyond, 7);  // the ends of the motion are 0.97 delta, t = 1/8 already 1.005
  EXPECT_EQ(v.refined_beyond_delta, beyond);
  EXPECT_EQ(on.verdict, "fail");
  std::string all;
  for (const auto& f : on.failures) all += f + "\n";
  EXPECT_NE(all.find("between pose 0"), std::string::npos) << all;
  EXPECT_NE(sim::summary(on).find("exact point depth between poses"), std::string::npos);
  const auto j = sim::to_json(on)["point_depth_review"];
  EXPECT_EQ(j["refined_beyond_delta"], beyond);
  EXPECT_EQ(j["refined_worst_after"], 0);
  // Only the motions next to poses deeper than refine_above x delta: none at 0.98.
  c.point_refine_above = 0.98;
  EXPECT_EQ(sim::replay_path(p, path, c).point_review.refined_motions, 0);
}

TEST(SimReplay, DynamicCleanPathReachesTheGoal) {
  const auto& p = prepared("peg_in_hole", 64);
  sim::ReplayConfig c = config();
  c.dynamic = true;
  const sim::ReplayReport r = sim::replay_path(p, Path{{p.problem.start, p.problem.goal}}, c);
  EXPECT_EQ(r.verdict, "pass") << sim::summary(r);
  ASSERT_TRUE(r.dynamic.ran);
  EXPECT_TRUE(r.dynamic.reached_goal);
  EXPECT_FALSE(r.dynamic.stuck);
  EXPECT_LT(r.dynamic.final_translation_error, 1e-3);
  EXPECT_LT(r.dynamic.max_tracking_translation, 0.005);  // lag of the weld drive
  EXPECT_EQ(r.dynamic.max_penetration, 0.0);
  EXPECT_GT(r.dynamic.steps, 1000);
  const auto j = sim::to_json(r);
  EXPECT_TRUE(j["reached_goal"].get<bool>());
  EXPECT_TRUE(j["poses"][10]["dynamic_tracking"].is_number());
}

// A set flag stops each stage at once: the kinematic checks (no pose checked), and on its own
// the dynamic run (no step taken); neither judges the path.
TEST(SimReplay, InterruptStopsTheChecksAndTheDynamicRun) {
  const auto& p = prepared("peg_in_hole", 64);
  sim::ReplayConfig c = config();
  c.dynamic = true;
  const std::atomic<bool> stop{true};
  const Path path{{p.problem.start, p.problem.goal}};
  const sim::ReplayReport r = sim::replay_path(p, path, c, &stop);
  EXPECT_EQ(r.verdict, "interrupted");
  EXPECT_TRUE(r.poses.empty());
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_FALSE(r.dynamic.ran);
  // The dynamic run alone, on the model replay_path builds for it.
  const auto ds = sim::decompose(p.normalized.static_part, c.decomposition);
  const auto dm = sim::decompose(p.normalized.moving_part, c.decomposition);
  std::vector<sim::PoseCheck> poses = sim::poses_to_check(p, path, c);
  const sim::MjcfScene scene =
      sim::make_mjcf(ds.pieces, dm.pieces, poses.front().pose, 1.0, c.mjcf, "");
  const sim::DynamicResult d =
      sim::run_dynamic(scene.xml, poses, p.normalized.goal, c.dynamic_config, &stop);
  EXPECT_TRUE(d.interrupted);
  EXPECT_EQ(d.steps, 0);
  EXPECT_FALSE(d.reached_goal);
  const std::atomic<bool> go{false};
  const sim::DynamicResult full =
      sim::run_dynamic(scene.xml, poses, p.normalized.goal, c.dynamic_config, &go);
  EXPECT_FALSE(full.interrupted);
  EXPECT_TRUE(full.reached_goal);
}

TEST(SimReplay, DynamicPathIntoTheFloorGetsStuck) {
  const auto& p = prepared("peg_in_hole", 64);
  sim::ReplayConfig c = config();
  c.dynamic = true;
  const Path path{{p.problem.start, moved(p.problem.start, {0, 0, -0.2})}};
  const sim::ReplayReport r = sim::replay_path(p, path, c);
  EXPECT_EQ(r.verdict, "fail");
  EXPECT_FALSE(r.dynamic.reached_goal);
  EXPECT_TRUE(r.dynamic.stuck);
  // It stopped at the floor: about 0.01 below the start, far above the commanded 0.2.
  EXPECT_GT(r.dynamic.final_pose.position.z(), p.normalized.start.position.z() - 0.05);
  EXPECT_GT(r.dynamic.max_contact_force, 0.0);
  EXPECT_GT(r.max_penetration_fcl, 0.15);
}

// An unstable model (NaN gravity, which the CLI now refuses): MuJoCo resets the state, which put
// the clock back to 0, so the run never ended. It now stops at the reset and fails the path.
TEST(SimReplay, DynamicRunStopsWhenTheSimulationDiverges) {
  const auto& p = prepared("peg_in_hole", 64);
  sim::ReplayConfig c = config();
  c.dynamic = true;
  c.mjcf.gravity = std::nan("");
  const sim::ReplayReport r = sim::replay_path(p, Path{{p.problem.start, p.problem.goal}}, c);
  EXPECT_EQ(r.verdict, "fail");
  ASSERT_TRUE(r.dynamic.ran);
  EXPECT_TRUE(r.dynamic.diverged);
  EXPECT_FALSE(r.dynamic.reached_goal);
  EXPECT_LT(r.dynamic.steps, 100000);
  bool named = false;
  for (const auto& f : r.failures) named = named || f.find("diverged") != std::string::npos;
  EXPECT_TRUE(named) << sim::summary(r);
  EXPECT_TRUE(sim::to_json(r)["dynamic"]["diverged"].get<bool>());
}

// A curved passage through many pieces: the ring threaded along the rod, turned with the bend
// (docs/puzzles.md: the perpendicular ring keeps clearance c all the way), then off the end.
TEST(SimReplay, RingAlongTheBentRodPasses) {
  const auto& p = prepared("ring_on_rod", 96);
  auto pose = [](double x, double y, double angle) {
    Pose q;
    q.position = {x, y, 0};
    q.orientation = Eigen::AngleAxisd(angle, Vector3d::UnitZ());
    return q;
  };
  Path path;
  path.poses.push_back(p.problem.start);
  const double R = 0.5, A = 100 * M_PI / 180;
  for (int i = 0; i <= 50; ++i) {
    const double t = A * i / 50;
    path.poses.push_back(pose(0.8 + R * std::sin(t), R - R * std::cos(t), t));
  }
  const Vector3d end = path.poses.back().position, tangent(std::cos(A), std::sin(A), 0);
  path.poses.push_back(pose(end.x() + 0.6 * tangent.x(), end.y() + 0.6 * tangent.y(), A));
  path.poses.push_back(pose(end.x() + 1.1 * tangent.x(), end.y() + 1.1 * tangent.y(), A));
  path.poses.push_back(p.problem.goal);
  const sim::ReplayReport r = sim::replay_path(p, path, config());
  EXPECT_EQ(r.verdict, "pass") << sim::summary(r);
  EXPECT_EQ(r.max_penetration_fcl, 0.0);
  EXPECT_EQ(r.max_penetration_mujoco, 0.0);
  // Along the rod the clearance is c; MuJoCo (pieces) and FCL (meshes) agree within the bulge.
  const auto& mf = r.agreement[1];
  EXPECT_GT(mf.compared, 300);
  EXPECT_LT(mf.max_abs, r.static_fidelity.max_bulge + r.moving_fidelity.max_bulge + 2e-4);
  EXPECT_EQ(r.disagreements, 0);
}

TEST(SimReplay, ReportKeysAndSummary) {
  const auto& p = prepared("peg_in_hole", 64);
  sim::ReplayConfig c = config();
  c.max_step = 0;  // exactly the given poses
  const sim::ReplayReport r = sim::replay_path(p, Path{{p.problem.start, p.problem.goal}}, c);
  EXPECT_EQ(r.poses.size(), 2u);
  const auto j = sim::to_json(r);
  for (const char* key :
       {"verdict", "poses", "max_penetration_sdf", "max_penetration_fcl", "max_penetration_mujoco",
        "disagreements", "agreement", "decomposition", "delta", "input_units", "failures"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_FALSE(j.contains("reached_goal"));  // only for a dynamic replay
  EXPECT_EQ(j["poses"].size(), 2u);
  EXPECT_EQ(j["mujoco"]["narrowphase"], "epa");
  EXPECT_NE(sim::summary(r).find("PASS"), std::string::npos);
  EXPECT_THROW(sim::replay_path(p, Path{}, c), InputError);
}

TEST(SimReplay, PathThatStopsShortOfTheGoalFails) {
  const auto& p = prepared("peg_in_hole", 64);
  const Path path{{p.problem.start, moved(p.problem.start, {0, 0, 0.5})}};
  const sim::ReplayReport r = sim::replay_path(p, path, config());
  EXPECT_EQ(r.verdict, "fail");
  EXPECT_EQ(r.max_penetration_fcl, 0.0);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].find("goal"), std::string::npos);
}

TEST(SimReplay, DisassembledGoalTestAcceptsAPathEndingApart) {
  // Straight up the hole, stopping 60% of the way to the goal pose: short of the goal, but the
  // peg is out of the block (hulls apart, no bounding box inside the other).
  const auto& p = prepared("peg_in_hole", 64);
  Pose end = p.problem.start;
  end.position += 0.6 * (p.problem.goal.position - p.problem.start.position);
  const Path path{{p.problem.start, end}};
  sim::ReplayConfig c = config();
  EXPECT_EQ(sim::replay_path(p, path, c).verdict, "fail");
  c.goal_test = "disassembled";
  const sim::ReplayReport r = sim::replay_path(p, path, c);
  EXPECT_EQ(r.verdict, "pass") << (r.failures.empty() ? "" : r.failures[0]);
  // A path that stays in the hole is not disassembled.
  const Path inside{{p.problem.start, moved(p.problem.start, {0, 0, 0.01})}};
  const sim::ReplayReport ri = sim::replay_path(p, inside, c);
  EXPECT_EQ(ri.verdict, "fail");
  ASSERT_FALSE(ri.failures.empty());
  EXPECT_NE(ri.failures.back().find("not disassembled"), std::string::npos);
  c.goal_test = "disassembly";  // a typo is an error, not the pose test
  try {
    sim::replay_path(p, path, c);
    ADD_FAILURE() << "unknown goal_test accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'disassembly'"), std::string::npos) << e.what();
  }
}

TEST(SimReplay, SetupFromSidecarJson) {
  const auto s = sim::setup_from_json({{"sdf", {{"resolution", 80}}},
                                       {"oracle", {{"delta", 0.004}, {"reverse", false}}},
                                       {"samples", 1234},
                                       {"feature_samples", false},
                                       {"edge_spacing", 0.02}});
  EXPECT_EQ(s.sdf.resolution, 80);
  EXPECT_EQ(s.oracle.delta, 0.004);
  EXPECT_FALSE(s.oracle.reverse);
  EXPECT_EQ(s.samples, 1234);
  EXPECT_FALSE(s.feature_samples);  // the plan's sample set, not the default
  EXPECT_EQ(s.features.edge_spacing, 0.02);
  EXPECT_EQ(s.sample_seed, SetupConfig{}.sample_seed);  // missing keys keep defaults
  EXPECT_THROW(sim::setup_from_json({{"samples", "many"}}), InputError);
  EXPECT_THROW(sim::setup_from_json(nlohmann::json::array()), InputError);
  // Values the plan would refuse: unchecked, a delta of 1e20 lets replay pass every path, and
  // 4294967536 wraps to 240, 2.5 is cut to 2 and -1 becomes 2^64 - 1, silently.
  for (const auto& bad :
       {nlohmann::json{{"oracle", {{"delta", 1e20}}}},
        nlohmann::json{{"sdf", {{"resolution", std::int64_t{4294967536}}}}},
        nlohmann::json{{"sdf", {{"resolution", 2.5}}}},
        nlohmann::json{{"samples", std::int64_t{4294967297}}}, nlohmann::json{{"sample_seed", -1}},
        nlohmann::json{{"edge_spacing", 0}}, nlohmann::json{{"crease_angle_deg", 1e308}}})
    EXPECT_THROW(sim::setup_from_json(bad), InputError) << bad.dump();
}

}  // namespace
}  // namespace cmg
