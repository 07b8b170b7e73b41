// OMPL.app's own problems (../shared/datasets/omplapp): the vertex-mean frame, the shipped
// solution paths read in it, and an independent check that those paths' poses put the robot
// where OMPL.app put it: FCL finds no collision along them (OMPL.app checked exactly that).
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <assimp/Importer.hpp>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "models/atomic_file.h"
#include "models/omplapp_problem.h"
#include "models/path.h"
#include "models/problem.h"
#include "sim/fcl_check.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using nlohmann::json;

const std::filesystem::path kDir =
    std::filesystem::path(CMG_SOURCE_DIR) / "../shared/datasets/omplapp";

#define REQUIRE_OMPLAPP_DATASET()                                       \
  if (!std::filesystem::exists(kDir / "Twistycool.cfg"))                \
  GTEST_SKIP() << "the OMPL.app problems are absent (" << kDir.string() \
               << "): these tests need ../shared/datasets/omplapp"

// The vertex mean in double precision over the same import (OMPL.app's flags, node transforms
// applied in double): what single-precision summation costs.
Eigen::Vector3d double_vertex_mean(const std::filesystem::path& file) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(file.string(), aiProcess_GenNormals | aiProcess_Triangulate |
                                           aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                                           aiProcess_OptimizeGraph);
  EXPECT_NE(scene, nullptr) << file;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  auto visit = [&](auto& self, const aiNode* node, Eigen::Matrix4d transform) -> void {
    Eigen::Matrix4d local;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) local(r, c) = node->mTransformation[r][c];
    transform = transform * local;
    for (unsigned m = 0; m < node->mNumMeshes; ++m) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
      for (unsigned v = 0; v < mesh->mNumVertices; ++v, ++n) {
        const aiVector3D& p = mesh->mVertices[v];
        sum += (transform * Eigen::Vector4d(p.x, p.y, p.z, 1)).head<3>();
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) self(self, node->mChildren[c], transform);
  };
  if (scene) visit(visit, scene->mRootNode, Eigen::Matrix4d::Identity());
  return sum / static_cast<double>(n);
}

TEST(OmplAppDataset, VertexMeansAgreeWithADoublePrecisionSum) {
  REQUIRE_OMPLAPP_DATASET();
  for (const char* mesh : {"Twistycool_robot.dae", "Twistycool_env.dae", "alpha_robot.dae",
                           "alpha_env-1.5.dae", "alpha_env-1.2.dae"}) {
    const Eigen::Vector3d ours = omplapp_vertex_mean(kDir / mesh);
    const Eigen::Vector3d other = double_vertex_mean(kDir / mesh);
    std::printf("vertex mean %-22s (%.9g, %.9g, %.9g); double sum differs by %.3g\n", mesh,
                ours.x(), ours.y(), ours.z(), (ours - other).norm());
    // Single-precision sums of a few thousand vertices of magnitude <= 500.
    EXPECT_LT((ours - other).norm(), 2e-3) << mesh;
  }
  // Not the solid centroid (the point the planner rotates about): a different frame.
  MeshReport report;
  const Mesh robot = load_mesh(kDir / "Twistycool_robot.dae", report);
  std::printf("Twistycool robot solid centroid (%.9g, %.9g, %.9g)\n", robot.centroid().x(),
              robot.centroid().y(), robot.centroid().z());
}

TEST(OmplAppDataset, ShippedPathsStartAtTheCfgStart) {
  REQUIRE_OMPLAPP_DATASET();
  for (const char* name : {"Twistycool", "alpha-1.5", "alpha-1.2"}) {
    const auto cfg = kDir / (std::string(name) + ".cfg");
    const auto path_file = kDir / (std::string(name) + ".path");
    const OmplAppConfig c = parse_omplapp_config(read_file(cfg), cfg.string());
    // The file's first line, as written, is the cfg's start state.
    const Path raw = read_path(path_file);
    EXPECT_LT((raw.poses.front().position - c.start.position).norm(), 1e-9) << name;
    EXPECT_LT(raw.poses.front().orientation.angularDistance(c.start.orientation), 1e-9) << name;
    // Read in the problem's frame (meshes loaded without the closedness check: the alpha meshes
    // are double-sided), it is the problem's mesh-frame start.
    const Problem p = load_problem(cfg);
    ASSERT_EQ(p.path_frame.name, "omplapp_state");
    const Path path = read_path(path_file, p.path_frame);
    EXPECT_LT((path.poses.front().position - p.start.position).norm(), 1e-9) << name;
    EXPECT_GT((path.poses.front().position - raw.poses.front().position).norm(), 1.0) << name;
    std::printf("%s: robot vertex mean (%.9g, %.9g, %.9g), %zu path poses\n", name,
                p.path_frame.offset.x(), p.path_frame.offset.y(), p.path_frame.offset.z(),
                path.poses.size());
  }
}

struct FclAlongPath {
  std::size_t poses = 0;
  std::size_t colliding = 0;
  double min_distance = 1e300;  ///< normalized, over the poses apart
};

// FCL mesh-mesh collision (the check OMPL.app plans with) at every pose of `path` densified to
// `step` (normalized) along the motion in its frame.
FclAlongPath fcl_along(const Problem& p, const Path& path, double step) {
  const NormalizedProblem n = normalize(p);
  const sim::FclChecker fcl(n.static_part, n.moving_part, {}, {});
  const Path dense = densify(path, n.normalization.to_input_length(step), step);
  FclAlongPath r;
  for (const Pose& pose : dense.poses) {
    const sim::FclResult f = fcl.check(n.normalization.to_normalized(pose).isometry());
    ++r.poses;
    if (f.overlapping)
      ++r.colliding;
    else
      r.min_distance = std::min(r.min_distance, f.value);
  }
  return r;
}

TEST(OmplAppDataset, ShippedTwistycoolPathIsCollisionFreeInOurFrame) {
  REQUIRE_OMPLAPP_DATASET();
  const Problem p = load_problem(kDir / "Twistycool.cfg");
  const Path path = read_path(kDir / "Twistycool.path", p.path_frame);
  const FclAlongPath ours = fcl_along(p, path, 0.002);
  std::printf("Twistycool shipped path: %zu poses along it, %zu colliding, min distance %.4g\n",
              ours.poses, ours.colliding, ours.min_distance);
  EXPECT_GT(ours.poses, 300u);
  EXPECT_EQ(ours.colliding, 0u);
  // It passes through the window: the robot comes close to the wall.
  EXPECT_LT(ours.min_distance, 0.02);
  // The counter-check that the test tells motions apart: the same poses interpolated as
  // mesh-frame poses instead of OMPL.app's states collide between them.
  Path mesh_motion = path;
  mesh_motion.frame = PathFrame{};
  const FclAlongPath wrong_motion = fcl_along(p, mesh_motion, 0.002);
  std::printf("  interpolated in the mesh frame instead: %zu of %zu poses collide\n",
              wrong_motion.colliding, wrong_motion.poses);
  EXPECT_GT(wrong_motion.colliding, 0u);
}

TEST(OmplAppDataset, ShippedAlphaPathPosesAreCollisionFreeInOurFrame) {
  REQUIRE_OMPLAPP_DATASET();
  const Problem p = load_problem(kDir / "alpha-1.5.cfg");
  const Path path = read_path(kDir / "alpha-1.5.path", p.path_frame);
  // The file's poses only (the meshes are large); they are tight.
  const FclAlongPath ours = fcl_along(p, path, 1e9);
  std::printf("alpha-1.5 shipped path: %zu poses, %zu colliding, min distance %.4g\n", ours.poses,
              ours.colliding, ours.min_distance);
  EXPECT_EQ(ours.poses, path.poses.size());
  EXPECT_EQ(ours.colliding, 0u);
  EXPECT_LT(ours.min_distance, 0.02);
}

std::string cache_option() {
  return " --cache-dir " + test::shared_cache_dir("omplapp").string();
}

TEST(OmplAppDataset, InspectTwistycool) {
  REQUIRE_OMPLAPP_DATASET();
  const auto dir = test::scratch_dir("omplapp_inspect_twistycool");
  const test::CmgRun r =
      test::run_cmg("inspect " + (kDir / "Twistycool.cfg").string() + cache_option(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("path poses in omplapp_state"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("benchmark time limit 20 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ignored   [planner] rrt"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("valid"), std::string::npos) << r.out;
}

TEST(OmplAppDataset, PlanTwistycool) {
  REQUIRE_OMPLAPP_DATASET();
  const auto dir = test::scratch_dir("omplapp_plan_twistycool");
  const test::CmgRun r = test::run_cmg("plan " + (kDir / "Twistycool.cfg").string() +
                                           " --time-limit 30 --threads 2 --out " +
                                           (dir / "out").string() + cache_option(),
                                       dir);
  std::printf("%s", r.out.c_str());
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.err;  // solved or not within 30 s
  EXPECT_NE(r.err.find("plan: time limit 30 s (--time-limit)"), std::string::npos) << r.err;
  const json report = read_sidecar(dir / "out" / "Twistycool.path");
  EXPECT_EQ(report["pose_frame"], "omplapp_state");
  EXPECT_EQ(report["parameters"]["workspace_rule"], "volume");
  // OMPL.app's criterion by default: strict, solved only when FCL certifies the path.
  EXPECT_TRUE(report["parameters"]["strict"].get<bool>());
  if (!report["solved"].get<bool>()) return;
  EXPECT_TRUE(report["strict_certificate"]["certified"].get<bool>());
  // The written path starts at the cfg's start state, as OMPL.app's own path does.
  const Path written = read_path(dir / "out" / "Twistycool.path");
  const Path shipped = read_path(kDir / "Twistycool.path");
  EXPECT_LT((written.poses.front().position - shipped.poses.front().position).norm(), 1e-6);
}

TEST(OmplAppDataset, ReplayTheShippedTwistycoolPath) {
  REQUIRE_OMPLAPP_DATASET();
  const auto dir = test::scratch_dir("omplapp_replay_twistycool");
  const std::string problem = " --problem " + (kDir / "Twistycool.cfg").string();
  const test::CmgRun r = test::run_cmg("replay " + (kDir / "Twistycool.path").string() + problem +
                                           " --strict --goal-test pose --json --threads 2" +
                                           cache_option(),
                                       dir);
  // OMPL.app's own solution passes the strict certificate: no contact at any pose or along any
  // motion (interpolated in OMPL.app's frame). It ends a half-turn about y from the cfg's goal
  // pose, which moves the bar's vertices up to 44 input units from their goal places (the bar is
  // not symmetric about its vertex mean): the goal rule, not the strict one, fails it.
  ASSERT_EQ(r.code, 1) << r.out << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["pose_frame"], "omplapp_state");
  EXPECT_EQ(j["path_poses"].get<int>(), 35);
  EXPECT_EQ(j["max_penetration_fcl"].get<double>(), 0.0);
  const json& cert = j["strict_certificate"];
  ASSERT_TRUE(cert["certified"].get<bool>()) << cert.dump();
  ASSERT_EQ(j["failures"].size(), 1u) << j["failures"].dump();
  EXPECT_NE(j["failures"][0].get<std::string>().find("from the problem's goal"), std::string::npos);

  // Judged on its motion alone, the default for a path file without a sidecar (it does not say
  // what goal it was planned for; this one's is turned a half-turn from the cfg's), it passes:
  // the end is then a warning.
  const test::CmgRun motion = test::run_cmg("replay " + (kDir / "Twistycool.path").string() +
                                                problem + " --strict --json" + " --threads 2" +
                                                cache_option(),
                                            dir);
  ASSERT_EQ(motion.code, 0) << motion.out << motion.err;
  const json m = json::parse(motion.out);
  EXPECT_EQ(m["verdict"], "pass");
  EXPECT_TRUE(m["failures"].empty()) << m["failures"].dump();
  bool end_warned = false;
  for (const auto& w : m["warnings"])
    end_warned |= w.get<std::string>().find("not judged: goal test none") != std::string::npos;
  EXPECT_TRUE(end_warned) << m["warnings"].dump();

  // The tightest pose (the window passage) moved 30 units sideways, into the wall: strict fails.
  const int tight = cert["min_distance_pose"].get<int>();
  ASSERT_GT(tight, 0);
  Path moved =
      read_path(kDir / "Twistycool.path", load_problem(kDir / "Twistycool.cfg").path_frame);
  moved.poses[tight].position.x() += 30.0;
  const auto moved_file = dir / "moved.path";
  write_path(moved, moved_file, moved.frame);
  const test::CmgRun bad = test::run_cmg(
      "replay " + moved_file.string() + problem + " --strict --goal-test pose --json --threads 2" +
          cache_option(),
      dir);
  EXPECT_EQ(bad.code, 1) << bad.err;
  const json b = json::parse(bad.out);
  EXPECT_GT(b["failures"].size(), 1u);  // the goal, and now the strict certificate
  EXPECT_FALSE(b["strict_certificate"]["certified"].get<bool>());
  EXPECT_EQ(b["strict_certificate"]["first_colliding_pose"].get<int>(), tight);
  // and judged on its motion alone it still fails: the certificate, not the goal, decides.
  const test::CmgRun bad_motion =
      test::run_cmg("replay " + moved_file.string() + problem +
                        " --strict --goal-test none --json --threads 2" + cache_option(),
                    dir);
  EXPECT_EQ(bad_motion.code, 1) << bad_motion.err;
  const json bm = json::parse(bad_motion.out);
  EXPECT_FALSE(bm["strict_certificate"]["certified"].get<bool>());
  EXPECT_FALSE(bm["failures"].empty());
}

}  // namespace
}  // namespace cmg
