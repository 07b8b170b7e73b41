// End-to-end: `cmg plan --strict` on a generated puzzle whose clearance is tiny but positive. The
// written path is checked by the test's own dense FCL loop (not
// planner/postprocess/path_certifier.cpp), at a finer step than the certifier's.
#include <fcl/fcl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "models/path.h"
#include "models/problem.h"
#include "planner/postprocess/fcl_bvh.h"
#include "tests/strict_fixture.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// Boolean FCL checks at every pose and every `step` of travel (any point of the moving part)
// along each lerp + slerp motion: the number of colliding checks.
int dense_collisions(const NormalizedProblem& n, const std::vector<Pose>& poses, double step) {
  const auto fixed = fcl_bvh(n.static_part), moving = fcl_bvh(n.moving_part);
  double radius = 0;
  for (const auto& v : n.moving_part.vertices) radius = std::max(radius, v.norm());
  auto collides = [&](const Pose& p) {
    fcl::CollisionRequestd req;
    fcl::CollisionResultd res;
    fcl::collide(fixed.get(), fcl::Transform3d::Identity(), moving.get(),
                 fcl::Transform3d(p.isometry().matrix()), req, res);
    return res.isCollision();
  };
  int hits = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    hits += collides(poses[k]);
    if (k + 1 == poses.size()) break;
    const Pose &a = poses[k], &b = poses[k + 1];
    const double travel =
        (b.position - a.position).norm() + radius * a.orientation.angularDistance(b.orientation);
    const int steps = static_cast<int>(std::ceil(travel / step));
    for (int s = 1; s < steps; ++s) hits += collides(interpolate(a, b, double(s) / steps));
  }
  return hits;
}

TEST(StrictPlan, TightPegPathHasNoContactAtAnyPoseOrAlongAnyMotion) {
  const auto dir = test::scratch_dir("strict_plan_peg");
  const test::StrictPlan plan = test::plan_tight_peg(dir);
  ASSERT_EQ(plan.exit_code, 0) << plan.log;
  const nlohmann::json& report = plan.report;
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_TRUE(report["parameters"]["strict"].get<bool>());
  EXPECT_EQ(report["parameters"]["margin"], "auto");
  const auto& cert = report["strict_certificate"];
  ASSERT_TRUE(cert.is_object());
  EXPECT_TRUE(cert["certified"].get<bool>());
  EXPECT_GT(cert["min_distance_normalized"].get<double>(), 0.0);
  // The margin is positive and leaves the puzzle's passage open.
  const double margin = report["strict"]["margin_normalized"].get<double>();
  EXPECT_GT(margin, 0.0);
  const NormalizedProblem n = normalize(load_problem(plan.problem));
  EXPECT_LT(margin, test::kTightPegClearance * n.normalization.scale);
  // The exact repair and exact check are off in strict mode: the certificate is the check.
  EXPECT_TRUE(report["exact_check"].is_null());
  EXPECT_TRUE(report["exact_repair"].is_null());

  const Path path = read_path(plan.path_file);
  std::vector<Pose> poses;
  for (const Pose& p : path.poses) poses.push_back(n.normalization.to_normalized(p));
  EXPECT_EQ(cert["poses"].get<std::size_t>(), poses.size());
  // Four times finer than the certifier's discrete step (1e-3), which it rarely needs.
  EXPECT_EQ(dense_collisions(n, poses, 2.5e-4), 0);
  // The loop sees contacts: the same path with one pose pushed into the hole's wall.
  std::vector<Pose> pushed = poses;
  pushed[1].position.x() += 3 * test::kTightPegClearance * n.normalization.scale;
  EXPECT_GT(dense_collisions(n, pushed, 2.5e-4), 0);
}

// A coarse grid, sparse samples and a margin far below the grid's error: the planner's paths
// touch the rod on the meshes, the certificate finds it, each retry raises the margin by
// kMarginGrowth, and a path that never certified is written but not solved (exit 1).
TEST(StrictPlan, ContactFoundByTheCertificateIsNotSolvedAndRaisesTheMargin) {
  const auto dir = test::scratch_dir("strict_plan_coarse");
  const auto log = dir / "plan.log";
  const std::string scene = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  ASSERT_EQ(
      test::run_cmg_logged("plan " + scene +
                               " --strict --margin 0.00001 --sdf-resolution 48 --samples 300 "
                               "--feature-samples false --exact-retries 1 --seed 1 --threads 2 "
                               "--time-limit 120 --no-cache --out " +
                               dir.string(),
                           log),
      1)
      << test::read_text(log);
  const auto report =
      nlohmann::json::parse(test::read_text(sidecar_file(dir / "ring_on_rod.path")));
  EXPECT_FALSE(report["solved"].get<bool>());
  EXPECT_NE(report["message"].get<std::string>().find("strict FCL certificate"), std::string::npos);
  const auto& attempts = report["attempts"];
  ASSERT_EQ(attempts.size(), 2u);
  for (const auto& a : attempts) EXPECT_FALSE(a["certified"].get<bool>());
  EXPECT_DOUBLE_EQ(attempts[0]["margin_normalized"].get<double>(), 1e-5);
  EXPECT_DOUBLE_EQ(attempts[1]["margin_normalized"].get<double>(), 1.5e-5);
  const auto& cert = report["strict_certificate"];
  EXPECT_FALSE(cert["certified"].get<bool>());
  EXPECT_GT(cert["colliding_poses"].get<int>() + cert["colliding_motions"].get<int>(), 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "ring_on_rod.path"));  // for inspection
}

TEST(StrictPlan, OptionsAreListedAndBadValuesRefused) {
  const auto dir = test::scratch_dir("strict_plan_options");
  const auto log = dir / "cli.log";
  const std::string scene = std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json";
  ASSERT_EQ(test::run_cmg_logged("plan --help-all", log), 0);
  const std::string help = test::read_text(log);
  for (const char* name : {"--strict", "--margin", "--certify-resolution"})
    EXPECT_NE(help.find(name), std::string::npos) << name;
  ASSERT_EQ(test::run_cmg_logged("replay --help-all", log), 0);
  EXPECT_NE(test::read_text(log).find("--no-strict"), std::string::npos);
  const std::string out = " --out " + dir.string() + " --no-cache --quiet";
  for (const std::string bad : {"--margin 0.001", "--strict --margin abc", "--strict --margin 0",
                                "--strict --margin 0.7", "--strict --certify-resolution 0"}) {
    EXPECT_EQ(test::run_cmg_logged("plan " + scene + " " + bad + out, log), 2) << bad;
    EXPECT_NE(test::read_text(log).find("--"), std::string::npos) << bad;
  }
}

}  // namespace
}  // namespace cmg
