// OMPL.app problem files (.cfg): the parser, the axis-angle rotation, OMPL.app's vertex-mean
// frame, the sampling box from `volume`, and path files in OMPL.app's state frame.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/omplapp_problem.h"
#include "models/path.h"
#include "models/problem.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

std::string good_cfg() {
  return R"([problem]
name = tiny   # a comment after a value
robot = robot.obj
world = world.obj
start.x = 4.0
start.y = 0.5
start.z = -1
start.theta = 2.0943951023931957
start.axis.x = 2
start.axis.y = 2
start.axis.z = 2
goal.x = 9
goal.y = 0.5
goal.z = -1
goal.theta = 0
goal.axis.x = 0
goal.axis.y = 0
goal.axis.z = 0
volume.min.x = -3
volume.min.y = -2.5
volume.min.z = -4
volume.max.x = 12
volume.max.y = 3.5
volume.max.z = 2
sampler=obstacle_based

[benchmark]
time_limit=7.5
mem_limit=1000.0
run_count=30
save_paths = all

[planner]
rrt=
rrt.range=10
)";
}

std::string error_of(const std::string& text) {
  try {
    parse_omplapp_config(text, "p.cfg");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(OmplAppConfig, ParsesAGoodFile) {
  const OmplAppConfig c = parse_omplapp_config(good_cfg(), "p.cfg");
  EXPECT_EQ(c.name, "tiny");
  EXPECT_EQ(c.robot, "robot.obj");
  EXPECT_EQ(c.world, "world.obj");
  EXPECT_EQ(c.start.position, Eigen::Vector3d(4, 0.5, -1));
  EXPECT_EQ(c.goal.position, Eigen::Vector3d(9, 0.5, -1));
  EXPECT_TRUE(c.goal.orientation.isApprox(Eigen::Quaterniond::Identity()));
  ASSERT_TRUE(c.volume.has_value());
  EXPECT_EQ(c.volume->min(), Eigen::Vector3d(-3, -2.5, -4));
  EXPECT_EQ(c.volume->max(), Eigen::Vector3d(12, 3.5, 2));
  EXPECT_EQ(c.time_limit, 7.5);
  EXPECT_EQ(c.mem_limit, 1000.0);
  EXPECT_EQ(c.run_count, 30);
  // The known keys cmg does not use, with their lines.
  ASSERT_EQ(c.ignored_keys.size(), 4u);
  EXPECT_EQ(c.ignored_keys[0], "[problem] sampler = obstacle_based (line 25)");
  EXPECT_EQ(c.ignored_keys[1], "[benchmark] save_paths = all (line 31)");
  EXPECT_EQ(c.ignored_keys[2], "[planner] rrt (line 34)");  // a planner without parameters
  EXPECT_EQ(c.ignored_keys[3], "[planner] rrt.range = 10 (line 35)");
}

TEST(OmplAppConfig, AxisAngleMatchesAHandComputedQuaternion) {
  // 120 degrees about (1, 1, 1) / sqrt(3): w = cos 60 = 1/2, xyz = sin 60 / sqrt(3) = 1/2.
  const OmplAppConfig c = parse_omplapp_config(good_cfg(), "p.cfg");
  const Eigen::Quaterniond& q = c.start.orientation;
  EXPECT_NEAR(q.w(), 0.5, 1e-15);
  EXPECT_NEAR(q.x(), 0.5, 1e-15);
  EXPECT_NEAR(q.y(), 0.5, 1e-15);
  EXPECT_NEAR(q.z(), 0.5, 1e-15);
  // It maps x to y (a cyclic permutation of the axes).
  EXPECT_TRUE((q * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-14));
  // theta 0 is the identity about any axis, a zero or non-finite axis with theta != 0 an error.
  EXPECT_TRUE(axis_angle_rotation(0, Eigen::Vector3d::Zero(), "t")
                  .isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_THROW(axis_angle_rotation(0.3, Eigen::Vector3d::Zero(), "t"), InputError);
  EXPECT_THROW(axis_angle_rotation(0.3, Eigen::Vector3d(1, NAN, 0), "t"), InputError);
  const std::string e = error_of(replaced(good_cfg(),
                                          "start.axis.x = 2\nstart.axis.y = 2\n"
                                          "start.axis.z = 2",
                                          "start.axis.x = 0\nstart.axis.y = 0\nstart.axis.z = 0"));
  EXPECT_NE(e.find("p.cfg:8:"), std::string::npos) << e;  // the line of start.theta
  EXPECT_NE(e.find("no direction"), std::string::npos) << e;
}

TEST(OmplAppConfig, UnknownKeyNamesFileLineAndTheClosestKey) {
  const std::string e = error_of(replaced(good_cfg(), "start.axis.y", "start.axsi.y"));
  EXPECT_NE(e.find("p.cfg:10:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key \"start.axsi.y\" in [problem]"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean \"start.axis.y\""), std::string::npos) << e;
  const std::string b = error_of(replaced(good_cfg(), "time_limit", "timelimit"));
  EXPECT_NE(b.find("p.cfg:28:"), std::string::npos) << b;
  EXPECT_NE(b.find("did you mean \"time_limit\""), std::string::npos) << b;
  const std::string s = error_of(replaced(good_cfg(), "[benchmark]", "[benchmrak]"));
  EXPECT_NE(s.find("unknown section [benchmrak]"), std::string::npos) << s;
  EXPECT_NE(s.find("[benchmark]"), std::string::npos) << s;
}

TEST(OmplAppConfig, MissingKeyBadNumberAndMalformedLines) {
  const std::string m = error_of(replaced(good_cfg(), "goal.z = -1\n", ""));
  EXPECT_NE(m.find("p.cfg: [problem] has no \"goal.z\""), std::string::npos) << m;
  EXPECT_NE(error_of(replaced(good_cfg(), "robot = robot.obj\n", "")).find("\"robot\""),
            std::string::npos);
  const std::string n = error_of(replaced(good_cfg(), "start.y = 0.5", "start.y = 0.5mm"));
  EXPECT_NE(n.find("p.cfg:6: [problem] start.y = \"0.5mm\" is not a number"), std::string::npos)
      << n;
  const std::string nan = error_of(replaced(good_cfg(), "goal.x = 9", "goal.x = nan"));
  EXPECT_NE(nan.find("p.cfg:12:"), std::string::npos) << nan;
  EXPECT_NE(nan.find("not a finite number"), std::string::npos) << nan;
  EXPECT_NE(error_of(replaced(good_cfg(), "goal.x = 9", "goal.x =")).find("not a number"),
            std::string::npos);
  const std::string d = error_of(replaced(good_cfg(), "goal.y = 0.5", "goal.y = 0.5\ngoal.y = 1"));
  EXPECT_NE(d.find("p.cfg:14: duplicate key \"goal.y\" in [problem] (first on line 13)"),
            std::string::npos)
      << d;
  const std::string l = error_of(replaced(good_cfg(), "world = world.obj", "world world.obj"));
  EXPECT_NE(l.find("p.cfg:4: expected \"key = value\""), std::string::npos) << l;
  EXPECT_NE(error_of("robot = r.obj\n" + good_cfg()).find("before any [section]"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(good_cfg(), "[planner]", "[planner")).find("malformed section"),
            std::string::npos);
  // Volume: all six or none, min below max.
  const std::string v = error_of(replaced(good_cfg(), "volume.max.y = 3.5\n", ""));
  EXPECT_NE(v.find("\"volume.max.y\""), std::string::npos) << v;
  const std::string o = error_of(replaced(good_cfg(), "volume.max.z = 2", "volume.max.z = -4"));
  EXPECT_NE(o.find("is not above volume.min.z"), std::string::npos) << o;
  EXPECT_NE(error_of(replaced(good_cfg(), "time_limit=7.5", "time_limit=0")).find("time_limit"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(good_cfg(), "run_count=30", "run_count=2.5")).find("run_count"),
            std::string::npos);
}

// OMPL.app's own files name a planner once per configuration of it (cubicles_opt.cfg lists
// "aps=" and "rrtstar=" twice) and keep comments and optimization keys in [problem].
TEST(OmplAppConfig, RepeatedPlannerEntriesAndOptimizationKeysAreAccepted) {
  const std::string text = replaced(good_cfg(), "[planner]",
                                    "[planner]\naps=\naps.name=APS1\naps.num_planners=1\naps=\n"
                                    "aps.name=APS4 # four of them\naps.num_planners=4") +
                           "\n";
  const OmplAppConfig c = parse_omplapp_config(
      replaced(text, "[benchmark]",
               "objective = length\n# make PRM act like an optimizing planner:\n"
               "objective.threshold = 0\n\n[benchmark]"),
      "p.cfg");
  int aps = 0;
  for (const auto& k : c.ignored_keys) aps += k.rfind("[planner] aps", 0) == 0;
  EXPECT_EQ(aps, 6);
  // Repeats stay an error where they mean two values for one thing.
  EXPECT_NE(error_of(replaced(good_cfg(), "time_limit=7.5", "time_limit=7.5\ntime_limit=8"))
                .find("duplicate key \"time_limit\" in [benchmark]"),
            std::string::npos);
}

// OMPL.app's planar problems (resources/2D) are SE(2): refused by name, not as a missing key.
TEST(OmplAppConfig, PlanarProblemIsRefusedAsSE2) {
  std::string planar = good_cfg();
  for (const char* which : {"start", "goal"})
    for (const char* k : {".z", ".axis.x", ".axis.y", ".axis.z"}) {
      const std::string key = std::string(which) + k + " = ";
      const auto at = planar.find(key);
      ASSERT_NE(at, std::string::npos) << key;
      planar.erase(at, planar.find('\n', at) + 1 - at);
    }
  const std::string e = error_of(planar);
  EXPECT_NE(e.find("start is a planar (SE(2)) state"), std::string::npos) << e;
  EXPECT_NE(e.find("SE(3)"), std::string::npos) << e;
}

TEST(OmplAppProblem, VertexMeanFrameAndStartPose) {
  const test::OmplAppFiles g = test::write_omplapp_problem("frame");
  const Problem p = load_problem(g.cfg);
  EXPECT_EQ(p.name, "frame");  // no name key: the file's stem
  EXPECT_EQ(p.path_frame.name, "omplapp_state");
  EXPECT_LT((p.path_frame.offset - g.vertex_mean).norm(), 1e-6) << p.path_frame.offset.transpose();
  EXPECT_GT((p.moving_mesh.centroid() - g.vertex_mean).norm(), 0.05);  // a different point
  EXPECT_TRUE(p.static_pose.isometry().isApprox(Eigen::Isometry3d::Identity()));
  // The cfg's start state (R, t) puts mesh point v at R (v - c) + t; so does our start pose.
  const OmplAppConfig c = parse_omplapp_config(read_file(g.cfg), g.cfg.string());
  for (const auto& v : p.moving_mesh.vertices) {
    const Eigen::Vector3d omplapp = c.start.orientation * (v - g.vertex_mean) + c.start.position;
    EXPECT_LT((p.start.isometry() * v - omplapp).norm(), 1e-6);
    const Eigen::Vector3d goal = c.goal.orientation * (v - g.vertex_mean) + c.goal.position;
    EXPECT_LT((p.goal.isometry() * v - goal).norm(), 1e-6);
  }
  // The path frame turns our poses back into the cfg's states.
  EXPECT_LT((p.path_frame.to_file(p.start).position - c.start.position).norm(), 1e-12);
}

TEST(OmplAppProblem, VolumeBecomesTheCentroidSamplingBox) {
  const test::OmplAppFiles g = test::write_omplapp_problem("volume");
  const Problem p = load_problem(g.cfg);
  const NormalizedProblem n = normalize(p);
  ASSERT_TRUE(n.centroid_bounds.has_value());
  // Every centroid position of a state in the volume, at any orientation, is in the box.
  const Normalization& norm = n.normalization;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 2000; ++i) {
    Pose state;
    for (int k = 0; k < 3; ++k)
      state.position[k] = p.position_bounds->min()[k] + u(rng) * p.position_bounds->sizes()[k];
    state.orientation = Eigen::Quaterniond::UnitRandom();
    const Pose centroid = norm.to_normalized(p.path_frame.from_file(state));
    EXPECT_TRUE(n.centroid_bounds->contains(centroid.position)) << centroid.position.transpose();
  }
  // And no wider than the reach |m - c| on each side.
  const double reach = norm.scale * (norm.moving_offset - p.path_frame.offset).norm();
  EXPECT_NEAR(n.centroid_bounds->sizes().x(),
              norm.scale * p.position_bounds->sizes().x() + 2 * reach, 1e-12);
  // instance.json problems have none.
  EXPECT_FALSE(normalize(load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json"))
                   .centroid_bounds.has_value());
}

TEST(OmplAppProblem, PathFramesConvertAndSidecarNamesThem) {
  PathFrame f;
  f.name = "omplapp_state";
  f.offset = {0.3, -2, 5};
  Pose mesh_pose;
  mesh_pose.position = {1, 2, 3};
  mesh_pose.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 0).normalized()));
  const Pose file_pose = f.to_file(mesh_pose);
  EXPECT_TRUE(file_pose.position.isApprox(mesh_pose.position + mesh_pose.orientation * f.offset));
  EXPECT_TRUE(f.from_file(file_pose).position.isApprox(mesh_pose.position, 1e-14));
  const auto dir = test::scratch_dir("omplapp_path_frame");
  write_path(Path{{mesh_pose}}, dir / "p.path", f);
  EXPECT_TRUE(read_path(dir / "p.path").poses[0].position.isApprox(file_pose.position, 1e-14));
  EXPECT_TRUE(read_path(dir / "p.path", f).poses[0].position.isApprox(mesh_pose.position, 1e-14));
  // The sidecar's frame wins over the problem's; a sidecar without one keeps the problem's.
  const PathFrame from_sidecar = sidecar_path_frame(f.to_json(), PathFrame{});
  EXPECT_EQ(from_sidecar.name, "omplapp_state");
  EXPECT_EQ(from_sidecar.offset, f.offset);
  EXPECT_EQ(sidecar_path_frame(nlohmann::json::object(), f).offset, f.offset);
  EXPECT_THROW(sidecar_path_frame({{"pose_frame", "ompl"}}, f), InputError);
  EXPECT_THROW(
      sidecar_path_frame({{"pose_frame", "omplapp_state"}, {"pose_frame_offset", {1, 2}}}, f),
      InputError);
}

TEST(OmplAppProblem, LoadProblemDispatchesOnTheExtension) {
  const test::OmplAppFiles g = test::write_omplapp_problem("dispatch");
  // The same text under another name is read as JSON (and is not JSON).
  const auto as_json = g.cfg.parent_path() / "dispatch.json";
  std::filesystem::copy_file(g.cfg, as_json);
  try {
    load_problem(as_json);
    FAIL() << "a .json file was read as a cfg";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
  const auto upper = g.cfg.parent_path() / "DISPATCH.CFG";
  std::filesystem::copy_file(g.cfg, upper);
  EXPECT_EQ(load_problem(upper).path_frame.name, "omplapp_state");
}

}  // namespace
}  // namespace cmg
