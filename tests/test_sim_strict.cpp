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

}  // namespace
}  // namespace cmg
