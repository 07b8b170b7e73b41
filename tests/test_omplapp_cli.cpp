// End-to-end: OMPL.app problem files (.cfg) through `cmg inspect`, `cmg plan` (the volume as the
// sampling box, the [benchmark] time limit as the default, paths in OMPL.app's state frame) and
// `cmg bench run --dry-run` (spec instance lists, folders of .cfg files, time limits).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "models/atomic_file.h"
#include "models/omplapp_problem.h"
#include "models/path.h"
#include "models/problem.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using nlohmann::json;

const std::string kFast = " --sdf-resolution 48 --samples 2000 --no-cache --threads 1";
const std::string kTimeLimit = "\n[benchmark]\ntime_limit = 7\nrun_count = 3\nsave_paths = all\n";

TEST(OmplAppCli, InspectListsFrameVolumeAndIgnoredKeys) {
  const test::OmplAppFiles g = test::write_omplapp_problem("cli_inspect", kTimeLimit);
  const auto dir = g.cfg.parent_path();
  const test::CmgRun r = test::run_cmg("inspect " + g.cfg.string() + " --json" + kFast, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out)["problem"];
  EXPECT_EQ(j["pose_frame"], "omplapp_state");
  EXPECT_NEAR(j["pose_frame_offset"][0].get<double>(), g.vertex_mean.x(), 1e-6);
  EXPECT_EQ(j["volume"]["min"][1].get<double>(), -4);
  EXPECT_EQ(j["time_limit"].get<double>(), 7);
  EXPECT_EQ(j["run_count"].get<int>(), 3);
  ASSERT_EQ(j["ignored_keys"].size(), 1u);
  EXPECT_EQ(j["ignored_keys"][0], "[benchmark] save_paths = all (line 28)");
  const test::CmgRun text = test::run_cmg("inspect " + g.cfg.string() + kFast, dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("ignored   [benchmark] save_paths = all (line 28)"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("path poses in omplapp_state"), std::string::npos) << text.out;
  // A mistyped key: exit 2, file, line and the closest key.
  std::string text_cfg = read_file(g.cfg);
  text_cfg.replace(text_cfg.find("goal.theta"), 10, "goal.thetta");
  std::ofstream(dir / "typo.cfg") << text_cfg;
  const test::CmgRun typo = test::run_cmg("inspect " + (dir / "typo.cfg").string() + kFast, dir);
  EXPECT_EQ(typo.code, 2);
  EXPECT_NE(typo.err.find("typo.cfg:14: unknown key \"goal.thetta\" in [problem] (did you mean "
                          "\"goal.theta\"?)"),
            std::string::npos)
      << typo.err;
}

TEST(OmplAppCli, PlanWritesOmplAppStatesAndReadsThemBack) {
  const test::OmplAppFiles g = test::write_omplapp_problem("cli_plan", kTimeLimit);
  const auto dir = g.cfg.parent_path();
  const test::CmgRun r =
      test::run_cmg("plan " + g.cfg.string() + kFast + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  // No --time-limit: the cfg's, and the run says so.
  EXPECT_NE(r.err.find("plan: time limit 7 s (cli_plan.cfg [benchmark] time_limit)"),
            std::string::npos)
      << r.err;
  const auto path_file = dir / "out" / "cli_plan.path";
  const json report = read_sidecar(path_file);
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_EQ(report["parameters"]["time_limit"].get<double>(), 7);
  EXPECT_EQ(report["parameters"]["time_limit_source"], "cli_plan.cfg [benchmark] time_limit");
  // The volume is the sampling box (normalized centroid bounds), not the auto cube.
  EXPECT_EQ(report["parameters"]["workspace_rule"], "volume");
  const Problem p = load_problem(g.cfg);
  const NormalizedProblem n = normalize(p);
  ASSERT_TRUE(report["parameters"]["workspace_box"].is_object());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(report["parameters"]["workspace_box"]["lo"][i].get<double>(),
                n.centroid_bounds->min()[i], 1e-12);
    EXPECT_NEAR(report["parameters"]["workspace_box"]["hi"][i].get<double>(),
                n.centroid_bounds->max()[i], 1e-12);
  }
  // The sidecar names the frame; the file's lines are OMPL.app states: its first line is the
  // cfg's start, its last the goal.
  EXPECT_EQ(report["pose_frame"], "omplapp_state");
  const PathFrame frame = sidecar_path_frame(report, PathFrame{});
  EXPECT_LT((frame.offset - g.vertex_mean).norm(), 1e-6);
  const OmplAppConfig c = parse_omplapp_config(read_file(g.cfg), g.cfg.string());
  const Path raw = read_path(path_file);
  EXPECT_LT((raw.poses.front().position - c.start.position).norm(), 1e-9);
  EXPECT_LT(raw.poses.front().orientation.angularDistance(c.start.orientation), 1e-9);
  EXPECT_LT((raw.poses.back().position - c.goal.position).norm(), 1e-9);
  // Read back as replay reads it: the problem's mesh-frame poses.
  const Path back = read_path(path_file, frame);
  EXPECT_LT((back.poses.front().position - p.start.position).norm(), 1e-9);
  EXPECT_LT((back.poses.back().position - p.goal.position).norm(), 1e-9);
  EXPECT_LT(back.poses.back().orientation.angularDistance(p.goal.orientation), 1e-9);
  for (std::size_t i = 0; i < raw.poses.size(); ++i)
    EXPECT_LT(
        (raw.poses[i].position - back.poses[i].position - back.poses[i].orientation * frame.offset)
            .norm(),
        1e-9);

  // Given options win: --time-limit and --workspace.
  const test::CmgRun given =
      test::run_cmg("plan " + g.cfg.string() + kFast + " --time-limit 5 --workspace 3 --out " +
                        (dir / "given").string(),
                    dir);
  ASSERT_EQ(given.code, 0) << given.err;
  EXPECT_NE(given.err.find("plan: time limit 5 s (--time-limit)"), std::string::npos) << given.err;
  const json g2 = read_sidecar(dir / "given" / "cli_plan.path");
  EXPECT_EQ(g2["parameters"]["workspace_rule"], "given");
  EXPECT_TRUE(g2["parameters"]["workspace_box"].is_null());

  // OMPL.app's criterion is the default: strict, certified by FCL; --no-strict gives delta's
  // allowance, and the two together are refused.
  EXPECT_TRUE(report["parameters"]["strict"].get<bool>());
  EXPECT_TRUE(report["strict_certificate"]["certified"].get<bool>());
  const test::CmgRun loose = test::run_cmg(
      "plan " + g.cfg.string() + kFast + " --no-strict --out " + (dir / "loose").string(), dir);
  ASSERT_EQ(loose.code, 0) << loose.err;
  EXPECT_FALSE(read_sidecar(dir / "loose" / "cli_plan.path")["parameters"]["strict"].get<bool>());
  EXPECT_EQ(test::run_cmg("plan " + g.cfg.string() + kFast + " --strict --no-strict --out " +
                              (dir / "both").string(),
                          dir)
                .code,
            2);
}

TEST(OmplAppCli, ReplayReadsThePlannedPathInItsFrame) {
  const test::OmplAppFiles g = test::write_omplapp_problem("cli_replay", kTimeLimit);
  const auto dir = g.cfg.parent_path();
  ASSERT_EQ(
      test::run_cmg("plan " + g.cfg.string() + kFast + " --out " + (dir / "out").string(), dir)
          .code,
      0);
  const auto path_file = dir / "out" / "cli_replay.path";
  const test::CmgRun r =
      test::run_cmg("replay " + path_file.string() + " --json --threads 1 --no-cache", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["verdict"], "pass");
  EXPECT_EQ(j["pose_frame"], "omplapp_state");
  // Without the sidecar, --problem names the problem; without either, exit 2 naming --problem.
  std::filesystem::copy_file(path_file, dir / "bare.path");
  const test::CmgRun bare = test::run_cmg("replay " + (dir / "bare.path").string() + " --problem " +
                                              g.cfg.string() + " --json --threads 1 --no-cache",
                                          dir);
  ASSERT_EQ(bare.code, 0) << bare.err;
  EXPECT_EQ(json::parse(bare.out)["verdict"], "pass");
  // Such a file does not say what goal it was planned for: by default its end is reported, not
  // judged; --goal-test pose judges it (this path ends at the cfg's goal).
  EXPECT_EQ(json::parse(bare.out)["replay_config"]["goal_test"], "none");
  const test::CmgRun judged =
      test::run_cmg("replay " + (dir / "bare.path").string() + " --problem " + g.cfg.string() +
                        " --goal-test pose --json --threads 1 --no-cache",
                    dir);
  ASSERT_EQ(judged.code, 0) << judged.err;
  EXPECT_EQ(json::parse(judged.out)["replay_config"]["goal_test"], "pose");
  const test::CmgRun none = test::run_cmg("replay " + (dir / "bare.path").string(), dir);
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("--problem"), std::string::npos) << none.err;
}

TEST(OmplAppCli, BenchTakesCfgInstancesAndTheirTimeLimit) {
  const test::OmplAppFiles g = test::write_omplapp_problem("cli_bench", kTimeLimit);
  const auto dir = test::scratch_dir("omplapp_cli_bench_specs");  // not among the instances
  auto spec = [&](const std::string& extra) {
    write_file_atomic(dir / "spec.json", R"({"name": "cfg", "instances": [")" + g.cfg.string() +
                                             R"("], "planners": ["rrt"], "seeds": [1])" + extra +
                                             "}");
    return test::run_cmg("bench run " + (dir / "spec.json").string() + " --dry-run", dir);
  };
  const test::CmgRun from_cfg = spec("");
  ASSERT_EQ(from_cfg.code, 0) << from_cfg.err;
  EXPECT_NE(from_cfg.out.find(g.cfg.string() + " --planner rrt --seed 1 --time-limit 7.0 "),
            std::string::npos)
      << from_cfg.out;
  const test::CmgRun from_spec = spec(R"(, "time_limit_s": 3)");
  ASSERT_EQ(from_spec.code, 0) << from_spec.err;
  EXPECT_NE(from_spec.out.find("--time-limit 3.0 "), std::string::npos) << from_spec.out;
  // A folder of .cfg files expands to them.
  write_file_atomic(dir / "folder.json", R"({"name": "folder", "instances": [")" +
                                             g.cfg.parent_path().string() +
                                             R"("], "planners": ["rrt"]})");
  const test::CmgRun folder =
      test::run_cmg("bench run " + (dir / "folder.json").string() + " --dry-run", dir);
  ASSERT_EQ(folder.code, 0) << folder.err;
  EXPECT_NE(folder.out.find("cli_bench.rrt.s1."), std::string::npos) << folder.out;
}

}  // namespace
}  // namespace cmg
