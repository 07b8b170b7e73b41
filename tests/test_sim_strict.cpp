// `cmg replay --strict`: a strict plan's path passes (strict by default, from its sidecar); a copy
// with one pose pushed into the other part by less than delta passes the ordinary replay but
// fails the strict one, at that pose.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "models/path.h"
#include "models/problem.h"
#include "tests/strict_fixture.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

TEST(SimStrict, ReplayPassesTheCertifiedPathAndFailsAPosePushedIntoTheWall) {
  const auto dir = test::scratch_dir("sim_strict_replay");
  const test::StrictPlan plan = test::plan_tight_peg(dir);
  ASSERT_EQ(plan.exit_code, 0) << plan.log;
  const auto log = dir / "replay.log";
  const auto report_file = dir / "replay.json";
  ASSERT_EQ(test::run_cmg_logged("replay " + plan.path_file.string() +
                                     " --threads 2 --no-cache --report " + report_file.string(),
                                 log),
            0)
      << test::read_text(log);
  auto replay = nlohmann::json::parse(test::read_text(report_file));
  EXPECT_TRUE(replay["replay_config"]["strict"].get<bool>());  // from the sidecar
  EXPECT_TRUE(replay["strict_certificate"]["certified"].get<bool>());

  // Pose 1 (the peg deep in its hole) pushed sideways through its 0.006 gap into the wall by
  // 0.002: a penetration well within delta (0.005), a contact for strict mode.
  const NormalizedProblem n = normalize(load_problem(plan.problem));
  Path moved = read_path(plan.path_file);
  ASSERT_GE(moved.poses.size(), 3u);
  const double push = test::kTightPegClearance + 0.002 / n.normalization.scale;
  moved.poses[1].position.x() += push;
  const auto moved_file = dir / "moved.path";
  write_path(moved, moved_file);
  std::filesystem::copy_file(sidecar_file(plan.path_file), sidecar_file(moved_file));
  EXPECT_EQ(test::run_cmg_logged("replay " + moved_file.string() +
                                     " --threads 2 --no-cache --report " + report_file.string(),
                                 log),
            1)
      << test::read_text(log);
  replay = nlohmann::json::parse(test::read_text(report_file));
  const auto& cert = replay["strict_certificate"];
  EXPECT_FALSE(cert["certified"].get<bool>());
  EXPECT_EQ(cert["first_colliding_pose"].get<int>(), 1);
  bool named = false;
  for (const auto& f : replay["failures"])
    named = named || f.get<std::string>().find("strict: FCL finds the parts touching") == 0;
  EXPECT_TRUE(named) << replay["failures"].dump();
  // Not strict, the same pose is within the allowance: the strict verdict is what failed it.
  EXPECT_EQ(test::run_cmg_logged(
                "replay " + moved_file.string() + " --no-strict --threads 2 --no-cache", log),
            0)
      << test::read_text(log);
}

// `plan --strict --verify` proves the path as `cmg replay` does: against the parts' surfaces,
// not through the planner's raised level set (read through it, every pose looked deeper by the
// offset, and on the alpha puzzle the point-depth review then failed certified paths).
TEST(SimStrict, PlanVerifyReadsTheSurfacesAsReplayDoes) {
  const auto dir = test::scratch_dir("sim_strict_verify");
  const test::StrictPlan plan = test::plan_tight_peg(dir, " --verify");
  ASSERT_EQ(plan.exit_code, 0) << plan.log;
  const auto verified = nlohmann::json::parse(test::read_text(dir / "tight_peg.replay.json"));
  const auto report_file = dir / "replay.json";
  const auto log = dir / "replay.log";
  ASSERT_EQ(test::run_cmg_logged("replay " + plan.path_file.string() +
                                     " --threads 2 --no-cache --report " + report_file.string(),
                                 log),
            0)
      << test::read_text(log);
  const auto replay = nlohmann::json::parse(test::read_text(report_file));
  EXPECT_EQ(verified["verdict"], "pass");
  EXPECT_EQ(verified["max_penetration_sdf"], replay["max_penetration_sdf"]);
  const auto sdf_fcl = [](const nlohmann::json& r) {
    for (const auto& a : r["agreement"])
      if (a["pair"] == "sdf-fcl") return a;
    return nlohmann::json();
  };
  ASSERT_TRUE(sdf_fcl(replay).is_object());
  EXPECT_EQ(sdf_fcl(verified)["compared"], sdf_fcl(replay)["compared"]);
  EXPECT_NEAR(sdf_fcl(verified)["mean_difference"].get<double>(),
              sdf_fcl(replay)["mean_difference"].get<double>(), 1e-12);
}

}  // namespace
}  // namespace cmg
