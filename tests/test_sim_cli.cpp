// End-to-end: `cmg replay` on a path file + sidecar written the way docs/formats.md says, its
// report file, exit codes (0 pass, 1 fail, 2 bad input) and the MJCF it writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/replay_options.h"
#include "models/atomic_file.h"
#include "models/path.h"
#include "models/problem.h"
#include "sim/mujoco_scene.h"
#include "tests/help_levels_check.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

struct CliResult {
  int code;
  std::string out, err;
};

CliResult replay(const std::string& args, const std::filesystem::path& dir) {
  const std::string cmd = std::string(CMG_EXE) + " replay " + args + " >" + (dir / "out").string() +
                          " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_file(dir / "out"),
          read_file(dir / "err")};
}

// A peg_in_hole path and its sidecar (problem_file + a small SDF set-up).
std::filesystem::path write_peg_path(const std::filesystem::path& dir, const std::string& name,
                                     double sideways) {
  const Problem problem = load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json");
  Pose mid = problem.start;
  mid.position += Eigen::Vector3d(sideways, 0, 0.3);
  const auto file = dir / (name + ".path");
  write_path(Path{{problem.start, mid, problem.goal}}, file);
  const nlohmann::json sidecar = {
      {"format", "cmg-path-1"},
      {"problem_file", problem.source_file.string()},
      {"path_file", file.string()},
      {"planner", "hand-written"},
      {"seed", 0},
      {"solved", true},
      {"setup",
       {{"sdf", {{"resolution", 64}}}, {"oracle", {{"delta", 0.005}}}, {"samples", 4000}}}};
  write_file_atomic(sidecar_file(file), sidecar.dump(2));
  return file;
}

const std::string kOpts = " --no-cache --threads 2";

TEST(SimCli, CleanPathPassesAndWritesTheReport) {
  const auto dir = test::scratch_dir("sim_cli_clean");
  const auto path = write_peg_path(dir, "clean", 0.0);
  const CliResult r = replay(path.string() + " --report " + (dir / "report.json").string() +
                                 " --mjcf " + (dir / "model.xml").string() + kOpts,
                             dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(read_file(dir / "report.json"));
  EXPECT_EQ(j["verdict"], "pass");
  EXPECT_GT(j["poses"].size(), 100u);
  EXPECT_EQ(j["max_penetration_fcl"], 0.0);
  EXPECT_EQ(j["max_penetration_mujoco"], 0.0);
  EXPECT_EQ(j["disagreements"], 0);
  EXPECT_EQ(j["exact_check"]["max_penetration_normalized"], 0.0);
  EXPECT_TRUE(j["exact_check"]["within_delta"].get<bool>());
  EXPECT_EQ(j["setup"]["sdf"]["resolution"], 64);
  EXPECT_EQ(j["sidecar"]["planner"], "hand-written");
  // The model file opens in MuJoCo on its own: moving part free, no gravity.
  const std::string xml = read_file(dir / "model.xml");
  EXPECT_NE(xml.find("<freejoint"), std::string::npos);
  EXPECT_NE(xml.find("gravity=\"0 0 0\""), std::string::npos);
  EXPECT_NO_THROW(sim::MujocoModel{xml});
}

// Replays a peg path with --json and checks the exit code; returns the printed report.
nlohmann::json replay_json(const std::string& name, double sideways, const std::string& args,
                           int expected_code) {
  const auto dir = test::scratch_dir("sim_cli_" + name);
  const auto path = write_peg_path(dir, name, sideways);
  const CliResult r = replay(path.string() + " --json " + args + kOpts, dir);
  EXPECT_EQ(r.code, expected_code) << r.err;
  return nlohmann::json::parse(r.out);
}

// Ctrl-C during the checks: exit 130, and the report file says "interrupted" with the poses
// checked so far (a densified path long enough that the signal comes before the end).
TEST(SimCli, InterruptStillWritesTheReport) {
  const auto dir = test::scratch_dir("sim_cli_interrupt");
  const auto path = write_peg_path(dir, "long", 0.0);
  const auto report = dir / "report.json";
  test::CmgProcess replay(
      dir / "log", {"replay", path.string(), "--report", report.string(), "--max-step", "0.00002",
                    "--max-rotation", "0.00002", "--no-cache", "--threads", "2"});
  // Its first line comes once Ctrl-C is handled.
  ASSERT_TRUE(replay.wait_for("replay: checking")) << replay.log();
  // Usually mid-way through the pose checks by then (set-up ~2 s, the checks ~15 s here).
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(replay.interrupt(), 130) << replay.log();
  EXPECT_NE(replay.log().find("INTERRUPTED"), std::string::npos) << replay.log();
  const auto j = nlohmann::json::parse(read_file(report));
  EXPECT_EQ(j["verdict"], "interrupted");
  ASSERT_EQ(j["failures"].size(), 1u);
  EXPECT_NE(j["failures"][0].get<std::string>().find("interrupted"), std::string::npos);
  EXPECT_TRUE(j["exact_check"].is_null());
  EXPECT_LT(j["poses"].size(), 100000u);  // the whole densified path has 139,710
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(SimCli, PenetratingPathFailsWithExitOne) {
  const auto j = replay_json("pushed", 0.03, "", 1);
  EXPECT_EQ(j["verdict"], "fail");
  EXPECT_GT(j["max_penetration_fcl"].get<double>(), 0.015);
  EXPECT_GT(j["max_penetration_mujoco"].get<double>(), 0.015);
  EXPECT_FALSE(j["failures"].empty());
  // The exact point depth sees the same push (it reports, it does not judge).
  ASSERT_TRUE(j["exact_check"].is_object());
  EXPECT_GT(j["exact_check"]["max_penetration_normalized"].get<double>(), 0.015);
  EXPECT_FALSE(j["exact_check"]["within_delta"].get<bool>());
  EXPECT_GT(j["exact_check"]["poses_checked"].get<std::size_t>(), 0u);
}

TEST(SimCli, DynamicReplayReportsReachedGoal) {
  const auto j = replay_json("dynamic", 0.0, "--dynamic --max-step 0.01", 0);
  EXPECT_TRUE(j["reached_goal"].get<bool>());
  EXPECT_GT(j["dynamic"]["steps"].get<long>(), 1000);
}

TEST(SimCli, BadInputExitsWithTwo) {
  const auto dir = test::scratch_dir("sim_cli_bad");
  EXPECT_EQ(replay((dir / "none.path").string(), dir).code, 2);
  // A path without a sidecar.
  write_path(Path{{Pose{}}}, dir / "lonely.path");
  CliResult r = replay((dir / "lonely.path").string() + kOpts, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("lonely.path.json"), std::string::npos) << r.err;
  // A sidecar without problem_file, one with a mistyped set-up, a garbage path.
  const auto good = write_peg_path(dir, "good", 0.0);
  write_file_atomic(sidecar_file(dir / "lonely.path"), R"({"format": "cmg-path-1"})");
  r = replay((dir / "lonely.path").string() + kOpts, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("problem_file"), std::string::npos) << r.err;
  auto sidecar = nlohmann::json::parse(read_file(sidecar_file(good)));
  sidecar["setup"]["samples"] = "many";
  write_file_atomic(sidecar_file(good), sidecar.dump());
  r = replay(good.string() + kOpts, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("samples"), std::string::npos) << r.err;
  const auto bad = write_peg_path(dir, "garbage", 0.0);
  std::ofstream(bad) << "0 0 0 1 2\n";
  EXPECT_EQ(replay(bad.string() + kOpts, dir).code, 2);
  EXPECT_EQ(replay(write_peg_path(dir, "opt", 0.0).string() + " --max-step -1", dir).code, 2);
  // A step count that overflowed int checked the path poses only, and said PASS.
  r = replay(write_peg_path(dir, "fine", 0.0).string() + " --max-step 1e-14", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("more than 1e8 steps"), std::string::npos) << r.err;
  EXPECT_EQ(replay(write_peg_path(dir, "ps", 0.0).string() + " --point-samples 20000000", dir).code,
            2);
  // Loose bounds that turned the proof off and said PASS: every checker agreeing, a path ending
  // anywhere, the file's poses only.
  for (const char* opt : {" --tolerance inf", " --near inf", " --goal-tolerance 1e308",
                          " --max-step inf", " --max-rotation 1e308"})
    EXPECT_EQ(replay(write_peg_path(dir, "loose", 0.0).string() + opt, dir).code, 2) << opt;
  // NaN passed the goal test (PASS) and hung the dynamic run (MuJoCo reset its clock).
  EXPECT_EQ(replay(write_peg_path(dir, "gt", 0.0).string() + " --goal-tolerance nan", dir).code, 2);
  EXPECT_EQ(replay(write_peg_path(dir, "gv", 0.0).string() + " --dynamic --gravity nan", dir).code,
            2);
  EXPECT_EQ(
      replay(write_peg_path(dir, "as", 0.0).string() + " --dynamic --angular-speed inf", dir).code,
      2);
  EXPECT_EQ(replay(write_peg_path(dir, "ex", 0.0).string() + " --exact-below 1.5", dir).code, 2);
  // These ran for ever (killed after 120 s): a dynamic run of 4e23 or 2e21 steps, and a
  // decomposition splitting every patch below the hulls' own rounding.
  for (const char* opt : {" --dynamic --speed 1e-20", " --dynamic --timestep 1e-20"}) {
    r = replay(write_peg_path(dir, "slow", 0.0).string() + opt, dir);
    EXPECT_EQ(r.code, 2) << opt;
    EXPECT_NE(r.err.find("time steps"), std::string::npos) << r.err;
  }
  EXPECT_EQ(replay(write_peg_path(dir, "bulge", 0.0).string() + " --bulge 1e-20", dir).code, 2);
  EXPECT_EQ(replay(write_peg_path(dir, "np", 0.0).string() + " --mujoco-narrowphase gjk", dir).code,
            2);
  // The dynamic run's options without --dynamic would change nothing.
  r = replay(write_peg_path(dir, "speed", 0.0).string() + " --speed 0.3" + kOpts, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--dynamic"), std::string::npos) << r.err;
  EXPECT_EQ(replay(write_peg_path(dir, "gravity", 0.0).string() + " --gravity 1" + kOpts, dir).code,
            2);
}

TEST(SimCli, HelpListsOptionsWithDefaults) {
  const auto dir = test::scratch_dir("sim_cli_help");
  const CliResult r = replay("--help-all", dir);
  EXPECT_EQ(r.code, 0);
  for (const char* s : {"--dynamic", "--report", "--mjcf", "--max-step", "--bulge", "--margin",
                        "0.005", "--mujoco-narrowphase"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

// `cmg replay --help` is short and names --help-all, which lists every option of the table
// (app/replay_options.cpp) with its default.
TEST(SimCli, ReplayHelpShowsEverydayOptionsAndHelpAllEveryOption) {
  CLI::App table;
  app::ReplayOptions options;
  app::add_replay_options(table, options);
  test::expect_help_levels("replay", table, app::replay_everyday_options());
}

}  // namespace
}  // namespace cmg
